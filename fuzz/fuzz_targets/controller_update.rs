//! Arbitrary floats into every controller's update: for finite inputs the torque is finite
//! (and inside u_max when one is set), in f64 and f32, ĝ → 0 included.
#![no_main]

use libfuzzer_sys::fuzz_target;
use rsmc_core::controller::{Controller, Discretization, Measurement};
use rsmc_core::observer::ObserverState;
use rsmc_core::{ClassicSmc, Pid, RefSample, RsmcNq};

fn floats(data: &[u8]) -> Vec<f64> {
    data.chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .collect()
}

fn check_f64(v: &[f64]) {
    let m = Measurement { y: v[0], q_dot: v[1] };
    let r = RefSample { r: v[2], r_dot: v[3], r_ddot: v[4] };
    let u_max = if v[5] > 0.0 { Some(v[5]) } else { None };
    let mut c = RsmcNq::<f64, 7>::paper(0.5);
    c.u_max = u_max;
    let mut x = ObserverState::<f64, 7> {
        x_hat: [v[6], v[7]],
        w1: core::array::from_fn(|i| v[8 + i]),
        w2: core::array::from_fn(|i| v[15 + i]),
        h_bar: [],
    };
    let out = c.step(&mut x, &m, &r, 1e-3, Discretization::Euler);
    assert!(out.u.is_finite(), "RSMC u = {} for {v:?}", out.u);
    if let Some(l) = u_max {
        assert!(out.u.abs() <= l);
    }
    let mut smc = ClassicSmc::<f64>::baseline();
    smc.u_max = u_max;
    assert!(smc.output(&(), &m, &r).u.is_finite());
    let mut pid = Pid::<f64>::baseline();
    pid.u_max = u_max;
    assert!(pid.output(&[v[8], v[9]], &m, &r).u.is_finite());
}

fn check_f32(v: &[f64]) {
    let f: Vec<f32> = v.iter().map(|&x| x as f32).collect();
    if f.iter().any(|x| !x.is_finite()) {
        return;
    }
    let m = Measurement { y: f[0], q_dot: f[1] };
    let r = RefSample { r: f[2], r_dot: f[3], r_ddot: f[4] };
    let c = RsmcNq::<f32, 7>::paper(0.5);
    let mut x = ObserverState::<f32, 7> {
        x_hat: [f[6], f[7]],
        w1: core::array::from_fn(|i| f[8 + i]),
        w2: core::array::from_fn(|i| f[15 + i]),
        h_bar: [],
    };
    let out = c.step(&mut x, &m, &r, 1e-3, Discretization::Euler);
    assert!(out.u.is_finite(), "RSMC f32 u = {} for {f:?}", out.u);
}

fuzz_target!(|data: &[u8]| {
    let mut v = floats(data);
    if v.len() < 22 || v.iter().any(|x| !x.is_finite()) {
        return;
    }
    v.truncate(22);
    check_f64(&v);
    check_f32(&v);
});
