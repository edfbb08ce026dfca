//! `bnlab learn --data D.csv --algo ALGO [--score S] [--root NODE] [--order A,B,..]
//! [--max-parents K] [--restarts R] [--seed S] [--forbid A-B,..] [--require A-B,..]
//! [--truth NET.bif]`

use std::path::PathBuf;
use std::time::Instant;

use bnlab::data::csv::read_discrete;
use bnlab::data::dataset::Dataset;
use bnlab::learn::{Algo, Constraints, LearnContext};
use bnlab::network::bif;
use bnlab::network::dag::Dag;
use bnlab::score::{ScoreKind, Scorer};
use bnlab::{Error, Result};

use super::output::print_json;

/// Arguments of `learn`.
#[derive(clap::Args, Debug)]
pub struct LearnArgs {
    /// Data (CSV of state labels).
    #[arg(long)]
    pub data: PathBuf,
    /// mwst | k2 | hc | tabu | gs-mwst | pc | exact | order-search
    #[arg(long)]
    pub algo: String,
    /// bic | aic | k2 | bdeu[:ESS] | ll
    #[arg(long, default_value = "bic")]
    pub score: String,
    /// Root node of the MWST (mwst, k2, gs-mwst).
    #[arg(long)]
    pub root: Option<String>,
    /// Node order for k2, comma separated (every node once).
    #[arg(long)]
    pub order: Option<String>,
    /// Maximum number of parents per node.
    #[arg(long)]
    pub max_parents: Option<usize>,
    /// Random restarts (tabu, gs-mwst).
    #[arg(long)]
    pub restarts: Option<usize>,
    /// Seed of the run.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Forbidden arcs, `A-B` (A -> B), comma separated.
    #[arg(long)]
    pub forbid: Option<String>,
    /// Required arcs, `A-B` (A -> B), comma separated.
    #[arg(long)]
    pub require: Option<String>,
    /// Ground-truth network (BIF): report missing / extra / reversed arcs and SHD.
    #[arg(long)]
    pub truth: Option<PathBuf>,
}

/// Parses `A-B,C-D` (or `A->B`) into arcs; a name may itself contain `-`: the split is the
/// first one whose two sides are both node names.
fn parse_arcs(spec: &str, data: &Dataset, flag: &str) -> Result<Vec<(usize, usize)>> {
    let mut arcs = Vec::new();
    for item in spec.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let arc = item
            .match_indices('-')
            .find_map(|(i, _)| {
                let a = item[..i].trim();
                let b = item[i + 1..].trim();
                let b = b.strip_prefix('>').unwrap_or(b).trim();
                Some((data.index_of(a)?, data.index_of(b)?))
            })
            .ok_or_else(|| {
                Error::invalid(format!(
                    "--{flag}: '{item}' is not an arc A-B between two nodes of {}",
                    "the data"
                ))
            })?;
        arcs.push(arc);
    }
    Ok(arcs)
}

/// Arc differences against a ground truth (DESIGN.md §3: SHD over unordered pairs).
fn truth_diff(truth: &Dag, learned: &Dag) -> serde_json::Value {
    let (mut missing, mut extra, mut reversed) = (0, 0, 0);
    for a in 0..truth.n() {
        for b in a + 1..truth.n() {
            match (truth.adjacent(a, b), learned.adjacent(a, b)) {
                (true, false) => missing += 1,
                (false, true) => extra += 1,
                (true, true) if truth.has_edge(a, b) != learned.has_edge(a, b) => reversed += 1,
                _ => {}
            }
        }
    }
    serde_json::json!({
        "shd": missing + extra + reversed,
        "missing": missing,
        "extra": extra,
        "reversed": reversed,
    })
}

fn usage(flag: &str, algos: &str) -> Error {
    Error::invalid(format!("--{flag} applies to {algos} only"))
}

/// Builds the algorithm with the options that apply to it.
fn algo(a: &LearnArgs, data: &Dataset) -> Result<Algo> {
    let mut algo = Algo::from_name(&a.algo)?;
    let root = a.root.as_deref().map(|r| data.require(r)).transpose()?;
    let order = a
        .order
        .as_deref()
        .map(|o| {
            o.split(',')
                .map(|s| data.require(s.trim()))
                .collect::<Result<Vec<usize>>>()
        })
        .transpose()?;
    match &mut algo {
        Algo::Mwst(p) => p.root = root,
        Algo::K2(p) => {
            p.root = root;
            p.order = order.clone();
        }
        Algo::GsMwst(p) => {
            p.root = root;
            p.restarts = a.restarts.unwrap_or(p.restarts);
        }
        Algo::Tabu(p) => p.restarts = a.restarts.unwrap_or(p.restarts),
        _ => {}
    }
    let name = algo.name();
    if root.is_some() && !matches!(name, "mwst" | "k2" | "gs-mwst") {
        return Err(usage("root", "mwst, k2 and gs-mwst"));
    }
    if order.is_some() && name != "k2" {
        return Err(usage("order", "k2"));
    }
    if a.restarts.is_some() && !matches!(name, "tabu" | "gs-mwst") {
        return Err(usage("restarts", "tabu and gs-mwst"));
    }
    Ok(algo)
}

/// Runs `learn`.
pub fn run(a: &LearnArgs, json: bool) -> Result<()> {
    let kind = ScoreKind::parse(&a.score)?;
    let truth = a.truth.as_ref().map(bif::read_bif).transpose()?;
    let data = match &truth {
        Some(net) => read_discrete(&a.data, Some(net))?.aligned_to(&net.names())?,
        None => read_discrete(&a.data, None)?,
    };
    let algo = algo(a, &data)?;
    let constraints = Constraints {
        forbidden: a
            .forbid
            .as_deref()
            .map(|s| parse_arcs(s, &data, "forbid"))
            .transpose()?
            .unwrap_or_default(),
        required: a
            .require
            .as_deref()
            .map(|s| parse_arcs(s, &data, "require"))
            .transpose()?
            .unwrap_or_default(),
        max_parents: a.max_parents,
    };
    let scorer = Scorer::new(&data, kind);
    let mut ctx = LearnContext::new(&scorer, &constraints);
    ctx.seed = a.seed;
    let t = Instant::now();
    let r = algo.learn(&ctx)?;
    let seconds = t.elapsed().as_secs_f64();
    let names = data.names();
    let edges = r.dag.edges();
    let diff = truth.as_ref().map(|net| truth_diff(&net.dag, &r.dag));
    if json {
        let mut v = serde_json::json!({
            "algo": algo.name(),
            "nodes": names,
            "edges": edges.iter().map(|&(x, y)| [&names[x], &names[y]]).collect::<Vec<_>>(),
            "score": r.score,
            "seconds": seconds,
            "score_kind": kind.name(),
            "iterations": r.iterations,
        });
        if !r.undirected.is_empty() {
            v["undirected"] = serde_json::json!(r
                .undirected
                .iter()
                .map(|&(x, y)| [&names[x], &names[y]])
                .collect::<Vec<_>>());
        }
        if let Some(order) = &r.order {
            v["order"] = serde_json::json!(order.iter().map(|&x| &names[x]).collect::<Vec<_>>());
        }
        if let Some(d) = diff {
            v["truth"] = d;
        }
        print_json(&v);
    } else {
        println!(
            "{} on {} ({} rows, {} nodes): {} arcs, {} = {:.4}, {:.3} s",
            algo.name(),
            a.data.display(),
            data.rows(),
            data.n(),
            edges.len(),
            kind,
            r.score,
            seconds
        );
        for &(x, y) in &edges {
            println!("  {} -> {}", names[x], names[y]);
        }
        for &(x, y) in &r.undirected {
            println!("  {} -- {}", names[x], names[y]);
        }
        if let Some(d) = diff {
            println!(
                "truth: shd {} (missing {}, extra {}, reversed {})",
                d["shd"], d["missing"], d["extra"], d["reversed"]
            );
        }
    }
    Ok(())
}
