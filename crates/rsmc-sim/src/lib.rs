//! # rsmc-sim
//!
//! Closed-loop simulation of the controllers of `rsmc-core`: scenarios (TOML), the engine
//! (continuous and sampled-data modes, fixed-step RK4 and an adaptive oracle), sensors and
//! disturbances, traces and performance indices. Studies (comparisons, the paper
//! reproduction, later tuning and Monte Carlo) are loops over [`run::run`].
#![warn(missing_docs)]

pub mod adaptive;
pub mod disturbance;
pub mod engine;
pub mod error;
pub mod metrics;
pub mod output;
pub mod run;
pub mod scenario;
pub mod sensor;
pub mod setup;
pub mod trace;
pub mod validate;

pub use error::{Error, ScenarioError};
pub use metrics::Metrics;
pub use run::{run, run_guarded, RunResult};
pub use scenario::Scenario;
