//! States that a fixed-step integrator can advance: `x + h·k` and a finiteness check.
//!
//! Controller states (the observer's x̂, Ŵ1, Ŵ2, the PID integrator) and plant states
//! implement [`OdeState`], so the same RK4 advances a controller inside a firmware tick
//! ([`crate::Sampled`]) and the whole closed loop in `rsmc-sim`.

use crate::real::Real;

/// A state vector of a continuous-time system.
pub trait OdeState<T: Real>: Copy {
    /// Returns `self + h · k`, where `k` is a derivative of the same shape.
    fn axpy(&self, h: T, k: &Self) -> Self;
    /// Returns `self + h/6 · (k1 + 2 k2 + 2 k3 + k4)`: the RK4 combination.
    fn rk4_combine(&self, h: T, k1: &Self, k2: &Self, k3: &Self, k4: &Self) -> Self {
        let two = T::lit(2.0);
        let sixth = h / T::lit(6.0);
        // (k1 + 2k2 + 2k3 + k4) built with axpy from a zero-free start: self + sixth*k1 ...
        self.axpy(sixth, k1)
            .axpy(sixth * two, k2)
            .axpy(sixth * two, k3)
            .axpy(sixth, k4)
    }
    /// `true` when every component is finite.
    fn all_finite(&self) -> bool;
}

impl<T: Real, const N: usize> OdeState<T> for [T; N] {
    #[inline(always)]
    fn axpy(&self, h: T, k: &Self) -> Self {
        let mut out = *self;
        for (o, ki) in out.iter_mut().zip(k.iter()) {
            *o = *o + h * *ki;
        }
        out
    }
    #[inline(always)]
    fn rk4_combine(&self, h: T, k1: &Self, k2: &Self, k3: &Self, k4: &Self) -> Self {
        let two = T::lit(2.0);
        let sixth = h / T::lit(6.0);
        let mut out = *self;
        for i in 0..N {
            out[i] = out[i] + sixth * (k1[i] + two * (k2[i] + k3[i]) + k4[i]);
        }
        out
    }
    fn all_finite(&self) -> bool {
        self.iter().all(|x| x.is_finite())
    }
}

impl<T: Real> OdeState<T> for () {
    #[inline]
    fn axpy(&self, _h: T, _k: &Self) -> Self {}
    fn all_finite(&self) -> bool {
        true
    }
}

impl<T: Real, A: OdeState<T>, B: OdeState<T>> OdeState<T> for (A, B) {
    #[inline(always)]
    fn axpy(&self, h: T, k: &Self) -> Self {
        (self.0.axpy(h, &k.0), self.1.axpy(h, &k.1))
    }
    #[inline(always)]
    fn rk4_combine(&self, h: T, k1: &Self, k2: &Self, k3: &Self, k4: &Self) -> Self {
        (
            self.0.rk4_combine(h, &k1.0, &k2.0, &k3.0, &k4.0),
            self.1.rk4_combine(h, &k1.1, &k2.1, &k3.1, &k4.1),
        )
    }
    fn all_finite(&self) -> bool {
        self.0.all_finite() && self.1.all_finite()
    }
}

/// One classical fourth-order Runge–Kutta step of `ẋ = f(t, x)` from `(t, x)` with step `h`.
#[inline]
pub fn rk4_step<T: Real, S: OdeState<T>>(f: impl Fn(T, &S) -> S, t: T, x: &S, h: T) -> S {
    let half = h * T::lit(0.5);
    let k1 = f(t, x);
    let k2 = f(t + half, &x.axpy(half, &k1));
    let k3 = f(t + half, &x.axpy(half, &k2));
    let k4 = f(t + h, &x.axpy(h, &k3));
    x.rk4_combine(h, &k1, &k2, &k3, &k4)
}

/// As [`rk4_step`], with the first stage `k1 = f(t, x)` already computed by the caller
/// (a controller that evaluated its law at `x` shares that work with the first stage).
#[inline(always)]
pub fn rk4_step_with_k1<T: Real, S: OdeState<T>>(
    f: impl Fn(T, &S) -> S,
    t: T,
    x: &S,
    h: T,
    k1: &S,
) -> S {
    let half = h * T::lit(0.5);
    let k2 = f(t + half, &x.axpy(half, k1));
    let k3 = f(t + half, &x.axpy(half, &k2));
    let k4 = f(t + h, &x.axpy(h, &k3));
    x.rk4_combine(h, k1, &k2, &k3, &k4)
}

/// One forward-Euler step (the cheapest firmware update).
#[inline]
pub fn euler_step<T: Real, S: OdeState<T>>(f: impl Fn(T, &S) -> S, t: T, x: &S, h: T) -> S {
    x.axpy(h, &f(t, x))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rk4_integrates_exponential_to_fourth_order() {
        // ẋ = −x, x(0) = 1, one unit of time: exact e^{-1}. Global error of RK4 ∝ h⁴.
        let err = |n: usize| {
            let h = 1.0 / n as f64;
            let mut x = [1.0f64];
            for i in 0..n {
                x = rk4_step(|_, x: &[f64; 1]| [-x[0]], i as f64 * h, &x, h);
            }
            (x[0] - (-1.0f64).exp()).abs()
        };
        let (e1, e2) = (err(10), err(20));
        let order = (e1 / e2).log2();
        assert!((order - 4.0).abs() < 0.15, "observed order {order}");
    }

    #[test]
    fn tuple_state_combines_both_parts() {
        let x = ([1.0f64, 2.0], [3.0f64]);
        let k = ([1.0, 1.0], [2.0]);
        assert_eq!(x.axpy(0.5, &k), ([1.5, 2.5], [4.0]));
        let y = x.rk4_combine(6.0, &k, &k, &k, &k);
        assert_eq!(y, ([7.0, 8.0], [15.0]));
    }
}
