//! glibc's `exp` and `sin` (x86-64, glibc 2.28 and later), written out so that they inline.
//!
//! **exp** is the algorithm glibc took from Arm's optimized-routines (Szabolcs Nagy, 2018):
//! with N = 128, x = k·ln2/N + r, |r| ≤ ln2/2N, e^x = 2^(k/N)·e^r; 2^(k/N) is
//! 2^⌊k/N⌋·H_j·(1 + t_j) for j = k mod N from a table ([`super::tables::EXP`]), and
//! e^r − 1 ≈ r + C2 r² + C3 r³ + C4 r⁴ + C5 r⁵, so e^x = s + s·(t_j + e^r − 1) with s the scale.
//! Error 0.509 ulp with FMA, 0.511 without (the data file's own bounds).
//!
//! **sin** below 0.855 is glibc's `do_sin` of the IBM Accurate Mathematical Library: below
//! 0.126 a Taylor polynomial of degree 11, above it x = x_i + y with x_i = i/128 from a table
//! of sin x_i, cos x_i split in two doubles each ([`super::tables::SINCOS`]), and
//! sin x = sin x_i + (cos x_i · sin y − sin x_i · (1 − cos y)) with short polynomials in y.
//!
//! Each has one body, generic over glibc's two builds through [`fma_or_not`]: `*_fused` runs it
//! as glibc's FMA build (where the compiler fuses every product that feeds a sum), `*_plain` as
//! its build without FMA; [`exp`] and [`sin`] pick the one glibc picked when it was loaded (FMA
//! and AVX2 usable). The constants are the published ones
//! (as bit patterns); the tables are computed from their definitions (`tools/maths-tables.py`).
//! The crate's one `unsafe`: calling the FMA builds, after checking that the CPU has FMA.
#![allow(unsafe_code)]

use super::tables::{EXP, SINCOS};
use core::sync::atomic::{AtomicU8, Ordering};
use num_traits::Float;

/// N/ln 2 with N = 128.
const INV_LN2_N: f64 = f64::from_bits(0x4067_1547_652b_82fe);
/// −ln 2/N, high part (its product with any k of the range is exact).
const NEG_LN2_HI_N: f64 = f64::from_bits(0xbf76_2e42_fefa_0000);
/// −ln 2/N, low part.
const NEG_LN2_LO_N: f64 = f64::from_bits(0xbd0c_f79a_bc9e_3b3a);
/// 1.5·2^52: adding it rounds to an integer left in the low bits of the mantissa.
const SHIFT: f64 = f64::from_bits(0x4338_0000_0000_0000);
/// e^r − 1 − r ≈ C2 r² + C3 r³ + C4 r⁴ + C5 r⁵ on |r| ≤ ln2/256.
const C2: f64 = f64::from_bits(0x3fdf_ffff_ffff_fdbd);
const C3: f64 = f64::from_bits(0x3fc5_5555_5555_543c);
const C4: f64 = f64::from_bits(0x3fa5_5555_cf17_2b91);
const C5: f64 = f64::from_bits(0x3f81_1111_67a4_d017);

/// sin x ≈ x + x³(S1 + S2 x² + S3 x⁴ + S4 x⁶ + S5 x⁸) for |x| < 0.126.
const S1: f64 = f64::from_bits(0xbfc5_5555_5555_5555);
const S2: f64 = f64::from_bits(0x3f81_1111_1111_0ece);
const S3: f64 = f64::from_bits(0xbf2a_01a0_19db_08b8);
const S4: f64 = f64::from_bits(0x3ec7_1de2_7b9a_7ed9);
const S5: f64 = f64::from_bits(0xbe5a_ddff_c2fc_df59);
/// 1.5·2^45: adding it rounds to a multiple of 1/128 whose index is the low word.
const BIG: f64 = f64::from_bits(0x42c8_0000_0000_0000);
/// sin y ≈ y + y³(SN3 + SN5 y²) and 1 − cos y ≈ y²(CS2 + CS4 y² + CS6 y⁴) for |y| ≤ 1/256.
const SN3: f64 = f64::from_bits(0xbfc5_5555_5555_5515);
const SN5: f64 = f64::from_bits(0x3f81_1110_e829_872f);
const CS2: f64 = 0.5;
const CS4: f64 = f64::from_bits(0xbfa5_5555_5555_5535);
const CS6: f64 = f64::from_bits(0x3f56_c16b_edd9_e239);

/// glibc's choice of build, found once: 0 not yet, 1 without FMA, 2 with.
static FUSES: AtomicU8 = AtomicU8::new(0);

/// `true` where glibc runs its FMA build: the CPU has FMA and AVX2. One relaxed load once
/// known (std's own detection reads its cache twice, and the step asks twelve times).
#[inline(always)]
fn glibc_fuses() -> bool {
    match FUSES.load(Ordering::Relaxed) {
        0 => detect_fuses(),
        v => v == 2,
    }
}

#[cold]
#[inline(never)]
fn detect_fuses() -> bool {
    let fuses =
        std::arch::is_x86_feature_detected!("fma") && std::arch::is_x86_feature_detected!("avx2");
    FUSES.store(if fuses { 2 } else { 1 }, Ordering::Relaxed);
    fuses
}

/// `true` for the |x| the inline exp covers: 2⁻⁵⁴ ≤ |x| < 512 (glibc's own test, on the
/// exponent bits; the rest, non-finite values included, are its special cases).
#[inline(always)]
fn exp_inline_range(x: f64) -> bool {
    let abstop = ((x.to_bits() >> 52) & 0x7ff) as u32;
    abstop.wrapping_sub(0x3c9) < 0x408 - 0x3c9
}

/// The scale's bits and the table tail for k.
#[inline(always)]
fn exp_table(ki: u64) -> (f64, u64) {
    let j = 2 * (ki % 128) as usize;
    (f64::from_bits(EXP[j]), EXP[j + 1].wrapping_add(ki << 45))
}

/// a·b + c as glibc's build computes it: rounded once (`FUSED`, the FMA build, where GCC fuses
/// every product that feeds a sum) or twice (the build without FMA).
#[inline(always)]
fn fma_or_not<const FUSED: bool>(a: f64, b: f64, c: f64) -> f64 {
    if FUSED {
        a.mul_add(b, c)
    } else {
        a * b + c
    }
}

/// e^x for 2⁻⁵⁴ ≤ |x| < 512, in glibc's build with (`F`) or without FMA.
#[inline(always)]
fn exp_body<const F: bool>(x: f64) -> f64 {
    let kd = fma_or_not::<F>(INV_LN2_N, x, SHIFT);
    let ki = kd.to_bits();
    let kd = kd - SHIFT;
    let r = fma_or_not::<F>(kd, NEG_LN2_LO_N, fma_or_not::<F>(kd, NEG_LN2_HI_N, x));
    let (tail, sbits) = exp_table(ki);
    let r2 = r * r;
    let p23 = fma_or_not::<F>(r, C3, C2);
    let p45 = fma_or_not::<F>(r, C5, C4);
    // tail + r + r²·(C2 + r·C3) + r⁴·(C4 + r·C5)
    let tmp = fma_or_not::<F>(r2 * r2, p45, fma_or_not::<F>(r2, p23, tail + r));
    let scale = f64::from_bits(sbits);
    fma_or_not::<F>(scale, tmp, scale)
}

/// e^x, glibc's FMA build. Compiled for FMA wherever it is called from, so that each `mul_add`
/// is the instruction (inlined into a caller compiled for FMA, such as the scalar engine's AVX2
/// copy; called from any other).
#[target_feature(enable = "fma")]
#[inline]
pub(super) fn exp_fused(x: f64) -> f64 {
    exp_body::<true>(x)
}

/// e^x, glibc's build without FMA.
#[inline(always)]
pub(super) fn exp_plain(x: f64) -> f64 {
    exp_body::<false>(x)
}

/// e^x with glibc's bits.
#[inline(always)]
pub fn exp(x: f64) -> f64 {
    if !exp_inline_range(x) {
        Float::exp(x)
    } else if glibc_fuses() {
        // SAFETY: `glibc_fuses` is true only where the CPU has FMA.
        unsafe { exp_fused(x) }
    } else {
        exp_plain(x)
    }
}

/// Which path of `do_sin` an x takes: 0 below 2⁻²⁶ (sin x = x) or from 0.855 up (the library
/// call), 1 the Taylor polynomial, 2 the table.
#[inline(always)]
fn sin_path(x: f64) -> u8 {
    let k = (x.to_bits() >> 32) as u32 & 0x7fff_ffff;
    if !(0x3e50_0000..0x3feb_6000).contains(&k) {
        0
    } else if x.abs() < 0.126 {
        1
    } else {
        2
    }
}

/// The table's entries for |x| (0.126 ≤ |x| < 0.855) and the remainder y = |x| − i/128.
#[inline(always)]
fn sincos_entry(a: f64) -> ([f64; 4], f64) {
    let u = BIG + a;
    let i = (u.to_bits() as u32 as usize) << 2;
    let e = [SINCOS[i], SINCOS[i + 1], SINCOS[i + 2], SINCOS[i + 3]].map(f64::from_bits);
    (e, a - (u - BIG))
}

/// sin x for 2⁻²⁶ ≤ |x| < 0.855, in glibc's build with (`F`) or without FMA.
#[inline(always)]
fn sin_body<const F: bool>(x: f64) -> f64 {
    if x.abs() < 0.126 {
        let xx = x * x;
        let mut p = S5;
        for s in [S4, S3, S2, S1] {
            p = fma_or_not::<F>(p, xx, s);
        }
        return x + (p * x) * xx;
    }
    let ([sn, ssn, cs, ccs], y) = sincos_entry(x.abs());
    let yy = y * y;
    let s = y + (y * yy) * fma_or_not::<F>(yy, SN5, SN3);
    let c = yy * fma_or_not::<F>(yy, fma_or_not::<F>(yy, CS6, CS4), CS2);
    // (ssn + s·ccs − sn·c) + cs·s
    let cor = fma_or_not::<F>(cs, s, fma_or_not::<F>(-sn, c, fma_or_not::<F>(s, ccs, ssn)));
    (sn + cor).copysign(x)
}

/// sin x, glibc's FMA build; compiled for FMA as [`exp_fused`].
#[target_feature(enable = "fma")]
#[inline]
pub(super) fn sin_fused(x: f64) -> f64 {
    sin_body::<true>(x)
}

/// sin x, glibc's build without FMA.
#[inline(always)]
pub(super) fn sin_plain(x: f64) -> f64 {
    sin_body::<false>(x)
}

/// sin x with glibc's bits.
#[inline(always)]
pub fn sin(x: f64) -> f64 {
    if sin_path(x) == 0 {
        Float::sin(x)
    } else if glibc_fuses() {
        // SAFETY: as in `exp`.
        unsafe { sin_fused(x) }
    } else {
        sin_plain(x)
    }
}

#[cfg(test)]
mod tests {
    //! Every inline result against glibc's own, bit for bit. The FMA build is checked in this
    //! process where the CPU has FMA and AVX2; the build without FMA in a child process whose
    //! glibc is told to load its non-FMA variants (`GLIBC_TUNABLES`), and directly where the
    //! CPU has no FMA. A sample of 2²¹ arguments a range, drawn by a fixed xorshift, reaches every
    //! table entry (counted) and ~10⁴ of the arguments the two builds round differently.
    use super::*;
    use std::collections::BTreeSet;
    use std::vec::Vec;

    const CHILD: &str = "RSMC_MATHS_NO_FMA_CHILD";

    /// 2²¹ arguments spread over each of `ranges` (half-widths around 0), from a fixed seed.
    fn arguments(ranges: &[f64]) -> Vec<f64> {
        let mut s: u64 = 0x9e37_79b9_7f4a_7c15;
        let mut out = Vec::new();
        for &w in ranges {
            for _ in 0..1 << 21 {
                s ^= s << 13;
                s ^= s >> 7;
                s ^= s << 17;
                let u = (s >> 11) as f64 / (1u64 << 53) as f64;
                out.push((2.0 * u - 1.0) * w);
            }
        }
        out
    }

    /// Arguments within a few ulp of each k·ln2/128 + ln2/256, where k's rounding (a fused or
    /// a separate multiply and add) decides the result.
    fn exp_ties() -> Vec<f64> {
        let mut out = Vec::new();
        for k in (-60_000i64..60_000).step_by(7) {
            let mid = (k as f64 + 0.5) / INV_LN2_N;
            for d in -40i64..40 {
                out.push(f64::from_bits((mid.to_bits() as i64 + d) as u64));
            }
        }
        out
    }

    fn exp_arguments() -> Vec<f64> {
        let mut xs = arguments(&[1e-3, 1.0, 60.0, 511.9]);
        xs.extend(exp_ties());
        xs.retain(|x| exp_inline_range(*x));
        xs
    }

    fn sin_arguments() -> Vec<f64> {
        let mut xs = arguments(&[0.126, 0.855, 1e-4]);
        xs.retain(|x| sin_path(*x) != 0);
        xs
    }

    /// The platform's own functions: glibc's, in the variant it loaded.
    fn glibc_exp(x: f64) -> f64 {
        x.exp()
    }
    fn glibc_sin(x: f64) -> f64 {
        x.sin()
    }

    /// The FMA builds as plain functions; call only where the CPU has FMA.
    fn fused_exp(x: f64) -> f64 {
        assert!(std::arch::is_x86_feature_detected!("fma"));
        // SAFETY: the CPU has FMA (asserted).
        unsafe { exp_fused(x) }
    }
    fn fused_sin(x: f64) -> f64 {
        assert!(std::arch::is_x86_feature_detected!("fma"));
        // SAFETY: as in `fused_exp`.
        unsafe { sin_fused(x) }
    }

    /// How many of `xs` `f` gives other bits than `reference` for, with the first few.
    fn mismatches(xs: &[f64], f: fn(f64) -> f64, reference: fn(f64) -> f64) -> (usize, Vec<f64>) {
        let bad: Vec<f64> = xs
            .iter()
            .copied()
            .filter(|&x| f(x).to_bits() != reference(x).to_bits())
            .collect();
        (bad.len(), bad.into_iter().take(3).collect())
    }

    #[test]
    fn the_samples_reach_every_table_entry() {
        let ks: BTreeSet<u64> = exp_arguments()
            .iter()
            .map(|&x| INV_LN2_N.mul_add(x, SHIFT).to_bits() % 128)
            .collect();
        assert_eq!(ks.len(), 128);
        let is: BTreeSet<u64> = sin_arguments()
            .iter()
            .filter(|&&x| sin_path(x) == 2)
            .map(|&x| (BIG + x.abs()).to_bits() as u32 as u64)
            .collect();
        // the table path starts at 0.126 = 16.1/128 and ends below 0.855 = 109.5/128
        assert_eq!(is, (16..=109).collect());
    }

    #[test]
    fn exp_and_sin_are_glibcs() {
        let (xs, ys) = (exp_arguments(), sin_arguments());
        assert_eq!(mismatches(&xs, exp, glibc_exp), (0, Vec::new()), "exp");
        assert_eq!(mismatches(&ys, sin, glibc_sin), (0, Vec::new()), "sin");
        // the library's own cases, passed through
        for x in [
            0.0,
            -0.0,
            1e-300,
            512.0,
            -745.2,
            709.9,
            f64::INFINITY,
            f64::NAN,
        ] {
            assert_eq!(exp(x).to_bits(), x.exp().to_bits(), "exp({x})");
        }
        for x in [0.0, -0.0, 1e-9, 0.9, -3.0, 1e6, f64::NAN] {
            assert_eq!(sin(x).to_bits(), x.sin().to_bits(), "sin({x})");
        }
    }

    #[test]
    fn fused_builds_are_glibcs_fma_variant() {
        if !glibc_fuses() {
            std::eprintln!("no FMA and AVX2: glibc runs its non-FMA build here (checked below)");
            return;
        }
        assert_eq!(
            mismatches(&exp_arguments(), fused_exp, glibc_exp),
            (0, Vec::new())
        );
        assert_eq!(
            mismatches(&sin_arguments(), fused_sin, glibc_sin),
            (0, Vec::new())
        );
    }

    /// The non-FMA builds against glibc's non-FMA variants, and a check that the variants
    /// differ (so that the comparison can tell them apart): ~5 per 10⁴ arguments of exp and
    /// ~3 of sin round differently in the two builds.
    fn check_plain_against_this_glibc() {
        let (xs, ys) = (exp_arguments(), sin_arguments());
        assert_eq!(
            mismatches(&xs, exp_plain, glibc_exp),
            (0, Vec::new()),
            "exp"
        );
        assert_eq!(
            mismatches(&ys, sin_plain, glibc_sin),
            (0, Vec::new()),
            "sin"
        );
        if std::arch::is_x86_feature_detected!("fma") {
            let (fe, _) = mismatches(&xs, fused_exp, glibc_exp);
            let (fs, _) = mismatches(&ys, fused_sin, glibc_sin);
            assert!(
                fe > 1000 && fs > 500,
                "the builds differ on {fe} exp and {fs} sin arguments"
            );
        }
    }

    #[test]
    fn plain_builds_are_glibcs_variant_without_fma() {
        if !glibc_fuses() {
            check_plain_against_this_glibc();
            return;
        }
        let out = std::process::Command::new(std::env::current_exe().unwrap())
            .args([
                "maths::glibc::tests::no_fma_child",
                "--exact",
                "--ignored",
                "--nocapture",
            ])
            .env("GLIBC_TUNABLES", "glibc.cpu.hwcaps=-AVX2,-FMA")
            .env(CHILD, "1")
            .output()
            .unwrap();
        let text = std::string::String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success() && text.contains("1 passed"),
            "the child with glibc's non-FMA variants failed:\n{text}\n{}",
            std::string::String::from_utf8_lossy(&out.stderr)
        );
    }

    /// Run by `plain_builds_are_glibcs_variant_without_fma` in a child process.
    #[test]
    #[ignore = "run by plain_builds_are_glibcs_variant_without_fma, with glibc told not to fuse"]
    fn no_fma_child() {
        assert!(
            std::env::var_os(CHILD).is_some(),
            "only meaningful in the child process"
        );
        check_plain_against_this_glibc();
    }
}
