//! rsmc-sim in the browser: a hand-written bridge over WebAssembly linear memory, no
//! wasm-bindgen (whose CLI must match the crate's version exactly and takes minutes to build
//! here; this ABI is six functions and a byte layout that a page reads with a `DataView`).
//!
//! A request is UTF-8 JSON written into memory from `rsmc_alloc`:
//! `{"toml": "<scenario file text>", "set": {"controller.lambda": 30, …}}` (`toml` omitted: the
//! paper's step case). `rsmc_run` and `rsmc_params` answer with a pointer to a block:
//!
//! ```text
//! u32 status (0 ok, 2 bad input) | u32 json_len | u32 rows | u32 cols | json bytes | pad to 8 |
//! f64 × rows·cols, column-major (trace columns in rsmc_sim::sim::trace::COLUMNS order)
//! ```
//!
//! whose total length `rsmc_block_len` gives; `rsmc_block_free` releases it. On bad input the
//! JSON is `{"error": "<the CLI's message: path, value, allowed range>"}`.

use rsmc_sim::{Scenario, Value};

/// What a request asks.
pub struct Request {
    /// The scenario (the paper's step case when absent).
    pub scenario: Scenario,
}

/// Parses a request and applies its overrides; the error is the CLI's message.
pub fn request(text: &str) -> Result<Request, String> {
    let v: serde_json::Value =
        serde_json::from_str(text).map_err(|e| format!("request: not JSON: {e}"))?;
    let mut sc = match v.get("toml").and_then(|t| t.as_str()) {
        Some(t) => Scenario::from_toml(t, "scenario").map_err(|e| e.to_string())?,
        None => rsmc_sim::scenario::builtin::scenario("paper-step").map_err(|e| e.to_string())?,
    };
    if let Some(set) = v.get("set").and_then(|s| s.as_object()) {
        for (path, val) in set {
            let value = match val {
                serde_json::Value::Bool(b) => Value::Bool(*b),
                serde_json::Value::String(s) => Value::Choice(s.clone()),
                serde_json::Value::Number(n) => {
                    let float = matches!(
                        rsmc_sim::scenario::params::find(path).map(|d| d.ty()),
                        Some(rsmc_sim::scenario::params::ParamType::Float)
                    );
                    match (n.as_u64(), float) {
                        (Some(i), false) => Value::Int(i),
                        _ => Value::Float(n.as_f64().unwrap_or(f64::NAN)),
                    }
                }
                other => {
                    return Err(format!(
                        "{path}: = {other}: must be a number, a bool or a name"
                    ))
                }
            };
            sc.set(path, value).map_err(|e| e.to_string())?;
        }
    }
    Ok(Request { scenario: sc })
}

/// Runs a request: the metrics, status and notes as JSON, and the trace as columns.
pub fn run(text: &str) -> Result<(String, Vec<Vec<f64>>), String> {
    let r = request(text)?;
    let res = rsmc_sim::run(&r.scenario);
    let m = &res.output.metrics;
    let mut metrics = serde_json::Map::new();
    for (name, f) in rsmc_sim::studies::montecarlo::METRICS.iter() {
        metrics.insert(
            name.to_string(),
            f(m).filter(|x| x.is_finite())
                .map_or(serde_json::Value::Null, |x| serde_json::json!(x)),
        );
    }
    let json = serde_json::json!({
        "status": res.status_word(),
        "notes": res.notes,
        "metrics": metrics,
        "columns": rsmc_sim::sim::trace::COLUMNS,
        "units": rsmc_sim::sim::trace::UNITS,
        "scenario": r.scenario.to_toml(),
        "trace_csv_header": rsmc_sim::sim::trace::COLUMNS.join(","),
        "paper_table1": paper_table1(),
    });
    let rows = &res.output.trace.rows;
    let mut cols = vec![Vec::with_capacity(rows.len()); rsmc_sim::sim::trace::COLUMNS.len()];
    for row in rows {
        for (c, v) in cols.iter_mut().zip(row.values()) {
            c.push(v);
        }
    }
    Ok((json.to_string(), cols))
}

/// The paper's Table 1 row of its controller (for the page's table), by metric name. Its RMSE
/// is left out: the paper's is not our whole-run RMSE (docs/model.md, "Metrics").
pub fn paper_table1() -> serde_json::Value {
    let p = &rsmc_sim::paper::PAPER_RSMC;
    serde_json::json!({
        "settling_time_s": p.settling_s,
        "rise_time_s": p.rise_s,
        "steady_state_error": p.sse,
        "overshoot_pct": p.overshoot_pct,
        "iae": p.iae,
        "ise": p.ise,
    })
}

/// The parameter listing of a request's scenario (path, type, value, range, unit, …) as JSON.
pub fn params(text: &str) -> Result<String, String> {
    let r = request(text)?;
    serde_json::to_string(&rsmc_sim::scenario::params::list(&r.scenario)).map_err(|e| e.to_string())
}

/// The answer block (see the module's documentation).
pub fn block(status: u32, json: &str, cols: &[Vec<f64>]) -> Vec<u8> {
    let rows = cols.first().map_or(0, |c| c.len());
    let mut b = Vec::with_capacity(16 + json.len() + 8 + 8 * rows * cols.len());
    for x in [status, json.len() as u32, rows as u32, cols.len() as u32] {
        b.extend_from_slice(&x.to_le_bytes());
    }
    b.extend_from_slice(json.as_bytes());
    while b.len() % 8 != 0 {
        b.push(0);
    }
    for c in cols {
        for v in c {
            b.extend_from_slice(&v.to_le_bytes());
        }
    }
    b
}

fn answer(r: Result<(String, Vec<Vec<f64>>), String>) -> *mut u8 {
    let b = match r {
        Ok((json, cols)) => block(0, &json, &cols),
        Err(e) => block(2, &serde_json::json!({ "error": e }).to_string(), &[]),
    };
    let len = b.len();
    let mut boxed = b.into_boxed_slice();
    let p = boxed.as_mut_ptr();
    std::mem::forget(boxed);
    // the length is recoverable from the header: 16 + json_len + pad + 8·rows·cols
    let _ = len;
    p
}

/// Bytes for the caller to write a request into.
#[no_mangle]
pub extern "C" fn rsmc_alloc(len: usize) -> *mut u8 {
    let mut v = vec![0u8; len.max(1)].into_boxed_slice();
    let p = v.as_mut_ptr();
    std::mem::forget(v);
    p
}

/// Frees `rsmc_alloc`'s bytes.
///
/// # Safety
/// `p` and `len` are from one `rsmc_alloc` call, freed once.
#[no_mangle]
pub unsafe extern "C" fn rsmc_free(p: *mut u8, len: usize) {
    if !p.is_null() {
        // SAFETY: as the caller promises
        drop(unsafe { Box::from_raw(std::ptr::slice_from_raw_parts_mut(p, len.max(1))) });
    }
}

fn text<'a>(p: *const u8, len: usize) -> Result<&'a str, String> {
    if p.is_null() {
        return Err("request: null".into());
    }
    // SAFETY: the caller wrote `len` bytes at `p` (from rsmc_alloc)
    let bytes = unsafe { std::slice::from_raw_parts(p, len) };
    std::str::from_utf8(bytes).map_err(|e| format!("request: not UTF-8: {e}"))
}

/// Runs the request at (`p`, `len`); returns its answer block.
///
/// # Safety
/// (`p`, `len`) is a request written into `rsmc_alloc`'s bytes.
#[no_mangle]
pub unsafe extern "C" fn rsmc_run(p: *const u8, len: usize) -> *mut u8 {
    answer(text(p, len).and_then(run))
}

/// The parameter listing of the request's scenario; an answer block without columns.
///
/// # Safety
/// As [`rsmc_run`].
#[no_mangle]
pub unsafe extern "C" fn rsmc_params(p: *const u8, len: usize) -> *mut u8 {
    answer(text(p, len).and_then(params).map(|j| (j, Vec::new())))
}

fn header(p: *const u8) -> [u32; 4] {
    // SAFETY: p is an answer block, whose first 16 bytes are the header
    let h = unsafe { std::slice::from_raw_parts(p, 16) };
    let w = |i: usize| u32::from_le_bytes([h[i], h[i + 1], h[i + 2], h[i + 3]]);
    [w(0), w(4), w(8), w(12)]
}

/// The length in bytes of an answer block.
///
/// # Safety
/// `p` is an answer block not yet freed.
#[no_mangle]
pub unsafe extern "C" fn rsmc_block_len(p: *const u8) -> usize {
    let [_, json, rows, cols] = header(p);
    let head = (16 + json as usize).div_ceil(8) * 8;
    head + 8 * rows as usize * cols as usize
}

/// Frees an answer block.
///
/// # Safety
/// `p` is an answer block, freed once.
#[no_mangle]
pub unsafe extern "C" fn rsmc_block_free(p: *mut u8) {
    if !p.is_null() {
        // SAFETY: p is a block of rsmc_block_len bytes made by `answer`
        let len = unsafe { rsmc_block_len(p) };
        drop(unsafe { Box::from_raw(std::ptr::slice_from_raw_parts_mut(p, len)) });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn call(
        f: unsafe extern "C" fn(*const u8, usize) -> *mut u8,
        req: &str,
    ) -> (u32, String, Vec<Vec<f64>>) {
        let p = rsmc_alloc(req.len());
        // SAFETY: p has req.len() bytes
        unsafe { std::ptr::copy_nonoverlapping(req.as_ptr(), p, req.len()) };
        // SAFETY: a request written into rsmc_alloc's bytes
        let b = unsafe { f(p, req.len()) };
        // SAFETY: p from rsmc_alloc(req.len())
        unsafe { rsmc_free(p, req.len()) };
        // SAFETY: b is an answer block
        let len = unsafe { rsmc_block_len(b) };
        // SAFETY: b has len bytes
        let bytes = unsafe { std::slice::from_raw_parts(b, len) }.to_vec();
        // SAFETY: freed once
        unsafe { rsmc_block_free(b) };
        let [status, jl, rows, cols] = header(bytes.as_ptr());
        let json = String::from_utf8(bytes[16..16 + jl as usize].to_vec()).unwrap();
        let start = (16 + jl as usize).div_ceil(8) * 8;
        let data: Vec<f64> = bytes[start..]
            .chunks(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
            .collect();
        let cols: Vec<Vec<f64>> = (0..cols as usize)
            .map(|c| data[c * rows as usize..(c + 1) * rows as usize].to_vec())
            .collect();
        (status, json, cols)
    }

    #[test]
    fn a_run_through_the_bridge_is_the_library_run() {
        let req = r#"{"set": {"duration": 2.0, "simulation.metrics_tail": 0.5, "controller.lambda": 30}}"#;
        let (status, json, cols) = call(rsmc_run, req);
        assert_eq!(status, 0, "{json}");
        let v: serde_json::Value = serde_json::from_str(&json).unwrap();
        let mut sc = rsmc_sim::paper::Experiment::Step.scenario().unwrap();
        sc.set("simulation.metrics_tail", 0.5).unwrap();
        sc.set("duration", 2.0).unwrap();
        sc.set("controller.lambda", 30.0).unwrap();
        let r = rsmc_sim::run(&sc);
        assert_eq!(v["metrics"]["iae"].as_f64().unwrap(), r.output.metrics.iae);
        assert_eq!(cols.len(), rsmc_sim::sim::trace::COLUMNS.len());
        let q: Vec<f64> = r.output.trace.rows.iter().map(|row| row.q).collect();
        assert_eq!(cols[1], q);
        assert_eq!(v["status"], "completed");
    }

    #[test]
    fn bad_requests_answer_with_the_message() {
        let (status, json, cols) = call(rsmc_run, r#"{"set": {"controller.lambda": -1}}"#);
        assert_eq!(status, 2);
        assert!(cols.is_empty());
        assert!(
            json.contains("controller.lambda: = -1: must be > 0"),
            "{json}"
        );
        let text =
            include_str!("../../../scenarios/paper-step.toml").replace("\nm = 1.0", "\nm = -2.0");
        assert!(text.contains("m = -2.0"));
        let req = serde_json::json!({ "toml": text }).to_string();
        let (status, json, _) = call(rsmc_run, &req);
        assert_eq!(status, 2);
        assert!(json.contains("plant.m"), "{json}");
        let (status, json, _) = call(rsmc_run, "not json");
        assert_eq!(status, 2);
        assert!(json.contains("request: not JSON"), "{json}");
    }

    #[test]
    fn the_listing_has_ranges_for_the_sliders() {
        let (status, json, _) = call(rsmc_params, "{}");
        assert_eq!(status, 0);
        let v: serde_json::Value = serde_json::from_str(&json).unwrap();
        let lam = v
            .as_array()
            .unwrap()
            .iter()
            .find(|p| p["path"] == "controller.lambda")
            .unwrap();
        assert_eq!(lam["value"], 28.0);
        assert!(lam.to_string().contains("> 0"), "{lam}");
    }
}
