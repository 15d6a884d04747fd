//! The sensor's PCG noise stream with its state open, so that the batched engine can advance
//! every lane's stream in SIMD lanes and draw the scalar sensor's bits.
//!
//! The generator is PCG's multiplicative congruential generator on 128 bits with the XSL RR
//! output (O'Neill, "PCG: a family of simple fast space-efficient statistically good
//! algorithms for random number generation", HMC-CS-2014-0905): state ← state·M mod 2¹²⁸,
//! output (hi ⊕ lo) rotated right by the state's top six bits — the stream `rand_pcg` calls
//! `Pcg64Mcg` (the tests hold [`Mcg128`] to it draw for draw, seeding included).
//!
//! The standard normal on it is `rand_distr`'s ziggurat (Marsaglia and Tsang's, 256 layers):
//! one 64-bit output gives the layer i (its low 8 bits) and u ∈ [−1, 1) (its top 52 bits);
//! x = u·X\[i\] is returned when |x| < X\[i+1\], which is ~98 % of draws; otherwise it draws
//! again. [`first_try`] is that first test, branch-free, and the batched engine redoes the
//! rest with `rand_distr` itself on the lane's generator rewound by one draw — so its normals
//! are `rand_distr`'s bit for bit. The layer table X is read from `rand_distr` through its
//! public sampling API ([`ziggurat_x`]), not copied.

use rand::{RngCore, SeedableRng};
use rand_distr::{Distribution, StandardNormal};
use std::sync::OnceLock;

/// PCG's 128-bit multiplier M (O'Neill's `PCG_DEFAULT_MULTIPLIER_128`).
pub const MULTIPLIER: u128 = 0x2360_ED05_1FC6_5DA4_4385_DF64_9FCC_F645;

/// PCG's MCG 128/64 with the XSL RR output: the stream of `rand_pcg::Pcg64Mcg`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Mcg128 {
    /// The state; odd (an MCG's state keeps its low bit).
    pub state: u128,
}

/// The XSL RR output of a 128-bit state given as its two halves.
#[inline(always)]
fn xsl_rr(lo: u64, hi: u64) -> u64 {
    (hi ^ lo).rotate_right((hi >> 58) as u32)
}

impl RngCore for Mcg128 {
    #[inline]
    fn next_u32(&mut self) -> u32 {
        self.next_u64() as u32
    }

    #[inline]
    fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_mul(MULTIPLIER);
        xsl_rr(self.state as u64, (self.state >> 64) as u64)
    }

    /// Little-endian words of [`Self::next_u64`], a last short word from one more (or from a
    /// [`Self::next_u32`] when it needs four bytes or fewer).
    fn fill_bytes(&mut self, dest: &mut [u8]) {
        let mut chunks = dest.chunks_exact_mut(8);
        for c in &mut chunks {
            c.copy_from_slice(&self.next_u64().to_le_bytes());
        }
        let rest = chunks.into_remainder();
        if rest.len() > 4 {
            let b = self.next_u64().to_le_bytes();
            rest.copy_from_slice(&b[..rest.len()]);
        } else if !rest.is_empty() {
            let b = self.next_u32().to_le_bytes();
            rest.copy_from_slice(&b[..rest.len()]);
        }
    }
}

impl SeedableRng for Mcg128 {
    type Seed = [u8; 16];

    /// The seed read as a little-endian u128, its low bit set.
    fn from_seed(seed: [u8; 16]) -> Self {
        Mcg128 {
            state: u128::from_le_bytes(seed) | 1,
        }
    }
}

impl Mcg128 {
    /// The generator from a state's two halves (a lane's).
    pub fn from_halves(lo: u64, hi: u64) -> Self {
        Mcg128 {
            state: (u128::from(hi) << 64) | u128::from(lo),
        }
    }

    /// The state's two halves (lo, hi).
    pub fn halves(&self) -> (u64, u64) {
        (self.state as u64, (self.state >> 64) as u64)
    }
}

/// One draw of a generator held as its state's halves: (lo', hi', output) with
/// (hi':lo') = (hi:lo)·M mod 2¹²⁸ — in 64-bit arithmetic, the low product from four 32×32-bit
/// ones, so that a loop over lanes vectorises.
#[inline(always)]
pub fn step_halves(lo: u64, hi: u64) -> (u64, u64, u64) {
    const M_LO: u64 = MULTIPLIER as u64;
    const M_HI: u64 = (MULTIPLIER >> 64) as u64;
    const LOW32: u64 = 0xffff_ffff;
    let (a0, a1) = (lo & LOW32, lo >> 32);
    let (b0, b1) = (M_LO & LOW32, M_LO >> 32);
    let (p00, p01, p10, p11) = (a0 * b0, a0 * b1, a1 * b0, a1 * b1);
    // the 128-bit product lo·M_LO: the middle column's carries, then its two halves (the
    // high half fits in 64 bits, so nothing wraps)
    let mid = (p00 >> 32) + (p01 & LOW32) + (p10 & LOW32);
    let new_lo = (p00 & LOW32) | (mid << 32);
    let carry = p11 + (p01 >> 32) + (p10 >> 32) + (mid >> 32);
    let new_hi = carry
        .wrapping_add(lo.wrapping_mul(M_HI))
        .wrapping_add(hi.wrapping_mul(M_LO));
    (new_lo, new_hi, xsl_rr(new_lo, new_hi))
}

/// The first try of `rand_distr`'s ziggurat for the standard normal on the output `bits`,
/// with its layer table `x`: (x, accepted) — x = u·X\[i\] is the normal where accepted. Not
/// accepted: layer 0 (the tail) and 255, which this leaves to `rand_distr`, and |x| ≥ X[i+1],
/// where `rand_distr` draws again.
#[inline(always)]
pub fn first_try(bits: u64, x: &[f64; 257]) -> (f64, bool) {
    let i = (bits & 0xff) as usize;
    // `into_float_with_exponent(1)`: the top 52 bits as a float in [2, 4), then u ∈ [−1, 1)
    let u = f64::from_bits((bits >> 12) | (1024 << 52)) - 3.0;
    let z = u * x[i];
    let inner = (i != 0) & (i != 255);
    (z, inner & (z.abs() < x[i + 1]))
}

/// `rand_distr`'s layer table X\[1..=255\] of the standard normal's ziggurat (X\[0\] and X\[256\]
/// are 0 here: [`first_try`] never accepts layers 0 and 255), read through its public
/// sampling API: a generator scripted to give layer i and u = −½ makes it return −½·X\[i\]
/// exactly (a power of two), accepted at once or, where ½·X\[i\] ≥ X\[i+1\], by the density test
/// with a uniform of 1 − 2⁻⁵³. `None` if that ever needs a third draw or gives a table that
/// is not positive and decreasing (a `rand_distr` that works otherwise): then the engine
/// draws lane by lane.
pub fn ziggurat_x() -> Option<&'static [f64; 257]> {
    static TABLE: OnceLock<Option<[f64; 257]>> = OnceLock::new();
    TABLE.get_or_init(read_table).as_ref()
}

/// A generator that gives two scripted outputs and counts what is asked beyond them.
struct Script {
    outputs: [u64; 2],
    next: usize,
}

impl RngCore for Script {
    fn next_u32(&mut self) -> u32 {
        self.next_u64() as u32
    }

    fn next_u64(&mut self) -> u64 {
        self.next += 1;
        match self.outputs.get(self.next - 1) {
            Some(&v) => v,
            // beyond the script: layer 1 with u = −½, which the ziggurat accepts at once, so
            // that the sample ends and the count shows it
            None => (1 << 62) | 1,
        }
    }

    fn fill_bytes(&mut self, dest: &mut [u8]) {
        dest.fill(0);
    }
}

fn read_table() -> Option<[f64; 257]> {
    let mut x = [0.0; 257];
    for (i, xi) in x.iter_mut().enumerate().take(256).skip(1) {
        // bits 12.. give the mantissa 2⁵⁰ (2.5 in [2, 4), u = −½); bits 0..8 the layer
        let mut g = Script {
            outputs: [(1 << 62) | i as u64, u64::MAX],
            next: 0,
        };
        let z: f64 = StandardNormal.sample(&mut g);
        if g.next > 2 || z.partial_cmp(&0.0) != Some(std::cmp::Ordering::Less) {
            return None;
        }
        *xi = -2.0 * z;
    }
    let decreasing = x[1..256].windows(2).all(|w| w[0] > w[1]) && x[255] > 0.0;
    decreasing.then_some(x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand_pcg::Pcg64Mcg;

    #[test]
    fn the_stream_is_rand_pcg_s_pcg64mcg_seeding_included() {
        for seed in [0u64, 1, 7, 11, 2026, u64::MAX, 0x9E37_79B9_7F4A_7C15] {
            let mut a = Mcg128::seed_from_u64(seed);
            let mut b = Pcg64Mcg::seed_from_u64(seed);
            for k in 0..2_000 {
                assert_eq!(a.next_u64(), b.next_u64(), "seed {seed}, draw {k}");
            }
            assert_eq!(a.next_u32(), b.next_u32());
            for len in 0..20 {
                let (mut x, mut y) = (vec![0u8; len], vec![0u8; len]);
                a.fill_bytes(&mut x);
                b.fill_bytes(&mut y);
                assert_eq!(x, y, "seed {seed}, fill of {len} bytes");
            }
        }
        let mut a = Mcg128::from_seed([3; 16]);
        let mut b = Pcg64Mcg::from_seed([3; 16]);
        assert_eq!(a.next_u64(), b.next_u64());
    }

    #[test]
    fn the_halves_step_is_the_u128_step() {
        let mut src = Pcg64Mcg::seed_from_u64(5);
        let edges = [
            0u64,
            1,
            u64::MAX,
            1 << 63,
            0xffff_ffff,
            0xffff_ffff_0000_0000,
        ];
        let mut states: Vec<(u64, u64)> = Vec::new();
        for &a in &edges {
            for &b in &edges {
                states.push((a, b | 1));
            }
        }
        states.extend((0..20_000).map(|_| (src.next_u64() | 1, src.next_u64())));
        for (lo, hi) in states {
            let mut g = Mcg128::from_halves(lo, hi);
            let out = g.next_u64();
            assert_eq!(step_halves(lo, hi), (g.halves().0, g.halves().1, out));
        }
    }

    #[test]
    fn the_table_is_read_and_the_first_try_with_the_retry_is_rand_distr_s_normal() {
        let x = ziggurat_x().expect("rand_distr's table reads");
        assert!(
            x[1] > 3.0 && x[1] < 4.0,
            "X[1] is the tail's start R ≈ 3.654"
        );
        for seed in [1u64, 2026, 77] {
            let mut ours = Mcg128::seed_from_u64(seed);
            let mut theirs = Pcg64Mcg::seed_from_u64(seed);
            let (mut accepted, n) = (0usize, 200_000);
            for k in 0..n {
                let (lo, hi) = ours.halves();
                let (lo2, hi2, bits) = step_halves(lo, hi);
                let (z, ok) = first_try(bits, x);
                let z = if ok {
                    accepted += 1;
                    ours = Mcg128::from_halves(lo2, hi2);
                    z
                } else {
                    // the retry: rand_distr itself, from the state before the draw
                    StandardNormal.sample(&mut ours)
                };
                let want: f64 = StandardNormal.sample(&mut theirs);
                assert_eq!(z.to_bits(), want.to_bits(), "seed {seed}, draw {k}");
            }
            assert_eq!(
                ours.next_u64(),
                theirs.next_u64(),
                "the streams stay in step"
            );
            // the fast path is most draws (layers 1..=254 inside the next layer's width)
            let rate = accepted as f64 / n as f64;
            assert!((0.95..0.995).contains(&rate), "first-try rate {rate}");
        }
    }
}
