//! The batched engine's f32 lanes (`simulation.precision = "f32"`), a module of tests/batch.rs
//! sharing its helpers: every metric against the f64 lanes on the paper's scenarios, the robust
//! preset and sampled-data mode, within the tolerance docs/performance.md states; bit-identical
//! whatever the batch, the lane and the instruction set; refused with the parameter's name where
//! it cannot run.

use rsmc_sim::batch::{self, Isa, LANES};
use rsmc_sim::paper::Experiment;
use rsmc_sim::{Scenario, Value};

use super::{bits, from_file_short, isas, metrics_vec, paper_scenarios, short};

fn f32_of(sc: &Scenario) -> Scenario {
    let mut s = sc.clone();
    s.set("simulation.precision", Value::Choice("f32".into()))
        .unwrap();
    s
}

/// The stated agreement of a metric of the f32 lanes with the f64 lanes' (docs/performance.md,
/// "f32 lanes"): |f32 − f64| ≤ rel·|f64| + abs. Measured worst over the paper's seven
/// scenarios, the robust preset's two and sampled-data mode (3 s each): the transient metrics
/// 1.0e-3 relative (ITAE; the rest ≤ 2.2e-4), the steady-state error and tail RMSE 2.4e-6 rad
/// absolute (the noise-free steady state is a limit cycle of a few µrad whose phase f32's
/// rounding moves), max |u| 1.2 %, the control energy 0.9 %, TV(u) 7.3 % (the chattering's
/// fine structure). The bounds are those, with a margin of two to three.
fn tolerance(metric: &str) -> (f64, f64) {
    match metric {
        "sse" | "rmse_tail" => (1e-2, 6e-6),
        "max_abs_u" | "energy" => (3e-2, 0.0),
        "tv_u" => (0.15, 0.0),
        _ => (3e-3, 1e-9),
    }
}

/// Runs `scs` in f64 lanes and in f32 lanes, holds every metric to [`tolerance`] and returns,
/// per metric, the worst difference relative to max(|f64|, 1e-6).
fn f32_against_f64(scs: &[Scenario]) -> Vec<(&'static str, f64)> {
    let f32s: Vec<Scenario> = scs.iter().map(f32_of).collect();
    for sc in &f32s {
        batch::supports(sc).unwrap();
    }
    let a = batch::run_many(scs, Isa::detect(), &rsmc_sim::Cancel::never());
    let b = batch::run_many(&f32s, Isa::detect(), &rsmc_sim::Cancel::never());
    let mut worst: Vec<(&'static str, f64)> = metrics_vec(&a[0].output.metrics)
        .into_iter()
        .map(|(n, _)| (n, 0.0))
        .collect();
    for ((sc, x), y) in scs.iter().zip(&a).zip(&b) {
        assert_eq!(x.status_word(), y.status_word(), "{}: status", sc.name);
        for (k, ((name, u), (_, v))) in metrics_vec(&x.output.metrics)
            .into_iter()
            .zip(metrics_vec(&y.output.metrics))
            .enumerate()
        {
            assert_eq!(u.is_nan(), v.is_nan(), "{}: {name} {u} vs {v}", sc.name);
            if u.is_nan() {
                continue;
            }
            let (rel, abs) = tolerance(name);
            assert!(
                (u - v).abs() <= rel * u.abs() + abs,
                "{}: {name} f64 {u:e} f32 {v:e} (allowed {rel:e} relative + {abs:e})",
                sc.name
            );
            let d = (u - v).abs() / u.abs().max(1e-6);
            worst[k].1 = worst[k].1.max(d);
        }
    }
    worst
}

#[test]
fn f32_lanes_agree_with_f64_on_the_paper_scenarios() {
    let worst = f32_against_f64(&paper_scenarios());
    eprintln!("paper, f32 vs f64: {worst:?}");
}

#[test]
fn f32_lanes_agree_with_f64_on_the_robust_preset_and_in_sampled_mode() {
    let mut scs = vec![
        from_file_short("robust-step.toml", 3.0),
        from_file_short("robust-sine.toml", 3.0),
    ];
    let mut sampled = short(Experiment::Step, 3.0);
    sampled
        .set("simulation.mode", Value::Choice("sampled".into()))
        .unwrap();
    sampled.set("simulation.dt", 1e-3).unwrap();
    scs.push(sampled);
    let worst = f32_against_f64(&scs);
    eprintln!("robust and sampled, f32 vs f64: {worst:?}");
}

#[test]
fn f32_lanes_do_not_depend_on_batch_lane_or_instruction_set() {
    // on either noise stream (philox: drawn in lanes, in f64, rounded once into the lanes)
    for stream in ["pcg", "philox"] {
        f32_lanes_are_reproducible(stream);
    }
}

fn f32_lanes_are_reproducible(stream: &str) {
    // LANES + 3 plants around the paper's step case (a full batch, then 3 lanes padded to
    // LANES: f32 has the wide kernel only)
    let scs: Vec<Scenario> = (0..(LANES + 3))
        .map(|i| {
            let mut sc = f32_of(&short(Experiment::StepNoise, 1.0));
            sc.set("simulation.dt", 1e-3).unwrap();
            sc.set("plant.m", 0.8 + 1.2 * (i as f64 / LANES as f64))
                .unwrap();
            sc.set("sensor.seed", i as u64).unwrap();
            sc.set("sensor.noise_stream", stream).unwrap();
            sc
        })
        .collect();
    let whole = batch::run_many(&scs, Isa::detect(), &rsmc_sim::Cancel::never());
    assert!(whole.iter().all(|r| r.completed()));
    for isa in isas() {
        let r = batch::run_many(&scs, isa, &rsmc_sim::Cancel::never());
        for i in 0..scs.len() {
            assert_eq!(
                bits(&r[i]),
                bits(&whole[i]),
                "{stream}: sample {i} on {isa:?}"
            );
        }
    }
    let shifted = batch::run_many(&scs[1..], Isa::detect(), &rsmc_sim::Cancel::never());
    for i in 1..scs.len() {
        assert_eq!(
            bits(&shifted[i - 1]),
            bits(&whole[i]),
            "{stream}: sample {i} shifted"
        );
    }
    for i in [0, 17, LANES + 2] {
        let alone = batch::run_many(
            std::slice::from_ref(&scs[i]),
            Isa::detect(),
            &rsmc_sim::Cancel::never(),
        );
        assert_eq!(
            bits(&alone[0]),
            bits(&whole[i]),
            "{stream}: sample {i} alone"
        );
    }
    // and they are f32's: not the f64 lanes' bits
    let f64s: Vec<Scenario> = scs
        .iter()
        .map(|s| {
            let mut s = s.clone();
            s.set("simulation.precision", Value::Choice("f64".into()))
                .unwrap();
            s
        })
        .collect();
    let r64 = batch::run_many(&f64s, Isa::detect(), &rsmc_sim::Cancel::never());
    assert_ne!(bits(&r64[0]), bits(&whole[0]));
}

#[test]
fn f32_is_refused_where_it_cannot_run() {
    // the baselines run in f64 lanes only: the file's message names the path and the rule
    let mut smc = from_file_short("paper-step-smc.toml", 0.1);
    let e = smc
        .set("simulation.precision", Value::Choice("f32".into()))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("simulation.precision") && e.contains("rsmc_nq"),
        "{e}"
    );
    assert_eq!(smc.simulation.precision.name(), "f64", "unchanged");
    // the scalar engine computes in f64 and says so rather than run
    let sc = f32_of(&short(Experiment::Step, 0.1));
    let r = rsmc_sim::run(&sc);
    assert_eq!(r.status_word(), "failed");
    let why = r.failure_note();
    assert!(
        why.contains("simulation.precision") && why.contains("batched engine"),
        "{why}"
    );
    // f32 lanes are compiled for the paper's node count: another one is refused either way
    // round, naming both fields
    let mut sc = f32_of(&short(Experiment::Step, 0.1));
    let e = sc
        .set("controller.rbf.nodes", Value::Int(9))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("simulation.precision") && e.contains("controller.rbf.nodes = 7"),
        "{e}"
    );
    assert_eq!(sc.simulation.precision.name(), "f32", "unchanged");
    let nodes = |sc: &Scenario| sc.get("controller.rbf.nodes").unwrap().as_f64().unwrap();
    assert_eq!(nodes(&sc), 7.0, "unchanged");
    let mut sc = short(Experiment::Step, 0.1);
    sc.set("controller.rbf.nodes", Value::Int(5)).unwrap();
    let e = sc
        .set("simulation.precision", Value::Choice("f32".into()))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("has 5") && e.contains("precision = \"f64\""),
        "{e}"
    );
    assert_eq!(sc.simulation.precision.name(), "f64", "unchanged");
    // an unknown precision names the choices
    let e = short(Experiment::Step, 0.1)
        .set("simulation.precision", Value::Choice("f16".into()))
        .unwrap_err()
        .to_string();
    assert!(e.contains("\"f64\"") && e.contains("\"f32\""), "{e}");
}

#[test]
fn a_short_f32_share_is_one_batch_per_task() {
    // f64: a share of at most LANES / 2 goes in narrow batches; f32 has no narrow kernel, so
    // the share is one batch (padded once); a long share is wide batches either way
    assert_eq!(batch::chunk_len(24, 2, false), batch::NARROW_LANES);
    assert_eq!(batch::chunk_len(24, 2, true), 12);
    assert_eq!(batch::chunk_len(3, 2, true), 2);
    assert_eq!(batch::chunk_len(1000, 2, false), LANES);
    assert_eq!(batch::chunk_len(1000, 2, true), LANES);
    let sc = short(Experiment::Step, 1.0);
    assert!(!batch::f32_lanes(&sc));
    assert!(batch::f32_lanes(&f32_of(&sc)));
}
