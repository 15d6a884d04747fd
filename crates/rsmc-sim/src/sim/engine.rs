//! The closed loop: plant + sensor + controller + actuator, in continuous or sampled-data
//! mode, advanced by the fixed-step RK4 of `rsmc-core`.
//!
//! * **Continuous** (`Mode::Continuous`): plant and controller states form one ODE. At the
//!   start of each step of length `dt` the sensor is sampled, the control law is evaluated,
//!   and `u`, the noise sample and σ(ỹ) are held over all four RK4 stages (zero-order hold,
//!   docs/model.md §4); ỹ itself follows the plant inside the step when the sensor has no
//!   quantisation or delay (`y = q(t) + n_k`), and is held otherwise. The step is
//!   [`rsmc_core::closed_loop_rk4_step`], the one closed-loop integrator of the project.
//! * **Sampled** (`Mode::Sampled`): every `dt` the controller runs its firmware update
//!   [`Controller::step`] on the sample; the plant is integrated with `plant_substeps` RK4
//!   steps in between, `u` held.
//!
//! The loop allocates nothing per step: the trace is pre-sized and the metrics are streamed.

use std::cell::Cell;
use std::num::NonZeroUsize;

use rsmc_core::controller::{ControlOutput, Controller, Discretization, Measurement};
use rsmc_core::ode::{rk4_step, OdeState};
use rsmc_core::{closed_loop_rk4_step, LoopInputs, Plant, RefSample, Reference};

use crate::sim::disturbance::Disturbance;
use crate::sim::metrics::{Metrics, MetricsAccumulator, StepSpec};
use crate::sim::record::{Recorder, REFUSED};
use crate::sim::sensor::Sensor;
use crate::sim::trace::{Trace, TraceRow};

/// How the loop is simulated.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Mode {
    /// Plant and controller integrated together as one ODE (u and σ(ỹ) held over a step).
    #[default]
    Continuous,
    /// The controller ticks every `dt` via its firmware update; the plant is integrated with
    /// `plant_substeps` RK4 steps in between, u held.
    Sampled,
}

/// Everything around the plant and the controller.
#[derive(Clone, Debug)]
pub struct Environment {
    /// x1d(t).
    pub reference: Reference<f64>,
    /// The position sensor.
    pub sensor: Sensor,
    /// d(t).
    pub disturbance: Disturbance,
    /// Actuator limit |u| ≤ u_max.
    pub u_max: Option<f64>,
}

impl Environment {
    /// The torque that reaches the plant for a commanded `u` (the actuator limit).
    #[inline]
    pub fn actuate(&self, u: f64) -> f64 {
        limit(u, self.u_max)
    }
}

/// `u` limited to `|u| ≤ u_max` when there is a limit.
#[inline]
pub fn limit(u: f64, u_max: Option<f64>) -> f64 {
    match u_max {
        Some(l) => u.clamp(-l, l),
        None => u,
    }
}

/// Loop settings.
#[derive(Clone, Debug, PartialEq)]
pub struct LoopConfig {
    /// Simulated time (s).
    pub duration: f64,
    /// Step (continuous) or controller period (sampled) (s).
    pub dt: f64,
    /// continuous | sampled.
    pub mode: Mode,
    /// Plant RK4 steps per controller period (sampled).
    pub plant_substeps: usize,
    /// Controller discretisation (sampled).
    pub discretization: Discretization,
    /// Keep every n-th step in the trace (the final instant is always kept).
    pub output_every: NonZeroUsize,
    /// Tail window for `rmse_tail` (s).
    pub metrics_tail: f64,
    /// |q|, |q̇| above this end the run as failed.
    pub state_bound: f64,
    /// Polled every [`POLL_EVERY`] steps; a triggered token ends the run as interrupted.
    pub cancel: crate::sim::cancel::Cancel,
}

/// How a run ended.
#[derive(Clone, Debug, PartialEq)]
pub enum Status {
    /// Reached the end time.
    Completed,
    /// Stopped on request (Ctrl-C) at time `t`; the trace up to `t` is kept.
    Interrupted {
        /// When (s).
        t: f64,
    },
    /// Stopped early.
    Failed {
        /// When (s).
        t: f64,
        /// Which signal and why.
        reason: String,
    },
}

/// Per-run counts of conditions worth reporting.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Counters {
    /// Controller updates.
    pub steps: u64,
    /// Updates that divided by g_min instead of ĝ.
    pub g_floor_steps: u64,
    /// Updates whose command exceeded a limit (controller or actuator).
    pub saturated_steps: u64,
    /// Updates whose law produced a non-finite number (replaced by a finite one).
    pub nonfinite_steps: u64,
}

/// The result of one simulation.
#[derive(Clone, Debug)]
pub struct RunOutput {
    /// Recorded signals (decimated).
    pub trace: Trace,
    /// Performance indices (over every step, not the decimated trace).
    pub metrics: Metrics,
    /// Completed or failed.
    pub status: Status,
    /// Counts.
    pub counters: Counters,
}

fn row<P: Plant<f64>>(
    plant: &P,
    xp: &P::State,
    t: f64,
    r: &RefSample<f64>,
    m: &Measurement<f64>,
    out: &ControlOutput<f64>,
    u: f64,
) -> TraceRow {
    let j = plant.joint(xp);
    TraceRow {
        t,
        q: j[0],
        q_d: r.r,
        e: r.r - j[0],
        q_dot: j[1],
        q_dot_d: r.r_dot,
        y: m.y,
        x_hat1: out.x_hat[0],
        x_hat2: out.x_hat[1],
        f: plant.f(xp),
        f_hat: out.f_hat,
        g: plant.g(xp),
        g_hat: out.g_hat,
        u,
        s: out.s,
        y_tilde: out.y_tilde,
    }
}

/// The surroundings of one continuous-mode step: the sensor's noise sample held, the
/// measurement following the plant when the sensor is transparent (else the sample held),
/// the reference and the disturbance at each stage's time, the actuator limit.
struct StepInputs<'a, P> {
    plant: &'a P,
    reference: &'a Reference<f64>,
    /// The last reference sample taken and its time: the step's last, at t + dt, is the next
    /// step's at t whenever the two times are the same number.
    last: &'a Cell<(f64, RefSample<f64>)>,
    /// Whether the controller's derivative reads the reference inside the step
    /// ([`Controller::derivative_reads_reference`]); where not, the stages get zeros.
    stage_reference: bool,
    disturbance: &'a Disturbance,
    sample: Measurement<f64>,
    noise: [f64; 2],
    transparent: bool,
    u_max: Option<f64>,
}

impl<P: Plant<f64>> LoopInputs<f64, P::State> for StepInputs<'_, P> {
    #[inline]
    fn measure(&self, xp: &P::State) -> Measurement<f64> {
        if self.transparent {
            let j = self.plant.joint(xp);
            Measurement {
                y: j[0] + self.noise[0],
                q_dot: j[1] + self.noise[1],
            }
        } else {
            self.sample
        }
    }
    #[inline]
    fn reference(&self, t: f64) -> RefSample<f64> {
        if !self.stage_reference {
            return RefSample::default();
        }
        let r = self.reference.sample(t);
        self.last.set((t, r));
        r
    }
    #[inline]
    fn disturbance(&self, t: f64) -> f64 {
        self.disturbance.at(t)
    }
    #[inline]
    fn actuate(&self, u: f64) -> f64 {
        limit(u, self.u_max)
    }
}

pub(crate) fn check<P: Plant<f64>, S: OdeState<f64>>(
    plant: &P,
    xp: &P::State,
    xc: &S,
    bound: f64,
) -> Option<String> {
    let j = plant.joint(xp);
    for (name, v) in [("q", j[0]), ("q_dot", j[1])] {
        if !v.is_finite() {
            return Some(format!("{name} became {v}"));
        }
        if v.abs() > bound {
            return Some(format!(
                "|{name}| = {:.3e} exceeded state_bound = {bound:.3e}",
                v.abs()
            ));
        }
    }
    if !xp.all_finite() {
        return Some("the plant state became non-finite".into());
    }
    if !xc.all_finite() {
        return Some("the controller state (x̂, Ŵ1, Ŵ2) became non-finite".into());
    }
    None
}

/// The cheap per-step test: q and q̇ finite and inside the bound (NaN fails `<=`). The full
/// scan of every state component ([`check`]) runs every `FULL_CHECK_EVERY` steps, at the end,
/// and whenever the cheap test fails; a non-finite controller state reaches u, and so q,
/// within a step anyway.
#[inline]
fn quick_ok<P: Plant<f64>>(plant: &P, xp: &P::State, bound: f64) -> bool {
    let j = plant.joint(xp);
    j[0].abs() <= bound && j[1].abs() <= bound
}

pub(crate) const FULL_CHECK_EVERY: u64 = 64;

/// Simulates the closed loop from plant state `x0` and the controller's initial state,
/// keeping every recorded row in the output's trace.
pub fn simulate<P: Plant<f64>, C: Controller<f64>>(
    plant: &P,
    x0: P::State,
    ctl: &C,
    env: &mut Environment,
    cfg: &LoopConfig,
) -> RunOutput {
    let mut trace = Trace::with_capacity(rows_of(cfg));
    let mut out = simulate_into(plant, x0, ctl, env, cfg, &mut trace);
    out.trace = trace;
    out
}

/// The fixed-step loop's steps: `duration / dt`, rounded, at least one.
pub fn steps_of(cfg: &LoopConfig) -> u64 {
    (cfg.duration / cfg.dt).round().max(1.0) as u64
}

fn every_of(cfg: &LoopConfig) -> u64 {
    cfg.output_every.get() as u64
}

/// The number of rows a completed fixed-step run of `cfg` records (for pre-sizing a trace).
pub fn rows_of(cfg: &LoopConfig) -> usize {
    (steps_of(cfg).div_ceil(every_of(cfg)) + 1) as usize
}

/// How many steps between the engine's looks at the stop flag and calls of
/// [`Recorder::progress`] (a fraction of a millisecond of simulation).
pub const POLL_EVERY: u64 = 4096;

/// [`simulate`] with the rows handed to `rec` as they are computed (the output's trace is
/// empty). A recorder that refuses a row stops the run as failed ([`crate::sim::record::REFUSED`]).
///
/// On an x86-64 with AVX2 and FMA the loop runs compiled for them (three-operand and 256-bit
/// instructions for the same operations in the same order: the same bits, as no product and
/// sum is ever fused without an explicit `mul_add`); elsewhere for the target's baseline.
pub fn simulate_into<P: Plant<f64>, C: Controller<f64>>(
    plant: &P,
    x0: P::State,
    ctl: &C,
    env: &mut Environment,
    cfg: &LoopConfig,
    rec: &mut dyn Recorder,
) -> RunOutput {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
        // SAFETY: the running CPU has AVX2 and FMA, checked just above.
        return unsafe { simulate_into_avx2(plant, x0, ctl, env, cfg, rec) };
    }
    simulate_into_portable(plant, x0, ctl, env, cfg, rec)
}

/// [`simulate_into_portable`] compiled for AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn simulate_into_avx2<P: Plant<f64>, C: Controller<f64>>(
    plant: &P,
    x0: P::State,
    ctl: &C,
    env: &mut Environment,
    cfg: &LoopConfig,
    rec: &mut dyn Recorder,
) -> RunOutput {
    simulate_into_portable(plant, x0, ctl, env, cfg, rec)
}

/// [`simulate_into`] compiled for the target's baseline whatever the CPU (SSE2 on x86-64): the
/// copy a CPU without AVX2 runs, for comparing the two copies in tests and benchmarks. It is
/// the loop's body, inlined into each instruction set's copy.
#[inline(always)]
pub fn simulate_into_portable<P: Plant<f64>, C: Controller<f64>>(
    plant: &P,
    x0: P::State,
    ctl: &C,
    env: &mut Environment,
    cfg: &LoopConfig,
    rec: &mut dyn Recorder,
) -> RunOutput {
    let steps = steps_of(cfg);
    let every = every_of(cfg);
    let step_spec = StepSpec::of(&env.reference);
    let mut acc = MetricsAccumulator::new(cfg.duration, cfg.metrics_tail, step_spec);
    let mut counters = Counters::default();
    let mut status = Status::Completed;

    let mut xp = x0;
    let mut xc = ctl.initial_state();
    let reference = env.reference;
    let dt = cfg.dt;
    let sub = cfg.plant_substeps.max(1);
    let h_plant = dt / sub as f64;
    let mut last_u = 0.0;
    let last_ref = Cell::new((f64::NAN, RefSample::default()));
    let stage_reference = ctl.derivative_reads_reference();
    let mut countdown = 0u64;
    let probe = rec.wants_adaptation();

    for k in 0..steps {
        let t = k as f64 * dt;
        let meas = env.sensor.sample(plant.joint(&xp));
        let r = match last_ref.get() {
            (tl, rl) if tl == t => rl,
            _ => reference.sample(t),
        };
        env.disturbance.begin_step();
        let xp_t = xp;
        let xc_t = if probe { Some(xc) } else { None };

        // Continuous: the closed-loop RK4 step (law at the sample, u and σ(ỹ) held). Sampled:
        // the controller's firmware update, then the plant alone under the held u.
        let (out, u) = match cfg.mode {
            Mode::Continuous => {
                let inputs = StepInputs {
                    plant,
                    reference: &reference,
                    last: &last_ref,
                    stage_reference,
                    disturbance: &env.disturbance,
                    sample: meas,
                    noise: env.sensor.noise(),
                    transparent: env.sensor.is_transparent(),
                    u_max: env.u_max,
                };
                let mut x = (xp, xc);
                let (out, u) = closed_loop_rk4_step(plant, ctl, &inputs, &mut x, &meas, r, t, dt);
                (xp, xc) = x;
                (out, u)
            }
            Mode::Sampled => {
                let out = ctl.step(&mut xc, &meas, &r, dt, cfg.discretization);
                let u = env.actuate(out.u);
                let dist = &env.disturbance;
                for i in 0..sub {
                    let ts = t + i as f64 * h_plant;
                    xp = rk4_step(
                        |tt, x: &P::State| plant.derivative(x, u, dist.at(tt)),
                        ts,
                        &xp,
                        h_plant,
                    );
                }
                (out, u)
            }
        };
        counters.steps += 1;
        counters.g_floor_steps += out.g_floor_active as u64;
        counters.saturated_steps += (out.saturated || u != out.u) as u64;
        counters.nonfinite_steps += out.nonfinite as u64;

        // the row of the sample at t: the state before the step, the law's values at it
        if countdown == 0 {
            if !rec.record(&row(plant, &xp_t, t, &r, &meas, &out, u)) {
                status = Status::Failed {
                    t,
                    reason: REFUSED.into(),
                };
                break;
            }
            if let Some(x) = &xc_t {
                rec.adaptation(&ctl.adaptation(x));
            }
            countdown = every;
        }
        countdown -= 1;
        acc.push(t, plant.joint(&xp_t)[0], r.r, u);
        last_u = u;

        let full = (k + 1) % FULL_CHECK_EVERY == 0 || k + 1 == steps;
        if full && (k + 1) % POLL_EVERY == 0 {
            if cfg.cancel.is_cancelled() {
                status = Status::Interrupted { t: t + dt };
                break;
            }
            rec.progress(t + dt);
        }
        if full || !quick_ok(plant, &xp, cfg.state_bound) {
            if let Some(reason) = check(plant, &xp, &xc, cfg.state_bound) {
                status = Status::Failed { t: t + dt, reason };
                break;
            }
        }
    }
    // The final instant: the state at t_end with the law evaluated there (its u is what the
    // controller would command next; the metrics keep the u that was held over the last
    // step, which is what the plant received).
    if status == Status::Completed {
        let t = steps as f64 * dt;
        let r = reference.sample(t);
        let meas = env.sensor.sample(plant.joint(&xp));
        let mut xc_end = xc;
        let (out, _) = ctl.begin_step(&mut xc_end, &meas, &r);
        let u_end = env.actuate(out.u);
        acc.push(t, plant.joint(&xp)[0], r.r, last_u);
        if !rec.record(&row(plant, &xp, t, &r, &meas, &out, u_end)) {
            status = Status::Failed {
                t,
                reason: REFUSED.into(),
            };
        }
        rec.progress(t);
    }

    RunOutput {
        trace: Trace::default(),
        metrics: acc.finish(),
        status,
        counters,
    }
}
