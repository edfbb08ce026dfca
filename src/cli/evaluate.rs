//! `bnlab evaluate --network NET.bif --data TEST.csv --target NODE [--evidence-nodes A,B,..]`

use std::path::PathBuf;

use bnlab::data::csv::read_discrete;
use bnlab::infer::{classify, ConfusionMatrix};
use bnlab::network::bif;
use bnlab::{Error, Result};

use super::output::print_json;

/// Arguments of `evaluate`.
#[derive(clap::Args, Debug)]
pub struct EvaluateArgs {
    /// The network (BIF).
    #[arg(long)]
    pub network: PathBuf,
    /// Test data (CSV of state labels; columns are network variables and include the target).
    #[arg(long)]
    pub data: PathBuf,
    /// The variable to predict.
    #[arg(long)]
    pub target: String,
    /// Evidence nodes, comma separated (default: every other network node in the CSV).
    #[arg(long)]
    pub evidence_nodes: Option<String>,
}

/// Runs `evaluate`.
pub fn run(a: &EvaluateArgs, json: bool) -> Result<()> {
    let t0 = std::time::Instant::now();
    let net = bif::read_bif(&a.network)?;
    let data = read_discrete(&a.data, Some(&net))?;
    let nodes: Option<Vec<String>> = a.evidence_nodes.as_ref().map(|s| {
        s.split(',')
            .map(|x| x.trim().to_string())
            .filter(|x| !x.is_empty())
            .collect()
    });
    let c = classify(&net, &data, &a.target, nodes.as_deref())?;
    let truth = c.truth.as_ref().ok_or_else(|| {
        Error::inconsistent(format!(
            "{}: no column '{}', so predictions cannot be evaluated",
            a.data.display(),
            a.target
        ))
    })?;
    let m = ConfusionMatrix::from_posteriors(&c.target, c.states.clone(), truth, &c.posteriors)?;
    let secs = t0.elapsed().as_secs_f64();
    if json {
        let mut v = serde_json::to_value(&m).map_err(|e| Error::internal(e.to_string()))?;
        if let Some(o) = v.as_object_mut() {
            o.insert("evidence_nodes".into(), serde_json::json!(c.evidence_nodes));
            o.insert(
                "requisite_nodes".into(),
                serde_json::json!(c.requisite_nodes),
            );
            o.insert("distinct_evidence".into(), serde_json::json!(c.distinct));
            o.insert("seconds".into(), serde_json::json!(secs));
        }
        print_json(&v);
    } else {
        println!(
            "{} on {} rows of {}: accuracy {:.4}",
            m.target,
            m.rows(),
            a.data.display(),
            m.accuracy()
        );
        println!("  evidence: {}", c.evidence_nodes.join(", "));
        println!("  the target depends on: {}", c.requisite_nodes.join(", "));
        let w = m.states.iter().map(String::len).max().unwrap_or(4).max(9);
        let header: Vec<String> = m.states.iter().map(|s| format!("{s:>w$}")).collect();
        println!("  {:<w$}  {}   accuracy", "true\\pred", header.join(" "));
        let per = m.per_state();
        for (i, s) in m.states.iter().enumerate() {
            let cells: Vec<String> = m.counts[i].iter().map(|c| format!("{c:>w$}")).collect();
            let acc = per[i].map_or("-".to_string(), |x| format!("{x:.4}"));
            println!("  {s:<w$}  {}   {acc}", cells.join(" "));
        }
        println!("  mean posterior per true state:");
        for (i, s) in m.states.iter().enumerate() {
            let cells: Vec<String> = m.mean_posterior[i]
                .iter()
                .map(|p| format!("{p:>w$.4}"))
                .collect();
            println!("  {s:<w$}  {}", cells.join(" "));
        }
    }
    Ok(())
}
