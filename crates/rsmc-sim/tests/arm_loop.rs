//! The arm closed loop of sim/arm.rs: computed torque with the exact model is the textbook
//! upper bound (the error equation ë + 2ζω ė + ω² e = 0 holds up to the zero-order hold), a
//! payload the model does not know costs it exactly the steady error K_p e = M̂⁻¹ Δτ predicts,
//! the per-joint laws run, and bad loops are refused.

use rsmc_core::arm::spatial::RigidInertia;
use rsmc_core::arm::MAX_JOINTS;
use rsmc_sim::scenario::urdf::load_urdf;
use rsmc_sim::sim::arm::{ArmLaw, ArmLoop, JointReference, RsmcPreset};
use rsmc_sim::sim::cancel::Cancel;

fn planar() -> rsmc_sim::scenario::urdf::UrdfArm {
    load_urdf(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/planar-2link.urdf"),
    )
    .unwrap()
}

fn base(law: ArmLaw, arm: &rsmc_sim::scenario::urdf::UrdfArm) -> ArmLoop {
    ArmLoop {
        plant: arm.arm,
        q0: vec![0.2, -0.5],
        references: vec![
            JointReference::quintic(0.2, 1.0, 0.5, 2.0),
            JointReference::quintic(-0.5, -1.1, 0.5, 2.0),
        ],
        law,
        dt: 1e-3,
        substeps: 10,
        duration: 4.0,
        effort: vec![200.0; 2],
        payload_change: None,
        disturbance: None,
    }
}

#[test]
fn computed_torque_with_the_exact_model_tracks_to_the_hold_error() {
    let arm = planar();
    let ct = ArmLaw::ComputedTorque {
        model: Box::new(arm.arm),
        omega: 20.0,
        zeta: 1.0,
    };
    let r = base(ct, &arm).run(1.0, &Cancel::never()).unwrap();
    // ZOH over 1 ms of a move whose jerk is ~1 rad/s³: errors of order dt² · jerk / ω... well
    // under 1e-4 rad during the move, 1e-6 after it
    for m in &r.metrics {
        assert!(m.max_e < 1e-4, "{m:?}");
        assert!(m.max_e_tail < 1e-6, "{m:?}");
    }
}

#[test]
fn an_unknown_payload_costs_computed_torque_the_predicted_steady_error() {
    let arm = planar();
    let ct = ArmLaw::ComputedTorque {
        model: Box::new(arm.arm),
        omega: 20.0,
        zeta: 1.0,
    };
    let mut lp = base(ct, &arm);
    let payload = RigidInertia {
        m: 2.0,
        c: [0.0; 3],
        ic: [[0.0; 3]; 3],
    };
    lp.payload_change = Some((1.0, payload));
    lp.duration = 6.0;
    let r = lp.run(1.0, &Cancel::never()).unwrap();
    // at rest at q: τ = M̂(q) ω² e + Ĝ(q) must equal the true G(q), so M̂(q) ω² e = ΔG(q),
    // the payload's weight the model misses — evaluated where the arm came to rest
    let q1 = [1.0, -1.1];
    let last = r.q.last().unwrap();
    let mut q = [0.0; MAX_JOINTS];
    q[..2].copy_from_slice(last);
    let g0 = arm.arm.gravity_torques(&q);
    let mut with = arm.arm;
    with.set_payload(payload);
    let g1 = with.gravity_torques(&q);
    let m = arm.arm.crba(&q);
    // solve M e ω² = Δτ for e (2 × 2)
    let (a, b, c, d) = (m[0][0], m[0][1], m[1][0], m[1][1]);
    let det = a * d - b * c;
    let dt = [(g1[0] - g0[0]) / 400.0, (g1[1] - g0[1]) / 400.0];
    let e = [(d * dt[0] - b * dt[1]) / det, (a * dt[1] - c * dt[0]) / det];
    let last = r.q.last().unwrap();
    for i in 0..2 {
        let err = q1[i] - last[i];
        // e is a steady state of a loop whose error dynamics change with q: to 1 %
        assert!(
            (err - e[i]).abs() < 0.01 * e[i].abs() + 1e-6,
            "joint {i}: {err} vs {}",
            e[i]
        );
    }
}

#[test]
fn every_per_joint_law_holds_the_planar_arm() {
    let arm = planar();
    for (name, law) in [
        (
            "rsmc paper",
            ArmLaw::rsmc(&arm.arm, &[0.2, -0.5], RsmcPreset::Paper, 1e-3),
        ),
        (
            "rsmc robust",
            ArmLaw::rsmc(&arm.arm, &[0.2, -0.5], RsmcPreset::Robust, 1e-3),
        ),
        ("smc", ArmLaw::smc(&arm.arm, &[0.2, -0.5], 1e-3)),
        ("pid", ArmLaw::pid(&arm.arm, &[0.2, -0.5], 1e-3)),
    ] {
        let r = base(law, &arm).run(1.0, &Cancel::never()).unwrap();
        assert!(!r.diverged, "{name}");
        for m in &r.metrics {
            // the measured values are 2e-4 … 5e-3 rad (docs/arms.md §4): a bound with margin
            assert!(m.max_e_tail < 1e-2, "{name}: {m:?}");
        }
    }
}

#[test]
fn a_loop_that_does_not_fit_its_arm_is_refused_and_cancel_stops_it_keeping_its_samples() {
    let arm = planar();
    let mut lp = base(ArmLaw::pid(&arm.arm, &[0.2, -0.5], 1e-3), &arm);
    lp.q0 = vec![0.0; 3];
    let e = lp.run(1.0, &Cancel::never()).unwrap_err().to_string();
    assert!(e.contains("q0 has 3 entries for 2 joints"), "{e}");
    let lp = base(ArmLaw::pid(&arm.arm, &[0.2, -0.5], 1e-3), &arm);
    let c = Cancel::new();
    c.cancel();
    let r = lp.run(1.0, &c).unwrap();
    assert!(
        r.interrupted && r.t.is_empty(),
        "stopped at its first check"
    );
}
