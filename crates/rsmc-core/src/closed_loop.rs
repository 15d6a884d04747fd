//! One step of plant and controller together: the primitive a simulator without its own
//! sensor or disturbance model can call (and what the benchmarks time).

use crate::controller::{ControlOutput, Controller, Measurement};
use crate::ode::rk4_step_with_k1;
use crate::plant::Plant;
use crate::real::Real;
use crate::reference::RefSample;

/// One RK4 step of `ẋ = (plant(x_p, u), controller(x_c, y))` over `dt`, as the continuous
/// mode of `rsmc-sim` takes it with an ideal sensor and no disturbance: the controller's state
/// is projected and its law evaluated at the sample ([`Controller::begin_step`], sharing h(x̂)
/// with the first stage); u and σ(ỹ) are held over the four stages (zero-order hold,
/// DESIGN.md §1) while the measurement follows the plant; the reference `r` is held too.
/// Returns the law's output at the sample.
#[inline]
pub fn closed_loop_rk4_step<T: Real, P: Plant<T>, C: Controller<T>>(
    plant: &P,
    ctl: &C,
    x: &mut (P::State, C::State),
    r: &RefSample<T>,
    dt: T,
) -> ControlOutput<T> {
    let measure = |xp: &P::State| {
        let j = plant.joint(xp);
        Measurement {
            y: j[0],
            q_dot: j[1],
        }
    };
    let (out, dc1) = ctl.begin_step(&mut x.1, &measure(&x.0), r);
    let k1 = (plant.derivative(&x.0, out.u, T::zero()), dc1);
    *x = rk4_step_with_k1(
        |_t, s: &(P::State, C::State)| {
            (
                plant.derivative(&s.0, out.u, T::zero()),
                ctl.derivative(&s.1, &measure(&s.0), r, &out),
            )
        },
        T::zero(),
        x,
        dt,
        &k1,
    );
    out
}
