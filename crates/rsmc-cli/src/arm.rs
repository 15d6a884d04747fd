//! `rsmc run ARM.toml`: an arm scenario (docs/arms.md §8) — the loop of rsmc-sim's
//! `sim::arm`, written as trace.csv (every control sample: q, q_d, τ, ĝ per joint, streamed to
//! disk as the run goes; the figures from an envelope in bounded memory),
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
    let root = dir.root().to_path_buf();
    let run = write_run(&sc, &root, plots)?;
    let interrupted = run.interrupted;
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

/// Runs `sc` into `dir`: trace.csv (streamed), metrics.json, scenario.toml and (unless stopped)
/// arm.png/svg; the run (metrics and the figures' envelope) is returned.
fn write_run(sc: &ArmScenario, dir: &Path, plots: bool) -> Result<ArmRun, Error> {
    let run = run_streamed(sc, dir)?;
    write_atomic(
        &dir.join("metrics.json"),
        metrics_json(sc, &run)?.as_bytes(),
    )?;
    write_atomic(&dir.join("scenario.toml"), sc.to_toml().as_bytes())?;
    if plots && !crate::interrupt::stopped() {
        figures(sc, &run, dir)?;
    }
    Ok(run)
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
        let sub = dir
            .root()
            .join("runs")
            .join(format!("{:02}-{}", i + 1, sc.name));
        let run = write_run(sc, &sub, false)?;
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

/// Bins of the figures' envelope over the run: each keeps its first, lowest, highest and last
/// sample per signal, so memory stays under 1 000 × 4 × 32 samples whatever the duration
/// (measured: 21 MB resident for 30 s of the UR5, 28 MB for 360 s).
const FIGURE_BINS: usize = 1000;

/// Runs `sc`, streaming every control sample to `dir/trace.csv` as it is made (a temporary
/// renamed when the run ends, also on Ctrl-C: what it did is kept) and keeping only the
/// figures' envelope: memory that does not grow with the duration. The run returned holds the
/// metrics and the envelope's samples (real ones, in time order).
fn run_streamed(sc: &ArmScenario, dir: &Path) -> Result<ArmRun, Error> {
    use rsmc_sim::io::envelope::Envelope;
    use rsmc_sim::io::output::{finish_temporary, temporary_for};
    use rsmc_sim::sim::arm::ArmSample;
    use std::io::Write as _;
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let path = dir.join("trace.csv");
    let tmp = temporary_for(&path);
    let result = (|| {
        let file = std::fs::File::create(&tmp).map_err(|e| Error::io(&tmp, e))?;
        let mut w = std::io::BufWriter::with_capacity(1 << 16, file);
        let n = sc.n();
        let mut header = String::from("t");
        for what in ["q", "q_d", "u", "g_hat"] {
            for j in names(sc) {
                let _ = write!(header, ",{what}_{j}");
            }
        }
        writeln!(w, "{header}").map_err(|e| Error::io(&tmp, e))?;
        let mut envelope = Envelope::<ArmSample, { 4 * rsmc_core::arm::MAX_JOINTS }>::fixed(
            0.0,
            sc.duration,
            FIGURE_BINS,
        );
        let mut failed: Option<std::io::Error> = None;
        let mut line = String::new();
        let mut run = sc.to_loop().run_each(
            sc.metrics_tail,
            crate::interrupt::token(),
            &mut |s: &ArmSample| {
                line.clear();
                let _ = write!(line, "{:.10e}", s.t);
                for row in [&s.q, &s.q_d, &s.u, &s.g_hat] {
                    for x in row.iter().take(n) {
                        let _ = write!(line, ",{x:.10e}");
                    }
                }
                line.push('\n');
                if let Err(e) = w.write_all(line.as_bytes()) {
                    failed = Some(e);
                    return false;
                }
                envelope.push(*s);
                true
            },
        )?;
        if let Some(e) = failed {
            return Err(Error::io(&tmp, e));
        }
        w.flush().map_err(|e| Error::io(&tmp, e))?;
        drop(w);
        std::fs::rename(&tmp, &path).map_err(|e| Error::io(&path, e))?;
        for s in envelope.samples() {
            run.push(&s);
        }
        Ok(run)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    finish_temporary(&tmp);
    result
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
    let v = serde_json::json!({
        "scenario": sc.name,
        "status": if r.interrupted { "interrupted" } else if r.diverged { "diverged" } else { "completed" },
        "metrics_tail_s": sc.metrics_tail,
        "joints": joints,
        "combined": rsmc_sim::sim::arm::COMBINED_METRICS
            .iter()
            .map(|m| (m.to_string(), serde_json::json!(r.metric(m))))
            .collect::<serde_json::Map<_, _>>(),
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
