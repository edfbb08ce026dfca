//! Per-node preparation of continuous data: PCA, discretizers, soft weights.
//!
//! A mixed table ([`crate::data::mixed::MixedTable`]) and a list of node specs
//! ([`spec::NodeSpec`], RON) go into [`pipeline::prepare`], which fits, for every continuous
//! node, an optional PCA ([`pca`]) and a discretizer — a grid ([`bins`]: equal width, equal
//! frequency, manual boundaries) or a Gaussian mixture ([`gmm`]) — and returns the fitted
//! transforms ([`pipeline::Prepared`], reusable on new rows such as a test split) with the
//! discrete [`crate::data::Dataset`] (soft weights from [`soft`] where asked), warnings and
//! per-node reports.
//!
//! Every algorithm has a params type that is checked when fitting and a separate fitted type
//! that applies identically to new rows (linfa style).

pub mod bins;
pub mod gmm;
pub mod impute;
pub mod observe;
pub mod pca;
pub mod pipeline;
pub mod soft;
pub mod spec;
pub mod view;

use ndarray::Array2;
use serde::{Deserialize, Serialize};

use crate::Result;

pub use pipeline::{prepare, prepare_with, NodeReport, PrepOptions, Preparation, Prepared};
pub use spec::{
    parse_specs, read_specs, Columns, Components, Discretize, NodeKind, NodeSpec, Reduce,
};

/// What fitting a mixture discretizer found, for reports and warnings (empty for grids).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FitNotes {
    /// (k, BIC) of every number of components tried.
    pub bic: Vec<(usize, f64)>,
    /// `Auto(min ≥ 2)` fell back to this many equal-frequency bins per dimension: one
    /// Gaussian fitted at least as well by BIC ([`gmm::fallback_bins`]).
    pub fallback: Option<usize>,
    /// No mixture of `min` or more components could be fitted: one Gaussian is used.
    pub only_one_fitted: bool,
    /// `Auto` asked for more components than the rows support: (max asked, max tried).
    pub capped: Option<(usize, usize)>,
}

/// A fitted discretizer: a grid of bins or a mixture.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum FittedDiscretizer {
    /// Grid cells of per-dimension bins.
    Grid(bins::FittedGrid),
    /// Mixture components.
    Gmm(Box<gmm::FittedGmm>),
}

impl FittedDiscretizer {
    /// Fits the discretizer described by `spec` on training rows `x`; `seed` drives the
    /// mixture's initialisations.
    pub fn fit(spec: &Discretize, x: &Array2<f64>, seed: u64) -> Result<FittedDiscretizer> {
        Self::fit_noted(spec, x, seed).map(|(d, _)| d)
    }

    /// [`FittedDiscretizer::fit`], with what the mixture's fit found ([`FitNotes`]).
    pub fn fit_noted(
        spec: &Discretize,
        x: &Array2<f64>,
        seed: u64,
    ) -> Result<(FittedDiscretizer, FitNotes)> {
        let mut notes = FitNotes::default();
        let disc = match spec {
            Discretize::EqualWidth { bins } => {
                FittedDiscretizer::Grid(bins::GridParams::EqualWidth(bins.clone()).fit(x)?)
            }
            Discretize::EqualFrequency { bins } => {
                FittedDiscretizer::Grid(bins::GridParams::EqualFrequency(bins.clone()).fit(x)?)
            }
            Discretize::Manual { boundaries } => {
                FittedDiscretizer::Grid(bins::GridParams::Manual(boundaries.clone()).fit(x)?)
            }
            Discretize::Gmm { components } => {
                let g = gmm::GmmParams::new(*components, seed).fit(x)?;
                notes.bic.clone_from(&g.bic_by_k);
                notes.only_one_fitted = g.only_one_fitted;
                notes.capped = g.capped;
                notes.fallback = gmm::fallback_bins(components, &g);
                match notes.fallback {
                    Some(bins) => FittedDiscretizer::Grid(
                        bins::GridParams::EqualFrequency(vec![bins]).fit(x)?,
                    ),
                    None => FittedDiscretizer::Gmm(Box::new(g)),
                }
            }
        };
        Ok((disc, notes))
    }

    /// Number of states.
    pub fn n_states(&self) -> usize {
        match self {
            FittedDiscretizer::Grid(g) => g.n_states(),
            FittedDiscretizer::Gmm(g) => g.n_states(),
        }
    }

    /// State names (`b0.2.1` for grid cells, `c3` for components).
    pub fn state_names(&self) -> Vec<String> {
        match self {
            FittedDiscretizer::Grid(g) => g.state_names(),
            FittedDiscretizer::Gmm(g) => g.state_names(),
        }
    }

    /// The hard state of every row.
    pub fn assign(&self, x: &Array2<f64>) -> Result<Vec<usize>> {
        match self {
            FittedDiscretizer::Grid(g) => g.assign(x),
            FittedDiscretizer::Gmm(g) => g.assign(x),
        }
    }

    /// The hard state of new rows: as [`FittedDiscretizer::assign`], except that a mixture
    /// puts a row outside the training `range` in the component whose mean is nearest in
    /// Mahalanobis distance ([`gmm::FittedGmm::assign_ranged`]); a grid puts it in its outer
    /// bin either way.
    pub fn assign_ranged(&self, x: &Array2<f64>, range: &[[f64; 2]]) -> Result<Vec<usize>> {
        match self {
            FittedDiscretizer::Grid(g) => g.assign(x),
            FittedDiscretizer::Gmm(g) => g.assign_ranged(x, range),
        }
    }

    /// Soft weights of new rows, with the rule of [`FittedDiscretizer::assign_ranged`] for
    /// rows outside the training `range`.
    pub fn soft_ranged(
        &self,
        x: &Array2<f64>,
        range: &[[f64; 2]],
        factor: f64,
    ) -> Result<Array2<f64>> {
        match self {
            FittedDiscretizer::Grid(g) => g.soft(x, factor),
            FittedDiscretizer::Gmm(g) => g.soft_ranged(x, range, factor),
        }
    }

    /// Soft weights (N × states) with spreading factor `factor`; factor 0 is one-hot.
    pub fn soft(&self, x: &Array2<f64>, factor: f64) -> Result<Array2<f64>> {
        match self {
            FittedDiscretizer::Grid(g) => g.soft(x, factor),
            FittedDiscretizer::Gmm(g) => g.soft(x, factor),
        }
    }
}
