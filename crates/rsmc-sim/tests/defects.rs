//! Regression tests for the defects found on review of the scenario model (the plot and
//! signal defects are driven through the binary in `rsmc-cli/tests/reliability.rs`).

use std::path::Path;

use rsmc_sim::paper::{Experiment, Study};
use rsmc_sim::{run, run_guarded, Scenario};

fn shipped(file: &str) -> Scenario {
    Scenario::from_file(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../scenarios")
            .join(file),
    )
    .unwrap()
}

fn shortened(file: &str, duration: f64) -> Scenario {
    let mut sc = shipped(file);
    sc.set("simulation.metrics_tail", duration / 5.0).unwrap();
    sc.set("duration", duration).unwrap();
    sc
}

/// The adaptive solver's trace ended with its final sample twice (two rows at t = T, one
/// step too many, RMSE off by √(N+1)/√N).
#[test]
fn adaptive_trace_has_each_instant_once() {
    let mut sc = shortened("paper-step-adaptive.toml", 0.5);
    sc.set("simulation.output_every", 1usize).unwrap();
    let r = run(&sc);
    assert!(r.completed(), "{:?}", r.notes);
    let steps = (0.5 / sc.simulation.dt).round() as u64;
    assert_eq!(
        r.output.counters.steps,
        steps + 1,
        "samples t = 0, dt, …, T"
    );
    let t: Vec<f64> = r.output.trace.rows.iter().map(|x| x.t).collect();
    eprintln!("last instants: {:?}", &t[t.len() - 3..]);
    assert_eq!(t.len() as u64, steps + 1);
    assert!(t.windows(2).all(|w| w[1] > w[0]), "strictly increasing");
    assert!((t[t.len() - 1] - 0.5).abs() < 1e-12);
}

/// The last row of an RK4 run paired q(T) with the previous step's y, x̂, f̂, ĝ, u, s, ỹ. Now
/// it is the law evaluated at T: exactly the row at T of a run one step longer.
#[test]
fn last_trace_row_is_the_law_at_the_final_instant() {
    for file in ["paper-step.toml", "paper-sine.toml", "paper-step-smc.toml"] {
        let dt = 1e-4;
        let mut a = shortened(file, 0.2);
        a.set("simulation.output_every", 1usize).unwrap();
        let mut b = a.clone();
        b.set("duration", 0.2 + dt).unwrap();
        let ra = run(&a);
        let rb = run(&b);
        let last = ra.output.trace.rows.last().unwrap();
        let at_t = rb
            .output
            .trace
            .rows
            .iter()
            .find(|x| (x.t - last.t).abs() < 1e-12)
            .unwrap();
        // bit for bit, NaN (a signal the controller lacks) included
        let bits = |r: &rsmc_sim::sim::trace::TraceRow| r.values().map(f64::to_bits);
        assert_eq!(
            bits(last),
            bits(at_t),
            "{file}: the final row is the state and law at T"
        );
        assert_eq!(last.y, last.q, "{file}: an ideal sensor reads q(T)");
    }
}

fn csv_column(csv: &str, name: &str) -> Vec<String> {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let i = header.iter().position(|h| *h == name).unwrap();
    lines
        .map(|l| l.split(',').nth(i).unwrap().to_string())
        .collect()
}

/// The SMC and the PID wrote y, q̇, the nominal f and 1/J under the estimates' names. Now the
/// columns of signals they do not have are empty.
#[test]
fn controllers_without_an_observer_leave_its_columns_empty() {
    let smc = run(&shortened("paper-step-smc.toml", 0.1));
    let pid = run(&shortened("pid-step.toml", 0.1));
    let rsmc = run(&shortened("paper-step.toml", 0.1));
    for (r, empty, filled) in [
        (
            &smc,
            &["x_hat1", "x_hat2", "f_hat", "g_hat", "y_tilde"][..],
            &["q", "u", "s", "f", "g"][..],
        ),
        (
            &pid,
            &["x_hat1", "x_hat2", "f_hat", "g_hat", "y_tilde", "s"][..],
            &["q", "u", "f", "g"][..],
        ),
        (
            &rsmc,
            &[][..],
            &["x_hat1", "x_hat2", "f_hat", "g_hat", "y_tilde", "s"][..],
        ),
    ] {
        let csv = r.output.trace.to_csv();
        for c in empty {
            assert!(
                csv_column(&csv, c).iter().all(|v| v.is_empty()),
                "{}: {c} is empty",
                r.controller
            );
        }
        for c in filled {
            assert!(
                csv_column(&csv, c).iter().all(|v| v.parse::<f64>().is_ok()),
                "{}: {c} is filled",
                r.controller
            );
        }
    }
}

/// `output_every = 0` was documented as "keep none but the last", rejected by validation and
/// treated as 1 by the loop. Now it is rejected everywhere with one message, and the engine's
/// type cannot hold it.
#[test]
fn output_every_zero_is_rejected_with_its_message() {
    let mut sc = shipped("paper-step.toml");
    assert_eq!(
        sc.set("simulation.output_every", 0usize)
            .unwrap_err()
            .to_string(),
        "simulation.output_every: = 0: must be >= 1 (keep every n-th step)"
    );
    let cfg = rsmc_sim::scenario::setup::loop_config(&sc);
    let _: std::num::NonZeroUsize = cfg.output_every;
}

/// The report indexed runs by name and panicked when one was missing; experiments were
/// matched to runs by searching the TOML text. Now a missing or failed run leaves its
/// findings saying so, and the rest of the report stands.
#[test]
fn report_survives_missing_and_failed_runs() {
    let empty = Study::default().report();
    assert!(empty
        .findings
        .iter()
        .all(|f| f.paragraphs[0].starts_with("Not available")));
    assert!(empty
        .table1
        .rows
        .iter()
        .any(|r| r.contains(&"—".to_string())));
    assert!(!empty.checks.iter().any(|c| c.passed));

    let mut study = Study::default();
    let mut step = shortened("paper-step.toml", 1.0);
    step.set("simulation.dt", 1e-3).unwrap();
    study.runs.insert(Experiment::Step, run(&step));
    let mut bad = shipped("paper-step-smc.toml");
    bad.set("simulation.state_bound", 1e-3).unwrap(); // fails at once
    let failed = run_guarded(&bad);
    assert!(!failed.completed());
    study.runs.insert(Experiment::StepSmc, failed);
    let report = study.report();
    let matches = &report.findings[0];
    assert!(
        matches.paragraphs[0].contains("paper-step-smc.toml")
            && matches.paragraphs[0].contains("did not complete (failed)"),
        "{matches:?}"
    );
    assert_eq!(report.failures.len(), 1);
    assert_eq!(report.all_runs.rows.len(), 2);
    assert!(report.checks[0].text.starts_with("RSMC rise time"));
}

/// Every number in the findings comes from the scenarios and the runs: changing a scenario
/// parameter that the prose quotes changes the prose.
#[test]
fn findings_quote_the_scenarios_not_typed_in_numbers() {
    let make = |k1: f64, dt: f64| {
        let mut study = Study::default();
        for e in [
            Experiment::Sine,
            Experiment::SineM2,
            Experiment::StepNoise,
            Experiment::SineNoise,
        ] {
            let mut sc = e.scenario().unwrap();
            sc.set("simulation.metrics_tail", 0.1).unwrap();
            sc.set("duration", 0.5).unwrap();
            sc.set("simulation.dt", dt).unwrap();
            sc.set("controller.observer.k1", k1).unwrap();
            study.runs.insert(e, run(&sc));
        }
        study.findings()
    };
    let a = make(400.0, 1e-4);
    let b = make(350.0, 2e-4);
    let text = |f: &[rsmc_sim::io::report::Finding], title: &str| {
        f.iter()
            .find(|x| x.title.starts_with(title))
            .unwrap()
            .paragraphs[0]
            .clone()
    };
    assert!(text(&a, "Sine tracking").contains("K1 = 400"));
    assert!(text(&b, "Sine tracking").contains("K1 = 350"));
    assert!(text(&a, "Sensor noise").contains("every 1e-4-s sample"));
    assert!(text(&b, "Sensor noise").contains("every 2e-4-s sample"));
    assert!(text(&a, "Sine tracking").contains("over the last 0.1000 s"));
}
