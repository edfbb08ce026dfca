//! `bnlab compare A B [--common] [--top N]`: two networks (DOT, BIF or sessions) compared
//! arc by arc, B as the reference: the SHD and the CPDAG SHD, the arcs only in A, only in B
//! and reversed, and, for two sessions, the edge-matrix cells whose shares differ most.

use std::path::PathBuf;

use bnlab::session::reference::{compare_networks, read_network, NetworkComparison};
use bnlab::Result;

use super::output::{out, print_json};

/// Arguments of `compare`.
#[derive(clap::Args, Debug)]
pub struct CompareArgs {
    /// The first network: DOT, BIF, or a session (.ron: its thresholded DAG).
    pub a: PathBuf,
    /// The second network (the reference), the same kinds.
    pub b: PathBuf,
    /// Compare over the nodes both have when their node sets differ (a warning names the
    /// others); without it different node sets are an error.
    #[arg(long)]
    pub common: bool,
    /// For two sessions: how many of the edge-matrix cells that differ most to list.
    #[arg(long, default_value_t = 10)]
    pub top: usize,
}

/// Runs `compare`.
pub fn run(a: &CompareArgs, json: bool) -> Result<()> {
    let na = read_network(&a.a)?;
    let nb = read_network(&a.b)?;
    let c = compare_networks(&na, &nb, a.common, a.top)?;
    if !c.only_a.is_empty() || !c.only_b.is_empty() {
        eprintln!(
            "warning: compared over the {} nodes both have; left out (with their arcs): only in \
             {}: {}; only in {}: {}",
            c.names.len(),
            a.a.display(),
            list(&c.only_a),
            a.b.display(),
            list(&c.only_b)
        );
    }
    if json {
        print_json(&c.to_json(&na, &nb))?;
    } else {
        out!("{}", text(&c, &na, &nb));
    }
    Ok(())
}

fn list(v: &[String]) -> String {
    if v.is_empty() {
        "-".into()
    } else {
        v.join(", ")
    }
}

/// The text report.
fn text(
    c: &NetworkComparison,
    a: &bnlab::session::reference::Network,
    b: &bnlab::session::reference::Network,
) -> String {
    let names = &c.names;
    let arcs = |v: &[(usize, usize)]| -> String {
        if v.is_empty() {
            "-".into()
        } else {
            v.iter()
                .map(|&(x, y)| format!("{} -> {}", names[x], names[y]))
                .collect::<Vec<_>>()
                .join(", ")
        }
    };
    let k = &c.comparison;
    let mut out = String::new();
    for (tag, n) in [("A", a), ("B", b)] {
        out.push_str(&format!(
            "{tag}: {} ({}, {} nodes, {} arcs)\n",
            n.path.display(),
            n.format.name(),
            n.names.len(),
            n.dag.edge_count()
        ));
    }
    let verdict = if k.exact {
        ", identical"
    } else if k.cpdag_shd == 0 {
        ", Markov equivalent"
    } else {
        ""
    };
    out.push_str(&format!(
        "SHD {} (only in A {}, only in B {}, reversed {}), CPDAG SHD {}{verdict}, over {} nodes\n",
        k.shd,
        k.extra,
        k.missing,
        k.reversed,
        k.cpdag_shd,
        names.len()
    ));
    out.push_str(&format!("  only in A: {}\n", arcs(&k.extra_arcs)));
    out.push_str(&format!("  only in B: {}\n", arcs(&k.missing_arcs)));
    out.push_str(&format!(
        "  reversed:  {} (as in A)\n",
        arcs(&c.reversed_in_a())
    ));
    if let Some(cells) = &c.cells {
        if cells.is_empty() {
            out.push_str("edge matrices: every shared cell has the same share\n");
        } else {
            out.push_str("edge-matrix cells that differ most (share in A, in B, difference):\n");
            let w = cells
                .iter()
                .map(|d| d.from.chars().count() + d.to.chars().count() + 4)
                .max()
                .unwrap_or(0);
            for d in cells {
                out.push_str(&format!(
                    "  {:<w$}  {:>4.0}%  {:>4.0}%  {:>+5.0}\n",
                    format!("{} -> {}", d.from, d.to),
                    d.a * 100.0,
                    d.b * 100.0,
                    (d.a - d.b) * 100.0
                ));
            }
        }
    }
    out
}
