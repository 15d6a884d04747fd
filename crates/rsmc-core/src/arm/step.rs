//! One fixed step of the arm's motion: classical RK4 on (q, q̇) with the joint torques held,
//! q̈ = ABA(q, q̇, τ − F(q̇)) — the plant of the PC simulation and of the firmware alike.

use super::{Arm, JointVector};
use crate::Real;

impl<T: Real> Arm<T> {
    /// Advances (q, q̇) by one RK4 step of `h` under the held torques `tau`, with the joints'
    /// friction (its Coulomb term smoothed over `eps`, > 0).
    pub fn rk4_step(
        &self,
        q: &mut JointVector<T>,
        qd: &mut JointVector<T>,
        tau: &JointVector<T>,
        h: T,
        eps: T,
    ) {
        let n = self.n();
        let f = |q: &JointVector<T>, v: &JointVector<T>| {
            let fr = self.friction_torques(v, eps);
            let mut t = *tau;
            for i in 0..n {
                t[i] = t[i] - fr[i];
            }
            self.aba(q, v, &t)
        };
        let add = |a: &JointVector<T>, k: T, b: &JointVector<T>| {
            let mut o = *a;
            for i in 0..n {
                o[i] = o[i] + k * b[i];
            }
            o
        };
        let (two, half, sixth) = (T::lit(2.0), h / T::lit(2.0), h / T::lit(6.0));
        let (q0, v0) = (*q, *qd);
        let a1 = f(&q0, &v0);
        let (q2, v2) = (add(&q0, half, &v0), add(&v0, half, &a1));
        let a2 = f(&q2, &v2);
        let (q3, v3) = (add(&q0, half, &v2), add(&v0, half, &a2));
        let a3 = f(&q3, &v3);
        let (q4, v4) = (add(&q0, h, &v3), add(&v0, h, &a3));
        let a4 = f(&q4, &v4);
        for i in 0..n {
            q[i] = q0[i] + sixth * (v0[i] + two * v2[i] + two * v3[i] + v4[i]);
            qd[i] = v0[i] + sixth * (a1[i] + two * a2[i] + two * a3[i] + a4[i]);
        }
    }
}
