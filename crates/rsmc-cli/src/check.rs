//! `rsmc check SPEC TRACE.csv|.npy`: a requirement in STL (docs/requirements.md) against a
//! trace — any CSV with a `t` column sampled at a fixed period and one column per signal, or a
//! `.npy` record array of f64 fields (what `rsmc run` writes, or anyone else). Prints the robustness at t = 0 and the verdict; the exit code
//! is 0 when satisfied (ρ ≥ 0) and 1 when violated.

use std::path::Path;

use rsmc_sim::stl::{parse, period_of, robustness};
use rsmc_sim::{Error, ScenarioError};

/// What a check found.
pub struct Checked {
    /// ρ at the first sample.
    pub robustness: f64,
    /// The report, one line.
    pub line: String,
}

/// The requirement: the text itself, or the file it names.
fn spec_text(spec: &str) -> Result<(String, String), Error> {
    let p = Path::new(spec);
    if p.is_file() {
        let text = std::fs::read_to_string(p).map_err(|e| Error::io(p, e))?;
        // comments (#) and line breaks are allowed in a file
        let joined = text
            .lines()
            .map(|l| l.split('#').next().unwrap_or(""))
            .collect::<Vec<_>>()
            .join(" ");
        Ok((joined, p.display().to_string()))
    } else {
        Ok((spec.to_string(), "the requirement".into()))
    }
}

/// Checks requirement `spec` (text, or a file holding it) against the trace at `trace`: CSV,
/// or `.npy` (a structured array of f64 fields, as `rsmc run` writes).
pub fn check(spec: &str, trace: &Path) -> Result<Checked, Error> {
    let (text, source) = spec_text(spec)?;
    let bad = |message: String| {
        Error::Scenario(ScenarioError {
            file: source.clone(),
            line: None,
            field: String::new(),
            message,
        })
    };
    let formula = parse(&text).map_err(|e| bad(format!("{e} (in `{text}`)")))?;
    let name = trace.display().to_string();
    let npy = trace
        .extension()
        .is_some_and(|x| x.eq_ignore_ascii_case("npy"));
    let cols = if npy {
        let bytes = std::fs::read(trace).map_err(|e| Error::io(trace, e))?;
        rsmc_sim::io::columns::npy_columns(&bytes, &name)?
    } else {
        let csv = std::fs::read_to_string(trace).map_err(|e| Error::io(trace, e))?;
        rsmc_sim::io::columns::csv_columns(&csv, &name)?
    };
    let on_trace = |message: String| {
        Error::Scenario(ScenarioError {
            file: name.clone(),
            line: None,
            field: String::new(),
            message,
        })
    };
    let t = cols
        .iter()
        .find(|(n, _)| n == "t")
        .map(|(_, v)| v.clone())
        .ok_or_else(|| on_trace("no `t` column (the sample times, s)".into()))?;
    let dt = period_of(&t).map_err(|e| on_trace(e.to_string()))?;
    let rho = robustness(&formula, &cols, t.len(), dt).map_err(|e| bad(e.to_string()))?;
    let r0 = rho[0];
    let verdict = if r0 >= 0.0 { "satisfied" } else { "violated" };
    Ok(Checked {
        robustness: r0,
        line: format!(
            "{verdict}: robustness {r0:.6e} ({} samples every {dt} s of {name})",
            t.len()
        ),
    })
}
