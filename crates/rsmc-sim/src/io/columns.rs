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

/// The columns of a `.npy` file holding a structured array of little-endian f64 fields (as
/// `rsmc run` writes `trace.npy`, or numpy's `np.save` of a record array with `'<f8'` fields):
/// the fields by name in file order. `file` names it in errors.
pub fn npy_columns(bytes: &[u8], file: &str) -> Result<Vec<(String, Vec<f64>)>, Error> {
    let bad = |message: String| {
        Error::Scenario(ScenarioError {
            file: file.into(),
            line: None,
            field: String::new(),
            message,
        })
    };
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
        return Err(bad("not a .npy file (no \\x93NUMPY magic)".into()));
    }
    let (len, start) = match bytes[6] {
        1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10),
        2 | 3 if bytes.len() >= 12 => (
            u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize,
            12,
        ),
        v => return Err(bad(format!(".npy version {v}: allowed 1, 2 or 3"))),
    };
    let header = bytes
        .get(start..start + len)
        .and_then(|h| std::str::from_utf8(h).ok())
        .ok_or_else(|| bad("the .npy header is cut short or not text".into()))?;
    let need = "a structured array of '<f8' fields (np.save of a record array, as rsmc writes \
                trace.npy), in C order";
    if header.contains("'fortran_order': True") {
        return Err(bad(format!("a Fortran-ordered array; expected {need}")));
    }
    let descr = header
        .split("'descr':")
        .nth(1)
        .and_then(|d| d.trim_start().strip_prefix('['))
        .and_then(|d| d.split(']').next())
        .ok_or_else(|| bad(format!("no named fields; expected {need}")))?;
    let mut names = Vec::new();
    for field in descr.split(')').map(str::trim).filter(|f| !f.is_empty()) {
        let parts: Vec<&str> = field
            .trim_start_matches([',', ' ', '('])
            .split(',')
            .map(|p| p.trim().trim_matches(['\'', '"']))
            .collect();
        match parts.as_slice() {
            [name, "<f8"] => names.push(name.to_string()),
            _ => return Err(bad(format!("field `{field})`: expected {need}"))),
        }
    }
    if names.is_empty() {
        return Err(bad(format!("no fields; expected {need}")));
    }
    let shape = header
        .split("'shape':")
        .nth(1)
        .and_then(|s| s.trim_start().strip_prefix('('))
        .and_then(|s| s.split(')').next())
        .ok_or_else(|| bad("no shape in the .npy header".into()))?;
    let dims: Vec<&str> = shape
        .split(',')
        .map(str::trim)
        .filter(|d| !d.is_empty())
        .collect();
    let rows: usize = match dims.as_slice() {
        [n] => n
            .parse()
            .map_err(|_| bad(format!("shape ({shape}): expected one dimension")))?,
        _ => return Err(bad(format!("shape ({shape}): expected one dimension"))),
    };
    let data = &bytes[start + len..];
    let width = 8 * names.len();
    if data.len() != rows * width {
        return Err(bad(format!(
            "{} bytes of data for {rows} rows of {} fields: expected {}",
            data.len(),
            names.len(),
            rows * width
        )));
    }
    let mut cols: Vec<Vec<f64>> = vec![Vec::with_capacity(rows); names.len()];
    for row in data.chunks_exact(width) {
        for (k, v) in row.chunks_exact(8).enumerate() {
            cols[k].push(f64::from_le_bytes(v.try_into().expect("8 bytes")));
        }
    }
    Ok(names.into_iter().zip(cols).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_trace_npy_reads_back_as_its_columns() {
        let mut t = crate::sim::trace::Trace::default();
        for k in 0..5 {
            t.rows.push(crate::sim::trace::TraceRow {
                t: k as f64 * 0.1,
                e: 1.0 / (k as f64 + 1.0),
                u: f64::NAN,
                ..Default::default()
            });
        }
        let cols = npy_columns(&t.to_npy(), "trace.npy").unwrap();
        let names: Vec<&str> = cols.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(names, crate::sim::trace::COLUMNS);
        assert_eq!(cols[0].1, [0.0, 0.1, 0.2, 0.30000000000000004, 0.4]);
        assert_eq!(cols[3].1[2].to_bits(), (1.0f64 / 3.0).to_bits());
        assert!(cols[13].1.iter().all(|x| x.is_nan()));
        let e = npy_columns(b"not numpy", "x.npy").unwrap_err().to_string();
        assert!(e.contains("not a .npy file"), "{e}");
        let mut cut = t.to_npy();
        cut.pop();
        let e = npy_columns(&cut, "x.npy").unwrap_err().to_string();
        assert!(e.contains("bytes of data for 5 rows of 16 fields"), "{e}");
    }
}
