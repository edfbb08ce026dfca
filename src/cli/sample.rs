//! `bnlab sample MODEL -n N [--seed S] -o OUT.csv`

use std::path::PathBuf;

use bnlab::data::csv::write_discrete_file;
use bnlab::network::{bif, sample};
use bnlab::Result;

use super::output::print_json;

/// Arguments of `sample`.
#[derive(clap::Args, Debug)]
pub struct SampleArgs {
    /// The model: a BIF network.
    pub model: PathBuf,
    /// Number of rows.
    #[arg(short = 'n', long = "rows")]
    pub rows: usize,
    /// Seed of the random generator (ChaCha8; same seed, same rows on every machine).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output CSV file.
    #[arg(short = 'o', long = "out")]
    pub out: PathBuf,
}

/// Runs `sample`.
pub fn run(a: &SampleArgs, json: bool) -> Result<()> {
    let t0 = std::time::Instant::now();
    let net = bif::read_bif(&a.model)?;
    let data = sample::sample(&net, a.rows, a.seed)?;
    write_discrete_file(&data, &a.out)?;
    let secs = t0.elapsed().as_secs_f64();
    if json {
        print_json(&serde_json::json!({
            "model": a.model.display().to_string(),
            "rows": a.rows,
            "seed": a.seed,
            "out": a.out.display().to_string(),
            "nodes": data.names(),
            "seconds": secs,
        }));
    } else {
        println!(
            "wrote {} rows of {} nodes to {} ({secs:.3} s)",
            a.rows,
            data.n(),
            a.out.display()
        );
    }
    Ok(())
}
