//! Gaussian radial-basis-function network (eqs. 5, 7).
//!
//! `h_j(x) = exp(−‖x − c_j‖² / (2 b²))`, `j = 1 … N`, with `x ∈ ℝ²` (the observer state x̂)
//! and the network outputs `f̂ = Ŵ1ᵀ h`, `ĝ = Ŵ2ᵀ h`.
//!
//! **Grid layouts in two `exp` calls.** When the centres are equally spaced and the same in
//! both coordinates (`c_1j = c_2j = c0 + jΔ`, the paper's layout), with `k = 1/(2b²)` and
//! `S = x1 + x2`:
//!
//! ```text
//! ‖x − c_j‖² = x1² + x2² − 2 c_j S + 2 c_j²
//! h_j = exp(−k(x1² + x2²) + 2k c0 S) · exp(2kΔ S)^j · exp(−2k c_j²)
//!     =            A              ·      ρ^j      ·      γ_j
//! ```
//!
//! so `h` costs two `exp` and 2N multiplications (`γ_j` is precomputed) instead of N `exp`.
//! The relative error grows like j·ε (≈ 1e-15 for N = 7 in f64, checked in the tests). Where
//! the factors could overflow (|x| far outside the centres) the direct formula is used.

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
    /// Factorisation of a grid layout: `(c0, Δ, γ_j = exp(−2k c_j²))`.
    grid: Option<(T, T, [T; N])>,
}

impl<T: Real, const N: usize> Rbf<T, N> {
    /// A network with the given centres and width `b` (> 0; not checked here — the scenario
    /// layer validates it).
    pub fn new(centres: [[T; 2]; N], b: T) -> Self {
        Self {
            centres,
            b,
            inv_two_b2: T::one() / (T::lit(2.0) * b * b),
            grid: None,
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
        let mut net = Self::new(centres, b);
        if N >= 2 {
            let k = net.inv_two_b2;
            let delta = (hi - lo) / T::lit((N - 1) as f64);
            let mut gamma = [T::zero(); N];
            for (g, c) in gamma.iter_mut().zip(centres.iter()) {
                *g = (-T::lit(2.0) * k * c[0] * c[0]).exp();
            }
            net.grid = Some((lo, delta, gamma));
        }
        net
    }

    /// `true` when [`Self::h`] uses the two-`exp` grid factorisation.
    pub fn is_factored(&self) -> bool {
        self.grid.is_some()
    }

    /// The regressor by the direct formula, N `exp` calls (reference for the factorisation).
    #[inline]
    pub fn h_direct(&self, x: [T; 2]) -> [T; N] {
        let mut out = [T::zero(); N];
        for (o, c) in out.iter_mut().zip(self.centres.iter()) {
            let d1 = x[0] - c[0];
            let d2 = x[1] - c[1];
            *o = (-(d1 * d1 + d2 * d2) * self.inv_two_b2).exp_inline();
        }
        out
    }

    /// The regressor `h(x) = [h_1(x) … h_N(x)]` (eq. 7).
    #[inline(always)]
    pub fn h(&self, x: [T; 2]) -> [T; N] {
        if let Some((c0, delta, gamma)) = &self.grid {
            let k = self.inv_two_b2;
            let s = x[0] + x[1];
            let two_k = k + k;
            let a_arg = -k * (x[0] * x[0] + x[1] * x[1]) + two_k * *c0 * s;
            let rho_arg = two_k * *delta * s;
            // keep ρ^N and A inside the exponent range of the type (f32: ±87)
            let limit = T::lit(60.0);
            let n = T::lit(N as f64);
            if a_arg.abs() < limit && (rho_arg * n).abs() < limit {
                let a = a_arg.exp_inline();
                let rho = rho_arg.exp_inline();
                // ρ^j by a product tree (depth ⌈log2 j⌉ instead of a chain of j products):
                // one trajectory is latency-bound, so short dependency chains are what count
                let mut pw = [T::one(); N];
                if N > 1 {
                    pw[1] = rho;
                }
                for j in 2..N {
                    pw[j] = pw[j / 2] * pw[j - j / 2];
                }
                let mut out = [T::zero(); N];
                for j in 0..N {
                    out[j] = (a * gamma[j]) * pw[j];
                }
                return out;
            }
        }
        self.h_direct(x)
    }
}

impl<T: Real> Rbf<T, 7> {
    /// The paper's network (section 3): `c1 = c2 = (1/3)[−3 −2 −1 0 1 2 3]`, `b = 5`.
    pub fn paper() -> Self {
        Self::grid(-T::one(), T::one(), T::lit(5.0))
    }
}

/// `(Σ a_j h_j, Σ b_j h_j)` in one pass, each summed as a pairwise tree (f̂ and ĝ together).
#[inline]
pub fn dot2<T: Real, const N: usize>(a: &[T; N], b: &[T; N], h: &[T; N]) -> (T, T) {
    let mut pa = [T::zero(); N];
    let mut pb = [T::zero(); N];
    for i in 0..N {
        pa[i] = a[i] * h[i];
        pb[i] = b[i] * h[i];
    }
    (tree_sum(pa), tree_sum(pb))
}

/// Pairwise sum of an array: depth ⌈log2 N⌉ additions instead of N − 1 in a chain.
#[inline(always)]
pub fn tree_sum<T: Real, const N: usize>(mut v: [T; N]) -> T {
    if N == 0 {
        return T::zero();
    }
    let mut len = N;
    while len > 1 {
        let half = len / 2;
        for i in 0..half {
            v[i] = v[2 * i] + v[2 * i + 1];
        }
        if len % 2 == 1 {
            v[half] = v[len - 1];
        }
        len = half + len % 2;
    }
    v[0]
}

/// `Σ w_j h_j`, summed as a pairwise tree.
#[inline]
pub fn dot<T: Real, const N: usize>(w: &[T; N], h: &[T; N]) -> T {
    let mut p = [T::zero(); N];
    for i in 0..N {
        p[i] = w[i] * h[i];
    }
    tree_sum(p)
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
    fn tree_sum_adds_everything() {
        assert_eq!(tree_sum([1.0f64, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]), 28.0);
        assert_eq!(tree_sum([1.0f64, 2.0, 3.0]), 6.0);
        assert_eq!(tree_sum([5.0f64]), 5.0);
        assert_eq!(tree_sum::<f64, 0>([]), 0.0);
        let v: [f64; 21] = core::array::from_fn(|i| i as f64);
        assert_eq!(tree_sum(v), 210.0);
    }

    #[test]
    fn factorisation_matches_the_direct_formula() {
        let net = Rbf::<f64, 7>::paper();
        assert!(net.is_factored());
        let mut worst = 0.0f64;
        for i in 0..=80 {
            for j in 0..=80 {
                let x = [-4.0 + 0.1 * i as f64, -4.0 + 0.1 * j as f64];
                let (a, b) = (net.h(x), net.h_direct(x));
                for (p, q) in a.iter().zip(b.iter()) {
                    worst = worst.max(((p - q) / q).abs());
                }
            }
        }
        // j·ε growth over 7 products plus the rounding of two exp arguments of size ≤ 2
        assert!(worst < 1e-14, "worst relative error {worst:e}");
        let net32 = Rbf::<f32, 7>::paper();
        let (a, b) = (net32.h([0.3, -1.2]), net32.h_direct([0.3, -1.2]));
        for (p, q) in a.iter().zip(b.iter()) {
            assert!(((p - q) / q).abs() < 1e-5);
        }
        // far outside the centres the direct formula takes over: no inf·0
        let far = net.h([1e200, -3e200]);
        assert!(far.iter().all(|v| *v == 0.0));
        let far = net.h([300.0, 300.0]);
        assert!(far.iter().all(|v| v.is_finite()));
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
