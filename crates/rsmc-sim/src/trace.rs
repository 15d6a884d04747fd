//! The recorded signals of a run, decimated, and their CSV form.
//!
//! Every column with its unit (docs/model.md §6 has the same table). Signals a controller
//! does not have are NaN in memory and empty in the CSV: the SMC and the PID have no x̂, f̂,
//! ĝ or ỹ, and the PID has no s.

/// One recorded instant. `u`, `s`, the estimates and ỹ are the values of the control law at
/// this sample (held until the next).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TraceRow {
    /// t (s).
    pub t: f64,
    /// q = x1 (rad).
    pub q: f64,
    /// q_d = x1d (rad).
    pub q_d: f64,
    /// e = q_d − q (rad), on the true output.
    pub e: f64,
    /// q̇ = x2 (rad/s).
    pub q_dot: f64,
    /// q̇_d (rad/s).
    pub q_dot_d: f64,
    /// y: the measured position (rad).
    pub y: f64,
    /// x̂1 (rad); NaN without an observer.
    pub x_hat1: f64,
    /// x̂2 (rad/s); NaN without an observer.
    pub x_hat2: f64,
    /// The plant's true f(x) (rad/s²).
    pub f: f64,
    /// f̂ = Ŵ1ᵀh (rad/s²); NaN without a network.
    pub f_hat: f64,
    /// The plant's true g(x) (1/(kg·m²)).
    pub g: f64,
    /// ĝ = Ŵ2ᵀh before the floor (1/(kg·m²)); NaN without a network.
    pub g_hat: f64,
    /// u (N·m) as applied.
    pub u: f64,
    /// s, the sliding variable (rad/s); NaN for the PID.
    pub s: f64,
    /// ỹ = y − x̂1 (rad); NaN without an observer.
    pub y_tilde: f64,
}

/// Column names of [`TraceRow`], in CSV order.
pub const COLUMNS: [&str; 16] = [
    "t", "q", "q_d", "e", "q_dot", "q_dot_d", "y", "x_hat1", "x_hat2", "f", "f_hat", "g", "g_hat",
    "u", "s", "y_tilde",
];

/// The unit of each column of [`COLUMNS`].
pub const UNITS: [&str; 16] = [
    "s",
    "rad",
    "rad",
    "rad",
    "rad/s",
    "rad/s",
    "rad",
    "rad",
    "rad/s",
    "rad/s²",
    "rad/s²",
    "1/(kg·m²)",
    "1/(kg·m²)",
    "N·m",
    "rad/s",
    "rad",
];

impl TraceRow {
    /// The row's values in [`COLUMNS`] order.
    pub fn values(&self) -> [f64; 16] {
        [
            self.t,
            self.q,
            self.q_d,
            self.e,
            self.q_dot,
            self.q_dot_d,
            self.y,
            self.x_hat1,
            self.x_hat2,
            self.f,
            self.f_hat,
            self.g,
            self.g_hat,
            self.u,
            self.s,
            self.y_tilde,
        ]
    }
}

/// A recorded run.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trace {
    /// The rows, in time order.
    pub rows: Vec<TraceRow>,
}

impl Trace {
    /// An empty trace with room for `n` rows.
    pub fn with_capacity(n: usize) -> Self {
        Self {
            rows: Vec::with_capacity(n),
        }
    }

    /// One column as a vector.
    pub fn column(&self, f: impl Fn(&TraceRow) -> f64) -> Vec<f64> {
        self.rows.iter().map(f).collect()
    }

    /// CSV text with a header line (through the `csv` crate); a NaN (a signal the controller
    /// does not have) is an empty field.
    pub fn to_csv(&self) -> String {
        let mut w = csv::Writer::from_writer(Vec::with_capacity(self.rows.len() * 16 * 16 + 128));
        let mut cell = String::with_capacity(24);
        let _ = w.write_record(COLUMNS);
        for r in &self.rows {
            for v in r.values() {
                cell.clear();
                if v.is_finite() {
                    use std::fmt::Write as _;
                    let _ = write!(cell, "{v:.9e}");
                }
                let _ = w.write_field(&cell);
            }
            let _ = w.write_record(None::<&[u8]>);
        }
        String::from_utf8(w.into_inner().unwrap_or_default()).unwrap_or_default()
    }
}
