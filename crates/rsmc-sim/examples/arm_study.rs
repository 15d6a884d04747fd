//! The arm study of docs/arms.md §4: the paper's RSMC-NQ and the robust preset on every joint
//! against per-joint SMC and PID and computed torque (exact, and with the payload unknown and
//! the link inertias mis-stated by 20 %), on a quintic point-to-point move of every joint,
//! with and without a payload picked up mid-move.
//!
//! `cargo run --release -p rsmc-sim --example arm_study [robots/ur5.urdf]`

use rsmc_core::arm::spatial::RigidInertia;
use rsmc_core::arm::Arm;
use rsmc_sim::scenario::urdf::load_urdf;
use rsmc_sim::sim::arm::{ArmLaw, ArmLoop, JointReference, RsmcPreset};
use rsmc_sim::sim::cancel::Cancel;

fn misstated(arm: &Arm<f64>, factor: f64) -> Arm<f64> {
    let mut m = Arm::new(arm.gravity);
    for i in 0..arm.n() {
        let mut b = *arm.body(i).unwrap();
        b.m *= factor;
        for r in b.ic.iter_mut() {
            for x in r.iter_mut() {
                *x *= factor;
            }
        }
        m.push(*arm.joint(i).unwrap(), b, *arm.friction(i).unwrap())
            .unwrap();
    }
    m
}

fn main() {
    let path = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "robots/ur5.urdf".into());
    let u = load_urdf(std::path::Path::new(&path)).unwrap_or_else(|e| {
        eprintln!("{e}");
        std::process::exit(2)
    });
    let n = u.arm.n();
    let q0: Vec<f64> = (0..n).map(|i| if i == 1 { -0.5 } else { 0.2 }).collect();
    let q1: Vec<f64> = q0
        .iter()
        .enumerate()
        .map(|(i, q)| q + if i % 2 == 0 { 0.8 } else { -0.6 })
        .collect();
    let dt = 1e-3;
    let refs: Vec<JointReference> = (0..n)
        .map(|i| JointReference::quintic(q0[i], q1[i], 0.5, 2.0))
        .collect();
    let payload = RigidInertia {
        m: 2.0,
        c: [0.0, 0.0, 0.05],
        ic: [[2e-3, 0.0, 0.0], [0.0, 2e-3, 0.0], [0.0, 0.0, 2e-3]],
    };
    let laws: Vec<(&str, ArmLaw)> = vec![
        (
            "RSMC-NQ, paper gains",
            ArmLaw::rsmc(&u.arm, &q0, RsmcPreset::Paper, dt),
        ),
        (
            "RSMC-NQ, robust preset",
            ArmLaw::rsmc(&u.arm, &q0, RsmcPreset::Robust, dt),
        ),
        ("SMC per joint", ArmLaw::smc(&u.arm, &q0, dt)),
        ("PID per joint", ArmLaw::pid(&u.arm, &q0, dt)),
        (
            "computed torque, exact",
            ArmLaw::ComputedTorque {
                model: Box::new(u.arm),
                omega: 20.0,
                zeta: 1.0,
            },
        ),
        (
            "computed torque, inertias +20 %",
            ArmLaw::ComputedTorque {
                model: Box::new(misstated(&u.arm, 1.2)),
                omega: 20.0,
                zeta: 1.0,
            },
        ),
    ];
    println!("{} ({} joints): quintic move 0.5-2.5 s, 4 s at 1 kHz; payload 2 kg from t = 1.5 s where marked", u.name, n);
    println!("| controller | payload | max|e| (rad) | max|e| last 1 s (rad) | sum IAE (rad s) | max|tau| (N m) | sum TV(tau) (N m/s) |");
    println!("|---|---|---|---|---|---|---|");
    for (name, law) in &laws {
        for with_payload in [false, true] {
            let lp = ArmLoop {
                plant: u.arm,
                q0: q0.clone(),
                references: refs.clone(),
                law: law.clone(),
                dt,
                substeps: 10,
                duration: 4.0,
                effort: u.joints.iter().map(|j| j.effort).collect(),
                payload_change: with_payload.then_some((1.5, payload)),
                disturbance: None,
            };
            let r = lp.run(1.0, &Cancel::never()).unwrap();
            let m = &r.metrics;
            let f = |g: fn(&rsmc_sim::sim::arm::JointMetrics) -> f64| {
                m.iter().map(g).fold(0.0, f64::max)
            };
            let s = |g: fn(&rsmc_sim::sim::arm::JointMetrics) -> f64| m.iter().map(g).sum::<f64>();
            println!(
                "| {name} | {} | {:.3e} | {:.3e} | {:.4} | {:.1} | {:.0} |{}",
                if with_payload { "2 kg" } else { "none" },
                f(|j| j.max_e),
                f(|j| j.max_e_tail),
                s(|j| j.iae),
                f(|j| j.max_u),
                s(|j| j.tv_u),
                if r.diverged { " diverged" } else { "" }
            );
        }
    }
}
