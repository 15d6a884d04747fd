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

    /// The value of column `i` of [`COLUMNS`] (NaN past the end).
    #[inline]
    pub fn value(&self, i: usize) -> f64 {
        match i {
            0 => self.t,
            1 => self.q,
            2 => self.q_d,
            3 => self.e,
            4 => self.q_dot,
            5 => self.q_dot_d,
            6 => self.y,
            7 => self.x_hat1,
            8 => self.x_hat2,
            9 => self.f,
            10 => self.f_hat,
            11 => self.g,
            12 => self.g_hat,
            13 => self.u,
            14 => self.s,
            15 => self.y_tilde,
            _ => f64::NAN,
        }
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

    /// The trace as a NumPy `.npy` file (format 1.0): a structured array with one little-endian
    /// float64 field per column, named as in the CSV, so `np.load("trace.npy")["q"]` is q.
    /// Every bit is kept (NaN where a signal does not exist), at about half the CSV's size
    /// (128 bytes a row); chosen over Arrow IPC or `.npz` because it needs no library on either side
    /// (numpy reads it, and writing it is a header and the raw rows).
    pub fn to_npy(&self) -> Vec<u8> {
        let mut out = npy_header(self.rows.len() as u64);
        out.reserve(self.rows.len() * NPY_ROW_BYTES);
        for r in &self.rows {
            npy_row(&mut out, r);
        }
        out
    }

    /// CSV text with a header line (through the `csv` crate); a NaN (a signal the controller
    /// does not have) is an empty field.
    pub fn to_csv(&self) -> String {
        let mut w = csv::Writer::from_writer(Vec::with_capacity(self.rows.len() * 16 * 16 + 128));
        let mut cell = String::with_capacity(24);
        let _ = w.write_record(COLUMNS);
        for r in &self.rows {
            let _ = csv_row(&mut w, &mut cell, r);
        }
        String::from_utf8(w.into_inner().unwrap_or_default()).unwrap_or_default()
    }
}

/// Bytes of one row in `.npy`.
pub const NPY_ROW_BYTES: usize = 8 * COLUMNS.len();

/// The `.npy` header (magic, version 1.0, length, the dictionary) of a trace of `rows` rows.
/// Its length does not depend on `rows` (the dictionary is padded as for the largest count),
/// so a file streamed with a first guess can have its header rewritten in place at the end.
pub(crate) fn npy_header(rows: u64) -> Vec<u8> {
    let dict = |n: u64| {
        let fields: Vec<String> = COLUMNS.iter().map(|c| format!("('{c}', '<f8')")).collect();
        format!(
            "{{'descr': [{}], 'fortran_order': False, 'shape': ({n},), }}",
            fields.join(", ")
        )
    };
    // magic (6) + version (2) + length (2) + dictionary + newline, a multiple of 64
    let total = (10 + dict(u64::MAX).len() + 1).next_multiple_of(64);
    let mut header = dict(rows);
    while 10 + header.len() + 1 < total {
        header.push(' ');
    }
    header.push('\n');
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"\x93NUMPY\x01\x00");
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    out
}

/// Appends one row's `.npy` bytes.
#[inline]
pub(crate) fn npy_row(out: &mut Vec<u8>, r: &TraceRow) {
    for v in r.values() {
        out.extend_from_slice(&v.to_le_bytes());
    }
}

/// Writes one CSV record of a row (ten significant digits; NaN as an empty field); `cell` is
/// scratch space.
pub(crate) fn csv_row<W: std::io::Write>(
    w: &mut csv::Writer<W>,
    cell: &mut String,
    r: &TraceRow,
) -> csv::Result<()> {
    use std::fmt::Write as _;
    for v in r.values() {
        cell.clear();
        if v.is_finite() {
            let _ = write!(cell, "{v:.9e}");
        }
        w.write_field(&*cell)?;
    }
    w.write_record(None::<&[u8]>)
}

impl Trace {
    /// The RMS of `f` over the rows with `t ≥ from`, its non-finite values left out (a signal
    /// a controller does not have, f̂ of the SMC say, is NaN); `None` when no value is left.
    pub fn rms_from(&self, from: f64, f: impl Fn(&TraceRow) -> f64) -> Option<f64> {
        let (mut s, mut n) = (0.0, 0usize);
        for row in self.rows.iter().filter(|row| row.t >= from) {
            let v = f(row);
            if v.is_finite() {
                s += v * v;
                n += 1;
            }
        }
        (n > 0).then(|| (s / n as f64).sqrt())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn npy_has_numpy_s_header_and_every_bit() {
        let row = TraceRow {
            t: 0.5,
            q: f64::NAN,
            ..Default::default()
        };
        let tr = Trace { rows: vec![row; 3] };
        let b = tr.to_npy();
        assert_eq!(&b[..8], b"\x93NUMPY\x01\x00");
        let hl = u16::from_le_bytes([b[8], b[9]]) as usize;
        assert_eq!((10 + hl) % 64, 0);
        let h = std::str::from_utf8(&b[10..10 + hl]).unwrap();
        assert!(
            h.starts_with("{'descr': [('t', '<f8'), ('q', '<f8')"),
            "{h}"
        );
        assert!(h.contains("'shape': (3,)") && h.ends_with('\n'), "{h}");
        assert_eq!(b.len(), 10 + hl + 3 * 8 * COLUMNS.len());
        let t = f64::from_le_bytes(b[10 + hl..18 + hl].try_into().unwrap());
        let q = f64::from_le_bytes(b[18 + hl..26 + hl].try_into().unwrap());
        assert_eq!(t, 0.5);
        assert!(q.is_nan());
    }
}
