//! The per-joint controller of a 6-joint arm on the firmware (docs/embedded.md, "Six
//! joints"): RSMC-NQ on every joint of the UR5 (`rsmc_core::arm::models::ur5`, the numbers of
//! `robots/ur5.urdf`), each joint's observer on its own measured angle, ticking at 1 kHz; the
//! arm simulated on the same core (ABA, RK4 with the torques held) as the bench would close it.

use rsmc_core::arm::{models, Arm, JointVector, MAX_JOINTS};
use rsmc_core::controller::Measurement;
use rsmc_core::{Real, RefSample, Reference, RsmcNq, Sampled};

use crate::{Preset, DT};

/// The arm's joints.
pub const JOINTS: usize = 6;
/// Plant RK4 substeps per control period for the arm (two keep the emulated run short; the
/// loop's bits, not its accuracy, are what the target is checked on).
pub const ARM_SUBSTEPS: usize = 2;
/// The UR5's effort limits (N·m), as in `robots/ur5.urdf`.
pub const EFFORT: [f64; JOINTS] = [150.0, 150.0, 150.0, 28.0, 28.0, 28.0];

/// One controller per joint, as a firmware keeps them.
pub type ArmController<T> = [Sampled<T, RsmcNq<T, 7>>; JOINTS];

/// The start of the move.
pub fn q0<T: Real>() -> [T; JOINTS] {
    [0.2, -0.5, 0.2, 0.2, 0.2, 0.2].map(T::lit)
}

/// The UR5, or `None` if the built-in model were ever refused (it is not: a test builds it).
pub fn ur5<T: Real>() -> Option<Arm<T>> {
    models::ur5::<T>().ok()
}

/// The preset on every joint, ĝ(0) = 1/M_ii(q0) of the model.
pub fn arm_controller<T: Real>(arm: &Arm<T>, preset: Preset) -> ArmController<T> {
    let q0 = q0::<T>();
    let mut q = [T::zero(); MAX_JOINTS];
    q[..JOINTS].copy_from_slice(&q0);
    let m = arm.crba(&q);
    core::array::from_fn(|i| {
        let law = match preset {
            Preset::Paper => RsmcNq::<T, 7>::paper_joint(m[i][i], q0[i]),
            Preset::Robust => RsmcNq::<T, 7>::robust_joint(m[i][i], q0[i]),
        };
        Sampled::new(law, T::lit(DT))
    })
}

/// One 6-joint control update: the measured angles and the references in, the torques out
/// (clamped to [`EFFORT`]).
#[inline(never)]
pub fn arm_update<T: Real>(
    ctl: &mut ArmController<T>,
    y: &[T; JOINTS],
    r: &[RefSample<T>; JOINTS],
) -> [T; JOINTS] {
    let mut u = [T::zero(); JOINTS];
    for i in 0..JOINTS {
        let out = ctl[i].tick(
            &Measurement {
                y: y[i],
                q_dot: T::zero(),
            },
            &r[i],
        );
        let lim = T::lit(EFFORT[i]);
        u[i] = out.u.max(-lim).min(lim);
    }
    u
}

/// The references: every joint a quintic move (+0.3 rad on even joints, −0.3 on odd) over
/// 0.2–1.2 s from [`q0`].
pub fn references<T: Real>(t: T) -> [RefSample<T>; JOINTS] {
    let q0 = q0::<T>();
    core::array::from_fn(|i| {
        let shape = Reference::QuinticStep {
            amplitude: T::lit(if i % 2 == 0 { 0.3 } else { -0.3 }),
            t0: T::lit(0.2),
            duration: T::one(),
        };
        let mut s = shape.sample(t);
        s.r = s.r + q0[i];
        s
    })
}

/// Runs `steps` control periods of the arm under `ctl` (reset first), calling `each` with
/// the step, q and u.
pub fn run_arm<T: Real>(
    arm: &Arm<T>,
    ctl: &mut ArmController<T>,
    steps: u32,
    mut each: impl FnMut(u32, &[T; JOINTS], &[T; JOINTS]),
) {
    for c in ctl.iter_mut() {
        c.reset();
    }
    let mut q: JointVector<T> = [T::zero(); MAX_JOINTS];
    q[..JOINTS].copy_from_slice(&q0::<T>());
    let mut v: JointVector<T> = [T::zero(); MAX_JOINTS];
    let dt = T::lit(DT);
    let h = dt / T::lit(ARM_SUBSTEPS as f64);
    for k in 0..steps {
        let t = T::lit(k as f64) * dt;
        let mut y = [T::zero(); JOINTS];
        y.copy_from_slice(&q[..JOINTS]);
        let u = arm_update(ctl, &y, &references(t));
        each(k, &y, &u);
        let mut tau: JointVector<T> = [T::zero(); MAX_JOINTS];
        tau[..JOINTS].copy_from_slice(&u);
        for _ in 0..ARM_SUBSTEPS {
            // The UR5 has no friction: ε only smooths a zero Coulomb term.
            arm.rk4_step(&mut q, &mut v, &tau, h, T::lit(1e-3));
        }
    }
}

/// The timed workload: `n` 6-joint updates on a crude first-order response of each joint.
pub fn arm_workload(preset: Preset, n: u32) -> f32 {
    let Some(arm) = ur5::<f32>() else {
        return f32::NAN;
    };
    let mut ctl = arm_controller(&arm, preset);
    let r = references::<f32>(0.5);
    let mut y = q0::<f32>();
    let mut acc = 0.0f32;
    for _ in 0..n {
        let u = arm_update(&mut ctl, &core::hint::black_box(y), &r);
        for i in 0..JOINTS {
            y[i] += 1e-4 * (r[i].r - y[i]);
            acc += u[i];
        }
    }
    acc
}
