//! `rsmc.Arm`: a serial arm read from URDF, its dynamics (RNEA, ABA, CRBA, gravity) on numpy
//! arrays — what the cross-checks against Pinocchio and MuJoCo call, and what a user closes
//! another simulator around.

use numpy::{PyArray1, PyArray2, PyReadonlyArray1};
use pyo3::prelude::*;
use rsmc_core::arm::spatial::RigidInertia;
use rsmc_core::arm::{JointKind, JointVector, MAX_JOINTS};
use rsmc_sim::scenario::urdf::{self, UrdfArm};

use crate::{to_py, ScenarioError};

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
        for r in 0..3 {
            for c in 0..3 {
                let x = inertia[r][c];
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
