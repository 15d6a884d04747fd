//! Performance indices (docs/model.md §7), computed while the run goes, on the true output.
//!
//! Conventions (those of MATLAB `stepinfo` / python-control `step_info`, with the step size
//! `A = x1d_final − q(t0)` as the reference value):
//! * rise time: from 10 % to 90 % of A, crossing times interpolated linearly between samples;
//! * settling time: from the step time `t0` to the last exit from the ±2 % band around the
//!   final reference (interpolated);
//! * overshoot: `max(0, max_t (q − q(t0))/A − 1) · 100` %;
//! * steady-state error: |e| at the end of the run.
//!
//! Error integrals on `e = x1d − x1` by the trapezoidal rule over every simulation step:
//! IAE = ∫|e|, ISE = ∫e², ITAE = ∫t|e|; RMSE = sqrt(mean e²) over all samples (`rmse`) and
//! over the last `metrics_tail` seconds (`rmse_tail`). Chattering: total variation of u per
//! second, and control energy ∫u².

use serde::Serialize;

/// The indices of one run. Step indices are `None` for references without a final value
/// (a sine) or when the response never crossed the level.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Metrics {
    /// 10 %→90 % rise time (s).
    pub rise_time_s: Option<f64>,
    /// 2 % settling time (s), measured from the step time.
    pub settling_time_s: Option<f64>,
    /// Overshoot (% of the step).
    pub overshoot_pct: Option<f64>,
    /// |e| at the end (rad).
    pub steady_state_error: f64,
    /// ∫|e| dt.
    pub iae: f64,
    /// ∫e² dt.
    pub ise: f64,
    /// ∫t|e| dt.
    pub itae: f64,
    /// sqrt(mean e²) over the whole run.
    pub rmse: f64,
    /// sqrt(mean e²) over the tail window.
    pub rmse_tail: f64,
    /// Length of the tail window (s).
    pub tail_window_s: f64,
    /// max |e|.
    pub max_abs_error: f64,
    /// max |u| (N·m).
    pub max_abs_u: f64,
    /// Σ|Δu| / duration (N·m/s).
    pub u_total_variation_per_s: f64,
    /// ∫u² dt.
    pub control_energy: f64,
    /// Simulated time covered (s).
    pub duration_s: f64,
}

/// Streaming accumulator: feed every sample with [`Self::push`], then [`Self::finish`].
/// (The batched engine keeps the same state in lanes, `batch::metrics::MetricsLanes`, and
/// builds one of these per lane to finish.)
#[derive(Clone, Debug)]
pub struct MetricsAccumulator {
    pub(crate) tail_start: f64,
    pub(crate) tail_len: f64,
    pub(crate) step: Option<StepSpec>,
    pub(crate) n: usize,
    pub(crate) prev: Option<(f64, f64, f64)>, // (t, e, u)
    pub(crate) iae: f64,
    pub(crate) ise: f64,
    pub(crate) itae: f64,
    pub(crate) energy: f64,
    pub(crate) sum_e2: f64,
    pub(crate) tail_sum_e2: f64,
    pub(crate) tail_n: usize,
    pub(crate) max_abs_e: f64,
    pub(crate) max_abs_u: f64,
    pub(crate) tv_u: f64,
    pub(crate) t_first: f64,
    pub(crate) response: StepResponse,
}

/// Half-width of the settling band around the final value, relative to the step.
pub(crate) const BAND: f64 = 0.02;

/// The step response's state: the crossings of 10 %, 90 % and the ±[`BAND`] band, and the
/// largest relative output.
#[derive(Clone, Copy, Debug)]
pub(crate) struct StepResponse {
    /// q(t0) and 1/(x1d_final − q(t0)).
    pub y0: Option<(f64, f64)>,
    /// The last sample's (t, relative output).
    pub prev_y: Option<(f64, f64)>,
    pub t10: Option<f64>,
    pub t90: Option<f64>,
    pub last_exit: Option<f64>,
    pub max_y_rel: f64,
}

impl StepResponse {
    pub(crate) const NEW: Self = Self {
        y0: None,
        prev_y: None,
        t10: None,
        t90: None,
        last_exit: None,
        max_y_rel: f64::NEG_INFINITY,
    };

    /// One sample (t, q) of the response to `st`.
    pub(crate) fn push(&mut self, st: StepSpec, t: f64, q: f64) {
        if t < st.t0 {
            return;
        }
        let (y0, inv_a) = match self.y0 {
            Some(v) => v,
            None => {
                let a = st.final_value - q;
                let v = (q, if a == 0.0 { 0.0 } else { 1.0 / a });
                self.y0 = Some(v);
                v
            }
        };
        if inv_a == 0.0 {
            return; // no step to measure
        }
        let rel = (q - y0) * inv_a; // 0 at the start, 1 at the final value
        self.max_y_rel = self.max_y_rel.max(rel);
        if let Some((tp, rp)) = self.prev_y {
            let cross = |level: f64| tp + (t - tp) * (level - rp) / (rel - rp);
            if self.t10.is_none() && rel >= 0.1 {
                self.t10 = Some(if rp < 0.1 { cross(0.1) } else { tp });
            }
            if self.t90.is_none() && rel >= 0.9 {
                self.t90 = Some(if rp < 0.9 { cross(0.9) } else { tp });
            }
            let inside = (rel - 1.0).abs() <= BAND;
            let was_inside = (rp - 1.0).abs() <= BAND;
            if was_inside && !inside {
                self.last_exit = None; // left the band again
            }
            if !was_inside && inside {
                let level = if rel > rp { 1.0 - BAND } else { 1.0 + BAND };
                self.last_exit = Some(cross(level));
            }
        } else if (rel - 1.0).abs() <= BAND {
            self.last_exit = Some(t);
        }
        self.prev_y = Some((t, rel));
    }
}

/// The trapezoid's increments over one step from (tp, ep, up) to (t, e, u), u held over it:
/// [ΔIAE, ΔISE, ΔITAE, Δ∫u², |Δu|].
#[inline(always)]
pub(crate) fn increments(tp: f64, ep: f64, up: f64, t: f64, e: f64, u: f64) -> [f64; 5] {
    let h = t - tp;
    [
        0.5 * h * (ep.abs() + e.abs()),
        0.5 * h * (ep * ep + e * e),
        0.5 * h * (tp * ep.abs() + t * e.abs()),
        h * up * up, // u is held over [tp, t)
        (u - up).abs(),
    ]
}

/// The step a response is measured against.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepSpec {
    /// Step time t0 (s).
    pub t0: f64,
    /// Final reference value.
    pub final_value: f64,
}

impl StepSpec {
    /// The step of a reference, if it has a final value (steps; a sine has none).
    pub fn of(reference: &rsmc_core::Reference<f64>) -> Option<Self> {
        use rsmc_core::Reference;
        reference.final_value().map(|final_value| StepSpec {
            t0: match *reference {
                Reference::Step { t0, .. } | Reference::QuinticStep { t0, .. } => t0,
                Reference::Sine { .. } => 0.0,
            },
            final_value,
        })
    }
}

impl MetricsAccumulator {
    /// An accumulator for a run of `duration` seconds with the given tail window and step.
    pub fn new(duration: f64, tail: f64, step: Option<StepSpec>) -> Self {
        Self {
            tail_start: duration - tail,
            tail_len: tail,
            step,
            n: 0,
            prev: None,
            iae: 0.0,
            ise: 0.0,
            itae: 0.0,
            energy: 0.0,
            sum_e2: 0.0,
            tail_sum_e2: 0.0,
            tail_n: 0,
            max_abs_e: 0.0,
            max_abs_u: 0.0,
            tv_u: 0.0,
            t_first: 0.0,
            response: StepResponse::NEW,
        }
    }

    /// One sample: time, true output q, reference x1d, applied u.
    #[inline]
    pub fn push(&mut self, t: f64, q: f64, r: f64, u: f64) {
        let e = r - q;
        if let Some((tp, ep, up)) = self.prev {
            let d = increments(tp, ep, up, t, e, u);
            self.iae += d[0];
            self.ise += d[1];
            self.itae += d[2];
            self.energy += d[3];
            self.tv_u += d[4];
        } else {
            self.t_first = t;
        }
        self.prev = Some((t, e, u));
        self.n += 1;
        self.sum_e2 += e * e;
        if t >= self.tail_start - 1e-12 {
            self.tail_sum_e2 += e * e;
            self.tail_n += 1;
        }
        self.max_abs_e = self.max_abs_e.max(e.abs());
        self.max_abs_u = self.max_abs_u.max(u.abs());
        if let Some(st) = self.step {
            self.response.push(st, t, q);
        }
    }

    /// The indices.
    pub fn finish(&self) -> Metrics {
        let (t_end, e_end) = self.prev.map(|(t, e, _)| (t, e)).unwrap_or((0.0, 0.0));
        let duration = t_end - self.t_first;
        let mut m = Metrics {
            steady_state_error: e_end.abs(),
            iae: self.iae,
            ise: self.ise,
            itae: self.itae,
            rmse: (self.sum_e2 / self.n.max(1) as f64).sqrt(),
            rmse_tail: (self.tail_sum_e2 / self.tail_n.max(1) as f64).sqrt(),
            tail_window_s: self.tail_len,
            max_abs_error: self.max_abs_e,
            max_abs_u: self.max_abs_u,
            u_total_variation_per_s: if duration > 0.0 {
                self.tv_u / duration
            } else {
                0.0
            },
            control_energy: self.energy,
            duration_s: duration,
            ..Default::default()
        };
        if let Some(st) = self.step {
            let sr = &self.response;
            if let (Some(a), Some(b)) = (sr.t10, sr.t90) {
                m.rise_time_s = Some(b - a);
            }
            m.settling_time_s = sr.last_exit.map(|t| t - st.t0);
            if sr.max_y_rel.is_finite() {
                m.overshoot_pct = Some(((sr.max_y_rel - 1.0) * 100.0).max(0.0));
            }
        }
        m
    }
}

/// Step indices of a recorded response `(t, y)` against a step to `final_value` at `t0`:
/// the same code as the streaming accumulator, for recorded data and cross-checks.
pub fn step_metrics(t: &[f64], y: &[f64], t0: f64, final_value: f64) -> Metrics {
    let duration = t.last().copied().unwrap_or(0.0) - t.first().copied().unwrap_or(0.0);
    let mut acc = MetricsAccumulator::new(duration, duration, Some(StepSpec { t0, final_value }));
    for (&ti, &yi) in t.iter().zip(y) {
        acc.push(ti, yi, final_value, 0.0);
    }
    acc.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_order_step_by_hand() {
        // y = 1 − e^{−t}: rise 10→90 % = ln 9 = 2.1972; 2 % settling = ln 50 = 3.9120;
        // IAE = ∫0^∞ e^{−t} = 1 (to e^{−20}); ISE = 1/2.
        let n = 200_001;
        let t: Vec<f64> = (0..n).map(|i| i as f64 * 1e-4).collect();
        let y: Vec<f64> = t.iter().map(|t| 1.0 - (-t).exp()).collect();
        let m = step_metrics(&t, &y, 0.0, 1.0);
        // linear interpolation between samples 1e-4 apart on a curve of curvature ≤ 1:
        // error ≤ h²/8 ≈ 1e-9
        assert!((m.rise_time_s.unwrap() - 9f64.ln()).abs() < 1e-8);
        assert!((m.settling_time_s.unwrap() - 50f64.ln()).abs() < 1e-8);
        assert_eq!(m.overshoot_pct, Some(0.0));
        // trapezoid error h²/12·∫|y''| ≈ 1e-9
        assert!((m.iae - 1.0).abs() < 1e-8, "iae {}", m.iae);
        assert!((m.ise - 0.5).abs() < 1e-8, "ise {}", m.ise);
        assert!((m.itae - 1.0).abs() < 1e-6, "itae {}", m.itae);
    }

    #[test]
    fn overshoot_and_late_settling() {
        // Underdamped ζ = 0.5, ω = 1: overshoot e^{−πζ/√(1−ζ²)} = 16.303 %.
        let zeta: f64 = 0.5;
        let wd = (1.0 - zeta * zeta).sqrt();
        let n = 300_001;
        let t: Vec<f64> = (0..n).map(|i| i as f64 * 1e-4).collect();
        let y: Vec<f64> = t
            .iter()
            .map(|&t| 1.0 - (-zeta * t).exp() * ((wd * t).cos() + zeta / wd * (wd * t).sin()))
            .collect();
        let m = step_metrics(&t, &y, 0.0, 1.0);
        let os = (-std::f64::consts::PI * zeta / wd).exp() * 100.0;
        assert!((m.overshoot_pct.unwrap() - os).abs() < 1e-4);
        // settling: the envelope e^{−ζt}/wd reaches 0.02 near t ≈ 8.1 s
        let ts = m.settling_time_s.unwrap();
        assert!(ts > 7.0 && ts < 8.5, "settling {ts}");
    }
}
