//! `rsmc reproduce`: runs the paper study of `rsmc_sim::paper`, draws Figures 1–7 and renders
//! Table 1 and the report through the templates.

use std::path::Path;

use rsmc_sim::io::output::ResultDir;
use rsmc_sim::io::report::exact;
use rsmc_sim::paper::{Experiment, Report, Study};
use rsmc_sim::{Error, RunResult};

use crate::commands::{run_all, Keep};
use crate::figures::{control_panel, response_panels, series, sliding_panel};
use crate::plot::{figure, Axis, Panel, Style, REF};
use crate::render::{render, Figure};

/// The finished reproduction.
pub struct Reproduction {
    /// The runs.
    pub study: Study,
    /// The report's data.
    pub report: Report,
}

/// Runs every experiment and writes the reproduction into `out`. `None` when interrupted
/// (the manifest lists the runs that were written).
pub fn reproduce(out: &Path, force: bool) -> Result<Option<Reproduction>, Error> {
    let experiments = rsmc_sim::paper::scenarios()?;
    let scenarios: Vec<_> = experiments.iter().map(|(_, s)| s.clone()).collect();
    let mut dir = ResultDir::create(out, force, "reproduce")?;
    let (results, interrupted) = run_all(&scenarios, &mut dir, "reproduce", false, Keep::Rows)?;
    if interrupted {
        dir.finish(true)?;
        return Ok(None);
    }
    let study = Study {
        runs: experiments.iter().map(|(e, _)| *e).zip(results).collect(),
    };
    let bar = crate::progress(2, "report");
    bar.set_message("figures");
    let figs = match paper_figures(&study, out) {
        Ok(f) => f,
        Err(Error::Interrupted) => {
            dir.finish(true)?;
            return Ok(None);
        }
        Err(e) => return Err(e),
    };
    bar.inc(1);

    bar.set_message("tables and report");
    let report = study.report();
    let ctx = minijinja::context! {
        report => minijinja::value::Serde(&report),
        figures => minijinja::value::Serde(&figs),
    };
    dir.write("table1.csv", study.table1_csv().as_bytes())?;
    dir.write("table1.md", render("table1.md", &ctx)?.as_bytes())?;
    dir.write("report.md", render("reproduce.md", &ctx)?.as_bytes())?;
    dir.write("report.html", render("reproduce.html", &ctx)?.as_bytes())?;
    bar.inc(1);
    bar.finish_and_clear();
    let stopped = crate::interrupt::stopped();
    dir.finish(stopped)?;
    if stopped {
        return Ok(None);
    }
    Ok(Some(Reproduction { study, report }))
}

/// Figures 1–7 and Table 1's comparison; a figure whose run did not complete is left out
/// (the report says which runs failed).
fn paper_figures(study: &Study, out: &Path) -> Result<Vec<Figure>, Error> {
    use Experiment::*;
    let step_w = (0.0, 3.0);
    let full = |r: &RunResult| (0.0, r.scenario.duration);
    let mut figs = Vec::new();
    let mut add =
        |stem: &str, caption: String, title: &str, panels: Vec<Panel>| -> Result<(), Error> {
            let svg = figure(&out.join(stem), title, Axis::Time, &panels)?;
            figs.push(Figure::new(stem, caption, &svg));
            Ok(())
        };

    if let Ok(r) = study.run(Step) {
        let q_d = exact(r.scenario.reference.final_value().unwrap_or(f64::NAN));
        let m = exact(r.scenario.plant.model.m);
        add(
            "fig1",
            format!(
                "Figure 1 — response and error of RSMC-NQ-ARBFNN-O, q_d = {q_d} rad (first {} s of \
                 the {}-s run)",
                step_w.1,
                exact(r.scenario.duration)
            ),
            &format!("Fig. 1: step response, q_d = {q_d} rad, m = {m} kg"),
            response_panels(r, step_w),
        )?;
    }
    if let (Ok(step), Ok(sm)) = (study.run(Step), study.run(StepSmooth)) {
        let eps = robust_eps(sm);
        add(
            "fig2",
            format!(
                "Figure 2 — control signal. Top: the paper's sign(ỹ) in the robust term (eq. 9), \
                 chattering at the sample rate; bottom: sign(ỹ) smoothed to tanh(ỹ/{eps}), the \
                 smooth signal of the paper's figure"
            ),
            "Fig. 2: control signal u",
            vec![
                control_panel(step, "u, robust term sign(ỹ)", 0, step_w),
                control_panel(sm, &format!("u, robust term tanh(ỹ/{eps})"), 1, step_w),
            ],
        )?;
    }
    if let Ok(r) = study.run(Step) {
        add(
            "fig3",
            "Figure 3 — sliding surface s (observer coordinates), step case".into(),
            "Fig. 3: sliding surface s",
            vec![sliding_panel(r, step_w)],
        )?;
    }
    if let Ok(sine) = study.run(Sine) {
        add(
            "fig4",
            "Figure 4 — position tracking of the sine reference and its error".into(),
            "Fig. 4: sine tracking, position",
            response_panels(sine, full(sine)),
        )?;
        let w = full(sine);
        add(
            "fig5",
            "Figure 5 — velocity tracking of the sine reference and its error".into(),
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
    }
    let pair = |a: &RunResult, b: &RunResult, base: Option<&RunResult>, label: &str| {
        let (wa, wb) = (step_w, full(b));
        let mut top = vec![series(
            &a.output.trace,
            "q_d",
            |r| r.q_d,
            REF,
            Style::Dashed,
            wa,
        )];
        if let Some(base) = base {
            top.push(series(
                &base.output.trace,
                &format!(
                    "q, m = {} kg, noise-free",
                    exact(base.scenario.plant.model.m)
                ),
                |r| r.q,
                5,
                Style::Faint,
                wa,
            ));
        }
        top.push(series(&a.output.trace, label, |r| r.q, 0, Style::Solid, wa));
        vec![
            Panel {
                title: format!("Step {}", reference_text(&a.scenario.reference)),
                y_label: "q (rad)".into(),
                series: top,
            },
            Panel {
                title: format!("Sine {}", reference_text(&b.scenario.reference)),
                y_label: "q (rad)".into(),
                series: vec![
                    series(&b.output.trace, "q_d", |r| r.q_d, REF, Style::Dashed, wb),
                    series(&b.output.trace, label, |r| r.q, 1, Style::Solid, wb),
                ],
            },
        ]
    };
    if let (Ok(a), Ok(b)) = (study.run(StepM2), study.run(SineM2)) {
        let m = exact(a.scenario.plant.model.m);
        add(
            "fig6",
            format!(
                "Figure 6 — position responses with a payload m = {m} kg (step: first {} s; the \
                 nominal response faint)",
                step_w.1
            ),
            &format!("Fig. 6: payload m = {m} kg"),
            pair(a, b, study.run(Step).ok(), &format!("q, m = {m} kg")),
        )?;
    }
    if let (Ok(a), Ok(b)) = (study.run(StepNoise), study.run(SineNoise)) {
        let noise = exact(a.scenario.sensor.noise_std);
        let mut p7 = pair(a, b, study.run(Step).ok(), "q with sensor noise");
        p7[0].series.insert(
            1,
            series(
                &a.output.trace,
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
                "Figure 7 — position responses with white sensor noise on y (std {noise} rad per \
                 sample; the paper gives no level)"
            ),
            "Fig. 7: white sensor noise",
            p7,
        )?;
    }
    if let (Ok(rsmc), Ok(smc)) = (study.run(Step), study.run(StepSmc)) {
        let both = |f: fn(&rsmc_sim::sim::trace::TraceRow) -> f64| {
            vec![
                series(
                    &rsmc.output.trace,
                    "RSMC-NQ-ARBFNN-O",
                    f,
                    0,
                    Style::Solid,
                    step_w,
                ),
                series(&smc.output.trace, "SMC", f, 1, Style::Solid, step_w),
            ]
        };
        let mut pos = vec![series(
            &rsmc.output.trace,
            "q_d",
            |r| r.q_d,
            REF,
            Style::Dashed,
            step_w,
        )];
        pos.extend(both(|r| r.q));
        add(
            "fig-table1",
            "Table 1's two controllers on the step case: RSMC-NQ-ARBFNN-O and the traditional SMC"
                .into(),
            "Step case: RSMC-NQ-ARBFNN-O vs traditional SMC",
            vec![
                Panel {
                    title: "Position".into(),
                    y_label: "q (rad)".into(),
                    series: pos,
                },
                Panel {
                    title: "Control signal".into(),
                    y_label: "u (N·m)".into(),
                    series: both(|r| r.u),
                },
            ],
        )?;
    }
    Ok(figs)
}

/// ε of the smoothed robust switch tanh(ỹ/ε) of a run, as text.
fn robust_eps(r: &RunResult) -> String {
    match &r.scenario.controller {
        rsmc_sim::scenario::spec::ControllerSpec::RsmcNq(c) => exact(c.observer.robust_eps),
        _ => "—".into(),
    }
}

/// `q_d = 0.1 rad` or `q_d = 1 sin(1 t) rad`, from a reference.
fn reference_text(r: &rsmc_core::Reference<f64>) -> String {
    use rsmc_core::Reference::*;
    match *r {
        Step { amplitude, .. } | QuinticStep { amplitude, .. } => {
            format!("q_d = {} rad", exact(amplitude))
        }
        Sine {
            amplitude, omega, ..
        } => format!("q_d = {} sin({} t) rad", exact(amplitude), exact(omega)),
    }
}
