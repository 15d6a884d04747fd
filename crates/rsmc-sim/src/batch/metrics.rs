//! The performance indices of docs/model.md §7 accumulated in lanes: the state of
//! [`MetricsAccumulator`] as one array per quantity, pushed for every lane in one loop of
//! selects that vectorises (the accumulator's own operations, so the same bits), with the step
//! response's rare events — its first sample after t0, a crossing of 10 % or 90 %, an entry into
//! or exit from the settling band — handed lane by lane to [`StepResponse::push`], the
//! accumulator's own code.

use crate::sim::metrics::{increments, Metrics, MetricsAccumulator, StepResponse, StepSpec, BAND};

/// [`MetricsAccumulator`]s of `L` lanes, structure of arrays. A lane whose reference has no
/// final value (a sine) has no step response: its step time is +∞, so that no sample of it is
/// ever one of the response's.
/// Flags are f64 (0 or 1) and counts are f64 (exact below 2⁵³): with bool or integer arrays
/// beside the f64 ones, LLVM's cost model leaves the lane loop scalar.
pub(super) struct MetricsLanes<const L: usize> {
    tail_start: [f64; L],
    tail_len: [f64; L],
    // the step (t0, final value) as two arrays: an array of pairs in the lane loop keeps it
    // scalar
    t0: [f64; L],
    final_value: [f64; L],
    // whether the lane has a step (read when its accumulator is handed out)
    has_step: [bool; L],
    n: [f64; L],
    // the last sample's (t, e, u)
    pt: [f64; L],
    pe: [f64; L],
    pu: [f64; L],
    iae: [f64; L],
    ise: [f64; L],
    itae: [f64; L],
    energy: [f64; L],
    tv_u: [f64; L],
    sum_e2: [f64; L],
    tail_sum_e2: [f64; L],
    tail_n: [f64; L],
    max_abs_e: [f64; L],
    max_abs_u: [f64; L],
    t_first: [f64; L],
    // the step response ([`StepResponse`]): y0 and 1/A once set, the last sample's
    // (t, relative output) once set, whether t10 and t90 are set, the largest relative output
    has_y0: [f64; L],
    y0: [f64; L],
    inv_a: [f64; L],
    has_prev: [f64; L],
    prev_t: [f64; L],
    prev_rel: [f64; L],
    has_t10: [f64; L],
    has_t90: [f64; L],
    max_y_rel: [f64; L],
    // read and written by the rare events only
    t10: [Option<f64>; L],
    t90: [Option<f64>; L],
    last_exit: [Option<f64>; L],
    // the lanes with an event in the last push
    event: [f64; L],
}

/// f64 of a flag.
#[inline(always)]
fn flag(b: bool) -> f64 {
    if b {
        1.0
    } else {
        0.0
    }
}

/// The value where `b`, else `old`.
#[inline(always)]
fn pick(b: bool, new: f64, old: f64) -> f64 {
    if b {
        new
    } else {
        old
    }
}

impl<const L: usize> MetricsLanes<L> {
    /// From the accumulators every lane starts with (fresh: nothing pushed yet).
    pub fn new(accs: &[MetricsAccumulator; L]) -> Box<Self> {
        let f = |g: &dyn Fn(&MetricsAccumulator) -> f64| -> [f64; L] {
            std::array::from_fn(|l| g(&accs[l]))
        };
        let zero = [0.0; L];
        Box::new(MetricsLanes {
            tail_start: f(&|a| a.tail_start),
            tail_len: f(&|a| a.tail_len),
            t0: f(&|a| a.step.map_or(f64::INFINITY, |st| st.t0)),
            final_value: f(&|a| a.step.map_or(0.0, |st| st.final_value)),
            has_step: std::array::from_fn(|l| accs[l].step.is_some()),
            n: zero,
            pt: zero,
            pe: zero,
            pu: zero,
            iae: zero,
            ise: zero,
            itae: zero,
            energy: zero,
            tv_u: zero,
            sum_e2: zero,
            tail_sum_e2: zero,
            tail_n: zero,
            max_abs_e: zero,
            max_abs_u: zero,
            t_first: zero,
            has_y0: zero,
            y0: zero,
            inv_a: zero,
            has_prev: zero,
            prev_t: zero,
            prev_rel: zero,
            has_t10: zero,
            has_t90: zero,
            max_y_rel: [f64::NEG_INFINITY; L],
            t10: [None; L],
            t90: [None; L],
            last_exit: [None; L],
            event: zero,
        })
    }

    /// [`MetricsAccumulator::push`] of the lanes where `live` is non-zero: time, true output
    /// q, reference x1d, applied u.
    #[inline(always)]
    pub fn push_all(
        &mut self,
        live: &[f64; L],
        t: &[f64; L],
        q: &[f64; L],
        r: &[f64; L],
        u: &[f64; L],
    ) {
        // every lane live with a previous sample, as in every step but a lane's first and
        // those after it finished: the loop with both flags known, where LLVM keeps no field
        // but the tail's and the step response's (kept in place where a lane is not live, each
        // field was a masked store in the AVX2 copy, at a sixth of a plain store's rate on
        // AMD's cores: 13 per lane vector and step; now 1, the step response's last time)
        let mut steady = true;
        for l in 0..L {
            steady &= (live[l] != 0.0) & (self.n[l] > 0.0);
        }
        let any = if steady {
            self.push_lanes::<true>(live, t, q, r, u)
        } else {
            self.push_lanes::<false>(live, t, q, r, u)
        };
        if any {
            for l in 0..L {
                if self.event[l] != 0.0 {
                    self.response_event(l, t[l], q[l]);
                }
            }
        }
    }

    /// The push of every lane, the events marked in `event`: whether there is one.
    #[inline(always)]
    fn push_lanes<const STEADY: bool>(
        &mut self,
        live: &[f64; L],
        t: &[f64; L],
        q: &[f64; L],
        r: &[f64; L],
        u: &[f64; L],
    ) -> bool {
        let mut any = false;
        for l in 0..L {
            let ev = self.push_sums::<STEADY>(l, live[l] != 0.0, t[l], q[l], r[l], u[l]);
            self.event[l] = flag(ev);
            any |= ev;
        }
        any
    }

    /// [`MetricsAccumulator::push`] of lane `l` alone.
    #[inline]
    pub fn push(&mut self, l: usize, t: f64, q: f64, r: f64, u: f64) {
        if self.push_sums::<false>(l, true, t, q, r, u) {
            self.response_event(l, t, q);
        }
    }

    /// The push of lane `l` (nothing where not `live`) but for the step response's events:
    /// whether it has one, which [`Self::response_event`] then handles. `STEADY`: the lane is
    /// known to be live with a previous sample (`live` then unread).
    #[inline(always)]
    fn push_sums<const STEADY: bool>(
        &mut self,
        l: usize,
        live: bool,
        t: f64,
        q: f64,
        r: f64,
        u: f64,
    ) -> bool {
        let live = STEADY || live;
        let e = r - q;
        let has = STEADY || self.n[l] > 0.0;
        let d = increments(self.pt[l], self.pe[l], self.pu[l], t, e, u);
        let add = live & has;
        self.iae[l] = pick(add, self.iae[l] + d[0], self.iae[l]);
        self.ise[l] = pick(add, self.ise[l] + d[1], self.ise[l]);
        self.itae[l] = pick(add, self.itae[l] + d[2], self.itae[l]);
        self.energy[l] = pick(add, self.energy[l] + d[3], self.energy[l]);
        self.tv_u[l] = pick(add, self.tv_u[l] + d[4], self.tv_u[l]);
        self.t_first[l] = pick(live & !has, t, self.t_first[l]);
        self.pt[l] = pick(live, t, self.pt[l]);
        self.pe[l] = pick(live, e, self.pe[l]);
        self.pu[l] = pick(live, u, self.pu[l]);
        self.n[l] += flag(live);
        self.sum_e2[l] = pick(live, self.sum_e2[l] + e * e, self.sum_e2[l]);
        let tail = live & (t >= self.tail_start[l] - 1e-12);
        // the two below as the operand's select, not the field's, which would be a masked store:
        // x + 0 is x, the sum of squares never being −0, and max(x, −∞) is x, x never NaN
        self.tail_sum_e2[l] += if tail { e * e } else { 0.0 };
        self.tail_n[l] += flag(tail);
        self.max_abs_e[l] = pick(live, self.max_abs_e[l].max(e.abs()), self.max_abs_e[l]);
        self.max_abs_u[l] = pick(live, self.max_abs_u[l].max(u.abs()), self.max_abs_u[l]);
        // the step response: what `StepResponse::push` does when nothing happens — the
        // largest relative output and the last sample — and whether something does
        let active = live & (t >= self.t0[l]);
        let have_y0 = self.has_y0[l] != 0.0;
        let measured = active & have_y0 & (self.inv_a[l] != 0.0);
        let rel = (q - self.y0[l]) * self.inv_a[l];
        self.max_y_rel[l] = self.max_y_rel[l].max(if measured { rel } else { f64::NEG_INFINITY });
        let inside = (rel - 1.0).abs() <= BAND;
        let was_inside = (self.prev_rel[l] - 1.0).abs() <= BAND;
        let crossing = (self.has_prev[l] == 0.0)
            | ((self.has_t10[l] == 0.0) & (rel >= 0.1))
            | ((self.has_t90[l] == 0.0) & (rel >= 0.9))
            | (inside != was_inside);
        let event = (active & !have_y0) | (measured & crossing);
        let quiet = measured & !event;
        self.prev_t[l] = pick(quiet, t, self.prev_t[l]);
        self.prev_rel[l] = pick(quiet, rel, self.prev_rel[l]);
        event
    }

    /// Lane `l`'s step.
    fn step(&self, l: usize) -> StepSpec {
        StepSpec {
            t0: self.t0[l],
            final_value: self.final_value[l],
        }
    }

    /// Lane `l`'s step response as the accumulator keeps it.
    fn response(&self, l: usize) -> StepResponse {
        StepResponse {
            y0: (self.has_y0[l] != 0.0).then_some((self.y0[l], self.inv_a[l])),
            prev_y: (self.has_prev[l] != 0.0).then_some((self.prev_t[l], self.prev_rel[l])),
            t10: self.t10[l],
            t90: self.t90[l],
            last_exit: self.last_exit[l],
            max_y_rel: self.max_y_rel[l],
        }
    }

    /// An event of lane `l`'s step response at (t, q): [`StepResponse::push`] itself.
    #[cold]
    #[inline(never)]
    fn response_event(&mut self, l: usize, t: f64, q: f64) {
        let mut sr = self.response(l);
        sr.push(self.step(l), t, q);
        let StepResponse {
            y0,
            prev_y,
            t10,
            t90,
            last_exit,
            max_y_rel,
        } = sr;
        self.has_y0[l] = flag(y0.is_some());
        let (y0, inv_a) = y0.unwrap_or((0.0, 0.0));
        self.y0[l] = y0;
        self.inv_a[l] = inv_a;
        self.has_prev[l] = flag(prev_y.is_some());
        let (pt, pr) = prev_y.unwrap_or((0.0, 0.0));
        self.prev_t[l] = pt;
        self.prev_rel[l] = pr;
        self.has_t10[l] = flag(t10.is_some());
        self.has_t90[l] = flag(t90.is_some());
        self.t10[l] = t10;
        self.t90[l] = t90;
        self.last_exit[l] = last_exit;
        self.max_y_rel[l] = max_y_rel;
    }

    /// Lane `l`'s accumulator, as pushing each sample into one would have left it.
    pub fn accumulator(&self, l: usize) -> MetricsAccumulator {
        let n = self.n[l] as usize;
        MetricsAccumulator {
            tail_start: self.tail_start[l],
            tail_len: self.tail_len[l],
            step: self.has_step[l].then(|| self.step(l)),
            n,
            prev: (n > 0).then_some((self.pt[l], self.pe[l], self.pu[l])),
            iae: self.iae[l],
            ise: self.ise[l],
            itae: self.itae[l],
            energy: self.energy[l],
            sum_e2: self.sum_e2[l],
            tail_sum_e2: self.tail_sum_e2[l],
            tail_n: self.tail_n[l] as usize,
            max_abs_e: self.max_abs_e[l],
            max_abs_u: self.max_abs_u[l],
            tv_u: self.tv_u[l],
            t_first: self.t_first[l],
            response: self.response(l),
        }
    }

    /// Lane `l`'s indices.
    pub fn finish(&self, l: usize) -> Metrics {
        self.accumulator(l).finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// The lanes' indices are the accumulator's, bit for bit, on responses that cross 10 %,
    /// 90 % and the band many times (an underdamped step with noise), lanes that stop at
    /// different steps (as parked lanes do), a step with nothing to measure (q(t0) at the final
    /// value), a step before, at and after t = 0, a lane with no step (as a sine's), a NaN and
    /// the final instant pushed alone. After step 17 a lane has stopped: the general loop of
    /// `push_all`.
    #[test]
    fn the_lanes_are_the_accumulators_bit_for_bit() {
        let steps = 3000;
        lanes_against_accumulators([steps, 1200, steps, 2999, 17, steps, steps, steps]);
    }

    /// As above with every lane live to the end: every push but the first in the steady loop
    /// of `push_all` (every lane live with a previous sample), the NaN included.
    #[test]
    fn the_steady_lanes_are_the_accumulators_bit_for_bit() {
        lanes_against_accumulators([3000; 8]);
    }

    /// 8 lanes of 3 000 steps, each stopping at its `stops` (3 000: the end).
    fn lanes_against_accumulators(stops: [usize; 8]) {
        const L: usize = 8;
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(7);
        let dt = 1e-3;
        let steps = 3000;
        let t0s = [0.0, 0.0, 0.5, -0.2, 1.0, 0.0, 0.25, 0.0];
        // the last lane's step is to where it starts (A = 0)
        let finals = [0.1, -0.3, 0.1, 1.0, 0.05, 0.1, 2.0, 0.0];
        let noise = [0.0, 5e-3, 2e-3, 1e-2, 0.0, 3e-3, 1e-3, 0.0];
        let accs: [MetricsAccumulator; L] = std::array::from_fn(|l| {
            let st = StepSpec {
                t0: t0s[l],
                final_value: finals[l],
            };
            // lane 6 measures no step response (its q still rises through the levels)
            let st = (l != 6).then_some(st);
            MetricsAccumulator::new(steps as f64 * dt, 0.5 + 0.1 * l as f64, st)
        });
        let mut each = accs.clone();
        let mut lanes = MetricsLanes::new(&accs);
        let q_of = |l: usize, t: f64, z: f64| {
            let tau = (t - t0s[l]).max(0.0);
            // ζ = 0.3, ω = 8: a 37 % overshoot, then a ring through the band
            let w = 8.0;
            let resp = 1.0 - (-0.3 * w * tau).exp() * (w * 0.954 * tau).cos();
            finals[l] * resp + noise[l] * z
        };
        for k in 0..=steps {
            let t = k as f64 * dt;
            let mut live = [0.0; L];
            let (mut q, mut r, mut u) = ([0.0; L], [0.0; L], [0.0; L]);
            for l in 0..L {
                live[l] = if k < stops[l] { 1.0 } else { 0.0 };
                q[l] = q_of(l, t, rng.random_range(-1.0..1.0));
                if l == 5 && k == 2000 {
                    q[l] = f64::NAN;
                }
                r[l] = if t >= t0s[l] { finals[l] } else { 0.0 };
                u[l] = rng.random_range(-3.0..3.0);
            }
            if k < steps {
                lanes.push_all(&live, &[t; L], &q, &r, &u);
                for l in 0..L {
                    if live[l] != 0.0 {
                        each[l].push(t, q[l], r[l], u[l]);
                    }
                }
            } else {
                // the final instant, lane by lane
                for l in 0..L {
                    if live[l] != 0.0 {
                        lanes.push(l, t, q[l], r[l], u[l]);
                        each[l].push(t, q[l], r[l], u[l]);
                    }
                }
            }
        }
        let (mut rose, mut settled) = (0, 0);
        for l in 0..L {
            let (a, b) = (each[l].finish(), lanes.finish(l));
            assert_eq!(format!("{a:?}"), format!("{b:?}"), "lane {l}");
            rose += a.rise_time_s.is_some() as usize;
            settled += a.settling_time_s.is_some() as usize;
        }
        // the responses do what the test is for: most rise, some settle, the empty step has
        // no indices
        assert!(rose >= 5 && settled >= 2, "{rose} rose, {settled} settled");
        assert_eq!(each[7].finish().rise_time_s, None);
        let none = each[6].finish();
        assert!(none.rise_time_s.is_none() && none.overshoot_pct.is_none() && none.iae > 0.0);
    }
}
