//! GES benchmarks (`cargo bench --bench ges`): one timed run each (wall and CPU seconds,
//! printed to stderr) of full GES and of GES with the faithfulness heuristic on ALARM
//! (20 000 rows, seed 1) and on a seeded random network of 200 nodes, about 260 arcs
//! (in-degree ≤ 4, 2-4 states, seed 7; 20 000 rows, seed 1), then criterion's figure for
//! ALARM. Every run builds a fresh `Scorer` (empty cache), so each figure is a whole cold run.
//! `GES_BENCH_NODES=N` changes the size of the random network.

// Benches may panic on a broken fixture, and `criterion_main!` writes an undocumented `main` (Cargo.toml [lints]).
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::too_many_lines,
    missing_docs
)]

use std::time::Instant;

use bnlab::learn::ges::{self, GesParams};
use bnlab::learn::{Constraints, LearnContext};
use bnlab::network::bayesnet::BayesNet;
use bnlab::network::compare::cpdag_shd;
use bnlab::network::cpdag::cpdag;
use bnlab::network::sample::sample;
use bnlab::score::{ScoreKind, Scorer};
use criterion::{criterion_group, criterion_main, Criterion};

#[path = "support/random_net.rs"]
mod random_net;
use random_net::alarm_like;
#[path = "support/cold_run.rs"]
mod cold_run;
use cold_run::{alarm, cpu_seconds};

fn one_run(label: &str, net: &BayesNet, rows: usize) {
    let data = sample(net, rows, 1).expect("sampling");
    let cons = Constraints::default();
    for faithful in [false, true] {
        let scorer = Scorer::new(&data, ScoreKind::Bic);
        let ctx = LearnContext::new(&scorer, &cons).unwrap();
        let p = GesParams {
            faithful,
            ..Default::default()
        };
        let p = p.check().expect("params");
        let (t, c) = (Instant::now(), cpu_seconds());
        let r = ges::learn(&ctx, &p).expect("ges");
        let (wall, cpu) = (t.elapsed().as_secs_f64(), cpu_seconds() - c);
        let shd = cpdag_shd(&cpdag(&r.dag), &cpdag(&net.dag)).expect("same nodes");
        eprintln!(
            "{label} ({} nodes, {} arcs), {rows} rows: ges{} {} arcs, BIC {:.1} (true DAG {:.1}), \
             CPDAG SHD {shd}, {} steps, {wall:.2} s wall, {cpu:.2} s CPU, {} local scores, {} threads",
            net.dag.n(),
            net.dag.edge_count(),
            if faithful { " --faithful" } else { "" },
            r.dag.edge_count(),
            r.score,
            scorer.total(&net.dag),
            r.iterations,
            scorer.stats().misses,
            rayon::current_num_threads()
        );
    }
}

fn bench(c: &mut Criterion) {
    let net = alarm();
    one_run("alarm", &net, 20_000);
    let n = std::env::var("GES_BENCH_NODES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(200);
    let big = alarm_like(n, n * 13 / 10, 7);
    one_run("random", &big, 20_000);
    let data = sample(&net, 20_000, 1).expect("sampling");
    let cons = Constraints::default();
    let mut g = c.benchmark_group("ges");
    g.sample_size(10);
    g.bench_function("ges/alarm/20000", |b| {
        b.iter(|| {
            let scorer = Scorer::new(&data, ScoreKind::Bic);
            let ctx = LearnContext::new(&scorer, &cons).unwrap();
            ges::learn(&ctx, &GesParams::default().check().expect("params")).expect("ges")
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
