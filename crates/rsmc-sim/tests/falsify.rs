//! Requirements on runs and the falsifier: the monitor fed by the batched kernel against the
//! scalar engine's and the offline robustness of the kept trace, requirements in a Monte Carlo
//! study, and falsification — deterministic, within its budget, its counterexample reproducing,
//! its file's errors named.

use std::path::Path;

use rsmc_sim::studies::falsify::{Falsification, FalsifyFile, FalsifyMethod};
use rsmc_sim::studies::montecarlo::{run_range, summarize, Study};
use rsmc_sim::studies::requirement::Requirement;
use rsmc_sim::studies::tune::TuneParam;
use rsmc_sim::{Cancel, RunStatus, Scenario};

fn root() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

const SPEC: &str =
    "always[1.5,5](abs(e) <= 0.002) and always(q <= 0.102) and always[5,5](abs(e) <= 0.001)";

/// The trace's columns by name, for the offline robustness.
fn columns(r: &rsmc_sim::RunResult) -> Vec<(String, Vec<f64>)> {
    let rows = &r.output.trace.rows;
    rsmc_sim::sim::trace::COLUMNS
        .iter()
        .enumerate()
        .map(|(i, c)| {
            (
                c.to_string(),
                rows.iter().map(|row| row.values()[i]).collect(),
            )
        })
        .collect()
}

fn falsify_file(method: FalsifyMethod, budget: usize, seed: u64) -> FalsifyFile {
    let text = std::fs::read_to_string(root().join("studies/falsify/falsify-rsmc.toml")).unwrap();
    let mut f: FalsifyFile = toml::from_str(&text).unwrap();
    f.method = method;
    f.budget = budget;
    f.seed = seed;
    f
}

fn resolve(f: FalsifyFile) -> Result<Falsification, String> {
    Falsification::resolve(f, &root().join("studies/falsify"), "f.toml").map_err(|e| e.to_string())
}

#[test]
fn the_kernel_s_rows_give_the_scalar_engine_s_robustness() {
    let study = Study::from_file(&root().join("studies/mc-rsmc.toml")).unwrap();
    let req = Requirement::parse(SPEC).unwrap();
    assert!(req.batched());
    for every in [1usize, 10] {
        let scs: Vec<Result<Scenario, String>> = (0..40)
            .map(|i| {
                let mut sc = study.sample(i).0.unwrap().link().unwrap().clone();
                sc.simulation.output_every = every;
                Ok(sc)
            })
            .collect();
        let batched = req.run_many(scs.clone(), &Cancel::never());
        let mut violated = 0;
        for (sc, b) in scs.iter().zip(batched) {
            let sc = sc.as_ref().unwrap();
            let (_, rho_b) = b.unwrap();
            let (r, rho_s) = req.run(sc, true, &Cancel::never()).unwrap();
            assert_eq!(r.run_status(), RunStatus::Completed);
            // the scalar engine's monitor equals the offline robustness of its trace, bit for bit
            let cols = columns(&r);
            let n = cols[0].1.len();
            let h = sc.simulation.dt * every as f64;
            let offline = rsmc_sim::stl::robustness(req.formula(), &cols, n, h).unwrap()[0];
            assert_eq!(rho_s.to_bits(), offline.to_bits(), "every {every}");
            // the kernel's exp/sin/tanh differ from libm's in the last bits (its metrics agree
            // to 1e-9 relative): its q, about 0.1 rad, to ~1e-10 rad, and ρ with it
            assert!(
                (rho_b - rho_s).abs() <= 1e-9,
                "every {every}: {rho_b} vs {rho_s}"
            );
            violated += (rho_s < 0.0) as usize;
        }
        // the paper's preset misses the specification in about 40 % of the plants
        assert!((8..=28).contains(&violated), "{violated}");
    }
}

#[test]
fn a_monte_carlo_requirement_is_the_metric_rho_and_gives_the_worst_sample() {
    let text = std::fs::read_to_string(root().join("studies/mc-rsmc.toml")).unwrap();
    let mut file: rsmc_sim::studies::montecarlo::StudyFile = toml::from_str(&text).unwrap();
    file.samples = 96;
    file.pass.clear();
    file.requirement = Some(SPEC.into());
    file.set
        .insert("simulation.output_every".into(), toml::Value::Integer(1));
    let study = Study::resolve(file, &root().join("studies"), "mc.toml").unwrap();
    let samples = run_range(&study, 0..96, &Cancel::never());
    let k = study.metric_names.iter().position(|m| m == "rho").unwrap();
    for s in &samples {
        assert_eq!(s.passed, s.metrics[k] >= 0.0, "sample {}", s.index);
    }
    let summary = summarize(&study, &samples);
    let worst = summary.worst.unwrap();
    let lowest = samples
        .iter()
        .map(|s| s.metrics[k])
        .fold(f64::INFINITY, f64::min);
    assert_eq!(worst.rho, lowest);
    assert!(worst.rho < 0.0);
    assert_eq!(worst.values.len(), study.vary.len());
}

#[test]
fn falsification_is_deterministic_and_its_counterexample_reproduces() {
    let f = resolve(falsify_file(FalsifyMethod::Cmaes, 200, 3)).unwrap();
    let a = f.run(&|_, _, _| {}, &Cancel::never());
    let b = f.run(&|_, _, _| {}, &Cancel::never());
    assert_eq!(a.history, b.history);
    let n = a
        .falsified_after
        .expect("the paper preset is falsified in 200 evaluations");
    assert_eq!(
        a.history.len(),
        n,
        "the search stops at the first counterexample"
    );
    let best = a.best.unwrap();
    assert!(best.rho < 0.0);
    // the counterexample, run on its own on the scalar engine with its trace kept: the ρ the
    // search found on the batched kernel, to the kernel's agreement with the scalar engine
    // (its exp/sin/tanh: 1e-9 rad, tests/batch.rs), and bit for bit from the trace offline
    let sc = f.counterexample(&best).unwrap();
    let again = Scenario::from_toml(&sc.to_toml(), "counterexample.toml").unwrap();
    let (r, rho) = f.requirement.run(&again, true, &Cancel::never()).unwrap();
    assert!((rho - best.rho).abs() <= 1e-9, "{rho} vs {}", best.rho);
    let cols = columns(&r);
    let n = cols[0].1.len();
    let off = rsmc_sim::stl::robustness(f.requirement.formula(), &cols, n, 1e-3).unwrap()[0];
    assert_eq!(off.to_bits(), rho.to_bits());
}

#[test]
fn random_search_spends_its_budget_and_counts_draws_in_order() {
    let mut file = falsify_file(FalsifyMethod::Random, 70, 5);
    file.stop_at_falsified = false;
    let f = resolve(file).unwrap();
    let o = f.run(&|_, _, _| {}, &Cancel::never());
    assert_eq!(o.history.len(), 70);
    assert!(o.history.iter().enumerate().all(|(i, e)| e.number == i + 1));
    let first = o.history.iter().find(|e| e.rho < 0.0).map(|e| e.number);
    assert_eq!(o.falsified_after, first);
    // every draw inside the box
    for e in &o.history {
        for (p, x) in f.file.search.iter().zip(&e.x) {
            assert!(*x >= p.low && *x <= p.high, "{} = {x}", p.path);
        }
    }
    // stopped at the first counterexample, the same draws up to it
    let g = resolve(falsify_file(FalsifyMethod::Random, 70, 5)).unwrap();
    let p = g.run(&|_, _, _| {}, &Cancel::never());
    assert_eq!(p.falsified_after, first);
    assert_eq!(p.history[..], o.history[..first.unwrap()]);
}

#[test]
fn a_cancelled_falsification_keeps_what_finished() {
    let f = resolve(falsify_file(FalsifyMethod::Random, 1000, 1)).unwrap();
    let cancel = Cancel::new();
    cancel.cancel();
    let o = f.run(&|_, _, _| {}, &cancel);
    assert!(o.interrupted);
    assert!(o.history.is_empty() && o.best.is_none());
}

#[test]
fn falsification_files_name_what_is_wrong() {
    let bad = |edit: &dyn Fn(&mut FalsifyFile)| {
        let mut f = falsify_file(FalsifyMethod::Cmaes, 200, 1);
        edit(&mut f);
        resolve(f).unwrap_err()
    };
    let e = bad(&|f| f.budget = 0);
    assert!(
        e.contains("budget") && e.contains("must be in 1..=10000000"),
        "{e}"
    );
    let e = bad(&|f| f.requirement = "always(abs(err) <= 1)".into());
    assert!(
        e.contains("requirement") && e.contains("unknown signal `err`"),
        "{e}"
    );
    let e = bad(&|f| f.requirement = "always[0,1](abs(e) <= )".into());
    assert!(e.contains("requirement") && e.contains("column"), "{e}");
    let e = bad(&|f| f.requirement = "always[0,0.0005](e <= 1)".into());
    assert!(e.contains("not a whole number of sampling periods"), "{e}");
    let e = bad(&|f| f.search.clear());
    assert!(e.contains("search") && e.contains("empty"), "{e}");
    let e = bad(&|f| {
        f.search.push(TuneParam {
            path: "plant.mass".into(),
            low: 1.0,
            high: 2.0,
            scale: Default::default(),
        })
    });
    assert!(
        e.contains("search[5].path") && e.contains("unknown parameter path"),
        "{e}"
    );
    let e = bad(&|f| f.search[0].high = 0.5);
    assert!(
        e.contains("search[0]") && e.contains("need finite low < high"),
        "{e}"
    );
    let e = bad(&|f| f.search[1].low = -1.0);
    assert!(e.contains("search[1]") && e.contains("plant.J"), "{e}");
}
