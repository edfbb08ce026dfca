//! `bnlab sample MODEL -n N [--seed S] -o OUT.csv`
//!
//! MODEL is a BIF network (`.bif`: a CSV of state labels) or a generative mixed model
//! (`.ron`: discrete labels and numeric columns, continuous nodes' states hidden).

use std::path::{Path, PathBuf};

use bnlab::data::csv::write_discrete_file;
use bnlab::network::generative::{GenerativeModel, DEFAULT_DIGITS};
use bnlab::network::{bif, sample};
use bnlab::{Error, Result};

use super::output::{outln, print_json};

/// Arguments of `sample`.
#[derive(clap::Args, Debug)]
pub struct SampleArgs {
    /// The model: a BIF network (.bif) or a generative mixed model (.ron).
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
    /// Significant digits of numeric cells (generative models only; default 6).
    #[arg(long, value_parser = clap::value_parser!(u8).range(1..=17))]
    pub digits: Option<u8>,
    /// Also write every node's state (hidden ones included) as a CSV of labels
    /// (generative models only).
    #[arg(long)]
    pub states: Option<PathBuf>,
}

fn is_ron(p: &Path) -> bool {
    p.extension().is_some_and(|e| e.eq_ignore_ascii_case("ron"))
}

/// Runs `sample`.
pub fn run(a: &SampleArgs, json: bool) -> Result<()> {
    let t0 = std::time::Instant::now();
    let (nodes, columns) = if is_ron(&a.model) {
        let model = GenerativeModel::read(&a.model)?;
        let digits = a.digits.map_or(DEFAULT_DIGITS, usize::from);
        let columns = model.sample(0, a.seed)?.header().len();
        match &a.states {
            // Streamed: rows are written as they are drawn, in constant memory.
            None => bnlab::io_util::write_atomic(&a.out, |f| {
                model.sample_csv_to(a.rows, a.seed, digits, f)
            })?,
            // The hidden states go to a second file: the sample is held in memory.
            Some(p) => {
                let (table, states) = model.sample_with_states(a.rows, a.seed)?;
                table.write_csv_file(&a.out, digits)?;
                write_discrete_file(&states, p)?;
            }
        }
        (model.names(), columns)
    } else {
        if a.states.is_some() {
            return Err(Error::bad_param(
                "--states is for generative models (.ron); a BIF network's states are its columns",
            ));
        }
        if a.digits.is_some() {
            return Err(Error::bad_param(
                "--digits is for generative models (.ron); a BIF network has no numeric columns",
            ));
        }
        let net = bif::read_bif(&a.model)?;
        // Streamed: rows are written as they are drawn, in constant memory.
        bnlab::io_util::write_atomic(&a.out, |f| sample::sample_csv_to(&net, a.rows, a.seed, f))?;
        (net.names(), net.n())
    };
    let secs = t0.elapsed().as_secs_f64();
    if json {
        print_json(&serde_json::json!({
            "model": a.model.display().to_string(),
            "rows": a.rows,
            "seed": a.seed,
            "out": a.out.display().to_string(),
            "nodes": nodes,
            "columns": columns,
            "seconds": secs,
        }))?;
    } else {
        outln!(
            "wrote {} rows of {} nodes ({columns} columns) to {} ({secs:.3} s)",
            a.rows,
            nodes.len(),
            a.out.display()
        );
    }
    Ok(())
}
