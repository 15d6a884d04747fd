//! The position sensor: white noise (seeded), quantisation and a delay of whole samples.
//!
//! The noise comes from one of two streams ([`NoiseStream`]): the sequential PCG generator
//! with the ziggurat normal (the default, every shipped result's), or the counter-based
//! Philox stream of [`super::philox`], which SIMD lanes draw side by side.

use std::collections::VecDeque;

use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rand_pcg::Pcg64Mcg;
use rsmc_core::Measurement;

use super::philox;

/// Where the sensor's noise samples come from (`sensor.noise_stream`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum NoiseStream {
    /// PCG-64 (MCG) with the ziggurat normal (`rand_distr`), drawn in sequence: one normal
    /// per noisy channel per sample, y's first. The default; Table 1, the figures and every
    /// shipped study are drawn from it.
    #[default]
    Pcg,
    /// Philox4x32-10 and Box–Muller ([`super::philox`]): sample k's pair is a function of
    /// (seed, k) alone, y's noise the pair's first, the rate's its second.
    Philox,
}

/// The sensor's settings (plain runtime values; [`crate::scenario::spec`] resolves them from a file).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SensorParams {
    /// Standard deviation of white noise on y (rad), ≥ 0.
    pub noise_std: f64,
    /// Standard deviation of white noise on the measured rate (rad/s), ≥ 0.
    pub velocity_noise_std: f64,
    /// A constant offset of y (rad): a miscalibrated encoder, or the at-rest bias of ỹ the
    /// soak found, imposed.
    pub bias: f64,
    /// Seed of the noise generator.
    pub seed: u64,
    /// The noise generator.
    pub noise_stream: NoiseStream,
    /// Quantisation step of y (rad), ≥ 0; 0 = off.
    pub quantization: f64,
    /// Delay of the measurement in whole samples.
    pub delay_samples: usize,
}

/// A sampled joint sensor.
#[derive(Clone, Debug)]
pub struct Sensor {
    noise_std: f64,
    velocity_noise_std: f64,
    bias: f64,
    quantization: f64,
    delay: usize,
    rng: Pcg64Mcg,
    stream: NoiseStream,
    key: [u32; 2],
    // samples taken: the Philox stream's counter
    count: u64,
    buffer: VecDeque<Measurement<f64>>,
    last_noise: [f64; 2],
    ideal: bool,
}

impl Sensor {
    /// A sensor with the given settings.
    pub fn new(cfg: &SensorParams) -> Self {
        Self {
            noise_std: cfg.noise_std,
            velocity_noise_std: cfg.velocity_noise_std,
            bias: cfg.bias,
            quantization: cfg.quantization,
            delay: cfg.delay_samples,
            rng: Pcg64Mcg::seed_from_u64(cfg.seed),
            stream: cfg.noise_stream,
            key: philox::key_of(cfg.seed),
            count: 0,
            buffer: VecDeque::with_capacity(cfg.delay_samples + 1),
            last_noise: [0.0; 2],
            ideal: cfg.noise_std == 0.0
                && cfg.velocity_noise_std == 0.0
                && cfg.bias == 0.0
                && cfg.quantization == 0.0
                && cfg.delay_samples == 0,
        }
    }

    /// A perfect sensor.
    pub fn ideal() -> Self {
        Self::new(&SensorParams::default())
    }

    /// `true` without quantisation and delay: then the measurement inside a continuous-time
    /// step is `q(t) + n_k` with the step's noise sample `n_k` held (see [`Self::noise`]).
    pub fn is_transparent(&self) -> bool {
        self.quantization == 0.0 && self.delay == 0
    }

    /// `true` when the sensor adds nothing (no noise, bias, quantisation or delay): a sample
    /// is the joint's `[q, q̇]` exactly.
    pub fn is_ideal(&self) -> bool {
        self.ideal
    }

    /// The quantum y is rounded to (rad; 0: none).
    pub fn quantization(&self) -> f64 {
        self.quantization
    }

    /// The delay of the measurement, in whole samples.
    pub fn delay(&self) -> usize {
        self.delay
    }

    /// The noise sample `[n_q, n_q̇]` drawn by the last [`Self::sample`].
    pub fn noise(&self) -> [f64; 2] {
        self.last_noise
    }

    /// Takes one sample of the joint `[q, q̇]`.
    #[inline]
    pub fn sample(&mut self, joint: [f64; 2]) -> Measurement<f64> {
        if self.ideal {
            return Measurement {
                y: joint[0],
                q_dot: joint[1],
            };
        }
        self.sample_real(joint)
    }

    /// Draws the next sample's noise `[n_q + bias, n_q̇]` (what [`Self::noise`] then returns):
    /// a transparent sensor's sample is the joint plus this. (The batched engine draws so and
    /// adds in lanes.)
    #[inline]
    pub fn draw_noise(&mut self) -> [f64; 2] {
        let n = match self.stream {
            NoiseStream::Pcg => {
                let (n_y, n_v) = self.pcg_noise();
                [n_y, n_v]
            }
            NoiseStream::Philox => {
                let k = self.count;
                self.count += 1;
                philox_noise::<true>(
                    [self.noise_std, self.velocity_noise_std, self.bias],
                    self.key,
                    k,
                )
            }
        };
        self.last_noise = n;
        n
    }

    fn sample_real(&mut self, joint: [f64; 2]) -> Measurement<f64> {
        let n = self.draw_noise();
        let m = Measurement {
            y: quantise(joint[0] + n[0], self.quantization),
            q_dot: joint[1] + n[1],
        };
        if self.delay == 0 {
            return m;
        }
        if self.buffer.is_empty() {
            // before the first `delay` samples exist, the sensor repeats the first one
            self.buffer.extend(std::iter::repeat_n(m, self.delay));
        }
        self.buffer.push_back(m);
        self.buffer.pop_front().unwrap_or(m)
    }

    /// The PCG stream's `(n_y + bias, n_q̇)`. A pair, not an array: the array came back
    /// through memory and the batched engine's one 16-byte load of its two 8-byte stores could
    /// not be forwarded — a stall in every lane of every step where the lanes call the sensor
    /// (docs/performance.md; most batches now draw this stream in lanes instead).
    fn pcg_noise(&mut self) -> (f64, f64) {
        let (mut n_y, mut n_v) = (0.0, 0.0);
        if self.noise_std > 0.0 {
            let z: f64 = StandardNormal.sample(&mut self.rng);
            n_y = self.noise_std * z;
        }
        // the bias is part of the held sample, so a continuous step sees q(t) + n_k + bias
        n_y += self.bias;
        if self.velocity_noise_std > 0.0 {
            let z: f64 = StandardNormal.sample(&mut self.rng);
            n_v = self.velocity_noise_std * z;
        }
        (n_y, n_v)
    }
}

/// y rounded to the nearest multiple of `quantum` (half away from zero); y itself where
/// `quantum` is 0 (no quantisation).
#[inline(always)]
pub fn quantise(y: f64, quantum: f64) -> f64 {
    if quantum > 0.0 {
        (y / quantum).round() * quantum
    } else {
        y
    }
}

/// Sample `k`'s noise `[n_y, n_q̇]` from the Philox stream of `key`, for the standard deviations
/// and bias `[σ_y, σ_q̇, bias]`: σ_y·z₁ + bias and σ_q̇·z₂, a channel with σ = 0 exactly 0 (+
/// bias). Branch-free, so that the batched engine's lanes call it in a loop that vectorises
/// and get the bits the scalar sensor gets; `RATE = false` skips the rate's channel (its σ is
/// 0 in every lane), which gives the same values.
#[inline(always)]
pub fn philox_noise<const RATE: bool>(sd: [f64; 3], key: [u32; 2], k: u64) -> [f64; 2] {
    let (r, theta) = philox::polar(key, k);
    let ny = if sd[0] > 0.0 {
        sd[0] * philox::first(r, theta)
    } else {
        0.0
    };
    let nv = if RATE && sd[1] > 0.0 {
        sd[1] * philox::second(r, theta)
    } else {
        0.0
    };
    [ny + sd[2], nv]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn delay_and_quantisation() {
        let mut s = Sensor::new(&SensorParams {
            quantization: 0.01,
            delay_samples: 2,
            ..Default::default()
        });
        let ys: Vec<f64> = [0.123, 0.2, 0.3, 0.4]
            .iter()
            .map(|&q| s.sample([q, 0.0]).y)
            .collect();
        assert!((ys[0] - 0.12).abs() < 1e-12 && (ys[1] - 0.12).abs() < 1e-12);
        assert!((ys[2] - 0.12).abs() < 1e-12 && (ys[3] - 0.2).abs() < 1e-12);
    }

    /// The Philox stream: sample k of the sensor is `philox_noise` of (seed, k), y's noise
    /// the pair's first and the rate's its second whichever channels are on (turning on the
    /// rate's noise leaves y's as it was: no shared sequence), the bias added to y's, and the
    /// standard deviation the one asked for.
    #[test]
    fn the_philox_stream_is_a_function_of_seed_and_sample() {
        let cfg = SensorParams {
            noise_std: 1e-3,
            bias: 2e-4,
            seed: 11,
            noise_stream: NoiseStream::Philox,
            ..Default::default()
        };
        let key = philox::key_of(11);
        let mut s = Sensor::new(&cfg);
        let mut with_rate = Sensor::new(&SensorParams {
            velocity_noise_std: 0.1,
            ..cfg
        });
        let n = 20_000;
        let mut sum2 = 0.0;
        for k in 0..n {
            let y = s.sample([0.3, 0.0]).y;
            let m = with_rate.sample([0.3, -1.0]);
            let z = philox::normal_pair(key, k);
            assert_eq!(y, 0.3 + (1e-3 * z[0] + 2e-4), "sample {k}");
            assert_eq!(m.y, y, "sample {k}: the rate's noise moved y's");
            assert_eq!(m.q_dot, -1.0 + 0.1 * z[1], "sample {k}");
            sum2 += (y - 0.3 - 2e-4).powi(2);
        }
        // relative standard error of the sample std 1/√(2n) = 0.5 %; allow 3 %
        let sd = (sum2 / n as f64).sqrt();
        assert!((sd / 1e-3 - 1.0).abs() < 0.03, "std {sd}");
        // the PCG stream is another realisation
        let mut pcg = Sensor::new(&SensorParams {
            noise_stream: NoiseStream::Pcg,
            ..cfg
        });
        assert_ne!(
            pcg.sample([0.0, 0.0]).y,
            Sensor::new(&cfg).sample([0.0, 0.0]).y
        );
    }

    #[test]
    fn noise_is_seeded_and_has_its_std() {
        let cfg = SensorParams {
            noise_std: 1e-3,
            seed: 7,
            ..Default::default()
        };
        let draw = |cfg: &SensorParams| {
            let mut s = Sensor::new(cfg);
            (0..20_000)
                .map(|_| s.sample([0.0, 0.0]).y)
                .collect::<Vec<_>>()
        };
        let a = draw(&cfg);
        assert_eq!(a, draw(&cfg));
        let var = a.iter().map(|x| x * x).sum::<f64>() / a.len() as f64;
        // sample std of 20 000 normals: relative standard error 1/sqrt(2n) = 0.5 %; allow 3 %
        assert!((var.sqrt() / 1e-3 - 1.0).abs() < 0.03, "std {}", var.sqrt());
    }
}
