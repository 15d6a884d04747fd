//! `batch_speed [SAMPLES] [ISA|all] [SCENARIO.toml]`: the batched kernel (wide batches of
//! `LANES`, and narrow ones of `NARROW_LANES`, in f64 and f32) against the scalar engine on
//! the paper's step case (or SCENARIO, e.g. scenarios/robust-step.toml) at dt = 1e-3 for 5 s,
//! m from 0.8 to 2 kg, one thread, side by side; prints ns per trajectory-step, in f64 lanes
//! and in f32 lanes (`simulation.precision = "f32"`) with their ratio.
use std::time::Instant;

use rsmc_sim::batch::{self, Isa};
use rsmc_sim::paper::Experiment;

fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(2000);
    let mut sc = match std::env::args().nth(3) {
        Some(path) => rsmc_sim::Scenario::from_file(std::path::Path::new(&path))
            .unwrap_or_else(|e| panic!("{path}: {e}")),
        None => Experiment::Step.scenario().expect("built-in"),
    };
    if let Err(why) = batch::supports(&sc) {
        eprintln!("note: {why}: the \"batched\" lines time the scalar engine");
    }
    sc.set("simulation.metrics_tail", 1.0).unwrap();
    sc.set("duration", 5.0).unwrap();
    sc.set("simulation.dt", 1e-3).unwrap();
    let scs: Vec<_> = (0..n)
        .map(|i| {
            let mut s = sc.clone();
            s.set("plant.m", 0.8 + 1.2 * (i as f64 / n as f64)).unwrap();
            s
        })
        .collect();
    let f32s: Vec<_> = scs
        .iter()
        .map(|s| {
            let mut s = s.clone();
            s.set(
                "simulation.precision",
                rsmc_sim::Value::Choice("f32".into()),
            )
            .unwrap();
            s
        })
        .collect();
    let steps = 5000.0 * n as f64;
    let only = std::env::args().nth(2).filter(|o| o != "all");
    for isa in [Isa::Avx512, Isa::Avx2, Isa::Portable] {
        if only.as_deref().is_some_and(|o| o != isa.name()) {
            continue;
        }
        let t = Instant::now();
        let r = batch::run_many(&scs, isa, &rsmc_sim::Cancel::never());
        let e = t.elapsed().as_secs_f64();
        assert!(r.iter().all(|r| r.completed()));
        println!(
            "batched {:>8}: {:6.1} ns per trajectory-step",
            isa.name(),
            e / steps * 1e9
        );
        let t = Instant::now();
        let r = batch::run_many(&f32s, isa, &rsmc_sim::Cancel::never());
        let e32 = t.elapsed().as_secs_f64();
        assert!(r.iter().all(|r| r.completed()));
        println!(
            "f32     {:>8}: {:6.1} ns per trajectory-step ({:.2}x the f64 lanes' speed)",
            isa.name(),
            e32 / steps * 1e9,
            e / e32
        );
    }
    if only.is_some() {
        return;
    }
    let isa = Isa::detect();
    // f32 has the wide kernel only: each of its short batches runs padded to LANES
    for (label, set) in [("f64", &scs), ("f32, each padded to 32", &f32s)] {
        let t = Instant::now();
        for chunk in set.chunks(batch::NARROW_LANES) {
            std::hint::black_box(batch::run_many(chunk, isa, &rsmc_sim::Cancel::never()));
        }
        let e = t.elapsed().as_secs_f64();
        println!(
            "narrow  {:>8}: {:6.1} ns per trajectory-step (batches of {}, {label})",
            isa.name(),
            e / steps * 1e9,
            batch::NARROW_LANES
        );
    }
    let k = n.min(200);
    let t = Instant::now();
    for s in &scs[..k] {
        std::hint::black_box(rsmc_sim::run(s));
    }
    let e = t.elapsed().as_secs_f64();
    println!(
        "scalar          : {:6.1} ns per trajectory-step",
        e / (5000.0 * k as f64) * 1e9
    );
}
