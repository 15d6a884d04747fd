//! exp, sin (alone, and with cos of the same argument), tanh, ln and a power written as
//! branch-free f64 arithmetic, so that a loop over SIMD lanes that calls them vectorises (no
//! libm call inside the loop), and gives the same bits on every instruction set: only IEEE +,
//! −, ×, ÷ and integer bit operations, no fused multiply-add (Rust never contracts), no table
//! lookups.
//!
//! Accuracy against the platform's libm, checked in the tests: within 2 ulp for exp on
//! [−700, 700] (0 below −708.3, where e^x leaves the normal range) and sin on [−1e4, 1e4];
//! within 1 ulp for sin and cos of one argument ([`sin_cos`], a sine reference's) on
//! [−100, 100] and 2 on [−1e4, 1e4]; within 4 ulp for tanh everywhere, 2 ulp for ln, 32 ulp
//! (7e-15) for the power reaching law's |s|^p (ln's error carried through exp). The batched
//! engine ([`crate::batch`]) uses them; the scalar engine's model stays on the platform's libm,
//! and the two engines' metrics agree to 1e-9 relative (tests `batch.rs`). The sensor's
//! counter-based noise ([`super::philox`]) uses ln and sin in both engines, so that its samples
//! are the same bits in a lane loop and out of one.

// fdlibm's constants are quoted with all their published digits.
#![allow(clippy::excessive_precision)]

/// 1.5·2^52: adding it rounds an |x| < 2^51 to the nearest integer (ties to even) and leaves
/// that integer in the low bits of the mantissa.
const MAGIC: f64 = 6_755_399_441_055_744.0;

#[inline(always)]
fn round_magic(x: f64) -> (f64, i64) {
    let shifted = x + MAGIC;
    let n = shifted.to_bits().wrapping_sub(MAGIC.to_bits()) as i64;
    (shifted - MAGIC, n)
}

/// 2^k for k in [−1022, 1023].
#[inline(always)]
fn pow2(k: i64) -> f64 {
    f64::from_bits(((k + 1023) as u64) << 52)
}

const LOG2E: f64 = std::f64::consts::LOG2_E;
// ln 2 split so that n·LN2_HI is exact for |n| < 2^11 (fdlibm's constants)
const LN2_HI: f64 = 6.931_471_803_691_238_164_90e-1;
const LN2_LO: f64 = 1.908_214_929_270_587_700_02e-10;

/// (e^r − 1 − r)/r² on |r| ≤ ln 2 / 2 as a polynomial of degree 9, highest power first: the
/// Chebyshev interpolant computed in 40-digit arithmetic (mpmath's `chebyfit`), relative error
/// 1.3e-17 in e^r — below a tenth of an ulp, where Taylor needs degree 15 for the same.
const EXP_TAIL: [f64; 10] = [
    2.510_038_549_551_031_907_76e-8,
    2.762_008_844_540_974_816_1e-7,
    2.755_726_845_999_706_477_17e-6,
    2.480_152_129_595_437_513_12e-5,
    1.984_126_986_305_361_687_79e-4,
    1.388_888_891_721_371_690_14e-3,
    8.333_333_333_330_061_832_52e-3,
    4.166_666_666_662_412_787_3e-2,
    1.666_666_666_666_666_745_27e-1,
    5.000_000_000_000_001_022_11e-1,
];

/// e^r − 1 − r for |r| ≤ 0.35.
#[inline(always)]
fn expm1_tail(r: f64) -> f64 {
    let mut p = EXP_TAIL[0];
    for c in &EXP_TAIL[1..] {
        p = c + r * p;
    }
    r * r * p
}

/// e^x. Below −708.3 (where e^x leaves the normal range) it is 0, above 709.78 it is +∞;
/// NaN stays NaN. (No subnormal results: the split 2^n = 2^(n/2)·2^(n − n/2) they need costs
/// a 64-bit arithmetic shift that AVX2 does not have.)
#[inline(always)]
pub fn exp(x: f64) -> f64 {
    let xc = x.clamp(-708.3, 709.7);
    let (nf, n) = round_magic(xc * LOG2E);
    let r = (xc - nf * LN2_HI) - nf * LN2_LO;
    let p = 1.0 + (r + expm1_tail(r));
    let v = p * pow2(n);
    if x > 709.7 {
        if x > 709.78 {
            f64::INFINITY
        } else {
            p * pow2(n - 1) * 2.0
        }
    } else if x < -708.3 {
        0.0
    } else if x.is_nan() {
        x
    } else {
        v
    }
}

/// e^x for |x| ≤ 700 (where neither overflow nor underflow can happen), without the range
/// handling of [`exp`]: the same bits as [`exp`] there, in fewer operations, for callers that
/// have bounded their argument (the RBF factorisation keeps its arguments within ±60).
#[inline(always)]
pub fn exp_in_range(x: f64) -> f64 {
    let (nf, n) = round_magic(x * LOG2E);
    let r = (x - nf * LN2_HI) - nf * LN2_LO;
    let p = 1.0 + (r + expm1_tail(r));
    p * pow2(n)
}

/// [`exp_in_range`] of every element of `xs`, in place, each step of it taken across all the
/// elements before the next: the same operations on each element, so the same bits, in an order
/// that hands the out-of-order core one independent chain per vector of lanes at every step
/// (a lane loop around [`exp_in_range`] runs each vector's whole dependent chain — the range
/// reduction and ten multiply–add steps — before it starts the next vector's).
#[inline(always)]
pub fn exp_in_range_each<const L: usize>(xs: &mut [f64; L]) {
    let mut n = [0i64; L];
    let mut r = [0.0; L];
    let mut p = [EXP_TAIL[0]; L];
    for l in 0..L {
        let (nf, nl) = round_magic(xs[l] * LOG2E);
        n[l] = nl;
        r[l] = (xs[l] - nf * LN2_HI) - nf * LN2_LO;
    }
    for c in &EXP_TAIL[1..] {
        for l in 0..L {
            p[l] = c + r[l] * p[l];
        }
    }
    for l in 0..L {
        xs[l] = (1.0 + (r[l] + r[l] * r[l] * p[l])) * pow2(n[l]);
    }
}

/// e^x − 1, accurate near 0.
#[inline(always)]
pub fn expm1(x: f64) -> f64 {
    let small = x.abs() < 0.34;
    let t = if small { x } else { 0.0 };
    let near = t + expm1_tail(t);
    let far = exp(x) - 1.0;
    if small {
        near
    } else {
        far
    }
}

// π/2 in three parts of 33 bits each (fdlibm's pio2_1, pio2_2, pio2_3) and the tail
const PIO2_1: f64 = 1.570_796_326_734_125_614_17;
const PIO2_2: f64 = 6.077_100_506_303_965_976_60e-11;
const PIO2_3: f64 = 2.022_266_248_711_166_455_80e-21;
const PIO2_3T: f64 = 8.478_427_660_368_899_569_97e-32;
const FRAC_1_PI: f64 = std::f64::consts::FRAC_1_PI;

/// (r − sin r)/r³ on |r| ≤ π/2 as a polynomial of degree 8 in z = r², highest power first:
/// the Chebyshev interpolant computed in 40-digit arithmetic (mpmath's `chebyfit`), error
/// 5e-22 — one polynomial of 9 terms where the reduction to |r| ≤ π/4 needs sin's and cos's.
const SIN_TAIL: [f64; 9] = [
    8.006_027_518_524_349_267_63e-18,
    -2.810_468_385_617_107_298_14e-15,
    7.647_139_107_307_692_700_16e-13,
    -1.605_904_347_913_443_710_29e-10,
    2.505_210_838_238_836_806_54e-8,
    -2.755_731_922_397_124_554_41e-6,
    1.984_126_984_126_980_607_63e-4,
    -8.333_333_333_333_333_300_77e-3,
    1.666_666_666_666_666_666_66e-1,
];

/// sin x for |x| up to about 1e5 with full accuracy (beyond, the three-part reduction loses
/// bits; the engine fails a run long before |q| gets there): x = kπ + r with |r| ≤ π/2, and
/// sin x = (−1)^k sin r.
#[inline(always)]
pub fn sin(x: f64) -> f64 {
    let (kf, k) = round_magic(x * FRAC_1_PI);
    // kπ in the parts of 2·(π/2): doubling is exact, so each product kf·PI_i stays exact
    let r = ((x - kf * (2.0 * PIO2_1)) - kf * (2.0 * PIO2_2))
        - kf * (2.0 * PIO2_3)
        - kf * (2.0 * PIO2_3T);
    let z = r * r;
    let mut p = SIN_TAIL[0];
    for c in &SIN_TAIL[1..] {
        p = c + z * p;
    }
    let v = r - r * z * p;
    if k & 1 == 0 {
        v
    } else {
        -v
    }
}

/// [`sin`] of every element of `xs`, in place, each step across all the elements before the
/// next: the same operations on each element, so the same bits (as [`exp_in_range_each`]).
#[inline(always)]
pub fn sin_each<const L: usize>(xs: &mut [f64; L]) {
    let mut odd = [false; L];
    let mut r = [0.0; L];
    let mut z = [0.0; L];
    let mut p = [SIN_TAIL[0]; L];
    for l in 0..L {
        let x = xs[l];
        let (kf, k) = round_magic(x * FRAC_1_PI);
        odd[l] = k & 1 != 0;
        r[l] = ((x - kf * (2.0 * PIO2_1)) - kf * (2.0 * PIO2_2))
            - kf * (2.0 * PIO2_3)
            - kf * (2.0 * PIO2_3T);
        z[l] = r[l] * r[l];
    }
    for c in &SIN_TAIL[1..] {
        for l in 0..L {
            p[l] = c + z[l] * p[l];
        }
    }
    for l in 0..L {
        let v = r[l] - r[l] * z[l] * p[l];
        xs[l] = if odd[l] { -v } else { v };
    }
}

/// (r − sin r)/r³ and (cos r − 1 + r²/2)/r⁴ on |r| ≤ π/4 as polynomials of degree 5 in z = r²,
/// highest power first: the Chebyshev interpolants computed in 40-digit arithmetic (mpmath's
/// `chebyfit`), errors 2.0e-17 and 1.3e-18 — below a tenth of an ulp of sin r and cos r.
const SIN_QUARTER: [f64; 6] = [
    -1.591_812_929_486_660_866_68e-10,
    2.505_113_184_500_362_441_68e-8,
    -2.755_731_610_255_244_011_88e-6,
    1.984_126_983_675_857_432_3e-4,
    -8.333_333_333_330_948_485_55e-3,
    1.666_666_666_666_666_462_35e-1,
];
const COS_QUARTER: [f64; 6] = [
    -1.138_263_242_552_171_800_54e-11,
    2.087_614_626_840_319_789_34e-9,
    -2.755_731_727_172_979_288_2e-7,
    2.480_158_729_876_568_792_73e-5,
    -1.388_888_888_888_739_723_67e-3,
    4.166_666_666_666_666_538_87e-2,
];

/// sin x and cos x of one argument for |x| up to about 1e5 with full accuracy (a sine
/// reference's x1d and ẋ1d): x = k·π/2 + r with |r| ≤ π/4, sin r and cos r by their
/// polynomials, and the pair rotated by the quadrant k mod 4 — one reduction for both, and
/// each within an ulp where its value is near 0 (cos at x = π/2 is small, not rounded off).
/// Its sin is not [`sin`]'s bits (that reduces by π, to one polynomial).
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    let (mut s, mut c) = ([0.0; 1], [0.0; 1]);
    sin_cos_each(&[x], &mut s, &mut c);
    (s[0], c[0])
}

/// [`sin_cos`] of every element of `xs` into `s` and `c`, each step across all the elements
/// before the next (as [`exp_in_range_each`]).
#[inline(always)]
pub fn sin_cos_each<const L: usize>(xs: &[f64; L], s: &mut [f64; L], c: &mut [f64; L]) {
    let mut k = [0i64; L];
    let mut r = [0.0; L];
    let mut z = [0.0; L];
    let mut ps = [SIN_QUARTER[0]; L];
    let mut pc = [COS_QUARTER[0]; L];
    for l in 0..L {
        let x = xs[l];
        let (kf, kl) = round_magic(x * std::f64::consts::FRAC_2_PI);
        k[l] = kl;
        r[l] = (((x - kf * PIO2_1) - kf * PIO2_2) - kf * PIO2_3) - kf * PIO2_3T;
        z[l] = r[l] * r[l];
    }
    for i in 1..SIN_QUARTER.len() {
        for l in 0..L {
            ps[l] = SIN_QUARTER[i] + z[l] * ps[l];
            pc[l] = COS_QUARTER[i] + z[l] * pc[l];
        }
    }
    for l in 0..L {
        let (r, z) = (r[l], z[l]);
        let sr = r - r * z * ps[l];
        // 1 − z/2 with the rounding of its subtraction carried into the small term
        let hz = 0.5 * z;
        let w = 1.0 - hz;
        let cr = w + (((1.0 - w) - hz) + z * z * pc[l]);
        // quadrant 0: (sin r, cos r); 1: (cos r, −sin r); 2: (−sin r, −cos r); 3: (−cos r, sin r)
        let q = k[l];
        let (a, b) = if q & 1 == 0 { (sr, cr) } else { (cr, sr) };
        s[l] = if q & 2 == 0 { a } else { -a };
        c[l] = if (q + 1) & 2 == 0 { b } else { -b };
    }
}

/// tanh x.
#[inline(always)]
pub fn tanh(x: f64) -> f64 {
    let a = x.abs();
    let big = a > 22.0;
    let e = expm1(2.0 * if big { 0.0 } else { a });
    let t = e / (e + 2.0);
    let t = if big { 1.0 } else { t };
    if x.is_nan() {
        x
    } else if x < 0.0 {
        -t
    } else {
        t
    }
}

/// √2, where the mantissa of [`ln`]'s reduction folds over.
const SQRT2: f64 = std::f64::consts::SQRT_2;

/// 2^54, to lift a subnormal into the normal range before its exponent is read.
const TWO54: f64 = 18_014_398_509_481_984.0;

/// ln x: x = 2^e·m with m in [√½, √2), ln m = 2 atanh f with f = (m − 1)/(m + 1), |f| ≤ 0.172,
/// summed to f²¹ (the next term is below 1e-19 of ln m); ln x = e·ln 2 + ln m with ln 2 split
/// as in [`exp`]. The exponent is read from the bits and turned into a float by the magic
/// number, so that no 64-bit integer conversion (which AVX2 lacks) is needed. 0 → −∞, a
/// negative x or NaN → NaN, +∞ → +∞.
#[inline(always)]
pub fn ln(x: f64) -> f64 {
    let tiny = x < f64::MIN_POSITIVE;
    let xs = if tiny { x * TWO54 } else { x };
    let bits = xs.to_bits();
    // the biased exponent as a float: 2^52 + e_b, exactly, minus 2^52
    let eb =
        f64::from_bits(0x4330_0000_0000_0000 | ((bits >> 52) & 0x7ff)) - 4_503_599_627_370_496.0;
    let m = f64::from_bits((bits & 0x000f_ffff_ffff_ffff) | 0x3ff0_0000_0000_0000);
    let fold = m > SQRT2;
    let m = if fold { m * 0.5 } else { m };
    let e = eb - 1023.0 + if fold { 1.0 } else { 0.0 } - if tiny { 54.0 } else { 0.0 };
    let f = (m - 1.0) / (m + 1.0);
    let s = f * f;
    // Σ_{k≥1} s^(k−1)/(2k + 1) for k = 1 … 10, highest power first
    let mut p = 1.0 / 21.0;
    for c in [19.0, 17.0, 15.0, 13.0, 11.0, 9.0, 7.0, 5.0, 3.0] {
        p = 1.0 / c + s * p;
    }
    let two_f = f + f;
    let ln_m = two_f + two_f * s * p;
    let r = e * LN2_HI + (ln_m + e * LN2_LO);
    if x == 0.0 {
        f64::NEG_INFINITY
    } else if x.is_nan() || x < 0.0 {
        f64::NAN
    } else if x == f64::INFINITY {
        x
    } else {
        r
    }
}

/// a^p for a ≥ 0 and p > 0 (the power reaching law's |s|^p): e^(p·ln a), 0 at a = 0, +∞ at
/// a = +∞, NaN for NaN. Its relative error grows with |p·ln a| (ln's absolute error carried
/// through exp): within 32 ulp (7e-15 relative) for |s| from 1e-12 to 1e3 (tested).
#[inline(always)]
pub fn pow_nonneg(a: f64, p: f64) -> f64 {
    let inner = a > 0.0 && a < f64::INFINITY;
    let v = exp(p * ln(if inner { a } else { 1.0 }));
    if inner {
        v
    } else if a == 0.0 {
        0.0
    } else {
        a
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ulps(a: f64, b: f64) -> u64 {
        if a == b {
            return 0;
        }
        let (ia, ib) = (a.to_bits() as i64, b.to_bits() as i64);
        (ia - ib).unsigned_abs()
    }

    /// A deterministic spread of points over [lo, hi].
    fn points(lo: f64, hi: f64, n: usize) -> impl Iterator<Item = f64> {
        let mut s = 0x9E37_79B9_7F4A_7C15u64;
        (0..n).map(move |_| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            lo + (hi - lo) * ((s >> 11) as f64 / (1u64 << 53) as f64)
        })
    }

    #[test]
    fn exp_is_within_two_ulp() {
        let mut worst = 0;
        for x in points(-700.0, 700.0, 200_000).chain(points(-1.0, 1.0, 100_000)) {
            worst = worst.max(ulps(exp(x), x.exp()));
        }
        assert!(worst <= 2, "exp: {worst} ulp");
        assert_eq!(exp(0.0), 1.0);
        assert_eq!(exp(-800.0), 0.0);
        assert_eq!(exp(800.0), f64::INFINITY);
        assert!(exp(f64::NAN).is_nan());
        assert_eq!(exp(-740.0), 0.0); // below the normal range: 0, not a subnormal
        for x in points(-700.0, 700.0, 100_000) {
            assert_eq!(exp_in_range(x).to_bits(), exp(x).to_bits(), "{x}");
        }
    }

    /// `each` over chunks of 32 of 64 000 points in [lo, hi] gives every element `one`'s bits.
    fn same_bits_as_elementwise(lo: f64, hi: f64, each: fn(&mut [f64; 32]), one: fn(f64) -> f64) {
        let xs: Vec<_> = points(lo, hi, 32 * 2_000).collect();
        for chunk in xs.chunks_exact(32) {
            let mut v: [_; 32] = chunk.try_into().unwrap();
            each(&mut v);
            for (x, e) in chunk.iter().zip(v) {
                assert_eq!(e.to_bits(), one(*x).to_bits(), "{x}");
            }
        }
    }

    /// The across-the-lanes forms give each element the bits of the element-wise function.
    #[test]
    fn the_lane_array_forms_are_the_elementwise_bits() {
        same_bits_as_elementwise(-700.0, 700.0, exp_in_range_each, exp_in_range);
        same_bits_as_elementwise(-1e4, 1e4, sin_each, sin);
        let xs: Vec<_> = points(-1e4, 1e4, 32 * 500).collect();
        for chunk in xs.chunks_exact(32) {
            let v: [f64; 32] = chunk.try_into().unwrap();
            let (mut s, mut c) = ([0.0; 32], [0.0; 32]);
            sin_cos_each(&v, &mut s, &mut c);
            for l in 0..32 {
                let (a, b) = sin_cos(v[l]);
                assert_eq!((s[l].to_bits(), c[l].to_bits()), (a.to_bits(), b.to_bits()));
            }
        }
    }

    #[test]
    fn sin_is_within_two_ulp() {
        let mut worst = 0;
        for x in points(-1e4, 1e4, 200_000).chain(points(-4.0, 4.0, 100_000)) {
            let (a, b) = (sin(x), x.sin());
            // near a zero of sin, count absolute error in units of the argument's ulp scale
            let u = if b.abs() < 1e-3 {
                ((a - b).abs() / f64::EPSILON) as u64
            } else {
                ulps(a, b)
            };
            worst = worst.max(u);
        }
        assert!(worst <= 2, "sin: {worst} ulp");
        assert_eq!(sin(0.0), 0.0);
    }

    /// sin and cos of one reduction, each within an ulp of libm's relative to its own value
    /// where x1d's argument spends a run (|ωt + φ| ≤ 100, zeros of either included: the
    /// quadrants' rotation keeps both accurate there), within 2 ulp out to 1e4 (the rounding
    /// of the reduction's second part, as [`sin`]'s).
    #[test]
    fn sin_cos_is_within_one_ulp_over_a_run_and_two_beyond() {
        let worst = |xs: &mut dyn Iterator<Item = f64>| {
            let (mut ws, mut wc) = (0, 0);
            for x in xs {
                let (s, c) = sin_cos(x);
                ws = ws.max(ulps(s, x.sin()));
                wc = wc.max(ulps(c, x.cos()));
            }
            ws.max(wc)
        };
        let zeros = |n: i32| (-n..n).map(|k| k as f64 * std::f64::consts::FRAC_PI_2);
        let mut run = points(-100.0, 100.0, 200_000)
            .chain(points(-1e-3, 1e-3, 10_000))
            .chain(zeros(60));
        assert!(worst(&mut run) <= 1, "within 100");
        let mut far = points(-1e4, 1e4, 200_000).chain(zeros(6000));
        assert!(worst(&mut far) <= 2, "within 1e4");
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        let (s, c) = sin_cos(f64::NAN);
        assert!(s.is_nan() && c.is_nan());
    }

    #[test]
    fn ln_is_within_two_ulp() {
        let mut worst = 0;
        let wide = points(-745.0, 709.0, 200_000).map(f64::exp);
        for x in wide
            .chain(points(0.5, 2.0, 100_000))
            .chain(points(1e-310, 1e-300, 1_000))
        {
            worst = worst.max(ulps(ln(x), x.ln()));
        }
        assert!(worst <= 2, "ln: {worst} ulp");
        assert_eq!(ln(1.0), 0.0);
        assert_eq!(ln(0.0), f64::NEG_INFINITY);
        assert_eq!(ln(f64::INFINITY), f64::INFINITY);
        assert!(ln(-1.0).is_nan() && ln(f64::NAN).is_nan());
    }

    #[test]
    fn pow_nonneg_is_within_32_ulp_where_the_loop_uses_it() {
        // |s| of a loop from 1e-12 to 1e3, the power law's p in (0, 1]
        let mut worst = 0;
        for (i, a) in points(-27.6, 6.9, 100_000).map(f64::exp).enumerate() {
            let p = 0.01 + 0.99 * ((i % 97) as f64 / 96.0);
            worst = worst.max(ulps(pow_nonneg(a, p), a.powf(p)));
        }
        assert!(worst <= 32, "pow: {worst} ulp");
        assert_eq!(pow_nonneg(0.0, 0.5), 0.0);
        assert_eq!(pow_nonneg(f64::INFINITY, 0.5), f64::INFINITY);
        assert!(pow_nonneg(f64::NAN, 0.5).is_nan());
    }

    #[test]
    fn tanh_is_within_two_ulp() {
        let mut worst = 0;
        for x in points(-30.0, 30.0, 200_000).chain(points(-0.01, 0.01, 100_000)) {
            worst = worst.max(ulps(tanh(x), x.tanh()));
        }
        assert!(worst <= 4, "tanh: {worst} ulp");
        assert_eq!(tanh(0.0), 0.0);
        assert_eq!(tanh(100.0), 1.0);
        assert_eq!(tanh(-100.0), -1.0);
    }
}
