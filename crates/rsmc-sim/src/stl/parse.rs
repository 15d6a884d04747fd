//! The text form of a requirement:
//!
//! ```text
//! formula  := implies
//! implies  := or [ ("implies" | "->") implies ]
//! or       := and { "or" and }
//! and      := until { "and" until }
//! until    := unary [ "until" [interval] unary ]
//! unary    := "not" unary
//!           | ("always" | "eventually") [interval] unary
//!           | term cmp term
//!           | "(" formula ")"
//! interval := "[" number "," (number | "inf") "]"          (seconds)
//! cmp      := "<=" | "<" | ">=" | ">" | "==" | "!="
//! term     := product { ("+" | "-") product }
//! product  := factor { ("*" | "/") factor }
//! factor   := "-" factor | number | signal | "abs" "(" term ")" | "(" term ")"
//! ```
//!
//! e.g. `always[2,5](abs(e) <= 2e-3) and always(abs(u) <= 20)`. Keywords are words; a signal
//! is any other name (letters, digits, `_`, `[`, `]`, `.`: `q_joint1`, `joints[1].u`). An error
//! names the column (1-based, in characters), the token found and what was expected.

use std::fmt;

use super::ast::{Cmp, Formula, Interval, Term};

/// A requirement that does not parse (or does not apply to a trace): where and why.
#[derive(Clone, Debug, PartialEq)]
pub struct StlError {
    /// Column of the token (1-based, in characters; 0: the whole requirement).
    pub column: usize,
    /// The token found (empty at the end).
    pub token: String,
    /// What was expected there, or what is wrong.
    pub message: String,
}

impl fmt::Display for StlError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (self.column, self.token.is_empty()) {
            (0, _) => write!(f, "{}", self.message),
            (c, true) => write!(f, "column {c}: at the end: {}", self.message),
            (c, false) => write!(f, "column {c}: `{}`: {}", self.token, self.message),
        }
    }
}

impl std::error::Error for StlError {}

#[derive(Clone, Debug, PartialEq)]
enum Tok {
    Num(f64),
    Name(String),
    Sym(&'static str),
}

impl Tok {
    fn text(&self) -> String {
        match self {
            Tok::Num(x) => format!("{x}"),
            Tok::Name(s) => s.clone(),
            Tok::Sym(s) => s.to_string(),
        }
    }
}

const SYMBOLS: [&str; 15] = [
    "<=", ">=", "==", "!=", "->", "<", ">", "(", ")", "[", "]", ",", "+", "-", "*",
];

fn lex(src: &str) -> Result<Vec<(Tok, usize)>, StlError> {
    let chars: Vec<char> = src.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        let col = i + 1;
        if c.is_whitespace() {
            i += 1;
        } else if c.is_ascii_digit()
            || (c == '.' && chars.get(i + 1).is_some_and(char::is_ascii_digit))
        {
            let start = i;
            while i < chars.len() && (chars[i].is_ascii_digit() || chars[i] == '.') {
                i += 1;
            }
            if i < chars.len() && (chars[i] == 'e' || chars[i] == 'E') {
                let mut j = i + 1;
                if j < chars.len() && (chars[j] == '+' || chars[j] == '-') {
                    j += 1;
                }
                if j < chars.len() && chars[j].is_ascii_digit() {
                    i = j;
                    while i < chars.len() && chars[i].is_ascii_digit() {
                        i += 1;
                    }
                }
            }
            let text: String = chars[start..i].iter().collect();
            let x = text.parse::<f64>().map_err(|_| StlError {
                column: col,
                token: text.clone(),
                message: "is not a number".into(),
            })?;
            out.push((Tok::Num(x), col));
        } else if c.is_alphabetic() || c == '_' {
            let start = i;
            while i < chars.len() && (chars[i].is_alphanumeric() || matches!(chars[i], '_' | '.')) {
                i += 1;
            }
            // an index inside a name: joints[1].u
            while i < chars.len() && chars[i] == '[' {
                let mut j = i + 1;
                while j < chars.len() && chars[j].is_ascii_digit() {
                    j += 1;
                }
                if j > i + 1 && j < chars.len() && chars[j] == ']' {
                    i = j + 1;
                    while i < chars.len()
                        && (chars[i].is_alphanumeric() || matches!(chars[i], '_' | '.'))
                    {
                        i += 1;
                    }
                } else {
                    break;
                }
            }
            out.push((Tok::Name(chars[start..i].iter().collect()), col));
        } else if c == '/' {
            out.push((Tok::Sym("/"), col));
            i += 1;
        } else {
            let rest: String = chars[i..(i + 2).min(chars.len())].iter().collect();
            match SYMBOLS.iter().find(|s| rest.starts_with(**s)) {
                Some(s) => {
                    out.push((Tok::Sym(s), col));
                    i += s.len();
                }
                None => {
                    return Err(StlError {
                        column: col,
                        token: c.to_string(),
                        message: "is not part of a requirement; expected a signal, a number, \
                                  an operator or a parenthesis"
                            .into(),
                    })
                }
            }
        }
    }
    Ok(out)
}

const KEYWORDS: [&str; 8] = [
    "not",
    "and",
    "or",
    "implies",
    "always",
    "eventually",
    "until",
    "abs",
];

struct Parser {
    toks: Vec<(Tok, usize)>,
    pos: usize,
    end: usize,
}

impl Parser {
    fn peek(&self) -> Option<&Tok> {
        self.toks.get(self.pos).map(|t| &t.0)
    }

    fn error(&self, expected: &str) -> StlError {
        match self.toks.get(self.pos) {
            Some((t, col)) => StlError {
                column: *col,
                token: t.text(),
                message: format!("expected {expected}"),
            },
            None => StlError {
                column: self.end,
                token: String::new(),
                message: format!("expected {expected}"),
            },
        }
    }

    fn is_word(&self, w: &str) -> bool {
        matches!(self.peek(), Some(Tok::Name(n)) if n == w)
    }

    fn is_sym(&self, s: &str) -> bool {
        matches!(self.peek(), Some(Tok::Sym(t)) if *t == s)
    }

    fn expect_sym(&mut self, s: &str, expected: &str) -> Result<(), StlError> {
        if self.is_sym(s) {
            self.pos += 1;
            Ok(())
        } else {
            Err(self.error(expected))
        }
    }

    fn formula(&mut self) -> Result<Formula, StlError> {
        let lhs = self.or()?;
        if self.is_word("implies") || self.is_sym("->") {
            self.pos += 1;
            let rhs = self.formula()?;
            return Ok(Formula::Implies(Box::new(lhs), Box::new(rhs)));
        }
        Ok(lhs)
    }

    fn or(&mut self) -> Result<Formula, StlError> {
        let mut f = self.and()?;
        while self.is_word("or") {
            self.pos += 1;
            f = Formula::Or(Box::new(f), Box::new(self.and()?));
        }
        Ok(f)
    }

    fn and(&mut self) -> Result<Formula, StlError> {
        let mut f = self.until()?;
        while self.is_word("and") {
            self.pos += 1;
            f = Formula::And(Box::new(f), Box::new(self.until()?));
        }
        Ok(f)
    }

    fn until(&mut self) -> Result<Formula, StlError> {
        let lhs = self.unary()?;
        if self.is_word("until") {
            self.pos += 1;
            let iv = self.interval()?;
            let rhs = self.unary()?;
            return Ok(Formula::Until(iv, Box::new(lhs), Box::new(rhs)));
        }
        Ok(lhs)
    }

    /// `[a, b]` if one follows, else [0, ∞).
    fn interval(&mut self) -> Result<Interval, StlError> {
        if !self.is_sym("[") {
            return Ok(Interval {
                a: 0.0,
                b: f64::INFINITY,
            });
        }
        self.pos += 1;
        let at = self.toks.get(self.pos).map(|t| t.1).unwrap_or(self.end);
        let a = match self.peek() {
            Some(Tok::Num(x)) => *x,
            _ => return Err(self.error("a time bound in seconds (a number >= 0)")),
        };
        self.pos += 1;
        self.expect_sym(",", "`,` between the interval's bounds")?;
        let b = match self.peek() {
            Some(Tok::Num(x)) => *x,
            Some(Tok::Name(n)) if n == "inf" => f64::INFINITY,
            _ => return Err(self.error("the interval's upper bound (a number, or inf)")),
        };
        self.pos += 1;
        self.expect_sym("]", "`]` closing the interval")?;
        if !(a >= 0.0 && b >= a) {
            return Err(StlError {
                column: at,
                token: format!("[{a}, {b}]"),
                message: "an interval needs 0 <= a <= b".into(),
            });
        }
        Ok(Interval { a, b })
    }

    fn unary(&mut self) -> Result<Formula, StlError> {
        if self.is_word("not") {
            self.pos += 1;
            return Ok(Formula::Not(Box::new(self.unary()?)));
        }
        for (w, always) in [("always", true), ("eventually", false)] {
            if self.is_word(w) {
                self.pos += 1;
                let iv = self.interval()?;
                let f = Box::new(self.unary()?);
                return Ok(if always {
                    Formula::Always(iv, f)
                } else {
                    Formula::Eventually(iv, f)
                });
            }
        }
        // a comparison, or a parenthesised formula: try the comparison first
        let save = self.pos;
        match self.comparison() {
            Ok(f) => Ok(f),
            Err(e) if self.is_sym_at(save, "(") => {
                self.pos = save + 1;
                match self.formula() {
                    Ok(f) => {
                        self.expect_sym(")", "`)` closing the parenthesis")?;
                        Ok(f)
                    }
                    // the error that got further into the text is the one to report
                    Err(e2) => Err(if e2.column >= e.column { e2 } else { e }),
                }
            }
            Err(e) => Err(e),
        }
    }

    fn is_sym_at(&self, pos: usize, s: &str) -> bool {
        matches!(self.toks.get(pos), Some((Tok::Sym(t), _)) if *t == s)
    }

    fn comparison(&mut self) -> Result<Formula, StlError> {
        let lhs = self.term()?;
        let op = match self.peek() {
            Some(Tok::Sym("<=")) | Some(Tok::Sym("<")) => Cmp::Le,
            Some(Tok::Sym(">=")) | Some(Tok::Sym(">")) => Cmp::Ge,
            Some(Tok::Sym("==")) => Cmp::Eq,
            Some(Tok::Sym("!=")) => Cmp::Ne,
            _ => return Err(self.error("a comparison (<=, <, >=, >, ==, !=)")),
        };
        self.pos += 1;
        let rhs = self.term()?;
        Ok(Formula::Cmp(op, lhs, rhs))
    }

    fn term(&mut self) -> Result<Term, StlError> {
        let mut t = self.product()?;
        loop {
            if self.is_sym("+") {
                self.pos += 1;
                t = Term::Add(Box::new(t), Box::new(self.product()?));
            } else if self.is_sym("-") {
                self.pos += 1;
                t = Term::Sub(Box::new(t), Box::new(self.product()?));
            } else {
                return Ok(t);
            }
        }
    }

    fn product(&mut self) -> Result<Term, StlError> {
        let mut t = self.factor()?;
        loop {
            if self.is_sym("*") {
                self.pos += 1;
                t = Term::Mul(Box::new(t), Box::new(self.factor()?));
            } else if self.is_sym("/") {
                self.pos += 1;
                t = Term::Div(Box::new(t), Box::new(self.factor()?));
            } else {
                return Ok(t);
            }
        }
    }

    fn factor(&mut self) -> Result<Term, StlError> {
        match self.peek().cloned() {
            Some(Tok::Sym("-")) => {
                self.pos += 1;
                Ok(Term::Neg(Box::new(self.factor()?)))
            }
            Some(Tok::Num(x)) => {
                self.pos += 1;
                Ok(Term::Const(x))
            }
            Some(Tok::Name(n)) if n == "abs" => {
                self.pos += 1;
                self.expect_sym("(", "`(` after abs")?;
                let t = self.term()?;
                self.expect_sym(")", "`)` closing abs(")?;
                Ok(Term::Abs(Box::new(t)))
            }
            Some(Tok::Name(n)) if KEYWORDS.contains(&n.as_str()) || n == "inf" => {
                Err(self.error("a signal, a number, abs( or ( — not a keyword"))
            }
            Some(Tok::Name(n)) => {
                self.pos += 1;
                Ok(Term::Signal(n))
            }
            Some(Tok::Sym("(")) => {
                self.pos += 1;
                let t = self.term()?;
                self.expect_sym(")", "`)` closing the parenthesis")?;
                Ok(t)
            }
            _ => Err(self.error("a signal, a number, abs( or (")),
        }
    }
}

/// Parses a requirement.
pub fn parse(src: &str) -> Result<Formula, StlError> {
    let toks = lex(src)?;
    let end = src.chars().count() + 1;
    let mut p = Parser { toks, pos: 0, end };
    if p.toks.is_empty() {
        return Err(p.error("a requirement"));
    }
    let f = p.formula()?;
    if p.pos < p.toks.len() {
        return Err(p.error("and, or, implies or the end of the requirement"));
    }
    Ok(f)
}
