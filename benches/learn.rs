//! Structure-learning benchmarks: hill climbing (BIC) on ALARM data, 20 000 rows sampled with
//! seed 1 (`cargo bench --bench learn`). ALARM is read from `../shared/networks/alarm.bif`
//! (or `data/networks/alarm.bif`); if it cannot be read, a random network of the same shape
//! (37 nodes, 46 arcs, 2-4 states, seed 7) stands in and the benchmark names say so.
//!
//! Each iteration builds a fresh `Scorer` (empty cache), so the figure is a whole cold run.
//! The `dag` group times `Dag::can_reverse_edge` alone (hill climbing's reversal check) on
//! every arc of the network, against the copy-the-graph-then-search check it replaced.
//!
//! With `LEARN_BENCH_NODES=N` (e.g. 200) the bench first times hill climbing at scale, outside
//! criterion: a seeded random network of `N` nodes (`alarm_like(N, 1.5 N, 3)`), 20 000 rows,
//! one cold run (empty cache) and then `LEARN_BENCH_WARM` (default 3) runs with other seeds on
//! the same scorer (a warm shared cache, as in an ensemble over seeds), each with its wall
//! time, process CPU time and cache misses.

// Benches may panic on a broken fixture, and `criterion_main!` writes an undocumented `main` (Cargo.toml [lints]).
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::too_many_lines,
    missing_docs
)]

use std::path::PathBuf;

use bnlab::learn::hill_climb::{learn_hc, learn_tabu, HcParams, TabuParams};
use bnlab::learn::{gs_mwst, Constraints, LearnContext};
use bnlab::network::bif::read_bif;
use bnlab::network::sample::sample;
use bnlab::score::{ScoreKind, Scorer};
use criterion::{criterion_group, criterion_main, Criterion};

#[path = "support/random_net.rs"]
mod random_net;
use random_net::alarm_like;

fn alarm_path() -> PathBuf {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let shared = root.join("../shared/networks/alarm.bif");
    if shared.exists() {
        shared
    } else {
        root.join("data/networks/alarm.bif")
    }
}

/// User + system CPU seconds of this process so far (Linux `/proc/self/stat`), if readable.
fn cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    let rest = &stat[stat.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

/// Hill climbing at scale (see the module docs), when `LEARN_BENCH_NODES` is set.
fn scale() {
    let Some(n) = std::env::var("LEARN_BENCH_NODES")
        .ok()
        .and_then(|s| s.parse::<usize>().ok())
    else {
        return;
    };
    let warm: u64 = std::env::var("LEARN_BENCH_WARM")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(3);
    let net = alarm_like(n, n * 3 / 2, 3);
    let data = sample(&net, 20_000, 1).expect("sampling");
    let cons = Constraints::default();
    let scorer = Scorer::new(&data, ScoreKind::Bic);
    let truth = scorer.total(&net.dag);
    for seed in 0..=warm {
        let mut ctx = LearnContext::new(&scorer, &cons).unwrap();
        ctx.seed = seed;
        let before = scorer.stats();
        let cpu = cpu_seconds();
        let t = std::time::Instant::now();
        let r = bnlab::learn::Algo::Hc(HcParams::default())
            .learn(&ctx)
            .expect("hc");
        let wall = t.elapsed().as_secs_f64();
        let cpu = cpu.zip(cpu_seconds()).map(|(a, b)| b - a);
        eprintln!(
            "scale {n} nodes, {}: hc seed {seed}: {} arcs, BIC {:.1} (true DAG {truth:.1}), {} moves, {wall:.3} s wall, {} s CPU, {} misses, {} hits",
            if seed == 0 { "cold" } else { "warm" },
            r.dag.edge_count(),
            r.score,
            r.iterations,
            cpu.map_or("?".to_string(), |c| format!("{c:.2}")),
            scorer.stats().misses - before.misses,
            scorer.stats().hits - before.hits,
        );
    }
}

fn bench(c: &mut Criterion) {
    scale();
    let (label, net) = match read_bif(alarm_path()) {
        Ok(net) => ("alarm", net),
        Err(_) => ("alarm-like", alarm_like(37, 46, 7)),
    };
    let data = sample(&net, 20_000, 1).expect("sampling");
    let cons = Constraints::default();
    {
        let scorer = Scorer::new(&data, ScoreKind::Bic);
        let ctx = LearnContext::new(&scorer, &cons).unwrap();
        let t = std::time::Instant::now();
        let r = learn_hc(&ctx, &HcParams::default().check().expect("params")).expect("hc");
        eprintln!(
            "{label}: hc {} arcs, BIC {:.2} (true DAG {:.2}), {} moves, {:.3} s, {:?}",
            r.dag.edge_count(),
            r.score,
            scorer.total(&net.dag),
            r.iterations,
            t.elapsed().as_secs_f64(),
            scorer.stats()
        );
    }
    for name in ["mwst", "gs-mwst", "tabu"] {
        let scorer = Scorer::new(&data, ScoreKind::Bic);
        let ctx = LearnContext::new(&scorer, &cons).unwrap();
        let t = std::time::Instant::now();
        let r = bnlab::learn::Algo::from_name(name)
            .and_then(|a| a.learn(&ctx))
            .expect("learn");
        eprintln!(
            "{label}: {name} {} arcs, BIC {:.2}, {} moves, {:.3} s",
            r.dag.edge_count(),
            r.score,
            r.iterations,
            t.elapsed().as_secs_f64()
        );
    }
    let mut g = c.benchmark_group("learn");
    g.sample_size(10);
    g.bench_function(format!("hc/{label}/20000"), |b| {
        b.iter(|| {
            let scorer = Scorer::new(&data, ScoreKind::Bic);
            let ctx = LearnContext::new(&scorer, &cons).unwrap();
            learn_hc(&ctx, &HcParams::default().check().expect("params")).expect("hc")
        })
    });
    g.bench_function(format!("gs-mwst/{label}/20000"), |b| {
        b.iter(|| {
            let scorer = Scorer::new(&data, ScoreKind::Bic);
            let ctx = LearnContext::new(&scorer, &cons).unwrap();
            gs_mwst::learn(
                &ctx,
                &gs_mwst::GsMwstParams::default().check().expect("params"),
            )
            .expect("gs-mwst")
        })
    });
    g.bench_function(format!("tabu/{label}/20000"), |b| {
        b.iter(|| {
            let scorer = Scorer::new(&data, ScoreKind::Bic);
            let ctx = LearnContext::new(&scorer, &cons).unwrap();
            learn_tabu(&ctx, &TabuParams::default().check().expect("params")).expect("tabu")
        })
    });
    g.finish();

    // The reversal check of hill climbing's inner loop, alone: every arc of the true DAG,
    // in place (a search that skips the arc) against the former copy-and-search.
    let dag = &net.dag;
    let arcs = dag.edges();
    let mut g = c.benchmark_group("dag");
    g.bench_function(format!("can_reverse_edge/{label}/all arcs"), |b| {
        b.iter(|| {
            arcs.iter()
                .filter(|&&(x, y)| dag.can_reverse_edge(x, y))
                .count()
        })
    });
    g.bench_function(format!("clone_then_search/{label}/all arcs"), |b| {
        b.iter(|| {
            arcs.iter()
                .filter(|&&(x, y)| {
                    let mut copy = dag.clone();
                    copy.remove_edge(x, y);
                    !copy.has_path(x, y)
                })
                .count()
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
