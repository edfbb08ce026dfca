//! # bnlab
//!
//! Learning Bayesian-network structure from mixed continuous/discrete data, with an expert
//! in the loop. This crate is the core; the `bnlab` binary puts a thin CLI on top of it. With
//! the `tui` feature (the default) it also holds the terminal workbench, `tui`; without it
//! the library has no terminal code.
//!
//! Module map (`ARCHITECTURE.md` at the repository root, "Module map", has the files, main
//! types and data flow):
//!
//! | module | holds |
//! | --- | --- |
//! | [`error`] | `Error` with file / line / field context, `Result` |
//! | [`data`] | `Dataset` (column-major codes, soft weights), CSV in and out |
//! | [`network`] | `Dag`, CPDAG / PDAG extension, `BayesNet`, BIF, DOT, sampling, structure comparison |
//! | [`score`] | contingency counting, local scores (LL, BIC, AIC, K2, BDeu), the score cache |
//! | [`learn`] | structure learners behind one interface |
//! | [`prep`] | per-node preparation of continuous data: PCA, discretizers, soft weights |
//! | [`infer`] | parameter fitting, exact inference, classification, confusion matrices |
//! | [`ensemble`] | run plans, the deterministic parallel run engine, edge matrices, decomposition, threshold |
//! | [`experiment`] | the thesis experiments as markdown / JSON tables |
//! | [`figure`] | SVG figures: the DAG (from `network::draw`'s layout), edge and confusion heat maps, node plots |
//! | [`session`] | the session model, commands, compute stages, replay, RON io |
//! | [`shard`] | an ensemble split over machines: shards, part files, merge, SLURM job directories, a session's learning as shards |
//! | [`report`] | `bnlab report`: a session as one self-contained HTML page, and its figures as SVG files |
//! | [`io_util`] | safe output writes (atomic, devices, symlinks), bounded input reads |
//! | [`limits`] | the memory budget large requests are checked against |
//! | [`rng`] | the crate's seeded RNG |
//! | `tui` | (feature `tui`) the ratatui workbench: model, update loop, keymap, jobs, panes |

// Index loops over several parallel arrays read better than zipped iterators in numeric code.
#![allow(clippy::needless_range_loop)]

pub mod data;
pub mod ensemble;
pub mod error;
pub mod experiment;
pub mod figure;
pub mod infer;
pub mod io_util;
pub mod learn;
pub mod limits;
pub mod network;
pub mod prep;
pub mod report;
pub mod rng;
pub mod score;
pub mod session;
pub mod shard;
#[cfg(feature = "tui")]
pub mod tui;

pub use error::{Error, ErrorKind, ParamError, Result};
