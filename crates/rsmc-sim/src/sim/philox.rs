//! The sensor's counter-based noise stream (`sensor.noise_stream = "philox"`): sample `k` of a
//! seed is a pure function of `(seed, k)`, so SIMD lanes draw their own samples side by side
//! with no generator state to carry, and the scalar engine draws the same bits one at a time.
//!
//! * **Philox4x32-10** (Salmon, Moraes, Dror & Shaw, "Parallel random numbers: as easy as
//!   1, 2, 3", SC 2011; Random123's `philox4x32_10`, cuRAND's `Philox4_32_10`): ten rounds of two
//!   32×32→64-bit products and exclusive ors over a 128-bit counter, keyed by 64 bits. The
//!   counter is `[k mod 2³², k div 2³², channel, 0]` with channel 0 for the sensor; the key is
//!   the seed's two halves. Checked against Random123's published known answers (the tests).
//! * **Box–Muller**: the four output words make two 52-bit uniforms, u₁ in (0, 1] and u₂ in
//!   [0, 1), read straight from the bits into a float's mantissa (no integer conversion, which
//!   AVX2 lacks for 64 bits); r = √(−2 ln u₁), θ = 2π u₂ − π, and the two independent
//!   standard normals are r sin θ (the noise on y) and r cos θ = r sin(θ + π/2) (the noise on
//!   the measured rate). ln and sin are [`super::vmath`]'s — branch-free, the same bits on
//!   every instruction set, in a lane loop and out of one. The smallest u₁ is 2⁻⁵², so
//!   |z| ≤ √(104 ln 2) = 8.49: the normal's tail beyond 8.49σ (probability 2e-17) is cut.
//!
//! The default stream stays the PCG generator with the ziggurat normal (`"pcg"`, sequential):
//! the paper's reproduction, Table 1 and every shipped study's files are drawn from it.

use super::vmath;

const M0: u32 = 0xD251_1F53;
const M1: u32 = 0xCD9E_8D57;
/// The key's Weyl increments (the golden ratio's and √3 − 1's first 32 bits).
const W0: u32 = 0x9E37_79B9;
const W1: u32 = 0xBB67_AE85;

/// Philox4x32 with ten rounds: the four output words of `counter` under `key`.
#[inline(always)]
pub fn philox4x32_10(counter: [u32; 4], key: [u32; 2]) -> [u32; 4] {
    let w = philox4x32_10_wide(counter.map(u64::from), key.map(u64::from));
    w.map(|x| x as u32)
}

/// The low 32 bits.
const LOW: u64 = 0xffff_ffff;

/// [`philox4x32_10`] on 32-bit words held in 64-bit ones (each below 2³² in and out), the
/// form a lane loop vectorises best: a product of two words masked to 32 bits is one
/// unsigned 32×32→64 multiply per lane (`vpmuludq`), with no widening shuffles. Inside, the
/// high halves may hold garbage: only the products read the words, masked, and the outputs
/// are masked once at the end.
#[inline(always)]
fn philox4x32_10_wide(counter: [u64; 4], key: [u64; 2]) -> [u64; 4] {
    let mut c = counter;
    let mut k = key;
    for round in 0..10 {
        if round > 0 {
            k = [k[0] + u64::from(W0), k[1] + u64::from(W1)];
        }
        let p0 = u64::from(M0) * (c[0] & LOW);
        let p1 = u64::from(M1) * (c[2] & LOW);
        c = [(p1 >> 32) ^ c[1] ^ k[0], p1, (p0 >> 32) ^ c[3] ^ k[1], p0];
    }
    c.map(|x| x & LOW)
}

/// The key of a seed: its low and high 32 bits.
#[inline(always)]
pub fn key_of(seed: u64) -> [u32; 2] {
    [seed as u32, (seed >> 32) as u32]
}

/// 1.0's bits: a 52-bit mantissa ored in gives a float in [1, 2).
const ONE_BITS: u64 = 0x3ff0_0000_0000_0000;
const MANTISSA: u64 = (1 << 52) - 1;

/// Box–Muller's radius and angle (r, θ) of sample `k` under `key`: the two normals are
/// r sin θ and r cos θ ([`normal_pair`]).
#[inline(always)]
pub fn polar(key: [u32; 2], k: u64) -> (f64, f64) {
    let w = philox4x32_10_wide([k & LOW, k >> 32, 0, 0], key.map(u64::from));
    let m1 = ((w[0] << 20) | (w[1] >> 12)) & MANTISSA;
    let m2 = ((w[2] << 20) | (w[3] >> 12)) & MANTISSA;
    // 2 − [1, 2) is exact (Sterbenz) and lies in (0, 1]: ln never sees 0
    let u1 = 2.0 - f64::from_bits(ONE_BITS | m1);
    let u2 = f64::from_bits(ONE_BITS | m2) - 1.0;
    let r = (-2.0 * vmath::ln(u1)).sqrt();
    let theta = std::f64::consts::TAU * u2 - std::f64::consts::PI;
    (r, theta)
}

/// The first normal of (r, θ): r sin θ.
#[inline(always)]
pub fn first(r: f64, theta: f64) -> f64 {
    r * vmath::sin(theta)
}

/// The second normal of (r, θ): r cos θ, as r sin(θ + π/2).
#[inline(always)]
pub fn second(r: f64, theta: f64) -> f64 {
    r * vmath::sin(theta + std::f64::consts::FRAC_PI_2)
}

/// The two independent standard normals of sample `k` under `key`.
#[inline(always)]
pub fn normal_pair(key: [u32; 2], k: u64) -> [f64; 2] {
    let (r, theta) = polar(key, k);
    [first(r, theta), second(r, theta)]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Random123's known answers (github.com/DEShawResearch/random123, `tests/kat_vectors`,
    /// the three `philox4x32 10` lines: counter, key, output): all zeros, all ones, and π's
    /// hexadecimal digits. Exact integers.
    #[test]
    fn philox_matches_random123s_known_answers() {
        let cases: [([u32; 4], [u32; 2], [u32; 4]); 3] = [
            (
                [0, 0, 0, 0],
                [0, 0],
                [0x6627_e8d5, 0xe169_c58d, 0xbc57_ac4c, 0x9b00_dbd8],
            ),
            (
                [u32::MAX; 4],
                [u32::MAX; 2],
                [0x408f_276d, 0x41c8_3b0e, 0xa20b_c7c6, 0x6d54_51fd],
            ),
            (
                [0x243f_6a88, 0x85a3_08d3, 0x1319_8a2e, 0x0370_7344],
                [0xa409_3822, 0x299f_31d0],
                [0xd16c_fe09, 0x94fd_cceb, 0x5001_e420, 0x2412_6ea1],
            ),
        ];
        for (ctr, key, want) in cases {
            assert_eq!(
                philox4x32_10(ctr, key),
                want,
                "counter {ctr:08x?} key {key:08x?}"
            );
        }
    }

    /// The normals' moments and tail masses over 200 000 pairs: mean 0, variance 1, no
    /// correlation between the pair or between consecutive samples, kurtosis 3, and the
    /// masses beyond 1, 2, 3σ. Each bound is five standard errors of its estimate at this n
    /// (e.g. the mean's 1/√n = 2.2e-3; the variance's √(2/n) = 3.2e-3), so a wrong transform
    /// (a uniform, a scale off by 1 %, a reused word) fails and sampling error does not.
    #[test]
    fn box_muller_gives_independent_standard_normals() {
        let n = 200_000usize;
        let key = key_of(2026);
        let z: Vec<[f64; 2]> = (0..n as u64).map(|k| normal_pair(key, k)).collect();
        let nf = n as f64;
        for c in 0..2 {
            let x: Vec<f64> = z.iter().map(|p| p[c]).collect();
            let mean = x.iter().sum::<f64>() / nf;
            let var = x.iter().map(|v| v * v).sum::<f64>() / nf;
            let kurt = x.iter().map(|v| v.powi(4)).sum::<f64>() / nf / (var * var);
            assert!(mean.abs() < 5.0 / nf.sqrt(), "channel {c}: mean {mean}");
            assert!(
                (var - 1.0).abs() < 5.0 * (2.0 / nf).sqrt(),
                "channel {c}: var {var}"
            );
            // the kurtosis estimate's standard error is √(24/n) = 0.011
            assert!(
                (kurt - 3.0).abs() < 5.0 * (24.0 / nf).sqrt(),
                "kurtosis {kurt}"
            );
            // P(|z| > 1, 2, 3) of the normal; standard error √(p(1−p)/n)
            for (a, p) in [
                (1.0, 0.317_310_5),
                (2.0, 0.045_500_26),
                (3.0, 0.002_699_796),
            ] {
                let f = x.iter().filter(|v| v.abs() > a).count() as f64 / nf;
                let se = (p * (1.0 - p) / nf).sqrt();
                assert!(
                    (f - p).abs() < 5.0 * se,
                    "channel {c}: P(|z|>{a}) = {f}, want {p}"
                );
            }
            let lag1 = x.windows(2).map(|w| w[0] * w[1]).sum::<f64>() / nf;
            assert!(lag1.abs() < 5.0 / nf.sqrt(), "channel {c}: lag-1 {lag1}");
        }
        let cross = z.iter().map(|p| p[0] * p[1]).sum::<f64>() / nf;
        assert!(cross.abs() < 5.0 / nf.sqrt(), "pair correlation {cross}");
        // a different seed is a different stream
        assert_ne!(normal_pair(key_of(2027), 0), z[0]);
    }

    /// Sample k depends on (seed, k) alone: the stream from any k on is the same whether or
    /// not the earlier samples were drawn, the two halves of a 64-bit seed both count, and
    /// every value is finite at the ends of the uniforms' range.
    #[test]
    fn samples_are_a_function_of_seed_and_index() {
        let key = key_of(0x1234_5678_9abc_def0);
        let later = normal_pair(key, 1_000_003);
        let _ = normal_pair(key, 5);
        assert_eq!(normal_pair(key, 1_000_003), later);
        assert_ne!(
            normal_pair(key_of(0x1234_5678), 7),
            normal_pair(key_of(0x1_1234_5678), 7)
        );
        assert_ne!(normal_pair(key, 1 << 32), normal_pair(key, 0));
        for k in [0, 1, u64::MAX, u64::MAX / 3] {
            let z = normal_pair(key, k);
            assert!(z.iter().all(|v| v.is_finite() && v.abs() <= 8.5), "{z:?}");
        }
    }
}
