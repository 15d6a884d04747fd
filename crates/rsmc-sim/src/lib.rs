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
#![warn(missing_docs)]

pub mod adaptive;
pub mod disturbance;
pub mod engine;
pub mod error;
pub mod kinds;
pub mod metrics;
pub mod nodes;
pub mod output;
pub mod paper;
pub mod params;
pub mod report;
pub mod run;
pub mod scenario;
pub mod schema;
pub mod sensor;
pub mod setup;
pub mod spec;
pub mod trace;
pub mod validate;

pub use error::{Error, ScenarioError};
pub use metrics::Metrics;
pub use params::Value;
pub use run::{run, run_guarded, RunResult};
pub use spec::Scenario;
