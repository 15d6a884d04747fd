//! The scalar type: `f32` or `f64`, with `libm` maths so that it works without `std`.

use core::fmt::Debug;
use num_traits::{Float, FloatConst};

/// A floating-point scalar the controllers are generic over (`f32` or `f64`).
pub trait Real: Float + FloatConst + Debug + Default + Send + Sync + 'static {
    /// Converts an `f64` literal or parameter to this type (rounding for `f32`).
    fn lit(x: f64) -> Self;
    /// Converts back to `f64` (exact for both implementations).
    fn to_f64_lossless(self) -> f64;
    /// e^x, the same bits as [`Float::exp`]; inline for `f64` where [`crate::maths`] carries
    /// the platform's algorithm. The model's hot path (the regressor) calls this.
    fn exp_inline(self) -> Self;
    /// sin x, the same bits as [`Float::sin`]; inline for `f64` as [`Real::exp_inline`].
    fn sin_inline(self) -> Self;
}

impl Real for f64 {
    #[inline(always)]
    fn lit(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn to_f64_lossless(self) -> f64 {
        self
    }
    #[inline(always)]
    fn exp_inline(self) -> Self {
        crate::maths::exp(self)
    }
    #[inline(always)]
    fn sin_inline(self) -> Self {
        crate::maths::sin(self)
    }
}

impl Real for f32 {
    #[inline(always)]
    fn lit(x: f64) -> Self {
        x as f32
    }
    #[inline(always)]
    fn to_f64_lossless(self) -> f64 {
        self as f64
    }
    #[inline(always)]
    fn exp_inline(self) -> Self {
        Float::exp(self)
    }
    #[inline(always)]
    fn sin_inline(self) -> Self {
        Float::sin(self)
    }
}

/// Clamps a value that may be non-finite into a finite number: NaN becomes `0`, ±∞ become
/// ±`T::max_value()`. Used as the last line of every controller so that nothing non-finite
/// ever reaches an actuator.
#[inline]
pub fn finite_or_zero<T: Real>(x: T) -> T {
    if x.is_nan() {
        T::zero()
    } else if x.is_infinite() {
        if x > T::zero() {
            T::max_value()
        } else {
            T::min_value()
        }
    } else {
        x
    }
}
