//! Disturbances d(t), entering the plant as `b (f + g u + d)` (eq. 3).

use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rand_pcg::Pcg64Mcg;

use crate::scenario::{DisturbanceCfg, DisturbanceKind};

/// A disturbance signal. White noise is drawn once per step ([`Self::begin_step`]) and held.
#[derive(Clone, Debug)]
pub struct Disturbance {
    kind: DisturbanceKind,
    value: f64,
    t0: f64,
    omega: f64,
    rng: Pcg64Mcg,
    held: f64,
}

impl Disturbance {
    /// From the scenario section (defaults filled by [`crate::Scenario::resolved`]).
    pub fn new(cfg: &DisturbanceCfg) -> Self {
        Self {
            kind: cfg.kind,
            value: cfg.value.unwrap_or(0.0),
            t0: cfg.t0.unwrap_or(0.0),
            omega: cfg.omega.unwrap_or(1.0),
            rng: Pcg64Mcg::seed_from_u64(cfg.seed.unwrap_or(0)),
            held: 0.0,
        }
    }

    /// d = 0.
    pub fn none() -> Self {
        Self::new(&DisturbanceCfg::default())
    }

    /// Draws the white-noise sample of the step that starts now.
    pub fn begin_step(&mut self) {
        if self.kind == DisturbanceKind::WhiteNoise {
            let z: f64 = StandardNormal.sample(&mut self.rng);
            self.held = self.value * z;
        }
    }

    /// d(t).
    #[inline]
    pub fn at(&self, t: f64) -> f64 {
        match self.kind {
            DisturbanceKind::None => 0.0,
            DisturbanceKind::Constant => self.value,
            DisturbanceKind::Step => {
                if t >= self.t0 {
                    self.value
                } else {
                    0.0
                }
            }
            DisturbanceKind::Sine => self.value * (self.omega * t).sin(),
            DisturbanceKind::WhiteNoise => self.held,
        }
    }
}
