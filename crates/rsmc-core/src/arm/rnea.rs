//! Inverse dynamics by the recursive Newton–Euler algorithm (Featherstone 2008, Table 5.1):
//! τ = M(q) q̈ + C(q, q̇) q̇ + G(q), gravity through the base's acceleration, friction not
//! included (it is the plant's, [`super::Arm::friction_torques`]).

use super::spatial::Motion;
use super::{Arm, JointVector, MAX_JOINTS};
use crate::Real;

impl<T: Real> Arm<T> {
    /// τ = ID(q, q̇, q̈) = M(q) q̈ + C(q, q̇) q̇ + G(q).
    pub fn rnea(
        &self,
        q: &JointVector<T>,
        qd: &JointVector<T>,
        qdd: &JointVector<T>,
    ) -> JointVector<T> {
        let n = self.n();
        let mut x = [super::spatial::Transform::identity(); MAX_JOINTS];
        let mut f = [super::spatial::Force::zero(); MAX_JOINTS];
        let (mut v, mut a) = (Motion::zero(), self.base_acceleration());
        for i in 0..n {
            x[i] = self.transform(i, q[i]);
            let s = self.subspace(i);
            let vj = s.scale(qd[i]);
            v = x[i].apply_motion(&v).add(&vj);
            a = x[i]
                .apply_motion(&a)
                .add(&s.scale(qdd[i]))
                .add(&v.cross_motion(&vj));
            let inertia = self.inertia(i);
            f[i] = inertia.apply(&a).add(&v.cross_force(&inertia.apply(&v)));
        }
        let mut tau = [T::zero(); MAX_JOINTS];
        for i in (0..n).rev() {
            tau[i] = self.subspace(i).dot(&f[i]);
            if i > 0 {
                let up = x[i].apply_transpose_force(&f[i]);
                f[i - 1] = f[i - 1].add(&up);
            }
        }
        tau
    }

    /// G(q): the torques that hold the arm still against gravity (RNEA at q̇ = q̈ = 0).
    pub fn gravity_torques(&self, q: &JointVector<T>) -> JointVector<T> {
        let z = [T::zero(); MAX_JOINTS];
        self.rnea(q, &z, &z)
    }

    /// C(q, q̇) q̇ + G(q) (RNEA at q̈ = 0).
    pub fn nonlinear_effects(&self, q: &JointVector<T>, qd: &JointVector<T>) -> JointVector<T> {
        self.rnea(q, qd, &[T::zero(); MAX_JOINTS])
    }
}
