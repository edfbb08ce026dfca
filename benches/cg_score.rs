//! Issue 26's speed goals for Gaussian nodes.
//!
//! `cg_local_5k`: one local score through `Scorer::compute` (no cache) on 5 000 rows sampled
//! from the grasp model (`data/grasp/grasp.ron`), the same rows prepared twice as the grasp
//! experiment prepares them (PCA to 88 % on the high-dimensional nodes): with the continuous
//! features kept as Gaussian nodes (`cg-bic`) and GMM-discretized (`bic`). Every continuous
//! node is the child once (18 families per parent count), its parents the k first of a
//! rotating list that starts with a discrete node and goes on with Gaussian ones, so the
//! Gaussian child has discrete + Gaussian parents and the discretized family is the same
//! nodes discretized. The goal: a CG score costs at most 3× a discrete one.
//!
//! `hc_cg_grasp`: hill climbing with the CG BIC on the grasp data set (`data/grasp/grasp.csv`,
//! the grasp experiment's data, every row) with the features as Gaussian nodes, a cold score
//! cache per run, with and without the CLG restriction. The goal: under 2 s.
//!
//! Run: `cargo bench --bench cg_score`. Figures are recorded in benches/README.md.

// Benches may panic on a broken fixture, and `criterion_main!` writes an undocumented `main` (Cargo.toml [lints]).
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::too_many_lines,
    missing_docs
)]

use std::path::PathBuf;

use bnlab::data::mixed::MixedTable;
use bnlab::experiment::grasp::{specs, specs_as};
use bnlab::experiment::sample_table;
use bnlab::learn::{Algo, Constraints, LearnContext};
use bnlab::network::generative::GenerativeModel;
use bnlab::prep::pipeline::prepare;
use bnlab::prep::spec::Model;
use bnlab::score::{ScoreKind, Scorer};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn local(c: &mut Criterion) {
    let model = GenerativeModel::read(root().join("data/grasp/grasp.ron")).unwrap();
    let table = sample_table(&model.sample(5_000, 1).unwrap(), "grasp5k.csv").unwrap();
    let gauss = prepare(&table, &specs_as(6, Model::Gaussian), 1)
        .unwrap()
        .data;
    let disc = prepare(&table, &specs(6), 1)
        .unwrap()
        .data
        .aligned_to(gauss.names())
        .unwrap();
    let names = gauss.names().to_vec();
    let discrete: Vec<usize> = (0..gauss.n()).filter(|&v| !gauss.is_gaussian(v)).collect();
    let continuous: Vec<usize> = (0..gauss.n()).filter(|&v| gauss.is_gaussian(v)).collect();
    let mut group = c.benchmark_group("cg_local_5k");
    for k in 0..=3usize {
        let families: Vec<(usize, Vec<usize>)> = continuous
            .iter()
            .enumerate()
            .map(|(i, &v)| {
                let mut ps = Vec::new();
                if k >= 1 {
                    ps.push(discrete[i % discrete.len()]);
                }
                let others: Vec<usize> = continuous.iter().copied().filter(|&u| u != v).collect();
                for j in 1..k {
                    ps.push(others[(i + 5 * j) % others.len()]);
                }
                ps.sort_unstable();
                (v, ps)
            })
            .collect();
        if k == 3 {
            let (v, ps) = &families[0];
            eprintln!(
                "e.g. {} | {:?}",
                names[*v],
                ps.iter().map(|&p| names[p].as_str()).collect::<Vec<_>>()
            );
        }
        group.throughput(Throughput::Elements(families.len() as u64));
        for (label, data, kind) in [
            ("cg-bic", &gauss, ScoreKind::CgBic),
            ("bic (discretized)", &disc, ScoreKind::Bic),
        ] {
            // Warm: one scorer for every iteration, as a search uses it (its row bitsets,
            // or its per-configuration moments, built once). The score cache is off, so
            // every call computes the local score.
            let scorer = Scorer::with_cache(data, kind, false);
            group.bench_with_input(
                BenchmarkId::new(format!("{label}, warm"), k),
                &families,
                |b, fams| {
                    b.iter(|| {
                        let mut s = 0.0;
                        for (v, ps) in fams {
                            s += scorer.compute(*v, ps);
                        }
                        s
                    })
                },
            );
            // Cold: a fresh scorer for every family (row-pass counting; moments computed
            // for the family alone).
            group.bench_with_input(
                BenchmarkId::new(format!("{label}, cold"), k),
                &families,
                |b, fams| {
                    b.iter(|| {
                        let mut s = 0.0;
                        for (v, ps) in fams {
                            s += Scorer::with_cache(data, kind, false).compute(*v, ps);
                        }
                        s
                    })
                },
            );
        }
    }
    group.finish();
}

fn hc(c: &mut Criterion) {
    let table = MixedTable::read(root().join("data/grasp/grasp.csv")).unwrap();
    let data = prepare(&table, &specs_as(6, Model::Gaussian), 1)
        .unwrap()
        .data;
    let mut group = c.benchmark_group("hc_cg_grasp");
    group.sample_size(10);
    for clg in [true, false] {
        let mut cons = Constraints::default();
        if clg {
            cons.forbid_gaussian_into_discrete(&data);
        }
        let label = if clg {
            "clg restriction"
        } else {
            "unrestricted"
        };
        group.bench_function(label, |b| {
            b.iter(|| {
                let scorer = Scorer::new(&data, ScoreKind::CgBic);
                let ctx = LearnContext::new(&scorer, &cons).unwrap();
                Algo::Hc(Default::default()).learn(&ctx).unwrap().score
            })
        });
    }
    group.finish();
}

criterion_group!(benches, local, hc);
criterion_main!(benches);
