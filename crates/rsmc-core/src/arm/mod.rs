//! Serial manipulators: n rigid links joined by revolute or prismatic joints on a fixed base,
//!
//! ```text
//! M(q) q̈ + C(q, q̇) q̇ + G(q) + F(q̇) = τ + d        (docs/arms.md §1)
//! ```
//!
//! with Featherstone's algorithms (*Rigid Body Dynamics Algorithms*, 2008): inverse dynamics by
//! the recursive Newton–Euler algorithm ([`rnea`], Table 5.1), the joint-space inertia matrix by
//! the composite-rigid-body algorithm ([`crba`], Table 6.2), forward dynamics by the
//! articulated-body algorithm ([`aba`], Table 7.1), in the spatial algebra of [`spatial`]; the
//! plant is stepped by RK4 ([`step`], [`Arm::rk4_step`]).
//!
//! The joint count is a run-time `n ≤` [`MAX_JOINTS`] inside fixed-capacity arrays: no
//! allocation, `Copy`, the same code on a PC and on a controller board. Vectors over the joints
//! are [`JointVector`]s; entries past `n` are ignored on input and zero on output.
//!
//! Frames follow URDF: body i's frame is joint i's frame, placed by the joint's origin in body
//! i − 1's frame (the base's for i = 0) and then rotated about (revolute) or moved along
//! (prismatic) the joint's axis by q_i. Gravity is a vector in the base frame (URDF's world:
//! (0, 0, −9.81) m/s²).

pub mod aba;
pub mod crba;
pub mod models;
pub mod rnea;
pub mod spatial;
pub mod step;

use crate::Real;
use spatial::{axis_angle, dot, scale, Motion, RigidInertia, Transform, V3};

/// The largest number of moving joints an [`Arm`] holds.
pub const MAX_JOINTS: usize = 8;

/// A value per joint (q, q̇, q̈, τ, …); entries past the arm's `n` are unused.
pub type JointVector<T> = [T; MAX_JOINTS];

/// The joint-space inertia matrix M(q) (the leading n × n block is used).
pub type JointMatrix<T> = [[T; MAX_JOINTS]; MAX_JOINTS];

/// How a joint moves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the axis by q (rad).
    Revolute,
    /// Translation along the axis by q (m).
    Prismatic,
}

/// A joint: its kind, its unit axis in its own frame, and its origin in the parent body.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Joint<T> {
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// The unit axis, in the joint's frame.
    pub axis: V3<T>,
    /// The parent body's frame to the joint's frame at q = 0.
    pub origin: Transform<T>,
}

/// Joint friction F(q̇) = b q̇ + F_c tanh(q̇ / ε): viscous and (smoothed) Coulomb.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Friction<T> {
    /// b (N·m·s/rad or N·s/m): URDF's `dynamics damping`.
    pub viscous: T,
    /// F_c (N·m or N): URDF's `dynamics friction`.
    pub coulomb: T,
}

impl<T: Real> Friction<T> {
    /// No friction.
    pub fn none() -> Self {
        Friction {
            viscous: T::zero(),
            coulomb: T::zero(),
        }
    }
    /// F(q̇) with the Coulomb term smoothed over |q̇| ≲ `eps` (tanh; ε > 0).
    #[inline]
    pub fn torque(&self, qd: T, eps: T) -> T {
        self.viscous * qd + self.coulomb * (qd / eps).tanh()
    }
}

/// Why a joint could not be added.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ArmError {
    /// More than [`MAX_JOINTS`] moving joints.
    TooManyJoints,
    /// The axis is zero or not finite.
    BadAxis,
    /// A mass that is negative or not finite.
    BadMass,
}

/// A serial arm on a fixed base.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Arm<T> {
    n: usize,
    joints: [Joint<T>; MAX_JOINTS],
    bodies: [RigidInertia<T>; MAX_JOINTS],
    friction: [Friction<T>; MAX_JOINTS],
    payload: RigidInertia<T>,
    /// Gravity in the base frame (m/s²).
    pub gravity: V3<T>,
}

impl<T: Real> Arm<T> {
    /// An arm with no joints yet, under `gravity` (base frame).
    pub fn new(gravity: V3<T>) -> Self {
        let j = Joint {
            kind: JointKind::Revolute,
            axis: [T::zero(), T::zero(), T::one()],
            origin: Transform::identity(),
        };
        Arm {
            n: 0,
            joints: [j; MAX_JOINTS],
            bodies: [RigidInertia::zero(); MAX_JOINTS],
            friction: [Friction::none(); MAX_JOINTS],
            payload: RigidInertia::zero(),
            gravity,
        }
    }

    /// Appends a joint and the body it moves (its inertia in the joint's frame). The axis is
    /// normalised.
    pub fn push(
        &mut self,
        mut joint: Joint<T>,
        body: RigidInertia<T>,
        friction: Friction<T>,
    ) -> Result<(), ArmError> {
        if self.n >= MAX_JOINTS {
            return Err(ArmError::TooManyJoints);
        }
        let norm = dot(&joint.axis, &joint.axis).sqrt();
        if !(norm.is_finite() && norm > T::zero()) {
            return Err(ArmError::BadAxis);
        }
        if !(body.m.is_finite() && body.m >= T::zero()) {
            return Err(ArmError::BadMass);
        }
        joint.axis = scale(T::one() / norm, &joint.axis);
        let n = self.n.min(MAX_JOINTS - 1);
        self.joints[n] = joint;
        self.bodies[n] = body;
        self.friction[n] = friction;
        self.n += 1;
        Ok(())
    }

    /// The number of moving joints.
    #[inline]
    pub fn n(&self) -> usize {
        self.n.min(MAX_JOINTS)
    }

    /// Joint i.
    pub fn joint(&self, i: usize) -> Option<&Joint<T>> {
        self.joints[..self.n()].get(i)
    }

    /// Joint i's friction.
    pub fn friction(&self, i: usize) -> Option<&Friction<T>> {
        self.friction[..self.n()].get(i)
    }

    /// Sets joint i's friction (ignored for i ≥ n).
    pub fn set_friction(&mut self, i: usize, friction: Friction<T>) {
        if i < self.n() {
            self.friction[i] = friction;
        }
    }

    /// Body i's own inertia (without the payload).
    pub fn body(&self, i: usize) -> Option<&RigidInertia<T>> {
        self.bodies[..self.n()].get(i)
    }

    /// The payload at the tool, in the last body's frame.
    pub fn payload(&self) -> &RigidInertia<T> {
        &self.payload
    }

    /// Sets the payload (mass, centre of mass and inertia in the last body's frame); a
    /// scenario may change it mid-run.
    pub fn set_payload(&mut self, payload: RigidInertia<T>) {
        self.payload = payload;
    }

    /// Body i's inertia as the dynamics see it: the last body carries the payload.
    #[inline]
    pub fn inertia(&self, i: usize) -> RigidInertia<T> {
        let i = i.min(MAX_JOINTS - 1);
        if i + 1 == self.n() && self.payload.m > T::zero() {
            self.bodies[i].plus(&self.payload)
        } else {
            self.bodies[i]
        }
    }

    /// The transform from body i − 1 (the base for i = 0) to body i at q_i.
    #[inline]
    pub fn transform(&self, i: usize, q: T) -> Transform<T> {
        let j = &self.joints[i.min(MAX_JOINTS - 1)];
        let joint = match j.kind {
            JointKind::Revolute => Transform {
                e: spatial::transpose(&axis_angle(&j.axis, q)),
                r: [T::zero(); 3],
            },
            JointKind::Prismatic => Transform {
                e: spatial::identity(),
                r: scale(q, &j.axis),
            },
        };
        joint.after(&j.origin)
    }

    /// Joint i's motion subspace S_i: (axis, 0) for a revolute, (0, axis) for a prismatic.
    #[inline]
    pub fn subspace(&self, i: usize) -> Motion<T> {
        let j = &self.joints[i.min(MAX_JOINTS - 1)];
        let z = [T::zero(); 3];
        match j.kind {
            JointKind::Revolute => Motion { w: j.axis, v: z },
            JointKind::Prismatic => Motion { w: z, v: j.axis },
        }
    }

    /// The base's spatial acceleration that stands for gravity: (0, −g) (Featherstone §5.3).
    #[inline]
    pub(crate) fn base_acceleration(&self) -> Motion<T> {
        Motion {
            w: [T::zero(); 3],
            v: scale(-T::one(), &self.gravity),
        }
    }

    /// The friction torques F(q̇) of every joint.
    pub fn friction_torques(&self, qd: &JointVector<T>, eps: T) -> JointVector<T> {
        // Over all MAX_JOINTS entries (no bounds check): past n the friction is none and
        // q̇ is zero, so the torque there is zero.
        let mut f = [T::zero(); MAX_JOINTS];
        for i in 0..MAX_JOINTS {
            f[i] = self.friction[i].torque(qd[i], eps);
        }
        f
    }
}
