//! PID with a first-order derivative filter and back-calculation anti-windup: the industry
//! baseline.
//!
//! ```text
//! e  = x1d − y
//! u  = Kp e + I + D
//! İ  = Ki e + Kt (u_sat − u)            (back-calculation; Kt = 0 disables it)
//! D  = Kd (X − z)/τ,  ż = (X − z)/τ     (Kd s/(τ s + 1) applied to X)
//! ```
//! with `X = e` (derivative on error) or `X = −y` (derivative on measurement: no kick at a
//! reference step).

use crate::controller::{finish_u, ControlOutput, Controller, Measurement};
use crate::real::Real;
use crate::reference::RefSample;

/// PID gains and options.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pid<T> {
    /// Kp ≥ 0 (N·m/rad).
    pub kp: T,
    /// Ki ≥ 0 (N·m/(rad·s)).
    pub ki: T,
    /// Kd ≥ 0 (N·m·s/rad).
    pub kd: T,
    /// τ > 0: derivative filter time constant (s).
    pub tau: T,
    /// Kt ≥ 0: anti-windup back-calculation gain (1/s).
    pub kt: T,
    /// Differentiate −y instead of e.
    pub derivative_on_measurement: bool,
    /// Optional |u| ≤ u_max.
    pub u_max: Option<T>,
}

/// PID state: `[I, z]`.
pub type PidState<T> = [T; 2];

impl<T: Real> Pid<T> {
    /// A PID tuned for the single-link robot with J = 0.5 (our choice, not the paper's):
    /// closed-loop poles near 10 rad/s, τ = 2 ms, Kt = 10/s, derivative on measurement.
    pub fn baseline() -> Self {
        Self {
            kp: T::lit(80.0),
            ki: T::lit(100.0),
            kd: T::lit(10.0),
            tau: T::lit(0.002),
            kt: T::lit(10.0),
            derivative_on_measurement: true,
            u_max: None,
        }
    }

    #[inline]
    fn x_of(&self, m: &Measurement<T>, r: &RefSample<T>) -> T {
        if self.derivative_on_measurement {
            -m.y
        } else {
            r.r - m.y
        }
    }
}

impl<T: Real> Controller<T> for Pid<T> {
    type State = PidState<T>;

    fn name(&self) -> &'static str {
        "PID"
    }

    fn initial_state(&self) -> PidState<T> {
        [T::zero(); 2]
    }

    #[inline]
    fn output(&self, x: &PidState<T>, m: &Measurement<T>, r: &RefSample<T>) -> ControlOutput<T> {
        let e = r.r - m.y;
        let d = self.kd * (self.x_of(m, r) - x[1]) / self.tau;
        // No sliding variable, observer or network: those fields are NaN.
        let mut out = ControlOutput {
            s: T::nan(),
            y_tilde: T::nan(),
            x_hat: [T::nan(); 2],
            f_hat: T::nan(),
            g_hat: T::nan(),
            ..Default::default()
        };
        finish_u(&mut out, self.kp * e + x[0] + d, self.u_max);
        out
    }

    #[inline]
    fn derivative(
        &self,
        x: &PidState<T>,
        m: &Measurement<T>,
        r: &RefSample<T>,
        held: &ControlOutput<T>,
    ) -> PidState<T> {
        let e = r.r - m.y;
        [
            self.ki * e + self.kt * (held.u - held.u_command),
            (self.x_of(m, r) - x[1]) / self.tau,
        ]
    }
}
