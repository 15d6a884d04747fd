//! Reaching laws: the desired ṡ that the control law imposes on the sliding variable.
//!
//! * constant rate `ṡ = −η σ(s)`;
//! * exponential `ṡ = −η σ(s) − μ s` (eq. 35, with σ = tanh(s/α) this is the paper's eq. 38);
//! * power `ṡ = −η |s|^p σ(s) − μ s`, 0 < p < 1.
//!
//! The switching gain η can be adapted ([`EtaAdaptation`]), in the form of Plestan, Shtessel,
//! Brégeault & Poznyak, "New methodologies for adaptive sliding mode control", IJC 83(9),
//! 2010, eq. (9), with an upper bound added by projection:
//!
//! ```text
//! η̂̇ = γ |s| sign(|s| − ε)      for η_min < η̂ < η_max
//! ```
//!
//! η̂ grows while |s| is outside the band ε (a disturbance the gain cannot hold) and decays
//! inside it, so the gain stays as large as the disturbance needs and no larger; at a bound
//! the rate pointing out of [η_min, η_max] is cut off. (Huang, Kuo & Chang 2008's
//! `η̂̇ = |s|/γ` only grows; Plestan's decay inside the band is what keeps it from ratcheting
//! up on noise.)

use crate::real::Real;
use crate::switching::Switching;

/// A reaching law ṡ = r(s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ReachingLaw<T> {
    /// `ṡ = −η σ(s)`.
    Constant {
        /// η ≥ 0: switching gain.
        eta: T,
    },
    /// `ṡ = −η σ(s) − μ s` (eq. 35).
    Exponential {
        /// η ≥ 0: switching gain.
        eta: T,
        /// μ ≥ 0: proportional (exponential) rate.
        mu: T,
    },
    /// `ṡ = −η |s|^p σ(s) − μ s`.
    Power {
        /// η ≥ 0: switching gain.
        eta: T,
        /// μ ≥ 0: proportional rate (0 for the pure power law).
        mu: T,
        /// 0 < p < 1: the exponent.
        p: T,
    },
}

/// The adaptation of η (Plestan et al. 2010, eq. 9, bounded).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EtaAdaptation<T> {
    /// γ > 0: adaptation rate (1/s per unit of |s|).
    pub gamma: T,
    /// ε > 0: the band on |s| inside which η̂ decays.
    pub band: T,
    /// η_min ≥ 0: lower bound of η̂.
    pub eta_min: T,
    /// η_max ≥ η_min: upper bound of η̂.
    pub eta_max: T,
}

impl<T: Real> EtaAdaptation<T> {
    /// η̂̇ at sliding variable `s` and gain `eta_hat`, zero where it would leave the bounds.
    #[inline]
    pub fn rate(&self, s: T, eta_hat: T) -> T {
        let a = s.abs();
        let r = if a > self.band {
            self.gamma * a
        } else {
            -self.gamma * a
        };
        if (r > T::zero() && eta_hat >= self.eta_max) || (r < T::zero() && eta_hat <= self.eta_min)
        {
            T::zero()
        } else {
            r
        }
    }

    /// η̂ clamped into [η_min, η_max] (what a sample does before the law uses it).
    #[inline]
    pub fn clamp(&self, eta_hat: T) -> T {
        eta_hat.max(self.eta_min).min(self.eta_max)
    }
}

impl<T: Real> ReachingLaw<T> {
    /// η of the law.
    #[inline]
    pub fn eta(&self) -> T {
        match *self {
            ReachingLaw::Constant { eta }
            | ReachingLaw::Exponential { eta, .. }
            | ReachingLaw::Power { eta, .. } => eta,
        }
    }

    /// The same law with η replaced by `eta`.
    #[inline]
    pub fn with_eta(self, eta: T) -> Self {
        match self {
            ReachingLaw::Constant { .. } => ReachingLaw::Constant { eta },
            ReachingLaw::Exponential { mu, .. } => ReachingLaw::Exponential { eta, mu },
            ReachingLaw::Power { mu, p, .. } => ReachingLaw::Power { eta, mu, p },
        }
    }

    /// The desired ṡ for the current `s`, with the switching function σ. Always inlined: it
    /// sits on the law's path, and out of line it was baseline code called from the engine's
    /// AVX2 copy, with the caller's vector registers spilled around the call.
    #[inline(always)]
    pub fn rate(&self, s: T, sigma: &Switching<T>) -> T {
        match *self {
            ReachingLaw::Constant { eta } => -eta * sigma.apply(s),
            ReachingLaw::Exponential { eta, mu } => -eta * sigma.apply(s) - mu * s,
            ReachingLaw::Power { eta, mu, p } => -eta * s.abs().powf(p) * sigma.apply(s) - mu * s,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rates_by_hand() {
        let tanh = Switching::Tanh { width: 0.1f64 };
        // paper defaults η = 0.1, μ = 5, α = 0.1 at s = −2.8 (s(0) of the step case):
        // −0.1·tanh(−28) − 5·(−2.8) = 0.1·1 + 14 = 14.1 (tanh(−28) = −1 to 1e-24)
        let r = ReachingLaw::Exponential { eta: 0.1, mu: 5.0 }.rate(-2.8, &tanh);
        assert!((r - 14.1).abs() < 1e-12);
        let c = ReachingLaw::Constant { eta: 2.6f64 }.rate(0.5, &Switching::Sign);
        assert_eq!(c, -2.6);
        // power: −2·|0.25|^0.5·sign(0.25) − 1·0.25 = −1 − 0.25
        let p = ReachingLaw::Power {
            eta: 2.0f64,
            mu: 1.0,
            p: 0.5,
        }
        .rate(0.25, &Switching::Sign);
        assert!((p + 1.25).abs() < 1e-15);
    }

    #[test]
    fn eta_adaptation_grows_outside_the_band_and_stops_at_the_bounds() {
        let a = EtaAdaptation {
            gamma: 10.0f64,
            band: 0.01,
            eta_min: 0.1,
            eta_max: 5.0,
        };
        // outside the band: +γ|s|; inside: −γ|s|
        assert_eq!(a.rate(-0.5, 1.0), 5.0);
        assert_eq!(a.rate(0.005, 1.0), -0.05);
        // at the bounds the outward rate is cut
        assert_eq!(a.rate(0.5, 5.0), 0.0);
        assert_eq!(a.rate(0.005, 0.1), 0.0);
        assert_eq!(a.rate(0.005, 5.0), -0.05);
        assert_eq!(a.clamp(7.0), 5.0);
        assert_eq!(a.clamp(0.0), 0.1);
        let law = ReachingLaw::Exponential { eta: 0.1, mu: 5.0 };
        assert_eq!(law.with_eta(2.0).eta(), 2.0);
        assert_eq!(law.with_eta(0.1), law);
    }
}
