//! Plant models behind the [`Plant`] trait; the paper's single-link robot (eqs. 1–3).

use crate::ode::OdeState;
use crate::real::Real;

/// A joint plant: continuous state, its derivative under torque `u` and disturbance `d`, and
/// the joint position/velocity it exposes to sensors.
pub trait Plant<T: Real> {
    /// The plant's continuous state.
    type State: OdeState<T>;
    /// `ẋ = F(x, u, d)`.
    fn derivative(&self, x: &Self::State, u: T, d: T) -> Self::State;
    /// `[q, q̇]`: joint angle (rad) and rate (rad/s).
    fn joint(&self, x: &Self::State) -> [T; 2];
    /// The drift `f(x)` of the affine form `q̈ = f(x) + g(x) u + d`, when the plant has it.
    fn f(&self, x: &Self::State) -> T;
    /// The input gain `g(x)` of the same affine form.
    fn g(&self, x: &Self::State) -> T;
}

/// The single-link robot `J q̈ + ½ m g l sin q = u` (eq. 1) in the affine form (3):
/// `ẋ1 = x2`, `ẋ2 = f(x) + g(x) u + d(t)` with `f(x) = −m g l sin(x1) / (2J)`, `g(x) = 1/J`.
///
/// `J` is a constant of its own (the textbook program's convention): a payload changes `m` in
/// the gravity term only.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SingleLink<T> {
    /// J > 0: moment of inertia (kg·m²).
    pub j: T,
    /// m > 0: mass (kg).
    pub m: T,
    /// l > 0: link length (m).
    pub l: T,
    /// g: gravitational acceleration (m/s²).
    pub gravity: T,
}

impl<T: Real> SingleLink<T> {
    /// The textbook parameters: J = 0.5 kg·m², m = 1 kg, l = 1 m, g = 9.8 m/s².
    pub fn textbook() -> Self {
        Self {
            j: T::lit(0.5),
            m: T::one(),
            l: T::one(),
            gravity: T::lit(9.8),
        }
    }

    /// `f(x) = −m g l sin(x1) / (2J)` (eq. 2), a function of the angle alone.
    #[inline(always)]
    pub fn f_of(&self, q: T) -> T {
        -(self.m * self.gravity * self.l * q.sin_inline()) / (T::lit(2.0) * self.j)
    }
}

impl<T: Real> Plant<T> for SingleLink<T> {
    type State = [T; 2];

    // always inlined, so that the engine's AVX2 copy inlines the sin's FMA code (src/maths)
    #[inline(always)]
    fn derivative(&self, x: &[T; 2], u: T, d: T) -> [T; 2] {
        // eq. (3): ẋ = A x + b (f + g u + d)
        [x[1], self.f_of(x[0]) + u / self.j + d]
    }
    #[inline]
    fn joint(&self, x: &[T; 2]) -> [T; 2] {
        *x
    }
    #[inline(always)]
    fn f(&self, x: &[T; 2]) -> T {
        self.f_of(x[0])
    }
    #[inline]
    fn g(&self, _x: &[T; 2]) -> T {
        T::one() / self.j
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivative_by_hand() {
        let p = SingleLink::<f64>::textbook();
        // q = π/2, q̇ = 0.3, u = 2, d = 0.1: q̈ = −1·9.8·1·1/(2·0.5) + 2/0.5 + 0.1 = −9.8 + 4 + 0.1
        let dx = p.derivative(&[core::f64::consts::FRAC_PI_2, 0.3], 2.0, 0.1);
        assert_eq!(dx[0], 0.3);
        assert!((dx[1] - (-5.7)).abs() < 1e-12);
        assert_eq!(p.g(&[0.0, 0.0]), 2.0);
        // a payload (m = 2) doubles the gravity term only
        let p2 = SingleLink { m: 2.0, ..p };
        assert!((p2.f(&[core::f64::consts::FRAC_PI_2, 0.0]) + 19.6).abs() < 1e-12);
        assert_eq!(p2.g(&[0.0, 0.0]), 2.0);
    }
}
