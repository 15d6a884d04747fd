//! `rsmc run ARM.toml`: an arm scenario (docs/arms.md §8) — the loop of rsmc-sim's
//! `sim::arm`, written as trace.csv (every control sample: q, q_d, τ, ĝ per joint),
//! metrics.json (per joint and combined), scenario.toml (resolved: reruns it) and arm.png/svg.

use std::fmt::Write as _;
use std::path::Path;

use rsmc_sim::io::output::{write_atomic, ResultDir};
use rsmc_sim::scenario::arm::ArmScenario;
use rsmc_sim::sim::arm::ArmRun;
use rsmc_sim::{Error, ScenarioError};

use crate::plot::{figure, Axis, Panel, Series, Style, REF};

/// What an arm run finished with.
pub struct ArmOutcome {
    /// The scenario's name.
    pub name: String,
    /// The run diverged.
    pub diverged: bool,
    /// Stopped on Ctrl-C.
    pub interrupted: bool,
}

/// A `--set PATH=VALUE` value as TOML: a number, a list, a boolean or text.
fn value_of(text: &str) -> toml::Value {
    toml::from_str::<toml::Table>(&format!("v = {text}"))
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(text.trim().to_string()))
}

/// Runs the arm scenario at `path` with `sets` into `out`.
pub fn run(
    path: &Path,
    sets: &[String],
    out: &Path,
    force: bool,
    plots: bool,
) -> Result<ArmOutcome, Error> {
    let mut sc = ArmScenario::from_file(path)?;
    for s in sets {
        let Some((p, v)) = s.split_once('=') else {
            return Err(ScenarioError {
                file: format!("--set {s}"),
                line: None,
                field: String::new(),
                message: "expected PATH=VALUE, e.g. --set joints[2].controller.lambda=10".into(),
            }
            .into());
        };
        sc.set(p.trim(), &value_of(v)).map_err(|mut e| {
            e.file = format!("{} (--set)", path.display());
            Error::from(e)
        })?;
    }
    sc.check()?;
    let mut dir = ResultDir::create(out, force, "run")?;
    // an interrupted run keeps what it did: its trace and metrics up to the stop are written
    let run = rsmc_sim::run::run_arm(&sc, crate::interrupt::token())?;
    let interrupted = run.interrupted;
    let root = dir.root().to_path_buf();
    write_atomic(&root.join("trace.csv"), trace_csv(&sc, &run).as_bytes())?;
    write_atomic(
        &root.join("metrics.json"),
        metrics_json(&sc, &run)?.as_bytes(),
    )?;
    write_atomic(&root.join("scenario.toml"), sc.to_toml().as_bytes())?;
    if plots && !crate::interrupt::stopped() {
        figures(&sc, &run, &root)?;
    }
    crate::say_raw!("{}", table(&sc, &run));
    let status = if run.diverged {
        "diverged"
    } else {
        "completed"
    };
    dir.record(&sc.name, status)?;
    dir.finish(crate::interrupt::stopped() || interrupted)?;
    Ok(ArmOutcome {
        name: sc.name.clone(),
        diverged: run.diverged,
        interrupted,
    })
}

fn names(sc: &ArmScenario) -> Vec<String> {
    sc.urdf.joints.iter().map(|j| j.name.clone()).collect()
}

fn trace_csv(sc: &ArmScenario, r: &ArmRun) -> String {
    let n = sc.n();
    let mut s = String::from("t");
    for what in ["q", "q_d", "u", "g_hat"] {
        for j in names(sc) {
            let _ = write!(s, ",{what}_{j}");
        }
    }
    s.push('\n');
    for k in 0..r.t.len() {
        let _ = write!(s, "{:.10e}", r.t[k]);
        for row in [&r.q[k], &r.q_d[k], &r.u[k], &r.g_hat[k]] {
            for x in row.iter().take(n) {
                let _ = write!(s, ",{x:.10e}");
            }
        }
        s.push('\n');
    }
    s
}

fn metrics_json(sc: &ArmScenario, r: &ArmRun) -> Result<String, Error> {
    let joints: Vec<serde_json::Value> = names(sc)
        .iter()
        .zip(&r.metrics)
        .map(|(name, m)| {
            serde_json::json!({
                "joint": name, "iae": m.iae, "max_e": m.max_e, "max_e_tail": m.max_e_tail,
                "rms_e": m.rms_e, "max_u": m.max_u, "tv_u": m.tv_u,
            })
        })
        .collect();
    let fold = |f: fn(&rsmc_sim::sim::arm::JointMetrics) -> f64, sum: bool| {
        r.metrics
            .iter()
            .map(f)
            .fold(0.0, |a, b| if sum { a + b } else { a.max(b) })
    };
    let v = serde_json::json!({
        "scenario": sc.name,
        "status": if r.interrupted { "interrupted" } else if r.diverged { "diverged" } else { "completed" },
        "metrics_tail_s": sc.metrics_tail,
        "joints": joints,
        "combined": {
            "iae_sum": fold(|m| m.iae, true),
            "max_e": fold(|m| m.max_e, false),
            "max_e_tail": fold(|m| m.max_e_tail, false),
            "max_u": fold(|m| m.max_u, false),
            "tv_u_sum": fold(|m| m.tv_u, true),
        },
    });
    serde_json::to_string_pretty(&v).map_err(|e| Error::Internal {
        what: "arm metrics.json".into(),
        message: e.to_string(),
    })
}

fn table(sc: &ArmScenario, r: &ArmRun) -> String {
    let mut s = format!(
        "{} ({} joints, {}){}\n{:<22} {:>11} {:>13} {:>10} {:>10} {:>12}\n",
        sc.name,
        sc.n(),
        sc.urdf.name,
        if r.diverged { ": DIVERGED" } else { "" },
        "joint",
        "max|e| rad",
        "max|e| tail",
        "IAE rad·s",
        "max|u|",
        "TV(u) /s"
    );
    for (name, m) in names(sc).iter().zip(&r.metrics) {
        let _ = writeln!(
            s,
            "{name:<22} {:>11.4e} {:>13.4e} {:>10.4e} {:>10.3} {:>12.1}",
            m.max_e, m.max_e_tail, m.iae, m.max_u, m.tv_u
        );
    }
    s
}

fn figures(sc: &ArmScenario, r: &ArmRun, dir: &Path) -> Result<(), Error> {
    let n = sc.n();
    let names = names(sc);
    let col = |rows: &[Vec<f64>], j: usize| rows.iter().map(|x| x[j]).collect::<Vec<f64>>();
    let mut pos = Vec::new();
    let mut err = Vec::new();
    let mut tau = Vec::new();
    for (j, name) in names.iter().enumerate().take(n) {
        let (q, qd, u) = (col(&r.q, j), col(&r.q_d, j), col(&r.u, j));
        let e: Vec<f64> = qd.iter().zip(&q).map(|(a, b)| a - b).collect();
        let c = j % (REF + 1);
        pos.push(Series::new(
            &format!("q {}", names[j]),
            &r.t,
            &q,
            c,
            Style::Solid,
        ));
        pos.push(Series::new("", &r.t, &qd, c, Style::Dashed));
        err.push(Series::new(name, &r.t, &e, c, Style::Solid));
        tau.push(Series::new(name, &r.t, &u, c, Style::Solid));
    }
    let panels = [
        Panel {
            title: "Joint positions (dashed: references)".into(),
            y_label: "q (rad)".into(),
            series: pos,
        },
        Panel {
            title: "Tracking errors".into(),
            y_label: "e = q_d − q (rad)".into(),
            series: err,
        },
        Panel {
            title: "Joint torques".into(),
            y_label: "τ (N·m)".into(),
            series: tau,
        },
    ];
    figure(
        &dir.join("arm"),
        &format!("{} — {}", sc.name, sc.urdf.name),
        Axis::Time,
        &panels,
    )
    .map(|_| ())
}
