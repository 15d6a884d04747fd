//! `fp_peak`: this CPU's f64 vector arithmetic throughput, for the batched kernel's floor
//! (docs/performance.md, "The floor"). Streams of independent multiplies, of independent adds,
//! and of both interleaved, on 4-lane (AVX2) registers — the kernel's instructions: it uses no
//! fused multiply-add (its results must not depend on the instruction set). Enough independent
//! chains (12 registers, or 7 + 7) to cover the latency, so the rate is the pipes' throughput.
//! Prints vector instructions and f64 lane-operations per nanosecond, best of 9. Then the
//! memory pipes the kernel's other instructions use: 4-lane loads (each consumed by an `or`,
//! which any of the vector pipes runs, so the loads bind), 4-lane stores and 4-lane masked
//! stores (`vmaskmovpd`, which LLVM emits for a select of a quantity against itself), all
//! within a 4-KB buffer that stays in the L1 — vector instructions per nanosecond, best of 9;
//! where the CPU has AVX-512, `k`-masked 8-lane stores of all lanes and of half of them. Last,
//! the AVX2 f64 step's own mix of instructions with nothing depending on anything: the rate
//! that, with the step's count, gives its floor at its present instruction count — in a short
//! loop, and as loops of 16 to 96 copies (5.6 to 33 KB of code), the step's own size among
//! them, where the core's front end no longer replays the loop decoded; and laid out as the f64
//! step runs its code — a straight-line part once a round, short loops 8 times — with that part
//! at its size today and cut to three fifths and to a fifth.
use std::hint::black_box;
use std::time::Instant;

const ITERS: usize = 2_000_000;

#[inline(always)]
fn mul_stream(x: &mut [f64; 48], c: f64) {
    for _ in 0..ITERS {
        for v in x.iter_mut() {
            *v *= c;
        }
    }
}

#[inline(always)]
fn add_stream(x: &mut [f64; 48], c: f64) {
    for _ in 0..ITERS {
        for v in x.iter_mut() {
            *v += c;
        }
    }
}

#[inline(always)]
fn mixed_stream(x: &mut [f64; 28], y: &mut [f64; 28], c: f64, d: f64) {
    for _ in 0..ITERS {
        for (a, b) in x.iter_mut().zip(y.iter_mut()) {
            *a *= c;
            *b += d;
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn run(kind: &str) -> f64 {
    let c = black_box(1.000_000_01);
    let t = Instant::now();
    let lane_ops = match kind {
        "mul" => {
            let mut x = black_box([1.0; 48]);
            mul_stream(&mut x, c);
            black_box(x);
            48 * ITERS
        }
        "add" => {
            let mut x = black_box([1.0; 48]);
            add_stream(&mut x, c);
            black_box(x);
            48 * ITERS
        }
        _ => {
            let mut x = black_box([1.0; 28]);
            let mut y = black_box([1.0; 28]);
            mixed_stream(&mut x, &mut y, c, c);
            black_box((x, y));
            56 * ITERS
        }
    };
    lane_ops as f64 / t.elapsed().as_nanos() as f64
}

/// One of the memory streams: its rate per nanosecond.
type Stream = unsafe fn() -> f64;

/// One of the mix's loops: its rate per nanosecond and its bytes.
type MixLoop = unsafe fn() -> (f64, usize);

/// A 4-KB buffer on a cache-line boundary (an `[f64; _]` alone is 8-byte aligned, and a vector
/// that straddles two lines costs two accesses).
#[repr(align(64))]
struct Line([f64; 512]);

/// 4-lane loads per nanosecond, within a 4-KB buffer.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn load_stream() -> f64 {
    use std::arch::x86_64::*;
    const VECTORS: usize = 128;
    let mut buf = black_box(Line([1.0; 4 * VECTORS]));
    let t = Instant::now();
    let p = buf.0.as_mut_ptr();
    // eight accumulators by name, so that they stay in registers
    let z = _mm256_setzero_pd();
    let (mut a0, mut a1, mut a2, mut a3, mut a4, mut a5, mut a6, mut a7) = (z, z, z, z, z, z, z, z);
    for _ in 0..ITERS / 4 {
        for j in (0..VECTORS).step_by(8) {
            // SAFETY: 4·(j + 7) + 3 < 4·VECTORS, inside `buf`
            let q = p.add(4 * j);
            a0 = _mm256_or_pd(a0, _mm256_loadu_pd(q));
            a1 = _mm256_or_pd(a1, _mm256_loadu_pd(q.add(4)));
            a2 = _mm256_or_pd(a2, _mm256_loadu_pd(q.add(8)));
            a3 = _mm256_or_pd(a3, _mm256_loadu_pd(q.add(12)));
            a4 = _mm256_or_pd(a4, _mm256_loadu_pd(q.add(16)));
            a5 = _mm256_or_pd(a5, _mm256_loadu_pd(q.add(20)));
            a6 = _mm256_or_pd(a6, _mm256_loadu_pd(q.add(24)));
            a7 = _mm256_or_pd(a7, _mm256_loadu_pd(q.add(28)));
        }
        black_box(&mut buf);
    }
    black_box((a0, a1, a2, a3, a4, a5, a6, a7));
    (VECTORS * (ITERS / 4)) as f64 / t.elapsed().as_nanos() as f64
}

/// 4-lane stores per nanosecond, within a 4-KB buffer; with `MASKED`, masked stores of lanes 0
/// and 2, as a select in half the lanes would be.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn store_stream<const MASKED: bool>() -> f64 {
    use std::arch::x86_64::*;
    const VECTORS: usize = 128;
    let mut buf = black_box(Line([1.0; 4 * VECTORS]));
    let v = _mm256_set1_pd(black_box(2.0));
    let m = _mm256_set_epi64x(0, -1, 0, -1);
    let t = Instant::now();
    let p = buf.0.as_mut_ptr();
    for _ in 0..ITERS / 4 {
        for j in 0..VECTORS {
            // SAFETY: 4·j + 3 < 4·VECTORS, inside `buf`
            if MASKED {
                _mm256_maskstore_pd(p.add(4 * j), m, v);
            } else {
                _mm256_storeu_pd(p.add(4 * j), v);
            }
        }
        // the stores must happen: the buffer may be read here
        black_box(&mut buf);
    }
    (VECTORS * (ITERS / 4)) as f64 / t.elapsed().as_nanos() as f64
}

/// The AVX2 f64 step's own mix of instructions, one tenth of what callgrind counts per
/// trajectory-step in `batch::run_avx2` (`bench/floor/count.sh`, 611 instructions then), in the
/// same proportions — 19 multiplies (5 with a memory operand), 16 adds (4), 7 stores, 5 loads,
/// 2 broadcasts from memory, 3 blends, 2 compares, 4 other vector operations (`vandpd`), 3
/// integer and control (with the loop's `dec` and `jnz`) — spread evenly, the multiplies on six
/// chains and the adds on five (three of each a block, so their latency is covered), loads
/// from one half of a 4-KB buffer and stores to the other. 59 instructions; the loop adds two.
macro_rules! step_mix_block {
    () => {
        concat!(
            "vmulpd ymm0, ymm0, ymm11\n",
            "vaddpd ymm6, ymm6, ymm11\n",
            "vmovupd ymmword ptr [{p} + 2048], ymm15\n",
            "vmovupd ymm12, ymmword ptr [{p} + 0]\n",
            "vmulpd ymm1, ymm1, ymmword ptr [{p} + 32]\n",
            "vmulpd ymm2, ymm2, ymm11\n",
            "vaddpd ymm7, ymm7, ymm11\n",
            "vaddpd ymm8, ymm8, ymmword ptr [{p} + 64]\n",
            "vandpd ymm14, ymm13, ymm15\n",
            "vblendvpd ymm14, ymm12, ymm13, ymm15\n",
            "vmulpd ymm3, ymm3, ymm11\n",
            "vaddpd ymm9, ymm9, ymm11\n",
            "vmovupd ymmword ptr [{p} + 2080], ymm15\n",
            "vbroadcastsd ymm13, qword ptr [{p} + 24]\n",
            "vcmpltpd ymm14, ymm12, ymm11\n",
            "vmulpd ymm4, ymm4, ymm11\n",
            "vaddpd ymm10, ymm10, ymm11\n",
            "vmovupd ymm12, ymmword ptr [{p} + 128]\n",
            "vmulpd ymm5, ymm5, ymmword ptr [{p} + 160]\n",
            "vmulpd ymm0, ymm0, ymm11\n",
            "vmovupd ymmword ptr [{p} + 2112], ymm15\n",
            "vaddpd ymm6, ymm6, ymm11\n",
            "vaddpd ymm7, ymm7, ymmword ptr [{p} + 192]\n",
            "vandpd ymm14, ymm13, ymm15\n",
            "vmulpd ymm1, ymm1, ymm11\n",
            "vaddpd ymm8, ymm8, ymm11\n",
            "vmulpd ymm2, ymm2, ymm11\n",
            "vblendvpd ymm14, ymm12, ymm13, ymm15\n",
            "add {q}, 1\n",
            "vmovupd ymm13, ymmword ptr [{p} + 224]\n",
            "vmulpd ymm3, ymm3, ymmword ptr [{p} + 256]\n",
            "vmovupd ymmword ptr [{p} + 2144], ymm15\n",
            "vmulpd ymm4, ymm4, ymm11\n",
            "vaddpd ymm9, ymm9, ymm11\n",
            "vmulpd ymm5, ymm5, ymm11\n",
            "vaddpd ymm10, ymm10, ymm11\n",
            "vaddpd ymm6, ymm6, ymmword ptr [{p} + 288]\n",
            "vandpd ymm14, ymm13, ymm15\n",
            "vmovupd ymmword ptr [{p} + 2176], ymm15\n",
            "vmulpd ymm0, ymm0, ymm11\n",
            "vmovupd ymm12, ymmword ptr [{p} + 320]\n",
            "vmulpd ymm1, ymm1, ymmword ptr [{p} + 352]\n",
            "vaddpd ymm7, ymm7, ymm11\n",
            "vbroadcastsd ymm13, qword ptr [{p} + 96]\n",
            "vcmpltpd ymm14, ymm12, ymm11\n",
            "vmulpd ymm2, ymm2, ymm11\n",
            "vmovupd ymmword ptr [{p} + 2208], ymm15\n",
            "vaddpd ymm8, ymm8, ymm11\n",
            "vmulpd ymm3, ymm3, ymm11\n",
            "vblendvpd ymm14, ymm12, ymm13, ymm15\n",
            "vaddpd ymm9, ymm9, ymm11\n",
            "vaddpd ymm10, ymm10, ymmword ptr [{p} + 416]\n",
            "vandpd ymm14, ymm13, ymm15\n",
            "vmulpd ymm4, ymm4, ymm11\n",
            "vmovupd ymm12, ymmword ptr [{p} + 448]\n",
            "vmulpd ymm5, ymm5, ymmword ptr [{p} + 480]\n",
            "vmovupd ymmword ptr [{p} + 2240], ymm15\n",
            "vaddpd ymm6, ymm6, ymm11\n",
            "vmulpd ymm0, ymm0, ymm11\n",
        )
    };
}

/// [`step_mix_block`] eight times over.
macro_rules! eight_blocks {
    () => {
        concat!(
            step_mix_block!(),
            step_mix_block!(),
            step_mix_block!(),
            step_mix_block!(),
            step_mix_block!(),
            step_mix_block!(),
            step_mix_block!(),
            step_mix_block!()
        )
    };
}

/// Defines `$name`: instructions of the AVX2 f64 step's own mix per nanosecond, nothing
/// depending on anything but its own chain, run as `$body` (asm from label `2` to its
/// `jnz 2b`, [`step_mix_block`] `$blocks` times a round and `$control` instructions of loop
/// control), and that code's bytes. In a short loop (one block) its rate is what this core's
/// pipes give the step's instruction count when its dependencies cost nothing: the kernel's
/// floor at its present instruction count. A core decodes a short loop once and then replays it
/// from its cache of decoded instructions (AMD's op cache holds about 4 000); code the size of
/// the step's — `fp_count.py`'s "hot code", executed every batch-step: 4 243 instructions and
/// 26 635 bytes in the f64 step when this was written — is fetched and decoded anew each time
/// round, which can give fewer instructions a cycle. The longer loops ([`one_loop`]) say how
/// many where every instruction is decoded anew; the step's own layout ([`step_layout`]), where
/// its loops are replayed and its straight-line part is not.
macro_rules! mix_fn {
    ($name:ident, $blocks:expr, $control:expr, $body:expr) => {
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx2")]
        unsafe fn $name() -> (f64, usize) {
            use std::arch::asm;
            use std::arch::x86_64::*;
            let iters = ITERS / $blocks;
            let mut buf = black_box(Line([1.0; 512]));
            let one = _mm256_set1_pd(black_box(1.0));
            let c = _mm256_set1_pd(black_box(1.000_000_01));
            let p = buf.0.as_mut_ptr();
            let (start, end): (usize, usize);
            let t = Instant::now();
            // SAFETY: every access is within `buf` (loads below byte 2 048 + 32, stores from
            // 2 048 to 3 968 + 32, of 4 096); AVX2 is enabled for this function and present
            // (checked by the caller); the registers it writes are declared clobbered. `i` and
            // `j` are the step layout's loop counters, zeroed outside the timed code by the
            // other layouts, which have none
            asm!(
                "xor {i:e}, {i:e}",
                "xor {j:e}, {j:e}",
                "lea {start}, [rip + 2f]",
                "lea {end}, [rip + 3f]",
                $body,
                "3:",
                p = in(reg) p,
                n = inout(reg) iters => _,
                q = inout(reg) 0usize => _,
                i = out(reg) _,
                j = out(reg) _,
                start = out(reg) start,
                end = out(reg) end,
                inout("ymm0") one => _,
                inout("ymm1") one => _,
                inout("ymm2") one => _,
                inout("ymm3") one => _,
                inout("ymm4") one => _,
                inout("ymm5") one => _,
                inout("ymm6") one => _,
                inout("ymm7") one => _,
                inout("ymm8") one => _,
                inout("ymm9") one => _,
                inout("ymm10") one => _,
                in("ymm11") c,
                inout("ymm12") one => _,
                inout("ymm13") one => _,
                inout("ymm14") one => _,
                in("ymm15") one,
                options(nostack),
            );
            let ns = t.elapsed().as_nanos() as f64;
            black_box(&mut buf);
            (((59 * $blocks + $control) * iters) as f64 / ns, end - start)
        }
    };
}

/// `$blocks` as one loop: the loop adds two instructions a round.
macro_rules! one_loop {
    ($blocks:expr) => {
        concat!("2:\n", $blocks, "dec {n}\n", "jnz 2b\n")
    };
}

/// The step's mix laid out as the f64 step's hot code is executed (`fp_count.py`'s counts per
/// batch-step): `$once` run once a round (the step's 2 332 instructions run once a batch-step:
/// 40 blocks), a loop of 13 blocks run 8 times (its 779 run once per lane vector), and 3 times
/// over 12 blocks (its 717 run once per later stage) each followed by a loop of 5 blocks run 8
/// times (its 300, once per stage and lane vector): with 40 blocks once, 70 blocks of code and
/// 300 executed a round, the step's proportions. If the core replays the short loops decoded
/// while it decodes the straight-line part anew each round, this runs near the short loop's
/// rate; if it decodes the whole anew, near one long loop's of its size. 8 × 13 + 3 × (12 + 8 ×
/// 5) blocks a round beside `$once` ([`LAYOUT_LOOPS`]), and [`LAYOUT_CONTROL`] instructions
/// of loop control.
macro_rules! step_layout {
    ($once:expr) => {
        concat!(
            "2:\n",
            $once,
            "mov {j}, 8\n",
            "4:\n",
            eight_blocks!(),
            four_blocks!(),
            step_mix_block!(),
            "dec {j}\n",
            "jnz 4b\n",
            "mov {i}, 3\n",
            "5:\n",
            eight_blocks!(),
            four_blocks!(),
            "mov {j}, 8\n",
            "6:\n",
            four_blocks!(),
            step_mix_block!(),
            "dec {j}\n",
            "jnz 6b\n",
            "dec {i}\n",
            "jnz 5b\n",
            "dec {n}\n",
            "jnz 2b\n"
        )
    };
}

/// [`step_mix_block`] 4, 16 and 32 times over.
macro_rules! four_blocks {
    () => {
        concat!(
            step_mix_block!(),
            step_mix_block!(),
            step_mix_block!(),
            step_mix_block!()
        )
    };
}
macro_rules! sixteen_blocks {
    () => {
        concat!(eight_blocks!(), eight_blocks!())
    };
}
macro_rules! thirty_two_blocks {
    () => {
        concat!(sixteen_blocks!(), sixteen_blocks!())
    };
}

/// The blocks a round of [`step_layout`] beside its straight-line part, and its loop control.
const LAYOUT_LOOPS: usize = 8 * 13 + 3 * (12 + 8 * 5);
/// The outer loop's `dec`/`jnz`, the lane loop's `mov` and 8 × 2, the stage loop's `mov` and 3 ×
/// (its inner loop's `mov`, 8 × 2, its own 2).
const LAYOUT_CONTROL: usize = 2 + (1 + 8 * 2) + 1 + 3 * (1 + 8 * 2 + 2);

mix_fn!(mix_1, 1, 2, one_loop!(step_mix_block!()));
mix_fn!(mix_16, 16, 2, one_loop!(sixteen_blocks!()));
mix_fn!(mix_32, 32, 2, one_loop!(thirty_two_blocks!()));
mix_fn!(
    mix_40,
    40,
    2,
    one_loop!(concat!(thirty_two_blocks!(), eight_blocks!()))
);
mix_fn!(
    mix_48,
    48,
    2,
    one_loop!(concat!(thirty_two_blocks!(), sixteen_blocks!()))
);
mix_fn!(
    mix_64,
    64,
    2,
    one_loop!(concat!(thirty_two_blocks!(), thirty_two_blocks!()))
);
mix_fn!(
    mix_96,
    96,
    2,
    one_loop!(concat!(
        thirty_two_blocks!(),
        thirty_two_blocks!(),
        thirty_two_blocks!()
    ))
);
mix_fn!(
    mix_step_40,
    40 + LAYOUT_LOOPS,
    LAYOUT_CONTROL,
    step_layout!(concat!(thirty_two_blocks!(), eight_blocks!()))
);
mix_fn!(
    mix_step_24,
    24 + LAYOUT_LOOPS,
    LAYOUT_CONTROL,
    step_layout!(concat!(sixteen_blocks!(), eight_blocks!()))
);
mix_fn!(
    mix_step_8,
    8 + LAYOUT_LOOPS,
    LAYOUT_CONTROL,
    step_layout!(eight_blocks!())
);

/// `k`-masked 8-lane stores writing all eight lanes (`masked` false) or half of them (AVX-512's
/// form of a select against the stored value) per nanosecond, within a 4-KB buffer. In `asm!`: the
/// AVX-512 intrinsics are newer than the crate's minimum Rust.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn store512(masked: bool) -> f64 {
    use std::arch::asm;
    const VECTORS: usize = 64;
    let mut buf = black_box(Line([1.0; 8 * VECTORS]));
    let two = black_box(2.0f64);
    let mask: u32 = if masked { 0x55 } else { 0xff };
    let t = Instant::now();
    let p = buf.0.as_mut_ptr();
    for _ in 0..ITERS / 4 {
        for j in (0..VECTORS).step_by(8) {
            // SAFETY: eight 64-byte stores from element 8·j, j ≤ VECTORS − 8: inside `buf`;
            // AVX-512 F is enabled for this function and present (checked by the caller)
            asm!(
                "vbroadcastsd {z}, {x}",
                "kmovw {k}, {m:e}",
                "vmovupd [{p}]{{{k}}}, {z}",
                "vmovupd [{p} + 64]{{{k}}}, {z}",
                "vmovupd [{p} + 128]{{{k}}}, {z}",
                "vmovupd [{p} + 192]{{{k}}}, {z}",
                "vmovupd [{p} + 256]{{{k}}}, {z}",
                "vmovupd [{p} + 320]{{{k}}}, {z}",
                "vmovupd [{p} + 384]{{{k}}}, {z}",
                "vmovupd [{p} + 448]{{{k}}}, {z}",
                p = in(reg) p.add(8 * j),
                x = in(xmm_reg) two,
                m = in(reg) mask,
                z = out(zmm_reg) _,
                k = out(kreg) _,
                options(nostack),
            );
        }
        black_box(&mut buf);
    }
    (VECTORS * (ITERS / 4)) as f64 / t.elapsed().as_nanos() as f64
}

fn main() {
    #[cfg(target_arch = "x86_64")]
    {
        if !std::arch::is_x86_feature_detected!("avx2") {
            println!("this CPU has no AVX2");
            return;
        }
        for kind in ["mul", "add", "mul+add"] {
            // SAFETY: AVX2 is present (checked above)
            let best = (0..9).map(|_| unsafe { run(kind) }).fold(0.0, f64::max);
            println!(
                "{kind:8}: {:5.2} f64 lane-operations per ns ({:5.2} 4-lane instructions per ns)",
                best,
                best / 4.0
            );
        }
        let streams: [(&str, Stream); 3] = [
            ("load", load_stream),
            ("store", store_stream::<false>),
            ("masked store", store_stream::<true>),
        ];
        for (name, stream) in streams {
            // SAFETY: AVX2 is present (checked above)
            let best = (0..9).map(|_| unsafe { stream() }).fold(0.0, f64::max);
            println!("{name:12}: {best:5.2} 4-lane instructions per ns (L1)");
        }
        // SAFETY (each `run()`): AVX2 is present (checked above)
        let best = |run: MixLoop| {
            (0..9)
                .map(|_| unsafe { run() })
                .fold((0.0, 0), |a, b| if b.0 > a.0 { b } else { a })
        };
        let (rate, bytes) = best(mix_1);
        println!(
            "step's mix  : {rate:5.2} instructions per ns (the AVX2 f64 step's, no dependencies; \
             a loop of {bytes} bytes)"
        );
        let sizes: [(usize, MixLoop); 6] = [
            (16, mix_16),
            (32, mix_32),
            (40, mix_40),
            (48, mix_48),
            (64, mix_64),
            (96, mix_96),
        ];
        let mut at_step_size = (0.0, 0);
        for (blocks, run) in sizes {
            let (rate, bytes) = best(run);
            println!(
                "step's mix, {blocks:2} blocks a loop ({:4.1} KB): {rate:5.2} instructions per ns",
                bytes as f64 / 1024.0
            );
            if blocks == 64 {
                at_step_size = (rate, bytes);
            }
        }
        let shaped: [(usize, MixLoop); 3] = [(40, mix_step_40), (24, mix_step_24), (8, mix_step_8)];
        for (once, run) in shaped {
            let (rate, bytes) = best(run);
            println!(
                "step's mix as the step runs it, {once:2} blocks once a round ({:4.1} KB): \
                 {rate:5.2} instructions per ns",
                bytes as f64 / 1024.0
            );
        }
        let (rate, bytes) = at_step_size;
        println!(
            "step's mix at the step's code size: {rate:5.2} instructions per ns (64 blocks, a \
             loop of {bytes} bytes)"
        );
        if std::arch::is_x86_feature_detected!("avx512f") {
            for (name, masked) in [("512, 8 of 8", false), ("512, 4 of 8", true)] {
                // SAFETY: AVX-512 F is present (checked above)
                let best = (0..9)
                    .map(|_| unsafe { store512(masked) })
                    .fold(0.0, f64::max);
                println!("{name:12}: {best:5.2} 8-lane instructions per ns (L1)");
            }
        }
    }
}
