//! `rsmc falsify FILE --out DIR`: the search for a plant and disturbance that break a
//! requirement (docs/requirements.md §5), and its files.
//!
//! The directory holds `falsify.toml` (as run), `history.csv` (every evaluation: its values,
//! ρ, the lowest ρ so far), `summary.md` and `summary.json`, `convergence.svg/.png`, and the
//! counterexample — `counterexample.toml`, a runnable scenario (or `closest.toml`, the lowest
//! ρ found, when none was) — with its run in `counterexample/` (trace and figures). Ctrl-C
//! keeps what finished, the best so far included.

use std::path::Path;

use rsmc_sim::io::output::ResultDir;
use rsmc_sim::io::report::{exact, sig};
use rsmc_sim::studies::falsify::{Evaluation, Falsification, Outcome};
use rsmc_sim::Error;

use crate::plot::{figure, Axis, Panel, Series, Style};
use crate::studies::StudyOutcome;

fn history_csv(f: &Falsification, h: &[Evaluation]) -> String {
    let mut header = vec![
        "evaluation".to_string(),
        "restart".to_string(),
        "generation".to_string(),
    ];
    header.extend(f.file.search.iter().map(|p| p.path.clone()));
    header.extend(["rho", "lowest_rho", "status", "note"].map(String::from));
    let mut lowest = f64::INFINITY;
    let rows: Vec<Vec<String>> = h
        .iter()
        .map(|e| {
            lowest = lowest.min(e.rho);
            let mut r = vec![
                e.number.to_string(),
                e.restart.to_string(),
                e.generation.to_string(),
            ];
            r.extend(e.x.iter().map(|&x| exact(x)));
            r.push(exact(e.rho));
            r.push(exact(lowest));
            r.push(e.status.name().to_string());
            r.push(e.note.clone());
            r
        })
        .collect();
    let hd: Vec<&str> = header.iter().map(|s| s.as_str()).collect();
    rsmc_sim::io::report::csv_text(&hd, &rows)
}

/// The summary's fields (`summary.json`).
#[derive(serde::Serialize)]
struct Summary<'a> {
    falsification: &'a str,
    requirement: &'a str,
    method: &'a str,
    seed: u64,
    budget: usize,
    evaluations: usize,
    falsified: bool,
    falsified_after: Option<usize>,
    lowest_rho: Option<f64>,
    best: Option<std::collections::BTreeMap<String, f64>>,
    restarts: usize,
    interrupted: bool,
    reproduced_rho: Option<f64>,
}

/// Runs the falsification in `path`, writing its files under `out`.
pub fn falsify(path: &Path, out: &Path, force: bool) -> Result<StudyOutcome, Error> {
    let f = Falsification::from_file(path)?;
    let mut dir = ResultDir::create(out, force, "falsify")?;
    let text = toml::to_string(&f.file).map_err(|e| Error::internal("falsify.toml", e))?;
    dir.write("falsify.toml", text.as_bytes())?;
    let budget = f.file.budget;
    let bar = crate::progress(budget as u64, "evaluations");
    let progress = |done: usize, of: usize, lowest: f64| {
        bar.set_length(of as u64);
        bar.set_position(done as u64);
        bar.set_message(format!("lowest ρ {}", sig(lowest)));
    };
    let cancel = crate::interrupt::token();
    let o = f.run(&progress, cancel);
    bar.finish_and_clear();
    dir.write("history.csv", history_csv(&f, &o.history).as_bytes())?;
    convergence(&f, &o, &dir)?;

    // the counterexample, run again with its trace kept: the same ρ, from its rows
    let mut reproduced = None;
    if let Some(best) = &o.best {
        let sc = f.counterexample(best)?;
        let stem = if best.rho < 0.0 {
            "counterexample"
        } else {
            "closest"
        };
        dir.write(format!("{stem}.toml"), sc.to_toml().as_bytes())?;
        if !o.interrupted {
            let (r, rho) = f
                .requirement
                .run(&sc, true, cancel)
                .map_err(|m| Error::internal("counterexample", m))?;
            crate::commands::write_run(&r, &dir.path("counterexample"), true)?;
            reproduced = Some(rho);
        }
    }
    let lowest = o.best.as_ref().map(|b| b.rho);
    let falsified = lowest.is_some_and(|r| r < 0.0);
    let summary = Summary {
        falsification: &f.file.name,
        requirement: &f.file.requirement,
        method: f.file.method.name(),
        seed: f.file.seed,
        budget,
        evaluations: o.history.len(),
        falsified,
        falsified_after: o.falsified_after,
        lowest_rho: lowest,
        best: o.best.as_ref().map(|b| {
            f.file
                .search
                .iter()
                .map(|p| p.path.clone())
                .zip(b.x.iter().copied())
                .collect()
        }),
        restarts: o.restarts,
        interrupted: o.interrupted,
        reproduced_rho: reproduced,
    };
    let json =
        serde_json::to_string_pretty(&summary).map_err(|e| Error::internal("summary.json", e))?;
    dir.write("summary.json", json.as_bytes())?;
    dir.write("summary.md", summary_md(&f, &o, reproduced).as_bytes())?;
    dir.finish(o.interrupted)?;

    let line = match (&o.best, o.falsified_after) {
        (Some(b), Some(n)) => format!(
            "falsified after {n} evaluations: ρ = {} (counterexample.toml)",
            sig(b.rho)
        ),
        (Some(b), None) => format!(
            "not falsified in {} evaluations: lowest ρ = {} (closest.toml)",
            o.history.len(),
            sig(b.rho)
        ),
        (None, _) => "no evaluation finished".to_string(),
    };
    Ok(StudyOutcome {
        summary: line,
        interrupted: o.interrupted,
    })
}

fn convergence(f: &Falsification, o: &Outcome, dir: &ResultDir) -> Result<(), Error> {
    let (mut xs, mut each, mut lowest) = (Vec::new(), Vec::new(), Vec::new());
    let mut low = f64::INFINITY;
    for e in &o.history {
        // ±∞ (a failed run, refused values) drawn at the plot's edge
        let r = e.rho.clamp(-1e3, 1e3);
        low = low.min(r);
        xs.push(e.number as f64);
        each.push(r);
        lowest.push(low);
    }
    figure(
        &dir.path("convergence"),
        &format!("{}: {} falsification", f.file.name, f.file.method.name()),
        Axis::Named("evaluation"),
        &[Panel {
            title: "robustness ρ: every candidate, and the lowest so far (ρ < 0: falsified)".into(),
            y_label: "ρ".into(),
            series: vec![
                Series::new("every candidate", &xs, &each, 0, Style::Faint),
                Series::new("lowest so far", &xs, &lowest, 3, Style::Solid),
            ],
        }],
    )?;
    Ok(())
}

fn summary_md(f: &Falsification, o: &Outcome, reproduced: Option<f64>) -> String {
    let mut md = format!(
        "# Falsification `{}`\n\n{}\n\nRequirement: `{}`\n\nBase scenario `{}`, searched over:\n\n",
        f.file.name, f.file.description, f.file.requirement, f.base.name
    );
    for p in &f.file.search {
        md.push_str(&format!(
            "- `{}` in [{}, {}] ({:?} scale)\n",
            p.path, p.low, p.high, p.scale
        ));
    }
    md.push_str(&format!(
        "\nMethod {} (seed {}, budget {} evaluations{}): {} evaluations{}.\n\n",
        f.file.method.name(),
        f.file.seed,
        f.file.budget,
        if f.file.method == rsmc_sim::studies::falsify::FalsifyMethod::Cmaes {
            format!(", first population {}", f.population())
        } else {
            String::new()
        },
        o.history.len(),
        if o.restarts > 0 {
            format!(", {} CMA-ES run(s) begun", o.restarts)
        } else {
            String::new()
        }
    ));
    match (&o.best, o.falsified_after) {
        (Some(b), Some(n)) => md.push_str(&format!(
            "**Falsified after {n} evaluations**: ρ = {} at {}. `counterexample.toml` runs it \
             (`rsmc run counterexample.toml`); its trace and figures are in `counterexample/`.\n",
            sig(b.rho),
            values(f, b)
        )),
        (Some(b), None) => md.push_str(&format!(
            "**Not falsified**: the lowest ρ found is {} at {} (`closest.toml`).\n",
            sig(b.rho),
            values(f, b)
        )),
        (None, _) => md.push_str("No evaluation finished.\n"),
    }
    if let Some(r) = reproduced {
        md.push_str(&format!(
            "\nRun again with its trace kept, it gives ρ = {} (from its rows, as `rsmc check` \
             on `counterexample/trace.csv` does).\n",
            sig(r)
        ));
    }
    if o.interrupted {
        md.push_str("\nInterrupted: what finished is kept.\n");
    }
    md.push_str("\n![convergence](convergence.png)\n");
    md
}

fn values(f: &Falsification, e: &Evaluation) -> String {
    f.file
        .search
        .iter()
        .zip(&e.x)
        .map(|(p, v)| format!("`{}` = {}", p.path, sig(*v)))
        .collect::<Vec<_>>()
        .join(", ")
}
