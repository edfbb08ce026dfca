//! GES benchmarks (`cargo bench --bench ges`): one timed run each (wall and CPU seconds,
//! printed to stderr) of full GES and of GES with the faithfulness heuristic on ALARM
//! (20 000 rows, seed 1) and on a seeded random network of 200 nodes, about 260 arcs
//! (in-degree ≤ 4, 2-4 states, seed 7; 20 000 rows, seed 1), then criterion's figure for
//! ALARM. Every run builds a fresh `Scorer` (empty cache), so each figure is a whole cold run.
//! `GES_BENCH_NODES=N` changes the size of the random network.

use std::path::PathBuf;
use std::time::Instant;

use bnlab::learn::ges::{self, GesParams};
use bnlab::learn::{Constraints, LearnContext};
use bnlab::network::bayesnet::BayesNet;
use bnlab::network::bif::read_bif;
use bnlab::network::compare::cpdag_shd;
use bnlab::network::cpdag::cpdag;
use bnlab::network::sample::sample;
use bnlab::score::{ScoreKind, Scorer};
use criterion::{criterion_group, criterion_main, Criterion};

#[path = "support/random_net.rs"]
mod random_net;
use random_net::alarm_like;

fn alarm() -> BayesNet {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let shared = root.join("../shared/networks/alarm.bif");
    let path = if shared.exists() {
        shared
    } else {
        root.join("data/networks/alarm.bif")
    };
    read_bif(path).unwrap_or_else(|_| alarm_like(37, 46, 7))
}

/// CPU seconds (user + system) of this process so far, from /proc/self/stat (0 elsewhere).
fn cpu_seconds() -> f64 {
    let Ok(s) = std::fs::read_to_string("/proc/self/stat") else {
        return 0.0;
    };
    let after = s.rsplit(')').next().unwrap_or("");
    let f: Vec<&str> = after.split_whitespace().collect();
    let ticks = |i: usize| f.get(i).and_then(|x| x.parse::<f64>().ok()).unwrap_or(0.0);
    // Fields 14 and 15 of stat (utime, stime) are 11 and 12 after the command name.
    (ticks(11) + ticks(12)) / 100.0
}

fn one_run(label: &str, net: &BayesNet, rows: usize) {
    let data = sample(net, rows, 1).expect("sampling");
    let cons = Constraints::default();
    for faithful in [false, true] {
        let scorer = Scorer::new(&data, ScoreKind::Bic);
        let ctx = LearnContext::new(&scorer, &cons);
        let p = GesParams {
            faithful,
            ..Default::default()
        };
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
            let ctx = LearnContext::new(&scorer, &cons);
            ges::learn(&ctx, &GesParams::default()).expect("ges")
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
