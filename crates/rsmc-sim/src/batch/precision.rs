//! The lanes' scalar: f64 (the default, the scalar engine's arithmetic operation for
//! operation) or f32 (`simulation.precision = "f32"`: twice the lanes per instruction, for
//! studies where f32 suffices). The kernels are written once over [`Lane`]; the lane-wise maths
//! is [`crate::batch::vmath`]'s or [`crate::batch::vmath32`]'s.

use rsmc_core::Real;

/// A lane's scalar: the core's [`Real`] with the vector maths of its width.
pub(super) trait Lane: Real + core::ops::AddAssign + core::ops::MulAssign {
    /// e^x for |x| ≤ 80 of every lane, in place, each step across all of them before the next
    /// (`vmath::exp_in_range_each`: the bits of `vmath::exp_in_range`, independent chains).
    fn v_exp_in_range_each<const L: usize>(x: &mut [Self; L]);
    /// sin x (`vmath::sin`).
    fn v_sin(x: Self) -> Self;
    /// [`Lane::v_sin`] of every lane, in place, a step at a time across them (`vmath::sin_each`).
    fn v_sin_each<const L: usize>(x: &mut [Self; L]);
    /// tanh x (`vmath::tanh`).
    fn v_tanh(x: Self) -> Self;
    /// a^p for a ≥ 0 (`vmath::pow_nonneg`).
    fn v_pow_nonneg(a: Self, p: Self) -> Self;
}

impl Lane for f64 {
    #[inline(always)]
    fn v_exp_in_range_each<const L: usize>(x: &mut [f64; L]) {
        super::vmath::exp_in_range_each(x)
    }
    #[inline(always)]
    fn v_sin(x: f64) -> f64 {
        super::vmath::sin(x)
    }
    #[inline(always)]
    fn v_sin_each<const L: usize>(x: &mut [f64; L]) {
        super::vmath::sin_each(x)
    }
    #[inline(always)]
    fn v_tanh(x: f64) -> f64 {
        super::vmath::tanh(x)
    }
    #[inline(always)]
    fn v_pow_nonneg(a: f64, p: f64) -> f64 {
        super::vmath::pow_nonneg(a, p)
    }
}

impl Lane for f32 {
    #[inline(always)]
    fn v_exp_in_range_each<const L: usize>(x: &mut [f32; L]) {
        super::vmath32::exp_in_range_each(x)
    }
    #[inline(always)]
    fn v_sin(x: f32) -> f32 {
        super::vmath32::sin(x)
    }
    #[inline(always)]
    fn v_sin_each<const L: usize>(x: &mut [f32; L]) {
        super::vmath32::sin_each(x)
    }
    #[inline(always)]
    fn v_tanh(x: f32) -> f32 {
        super::vmath32::tanh(x)
    }
    #[inline(always)]
    fn v_pow_nonneg(a: f32, p: f32) -> f32 {
        super::vmath32::pow_nonneg(a, p)
    }
}
