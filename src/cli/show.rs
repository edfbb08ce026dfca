//! `bnlab show NET [--target NODE] [--truth TRUE] [--svg [-o FILE]]`: the layered drawing of
//! a network (DOT, BIF, or a session's thresholded DAG) as text (the same drawing as the
//! TUI's DAG pane), for pasting into a report, or with `--svg` as an SVG figure
//! (`bnlab::figure::dag_svg`, the same layout) to stdout or `-o FILE` (written atomically).

use std::path::PathBuf;

use bnlab::figure::{dag_svg, share_labels, DagFigure};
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
    /// Write the drawing as an SVG figure instead of text (a session's arcs are labelled
    /// with their shares).
    #[arg(long)]
    pub svg: bool,
    /// With `--svg`: the file to write (default: stdout).
    #[arg(short = 'o', long = "out", requires = "svg")]
    pub out: Option<PathBuf>,
}

/// Runs `show`.
pub fn run(a: &ShowArgs, json: bool) -> Result<()> {
    let net = read_network(&a.network)?;
    let (names, dag) = (net.names.clone(), net.dag.clone());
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
    if a.svg {
        let mut fig = DagFigure::versus("the truth");
        if let Some(m) = &net.matrix {
            fig.labels = share_labels(&dag, &m.share);
            fig.notes.push(format!(
                "arc labels: share of the {} runs with the arc",
                m.runs
            ));
        }
        let svg = dag_svg(&dag, &names, &marks, &fig);
        match &a.out {
            Some(p) => bnlab::io_util::write_string_atomic(p, &svg)?,
            None => print!("{svg}"),
        }
        if json {
            if let Some(p) = &a.out {
                print_json(&serde_json::json!({
                    "network": a.network.display().to_string(),
                    "svg": p.display().to_string(),
                    "bytes": svg.len(),
                }))?;
            }
        }
        return Ok(());
    }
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
