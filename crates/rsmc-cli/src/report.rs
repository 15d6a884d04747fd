//! `report.md` and the self-contained `report.html` of the reproduction.

use std::collections::BTreeMap;

use rsmc_sim::RunResult;

use crate::paper::{
    all_runs_table, robust_eps, scenario_pre, Figure, EXPERIMENTS, PAPER_M2_RISE_S,
    PAPER_M2_SETTLING_S, PAPER_RSMC, PAPER_SMC,
};
use crate::table::{esc, sig, Table};

fn pct(a: f64, b: f64) -> String {
    format!("{:+.2} %", 100.0 * (a - b) / b)
}

fn opt(v: Option<f64>) -> String {
    v.map(sig).unwrap_or_else(|| "—".into())
}

/// The "where it matches and why it differs" section, as Markdown paragraphs.
pub fn findings(runs: &BTreeMap<String, RunResult>) -> Vec<(String, String)> {
    let m = |k: &str| &runs[k].output.metrics;
    let step = m("paper-step");
    let smc = m("paper-step-smc");
    let smooth = m("paper-step-smooth");
    let m2 = m("paper-step-m2");
    let ad = m("paper-step-adaptive");
    let mut out = Vec::new();

    out.push((
        "What matches".into(),
        format!(
            "With the paper's gains and DESIGN.md's defaults for what the paper leaves out, the \
             step case reproduces the published rise time ({} s vs 0.4656 s, {}), settling time \
             ({} s vs 0.7690 s, {}), zero overshoot, IAE ({} vs 0.0222, {}) and ISE ({} vs \
             0.001124, {}). The traditional SMC (DESIGN.md's model-based reading, k = 2.6) \
             reproduces the published rise ({} s vs 0.8742 s) and settling ({} s vs 1.0953 s). \
             These timings are set by the design itself: in observer coordinates \
             ṡ = −η tanh(s/α) − μ s holds exactly (a test checks it), so s decays at the rate \
             μ = 5 and e follows through λ = 28; ln(50)/μ ≈ 0.78 s is the 2 % settling time \
             such a response must have.",
            opt(step.rise_time_s),
            pct(step.rise_time_s.unwrap_or(f64::NAN), PAPER_RSMC.rise_s),
            opt(step.settling_time_s),
            pct(
                step.settling_time_s.unwrap_or(f64::NAN),
                PAPER_RSMC.settling_s
            ),
            sig(step.iae),
            pct(step.iae, PAPER_RSMC.iae),
            sig(step.ise),
            pct(step.ise, PAPER_RSMC.ise),
            opt(smc.rise_time_s),
            opt(smc.settling_time_s),
        ),
    ));

    let implied = (PAPER_RSMC.ise / 10.0).sqrt();
    out.push((
        "The paper's RMSE fits no single definition".into(),
        format!(
            "Table 1 gives RMSE = 1.7549e-06 together with ISE = 0.001124. Over a 10-s run the \
             ISE alone implies a time-averaged RMSE of sqrt(ISE/T) = {} rad, {}× the published \
             value; our whole-run RMSE is {} rad. A value of order 1e-6 is what a steady-state \
             window gives: our RMSE over the last {} s is {} rad (RSMC) and {} rad (SMC). \
             table1.csv carries the whole-run RMSE; metrics.json of every run carries both, \
             labelled `rmse` and `rmse_tail`.",
            sig(implied),
            sig(implied / PAPER_RSMC.rmse),
            sig(step.rmse),
            sig(step.tail_window_s),
            sig(step.rmse_tail),
            sig(smc.rmse_tail),
        ),
    ));

    let bound = 0.1 * PAPER_SMC.iae;
    out.push((
        "The paper's SMC row breaks ISE ≤ max|e|·IAE".into(),
        format!(
            "For a step response from rest that does not overshoot, |e| ≤ 0.1 rad throughout, so \
             ISE = ∫e² ≤ max|e|·∫|e| = 0.1·IAE. The paper's SMC row has IAE = 0.0464, hence \
             ISE ≤ {} — but it reports ISE = 0.00573. No response can have both numbers. Our SMC \
             run obeys the bound (ISE {} ≤ 0.1·IAE = {}); its IAE is {} ({} from the paper) and \
             its ISE {} ({}). We did not tune the baseline towards the inconsistent pair; k = 2.6 \
             was chosen for the rise and settling times, which are consistent.",
            sig(bound),
            sig(smc.ise),
            sig(0.1 * smc.iae),
            sig(smc.iae),
            pct(smc.iae, PAPER_SMC.iae),
            sig(smc.ise),
            pct(smc.ise, PAPER_SMC.ise),
        ),
    ));

    out.push((
        "The payload case (m = 2 kg) is faster here than in the paper".into(),
        format!(
            "The paper reports a rise time of 0.8001 s and a settling time of 1.2808 s with \
             m = 2 kg. Ours are {} s and {} s ({} and {}): the settling time agrees, the rise \
             time does not. The closed-form identity \
             ṡ = −η tanh(s/α) − μ s does not depend on m: the observer absorbs the heavier \
             gravity term through ỹ, K1, K2 and the robust term, and the law cancels it, so the \
             rise time cannot double unless something the paper does not state limits u (the \
             paper mentions a bound |u| ≤ u_d but gives no value) or the payload also changes J. \
             Our settling time does grow ({} s vs {} s with m = 1 kg): the larger gravity term \
             lengthens the observer's transient. We report the discrepancy rather than add an \
             unstated torque limit to match it.",
            opt(m2.rise_time_s),
            opt(m2.settling_time_s),
            pct(m2.rise_time_s.unwrap_or(f64::NAN), PAPER_M2_RISE_S),
            pct(m2.settling_time_s.unwrap_or(f64::NAN), PAPER_M2_SETTLING_S),
            opt(m2.settling_time_s),
            opt(step.settling_time_s),
        ),
    ));

    let eps = robust_eps(&runs["paper-step-smooth"]);
    out.push((
        "Chattering: the smooth control signal needs a smoothed robust switch".into(),
        format!(
            "With the paper's robust term v = −D sign(ỹ) (eq. 9) the control law carries \
             ±(D1 + D2)/ĝ switching at the sample rate: total variation of u {} N·m/s, max |u| {} \
             N·m (Figure 2, top). The paper's Figure 2 is smooth. Replacing sign(ỹ) by \
             tanh(ỹ/{eps:e}) in observer and law gives a smooth u (total variation {} N·m/s, \
             Figure 2, bottom) at a price in the response: rise {} s, settling {} s, \
             steady-state error {} rad. Both runs are in the report; Table 1 uses the paper's \
             sign.",
            sig(step.u_total_variation_per_s),
            sig(step.max_abs_u),
            sig(smooth.u_total_variation_per_s),
            opt(smooth.rise_time_s),
            opt(smooth.settling_time_s),
            sig(smooth.steady_state_error),
        ),
    ));

    let floor = |k: &str| {
        let c = &runs[k].output.counters;
        100.0 * c.g_floor_steps as f64 / c.steps.max(1) as f64
    };
    let sine = m("paper-sine");
    // how well the network learned f over the second half of the sine run
    let (f_err, f_rms) = {
        let rows = &runs["paper-sine"].output.trace.rows;
        let half = runs["paper-sine"].scenario.duration / 2.0;
        let tail: Vec<_> = rows.iter().filter(|r| r.t >= half).collect();
        let n = tail.len().max(1) as f64;
        let err = (tail.iter().map(|r| (r.f - r.f_hat).powi(2)).sum::<f64>() / n).sqrt();
        let rms = (tail.iter().map(|r| r.f * r.f).sum::<f64>() / n).sqrt();
        (err, rms)
    };
    out.push((
        "Sine tracking: small errors, but the network does not learn f or g".into(),
        format!(
            "q_d = sin(t) is tracked with a whole-run RMSE of {} rad and {} rad over the last {} \
             s (Figures 4–5). The adaptation law of Ŵ2 (eq. 10) is driven by ỹ·u, which is tiny \
             and sign-changing once the observer has converged, while the e-modification \
             leakage pulls Ŵ2 to zero: ĝ sits at its floor g_min (held there by the projection) \
             in {:.1} % of the updates (m = 2 kg: {:.1} %), against a true g = 1/J = 2, so the \
             law divides by a gain 40× too small, which amplifies the switching term \
             (max |u| {} N·m). Nor does f̂ learn f: over the second half of the run the RMS of \
             f − f̂ is {} rad/s² against an RMS of f of {} rad/s², because the adaptation is \
             driven by ỹ, which the high-gain observer (K1 = 400, K2 = 800) and the robust term \
             keep near 1e-5. The tracking comes from the observer's injection and the robust \
             term, not from the network. The paper shows neither f̂ nor ĝ; rsmc plots both \
             (`rsmc run scenarios/paper-sine.toml`, estimates.png) and counts the floor in \
             every metrics.json.",
            sig(sine.rmse),
            sig(sine.rmse_tail),
            sig(sine.tail_window_s),
            floor("paper-sine"),
            floor("paper-sine-m2"),
            sig(sine.max_abs_u),
            sig(f_err),
            sig(f_rms),
        ),
    ));

    let noise = &runs["paper-step-noise"];
    out.push((
        "Sensor noise: the level is ours".into(),
        format!(
            "Figure 7 gives no noise level. We add white noise of std {} rad to every 1e-4-s \
             sample of y (seed {}): the step case then settles in {} s with a steady-state \
             error of {} rad and the sine case tracks with an RMSE of {} rad over the last 2 s. \
             The observer's high gains (K1 = 400, K2 = 800) pass the noise into x̂ and u.",
            sig(noise.scenario.sensor.noise_std),
            noise.scenario.sensor.seed,
            opt(noise.output.metrics.settling_time_s),
            sig(noise.output.metrics.steady_state_error),
            sig(m("paper-sine-noise").rmse_tail),
        ),
    ));

    out.push((
        "An independent solver agrees".into(),
        format!(
            "The same step case solved by the adaptive DOP853 of the `differential-equations` \
             crate (rtol 1e-10, sign(ỹ) → tanh(ỹ/1e-6), u continuous) gives rise {} s ({} from \
             our RK4), settling {} s ({}), IAE {} ({}), ISE {} ({}). The residual difference is \
             the zero-order hold of u over 1e-4 s and the smoothed switch.",
            opt(ad.rise_time_s),
            pct(
                ad.rise_time_s.unwrap_or(f64::NAN),
                step.rise_time_s.unwrap_or(f64::NAN)
            ),
            opt(ad.settling_time_s),
            pct(
                ad.settling_time_s.unwrap_or(f64::NAN),
                step.settling_time_s.unwrap_or(f64::NAN)
            ),
            sig(ad.iae),
            pct(ad.iae, step.iae),
            sig(ad.ise),
            pct(ad.ise, step.ise),
        ),
    ));
    out
}

fn failures(runs: &BTreeMap<String, RunResult>) -> Vec<String> {
    runs.values()
        .filter(|r| !r.completed())
        .map(|r| format!("{}: {}", r.scenario.name, r.notes.join("; ")))
        .collect()
}

/// `report.md`.
pub fn markdown(
    runs: &BTreeMap<String, RunResult>,
    table1: &Table,
    checks: &[(String, bool)],
    figs: &[Figure],
) -> String {
    let mut s = String::from("# rsmc: reproduction of Tan, Tien & Tung, RSMC-NQ-ARBFNN-O\n\n");
    s += "Made by `rsmc reproduce` from the built-in scenarios (the files `scenarios/paper-*.toml`). \
          Every number below was computed by this run.\n\n";
    s += "## Table 1\n\n";
    s += &table1.markdown();
    s += "\nRMSE here is over the whole run; see below on the paper's RMSE.\n\n";
    s += "## Acceptance checks\n\n";
    for (text, ok) in checks {
        s += &format!("- [{}] {}\n", if *ok { "x" } else { " " }, text);
    }
    let fails = failures(runs);
    if !fails.is_empty() {
        s += &format!("\n**{} run(s) failed:**\n\n", fails.len());
        for f in fails {
            s += &format!("- {f}\n");
        }
    }
    s += "\n## Where it matches and why it differs\n\n";
    for (title, body) in findings(runs) {
        s += &format!("### {title}\n\n{body}\n\n");
    }
    s += "## Figures\n\n";
    for f in figs {
        s += &format!(
            "![{}]({}.png)\n\n*{}* ([SVG]({}.svg))\n\n",
            f.stem, f.stem, f.caption, f.stem
        );
    }
    s += "## All runs\n\n";
    s += &all_runs_table(runs).markdown();
    s += "\nTraces, metrics and the resolved scenario of every run are under `runs/NAME/`.\n\n";
    for r in runs.values() {
        if !r.notes.is_empty() {
            s += &format!("- {}: {}\n", r.scenario.name, r.notes.join("; "));
        }
    }
    s += "\n## Parameters used\n\nEach run's `runs/NAME/scenario.toml` holds its parameters with every default written out; the commented sources are in `scenarios/`.\n";
    s
}

/// The self-contained `report.html` (inline SVG, no external resources).
pub fn html(
    runs: &BTreeMap<String, RunResult>,
    table1: &Table,
    checks: &[(String, bool)],
    figs: &[Figure],
) -> String {
    let mut s = String::from(
        "<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\">\
         <title>rsmc: reproduction of RSMC-NQ-ARBFNN-O</title><style>\
         body{font-family:sans-serif;max-width:1000px;margin:2em auto;padding:0 1em;color:#222}\
         table{border-collapse:collapse;margin:1em 0;font-size:0.9em}\
         td,th{border:1px solid #ccc;padding:3px 7px;text-align:right}\
         th{background:#f3f3f3} td:first-child,td:nth-child(2){text-align:left}\
         figure{margin:1.5em 0} figcaption{font-style:italic;color:#444}\
         svg{max-width:100%;height:auto} .ok{color:#070} .bad{color:#b00}\
         pre{background:#f7f7f7;padding:0.6em;font-size:0.8em;overflow-x:auto}\
         </style></head><body>",
    );
    s += "<h1>rsmc: reproduction of Tan, Tien &amp; Tung, RSMC-NQ-ARBFNN-O</h1>";
    s += "<p>Made by <code>rsmc reproduce</code> from the built-in scenarios. Every number below was computed by this run.</p>";
    s += "<h2>Table 1</h2>";
    s += &table1.html();
    s += "<p>RMSE here is over the whole run; see below on the paper's RMSE.</p>";
    s += "<h2>Acceptance checks</h2><ul>";
    for (text, ok) in checks {
        s += &format!(
            "<li class=\"{}\">{} {}</li>",
            if *ok { "ok" } else { "bad" },
            if *ok { "✔" } else { "✘" },
            esc(text)
        );
    }
    s += "</ul>";
    let fails = failures(runs);
    if !fails.is_empty() {
        s += &format!(
            "<p class=\"bad\"><b>{} run(s) failed:</b></p><ul>",
            fails.len()
        );
        for f in fails {
            s += &format!("<li>{}</li>", esc(&f));
        }
        s += "</ul>";
    }
    s += "<h2>Where it matches and why it differs</h2>";
    for (title, body) in findings(runs) {
        s += &format!("<h3>{}</h3><p>{}</p>", esc(&title), esc(&body));
    }
    s += "<h2>Figures</h2>";
    for f in figs {
        // the SVG's XML declaration is not allowed inside HTML
        let svg = f.svg.trim_start_matches(|c| c != '<');
        let svg = match svg.strip_prefix("<?xml") {
            Some(rest) => rest.split_once("?>").map(|x| x.1).unwrap_or(rest),
            None => svg,
        };
        s += &format!(
            "<figure>{}<figcaption>{}</figcaption></figure>",
            svg,
            esc(&f.caption)
        );
    }
    s += "<h2>All runs</h2>";
    s += &all_runs_table(runs).html();
    s += "<ul>";
    for r in runs.values() {
        if !r.notes.is_empty() {
            s += &format!(
                "<li>{}: {}</li>",
                esc(&r.scenario.name),
                esc(&r.notes.join("; "))
            );
        }
    }
    s += "</ul><h2>Parameters used</h2>";
    for e in EXPERIMENTS.iter() {
        if let Some(r) = runs
            .values()
            .find(|r| e.toml.contains(&format!("name = \"{}\"", r.scenario.name)))
        {
            s += &format!(
                "<details><summary>{} ({})</summary>{}</details>",
                esc(&r.scenario.name),
                esc(e.file),
                scenario_pre(r)
            );
        }
    }
    s += "</body></html>\n";
    s
}
