//! Disturbances d(t), entering the plant as `b (f + g u + d)` (eq. 3).

use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rand_pcg::Pcg64Mcg;

/// The shape of d(t) (rad/s²).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Shape {
    /// d = 0 (the paper).
    #[default]
    None,
    /// d = value.
    Constant {
        /// Level (rad/s²).
        value: f64,
    },
    /// d = value for t ≥ t0.
    Step {
        /// Level (rad/s²).
        value: f64,
        /// Step time (s).
        t0: f64,
    },
    /// d = value · sin(omega t).
    Sine {
        /// Amplitude (rad/s²).
        value: f64,
        /// ω (rad/s).
        omega: f64,
    },
    /// White noise of standard deviation `std`, drawn once per step and held, seeded.
    WhiteNoise {
        /// Standard deviation (rad/s²).
        std: f64,
        /// Seed of the generator.
        seed: u64,
    },
}

/// A disturbance signal. White noise is drawn once per step ([`Self::begin_step`]) and held.
#[derive(Clone, Debug)]
pub struct Disturbance {
    shape: Shape,
    rng: Pcg64Mcg,
    held: f64,
}

impl Disturbance {
    /// A disturbance of the given shape.
    pub fn new(shape: Shape) -> Self {
        let seed = match shape {
            Shape::WhiteNoise { seed, .. } => seed,
            _ => 0,
        };
        Self {
            shape,
            rng: Pcg64Mcg::seed_from_u64(seed),
            held: 0.0,
        }
    }

    /// d = 0.
    pub fn none() -> Self {
        Self::new(Shape::None)
    }

    /// Draws the white-noise sample of the step that starts now.
    #[inline]
    pub fn begin_step(&mut self) {
        if let Shape::WhiteNoise { std, .. } = self.shape {
            let z: f64 = StandardNormal.sample(&mut self.rng);
            self.held = std * z;
        }
    }

    /// d(t).
    #[inline]
    pub fn at(&self, t: f64) -> f64 {
        self.at_with(t, f64::sin)
    }

    /// [`Self::at`] with a sine's sin from `sin` (the batched engine's lane maths; the
    /// platform's in [`Self::at`]).
    #[inline(always)]
    pub fn at_with(&self, t: f64, sin: impl Fn(f64) -> f64) -> f64 {
        match self.shape {
            Shape::None => 0.0,
            Shape::Constant { value } => value,
            Shape::Step { value, t0 } => {
                if t >= t0 {
                    value
                } else {
                    0.0
                }
            }
            Shape::Sine { value, omega } => value * sin(omega * t),
            Shape::WhiteNoise { .. } => self.held,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shapes() {
        assert_eq!(
            Disturbance::new(Shape::Constant { value: 2.0 }).at(0.3),
            2.0
        );
        let step = Disturbance::new(Shape::Step {
            value: 2.0,
            t0: 1.0,
        });
        assert_eq!((step.at(0.99), step.at(1.0)), (0.0, 2.0));
        let sine = Disturbance::new(Shape::Sine {
            value: 2.0,
            omega: 3.0,
        });
        assert!((sine.at(0.5) - 2.0 * 1.5f64.sin()).abs() < 1e-15);
        assert_eq!(Disturbance::none().at(3.0), 0.0);
    }

    #[test]
    fn white_noise_is_held_and_seeded() {
        let noise = Shape::WhiteNoise { std: 2.0, seed: 5 };
        let mut a = Disturbance::new(noise);
        let mut b = Disturbance::new(noise);
        a.begin_step();
        b.begin_step();
        assert_eq!(a.at(0.0), a.at(0.7), "held over the step");
        assert_eq!(a.at(0.0), b.at(0.0), "same seed, same sample");
        let first = a.at(0.0);
        a.begin_step();
        assert_ne!(first, a.at(0.0));
    }
}
