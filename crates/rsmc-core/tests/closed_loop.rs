//! The paper's step case closed around the core alone (plant + RSMC-NQ through
//! `closed_loop_rk4_step`: RK4 with the zero-order hold of u and sign(ỹ) over each step, as
//! docs/model.md §4 prescribes), in f64 and f32. Catches a flipped sign of `v` in eq. (38): that leaves a steady-state error of several
//! mrad instead of ≈ 0.

use rsmc_core::controller::Controller;
use rsmc_core::{
    closed_loop_rk4_step, IdealInputs, Measurement, Real, Reference, RsmcNq, SingleLink,
};

/// Runs `duration` seconds at step `dt`; returns |e(t_end)| and max q.
fn run<T: Real>(duration: f64, dt: f64) -> (f64, f64) {
    let plant = SingleLink::<T>::textbook();
    let ctl = RsmcNq::<T, 7>::paper(T::lit(0.5));
    let reference = Reference::Step {
        amplitude: T::lit(0.1),
        t0: T::zero(),
    };
    let mut x = ([T::zero(); 2], ctl.initial_state());
    let h = T::lit(dt);
    let steps = (duration / dt).round() as usize;
    let mut q_max = f64::MIN;
    let inputs = (IdealInputs { reference }, &plant);
    for k in 0..steps {
        let m0 = Measurement {
            y: x.0[0],
            q_dot: x.0[1],
        };
        let t = T::lit(k as f64 * dt);
        let r0 = inputs.0.reference.sample(t);
        closed_loop_rk4_step(&plant, &ctl, &inputs, &mut x, &m0, r0, t, h);
        q_max = q_max.max(x.0[0].to_f64_lossless());
    }
    ((x.0[0].to_f64_lossless() - 0.1).abs(), q_max)
}

#[test]
fn step_case_settles_without_offset_f64() {
    let (e_end, q_max) = run::<f64>(3.0, 1e-4);
    // e decays like e^{−5t} (μ = 5): 0.1·e^{−15} ≈ 3e-8 at 3 s; the observer's sign switching
    // leaves a band well below 1e-5. A flipped v leaves ~5e-3.
    assert!(e_end < 1e-5, "steady-state error {e_end:e}");
    assert!(q_max < 0.1 * 1.005, "overshoot: max q = {q_max}");
}

#[test]
fn step_case_settles_without_offset_f32() {
    let (e_end, _) = run::<f32>(3.0, 1e-4);
    // f32 resolution near 0.1 is 7e-9 rad; the observer runs at gains 400/800, so the
    // rounding in x̂ settles at ~1e-6. 1e-4 is the paper-level requirement.
    assert!(e_end < 1e-4, "steady-state error {e_end:e}");
}
