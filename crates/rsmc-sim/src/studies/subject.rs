//! What a study runs: the single link's scenario or an arm's (docs/arms.md §8), and one run of
//! it as a study reads it — how it ended and its metrics by name. Monte Carlo studies and
//! sweeps take either; the single link runs on the batched engine, an arm on the scalar arm
//! loop (no batched path covers arms).

use std::collections::BTreeMap;
use std::path::Path;

use crate::error::{Error, ScenarioError};
use crate::scenario::arm::ArmScenario;
use crate::sim::arm::ArmRun;
use crate::studies::requirement::{Requirement, RHO};
use crate::studies::study_error;
use crate::{Cancel, RunResult, RunStatus, Scenario};

/// The base of a study.
#[derive(Clone, Debug)]
pub enum Subject {
    /// A single-link scenario (the paper's plant).
    Link(Box<Scenario>),
    /// An arm scenario (a URDF arm, a law per joint).
    Arm(Box<ArmScenario>),
}

/// One run of a [`Subject`].
#[derive(Clone, Debug)]
pub enum SubjectRun {
    /// A single-link run, and its requirement's robustness when the study has one.
    Link(Box<RunResult>, Option<f64>),
    /// An arm run (metrics only: a study keeps no trace).
    Arm(Box<ArmRun>),
}

impl Subject {
    /// Whether it runs in f32 lanes (a single link with `simulation.precision = "f32"`; an
    /// arm never does), for [`crate::batch::chunk_len`].
    pub fn f32_lanes(&self) -> bool {
        matches!(self, Subject::Link(s) if crate::batch::f32_lanes(s))
    }

    /// A paper scenario by the name of its file (`builtin:paper-step`), or a scenario file
    /// relative to `dir` — an arm's when it has an `[arm]` table; `name` and `field` name the
    /// study file and its key in errors.
    pub fn load(scenario: &str, dir: &Path, name: &str, field: &str) -> Result<Subject, Error> {
        if scenario.starts_with("builtin:") {
            return crate::studies::load_scenario(scenario, dir, name, field)
                .map(|s| Subject::Link(Box::new(s)));
        }
        let path = dir.join(scenario);
        let text = std::fs::read_to_string(&path).map_err(|e| Error::io(&path, e))?;
        if ArmScenario::is_arm(&text) {
            Ok(Subject::Arm(Box::new(ArmScenario::from_file(&path)?)))
        } else {
            Scenario::from_file(&path).map(|s| Subject::Link(Box::new(s)))
        }
    }

    /// [`Subject::load`] of a scenario that must be of `self`'s kind (a sweep's case, a tuning's
    /// comparison): a single link and an arm, or arms of different joint counts, share no
    /// metrics, so another kind is refused naming `field`.
    pub fn load_like(
        &self,
        scenario: &str,
        dir: &Path,
        name: &str,
        field: &str,
    ) -> Result<Subject, Error> {
        let sc = Subject::load(scenario, dir, name, field)?;
        if sc.metric_names() != self.metric_names() {
            return Err(study_error(
                name,
                field,
                format!(
                    "= \"{scenario}\" is not of the base's kind (a single link and an arm, or \
                     arms of different joint counts, share no metrics)"
                ),
            ));
        }
        Ok(sc)
    }

    /// The single-link scenario, if that is what this is.
    pub fn link(&self) -> Option<&Scenario> {
        match self {
            Subject::Link(s) => Some(s),
            Subject::Arm(_) => None,
        }
    }

    /// The scenario's name.
    pub fn name(&self) -> &str {
        match self {
            Subject::Link(s) => &s.name,
            Subject::Arm(a) => &a.name,
        }
    }

    /// Renames it (a study names each sample).
    pub fn set_name(&mut self, name: String) {
        match self {
            Subject::Link(s) => s.name = name,
            Subject::Arm(a) => a.name = name,
        }
    }

    /// Names and describes it (a tuning's `best.toml`).
    pub fn set_title(&mut self, name: String, description: String) {
        match self {
            Subject::Link(s) => (s.name, s.description) = (name, description),
            Subject::Arm(a) => (a.name, a.description) = (name, description),
        }
    }

    /// The current value of the number at `path`, if it has one.
    pub fn get_float(&self, path: &str) -> Option<f64> {
        match self {
            Subject::Link(s) => match s.get(path) {
                Ok(crate::Value::Float(x)) => Some(x),
                _ => None,
            },
            Subject::Arm(a) => a.get_float(path),
        }
    }

    /// Drops the trace a study does not read (a single link's; an arm's study run keeps
    /// none).
    pub fn without_trace(mut self) -> Self {
        if let Subject::Link(l) = &mut self {
            l.simulation.output_every = usize::MAX / 2;
        }
        self
    }

    /// As a scenario file (an arm's names its URDF by absolute path).
    pub fn to_toml(&self) -> String {
        match self {
            Subject::Link(s) => s.to_toml(),
            Subject::Arm(a) => a.to_toml(),
        }
    }

    /// Applies a study file's `set` table; errors name `prefix.PATH` of study file `name`.
    pub fn apply_set(
        &mut self,
        set: &BTreeMap<String, toml::Value>,
        name: &str,
        prefix: &str,
    ) -> Result<(), Error> {
        match self {
            Subject::Link(s) => crate::studies::apply_set(s, set, name, prefix),
            Subject::Arm(a) => {
                let mut sets: Vec<_> = set.iter().collect();
                // a shorter duration after the tail window it must contain
                sets.sort_by_key(|(p, _)| (p.as_str() == "duration", p.as_str()));
                for (p, v) in sets {
                    a.set(p, v).map_err(|e| {
                        study_error(name, &format!("{prefix}.{}", e.field), e.message.clone())
                    })?;
                }
                a.check().map_err(|e| {
                    study_error(name, &format!("{prefix}.{}", e.field), e.message.clone())
                })
            }
        }
    }

    /// Sets a float at `path` (a drawn value); the message when refused.
    pub fn set_float(&mut self, path: &str, x: f64) -> Result<(), String> {
        self.set_value(path, &crate::Value::Float(x))
            .map_err(|e| e.to_string())
    }

    /// Sets each `(path, x)` (a drawn sample, a candidate's parameters), the whole checked
    /// once after ([`Scenario::set_all`]; an arm's paths one by one, its cross-field rules
    /// after each); the message when refused, and nothing changes.
    pub fn set_floats(&mut self, values: &[(&str, f64)]) -> Result<(), String> {
        match self {
            Subject::Link(s) => {
                let values: Vec<(&str, crate::Value)> = values
                    .iter()
                    .map(|&(p, x)| (p, crate::Value::Float(x)))
                    .collect();
                s.set_all(&values).map_err(|e| e.to_string())
            }
            Subject::Arm(_) => {
                let mut next = self.clone();
                for &(p, x) in values {
                    next.set_float(p, x)?;
                }
                *self = next;
                Ok(())
            }
        }
    }

    /// Sets `path` to `v` (a swept value), the arm's cross-field rules checked after; nothing
    /// changes when refused.
    pub fn set_value(&mut self, path: &str, v: &crate::Value) -> Result<(), ScenarioError> {
        match self {
            Subject::Link(s) => s.set(path, v.clone()),
            Subject::Arm(a) => {
                let t = match v {
                    crate::Value::Float(x) => toml::Value::Float(*x),
                    crate::Value::Int(i) => toml::Value::Integer(*i as i64),
                    crate::Value::Bool(b) => toml::Value::Boolean(*b),
                    crate::Value::Choice(c) => toml::Value::String(c.clone()),
                };
                let mut next = a.as_ref().clone();
                next.set(path, &t)?;
                next.check()?;
                **a = next;
                Ok(())
            }
        }
    }

    /// Checks that `path` is a float that takes every value in [lo, hi] (a distribution's
    /// support): the error names `field` of study file `name` and the allowed range.
    pub fn check_support(
        &self,
        path: &str,
        lo: f64,
        hi: f64,
        name: &str,
        field: &str,
    ) -> Result<(), Error> {
        match self {
            Subject::Link(s) => {
                let range = crate::studies::float_path(s, path, name, field)?;
                if range.contains(lo) && range.contains(hi) {
                    Ok(())
                } else {
                    Err(study_error(
                        name,
                        field,
                        format!(
                            "draws values in [{lo}, {hi}], but {path} must be {}; give the \
                             distribution low/high inside that range",
                            range.text()
                        ),
                    ))
                }
            }
            Subject::Arm(a) => {
                // an arm's ranges are its setter's: both ends must be taken
                for x in [lo, hi] {
                    let mut probe = a.as_ref().clone();
                    probe
                        .set(path, &toml::Value::Float(x))
                        .map_err(|e| study_error(name, field, format!("draws {x}, but {e}")))?;
                }
                Ok(())
            }
        }
    }

    /// Every metric a study records of this subject's runs, in column order.
    pub fn metric_names(&self) -> Vec<String> {
        match self {
            Subject::Link(_) => crate::studies::METRICS
                .iter()
                .map(|(n, _)| n.to_string())
                .collect(),
            Subject::Arm(a) => ArmRun::metric_names(a.n()),
        }
    }

    /// The metrics a report shows besides the bounded ones: the error integral and the
    /// largest control.
    pub fn headline_metrics(&self) -> [&'static str; 2] {
        match self {
            Subject::Link(_) => ["iae", "max_abs_u"],
            Subject::Arm(_) => ["iae_sum", "max_u"],
        }
    }
}

impl SubjectRun {
    /// How the run ended, as a study records it (an arm that diverged: failed).
    pub fn status(&self) -> RunStatus {
        match self {
            SubjectRun::Link(r, _) => r.run_status(),
            SubjectRun::Arm(r) if r.interrupted => RunStatus::Interrupted,
            SubjectRun::Arm(r) if r.diverged => RunStatus::Failed,
            SubjectRun::Arm(_) => RunStatus::Completed,
        }
    }

    /// Did it run to the end?
    pub fn completed(&self) -> bool {
        self.status() == RunStatus::Completed
    }

    /// Why it failed or stopped (empty for a completed run).
    pub fn failure_note(&self) -> String {
        match self {
            SubjectRun::Link(r, _) => r.failure_note(),
            SubjectRun::Arm(r) if r.interrupted => "interrupted".into(),
            SubjectRun::Arm(r) if r.diverged => {
                "diverged: a joint's q or q̇ became non-finite or exceeded 1e6".into()
            }
            SubjectRun::Arm(_) => String::new(),
        }
    }

    /// Metric `name` (`None` where it does not exist).
    pub fn metric(&self, name: &str) -> Option<f64> {
        match self {
            SubjectRun::Link(_, Some(rho)) if name == RHO => Some(*rho),
            SubjectRun::Link(r, _) => crate::studies::metric(r, name),
            SubjectRun::Arm(r) => r.metric(name),
        }
    }
}

/// Runs `items` (one study's, so all of one kind): single links together on the batched
/// engine, arms one after the other on the arm loop without a trace. With a requirement, the
/// single links run with it monitored online ([`Requirement::run_many`]: batched where the
/// kernel gives its signals) and its robustness is the metric [`RHO`]; arms take no
/// requirement (refused when the study is read). A refused item keeps its message.
pub fn run_subjects(
    items: Vec<Result<Subject, String>>,
    requirement: Option<&Requirement>,
    cancel: &Cancel,
) -> Vec<Result<SubjectRun, String>> {
    if let Some(req) = requirement {
        let links: Vec<Result<Scenario, String>> = items
            .into_iter()
            .map(|s| match s? {
                Subject::Link(l) => Ok(*l),
                Subject::Arm(_) => Err("a requirement is monitored on single-link runs".into()),
            })
            .collect();
        return req
            .run_many(links, cancel)
            .into_iter()
            .map(|r| r.map(|(r, rho)| SubjectRun::Link(Box::new(r), Some(rho))))
            .collect();
    }
    let links: Option<Vec<Result<Scenario, String>>> = items
        .iter()
        .map(|s| match s {
            Ok(Subject::Link(l)) => Some(Ok(l.as_ref().clone())),
            Ok(Subject::Arm(_)) => None,
            Err(e) => Some(Err(e.clone())),
        })
        .collect();
    if let Some(links) = links {
        return crate::batch::run_each(links, crate::batch::Isa::detect(), cancel)
            .into_iter()
            .map(|r| r.map(|r| SubjectRun::Link(Box::new(r), None)))
            .collect();
    }
    items
        .into_iter()
        .map(|s| match s? {
            Subject::Link(l) => Ok(SubjectRun::Link(
                Box::new(crate::run::run_guarded_with(&l, cancel)),
                None,
            )),
            Subject::Arm(a) => a
                .to_loop()
                .run_with(a.metrics_tail, cancel, false)
                .map(|r| SubjectRun::Arm(Box::new(r)))
                .map_err(|e| e.to_string()),
        })
        .collect()
}

/// A study file's `requirement`, read for `base`: parsed, its signals the trace's, and the
/// base's rows monitorable; `name` names the study file in errors. Arms take none yet.
pub fn read_requirement(
    text: Option<&str>,
    base: &Subject,
    name: &str,
) -> Result<Option<Requirement>, Error> {
    let Some(text) = text else {
        return Ok(None);
    };
    let Subject::Link(l) = base else {
        return Err(study_error(
            name,
            "requirement",
            "a requirement is monitored on single-link runs; an arm's study bounds its metrics \
             under [pass]",
        ));
    };
    let req = Requirement::parse(text).map_err(|m| study_error(name, "requirement", m))?;
    req.monitor(l)
        .map_err(|m| study_error(name, "requirement", m))?;
    Ok(Some(req))
}
