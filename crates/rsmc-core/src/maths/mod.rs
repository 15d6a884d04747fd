//! `exp` and `sin` for `f64` with the platform maths library's bits, computed inline.
//!
//! The scalar engine's step made twelve maths calls in its four RK4 stages (two `exp` for the
//! RBF regressor and one `sin` for the plant in each), and under the x86-64 calling convention
//! each call clobbers every vector register. Where rsmc knows the platform's algorithm — glibc
//! (2.28 and later) on x86-64 Linux — this module carries it: the same operations in the same
//! order, fused exactly where glibc's build fuses them, so every result is glibc's to the bit
//! (the tests compare them over millions of arguments, in both of glibc's variants), and
//! Table 1 and every scalar result keep their bits. Elsewhere (other platforms, `no_std`, the
//! firmware's `libm`) the functions are the platform's own, called.
//!
//! glibc picks its variant when it loads: compiled with fused multiply–add where the CPU has
//! FMA and AVX2, without otherwise. [`exp`] and [`sin`] take the same decision, so the bits
//! match glibc's on either kind of CPU and in either copy of the scalar engine: the fused code
//! is compiled for FMA (`#[target_feature]`), inlined into the engine's AVX2 copy and called
//! from baseline code. (`tanh`, the step's thirteenth call, and `sin` above 0.855 were carried
//! the same way, exact, and made the step slower; they stay calls — docs/performance.md.)
//!
//! rsmc asks the CPU, not glibc: with glibc told by `GLIBC_TUNABLES` to load its non-FMA
//! variants on an FMA machine, or with a glibc older than 2.28 (whose `exp` was another
//! algorithm), the inline results are still this repository's bits, no longer the platform's.
//!
//! Arguments outside the range the inline code covers — |x| below 2⁻⁵⁴ or from 512 up, and
//! non-finite values, for `exp`; |x| below 2⁻²⁶ (where `sin x = x`) or from 0.855 up for `sin`
//! — go to the library call.

/// `glibc: { … }` items for x86-64 Linux with glibc and `std` (where rsmc carries glibc's
/// algorithms), `other: { … }` items for every other build: one condition, written once.
macro_rules! by_platform {
    (glibc: { $($g:item)* } other: { $($o:item)* }) => {
        $(
            #[cfg(all(feature = "std", target_arch = "x86_64", target_os = "linux", target_env = "gnu"))]
            $g
        )*
        $(
            #[cfg(not(all(feature = "std", target_arch = "x86_64", target_os = "linux", target_env = "gnu")))]
            $o
        )*
    };
}

by_platform! {
    glibc: {
        mod glibc;
        mod tables;
        pub use glibc::{exp, sin};
    }
    other: {
        pub use platform::{exp, sin};
        /// Everywhere else: the platform's own functions, called.
        mod platform {
            /// e^x, the platform's.
            #[inline(always)]
            pub fn exp(x: f64) -> f64 {
                num_traits::Float::exp(x)
            }

            /// sin x, the platform's.
            #[inline(always)]
            pub fn sin(x: f64) -> f64 {
                num_traits::Float::sin(x)
            }
        }
    }
}
