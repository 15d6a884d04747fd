//! # rsmc-sim
//!
//! Closed-loop simulation of the controllers of `rsmc-core`, the scenario model every face of
//! rsmc drives, and the studies built on both. The folders are layers; each imports only the
//! ones listed before it (ARCHITECTURE.md has the map and the invariants, and
//! `tests/architecture.rs` checks them):
//!
//! * [`error`]: the crate's error kinds, each with its exit code;
//! * [`sim`]: the runtime — the engine, the reference solver (DOP853), sensor, disturbance,
//!   metrics, trace rows and recorders, the cancel token; plain values only, no file;
//! * [`scenario`]: the scenario model — the file schema, the resolved [`Scenario`], parameter
//!   paths and ranges, validation, the built-in scenarios, and `setup`, the one bridge from a
//!   scenario to the runtime;
//! * [`run`](mod@run): one scenario run through `setup` and the engine ([`run()`], [`RunResult`]);
//! * [`batch`]: the batched SIMD kernel, many scenarios in lanes, falling back to [`run()`] where a scenario is
//!   not supported;
//! * [`io`]: result directories and atomic writes, streamed trace files, the figures'
//!   envelope, tables and number formats, a trace file's columns read back;
//! * [`stl`]: requirements in Signal Temporal Logic, parsed, with their robustness on a trace;
//! * [`studies`]: Monte Carlo, sweeps and tuning over parameter paths;
//! * [`paper`]: the paper's experiments, checks, findings and Table 1 as data.
//!
//! ```text
//! file (TOML) ──scenario::schema──▶ ScenarioFile ──spec::resolve──▶ Scenario ──setup──▶ sim
//!                                          ▲   │ validate (params' ranges)
//!                  params: get / set by dotted path (studies, Python, the page, C)
//! ```
//!
//! ```
//! use rsmc_sim::{paper::Experiment, run, Value};
//! let mut sc = Experiment::Step.scenario()?; // scenarios/paper-step.toml, compiled in
//! sc.set("simulation.metrics_tail", 0.5)?;
//! sc.set("duration", 1.0)?;
//! sc.set("plant.m", 2.0)?; // checked like the file; a rejected set changes nothing
//! assert!(sc.set("controller.observer.k1", -1.0).is_err());
//! assert_eq!(sc.get("controller.observer.k1")?, Value::Float(400.0));
//! let r = run(&sc);
//! assert!(r.completed() && r.output.metrics.rise_time_s.is_some());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![warn(missing_docs)]

pub mod batch;
pub mod error;
pub mod io;
pub mod paper;
pub mod run;
pub mod scenario;
pub mod sim;
pub mod stl;
pub mod studies;

pub use error::{Error, ScenarioError};
pub use run::{
    run, run_all, run_guarded, run_guarded_into, run_guarded_with, run_into, RunResult, RunStatus,
};
pub use scenario::params::Value;
pub use scenario::spec::Scenario;
pub use sim::cancel::Cancel;
pub use sim::metrics::Metrics;
