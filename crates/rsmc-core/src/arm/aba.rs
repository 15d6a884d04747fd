//! Forward dynamics by the articulated-body algorithm (Featherstone 2008, Table 7.1):
//! q̈ = FD(q, q̇, τ) = M(q)⁻¹ (τ − C(q, q̇) q̇ − G(q)), in O(n) without forming M.

use super::spatial::{inertia_to_parent, m6_apply, Force, Motion, M6};
use super::{Arm, JointVector, MAX_JOINTS};
use crate::Real;

impl<T: Real> Arm<T> {
    /// q̈ = FD(q, q̇, τ) (τ the joint torques net of friction and disturbance).
    pub fn aba(
        &self,
        q: &JointVector<T>,
        qd: &JointVector<T>,
        tau: &JointVector<T>,
    ) -> JointVector<T> {
        let n = self.n();
        let mut x = [super::spatial::Transform::identity(); MAX_JOINTS];
        let mut c = [Motion::zero(); MAX_JOINTS];
        let mut pa = [Force::zero(); MAX_JOINTS];
        let mut v = Motion::zero();
        // pass 1, base to tip: velocities, velocity-product accelerations, bias forces
        for i in 0..n {
            x[i] = self.transform(i, q[i]);
            let vj = self.subspace(i).scale(qd[i]);
            v = x[i].apply_motion(&v).add(&vj);
            c[i] = v.cross_motion(&vj);
            pa[i] = v.cross_force(&self.inertia(i).apply(&v));
        }
        // pass 2, tip to base: articulated inertias (only the current one is kept: body i's
        // is complete once its child has been folded in)
        let mut u_vec = [Force::zero(); MAX_JOINTS];
        let mut d = [T::one(); MAX_JOINTS];
        let mut u = [T::zero(); MAX_JOINTS];
        let mut ia: M6<T> = if n > 0 {
            self.inertia(n - 1).matrix()
        } else {
            [[T::zero(); 6]; 6]
        };
        for i in (0..n).rev() {
            let s = self.subspace(i);
            u_vec[i] = m6_apply(&ia, &s);
            d[i] = s.dot(&u_vec[i]);
            u[i] = tau[i] - s.dot(&pa[i]);
            if i > 0 {
                let uu = u_vec[i].to_array_f();
                let inv_d = T::one() / d[i];
                for r in 0..6 {
                    for k in 0..6 {
                        ia[r][k] = ia[r][k] - uu[r] * uu[k] * inv_d;
                    }
                }
                let pai = pa[i]
                    .add(&m6_apply(&ia, &c[i]))
                    .add(&u_vec[i].scale(u[i] * inv_d));
                let carried = inertia_to_parent(&x[i], &ia);
                ia = self.inertia(i - 1).matrix();
                for r in 0..6 {
                    for k in 0..6 {
                        ia[r][k] = ia[r][k] + carried[r][k];
                    }
                }
                pa[i - 1] = pa[i - 1].add(&x[i].apply_transpose_force(&pai));
            }
        }
        // pass 3, base to tip: accelerations
        let mut qdd = [T::zero(); MAX_JOINTS];
        let mut a = self.base_acceleration();
        for i in 0..n {
            let a_prime = x[i].apply_motion(&a).add(&c[i]);
            qdd[i] = (u[i] - a_prime.dot(&u_vec[i])) / d[i];
            a = a_prime.add(&self.subspace(i).scale(qdd[i]));
        }
        qdd
    }
}
