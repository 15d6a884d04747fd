//! Native timings of the arm dynamics of the shipped 6-joint arm (robots/ur5.urdf) and of a
//! 10-s closed loop on it (RSMC-NQ on every joint at 1 kHz, the plant's RK4 at h = 1e-4 s:
//! 400 000 ABA calls), median of 5 repeats. `bench/arms/aba-vs-pinocchio.py` prints these
//! beside Pinocchio's. `cargo run --release -p rsmc-sim --example arm_bench`

use rsmc_sim::scenario::urdf::load_urdf;
use rsmc_sim::sim::arm::{ArmLaw, ArmLoop, JointReference, RsmcPreset};
use rsmc_sim::sim::cancel::Cancel;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn per_call(mut f: impl FnMut(usize) -> f64) -> f64 {
    let n = 100_000;
    let mut acc = 0.0;
    let t = median(
        (0..5)
            .map(|_| {
                let s = std::time::Instant::now();
                for k in 0..n {
                    acc += f(k);
                }
                s.elapsed().as_secs_f64() / n as f64 * 1e6
            })
            .collect(),
    );
    std::hint::black_box(acc);
    t
}

fn main() {
    let u = load_urdf(std::path::Path::new("robots/ur5.urdf")).unwrap_or_else(|e| {
        eprintln!("{e} (run from the repository's root)");
        std::process::exit(2)
    });
    let (v, t) = ([0.1; 8], [1.0; 8]);
    let q = |k: usize| {
        let mut q = [0.0; 8];
        q[0] = k as f64 * 1e-5;
        q
    };
    let aba = per_call(|k| u.arm.aba(&q(k), &v, &t)[1]);
    let rnea = per_call(|k| u.arm.rnea(&q(k), &v, &t)[1]);
    let crba = per_call(|k| u.arm.crba(&q(k))[1][1]);
    let q0 = vec![0.2, -0.5, 0.2, 0.2, 0.2, 0.2];
    let lp = ArmLoop {
        plant: u.arm,
        q0: q0.clone(),
        references: q0
            .iter()
            .map(|&a| JointReference::quintic(a, a + 0.3, 0.5, 2.0))
            .collect(),
        law: ArmLaw::rsmc(&u.arm, &q0, RsmcPreset::Paper, 1e-3),
        dt: 1e-3,
        substeps: 10,
        duration: 10.0,
        effort: u.joints.iter().map(|j| j.effort).collect(),
        payload_change: None,
        disturbance: None,
    };
    let run = median(
        (0..5)
            .map(|_| {
                let s = std::time::Instant::now();
                std::hint::black_box(lp.run(1.0, &Cancel::never()).unwrap());
                s.elapsed().as_secs_f64()
            })
            .collect(),
    );
    println!("aba {aba:.2} us rnea {rnea:.2} us crba {crba:.2} us closed-loop-10s {run:.3} s");
}
