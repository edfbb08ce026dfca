//! Structure-learning benchmarks: hill climbing (BIC) on ALARM data, 20 000 rows sampled with
//! seed 1 (`cargo bench --bench learn`). ALARM is read from `../shared/networks/alarm.bif`
//! (or `data/networks/alarm.bif`); if it cannot be read, a random network of the same shape
//! (37 nodes, 46 arcs, 2-4 states, seed 7) stands in and the benchmark names say so.
//!
//! Each iteration builds a fresh `Scorer` (empty cache), so the figure is a whole cold run.

use std::path::PathBuf;

use bnlab::learn::hill_climb::{learn_hc, learn_tabu, HcParams, TabuParams};
use bnlab::learn::{gs_mwst, Constraints, LearnContext};
use bnlab::network::bayesnet::{BayesNet, Cpt, Variable};
use bnlab::network::bif::read_bif;
use bnlab::network::dag::Dag;
use bnlab::network::sample::{rng_from_seed, sample};
use bnlab::score::{ScoreKind, Scorer};
use criterion::{criterion_group, criterion_main, Criterion};
use rand::Rng;

fn alarm_path() -> PathBuf {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let shared = root.join("../shared/networks/alarm.bif");
    if shared.exists() {
        shared
    } else {
        root.join("data/networks/alarm.bif")
    }
}

/// A random network shaped like ALARM: `n` nodes, about `arcs` arcs, in-degree ≤ 4, 2-4
/// states, CPT rows skewed so that dependencies are learnable.
fn alarm_like(n: usize, arcs: usize, seed: u64) -> BayesNet {
    let mut rng = rng_from_seed(seed);
    let card: Vec<usize> = (0..n).map(|_| rng.random_range(2..=4)).collect();
    let mut dag = Dag::new(n);
    let mut tries = 0;
    while dag.edge_count() < arcs && tries < 100_000 {
        tries += 1;
        let b = rng.random_range(1..n);
        let a = b.saturating_sub(rng.random_range(1..=6)); // local structure, a < b
        if a != b && dag.parents(b).len() < 4 {
            let _ = dag.try_add_edge(a, b);
        }
    }
    let vars: Vec<Variable> = (0..n)
        .map(|v| {
            Variable::new(
                format!("X{v}"),
                (0..card[v]).map(|s| format!("s{s}")).collect(),
            )
        })
        .collect();
    let cpts = (0..n)
        .map(|v| {
            let parents = dag.parents(v).to_vec();
            let q: usize = parents.iter().map(|&p| card[p]).product();
            let mut values = Vec::with_capacity(q * card[v]);
            for _ in 0..q {
                let row: Vec<f64> = (0..card[v])
                    .map(|_| rng.random::<f64>().powi(3) + 0.01)
                    .collect();
                let s: f64 = row.iter().sum();
                values.extend(row.iter().map(|x| x / s));
            }
            Cpt { parents, values }
        })
        .collect();
    BayesNet::new("alarm-like", vars, cpts).expect("valid random network")
}

fn bench(c: &mut Criterion) {
    let (label, net) = match read_bif(alarm_path()) {
        Ok(net) => ("alarm", net),
        Err(_) => ("alarm-like", alarm_like(37, 46, 7)),
    };
    let data = sample(&net, 20_000, 1).expect("sampling");
    let cons = Constraints::default();
    {
        let scorer = Scorer::new(&data, ScoreKind::Bic);
        let ctx = LearnContext::new(&scorer, &cons);
        let t = std::time::Instant::now();
        let r = learn_hc(&ctx, &HcParams::default()).expect("hc");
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
    let mut g = c.benchmark_group("learn");
    g.sample_size(10);
    g.bench_function(format!("hc/{label}/20000"), |b| {
        b.iter(|| {
            let scorer = Scorer::new(&data, ScoreKind::Bic);
            let ctx = LearnContext::new(&scorer, &cons);
            learn_hc(&ctx, &HcParams::default()).expect("hc")
        })
    });
    g.bench_function(format!("gs-mwst/{label}/20000"), |b| {
        b.iter(|| {
            let scorer = Scorer::new(&data, ScoreKind::Bic);
            let ctx = LearnContext::new(&scorer, &cons);
            gs_mwst::learn(&ctx, &Default::default()).expect("gs-mwst")
        })
    });
    g.bench_function(format!("tabu/{label}/20000"), |b| {
        b.iter(|| {
            let scorer = Scorer::new(&data, ScoreKind::Bic);
            let ctx = LearnContext::new(&scorer, &cons);
            learn_tabu(&ctx, &TabuParams::default()).expect("tabu")
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
