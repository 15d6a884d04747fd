//! The two baselines in lanes (docs/model.md §3): the model-based classic SMC
//! (`rsmc_core::ClassicSmc`, any switching function and reaching law) and the PID with its
//! derivative filter and back-calculation anti-windup (`rsmc_core::Pid`).
//!
//! * In the continuous mode the same step as `closed_loop_rk4_step`: the law at the sample,
//!   u held over the four RK4 stages, the PID's state integrated with the plant, its
//!   measurement following the plant inside the step (a transparent sensor) and x1d at each
//!   stage's time.
//! * In sampled-data mode the firmware's loop as `simulate_into` runs it: the law at the
//!   sample (`Controller::step`), the PID's state over dt by forward Euler or by RK4 against
//!   the sample held, then the plant alone in its RK4 substeps with u held
//!   ([`Lanes::plant_substeps`]).
//!
//! Operation for operation the core's arithmetic, but for sin and the power law's |s|^p from
//! [`super::vmath`], the plant's f(q) = f_coef·sin q and u·(1/J) of [`Lanes`] (rounding
//! only), and every per-lane choice by selects so that each loop over lanes is one vector
//! body.

use rsmc_core::{ReachingLaw, Switching};

use super::lanes::{ControllerLanes, LaneIo, Lanes};
use super::{finish, rk4_comb, run_on, sign, splat, vmath, Isa, LaneKernel, Sampled};
use crate::scenario::kinds::SwitchKind;
use crate::scenario::spec::{ControllerSpec, Scenario};
use crate::sim::cancel::Cancel;
use crate::sim::engine::RunOutput;

/// The baselines run in f64 lanes.
type V<const L: usize> = super::V<f64, L>;

/// What a baseline's batch shares: the controller's law and the mode (chosen outside the lane
/// loops).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct BaselineShape {
    pub law: BaselineLaw,
    /// Sampled-data mode, else the continuous one.
    pub sampled: Option<Sampled>,
}

/// A baseline's law.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum BaselineLaw {
    /// The classic SMC; `exponential`: the −μ s term (exponential or power law); `power`:
    /// −η |s|^p σ(s), else −η σ(s).
    Smc {
        switching: SwitchKind,
        exponential: bool,
        power: bool,
    },
    /// The PID.
    Pid,
}

/// The law of a baseline's controller (`Err` for the RSMC).
pub(super) fn law_of(sc: &ControllerSpec) -> Result<BaselineLaw, String> {
    match sc {
        ControllerSpec::Smc(c) => Ok(BaselineLaw::Smc {
            switching: crate::scenario::spec::switching_kind(&c.switching),
            exponential: matches!(
                c.reaching,
                ReachingLaw::Exponential { .. } | ReachingLaw::Power { .. }
            ),
            power: matches!(c.reaching, ReachingLaw::Power { .. }),
        }),
        ControllerSpec::Pid(_) => Ok(BaselineLaw::Pid),
        ControllerSpec::RsmcNq(_) => Err("not a baseline".into()),
    }
}

/// σ(s) of every lane, the batch's choice made once (a `match` inside a lane loop keeps it
/// scalar).
#[inline(always)]
fn switch<const L: usize>(kind: SwitchKind, s: &V<L>, width: &V<L>) -> V<L> {
    let mut out = splat(0.0);
    match kind {
        SwitchKind::Sign => {
            for l in 0..L {
                out[l] = sign(s[l]);
            }
        }
        SwitchKind::Tanh => {
            for l in 0..L {
                out[l] = vmath::tanh(s[l] / width[l]);
            }
        }
        SwitchKind::Saturation => {
            for l in 0..L {
                // max/min, not clamp: the core's NaN behaviour
                #[allow(clippy::manual_clamp)]
                let v = (s[l] / width[l]).max(-1.0).min(1.0);
                out[l] = v;
            }
        }
    }
    out
}

/// The RK4 combination x + h/6 (k1 + 2 (k2 + k3) + k4) of a two-component state of every
/// lane (the plant's [q, q̇], the PID's [I, z]) from its four stages `k`, h = `dt`.
#[inline(always)]
fn combine2<const L: usize>(x: &[V<L>; 2], k: &[[V<L>; 2]; 4], dt: &V<L>) -> [V<L>; 2] {
    let mut out = *x;
    for c in 0..2 {
        for l in 0..L {
            let six = dt[l] / 6.0;
            out[c][l] = rk4_comb(x[c][l], six, k[0][c][l], k[1][c][l], k[2][c][l], k[3][c][l]);
        }
    }
    out
}

/// The per-lane parameters and state of a baseline batch.
struct Baseline<const L: usize> {
    p: Lanes<f64, L>,
    shape: BaselineShape,
    u_max: V<L>,
    // SMC: λ, η, μ, the power law's p, the switching width, Ĵ, m̂·g·l̂ and 2Ĵ of the nominal f
    lambda: V<L>,
    eta: V<L>,
    mu: V<L>,
    p_exp: V<L>,
    width: V<L>,
    j_nom: V<L>,
    mgl_nom: V<L>,
    two_j_nom: V<L>,
    // PID: the gains, τ, Kt, 1 for the derivative on the measurement
    kp: V<L>,
    ki: V<L>,
    kd: V<L>,
    tau: V<L>,
    kt: V<L>,
    on_measurement: V<L>,
    st: PidLanes<L>,
    /// The plant's four stage derivatives, written in full by each step before it reads them
    /// and kept across steps: zeroed in each, they were a 2-KB `memset` call a step.
    k_plant: [[V<L>; 2]; 4],
}

/// The PID's state `[I, z]` in lanes (all zero, and unused, for the SMC).
struct PidLanes<const L: usize> {
    i: V<L>,
    z: V<L>,
}

impl<const L: usize> ControllerLanes for PidLanes<L> {
    fn finite(&self, l: usize) -> bool {
        self.i[l].is_finite() && self.z[l].is_finite()
    }
    fn park(&mut self, l: usize) {
        self.i[l] = 0.0;
        self.z[l] = 0.0;
    }
}

/// Runs up to `L` baseline scenarios of one shape; `f` monitored on their rows.
pub(super) fn run<const L: usize>(
    batch: &[Scenario],
    shape: BaselineShape,
    f: Option<&crate::stl::Formula>,
    isa: Isa,
    cancel: &Cancel,
) -> Vec<(RunOutput, Option<f64>)> {
    let mut k = Baseline::<L>::new(batch, shape, cancel.clone());
    if let Some(f) = f {
        k.p.monitor(batch, f);
    }
    for l in batch.len()..L {
        k.p.park(l, &mut k.st);
    }
    run_on(&mut k, isa);
    k.p.outputs(batch.len())
}

impl<const L: usize> Baseline<L> {
    fn new(batch: &[Scenario], shape: BaselineShape, cancel: Cancel) -> Self {
        let lane = |l: usize| &batch[l.min(batch.len() - 1)];
        let smc = |l: usize, f: &dyn Fn(&crate::scenario::spec::SmcSpec, f64) -> f64| match &lane(l)
            .controller
        {
            ControllerSpec::Smc(c) => f(c, lane(l).plant.model.gravity),
            _ => 0.0,
        };
        let pid = |l: usize, f: &dyn Fn(&rsmc_core::Pid<f64>) -> f64| match &lane(l).controller {
            ControllerSpec::Pid(c) => f(c),
            _ => 0.0,
        };
        let v = |f: &dyn Fn(usize) -> f64| -> V<L> { super::V(std::array::from_fn(f)) };
        let mut p = Lanes::new(batch, cancel);
        // the PID reads x1d at each stage's time (in the continuous mode)
        p.stage_references = shape.law == BaselineLaw::Pid && shape.sampled.is_none();
        p.stage_disturbance = shape.sampled.is_none();
        Baseline {
            p,
            shape,
            u_max: v(&|l| {
                match &lane(l).controller {
                    ControllerSpec::Smc(c) => c.u_max,
                    ControllerSpec::Pid(c) => c.u_max,
                    ControllerSpec::RsmcNq(c) => c.u_max,
                }
                .unwrap_or(f64::INFINITY)
            }),
            lambda: v(&|l| smc(l, &|c, _| c.lambda)),
            eta: v(&|l| smc(l, &|c, _| c.reaching.eta())),
            mu: v(&|l| {
                smc(l, &|c, _| match c.reaching {
                    ReachingLaw::Exponential { mu, .. } | ReachingLaw::Power { mu, .. } => mu,
                    ReachingLaw::Constant { .. } => 0.0,
                })
            }),
            p_exp: v(&|l| {
                smc(l, &|c, _| match c.reaching {
                    ReachingLaw::Power { p, .. } => p,
                    _ => 1.0,
                })
            }),
            width: v(&|l| {
                smc(l, &|c, _| match c.switching {
                    Switching::Sign => 1.0,
                    Switching::Tanh { width } | Switching::Saturation { width } => width,
                })
            }),
            j_nom: v(&|l| smc(l, &|c, _| c.nominal_j)),
            mgl_nom: v(&|l| smc(l, &|c, g| c.nominal_m * g * c.nominal_l)),
            two_j_nom: v(&|l| smc(l, &|c, _| 2.0 * c.nominal_j)),
            kp: v(&|l| pid(l, &|c| c.kp)),
            ki: v(&|l| pid(l, &|c| c.ki)),
            kd: v(&|l| pid(l, &|c| c.kd)),
            tau: v(&|l| pid(l, &|c| c.tau)),
            kt: v(&|l| pid(l, &|c| c.kt)),
            on_measurement: v(&|l| pid(l, &|c| c.derivative_on_measurement as u8 as f64)),
            st: PidLanes {
                i: splat(0.0),
                z: splat(0.0),
            },
            k_plant: [[splat(0.0); 2]; 4],
        }
    }

    /// The SMC's law at the sample (`ClassicSmc::output`): the raw u of every lane.
    #[inline(always)]
    fn smc_law(
        &self,
        io: &LaneIo<f64, L>,
        switching: SwitchKind,
        exponential: bool,
        power: bool,
    ) -> V<L> {
        let mut s: V<L> = splat(0.0);
        let mut e_dot: V<L> = splat(0.0);
        for l in 0..L {
            let e = io.y[l] - io.r[l];
            e_dot[l] = io.y_dot[l] - io.r_dot[l];
            s[l] = self.lambda[l] * e + e_dot[l];
        }
        let sw = switch(switching, &s, &self.width);
        // the power law's |s|^p (`ReachingLaw::rate`), in its own loop
        let mut pw: V<L> = splat(1.0);
        if power {
            for l in 0..L {
                pw[l] = vmath::pow_nonneg(s[l].abs(), self.p_exp[l]);
            }
        }
        // the nominal model's sin y a step at a time across the lanes first
        let mut sin_y = io.y;
        vmath::sin_each(&mut sin_y);
        let mut raw: V<L> = splat(0.0);
        for l in 0..L {
            let f_nom = -(self.mgl_nom[l] * sin_y[l]) / self.two_j_nom[l];
            // −η |s|^p σ(s) in the core's order, −η σ(s) without the power
            let reach = if power {
                -self.eta[l] * pw[l] * sw[l]
            } else {
                -self.eta[l] * sw[l]
            };
            let rate = if exponential {
                reach - self.mu[l] * s[l]
            } else {
                reach
            };
            raw[l] = self.j_nom[l] * (-self.lambda[l] * e_dot[l] + io.r_ddot[l] - f_nom + rate);
        }
        raw
    }

    /// X of the PID's derivative filter: −y on the measurement, else e = x1d − y.
    #[inline(always)]
    fn pid_x(&self, l: usize, r: f64, y: f64) -> f64 {
        if self.on_measurement[l] != 0.0 {
            -y
        } else {
            r - y
        }
    }

    /// The PID's law at the sample (`Pid::output`): the raw u of every lane.
    #[inline(always)]
    fn pid_law(&self, io: &LaneIo<f64, L>) -> V<L> {
        let mut raw: V<L> = splat(0.0);
        for l in 0..L {
            let e = io.r[l] - io.y[l];
            let d = self.kd[l] * (self.pid_x(l, io.r[l], io.y[l]) - self.st.z[l]) / self.tau[l];
            raw[l] = self.kp[l] * e + self.st.i[l] + d;
        }
        raw
    }

    /// `Pid::derivative` of lane `l` at state (i, z) — `ki·e + kt·(u − u_command)`,
    /// `(X − z)/τ` — for measurement `y` and reference `r`.
    #[inline(always)]
    fn pid_rate(&self, l: usize, z: f64, y: f64, r: f64, u: f64, cmd: f64) -> (f64, f64) {
        let e = r - y;
        (
            self.ki[l] * e + self.kt[l] * (u - cmd),
            (self.pid_x(l, r, y) - z) / self.tau[l],
        )
    }

    /// The PID's rate at the sample (k1 of its integration), on the sample's y and x1d.
    #[inline(always)]
    fn pid_k1(&self, io: &LaneIo<f64, L>, u: &V<L>, cmd: &V<L>) -> [V<L>; 2] {
        let mut k1 = [splat(0.0); 2];
        for l in 0..L {
            let (a, b) = self.pid_rate(l, self.st.z[l], io.y[l], io.r[l], u[l], cmd[l]);
            k1[0][l] = a;
            k1[1][l] = b;
        }
        k1
    }

    /// The PID's state over dt by RK4 from `k1`, u held; `at(stage, l)` gives the measurement
    /// and x1d that lane `l`'s stage 1, 2 or 3 (at t + dt/2, t + dt/2, t + dt) reads.
    #[inline(always)]
    fn pid_rk4(
        &mut self,
        k1: [V<L>; 2],
        u: &V<L>,
        cmd: &V<L>,
        at: impl Fn(usize, usize) -> (f64, f64),
    ) {
        let dt = self.p.dts;
        let (i0, z0) = (self.st.i, self.st.z);
        let mut kc = [k1; 4];
        for stage in 1..4 {
            for l in 0..L {
                let c = if stage == 3 { dt[l] } else { dt[l] * 0.5 };
                let z = z0[l] + c * kc[stage - 1][1][l];
                let (y, r) = at(stage, l);
                let (a, b) = self.pid_rate(l, z, y, r, u[l], cmd[l]);
                kc[stage][0][l] = a;
                kc[stage][1][l] = b;
            }
        }
        [self.st.i, self.st.z] = combine2(&[i0, z0], &kc, &dt);
    }

    /// One step of every lane: the law at the sample, then in the continuous mode RK4 over the
    /// plant (and the PID's state) with u held, in sampled-data mode the PID's update against
    /// the sample and the plant alone in its substeps.
    #[inline(always)]
    fn step(&mut self, io: &mut LaneIo<f64, L>) {
        let raw = match self.shape.law {
            BaselineLaw::Smc {
                switching,
                exponential,
                power,
            } => self.smc_law(io, switching, exponential, power),
            BaselineLaw::Pid => self.pid_law(io),
        };
        let mut u: V<L> = splat(0.0);
        let mut cmd: V<L> = splat(0.0);
        for l in 0..L {
            let (c, uu, ua, saturated, nonfinite) =
                finish(raw[l], self.u_max[l], self.p.act_max[l]);
            cmd[l] = c;
            u[l] = uu;
            io.u[l] = ua;
            io.floor[l] = false;
            io.saturated[l] = saturated;
            io.nonfinite[l] = nonfinite;
        }
        let pid = self.shape.law == BaselineLaw::Pid;
        match self.shape.sampled {
            None => self.continuous(io, &u, &cmd, pid),
            Some(Sampled { substeps, rk4 }) => {
                if pid {
                    // `Controller::step`: Euler or RK4, every stage on the sample held
                    let k1 = self.pid_k1(io, &u, &cmd);
                    if rk4 {
                        self.pid_rk4(k1, &u, &cmd, |_, l| (io.y[l], io.r[l]));
                    } else {
                        for l in 0..L {
                            let dt = self.p.dts[l];
                            self.st.i[l] += dt * k1[0][l];
                            self.st.z[l] += dt * k1[1][l];
                        }
                    }
                }
                let [a, b, c, d] = &mut self.k_plant;
                self.p.plant_substeps(substeps, &io.t, &io.u, [a, b, c, d]);
            }
        }
    }

    /// The continuous mode's RK4 step, u held: the plant's four stages at x + c·k (c = dt/2,
    /// dt/2, dt) with the disturbance at t + c, then the PID's, its measurement following the
    /// plant's stage (a transparent sensor) and x1d at t + c.
    #[inline(always)]
    fn continuous(&mut self, io: &LaneIo<f64, L>, u: &V<L>, cmd: &V<L>, pid: bool) {
        let dt = self.p.dts;
        let (q0, qd0) = (self.p.q, self.p.qd);
        let kp = &mut self.k_plant;
        // the plant's q at stages 1–3, for the PID's measurement
        let mut qs: [V<L>; 4] = [q0; 4];
        self.p
            .plant_derivative(&q0, &qd0, &io.d_stage[0], &io.u, &mut kp[0]);
        for stage in 1..4 {
            let d = if stage == 3 {
                &io.d_stage[2]
            } else {
                &io.d_stage[1]
            };
            let mut qd: V<L> = splat(0.0);
            for l in 0..L {
                let c = if stage == 3 { dt[l] } else { dt[l] * 0.5 };
                qs[stage][l] = q0[l] + c * kp[stage - 1][0][l];
                qd[l] = qd0[l] + c * kp[stage - 1][1][l];
            }
            self.p
                .plant_derivative(&qs[stage], &qd, d, &io.u, &mut kp[stage]);
        }
        if pid {
            let k1 = self.pid_k1(io, u, cmd);
            self.pid_rk4(k1, u, cmd, |stage, l| {
                let y = if io.transparent[l] {
                    qs[stage][l] + io.noise[l]
                } else {
                    io.y[l]
                };
                let r = if stage == 3 {
                    io.r_stage[1][l]
                } else {
                    io.r_stage[0][l]
                };
                (y, r)
            });
        }
        [self.p.q, self.p.qd] = combine2(&[q0, qd0], &self.k_plant, &dt);
    }
}

impl<const L: usize> LaneKernel for Baseline<L> {
    #[inline(always)]
    fn run_generic(&mut self) {
        let mut io = LaneIo::default();
        // the padding (parked by run) does no bookkeeping
        let mut done: [bool; L] = std::array::from_fn(|l| self.p.dts[l] == 0.0);
        for k in 0..self.p.max_steps() {
            self.p.sample(k, &mut io);
            self.step(&mut io);
            if self.p.record_lanes(k, &io, &mut done, &mut self.st) {
                break;
            }
        }
    }
}
