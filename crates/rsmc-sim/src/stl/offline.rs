//! Robustness of a requirement on a whole sampled trace (discrete time, samples k = 0…n−1 at a
//! fixed period h):
//!
//! ```text
//! ρ(a ≤ b, k) = b_k − a_k      ρ(a ≥ b, k) = a_k − b_k      (< and > alike, on samples)
//! ρ(a == b, k) = −|a_k − b_k|  ρ(a != b, k) = |a_k − b_k|
//! ρ(¬φ) = −ρ(φ)   ρ(φ ∧ ψ) = min   ρ(φ ∨ ψ) = max   ρ(φ → ψ) = max(−ρ(φ), ρ(ψ))
//! ρ(□_[a,b] φ, k) = min { ρ(φ, j) : j ∈ [k + a/h, k + b/h], j < n }   (+∞ if none)
//! ρ(◇_[a,b] φ, k) = max { ρ(φ, j) : same j }                          (−∞ if none)
//! ρ(φ U_[a,b] ψ, k) = max over j of min(ρ(ψ, j), min { ρ(φ, i) : k ≤ i < j })
//! ```
//!
//! the semantics of rtamt's discrete-time offline monitor (samples past the trace's end count
//! as +∞ under □ and −∞ under ◇: a window cut by the end of the trace is judged on what it has).
//! Interval bounds are seconds and must be whole multiples of h. The caveat of sampling: the
//! robustness is that of the samples, not of the continuous signal between them.
//!
//! Bounded windows use monotone wedges (O(n) per operator whatever the window); `until` with
//! a bounded window is O(n · window).

use std::collections::VecDeque;

use super::ast::{Cmp, Formula, Interval, Term};
use super::parse::StlError;

/// The trace's signals by name, all of one length, sampled every `dt` seconds.
pub trait Signals {
    /// The samples of signal `name`, if the trace has it.
    fn signal(&self, name: &str) -> Option<&[f64]>;
    /// The names it has (for the message of an unknown one).
    fn names(&self) -> Vec<String>;
}

/// Named columns.
impl Signals for Vec<(String, Vec<f64>)> {
    fn signal(&self, name: &str) -> Option<&[f64]> {
        self.iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.as_slice())
    }
    fn names(&self) -> Vec<String> {
        self.iter().map(|(n, _)| n.clone()).collect()
    }
}

pub(super) fn whole(err: String) -> StlError {
    StlError {
        column: 0,
        token: String::new(),
        message: err,
    }
}

/// A bound of `x` seconds in sampling periods of `dt` seconds (a whole number, to 1e-6).
pub(super) fn periods(x: f64, dt: f64) -> Result<usize, StlError> {
    let k = x / dt;
    let r = k.round();
    if (k - r).abs() > 1e-6 * r.max(1.0) {
        return Err(whole(format!(
            "the bound {x} s is not a whole number of sampling periods ({dt} s); \
             allowed: multiples of the trace's period"
        )));
    }
    Ok(r as usize)
}

/// Samples of an interval: [a/h, b/h] (b = ∞: the rest of the trace).
fn samples_of(iv: &Interval, dt: f64, n: usize) -> Result<(usize, usize), StlError> {
    let a = periods(iv.a, dt)?;
    let b = if iv.b.is_infinite() {
        n.max(a)
    } else {
        periods(iv.b, dt)?
    };
    Ok((a, b))
}

/// min (or max, `max = true`) of x over [k + a, k + b] ∩ [0, n) for every k, ±∞ where
/// empty: a monotone wedge swept from the end. As k falls, indices enter at the window's low
/// end and leave at its high end; the wedge keeps, front (highest index, first to leave) to
/// back, the candidates in strictly improving order — one that is no better than a later-
/// leaving one can never be the answer again.
fn window(x: &[f64], a: usize, b: usize, max: bool) -> Vec<f64> {
    let n = x.len();
    let pad = if max {
        f64::NEG_INFINITY
    } else {
        f64::INFINITY
    };
    // `p` is no better than `q` (ties: the later-leaving one stays)
    let dominated = |p: f64, q: f64| if max { p <= q } else { p >= q };
    let mut out = vec![pad; n];
    let mut wedge: VecDeque<usize> = VecDeque::new();
    let mut lowest = n; // the lowest index that has entered
    for k in (0..n).rev() {
        let lo = k.saturating_add(a);
        if lo >= n {
            continue;
        }
        let hi = k.saturating_add(b).min(n - 1);
        while lowest > lo {
            lowest -= 1;
            if lowest > hi {
                continue;
            }
            while wedge.back().is_some_and(|&j| dominated(x[j], x[lowest])) {
                wedge.pop_back();
            }
            wedge.push_back(lowest);
        }
        while wedge.front().is_some_and(|&j| j > hi) {
            wedge.pop_front();
        }
        if let Some(&j) = wedge.front() {
            out[k] = x[j];
        }
    }
    out
}

fn term(t: &Term, sig: &dyn Signals, n: usize) -> Result<Vec<f64>, StlError> {
    let bin = |a: &Term, b: &Term, f: fn(f64, f64) -> f64| -> Result<Vec<f64>, StlError> {
        let (x, y) = (term(a, sig, n)?, term(b, sig, n)?);
        Ok(x.iter().zip(&y).map(|(p, q)| f(*p, *q)).collect())
    };
    Ok(match t {
        Term::Signal(s) => match sig.signal(s) {
            Some(v) if v.len() == n => v.to_vec(),
            Some(v) => {
                return Err(whole(format!(
                    "signal `{s}` has {} samples, the trace {n}",
                    v.len()
                )))
            }
            None => {
                return Err(whole(format!(
                    "unknown signal `{s}`; the trace has {}",
                    sig.names().join(", ")
                )))
            }
        },
        Term::Const(c) => vec![*c; n],
        Term::Neg(a) => term(a, sig, n)?.into_iter().map(|x| -x).collect(),
        Term::Abs(a) => term(a, sig, n)?.into_iter().map(f64::abs).collect(),
        Term::Add(a, b) => bin(a, b, |p, q| p + q)?,
        Term::Sub(a, b) => bin(a, b, |p, q| p - q)?,
        Term::Mul(a, b) => bin(a, b, |p, q| p * q)?,
        Term::Div(a, b) => bin(a, b, |p, q| p / q)?,
    })
}

fn rho(f: &Formula, sig: &dyn Signals, n: usize, dt: f64) -> Result<Vec<f64>, StlError> {
    let zip = |p: Vec<f64>, q: Vec<f64>, g: fn(f64, f64) -> f64| -> Vec<f64> {
        p.iter().zip(&q).map(|(a, b)| g(*a, *b)).collect()
    };
    Ok(match f {
        Formula::Cmp(op, a, b) => {
            let (x, y) = (term(a, sig, n)?, term(b, sig, n)?);
            let g: fn(f64, f64) -> f64 = match op {
                Cmp::Le => |x, y| y - x,
                Cmp::Ge => |x, y| x - y,
                Cmp::Eq => |x, y| -(x - y).abs(),
                Cmp::Ne => |x, y| (x - y).abs(),
            };
            zip(x, y, g)
        }
        Formula::Not(p) => rho(p, sig, n, dt)?.into_iter().map(|x| -x).collect(),
        Formula::And(p, q) => zip(rho(p, sig, n, dt)?, rho(q, sig, n, dt)?, f64::min),
        Formula::Or(p, q) => zip(rho(p, sig, n, dt)?, rho(q, sig, n, dt)?, f64::max),
        Formula::Implies(p, q) => zip(rho(p, sig, n, dt)?, rho(q, sig, n, dt)?, |a, b| (-a).max(b)),
        Formula::Always(iv, p) => {
            let (a, b) = samples_of(iv, dt, n)?;
            window(&rho(p, sig, n, dt)?, a, b, false)
        }
        Formula::Eventually(iv, p) => {
            let (a, b) = samples_of(iv, dt, n)?;
            window(&rho(p, sig, n, dt)?, a, b, true)
        }
        Formula::Until(iv, p, q) => {
            let (a, b) = samples_of(iv, dt, n)?;
            let (x, y) = (rho(p, sig, n, dt)?, rho(q, sig, n, dt)?);
            until(&x, &y, a, b)
        }
    })
}

/// ρ(φ U_[a,b] ψ, k) = max_{j ∈ [k+a, k+b], j < n} min(ψ_j, min_{k ≤ i < j} φ_i).
fn until(phi: &[f64], psi: &[f64], a: usize, b: usize) -> Vec<f64> {
    let n = phi.len();
    let mut out = vec![f64::NEG_INFINITY; n];
    if a == 0 && b >= n {
        // unbounded: ρ_k = max(ψ_k, min(φ_k, ρ_{k+1})), swept from the end
        let mut next = f64::NEG_INFINITY;
        for k in (0..n).rev() {
            next = psi[k].max(phi[k].min(next));
            out[k] = next;
        }
        return out;
    }
    for (k, o) in out.iter_mut().enumerate() {
        let mut before = f64::INFINITY; // min φ over [k, j)
        let mut best = f64::NEG_INFINITY;
        let last = k.saturating_add(b).min(n - 1);
        for j in k..=last {
            if j >= k + a {
                best = best.max(psi[j].min(before));
            }
            before = before.min(phi[j]);
        }
        *o = best;
    }
    out
}

/// The sampling period of time stamps `t` (seconds, increasing by one period each sample, to
/// 1e-6 of a period: time stamps written with 11 significant digits pass), or what is wrong;
/// a single sample has period 1.
pub fn period_of(t: &[f64]) -> Result<f64, StlError> {
    match t {
        [] => Err(whole("the trace has no samples".into())),
        [_] => Ok(1.0),
        [t0, t1, ..] => {
            let h = t1 - t0;
            if !(h.is_finite() && h > 0.0) {
                return Err(whole(format!(
                    "time stamps {t0}, {t1}: the period must be a finite number > 0"
                )));
            }
            for (k, pair) in t.windows(2).enumerate() {
                let d = pair[1] - pair[0];
                if (d - h).abs() > 1e-6 * h {
                    return Err(whole(format!(
                        "time stamps {} and {} (samples {k} and {}): the trace must be sampled \
                         every {h} s (discrete-time semantics)",
                        pair[0],
                        pair[1],
                        k + 1
                    )));
                }
            }
            Ok(h)
        }
    }
}

/// The robustness of `f` at every sample of a trace of `n` samples every `dt` seconds.
pub fn robustness(f: &Formula, sig: &dyn Signals, n: usize, dt: f64) -> Result<Vec<f64>, StlError> {
    if n == 0 {
        return Err(whole("the trace has no samples".into()));
    }
    if !(dt.is_finite() && dt > 0.0) {
        return Err(whole(format!(
            "sampling period {dt} s; allowed: a finite number > 0"
        )));
    }
    rho(f, sig, n, dt)
}
