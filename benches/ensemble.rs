//! Ensemble benchmark (bnlab issue 5): GS+MWST from every node as root with 10 runs each
//! (270 runs) on INSURANCE, 20 000 rows sampled with seed 1, BIC, for 1 and 2 worker threads
//! and the score cache shared or off. `cargo bench --bench ensemble`; figures in
//! benches/README.md (the CLI equivalent is `bnlab ensemble --data ins.csv --algo gs-mwst
//! --roots all --restarts 10 --threads T --cache shared|off --json`).
//!
//! Before timing, the edge matrices of every configuration are checked bit-identical (the
//! engine's determinism guarantee), so a speed-up that changed results would stop the bench.

use std::path::PathBuf;

use bnlab::ensemble::{
    run_ensemble, CacheMode, Counting, EnsembleSpec, Roots, RunOptions, Subsets, Weighting,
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

fn bench(c: &mut Criterion) {
    let net = read_bif(insurance_path()).expect("insurance.bif");
    let data = sample(&net, 20_000, 1).expect("sampling");
    let spec = EnsembleSpec {
        algo: Algo::from_name("gs-mwst").expect("gs-mwst"),
        score: ScoreKind::Bic,
        roots: Roots::All,
        restarts: 10,
        bootstrap: None,
        subsets: Subsets::All,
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
