//! The resolved scenario: one experiment with every parameter decided, typed, and nothing left
//! to default. A file ([`crate::scenario::schema::ScenarioFile`]) resolves into a [`Scenario`] here;
//! [`crate::scenario::params`] addresses each field by its dotted path; [`crate::scenario::setup`] alone turns it
//! into runtime objects.
//!
//! **One source of defaults.** What the core defines, the core's named constructors give:
//! the controller from [`RsmcNq::paper`], the SMC from [`ClassicSmc::baseline`], the PID from
//! [`Pid::baseline`], the plant from [`SingleLink::textbook`]. What only exists once a
//! scenario picks a variant (the exponent of the power law, the width of a tanh switch, a
//! sine's ω …) is in [`defaults`]. docs/model.md §5 lists every default with its source.

use rsmc_core::controller::Discretization;
use rsmc_core::{ClassicSmc, Pid, Rbf, ReachingLaw, Reference, RsmcNq, SingleLink, Switching};

use crate::scenario::kinds::*;
use crate::scenario::schema::*;
use crate::sim::disturbance::Shape;
use crate::sim::engine::Mode;
use crate::sim::sensor::{NoiseStream, SensorParams};

/// Defaults of the fields that exist only with some variant, and of the simulation settings.
pub mod defaults {
    /// Step height or sine amplitude (rad): the paper's q_d = 0.1 rad (Figure 1).
    pub const AMPLITUDE: f64 = 0.1;
    /// Step / quintic start time (s).
    pub const T0: f64 = 0.0;
    /// Sine ω (rad/s): the paper's q_d = sin(t) (Figure 4).
    pub const OMEGA: f64 = 1.0;
    /// Quintic transition time (s) (ours).
    pub const TRANSITION: f64 = 1.0;
    /// Exponent of the power reaching law (ours: the usual textbook ½).
    pub const POWER_P: f64 = 0.5;
    /// Width of a tanh or saturation switch in the reaching law: the paper's α = 0.1.
    pub const SWITCH_WIDTH: f64 = 0.1;
    /// μ when a reaching law with a linear term is chosen: the paper's μ = 5.
    pub const MU: f64 = 5.0;
    /// ε of the smoothed robust switch tanh(ỹ/ε) (ours; docs/model.md §4).
    pub const ROBUST_EPS: f64 = 1e-3;
    /// Integration step (continuous) or controller period (sampled) (s) (ours: resolves the
    /// 400 rad/s observer pole with a 10 kHz hold).
    pub const DT: f64 = 1e-4;
    /// Plant RK4 steps per controller period in sampled mode (ours).
    pub const PLANT_SUBSTEPS: usize = 10;
    /// Trace every n-th step (ours: 1 kHz at the default dt).
    pub const OUTPUT_EVERY: usize = 10;
    /// The RMSE tail window is `min(TAIL_MAX, TAIL_FRACTION · duration)` (s).
    pub const TAIL_MAX: f64 = 2.0;
    /// See [`TAIL_MAX`].
    pub const TAIL_FRACTION: f64 = 0.2;
    /// Adaptive solver tolerances (ours).
    pub const RTOL: f64 = 1e-8;
    /// See [`RTOL`].
    pub const ATOL: f64 = 1e-10;
    /// ε of tanh(ỹ/ε) in adaptive runs (ours; docs/model.md §4).
    pub const SMOOTH_EPS: f64 = 1e-4;
    /// |q|, |q̇| above this fail the run (ours).
    pub const STATE_BOUND: f64 = 1e6;
    /// σ, σ₀ or ν of a robust leakage when the file gives none (ours; unused with e_zero).
    pub const LEAK_SIGMA: f64 = 0.1;
    /// M₀ of the switching σ when the file gives none (ours; unused unless switching_sigma).
    pub const LEAK_M0: f64 = 1.0;
    /// Upper bound of ĝ under the smooth projection (ours: 5× the textbook 1/J = 2).
    pub const G_MAX: f64 = 10.0;
    /// δ of the smooth projection (ours: the width over which the outward rate of ĝ fades).
    pub const PROJECTION_BAND: f64 = 0.05;
    /// γ of η̂'s law (ours).
    pub const ETA_GAMMA: f64 = 10.0;
    /// ε of η̂'s law (ours: a tenth of the paper's boundary-layer width α = 0.1).
    pub const ETA_BAND: f64 = 0.01;
    /// η_min (ours: the paper's η).
    pub const ETA_MIN: f64 = 0.1;
    /// η_max (ours).
    pub const ETA_MAX: f64 = 10.0;
}

/// A resolved experiment.
#[derive(Clone, Debug, PartialEq)]
pub struct Scenario {
    /// Short identifier used in tables and file names.
    pub name: String,
    /// One line on what the scenario shows.
    pub description: String,
    /// Simulated time (s).
    pub duration: f64,
    /// The robot and its initial state.
    pub plant: PlantSpec,
    /// x1d(t).
    pub reference: Reference<f64>,
    /// The control law.
    pub controller: ControllerSpec,
    /// The position sensor.
    pub sensor: SensorParams,
    /// d(t) of eq. (3).
    pub disturbance: Shape,
    /// The actuator's torque limit (N·m); `None`: no limit.
    pub actuator_u_max: Option<f64>,
    /// Solver and output settings.
    pub simulation: SimulationSpec,
}

/// The plant (eqs. 1–3) and its initial state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlantSpec {
    /// J, m, l, g.
    pub model: SingleLink<f64>,
    /// [q(0), q̇(0)] (rad, rad/s).
    pub x0: [f64; 2],
}

/// The control law, by kind.
// a scenario is resolved once per run and cloned per sample at most: 344 bytes inline cost
// nothing measurable, a Box would reach into every match on it
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq)]
pub enum ControllerSpec {
    /// The paper's RSMC-NQ-ARBFNN-O.
    RsmcNq(RsmcSpec),
    /// The model-based SMC baseline.
    Smc(SmcSpec),
    /// The PID baseline (the core's own parameter set).
    Pid(Pid<f64>),
}

/// RSMC-NQ-ARBFNN-O (eq. 38) with its observer and network.
#[derive(Clone, Debug, PartialEq)]
pub struct RsmcSpec {
    /// λ (eq. 28).
    pub lambda: f64,
    /// The reaching law (eq. 35).
    pub reaching: ReachingLaw<f64>,
    /// σ(s) (eq. 37).
    pub switching: Switching<f64>,
    /// Controller-side limit |u| ≤ u_max (N·m); `None`: no limit.
    pub u_max: Option<f64>,
    /// Adapt η (η̂(0) = η) by Plestan et al.'s law.
    pub adaptive_eta: bool,
    /// γ of η̂'s law.
    pub eta_gamma: f64,
    /// ε of η̂'s law.
    pub eta_band: f64,
    /// η_min.
    pub eta_min: f64,
    /// η_max.
    pub eta_max: f64,
    /// The observer (eqs. 8–10).
    pub observer: ObserverSpec,
    /// The RBF network (eqs. 5, 7).
    pub rbf: RbfSpec,
}

/// The adaptive observer's gains, options and initial state (eqs. 8–10).
#[derive(Clone, Debug, PartialEq)]
pub struct ObserverSpec {
    /// K1.
    pub k1: f64,
    /// K2.
    pub k2: f64,
    /// D1.
    pub d1: f64,
    /// D2.
    pub d2: f64,
    /// diag(F1), the same for every node.
    pub f1: f64,
    /// diag(F2), the same for every node.
    pub f2: f64,
    /// κ1.
    pub kappa1: f64,
    /// κ2.
    pub kappa2: f64,
    /// Floor under ĝ.
    pub g_min: f64,
    /// Leakage of Ŵ1's law (e_zero: κ1|ỹ|Ŵ1, the default).
    pub leakage1: LeakageKind,
    /// Leakage of Ŵ2's law.
    pub leakage2: LeakageKind,
    /// σ (sigma), σ₀ (switching_sigma) or ν (e_prior) of Ŵ1's leakage.
    pub sigma1: f64,
    /// The same for Ŵ2.
    pub sigma2: f64,
    /// M₀ of Ŵ1's switching σ.
    pub m0_1: f64,
    /// M₀ of Ŵ2's switching σ.
    pub m0_2: f64,
    /// d₀ of the dead zone on ỹ in Ŵ1's law (0: none).
    pub dead_zone1: f64,
    /// d₀ of the dead zone on ỹ in Ŵ2's law (0: none).
    pub dead_zone2: f64,
    /// γ_c of composite adaptation (0: none).
    pub composite: f64,
    /// hard or smooth projection of ĝ.
    pub projection: ProjectionKind,
    /// Upper bound of ĝ (smooth projection).
    pub g_max: f64,
    /// δ of the smooth projection.
    pub projection_band: f64,
    /// sign (paper) or tanh (width `robust_eps`).
    pub robust_switch: SwitchKind,
    /// ε of tanh(ỹ/ε) (used with `robust_switch = tanh`).
    pub robust_eps: f64,
    /// Filtered regressor in the adaptation law.
    pub regressor_filter: bool,
    /// Adapt Ŵ by eq. (10); `false` holds Ŵ at its initial value — a high-gain observer with
    /// the robust term and a fixed network (implemented as F1 = F2 = 0, which stops eq. (10)
    /// and, with hᵀF2h = 0, the projection).
    pub adapt: bool,
    /// a of the regressor filter (used with `regressor_filter`).
    pub filter_a: f64,
    /// x̂(0).
    pub x_hat0: [f64; 2],
    /// ĝ(0): sets the uniform Ŵ2(0).
    pub g_hat0: f64,
    /// Every component of Ŵ1(0).
    pub w1_0: f64,
}

/// The RBF layout: `nodes` centres equally spaced on [centre_min, centre_max] in both
/// coordinates, width `b`.
#[derive(Clone, Debug, PartialEq)]
pub struct RbfSpec {
    /// Node count (one of [`crate::scenario::nodes::SUPPORTED_NODES`]).
    pub nodes: usize,
    /// First centre.
    pub centre_min: f64,
    /// Last centre.
    pub centre_max: f64,
    /// Width b.
    pub b: f64,
}

/// The model-based SMC baseline; its nominal model uses the plant's g.
#[derive(Clone, Debug, PartialEq)]
pub struct SmcSpec {
    /// λ.
    pub lambda: f64,
    /// The reaching law (constant rate k by default).
    pub reaching: ReachingLaw<f64>,
    /// σ(s).
    pub switching: Switching<f64>,
    /// Ĵ (kg·m²).
    pub nominal_j: f64,
    /// m̂ (kg).
    pub nominal_m: f64,
    /// l̂ (m).
    pub nominal_l: f64,
    /// Controller-side limit (N·m); `None`: no limit.
    pub u_max: Option<f64>,
}

/// Solver and output settings.
#[derive(Clone, Debug, PartialEq)]
pub struct SimulationSpec {
    /// continuous | sampled.
    pub mode: Mode,
    /// rk4 | adaptive.
    pub solver: SolverKind,
    /// The batched engine's lanes: f64 | f32.
    pub precision: PrecisionKind,
    /// Step (continuous) or controller period (sampled) (s).
    pub dt: f64,
    /// Plant RK4 steps per controller period (sampled).
    pub plant_substeps: usize,
    /// Controller update in sampled mode.
    pub discretization: Discretization,
    /// Keep every n-th step in the trace (≥ 1).
    pub output_every: usize,
    /// The trace files `rsmc run` writes.
    pub trace_format: TraceFormatKind,
    /// Tail window for `rmse_tail` (s).
    pub metrics_tail: f64,
    /// Adaptive solver: relative tolerance.
    pub rtol: f64,
    /// Adaptive solver: absolute tolerance.
    pub atol: f64,
    /// Adaptive solver: ε of tanh(ỹ/ε).
    pub smooth_eps: f64,
    /// |q|, |q̇| above this fail the run.
    pub state_bound: f64,
}

/// A rule broken while resolving: the dotted path and what is wrong.
#[derive(Clone, Debug, PartialEq)]
pub struct PathError {
    /// Dotted path of the offending field.
    pub path: String,
    /// What is wrong and what is allowed.
    pub message: String,
}

impl PathError {
    /// A new error at `path`.
    pub fn new(path: &str, message: impl Into<String>) -> Self {
        Self {
            path: path.into(),
            message: message.into(),
        }
    }
}

// ---------------------------------------------------------------- defaults, from the core

impl RsmcSpec {
    /// The paper's controller, read off [`RsmcNq::paper`] with ĝ(0) = 1/J of the textbook
    /// plant.
    pub fn paper() -> Self {
        let j = SingleLink::<f64>::textbook().j;
        let c = RsmcNq::<f64, 7>::paper(j);
        let p = &c.observer.params;
        let rbf: &Rbf<f64, 7> = &c.observer.rbf;
        RsmcSpec {
            lambda: c.lambda,
            reaching: c.reaching,
            switching: c.switching,
            u_max: c.u_max,
            adaptive_eta: c.eta_adaptation.is_some(),
            eta_gamma: defaults::ETA_GAMMA,
            eta_band: defaults::ETA_BAND,
            eta_min: defaults::ETA_MIN,
            eta_max: defaults::ETA_MAX,
            observer: ObserverSpec {
                k1: p.k1,
                k2: p.k2,
                d1: p.d1,
                d2: p.d2,
                f1: p.f1[0],
                f2: p.f2[0],
                kappa1: p.kappa1,
                kappa2: p.kappa2,
                g_min: p.g_min,
                leakage1: LeakageKind::EZero,
                leakage2: LeakageKind::EZero,
                sigma1: defaults::LEAK_SIGMA,
                sigma2: defaults::LEAK_SIGMA,
                m0_1: defaults::LEAK_M0,
                m0_2: defaults::LEAK_M0,
                dead_zone1: 0.0,
                dead_zone2: 0.0,
                composite: p.composite,
                projection: ProjectionKind::Hard,
                g_max: defaults::G_MAX,
                projection_band: defaults::PROJECTION_BAND,
                robust_switch: match p.robust_switch {
                    Switching::Sign => SwitchKind::Sign,
                    _ => SwitchKind::Tanh,
                },
                robust_eps: match p.robust_switch {
                    Switching::Tanh { width } => width,
                    _ => defaults::ROBUST_EPS,
                },
                regressor_filter: false,
                adapt: true,
                filter_a: p.filter_a,
                x_hat0: c.initial.x_hat,
                g_hat0: 1.0 / j,
                w1_0: c.initial.w1[0],
            },
            rbf: RbfSpec {
                nodes: 7,
                centre_min: rbf.centres[0][0],
                centre_max: rbf.centres[6][0],
                b: rbf.b,
            },
        }
    }
}

impl SmcSpec {
    /// The baseline, read off [`ClassicSmc::baseline`].
    pub fn baseline() -> Self {
        let c = ClassicSmc::<f64>::baseline();
        SmcSpec {
            lambda: c.lambda,
            reaching: c.reaching,
            switching: c.switching,
            nominal_j: c.model.j,
            nominal_m: c.model.m,
            nominal_l: c.model.l,
            u_max: c.u_max,
        }
    }
}

impl ControllerSpec {
    /// The defaults of a controller kind.
    pub fn default_of(kind: ControllerKind) -> Self {
        match kind {
            ControllerKind::RsmcNq => ControllerSpec::RsmcNq(RsmcSpec::paper()),
            ControllerKind::Smc => ControllerSpec::Smc(SmcSpec::baseline()),
            ControllerKind::Pid => ControllerSpec::Pid(Pid::baseline()),
        }
    }

    /// The kind.
    pub fn kind(&self) -> ControllerKind {
        match self {
            ControllerSpec::RsmcNq(_) => ControllerKind::RsmcNq,
            ControllerSpec::Smc(_) => ControllerKind::Smc,
            ControllerSpec::Pid(_) => ControllerKind::Pid,
        }
    }

    /// The display name.
    pub fn display_name(&self) -> &'static str {
        match self {
            ControllerSpec::RsmcNq(_) => "RSMC-NQ-ARBFNN-O",
            ControllerSpec::Smc(_) => "SMC",
            ControllerSpec::Pid(_) => "PID",
        }
    }
}

/// The reference of `kind` with its defaults and the given amplitude.
pub(crate) fn default_reference(kind: ReferenceKind, amplitude: f64) -> Reference<f64> {
    match kind {
        ReferenceKind::Step => Reference::Step {
            amplitude,
            t0: defaults::T0,
        },
        ReferenceKind::Sine => Reference::Sine {
            amplitude,
            omega: defaults::OMEGA,
            phase: 0.0,
            offset: 0.0,
        },
        ReferenceKind::QuinticStep => Reference::QuinticStep {
            amplitude,
            t0: defaults::T0,
            duration: defaults::TRANSITION,
        },
    }
}

/// The kind of a reference.
pub(crate) fn reference_kind(r: &Reference<f64>) -> ReferenceKind {
    match r {
        Reference::Step { .. } => ReferenceKind::Step,
        Reference::Sine { .. } => ReferenceKind::Sine,
        Reference::QuinticStep { .. } => ReferenceKind::QuinticStep,
    }
}

/// The reaching law of `kind`, keeping `eta` and (where it has one) `mu`.
pub(crate) fn reaching_of(
    kind: ReachingKind,
    eta: f64,
    mu: Option<f64>,
    p: Option<f64>,
) -> ReachingLaw<f64> {
    let mu = mu.unwrap_or(defaults::MU);
    match kind {
        ReachingKind::Constant => ReachingLaw::Constant { eta },
        ReachingKind::Exponential => ReachingLaw::Exponential { eta, mu },
        ReachingKind::Power => ReachingLaw::Power {
            eta,
            mu,
            p: p.unwrap_or(defaults::POWER_P),
        },
    }
}

/// The kind of a reaching law.
pub(crate) fn reaching_kind(r: &ReachingLaw<f64>) -> ReachingKind {
    match r {
        ReachingLaw::Constant { .. } => ReachingKind::Constant,
        ReachingLaw::Exponential { .. } => ReachingKind::Exponential,
        ReachingLaw::Power { .. } => ReachingKind::Power,
    }
}

/// The switching function of `kind` with `width` (default: the paper's α).
pub(crate) fn switching_of(kind: SwitchKind, width: Option<f64>) -> Switching<f64> {
    let width = width.unwrap_or(defaults::SWITCH_WIDTH);
    match kind {
        SwitchKind::Sign => Switching::Sign,
        SwitchKind::Tanh => Switching::Tanh { width },
        SwitchKind::Saturation => Switching::Saturation { width },
    }
}

/// The kind of a switching function.
pub(crate) fn switching_kind(s: &Switching<f64>) -> SwitchKind {
    match s {
        Switching::Sign => SwitchKind::Sign,
        Switching::Tanh { .. } => SwitchKind::Tanh,
        Switching::Saturation { .. } => SwitchKind::Saturation,
    }
}

/// The width of a switching function, if it has one.
pub(crate) fn switching_width(s: &Switching<f64>) -> Option<f64> {
    match *s {
        Switching::Sign => None,
        Switching::Tanh { width } | Switching::Saturation { width } => Some(width),
    }
}

/// The disturbance of `kind` with its defaults, keeping `value` where it applies.
pub(crate) fn default_disturbance(kind: DisturbanceKind, value: f64) -> Shape {
    match kind {
        DisturbanceKind::None => Shape::None,
        DisturbanceKind::Constant => Shape::Constant { value },
        DisturbanceKind::Step => Shape::Step {
            value,
            t0: defaults::T0,
        },
        DisturbanceKind::Sine => Shape::Sine {
            value,
            omega: defaults::OMEGA,
        },
        DisturbanceKind::WhiteNoise => Shape::WhiteNoise {
            std: value,
            seed: 0,
        },
    }
}

/// The kind of a disturbance.
pub(crate) fn disturbance_kind(d: &Shape) -> DisturbanceKind {
    match d {
        Shape::None => DisturbanceKind::None,
        Shape::Constant { .. } => DisturbanceKind::Constant,
        Shape::Step { .. } => DisturbanceKind::Step,
        Shape::Sine { .. } => DisturbanceKind::Sine,
        Shape::WhiteNoise { .. } => DisturbanceKind::WhiteNoise,
    }
}

/// The default tail window of a run of `duration` seconds.
pub fn default_tail(duration: f64) -> f64 {
    (defaults::TAIL_FRACTION * duration).min(defaults::TAIL_MAX)
}

impl SimulationSpec {
    /// The defaults for a run of `duration` seconds.
    pub fn default_for(duration: f64) -> Self {
        SimulationSpec {
            mode: Mode::Continuous,
            solver: SolverKind::Rk4,
            precision: PrecisionKind::F64,
            dt: defaults::DT,
            plant_substeps: defaults::PLANT_SUBSTEPS,
            discretization: Discretization::default(),
            output_every: defaults::OUTPUT_EVERY,
            trace_format: TraceFormatKind::Csv,
            metrics_tail: default_tail(duration),
            rtol: defaults::RTOL,
            atol: defaults::ATOL,
            smooth_eps: defaults::SMOOTH_EPS,
            state_bound: defaults::STATE_BOUND,
        }
    }
}

/// Engine mode ↔ file name.
pub(crate) fn mode_kind(m: Mode) -> ModeKind {
    match m {
        Mode::Continuous => ModeKind::Continuous,
        Mode::Sampled => ModeKind::Sampled,
    }
}

/// Engine noise stream → file name.
pub(crate) fn noise_stream_kind(n: NoiseStream) -> NoiseStreamKind {
    match n {
        NoiseStream::Pcg => NoiseStreamKind::Pcg,
        NoiseStream::Philox => NoiseStreamKind::Philox,
    }
}

/// File name → engine noise stream.
pub(crate) fn noise_stream_of(k: NoiseStreamKind) -> NoiseStream {
    match k {
        NoiseStreamKind::Pcg => NoiseStream::Pcg,
        NoiseStreamKind::Philox => NoiseStream::Philox,
    }
}

/// File name → engine mode.
pub(crate) fn mode_of(k: ModeKind) -> Mode {
    match k {
        ModeKind::Continuous => Mode::Continuous,
        ModeKind::Sampled => Mode::Sampled,
    }
}

/// Discretisation ↔ file name.
pub(crate) fn discretization_kind(d: Discretization) -> DiscretizationKind {
    match d {
        Discretization::Euler => DiscretizationKind::Euler,
        Discretization::Rk4 => DiscretizationKind::Rk4,
    }
}

/// File name → discretisation.
pub(crate) fn discretization_of(k: DiscretizationKind) -> Discretization {
    match k {
        DiscretizationKind::Euler => Discretization::Euler,
        DiscretizationKind::Rk4 => Discretization::Rk4,
    }
}

impl Scenario {
    /// The smallest scenario: `name`, `duration`, a reference of `kind`, the paper's
    /// controller and every other field at its default.
    pub fn minimal(name: &str, duration: f64, kind: ReferenceKind) -> Self {
        let plant = SingleLink::<f64>::textbook();
        Scenario {
            name: name.into(),
            description: String::new(),
            duration,
            plant: PlantSpec {
                model: plant,
                x0: [0.0, 0.0],
            },
            reference: default_reference(kind, defaults::AMPLITUDE),
            controller: ControllerSpec::default_of(ControllerKind::RsmcNq),
            sensor: SensorParams::default(),
            disturbance: Shape::None,
            actuator_u_max: None,
            simulation: SimulationSpec::default_for(duration),
        }
    }

    /// The controller kind.
    pub fn controller_kind(&self) -> ControllerKind {
        self.controller.kind()
    }
}

// ---------------------------------------------------------------- file → spec

fn not_for<T>(path: &str, v: &Option<T>, why: &str) -> Result<(), PathError> {
    match v {
        Some(_) => Err(PathError::new(
            path,
            format!("does not apply with {why}; remove it"),
        )),
        None => Ok(()),
    }
}

fn kind_is(name: &str) -> String {
    format!("kind = \"{name}\"")
}

impl Scenario {
    /// Resolves a parsed file: every absent field takes its default; a field that does not
    /// apply to the chosen kind is an error. Ranges are checked afterwards
    /// ([`crate::scenario::validate::validate`]).
    pub fn resolve(f: &ScenarioFile) -> Result<Scenario, PathError> {
        let mut sc = Scenario::minimal(&f.name, f.duration, f.reference.kind);
        sc.description = f.description.clone();

        let p = &f.plant;
        let m = &mut sc.plant;
        m.model.j = p.j.unwrap_or(m.model.j);
        m.model.m = p.m.unwrap_or(m.model.m);
        m.model.l = p.l.unwrap_or(m.model.l);
        m.model.gravity = p.g.unwrap_or(m.model.gravity);
        m.x0 = [p.q0.unwrap_or(m.x0[0]), p.qdot0.unwrap_or(m.x0[1])];

        sc.reference = resolve_reference(&f.reference)?;
        sc.controller = resolve_controller(&f.controller)?;

        let s = &f.sensor;
        let d = SensorParams::default();
        sc.sensor = SensorParams {
            noise_std: s.noise_std.unwrap_or(d.noise_std),
            velocity_noise_std: s.velocity_noise_std.unwrap_or(d.velocity_noise_std),
            bias: s.bias.unwrap_or(d.bias),
            seed: s.seed.unwrap_or(d.seed),
            noise_stream: s.noise_stream.map_or(d.noise_stream, noise_stream_of),
            quantization: s.quantization.unwrap_or(d.quantization),
            delay_samples: s.delay_samples.unwrap_or(d.delay_samples),
        };

        sc.disturbance = resolve_disturbance(&f.disturbance)?;
        sc.actuator_u_max = f.actuator.u_max;

        let s = &f.simulation;
        let d = SimulationSpec::default_for(f.duration);
        sc.simulation = SimulationSpec {
            mode: s.mode.map(mode_of).unwrap_or(d.mode),
            solver: s.solver.unwrap_or(d.solver),
            precision: s.precision.unwrap_or(d.precision),
            dt: s.dt.unwrap_or(d.dt),
            plant_substeps: s.plant_substeps.unwrap_or(d.plant_substeps),
            discretization: s
                .discretization
                .map(discretization_of)
                .unwrap_or(d.discretization),
            output_every: s.output_every.unwrap_or(d.output_every),
            trace_format: s.trace_format.unwrap_or(d.trace_format),
            metrics_tail: s.metrics_tail.unwrap_or(d.metrics_tail),
            rtol: s.rtol.unwrap_or(d.rtol),
            atol: s.atol.unwrap_or(d.atol),
            smooth_eps: s.smooth_eps.unwrap_or(d.smooth_eps),
            state_bound: s.state_bound.unwrap_or(d.state_bound),
        };
        Ok(sc)
    }
}

fn resolve_reference(r: &ReferenceCfg) -> Result<Reference<f64>, PathError> {
    let k = kind_is(r.kind.name());
    let amplitude = r.amplitude.unwrap_or(defaults::AMPLITUDE);
    let d = default_reference(r.kind, amplitude);
    Ok(match d {
        Reference::Step { t0, .. } => {
            not_for("reference.omega", &r.omega, &k)?;
            not_for("reference.phase", &r.phase, &k)?;
            not_for("reference.offset", &r.offset, &k)?;
            not_for("reference.transition", &r.transition, &k)?;
            Reference::Step {
                amplitude,
                t0: r.t0.unwrap_or(t0),
            }
        }
        Reference::Sine {
            omega,
            phase,
            offset,
            ..
        } => {
            not_for("reference.t0", &r.t0, &k)?;
            not_for("reference.transition", &r.transition, &k)?;
            Reference::Sine {
                amplitude,
                omega: r.omega.unwrap_or(omega),
                phase: r.phase.unwrap_or(phase),
                offset: r.offset.unwrap_or(offset),
            }
        }
        Reference::QuinticStep { t0, duration, .. } => {
            not_for("reference.omega", &r.omega, &k)?;
            not_for("reference.phase", &r.phase, &k)?;
            not_for("reference.offset", &r.offset, &k)?;
            Reference::QuinticStep {
                amplitude,
                t0: r.t0.unwrap_or(t0),
                duration: r.transition.unwrap_or(duration),
            }
        }
    })
}

/// The sliding-mode part shared by RSMC-NQ and SMC: λ, reaching law, switching function.
fn resolve_sliding(
    c: &ControllerCfg,
    lambda: f64,
    reaching: &ReachingLaw<f64>,
    switching: &Switching<f64>,
) -> Result<(f64, ReachingLaw<f64>, Switching<f64>), PathError> {
    let rk = c.reaching.unwrap_or(reaching_kind(reaching));
    if rk == ReachingKind::Constant {
        not_for("controller.mu", &c.mu, "reaching = \"constant\"")?;
    }
    if rk != ReachingKind::Power {
        not_for("controller.p", &c.p, "a reaching law other than \"power\"")?;
    }
    let default_mu = match *reaching {
        ReachingLaw::Exponential { mu, .. } | ReachingLaw::Power { mu, .. } => Some(mu),
        ReachingLaw::Constant { .. } => None,
    };
    let law = reaching_of(
        rk,
        c.eta.unwrap_or(reaching.eta()),
        c.mu.or(default_mu),
        c.p,
    );
    let sk = c.switching.unwrap_or(switching_kind(switching));
    if sk == SwitchKind::Sign {
        not_for("controller.width", &c.width, "switching = \"sign\"")?;
    }
    let sw = switching_of(sk, c.width.or(switching_width(switching)));
    Ok((c.lambda.unwrap_or(lambda), law, sw))
}

fn resolve_controller(c: &ControllerCfg) -> Result<ControllerSpec, PathError> {
    let kind = c.kind.unwrap_or(ControllerKind::RsmcNq);
    let k = kind_is(kind.name());
    if kind == ControllerKind::Pid {
        not_for("controller.lambda", &c.lambda, &k)?;
        not_for("controller.reaching", &c.reaching, &k)?;
        not_for("controller.eta", &c.eta, &k)?;
        not_for("controller.mu", &c.mu, &k)?;
        not_for("controller.p", &c.p, &k)?;
        not_for("controller.switching", &c.switching, &k)?;
        not_for("controller.width", &c.width, &k)?;
    } else {
        not_for("controller.kp", &c.kp, &k)?;
        not_for("controller.ki", &c.ki, &k)?;
        not_for("controller.kd", &c.kd, &k)?;
        not_for("controller.tau", &c.tau, &k)?;
        not_for("controller.kt", &c.kt, &k)?;
        not_for(
            "controller.derivative_on_measurement",
            &c.derivative_on_measurement,
            &k,
        )?;
    }
    if kind != ControllerKind::Smc {
        not_for("controller.nominal_j", &c.nominal_j, &k)?;
        not_for("controller.nominal_m", &c.nominal_m, &k)?;
        not_for("controller.nominal_l", &c.nominal_l, &k)?;
    }
    if kind != ControllerKind::RsmcNq {
        not_for("controller.observer", &c.observer, &k)?;
        not_for("controller.rbf", &c.rbf, &k)?;
        not_for("controller.adaptive_eta", &c.adaptive_eta, &k)?;
        not_for("controller.eta_gamma", &c.eta_gamma, &k)?;
        not_for("controller.eta_band", &c.eta_band, &k)?;
        not_for("controller.eta_min", &c.eta_min, &k)?;
        not_for("controller.eta_max", &c.eta_max, &k)?;
    }
    Ok(match ControllerSpec::default_of(kind) {
        ControllerSpec::RsmcNq(d) => {
            let (lambda, reaching, switching) =
                resolve_sliding(c, d.lambda, &d.reaching, &d.switching)?;
            let o = c.observer.clone().unwrap_or_default();
            let od = &d.observer;
            let b = c.rbf.clone().unwrap_or_default();
            let bd = &d.rbf;
            ControllerSpec::RsmcNq(RsmcSpec {
                lambda,
                reaching,
                switching,
                u_max: c.u_max.or(d.u_max),
                adaptive_eta: c.adaptive_eta.unwrap_or(d.adaptive_eta),
                eta_gamma: c.eta_gamma.unwrap_or(d.eta_gamma),
                eta_band: c.eta_band.unwrap_or(d.eta_band),
                eta_min: c.eta_min.unwrap_or(d.eta_min),
                eta_max: c.eta_max.unwrap_or(d.eta_max),
                observer: ObserverSpec {
                    k1: o.k1.unwrap_or(od.k1),
                    k2: o.k2.unwrap_or(od.k2),
                    d1: o.d1.unwrap_or(od.d1),
                    d2: o.d2.unwrap_or(od.d2),
                    f1: o.f1.unwrap_or(od.f1),
                    f2: o.f2.unwrap_or(od.f2),
                    kappa1: o.kappa1.unwrap_or(od.kappa1),
                    kappa2: o.kappa2.unwrap_or(od.kappa2),
                    g_min: o.g_min.unwrap_or(od.g_min),
                    leakage1: o.leakage1.unwrap_or(od.leakage1),
                    leakage2: o.leakage2.unwrap_or(od.leakage2),
                    sigma1: o.sigma1.unwrap_or(od.sigma1),
                    sigma2: o.sigma2.unwrap_or(od.sigma2),
                    m0_1: o.m0_1.unwrap_or(od.m0_1),
                    m0_2: o.m0_2.unwrap_or(od.m0_2),
                    dead_zone1: o.dead_zone1.unwrap_or(od.dead_zone1),
                    dead_zone2: o.dead_zone2.unwrap_or(od.dead_zone2),
                    composite: o.composite.unwrap_or(od.composite),
                    projection: o.projection.unwrap_or(od.projection),
                    g_max: o.g_max.unwrap_or(od.g_max),
                    projection_band: o.projection_band.unwrap_or(od.projection_band),
                    robust_switch: o.robust_switch.unwrap_or(od.robust_switch),
                    robust_eps: o.robust_eps.unwrap_or(od.robust_eps),
                    regressor_filter: o.regressor_filter.unwrap_or(od.regressor_filter),
                    adapt: o.adapt.unwrap_or(od.adapt),
                    filter_a: o.filter_a.unwrap_or(od.filter_a),
                    x_hat0: o.x_hat0.unwrap_or(od.x_hat0),
                    g_hat0: o.g_hat0.unwrap_or(od.g_hat0),
                    w1_0: o.w1_0.unwrap_or(od.w1_0),
                },
                rbf: RbfSpec {
                    nodes: b.nodes.unwrap_or(bd.nodes),
                    centre_min: b.centre_min.unwrap_or(bd.centre_min),
                    centre_max: b.centre_max.unwrap_or(bd.centre_max),
                    b: b.b.unwrap_or(bd.b),
                },
            })
        }
        ControllerSpec::Smc(d) => {
            let (lambda, reaching, switching) =
                resolve_sliding(c, d.lambda, &d.reaching, &d.switching)?;
            ControllerSpec::Smc(SmcSpec {
                lambda,
                reaching,
                switching,
                nominal_j: c.nominal_j.unwrap_or(d.nominal_j),
                nominal_m: c.nominal_m.unwrap_or(d.nominal_m),
                nominal_l: c.nominal_l.unwrap_or(d.nominal_l),
                u_max: c.u_max.or(d.u_max),
            })
        }
        ControllerSpec::Pid(d) => ControllerSpec::Pid(Pid {
            kp: c.kp.unwrap_or(d.kp),
            ki: c.ki.unwrap_or(d.ki),
            kd: c.kd.unwrap_or(d.kd),
            tau: c.tau.unwrap_or(d.tau),
            kt: c.kt.unwrap_or(d.kt),
            derivative_on_measurement: c
                .derivative_on_measurement
                .unwrap_or(d.derivative_on_measurement),
            u_max: c.u_max.or(d.u_max),
        }),
    })
}

fn resolve_disturbance(d: &DisturbanceCfg) -> Result<Shape, PathError> {
    let k = kind_is(d.kind.name());
    if d.kind == DisturbanceKind::None {
        not_for("disturbance.value", &d.value, &k)?;
    }
    if d.kind != DisturbanceKind::Step {
        not_for("disturbance.t0", &d.t0, &k)?;
    }
    if d.kind != DisturbanceKind::Sine {
        not_for("disturbance.omega", &d.omega, &k)?;
    }
    if d.kind != DisturbanceKind::WhiteNoise {
        not_for("disturbance.seed", &d.seed, &k)?;
    }
    let value = d.value.unwrap_or(0.0);
    Ok(match default_disturbance(d.kind, value) {
        Shape::Step { value, t0 } => Shape::Step {
            value,
            t0: d.t0.unwrap_or(t0),
        },
        Shape::Sine { value, omega } => Shape::Sine {
            value,
            omega: d.omega.unwrap_or(omega),
        },
        Shape::WhiteNoise { std, seed } => Shape::WhiteNoise {
            std,
            seed: d.seed.unwrap_or(seed),
        },
        other => other,
    })
}

// ---------------------------------------------------------------- spec → file

fn sliding_cfg(
    c: &mut ControllerCfg,
    lambda: f64,
    reaching: &ReachingLaw<f64>,
    switching: &Switching<f64>,
) {
    c.lambda = Some(lambda);
    c.reaching = Some(reaching_kind(reaching));
    match *reaching {
        ReachingLaw::Constant { eta } => c.eta = Some(eta),
        ReachingLaw::Exponential { eta, mu } => {
            c.eta = Some(eta);
            c.mu = Some(mu);
        }
        ReachingLaw::Power { eta, mu, p } => {
            c.eta = Some(eta);
            c.mu = Some(mu);
            c.p = Some(p);
        }
    }
    c.switching = Some(switching_kind(switching));
    c.width = switching_width(switching);
}

impl Scenario {
    /// The scenario as a file with every field written out (what `scenario.toml` holds).
    pub fn to_file(&self) -> ScenarioFile {
        let pm = &self.plant.model;
        let mut c = ControllerCfg {
            kind: Some(self.controller_kind()),
            ..Default::default()
        };
        match &self.controller {
            ControllerSpec::RsmcNq(r) => {
                sliding_cfg(&mut c, r.lambda, &r.reaching, &r.switching);
                c.u_max = r.u_max;
                c.adaptive_eta = Some(r.adaptive_eta);
                c.eta_gamma = Some(r.eta_gamma);
                c.eta_band = Some(r.eta_band);
                c.eta_min = Some(r.eta_min);
                c.eta_max = Some(r.eta_max);
                let o = &r.observer;
                c.observer = Some(ObserverCfg {
                    k1: Some(o.k1),
                    k2: Some(o.k2),
                    d1: Some(o.d1),
                    d2: Some(o.d2),
                    f1: Some(o.f1),
                    f2: Some(o.f2),
                    kappa1: Some(o.kappa1),
                    kappa2: Some(o.kappa2),
                    g_min: Some(o.g_min),
                    leakage1: Some(o.leakage1),
                    leakage2: Some(o.leakage2),
                    sigma1: Some(o.sigma1),
                    sigma2: Some(o.sigma2),
                    m0_1: Some(o.m0_1),
                    m0_2: Some(o.m0_2),
                    dead_zone1: Some(o.dead_zone1),
                    dead_zone2: Some(o.dead_zone2),
                    composite: Some(o.composite),
                    projection: Some(o.projection),
                    g_max: Some(o.g_max),
                    projection_band: Some(o.projection_band),
                    robust_switch: Some(o.robust_switch),
                    robust_eps: Some(o.robust_eps),
                    regressor_filter: Some(o.regressor_filter),
                    adapt: Some(o.adapt),
                    filter_a: Some(o.filter_a),
                    x_hat0: Some(o.x_hat0),
                    g_hat0: Some(o.g_hat0),
                    w1_0: Some(o.w1_0),
                });
                c.rbf = Some(RbfCfg {
                    nodes: Some(r.rbf.nodes),
                    centre_min: Some(r.rbf.centre_min),
                    centre_max: Some(r.rbf.centre_max),
                    b: Some(r.rbf.b),
                });
            }
            ControllerSpec::Smc(s) => {
                sliding_cfg(&mut c, s.lambda, &s.reaching, &s.switching);
                c.u_max = s.u_max;
                c.nominal_j = Some(s.nominal_j);
                c.nominal_m = Some(s.nominal_m);
                c.nominal_l = Some(s.nominal_l);
            }
            ControllerSpec::Pid(p) => {
                c.kp = Some(p.kp);
                c.ki = Some(p.ki);
                c.kd = Some(p.kd);
                c.tau = Some(p.tau);
                c.kt = Some(p.kt);
                c.derivative_on_measurement = Some(p.derivative_on_measurement);
                c.u_max = p.u_max;
            }
        }
        let mut reference = ReferenceCfg {
            kind: reference_kind(&self.reference),
            amplitude: None,
            t0: None,
            omega: None,
            phase: None,
            offset: None,
            transition: None,
        };
        match self.reference {
            Reference::Step { amplitude, t0 } => {
                reference.amplitude = Some(amplitude);
                reference.t0 = Some(t0);
            }
            Reference::Sine {
                amplitude,
                omega,
                phase,
                offset,
            } => {
                reference.amplitude = Some(amplitude);
                reference.omega = Some(omega);
                reference.phase = Some(phase);
                reference.offset = Some(offset);
            }
            Reference::QuinticStep {
                amplitude,
                t0,
                duration,
            } => {
                reference.amplitude = Some(amplitude);
                reference.t0 = Some(t0);
                reference.transition = Some(duration);
            }
        }
        let mut disturbance = DisturbanceCfg {
            kind: disturbance_kind(&self.disturbance),
            ..Default::default()
        };
        match self.disturbance {
            Shape::None => {}
            Shape::Constant { value } => disturbance.value = Some(value),
            Shape::Step { value, t0 } => {
                disturbance.value = Some(value);
                disturbance.t0 = Some(t0);
            }
            Shape::Sine { value, omega } => {
                disturbance.value = Some(value);
                disturbance.omega = Some(omega);
            }
            Shape::WhiteNoise { std, seed } => {
                disturbance.value = Some(std);
                disturbance.seed = Some(seed);
            }
        }
        let s = &self.sensor;
        let m = &self.simulation;
        ScenarioFile {
            name: self.name.clone(),
            description: self.description.clone(),
            duration: self.duration,
            plant: PlantCfg {
                j: Some(pm.j),
                m: Some(pm.m),
                l: Some(pm.l),
                g: Some(pm.gravity),
                q0: Some(self.plant.x0[0]),
                qdot0: Some(self.plant.x0[1]),
            },
            reference,
            controller: c,
            sensor: SensorCfg {
                noise_std: Some(s.noise_std),
                velocity_noise_std: Some(s.velocity_noise_std),
                bias: Some(s.bias),
                seed: Some(s.seed),
                // written where it is not the default, so that a scenario's file stays as it was
                noise_stream: (s.noise_stream != NoiseStream::Pcg)
                    .then_some(noise_stream_kind(s.noise_stream)),
                quantization: Some(s.quantization),
                delay_samples: Some(s.delay_samples),
            },
            disturbance,
            actuator: ActuatorCfg {
                u_max: self.actuator_u_max,
            },
            simulation: SimulationCfg {
                mode: Some(mode_kind(m.mode)),
                solver: Some(m.solver),
                // written where it is not the default, so that an f64 scenario's file stays
                // as it was
                precision: (m.precision != PrecisionKind::F64).then_some(m.precision),
                dt: Some(m.dt),
                plant_substeps: Some(m.plant_substeps),
                discretization: Some(discretization_kind(m.discretization)),
                output_every: Some(m.output_every),
                trace_format: Some(m.trace_format),
                metrics_tail: Some(m.metrics_tail),
                rtol: Some(m.rtol),
                atol: Some(m.atol),
                smooth_eps: Some(m.smooth_eps),
                state_bound: Some(m.state_bound),
            },
        }
    }
}
