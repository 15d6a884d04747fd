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
use rsmc_sim::studies::montecarlo::{
    read_samples_csv, run_range, samples_csv, summarize, Sample, Study, StudyFile, Summary, METRICS,
};
use rsmc_sim::{Error, ScenarioError};
use serde::{Deserialize, Serialize};

use crate::plot::{figure, Axis, Panel, Series, Style};
use crate::render::{render, Figure};

/// Samples per chunk: the unit of progress, of resumption and of what Ctrl-C keeps.
pub const CHUNK: u64 = 2048;

/// `K/N`: shard K (1-based) of N.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// This shard, 1 … n.
    pub k: u64,
    /// Shards in all.
    pub n: u64,
}

impl std::str::FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let (k, n) = s
            .split_once('/')
            .ok_or_else(|| format!("--shard {s}: expected K/N, e.g. 2/4"))?;
        let k: u64 = k
            .trim()
            .parse()
            .map_err(|_| format!("--shard {s}: K must be a whole number"))?;
        let n: u64 = n
            .trim()
            .parse()
            .map_err(|_| format!("--shard {s}: N must be a whole number"))?;
        if n == 0 || k == 0 || k > n {
            return Err(format!("--shard {s}: must have 1 <= K <= N"));
        }
        Ok(Shard { k, n })
    }
}

impl Shard {
    /// The sample indices of this shard: contiguous, the same split for any run.
    pub fn range(&self, samples: u64) -> std::ops::Range<u64> {
        let lo = (self.k - 1) as u128 * samples as u128 / self.n as u128;
        let hi = self.k as u128 * samples as u128 / self.n as u128;
        lo as u64..hi as u64
    }
}

/// What `shard.json` records.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct ShardInfo {
    shard: Shard,
    first: u64,
    end: u64,
}

/// The outcome of a study command.
pub struct McOutcome {
    /// The summary (whole studies and merges).
    pub summary: Option<Summary>,
    /// Samples written.
    pub samples: usize,
    /// Stopped on Ctrl-C (the finished chunks are kept; the same command resumes).
    pub interrupted: bool,
}

fn study_toml(study: &Study) -> Result<(String, String), Error> {
    let mut file = study.file.clone();
    file.scenario = "base.toml".into();
    file.set.clear();
    Ok((file.to_toml()?, study.base.to_toml()))
}

/// `rsmc montecarlo STUDY [--samples N] [--seed S] [--shard K/N] --out DIR`.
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
        if n == 0 || n > 100_000_000 {
            return Err(Error::Scenario(ScenarioError::at_path(
                "--samples",
                format!("= {n}: must be in 1..=100000000"),
            )));
        }
        study.file.samples = n;
    }
    if let Some(s) = seed {
        study.file.seed = s;
    }
    let (study_text, base_text) = study_toml(&study)?;
    // from here on the study is the one in study.toml (merges read that one)
    study.file.scenario = "base.toml".into();
    study.file.set.clear();
    let shard_text = shard
        .map(|s| format!("{}/{}", s.k, s.n))
        .unwrap_or_default();
    let key = format!("{study_text}\n{base_text}\n{shard_text}");
    let mut dir = ResultDir::create_or_resume(out, force, "montecarlo", &key)?;
    dir.write("study.toml", study_text.as_bytes())?;
    dir.write("base.toml", base_text.as_bytes())?;
    let range = shard
        .map(|s| s.range(study.file.samples))
        .unwrap_or(0..study.file.samples);
    let done: std::collections::BTreeSet<String> =
        dir.units().iter().map(|u| u.name.clone()).collect();
    let bar = crate::progress(range.end - range.start, "samples");
    let mut interrupted = false;
    let mut start = range.start;
    while start < range.end {
        let end = (start + CHUNK).min(range.end);
        let unit = format!("{start:010}");
        if done.contains(&unit) {
            bar.inc(end - start);
            start = end;
            continue;
        }
        if crate::interrupt::stopped() {
            interrupted = true;
            break;
        }
        let chunk = run_range(&study, start..end, crate::interrupt::token());
        if crate::interrupt::stopped()
            || chunk
                .iter()
                .any(|s| s.status == rsmc_sim::RunStatus::Interrupted)
        {
            interrupted = true;
            break;
        }
        dir.write(
            format!("parts/{unit}.csv"),
            samples_csv(&study, &chunk).as_bytes(),
        )?;
        dir.record(&unit, "completed")?;
        bar.inc(end - start);
        start = end;
    }
    bar.finish_and_clear();
    if interrupted {
        dir.finish(true)?;
        return Ok(McOutcome {
            summary: None,
            samples: 0,
            interrupted: true,
        });
    }
    // every chunk is on disk: join them, in order
    let mut all = Vec::with_capacity((range.end - range.start) as usize);
    let mut s = range.start;
    while s < range.end {
        let p = dir.path(format!("parts/{s:010}.csv"));
        let text = std::fs::read_to_string(&p).map_err(|e| Error::io(&p, e))?;
        all.extend(read_samples_csv(&study, &text, &p.display().to_string())?);
        s = (s + CHUNK).min(range.end);
    }
    let n = all.len();
    let summary = match shard {
        Some(sh) => {
            dir.write("samples.csv", samples_csv(&study, &all).as_bytes())?;
            let info = ShardInfo {
                shard: sh,
                first: range.start,
                end: range.end,
            };
            let text = serde_json::to_string_pretty(&info)
                .map_err(|e| Error::internal("shard.json", e))?;
            dir.write("shard.json", text.as_bytes())?;
            None
        }
        None => Some(write_outputs(&mut dir, &study, &all)?),
    };
    let _ = std::fs::remove_dir_all(dir.path("parts"));
    let stopped = crate::interrupt::stopped();
    dir.finish(stopped)?;
    Ok(McOutcome {
        summary,
        samples: n,
        interrupted: stopped,
    })
}

/// `rsmc merge SHARD_DIR... --out DIR`: the shards of one study into the files one unsharded
/// run writes.
pub fn merge(parts: &[PathBuf], out: &Path, force: bool) -> Result<McOutcome, Error> {
    let bad = |p: &Path, m: String| {
        Error::Scenario(ScenarioError {
            file: p.display().to_string(),
            line: None,
            field: String::new(),
            message: m,
        })
    };
    let read = |p: &Path| std::fs::read_to_string(p).map_err(|e| Error::io(p, e));
    let mut shards = Vec::new();
    for d in parts {
        let info: ShardInfo = serde_json::from_str(&read(&d.join("shard.json"))?)
            .map_err(|e| bad(&d.join("shard.json"), format!("not a shard's record: {e}")))?;
        shards.push((info, d.clone()));
    }
    shards.sort_by_key(|(i, _)| i.first);
    let first = &shards
        .first()
        .ok_or_else(|| bad(out, "no shard directories given".into()))?
        .1;
    let study_text = read(&first.join("study.toml"))?;
    let base_text = read(&first.join("base.toml"))?;
    let n_shards = shards[0].0.shard.n;
    let mut expect = 0;
    for (info, d) in &shards {
        if read(&d.join("study.toml"))? != study_text || read(&d.join("base.toml"))? != base_text {
            return Err(bad(d, "is a shard of another study".into()));
        }
        if info.shard.n != n_shards {
            return Err(bad(
                d,
                format!(
                    "is shard {}/{}, not of {n_shards}",
                    info.shard.k, info.shard.n
                ),
            ));
        }
        if info.first != expect {
            return Err(bad(
                d,
                format!(
                    "starts at sample {}, but the shards before end at {expect} (a shard is \
                     missing or given twice)",
                    info.first
                ),
            ));
        }
        expect = info.end;
    }
    let file = StudyFile::from_toml(&study_text, &first.join("study.toml").display().to_string())?;
    if expect != file.samples {
        return Err(bad(
            out,
            format!(
                "the shards cover samples 0..{expect} of {}: a shard is missing",
                file.samples
            ),
        ));
    }
    let study = Study::resolve(file, first, &first.join("study.toml").display().to_string())?;
    let mut all = Vec::new();
    for (_, d) in &shards {
        let p = d.join("samples.csv");
        all.extend(read_samples_csv(
            &study,
            &read(&p)?,
            &p.display().to_string(),
        )?);
    }
    let mut dir = ResultDir::create(out, force, "montecarlo")?;
    dir.write("study.toml", study_text.as_bytes())?;
    dir.write("base.toml", base_text.as_bytes())?;
    let summary = write_outputs(&mut dir, &study, &all)?;
    dir.finish(crate::interrupt::stopped())?;
    Ok(McOutcome {
        summary: Some(summary),
        samples: all.len(),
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

/// The metrics drawn as histograms and box plots: the bounded ones, then IAE and max |u|.
fn plotted(study: &Study) -> Vec<(usize, String)> {
    let mut names: Vec<String> = study.file.pass.keys().cloned().collect();
    for extra in ["iae", "max_abs_u"] {
        if !names.iter().any(|n| n == extra) {
            names.push(extra.into());
        }
    }
    names
        .into_iter()
        .filter_map(|n| METRICS.iter().position(|(m, _)| *m == n).map(|k| (k, n)))
        .collect()
}

/// A histogram as a stair-step outline of `bins` bins.
fn histogram(values: &[f64], bins: usize, label: &str, color: usize) -> Series {
    let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let mut points = Vec::new();
    if values.is_empty() || !lo.is_finite() {
        return Series {
            label: label.into(),
            points,
            color,
            style: Style::Solid,
        };
    }
    let w = if hi > lo {
        (hi - lo) / bins as f64
    } else {
        1.0
    };
    let mut counts = vec![0usize; bins];
    for v in values {
        let b = (((v - lo) / w) as usize).min(bins - 1);
        counts[b] += 1;
    }
    points.push((lo, 0.0));
    for (b, c) in counts.iter().enumerate() {
        let x0 = lo + b as f64 * w;
        points.push((x0, *c as f64));
        points.push((x0 + w, *c as f64));
    }
    points.push((lo + bins as f64 * w, 0.0));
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

/// Writes `samples.csv`, `summary.json`, `summary.md`, the figures and `report.html`.
fn write_outputs(dir: &mut ResultDir, study: &Study, samples: &[Sample]) -> Result<Summary, Error> {
    dir.write("samples.csv", samples_csv(study, samples).as_bytes())?;
    let summary = summarize(study, samples);
    let json =
        serde_json::to_string_pretty(&summary).map_err(|e| Error::internal("summary.json", e))?;
    dir.write("summary.json", (json + "\n").as_bytes())?;

    let mut figs = Vec::new();
    for (k, name) in plotted(study) {
        let values: Vec<f64> = samples
            .iter()
            .filter(|s| s.status == rsmc_sim::RunStatus::Completed)
            .map(|s| s.metrics[k])
            .filter(|x| x.is_finite())
            .collect();
        let stem = format!("hist-{name}");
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
    let panels: Vec<Panel> = plotted(study)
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
        base => &study.base.name,
        summary => minijinja::value::Serde(&summary),
        metrics => minijinja::value::Serde(summary_table(&summary)),
        sensitivity => minijinja::value::Serde(sensitivity_table(&summary)),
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
    Ok(summary)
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
    let read = |p: &Path| std::fs::read_to_string(p).map_err(|e| Error::io(p, e));
    let mut studies = Vec::new();
    for d in dirs {
        let st_path = d.join("study.toml");
        let file = StudyFile::from_toml(&read(&st_path)?, &st_path.display().to_string())?;
        let study = Study::resolve(file, d, &st_path.display().to_string())?;
        let p = d.join("samples.csv");
        let samples = read_samples_csv(&study, &read(&p)?, &p.display().to_string())?;
        let summary = summarize(&study, &samples);
        studies.push((study, summary));
    }
    let mut dir = ResultDir::create(out, force, "compare-studies")?;
    // the metrics any of them bounds, then IAE and max |u|
    let mut names: Vec<String> = Vec::new();
    for (s, _) in &studies {
        for (_, n) in plotted(s) {
            if !names.contains(&n) {
                names.push(n);
            }
        }
    }
    let panels: Vec<Panel> = names
        .iter()
        .filter_map(|name| {
            let k = METRICS.iter().position(|(m, _)| m == name)?;
            let mut series = Vec::new();
            for (i, (s, sum)) in studies.iter().enumerate() {
                series.extend(box_series(&sum.metrics[k], 2.0 * i as f64, &s.file.name, i));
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
