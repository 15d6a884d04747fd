//! Tuning: the parameters of a scenario found by optimisation, as the paper's conclusion asks.
//!
//! A tuning file names the parameter paths to tune with their bounds (a log scale where a gain
//! spans decades), the method (CMA-ES from the `cmaes` crate; Nelder–Mead and particle swarm
//! from `argmin`), the objective as a weighted sum of metrics, constraints as penalties, and
//! optionally a robust mode that scores every candidate over the same K sampled plants (common
//! random numbers) and a held-out set of other plants and seeds to show over-fitting.
//!
//! ```toml
//! name = "tune-step"
//! scenario = "builtin:paper-step"
//! method = "cmaes"          # cmaes | nelder_mead | particle_swarm
//! population = 40
//! generations = 50
//! seed = 1
//!
//! [[param]]
//! path = "controller.eta"
//! low = 0.1
//! high = 100.0
//! scale = "log"
//!
//! [objective]               # metric = weight
//! iae = 1.0
//! u_total_variation_per_s = 1e-5
//!
//! [constraints]             # metric = { max = …, min = … }
//! overshoot_pct = { max = 2.0 }
//!
//! [robust]                  # optional: K plants, the same for every candidate
//! samples = 8
//! [robust.vary."plant.m"]
//! dist = "uniform"
//! low = 0.8
//! high = 2.0
//! ```
//!
//! The optimisers search the unit cube: coordinate z_i ∈ [0, 1] maps to [low, high] linearly
//! or in log10. Outside the cube a candidate is scored at its projection onto the cube plus
//! 1e3·(distance)², so every method sees one continuous landscape.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use serde::{Deserialize, Serialize};

use crate::error::Error;
use crate::studies::montecarlo::{Bound, Distribution};
use crate::studies::requirement::{Requirement, RHO};
use crate::studies::subject::{read_requirement, run_subjects, Subject, SubjectRun};
use crate::studies::sweep::Scale;
use crate::studies::{self, study_error};
use crate::Cancel;

/// The optimisation method.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// CMA-ES (the `cmaes` crate): `population` candidates per generation.
    #[default]
    Cmaes,
    /// Nelder–Mead simplex (`argmin`): `generations` iterations.
    NelderMead,
    /// Particle swarm (`argmin`): `population` particles, `generations` iterations.
    ParticleSwarm,
}

impl Method {
    /// The name in files and reports.
    pub fn name(self) -> &'static str {
        match self {
            Method::Cmaes => "cmaes",
            Method::NelderMead => "nelder_mead",
            Method::ParticleSwarm => "particle_swarm",
        }
    }
}

/// One tuned parameter.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TuneParam {
    /// The parameter path (a float).
    pub path: String,
    /// Lower bound.
    pub low: f64,
    /// Upper bound.
    pub high: f64,
    /// Linear or log10 search coordinate.
    #[serde(default)]
    pub scale: Scale,
}

/// The robust mode: every candidate scored over the same `samples` plants.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Robust {
    /// K, the plants per candidate (1 … 4096).
    pub samples: usize,
    /// Seed of the plants' draws.
    #[serde(default)]
    pub seed: u64,
    /// Distributions by path (as in a Monte Carlo study).
    #[serde(default)]
    pub vary: BTreeMap<String, Distribution>,
}

/// The held-out set: other plants and seeds, never seen by the optimiser.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Holdout {
    /// Plants (1 … 100000).
    pub samples: usize,
    /// Seed (must differ from the robust mode's).
    pub seed: u64,
    /// Distributions by path (default: the robust mode's).
    #[serde(default)]
    pub vary: BTreeMap<String, Distribution>,
}

fn default_population() -> usize {
    40
}
fn default_generations() -> usize {
    50
}
fn default_penalty() -> f64 {
    100.0
}

/// The tuning file as written.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TuneFile {
    /// Identifier.
    pub name: String,
    /// What the tuning asks.
    #[serde(default)]
    pub description: String,
    /// The base scenario: a path relative to the file, or `builtin:NAME`.
    pub scenario: String,
    /// Fixed changes to the base by path.
    #[serde(default)]
    pub set: BTreeMap<String, toml::Value>,
    /// Seed of the method.
    #[serde(default)]
    pub seed: u64,
    /// The method.
    #[serde(default)]
    pub method: Method,
    /// Candidates per generation (CMA-ES) or particles (swarm), 2 … 10000.
    #[serde(default = "default_population")]
    pub population: usize,
    /// Generations (CMA-ES) or iterations, 1 … 100000.
    #[serde(default = "default_generations")]
    pub generations: usize,
    /// The parameters to tune.
    pub param: Vec<TuneParam>,
    /// metric = weight.
    pub objective: BTreeMap<String, f64>,
    /// metric = bound, as penalties.
    #[serde(default)]
    pub constraints: BTreeMap<String, Bound>,
    /// Cost per unit of relative violation of a constraint.
    #[serde(default = "default_penalty")]
    pub penalty: f64,
    /// Score over K plants.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robust: Option<Robust>,
    /// The held-out set of the comparison.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub holdout: Option<Holdout>,
    /// Further scenarios to compare the tuned and the initial parameters on (`builtin:NAME`
    /// or files), with the file's `set` applied.
    #[serde(default)]
    pub compare: Vec<String>,
    /// A requirement in STL, a constraint on every plant: a violated one (ρ < 0) costs
    /// `penalty` per 1e-3 of violation (in the signal's units); `rho` is then a metric
    /// (docs/requirements.md).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub requirement: Option<String>,
}

/// The violation of a requirement that costs one `penalty` (in the signal's units).
pub const REQUIREMENT_UNIT: f64 = 1e-3;

/// The cost of a run that did not complete (finite, so every method can rank it).
pub const FAILED_COST: f64 = 1e6;

/// A resolved tuning problem.
#[derive(Clone, Debug)]
pub struct Tuning {
    /// The file.
    pub file: TuneFile,
    /// The base scenario (a single link or an arm) with `set` applied.
    pub base: Subject,
    /// The scenarios each candidate is scored on (the base, or K plants).
    pub plants: Vec<Subject>,
    /// The held-out scenarios.
    pub holdout: Vec<Subject>,
    /// Named comparison scenarios (the base first).
    pub compare: Vec<(String, Subject)>,
    /// The metrics the cost reads (objective, then constraints, then `rho`), deduplicated.
    pub metrics: Vec<String>,
    /// The file's requirement, parsed.
    pub requirement: Option<Requirement>,
}

/// One evaluated candidate.
#[derive(Clone, Debug, PartialEq)]
pub struct Eval {
    /// Generation (CMA-ES), iteration (the others).
    pub generation: usize,
    /// Parameter values, in [`TuneFile::param`] order.
    pub x: Vec<f64>,
    /// The cost.
    pub cost: f64,
    /// Mean of each of [`Tuning::metrics`] over the plants (NaN where absent).
    pub metrics: Vec<f64>,
    /// Plants that failed.
    pub failed: usize,
}

fn draw_plants(
    base: &Subject,
    vary: &BTreeMap<String, Distribution>,
    samples: usize,
    seed: u64,
    name: &str,
    field: &str,
) -> Result<Vec<Subject>, Error> {
    use rand::SeedableRng;
    let mut out = Vec::with_capacity(samples);
    for (p, d) in vary {
        let f = format!("{field}.vary.{p}");
        let (lo, hi) = d.support();
        base.check_support(p, lo, hi, name, &f)?;
    }
    for i in 0..samples as u64 {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(crate::studies::montecarlo::mix(seed, i));
        let mut sc = base.clone();
        for (p, d) in vary {
            let x = d.draw(&mut rng);
            sc.set_float(p, x)
                .map_err(|e| study_error(name, &format!("{field}.vary.{p}"), e))?;
        }
        if let Subject::Link(l) = &mut sc {
            l.sensor.seed = crate::studies::montecarlo::mix(seed ^ 0x5EED_5EED_5EED_5EED, i);
        }
        sc.set_name(format!("{}-{field}-{i}", base.name()));
        out.push(sc.without_trace());
    }
    Ok(out)
}

/// Checks searched parameters `params` (the file's `key` array) against `base`: no path twice,
/// each a float path with finite low < high inside its range (low > 0 on a log scale).
pub(crate) fn check_params(
    params: &[TuneParam],
    base: &Subject,
    name: &str,
    key: &str,
) -> Result<(), Error> {
    for (i, p) in params.iter().enumerate() {
        let field = format!("{key}[{i}]");
        if params[..i].iter().any(|q| q.path == p.path) {
            return Err(study_error(
                name,
                &field,
                format!("{} is tuned twice", p.path),
            ));
        }
        let range = match &base {
            Subject::Link(l) => Some(studies::float_path(
                l,
                &p.path,
                name,
                &format!("{field}.path"),
            )?),
            Subject::Arm(_) => None,
        };
        if !(p.low.is_finite() && p.high.is_finite() && p.low < p.high) {
            return Err(study_error(
                name,
                &field,
                format!("low = {}, high = {}: need finite low < high", p.low, p.high),
            ));
        }
        if p.scale == Scale::Log && p.low <= 0.0 {
            return Err(study_error(
                name,
                &field,
                format!("low = {}: a log scale needs low > 0", p.low),
            ));
        }
        match range {
            Some(range) if !(range.contains(p.low) && range.contains(p.high)) => {
                return Err(study_error(
                    name,
                    &field,
                    format!(
                        "[{}, {}] leaves the range of {}: must be {}",
                        p.low,
                        p.high,
                        p.path,
                        range.text()
                    ),
                ));
            }
            Some(_) => {}
            None => base.check_support(&p.path, p.low, p.high, name, &field)?,
        }
    }
    Ok(())
}

/// The parameter values of unit-cube point `z` (clamped into the cube): z_i ∈ [0, 1] maps to
/// [low, high] linearly or in log10.
pub fn x_of(params: &[TuneParam], z: &[f64]) -> Vec<f64> {
    params
        .iter()
        .zip(z)
        .map(|(p, &zi)| {
            let t = if zi.is_nan() { 0.5 } else { zi.clamp(0.0, 1.0) };
            let x = match p.scale {
                Scale::Linear => p.low + (p.high - p.low) * t,
                Scale::Log => 10f64.powf(p.low.log10() + (p.high.log10() - p.low.log10()) * t),
            };
            // the power can round a bound by an ulp: stay inside [low, high]
            x.clamp(p.low, p.high)
        })
        .collect()
}

/// The unit-cube point of parameter values `x` (the inverse of [`x_of`]).
pub fn z_of(params: &[TuneParam], x: &[f64]) -> Vec<f64> {
    params
        .iter()
        .zip(x)
        .map(|(p, &xi)| {
            let t = match p.scale {
                Scale::Linear => (xi - p.low) / (p.high - p.low),
                Scale::Log => (xi.log10() - p.low.log10()) / (p.high.log10() - p.low.log10()),
            };
            if t.is_finite() {
                t.clamp(0.0, 1.0)
            } else {
                0.5
            }
        })
        .collect()
}

/// The squared distance of `z` from the unit cube (the optimisers' penalty outside it).
pub fn outside2(z: &[f64]) -> f64 {
    z.iter()
        .map(|&zi| {
            let c = if zi.is_nan() { 0.5 } else { zi.clamp(0.0, 1.0) };
            (zi - c).powi(2)
        })
        .sum()
}

impl Tuning {
    /// Reads and checks a tuning file.
    pub fn from_file(path: &Path) -> Result<Tuning, Error> {
        studies::read_file(path, Tuning::resolve)
    }

    /// Checks a parsed file: every path is a float inside its range over the whole box, the
    /// metrics exist, the budgets are sane.
    pub fn resolve(file: TuneFile, dir: &Path, name: &str) -> Result<Tuning, Error> {
        let mut base = Subject::load(&file.scenario, dir, name, "scenario")?;
        base.apply_set(&file.set, name, "set")?;
        if file.param.is_empty() || file.param.len() > 32 {
            return Err(study_error(
                name,
                "param",
                format!("{} parameters: tune 1 … 32", file.param.len()),
            ));
        }
        if !(2..=10_000).contains(&file.population) {
            return Err(study_error(
                name,
                "population",
                format!("= {}: must be in 2..=10000", file.population),
            ));
        }
        if !(1..=100_000).contains(&file.generations) {
            return Err(study_error(
                name,
                "generations",
                format!("= {}: must be in 1..=100000", file.generations),
            ));
        }
        if !(file.penalty.is_finite() && file.penalty >= 0.0) {
            return Err(study_error(
                name,
                "penalty",
                format!("= {}: must be a finite number >= 0", file.penalty),
            ));
        }
        check_params(&file.param, &base, name, "param")?;
        if file.objective.is_empty() {
            return Err(study_error(
                name,
                "objective",
                "empty: weight at least one metric",
            ));
        }
        let arm_metrics = match &base {
            Subject::Arm(_) => Some(base.metric_names()),
            Subject::Link(_) => None,
        };
        let known: Vec<&str> = match &arm_metrics {
            Some(names) => names.iter().map(String::as_str).collect(),
            None => studies::metric_names(),
        };
        let unknown = |m: &str| match &arm_metrics {
            Some(names) => format!(
                "unknown metric `{m}` of an arm; one of {}",
                names.join(", ")
            ),
            None => studies::unknown_metric(m),
        };
        let mut metrics: Vec<String> = Vec::new();
        for (m, w) in &file.objective {
            if !known.contains(&m.as_str()) || studies::needs_trace(m) {
                return Err(study_error(
                    name,
                    &format!("objective.{m}"),
                    if known.contains(&m.as_str()) {
                        format!("`{m}` needs a trace; tuning reads the run's metrics only")
                    } else {
                        unknown(m)
                    },
                ));
            }
            if !(w.is_finite() && *w >= 0.0) {
                return Err(study_error(
                    name,
                    &format!("objective.{m}"),
                    format!("= {w}: a weight must be a finite number >= 0"),
                ));
            }
            metrics.push(m.clone());
        }
        for (m, b) in &file.constraints {
            if !known.contains(&m.as_str()) || studies::needs_trace(m) {
                return Err(study_error(name, &format!("constraints.{m}"), unknown(m)));
            }
            if b.max.is_none() && b.min.is_none() {
                return Err(study_error(
                    name,
                    &format!("constraints.{m}"),
                    "give max, min or both",
                ));
            }
            if !metrics.contains(m) {
                metrics.push(m.clone());
            }
        }
        let requirement = read_requirement(file.requirement.as_deref(), &base, name)?;
        if requirement.is_some() {
            metrics.push(RHO.to_string());
        }
        let plants = match &file.robust {
            None => vec![base.clone().without_trace()],
            Some(r) => {
                if !(1..=4096).contains(&r.samples) {
                    return Err(study_error(
                        name,
                        "robust.samples",
                        format!("= {}: must be in 1..=4096", r.samples),
                    ));
                }
                draw_plants(&base, &r.vary, r.samples, r.seed, name, "robust")?
            }
        };
        let holdout = match &file.holdout {
            None => Vec::new(),
            Some(h) => {
                if !(1..=100_000).contains(&h.samples) {
                    return Err(study_error(
                        name,
                        "holdout.samples",
                        format!("= {}: must be in 1..=100000", h.samples),
                    ));
                }
                if file.robust.as_ref().is_some_and(|r| r.seed == h.seed) {
                    return Err(study_error(
                        name,
                        "holdout.seed",
                        format!(
                            "= {}: the same as robust.seed, so the held-out plants would be the \
                             tuned ones",
                            h.seed
                        ),
                    ));
                }
                let vary = if h.vary.is_empty() {
                    file.robust
                        .as_ref()
                        .map(|r| r.vary.clone())
                        .unwrap_or_default()
                } else {
                    h.vary.clone()
                };
                draw_plants(&base, &vary, h.samples, h.seed, name, "holdout")?
            }
        };
        let mut compare = vec![(base.name().to_string(), base.clone())];
        for (i, c) in file.compare.iter().enumerate() {
            let field = format!("compare[{i}]");
            let mut sc = base.load_like(c, dir, name, &field)?;
            sc.apply_set(&file.set, name, "set")?;
            compare.push((sc.name().to_string(), sc));
        }
        let (mut plants, mut holdout) = (plants, holdout);
        if let (Some(_), Subject::Link(b)) = (&requirement, &base) {
            // the requirement is monitored on the base's rows
            for s in plants.iter_mut().chain(holdout.iter_mut()) {
                if let Subject::Link(l) = s {
                    l.simulation.output_every = b.simulation.output_every;
                }
            }
        }
        Ok(Tuning {
            file,
            base,
            plants,
            holdout,
            compare,
            metrics,
            requirement,
        })
    }

    /// The parameter values of unit-cube point `z` (clamped into the cube).
    pub fn x_of(&self, z: &[f64]) -> Vec<f64> {
        x_of(&self.file.param, z)
    }

    /// The unit-cube point of parameter values `x`.
    pub fn z_of(&self, x: &[f64]) -> Vec<f64> {
        z_of(&self.file.param, x)
    }

    /// The base scenario's values of the tuned paths (the starting point).
    pub fn initial_x(&self) -> Vec<f64> {
        self.file
            .param
            .iter()
            .map(|p| {
                self.base
                    .get_float(&p.path)
                    .unwrap_or(0.5 * (p.low + p.high))
            })
            .collect()
    }

    /// `sc` with parameter values `x` set; `Err` where a value breaks a rule with another
    /// field (scored as failed).
    pub fn with_x(&self, sc: &Subject, x: &[f64]) -> Result<Subject, String> {
        let mut s = sc.clone();
        let set: Vec<(&str, f64)> = self
            .file
            .param
            .iter()
            .zip(x)
            .map(|(p, &v)| (p.path.as_str(), v))
            .collect();
        s.set_floats(&set)?;
        Ok(s)
    }

    /// The cost of one run: Σ w·metric + penalty·Σ relative violations; a run that did not
    /// complete costs [`FAILED_COST`], a constrained step metric that does not exist on a step
    /// (never settled) counts as one unit of violation, and as none on a sine.
    pub fn run_cost(&self, r: &SubjectRun) -> f64 {
        if !r.completed() {
            return FAILED_COST;
        }
        let mut c = 0.0;
        for (m, w) in &self.file.objective {
            match r.metric(m) {
                Some(v) if v.is_finite() => c += w * v,
                _ => return FAILED_COST,
            }
        }
        for (m, b) in &self.file.constraints {
            let viol = match r.metric(m) {
                Some(v) if v.is_finite() => {
                    let over = b
                        .max
                        .map_or(0.0, |mx| ((v - mx) / mx.abs().max(1e-12)).max(0.0));
                    let under = b
                        .min
                        .map_or(0.0, |mn| ((mn - v) / mn.abs().max(1e-12)).max(0.0));
                    over + under
                }
                // never settled (a step that was not met) is a violation; a sine has no step
                // metrics to constrain
                _ => match r {
                    SubjectRun::Link(r, _)
                        if crate::sim::metrics::StepSpec::of(&r.scenario.reference).is_none() =>
                    {
                        0.0
                    }
                    _ => 1.0,
                },
            };
            c += self.file.penalty * viol;
        }
        if self.requirement.is_some() {
            match r.metric(RHO) {
                Some(rho) if rho >= 0.0 => {}
                Some(rho) if rho.is_finite() => {
                    c += self.file.penalty * (-rho / REQUIREMENT_UNIT);
                }
                _ => return FAILED_COST,
            }
        }
        c.min(FAILED_COST)
    }

    /// Runs candidates `xs` on every plant (the batched engine when a candidate has at least
    /// half a batch of plants, the scalar engine otherwise), in parallel, in order.
    pub fn evaluate(&self, xs: &[Vec<f64>], generation: usize, cancel: &Cancel) -> Vec<Eval> {
        use rayon::prelude::*;
        let k = self.plants.len();
        let batched = k >= crate::batch::LANES / 2 && matches!(self.base, Subject::Link(_));
        let per_candidate: Vec<Vec<Result<SubjectRun, String>>> = if batched {
            xs.par_iter()
                .map(|x| {
                    let scs: Vec<Result<Subject, String>> =
                        self.plants.iter().map(|p| self.with_x(p, x)).collect();
                    run_subjects(scs, self.requirement.as_ref(), cancel)
                })
                .collect()
        } else {
            // one run per task (an arm's, or too few plants for a batch)
            let flat: Vec<Result<SubjectRun, String>> = (0..xs.len() * k)
                .into_par_iter()
                .map(|i| {
                    let sc = self.with_x(&self.plants[i % k], &xs[i / k]);
                    run_subjects(vec![sc], self.requirement.as_ref(), cancel)
                        .pop()
                        .unwrap_or_else(|| Err("not run".into()))
                })
                .collect();
            let mut it = flat.into_iter();
            (0..xs.len())
                .map(|_| it.by_ref().take(k).collect())
                .collect()
        };
        xs.iter()
            .zip(per_candidate)
            .map(|(x, runs)| self.score(x.clone(), &runs, generation))
            .collect()
    }

    fn score(&self, x: Vec<f64>, runs: &[Result<SubjectRun, String>], generation: usize) -> Eval {
        let mut cost = 0.0;
        let mut failed = 0;
        let mut sums = vec![0.0; self.metrics.len()];
        let mut counts = vec![0usize; self.metrics.len()];
        for r in runs {
            match r {
                Ok(r) => {
                    cost += self.run_cost(r);
                    failed += !r.completed() as usize;
                    for (j, m) in self.metrics.iter().enumerate() {
                        if let Some(v) = r.metric(m).filter(|v| v.is_finite()) {
                            sums[j] += v;
                            counts[j] += 1;
                        }
                    }
                }
                Err(_) => {
                    cost += FAILED_COST;
                    failed += 1;
                }
            }
        }
        Eval {
            generation,
            x,
            cost: cost / runs.len().max(1) as f64,
            metrics: sums
                .iter()
                .zip(&counts)
                .map(|(s, &n)| if n > 0 { s / n as f64 } else { f64::NAN })
                .collect(),
            failed,
        }
    }
}

/// What a tuning run produced.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// Every evaluation, in a fixed order (by generation; within one, by cost then values).
    pub history: Vec<Eval>,
    /// The best evaluation (lowest cost; the first of equals).
    pub best: Eval,
    /// The initial parameters' evaluation.
    pub initial: Eval,
    /// Stopped on Ctrl-C / SIGTERM (the history is what finished).
    pub interrupted: bool,
}

/// Progress: called after each generation with (generations done, of, best cost so far).
pub type Progress<'a> = &'a (dyn Fn(usize, usize, f64) + Sync);

struct Recorder<'a> {
    tuning: &'a Tuning,
    cancel: &'a Cancel,
    history: Mutex<Vec<Eval>>,
    generation: AtomicUsize,
}

impl Recorder<'_> {
    /// The cost of unit-cube points `zs`, recorded.
    fn costs(&self, zs: &[Vec<f64>]) -> Vec<f64> {
        let xs: Vec<Vec<f64>> = zs.iter().map(|z| self.tuning.x_of(z)).collect();
        let g = self.generation.load(Ordering::SeqCst);
        let evals = self.tuning.evaluate(&xs, g, self.cancel);
        let costs = evals
            .iter()
            .zip(zs)
            .map(|(e, z)| {
                let d2 = outside2(z);
                let d2 = if d2.is_finite() { d2 } else { 1e6 };
                e.cost + 1e3 * d2
            })
            .collect();
        if !self.cancel.is_cancelled() {
            self.history
                .lock()
                .unwrap_or_else(|p| p.into_inner())
                .extend(evals);
        }
        costs
    }

    /// Fixes the order of generation `g`'s records (parallel evaluation appends them in any
    /// order) and moves on to the next.
    fn end_generation(&self) {
        let g = self.generation.fetch_add(1, Ordering::SeqCst);
        let mut h = self.history.lock().unwrap_or_else(|p| p.into_inner());
        let start = h.iter().position(|e| e.generation == g).unwrap_or(h.len());
        h[start..].sort_by(|a, b| {
            a.cost.total_cmp(&b.cost).then_with(|| {
                a.x.iter()
                    .zip(&b.x)
                    .map(|(p, q)| p.total_cmp(q))
                    .find(|o| o.is_ne())
                    .unwrap_or(std::cmp::Ordering::Equal)
            })
        });
    }
}

/// The argmin face of a recorder. Particle swarm scores a whole iteration in one `bulk_cost`,
/// which is then a generation; Nelder–Mead scores one vertex per `cost`, which is then one.
struct ArgminProblem<'a> {
    rec: &'a Recorder<'a>,
    total: usize,
    progress: Progress<'a>,
}

impl ArgminProblem<'_> {
    fn close(&self) {
        self.rec.end_generation();
        let best = best_of(&self.rec.history.lock().unwrap_or_else(|p| p.into_inner()));
        let done = self.rec.generation.load(Ordering::SeqCst) - 1;
        (self.progress)(done.min(self.total), self.total, best.unwrap_or(f64::NAN));
    }
}

impl argmin::core::CostFunction for ArgminProblem<'_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, z: &Vec<f64>) -> Result<f64, argmin::core::Error> {
        if self.rec.cancel.is_cancelled() {
            return Err(argmin::core::Error::msg("interrupted"));
        }
        let c = self.rec.costs(std::slice::from_ref(z))[0];
        self.close();
        Ok(c)
    }

    fn bulk_cost<P>(&self, params: &[P]) -> Result<Vec<f64>, argmin::core::Error>
    where
        P: std::borrow::Borrow<Vec<f64>> + argmin::core::SyncAlias,
        f64: argmin::core::SendAlias,
        Self: argmin::core::SyncAlias,
    {
        if self.rec.cancel.is_cancelled() {
            return Err(argmin::core::Error::msg("interrupted"));
        }
        let zs: Vec<Vec<f64>> = params.iter().map(|p| p.borrow().clone()).collect();
        let c = self.rec.costs(&zs);
        self.close();
        Ok(c)
    }
}

fn best_of(h: &[Eval]) -> Option<f64> {
    h.iter().map(|e| e.cost).min_by(|a, b| a.total_cmp(b))
}

/// Runs the tuning: the initial parameters first (generation 0), then the method. Ctrl-C stops
/// it between generations and keeps what finished.
pub fn run(t: &Tuning, progress: Progress<'_>, cancel: &Cancel) -> Outcome {
    let rec = Recorder {
        tuning: t,
        cancel,
        history: Mutex::new(Vec::new()),
        generation: AtomicUsize::new(0),
    };
    let x0 = t.initial_x();
    let z0 = t.z_of(&x0);
    let initial = t
        .evaluate(std::slice::from_ref(&t.x_of(&z0)), 0, cancel)
        .remove(0);
    rec.generation.store(1, Ordering::SeqCst);
    let total = t.file.generations;
    let d = t.file.param.len();
    match t.file.method {
        Method::Cmaes => {
            let objective = |z: &cmaes::DVector<f64>| {
                let zs = vec![z.iter().copied().collect::<Vec<f64>>()];
                rec.costs(&zs)[0]
            };
            let built = cmaes::CMAESOptions::new(z0.clone(), 0.25)
                .population_size(t.file.population)
                .max_generations(total)
                .seed(t.file.seed)
                .build(objective);
            if let Ok(mut es) = built {
                for _ in 0..total {
                    if cancel.is_cancelled() {
                        break;
                    }
                    let stop = es.next_parallel();
                    rec.end_generation();
                    let best = best_of(&rec.history.lock().unwrap_or_else(|p| p.into_inner()));
                    progress(
                        (rec.generation.load(Ordering::SeqCst) - 1).min(total),
                        total,
                        best.unwrap_or(f64::NAN),
                    );
                    if stop.is_some() {
                        break;
                    }
                }
            }
        }
        Method::NelderMead => {
            // the start and one vertex 0.2 along each axis (inward at the upper face)
            let mut simplex = vec![z0.clone()];
            for i in 0..d {
                let mut v = z0.clone();
                v[i] = if v[i] + 0.2 <= 1.0 {
                    v[i] + 0.2
                } else {
                    v[i] - 0.2
                };
                simplex.push(v);
            }
            if let Ok(solver) =
                argmin::solver::neldermead::NelderMead::new(simplex).with_sd_tolerance(1e-10)
            {
                let problem = ArgminProblem {
                    rec: &rec,
                    // every vertex is a generation of one: the budget in evaluations
                    total: total * (d + 1),
                    progress,
                };
                let _ = argmin::core::Executor::new(problem, solver)
                    .configure(|s| s.max_iters(total as u64))
                    .run();
            }
        }
        Method::ParticleSwarm => {
            use rand::SeedableRng;
            let rng = rand_pcg::Pcg64Mcg::seed_from_u64(t.file.seed);
            let solver = argmin::solver::particleswarm::ParticleSwarm::new(
                (vec![0.0; d], vec![1.0; d]),
                t.file.population,
            )
            .with_rng_generator(rng);
            let problem = ArgminProblem {
                rec: &rec,
                total: total + 1,
                progress,
            };
            let _ = argmin::core::Executor::new(problem, solver)
                .configure(|s| s.max_iters(total as u64))
                .run();
        }
    }
    let interrupted = cancel.is_cancelled();
    let mut history = rec.history.into_inner().unwrap_or_else(|p| p.into_inner());
    history.insert(0, initial.clone());
    let best = history
        .iter()
        .min_by(|a, b| a.cost.total_cmp(&b.cost))
        .cloned()
        .unwrap_or_else(|| initial.clone());
    Outcome {
        history,
        best,
        initial,
        interrupted,
    }
}

/// One row pair of a tuning's comparison: the initial and the tuned parameters on one set of
/// plants.
#[derive(Clone, Debug)]
pub struct Comparison {
    /// Which plants: "the tuning plant(s)", a compared scenario's name, or
    /// "held out (N plants)".
    pub label: String,
    /// The initial parameters there.
    pub initial: Eval,
    /// The tuned parameters there.
    pub tuned: Eval,
}

/// The tuned against the initial parameters: on the tuning plants (from the history), on each
/// scenario of the file's `compare` list, and on the held-out plants when there are any.
pub fn compare(t: &Tuning, o: &Outcome, cancel: &Cancel) -> Vec<Comparison> {
    let mut out = vec![Comparison {
        label: "the tuning plant(s)".into(),
        initial: o.initial.clone(),
        tuned: o.best.clone(),
    }];
    let both = [o.initial.x.clone(), o.best.x.clone()];
    let mut on = |label: String, plants: Vec<Subject>| {
        let tc = Tuning {
            plants,
            ..t.clone()
        };
        let mut ev = tc.evaluate(&both, 0, cancel).into_iter();
        if let (Some(initial), Some(tuned)) = (ev.next(), ev.next()) {
            out.push(Comparison {
                label,
                initial,
                tuned,
            });
        }
    };
    for (name, sc) in &t.compare[1..] {
        let sc = if t.requirement.is_some() {
            sc.clone()
        } else {
            sc.clone().without_trace()
        };
        on(name.clone(), vec![sc]);
    }
    if !t.holdout.is_empty() {
        on(
            format!("held out ({} plants)", t.holdout.len()),
            t.holdout.clone(),
        );
    }
    out
}

/// The base scenario with the best parameters, named `NAME-best` and described by the cost
/// it reached: what `best.toml` holds, runnable as it is.
pub fn best_scenario(t: &Tuning, o: &Outcome) -> Result<Subject, Error> {
    let mut best = t
        .with_x(&t.base, &o.best.x)
        .map_err(|m| Error::Scenario(crate::ScenarioError::whole_file("best.toml", &m)))?;
    best.set_title(
        format!("{}-best", t.file.name),
        format!(
            "{} tuned by `rsmc tune` ({}, cost {} against {} at the start)",
            t.base.name(),
            t.file.method.name(),
            crate::io::report::sig(o.best.cost),
            crate::io::report::sig(o.initial.cost)
        ),
    );
    Ok(best)
}
