//! The "traditional SMC" baseline: a model-based sliding-mode controller on the measured
//! states (docs/model.md §3; the paper does not define its baseline).
//!
//! `e = x1 − x1d`, `ė = x2 − ẋ1d`, `s = λ e + ė`,
//! `u = Ĵ (−λ ė + ẍ1d − f_nom(x) + r(s))` with the constant-rate law `r(s) = −k sign(s)`
//! by default, so that `ṡ = f − f_nom + r(s)`.

use crate::controller::{finish_u, ControlOutput, Controller, Measurement};
use crate::plant::SingleLink;
use crate::reaching::ReachingLaw;
use crate::real::Real;
use crate::reference::RefSample;
use crate::switching::Switching;

/// Model-based SMC with full state measurement.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClassicSmc<T> {
    /// λ > 0: surface slope.
    pub lambda: T,
    /// Reaching law (constant rate `k` by default).
    pub reaching: ReachingLaw<T>,
    /// σ(s) (sign by default).
    pub switching: Switching<T>,
    /// The nominal model: Ĵ and f_nom.
    pub model: SingleLink<T>,
    /// Optional |u| ≤ u_max.
    pub u_max: Option<T>,
}

impl<T: Real> ClassicSmc<T> {
    /// λ = 28, k = 2.6, sign, the textbook model as the nominal one.
    pub fn baseline() -> Self {
        Self {
            lambda: T::lit(28.0),
            reaching: ReachingLaw::Constant { eta: T::lit(2.6) },
            switching: Switching::Sign,
            model: SingleLink::textbook(),
            u_max: None,
        }
    }
}

impl<T: Real> Controller<T> for ClassicSmc<T> {
    type State = ();

    fn name(&self) -> &'static str {
        "SMC"
    }

    fn initial_state(&self) {}

    #[inline]
    fn output(&self, _x: &(), m: &Measurement<T>, r: &RefSample<T>) -> ControlOutput<T> {
        let e = m.y - r.r;
        let e_dot = m.q_dot - r.r_dot;
        let s = self.lambda * e + e_dot;
        let f_nom = self.model.f_of(m.y);
        let raw = self.model.j
            * (-self.lambda * e_dot + r.r_ddot - f_nom + self.reaching.rate(s, &self.switching));
        // No observer and no network: the estimate fields are NaN, not the measured states
        // or the nominal model under the estimates' names.
        let mut out = ControlOutput {
            s,
            y_tilde: T::nan(),
            x_hat: [T::nan(); 2],
            f_hat: T::nan(),
            g_hat: T::nan(),
            ..Default::default()
        };
        finish_u(&mut out, raw, self.u_max);
        out
    }

    #[inline]
    fn derivative(&self, _x: &(), _m: &Measurement<T>, _r: &RefSample<T>, _h: &ControlOutput<T>) {}

    /// No state, so nothing to read.
    fn derivative_reads_reference(&self) -> bool {
        false
    }
}
