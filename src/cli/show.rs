//! `bnlab show NET [--target NODE] [--truth TRUE]`: the layered drawing of a network (DOT,
//! BIF, or a session's thresholded DAG) as text (the same drawing as the TUI's DAG pane), for
//! pasting into a report.

use std::path::PathBuf;

use bnlab::network::draw::{self, Highlight, Marks};
use bnlab::session::reference::read_network;
use bnlab::{Error, Result};

use super::output::{out, print_json};

/// Arguments of `show`.
#[derive(clap::Args, Debug)]
pub struct ShowArgs {
    /// The network: BIF, DOT, or a session (.ron: the DAG its edge matrix and settings give).
    pub network: PathBuf,
    /// Mark this node and its Markov blanket.
    #[arg(long)]
    pub target: Option<String>,
    /// Mark the arcs that differ from this network (BIF, DOT or a session, over the same node
    /// names): reversed and extra arcs, and missing ones drawn dashed.
    #[arg(long)]
    pub truth: Option<PathBuf>,
}

/// Runs `show`.
pub fn run(a: &ShowArgs, json: bool) -> Result<()> {
    let net = read_network(&a.network)?;
    let (names, dag) = (net.names, net.dag);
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
            let t = read_network(p)?;
            let (tn, td) = (t.names, t.dag);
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
        )?;
    } else {
        out!("{text}");
    }
    Ok(())
}
