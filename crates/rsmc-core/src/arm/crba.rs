//! The joint-space inertia matrix M(q) by the composite-rigid-body algorithm (Featherstone
//! 2008, Table 6.2).

use super::spatial::{inertia_to_parent, m6_apply, M6};
use super::{Arm, JointMatrix, JointVector, MAX_JOINTS};
use crate::Real;

impl<T: Real> Arm<T> {
    /// M(q), symmetric positive definite; the leading n × n block, zero elsewhere.
    pub fn crba(&self, q: &JointVector<T>) -> JointMatrix<T> {
        let n = self.n();
        let mut x = [super::spatial::Transform::identity(); MAX_JOINTS];
        let mut ic: [M6<T>; MAX_JOINTS] = [[[T::zero(); 6]; 6]; MAX_JOINTS];
        for i in 0..n {
            x[i] = self.transform(i, q[i]);
            ic[i] = self.inertia(i).matrix();
        }
        // composite inertias, tip to base
        for i in (1..n).rev() {
            let carried = inertia_to_parent(&x[i], &ic[i]);
            for r in 0..6 {
                for c in 0..6 {
                    ic[i - 1][r][c] = ic[i - 1][r][c] + carried[r][c];
                }
            }
        }
        let mut h = [[T::zero(); MAX_JOINTS]; MAX_JOINTS];
        for i in 0..n {
            let mut f = m6_apply(&ic[i], &self.subspace(i));
            h[i][i] = self.subspace(i).dot(&f);
            let mut j = i;
            while j > 0 {
                f = x[j].apply_transpose_force(&f);
                j -= 1;
                let hij = self.subspace(j).dot(&f);
                h[i][j] = hij;
                h[j][i] = hij;
            }
        }
        h
    }
}
