//! BOSS benchmarks (`cargo bench --bench boss`): one timed cold run each (wall and CPU
//! seconds, printed to stderr) of BOSS with its default 3 starts and with 1 start, on ALARM
//! (20 000 rows, seed 1) and on the seeded random network of 200 nodes that `benches/ges.rs`
//! uses (about 260 arcs, in-degree ≤ 4, 2-4 states, seed 7; 20 000 rows, seed 1), then
//! criterion's figure for ALARM. Every run builds a fresh `Scorer` (empty cache) and runs on
//! the seeded internal order of `Algo::learn`, as `bnlab learn` does. `BOSS_BENCH_NODES=N`
//! changes the size of the random network; `BOSS_BENCH_ONE_RUN=1` skips criterion's part (for
//! counting the runs' instructions with `perf stat -e instructions`, which the load does not
//! change). `BOSS_BENCH_LEVER=blocks|rows|all` instead times the cold-run levers of issue 30 §2 off
//! and on in one process on the scaling curves' network (`BOSS_BENCH_NODES`, default 200;
//! `BOSS_BENCH_ROWS`, default 50 000; `BOSS_BENCH_ROUNDS`, default 1), see `lever_runs`.

// Benches may panic on a broken fixture, and `criterion_main!` writes an undocumented `main` (Cargo.toml [lints]).
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::too_many_lines,
    missing_docs
)]

use std::time::Instant;

use bnlab::learn::boss::BossParams;
use bnlab::learn::{Algo, Constraints, LearnContext};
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
    for starts in [3, 1] {
        let scorer = Scorer::new(&data, ScoreKind::Bic);
        let mut ctx = LearnContext::new(&scorer, &cons).unwrap();
        ctx.seed = 1;
        let algo = Algo::Boss(BossParams {
            starts,
            ..Default::default()
        });
        let (t, c) = (Instant::now(), cpu_seconds());
        let r = algo.learn(&ctx).expect("boss");
        let (wall, cpu) = (t.elapsed().as_secs_f64(), cpu_seconds() - c);
        let shd = cpdag_shd(&cpdag(&r.dag), &cpdag(&net.dag)).expect("same nodes");
        eprintln!(
            "{label} ({} nodes, {} arcs), {rows} rows: boss --starts {starts}: {} arcs, BIC {:.1} \
             (true DAG {:.1}), CPDAG SHD {shd}, {} moves+deletions, {wall:.2} s wall, {cpu:.2} s CPU, \
             {} local scores, {} threads",
            net.dag.n(),
            net.dag.edge_count(),
            r.dag.edge_count(),
            r.score,
            scorer.total(&net.dag),
            r.iterations,
            scorer.stats().misses,
            rayon::current_num_threads()
        );
    }
}

/// Sets one of the cold-run levers of issue 30 §2 (`on` = the new path).
fn set_lever(name: &str, on: bool) {
    match name {
        "blocks" => bnlab::score::bitsets::set_block_skip(on),
        "rows" => bnlab::score::cache::set_row_batch(on),
        "all" => {
            set_lever("blocks", on);
            set_lever("rows", on);
        }
        other => panic!("unknown lever {other} (blocks, rows, all)"),
    }
}

/// `BOSS_BENCH_LEVER=NAME`: one cold BOSS run (default parameters, BIC, seed 1) of the
/// scaling curves' network (`alarm_like(n, 1.5 n, 1)`, 50 000 rows, seed 1, as
/// `SCALING_NODES=n SCALING_METHODS=boss cargo bench --bench scaling` draws it) with the
/// lever off and on, alternated over `BOSS_BENCH_ROUNDS` rounds in this one process; the
/// DAGs and the BIC bits must be equal. Prints each run and the CPU ratio off / on.
fn lever_runs(lever: &str) {
    let num = |name: &str, default: usize| -> usize {
        std::env::var(name)
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(default)
    };
    let n = num("BOSS_BENCH_NODES", 200);
    let rows = num("BOSS_BENCH_ROWS", 50_000);
    let rounds = num("BOSS_BENCH_ROUNDS", 1);
    let net = alarm_like(n, n * 3 / 2, 1);
    let data = sample(&net, rows, 1).expect("sampling");
    let cons = Constraints::default();
    let mut cpu_sum = [0.0f64; 2];
    let mut wall_sum = [0.0f64; 2];
    let mut results = Vec::new();
    for round in 0..rounds.max(1) {
        let order = if round % 2 == 0 {
            [false, true]
        } else {
            [true, false]
        };
        for on in order {
            set_lever(lever, on);
            let scorer = Scorer::new(&data, ScoreKind::Bic);
            let mut ctx = LearnContext::new(&scorer, &cons).unwrap();
            ctx.seed = 1;
            let (t, c) = (Instant::now(), cpu_seconds());
            let r = Algo::Boss(BossParams::default()).learn(&ctx).expect("boss");
            let (wall, cpu) = (t.elapsed().as_secs_f64(), cpu_seconds() - c);
            cpu_sum[usize::from(on)] += cpu;
            wall_sum[usize::from(on)] += wall;
            eprintln!(
                "boss, {n} nodes, {rows} rows, {lever} {}: {wall:.2} s wall, {cpu:.2} s CPU, \
                 {} local scores, {} arcs, BIC {:.1}, {} threads",
                if on { "on" } else { "off" },
                scorer.stats().misses,
                r.dag.edge_count(),
                r.score,
                rayon::current_num_threads()
            );
            results.push((r.dag, r.score.to_bits()));
        }
    }
    set_lever(lever, true);
    assert!(
        results.windows(2).all(|w| w[0] == w[1]),
        "{lever}: the DAGs or BICs differ"
    );
    eprintln!(
        "boss, {n} nodes, {lever} off / on: CPU {:.3}, wall {:.3} (same DAG and BIC bits)",
        cpu_sum[0] / cpu_sum[1],
        wall_sum[0] / wall_sum[1]
    );
}

fn bench(c: &mut Criterion) {
    if let Ok(lever) = std::env::var("BOSS_BENCH_LEVER") {
        lever_runs(&lever);
        return;
    }
    let net = alarm();
    one_run("alarm", &net, 20_000);
    let n = std::env::var("BOSS_BENCH_NODES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(200);
    let big = alarm_like(n, n * 13 / 10, 7);
    one_run("random", &big, 20_000);
    if std::env::var_os("BOSS_BENCH_ONE_RUN").is_some() {
        return;
    }
    let data = sample(&net, 20_000, 1).expect("sampling");
    let cons = Constraints::default();
    let mut g = c.benchmark_group("boss");
    g.sample_size(10);
    g.bench_function("boss/alarm/20000", |b| {
        b.iter(|| {
            let scorer = Scorer::new(&data, ScoreKind::Bic);
            let ctx = LearnContext::new(&scorer, &cons).unwrap();
            Algo::Boss(BossParams::default()).learn(&ctx).expect("boss")
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
