//! The shipped arms built in code, for a firmware that has no file system: the same numbers
//! as `robots/*.urdf` (both come from the published values listed in
//! `tools/arms/make-urdfs.py`, with their sources), the same construction (UR's DH chain into
//! URDF frames), checked equal to the parsed URDF by rsmc-sim's `tests/urdf.rs`.

use super::spatial::{rpy, RigidInertia, Transform};
use super::{Arm, ArmError, Friction, Joint, JointKind};
use crate::Real;

/// The URDF world's gravity (m/s²), z up.
pub const GRAVITY: [f64; 3] = [0.0, 0.0, -9.81];

fn cylinder<T: Real>(m: f64, r: f64, l: f64, axis: usize) -> [[T; 3]; 3] {
    let along = 0.5 * m * r * r;
    let across = m * (3.0 * r * r + l * l) / 12.0;
    let mut i = [[T::zero(); 3]; 3];
    for (k, row) in i.iter_mut().enumerate() {
        row[k] = T::lit(if k == axis { along } else { across });
    }
    i
}

fn lit3<T: Real>(v: [f64; 3]) -> [T; 3] {
    [T::lit(v[0]), T::lit(v[1]), T::lit(v[2])]
}

/// The UR5 (CB3) of `robots/ur5.urdf`: UR's DH parameters, masses and centres of mass, solid
/// cylinder inertias (docs/arms.md §3). No friction; effort limits are the URDF's.
pub fn ur5<T: Real>() -> Result<Arm<T>, ArmError> {
    let d = [0.089159, 0.0, 0.0, 0.10915, 0.09465, 0.0823];
    let a = [0.0, -0.42500, -0.39225, 0.0, 0.0, 0.0];
    let h = core::f64::consts::FRAC_PI_2;
    let alpha = [h, 0.0, 0.0, h, -h, 0.0];
    let mass = [3.7000, 8.3930, 2.33, 1.2190, 1.2190, 0.1897];
    let com = [
        [0.0, -0.02561, 0.00193],
        [0.2125, 0.0, 0.11336],
        [0.15, 0.0, 0.0265],
        [0.0, -0.0018, 0.01634],
        [0.0, -0.0018, 0.01634],
        [0.0, 0.0, -0.001159],
    ];
    // (radius, length, the DH-frame axis: 0 x, 1 y, 2 z)
    let cyl = [
        (0.06, 0.15, 1),
        (0.06, 0.425, 0),
        (0.06, 0.39225, 0),
        (0.045, 0.12, 1),
        (0.045, 0.12, 1),
        (0.0375, 0.0345, 2),
    ];
    let mut arm = Arm::new(lit3(GRAVITY));
    for i in 0..6 {
        let (xyz, roll) = if i == 0 {
            ([0.0; 3], 0.0)
        } else {
            ([a[i - 1], 0.0, d[i - 1]], alpha[i - 1])
        };
        // the centre of mass in body i: DH frame i = body i · Tz(d_i) Tx(a_i) Rx(α_i)
        let c = com[i];
        let (sa, ca) = libm_sin_cos(alpha[i]);
        let cb = [
            a[i] + c[0],
            ca * c[1] - sa * c[2],
            d[i] + sa * c[1] + ca * c[2],
        ];
        let (r, l, ax) = cyl[i];
        // the inertia is given in DH frame i's axes: rotate it into body i's
        let rot = rpy(T::lit(alpha[i]), T::zero(), T::zero());
        let body = RigidInertia {
            m: T::lit(mass[i]),
            c: [T::zero(); 3],
            ic: cylinder::<T>(mass[i], r, l, ax),
        }
        .in_parent(&rot, &lit3(cb));
        let joint = Joint {
            kind: JointKind::Revolute,
            axis: [T::zero(), T::zero(), T::one()],
            origin: Transform::from_pose(&rpy(T::lit(roll), T::zero(), T::zero()), &lit3(xyz)),
        };
        arm.push(joint, body, Friction::none())?;
    }
    Ok(arm)
}

/// The planar two-link arm of `robots/planar-2link.urdf` (uniform 1-kg, 1-m rods in the
/// vertical x–z plane, joints about −y; b = 0.1 N·m·s/rad, F_c = 0.2 N·m).
pub fn planar_2link<T: Real>() -> Result<Arm<T>, ArmError> {
    let (m, l, r) = (1.0, 1.0, 0.02);
    let mut arm = Arm::new(lit3(GRAVITY));
    for x in [0.0, l] {
        let joint = Joint {
            kind: JointKind::Revolute,
            axis: [T::zero(), -T::one(), T::zero()],
            origin: Transform::from_pose(
                &rpy(T::zero(), T::zero(), T::zero()),
                &lit3([x, 0.0, 0.0]),
            ),
        };
        let body = RigidInertia {
            m: T::lit(m),
            c: lit3([l / 2.0, 0.0, 0.0]),
            ic: cylinder::<T>(m, r, l, 0),
        };
        let friction = Friction {
            viscous: T::lit(0.1),
            coulomb: T::lit(0.2),
        };
        arm.push(joint, body, friction)?;
    }
    Ok(arm)
}

/// sin and cos of a constant in f64, without `std`.
fn libm_sin_cos(x: f64) -> (f64, f64) {
    use num_traits::Float;
    (Float::sin(x), Float::cos(x))
}
