//! `rsmc sweep` and `rsmc tune`: grids and optimisation over parameter paths, with their
//! tables and figures.
//!
//! A sweep directory holds `sweep.toml` (as run), `points.csv` (one row per point),
//! `summary.md` (a table per metric) and the figures: line plots for one axis (a line per
//! case), heat-maps for two (one per metric and case). A tuning directory holds `tune.toml`,
//! `history.csv` (every evaluation), `best.toml` (a runnable scenario), `convergence.svg/.png`
//! and `summary.md` (the tuned against the initial parameters on the tuning plants, the
//! comparison scenarios and the held-out set). Ctrl-C keeps what finished: the points run so
//! far (in `parts/`, one file per chunk, which the same command resumes from), or the best
//! candidate so far with its history.

use std::path::Path;

use rsmc_sim::io::output::ResultDir;
use rsmc_sim::io::report::{exact, sig, Table};
use rsmc_sim::studies::sweep::Sweep;
use rsmc_sim::studies::tune::{self, Eval, Tuning};
use rsmc_sim::Error;

use crate::plot::{figure, heatmap, Axis, Heatmap, Panel, Series, Style};
use crate::render::markdown_table;

/// What a study command did.
pub struct StudyOutcome {
    /// One line for the terminal.
    pub summary: String,
    /// Stopped on Ctrl-C / SIGTERM.
    pub interrupted: bool,
}

fn toml_text<T: serde::Serialize>(v: &T, name: &str) -> Result<String, Error> {
    toml::to_string(v).map_err(|e| Error::internal(name, e))
}

/// An axis's values as tables and figures show them (4 significant digits; CSV keeps every one).
fn shown(a: &rsmc_sim::studies::sweep::Axis) -> Vec<String> {
    a.values
        .iter()
        .zip(a.labels())
        .map(|(v, l)| match v {
            rsmc_sim::Value::Float(x) => sig(*x),
            _ => l,
        })
        .collect()
}

fn cell(x: f64) -> String {
    if x.is_nan() {
        "—".into()
    } else {
        sig(x)
    }
}

/// `rsmc sweep FILE --out DIR`. Every finished chunk of points is kept in `parts/` and the
/// manifest; after Ctrl-C the same command resumes where it stopped (the directory is reused
/// only by the same sweep on the same scenarios; `--force` starts afresh).
pub fn sweep(path: &Path, out: &Path, force: bool) -> Result<StudyOutcome, Error> {
    let sw = Sweep::from_file(path)?;
    let n = sw.len();
    let bar = crate::progress(n as u64, "points");
    let (mut dir, run) = sw.run_in_dir(out, force, crate::interrupt::token(), &|k, _| {
        bar.set_position(k)
    })?;
    bar.finish_and_clear();
    let (results, resumed, interrupted) = (run.points, run.resumed, run.interrupted);
    if interrupted {
        dir.finish(true)?;
        return Ok(StudyOutcome {
            summary: format!(
                "{} of {n} points finished; the same command resumes",
                results.len()
            ),
            interrupted: true,
        });
    }
    let mut md = format!(
        "# Sweep `{}`\n\n{}\n\n{} points ({} case(s) × {}); `points.csv` has every one.\n\n",
        sw.file.name,
        sw.file.description,
        n,
        sw.cases.len(),
        sw.axes
            .iter()
            .map(|a| format!("{} values of `{}`", a.values.len(), a.path))
            .collect::<Vec<_>>()
            .join(" × ")
    );
    let failed = results
        .iter()
        .filter(|p| p.status != rsmc_sim::RunStatus::Completed)
        .count();
    if failed > 0 {
        md += &format!("{failed} point(s) did not complete (their metrics are blank).\n\n");
    }
    let value = |case: usize, at: &[usize], m: usize| -> f64 {
        results
            .iter()
            .find(|p| p.case == case && p.at == at)
            .map_or(f64::NAN, |p| p.metrics[m])
    };
    let a0 = &sw.axes[0];
    let l0 = shown(a0);
    if sw.axes.len() == 1 {
        for (m, metric) in sw.metrics.iter().enumerate() {
            let mut header = vec![format!("`{}`", a0.path)];
            header.extend(sw.cases.iter().map(|(c, _)| c.clone()));
            let rows = (0..a0.values.len())
                .map(|i| {
                    let mut r = vec![l0[i].clone()];
                    r.extend((0..sw.cases.len()).map(|c| cell(value(c, &[i], m))));
                    r
                })
                .collect();
            md += &format!(
                "## {metric}\n\n{}\n",
                markdown_table(&Table { header, rows })
            );
        }
        let xs: Vec<f64> = a0
            .numeric()
            .into_iter()
            .map(|x| if a0.log { x.log10() } else { x })
            .collect();
        let panels: Vec<Panel> = sw
            .metrics
            .iter()
            .enumerate()
            .map(|(m, metric)| Panel {
                title: metric.clone(),
                y_label: metric.clone(),
                series: sw
                    .cases
                    .iter()
                    .enumerate()
                    .map(|(c, (cname, _))| {
                        let ys: Vec<f64> =
                            (0..a0.values.len()).map(|i| value(c, &[i], m)).collect();
                        Series::new(cname, &xs, &ys, c, Style::Solid)
                    })
                    .collect(),
            })
            .collect();
        let x_label = if a0.log {
            format!("log10 {}", a0.path)
        } else {
            a0.path.clone()
        };
        figure(
            &dir.path("sweep"),
            &format!("{}: the metrics over {}", sw.file.name, a0.path),
            Axis::Named(&x_label),
            &panels,
        )?;
        md += "![the metrics over the axis](sweep.svg)\n";
    } else {
        let a1 = &sw.axes[1];
        let l1 = shown(a1);
        for (c, (cname, _)) in sw.cases.iter().enumerate() {
            for (m, metric) in sw.metrics.iter().enumerate() {
                let z: Vec<Vec<f64>> = (0..a0.values.len())
                    .map(|i| (0..a1.values.len()).map(|j| value(c, &[i, j], m)).collect())
                    .collect();
                let mut header = vec![format!("`{}` \\ `{}`", a0.path, a1.path)];
                header.extend(l1.iter().cloned());
                let rows = z
                    .iter()
                    .enumerate()
                    .map(|(i, row)| {
                        let mut r = vec![l0[i].clone()];
                        r.extend(row.iter().map(|&v| cell(v)));
                        r
                    })
                    .collect();
                let stem = if sw.cases.len() == 1 {
                    format!("heat-{}", crate::render::stem_of(metric))
                } else {
                    format!(
                        "heat-{}-{}",
                        crate::render::stem_of(metric),
                        crate::render::stem_of(cname)
                    )
                };
                heatmap(
                    &dir.path(&stem),
                    &Heatmap {
                        title: &format!("{}: {metric} ({cname})", sw.file.name),
                        xs: &l1,
                        x_label: &a1.path,
                        ys: &l0,
                        y_label: &a0.path,
                        z: &z,
                        log: metric != "overshoot_pct",
                    },
                )?;
                md += &format!(
                    "## {metric} — {cname}\n\n{}\n![{metric}, {cname}]({stem}.svg)\n\n",
                    markdown_table(&Table { header, rows })
                );
            }
        }
    }
    dir.write("summary.md", md.as_bytes())?;
    let stopped = crate::interrupt::stopped();
    dir.finish(stopped)?;
    Ok(StudyOutcome {
        summary: format!(
            "{}: {n} points{}, {failed} did not complete; wrote {}",
            sw.file.name,
            if resumed > 0 {
                format!(" ({resumed} kept from before)")
            } else {
                String::new()
            },
            out.display()
        ),
        interrupted: stopped,
    })
}

fn history_csv(t: &Tuning, h: &[Eval]) -> String {
    let mut header = vec!["evaluation".to_string(), "generation".to_string()];
    header.extend(t.file.param.iter().map(|p| p.path.clone()));
    header.push("cost".into());
    header.extend(t.metrics.iter().map(|m| format!("mean {m}")));
    header.push("failed_plants".into());
    let rows: Vec<Vec<String>> = h
        .iter()
        .enumerate()
        .map(|(i, e)| {
            let mut r = vec![i.to_string(), e.generation.to_string()];
            r.extend(e.x.iter().map(|&x| exact(x)));
            r.push(exact(e.cost));
            r.extend(e.metrics.iter().map(|&x| rsmc_sim::studies::csv_cell(x)));
            r.push(e.failed.to_string());
            r
        })
        .collect();
    let hd: Vec<&str> = header.iter().map(|s| s.as_str()).collect();
    rsmc_sim::io::report::csv_text(&hd, &rows)
}

/// `rsmc tune FILE --out DIR`.
pub fn tune(path: &Path, out: &Path, force: bool) -> Result<StudyOutcome, Error> {
    let t = Tuning::from_file(path)?;
    let mut dir = ResultDir::create(out, force, "tune")?;
    dir.write("tune.toml", toml_text(&t.file, "tune.toml")?.as_bytes())?;
    let total = t.file.generations;
    let bar = crate::progress(total as u64, "generations");
    let progress = |done: usize, of: usize, best: f64| {
        bar.set_length(of as u64);
        bar.set_position(done as u64);
        bar.set_message(format!("best cost {}", sig(best)));
    };
    let o = tune::run(&t, &progress, crate::interrupt::token());
    bar.finish_and_clear();
    dir.write("history.csv", history_csv(&t, &o.history).as_bytes())?;
    let best_sc = tune::best_scenario(&t, &o)?;
    dir.write("best.toml", best_sc.to_toml().as_bytes())?;

    // convergence: best so far against evaluations, log10 of the cost
    let mut best = f64::INFINITY;
    let (mut xs, mut ys, mut each) = (Vec::new(), Vec::new(), Vec::new());
    for (i, e) in o.history.iter().enumerate() {
        best = best.min(e.cost);
        xs.push(i as f64);
        ys.push(best.max(1e-300).log10());
        each.push(e.cost.max(1e-300).log10());
    }
    figure(
        &dir.path("convergence"),
        &format!("{}: {} convergence", t.file.name, t.file.method.name()),
        Axis::Named("evaluation"),
        &[Panel {
            title: "cost (log10): best so far, and every candidate".into(),
            y_label: "log10 cost".into(),
            series: vec![
                Series::new("every candidate", &xs, &each, 0, Style::Faint),
                Series::new("best so far", &xs, &ys, 3, Style::Solid),
            ],
        }],
    )?;
    if o.interrupted {
        dir.finish(true)?;
        return Ok(StudyOutcome {
            summary: format!(
                "{} evaluations finished; best cost {} (best.toml)",
                o.history.len(),
                sig(o.best.cost)
            ),
            interrupted: true,
        });
    }

    let mut md = format!(
        "# Tuning `{}`\n\n{}\n\n{} with population {} over {} generations/iterations: {} \
         evaluations on {} plant(s) each. Cost = Σ weight·metric + {}·Σ relative constraint \
         violations (a failed run costs {}).\n\n",
        t.file.name,
        t.file.description,
        t.file.method.name(),
        t.file.population,
        t.file.generations,
        o.history.len(),
        t.plants.len(),
        sig(t.file.penalty),
        sig(tune::FAILED_COST),
    );
    let header = vec!["parameter".into(), "initial".into(), "tuned".into()];
    let rows = t
        .file
        .param
        .iter()
        .enumerate()
        .map(|(i, p)| {
            vec![
                format!("`{}`", p.path),
                sig(o.initial.x[i]),
                sig(o.best.x[i]),
            ]
        })
        .collect();
    md += &markdown_table(&Table { header, rows });
    md += "\n![convergence](convergence.svg)\n\n";

    // the comparison: the tuned against the initial parameters
    let mut header = vec![
        "scenario".to_string(),
        "parameters".to_string(),
        "cost".to_string(),
    ];
    header.extend(t.metrics.iter().cloned());
    let mut rows = Vec::new();
    let mut add = |label: &str, which: &str, e: &Eval| {
        let mut r = vec![label.to_string(), which.to_string(), sig(e.cost)];
        r.extend(e.metrics.iter().map(|&v| cell(v)));
        rows.push(r);
    };
    for c in tune::compare(&t, &o, crate::interrupt::token()) {
        add(&c.label, "initial", &c.initial);
        add(&c.label, "tuned", &c.tuned);
    }
    md += &format!(
        "## Tuned against initial\n\nCosts and metrics are means over the plants of each row; \
         the held-out plants are drawn with another seed and never seen by the optimiser.\n\n{}",
        markdown_table(&Table { header, rows })
    );
    dir.write("summary.md", md.as_bytes())?;
    let stopped = crate::interrupt::stopped();
    dir.finish(stopped)?;
    Ok(StudyOutcome {
        summary: format!(
            "{}: {} evaluations, cost {} → {}; wrote {} (best.toml runs with `rsmc run`)",
            t.file.name,
            o.history.len(),
            sig(o.initial.cost),
            sig(o.best.cost),
            out.display()
        ),
        interrupted: stopped,
    })
}

/// `rsmc soak FILE`: every variant held for the file's hours, summarised per window —
/// soak.csv, summary.md (a table per variant and the targets' verdict) and soak.png/.svg.
pub fn soak(path: &Path, out: &Path, force: bool) -> Result<StudyOutcome, Error> {
    use rsmc_sim::studies::soak::{self, Soak};
    let s = Soak::from_file(path)?;
    let mut dir = ResultDir::create(out, force, "soak")?;
    dir.write("soak.toml", toml_text(&s.file, "soak.toml")?.as_bytes())?;
    crate::say!(
        "rsmc: soak {}: {} variant(s) × {} h (Ctrl-C stops; nothing of a stopped run is kept)",
        s.name,
        s.variants.len(),
        s.file.hours
    );
    let results = soak::run(&s, crate::interrupt::token());
    if crate::interrupt::stopped() {
        dir.finish(true)?;
        return Ok(StudyOutcome {
            summary: "stopped before the variants finished".into(),
            interrupted: true,
        });
    }
    dir.write("soak.csv", soak::csv(&results).as_bytes())?;

    // the figure: per window, one line per variant
    let hours = |r: &soak::VariantResult| -> Vec<f64> {
        r.windows
            .iter()
            .map(|w| (w.t0 + s.window_s) / 3600.0)
            .collect()
    };
    let panel = |title: &str, y_label: &str, f: &dyn Fn(&soak::Window) -> f64, log: bool| Panel {
        title: title.into(),
        y_label: y_label.into(),
        series: results
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let y: Vec<f64> = r
                    .windows
                    .iter()
                    .map(|w| {
                        let v = f(w);
                        if log {
                            v.max(1e-12).log10()
                        } else {
                            v
                        }
                    })
                    .collect();
                Series::new(&r.name, &hours(r), &y, i, Style::Solid)
            })
            .collect(),
    };
    figure(
        &dir.path("soak"),
        &format!("{}: per window of {} s", s.name, sig(s.window_s)),
        Axis::Named("end of window (h)"),
        &[
            panel("time with ĝ on its floor (s)", "s", &|w| w.floor_s, false),
            panel(
                "‖Ŵ − W⁰‖ at the window's end",
                "‖Ŵ − W⁰‖",
                &|w| w.drift_end,
                false,
            ),
            panel(
                "TV(u) per second (log10)",
                "log10 N·m/s",
                &|w| w.tv_per_s,
                true,
            ),
            panel("max |u| (N·m)", "N·m", &|w| w.max_abs_u, false),
        ],
    )?;

    let mut md = format!(
        "# Soak `{}`\n\n{}\n\nEach variant held for {} h in one run (continuous mode, the trace \
         summarised per window of {} s as it is computed and never kept). Targets (issue 21): \
         ĝ never on its floor after the first {} s; ‖Ŵ − W⁰‖ changes by < 1 % over the last \
         6 windows; TV(u) and max|u| of the last window ≤ 1.5× those of window 2.\n\n",
        s.name,
        s.description,
        s.file.hours,
        sig(s.window_s),
        soak::SETTLE_S
    );
    let header: Vec<String> = [
        "variant",
        "status",
        "ĝ on its floor after 10 s (s)",
        "Δ‖Ŵ − W⁰‖ last 6",
        "TV last/2",
        "max|u| last/2",
        "holds",
    ]
    .iter()
    .map(|h| h.to_string())
    .collect();
    let mut rows = Vec::new();
    for r in &results {
        let v = soak::verdict(r);
        rows.push(vec![
            r.name.clone(),
            if r.note.is_empty() {
                r.status.name().to_string()
            } else {
                format!("{} ({})", r.status.name(), r.note)
            },
            sig(r.floor_after_settle_s),
            v.map_or("—".into(), |v| {
                format!("{:.3} %", 100.0 * v.drift_change_last6)
            }),
            v.map_or("—".into(), |v| sig(v.tv_ratio)),
            v.map_or("—".into(), |v| sig(v.max_u_ratio)),
            v.map_or("—".into(), |v| {
                if v.holds() { "yes" } else { "no" }.into()
            }),
        ]);
    }
    md += &markdown_table(&Table { header, rows });
    md += "\n![soak](soak.svg)\n\n## Per window\n\n";
    for r in &results {
        let header: Vec<String> = [
            "window",
            "ĝ on its floor (s)",
            "‖Ŵ − W⁰‖",
            "TV(u) (N·m/s)",
            "max|u| (N·m)",
            "IAE (rad·s)",
            "max|e| (rad)",
            "min ĝ",
            "mean ĝ",
        ]
        .iter()
        .map(|h| h.to_string())
        .collect();
        let rows = r
            .windows
            .iter()
            .enumerate()
            .map(|(k, w)| {
                vec![
                    (k + 1).to_string(),
                    sig(w.floor_s),
                    sig(w.drift_end),
                    sig(w.tv_per_s),
                    sig(w.max_abs_u),
                    sig(w.iae),
                    sig(w.max_abs_e),
                    sig(w.g_hat_min),
                    sig(w.g_hat_mean),
                ]
            })
            .collect();
        md += &format!(
            "### {}\n\n{}\n",
            r.name,
            markdown_table(&Table { header, rows })
        );
    }
    dir.write("summary.md", md.as_bytes())?;
    dir.finish(false)?;
    let held = results
        .iter()
        .filter(|r| soak::verdict(r).is_some_and(|v| v.holds()))
        .count();
    Ok(StudyOutcome {
        summary: format!(
            "soak {}: {} variant(s), {} meet the targets; wrote {}",
            s.name,
            results.len(),
            held,
            out.display()
        ),
        interrupted: false,
    })
}
