//! The batched engine against the scalar engine (the reference): every metric within 1e-9
//! relative, the counters equal, on the paper's scenarios and on random samples; and the
//! batched results bit-identical whatever the batch, the lane and the instruction set.

// the f32 lanes against the f64 lanes
#[path = "batch/f32_lanes.rs"]
mod f32_lanes;

use rand::{Rng, SeedableRng};
use rsmc_sim::batch::{self, Isa, LANES};
use rsmc_sim::paper::Experiment;
use rsmc_sim::{run, Metrics, RunResult, Scenario};

fn metrics_vec(m: &Metrics) -> Vec<(&'static str, f64)> {
    vec![
        ("rise", m.rise_time_s.unwrap_or(f64::NAN)),
        ("settling", m.settling_time_s.unwrap_or(f64::NAN)),
        ("overshoot", m.overshoot_pct.unwrap_or(f64::NAN)),
        ("sse", m.steady_state_error),
        ("iae", m.iae),
        ("ise", m.ise),
        ("itae", m.itae),
        ("rmse", m.rmse),
        ("rmse_tail", m.rmse_tail),
        ("max_abs_error", m.max_abs_error),
        ("max_abs_u", m.max_abs_u),
        ("tv_u", m.u_total_variation_per_s),
        ("energy", m.control_energy),
    ]
}

/// |a − b| ≤ 1e-9·max(|a|, |b|), NaN matching NaN; returns the worst relative difference.
fn agree(tag: &str, a: &RunResult, b: &RunResult) -> f64 {
    assert_eq!(a.status_word(), b.status_word(), "{tag}: status");
    assert_eq!(a.output.counters, b.output.counters, "{tag}: counters");
    let mut worst: f64 = 0.0;
    for ((name, x), (_, y)) in metrics_vec(&a.output.metrics)
        .into_iter()
        .zip(metrics_vec(&b.output.metrics))
    {
        if x.is_nan() && y.is_nan() {
            continue;
        }
        let scale = x.abs().max(y.abs());
        let d = if scale == 0.0 {
            0.0
        } else {
            (x - y).abs() / scale
        };
        assert!(
            d <= 1e-9,
            "{tag}: {name} scalar {x:e} batched {y:e} (rel {d:e})"
        );
        worst = worst.max(d);
    }
    worst
}

fn short(e: Experiment, duration: f64) -> Scenario {
    let mut sc = e.scenario().unwrap();
    sc.set("simulation.metrics_tail", duration / 5.0).unwrap();
    sc.set("duration", duration).unwrap();
    sc
}

/// The paper's seven scenarios, 3 s each.
fn paper_scenarios() -> Vec<Scenario> {
    [
        Experiment::Step,
        Experiment::StepSmooth,
        Experiment::Sine,
        Experiment::StepM2,
        Experiment::SineM2,
        Experiment::StepNoise,
        Experiment::SineNoise,
    ]
    .iter()
    .map(|&e| short(e, 3.0))
    .collect()
}

#[test]
fn batched_agrees_with_scalar_on_the_paper_scenarios() {
    let scs = paper_scenarios();
    for sc in &scs {
        batch::supports(sc).unwrap();
    }
    let batched = batch::run_many(&scs, Isa::detect(), &rsmc_sim::Cancel::never());
    let mut worst: f64 = 0.0;
    for (sc, b) in scs.iter().zip(&batched) {
        worst = worst.max(agree(&sc.name, &run(sc), b));
    }
    eprintln!("paper scenarios: worst relative difference {worst:e}");
}

/// Sample `i`'s sine disturbance (every third), white-noise disturbance (every sixth, from the
/// sixth: drawn in lanes where the batch's inputs are) and actuator limit (every fourth, from
/// the second).
fn disturb_and_limit(sc: &mut Scenario, rng: &mut rand_pcg::Pcg64Mcg, i: u64) {
    if i % 3 == 0 {
        sc.set("disturbance.kind", "sine").unwrap();
        sc.set("disturbance.value", rng.random_range(-2.0..2.0))
            .unwrap();
    }
    if i % 6 == 5 {
        sc.set("disturbance.kind", "white_noise").unwrap();
        sc.set("disturbance.value", rng.random_range(0.1..1.0))
            .unwrap();
        sc.set("disturbance.seed", 100 + i).unwrap();
    }
    if i % 4 == 1 {
        sc.set("actuator.u_max", rng.random_range(2.0..6.0))
            .unwrap();
    }
}

/// A sine disturbance of 5–50 rad/s: it moves inside a step, so a sampled-data run reads it at
/// each plant substep's stage times.
fn moving_disturbance(sc: &mut Scenario, rng: &mut rand_pcg::Pcg64Mcg) {
    sc.set("disturbance.kind", "sine").unwrap();
    sc.set("disturbance.value", rng.random_range(-2.0..2.0))
        .unwrap();
    sc.set("disturbance.omega", rng.random_range(5.0..50.0))
        .unwrap();
}

/// A random plant, gains, noise and disturbance around the paper's step case.
fn random_scenario(i: u64) -> Scenario {
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(1000 + i);
    let mut sc = short(Experiment::Step, 2.0);
    sc.set("simulation.dt", 1e-3).unwrap();
    sc.set("plant.m", rng.random_range(0.5..2.5)).unwrap();
    sc.set("plant.J", rng.random_range(0.3..0.8)).unwrap();
    sc.set("plant.l", rng.random_range(0.7..1.3)).unwrap();
    sc.set("controller.observer.k1", rng.random_range(200.0..600.0))
        .unwrap();
    sc.set("controller.observer.f2", rng.random_range(5.0..100.0))
        .unwrap();
    sc.set("controller.mu", rng.random_range(2.0..8.0)).unwrap();
    sc.set("sensor.noise_std", rng.random_range(0.0..2e-4))
        .unwrap();
    sc.set("sensor.seed", i).unwrap();
    disturb_and_limit(&mut sc, &mut rng, i);
    sc
}

#[test]
fn batched_agrees_with_scalar_on_random_samples() {
    let scs: Vec<Scenario> = (0..24).map(random_scenario).collect();
    let batched = batch::run_many(&scs, Isa::detect(), &rsmc_sim::Cancel::never());
    let mut worst: f64 = 0.0;
    for (i, (sc, b)) in scs.iter().zip(&batched).enumerate() {
        worst = worst.max(agree(&format!("sample {i}"), &run(sc), b));
    }
    eprintln!("random samples: worst relative difference {worst:e}");
}

/// Every metric's bits and the whole of the run's counters (all of `Counters`, so a counter
/// added later is compared too).
fn bits(r: &RunResult) -> (Vec<u64>, impl PartialEq + std::fmt::Debug) {
    let metrics = metrics_vec(&r.output.metrics)
        .into_iter()
        .map(|(_, x)| x.to_bits())
        .collect();
    (metrics, r.output.counters)
}

#[test]
fn batched_results_do_not_depend_on_batch_lane_or_instruction_set() {
    let scs: Vec<Scenario> = (0..(LANES as u64 + 3)).map(random_scenario).collect();
    let whole = batch::run_many(&scs, Isa::detect(), &rsmc_sim::Cancel::never());
    // (the first LANES ran on the wide kernel, the last three on the narrow one)
    // sixteen: a short run, in narrow batches of NARROW_LANES
    let short_run = batch::run_many(&scs[..16], Isa::detect(), &rsmc_sim::Cancel::never());
    for i in 0..16 {
        assert_eq!(
            bits(&short_run[i]),
            bits(&whole[i]),
            "sample {i} in a short run"
        );
    }
    // one at a time (the narrow kernel, three lanes of padding), in reverse order
    for (i, sc) in scs.iter().enumerate().rev() {
        let alone = batch::run_many(
            std::slice::from_ref(sc),
            Isa::detect(),
            &rsmc_sim::Cancel::never(),
        );
        assert_eq!(bits(&alone[0]), bits(&whole[i]), "sample {i} alone");
    }
    // shifted by one: every sample in another lane and batch
    let shifted = batch::run_many(&scs[1..], Isa::detect(), &rsmc_sim::Cancel::never());
    for i in 1..scs.len() {
        assert_eq!(bits(&shifted[i - 1]), bits(&whole[i]), "sample {i} shifted");
    }
    // every instruction set this CPU has gives the same bits
    for isa in isas() {
        let r = batch::run_many(&scs, isa, &rsmc_sim::Cancel::never());
        for i in 0..scs.len() {
            assert_eq!(bits(&r[i]), bits(&whole[i]), "sample {i} on {isa:?}");
        }
    }
}

/// The counter-based noise stream (`sensor.noise_stream = "philox"`): drawn in lanes where
/// every lane's sensor is transparent, by each lane's own sensor where one is quantised. The
/// RSMC on random samples (one noise-free lane, some with a bias), the SMC and the PID with
/// noise on y and q̇, and a batch of each with a quantised lane: every metric within 1e-9 of
/// the scalar engine, whose sensor draws the same stream one sample at a time — and most of
/// them far outside 1e-9 of the same runs on the PCG stream, so the agreement is the
/// stream's and not the noise's smallness; bit for bit whatever the batch, lane or
/// instruction set.
#[test]
fn the_counter_based_noise_in_lanes_is_the_scalar_sensors() {
    let philox = |mut sc: Scenario| {
        sc.set("sensor.noise_stream", "philox").unwrap();
        sc
    };
    let mut scs: Vec<Scenario> = (0..LANES as u64 + 3)
        .map(|i| {
            let mut sc = philox(random_scenario(i));
            if i == 5 {
                sc.set("sensor.noise_std", 0.0).unwrap();
            }
            if i % 4 == 2 {
                sc.set("sensor.bias", 1e-4 * (i as f64 - 10.0)).unwrap();
            }
            sc
        })
        .collect();
    // baselines: transparent sensors, and then a batch with a quantised lane (i = 13, 18)
    scs.extend((0..10).map(|i| {
        let mut sc = philox(random_baseline_scenario(i));
        sc.set("sensor.quantization", 0.0).unwrap();
        sc
    }));
    scs.extend((12..20).map(|i| philox(random_baseline_scenario(i))));
    let (batched, _) = agree_all("philox", &scs, |_| false);
    let mut apart = 0;
    for (sc, b) in scs.iter().zip(&batched) {
        let mut pcg = sc.clone();
        pcg.set("sensor.noise_stream", "pcg").unwrap();
        let (x, y) = (run(&pcg).output.metrics.iae, b.output.metrics.iae);
        apart += ((x - y).abs() > 1e-7 * x.abs().max(y.abs())) as usize;
    }
    assert!(
        apart * 4 >= scs.len() * 3,
        "only {apart} of {} runs tell the streams apart",
        scs.len()
    );
    alone_equal("philox", &scs, &batched, 5);
}

#[test]
fn unsupported_scenarios_fall_back_to_the_scalar_engine() {
    // the adaptive solver (the RSMC's only) and node counts other than the paper's are what
    // the lanes do not run
    let adaptive = |mut sc: Scenario| {
        sc.set(
            "simulation.solver",
            rsmc_sim::Value::Choice("adaptive".into()),
        )
        .unwrap();
        assert!(batch::supports(&sc).is_err(), "{}", sc.name);
        sc
    };
    let mut filtered = short(Experiment::Sine, 1.0);
    filtered
        .set(
            "controller.observer.regressor_filter",
            rsmc_sim::Value::Bool(true),
        )
        .unwrap();
    // a node count other than the one the kernel is compiled for (BATCH_NODES), on the
    // published and the general law
    let nodes = |mut sc: Scenario, n: u64| {
        sc.set("controller.rbf.nodes", rsmc_sim::Value::Int(n))
            .unwrap();
        assert!(batch::supports(&sc).is_err(), "{}", sc.name);
        sc
    };
    assert_eq!(rsmc_sim::scenario::nodes::BATCH_NODES, 7);
    let scs = [
        adaptive(short(Experiment::Step, 1.0)),
        adaptive(from_file_short("robust-step.toml", 1.0)),
        adaptive(filtered),
        nodes(short(Experiment::Sine, 1.0), 5),
        nodes(from_file_short("robust-step.toml", 1.0), 9),
    ];
    let r = batch::run_many(&scs, Isa::detect(), &rsmc_sim::Cancel::never());
    for (sc, r) in scs.iter().zip(&r) {
        assert_eq!(bits(r), bits(&run(sc)), "{}", sc.name);
    }
}

/// A random classic SMC or PID (`i` even: SMC) on a random plant around the paper's step
/// case: gains, the SMC's switching function and reaching law, the PID's derivative on the
/// error or the measurement, noise on y and q̇, a quantised sensor (y held over the step), a
/// disturbance, controller and actuator limits (the PID's anti-windup then acts).
fn random_baseline_scenario(i: u64) -> Scenario {
    use rsmc_sim::Value;
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(9000 + i);
    let mut sc = if i % 2 == 0 {
        short(Experiment::StepSmc, 2.0)
    } else {
        from_file_short("pid-step.toml", 2.0)
    };
    sc.set("simulation.dt", 1e-3).unwrap();
    sc.set("plant.m", rng.random_range(0.5..2.5)).unwrap();
    sc.set("plant.J", rng.random_range(0.3..0.8)).unwrap();
    sc.set("plant.l", rng.random_range(0.7..1.3)).unwrap();
    sc.set("sensor.noise_std", rng.random_range(0.0..2e-4))
        .unwrap();
    sc.set("sensor.velocity_noise_std", rng.random_range(0.0..1e-2))
        .unwrap();
    sc.set("sensor.seed", i).unwrap();
    if i % 5 == 3 {
        sc.set("sensor.quantization", 1e-4).unwrap();
    }
    if i % 3 == 1 {
        // x1d moves inside the step: the PID reads it at each stage's time
        sc.set("reference.kind", rsmc_sim::Value::Choice("sine".into()))
            .unwrap();
        sc.set("reference.omega", rng.random_range(1.0..6.0))
            .unwrap();
    }
    disturb_and_limit(&mut sc, &mut rng, i);
    if i % 4 == 3 {
        sc.set("controller.u_max", rng.random_range(2.0..6.0))
            .unwrap();
    }
    if i % 2 == 0 {
        sc.set("controller.lambda", rng.random_range(10.0..40.0))
            .unwrap();
        sc.set("controller.eta", rng.random_range(1.0..5.0))
            .unwrap();
        let switching = ["sign", "tanh", "saturation"][(i as usize / 2) % 3];
        sc.set("controller.switching", Value::Choice(switching.into()))
            .unwrap();
        if switching != "sign" {
            sc.set("controller.width", rng.random_range(0.05..0.5))
                .unwrap();
        }
        if i % 8 >= 4 {
            sc.set("controller.reaching", Value::Choice("exponential".into()))
                .unwrap();
            sc.set("controller.mu", rng.random_range(1.0..10.0))
                .unwrap();
        }
    } else {
        sc.set("controller.kp", rng.random_range(40.0..120.0))
            .unwrap();
        sc.set("controller.ki", rng.random_range(20.0..200.0))
            .unwrap();
        sc.set("controller.kd", rng.random_range(5.0..15.0))
            .unwrap();
        sc.set("controller.kt", rng.random_range(1.0..20.0))
            .unwrap();
        if i % 4 == 1 {
            sc.set("controller.derivative_on_measurement", Value::Bool(false))
                .unwrap();
        }
    }
    sc
}

/// The classic SMC and the PID in lanes (issue 24): within 1e-9 of the scalar engine on the
/// paper's SMC case, the PID's case and random samples, mixed in one call (run_many batches
/// each controller apart), and bit for bit whatever the batch.
#[test]
fn baselines_in_lanes_agree_with_the_scalar_engine() {
    let mut scs = vec![
        short(Experiment::StepSmc, 3.0),
        from_file_short("pid-step.toml", 3.0),
    ];
    scs.extend((0..40).map(random_baseline_scenario));
    let (batched, saturated) =
        agree_all("baseline", &scs, |r| r.output.counters.saturated_steps > 0);
    assert!(saturated >= 5, "only {saturated} samples met a limit");
    // alone (narrow, padded) and grouped by controller (wide): the same bits
    let smcs: Vec<Scenario> = scs.iter().step_by(2).cloned().collect();
    let grouped = batch::run_many(&smcs, Isa::detect(), &rsmc_sim::Cancel::never());
    for (k, i) in (0..scs.len()).step_by(2).enumerate() {
        assert_eq!(bits(&grouped[k]), bits(&batched[i]), "baseline {i} grouped");
    }
    alone_equal("baseline", &scs, &batched, 7);
}

/// A baseline of [`random_baseline_scenario`] in sampled-data mode (three in four: 0.1 to
/// 2 ms, forward Euler or RK4 against the sample held, 1 to 4 plant substeps, now and then a
/// disturbance that moves inside the period) or the SMC with the power reaching law (random
/// p, η and μ), or both.
fn random_baseline_variant(i: u64) -> Scenario {
    use rsmc_sim::Value;
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(13000 + i);
    let mut sc = random_baseline_scenario(i);
    if i % 4 != 3 {
        sc.set("simulation.mode", "sampled").unwrap();
        let dts = [1e-4, 5e-4, 1e-3, 2e-3];
        sc.set("simulation.dt", dts[(i as usize / 2) % 4]).unwrap();
        if i % 3 == 1 {
            sc.set("simulation.discretization", Value::Choice("rk4".into()))
                .unwrap();
        }
        sc.set("simulation.plant_substeps", Value::Int(1 + (i / 4) % 4))
            .unwrap();
        if i % 5 == 2 {
            moving_disturbance(&mut sc, &mut rng);
        }
    }
    if i % 2 == 0 && i % 6 != 0 {
        sc.set("controller.reaching", Value::Choice("power".into()))
            .unwrap();
        sc.set("controller.p", rng.random_range(0.2..1.0)).unwrap();
        sc.set("controller.eta", rng.random_range(1.0..5.0))
            .unwrap();
        sc.set("controller.mu", rng.random_range(0.0..10.0))
            .unwrap();
    }
    sc
}

/// The baselines in sampled-data mode (the SMC's law at the sample; the PID's update by Euler
/// or RK4 against the sample; the plant alone in its substeps, u held) and the SMC's power
/// reaching law, in lanes: the status equal on every sample; within 1e-9 of the scalar engine
/// where rounding alone moves the run by less than 1e-11; bit for bit whatever the batch.
#[test]
fn baselines_in_sampled_mode_and_with_the_power_law_agree_with_the_scalar_engine() {
    let all: Vec<Scenario> = (0..40).map(random_baseline_variant).collect();
    for sc in &all {
        batch::supports(sc).unwrap();
    }
    let batched_all = batch::run_many(&all, Isa::detect(), &rsmc_sim::Cancel::never());
    for (i, (sc, b)) in all.iter().zip(&batched_all).enumerate() {
        assert_eq!(
            run(sc).status_word(),
            b.status_word(),
            "variant {i}: status"
        );
    }
    let conditioned = well_conditioned(&all, 30);
    let (batched, saturated) = agree_all("baseline variants", &conditioned, |r| {
        r.output.counters.saturated_steps > 0
    });
    assert!(saturated >= 5, "only {saturated} samples met a limit");
    alone_equal("baseline variants", &conditioned, &batched, 7);
    alone_equal("baseline variants, all", &all, &batched_all, 11);
}

#[test]
fn a_diverging_lane_fails_alone() {
    let mut bad = short(Experiment::Step, 1.0);
    bad.set("simulation.state_bound", 0.05).unwrap(); // the step goes to 0.1 rad
    let good = short(Experiment::Step, 1.0);
    let r = batch::run_many(
        &[good.clone(), bad.clone(), good.clone()],
        Isa::detect(),
        &rsmc_sim::Cancel::never(),
    );
    assert!(r[0].completed() && r[2].completed());
    assert_eq!(r[1].status_word(), "failed");
    agree("failing lane", &run(&bad), &r[1]);
    agree("good lane", &run(&good), &r[0]);
}

fn from_file(name: &str) -> Scenario {
    Scenario::from_file(std::path::Path::new(&format!(
        "{}/../../scenarios/{name}",
        env!("CARGO_MANIFEST_DIR")
    )))
    .unwrap()
}

/// scenarios/`name` cut to `duration` seconds (its metrics' tail a fifth of it).
fn from_file_short(name: &str, duration: f64) -> Scenario {
    let mut sc = from_file(name);
    sc.set("simulation.metrics_tail", duration / 5.0).unwrap();
    sc.set("duration", duration).unwrap();
    sc
}

/// Runs `scs` (every one supported) batched, holds each to the scalar engine ([`agree`]) and
/// counts the runs where `marked` holds; returns the batched results and that count.
fn agree_all(
    tag: &str,
    scs: &[Scenario],
    marked: fn(&RunResult) -> bool,
) -> (Vec<RunResult>, usize) {
    for sc in scs {
        batch::supports(sc).unwrap();
    }
    let batched = batch::run_many(scs, Isa::detect(), &rsmc_sim::Cancel::never());
    let mut worst: f64 = 0.0;
    let mut count = 0;
    for (i, (sc, b)) in scs.iter().zip(&batched).enumerate() {
        worst = worst.max(agree(&format!("{tag} {i} ({})", sc.name), &run(sc), b));
        count += marked(b) as usize;
    }
    eprintln!("{tag}: worst relative difference {worst:e}, {count} marked");
    (batched, count)
}

/// Every instruction set this CPU has.
fn isas() -> Vec<Isa> {
    #[allow(unused_mut)]
    let mut isas = vec![Isa::Portable];
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            isas.push(Isa::Avx2);
        }
        if std::arch::is_x86_feature_detected!("avx512f")
            && std::arch::is_x86_feature_detected!("avx512dq")
        {
            isas.push(Isa::Avx512);
        }
    }
    isas
}

/// Every `every`-th of `scs` run alone (the narrow kernel, padded), and all of them on every
/// instruction set, give `batched`'s bits.
fn alone_equal(tag: &str, scs: &[Scenario], batched: &[RunResult], every: usize) {
    for isa in isas() {
        let r = batch::run_many(scs, isa, &rsmc_sim::Cancel::never());
        for i in 0..scs.len() {
            assert_eq!(bits(&r[i]), bits(&batched[i]), "{tag} {i} on {isa:?}");
        }
    }
    for (i, sc) in scs.iter().enumerate().step_by(every) {
        let alone = batch::run_many(
            std::slice::from_ref(sc),
            Isa::detect(),
            &rsmc_sim::Cancel::never(),
        );
        assert_eq!(bits(&alone[0]), bits(&batched[i]), "{tag} {i} alone");
    }
}

/// A random sample of the robust adaptive-law options (issue 21) around the robust preset:
/// each weight vector's leakage of every kind, dead zones, the hard or the smooth projection
/// with a floor and a ceiling that the transient reaches, the random plant of
/// [`random_scenario`].
fn random_robust_scenario(i: u64) -> Scenario {
    use rsmc_sim::Value;
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(5000 + i);
    let mut sc = from_file_short("robust-step.toml", 2.0);
    sc.set("simulation.dt", 1e-3).unwrap();
    sc.set("plant.m", rng.random_range(0.5..2.5)).unwrap();
    sc.set("plant.J", rng.random_range(0.35..0.65)).unwrap();
    sc.set("sensor.noise_std", rng.random_range(0.0..2e-4))
        .unwrap();
    sc.set("sensor.seed", i).unwrap();
    if i % 2 == 0 {
        sc.set("disturbance.kind", "step").unwrap();
        sc.set("disturbance.t0", 1.0).unwrap();
        sc.set("disturbance.value", rng.random_range(-2.0..2.0))
            .unwrap();
    }
    let kinds = ["e_zero", "sigma", "switching_sigma", "e_prior"];
    for w in ["1", "2"] {
        let kind = kinds[(i as usize + if w == "1" { 0 } else { i as usize / 4 }) % 4];
        sc.set(
            &format!("controller.observer.leakage{w}"),
            Value::Choice(kind.into()),
        )
        .unwrap();
        sc.set(
            &format!("controller.observer.sigma{w}"),
            rng.random_range(0.01..0.5),
        )
        .unwrap();
        // small balls, so that switching σ passes through all three of its pieces
        sc.set(
            &format!("controller.observer.m0_{w}"),
            rng.random_range(0.05..2.0),
        )
        .unwrap();
        if rng.random_bool(0.5) {
            sc.set(
                &format!("controller.observer.dead_zone{w}"),
                rng.random_range(1e-6..1e-4),
            )
            .unwrap();
        }
    }
    if i % 3 == 2 {
        sc.set(
            "controller.observer.projection",
            Value::Choice("hard".into()),
        )
        .unwrap();
        sc.set("controller.observer.g_min", rng.random_range(1.6..2.0))
            .unwrap();
    } else {
        // a ceiling just above ĝ(0) = 2, which the stiffer plants' ĝ rises into
        sc.set("controller.observer.g_min", rng.random_range(1.0..1.8))
            .unwrap();
        sc.set(
            "controller.observer.projection_band",
            rng.random_range(0.02..0.1),
        )
        .unwrap();
        sc.set("controller.observer.g_max", rng.random_range(2.02..2.3))
            .unwrap();
    }
    sc
}

/// The robust adaptive-law options (issue 21) in lanes: the robust preset and random samples
/// of every option agree with the scalar engine as the published law does, and bit for bit
/// whatever the batch.
#[test]
fn batched_agrees_with_scalar_on_the_robust_law_options() {
    let mut scs = vec![
        from_file_short("robust-step.toml", 3.0),
        from_file_short("robust-sine.toml", 2.0),
    ];
    scs.extend((0..24).map(random_robust_scenario));
    let (batched, floors) = agree_all("robust sample", &scs, |r| {
        r.output.counters.g_floor_steps > 0
    });
    // the samples exercise the projections, not just the interior of [g_min, g_max]
    assert!(floors >= 3, "only {floors} samples reached ĝ's floor");
    alone_equal("robust sample", &scs, &batched, 5);
}

/// The paper's and the robust preset's step and sine cases.
const PRESETS: [&str; 4] = [
    "paper-step.toml",
    "paper-sine.toml",
    "robust-step.toml",
    "robust-sine.toml",
];

/// Composite adaptation and an adaptive η (issue 21's options that read x1d inside the step)
/// on a random sample around the paper's and the robust preset, step and sine: γ_c, and η's
/// γ, band and bounds with a ceiling that the transient reaches.
fn random_reading_reference_scenario(i: u64) -> Scenario {
    use rsmc_sim::Value;
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(7000 + i);
    let mut sc = from_file_short(PRESETS[i as usize % 4], 2.0);
    sc.set("simulation.dt", 1e-3).unwrap();
    sc.set("plant.m", rng.random_range(0.5..2.5)).unwrap();
    sc.set("sensor.noise_std", rng.random_range(0.0..2e-4))
        .unwrap();
    sc.set("sensor.seed", i).unwrap();
    // 0: composite only, 1: adaptive η only, 2: both
    let which = (i / 4) % 3;
    if which != 1 {
        sc.set("controller.observer.composite", rng.random_range(0.05..2.0))
            .unwrap();
    }
    if which != 0 {
        sc.set("controller.adaptive_eta", Value::Bool(true))
            .unwrap();
        sc.set("controller.eta_gamma", rng.random_range(1.0..50.0))
            .unwrap();
        sc.set("controller.eta_band", rng.random_range(1e-3..0.05))
            .unwrap();
        sc.set("controller.eta_min", rng.random_range(0.0..0.1))
            .unwrap();
        sc.set("controller.eta_max", rng.random_range(0.2..3.0))
            .unwrap();
    }
    if i % 5 == 3 {
        disturb_and_limit(&mut sc, &mut rng, i);
    }
    sc
}

/// The worst relative difference over the metrics between the scalar engine's run of `sc`
/// and its run with the plant's mass a few ulps up: how far rounding alone moves this run.
fn sensitivity_to_rounding(sc: &Scenario) -> f64 {
    let mut p = sc.clone();
    p.set("plant.m", sc.plant.model.m * (1.0 + 4.0 * f64::EPSILON))
        .unwrap();
    let (a, b) = (run(sc), run(&p));
    metrics_vec(&a.output.metrics)
        .into_iter()
        .zip(metrics_vec(&b.output.metrics))
        .filter(|((_, x), (_, y))| !(x.is_nan() && y.is_nan()))
        .map(|((_, x), (_, y))| {
            let scale = x.abs().max(y.abs());
            if scale == 0.0 {
                0.0
            } else {
                (x - y).abs() / scale
            }
        })
        .fold(0.0, f64::max)
}

/// The samples of `all` that rounding alone moves by less than 1e-11
/// ([`sensitivity_to_rounding`]), two orders below the tolerance they are held to; at least
/// `min` of them.
fn well_conditioned(all: &[Scenario], min: usize) -> Vec<Scenario> {
    let conditioned: Vec<Scenario> = all
        .iter()
        .filter(|sc| sensitivity_to_rounding(sc) <= 1e-11)
        .cloned()
        .collect();
    eprintln!(
        "{} of {} samples well-conditioned",
        conditioned.len(),
        all.len()
    );
    assert!(
        conditioned.len() >= min,
        "only {} of {} samples are well-conditioned",
        conditioned.len(),
        all.len()
    );
    conditioned
}

/// The well-conditioned samples of `all` (at least `min`, [`well_conditioned`]) held to the
/// scalar engine within 1e-9 ([`agree_all`]), every sample bit for bit across batches and
/// instruction sets ([`alone_equal`]); returns the batched results of `all`.
fn hold_to_scalar(tag: &str, all: &[Scenario], min: usize) -> Vec<RunResult> {
    let conditioned = well_conditioned(all, min);
    let (batched, _) = agree_all(tag, &conditioned, |_| false);
    alone_equal(tag, &conditioned, &batched, 5);
    let batched_all = batch::run_many(all, Isa::detect(), &rsmc_sim::Cancel::never());
    alone_equal(&format!("{tag}, all"), all, &batched_all, 7);
    batched_all
}

/// Composite adaptation and an adaptive η in lanes: x1d and ẋ1d at every stage's time for
/// s_y and η̂'s rate, η̂ clamped at the sample and integrated with the rest; within 1e-9 of the
/// scalar engine, bit for bit whatever the batch, and each option changes the run.
///
/// A run that rounding alone moves by more than 1e-10 — its scalar run with the mass a few
/// ulps up differs by more — cannot be held to 1e-9 by any engine: such a sample (the robust
/// preset's sign(ỹ) on the sine with an adaptive η chatters, and an ulp moves its IAE by
/// 2e-3 within 2 s) is held to bit-identity only, and there may be at most two of them.
#[test]
fn batched_agrees_with_scalar_with_composite_adaptation_and_adaptive_eta() {
    let all: Vec<Scenario> = (0..24).map(random_reading_reference_scenario).collect();
    let (conditioned, chaotic): (Vec<Scenario>, Vec<Scenario>) = all
        .iter()
        .cloned()
        .partition(|sc| sensitivity_to_rounding(sc) <= 1e-10);
    assert!(
        chaotic.len() <= 2,
        "{} of 24 samples are moved by rounding",
        chaotic.len()
    );
    let (batched, _) = agree_all("composite / adaptive η", &conditioned, |_| false);
    alone_equal("composite / adaptive η", &conditioned, &batched, 5);
    let batched_all = batch::run_many(&all, Isa::detect(), &rsmc_sim::Cancel::never());
    alone_equal("composite / adaptive η, all", &all, &batched_all, 7);
    // the same samples without the options run otherwise: the lanes do use them
    let mut plain = all.clone();
    for sc in &mut plain {
        sc.set("controller.observer.composite", 0.0).unwrap();
        sc.set("controller.adaptive_eta", rsmc_sim::Value::Bool(false))
            .unwrap();
    }
    let without = batch::run_many(&plain, Isa::detect(), &rsmc_sim::Cancel::never());
    for (i, (a, b)) in batched_all.iter().zip(&without).enumerate() {
        assert_ne!(
            a.output.metrics, b.output.metrics,
            "sample {i}: the option changes nothing"
        );
    }
}

/// Sampled-data mode at random around the paper's and the robust preset's step and sine (the
/// firmware's loop, sweep-rate's study): sample periods from 0.1 to 5 ms, forward Euler or RK4
/// against the held sample, 1 to 4 plant substeps, a quantised encoder, a delay of 1 to 3
/// samples, noise, disturbances and limits, now and then composite adaptation or an adaptive η.
fn random_sampled_scenario(i: u64) -> Scenario {
    use rsmc_sim::Value;
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(9000 + i);
    let mut sc = from_file_short(PRESETS[i as usize % 4], 2.0);
    sc.set("simulation.mode", "sampled").unwrap();
    let dts = [1e-4, 5e-4, 1e-3, 2e-3, 5e-3];
    sc.set("simulation.dt", dts[(i as usize / 4) % 5]).unwrap();
    if i % 3 == 1 {
        sc.set("simulation.discretization", Value::Choice("rk4".into()))
            .unwrap();
    }
    sc.set("simulation.plant_substeps", Value::Int(1 + i % 4))
        .unwrap();
    sc.set("plant.m", rng.random_range(0.5..2.5)).unwrap();
    if i % 2 == 0 {
        sc.set(
            "sensor.quantization",
            2.0 * std::f64::consts::PI / f64::powi(2.0, 12 + (i % 5) as i32),
        )
        .unwrap();
    }
    sc.set("sensor.noise_std", rng.random_range(0.0..2e-4))
        .unwrap();
    sc.set("sensor.seed", i).unwrap();
    if i % 4 == 1 {
        sc.set("sensor.delay_samples", Value::Int(1 + i % 3))
            .unwrap();
    }
    if i % 7 == 3 {
        sc.set("controller.observer.composite", rng.random_range(0.05..1.0))
            .unwrap();
    }
    if i % 7 == 5 {
        sc.set("controller.adaptive_eta", Value::Bool(true))
            .unwrap();
        sc.set("controller.eta_max", rng.random_range(0.2..2.0))
            .unwrap();
    }
    if i % 5 == 2 {
        disturb_and_limit(&mut sc, &mut rng, i);
    } else if i % 2 == 1 {
        moving_disturbance(&mut sc, &mut rng);
    }
    sc
}

/// Sampled-data mode in lanes: the firmware update (Euler or RK4 against the sample), the
/// plant alone in its substeps with u held; within 1e-9 of the scalar engine where rounding
/// alone moves the run by less than 1e-11 ([`sensitivity_to_rounding`]), bit for bit whatever
/// the batch. A fifth of the samples diverge (200 Hz, RK4 against the held sample): their
/// metrics up to the failure are rounding amplified, and they are held to the same status only.
#[test]
fn batched_agrees_with_scalar_in_sampled_data_mode() {
    let all: Vec<Scenario> = (0..40).map(random_sampled_scenario).collect();
    let batched_all = batch::run_many(&all, Isa::detect(), &rsmc_sim::Cancel::never());
    for (i, (sc, b)) in all.iter().zip(&batched_all).enumerate() {
        assert_eq!(
            run(sc).status_word(),
            b.status_word(),
            "sampled {i}: status"
        );
    }
    let conditioned = well_conditioned(&all, 25);
    let (batched, saturating) = agree_all("sampled", &conditioned, |r| {
        r.output.counters.saturated_steps > 0
    });
    eprintln!(
        "sampled: {} conditioned, {saturating} saturating",
        conditioned.len()
    );
    alone_equal("sampled", &conditioned, &batched, 7);
    alone_equal("sampled, all", &all, &batched_all, 11);
}

/// The power reaching law −η|s|^p σ(s) − μs in lanes (|s|^p from the lane maths, within 32 ulp
/// of libm's powf): random p, η and μ on the paper's and the robust preset's step and sine,
/// now and then an adaptive η or sampled-data mode; within 1e-9 of the scalar engine where
/// rounding alone moves the run by less, bit for bit whatever the batch, and p changes the run.
#[test]
fn batched_agrees_with_scalar_with_the_power_reaching_law() {
    use rsmc_sim::Value;
    let (all, ps): (Vec<Scenario>, Vec<f64>) = (0..24u64)
        .map(|i| {
            let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(11000 + i);
            let mut sc = from_file_short(PRESETS[i as usize % 4], 2.0);
            sc.set("simulation.dt", 1e-3).unwrap();
            sc.set("controller.reaching", Value::Choice("power".into()))
                .unwrap();
            let p = rng.random_range(0.05..1.0);
            sc.set("controller.p", p).unwrap();
            sc.set("controller.eta", rng.random_range(0.05..5.0))
                .unwrap();
            sc.set("controller.mu", rng.random_range(1.0..20.0))
                .unwrap();
            sc.set("plant.m", rng.random_range(0.5..2.5)).unwrap();
            sc.set("sensor.noise_std", rng.random_range(0.0..2e-4))
                .unwrap();
            sc.set("sensor.seed", i).unwrap();
            if i % 5 == 1 {
                sc.set("controller.adaptive_eta", Value::Bool(true))
                    .unwrap();
            }
            if i % 6 == 4 {
                sc.set("simulation.mode", "sampled").unwrap();
            }
            (sc, p)
        })
        .unzip();
    let batched_all = hold_to_scalar("power law", &all, 14);
    let mut other_p = all.clone();
    for (sc, p) in other_p.iter_mut().zip(&ps) {
        sc.set("controller.p", p * 0.5).unwrap();
    }
    let moved = batch::run_many(&other_p, Isa::detect(), &rsmc_sim::Cancel::never());
    for (i, (a, b)) in batched_all.iter().zip(&moved).enumerate() {
        assert_ne!(
            a.output.metrics, b.output.metrics,
            "sample {i}: p changes nothing"
        );
    }
}

/// The regressor filter in lanes: h̄ (N more states, h̄̇ = h − a h̄) as the regressor of
/// eq. (10) on the general path, random poles a on the paper's and the robust preset's step
/// and sine, now and then sampled-data mode, composite adaptation, an adaptive η or the power
/// law; within 1e-9 of the scalar engine where rounding alone moves the run by less, bit for
/// bit whatever the batch, and the filter and its pole each change the run.
#[test]
fn batched_agrees_with_scalar_with_the_regressor_filter() {
    use rsmc_sim::Value;
    let (all, poles): (Vec<Scenario>, Vec<f64>) = (0..24u64)
        .map(|i| {
            let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(15000 + i);
            let mut sc = from_file_short(PRESETS[i as usize % 4], 2.0);
            sc.set("simulation.dt", 1e-3).unwrap();
            sc.set("controller.observer.regressor_filter", Value::Bool(true))
                .unwrap();
            let a = rng.random_range(0.2..50.0);
            sc.set("controller.observer.filter_a", a).unwrap();
            sc.set("plant.m", rng.random_range(0.5..2.5)).unwrap();
            sc.set("sensor.noise_std", rng.random_range(0.0..2e-4))
                .unwrap();
            sc.set("sensor.seed", i).unwrap();
            match i % 6 {
                1 => sc.set("simulation.mode", "sampled").unwrap(),
                3 => sc
                    .set("controller.observer.composite", rng.random_range(0.05..1.0))
                    .unwrap(),
                5 => sc
                    .set("controller.adaptive_eta", Value::Bool(true))
                    .unwrap(),
                _ => {}
            }
            if i % 8 == 6 {
                sc.set("controller.reaching", Value::Choice("power".into()))
                    .unwrap();
                sc.set("controller.p", rng.random_range(0.3..1.0)).unwrap();
            }
            if i % 4 == 2 {
                disturb_and_limit(&mut sc, &mut rng, i);
            }
            (sc, a)
        })
        .unzip();
    let batched_all = hold_to_scalar("regressor filter", &all, 16);
    let mut unfiltered = all.clone();
    let mut other_pole = all.clone();
    for ((u, o), a) in unfiltered.iter_mut().zip(&mut other_pole).zip(&poles) {
        u.set("controller.observer.regressor_filter", Value::Bool(false))
            .unwrap();
        o.set("controller.observer.filter_a", a * 1.5).unwrap();
    }
    for (what, variant) in [("the filter", unfiltered), ("its pole", other_pole)] {
        let moved = batch::run_many(&variant, Isa::detect(), &rsmc_sim::Cancel::never());
        for (i, (a, b)) in batched_all.iter().zip(&moved).enumerate() {
            assert_ne!(
                a.output.metrics, b.output.metrics,
                "sample {i}: {what} changes nothing"
            );
        }
    }
}
