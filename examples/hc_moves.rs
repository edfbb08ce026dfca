//! The single-arc neighbourhood of a DAG on data, scored by brute force (benches/HC_PYAGRUM.md).
//!
//! Run: `cargo run --release --example hc_moves DATA.csv DAG.dot [TOP]`. For every legal move
//! of `hill_climb::legal_moves` (add, delete, reverse; no constraints) the new DAG's changed
//! families are scored with `Scorer::compute`, without hill climbing's delta table, and the
//! `TOP` best moves (default 10) are printed with their deltas (BIC, natural log), followed by
//! how many moves improve the score at all (delta > 0) and by more than hill climbing's
//! stopping tolerance (`improvement_epsilon`). A DAG that hc returned must have no move above
//! the tolerance (a move there would be one hc missed); a DAG another tool returned is a local
//! optimum of hc's moves when it has none either.

// Examples are scripts: they may panic on a broken input and read top to bottom (Cargo.toml [lints]).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::too_many_lines)]

use bnlab::data::Missing;
use bnlab::learn::hill_climb::{improvement_epsilon, legal_moves, Move};
use bnlab::learn::Constraints;
use bnlab::network::dag::Dag;
use bnlab::network::dot::read_structure;
use bnlab::score::{ScoreKind, Scorer};

fn main() -> bnlab::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 3 {
        eprintln!("usage: hc_moves DATA.csv DAG.dot [TOP]");
        std::process::exit(2);
    }
    let top: usize = args
        .get(3)
        .map_or(10, |s| s.parse().expect("TOP is a number"));
    let data = Missing::Error.read_discrete(&args[1], None, |m| eprintln!("warning: {m}"))?;
    let (names, dag) = read_structure(&args[2])?;
    let dag = dag.remap(&names, data.names(), |_, v| {
        bnlab::Error::inconsistent(format!("node '{}' is not a column", names[v]))
    })?;
    let scorer = Scorer::with_cache(&data, ScoreKind::Bic, false);
    let local = scorer.node_scores(&dag);
    let total: f64 = local.iter().sum();
    // The new local score of `child` with `parents` changed by `f`.
    let family = |d: &Dag, child: usize| -> f64 {
        let mut ps = d.parents(child).to_vec();
        ps.sort_unstable();
        scorer.compute(child, &ps)
    };
    let mut scored: Vec<(f64, Move)> = legal_moves(&dag, &Constraints::default())
        .into_iter()
        .map(|m| {
            let mut d = dag.clone();
            m.apply(&mut d);
            let delta = match m {
                Move::Add(_, b) | Move::Delete(_, b) => family(&d, b) - local[b],
                Move::Reverse(a, b) => family(&d, a) - local[a] + family(&d, b) - local[b],
            };
            (delta, m)
        })
        .collect();
    scored.sort_by(|x, y| y.0.total_cmp(&x.0));
    let name = |v: usize| data.name(v);
    println!(
        "{} nodes, {} arcs, BIC {total:.3}, {} legal moves",
        dag.n(),
        dag.edge_count(),
        scored.len()
    );
    for (delta, m) in scored.iter().take(top) {
        let what = match *m {
            Move::Add(a, b) => format!("add {} -> {}", name(a), name(b)),
            Move::Delete(a, b) => format!("delete {} -> {}", name(a), name(b)),
            Move::Reverse(a, b) => format!("reverse {} -> {}", name(a), name(b)),
        };
        println!("{delta:+.6}  {what}");
    }
    let tol = improvement_epsilon(total);
    println!(
        "improving moves: {} above 0, {} above the tolerance {tol:.2e}",
        scored.iter().filter(|s| s.0 > 0.0).count(),
        scored.iter().filter(|s| s.0 > tol).count()
    );
    Ok(())
}
