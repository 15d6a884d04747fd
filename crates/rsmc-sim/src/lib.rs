//! # rsmc-sim
//!
//! Closed-loop simulation of the controllers of `rsmc-core`, and the scenario model every
//! face of rsmc drives:
//!
//! ```text
//! file (TOML) ──schema──▶ ScenarioFile ──spec::resolve──▶ Scenario ──setup──▶ runtime
//!                                            ▲   │ validate (params' ranges)
//!                       params: get / set by dotted path (studies, Python, the page)
//! ```
//!
//! * the scenario model: [`schema`] (the file), [`spec`] (the resolved scenario, one source
//!   of defaults), [`params`] (dotted paths), [`validate`], [`scenario`] (text and files);
//! * the runtime, which knows nothing of files: [`engine`] (continuous and sampled-data
//!   modes over the core's closed-loop integrator), [`adaptive`] (an independent oracle),
//!   [`sensor`], [`disturbance`], [`trace`], [`metrics`]; [`setup`] builds it from a spec and
//!   [`run`] runs a spec;
//! * studies and their reports: [`paper`] (the reproduction as data), [`report`] (tables and
//!   CSV); [`output`] writes results safely.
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
pub mod scenario;
pub mod sim;
pub mod studies;

pub use error::{Error, ScenarioError};
pub use scenario::params::Value;
pub use scenario::spec::Scenario;
pub use sim::metrics::Metrics;
pub use sim::run::{run, run_all, run_guarded, run_guarded_into, run_into, RunResult};
