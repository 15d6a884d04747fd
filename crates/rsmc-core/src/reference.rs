//! Reference trajectories `x1d(t)` with their first and second derivatives.

use crate::real::Real;

/// A reference sample: `x1d`, `ẋ1d`, `ẍ1d`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RefSample<T> {
    /// x1d (rad).
    pub r: T,
    /// ẋ1d (rad/s).
    pub r_dot: T,
    /// ẍ1d (rad/s²).
    pub r_ddot: T,
}

/// A reference trajectory.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Reference<T> {
    /// `x1d = amplitude` for `t ≥ t0`, else 0 (derivatives zero: the ideal step the paper uses).
    Step {
        /// Step height (rad).
        amplitude: T,
        /// Step time (s).
        t0: T,
    },
    /// `x1d = offset + amplitude · sin(ω t + phase)`.
    Sine {
        /// Amplitude (rad).
        amplitude: T,
        /// ω (rad/s).
        omega: T,
        /// Phase (rad).
        phase: T,
        /// Offset (rad).
        offset: T,
    },
    /// A smooth step: the quintic `A (10τ³ − 15τ⁴ + 6τ⁵)`, `τ = (t − t0)/T` clamped to [0, 1],
    /// with zero velocity and acceleration at both ends.
    QuinticStep {
        /// Final height (rad).
        amplitude: T,
        /// Start time (s).
        t0: T,
        /// Transition time T > 0 (s).
        duration: T,
    },
}

impl<T: Real> RefSample<T> {
    /// The sine reference's sample from sin and cos of its argument ωt + φ
    /// ([`Reference::Sine`]).
    #[inline(always)]
    pub fn of_sine(amplitude: T, omega: T, offset: T, sn: T, cs: T) -> Self {
        RefSample {
            r: offset + amplitude * sn,
            r_dot: amplitude * omega * cs,
            r_ddot: -amplitude * omega * omega * sn,
        }
    }
}

impl<T: Real> Reference<T> {
    /// Samples the reference at time `t`.
    #[inline]
    pub fn sample(&self, t: T) -> RefSample<T> {
        self.sample_with(t, |x| x.sin_cos())
    }

    /// [`Self::sample`] with a sine's sin and cos of ωt + φ from `sin_cos` (the batched
    /// engine's lane maths; the platform's in [`Self::sample`]).
    #[inline(always)]
    pub fn sample_with(&self, t: T, sin_cos: impl Fn(T) -> (T, T)) -> RefSample<T> {
        match *self {
            Reference::Step { amplitude, t0 } => RefSample {
                r: if t >= t0 { amplitude } else { T::zero() },
                r_dot: T::zero(),
                r_ddot: T::zero(),
            },
            Reference::Sine {
                amplitude,
                omega,
                phase,
                offset,
            } => {
                let (sn, cs) = sin_cos(omega * t + phase);
                RefSample::of_sine(amplitude, omega, offset, sn, cs)
            }
            Reference::QuinticStep {
                amplitude,
                t0,
                duration,
            } => {
                let tau = ((t - t0) / duration).max(T::zero()).min(T::one());
                let inside = t > t0 && t < t0 + duration;
                let (t2, t3) = (tau * tau, tau * tau * tau);
                let l = T::lit;
                let r = amplitude * t3 * (l(10.0) - l(15.0) * tau + l(6.0) * t2);
                let (r_dot, r_ddot) = if inside {
                    (
                        amplitude * l(30.0) * t2 * (T::one() - tau) * (T::one() - tau) / duration,
                        amplitude * l(60.0) * tau * (T::one() - tau) * (T::one() - l(2.0) * tau)
                            / (duration * duration),
                    )
                } else {
                    (T::zero(), T::zero())
                };
                RefSample { r, r_dot, r_ddot }
            }
        }
    }

    /// The value the reference settles at (for step metrics), if it has one.
    pub fn final_value(&self) -> Option<T> {
        match *self {
            Reference::Step { amplitude, .. } | Reference::QuinticStep { amplitude, .. } => {
                Some(amplitude)
            }
            Reference::Sine { .. } => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivatives_match_finite_differences() {
        let refs = [
            Reference::Sine {
                amplitude: 1.0f64,
                omega: 2.0,
                phase: 0.3,
                offset: 0.1,
            },
            Reference::QuinticStep {
                amplitude: 0.1,
                t0: 0.2,
                duration: 1.0,
            },
        ];
        let h = 1e-5;
        for rf in refs {
            for k in 0..40 {
                let t = 0.05 + 0.031 * k as f64;
                let (a, b, c) = (rf.sample(t - h), rf.sample(t), rf.sample(t + h));
                let d1 = (c.r - a.r) / (2.0 * h);
                let d2 = (c.r_dot - a.r_dot) / (2.0 * h);
                assert!((d1 - b.r_dot).abs() < 1e-7, "{rf:?} t={t}");
                assert!((d2 - b.r_ddot).abs() < 1e-5, "{rf:?} t={t}");
            }
        }
    }

    #[test]
    fn quintic_ends() {
        let q = Reference::QuinticStep {
            amplitude: 0.1f64,
            t0: 0.0,
            duration: 2.0,
        };
        assert_eq!(q.sample(0.0).r, 0.0);
        assert!((q.sample(1.0).r - 0.05).abs() < 1e-15);
        assert_eq!(q.sample(2.0).r, 0.1);
        assert_eq!(q.sample(5.0).r_dot, 0.0);
    }
}
