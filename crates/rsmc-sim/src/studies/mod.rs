//! Studies: many runs of one base scenario over parameter paths.
//!
//! * [`chunked`]: resumable execution in chunks, and shards of a study for separate processes;
//! * [`cma`]: CMA-ES in ask-and-tell form, so a generation is scored as one batch (feature
//!   `tune`);
//! * [`falsify`]: a search (CMA-ES with restarts, or uniform random) for the plant and
//!   disturbance that break a requirement (feature `tune`);
//! * [`montecarlo`]: parameters drawn from distributions, a specification to pass, the
//!   summary (percentiles, pass rate with its interval, what failures go with);
//! * [`requirement`]: an STL requirement bound to single-link runs, monitored as they go
//!   (its robustness is the study metric `rho`);
//! * [`soak`]: variants held for hours, summarised per window in bounded memory;
//! * [`subject`]: what a Monte Carlo study, sweep or tuning runs — a single-link scenario or
//!   an arm scenario — and a run's status and metrics by name;
//! * [`sweep`]: one or two paths over a grid, across named cases;
//! * [`tune`]: CMA-ES, Nelder–Mead or particle swarm on a weighted objective, optionally over
//!   sampled plants (feature `tune`).
//!
//! This file holds what the three share: the base scenario with its fixed changes, a value of
//! a study file set on a parameter path, the metrics a study reads — the run's indices
//! ([`METRICS`]) and three of the estimator's own, which say whether the network learns — and
//! the cells of the CSV files they write and read back.

pub mod chunked;
#[cfg(feature = "tune")]
pub mod cma;
#[cfg(feature = "tune")]
pub mod falsify;
pub mod montecarlo;
pub mod requirement;
pub mod soak;
pub mod subject;
pub mod sweep;
#[cfg(feature = "tune")]
pub mod tune;

use std::collections::BTreeMap;
use std::path::Path;

use crate::error::{Error, ScenarioError};
use crate::scenario::params::{self, ParamType};
use crate::{Metrics, RunResult, Scenario};

/// Reads one metric of a run (`None` where it does not exist).
pub type MetricFn = fn(&Metrics) -> Option<f64>;

/// The metrics a specification may bound, with their accessors.
pub const METRICS: [(&str, MetricFn); 13] = [
    ("rise_time_s", |m| m.rise_time_s),
    ("settling_time_s", |m| m.settling_time_s),
    ("overshoot_pct", |m| m.overshoot_pct),
    ("steady_state_error", |m| Some(m.steady_state_error)),
    ("iae", |m| Some(m.iae)),
    ("ise", |m| Some(m.ise)),
    ("itae", |m| Some(m.itae)),
    ("rmse", |m| Some(m.rmse)),
    ("rmse_tail", |m| Some(m.rmse_tail)),
    ("max_abs_error", |m| Some(m.max_abs_error)),
    ("max_abs_u", |m| Some(m.max_abs_u)),
    ("u_total_variation_per_s", |m| {
        Some(m.u_total_variation_per_s)
    }),
    ("control_energy", |m| Some(m.control_energy)),
];

/// A study file of type `T` from TOML text; `file` names it in errors, with the line.
pub fn parse_toml<T: serde::de::DeserializeOwned>(text: &str, file: &str) -> Result<T, Error> {
    toml::from_str(text).map_err(|e| {
        let line = e
            .span()
            .map(|s| text[..s.start.min(text.len())].matches('\n').count() + 1);
        Error::Scenario(ScenarioError {
            file: file.into(),
            line,
            field: String::new(),
            message: e.message().trim().replace('\n', " "),
        })
    })
}

/// Reads study file `path` as a `T` and checks it with `resolve(file, its directory, its name)`:
/// the one reader of Monte Carlo, sweep and tuning files.
pub(crate) fn read_file<T: serde::de::DeserializeOwned, R>(
    path: &Path,
    resolve: impl FnOnce(T, &Path, &str) -> Result<R, Error>,
) -> Result<R, Error> {
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let file = parse_toml::<T>(&text, &name)?;
    resolve(file, path.parent().unwrap_or(Path::new(".")), &name)
}

/// A number for a CSV cell: every digit, empty for NaN (a metric that does not exist).
pub fn csv_cell(x: f64) -> String {
    if x.is_nan() {
        String::new()
    } else {
        crate::io::report::exact(x)
    }
}

/// The [`crate::RunStatus`] in column `k` of a results file a study wrote.
pub(crate) fn status_cell(
    rec: &csv::StringRecord,
    k: usize,
    file: &str,
    line: usize,
) -> Result<crate::RunStatus, Error> {
    let cell = rec.get(k).unwrap_or("");
    crate::RunStatus::from_name(cell).ok_or_else(|| {
        line_error(
            file,
            line,
            format!(
                "column {}: `{cell}` is not a status (one of {})",
                k + 1,
                crate::RunStatus::ALL.map(|s| s.name()).join(", ")
            ),
        )
    })
}

/// An error at `line` of a results file a study wrote (read back to merge or resume).
pub(crate) fn line_error(file: &str, line: usize, message: String) -> Error {
    Error::Scenario(ScenarioError {
        file: file.into(),
        line: Some(line),
        field: String::new(),
        message,
    })
}

/// The records of a CSV file a study wrote, each with its line number, after checking that
/// its columns are `header` (else `mismatch` is the message); errors name the file and line.
pub(crate) fn csv_records(
    text: &str,
    file: &str,
    header: &[String],
    mismatch: &str,
) -> Result<Vec<(usize, csv::StringRecord)>, Error> {
    let mut rd = csv::Reader::from_reader(text.as_bytes());
    let got = rd
        .headers()
        .map_err(|e| line_error(file, 1, e.to_string()))?;
    if got.iter().ne(header.iter().map(String::as_str)) {
        return Err(line_error(file, 1, mismatch.into()));
    }
    rd.records()
        .enumerate()
        .map(|(i, rec)| {
            rec.map(|r| (i + 2, r))
                .map_err(|e| line_error(file, i + 2, e.to_string()))
        })
        .collect()
}

/// A number cell as [`csv_cell`] writes it (empty: NaN), read back to the same bits.
pub(crate) fn number_cell(
    rec: &csv::StringRecord,
    k: usize,
    file: &str,
    line: usize,
) -> Result<f64, Error> {
    let s = &rec[k];
    if s.is_empty() {
        Ok(f64::NAN)
    } else {
        s.parse::<f64>().map_err(|_| {
            line_error(
                file,
                line,
                format!("column {}: `{s}` is not a number", k + 1),
            )
        })
    }
}

/// An error in study file `file` at `field`.
pub(crate) fn study_error(file: &str, field: &str, message: impl Into<String>) -> Error {
    Error::Scenario(ScenarioError {
        file: file.into(),
        line: None,
        field: field.into(),
        message: message.into(),
    })
}

/// A paper scenario by the name of its file (`builtin:paper-step`), or a scenario file
/// relative to `dir`; `name` and `field` name the study file and its key in errors.
pub(crate) fn load_scenario(
    scenario: &str,
    dir: &Path,
    name: &str,
    field: &str,
) -> Result<Scenario, Error> {
    match scenario.strip_prefix("builtin:") {
        Some(b) => match crate::scenario::builtin::text(b) {
            Some(_) => crate::scenario::builtin::scenario(b),
            None => Err(study_error(
                name,
                field,
                format!(
                    "= \"{scenario}\": no such built-in; one of {}",
                    crate::scenario::builtin::names()
                        .map(|n| format!("builtin:{n}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            )),
        },
        None => Scenario::from_file(&dir.join(scenario)),
    }
}

/// A study file's TOML value as a parameter value for `path` (integers become floats where
/// the path is a float).
pub(crate) fn value_for(path: &str, v: &toml::Value) -> Result<crate::Value, String> {
    Ok(match v {
        toml::Value::Float(x) => crate::Value::Float(*x),
        toml::Value::Integer(i) if *i >= 0 => match params::find(path).map(|d| d.ty()) {
            Some(ParamType::Float) => crate::Value::Float(*i as f64),
            _ => crate::Value::Int(*i as u64),
        },
        toml::Value::Integer(i) => crate::Value::Float(*i as f64),
        toml::Value::Boolean(b) => crate::Value::Bool(*b),
        toml::Value::String(s) => crate::Value::Choice(s.clone()),
        other => return Err(format!("= {other}: must be a number, a flag or a name")),
    })
}

/// Applies `set` to `sc` whatever the order of its keys: a table that switches a kind and
/// sets a parameter of the new kind (`"controller.reaching" = "power"` with `"controller.p"`,
/// which sorts first), or shortens the duration below the tail window it also shortens. The
/// named choices (kinds, modes) go first, so that a kind that starts from its defaults
/// (`controller.kind`) does not undo a number set before it; each `Scenario::set` validates
/// the whole scenario and changes nothing when it fails, so a key that fails is retried after
/// the others, round after round while one succeeds. Errors name `prefix.PATH` of study file
/// `name` (the first key that fails in the last round).
pub(crate) fn apply_set(
    sc: &mut Scenario,
    set: &BTreeMap<String, toml::Value>,
    name: &str,
    prefix: &str,
) -> Result<(), Error> {
    let mut pending = Vec::with_capacity(set.len());
    for (p, v) in set {
        let value = value_for(p, v).map_err(|m| study_error(name, &format!("{prefix}.{p}"), m))?;
        pending.push((p.as_str(), value));
    }
    // (stable: in the table's order within each group)
    pending.sort_by_key(|(_, v)| !matches!(v, crate::Value::Choice(_)));
    while !pending.is_empty() {
        let mut failed = Vec::new();
        let mut first = None;
        let before = pending.len();
        for (p, value) in pending {
            if let Err(e) = sc.set(p, value.clone()) {
                first.get_or_insert(e);
                failed.push((p, value));
            }
        }
        if failed.len() == before {
            let e = first.expect("a failed key left its error");
            return Err(study_error(
                name,
                &format!("{prefix}.{}", e.field),
                e.message,
            ));
        }
        pending = failed;
    }
    Ok(())
}

/// A float parameter at `path` of `base` that a study may vary or tune: its range's text, or
/// the error naming `field` of study file `name`.
pub(crate) fn float_path(
    base: &Scenario,
    path: &str,
    name: &str,
    field: &str,
) -> Result<params::Range, Error> {
    let def =
        params::find(path).ok_or_else(|| study_error(name, field, params::unknown_path(path)))?;
    def.get(base).map_err(|why| study_error(name, field, why))?;
    if def.ty() != ParamType::Float {
        return Err(study_error(
            name,
            field,
            format!(
                "is a {} parameter; only float parameters can be varied or tuned",
                def.ty().name()
            ),
        ));
    }
    Ok(def.range(base))
}

/// The estimator's metrics: RMS of f − f̂ and of g − ĝ over the second half of the run (from the
/// trace, so they need one), and the fraction of the controller updates that divided by g_min.
pub const ESTIMATION_METRICS: [&str; 3] = ["rms_f_error", "rms_g_error", "g_floor_fraction"];

/// Does metric `name` need the run's trace?
pub(crate) fn needs_trace(name: &str) -> bool {
    matches!(name, "rms_f_error" | "rms_g_error")
}

/// Every metric a sweep or a tuning objective can read.
pub fn metric_names() -> Vec<&'static str> {
    METRICS
        .iter()
        .map(|(n, _)| *n)
        .chain(ESTIMATION_METRICS)
        .collect()
}

/// An unknown metric's message.
pub(crate) fn unknown_metric(m: &str) -> String {
    format!("unknown metric `{m}`; one of {}", metric_names().join(", "))
}

fn rms_second_half(r: &RunResult, f: impl Fn(&crate::sim::trace::TraceRow) -> f64) -> Option<f64> {
    r.output
        .trace
        .rms_from(0.5 * r.output.metrics.duration_s, f)
}

/// Metric `name` of run `r` (`None` where it does not exist: a rise never reached, f̂ of a
/// controller without a network, an estimation metric of a run without a trace).
pub fn metric(r: &RunResult, name: &str) -> Option<f64> {
    if let Some((_, f)) = METRICS.iter().find(|(n, _)| *n == name) {
        return f(&r.output.metrics);
    }
    match name {
        "rms_f_error" => rms_second_half(r, |row| row.f - row.f_hat),
        "rms_g_error" => rms_second_half(r, |row| row.g - row.g_hat),
        "g_floor_fraction" => {
            let c = &r.output.counters;
            let network = matches!(
                r.scenario.controller,
                crate::scenario::spec::ControllerSpec::RsmcNq(_)
            );
            (network && c.steps > 0).then(|| c.g_floor_steps as f64 / c.steps as f64)
        }
        _ => None,
    }
}
