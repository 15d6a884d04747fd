//! The arm dynamics against a closed form (the planar two-link arm of Spong, Hutchinson &
//! Vidyasagar, *Robot Modeling and Control*, 2006, §7.4) and against each other (ABA inverts
//! RNEA; CRBA's columns are RNEA's response to unit accelerations). Pinocchio's answers for the
//! shipped URDFs are checked in rsmc-sim (tests/arm_pinocchio.rs).

#![allow(clippy::needless_range_loop)] // index loops read like the matrix equations

use rsmc_core::arm::spatial::{rpy, RigidInertia, Transform};
use rsmc_core::arm::{Arm, Friction, Joint, JointKind, JointVector, MAX_JOINTS};

fn planar(m1: f64, m2: f64, l1: f64, lc1: f64, lc2: f64, i1: f64, i2: f64) -> Arm<f64> {
    let mut arm = Arm::new([0.0, -9.81, 0.0]);
    let body = |m: f64, lc: f64, i: f64| RigidInertia {
        m,
        c: [lc, 0.0, 0.0],
        ic: [[i * 0.3, 0.0, 0.0], [0.0, i * 0.7, 0.0], [0.0, 0.0, i]],
    };
    let joint = |x: f64| Joint {
        kind: JointKind::Revolute,
        axis: [0.0, 0.0, 1.0],
        origin: Transform::from_pose(&rpy(0.0, 0.0, 0.0), &[x, 0.0, 0.0]),
    };
    arm.push(joint(0.0), body(m1, lc1, i1), Friction::none())
        .unwrap();
    arm.push(joint(l1), body(m2, lc2, i2), Friction::none())
        .unwrap();
    arm
}

fn v(x: &[f64]) -> JointVector<f64> {
    let mut a = [0.0; MAX_JOINTS];
    a[..x.len()].copy_from_slice(x);
    a
}

/// A small deterministic generator (SplitMix64) for the random states.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
    fn v3(&mut self) -> [f64; 3] {
        [self.next(), self.next(), self.next()]
    }
}

#[test]
fn the_planar_two_link_arm_matches_its_closed_form() {
    let (m1, m2, l1, lc1, lc2, i1, i2, g) = (1.3, 0.9, 0.7, 0.35, 0.28, 0.05, 0.03, 9.81);
    let arm = planar(m1, m2, l1, lc1, lc2, i1, i2);
    let mut rng = Rng(7);
    for _ in 0..200 {
        let (q1, q2) = (3.0 * rng.next(), 3.0 * rng.next());
        let (d1, d2) = (2.0 * rng.next(), 2.0 * rng.next());
        let (a1, a2) = (5.0 * rng.next(), 5.0 * rng.next());
        let c2 = q2.cos();
        let m11 = m1 * lc1 * lc1 + m2 * (l1 * l1 + lc2 * lc2 + 2.0 * l1 * lc2 * c2) + i1 + i2;
        let m12 = m2 * (lc2 * lc2 + l1 * lc2 * c2) + i2;
        let m22 = m2 * lc2 * lc2 + i2;
        let h = -m2 * l1 * lc2 * q2.sin();
        let g1 = (m1 * lc1 + m2 * l1) * g * q1.cos() + m2 * lc2 * g * (q1 + q2).cos();
        let g2 = m2 * lc2 * g * (q1 + q2).cos();
        let tau1 = m11 * a1 + m12 * a2 + h * d2 * (2.0 * d1 + d2) + g1;
        let tau2 = m12 * a1 + m22 * a2 - h * d1 * d1 + g2;
        let (q, qd, qdd) = (v(&[q1, q2]), v(&[d1, d2]), v(&[a1, a2]));
        let tau = arm.rnea(&q, &qd, &qdd);
        // a few operations on values of order 10: rounding ~1e-15 relative
        assert!(
            (tau[0] - tau1).abs() < 1e-12 * (1.0 + tau1.abs()),
            "{tau:?} {tau1}"
        );
        assert!(
            (tau[1] - tau2).abs() < 1e-12 * (1.0 + tau2.abs()),
            "{tau:?} {tau2}"
        );
        let m = arm.crba(&q);
        for (got, want) in [
            (m[0][0], m11),
            (m[0][1], m12),
            (m[1][0], m12),
            (m[1][1], m22),
        ] {
            assert!((got - want).abs() < 1e-13, "{got} {want}");
        }
        let gq = arm.gravity_torques(&q);
        assert!((gq[0] - g1).abs() < 1e-12 && (gq[1] - g2).abs() < 1e-12);
        assert_eq!(tau[2..], [0.0; MAX_JOINTS - 2]);
    }
}

/// Seven joints, revolute and prismatic, on skewed origins and axes, with full inertias.
fn crooked_arm(rng: &mut Rng) -> Arm<f64> {
    let mut arm = Arm::new([0.3, -0.2, -9.81]);
    for i in 0..7 {
        let kind = if i == 2 || i == 5 {
            JointKind::Prismatic
        } else {
            JointKind::Revolute
        };
        let r = rpy(3.0 * rng.next(), 1.5 * rng.next(), 3.0 * rng.next());
        let joint = Joint {
            kind,
            axis: rng.v3(),
            origin: Transform::from_pose(&r, &[0.3 * rng.next(), 0.2 * rng.next(), 0.4]),
        };
        // a positive definite inertia about the centre of mass: A Aᵀ + 0.01 I
        let a = [rng.v3(), rng.v3(), rng.v3()];
        let mut ic = [[0.0; 3]; 3];
        for (r, row) in ic.iter_mut().enumerate() {
            for (c, x) in row.iter_mut().enumerate() {
                *x = 0.05 * (a[r][0] * a[c][0] + a[r][1] * a[c][1] + a[r][2] * a[c][2])
                    + if r == c { 0.01 } else { 0.0 };
            }
        }
        let body = RigidInertia {
            m: 1.0 + rng.next().abs() * 3.0,
            c: [0.1 * rng.next(), 0.1 * rng.next(), 0.2 * rng.next()],
            ic,
        };
        arm.push(joint, body, Friction::none()).unwrap();
    }
    arm.set_payload(RigidInertia {
        m: 1.5,
        c: [0.0, 0.0, 0.1],
        ic: [[0.01, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 0.005]],
    });
    arm
}

#[test]
fn aba_inverts_rnea_and_crba_is_rnea_per_unit_acceleration() {
    let mut rng = Rng(2026);
    let arm = crooked_arm(&mut rng);
    let n = arm.n();
    assert_eq!(n, 7);
    for _ in 0..100 {
        let mut q = [0.0; MAX_JOINTS];
        let mut qd = [0.0; MAX_JOINTS];
        let mut qdd = [0.0; MAX_JOINTS];
        for i in 0..n {
            q[i] = 3.0 * rng.next();
            qd[i] = 2.0 * rng.next();
            qdd[i] = 4.0 * rng.next();
        }
        let tau = arm.rnea(&q, &qd, &qdd);
        let back = arm.aba(&q, &qd, &tau);
        for i in 0..n {
            // M's condition number here is below 1e4: the round trip keeps ~1e-11
            assert!(
                (back[i] - qdd[i]).abs() < 1e-9,
                "joint {i}: {} vs {}",
                back[i],
                qdd[i]
            );
        }
        let m = arm.crba(&q);
        let nle = arm.nonlinear_effects(&q, &qd);
        for j in 0..n {
            let mut e = [0.0; MAX_JOINTS];
            e[j] = 1.0;
            let col = arm.rnea(&q, &[0.0; MAX_JOINTS], &e);
            let g = arm.gravity_torques(&q);
            for i in 0..n {
                assert!((col[i] - g[i] - m[i][j]).abs() < 1e-11, "M[{i}][{j}]");
                assert_eq!(m[i][j], m[j][i]);
            }
        }
        // τ = M q̈ + (C q̇ + G)
        for i in 0..n {
            let mq: f64 = (0..n).map(|j| m[i][j] * qdd[j]).sum();
            assert!((mq + nle[i] - tau[i]).abs() < 1e-10 * (1.0 + tau[i].abs()));
        }
        // positive definite: the kinetic energy ½ q̇ᵀ M q̇ > 0
        let ke: f64 = (0..n)
            .map(|i| (0..n).map(|j| qd[i] * m[i][j] * qd[j]).sum::<f64>())
            .sum();
        assert!(ke > 0.0);
    }
}

#[test]
fn the_payload_adds_to_the_last_body_only_and_can_change() {
    let mut rng = Rng(5);
    let mut arm = crooked_arm(&mut rng);
    let q = v(&[0.1, 0.2, 0.05, -0.4, 0.5, 0.02, 0.7]);
    let with = arm.gravity_torques(&q);
    arm.set_payload(RigidInertia::zero());
    let without = arm.gravity_torques(&q);
    assert!(with.iter().zip(&without).any(|(a, b)| (a - b).abs() > 1e-3));
    // the same payload folded into the last body by hand (parallel axes) gives the same arm
    let payload = RigidInertia {
        m: 1.5,
        c: [0.0, 0.0, 0.1],
        ic: [[0.01, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 0.005]],
    };
    let mut folded = Arm::new(arm.gravity);
    for i in 0..arm.n() {
        let mut body = *arm.body(i).unwrap();
        if i + 1 == arm.n() {
            let m = body.m + payload.m;
            let c: Vec<f64> = (0..3)
                .map(|k| (body.m * body.c[k] + payload.m * payload.c[k]) / m)
                .collect();
            let mut ic = [[0.0; 3]; 3];
            for b in [&body, &payload] {
                let d: Vec<f64> = (0..3).map(|k| b.c[k] - c[k]).collect();
                let d2: f64 = d.iter().map(|x| x * x).sum();
                for r in 0..3 {
                    for s in 0..3 {
                        let delta = if r == s { d2 } else { 0.0 };
                        ic[r][s] += b.ic[r][s] + b.m * (delta - d[r] * d[s]);
                    }
                }
            }
            body = RigidInertia {
                m,
                c: [c[0], c[1], c[2]],
                ic,
            };
        }
        folded
            .push(*arm.joint(i).unwrap(), body, Friction::none())
            .unwrap();
    }
    let by_hand = folded.gravity_torques(&q);
    for i in 0..arm.n() {
        assert!((by_hand[i] - with[i]).abs() < 1e-12, "joint {i}");
    }
    let (qd, qdd) = (v(&[0.3; 7]), v(&[-0.2; 7]));
    arm.set_payload(payload);
    let (a, b) = (arm.rnea(&q, &qd, &qdd), folded.rnea(&q, &qd, &qdd));
    for i in 0..arm.n() {
        assert!((a[i] - b[i]).abs() < 1e-12, "joint {i}");
    }
}

#[test]
fn bad_joints_are_refused() {
    let mut arm = Arm::<f64>::new([0.0, 0.0, -9.81]);
    let j = Joint {
        kind: JointKind::Revolute,
        axis: [0.0, 0.0, 0.0],
        origin: Transform::identity(),
    };
    assert_eq!(
        arm.push(j, RigidInertia::zero(), Friction::none()),
        Err(rsmc_core::arm::ArmError::BadAxis)
    );
    let j = Joint {
        axis: [0.0, 0.0, 2.0],
        ..j
    };
    for _ in 0..MAX_JOINTS {
        arm.push(j, RigidInertia::zero(), Friction::none()).unwrap();
    }
    assert_eq!(arm.joint(0).unwrap().axis, [0.0, 0.0, 1.0]);
    assert_eq!(
        arm.push(j, RigidInertia::zero(), Friction::none()),
        Err(rsmc_core::arm::ArmError::TooManyJoints)
    );
}

#[test]
fn the_blockwise_inertia_transform_is_the_full_congruence() {
    use rsmc_core::arm::spatial::{inertia_to_parent, m6_congruence};
    let mut rng = Rng(11);
    for _ in 0..50 {
        let x = Transform::from_pose(
            &rpy(3.0 * rng.next(), 1.5 * rng.next(), 3.0 * rng.next()),
            &rng.v3(),
        );
        // a symmetric 6×6 (an articulated inertia is symmetric, not rigid-body shaped)
        let mut a = [[0.0; 6]; 6];
        for r in 0..6 {
            for c in r..6 {
                a[r][c] = rng.next();
                a[c][r] = a[r][c];
            }
        }
        let (fast, full) = (inertia_to_parent(&x, &a), m6_congruence(&x.matrix(), &a));
        for r in 0..6 {
            for c in 0..6 {
                assert!((fast[r][c] - full[r][c]).abs() < 1e-13, "[{r}][{c}]");
            }
        }
    }
}
