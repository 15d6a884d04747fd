//! Requirements in Signal Temporal Logic (docs/requirements.md): a formula over a trace's
//! signals, parsed from text ([`parse()`]) and given its quantitative (robustness) semantics on
//! the sampled trace ([`offline`]): ρ > 0 satisfied, ρ < 0 violated, |ρ| the margin.
//!
//! * [`ast`]: formulas and terms;
//! * [`parse`](mod@parse): the text form, with errors that name the column, the token and what was
//!   expected;
//! * [`offline`]: ρ at every sample of a whole trace, in discrete time (the semantics of
//!   rtamt's discrete-time offline monitor, cross-checked against it);
//! * [`online`]: the same robustness as a run goes, one sample at a time, in bounded memory.

pub mod ast;
pub mod offline;
pub mod online;
pub mod parse;

pub use ast::{Cmp, Formula, Interval, Term};
pub use offline::{period_of, robustness, Signals};
pub use online::Monitor;
pub use parse::{parse, StlError};
