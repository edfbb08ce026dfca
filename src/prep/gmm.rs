//! Gaussian-mixture discretizer: EM with full covariances, k chosen by BIC.
//!
//! Initialisation uses linfa-clustering's k-means (k-means++ seeding, one run, seeded RNG):
//! its clusters give the initial responsibilities. The EM itself is written here rather than
//! taken from linfa-clustering's `GaussianMixtureModel`, because that model
//!
//! * re-runs EM from the *same* initial model for its `n_runs` (its k-means initialisation
//!   happens once, before the loop), so it cannot give several initialisations;
//! * runs a 10-restart k-means inside every fit that cannot be configured, and allocates
//!   several N × d arrays per component and iteration: a BIC sweep k = 1..6 on 3000 × 6
//!   took 0.7-1.4 s, against ~tens of ms here;
//! * does not expose the log-likelihood needed for BIC, and fails outright when EM has not
//!   converged within its iteration limit.
//!
//! Each of [`GmmParams::inits`] initialisations per k has its own seed (drawn from the
//! params' seed in a fixed order), fits are run in parallel and the best training
//! log-likelihood wins, so results do not depend on the thread count. An initialisation whose
//! component empties is skipped. BIC = −2·LL + p·ln N with p = (k − 1) + k·d + k·d(d + 1)/2
//! (lower is better).
//!
//! The data are standardised per dimension before fitting (and the parameters mapped back),
//! so the covariance regularisation (1e-6 added to the diagonal) is relative to each
//! dimension's spread. Components are sorted by their means (lexicographically) so that
//! state names (`c0`, `c1`, …) do not depend on the initialisation.

use linfa::prelude::*;
use linfa::DatasetBase;
use linfa_clustering::KMeans;
use linfa_linalg::cholesky::Cholesky;
use ndarray::{Array1, Array2, Array3, Axis};
use rand::Rng;
use rand_chacha03::rand_core::SeedableRng as _;
use rayon::prelude::*;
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
    /// Default settings for `components`: 3 initialisations, at most 200 EM iterations,
    /// tolerance 1e-3 on the mean log-likelihood per row (scikit-learn's default).
    pub fn new(components: Components, seed: u64) -> Self {
        GmmParams {
            components,
            inits: 3,
            max_iter: 200,
            tolerance: 1e-3,
            seed,
        }
    }
}

/// A fitted mixture: weights, means and full covariances, with cached Cholesky factors.
/// Files hold the weights, means and covariances (and the fit's likelihood and BIC); the
/// factors are recomputed when read, so a covariance that is not positive definite is an
/// error there.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(into = "GmmFile", try_from = "GmmFile")]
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
    /// `Auto { max }` asked for more components than the rows support: (max asked, max
    /// tried). Not stored in files.
    pub capped: Option<(usize, usize)>,
    /// `Auto(min ≥ 2, ..)` could fit no mixture of `min` or more components (every
    /// initialisation failed: too few distinct rows), so this is the one-Gaussian fit. Not
    /// stored in files.
    pub only_one_fitted: bool,
}

/// Rows a mixture needs per free parameter; `Auto { max }` tries no k with fewer.
pub const ROWS_PER_PARAMETER: usize = 5;

/// The most components `Auto` tries on `n` rows of `d` dimensions: the largest k whose
/// [`free_parameters`] are at most `n / ROWS_PER_PARAMETER` (at least 1).
pub fn max_components(n: usize, d: usize) -> usize {
    let budget = n / ROWS_PER_PARAMETER;
    let mut k = 1;
    while free_parameters(k + 1, d) <= budget {
        k += 1;
    }
    k
}

/// Bins per dimension of the equal-frequency fallback of `Auto(min ≥ 2, ..)`: `min`, when
/// one Gaussian has a BIC at least as good as the chosen mixture of `min` or more components
/// (nothing in the data favours several modes, so `min` quantile bins per dimension make
/// better-defined states than overlapping components); `None` otherwise (and for `Fixed`,
/// for `min: 1`, and when no mixture of `min` or more components could be fitted).
pub fn fallback_bins(components: &Components, g: &FittedGmm) -> Option<usize> {
    let Components::Auto { min, .. } = *components else {
        return None;
    };
    if min < 2 || g.only_one_fitted || g.n_states() < 2 {
        return None;
    }
    let one = g.bic_by_k.iter().find(|(k, _)| *k == 1)?.1;
    (one <= g.bic).then_some(min)
}

/// The stored form of a [`FittedGmm`].
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct GmmFile {
    weights: Array1<f64>,
    means: Array2<f64>,
    covariances: Array3<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    log_likelihood: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    bic: Option<f64>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    bic_by_k: Vec<(usize, f64)>,
}

impl From<FittedGmm> for GmmFile {
    fn from(g: FittedGmm) -> Self {
        GmmFile {
            weights: g.weights,
            means: g.means,
            covariances: g.covariances,
            log_likelihood: Some(g.log_likelihood).filter(|x| x.is_finite()),
            bic: Some(g.bic).filter(|x| x.is_finite()),
            bic_by_k: g.bic_by_k,
        }
    }
}

impl TryFrom<GmmFile> for FittedGmm {
    type Error = String;

    fn try_from(f: GmmFile) -> std::result::Result<Self, String> {
        if f.weights.iter().any(|w| !(w.is_finite() && *w > 0.0)) {
            return Err("mixture weights must be positive".into());
        }
        let mut g =
            FittedGmm::from_parts(f.weights, f.means, f.covariances).map_err(|e| e.to_string())?;
        g.log_likelihood = f.log_likelihood.unwrap_or(f64::NAN);
        g.bic = f.bic.unwrap_or(f64::NAN);
        g.bic_by_k = f.bic_by_k;
        Ok(g)
    }
}

/// Number of free parameters of a full-covariance mixture.
pub fn free_parameters(k: usize, d: usize) -> usize {
    (k - 1) + k * d + k * d * (d + 1) / 2
}

/// Covariance regularisation added to the diagonal (in standardised units).
const REG_COVAR: f64 = 1e-6;

/// Initial hard clusters from linfa's k-means (k-means++ seeding, one run of at most 20
/// Lloyd iterations: EM refines the result, so a rough partition is enough).
fn kmeans_labels(z: &Array2<f64>, k: usize, seed: u64) -> Option<Vec<usize>> {
    let ds = DatasetBase::from(z.clone());
    let rng = rand_chacha03::ChaCha8Rng::seed_from_u64(seed);
    let model = KMeans::params_with_rng(k, rng)
        .n_runs(1)
        .max_n_iterations(20)
        .tolerance(1e-3)
        .fit(&ds)
        .ok()?;
    Some(model.predict(z).to_vec())
}

/// Lower Cholesky factor of a small SPD matrix (row-major `d × d`), or `None`.
fn cholesky(a: &[f64], d: usize, l: &mut [f64]) -> Option<f64> {
    let mut log_det = 0.0;
    for i in 0..d {
        for j in 0..=i {
            let mut s = a[i * d + j];
            for m in 0..j {
                s -= l[i * d + m] * l[j * d + m];
            }
            if i == j {
                if s.is_nan() || s <= 0.0 || !s.is_finite() {
                    return None;
                }
                l[i * d + i] = s.sqrt();
                log_det += s.ln();
            } else {
                l[i * d + j] = s / l[j * d + j];
            }
        }
        for j in i + 1..d {
            l[i * d + j] = 0.0;
        }
    }
    Some(log_det)
}

/// EM on standardised rows `z` from hard initial labels, until the mean log-likelihood
/// changes by less than the tolerance or the iteration limit is reached. Returns weights, means and
/// covariances, or `None` when a component empties or a covariance degenerates.
#[expect(
    clippy::too_many_lines,
    reason = "not split yet (issue 31 §8): the EM loop of one initialisation"
)]
fn em(
    z: &Array2<f64>,
    k: usize,
    labels: &[usize],
    p: &GmmParams,
) -> Option<(Array1<f64>, Array2<f64>, Array3<f64>)> {
    let (n, d) = z.dim();
    let zs = z.as_standard_layout();
    let x = zs.as_slice()?;
    let mut resp = vec![0.0; n * k];
    for (i, &c) in labels.iter().enumerate() {
        resp[i * k + c] = 1.0;
    }
    let mut w = vec![0.0; k];
    let mut mu = vec![0.0; k * d];
    let mut cov = vec![0.0; k * d * d];
    let mut chol = vec![0.0; k * d * d];
    let mut base = vec![0.0; k];
    let mut y = vec![0.0; d];
    let half_log_2pi = 0.5 * d as f64 * (2.0 * std::f64::consts::PI).ln();
    let mut prev = f64::NEG_INFINITY;
    for _ in 0..p.max_iter {
        // M-step.
        w.iter_mut().for_each(|v| *v = 0.0);
        mu.iter_mut().for_each(|v| *v = 0.0);
        cov.iter_mut().for_each(|v| *v = 0.0);
        for i in 0..n {
            let row = &x[i * d..(i + 1) * d];
            for c in 0..k {
                let r = resp[i * k + c];
                w[c] += r;
                for a in 0..d {
                    mu[c * d + a] += r * row[a];
                }
            }
        }
        for c in 0..k {
            if w[c] < 1e-8 * n as f64 {
                return None;
            }
            for a in 0..d {
                mu[c * d + a] /= w[c];
            }
        }
        for i in 0..n {
            let row = &x[i * d..(i + 1) * d];
            for c in 0..k {
                let r = resp[i * k + c];
                if r == 0.0 {
                    continue;
                }
                let m = &mu[c * d..(c + 1) * d];
                for a in 0..d {
                    y[a] = row[a] - m[a];
                }
                let s = &mut cov[c * d * d..(c + 1) * d * d];
                for a in 0..d {
                    let ra = r * y[a];
                    for b in 0..=a {
                        s[a * d + b] += ra * y[b];
                    }
                }
            }
        }
        for c in 0..k {
            let s = &mut cov[c * d * d..(c + 1) * d * d];
            for a in 0..d {
                for b in 0..=a {
                    let v = s[a * d + b] / w[c] + if a == b { REG_COVAR } else { 0.0 };
                    s[a * d + b] = v;
                    s[b * d + a] = v;
                }
            }
            let log_det = cholesky(s, d, &mut chol[c * d * d..(c + 1) * d * d])?;
            base[c] = (w[c] / n as f64).ln() - half_log_2pi - 0.5 * log_det;
        }
        // E-step.
        let mut ll = 0.0;
        for i in 0..n {
            let row = &x[i * d..(i + 1) * d];
            let lr = &mut resp[i * k..(i + 1) * k];
            let mut top = f64::NEG_INFINITY;
            for c in 0..k {
                let l = &chol[c * d * d..(c + 1) * d * d];
                let m = &mu[c * d..(c + 1) * d];
                let mut q = 0.0;
                for a in 0..d {
                    let mut s = row[a] - m[a];
                    for b in 0..a {
                        s -= l[a * d + b] * y[b];
                    }
                    y[a] = s / l[a * d + a];
                    q += y[a] * y[a];
                }
                lr[c] = base[c] - 0.5 * q;
                top = top.max(lr[c]);
            }
            let mut sum = 0.0;
            for v in lr.iter_mut() {
                *v = (*v - top).exp();
                sum += *v;
            }
            for v in lr.iter_mut() {
                *v /= sum;
            }
            ll += top + sum.ln();
        }
        let mean_ll = ll / n as f64;
        if !mean_ll.is_finite() {
            return None;
        }
        if (mean_ll - prev).abs() < p.tolerance {
            break;
        }
        prev = mean_ll;
    }
    // The parameters of the last responsibilities (converged, or at the iteration limit).
    em_finish(x, n, d, k, &resp)
}

/// The M-step parameters of responsibilities `resp` (row-major n × k).
fn em_finish(
    x: &[f64],
    n: usize,
    d: usize,
    k: usize,
    resp: &[f64],
) -> Option<(Array1<f64>, Array2<f64>, Array3<f64>)> {
    let r = Array2::from_shape_vec((n, k), resp.to_vec()).ok()?;
    let z = ndarray::ArrayView2::from_shape((n, d), x).ok()?;
    let nk = r.sum_axis(Axis(0));
    if nk.iter().any(|&v| v < 1e-8 * n as f64) {
        return None;
    }
    let means = r.t().dot(&z) / nk.view().insert_axis(Axis(1));
    let mut cov = Array3::zeros((k, d, d));
    for c in 0..k {
        let diff = &z - &means.row(c);
        let wd = &diff * &r.column(c).insert_axis(Axis(1));
        let mut s = wd.t().dot(&diff) / nk[c];
        for a in 0..d {
            s[[a, a]] += REG_COVAR;
        }
        cov.index_axis_mut(Axis(0), c).assign(&s);
    }
    Some((nk / n as f64, means, cov))
}

/// The numbers of components to fit for `components` on `n` rows of `d` dimensions, the
/// smallest that may be chosen, and the cap of `Auto` by the rows ([`FittedGmm::capped`]).
#[allow(clippy::type_complexity)]
fn candidate_ks(
    components: Components,
    n: usize,
    d: usize,
) -> Result<(Vec<usize>, usize, Option<(usize, usize)>)> {
    let (ks, eligible_from): (Vec<usize>, usize) = match components {
        Components::Fixed(0) | Components::Auto { max: 0, .. } => {
            return Err(Error::bad_param("a mixture needs at least 1 component"))
        }
        Components::Auto { min: 0, .. } => {
            return Err(Error::bad_param("Auto(min: 0): at least 1 component"))
        }
        Components::Fixed(k) => (vec![k], k),
        Components::Auto { min, max } => {
            let hi = max.min(max_components(n, d));
            let lo = min.min(hi);
            // One Gaussian is always fitted: the baseline the mixtures must beat (and the
            // last resort when none of `lo..=hi` can be fitted).
            let mut ks: Vec<usize> = (lo..=hi).collect();
            if lo > 1 {
                ks.insert(0, 1);
            }
            (ks, lo)
        }
    };
    let capped = match components {
        Components::Auto { max, .. } if max > *ks.last().unwrap_or(&1) => {
            Some((max, *ks.last().unwrap_or(&1)))
        }
        _ => None,
    };
    Ok((ks, eligible_from, capped))
}

impl GmmParams {
    /// Fits the mixture on training rows `x` (N × d).
    pub fn fit(&self, x: &Array2<f64>) -> Result<FittedGmm> {
        let (n, d) = x.dim();
        if n == 0 || d == 0 {
            return Err(Error::no_data("cannot fit a mixture to an empty block"));
        }
        if self.inits == 0 {
            return Err(Error::bad_param(
                "a mixture needs at least 1 initialisation",
            ));
        }
        let (ks, eligible_from, capped) = candidate_ks(self.components, n, d)?;
        if let Components::Fixed(k) = self.components {
            if k > n {
                return Err(Error::inconsistent(format!(
                    "{k} components but only {n} rows"
                )));
            }
        }
        // Standardise.
        let mean = x
            .mean_axis(Axis(0))
            .ok_or_else(|| Error::no_data("cannot fit a mixture to an empty block"))?;
        let sd = x
            .map_axis(Axis(0), |c| {
                let m = c.mean().unwrap_or(0.0);
                (c.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / n as f64).sqrt()
            })
            .mapv(|s| if s > 0.0 { s } else { 1.0 });
        let z = (x - &mean) / &sd;
        let mut seeds = rng_from_seed(self.seed);
        let jobs: Vec<(usize, u64)> = ks
            .iter()
            .flat_map(|&k| (0..self.inits).map(move |_| k))
            .map(|k| (k, seeds.random::<u64>()))
            .collect();
        let fits: Vec<Option<FittedGmm>> = jobs
            .par_iter()
            .map(|&(k, s)| {
                let labels = kmeans_labels(&z, k, s)?;
                let (w, m, c) = em(&z, k, &labels, self)?;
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
                let mut g = FittedGmm::from_parts(w, means, cov).ok()?;
                let ll = g.total_log_likelihood(x);
                if !ll.is_finite() {
                    return None;
                }
                g.log_likelihood = ll;
                g.bic = -2.0 * ll + free_parameters(k, d) as f64 * (n as f64).ln();
                Some(g)
            })
            .collect();
        let mut best: Option<FittedGmm> = None;
        let mut one: Option<FittedGmm> = None;
        let mut bic_by_k = Vec::new();
        for &k in &ks {
            let best_k = jobs
                .iter()
                .zip(&fits)
                .filter(|((kk, _), _)| *kk == k)
                .filter_map(|(_, g)| g.as_ref())
                .fold(None::<&FittedGmm>, |b, g| match b {
                    Some(b) if b.log_likelihood >= g.log_likelihood => Some(b),
                    _ => Some(g),
                });
            if let Some(g) = best_k {
                bic_by_k.push((k, g.bic));
                if k == 1 {
                    one = Some(g.clone());
                }
                if k >= eligible_from && best.as_ref().is_none_or(|b| g.bic < b.bic) {
                    best = Some(g.clone());
                }
            }
        }
        let none_fitted = best.is_none();
        let mut g = best.or(one).ok_or_else(|| {
            Error::inconsistent(format!(
                "the mixture could not be fitted with {} component(s): every initialisation \
                 failed (too few distinct rows for that many components?)",
                ks.iter()
                    .map(usize::to_string)
                    .collect::<Vec<_>>()
                    .join(", ")
            ))
        })?;
        g.only_one_fitted = none_fitted;
        g.bic_by_k = bic_by_k;
        g.capped = capped;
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
            return Err(Error::inconsistent(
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
                Error::inconsistent(format!(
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
            capped: None,
            only_one_fitted: false,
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
            return Err(Error::inconsistent(format!(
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

    /// The mixture's overall covariance `Σ_k w_k (Σ_k + μ_k μ_kᵀ) − μ̄ μ̄ᵀ` (μ̄ = Σ_k w_k μ_k):
    /// the covariance of the training rows the mixture describes, one metric for all
    /// components.
    pub fn pooled_covariance(&self) -> Array2<f64> {
        let d = self.dims();
        let w = &self.weights;
        let mean = self.means.t().dot(w);
        let mut s = Array2::zeros((d, d));
        for c in 0..self.n_states() {
            let m = self.means.row(c);
            for a in 0..d {
                for b in 0..d {
                    s[[a, b]] += w[c] * (self.covariances[[c, a, b]] + m[a] * m[b]);
                }
            }
        }
        for a in 0..d {
            for b in 0..d {
                s[[a, b]] -= mean[a] * mean[b];
            }
        }
        s
    }

    /// `−½ d²(x, μ_k)` for every row and component, `d` the Mahalanobis distance under the
    /// [`FittedGmm::pooled_covariance`]: the scores of the rule for rows outside the training
    /// range (the component whose mean is nearest wins, whatever its spread).
    pub fn nearest_mean_scores(&self, x: &Array2<f64>) -> Array2<f64> {
        let (n, d) = x.dim();
        let k = self.n_states();
        let mut pooled = self.pooled_covariance();
        // A degenerate spread (one component on constant data) still needs a metric.
        for a in 0..d {
            pooled[[a, a]] += 1e-12 * (1.0 + pooled[[a, a]].abs());
        }
        let l = pooled.cholesky().unwrap_or_else(|_| Array2::eye(d));
        let mut out = Array2::zeros((n, k));
        let mut r = vec![0.0; d];
        for c in 0..k {
            let mu = self.means.row(c);
            for (i, row) in x.outer_iter().enumerate() {
                let mut q = 0.0;
                for a in 0..d {
                    let mut s = row[a] - mu[a];
                    for b in 0..a {
                        s -= l[[a, b]] * r[b];
                    }
                    r[a] = s / l[[a, a]];
                    q += r[a] * r[a];
                }
                out[[i, c]] = -0.5 * q;
            }
        }
        out
    }

    /// The rows' scores: [`FittedGmm::log_joint`], except that rows outside `range` (the
    /// training `[min, max]` of each dimension; ignored when its length is not the
    /// dimension count) get [`FittedGmm::nearest_mean_scores`].
    fn ranged_scores(&self, x: &Array2<f64>, range: &[[f64; 2]]) -> Array2<f64> {
        let mut lj = self.log_joint(x);
        if range.len() != self.dims() {
            return lj;
        }
        let outside: Vec<usize> = x
            .outer_iter()
            .enumerate()
            .filter(|(_, row)| {
                row.iter()
                    .zip(range)
                    .any(|(&v, &[lo, hi])| v < lo || v > hi)
            })
            .map(|(i, _)| i)
            .collect();
        if outside.is_empty() {
            return lj;
        }
        let sub = x.select(Axis(0), &outside);
        let near = self.nearest_mean_scores(&sub);
        for (j, &i) in outside.iter().enumerate() {
            lj.row_mut(i).assign(&near.row(j));
        }
        lj
    }

    /// [`FittedGmm::assign`] for new rows: a row outside the training `range` goes to the
    /// component whose mean is nearest in Mahalanobis distance under the pooled covariance
    /// (a wide component would otherwise win far out on either side).
    pub fn assign_ranged(&self, x: &Array2<f64>, range: &[[f64; 2]]) -> Result<Vec<usize>> {
        self.check(x)?;
        Ok(self
            .ranged_scores(x, range)
            .outer_iter()
            .map(crate::prep::soft::argmax)
            .collect())
    }

    /// [`FittedGmm::soft`] for new rows: rows outside the training `range` are spread over
    /// the nearest-mean scores (tempered by `factor`; one-hot on the nearest mean at 0).
    pub fn soft_ranged(
        &self,
        x: &Array2<f64>,
        range: &[[f64; 2]],
        factor: f64,
    ) -> Result<Array2<f64>> {
        self.check(x)?;
        Ok(crate::prep::soft::tempered_posteriors(
            &self.ranged_scores(x, range),
            factor,
        ))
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
    fn too_few_distinct_rows_is_an_error() {
        let x = array![[1.0, 2.0], [1.0, 2.0], [1.0, 2.0], [1.0, 2.0]];
        let e = GmmParams::new(Components::Fixed(2), 0).fit(&x).unwrap_err();
        assert_eq!(e.kind(), crate::ErrorKind::Inconsistent, "{e}");
        assert!(e.to_string().contains("could not be fitted"), "{e}");
        // One component always works, and Auto falls back to the k that fit.
        let g = GmmParams::new(Components::auto(3), 0).fit(&x).unwrap();
        assert_eq!(g.n_states(), 1);
        assert_eq!(g.bic_by_k.len(), 1);
        assert!(GmmParams::new(Components::Fixed(5), 0).fit(&x).is_err());
    }

    #[test]
    fn auto_is_capped_by_the_rows_and_says_so() {
        // 100 rows of 1 dimension: 20 parameters at 5 rows each; k components have 3k - 1.
        assert_eq!(max_components(100, 1), 7);
        assert_eq!(max_components(1000, 2), 33);
        assert_eq!(max_components(3, 4), 1);
        let x = Array2::from_shape_fn((100, 1), |(i, _)| (i % 10) as f64 + (i as f64) * 1e-3);
        let g = GmmParams::new(Components::auto(50), 0).fit(&x).unwrap();
        assert_eq!(g.capped, Some((50, 7)));
        assert!(g.bic_by_k.iter().all(|&(k, _)| k <= 7), "{:?}", g.bic_by_k);
        let g = GmmParams::new(Components::auto(3), 0).fit(&x).unwrap();
        assert_eq!(g.capped, None);
        assert_eq!(g.bic_by_k.len(), 3);
    }

    #[test]
    fn one_dimension_two_components() {
        // Two tight clusters at 0 and 10 (values ±0.5): means and weights are exact.
        let x = Array2::from_shape_vec((6, 1), vec![-0.5, 0.5, 0.0, 9.5, 10.5, 10.0]).unwrap();
        let g = GmmParams::new(Components::Fixed(2), 1).fit(&x).unwrap();
        assert!((g.means[[0, 0]] - 0.0).abs() < 1e-9 && (g.means[[1, 0]] - 10.0).abs() < 1e-9);
        assert!((g.weights[0] - 0.5).abs() < 1e-9);
        // Variance 1/6 per cluster (plus the tiny regularisation, in standardised units).
        assert!((g.covariances[[0, 0, 0]] - 1.0 / 6.0).abs() < 1e-4);
        assert_eq!(g.assign(&x).unwrap(), vec![0, 0, 0, 1, 1, 1]);
        let p = g.predict_proba(&array![[5.0]]).unwrap();
        assert!((p[[0, 0]] - 0.5).abs() < 1e-9);
    }

    /// 200 rows of one Gaussian (its quantiles at (i + ½)/N): nothing favours two modes.
    fn unimodal() -> Array2<f64> {
        let n = 200;
        Array2::from_shape_fn((n, 1), |(i, _)| {
            // Acklam-free probit: the logistic quantile is close enough to a bell here.
            let p = (i as f64 + 0.5) / n as f64;
            (p / (1.0 - p)).ln()
        })
    }

    #[test]
    fn auto_chooses_two_or_more_unless_min_is_one() {
        use crate::prep::spec::Discretize;
        use crate::prep::FittedDiscretizer;
        let x = unimodal();
        // min: 1 is the old behaviour: BIC prefers one component here.
        let one = GmmParams::new(Components::Auto { min: 1, max: 3 }, 4)
            .fit(&x)
            .unwrap();
        assert_eq!(one.n_states(), 1, "{:?}", one.bic_by_k);
        // The default min 2: the best of k = 2, 3 is chosen, and k = 1 is still fitted
        // (the baseline), with the same BIC as in the min: 1 sweep.
        let two = GmmParams::new(Components::auto(3), 4).fit(&x).unwrap();
        assert!(two.n_states() >= 2);
        let ks: Vec<usize> = two.bic_by_k.iter().map(|&(k, _)| k).collect();
        assert_eq!(ks, [1, 2, 3]);
        assert_eq!(two.bic_by_k[0], one.bic_by_k[0]);
        // One Gaussian is better by BIC: the discretizer falls back to 2 quantile bins.
        assert_eq!(fallback_bins(&Components::auto(3), &two), Some(2));
        let spec = Discretize::Gmm {
            components: Components::auto(3),
        };
        let (d, notes) = FittedDiscretizer::fit_noted(&spec, &x, 4).unwrap();
        assert_eq!(notes.fallback, Some(2));
        let FittedDiscretizer::Grid(g) = &d else {
            panic!("not the fallback grid: {d:?}")
        };
        // Equal frequency: the boundary is the median (0 by symmetry), 100 rows each side.
        assert!(g.boundaries[0][0].abs() < 1e-12, "{:?}", g.boundaries);
        let codes = d.assign(&x).unwrap();
        assert_eq!(codes.iter().filter(|&&c| c == 0).count(), 100);
        // Two clear modes: the mixture stays, no fallback.
        let mut bi = Array2::zeros((200, 1));
        for i in 0..200 {
            bi[[i, 0]] = x[[i % 100 * 2, 0]] * 0.3 + if i < 100 { 0.0 } else { 20.0 };
        }
        let (d, notes) = FittedDiscretizer::fit_noted(&spec, &bi, 4).unwrap();
        assert_eq!(notes.fallback, None);
        assert!(matches!(d, FittedDiscretizer::Gmm(_)) && d.n_states() >= 2);
        // Fixed never falls back.
        let f = GmmParams::new(Components::Fixed(2), 4).fit(&x).unwrap();
        assert_eq!(fallback_bins(&Components::Fixed(2), &f), None);
    }

    #[test]
    fn constant_rows_leave_one_gaussian_and_say_so() {
        let x = Array2::from_elem((50, 1), 3.0);
        let g = GmmParams::new(Components::auto(3), 0).fit(&x).unwrap();
        assert_eq!(g.n_states(), 1);
        assert!(g.only_one_fitted);
        assert_eq!(fallback_bins(&Components::auto(3), &g), None);
    }

    /// Proline-like: a narrow component N(500, 50²) and a wide one N(1000, 400²), equal
    /// weights, fitted on [200, 2500].
    fn proline() -> FittedGmm {
        FittedGmm::from_parts(
            array![0.5, 0.5],
            array![[500.0], [1000.0]],
            array![[[2500.0]], [[160_000.0]]],
        )
        .unwrap()
    }

    #[test]
    fn far_below_the_range_goes_to_the_nearest_mean_not_the_widest_component() {
        let g = proline();
        let range = [[200.0, 2500.0]];
        let low = array![[-2000.0]];
        // By density the wide component wins: ln N(-2000 | 500, 50²) has -(2500/50)²/2 =
        // -1250; the wide one -(3000/400)²/2 - ln 8 ≈ -30.2.
        assert_eq!(g.assign(&low).unwrap(), vec![1]);
        // The rule for rows outside the range: the nearest mean (500) under the pooled
        // covariance 0.5(2500 + 500²) + 0.5(160000 + 1000²) - 750² = 143750.
        let pooled = g.pooled_covariance();
        assert!((pooled[[0, 0]] - 143_750.0).abs() < 1e-6, "{pooled}");
        assert_eq!(g.assign_ranged(&low, &range).unwrap(), vec![0]);
        let sc = g.nearest_mean_scores(&low);
        assert!((sc[[0, 0]] - (-0.5 * 2500.0f64.powi(2) / 143_750.0)).abs() < 1e-9);
        assert!((sc[[0, 1]] - (-0.5 * 3000.0f64.powi(2) / 143_750.0)).abs() < 1e-9);
        // Above the range the nearest mean is the wide one's; inside it nothing changes.
        let rows = array![[4000.0], [560.0], [1900.0], [-2000.0]];
        let by_range = g.assign_ranged(&rows, &range).unwrap();
        assert_eq!(by_range, vec![1, 0, 1, 0]);
        assert_eq!(g.assign(&rows).unwrap()[..3], by_range[..3]);
        // Hard soft weights follow the same rule; without a stored range, the old one.
        let w = g.soft_ranged(&low, &range, 0.0).unwrap();
        assert_eq!(w.row(0).to_vec(), vec![1.0, 0.0]);
        assert_eq!(g.assign_ranged(&low, &[]).unwrap(), vec![1]);
    }

    #[test]
    fn parameter_count() {
        assert_eq!(free_parameters(1, 1), 2);
        assert_eq!(free_parameters(3, 2), 2 + 6 + 9);
    }
}
