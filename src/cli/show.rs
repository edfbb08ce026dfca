//! `bnlab show NET.dot|NET.bif [--target NODE] [--truth TRUE.bif|dot]`: the layered drawing
//! of a network as text (the same drawing as the TUI's DAG pane), for pasting into a report.

use std::path::PathBuf;

use bnlab::network::dot::read_structure;
use bnlab::network::draw::{self, Highlight, Marks};
use bnlab::{Error, Result};

use super::output::print_json;

/// Arguments of `show`.
#[derive(clap::Args, Debug)]
pub struct ShowArgs {
    /// The network (BIF or DOT).
    pub network: PathBuf,
    /// Mark this node and its Markov blanket.
    #[arg(long)]
    pub target: Option<String>,
    /// Mark the arcs that differ from this network (BIF or DOT over the same node names).
    #[arg(long)]
    pub truth: Option<PathBuf>,
}

/// Runs `show`.
pub fn run(a: &ShowArgs, json: bool) -> Result<()> {
    let (names, dag) = read_structure(&a.network)?;
    let target = a
        .target
        .as_ref()
        .map(|t| {
            names
                .iter()
                .position(|n| n == t)
                .ok_or_else(|| Error::Unknown {
                    kind: "node",
                    name: t.clone(),
                    hint: Some(format!("{} has: {}", a.network.display(), names.join(", "))),
                })
        })
        .transpose()?;
    let truth = a
        .truth
        .as_ref()
        .map(|p| {
            let (tn, td) = read_structure(p)?;
            td.remap(&tn, &names, |(x, y), _| {
                Error::inconsistent(format!(
                    "{}: arc {} -> {} names a node {} does not have",
                    p.display(),
                    tn[x],
                    tn[y],
                    a.network.display()
                ))
            })
        })
        .transpose()?;
    let marks = Marks::new(
        &dag,
        &Highlight {
            target,
            reference: truth.as_ref(),
            ..Highlight::default()
        },
    );
    let text = draw::to_text(&dag, &names, &marks, "the truth");
    if json {
        print_json(
            &serde_json::json!({ "network": a.network.display().to_string(), "drawing": text }),
        );
    } else {
        print!("{text}");
    }
    Ok(())
}
