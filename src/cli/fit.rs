//! `bnlab fit --data D.csv --network DAG.bif [--prior mle|bdeu:ESS|k:ALPHA] -o FITTED.bif`

use std::path::{Path, PathBuf};

use bnlab::infer::fit::{fit, log_likelihood, Prior};
use bnlab::network::{bif, dot, Dag};
use bnlab::Result;

use super::output::print_json;

/// Arguments of `fit`.
#[derive(clap::Args, Debug)]
pub struct FitArgs {
    /// Data (CSV of state labels, one column per node).
    #[arg(long)]
    pub data: PathBuf,
    /// The structure: a network (BIF; its CPTs are ignored) or a DOT digraph.
    #[arg(long)]
    pub network: PathBuf,
    /// mle | bdeu[:ESS] | k:ALPHA (a constant pseudo-count)
    #[arg(long, default_value = "mle")]
    pub prior: String,
    /// Empty cells in the data: `error`, or `drop` (remove rows with an empty cell,
    /// reporting how many on stderr).
    #[arg(long, default_value = "error")]
    pub missing: String,
    /// Output network (BIF).
    #[arg(short = 'o', long = "out")]
    pub out: PathBuf,
}

/// The structure file: node names, DAG, network name and, for BIF, the declared network.
fn read_structure(
    path: &Path,
) -> Result<(Vec<String>, Dag, String, Option<bnlab::network::BayesNet>)> {
    let is_dot = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("dot") || e.eq_ignore_ascii_case("gv"));
    let stem = path
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("fitted")
        .to_string();
    if is_dot {
        let (names, dag) = dot::read_structure(path)?;
        return Ok((names, dag, stem, None));
    }
    let net = bif::read_bif(path)?;
    let name = if net.name.is_empty() || net.name == "unknown" {
        stem
    } else {
        net.name.clone()
    };
    Ok((net.names(), net.dag.clone(), name, Some(net)))
}

/// Runs `fit`.
pub fn run(a: &FitArgs, json: bool) -> Result<()> {
    let prior = Prior::parse(&a.prior)?;
    let (names, dag, name, net) = read_structure(&a.network)?;
    let data = bnlab::data::Missing::parse(&a.missing)?
        .read_discrete(&a.data, net.as_ref().map(|n| n as _), |m| {
            eprintln!("warning: {m}")
        })?
        .into_aligned(&names)?;
    for w in bnlab::data::csv::continuous_warnings(&data) {
        eprintln!("warning: {w}");
    }
    if let Some(note) = bnlab::score::counts::sparse_counting_note(&data) {
        eprintln!("note: {note}");
    }
    let mut fitted = fit(&data, &dag, prior)?;
    fitted.net.name = name;
    bnlab::io_util::write_string_atomic(&a.out, &bif::write_bif(&fitted.net))?;
    let ll = log_likelihood(&fitted.net, &data)?;
    if json {
        let mut unseen = serde_json::Map::new();
        for (n, &u) in names.iter().zip(&fitted.unseen) {
            unseen.insert(n.clone(), serde_json::json!(u));
        }
        print_json(&serde_json::json!({
            "out": a.out.display().to_string(),
            "prior": prior.to_string(),
            "rows": data.rows(),
            "nodes": names,
            "free_parameters": fitted.net.free_parameters(),
            "log_likelihood": if ll.is_finite() { serde_json::json!(ll) } else { serde_json::Value::Null },
            "unseen": unseen,
        }));
    } else {
        println!(
            "fitted {} nodes ({} free parameters) on {} rows with prior {prior}; wrote {}",
            names.len(),
            fitted.net.free_parameters(),
            data.rows(),
            a.out.display()
        );
        println!("  log-likelihood {ll:.4}");
        for (n, &u) in names.iter().zip(&fitted.unseen) {
            if u > 0 {
                println!("  {n}: {u} parent configuration(s) never seen (uniform)");
            }
        }
    }
    Ok(())
}
