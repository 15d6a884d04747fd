//! Monte Carlo studies: a base scenario, distributions on parameter paths, a specification
//! to pass; samples drawn reproducibly from (seed, index) alone, so that any split of the
//! indices — threads, batches, shards on a cluster — gives the same samples and the same
//! results.
//!
//! The study file (TOML):
//!
//! ```toml
//! name = "mc-paper-rsmc"
//! scenario = "../scenarios/paper-step.toml"   # relative to the study file, or "builtin:paper-step"
//! samples = 10000
//! seed = 1
//! [set]                                        # fixed changes to the base, by path
//! duration = 5.0
//! "simulation.dt" = 1e-3
//! [vary."plant.m"]                             # one table per varied path
//! dist = "uniform"                             # uniform | log_uniform | normal | log_normal
//! low = 0.8
//! high = 2.0
//! [vary."plant.J"]
//! dist = "normal"                              # truncated to [low, high] when given
//! mean = 0.5
//! std = 0.05
//! low = 0.35
//! high = 0.65
//! [pass]                                       # metric = { max = …, min = … }
//! settling_time_s = { max = 1.5 }
//! overshoot_pct = { max = 2.0 }
//! ```
//!
//! The sensor's noise seed (and a white-noise disturbance's) is drawn per sample unless the
//! study varies or sets it. Distribution names and parameters follow the usual conventions of
//! uncertainty-quantification inputs (NASA's UQPCE and Trick MonteCarloGenerate: `uniform`
//! with bounds, `normal` with mean and standard deviation and optional truncation bounds,
//! `log_normal` by the median and the σ of the logarithm).

use std::collections::BTreeMap;
use std::path::Path;

use rand::{Rng, SeedableRng};
use rand_distr::{Distribution as _, StandardNormal};
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};

use crate::error::Error;
use crate::io::output::ResultDir;
use crate::studies::chunked::{run_chunks, Chunks, Shard, ShardInfo};

use crate::studies::requirement::{Requirement, RHO};
use crate::studies::subject::{read_requirement, run_subjects, Subject, SubjectRun};
use crate::{Cancel, RunStatus};

/// A distribution of one parameter.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "dist", rename_all = "snake_case", deny_unknown_fields)]
pub enum Distribution {
    /// Uniform on [low, high].
    Uniform {
        /// Lower bound.
        low: f64,
        /// Upper bound.
        high: f64,
    },
    /// log x uniform on [log low, log high] (for gains that span decades).
    LogUniform {
        /// Lower bound (> 0).
        low: f64,
        /// Upper bound.
        high: f64,
    },
    /// Normal, truncated to [low, high] when given (by rejection).
    Normal {
        /// Mean.
        mean: f64,
        /// Standard deviation (> 0).
        std: f64,
        /// Truncation: lower bound.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        low: Option<f64>,
        /// Truncation: upper bound.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        high: Option<f64>,
    },
    /// log x normal with the given median and σ of log x, truncated when bounds are given.
    LogNormal {
        /// Median (> 0).
        median: f64,
        /// σ of log x (> 0).
        sigma: f64,
        /// Truncation: lower bound.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        low: Option<f64>,
        /// Truncation: upper bound.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        high: Option<f64>,
    },
}

impl Distribution {
    /// The smallest and largest values it can draw.
    pub fn support(&self) -> (f64, f64) {
        match *self {
            Distribution::Uniform { low, high } | Distribution::LogUniform { low, high } => {
                (low, high)
            }
            Distribution::Normal { low, high, .. } => (
                low.unwrap_or(f64::NEG_INFINITY),
                high.unwrap_or(f64::INFINITY),
            ),
            Distribution::LogNormal { low, high, .. } => {
                (low.unwrap_or(0.0), high.unwrap_or(f64::INFINITY))
            }
        }
    }

    fn check(&self) -> Result<(), String> {
        let finite = |x: f64, what: &str| {
            if x.is_finite() {
                Ok(())
            } else {
                Err(format!("{what} = {x}: must be a finite number"))
            }
        };
        match *self {
            Distribution::Uniform { low, high } => {
                finite(low, "low")?;
                finite(high, "high")?;
                if high < low {
                    return Err(format!("high = {high}: must be >= low = {low}"));
                }
            }
            Distribution::LogUniform { low, high } => {
                finite(low, "low")?;
                finite(high, "high")?;
                if low <= 0.0 {
                    return Err(format!("low = {low}: must be > 0 for log_uniform"));
                }
                if high < low {
                    return Err(format!("high = {high}: must be >= low = {low}"));
                }
            }
            Distribution::Normal {
                mean,
                std,
                low,
                high,
            } => {
                finite(mean, "mean")?;
                if !(std > 0.0 && std.is_finite()) {
                    return Err(format!("std = {std}: must be > 0"));
                }
                truncation(low, high, mean, std)?;
            }
            Distribution::LogNormal {
                median,
                sigma,
                low,
                high,
            } => {
                if !(median > 0.0 && median.is_finite()) {
                    return Err(format!("median = {median}: must be > 0"));
                }
                if !(sigma > 0.0 && sigma.is_finite()) {
                    return Err(format!("sigma = {sigma}: must be > 0"));
                }
                truncation(low, high, median, f64::INFINITY)?;
            }
        }
        Ok(())
    }

    /// One draw.
    /// One draw.
    pub fn draw(&self, rng: &mut Pcg64Mcg) -> f64 {
        let inside = |x: f64, low: Option<f64>, high: Option<f64>| {
            low.is_none_or(|l| x >= l) && high.is_none_or(|h| x <= h)
        };
        match *self {
            Distribution::Uniform { low, high } => low + (high - low) * rng.random::<f64>(),
            Distribution::LogUniform { low, high } => {
                (low.ln() + (high.ln() - low.ln()) * rng.random::<f64>()).exp()
            }
            Distribution::Normal {
                mean,
                std,
                low,
                high,
            } => loop {
                let z: f64 = StandardNormal.sample(rng);
                let x = mean + std * z;
                if inside(x, low, high) {
                    break x;
                }
            },
            Distribution::LogNormal {
                median,
                sigma,
                low,
                high,
            } => loop {
                let z: f64 = StandardNormal.sample(rng);
                let x = median * (sigma * z).exp();
                if inside(x, low, high) {
                    break x;
                }
            },
        }
    }
}

/// Truncation bounds must leave room: within 6 σ of the centre (rejection stays cheap).
fn truncation(low: Option<f64>, high: Option<f64>, centre: f64, std: f64) -> Result<(), String> {
    if let (Some(l), Some(h)) = (low, high) {
        if h <= l {
            return Err(format!("high = {h}: must be > low = {l}"));
        }
    }
    if std.is_finite() {
        if let Some(l) = low {
            if l > centre + 6.0 * std {
                return Err(format!("low = {l}: more than 6 std above the mean"));
            }
        }
        if let Some(h) = high {
            if h < centre - 6.0 * std {
                return Err(format!("high = {h}: more than 6 std below the mean"));
            }
        }
    }
    Ok(())
}

/// A bound on one metric.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bound {
    /// The metric must be at most this.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max: Option<f64>,
    /// The metric must be at least this.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min: Option<f64>,
}

/// The study file as written.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyFile {
    /// Identifier.
    pub name: String,
    /// What the study asks.
    #[serde(default)]
    pub description: String,
    /// The base scenario: a path relative to the study file, or `builtin:NAME` for a paper
    /// scenario (`builtin:paper-step`).
    pub scenario: String,
    /// Number of samples.
    pub samples: u64,
    /// Seed of the study.
    #[serde(default)]
    pub seed: u64,
    /// Fixed changes to the base scenario by path.
    #[serde(default)]
    pub set: BTreeMap<String, toml::Value>,
    /// Distributions by path.
    #[serde(default)]
    pub vary: BTreeMap<String, Distribution>,
    /// The specification to pass, by metric.
    #[serde(default)]
    pub pass: BTreeMap<String, Bound>,
    /// A requirement in STL every sample must meet (ρ ≥ 0) besides `pass`; its robustness is
    /// the metric `rho` (docs/requirements.md).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub requirement: Option<String>,
}

impl StudyFile {
    /// As TOML text.
    pub fn to_toml(&self) -> Result<String, Error> {
        toml::to_string(self).map_err(|e| Error::internal("study.toml", e))
    }

    /// From TOML text; `file` names it in errors.
    pub fn from_toml(text: &str, file: &str) -> Result<StudyFile, Error> {
        crate::studies::parse_toml(text, file)
    }
}

/// A resolved study, ready to run.
#[derive(Clone, Debug)]
pub struct Study {
    /// The file (kept for `study.toml` beside the results and for merging shards).
    pub file: StudyFile,
    /// The base scenario (a single link or an arm) with `set` applied.
    pub base: Subject,
    /// The metrics recorded per sample, in `samples.csv` column order (the base's).
    pub metric_names: Vec<String>,
    /// Varied paths and distributions, in path order (the order of the draws).
    pub vary: Vec<(String, Distribution)>,
    /// Draw the sensor's (and a white-noise disturbance's) seed per sample.
    pub draw_seeds: bool,
    /// The file's requirement, parsed.
    pub requirement: Option<Requirement>,
}

use crate::studies::study_error;

/// The largest number of samples a study may draw.
pub const MAX_SAMPLES: u64 = 100_000_000;

/// Samples per chunk of a study run into a directory: the unit of progress, of resumption
/// and of what an interruption keeps.
pub const CHUNK: u64 = 2048;

/// Checks a sample count (`= 0: must be in 1..=100000000`).
pub(crate) fn check_samples(n: u64) -> Result<(), String> {
    if n == 0 || n > MAX_SAMPLES {
        Err(format!("= {n}: must be in 1..={MAX_SAMPLES}"))
    } else {
        Ok(())
    }
}
pub use crate::studies::{MetricFn, METRICS};

impl Study {
    /// Reads and checks a study file: the base scenario exists and parses, every path exists
    /// and applies and is a number, every distribution's support lies inside its path's range,
    /// every bounded metric exists.
    pub fn from_file(path: &Path) -> Result<Study, Error> {
        crate::studies::read_file(path, Study::resolve)
    }

    /// Checks a parsed study; `dir` resolves a relative scenario path, `name` names the file
    /// in errors.
    pub fn resolve(file: StudyFile, dir: &Path, name: &str) -> Result<Study, Error> {
        if let Err(m) = check_samples(file.samples) {
            return Err(study_error(name, "samples", m));
        }
        let mut base = Subject::load(&file.scenario, dir, name, "scenario")?;
        base.apply_set(&file.set, name, "set")?;
        let mut vary = Vec::new();
        for (p, d) in &file.vary {
            let field = format!("vary.{p}");
            if let Subject::Link(l) = &base {
                // the path exists and is a float before its distribution is read
                crate::studies::float_path(l, p, name, &field)?;
            }
            d.check().map_err(|m| study_error(name, &field, m))?;
            let (lo, hi) = d.support();
            base.check_support(p, lo, hi, name, &field)?;
            vary.push((p.clone(), d.clone()));
        }
        let requirement = read_requirement(file.requirement.as_deref(), &base, name)?;
        let mut metric_names = base.metric_names();
        if requirement.is_some() {
            metric_names.push(RHO.to_string());
        }
        for m in file.pass.keys() {
            if !metric_names.contains(m) {
                return Err(study_error(
                    name,
                    &format!("pass.{m}"),
                    format!("unknown metric; one of {}", metric_names.join(", ")),
                ));
            }
        }
        let seeds_fixed =
            file.vary.contains_key("sensor.seed") || file.set.contains_key("sensor.seed");
        Ok(Study {
            draw_seeds: !seeds_fixed,
            file,
            base,
            metric_names,
            vary,
            requirement,
        })
    }

    /// The scenario of sample `index` with its drawn values (in [`Study::vary`] order) and
    /// its noise seed; `Err` (the message) when a drawn value breaks a rule that involves
    /// another field (a drawn g_min above ĝ(0), say): that sample is recorded as invalid.
    pub fn sample(&self, index: u64) -> (Result<Subject, String>, Vec<f64>, u64) {
        let mut rng = Pcg64Mcg::seed_from_u64(mix(self.file.seed, index));
        let noise_seed = mix(self.file.seed ^ 0x5EED_5EED_5EED_5EED, index);
        let mut sc = self.base.clone();
        let values: Vec<f64> = self.vary.iter().map(|(_, d)| d.draw(&mut rng)).collect();
        // the support lies in the path's range (checked at load); what is left is a rule that
        // involves another field, checked once on the sample's values together
        let set: Vec<(&str, f64)> = self
            .vary
            .iter()
            .zip(&values)
            .map(|((p, _), &x)| (p.as_str(), x))
            .collect();
        let invalid = sc.set_floats(&set).err();
        if let Subject::Link(sc) = &mut sc {
            if self.draw_seeds {
                sc.sensor.seed = noise_seed;
                if let crate::sim::disturbance::Shape::WhiteNoise { seed, .. } = &mut sc.disturbance
                {
                    *seed = noise_seed.rotate_left(17);
                }
            }
            // samples record metrics, not traces (an arm's study run keeps none either); a
            // requirement is monitored on the base's rows
            if self.requirement.is_none() {
                sc.simulation.output_every = usize::MAX / 2;
            }
        }
        sc.set_name(format!("{}-{index}", self.file.name));
        match invalid {
            Some(e) => (Err(e), values, noise_seed),
            None => (Ok(sc), values, noise_seed),
        }
    }

    /// Does `r` meet the specification? A run that did not complete fails; so does a
    /// bounded metric that does not exist (a rise time that was never reached).
    pub fn passes(&self, r: &SubjectRun) -> bool {
        if !r.completed() {
            return false;
        }
        if self.requirement.is_some() && r.metric(RHO).is_none_or(|rho| rho.is_nan() || rho < 0.0) {
            return false;
        }
        self.file.pass.iter().all(|(name, b)| match r.metric(name) {
            Some(v) if v.is_finite() => {
                b.max.is_none_or(|m| v <= m) && b.min.is_none_or(|m| v >= m)
            }
            _ => false,
        })
    }
}

/// SplitMix64 of `seed` and `index`: independent streams per sample, whatever the split.
pub fn mix(seed: u64, index: u64) -> u64 {
    let mut z = seed
        .wrapping_add(0x9E37_79B9_7F4A_7C15)
        .wrapping_add(index.wrapping_mul(0xD1B5_4A32_D192_ED03));
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// One finished sample.
#[derive(Clone, Debug, PartialEq)]
pub struct Sample {
    /// Index in the study.
    pub index: u64,
    /// The sensor's noise seed of this sample.
    pub seed: u64,
    /// Drawn values, in [`Study::vary`] order.
    pub values: Vec<f64>,
    /// completed | failed | interrupted.
    pub status: RunStatus,
    /// Met the specification.
    pub passed: bool,
    /// Metric values in [`Study::metric_names`] order (NaN where absent).
    pub metrics: Vec<f64>,
    /// The failure, if any.
    pub failure: String,
}

impl Sample {
    fn of(index: u64, seed: u64, values: Vec<f64>, study: &Study, r: &SubjectRun) -> Self {
        Sample {
            index,
            seed,
            values,
            status: r.status(),
            passed: study.passes(r),
            metrics: study
                .metric_names
                .iter()
                .map(|m| r.metric(m).unwrap_or(f64::NAN))
                .collect(),
            failure: r.failure_note(),
        }
    }
}

/// Runs the samples `range` of `study` on the batched engine over every core (rayon), in
/// index order. Interrupted samples are returned as such.
pub fn run_range(study: &Study, range: std::ops::Range<u64>, cancel: &Cancel) -> Vec<Sample> {
    use rayon::prelude::*;
    let indices: Vec<u64> = range.collect();
    indices
        .par_chunks(crate::batch::chunk_len(
            indices.len(),
            rayon::current_num_threads(),
            study.base.f32_lanes(),
        ))
        .flat_map_iter(|chunk| {
            if cancel.is_cancelled() {
                // stopping: the chunks not yet started are neither drawn nor run, and say so
                return chunk
                    .iter()
                    .map(|&i| Sample {
                        index: i,
                        seed: 0,
                        values: vec![f64::NAN; study.vary.len()],
                        status: RunStatus::Interrupted,
                        passed: false,
                        metrics: vec![f64::NAN; study.metric_names.len()],
                        failure: "interrupted before it was drawn".into(),
                    })
                    .collect::<Vec<_>>();
            }
            let mut drawn = Vec::with_capacity(chunk.len());
            let mut scs = Vec::with_capacity(chunk.len());
            for &i in chunk {
                let (s, values, seed) = study.sample(i);
                drawn.push((i, values, seed));
                scs.push(s);
            }
            let results = run_subjects(scs, study.requirement.as_ref(), cancel);
            drawn
                .into_iter()
                .zip(results)
                .map(|((i, values, seed), r)| match r {
                    Ok(r) => Sample::of(i, seed, values, study, &r),
                    Err(why) => Sample {
                        index: i,
                        seed,
                        values,
                        status: RunStatus::Invalid,
                        passed: false,
                        metrics: vec![f64::NAN; study.metric_names.len()],
                        failure: why,
                    },
                })
                .collect::<Vec<_>>()
        })
        .collect()
}

// ---------------------------------------------------------------- samples.csv

fn num(x: f64) -> String {
    if x.is_nan() {
        String::new()
    } else {
        format!("{x:e}")
    }
}

/// The header of `samples.csv`.
pub(crate) fn csv_header(study: &Study) -> Vec<String> {
    let mut h = vec!["index".to_string(), "seed".to_string()];
    h.extend(study.vary.iter().map(|(p, _)| p.clone()));
    h.extend(["status".to_string(), "passed".to_string()]);
    h.extend(study.metric_names.iter().cloned());
    h.push("failure".into());
    h
}

/// Samples a piece of `samples.csv` formats on one core.
const CSV_PIECE: usize = 256;

/// `samples.csv`: one row per sample with its index, seed and drawn values, full precision
/// (every number reads back to the same bits). The rows are formatted in pieces over the
/// cores — the shortest round-trip digits of ~20 floats a sample were most of a study's
/// serial time after its runs, done once per chunk and once more for the whole file — and
/// joined in order, which is the text of one writer ([`crate::io::report::csv_records`]).
pub fn samples_csv(study: &Study, samples: &[Sample]) -> String {
    use rayon::prelude::*;
    let pieces: Vec<String> = samples
        .par_chunks(CSV_PIECE)
        .map(|piece| {
            let rows: Vec<Vec<String>> = piece.iter().map(sample_fields).collect();
            crate::io::report::csv_records(&rows)
        })
        .collect();
    let mut text = header_line(study);
    text.reserve(pieces.iter().map(String::len).sum());
    for p in &pieces {
        text.push_str(p);
    }
    text
}

/// `samples.csv` from the texts of its chunks (each [`samples_csv`] of a chunk, in order):
/// the header once, then each chunk's rows — the bytes `samples_csv` of all the samples
/// gives, without formatting every float a second time. `None` if a text does not start
/// with the header.
fn joined_parts(study: &Study, texts: &[String]) -> Option<String> {
    let head = header_line(study);
    let mut text = String::with_capacity(texts.iter().map(String::len).sum());
    text.push_str(&head);
    for t in texts {
        text.push_str(t.strip_prefix(head.as_str())?);
    }
    Some(text)
}

/// `samples.csv`'s header as CSV text, its line ending included.
fn header_line(study: &Study) -> String {
    crate::io::report::csv_records(&[csv_header(study)])
}

/// The fields of one sample's row of `samples.csv`, in [`csv_header`]'s order.
fn sample_fields(s: &Sample) -> Vec<String> {
    let mut r = vec![s.index.to_string(), s.seed.to_string()];
    r.extend(s.values.iter().map(|x| num(*x)));
    r.push(s.status.name().to_string());
    r.push(s.passed.to_string());
    r.extend(s.metrics.iter().map(|x| num(*x)));
    r.push(s.failure.clone());
    r
}

/// Reads `samples.csv` back (for merging shards and resuming).
pub fn read_samples_csv(study: &Study, text: &str, file: &str) -> Result<Vec<Sample>, Error> {
    let records = crate::studies::csv_records(
        text,
        file,
        &csv_header(study),
        "the columns are not those of this study (another study's samples?)",
    )?;
    let nv = study.vary.len();
    let nm = study.metric_names.len();
    let mut out = Vec::new();
    for (line, rec) in records {
        let f = |k: usize| crate::studies::number_cell(&rec, k, file, line);
        let int = |k: usize| -> Result<u64, Error> {
            rec[k].parse::<u64>().map_err(|_| {
                crate::studies::line_error(
                    file,
                    line,
                    format!("column {}: `{}` is not an index", k + 1, &rec[k]),
                )
            })
        };
        out.push(Sample {
            index: int(0)?,
            seed: int(1)?,
            values: (0..nv).map(|k| f(2 + k)).collect::<Result<_, _>>()?,
            status: crate::studies::status_cell(&rec, 2 + nv, file, line)?,
            passed: &rec[3 + nv] == "true",
            metrics: (0..nm).map(|k| f(4 + nv + k)).collect::<Result<_, _>>()?,
            failure: rec[4 + nv + nm].to_string(),
        });
    }
    Ok(out)
}

// ---------------------------------------------------------------- summary

/// Percentiles and moments of one metric over the completed samples.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MetricSummary {
    /// Metric name.
    pub metric: String,
    /// Samples with a value.
    pub n: usize,
    /// Smallest.
    pub min: f64,
    /// 5th percentile.
    pub p5: f64,
    /// 25th percentile.
    pub p25: f64,
    /// Median.
    pub p50: f64,
    /// 75th percentile.
    pub p75: f64,
    /// 95th percentile.
    pub p95: f64,
    /// Largest.
    pub max: f64,
    /// Mean.
    pub mean: f64,
}

/// How one varied parameter relates to failing the specification.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Sensitivity {
    /// The path.
    pub path: String,
    /// Pearson correlation of the value with failing (1 = fail, 0 = pass); NaN when every
    /// sample passed or every sample failed.
    pub correlation_with_failure: f64,
    /// Mean value over the passing samples.
    pub mean_when_passed: f64,
    /// Mean value over the failing samples.
    pub mean_when_failed: f64,
}

/// The study's summary (`summary.json`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    /// Study name.
    pub study: String,
    /// Samples.
    pub samples: usize,
    /// Completed runs.
    pub completed: usize,
    /// Runs that failed numerically.
    pub failed: usize,
    /// Samples whose drawn values broke a rule.
    pub invalid: usize,
    /// Samples that met the specification.
    pub passed: usize,
    /// passed / samples.
    pub pass_rate: f64,
    /// Wilson score interval of the pass rate at 95 %.
    pub pass_rate_ci95: [f64; 2],
    /// The specification, as text.
    pub spec: Vec<String>,
    /// Per-metric percentiles.
    pub metrics: Vec<MetricSummary>,
    /// Which parameters the failures go with.
    pub sensitivity: Vec<Sensitivity>,
    /// With a requirement: the sample of the lowest robustness (a failed run's is −∞).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub worst: Option<Worst>,
}

/// The sample of a study's lowest robustness.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Worst {
    /// Its index (`rsmc montecarlo … --sample INDEX` reruns it… see docs/requirements.md).
    pub index: u64,
    /// Its robustness.
    pub rho: f64,
    /// Its drawn values by path.
    pub values: BTreeMap<String, f64>,
}

/// The p-th percentile (0–100) of sorted `v` by linear interpolation between order statistics
/// (numpy's default).
pub fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let pos = p / 100.0 * (sorted.len() - 1) as f64;
    let lo = pos.floor() as usize;
    let hi = pos.ceil() as usize;
    sorted[lo] + (sorted[hi] - sorted[lo]) * (pos - lo as f64)
}

/// The Wilson score interval for `k` successes of `n` at z = 1.96.
pub fn wilson(k: usize, n: usize) -> [f64; 2] {
    if n == 0 {
        return [f64::NAN, f64::NAN];
    }
    let z = 1.959_963_984_540_054;
    let (n, p) = (n as f64, k as f64 / n as f64);
    let denom = 1.0 + z * z / n;
    let centre = (p + z * z / (2.0 * n)) / denom;
    let half = z * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt() / denom;
    [(centre - half).max(0.0), (centre + half).min(1.0)]
}

fn pearson(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len() as f64;
    if x.is_empty() {
        return f64::NAN;
    }
    let mx = x.iter().sum::<f64>() / n;
    let my = y.iter().sum::<f64>() / n;
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (a, b) in x.iter().zip(y) {
        sxy += (a - mx) * (b - my);
        sxx += (a - mx) * (a - mx);
        syy += (b - my) * (b - my);
    }
    if sxx == 0.0 || syy == 0.0 {
        f64::NAN
    } else {
        sxy / (sxx * syy).sqrt()
    }
}

/// The sample of the lowest robustness, when the study has a requirement.
fn worst_of(study: &Study, samples: &[Sample]) -> Option<Worst> {
    let k = study.metric_names.iter().position(|m| m == RHO)?;
    let s = samples
        .iter()
        .filter(|s| !s.metrics[k].is_nan())
        .min_by(|a, b| a.metrics[k].total_cmp(&b.metrics[k]))?;
    Some(Worst {
        index: s.index,
        rho: s.metrics[k],
        values: study
            .vary
            .iter()
            .map(|(p, _)| p.clone())
            .zip(s.values.iter().copied())
            .collect(),
    })
}

/// The summary of `samples`.
pub fn summarize(study: &Study, samples: &[Sample]) -> Summary {
    let n = samples.len();
    let count = |s: RunStatus| samples.iter().filter(|x| x.status == s).count();
    let passed = samples.iter().filter(|s| s.passed).count();
    let metrics = study
        .metric_names
        .iter()
        .enumerate()
        .map(|(k, name)| {
            let mut v: Vec<f64> = samples
                .iter()
                .filter(|s| s.status == RunStatus::Completed)
                .map(|s| s.metrics[k])
                .filter(|x| x.is_finite())
                .collect();
            v.sort_by(f64::total_cmp);
            MetricSummary {
                metric: name.to_string(),
                n: v.len(),
                min: v.first().copied().unwrap_or(f64::NAN),
                p5: percentile(&v, 5.0),
                p25: percentile(&v, 25.0),
                p50: percentile(&v, 50.0),
                p75: percentile(&v, 75.0),
                p95: percentile(&v, 95.0),
                max: v.last().copied().unwrap_or(f64::NAN),
                mean: if v.is_empty() {
                    f64::NAN
                } else {
                    v.iter().sum::<f64>() / v.len() as f64
                },
            }
        })
        .collect();
    let fail: Vec<f64> = samples.iter().map(|s| (!s.passed) as u8 as f64).collect();
    let sensitivity = study
        .vary
        .iter()
        .enumerate()
        .map(|(k, (p, _))| {
            let x: Vec<f64> = samples.iter().map(|s| s.values[k]).collect();
            let mean_of = |want: bool| {
                let v: Vec<f64> = samples
                    .iter()
                    .filter(|s| s.passed == want)
                    .map(|s| s.values[k])
                    .collect();
                if v.is_empty() {
                    f64::NAN
                } else {
                    v.iter().sum::<f64>() / v.len() as f64
                }
            };
            Sensitivity {
                path: p.clone(),
                correlation_with_failure: pearson(&x, &fail),
                mean_when_passed: mean_of(true),
                mean_when_failed: mean_of(false),
            }
        })
        .collect();
    Summary {
        study: study.file.name.clone(),
        samples: n,
        completed: count(RunStatus::Completed),
        failed: count(RunStatus::Failed),
        invalid: count(RunStatus::Invalid),
        passed,
        pass_rate: if n == 0 {
            f64::NAN
        } else {
            passed as f64 / n as f64
        },
        pass_rate_ci95: wilson(passed, n),
        spec: study
            .file
            .pass
            .iter()
            .map(|(m, b)| match (b.min, b.max) {
                (Some(lo), Some(hi)) => format!("{lo} <= {m} <= {hi}"),
                (None, Some(hi)) => format!("{m} <= {hi}"),
                (Some(lo), None) => format!("{m} >= {lo}"),
                (None, None) => format!("{m} exists"),
            })
            .chain(
                study
                    .file
                    .requirement
                    .iter()
                    .map(|r| format!("{r}  (rho >= 0)")),
            )
            .collect(),
        metrics,
        sensitivity,
        worst: worst_of(study, samples),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_and_wilson_by_hand() {
        let v = [1.0, 2.0, 3.0, 4.0, 5.0];
        assert_eq!(percentile(&v, 50.0), 3.0);
        assert_eq!(percentile(&v, 25.0), 2.0);
        assert_eq!(percentile(&v, 90.0), 4.6);
        // Wilson interval for 8 of 10 at 95 %: [0.4902, 0.9433] (textbook value)
        let [lo, hi] = wilson(8, 10);
        assert!(
            (lo - 0.4902).abs() < 1e-4 && (hi - 0.9433).abs() < 1e-4,
            "{lo} {hi}"
        );
        assert!((pearson(&[1.0, 2.0, 3.0], &[2.0, 4.0, 6.0]) - 1.0).abs() < 1e-15);
    }

    /// 600 made-up samples of mc-rsmc's shape (three of `samples_csv`'s pieces and part of a
    /// fourth): full-precision floats, NaN, and failures that need quoting.
    fn made_up_samples() -> (Study, Vec<Sample>) {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../studies/mc-rsmc.toml");
        let study = Study::from_file(Path::new(path)).unwrap();
        let mut rng = Pcg64Mcg::seed_from_u64(7);
        let samples = (0..600u64)
            .map(|i| Sample {
                index: i,
                seed: rng.random(),
                values: (0..study.vary.len()).map(|_| rng.random::<f64>()).collect(),
                status: if i % 97 == 3 {
                    RunStatus::Failed
                } else {
                    RunStatus::Completed
                },
                passed: i % 3 == 0,
                metrics: (0..study.metric_names.len())
                    .map(|k| {
                        if (i + k as u64) % 41 == 0 {
                            f64::NAN
                        } else {
                            rng.random::<f64>() * 1e-7
                        }
                    })
                    .collect(),
                failure: ["", "|q| = 1e3, exceeded", "say \"no\"", "two\nlines"][(i % 4) as usize]
                    .into(),
            })
            .collect();
        (study, samples)
    }

    #[test]
    fn samples_csv_in_pieces_is_one_writers_text() {
        let (study, samples) = made_up_samples();
        // the text one csv writer gives of the header and every row
        let header = csv_header(&study);
        let mut w = csv::Writer::from_writer(Vec::new());
        w.write_record(&header).unwrap();
        for s in &samples {
            w.write_record(sample_fields(s)).unwrap();
        }
        let one = String::from_utf8(w.into_inner().unwrap()).unwrap();
        assert_eq!(samples_csv(&study, &samples), one);
        // and read back, the same samples (NaN as NaN)
        let back = read_samples_csv(&study, &one, "samples.csv").unwrap();
        assert_eq!(samples_csv(&study, &back), one);
    }

    #[test]
    fn the_parts_joined_are_samples_csv_of_all() {
        let (study, samples) = made_up_samples();
        let texts: Vec<String> = [0..100, 100..356, 356..357, 357..600]
            .into_iter()
            .map(|r| samples_csv(&study, &samples[r]))
            .collect();
        assert_eq!(
            joined_parts(&study, &texts).as_deref(),
            Some(samples_csv(&study, &samples).as_str())
        );
        assert_eq!(joined_parts(&study, &[]).unwrap(), samples_csv(&study, &[]));
        // a text that does not start with this study's header is not joined
        let foreign = texts[1].replacen("index", "indices", 1);
        assert_eq!(joined_parts(&study, &[texts[0].clone(), foreign]), None);
    }

    #[test]
    fn mixing_gives_distinct_streams() {
        let a: Vec<u64> = (0..1000).map(|i| mix(1, i)).collect();
        let mut b = a.clone();
        b.sort();
        b.dedup();
        assert_eq!(a.len(), b.len());
        assert_ne!(mix(1, 0), mix(2, 0));
    }
}

// ---------------------------------------------------------------- a study in a directory

/// What [`run_in_dir`] and [`merge_dirs`] produced.
#[derive(Debug)]
pub struct DirRun {
    /// Every sample of the range, in index order (empty when interrupted).
    pub samples: Vec<Sample>,
    /// The summary (whole studies and merges; not a shard's).
    pub summary: Option<Summary>,
    /// Stopped by the cancel token; the finished chunks are kept and the same call resumes.
    pub interrupted: bool,
}

/// The study as it is written into its directory: `study.toml` (with `scenario = "base.toml"`
/// and no `set`, every change applied) and `base.toml`.
fn as_written(study: &Study) -> Result<(String, String), Error> {
    let mut file = study.file.clone();
    file.scenario = "base.toml".into();
    file.set.clear();
    Ok((file.to_toml()?, study.base.to_toml()))
}

/// A Monte Carlo study run into `out`, resumable: `study.toml`, `base.toml`, the chunks in
/// `parts/` as they finish (recorded in the manifest), then `samples.csv` and either
/// `summary.json` (a whole study) or `shard.json` (one shard of several). The directory is
/// reused only by the same study (and shard); `force` starts afresh. The result directory is
/// returned open, for the caller to add its figures and [`ResultDir::finish`] it, with the
/// study as written there (its scenario `base.toml`).
pub fn run_in_dir(
    mut study: Study,
    shard: Option<Shard>,
    out: &Path,
    force: bool,
    cancel: &Cancel,
    progress: &dyn Fn(u64, u64),
) -> Result<(ResultDir, Study, DirRun), Error> {
    let (study_text, base_text) = as_written(&study)?;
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
    let total = range.end - range.start;
    let chunks = Chunks {
        size: CHUNK,
        digits: 10,
        run: &|r| run_range(&study, r, cancel),
        finished: &|s: &Sample| s.status != RunStatus::Interrupted,
        write: &|xs| samples_csv(&study, xs),
        read: &|text, file| read_samples_csv(&study, text, file),
    };
    let done = run_chunks(&mut dir, range.clone(), &chunks, cancel, &|k| {
        progress(k, total)
    })?;
    if done.interrupted {
        return Ok((
            dir,
            study,
            DirRun {
                samples: Vec::new(),
                summary: None,
                interrupted: true,
            },
        ));
    }
    let all = done.results;
    let text = joined_parts(&study, &done.texts).unwrap_or_else(|| samples_csv(&study, &all));
    dir.write("samples.csv", text.as_bytes())?;
    let summary = match shard {
        Some(sh) => {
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
        None => Some(write_summary(&dir, &study, &all)?),
    };
    let _ = std::fs::remove_dir_all(dir.path("parts"));
    let interrupted = cancel.is_cancelled();
    Ok((
        dir,
        study,
        DirRun {
            samples: all,
            summary,
            interrupted,
        },
    ))
}

/// `summary.json` of `samples`.
fn write_summary(dir: &ResultDir, study: &Study, samples: &[Sample]) -> Result<Summary, Error> {
    let summary = summarize(study, samples);
    let json =
        serde_json::to_string_pretty(&summary).map_err(|e| Error::internal("summary.json", e))?;
    dir.write("summary.json", (json + "\n").as_bytes())?;
    Ok(summary)
}

/// A finished study directory read back: the study (its `study.toml` and `base.toml`) and its
/// samples.
pub fn read_dir(d: &Path) -> Result<(Study, Vec<Sample>), Error> {
    let read = |p: &Path| std::fs::read_to_string(p).map_err(|e| Error::io(p, e));
    let st_path = d.join("study.toml");
    let file = StudyFile::from_toml(&read(&st_path)?, &st_path.display().to_string())?;
    let study = Study::resolve(file, d, &st_path.display().to_string())?;
    let p = d.join("samples.csv");
    let samples = read_samples_csv(&study, &read(&p)?, &p.display().to_string())?;
    Ok((study, samples))
}

/// The shards of one study (directories [`run_in_dir`] wrote with a shard) joined into `out`:
/// exactly the `study.toml`, `base.toml`, `samples.csv` and `summary.json` of one unsharded
/// run. Refuses shards of different studies, of different splits, and a missing or repeated
/// shard. The directory is returned open, as by [`run_in_dir`].
pub fn merge_dirs(
    parts: &[std::path::PathBuf],
    out: &Path,
    force: bool,
) -> Result<(ResultDir, Study, DirRun), Error> {
    let bad = |p: &Path, m: String| {
        Error::Scenario(crate::ScenarioError {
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
    let dir = ResultDir::create(out, force, "montecarlo")?;
    dir.write("study.toml", study_text.as_bytes())?;
    dir.write("base.toml", base_text.as_bytes())?;
    dir.write("samples.csv", samples_csv(&study, &all).as_bytes())?;
    let summary = write_summary(&dir, &study, &all)?;
    Ok((
        dir,
        study,
        DirRun {
            samples: all,
            summary: Some(summary),
            interrupted: false,
        },
    ))
}

/// A histogram of `values` in `bins` equal bins over their range: (lowest edge, bin width,
/// counts). Empty counts for no finite value.
pub fn histogram(values: &[f64], bins: usize) -> (f64, f64, Vec<usize>) {
    let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if values.is_empty() || !lo.is_finite() || bins == 0 {
        return (0.0, 0.0, Vec::new());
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
    (lo, w, counts)
}

impl Study {
    /// The metrics a report plots for this study: the bounded ones, then IAE and max |u|, as
    /// (index into [`Study::metric_names`], name).
    pub fn plotted_metrics(&self) -> Vec<(usize, String)> {
        let mut names: Vec<String> = self.file.pass.keys().cloned().collect();
        if self.requirement.is_some() {
            names.insert(0, RHO.to_string());
        }
        for extra in self.base.headline_metrics() {
            if !names.iter().any(|n| n == extra) {
                names.push(extra.into());
            }
        }
        names
            .into_iter()
            .filter_map(|n| {
                self.metric_names
                    .iter()
                    .position(|m| *m == n)
                    .map(|k| (k, n))
            })
            .collect()
    }

    /// Sets the number of samples (`--samples`, Python's `samples=`), checked as in the file.
    pub fn set_samples(&mut self, n: u64) -> Result<(), Error> {
        check_samples(n)
            .map_err(|m| Error::Scenario(crate::ScenarioError::at_path("samples", m)))?;
        self.file.samples = n;
        Ok(())
    }
}
