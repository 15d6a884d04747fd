//! `rsmc._rsmc`: the native half of the Python package `rsmc` (the Python half, in
//! `python/rsmc/`, gives it its Python names and docstrings). Every run and study releases the
//! GIL; every bad input raises `rsmc.ScenarioError` (a `ValueError`) with the message the CLI
//! prints, naming the parameter path, the value and the allowed range.

mod arm;

use std::path::Path;

use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::create_exception;
use pyo3::exceptions::{PyIOError, PyKeyboardInterrupt, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use rsmc_sim::sim::metrics::{MetricsAccumulator, StepSpec};
use rsmc_sim::{Error, RunResult, Value};

create_exception!(
    _rsmc,
    ScenarioError,
    PyValueError,
    "A scenario, study or argument that breaks a rule: the message names the parameter path, \
     the value and the allowed range."
);

fn to_py(e: Error) -> PyErr {
    match e {
        Error::Scenario(s) => ScenarioError::new_err(s.to_string()),
        Error::Io { .. } => PyIOError::new_err(e.to_string()),
        Error::Interrupted => PyKeyboardInterrupt::new_err("interrupted"),
        other => PyRuntimeError::new_err(other.to_string()),
    }
}

/// Runs `work` with the GIL released and Ctrl-C honoured: the work runs on a helper thread
/// while this one checks Python's signals every 50 ms. When a handler raises (Ctrl-C's
/// `KeyboardInterrupt`), the call's own cancel token is triggered, so its loops stop at their
/// next clean point — the engine within 4 096 steps, studies between chunks — the call waits
/// for that (a fraction of a second) and raises. The token belongs to this call alone: other
/// calls, in other threads, run on, and nothing is left to withdraw. A panic in the work
/// becomes a `RuntimeError`.
fn interruptible<T: Send>(
    py: Python<'_>,
    work: impl FnOnce(&rsmc_sim::Cancel) -> T + Send,
) -> PyResult<T> {
    use std::sync::mpsc::{channel, RecvTimeoutError};
    use std::time::Duration;
    let (tx, rx) = channel();
    let cancel = rsmc_sim::Cancel::new();
    let theirs = cancel.clone();
    std::thread::scope(|s| {
        s.spawn(move || {
            let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| work(&theirs)));
            let _ = tx.send(r);
        });
        let mut rx = rx;
        loop {
            let (got, back) = py.detach(move || (rx.recv_timeout(Duration::from_millis(50)), rx));
            rx = back;
            match got {
                Ok(Ok(v)) => return Ok(v),
                Ok(Err(_)) | Err(RecvTimeoutError::Disconnected) => {
                    return Err(PyRuntimeError::new_err(
                        "internal error in rsmc (please report): the run panicked",
                    ))
                }
                Err(RecvTimeoutError::Timeout) => {
                    if let Err(e) = py.check_signals() {
                        cancel.cancel();
                        let _ = py.detach(move || rx.recv());
                        return Err(e);
                    }
                }
            }
        }
    })
}

fn scenario_err(e: rsmc_sim::ScenarioError) -> PyErr {
    ScenarioError::new_err(e.to_string())
}

fn value_of(v: &Bound<'_, PyAny>, path: &str) -> PyResult<Value> {
    if let Ok(b) = v.cast::<pyo3::types::PyBool>() {
        return Ok(Value::Bool(b.is_true()));
    }
    if let Ok(i) = v.extract::<u64>() {
        // a whole number given to a float path is that float
        return Ok(
            match rsmc_sim::scenario::params::find(path).map(|d| d.ty()) {
                Some(rsmc_sim::scenario::params::ParamType::Float) => Value::Float(i as f64),
                _ => Value::Int(i),
            },
        );
    }
    if let Ok(x) = v.extract::<f64>() {
        return Ok(Value::Float(x));
    }
    if let Ok(s) = v.extract::<String>() {
        return Ok(Value::Choice(s));
    }
    Err(ScenarioError::new_err(format!(
        "{path}: = {}: must be a number, a bool or a name",
        v.repr().map(|r| r.to_string()).unwrap_or_default()
    )))
}

fn value_to_py<'py>(py: Python<'py>, v: Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::Float(x) => x.into_pyobject(py)?.into_any(),
        Value::Int(i) => i.into_pyobject(py)?.into_any(),
        Value::Bool(b) => pyo3::types::PyBool::new(py, b).to_owned().into_any(),
        Value::Choice(s) => s.into_pyobject(py)?.into_any(),
    })
}

/// A resolved scenario: every parameter has a value, reachable by its dotted path.
#[pyclass(module = "rsmc._rsmc")]
#[derive(Clone)]
pub struct Scenario {
    inner: rsmc_sim::Scenario,
}

#[pymethods]
impl Scenario {
    /// A built-in scenario by its file name: "paper-step", "paper-sine", "paper-step-m2", …
    #[staticmethod]
    fn builtin(name: &str) -> PyResult<Self> {
        if rsmc_sim::scenario::builtin::text(name).is_none() {
            return Err(ScenarioError::new_err(format!(
                "no built-in scenario \"{name}\"; one of {}",
                rsmc_sim::scenario::builtin::list()
            )));
        }
        Ok(Self {
            inner: rsmc_sim::scenario::builtin::scenario(name).map_err(to_py)?,
        })
    }

    /// From a scenario file (TOML).
    #[staticmethod]
    fn from_file(path: std::path::PathBuf) -> PyResult<Self> {
        Ok(Self {
            inner: rsmc_sim::Scenario::from_file(&path).map_err(to_py)?,
        })
    }

    /// From TOML text.
    #[staticmethod]
    #[pyo3(signature = (text, name = "<string>"))]
    fn from_toml(text: &str, name: &str) -> PyResult<Self> {
        Ok(Self {
            inner: rsmc_sim::Scenario::from_toml(text, name).map_err(scenario_err)?,
        })
    }

    /// From the JSON text of a dict laid out as the TOML file.
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<Self> {
        let v: toml::Value = serde_json::from_str(text)
            .map_err(|e| ScenarioError::new_err(format!("<dict>: {e}")))?;
        let mut t =
            toml::to_string(&v).map_err(|e| ScenarioError::new_err(format!("<dict>: {e}")))?;
        if t.trim().is_empty() {
            // an empty dict: every field at its default (an empty *file* is refused as a
            // likely mistake; a dict is built on purpose)
            t = format!("name = \"{}\"\n", rsmc_sim::scenario::schema::DEFAULT_NAME);
        }
        Self::from_toml(&t, "<dict>")
    }

    /// The value at a dotted path.
    fn get<'py>(&self, py: Python<'py>, path: &str) -> PyResult<Bound<'py, PyAny>> {
        value_to_py(py, self.inner.get(path).map_err(scenario_err)?)
    }

    /// Sets the value at a dotted path, checked as in a file (a rejected value changes nothing).
    fn set(&mut self, path: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
        let v = value_of(value, path)?;
        self.inner.set(path, v).map_err(scenario_err)
    }

    fn __getitem__<'py>(&self, py: Python<'py>, path: &str) -> PyResult<Bound<'py, PyAny>> {
        self.get(py, path)
    }

    fn __setitem__(&mut self, path: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
        self.set(path, value)
    }

    /// Every parameter: a list of dicts with path, type, value, default, range, unit, source.
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let json = serde_json::to_string(&rsmc_sim::scenario::params::list(&self.inner))
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        let json_mod = py.import("json")?;
        Ok(json_mod
            .call_method1("loads", (json,))?
            .cast_into::<PyList>()?)
    }

    /// The scenario as TOML text with every default written out.
    fn to_toml(&self) -> String {
        self.inner.to_toml()
    }

    /// Its name.
    #[getter]
    fn name(&self) -> String {
        self.inner.name.clone()
    }

    /// Runs it (the GIL released): a Result. With `trace=False` no row is kept — metrics,
    /// counters and notes only, in memory that does not grow with the run.
    #[pyo3(signature = (trace = true))]
    fn run(&self, py: Python<'_>, trace: bool) -> PyResult<RunOut> {
        let sc = self.inner.clone();
        let r = interruptible(py, move |cancel| {
            if trace {
                rsmc_sim::run_guarded_with(&sc, cancel)
            } else {
                rsmc_sim::run_guarded_into(&sc, &mut rsmc_sim::sim::record::Discard, cancel)
            }
        })?;
        Ok(RunOut { inner: r })
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario(name={:?}, controller={:?}, duration={} s, dt={} s)",
            self.inner.name,
            self.inner.controller.display_name(),
            self.inner.duration,
            self.inner.simulation.dt
        )
    }
}

/// The result of a run: traced signals as numpy arrays, the metrics as a dict.
#[pyclass(module = "rsmc._rsmc", name = "Result")]
pub struct RunOut {
    inner: RunResult,
}

fn metrics_dict<'py>(py: Python<'py>, m: &rsmc_sim::Metrics) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (name, f) in rsmc_sim::studies::montecarlo::METRICS.iter() {
        d.set_item(*name, f(m))?;
    }
    d.set_item("tail_window_s", m.tail_window_s)?;
    d.set_item("duration_s", m.duration_s)?;
    Ok(d)
}

#[pymethods]
impl RunOut {
    /// completed | failed | interrupted.
    #[getter]
    fn status(&self) -> &'static str {
        self.inner.status_word()
    }

    /// Notes of the run (smoothing, failures, saturation).
    #[getter]
    fn notes(&self) -> Vec<String> {
        self.inner.notes.clone()
    }

    /// The metrics (None where a metric does not exist, a rise never reached, say).
    #[getter]
    fn metrics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        metrics_dict(py, &self.inner.output.metrics)
    }

    /// Counters: steps, g_floor_steps, saturated_steps, nonfinite_steps.
    #[getter]
    fn counters<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let c = &self.inner.output.counters;
        let d = PyDict::new(py);
        d.set_item("steps", c.steps)?;
        d.set_item("g_floor_steps", c.g_floor_steps)?;
        d.set_item("saturated_steps", c.saturated_steps)?;
        d.set_item("nonfinite_steps", c.nonfinite_steps)?;
        Ok(d)
    }

    /// Every traced signal as a float64 array (the columns of trace.csv), keyed by name.
    #[getter]
    fn signals<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let rows = &self.inner.output.trace.rows;
        let d = PyDict::new(py);
        let n = rsmc_sim::sim::trace::COLUMNS.len();
        let mut cols: Vec<Vec<f64>> = (0..n).map(|_| Vec::with_capacity(rows.len())).collect();
        for r in rows {
            for (c, v) in cols.iter_mut().zip(r.values()) {
                c.push(v);
            }
        }
        for (name, col) in rsmc_sim::sim::trace::COLUMNS.iter().zip(cols) {
            d.set_item(*name, PyArray1::from_vec(py, col))?;
        }
        Ok(d)
    }

    /// The units of the signals, keyed by name.
    #[getter]
    fn units<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (n, u) in rsmc_sim::sim::trace::COLUMNS
            .iter()
            .zip(rsmc_sim::sim::trace::UNITS)
        {
            d.set_item(*n, u)?;
        }
        Ok(d)
    }

    /// The scenario as run.
    #[getter]
    fn scenario(&self) -> Scenario {
        Scenario {
            inner: self.inner.scenario.clone(),
        }
    }

    fn __repr__(&self) -> String {
        let m = &self.inner.output.metrics;
        format!(
            "Result(scenario={:?}, status={:?}, iae={:.6}, samples={})",
            self.inner.scenario.name,
            self.inner.status_word(),
            m.iae,
            self.inner.output.trace.rows.len()
        )
    }
}

/// Runs several scenarios on every core (the GIL released), in order.
#[pyfunction]
fn run_many(py: Python<'_>, scenarios: Vec<PyRef<'_, Scenario>>) -> PyResult<Vec<RunOut>> {
    let scs: Vec<rsmc_sim::Scenario> = scenarios.iter().map(|s| s.inner.clone()).collect();
    let rs = interruptible(py, move |cancel| rsmc_sim::run_all(&scs, cancel))?;
    Ok(rs.into_iter().map(|r| RunOut { inner: r }).collect())
}

/// Refuses a non-finite sample, naming the argument and the first bad index: a metric over
/// NaN would be NaN (or a rise "never reached") without saying why.
fn finite(name: &str, v: &[f64]) -> PyResult<()> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(i) => Err(ScenarioError::new_err(format!(
            "{name}[{i}] = {}: every sample must be finite ({} of {} are not)",
            v[i],
            v.iter().filter(|x| !x.is_finite()).count(),
            v.len()
        ))),
        None => Ok(()),
    }
}

/// Step metrics, IAE/ISE/ITAE, RMSE and a chattering index on any (t, y) data.
#[pyfunction]
#[pyo3(signature = (t, y, reference, u = None, step_time = 0.0, tail = None))]
fn metrics<'py>(
    py: Python<'py>,
    t: PyReadonlyArray1<'py, f64>,
    y: PyReadonlyArray1<'py, f64>,
    reference: &Bound<'py, PyAny>,
    u: Option<PyReadonlyArray1<'py, f64>>,
    step_time: f64,
    tail: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let t = t.as_slice()?;
    let y = y.as_slice()?;
    let n = t.len();
    if n < 2 || y.len() != n {
        return Err(ScenarioError::new_err(format!(
            "t and y: {} and {} samples: need the same number, at least 2",
            n,
            y.len()
        )));
    }
    finite("t", t)?;
    if let Some(i) = t.windows(2).position(|w| w[1] <= w[0]) {
        return Err(ScenarioError::new_err(format!(
            "t[{}] = {} after t[{i}] = {}: t must be strictly increasing",
            i + 1,
            t[i + 1],
            t[i]
        )));
    }
    finite("y", y)?;
    if !step_time.is_finite() {
        return Err(ScenarioError::new_err(format!(
            "step_time = {step_time}: must be finite (s)"
        )));
    }
    // the reference: a number (a step to that value at step_time) or an array
    let (r_arr, step): (Vec<f64>, Option<StepSpec>) = if let Ok(x) = reference.extract::<f64>() {
        if !x.is_finite() {
            return Err(ScenarioError::new_err(format!(
                "reference = {x}: a step's final value must be finite (rad)"
            )));
        }
        let r = t
            .iter()
            .map(|&ti| if ti >= step_time { x } else { 0.0 })
            .collect();
        (
            r,
            Some(StepSpec {
                t0: step_time,
                final_value: x,
            }),
        )
    } else {
        let a: PyReadonlyArray1<'py, f64> = reference.extract().map_err(|_| {
            ScenarioError::new_err("reference: must be a number (a step) or a float64 array")
        })?;
        let v = a.as_slice()?.to_vec();
        if v.len() != n {
            return Err(ScenarioError::new_err(format!(
                "reference: {} samples, t has {n}",
                v.len()
            )));
        }
        finite("reference", &v)?;
        (v, None)
    };
    let u_vec = match u {
        Some(a) => {
            let v = a.as_slice()?.to_vec();
            if v.len() != n {
                return Err(ScenarioError::new_err(format!(
                    "u: {} samples, t has {n}",
                    v.len()
                )));
            }
            finite("u", &v)?;
            v
        }
        None => vec![0.0; n],
    };
    let duration = t[n - 1] - t[0];
    let tail = tail.unwrap_or(0.2 * duration);
    if !(tail > 0.0 && tail <= duration) {
        return Err(ScenarioError::new_err(format!(
            "tail = {tail}: must be in (0, duration = {duration}] s"
        )));
    }
    let mut acc = MetricsAccumulator::new(t[n - 1], tail, step);
    for i in 0..n {
        acc.push(t[i], y[i], r_arr[i], u_vec[i]);
    }
    metrics_dict(py, &acc.finish())
}

/// A Monte Carlo study file run on every core: a dict of arrays (one entry per sample) and
/// the summary.
#[pyfunction]
#[pyo3(signature = (path, samples = None, seed = None, out = None, shard = None, force = false))]
fn montecarlo<'py>(
    py: Python<'py>,
    path: &str,
    samples: Option<u64>,
    seed: Option<u64>,
    out: Option<std::path::PathBuf>,
    shard: Option<&str>,
    force: bool,
) -> PyResult<Bound<'py, PyDict>> {
    use rsmc_sim::studies::montecarlo as mc;
    let mut study = mc::Study::from_file(Path::new(path)).map_err(to_py)?;
    if let Some(n) = samples {
        study.set_samples(n).map_err(to_py)?;
    }
    if let Some(s) = seed {
        study.file.seed = s;
    }
    let shard: Option<rsmc_sim::studies::chunked::Shard> = match shard {
        Some(t) => Some(
            t.parse()
                .map_err(|e: String| ScenarioError::new_err(e.replace("--shard", "shard =")))?,
        ),
        None => None,
    };
    if shard.is_some() && out.is_none() {
        return Err(ScenarioError::new_err(
            "shard: needs out=DIR (a shard is written for rsmc.merge to join)",
        ));
    }
    let (study, all) = match out {
        // into a directory: resumable (the same call after an interruption goes on where it
        // stopped), optionally one shard
        Some(dir) => {
            let st = study.clone();
            let (study, run) = interruptible(py, move |cancel| {
                mc::run_in_dir(st, shard, &dir, force, cancel, &|_, _| {}).and_then(
                    |(mut d, study, run)| {
                        d.finish(run.interrupted)?;
                        Ok((study, run))
                    },
                )
            })?
            .map_err(to_py)?;
            if run.interrupted {
                return Err(PyKeyboardInterrupt::new_err(
                    "interrupted; the finished chunks are kept and the same call resumes",
                ));
            }
            (study, run.samples)
        }
        None => {
            let st = study.clone();
            let all = interruptible(py, move |cancel| {
                mc::run_range(&st, 0..st.file.samples, cancel)
            })?;
            if all
                .iter()
                .any(|s| s.status == rsmc_sim::RunStatus::Interrupted)
            {
                return Err(PyKeyboardInterrupt::new_err("interrupted"));
            }
            (study, all)
        }
    };
    samples_dict(py, &study, &all)
}

/// The shard directories of one Monte Carlo study (`montecarlo(..., out=DIR, shard="K/N")`)
/// joined into `out`: the files and arrays of one unsharded run.
#[pyfunction]
#[pyo3(signature = (dirs, out, force = false))]
fn merge<'py>(
    py: Python<'py>,
    dirs: Vec<std::path::PathBuf>,
    out: std::path::PathBuf,
    force: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let (mut d, study, run) =
        rsmc_sim::studies::montecarlo::merge_dirs(&dirs, &out, force).map_err(to_py)?;
    d.finish(false).map_err(to_py)?;
    samples_dict(py, &study, &run.samples)
}

/// A study's samples as arrays, with the summary.
fn samples_dict<'py>(
    py: Python<'py>,
    study: &rsmc_sim::studies::montecarlo::Study,
    all: &[rsmc_sim::studies::montecarlo::Sample],
) -> PyResult<Bound<'py, PyDict>> {
    let summary = rsmc_sim::studies::montecarlo::summarize(study, all);
    let d = PyDict::new(py);
    d.set_item(
        "index",
        PyArray1::from_vec(py, all.iter().map(|s| s.index).collect()),
    )?;
    d.set_item(
        "seed",
        PyArray1::from_vec(py, all.iter().map(|s| s.seed).collect()),
    )?;
    d.set_item(
        "passed",
        PyArray1::from_vec(py, all.iter().map(|s| s.passed).collect()),
    )?;
    d.set_item(
        "status",
        all.iter().map(|s| s.status.name()).collect::<Vec<_>>(),
    )?;
    let vals = PyDict::new(py);
    for (k, (p, _)) in study.vary.iter().enumerate() {
        vals.set_item(
            p,
            PyArray1::from_vec(py, all.iter().map(|s| s.values[k]).collect()),
        )?;
    }
    d.set_item("values", vals)?;
    let ms = PyDict::new(py);
    for (k, name) in study.metric_names.iter().enumerate() {
        ms.set_item(
            name,
            PyArray1::from_vec(py, all.iter().map(|s| s.metrics[k]).collect()),
        )?;
    }
    d.set_item("metrics", ms)?;
    let json =
        serde_json::to_string(&summary).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    d.set_item(
        "summary",
        py.import("json")?.call_method1("loads", (json,))?,
    )?;
    Ok(d)
}

/// A sweep file run on every core: a dict with the case names, the axes and one array per
/// metric shaped (cases, len(axis 0)[, len(axis 1)]) flattened in that order.
#[pyfunction]
fn sweep<'py>(py: Python<'py>, path: &str) -> PyResult<Bound<'py, PyDict>> {
    let sw = rsmc_sim::studies::sweep::Sweep::from_file(Path::new(path)).map_err(to_py)?;
    let s2 = sw.clone();
    let points = interruptible(py, move |cancel| s2.run_range(0..s2.len(), cancel))?;
    if points
        .iter()
        .any(|p| p.status == rsmc_sim::RunStatus::Interrupted)
    {
        return Err(PyKeyboardInterrupt::new_err("interrupted"));
    }
    let d = PyDict::new(py);
    d.set_item(
        "cases",
        sw.cases.iter().map(|(n, _)| n.clone()).collect::<Vec<_>>(),
    )?;
    let axes = PyList::empty(py);
    for a in &sw.axes {
        let ad = PyDict::new(py);
        ad.set_item("path", &a.path)?;
        ad.set_item("values", PyArray1::from_vec(py, a.numeric()))?;
        axes.append(ad)?;
    }
    d.set_item("axes", axes)?;
    let mut shape = vec![sw.cases.len()];
    shape.extend(sw.axes.iter().map(|a| a.values.len()));
    d.set_item("shape", shape)?;
    d.set_item(
        "status",
        points.iter().map(|p| p.status.name()).collect::<Vec<_>>(),
    )?;
    let ms = PyDict::new(py);
    for (k, m) in sw.metrics.iter().enumerate() {
        ms.set_item(
            m,
            PyArray1::from_vec(py, points.iter().map(|p| p.metrics[k]).collect()),
        )?;
    }
    d.set_item("metrics", ms)?;
    Ok(d)
}

/// A tuning file run: the best parameters, the costs, and the history as arrays.
#[pyfunction]
fn tune<'py>(py: Python<'py>, path: &str) -> PyResult<Bound<'py, PyDict>> {
    let t = rsmc_sim::studies::tune::Tuning::from_file(Path::new(path)).map_err(to_py)?;
    let t2 = t.clone();
    let o = interruptible(py, move |cancel| {
        rsmc_sim::studies::tune::run(&t2, &|_, _, _| {}, cancel)
    })?;
    if o.interrupted {
        return Err(PyKeyboardInterrupt::new_err("interrupted"));
    }
    let d = PyDict::new(py);
    let best = PyDict::new(py);
    let initial = PyDict::new(py);
    for (i, p) in t.file.param.iter().enumerate() {
        best.set_item(&p.path, o.best.x[i])?;
        initial.set_item(&p.path, o.initial.x[i])?;
    }
    d.set_item("best", best)?;
    d.set_item("initial", initial)?;
    d.set_item("best_cost", o.best.cost)?;
    d.set_item("initial_cost", o.initial.cost)?;
    d.set_item(
        "cost",
        PyArray1::from_vec(py, o.history.iter().map(|e| e.cost).collect()),
    )?;
    d.set_item(
        "generation",
        PyArray1::from_vec(py, o.history.iter().map(|e| e.generation as u64).collect()),
    )?;
    let xs = PyDict::new(py);
    for (i, p) in t.file.param.iter().enumerate() {
        xs.set_item(
            &p.path,
            PyArray1::from_vec(py, o.history.iter().map(|e| e.x[i]).collect()),
        )?;
    }
    d.set_item("x", xs)?;
    let sc = rsmc_sim::studies::tune::best_scenario(&t, &o).map_err(to_py)?;
    // the best parameters as a scenario file's text (a single link's or an arm's), and a
    // single link's as a Scenario object to run
    d.set_item("best_toml", sc.to_toml())?;
    match sc {
        rsmc_sim::studies::subject::Subject::Link(l) => {
            d.set_item("best_scenario", Scenario { inner: *l })?
        }
        rsmc_sim::studies::subject::Subject::Arm(_) => d.set_item("best_scenario", py.None())?,
    }
    // the tuned against the initial parameters: the tuning plants, the compared scenarios,
    // the held-out plants
    let (t3, o3) = (t.clone(), o.clone());
    let cmp = interruptible(py, move |cancel| {
        rsmc_sim::studies::tune::compare(&t3, &o3, cancel)
    })?;
    let rows = pyo3::types::PyList::empty(py);
    for c in &cmp {
        let row = PyDict::new(py);
        row.set_item("plants", &c.label)?;
        row.set_item("initial_cost", c.initial.cost)?;
        row.set_item("tuned_cost", c.tuned.cost)?;
        let (mi, mt) = (PyDict::new(py), PyDict::new(py));
        for (k, name) in t.metrics.iter().enumerate() {
            mi.set_item(name, c.initial.metrics[k])?;
            mt.set_item(name, c.tuned.metrics[k])?;
        }
        row.set_item("initial_metrics", mi)?;
        row.set_item("tuned_metrics", mt)?;
        rows.append(row)?;
    }
    d.set_item("comparison", rows)?;
    Ok(d)
}

/// The paper's reproduction (every experiment on every core): Table 1 as a list of rows (dicts
/// by column) and the acceptance checks as (text, passed) pairs.
#[pyfunction]
fn reproduce<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
    let exps = rsmc_sim::paper::scenarios().map_err(to_py)?;
    let study = interruptible(py, move |cancel| {
        let scs: Vec<rsmc_sim::Scenario> = exps.iter().map(|(_, s)| s.clone()).collect();
        let rs = rsmc_sim::run_all(&scs, cancel);
        rsmc_sim::paper::Study {
            runs: exps.iter().map(|(e, _)| *e).zip(rs).collect(),
        }
    })?;
    let rep = study.report();
    let d = PyDict::new(py);
    let rows = PyList::empty(py);
    for r in &rep.table1.rows {
        let row = PyDict::new(py);
        for (h, c) in rep.table1.header.iter().zip(r) {
            row.set_item(h, c)?;
        }
        rows.append(row)?;
    }
    d.set_item("table1", rows)?;
    d.set_item(
        "checks",
        rep.checks
            .iter()
            .map(|c| (c.text.clone(), c.passed))
            .collect::<Vec<_>>(),
    )?;
    d.set_item("failures", rep.failures.clone())?;
    Ok(d)
}

/// The node counts the network supports.
#[pyfunction]
fn supported_nodes() -> Vec<usize> {
    rsmc_sim::scenario::nodes::SUPPORTED_NODES.to_vec()
}

/// The robustness of requirement `spec` (Signal Temporal Logic, docs/requirements.md) at every
/// sample of a trace: `t` the sample times (a fixed period), `signals` the columns by name.
/// ScenarioError names the column and token of a requirement that does not parse, an unknown
/// signal, a period that is not fixed, a column of another length.
#[pyfunction]
fn stl<'py>(
    py: Python<'py>,
    spec: &str,
    t: Vec<f64>,
    signals: std::collections::BTreeMap<String, Vec<f64>>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    use rsmc_sim::stl;
    let f = stl::parse(spec).map_err(|e| ScenarioError::new_err(format!("spec: {e}")))?;
    let dt = stl::period_of(&t).map_err(|e| ScenarioError::new_err(format!("t: {e}")))?;
    let cols: Vec<(String, Vec<f64>)> = signals.into_iter().collect();
    let rho = stl::robustness(&f, &cols, t.len(), dt)
        .map_err(|e| ScenarioError::new_err(format!("spec: {e}")))?;
    Ok(PyArray1::from_vec(py, rho))
}

#[pymodule]
fn _rsmc(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("ScenarioError", m.py().get_type::<ScenarioError>())?;
    m.add_class::<Scenario>()?;
    m.add_class::<RunOut>()?;
    m.add_class::<arm::Arm>()?;
    m.add_class::<arm::ArmController>()?;
    m.add_function(wrap_pyfunction!(arm::run_arm, m)?)?;
    m.add_function(wrap_pyfunction!(run_many, m)?)?;
    m.add_function(wrap_pyfunction!(merge, m)?)?;
    m.add_function(wrap_pyfunction!(metrics, m)?)?;
    m.add_function(wrap_pyfunction!(montecarlo, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(tune, m)?)?;
    m.add_function(wrap_pyfunction!(stl, m)?)?;
    m.add_function(wrap_pyfunction!(reproduce, m)?)?;
    m.add_function(wrap_pyfunction!(supported_nodes, m)?)?;
    Ok(())
}
