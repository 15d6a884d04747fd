//! From a (validated, resolved) scenario to the runtime objects of `rsmc-core` and the
//! engine.

use rsmc_core::controller::Discretization;
use rsmc_core::observer::{AdaptiveObserver, ObserverParams, ObserverState};
use rsmc_core::{ClassicSmc, Pid, Rbf, ReachingLaw, Reference, RsmcNq, SingleLink, Switching};

use crate::disturbance::Disturbance;
use crate::engine::{Environment, LoopConfig};
use crate::scenario::*;
use crate::sensor::Sensor;

/// RBF node counts the binary is built for (the node count is a const generic of the core).
pub const SUPPORTED_NODES: [usize; 8] = [3, 5, 7, 9, 11, 13, 15, 21];

/// The plant.
pub fn plant(sc: &Scenario) -> SingleLink<f64> {
    SingleLink {
        j: sc.plant.j,
        m: sc.plant.m,
        l: sc.plant.l,
        gravity: sc.plant.g,
    }
}

/// x(0) of the plant.
pub fn plant_x0(sc: &Scenario) -> [f64; 2] {
    [sc.plant.q0, sc.plant.qdot0]
}

/// The reference (expects a resolved scenario).
pub fn reference(sc: &Scenario) -> Reference<f64> {
    let r = &sc.reference;
    match r.kind {
        ReferenceKind::Step => Reference::Step {
            amplitude: r.amplitude,
            t0: r.t0.unwrap_or(0.0),
        },
        ReferenceKind::Sine => Reference::Sine {
            amplitude: r.amplitude,
            omega: r.omega.unwrap_or(1.0),
            phase: r.phase.unwrap_or(0.0),
            offset: r.offset.unwrap_or(0.0),
        },
        ReferenceKind::QuinticStep => Reference::QuinticStep {
            amplitude: r.amplitude,
            t0: r.t0.unwrap_or(0.0),
            duration: r.transition.unwrap_or(1.0),
        },
    }
}

/// Sensor, disturbance, reference and actuator limit.
pub fn environment(sc: &Scenario) -> Environment {
    Environment {
        reference: reference(sc),
        sensor: Sensor::new(&sc.sensor),
        disturbance: Disturbance::new(&sc.disturbance),
        u_max: sc.actuator.u_max,
    }
}

/// Loop settings.
pub fn loop_config(sc: &Scenario) -> LoopConfig {
    let m = &sc.simulation;
    LoopConfig {
        duration: sc.duration,
        dt: m.dt,
        mode: m.mode,
        plant_substeps: m.plant_substeps,
        discretization: match m.discretization {
            DiscretizationKind::Rk4 => Discretization::Rk4,
            DiscretizationKind::Euler => Discretization::Euler,
        },
        output_every: m.output_every,
        metrics_tail: m.metrics_tail.unwrap_or((0.2 * sc.duration).min(2.0)),
        state_bound: m.state_bound,
    }
}

fn switching(kind: Option<SwitchKind>, width: Option<f64>) -> Switching<f64> {
    match kind.unwrap_or(SwitchKind::Sign) {
        SwitchKind::Sign => Switching::Sign,
        SwitchKind::Tanh => Switching::Tanh {
            width: width.unwrap_or(0.1),
        },
        SwitchKind::Saturation => Switching::Saturation {
            width: width.unwrap_or(0.1),
        },
    }
}

fn reaching(c: &ControllerCfg) -> ReachingLaw<f64> {
    let eta = c.eta.unwrap_or(0.0);
    let mu = c.mu.unwrap_or(0.0);
    match c.reaching.unwrap_or(ReachingKind::Exponential) {
        ReachingKind::Constant => ReachingLaw::Constant { eta },
        ReachingKind::Exponential => ReachingLaw::Exponential { eta, mu },
        ReachingKind::Power => ReachingLaw::Power {
            eta,
            mu,
            p: c.p.unwrap_or(0.5),
        },
    }
}

/// The paper's controller with `N` nodes; `M` = 0 (no regressor filter) or `N`.
pub fn rsmc<const N: usize, const M: usize>(sc: &Scenario) -> RsmcNq<f64, N, M> {
    let c = &sc.controller;
    let o = c.observer.clone().unwrap_or_default();
    let b = c.rbf.clone().unwrap_or_default();
    let rbf = Rbf::<f64, N>::grid(b.centre_min, b.centre_max, b.b);
    let params = ObserverParams {
        k1: o.k1,
        k2: o.k2,
        d1: o.d1,
        d2: o.d2,
        f1: [o.f1; N],
        f2: [o.f2; N],
        kappa1: o.kappa1,
        kappa2: o.kappa2,
        g_min: o.g_min,
        filter_a: o.filter_a,
        robust_switch: match o.robust_switch {
            SwitchKind::Tanh => Switching::Tanh {
                width: o.robust_eps,
            },
            _ => Switching::Sign,
        },
    };
    let mut initial = ObserverState::<f64, N, M>::with_g0(&rbf, o.x_hat0, o.g_hat0);
    initial.w1 = [o.w1_0; N];
    RsmcNq {
        observer: AdaptiveObserver::new(rbf, params),
        lambda: c.lambda.unwrap_or(28.0),
        reaching: reaching(c),
        switching: switching(c.switching, c.width),
        u_max: c.u_max,
        initial,
    }
}

/// The model-based SMC baseline.
pub fn smc(sc: &Scenario) -> ClassicSmc<f64> {
    let c = &sc.controller;
    ClassicSmc {
        lambda: c.lambda.unwrap_or(28.0),
        reaching: reaching(c),
        switching: switching(c.switching, c.width),
        model: SingleLink {
            j: c.nominal_j.unwrap_or(0.5),
            m: c.nominal_m.unwrap_or(1.0),
            l: c.nominal_l.unwrap_or(1.0),
            gravity: sc.plant.g,
        },
        u_max: c.u_max,
    }
}

/// The PID.
pub fn pid(sc: &Scenario) -> Pid<f64> {
    let c = &sc.controller;
    let d = Pid::<f64>::baseline();
    Pid {
        kp: c.kp.unwrap_or(d.kp),
        ki: c.ki.unwrap_or(d.ki),
        kd: c.kd.unwrap_or(d.kd),
        tau: c.tau.unwrap_or(d.tau),
        kt: c.kt.unwrap_or(d.kt),
        derivative_on_measurement: c
            .derivative_on_measurement
            .unwrap_or(d.derivative_on_measurement),
        u_max: c.u_max,
    }
}
