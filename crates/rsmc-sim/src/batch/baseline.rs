//! The two baselines in lanes (docs/model.md §3): the model-based classic SMC
//! (`rsmc_core::ClassicSmc`) and the PID with its derivative filter and back-calculation
//! anti-windup (`rsmc_core::Pid`), in the continuous mode with RK4 — the same step as
//! `closed_loop_rk4_step`: the law at the sample, u held over the four stages, the PID's
//! state integrated with the plant, its measurement following the plant inside the step
//! (a transparent sensor) and x1d at each stage's time.
//!
//! Operation for operation the core's arithmetic, but for sin from [`super::vmath`], the
//! plant's f(q) = f_coef·sin q and u·(1/J) of [`Lanes`] (rounding only), and every per-lane
//! choice by selects so that each loop over lanes is one vector body.

use rsmc_core::{ReachingLaw, Switching};

use super::lanes::{ControllerLanes, LaneIo, Lanes};
use super::{finite_or_zero, run_on, sign, splat, vmath, Isa, LaneKernel, V};
use crate::scenario::kinds::SwitchKind;
use crate::scenario::spec::{ControllerSpec, Scenario};
use crate::sim::cancel::Cancel;
use crate::sim::engine::RunOutput;

/// What a baseline's batch shares: the controller, and for the SMC its switching function and
/// reaching law (chosen outside the lane loops).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum BaselineShape {
    /// The classic SMC; `exponential`: −η σ(s) − μ s, else −η σ(s).
    Smc {
        switching: SwitchKind,
        exponential: bool,
    },
    /// The PID.
    Pid,
}

/// The shape of a baseline's scenario, or why the kernel does not run it.
pub(super) fn shape_of(sc: &ControllerSpec) -> Result<BaselineShape, String> {
    match sc {
        ControllerSpec::Smc(c) => match c.reaching {
            ReachingLaw::Power { .. } => Err("the batched kernel has no power reaching law".into()),
            r => Ok(BaselineShape::Smc {
                switching: crate::scenario::spec::switching_kind(&c.switching),
                exponential: matches!(r, ReachingLaw::Exponential { .. }),
            }),
        },
        ControllerSpec::Pid(_) => Ok(BaselineShape::Pid),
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

/// `finish_u` and the actuator, from the raw law: (the finite command, u after the
/// controller's limit, u applied after the actuator's, saturated by either, non-finite raw).
#[inline(always)]
fn finish(raw: f64, u_max: f64, act_max: f64) -> (f64, f64, f64, bool, bool) {
    let cmd = finite_or_zero(raw);
    let uu = if u_max == f64::INFINITY {
        cmd
    } else {
        cmd.max(-u_max).min(u_max)
    };
    let ua = if act_max == f64::INFINITY {
        uu
    } else {
        uu.clamp(-act_max, act_max)
    };
    (cmd, uu, ua, uu != cmd || ua != uu, !raw.is_finite())
}

/// The per-lane parameters and state of a baseline batch.
struct Baseline<const L: usize> {
    p: Lanes<L>,
    shape: BaselineShape,
    u_max: V<L>,
    // SMC: λ, η, μ, the switching width, Ĵ, m̂·g·l̂ and 2Ĵ of the nominal f
    lambda: V<L>,
    eta: V<L>,
    mu: V<L>,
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
        let v = |f: &dyn Fn(usize) -> f64| -> V<L> { std::array::from_fn(f) };
        let mut p = Lanes::new(batch, cancel);
        // the PID reads x1d at each stage's time
        p.stage_references = shape == BaselineShape::Pid;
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
                    ReachingLaw::Exponential { mu, .. } => mu,
                    _ => 0.0,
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
        }
    }

    /// The SMC's law at the sample (`ClassicSmc::output`): the raw u of every lane.
    #[inline(always)]
    fn smc_law(&self, io: &LaneIo<L>, switching: SwitchKind, exponential: bool) -> V<L> {
        let mut s: V<L> = splat(0.0);
        let mut e_dot: V<L> = splat(0.0);
        for l in 0..L {
            let e = io.y[l] - io.r[l];
            e_dot[l] = io.y_dot[l] - io.r_dot[l];
            s[l] = self.lambda[l] * e + e_dot[l];
        }
        let sw = switch(switching, &s, &self.width);
        let mut raw: V<L> = splat(0.0);
        for l in 0..L {
            let f_nom = -(self.mgl_nom[l] * vmath::sin(io.y[l])) / self.two_j_nom[l];
            let reach = -self.eta[l] * sw[l];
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
    fn pid_law(&self, io: &LaneIo<L>) -> V<L> {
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

    /// One step of every lane: the law at the sample, then RK4 over the plant (and the PID's
    /// state) with u held.
    #[inline(always)]
    fn step(&mut self, io: &mut LaneIo<L>) {
        let raw = match self.shape {
            BaselineShape::Smc {
                switching,
                exponential,
            } => self.smc_law(io, switching, exponential),
            BaselineShape::Pid => self.pid_law(io),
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
        let pid = self.shape == BaselineShape::Pid;
        let dt = self.p.dts;
        // k1 at the sample: the plant, and the PID's rate on the sample y and x1d(t)
        let (q0, qd0, i0, z0) = (self.p.q, self.p.qd, self.st.i, self.st.z);
        let mut kp: [[V<L>; 2]; 4] = [[splat(0.0); 2]; 4];
        let mut kc: [[V<L>; 2]; 4] = [[splat(0.0); 2]; 4];
        self.p
            .plant_derivative(&q0, &qd0, &io.d_stage[0], &io.u, &mut kp[0]);
        if pid {
            for l in 0..L {
                let (a, b) = self.pid_rate(l, z0[l], io.y[l], io.r[l], u[l], cmd[l]);
                kc[0][0][l] = a;
                kc[0][1][l] = b;
            }
        }
        // the later stages at x + c·k (c = dt/2, dt/2, dt), the disturbance and x1d at t + c
        for stage in 1..4 {
            let (d, r) = if stage == 3 {
                (&io.d_stage[2], &io.r_stage[1])
            } else {
                (&io.d_stage[1], &io.r_stage[0])
            };
            let mut q: V<L> = splat(0.0);
            let mut qd: V<L> = splat(0.0);
            for l in 0..L {
                let c = if stage == 3 { dt[l] } else { dt[l] * 0.5 };
                q[l] = q0[l] + c * kp[stage - 1][0][l];
                qd[l] = qd0[l] + c * kp[stage - 1][1][l];
            }
            let mut out = [splat(0.0); 2];
            self.p.plant_derivative(&q, &qd, d, &io.u, &mut out);
            kp[stage] = out;
            if pid {
                for l in 0..L {
                    let c = if stage == 3 { dt[l] } else { dt[l] * 0.5 };
                    let z = z0[l] + c * kc[stage - 1][1][l];
                    let y = if io.transparent[l] {
                        q[l] + io.noise[l]
                    } else {
                        io.y[l]
                    };
                    let (a, b) = self.pid_rate(l, z, y, r[l], u[l], cmd[l]);
                    kc[stage][0][l] = a;
                    kc[stage][1][l] = b;
                }
            }
        }
        // x + h/6 (k1 + 2 (k2 + k3) + k4), as OdeState::rk4_combine
        let comb = |x: f64, six: f64, k: &[[V<L>; 2]; 4], c: usize, l: usize| {
            x + six * (k[0][c][l] + 2.0 * (k[1][c][l] + k[2][c][l]) + k[3][c][l])
        };
        for l in 0..L {
            let six = dt[l] / 6.0;
            self.p.q[l] = comb(q0[l], six, &kp, 0, l);
            self.p.qd[l] = comb(qd0[l], six, &kp, 1, l);
        }
        if pid {
            for l in 0..L {
                let six = dt[l] / 6.0;
                self.st.i[l] = comb(i0[l], six, &kc, 0, l);
                self.st.z[l] = comb(z0[l], six, &kc, 1, l);
            }
        }
    }
}

impl<const L: usize> LaneKernel for Baseline<L> {
    #[inline(always)]
    fn run_generic(&mut self) {
        let mut io = LaneIo::default();
        // the padding (parked by run) does no bookkeeping
        let mut done: [bool; L] = std::array::from_fn(|l| self.p.dts[l] == 0.0);
        for k in 0..self.p.max_steps() {
            self.p.sample_lanes(k, &mut io);
            self.step(&mut io);
            if self.p.record_lanes(k, &io, &mut done, &mut self.st) {
                break;
            }
        }
    }
}
