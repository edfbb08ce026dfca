//! `bnlab score --data D.csv --network NET.bif [--score S] [--missing error|drop]`

use std::path::PathBuf;

use bnlab::data::Missing;
use bnlab::network::bif;
use bnlab::score::{ScoreKind, Scorer};
use bnlab::Result;

use super::output::{outln, print_json};

/// Arguments of `score`.
#[derive(clap::Args, Debug)]
pub struct ScoreArgs {
    /// Data (CSV of state labels; columns named like the network's variables).
    #[arg(long)]
    pub data: PathBuf,
    /// The network whose structure is scored (BIF).
    #[arg(long)]
    pub network: PathBuf,
    /// bic | aic | k2 | bdeu[:ESS] | ll
    #[arg(long, default_value = "bic", value_parser = ScoreKind::parse)]
    pub score: ScoreKind,
    /// Empty cells: `error` (naming the cell) or `drop` (listwise deletion: rows with an
    /// empty cell are removed, and stderr says how many)
    #[arg(long, default_value = "error", value_parser = Missing::parse)]
    pub missing: Missing,
}

/// Runs `score`.
pub fn run(a: &ScoreArgs, json: bool) -> Result<()> {
    let kind = a.score;
    let net = bif::read_bif(&a.network)?;
    let data = a
        .missing
        .read_discrete(&a.data, Some(&net), |m| eprintln!("warning: {m}"))?
        .into_aligned(&net.names())?;
    let scorer = Scorer::new(&data, kind);
    let nodes = scorer.node_scores(&net.dag);
    let total: f64 = nodes.iter().sum();
    if json {
        let mut map = serde_json::Map::new();
        for (name, s) in net.names().into_iter().zip(&nodes) {
            map.insert(name, serde_json::json!(s));
        }
        print_json(&serde_json::json!({
            "score": kind.name(),
            "total": total,
            "nodes": map,
            "rows": data.rows(),
        }))?;
    } else {
        outln!(
            "{} of {} on {} rows",
            kind,
            a.network.display(),
            data.rows()
        );
        let w = net
            .names()
            .iter()
            .map(String::len)
            .max()
            .unwrap_or(4)
            .max(4);
        for (v, s) in nodes.iter().enumerate() {
            let parents: Vec<&str> = net.dag.parents(v).iter().map(|&p| data.name(p)).collect();
            outln!(
                "  {:<w$}  {:>14.4}  | {}",
                data.name(v),
                s,
                parents.join(", ")
            );
        }
        outln!("  {:<w$}  {:>14.4}", "total", total);
    }
    Ok(())
}
