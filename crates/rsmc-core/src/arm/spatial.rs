//! Spatial vector algebra in Featherstone's conventions (*Rigid Body Dynamics Algorithms*,
//! 2008, ch. 2): 6-vectors with the angular part first — motion `(ω, v)`, force `(n, f)` —
//! Plücker transforms `X = rot(E) xlt(r)` from a frame A to a frame B (r: B's origin in A's
//! coordinates, E: rotates A's coordinates into B's), and 6×6 inertias mapping motion to force.
//! Plain arrays, no allocation, generic over [`Real`].

use crate::Real;

/// A 3-vector.
pub type V3<T> = [T; 3];
/// A 3×3 matrix, row-major.
pub type M3<T> = [[T; 3]; 3];
/// A 6×6 matrix, row-major, on `(angular, linear)` coordinates.
pub type M6<T> = [[T; 6]; 6];

/// a × b.
#[inline]
pub fn cross<T: Real>(a: &V3<T>, b: &V3<T>) -> V3<T> {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// a · b.
#[inline]
pub fn dot<T: Real>(a: &V3<T>, b: &V3<T>) -> T {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// a + b.
#[inline]
pub fn add<T: Real>(a: &V3<T>, b: &V3<T>) -> V3<T> {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// a − b.
#[inline]
pub fn sub<T: Real>(a: &V3<T>, b: &V3<T>) -> V3<T> {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// k a.
#[inline]
pub fn scale<T: Real>(k: T, a: &V3<T>) -> V3<T> {
    [k * a[0], k * a[1], k * a[2]]
}

/// A x.
#[inline]
pub fn mul_v<T: Real>(a: &M3<T>, x: &V3<T>) -> V3<T> {
    [dot(&a[0], x), dot(&a[1], x), dot(&a[2], x)]
}

/// Aᵀ x.
#[inline]
pub fn mul_tv<T: Real>(a: &M3<T>, x: &V3<T>) -> V3<T> {
    let mut y = [T::zero(); 3];
    for i in 0..3 {
        for j in 0..3 {
            y[j] = y[j] + a[i][j] * x[i];
        }
    }
    y
}

/// A B.
#[inline]
pub fn mul_m<T: Real>(a: &M3<T>, b: &M3<T>) -> M3<T> {
    let mut c = [[T::zero(); 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            for k in 0..3 {
                c[i][j] = c[i][j] + a[i][k] * b[k][j];
            }
        }
    }
    c
}

/// Aᵀ.
#[inline]
pub fn transpose<T: Real>(a: &M3<T>) -> M3<T> {
    let mut t = [[T::zero(); 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            t[i][j] = a[j][i];
        }
    }
    t
}

/// The identity.
#[inline]
pub fn identity<T: Real>() -> M3<T> {
    let (o, z) = (T::one(), T::zero());
    [[o, z, z], [z, o, z], [z, z, o]]
}

/// The rotation by `theta` about the unit `axis` (Rodrigues): maps coordinates in the rotated
/// frame to coordinates in the fixed one.
pub fn axis_angle<T: Real>(axis: &V3<T>, theta: T) -> M3<T> {
    let (s, c) = theta.sin_cos();
    let v = T::one() - c;
    let [x, y, z] = *axis;
    [
        [c + x * x * v, x * y * v - z * s, x * z * v + y * s],
        [y * x * v + z * s, c + y * y * v, y * z * v - x * s],
        [z * x * v - y * s, z * y * v + x * s, c + z * z * v],
    ]
}

/// URDF's roll–pitch–yaw: R = Rz(yaw) Ry(pitch) Rx(roll), mapping the child's coordinates to
/// the parent's.
pub fn rpy<T: Real>(roll: T, pitch: T, yaw: T) -> M3<T> {
    let (sr, cr) = roll.sin_cos();
    let (sp, cp) = pitch.sin_cos();
    let (sy, cy) = yaw.sin_cos();
    [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
}

/// A spatial motion vector (angular velocity ω, linear velocity v of the point at the origin).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Motion<T> {
    /// ω.
    pub w: V3<T>,
    /// v.
    pub v: V3<T>,
}

/// A spatial force vector (moment n about the origin, force f).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Force<T> {
    /// n.
    pub n: V3<T>,
    /// f.
    pub f: V3<T>,
}

impl<T: Real> Motion<T> {
    /// The zero motion.
    pub fn zero() -> Self {
        Motion {
            w: [T::zero(); 3],
            v: [T::zero(); 3],
        }
    }
    /// self + o.
    #[inline]
    pub fn add(&self, o: &Self) -> Self {
        Motion {
            w: add(&self.w, &o.w),
            v: add(&self.v, &o.v),
        }
    }
    /// k self.
    #[inline]
    pub fn scale(&self, k: T) -> Self {
        Motion {
            w: scale(k, &self.w),
            v: scale(k, &self.v),
        }
    }
    /// The motion cross product self ×m m (Featherstone eq. 2.31).
    #[inline]
    pub fn cross_motion(&self, m: &Motion<T>) -> Motion<T> {
        Motion {
            w: cross(&self.w, &m.w),
            v: add(&cross(&self.w, &m.v), &cross(&self.v, &m.w)),
        }
    }
    /// The force cross product self ×f f (Featherstone eq. 2.32).
    #[inline]
    pub fn cross_force(&self, f: &Force<T>) -> Force<T> {
        Force {
            n: add(&cross(&self.w, &f.n), &cross(&self.v, &f.f)),
            f: cross(&self.w, &f.f),
        }
    }
    /// The pairing m · f (power).
    #[inline]
    pub fn dot(&self, f: &Force<T>) -> T {
        dot(&self.w, &f.n) + dot(&self.v, &f.f)
    }
    /// As 6 coordinates (ω, v).
    #[inline]
    pub fn to_array(&self) -> [T; 6] {
        [
            self.w[0], self.w[1], self.w[2], self.v[0], self.v[1], self.v[2],
        ]
    }
}

impl<T: Real> Force<T> {
    /// The zero force.
    pub fn zero() -> Self {
        Force {
            n: [T::zero(); 3],
            f: [T::zero(); 3],
        }
    }
    /// self + o.
    #[inline]
    pub fn add(&self, o: &Self) -> Self {
        Force {
            n: add(&self.n, &o.n),
            f: add(&self.f, &o.f),
        }
    }
    /// k self.
    #[inline]
    pub fn scale(&self, k: T) -> Self {
        Force {
            n: scale(k, &self.n),
            f: scale(k, &self.f),
        }
    }
    /// As 6 coordinates (n, f).
    #[inline]
    pub fn to_array_f(&self) -> [T; 6] {
        [
            self.n[0], self.n[1], self.n[2], self.f[0], self.f[1], self.f[2],
        ]
    }
    /// From 6 coordinates (n, f).
    #[inline]
    pub fn from_array(a: &[T; 6]) -> Self {
        Force {
            n: [a[0], a[1], a[2]],
            f: [a[3], a[4], a[5]],
        }
    }
}

/// A Plücker transform from frame A to frame B: `X = rot(E) xlt(r)` (Featherstone eq. 2.24).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform<T> {
    /// Rotates A's coordinates into B's (the transpose of B's orientation in A).
    pub e: M3<T>,
    /// B's origin in A's coordinates.
    pub r: V3<T>,
}

impl<T: Real> Transform<T> {
    /// The identity transform.
    pub fn identity() -> Self {
        Transform {
            e: identity(),
            r: [T::zero(); 3],
        }
    }
    /// The transform to a frame B placed at `origin` in A with orientation `rot` (B's
    /// coordinates to A's, as URDF gives a joint's origin).
    pub fn from_pose(rot: &M3<T>, origin: &V3<T>) -> Self {
        Transform {
            e: transpose(rot),
            r: *origin,
        }
    }
    /// X m: a motion in A's coordinates expressed in B's.
    #[inline]
    pub fn apply_motion(&self, m: &Motion<T>) -> Motion<T> {
        Motion {
            w: mul_v(&self.e, &m.w),
            v: mul_v(&self.e, &sub(&m.v, &cross(&self.r, &m.w))),
        }
    }
    /// Xᵀ f: a force in B's coordinates expressed in A's (how a child's force reaches its
    /// parent, Featherstone eq. 2.25).
    #[inline]
    pub fn apply_transpose_force(&self, f: &Force<T>) -> Force<T> {
        let fa = mul_tv(&self.e, &f.f);
        Force {
            n: add(&mul_tv(&self.e, &f.n), &cross(&self.r, &fa)),
            f: fa,
        }
    }
    /// `self` after `first` (A → B by `first`, then B → C by `self`): A → C.
    pub fn after(&self, first: &Transform<T>) -> Transform<T> {
        Transform {
            e: mul_m(&self.e, &first.e),
            r: add(&first.r, &mul_tv(&first.e, &self.r)),
        }
    }
    /// The 6×6 motion-transform matrix [E 0; −E r× E].
    pub fn matrix(&self) -> M6<T> {
        let mut x = [[T::zero(); 6]; 6];
        // E r× : row i of E times the columns of r×
        let rx = skew(&self.r);
        let erx = mul_m(&self.e, &rx);
        for i in 0..3 {
            for j in 0..3 {
                x[i][j] = self.e[i][j];
                x[i + 3][j + 3] = self.e[i][j];
                x[i + 3][j] = -erx[i][j];
            }
        }
        x
    }
}

/// The skew matrix a× with (a×) b = a × b.
#[inline]
pub fn skew<T: Real>(a: &V3<T>) -> M3<T> {
    let z = T::zero();
    [[z, -a[2], a[1]], [a[2], z, -a[0]], [-a[1], a[0], z]]
}

/// The inertia of a rigid body in its frame: mass m, centre of mass c, rotational inertia
/// `ic` about the centre of mass (Featherstone eq. 2.63).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidInertia<T> {
    /// m (kg).
    pub m: T,
    /// c (m), in the body frame.
    pub c: V3<T>,
    /// I_c (kg·m²) about the centre of mass, body-frame axes.
    pub ic: M3<T>,
}

impl<T: Real> RigidInertia<T> {
    /// No mass.
    pub fn zero() -> Self {
        RigidInertia {
            m: T::zero(),
            c: [T::zero(); 3],
            ic: [[T::zero(); 3]; 3],
        }
    }

    /// The same body seen from a parent frame in which this body's frame sits at `origin`
    /// with orientation `rot` (this body's coordinates to the parent's).
    pub fn in_parent(&self, rot: &M3<T>, origin: &V3<T>) -> Self {
        RigidInertia {
            m: self.m,
            c: add(origin, &mul_v(rot, &self.c)),
            ic: mul_m(&mul_m(rot, &self.ic), &transpose(rot)),
        }
    }

    /// Two bodies in the same frame joined into one (parallel-axis theorem).
    pub fn plus(&self, o: &Self) -> Self {
        let m = self.m + o.m;
        if m <= T::zero() {
            return RigidInertia::zero();
        }
        let c = scale(
            T::one() / m,
            &add(&scale(self.m, &self.c), &scale(o.m, &o.c)),
        );
        let shifted = |b: &Self| {
            let d = sub(&b.c, &c);
            let d2 = dot(&d, &d);
            let mut i = b.ic;
            for r in 0..3 {
                for s in 0..3 {
                    let delta = if r == s { d2 } else { T::zero() };
                    i[r][s] = i[r][s] + b.m * (delta - d[r] * d[s]);
                }
            }
            i
        };
        let (a, b) = (shifted(self), shifted(o));
        let mut ic = [[T::zero(); 3]; 3];
        for r in 0..3 {
            for s in 0..3 {
                ic[r][s] = a[r][s] + b[r][s];
            }
        }
        RigidInertia { m, c, ic }
    }

    /// I v: the momentum of the body moving with v (f = m(v − c × ω), n = I_c ω + c × f).
    #[inline]
    pub fn apply(&self, v: &Motion<T>) -> Force<T> {
        let f = scale(self.m, &sub(&v.v, &cross(&self.c, &v.w)));
        Force {
            n: add(&mul_v(&self.ic, &v.w), &cross(&self.c, &f)),
            f,
        }
    }

    /// The 6×6 matrix [I_c + m c× c×ᵀ, m c×; m c×ᵀ, m 1].
    pub fn matrix(&self) -> M6<T> {
        let cx = skew(&self.c);
        let cxcxt = mul_m(&cx, &transpose(&cx));
        let mut a = [[T::zero(); 6]; 6];
        for i in 0..3 {
            for j in 0..3 {
                a[i][j] = self.ic[i][j] + self.m * cxcxt[i][j];
                a[i][j + 3] = self.m * cx[i][j];
                a[i + 3][j] = self.m * cx[j][i];
            }
            a[i + 3][i + 3] = self.m;
        }
        a
    }
}

/// A m (6×6 times a motion, giving a force).
#[inline]
pub fn m6_apply<T: Real>(a: &M6<T>, m: &Motion<T>) -> Force<T> {
    let x = m.to_array();
    let mut y = [T::zero(); 6];
    for i in 0..6 {
        for j in 0..6 {
            y[i] = y[i] + a[i][j] * x[j];
        }
    }
    Force::from_array(&y)
}

/// Xᵀ A X for the 6×6 motion transform X (an inertia carried from a child to its parent).
pub fn m6_congruence<T: Real>(x: &M6<T>, a: &M6<T>) -> M6<T> {
    let mut ax = [[T::zero(); 6]; 6];
    for i in 0..6 {
        for j in 0..6 {
            for k in 0..6 {
                ax[i][j] = ax[i][j] + a[i][k] * x[k][j];
            }
        }
    }
    let mut out = [[T::zero(); 6]; 6];
    for i in 0..6 {
        for j in 0..6 {
            for k in 0..6 {
                out[i][j] = out[i][j] + x[k][i] * ax[k][j];
            }
        }
    }
    out
}

/// Xᵀ I X for the motion transform X = rot(E) xlt(r) and a symmetric 6×6 inertia
/// I = [A B; Bᵀ C] in the child's coordinates, by blocks (Featherstone 2008, eq. 2.66 in
/// general form): rotate, A' = Eᵀ A E, B' = Eᵀ B E, C' = Eᵀ C E, then shift by r:
/// A'' = A' − B' r× + r× B'ᵀ − r× C' r×, B'' = B' + r× C', C'' = C'. The same matrix as
/// [`m6_congruence`] of [`Transform::matrix`] with a third of the products.
pub fn inertia_to_parent<T: Real>(x: &Transform<T>, i: &M6<T>) -> M6<T> {
    let mut a = [[T::zero(); 3]; 3];
    let mut b = [[T::zero(); 3]; 3];
    let mut c = [[T::zero(); 3]; 3];
    for r in 0..3 {
        for s in 0..3 {
            a[r][s] = i[r][s];
            b[r][s] = i[r][s + 3];
            c[r][s] = i[r + 3][s + 3];
        }
    }
    let et = transpose(&x.e);
    // Eᵀ M E; for a symmetric M only the upper triangle is computed
    let rot = |m: &M3<T>, symmetric: bool| {
        let em = mul_m(&et, m);
        let mut o = [[T::zero(); 3]; 3];
        for r in 0..3 {
            for s in 0..3 {
                if symmetric && s < r {
                    o[r][s] = o[s][r];
                } else {
                    o[r][s] = em[r][0] * x.e[0][s] + em[r][1] * x.e[1][s] + em[r][2] * x.e[2][s];
                }
            }
        }
        o
    };
    let (a1, b1, c1) = (rot(&a, true), rot(&b, false), rot(&c, true));
    // M r× has the rows m_i × r; r× M the columns r × m_j
    let r = &x.r;
    let b1rx = [cross(&b1[0], r), cross(&b1[1], r), cross(&b1[2], r)];
    let cols = [
        cross(r, &[c1[0][0], c1[1][0], c1[2][0]]),
        cross(r, &[c1[0][1], c1[1][1], c1[2][1]]),
        cross(r, &[c1[0][2], c1[1][2], c1[2][2]]),
    ];
    let rxc1 = [
        [cols[0][0], cols[1][0], cols[2][0]],
        [cols[0][1], cols[1][1], cols[2][1]],
        [cols[0][2], cols[1][2], cols[2][2]],
    ];
    let rxc1rx = [cross(&rxc1[0], r), cross(&rxc1[1], r), cross(&rxc1[2], r)];
    let mut out = [[T::zero(); 6]; 6];
    for r in 0..3 {
        for s in 0..3 {
            // r× B'ᵀ = −(B' r×)ᵀ because (r×)ᵀ = −r×
            let a2 = a1[r][s] - b1rx[r][s] - b1rx[s][r] - rxc1rx[r][s];
            let b2 = b1[r][s] + rxc1[r][s];
            out[r][s] = a2;
            out[r][s + 3] = b2;
            out[s + 3][r] = b2;
            out[r + 3][s + 3] = c1[r][s];
        }
    }
    out
}
