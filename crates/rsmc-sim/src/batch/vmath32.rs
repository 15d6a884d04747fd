//! The f32 counterparts of [`crate::sim::vmath`] for the batched engine's f32 lanes
//! (`simulation.precision = "f32"`): exp, sin, tanh, ln and the power law's |s|^p as
//! branch-free f32 arithmetic — IEEE +, −, ×, ÷ and 32-bit integer bit operations only, so that
//! a loop over lanes vectorises and gives the same bits on every instruction set.
//!
//! The polynomials are Taylor's, cut where the next term is below a twentieth of an f32 ulp on
//! the reduced range (f32 needs no minimax fit to reach its last bit). The range reductions are
//! Cephes' (`expf`, `sinf`): ln 2 and π split so that n·part is exact for the n a loop meets.
//! Accuracy against the platform's f32 libm, checked in the tests: within 2 ulp for exp, sin,
//! ln, 4 ulp for tanh, 64 ulp (8e-6 relative) for |s|^p where the loop uses it.

/// 1.5·2^23: adding it rounds an |x| < 2^22 to the nearest integer (ties to even) and leaves
/// that integer in the low bits of the mantissa.
const MAGIC: f32 = 12_582_912.0;

#[inline(always)]
fn round_magic(x: f32) -> (f32, i32) {
    let shifted = x + MAGIC;
    let n = shifted.to_bits().wrapping_sub(MAGIC.to_bits()) as i32;
    (shifted - MAGIC, n)
}

/// 2^k for k in [−126, 127].
#[inline(always)]
fn pow2(k: i32) -> f32 {
    f32::from_bits(((k + 127) as u32) << 23)
}

const LOG2E: f32 = std::f32::consts::LOG2_E;
// ln 2 = LN2_HI + LN2_LO with LN2_HI of 9 significant bits, so that n·LN2_HI is exact for
// |n| < 2^15 (Cephes' C1, C2)
// (its exact value, 355/512, in full)
#[allow(clippy::excessive_precision)]
const LN2_HI: f32 = 0.693_359_375;
const LN2_LO: f32 = -2.121_944_4e-4;

/// (e^r − 1 − r)/r² on |r| ≤ ln 2 / 2: Taylor's 1/2! … 1/7!, highest power first (the next
/// term, r⁸/8!, is below 3e-9 of e^r there).
const EXP_TAIL: [f32; 6] = [
    1.0 / 5040.0,
    1.0 / 720.0,
    1.0 / 120.0,
    1.0 / 24.0,
    1.0 / 6.0,
    0.5,
];

/// e^r − 1 − r for |r| ≤ 0.35.
#[inline(always)]
fn expm1_tail(r: f32) -> f32 {
    let mut p = EXP_TAIL[0];
    for c in &EXP_TAIL[1..] {
        p = c + r * p;
    }
    r * r * p
}

/// e^x. Below −87.3 (where e^x leaves the normal range) it is 0, above 88.73 it is +∞; NaN
/// stays NaN.
#[inline(always)]
pub fn exp(x: f32) -> f32 {
    let xc = x.clamp(-87.3, 88.3);
    let (nf, n) = round_magic(xc * LOG2E);
    let r = (xc - nf * LN2_HI) - nf * LN2_LO;
    let p = 1.0 + (r + expm1_tail(r));
    let v = p * pow2(n);
    if x > 88.3 {
        if x > 88.72 {
            f32::INFINITY
        } else {
            // n would be 128: 2^127 · 2 in two steps
            let (nf, n) = round_magic(x * LOG2E);
            let r = (x - nf * LN2_HI) - nf * LN2_LO;
            (1.0 + (r + expm1_tail(r))) * pow2(n - 1) * 2.0
        }
    } else if x < -87.3 {
        0.0
    } else if x.is_nan() {
        x
    } else {
        v
    }
}

/// e^x for |x| ≤ 80 (where neither overflow nor underflow can happen), without the range
/// handling of [`exp`]: the same bits as [`exp`] there (the RBF factorisation keeps its
/// arguments within ±60).
#[inline(always)]
pub fn exp_in_range(x: f32) -> f32 {
    let (nf, n) = round_magic(x * LOG2E);
    let r = (x - nf * LN2_HI) - nf * LN2_LO;
    let p = 1.0 + (r + expm1_tail(r));
    p * pow2(n)
}

/// [`exp_in_range`] of every element of `xs`, in place, each step across all the elements
/// before the next: the same operations on each element, so the same bits (as
/// `vmath::exp_in_range_each`).
#[inline(always)]
pub fn exp_in_range_each<const L: usize>(xs: &mut [f32; L]) {
    let mut n = [0i32; L];
    let mut r = [0.0f32; L];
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
pub fn expm1(x: f32) -> f32 {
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

// π in three parts (Cephes' DP1…DP3 of π/4, times 4; exact scalings; written to the digits that
// name the same f32): k·PI_A and k·PI_B are exact for the |k| < 2^12 of a joint angle
const PI_A: f32 = 3.140_625;
const PI_B: f32 = 9.675_026e-4;
const PI_C: f32 = 1.509_958e-7;
const FRAC_1_PI: f32 = std::f32::consts::FRAC_1_PI;

/// (r − sin r)/r³ on |r| ≤ π/2 in z = r²: Taylor's 1/3! … −1/13!, highest power first (the
/// next term is below 7e-10 there).
const SIN_TAIL: [f32; 6] = [
    -1.0 / 6_227_020_800.0,
    1.0 / 39_916_800.0,
    -1.0 / 362_880.0,
    1.0 / 5_040.0,
    -1.0 / 120.0,
    1.0 / 6.0,
];

/// sin x for |x| up to about 1e4 (beyond, the three-part reduction loses bits; the engine
/// fails a run long before |q| gets there): x = kπ + r with |r| ≤ π/2, sin x = (−1)^k sin r.
#[inline(always)]
pub fn sin(x: f32) -> f32 {
    let (kf, k) = round_magic(x * FRAC_1_PI);
    let r = ((x - kf * PI_A) - kf * PI_B) - kf * PI_C;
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
/// next: the same operations on each element, so the same bits (as `vmath::sin_each`).
#[inline(always)]
pub fn sin_each<const L: usize>(xs: &mut [f32; L]) {
    let mut odd = [false; L];
    let mut r = [0.0f32; L];
    let mut z = [0.0f32; L];
    let mut p = [SIN_TAIL[0]; L];
    for l in 0..L {
        let x = xs[l];
        let (kf, k) = round_magic(x * FRAC_1_PI);
        odd[l] = k & 1 != 0;
        r[l] = ((x - kf * PI_A) - kf * PI_B) - kf * PI_C;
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

/// tanh x.
#[inline(always)]
pub fn tanh(x: f32) -> f32 {
    let a = x.abs();
    // tanh 10 = 1 − 4e-9: 1 in f32
    let big = a > 10.0;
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
const SQRT2: f32 = std::f32::consts::SQRT_2;

/// 2^25, to lift a subnormal into the normal range before its exponent is read.
const TWO25: f32 = 33_554_432.0;

/// ln x: x = 2^e·m with m in [√½, √2), ln m = 2 atanh f with f = (m − 1)/(m + 1), |f| ≤ 0.172,
/// summed to f¹¹ (the next term is below 2e-9 of ln m); the exponent read from the bits and
/// turned into a float by the magic number. 0 → −∞, a negative x or NaN → NaN, +∞ → +∞.
#[inline(always)]
pub fn ln(x: f32) -> f32 {
    let tiny = x < f32::MIN_POSITIVE;
    let xs = if tiny { x * TWO25 } else { x };
    let bits = xs.to_bits();
    // the biased exponent as a float: 2^23 + e_b, exactly, minus 2^23
    let eb = f32::from_bits(0x4B00_0000 | ((bits >> 23) & 0xff)) - 8_388_608.0;
    let m = f32::from_bits((bits & 0x007f_ffff) | 0x3f80_0000);
    let fold = m > SQRT2;
    let m = if fold { m * 0.5 } else { m };
    let e = eb - 127.0 + if fold { 1.0 } else { 0.0 } - if tiny { 25.0 } else { 0.0 };
    let f = (m - 1.0) / (m + 1.0);
    let s = f * f;
    // Σ_{k≥1} s^(k−1)/(2k + 1) for k = 1 … 5, highest power first
    let mut p = 1.0 / 11.0;
    for c in [9.0, 7.0, 5.0, 3.0] {
        p = 1.0 / c + s * p;
    }
    let two_f = f + f;
    let ln_m = two_f + two_f * s * p;
    let r = e * LN2_HI + (ln_m + e * LN2_LO);
    if x == 0.0 {
        f32::NEG_INFINITY
    } else if x.is_nan() || x < 0.0 {
        f32::NAN
    } else if x == f32::INFINITY {
        x
    } else {
        r
    }
}

/// a^p for a ≥ 0 and p > 0: e^(p·ln a), 0 at a = 0, +∞ at a = +∞, NaN for NaN (as
/// [`crate::sim::vmath::pow_nonneg`]).
#[inline(always)]
pub fn pow_nonneg(a: f32, p: f32) -> f32 {
    let inner = a > 0.0 && a < f32::INFINITY;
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

    fn ulps(a: f32, b: f32) -> u32 {
        if a == b {
            return 0;
        }
        let (ia, ib) = (a.to_bits() as i32 as i64, b.to_bits() as i32 as i64);
        (ia - ib).unsigned_abs() as u32
    }

    /// A deterministic spread of points over [lo, hi].
    fn points(lo: f32, hi: f32, n: usize) -> impl Iterator<Item = f32> {
        let mut s = 0x9E37_79B9_7F4A_7C15u64;
        (0..n).map(move |_| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            lo + (hi - lo) * ((s >> 40) as f32 / (1u32 << 24) as f32)
        })
    }

    #[test]
    fn exp_is_within_two_ulp() {
        let mut worst = 0;
        for x in points(-87.0, 88.7, 200_000).chain(points(-1.0, 1.0, 100_000)) {
            worst = worst.max(ulps(exp(x), x.exp()));
        }
        assert!(worst <= 2, "exp: {worst} ulp");
        assert_eq!(exp(0.0), 1.0);
        assert_eq!(exp(-100.0), 0.0);
        assert_eq!(exp(100.0), f32::INFINITY);
        assert!(exp(f32::NAN).is_nan());
        for x in points(-80.0, 80.0, 100_000) {
            assert_eq!(exp_in_range(x).to_bits(), exp(x).to_bits(), "{x}");
        }
    }

    /// `each` over chunks of 32 of 64 000 points in [lo, hi] gives every element `one`'s bits.
    fn same_bits_as_elementwise(lo: f32, hi: f32, each: fn(&mut [f32; 32]), one: fn(f32) -> f32) {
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
        same_bits_as_elementwise(-80.0, 80.0, exp_in_range_each, exp_in_range);
        same_bits_as_elementwise(-1e3, 1e3, sin_each, sin);
    }

    #[test]
    fn sin_is_within_two_ulp() {
        let mut worst = 0;
        for x in points(-1e3, 1e3, 200_000).chain(points(-4.0, 4.0, 100_000)) {
            let (a, b) = (sin(x), x.sin());
            // near a zero of sin, count absolute error in units of f32's epsilon
            let u = if b.abs() < 1e-2 {
                ((a - b).abs() / f32::EPSILON) as u32
            } else {
                ulps(a, b)
            };
            worst = worst.max(u);
        }
        assert!(worst <= 2, "sin: {worst} ulp");
        assert_eq!(sin(0.0), 0.0);
    }

    #[test]
    fn ln_is_within_two_ulp() {
        let mut worst = 0;
        let wide = points(-87.0, 88.0, 200_000).map(f32::exp);
        for x in wide
            .chain(points(0.5, 2.0, 100_000))
            .chain(points(1e-44, 1e-39, 1_000))
        {
            worst = worst.max(ulps(ln(x), x.ln()));
        }
        assert!(worst <= 2, "ln: {worst} ulp");
        assert_eq!(ln(1.0), 0.0);
        assert_eq!(ln(0.0), f32::NEG_INFINITY);
        assert_eq!(ln(f32::INFINITY), f32::INFINITY);
        assert!(ln(-1.0).is_nan() && ln(f32::NAN).is_nan());
    }

    #[test]
    fn pow_nonneg_is_within_64_ulp_where_the_loop_uses_it() {
        // |s| of a loop from 1e-12 to 1e3, the power law's p in (0, 1]
        let mut worst = 0;
        for (i, a) in points(-27.6, 6.9, 100_000).map(f32::exp).enumerate() {
            let p = 0.01 + 0.99 * ((i % 97) as f32 / 96.0);
            worst = worst.max(ulps(pow_nonneg(a, p), a.powf(p)));
        }
        assert!(worst <= 64, "pow: {worst} ulp");
        assert_eq!(pow_nonneg(0.0, 0.5), 0.0);
        assert_eq!(pow_nonneg(f32::INFINITY, 0.5), f32::INFINITY);
        assert!(pow_nonneg(f32::NAN, 0.5).is_nan());
    }

    #[test]
    fn tanh_is_within_four_ulp() {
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
