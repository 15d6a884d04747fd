//! The reference-accuracy path: the RSMC-NQ closed loop as one smooth ODE, solved by the
//! adaptive Dormand–Prince 8(5,3) method of the `differential-equations` crate — an
//! integrator independent of ours, used as an oracle for the fixed-step RK4 loop.
//!
//! An adaptive solver cannot step across the switching of sign(ỹ) at tight tolerances, so
//! here σ(ỹ) = tanh(ỹ/ε) (`smooth_eps`) and u is evaluated continuously (no hold). Both
//! substitutions are stated in the run's notes.

use differential_equations::prelude::*;
use rsmc_core::controller::{Controller, Measurement};
use rsmc_core::observer::ObserverState;
use rsmc_core::{Plant, RsmcNq, SingleLink, Switching};

use crate::engine::{Counters, Environment, LoopConfig, RunOutput, Status};
use crate::metrics::{MetricsAccumulator, StepSpec};
use crate::record::{Recorder, REFUSED};
use crate::trace::{Trace, TraceRow};

struct Loop<'a, const N: usize, const M: usize> {
    plant: &'a SingleLink<f64>,
    ctl: RsmcNq<f64, N, M>,
    env: &'a Environment,
}

fn unpack<const N: usize, const M: usize>(y: &[f64]) -> ([f64; 2], ObserverState<f64, N, M>) {
    let xc = ObserverState {
        x_hat: [y[2], y[3]],
        w1: core::array::from_fn(|i| y[4 + i]),
        w2: core::array::from_fn(|i| y[4 + N + i]),
        h_bar: core::array::from_fn(|i| y[4 + 2 * N + i]),
    };
    ([y[0], y[1]], xc)
}

fn pack<const N: usize, const M: usize>(
    xp: &[f64; 2],
    xc: &ObserverState<f64, N, M>,
    out: &mut [f64],
) {
    out[0] = xp[0];
    out[1] = xp[1];
    out[2] = xc.x_hat[0];
    out[3] = xc.x_hat[1];
    out[4..4 + N].copy_from_slice(&xc.w1);
    out[4 + N..4 + 2 * N].copy_from_slice(&xc.w2);
    out[4 + 2 * N..4 + 2 * N + M].copy_from_slice(&xc.h_bar);
}

impl<const N: usize, const M: usize> Loop<'_, N, M> {
    fn u_of(
        &self,
        t: f64,
        xp: &[f64; 2],
        xc: &ObserverState<f64, N, M>,
    ) -> (f64, rsmc_core::ControlOutput<f64>) {
        let m = Measurement {
            y: xp[0],
            q_dot: xp[1],
        };
        let out = self.ctl.output(xc, &m, &self.env.reference.sample(t));
        (self.env.actuate(out.u), out)
    }
}

impl<const N: usize, const M: usize> ODE<f64, Vec<f64>> for Loop<'_, N, M> {
    fn diff(&self, t: f64, y: &Vec<f64>, dydt: &mut Vec<f64>) {
        let (xp, xc) = unpack::<N, M>(y);
        let (u, out) = self.u_of(t, &xp, &xc);
        let m = Measurement {
            y: xp[0],
            q_dot: xp[1],
        };
        let dp = self.plant.derivative(&xp, u, self.env.disturbance.at(t));
        let dc = self
            .ctl
            .derivative(&xc, &m, &self.env.reference.sample(t), &out);
        pack(&dp, &dc, dydt);
    }
}

/// Settings of the adaptive oracle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdaptiveOptions {
    /// ε of tanh(ỹ/ε), which replaces sign(ỹ).
    pub eps: f64,
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
}

/// Solves the loop adaptively; samples every `cfg.dt` for the trace and the metrics, the
/// recorded rows handed to `rec` (the output's trace is empty). The solver returns its whole
/// solution at once, so unlike the RK4 engine this path holds the run in memory whatever the
/// recorder does.
pub fn simulate_adaptive<const N: usize, const M: usize>(
    plant: &SingleLink<f64>,
    x0: [f64; 2],
    ctl: &RsmcNq<f64, N, M>,
    env: &Environment,
    cfg: &LoopConfig,
    opts: AdaptiveOptions,
    rec: &mut dyn Recorder,
) -> (RunOutput, String) {
    let AdaptiveOptions { eps, rtol, atol } = opts;
    let mut smooth = *ctl;
    smooth.observer.params.robust_switch = Switching::Tanh { width: eps };
    let ode = Loop {
        plant,
        ctl: smooth,
        env,
    };
    let mut y0 = vec![0.0; 4 + 2 * N + M];
    pack(&x0, &ctl.initial_state(), &mut y0);
    let method = ExplicitRungeKutta::dop853()
        .rtol(rtol)
        .atol(atol)
        .max_steps(50_000_000);
    let result = IVP::ode(&ode, 0.0, cfg.duration, y0)
        .even(cfg.dt)
        .method(method)
        .solve();

    let step_spec = StepSpec::of(&env.reference);
    let mut acc = MetricsAccumulator::new(cfg.duration, cfg.metrics_tail, step_spec);
    let mut counters = Counters::default();
    let every = cfg.output_every.get();
    let (status, note) = match result {
        Ok(sol) => {
            // The solver's even output can end with the end time twice (the last even point,
            // within rounding of T, and T itself): keep one sample per instant, the later.
            let mut samples: Vec<(f64, &Vec<f64>)> = Vec::with_capacity(sol.t.len());
            for (t, y) in sol.t.iter().zip(sol.y.iter()) {
                match samples.last_mut() {
                    Some(last) if *t - last.0 < 0.5 * cfg.dt => *last = (*t, y),
                    _ => samples.push((*t, y)),
                }
            }
            let n = samples.len();
            let mut status = Status::Completed;
            for (i, &(t, y)) in samples.iter().enumerate() {
                let t = &t;
                let (xp, xc) = unpack::<N, M>(y);
                let (u, out) = ode.u_of(*t, &xp, &xc);
                let r = env.reference.sample(*t);
                counters.steps += 1;
                counters.g_floor_steps += out.g_floor_active as u64;
                counters.saturated_steps += (out.saturated || u != out.u) as u64;
                acc.push(*t, xp[0], r.r, u);
                if (i % every == 0 || i + 1 == n)
                    && !rec.record(&TraceRow {
                        t: *t,
                        q: xp[0],
                        q_d: r.r,
                        e: r.r - xp[0],
                        q_dot: xp[1],
                        q_dot_d: r.r_dot,
                        y: xp[0],
                        x_hat1: xc.x_hat[0],
                        x_hat2: xc.x_hat[1],
                        f: plant.f(&xp),
                        f_hat: out.f_hat,
                        g: plant.g(&xp),
                        g_hat: out.g_hat,
                        u,
                        s: out.s,
                        y_tilde: out.y_tilde,
                    })
                {
                    status = Status::Failed {
                        t: *t,
                        reason: REFUSED.into(),
                    };
                    break;
                }
            }
            let note = format!(
                "adaptive DOP853 (differential-equations crate), rtol = {rtol:e}, atol = {atol:e}: \
                 {} accepted / {} rejected steps, {} evaluations; sign(ỹ) replaced by \
                 tanh(ỹ/{eps:e}), u evaluated continuously (no hold)",
                sol.steps.accepted, sol.steps.rejected, sol.evals.function
            );
            (status, note)
        }
        Err(e) => (
            Status::Failed {
                t: f64::NAN,
                reason: format!("adaptive solver: {e:?}"),
            },
            String::new(),
        ),
    };
    (
        RunOutput {
            trace: Trace::default(),
            metrics: acc.finish(),
            status,
            counters,
        },
        note,
    )
}
