//! Running a scenario: the dispatch from a scenario to the typed simulation.

use serde::Serialize;

use crate::scenario::kinds::{SolverKind, SwitchKind};
use crate::scenario::nodes::{self, WithNodes};
use crate::scenario::setup;
use crate::scenario::spec::{ControllerSpec, RsmcSpec, Scenario};
use crate::sim::dop853::{simulate_adaptive, AdaptiveOptions};
use crate::sim::engine::{rows_of, simulate_into, RunOutput, Status};
use crate::sim::record::Recorder;
use crate::sim::trace::Trace;

/// A finished (or failed) run of one scenario.
#[derive(Clone, Debug)]
pub struct RunResult {
    /// The scenario as run (resolved: every parameter decided).
    pub scenario: Scenario,
    /// The controller's display name.
    pub controller: String,
    /// Trace, metrics, status, counters.
    pub output: RunOutput,
    /// What the reader of the result should know (solver substitutions, floors, limits).
    pub notes: Vec<String>,
}

/// The flat summary written as `metrics.json`.
#[derive(Clone, Debug, Serialize)]
pub struct Summary<'a> {
    /// Scenario name.
    pub scenario: &'a str,
    /// Controller name.
    pub controller: &'a str,
    /// "completed", "failed" or "interrupted".
    pub status: &'static str,
    /// Failure reason, if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub failure: Option<String>,
    /// Indices.
    #[serde(flatten)]
    pub metrics: crate::sim::metrics::Metrics,
    /// Controller updates.
    pub steps: u64,
    /// Updates with ĝ floored.
    pub g_floor_steps: u64,
    /// Updates with u limited.
    pub saturated_steps: u64,
    /// Notes.
    pub notes: &'a [String],
}

impl RunResult {
    /// `true` when the run reached its end time.
    pub fn completed(&self) -> bool {
        self.output.status == Status::Completed
    }

    /// "completed", "failed" or "interrupted".
    pub fn status_word(&self) -> &'static str {
        match self.output.status {
            Status::Completed => "completed",
            Status::Failed { .. } => "failed",
            Status::Interrupted { .. } => "interrupted",
        }
    }

    /// The flat summary of this run.
    pub fn summary(&self) -> Summary<'_> {
        let c = &self.output.counters;
        Summary {
            scenario: &self.scenario.name,
            controller: &self.controller,
            status: self.status_word(),
            failure: match &self.output.status {
                Status::Failed { t, reason } => Some(format!("at t = {t:.6} s: {reason}")),
                Status::Interrupted { t } => Some(format!("interrupted at t = {t:.6} s")),
                Status::Completed => None,
            },
            metrics: self.output.metrics,
            steps: c.steps,
            g_floor_steps: c.g_floor_steps,
            saturated_steps: c.saturated_steps,
            notes: &self.notes,
        }
    }

    /// `metrics.json` text.
    pub fn metrics_json(&self) -> String {
        serde_json::to_string_pretty(&self.summary())
            .unwrap_or_else(|e| format!("{{\"error\":\"{e}\"}}"))
    }
}

/// The RSMC run for the node count of its spec.
struct RsmcRun<'a> {
    sc: &'a Scenario,
    spec: &'a RsmcSpec,
    notes: &'a mut Vec<String>,
    rec: &'a mut dyn Recorder,
}

impl WithNodes for RsmcRun<'_> {
    type Output = RunOutput;
    fn call<const N: usize, const M: usize>(self) -> RunOutput {
        let sc = self.sc;
        let plant = setup::plant(sc);
        let ctl = setup::rsmc::<N, M>(self.spec);
        let mut env = setup::environment(sc);
        let cfg = setup::loop_config(sc);
        match sc.simulation.solver {
            SolverKind::Rk4 => {
                simulate_into(&plant, setup::plant_x0(sc), &ctl, &mut env, &cfg, self.rec)
            }
            SolverKind::Adaptive => {
                let m = &sc.simulation;
                let (out, note) = simulate_adaptive(
                    &plant,
                    setup::plant_x0(sc),
                    &ctl,
                    &env,
                    &cfg,
                    AdaptiveOptions {
                        eps: m.smooth_eps,
                        rtol: m.rtol,
                        atol: m.atol,
                    },
                    self.rec,
                );
                self.notes.push(note);
                out
            }
        }
    }
}

/// Runs `scenarios` on every core (rayon), each guarded as [`run_guarded`]; results in order.
pub fn run_all(scenarios: &[Scenario]) -> Vec<RunResult> {
    use rayon::prelude::*;
    scenarios.par_iter().map(run_guarded).collect()
}

/// Runs a validated scenario, turning a panic inside the run (a bug) into a failed result so
/// that multi-run commands record it and go on.
pub fn run_guarded(sc: &Scenario) -> RunResult {
    let mut trace = Trace::with_capacity(rows_of(&setup::loop_config(sc)));
    let mut r = run_guarded_into(sc, &mut trace);
    r.output.trace = trace;
    r
}

/// [`run_guarded`] with the rows handed to `rec` as the run goes (the result's trace is
/// empty).
pub fn run_guarded_into(sc: &Scenario, rec: &mut dyn Recorder) -> RunResult {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| run_into(sc, rec))) {
        Ok(r) => r,
        Err(p) => {
            let what = p
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| p.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            let reason = format!("internal error (please report): {what}");
            let mut output = failed_output(reason.clone());
            output.status = Status::Failed {
                t: f64::NAN,
                reason: reason.clone(),
            };
            RunResult {
                scenario: sc.clone(),
                controller: sc.controller.display_name().to_string(),
                output,
                notes: vec![format!("FAILED: {reason}")],
            }
        }
    }
}

/// Runs a validated scenario, every recorded row kept in the result's trace.
pub fn run(sc: &Scenario) -> RunResult {
    let mut trace = Trace::with_capacity(rows_of(&setup::loop_config(sc)));
    let mut r = run_into(sc, &mut trace);
    r.output.trace = trace;
    r
}

/// Runs a validated scenario, handing its rows to `rec` as the run goes (the result's trace
/// is empty): [`Trace`] keeps them, [`crate::sim::record::Discard`] drops them,
/// [[`crate::io::stream::Streamed`]] writes them to disk.
pub fn run_into(sc: &Scenario, rec: &mut dyn Recorder) -> RunResult {
    let mut notes = Vec::new();
    let output = match &sc.controller {
        ControllerSpec::RsmcNq(c) => {
            let obs = &c.observer;
            if obs.robust_switch == SwitchKind::Tanh && sc.simulation.solver == SolverKind::Rk4 {
                notes.push(format!(
                    "robust term: sign(ỹ) smoothed to tanh(ỹ/{:e}) in observer and control law",
                    obs.robust_eps
                ));
            }
            let job = RsmcRun {
                sc,
                spec: c,
                notes: &mut notes,
                rec,
            };
            match nodes::dispatch(c.rbf.nodes, obs.regressor_filter, job) {
                Some(out) => out,
                None => failed_output(format!(
                    "controller.rbf.nodes = {} is not one of {:?}",
                    c.rbf.nodes,
                    nodes::SUPPORTED_NODES
                )),
            }
        }
        ControllerSpec::Smc(c) => {
            let plant = setup::plant(sc);
            let mut env = setup::environment(sc);
            let cfg = setup::loop_config(sc);
            let ctl = setup::smc(c, plant.gravity);
            simulate_into(&plant, setup::plant_x0(sc), &ctl, &mut env, &cfg, rec)
        }
        ControllerSpec::Pid(c) => {
            let plant = setup::plant(sc);
            let mut env = setup::environment(sc);
            let cfg = setup::loop_config(sc);
            simulate_into(&plant, setup::plant_x0(sc), c, &mut env, &cfg, rec)
        }
    };
    let controller = sc.controller.display_name().to_string();
    outcome_notes(&output, &mut notes);
    RunResult {
        scenario: sc.clone(),
        controller,
        output,
        notes,
    }
}

/// The notes every run carries about its counters and status (floor, limit, non-finite law
/// values, failure or interruption).
pub fn outcome_notes(output: &RunOutput, notes: &mut Vec<String>) {
    let c = &output.counters;
    let share = |n: u64| 100.0 * n as f64 / c.steps.max(1) as f64;
    if c.g_floor_steps > 0 {
        notes.push(format!(
            "ĝ at its floor g_min (held there by the projection, the law dividing by g_min) \
             in {} of {} updates ({:.2} %)",
            c.g_floor_steps,
            c.steps,
            share(c.g_floor_steps)
        ));
    }
    if c.saturated_steps > 0 {
        notes.push(format!(
            "u limited in {} of {} updates ({:.2} %)",
            c.saturated_steps,
            c.steps,
            share(c.saturated_steps)
        ));
    }
    if c.nonfinite_steps > 0 {
        notes.push(format!(
            "the control law produced a non-finite value in {} updates (replaced by a finite one)",
            c.nonfinite_steps
        ));
    }
    match &output.status {
        Status::Failed { t, reason } => notes.push(format!("FAILED at t = {t:.6} s: {reason}")),
        Status::Interrupted { t } => notes.push(format!("interrupted at t = {t:.6} s")),
        Status::Completed => {}
    }
}

pub(crate) fn failed_output(reason: String) -> RunOutput {
    RunOutput {
        trace: Default::default(),
        metrics: Default::default(),
        status: Status::Failed { t: 0.0, reason },
        counters: Default::default(),
    }
}
