//! A trace file's columns read back: the header's names and every row's numbers, for checking
//! a requirement against a trace written by rsmc or anyone else (`rsmc check`).

use crate::error::{Error, ScenarioError};

/// The columns of CSV text (a header of names, then rows of numbers), by name in file order;
/// `file` names it in errors, with the line and the column.
pub fn csv_columns(text: &str, file: &str) -> Result<Vec<(String, Vec<f64>)>, Error> {
    let bad = |line: usize, message: String| {
        Error::Scenario(ScenarioError {
            file: file.into(),
            line: Some(line),
            field: String::new(),
            message,
        })
    };
    let mut rd = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let header: Vec<String> = rd
        .headers()
        .map_err(|e| bad(1, e.to_string()))?
        .iter()
        .map(str::to_string)
        .collect();
    if header.is_empty() || header.iter().all(String::is_empty) {
        return Err(bad(1, "no header: expected the columns' names".into()));
    }
    let mut cols: Vec<Vec<f64>> = vec![Vec::new(); header.len()];
    for (i, rec) in rd.records().enumerate() {
        let line = i + 2;
        let rec = rec.map_err(|e| bad(line, e.to_string()))?;
        for (k, cell) in rec.iter().enumerate() {
            let x = if cell.is_empty() {
                f64::NAN
            } else {
                cell.parse::<f64>().map_err(|_| {
                    bad(
                        line,
                        format!("column {} ({}): `{cell}` is not a number", k + 1, header[k]),
                    )
                })?
            };
            cols[k].push(x);
        }
    }
    Ok(header.into_iter().zip(cols).collect())
}
