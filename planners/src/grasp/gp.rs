//! The spine gripper's shear adhesion as a Gaussian process (section 3.4, eq 3.3-3.6):
//! `f_g(s) ~ GP(μ_g, κ_g)` over the state `s = [α, β, γ, λ]` (the gripper's rotations
//! about the surface's x, y and z axes, rad, and the surface's friction coefficient),
//! with the squared-exponential kernel of eq 3.4,
//! `κ_g(s_i, s_j) = σ_f² exp(−½ |s_i − s_j|² / ℓ²)`, and Gaussian observation noise σ_n².
//!
//! The text's kernel has one length scale for all four inputs, which have different
//! units: each input is standardized by its dataset's mean and spread first, and the
//! mean function is the data's mean shear (the GP models the rest). The hyperparameters
//! `(σ_f, ℓ, σ_n)` maximise the log marginal likelihood
//! `log p(y | D) = −½ yᵀ(K + σ_n² I)⁻¹ y − ½ log|K + σ_n² I| − n/2 log 2π`,
//! by gradient ascent on their logarithms from a few starts. The prediction is eq 3.5
//! (mean) and 3.6 (variance).

use nalgebra::{Cholesky, DMatrix, DVector, Dyn};

/// One measured grasp: the state `[α, β, γ, λ]` and the shear adhesion, N.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShearSample {
    pub state: [f64; 4],
    pub shear: f64,
}

/// The kernel's amplitude, length scale (in standardized inputs) and the noise, N, -, N.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Hyperparameters {
    pub sigma_f: f64,
    pub length: f64,
    pub sigma_n: f64,
}

/// A fitted GP: its training inputs (standardized), `α = (K + σ_n² I)⁻¹ (y − ȳ)` and the
/// Cholesky factor for the variances.
#[derive(Debug, Clone)]
pub struct ShearGp {
    pub hyper: Hyperparameters,
    /// Per input: its dataset mean and spread.
    pub scale: [(f64, f64); 4],
    pub mean_shear: f64,
    /// The span of each state in the data (`[α, β, γ, λ]` lows and highs).
    pub data_range: [[f64; 2]; 4],
    inputs: Vec<[f64; 4]>,
    /// The training shears less their mean.
    targets: DVector<f64>,
    alpha: DVector<f64>,
    chol: Cholesky<f64, Dyn>,
    /// Log marginal likelihood at `hyper`.
    pub log_likelihood: f64,
}

/// Why a GP could not be fitted.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GpError {
    #[error("a Gaussian process needs at least 3 samples, got {0}")]
    TooFew(usize),
    #[error("the kernel matrix is not positive definite at σ_f = {0}, ℓ = {1}, σ_n = {2}")]
    NotPositiveDefinite(f64, f64, f64),
}

fn squared_distance(a: &[f64; 4], b: &[f64; 4]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

/// The state standardized by `scale`.
fn standardize(s: &[f64; 4], scale: &[(f64, f64); 4]) -> [f64; 4] {
    std::array::from_fn(|k| (s[k] - scale[k].0) / scale[k].1)
}

/// The kernel at one set of hyperparameters: `K_f`, the Cholesky factor of
/// `K_f + σ_n² I`, `α = (K_f + σ_n² I)⁻¹ y` and the log marginal likelihood.
struct Evaluation {
    kf: DMatrix<f64>,
    chol: Cholesky<f64, Dyn>,
    alpha: DVector<f64>,
    lml: f64,
}

/// The inputs' pairwise squared distances, which no hyperparameter changes: computed
/// once a fit.
fn distances(x: &[[f64; 4]]) -> DMatrix<f64> {
    DMatrix::from_fn(x.len(), x.len(), |i, j| squared_distance(&x[i], &x[j]))
}

/// Log marginal likelihood at `h` (Rasmussen & Williams eq 5.8), `d2` the inputs'
/// [`distances`]; `None` where the kernel is not positive definite.
fn evaluate(d2: &DMatrix<f64>, y: &DVector<f64>, h: &Hyperparameters) -> Option<Evaluation> {
    let n = y.len();
    let (sf2, l2, sn2) = (h.sigma_f * h.sigma_f, h.length * h.length, h.sigma_n * h.sigma_n);
    let kf = d2.map(|d| sf2 * (-0.5 * d / l2).exp());
    let k = &kf + DMatrix::identity(n, n) * sn2;
    let chol = Cholesky::new(k)?;
    let alpha = chol.solve(y);
    let log_det: f64 = 2.0 * chol.l_dirty().diagonal().iter().take(n).map(|v| v.ln()).sum::<f64>();
    let lml = -0.5 * y.dot(&alpha) - 0.5 * log_det - 0.5 * n as f64 * (2.0 * std::f64::consts::PI).ln();
    Some(Evaluation { kf, chol, alpha, lml })
}

/// The log marginal likelihood's gradient in `(log σ_f, log ℓ, log σ_n)` at `e`, with
/// `∂/∂θ = ½ tr((ααᵀ − (K+σ_n²I)⁻¹) ∂K/∂θ)` (Rasmussen & Williams eq 5.9). It needs
/// the kernel's inverse, the costliest step of an evaluation, so the ascent asks for it
/// only at the points it moves to.
fn gradient(e: &Evaluation, d2: &DMatrix<f64>, h: &Hyperparameters) -> [f64; 3] {
    let (l2, sn2) = (h.length * h.length, h.sigma_n * h.sigma_n);
    let w = &e.alpha * e.alpha.transpose() - e.chol.inverse();
    // ∂K/∂log σ_f = 2 K_f, ∂K/∂log ℓ = K_f ∘ d²/ℓ², ∂K/∂log σ_n = 2 σ_n² I; each trace
    // `tr(W ∂K) = Σ w_ij ∂K_ij` summed in storage order.
    let signal = w.iter().zip(e.kf.iter()).fold(0.0, |acc, (w, k)| acc + w * (k * 2.0));
    let length = w.iter().zip(e.kf.iter().zip(d2.iter())).fold(0.0, |acc, (w, (k, d))| acc + w * (k * (d / l2)));
    [0.5 * signal, 0.5 * length, 0.5 * 2.0 * sn2 * w.trace()]
}

impl ShearGp {
    /// Fits the GP to `samples`, maximising the log marginal likelihood.
    pub fn fit(samples: &[ShearSample]) -> Result<ShearGp, GpError> {
        let n = samples.len();
        if n < 3 {
            return Err(GpError::TooFew(n));
        }
        let scale: [(f64, f64); 4] = std::array::from_fn(|k| {
            let mean = samples.iter().map(|s| s.state[k]).sum::<f64>() / n as f64;
            let var = samples.iter().map(|s| (s.state[k] - mean).powi(2)).sum::<f64>() / n as f64;
            (mean, if var > 0.0 { var.sqrt() } else { 1.0 })
        });
        let mean_shear = samples.iter().map(|s| s.shear).sum::<f64>() / n as f64;
        let spread = (samples.iter().map(|s| (s.shear - mean_shear).powi(2)).sum::<f64>() / n as f64).sqrt().max(1e-9);
        let inputs: Vec<[f64; 4]> = samples.iter().map(|s| standardize(&s.state, &scale)).collect();
        let y = DVector::from_iterator(n, samples.iter().map(|s| s.shear - mean_shear));
        // Starts: the signal at the data's spread, length scales short to long, the noise
        // a tenth and a hundredth of the spread.
        let mut best: Option<(f64, [f64; 3])> = None;
        let d2 = distances(&inputs);
        for (length, noise) in [(0.5, 0.1), (1.0, 0.1), (2.0, 0.1), (1.0, 0.01)] {
            let start = [spread.ln(), f64::ln(length), (noise * spread).ln()];
            if let Some((lml, theta)) = ascend(&d2, &y, start) {
                if best.is_none_or(|(b, _)| lml > b) {
                    best = Some((lml, theta));
                }
            }
        }
        let (_, theta) = best.ok_or(GpError::NotPositiveDefinite(spread, 1.0, 0.1 * spread))?;
        let hyper = Hyperparameters { sigma_f: theta[0].exp(), length: theta[1].exp(), sigma_n: theta[2].exp() };
        let Evaluation { chol, alpha, lml: log_likelihood, .. } = evaluate(&distances(&inputs), &y, &hyper).ok_or(GpError::NotPositiveDefinite(hyper.sigma_f, hyper.length, hyper.sigma_n))?;
        let data_range = super::state::data_range(samples);
        Ok(ShearGp { hyper, scale, mean_shear, data_range, inputs, targets: y, alpha, chol, log_likelihood })
    }

    /// The log marginal likelihood of the training data at other hyperparameters (the
    /// fitted ones maximise it).
    pub fn log_likelihood_at(&self, h: &Hyperparameters) -> Option<f64> {
        evaluate(&distances(&self.inputs), &self.targets, h).map(|e| e.lml)
    }

    /// The gradient of the log marginal likelihood in `(log σ_f, log ℓ, log σ_n)` at `h`.
    pub fn log_likelihood_gradient_at(&self, h: &Hyperparameters) -> Option<[f64; 3]> {
        let d2 = distances(&self.inputs);
        evaluate(&d2, &self.targets, h).map(|e| gradient(&e, &d2, h))
    }

    /// The predictive mean (eq 3.5) and variance (eq 3.6) of the shear adhesion at state
    /// `s`, N and N²: the latent function's, without the observation noise.
    pub fn predict(&self, s: &[f64; 4]) -> (f64, f64) {
        let x = standardize(s, &self.scale);
        let (sf2, l2) = (self.hyper.sigma_f.powi(2), self.hyper.length.powi(2));
        let k = DVector::from_iterator(self.inputs.len(), self.inputs.iter().map(|xi| sf2 * (-0.5 * squared_distance(&x, xi) / l2).exp()));
        let mean = self.mean_shear + k.dot(&self.alpha);
        let v = self.chol.l().solve_lower_triangular(&k).expect("a Cholesky factor is invertible");
        (mean, (sf2 - v.norm_squared()).max(0.0))
    }

    /// One grasp's actual adhesion limit, N: a draw of the posterior at `s` (mean plus σ
    /// times a standard normal from `rng`, never below zero), so that the same seed gives
    /// the same grasps.
    pub fn draw(&self, s: &[f64; 4], rng: &mut worlds::SplitMix64) -> f64 {
        let (mean, var) = self.predict(s);
        (mean + var.sqrt() * rng.normal()).max(0.0)
    }

    /// The cautious bound a planner uses: `mean − k σ`, N (never below zero).
    pub fn cautious(&self, s: &[f64; 4], k: f64) -> f64 {
        let (m, var) = self.predict(s);
        (m - k * var.sqrt()).max(0.0)
    }
}

/// Gradient ascent on `θ = (log σ_f, log ℓ, log σ_n)` from `start` with a backtracking
/// step: stops when a step gains under 1e-9 or after 300 steps. `None` if the kernel is
/// not positive definite at the start.
fn ascend(d2: &DMatrix<f64>, y: &DVector<f64>, start: [f64; 3]) -> Option<(f64, [f64; 3])> {
    let hyper = |t: &[f64; 3]| Hyperparameters { sigma_f: t[0].exp(), length: t[1].exp(), sigma_n: t[2].exp() };
    let mut theta = start;
    let first = evaluate(d2, y, &hyper(&theta))?;
    let (mut lml, mut grad) = (first.lml, gradient(&first, d2, &hyper(&theta)));
    let mut step = 0.1;
    for _ in 0..300 {
        let norm = grad.iter().map(|g| g * g).sum::<f64>().sqrt();
        if norm < 1e-9 {
            break;
        }
        let mut moved = false;
        while step > 1e-10 {
            let next: [f64; 3] = std::array::from_fn(|k| (theta[k] + step * grad[k] / norm).clamp(-12.0, 12.0));
            if let Some(e) = evaluate(d2, y, &hyper(&next)).filter(|e| e.lml > lml) {
                let gain = e.lml - lml;
                (theta, lml, grad) = (next, e.lml, gradient(&e, d2, &hyper(&next)));
                step *= 2.0;
                moved = gain > 1e-9;
                break;
            }
            step *= 0.5;
        }
        if !moved {
            break;
        }
    }
    Some((lml, theta))
}
