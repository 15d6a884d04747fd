//! Decimation for drawing that keeps a signal's envelope, in bounded memory.
//!
//! The x axis is cut into bins, and each bin keeps, for each ordinate, its first, lowest,
//! highest and last drawable sample (ties go to the earliest) — so a chattering u keeps its
//! true envelope (an average would hide it) and the samples kept do not grow with the number
//! pushed. Every sample kept is a real one, in x order.
//!
//! Two ways to bin:
//! * [`Envelope::fixed`]: `columns` bins over a known [x0, x1] (a figure's pixel columns);
//! * [`Envelope::growing`]: bins of a first width that double whenever the samples outrun
//!   `capacity` bins (adjacent bins merged pairwise, which is exact for first, lowest, highest
//!   and last). A run whose length is not known in advance — one that may fail or be
//!   interrupted — ends with between `capacity / 2` and `capacity` bins over what it covered.

use crate::sim::trace::TraceRow;

/// Values beyond this magnitude are not drawn (and not kept): a diverged run's 1e308 would
/// leave no resolution for anything else.
pub const DRAW_LIMIT: f64 = 1e12;

/// A point that can be drawn: finite and within [`DRAW_LIMIT`].
#[inline]
pub fn drawable(x: f64, y: f64) -> bool {
    x.is_finite() && y.is_finite() && x.abs() <= DRAW_LIMIT && y.abs() <= DRAW_LIMIT
}

/// A sample: an abscissa and `N` ordinates.
pub trait Sample<const N: usize>: Copy {
    /// The abscissa (time).
    fn x(&self) -> f64;
    /// The ordinates.
    fn ys(&self) -> [f64; N];
}

impl Sample<1> for (f64, f64) {
    #[inline]
    fn x(&self) -> f64 {
        self.0
    }
    #[inline]
    fn ys(&self) -> [f64; 1] {
        [self.1]
    }
}

/// A trace row's 15 signals (every column but t).
impl Sample<15> for TraceRow {
    #[inline]
    fn x(&self) -> f64 {
        self.t
    }
    #[inline]
    fn ys(&self) -> [f64; 15] {
        let v = self.values();
        std::array::from_fn(|j| v[j + 1])
    }
}

/// An arm's control sample: q, q_d, τ and ĝ of every joint slot (4 × MAX_JOINTS signals;
/// slots past the arm's n are zero).
impl Sample<{ 4 * rsmc_core::arm::MAX_JOINTS }> for crate::sim::arm::ArmSample {
    #[inline]
    fn x(&self) -> f64 {
        self.t
    }
    #[inline]
    fn ys(&self) -> [f64; 4 * rsmc_core::arm::MAX_JOINTS] {
        const J: usize = rsmc_core::arm::MAX_JOINTS;
        std::array::from_fn(|k| [&self.q, &self.q_d, &self.u, &self.g_hat][k / J][k % J])
    }
}

const NONE: u8 = u8::MAX;
const FIRST: usize = 0;
const LO: usize = 1;
const HI: usize = 2;
const LAST: usize = 3;

/// One bin: its kept samples (in x order) and, per ordinate, the indices of the first,
/// lowest, highest and last drawable one (`NONE` when it has none), with the extreme values.
#[derive(Clone, Debug)]
struct Bin<S, const N: usize> {
    rows: Vec<S>,
    ext: [[u8; 4]; N],
    lo: [f64; N],
    hi: [f64; N],
}

impl<S: Sample<N>, const N: usize> Bin<S, N> {
    /// Samples held before unreferenced ones are dropped (at most 4 per ordinate are
    /// referenced, so a merge of two bins stays below `NONE`).
    const COMPACT_AT: usize = 4 * N + 8;

    fn new() -> Self {
        Self {
            rows: Vec::new(),
            ext: [[NONE; 4]; N],
            lo: [0.0; N],
            hi: [0.0; N],
        }
    }

    fn push(&mut self, s: S) {
        let i = self.rows.len() as u8;
        let x = s.x();
        let ys = s.ys();
        let mut used = false;
        for (j, &v) in ys.iter().enumerate() {
            if !drawable(x, v) {
                continue;
            }
            used = true;
            let e = &mut self.ext[j];
            if e[FIRST] == NONE {
                *e = [i; 4];
                self.lo[j] = v;
                self.hi[j] = v;
                continue;
            }
            if v < self.lo[j] {
                e[LO] = i;
                self.lo[j] = v;
            }
            if v > self.hi[j] {
                e[HI] = i;
                self.hi[j] = v;
            }
            e[LAST] = i;
        }
        if used {
            self.rows.push(s);
            if self.rows.len() >= Self::COMPACT_AT {
                self.compact();
            }
        }
    }

    /// `map[k] != NONE` for the samples some ordinate refers to.
    fn referenced(&self) -> [u8; 256] {
        let mut map = [NONE; 256];
        for e in &self.ext {
            for &k in e.iter().filter(|&&k| k != NONE) {
                map[k as usize] = 0;
            }
        }
        map
    }

    /// The samples some ordinate refers to, in order.
    fn kept(&self) -> impl Iterator<Item = &S> {
        let map = self.referenced();
        self.rows
            .iter()
            .enumerate()
            .filter(move |(k, _)| map[*k] != NONE)
            .map(|(_, s)| s)
    }

    /// Drops the samples no ordinate refers to, keeping the order.
    fn compact(&mut self) {
        let mut map = self.referenced();
        let mut kept = 0u8;
        let mut w = 0;
        for (r, m) in map.iter_mut().enumerate().take(self.rows.len()) {
            if *m != NONE {
                *m = kept;
                kept += 1;
                self.rows[w] = self.rows[r];
                w += 1;
            }
        }
        self.rows.truncate(w);
        for e in &mut self.ext {
            for k in e.iter_mut().filter(|k| **k != NONE) {
                *k = map[*k as usize];
            }
        }
    }

    /// The bin covering `self` followed by `next`.
    fn merge(mut self, next: Self) -> Self {
        let off = self.rows.len() as u8;
        self.rows.extend_from_slice(&next.rows);
        for j in 0..N {
            let b = next.ext[j];
            if b[FIRST] == NONE {
                continue;
            }
            let b = b.map(|k| k + off);
            let a = &mut self.ext[j];
            if a[FIRST] == NONE {
                *a = b;
                self.lo[j] = next.lo[j];
                self.hi[j] = next.hi[j];
                continue;
            }
            if next.lo[j] < self.lo[j] {
                a[LO] = b[LO];
                self.lo[j] = next.lo[j];
            }
            if next.hi[j] > self.hi[j] {
                a[HI] = b[HI];
                self.hi[j] = next.hi[j];
            }
            a[LAST] = b[LAST];
        }
        self.close();
        self
    }

    /// Drops what no ordinate refers to and gives back the spare room (a bin that takes no
    /// more samples holds only its kept ones).
    fn close(&mut self) {
        self.compact();
        self.rows.shrink_to_fit();
    }
}

/// The envelope of a stream of samples in x order (see the module's documentation).
#[derive(Clone, Debug)]
pub struct Envelope<S, const N: usize> {
    x0: f64,
    width: f64,
    capacity: usize,
    grow: bool,
    bins: Vec<Bin<S, N>>,
}

impl<S: Sample<N>, const N: usize> Envelope<S, N> {
    /// `columns` bins over [x0, x1]; samples outside go to the first or the last bin.
    pub fn fixed(x0: f64, x1: f64, columns: usize) -> Self {
        let columns = columns.max(1);
        Self {
            x0,
            width: (x1 - x0) / columns as f64,
            capacity: columns,
            grow: false,
            bins: Vec::new(),
        }
    }

    /// Bins of `width` from `x0` on, doubling whenever more than `capacity` bins would be
    /// needed (`capacity` is rounded up to an even number ≥ 2).
    pub fn growing(x0: f64, width: f64, capacity: usize) -> Self {
        Self {
            x0,
            width,
            capacity: capacity.max(2).next_multiple_of(2),
            grow: true,
            bins: Vec::new(),
        }
    }

    fn bin_of(&self, x: f64) -> f64 {
        ((x - self.x0) / self.width).floor().max(0.0)
    }

    /// Takes the next sample (x not below the previous one's).
    pub fn push(&mut self, s: S) {
        let mut c = self.bin_of(s.x());
        if self.grow {
            // NaN x: `bin_of` gives 0
            while c >= self.capacity as f64 && self.width.is_finite() {
                self.halve();
                c = self.bin_of(s.x());
            }
        }
        let c = (c as usize).min(self.capacity - 1);
        if self.bins.len() <= c {
            if let Some(last) = self.bins.last_mut() {
                last.close();
            }
            self.bins.resize_with(c + 1, Bin::new);
        }
        self.bins[c].push(s);
    }

    fn halve(&mut self) {
        let old = std::mem::take(&mut self.bins);
        let mut it = old.into_iter();
        while let Some(a) = it.next() {
            self.bins.push(match it.next() {
                Some(b) => a.merge(b),
                None => a,
            });
        }
        self.width *= 2.0;
    }

    /// The width of a bin now.
    pub fn width(&self) -> f64 {
        self.width
    }

    /// The samples kept, in x order.
    pub fn samples(&self) -> Vec<S> {
        self.bins.iter().flat_map(|b| b.kept().copied()).collect()
    }

    /// How many samples are kept.
    pub fn len(&self) -> usize {
        self.bins.iter().map(|b| b.kept().count()).sum()
    }

    /// `true` when nothing drawable was pushed.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// u chattering ±1 with a slow drift and rare spikes, q smooth: 10⁶ rows.
    fn row(k: usize) -> TraceRow {
        let t = k as f64 * 1e-3;
        let spike = if k % 99_991 == 7 { 50.0 } else { 0.0 };
        TraceRow {
            t,
            q: t.sin(),
            u: if k % 2 == 0 { 1.0 } else { -1.0 } + 1e-4 * t + spike,
            s: f64::NAN,
            ..Default::default()
        }
    }

    #[test]
    fn a_growing_envelope_is_bounded_and_exact_per_bin() {
        let n = 1_000_000;
        let mut env = Envelope::<TraceRow, 15>::growing(0.0, 1e-3, 1920);
        for k in 0..n {
            env.push(row(k));
        }
        let w = env.width();
        let kept = env.samples();
        // 10⁶ rows in, a few thousand out, whatever the length
        assert!(kept.len() <= 1920 * 4 * 15, "{}", kept.len());
        assert!(kept.len() < 20_000, "{}", kept.len());
        assert!((960..=1920).contains(&((n as f64 * 1e-3 / w).ceil() as usize)));
        assert!(kept.windows(2).all(|p| p[0].t < p[1].t), "in time order");
        assert!(kept.iter().all(|r| r.s.is_nan()), "rows are real ones");
        // per bin: the kept rows hold the true first, last, lowest and highest u and q
        let bins = (n as f64 * 1e-3 / w).ceil() as usize;
        // (first t, last t, [lo, hi] of u, [lo, hi] of q) of the rows of each bin
        let stats = |rows: &mut dyn Iterator<Item = TraceRow>| {
            let mut st = vec![
                (
                    f64::NAN,
                    f64::NAN,
                    [f64::MAX, f64::MIN],
                    [f64::MAX, f64::MIN]
                );
                bins
            ];
            for r in rows {
                let c = (r.t / w).floor() as usize;
                let b = &mut st[c];
                if b.0.is_nan() {
                    b.0 = r.t;
                }
                b.1 = r.t;
                b.2 = [b.2[0].min(r.u), b.2[1].max(r.u)];
                b.3 = [b.3[0].min(r.q), b.3[1].max(r.q)];
            }
            st
        };
        let all = stats(&mut (0..n).map(row));
        let mine = stats(&mut kept.iter().copied());
        assert_eq!(format!("{all:?}"), format!("{mine:?}"));
        // the spikes survive
        assert_eq!(kept.iter().filter(|r| r.u > 40.0).count(), n / 99_991 + 1);
    }

    #[test]
    fn a_fixed_envelope_keeps_first_lowest_highest_last_per_column() {
        let pts: Vec<(f64, f64)> = (0..100)
            .map(|k| (k as f64, ((k * 37) % 11) as f64))
            .collect();
        let mut env = Envelope::<(f64, f64), 1>::fixed(0.0, 100.0, 10);
        for p in &pts {
            env.push(*p);
        }
        let out = env.samples();
        for c in 0..10 {
            let col: Vec<_> = pts[c * 10..c * 10 + 10].to_vec();
            let mine: Vec<_> = out.iter().filter(|p| (p.0 / 10.0) as usize == c).collect();
            let lo = col.iter().min_by(|a, b| a.1.total_cmp(&b.1)).unwrap();
            let hi = col
                .iter()
                .max_by(|a, b| a.1.total_cmp(&b.1).then(b.0.total_cmp(&a.0)));
            assert_eq!(*mine[0], col[0]);
            assert_eq!(**mine.last().unwrap(), col[9]);
            assert!(mine.contains(&lo) && mine.contains(&hi.unwrap()));
            assert!(mine.len() <= 4);
        }
    }

    #[test]
    fn non_drawable_values_are_not_kept() {
        let mut env = Envelope::<(f64, f64), 1>::growing(0.0, 1.0, 4);
        for (k, v) in [1.0, f64::NAN, 1e300, f64::INFINITY, 2.0]
            .iter()
            .enumerate()
        {
            env.push((k as f64, *v));
        }
        assert_eq!(env.samples(), [(0.0, 1.0), (4.0, 2.0)]);
    }
}
