//! `rsmc montecarlo` and `rsmc merge`: a Monte Carlo study over every core, in chunks that
//! survive Ctrl-C (the same command resumes), optionally as one shard of several, and the merge
//! of shards into exactly the files of one unsharded run.
//!
//! A result directory holds `study.toml` (the study as run: its base scenario is `base.toml`
//! beside it, every `set` applied), `base.toml`, `samples.csv` (one row per sample: index,
//! noise seed, drawn values, status, pass, metrics), and for a whole study (not a shard)
//! `summary.json`, `summary.md`, `report.html`, histograms and box plots. A shard holds
//! `shard.json` instead of the summary. Slurm job arrays run one shard per array task
//! (`tools/slurm/`).

use std::path::{Path, PathBuf};

use rsmc_sim::io::output::ResultDir;
use rsmc_sim::io::report::{sig, Table};
use rsmc_sim::studies::montecarlo::{merge_dirs, run_in_dir, summarize, Sample, Study, Summary};
use rsmc_sim::Error;

use crate::plot::{figure, Axis, Panel, Series, Style};
use crate::render::{render, Figure};

pub use rsmc_sim::studies::chunked::Shard;

/// The outcome of a study command.
pub struct McOutcome {
    /// The summary (whole studies and merges).
    pub summary: Option<Summary>,
    /// Samples written.
    pub samples: usize,
    /// Stopped on Ctrl-C (the finished chunks are kept; the same command resumes).
    pub interrupted: bool,
}

/// `rsmc montecarlo STUDY [--samples N] [--seed S] [--shard K/N] --out DIR`: the library's
/// [`rsmc_sim::studies::montecarlo::run_in_dir`], then the figures and the report.
pub fn montecarlo(
    path: &Path,
    samples: Option<u64>,
    seed: Option<u64>,
    shard: Option<Shard>,
    out: &Path,
    force: bool,
) -> Result<McOutcome, Error> {
    let mut study = Study::from_file(path)?;
    if let Some(n) = samples {
        study.set_samples(n).map_err(|e| match e {
            Error::Scenario(mut s) => {
                s.field = "--samples".into();
                Error::Scenario(s)
            }
            other => other,
        })?;
    }
    if let Some(s) = seed {
        study.file.seed = s;
    }
    let bar = crate::progress(
        shard
            .map(|s| s.range(study.file.samples))
            .unwrap_or(0..study.file.samples)
            .count() as u64,
        "samples",
    );
    let (mut dir, study, run) = run_in_dir(
        study,
        shard,
        out,
        force,
        crate::interrupt::token(),
        &|done, _| bar.set_position(done),
    )?;
    bar.finish_and_clear();
    if let (Some(summary), false) = (&run.summary, run.interrupted) {
        write_figures(&mut dir, &study, &run.samples, summary)?;
    }
    let stopped = run.interrupted || crate::interrupt::stopped();
    dir.finish(stopped)?;
    Ok(McOutcome {
        summary: run.summary,
        samples: run.samples.len(),
        interrupted: stopped,
    })
}

/// `rsmc merge SHARD_DIR... --out DIR`: the shards of one study into the files one unsharded
/// run writes ([`rsmc_sim::studies::montecarlo::merge_dirs`]), with its figures and report.
pub fn merge(parts: &[PathBuf], out: &Path, force: bool) -> Result<McOutcome, Error> {
    let (mut dir, study, run) = merge_dirs(parts, out, force)?;
    if let Some(summary) = &run.summary {
        write_figures(&mut dir, &study, &run.samples, summary)?;
    }
    dir.finish(crate::interrupt::stopped())?;
    Ok(McOutcome {
        summary: run.summary,
        samples: run.samples.len(),
        interrupted: crate::interrupt::stopped(),
    })
}

fn summary_table(s: &Summary) -> Table {
    let header = [
        "metric", "n", "min", "p5", "p25", "median", "p75", "p95", "max", "mean",
    ];
    Table {
        header: header.iter().map(|h| h.to_string()).collect(),
        rows: s
            .metrics
            .iter()
            .map(|m| {
                vec![
                    m.metric.clone(),
                    m.n.to_string(),
                    sig(m.min),
                    sig(m.p5),
                    sig(m.p25),
                    sig(m.p50),
                    sig(m.p75),
                    sig(m.p95),
                    sig(m.max),
                    sig(m.mean),
                ]
            })
            .collect(),
    }
}

fn sensitivity_table(s: &Summary) -> Table {
    Table {
        header: [
            "parameter",
            "correlation with failing",
            "mean (pass)",
            "mean (fail)",
        ]
        .iter()
        .map(|h| h.to_string())
        .collect(),
        rows: s
            .sensitivity
            .iter()
            .map(|x| {
                vec![
                    format!("`{}`", x.path),
                    sig(x.correlation_with_failure),
                    sig(x.mean_when_passed),
                    sig(x.mean_when_failed),
                ]
            })
            .collect(),
    }
}

/// A histogram ([`rsmc_sim::studies::montecarlo::histogram`]) as a stair-step outline.
fn histogram(values: &[f64], bins: usize, label: &str, color: usize) -> Series {
    let (lo, w, counts) = rsmc_sim::studies::montecarlo::histogram(values, bins);
    let mut points = Vec::new();
    if !counts.is_empty() {
        points.push((lo, 0.0));
        for (b, c) in counts.iter().enumerate() {
            let x0 = lo + b as f64 * w;
            points.push((x0, *c as f64));
            points.push((x0 + w, *c as f64));
        }
        points.push((lo + counts.len() as f64 * w, 0.0));
    }
    Series {
        label: label.into(),
        points,
        color,
        style: Style::Solid,
    }
}

/// A box (p25–p75, median) with whiskers (p5–p95) centred on `x`, as line segments; the
/// axis is set by the whiskers (the extremes are in the summary table, not on the axis).
fn box_series(
    m: &rsmc_sim::studies::montecarlo::MetricSummary,
    x: f64,
    label: &str,
    color: usize,
) -> Vec<Series> {
    let seg = |pts: Vec<(f64, f64)>, label: &str| Series {
        label: label.into(),
        points: pts,
        color,
        style: Style::Solid,
    };
    let w = 0.3;
    vec![
        seg(
            vec![
                (x - w, m.p25),
                (x + w, m.p25),
                (x + w, m.p75),
                (x - w, m.p75),
                (x - w, m.p25),
            ],
            label,
        ),
        seg(vec![(x - w, m.p50), (x + w, m.p50)], ""),
        seg(vec![(x, m.p5), (x, m.p25)], ""),
        seg(vec![(x, m.p75), (x, m.p95)], ""),
        seg(vec![(x - w / 2.0, m.p5), (x + w / 2.0, m.p5)], ""),
        seg(vec![(x - w / 2.0, m.p95), (x + w / 2.0, m.p95)], ""),
        Series {
            label: String::new(),
            points: vec![(x - 1.0, m.p50), (x + 1.0, m.p50)],
            color,
            style: Style::Invisible,
        },
    ]
}

/// Writes the figures, `summary.md` and `report.html` beside the library's files.
fn write_figures(
    dir: &mut ResultDir,
    study: &Study,
    samples: &[Sample],
    summary: &Summary,
) -> Result<(), Error> {
    let mut figs = Vec::new();
    for (k, name) in study.plotted_metrics() {
        let values: Vec<f64> = samples
            .iter()
            .filter(|s| s.status == rsmc_sim::RunStatus::Completed)
            .map(|s| s.metrics[k])
            .filter(|x| x.is_finite())
            .collect();
        let stem = format!("hist-{}", crate::render::stem_of(&name));
        let svg = figure(
            &dir.path(&stem),
            &format!("{}: {name} over {} samples", study.file.name, values.len()),
            Axis::Named(name.as_str()),
            &[Panel {
                title: "Histogram (completed samples)".into(),
                y_label: "samples".into(),
                series: vec![histogram(&values, 40, name.as_str(), 0)],
            }],
        )?;
        figs.push(Figure::new(
            &stem,
            format!("Distribution of {name} over the completed samples"),
            &svg,
        ));
    }
    let panels: Vec<Panel> = study
        .plotted_metrics()
        .iter()
        .filter_map(|(k, name)| {
            summary.metrics.get(*k).map(|m| Panel {
                title: format!("{name}: box p25–p75 with the median, whiskers p5–p95"),
                y_label: name.clone(),
                series: box_series(m, 0.0, &study.file.name, 0),
            })
        })
        .collect();
    let svg = figure(
        &dir.path("boxplots"),
        &format!("{}: box plots", study.file.name),
        Axis::Named(""),
        &panels,
    )?;
    figs.push(Figure::new(
        "boxplots",
        "Box plots of the plotted metrics (box p25–p75 with the median, whiskers p5–p95)".into(),
        &svg,
    ));

    let ctx = minijinja::context! {
        study => minijinja::value::Serde(&study.file),
        base => study.base.name(),
        summary => minijinja::value::Serde(summary),
        metrics => minijinja::value::Serde(summary_table(summary)),
        sensitivity => minijinja::value::Serde(sensitivity_table(summary)),
        varied => minijinja::value::Serde(
            study.vary.iter().map(|(p, d)| format!("`{p}` ~ {}", describe(d))).collect::<Vec<_>>()
        ),
        figures => minijinja::value::Serde(&figs),
        rate => format!("{:.2} %", 100.0 * summary.pass_rate),
        ci => format!(
            "[{:.2} %, {:.2} %]",
            100.0 * summary.pass_rate_ci95[0],
            100.0 * summary.pass_rate_ci95[1]
        ),
    };
    dir.write("summary.md", render("montecarlo.md", &ctx)?.as_bytes())?;
    dir.write("report.html", render("montecarlo.html", &ctx)?.as_bytes())?;
    Ok(())
}

fn describe(d: &rsmc_sim::studies::montecarlo::Distribution) -> String {
    use rsmc_sim::studies::montecarlo::Distribution::*;
    let trunc = |lo: Option<f64>, hi: Option<f64>| match (lo, hi) {
        (None, None) => String::new(),
        (lo, hi) => format!(
            " truncated to [{}, {}]",
            lo.map(|x| x.to_string()).unwrap_or("−∞".into()),
            hi.map(|x| x.to_string()).unwrap_or("∞".into())
        ),
    };
    match *d {
        Uniform { low, high } => format!("uniform [{low}, {high}]"),
        LogUniform { low, high } => format!("log-uniform [{low}, {high}]"),
        Normal {
            mean,
            std,
            low,
            high,
        } => format!("normal (mean {mean}, std {std}){}", trunc(low, high)),
        LogNormal {
            median,
            sigma,
            low,
            high,
        } => format!(
            "log-normal (median {median}, σ of log {sigma}){}",
            trunc(
                low.or(Some(0.0))
                    .filter(|_| low.is_some() || high.is_some()),
                high
            )
        ),
    }
}

/// `rsmc compare-studies DIR... --out DIR`: finished studies side by side — their pass rates
/// and box plots of the metrics they bound, one box per study (`compare.md`, `compare.png/svg`).
pub fn compare_studies(dirs: &[PathBuf], out: &Path, force: bool) -> Result<usize, Error> {
    let mut studies = Vec::new();
    for d in dirs {
        let (study, samples) = rsmc_sim::studies::montecarlo::read_dir(d)?;
        let summary = summarize(&study, &samples);
        studies.push((study, summary));
    }
    let mut dir = ResultDir::create(out, force, "compare-studies")?;
    // the metrics any of them bounds, then IAE and max |u|
    let mut names: Vec<String> = Vec::new();
    for (s, _) in &studies {
        for (_, n) in s.plotted_metrics() {
            if !names.contains(&n) {
                names.push(n);
            }
        }
    }
    let panels: Vec<Panel> = names
        .iter()
        .filter_map(|name| {
            let mut series = Vec::new();
            for (i, (s, sum)) in studies.iter().enumerate() {
                // studies of one kind share the metrics; an arm's and a link's do not
                if let Some(k) = s.metric_names.iter().position(|m| m == name) {
                    series.extend(box_series(&sum.metrics[k], 2.0 * i as f64, &s.file.name, i));
                }
            }
            if series.is_empty() {
                return None;
            }
            Some(Panel {
                title: format!("{name}: box p25–p75 with the median, whiskers p5–p95"),
                y_label: name.clone(),
                series,
            })
        })
        .collect();
    figure(
        &dir.path("compare"),
        "Studies side by side",
        Axis::Named("study (left to right as listed)"),
        &panels,
    )?;
    let table = Table {
        header: [
            "study",
            "samples",
            "pass rate",
            "95 % interval",
            "failed",
            "invalid",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect(),
        rows: studies
            .iter()
            .map(|(_, s)| {
                vec![
                    s.study.clone(),
                    s.samples.to_string(),
                    format!("{:.2} %", 100.0 * s.pass_rate),
                    format!(
                        "[{:.2} %, {:.2} %]",
                        100.0 * s.pass_rate_ci95[0],
                        100.0 * s.pass_rate_ci95[1]
                    ),
                    s.failed.to_string(),
                    s.invalid.to_string(),
                ]
            })
            .collect(),
    };
    let md = format!(
        "# Studies side by side\n\n{}\n![compare](compare.png)\n",
        crate::render::markdown_table(&table)
    );
    dir.write("compare.md", md.as_bytes())?;
    crate::say_raw!("{}", crate::render::plain_table(&table));
    dir.finish(crate::interrupt::stopped())?;
    Ok(studies.len())
}
