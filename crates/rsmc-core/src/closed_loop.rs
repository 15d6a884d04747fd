//! One step of plant and controller together: the closed-loop integrator. `rsmc-sim`'s engine
//! (continuous mode), the benchmarks and the tests all advance the loop through
//! [`closed_loop_rk4_step`]; what differs between them (sensor, disturbance, actuator) comes in
//! through [`LoopInputs`].

use crate::controller::{ControlOutput, Controller, Measurement};
use crate::ode::OdeState;
use crate::plant::Plant;
use crate::real::Real;
use crate::reference::{RefSample, Reference};

/// What surrounds plant and controller during one step (docs/model.md §4, "integrating the
/// loop").
pub trait LoopInputs<T: Real, S> {
    /// The measurement the controller sees at an intermediate RK4 stage with plant state `xp`
    /// (the sample taken at the start of the step is passed separately).
    fn measure(&self, xp: &S) -> Measurement<T>;
    /// x1d(t) and its derivatives at time `t` (sampled at each stage's time). Inputs may hand
    /// any value to a controller whose derivative does not read it
    /// ([`crate::Controller::derivative_reads_reference`]); the simulator's hand it zeros.
    fn reference(&self, t: T) -> RefSample<T>;
    /// d(t), the disturbance of eq. (3).
    fn disturbance(&self, t: T) -> T;
    /// The torque that reaches the plant for a commanded `u` (an actuator limit).
    #[inline]
    fn actuate(&self, u: T) -> T {
        u
    }
}

/// An ideal sensor, no disturbance, no actuator limit, and a reference trajectory: the
/// surroundings of the benchmarks and of a firmware test bench.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IdealInputs<T> {
    /// x1d(t).
    pub reference: Reference<T>,
}

impl<T: Real, P: Plant<T>> LoopInputs<T, P::State> for (IdealInputs<T>, &P) {
    #[inline]
    fn measure(&self, xp: &P::State) -> Measurement<T> {
        let j = self.1.joint(xp);
        Measurement {
            y: j[0],
            q_dot: j[1],
        }
    }
    #[inline]
    fn reference(&self, t: T) -> RefSample<T> {
        self.0.reference.sample(t)
    }
    #[inline]
    fn disturbance(&self, _t: T) -> T {
        T::zero()
    }
}

/// One RK4 step of `ẋ = (plant(x_p, u, d(t)), controller(x_c, y))` from `t` over `dt`.
///
/// * At the sample the controller's state is projected and its law evaluated on `m0` (the
///   sensor's sample at `t`) and `r0` (the reference at `t`, which the caller has sampled for
///   its own row), sharing h(x̂) with the first stage ([`Controller::begin_step`]).
/// * `u` (after [`LoopInputs::actuate`]) and σ(ỹ) are held over the four stages: the
///   zero-order hold of a digital controller (docs/model.md §4). Re-evaluating sign(ỹ) at
///   every stage leaves a numerical steady-state offset.
/// * Inside the step the measurement follows the plant through [`LoopInputs::measure`], and
///   the reference and the disturbance are evaluated at each stage's time — once for each of
///   the times t + dt/2 (the second and third stages share it) and t + dt, as the batched
///   kernel does.
///
/// The stages are [`crate::ode::rk4_step_with_k1`]'s, operation for operation (the same stage
/// times, the same `axpy` and [`OdeState::rk4_combine`]): written out here only so that the
/// inputs at t + dt/2 are sampled once. `r0` is taken by value: by reference the engine's
/// step-reference run measured 1.07× slower for the same instructions (docs/performance.md,
/// "Kept: each input sampled once a stage time").
///
/// Returns the law's output at the sample and the torque that was applied.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn closed_loop_rk4_step<T: Real, P: Plant<T>, C: Controller<T>, I: LoopInputs<T, P::State>>(
    plant: &P,
    ctl: &C,
    inputs: &I,
    x: &mut (P::State, C::State),
    m0: &Measurement<T>,
    r0: RefSample<T>,
    t: T,
    dt: T,
) -> (ControlOutput<T>, T) {
    let (out, dc1) = ctl.begin_step(&mut x.1, m0, &r0);
    let u = inputs.actuate(out.u);
    let k1 = (plant.derivative(&x.0, u, inputs.disturbance(t)), dc1);
    let half = dt * T::lit(0.5);
    let (t_mid, t_end) = (t + half, t + dt);
    // the reference and the disturbance at each later stage's time
    let mid = (inputs.reference(t_mid), inputs.disturbance(t_mid));
    let end = (inputs.reference(t_end), inputs.disturbance(t_end));
    let k2 = stage_derivative(plant, ctl, inputs, (&out, u), &x.axpy(half, &k1), &mid);
    let k3 = stage_derivative(plant, ctl, inputs, (&out, u), &x.axpy(half, &k2), &mid);
    let k4 = stage_derivative(plant, ctl, inputs, (&out, u), &x.axpy(dt, &k3), &end);
    *x = x.rk4_combine(dt, &k1, &k2, &k3, &k4);
    (out, u)
}

/// The closed loop's derivative at one later RK4 stage of [`closed_loop_rk4_step`] with state
/// `s`: the controller's (with the law's output `held.0` held) and the plant's under the held
/// torque `held.1`, with the reference and the disturbance `at` the stage's time.
#[inline(always)]
fn stage_derivative<T: Real, P: Plant<T>, C: Controller<T>, I: LoopInputs<T, P::State>>(
    plant: &P,
    ctl: &C,
    inputs: &I,
    held: (&ControlOutput<T>, T),
    s: &(P::State, C::State),
    at: &(RefSample<T>, T),
) -> (P::State, C::State) {
    // the controller's derivative first: its chain (x̂ → two exp → h → f̂, ĝ → x̂̇) is the
    // stage's longest, the plant's one sin fits beside it (docs/performance.md)
    let dc = ctl.derivative(&s.1, &inputs.measure(&s.0), &at.0, held.0);
    (plant.derivative(&s.0, held.1, at.1), dc)
}
