//! Issue 30's speed levers, each timed against the code path it replaced in the same
//! process (the machine is shared, so the figures are ratios within one run), with a check
//! that both paths give the same DAG and score bits (`cargo bench --bench levers`).
//!
//! The data are benches/README.md's 200-node case: `alarm_like(200, 300, 3)`, 20 000 rows
//! sampled with seed 1 (`LEVERS_NODES` changes the node count).
//!
//! 1. **Popcount kernel** (`score::bitsets`): the AND-popcount of two 313-word bitsets (one
//!    20 000-row cell against one state) by the AVX2 table look-up against the AVX2
//!    Harley-Seal carry-save count; then cold hill-climbing runs (a fresh scorer each, so
//!    every family is counted) with each kernel, alternated `LEVERS_ROUNDS` times (default 2).
//! 2. **Move selection** (`learn::hill_climb`): hill-climbing runs with seeds
//!    1..=`LEVERS_SEEDS` (default 4) on a scorer whose cache already holds every family they
//!    score (each seed is run once before timing), with the full n² scan and with the
//!    column-bound pruning, alternated, on 1 and 2 threads.
//!
//! 3. **Both, in ensembles**: `LEVERS_RUNS` (default 40) runs of the hc plan (restarts) and
//!    of the gs-mwst plan (the first `RUNS / 5` nodes as roots × 5), 2 threads, shared
//!    cache, with both levers off (look-up kernel, full scan) and on, alternated; the edge
//!    matrices must be bit-identical.
//!
//! Each line gives wall and process CPU seconds; `uptime` is the caller's to record.

use std::hint::black_box;
use std::time::Instant;

use bnlab::ensemble::{
    run_ensemble, CacheMode, Counting, EnsembleSpec, Roots, RunOptions, Subsets, Weighting,
};
use bnlab::learn::hill_climb::{set_move_pruning, HcParams};
use bnlab::learn::{Algo, Constraints, LearnContext};
use bnlab::network::sample::sample;
use bnlab::score::bitsets::{and_count, set_kernel, Kernel};
use bnlab::score::{ScoreKind, Scorer};
use rand::Rng;

#[path = "support/random_net.rs"]
mod random_net;
use random_net::alarm_like;

/// User + system CPU seconds of this process so far (Linux `/proc/self/stat`).
fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let Some(close) = stat.rfind(')') else {
        return f64::NAN;
    };
    let f: Vec<&str> = stat[close + 2..].split_whitespace().collect();
    let tick = |k: usize| {
        f.get(k)
            .and_then(|x| x.parse::<f64>().ok())
            .unwrap_or(f64::NAN)
    };
    (tick(11) + tick(12)) / 100.0
}

fn env(name: &str, default: usize) -> usize {
    std::env::var(name)
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

fn kernel_name(k: Kernel) -> &'static str {
    match k {
        Kernel::Lookup => "look-up",
        Kernel::HarleySeal => "harley-seal",
    }
}

fn main() {
    let n = env("LEVERS_NODES", 200);
    let rounds = env("LEVERS_ROUNDS", 2);
    let seeds = env("LEVERS_SEEDS", 4) as u64;
    let net = alarm_like(n, n * 3 / 2, 3);
    let data = sample(&net, 20_000, 1).expect("sampling");
    let cons = Constraints::default();

    // 1a. The kernel alone.
    let mut rng = bnlab::network::sample::rng_from_seed(3);
    let words = 20_000usize.div_ceil(64);
    let a: Vec<u64> = (0..words).map(|_| rng.random()).collect();
    let b: Vec<u64> = (0..words).map(|_| rng.random()).collect();
    let calls = 400_000;
    let mut per_call = [0.0f64; 2];
    for _ in 0..3 {
        for (k, kernel) in [Kernel::Lookup, Kernel::HarleySeal].into_iter().enumerate() {
            set_kernel(kernel);
            let t = Instant::now();
            let mut sum = 0u64;
            for _ in 0..calls {
                sum += u64::from(and_count(black_box(&a), black_box(&b)));
            }
            black_box(sum);
            per_call[k] += t.elapsed().as_secs_f64() / calls as f64 / 3.0;
        }
    }
    eprintln!(
        "kernel, {words} words: look-up {:.1} ns, harley-seal {:.1} ns per AND-popcount (look-up / harley-seal = {:.2})",
        per_call[0] * 1e9,
        per_call[1] * 1e9,
        per_call[0] / per_call[1]
    );

    // 1b. Cold hill-climbing runs with each kernel.
    let mut results = Vec::new();
    let mut cpu_sum = [0.0f64; 2];
    for round in 0..rounds {
        for (k, kernel) in [Kernel::Lookup, Kernel::HarleySeal].into_iter().enumerate() {
            set_kernel(kernel);
            let scorer = Scorer::new(&data, ScoreKind::Bic);
            let ctx = LearnContext::new(&scorer, &cons);
            let (cpu, t) = (cpu_seconds(), Instant::now());
            let r = Algo::Hc(HcParams::default()).learn(&ctx).expect("hc");
            let (wall, cpu) = (t.elapsed().as_secs_f64(), cpu_seconds() - cpu);
            cpu_sum[k] += cpu;
            eprintln!(
                "cold hc, round {round}, {}: {wall:.2} s wall, {cpu:.2} s CPU, {} misses, BIC {:.1}, {} moves",
                kernel_name(kernel),
                scorer.stats().misses,
                r.score,
                r.iterations
            );
            results.push((r.dag, r.score.to_bits()));
        }
    }
    set_kernel(Kernel::HarleySeal);
    assert!(results.windows(2).all(|w| w[0] == w[1]), "kernels differ");
    eprintln!(
        "cold hc CPU, look-up / harley-seal = {:.3} (same DAG and BIC bits in all {} runs)",
        cpu_sum[0] / cpu_sum[1],
        results.len()
    );

    // 2. Move selection on a warm cache.
    let scorer = Scorer::new(&data, ScoreKind::Bic);
    let run = |seed: u64| {
        let mut ctx = LearnContext::new(&scorer, &cons);
        ctx.seed = seed;
        Algo::Hc(HcParams::default()).learn(&ctx).expect("hc")
    };
    for seed in 1..=seeds {
        run(seed);
    }
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool");
        let mut cpu_sum = [0.0f64; 2];
        let mut wall_sum = [0.0f64; 2];
        for seed in 1..=seeds {
            let mut got = Vec::new();
            for (k, on) in [false, true].into_iter().enumerate() {
                set_move_pruning(on);
                let misses = scorer.stats().misses;
                let (cpu, t) = (cpu_seconds(), Instant::now());
                let r = pool.install(|| run(seed));
                let (wall, cpu) = (t.elapsed().as_secs_f64(), cpu_seconds() - cpu);
                cpu_sum[k] += cpu;
                wall_sum[k] += wall;
                eprintln!(
                    "warm hc, {threads} thread(s), seed {seed}, {}: {wall:.3} s wall, {cpu:.3} s CPU, {} misses, BIC {:.1}, {} moves",
                    if on { "pruned" } else { "full scan" },
                    scorer.stats().misses - misses,
                    r.score,
                    r.iterations
                );
                got.push((r.dag, r.score.to_bits(), r.iterations));
            }
            assert!(got[0] == got[1], "seed {seed}: the selections differ");
        }
        set_move_pruning(true);
        eprintln!(
            "warm hc, {threads} thread(s), full scan / pruned: CPU {:.3}, wall {:.3} (same DAGs, BIC bits and moves)",
            cpu_sum[0] / cpu_sum[1],
            wall_sum[0] / wall_sum[1]
        );
    }

    // 3. Both levers in ensembles.
    let runs = env("LEVERS_RUNS", 40);
    for plan in ["hc", "gs-mwst"] {
        let (roots, restarts) = if plan == "hc" {
            (Roots::Default, runs)
        } else {
            let k = (runs / 5).clamp(1, data.n());
            (Roots::List(data.names()[..k].to_vec()), 5)
        };
        let spec = EnsembleSpec {
            algo: Algo::from_name(plan).expect("learner"),
            score: ScoreKind::Bic,
            roots,
            restarts,
            bootstrap: None,
            subsets: Subsets::All,
            constraints: Constraints::default(),
            seed: 1,
        };
        let mut cpu_sum = [0.0f64; 2];
        let mut wall_sum = [0.0f64; 2];
        let mut matrices = Vec::new();
        for _ in 0..rounds.min(2) {
            for (k, on) in [false, true].into_iter().enumerate() {
                set_move_pruning(on);
                set_kernel(if on {
                    Kernel::HarleySeal
                } else {
                    Kernel::Lookup
                });
                let opts = RunOptions {
                    threads: 2,
                    cache: CacheMode::Shared,
                };
                let (cpu, t) = (cpu_seconds(), Instant::now());
                let r = run_ensemble(&data, &spec, &opts, None, None).expect("ensemble");
                let (wall, cpu) = (t.elapsed().as_secs_f64(), cpu_seconds() - cpu);
                cpu_sum[k] += cpu;
                wall_sum[k] += wall;
                let m = r
                    .matrix(data.names().to_vec(), Weighting::Uniform, Counting::Dag)
                    .expect("matrix");
                let bits: Vec<u64> = m.share.iter().flatten().map(|x| x.to_bits()).collect();
                eprintln!(
                    "ensemble {plan}, {} runs, 2 threads, levers {}: {wall:.2} s wall, {cpu:.2} s CPU",
                    r.finished(),
                    if on { "on" } else { "off" }
                );
                matrices.push(bits);
            }
        }
        set_move_pruning(true);
        set_kernel(Kernel::HarleySeal);
        assert!(
            matrices.windows(2).all(|w| w[0] == w[1]),
            "{plan}: matrices differ"
        );
        eprintln!(
            "ensemble {plan}, levers off / on: CPU {:.3}, wall {:.3} (identical matrices)",
            cpu_sum[0] / cpu_sum[1],
            wall_sum[0] / wall_sum[1]
        );
    }
}
