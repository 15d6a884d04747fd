//! # rsmc-core
//!
//! The mathematics of the RSMC-NQ-ARBFNN-O controller (Tan, Tien & Tung) as a `no_std`,
//! allocation-free library, generic over `f32` and `f64`. Everything here is a pure function
//! of its arguments or a small `Copy` state: the same code runs inside `rsmc-sim` on a PC and
//! inside a firmware loop on a robot's controller board.
//!
//! | topic | module | paper |
//! |---|---|---|
//! | scalar type | [`real`] | — |
//! | exp and sin with the platform's bits, inline | [`maths`] | — |
//! | single-link robot | [`plant`] | eqs. (1)–(3) |
//! | serial arms: RNEA, CRBA, ABA (Featherstone) | [`arm`] | — (docs/arms.md) |
//! | RBF network | [`rbf`] | eqs. (5), (7) |
//! | adaptive observer | [`observer`] | eqs. (8)–(10) |
//! | switching functions, reaching laws | [`switching`], [`reaching`] | eqs. (35), (37) |
//! | controllers | [`controller`], [`rsmc`], [`smc`], [`pid`] | eqs. (25)–(38) |
//! | reference trajectories | [`reference`](mod@reference) | — |
//! | fixed-step integration of controller states | [`ode`] | — |
//! | one step of plant + controller | [`closed_loop`] | — |
#![no_std]
#![warn(missing_docs)]
// `unsafe` only in `maths::glibc`, to run its FMA code after checking that the CPU has FMA.
#![deny(unsafe_code)]
// Index loops over several equal-length arrays read like the equations they implement.
#![allow(clippy::needless_range_loop)]

#[cfg(any(feature = "std", test))]
extern crate std;

pub mod arm;
pub mod closed_loop;
pub mod controller;
pub mod maths;
pub mod observer;
pub mod ode;
pub mod pid;
pub mod plant;
pub mod rbf;
pub mod reaching;
pub mod real;
pub mod reference;
pub mod rsmc;
pub mod smc;
pub mod switching;

pub use closed_loop::{closed_loop_rk4_step, IdealInputs, LoopInputs};
pub use controller::{Adaptation, ControlOutput, Controller, Measurement, Sampled};
pub use observer::{AdaptiveObserver, Leakage, ObserverParams, ObserverState, Projection};
pub use ode::OdeState;
pub use pid::{Pid, PidState};
pub use plant::{Plant, SingleLink};
pub use rbf::Rbf;
pub use reaching::{EtaAdaptation, ReachingLaw};
pub use real::Real;
pub use reference::{RefSample, Reference};
pub use rsmc::RsmcNq;
pub use smc::ClassicSmc;
pub use switching::Switching;
