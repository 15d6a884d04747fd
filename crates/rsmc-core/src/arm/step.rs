//! One classical Runge–Kutta step of the arm's state (q, q̇) under a torque held over the
//! step: the plant integrator of every arm simulation in rsmc (the host's closed loops, the
//! Python `Arm.step`, the firmware's on-core plant), so all of them step alike.

use super::{Arm, JointVector, MAX_JOINTS};
use crate::Real;

impl<T: Real> Arm<T> {
    /// Advances (q, q̇) by h under the held torque τ, friction F(q̇) (smoothed by `eps`)
    /// included: q̈ = ABA(q, q̇, τ − F(q̇)) at the four RK4 stages (docs/arms.md §1).
    ///
    /// The loops run over all [`MAX_JOINTS`] entries (a bound the compiler knows, so no
    /// bounds check and no panic path on the firmware); entries past n are zero and stay zero.
    pub fn rk4_step(
        &self,
        q: &mut JointVector<T>,
        qd: &mut JointVector<T>,
        tau: &JointVector<T>,
        h: T,
        eps: T,
    ) {
        let two = T::lit(2.0);
        let half = h / two;
        let accel = |q: &JointVector<T>, v: &JointVector<T>| {
            let fr = self.friction_torques(v, eps);
            let mut t = *tau;
            for i in 0..MAX_JOINTS {
                t[i] = t[i] - fr[i];
            }
            self.aba(q, v, &t)
        };
        let add = |a: &JointVector<T>, k: T, b: &JointVector<T>| {
            let mut o = *a;
            for i in 0..MAX_JOINTS {
                o[i] = o[i] + k * b[i];
            }
            o
        };
        let (q0, v0) = (*q, *qd);
        let a1 = accel(&q0, &v0);
        let (q2, v2) = (add(&q0, half, &v0), add(&v0, half, &a1));
        let a2 = accel(&q2, &v2);
        let (q3, v3) = (add(&q0, half, &v2), add(&v0, half, &a2));
        let a3 = accel(&q3, &v3);
        let (q4, v4) = (add(&q0, h, &v3), add(&v0, h, &a3));
        let a4 = accel(&q4, &v4);
        let sixth = h / T::lit(6.0);
        for i in 0..MAX_JOINTS {
            q[i] = q0[i] + sixth * (v0[i] + two * v2[i] + two * v3[i] + v4[i]);
            qd[i] = v0[i] + sixth * (a1[i] + two * a2[i] + two * a3[i] + a4[i]);
        }
    }
}
