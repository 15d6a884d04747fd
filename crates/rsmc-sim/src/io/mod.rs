//! Files: results written safely and the formats rsmc writes.
//!
//! * [`output`]: result directories, atomic writes, the manifest of finished units;
//! * [`stream`]: a run's trace streamed to disk (CSV, npy) as it is computed;
//! * [`envelope`]: the figures' decimation of a stream (first/lowest/highest/last per bin);
//! * [`report`]: tables, CSV text and the number formats of every report;
//! * [`columns`]: a trace file's columns read back (for `rsmc check`).

pub mod columns;
pub mod envelope;
pub mod output;
pub mod report;
pub mod stream;
