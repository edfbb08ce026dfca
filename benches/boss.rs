//! BOSS benchmarks (`cargo bench --bench boss`): one timed cold run each (wall and CPU
//! seconds, printed to stderr) of BOSS with its default 3 starts and with 1 start, on ALARM
//! (20 000 rows, seed 1) and on the seeded random network of 200 nodes that `benches/ges.rs`
//! uses (about 260 arcs, in-degree ≤ 4, 2-4 states, seed 7; 20 000 rows, seed 1), then
//! criterion's figure for ALARM. Every run builds a fresh `Scorer` (empty cache) and runs on
//! the seeded internal order of `Algo::learn`, as `bnlab learn` does. `BOSS_BENCH_NODES=N`
//! changes the size of the random network; `BOSS_BENCH_ONE_RUN=1` skips criterion's part (for
//! counting the runs' instructions with `perf stat -e instructions`, which the load does not
//! change).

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
        let mut ctx = LearnContext::new(&scorer, &cons);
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

fn bench(c: &mut Criterion) {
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
            let ctx = LearnContext::new(&scorer, &cons);
            Algo::Boss(BossParams::default()).learn(&ctx).expect("boss")
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
