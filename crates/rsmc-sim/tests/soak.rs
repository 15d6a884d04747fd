//! Soak: the firmware loop (1 kHz, forward Euler) on the plant (RK4, 10 substeps), sine
//! reference, white sensor noise, for a long time. The paper's UUB result says the weights and
//! the errors stay bounded; the projection keeps ĝ at or above its floor. The CI version runs
//! 120 s of simulated time; the full hour is `#[ignore]`d:
//! `cargo test --release -p rsmc-sim --test soak -- --ignored`.

use rsmc_core::controller::{Controller, Discretization};
use rsmc_core::ode::rk4_step;
use rsmc_core::{Plant, Reference, RsmcNq, Sampled, SingleLink};
use rsmc_sim::sim::sensor::Sensor;
use rsmc_sim::sim::sensor::SensorParams;

struct Window {
    max_w: f64,
    max_e: f64,
    min_g_hat: f64,
    floor_ticks: u64,
}

/// Runs `seconds` of simulated time; one summary per 60-s window.
fn soak(seconds: usize) -> Vec<Window> {
    let plant = SingleLink::<f64>::textbook();
    let mut ctl = Sampled::new(RsmcNq::<f64, 7>::paper(0.5), 1e-3);
    ctl.method = Discretization::Euler;
    let reference = Reference::Sine {
        amplitude: 1.0,
        omega: 1.0,
        phase: 0.0,
        offset: 0.0,
    };
    let mut sensor = Sensor::new(&SensorParams {
        noise_std: 1e-4,
        seed: 11,
        ..Default::default()
    });
    let mut x = [0.0f64; 2];
    let ticks_per_window = 60_000usize;
    let windows = seconds.div_ceil(60);
    let mut out = Vec::with_capacity(windows);
    let h = 1e-4;
    let mut k = 0u64;
    for _ in 0..windows {
        let mut w = Window {
            max_w: 0.0,
            max_e: 0.0,
            min_g_hat: f64::INFINITY,
            floor_ticks: 0,
        };
        for _ in 0..ticks_per_window {
            let t = k as f64 * 1e-3;
            let r = reference.sample(t);
            let m = sensor.sample(plant.joint(&x));
            let o = ctl.tick(&m, &r);
            for i in 0..10 {
                x = rk4_step(
                    |_, s| plant.derivative(s, o.u, 0.0),
                    t + i as f64 * h,
                    &x,
                    h,
                );
            }
            let s = &ctl.state;
            let wmax =
                s.w1.iter()
                    .chain(s.w2.iter())
                    .fold(0.0f64, |a, v| a.max(v.abs()));
            w.max_w = w.max_w.max(wmax);
            w.max_e = w.max_e.max((r.r - x[0]).abs());
            w.min_g_hat = w.min_g_hat.min(o.g_hat);
            w.floor_ticks += o.g_floor_active as u64;
            assert!(o.u.is_finite() && x[0].is_finite());
            k += 1;
        }
        out.push(w);
    }
    let _ = ctl.controller.name();
    out
}

fn check(windows: &[Window]) {
    for (i, w) in windows.iter().enumerate() {
        eprintln!(
            "window {i:3}: max|Ŵ| {:.4}, max|e| {:.3e} rad, min ĝ {:.4}, ticks at the floor {}",
            w.max_w, w.max_e, w.min_g_hat, w.floor_ticks
        );
    }
    let first = &windows[0];
    let later_w = windows[1..].iter().map(|w| w.max_w).fold(0.0, f64::max);
    // bounded weights: no growth after the first minute beyond a factor of 2
    assert!(
        later_w <= 2.0 * first.max_w + 1.0,
        "weights grow: {later_w} vs {}",
        first.max_w
    );
    // bounded tracking error after the first window
    for w in &windows[1..] {
        assert!(w.max_e < 5e-3, "tracking error {:.3e} rad", w.max_e);
    }
    // ĝ itself (not only the divisor) never goes below the floor g_min = 0.05: the projection
    // restores it at every tick (to rounding)
    for w in windows {
        assert!(
            w.min_g_hat >= 0.05 * (1.0 - 1e-12),
            "ĝ = {} below the floor",
            w.min_g_hat
        );
    }
}

#[test]
fn soak_two_minutes() {
    check(&soak(120));
}

#[test]
#[ignore = "one hour of simulated time: run with --release -- --ignored"]
fn soak_one_hour() {
    check(&soak(3600));
}
