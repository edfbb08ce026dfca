//! Scaling curves (issue 30 §2): `cargo bench --bench scaling` learns seeded random networks
//! of 100, 200, 500 and 1 000 nodes (about 1.5 arcs per node, in-degree ≤ 4, 2-4 states,
//! `benches/support/random_net.rs`) from 50 000 sampled rows with hc, tabu, GES and BOSS,
//! each case in a fresh process of its own (empty cache, its own peak memory), and prints a
//! Markdown table: arcs, BIC against the true DAG's BIC, SHD, CPDAG SHD, local scores, wall
//! and CPU seconds of the search, and the process's peak resident memory
//! (`benches/support/scaling.rs` does the work; `tests/it/scaling.rs` runs it at a tiny size).
//!
//! Environment: `SCALING_NODES` (default `100,200,500,1000`), `SCALING_ROWS` (50000),
//! `SCALING_METHODS` (`hc,tabu,ges,boss`; any `bnlab learn --algo` name), `SCALING_SEED` (1;
//! the network's, the sample's and the learner's seed), `SCALING_LIMIT` (600: wall seconds
//! after which a case is killed and recorded as such).

// Benches may panic on a broken fixture, and `criterion_main!` writes an undocumented `main` (Cargo.toml [lints]).
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::too_many_lines,
    missing_docs
)]

use std::time::Duration;

#[path = "support/scaling.rs"]
mod scaling;
use scaling::{line, run_child, Case, HEADER};

fn env_or(name: &str, default: &str) -> String {
    std::env::var(name).unwrap_or_else(|_| default.to_string())
}

fn main() {
    if scaling::child_main() {
        return;
    }
    let list = |name: &str, default: &str| -> Vec<String> {
        env_or(name, default)
            .split(',')
            .map(|s| s.trim().to_string())
            .filter(|s| !s.is_empty())
            .collect()
    };
    let num = |name: &str, default: &str| -> u64 {
        let v = env_or(name, default);
        v.trim().parse().unwrap_or_else(|_| {
            eprintln!("{name}={v:?} is not a number");
            std::process::exit(2)
        })
    };
    let nodes: Vec<usize> = list("SCALING_NODES", "100,200,500,1000")
        .iter()
        .map(|s| {
            s.parse().unwrap_or_else(|_| {
                eprintln!("SCALING_NODES: {s:?} is not a number");
                std::process::exit(2)
            })
        })
        .collect();
    let methods = list("SCALING_METHODS", "hc,tabu,ges,boss");
    let rows = num("SCALING_ROWS", "50000") as usize;
    let seed = num("SCALING_SEED", "1");
    let limit = Duration::from_secs(num("SCALING_LIMIT", "600"));
    let exe = std::env::current_exe().expect("the bench's own path");
    println!(
        "scaling: {rows} rows, seed {seed}, {} rayon threads per child, limit {} s",
        rayon::current_num_threads(),
        limit.as_secs()
    );
    println!("{HEADER}");
    for &n in &nodes {
        for m in &methods {
            let case = Case {
                nodes: n,
                rows,
                method: m.clone(),
                seed,
            };
            let r = run_child(&exe, &[], &case, limit);
            println!("{}", line(&case, &r));
        }
    }
}
