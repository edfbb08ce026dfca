//! Exact inference on ALARM (37 nodes) and INSURANCE (27 nodes).
//!
//! - `compile`: building the junction tree of the whole network;
//! - `query`: one posterior after compilation (evidence on every third node of a sampled
//!   row), collect pass only; `marginals`: all posteriors (collect + distribute);
//! - `classify_10k`: 10 000 sampled rows classified (compile, prune, cache, propagate), with
//!   every other node as evidence (`all`) and with every other node index (`half`).
//!
//! Run: `cargo bench --bench infer`. Figures are recorded in benches/README.md.

// Benches may panic on a broken fixture, and `criterion_main!` writes an undocumented `main` (Cargo.toml [lints]).
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::too_many_lines,
    missing_docs
)]

use std::path::PathBuf;

use bnlab::infer::{classify, Evidence, JunctionTree};
use bnlab::network::{bif::read_bif, sample::sample};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};

fn path(name: &str) -> PathBuf {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let local = root.join(format!("data/networks/{name}.bif"));
    if local.exists() {
        local
    } else {
        root.join(format!("../shared/networks/{name}.bif"))
    }
}

fn bench(c: &mut Criterion) {
    for (name, target) in [("alarm", "LVFAILURE"), ("insurance", "Accident")] {
        let net = read_bif(path(name)).expect("network file");
        let t = net.require(target).unwrap();
        let jt = JunctionTree::compile(&net).unwrap();
        let s = jt.stats();
        eprintln!(
            "{name}: {} cliques, largest {} variables / {} entries, total {} entries",
            s.cliques, s.max_clique_vars, s.max_clique_size, s.total_size
        );
        let mut g = c.benchmark_group(format!("infer_{name}"));
        g.bench_function("compile", |b| {
            b.iter(|| JunctionTree::compile(&net).unwrap())
        });
        let data = sample(&net, 10_000, 7).unwrap();
        let mut ev = Evidence::new();
        for v in (0..net.n()).filter(|&v| v % 3 == 1 && v != t) {
            ev = ev.hard(v, data.codes(v).get(0));
        }
        g.bench_function("query", |b| b.iter(|| jt.posterior(t, &ev).unwrap()));
        g.bench_function("marginals", |b| b.iter(|| jt.marginals(&ev).unwrap()));
        let all: Vec<String> = net.names().into_iter().filter(|n| n != target).collect();
        let half: Vec<String> = net
            .names()
            .into_iter()
            .enumerate()
            .filter(|(i, n)| i % 2 == 0 && n != target)
            .map(|(_, n)| n)
            .collect();
        g.sample_size(10);
        for (label, nodes) in [("all", &all), ("half", &half)] {
            let r = classify(&net, &data, target, Some(nodes)).unwrap();
            eprintln!(
                "{name} {label}: {} distinct evidence tuples, requisite {:?}",
                r.distinct, r.requisite_nodes
            );
            g.bench_with_input(
                BenchmarkId::new("classify_10k", label),
                nodes,
                |b, nodes| b.iter(|| classify(&net, &data, target, Some(nodes)).unwrap()),
            );
        }
        g.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
