//! Scenarios: one experiment as a TOML file — plant, reference, controller, sensor,
//! disturbance, actuator and simulation settings.
//!
//! Every field has a default (the paper's value, or the textbook program's, or ours — see
//! `scenarios/README.md` for the source of each); unknown fields are rejected; fields that do
//! not apply to the chosen `kind` are rejected; every number is range-checked, and errors name
//! the file, the line, the field, the value and the allowed range.

use serde::{Deserialize, Serialize};

use crate::error::ScenarioError;

/// A whole experiment.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Short identifier used in tables and file names.
    pub name: String,
    /// One line on what the scenario shows.
    #[serde(default)]
    pub description: String,
    /// Simulated time (s).
    pub duration: f64,
    /// The robot.
    #[serde(default)]
    pub plant: PlantCfg,
    /// The desired trajectory x1d(t).
    pub reference: ReferenceCfg,
    /// The control law and its parameters.
    pub controller: ControllerCfg,
    /// Position (and rate) measurement.
    #[serde(default)]
    pub sensor: SensorCfg,
    /// The disturbance d(t) of eq. (3).
    #[serde(default)]
    pub disturbance: DisturbanceCfg,
    /// Torque limits.
    #[serde(default)]
    pub actuator: ActuatorCfg,
    /// Solver and output settings.
    #[serde(default)]
    pub simulation: SimulationCfg,
}

/// The single-link robot (eqs. 1–3).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct PlantCfg {
    /// Moment of inertia J (kg·m²), > 0.
    #[serde(rename = "J")]
    pub j: f64,
    /// Mass m (kg), > 0.
    pub m: f64,
    /// Length l (m), > 0.
    pub l: f64,
    /// Gravity g (m/s²), ≥ 0.
    pub g: f64,
    /// q(0) (rad).
    pub q0: f64,
    /// q̇(0) (rad/s).
    pub qdot0: f64,
}

impl Default for PlantCfg {
    fn default() -> Self {
        Self {
            j: 0.5,
            m: 1.0,
            l: 1.0,
            g: 9.8,
            q0: 0.0,
            qdot0: 0.0,
        }
    }
}

/// Kinds of reference.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum ReferenceKind {
    /// `amplitude` from `t0` on.
    Step,
    /// `offset + amplitude sin(omega t + phase)`.
    Sine,
    /// Quintic smooth step of `amplitude` over `transition` seconds from `t0`.
    QuinticStep,
}

/// The desired trajectory.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ReferenceCfg {
    /// step | sine | quintic_step.
    pub kind: ReferenceKind,
    /// Height or amplitude (rad).
    #[serde(default = "one_tenth")]
    pub amplitude: f64,
    /// Start time (step, quintic_step) (s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub t0: Option<f64>,
    /// ω (sine) (rad/s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub omega: Option<f64>,
    /// Phase (sine) (rad).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phase: Option<f64>,
    /// Offset (sine) (rad).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub offset: Option<f64>,
    /// Transition time (quintic_step) (s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub transition: Option<f64>,
}

fn one_tenth() -> f64 {
    0.1
}

/// Kinds of controller.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum ControllerKind {
    /// The paper's RSMC-NQ-ARBFNN-O (eq. 38).
    RsmcNq,
    /// The model-based "traditional SMC" baseline.
    Smc,
    /// PID with derivative filter and anti-windup.
    Pid,
}

/// Reaching laws.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum ReachingKind {
    /// ṡ = −η σ(s).
    Constant,
    /// ṡ = −η σ(s) − μ s.
    Exponential,
    /// ṡ = −η |s|^p σ(s) − μ s.
    Power,
}

/// Switching functions.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum SwitchKind {
    /// sign(s).
    Sign,
    /// tanh(s / width).
    Tanh,
    /// sat(s / width).
    Saturation,
}

/// The control law. Fields are optional: what is left out takes the default of the chosen
/// `kind`; a field that does not apply to `kind` is an error.
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ControllerCfg {
    /// rsmc_nq | smc | pid.
    pub kind: Option<ControllerKind>,
    /// λ > 0 (rsmc_nq, smc).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lambda: Option<f64>,
    /// Reaching law (rsmc_nq, smc).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reaching: Option<ReachingKind>,
    /// η ≥ 0: switching gain (the SMC baseline's k).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eta: Option<f64>,
    /// μ ≥ 0 (exponential, power).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mu: Option<f64>,
    /// Exponent p of the power law, 0 < p < 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub p: Option<f64>,
    /// σ(s) (rsmc_nq, smc).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub switching: Option<SwitchKind>,
    /// Width α (tanh) or φ (saturation) of σ(s), > 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub width: Option<f64>,
    /// Controller-side limit |u| ≤ u_max (N·m), > 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub u_max: Option<f64>,
    /// SMC nominal model: Ĵ (kg·m²).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nominal_j: Option<f64>,
    /// SMC nominal model: m̂ (kg).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nominal_m: Option<f64>,
    /// SMC nominal model: l̂ (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nominal_l: Option<f64>,
    /// PID: Kp ≥ 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kp: Option<f64>,
    /// PID: Ki ≥ 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ki: Option<f64>,
    /// PID: Kd ≥ 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kd: Option<f64>,
    /// PID: derivative filter τ > 0 (s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tau: Option<f64>,
    /// PID: anti-windup gain Kt ≥ 0 (1/s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kt: Option<f64>,
    /// PID: differentiate −y instead of e.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub derivative_on_measurement: Option<bool>,
    /// rsmc_nq: the observer (eqs. 8–10).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub observer: Option<ObserverCfg>,
    /// rsmc_nq: the RBF network (eqs. 5, 7).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rbf: Option<RbfCfg>,
}

/// The adaptive observer (eqs. 8–10).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct ObserverCfg {
    /// K1 (paper: 400).
    pub k1: f64,
    /// K2 (paper: 800).
    pub k2: f64,
    /// D1 ≥ 0 (paper's D = 0.8).
    pub d1: f64,
    /// D2 ≥ 0 (paper's D = 0.8).
    pub d2: f64,
    /// diag(F1) > 0 (DESIGN.md: 500).
    pub f1: f64,
    /// diag(F2) > 0 (DESIGN.md: 50).
    pub f2: f64,
    /// κ1 ≥ 0 (0.01).
    pub kappa1: f64,
    /// κ2 ≥ 0 (0.01).
    pub kappa2: f64,
    /// Floor under ĝ, > 0.
    pub g_min: f64,
    /// sign (paper) or tanh (smoothed, width `robust_eps`).
    pub robust_switch: SwitchKind,
    /// ε of the smoothed robust switch, > 0.
    pub robust_eps: f64,
    /// Use the filtered regressor h̄̇ = h − a h̄ in the adaptation law.
    pub regressor_filter: bool,
    /// a > 0 of the regressor filter.
    pub filter_a: f64,
    /// x̂(0).
    pub x_hat0: [f64; 2],
    /// ĝ(0), > 0: sets the uniform Ŵ2(0) (default 1/J of the default plant).
    pub g_hat0: f64,
    /// Every component of Ŵ1(0).
    pub w1_0: f64,
}

impl Default for ObserverCfg {
    fn default() -> Self {
        Self {
            k1: 400.0,
            k2: 800.0,
            d1: 0.8,
            d2: 0.8,
            f1: 500.0,
            f2: 50.0,
            kappa1: 0.01,
            kappa2: 0.01,
            g_min: 0.05,
            robust_switch: SwitchKind::Sign,
            robust_eps: 1e-3,
            regressor_filter: false,
            filter_a: 0.5,
            x_hat0: [0.0, 0.0],
            g_hat0: 2.0,
            w1_0: 0.0,
        }
    }
}

/// The RBF network: `nodes` centres equally spaced on [centre_min, centre_max] in both
/// coordinates, width `b`.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct RbfCfg {
    /// Node count (supported: see [`crate::setup::SUPPORTED_NODES`]).
    pub nodes: usize,
    /// First centre (paper: −1).
    pub centre_min: f64,
    /// Last centre (paper: 1).
    pub centre_max: f64,
    /// Width b > 0 (paper: 5).
    pub b: f64,
}

impl Default for RbfCfg {
    fn default() -> Self {
        Self {
            nodes: 7,
            centre_min: -1.0,
            centre_max: 1.0,
            b: 5.0,
        }
    }
}

/// The position sensor.
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct SensorCfg {
    /// Standard deviation of white noise on y (rad), ≥ 0.
    pub noise_std: f64,
    /// Standard deviation of white noise on the measured rate (rad/s), ≥ 0 (SMC only reads it).
    pub velocity_noise_std: f64,
    /// Seed of the noise generators.
    pub seed: u64,
    /// Quantisation step of y (rad), ≥ 0; 0 = off.
    pub quantization: f64,
    /// Delay of the measurement in samples.
    pub delay_samples: usize,
}

/// Kinds of disturbance d(t) (an acceleration, entering as `b (f + g u + d)` in eq. 3).
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum DisturbanceKind {
    /// d = 0 (the paper).
    #[default]
    None,
    /// d = value.
    Constant,
    /// d = value for t ≥ t0.
    Step,
    /// d = value · sin(omega t).
    Sine,
    /// White noise of standard deviation `value`, held over each step, seeded.
    WhiteNoise,
}

/// The disturbance d(t).
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct DisturbanceCfg {
    /// none | constant | step | sine | white_noise.
    #[serde(default)]
    pub kind: DisturbanceKind,
    /// Level, amplitude or standard deviation (rad/s²).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub value: Option<f64>,
    /// Step time (s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub t0: Option<f64>,
    /// ω (rad/s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub omega: Option<f64>,
    /// Seed (white_noise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
}

/// The actuator.
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ActuatorCfg {
    /// Physical torque limit |u| ≤ u_max (N·m), > 0; none by default (the paper gives none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub u_max: Option<f64>,
}

/// How the loop is simulated.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// Plant and controller integrated together as one ODE (u and σ(ỹ) held over a step).
    #[default]
    Continuous,
    /// The controller ticks every `dt` via its `step`; the plant is integrated with
    /// `plant_substeps` RK4 steps in between, u held.
    Sampled,
}

/// Integrators.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum SolverKind {
    /// Fixed-step RK4 (the hot loop).
    #[default]
    Rk4,
    /// Adaptive Dormand–Prince 8(5,3) from `differential-equations` (continuous mode,
    /// rsmc_nq only): u is evaluated continuously and sign(ỹ) is replaced by
    /// tanh(ỹ/smooth_eps).
    Adaptive,
}

/// Controller discretisation in sampled mode (see `rsmc_core::controller::Discretization`
/// for why forward Euler is the default).
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum DiscretizationKind {
    /// Forward Euler: the discrete observer on consistent samples.
    #[default]
    Euler,
    /// RK4 with the sample held over the stages.
    Rk4,
}

/// Solver and output settings.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct SimulationCfg {
    /// continuous | sampled.
    pub mode: Mode,
    /// rk4 | adaptive.
    pub solver: SolverKind,
    /// RK4 step (continuous) or controller period (sampled) (s).
    pub dt: f64,
    /// Plant RK4 steps per controller period (sampled).
    pub plant_substeps: usize,
    /// Controller update in sampled mode: euler | rk4.
    pub discretization: DiscretizationKind,
    /// Keep every n-th step in the trace.
    pub output_every: usize,
    /// Tail window for the steady-state RMSE (s); default min(2 s, duration/5).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub metrics_tail: Option<f64>,
    /// Adaptive solver: relative tolerance.
    pub rtol: f64,
    /// Adaptive solver: absolute tolerance.
    pub atol: f64,
    /// Adaptive solver: ε of tanh(ỹ/ε) replacing sign(ỹ).
    pub smooth_eps: f64,
    /// Stop the run as failed when |q| or |q̇| exceeds this.
    pub state_bound: f64,
}

impl Default for SimulationCfg {
    fn default() -> Self {
        Self {
            mode: Mode::Continuous,
            solver: SolverKind::Rk4,
            dt: 1e-4,
            plant_substeps: 10,
            discretization: DiscretizationKind::Euler,
            output_every: 10,
            metrics_tail: None,
            rtol: 1e-8,
            atol: 1e-10,
            smooth_eps: 1e-4,
            state_bound: 1e6,
        }
    }
}

impl Scenario {
    /// Parses and validates a scenario; `file` names it in errors.
    pub fn from_toml(src: &str, file: &str) -> Result<Scenario, ScenarioError> {
        if src.trim().is_empty() {
            return Err(ScenarioError {
                file: file.into(),
                line: None,
                field: String::new(),
                message: "the file is empty; a scenario needs at least `name`, `duration`, \
                          [reference] and [controller]"
                    .into(),
            });
        }
        let sc: Scenario = toml::from_str(src).map_err(|e| {
            // a span over the whole document (a missing top-level field) points nowhere
            let span = e
                .span()
                .filter(|s| !(s.start == 0 && (s.end == 0 || s.end >= src.trim_end().len())));
            let line = span.clone().map(|s| line_of(src, s.start));
            let field = span.map(|s| field_at(src, s.start)).unwrap_or_default();
            let msg = e.message().trim().replace('\n', " ");
            ScenarioError {
                file: file.into(),
                line,
                field,
                message: msg,
            }
        })?;
        crate::validate::validate(&sc, src, file)?;
        Ok(sc)
    }

    /// Reads a scenario file.
    pub fn from_file(path: &std::path::Path) -> Result<Scenario, crate::Error> {
        let file = path.display().to_string();
        if path.is_dir() {
            return Err(ScenarioError {
                file,
                line: None,
                field: String::new(),
                message: "is a directory, not a scenario file".into(),
            }
            .into());
        }
        let bytes = std::fs::read(path).map_err(|e| crate::Error::io(path, e))?;
        let src = String::from_utf8(bytes).map_err(|e| ScenarioError {
            file: file.clone(),
            line: None,
            field: String::new(),
            message: format!(
                "is not UTF-8 text (invalid byte at offset {}); a scenario is a TOML file",
                e.utf8_error().valid_up_to()
            ),
        })?;
        Ok(Scenario::from_toml(&src, &file)?)
    }

    /// The controller kind (defaults to rsmc_nq).
    pub fn controller_kind(&self) -> ControllerKind {
        self.controller.kind.unwrap_or(ControllerKind::RsmcNq)
    }

    /// The scenario with every default written out: the parameters actually used.
    pub fn resolved(&self) -> Scenario {
        let mut s = self.clone();
        let c = &mut s.controller;
        let kind = c.kind.unwrap_or(ControllerKind::RsmcNq);
        c.kind = Some(kind);
        match kind {
            ControllerKind::RsmcNq => {
                c.lambda.get_or_insert(28.0);
                let r = *c.reaching.get_or_insert(ReachingKind::Exponential);
                c.eta.get_or_insert(0.1);
                if r != ReachingKind::Constant {
                    c.mu.get_or_insert(5.0);
                }
                if r == ReachingKind::Power {
                    c.p.get_or_insert(0.5);
                }
                let sw = *c.switching.get_or_insert(SwitchKind::Tanh);
                if sw != SwitchKind::Sign {
                    c.width.get_or_insert(0.1);
                }
                c.observer.get_or_insert_with(ObserverCfg::default);
                c.rbf.get_or_insert_with(RbfCfg::default);
            }
            ControllerKind::Smc => {
                c.lambda.get_or_insert(28.0);
                let r = *c.reaching.get_or_insert(ReachingKind::Constant);
                c.eta.get_or_insert(2.6);
                if r != ReachingKind::Constant {
                    c.mu.get_or_insert(5.0);
                }
                if r == ReachingKind::Power {
                    c.p.get_or_insert(0.5);
                }
                let sw = *c.switching.get_or_insert(SwitchKind::Sign);
                if sw != SwitchKind::Sign {
                    c.width.get_or_insert(0.1);
                }
                c.nominal_j.get_or_insert(0.5);
                c.nominal_m.get_or_insert(1.0);
                c.nominal_l.get_or_insert(1.0);
            }
            ControllerKind::Pid => {
                let d = rsmc_core::Pid::<f64>::baseline();
                c.kp.get_or_insert(d.kp);
                c.ki.get_or_insert(d.ki);
                c.kd.get_or_insert(d.kd);
                c.tau.get_or_insert(d.tau);
                c.kt.get_or_insert(d.kt);
                c.derivative_on_measurement
                    .get_or_insert(d.derivative_on_measurement);
            }
        }
        let r = &mut s.reference;
        match r.kind {
            ReferenceKind::Step => {
                r.t0.get_or_insert(0.0);
            }
            ReferenceKind::Sine => {
                r.omega.get_or_insert(1.0);
                r.phase.get_or_insert(0.0);
                r.offset.get_or_insert(0.0);
            }
            ReferenceKind::QuinticStep => {
                r.t0.get_or_insert(0.0);
                r.transition.get_or_insert(1.0);
            }
        }
        let tail = (0.2 * s.duration).min(2.0);
        s.simulation.metrics_tail.get_or_insert(tail);
        let d = &mut s.disturbance;
        match d.kind {
            DisturbanceKind::None => {}
            DisturbanceKind::Constant => {
                d.value.get_or_insert(0.0);
            }
            DisturbanceKind::Step => {
                d.value.get_or_insert(0.0);
                d.t0.get_or_insert(0.0);
            }
            DisturbanceKind::Sine => {
                d.value.get_or_insert(0.0);
                d.omega.get_or_insert(1.0);
            }
            DisturbanceKind::WhiteNoise => {
                d.value.get_or_insert(0.0);
                d.seed.get_or_insert(0);
            }
        }
        s
    }

    /// The resolved scenario as TOML text.
    pub fn to_toml(&self) -> String {
        toml::to_string(&self.resolved()).unwrap_or_else(|e| format!("# not serialisable: {e}"))
    }
}

/// The dotted field whose line holds byte `offset` (`table.key`, or the table of a header line).
pub(crate) fn field_at(src: &str, offset: usize) -> String {
    let offset = offset.min(src.len());
    let mut table = String::new();
    let mut start = 0;
    for line in src.split_inclusive('\n') {
        let end = start + line.len();
        let text = line.split('#').next().unwrap_or("").trim();
        if text.starts_with('[') {
            table = text
                .trim_matches(|c| c == '[' || c == ']')
                .trim()
                .to_string();
        }
        if offset < end || end == src.len() {
            if text.starts_with('[') {
                return table;
            }
            return match text.split_once('=') {
                Some((k, _)) => {
                    let k = k.trim().trim_matches('"');
                    if table.is_empty() {
                        k.to_string()
                    } else {
                        format!("{table}.{k}")
                    }
                }
                None => table,
            };
        }
        start = end;
    }
    table
}

/// 1-based line of a byte offset.
pub(crate) fn line_of(src: &str, offset: usize) -> usize {
    src[..offset.min(src.len())].matches('\n').count() + 1
}

/// The line where `key` is set inside `[table]` (dotted, e.g. `controller.observer`; empty
/// for the top level), for error messages. Handles the usual one-key-per-line layout.
pub(crate) fn locate(src: &str, table: &str, key: &str) -> Option<usize> {
    let mut current = String::new();
    for (i, raw) in src.lines().enumerate() {
        let line = raw.split('#').next().unwrap_or("").trim();
        if line.starts_with('[') {
            current = line
                .trim_matches(|c| c == '[' || c == ']')
                .trim()
                .to_string();
            if key.is_empty() && current == table {
                return Some(i + 1);
            }
            continue;
        }
        if current == table && !key.is_empty() {
            if let Some((k, _)) = line.split_once('=') {
                if k.trim().trim_matches('"') == key {
                    return Some(i + 1);
                }
            }
        }
    }
    None
}
