//! The fixed-step RK4 loop against an independent adaptive solver, and the sampled-data mode
//! against the continuous one, on the paper's step case.

use std::path::Path;

use rsmc_sim::{run, Metrics, Scenario};

fn paper_step(duration: f64) -> Scenario {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper-step.toml");
    let mut sc = Scenario::from_file(&p).unwrap();
    sc.set("duration", duration).unwrap();
    sc.set("simulation.metrics_tail", 0.5).unwrap();
    sc
}

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

fn report(tag: &str, a: &Metrics, b: &Metrics) -> [f64; 4] {
    let d = [
        rel(a.rise_time_s.unwrap(), b.rise_time_s.unwrap()),
        rel(a.settling_time_s.unwrap(), b.settling_time_s.unwrap()),
        rel(a.iae, b.iae),
        rel(a.ise, b.ise),
    ];
    eprintln!("{tag}: relative differences rise/settling/IAE/ISE = {d:?}");
    d
}

#[test]
fn rk4_agrees_with_adaptive_dop853() {
    let rk4 = run(&paper_step(3.0));
    let mut sc = paper_step(3.0);
    sc.set("simulation.solver", "adaptive").unwrap();
    sc.set("simulation.smooth_eps", 1e-6).unwrap();
    sc.set("simulation.rtol", 1e-10).unwrap();
    sc.set("simulation.atol", 1e-12).unwrap();
    let ad = run(&sc);
    assert!(rk4.completed() && ad.completed(), "{:?}", ad.notes);
    assert!(
        ad.notes.iter().any(|n| n.contains("tanh(ỹ/1e-6)")),
        "the substitution is stated"
    );
    let d = report("rk4 vs adaptive", &rk4.output.metrics, &ad.output.metrics);
    // The two differ by the zero-order hold of u over dt = 1e-4 s (RK4 loop) and the
    // boundary layer of tanh(ỹ/1e-6) (oracle); measured ≈ 3e-4 … 1.1e-3. 2.5e-3 bounds that
    // with margin, and is 20× below the 5 % tolerance the reproduction is judged by.
    for (name, x) in ["rise", "settling", "IAE", "ISE"].iter().zip(d) {
        assert!(x < 2.5e-3, "{name}: relative difference {x:e}");
    }
    assert!(rk4.output.metrics.steady_state_error < 2e-5);
    assert!(ad.output.metrics.steady_state_error < 2e-5);
}

#[test]
fn rk4_converges_with_the_step() {
    let a = run(&paper_step(2.0));
    let mut sc = paper_step(2.0);
    sc.set("simulation.dt", 5e-5).unwrap();
    let b = run(&sc);
    let d = report("dt 1e-4 vs 5e-5", &a.output.metrics, &b.output.metrics);
    // the hold of u is first order in dt: halving dt moves the metrics by O(μ dt) ≈ 5e-4
    for x in d {
        assert!(x < 2e-3, "relative difference {x:e}");
    }
}

fn sampled(duration: f64, dt: f64, disc: &str) -> Scenario {
    let mut sc = paper_step(duration);
    sc.set("simulation.mode", "sampled").unwrap();
    sc.set("simulation.dt", dt).unwrap();
    sc.set("simulation.plant_substeps", 10usize).unwrap();
    sc.set("simulation.discretization", disc).unwrap();
    sc.set("simulation.output_every", 1usize).unwrap();
    sc
}

#[test]
fn sampled_data_at_1khz_stays_close_to_continuous() {
    let cont = run(&paper_step(3.0));
    let samp = run(&sampled(3.0, 1e-3, "euler"));
    assert!(samp.completed());
    let d = report(
        "sampled 1 kHz (Euler) vs continuous",
        &samp.output.metrics,
        &cont.output.metrics,
    );
    // Measured 0.07 % … 0.23 %: the 1-ms hold of y and u against a 0.44-s rise; 1 % bound.
    for x in d {
        assert!(x < 0.01, "relative difference {x:e}");
    }
    assert!(samp.output.metrics.overshoot_pct.unwrap() < 0.5);
    assert!(samp.output.metrics.steady_state_error < 1e-4);
}

/// Why the firmware update defaults to forward Euler: RK4 with the sample held over its
/// stages compares x̂1 at t + dt/2 with y(t), a lagged measurement, and slows the loop.
#[test]
fn held_sample_rk4_lags_where_euler_does_not() {
    let cont = run(&paper_step(3.0)).output.metrics;
    let euler = run(&sampled(3.0, 1e-3, "euler")).output.metrics;
    let rk4 = run(&sampled(3.0, 1e-3, "rk4")).output.metrics;
    let (c, e, r) = (
        cont.rise_time_s.unwrap(),
        euler.rise_time_s.unwrap(),
        rk4.rise_time_s.unwrap(),
    );
    eprintln!("rise: continuous {c:.4}, sampled Euler {e:.4}, sampled RK4 {r:.4}");
    assert!(rel(r, c) > 0.1, "RK4 with a held sample lags by > 10 %");
    assert!(rel(e, c) < 0.01, "Euler stays within 1 %");
}

/// A step disturbance of 2 rad/s² (a torque of 1 N·m with J = 0.5) at t = 1.5 s is rejected:
/// the observer's high-gain injection and the law absorb it, and the error stays below 1e-4 rad.
#[test]
fn step_disturbance_is_rejected() {
    let clean = run(&paper_step(3.0));
    let mut sc = paper_step(3.0);
    sc.set("disturbance.kind", "step").unwrap();
    sc.set("disturbance.value", 2.0).unwrap();
    sc.set("disturbance.t0", 1.5).unwrap();
    let r = run(&sc);
    assert!(r.completed());
    let diff = |pred: fn(f64) -> bool, f: fn(&rsmc_sim::sim::trace::TraceRow) -> f64| {
        r.output
            .trace
            .rows
            .iter()
            .zip(&clean.output.trace.rows)
            .filter(|(a, _)| pred(a.t))
            .map(|(a, b)| (f(a) - f(b)).abs())
            .fold(0.0, f64::max)
    };
    // before t0 the runs are identical; after it u must change by about J·d = 1 N·m
    assert_eq!(diff(|t| t < 1.5, |x| x.q), 0.0);
    let du = diff(|t| t > 2.0, |x| x.u);
    eprintln!("max |Δu| after the disturbance: {du:.3} N·m");
    assert!(
        du > 0.5,
        "the disturbance reaches the plant and the law answers it"
    );
    let e_after = r
        .output
        .trace
        .rows
        .iter()
        .filter(|x| x.t > 1.5)
        .map(|x| x.e.abs())
        .fold(0.0, f64::max);
    assert!(e_after < 1e-4, "max |e| after the disturbance {e_after:e}");
}

/// One run of `ctl` on `sc` through the dispatched engine (the AVX2 + FMA copy on a CPU that
/// has them) or the baseline copy: its output and its trace.
fn engine_run<C: rsmc_core::controller::Controller<f64>>(
    sc: &Scenario,
    ctl: &C,
    portable: bool,
) -> (
    rsmc_sim::sim::engine::RunOutput,
    rsmc_sim::sim::trace::Trace,
) {
    use rsmc_sim::scenario::setup;
    use rsmc_sim::sim::engine::{simulate_into, simulate_into_portable};
    let (plant, cfg, x0) = (
        setup::plant(sc),
        setup::loop_config(sc),
        setup::plant_x0(sc),
    );
    let mut env = setup::environment(sc);
    let mut trace = rsmc_sim::sim::trace::Trace::default();
    let o = if portable {
        simulate_into_portable(&plant, x0, ctl, &mut env, &cfg, &mut trace)
    } else {
        simulate_into(&plant, x0, ctl, &mut env, &cfg, &mut trace)
    };
    (o, trace)
}

/// [`engine_run`] as text (`{:?}` of an f64 is its shortest round-trip form, so equal text is
/// equal bits).
fn copy_output<C: rsmc_core::controller::Controller<f64>>(
    sc: &Scenario,
    ctl: &C,
    portable: bool,
) -> String {
    let (o, trace) = engine_run(sc, ctl, portable);
    assert!(trace.rows.len() > 100, "{} rows", trace.rows.len());
    format!("{:?}\n{:?}\n{:?}", o.metrics, o.counters, trace.rows)
}

/// `sc`'s controller through both copies of the engine.
fn both_copies(sc: &Scenario) -> (String, String) {
    use rsmc_sim::scenario::{setup, spec::ControllerSpec};
    match &sc.controller {
        ControllerSpec::RsmcNq(c) => {
            let ctl = setup::rsmc::<7, 0>(c);
            (copy_output(sc, &ctl, false), copy_output(sc, &ctl, true))
        }
        ControllerSpec::Smc(c) => {
            let ctl = setup::smc(c, setup::plant(sc).gravity);
            (copy_output(sc, &ctl, false), copy_output(sc, &ctl, true))
        }
        ControllerSpec::Pid(c) => (copy_output(sc, c, false), copy_output(sc, c, true)),
    }
}

/// The engine's instruction-set copies compute the same operations in the same order, so
/// every row and metric is the same to the bit — for the paper's step with noise and a
/// torque step, the robust preset on a sine, the sampled-data mode (Euler and RK4), the
/// classic SMC and the PID. (On a CPU without AVX2 both calls run the baseline copy and the
/// test checks only that the loop is deterministic.)
#[test]
fn the_engines_instruction_set_copies_agree_to_the_bit() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let load = |f: &str| {
        let mut sc = Scenario::from_file(&root.join(f)).unwrap();
        sc.set("duration", 2.0).unwrap();
        sc
    };
    let mut noisy = load("paper-step-noise.toml");
    noisy.set("disturbance.kind", "step").unwrap();
    noisy.set("disturbance.value", 1.0).unwrap();
    noisy.set("disturbance.t0", 1.0).unwrap();
    let mut cases = vec![
        ("paper step, noise, torque step", noisy),
        ("robust sine", load("robust-sine.toml")),
        ("classic SMC", load("paper-step-smc.toml")),
        ("PID", load("pid-step.toml")),
    ];
    for disc in ["euler", "rk4"] {
        let mut s = load("paper-step.toml");
        s.set("simulation.mode", "sampled").unwrap();
        s.set("simulation.dt", 1e-3).unwrap();
        s.set("simulation.discretization", disc).unwrap();
        cases.push(("sampled", s));
    }
    for (tag, sc) in &cases {
        let (dispatched, portable) = both_copies(sc);
        assert!(dispatched == portable, "{tag}: the two copies differ");
    }
}

/// `sc` through the engine and through `closed_loop_rk4_step` driven by `IdealInputs`, which
/// samples every input afresh at every stage; every row's t, q, q_d, q̇_d and u must be the
/// same bits. Returns how many steps ended at exactly the next one's t (where the engine
/// reuses its last reference sample, if it took one).
fn engine_against_core_step<C: rsmc_core::controller::Controller<f64>>(
    tag: &str,
    sc: &Scenario,
    ctl: &C,
) -> usize {
    use rsmc_core::controller::Measurement;
    use rsmc_core::{closed_loop_rk4_step, IdealInputs, Plant};
    use rsmc_sim::scenario::setup;
    let (_, trace) = engine_run(sc, ctl, false);
    let (plant, cfg, x0) = (
        setup::plant(sc),
        setup::loop_config(sc),
        setup::plant_x0(sc),
    );
    let reference = setup::environment(sc).reference;

    let inputs = (IdealInputs { reference }, &plant);
    let mut x = (x0, ctl.initial_state());
    let every = cfg.output_every.get();
    let steps = (cfg.duration / cfg.dt).round() as usize;
    let (mut rows, mut reused) = (0, 0);
    for k in 0..steps {
        let t = k as f64 * cfg.dt;
        reused += usize::from((k + 1) as f64 * cfg.dt == t + cfg.dt);
        let j = plant.joint(&x.0);
        let m0 = Measurement {
            y: j[0],
            q_dot: j[1],
        };
        let r0 = reference.sample(t);
        let (_, u) = closed_loop_rk4_step(&plant, ctl, &inputs, &mut x, &m0, r0, t, cfg.dt);
        if k % every == 0 {
            let row = &trace.rows[k / every];
            let want = [t, j[0], r0.r, r0.r_dot, u];
            let got = [row.t, row.q, row.q_d, row.q_dot_d, row.u];
            assert!(
                want.iter()
                    .zip(&got)
                    .all(|(a, b)| a.to_bits() == b.to_bits()),
                "{tag}, step {k}: the core's {want:?}, the engine's {got:?}"
            );
            rows += 1;
        }
    }
    assert_eq!(rows, steps / every, "{tag}");
    reused
}

/// The engine's loop is the core's closed-loop step and nothing else, on sines at 10 kHz: the
/// engine reuses a step's last reference sample (at t + dt) as the next step's where the two
/// times are the same number, and hands the stages zeros for the reference where the
/// controller's derivative does not read it (the published law, the SMC). Each case's rows
/// are, bit for bit, those of the core step with every input sampled afresh — a reuse one ulp
/// off in time fails it, and so would a derivative that read the zeros.
#[test]
fn the_engine_is_the_core_step_with_every_input_sampled_afresh() {
    use rsmc_core::controller::Controller;
    use rsmc_sim::scenario::{setup, spec::ControllerSpec};
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let load = |f: &str, sets: &[(&str, &str)]| {
        let mut sc = Scenario::from_file(&root.join(f)).unwrap();
        sc.set("duration", 2.0).unwrap();
        for (path, v) in sets {
            sc.set_text(path, v).unwrap();
        }
        sc
    };
    let sine = [("reference.kind", "sine"), ("reference.amplitude", "0.5")];
    let cases = [
        ("published law", load("paper-sine.toml", &[])),
        (
            "composite adaptation",
            load(
                "paper-sine.toml",
                &[("controller.observer.composite", "0.5")],
            ),
        ),
        (
            "adaptive eta",
            load("robust-sine.toml", &[("controller.adaptive_eta", "true")]),
        ),
        ("classic SMC", load("paper-step-smc.toml", &sine)),
        ("PID", load("pid-step.toml", &sine)),
    ];
    let mut readers = 0;
    for (tag, sc) in &cases {
        let steps = (sc.duration / sc.simulation.dt).round() as usize;
        let (reused, reads) = match &sc.controller {
            ControllerSpec::RsmcNq(c) => {
                let ctl = setup::rsmc::<7, 0>(c);
                let reused = engine_against_core_step(tag, sc, &ctl);
                (reused, ctl.derivative_reads_reference())
            }
            ControllerSpec::Smc(c) => {
                let ctl = setup::smc(c, setup::plant(sc).gravity);
                let reused = engine_against_core_step(tag, sc, &ctl);
                (reused, ctl.derivative_reads_reference())
            }
            ControllerSpec::Pid(c) => (engine_against_core_step(tag, sc, c), true),
        };
        readers += usize::from(reads);
        // the case the reuse is for, and the case where it must not happen, both occur
        assert!(
            reused > steps / 2 && reused < steps,
            "{tag}: {reused} of {steps}"
        );
        assert_eq!(
            reads,
            !matches!(*tag, "published law" | "classic SMC"),
            "{tag}"
        );
    }
    assert_eq!(readers, 3);
}
