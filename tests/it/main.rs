//! Integration tests: one binary, one module per area.

mod bif;
mod cli;
mod common;
mod compare_cpdag;
mod continuous;
mod exact_order;
mod generative;
mod inference;
mod learners;
mod pc;
mod scores;
