//! One step of plant and controller together: the closed-loop integrator. `rsmc-sim`'s engine
//! (continuous mode), the benchmarks and the tests all advance the loop through
//! [`closed_loop_rk4_step`]; what differs between them (sensor, disturbance, actuator) comes in
//! through [`LoopInputs`].

use crate::controller::{ControlOutput, Controller, Measurement};
use crate::ode::rk4_step_with_k1;
use crate::plant::Plant;
use crate::real::Real;
use crate::reference::{RefSample, Reference};

/// What surrounds plant and controller during one step (docs/model.md §4, "integrating the
/// loop").
pub trait LoopInputs<T: Real, S> {
    /// The measurement the controller sees at an intermediate RK4 stage with plant state `xp`
    /// (the sample taken at the start of the step is passed separately).
    fn measure(&self, xp: &S) -> Measurement<T>;
    /// x1d(t) and its derivatives at time `t` (sampled at each stage's time).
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
///   sensor's sample at `t`), sharing h(x̂) with the first stage ([`Controller::begin_step`]).
/// * `u` (after [`LoopInputs::actuate`]) and σ(ỹ) are held over the four stages: the
///   zero-order hold of a digital controller (docs/model.md §4). Re-evaluating sign(ỹ) at
///   every stage leaves a numerical steady-state offset.
/// * Inside the step the measurement follows the plant through [`LoopInputs::measure`], and
///   the reference and the disturbance are evaluated at each stage's time.
///
/// Returns the law's output at the sample and the torque that was applied.
#[inline(always)]
pub fn closed_loop_rk4_step<T: Real, P: Plant<T>, C: Controller<T>, I: LoopInputs<T, P::State>>(
    plant: &P,
    ctl: &C,
    inputs: &I,
    x: &mut (P::State, C::State),
    m0: &Measurement<T>,
    t: T,
    dt: T,
) -> (ControlOutput<T>, T) {
    let (out, dc1) = ctl.begin_step(&mut x.1, m0, &inputs.reference(t));
    let u = inputs.actuate(out.u);
    let k1 = (plant.derivative(&x.0, u, inputs.disturbance(t)), dc1);
    *x = rk4_step_with_k1(
        #[inline(always)]
        |ts: T, s: &(P::State, C::State)| {
            // the controller's derivative first: its chain (x̂ → two exp → h → f̂, ĝ → x̂̇) is
            // the stage's longest, the plant's one sin fits beside it (docs/performance.md)
            let dc = ctl.derivative(&s.1, &inputs.measure(&s.0), &inputs.reference(ts), &out);
            (plant.derivative(&s.0, u, inputs.disturbance(ts)), dc)
        },
        t,
        x,
        dt,
        &k1,
    );
    (out, u)
}
