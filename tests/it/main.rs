//! Integration tests: one binary, one module per area.

// Tests may unwrap and expect (a panic is a failing test), and a scenario reads best in one
// function (Cargo.toml [lints]).
#![allow(
    clippy::needless_range_loop,
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::too_many_lines
)]

mod bif;
mod boss;
mod browser;
mod bundle;
mod cli;
mod common;
mod compare_cli;
mod compare_cpdag;
mod continuous;
mod cv;
mod ensemble;
mod ensemble_cli;
mod exact_order;
mod experiment;
mod figure;
mod gaps;
mod generative;
mod generative_clg;
mod ges;
mod inference;
mod invariance;
mod learners;
mod missing_cv;
mod missing_em;
mod missing_em_ensemble;
mod missing_em_order;
mod missing_em_read;
mod missing_em_spec;
mod missing_session;
mod mixed_cli;
mod mixed_learn;
mod mixed_session;
mod modules;
mod one_state;
mod options;
mod param_errors;
mod pc;
mod predict;
mod predict_stored;
mod readme;
mod reliability;
mod reliability3;
mod report;
mod scaling;
mod scores;
mod search_quality;
mod sessions;
mod shards;
mod shards_em;
mod structural_em_counts;
#[cfg(feature = "tui")]
mod tui;
