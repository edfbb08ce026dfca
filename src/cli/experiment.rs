//! `bnlab experiment NAME [--quick] [--threads T] [--seed S] [--column-seed C] [--data-dir DIR]`

use std::path::PathBuf;

use bnlab::experiment::{self, Options};
use bnlab::Result;

use super::output::{out, print_json};

/// Arguments of `experiment`.
#[derive(clap::Args, Debug)]
pub struct ExperimentArgs {
    /// incinerator | car | insurance | grasp | beyond | alarm | missing
    pub name: String,
    /// A CI-sized run (a few seconds) instead of the full one.
    #[arg(long)]
    pub quick: bool,
    /// Worker threads (0: one per core); results do not depend on it.
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// The seed every data set and run is derived from.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// The seed of every data set's column permutation (default: derived from --seed); the
    /// tables do not depend on it.
    #[arg(long)]
    pub column_seed: Option<u64>,
    /// The data directory (the crate's `data/`).
    #[arg(long, default_value = "data")]
    pub data_dir: PathBuf,
}

/// Runs `experiment`.
pub fn run(a: &ExperimentArgs, json: bool) -> Result<()> {
    let o = Options {
        quick: a.quick,
        threads: a.threads,
        seed: a.seed,
        data_dir: a.data_dir.clone(),
        column_seed: a.column_seed,
    };
    let r = experiment::run(&a.name, &o)?;
    if json {
        print_json(&r.to_json())?;
    } else {
        out!("{}", r.to_markdown());
    }
    Ok(())
}
