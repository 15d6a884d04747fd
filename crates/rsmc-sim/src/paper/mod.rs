//! The paper study as a library: the experiments of Tan, Tien & Tung (the scenario files
//! `scenarios/paper-*.toml`, compiled in), the values the paper publishes, the acceptance
//! checks, Table 1 and the findings — every number in their prose computed from the
//! scenarios and the runs. Renderers (the CLI's templates, a notebook) only lay it out.

use std::collections::BTreeMap;

use serde::Serialize;

use crate::io::report::{csv_text, exact, metrics_table, num, sig, Check, Finding, Table};
use crate::scenario::spec::ControllerSpec;
use crate::{Error, RunResult, Scenario};

/// The experiments, in the order they run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
pub enum Experiment {
    /// Step q_d = 0.1 rad, m = 1 kg: Figures 1–3, Table 1's first row.
    Step,
    /// The traditional SMC on the same step: Table 1's second row.
    StepSmc,
    /// The step with the robust switch smoothed (Figure 2's smooth u).
    StepSmooth,
    /// Sine tracking q_d = sin(t): Figures 4–5.
    Sine,
    /// The step with a payload m = 2 kg: Figure 6.
    StepM2,
    /// The sine with m = 2 kg: Figure 6.
    SineM2,
    /// The step with white sensor noise: Figure 7.
    StepNoise,
    /// The sine with white sensor noise: Figure 7.
    SineNoise,
    /// The step solved by the adaptive DOP853 oracle.
    StepAdaptive,
}

macro_rules! experiments {
    ($($v:ident => $f:literal),+ $(,)?) => {
        impl Experiment {
            /// Every experiment, in run order.
            pub const ALL: &'static [Experiment] = &[$(Experiment::$v),+];
            /// The scenario file's name under `scenarios/`.
            pub fn file(self) -> &'static str {
                match self { $(Experiment::$v => $f),+ }
            }
            /// The scenario file's text (a built-in, [`crate::scenario::builtin`]).
            pub fn toml(self) -> &'static str {
                crate::scenario::builtin::text(self.file().trim_end_matches(".toml"))
                    .expect("every experiment is a built-in scenario")
            }
        }
    };
}

experiments!(
    Step => "paper-step.toml",
    StepSmc => "paper-step-smc.toml",
    StepSmooth => "paper-step-smooth.toml",
    Sine => "paper-sine.toml",
    StepM2 => "paper-step-m2.toml",
    SineM2 => "paper-sine-m2.toml",
    StepNoise => "paper-step-noise.toml",
    SineNoise => "paper-sine-noise.toml",
    StepAdaptive => "paper-step-adaptive.toml",
);

impl Experiment {
    /// The parsed scenario.
    pub fn scenario(self) -> Result<Scenario, Error> {
        Scenario::from_toml(
            self.toml(),
            &format!("<built-in scenarios/{}>", self.file()),
        )
        .map_err(Error::from)
    }
}

/// Every experiment with its scenario.
pub fn scenarios() -> Result<Vec<(Experiment, Scenario)>, Error> {
    Experiment::ALL
        .iter()
        .map(|&e| Ok((e, e.scenario()?)))
        .collect()
}

/// A row of the paper's Table 1.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Published {
    /// Settling time (s).
    pub settling_s: f64,
    /// Rise time (s).
    pub rise_s: f64,
    /// Steady-state error (rad).
    pub sse: f64,
    /// Overshoot (%).
    pub overshoot_pct: f64,
    /// RMSE as published.
    pub rmse: f64,
    /// IAE.
    pub iae: f64,
    /// ISE.
    pub ise: f64,
}

/// Table 1, row RSMC-NQ-ARBFNN-O.
pub const PAPER_RSMC: Published = Published {
    settling_s: 0.7690,
    rise_s: 0.4656,
    sse: 0.0,
    overshoot_pct: 0.0,
    rmse: 1.7549e-06,
    iae: 0.0222,
    ise: 0.001124,
};

/// Table 1, row SMC.
pub const PAPER_SMC: Published = Published {
    settling_s: 1.0953,
    rise_s: 0.8742,
    sse: 0.0,
    overshoot_pct: 0.0,
    rmse: 6.772e-06,
    iae: 0.0464,
    ise: 0.00573,
};

/// The paper's rise time with m = 2 kg (section 3, Figure 6).
pub const PAPER_M2_RISE_S: f64 = 0.8001;
/// The paper's settling time with m = 2 kg.
pub const PAPER_M2_SETTLING_S: f64 = 1.2808;

/// The runs of the reproduction, by experiment. A run that is missing (interrupted before
/// it) or failed leaves the parts of the report that need it saying so.
#[derive(Clone, Debug, Default)]
pub struct Study {
    /// The runs that exist.
    pub runs: BTreeMap<Experiment, RunResult>,
}

/// A part of the report needs a run that did not complete.
#[derive(Clone, Debug, PartialEq)]
pub struct Missing(pub Experiment);

impl Study {
    /// The completed run of `e`.
    pub fn run(&self, e: Experiment) -> Result<&RunResult, Missing> {
        self.runs
            .get(&e)
            .filter(|r| r.completed())
            .ok_or(Missing(e))
    }

    /// The runs that exist, in experiment order.
    pub fn all(&self) -> Vec<&RunResult> {
        self.runs.values().collect()
    }

    /// Runs that failed, with their notes.
    pub fn failures(&self) -> Vec<String> {
        self.runs
            .values()
            .filter(|r| !r.completed())
            .map(|r| format!("{}: {}", r.scenario.name, r.notes.join("; ")))
            .collect()
    }

    fn missing_text(&self, m: &Missing) -> String {
        let why = match self.runs.get(&m.0) {
            Some(r) => format!("it did not complete ({})", r.status_word()),
            None => "it was not run".into(),
        };
        format!(
            "Not available: this finding needs the run of `scenarios/{}`, and {why}.",
            m.0.file()
        )
    }
}

fn ours_row(r: &RunResult) -> [f64; 7] {
    let m = &r.output.metrics;
    [
        m.rise_time_s.unwrap_or(f64::NAN),
        m.settling_time_s.unwrap_or(f64::NAN),
        m.steady_state_error,
        m.overshoot_pct.unwrap_or(f64::NAN),
        m.rmse,
        m.iae,
        m.ise,
    ]
}

fn paper_row(p: &Published) -> [f64; 7] {
    [
        p.rise_s,
        p.settling_s,
        p.sse,
        p.overshoot_pct,
        p.rmse,
        p.iae,
        p.ise,
    ]
}

fn rel(ours: f64, paper: f64) -> String {
    if !ours.is_finite() {
        return "—".into();
    }
    if paper == 0.0 {
        if ours == 0.0 {
            "0".into()
        } else {
            "n/a (paper: 0)".into()
        }
    } else {
        let ratio = ours / paper;
        if !(0.1..=10.0).contains(&ratio) {
            format!("×{}", sig(ratio))
        } else {
            format!("{:+.1} %", 100.0 * (ours - paper) / paper)
        }
    }
}

fn pct(a: f64, b: f64) -> String {
    format!("{:+.2} %", 100.0 * (a - b) / b)
}

fn opt(v: Option<f64>) -> String {
    num(v)
}

/// Table 1's columns.
const TABLE1_COLUMNS: [&str; 7] = [
    "rise (s)",
    "settling (s)",
    "ss error (rad)",
    "overshoot (%)",
    "RMSE",
    "IAE",
    "ISE",
];

impl Study {
    fn table1_rows(&self) -> Vec<(&'static str, &'static Published, Option<&RunResult>)> {
        vec![
            (
                "RSMC-NQ-ARBFNN-O",
                &PAPER_RSMC,
                self.run(Experiment::Step).ok(),
            ),
            ("SMC", &PAPER_SMC, self.run(Experiment::StepSmc).ok()),
        ]
    }

    /// Table 1: the paper's values, ours and the relative difference.
    pub fn table1(&self) -> Table {
        let mut header = vec!["controller".to_string(), "source".to_string()];
        header.extend(TABLE1_COLUMNS.iter().map(|s| s.to_string()));
        let mut rows = vec![];
        for (ctl, paper, run) in self.table1_rows() {
            let p = paper_row(paper);
            let o = run.map(ours_row).unwrap_or([f64::NAN; 7]);
            let mut r1 = vec![ctl.to_string(), "paper".to_string()];
            r1.extend(p.iter().map(|x| sig(*x)));
            let mut r2 = vec![ctl.to_string(), "rsmc".to_string()];
            r2.extend(o.iter().map(|x| num(Some(*x))));
            let mut r3 = vec![ctl.to_string(), "difference".to_string()];
            r3.extend(o.iter().zip(p.iter()).map(|(a, b)| rel(*a, *b)));
            rows.extend([r1, r2, r3]);
        }
        Table { header, rows }
    }

    /// `table1.csv`: the paper's rows and ours, full precision (ours empty for a run that
    /// did not complete).
    pub fn table1_csv(&self) -> String {
        let header = [
            "source",
            "controller",
            "rise_s",
            "settling_s",
            "steady_state_error_rad",
            "overshoot_pct",
            "rmse",
            "iae",
            "ise",
        ];
        let line = |src: &str, ctl: &str, v: [f64; 7]| {
            let mut row = vec![src.to_string(), ctl.to_string()];
            row.extend(v.iter().map(|x| {
                if x.is_finite() {
                    format!("{x:e}")
                } else {
                    String::new()
                }
            }));
            row
        };
        let mut rows = vec![];
        for (ctl, paper, _) in self.table1_rows() {
            rows.push(line("paper", ctl, paper_row(paper)));
        }
        for (ctl, _, run) in self.table1_rows() {
            rows.push(line(
                "rsmc",
                ctl,
                run.map(ours_row).unwrap_or([f64::NAN; 7]),
            ));
        }
        csv_text(&header, &rows)
    }

    /// The note under Table 1, from the step scenario.
    pub fn table1_note(&self) -> String {
        let mut s =
            String::from("RMSE here is over the whole run; see the findings on the paper's RMSE.");
        if let Ok(r) = self.run(Experiment::Step) {
            let sc = &r.scenario;
            s += &format!(
                " Step case q_d = {} rad, m = {} kg, {} s at dt = {} s.",
                exact(sc.reference.final_value().unwrap_or(f64::NAN)),
                exact(sc.plant.model.m),
                exact(sc.duration),
                exact(sc.simulation.dt)
            );
        }
        s
    }

    /// The acceptance criteria of the reproduction, evaluated on the runs.
    pub fn acceptance(&self) -> Vec<Check> {
        fn within(ours: Option<f64>, paper: f64, tol: f64) -> bool {
            ours.is_some_and(|o| ((o - paper) / paper).abs() <= tol)
        }
        let m = self.run(Experiment::Step).ok().map(|r| r.output.metrics);
        let s = self.run(Experiment::StepSmc).ok().map(|r| r.output.metrics);
        let get = |x: &Option<crate::Metrics>, f: fn(&crate::Metrics) -> Option<f64>| {
            x.as_ref().and_then(f)
        };
        let rise = get(&m, |m| m.rise_time_s);
        let settle = get(&m, |m| m.settling_time_s);
        let over = get(&m, |m| m.overshoot_pct);
        let sse = get(&m, |m| Some(m.steady_state_error));
        let iae = get(&m, |m| Some(m.iae));
        let ise = get(&m, |m| Some(m.ise));
        let s_rise = get(&s, |m| m.rise_time_s);
        let s_settle = get(&s, |m| m.settling_time_s);
        let c = |text: String, passed: bool| Check { text, passed };
        vec![
            c(
                format!(
                    "RSMC rise time {} s within 10 % of {} s",
                    opt(rise),
                    exact(PAPER_RSMC.rise_s)
                ),
                within(rise, PAPER_RSMC.rise_s, 0.10),
            ),
            c(
                format!(
                    "RSMC settling time {} s within 5 % of {} s",
                    opt(settle),
                    exact(PAPER_RSMC.settling_s)
                ),
                within(settle, PAPER_RSMC.settling_s, 0.05),
            ),
            c(
                format!("RSMC overshoot {} % below 0.5 %", opt(over)),
                over.is_some_and(|o| o < 0.5),
            ),
            c(
                format!("RSMC steady-state error {} rad below 1e-4 rad", opt(sse)),
                sse.is_some_and(|e| e < 1e-4),
            ),
            c(
                format!(
                    "RSMC IAE {} within 10 % of {}",
                    opt(iae),
                    exact(PAPER_RSMC.iae)
                ),
                within(iae, PAPER_RSMC.iae, 0.10),
            ),
            c(
                format!(
                    "RSMC ISE {} within 20 % of {}",
                    opt(ise),
                    exact(PAPER_RSMC.ise)
                ),
                within(ise, PAPER_RSMC.ise, 0.20),
            ),
            c(
                format!(
                    "SMC rise time {} s within 5 % of {} s",
                    opt(s_rise),
                    exact(PAPER_SMC.rise_s)
                ),
                within(s_rise, PAPER_SMC.rise_s, 0.05),
            ),
            c(
                format!(
                    "SMC settling time {} s within 5 % of {} s",
                    opt(s_settle),
                    exact(PAPER_SMC.settling_s)
                ),
                within(s_settle, PAPER_SMC.settling_s, 0.05),
            ),
        ]
    }

    /// The metrics of every run, in experiment order.
    pub fn all_runs_table(&self) -> Table {
        metrics_table(&self.all())
    }

    /// "Where it matches and why it differs": one finding per topic. A finding whose run
    /// did not complete says so instead.
    pub fn findings(&self) -> Vec<Finding> {
        type F = fn(&Study) -> Result<Vec<String>, Missing>;
        let topics: [(&str, F); 8] = [
            ("What matches", Study::f_matches),
            ("The paper's RMSE fits no single definition", Study::f_rmse),
            (
                "The paper's SMC row breaks ISE ≤ max|e|·IAE",
                Study::f_smc_bound,
            ),
            (
                "The payload case (m = 2 kg) is faster here than in the paper",
                Study::f_payload,
            ),
            (
                "Chattering: the smooth control signal needs a smoothed robust switch",
                Study::f_chattering,
            ),
            (
                "Sine tracking: small errors, but the network does not learn f or g",
                Study::f_sine,
            ),
            ("Sensor noise: the level is ours", Study::f_noise),
            ("An independent solver agrees", Study::f_solver),
        ];
        topics
            .iter()
            .map(|(title, f)| Finding {
                title: title.to_string(),
                paragraphs: f(self).unwrap_or_else(|m| vec![self.missing_text(&m)]),
            })
            .collect()
    }
}

/// λ, μ and η of a sliding-mode controller.
fn sliding(sc: &Scenario) -> (f64, f64, f64) {
    use rsmc_core::ReachingLaw;
    let (lambda, law) = match &sc.controller {
        ControllerSpec::RsmcNq(c) => (c.lambda, c.reaching),
        ControllerSpec::Smc(c) => (c.lambda, c.reaching),
        ControllerSpec::Pid(_) => (f64::NAN, ReachingLaw::Constant { eta: f64::NAN }),
    };
    let (eta, mu) = match law {
        ReachingLaw::Constant { eta } => (eta, f64::NAN),
        ReachingLaw::Exponential { eta, mu } | ReachingLaw::Power { eta, mu, .. } => (eta, mu),
    };
    (lambda, mu, eta)
}

fn observer(sc: &Scenario) -> Option<&crate::scenario::spec::ObserverSpec> {
    match &sc.controller {
        ControllerSpec::RsmcNq(c) => Some(&c.observer),
        _ => None,
    }
}

fn step_height(sc: &Scenario) -> f64 {
    sc.reference.final_value().unwrap_or(f64::NAN)
}

fn floor_pct(r: &RunResult) -> f64 {
    let c = &r.output.counters;
    100.0 * c.g_floor_steps as f64 / c.steps.max(1) as f64
}

/// RMS over the trace rows with `t ≥ from` of `f` ([`crate::sim::trace::Trace::rms_from`];
/// 0 for no value, which the paper's runs, all with a network, never give).
fn rms_from(r: &RunResult, from: f64, f: impl Fn(&crate::sim::trace::TraceRow) -> f64) -> f64 {
    r.output.trace.rms_from(from, f).unwrap_or(0.0)
}

impl Study {
    fn f_matches(&self) -> Result<Vec<String>, Missing> {
        let step = self.run(Experiment::Step)?;
        let smc = self.run(Experiment::StepSmc)?;
        let m = &step.output.metrics;
        let s = &smc.output.metrics;
        let (lambda, mu, _) = sliding(&step.scenario);
        let (_, _, k) = sliding(&smc.scenario);
        let band = 0.02;
        Ok(vec![format!(
            "With the paper's gains and docs/model.md's defaults for what the paper leaves out, \
             the step case reproduces the published rise time ({} s vs {} s, {}), settling time \
             ({} s vs {} s, {}), zero overshoot, IAE ({} vs {}, {}) and ISE ({} vs {}, {}). The \
             traditional SMC (the model-based reading of docs/model.md §3, k = {}) reproduces \
             the published rise ({} s vs {} s) and settling ({} s vs {} s). These timings are \
             set by the design itself: in observer coordinates ṡ = −η tanh(s/α) − μ s holds \
             exactly (a test checks it), so s decays at the rate μ = {} and e follows through \
             λ = {}; ln(1/{})/μ ≈ {} s is the {} % settling time such a response must have.",
            opt(m.rise_time_s),
            exact(PAPER_RSMC.rise_s),
            pct(m.rise_time_s.unwrap_or(f64::NAN), PAPER_RSMC.rise_s),
            opt(m.settling_time_s),
            exact(PAPER_RSMC.settling_s),
            pct(m.settling_time_s.unwrap_or(f64::NAN), PAPER_RSMC.settling_s),
            sig(m.iae),
            exact(PAPER_RSMC.iae),
            pct(m.iae, PAPER_RSMC.iae),
            sig(m.ise),
            exact(PAPER_RSMC.ise),
            pct(m.ise, PAPER_RSMC.ise),
            exact(k),
            opt(s.rise_time_s),
            exact(PAPER_SMC.rise_s),
            opt(s.settling_time_s),
            exact(PAPER_SMC.settling_s),
            exact(mu),
            exact(lambda),
            exact(band),
            sig((1.0 / band).ln() / mu),
            exact(100.0 * band),
        )])
    }

    fn f_rmse(&self) -> Result<Vec<String>, Missing> {
        let step = self.run(Experiment::Step)?;
        let smc = self.run(Experiment::StepSmc)?;
        let m = &step.output.metrics;
        let duration = step.scenario.duration;
        let implied = (PAPER_RSMC.ise / duration).sqrt();
        Ok(vec![format!(
            "Table 1 gives RMSE = {} together with ISE = {}. Over a {}-s run the ISE alone \
             implies a time-averaged RMSE of sqrt(ISE/T) = {} rad, {}× the published value; our \
             whole-run RMSE is {} rad. A value of order 1e-6 is what a steady-state window \
             gives: our RMSE over the last {} s is {} rad (RSMC) and {} rad (SMC). table1.csv \
             carries the whole-run RMSE; metrics.json of every run carries both, labelled \
             `rmse` and `rmse_tail`.",
            exact(PAPER_RSMC.rmse),
            exact(PAPER_RSMC.ise),
            exact(duration),
            sig(implied),
            sig(implied / PAPER_RSMC.rmse),
            sig(m.rmse),
            sig(m.tail_window_s),
            sig(m.rmse_tail),
            sig(smc.output.metrics.rmse_tail),
        )])
    }

    fn f_smc_bound(&self) -> Result<Vec<String>, Missing> {
        let smc = self.run(Experiment::StepSmc)?;
        let s = &smc.output.metrics;
        let a = step_height(&smc.scenario);
        Ok(vec![format!(
            "For a step response from rest that does not overshoot, |e| ≤ {a} rad throughout, \
             so ISE = ∫e² ≤ max|e|·∫|e| = {a}·IAE. The paper's SMC row has IAE = {}, hence \
             ISE ≤ {} — but it reports ISE = {}. No response can have both numbers. Our SMC run \
             obeys the bound (ISE {} ≤ {a}·IAE = {}); its IAE is {} ({} from the paper) and its \
             ISE {} ({}). We did not tune the baseline towards the inconsistent pair; k = {} was \
             chosen for the rise and settling times, which are consistent.",
            exact(PAPER_SMC.iae),
            sig(a * PAPER_SMC.iae),
            exact(PAPER_SMC.ise),
            sig(s.ise),
            sig(a * s.iae),
            sig(s.iae),
            pct(s.iae, PAPER_SMC.iae),
            sig(s.ise),
            pct(s.ise, PAPER_SMC.ise),
            exact(sliding(&smc.scenario).2),
            a = exact(a),
        )])
    }

    fn f_payload(&self) -> Result<Vec<String>, Missing> {
        let step = self.run(Experiment::Step)?;
        let m2 = self.run(Experiment::StepM2)?;
        let mm = &m2.output.metrics;
        Ok(vec![format!(
            "The paper reports a rise time of {} s and a settling time of {} s with m = {} kg. \
             Ours are {} s and {} s ({} and {}): the settling time agrees, the rise time does \
             not. The closed-form identity ṡ = −η tanh(s/α) − μ s does not depend on m: the \
             observer absorbs the heavier gravity term through ỹ, K1, K2 and the robust term, \
             and the law cancels it, so the rise time cannot double unless something the paper \
             does not state limits u (the paper mentions a bound |u| ≤ u_d but gives no value) \
             or the payload also changes J. Our settling time does grow ({} s vs {} s with \
             m = {} kg): the larger gravity term lengthens the observer's transient. We report \
             the discrepancy rather than add an unstated torque limit to match it.",
            exact(PAPER_M2_RISE_S),
            exact(PAPER_M2_SETTLING_S),
            exact(m2.scenario.plant.model.m),
            opt(mm.rise_time_s),
            opt(mm.settling_time_s),
            pct(mm.rise_time_s.unwrap_or(f64::NAN), PAPER_M2_RISE_S),
            pct(mm.settling_time_s.unwrap_or(f64::NAN), PAPER_M2_SETTLING_S),
            opt(mm.settling_time_s),
            opt(step.output.metrics.settling_time_s),
            exact(step.scenario.plant.model.m),
        )])
    }

    fn f_chattering(&self) -> Result<Vec<String>, Missing> {
        let step = self.run(Experiment::Step)?;
        let smooth = self.run(Experiment::StepSmooth)?;
        let m = &step.output.metrics;
        let sm = &smooth.output.metrics;
        let eps = observer(&smooth.scenario)
            .map(|o| o.robust_eps)
            .unwrap_or(f64::NAN);
        Ok(vec![format!(
            "With the paper's robust term v = −D sign(ỹ) (eq. 9) the control law carries \
             ±(D1 + D2)/ĝ switching at the sample rate: total variation of u {} N·m/s, max |u| \
             {} N·m (Figure 2, top). The paper's Figure 2 is smooth. Replacing sign(ỹ) by \
             tanh(ỹ/{}) in observer and law gives a smooth u (total variation {} N·m/s, Figure \
             2, bottom) at a price in the response: rise {} s, settling {} s, steady-state \
             error {} rad. Both runs are in the report; Table 1 uses the paper's sign.",
            sig(m.u_total_variation_per_s),
            sig(m.max_abs_u),
            exact(eps),
            sig(sm.u_total_variation_per_s),
            opt(sm.rise_time_s),
            opt(sm.settling_time_s),
            sig(sm.steady_state_error),
        )])
    }

    fn f_sine(&self) -> Result<Vec<String>, Missing> {
        let sine = self.run(Experiment::Sine)?;
        let sine_m2 = self.run(Experiment::SineM2)?;
        let m = &sine.output.metrics;
        let sc = &sine.scenario;
        let half = sc.duration / 2.0;
        let f_err = rms_from(sine, half, |r| r.f - r.f_hat);
        let f_rms = rms_from(sine, half, |r| r.f);
        let y_tilde = rms_from(sine, half, |r| r.y_tilde);
        let g_true = 1.0 / sc.plant.model.j;
        let o = observer(sc);
        let g_min = o.map(|o| o.g_min).unwrap_or(f64::NAN);
        let (k1, k2) = o.map(|o| (o.k1, o.k2)).unwrap_or((f64::NAN, f64::NAN));
        Ok(vec![format!(
            "q_d = sin(t) is tracked with a whole-run RMSE of {} rad and {} rad over the last {} \
             s (Figures 4–5). The adaptation law of Ŵ2 (eq. 10) is driven by ỹ·u, which is tiny \
             and sign-changing once the observer has converged, while the e-modification \
             leakage pulls Ŵ2 to zero: ĝ sits at its floor g_min = {} (held there by the \
             projection) in {:.1} % of the updates (m = {} kg: {:.1} %), against a true \
             g = 1/J = {}, so the law divides by a gain {}× too small, which amplifies the \
             switching term (max |u| {} N·m). Nor does f̂ learn f: over the second half of the \
             run the RMS of f − f̂ is {} rad/s² against an RMS of f of {} rad/s², because the \
             adaptation is driven by ỹ, which the high-gain observer (K1 = {}, K2 = {}) and the \
             robust term keep at an RMS of {} rad. The tracking comes from the observer's \
             injection and the robust term, not from the network. The paper shows neither f̂ \
             nor ĝ; rsmc plots both (`rsmc run scenarios/paper-sine.toml`, estimates.png) and \
             counts the floor in every metrics.json.",
            sig(m.rmse),
            sig(m.rmse_tail),
            sig(m.tail_window_s),
            exact(g_min),
            floor_pct(sine),
            exact(sine_m2.scenario.plant.model.m),
            floor_pct(sine_m2),
            exact(g_true),
            exact((g_true / g_min * 100.0).round() / 100.0),
            sig(m.max_abs_u),
            sig(f_err),
            sig(f_rms),
            exact(k1),
            exact(k2),
            sig(y_tilde),
        )])
    }

    fn f_noise(&self) -> Result<Vec<String>, Missing> {
        let noise = self.run(Experiment::StepNoise)?;
        let sine_noise = self.run(Experiment::SineNoise)?;
        let sc = &noise.scenario;
        let o = observer(sc);
        let (k1, k2) = o.map(|o| (o.k1, o.k2)).unwrap_or((f64::NAN, f64::NAN));
        let sm = &sine_noise.output.metrics;
        Ok(vec![format!(
            "Figure 7 gives no noise level. We add white noise of std {} rad to every {}-s \
             sample of y (seed {}): the step case then settles in {} s with a steady-state \
             error of {} rad and the sine case tracks with an RMSE of {} rad over the last {} \
             s. The observer's high gains (K1 = {}, K2 = {}) pass the noise into x̂ and u.",
            exact(sc.sensor.noise_std),
            exact(sc.simulation.dt),
            sc.sensor.seed,
            opt(noise.output.metrics.settling_time_s),
            sig(noise.output.metrics.steady_state_error),
            sig(sm.rmse_tail),
            sig(sm.tail_window_s),
            exact(k1),
            exact(k2),
        )])
    }

    fn f_solver(&self) -> Result<Vec<String>, Missing> {
        let step = self.run(Experiment::Step)?;
        let ad = self.run(Experiment::StepAdaptive)?;
        let m = &step.output.metrics;
        let a = &ad.output.metrics;
        let s = &ad.scenario.simulation;
        Ok(vec![format!(
            "The same step case solved by the adaptive DOP853 of the `differential-equations` \
             crate (rtol {}, sign(ỹ) → tanh(ỹ/{}), u continuous) gives rise {} s ({} from our \
             RK4), settling {} s ({}), IAE {} ({}), ISE {} ({}). The residual difference is the \
             zero-order hold of u over {} s and the smoothed switch.",
            exact(s.rtol),
            exact(s.smooth_eps),
            opt(a.rise_time_s),
            pct(
                a.rise_time_s.unwrap_or(f64::NAN),
                m.rise_time_s.unwrap_or(f64::NAN)
            ),
            opt(a.settling_time_s),
            pct(
                a.settling_time_s.unwrap_or(f64::NAN),
                m.settling_time_s.unwrap_or(f64::NAN)
            ),
            sig(a.iae),
            pct(a.iae, m.iae),
            sig(a.ise),
            pct(a.ise, m.ise),
            exact(step.scenario.simulation.dt),
        )])
    }
}

/// A run's notes, for the report.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RunNotes {
    /// Scenario name.
    pub name: String,
    /// Its notes joined.
    pub notes: String,
}

/// A scenario as run, for the report's appendix.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ScenarioText {
    /// Scenario name.
    pub name: String,
    /// The file it came from.
    pub file: String,
    /// Its resolved TOML.
    pub toml: String,
}

/// Everything the reproduction report shows, but the figures (which the renderer draws).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Report {
    /// Title.
    pub title: String,
    /// Table 1.
    pub table1: Table,
    /// The note under Table 1.
    pub table1_note: String,
    /// Acceptance checks.
    pub checks: Vec<Check>,
    /// Runs that failed.
    pub failures: Vec<String>,
    /// The findings.
    pub findings: Vec<Finding>,
    /// Every run's metrics.
    pub all_runs: Table,
    /// Every run's notes.
    pub notes: Vec<RunNotes>,
    /// Every run's resolved scenario.
    pub scenarios: Vec<ScenarioText>,
}

impl Study {
    /// The report's data.
    pub fn report(&self) -> Report {
        Report {
            title: "rsmc: reproduction of Tan, Tien & Tung, RSMC-NQ-ARBFNN-O".into(),
            table1: self.table1(),
            table1_note: self.table1_note(),
            checks: self.acceptance(),
            failures: self.failures(),
            findings: self.findings(),
            all_runs: self.all_runs_table(),
            notes: self
                .runs
                .values()
                .filter(|r| !r.notes.is_empty())
                .map(|r| RunNotes {
                    name: r.scenario.name.clone(),
                    notes: r.notes.join("; "),
                })
                .collect(),
            scenarios: self
                .runs
                .iter()
                .map(|(e, r)| ScenarioText {
                    name: r.scenario.name.clone(),
                    file: e.file().to_string(),
                    toml: r.scenario.to_toml(),
                })
                .collect(),
        }
    }
}
