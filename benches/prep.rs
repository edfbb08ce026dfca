//! Benchmarks of continuous-node preparation: PCA of a 3150 × 121 block (the grasp data's
//! Zernike columns) and a Gaussian mixture with k chosen by BIC (k ≤ 6) on 3000 × 6.
//! Fixed seeds; `cargo bench --bench prep`.

// Benches may panic on a broken fixture, and `criterion_main!` writes an undocumented `main` (Cargo.toml [lints]).
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::too_many_lines,
    missing_docs
)]

use criterion::{criterion_group, criterion_main, Criterion};
use ndarray::Array2;
use rand::Rng;

use bnlab::network::sample::rng_from_seed;
use bnlab::prep::gmm::GmmParams;
use bnlab::prep::pca::{PcaKeep, PcaParams};
use bnlab::prep::Components;

fn normal<R: Rng>(rng: &mut R) -> f64 {
    let u: f64 = 1.0 - rng.random::<f64>();
    let v: f64 = rng.random::<f64>();
    (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
}

/// N × d rows from a low-rank-plus-noise model (a few strong directions), like image moments.
fn low_rank(n: usize, d: usize, rank: usize, seed: u64) -> Array2<f64> {
    let mut rng = rng_from_seed(seed);
    let load = Array2::from_shape_fn((rank, d), |_| normal(&mut rng));
    let f = Array2::from_shape_fn((n, rank), |(_, j)| normal(&mut rng) * (rank - j) as f64);
    let noise = Array2::from_shape_fn((n, d), |_| 0.1 * normal(&mut rng));
    f.dot(&load) + noise
}

/// N × d rows from a mixture of `k` Gaussians with random means.
fn mixture(n: usize, d: usize, k: usize, seed: u64) -> Array2<f64> {
    let mut rng = rng_from_seed(seed);
    let means = Array2::from_shape_fn((k, d), |_| 4.0 * normal(&mut rng));
    Array2::from_shape_fn((n, d), |(i, j)| means[[i % k, j]] + normal(&mut rng))
}

fn bench(c: &mut Criterion) {
    let x = low_rank(3150, 121, 8, 1);
    c.bench_function("pca_3150x121_var0.88", |b| {
        b.iter(|| {
            PcaParams {
                keep: PcaKeep::Variance(0.88),
                scale: false,
            }
            .fit(&x)
            .unwrap()
            .transform(&x)
            .unwrap()
        })
    });
    let y = mixture(3000, 6, 4, 2);
    let mut g = c.benchmark_group("gmm");
    g.sample_size(10);
    g.bench_function("gmm_3000x6_auto6", |b| {
        b.iter(|| GmmParams::new(Components::auto(6), 3).fit(&y).unwrap())
    });
    g.bench_function("gmm_3000x6_fixed4", |b| {
        b.iter(|| GmmParams::new(Components::Fixed(4), 3).fit(&y).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
