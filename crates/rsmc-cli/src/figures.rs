//! The standard figures of a run, and of several runs overlaid.

use std::path::Path;

use rsmc_sim::sim::trace::{Trace, TraceRow};
use rsmc_sim::{Error, RunResult};

use crate::plot::{figure, Axis, Panel, Series, Style, REF};

/// A column of a trace with its time axis.
pub fn col(trace: &Trace, f: impl Fn(&TraceRow) -> f64) -> (Vec<f64>, Vec<f64>) {
    (trace.column(|r| r.t), trace.column(f))
}

/// A series from a trace column, restricted to `window`.
pub fn series(
    trace: &Trace,
    label: &str,
    f: impl Fn(&TraceRow) -> f64,
    color: usize,
    style: Style,
    window: (f64, f64),
) -> Series {
    let (t, y) = col(trace, f);
    Series::new(label, &t, &y, color, style).window(window.0, window.1)
}

/// Response (q with q_d dashed) and error e = q_d − q.
pub fn response_panels(r: &RunResult, window: (f64, f64)) -> Vec<Panel> {
    let tr = &r.output.trace;
    vec![
        Panel {
            title: "Position".into(),
            y_label: "q (rad)".into(),
            series: vec![
                series(tr, "q_d (reference)", |r| r.q_d, REF, Style::Dashed, window),
                series(
                    tr,
                    &format!("q ({})", r.controller),
                    |r| r.q,
                    0,
                    Style::Solid,
                    window,
                ),
            ],
        },
        Panel {
            title: "Tracking error".into(),
            y_label: "e = q_d − q (rad)".into(),
            series: vec![series(tr, "e", |r| r.e, 3, Style::Solid, window)],
        },
    ]
}

/// Control signal u.
pub fn control_panel(r: &RunResult, label: &str, color: usize, window: (f64, f64)) -> Panel {
    Panel {
        title: "Control signal".into(),
        y_label: "u (N·m)".into(),
        series: vec![series(
            &r.output.trace,
            label,
            |r| r.u,
            color,
            Style::Solid,
            window,
        )],
    }
}

/// Sliding variable s.
pub fn sliding_panel(r: &RunResult, window: (f64, f64)) -> Panel {
    Panel {
        title: "Sliding surface s = λe + de/dt (observer coordinates)".into(),
        y_label: "s (rad/s)".into(),
        series: vec![series(
            &r.output.trace,
            "s",
            |r| r.s,
            4,
            Style::Solid,
            window,
        )],
    }
}

/// f vs f̂ and g vs ĝ.
pub fn estimate_panels(r: &RunResult, window: (f64, f64)) -> Vec<Panel> {
    let tr = &r.output.trace;
    vec![
        Panel {
            title: "Drift f(x) and its RBF estimate".into(),
            y_label: "f (rad/s²)".into(),
            series: vec![
                series(tr, "f (true)", |r| r.f, REF, Style::Dashed, window),
                series(
                    tr,
                    "f_hat (RBF, Ŵ1ᵀh)",
                    |r| r.f_hat,
                    1,
                    Style::Solid,
                    window,
                ),
            ],
        },
        Panel {
            title: "Input gain g(x) and its RBF estimate".into(),
            y_label: "g (1/(kg·m²))".into(),
            series: vec![
                series(tr, "g (true)", |r| r.g, REF, Style::Dashed, window),
                series(tr, "ĝ (RBF, Ŵ2ᵀh)", |r| r.g_hat, 2, Style::Solid, window),
            ],
        },
    ]
}

/// The figures `rsmc run` writes into `dir`: response, control, sliding (and estimates for
/// observer-based controllers).
pub fn run_figures(r: &RunResult, dir: &Path) -> Result<Vec<String>, Error> {
    let w = (0.0, r.scenario.duration);
    let name = &r.scenario.name;
    let mut written = Vec::new();
    figure(
        &dir.join("response"),
        &format!("{name}: response"),
        Axis::Time,
        &response_panels(r, w),
    )?;
    written.push("response".to_string());
    figure(
        &dir.join("control"),
        &format!("{name}: control and sliding variable"),
        Axis::Time,
        &[control_panel(r, "u", 0, w), sliding_panel(r, w)],
    )?;
    written.push("control".to_string());
    if r.output.trace.rows.iter().any(|r| r.f_hat.is_finite()) && !crate::interrupt::stopped() {
        figure(
            &dir.join("estimates"),
            &format!("{name}: network estimates"),
            Axis::Time,
            &estimate_panels(r, w),
        )?;
        written.push("estimates".to_string());
    }
    Ok(written)
}

/// Overlaid responses, errors and controls of several runs.
pub fn compare_figure(runs: &[&RunResult], stem: &Path) -> Result<String, Error> {
    let dur = runs.iter().map(|r| r.scenario.duration).fold(0.0, f64::max);
    let w = (0.0, dur);
    let mut pos = vec![];
    let mut err = vec![];
    let mut ctl = vec![];
    if let Some(first) = runs.first() {
        pos.push(series(
            &first.output.trace,
            "q_d",
            |r| r.q_d,
            REF,
            Style::Dashed,
            w,
        ));
    }
    for (i, r) in runs.iter().enumerate() {
        let label = format!("{} ({})", r.scenario.name, r.controller);
        pos.push(series(&r.output.trace, &label, |r| r.q, i, Style::Solid, w));
        err.push(series(&r.output.trace, &label, |r| r.e, i, Style::Solid, w));
        ctl.push(series(&r.output.trace, &label, |r| r.u, i, Style::Solid, w));
    }
    figure(
        stem,
        "Comparison",
        Axis::Time,
        &[
            Panel {
                title: "Position".into(),
                y_label: "q (rad)".into(),
                series: pos,
            },
            Panel {
                title: "Tracking error".into(),
                y_label: "e = q_d − q (rad)".into(),
                series: err,
            },
            Panel {
                title: "Control signal".into(),
                y_label: "u (N·m)".into(),
                series: ctl,
            },
        ],
    )
}
