//! Networks: the `Dag` type, CPDAGs, discrete Bayesian networks, file formats, sampling and
//! structure comparison.

pub mod bayesnet;
pub mod bif;
pub mod clg;
pub mod compare;
pub mod cpdag;
pub mod dag;
pub mod dot;
pub mod draw;
pub mod generative;
pub mod sample;

pub use bayesnet::{BayesNet, Cpt, Variable};
pub use dag::{Dag, DagError};
