//! Closed loops on serial arms (docs/arms.md §3): the arm of rsmc-core (ABA plus joint
//! friction, RK4 with the torque held over a control period) under
//! * **per-joint** controllers — RSMC-NQ (one observer per joint: coupling, gravity and
//!   friction are part of each joint's unknown f, ĝ estimates the joint's inverse inertia),
//!   the classic SMC or the PID of rsmc-core, each a [`Sampled`] law ticking at the control
//!   rate like the firmware's;
//! * **computed torque** with a model of the arm (exact, or with the payload and inertias
//!   mis-stated): τ = M̂(q)(q̈_d + K_d ė + K_p e) + n̂(q, q̇) + F̂(q̇), e = q_d − q, the
//!   textbook upper bound a model-free controller is measured against.
//!
//! Everything here takes plain values; the URDF is read by `scenario::urdf`.

use rsmc_core::arm::spatial::RigidInertia;
use rsmc_core::arm::{Arm, JointVector, MAX_JOINTS};
use rsmc_core::controller::{ControlOutput, Measurement};
use rsmc_core::{ClassicSmc, Pid, RefSample, Reference, RsmcNq, Sampled};

use crate::error::Error;
use crate::sim::cancel::Cancel;

/// ε of the Coulomb friction's tanh (rad/s) in the plant and in computed torque's model.
pub const FRICTION_EPS: f64 = 1e-3;

/// Joint i's reference: q_d,i(t) = `offset` + `shape`(t).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointReference {
    /// The value added to the shape (rad or m): the start of a point-to-point move.
    pub offset: f64,
    /// Step, sine or quintic (rsmc-core's [`Reference`]).
    pub shape: Reference<f64>,
}

impl JointReference {
    /// A quintic point-to-point move from `q0` to `q1` over [t0, t0 + duration].
    pub fn quintic(q0: f64, q1: f64, t0: f64, duration: f64) -> Self {
        JointReference {
            offset: q0,
            shape: Reference::QuinticStep {
                amplitude: q1 - q0,
                t0,
                duration,
            },
        }
    }

    /// The reference and its derivatives at t.
    #[inline]
    pub fn sample(&self, t: f64) -> RefSample<f64> {
        let mut s = self.shape.sample(t);
        s.r += self.offset;
        s
    }
}

/// One joint's own controller.
#[derive(Clone, Debug)]
pub enum JointLaw {
    /// RSMC-NQ-ARBFNN-O (needs only q).
    Rsmc(Box<Sampled<f64, RsmcNq<f64, 7>>>),
    /// The classic SMC (needs q̇).
    Smc(Sampled<f64, ClassicSmc<f64>>),
    /// PID.
    Pid(Sampled<f64, Pid<f64>>),
}

impl JointLaw {
    fn tick(&mut self, m: &Measurement<f64>, r: &RefSample<f64>) -> ControlOutput<f64> {
        match self {
            JointLaw::Rsmc(c) => c.tick(m, r),
            JointLaw::Smc(c) => c.tick(m, r),
            JointLaw::Pid(c) => c.tick(m, r),
        }
    }
    fn reset(&mut self) {
        match self {
            JointLaw::Rsmc(c) => c.reset(),
            JointLaw::Smc(c) => c.reset(),
            JointLaw::Pid(c) => c.reset(),
        }
    }
}

/// Which RSMC-NQ gains each joint gets.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RsmcPreset {
    /// The paper's (λ = 28, η = 0.1, μ = 5, …, hard floor g_min = 0.05 ĝ(0)/2).
    Paper,
    /// The robust preset (docs/studies.md), its ĝ bounds [1, 4] for ĝ(0) = 2 scaled to the
    /// joint: [ĝ(0)/2, 2 ĝ(0)].
    Robust,
}

/// The arm's controller.
#[derive(Clone, Debug)]
pub enum ArmLaw {
    /// One law per joint, each seeing only its own joint.
    PerJoint(Vec<JointLaw>),
    /// Computed torque with `model` (the controller's idea of the arm) and per-joint gains
    /// K_p = ω², K_d = 2ζω.
    ComputedTorque {
        /// The model the controller uses.
        model: Box<Arm<f64>>,
        /// ω (rad/s) of the error dynamics ë + K_d ė + K_p e = 0.
        omega: f64,
        /// ζ.
        zeta: f64,
    },
}

impl ArmLaw {
    /// RSMC-NQ on every joint: ĝ(0) = 1/M_ii(q0) of `nominal` (the only model knowledge a
    /// per-joint observer is given), x̂(0) = (q0_i, 0), the preset's gains.
    pub fn rsmc(nominal: &Arm<f64>, q0: &[f64], preset: RsmcPreset, dt: f64) -> ArmLaw {
        let q = vector(q0);
        let m = nominal.crba(&q);
        let laws = (0..nominal.n())
            .map(|i| {
                let (j, q) = (m[i][i], q0[i]);
                let c = match preset {
                    RsmcPreset::Paper => RsmcNq::<f64, 7>::paper_joint(j, q),
                    RsmcPreset::Robust => RsmcNq::<f64, 7>::robust_joint(j, q),
                };
                JointLaw::Rsmc(Box::new(Sampled::new(c, dt)))
            })
            .collect();
        ArmLaw::PerJoint(laws)
    }

    /// The classic SMC on every joint with Ĵ = M_ii(q0) of `nominal` and no f_nom (the
    /// single-link model does not describe a joint of an arm), λ = 28, k = 2.6 × Ĵ-scaled.
    pub fn smc(nominal: &Arm<f64>, q0: &[f64], dt: f64) -> ArmLaw {
        let m = nominal.crba(&vector(q0));
        let laws = (0..nominal.n())
            .map(|i| {
                let mut c = ClassicSmc::<f64>::baseline();
                c.model.j = m[i][i];
                c.model.m = 0.0;
                // the reaching rate must exceed |f| (gravity and coupling over M_ii): a rate
                // in rad/s² that does not depend on the joint's inertia
                c.reaching = rsmc_core::ReachingLaw::Constant { eta: 50.0 };
                JointLaw::Smc(Sampled::new(c, dt))
            })
            .collect();
        ArmLaw::PerJoint(laws)
    }

    /// A PID on every joint, gains scaled to M_ii(q0): closed-loop poles near ω = 20 rad/s.
    pub fn pid(nominal: &Arm<f64>, q0: &[f64], dt: f64) -> ArmLaw {
        let m = nominal.crba(&vector(q0));
        let laws = (0..nominal.n())
            .map(|i| {
                let j = m[i][i];
                let w = 20.0;
                let mut c = Pid::<f64>::baseline();
                c.kp = 3.0 * w * w * j;
                c.ki = w * w * w * j;
                c.kd = 3.0 * w * j;
                JointLaw::Pid(Sampled::new(c, dt))
            })
            .collect();
        ArmLaw::PerJoint(laws)
    }
}

/// A closed loop on an arm, as plain values.
#[derive(Clone, Debug)]
pub struct ArmLoop {
    /// The arm as simulated (its payload may change at [`Self::payload_change`]).
    pub plant: Arm<f64>,
    /// q(0); q̇(0) = 0.
    pub q0: Vec<f64>,
    /// The references, one per joint.
    pub references: Vec<JointReference>,
    /// The controller.
    pub law: ArmLaw,
    /// Control period (s).
    pub dt: f64,
    /// Plant RK4 steps per control period.
    pub substeps: usize,
    /// Simulated time (s).
    pub duration: f64,
    /// |τ_i| ≤ effort_i (the URDF's limits; ∞ for none).
    pub effort: Vec<f64>,
    /// A payload set at a time: (t, payload in the last body's frame).
    pub payload_change: Option<(f64, RigidInertia<f64>)>,
    /// A torque disturbance step: (t, d per joint, N·m), added to τ at the plant.
    pub disturbance: Option<(f64, Vec<f64>)>,
}

/// Per-joint indices of a run.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JointMetrics {
    /// ∫|e| dt (rad·s).
    pub iae: f64,
    /// max |e| (rad).
    pub max_e: f64,
    /// max |e| over the last `tail` seconds (rad).
    pub max_e_tail: f64,
    /// RMS e (rad).
    pub rms_e: f64,
    /// max |τ| (N·m).
    pub max_u: f64,
    /// Σ|Δτ| / duration (N·m/s): the chattering.
    pub tv_u: f64,
}

/// The metrics of an arm run over all joints, by name: Σ IAE, max |e|, max |e| over the tail,
/// RMS e over all joints, max |τ|, Σ TV(τ)/s. Then each joint's, `joints[i].NAME`, NAME one of
/// [`JOINT_METRICS`].
pub const COMBINED_METRICS: [&str; 6] = [
    "iae_sum",
    "max_e",
    "max_e_tail",
    "rms_e",
    "max_u",
    "tv_u_sum",
];

/// The metrics of one joint (as in [`JointMetrics`]).
pub const JOINT_METRICS: [&str; 6] = ["iae", "max_e", "max_e_tail", "rms_e", "max_u", "tv_u"];

impl JointMetrics {
    /// Metric `name` of [`JOINT_METRICS`].
    pub fn get(&self, name: &str) -> Option<f64> {
        Some(match name {
            "iae" => self.iae,
            "max_e" => self.max_e,
            "max_e_tail" => self.max_e_tail,
            "rms_e" => self.rms_e,
            "max_u" => self.max_u,
            "tv_u" => self.tv_u,
            _ => return None,
        })
    }
}

impl ArmRun {
    /// Every metric name of an `n`-joint run: [`COMBINED_METRICS`], then each joint's.
    pub fn metric_names(n: usize) -> Vec<String> {
        let mut v: Vec<String> = COMBINED_METRICS.iter().map(|s| s.to_string()).collect();
        for i in 0..n {
            v.extend(JOINT_METRICS.iter().map(|m| format!("joints[{i}].{m}")));
        }
        v
    }

    /// Metric `name` (one of [`ArmRun::metric_names`]); `None` for an unknown name.
    pub fn metric(&self, name: &str) -> Option<f64> {
        let m = &self.metrics;
        let sum = |f: fn(&JointMetrics) -> f64| m.iter().map(f).sum::<f64>();
        let max = |f: fn(&JointMetrics) -> f64| m.iter().map(f).fold(0.0, f64::max);
        match name {
            "iae_sum" => Some(sum(|j| j.iae)),
            "max_e" => Some(max(|j| j.max_e)),
            "max_e_tail" => Some(max(|j| j.max_e_tail)),
            "rms_e" => Some((sum(|j| j.rms_e * j.rms_e) / m.len().max(1) as f64).sqrt()),
            "max_u" => Some(max(|j| j.max_u)),
            "tv_u_sum" => Some(sum(|j| j.tv_u)),
            _ => {
                let rest = name.strip_prefix("joints[")?;
                let (i, tail) = rest.split_once("].")?;
                m.get(i.parse::<usize>().ok()?)?.get(tail)
            }
        }
    }
}

/// One control sample of an arm run: t, and per joint q, q_d, τ and ĝ (entries past `n` are
/// zero).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArmSample {
    /// Time (s).
    pub t: f64,
    /// Joints.
    pub n: usize,
    /// q.
    pub q: JointVector<f64>,
    /// q_d.
    pub q_d: JointVector<f64>,
    /// τ applied (held until the next sample).
    pub u: JointVector<f64>,
    /// ĝ (NaN for laws without one).
    pub g_hat: JointVector<f64>,
}

impl ArmRun {
    /// Appends a sample's signals (its first n entries).
    pub fn push(&mut self, s: &ArmSample) {
        self.t.push(s.t);
        self.q.push(s.q[..s.n].to_vec());
        self.q_d.push(s.q_d[..s.n].to_vec());
        self.u.push(s.u[..s.n].to_vec());
        self.g_hat.push(s.g_hat[..s.n].to_vec());
    }
}

/// The recorded run of an [`ArmLoop`] (every control sample).
#[derive(Clone, Debug, Default)]
pub struct ArmRun {
    /// Sample times (s).
    pub t: Vec<f64>,
    /// q per sample (n values each).
    pub q: Vec<Vec<f64>>,
    /// q_d per sample.
    pub q_d: Vec<Vec<f64>>,
    /// τ applied per sample (held until the next).
    pub u: Vec<Vec<f64>>,
    /// ĝ per sample per joint (NaN for laws without one).
    pub g_hat: Vec<Vec<f64>>,
    /// Per-joint indices.
    pub metrics: Vec<JointMetrics>,
    /// The run diverged (a non-finite state) and stopped at the last sample.
    pub diverged: bool,
    /// The run was cancelled and stopped at the last sample (what it did is kept).
    pub interrupted: bool,
}

fn vector(x: &[f64]) -> JointVector<f64> {
    let mut v = [0.0; MAX_JOINTS];
    for (o, &a) in v.iter_mut().zip(x) {
        *o = a;
    }
    v
}

/// The controller's torques at one sample from the measured q (and q̇, for the laws that
/// use it) and the references at `t`: what a simulator stepping the arm itself calls.
pub fn control(
    law: &mut ArmLaw,
    q: &[f64],
    qd: &[f64],
    refs: &[RefSample<f64>],
    g_hat: &mut [f64],
) -> Vec<f64> {
    match law {
        ArmLaw::PerJoint(laws) => laws
            .iter_mut()
            .enumerate()
            .map(|(i, l)| {
                let out = l.tick(
                    &Measurement {
                        y: q[i],
                        q_dot: qd[i],
                    },
                    &refs[i],
                );
                if let Some(g) = g_hat.get_mut(i) {
                    *g = out.g_hat;
                }
                out.u
            })
            .collect(),
        ArmLaw::ComputedTorque { model, omega, zeta } => {
            let n = model.n();
            let (kp, kd) = (*omega * *omega, 2.0 * *zeta * *omega);
            let mut a = [0.0; MAX_JOINTS];
            for i in 0..n {
                a[i] = refs[i].r_ddot + kd * (refs[i].r_dot - qd[i]) + kp * (refs[i].r - q[i]);
            }
            let v = vector(qd);
            let tau = model.rnea(&vector(q), &v, &a);
            let fr = model.friction_torques(&v, FRICTION_EPS);
            g_hat.iter_mut().for_each(|g| *g = f64::NAN);
            (0..n).map(|i| tau[i] + fr[i]).collect()
        }
    }
}

impl ArmLoop {
    /// Runs the loop, recording every control sample; `tail` (s) for the tail metric.
    pub fn run(&self, tail: f64, cancel: &Cancel) -> Result<ArmRun, Error> {
        self.run_with(tail, cancel, true)
    }

    /// Runs the loop; with `record` false only the metrics are kept (what a study reads), the
    /// same numbers as a recorded run's.
    pub fn run_with(&self, tail: f64, cancel: &Cancel, record: bool) -> Result<ArmRun, Error> {
        let mut kept = ArmRun::default();
        let mut run = self.run_each(tail, cancel, &mut |s: &ArmSample| {
            if record {
                kept.push(s);
            }
            true
        })?;
        (run.t, run.q, run.q_d, run.u, run.g_hat) = (kept.t, kept.q, kept.q_d, kept.u, kept.g_hat);
        Ok(run)
    }

    /// Runs the loop, handing every control sample to `each` as it is made (a file writer, a
    /// figure's envelope: memory that does not grow with the run) and keeping none; `each`
    /// returning false stops the run there (marked interrupted). The metrics are those of
    /// [`ArmLoop::run`].
    pub fn run_each(
        &self,
        tail: f64,
        cancel: &Cancel,
        each: &mut dyn FnMut(&ArmSample) -> bool,
    ) -> Result<ArmRun, Error> {
        let n = self.plant.n();
        let check = |what: &str, len: usize| {
            if len == n {
                Ok(())
            } else {
                Err(Error::Numerical(format!(
                    "arm loop: {what} has {len} entries for {n} joints"
                )))
            }
        };
        check("q0", self.q0.len())?;
        check("references", self.references.len())?;
        check("effort", self.effort.len())?;
        if let ArmLaw::PerJoint(l) = &self.law {
            check("the per-joint laws", l.len())?;
        }
        let mut law = self.law.clone();
        if let ArmLaw::PerJoint(l) = &mut law {
            l.iter_mut().for_each(JointLaw::reset);
        }
        let mut plant = self.plant;
        let (mut q, mut qd) = (vector(&self.q0), [0.0; MAX_JOINTS]);
        let steps = (self.duration / self.dt).round() as usize;
        let h = self.dt / self.substeps.max(1) as f64;
        let mut run = ArmRun::default();
        let mut metrics = vec![JointMetrics::default(); n];
        let mut last_u: Option<Vec<f64>> = None;
        let mut sq = vec![0.0; n];
        let mut g_hat = vec![f64::NAN; n];
        let mut samples = 0usize;
        for k in 0..steps {
            if k % 64 == 0 && cancel.is_cancelled() {
                run.interrupted = true;
                break;
            }
            let t = k as f64 * self.dt;
            if let Some((tp, p)) = self.payload_change {
                if t >= tp && (t - self.dt) < tp {
                    plant.set_payload(p);
                }
            }
            let refs: Vec<RefSample<f64>> = self.references.iter().map(|r| r.sample(t)).collect();
            let mut u = control(&mut law, &q[..n], &qd[..n], &refs, &mut g_hat);
            for (ui, lim) in u.iter_mut().zip(&self.effort) {
                *ui = ui.clamp(-lim, *lim);
            }
            for i in 0..n {
                let e = refs[i].r - q[i];
                let m = &mut metrics[i];
                m.iae += e.abs() * self.dt;
                m.max_e = m.max_e.max(e.abs());
                if t >= self.duration - tail {
                    m.max_e_tail = m.max_e_tail.max(e.abs());
                }
                sq[i] += e * e;
                m.max_u = m.max_u.max(u[i].abs());
                if let Some(l) = &last_u {
                    m.tv_u += (u[i] - l[i]).abs();
                }
            }
            samples += 1;
            let sample = ArmSample {
                t,
                n,
                q,
                q_d: vector(&refs.iter().map(|r| r.r).collect::<Vec<_>>()),
                u: vector(&u),
                g_hat: vector(&g_hat),
            };
            if !each(&sample) {
                run.interrupted = true;
                break;
            }
            let mut tau = vector(&u);
            if let Some((td, d)) = &self.disturbance {
                if t >= *td {
                    for i in 0..n.min(d.len()) {
                        tau[i] += d[i];
                    }
                }
            }
            for _ in 0..self.substeps.max(1) {
                plant.rk4_step(&mut q, &mut qd, &tau, h, FRICTION_EPS);
            }
            last_u = Some(u);
            if q[..n]
                .iter()
                .chain(&qd[..n])
                .any(|x| !x.is_finite() || x.abs() > 1e6)
            {
                run.diverged = true;
                break;
            }
        }
        let samples = samples.max(1) as f64;
        for i in 0..n {
            metrics[i].rms_e = (sq[i] / samples).sqrt();
            metrics[i].tv_u /= self.duration;
        }
        run.metrics = metrics;
        Ok(run)
    }
}
