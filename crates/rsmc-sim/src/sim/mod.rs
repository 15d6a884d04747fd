//! The runtime: one closed loop simulated from plain values, knowing no file, no parameter
//! path, no result directory and no study.
//!
//! * [`engine`]: the fixed-step engine (continuous mode over the core's closed-loop RK4 step,
//!   sampled-data mode with the controller's own update), polling a [`cancel::Cancel`] token;
//! * [`dop853`]: the reference solver — the same loop as one smooth ODE solved by the
//!   adaptive Dormand–Prince 8(5,3) method of the `differential-equations` crate, an
//!   integrator independent of ours;
//! * [`sensor`], [`disturbance`]: the measurement and the torque disturbance d(t) of eq. (3);
//!   [`philox`]: the sensor's counter-based noise stream, drawn the same in lanes; [`pcg`]:
//!   its default PCG stream and normals with the state open, for the lanes to draw the same;
//! * [`vmath`]: exp, sin, tanh, ln as branch-free arithmetic, for loops over SIMD lanes (the
//!   batched engine's maths, and the counter-based noise's);
//! * [`metrics`]: the performance indices, accumulated step by step;
//! * [`trace`], [`record`]: the recorded rows and where they go (kept, discarded, streamed);
//! * [`cancel`]: the cancel token every long loop polls;
//! * [`arm`]: closed loops on serial arms (per-joint laws, computed torque).
//!
//! Running a resolved [`crate::Scenario`] — building these from it through `scenario::setup`
//! and dispatching to the typed simulation — is [`crate::run`](mod@crate::run), one floor up, so that nothing
//! here depends on the scenario model.

pub mod arm;
pub mod cancel;
pub mod disturbance;
pub mod dop853;
pub mod engine;
pub mod metrics;
pub mod pcg;
pub mod philox;
pub mod record;
pub mod sensor;
pub mod trace;
pub mod vmath;
