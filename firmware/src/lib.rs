//! The firmware's control loop, target-independent: the paper's controller — and the robust
//! preset of docs/studies.md ("A controller that holds") — in f32 at a fixed rate, on the
//! paper's plant simulated on the same core (RK4 with the torque held over the period), as a
//! firmware engineer would close it on a bench. The same code runs on the
//! Cortex-M4F under QEMU and on the host; `tools/firmware/test-qemu.sh` compares the two.
//!
//! The control path — [`control_update`] — is `Sampled::tick` of rsmc-core: fixed-size arrays
//! indexed by constant loops, no allocation, no unwrap, no division that is not guarded (ĝ is
//! floored at g_min > 0; the tanh width and dt are positive constants).
#![no_std]
// Index loops over several equal-length arrays read like the equations they implement.
#![allow(clippy::needless_range_loop)]

pub mod arm;

use rsmc_core::controller::{ControlOutput, Measurement};
use rsmc_core::ode::rk4_step;
use rsmc_core::{Plant, Real, RefSample, Reference, RsmcNq, Sampled, SingleLink};

/// Control period (s): 1 kHz.
pub const DT: f64 = 1e-3;
/// Plant RK4 substeps per control period.
pub const SUBSTEPS: usize = 10;

/// The controller a firmware holds in a `static`.
pub type Controller<T> = Sampled<T, RsmcNq<T, 7>>;

/// Which controller the firmware holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Preset {
    /// The paper's RSMC-NQ-ARBFNN-O as published ([`RsmcNq::paper`]).
    Paper,
    /// The robust preset ([`RsmcNq::robust`]: switching σ on Ŵ1, σ on Ŵ2 towards ĝ(0), smooth
    /// projection of ĝ onto [1, 4], λ = μ = 8, F1 = 1e5); `builtin:robust-step`.
    Robust,
}

impl Preset {
    /// Both presets in order.
    pub const ALL: [Preset; 2] = [Preset::Paper, Preset::Robust];

    /// Name in the output.
    pub fn name(self) -> &'static str {
        match self {
            Preset::Paper => "paper",
            Preset::Robust => "robust",
        }
    }
}

/// The preset's controller at [`DT`] (initial ĝ = 0.5, as in the paper).
pub fn controller<T: Real>(preset: Preset) -> Controller<T> {
    let law = match preset {
        Preset::Paper => RsmcNq::<T, 7>::paper(T::lit(0.5)),
        Preset::Robust => RsmcNq::<T, 7>::robust(T::lit(0.5)),
    };
    Sampled::new(law, T::lit(DT))
}

/// One control update: the position measured, the reference, the torque out.
#[inline(never)]
pub fn control_update<T: Real>(
    ctl: &mut Controller<T>,
    y: T,
    r: &RefSample<T>,
) -> ControlOutput<T> {
    ctl.tick(
        &Measurement {
            y,
            q_dot: T::zero(),
        },
        r,
    )
}

/// The cases the firmware runs: the paper's step (0.1 rad), the same with m = 2 kg, the sine,
/// and the step with the Monte Carlo study's worst torque disturbance (`studies/mc-rsmc.toml`:
/// a step of −2 rad/s², about −1 N·m, at t = 2 s).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Case {
    /// q_d = 0.1 rad step, m = 1 kg.
    Step,
    /// The step with the payload m = 2 kg.
    StepM2,
    /// q_d = sin(t) (the paper's Figure 4).
    Sine,
    /// The step with a disturbance step d = [`DISTURBANCE`] rad/s² from t = [`DISTURBANCE_T0`].
    StepDisturbed,
}

/// The disturbance of [`Case::StepDisturbed`] (rad/s², added to q̈ as in docs/model.md §1).
pub const DISTURBANCE: f64 = -2.0;
/// When it starts (s).
pub const DISTURBANCE_T0: f64 = 2.0;

impl Case {
    /// All cases in order.
    pub const ALL: [Case; 4] = [Case::Step, Case::StepM2, Case::Sine, Case::StepDisturbed];

    /// Name in the output.
    pub fn name(self) -> &'static str {
        match self {
            Case::Step => "step",
            Case::StepM2 => "step-m2",
            Case::Sine => "sine",
            Case::StepDisturbed => "step-d",
        }
    }
}

/// One sample of the loop.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sample<T> {
    /// Control step.
    pub k: u32,
    /// q (rad) at the sample.
    pub q: T,
    /// u (N·m) applied until the next sample.
    pub u: T,
    /// The tracking error q_d − q (rad) at the sample.
    pub e: T,
}

/// Runs `steps` control periods of `case` with a fresh controller of `preset`, calling `each`
/// with every sample.
pub fn run<T: Real>(preset: Preset, case: Case, steps: u32, each: impl FnMut(&Sample<T>)) {
    let mut ctl = controller::<T>(preset);
    run_with(&mut ctl, case, steps, each);
}

/// Runs `steps` control periods of `case` on `ctl` (reset first: a firmware passes the
/// controller it keeps in a `static`), calling `each` with every sample.
pub fn run_with<T: Real>(
    ctl: &mut Controller<T>,
    case: Case,
    steps: u32,
    mut each: impl FnMut(&Sample<T>),
) {
    ctl.reset();
    let mut plant = SingleLink::<T>::textbook();
    if case == Case::StepM2 {
        plant.m = T::lit(2.0);
    }
    let reference = match case {
        Case::Sine => Reference::Sine {
            amplitude: T::one(),
            omega: T::one(),
            phase: T::zero(),
            offset: T::zero(),
        },
        _ => Reference::Step {
            amplitude: T::lit(0.1),
            t0: T::zero(),
        },
    };
    let mut x = [T::zero(); 2];
    let dt = T::lit(DT);
    let h = dt / T::lit(SUBSTEPS as f64);
    for k in 0..steps {
        let t = T::lit(k as f64) * dt;
        // read the position, update, write the torque (held by the plant until the next tick)
        let rs = reference.sample(t);
        let out = control_update(ctl, plant.joint(&x)[0], &rs);
        each(&Sample {
            k,
            q: x[0],
            u: out.u,
            e: rs.r - x[0],
        });
        // the disturbance, like the torque, is held over the period
        let d = if case == Case::StepDisturbed && t >= T::lit(DISTURBANCE_T0) {
            T::lit(DISTURBANCE)
        } else {
            T::zero()
        };
        for _ in 0..SUBSTEPS {
            x = rk4_step(|_t, s: &[T; 2]| plant.derivative(s, out.u, d), t, &x, h);
        }
    }
}

/// FNV-1a over the bits of a stream of f32 values: one number that two runs share only if
/// every value is bit-identical.
#[derive(Clone, Copy, Debug)]
pub struct Fnv(pub u32);

impl Default for Fnv {
    fn default() -> Self {
        Fnv(0x811c_9dc5)
    }
}

impl Fnv {
    /// Folds in the bits of `x`.
    pub fn push(&mut self, x: f32) {
        for b in x.to_bits().to_le_bytes() {
            self.0 ^= b as u32;
            self.0 = self.0.wrapping_mul(0x0100_0193);
        }
    }
}

/// The synthetic workload of `bench/instructions` (`f32-euler`): `n` controller updates of
/// `preset` on a crude first-order response; the instruction count per update is measured on
/// it.
pub fn tick_workload(preset: Preset, n: u32) -> f32 {
    let mut ctl = controller::<f32>(preset);
    let r = RefSample {
        r: 0.1,
        ..Default::default()
    };
    let (mut acc, mut y) = (0.0f32, 0.0f32);
    for _ in 0..n {
        let out = control_update(&mut ctl, core::hint::black_box(y), &r);
        y += 1e-4 * (0.1 - y);
        acc += out.u;
    }
    acc
}
