//! Writes `data/grasp/grasp.ron`, the synthetic grasp-planner model (see data/grasp/README.md).
//!
//! Run: `cargo run --release --example make_grasp [OUT.ron]`. The CPTs are written out below;
//! the low-rank loadings of the high-dimensional nodes come from ChaCha8 seeded with 2012, so
//! the output is the same on every machine. The data set itself is then drawn with
//! `bnlab sample data/grasp/grasp.ron -n 3150 --seed 2012 --digits 4 -o data/grasp/grasp.csv`.

// Examples are scripts: they may panic on a broken input and read top to bottom (Cargo.toml [lints]).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::too_many_lines)]

use bnlab::network::generative::{
    ContinuousSpec, GaussianSpec, GenerativeModel, ModelSpec, NodeSpec,
};
use bnlab::network::sample::rng_from_seed;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

fn round(x: f64, decimals: i32) -> f64 {
    let f = 10f64.powi(decimals);
    (x * f).round() / f
}

fn strs(xs: &[&str]) -> Vec<String> {
    xs.iter().map(|s| s.to_string()).collect()
}

fn discrete(name: &str, states: &[&str], parents: &[&str], cpt: &[&[f64]]) -> NodeSpec {
    NodeSpec {
        name: name.into(),
        states: strs(states),
        parents: strs(parents),
        cpt: cpt.iter().map(|r| r.to_vec()).collect(),
        continuous: None,
        clg: None,
    }
}

fn continuous(
    name: &str,
    states: &[&str],
    parents: &[&str],
    cpt: &[&[f64]],
    gaussians: Vec<GaussianSpec>,
) -> NodeSpec {
    let dim = gaussians[0].mean().len();
    NodeSpec {
        continuous: Some(ContinuousSpec { dim, gaussians }),
        ..discrete(name, states, parents, cpt)
    }
}

/// 1-dim Gaussian with mean `m` and standard deviation `sd`.
fn g1(m: f64, sd: f64) -> GaussianSpec {
    GaussianSpec::Diagonal {
        mean: vec![m],
        var: vec![round(sd * sd, 6)],
    }
}

/// Full Gaussian: mean, standard deviations and one common correlation `rho`.
fn gfull(mean: &[f64], sd: &[f64], rho: f64) -> GaussianSpec {
    let d = mean.len();
    let cov = (0..d)
        .map(|i| {
            (0..d)
                .map(|j| {
                    let c = if i == j { 1.0 } else { rho };
                    round(c * sd[i] * sd[j], 6)
                })
                .collect()
        })
        .collect();
    GaussianSpec::Full {
        mean: mean.to_vec(),
        cov,
    }
}

fn gdiag(mean: &[f64], var: f64) -> GaussianSpec {
    GaussianSpec::Diagonal {
        mean: mean.to_vec(),
        var: vec![var; mean.len()],
    }
}

fn std_normal(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = 1.0 - rng.random::<f64>();
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// `k` orthonormal random directions in `d` dimensions (Gram–Schmidt).
fn directions(rng: &mut ChaCha8Rng, d: usize, k: usize) -> Vec<Vec<f64>> {
    let mut out: Vec<Vec<f64>> = Vec::new();
    while out.len() < k {
        let mut v: Vec<f64> = (0..d).map(|_| std_normal(rng)).collect();
        for u in &out {
            let dot: f64 = v.iter().zip(u).map(|(a, b)| a * b).sum();
            for (x, y) in v.iter_mut().zip(u) {
                *x -= dot * y;
            }
        }
        let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        out.push(v.iter().map(|x| x / norm).collect());
    }
    out
}

/// A descriptor block of dimension `d` with three states: a common positive base profile,
/// state means at the corners of a triangle (side `2·√3·spread`) in the plane of the first two
/// loading directions, and loadings `W = [scales[0]·u0, scales[1]·u1, …]` times a state
/// factor, plus isotropic `noise`.
fn descriptor(
    rng: &mut ChaCha8Rng,
    d: usize,
    scales: &[f64],
    spread: f64,
    noise: f64,
    base: impl Fn(usize) -> f64,
) -> Vec<GaussianSpec> {
    let k = scales.len();
    let u = directions(rng, d, k);
    let corners = [(1.0, 0.0), (-0.5, 0.866_025), (-0.5, -0.866_025)];
    let factors = [1.0, 0.9, 1.1];
    (0..3)
        .map(|s| {
            let (a, b) = corners[s];
            let mean = (0..d)
                .map(|j| round(base(j) + spread * (a * u[0][j] + b * u[1][j]), 4))
                .collect();
            let loadings = (0..d)
                .map(|j| {
                    (0..k)
                        .map(|c| round(factors[s] * scales[c] * u[c][j], 4))
                        .collect()
                })
                .collect();
            GaussianSpec::LowRank {
                mean,
                loadings,
                noise,
            }
        })
        .collect()
}

fn main() -> bnlab::Result<()> {
    let out = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "data/grasp/grasp.ron".into());
    let mut rng = rng_from_seed(2012);
    let h = round(std::f64::consts::FRAC_1_SQRT_2, 4);
    let classes = ["cylinder", "box", "stick"];
    let zern_base = |j: usize| 3.0 + 1.5 * (j as f64 / 9.0).cos() * (-(j as f64) / 80.0).exp();
    let pzern_base = |j: usize| 2.5 + 1.2 * (j as f64 / 7.0).sin() * (-(j as f64) / 60.0).exp();
    let zern = descriptor(&mut rng, 121, &[1.2, 0.7, 0.4], 2.0, 0.05, zern_base);
    let pzern = descriptor(&mut rng, 121, &[1.0, 0.6, 0.35], 1.8, 0.05, pzern_base);
    let shcv_means = [
        [0.7, 0.1, 0.1, 0.05, 0.05],
        [0.1, 0.7, 0.1, 0.05, 0.05],
        [0.1, 0.1, 0.7, 0.05, 0.05],
    ];
    let vec5 = |rng: &mut ChaCha8Rng, means: &[[f64; 5]; 3], scale: f64| -> Vec<GaussianSpec> {
        let u = directions(rng, 5, 2);
        (0..3)
            .map(|s| GaussianSpec::LowRank {
                mean: means[s].to_vec(),
                loadings: (0..5)
                    .map(|j| vec![round(scale * u[0][j], 4), round(0.5 * scale * u[1][j], 4)])
                    .collect(),
                noise: 0.04,
            })
            .collect()
    };
    let shcv = vec5(&mut rng, &shcv_means, 0.12);
    let pshcv = vec5(&mut rng, &shcv_means, 0.14);
    let fcon_u = directions(&mut rng, 4, 2);
    let fcon_means = [
        [0.2, 0.9, 0.3, 0.1],
        [0.8, 0.8, 0.8, 0.7],
        [0.5, 0.2, 0.9, 0.9],
    ];
    let fcon: Vec<GaussianSpec> = (0..3)
        .map(|s| GaussianSpec::LowRank {
            mean: fcon_means[s].to_vec(),
            loadings: (0..4)
                .map(|j| vec![round(0.2 * fcon_u[0][j], 4), round(0.1 * fcon_u[1][j], 4)])
                .collect(),
            noise: 0.06,
        })
        .collect();

    let nodes = vec![
        // Object features.
        discrete(
            "obcl",
            &["bottle", "mug", "knife", "hammer", "box"],
            &[],
            &[&[0.22, 0.2, 0.18, 0.18, 0.22]],
        ),
        discrete(
            "task",
            &["handover", "pouring", "tooluse"],
            &["obcl"],
            &[
                &[0.35, 0.6, 0.05],
                &[0.35, 0.55, 0.1],
                &[0.4, 0.02, 0.58],
                &[0.35, 0.02, 0.63],
                &[0.6, 0.25, 0.15],
            ],
        ),
        continuous(
            "size",
            &["small", "medium", "large"],
            &["obcl"],
            &[
                &[0.2, 0.5, 0.3],
                &[0.6, 0.35, 0.05],
                &[0.4, 0.5, 0.1],
                &[0.2, 0.5, 0.3],
                &[0.2, 0.4, 0.4],
            ],
            vec![
                gfull(&[0.8, 0.6, 1.0], &[0.15, 0.12, 0.2], 0.4),
                gfull(&[1.5, 1.0, 2.0], &[0.2, 0.15, 0.3], 0.4),
                gfull(&[2.5, 1.8, 3.0], &[0.3, 0.25, 0.4], 0.4),
            ],
        ),
        discrete(
            "shcl",
            &classes,
            &["obcl"],
            &[
                &[0.85, 0.05, 0.1],
                &[0.8, 0.15, 0.05],
                &[0.05, 0.15, 0.8],
                &[0.1, 0.2, 0.7],
                &[0.05, 0.9, 0.05],
            ],
        ),
        continuous(
            "conv",
            &["convex", "nonconvex"],
            &["shcl"],
            &[&[0.7, 0.3], &[0.9, 0.1], &[0.3, 0.7]],
            vec![g1(0.92, 0.04), g1(0.75, 0.06)],
        ),
        continuous(
            "zern",
            &["z1", "z2", "z3"],
            &["shcl"],
            &[&[0.8, 0.15, 0.05], &[0.1, 0.8, 0.1], &[0.1, 0.15, 0.75]],
            zern,
        ),
        continuous(
            "shcv",
            &["v1", "v2", "v3"],
            &["shcl"],
            &[&[0.75, 0.15, 0.1], &[0.1, 0.8, 0.1], &[0.1, 0.15, 0.75]],
            shcv,
        ),
        continuous(
            "ecce",
            &["round", "oblong", "elongated"],
            &["shcl"],
            &[&[0.3, 0.5, 0.2], &[0.5, 0.35, 0.15], &[0.05, 0.2, 0.75]],
            vec![g1(0.2, 0.08), g1(0.5, 0.08), g1(0.85, 0.06)],
        ),
        // Action features.
        continuous(
            "egpc",
            &["pre1", "pre2"],
            &[],
            &[&[0.5, 0.5]],
            vec![
                gfull(&[-0.5, 0.2], &[0.3, 0.3], 0.2),
                gfull(&[0.6, -0.3], &[0.3, 0.3], -0.2),
            ],
        ),
        continuous(
            "upos",
            &["top", "side", "handle"],
            &["task", "obcl"],
            &[
                &[0.6, 0.35, 0.05],
                &[0.6, 0.3, 0.1],
                &[0.15, 0.7, 0.15],
                &[0.2, 0.6, 0.2],
                &[0.6, 0.35, 0.05],
                &[0.05, 0.9, 0.05],
                &[0.05, 0.35, 0.6],
                &[0.3, 0.4, 0.3],
                &[0.3, 0.4, 0.3],
                &[0.1, 0.8, 0.1],
                &[0.2, 0.5, 0.3],
                &[0.1, 0.3, 0.6],
                &[0.05, 0.1, 0.85],
                &[0.05, 0.1, 0.85],
                &[0.3, 0.5, 0.2],
            ],
            vec![
                gfull(&[0.0, 0.0, 0.9], &[0.15, 0.15, 0.1], 0.2),
                gfull(&[0.7, 0.0, 0.4], &[0.1, 0.2, 0.15], -0.2),
                gfull(&[-0.6, 0.1, 0.1], &[0.15, 0.1, 0.15], 0.3),
            ],
        ),
        continuous(
            "pos",
            &["upper", "middle", "lower"],
            &["upos", "size"],
            &[
                &[0.8, 0.15, 0.05],
                &[0.85, 0.1, 0.05],
                &[0.9, 0.08, 0.02],
                &[0.2, 0.6, 0.2],
                &[0.15, 0.65, 0.2],
                &[0.1, 0.6, 0.3],
                &[0.1, 0.3, 0.6],
                &[0.05, 0.3, 0.65],
                &[0.05, 0.2, 0.75],
            ],
            vec![
                gfull(&[0.0, 0.0, 1.0], &[0.2, 0.2, 0.15], 0.1),
                gfull(&[0.5, 0.0, 0.5], &[0.2, 0.2, 0.15], 0.1),
                gfull(&[0.3, 0.0, -0.2], &[0.2, 0.2, 0.15], 0.1),
            ],
        ),
        continuous(
            "dir",
            &["fromtop", "fromside", "angled"],
            &["task", "shcl"],
            &[
                &[0.5, 0.3, 0.2],
                &[0.6, 0.25, 0.15],
                &[0.3, 0.4, 0.3],
                &[0.05, 0.85, 0.1],
                &[0.1, 0.75, 0.15],
                &[0.2, 0.5, 0.3],
                &[0.15, 0.25, 0.6],
                &[0.2, 0.3, 0.5],
                &[0.05, 0.15, 0.8],
            ],
            vec![
                gdiag(&[1.0, 0.0, 0.0, 0.0], 0.03),
                gdiag(&[h, 0.0, h, 0.0], 0.03),
                gdiag(&[0.5, 0.5, 0.5, 0.5], 0.03),
            ],
        ),
        continuous(
            "dist",
            &["close", "far"],
            &["pos"],
            &[&[0.3, 0.7], &[0.7, 0.3], &[0.5, 0.5]],
            vec![g1(1.5, 0.5), g1(4.0, 1.0)],
        ),
        continuous(
            "fcon",
            &["pinch", "power", "hook"],
            &["shcl", "egpc"],
            &[
                &[0.7, 0.2, 0.1],
                &[0.4, 0.5, 0.1],
                &[0.3, 0.6, 0.1],
                &[0.1, 0.8, 0.1],
                &[0.2, 0.2, 0.6],
                &[0.1, 0.3, 0.6],
            ],
            fcon,
        ),
        // Constraint features.
        discrete(
            "pshcl",
            &classes,
            &["shcl", "upos"],
            &[
                &[0.6, 0.1, 0.3],
                &[0.85, 0.05, 0.1],
                &[0.2, 0.1, 0.7],
                &[0.1, 0.8, 0.1],
                &[0.05, 0.9, 0.05],
                &[0.1, 0.5, 0.4],
                &[0.2, 0.1, 0.7],
                &[0.15, 0.1, 0.75],
                &[0.05, 0.05, 0.9],
            ],
        ),
        continuous(
            "pzern",
            &["z1", "z2", "z3"],
            &["pshcl"],
            &[&[0.8, 0.1, 0.1], &[0.1, 0.8, 0.1], &[0.1, 0.1, 0.8]],
            pzern,
        ),
        continuous(
            "pshcv",
            &["v1", "v2", "v3"],
            &["pshcl"],
            &[&[0.75, 0.15, 0.1], &[0.1, 0.8, 0.1], &[0.1, 0.15, 0.75]],
            pshcv,
        ),
        continuous(
            "pecce",
            &["round", "oblong", "elongated"],
            &["pshcl"],
            &[&[0.3, 0.5, 0.2], &[0.5, 0.35, 0.15], &[0.05, 0.2, 0.75]],
            vec![g1(0.2, 0.08), g1(0.5, 0.08), g1(0.85, 0.06)],
        ),
        discrete(
            "isbx",
            &["yes", "no"],
            &["shcl"],
            &[&[0.3, 0.7], &[0.95, 0.05], &[0.5, 0.5]],
        ),
        continuous(
            "fvol",
            &["little", "some", "much"],
            &["task", "upos"],
            &[
                &[0.2, 0.5, 0.3],
                &[0.2, 0.4, 0.4],
                &[0.15, 0.35, 0.5],
                &[0.7, 0.25, 0.05],
                &[0.05, 0.35, 0.6],
                &[0.1, 0.4, 0.5],
                &[0.5, 0.35, 0.15],
                &[0.4, 0.4, 0.2],
                &[0.2, 0.4, 0.4],
            ],
            vec![g1(0.15, 0.08), g1(0.45, 0.08), g1(0.8, 0.08)],
        ),
        discrete(
            "g1bx",
            &["yes", "no"],
            &["isbx", "upos"],
            &[
                &[0.8, 0.2],
                &[0.7, 0.3],
                &[0.4, 0.6],
                &[0.1, 0.9],
                &[0.15, 0.85],
                &[0.2, 0.8],
            ],
        ),
        continuous(
            "gbvl",
            &["small", "medium", "large"],
            &["g1bx", "size"],
            &[
                &[0.6, 0.3, 0.1],
                &[0.3, 0.5, 0.2],
                &[0.1, 0.4, 0.5],
                &[0.4, 0.4, 0.2],
                &[0.3, 0.4, 0.3],
                &[0.2, 0.4, 0.4],
            ],
            vec![g1(0.3, 0.1), g1(0.8, 0.15), g1(1.6, 0.25)],
        ),
        continuous(
            "qeps",
            &["low", "medium", "high"],
            &["dir", "fcon"],
            &[
                &[0.5, 0.35, 0.15],
                &[0.2, 0.4, 0.4],
                &[0.4, 0.4, 0.2],
                &[0.4, 0.4, 0.2],
                &[0.1, 0.3, 0.6],
                &[0.3, 0.4, 0.3],
                &[0.6, 0.3, 0.1],
                &[0.3, 0.4, 0.3],
                &[0.2, 0.5, 0.3],
            ],
            vec![g1(0.05, 0.03), g1(0.15, 0.03), g1(0.3, 0.04)],
        ),
        continuous(
            "qvol",
            &["low", "high"],
            &["qeps"],
            &[&[0.8, 0.2], &[0.5, 0.5], &[0.2, 0.8]],
            vec![g1(0.1, 0.04), g1(0.3, 0.06)],
        ),
    ];
    let spec = ModelSpec {
        name: "grasp".into(),
        description: Some(
            "Synthetic task-oriented grasp-planner data (bnlab data set; see data/grasp/README.md). \
             Generated by examples/make_grasp.rs."
                .into(),
        ),
        nodes,
    };
    let model = GenerativeModel::from_spec(spec, "make_grasp")?;
    bnlab::io_util::write_string_atomic(std::path::Path::new(&out), &model.to_ron())?;
    eprintln!(
        "wrote {out}: {} nodes, {} arcs, {} columns",
        model.n(),
        model.true_dag().edge_count(),
        model.columns().len()
    );
    Ok(())
}
