//! Falsification: a search for the admissible plant, disturbance, noise, reference or initial
//! state under which a requirement fails (docs/requirements.md §5).
//!
//! ```toml
//! name = "falsify-paper"
//! scenario = "../scenarios/paper-step.toml"
//! requirement = "always[1.5,5](abs(e) <= 0.002) and always(q <= 0.102)"
//! method = "cmaes"        # cmaes (with restarts) | random (uniform, the baseline)
//! budget = 200            # evaluations at most
//! seed = 1
//! population = 8          # CMA-ES's first population (default 4 + ⌊3 ln d⌋), doubled per restart
//!
//! [set]                   # fixed changes to the base, by path
//! duration = 5.0
//!
//! [[search]]              # the search space: a box by parameter path
//! path = "plant.m"
//! low = 0.8
//! high = 2.0
//! scale = "linear"        # linear | log
//! ```
//!
//! Every candidate is a run of the base with the searched values set, its requirement
//! monitored online ([`crate::studies::requirement`]); its robustness ρ is the objective to
//! drive below 0. CMA-ES searches the unit cube of the box (as the tuning does: a point
//! outside it is scored at its projection plus 1e3·distance²), starting at the base's values
//! with σ = 0.3 and restarting from a seeded uniform point with twice the population (IPOP,
//! Auger & Hansen 2005) when it stalls, until the budget is spent or ρ < 0 is found. Uniform
//! random search draws points of the box from the seed. Both are deterministic for a seed.
//! A CMA-ES generation ([`crate::studies::cma`], ask and tell) or a batch of random draws is
//! scored at once: on the batched kernel in lanes when the kernel gives the requirement's
//! signals and there are enough candidates, else one scalar run per candidate, over the cores.
//!
//! Evaluations counted: candidates count in the order they were drawn, as a sequential search
//! would meet them; those a batch ran after its first counterexample are not counted (nor
//! kept in the history).

use std::collections::BTreeMap;
use std::path::Path;

use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};

use crate::error::Error;
use crate::studies::cma::Cma;
use crate::studies::requirement::Requirement;
use crate::studies::subject::Subject;
use crate::studies::tune::{check_params, outside2, x_of, z_of, TuneParam};
use crate::studies::{self, study_error};
use crate::{Cancel, RunStatus, Scenario};

/// The search method.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FalsifyMethod {
    /// CMA-ES with IPOP restarts.
    #[default]
    Cmaes,
    /// Uniform random points of the box.
    Random,
}

impl FalsifyMethod {
    /// The name in files and reports.
    pub fn name(self) -> &'static str {
        match self {
            FalsifyMethod::Cmaes => "cmaes",
            FalsifyMethod::Random => "random",
        }
    }
}

fn default_budget() -> usize {
    200
}
fn default_true() -> bool {
    true
}

/// The largest budget a falsification may spend.
pub const MAX_BUDGET: usize = 10_000_000;

/// The falsification file as written.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FalsifyFile {
    /// Identifier.
    pub name: String,
    /// What it asks.
    #[serde(default)]
    pub description: String,
    /// The base scenario (a single link): a path relative to the file, or `builtin:NAME`.
    pub scenario: String,
    /// The requirement in STL.
    pub requirement: String,
    /// cmaes | random.
    #[serde(default)]
    pub method: FalsifyMethod,
    /// Evaluations at most (1 … 10 000 000).
    #[serde(default = "default_budget")]
    pub budget: usize,
    /// Seed of the search.
    #[serde(default)]
    pub seed: u64,
    /// CMA-ES's first population (0: 4 + ⌊3 ln d⌋).
    #[serde(default)]
    pub population: usize,
    /// Stop at the first counterexample (ρ < 0); `false` spends the budget on the minimum.
    #[serde(default = "default_true")]
    pub stop_at_falsified: bool,
    /// Fixed changes to the base by path.
    #[serde(default)]
    pub set: BTreeMap<String, toml::Value>,
    /// The search space.
    pub search: Vec<TuneParam>,
}

/// A resolved falsification problem.
#[derive(Clone, Debug)]
pub struct Falsification {
    /// The file.
    pub file: FalsifyFile,
    /// The base scenario with `set` applied.
    pub base: Scenario,
    /// The requirement.
    pub requirement: Requirement,
}

/// One evaluated candidate.
#[derive(Clone, Debug, PartialEq)]
pub struct Evaluation {
    /// Its number, from 1, in the history's order.
    pub number: usize,
    /// CMA-ES: the restart (0 the first run); random: 0.
    pub restart: usize,
    /// CMA-ES: the generation within the restart; random: the batch.
    pub generation: usize,
    /// The searched values, in [`FalsifyFile::search`] order.
    pub x: Vec<f64>,
    /// ρ (−∞ for a run that failed; +∞ for values the scenario refuses together).
    pub rho: f64,
    /// How the run ended (invalid: refused values).
    pub status: RunStatus,
    /// Why it failed or was refused.
    pub note: String,
}

/// What a falsification found.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// Every evaluation, in order.
    pub history: Vec<Evaluation>,
    /// The lowest ρ (the first of equals).
    pub best: Option<Evaluation>,
    /// Evaluations spent up to the first counterexample (see the module's note on counting).
    pub falsified_after: Option<usize>,
    /// CMA-ES restarts begun (0 for random).
    pub restarts: usize,
    /// Stopped on Ctrl-C / SIGTERM.
    pub interrupted: bool,
}

/// Progress: called after each generation or batch with (evaluations, budget, lowest ρ).
pub type Progress<'a> = &'a (dyn Fn(usize, usize, f64) + Sync);

/// The value the optimiser sees for ρ (finite: ±1e300 stand for ±∞).
fn finite(rho: f64) -> f64 {
    if rho.is_nan() {
        1e300
    } else {
        rho.clamp(-1e300, 1e300)
    }
}

impl Falsification {
    /// Reads and checks a falsification file.
    pub fn from_file(path: &Path) -> Result<Falsification, Error> {
        studies::read_file(path, Falsification::resolve)
    }

    /// Checks a parsed file; `dir` resolves the scenario path, `name` names the file in errors.
    pub fn resolve(file: FalsifyFile, dir: &Path, name: &str) -> Result<Falsification, Error> {
        let mut base = Subject::load(&file.scenario, dir, name, "scenario")?;
        base.apply_set(&file.set, name, "set")?;
        let Subject::Link(link) = &base else {
            return Err(study_error(
                name,
                "scenario",
                "a falsification searches single-link scenarios (requirements are monitored on \
                 their traces)",
            ));
        };
        if !(1..=MAX_BUDGET).contains(&file.budget) {
            return Err(study_error(
                name,
                "budget",
                format!("= {}: must be in 1..={MAX_BUDGET}", file.budget),
            ));
        }
        if file.population > 100_000 {
            return Err(study_error(
                name,
                "population",
                format!(
                    "= {}: must be in 0..=100000 (0: the default)",
                    file.population
                ),
            ));
        }
        if file.search.is_empty() {
            return Err(study_error(
                name,
                "search",
                "empty: give at least one [[search]] path with low and high",
            ));
        }
        check_params(&file.search, &base, name, "search")?;
        let requirement = Requirement::parse(&file.requirement)
            .map_err(|m| study_error(name, "requirement", m))?;
        requirement
            .monitor(link)
            .map_err(|m| study_error(name, "requirement", m))?;
        let base = link.as_ref().clone();
        Ok(Falsification {
            file,
            base,
            requirement,
        })
    }

    /// The base with the searched values `x` set; `Err` where two fields then disagree.
    pub fn scenario(&self, x: &[f64]) -> Result<Scenario, String> {
        let mut sc = self.base.clone();
        for (p, &v) in self.file.search.iter().zip(x) {
            sc.set(&p.path, crate::Value::Float(v))
                .map_err(|e| e.to_string())?;
        }
        Ok(sc)
    }

    /// The base's values of the searched paths, clamped into the box (CMA-ES's start).
    pub fn initial_x(&self) -> Vec<f64> {
        let sub = Subject::Link(Box::new(self.base.clone()));
        self.file
            .search
            .iter()
            .map(|p| {
                sub.get_float(&p.path)
                    .unwrap_or(0.5 * (p.low + p.high))
                    .clamp(p.low, p.high)
            })
            .collect()
    }

    /// CMA-ES's first population.
    pub fn population(&self) -> usize {
        match self.file.population {
            0 => 4 + (3.0 * (self.file.search.len() as f64).ln()).floor() as usize,
            p => p,
        }
    }

    /// ρ of the run at `x`, with its status and note.
    pub fn evaluate(&self, x: &[f64], cancel: &Cancel) -> (f64, RunStatus, String) {
        match self.scenario(x) {
            Err(why) => (f64::INFINITY, RunStatus::Invalid, why),
            Ok(sc) => match self.requirement.run(&sc, false, cancel) {
                Ok((r, rho)) => (rho, r.run_status(), r.failure_note()),
                Err(why) => (f64::INFINITY, RunStatus::Invalid, why),
            },
        }
    }

    /// Runs the search. Ctrl-C stops it between generations or batches and keeps what
    /// finished (the best so far included).
    pub fn run(&self, progress: Progress<'_>, cancel: &Cancel) -> Outcome {
        let mut o = match self.file.method {
            FalsifyMethod::Random => self.random(progress, cancel),
            FalsifyMethod::Cmaes => self.cmaes(progress, cancel),
        };
        o.interrupted = cancel.is_cancelled();
        o.best = o
            .history
            .iter()
            .filter(|e| !e.rho.is_nan())
            .min_by(|a, b| a.rho.total_cmp(&b.rho))
            .cloned();
        o
    }

    fn record(
        &self,
        history: &mut Vec<Evaluation>,
        batch: Vec<(Vec<f64>, (f64, RunStatus, String))>,
        restart: usize,
        generation: usize,
    ) {
        for (x, (rho, status, note)) in batch {
            history.push(Evaluation {
                number: history.len() + 1,
                restart,
                generation,
                x,
                rho,
                status,
                note,
            });
        }
    }

    fn lowest(history: &[Evaluation]) -> f64 {
        history
            .iter()
            .map(|e| e.rho)
            .filter(|r| !r.is_nan())
            .fold(f64::INFINITY, f64::min)
    }

    /// ρ, status and note of candidates `xs`, in order: in batches over the cores on the batched
    /// kernel ([`crate::batch::chunk_len`]) when each core gets at least two and the kernel gives
    /// the requirement's signals, else one scalar run per candidate over the cores.
    pub fn evaluate_many(&self, xs: &[Vec<f64>], cancel: &Cancel) -> Vec<(f64, RunStatus, String)> {
        use rayon::prelude::*;
        let chunk = crate::batch::chunk_len(
            xs.len(),
            rayon::current_num_threads(),
            crate::batch::f32_lanes(&self.base),
        );
        // a batch of one costs the narrow kernel's whole width: the scalar engine is cheaper
        if chunk >= 2 && self.requirement.batched() {
            xs.par_chunks(chunk)
                .flat_map_iter(|chunk| {
                    let scs = chunk.iter().map(|x| self.scenario(x)).collect();
                    self.requirement
                        .run_many(scs, cancel)
                        .into_iter()
                        .map(|r| match r {
                            Ok((r, rho)) => (rho, r.run_status(), r.failure_note()),
                            Err(why) => (f64::INFINITY, RunStatus::Invalid, why),
                        })
                        .collect::<Vec<_>>()
                })
                .collect()
        } else {
            xs.par_iter().map(|x| self.evaluate(x, cancel)).collect()
        }
    }

    /// Records a generation or batch; the number of the first counterexample in it, if any
    /// (candidates count in the order they were drawn, as a sequential search would meet
    /// them).
    fn take(
        &self,
        history: &mut Vec<Evaluation>,
        xs: Vec<Vec<f64>>,
        results: Vec<(f64, RunStatus, String)>,
        restart: usize,
        generation: usize,
    ) -> Option<usize> {
        let before = history.len();
        self.record(
            history,
            xs.into_iter().zip(results).collect(),
            restart,
            generation,
        );
        let first = history[before..]
            .iter()
            .find(|e| e.rho < 0.0)
            .map(|e| e.number);
        if let (Some(k), true) = (first, self.file.stop_at_falsified) {
            // those after the first counterexample ran in its batch: not counted
            history.truncate(k);
        }
        first
    }

    /// Uniform random search: draw i is point i of the seed's stream, run in batches over the
    /// cores.
    fn random(&self, progress: Progress<'_>, cancel: &Cancel) -> Outcome {
        let d = self.file.search.len();
        let budget = self.file.budget;
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(self.file.seed);
        let batch = 4 * crate::batch::LANES;
        let mut history = Vec::new();
        let mut falsified_after = None;
        let mut generation = 0;
        while history.len() < budget && !cancel.is_cancelled() {
            let n = batch.min(budget - history.len());
            let xs: Vec<Vec<f64>> = (0..n)
                .map(|_| {
                    let z: Vec<f64> = (0..d).map(|_| rng.random::<f64>()).collect();
                    x_of(&self.file.search, &z)
                })
                .collect();
            let results = self.evaluate_many(&xs, cancel);
            if cancel.is_cancelled() {
                break;
            }
            let first = self.take(&mut history, xs, results, 0, generation);
            generation += 1;
            falsified_after = falsified_after.or(first);
            progress(history.len(), budget, Self::lowest(&history));
            if first.is_some() && self.file.stop_at_falsified {
                break;
            }
        }
        Outcome {
            history,
            best: None,
            falsified_after,
            restarts: 0,
            interrupted: false,
        }
    }

    /// CMA-ES with IPOP restarts on the unit cube of the box, a generation scored as one batch.
    fn cmaes(&self, progress: Progress<'_>, cancel: &Cancel) -> Outcome {
        let budget = self.file.budget;
        let d = self.file.search.len();
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(self.file.seed ^ 0xFA15_1F1E);
        let mut history: Vec<Evaluation> = Vec::new();
        let mut falsified_after = None;
        let mut restart = 0;
        let mut z0 = z_of(&self.file.search, &self.initial_x());
        'restarts: while history.len() < budget && !cancel.is_cancelled() {
            let pop = self.population().saturating_mul(1 << restart.min(16));
            let mut es = Cma::new(&z0, 0.3, pop, self.file.seed.wrapping_add(restart as u64));
            loop {
                let mut zs = es.ask();
                // the budget's last generation is cut short
                zs.truncate(budget - history.len());
                let xs: Vec<Vec<f64>> = zs.iter().map(|z| x_of(&self.file.search, z)).collect();
                let results = self.evaluate_many(&xs, cancel);
                if cancel.is_cancelled() {
                    break 'restarts;
                }
                let costs: Vec<f64> = results
                    .iter()
                    .zip(&zs)
                    .map(|(r, z)| finite(r.0) + 1e3 * outside2(z))
                    .collect();
                let g = es.generation();
                let first = self.take(&mut history, xs, results, restart, g);
                falsified_after = falsified_after.or(first);
                progress(history.len(), budget, Self::lowest(&history));
                if (first.is_some() && self.file.stop_at_falsified) || history.len() >= budget {
                    break 'restarts;
                }
                if es.tell(&costs).is_some() {
                    break;
                }
            }
            restart += 1;
            z0 = (0..d).map(|_| rng.random::<f64>()).collect();
        }
        Outcome {
            history,
            best: None,
            falsified_after,
            restarts: restart,
            interrupted: false,
        }
    }

    /// The counterexample (or the best candidate) as a runnable scenario, named after the
    /// falsification.
    pub fn counterexample(&self, e: &Evaluation) -> Result<Scenario, Error> {
        let mut sc = self
            .scenario(&e.x)
            .map_err(|m| study_error(&self.file.name, "search", m))?;
        sc.name = format!("{}-counterexample", self.file.name);
        sc.description = format!(
            "{}: rho = {:e} of `{}` at {}",
            self.file.name,
            e.rho,
            self.file.requirement,
            self.file
                .search
                .iter()
                .zip(&e.x)
                .map(|(p, v)| format!("{} = {v}", p.path))
                .collect::<Vec<_>>()
                .join(", ")
        );
        Ok(sc)
    }
}
