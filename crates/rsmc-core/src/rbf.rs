//! Gaussian radial-basis-function network (eqs. 5, 7).
//!
//! `h_j(x) = exp(−‖x − c_j‖² / (2 b²))`, `j = 1 … N`, with `x ∈ ℝ²` (the observer state x̂)
//! and the network outputs `f̂ = Ŵ1ᵀ h`, `ĝ = Ŵ2ᵀ h`.

use crate::real::Real;

/// An RBF layer of `N` Gaussian nodes on a 2-D input.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rbf<T, const N: usize> {
    /// Centre `c_j = [c_1j, c_2j]` of node j (column j of the paper's centre matrix).
    pub centres: [[T; 2]; N],
    /// Width `b > 0`, shared by all nodes.
    pub b: T,
    /// Cached `1 / (2 b²)`.
    inv_two_b2: T,
}

impl<T: Real, const N: usize> Rbf<T, N> {
    /// A network with the given centres and width `b` (> 0; not checked here — the scenario
    /// layer validates it).
    pub fn new(centres: [[T; 2]; N], b: T) -> Self {
        Self {
            centres,
            b,
            inv_two_b2: T::one() / (T::lit(2.0) * b * b),
        }
    }

    /// `N` centres equally spaced on `[lo, hi]`, the same in both coordinates
    /// (`c_1j = c_2j = lo + (j − 1)(hi − lo)/(N − 1)`), width `b`. With `N = 1` the single
    /// centre sits at the midpoint.
    pub fn grid(lo: T, hi: T, b: T) -> Self {
        let mut centres = [[T::zero(); 2]; N];
        for (j, c) in centres.iter_mut().enumerate() {
            let v = if N == 1 {
                (lo + hi) * T::lit(0.5)
            } else {
                lo + (hi - lo) * T::lit(j as f64) / T::lit((N - 1) as f64)
            };
            *c = [v, v];
        }
        Self::new(centres, b)
    }

    /// The regressor `h(x) = [h_1(x) … h_N(x)]` (eq. 7).
    #[inline]
    pub fn h(&self, x: [T; 2]) -> [T; N] {
        let mut out = [T::zero(); N];
        for (o, c) in out.iter_mut().zip(self.centres.iter()) {
            let d1 = x[0] - c[0];
            let d2 = x[1] - c[1];
            *o = (-(d1 * d1 + d2 * d2) * self.inv_two_b2).exp();
        }
        out
    }
}

impl<T: Real> Rbf<T, 7> {
    /// The paper's network (section 3): `c1 = c2 = (1/3)[−3 −2 −1 0 1 2 3]`, `b = 5`.
    pub fn paper() -> Self {
        Self::grid(-T::one(), T::one(), T::lit(5.0))
    }
}

/// `Σ w_j h_j`.
#[inline]
pub fn dot<T: Real, const N: usize>(w: &[T; N], h: &[T; N]) -> T {
    let mut acc = T::zero();
    for i in 0..N {
        acc = acc + w[i] * h[i];
    }
    acc
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_centres_are_thirds() {
        let net = Rbf::<f64, 7>::paper();
        for (j, c) in net.centres.iter().enumerate() {
            let expect = (j as f64 - 3.0) / 3.0;
            assert!((c[0] - expect).abs() < 1e-15 && (c[1] - expect).abs() < 1e-15);
        }
        assert_eq!(net.b, 5.0);
    }

    #[test]
    fn h_by_hand() {
        // At x = [0.1, 0]: node 4 (centre 0): exp(−0.01/50) = exp(−0.0002)
        // node 1 (centre −1): ‖(1.1, 1)‖² = 2.21 → exp(−2.21/50) = exp(−0.0442)
        let h = Rbf::<f64, 7>::paper().h([0.1, 0.0]);
        assert!((h[3] - (-0.0002f64).exp()).abs() < 1e-15);
        assert!((h[0] - 0.956_762_585_819_355_4).abs() < 1e-15);
        // node 7 (centre 1): ‖(−0.9, −1)‖² = 1.81 → exp(−0.0362)
        assert!((h[6] - (-0.0362f64).exp()).abs() < 1e-15);
    }
}
