//! Gaussian-mixture discretizer: EM with full covariances, k chosen by BIC.
//!
//! Fitting uses linfa-clustering's `GaussianMixtureModel` (EM with full covariances,
//! initialised by linfa's k-means++ k-means with a seeded RNG). Two things are added here:
//!
//! * **Several initialisations.** linfa's `n_runs` re-runs EM from the *same* initial model
//!   (the k-means initialisation happens once, before its loop), so instead each of
//!   [`GmmParams::inits`] initialisations is a separate linfa fit with its own seed, and the
//!   fit of highest training log-likelihood wins. An initialisation that fails (a component
//!   that empties, EM that does not converge) is skipped.
//! * **Log-likelihood and BIC.** linfa does not expose the log-likelihood, so the fitted
//!   parameters are copied into [`FittedGmm`], which evaluates log densities itself through
//!   a Cholesky factor of each covariance. BIC = −2·LL + p·ln N with
//!   p = (k − 1) + k·d + k·d(d + 1)/2 (lower is better).
//!
//! The data are standardised per dimension before fitting (and the parameters mapped back),
//! so linfa's absolute covariance regularisation (1e-6) is relative to each dimension's
//! spread. Components are sorted by their means (lexicographically) so that state names
//! (`c0`, `c1`, …) do not depend on the initialisation.

use linfa::prelude::*;
use linfa::DatasetBase;
use linfa_clustering::{GaussianMixtureModel, GmmInitMethod};
use linfa_linalg::cholesky::Cholesky;
use ndarray::{Array1, Array2, Array3, Axis};
use rand::Rng;
use rand_chacha03::rand_core::SeedableRng as _;
use serde::{Deserialize, Serialize};

use crate::network::sample::rng_from_seed;
use crate::prep::spec::Components;
use crate::{Error, Result};

/// Mixture hyperparameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GmmParams {
    /// Number of components (fixed, or chosen by BIC up to a maximum).
    pub components: Components,
    /// Independent initialisations per number of components (the best log-likelihood wins).
    pub inits: usize,
    /// Largest number of EM iterations of one fit.
    pub max_iter: u64,
    /// Convergence tolerance on the change of the mean log-likelihood per sample.
    pub tolerance: f64,
    /// Seed of the initialisations.
    pub seed: u64,
}

impl GmmParams {
    /// Default settings (3 initialisations, 300 iterations, tolerance 1e-5) for `components`.
    pub fn new(components: Components, seed: u64) -> Self {
        GmmParams {
            components,
            inits: 3,
            max_iter: 300,
            tolerance: 1e-5,
            seed,
        }
    }
}

/// A fitted mixture: weights, means and full covariances, with cached Cholesky factors.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FittedGmm {
    /// Mixing weights (k).
    pub weights: Array1<f64>,
    /// Means (k × d).
    pub means: Array2<f64>,
    /// Covariances (k × d × d).
    pub covariances: Array3<f64>,
    /// Lower Cholesky factors of the covariances (k × d × d).
    chol: Array3<f64>,
    /// ln det Σ_k.
    log_det: Array1<f64>,
    /// Training log-likelihood (sum over rows).
    pub log_likelihood: f64,
    /// BIC of this fit on the training rows (lower is better).
    pub bic: f64,
    /// (k, BIC) of every number of components tried (one entry for a fixed k).
    pub bic_by_k: Vec<(usize, f64)>,
}

/// Number of free parameters of a full-covariance mixture.
pub fn free_parameters(k: usize, d: usize) -> usize {
    (k - 1) + k * d + k * d * (d + 1) / 2
}

fn linfa_fit(
    z: &Array2<f64>,
    k: usize,
    seed: u64,
    p: &GmmParams,
) -> Option<(Array1<f64>, Array2<f64>, Array3<f64>)> {
    let ds = DatasetBase::from(z.clone());
    let rng = rand_chacha03::ChaCha8Rng::seed_from_u64(seed);
    let model = GaussianMixtureModel::params_with_rng(k, rng)
        .n_runs(1)
        .max_n_iterations(p.max_iter)
        .tolerance(p.tolerance)
        .init_method(GmmInitMethod::KMeans)
        .check()
        .ok()?
        .fit(&ds)
        .ok()?;
    Some((
        model.weights().clone(),
        model.means().clone(),
        model.covariances().clone(),
    ))
}

impl GmmParams {
    /// Fits the mixture on training rows `x` (N × d).
    pub fn fit(&self, x: &Array2<f64>) -> Result<FittedGmm> {
        let (n, d) = x.dim();
        if n == 0 || d == 0 {
            return Err(Error::invalid("cannot fit a mixture to an empty block"));
        }
        if self.inits == 0 {
            return Err(Error::invalid("a mixture needs at least 1 initialisation"));
        }
        let ks: Vec<usize> = match self.components {
            Components::Fixed(0) | Components::Auto { max: 0 } => {
                return Err(Error::invalid("a mixture needs at least 1 component"))
            }
            Components::Fixed(k) => vec![k],
            Components::Auto { max } => (1..=max.min(n)).collect(),
        };
        if let Components::Fixed(k) = self.components {
            if k > n {
                return Err(Error::invalid(format!("{k} components but only {n} rows")));
            }
        }
        // Standardise.
        let mean = x.mean_axis(Axis(0)).expect("n > 0");
        let sd = x
            .map_axis(Axis(0), |c| {
                let m = c.mean().unwrap_or(0.0);
                (c.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / n as f64).sqrt()
            })
            .mapv(|s| if s > 0.0 { s } else { 1.0 });
        let z = (x - &mean) / &sd;
        let mut seeds = rng_from_seed(self.seed);
        let mut best: Option<FittedGmm> = None;
        let mut bic_by_k = Vec::new();
        for &k in &ks {
            let mut best_k: Option<FittedGmm> = None;
            for _ in 0..self.inits {
                let s: u64 = seeds.random();
                let Some((w, m, c)) = linfa_fit(&z, k, s, self) else {
                    continue;
                };
                // Back to the original scale: μ = mean + sd∘μ_z, Σ = S Σ_z S.
                let means = &m * &sd + &mean;
                let mut cov = c;
                for mut ck in cov.outer_iter_mut() {
                    for a in 0..d {
                        for b in 0..d {
                            ck[[a, b]] *= sd[a] * sd[b];
                        }
                    }
                }
                let Ok(g) = FittedGmm::from_parts(w, means, cov) else {
                    continue;
                };
                let ll = g.total_log_likelihood(x);
                if !ll.is_finite() {
                    continue;
                }
                if best_k.as_ref().is_none_or(|b| ll > b.log_likelihood) {
                    let mut g = g;
                    g.log_likelihood = ll;
                    g.bic = -2.0 * ll + free_parameters(k, d) as f64 * (n as f64).ln();
                    best_k = Some(g);
                }
            }
            if let Some(g) = best_k {
                bic_by_k.push((k, g.bic));
                if best.as_ref().is_none_or(|b| g.bic < b.bic) {
                    best = Some(g);
                }
            }
        }
        let mut g = best.ok_or_else(|| {
            Error::invalid(format!(
                "the mixture could not be fitted with {} component(s): every initialisation \
                 failed (too few distinct rows for that many components?)",
                ks.iter()
                    .map(usize::to_string)
                    .collect::<Vec<_>>()
                    .join(", ")
            ))
        })?;
        g.bic_by_k = bic_by_k;
        Ok(g)
    }
}

impl FittedGmm {
    /// Builds a mixture from parameters, sorting components by mean; fails when a covariance
    /// is not positive definite.
    pub fn from_parts(
        weights: Array1<f64>,
        means: Array2<f64>,
        covariances: Array3<f64>,
    ) -> Result<FittedGmm> {
        let (k, d) = means.dim();
        if weights.len() != k || covariances.dim() != (k, d, d) {
            return Err(Error::invalid(
                "mixture parameters have inconsistent shapes",
            ));
        }
        let mut order: Vec<usize> = (0..k).collect();
        order.sort_by(|&a, &b| {
            means
                .row(a)
                .iter()
                .zip(means.row(b).iter())
                .map(|(x, y)| x.total_cmp(y))
                .find(|o| o.is_ne())
                .unwrap_or(std::cmp::Ordering::Equal)
        });
        let weights = weights.select(Axis(0), &order);
        let means = means.select(Axis(0), &order);
        let covariances = covariances.select(Axis(0), &order);
        let mut chol = Array3::zeros((k, d, d));
        let mut log_det = Array1::zeros(k);
        for c in 0..k {
            let l = covariances.index_axis(Axis(0), c).cholesky().map_err(|e| {
                Error::invalid(format!(
                    "component {c}: covariance not positive definite ({e})"
                ))
            })?;
            log_det[c] = 2.0 * l.diag().iter().map(|v| v.ln()).sum::<f64>();
            chol.index_axis_mut(Axis(0), c).assign(&l);
        }
        Ok(FittedGmm {
            weights,
            means,
            covariances,
            chol,
            log_det,
            log_likelihood: f64::NAN,
            bic: f64::NAN,
            bic_by_k: Vec::new(),
        })
    }

    /// Number of components (states).
    pub fn n_states(&self) -> usize {
        self.weights.len()
    }

    /// Number of dimensions.
    pub fn dims(&self) -> usize {
        self.means.ncols()
    }

    /// Component names `c0`, `c1`, … in state order.
    pub fn state_names(&self) -> Vec<String> {
        (0..self.n_states()).map(|c| format!("c{c}")).collect()
    }

    fn check(&self, x: &Array2<f64>) -> Result<()> {
        if x.ncols() != self.dims() {
            return Err(Error::invalid(format!(
                "the mixture has {} dimensions, the rows have {}",
                self.dims(),
                x.ncols()
            )));
        }
        Ok(())
    }

    /// `ln π_k + ln N(x | μ_k, Σ_k)` for every row and component (N × k).
    pub fn log_joint(&self, x: &Array2<f64>) -> Array2<f64> {
        let (n, d) = x.dim();
        let k = self.n_states();
        let mut out = Array2::zeros((n, k));
        let half_log_2pi = 0.5 * d as f64 * (2.0 * std::f64::consts::PI).ln();
        let mut r = vec![0.0; d];
        for c in 0..k {
            let l = self.chol.index_axis(Axis(0), c);
            let mu = self.means.row(c);
            let base = self.weights[c].ln() - half_log_2pi - 0.5 * self.log_det[c];
            for (i, row) in x.outer_iter().enumerate() {
                // Forward substitution L y = x − μ; the Mahalanobis distance is |y|².
                let mut q = 0.0;
                for a in 0..d {
                    let mut s = row[a] - mu[a];
                    for b in 0..a {
                        s -= l[[a, b]] * r[b];
                    }
                    r[a] = s / l[[a, a]];
                    q += r[a] * r[a];
                }
                out[[i, c]] = base - 0.5 * q;
            }
        }
        out
    }

    /// Sum over rows of `ln p(x)`.
    pub fn total_log_likelihood(&self, x: &Array2<f64>) -> f64 {
        self.log_joint(x)
            .outer_iter()
            .map(|row| {
                let m = row.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                m + row.iter().map(|v| (v - m).exp()).sum::<f64>().ln()
            })
            .sum()
    }

    /// Posterior responsibilities (N × k), rows summing to one.
    pub fn predict_proba(&self, x: &Array2<f64>) -> Result<Array2<f64>> {
        self.check(x)?;
        Ok(crate::prep::soft::tempered_posteriors(
            &self.log_joint(x),
            1.0,
        ))
    }

    /// The maximum-posterior component of every row.
    pub fn assign(&self, x: &Array2<f64>) -> Result<Vec<usize>> {
        self.check(x)?;
        Ok(self
            .log_joint(x)
            .outer_iter()
            .map(crate::prep::soft::argmax)
            .collect())
    }

    /// Soft weights with factor `factor` (see [`crate::prep::soft`]): tempered posteriors.
    pub fn soft(&self, x: &Array2<f64>, factor: f64) -> Result<Array2<f64>> {
        self.check(x)?;
        Ok(crate::prep::soft::tempered_posteriors(
            &self.log_joint(x),
            factor,
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::array;

    #[test]
    fn log_density_by_hand() {
        // One 2-D component N(0, diag(1, 4)) with weight 1: ln N((1, 2)) =
        // -ln(2π) - ½ ln 4 - ½ (1 + 1).
        let g = FittedGmm::from_parts(
            array![1.0],
            array![[0.0, 0.0]],
            array![[[1.0, 0.0], [0.0, 4.0]]],
        )
        .unwrap();
        let lj = g.log_joint(&array![[1.0, 2.0]]);
        let want = -(2.0 * std::f64::consts::PI).ln() - 0.5 * 4f64.ln() - 1.0;
        assert!((lj[[0, 0]] - want).abs() < 1e-12);
        // Correlated covariance [[2,1],[1,2]] at x = (1, 1): Σ⁻¹x = (1/3, 1/3), q = 2/3, det 3.
        let g = FittedGmm::from_parts(
            array![1.0],
            array![[0.0, 0.0]],
            array![[[2.0, 1.0], [1.0, 2.0]]],
        )
        .unwrap();
        let want = -(2.0 * std::f64::consts::PI).ln() - 0.5 * 3f64.ln() - 1.0 / 3.0;
        assert!((g.log_joint(&array![[1.0, 1.0]])[[0, 0]] - want).abs() < 1e-12);
        assert!(FittedGmm::from_parts(array![1.0], array![[0.0]], array![[[-1.0]]]).is_err());
    }

    #[test]
    fn components_sorted_by_mean() {
        let g = FittedGmm::from_parts(
            array![0.3, 0.7],
            array![[5.0], [-5.0]],
            array![[[1.0]], [[1.0]]],
        )
        .unwrap();
        assert_eq!(g.means.column(0).to_vec(), vec![-5.0, 5.0]);
        assert_eq!(g.weights.to_vec(), vec![0.7, 0.3]);
        assert_eq!(g.assign(&array![[-4.0], [6.0]]).unwrap(), vec![0, 1]);
    }

    #[test]
    fn parameter_count() {
        assert_eq!(free_parameters(1, 1), 2);
        assert_eq!(free_parameters(3, 2), 2 + 6 + 9);
    }
}
