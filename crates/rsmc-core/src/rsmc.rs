//! The paper's controller, RSMC-NQ-ARBFNN-O (eqs. 25–38).
//!
//! On the observer state (eqs. 25–28):
//! `e = x̂1 − x1d`, `ė = x̂2 − ẋ1d`, `s = λ e + ė`.
//!
//! The control law (eq. 38), with ỹ = y − x̂1 = x1 − x̂1 and v = −(D1 + D2) σ(ỹ) (eq. 9):
//!
//! ```text
//! u = [ −λ(x̂2 + K1 ỹ − ẋ1d) − f̂ + v − K2 ỹ + ẍ1d + r(s) ] / ĝ
//! ```
//!
//! where `r(s)` is the reaching law, `−η tanh(s/α) − μ s` in the paper. Substituting u in
//! the observer's x̂̇ (eq. 8) gives exactly `ṡ = r(s)` (eq. 39 without d) as long as ĝ is
//! above its floor and u is not saturated; the tests check this identity.
//!
//! With [`RsmcNq::eta_adaptation`] set, η in r(s) is the state η̂, adapted by
//! Plestan et al.'s law ([`EtaAdaptation`]) on this same s; otherwise η̂ stays at η.

use crate::controller::{finish_u, Adaptation, ControlOutput, Controller, Measurement};
use crate::observer::{AdaptiveObserver, Estimates, ObserverParams, ObserverState};
use crate::rbf::Rbf;
use crate::reaching::{EtaAdaptation, ReachingLaw};
use crate::real::Real;
use crate::reference::RefSample;
use crate::switching::Switching;

/// RSMC-NQ-ARBFNN-O: sliding-mode control on the adaptive RBFNN observer (eq. 38).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RsmcNq<T, const N: usize, const M: usize = 0> {
    /// The observer (eqs. 8–10).
    pub observer: AdaptiveObserver<T, N, M>,
    /// λ > 0: slope of the sliding surface (eq. 28).
    pub lambda: T,
    /// The reaching law (eq. 35; the paper's exponential law with η, μ).
    pub reaching: ReachingLaw<T>,
    /// σ(s) in the reaching law: `Tanh { width: α }` in the paper (eq. 37).
    pub switching: Switching<T>,
    /// Optional |u| ≤ u_max (the paper's u_d).
    pub u_max: Option<T>,
    /// Optional adaptation of the reaching law's η (None: η fixed, as in the paper).
    pub eta_adaptation: Option<EtaAdaptation<T>>,
    /// The observer's state at t = 0.
    pub initial: ObserverState<T, N, M>,
}

impl<T: Real> RsmcNq<T, 7> {
    /// The paper's controller (section 3: λ = 28, η = 0.1, α = 0.1, μ = 5, K1 = 400, K2 = 800,
    /// D = 0.8, 7 nodes, b = 5) with the adaptation defaults of docs/model.md §5, x̂(0) = 0, Ŵ1(0) = 0 and
    /// Ŵ2(0) uniform with ĝ(0) = 1/`j_nominal`.
    pub fn paper(j_nominal: T) -> Self {
        let rbf = Rbf::paper();
        let mut initial = ObserverState::with_g0(&rbf, [T::zero(); 2], T::one() / j_nominal);
        let eta = T::lit(0.1);
        initial.eta_hat = eta;
        // the prior of the robust leakages (unused by the paper's e-modification towards
        // zero) is the initial weights
        let mut params = ObserverParams::paper();
        params.w1_prior = initial.w1;
        params.w2_prior = initial.w2;
        let observer = AdaptiveObserver::new(rbf, params);
        Self {
            observer,
            lambda: T::lit(28.0),
            reaching: ReachingLaw::Exponential {
                eta,
                mu: T::lit(5.0),
            },
            switching: Switching::Tanh { width: T::lit(0.1) },
            u_max: None,
            eta_adaptation: None,
            initial,
        }
    }
}

impl<T: Real> RsmcNq<T, 7> {
    /// The robust preset (`scenarios/robust-step.toml`; docs/studies.md, "A controller that
    /// holds"): the paper's controller with λ = μ = 8, F1 = 1e5, switching σ on Ŵ1 (σ₀ = 0.1,
    /// M₀ = 5), σ-modification of Ŵ2 towards Ŵ2(0) (σ = 0.1) and the smooth projection of ĝ onto
    /// [1, 4] (δ = 0.05); everything else as [`Self::paper`]. 99.96 % of the 10 000 plants of
    /// the Monte Carlo study pass (the paper's gains: 59.4 %).
    pub fn robust(j_nominal: T) -> Self {
        let mut c = Self::paper(j_nominal);
        c.lambda = T::lit(8.0);
        c.reaching = ReachingLaw::Exponential {
            eta: c.reaching.eta(),
            mu: T::lit(8.0),
        };
        let p = &mut c.observer.params;
        p.f1 = [T::lit(1e5); 7];
        p.leak1 = crate::observer::Leakage::SwitchingSigma {
            sigma0: T::lit(0.1),
            m0: T::lit(5.0),
        };
        p.leak2 = crate::observer::Leakage::Sigma { sigma: T::lit(0.1) };
        p.g_min = T::one();
        p.projection = crate::observer::Projection::Smooth {
            g_max: T::lit(4.0),
            band: T::lit(0.05),
        };
        c
    }
}

impl<T: Real> RsmcNq<T, 7> {
    /// The paper's controller on one joint of an arm (docs/arms.md §4): ĝ(0) = 1/`j` (the
    /// joint's nominal inertia, M_ii at the start), the floor g_min = 0.025 ĝ(0) (the paper's
    /// 0.05 under ĝ(0) = 2), x̂(0) = (`q0`, 0).
    pub fn paper_joint(j: T, q0: T) -> Self {
        let mut c = Self::paper(j);
        let g0 = T::one() / j;
        c.observer.params.g_min = T::lit(0.025) * g0;
        c.start_at(q0, g0);
        c
    }

    /// The robust preset on one joint of an arm: as [`Self::paper_joint`], with the smooth
    /// projection onto [ĝ(0)/2, 2 ĝ(0)] (the preset's [1, 4] under ĝ(0) = 2).
    pub fn robust_joint(j: T, q0: T) -> Self {
        let mut c = Self::robust(j);
        let g0 = T::one() / j;
        c.observer.params.g_min = T::lit(0.5) * g0;
        c.observer.params.projection = crate::observer::Projection::Smooth {
            g_max: T::lit(2.0) * g0,
            band: T::lit(0.025) * g0,
        };
        c.start_at(q0, g0);
        c
    }

    /// x̂(0) = (q0, 0), Ŵ2(0) uniform with ĝ(x̂(0)) = g0, the leakages' priors = the initial
    /// weights.
    fn start_at(&mut self, q0: T, g0: T) {
        let eta = self.initial.eta_hat;
        self.initial = ObserverState::with_g0(&self.observer.rbf, [q0, T::zero()], g0);
        self.initial.eta_hat = eta;
        self.observer.params.w1_prior = self.initial.w1;
        self.observer.params.w2_prior = self.initial.w2;
    }
}

impl<T: Real, const N: usize, const M: usize> RsmcNq<T, N, M> {
    /// The sliding variable `s = λ(x̂1 − x1d) + (x̂2 − ẋ1d)` (eqs. 25–28).
    #[inline]
    pub fn sliding_variable(&self, x_hat: [T; 2], r: &RefSample<T>) -> T {
        self.lambda * (x_hat[0] - r.r) + (x_hat[1] - r.r_dot)
    }
}

impl<T: Real, const N: usize, const M: usize> Controller<T> for RsmcNq<T, N, M> {
    type State = ObserverState<T, N, M>;

    fn name(&self) -> &'static str {
        "RSMC-NQ-ARBFNN-O"
    }

    fn initial_state(&self) -> Self::State {
        self.initial
    }

    fn adaptation(&self, x: &Self::State) -> Adaptation<T> {
        let p = &self.observer.params;
        let mut d2 = T::zero();
        for i in 0..N {
            let (a, b) = (x.w1[i] - p.w1_prior[i], x.w2[i] - p.w2_prior[i]);
            d2 = d2 + a * a + b * b;
        }
        Adaptation {
            weight_drift: d2.sqrt(),
            eta_hat: x.eta_hat,
        }
    }

    #[inline]
    fn output(&self, x: &Self::State, m: &Measurement<T>, r: &RefSample<T>) -> ControlOutput<T> {
        self.output_with(x, &self.observer.estimates(x), m, r)
    }

    #[inline]
    fn output_and_derivative(
        &self,
        x: &Self::State,
        m: &Measurement<T>,
        r: &RefSample<T>,
    ) -> (ControlOutput<T>, Self::State) {
        self.law_and_first_stage(x, &self.observer.estimates(x), m, r)
    }

    /// Only composite adaptation (s_y) and an adaptive η (s) read the reference inside a step
    /// (in its stage derivative); the published law and the other options do not.
    #[inline(always)]
    fn derivative_reads_reference(&self) -> bool {
        self.observer.params.composite != T::zero() || self.eta_adaptation.is_some()
    }

    #[inline(always)]
    fn begin_step(
        &self,
        x: &mut Self::State,
        m: &Measurement<T>,
        r: &RefSample<T>,
    ) -> (ControlOutput<T>, Self::State) {
        let mut est = self.observer.estimates(x);
        let projected = self.observer.project(x, &mut est);
        if let Some(a) = &self.eta_adaptation {
            x.eta_hat = a.clamp(x.eta_hat);
        }
        let (mut out, d) = self.law_and_first_stage(x, &est, m, r);
        out.g_floor_active |= projected;
        (out, d)
    }

    #[inline(always)]
    fn derivative(
        &self,
        x: &Self::State,
        m: &Measurement<T>,
        r: &RefSample<T>,
        held: &ControlOutput<T>,
    ) -> Self::State {
        let est = self.observer.estimates(x);
        self.stage(x, &est, m, r, held)
    }
}

impl<T: Real, const N: usize, const M: usize> RsmcNq<T, N, M> {
    /// The law and the observer derivative at `x`, sharing the network outputs `est`
    /// (h(x̂) evaluated once for both).
    #[inline(always)]
    fn law_and_first_stage(
        &self,
        x: &ObserverState<T, N, M>,
        est: &Estimates<T, N>,
        m: &Measurement<T>,
        r: &RefSample<T>,
    ) -> (ControlOutput<T>, ObserverState<T, N, M>) {
        let out = self.output_with(x, est, m, r);
        let d = self.stage(x, est, m, r, &out);
        (out, d)
    }

    /// The derivative of the controller state at `x` with `held` kept: the observer's
    /// (eqs. 8–10, with s_y for composite adaptation) and η̂'s.
    #[inline(always)]
    fn stage(
        &self,
        x: &ObserverState<T, N, M>,
        est: &Estimates<T, N>,
        m: &Measurement<T>,
        r: &RefSample<T>,
        held: &ControlOutput<T>,
    ) -> ObserverState<T, N, M> {
        let p = &self.observer.params;
        let s_y = if p.composite == T::zero() {
            T::zero()
        } else {
            // s on the measured angle: s + λỹ
            self.lambda * (m.y - r.r) + (x.x_hat[1] - r.r_dot)
        };
        let mut d = self
            .observer
            .derivative_with(x, est, m.y, held.u, held.sigma_y, s_y);
        if let Some(a) = &self.eta_adaptation {
            d.eta_hat = a.rate(self.sliding_variable(x.x_hat, r), x.eta_hat);
        }
        d
    }

    /// r(s), with η̂ from the state when η is adapted.
    #[inline(always)]
    fn reaching_rate(&self, x: &ObserverState<T, N, M>, s: T) -> T {
        match &self.eta_adaptation {
            None => self.reaching.rate(s, &self.switching),
            Some(_) => self.reaching.with_eta(x.eta_hat).rate(s, &self.switching),
        }
    }

    /// The control law (eq. 38) with the network outputs already evaluated at `x`.
    #[inline(always)]
    pub fn output_with(
        &self,
        x: &ObserverState<T, N, M>,
        est: &Estimates<T, N>,
        m: &Measurement<T>,
        r: &RefSample<T>,
    ) -> ControlOutput<T> {
        let p = &self.observer.params;
        let y_tilde = m.y - x.x_hat[0];
        let sigma_y = p.robust_switch.apply(y_tilde);
        let v = -p.d_sum() * sigma_y; // eq. (9): v = v1 + v2
        let s = self.sliding_variable(x.x_hat, r);
        let g_floor_active = est.g_hat.is_nan() || est.g_hat < p.g_min;
        let g_eff = if g_floor_active { p.g_min } else { est.g_hat };
        // eq. (38)
        let numerator = -self.lambda * (x.x_hat[1] + p.k1 * y_tilde - r.r_dot) - est.f_hat + v
            - p.k2 * y_tilde
            + r.r_ddot
            + self.reaching_rate(x, s);
        let mut out = ControlOutput {
            s,
            y_tilde,
            sigma_y,
            x_hat: x.x_hat,
            f_hat: est.f_hat,
            g_hat: est.g_hat,
            g_floor_active,
            ..Default::default()
        };
        finish_u(&mut out, numerator / g_eff, self.u_max);
        out
    }
}
