//! `bnlab infer --network NET.bif --query NODE [--evidence A=x,B=y] [--soft A=0.2:0.8]`

use std::path::PathBuf;

use bnlab::infer::{Evidence, Finding, JunctionTree};
use bnlab::network::bif;
use bnlab::Result;

use super::output::print_json;

/// Arguments of `infer`.
#[derive(clap::Args, Debug)]
pub struct InferArgs {
    /// The network (BIF).
    #[arg(long)]
    pub network: PathBuf,
    /// The variable whose posterior is wanted.
    #[arg(long)]
    pub query: String,
    /// Hard evidence: NODE=STATE, comma separated.
    #[arg(long, default_value = "")]
    pub evidence: String,
    /// Soft (likelihood) evidence: NODE=w1:w2:.. in state order, comma separated.
    #[arg(long, default_value = "")]
    pub soft: String,
}

/// Runs `infer`.
pub fn run(a: &InferArgs, json: bool) -> Result<()> {
    let net = bif::read_bif(&a.network)?;
    let q = net.require(&a.query)?;
    let ev = Evidence::parse(&net, &a.evidence, &a.soft)?;
    let jt = JunctionTree::compile(&net)?;
    let res = jt.query(q, &ev).map_err(|e| {
        if ev.is_empty() {
            e
        } else {
            let evidence = describe(&net, &ev).join(", ");
            e.map_message(|m| format!("{m} (evidence: {evidence})"))
        }
    })?;
    let var = &net.variables[q];
    if json {
        let mut hard = serde_json::Map::new();
        let mut soft = serde_json::Map::new();
        for (v, f) in ev.iter() {
            let x = &net.variables[v];
            match f {
                Finding::Hard(s) => {
                    hard.insert(x.name.clone(), serde_json::json!(x.states[*s]));
                }
                Finding::Soft(w) => {
                    soft.insert(x.name.clone(), serde_json::json!(w));
                }
            }
        }
        let mut post = serde_json::Map::new();
        for (s, p) in var.states.iter().zip(&res.posterior) {
            post.insert(s.clone(), serde_json::json!(p));
        }
        print_json(&serde_json::json!({
            "query": var.name,
            "evidence": hard,
            "soft": soft,
            "posterior": post,
            "log_evidence": res.log_evidence,
        }));
    } else {
        let given = describe(&net, &ev);
        if given.is_empty() {
            println!("P({})", var.name);
        } else {
            println!("P({} | {})", var.name, given.join(", "));
        }
        let w = var.states.iter().map(String::len).max().unwrap_or(1);
        for (s, p) in var.states.iter().zip(&res.posterior) {
            println!("  {s:<w$}  {p:.6}");
        }
        println!("  ln P(evidence) = {:.6}", res.log_evidence);
    }
    Ok(())
}

/// `A=x` for hard findings, `A~(w1:w2)` for soft ones.
fn describe(net: &bnlab::network::BayesNet, ev: &Evidence) -> Vec<String> {
    ev.iter()
        .map(|(v, f)| {
            let x = &net.variables[v];
            match f {
                Finding::Hard(s) => format!("{}={}", x.name, x.states[*s]),
                Finding::Soft(w) => format!(
                    "{}~({})",
                    x.name,
                    w.iter()
                        .map(|y| y.to_string())
                        .collect::<Vec<_>>()
                        .join(":")
                ),
            }
        })
        .collect()
}
