//! The recorded signals of a run, decimated, and their CSV form.

use std::fmt::Write as _;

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
    /// x̂1 (rad).
    pub x_hat1: f64,
    /// x̂2 (rad/s).
    pub x_hat2: f64,
    /// The plant's true f(x).
    pub f: f64,
    /// f̂.
    pub f_hat: f64,
    /// The plant's true g(x).
    pub g: f64,
    /// ĝ.
    pub g_hat: f64,
    /// u (N·m) as applied.
    pub u: f64,
    /// s: the sliding variable.
    pub s: f64,
    /// ỹ = y − x̂1.
    pub y_tilde: f64,
}

/// Column names of [`TraceRow`], in CSV order.
pub const COLUMNS: [&str; 16] = [
    "t", "q", "q_d", "e", "q_dot", "q_dot_d", "y", "x_hat1", "x_hat2", "f", "f_hat", "g", "g_hat",
    "u", "s", "y_tilde",
];

impl TraceRow {
    fn values(&self) -> [f64; 16] {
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

    /// CSV text with a header line; NaN (a signal the controller does not have) is written
    /// as an empty field.
    pub fn to_csv(&self) -> String {
        let mut out = String::with_capacity(self.rows.len() * 16 * 14 + 128);
        out.push_str(&COLUMNS.join(","));
        out.push('\n');
        for r in &self.rows {
            for (i, v) in r.values().iter().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                if v.is_finite() {
                    let _ = write!(out, "{v:.9e}");
                }
            }
            out.push('\n');
        }
        out
    }
}
