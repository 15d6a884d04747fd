//! Switching functions: `sign`, the paper's quasi-sliding `tanh(s/α)` (eq. 37), and the
//! boundary-layer saturation `sat(s/φ)`.

use crate::real::Real;

/// A switching function σ(s) with |σ| ≤ 1, odd, σ(0) = 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Switching<T> {
    /// `sign(s)` (eq. 35); `sign(0) = 0`.
    Sign,
    /// `tanh(s / width)`: the paper's "new quasi-sliding mode" (eq. 37), `width` = α (or β).
    Tanh {
        /// α > 0: the steepness of the tanh.
        width: T,
    },
    /// `sat(s / width) = clamp(s / width, −1, 1)`: the classic boundary layer of width φ.
    Saturation {
        /// φ > 0: the boundary-layer thickness.
        width: T,
    },
}

impl<T: Real> Switching<T> {
    /// σ(s).
    #[inline]
    pub fn apply(&self, s: T) -> T {
        match *self {
            Switching::Sign => sign(s),
            Switching::Tanh { width } => (s / width).tanh(),
            Switching::Saturation { width } => {
                let r = s / width;
                r.max(-T::one()).min(T::one())
            }
        }
    }
}

/// `sign(x)` with `sign(0) = 0` (and `sign(NaN) = 0`), as the paper's ỹ/|ỹ| read at ỹ = 0.
#[inline]
pub fn sign<T: Real>(x: T) -> T {
    if x > T::zero() {
        T::one()
    } else if x < T::zero() {
        -T::one()
    } else {
        T::zero()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_by_hand() {
        assert_eq!(Switching::<f64>::Sign.apply(-3.0), -1.0);
        assert_eq!(Switching::<f64>::Sign.apply(0.0), 0.0);
        assert_eq!(Switching::<f64>::Sign.apply(1e-300), 1.0);
        // tanh(0.05/0.1) = tanh(0.5) = 0.46211715726000974
        let t = Switching::Tanh { width: 0.1f64 }.apply(0.05);
        assert!((t - 0.462_117_157_260_009_7).abs() < 1e-15);
        assert_eq!(Switching::Saturation { width: 0.2f64 }.apply(0.1), 0.5);
        assert_eq!(Switching::Saturation { width: 0.2f64 }.apply(-7.0), -1.0);
    }
}
