//! Tables of metrics: Markdown, CSV and a plain terminal layout.

use rsmc_sim::RunResult;

/// Formats an optional number with 4 significant digits, `—` when absent.
pub fn num(v: Option<f64>) -> String {
    match v {
        Some(x) if x.is_finite() => sig(x),
        _ => "—".into(),
    }
}

/// 4 significant digits, scientific notation for very small or large magnitudes.
pub fn sig(x: f64) -> String {
    if x == 0.0 {
        "0".into()
    } else if x.abs() < 1e-3 || x.abs() >= 1e5 {
        format!("{x:.4e}")
    } else {
        let digits = (3 - x.abs().log10().floor() as i32).max(0) as usize;
        format!("{x:.digits$}")
    }
}

/// A simple table: header and rows of cells.
#[derive(Clone, Debug, Default)]
pub struct Table {
    /// Column titles.
    pub header: Vec<String>,
    /// Rows.
    pub rows: Vec<Vec<String>>,
}

impl Table {
    /// GitHub-flavoured Markdown.
    pub fn markdown(&self) -> String {
        let mut s = format!("| {} |\n", self.header.join(" | "));
        s.push_str(&format!("|{}\n", "---|".repeat(self.header.len())));
        for r in &self.rows {
            s.push_str(&format!("| {} |\n", r.join(" | ")));
        }
        s
    }

    /// Aligned plain text for the terminal.
    pub fn plain(&self) -> String {
        let n = self.header.len();
        let mut w = vec![0usize; n];
        for r in std::iter::once(&self.header).chain(self.rows.iter()) {
            for (i, c) in r.iter().enumerate().take(n) {
                w[i] = w[i].max(c.chars().count());
            }
        }
        let line = |r: &Vec<String>| {
            r.iter()
                .enumerate()
                .map(|(i, c)| format!("{c:<width$}", width = w[i]))
                .collect::<Vec<_>>()
                .join("  ")
                .trim_end()
                .to_string()
        };
        let mut s = line(&self.header);
        s.push('\n');
        s.push_str(
            &w.iter()
                .map(|k| "-".repeat(*k))
                .collect::<Vec<_>>()
                .join("  "),
        );
        s.push('\n');
        for r in &self.rows {
            s.push_str(&line(r));
            s.push('\n');
        }
        s
    }

    /// HTML table.
    pub fn html(&self) -> String {
        let mut s = String::from("<table><thead><tr>");
        for h in &self.header {
            s.push_str(&format!("<th>{}</th>", esc(h)));
        }
        s.push_str("</tr></thead><tbody>");
        for r in &self.rows {
            s.push_str("<tr>");
            for c in r {
                s.push_str(&format!("<td>{}</td>", esc(c)));
            }
            s.push_str("</tr>");
        }
        s.push_str("</tbody></table>");
        s
    }
}

/// Escapes text for HTML.
pub fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The metrics of several runs side by side (one row per run).
pub fn metrics_table(runs: &[&RunResult]) -> Table {
    let header = [
        "scenario",
        "controller",
        "status",
        "rise (s)",
        "settling (s)",
        "overshoot (%)",
        "ss error (rad)",
        "IAE",
        "ISE",
        "ITAE",
        "RMSE",
        "RMSE tail",
        "max|u| (N·m)",
        "TV(u)/s (N·m/s)",
    ];
    let rows = runs
        .iter()
        .map(|r| {
            let m = &r.output.metrics;
            vec![
                r.scenario.name.clone(),
                r.controller.clone(),
                if r.completed() { "ok" } else { "FAILED" }.to_string(),
                num(m.rise_time_s),
                num(m.settling_time_s),
                num(m.overshoot_pct),
                sig(m.steady_state_error),
                sig(m.iae),
                sig(m.ise),
                sig(m.itae),
                sig(m.rmse),
                sig(m.rmse_tail),
                sig(m.max_abs_u),
                sig(m.u_total_variation_per_s),
            ]
        })
        .collect();
    Table {
        header: header.iter().map(|s| s.to_string()).collect(),
        rows,
    }
}

/// CSV of the metrics of several runs (full precision).
pub fn metrics_csv(runs: &[&RunResult]) -> String {
    let mut s = String::from(
        "scenario,controller,status,rise_time_s,settling_time_s,overshoot_pct,steady_state_error,iae,ise,itae,rmse,rmse_tail,max_abs_u,u_total_variation_per_s,control_energy\n",
    );
    let o = |v: Option<f64>| v.map(|x| format!("{x:e}")).unwrap_or_default();
    for r in runs {
        let m = &r.output.metrics;
        s.push_str(&format!(
            "{},{},{},{},{},{},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e}\n",
            r.scenario.name,
            r.controller,
            if r.completed() { "completed" } else { "failed" },
            o(m.rise_time_s),
            o(m.settling_time_s),
            o(m.overshoot_pct),
            m.steady_state_error,
            m.iae,
            m.ise,
            m.itae,
            m.rmse,
            m.rmse_tail,
            m.max_abs_u,
            m.u_total_variation_per_s,
            m.control_energy
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn significant_digits() {
        assert_eq!(sig(0.4656), "0.4656");
        assert_eq!(sig(12.345678), "12.35");
        assert_eq!(sig(1.7549e-6), "1.7549e-6");
        assert_eq!(num(None), "—");
    }
}
