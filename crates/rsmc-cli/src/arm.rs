//! `rsmc run ARM.toml`: an arm scenario (docs/arms.md §8) — the loop of rsmc-sim's
//! `sim::arm`, written as trace.csv (every control sample: q, q_d, τ, ĝ per joint),
//! metrics.json (per joint and combined), scenario.toml (resolved: reruns it) and arm.png/svg.

use std::fmt::Write as _;
use std::path::Path;

use rsmc_sim::io::output::{write_atomic, ResultDir};
use rsmc_sim::scenario::arm::ArmScenario;
use rsmc_sim::sim::arm::ArmRun;
use rsmc_sim::Error;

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
        let (p, v) = crate::commands::split_set(s, "joints[2].controller.lambda=10")?;
        sc.set(p, &value_of(v)).map_err(|mut e| {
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

fn status(run: &ArmRun) -> &'static str {
    if run.interrupted {
        "interrupted"
    } else if run.diverged {
        "diverged"
    } else {
        "completed"
    }
}

/// trace.csv, metrics.json, scenario.toml and (unless stopped) arm.png/svg into `dir`.
fn write_run(sc: &ArmScenario, run: &ArmRun, dir: &Path, plots: bool) -> Result<(), Error> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    write_atomic(&dir.join("trace.csv"), trace_csv(sc, run).as_bytes())?;
    write_atomic(&dir.join("metrics.json"), metrics_json(sc, run)?.as_bytes())?;
    write_atomic(&dir.join("scenario.toml"), sc.to_toml().as_bytes())?;
    if plots && !crate::interrupt::stopped() {
        figures(sc, run, dir)?;
    }
    Ok(())
}

/// `rsmc compare A.toml B.toml …` on arm scenarios: every file parsed first, each run into
/// `runs/NN-NAME/` (stopping between runs on Ctrl-C), then `metrics.csv` / `metrics.md` (one row
/// per scenario: the worst joint's max |e| and tail, Σ IAE, max |τ|, Σ TV(τ)) and
/// `compare.png`/`svg` (the worst joint's |e| and ‖τ‖∞ over time, per scenario).
pub fn compare(
    paths: &[std::path::PathBuf],
    out: &Path,
    force: bool,
) -> Result<Vec<ArmOutcome>, Error> {
    let scenarios = paths
        .iter()
        .map(|p| ArmScenario::from_file(p))
        .collect::<Result<Vec<_>, _>>()?;
    let mut dir = ResultDir::create(out, force, "compare")?;
    let mut outcomes = Vec::new();
    let mut rows = Vec::new();
    let mut err = Vec::new();
    let mut tau = Vec::new();
    let mut stopped = false;
    for (i, sc) in scenarios.iter().enumerate() {
        if crate::interrupt::stopped() {
            stopped = true;
            break;
        }
        let run = rsmc_sim::run::run_arm(sc, crate::interrupt::token())?;
        let sub = dir
            .root()
            .join("runs")
            .join(format!("{:02}-{}", i + 1, sc.name));
        write_run(sc, &run, &sub, false)?;
        dir.record(&sc.name, status(&run))?;
        let m = &run.metrics;
        let worst =
            |f: fn(&rsmc_sim::sim::arm::JointMetrics) -> f64| m.iter().map(f).fold(0.0, f64::max);
        let sum = |f: fn(&rsmc_sim::sim::arm::JointMetrics) -> f64| m.iter().map(f).sum::<f64>();
        rows.push(vec![
            sc.name.clone(),
            sc.controller.name().to_string(),
            status(&run).to_string(),
            format!("{:.4e}", worst(|j| j.max_e)),
            format!("{:.4e}", worst(|j| j.max_e_tail)),
            format!("{:.4e}", sum(|j| j.iae)),
            format!("{:.3}", worst(|j| j.max_u)),
            format!("{:.1}", sum(|j| j.tv_u)),
        ]);
        let c = i % (REF + 1);
        let e: Vec<f64> = run
            .q
            .iter()
            .zip(&run.q_d)
            .map(|(q, d)| {
                q.iter()
                    .zip(d)
                    .map(|(a, b)| (b - a).abs())
                    .fold(0.0, f64::max)
            })
            .collect();
        let u: Vec<f64> = run
            .u
            .iter()
            .map(|u| u.iter().map(|x| x.abs()).fold(0.0, f64::max))
            .collect();
        err.push(Series::new(&sc.name, &run.t, &e, c, Style::Solid));
        tau.push(Series::new(&sc.name, &run.t, &u, c, Style::Solid));
        let interrupted = run.interrupted;
        outcomes.push(ArmOutcome {
            name: sc.name.clone(),
            diverged: run.diverged,
            interrupted,
        });
        if interrupted {
            stopped = true;
            break;
        }
    }
    let header = [
        "scenario",
        "controller",
        "status",
        "max|e| (rad)",
        "max|e| tail (rad)",
        "sum IAE (rad s)",
        "max|tau| (N m)",
        "sum TV(tau) (N m/s)",
    ];
    let csv = rsmc_sim::io::report::csv_text(&header, &rows);
    write_atomic(&dir.root().join("metrics.csv"), csv.as_bytes())?;
    let table = rsmc_sim::io::report::Table {
        header: header.iter().map(|s| s.to_string()).collect(),
        rows,
    };
    let mut md = String::from("# Arm scenarios compared\n\nWorst joint (max |e|, tail) and sums over the joints (IAE, TV(τ)).\n\n");
    md += &format!(
        "| {} |\n|{}\n",
        table.header.join(" | "),
        "---|".repeat(table.header.len())
    );
    for r in &table.rows {
        md += &format!("| {} |\n", r.join(" | "));
    }
    write_atomic(&dir.root().join("metrics.md"), md.as_bytes())?;
    crate::say_raw!("{}", crate::render::plain_table(&table));
    if !stopped && !crate::interrupt::stopped() {
        let panels = [
            Panel {
                title: "Worst joint's tracking error".into(),
                y_label: "max_i |e_i| (rad)".into(),
                series: err,
            },
            Panel {
                title: "Largest joint torque".into(),
                y_label: "max_i |τ_i| (N·m)".into(),
                series: tau,
            },
        ];
        figure(
            &dir.root().join("compare"),
            "Arm scenarios compared",
            Axis::Time,
            &panels,
        )?;
    }
    dir.finish(stopped || crate::interrupt::stopped())?;
    Ok(outcomes)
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
