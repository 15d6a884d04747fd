//! `batch_speed [SAMPLES] [ISA|all] [SCENARIO.toml] [--f64|--f32]`: the batched kernel (wide
//! batches of `LANES`, and narrow ones of `NARROW_LANES`, in f64 and f32) against the scalar
//! engine on the paper's step case (or SCENARIO, e.g. scenarios/robust-step.toml) at dt = 1e-3
//! for 5 s, m from 0.8 to 2 kg, one thread, side by side; prints ns per trajectory-step, in f64
//! lanes and in f32 lanes (`simulation.precision = "f32"`) with their ratio. `--f64` or
//! `--f32` with an ISA runs that precision's wide batches alone (bench/floor/count.sh counts
//! each precision's instructions so).
use std::time::Instant;

use rsmc_sim::batch::{self, Isa};
use rsmc_sim::paper::Experiment;

fn main() {
    let all: Vec<String> = std::env::args().skip(1).collect();
    let (flags, args): (Vec<_>, Vec<_>) = all.iter().partition(|a| a.starts_with("--"));
    let (want64, want32) = match flags.as_slice() {
        [] => (true, true),
        [f] if f.as_str() == "--f64" => (true, false),
        [f] if f.as_str() == "--f32" => (false, true),
        _ => {
            eprintln!("batch_speed: unknown flags {flags:?} (allowed: one of --f64, --f32)");
            std::process::exit(2);
        }
    };
    let arg = |i: usize| args.get(i).map(|s| s.to_string());
    let n: usize = arg(0).and_then(|s| s.parse().ok()).unwrap_or(2000);
    let mut sc = match arg(2) {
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
    // f32 lanes where the controller has them (the baselines run in f64 only)
    let f32s: Vec<_> = scs
        .iter()
        .filter_map(|s| {
            let mut s = s.clone();
            s.set(
                "simulation.precision",
                rsmc_sim::Value::Choice("f32".into()),
            )
            .ok()?;
            Some(s)
        })
        .collect();
    let want32 = want32 && !f32s.is_empty();
    if f32s.is_empty() {
        eprintln!("note: this controller has no f32 lanes: f64 lines only");
    }
    let steps = 5000.0 * n as f64;
    let only = arg(1).filter(|o| o != "all");
    for isa in [Isa::Avx512, Isa::Avx2, Isa::Portable] {
        if only.as_deref().is_some_and(|o| o != isa.name()) {
            continue;
        }
        let mut e = f64::NAN;
        if want64 {
            let t = Instant::now();
            let r = batch::run_many(&scs, isa, &rsmc_sim::Cancel::never());
            e = t.elapsed().as_secs_f64();
            assert!(r.iter().all(|r| r.completed()));
            println!(
                "batched {:>8}: {:6.1} ns per trajectory-step",
                isa.name(),
                e / steps * 1e9
            );
        }
        if !want32 {
            continue;
        }
        let t = Instant::now();
        let r = batch::run_many(&f32s, isa, &rsmc_sim::Cancel::never());
        let e32 = t.elapsed().as_secs_f64();
        assert!(r.iter().all(|r| r.completed()));
        let ratio = if want64 {
            format!(" ({:.2}x the f64 lanes' speed)", e / e32)
        } else {
            String::new()
        };
        println!(
            "f32     {:>8}: {:6.1} ns per trajectory-step{ratio}",
            isa.name(),
            e32 / steps * 1e9,
        );
    }
    if only.is_some() {
        return;
    }
    let isa = Isa::detect();
    // f32 has the wide kernel only: each of its short batches runs padded to LANES
    for (label, set, want) in [
        ("f64", &scs, want64),
        ("f32, each padded to 32", &f32s, want32),
    ] {
        if !want {
            continue;
        }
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
