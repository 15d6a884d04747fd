//! The scenario model — everything that knows a scenario file or a parameter path:
//!
//! ```text
//! file (TOML) ──schema──▶ ScenarioFile ──spec::resolve──▶ Scenario ──setup──▶ runtime (sim/)
//!                                            ▲   │ validate (params' ranges)
//!                       params: get / set by dotted path (studies, Python, the page, C)
//! ```
//!
//! * [`schema`]: the file as people write it (every field optional where a default exists);
//! * [`spec`]: the resolved [`Scenario`], typed, nothing left to default — the one source of
//!   defaults;
//! * [`params`]: every field by its dotted path, with type, unit, range and source;
//!   [`validate`] checks a scenario against those ranges;
//! * [`kinds`]: the names a scenario chooses between (reference shapes, controllers, …);
//! * [`nodes`]: the supported RBF node counts and the dispatch to the const-generic network;
//! * [`load`]: scenarios from text and files and back, with located messages;
//! * [`builtin`]: the scenarios compiled into every build (`builtin:paper-step`, …);
//! * [`urdf`]: serial arms from URDF files (roxmltree), with located messages;
//! * [`arm`]: arm scenarios (a URDF, the move, the controller with per-joint gains, the
//!   payload), every field a dotted path;
//! * [`setup`]: the only bridge to the runtime — builds the plant, controller, sensor,
//!   disturbance and loop configuration of `sim/` from a [`Scenario`].
//!
//! Only this folder knows TOML and URDF (and the studies' own file schemas, which embed parameter
//! paths); the runtime in `sim/` receives plain values.

pub mod arm;
pub mod builtin;
pub mod kinds;
pub mod load;
pub mod nodes;
pub mod params;
pub mod schema;
pub mod setup;
pub mod spec;
pub mod urdf;
pub mod validate;

pub use spec::Scenario;
