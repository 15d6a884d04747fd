//! `rsmc.Arm`: a serial arm read from URDF, its dynamics (RNEA, ABA, CRBA, gravity) on numpy
//! arrays — what the cross-checks against Pinocchio and MuJoCo call, and what a user closes
//! another simulator around.

use numpy::{PyArray1, PyArray2, PyReadonlyArray1};
use pyo3::prelude::*;
use rsmc_core::arm::spatial::RigidInertia;
use rsmc_core::arm::{JointKind, JointVector, MAX_JOINTS};
use rsmc_core::RefSample;
use rsmc_sim::scenario::urdf::{self, UrdfArm};
use rsmc_sim::sim::arm::{self as simarm, ArmLaw, RsmcPreset};

use crate::{to_py, ScenarioError};

/// (q, q̇) as numpy arrays.
type Pair<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>);

/// A serial arm from URDF (`Arm.from_urdf(path)`): joint-space dynamics in SI units, q in the
/// URDF's joint order.
#[pyclass(module = "rsmc._rsmc", frozen)]
pub struct Arm {
    inner: std::sync::RwLock<UrdfArm>,
}

fn joint_vector(name: &str, x: &PyReadonlyArray1<'_, f64>, n: usize) -> PyResult<JointVector<f64>> {
    let s = x.as_slice()?;
    if s.len() != n {
        return Err(ScenarioError::new_err(format!(
            "{name}: {} values; allowed: exactly n = {n} (one per moving joint)",
            s.len()
        )));
    }
    if let Some((i, v)) = s.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(ScenarioError::new_err(format!(
            "{name}[{i}]: {v}; allowed: a finite number"
        )));
    }
    let mut out = [0.0; MAX_JOINTS];
    out[..n].copy_from_slice(s);
    Ok(out)
}

impl Arm {
    fn with<R>(&self, f: impl FnOnce(&UrdfArm) -> R) -> R {
        let g = self.inner.read().unwrap_or_else(|e| e.into_inner());
        f(&g)
    }
}

#[pymethods]
impl Arm {
    /// Reads a URDF file.
    #[staticmethod]
    fn from_urdf(path: std::path::PathBuf) -> PyResult<Self> {
        let a = urdf::load_urdf(&path).map_err(to_py)?;
        Ok(Arm {
            inner: std::sync::RwLock::new(a),
        })
    }

    /// Reads URDF text (`name` labels messages).
    #[staticmethod]
    #[pyo3(signature = (text, name = "<urdf>"))]
    fn from_urdf_text(text: &str, name: &str) -> PyResult<Self> {
        let a = urdf::parse_urdf(text, name).map_err(|e| ScenarioError::new_err(e.to_string()))?;
        Ok(Arm {
            inner: std::sync::RwLock::new(a),
        })
    }

    /// The number of moving joints.
    #[getter]
    fn n(&self) -> usize {
        self.with(|a| a.arm.n())
    }

    /// The robot's name.
    #[getter]
    fn name(&self) -> String {
        self.with(|a| a.name.clone())
    }

    /// The moving joints' names in order.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.with(|a| a.joints.iter().map(|j| j.name.clone()).collect())
    }

    /// Each joint's kind, "revolute" or "prismatic".
    #[getter]
    fn joint_kinds(&self) -> Vec<&'static str> {
        self.with(|a| {
            a.joints
                .iter()
                .map(|j| match j.kind {
                    JointKind::Revolute => "revolute",
                    JointKind::Prismatic => "prismatic",
                })
                .collect()
        })
    }

    /// τ = M(q) q̈ + C(q, q̇) q̇ + G(q) (no friction).
    fn rnea<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArray1<'_, f64>,
        v: PyReadonlyArray1<'_, f64>,
        a: PyReadonlyArray1<'_, f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (arm, n) = self.with(|x| (x.arm, x.arm.n()));
        let (q, v, a) = (
            joint_vector("q", &q, n)?,
            joint_vector("v", &v, n)?,
            joint_vector("a", &a, n)?,
        );
        Ok(PyArray1::from_slice(py, &arm.rnea(&q, &v, &a)[..n]))
    }

    /// q̈ = M(q)⁻¹ (τ − C(q, q̇) q̇ − G(q)) (no friction).
    fn aba<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArray1<'_, f64>,
        v: PyReadonlyArray1<'_, f64>,
        tau: PyReadonlyArray1<'_, f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (arm, n) = self.with(|x| (x.arm, x.arm.n()));
        let (q, v, t) = (
            joint_vector("q", &q, n)?,
            joint_vector("v", &v, n)?,
            joint_vector("tau", &tau, n)?,
        );
        Ok(PyArray1::from_slice(py, &arm.aba(&q, &v, &t)[..n]))
    }

    /// M(q), n × n.
    fn crba<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArray1<'_, f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (arm, n) = self.with(|x| (x.arm, x.arm.n()));
        let q = joint_vector("q", &q, n)?;
        let m = arm.crba(&q);
        let rows: Vec<Vec<f64>> = (0..n).map(|i| m[i][..n].to_vec()).collect();
        PyArray2::from_vec2(py, &rows)
            .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))
    }

    /// G(q).
    fn gravity<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArray1<'_, f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (arm, n) = self.with(|x| (x.arm, x.arm.n()));
        let q = joint_vector("q", &q, n)?;
        Ok(PyArray1::from_slice(py, &arm.gravity_torques(&q)[..n]))
    }

    /// Friction torques F(q̇) = b q̇ + F_c tanh(q̇/ε) from the URDF's `dynamics`.
    #[pyo3(signature = (v, eps = 1e-3))]
    fn friction<'py>(
        &self,
        py: Python<'py>,
        v: PyReadonlyArray1<'_, f64>,
        eps: f64,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        if !(eps.is_finite() && eps > 0.0) {
            return Err(ScenarioError::new_err(format!(
                "eps: {eps}; allowed: > 0 (finite)"
            )));
        }
        let (arm, n) = self.with(|x| (x.arm, x.arm.n()));
        let v = joint_vector("v", &v, n)?;
        Ok(PyArray1::from_slice(
            py,
            &arm.friction_torques(&v, eps)[..n],
        ))
    }

    /// Sets the payload at the tool: mass (kg), centre of mass (m) and inertia about it
    /// (kg·m², 3 × 3 nested lists or array) in the last moving body's frame.
    #[pyo3(signature = (mass, com = [0.0; 3], inertia = [[0.0; 3]; 3]))]
    fn set_payload(&self, mass: f64, com: [f64; 3], inertia: [[f64; 3]; 3]) -> PyResult<()> {
        if !(mass.is_finite() && mass >= 0.0) {
            return Err(ScenarioError::new_err(format!(
                "payload.mass: {mass}; allowed: >= 0 kg (finite)"
            )));
        }
        if let Some(c) = com.iter().find(|c| !c.is_finite()) {
            return Err(ScenarioError::new_err(format!(
                "payload.com: {c}; allowed: finite numbers (m)"
            )));
        }
        for (r, row) in inertia.iter().enumerate() {
            for (c, &x) in row.iter().enumerate() {
                if !x.is_finite() || (inertia[r][c] - inertia[c][r]).abs() > 1e-12 * (1.0 + x.abs())
                {
                    return Err(ScenarioError::new_err(format!(
                        "payload.inertia[{r}][{c}]: {x}; allowed: a finite symmetric matrix"
                    )));
                }
            }
        }
        let mut g = self.inner.write().unwrap_or_else(|e| e.into_inner());
        g.arm.set_payload(RigidInertia {
            m: mass,
            c: com,
            ic: inertia,
        });
        Ok(())
    }

    /// Sets joint `i`'s friction: viscous b (N·m·s/rad) and Coulomb F_c (N·m).
    fn set_friction(&self, i: usize, viscous: f64, coulomb: f64) -> PyResult<()> {
        let mut g = self.inner.write().unwrap_or_else(|e| e.into_inner());
        let n = g.arm.n();
        if i >= n {
            return Err(ScenarioError::new_err(format!("i: {i}; allowed: 0..{n}")));
        }
        for (name, v) in [("viscous", viscous), ("coulomb", coulomb)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(ScenarioError::new_err(format!(
                    "{name}: {v}; allowed: >= 0 (finite)"
                )));
            }
        }
        g.arm
            .set_friction(i, rsmc_core::arm::Friction { viscous, coulomb });
        Ok(())
    }

    /// Advances (q, q̇) by `substeps` RK4 steps of `h` under the held torque τ (friction of
    /// the URDF included, its Coulomb term smoothed over 1e-3 rad/s): rsmc's own plant, for
    /// a loop written in Python.
    #[pyo3(signature = (q, v, tau, h, substeps = 1))]
    fn step<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArray1<'_, f64>,
        v: PyReadonlyArray1<'_, f64>,
        tau: PyReadonlyArray1<'_, f64>,
        h: f64,
        substeps: usize,
    ) -> PyResult<Pair<'py>> {
        if !(h.is_finite() && h > 0.0) {
            return Err(ScenarioError::new_err(format!(
                "h: {h}; allowed: > 0 s (finite)"
            )));
        }
        if !(1..=1_000_000).contains(&substeps) {
            return Err(ScenarioError::new_err(format!(
                "substeps: {substeps}; allowed: 1..=1000000"
            )));
        }
        let (arm, n) = self.with(|x| (x.arm, x.arm.n()));
        let (mut q, mut v, t) = (
            joint_vector("q", &q, n)?,
            joint_vector("v", &v, n)?,
            joint_vector("tau", &tau, n)?,
        );
        for _ in 0..substeps {
            arm.rk4_step(&mut q, &mut v, &t, h, simarm::FRICTION_EPS);
        }
        Ok((
            PyArray1::from_slice(py, &q[..n]),
            PyArray1::from_slice(py, &v[..n]),
        ))
    }

    /// The joints' effort limits (N·m or N; inf where the URDF gives none).
    #[getter]
    fn effort<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let e: Vec<f64> = self.with(|a| a.joints.iter().map(|j| j.effort).collect());
        PyArray1::from_vec(py, e)
    }

    fn __repr__(&self) -> String {
        self.with(|a| {
            format!(
                "Arm(name={:?}, n={}, joints={:?}, tool={:?})",
                a.name,
                a.arm.n(),
                a.joints.iter().map(|j| j.name.as_str()).collect::<Vec<_>>(),
                a.tool
            )
        })
    }
}

/// A controller for an arm, stepped from Python at its control period: one law per joint
/// (`rsmc`, `smc`, `pid`) or computed torque. `tick` takes the measured q (and q̇, which
/// only the SMC, the PID's derivative and computed torque read) and the references, and
/// returns τ — so any simulator (MuJoCo, a robot) can be closed around it.
#[pyclass(module = "rsmc._rsmc")]
pub struct ArmController {
    law: ArmLaw,
    initial: ArmLaw,
    n: usize,
}

fn q0_of(
    arm: &Arm,
    q0: &PyReadonlyArray1<'_, f64>,
) -> PyResult<(rsmc_core::arm::Arm<f64>, Vec<f64>)> {
    let (a, n) = arm.with(|x| (x.arm, x.arm.n()));
    let q = joint_vector("q0", q0, n)?;
    Ok((a, q[..n].to_vec()))
}

fn period(dt: f64) -> PyResult<()> {
    if dt.is_finite() && dt > 0.0 && dt <= 1.0 {
        Ok(())
    } else {
        Err(ScenarioError::new_err(format!(
            "dt: {dt}; allowed: in (0, 1] s"
        )))
    }
}

impl ArmController {
    fn new(law: ArmLaw, n: usize) -> Self {
        ArmController {
            initial: law.clone(),
            law,
            n,
        }
    }
}

#[pymethods]
impl ArmController {
    /// RSMC-NQ on every joint, `preset` "paper" or "robust", ĝ(0) = 1/M_ii(q0) of `arm`.
    #[staticmethod]
    #[pyo3(signature = (arm, q0, dt, preset = "paper"))]
    fn rsmc(arm: &Arm, q0: PyReadonlyArray1<'_, f64>, dt: f64, preset: &str) -> PyResult<Self> {
        period(dt)?;
        let p = match preset {
            "paper" => RsmcPreset::Paper,
            "robust" => RsmcPreset::Robust,
            other => {
                return Err(ScenarioError::new_err(format!(
                    "preset: {other:?}; allowed: \"paper\" or \"robust\""
                )))
            }
        };
        let (a, q) = q0_of(arm, &q0)?;
        Ok(Self::new(ArmLaw::rsmc(&a, &q, p, dt), a.n()))
    }

    /// The classic SMC on every joint (Ĵ = M_ii(q0)).
    #[staticmethod]
    fn smc(arm: &Arm, q0: PyReadonlyArray1<'_, f64>, dt: f64) -> PyResult<Self> {
        period(dt)?;
        let (a, q) = q0_of(arm, &q0)?;
        Ok(Self::new(ArmLaw::smc(&a, &q, dt), a.n()))
    }

    /// A PID on every joint (gains scaled to M_ii(q0)).
    #[staticmethod]
    fn pid(arm: &Arm, q0: PyReadonlyArray1<'_, f64>, dt: f64) -> PyResult<Self> {
        period(dt)?;
        let (a, q) = q0_of(arm, &q0)?;
        Ok(Self::new(ArmLaw::pid(&a, &q, dt), a.n()))
    }

    /// Computed torque with `arm` as the model: ë + 2ζω ė + ω² e = 0.
    #[staticmethod]
    #[pyo3(signature = (arm, omega = 20.0, zeta = 1.0))]
    fn computed_torque(arm: &Arm, omega: f64, zeta: f64) -> PyResult<Self> {
        for (name, v) in [("omega", omega), ("zeta", zeta)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(ScenarioError::new_err(format!(
                    "{name}: {v}; allowed: > 0 (finite)"
                )));
            }
        }
        let a = arm.with(|x| x.arm);
        Ok(Self::new(
            ArmLaw::ComputedTorque {
                model: Box::new(a),
                omega,
                zeta,
            },
            a.n(),
        ))
    }

    /// τ at this sample (n values).
    fn tick<'py>(
        &mut self,
        py: Python<'py>,
        q: PyReadonlyArray1<'_, f64>,
        v: PyReadonlyArray1<'_, f64>,
        r: PyReadonlyArray1<'_, f64>,
        r_dot: PyReadonlyArray1<'_, f64>,
        r_ddot: PyReadonlyArray1<'_, f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let n = self.n;
        let (q, v) = (joint_vector("q", &q, n)?, joint_vector("v", &v, n)?);
        let (r, rd, rdd) = (
            joint_vector("r", &r, n)?,
            joint_vector("r_dot", &r_dot, n)?,
            joint_vector("r_ddot", &r_ddot, n)?,
        );
        let refs: Vec<RefSample<f64>> = (0..n)
            .map(|i| RefSample {
                r: r[i],
                r_dot: rd[i],
                r_ddot: rdd[i],
            })
            .collect();
        let mut g = vec![f64::NAN; n];
        let u = simarm::control(&mut self.law, &q[..n], &v[..n], &refs, &mut g);
        Ok(PyArray1::from_vec(py, u))
    }

    /// Back to the state it was made with.
    fn reset(&mut self) {
        self.law = self.initial.clone();
    }

    /// The number of joints.
    #[getter]
    fn n(&self) -> usize {
        self.n
    }
}

/// The most control samples `run_arm` returns (4 × n float64 arrays of this length: ~2 GB for
/// six joints).
const MAX_SAMPLES: f64 = 1e7;

/// Runs an arm scenario file (docs/arms.md §8) with `overrides` set by path first; returns
/// its samples and metrics as a dict of numpy arrays: `t`, `q`, `q_d`, `u`, `g_hat` (samples ×
/// joints), `joints` (names), `metrics` (per joint: iae, max_e, max_e_tail, rms_e, max_u,
/// tv_u), `status`. The GIL is released while it runs; Ctrl-C stops it.
#[pyfunction]
#[pyo3(signature = (path, overrides = None))]
pub fn run_arm<'py>(
    py: Python<'py>,
    path: std::path::PathBuf,
    overrides: Option<std::collections::BTreeMap<String, Bound<'py, PyAny>>>,
) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
    use pyo3::types::{PyDict, PyList};
    let mut sc = rsmc_sim::scenario::arm::ArmScenario::from_file(&path).map_err(to_py)?;
    for (p, v) in overrides.unwrap_or_default() {
        let value = if let Ok(b) = v.extract::<bool>() {
            toml::Value::Boolean(b)
        } else if let Ok(x) = v.extract::<f64>() {
            toml::Value::Float(x)
        } else if let Ok(s) = v.extract::<String>() {
            toml::Value::String(s)
        } else if let Ok(xs) = v.extract::<Vec<f64>>() {
            toml::Value::Array(xs.into_iter().map(toml::Value::Float).collect())
        } else {
            return Err(ScenarioError::new_err(format!(
                "{p}: {v}; allowed: a number, a list of numbers or text"
            )));
        };
        sc.set(&p, &value)
            .map_err(|e| ScenarioError::new_err(e.to_string()))?;
    }
    sc.check()
        .map_err(|e| ScenarioError::new_err(e.to_string()))?;
    // every sample comes back as arrays: bound them (`rsmc run` streams any length to disk)
    let samples = sc.duration / sc.dt;
    if samples > MAX_SAMPLES {
        return Err(ScenarioError::new_err(format!(
            "duration: {}; allowed: at most {MAX_SAMPLES:e} control samples (duration / \
             simulation.dt = {samples:e}) in run_arm, which returns every one; `rsmc run` \
             streams a run of any length to disk",
            sc.duration
        )));
    }
    let names: Vec<String> = sc.urdf.joints.iter().map(|j| j.name.clone()).collect();
    let run = crate::interruptible(py, move |cancel| rsmc_sim::run::run_arm(&sc, cancel))?
        .map_err(to_py)?;
    let d = PyDict::new(py);
    let mat = |rows: &Vec<Vec<f64>>| PyArray2::from_vec2(py, rows);
    d.set_item("t", PyArray1::from_slice(py, &run.t))?;
    for (k, rows) in [
        ("q", &run.q),
        ("q_d", &run.q_d),
        ("u", &run.u),
        ("g_hat", &run.g_hat),
    ] {
        d.set_item(
            k,
            mat(rows).map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?,
        )?;
    }
    d.set_item("joints", names)?;
    let ms = PyList::empty(py);
    for m in &run.metrics {
        let md = PyDict::new(py);
        md.set_item("iae", m.iae)?;
        md.set_item("max_e", m.max_e)?;
        md.set_item("max_e_tail", m.max_e_tail)?;
        md.set_item("rms_e", m.rms_e)?;
        md.set_item("max_u", m.max_u)?;
        md.set_item("tv_u", m.tv_u)?;
        ms.append(md)?;
    }
    d.set_item("metrics", ms)?;
    let status = if run.interrupted {
        "interrupted"
    } else if run.diverged {
        "diverged"
    } else {
        "completed"
    };
    d.set_item("status", status)?;
    Ok(d)
}
