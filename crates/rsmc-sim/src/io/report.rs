//! The data of reports — tables of strings, checks, findings — and the CSV files, so that
//! every renderer (the CLI's Markdown and HTML templates, a notebook, the page) draws the same
//! numbers. Nothing here knows Markdown or HTML.

use serde::Serialize;

use crate::RunResult;

/// 4 significant digits, scientific notation for very small or large magnitudes.
pub fn sig(x: f64) -> String {
    if x == 0.0 {
        "0".into()
    } else if !x.is_finite() {
        format!("{x}")
    } else if x.abs() < 1e-3 || x.abs() >= 1e5 {
        format!("{x:.4e}")
    } else {
        let digits = (3 - x.abs().log10().floor() as i32).max(0) as usize;
        format!("{x:.digits$}")
    }
}

/// An optional number with 4 significant digits, `—` when absent or not finite.
pub fn num(v: Option<f64>) -> String {
    match v {
        Some(x) if x.is_finite() => sig(x),
        _ => "—".into(),
    }
}

/// A number as the shortest text that reads back to it (`1e-4`, `0.05`, `400`).
pub fn exact(x: f64) -> String {
    let plain = format!("{x}");
    let sci = format!("{x:e}");
    if sci.len() < plain.len() {
        sci
    } else {
        plain
    }
}

/// A table: header and rows of cells (plain text; code spans in backticks).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Table {
    /// Column titles.
    pub header: Vec<String>,
    /// Rows.
    pub rows: Vec<Vec<String>>,
}

/// One acceptance check.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Check {
    /// What was checked, with the measured value.
    pub text: String,
    /// Whether it held.
    pub passed: bool,
}

/// One finding of a study: a title and paragraphs. Paragraph text is plain, with code in
/// backticks; renderers turn backticks into their own code markup.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Finding {
    /// Heading.
    pub title: String,
    /// Paragraphs.
    pub paragraphs: Vec<String>,
}

/// The metric columns shown for every run.
const METRIC_HEADER: [&str; 14] = [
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

/// The metrics of several runs side by side (one row per run).
pub fn metrics_table(runs: &[&RunResult]) -> Table {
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
        header: METRIC_HEADER.iter().map(|s| s.to_string()).collect(),
        rows,
    }
}

/// CSV text from a header and rows of fields, quoted where a field needs it.
pub fn csv_text<S: AsRef<str>>(header: &[&str], rows: &[Vec<S>]) -> String {
    let mut text = csv_records(&[header.to_vec()]);
    text.push_str(&csv_records(rows));
    text
}

/// CSV records without a header, quoted as [`csv_text`] quotes them. A record's text does not
/// depend on the records around it, so pieces of rows written apart (on several cores) and
/// joined in order are the text of one writer.
pub fn csv_records<S: AsRef<str>>(rows: &[Vec<S>]) -> String {
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in rows {
        let _ = w.write_record(r.iter().map(|s| s.as_ref()));
    }
    String::from_utf8(w.into_inner().unwrap_or_default()).unwrap_or_default()
}

fn full(v: Option<f64>) -> String {
    v.map(|x| format!("{x:e}")).unwrap_or_default()
}

/// CSV of the metrics of several runs (full precision).
pub fn metrics_csv(runs: &[&RunResult]) -> String {
    let header = [
        "scenario",
        "controller",
        "status",
        "rise_time_s",
        "settling_time_s",
        "overshoot_pct",
        "steady_state_error",
        "iae",
        "ise",
        "itae",
        "rmse",
        "rmse_tail",
        "max_abs_u",
        "u_total_variation_per_s",
        "control_energy",
    ];
    let rows: Vec<Vec<String>> = runs
        .iter()
        .map(|r| {
            let m = &r.output.metrics;
            let mut row = vec![
                r.scenario.name.clone(),
                r.controller.clone(),
                r.status_word().to_string(),
                full(m.rise_time_s),
                full(m.settling_time_s),
                full(m.overshoot_pct),
            ];
            row.extend(
                [
                    m.steady_state_error,
                    m.iae,
                    m.ise,
                    m.itae,
                    m.rmse,
                    m.rmse_tail,
                    m.max_abs_u,
                    m.u_total_variation_per_s,
                    m.control_energy,
                ]
                .iter()
                .map(|x| format!("{x:e}")),
            );
            row
        })
        .collect();
    csv_text(&header, &rows)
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
        assert_eq!(exact(1e-4), "1e-4");
        assert_eq!(exact(400.0), "400");
        assert_eq!(exact(0.05), "0.05");
    }

    #[test]
    fn csv_quotes_fields_that_need_it() {
        let text = csv_text(&["a", "b"], &[vec!["x,y", "say \"hi\""]]);
        assert_eq!(text, "a,b\n\"x,y\",\"say \"\"hi\"\"\"\n");
    }

    #[test]
    fn records_written_in_pieces_join_to_one_writers_text() {
        let rows: Vec<Vec<String>> = (0..7)
            .map(|i| {
                vec![
                    format!("{i}"),
                    ["", "x,y", "say \"hi\"", "two\nlines", " pad "][i % 5].to_string(),
                    format!("{:e}", 0.1 * i as f64),
                ]
            })
            .collect();
        // one csv::Writer over the header and every row, as csv_text wrote before the pieces
        let mut w = csv::Writer::from_writer(Vec::new());
        w.write_record(["i", "s", "x"]).unwrap();
        for r in &rows {
            w.write_record(r).unwrap();
        }
        let one = String::from_utf8(w.into_inner().unwrap()).unwrap();
        assert_eq!(csv_text(&["i", "s", "x"], &rows), one);
        for cut in 0..=rows.len() {
            let joined = csv_records(&[vec!["i", "s", "x"]])
                + &csv_records(&rows[..cut])
                + &csv_records(&rows[cut..]);
            assert_eq!(joined, one, "cut at {cut}");
        }
    }
}
