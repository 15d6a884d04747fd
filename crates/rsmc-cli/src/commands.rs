//! `rsmc run` and `rsmc compare`.

use std::path::{Path, PathBuf};

use rsmc_sim::output::{stop_requested, write_atomic, ResultDir};
use rsmc_sim::{Error, RunResult, Scenario};

use crate::figures::{compare_figure, run_figures};
use crate::table::{metrics_csv, metrics_table};

/// Writes a run's `trace.csv`, `metrics.json`, `scenario.toml` (resolved) and figures into
/// `dir`; returns the figure stems.
pub fn write_run(r: &RunResult, dir: &Path, plots: bool) -> Result<Vec<String>, Error> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    write_atomic(&dir.join("trace.csv"), r.output.trace.to_csv().as_bytes())?;
    write_atomic(&dir.join("metrics.json"), r.metrics_json().as_bytes())?;
    write_atomic(&dir.join("scenario.toml"), r.scenario.to_toml().as_bytes())?;
    if plots {
        run_figures(r, dir)
    } else {
        Ok(vec![])
    }
}

/// What a command finished with.
pub struct Outcome {
    /// The runs, in order (failed and interrupted ones included).
    pub runs: Vec<RunResult>,
    /// The command stopped on Ctrl-C before finishing.
    pub interrupted: bool,
}

impl Outcome {
    /// Runs that did not complete (failed or interrupted).
    pub fn failed(&self) -> usize {
        self.runs.iter().filter(|r| !r.completed()).count()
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

/// `rsmc run SCENARIO --out DIR`. A failed or interrupted run is written too (trace up to the
/// stop, `metrics.json` with its status).
pub fn run(path: &Path, out: &Path, force: bool, plots: bool) -> Result<Outcome, Error> {
    let sc = Scenario::from_file(path)?;
    let mut dir = ResultDir::create(out, force, "run")?;
    let r = rsmc_sim::run_guarded(&sc);
    write_run(&r, dir.root(), plots)?;
    dir.record(&sc.name, r.status_word())?;
    let interrupted = stop_requested();
    dir.finish(interrupted)?;
    Ok(Outcome {
        runs: vec![r],
        interrupted,
    })
}

/// Runs `scenarios` one after the other into `dir/runs/NN-NAME/`, recording each in the
/// manifest; stops between runs on Ctrl-C. A run that fails is recorded and the others go on.
pub fn run_all(
    scenarios: &[Scenario],
    dir: &mut ResultDir,
    label: &str,
    numbered: bool,
) -> Result<(Vec<RunResult>, bool), Error> {
    let bar = crate::progress(scenarios.len() as u64, label);
    let mut results = Vec::new();
    let mut interrupted = false;
    for (i, sc) in scenarios.iter().enumerate() {
        if stop_requested() {
            interrupted = true;
            break;
        }
        bar.set_message(sc.name.clone());
        let r = rsmc_sim::run_guarded(sc);
        let unit = if numbered {
            format!("{:02}-{}", i + 1, sc.name)
        } else {
            sc.name.clone()
        };
        write_run(&r, &dir.path("runs").join(&unit), false)?;
        dir.record(&unit, r.status_word())?;
        interrupted |= matches!(
            r.output.status,
            rsmc_sim::engine::Status::Interrupted { .. }
        );
        results.push(r);
        bar.inc(1);
    }
    bar.finish_and_clear();
    Ok((results, interrupted || stop_requested()))
}

/// `rsmc compare SCENARIO... --out DIR`: every scenario is run (a failed run is recorded and
/// the others go on), overlaid in `compare.png/svg`, tabulated in `metrics.csv` and
/// `metrics.md`, and written in full under `runs/NN-NAME/`.
pub fn compare(paths: &[PathBuf], out: &Path, force: bool) -> Result<Outcome, Error> {
    // Parse everything first: a typo in the fifth file should not cost four runs.
    let scenarios = paths
        .iter()
        .map(|p| Scenario::from_file(p))
        .collect::<Result<Vec<_>, _>>()?;
    let mut dir = ResultDir::create(out, force, "compare")?;
    let (results, interrupted) = run_all(&scenarios, &mut dir, "compare", true)?;
    if !interrupted {
        let refs: Vec<&RunResult> = results.iter().collect();
        compare_figure(&refs, &dir.path("compare"))?;
        dir.write("metrics.csv", metrics_csv(&refs).as_bytes())?;
        let failed = results.iter().filter(|r| !r.completed()).count();
        let md = format!(
            "# Comparison\n\n{}\n{} runs, {} failed.\n",
            metrics_table(&refs).markdown(),
            results.len(),
            failed
        );
        dir.write("metrics.md", md.as_bytes())?;
    }
    dir.finish(interrupted)?;
    Ok(Outcome {
        runs: results,
        interrupted,
    })
}
