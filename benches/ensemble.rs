//! Ensemble benchmark (bnlab issue 5): GS+MWST from every node as root with 10 runs each
//! (270 runs) on INSURANCE, 20 000 rows sampled with seed 1, BIC, for 1 and 2 worker threads
//! and the score cache shared or off. `cargo bench --bench ensemble`; figures in
//! benches/README.md (the CLI equivalent is `bnlab ensemble --data ins.csv --algo gs-mwst
//! --roots all --restarts 10 --threads T --cache shared|off --json`).
//!
//! Before timing, the edge matrices of every configuration are checked bit-identical (the
//! engine's determinism guarantee), so a speed-up that changed results would stop the bench.
//!
//! **Large case (issue 18).** With `ENSEMBLE_BENCH_CSV=r200.csv` the bench instead runs one
//! ensemble on that file once (no criterion) and prints its wall time, the cache's growth
//! (entries, bytes, evictions, hit rate every tenth of the runs) and a hash of the matrix:
//! - `ENSEMBLE_BENCH_PLAN=hc` (default): hc, `ENSEMBLE_BENCH_RUNS` runs (default 1 000),
//!   i.e. `bnlab ensemble --algo hc --restarts RUNS`;
//! - `ENSEMBLE_BENCH_PLAN=gs-mwst`: gs-mwst over roots × 5 restarts, the first
//!   `RUNS / 5` nodes as roots (all 200 for 1 000 runs), i.e. `--roots all --restarts 5`;
//! - `ENSEMBLE_BENCH_THREADS` (default 2), `ENSEMBLE_BENCH_CACHE=shared|per-run|off`;
//!   the cache budget is `BNLAB_CACHE_BYTES` (default 1 GiB);
//! - `ENSEMBLE_BENCH_CHECK=1` runs it again on 1 thread and asserts the matrices are
//!   bit-identical.
//!
//! Wrap it in `/usr/bin/time -v` for CPU time and peak RSS (benches/README.md, "Ensembles
//! on 200 nodes").

// Benches may panic on a broken fixture, and `criterion_main!` writes an undocumented `main` (Cargo.toml [lints]).
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::too_many_lines,
    missing_docs
)]

use std::path::PathBuf;

use bnlab::ensemble::{
    run_ensemble, CacheMode, Counting, EnsembleSpec, Event, Roots, RunOptions, RunSettings,
    Subsets, Weighting,
};
use bnlab::learn::{Algo, Constraints};
use bnlab::network::{bif::read_bif, sample::sample};
use bnlab::score::ScoreKind;
use criterion::{criterion_group, criterion_main, Criterion};

fn insurance_path() -> PathBuf {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let local = root.join("data/networks/insurance.bif");
    if local.exists() {
        local
    } else {
        root.join("../shared/networks/insurance.bif")
    }
}

/// An environment variable, parsed, or its default.
fn env_or<T: std::str::FromStr>(name: &str, default: T) -> T {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// The large case (see the module docs): one timed ensemble on `csv`.
fn large(csv: &str) {
    let data = bnlab::data::csv::read_discrete(csv, None).expect("reading the CSV");
    let plan: String = env_or("ENSEMBLE_BENCH_PLAN", "hc".to_string());
    let runs: usize = env_or("ENSEMBLE_BENCH_RUNS", 1000);
    let threads: usize = env_or("ENSEMBLE_BENCH_THREADS", 2);
    let cache = match env_or("ENSEMBLE_BENCH_CACHE", "shared".to_string()).as_str() {
        "off" => CacheMode::Off,
        "per-run" => CacheMode::PerRun,
        _ => CacheMode::Shared,
    };
    let (roots, restarts) = match plan.as_str() {
        "hc" => (Roots::Default, runs),
        "gs-mwst" => {
            let k = (runs / 5).clamp(1, data.n());
            let names = data.names()[..k].to_vec();
            let roots = if k == data.n() {
                Roots::All
            } else {
                Roots::List(names)
            };
            (roots, 5)
        }
        other => panic!("ENSEMBLE_BENCH_PLAN={other}: use hc or gs-mwst"),
    };
    let spec = EnsembleSpec {
        runs: RunSettings {
            algo: Algo::from_name(&plan).expect("learner"),
            score: ScoreKind::Bic,
            roots,
            restarts,
            bootstrap: None,
            subsets: Subsets::All,
        },
        constraints: Constraints::default(),
        seed: 1,
    };
    let run = |threads: usize| {
        let (tx, rx) = std::sync::mpsc::channel();
        let total = spec.plan(data.names()).expect("plan").runs.len();
        let every = total.div_ceil(10).max(1);
        let log = std::thread::spawn(move || {
            let mut done = 0;
            let t0 = std::time::Instant::now();
            for e in rx {
                if let Event::Finished { cache: s, .. } = e {
                    done += 1;
                    if done % every == 0 || done == total {
                        let lookups = (s.hits + s.misses).max(1);
                        eprintln!(
                            "  {done:>5} runs {:>7.1} s: {} entries, {:.1} MiB, {} evicted, \
                             hits {} misses {} (hit rate {:.1} %)",
                            t0.elapsed().as_secs_f64(),
                            s.entries,
                            s.bytes as f64 / (1 << 20) as f64,
                            s.evicted,
                            s.hits,
                            s.misses,
                            100.0 * s.hits as f64 / lookups as f64
                        );
                    }
                }
            }
        });
        let r = run_ensemble(&data, &spec, &RunOptions { threads, cache }, Some(tx), None)
            .expect("ensemble");
        log.join().expect("log thread");
        assert_eq!(r.finished(), total);
        let m = r
            .matrix(data.names().to_vec(), Weighting::Uniform, Counting::Dag)
            .expect("matrix");
        let bits: Vec<u64> = m.share.iter().flatten().map(|x| x.to_bits()).collect();
        let hash = bits.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
            (h ^ b).wrapping_mul(0x100_0000_01b3)
        });
        eprintln!(
            "{csv}: {total} {plan} runs, {threads} thread(s), cache {cache:?}: {:.2} s wall, \
             {:?}, matrix hash {hash:016x}",
            r.seconds, r.cache
        );
        bits
    };
    let two = run(threads);
    if env_or("ENSEMBLE_BENCH_CHECK", 0) == 1 {
        assert_eq!(
            two,
            run(1),
            "matrices differ between {threads} and 1 thread(s)"
        );
        eprintln!("matrices bit-identical on {threads} and 1 thread(s)");
    }
}

fn bench(c: &mut Criterion) {
    if let Ok(csv) = std::env::var("ENSEMBLE_BENCH_CSV") {
        large(&csv);
        return;
    }
    let net = read_bif(insurance_path()).expect("insurance.bif");
    let data = sample(&net, 20_000, 1).expect("sampling");
    let spec = EnsembleSpec {
        runs: RunSettings {
            algo: Algo::from_name("gs-mwst").expect("gs-mwst"),
            score: ScoreKind::Bic,
            roots: Roots::All,
            restarts: 10,
            bootstrap: None,
            subsets: Subsets::All,
        },
        constraints: Constraints::default(),
        seed: 1,
    };
    let configs = [
        (1, CacheMode::Shared, "shared"),
        (2, CacheMode::Shared, "shared"),
        (1, CacheMode::Off, "off"),
        (2, CacheMode::Off, "off"),
    ];
    let mut reference: Option<Vec<u64>> = None;
    for &(threads, cache, label) in &configs {
        let r = run_ensemble(&data, &spec, &RunOptions { threads, cache }, None, None)
            .expect("ensemble");
        assert_eq!(r.finished(), 270);
        let m = r
            .matrix(data.names().to_vec(), Weighting::Uniform, Counting::Dag)
            .expect("matrix");
        let bits: Vec<u64> = m.share.iter().flatten().map(|x| x.to_bits()).collect();
        match &reference {
            None => reference = Some(bits),
            Some(b) => assert_eq!(b, &bits, "threads {threads} cache {label}"),
        }
        eprintln!(
            "insurance 20000, 270 gs-mwst runs, {threads} thread(s), cache {label}: {:.3} s, {:?}",
            r.seconds, r.cache
        );
    }
    let mut g = c.benchmark_group("ensemble");
    g.sample_size(10);
    for &(threads, cache, label) in &configs {
        g.bench_function(
            format!("gs-mwst-270/insurance/20000/t{threads}/{label}"),
            |b| {
                b.iter(|| {
                    run_ensemble(&data, &spec, &RunOptions { threads, cache }, None, None)
                        .expect("ensemble")
                })
            },
        );
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
