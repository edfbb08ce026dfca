//! Ensembles: run a learner many times (roots, restarts, bootstrap resamples, node subsets),
//! average the arcs into an edge matrix, and turn it into a DAG with a threshold.
//!
//! - [`plan`]: the run plan and per-run seeds;
//! - [`runner`]: the deterministic parallel engine with events and cancel;
//! - [`run_dag`]: finished runs' DAGs held compactly (packed arcs);
//! - [`edge_matrix`]: shares, strength and direction, weighting and counting options;
//! - [`decompose`]: covering subsets for large networks;
//! - [`threshold`]: matrix → DAG, and the automatic threshold.
//!
//! Splitting a plan over machines (shards, part files, merge, SLURM) is [`crate::shard`]'s.

pub mod decompose;
pub mod edge_matrix;
pub mod plan;
pub mod run_dag;
pub mod runner;
pub mod threshold;

pub use edge_matrix::{Counting, EdgeMatrix, Weighting};
pub use plan::{
    default_algo, EnsembleSpec, Roots, RunPlan, RunSettings, RunSpec, Subsets, DEFAULT_RUNS,
};
pub use run_dag::RunDag;
pub use runner::{
    aggregate, run_ensemble, run_ensemble_em, run_ensemble_only, CacheMode, EmRuns, EnsembleResult,
    Event, Outcome, RunOptions,
};
pub use threshold::{auto_threshold, threshold_dag, threshold_dag_with, Presence, Thresholded};
