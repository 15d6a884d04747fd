//! What every controller's kernel shares: the plant of eqs. (1)–(3) in lanes, and per lane the
//! scalar engine's own sensor, reference, disturbance, metrics, checks, status and a
//! requirement's monitor — the bookkeeping around the vector step, lane by lane, so that it is
//! the same code as the scalar engine's ([`crate::sim::engine::simulate_into`]). The metrics
//! are accumulated in lanes ([`MetricsLanes`]), the same operations on each lane, and the
//! checks run lane by lane only at the steps where one is due. The inputs — every reference,
//! every disturbance, every sensor — are sampled in loops over the lanes ([`LaneSources`]);
//! only a batch with a white-noise disturbance where `rand_distr`'s ziggurat could not be read
//! samples them lane by lane ([`Lanes::sample_lanes`], also the reference of the lanes' tests).
//! The sensors' noise is drawn in lanes where it can be ([`LaneNoise`] on the Philox stream,
//! [`LanePcg`] on the PCG one), and so is a white-noise disturbance ([`LaneWhite`]): the bits
//! each lane's sensor or disturbance would draw. A sensor's quantum and delay are applied in
//! lanes ([`LaneDelay`]). A sine reference's sin and cos are [`vmath::sin_cos`]'s in either
//! path ([`reference_sample`]), a sine disturbance's sin [`vmath::sin`]'s ([`disturbance_at`]).

use rsmc_core::controller::Measurement;
use rsmc_core::{RefSample, Reference};

use super::metrics::MetricsLanes;
use super::precision::Lane;
use super::{rk4_comb, splat, V};
use crate::scenario::spec::Scenario;
use crate::sim::cancel::Cancel;
use crate::sim::disturbance::{Disturbance, Shape};
use crate::sim::engine::{Counters, RunOutput, Status};
use crate::sim::metrics::{MetricsAccumulator, StepSpec};
use crate::sim::sensor::{philox_noise, quantise, NoiseStream, Sensor};
use crate::sim::{pcg, philox, vmath};
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};

/// The trace columns the kernel gives a requirement's monitor: those of the state and the
/// reference (a requirement that reads a signal of the law — u, s, the estimates — runs on
/// the scalar engine, whose rows have the law's value at the final instant).
pub const ROW_SIGNALS: [&str; 6] = ["t", "q", "q_d", "e", "q_dot", "q_dot_d"];

/// A lane's monitor: rows every `every` steps and the final instant, as the scalar engine
/// records them.
struct LaneMonitor {
    monitor: crate::stl::Monitor,
    columns: Vec<usize>,
    every: u64,
    sample: Vec<f64>,
}

impl LaneMonitor {
    fn push(&mut self, row: [f64; 6]) {
        for (s, &c) in self.sample.iter_mut().zip(&self.columns) {
            *s = row[c];
        }
        self.monitor.push(&self.sample);
    }
}

/// A controller's state in lanes, as the bookkeeping needs it.
pub(super) trait ControllerLanes {
    /// Whether every component of lane `l`'s controller state is finite (`OdeState::all_finite`).
    fn finite(&self, l: usize) -> bool;
    /// Puts lane `l`'s controller state where its arithmetic is cheap and finite.
    fn park(&mut self, l: usize);
}

/// The per-lane values passed between the lane bookkeeping and the vector step.
pub(super) struct LaneIo<T, const L: usize> {
    /// The sample's time (the bookkeeping's, in f64).
    pub t: [f64; L],
    /// y and the measured q̇ of the sample.
    pub y: V<T, L>,
    pub y_dot: V<T, L>,
    /// The noise sample on y, held over the step.
    pub noise: V<T, L>,
    /// The sensor has no quantisation or delay: y follows the plant inside the step.
    pub transparent: [bool; L],
    /// The noise `[n_y, n_q̇]` of the sample drawn in lanes ([`LaneNoise`]).
    pub lane_noise: [[f64; L]; 2],
    pub r: V<T, L>,
    pub r_dot: V<T, L>,
    pub r_ddot: V<T, L>,
    /// x1d and ẋ1d at t + dt/2 and t + dt (sampled only for a controller that reads them
    /// inside the step: [`Lanes::stage_references`]).
    pub r_stage: [V<T, L>; 2],
    pub r_dot_stage: [V<T, L>; 2],
    /// d at t, t + dt/2, t + dt (sampled only for a continuous step: in sampled-data mode
    /// [`Lanes::plant_substeps`] reads d at its own stage times).
    pub d_stage: [V<T, L>; 3],
    /// q and q̇ at the sample, for the metrics and the monitor.
    pub q_t: [f64; L],
    pub qd_t: [f64; L],
    /// What the step returns: u applied, ĝ at its floor, saturated, non-finite.
    pub u: V<T, L>,
    pub floor: [bool; L],
    pub saturated: [bool; L],
    pub nonfinite: [bool; L],
}

impl<T: Lane, const L: usize> Default for LaneIo<T, L> {
    fn default() -> Self {
        LaneIo {
            t: [0.0; L],
            y: splat(T::zero()),
            y_dot: splat(T::zero()),
            noise: splat(T::zero()),
            transparent: [true; L],
            lane_noise: [[0.0; L]; 2],
            r: splat(T::zero()),
            r_dot: splat(T::zero()),
            r_ddot: splat(T::zero()),
            r_stage: [splat(T::zero()); 2],
            r_dot_stage: [splat(T::zero()); 2],
            d_stage: [splat(T::zero()); 3],
            q_t: [0.0; L],
            qd_t: [0.0; L],
            u: splat(T::zero()),
            floor: [false; L],
            saturated: [false; L],
            nonfinite: [false; L],
        }
    }
}

/// The sensors' noise drawn in lanes: every lane's sensor on the counter-based stream
/// (`sensor.noise_stream = "philox"`), so that sample k of every lane is [`philox_noise`] of
/// its seed and k — a loop that vectorises, the bits the scalar sensor draws (a quantised or
/// delayed sensor's in lanes only where the batch's inputs are: [`Lanes::new`]).
struct LaneNoise<const L: usize> {
    key: [[u32; L]; 2],
    // σ_y, σ_q̇, bias
    sd: [[f64; L]; 3],
    // a sensor with nothing to add: y = q exactly, as the scalar sensor's shortcut
    ideal: [bool; L],
    // some lane has noise on the rate
    rate: bool,
}

impl<const L: usize> LaneNoise<L> {
    fn of(sensors: &[Sensor], params: &[&crate::sim::sensor::SensorParams]) -> Option<Self> {
        let every = params.iter().all(|p| p.noise_stream == NoiseStream::Philox);
        let keys: [[u32; 2]; L] = std::array::from_fn(|l| philox::key_of(params[l].seed));
        every.then(|| LaneNoise {
            key: [keys.map(|k| k[0]), keys.map(|k| k[1])],
            sd: [
                std::array::from_fn(|l| params[l].noise_std),
                std::array::from_fn(|l| params[l].velocity_noise_std),
                std::array::from_fn(|l| params[l].bias),
            ],
            ideal: std::array::from_fn(|l| sensors[l].is_ideal()),
            rate: params.iter().any(|p| p.velocity_noise_std > 0.0),
        })
    }

    #[inline(always)]
    fn draw<const RATE: bool>(&self, k: u64, out: &mut [[f64; L]; 2]) {
        for l in 0..L {
            let sd = [self.sd[0][l], self.sd[1][l], self.sd[2][l]];
            let n = philox_noise::<RATE>(sd, [self.key[0][l], self.key[1][l]], k);
            out[0][l] = n[0];
            out[1][l] = n[1];
        }
    }
}

/// Standard normals from `rand_pcg`'s `Pcg64Mcg` and `rand_distr`'s ziggurat, one generator a
/// lane, drawn in lanes: each draw advances every drawing lane's generator and takes the
/// ziggurat's first try in one loop that vectorises ([`pcg::step_halves`],
/// [`pcg::first_try`]); the few lanes whose draw `rand_distr` would retry (about 2 % each)
/// redo it with `rand_distr` on their generator rewound by one draw. So each lane draws the
/// normals its scalar generator would, bit for bit: the sensor's ([`LanePcg`]) or a
/// white-noise disturbance's ([`LaneWhite`]).
struct LaneNormals<const L: usize> {
    lo: [u64; L],
    hi: [u64; L],
    // the lanes that draw
    draws: [bool; L],
    table: &'static [f64; 257],
}

impl<const L: usize> LaneNormals<L> {
    /// The generators seeded by `seeds`, drawing where `draws`; none where no lane draws (or
    /// where `rand_distr`'s table could not be read: the lanes then draw lane by lane).
    fn of(seeds: [u64; L], draws: [bool; L]) -> Option<Self> {
        let table = pcg::ziggurat_x().filter(|_| draws.contains(&true))?;
        let halves = seeds.map(|s| pcg::Mcg128::seed_from_u64(s).halves());
        Some(LaneNormals {
            lo: halves.map(|h| h.0),
            hi: halves.map(|h| h.1),
            draws,
            table,
        })
    }

    /// The next normal of every lane that draws and runs (`dt64` ≠ 0) into `z` (another
    /// lane's is written too, and is not a draw); a parked lane's generator stays where it
    /// is.
    #[inline(always)]
    fn draw(&mut self, dt64: &[f64; L], z: &mut [f64; L]) {
        let draws = self.draws;
        self.draw_where(dt64, &draws, z);
    }

    /// [`Self::draw`] in the lanes of `draws` alone.
    #[inline(always)]
    fn draw_where(&mut self, dt64: &[f64; L], draws: &[bool; L], z: &mut [f64; L]) {
        let mut retry = [false; L];
        let mut any = false;
        let (lo0, hi0) = (self.lo, self.hi);
        for l in 0..L {
            let live = (dt64[l] != 0.0) & draws[l];
            let (lo, hi, bits) = pcg::step_halves(self.lo[l], self.hi[l]);
            let (x, ok) = pcg::first_try(bits, self.table);
            self.lo[l] = if live { lo } else { self.lo[l] };
            self.hi[l] = if live { hi } else { self.hi[l] };
            z[l] = x;
            retry[l] = live & !ok;
            any |= live & !ok;
        }
        if any {
            self.retry(&lo0, &hi0, &retry, z);
        }
    }

    /// The draws the first try did not accept, by `rand_distr` from the state before them.
    #[cold]
    #[inline(never)]
    fn retry(&mut self, lo0: &[u64; L], hi0: &[u64; L], retry: &[bool; L], z: &mut [f64; L]) {
        for l in 0..L {
            if retry[l] {
                let mut g = pcg::Mcg128::from_halves(lo0[l], hi0[l]);
                z[l] = StandardNormal.sample(&mut g);
                (self.lo[l], self.hi[l]) = g.halves();
            }
        }
    }
}

/// The sensors' noise on the PCG stream (the default) drawn in lanes ([`LaneNormals`]): every
/// lane's sensor on it, so that each lane draws its sensor's normals bit for bit — z_y where
/// σ_y > 0, then z_q̇ where σ_q̇ > 0, from the one generator, as the scalar sensor does — and
/// its noise n_y = σ_y·z_y + bias (0 + bias without noise), n_q̇ = σ_q̇·z_q̇ (0 without).
struct LanePcg<const L: usize> {
    normals: LaneNormals<L>,
    // σ_y, σ_q̇ and the bias, and the lanes that draw each normal (a lane with a bias alone
    // draws nothing)
    sd: [f64; L],
    sd_rate: [f64; L],
    bias: [f64; L],
    draws_y: [bool; L],
    draws_rate: [bool; L],
    // some lane has noise on the rate
    rate: bool,
}

impl<const L: usize> LanePcg<L> {
    fn of(sensors: &[Sensor], params: &[&crate::sim::sensor::SensorParams]) -> Option<Self> {
        let every = params.iter().all(|p| p.noise_stream == NoiseStream::Pcg);
        let real = |l: usize| !sensors[l].is_ideal();
        let draws_y: [bool; L] = std::array::from_fn(|l| real(l) && params[l].noise_std > 0.0);
        let draws_rate: [bool; L] =
            std::array::from_fn(|l| real(l) && params[l].velocity_noise_std > 0.0);
        let draws = std::array::from_fn(|l| draws_y[l] | draws_rate[l]);
        let normals =
            LaneNormals::of(std::array::from_fn(|l| params[l].seed), draws).filter(|_| every)?;
        Some(LanePcg {
            normals,
            sd: std::array::from_fn(|l| params[l].noise_std),
            sd_rate: std::array::from_fn(|l| params[l].velocity_noise_std),
            bias: std::array::from_fn(|l| params[l].bias),
            draws_y,
            draws_rate,
            rate: draws_rate.contains(&true),
        })
    }

    /// The noise of the next sample of every lane that runs (`dt64` ≠ 0) into `out`
    /// ([n_y; n_q̇]).
    #[inline(always)]
    fn draw(&mut self, dt64: &[f64; L], out: &mut [[f64; L]; 2]) {
        let mut z = [0.0; L];
        self.normals.draw_where(dt64, &self.draws_y, &mut z);
        for l in 0..L {
            let n = if self.draws_y[l] {
                self.sd[l] * z[l]
            } else {
                0.0
            };
            out[0][l] = n + self.bias[l];
            out[1][l] = 0.0;
        }
        if self.rate {
            self.normals.draw_where(dt64, &self.draws_rate, &mut z);
            for l in 0..L {
                out[1][l] = if self.draws_rate[l] {
                    self.sd_rate[l] * z[l]
                } else {
                    0.0
                };
            }
        }
    }
}

/// White-noise disturbances drawn in lanes ([`LaneNormals`] on each lane's disturbance seed):
/// each step's held d = std·z of the lanes whose disturbance is white noise, the bits its
/// [`Disturbance::begin_step`] draws.
struct LaneWhite<const L: usize> {
    normals: LaneNormals<L>,
    std: [f64; L],
    /// The step's held d (0 in a lane whose disturbance is another shape).
    held: [f64; L],
}

impl<const L: usize> LaneWhite<L> {
    fn of(shapes: [Shape; L]) -> Option<Self> {
        let white = shapes.map(|s| match s {
            Shape::WhiteNoise { std, seed } => Some((std, seed)),
            _ => None,
        });
        let normals = LaneNormals::of(
            white.map(|w| w.map_or(0, |w| w.1)),
            white.map(|w| w.is_some()),
        )?;
        Some(LaneWhite {
            normals,
            std: white.map(|w| w.map_or(0.0, |w| w.0)),
            held: [0.0; L],
        })
    }

    /// Draws the held d of the step that starts now in every lane that runs.
    #[inline(always)]
    fn begin_step(&mut self, dt64: &[f64; L]) {
        let mut z = [0.0; L];
        self.normals.draw(dt64, &mut z);
        for l in 0..L {
            let live = (dt64[l] != 0.0) & self.normals.draws[l];
            self.held[l] = if live {
                self.std[l] * z[l]
            } else {
                self.held[l]
            };
        }
    }
}

/// The sensors' delays of whole samples in lanes: sample k of every lane in slot k mod C of
/// a ring of C = (the longest delay + 1) slots, and lane l's measurement the sample
/// max(k − delay_l, 0) — the scalar sensor's, which repeats its first sample until `delay`
/// samples exist.
struct LaneDelay<const L: usize> {
    delay: [u64; L],
    // [y, q̇] of every lane, a slot a sample
    ring: Vec<[[f64; L]; 2]>,
}

impl<const L: usize> LaneDelay<L> {
    fn of(sensors: &[Sensor]) -> Option<Self> {
        let delay: [u64; L] = std::array::from_fn(|l| sensors[l].delay() as u64);
        let longest = *delay.iter().max()?;
        (longest > 0).then(|| LaneDelay {
            delay,
            ring: vec![[[0.0; L]; 2]; longest as usize + 1],
        })
    }

    /// Stores sample `k` of every lane (`m`: [y, q̇]) and puts each lane's delayed one in it.
    #[inline(always)]
    fn delay(&mut self, k: u64, m: &mut [[f64; L]; 2]) {
        let c = self.ring.len() as u64;
        self.ring[(k % c) as usize] = *m;
        for l in 0..L {
            let slot = &self.ring[(k.saturating_sub(self.delay[l]) % c) as usize];
            m[0][l] = slot[0][l];
            m[1][l] = slot[1][l];
        }
    }
}

/// The inputs of a batch in lanes — every batch but one with a white-noise disturbance where
/// `rand_distr`'s ziggurat could not be read ([`LaneWhite`]): sampled in loops over the lanes
/// that vectorise ([`Lanes::sample_in_lanes`]), the scalar engine's operations on each (a
/// sample is the joint plus the sensor's noise draw, quantised and delayed where the sensor
/// does; a step is `if t ≥ t0 { A } else { 0 }`), so the same bits. A sine reference's sin and
/// cos come from [`vmath::sin_cos_each`] across the lanes, a quintic step's sample lane by
/// lane: [`reference_sample`]'s bits either way, which the lane-by-lane path gives too; a sine
/// disturbance's sin from [`vmath::sin_each`] ([`disturbance_at`]'s), a white-noise
/// disturbance's held draw from [`LaneWhite`].
struct LaneSources<const L: usize> {
    r_amp: [f64; L],
    r_t0: [f64; L],
    // a sine's A, ω, φ, c (0 in another lane); 1 where the lane's reference is not a step (its
    // x1d is `LaneSources::at`'s), 1 where it is a quintic step: flags as f64, as in
    // `MetricsLanes`, so that the loops that read them vectorise
    s_amp: [f64; L],
    s_omega: [f64; L],
    s_phase: [f64; L],
    s_offset: [f64; L],
    smooth: [f64; L],
    quintic: [f64; L],
    any_sine: bool,
    any_quintic: bool,
    // d as a step: none is 0 from −∞, a constant its value from −∞
    d_value: [f64; L],
    d_t0: [f64; L],
    // a sine d = a·sin(ωt) (a = 0 in another lane), 1 where the lane's is one
    d_sine_value: [f64; L],
    d_omega: [f64; L],
    d_sine: [f64; L],
    any_d_sine: bool,
    // 1 where the lane's d is white noise, held over the step ([`LaneWhite`]'s)
    d_white: [f64; L],
    any_d_white: bool,
    // 1 where the sensor adds nothing (y = q exactly, as the scalar sensor's shortcut)
    ideal: [f64; L],
    // the sensor's quantum (0: none), some lane's > 0; the sensor transparent (no quantum, no
    // delay), every lane's
    quantum: [f64; L],
    any_quantum: bool,
    transparent: [bool; L],
    all_transparent: bool,
    // some lane draws its noise from its own sensor (not in lanes)
    draws: bool,
}

impl<const L: usize> LaneSources<L> {
    fn of(
        batch: &[Scenario],
        sensors: &[Sensor; L],
        lane_noise: bool,
        lane_white: bool,
    ) -> Option<Self> {
        let lane = |l: usize| &batch[l.min(batch.len() - 1)];
        let mut src = LaneSources {
            r_amp: [0.0; L],
            r_t0: [0.0; L],
            s_amp: [0.0; L],
            s_omega: [0.0; L],
            s_phase: [0.0; L],
            s_offset: [0.0; L],
            smooth: [0.0; L],
            quintic: [0.0; L],
            any_sine: false,
            any_quintic: false,
            d_value: [0.0; L],
            d_t0: [f64::NEG_INFINITY; L],
            d_sine_value: [0.0; L],
            d_omega: [0.0; L],
            d_sine: [0.0; L],
            any_d_sine: false,
            d_white: [0.0; L],
            any_d_white: false,
            ideal: [0.0; L],
            quantum: [0.0; L],
            any_quantum: false,
            transparent: [true; L],
            all_transparent: true,
            draws: false,
        };
        for l in 0..L {
            let sc = lane(l);
            match sc.reference {
                Reference::Step { amplitude, t0 } => (src.r_amp[l], src.r_t0[l]) = (amplitude, t0),
                Reference::Sine {
                    amplitude,
                    omega,
                    phase,
                    offset,
                } => {
                    (src.s_amp[l], src.s_omega[l]) = (amplitude, omega);
                    (src.s_phase[l], src.s_offset[l]) = (phase, offset);
                    src.smooth[l] = 1.0;
                    src.any_sine = true;
                }
                Reference::QuinticStep { .. } => {
                    (src.smooth[l], src.quintic[l]) = (1.0, 1.0);
                    src.any_quintic = true;
                }
            }
            match sc.disturbance {
                Shape::None => {}
                Shape::Constant { value } => src.d_value[l] = value,
                Shape::Step { value, t0 } => (src.d_value[l], src.d_t0[l]) = (value, t0),
                Shape::Sine { value, omega } => {
                    (src.d_sine_value[l], src.d_omega[l]) = (value, omega);
                    src.d_sine[l] = 1.0;
                    src.any_d_sine = true;
                }
                Shape::WhiteNoise { .. } if lane_white => {
                    src.d_white[l] = 1.0;
                    src.any_d_white = true;
                }
                Shape::WhiteNoise { .. } => return None,
            }
            src.quantum[l] = sensors[l].quantization();
            src.any_quantum |= src.quantum[l] > 0.0;
            src.transparent[l] = sensors[l].is_transparent();
            src.all_transparent &= src.transparent[l];
            let ideal = sensors[l].is_ideal();
            src.ideal[l] = if ideal { 1.0 } else { 0.0 };
            src.draws |= !ideal && !lane_noise;
        }
        Some(src)
    }

    /// x1d, ẋ1d and ẍ1d at each lane's time `ts` where its reference is not a step,
    /// [`reference_sample`]'s bits (zeros, unread, in a step lane): the sines across the lanes
    /// where some lane has one, then the quintic steps lane by lane.
    #[inline(always)]
    fn at(&self, references: &[Reference<f64>; L], ts: &[f64; L]) -> [[f64; L]; 3] {
        let mut out = if self.any_sine {
            self.sines(ts)
        } else {
            [[0.0; L]; 3]
        };
        if self.any_quintic {
            for l in 0..L {
                if self.quintic[l] != 0.0 {
                    let s = reference_sample(&references[l], ts[l]);
                    (out[0][l], out[1][l], out[2][l]) = (s.r, s.r_dot, s.r_ddot);
                }
            }
        }
        out
    }

    /// The measurement of step `k` of a batch in lanes where some sensor quantises or delays:
    /// the scalar sensor's y = round((q + n)/quantum)·quantum (q + n without a quantum, q where
    /// the sensor adds nothing), q̇ + n_q̇, then the delay ([`LaneDelay`]); a sensor that does
    /// either is held over the step (`transparent` false).
    #[inline(always)]
    fn quantise_and_delay<T: Lane>(
        &self,
        delay: Option<&mut LaneDelay<L>>,
        k: u64,
        io: &mut LaneIo<T, L>,
    ) {
        let mut m = [[0.0; L]; 2];
        for l in 0..L {
            let (q, qd) = (io.q_t[l], io.qd_t[l]);
            let (n0, n1) = (io.lane_noise[0][l], io.lane_noise[1][l]);
            let ideal = self.ideal[l] != 0.0;
            let y_q = quantise(q + n0, self.quantum[l]);
            m[0][l] = if ideal { q } else { y_q };
            m[1][l] = if ideal { qd } else { qd + n1 };
        }
        if let Some(d) = delay {
            d.delay(k, &mut m);
        }
        for l in 0..L {
            io.y[l] = T::lit(m[0][l]);
            io.y_dot[l] = T::lit(m[1][l]);
            io.transparent[l] = self.transparent[l];
        }
    }

    /// x1d, ẋ1d and ẍ1d of every lane's sine at its time `ts` (those of A = 0 in another
    /// lane), [`reference_sample`]'s bits.
    #[inline(always)]
    fn sines(&self, ts: &[f64; L]) -> [[f64; L]; 3] {
        let mut x = [0.0; L];
        for l in 0..L {
            x[l] = self.s_omega[l] * ts[l] + self.s_phase[l];
        }
        let (mut sn, mut cs) = ([0.0; L], [0.0; L]);
        vmath::sin_cos_each(&x, &mut sn, &mut cs);
        let mut out = [[0.0; L]; 3];
        for l in 0..L {
            let (a, w, c) = (self.s_amp[l], self.s_omega[l], self.s_offset[l]);
            let s = RefSample::of_sine(a, w, c, sn[l], cs[l]);
            (out[0][l], out[1][l], out[2][l]) = (s.r, s.r_dot, s.r_ddot);
        }
        out
    }
}

/// A lane's reference at `t` as the batch samples it: the scenario's own
/// ([`Reference::sample`]) but for a sine's sin and cos, which are [`vmath::sin_cos`]'s —
/// the bits [`LaneSources::sines`] gives in lanes. (The scalar engine's are the platform's:
/// the two engines' x1d differ by an ulp or so, within the 1e-9 they are held to.)
#[inline(always)]
fn reference_sample(r: &Reference<f64>, t: f64) -> RefSample<f64> {
    r.sample_with(t, vmath::sin_cos)
}

/// A lane's disturbance at `t` as the batch samples it: the scenario's own
/// ([`Disturbance::at`]) but for a sine's sin, which is [`vmath::sin`]'s — the bits
/// [`Lanes::sample_in_lanes`] gives in lanes.
#[inline(always)]
fn disturbance_at(d: &Disturbance, t: f64) -> f64 {
    d.at_with(t, vmath::sin)
}

/// The plant and the bookkeeping of an `L`-lane batch (padded with copies of its last
/// scenario).
pub(super) struct Lanes<T, const L: usize> {
    // plant: J (for the checks), and f(q) = f_coef·sin q, u/J = u·inv_j with the two constants
    // formed once (a division per stage is the slowest instruction in the loop; this differs
    // from the scalar engine's −(mgl sin q)/(2J) and u/J by rounding only)
    pub j: [f64; L],
    pub f_coef: V<T, L>,
    pub inv_j: V<T, L>,
    pub x0: [V<T, L>; 2],
    pub q: V<T, L>,
    pub qd: V<T, L>,
    /// The actuator's limit (∞: none).
    pub act_max: V<T, L>,
    /// dt; 0 for a parked lane.
    pub dts: V<T, L>,
    /// dt in f64, for the bookkeeping's time; 0 for a parked lane.
    pub dt64: [f64; L],
    /// Sample x1d and ẋ1d inside the step too ([`LaneIo::r_stage`]).
    pub stage_references: bool,
    /// Sample d at the continuous step's stage times ([`LaneIo::d_stage`]); off in
    /// sampled-data mode, where the plant's substeps read d themselves.
    pub stage_disturbance: bool,
    // per lane, in arrays rather than `Vec`s: a lane index below L needs no bounds check
    sensors: [Sensor; L],
    lane_noise: Option<LaneNoise<L>>,
    lane_pcg: Option<LanePcg<L>>,
    // the white-noise disturbances and the sensors' delays, where the inputs are in lanes
    lane_white: Option<LaneWhite<L>>,
    lane_delay: Option<LaneDelay<L>>,
    // the inputs in lanes where they can be
    sources: Option<LaneSources<L>>,
    disturbances: [Disturbance; L],
    references: [Reference<f64>; L],
    /// Each lane's last reference sample at a stage time and that time: the step's last, at
    /// t + dt, is the next step's at t whenever the two times are the same number (as in the
    /// scalar engine).
    last_references: [(f64, RefSample<f64>); L],
    /// The same in [`Self::sample_in_lanes`]: the lanes' times of their last stage sample and
    /// its x1d, ẋ1d, ẍ1d ([`LaneSources::at`]), reused where every lane's time is the same
    /// number again.
    last_at: ([f64; L], [[f64; L]; 3]),
    // the metrics, in lanes for every reference
    metrics: Box<MetricsLanes<L>>,
    counters: [Counters; L],
    status: [Status; L],
    cancel: Cancel,
    steps: [u64; L],
    bounds: [f64; L],
    // a requirement's monitor per lane, fed the lane's rows ([`ROW_SIGNALS`])
    monitors: [Option<LaneMonitor>; L],
    any_monitor: bool,
}

impl<T: Lane, const L: usize> Lanes<T, L> {
    pub fn new(batch: &[Scenario], cancel: Cancel) -> Self {
        let lane = |l: usize| &batch[l.min(batch.len() - 1)];
        let v = |f: &dyn Fn(&Scenario) -> f64| -> V<T, L> {
            V(std::array::from_fn(|l| T::lit(f(lane(l)))))
        };
        let v64 =
            |f: &dyn Fn(&Scenario) -> f64| -> [f64; L] { std::array::from_fn(|l| f(lane(l))) };
        let x0: [V<T, L>; 2] = [v(&|s| s.plant.x0[0]), v(&|s| s.plant.x0[1])];
        let sensors: [Sensor; L] = std::array::from_fn(|l| Sensor::new(&lane(l).sensor));
        let params: Vec<_> = (0..L).map(|l| &lane(l).sensor).collect();
        let lane_noise = LaneNoise::of(&sensors, &params);
        let lane_pcg = LanePcg::of(&sensors, &params).filter(|_| lane_noise.is_none());
        let lane_white = LaneWhite::of(std::array::from_fn(|l| lane(l).disturbance));
        let sources = LaneSources::of(
            batch,
            &sensors,
            lane_noise.is_some() || lane_pcg.is_some(),
            lane_white.is_some(),
        );
        // the PCG streams in lanes feed the inputs in lanes alone (lane by lane, in
        // `sample_lanes`, each lane's sensor and disturbance draw their own); there the
        // Philox draws feed transparent sensors alone (`sample_lanes` adds them to q)
        let in_lanes = sources.is_some();
        let lane_pcg = lane_pcg.filter(|_| in_lanes);
        let lane_white = lane_white.filter(|_| in_lanes);
        let lane_delay = LaneDelay::of(&sensors).filter(|_| in_lanes);
        let lane_noise =
            lane_noise.filter(|_| in_lanes || sensors.iter().all(Sensor::is_transparent));
        let accs: [MetricsAccumulator; L] = std::array::from_fn(|l| {
            let s = lane(l);
            MetricsAccumulator::new(
                s.duration,
                s.simulation.metrics_tail,
                StepSpec::of(&s.reference),
            )
        });
        let metrics = MetricsLanes::new(&accs);
        Lanes {
            j: v64(&|s| s.plant.model.j),
            f_coef: v(&|s| {
                let p = &s.plant.model;
                -(p.m * p.gravity * p.l) / (2.0 * p.j)
            }),
            inv_j: v(&|s| 1.0 / s.plant.model.j),
            x0,
            q: x0[0],
            qd: x0[1],
            act_max: v(&|s| s.actuator_u_max.unwrap_or(f64::INFINITY)),
            dts: v(&|s| s.simulation.dt),
            dt64: v64(&|s| s.simulation.dt),
            stage_references: false,
            stage_disturbance: true,
            sensors,
            lane_noise,
            lane_pcg,
            lane_white,
            lane_delay,
            sources,
            disturbances: std::array::from_fn(|l| Disturbance::new(lane(l).disturbance)),
            references: std::array::from_fn(|l| lane(l).reference),
            last_references: [(f64::NAN, RefSample::default()); L],
            last_at: ([f64::NAN; L], [[0.0; L]; 3]),
            metrics,
            counters: [Counters::default(); L],
            status: std::array::from_fn(|_| Status::Completed),
            cancel,
            steps: std::array::from_fn(|l| {
                let s = lane(l);
                (s.duration / s.simulation.dt).round().max(1.0) as u64
            }),
            bounds: v64(&|s| s.simulation.state_bound),
            monitors: std::array::from_fn(|_| None),
            any_monitor: false,
        }
    }

    /// The most steps any lane runs.
    pub fn max_steps(&self) -> u64 {
        self.steps.iter().copied().max().unwrap_or(0)
    }

    /// Monitors `f` on the lanes' rows; a lane whose rows the formula's bounds do not fit
    /// (or that reads a signal outside [`ROW_SIGNALS`]) gets none.
    pub fn monitor(&mut self, batch: &[Scenario], f: &crate::stl::Formula) {
        let columns: Option<Vec<usize>> = f
            .signals()
            .iter()
            .map(|s| ROW_SIGNALS.iter().position(|c| c == s))
            .collect();
        let Some(columns) = columns else {
            return;
        };
        for (l, sc) in batch.iter().enumerate() {
            let every = sc.simulation.output_every.max(1) as u64;
            let h = sc.simulation.dt * every as f64;
            if let Ok(monitor) = crate::stl::Monitor::new(f, h) {
                self.monitors[l] = Some(LaneMonitor {
                    monitor,
                    columns: columns.clone(),
                    every,
                    sample: vec![0.0; columns.len()],
                });
                self.any_monitor = true;
            }
        }
    }

    /// `ẋ` of the plant: `[q̇, f(q) + u/J + d]`.
    #[inline(always)]
    pub fn plant_derivative(
        &self,
        q: &V<T, L>,
        qd: &V<T, L>,
        d: &V<T, L>,
        u: &V<T, L>,
        out: &mut [V<T, L>; 2],
    ) {
        // sin q a step at a time across the lanes first (independent chains for the core)
        let mut sin_q = *q;
        T::v_sin_each(&mut sin_q);
        for l in 0..L {
            let f = self.f_coef[l] * sin_q[l];
            out[0][l] = qd[l];
            out[1][l] = f + u[l] * self.inv_j[l] + d[l];
        }
    }

    /// The plant alone over the step from the times `t`, u held: `substeps` RK4 steps of
    /// dt/`substeps` each, the disturbance at each stage's time (sampled-data mode, as
    /// `simulate_into` integrates it); `k` is scratch for the four stages.
    #[inline(always)]
    pub fn plant_substeps(
        &mut self,
        substeps: usize,
        t: &[f64; L],
        u: &V<T, L>,
        k: [&mut [V<T, L>; 2]; 4],
    ) {
        let [k1, k2, k3, k4] = k;
        // the substep and its half in f64 for the disturbance's times, rounded once to T for
        // the arithmetic (the same bits in f64)
        let mut h64 = [0.0; L];
        let mut h: V<T, L> = splat(T::zero());
        let mut half: V<T, L> = splat(T::zero());
        for l in 0..L {
            h64[l] = self.dt64[l] / substeps as f64;
            h[l] = T::lit(h64[l]);
            half[l] = T::lit(h64[l] * 0.5);
        }
        let (mut d1, mut d2, mut d4): (V<T, L>, V<T, L>, V<T, L>) =
            (splat(T::zero()), splat(T::zero()), splat(T::zero()));
        let (mut q, mut qd): (V<T, L>, V<T, L>) = (splat(T::zero()), splat(T::zero()));
        // a white-noise d drawn in lanes is held over the step (`LaneWhite`'s, not the lane's
        // `Disturbance`'s, which draws in `sample_lanes` alone)
        let white = self.lane_white.as_ref().map(|w| (w.normals.draws, w.held));
        for i in 0..substeps {
            for l in 0..L {
                let ts = t[l] + i as f64 * h64[l];
                let dist = &self.disturbances[l];
                d1[l] = T::lit(disturbance_at(dist, ts));
                d2[l] = T::lit(disturbance_at(dist, ts + h64[l] * 0.5));
                d4[l] = T::lit(disturbance_at(dist, ts + h64[l]));
            }
            if let Some((draws, held)) = white {
                for l in 0..L {
                    if draws[l] {
                        (d1[l], d2[l], d4[l]) = (T::lit(held[l]), T::lit(held[l]), T::lit(held[l]));
                    }
                }
            }
            self.plant_derivative(&self.q, &self.qd, &d1, u, k1);
            for l in 0..L {
                q[l] = self.q[l] + half[l] * k1[0][l];
                qd[l] = self.qd[l] + half[l] * k1[1][l];
            }
            self.plant_derivative(&q, &qd, &d2, u, k2);
            for l in 0..L {
                q[l] = self.q[l] + half[l] * k2[0][l];
                qd[l] = self.qd[l] + half[l] * k2[1][l];
            }
            self.plant_derivative(&q, &qd, &d2, u, k3);
            for l in 0..L {
                q[l] = self.q[l] + h[l] * k3[0][l];
                qd[l] = self.qd[l] + h[l] * k3[1][l];
            }
            self.plant_derivative(&q, &qd, &d4, u, k4);
            for l in 0..L {
                let six = h[l] / T::lit(6.0);
                self.q[l] = rk4_comb(self.q[l], six, k1[0][l], k2[0][l], k3[0][l], k4[0][l]);
                self.qd[l] = rk4_comb(self.qd[l], six, k1[1][l], k2[1][l], k3[1][l], k4[1][l]);
            }
        }
    }

    /// The inputs of step `k`: the draws in lanes where they can be ([`Self::draw_in_lanes`]),
    /// then [`Self::sample_in_lanes`] or [`Self::sample_lanes`].
    #[inline(always)]
    pub fn sample(&mut self, k: u64, io: &mut LaneIo<T, L>) {
        self.draw_in_lanes(k, io);
        if self.sources.is_some() {
            self.sample_in_lanes(k, io);
        } else {
            self.sample_lanes(k, io);
        }
    }

    /// The random draws of step `k` in lanes: the sensors' noise ([`LaneNoise`] on the Philox
    /// stream, [`LanePcg`] on the PCG one) and the white-noise disturbances' ([`LaneWhite`]),
    /// inlined into the kernel's instruction set.
    #[inline(always)]
    fn draw_in_lanes(&mut self, k: u64, io: &mut LaneIo<T, L>) {
        if let Some(noise) = &self.lane_noise {
            if noise.rate {
                noise.draw::<true>(k, &mut io.lane_noise);
            } else {
                noise.draw::<false>(k, &mut io.lane_noise);
            }
        }
        if let Some(p) = &mut self.lane_pcg {
            p.draw(&self.dt64, &mut io.lane_noise);
        }
        if let Some(w) = &mut self.lane_white {
            w.begin_step(&self.dt64);
        }
    }

    /// [`Self::sample_lanes`] where every lane's inputs are [`LaneSources`]: the sensors that
    /// draw their own noise lane by lane, then loops over the lanes (inlined into the kernel's
    /// instruction set), the sines' sin and cos across them where some lane has one. A parked
    /// lane's inputs are computed too (finite, unread).
    #[inline(always)]
    fn sample_in_lanes(&mut self, k: u64, io: &mut LaneIo<T, L>) {
        let Some(src) = &self.sources else {
            return;
        };
        if src.draws {
            for l in 0..L {
                if self.dt64[l] != 0.0 && src.ideal[l] == 0.0 {
                    let n = self.sensors[l].draw_noise();
                    io.lane_noise[0][l] = n[0];
                    io.lane_noise[1][l] = n[1];
                }
            }
        }
        if src.any_sine || src.any_quintic {
            self.sources_at::<true>(k, io);
        } else {
            self.sources_at::<false>(k, io);
        }
    }

    /// [`Self::sample_in_lanes`] after the noise: `SMOOTH` where some lane's reference is
    /// not a step (so that a batch of steps keeps its one loop, with no selects in it).
    #[inline(always)]
    fn sources_at<const SMOOTH: bool>(&mut self, k: u64, io: &mut LaneIo<T, L>) {
        let Some(src) = &self.sources else {
            return;
        };
        let (stage_r, stage_d) = (self.stage_references, self.stage_disturbance);
        let step = |t: f64, t0: f64, a: f64| if t >= t0 { a } else { 0.0 };
        // x1d, ẋ1d, ẍ1d at t of the lanes whose reference is not a step: the last stage
        // sample again where every lane's time is the same number
        let smooth = |l: usize| SMOOTH && src.smooth[l] != 0.0;
        let mut at_t = [[0.0; L]; 3];
        if SMOOTH {
            for l in 0..L {
                io.t[l] = k as f64 * self.dt64[l];
            }
            let mut again = true;
            for l in 0..L {
                again &= self.last_at.0[l] == io.t[l];
            }
            at_t = if again {
                self.last_at.1
            } else {
                src.at(&self.references, &io.t)
            };
        }
        for l in 0..L {
            let dt = self.dt64[l];
            let t = k as f64 * dt;
            io.t[l] = t;
            let (q, qd) = (self.q[l].to_f64_lossless(), self.qd[l].to_f64_lossless());
            // the scalar sensor's arithmetic on the draw (y = q exactly where ideal)
            let ideal = src.ideal[l] != 0.0;
            let (n0, n1) = (io.lane_noise[0][l], io.lane_noise[1][l]);
            io.y[l] = T::lit(if ideal { q } else { q + n0 });
            io.y_dot[l] = T::lit(if ideal { qd } else { qd + n1 });
            io.noise[l] = T::lit(if ideal { 0.0 } else { n0 });
            io.transparent[l] = true;
            let r_step = step(t, src.r_t0[l], src.r_amp[l]);
            io.r[l] = T::lit(if smooth(l) { at_t[0][l] } else { r_step });
            io.r_dot[l] = T::lit(if smooth(l) { at_t[1][l] } else { 0.0 });
            io.r_ddot[l] = T::lit(if smooth(l) { at_t[2][l] } else { 0.0 });
            io.q_t[l] = q;
            io.qd_t[l] = qd;
        }
        if !src.all_transparent {
            src.quantise_and_delay(self.lane_delay.as_mut(), k, io);
        }
        // the stage times' references and disturbances in loops of their own: the flags
        // tested inside the loop above became masked stores (`vmaskmovpd` in the AVX2 copy,
        // at a sixth of a store's rate on AMD's cores: docs/performance.md)
        if stage_r && SMOOTH {
            for (i, half) in [true, false].into_iter().enumerate() {
                let mut ts = [0.0; L];
                for l in 0..L {
                    let (t, dt) = (io.t[l], self.dt64[l]);
                    ts[l] = if half { t + dt * 0.5 } else { t + dt };
                }
                let at = src.at(&self.references, &ts);
                if !half {
                    self.last_at = (ts, at);
                }
                for l in 0..L {
                    let r_step = step(ts[l], src.r_t0[l], src.r_amp[l]);
                    io.r_stage[i][l] = T::lit(if smooth(l) { at[0][l] } else { r_step });
                    io.r_dot_stage[i][l] = T::lit(if smooth(l) { at[1][l] } else { 0.0 });
                }
            }
        } else if stage_r {
            for l in 0..L {
                let (t, dt) = (io.t[l], self.dt64[l]);
                for (i, ts) in [t + dt * 0.5, t + dt].into_iter().enumerate() {
                    io.r_stage[i][l] = T::lit(step(ts, src.r_t0[l], src.r_amp[l]));
                    io.r_dot_stage[i][l] = T::zero();
                }
            }
        }
        if stage_d && (src.any_d_sine || src.any_d_white) {
            // a sine d's sin across the lanes at the three stage times (as `disturbance_at`),
            // a white-noise d's held draw at all three
            let held = self.lane_white.as_ref().map_or([0.0; L], |w| w.held);
            for (i, f) in [0.0, 0.5, 1.0].into_iter().enumerate() {
                let mut x = [0.0; L];
                let mut ts = [0.0; L];
                for l in 0..L {
                    let (t, dt) = (io.t[l], self.dt64[l]);
                    ts[l] = if i == 0 { t } else { t + dt * f };
                    x[l] = src.d_omega[l] * ts[l];
                }
                if src.any_d_sine {
                    vmath::sin_each(&mut x);
                }
                for l in 0..L {
                    let d_step = step(ts[l], src.d_t0[l], src.d_value[l]);
                    let d_sine = src.d_sine_value[l] * x[l];
                    let d = if src.d_sine[l] != 0.0 { d_sine } else { d_step };
                    io.d_stage[i][l] = T::lit(if src.d_white[l] != 0.0 { held[l] } else { d });
                }
            }
        } else if stage_d {
            for l in 0..L {
                let (t, dt) = (io.t[l], self.dt64[l]);
                for (i, ts) in [t, t + dt * 0.5, t + dt].into_iter().enumerate() {
                    io.d_stage[i][l] = T::lit(step(ts, src.d_t0[l], src.d_value[l]));
                }
            }
        }
    }

    /// The per-lane inputs of step `k`: sensor samples, reference, disturbance at the stage
    /// times (the scalar engine's own types, lane by lane).
    #[inline(never)]
    fn sample_lanes(&mut self, k: u64, io: &mut LaneIo<T, L>) {
        for l in 0..L {
            let dt = self.dt64[l];
            if dt == 0.0 {
                // parked (finished, or padding): its inputs stay as they were, finite
                continue;
            }
            let t = k as f64 * dt;
            io.t[l] = t;
            let (q, qd) = (self.q[l].to_f64_lossless(), self.qd[l].to_f64_lossless());
            let (m, noise) = match &self.lane_noise {
                // the scalar sensor's arithmetic on the lanes' draw
                Some(ln) if ln.ideal[l] => (Measurement { y: q, q_dot: qd }, 0.0),
                Some(_) => {
                    let n = [io.lane_noise[0][l], io.lane_noise[1][l]];
                    let m = Measurement {
                        y: q + n[0],
                        q_dot: qd + n[1],
                    };
                    (m, n[0])
                }
                None => {
                    let m: Measurement<f64> = self.sensors[l].sample([q, qd]);
                    (m, self.sensors[l].noise()[0])
                }
            };
            io.y[l] = T::lit(m.y);
            io.y_dot[l] = T::lit(m.q_dot);
            io.noise[l] = T::lit(noise);
            io.transparent[l] = self.sensors[l].is_transparent();
            let rs = match self.last_references[l] {
                (tl, rl) if tl == t => rl,
                _ => reference_sample(&self.references[l], t),
            };
            io.r[l] = T::lit(rs.r);
            io.r_dot[l] = T::lit(rs.r_dot);
            io.r_ddot[l] = T::lit(rs.r_ddot);
            let half = dt * 0.5;
            if self.stage_references {
                for (i, ts) in [t + half, t + dt].into_iter().enumerate() {
                    let rs = reference_sample(&self.references[l], ts);
                    io.r_stage[i][l] = T::lit(rs.r);
                    io.r_dot_stage[i][l] = T::lit(rs.r_dot);
                    if i == 1 {
                        self.last_references[l] = (ts, rs);
                    }
                }
            }
            let dist = &mut self.disturbances[l];
            dist.begin_step();
            if self.stage_disturbance {
                io.d_stage[0][l] = T::lit(disturbance_at(dist, t));
                io.d_stage[1][l] = T::lit(disturbance_at(dist, t + half));
                io.d_stage[2][l] = T::lit(disturbance_at(dist, t + dt));
            }
            io.q_t[l] = q;
            io.qd_t[l] = qd;
        }
    }

    /// Counters, metrics and checks after step `k`, parking the lanes that finished (plant and
    /// controller); `true` when every lane is done.
    #[inline(always)]
    pub fn record_lanes(
        &mut self,
        k: u64,
        io: &LaneIo<T, L>,
        done: &mut [bool; L],
        ctl: &mut impl ControllerLanes,
    ) -> bool {
        for l in 0..L {
            let live = !done[l] as u64;
            let c = &mut self.counters[l];
            c.steps += live;
            c.g_floor_steps += (io.floor[l] as u64) & live;
            c.saturated_steps += (io.saturated[l] as u64) & live;
            c.nonfinite_steps += (io.nonfinite[l] as u64) & live;
        }
        let mut live = [0.0; L];
        let mut r = [0.0; L];
        let mut u = [0.0; L];
        for l in 0..L {
            live[l] = if done[l] { 0.0 } else { 1.0 };
            r[l] = io.r[l].to_f64_lossless();
            u[l] = io.u[l].to_f64_lossless();
        }
        self.metrics.push_all(&live, &io.t, &io.q_t, &r, &u);
        let checks = self.checks_due(k, done);
        if self.any_monitor {
            self.monitor_lanes(k, io, done);
        }
        if checks {
            self.check_lanes(k, io, done, ctl);
        }
        // park finished lanes (their results are recorded): found by a test across the
        // lanes first — a loop that parked in place became 25 masked stores in every step,
        // a twentieth of the kernel's time, for lanes that finish once
        let mut to_park = false;
        for l in 0..L {
            to_park |= done[l] & (self.dt64[l] != 0.0);
        }
        if to_park {
            self.park_finished(done, ctl);
        }
        done.iter().all(|d| *d)
    }

    /// Parks every lane that is done and not parked yet.
    #[cold]
    #[inline(never)]
    fn park_finished(&mut self, done: &[bool; L], ctl: &mut impl ControllerLanes) {
        for l in 0..L {
            if done[l] && self.dt64[l] != 0.0 {
                self.park(l, ctl);
            }
        }
    }

    /// The monitors' rows of step `k`: the row of the sample at t, the state before the step
    /// (`engine::row`), every `every` steps.
    #[inline(never)]
    fn monitor_lanes(&mut self, k: u64, io: &LaneIo<T, L>, done: &[bool; L]) {
        for l in 0..L {
            if done[l] {
                continue;
            }
            if let Some(m) = &mut self.monitors[l] {
                if k % m.every == 0 {
                    let r = io.r[l].to_f64_lossless();
                    m.push([
                        io.t[l],
                        io.q_t[l],
                        r,
                        r - io.q_t[l],
                        io.qd_t[l],
                        io.r_dot[l].to_f64_lossless(),
                    ]);
                }
            }
        }
    }

    /// Whether some live lane has a check due after step `k` ([`Self::check_lanes`]): the
    /// periodic full check (and the poll of the cancel token with it), its last step, or the
    /// cheap bound test failed.
    #[inline(always)]
    fn checks_due(&self, k: u64, done: &[bool; L]) -> bool {
        let mut due = (k + 1) % crate::sim::engine::FULL_CHECK_EVERY == 0;
        for l in 0..L {
            let (q, qd) = (self.q[l].to_f64_lossless(), self.qd[l].to_f64_lossless());
            let quick = (q.abs() <= self.bounds[l]) & (qd.abs() <= self.bounds[l]);
            due |= !done[l] & (!quick | (k + 1 == self.steps[l]));
        }
        due
    }

    /// The checks after step `k` lane by lane: the cancel token, the state's bounds and
    /// finiteness (`engine::check`), and the final instant with the u held over the last step.
    #[inline(never)]
    fn check_lanes(
        &mut self,
        k: u64,
        io: &LaneIo<T, L>,
        done: &mut [bool; L],
        ctl: &mut impl ControllerLanes,
    ) {
        for l in 0..L {
            if done[l] {
                continue;
            }
            let steps = self.steps[l];
            let t_next = io.t[l] + self.dt64[l];
            let full = (k + 1) % crate::sim::engine::FULL_CHECK_EVERY == 0 || k + 1 == steps;
            if full && (k + 1) % crate::sim::engine::POLL_EVERY == 0 && self.cancel.is_cancelled() {
                self.status[l] = Status::Interrupted { t: t_next };
                done[l] = true;
                continue;
            }
            let (q, qd) = (self.q[l].to_f64_lossless(), self.qd[l].to_f64_lossless());
            let quick = q.abs() <= self.bounds[l] && qd.abs() <= self.bounds[l];
            if full || !quick {
                if let Some(reason) = self.full_check(l, ctl.finite(l)) {
                    self.status[l] = Status::Failed { t: t_next, reason };
                    done[l] = true;
                    continue;
                }
            }
            if k + 1 == steps {
                // the final instant, with the u held over the last step
                let tf = steps as f64 * self.dt64[l];
                let rf = reference_sample(&self.references[l], tf);
                let u = io.u[l].to_f64_lossless();
                self.metrics.push(l, tf, q, rf.r, u);
                if let Some(m) = &mut self.monitors[l] {
                    m.push([tf, q, rf.r, rf.r - q, qd, rf.r_dot]);
                }
                done[l] = true;
            }
        }
    }

    /// Parks finished lane `l` where its arithmetic is cheap and finite until the batch ends:
    /// the plant at its initial state, the controller where [`ControllerLanes::park`] puts
    /// it, and dt = 0 (so it stays there). A lane left to run on after it failed would diverge
    /// again and again, each time through the slow paths: in a falsification that drives half
    /// the candidates to divergence, that cost the batch a third of its time.
    pub fn park(&mut self, l: usize, ctl: &mut impl ControllerLanes) {
        self.q[l] = self.x0[0][l];
        self.qd[l] = self.x0[1][l];
        self.dts[l] = T::zero();
        self.dt64[l] = 0.0;
        ctl.park(l);
    }

    /// `engine::check` for lane `l`, its controller state finite or not.
    fn full_check(&self, l: usize, controller_finite: bool) -> Option<String> {
        let plant = rsmc_core::SingleLink {
            j: self.j[l],
            m: 1.0,
            l: 1.0,
            gravity: 0.0,
        };
        let xc = [if controller_finite { 0.0 } else { f64::NAN }];
        let x = [self.q[l].to_f64_lossless(), self.qd[l].to_f64_lossless()];
        crate::sim::engine::check(&plant, &x, &xc, self.bounds[l])
    }

    /// The first `n` lanes' results, with ρ of their monitors.
    pub fn outputs(mut self, n: usize) -> Vec<(RunOutput, Option<f64>)> {
        (0..n)
            .map(|l| {
                let rho = self.monitors[l]
                    .take()
                    .and_then(|m| m.monitor.robustness().ok());
                let metrics = self.metrics.finish(l);
                let out = RunOutput {
                    trace: Default::default(),
                    metrics,
                    status: self.status[l].clone(),
                    counters: self.counters[l],
                };
                (out, rho)
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::kinds::ReferenceKind;
    use crate::Value;

    /// Every input [`Lanes::sample_in_lanes`] writes, as bits.
    fn bits<T: Lane, const L: usize>(io: &LaneIo<T, L>) -> Vec<u64> {
        let mut v: Vec<u64> = Vec::new();
        let mut put = |x: &[T]| v.extend(x.iter().map(|x| x.to_f64_lossless().to_bits()));
        for x in [&io.y, &io.y_dot, &io.noise, &io.r, &io.r_dot, &io.r_ddot] {
            put(&x[..]);
        }
        for x in io.r_stage.iter().chain(&io.r_dot_stage).chain(&io.d_stage) {
            put(&x[..]);
        }
        for x in [&io.t, &io.q_t, &io.qd_t] {
            v.extend(x.iter().map(|x| x.to_bits()));
        }
        v.extend(io.transparent.iter().map(|&b| b as u64));
        v
    }

    /// The inputs sampled in lanes are those sampled lane by lane with the scalar engine's
    /// sensor, disturbance and the batch's reference ([`reference_sample`]), bit for bit: noise
    /// on y and the rate with a bias, an ideal sensor beside noisy ones, steps of the reference
    /// and the disturbance before, at and between the stage times, sines through every
    /// quadrant and quintic steps before, during and after their transition (`kinds`: steps
    /// alone, sines beside steps, a quintic beside sines and a step, sines alone), a constant
    /// disturbance and none, sine disturbances beside steps and alone, white-noise ones beside
    /// a sine and a step and alone (`dists`), both noise streams, f64 and f32 lanes, the stage
    /// references on and off (on, the last stage sample is reused at the next step's t where
    /// the times are the same number, in both paths). The PCG stream is drawn in lanes
    /// ([`LanePcg`], with noise on the rate too) against each lane's own sensor, and a
    /// white-noise d ([`LaneWhite`]) against each lane's own `Disturbance`; 4 000 steps, so
    /// that their retries (~2 % of draws) happen in every lane.
    fn check<T: Lane>(
        stream: &str,
        rate: bool,
        kinds: [ReferenceKind; 4],
        dists: [&str; 4],
        held: bool,
    ) {
        const L: usize = 4;
        let batch: Vec<Scenario> = (0..L)
            .map(|l| {
                let mut s = Scenario::minimal("lanes", 1.0, kinds[l]);
                let set = |s: &mut Scenario, p: &str, v: f64| s.set(p, v).expect(p);
                set(&mut s, "simulation.dt", 1e-3);
                set(&mut s, "reference.amplitude", 0.1 + 0.2 * l as f64);
                match kinds[l] {
                    ReferenceKind::Sine => {
                        // a quadrant every 4–30 steps; a phase and an offset
                        set(&mut s, "reference.omega", [50.0, 120.0, 400.0, 75.0][l]);
                        set(&mut s, "reference.phase", -0.4 * l as f64);
                        set(&mut s, "reference.offset", 0.05 * l as f64);
                    }
                    ReferenceKind::QuinticStep => {
                        set(&mut s, "reference.t0", 0.0105);
                        set(&mut s, "reference.transition", 0.0123);
                    }
                    _ => set(&mut s, "reference.t0", [0.0, 0.0105, 0.0125, 0.2][l]),
                }
                s.set("sensor.noise_stream", Value::Choice(stream.into()))
                    .unwrap();
                if l != 2 {
                    set(&mut s, "sensor.noise_std", 1e-3 * (l + 1) as f64);
                    if rate {
                        set(&mut s, "sensor.velocity_noise_std", 0.01 * l as f64);
                    }
                    set(&mut s, "sensor.bias", 1e-4 * l as f64);
                    set(&mut s, "sensor.seed", 11.0 + l as f64);
                }
                if held {
                    // quantised, delayed, both (the ideal lane 2 stays ideal)
                    let (quantum, delay) = [(1e-4, 0.0), (0.0, 3.0), (0.0, 0.0), (2e-3, 1.0)][l];
                    set(&mut s, "sensor.quantization", quantum);
                    s.set("sensor.delay_samples", Value::Int(delay as u64))
                        .unwrap();
                }
                let kind = dists[l];
                s.set("disturbance.kind", Value::Choice(kind.into()))
                    .unwrap();
                if kind != "none" && kind != "white_noise" {
                    set(&mut s, "disturbance.value", 0.5 - 0.3 * l as f64);
                }
                if kind == "step" {
                    set(&mut s, "disturbance.t0", [0.0125, 0.0, 0.0, 0.0095][l]);
                }
                if kind == "sine" {
                    set(&mut s, "disturbance.omega", 30.0 + 40.0 * l as f64);
                }
                if kind == "white_noise" {
                    set(&mut s, "disturbance.value", 0.2 + 0.1 * l as f64);
                    set(&mut s, "disturbance.seed", 5.0 + l as f64);
                }
                s
            })
            .collect();
        for stage in [false, true] {
            let mut a = Lanes::<T, L>::new(&batch, Cancel::never());
            let mut b = Lanes::<T, L>::new(&batch, Cancel::never());
            assert!(a.sources.is_some(), "the batch's inputs go in lanes");
            let pcg_in_lanes = stream == "pcg";
            assert_eq!(a.lane_pcg.is_some(), pcg_in_lanes, "{stream}, rate {rate}");
            assert_eq!(a.lane_noise.is_some(), stream == "philox", "{stream}");
            let white = dists.contains(&"white_noise");
            assert_eq!(a.lane_white.is_some(), white, "{dists:?}");
            a.stage_references = stage;
            b.stage_references = stage;
            // b as a batch lane by lane: the Philox draws in lanes feed transparent sensors
            // alone (`Lanes::new`)
            let transparent = b.sensors.iter().all(Sensor::is_transparent);
            b.lane_noise = b.lane_noise.take().filter(|_| transparent);
            let (mut ia, mut ib) = (LaneIo::<T, L>::default(), LaneIo::<T, L>::default());
            let steps = if pcg_in_lanes || white { 4_000 } else { 40 };
            let again = (0..steps).filter(|&k| (k + 1) as f64 * 1e-3 == k as f64 * 1e-3 + 1e-3);
            assert!(
                again.count() > steps as usize / 4,
                "steps that reuse a stage sample"
            );
            for k in 0..steps {
                for lanes in [&mut a, &mut b] {
                    for l in 0..L {
                        lanes.q[l] = T::lit(0.3 * (k as f64 * 0.1 + l as f64).sin());
                        lanes.qd[l] = T::lit(-0.7 * (k as f64 * 0.2).cos());
                    }
                }
                a.draw_in_lanes(k, &mut ia);
                if let Some(noise) = &b.lane_noise {
                    // (the lane-by-lane path takes the Philox noise from the lanes' draw)
                    noise.draw::<true>(k, &mut ib.lane_noise);
                }
                a.sample_in_lanes(k, &mut ia);
                b.sample_lanes(k, &mut ib);
                assert_eq!(
                    bits(&ia),
                    bits(&ib),
                    "{stream}, rate {rate}, {kinds:?}, {dists:?}, held {held}, \
                     stage references {stage}, k = {k}"
                );
            }
        }
    }

    /// The lane-by-lane path reuses a step's last reference sample (t + dt) as the next
    /// step's at t where the two times are the same number: every sample it hands out is, bit
    /// for bit, the reference sampled afresh at that time — on sines at 10 kHz (where three
    /// steps in four reuse) and 1 kHz, the stage references on and off (the test samples the
    /// batch lane by lane, as a batch whose inputs cannot go in lanes is).
    #[test]
    fn a_reused_reference_sample_is_the_fresh_one() {
        const L: usize = 4;
        let batch: Vec<Scenario> = (0..L)
            .map(|l| {
                let mut s = Scenario::minimal("sine", 1.0, ReferenceKind::Sine);
                s.set("simulation.dt", [1e-4, 1e-3, 1e-4, 3e-4][l]).unwrap();
                s.set("reference.omega", 1.0 + 2.0 * l as f64).unwrap();
                s.set("reference.phase", 0.3 * l as f64).unwrap();
                s
            })
            .collect();
        for stage in [false, true] {
            let mut lanes = Lanes::<f64, L>::new(&batch, Cancel::never());
            lanes.stage_references = stage;
            let mut io = LaneIo::<f64, L>::default();
            let mut reused = 0;
            for k in 0..2_000u64 {
                lanes.sample_lanes(k, &mut io);
                for l in 0..L {
                    let (dt, rf) = (lanes.dt64[l], &lanes.references[l]);
                    let t = k as f64 * dt;
                    reused += usize::from(stage && (k + 1) as f64 * dt == t + dt);
                    let fresh = reference_sample(rf, t);
                    let got = [io.r[l], io.r_dot[l], io.r_ddot[l]];
                    let want = [fresh.r, fresh.r_dot, fresh.r_ddot];
                    assert!(
                        got.iter()
                            .zip(&want)
                            .all(|(a, b)| a.to_bits() == b.to_bits()),
                        "lane {l}, k = {k}, stage {stage}: {got:?} against {want:?}"
                    );
                    if stage {
                        for (i, ts) in [t + dt * 0.5, t + dt].into_iter().enumerate() {
                            let f = reference_sample(rf, ts);
                            assert_eq!(io.r_stage[i][l].to_bits(), f.r.to_bits(), "k = {k}");
                            assert_eq!(io.r_dot_stage[i][l].to_bits(), f.r_dot.to_bits());
                        }
                    }
                }
            }
            if stage {
                assert!(reused > 4_000 && reused < 8_000, "{reused} reuses");
            }
        }
    }

    #[test]
    fn inputs_sampled_in_lanes_are_the_lane_by_lane_bits() {
        use ReferenceKind::{QuinticStep as Q, Sine, Step};
        let d = ["step", "constant", "none", "step"];
        let d_sines = ["sine", "constant", "sine", "step"];
        let d_white = ["white_noise", "sine", "step", "white_noise"];
        for (kinds, dists) in [
            ([Step; 4], d),
            ([Step, Sine, Step, Sine], d),
            ([Q, Sine, Step, Sine], d_sines),
            ([Sine; 4], ["sine"; 4]),
            ([Step, Sine, Step, Step], d_white),
            ([Step; 4], ["white_noise"; 4]),
        ] {
            for (rate, held) in [(true, false), (false, false), (true, true), (false, true)] {
                check::<f64>("pcg", rate, kinds, dists, held);
                check::<f64>("philox", rate, kinds, dists, held);
                check::<f32>("pcg", rate, kinds, dists, held);
                check::<f32>("philox", rate, kinds, dists, held);
            }
        }
    }
}
