//! `fp_peak`: this CPU's f64 vector arithmetic throughput, for the batched kernel's floor
//! (docs/performance.md, "The floor"). Streams of independent multiplies, of independent adds,
//! and of both interleaved, on 4-lane (AVX2) registers — the kernel's instructions: it uses no
//! fused multiply-add (its results must not depend on the instruction set). Enough independent
//! chains (12 registers, or 7 + 7) to cover the latency, so the rate is the pipes' throughput.
//! Prints vector instructions and f64 lane-operations per nanosecond, best of 9.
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
    }
}
