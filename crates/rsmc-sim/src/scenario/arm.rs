//! Arm scenarios: a TOML file naming a URDF, the start, the move, the controller (with per-joint
//! gains) and the payload — resolved into an [`ArmScenario`] whose every field has a dotted
//! path (`joints[2].controller.lambda`, `plant.payload.mass`), with its range, settable from
//! the file, from `--set` and from code alike (docs/arms.md §8).
//!
//! The file's keys *are* the paths: `[controller] kind = "rsmc"` is `controller.kind`,
//! `[[joints]]` tables are `joints[0]`, `joints[1]`, …; the URDF is read first (it fixes n, which
//! the per-joint arrays must match) and every other key is then set by its path, so a key in the
//! file and the same path in `--set` get the same check and the same message.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use rsmc_core::arm::spatial::RigidInertia;
use rsmc_core::Reference;

use crate::error::{Error, ScenarioError};
use crate::scenario::urdf::{load_urdf, UrdfArm};
use crate::sim::arm::{ArmLaw, ArmLoop, JointLaw, JointReference, RsmcPreset};

/// What the arm's joints follow.
#[derive(Clone, Debug, PartialEq)]
pub enum ArmReference {
    /// Hold q0.
    Hold,
    /// A quintic move of every joint from q0 to `q1` over [t0, t0 + duration].
    Quintic {
        /// The end of the move (rad or m per joint).
        q1: Vec<f64>,
        /// Start (s).
        t0: f64,
        /// Length (s).
        duration: f64,
    },
    /// q_d,i = q0_i + amplitude_i sin(ω_i t).
    Sine {
        /// Amplitude per joint.
        amplitude: Vec<f64>,
        /// ω per joint (rad/s).
        omega: Vec<f64>,
    },
}

/// The arm's controller.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ArmControllerKind {
    /// RSMC-NQ on every joint.
    Rsmc,
    /// The classic SMC on every joint.
    Smc,
    /// A PID on every joint.
    Pid,
    /// Computed torque with the URDF as the model.
    ComputedTorque,
}

impl ArmControllerKind {
    /// The name in files and tables.
    pub fn name(self) -> &'static str {
        match self {
            ArmControllerKind::Rsmc => "rsmc",
            ArmControllerKind::Smc => "smc",
            ArmControllerKind::Pid => "pid",
            ArmControllerKind::ComputedTorque => "computed_torque",
        }
    }
}

/// A resolved arm scenario: nothing left to default.
#[derive(Clone, Debug)]
pub struct ArmScenario {
    /// Name.
    pub name: String,
    /// One line of description.
    pub description: String,
    /// The URDF file (absolute once read from a scenario file).
    pub urdf_path: String,
    /// The arm read from it.
    pub urdf: UrdfArm,
    /// q(0) per joint.
    pub q0: Vec<f64>,
    /// Simulated time (s).
    pub duration: f64,
    /// Control period (s).
    pub dt: f64,
    /// Plant RK4 steps per control period.
    pub substeps: usize,
    /// The tail over which `max_e_tail` is taken (s).
    pub metrics_tail: f64,
    /// The references.
    pub reference: ArmReference,
    /// The controller.
    pub controller: ArmControllerKind,
    /// RSMC-NQ gains: paper or robust.
    pub preset: RsmcPreset,
    /// Computed torque: ω (rad/s) and ζ.
    pub ct_omega: f64,
    /// ζ.
    pub ct_zeta: f64,
    /// Computed torque: its model's link masses and inertias are the URDF's times this (1:
    /// exact).
    pub ct_model_scale: f64,
    /// Per-joint gain overrides: joint → (gain name → value).
    pub joint_gains: Vec<BTreeMap<String, f64>>,
    /// The payload picked up at `payload_t` (mass 0: none).
    pub payload: RigidInertia<f64>,
    /// When (s).
    pub payload_t: f64,
    /// A torque disturbance step: from `disturbance_t`, `disturbance` per joint (N·m).
    pub disturbance: Vec<f64>,
    /// When (s).
    pub disturbance_t: f64,
}

/// The per-joint gains a path may set, per controller kind.
const RSMC_GAINS: &[&str] = &[
    "lambda",
    "eta",
    "mu",
    "alpha",
    "k1",
    "k2",
    "f1",
    "f2",
    "m0",
    "g_min_ratio",
    "g_max_ratio",
];
const SMC_GAINS: &[&str] = &["lambda", "k"];
const PID_GAINS: &[&str] = &["kp", "ki", "kd"];

/// Every path of an arm scenario (per-joint ones with `[i]`), for messages and `rsmc params`.
pub const ARM_PATHS: &[(&str, &str)] = &[
    ("name", "text"),
    ("description", "text"),
    ("arm.urdf", "a URDF file, relative to the scenario's folder"),
    ("arm.q0", "n finite numbers (rad or m)"),
    ("duration", "in (0, 1e7] s"),
    ("simulation.dt", "in (0, 0.1] s, at most duration"),
    ("simulation.substeps", "in 1..=1000"),
    ("simulation.metrics_tail", "in (0, duration] s"),
    ("reference.kind", "\"hold\", \"quintic\" or \"sine\""),
    ("reference.q1", "n finite numbers (quintic)"),
    ("reference.t0", ">= 0 s (quintic)"),
    ("reference.duration", "> 0 s (quintic)"),
    ("reference.amplitude", "n finite numbers (sine)"),
    ("reference.omega", "n numbers > 0 rad/s (sine)"),
    ("controller.kind", "\"rsmc\", \"smc\", \"pid\" or \"computed_torque\""),
    ("controller.preset", "\"paper\" or \"robust\" (rsmc)"),
    ("controller.omega", "> 0 rad/s (computed_torque)"),
    ("controller.zeta", "> 0 (computed_torque)"),
    ("controller.model_scale", "> 0 (computed_torque: the model's masses and inertias × this)"),
    ("joints[i].controller.GAIN", "rsmc: lambda, eta, mu, alpha, k1, k2, f1, f2, m0, g_min_ratio, g_max_ratio (> 0; eta >= 0; m0: the switching-σ bound on ‖Ŵ1 − W⁰‖ (switching σ on if it was off); the ratios: ĝ's floor and ceiling over ĝ(0), a ceiling switching the smooth projection on); smc: lambda, k; pid: kp, ki, kd (>= 0)"),
    ("plant.payload.mass", ">= 0 kg"),
    ("plant.payload.com", "3 finite numbers (m, the last body's frame)"),
    ("plant.payload.inertia", "3 numbers >= 0 (kg·m², principal moments about the centre of mass)"),
    ("plant.payload.t", ">= 0 s (when it is picked up)"),
    ("disturbance.torque", "n finite numbers (N·m)"),
    ("disturbance.t", ">= 0 s"),
    ("VECTOR[i]", "one entry of a vector path above (arm.q0[2], disturbance.torque[0], plant.payload.com[2], …): what a study varies"),
];

/// The paths whose value is a vector, and so have entries `PATH[i]`.
const VECTOR_PATHS: &[&str] = &[
    "arm.q0",
    "reference.q1",
    "reference.amplitude",
    "reference.omega",
    "plant.payload.com",
    "plant.payload.inertia",
    "disturbance.torque",
];

fn bad(path: &str, message: impl Into<String>) -> ScenarioError {
    ScenarioError::at_path(path, message)
}

fn num(path: &str, v: &toml::Value) -> Result<f64, ScenarioError> {
    match v {
        toml::Value::Float(x) => Ok(*x),
        toml::Value::Integer(i) => Ok(*i as f64),
        toml::Value::String(s) => s
            .trim()
            .parse::<f64>()
            .map_err(|_| bad(path, format!("\"{s}\" is not a number"))),
        other => Err(bad(path, format!("{other} is not a number"))),
    }
}

fn text(path: &str, v: &toml::Value) -> Result<String, ScenarioError> {
    match v {
        toml::Value::String(s) => Ok(s.clone()),
        other => Err(bad(path, format!("{other} is not text"))),
    }
}

fn in_range(path: &str, x: f64, ok: bool, range: &str) -> Result<f64, ScenarioError> {
    if ok && x.is_finite() {
        Ok(x)
    } else {
        Err(bad(path, format!("{x}; allowed: {range}")))
    }
}

fn vector(
    path: &str,
    v: &toml::Value,
    n: usize,
    each: (&str, fn(f64) -> bool),
) -> Result<Vec<f64>, ScenarioError> {
    let items: Vec<toml::Value> = match v {
        toml::Value::Array(a) => a.clone(),
        toml::Value::String(s) => s
            .trim_matches(|c| c == '[' || c == ']')
            .split([',', ' '])
            .filter(|p| !p.is_empty())
            .map(|p| toml::Value::String(p.to_string()))
            .collect(),
        other => vec![other.clone()],
    };
    if items.len() != n {
        return Err(bad(
            path,
            format!(
                "{} values; allowed: exactly n = {n} (one per moving joint)",
                items.len()
            ),
        ));
    }
    items
        .iter()
        .enumerate()
        .map(|(i, x)| {
            let p = format!("{path}[{i}]");
            let x = num(&p, x)?;
            in_range(&p, x, (each.1)(x), each.0)
        })
        .collect()
}

/// `PATH[i]` of a vector path: the path and i.
fn entry_of(path: &str) -> Option<(&str, usize)> {
    let (head, idx) = path.strip_suffix(']')?.rsplit_once('[')?;
    let i = idx.parse().ok()?;
    VECTOR_PATHS.contains(&head).then_some((head, i))
}

impl ArmScenario {
    /// The defaults around an arm: hold q0 = 0 for 4 s, RSMC-NQ with the paper's gains at
    /// 1 kHz, 10 RK4 substeps, no payload, no disturbance.
    pub fn new(urdf: UrdfArm, urdf_path: &str, name: &str) -> Self {
        let n = urdf.arm.n();
        ArmScenario {
            name: name.into(),
            description: String::new(),
            urdf_path: urdf_path.into(),
            urdf,
            q0: vec![0.0; n],
            duration: 4.0,
            dt: 1e-3,
            substeps: 10,
            metrics_tail: 1.0,
            reference: ArmReference::Hold,
            controller: ArmControllerKind::Rsmc,
            preset: RsmcPreset::Paper,
            ct_omega: 20.0,
            ct_zeta: 1.0,
            ct_model_scale: 1.0,
            joint_gains: vec![BTreeMap::new(); n],
            payload: RigidInertia::zero(),
            payload_t: 0.0,
            disturbance: vec![0.0; n],
            disturbance_t: 0.0,
        }
    }

    /// The number of joints.
    pub fn n(&self) -> usize {
        self.q0.len()
    }

    /// Sets the parameter at `path` (any path of [`ARM_PATHS`] but `arm.urdf`); the message of
    /// a refusal names the path, the value and the allowed range, and nothing changes.
    pub fn set(&mut self, path: &str, v: &toml::Value) -> Result<(), ScenarioError> {
        if let Some((vector_path, i)) = entry_of(path) {
            return self.set_entry(path, vector_path, i, v);
        }
        let n = self.n();
        let pos = (">= 0", (|x: f64| x >= 0.0) as fn(f64) -> bool);
        let finite = ("finite", (|_: f64| true) as fn(f64) -> bool);
        let range = |p: &str| {
            ARM_PATHS
                .iter()
                .find(|(k, _)| *k == p)
                .map(|r| r.1)
                .unwrap_or("")
        };
        match path {
            "name" => self.name = text(path, v)?,
            "description" => self.description = text(path, v)?,
            "arm.urdf" => {
                return Err(bad(
                    path,
                    "is read with the file; a different arm is a different scenario",
                ))
            }
            "arm.q0" => self.q0 = vector(path, v, n, finite)?,
            "duration" => {
                let x = num(path, v)?;
                self.duration = in_range(path, x, x > 0.0 && x <= 1e7, range(path))?;
            }
            "simulation.dt" => {
                let x = num(path, v)?;
                self.dt = in_range(path, x, x > 0.0 && x <= 0.1, range(path))?;
            }
            "simulation.substeps" => {
                let x = num(path, v)?;
                let ok = x.fract() == 0.0 && (1.0..=1000.0).contains(&x);
                self.substeps = in_range(path, x, ok, range(path))? as usize;
            }
            "simulation.metrics_tail" => {
                let x = num(path, v)?;
                self.metrics_tail = in_range(path, x, x > 0.0, range(path))?;
            }
            "reference.kind" => {
                self.reference = match text(path, v)?.as_str() {
                    "hold" => ArmReference::Hold,
                    "quintic" => ArmReference::Quintic {
                        q1: self.q0.clone(),
                        t0: 0.5,
                        duration: 2.0,
                    },
                    "sine" => ArmReference::Sine {
                        amplitude: vec![0.1; n],
                        omega: vec![1.0; n],
                    },
                    other => {
                        return Err(bad(path, format!("\"{other}\"; allowed: {}", range(path))))
                    }
                }
            }
            "reference.q1" | "reference.t0" | "reference.duration" => {
                let ArmReference::Quintic { q1, t0, duration } = &mut self.reference else {
                    return Err(bad(
                        path,
                        "applies to reference.kind = \"quintic\"; set that first",
                    ));
                };
                match path {
                    "reference.q1" => *q1 = vector(path, v, n, finite)?,
                    "reference.t0" => {
                        let x = num(path, v)?;
                        *t0 = in_range(path, x, x >= 0.0, range(path))?;
                    }
                    _ => {
                        let x = num(path, v)?;
                        *duration = in_range(path, x, x > 0.0, range(path))?;
                    }
                }
            }
            "reference.amplitude" | "reference.omega" => {
                let ArmReference::Sine { amplitude, omega } = &mut self.reference else {
                    return Err(bad(
                        path,
                        "applies to reference.kind = \"sine\"; set that first",
                    ));
                };
                if path == "reference.amplitude" {
                    *amplitude = vector(path, v, n, finite)?;
                } else {
                    *omega = vector(path, v, n, ("> 0 rad/s", |x| x > 0.0))?;
                }
            }
            "controller.kind" => {
                self.controller = match text(path, v)?.as_str() {
                    "rsmc" => ArmControllerKind::Rsmc,
                    "smc" => ArmControllerKind::Smc,
                    "pid" => ArmControllerKind::Pid,
                    "computed_torque" => ArmControllerKind::ComputedTorque,
                    other => {
                        return Err(bad(path, format!("\"{other}\"; allowed: {}", range(path))))
                    }
                };
                // gains of another law do not carry over
                self.joint_gains.iter_mut().for_each(BTreeMap::clear);
            }
            "controller.preset" => {
                self.preset = match text(path, v)?.as_str() {
                    "paper" => RsmcPreset::Paper,
                    "robust" => RsmcPreset::Robust,
                    other => {
                        return Err(bad(path, format!("\"{other}\"; allowed: {}", range(path))))
                    }
                }
            }
            "controller.omega" | "controller.zeta" | "controller.model_scale" => {
                let x = num(path, v)?;
                let x = in_range(path, x, x > 0.0, range(path))?;
                match path {
                    "controller.omega" => self.ct_omega = x,
                    "controller.zeta" => self.ct_zeta = x,
                    _ => self.ct_model_scale = x,
                }
            }
            "plant.payload.mass" => {
                let x = num(path, v)?;
                self.payload.m = in_range(path, x, x >= 0.0, range(path))?;
            }
            "plant.payload.com" => {
                let c = vector(path, v, 3, finite)?;
                self.payload.c = [c[0], c[1], c[2]];
            }
            "plant.payload.inertia" => {
                let d = vector(path, v, 3, pos)?;
                self.payload.ic = [[d[0], 0.0, 0.0], [0.0, d[1], 0.0], [0.0, 0.0, d[2]]];
            }
            "plant.payload.t" => {
                let x = num(path, v)?;
                self.payload_t = in_range(path, x, x >= 0.0, range(path))?;
            }
            "disturbance.torque" => self.disturbance = vector(path, v, n, finite)?,
            "disturbance.t" => {
                let x = num(path, v)?;
                self.disturbance_t = in_range(path, x, x >= 0.0, range(path))?;
            }
            p if p.starts_with("joints[") => self.set_joint(p, v)?,
            other => {
                return Err(bad(
                    other,
                    format!(
                        "unknown parameter path of an arm scenario; the paths: {}",
                        ARM_PATHS.iter().map(|p| p.0).collect::<Vec<_>>().join(", ")
                    ),
                ))
            }
        }
        Ok(())
    }

    /// The current value of a number at `path` (a per-joint gain: its effective value, from
    /// the preset where the file sets none; `VECTOR[i]`: that entry), if the path has one.
    pub fn get_float(&self, path: &str) -> Option<f64> {
        if let Some((vector_path, i)) = entry_of(path) {
            return self.vector_value(vector_path)?.get(i).copied();
        }
        // params() writes every scalar with `{}`, which reads back to the same bits
        self.params()
            .into_iter()
            .find(|(p, _, _)| p == path)
            .and_then(|(_, v, _)| v.parse::<f64>().ok())
    }

    /// The current value of vector path `path` (one of [`VECTOR_PATHS`]), if it applies.
    fn vector_value(&self, path: &str) -> Option<Vec<f64>> {
        let c = &self.payload;
        Some(match (path, &self.reference) {
            ("arm.q0", _) => self.q0.clone(),
            ("reference.q1", ArmReference::Quintic { q1, .. }) => q1.clone(),
            ("reference.amplitude", ArmReference::Sine { amplitude, .. }) => amplitude.clone(),
            ("reference.omega", ArmReference::Sine { omega, .. }) => omega.clone(),
            ("plant.payload.com", _) => c.c.to_vec(),
            ("plant.payload.inertia", _) => vec![c.ic[0][0], c.ic[1][1], c.ic[2][2]],
            ("disturbance.torque", _) => self.disturbance.clone(),
            _ => return None,
        })
    }

    /// Sets entry `i` of vector path `vector_path` (written `path`): the vector with that entry
    /// replaced goes through the vector's own check, so the message names `path`.
    fn set_entry(
        &mut self,
        path: &str,
        vector_path: &str,
        i: usize,
        v: &toml::Value,
    ) -> Result<(), ScenarioError> {
        let Some(mut current) = self.vector_value(vector_path) else {
            let kind = if vector_path.starts_with("reference.q1") {
                "quintic"
            } else {
                "sine"
            };
            return Err(bad(
                path,
                format!("applies to reference.kind = \"{kind}\"; set that first"),
            ));
        };
        if i >= current.len() {
            return Err(bad(
                path,
                format!(
                    "entry {i}; allowed: 0..{} ({vector_path} has {} entries)",
                    current.len(),
                    current.len()
                ),
            ));
        }
        current[i] = num(path, v)?;
        let array = toml::Value::Array(current.into_iter().map(toml::Value::Float).collect());
        self.set(vector_path, &array)
    }

    fn set_joint(&mut self, path: &str, v: &toml::Value) -> Result<(), ScenarioError> {
        let n = self.n();
        let rest = &path["joints[".len()..];
        let (idx, tail) = rest
            .split_once(']')
            .ok_or_else(|| bad(path, "expected joints[i].controller.GAIN"))?;
        let i: usize = idx.parse().map_err(|_| {
            bad(
                path,
                format!("\"{idx}\" is not a joint index; allowed: 0..{n}"),
            )
        })?;
        if i >= n {
            return Err(bad(
                path,
                format!("joint {i}; allowed: 0..{n} (the arm has {n} moving joints)"),
            ));
        }
        let gain = tail
            .strip_prefix(".controller.")
            .ok_or_else(|| bad(path, "expected joints[i].controller.GAIN"))?;
        let allowed = match self.controller {
            ArmControllerKind::Rsmc => RSMC_GAINS,
            ArmControllerKind::Smc => SMC_GAINS,
            ArmControllerKind::Pid => PID_GAINS,
            ArmControllerKind::ComputedTorque => &[],
        };
        if !allowed.contains(&gain) {
            return Err(bad(
                path,
                format!(
                    "\"{gain}\" is not a per-joint gain of controller.kind = {:?}; allowed: {}",
                    self.controller,
                    if allowed.is_empty() {
                        "none (computed torque's gains are controller.omega, controller.zeta)"
                            .into()
                    } else {
                        allowed.join(", ")
                    }
                ),
            ));
        }
        let x = num(path, v)?;
        let ok = match gain {
            "eta" | "kp" | "ki" | "kd" | "k" => x >= 0.0,
            _ => x > 0.0,
        };
        let range = if matches!(gain, "eta" | "kp" | "ki" | "kd" | "k") {
            ">= 0"
        } else {
            "> 0"
        };
        let x = in_range(path, x, ok, range)?;
        self.joint_gains[i].insert(gain.to_string(), x);
        Ok(())
    }

    /// Reads an arm scenario: the file's `arm.urdf` first, then every other key by its path.
    pub fn from_toml(src: &str, file: &str, dir: &Path) -> Result<ArmScenario, Error> {
        let table: toml::Table = toml::from_str(src).map_err(|e| ScenarioError {
            file: file.into(),
            line: e.span().map(|s| src[..s.start].lines().count().max(1)),
            field: String::new(),
            message: e.message().to_string(),
        })?;
        let locate = |e: ScenarioError| -> Error {
            let key = e
                .field
                .rsplit('.')
                .next()
                .unwrap_or("")
                .split('[')
                .next()
                .unwrap_or("")
                .to_string();
            let line = src
                .lines()
                .position(|l| {
                    let t = l.trim_start();
                    t.starts_with(&key) && t[key.len()..].trim_start().starts_with('=')
                })
                .map(|i| i + 1);
            Error::Scenario(ScenarioError {
                file: file.into(),
                line,
                ..e
            })
        };
        let urdf_rel = table
            .get("arm")
            .and_then(|a| a.get("urdf"))
            .and_then(|u| u.as_str())
            .ok_or_else(|| {
                locate(bad(
                    "arm.urdf",
                    "missing: an arm scenario names its URDF file",
                ))
            })?
            .to_string();
        let urdf_path: PathBuf = dir.join(&urdf_rel);
        let urdf = load_urdf(&urdf_path)?;
        let stem = Path::new(file)
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        // kept absolute, so that the resolved scenario.toml written elsewhere reruns
        let absolute = std::fs::canonicalize(&urdf_path).unwrap_or(urdf_path);
        let mut sc = ArmScenario::new(urdf, &absolute.display().to_string(), &stem);
        // the kinds first: the paths that depend on them are checked against the kind chosen
        let mut pairs = Vec::new();
        flatten("", &toml::Value::Table(table), &mut pairs);
        pairs.sort_by_key(|(p, _)| match p.as_str() {
            "arm.q0" => 0,
            "reference.kind" | "controller.kind" => 1,
            _ => 2,
        });
        for (p, v) in pairs {
            if p == "arm.urdf" {
                continue;
            }
            sc.set(&p, &v).map_err(locate)?;
        }
        sc.check().map_err(locate)?;
        Ok(sc)
    }

    /// Reads an arm scenario file.
    pub fn from_file(path: &Path) -> Result<ArmScenario, Error> {
        let src = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        let dir = path.parent().unwrap_or(Path::new("."));
        Self::from_toml(&src, &path.display().to_string(), dir)
    }

    /// Whether a scenario file's text describes an arm (a top-level `[arm]` table).
    pub fn is_arm(src: &str) -> bool {
        toml::from_str::<toml::Table>(src)
            .map(|t| t.contains_key("arm"))
            .unwrap_or(false)
    }

    /// Cross-field rules.
    pub fn check(&self) -> Result<(), ScenarioError> {
        if let ArmLaw::PerJoint(laws) = &self.to_loop().law {
            for (i, l) in laws.iter().enumerate() {
                let JointLaw::Rsmc(c) = l else { continue };
                let p = &c.controller.observer.params;
                if let rsmc_core::Projection::Smooth { g_max, band } = p.projection {
                    if g_max <= p.g_min + 2.0 * band {
                        return Err(bad(
                            &format!("joints[{i}].controller.g_max_ratio"),
                            format!(
                                "ĝ's ceiling {g_max:.4e} is not above its floor {:.4e} plus twice the projection band {band:.4e}; allowed: g_max_ratio > g_min_ratio + 0.05",
                                p.g_min
                            ),
                        ));
                    }
                }
            }
        }
        if self.dt > self.duration {
            return Err(bad(
                "simulation.dt",
                format!("{}; allowed: at most duration = {}", self.dt, self.duration),
            ));
        }
        if self.metrics_tail > self.duration {
            return Err(bad(
                "simulation.metrics_tail",
                format!(
                    "{}; allowed: in (0, duration = {}]",
                    self.metrics_tail, self.duration
                ),
            ));
        }
        Ok(())
    }

    /// The closed loop of `sim::arm` this scenario describes.
    pub fn to_loop(&self) -> ArmLoop {
        let n = self.n();
        let arm = &self.urdf.arm;
        let references = (0..n)
            .map(|i| match &self.reference {
                ArmReference::Hold => JointReference {
                    offset: self.q0[i],
                    shape: Reference::Step {
                        amplitude: 0.0,
                        t0: 0.0,
                    },
                },
                ArmReference::Quintic { q1, t0, duration } => {
                    JointReference::quintic(self.q0[i], q1[i], *t0, *duration)
                }
                ArmReference::Sine { amplitude, omega } => JointReference {
                    offset: self.q0[i],
                    shape: Reference::Sine {
                        amplitude: amplitude[i],
                        omega: omega[i],
                        phase: 0.0,
                        offset: 0.0,
                    },
                },
            })
            .collect();
        let mut law = match self.controller {
            ArmControllerKind::Rsmc => ArmLaw::rsmc(arm, &self.q0, self.preset, self.dt),
            ArmControllerKind::Smc => ArmLaw::smc(arm, &self.q0, self.dt),
            ArmControllerKind::Pid => ArmLaw::pid(arm, &self.q0, self.dt),
            ArmControllerKind::ComputedTorque => ArmLaw::ComputedTorque {
                model: Box::new(scaled(arm, self.ct_model_scale)),
                omega: self.ct_omega,
                zeta: self.ct_zeta,
            },
        };
        if let ArmLaw::PerJoint(laws) = &mut law {
            for (l, gains) in laws.iter_mut().zip(&self.joint_gains) {
                for (g, &x) in gains {
                    apply_gain(l, g, x);
                }
            }
        }
        ArmLoop {
            plant: *arm,
            q0: self.q0.clone(),
            references,
            law,
            dt: self.dt,
            substeps: self.substeps,
            duration: self.duration,
            effort: self.urdf.joints.iter().map(|j| j.effort).collect(),
            payload_change: (self.payload.m > 0.0).then_some((self.payload_t, self.payload)),
            disturbance: self
                .disturbance
                .iter()
                .any(|&d| d != 0.0)
                .then(|| (self.disturbance_t, self.disturbance.clone())),
        }
    }

    /// Every path with its value as resolved (per-joint gains as the law uses them, the
    /// presets' scaled to each joint included) and what is allowed: `rsmc params ARM.toml`.
    pub fn params(&self) -> Vec<(String, String, String)> {
        let list = |v: &[f64]| {
            format!(
                "[{}]",
                v.iter()
                    .map(|x| format!("{x:.6}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        };
        let range = |p: &str| {
            ARM_PATHS
                .iter()
                .find(|(k, _)| *k == p)
                .map(|r| r.1.to_string())
                .unwrap_or_default()
        };
        let mut rows: Vec<(String, String)> = vec![
            ("name".into(), self.name.clone()),
            ("arm.urdf".into(), self.urdf_path.clone()),
            ("arm.q0".into(), list(&self.q0)),
            ("duration".into(), format!("{}", self.duration)),
            ("simulation.dt".into(), format!("{}", self.dt)),
            ("simulation.substeps".into(), format!("{}", self.substeps)),
            (
                "simulation.metrics_tail".into(),
                format!("{}", self.metrics_tail),
            ),
        ];
        match &self.reference {
            ArmReference::Hold => rows.push(("reference.kind".into(), "hold".into())),
            ArmReference::Quintic { q1, t0, duration } => {
                rows.push(("reference.kind".into(), "quintic".into()));
                rows.push(("reference.q1".into(), list(q1)));
                rows.push(("reference.t0".into(), format!("{t0}")));
                rows.push(("reference.duration".into(), format!("{duration}")));
            }
            ArmReference::Sine { amplitude, omega } => {
                rows.push(("reference.kind".into(), "sine".into()));
                rows.push(("reference.amplitude".into(), list(amplitude)));
                rows.push(("reference.omega".into(), list(omega)));
            }
        }
        let law = self.to_loop().law;
        match &law {
            ArmLaw::PerJoint(laws) => {
                rows.push(("controller.kind".into(), self.controller.name().to_string()));
                if self.controller == ArmControllerKind::Rsmc {
                    rows.push((
                        "controller.preset".into(),
                        format!("{:?}", self.preset).to_lowercase(),
                    ));
                }
                for (i, l) in laws.iter().enumerate() {
                    let gains: Vec<(&str, f64)> = match l {
                        JointLaw::Rsmc(c) => {
                            let c = &c.controller;
                            let p = &c.observer.params;
                            let (eta, mu) = match c.reaching {
                                rsmc_core::ReachingLaw::Exponential { eta, mu } => (eta, mu),
                                _ => (c.reaching.eta(), f64::NAN),
                            };
                            let alpha = match c.switching {
                                rsmc_core::Switching::Tanh { width } => width,
                                _ => f64::NAN,
                            };
                            {
                                let m0 = match p.leak1 {
                                    rsmc_core::Leakage::SwitchingSigma { m0, .. } => m0,
                                    _ => f64::NAN,
                                };
                                let h0 = c.observer.rbf.h(c.initial.x_hat);
                                let g0: f64 =
                                    c.initial.w2.iter().zip(&h0).map(|(w, h)| w * h).sum();
                                let g_max = match p.projection {
                                    rsmc_core::Projection::Smooth { g_max, .. } => g_max,
                                    rsmc_core::Projection::Hard => f64::INFINITY,
                                };
                                vec![
                                    ("lambda", c.lambda),
                                    ("eta", eta),
                                    ("mu", mu),
                                    ("alpha", alpha),
                                    ("k1", p.k1),
                                    ("k2", p.k2),
                                    ("f1", p.f1[0]),
                                    ("f2", p.f2[0]),
                                    ("m0", m0),
                                    ("g_min_ratio", p.g_min / g0),
                                    ("g_max_ratio", g_max / g0),
                                ]
                            }
                        }
                        JointLaw::Smc(c) => vec![
                            ("lambda", c.controller.lambda),
                            ("k", c.controller.reaching.eta()),
                        ],
                        JointLaw::Pid(c) => vec![
                            ("kp", c.controller.kp),
                            ("ki", c.controller.ki),
                            ("kd", c.controller.kd),
                        ],
                    };
                    for (g, x) in gains {
                        rows.push((format!("joints[{i}].controller.{g}"), format!("{x}")));
                    }
                }
            }
            ArmLaw::ComputedTorque { omega, zeta, .. } => {
                rows.push(("controller.kind".into(), "computed_torque".into()));
                rows.push(("controller.omega".into(), format!("{omega}")));
                rows.push(("controller.zeta".into(), format!("{zeta}")));
                rows.push((
                    "controller.model_scale".into(),
                    format!("{}", self.ct_model_scale),
                ));
            }
        }
        let p = &self.payload;
        rows.push(("plant.payload.mass".into(), format!("{}", p.m)));
        rows.push(("plant.payload.com".into(), list(&p.c)));
        rows.push((
            "plant.payload.inertia".into(),
            list(&[p.ic[0][0], p.ic[1][1], p.ic[2][2]]),
        ));
        rows.push(("plant.payload.t".into(), format!("{}", self.payload_t)));
        rows.push(("disturbance.torque".into(), list(&self.disturbance)));
        rows.push(("disturbance.t".into(), format!("{}", self.disturbance_t)));
        rows.into_iter()
            .map(|(p, v)| {
                let key = if p.starts_with("joints[") {
                    "joints[i].controller.GAIN".to_string()
                } else {
                    p.clone()
                };
                let r = range(&key);
                (p, v, r)
            })
            .collect()
    }

    /// The resolved scenario as TOML (every path, so that the file reruns it exactly).
    pub fn to_toml(&self) -> String {
        let list = |v: &[f64]| {
            format!(
                "[{}]",
                v.iter()
                    .map(|x| format!("{x:?}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        };
        let mut s = format!(
            "name = {:?}\ndescription = {:?}\nduration = {:?}\n\n[arm]\nurdf = {:?}\nq0 = {}\n\n[simulation]\ndt = {:?}\nsubsteps = {}\nmetrics_tail = {:?}\n\n[reference]\n",
            self.name, self.description, self.duration, self.urdf_path, list(&self.q0), self.dt, self.substeps, self.metrics_tail
        );
        match &self.reference {
            ArmReference::Hold => s += "kind = \"hold\"\n",
            ArmReference::Quintic { q1, t0, duration } => {
                s += &format!(
                    "kind = \"quintic\"\nq1 = {}\nt0 = {t0:?}\nduration = {duration:?}\n",
                    list(q1)
                )
            }
            ArmReference::Sine { amplitude, omega } => {
                s += &format!(
                    "kind = \"sine\"\namplitude = {}\nomega = {}\n",
                    list(amplitude),
                    list(omega)
                )
            }
        }
        let kind = match self.controller {
            ArmControllerKind::Rsmc => "rsmc",
            ArmControllerKind::Smc => "smc",
            ArmControllerKind::Pid => "pid",
            ArmControllerKind::ComputedTorque => "computed_torque",
        };
        let preset = match self.preset {
            RsmcPreset::Paper => "paper",
            RsmcPreset::Robust => "robust",
        };
        s += &format!(
            "\n[controller]\nkind = {kind:?}\npreset = {preset:?}\nomega = {:?}\nzeta = {:?}\nmodel_scale = {:?}\n",
            self.ct_omega, self.ct_zeta, self.ct_model_scale
        );
        let p = &self.payload;
        s += &format!(
            "\n[plant.payload]\nmass = {:?}\ncom = {}\ninertia = {}\nt = {:?}\n\n[disturbance]\ntorque = {}\nt = {:?}\n",
            p.m,
            list(&p.c),
            list(&[p.ic[0][0], p.ic[1][1], p.ic[2][2]]),
            self.payload_t,
            list(&self.disturbance),
            self.disturbance_t
        );
        for g in &self.joint_gains {
            s += "\n[[joints]]\n[joints.controller]\n";
            for (k, v) in g {
                s += &format!("{k} = {v:?}\n");
            }
        }
        s
    }
}

/// The arm with every link's mass and inertia multiplied by `k` (a mis-stated model).
fn scaled(arm: &rsmc_core::arm::Arm<f64>, k: f64) -> rsmc_core::arm::Arm<f64> {
    let mut m = rsmc_core::arm::Arm::new(arm.gravity);
    for i in 0..arm.n() {
        let (Some(j), Some(b), Some(f)) = (arm.joint(i), arm.body(i), arm.friction(i)) else {
            continue;
        };
        let mut b = *b;
        b.m *= k;
        b.ic.iter_mut().flatten().for_each(|x| *x *= k);
        // the masses are validated (>= 0) and k > 0: push cannot refuse them
        let _ = m.push(*j, b, *f);
    }
    m
}

fn apply_gain(l: &mut JointLaw, g: &str, x: f64) {
    match l {
        JointLaw::Rsmc(c) => {
            let law = &mut c.controller;
            // ĝ(0) = Σ Ŵ2(0)ᵢ hᵢ(x̂(0))
            let h0 = law.observer.rbf.h(law.initial.x_hat);
            let g0: f64 = law.initial.w2.iter().zip(&h0).map(|(w, h)| w * h).sum();
            let p = &mut law.observer.params;
            match g {
                "lambda" => law.lambda = x,
                "eta" => {
                    if let rsmc_core::ReachingLaw::Exponential { mu, .. } = law.reaching {
                        law.reaching = rsmc_core::ReachingLaw::Exponential { eta: x, mu };
                    }
                    law.initial.eta_hat = x;
                }
                "mu" => {
                    if let rsmc_core::ReachingLaw::Exponential { eta, .. } = law.reaching {
                        law.reaching = rsmc_core::ReachingLaw::Exponential { eta, mu: x };
                    }
                }
                "alpha" => law.switching = rsmc_core::Switching::Tanh { width: x },
                "k1" => p.k1 = x,
                "k2" => p.k2 = x,
                "f1" => p.f1 = [x; 7],
                "f2" => p.f2 = [x; 7],
                // the ĝ bounds as multiples of ĝ(0) = 1/M_ii(q0)
                "g_min_ratio" => p.g_min = x * g0,
                // a bound above switches the hard floor to the smooth projection onto
                // [g_min, g_max] (its band 2.5 % of ĝ(0), as the robust preset's)
                "g_max_ratio" => {
                    let band = match p.projection {
                        rsmc_core::Projection::Smooth { band, .. } => band,
                        rsmc_core::Projection::Hard => 0.025 * g0,
                    };
                    p.projection = rsmc_core::Projection::Smooth {
                        g_max: x * g0,
                        band,
                    };
                }
                // a bound on ‖Ŵ1 − W⁰‖ switches Ŵ1's leakage to switching σ (σ₀ = 0.1, the
                // robust preset's) where it was another
                "m0" => {
                    let sigma0 = match p.leak1 {
                        rsmc_core::Leakage::SwitchingSigma { sigma0, .. } => sigma0,
                        _ => 0.1,
                    };
                    p.leak1 = rsmc_core::Leakage::SwitchingSigma { sigma0, m0: x };
                }
                _ => {}
            }
            c.reset();
        }
        JointLaw::Smc(c) => {
            match g {
                "lambda" => c.controller.lambda = x,
                "k" => c.controller.reaching = rsmc_core::ReachingLaw::Constant { eta: x },
                _ => {}
            }
            c.reset();
        }
        JointLaw::Pid(c) => {
            match g {
                "kp" => c.controller.kp = x,
                "ki" => c.controller.ki = x,
                "kd" => c.controller.kd = x,
                _ => {}
            }
            c.reset();
        }
    }
}

fn flatten(prefix: &str, v: &toml::Value, out: &mut Vec<(String, toml::Value)>) {
    match v {
        toml::Value::Table(t) => {
            for (k, x) in t {
                let p = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                flatten(&p, x, out);
            }
        }
        toml::Value::Array(a) if prefix == "joints" => {
            for (i, x) in a.iter().enumerate() {
                flatten(&format!("joints[{i}]"), x, out);
            }
        }
        other => out.push((prefix.to_string(), other.clone())),
    }
}
