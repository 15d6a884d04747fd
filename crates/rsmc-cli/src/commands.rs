//! `rsmc run` and `rsmc compare`.

use std::path::{Path, PathBuf};

use rsmc_sim::output::{prepare_dir, write_atomic};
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

/// `rsmc run SCENARIO --out DIR`. Returns the run (failed runs are written too, marked as
/// failed).
pub fn run(path: &Path, out: &Path, force: bool, plots: bool) -> Result<RunResult, Error> {
    let sc = Scenario::from_file(path)?;
    prepare_dir(out, force)?;
    let r = rsmc_sim::run(&sc);
    write_run(&r, out, plots)?;
    Ok(r)
}

/// `rsmc compare SCENARIO... --out DIR`: every scenario is run (a failed run is recorded and
/// the others go on), overlaid in `compare.png/svg`, tabulated in `metrics.csv` and
/// `metrics.md`, and written in full under `runs/NAME/`.
pub fn compare(paths: &[PathBuf], out: &Path, force: bool) -> Result<Vec<RunResult>, Error> {
    // Parse everything first: a typo in the fifth file should not cost four runs.
    let scenarios = paths
        .iter()
        .map(|p| Scenario::from_file(p))
        .collect::<Result<Vec<_>, _>>()?;
    prepare_dir(out, force)?;
    let bar = crate::progress(scenarios.len() as u64, "compare");
    let mut results = Vec::new();
    for (i, sc) in scenarios.iter().enumerate() {
        bar.set_message(sc.name.clone());
        let r = rsmc_sim::run(sc);
        let dir = out.join("runs").join(format!("{:02}-{}", i + 1, sc.name));
        write_run(&r, &dir, false)?;
        results.push(r);
        bar.inc(1);
    }
    bar.finish_and_clear();
    let refs: Vec<&RunResult> = results.iter().collect();
    compare_figure(&refs, &out.join("compare"))?;
    write_atomic(&out.join("metrics.csv"), metrics_csv(&refs).as_bytes())?;
    let failed = results.iter().filter(|r| !r.completed()).count();
    let md = format!(
        "# Comparison\n\n{}\n{} runs, {} failed.\n",
        metrics_table(&refs).markdown(),
        results.len(),
        failed
    );
    write_atomic(&out.join("metrics.md"), md.as_bytes())?;
    Ok(results)
}
