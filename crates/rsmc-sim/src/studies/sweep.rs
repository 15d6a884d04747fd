//! Sweeps: a grid over one or two parameter paths, across named cases (a payload, a
//! disturbance, sine tracking …), each point one run of the base scenario with the case's and
//! the point's values set.
//!
//! ```toml
//! name = "nodes"
//! scenario = "builtin:paper-sine"
//! metrics = ["iae", "rms_f_error", "g_floor_fraction"]
//!
//! [[case]]
//! name = "nominal"
//!
//! [[case]]
//! name = "payload"
//! set = { "plant.m" = 2.0 }
//!
//! [[case]]
//! name = "step"
//! scenario = "builtin:paper-step"   # a case may bring its own base
//!
//! [[axis]]
//! path = "controller.rbf.nodes"
//! values = [3, 5, 7, 9, 11, 13, 15, 21]
//! # or: from = 0.5, to = 50, steps = 20, scale = "log"
//! ```
//!
//! Points run on the batched engine where it covers them, on the scalar engine otherwise and
//! whenever a requested metric needs the trace (the estimation errors); every core, in a fixed
//! order, so a sweep gives the same bits on any machine and thread count.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::Error;
use crate::io::output::ResultDir;
use crate::io::report::exact;
use crate::studies::chunked::{run_chunks, Chunks};
use crate::studies::requirement::{Requirement, RHO};
use crate::studies::subject::{read_requirement, run_subjects, Subject, SubjectRun};
use crate::studies::{self, study_error};
use crate::{Cancel, RunStatus, Value};

/// Spacing of a generated axis.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Scale {
    /// Evenly spaced.
    #[default]
    Linear,
    /// Evenly spaced in log10 (gains that span decades).
    Log,
}

/// One axis as written: explicit `values`, or `from`/`to`/`steps` with a `scale`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AxisFile {
    /// The parameter path.
    pub path: String,
    /// Explicit values (numbers, flags or names).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub values: Vec<toml::Value>,
    /// First value of a generated axis.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub from: Option<f64>,
    /// Last value of a generated axis.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub to: Option<f64>,
    /// Number of values of a generated axis (2 … 1000).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub steps: Option<usize>,
    /// Spacing of a generated axis.
    #[serde(default)]
    pub scale: Scale,
}

/// A named case: changes to the base scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseFile {
    /// Name (a table column, a line in the plots).
    pub name: String,
    /// Its own base scenario (default: the sweep's), with the sweep's `set` applied first.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scenario: Option<String>,
    /// Changes by path.
    #[serde(default)]
    pub set: BTreeMap<String, toml::Value>,
}

/// The sweep file as written.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepFile {
    /// Identifier.
    pub name: String,
    /// What the sweep asks.
    #[serde(default)]
    pub description: String,
    /// The base scenario: a path relative to the file, or `builtin:NAME`.
    pub scenario: String,
    /// Fixed changes to the base by path.
    #[serde(default)]
    pub set: BTreeMap<String, toml::Value>,
    /// Named cases (none: one case, `base`).
    #[serde(default)]
    pub case: Vec<CaseFile>,
    /// One or two axes.
    pub axis: Vec<AxisFile>,
    /// Metrics to report (default: IAE, overshoot, settling time, TV(u)).
    #[serde(default)]
    pub metrics: Vec<String>,
    /// A requirement in STL; its robustness `rho` is reported at every point
    /// (docs/requirements.md).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub requirement: Option<String>,
}

/// A resolved axis.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    /// The parameter path.
    pub path: String,
    /// The values.
    pub values: Vec<Value>,
    /// Drawn on a log scale.
    pub log: bool,
}

impl Axis {
    /// The values as numbers for plotting (flags 0/1, names by position).
    pub fn numeric(&self) -> Vec<f64> {
        self.values
            .iter()
            .enumerate()
            .map(|(i, v)| match v {
                Value::Float(x) => *x,
                Value::Int(x) => *x as f64,
                Value::Bool(b) => *b as u8 as f64,
                Value::Choice(_) => i as f64,
            })
            .collect()
    }

    /// The values as written in tables and CSV.
    pub fn labels(&self) -> Vec<String> {
        self.values
            .iter()
            .map(|v| match v {
                Value::Float(x) => exact(*x),
                Value::Choice(s) => s.clone(),
                other => other.to_string(),
            })
            .collect()
    }
}

/// A resolved sweep, ready to run.
#[derive(Clone, Debug)]
pub struct Sweep {
    /// The file (written beside the results).
    pub file: SweepFile,
    /// Cases with their scenarios (base, `set`, the case's changes): all single links or all
    /// arms (of one joint count), so that they share the metrics.
    pub cases: Vec<(String, Subject)>,
    /// One or two axes.
    pub axes: Vec<Axis>,
    /// The metrics reported.
    pub metrics: Vec<String>,
    /// Points run on the scalar engine with a trace (a metric needs it).
    pub trace: bool,
    /// The file's requirement, parsed.
    pub requirement: Option<Requirement>,
}

/// The default metrics.
pub const DEFAULT_METRICS: [&str; 4] = [
    "iae",
    "overshoot_pct",
    "settling_time_s",
    "u_total_variation_per_s",
];

/// The default metrics of an arm sweep.
pub const DEFAULT_ARM_METRICS: [&str; 4] = ["iae_sum", "max_e_tail", "max_u", "tv_u_sum"];

/// At most this many points in one sweep.
pub const MAX_POINTS: usize = 1_000_000;

/// One point's outcome.
#[derive(Clone, Debug, PartialEq)]
pub struct PointResult {
    /// The case's index.
    pub case: usize,
    /// Index along each axis.
    pub at: Vec<usize>,
    /// completed | failed | interrupted | invalid.
    pub status: RunStatus,
    /// The metrics in [`Sweep::metrics`] order (NaN where absent).
    pub metrics: Vec<f64>,
    /// Why it failed or was invalid.
    pub failure: String,
}

fn resolve_axis(a: &AxisFile, k: usize, name: &str) -> Result<Axis, Error> {
    let field = format!("axis[{k}]");
    let generated = a.from.is_some() || a.to.is_some() || a.steps.is_some();
    let values: Vec<Value> = match (a.values.is_empty(), generated) {
        (false, true) => {
            return Err(study_error(
                name,
                &field,
                "give either values or from/to/steps, not both",
            ))
        }
        (true, false) => {
            return Err(study_error(
                name,
                &field,
                "no values: give values = [...] or from, to and steps",
            ))
        }
        (false, false) => a
            .values
            .iter()
            .enumerate()
            .map(|(i, v)| {
                studies::value_for(&a.path, v)
                    .map_err(|m| study_error(name, &format!("{field}.values[{i}]"), m))
            })
            .collect::<Result<_, _>>()?,
        (true, true) => {
            let (Some(from), Some(to), Some(steps)) = (a.from, a.to, a.steps) else {
                return Err(study_error(
                    name,
                    &field,
                    "a generated axis needs all of from, to and steps",
                ));
            };
            if !(2..=1000).contains(&steps) {
                return Err(study_error(
                    name,
                    &format!("{field}.steps"),
                    format!("= {steps}: must be in 2..=1000"),
                ));
            }
            if !(from.is_finite() && to.is_finite()) || from == to {
                return Err(study_error(
                    name,
                    &field,
                    format!("from = {from}, to = {to}: must be two different finite numbers"),
                ));
            }
            if a.scale == Scale::Log && !(from > 0.0 && to > 0.0) {
                return Err(study_error(
                    name,
                    &field,
                    format!("from = {from}, to = {to}: a log scale needs both > 0"),
                ));
            }
            (0..steps)
                .map(|i| {
                    let f = i as f64 / (steps - 1) as f64;
                    Value::Float(match a.scale {
                        Scale::Linear => from + (to - from) * f,
                        Scale::Log => 10f64.powf(from.log10() + (to.log10() - from.log10()) * f),
                    })
                })
                .collect()
        }
    };
    if values.len() > 1000 {
        return Err(study_error(
            name,
            &format!("{field}.values"),
            format!("{} values: at most 1000 per axis", values.len()),
        ));
    }
    Ok(Axis {
        path: a.path.clone(),
        values,
        log: a.scale == Scale::Log,
    })
}

impl Sweep {
    /// Reads and checks a sweep file.
    pub fn from_file(path: &Path) -> Result<Sweep, Error> {
        studies::read_file(path, Sweep::resolve)
    }

    /// Checks a parsed sweep: the base and every case load, every axis value applies to every
    /// case (so no point is invalid for a reason the file could have said), every metric exists.
    pub fn resolve(file: SweepFile, dir: &Path, name: &str) -> Result<Sweep, Error> {
        let mut base = Subject::load(&file.scenario, dir, name, "scenario")?;
        base.apply_set(&file.set, name, "set")?;
        let kinds = base.metric_names();
        let mut cases = Vec::new();
        if file.case.is_empty() {
            cases.push(("base".to_string(), base.clone()));
        }
        for (i, c) in file.case.iter().enumerate() {
            if c.name.trim().is_empty() || cases.iter().any(|(n, _)| *n == c.name) {
                return Err(study_error(
                    name,
                    &format!("case[{i}].name"),
                    format!(
                        "= \"{}\": case names must be non-empty and distinct",
                        c.name
                    ),
                ));
            }
            let mut sc = match &c.scenario {
                Some(f) => {
                    let field = format!("case[{i}].scenario");
                    let mut sc = base.load_like(f, dir, name, &field)?;
                    sc.apply_set(&file.set, name, "set")?;
                    sc
                }
                None => base.clone(),
            };
            sc.apply_set(&c.set, name, &format!("case[{i}].set"))?;
            cases.push((c.name.clone(), sc));
        }
        if file.axis.is_empty() || file.axis.len() > 2 {
            return Err(study_error(
                name,
                "axis",
                format!("{} axes: a sweep has one or two", file.axis.len()),
            ));
        }
        let axes: Vec<Axis> = file
            .axis
            .iter()
            .enumerate()
            .map(|(k, a)| resolve_axis(a, k, name))
            .collect::<Result<_, _>>()?;
        if axes.len() == 2 && axes[0].path == axes[1].path {
            return Err(study_error(
                name,
                "axis[1].path",
                "sweeps the same path twice",
            ));
        }
        for (k, a) in axes.iter().enumerate() {
            for (i, v) in a.values.iter().enumerate() {
                for (cn, sc) in &cases {
                    let mut s = sc.clone();
                    s.set_value(&a.path, v).map_err(|e| {
                        study_error(
                            name,
                            &format!("axis[{k}].values[{i}]"),
                            format!("{} (case {cn}): {}", e.field, e.message),
                        )
                    })?;
                }
            }
        }
        let arm = matches!(base, Subject::Arm(_));
        let requirement = read_requirement(file.requirement.as_deref(), &base, name)?;
        let mut metrics: Vec<String> = match (file.metrics.is_empty(), arm) {
            (false, _) => file.metrics.clone(),
            (true, false) => DEFAULT_METRICS.iter().map(|m| m.to_string()).collect(),
            (true, true) => DEFAULT_ARM_METRICS.iter().map(|m| m.to_string()).collect(),
        };
        if requirement.is_some() && !metrics.iter().any(|m| m == RHO) {
            metrics.push(RHO.to_string());
        }
        for (i, m) in metrics.iter().enumerate() {
            if m == RHO && requirement.is_some() {
                continue;
            }
            let message = if arm {
                (!kinds.contains(m)).then(|| {
                    format!(
                        "unknown metric `{m}` of an arm; one of {}",
                        kinds.join(", ")
                    )
                })
            } else {
                (!studies::metric_names().contains(&m.as_str())).then(|| studies::unknown_metric(m))
            };
            if let Some(message) = message {
                return Err(study_error(name, &format!("metrics[{i}]"), message));
            }
        }
        let points = cases.len() * axes.iter().map(|a| a.values.len()).product::<usize>();
        if points > MAX_POINTS {
            return Err(study_error(
                name,
                "axis",
                format!("{points} points: at most {MAX_POINTS}"),
            ));
        }
        let trace = !arm && metrics.iter().any(|m| studies::needs_trace(m));
        Ok(Sweep {
            file,
            cases,
            axes,
            metrics,
            trace,
            requirement,
        })
    }

    /// Points in all.
    pub fn len(&self) -> usize {
        self.cases.len() * self.axes.iter().map(|a| a.values.len()).product::<usize>()
    }

    /// Whether the sweep has no points (never, once resolved).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// (case, index along each axis) of point `i`: case-major, the last axis fastest.
    pub fn coordinates(&self, i: usize) -> (usize, Vec<usize>) {
        let mut rest = i;
        let mut at = vec![0; self.axes.len()];
        for (k, a) in self.axes.iter().enumerate().rev() {
            at[k] = rest % a.values.len();
            rest /= a.values.len();
        }
        (rest, at)
    }

    /// The scenario of point `i` (checked at load, so only a rule between two fields the
    /// point sets together can reject it).
    pub fn scenario(&self, i: usize) -> Result<Subject, String> {
        let (case, at) = self.coordinates(i);
        let (cname, base) = &self.cases[case];
        let mut sc = base.clone();
        for (a, &j) in self.axes.iter().zip(&at) {
            sc.set_value(&a.path, &a.values[j])
                .map_err(|e| e.to_string())?;
        }
        sc.set_name(format!("{}-{cname}-{i}", self.file.name));
        if let (Subject::Link(l), false, None) = (&mut sc, self.trace, &self.requirement) {
            l.simulation.output_every = usize::MAX / 2;
        }
        Ok(sc)
    }

    fn result(&self, i: usize, r: Result<SubjectRun, String>) -> PointResult {
        let (case, at) = self.coordinates(i);
        match r {
            Ok(r) => PointResult {
                case,
                at,
                status: r.status(),
                metrics: self
                    .metrics
                    .iter()
                    .map(|m| r.metric(m).unwrap_or(f64::NAN))
                    .collect(),
                failure: r.failure_note(),
            },
            Err(why) => PointResult {
                case,
                at,
                status: RunStatus::Invalid,
                metrics: vec![f64::NAN; self.metrics.len()],
                failure: why,
            },
        }
    }

    /// Runs points `range` over every core, in order.
    pub fn run_range(&self, range: std::ops::Range<usize>, cancel: &Cancel) -> Vec<PointResult> {
        use rayon::prelude::*;
        let idx: Vec<usize> = range.collect();
        if self.trace {
            return idx
                .par_iter()
                .map(|&i| {
                    // a trace is only asked of single links (resolve)
                    let r = self.scenario(i).and_then(|sc| match sc {
                        Subject::Link(l) => match &self.requirement {
                            Some(req) => req
                                .run(&l, true, cancel)
                                .map(|(r, rho)| SubjectRun::Link(Box::new(r), Some(rho))),
                            None => Ok(SubjectRun::Link(
                                Box::new(crate::run_guarded_with(&l, cancel)),
                                None,
                            )),
                        },
                        Subject::Arm(_) => Err("an arm run keeps no trace".to_string()),
                    });
                    self.result(i, r)
                })
                .collect();
        }
        idx.par_chunks(crate::batch::chunk_len(
            idx.len(),
            rayon::current_num_threads(),
            self.cases.iter().any(|(_, b)| b.f32_lanes()),
        ))
        .flat_map_iter(|chunk| {
            let scs: Vec<_> = chunk.iter().map(|&i| self.scenario(i)).collect();
            let results = run_subjects(scs, self.requirement.as_ref(), cancel);
            chunk
                .iter()
                .zip(results)
                .map(|(&i, r)| self.result(i, r))
                .collect::<Vec<_>>()
        })
        .collect()
    }

    /// `points.csv`: one row per point — case, the axis values, status, metrics, failure.
    pub fn points_csv(&self, points: &[PointResult]) -> String {
        let header = self.points_header();
        let labels: Vec<Vec<String>> = self.axes.iter().map(|a| a.labels()).collect();
        let rows: Vec<Vec<String>> = points
            .iter()
            .map(|p| {
                let mut row = vec![self.cases[p.case].0.clone()];
                row.extend(p.at.iter().zip(&labels).map(|(&j, l)| l[j].clone()));
                row.push(p.status.name().to_string());
                row.extend(p.metrics.iter().map(|&x| studies::csv_cell(x)));
                row.push(p.failure.clone());
                row
            })
            .collect();
        let h: Vec<&str> = header.iter().map(|s| s.as_str()).collect();
        crate::io::report::csv_text(&h, &rows)
    }

    /// The columns of `points.csv`: the case, the axes' paths, the status, the metrics, the
    /// failure.
    fn points_header(&self) -> Vec<String> {
        let mut header: Vec<String> = vec!["case".into()];
        header.extend(self.axes.iter().map(|a| a.path.clone()));
        header.push("status".into());
        header.extend(self.metrics.iter().cloned());
        header.push("failure".into());
        header
    }

    /// Reads back what [`Self::points_csv`] wrote for this sweep (a resumed sweep's finished
    /// chunks), every metric to the bit; an error names the file and the line.
    pub fn read_points_csv(&self, text: &str, file: &str) -> Result<Vec<PointResult>, Error> {
        let records = studies::csv_records(
            text,
            file,
            &self.points_header(),
            "the columns are not those of this sweep (another sweep's points?)",
        )?;
        let labels: Vec<Vec<String>> = self.axes.iter().map(|a| a.labels()).collect();
        let na = self.axes.len();
        let mut out = Vec::new();
        for (line, rec) in records {
            let bad = |m: String| studies::line_error(file, line, m);
            let case = self
                .cases
                .iter()
                .position(|(n, _)| n == &rec[0])
                .ok_or_else(|| bad(format!("no case named {:?}", &rec[0])))?;
            let at = (0..na)
                .map(|k| {
                    labels[k]
                        .iter()
                        .position(|l| l == &rec[1 + k])
                        .ok_or_else(|| bad(format!("{:?} is not a value of axis {k}", &rec[1 + k])))
                })
                .collect::<Result<Vec<_>, _>>()?;
            let metrics = (0..self.metrics.len())
                .map(|m| studies::number_cell(&rec, 2 + na + m, file, line))
                .collect::<Result<Vec<_>, _>>()?;
            out.push(PointResult {
                case,
                at,
                status: studies::status_cell(&rec, 1 + na, file, line)?,
                metrics,
                failure: rec[2 + na + self.metrics.len()].to_string(),
            });
        }
        Ok(out)
    }
}

/// Points per chunk of a sweep run into a directory.
pub const CHUNK: u64 = 256;

/// What [`Sweep::run_in_dir`] did.
#[derive(Debug)]
pub struct SweepRun {
    /// The finished points, in order (all of them unless interrupted).
    pub points: Vec<PointResult>,
    /// Points read back from chunks an earlier call finished.
    pub resumed: usize,
    /// Stopped by the cancel token; the same call resumes.
    pub interrupted: bool,
}

impl Sweep {
    /// The sweep run into `out`, resumable: `sweep.toml`, the chunks of points in `parts/` as
    /// they finish (recorded in the manifest), then `points.csv` (the finished points, also
    /// after an interruption; `parts/` is removed once all are in). The directory is reused only by the same sweep on the same
    /// scenarios; `force` starts afresh. Returned open, for the caller's tables and figures.
    pub fn run_in_dir(
        &self,
        out: &Path,
        force: bool,
        cancel: &Cancel,
        progress: &dyn Fn(u64, u64),
    ) -> Result<(ResultDir, SweepRun), Error> {
        let file_text =
            toml::to_string(&self.file).map_err(|e| Error::internal("sweep.toml", e))?;
        // the work, for resuming: the sweep and every case's resolved scenario
        let mut key = file_text.clone();
        for (name, sc) in &self.cases {
            key += &format!("\n[case {name}]\n{}", sc.to_toml());
        }
        let mut dir = ResultDir::create_or_resume(out, force, "sweep", &key)?;
        dir.write("sweep.toml", file_text.as_bytes())?;
        let n = self.len() as u64;
        let chunks = Chunks {
            size: CHUNK,
            digits: 8,
            run: &|r: std::ops::Range<u64>| {
                self.run_range(r.start as usize..r.end as usize, cancel)
            },
            finished: &|p: &PointResult| p.status != RunStatus::Interrupted,
            write: &|ps| self.points_csv(ps),
            read: &|text, file| self.read_points_csv(text, file),
        };
        let done = run_chunks(&mut dir, 0..n, &chunks, cancel, &|k| progress(k, n))?;
        dir.write("points.csv", self.points_csv(&done.results).as_bytes())?;
        if !done.interrupted {
            // points.csv holds them all now (as a Monte Carlo study's samples.csv)
            let _ = std::fs::remove_dir_all(dir.path("parts"));
        }
        Ok((
            dir,
            SweepRun {
                points: done.results,
                resumed: done.resumed,
                interrupted: done.interrupted,
            },
        ))
    }
}
