//! The adaptive RBF-neural-network observer (eqs. 8–10).
//!
//! ```text
//! ỹ    = y − x̂1
//! x̂̇1  = x̂2 + K1 ỹ                                    (8)
//! x̂̇2  = Ŵ1ᵀh + (Ŵ2ᵀh) u − v1 − v2 + K2 ỹ              (8)
//! v_i  = −D_i sign(ỹ)   ⇒  −v1 − v2 = (D1 + D2) sign(ỹ)  (9)
//! Ŵ̇1  = F1 φ ỹ   − κ1 F1 |ỹ| Ŵ1                        (10)
//! Ŵ̇2  = F2 φ ỹ u − κ2 F2 |ỹ| Ŵ2                        (10)
//! ```
//!
//! `h = h(x̂)` is the RBF regressor (eq. 7). `φ` is `h` itself, or — with the optional
//! regressor filter (`M = N`) — the filtered regressor `h̄`, `h̄̇ = h − a h̄`, the
//! `L⁻¹(s) = 1/(s + a)` of the SPR argument. `F1`, `F2` are diagonal.
//!
//! The leakage term of eq. (10) is chosen per weight vector ([`Leakage`]): the κ|ỹ|Ŵ above
//! (e-modification towards zero, the default), or one of the robust modifications of
//! Ioannou & Sun, *Robust Adaptive Control*, ch. 8, towards a prior W⁰ (the initial weights):
//!
//! ```text
//! σ-modification          Ŵ̇ = F(φ ε − σ (Ŵ − W⁰))                         (I&S §8.5.2)
//! switching σ             Ŵ̇ = F(φ ε − σ_s (Ŵ − W⁰)),  σ_s = 0 for ‖Ŵ−W⁰‖ ≤ M₀,
//!                         σ₀(‖Ŵ−W⁰‖/M₀ − 1) up to 2M₀, σ₀ beyond           (I&S §8.5.2, q₀ = 1)
//! e-modification to W⁰    Ŵ̇ = F(φ ε − ν |ỹ| (Ŵ − W⁰))                      (Narendra & Annaswamy 1987)
//! ```
//!
//! and a continuous dead zone on ỹ (I&S §8.5.4): ε uses D(ỹ) = ỹ − d₀ above d₀, ỹ + d₀ below
//! −d₀ and 0 between, so that a biased ỹ at rest adapts nothing (d₀ = 0: no dead zone).
//!
//! Composite adaptation (optional, γ_c > 0) adds the tracking signal of Lewis-type
//! neural-network controllers to Ŵ1's law: `Ŵ̇1 = F1(φ(D(ỹ) + γ_c s_y) − leak)`, with
//! `s_y = λ(y − x1d) + (x̂2 − ẋ1d)` the sliding variable on the *measured* angle (the
//! controller passes it in; it needs no q̇). On the observer's own s it would add nothing:
//! the control law makes ṡ = r(s) exactly, so s stays near zero while a disturbance hides in
//! ỹ and in the bias of x̂2 — s_y = s + λỹ carries it.
//!
//! A projection keeps `ĝ = Ŵ2ᵀh ≥ g_min` ([`Projection`]):
//! * `Hard` (the default): when `ĝ ≤ g_min` and the update would lower `ĝ`, the component of
//!   `Ŵ̇2` that lowers it is removed (`Ŵ̇2 ← Ŵ̇2 − F2 h (hᵀŴ̇2)/(hᵀF2h)`), and at every sample
//!   a ĝ below the floor is reset onto it ([`AdaptiveObserver::project`]).
//! * `Smooth`: the smooth projection operator of Lavretsky, Gibson & Annaswamy
//!   (arXiv:1112.4232, def. 3, Γ-weighted) on the convex functions
//!   `f_lo(Ŵ2) = (g_min + δ − ĝ)/δ` and `f_hi(Ŵ2) = (ĝ − g_max + δ)/δ` (∇f = ∓h/δ):
//!   `Ŵ̇2 ← Ŵ̇2 − F2 h (hᵀŴ̇2) f / (hᵀF2h)` when `f > 0` and the update points out of the set,
//!   so the outward rate of ĝ is scaled by `1 − f` — untouched inside the band of width δ,
//!   stopped on the bound, reversed beyond it — continuous in Ŵ2, with no per-sample reset.
//!
//! Because `h` moves with `x̂`, `ĝ` can still dip below the floor; the controllers divide by
//! `max(ĝ, g_min)` and report when they did.

use crate::ode::OdeState;
use crate::rbf::{dot, dot2, Rbf};
use crate::real::Real;
use crate::switching::Switching;

/// The leakage term of the adaptive law of one weight vector (eq. 10 and the robust
/// modifications of the module's doc).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Leakage<T> {
    /// κ|ỹ|Ŵ, κ = `kappa1`/`kappa2`: e-modification towards zero (docs/model.md §5's default).
    EModZero,
    /// σ(Ŵ − W⁰), σ > 0: fixed σ-modification towards the prior.
    Sigma {
        /// σ.
        sigma: T,
    },
    /// σ_s(‖Ŵ − W⁰‖)(Ŵ − W⁰): switching σ, no leakage inside the ball of radius M₀.
    SwitchingSigma {
        /// σ₀.
        sigma0: T,
        /// M₀ > 0.
        m0: T,
    },
    /// ν|ỹ|(Ŵ − W⁰), ν > 0: e-modification towards the prior.
    EModPrior {
        /// ν.
        nu: T,
    },
}

/// How ĝ = Ŵ2ᵀh is kept inside its bounds (see the module's doc).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Projection<T> {
    /// The discontinuous projection on ĝ ≥ g_min with the per-sample reset (docs/model.md §5).
    Hard,
    /// The smooth projection operator on g_min ≤ ĝ ≤ g_max with a boundary band δ.
    Smooth {
        /// g_max > g_min + 2δ (may be infinite: no upper bound).
        g_max: T,
        /// δ > 0: the band inside each bound where the outward rate is scaled down.
        band: T,
    },
}

/// The continuous dead zone D(e) of width `d0` (identity for `d0 = 0`).
#[inline(always)]
fn dead_zone<T: Real>(e: T, d0: T) -> T {
    if d0 > T::zero() {
        if e > d0 {
            e - d0
        } else if e < -d0 {
            e + d0
        } else {
            T::zero()
        }
    } else {
        e
    }
}

/// The switching σ of I&S §8.5.2 (q₀ = 1) at distance `r` = ‖Ŵ − W⁰‖.
#[inline(always)]
fn switching_sigma<T: Real>(r: T, sigma0: T, m0: T) -> T {
    if r <= m0 {
        T::zero()
    } else if r <= m0 + m0 {
        sigma0 * (r / m0 - T::one())
    } else {
        sigma0
    }
}

/// The leakage of weight vector `w` (with prior `w0`): the coefficient c and the reference
/// point, so that leak_i = c (w_i − ref_i); `EModZero`'s reference is zero.
#[inline(always)]
fn leakage_coefficient<T: Real, const N: usize>(
    leak: Leakage<T>,
    kappa: T,
    abs_y: T,
    w: &[T; N],
    w0: &[T; N],
) -> (T, bool) {
    match leak {
        Leakage::EModZero => (kappa * abs_y, false),
        Leakage::Sigma { sigma } => (sigma, true),
        Leakage::SwitchingSigma { sigma0, m0 } => {
            let mut r2 = T::zero();
            for i in 0..N {
                let d = w[i] - w0[i];
                r2 = r2 + d * d;
            }
            (switching_sigma(r2.sqrt(), sigma0, m0), true)
        }
        Leakage::EModPrior { nu } => (nu * abs_y, true),
    }
}

/// Observer gains and options.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObserverParams<T, const N: usize> {
    /// K1: output-injection gain of x̂1 (eq. 8).
    pub k1: T,
    /// K2: output-injection gain of x̂2 (eq. 8).
    pub k2: T,
    /// D1 ≥ 0: robust-term gain (eq. 9).
    pub d1: T,
    /// D2 ≥ 0: robust-term gain (eq. 9).
    pub d2: T,
    /// diag(F1) > 0: adaptation gain of Ŵ1 (eq. 10).
    pub f1: [T; N],
    /// diag(F2) > 0: adaptation gain of Ŵ2 (eq. 10).
    pub f2: [T; N],
    /// κ1 ≥ 0: e-modification leakage of Ŵ1 (eq. 10).
    pub kappa1: T,
    /// κ2 ≥ 0: e-modification leakage of Ŵ2 (eq. 10).
    pub kappa2: T,
    /// g_min > 0: the floor kept under ĝ by projection.
    pub g_min: T,
    /// a > 0: pole of the regressor filter `h̄̇ = h − a h̄` (used only when `M = N`).
    pub filter_a: T,
    /// The switching function standing for `ỹ/|ỹ|` in the robust term (eq. 9): `Sign` as in
    /// the paper, or `Tanh { width: ε }` for a smoothed switch.
    pub robust_switch: Switching<T>,
    /// The leakage of Ŵ1's law.
    pub leak1: Leakage<T>,
    /// The leakage of Ŵ2's law.
    pub leak2: Leakage<T>,
    /// d₀ ≥ 0 of the dead zone on ỹ in Ŵ1's law (0: none).
    pub dead_zone1: T,
    /// d₀ ≥ 0 of the dead zone on ỹ in Ŵ2's law (0: none).
    pub dead_zone2: T,
    /// W⁰ of Ŵ1 (the prior the leakage pulls towards; the initial weights by default).
    pub w1_prior: [T; N],
    /// W⁰ of Ŵ2.
    pub w2_prior: [T; N],
    /// γ_c ≥ 0: weight of the tracking signal s_y in Ŵ1's law (composite adaptation; 0: none).
    pub composite: T,
    /// How ĝ is kept inside its bounds.
    pub projection: Projection<T>,
}

impl<T: Real, const N: usize> ObserverParams<T, N> {
    /// The paper's gains (K1 = 400, K2 = 800, D1 = D2 = 0.8 (the paper's "D = 0.8")) with
    /// the adaptation defaults of docs/model.md §5 (F1 = 500·I, F2 = 50·I, κ1 = κ2 = 0.01), g_min = 0.05,
    /// a = 0.5, and `sign(ỹ)`.
    pub fn paper() -> Self {
        Self {
            k1: T::lit(400.0),
            k2: T::lit(800.0),
            d1: T::lit(0.8),
            d2: T::lit(0.8),
            f1: [T::lit(500.0); N],
            f2: [T::lit(50.0); N],
            kappa1: T::lit(0.01),
            kappa2: T::lit(0.01),
            g_min: T::lit(0.05),
            filter_a: T::lit(0.5),
            robust_switch: Switching::Sign,
            leak1: Leakage::EModZero,
            leak2: Leakage::EModZero,
            dead_zone1: T::zero(),
            dead_zone2: T::zero(),
            w1_prior: [T::zero(); N],
            w2_prior: [T::zero(); N],
            composite: T::zero(),
            projection: Projection::Hard,
        }
    }

    /// `D1 + D2`: so that `−v = (D1 + D2) σ(ỹ)`.
    #[inline]
    pub fn d_sum(&self) -> T {
        self.d1 + self.d2
    }
}

/// The observer's continuous state: x̂, Ŵ1, Ŵ2, (when `M = N`) the filtered regressor h̄,
/// and the controller's adaptive switching gain η̂ (constant unless the controller adapts it).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObserverState<T, const N: usize, const M: usize = 0> {
    /// x̂ = [x̂1, x̂2].
    pub x_hat: [T; 2],
    /// Ŵ1: weights of f̂.
    pub w1: [T; N],
    /// Ŵ2: weights of ĝ.
    pub w2: [T; N],
    /// h̄: the filtered regressor (`M = N`), or nothing (`M = 0`).
    pub h_bar: [T; M],
    /// η̂: the reaching law's switching gain when the controller adapts it
    /// (`RsmcNq::eta_adaptation`); its derivative is 0 otherwise. Set to η by `RsmcNq`.
    pub eta_hat: T,
}

impl<T: Real, const N: usize, const M: usize> ObserverState<T, N, M> {
    /// x̂(0), Ŵ1(0) = 0 and a uniform Ŵ2(0) chosen so that ĝ(x̂(0)) = `g0`; h̄(0) = 0.
    pub fn with_g0(rbf: &Rbf<T, N>, x_hat: [T; 2], g0: T) -> Self {
        let h = rbf.h(x_hat);
        let sum = h.iter().fold(T::zero(), |a, &b| a + b);
        Self {
            x_hat,
            w1: [T::zero(); N],
            w2: [g0 / sum; N],
            h_bar: [T::zero(); M],
            eta_hat: T::zero(),
        }
    }
}

impl<T: Real, const N: usize, const M: usize> OdeState<T> for ObserverState<T, N, M> {
    #[inline(always)]
    fn axpy(&self, h: T, k: &Self) -> Self {
        Self {
            x_hat: self.x_hat.axpy(h, &k.x_hat),
            w1: self.w1.axpy(h, &k.w1),
            w2: self.w2.axpy(h, &k.w2),
            h_bar: self.h_bar.axpy(h, &k.h_bar),
            eta_hat: self.eta_hat + h * k.eta_hat,
        }
    }
    #[inline(always)]
    fn rk4_combine(&self, h: T, k1: &Self, k2: &Self, k3: &Self, k4: &Self) -> Self {
        Self {
            x_hat: self
                .x_hat
                .rk4_combine(h, &k1.x_hat, &k2.x_hat, &k3.x_hat, &k4.x_hat),
            w1: self.w1.rk4_combine(h, &k1.w1, &k2.w1, &k3.w1, &k4.w1),
            w2: self.w2.rk4_combine(h, &k1.w2, &k2.w2, &k3.w2, &k4.w2),
            h_bar: self
                .h_bar
                .rk4_combine(h, &k1.h_bar, &k2.h_bar, &k3.h_bar, &k4.h_bar),
            eta_hat: [self.eta_hat].rk4_combine(
                h,
                &[k1.eta_hat],
                &[k2.eta_hat],
                &[k3.eta_hat],
                &[k4.eta_hat],
            )[0],
        }
    }
    fn all_finite(&self) -> bool {
        self.x_hat.all_finite()
            && self.w1.all_finite()
            && self.w2.all_finite()
            && self.h_bar.all_finite()
            && self.eta_hat.is_finite()
    }
}

/// The network outputs at the current observer state (eq. 7).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimates<T, const N: usize> {
    /// h(x̂).
    pub h: [T; N],
    /// f̂ = Ŵ1ᵀh.
    pub f_hat: T,
    /// ĝ = Ŵ2ᵀh (raw, before the floor).
    pub g_hat: T,
}

/// The adaptive RBFNN observer: network and gains. `M` is `0` (no regressor filter) or `N`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdaptiveObserver<T, const N: usize, const M: usize = 0> {
    /// The RBF network (eq. 7).
    pub rbf: Rbf<T, N>,
    /// Gains and options.
    pub params: ObserverParams<T, N>,
}

impl<T: Real, const N: usize, const M: usize> AdaptiveObserver<T, N, M> {
    /// An observer; `M` must be `0` or `N` (checked at compile time).
    pub const fn new(rbf: Rbf<T, N>, params: ObserverParams<T, N>) -> Self {
        const {
            assert!(
                M == 0 || M == N,
                "M is 0 (no filter) or N (filtered regressor)"
            )
        };
        Self { rbf, params }
    }

    /// `true` when the regressor filter is part of the state.
    pub const fn filtered(&self) -> bool {
        M == N && N > 0
    }

    /// f̂, ĝ and h at the state's x̂ (eq. 7).
    #[inline(always)]
    pub fn estimates(&self, x: &ObserverState<T, N, M>) -> Estimates<T, N> {
        let h = self.rbf.h(x.x_hat);
        let (f_hat, g_hat) = dot2(&x.w1, &x.w2, &h);
        Estimates { h, f_hat, g_hat }
    }

    /// The discrete-time half of the ĝ floor: when ĝ(x̂) < g_min, moves Ŵ2 along F2·h onto
    /// ĝ = g_min (`Ŵ2 ← Ŵ2 + (g_min − ĝ) F2 h / (hᵀF2h)`) and updates `est`. The continuous
    /// projection in [`Self::derivative_with`] only stops ĝ from falling further; a step of a
    /// discrete update, or the motion of h with x̂, can still carry it below the floor, and this
    /// restores it. Returns `true` when it acted. With [`Projection::Smooth`] it never acts.
    #[inline]
    pub fn project(&self, x: &mut ObserverState<T, N, M>, est: &mut Estimates<T, N>) -> bool {
        let p = &self.params;
        if est.g_hat >= p.g_min || !matches!(p.projection, Projection::Hard) {
            return false;
        }
        let mut hfh = T::zero();
        for i in 0..N {
            hfh = hfh + est.h[i] * p.f2[i] * est.h[i];
        }
        if hfh.is_nan() || hfh <= T::zero() || !est.g_hat.is_finite() {
            return false;
        }
        let c = (p.g_min - est.g_hat) / hfh;
        for i in 0..N {
            x.w2[i] = x.w2[i] + c * p.f2[i] * est.h[i];
        }
        est.g_hat = p.g_min;
        true
    }

    /// The derivative of the observer state (eqs. 8–10) for measurement `y`, input `u`, the
    /// held switching value `sigma_y` = σ(ỹ) of the robust term (eq. 9) and the tracking
    /// signal `s_y` of composite adaptation (read only when γ_c > 0). η̂'s derivative is 0:
    /// the controller that adapts η̂ sets it.
    #[inline(always)]
    pub fn derivative(
        &self,
        x: &ObserverState<T, N, M>,
        y: T,
        u: T,
        sigma_y: T,
        s_y: T,
    ) -> ObserverState<T, N, M> {
        let est = self.estimates(x);
        self.derivative_with(x, &est, y, u, sigma_y, s_y)
    }

    /// As [`Self::derivative`], reusing estimates already computed at this same state.
    #[inline(always)]
    pub fn derivative_with(
        &self,
        x: &ObserverState<T, N, M>,
        est: &Estimates<T, N>,
        y: T,
        u: T,
        sigma_y: T,
        s_y: T,
    ) -> ObserverState<T, N, M> {
        let p = &self.params;
        let y_tilde = y - x.x_hat[0];
        let h = &est.h;

        // eq. (8), with −v1 − v2 = (D1 + D2) σ(ỹ) from eq. (9)
        let x_hat_dot = [
            x.x_hat[1] + p.k1 * y_tilde,
            est.f_hat + est.g_hat * u + p.d_sum() * sigma_y + p.k2 * y_tilde,
        ];

        // eq. (10): the regressor φ is h, or h̄ with the filter
        let mut w1_dot = [T::zero(); N];
        let mut w2_dot = [T::zero(); N];
        let mut h_bar_dot = [T::zero(); M];
        let default_law = matches!(p.leak1, Leakage::EModZero)
            && matches!(p.leak2, Leakage::EModZero)
            && p.dead_zone1 == T::zero()
            && p.dead_zone2 == T::zero()
            && p.composite == T::zero();
        if default_law {
            // the published law, exactly as written (and as cheap: the firmware runs this)
            let abs_y = y_tilde.abs();
            let (a1, b1) = (y_tilde, p.kappa1 * abs_y);
            let (a2, b2) = (y_tilde * u, p.kappa2 * abs_y);
            for i in 0..N {
                let phi = if M == N { x.h_bar[i] } else { h[i] };
                w1_dot[i] = p.f1[i] * (phi * a1 - b1 * x.w1[i]);
                w2_dot[i] = p.f2[i] * (phi * a2 - b2 * x.w2[i]);
            }
        } else {
            // ε with the dead zone, and the leakage coefficients (an |ỹ|-scaled leakage scales
            // with |D(ỹ)|, so it too rests inside the dead zone)
            let (e1, e2) = (
                dead_zone(y_tilde, p.dead_zone1),
                dead_zone(y_tilde, p.dead_zone2),
            );
            let (a1, a2) = (e1 + p.composite * s_y, e2 * u);
            let (b1, prior1) = leakage_coefficient(p.leak1, p.kappa1, e1.abs(), &x.w1, &p.w1_prior);
            let (b2, prior2) = leakage_coefficient(p.leak2, p.kappa2, e2.abs(), &x.w2, &p.w2_prior);
            for i in 0..N {
                let phi = if M == N { x.h_bar[i] } else { h[i] };
                let l1 = if prior1 {
                    x.w1[i] - p.w1_prior[i]
                } else {
                    x.w1[i]
                };
                let l2 = if prior2 {
                    x.w2[i] - p.w2_prior[i]
                } else {
                    x.w2[i]
                };
                w1_dot[i] = p.f1[i] * (phi * a1 - b1 * l1);
                w2_dot[i] = p.f2[i] * (phi * a2 - b2 * l2);
            }
        }
        if M == N {
            for i in 0..M {
                h_bar_dot[i] = h[i] - p.filter_a * x.h_bar[i];
            }
        }

        match p.projection {
            // projection: keep ĝ = Ŵ2ᵀh ≥ g_min
            Projection::Hard => {
                if est.g_hat <= p.g_min {
                    let g_rate = dot(&w2_dot, h);
                    if g_rate < T::zero() {
                        let mut hfh = T::zero();
                        for i in 0..N {
                            hfh = hfh + h[i] * p.f2[i] * h[i];
                        }
                        if hfh > T::zero() {
                            let c = g_rate / hfh;
                            for i in 0..N {
                                w2_dot[i] = w2_dot[i] - c * p.f2[i] * h[i];
                            }
                        }
                    }
                }
            }
            // Lavretsky, Gibson & Annaswamy's smooth projection on g_min ≤ ĝ ≤ g_max
            Projection::Smooth { g_max, band } => {
                let g_rate = dot(&w2_dot, h);
                let f = if g_rate < T::zero() {
                    (p.g_min + band - est.g_hat) / band
                } else {
                    (est.g_hat - g_max + band) / band
                };
                if f > T::zero() && g_rate != T::zero() {
                    let mut hfh = T::zero();
                    for i in 0..N {
                        hfh = hfh + h[i] * p.f2[i] * h[i];
                    }
                    if hfh > T::zero() {
                        let c = g_rate * f / hfh;
                        for i in 0..N {
                            w2_dot[i] = w2_dot[i] - c * p.f2[i] * h[i];
                        }
                    }
                }
            }
        }

        ObserverState {
            x_hat: x_hat_dot,
            w1: w1_dot,
            w2: w2_dot,
            h_bar: h_bar_dot,
            eta_hat: T::zero(),
        }
    }
}
