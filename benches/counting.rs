//! Local-score evaluations per second on ALARM (20 000 sampled rows), for parent sets of size
//! 0 to 3, with the cache off so that every evaluation counts and scores.
//!
//! The scorer counts small families with row bitsets once it has computed 256 scores
//! (`src/score/bitsets.rs`), so `local_score_alarm_20k` measures that path where it applies;
//! `row_pass_alarm_20k` counts the same families by a pass over the rows
//! (`family_counts`), the path every family took before.
//!
//! Run: `cargo bench --bench counting`. Figures are recorded in benches/README.md.

// Benches may panic on a broken fixture, and `criterion_main!` writes an undocumented `main` (Cargo.toml [lints]).
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::too_many_lines,
    missing_docs
)]

use std::path::PathBuf;

use bnlab::network::{bif::read_bif, sample::sample};
use bnlab::score::{family_counts, local_score, ScoreKind, Scorer};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};

fn alarm_path() -> PathBuf {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let local = root.join("data/networks/alarm.bif");
    if local.exists() {
        local
    } else {
        root.join("../shared/networks/alarm.bif")
    }
}

fn bench(c: &mut Criterion) {
    let net = read_bif(alarm_path()).expect("alarm.bif");
    let data = sample(&net, 20_000, 1).unwrap();
    let n = data.n();
    // A fixed, varied list of families: child v with the next k nodes (mod n) as parents.
    let mut group = c.benchmark_group("local_score_alarm_20k");
    for k in 0..=3usize {
        let families: Vec<(usize, Vec<usize>)> = (0..n)
            .map(|v| (v, (1..=k).map(|j| (v + 7 * j) % n).collect()))
            .collect();
        group.throughput(Throughput::Elements(families.len() as u64));
        for kind in [ScoreKind::Bic, ScoreKind::BDeu { ess: 1.0 }] {
            let scorer = Scorer::with_cache(&data, kind, false);
            group.bench_with_input(BenchmarkId::new(kind.name(), k), &families, |b, fams| {
                b.iter(|| {
                    let mut s = 0.0;
                    for (v, ps) in fams {
                        s += scorer.local(*v, ps);
                    }
                    s
                })
            });
        }
    }
    group.finish();
    let mut group = c.benchmark_group("row_pass_alarm_20k");
    for k in 0..=3usize {
        let families: Vec<(usize, Vec<usize>)> = (0..n)
            .map(|v| (v, (1..=k).map(|j| (v + 7 * j) % n).collect()))
            .collect();
        group.throughput(Throughput::Elements(families.len() as u64));
        let kind = ScoreKind::Bic;
        group.bench_with_input(BenchmarkId::new(kind.name(), k), &families, |b, fams| {
            b.iter(|| {
                let mut s = 0.0;
                for (v, ps) in fams {
                    s += local_score(kind, &family_counts(&data, *v, ps), data.rows() as f64);
                }
                s
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
