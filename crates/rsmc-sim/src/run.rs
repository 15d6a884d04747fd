//! Running a scenario: the dispatch from a scenario to the typed simulation.

use serde::Serialize;

use crate::scenario::kinds::{PrecisionKind, SolverKind, SwitchKind};
use crate::scenario::nodes::{self, WithNodes};
use crate::scenario::setup;
use crate::scenario::spec::{ControllerSpec, RsmcSpec, Scenario};
use crate::sim::cancel::Cancel;
use crate::sim::dop853::{simulate_adaptive, AdaptiveOptions};
use crate::sim::engine::{rows_of, simulate_into, RunOutput, Status};
use crate::sim::record::Recorder;
use crate::sim::trace::Trace;

/// How one run of a study ended: the status column of `samples.csv` and `points.csv`, the
/// tuning history's failures, the manifest. [`Status`] is the engine's, with the time and the
/// reason; this is its kind, plus [`RunStatus::Invalid`] for a study's scenario that was
/// refused before it ran (a drawn parameter outside its range).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum RunStatus {
    /// Reached the end time.
    Completed,
    /// Stopped by a numerical failure (the run's notes say when and why).
    Failed,
    /// Stopped by a cancel request.
    Interrupted,
    /// Not run: the scenario was refused (the failure text says which field and why).
    Invalid,
}

impl RunStatus {
    /// Every status, in this order.
    pub const ALL: [RunStatus; 4] = [
        RunStatus::Completed,
        RunStatus::Failed,
        RunStatus::Interrupted,
        RunStatus::Invalid,
    ];

    /// The word in CSV files and manifests.
    pub fn name(self) -> &'static str {
        match self {
            RunStatus::Completed => "completed",
            RunStatus::Failed => "failed",
            RunStatus::Interrupted => "interrupted",
            RunStatus::Invalid => "invalid",
        }
    }

    /// The status written as `s` ([`RunStatus::name`]).
    pub fn from_name(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|x| x.name() == s)
    }
}

impl std::fmt::Display for RunStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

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

    /// Why the run failed or stopped, from its status (empty for a completed run).
    pub fn failure_note(&self) -> String {
        status_note(&self.output.status).unwrap_or_default()
    }

    /// How the run ended, as a study records it.
    pub fn run_status(&self) -> RunStatus {
        match self.output.status {
            Status::Completed => RunStatus::Completed,
            Status::Failed { .. } => RunStatus::Failed,
            Status::Interrupted { .. } => RunStatus::Interrupted,
        }
    }

    /// "completed", "failed" or "interrupted".
    pub fn status_word(&self) -> &'static str {
        self.run_status().name()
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
    cancel: &'a Cancel,
}

impl WithNodes for RsmcRun<'_> {
    type Output = RunOutput;
    fn call<const N: usize, const M: usize>(self) -> RunOutput {
        let sc = self.sc;
        let plant = setup::plant(sc);
        let ctl = setup::rsmc::<N, M>(self.spec);
        let mut env = setup::environment(sc);
        let mut cfg = setup::loop_config(sc);
        cfg.cancel = self.cancel.clone();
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
pub fn run_all(scenarios: &[Scenario], cancel: &Cancel) -> Vec<RunResult> {
    use rayon::prelude::*;
    scenarios
        .par_iter()
        .map(|sc| run_guarded_with(sc, cancel))
        .collect()
}

/// Runs a validated scenario, turning a panic inside the run (a bug) into a failed result so
/// that multi-run commands record it and go on.
pub fn run_guarded(sc: &Scenario) -> RunResult {
    let mut trace = Trace::with_capacity(rows_of(&setup::loop_config(sc)));
    let mut r = run_guarded_into(sc, &mut trace, &Cancel::never());
    r.output.trace = trace;
    r
}

/// [`run_guarded`] polling `cancel`, every recorded row kept.
pub fn run_guarded_with(sc: &Scenario, cancel: &Cancel) -> RunResult {
    let mut trace = Trace::with_capacity(rows_of(&setup::loop_config(sc)));
    let mut r = run_guarded_into(sc, &mut trace, cancel);
    r.output.trace = trace;
    r
}

/// [`run_guarded`] with the rows handed to `rec` as the run goes (the result's trace is
/// empty).
pub fn run_guarded_into(sc: &Scenario, rec: &mut dyn Recorder, cancel: &Cancel) -> RunResult {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| run_into(sc, rec, cancel))) {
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
            let notes = status_note(&output.status).into_iter().collect();
            RunResult {
                scenario: sc.clone(),
                controller: sc.controller.display_name().to_string(),
                output,
                notes,
            }
        }
    }
}

/// Runs a validated scenario, every recorded row kept in the result's trace.
pub fn run(sc: &Scenario) -> RunResult {
    let mut trace = Trace::with_capacity(rows_of(&setup::loop_config(sc)));
    let mut r = run_into(sc, &mut trace, &Cancel::never());
    r.output.trace = trace;
    r
}

/// Runs a validated scenario, handing its rows to `rec` as the run goes (the result's trace
/// is empty): [`Trace`] keeps them, [`crate::sim::record::Discard`] drops them,
/// [[`crate::io::stream::Streamed`]] writes them to disk.
/// `cancel` is polled as the run goes; a triggered token ends it as interrupted.
pub fn run_into(sc: &Scenario, rec: &mut dyn Recorder, cancel: &Cancel) -> RunResult {
    let mut notes = Vec::new();
    if sc.simulation.precision == PrecisionKind::F32 {
        // the scalar engine computes in f64: running it here would give f64 results to a
        // scenario that asked for f32 lanes
        let output = failed_output(
            "simulation.precision = \"f32\" runs on the batched engine only (rsmc montecarlo, \
             sweep, tune, falsify); this run is on the scalar engine, which computes in f64: \
             set simulation.precision = \"f64\""
                .into(),
        );
        return RunResult {
            scenario: sc.clone(),
            controller: sc.controller.display_name().to_string(),
            notes: status_note(&output.status).into_iter().collect(),
            output,
        };
    }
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
                cancel,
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
            let mut cfg = setup::loop_config(sc);
            cfg.cancel = cancel.clone();
            let ctl = setup::smc(c, plant.gravity);
            simulate_into(&plant, setup::plant_x0(sc), &ctl, &mut env, &cfg, rec)
        }
        ControllerSpec::Pid(c) => {
            let plant = setup::plant(sc);
            let mut env = setup::environment(sc);
            let mut cfg = setup::loop_config(sc);
            cfg.cancel = cancel.clone();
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
pub(crate) fn outcome_notes(output: &RunOutput, notes: &mut Vec<String>) {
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
    notes.extend(status_note(&output.status));
}

/// The note a status gives: why a run failed (with the time, when it is known) or when it was
/// interrupted; none for a completed run.
pub fn status_note(status: &Status) -> Option<String> {
    match status {
        Status::Failed { t, reason } if t.is_nan() => Some(format!("FAILED: {reason}")),
        Status::Failed { t, reason } => Some(format!("FAILED at t = {t:.6} s: {reason}")),
        Status::Interrupted { t } => Some(format!("interrupted at t = {t:.6} s")),
        Status::Completed => None,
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

/// Runs an arm scenario (docs/arms.md): the closed loop of `sim::arm` it describes, every
/// control sample recorded.
pub fn run_arm(
    sc: &crate::scenario::arm::ArmScenario,
    cancel: &Cancel,
) -> Result<crate::sim::arm::ArmRun, crate::error::Error> {
    sc.to_loop().run(sc.metrics_tail, cancel)
}
