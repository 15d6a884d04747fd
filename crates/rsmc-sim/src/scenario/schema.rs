//! The scenario file: the TOML schema as written by people, every field optional where a
//! default exists. This module only parses; [`crate::scenario::spec`] resolves a parsed file into the
//! typed spec, filling every default, and [`crate::scenario::validate`] checks its ranges.
//!
//! Line numbers for messages come from toml's own spans ([`Locations`], built from
//! `toml::de::DeTable`, which keeps a span for every key and value, inline tables included).

use std::ops::Range;

use serde::{Deserialize, Serialize};
use toml::de::{DeTable, DeValue};

use crate::error::ScenarioError;
use crate::scenario::kinds::*;

/// A whole experiment as written in a file.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// Short identifier used in tables and file names ([`DEFAULT_NAME`] when left out).
    #[serde(default = "default_name")]
    pub name: String,
    /// One line on what the scenario shows.
    #[serde(default)]
    pub description: String,
    /// Simulated time (s); [`DEFAULT_DURATION`] when left out.
    #[serde(default = "default_duration")]
    pub duration: f64,
    /// The robot.
    #[serde(default)]
    pub plant: PlantCfg,
    /// The desired trajectory x1d(t) (the paper's step when left out).
    #[serde(default)]
    pub reference: ReferenceCfg,
    /// The control law and its parameters (the paper's RSMC-NQ when left out).
    #[serde(default)]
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

/// The name of a scenario that gives none.
pub const DEFAULT_NAME: &str = "scenario";

/// The duration of a scenario that gives none (s): the span of the paper's figures.
pub const DEFAULT_DURATION: f64 = 10.0;

fn default_name() -> String {
    DEFAULT_NAME.into()
}

fn step_kind() -> ReferenceKind {
    ReferenceKind::Step
}

fn default_duration() -> f64 {
    DEFAULT_DURATION
}

impl Default for ReferenceCfg {
    /// The paper's step (`kind = "step"`, every other field at its default).
    fn default() -> Self {
        ReferenceCfg {
            kind: ReferenceKind::Step,
            amplitude: None,
            t0: None,
            omega: None,
            phase: None,
            offset: None,
            transition: None,
        }
    }
}

/// The single-link robot (eqs. 1–3).
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PlantCfg {
    /// J (kg·m²).
    #[serde(rename = "J", default, skip_serializing_if = "Option::is_none")]
    pub j: Option<f64>,
    /// m (kg).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub m: Option<f64>,
    /// l (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub l: Option<f64>,
    /// g (m/s²).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub g: Option<f64>,
    /// q(0) (rad).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub q0: Option<f64>,
    /// q̇(0) (rad/s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub qdot0: Option<f64>,
}

/// The desired trajectory.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ReferenceCfg {
    /// step | sine | quintic_step (step when left out).
    #[serde(default = "step_kind")]
    pub kind: ReferenceKind,
    /// Height or amplitude (rad).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub amplitude: Option<f64>,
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

/// The control law. What is left out takes the default of the chosen `kind`; a field that
/// does not apply to `kind` is an error.
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ControllerCfg {
    /// rsmc_nq | smc | pid.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kind: Option<ControllerKind>,
    /// λ (rsmc_nq, smc).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lambda: Option<f64>,
    /// Reaching law (rsmc_nq, smc).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reaching: Option<ReachingKind>,
    /// η: switching gain (the SMC baseline's k).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eta: Option<f64>,
    /// μ (exponential, power).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mu: Option<f64>,
    /// Exponent p of the power law.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub p: Option<f64>,
    /// σ(s) (rsmc_nq, smc).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub switching: Option<SwitchKind>,
    /// Width α (tanh) or φ (saturation) of σ(s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub width: Option<f64>,
    /// Controller-side limit |u| ≤ u_max (N·m).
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
    /// PID: Kp.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kp: Option<f64>,
    /// PID: Ki.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ki: Option<f64>,
    /// PID: Kd.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kd: Option<f64>,
    /// PID: derivative filter τ (s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tau: Option<f64>,
    /// PID: anti-windup gain Kt (1/s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kt: Option<f64>,
    /// PID: differentiate −y instead of e.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub derivative_on_measurement: Option<bool>,
    /// rsmc_nq: adapt η of the reaching law (Plestan et al. 2010).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub adaptive_eta: Option<bool>,
    /// rsmc_nq: γ of η̂'s law.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eta_gamma: Option<f64>,
    /// rsmc_nq: ε, the band on |s| inside which η̂ decays.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eta_band: Option<f64>,
    /// rsmc_nq: lower bound of η̂.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eta_min: Option<f64>,
    /// rsmc_nq: upper bound of η̂.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eta_max: Option<f64>,
    /// rsmc_nq: the observer (eqs. 8–10).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub observer: Option<ObserverCfg>,
    /// rsmc_nq: the RBF network (eqs. 5, 7).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rbf: Option<RbfCfg>,
}

/// The adaptive observer (eqs. 8–10).
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ObserverCfg {
    /// K1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub k1: Option<f64>,
    /// K2.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub k2: Option<f64>,
    /// D1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub d1: Option<f64>,
    /// D2.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub d2: Option<f64>,
    /// diag(F1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub f1: Option<f64>,
    /// diag(F2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub f2: Option<f64>,
    /// κ1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kappa1: Option<f64>,
    /// κ2.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kappa2: Option<f64>,
    /// Floor under ĝ.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub g_min: Option<f64>,
    /// Leakage of Ŵ1's law.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub leakage1: Option<LeakageKind>,
    /// Leakage of Ŵ2's law.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub leakage2: Option<LeakageKind>,
    /// σ, σ₀ or ν of Ŵ1's leakage.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sigma1: Option<f64>,
    /// σ, σ₀ or ν of Ŵ2's leakage.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sigma2: Option<f64>,
    /// M₀ of Ŵ1's switching σ.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub m0_1: Option<f64>,
    /// M₀ of Ŵ2's switching σ.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub m0_2: Option<f64>,
    /// d₀ of the dead zone on ỹ in Ŵ1's law.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dead_zone1: Option<f64>,
    /// d₀ of the dead zone on ỹ in Ŵ2's law.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dead_zone2: Option<f64>,
    /// γ_c of composite adaptation (s_y in Ŵ1's law; 0: none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub composite: Option<f64>,
    /// How ĝ is kept in its bounds: hard (floor and reset) or smooth (Lavretsky's operator).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub projection: Option<ProjectionKind>,
    /// Upper bound of ĝ (smooth projection).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub g_max: Option<f64>,
    /// δ, the boundary band of the smooth projection.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub projection_band: Option<f64>,
    /// sign (paper) or tanh (smoothed, width `robust_eps`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robust_switch: Option<SwitchKind>,
    /// ε of the smoothed robust switch.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robust_eps: Option<f64>,
    /// Use the filtered regressor h̄̇ = h − a h̄ in the adaptation law.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub regressor_filter: Option<bool>,
    /// Adapt Ŵ by eq. (10); `false` holds Ŵ at its initial value (the ablation).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub adapt: Option<bool>,
    /// a of the regressor filter.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub filter_a: Option<f64>,
    /// x̂(0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x_hat0: Option<[f64; 2]>,
    /// ĝ(0): sets the uniform Ŵ2(0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub g_hat0: Option<f64>,
    /// Every component of Ŵ1(0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub w1_0: Option<f64>,
}

/// The RBF network: `nodes` centres equally spaced on [centre_min, centre_max] in both
/// coordinates, width `b`.
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RbfCfg {
    /// Node count.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nodes: Option<usize>,
    /// First centre.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub centre_min: Option<f64>,
    /// Last centre.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub centre_max: Option<f64>,
    /// Width b.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub b: Option<f64>,
}

/// The position sensor.
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SensorCfg {
    /// Standard deviation of white noise on y (rad).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise_std: Option<f64>,
    /// Standard deviation of white noise on the measured rate (rad/s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity_noise_std: Option<f64>,
    /// Constant offset of y (rad).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bias: Option<f64>,
    /// Seed of the noise generators.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// The noise generator: pcg (default) or philox.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise_stream: Option<NoiseStreamKind>,
    /// Quantisation step of y (rad); 0 = off.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub quantization: Option<f64>,
    /// Delay of the measurement in samples.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub delay_samples: Option<usize>,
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
    /// Physical torque limit |u| ≤ u_max (N·m); none by default.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub u_max: Option<f64>,
}

/// Solver and output settings.
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SimulationCfg {
    /// continuous | sampled.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mode: Option<ModeKind>,
    /// rk4 | adaptive.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub solver: Option<SolverKind>,
    /// The batched engine's lanes: f64 | f32.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub precision: Option<PrecisionKind>,
    /// RK4 step (continuous) or controller period (sampled) (s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dt: Option<f64>,
    /// Plant RK4 steps per controller period (sampled).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plant_substeps: Option<usize>,
    /// Controller update in sampled mode: euler | rk4.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub discretization: Option<DiscretizationKind>,
    /// Keep every n-th step in the trace.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub output_every: Option<usize>,
    /// The trace files of `rsmc run`: csv | npy | both | none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub trace_format: Option<TraceFormatKind>,
    /// Tail window for the steady-state RMSE (s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub metrics_tail: Option<f64>,
    /// Adaptive solver: relative tolerance.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rtol: Option<f64>,
    /// Adaptive solver: absolute tolerance.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub atol: Option<f64>,
    /// Adaptive solver: ε of tanh(ỹ/ε) replacing sign(ỹ).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub smooth_eps: Option<f64>,
    /// Stop the run as failed when |q| or |q̇| exceeds this.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub state_bound: Option<f64>,
}

/// Where each key of a TOML document is written: dotted path → byte spans of its key and
/// value, from toml's spanned document tree.
#[derive(Clone, Debug, Default)]
pub struct Locations {
    entries: Vec<Entry>,
    line_starts: Vec<usize>,
}

#[derive(Clone, Debug)]
struct Entry {
    path: String,
    key: Range<usize>,
    value: Range<usize>,
    is_table: bool,
}

impl Locations {
    /// The locations of `src` (best effort: a document with syntax errors still yields the
    /// keys that could be read).
    pub fn of(src: &str) -> Self {
        let (doc, _errors) = DeTable::parse_recoverable(src);
        let mut entries = Vec::new();
        collect(doc.get_ref(), "", &mut entries);
        let mut line_starts = vec![0];
        line_starts.extend(src.match_indices('\n').map(|(i, _)| i + 1));
        Self {
            entries,
            line_starts,
        }
    }

    /// 1-based line of a byte offset.
    pub fn line_of(&self, offset: usize) -> usize {
        self.line_starts.partition_point(|&s| s <= offset).max(1)
    }

    /// The line where `path` is written; failing that, where its nearest written parent table
    /// is (a default that breaks a rule is reported at the table that holds it).
    pub fn line(&self, path: &str) -> Option<usize> {
        let mut p = path;
        loop {
            if let Some(e) = self.entries.iter().find(|e| e.path == p) {
                return Some(self.line_of(e.key.start));
            }
            match p.rfind('.') {
                Some(i) => p = &p[..i],
                None => return None,
            }
        }
    }

    /// The dotted path written at the byte range `span` of an error: the key or value that is
    /// exactly that span, else the innermost one holding it. `text` is the source text at the
    /// span (the key of a duplicate, which the tree does not hold).
    pub fn path_at(&self, span: Range<usize>, text: &str) -> String {
        if let Some(e) = self
            .entries
            .iter()
            .filter(|e| e.key == span || e.value == span)
            .max_by_key(|e| e.path.len())
        {
            return e.path.clone();
        }
        let at = span.start;
        // an empty span (an error at the end of a value) belongs to the value it ends
        let empty = span.is_empty();
        let inside = |r: &Range<usize>| r.start <= at && (at < r.end || (empty && at == r.end));
        let innermost = self
            .entries
            .iter()
            .filter_map(|e| {
                if inside(&e.key) {
                    Some((e, true, e.key.len()))
                } else if inside(&e.value) {
                    Some((e, false, e.value.len()))
                } else {
                    None
                }
            })
            .min_by_key(|x| x.2);
        let key = text
            .trim()
            .trim_matches(|c| c == '[' || c == ']' || c == '"')
            .trim();
        match innermost {
            Some((e, false, _)) if e.is_table => join(&e.path, key),
            Some((e, _, _)) => e.path.clone(),
            None => key.to_string(),
        }
    }
}

fn join(table: &str, key: &str) -> String {
    if table.is_empty() {
        key.to_string()
    } else {
        format!("{table}.{key}")
    }
}

fn collect(table: &DeTable<'_>, prefix: &str, out: &mut Vec<Entry>) {
    for (k, v) in table.iter() {
        let path = join(prefix, k.get_ref());
        let sub = match v.get_ref() {
            DeValue::Table(t) => Some(t),
            _ => None,
        };
        out.push(Entry {
            path: path.clone(),
            key: k.span(),
            value: v.span(),
            is_table: sub.is_some(),
        });
        if let Some(t) = sub {
            collect(t, &path, out);
        }
    }
}

/// Parses a scenario file's text. Errors carry the file, the line and the dotted field from
/// toml's spans.
pub fn parse(src: &str, file: &str) -> Result<(ScenarioFile, Locations), ScenarioError> {
    if src.trim().is_empty() {
        return Err(ScenarioError::whole_file(
            file,
            "the file is empty; write at least one field (every field has a default: \
             `name = \"x\"` alone is the paper's step case)",
        ));
    }
    let locations = Locations::of(src);
    let parsed: Result<ScenarioFile, toml::de::Error> = toml::from_str(src);
    match parsed {
        Ok(f) => Ok((f, locations)),
        Err(e) => {
            // a span over the whole document (a missing top-level field) points nowhere
            let span = e
                .span()
                .filter(|s| !(s.start == 0 && (s.end == 0 || s.end >= src.trim_end().len())));
            let (line, field) = match span {
                Some(s) => {
                    let text = src.get(s.clone()).unwrap_or("");
                    let field = if is_syntax_error(e.message()) && text.trim().is_empty() {
                        String::new()
                    } else {
                        locations.path_at(s.clone(), text)
                    };
                    (Some(locations.line_of(s.start)), field)
                }
                None => (None, String::new()),
            };
            Err(ScenarioError {
                file: file.into(),
                line,
                field,
                message: e.message().trim().replace('\n', " "),
            })
        }
    }
}

fn is_syntax_error(msg: &str) -> bool {
    msg.contains("expected `=`")
}
