//! Reaching laws: the desired ṡ that the control law imposes on the sliding variable.
//!
//! * constant rate `ṡ = −η σ(s)`;
//! * exponential `ṡ = −η σ(s) − μ s` (eq. 35, with σ = tanh(s/α) this is the paper's eq. 38);
//! * power `ṡ = −η |s|^p σ(s) − μ s`, 0 < p < 1.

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

impl<T: Real> ReachingLaw<T> {
    /// The desired ṡ for the current `s`, with the switching function σ.
    #[inline]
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
}
