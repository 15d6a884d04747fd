//! Monte Carlo studies, sweeps and tuning on arm scenarios (docs/arms.md §9): each sample,
//! point and candidate is the arm scenario with its values set, its metrics are those of a
//! direct run of that scenario to the bit, results read back and repeat, and bad study files
//! are refused naming the field, the value and what the arm allows.

use std::path::{Path, PathBuf};

use rsmc_sim::scenario::arm::ArmScenario;
use rsmc_sim::studies::montecarlo::{self as mc, StudyFile};
use rsmc_sim::studies::subject::{Subject, SubjectRun};
use rsmc_sim::studies::sweep::{Sweep, SweepFile};
use rsmc_sim::studies::tune::{TuneFile, Tuning};
use rsmc_sim::{Cancel, RunStatus};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The planar arm's quintic scenario, shortened (1.2 s, 2 substeps) so that a study of a few
/// dozen runs takes well under a second.
const SHORT: &str = r#"
[set]
duration = 1.2
"simulation.substeps" = 2
"simulation.metrics_tail" = 0.5
"reference.t0" = 0.1
"reference.duration" = 0.8
"disturbance.t" = 0.6
"#;

fn study(extra: &str) -> Result<mc::Study, rsmc_sim::Error> {
    study_set(extra, "")
}

/// A study with tables `extra` and the line `set` added to the `[set]` table.
fn study_set(extra: &str, set: &str) -> Result<mc::Study, rsmc_sim::Error> {
    let text = format!(
        r#"name = "amc"
scenario = "scenarios/arms/planar-quintic.toml"
samples = 6
seed = 11
{SHORT}{set}
{extra}"#
    );
    let f: StudyFile = rsmc_sim::studies::parse_toml(&text, "amc.toml")?;
    mc::Study::resolve(f, &root(), "amc.toml")
}

const VARY: &str = r#"
[vary."plant.payload.mass"]
dist = "uniform"
low = 0.0
high = 4.0
[vary."disturbance.torque[1]"]
dist = "uniform"
low = -2.0
high = 2.0
[pass]
max_e_tail = { max = 5e-3 }
"joints[0].max_u" = { max = 150.0 }
"#;

/// A direct run of an arm subject, metrics only.
fn direct(s: &Subject) -> SubjectRun {
    let Subject::Arm(a) = s else {
        panic!("not an arm: {s:?}")
    };
    let r = rsmc_sim::run::run_arm(a, &Cancel::never()).unwrap();
    SubjectRun::Arm(Box::new(r))
}

#[test]
fn an_arm_monte_carlo_sample_is_its_scenario_run_directly() {
    let st = study(VARY).unwrap();
    assert!(matches!(st.base, Subject::Arm(_)));
    // the combined metrics, then each joint's
    assert_eq!(st.metric_names[..3], ["iae_sum", "max_e", "max_e_tail"]);
    assert!(st.metric_names.contains(&"joints[1].tv_u".to_string()));
    assert_eq!(st.metric_names.len(), 6 + 2 * 6);
    let samples = mc::run_range(&st, 0..6, &Cancel::never());
    assert_eq!(samples.len(), 6);
    for s in &samples {
        assert_eq!(s.status, RunStatus::Completed, "{s:?}");
        let (sc, values, _) = st.sample(s.index);
        let sc = sc.unwrap();
        let Subject::Arm(a) = &sc else { panic!() };
        // the drawn values are set: vary's paths in order (disturbance.torque[1], the mass)
        assert_eq!(values, s.values);
        assert_eq!(a.disturbance[1], values[0]);
        assert_eq!(a.payload.m, values[1]);
        assert_eq!(a.disturbance[0], 0.0);
        // and the recorded metrics are a direct (recorded) run's, to the bit
        let r = direct(&sc);
        for (k, m) in st.metric_names.iter().enumerate() {
            assert_eq!(
                r.metric(m).unwrap().to_bits(),
                s.metrics[k].to_bits(),
                "{m}"
            );
        }
        assert_eq!(s.passed, st.passes(&r));
    }
    // the draws differ between samples
    assert!(samples.windows(2).all(|w| w[0].values != w[1].values));
    // samples.csv reads back to the same samples; a second run gives the same bits
    let text = mc::samples_csv(&st, &samples);
    assert_eq!(
        mc::read_samples_csv(&st, &text, "samples.csv").unwrap(),
        samples
    );
    assert_eq!(mc::run_range(&st, 0..6, &Cancel::never()), samples);
    // the summary reads the arm's metrics
    let sum = mc::summarize(&st, &samples);
    assert_eq!(sum.metrics.len(), st.metric_names.len());
    assert_eq!(sum.spec, ["joints[0].max_u <= 150", "max_e_tail <= 0.005"]);
}

#[test]
fn combined_arm_metrics_fold_the_joints() {
    let st = study(VARY).unwrap();
    let (sc, _, _) = st.sample(0);
    let SubjectRun::Arm(r) = direct(&sc.unwrap()) else {
        panic!()
    };
    let j = |i: usize, m: &str| r.metric(&format!("joints[{i}].{m}")).unwrap();
    assert_eq!(r.metric("iae_sum").unwrap(), j(0, "iae") + j(1, "iae"));
    assert_eq!(r.metric("max_u").unwrap(), j(0, "max_u").max(j(1, "max_u")));
    assert_eq!(
        r.metric("max_e_tail").unwrap(),
        j(0, "max_e_tail").max(j(1, "max_e_tail"))
    );
    let rms = ((j(0, "rms_e").powi(2) + j(1, "rms_e").powi(2)) / 2.0).sqrt();
    assert_eq!(r.metric("rms_e").unwrap(), rms);
    assert_eq!(r.metric("joints[2].iae"), None);
    assert_eq!(r.metric("joints[0].bogus"), None);
}

#[test]
fn bad_arm_studies_name_the_field_and_the_range() {
    let err = |extra: &str| study(extra).unwrap_err().to_string();
    // a support the arm's setter refuses
    let e = err("[vary.\"plant.payload.mass\"]\ndist = \"uniform\"\nlow = -1.0\nhigh = 1.0\n");
    assert!(
        e.contains("vary.plant.payload.mass") && e.contains("draws -1"),
        "{e}"
    );
    assert!(e.contains(">= 0 kg"), "{e}");
    // an entry past the arm's joints
    let e = err("[vary.\"disturbance.torque[2]\"]\ndist = \"uniform\"\nlow = 0.0\nhigh = 1.0\n");
    assert!(
        e.contains("disturbance.torque[2]") && e.contains("0..2"),
        "{e}"
    );
    // a gain of another law
    let e = err("[vary.\"joints[0].controller.kp\"]\ndist = \"uniform\"\nlow = 1.0\nhigh = 2.0\n");
    assert!(e.contains("\"kp\" is not a per-joint gain"), "{e}");
    // a single link's metric on an arm
    let e = err("[pass]\novershoot_pct = { max = 2.0 }\n");
    assert!(
        e.contains("pass.overshoot_pct") && e.contains("iae_sum"),
        "{e}"
    );
    // a set the arm refuses names the set's path
    let e = study_set("", "\"plant.payload.t\" = -1.0")
        .unwrap_err()
        .to_string();
    assert!(e.contains("set.plant.payload.t"), "{e}");
}

fn sweep(extra: &str) -> Result<Sweep, rsmc_sim::Error> {
    sweep_top("", extra)
}

fn sweep_top(top: &str, extra: &str) -> Result<Sweep, rsmc_sim::Error> {
    let text = format!(
        r#"name = "asw"
scenario = "scenarios/arms/planar-quintic.toml"
{top}
{SHORT}
{extra}"#
    );
    let f: SweepFile = rsmc_sim::studies::parse_toml(&text, "asw.toml")?;
    Sweep::resolve(f, &root(), "asw.toml")
}

#[test]
fn an_arm_sweep_point_is_its_scenario_run_directly() {
    let sw = sweep(
        r#"
[[axis]]
path = "joints[1].controller.m0"
values = [3.0, 50.0]
[[axis]]
path = "plant.payload.mass"
values = [0.0, 2.0, 4.0]
"#,
    )
    .unwrap();
    // the arm's default metrics
    assert_eq!(sw.metrics, ["iae_sum", "max_e_tail", "max_u", "tv_u_sum"]);
    assert_eq!(sw.len(), 6);
    let points = sw.run_range(0..6, &Cancel::never());
    for (i, p) in points.iter().enumerate() {
        assert_eq!(p.status, RunStatus::Completed);
        let sc = sw.scenario(i).unwrap();
        let Subject::Arm(a) = &sc else { panic!() };
        assert_eq!(a.joint_gains[1]["m0"], [3.0, 50.0][p.at[0]]);
        assert_eq!(a.payload.m, [0.0, 2.0, 4.0][p.at[1]]);
        let r = direct(&sc);
        for (k, m) in sw.metrics.iter().enumerate() {
            assert_eq!(
                r.metric(m).unwrap().to_bits(),
                p.metrics[k].to_bits(),
                "{m}"
            );
        }
    }
    // points.csv reads back
    let text = sw.points_csv(&points);
    assert_eq!(sw.read_points_csv(&text, "points.csv").unwrap(), points);
}

#[test]
fn bad_arm_sweeps_name_the_field() {
    let err = |extra: &str| sweep(extra).unwrap_err().to_string();
    let e = err("[[axis]]\npath = \"plant.payload.mass\"\nvalues = [1.0, -2.0]\n");
    assert!(
        e.contains("axis[0].values[1]") && e.contains(">= 0 kg"),
        "{e}"
    );
    let e = sweep_top(
        "metrics = [\"iae\"]",
        "[[axis]]\npath = \"plant.payload.mass\"\nvalues = [1.0]\n",
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("metrics[0]") && e.contains("iae_sum"), "{e}");
    // a case of the other kind shares no metrics
    let e = err(
        "[[case]]\nname = \"link\"\nscenario = \"scenarios/paper-step.toml\"\n\
         [[axis]]\npath = \"plant.payload.mass\"\nvalues = [1.0]\n",
    );
    assert!(e.contains("case[0].scenario") && e.contains("kind"), "{e}");
}

fn tuning(extra: &str) -> Result<Tuning, rsmc_sim::Error> {
    let text = format!(
        r#"name = "atu"
scenario = "scenarios/arms/planar-quintic.toml"
method = "cmaes"
population = 4
generations = 2
seed = 3
{SHORT}
[[param]]
path = "joints[1].controller.m0"
low = 2.0
high = 200.0
scale = "log"
[[param]]
path = "joints[0].controller.lambda"
low = 2.0
high = 50.0
[objective]
iae_sum = 1.0
[constraints]
max_e_tail = {{ max = 5e-3 }}
{extra}"#
    );
    let f: TuneFile = rsmc_sim::studies::parse_toml(&text, "atu.toml")?;
    Tuning::resolve(f, &root(), "atu.toml")
}

const ROBUST: &str = r#"
[robust]
samples = 3
seed = 5
[robust.vary."plant.payload.mass"]
dist = "uniform"
low = 0.0
high = 4.0
"#;

#[test]
fn an_arm_tuning_scores_candidates_on_every_plant_and_writes_a_runnable_best() {
    let t = tuning(ROBUST).unwrap();
    assert_eq!(t.plants.len(), 3);
    // the start is the preset's effective gains: m0 = 5 (robust), λ = 8 (the paper's)
    assert_eq!(t.initial_x(), [5.0, 8.0]);
    let x = vec![40.0, 12.0];
    let e = t
        .evaluate(std::slice::from_ref(&x), 0, &Cancel::never())
        .remove(0);
    let mean = t
        .plants
        .iter()
        .map(|p| t.run_cost(&direct(&t.with_x(p, &x).unwrap())))
        .sum::<f64>()
        / 3.0;
    assert_eq!(e.cost.to_bits(), mean.to_bits());
    // a short run: the best's scenario file loads as an arm and reruns to the same cost
    let o = rsmc_sim::studies::tune::run(&t, &|_, _, _| {}, &Cancel::never());
    assert!(o.best.cost <= o.initial.cost);
    let best = rsmc_sim::studies::tune::best_scenario(&t, &o).unwrap();
    let text = best.to_toml();
    let back = ArmScenario::from_toml(&text, "best.toml", &root()).unwrap();
    assert_eq!(back.joint_gains[1]["m0"], o.best.x[0]);
    assert_eq!(back.joint_gains[0]["lambda"], o.best.x[1]);
    assert!(back.name.ends_with("-best"));
}

#[test]
fn bad_arm_tunings_name_the_field() {
    let e = tuning("[[param]]\npath = \"plant.payload.mass\"\nlow = -1.0\nhigh = 1.0\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("param[2]") && e.contains(">= 0 kg"), "{e}");
    // a single link's path on an arm
    let e = tuning("[[param]]\npath = \"controller.lambda\"\nlow = 1.0\nhigh = 2.0\n")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("param[2]") && e.contains("unknown parameter path of an arm"),
        "{e}"
    );
}

#[test]
fn vector_entries_are_paths_of_their_own() {
    let mut a = ArmScenario::from_file(&root().join("scenarios/arms/planar-quintic.toml")).unwrap();
    a.set("disturbance.torque[1]", &toml::Value::Float(-2.0))
        .unwrap();
    assert_eq!(a.disturbance, [0.0, -2.0]);
    a.set("reference.q1[0]", &toml::Value::Float(0.7)).unwrap();
    assert_eq!(a.get_float("reference.q1[0]"), Some(0.7));
    let e = a
        .set("reference.amplitude[0]", &toml::Value::Float(0.1))
        .unwrap_err()
        .to_string();
    assert!(e.contains("reference.kind = \"sine\""), "{e}");
    let e = a
        .set("plant.payload.inertia[1]", &toml::Value::Float(-1.0))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("plant.payload.inertia[1]") && e.contains(">= 0"),
        "{e}"
    );
    let e = a
        .set("arm.q0[7]", &toml::Value::Float(0.0))
        .unwrap_err()
        .to_string();
    assert!(e.contains("arm.q0[7]") && e.contains("0..2"), "{e}");
    // nothing changed by the refusals
    assert_eq!(a.disturbance, [0.0, -2.0]);
    // a gain's effective value, from the preset where the file sets none
    assert_eq!(a.get_float("joints[0].controller.lambda"), Some(8.0));
}
