//! `rsmc run`, `rsmc compare` and `rsmc params`.

use std::path::{Path, PathBuf};

use rsmc_sim::io::output::{write_atomic, ResultDir};
use rsmc_sim::io::report::{metrics_csv, metrics_table};
use rsmc_sim::{Error, RunResult, Scenario};

use crate::figures::{compare_figure, run_figures};
use crate::streamed::{stream_run, write_summary, Progress};
use rsmc_sim::scenario::kinds::TraceFormatKind;

/// Writes an in-memory run's trace (the files its `simulation.trace_format` names),
/// `metrics.json`, `scenario.toml` (resolved) and figures into `dir`; returns the figure stems.
/// After an interrupt the figures are skipped: the data comes first, and the command has a
/// second to stop.
pub fn write_run(r: &RunResult, dir: &Path, plots: bool) -> Result<Vec<String>, Error> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let format = r.scenario.simulation.trace_format;
    if format.csv() {
        write_atomic(&dir.join("trace.csv"), r.output.trace.to_csv().as_bytes())?;
    }
    if format.npy() {
        write_atomic(&dir.join("trace.npy"), &r.output.trace.to_npy())?;
    }
    write_summary(r, dir)?;
    if plots && !crate::interrupt::stopped() {
        run_figures(r, dir)
    } else {
        Ok(vec![])
    }
}

/// What a command finished with.
pub struct Outcome {
    /// The runs, in order (failed and interrupted ones included).
    pub runs: Vec<RunResult>,
    /// Arm runs (`rsmc run ARM.toml`), which print their own per-joint table.
    pub arms: Vec<crate::arm::ArmOutcome>,
    /// The command stopped on Ctrl-C before finishing.
    pub interrupted: bool,
}

impl Outcome {
    /// Runs that did not complete (failed or interrupted).
    pub fn failed(&self) -> usize {
        self.runs.iter().filter(|r| !r.completed()).count()
            + self
                .arms
                .iter()
                .filter(|a| a.diverged || a.interrupted)
                .count()
    }

    /// Runs of either kind.
    pub fn count(&self) -> usize {
        self.runs.len() + self.arms.len()
    }

    /// The exit code: 0, 3 when a run failed, 130 when interrupted.
    pub fn exit_code(&self) -> u8 {
        if self.interrupted {
            130
        } else if self.failed() > 0 {
            3
        } else {
            0
        }
    }
}

/// `rsmc run SCENARIO --out DIR [--set PATH=VALUE ...] [--trace-format F]`: the trace
/// streamed to disk as the run goes, the figures from its envelope, progress on long runs
/// (see [`crate::streamed`]). A failed or interrupted run is written too (trace up to the stop,
/// `metrics.json` with its status).
pub fn run(
    path: &Path,
    sets: &[String],
    out: &Path,
    force: bool,
    plots: bool,
    format: Option<TraceFormatKind>,
) -> Result<Outcome, Error> {
    // an arm scenario (a top-level [arm] table) takes the arm loop
    if let Ok(src) = std::fs::read_to_string(path) {
        if rsmc_sim::scenario::arm::ArmScenario::is_arm(&src) {
            let a = crate::arm::run(path, sets, out, force, plots)?;
            let interrupted = a.interrupted;
            return Ok(Outcome {
                runs: vec![],
                arms: vec![a],
                interrupted,
            });
        }
    }
    let mut sc = Scenario::from_file(path)?;
    apply_sets(&mut sc, sets, path)?;
    if let Some(f) = format {
        sc.simulation.trace_format = f;
    }
    if sc.simulation.precision == rsmc_sim::scenario::kinds::PrecisionKind::F32 {
        // refused before anything is written: the scalar engine computes in f64
        return Err(rsmc_sim::ScenarioError {
            file: path.display().to_string(),
            line: None,
            field: "simulation.precision".into(),
            message: "= \"f32\": f32 lanes are the batched engine's (rsmc montecarlo, sweep, \
                      tune, falsify); rsmc run integrates one trajectory on the scalar engine, \
                      in f64: use precision = \"f64\""
                .into(),
        }
        .into());
    }
    let mut dir = ResultDir::create(out, force, "run")?;
    let mut progress = Progress::new("rsmc run", sc.duration);
    let r = stream_run(&sc, dir.root(), plots, Some(&mut progress))?;
    let mut interrupted = crate::interrupt::stopped();
    if plots && !interrupted {
        match run_figures(&r, dir.root()) {
            Ok(_) => {}
            Err(Error::Interrupted) => interrupted = true,
            Err(e) => return Err(e),
        }
    }
    dir.record(&sc.name, r.status_word())?;
    dir.finish(interrupted)?;
    Ok(Outcome {
        runs: vec![r],
        arms: vec![],
        interrupted,
    })
}

/// Applies `PATH=VALUE` overrides; an error names the scenario file, the path, the value
/// and the allowed range.
pub fn apply_sets(sc: &mut Scenario, sets: &[String], file: &Path) -> Result<(), Error> {
    for s in sets {
        let (path, value) = split_set(s, "controller.observer.k1=300")?;
        sc.set_text(path, value).map_err(|mut e| {
            e.file = format!("{} (--set)", file.display());
            Error::from(e)
        })?;
    }
    Ok(())
}

/// Splits one `--set PATH=VALUE` into its trimmed path and its value text, or says what was
/// expected, with `example` (a PATH=VALUE of the file's kind) as the example.
pub fn split_set<'a>(s: &'a str, example: &str) -> Result<(&'a str, &'a str), Error> {
    match s.split_once('=') {
        Some((path, value)) => Ok((path.trim(), value)),
        None => Err(rsmc_sim::ScenarioError {
            file: format!("--set {s}"),
            line: None,
            field: String::new(),
            message: format!("expected PATH=VALUE, e.g. --set {example}"),
        }
        .into()),
    }
}

/// How [`run_all`] keeps the runs' traces.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Keep {
    /// Every row in memory (figures that zoom into part of a run).
    Rows,
    /// Streamed to disk, the envelope in memory (figures of whole runs of any length).
    Envelope,
}

/// Runs `scenarios` one after the other into `dir/runs/NN-NAME/` (or `runs/NAME/`),
/// recording each in the manifest; stops between runs on Ctrl-C. A run that fails is
/// recorded and the others go on.
pub fn run_all(
    scenarios: &[Scenario],
    dir: &mut ResultDir,
    label: &str,
    numbered: bool,
    keep: Keep,
) -> Result<(Vec<RunResult>, bool), Error> {
    let bar = crate::progress(scenarios.len() as u64, label);
    let mut results = Vec::new();
    let mut interrupted = false;
    for (i, sc) in scenarios.iter().enumerate() {
        if crate::interrupt::stopped() {
            interrupted = true;
            break;
        }
        bar.set_message(sc.name.clone());
        let unit = if numbered {
            format!("{:02}-{}", i + 1, sc.name)
        } else {
            sc.name.clone()
        };
        let at = dir.path("runs").join(&unit);
        let r = match keep {
            Keep::Rows => {
                let r = rsmc_sim::run_guarded_with(sc, crate::interrupt::token());
                write_run(&r, &at, false)?;
                r
            }
            Keep::Envelope => {
                let mut p = Progress::lines_only(&format!("{label} {}", sc.name), sc.duration);
                stream_run(sc, &at, true, Some(&mut p))?
            }
        };
        dir.record(&unit, r.status_word())?;
        interrupted |= matches!(
            r.output.status,
            rsmc_sim::sim::engine::Status::Interrupted { .. }
        );
        results.push(r);
        bar.inc(1);
    }
    bar.finish_and_clear();
    Ok((results, interrupted || crate::interrupt::stopped()))
}

/// `rsmc compare SCENARIO... --out DIR`: every scenario is run (a failed run is recorded and
/// the others go on), overlaid in `compare.png/svg`, tabulated in `metrics.csv` and
/// `metrics.md`, and written in full under `runs/NN-NAME/`.
pub fn compare(paths: &[PathBuf], out: &Path, force: bool) -> Result<Outcome, Error> {
    // arm scenarios compare among themselves
    let is_arm = |p: &PathBuf| {
        std::fs::read_to_string(p).is_ok_and(|s| rsmc_sim::scenario::arm::ArmScenario::is_arm(&s))
    };
    let arms = paths.iter().filter(|p| is_arm(p)).count();
    if arms > 0 {
        if arms < paths.len() {
            return Err(rsmc_sim::ScenarioError::whole_file(
                &paths
                    .iter()
                    .map(|p| p.display().to_string())
                    .collect::<Vec<_>>()
                    .join(" "),
                "mixes arm scenarios and single-link scenarios; compare either kind among itself",
            )
            .into());
        }
        let a = crate::arm::compare(paths, out, force)?;
        let interrupted = a.iter().any(|o| o.interrupted) || crate::interrupt::stopped();
        return Ok(Outcome {
            runs: vec![],
            arms: a,
            interrupted,
        });
    }
    // Parse everything first: a typo in the fifth file should not cost four runs.
    let scenarios = paths
        .iter()
        .map(|p| Scenario::from_file(p))
        .collect::<Result<Vec<_>, _>>()?;
    let mut dir = ResultDir::create(out, force, "compare")?;
    let (results, mut interrupted) =
        run_all(&scenarios, &mut dir, "compare", true, Keep::Envelope)?;
    if !interrupted {
        let refs: Vec<&RunResult> = results.iter().collect();
        match compare_figure(&refs, &dir.path("compare")) {
            Ok(_) => {}
            Err(Error::Interrupted) => interrupted = true,
            Err(e) => return Err(e),
        }
        if !interrupted {
            dir.write("metrics.csv", metrics_csv(&refs).as_bytes())?;
            let md = crate::render::render(
                "compare.md",
                minijinja::context! {
                    metrics => minijinja::value::Serde(metrics_table(&refs)),
                    runs => results.len(),
                    failed => results.iter().filter(|r| !r.completed()).count(),
                },
            )?;
            dir.write("metrics.md", md.as_bytes())?;
        }
    }
    dir.finish(interrupted)?;
    Ok(Outcome {
        runs: results,
        arms: vec![],
        interrupted,
    })
}

/// `rsmc params [SCENARIO]`: every parameter path of the scenario (the paper's step case by
/// default) with its type, value, default, range, unit and source; JSON with `json`.
pub fn params(scenario: Option<&Path>, json: bool) -> Result<String, Error> {
    if let Some(p) = scenario {
        if std::fs::read_to_string(p)
            .is_ok_and(|s| rsmc_sim::scenario::arm::ArmScenario::is_arm(&s))
        {
            let rows = rsmc_sim::scenario::arm::ArmScenario::from_file(p)?.params();
            if json {
                let v: Vec<serde_json::Value> = rows
                    .iter()
                    .map(|(p, v, r)| serde_json::json!({"path": p, "value": v, "range": r}))
                    .collect();
                return serde_json::to_string_pretty(&v)
                    .map(|s| s + "\n")
                    .map_err(|e| Error::internal("the parameter listing", e));
            }
            let table = rsmc_sim::io::report::Table {
                header: ["path", "value", "range"]
                    .iter()
                    .map(|s| s.to_string())
                    .collect(),
                rows: rows.into_iter().map(|(p, v, r)| vec![p, v, r]).collect(),
            };
            return Ok(crate::render::plain_table(&table));
        }
    }
    let sc = match scenario {
        Some(p) => Scenario::from_file(p)?,
        None => rsmc_sim::scenario::builtin::scenario("paper-step")?,
    };
    let list = rsmc_sim::scenario::params::list(&sc);
    if json {
        return serde_json::to_string_pretty(&list)
            .map(|s| s + "\n")
            .map_err(|e| Error::internal("the parameter listing", e));
    }
    let show = |v: &Option<rsmc_sim::Value>| match v {
        Some(v) => v.to_string(),
        None => "(required)".into(),
    };
    let table = rsmc_sim::io::report::Table {
        header: [
            "path", "type", "value", "default", "range", "unit", "source",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect(),
        rows: list
            .iter()
            .map(|p| {
                vec![
                    p.path.to_string(),
                    p.ty.name().to_string(),
                    p.value.to_string(),
                    show(&p.default),
                    p.range.clone(),
                    p.unit.to_string(),
                    p.source.to_string(),
                ]
            })
            .collect(),
    };
    Ok(format!(
        "{}: {} parameters (set any with `rsmc run {} --set PATH=VALUE`)\n\n{}",
        sc.name,
        list.len(),
        scenario
            .map(|p| p.display().to_string())
            .unwrap_or_else(|| "SCENARIO".into()),
        crate::render::plain_table(&table)
    ))
}
