//! `rsmc reproduce`: the paper's experiments, Table 1 and Figures 1–7, with an honest report.

use std::collections::BTreeMap;
use std::path::Path;

use rsmc_sim::output::ResultDir;
use rsmc_sim::{Error, RunResult, Scenario};

use crate::commands::run_all;
use crate::figures::{control_panel, response_panels, series, sliding_panel};
use crate::plot::{figure, Panel, Style, REF};
use crate::table::{esc, metrics_table, sig, Table};

/// One built-in experiment: a scenario file compiled into the binary.
pub struct Experiment {
    /// The scenario's file name under `scenarios/`.
    pub file: &'static str,
    /// Its text.
    pub toml: &'static str,
}

macro_rules! builtin {
    ($($f:literal),* $(,)?) => {
        [$(Experiment { file: $f, toml: include_str!(concat!("../../../scenarios/", $f)) }),*]
    };
}

/// The experiments of the paper (the same files as `scenarios/paper-*.toml`).
pub const EXPERIMENTS: [Experiment; 9] = builtin!(
    "paper-step.toml",
    "paper-step-smc.toml",
    "paper-step-smooth.toml",
    "paper-sine.toml",
    "paper-step-m2.toml",
    "paper-sine-m2.toml",
    "paper-step-noise.toml",
    "paper-sine-noise.toml",
    "paper-step-adaptive.toml",
);

/// A row of the paper's Table 1.
#[derive(Clone, Copy, Debug, PartialEq)]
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

/// The parsed built-in scenarios.
pub fn scenarios() -> Result<Vec<Scenario>, Error> {
    EXPERIMENTS
        .iter()
        .map(|e| {
            Scenario::from_toml(e.toml, &format!("<built-in scenarios/{}>", e.file))
                .map_err(Error::from)
        })
        .collect()
}

/// The finished reproduction.
pub struct Reproduction {
    /// Runs by scenario name.
    pub runs: BTreeMap<String, RunResult>,
    /// Table 1, paper beside ours, for the terminal.
    pub table1: Table,
    /// The acceptance checks: (statement, passed).
    pub checks: Vec<(String, bool)>,
}

fn rel(ours: f64, paper: f64) -> String {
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

/// `table1.csv` with the columns.
pub fn table1_csv(rsmc: &RunResult, smc: &RunResult) -> String {
    let mut s = String::from(
        "source,controller,rise_s,settling_s,steady_state_error_rad,overshoot_pct,rmse,iae,ise\n",
    );
    let line = |src: &str, ctl: &str, v: [f64; 7]| {
        format!(
            "{src},{ctl},{}\n",
            v.iter()
                .map(|x| format!("{x:e}"))
                .collect::<Vec<_>>()
                .join(",")
        )
    };
    s += &line("paper", "RSMC-NQ-ARBFNN-O", paper_row(&PAPER_RSMC));
    s += &line("paper", "SMC", paper_row(&PAPER_SMC));
    s += &line("rsmc", "RSMC-NQ-ARBFNN-O", ours_row(rsmc));
    s += &line("rsmc", "SMC", ours_row(smc));
    s
}

/// Table 1 with our values, the paper's and the relative difference.
pub fn table1(rsmc: &RunResult, smc: &RunResult) -> Table {
    let names = [
        "rise (s)",
        "settling (s)",
        "ss error (rad)",
        "overshoot (%)",
        "RMSE",
        "IAE",
        "ISE",
    ];
    let mut header = vec!["controller".to_string(), "source".to_string()];
    header.extend(names.iter().map(|s| s.to_string()));
    let mut rows = vec![];
    for (ctl, run, paper) in [
        ("RSMC-NQ-ARBFNN-O", rsmc, &PAPER_RSMC),
        ("SMC", smc, &PAPER_SMC),
    ] {
        let o = ours_row(run);
        let p = paper_row(paper);
        let mut r1 = vec![ctl.to_string(), "paper".to_string()];
        r1.extend(p.iter().map(|x| sig(*x)));
        let mut r2 = vec![ctl.to_string(), "rsmc".to_string()];
        r2.extend(o.iter().map(|x| sig(*x)));
        let mut r3 = vec![ctl.to_string(), "difference".to_string()];
        r3.extend(o.iter().zip(p.iter()).map(|(a, b)| rel(*a, *b)));
        rows.extend([r1, r2, r3]);
    }
    Table { header, rows }
}

fn within(ours: Option<f64>, paper: f64, tol: f64) -> bool {
    ours.is_some_and(|o| ((o - paper) / paper).abs() <= tol)
}

/// The acceptance criteria of the reproduction (issue 3), evaluated on our runs.
pub fn acceptance(rsmc: &RunResult, smc: &RunResult) -> Vec<(String, bool)> {
    let m = &rsmc.output.metrics;
    let s = &smc.output.metrics;
    let f = |v: Option<f64>| v.map(sig).unwrap_or_else(|| "—".into());
    vec![
        (
            format!(
                "RSMC rise time {} s within 10 % of 0.4656 s",
                f(m.rise_time_s)
            ),
            within(m.rise_time_s, PAPER_RSMC.rise_s, 0.10),
        ),
        (
            format!(
                "RSMC settling time {} s within 5 % of 0.7690 s",
                f(m.settling_time_s)
            ),
            within(m.settling_time_s, PAPER_RSMC.settling_s, 0.05),
        ),
        (
            format!("RSMC overshoot {} % below 0.5 %", f(m.overshoot_pct)),
            m.overshoot_pct.is_some_and(|o| o < 0.5),
        ),
        (
            format!(
                "RSMC steady-state error {} rad below 1e-4 rad",
                sig(m.steady_state_error)
            ),
            m.steady_state_error < 1e-4,
        ),
        (
            format!("RSMC IAE {} within 10 % of 0.0222", sig(m.iae)),
            within(Some(m.iae), PAPER_RSMC.iae, 0.10),
        ),
        (
            format!("RSMC ISE {} within 20 % of 0.001124", sig(m.ise)),
            within(Some(m.ise), PAPER_RSMC.ise, 0.20),
        ),
        (
            format!(
                "SMC rise time {} s within 5 % of 0.8742 s",
                f(s.rise_time_s)
            ),
            within(s.rise_time_s, PAPER_SMC.rise_s, 0.05),
        ),
        (
            format!(
                "SMC settling time {} s within 5 % of 1.0953 s",
                f(s.settling_time_s)
            ),
            within(s.settling_time_s, PAPER_SMC.settling_s, 0.05),
        ),
    ]
}

/// Runs every experiment and writes the reproduction into `out`. `None` when interrupted
/// (the manifest lists the runs that were written).
pub fn reproduce(out: &Path, force: bool) -> Result<Option<Reproduction>, Error> {
    let scenarios = scenarios()?;
    let mut dir = ResultDir::create(out, force, "reproduce")?;
    let (results, interrupted) = run_all(&scenarios, &mut dir, "reproduce", false)?;
    if interrupted {
        dir.finish(true)?;
        return Ok(None);
    }
    let runs: BTreeMap<String, RunResult> = results
        .into_iter()
        .map(|r| (r.scenario.name.clone(), r))
        .collect();
    let bar = crate::progress(2, "report");
    bar.set_message("figures");
    let get = |k: &str| {
        runs.get(k)
            .ok_or_else(|| Error::Numerical(format!("experiment {k} missing")))
    };
    let step = get("paper-step")?;
    let smc = get("paper-step-smc")?;
    let figs = paper_figures(&runs, out)?;
    bar.inc(1);

    bar.set_message("tables and report");
    let table = table1(step, smc);
    let checks = acceptance(step, smc);
    dir.write("table1.csv", table1_csv(step, smc).as_bytes())?;
    dir.write(
        "table1.md",
        format!(
            "# Table 1: the paper's values beside rsmc's\n\n{}\nRMSE is over the whole run \
             (see report.md on the paper's RMSE). Step case q_d = 0.1 rad, m = 1 kg, \
             10 s at dt = 1e-4 s.\n",
            table.markdown()
        )
        .as_bytes(),
    )?;
    let md = crate::report::markdown(&runs, &table, &checks, &figs);
    dir.write("report.md", md.as_bytes())?;
    let html = crate::report::html(&runs, &table, &checks, &figs);
    dir.write("report.html", html.as_bytes())?;
    bar.inc(1);
    bar.finish_and_clear();
    dir.finish(false)?;
    Ok(Some(Reproduction {
        runs,
        table1: table,
        checks,
    }))
}

/// A written figure: file stem, caption and the SVG text.
pub struct Figure {
    /// File stem, e.g. `fig1`.
    pub stem: String,
    /// Caption.
    pub caption: String,
    /// SVG text for inlining.
    pub svg: String,
}

fn paper_figures(runs: &BTreeMap<String, RunResult>, out: &Path) -> Result<Vec<Figure>, Error> {
    let r = |k: &str| &runs[k];
    let step_w = (0.0, 3.0);
    let full = |k: &str| (0.0, runs[k].scenario.duration);
    let mut figs = Vec::new();
    let mut add =
        |stem: &str, caption: String, title: &str, panels: Vec<Panel>| -> Result<(), Error> {
            let svg = figure(&out.join(stem), title, "t (s)", &panels)?;
            figs.push(Figure {
                stem: stem.into(),
                caption,
                svg,
            });
            Ok(())
        };

    add(
        "fig1",
        "Figure 1 — response and error of RSMC-NQ-ARBFNN-O, q_d = 0.1 rad (first 3 s of the 10-s run)".into(),
        "Fig. 1: step response, q_d = 0.1 rad, m = 1 kg",
        response_panels(r("paper-step"), step_w),
    )?;
    let sm = r("paper-step-smooth");
    let eps = robust_eps(sm);
    add(
        "fig2",
        format!(
            "Figure 2 — control signal. Top: the paper's sign(ỹ) in the robust term (eq. 9), \
             chattering at the sample rate; bottom: sign(ỹ) smoothed to tanh(ỹ/{eps:e}), the \
             smooth signal of the paper's figure"
        ),
        "Fig. 2: control signal u",
        vec![
            control_panel(r("paper-step"), "u, robust term sign(ỹ)", 0, step_w),
            control_panel(sm, &format!("u, robust term tanh(ỹ/{eps:e})"), 1, step_w),
        ],
    )?;
    add(
        "fig3",
        "Figure 3 — sliding surface s (observer coordinates), step case".into(),
        "Fig. 3: sliding surface s",
        vec![sliding_panel(r("paper-step"), step_w)],
    )?;
    let sine = r("paper-sine");
    add(
        "fig4",
        "Figure 4 — position tracking of q_d = sin(t) and its error".into(),
        "Fig. 4: sine tracking, position",
        response_panels(sine, full("paper-sine")),
    )?;
    let w = full("paper-sine");
    add(
        "fig5",
        "Figure 5 — velocity tracking of dq_d/dt = cos(t) and its error".into(),
        "Fig. 5: sine tracking, velocity",
        vec![
            Panel {
                title: "Velocity".into(),
                y_label: "dq/dt (rad/s)".into(),
                series: vec![
                    series(
                        &sine.output.trace,
                        "dq_d/dt (reference)",
                        |r| r.q_dot_d,
                        REF,
                        Style::Dashed,
                        w,
                    ),
                    series(&sine.output.trace, "dq/dt", |r| r.q_dot, 0, Style::Solid, w),
                ],
            },
            Panel {
                title: "Velocity error".into(),
                y_label: "velocity error (rad/s)".into(),
                series: vec![series(
                    &sine.output.trace,
                    "dq_d/dt − dq/dt",
                    |r| r.q_dot_d - r.q_dot,
                    3,
                    Style::Solid,
                    w,
                )],
            },
        ],
    )?;
    let pair = |a: &str, b: &str, label_a: &str, label_b: &str, wa: (f64, f64), wb: (f64, f64)| {
        vec![
            Panel {
                title: "Step q_d = 0.1 rad".into(),
                y_label: "q (rad)".into(),
                series: vec![
                    series(&r(a).output.trace, "q_d", |r| r.q_d, REF, Style::Dashed, wa),
                    series(
                        &r("paper-step").output.trace,
                        "q, m = 1 kg, noise-free",
                        |r| r.q,
                        5,
                        Style::Faint,
                        wa,
                    ),
                    series(&r(a).output.trace, label_a, |r| r.q, 0, Style::Solid, wa),
                ],
            },
            Panel {
                title: "Sine q_d = sin(t)".into(),
                y_label: "q (rad)".into(),
                series: vec![
                    series(&r(b).output.trace, "q_d", |r| r.q_d, REF, Style::Dashed, wb),
                    series(&r(b).output.trace, label_b, |r| r.q, 1, Style::Solid, wb),
                ],
            },
        ]
    };
    add(
        "fig6",
        "Figure 6 — position responses with a payload m = 2 kg (step: first 3 s; the m = 1 kg response faint)".into(),
        "Fig. 6: payload m = 2 kg",
        pair("paper-step-m2", "paper-sine-m2", "q, m = 2 kg", "q, m = 2 kg", step_w, full("paper-sine-m2")),
    )?;
    let noise = r("paper-step-noise").scenario.sensor.noise_std;
    let mut p7 = pair(
        "paper-step-noise",
        "paper-sine-noise",
        "q with sensor noise",
        "q with sensor noise",
        step_w,
        full("paper-sine-noise"),
    );
    p7[0].series.insert(
        1,
        series(
            &r("paper-step-noise").output.trace,
            "y (measured)",
            |r| r.y,
            2,
            Style::Faint,
            step_w,
        ),
    );
    add(
        "fig7",
        format!(
            "Figure 7 — position responses with white sensor noise on y (std {noise:e} rad per \
             sample; the paper gives no level)"
        ),
        "Fig. 7: white sensor noise",
        p7,
    )?;
    add(
        "fig-table1",
        "Table 1's two controllers on the step case: RSMC-NQ-ARBFNN-O and the traditional SMC"
            .into(),
        "Step case: RSMC-NQ-ARBFNN-O vs traditional SMC",
        vec![
            Panel {
                title: "Position".into(),
                y_label: "q (rad)".into(),
                series: vec![
                    series(
                        &r("paper-step").output.trace,
                        "q_d",
                        |r| r.q_d,
                        REF,
                        Style::Dashed,
                        step_w,
                    ),
                    series(
                        &r("paper-step").output.trace,
                        "RSMC-NQ-ARBFNN-O",
                        |r| r.q,
                        0,
                        Style::Solid,
                        step_w,
                    ),
                    series(
                        &r("paper-step-smc").output.trace,
                        "SMC",
                        |r| r.q,
                        1,
                        Style::Solid,
                        step_w,
                    ),
                ],
            },
            Panel {
                title: "Control signal".into(),
                y_label: "u (N·m)".into(),
                series: vec![
                    series(
                        &r("paper-step").output.trace,
                        "RSMC-NQ-ARBFNN-O",
                        |r| r.u,
                        0,
                        Style::Solid,
                        step_w,
                    ),
                    series(
                        &r("paper-step-smc").output.trace,
                        "SMC",
                        |r| r.u,
                        1,
                        Style::Solid,
                        step_w,
                    ),
                ],
            },
        ],
    )?;
    Ok(figs)
}

/// ε of the smoothed robust switch tanh(ỹ/ε) of a run (NaN without an observer).
pub fn robust_eps(r: &RunResult) -> f64 {
    r.scenario
        .controller
        .observer
        .as_ref()
        .map(|o| o.robust_eps)
        .unwrap_or(f64::NAN)
}

/// All runs' metrics (for the report).
pub fn all_runs_table(runs: &BTreeMap<String, RunResult>) -> Table {
    let order: Vec<&RunResult> = EXPERIMENTS
        .iter()
        .filter_map(|e| {
            runs.values()
                .find(|r| e.toml.contains(&format!("name = \"{}\"", r.scenario.name)))
        })
        .collect();
    metrics_table(&order)
}

/// HTML-escaped `<pre>` of a resolved scenario.
pub fn scenario_pre(r: &RunResult) -> String {
    format!("<pre>{}</pre>", esc(&r.scenario.to_toml()))
}
