//! Sweeps and tuning in the library: the grid is the one the file names, the frozen network
//! really holds Ŵ, results are deterministic, the optimisers stay in their box and improve on
//! the start, and bad files are named by field.

use std::path::Path;

use rsmc_sim::studies::sweep::{Sweep, SweepFile};
use rsmc_sim::studies::tune::{self, Method, TuneFile, Tuning};

fn sweep(text: &str) -> Result<Sweep, rsmc_sim::Error> {
    let f: SweepFile = rsmc_sim::studies::parse_toml(text, "s.toml")?;
    Sweep::resolve(f, Path::new("."), "s.toml")
}

const SHORT: &str = r#"
[set]
duration = 1.0
"simulation.dt" = 1e-3
"simulation.metrics_tail" = 0.5
"#;

#[test]
fn a_two_axis_grid_has_every_point_once_in_order() {
    let s = sweep(&format!(
        r#"name = "g"
scenario = "builtin:paper-step"
metrics = ["iae", "overshoot_pct"]
[[case]]
name = "a"
[[case]]
name = "m2"
set = {{ "plant.m" = 2.0 }}
[[axis]]
path = "controller.lambda"
from = 10.0
to = 40.0
steps = 3
[[axis]]
path = "controller.eta"
values = [0.1, 1]
{SHORT}"#
    ))
    .unwrap();
    assert_eq!(s.len(), 12);
    let r = s.run_range(0..s.len(), &rsmc_sim::Cancel::never());
    assert_eq!(r.len(), 12);
    // case-major, the last axis fastest
    assert_eq!((r[0].case, r[0].at.clone()), (0, vec![0, 0]));
    assert_eq!((r[1].case, r[1].at.clone()), (0, vec![0, 1]));
    assert_eq!((r[6].case, r[6].at.clone()), (1, vec![0, 0]));
    assert!(
        r.iter().all(|p| p.status == rsmc_sim::RunStatus::Completed),
        "{r:?}"
    );
    // each point is the scenario with its values set: λ = 25 (the middle) on the m2 case
    let subject = s.scenario(6 + 2 + 1).unwrap();
    let sc = subject.link().unwrap();
    assert_eq!(
        sc.get("controller.lambda").unwrap(),
        rsmc_sim::Value::Float(25.0)
    );
    assert_eq!(
        sc.get("controller.eta").unwrap(),
        rsmc_sim::Value::Float(1.0)
    );
    assert_eq!(sc.get("plant.m").unwrap(), rsmc_sim::Value::Float(2.0));
    // and the batched point equals a scalar run of that scenario to 1e-9
    let scalar = rsmc_sim::run(sc);
    let iae = r[9].metrics[0];
    assert!(
        (iae - scalar.output.metrics.iae).abs() <= 1e-9 * iae.abs(),
        "{iae}"
    );
    // a second run gives the same bits
    assert_eq!(s.run_range(0..s.len(), &rsmc_sim::Cancel::never()), r);
}

#[test]
fn a_frozen_network_holds_its_weights() {
    let s = sweep(&format!(
        r#"name = "abl"
scenario = "builtin:paper-sine"
metrics = ["iae", "rms_f_error", "g_floor_fraction"]
[[axis]]
path = "controller.observer.adapt"
values = [true, false]
{SHORT}"#
    ))
    .unwrap();
    assert!(s.trace, "estimation metrics run with a trace");
    let adapting = rsmc_sim::run(s.scenario(0).unwrap().link().unwrap());
    let frozen = rsmc_sim::run(s.scenario(1).unwrap().link().unwrap());
    // Ŵ1(0) = 0, so a frozen f̂ is 0 at every sample; an adapting one is not
    assert!(frozen.output.trace.rows.iter().all(|r| r.f_hat == 0.0));
    assert!(adapting
        .output
        .trace
        .rows
        .iter()
        .any(|r| r.f_hat.abs() > 1e-3));
    // and ĝ = Ŵ2(0)ᵀh(x̂) stays the fixed function of x̂ the initial weights give
    let r = s.run_range(0..2, &rsmc_sim::Cancel::never());
    assert!(
        r.iter().all(|p| p.metrics.iter().all(|m| m.is_finite())),
        "{r:?}"
    );
}

#[test]
fn bad_sweeps_name_the_field() {
    let base = "name = \"b\"\nscenario = \"builtin:paper-step\"\n";
    for (body, want) in [
        ("", "missing field `axis`"),
        ("axis = []\n", "axis: 0 axes"),
        (
            "[[axis]]\npath = \"controller.lambda\"\nvalues = [1.0, -2.0]\n",
            "axis[0].values[1]: controller.lambda",
        ),
        (
            "[[axis]]\npath = \"controller.lamda\"\nvalues = [1.0]\n",
            "controller.lamda",
        ),
        (
            "metrics = [\"iea\"]\n[[axis]]\npath = \"controller.lambda\"\nvalues = [1.0]\n",
            "metrics[0]: unknown metric `iea`",
        ),
        (
            "[[axis]]\npath = \"controller.eta\"\nfrom = 0.0\nto = 1.0\nsteps = 3\nscale = \"log\"\n",
            "axis[0]: from = 0, to = 1: a log scale needs both > 0",
        ),
        (
            "[[axis]]\npath = \"controller.eta\"\nfrom = 0.1\nto = 1.0\nsteps = 1\n",
            "axis[0].steps: = 1: must be in 2..=1000",
        ),
    ] {
        let text = format!("{base}{body}");
        let e = sweep(&text).expect_err(body).to_string();
        assert!(e.contains(want), "{body}: {e}");
    }
}

fn tuning(method: Method, extra: &str) -> Tuning {
    tuning_with(method, "", extra)
}

/// A tuning with `top` among its top-level keys and `extra` tables at the end.
fn tuning_with(method: Method, top: &str, extra: &str) -> Tuning {
    let text = format!(
        r#"name = "t"
scenario = "builtin:paper-step"
method = "{}"
population = 8
generations = 6
seed = 3
{top}
[[param]]
path = "controller.lambda"
low = 2.0
high = 200.0
scale = "log"
[[param]]
path = "controller.mu"
low = 0.1
high = 50.0
[objective]
iae = 1.0
[constraints]
overshoot_pct = {{ max = 2.0 }}
{extra}
{SHORT}"#,
        method.name()
    );
    let f: TuneFile = rsmc_sim::studies::parse_toml(&text, "t.toml").unwrap();
    Tuning::resolve(f, Path::new("."), "t.toml").unwrap()
}

#[test]
fn every_method_improves_on_the_start_within_its_bounds_and_repeats_itself() {
    for m in [Method::Cmaes, Method::NelderMead, Method::ParticleSwarm] {
        let t = tuning(m, "");
        let a = tune::run(&t, &|_, _, _| {}, &rsmc_sim::Cancel::never());
        assert!(!a.interrupted);
        assert!(
            a.history.len() > 6,
            "{m:?}: {} evaluations",
            a.history.len()
        );
        assert!(
            a.best.cost < a.initial.cost,
            "{m:?}: {} vs {}",
            a.best.cost,
            a.initial.cost
        );
        for e in &a.history {
            assert!(
                (2.0..=200.0).contains(&e.x[0]) && (0.1..=50.0).contains(&e.x[1]),
                "{e:?}"
            );
        }
        // the cost is the objective: IAE (no violation at the best)
        assert!((a.best.cost - a.best.metrics[0]).abs() < 1e-12 || a.best.metrics[1] > 2.0);
        let b = tune::run(&t, &|_, _, _| {}, &rsmc_sim::Cancel::never());
        assert_eq!(a.history, b.history, "{m:?} is deterministic for a seed");
    }
}

#[test]
fn robust_scoring_sees_every_plant_and_the_held_out_set_is_other_plants() {
    let t = tuning(
        Method::Cmaes,
        r#"[robust]
samples = 16
seed = 4
[robust.vary."plant.m"]
dist = "uniform"
low = 0.8
high = 2.0
[holdout]
samples = 4
seed = 5
"#,
    );
    assert_eq!(t.plants.len(), 16);
    assert_eq!(t.holdout.len(), 4);
    let m = |s: &rsmc_sim::studies::subject::Subject| s.link().unwrap().plant.model.m;
    assert!(t.plants.iter().all(|p| (0.8..=2.0).contains(&m(p))));
    assert!(t
        .holdout
        .iter()
        .all(|h| t.plants.iter().all(|p| m(p) != m(h))));
    // a candidate's cost is the mean over the plants (batched: 16 plants is half a batch)
    let x = t.initial_x();
    let e = t
        .evaluate(std::slice::from_ref(&x), 0, &rsmc_sim::Cancel::never())
        .remove(0);
    let mean: f64 = t
        .plants
        .iter()
        .map(|p| {
            let sc = t.with_x(p, &x).unwrap();
            let r = rsmc_sim::run(sc.link().unwrap());
            t.run_cost(&rsmc_sim::studies::subject::SubjectRun::Link(
                Box::new(r),
                None,
            ))
        })
        .sum::<f64>()
        / 16.0;
    assert!(
        (e.cost - mean).abs() <= 1e-9 * mean.abs(),
        "{} vs {mean}",
        e.cost
    );
}

#[test]
fn bad_tunings_name_the_field() {
    let mk = |params: &str, extra: &str| {
        let text = format!(
            "name = \"t\"\nscenario = \"builtin:paper-step\"\n{params}\n[objective]\niae = 1.0\n{extra}"
        );
        let f: TuneFile = rsmc_sim::studies::parse_toml(&text, "t.toml").unwrap();
        Tuning::resolve(f, Path::new("."), "t.toml")
            .map(|_| ())
            .unwrap_err()
            .to_string()
    };
    let lam = "[[param]]\npath = \"controller.lambda\"\nlow = 1.0\nhigh = 10.0\n";
    for (params, extra, want) in [
        (
            "[[param]]\npath = \"controller.lambda\"\nlow = -1.0\nhigh = 10.0\n",
            "",
            "param[0]: [-1, 10] leaves the range of controller.lambda: must be > 0",
        ),
        (
            "[[param]]\npath = \"controller.rbf.nodes\"\nlow = 3.0\nhigh = 9.0\n",
            "",
            "param[0].path: is a integer parameter",
        ),
        (
            lam,
            "[constraints]\nsettle = { max = 1.0 }\n",
            "constraints.settle: unknown metric",
        ),
        (
            &format!("population = 1\n{lam}"),
            "",
            "population: = 1: must be in 2..=10000",
        ),
        (
            lam,
            "[robust]\nsamples = 4\nseed = 1\n[holdout]\nsamples = 4\nseed = 1\n",
            "holdout.seed: = 1: the same as robust.seed",
        ),
    ] {
        let e = mk(params, extra);
        assert!(e.contains(want), "{want}: {e}");
    }
}

#[test]
fn a_requirement_gives_every_sweep_point_and_tuning_candidate_its_rho() {
    use rsmc_sim::studies::requirement::Requirement;
    let spec = "always[0.5,1](abs(e) <= 0.02)";
    let req = Requirement::parse(spec).unwrap();
    // a sweep: rho beside the metrics, the batched kernel's within 1e-9 of the scalar engine's
    // (and exactly the scalar one where a trace metric sends the points to the scalar engine)
    for (metrics, exact) in [("[\"iae\"]", false), ("[\"iae\", \"rms_f_error\"]", true)] {
        let s = sweep(&format!(
            r#"name = "r"
scenario = "builtin:paper-step"
metrics = {metrics}
requirement = "{spec}"
[[axis]]
path = "controller.lambda"
values = [3.0, 10.0, 28.0]
{SHORT}
"simulation.output_every" = 1
"#
        ))
        .unwrap();
        let k = s.metrics.iter().position(|m| m == "rho").unwrap();
        let r = s.run_range(0..3, &rsmc_sim::Cancel::never());
        let mut signs = Vec::new();
        for (i, p) in r.iter().enumerate() {
            let sc = s.scenario(i).unwrap().link().unwrap().clone();
            let (_, want) = req.run(&sc, false, &rsmc_sim::Cancel::never()).unwrap();
            let got = p.metrics[k];
            if exact {
                assert_eq!(got.to_bits(), want.to_bits(), "point {i}");
            } else {
                assert!((got - want).abs() <= 1e-9, "point {i}: {got} vs {want}");
            }
            signs.push(got >= 0.0);
        }
        // a slow surface (λ = 3) is 41 mrad off after 0.5 s; λ = 10 and the paper's 28 are within 20
        assert_eq!(
            signs,
            [false, true, true],
            "{metrics}: {:?}",
            r.iter().map(|p| p.metrics[k]).collect::<Vec<_>>()
        );
    }
    // a tuning: rho is a metric, and a violated requirement costs penalty per 1e-3 of it
    let t = tuning_with(Method::Cmaes, &format!("requirement = \"{spec}\""), "");
    assert!(t.metrics.iter().any(|m| m == "rho"));
    let evals = t.evaluate(
        &[vec![3.0, 5.0], vec![28.0, 5.0]],
        0,
        &rsmc_sim::Cancel::never(),
    );
    let plain = tuning(Method::Cmaes, "");
    let base = plain.evaluate(
        &[vec![3.0, 5.0], vec![28.0, 5.0]],
        0,
        &rsmc_sim::Cancel::never(),
    );
    let k = t.metrics.iter().position(|m| m == "rho").unwrap();
    for (e, b) in evals.iter().zip(&base) {
        let rho = e.metrics[k];
        let extra = if rho < 0.0 {
            100.0 * (-rho / 1e-3)
        } else {
            0.0
        };
        assert!(
            (e.cost - (b.cost + extra)).abs() <= 1e-9 * e.cost.abs().max(1.0),
            "{} vs {} + {extra}",
            e.cost,
            b.cost
        );
    }
    assert!(evals[0].metrics[k] < 0.0 && evals[1].metrics[k] >= 0.0);
    // a bad requirement is named by field
    let f: SweepFile = rsmc_sim::studies::parse_toml(
        &format!(
            "name = \"r\"\nscenario = \"builtin:paper-step\"\nrequirement = \"always(abs(err) <= 1)\"\n[[axis]]\npath = \"controller.lambda\"\nvalues = [3.0]\n{SHORT}"
        ),
        "s.toml",
    )
    .unwrap();
    let e = Sweep::resolve(f, Path::new("."), "s.toml")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("requirement") && e.contains("unknown signal `err`"),
        "{e}"
    );
}

/// A `set` table applies whatever the order of its keys: switching a kind and setting the new
/// kind's parameters (`controller.p` and `controller.mu` sort before `controller.reaching`),
/// switching the controller's kind after a number of the old one would have been undone
/// (`controller.eta` sorts before `controller.kind`), a shorter duration with its shorter tail;
/// a key that cannot apply in any order is named.
#[test]
fn a_set_table_applies_whatever_the_order_of_its_keys() {
    use rsmc_sim::Value;
    let s = sweep(
        r#"name = "order"
scenario = "builtin:paper-step"
metrics = ["iae"]
[set]
duration = 0.5
"simulation.metrics_tail" = 0.2
"controller.eta" = 3.5
"controller.kind" = "smc"
[[case]]
name = "power"
set = { "controller.p" = 0.4, "controller.mu" = 3.0, "controller.reaching" = "power" }
[[axis]]
path = "controller.lambda"
values = [20.0]
"#,
    )
    .unwrap();
    let subject = s.scenario(0).unwrap();
    let sc = subject.link().unwrap();
    assert_eq!(
        sc.get("controller.kind").unwrap(),
        Value::Choice("smc".into())
    );
    assert_eq!(sc.get("controller.eta").unwrap(), Value::Float(3.5));
    assert_eq!(
        sc.get("controller.reaching").unwrap(),
        Value::Choice("power".into())
    );
    assert_eq!(sc.get("controller.p").unwrap(), Value::Float(0.4));
    assert_eq!(sc.get("controller.mu").unwrap(), Value::Float(3.0));
    assert_eq!(sc.get("duration").unwrap(), Value::Float(0.5));
    let err = sweep(
        r#"name = "order"
scenario = "builtin:paper-step"
metrics = ["iae"]
[set]
"controller.p" = 0.4
"controller.reaching" = "exponential"
[[axis]]
path = "controller.lambda"
values = [20.0]
"#,
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("set.controller.p") && err.contains("does not apply with"),
        "{err}"
    );
}
