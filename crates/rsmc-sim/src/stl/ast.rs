//! The abstract syntax of a requirement: formulas over comparisons of terms.

/// A comparison of two terms; its robustness is the signed distance to the boundary.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Cmp {
    /// `a <= b` (and `a < b`, the same robustness b − a on samples).
    Le,
    /// `a >= b` (and `a > b`): a − b.
    Ge,
    /// `a == b`: −|a − b|.
    Eq,
    /// `a != b`: |a − b|.
    Ne,
}

/// A real-valued term: signals, constants, arithmetic, `abs`.
#[derive(Clone, Debug, PartialEq)]
pub enum Term {
    /// A signal of the trace by name (`e`, `u`, `q_joint1`, …).
    Signal(String),
    /// A constant.
    Const(f64),
    /// −a.
    Neg(Box<Term>),
    /// |a|.
    Abs(Box<Term>),
    /// a + b.
    Add(Box<Term>, Box<Term>),
    /// a − b.
    Sub(Box<Term>, Box<Term>),
    /// a · b.
    Mul(Box<Term>, Box<Term>),
    /// a / b.
    Div(Box<Term>, Box<Term>),
}

/// A time interval [a, b] in seconds, relative to the current sample (b = ∞: to the end).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interval {
    /// a ≥ 0 (s).
    pub a: f64,
    /// b ≥ a (s), or ∞.
    pub b: f64,
}

/// A formula.
#[derive(Clone, Debug, PartialEq)]
pub enum Formula {
    /// A comparison of two terms.
    Cmp(Cmp, Term, Term),
    /// ¬φ.
    Not(Box<Formula>),
    /// φ ∧ ψ.
    And(Box<Formula>, Box<Formula>),
    /// φ ∨ ψ.
    Or(Box<Formula>, Box<Formula>),
    /// φ → ψ.
    Implies(Box<Formula>, Box<Formula>),
    /// □\_\[a,b\] φ: φ at every sample of the interval.
    Always(Interval, Box<Formula>),
    /// ◇\_\[a,b\] φ: φ at some sample of the interval.
    Eventually(Interval, Box<Formula>),
    /// φ U\_\[a,b\] ψ: ψ at some sample of the interval, φ at every sample before it.
    Until(Interval, Box<Formula>, Box<Formula>),
}

impl Formula {
    /// Every signal the formula reads, in order of first appearance.
    pub fn signals(&self) -> Vec<String> {
        fn term(t: &Term, out: &mut Vec<String>) {
            match t {
                Term::Signal(s) => {
                    if !out.contains(s) {
                        out.push(s.clone())
                    }
                }
                Term::Const(_) => {}
                Term::Neg(a) | Term::Abs(a) => term(a, out),
                Term::Add(a, b) | Term::Sub(a, b) | Term::Mul(a, b) | Term::Div(a, b) => {
                    term(a, out);
                    term(b, out)
                }
            }
        }
        fn formula(f: &Formula, out: &mut Vec<String>) {
            match f {
                Formula::Cmp(_, a, b) => {
                    term(a, out);
                    term(b, out)
                }
                Formula::Not(p) | Formula::Always(_, p) | Formula::Eventually(_, p) => {
                    formula(p, out)
                }
                Formula::And(p, q)
                | Formula::Or(p, q)
                | Formula::Implies(p, q)
                | Formula::Until(_, p, q) => {
                    formula(p, out);
                    formula(q, out)
                }
            }
        }
        let mut out = Vec::new();
        formula(self, &mut out);
        out
    }
}
