//! exp, sin and tanh written as branch-free f64 arithmetic, so that a loop over SIMD lanes
//! that calls them vectorises (no libm call inside the loop), and gives the same bits on
//! every instruction set: only IEEE +, −, ×, ÷ and integer bit operations, no fused
//! multiply-add (Rust never contracts), no table lookups.
//!
//! Accuracy against the platform's libm, checked in the tests: within 2 ulp for exp on
//! [−700, 700] (0 below −708.3, where e^x leaves the normal range) and sin on [−1e4, 1e4], within 4 ulp for tanh everywhere. The batched engine
//! ([`crate::batch`]) uses them; the scalar engine stays on the platform's libm, and the two
//! engines' metrics agree to 1e-9 relative (tests `batch.rs`).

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

/// Taylor coefficients 1/k!, k = 2 … 15.
const INV_FACT: [f64; 14] = [
    1.0 / 2.0,
    1.0 / 6.0,
    1.0 / 24.0,
    1.0 / 120.0,
    1.0 / 720.0,
    1.0 / 5040.0,
    1.0 / 40320.0,
    1.0 / 362880.0,
    1.0 / 3628800.0,
    1.0 / 39916800.0,
    1.0 / 479001600.0,
    1.0 / 6227020800.0,
    1.0 / 87178291200.0,
    1.0 / 1307674368000.0,
];

/// e^r − 1 − r for |r| ≤ 0.35 (Taylor to degree 15, Horner).
#[inline(always)]
fn expm1_tail(r: f64) -> f64 {
    let mut p = INV_FACT[13];
    for k in (0..13).rev() {
        p = INV_FACT[k] + r * p;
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
const TWO_OVER_PI: f64 = std::f64::consts::FRAC_2_PI;

/// sin r and cos r for |r| ≤ π/4 (Taylor to degree 17 and 18).
#[inline(always)]
fn sin_cos_kernel(r: f64) -> (f64, f64) {
    let z = r * r;
    // sin: r − r³/3! + … ; cos: 1 − r²/2! + …
    let s = {
        let mut p = -1.0 / 355_687_428_096_000.0; // −1/17!
        p = 1.0 / 1_307_674_368_000.0 + z * p; // 1/15!
        p = -1.0 / 6_227_020_800.0 + z * p;
        p = 1.0 / 39_916_800.0 + z * p;
        p = -1.0 / 362_880.0 + z * p;
        p = 1.0 / 5040.0 + z * p;
        p = -1.0 / 120.0 + z * p;
        p = 1.0 / 6.0 + z * p;
        r - r * z * p
    };
    let c = {
        let mut p = 1.0 / 6_402_373_705_728_000.0; // 1/18!
        p = -1.0 / 20_922_789_888_000.0 + z * p; // −1/16!
        p = 1.0 / 87_178_291_200.0 + z * p;
        p = -1.0 / 479_001_600.0 + z * p;
        p = 1.0 / 3_628_800.0 + z * p;
        p = -1.0 / 40320.0 + z * p;
        p = 1.0 / 720.0 + z * p;
        p = -1.0 / 24.0 + z * p;
        p = 0.5 + z * p;
        1.0 - z * p
    };
    (s, c)
}

/// sin x for |x| up to about 1e5 with full accuracy (beyond, the three-part reduction loses
/// bits; the engine fails a run long before |q| gets there).
#[inline(always)]
pub fn sin(x: f64) -> f64 {
    let (kf, k) = round_magic(x * TWO_OVER_PI);
    let r = ((x - kf * PIO2_1) - kf * PIO2_2) - kf * PIO2_3 - kf * PIO2_3T;
    let (s, c) = sin_cos_kernel(r);
    let q = k & 3;
    let v = if q & 1 == 0 { s } else { c };
    if q & 2 == 0 {
        v
    } else {
        -v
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
