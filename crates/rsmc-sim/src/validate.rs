//! Range checks of a parsed scenario. Every message names the file, the line (where the field
//! is written in the file), the dotted field, the value given and the allowed range.

use crate::error::ScenarioError;
use crate::scenario::*;
use crate::setup::SUPPORTED_NODES;

struct V<'a> {
    src: &'a str,
    file: &'a str,
}

type R = Result<(), ScenarioError>;

const ANY: &str = "any finite value";

impl V<'_> {
    fn err(&self, table: &str, key: &str, message: String) -> ScenarioError {
        let sub = if table.is_empty() {
            key.to_string()
        } else {
            format!("{table}.{key}")
        };
        let line = crate::scenario::locate(self.src, table, key)
            .or_else(|| crate::scenario::locate(self.src, &sub, ""))
            .or_else(|| crate::scenario::locate(self.src, table, ""));
        let field = if table.is_empty() {
            key.to_string()
        } else {
            format!("{table}.{key}")
        };
        ScenarioError {
            file: self.file.into(),
            line,
            field,
            message,
        }
    }

    /// `value` must be finite and satisfy `ok`; `range` says what is allowed.
    fn num(&self, table: &str, key: &str, value: f64, ok: bool, range: &str) -> R {
        if !value.is_finite() {
            let msg = if range == ANY {
                format!("= {value}: must be a finite number")
            } else {
                format!("= {value}: must be a finite number, {range}")
            };
            return Err(self.err(table, key, msg));
        }
        if !ok {
            return Err(self.err(table, key, format!("= {value}: must be {range}")));
        }
        Ok(())
    }

    fn pos(&self, table: &str, key: &str, v: f64) -> R {
        self.num(table, key, v, v > 0.0, "> 0")
    }
    fn nonneg(&self, table: &str, key: &str, v: f64) -> R {
        self.num(table, key, v, v >= 0.0, ">= 0")
    }
    fn finite(&self, table: &str, key: &str, v: f64) -> R {
        self.num(table, key, v, true, ANY)
    }
    fn opt(&self, table: &str, key: &str, v: Option<f64>, f: fn(&Self, &str, &str, f64) -> R) -> R {
        match v {
            Some(x) => f(self, table, key, x),
            None => Ok(()),
        }
    }
    /// A field that is set but does not apply to `kind = "..."`.
    fn not_for<T>(&self, table: &str, key: &str, v: &Option<T>, kind: &str) -> R {
        self.not_with(table, key, v, &format!("kind = \"{kind}\""))
    }

    /// A field that is set but does not apply with the setting `why`.
    fn not_with<T>(&self, table: &str, key: &str, v: &Option<T>, why: &str) -> R {
        if v.is_some() {
            return Err(self.err(table, key, format!("does not apply with {why}; remove it")));
        }
        Ok(())
    }
}

/// Checks every range of `sc`. `src` is the TOML text it came from (for line numbers).
pub fn validate(sc: &Scenario, src: &str, file: &str) -> R {
    let v = V { src, file };
    if sc.name.trim().is_empty() {
        return Err(v.err("", "name", "must not be empty".into()));
    }
    v.num(
        "",
        "duration",
        sc.duration,
        sc.duration > 0.0 && sc.duration <= 1e7,
        "in (0, 1e7] s",
    )?;

    // plant
    let p = &sc.plant;
    v.pos("plant", "J", p.j)?;
    v.pos("plant", "m", p.m)?;
    v.pos("plant", "l", p.l)?;
    v.nonneg("plant", "g", p.g)?;
    v.finite("plant", "q0", p.q0)?;
    v.finite("plant", "qdot0", p.qdot0)?;

    // reference
    let r = &sc.reference;
    v.finite("reference", "amplitude", r.amplitude)?;
    v.opt("reference", "t0", r.t0, V::nonneg)?;
    v.opt("reference", "omega", r.omega, V::nonneg)?;
    v.opt("reference", "phase", r.phase, V::finite)?;
    v.opt("reference", "offset", r.offset, V::finite)?;
    v.opt("reference", "transition", r.transition, V::pos)?;
    match r.kind {
        ReferenceKind::Step => {
            v.not_for("reference", "omega", &r.omega, "step")?;
            v.not_for("reference", "phase", &r.phase, "step")?;
            v.not_for("reference", "offset", &r.offset, "step")?;
            v.not_for("reference", "transition", &r.transition, "step")?;
        }
        ReferenceKind::Sine => {
            v.not_for("reference", "t0", &r.t0, "sine")?;
            v.not_for("reference", "transition", &r.transition, "sine")?;
        }
        ReferenceKind::QuinticStep => {
            v.not_for("reference", "omega", &r.omega, "quintic_step")?;
            v.not_for("reference", "phase", &r.phase, "quintic_step")?;
            v.not_for("reference", "offset", &r.offset, "quintic_step")?;
        }
    }

    validate_controller(&v, sc)?;

    // sensor
    let s = &sc.sensor;
    v.nonneg("sensor", "noise_std", s.noise_std)?;
    v.nonneg("sensor", "velocity_noise_std", s.velocity_noise_std)?;
    v.nonneg("sensor", "quantization", s.quantization)?;
    if s.delay_samples > 100_000 {
        return Err(v.err(
            "sensor",
            "delay_samples",
            format!("= {}: must be in 0..=100000", s.delay_samples),
        ));
    }

    // disturbance
    let d = &sc.disturbance;
    let dk = match d.kind {
        DisturbanceKind::None => "none",
        DisturbanceKind::Constant => "constant",
        DisturbanceKind::Step => "step",
        DisturbanceKind::Sine => "sine",
        DisturbanceKind::WhiteNoise => "white_noise",
    };
    if d.kind == DisturbanceKind::WhiteNoise {
        v.opt("disturbance", "value", d.value, V::nonneg)?;
    } else {
        v.opt("disturbance", "value", d.value, V::finite)?;
    }
    v.opt("disturbance", "t0", d.t0, V::nonneg)?;
    v.opt("disturbance", "omega", d.omega, V::nonneg)?;
    if d.kind == DisturbanceKind::None {
        v.not_for("disturbance", "value", &d.value, dk)?;
    }
    if d.kind != DisturbanceKind::Step {
        v.not_for("disturbance", "t0", &d.t0, dk)?;
    }
    if d.kind != DisturbanceKind::Sine {
        v.not_for("disturbance", "omega", &d.omega, dk)?;
    }
    if d.kind != DisturbanceKind::WhiteNoise {
        v.not_for("disturbance", "seed", &d.seed, dk)?;
    }

    v.opt("actuator", "u_max", sc.actuator.u_max, V::pos)?;

    // simulation
    let m = &sc.simulation;
    v.num(
        "simulation",
        "dt",
        m.dt,
        m.dt > 0.0 && m.dt < sc.duration,
        &format!("in (0, duration = {}) s", sc.duration),
    )?;
    let steps = sc.duration / m.dt;
    if steps > 2e9 {
        return Err(v.err(
            "simulation",
            "dt",
            format!(
                "= {}: gives {steps:.3e} steps for duration {}; at most 2e9 are allowed",
                m.dt, sc.duration
            ),
        ));
    }
    if !(1..=10_000).contains(&m.plant_substeps) {
        return Err(v.err(
            "simulation",
            "plant_substeps",
            format!("= {}: must be in 1..=10000", m.plant_substeps),
        ));
    }
    if m.output_every == 0 {
        return Err(v.err(
            "simulation",
            "output_every",
            "= 0: must be >= 1 (keep every n-th step)".into(),
        ));
    }
    if let Some(tail) = m.metrics_tail {
        v.num(
            "simulation",
            "metrics_tail",
            tail,
            tail > 0.0 && tail <= sc.duration,
            &format!("in (0, duration = {}] s", sc.duration),
        )?;
    }
    v.num(
        "simulation",
        "rtol",
        m.rtol,
        m.rtol > 0.0 && m.rtol < 1.0,
        "in (0, 1)",
    )?;
    v.pos("simulation", "atol", m.atol)?;
    v.pos("simulation", "smooth_eps", m.smooth_eps)?;
    v.pos("simulation", "state_bound", m.state_bound)?;
    if m.solver == SolverKind::Adaptive {
        if m.mode != Mode::Continuous {
            return Err(v.err(
                "simulation",
                "solver",
                "= \"adaptive\": needs mode = \"continuous\"".into(),
            ));
        }
        let sn = &sc.sensor;
        if sn.noise_std > 0.0
            || sn.velocity_noise_std > 0.0
            || sn.quantization > 0.0
            || sn.delay_samples > 0
            || sc.disturbance.kind == DisturbanceKind::WhiteNoise
        {
            return Err(v.err(
                "simulation",
                "solver",
                "= \"adaptive\": needs a noise-free, unquantised, undelayed sensor and no \
                 white-noise disturbance (use solver = \"rk4\" for those)"
                    .into(),
            ));
        }
        if sc.controller_kind() != ControllerKind::RsmcNq {
            return Err(v.err(
                "simulation",
                "solver",
                "= \"adaptive\": is available for controller kind = \"rsmc_nq\" only".into(),
            ));
        }
    }
    Ok(())
}

fn validate_controller(v: &V, sc: &Scenario) -> R {
    let c = &sc.controller;
    let t = "controller";
    let kind = sc.controller_kind();
    let kname = match kind {
        ControllerKind::RsmcNq => "rsmc_nq",
        ControllerKind::Smc => "smc",
        ControllerKind::Pid => "pid",
    };
    v.opt(t, "lambda", c.lambda, V::pos)?;
    v.opt(t, "eta", c.eta, V::nonneg)?;
    v.opt(t, "mu", c.mu, V::nonneg)?;
    if let Some(p) = c.p {
        v.num(t, "p", p, p > 0.0 && p < 1.0, "in (0, 1)")?;
    }
    v.opt(t, "width", c.width, V::pos)?;
    v.opt(t, "u_max", c.u_max, V::pos)?;
    v.opt(t, "nominal_j", c.nominal_j, V::pos)?;
    v.opt(t, "nominal_m", c.nominal_m, V::pos)?;
    v.opt(t, "nominal_l", c.nominal_l, V::pos)?;
    v.opt(t, "kp", c.kp, V::nonneg)?;
    v.opt(t, "ki", c.ki, V::nonneg)?;
    v.opt(t, "kd", c.kd, V::nonneg)?;
    v.opt(t, "tau", c.tau, V::pos)?;
    v.opt(t, "kt", c.kt, V::nonneg)?;

    if kind == ControllerKind::Pid {
        v.not_for(t, "lambda", &c.lambda, kname)?;
        v.not_for(t, "reaching", &c.reaching, kname)?;
        v.not_for(t, "eta", &c.eta, kname)?;
        v.not_for(t, "mu", &c.mu, kname)?;
        v.not_for(t, "p", &c.p, kname)?;
        v.not_for(t, "switching", &c.switching, kname)?;
        v.not_for(t, "width", &c.width, kname)?;
    } else {
        for (key, val) in [
            ("kp", c.kp),
            ("ki", c.ki),
            ("kd", c.kd),
            ("tau", c.tau),
            ("kt", c.kt),
        ] {
            v.not_for(t, key, &val, kname)?;
        }
        v.not_for(
            t,
            "derivative_on_measurement",
            &c.derivative_on_measurement,
            kname,
        )?;
        let reaching = c.reaching.unwrap_or(if kind == ControllerKind::Smc {
            ReachingKind::Constant
        } else {
            ReachingKind::Exponential
        });
        if reaching == ReachingKind::Constant {
            v.not_with(t, "mu", &c.mu, "reaching = \"constant\"")?;
        }
        if reaching != ReachingKind::Power {
            v.not_with(t, "p", &c.p, "a reaching law other than \"power\"")?;
        }
        if c.switching == Some(SwitchKind::Sign) {
            v.not_with(t, "width", &c.width, "switching = \"sign\"")?;
        }
    }
    if kind != ControllerKind::Smc {
        v.not_for(t, "nominal_j", &c.nominal_j, kname)?;
        v.not_for(t, "nominal_m", &c.nominal_m, kname)?;
        v.not_for(t, "nominal_l", &c.nominal_l, kname)?;
    }
    if kind != ControllerKind::RsmcNq {
        v.not_for(t, "observer", &c.observer, kname)?;
        v.not_for(t, "rbf", &c.rbf, kname)?;
        return Ok(());
    }

    if let Some(o) = &c.observer {
        let t = "controller.observer";
        // A − K Cᵀ = [[−K1, 1], [−K2, 0]]: characteristic polynomial s² + K1 s + K2,
        // Hurwitz exactly when K1 > 0 and K2 > 0.
        v.num(
            t,
            "k1",
            o.k1,
            o.k1 > 0.0,
            "> 0 (A − K Cᵀ is Hurwitz iff K1 > 0 and K2 > 0)",
        )?;
        v.num(
            t,
            "k2",
            o.k2,
            o.k2 > 0.0,
            "> 0 (A − K Cᵀ is Hurwitz iff K1 > 0 and K2 > 0)",
        )?;
        v.nonneg(t, "d1", o.d1)?;
        v.nonneg(t, "d2", o.d2)?;
        v.pos(t, "f1", o.f1)?;
        v.pos(t, "f2", o.f2)?;
        v.nonneg(t, "kappa1", o.kappa1)?;
        v.nonneg(t, "kappa2", o.kappa2)?;
        v.pos(t, "g_min", o.g_min)?;
        v.pos(t, "robust_eps", o.robust_eps)?;
        v.pos(t, "filter_a", o.filter_a)?;
        v.finite(t, "x_hat0", o.x_hat0[0])?;
        v.finite(t, "x_hat0", o.x_hat0[1])?;
        v.num(
            t,
            "g_hat0",
            o.g_hat0,
            o.g_hat0 >= o.g_min,
            &format!(">= g_min = {}", o.g_min),
        )?;
        v.finite(t, "w1_0", o.w1_0)?;
        if o.robust_switch == SwitchKind::Saturation {
            return Err(v.err(
                t,
                "robust_switch",
                "= \"saturation\": must be \"sign\" or \"tanh\"".into(),
            ));
        }
    }
    if let Some(b) = &c.rbf {
        let t = "controller.rbf";
        if !SUPPORTED_NODES.contains(&b.nodes) {
            return Err(v.err(
                t,
                "nodes",
                format!("= {}: must be one of {SUPPORTED_NODES:?}", b.nodes),
            ));
        }
        v.finite(t, "centre_min", b.centre_min)?;
        v.num(
            t,
            "centre_max",
            b.centre_max,
            b.centre_max > b.centre_min,
            &format!("> centre_min = {}", b.centre_min),
        )?;
        v.pos(t, "b", b.b)?;
    }
    Ok(())
}
