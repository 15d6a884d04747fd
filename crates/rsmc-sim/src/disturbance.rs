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

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg(kind: DisturbanceKind) -> DisturbanceCfg {
        DisturbanceCfg {
            kind,
            value: Some(2.0),
            t0: Some(1.0),
            omega: Some(3.0),
            seed: Some(5),
        }
    }

    #[test]
    fn shapes() {
        assert_eq!(
            Disturbance::new(&cfg(DisturbanceKind::Constant)).at(0.3),
            2.0
        );
        let step = Disturbance::new(&cfg(DisturbanceKind::Step));
        assert_eq!((step.at(0.99), step.at(1.0)), (0.0, 2.0));
        let sine = Disturbance::new(&cfg(DisturbanceKind::Sine));
        assert!((sine.at(0.5) - 2.0 * 1.5f64.sin()).abs() < 1e-15);
        assert_eq!(Disturbance::none().at(3.0), 0.0);
    }

    #[test]
    fn white_noise_is_held_and_seeded() {
        let mut a = Disturbance::new(&cfg(DisturbanceKind::WhiteNoise));
        let mut b = Disturbance::new(&cfg(DisturbanceKind::WhiteNoise));
        a.begin_step();
        b.begin_step();
        assert_eq!(a.at(0.0), a.at(0.7), "held over the step");
        assert_eq!(a.at(0.0), b.at(0.0), "same seed, same sample");
        let first = a.at(0.0);
        a.begin_step();
        assert_ne!(first, a.at(0.0));
    }
}
