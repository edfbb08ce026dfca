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
pub mod observe;
pub mod pca;
pub mod pipeline;
pub mod soft;
pub mod spec;
pub mod view;

use ndarray::Array2;
use serde::{Deserialize, Serialize};

use crate::Result;

pub use pipeline::{prepare, NodeReport, Preparation, Prepared};
pub use spec::{
    parse_specs, read_specs, Columns, Components, Discretize, NodeKind, NodeSpec, Reduce,
};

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
        Ok(match spec {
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
                FittedDiscretizer::Gmm(Box::new(gmm::GmmParams::new(*components, seed).fit(x)?))
            }
        })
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

    /// Soft weights (N × states) with spreading factor `factor`; factor 0 is one-hot.
    pub fn soft(&self, x: &Array2<f64>, factor: f64) -> Result<Array2<f64>> {
        match self {
            FittedDiscretizer::Grid(g) => g.soft(x, factor),
            FittedDiscretizer::Gmm(g) => g.soft(x, factor),
        }
    }
}
