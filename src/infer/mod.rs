//! Parameter fitting, exact inference, batch classification and confusion matrices.
//!
//! - [`fit`](mod@fit): CPTs for a DAG from (hard or soft) data, by maximum likelihood or with a
//!   Dirichlet prior ([`fit::Prior`]).
//! - [`em`]: EM for the CPTs from data with missing cells (expected counts by one
//!   junction-tree propagation per observed pattern), with the log-likelihood per iteration.
//! - [`jtree`]: exact inference by a junction tree compiled once and queried many times, with
//!   hard and soft (likelihood) [`evidence`].
//! - [`clg_infer`]: the exact posterior of a discrete target in a mixed (CLG) network, given
//!   discrete and Gaussian evidence, compiled once per target and cached per observation
//!   pattern.
//! - [`clg_fit`]: maximum-likelihood parameters of a mixed (CLG) network for a DAG over
//!   discrete and Gaussian data (the ridge rule of the Gaussian scores for singular fits),
//!   its log-likelihood, and classification with Gaussian evidence.
//! - [`relevance`]: barren-node and d-separation pruning of a query.
//! - [`classify`](mod@classify): the posterior of a target for every row of a test set, compiled once for
//!   the set of evidence nodes and cached per distinct evidence tuple.
//! - [`predict`]: posteriors for new rows whose evidence may have gaps (missing values are
//!   marginalised), grouped by pattern of present values.
//! - [`confusion`]: the confusion matrix (rows true state, columns predicted) and the mean
//!   posterior per true state.

pub mod classify;
pub mod clg_fit;
pub mod clg_infer;
pub mod confusion;
pub mod em;
pub mod evidence;
pub mod fit;
pub mod jtree;
pub mod model;
pub mod predict;
pub mod relevance;

pub use classify::{classify, evaluate, Classification, Classifier};
pub use clg_fit::{
    classify_clg, clg_log_likelihood, evaluate_clg, fit_clg, ClgClassification, ClgFitOptions,
    ClgFitted, RidgedFit,
};
pub use clg_infer::{ClgEngine, ClgQuery, MixedEvidence};
pub use confusion::{argmax, ConfusionMatrix};
pub use evidence::{Evidence, Finding};
pub use fit::{fit, log_likelihood, Fitted, Prior};
pub use jtree::{Factor, JunctionTree, Marginals, Query};
