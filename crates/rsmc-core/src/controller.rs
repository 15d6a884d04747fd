//! The controller interface shared by every control law, and the firmware wrapper
//! [`Sampled`].
//!
//! A controller is a continuous-time system with its own state (the observer, a PID
//! integrator, or nothing). It exposes
//! * [`Controller::output`]: the control law at a sample — `u` and the values to hold
//!   (zero-order hold) until the next sample, e.g. σ(ỹ);
//! * [`Controller::derivative`]: the state derivative with those values held — what a
//!   continuous simulation integrates together with the plant;
//! * [`Controller::step`]: output and then one discrete update of its own state over `dt`
//!   with the measurement held — the call a firmware loop makes at every tick.

use crate::ode::{rk4_step_with_k1, OdeState};
use crate::real::{finite_or_zero, Real};
use crate::reference::RefSample;

/// What the controller measures at a sample.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Measurement<T> {
    /// y: the measured joint angle (rad), with whatever sensor noise the scenario adds.
    pub y: T,
    /// The measured joint rate (rad/s). Used only by full-state controllers (classic SMC);
    /// the observer-based controller never reads it.
    pub q_dot: T,
}

/// The result of the control law at one sample, with diagnostics.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ControlOutput<T> {
    /// The control torque u (N·m), finite and saturated to `u_max` where one is set.
    pub u: T,
    /// The command before saturation (finite).
    pub u_command: T,
    /// The sliding variable s (eq. 28); NaN for the PID, which has none.
    pub s: T,
    /// ỹ = y − x̂1; NaN for controllers without an observer.
    pub y_tilde: T,
    /// σ(ỹ): the robust term's switch, held until the next sample.
    pub sigma_y: T,
    /// x̂; NaN for controllers without an observer.
    pub x_hat: [T; 2],
    /// f̂ = Ŵ1ᵀh; NaN for controllers without a network.
    pub f_hat: T,
    /// ĝ = Ŵ2ᵀh before the floor; NaN for controllers without a network.
    pub g_hat: T,
    /// ĝ was at its floor: the law divided by g_min instead of ĝ, or the projection moved Ŵ2
    /// back onto ĝ = g_min at this sample.
    pub g_floor_active: bool,
    /// `u_command` exceeded `u_max`.
    pub saturated: bool,
    /// The law produced a non-finite number that was replaced by a finite one.
    pub nonfinite: bool,
}

/// The adaptive part of a controller's state, for long-run diagnostics (the soak study).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Adaptation<T> {
    /// ‖Ŵ − W⁰‖: the distance of the stacked weights [Ŵ1; Ŵ2] from their prior (the initial
    /// weights); NaN for controllers without a network.
    pub weight_drift: T,
    /// η̂, the reaching law's switching gain as adapted; NaN where there is none.
    pub eta_hat: T,
}

/// A feedback controller `u = k(x_c, y, r)` with continuous state `x_c`.
pub trait Controller<T: Real> {
    /// The controller's continuous state.
    type State: OdeState<T>;

    /// A short name for tables and plots.
    fn name(&self) -> &'static str;

    /// The state at t = 0.
    fn initial_state(&self) -> Self::State;

    /// The adaptive part of state `x` (NaN for controllers that do not adapt).
    fn adaptation(&self, _x: &Self::State) -> Adaptation<T> {
        Adaptation {
            weight_drift: T::nan(),
            eta_hat: T::nan(),
        }
    }

    /// The control law at a sample. The result's `u` is always finite.
    fn output(&self, x: &Self::State, m: &Measurement<T>, r: &RefSample<T>) -> ControlOutput<T>;

    /// `ẋ_c` with `held` (the output of the last sample: u, σ(ỹ)) kept constant.
    fn derivative(
        &self,
        x: &Self::State,
        m: &Measurement<T>,
        r: &RefSample<T>,
        held: &ControlOutput<T>,
    ) -> Self::State;

    /// Whether [`Self::derivative`] reads its reference sample `r`. Where it does not, the
    /// inputs of [`crate::closed_loop_rk4_step`] need not sample the reference at the later
    /// stages' times (the simulator's do not, as its batched kernel does not): the state's bits
    /// are the same whatever `r` is passed. `true` unless the controller says otherwise.
    fn derivative_reads_reference(&self) -> bool {
        true
    }

    /// The output and the derivative at the same state and measurement — the first stage of
    /// an integration step. Controllers override it to share work between the two (the RSMC
    /// evaluates h(x̂) once).
    #[inline]
    fn output_and_derivative(
        &self,
        x: &Self::State,
        m: &Measurement<T>,
        r: &RefSample<T>,
    ) -> (ControlOutput<T>, Self::State) {
        let out = self.output(x, m, r);
        let d = self.derivative(x, m, r, &out);
        (out, d)
    }

    /// The start of an integration step: projects `x` back onto its admissible set (the RSMC
    /// keeps ĝ(x̂) ≥ g_min), then evaluates the law and the first-stage derivative. What the
    /// simulator and [`Self::step`] call at every sample.
    #[inline]
    fn begin_step(
        &self,
        x: &mut Self::State,
        m: &Measurement<T>,
        r: &RefSample<T>,
    ) -> (ControlOutput<T>, Self::State) {
        self.output_and_derivative(x, m, r)
    }

    /// Firmware update: computes the output from `x`, then advances `x` over `dt` with `m`,
    /// `r` and the output held (forward Euler or RK4).
    #[inline]
    fn step(
        &self,
        x: &mut Self::State,
        m: &Measurement<T>,
        r: &RefSample<T>,
        dt: T,
        method: Discretization,
    ) -> ControlOutput<T> {
        let (out, k1) = self.begin_step(x, m, r);
        *x = match method {
            Discretization::Euler => x.axpy(dt, &k1),
            Discretization::Rk4 => rk4_step_with_k1(
                |_t: T, s: &Self::State| self.derivative(s, m, r, &out),
                T::zero(),
                x,
                dt,
                &k1,
            ),
        };
        out
    }
}

/// How [`Controller::step`] discretises the controller's own dynamics over one tick.
///
/// Forward Euler is the default: it is the discrete-time observer driven by consistent
/// samples (x̂_k against y_k). RK4 with the sample held evaluates its later stages against a
/// measurement that is up to one period old, which biases ỹ by about −q̇·dt/2 and makes the
/// loop lag: on the paper's step case at 1 kHz the rise time grows by 26 % with RK4 and by
/// 0.2 % with Euler, against the continuous-time loop (`rsmc-sim` tests `solvers.rs`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Discretization {
    /// Forward Euler (1 derivative evaluation).
    #[default]
    Euler,
    /// Classical RK4 with the measurement held (4 derivative evaluations).
    Rk4,
}

/// A controller with its state and tick period: the object a firmware loop owns.
///
/// ```
/// use rsmc_core::{Measurement, RefSample, RsmcNq, Sampled};
/// let mut ctl = Sampled::new(RsmcNq::<f32, 7>::paper(0.5), 1e-3);
/// let out = ctl.tick(&Measurement { y: 0.0, q_dot: 0.0 }, &RefSample { r: 0.1, ..Default::default() });
/// assert!(out.u.is_finite());
/// ```
#[derive(Clone, Copy, Debug)]
pub struct Sampled<T: Real, C: Controller<T>> {
    /// The control law.
    pub controller: C,
    /// Its state.
    pub state: C::State,
    /// Tick period (s).
    pub dt: T,
    /// Discretisation of the controller dynamics.
    pub method: Discretization,
}

impl<T: Real, C: Controller<T>> Sampled<T, C> {
    /// Wraps `controller` at its initial state with period `dt` and forward Euler.
    pub fn new(controller: C, dt: T) -> Self {
        let state = controller.initial_state();
        Self {
            controller,
            state,
            dt,
            method: Discretization::Euler,
        }
    }

    /// One tick: returns the torque to apply until the next tick.
    #[inline]
    pub fn tick(&mut self, m: &Measurement<T>, r: &RefSample<T>) -> ControlOutput<T> {
        self.controller
            .step(&mut self.state, m, r, self.dt, self.method)
    }

    /// Back to the initial state.
    pub fn reset(&mut self) {
        self.state = self.controller.initial_state();
    }
}

/// Makes `u` finite and applies the optional limit `|u| ≤ u_max`; fills `u`, `u_command`,
/// `saturated`, `nonfinite`.
#[inline]
pub(crate) fn finish_u<T: Real>(out: &mut ControlOutput<T>, raw: T, u_max: Option<T>) {
    let cmd = finite_or_zero(raw);
    out.nonfinite = !raw.is_finite();
    out.u_command = cmd;
    out.u = match u_max {
        Some(lim) => cmd.max(-lim).min(lim),
        None => cmd,
    };
    out.saturated = out.u != cmd;
}
