//! A requirement in STL (docs/requirements.md) bound to single-link runs: its signals are the
//! trace's columns (`e`, `q`, `u`, `s`, `f_hat`, … — [`crate::sim::trace::COLUMNS`]), and it
//! is monitored online as a run goes ([`crate::stl::Monitor`] as the run's recorder), so no
//! trace is kept whatever the run's length.
//!
//! A run's robustness ρ is ρ(0) over its recorded rows (every `simulation.output_every` steps,
//! the final instant included — the rows `trace.csv` has, so `rsmc check` on that file gives
//! the same number: to the CSV's ten digits, or bit for bit on `trace.npy`). A run that failed (the state left its bound, a non-finite
//! value) violated every requirement: ρ = −∞. An interrupted run has no ρ (NaN).

use crate::run::run_guarded_into;
use crate::scenario::kinds::SolverKind;
use crate::sim::record::Recorder;
use crate::sim::trace::{Trace, TraceRow, COLUMNS};
use crate::stl::{self, Formula, Monitor};
use crate::{Cancel, RunResult, RunStatus, Scenario};

/// The name of the robustness among a study's metrics.
pub const RHO: &str = "rho";

/// A parsed requirement over the single link's trace columns.
#[derive(Clone, Debug)]
pub struct Requirement {
    /// As written.
    pub text: String,
    formula: Formula,
    columns: Vec<usize>,
}

impl Requirement {
    /// Parses `text`; the message names the column and token, or the unknown signal with the
    /// trace's columns.
    pub fn parse(text: &str) -> Result<Requirement, String> {
        let formula = stl::parse(text).map_err(|e| e.to_string())?;
        let mut columns = Vec::new();
        for s in formula.signals() {
            match COLUMNS.iter().position(|c| *c == s) {
                Some(i) => columns.push(i),
                None => {
                    return Err(format!(
                        "unknown signal `{s}`; a single-link trace has {}",
                        COLUMNS.join(", ")
                    ))
                }
            }
        }
        Ok(Requirement {
            text: text.to_string(),
            formula,
            columns,
        })
    }

    /// The formula.
    pub fn formula(&self) -> &Formula {
        &self.formula
    }

    /// A monitor for the rows of `sc`'s run, or why its rows cannot be monitored.
    pub fn monitor(&self, sc: &Scenario) -> Result<RequirementRecorder, String> {
        if sc.simulation.solver != SolverKind::Rk4 {
            return Err(
                "a requirement is monitored on fixed-step runs: simulation.solver = \"rk4\"".into(),
            );
        }
        let cfg = crate::scenario::setup::loop_config(sc);
        let every = cfg.output_every.get() as u64;
        let steps = crate::sim::engine::steps_of(&cfg);
        if steps % every != 0 {
            return Err(format!(
                "simulation.output_every = {every} does not divide the run's {steps} steps, so \
                 its rows are not evenly spaced; allowed: a divisor of duration / dt"
            ));
        }
        let h = sc.simulation.dt * every as f64;
        let monitor = Monitor::new(&self.formula, h).map_err(|e| e.to_string())?;
        Ok(RequirementRecorder {
            monitor,
            columns: self.columns.clone(),
            sample: vec![0.0; self.columns.len()],
            trace: None,
        })
    }

    /// Runs `sc` with the requirement monitored: the result (its trace kept when
    /// `keep_trace`) and ρ.
    pub fn run(
        &self,
        sc: &Scenario,
        keep_trace: bool,
        cancel: &Cancel,
    ) -> Result<(RunResult, f64), String> {
        let mut rec = self.monitor(sc)?;
        if keep_trace {
            rec.trace = Some(Trace::default());
        }
        let mut r = run_guarded_into(sc, &mut rec, cancel);
        if let Some(t) = rec.trace.take() {
            r.output.trace = t;
        }
        let rho = rec.robustness(r.run_status());
        Ok((r, rho))
    }
}

impl Requirement {
    /// Does the batched kernel give this requirement's signals ([`crate::batch::ROW_SIGNALS`])?
    pub fn batched(&self) -> bool {
        self.formula
            .signals()
            .iter()
            .all(|s| crate::batch::ROW_SIGNALS.contains(&s.as_str()))
    }

    /// Runs `items` with the requirement monitored, in order: on the batched kernel where it
    /// supports the scenario and gives the requirement's signals (the same rows, the same ρ as
    /// the scalar engine — tested), else on the scalar engine with the monitor as recorder. A
    /// refused item keeps its message.
    pub fn run_many(
        &self,
        items: Vec<Result<Scenario, String>>,
        cancel: &Cancel,
    ) -> Vec<Result<(RunResult, f64), String>> {
        let items: Vec<Result<Scenario, String>> = items
            .into_iter()
            .map(|s| s.and_then(|sc| self.monitor(&sc).map(|_| sc)))
            .collect();
        if !self.batched() {
            return items
                .into_iter()
                .map(|s| s.and_then(|sc| self.run(&sc, false, cancel)))
                .collect();
        }
        let ok: Vec<Scenario> = items
            .iter()
            .filter_map(|s| s.as_ref().ok().cloned())
            .collect();
        let isa = crate::batch::Isa::detect();
        let mut results =
            crate::batch::run_many_monitored(&ok, Some(&self.formula), isa, cancel).into_iter();
        items
            .into_iter()
            .map(|s| {
                let sc = s?;
                let (r, rho) = results
                    .next()
                    .expect("run_many_monitored returns one result per scenario");
                match rho {
                    Some(rho) => {
                        let rho = judged(r.run_status(), rho);
                        Ok((r, rho))
                    }
                    // the scalar engine ran it: run it again with the monitor
                    None => self.run(&sc, false, cancel),
                }
            })
            .collect()
    }
}

/// ρ of a run that ended with `status`, from the ρ of its rows: −∞ failed, NaN interrupted.
fn judged(status: RunStatus, rho: f64) -> f64 {
    match status {
        RunStatus::Completed => rho,
        RunStatus::Failed => f64::NEG_INFINITY,
        _ => f64::NAN,
    }
}

/// The recorder that feeds a run's rows to a requirement's monitor.
#[derive(Clone, Debug)]
pub struct RequirementRecorder {
    monitor: Monitor,
    columns: Vec<usize>,
    sample: Vec<f64>,
    trace: Option<Trace>,
}

impl RequirementRecorder {
    /// ρ of the run that ended with `status` (−∞ failed, NaN interrupted).
    pub fn robustness(self, status: RunStatus) -> f64 {
        judged(status, self.monitor.robustness().unwrap_or(f64::NAN))
    }
}

impl Recorder for RequirementRecorder {
    #[inline]
    fn record(&mut self, row: &TraceRow) -> bool {
        for (s, &c) in self.sample.iter_mut().zip(&self.columns) {
            *s = row.value(c);
        }
        self.monitor.push(&self.sample);
        if let Some(t) = &mut self.trace {
            t.rows.push(*row);
        }
        true
    }
}
