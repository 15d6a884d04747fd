//! CMA-ES in ask-and-tell form: a generation's candidates are asked for together, so a caller
//! can score them as one batch on the batched engine (the falsifier), and told back ranked.
//!
//! The (μ/μ_w, λ)-CMA-ES of Hansen's tutorial ("The CMA Evolution Strategy: A Tutorial",
//! arXiv:1604.00772, Table 1 and Fig. 7 — the default parameters, cumulative step-size
//! adaptation, rank-one and rank-μ updates, the h_σ stall of p_c), with the stopping tests
//! TolX, TolFun over recent generations, and the condition number of C. Deterministic for a
//! seed: the normal draws come from one PCG stream.

use nalgebra::{DMatrix, DVector, SymmetricEigen};
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};

/// Why a run stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stop {
    /// σ times the largest axis fell below the tolerance.
    TolX,
    /// The best values of recent generations and the current one all lie within the tolerance.
    TolFun,
    /// C became ill-conditioned (> 1e14) or not finite.
    Condition,
}

/// One CMA-ES run.
#[derive(Clone, Debug)]
pub struct Cma {
    n: usize,
    lambda: usize,
    mu: usize,
    weights: Vec<f64>,
    mu_eff: f64,
    c_sigma: f64,
    d_sigma: f64,
    c_c: f64,
    c_1: f64,
    c_mu: f64,
    chi_n: f64,
    mean: DVector<f64>,
    sigma: f64,
    c: DMatrix<f64>,
    b: DMatrix<f64>,
    d: DVector<f64>,
    p_sigma: DVector<f64>,
    p_c: DVector<f64>,
    generation: usize,
    asked: Vec<DVector<f64>>,
    history: Vec<f64>,
    rng: rand_pcg::Pcg64Mcg,
    tol_x: f64,
    tol_fun: f64,
}

impl Cma {
    /// A run from `mean` with step size `sigma` and population `lambda` (≥ 2).
    pub fn new(mean: &[f64], sigma: f64, lambda: usize, seed: u64) -> Cma {
        let n = mean.len().max(1);
        let lambda = lambda.max(2);
        let mu = lambda / 2;
        let raw: Vec<f64> = (1..=mu)
            .map(|i| ((lambda as f64 + 1.0) / 2.0).ln() - (i as f64).ln())
            .collect();
        let total: f64 = raw.iter().sum();
        let weights: Vec<f64> = raw.iter().map(|w| w / total).collect();
        let mu_eff = 1.0 / weights.iter().map(|w| w * w).sum::<f64>();
        let nf = n as f64;
        let c_sigma = (mu_eff + 2.0) / (nf + mu_eff + 5.0);
        let d_sigma = 1.0 + 2.0 * (((mu_eff - 1.0) / (nf + 1.0)).sqrt() - 1.0).max(0.0) + c_sigma;
        let c_c = (4.0 + mu_eff / nf) / (nf + 4.0 + 2.0 * mu_eff / nf);
        let c_1 = 2.0 / ((nf + 1.3).powi(2) + mu_eff);
        let c_mu =
            (1.0 - c_1).min(2.0 * (mu_eff - 2.0 + 1.0 / mu_eff) / ((nf + 2.0).powi(2) + mu_eff));
        let chi_n = nf.sqrt() * (1.0 - 1.0 / (4.0 * nf) + 1.0 / (21.0 * nf * nf));
        Cma {
            n,
            lambda,
            mu,
            weights,
            mu_eff,
            c_sigma,
            d_sigma,
            c_c,
            c_1,
            c_mu,
            chi_n,
            mean: DVector::from_fn(n, |i, _| mean.get(i).copied().unwrap_or(0.0)),
            sigma,
            c: DMatrix::identity(n, n),
            b: DMatrix::identity(n, n),
            d: DVector::from_element(n, 1.0),
            p_sigma: DVector::zeros(n),
            p_c: DVector::zeros(n),
            generation: 0,
            asked: Vec::new(),
            history: Vec::new(),
            rng: rand_pcg::Pcg64Mcg::seed_from_u64(seed),
            tol_x: 1e-9,
            tol_fun: 1e-12,
        }
    }

    /// The population λ.
    pub fn lambda(&self) -> usize {
        self.lambda
    }

    /// Generations told so far.
    pub fn generation(&self) -> usize {
        self.generation
    }

    /// The next generation's λ candidates x_k = m + σ·B·D·z_k, z_k ~ N(0, I).
    pub fn ask(&mut self) -> Vec<Vec<f64>> {
        self.asked = (0..self.lambda)
            .map(|_| {
                let z = DVector::from_fn(self.n, |_, _| StandardNormal.sample(&mut self.rng));
                let y = &self.b * self.d.component_mul(&z);
                &self.mean + y * self.sigma
            })
            .collect();
        self.asked
            .iter()
            .map(|x| x.iter().copied().collect())
            .collect()
    }

    /// The values of the asked candidates (lower is better; finite), in the order asked; the
    /// distribution moves. `Some` when the run should stop.
    pub fn tell(&mut self, values: &[f64]) -> Option<Stop> {
        let n = self.n as f64;
        let mut order: Vec<usize> = (0..self.lambda.min(values.len())).collect();
        order.sort_by(|&i, &j| values[i].total_cmp(&values[j]).then(i.cmp(&j)));
        let old = self.mean.clone();
        let ys: Vec<DVector<f64>> = order[..self.mu]
            .iter()
            .map(|&i| (&self.asked[i] - &old) / self.sigma)
            .collect();
        let mut y_w = DVector::zeros(self.n);
        for (w, y) in self.weights.iter().zip(&ys) {
            y_w += y * *w;
        }
        self.mean = &old + &y_w * self.sigma;
        // C^(-1/2) y_w = B D^-1 Bᵀ y_w
        let c_inv_half_y = &self.b * (self.b.transpose() * &y_w).component_div(&self.d);
        self.p_sigma = &self.p_sigma * (1.0 - self.c_sigma)
            + c_inv_half_y * (self.c_sigma * (2.0 - self.c_sigma) * self.mu_eff).sqrt();
        let g = (self.generation + 1) as f64;
        let norm_ps = self.p_sigma.norm();
        let h_sigma = norm_ps / (1.0 - (1.0 - self.c_sigma).powf(2.0 * g)).sqrt()
            < (1.4 + 2.0 / (n + 1.0)) * self.chi_n;
        let h = if h_sigma { 1.0 } else { 0.0 };
        self.p_c = &self.p_c * (1.0 - self.c_c)
            + &y_w * (h * (self.c_c * (2.0 - self.c_c) * self.mu_eff).sqrt());
        let mut rank_mu = DMatrix::zeros(self.n, self.n);
        for (w, y) in self.weights.iter().zip(&ys) {
            rank_mu += y * y.transpose() * *w;
        }
        let delta_h = (1.0 - h) * self.c_c * (2.0 - self.c_c);
        self.c = &self.c * (1.0 - self.c_1 - self.c_mu)
            + (&self.p_c * self.p_c.transpose() + &self.c * delta_h) * self.c_1
            + rank_mu * self.c_mu;
        self.sigma *= ((self.c_sigma / self.d_sigma) * (norm_ps / self.chi_n - 1.0)).exp();
        self.generation += 1;
        if let Some(&best) = order.first().map(|&i| &values[i]) {
            self.history.push(best);
        }
        // the eigendecomposition C = B D² Bᵀ (symmetrised against rounding)
        let sym = (&self.c + self.c.transpose()) * 0.5;
        if !sym.iter().all(|x| x.is_finite()) {
            return Some(Stop::Condition);
        }
        let eig = SymmetricEigen::new(sym.clone());
        self.c = sym;
        let lo = eig.eigenvalues.min();
        let hi = eig.eigenvalues.max();
        if lo.is_nan() || lo <= 0.0 || hi / lo > 1e14 {
            return Some(Stop::Condition);
        }
        self.b = eig.eigenvectors;
        self.d = eig.eigenvalues.map(f64::sqrt);
        if self.sigma * self.d.max() < self.tol_x {
            return Some(Stop::TolX);
        }
        let k = 10 + (30.0 * n / self.lambda as f64).ceil() as usize;
        if self.history.len() >= k {
            let recent = &self.history[self.history.len() - k..];
            let span = recent.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b))
                - recent.iter().fold(f64::INFINITY, |a, &b| a.min(b));
            let now = order
                .iter()
                .map(|&i| values[i])
                .fold(f64::NEG_INFINITY, f64::max)
                - values[order[0]];
            if span <= self.tol_fun && now <= self.tol_fun {
                return Some(Stop::TolFun);
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(f: impl Fn(&[f64]) -> f64, x0: &[f64], lambda: usize, gens: usize) -> (f64, Vec<f64>) {
        let mut es = Cma::new(x0, 0.5, lambda, 7);
        let mut best = (f64::INFINITY, x0.to_vec());
        for _ in 0..gens {
            let xs = es.ask();
            let v: Vec<f64> = xs.iter().map(|x| f(x)).collect();
            for (x, &y) in xs.iter().zip(&v) {
                if y < best.0 {
                    best = (y, x.clone());
                }
            }
            if es.tell(&v).is_some() {
                break;
            }
        }
        best
    }

    #[test]
    fn minimises_a_rotated_ellipsoid_and_rosenbrock() {
        // an ill-conditioned quadratic (axis ratio 1e3) in 5-D: only the covariance update
        // finds its minimum to 1e-10 in a few hundred generations
        let ellipsoid = |x: &[f64]| {
            let n = x.len() as f64;
            x.iter()
                .enumerate()
                .map(|(i, &xi)| {
                    let s: f64 = x[..=i].iter().sum::<f64>() + xi;
                    1e6f64.powf(i as f64 / (n - 1.0)) * s * s
                })
                .sum::<f64>()
        };
        let (fe, _) = run(ellipsoid, &[1.0; 5], 10, 2000);
        assert!(fe < 1e-10, "{fe}");
        let rosen = |x: &[f64]| {
            x.windows(2)
                .map(|w| 100.0 * (w[1] - w[0] * w[0]).powi(2) + (1.0 - w[0]).powi(2))
                .sum::<f64>()
        };
        let (fr, xr) = run(rosen, &[0.0; 4], 8, 3000);
        assert!(fr < 1e-10, "{fr}");
        assert!(xr.iter().all(|x| (x - 1.0).abs() < 1e-4), "{xr:?}");
    }

    #[test]
    fn one_seed_one_path() {
        let sphere = |x: &[f64]| x.iter().map(|v| v * v).sum::<f64>();
        let a = run(sphere, &[0.3, -0.2, 0.9], 6, 50);
        let b = run(sphere, &[0.3, -0.2, 0.9], 6, 50);
        assert_eq!(a, b);
    }
}
