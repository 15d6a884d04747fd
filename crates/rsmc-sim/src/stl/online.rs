//! Robustness as a run goes: a streaming monitor that takes one sample at a time and keeps
//! only what its windows need, so a run of any length is monitored in bounded memory.
//!
//! The formula is compiled into a tree of nodes, each producing its sub-formula's robustness
//! ρ(k) in sample order, as soon as the samples it depends on have arrived:
//!
//! * a comparison at once; `not`, `and`, `or`, `implies` when both operands have their k-th
//!   value (a queue holds the one that is ahead);
//! * `always[a,b]` / `eventually[a,b]` with a finite b when sample k + b has arrived: a
//!   monotone wedge over the window (the min or max in O(1) amortised per sample, memory
//!   ≤ b/h + 1 values);
//! * `until[a,b]` with a finite b likewise, from a buffer of the last b/h + 1 values;
//! * at the end of the trace, what is still owed is judged on the samples it has (+∞ under
//!   `always`, −∞ under `eventually` for an empty window) — rtamt's convention, as offline.
//!
//! What is asked of a requirement is ρ(0), its robustness at the start of the trace
//! ([`Monitor::new`]). Under the root and its boolean connectives a temporal operator is needed
//! at sample 0 only, so there it may be unbounded (`always(abs(u) <= 20)`): a running min or
//! max, O(1) memory. Below another temporal operator a bounded memory needs a bounded window,
//! and an unbounded one there is refused with the reason (the offline semantics,
//! [`crate::stl::offline`], has no such limit). [`Monitor::at_every_sample`] gives ρ(k) for
//! every k instead (bounded windows only).
//!
//! The values are the offline ones bit for bit: comparisons and arithmetic are the same
//! operations in the same order, and min and max select one of their operands, so the order in
//! which a window is swept does not change the result (for finite, non-NaN robustness whose
//! zeros have one sign; tested against [`crate::stl::offline`] on random formulas and traces).

use std::collections::VecDeque;

use super::ast::{Cmp, Formula, Interval, Term};
use super::offline::{periods, whole};
use super::parse::StlError;

/// A term with its signals resolved to positions in the sample.
#[derive(Clone, Debug)]
enum T {
    Sig(usize),
    Const(f64),
    Neg(Box<T>),
    Abs(Box<T>),
    Add(Box<T>, Box<T>),
    Sub(Box<T>, Box<T>),
    Mul(Box<T>, Box<T>),
    Div(Box<T>, Box<T>),
}

fn term_of(t: &Term, names: &[String]) -> T {
    let b = |x: &Term| Box::new(term_of(x, names));
    match t {
        Term::Signal(s) => T::Sig(
            names
                .iter()
                .position(|n| n == s)
                .expect("names come from Formula::signals"),
        ),
        Term::Const(c) => T::Const(*c),
        Term::Neg(a) => T::Neg(b(a)),
        Term::Abs(a) => T::Abs(b(a)),
        Term::Add(p, q) => T::Add(b(p), b(q)),
        Term::Sub(p, q) => T::Sub(b(p), b(q)),
        Term::Mul(p, q) => T::Mul(b(p), b(q)),
        Term::Div(p, q) => T::Div(b(p), b(q)),
    }
}

fn eval(t: &T, x: &[f64]) -> f64 {
    match t {
        T::Sig(i) => x[*i],
        T::Const(c) => *c,
        T::Neg(a) => -eval(a, x),
        T::Abs(a) => eval(a, x).abs(),
        T::Add(p, q) => eval(p, x) + eval(q, x),
        T::Sub(p, q) => eval(p, x) - eval(q, x),
        T::Mul(p, q) => eval(p, x) * eval(q, x),
        T::Div(p, q) => eval(p, x) / eval(q, x),
    }
}

fn cmp(op: Cmp, x: f64, y: f64) -> f64 {
    match op {
        Cmp::Le => y - x,
        Cmp::Ge => x - y,
        Cmp::Eq => -(x - y).abs(),
        Cmp::Ne => (x - y).abs(),
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Bool {
    And,
    Or,
    Implies,
}

/// One node: its sub-formula's values ρ(k), k = `emitted`…, wait in `ready` for the parent.
#[derive(Clone, Debug)]
struct Node {
    kind: Kind,
    ready: VecDeque<f64>,
}

#[derive(Clone, Debug)]
enum Kind {
    /// A comparison; `once`: only sample 0 is wanted.
    Pred {
        op: Cmp,
        a: T,
        b: T,
        once: bool,
        seen: usize,
    },
    Not(Box<Node>),
    Bin(Bool, Box<Node>, Box<Node>),
    /// `always` (max = false) or `eventually` over [k + a, k + b], b finite, for every k.
    Window {
        max: bool,
        a: usize,
        b: usize,
        child: Box<Node>,
        /// (index, value), front first to leave, values strictly improving towards the front.
        wedge: VecDeque<(usize, f64)>,
        seen: usize,
        next: usize,
    },
    /// `always` / `eventually` over [a, b] (b may be ∞) at sample 0 only.
    Agg {
        max: bool,
        a: usize,
        b: usize,
        child: Box<Node>,
        acc: f64,
        seen: usize,
    },
    /// `until[a,b]`, b finite, for every k: the last b + 1 (φ, ψ) pairs, from index `next`.
    Until {
        a: usize,
        b: usize,
        p: Box<Node>,
        q: Box<Node>,
        buf: VecDeque<(f64, f64)>,
        seen: usize,
        next: usize,
    },
    /// `until[a,b]` (b may be ∞) at sample 0 only.
    UntilAt0 {
        a: usize,
        b: usize,
        p: Box<Node>,
        q: Box<Node>,
        before: f64,
        best: f64,
        seen: usize,
    },
}

fn pad(max: bool) -> f64 {
    if max {
        f64::NEG_INFINITY
    } else {
        f64::INFINITY
    }
}

fn better(max: bool, x: f64, acc: f64) -> f64 {
    if max {
        acc.max(x)
    } else {
        acc.min(x)
    }
}

fn bounds(iv: &Interval, dt: f64) -> Result<(usize, usize), StlError> {
    let a = periods(iv.a, dt)?;
    let b = if iv.b.is_infinite() {
        usize::MAX
    } else {
        periods(iv.b, dt)?
    };
    Ok((a, b))
}

fn node(kind: Kind) -> Box<Node> {
    Box::new(Node {
        kind,
        ready: VecDeque::new(),
    })
}

/// Compiles `f`; `once`: only ρ(0) is wanted of it.
fn compile(f: &Formula, names: &[String], dt: f64, once: bool) -> Result<Box<Node>, StlError> {
    let unbounded = |op: &str| {
        whole(format!(
            "an unbounded `{op}` inside a temporal operator cannot be monitored in bounded \
             memory; give it an upper bound ({op}[a,b]) or check the trace offline"
        ))
    };
    Ok(match f {
        Formula::Cmp(op, a, b) => node(Kind::Pred {
            op: *op,
            a: term_of(a, names),
            b: term_of(b, names),
            once,
            seen: 0,
        }),
        Formula::Not(p) => node(Kind::Not(compile(p, names, dt, once)?)),
        Formula::And(p, q) | Formula::Or(p, q) | Formula::Implies(p, q) => {
            let kind = match f {
                Formula::And(..) => Bool::And,
                Formula::Or(..) => Bool::Or,
                _ => Bool::Implies,
            };
            node(Kind::Bin(
                kind,
                compile(p, names, dt, once)?,
                compile(q, names, dt, once)?,
            ))
        }
        Formula::Always(iv, p) | Formula::Eventually(iv, p) => {
            let max = matches!(f, Formula::Eventually(..));
            let (a, b) = bounds(iv, dt)?;
            let child = compile(p, names, dt, false)?;
            if once {
                node(Kind::Agg {
                    max,
                    a,
                    b,
                    child,
                    acc: pad(max),
                    seen: 0,
                })
            } else if b == usize::MAX {
                return Err(unbounded(if max { "eventually" } else { "always" }));
            } else {
                node(Kind::Window {
                    max,
                    a,
                    b,
                    child,
                    wedge: VecDeque::new(),
                    seen: 0,
                    next: 0,
                })
            }
        }
        Formula::Until(iv, p, q) => {
            let (a, b) = bounds(iv, dt)?;
            let (p, q) = (compile(p, names, dt, false)?, compile(q, names, dt, false)?);
            if once {
                node(Kind::UntilAt0 {
                    a,
                    b,
                    p,
                    q,
                    before: f64::INFINITY,
                    best: f64::NEG_INFINITY,
                    seen: 0,
                })
            } else if b == usize::MAX {
                return Err(unbounded("until"));
            } else {
                node(Kind::Until {
                    a,
                    b,
                    p,
                    q,
                    buf: VecDeque::new(),
                    seen: 0,
                    next: 0,
                })
            }
        }
    })
}

/// ρ(k) of a bounded until from the buffered pairs of indices k… (the offline loop).
fn until_at(buf: &VecDeque<(f64, f64)>, a: usize, b: usize) -> f64 {
    let mut before = f64::INFINITY;
    let mut best = f64::NEG_INFINITY;
    for (i, &(phi, psi)) in buf.iter().enumerate().take(b.saturating_add(1)) {
        if i >= a {
            best = best.max(psi.min(before));
        }
        before = before.min(phi);
    }
    best
}

impl Node {
    /// Takes sample `x` (every node sees every sample).
    fn push(&mut self, x: &[f64]) {
        let ready = &mut self.ready;
        match &mut self.kind {
            Kind::Pred {
                op,
                a,
                b,
                once,
                seen,
            } => {
                if !*once || *seen == 0 {
                    ready.push_back(cmp(*op, eval(a, x), eval(b, x)));
                }
                *seen += 1;
            }
            Kind::Not(p) => {
                p.push(x);
                ready.extend(p.ready.drain(..).map(|v| -v));
            }
            Kind::Bin(kind, p, q) => {
                p.push(x);
                q.push(x);
                pair(*kind, p, q, ready);
            }
            Kind::Window {
                max,
                a,
                b,
                child,
                wedge,
                seen,
                next,
            } => {
                child.push(x);
                window_take(*max, *a, *b, child, wedge, seen, next, ready);
            }
            Kind::Agg {
                max,
                a,
                b,
                child,
                acc,
                seen,
            } => {
                child.push(x);
                while let Some(v) = child.ready.pop_front() {
                    if *seen >= *a && *seen <= *b {
                        *acc = better(*max, v, *acc);
                    }
                    *seen += 1;
                }
            }
            Kind::Until {
                a,
                b,
                p,
                q,
                buf,
                seen,
                next,
            } => {
                p.push(x);
                q.push(x);
                until_take(*a, *b, p, q, buf, seen, next, ready);
            }
            Kind::UntilAt0 {
                a,
                b,
                p,
                q,
                before,
                best,
                seen,
            } => {
                p.push(x);
                q.push(x);
                while !p.ready.is_empty() && !q.ready.is_empty() {
                    let (phi, psi) = (p.ready.pop_front().unwrap(), q.ready.pop_front().unwrap());
                    let j = *seen;
                    *seen += 1;
                    if j <= *b {
                        if j >= *a {
                            *best = best.max(psi.min(*before));
                        }
                        *before = before.min(phi);
                    }
                }
            }
        }
    }

    /// The trace ended after `n` samples: emits what is still owed.
    fn finish(&mut self, n: usize) {
        let ready = &mut self.ready;
        match &mut self.kind {
            Kind::Pred { .. } => {}
            Kind::Not(p) => {
                p.finish(n);
                ready.extend(p.ready.drain(..).map(|v| -v));
            }
            Kind::Bin(kind, p, q) => {
                p.finish(n);
                q.finish(n);
                pair(*kind, p, q, ready);
            }
            Kind::Window {
                max,
                a,
                b,
                child,
                wedge,
                seen,
                next,
            } => {
                child.finish(n);
                window_take(*max, *a, *b, child, wedge, seen, next, ready);
                for k in *next..n {
                    ready.push_back(wedge_at(wedge, k.saturating_add(*a), *max));
                }
                *next = n;
            }
            Kind::Agg {
                max,
                a,
                b,
                child,
                acc,
                seen,
            } => {
                child.finish(n);
                while let Some(v) = child.ready.pop_front() {
                    if *seen >= *a && *seen <= *b {
                        *acc = better(*max, v, *acc);
                    }
                    *seen += 1;
                }
                ready.push_back(*acc);
            }
            Kind::Until {
                a,
                b,
                p,
                q,
                buf,
                seen,
                next,
            } => {
                p.finish(n);
                q.finish(n);
                until_take(*a, *b, p, q, buf, seen, next, ready);
                for _ in *next..n {
                    ready.push_back(until_at(buf, *a, *b));
                    buf.pop_front();
                }
                *next = n;
            }
            Kind::UntilAt0 {
                a,
                b,
                p,
                q,
                before,
                best,
                seen,
            } => {
                p.finish(n);
                q.finish(n);
                while let (Some(phi), Some(psi)) = (p.ready.pop_front(), q.ready.pop_front()) {
                    let j = *seen;
                    *seen += 1;
                    if j <= *b {
                        if j >= *a {
                            *best = best.max(psi.min(*before));
                        }
                        *before = before.min(phi);
                    }
                }
                ready.push_back(*best);
            }
        }
    }

    /// Values this node and its children hold (the monitor's memory).
    fn held(&self) -> usize {
        self.ready.len()
            + match &self.kind {
                Kind::Pred { .. } => 0,
                Kind::Not(p) => p.held(),
                Kind::Bin(_, p, q) => p.held() + q.held(),
                Kind::Window { child, wedge, .. } => child.held() + wedge.len(),
                Kind::Agg { child, .. } => child.held() + 1,
                Kind::Until { p, q, buf, .. } => p.held() + q.held() + 2 * buf.len(),
                Kind::UntilAt0 { p, q, .. } => p.held() + q.held() + 2,
            }
    }
}

/// A window takes its operand's new values: each enters the wedge, and output k = j − b is
/// due when value j arrives.
#[allow(clippy::too_many_arguments)]
fn window_take(
    max: bool,
    a: usize,
    b: usize,
    child: &mut Node,
    wedge: &mut VecDeque<(usize, f64)>,
    seen: &mut usize,
    next: &mut usize,
    ready: &mut VecDeque<f64>,
) {
    while let Some(v) = child.ready.pop_front() {
        let j = *seen;
        *seen += 1;
        // no better than the newcomer, and leaving first: never the answer again
        while wedge
            .back()
            .is_some_and(|&(_, w)| if max { w <= v } else { w >= v })
        {
            wedge.pop_back();
        }
        wedge.push_back((j, v));
        if j >= b {
            let k = j - b;
            ready.push_back(wedge_at(wedge, k + a, max));
            *next = k + 1;
        }
    }
}

/// A bounded until takes the (φ, ψ) pairs both operands have; output k = j − b is due when
/// pair j arrives, and pair k then leaves the buffer.
#[allow(clippy::too_many_arguments)]
fn until_take(
    a: usize,
    b: usize,
    p: &mut Node,
    q: &mut Node,
    buf: &mut VecDeque<(f64, f64)>,
    seen: &mut usize,
    next: &mut usize,
    ready: &mut VecDeque<f64>,
) {
    while !p.ready.is_empty() && !q.ready.is_empty() {
        let pair = (p.ready.pop_front().unwrap(), q.ready.pop_front().unwrap());
        buf.push_back(pair);
        let j = *seen;
        *seen += 1;
        if j >= b {
            ready.push_back(until_at(buf, a, b));
            buf.pop_front();
            *next = j - b + 1;
        }
    }
}

/// The front of a window's wedge once indices below `lo` have left (±∞ if none is left).
fn wedge_at(wedge: &mut VecDeque<(usize, f64)>, lo: usize, max: bool) -> f64 {
    while wedge.front().is_some_and(|&(j, _)| j < lo) {
        wedge.pop_front();
    }
    wedge.front().map_or(pad(max), |&(_, v)| v)
}

/// Combines the operands' values that both have.
fn pair(kind: Bool, p: &mut Node, q: &mut Node, out: &mut VecDeque<f64>) {
    while !p.ready.is_empty() && !q.ready.is_empty() {
        let (x, y) = (p.ready.pop_front().unwrap(), q.ready.pop_front().unwrap());
        out.push_back(match kind {
            Bool::And => x.min(y),
            Bool::Or => x.max(y),
            Bool::Implies => (-x).max(y),
        });
    }
}

/// A streaming monitor of one requirement.
#[derive(Clone, Debug)]
pub struct Monitor {
    root: Box<Node>,
    signals: Vec<String>,
    n: usize,
    every: bool,
    out: Vec<f64>,
}

impl Monitor {
    /// A monitor of ρ(0), the requirement's robustness on the whole trace, for samples every
    /// `dt` seconds.
    pub fn new(f: &Formula, dt: f64) -> Result<Monitor, StlError> {
        Monitor::build(f, dt, false)
    }

    /// A monitor of ρ(k) at every sample k (every window bounded).
    pub fn at_every_sample(f: &Formula, dt: f64) -> Result<Monitor, StlError> {
        Monitor::build(f, dt, true)
    }

    fn build(f: &Formula, dt: f64, every: bool) -> Result<Monitor, StlError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(whole(format!(
                "sampling period {dt} s; allowed: a finite number > 0"
            )));
        }
        let signals = f.signals();
        let root = compile(f, &signals, dt, !every)?;
        Ok(Monitor {
            root,
            signals,
            n: 0,
            every,
            out: Vec::new(),
        })
    }

    /// The signals a sample carries, in the order [`Monitor::push`] takes them.
    pub fn signals(&self) -> &[String] {
        &self.signals
    }

    /// The next sample: the value of each of [`Monitor::signals`], in that order.
    pub fn push(&mut self, x: &[f64]) {
        debug_assert_eq!(x.len(), self.signals.len());
        self.root.push(x);
        self.n += 1;
        if self.every {
            self.out.extend(self.root.ready.drain(..));
        }
    }

    /// Samples taken so far.
    pub fn samples(&self) -> usize {
        self.n
    }

    /// Values held now (bounded by the windows, whatever the trace's length).
    pub fn held(&self) -> usize {
        self.root.held()
    }

    /// Ends the trace: ρ at every sample ([`Monitor::at_every_sample`]) or ρ(0) alone
    /// ([`Monitor::new`]).
    pub fn finish(mut self) -> Result<Vec<f64>, StlError> {
        if self.n == 0 {
            return Err(whole("the trace has no samples".into()));
        }
        self.root.finish(self.n);
        self.out.extend(self.root.ready.drain(..));
        if !self.every {
            self.out.truncate(1);
        }
        Ok(self.out)
    }

    /// [`Monitor::finish`] of a ρ(0) monitor: the requirement's robustness.
    pub fn robustness(self) -> Result<f64, StlError> {
        let out = self.finish()?;
        Ok(out[0])
    }
}
