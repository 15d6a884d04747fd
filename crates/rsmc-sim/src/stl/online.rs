//! Robustness as a run goes: a streaming monitor that takes one sample at a time and keeps
//! only what its windows need, so a run of any length is monitored in bounded memory.
//!
//! The formula is compiled into a tree of nodes, each producing its sub-formula's robustness
//! ρ(k) in sample order, as soon as the samples it depends on have arrived (samples are worked
//! in blocks of [`BLOCK`], so the tree's dispatch is paid per block, not per sample):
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
    /// |signal| (the commonest term, kept flat).
    AbsSig(usize),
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
        Term::Abs(a) => match term_of(a, names) {
            T::Sig(i) => T::AbsSig(i),
            other => T::Abs(Box::new(other)),
        },
        Term::Add(p, q) => T::Add(b(p), b(q)),
        Term::Sub(p, q) => T::Sub(b(p), b(q)),
        Term::Mul(p, q) => T::Mul(b(p), b(q)),
        Term::Div(p, q) => T::Div(b(p), b(q)),
    }
}

/// A term's values over a block: the first `n` values of each signal's column.
fn eval_block(t: &T, cols: &[Vec<f64>], n: usize) -> Vec<f64> {
    let bin = |p: &T, q: &T, f: fn(f64, f64) -> f64| -> Vec<f64> {
        let (x, y) = (eval_block(p, cols, n), eval_block(q, cols, n));
        x.iter().zip(&y).map(|(&a, &b)| f(a, b)).collect()
    };
    match t {
        T::Sig(i) => cols[*i][..n].to_vec(),
        T::AbsSig(i) => cols[*i][..n].iter().map(|x| x.abs()).collect(),
        T::Const(c) => vec![*c; n],
        T::Neg(a) => eval_block(a, cols, n).into_iter().map(|x| -x).collect(),
        T::Abs(a) => eval_block(a, cols, n).into_iter().map(f64::abs).collect(),
        T::Add(p, q) => bin(p, q, |a, b| a + b),
        T::Sub(p, q) => bin(p, q, |a, b| a - b),
        T::Mul(p, q) => bin(p, q, |a, b| a * b),
        T::Div(p, q) => bin(p, q, |a, b| a / b),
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

/// One node of the compiled formula. While samples stream in, a node emits at most one value
/// per sample (its ρ(k) in order, k rising), so [`Node::push`] returns an `Option`; at the
/// end of the trace [`Node::finish`] emits what is still owed.
#[derive(Clone, Debug)]
enum Node {
    /// A comparison; `once`: only sample 0 is wanted.
    Pred {
        op: Cmp,
        a: T,
        b: T,
        once: bool,
        seen: usize,
    },
    Not(Box<Node>),
    /// A connective; the queues hold the values of the operand that is ahead (the other waits
    /// for a window's samples).
    Bin {
        kind: Bool,
        p: Box<Node>,
        q: Box<Node>,
        qp: VecDeque<f64>,
        qq: VecDeque<f64>,
    },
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
    /// `until[a,b]`, b finite, for every k: the (φ, ψ) pairs from index `next` on.
    Until {
        a: usize,
        b: usize,
        p: Box<Node>,
        q: Box<Node>,
        qp: VecDeque<f64>,
        qq: VecDeque<f64>,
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
        qp: VecDeque<f64>,
        qq: VecDeque<f64>,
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

/// Compiles `f`; `once`: only ρ(0) is wanted of it.
fn compile(f: &Formula, names: &[String], dt: f64, once: bool) -> Result<Box<Node>, StlError> {
    let unbounded = |op: &str| {
        whole(format!(
            "an unbounded `{op}` inside a temporal operator cannot be monitored in bounded \
             memory; give it an upper bound ({op}[a,b]) or check the trace offline"
        ))
    };
    Ok(Box::new(match f {
        Formula::Cmp(op, a, b) => Node::Pred {
            op: *op,
            a: term_of(a, names),
            b: term_of(b, names),
            once,
            seen: 0,
        },
        Formula::Not(p) => Node::Not(compile(p, names, dt, once)?),
        Formula::And(p, q) | Formula::Or(p, q) | Formula::Implies(p, q) => Node::Bin {
            kind: match f {
                Formula::And(..) => Bool::And,
                Formula::Or(..) => Bool::Or,
                _ => Bool::Implies,
            },
            p: compile(p, names, dt, once)?,
            q: compile(q, names, dt, once)?,
            qp: VecDeque::new(),
            qq: VecDeque::new(),
        },
        Formula::Always(iv, p) | Formula::Eventually(iv, p) => {
            let max = matches!(f, Formula::Eventually(..));
            let (a, b) = bounds(iv, dt)?;
            let child = compile(p, names, dt, false)?;
            if once {
                Node::Agg {
                    max,
                    a,
                    b,
                    child,
                    acc: pad(max),
                    seen: 0,
                }
            } else if b == usize::MAX {
                return Err(unbounded(if max { "eventually" } else { "always" }));
            } else {
                Node::Window {
                    max,
                    a,
                    b,
                    child,
                    wedge: VecDeque::new(),
                    seen: 0,
                    next: 0,
                }
            }
        }
        Formula::Until(iv, p, q) => {
            let (a, b) = bounds(iv, dt)?;
            let (p, q) = (compile(p, names, dt, false)?, compile(q, names, dt, false)?);
            let (qp, qq) = (VecDeque::new(), VecDeque::new());
            if once {
                Node::UntilAt0 {
                    a,
                    b,
                    p,
                    q,
                    qp,
                    qq,
                    before: f64::INFINITY,
                    best: f64::NEG_INFINITY,
                    seen: 0,
                }
            } else if b == usize::MAX {
                return Err(unbounded("until"));
            } else {
                Node::Until {
                    a,
                    b,
                    p,
                    q,
                    qp,
                    qq,
                    buf: VecDeque::new(),
                    seen: 0,
                    next: 0,
                }
            }
        }
    }))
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

fn combine(kind: Bool, x: f64, y: f64) -> f64 {
    match kind {
        Bool::And => x.min(y),
        Bool::Or => x.max(y),
        Bool::Implies => (-x).max(y),
    }
}

/// Both operands of an `until` take the block; their values join their queues.
fn queue_operands(
    p: &mut Node,
    q: &mut Node,
    cols: &[Vec<f64>],
    n: usize,
    qp: &mut VecDeque<f64>,
    qq: &mut VecDeque<f64>,
    pool: &mut Vec<Vec<f64>>,
) {
    for (node, queue) in [(p, qp), (q, qq)] {
        let mut v = pool.pop().unwrap_or_default();
        node.push_block(cols, n, &mut v, pool);
        queue.extend(v.iter().copied());
        give(pool, v);
    }
}

/// A block's buffer back to the pool (cleared, its capacity kept).
fn give(pool: &mut Vec<Vec<f64>>, mut v: Vec<f64>) {
    v.clear();
    pool.push(v);
}

/// Every pair both operands have (the rest waits in its queue).
fn drain_pairs(qp: &mut VecDeque<f64>, qq: &mut VecDeque<f64>) -> Vec<(f64, f64)> {
    let n = qp.len().min(qq.len());
    qp.drain(..n).zip(qq.drain(..n)).collect()
}

/// A window's operand value j enters the wedge; ρ(j − b) is due.
fn window_take(
    max: bool,
    a: usize,
    b: usize,
    v: f64,
    wedge: &mut VecDeque<(usize, f64)>,
    seen: &mut usize,
    next: &mut usize,
) -> Option<f64> {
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
        *next = k + 1;
        Some(wedge_at(wedge, k + a, max))
    } else {
        None
    }
}

/// A bounded until's pair j enters the buffer; ρ(j − b) is due, and pair j − b leaves.
fn until_take(
    a: usize,
    b: usize,
    pair: (f64, f64),
    buf: &mut VecDeque<(f64, f64)>,
    seen: &mut usize,
    next: &mut usize,
) -> Option<f64> {
    buf.push_back(pair);
    let j = *seen;
    *seen += 1;
    if j >= b {
        let v = until_at(buf, a, b);
        buf.pop_front();
        *next = j - b + 1;
        Some(v)
    } else {
        None
    }
}

/// Pair j of an until at sample 0.
fn until0_take(
    a: usize,
    b: usize,
    (phi, psi): (f64, f64),
    before: &mut f64,
    best: &mut f64,
    seen: &mut usize,
) {
    let j = *seen;
    *seen += 1;
    if j <= b {
        if j >= a {
            *best = best.max(psi.min(*before));
        }
        *before = before.min(phi);
    }
}

impl Node {
    /// Takes a block of `n` samples (`cols[i]`: signal i's values; every node sees every
    /// sample) and appends the values that became due, in order, to `out`. Working a block at
    /// a time keeps the dispatch of the tree out of the per-sample loop; the values are those
    /// of one sample at a time.
    fn push_block(
        &mut self,
        cols: &[Vec<f64>],
        n: usize,
        out: &mut Vec<f64>,
        pool: &mut Vec<Vec<f64>>,
    ) {
        match self {
            Node::Pred {
                op,
                a,
                b,
                once,
                seen,
            } => {
                let take = if *once { n.min(1 - (*seen).min(1)) } else { n };
                if take > 0 {
                    match (&*a, &*b) {
                        // the common forms, without a block of temporaries
                        (T::Sig(i), T::Const(c)) => {
                            out.extend(cols[*i][..take].iter().map(|&x| cmp(*op, x, *c)))
                        }
                        (T::AbsSig(i), T::Const(c)) => {
                            out.extend(cols[*i][..take].iter().map(|&x| cmp(*op, x.abs(), *c)))
                        }
                        (T::Const(c), T::Sig(i)) => {
                            out.extend(cols[*i][..take].iter().map(|&y| cmp(*op, *c, y)))
                        }
                        (T::Const(c), T::AbsSig(i)) => {
                            out.extend(cols[*i][..take].iter().map(|&y| cmp(*op, *c, y.abs())))
                        }
                        _ => {
                            let (x, y) = (eval_block(a, cols, take), eval_block(b, cols, take));
                            out.extend(x.iter().zip(&y).map(|(&x, &y)| cmp(*op, x, y)));
                        }
                    }
                }
                *seen += n;
            }
            Node::Not(p) => {
                let start = out.len();
                p.push_block(cols, n, out, pool);
                for v in &mut out[start..] {
                    *v = -*v;
                }
            }
            Node::Bin { kind, p, q, qp, qq } => {
                let mut u = pool.pop().unwrap_or_default();
                p.push_block(cols, n, &mut u, pool);
                let mut v = pool.pop().unwrap_or_default();
                q.push_block(cols, n, &mut v, pool);
                if qp.is_empty() && qq.is_empty() && u.len() == v.len() {
                    out.extend(u.iter().zip(&v).map(|(&x, &y)| combine(*kind, x, y)));
                } else {
                    qp.extend(u.iter().copied());
                    qq.extend(v.iter().copied());
                    let m = qp.len().min(qq.len());
                    out.extend(
                        qp.drain(..m)
                            .zip(qq.drain(..m))
                            .map(|(x, y)| combine(*kind, x, y)),
                    );
                }
                give(pool, u);
                give(pool, v);
            }
            Node::Window {
                max,
                a,
                b,
                child,
                wedge,
                seen,
                next,
            } => {
                let mut v = pool.pop().unwrap_or_default();
                child.push_block(cols, n, &mut v, pool);
                for &x in &v {
                    if let Some(r) = window_take(*max, *a, *b, x, wedge, seen, next) {
                        out.push(r);
                    }
                }
                give(pool, v);
            }
            Node::Agg {
                max,
                a,
                b,
                child,
                acc,
                seen,
            } => {
                let mut v = pool.pop().unwrap_or_default();
                child.push_block(cols, n, &mut v, pool);
                // the child's values j = seen, seen + 1, …: those in [a, b] count
                let lo = (*a).saturating_sub(*seen).min(v.len());
                let hi = if *b >= *seen {
                    (*b - *seen).saturating_add(1).min(v.len())
                } else {
                    0
                };
                if lo < hi {
                    *acc = v[lo..hi].iter().fold(*acc, |acc, &x| better(*max, x, acc));
                }
                *seen += v.len();
                give(pool, v);
            }
            Node::Until {
                a,
                b,
                p,
                q,
                qp,
                qq,
                buf,
                seen,
                next,
            } => {
                queue_operands(p, q, cols, n, qp, qq, pool);
                for pair in drain_pairs(qp, qq) {
                    if let Some(r) = until_take(*a, *b, pair, buf, seen, next) {
                        out.push(r);
                    }
                }
            }
            Node::UntilAt0 {
                a,
                b,
                p,
                q,
                qp,
                qq,
                before,
                best,
                seen,
            } => {
                queue_operands(p, q, cols, n, qp, qq, pool);
                for pair in drain_pairs(qp, qq) {
                    until0_take(*a, *b, pair, before, best, seen);
                }
            }
        }
    }

    /// The trace ended after `n` samples: the values still owed, in order.
    fn finish(&mut self, n: usize) -> Vec<f64> {
        match self {
            Node::Pred { .. } => Vec::new(),
            Node::Not(p) => p.finish(n).into_iter().map(|v| -v).collect(),
            Node::Bin { kind, p, q, qp, qq } => {
                qp.extend(p.finish(n));
                qq.extend(q.finish(n));
                drain_pairs(qp, qq)
                    .into_iter()
                    .map(|(u, v)| combine(*kind, u, v))
                    .collect()
            }
            Node::Window {
                max,
                a,
                b,
                child,
                wedge,
                seen,
                next,
            } => {
                let mut out: Vec<f64> = child
                    .finish(n)
                    .into_iter()
                    .filter_map(|v| window_take(*max, *a, *b, v, wedge, seen, next))
                    .collect();
                for k in *next..n {
                    out.push(wedge_at(wedge, k.saturating_add(*a), *max));
                }
                *next = n;
                out
            }
            Node::Agg {
                max,
                a,
                b,
                child,
                acc,
                seen,
            } => {
                for v in child.finish(n) {
                    if *seen >= *a && *seen <= *b {
                        *acc = better(*max, v, *acc);
                    }
                    *seen += 1;
                }
                vec![*acc]
            }
            Node::Until {
                a,
                b,
                p,
                q,
                qp,
                qq,
                buf,
                seen,
                next,
            } => {
                qp.extend(p.finish(n));
                qq.extend(q.finish(n));
                let mut out: Vec<f64> = drain_pairs(qp, qq)
                    .into_iter()
                    .filter_map(|pair| until_take(*a, *b, pair, buf, seen, next))
                    .collect();
                for _ in *next..n {
                    out.push(until_at(buf, *a, *b));
                    buf.pop_front();
                }
                *next = n;
                out
            }
            Node::UntilAt0 {
                a,
                b,
                p,
                q,
                qp,
                qq,
                before,
                best,
                seen,
            } => {
                qp.extend(p.finish(n));
                qq.extend(q.finish(n));
                for pair in drain_pairs(qp, qq) {
                    until0_take(*a, *b, pair, before, best, seen);
                }
                vec![*best]
            }
        }
    }

    /// Values this node and its operands hold (the monitor's memory).
    fn held(&self) -> usize {
        match self {
            Node::Pred { .. } => 0,
            Node::Not(p) => p.held(),
            Node::Bin { p, q, qp, qq, .. } => p.held() + q.held() + qp.len() + qq.len(),
            Node::Window { child, wedge, .. } => child.held() + wedge.len(),
            Node::Agg { child, .. } => child.held() + 1,
            Node::Until {
                p, q, qp, qq, buf, ..
            } => p.held() + q.held() + qp.len() + qq.len() + 2 * buf.len(),
            Node::UntilAt0 { p, q, qp, qq, .. } => p.held() + q.held() + qp.len() + qq.len() + 2,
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

/// Samples gathered before the tree works them as one block.
pub const BLOCK: usize = 64;

/// A streaming monitor of one requirement.
#[derive(Clone, Debug)]
pub struct Monitor {
    root: Box<Node>,
    signals: Vec<String>,
    n: usize,
    every: bool,
    out: Vec<f64>,
    /// Samples not yet worked, a column per signal (at most [`BLOCK`]).
    block: Vec<Vec<f64>>,
    filled: usize,
    /// Buffers of the nodes' block values, reused from block to block.
    pool: Vec<Vec<f64>>,
    due: Vec<f64>,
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
        let block = vec![Vec::with_capacity(BLOCK); signals.len()];
        Ok(Monitor {
            root,
            signals,
            n: 0,
            every,
            out: Vec::new(),
            block,
            filled: 0,
            pool: Vec::new(),
            due: Vec::new(),
        })
    }

    /// The signals a sample carries, in the order [`Monitor::push`] takes them.
    pub fn signals(&self) -> &[String] {
        &self.signals
    }

    /// The next sample: the value of each of [`Monitor::signals`], in that order.
    pub fn push(&mut self, x: &[f64]) {
        debug_assert_eq!(x.len(), self.signals.len());
        for (col, &v) in self.block.iter_mut().zip(x) {
            col.push(v);
        }
        self.n += 1;
        self.filled += 1;
        if self.filled == BLOCK {
            self.work();
        }
    }

    /// Works the gathered block through the tree.
    fn work(&mut self) {
        if self.filled == 0 {
            return;
        }
        self.due.clear();
        self.root
            .push_block(&self.block, self.filled, &mut self.due, &mut self.pool);
        // the ρ(0) monitor's root emits its one value when it is due (at once, or at the end)
        if self.every || self.out.is_empty() {
            self.out.extend(self.due.iter().copied());
        }
        for col in &mut self.block {
            col.clear();
        }
        self.filled = 0;
    }

    /// Samples taken so far.
    pub fn samples(&self) -> usize {
        self.n
    }

    /// Values held now (bounded by the windows, whatever the trace's length).
    pub fn held(&self) -> usize {
        self.root.held() + self.filled * self.signals.len()
    }

    /// Ends the trace: ρ at every sample ([`Monitor::at_every_sample`]) or ρ(0) alone
    /// ([`Monitor::new`]).
    pub fn finish(mut self) -> Result<Vec<f64>, StlError> {
        if self.n == 0 {
            return Err(whole("the trace has no samples".into()));
        }
        self.work();
        let rest = self.root.finish(self.n);
        self.out.extend(rest);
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
