//! Local scores for conditional linear Gaussian (CLG) nodes and for discrete nodes with
//! continuous parents (the conditional Gaussian score), natural log, higher is better.
//!
//! A pure module: it scores one family from columns handed to it and knows nothing of the
//! [`Dataset`](crate::data::dataset::Dataset), the [`Scorer`](crate::score::Scorer) or the
//! learners (issue 26 wires it in later).
//!
//! # Continuous child: the CLG score
//!
//! A continuous child `Y` of `d ≥ 1` dimensions (a PCA-reduced feature, say), discrete parents
//! `D` and `p` continuous parents `X`. For every configuration `c` of `D` that occurs in the
//! data (`n_c` rows), `Y` is regressed on `X` with an intercept by least squares (one
//! multivariate regression: the same design for every dimension of `Y`), and
//! `Σ̂_c = R_cᵀR_c / n_c` is the maximum-likelihood residual covariance (`R_c` the `n_c × d`
//! residuals). With the MLE plugged in, the Gaussian log-likelihood of the configuration is
//!
//! ```text
//! LL_c = −n_c/2 · (d ln 2π + ln det Σ̂_c + d)
//! LL   = Σ_c LL_c
//! k    = C_obs · (d (p + 1) + d (d + 1) / 2)      (C_obs: configurations that occur)
//! BIC  = LL − c_pen · k/2 · ln N,   AIC = LL − c_pen · k,   LogLik = LL
//! ```
//!
//! (`c_pen` is [`GaussianOptions::penalty_discount`], 1 by default; `N` the rows scored).
//! This is Lauritzen's (1992) CLG local distribution; with one dimension it is the textbook
//! regression likelihood (e.g. Scutari & Denis, *Bayesian Networks with Examples in R*,
//! §2.5.2). Without discrete parents and with `d = 1` the MLE score is score-equivalent on
//! all-continuous data (Markov-equivalent DAGs score the same; the tests check it).
//!
//! ## bnlearn's `bic-g`, `loglik-g` and `bic-cg` (R package bnlearn, `src/scores/
//! gaussian.loglikelihood.c`, `cg.loglikelihood.c`, `src/math/least.squares.c`)
//!
//! bnlearn does **not** use the MLE variance. Its node log-likelihood is
//! `Σ_rows dnorm(y, fitted, s, log = TRUE)` with the *unbiased* residual standard deviation
//! `s² = SSE / (n − p − 1)` (`c_sd` divides by the number of rows less the coefficients,
//! intercept included; `sqrt(sse / (nrow − 2))` in `c_ols1`, and so on), which equals
//! `−n/2 · ln(2π s²) − (n − p − 1)/2`, below the MLE value by
//! `n/2 · ln(n / (n − p − 1)) − (p + 1)/2 ≥ 0`. Its parameter count is the same as ours for
//! one dimension: `p + 2` (intercept, `p` coefficients, one standard deviation); for a CLG
//! node (`bic-cg`) it is `q · (p + 2)` with `q` the number of *declared* configurations of
//! the discrete parents (`c_fast_config` returns the product of their levels), not the
//! observed ones. Singular fits (`s` below `MACHINE_TOL = √ε ≈ 1.5e-8`, or `n_c ≤ p + 1`)
//! make its whole node score `−∞`; a discrete node with a continuous parent is `−∞` too
//! (bnlearn does not allow that arc). The gap depends only on `n` and the number of parents,
//! and Markov-equivalent DAGs have the same multiset of parent counts (covered arc reversals
//! swap two of them), so bnlearn's `bic-g` is score-equivalent as well (a test checks both).
//! bnlab's score is the MLE one the CLG theory prescribes and that the brief of issue 26
//! asks for, and [`bnlearn_local_score`] computes bnlearn's value for `d = 1`, for checks
//! against R.
//!
//! # Discrete child: the conditional Gaussian (CG) score
//!
//! Andrews, Ramsey & Cooper (2018), "Scoring Bayesian networks of mixed variables",
//! Int. J. Data Sci. Anal. 6, 3–18; Tetrad's `ConditionalGaussianLikelihood` and
//! `ConditionalGaussianScore`. For a set `A` of discrete and `C` of `p` continuous variables,
//! assumed jointly conditional Gaussian (`C | A` multivariate normal per cell of `A`):
//!
//! ```text
//! ℓ(A, C) = Σ_j [ n_j ln(n_j / N) − n_j/2 · (p ln 2π + ln det Σ̂_j + p) ]     (cells j of A)
//! dof(A, C) = f(A) · h(p) + f(A) − 1,   h(p) = p + p (p + 1) / 2,  f(A) = Π cardinalities
//! ```
//!
//! The local score of a discrete child `X` (`r` states) with discrete parents `D` (`q`
//! declared configurations) and continuous parents `C` is the log-likelihood of
//! `P(X, C | D) / P(C | D)`:
//!
//! ```text
//! LL = ℓ({X} ∪ D, C) − ℓ(D, C)
//!    = Σ_{x,d} n_xd ln(n_xd / n_d)  +  Σ_{x,d} G(C | x, d) − Σ_d G(C | d)
//! k  = dof({X} ∪ D, C) − dof(D, C) = (r − 1) · q · (h(p) + 1)
//! ```
//!
//! with `G` the MLE Gaussian term above. Without continuous parents `G` vanishes and `k =
//! (r − 1) q`: the ordinary discrete BIC of `X | D` ([`crate::score::local`]; a test checks
//! equality). A pair `D — Y` is score-equivalent too: `D → Y` and `Y → D` both have
//! `LL = ℓ(D, Y)` and `3 (r − 1) + 2` parameters when every state of `D` occurs.
//!
//! Tetrad counts the parameters as above (`dof` with the declared `f(A)`) but differs from
//! this module in four ways (read in `cmu-phil/tetrad`, `tetrad-lib/.../search/score/`):
//! (1) its score is `2 LL − c · k · ln N` (twice ours, with a *penalty discount* `c`, 2 by
//! default in its manual; our `penalty_discount` is that `c`); (2) `likelihoodJoint` uses
//! the *unbiased* (`n − 1`) covariance inside the Gaussian terms (its newer likelihood-ratio
//! test switched to the MLE); (3) cells with fewer than `minSampleSizePerCell` rows (default
//! 4), or fewer than `p`, are dropped and the multinomial is renormalised over the rows kept,
//! and a covariance with `|det| < 1e-12` makes the score `−∞`; (4) optionally (`discretize`)
//! it replaces continuous parents of a discrete child by equal-frequency bins. It also drops
//! rows with missing values, where bnlab refuses them. bnlab keeps every row (so every parent
//! set of a child is scored on the same rows) and uses the ridge rule below instead.
//!
//! The CG score is exact only for conditional Gaussian data: the continuous parents of a
//! discrete child must be Gaussian given the child and its discrete parents. On other data
//! (a discrete child drawn from a threshold of a continuous parent, say) the Gaussian terms
//! are misspecified and extra continuous parents can score better than the true set.
//!
//! Parameter counts: the CLG count uses the configurations that occur, as issue 26's brief
//! defines it; the CG count of a discrete child uses the declared `q`, as the paper, Tetrad
//! and bnlab's discrete BIC do (so the two agree without continuous parents). A pair
//! `D → Y` / `Y → D` is equivalent when every state of `D` occurs.
//!
//! # Degenerate data: the ridge rule
//!
//! - **Aliased regressors.** While factoring the centred cross-product matrix of the continuous
//!   parents of a configuration, a parent that is constant there (centred sum of squares at
//!   rounding level) or whose residual sum of squares given the earlier parents is below
//!   `1e-10` of its own is dropped from that configuration's regression (as R's `lm` gives it
//!   an `NA` coefficient). The fitted values are then still the least-squares projection, so
//!   nothing changes for full-rank data; the parameter count stays the nominal one.
//! - **Singular residual covariance** (too few rows: `n_c ≤ p + d`; a child constant in a
//!   configuration; collinear child dimensions). Let `v_j` be the MLE variance of child
//!   dimension `j` over *all* rows scored (1 if that is 0). If some pivot of the Cholesky
//!   factorisation of `Σ̂_c` (the residual variance of dimension `j` given the earlier ones) is
//!   at most `λ · v_j`, with `λ` = [`GaussianOptions::ridge`] (default `1e-6`), the
//!   configuration is scored with `Σ̃_c = Σ̂_c + λ · diag(v)` and its exact log-likelihood at
//!   that covariance, `−n_c/2 · (d ln 2π + ln det Σ̃_c + tr(Σ̃_c⁻¹ Σ̂_c))`. The configuration is
//!   counted in [`GaussianLocal::ridged`]. The same rule, with `v` the variances of the
//!   continuous parents, applies to the Gaussian terms of the CG score. The score stays
//!   finite, and the same for every parent set of a child whose data are all constant. The
//!   ridge bounds, but does not remove, the reward of a near-perfect fit: a ridged row scores
//!   at most about `d/2 · ln(1/λ)` (≈ 6.9 nats per dimension at `λ = 1e-6`) above a row of a
//!   fit whose residual variance is the overall one, so parent sets that leave configurations
//!   with very few rows can still be favoured; callers can watch `ridged` (bnlearn makes such
//!   families `−∞`, Tetrad drops their cells).
//! - **Invalid input** is an error, never a panic: non-finite values (NaN, ±∞) name the column
//!   and row, columns of different lengths, codes outside their cardinality, a child without
//!   dimensions, no rows, a non-positive ridge or negative penalty discount. Values so large
//!   that their squares overflow `f64` give a log-likelihood of `−∞` (flagged as ridged).

use crate::score::moments::{Column, Filled, GroupMoments};
use crate::score::sum::OrderFreeSum;
use crate::{Error, Result};

/// `ln 2π`.
const LN_2PI: f64 = 1.837_877_066_409_345_5;
/// A continuous parent whose residual sum of squares, given the parents before it in a
/// configuration, is at most this fraction of its own centred sum of squares is dropped from
/// that configuration's regression (collinear parents).
const ALIAS_TOL: f64 = 1e-10;
/// bnlearn's `MACHINE_TOL` (`sqrt(DBL_EPSILON)`): a residual standard deviation below it makes
/// bnlearn's node score `−∞`.
const BNLEARN_MACHINE_TOL: f64 = 1.490_116_119_384_765_6e-8;

/// The ridge `λ` of [`GaussianOptions::default`].
pub const DEFAULT_RIDGE: f64 = 1e-6;

/// Which Gaussian local score: the penalised likelihoods of the module doc.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum GaussianScoreKind {
    /// Maximised log-likelihood, no penalty.
    LogLik,
    /// `LL − c_pen · k/2 · ln N`.
    Bic,
    /// `LL − c_pen · k`.
    Aic,
}

impl GaussianScoreKind {
    /// Short name: `ll`, `bic` or `aic`.
    pub fn name(&self) -> &'static str {
        match self {
            GaussianScoreKind::LogLik => "ll",
            GaussianScoreKind::Bic => "bic",
            GaussianScoreKind::Aic => "aic",
        }
    }
}

pub use crate::score::moments::Discrete;

/// Settings of the Gaussian scores.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GaussianOptions {
    /// The ridge `λ > 0` of the module doc's singular-covariance rule, relative to each
    /// dimension's overall variance.
    pub ridge: f64,
    /// The penalty multiplier `c_pen ≥ 0` of BIC and AIC (Tetrad's *penalty discount*); 1 is
    /// the plain BIC / AIC.
    pub penalty_discount: f64,
}

impl Default for GaussianOptions {
    fn default() -> Self {
        GaussianOptions {
            ridge: DEFAULT_RIDGE,
            penalty_discount: 1.0,
        }
    }
}

/// A local score with what it was made of.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GaussianLocal {
    /// The score of the kind asked for.
    pub score: f64,
    /// The (maximised, or ridged where flagged) log-likelihood `LL`.
    pub log_lik: f64,
    /// The parameter count `k` of the penalty.
    pub params: f64,
    /// Rows scored (`N`).
    pub rows: usize,
    /// Configurations that occur: of the discrete parents for a continuous child, of the child
    /// and its discrete parents (the cells) for a discrete child.
    pub configs: usize,
    /// Configurations (cells, for a discrete child: those of both Gaussian terms) scored with
    /// the ridge because their covariance was singular or nearly so; 0 on well-posed data.
    pub ridged: usize,
}

/// The CLG parameter count `configs · (d (p + 1) + d (d + 1) / 2)`: per configuration, `d`
/// intercepts, `d · p` coefficients and the `d (d + 1) / 2` entries of a covariance.
pub fn clg_params(d: usize, p: usize, configs: usize) -> f64 {
    let (d, p) = (d as f64, p as f64);
    configs as f64 * (d * (p + 1.0) + d * (d + 1.0) / 2.0)
}

/// The CG parameter count of a discrete child, `(r − 1) · q · (h(p) + 1)` with
/// `h(p) = p + p (p + 1) / 2` (Andrews et al. 2018: `dof({X} ∪ D, C) − dof(D, C)`).
pub fn cg_discrete_params(r: usize, q: f64, p: usize) -> f64 {
    let pf = p as f64;
    let h = pf + pf * (pf + 1.0) / 2.0;
    (r as f64 - 1.0) * q * (h + 1.0)
}

/// The CLG local score of a continuous child of `child.len()` dimensions (one column each)
/// given discrete parents and continuous parents (one column each), as in the module doc.
///
/// Every column must have the same number of rows and only finite values; the score does not
/// depend on the order of the rows or of the parents (up to rounding).
pub fn clg_local_score(
    kind: GaussianScoreKind,
    child: &[&[f64]],
    discrete: &[Discrete<'_>],
    continuous: &[&[f64]],
    opts: &GaussianOptions,
) -> Result<GaussianLocal> {
    check_options(opts)?;
    if child.is_empty() {
        return Err(Error::inconsistent(
            "a continuous child needs at least one dimension (column)",
        ));
    }
    let n = check_columns(child, discrete, continuous)?;
    let scale: Vec<f64> = child.iter().map(|c| overall_variance(c)).collect();
    let moments = GroupMoments::new(n, discrete)?;
    let d = child.len();
    let y: Vec<Column<'_>> = child
        .iter()
        .enumerate()
        .map(|(i, c)| Column {
            id: i as u64,
            values: c,
        })
        .collect();
    let x: Vec<Column<'_>> = continuous
        .iter()
        .enumerate()
        .map(|(j, c)| Column {
            id: (d + j) as u64,
            values: c,
        })
        .collect();
    let cols: Vec<Column<'_>> = y.iter().chain(&x).copied().collect();
    let filled = moments.fill(&cols, false);
    Ok(clg_from_moments(kind, &moments, &filled, d, &scale, opts))
}

/// [`clg_local_score`] from the moments of a family grouped by the configurations of its
/// discrete parents: `filled` is [`GroupMoments::fill`] of the child's `d` columns followed by
/// the continuous parents' `p` columns, `scale` the overall variances of the child's columns
/// (`overall_variance`). The same bits as [`clg_local_score`] on the same columns (the
/// statistics are the same sums; `opts` must be valid).
pub fn clg_from_moments(
    kind: GaussianScoreKind,
    moments: &GroupMoments,
    filled: &Filled,
    d: usize,
    scale: &[f64],
    opts: &GaussianOptions,
) -> GaussianLocal {
    let p = filled.k - d;
    let mut ll = OrderFreeSum::new();
    let mut ridged = 0;
    for (g, &nc) in moments.counts().iter().enumerate() {
        let e = residual_scatter_from(filled, g, d, p, nc);
        let (l, r) = gaussian_ll(&e, nc, d, scale, opts.ridge);
        ll.add(l);
        ridged += r as usize;
    }
    let n = moments.rows();
    let configs = moments.counts().len();
    let params = clg_params(d, p, configs);
    let log_lik = ll.value();
    GaussianLocal {
        score: penalise(kind, log_lik, params, n, opts.penalty_discount),
        log_lik,
        params,
        rows: n,
        configs,
        ridged,
    }
}

/// The conditional Gaussian local score (Andrews, Ramsey & Cooper 2018) of a discrete child
/// given discrete parents and continuous parents, as in the module doc. Without continuous
/// parents it is the ordinary discrete score of `child | discrete` (LL, BIC or AIC).
pub fn cg_discrete_local_score(
    kind: GaussianScoreKind,
    child: Discrete<'_>,
    discrete: &[Discrete<'_>],
    continuous: &[&[f64]],
    opts: &GaussianOptions,
) -> Result<GaussianLocal> {
    check_options(opts)?;
    let mut all = Vec::with_capacity(discrete.len() + 1);
    all.extend_from_slice(discrete);
    all.push(child);
    let n = check_columns(&[], &all, continuous)?;
    // Cells of D (the denominator) and of (D, X) (the numerator).
    let by_d = GroupMoments::new(n, discrete)?;
    let by_dx = GroupMoments::new(n, &all)?;
    let scale: Vec<f64> = continuous.iter().map(|c| overall_variance(c)).collect();
    let cols: Vec<Column<'_>> = continuous
        .iter()
        .enumerate()
        .map(|(j, c)| Column {
            id: j as u64,
            values: c,
        })
        .collect();
    let q: f64 = discrete.iter().map(|c| c.cardinality as f64).product();
    let stride: u64 = discrete.iter().map(|c| c.cardinality as u64).product();
    let (fill_d, fill_dx) = if cols.is_empty() {
        (None, None)
    } else {
        (
            Some(by_d.fill(&cols, false)),
            Some(by_dx.fill(&cols, false)),
        )
    };
    Ok(cg_discrete_from_moments(
        kind,
        child.cardinality as usize,
        q,
        stride,
        (&by_d, fill_d.as_ref()),
        (&by_dx, fill_dx.as_ref()),
        &scale,
        opts,
    ))
}

/// [`cg_discrete_local_score`] from the moments of the continuous parents' columns grouped by
/// the configurations of the discrete parents (`by_d`, `q` declared configurations, keys
/// below `stride`; `fill_d` its [`GroupMoments::fill`] of the columns) and of the discrete
/// parents and the child (`by_dx`, the child last, so key `d + stride · x`; `fill_dx`), with
/// `scale` the overall variances of the columns. Without continuous parents the fills are
/// `None`. The same bits as [`cg_discrete_local_score`] on the same columns.
#[allow(clippy::too_many_arguments)]
pub fn cg_discrete_from_moments(
    kind: GaussianScoreKind,
    r: usize,
    q: f64,
    stride: u64,
    (by_d, fill_d): (&GroupMoments, Option<&Filled>),
    (by_dx, fill_dx): (&GroupMoments, Option<&Filled>),
    scale: &[f64],
    opts: &GaussianOptions,
) -> GaussianLocal {
    // Multinomial part, Σ_d Σ_x n_xd (ln n_xd − ln n_d), per configuration in child-state order
    // exactly as `local::log_likelihood` adds it, so that without continuous parents the value
    // is the discrete one.
    let mut ll = OrderFreeSum::new();
    let mut counts = vec![0.0f64; r];
    let cells = by_dx.keys();
    for &dkey in by_d.keys() {
        for (x, c) in counts.iter_mut().enumerate() {
            *c = cells
                .binary_search(&(dkey + stride * x as u64))
                .map_or(0.0, |g| by_dx.counts()[g] as f64);
        }
        let nij: f64 = counts.iter().sum();
        let ln_nij = nij.ln();
        let mut t = 0.0;
        for &c in &counts {
            if c > 0.0 {
                t += c * (c.ln() - ln_nij);
            }
        }
        ll.add(t);
    }
    let mut ridged = 0;
    let mut p = 0;
    for (sign, groups, filled) in [(1.0, by_dx, fill_dx), (-1.0, by_d, fill_d)] {
        let Some(filled) = filled else { continue };
        p = filled.k;
        if p == 0 {
            continue;
        }
        for (g, &nc) in groups.counts().iter().enumerate() {
            let e = residual_scatter_from(filled, g, p, 0, nc);
            let (l, rd) = gaussian_ll(&e, nc, p, scale, opts.ridge);
            ll.add(sign * l);
            ridged += rd as usize;
        }
    }
    let n = by_d.rows();
    let params = cg_discrete_params(r, q, p);
    let log_lik = ll.value();
    GaussianLocal {
        score: penalise(kind, log_lik, params, n, opts.penalty_discount),
        log_lik,
        params,
        rows: n,
        configs: by_dx.counts().len(),
        ridged,
    }
}

/// What bnlearn computes for a one-dimensional continuous node (`loglik-g`, `aic-g`, `bic-g`
/// without discrete parents; `loglik-cg`, `aic-cg`, `bic-cg` with them): the log-likelihood
/// with the unbiased residual variance `SSE_c / (n_c − p − 1)` per observed configuration and
/// `k = p + 2`, or `q · (p + 2)` with `q` the declared configurations when there are discrete
/// parents; `−∞` when a configuration has `n_c ≤ p + 1` rows or a residual standard deviation
/// below bnlearn's `MACHINE_TOL`. For checks against R; bnlab scores with
/// [`clg_local_score`].
pub fn bnlearn_local_score(
    kind: GaussianScoreKind,
    child: &[f64],
    discrete: &[Discrete<'_>],
    continuous: &[&[f64]],
) -> Result<f64> {
    let n = check_columns(&[child], discrete, continuous)?;
    let p = continuous.len();
    let groups = Groups::new(n, discrete)?;
    let mut ll = 0.0;
    for rows in groups.iter() {
        let nc = rows.len();
        let sse = residual_scatter(rows, &[child], continuous)[0];
        if nc <= p + 1 {
            ll = f64::NEG_INFINITY;
            break;
        }
        let s2 = sse / (nc - p - 1) as f64;
        if s2.sqrt() < BNLEARN_MACHINE_TOL {
            ll = f64::NEG_INFINITY;
            break;
        }
        ll += -(nc as f64) / 2.0 * (LN_2PI + s2.ln()) - sse / (2.0 * s2);
    }
    let q: f64 = discrete.iter().map(|c| c.cardinality as f64).product();
    let params = q * (p as f64 + 2.0);
    Ok(penalise(kind, ll, params, n, 1.0))
}

fn penalise(kind: GaussianScoreKind, ll: f64, params: f64, n: usize, discount: f64) -> f64 {
    match kind {
        GaussianScoreKind::LogLik => ll,
        GaussianScoreKind::Bic => ll - discount * (0.5 * (n as f64).ln() * params),
        GaussianScoreKind::Aic => ll - discount * params,
    }
}

fn check_options(opts: &GaussianOptions) -> Result<()> {
    if !(opts.ridge.is_finite() && opts.ridge > 0.0) {
        return Err(Error::bad_param(format!(
            "the Gaussian score's ridge must be positive and finite, got {}",
            opts.ridge
        )));
    }
    if !(opts.penalty_discount.is_finite() && opts.penalty_discount >= 0.0) {
        return Err(Error::bad_param(format!(
            "the penalty discount must be finite and at least 0, got {}",
            opts.penalty_discount
        )));
    }
    Ok(())
}

/// Checks lengths, finiteness and codes; returns the number of rows.
fn check_columns(
    child: &[&[f64]],
    discrete: &[Discrete<'_>],
    continuous: &[&[f64]],
) -> Result<usize> {
    let n = child
        .first()
        .map(|c| c.len())
        .or_else(|| discrete.first().map(|c| c.codes.len()))
        .or_else(|| continuous.first().map(|c| c.len()))
        .unwrap_or(0);
    if n == 0 {
        return Err(Error::no_data("no rows to score a Gaussian family on"));
    }
    if n > u32::MAX as usize {
        return Err(Error::too_large(format!(
            "{n} rows: the Gaussian scores take at most {} rows",
            u32::MAX
        )));
    }
    let named = child
        .iter()
        .enumerate()
        .map(|(i, c)| (format!("child dimension {i}"), *c))
        .chain(
            continuous
                .iter()
                .enumerate()
                .map(|(i, c)| (format!("continuous parent {i}"), *c)),
        );
    for (name, col) in named {
        if col.len() != n {
            return Err(Error::inconsistent(format!(
                "{name} has {} rows, expected {n} (every column of a family must have the same rows)",
                col.len()
            )));
        }
        if let Some(row) = col.iter().position(|x| !x.is_finite()) {
            return Err(Error::inconsistent(format!(
                "{name} has the non-finite value {} at row {row}; remove or impute missing values \
                 before scoring a Gaussian family",
                col[row]
            )));
        }
    }
    for (i, c) in discrete.iter().enumerate() {
        if c.codes.len() != n {
            return Err(Error::inconsistent(format!(
                "discrete column {i} has {} rows, expected {n} (every column of a family must \
                 have the same rows)",
                c.codes.len()
            )));
        }
        if c.cardinality == 0 {
            return Err(Error::inconsistent(format!(
                "discrete column {i} declares no states"
            )));
        }
        if let Some(row) = c.codes.iter().position(|&x| x >= c.cardinality) {
            return Err(Error::inconsistent(format!(
                "discrete column {i} has code {} at row {row}, outside its {} states",
                c.codes[row], c.cardinality
            )));
        }
    }
    Ok(n)
}

/// The MLE variance of a column over all its rows, or 1 when that is not positive (a constant
/// column): the unit of the ridge.
pub(crate) fn overall_variance(col: &[f64]) -> f64 {
    let n = col.len() as f64;
    let mean = col.iter().sum::<f64>() / n;
    let v = col.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / n;
    if v > 0.0 && v.is_finite() {
        v
    } else {
        1.0
    }
}

/// The rows grouped by configuration of some discrete columns: `rows` sorted by
/// (configuration, row), run `j` ending at `ends[j]`. No columns: one group of every row.
struct Groups {
    rows: Vec<u32>,
    ends: Vec<usize>,
}

impl Groups {
    fn new(n: usize, discrete: &[Discrete<'_>]) -> Result<Groups> {
        if discrete.is_empty() {
            return Ok(Groups {
                rows: (0..n as u32).collect(),
                ends: vec![n],
            });
        }
        // Mixed-radix keys, first column fastest (as `counts`), checked against overflow.
        let mut stride = 1u64;
        let mut keys = vec![0u64; n];
        for c in discrete {
            for (k, &x) in keys.iter_mut().zip(c.codes) {
                *k += x as u64 * stride;
            }
            stride = stride.checked_mul(c.cardinality as u64).ok_or_else(|| {
                Error::too_large(
                    "the discrete parents of a Gaussian family have more than 2^64 configurations",
                )
            })?;
        }
        if stride <= (n as u64).max(1 << 16) {
            // Few declared configurations: a counting sort, O(n + q), rows kept in order
            // within a configuration (the same groups as the sort below).
            let mut starts = vec![0usize; stride as usize + 1];
            for &k in &keys {
                starts[k as usize + 1] += 1;
            }
            for j in 1..starts.len() {
                starts[j] += starts[j - 1];
            }
            let ends: Vec<usize> = starts[1..]
                .iter()
                .zip(&starts[..stride as usize])
                .filter(|(e, s)| e > s)
                .map(|(&e, _)| e)
                .collect();
            let mut rows = vec![0u32; n];
            for (i, &k) in keys.iter().enumerate() {
                rows[starts[k as usize]] = i as u32;
                starts[k as usize] += 1;
            }
            return Ok(Groups { rows, ends });
        }
        let mut keyed: Vec<(u64, u32)> = keys
            .into_iter()
            .enumerate()
            .map(|(i, k)| (k, i as u32))
            .collect();
        keyed.sort_unstable();
        let mut ends = Vec::new();
        for i in 1..n {
            if keyed[i].0 != keyed[i - 1].0 {
                ends.push(i);
            }
        }
        ends.push(n);
        Ok(Groups {
            rows: keyed.into_iter().map(|(_, r)| r).collect(),
            ends,
        })
    }

    fn iter(&self) -> impl Iterator<Item = &[u32]> + '_ {
        let starts = std::iter::once(0).chain(self.ends.iter().copied());
        starts
            .zip(self.ends.iter().copied())
            .map(|(a, b)| &self.rows[a..b])
    }
}

/// The residual scatter matrix `RᵀR` (`d × d`, row-major) of the least-squares regression of
/// `y` (`d` columns) on `x` (`p` columns) with an intercept, over `rows`
/// ([`least_squares`]).
fn residual_scatter(rows: &[u32], y: &[&[f64]], x: &[&[f64]]) -> Vec<f64> {
    least_squares(rows, y, x).scatter
}

/// The Cholesky factor `L` (lower, row-major) of the centred cross-products `sxx` of `p`
/// regressors over `nc` rows (only the upper triangle `sxx[j * p + i]`, `j ≤ i`, is read),
/// skipping aliased regressors: one constant in the configuration (centred sum of squares at
/// rounding level for its largest magnitude `maxabs[j]`) or collinear with the regressors
/// before it (residual sum of squares at most [`ALIAS_TOL`] of its own). Returns `L` and which
/// regressors are active; the rows and columns of the others are zero.
fn aliased_cholesky(sxx: &[f64], maxabs: &[f64], p: usize, nc: f64) -> (Vec<f64>, Vec<bool>) {
    let mut l = vec![0.0; p * p];
    let mut active = vec![false; p];
    for j in 0..p {
        let diag = sxx[j * p + j];
        let rounding = 64.0 * f64::EPSILON * maxabs[j];
        if diag <= nc * rounding * rounding {
            continue; // constant in this configuration
        }
        let mut piv = diag;
        for m in 0..j {
            if active[m] {
                piv -= l[j * p + m] * l[j * p + m];
            }
        }
        if piv <= ALIAS_TOL * diag {
            continue; // collinear with the regressors before it
        }
        let ljj = piv.sqrt();
        l[j * p + j] = ljj;
        active[j] = true;
        for i in j + 1..p {
            let mut s = sxx[j * p + i]; // upper triangle holds (j, i), j < i
            for m in 0..j {
                if active[m] {
                    s -= l[i * p + m] * l[j * p + m];
                }
            }
            l[i * p + j] = s / ljj;
        }
    }
    (l, active)
}

/// Solves `L W = S` in place for the `p × d` right-hand side `w` (row-major) over the active
/// regressors of [`aliased_cholesky`]; the rows of inactive ones become zero.
fn forward_solve(l: &[f64], active: &[bool], w: &mut [f64], p: usize, d: usize) {
    for j in 0..p {
        for k in 0..d {
            if !active[j] {
                w[j * d + k] = 0.0;
                continue;
            }
            let mut s = w[j * d + k];
            for m in 0..j {
                if active[m] {
                    s -= l[j * p + m] * w[m * d + k];
                }
            }
            w[j * d + k] = s / l[j * p + j];
        }
    }
}

/// The residual scatter `RᵀR` (`d × d`, row-major) of configuration `g` (`nc` rows) of the
/// least-squares regression of the first `d` columns of `filled` on the other `p`, from
/// their moments: `Syy − WᵀW` with `W = L⁻¹ Sxy` and `L Lᵀ = Sxx` ([`aliased_cholesky`]),
/// i.e. `Syy − Sxyᵀ Sxx⁻¹ Sxy`. Without regressors it is `Syy` itself.
fn residual_scatter_from(filled: &Filled, g: usize, d: usize, p: usize, nc: usize) -> Vec<f64> {
    let pair = |i: usize, j: usize| filled.pair(g, i, j);
    let mut e = vec![0.0; d * d];
    for a in 0..d {
        for b in a..d {
            e[a * d + b] = pair(a, b);
        }
    }
    if p > 0 {
        let mut sxx = vec![0.0; p * p];
        for j in 0..p {
            for i in j..p {
                sxx[j * p + i] = pair(d + j, d + i);
            }
        }
        let maxabs: Vec<f64> = (0..p)
            .map(|j| filled.max_abs[g * filled.k + d + j])
            .collect();
        let (l, active) = aliased_cholesky(&sxx, &maxabs, p, nc as f64);
        let mut w: Vec<f64> = (0..p * d).map(|t| pair(d + t / d, t % d)).collect();
        forward_solve(&l, &active, &mut w, p, d);
        for a in 0..d {
            for b in a..d {
                let mut s = 0.0;
                for j in 0..p {
                    s += w[j * d + a] * w[j * d + b];
                }
                e[a * d + b] -= s;
            }
        }
    }
    for a in 0..d {
        for b in 0..a {
            e[a * d + b] = e[b * d + a];
        }
    }
    e
}

/// A multivariate least-squares regression with an intercept (see [`least_squares`]).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct LeastSquares {
    /// `d` intercepts.
    pub intercept: Vec<f64>,
    /// `d × p` coefficients, row-major (`coefficients[k * p + j]`: regressor `j`, output
    /// `k`); 0 for a regressor dropped as aliased.
    pub coefficients: Vec<f64>,
    /// The residual scatter `RᵀR`, `d × d`, row-major (symmetric).
    pub scatter: Vec<f64>,
    /// The regressors kept (not aliased).
    pub active: usize,
}

/// The least-squares regression of `y` (`d` columns) on `x` (`p` columns) with an intercept,
/// over `rows`: coefficients, intercepts and the residual scatter.
///
/// The normal equations of the centred regressors are solved by a Cholesky factorisation
/// written here rather than taken from linfa-linalg: the matrices are tiny (`p × p`), and the
/// factorisation has to drop aliased regressors pivot by pivot (constant or collinear parents
/// in a configuration), which a library Cholesky reports only as a failure. The residuals are
/// then formed row by row (more accurate than `Syy − SxyᵀSxx⁻¹Sxy` for near-perfect fits).
pub(crate) fn least_squares(rows: &[u32], y: &[&[f64]], x: &[&[f64]]) -> LeastSquares {
    let (d, p) = (y.len(), x.len());
    let nc = rows.len() as f64;
    let mean = |c: &[f64]| rows.iter().map(|&i| c[i as usize]).sum::<f64>() / nc;
    let my: Vec<f64> = y.iter().map(|c| mean(c)).collect();
    let mx: Vec<f64> = x.iter().map(|c| mean(c)).collect();
    // Coefficients `b[j * d + k]` of regressor j for child dimension k (0 for aliased ones).
    let mut b = vec![0.0; p * d];
    let mut kept = 0;
    if p > 0 {
        let mut sxx = vec![0.0; p * p];
        let mut sxy = vec![0.0; p * d];
        let mut maxabs = vec![0.0f64; p];
        let mut cx = vec![0.0; p];
        for &i in rows {
            let i = i as usize;
            for j in 0..p {
                cx[j] = x[j][i] - mx[j];
                maxabs[j] = maxabs[j].max(x[j][i].abs());
            }
            for j in 0..p {
                for l in j..p {
                    sxx[j * p + l] += cx[j] * cx[l];
                }
                for k in 0..d {
                    sxy[j * d + k] += cx[j] * (y[k][i] - my[k]);
                }
            }
        }
        let (l, active) = aliased_cholesky(&sxx, &maxabs, p, nc);
        kept = active.iter().filter(|&&a| a).count();
        // Solve L Lᵀ B = Sxy over the active regressors: forward, then backward.
        let mut w = sxy;
        forward_solve(&l, &active, &mut w, p, d);
        for j in (0..p).rev() {
            if !active[j] {
                continue;
            }
            for k in 0..d {
                let mut s = w[j * d + k];
                for m in j + 1..p {
                    if active[m] {
                        s -= l[m * p + j] * b[m * d + k];
                    }
                }
                b[j * d + k] = s / l[j * p + j];
            }
        }
    }
    let mut e = vec![0.0; d * d];
    let mut r = vec![0.0; d];
    for &i in rows {
        let i = i as usize;
        for k in 0..d {
            let mut v = y[k][i] - my[k];
            for j in 0..p {
                v -= b[j * d + k] * (x[j][i] - mx[j]);
            }
            r[k] = v;
        }
        for k in 0..d {
            for m in k..d {
                e[k * d + m] += r[k] * r[m];
            }
        }
    }
    for k in 0..d {
        for m in 0..k {
            e[k * d + m] = e[m * d + k];
        }
    }
    let intercept = (0..d)
        .map(|k| my[k] - (0..p).map(|j| b[j * d + k] * mx[j]).sum::<f64>())
        .collect();
    let mut coefficients = vec![0.0; d * p];
    for j in 0..p {
        for k in 0..d {
            coefficients[k * p + j] = b[j * d + k];
        }
    }
    LeastSquares {
        intercept,
        coefficients,
        scatter: e,
        active: kept,
    }
}

/// Cholesky factor (lower, row-major) of a symmetric `d × d` matrix, or `None` when a pivot is
/// at most `floor[j]` (or not finite).
fn cholesky(a: &[f64], d: usize, floor: &[f64]) -> Option<Vec<f64>> {
    let mut l = vec![0.0; d * d];
    for j in 0..d {
        let mut piv = a[j * d + j];
        for m in 0..j {
            piv -= l[j * d + m] * l[j * d + m];
        }
        if !(piv > floor[j] && piv.is_finite()) {
            return None;
        }
        let ljj = piv.sqrt();
        l[j * d + j] = ljj;
        for i in j + 1..d {
            let mut s = a[i * d + j];
            for m in 0..j {
                s -= l[i * d + m] * l[j * d + m];
            }
            l[i * d + j] = s / ljj;
        }
    }
    Some(l)
}

/// The covariance at which a configuration's likelihood is evaluated (the ridge rule of the
/// module doc), from the residual scatter `e` of `nc` rows.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Covariance {
    /// The MLE `Σ̂ = e / nc`, well conditioned, and its lower Cholesky factor.
    Mle {
        /// `Σ̂`, `d × d` row-major.
        sigma: Vec<f64>,
        /// Its lower Cholesky factor.
        chol: Vec<f64>,
    },
    /// `Σ̃ = Σ̂ + λ diag(v)` with the `λ` (the ridge, or ten, a hundred… times it when
    /// rounding left `Σ̂` slightly indefinite) whose factorisation succeeded.
    Ridged {
        /// `Σ̂`.
        sigma: Vec<f64>,
        /// `Σ̃`.
        ridged: Vec<f64>,
        /// The lower Cholesky factor of `Σ̃`.
        chol: Vec<f64>,
        /// The `λ` used.
        lambda: f64,
    },
    /// Squares too large for `f64` (or no `λ` factorised).
    Overflow,
}

/// The covariance of the ridge rule for residual scatter `e` (`d × d`) of `nc` rows, with
/// `scale` the overall variances `v` and `ridge` the `λ`; `force` ridges even a
/// well-conditioned `Σ̂` (a caller's own rule, e.g. too few rows).
pub(crate) fn regularised_covariance(
    e: &[f64],
    nc: usize,
    d: usize,
    scale: &[f64],
    ridge: f64,
    force: bool,
) -> Covariance {
    let n = nc as f64;
    let sigma: Vec<f64> = e.iter().map(|x| x / n).collect();
    let floor: Vec<f64> = scale.iter().map(|v| ridge * v).collect();
    if !force {
        if let Some(chol) = cholesky(&sigma, d, &floor) {
            return Covariance::Mle { sigma, chol };
        }
    }
    // Ridge: Σ̃ = Σ̂ + λ diag(v); its factorisation cannot fail for a positive semi-definite
    // Σ̂, but rounding can make Σ̂ slightly indefinite, so the ridge grows until it succeeds.
    if sigma.iter().any(|x| !x.is_finite()) {
        return Covariance::Overflow; // squares too large for f64
    }
    let zero = vec![0.0; d];
    let mut lambda = ridge;
    for _ in 0..64 {
        let mut t = sigma.clone();
        for j in 0..d {
            t[j * d + j] += lambda * scale[j];
        }
        if let Some(chol) = cholesky(&t, d, &zero) {
            return Covariance::Ridged {
                sigma,
                ridged: t,
                chol,
                lambda,
            };
        }
        lambda *= 10.0;
    }
    Covariance::Overflow
}

/// The Gaussian log-likelihood of `nc` rows with MLE residual covariance `e / nc`, and whether
/// the ridge rule of the module doc was applied.
fn gaussian_ll(e: &[f64], nc: usize, d: usize, scale: &[f64], ridge: f64) -> (f64, bool) {
    let n = nc as f64;
    let df = d as f64;
    match regularised_covariance(e, nc, d, scale, ridge, false) {
        Covariance::Mle { chol: l, .. } => {
            let logdet: f64 = (0..d).map(|j| 2.0 * l[j * d + j].ln()).sum();
            (-n / 2.0 * (df * LN_2PI + logdet + df), false)
        }
        Covariance::Ridged {
            chol: l, lambda, ..
        } => {
            let logdet: f64 = (0..d).map(|j| 2.0 * l[j * d + j].ln()).sum();
            // tr(Σ̃⁻¹Σ̂) = d − λ Σ_j v_j (Σ̃⁻¹)_jj, (Σ̃⁻¹)_jj = ‖L⁻¹ e_j‖².
            let mut tr = df;
            let mut z = vec![0.0; d];
            for j in 0..d {
                z.iter_mut().for_each(|x| *x = 0.0);
                for i in j..d {
                    let mut s = if i == j { 1.0 } else { 0.0 };
                    for m in j..i {
                        s -= l[i * d + m] * z[m];
                    }
                    z[i] = s / l[i * d + i];
                }
                tr -= lambda * scale[j] * z[j..].iter().map(|x| x * x).sum::<f64>();
            }
            (-n / 2.0 * (df * LN_2PI + logdet + tr), true)
        }
        Covariance::Overflow => (f64::NEG_INFINITY, true),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::dataset::Dataset;
    use crate::score::counts::family_counts;
    use crate::score::local::{local_score, ScoreKind};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use std::collections::BTreeMap;

    const BIC: GaussianScoreKind = GaussianScoreKind::Bic;
    const LL: GaussianScoreKind = GaussianScoreKind::LogLik;
    const AIC: GaussianScoreKind = GaussianScoreKind::Aic;

    fn opts() -> GaussianOptions {
        GaussianOptions::default()
    }

    fn close(a: f64, b: f64, rel: f64) -> bool {
        (a - b).abs() <= rel * (1.0 + a.abs().max(b.abs()))
    }

    fn normal(rng: &mut ChaCha8Rng) -> f64 {
        let u1: f64 = 1.0 - rng.random::<f64>();
        let u2: f64 = rng.random::<f64>();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }

    fn dis(codes: &[u32], cardinality: u32) -> Discrete<'_> {
        Discrete { codes, cardinality }
    }

    // ---- The independent computation: Gaussian elimination, row-by-row log-density. ----

    /// Solves `a x = b` (`a` n×n, `b` n×m, row-major) by Gaussian elimination with partial
    /// pivoting.
    fn solve(mut a: Vec<f64>, mut b: Vec<f64>, n: usize, m: usize) -> Vec<f64> {
        for col in 0..n {
            let piv = (col..n)
                .max_by(|&i, &j| a[i * n + col].abs().total_cmp(&a[j * n + col].abs()))
                .unwrap();
            for k in 0..n {
                a.swap(col * n + k, piv * n + k);
            }
            for k in 0..m {
                b.swap(col * m + k, piv * m + k);
            }
            for i in 0..n {
                if i != col {
                    let f = a[i * n + col] / a[col * n + col];
                    for k in 0..n {
                        a[i * n + k] -= f * a[col * n + k];
                    }
                    for k in 0..m {
                        b[i * m + k] -= f * b[col * m + k];
                    }
                }
            }
        }
        for i in 0..n {
            for k in 0..m {
                b[i * m + k] /= a[i * n + i];
            }
        }
        b
    }

    /// ln |det a| by elimination.
    fn logdet(mut a: Vec<f64>, n: usize) -> f64 {
        let mut s = 0.0;
        for col in 0..n {
            let piv = (col..n)
                .max_by(|&i, &j| a[i * n + col].abs().total_cmp(&a[j * n + col].abs()))
                .unwrap();
            for k in 0..n {
                a.swap(col * n + k, piv * n + k);
            }
            s += a[col * n + col].abs().ln();
            for i in col + 1..n {
                let f = a[i * n + col] / a[col * n + col];
                for k in col..n {
                    a[i * n + k] -= f * a[col * n + k];
                }
            }
        }
        s
    }

    /// Σ over configurations of Σ over rows of ln N(y_i; B̂ᵀ(1, x_i), Σ̂): the uncentred design
    /// `[1, x]`, normal equations solved by elimination, the MLE covariance inverted by
    /// elimination and the quadratic form evaluated row by row.
    fn direct_ll(y: &[&[f64]], discrete: &[Discrete<'_>], x: &[&[f64]]) -> f64 {
        let n = y[0].len();
        let (d, p1) = (y.len(), x.len() + 1);
        let mut cells: BTreeMap<Vec<u32>, Vec<usize>> = BTreeMap::new();
        for i in 0..n {
            let key = discrete.iter().map(|c| c.codes[i]).collect();
            cells.entry(key).or_default().push(i);
        }
        let mut total = 0.0;
        for rows in cells.values() {
            let design = |i: usize, j: usize| if j == 0 { 1.0 } else { x[j - 1][i] };
            let mut xtx = vec![0.0; p1 * p1];
            let mut xty = vec![0.0; p1 * d];
            for &i in rows {
                for a in 0..p1 {
                    for b in 0..p1 {
                        xtx[a * p1 + b] += design(i, a) * design(i, b);
                    }
                    for k in 0..d {
                        xty[a * d + k] += design(i, a) * y[k][i];
                    }
                }
            }
            let beta = solve(xtx, xty, p1, d);
            let resid: Vec<Vec<f64>> = rows
                .iter()
                .map(|&i| {
                    (0..d)
                        .map(|k| {
                            y[k][i] - (0..p1).map(|a| design(i, a) * beta[a * d + k]).sum::<f64>()
                        })
                        .collect()
                })
                .collect();
            let nc = rows.len() as f64;
            let mut sigma = vec![0.0; d * d];
            for r in &resid {
                for a in 0..d {
                    for b in 0..d {
                        sigma[a * d + b] += r[a] * r[b] / nc;
                    }
                }
            }
            let mut eye = vec![0.0; d * d];
            for a in 0..d {
                eye[a * d + a] = 1.0;
            }
            let inv = solve(sigma.clone(), eye, d, d);
            let ld = logdet(sigma, d);
            for r in &resid {
                let mut q = 0.0;
                for a in 0..d {
                    for b in 0..d {
                        q += r[a] * inv[a * d + b] * r[b];
                    }
                }
                total += -0.5 * (d as f64 * LN_2PI + ld + q);
            }
        }
        total
    }

    /// Random columns: `d` child dimensions depending on `p` continuous parents and on the
    /// configuration of discrete parents of the given cardinalities.
    #[allow(clippy::type_complexity)]
    fn random_family(
        n: usize,
        d: usize,
        p: usize,
        cards: &[u32],
        seed: u64,
    ) -> (Vec<Vec<f64>>, Vec<Vec<u32>>, Vec<Vec<f64>>) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let codes: Vec<Vec<u32>> = cards
            .iter()
            .map(|&c| (0..n).map(|_| rng.random_range(0..c)).collect())
            .collect();
        let xs: Vec<Vec<f64>> = (0..p)
            .map(|j| (0..n).map(|_| 3.0 * normal(&mut rng) + j as f64).collect())
            .collect();
        let ys: Vec<Vec<f64>> = (0..d)
            .map(|k| {
                (0..n)
                    .map(|i| {
                        let cfg: u32 = codes.iter().map(|c| c[i]).sum();
                        let lin: f64 = xs
                            .iter()
                            .enumerate()
                            .map(|(j, x)| (1.0 + cfg as f64 - 0.3 * (j + k) as f64) * x[i])
                            .sum();
                        cfg as f64 * 2.0 + lin + (1.0 + k as f64) * normal(&mut rng)
                    })
                    .collect()
            })
            .collect();
        (ys, codes, xs)
    }

    fn refs(v: &[Vec<f64>]) -> Vec<&[f64]> {
        v.iter().map(|c| c.as_slice()).collect()
    }

    fn discretes<'a>(codes: &'a [Vec<u32>], cards: &[u32]) -> Vec<Discrete<'a>> {
        codes.iter().zip(cards).map(|(c, &k)| dis(c, k)).collect()
    }

    #[test]
    fn clg_log_likelihood_matches_a_direct_computation() {
        for (case, &(d, p, cards)) in [
            (1, 0, &[][..]),
            (1, 1, &[][..]),
            (1, 3, &[2][..]),
            (2, 0, &[3][..]),
            (2, 2, &[2, 3][..]),
            (3, 1, &[2][..]),
        ]
        .iter()
        .enumerate()
        {
            let (ys, codes, xs) = random_family(300, d, p, cards, 7 + case as u64);
            let (y, x) = (refs(&ys), refs(&xs));
            let ds = discretes(&codes, cards);
            let got = clg_local_score(LL, &y, &ds, &x, &opts()).unwrap();
            let want = direct_ll(&y, &ds, &x);
            assert!(
                close(got.log_lik, want, 1e-9),
                "case {case}: {} vs direct {want}",
                got.log_lik
            );
            assert_eq!(got.score, got.log_lik);
            assert_eq!(got.ridged, 0, "case {case}");
            let q: u32 = cards.iter().product();
            assert_eq!(got.configs, q as usize, "case {case}");
        }
    }

    #[test]
    fn hand_computed_values_on_four_rows() {
        // y = (1, 3, 2, 5), x = (0, 1, 2, 3), N = 4.
        let y = [1.0, 3.0, 2.0, 5.0];
        let x = [0.0, 1.0, 2.0, 3.0];
        // No parents: mean 2.75, SSE = 3.0625 + 0.0625 + 0.5625 + 5.0625 = 8.75, σ̂² = 2.1875.
        let ll0 = -2.0 * (LN_2PI + 2.1875f64.ln() + 1.0);
        let r = clg_local_score(BIC, &[&y], &[], &[], &opts()).unwrap();
        assert!(close(r.log_lik, ll0, 1e-12));
        assert_eq!(r.params, 2.0);
        assert!(close(r.score, ll0 - 4f64.ln(), 1e-12));
        // On x: Sxx = 5, Sxy = 2.625 − 0.125 − 0.375 + 3.375 = 5.5, b = 1.1,
        // SSE = 8.75 − 5.5²/5 = 2.7, σ̂² = 0.675; k = 3.
        let ll1 = -2.0 * (LN_2PI + 0.675f64.ln() + 1.0);
        let r = clg_local_score(BIC, &[&y], &[], &[&x], &opts()).unwrap();
        assert!(close(r.log_lik, ll1, 1e-12));
        assert_eq!(r.params, 3.0);
        assert!(close(r.score, ll1 - 1.5 * 4f64.ln(), 1e-12));
        let r = clg_local_score(AIC, &[&y], &[], &[&x], &opts()).unwrap();
        assert!(close(r.score, ll1 - 3.0, 1e-12));
        // bnlearn: s² = 2.7 / (4 − 2) = 1.35, LL = −2 ln(2π · 1.35) − 2.7 / 2.7.
        let bn = -2.0 * (LN_2PI + 1.35f64.ln()) - 1.0;
        let got = bnlearn_local_score(LL, &y, &[], &[&x]).unwrap();
        assert!(close(got, bn, 1e-12));
        // The module doc's gap: n/2 ln(n/(n − p − 1)) − (p + 1)/2 = 2 ln 2 − 1.
        assert!(close(ll1 - bn, 2.0 * 2f64.ln() - 1.0, 1e-12));
        let got = bnlearn_local_score(BIC, &y, &[], &[&x]).unwrap();
        assert!(close(got, bn - 1.5 * 4f64.ln(), 1e-12));
        // Two dimensions, no parents: y2 = (0, 0, 1, 1): mean .5, var .25, cov(y, y2) =
        // (−1.75·−.5 + .25·−.5 − .75·.5 + 2.25·.5)/4 = 1.5/4 = .375.
        // det Σ̂ = 2.1875 · .25 − .375² = 0.40625; k = 2 + 3 = 5.
        let y2 = [0.0, 0.0, 1.0, 1.0];
        let r = clg_local_score(LL, &[&y, &y2], &[], &[], &opts()).unwrap();
        assert!(close(
            r.log_lik,
            -2.0 * (2.0 * LN_2PI + 0.40625f64.ln() + 2.0),
            1e-12
        ));
        assert_eq!(r.params, 5.0);
    }

    #[test]
    fn hand_computed_clg_with_a_discrete_parent() {
        // Config 0: y = (1, 2, 4); config 1: y = (10, 10.5, 12, 13.5), a binary parent.
        // σ̂²_0 = ((−4/3)² + (−1/3)² + (5/3)²)/3 = (42/9)/3 = 14/9;
        // config 1: mean 11.5, SSE = 2.25 + 1 + .25 + 4 = 7.5, σ̂²_1 = 1.875. k = 2 · 2.
        let y = [1.0, 10.0, 2.0, 10.5, 4.0, 12.0, 13.5];
        let z = [0, 1, 0, 1, 0, 1, 1];
        let want =
            -1.5 * (LN_2PI + (14.0f64 / 9.0).ln() + 1.0) - 2.0 * (LN_2PI + 1.875f64.ln() + 1.0);
        let r = clg_local_score(BIC, &[&y], &[dis(&z, 2)], &[], &opts()).unwrap();
        assert!(close(r.log_lik, want, 1e-12));
        assert_eq!((r.params, r.configs), (4.0, 2));
        assert!(close(r.score, want - 2.0 * 7f64.ln(), 1e-12));
        // A declared third state that never occurs: CLG counts the configurations used,
        // bnlearn the declared ones (3 · 2 = 6).
        let r = clg_local_score(BIC, &[&y], &[dis(&z, 3)], &[], &opts()).unwrap();
        assert_eq!((r.params, r.configs), (4.0, 2));
        let bn = bnlearn_local_score(LL, &y, &[dis(&z, 3)], &[]).unwrap();
        let bn_bic = bnlearn_local_score(BIC, &y, &[dis(&z, 3)], &[]).unwrap();
        assert!(close(bn - bn_bic, 3.0 * 7f64.ln(), 1e-12));
        // bnlearn per config: s²_0 = (14/3)/2, s²_1 = 7.5/3.
        let want_bn =
            -1.5 * (LN_2PI + (7.0f64 / 3.0).ln()) - 1.0 - 2.0 * (LN_2PI + 2.5f64.ln()) - 1.5;
        assert!(close(bn, want_bn, 1e-12));
    }

    #[test]
    fn hand_computed_cg_score_of_a_discrete_child() {
        // X = (0, 0, 0, 1, 1, 1), C = (1, 2, 3, 5, 7, 9), N = 6.
        // ℓ({X}, C): 6 ln ½ − 3/2 (ln 2π + ln 2/3 + 1) − 3/2 (ln 2π + ln 8/3 + 1)
        // ℓ(∅, C): C̄ = 4.5, SSE = 47.5, σ̂² = 47.5/6: −3 (ln 2π + ln(47.5/6) + 1).
        // k = (2 − 1) · 1 · (h(1) + 1) = 3.
        let xs = [0, 0, 0, 1, 1, 1];
        let c = [1.0, 2.0, 3.0, 5.0, 7.0, 9.0];
        let g = |n: f64, v: f64| -n / 2.0 * (LN_2PI + v.ln() + 1.0);
        let want = 6.0 * 0.5f64.ln() + g(3.0, 2.0 / 3.0) + g(3.0, 8.0 / 3.0) - g(6.0, 47.5 / 6.0);
        let r = cg_discrete_local_score(BIC, dis(&xs, 2), &[], &[&c], &opts()).unwrap();
        assert!(close(r.log_lik, want, 1e-12));
        assert_eq!(r.params, 3.0);
        assert!(close(r.score, want - 1.5 * 6f64.ln(), 1e-12));
        assert_eq!((r.configs, r.ridged), (2, 0));
        // Penalty discount 2 doubles the penalty (Tetrad's c).
        let o = GaussianOptions {
            penalty_discount: 2.0,
            ..opts()
        };
        let r2 = cg_discrete_local_score(BIC, dis(&xs, 2), &[], &[&c], &o).unwrap();
        assert!(close(r2.score, want - 3.0 * 6f64.ln(), 1e-12));
    }

    #[test]
    fn parameter_counts() {
        assert_eq!(clg_params(1, 0, 1), 2.0);
        assert_eq!(clg_params(1, 2, 1), 4.0);
        assert_eq!(clg_params(2, 3, 4), 4.0 * (2.0 * 4.0 + 3.0));
        assert_eq!(clg_params(3, 0, 2), 2.0 * (3.0 + 6.0));
        assert_eq!(cg_discrete_params(3, 2.0, 0), 4.0);
        assert_eq!(cg_discrete_params(2, 1.0, 1), 3.0);
        // p = 2: h = 2 + 3 = 5, so (3 − 1) · 4 · 6.
        assert_eq!(cg_discrete_params(3, 4.0, 2), 48.0);
        // The scores report them.
        let (ys, codes, xs) = random_family(120, 2, 3, &[3, 2], 3);
        let cards = [3, 2];
        let r = clg_local_score(
            BIC,
            &refs(&ys),
            &discretes(&codes, &cards),
            &refs(&xs),
            &opts(),
        )
        .unwrap();
        assert_eq!(r.params, clg_params(2, 3, 6));
        let r = cg_discrete_local_score(
            BIC,
            dis(&codes[0], 3),
            &[dis(&codes[1], 2)],
            &refs(&xs[..2]),
            &opts(),
        )
        .unwrap();
        assert_eq!(r.params, cg_discrete_params(3, 2.0, 2));
        assert_eq!(r.params, 2.0 * 2.0 * 6.0);
    }

    #[test]
    fn invariant_to_row_order_and_parent_order() {
        let cards = [2, 3];
        let (ys, codes, xs) = random_family(250, 2, 3, &cards, 11);
        let base = clg_local_score(
            BIC,
            &refs(&ys),
            &discretes(&codes, &cards),
            &refs(&xs),
            &opts(),
        )
        .unwrap();
        // Rows reversed and rotated.
        let n = ys[0].len();
        let perm: Vec<usize> = (0..n).map(|i| (n - 1 - i + 37) % n).collect();
        let pf = |c: &Vec<f64>| perm.iter().map(|&i| c[i]).collect::<Vec<f64>>();
        let pu = |c: &Vec<u32>| perm.iter().map(|&i| c[i]).collect::<Vec<u32>>();
        let ys2: Vec<Vec<f64>> = ys.iter().map(pf).collect();
        let xs2: Vec<Vec<f64>> = xs.iter().map(pf).collect();
        let codes2: Vec<Vec<u32>> = codes.iter().map(pu).collect();
        let rows = clg_local_score(
            BIC,
            &refs(&ys2),
            &discretes(&codes2, &cards),
            &refs(&xs2),
            &opts(),
        )
        .unwrap();
        assert!(close(rows.score, base.score, 1e-10));
        // Parents reordered (both kinds).
        let xs3 = vec![xs[2].clone(), xs[0].clone(), xs[1].clone()];
        let d3 = [dis(&codes[1], 3), dis(&codes[0], 2)];
        let parents = clg_local_score(BIC, &refs(&ys), &d3, &refs(&xs3), &opts()).unwrap();
        assert!(close(parents.score, base.score, 1e-10));
        assert_eq!(parents.params, base.params);
        // The same for the CG score of a discrete child.
        let cg = |child: &[u32], other: &[u32], cs: &[Vec<f64>]| {
            cg_discrete_local_score(BIC, dis(child, 2), &[dis(other, 3)], &refs(cs), &opts())
                .unwrap()
                .score
        };
        let a = cg(&codes[0], &codes[1], &xs);
        assert!(close(cg(&codes2[0], &codes2[1], &xs2), a, 1e-10));
        assert!(close(cg(&codes[0], &codes[1], &xs3), a, 1e-10));
    }

    #[test]
    fn many_declared_configurations_group_alike() {
        // Cardinality 2^20 (above the counting sort's bound: the sorting path) against 3
        // (the counting path) for the same codes: the same groups, so the same CLG score;
        // the CG count follows the declared q.
        let (ys, codes, xs) = random_family(200, 1, 1, &[3], 17);
        let small =
            clg_local_score(BIC, &refs(&ys), &[dis(&codes[0], 3)], &refs(&xs), &opts()).unwrap();
        let wide = clg_local_score(
            BIC,
            &refs(&ys),
            &[dis(&codes[0], 1 << 20)],
            &refs(&xs),
            &opts(),
        )
        .unwrap();
        assert_eq!(small, wide);
        assert_eq!(small.configs, 3);
        let e: Vec<u32> = codes[0].iter().map(|&c| (c + 1) % 2).collect();
        let cg = |q: u32| {
            cg_discrete_local_score(LL, dis(&e, 2), &[dis(&codes[0], q)], &refs(&xs), &opts())
                .unwrap()
        };
        assert_eq!(cg(3).log_lik, cg(1 << 20).log_lik);
        assert_eq!(
            cg(1 << 20).params,
            cg_discrete_params(2, (1u32 << 20) as f64, 1)
        );
    }

    /// Total BIC of a DAG over continuous columns, families as (child, parents).
    fn total_bic(cols: &[Vec<f64>], families: &[(usize, &[usize])]) -> f64 {
        families
            .iter()
            .map(|&(c, ps)| {
                let parents: Vec<&[f64]> = ps.iter().map(|&p| cols[p].as_slice()).collect();
                clg_local_score(BIC, &[&cols[c]], &[], &parents, &opts())
                    .unwrap()
                    .score
            })
            .sum()
    }

    #[test]
    fn gaussian_bic_is_score_equivalent_on_continuous_data() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let n = 500;
        let a: Vec<f64> = (0..n).map(|_| 2.0 + normal(&mut rng)).collect();
        let b: Vec<f64> = a
            .iter()
            .map(|&v| 0.8 * v + 0.5 * normal(&mut rng))
            .collect();
        let c: Vec<f64> = b
            .iter()
            .map(|&v| -1.5 * v + 3.0 + normal(&mut rng))
            .collect();
        let cols = vec![a, b, c];
        // Two variables: A → B and B → A.
        let ab = total_bic(&cols, &[(0, &[]), (1, &[0])]);
        let ba = total_bic(&cols, &[(1, &[]), (0, &[1])]);
        assert!(close(ab, ba, 1e-10), "{ab} vs {ba}");
        // Three: A → B → C, A ← B ← C and A ← B → C are Markov equivalent...
        let chain = total_bic(&cols, &[(0, &[]), (1, &[0]), (2, &[1])]);
        let back = total_bic(&cols, &[(2, &[]), (1, &[2]), (0, &[1])]);
        let fork = total_bic(&cols, &[(1, &[]), (0, &[1]), (2, &[1])]);
        assert!(close(chain, back, 1e-10), "{chain} vs {back}");
        assert!(close(chain, fork, 1e-10), "{chain} vs {fork}");
        // ...the collider A → B ← C is not, and the complete DAGs are equivalent to each other.
        let collider = total_bic(&cols, &[(0, &[]), (2, &[]), (1, &[0, 2])]);
        assert!(!close(collider, chain, 1e-6));
        let full1 = total_bic(&cols, &[(0, &[]), (1, &[0]), (2, &[0, 1])]);
        let full2 = total_bic(&cols, &[(2, &[]), (0, &[2]), (1, &[0, 2])]);
        assert!(close(full1, full2, 1e-10), "{full1} vs {full2}");
        // The true chain beats the complete DAG (the extra arc A → C costs its penalty).
        assert!(chain > full1);
        // bnlearn's unbiased-variance bic-g is score-equivalent too (module doc), and differs.
        let bn = |families: &[(usize, &[usize])]| -> f64 {
            families
                .iter()
                .map(|&(c, ps)| {
                    let parents: Vec<&[f64]> = ps.iter().map(|&p| cols[p].as_slice()).collect();
                    bnlearn_local_score(BIC, &cols[c], &[], &parents).unwrap()
                })
                .sum()
        };
        let bn_chain = bn(&[(0, &[]), (1, &[0]), (2, &[1])]);
        let bn_fork = bn(&[(1, &[]), (0, &[1]), (2, &[1])]);
        assert!(close(bn_chain, bn_fork, 1e-10), "{bn_chain} vs {bn_fork}");
        assert!(!close(bn_chain, chain, 1e-6));
        assert!((LN_2PI - (2.0 * std::f64::consts::PI).ln()).abs() < 1e-15);
    }

    #[test]
    fn cg_without_continuous_parents_is_bnlabs_discrete_score() {
        let card = [3usize, 2, 4];
        let n = 400;
        let mut rng = ChaCha8Rng::seed_from_u64(21);
        let mut codes: Vec<Vec<usize>> = Vec::new();
        for (j, &r) in card.iter().enumerate() {
            let col = (0..n)
                .map(|i| {
                    if j == 0 {
                        rng.random_range(0..r)
                    } else {
                        // depend on the first column a little
                        (codes[0][i] + rng.random_range(0..r + 1)) % r
                    }
                })
                .collect();
            codes.push(col);
        }
        let names = (0..card.len()).map(|i| format!("X{i}")).collect();
        let states = card
            .iter()
            .map(|&r| (0..r).map(|s| s.to_string()).collect())
            .collect();
        let data = Dataset::new(names, states, codes.clone()).unwrap();
        let u32s: Vec<Vec<u32>> = codes
            .iter()
            .map(|c| c.iter().map(|&x| x as u32).collect())
            .collect();
        for (child, parents) in [
            (0usize, vec![]),
            (1, vec![0]),
            (2, vec![0, 1]),
            (0, vec![2, 1]),
        ] {
            let fc = family_counts(&data, child, &parents);
            let ds: Vec<Discrete<'_>> = parents
                .iter()
                .map(|&p| dis(&u32s[p], card[p] as u32))
                .collect();
            let cd = dis(&u32s[child], card[child] as u32);
            for (gk, sk) in [
                (BIC, ScoreKind::Bic),
                (LL, ScoreKind::LogLik),
                (AIC, ScoreKind::Aic),
            ] {
                let got = cg_discrete_local_score(gk, cd, &ds, &[], &opts()).unwrap();
                let want = local_score(sk, &fc, n as f64);
                assert!(
                    close(got.score, want, 1e-12),
                    "{child} | {parents:?} {gk:?}: {} vs {want}",
                    got.score
                );
            }
        }
    }

    #[test]
    fn a_discrete_continuous_pair_is_score_equivalent() {
        // D → Y (Y Gaussian per state of D) against Y → D (the CG score of D | Y).
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let n = 600;
        let dcodes: Vec<u32> = (0..n).map(|_| rng.random_range(0..3)).collect();
        let y: Vec<f64> = dcodes
            .iter()
            .map(|&s| s as f64 * 1.5 + (1.0 + s as f64) * normal(&mut rng))
            .collect();
        let d = dis(&dcodes, 3);
        let forward = cg_discrete_local_score(BIC, d, &[], &[], &opts())
            .unwrap()
            .score
            + clg_local_score(BIC, &[&y], &[d], &[], &opts())
                .unwrap()
                .score;
        let backward = clg_local_score(BIC, &[&y], &[], &[], &opts())
            .unwrap()
            .score
            + cg_discrete_local_score(BIC, d, &[], &[&y], &opts())
                .unwrap()
                .score;
        assert!(close(forward, backward, 1e-10), "{forward} vs {backward}");
    }

    #[test]
    fn the_true_clg_structure_beats_wrong_ones() {
        // A CLG model: D ~ Bernoulli(0.4), X ~ N(0, 1),
        // Y | D, X = (D ? −1 − 0.5 X : 1 + 2 X) + N(0, 0.5²).
        // (Only CG-consistent data: a discrete child drawn from a threshold of Y, say, is not
        // conditional Gaussian, and its CG score can then favour spurious continuous parents.)
        let mut rng = ChaCha8Rng::seed_from_u64(2026);
        let n = 2000;
        let (mut dc, mut x, mut y) = (vec![], vec![], vec![]);
        for _ in 0..n {
            let d = (rng.random::<f64>() < 0.4) as u32;
            let xv = normal(&mut rng);
            let mean = if d == 1 {
                -1.0 - 0.5 * xv
            } else {
                1.0 + 2.0 * xv
            };
            dc.push(d);
            x.push(xv);
            y.push(mean + 0.5 * normal(&mut rng));
        }
        let d = dis(&dc, 2);
        let o = opts();
        let clg = |dp: &[Discrete<'_>], cp: &[&[f64]], child: &[f64]| {
            clg_local_score(BIC, &[child], dp, cp, &o).unwrap().score
        };
        let cg = |child: Discrete<'_>, dp: &[Discrete<'_>], cp: &[&[f64]]| {
            cg_discrete_local_score(BIC, child, dp, cp, &o)
                .unwrap()
                .score
        };
        let truth = cg(d, &[], &[]) + clg(&[], &[], &x) + clg(&[d], &[&x], &y);
        let wrong = [
            (
                "empty",
                cg(d, &[], &[]) + clg(&[], &[], &x) + clg(&[], &[], &y),
            ),
            (
                "no D->Y",
                cg(d, &[], &[]) + clg(&[], &[], &x) + clg(&[], &[&x], &y),
            ),
            (
                "no X->Y",
                cg(d, &[], &[]) + clg(&[], &[], &x) + clg(&[d], &[], &y),
            ),
            (
                "extra D->X",
                cg(d, &[], &[]) + clg(&[d], &[], &x) + clg(&[d], &[&x], &y),
            ),
            // The v-structure broken: X → Y → D (D a discrete child of Y, by the CG score).
            (
                "X->Y->D",
                clg(&[], &[], &x) + clg(&[], &[&x], &y) + cg(d, &[], &[&y]),
            ),
            // Every arc, D a child of both: X → Y, X → D, Y → D.
            (
                "X->Y, {X,Y}->D",
                clg(&[], &[], &x) + clg(&[], &[&x], &y) + cg(d, &[], &[&x, &y]),
            ),
        ];
        for (name, s) in wrong {
            assert!(truth > s, "{name}: truth {truth} <= {s}");
        }
        // The CG score picks a discrete node's continuous neighbour: E ~ Bernoulli(0.5),
        // W | E ~ N(2E, 1), V ~ N(0, 1) independent; among E's parent sets {W} is best.
        let (mut ec, mut w, mut v) = (vec![], vec![], vec![]);
        for _ in 0..n {
            let e = (rng.random::<f64>() < 0.5) as u32;
            ec.push(e);
            w.push(2.0 * e as f64 + normal(&mut rng));
            v.push(normal(&mut rng));
        }
        let e = dis(&ec, 2);
        let best = cg(e, &[], &[&w]);
        for (name, s) in [
            ("{}", cg(e, &[], &[])),
            ("{V}", cg(e, &[], &[&v])),
            ("{W, V}", cg(e, &[], &[&w, &v])),
        ] {
            assert!(best > s, "E | {name}: {s} >= E | {{W}}: {best}");
        }
    }

    #[test]
    fn degenerate_configurations_are_finite_and_flagged() {
        let y = [1.0, 2.0, 4.0, 3.0, 8.0, 5.0];
        let x = [0.5, 1.0, 0.0, 2.0, 3.0, 1.5];
        // A configuration with one row (row 5): its covariance is 0, so it is ridged; the same
        // when that configuration comes first.
        let z = [0, 0, 0, 0, 0, 1];
        let r = clg_local_score(BIC, &[&y], &[dis(&z, 2)], &[], &opts()).unwrap();
        assert!(r.score.is_finite());
        assert_eq!((r.ridged, r.configs), (1, 2));
        let z1 = [1, 1, 1, 1, 1, 0];
        let r1 = clg_local_score(BIC, &[&y], &[dis(&z1, 2)], &[], &opts()).unwrap();
        assert_eq!((r1.ridged, r1.configs), (1, 2));
        assert_eq!(r1.score, r.score);
        // Fewer rows than regressors in a configuration (3 rows, 2 parents + intercept).
        let x2 = [1.0, 3.0, 2.0, 5.0, 1.0, 0.0];
        let z = [0, 0, 0, 1, 1, 1];
        let r = clg_local_score(BIC, &[&y], &[dis(&z, 2)], &[&x, &x2], &opts()).unwrap();
        assert!(r.score.is_finite());
        assert_eq!(r.ridged, 2);
        // A constant child: every parent set ridges alike, so the penalty decides.
        let k = [3.0; 6];
        let r0 = clg_local_score(BIC, &[&k], &[], &[], &opts()).unwrap();
        let r1 = clg_local_score(BIC, &[&k], &[], &[&x], &opts()).unwrap();
        assert!(r0.score.is_finite() && r1.score.is_finite());
        assert_eq!((r0.ridged, r1.ridged), (1, 1));
        assert!(close(r0.log_lik, r1.log_lik, 1e-12));
        assert!(r0.score > r1.score);
        // The ridged log-likelihood of a constant child is −n/2 (ln 2π + ln λ + 0) (Σ̂ = 0,
        // v = 1, tr(Σ̃⁻¹Σ̂) = 0).
        assert!(close(
            r0.log_lik,
            -3.0 * (LN_2PI + DEFAULT_RIDGE.ln()),
            1e-12
        ));
        // A constant parent is aliased with the intercept: same fit as no parent.
        let r = clg_local_score(LL, &[&y], &[], &[&k], &opts()).unwrap();
        let none = clg_local_score(LL, &[&y], &[], &[], &opts()).unwrap();
        assert!(close(r.log_lik, none.log_lik, 1e-12));
        assert_eq!(r.ridged, 0);
        // Collinear parents up to rounding (x3 = 0.1 x + 0.3 in f64): the fit on both is the
        // fit on x (x3 is aliased), not the noise of a near-zero pivot.
        let x3: Vec<f64> = x.iter().map(|v| 0.1 * v + 0.3).collect();
        let both = clg_local_score(LL, &[&y], &[], &[&x, &x3], &opts()).unwrap();
        let one = clg_local_score(LL, &[&y], &[], &[&x], &opts()).unwrap();
        assert!(close(both.log_lik, one.log_lik, 1e-10));
        assert_eq!(both.params, one.params + 1.0);
        // Nearly collinear (x4 = x + 1e-7 u: its residual sum of squares given x is about
        // 1e-14 of its own, below ALIAS_TOL): dropped too, by the rule of the module doc.
        let u = [1.0, -1.0, 0.0, 1.0, 0.0, -1.0];
        let x4: Vec<f64> = x.iter().zip(u).map(|(v, e)| v + 1e-7 * e).collect();
        let near = clg_local_score(LL, &[&y], &[], &[&x, &x4], &opts()).unwrap();
        assert!(close(near.log_lik, one.log_lik, 1e-10));
        // Collinear child dimensions: the residual covariance is singular, ridged.
        let y2: Vec<f64> = y.iter().map(|v| 3.0 - v).collect();
        let r = clg_local_score(LL, &[&y, &y2], &[], &[&x], &opts()).unwrap();
        assert!(r.log_lik.is_finite());
        assert_eq!(r.ridged, 1);
        // The CG score with a cell of one row and a constant continuous parent in a cell.
        let xs = [0, 0, 0, 0, 0, 1];
        let r = cg_discrete_local_score(BIC, dis(&xs, 2), &[], &[&x], &opts()).unwrap();
        assert!(r.score.is_finite());
        assert_eq!(r.ridged, 1);
        let r = cg_discrete_local_score(BIC, dis(&xs, 2), &[], &[&k], &opts()).unwrap();
        assert!(r.score.is_finite());
        // bnlearn gives −∞ where bnlab ridges.
        let z = [0, 0, 0, 0, 0, 1];
        let bn = bnlearn_local_score(BIC, &y, &[dis(&z, 2)], &[]).unwrap();
        assert_eq!(bn, f64::NEG_INFINITY);
        assert_eq!(
            bnlearn_local_score(BIC, &k, &[], &[]).unwrap(),
            f64::NEG_INFINITY
        );
        // Huge values whose squares overflow: −∞, flagged, no panic.
        let big = [1e300, -1e300, 1e300, -1e300, 0.0, 1.0];
        let r = clg_local_score(BIC, &[&big], &[], &[], &opts()).unwrap();
        assert_eq!((r.log_lik, r.ridged), (f64::NEG_INFINITY, 1));
    }

    #[test]
    fn invalid_input_is_an_error_with_a_clear_message() {
        let y = [1.0, 2.0, 3.0];
        let bad = [1.0, f64::NAN, 3.0];
        let short = [1.0, 2.0];
        let codes = [0, 1, 2];
        let msg = |r: Result<GaussianLocal>| r.unwrap_err().to_string();
        let m = msg(clg_local_score(BIC, &[&y], &[], &[&bad], &opts()));
        assert!(
            m.contains("continuous parent 0") && m.contains("NaN") && m.contains("row 1"),
            "{m}"
        );
        let m = msg(clg_local_score(BIC, &[&bad], &[], &[], &opts()));
        assert!(m.contains("child dimension 0"), "{m}");
        let m = msg(clg_local_score(BIC, &[&y], &[], &[&short], &opts()));
        assert!(m.contains("2 rows, expected 3"), "{m}");
        let m = msg(clg_local_score(BIC, &[&y], &[dis(&codes, 2)], &[], &opts()));
        assert!(m.contains("code 2 at row 2"), "{m}");
        let m = msg(clg_local_score(
            BIC,
            &[&y],
            &[dis(&codes[..2], 3)],
            &[],
            &opts(),
        ));
        assert!(m.contains("discrete column 0 has 2 rows"), "{m}");
        let m = msg(clg_local_score(BIC, &[], &[], &[&y], &opts()));
        assert!(m.contains("at least one dimension"), "{m}");
        let m = msg(clg_local_score(BIC, &[&[]], &[], &[], &opts()));
        assert!(m.contains("no rows"), "{m}");
        let o = GaussianOptions {
            ridge: 0.0,
            ..opts()
        };
        let m = msg(clg_local_score(BIC, &[&y], &[], &[], &o));
        assert!(m.contains("ridge"), "{m}");
        let m = msg(cg_discrete_local_score(
            BIC,
            dis(&codes, 3),
            &[],
            &[&bad],
            &opts(),
        ));
        assert!(m.contains("NaN"), "{m}");
        let m = msg(cg_discrete_local_score(
            BIC,
            dis(&codes, 2),
            &[],
            &[],
            &opts(),
        ));
        assert!(m.contains("outside its 2 states"), "{m}");
        assert!(bnlearn_local_score(BIC, &bad, &[], &[]).is_err());
    }
}
