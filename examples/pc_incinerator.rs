//! PC on the incinerator's Gcomp data sets, exactly as `bnlab experiment incinerator` builds
//! them (same job seeds, same GMM discretization), with the tests behind its errors
//! (`benches/PC_INCINERATOR.md`).
//!
//! Run: `cargo run --release --example pc_incinerator [SIZES] [ALPHA]`, e.g.
//! `... -- 5000,50000 0.01`. SIZES is a comma list out of 5000, 10000, 20000, 50000 (default:
//! all four), ALPHA the tests' level (default 0.05). For each of the 10 data sets per size it
//! prints one line with each collider rule's CPDAG-SHD and missing / extra / reversed arcs,
//! then the diagnostics of the extra edge W - Mout: the largest p-value of `W ⊥ Mout | S`
//! over every set S of the other seven nodes, the BIC gain of the arc W -> Mout, the G²
//! tests of `W ⊥ Mout | D, Min` and `F ⊥ D | W, E` on the discretized data and on the hidden
//! component states, how often the GMM state of E and Min agrees with the hidden component
//! (under the best matching of labels), and PC's CPDAG-SHD when it learns from the hidden
//! states themselves.

// Examples are scripts: they may panic on a broken input and read top to bottom (Cargo.toml [lints]).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::too_many_lines)]

use bnlab::data::dataset::Dataset;
use bnlab::experiment::incinerator::{load_model, thesis_discretizations};
use bnlab::experiment::{job_seed, sample_table, Options};
use bnlab::learn::pc::{g2_test, Colliders, PcParams};
use bnlab::learn::{Algo, Constraints, LearnContext};
use bnlab::network::compare::{compare, Comparison};
use bnlab::network::dag::Dag;
use bnlab::prep::pipeline::prepare;
use bnlab::score::{ScoreKind, Scorer};

/// The sizes of the experiment, in the order its jobs are numbered.
const SIZES: [usize; 4] = [5000, 10000, 20000, 50000];
const REPS: usize = 10;

fn learn_pc(data: &Dataset, truth: &Dag, p: PcParams, seed: u64) -> Comparison {
    let scorer = Scorer::new(data, ScoreKind::Bic);
    let c = Constraints::default();
    let mut ctx = LearnContext::new(&scorer, &c).unwrap();
    ctx.seed = seed;
    let r = Algo::Pc(p).learn(&ctx).expect("pc learns");
    compare(&r.dag, truth).expect("same nodes")
}

/// Share of rows whose discretized state of `v` matches the hidden component, under the
/// best many-to-one map of states to components.
fn agreement(data: &Dataset, hidden: &Dataset, v: usize) -> f64 {
    let r = data.cardinality(v).max(hidden.cardinality(v));
    let mut m = vec![vec![0usize; r]; r];
    for i in 0..data.rows() {
        m[data.codes(v).get(i)][hidden.codes(v).get(i)] += 1;
    }
    let hit: usize = m
        .iter()
        .map(|row| row.iter().max().copied().unwrap_or(0))
        .sum();
    hit as f64 / data.rows() as f64
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let sizes: Vec<usize> = args.get(1).map_or(SIZES.to_vec(), |s| {
        s.split(',').map(|x| x.parse().expect("a size")).collect()
    });
    let alpha: f64 = args.get(2).map_or(0.05, |s| s.parse().expect("alpha"));
    let o = Options::default();
    let model = load_model(&o).expect("run from the crate root (data/incinerator)");
    let truth = model.true_dag();
    let names = model.names();
    let id = |s: &str| names.iter().position(|x| x == s).expect("a node");
    let gcomp = thesis_discretizations()
        .into_iter()
        .find(|d| d.name == "Gcomp")
        .expect("Gcomp");
    let arcs = |v: &[(usize, usize)]| {
        v.iter()
            .map(|&(a, b)| format!("{}>{}", names[a], names[b]))
            .collect::<Vec<_>>()
            .join(",")
    };
    for &n in &sizes {
        let si = SIZES
            .iter()
            .position(|&x| x == n)
            .expect("one of the sizes");
        for rep in 0..REPS {
            // The experiment's job k = size index × reps + rep, and its seed.
            let js = job_seed(o.seed, si * REPS + rep);
            let (sample, hidden) = model.sample_with_states(n, js).expect("sample");
            let table = sample_table(&sample, "incinerator.csv").expect("table");
            let data = prepare(&table, &gcomp.specs(&model), js)
                .expect("prepare")
                .data;
            assert_eq!(data.names(), &names[..]);
            let mut line = format!("N={n} rep={rep} seed={js}");
            for (rule, name) in Colliders::ALL {
                let p = PcParams {
                    alpha,
                    colliders: rule,
                    ..Default::default()
                };
                let c = learn_pc(&data, &truth, p, js);
                line += &format!(
                    " | {name}: cpdag_shd {} miss [{}] extra [{}] rev [{}]",
                    c.cpdag_shd,
                    arcs(&c.missing_arcs),
                    arcs(&c.extra_arcs),
                    arcs(&c.reversed_arcs)
                );
            }
            println!("{line}");
            let (w, mout, d, min, e, f) =
                (id("W"), id("Mout"), id("D"), id("Min"), id("E"), id("F"));
            let others: Vec<usize> = (0..data.n()).filter(|&v| v != w && v != mout).collect();
            let (mut best_p, mut best_s) = (0.0f64, vec![]);
            for mask in 0u32..(1 << others.len()) {
                let s: Vec<usize> = others
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| mask & (1 << i) != 0)
                    .map(|(_, &v)| v)
                    .collect();
                let t = g2_test(&data, w, mout, &s);
                if t.df > 0.0 && t.p_value > best_p {
                    best_p = t.p_value;
                    best_s = s;
                }
            }
            let bic = Scorer::new(&data, ScoreKind::Bic);
            let gain = bic.local(mout, &[w, d, min]) - bic.local(mout, &[d, min]);
            println!(
                "   max p(W _|_ Mout | S) over all S: {best_p:.2e} at {:?}; BIC gain of W -> Mout {gain:.1}",
                best_s.iter().map(|&v| names[v].as_str()).collect::<Vec<_>>()
            );
            let t = g2_test(&data, w, mout, &[d, min]);
            let th = g2_test(&hidden, w, mout, &[d, min]);
            let tf = g2_test(&data, f, d, &[w, e]);
            let tfh = g2_test(&hidden, f, d, &[w, e]);
            let on_hidden = learn_pc(
                &hidden,
                &truth,
                PcParams {
                    alpha,
                    ..Default::default()
                },
                js,
            );
            println!(
                "   W_|_Mout|D,Min: Gcomp G2 {:.1} df {} p {:.2e}; hidden G2 {:.1} df {} p {:.3} | F_|_D|W,E: Gcomp G2 {:.1} df {} p {:.2e}; hidden p {:.3} | agree Min {:.3} E {:.3} | PC on hidden states cpdag_shd {}",
                t.g2,
                t.df,
                t.p_value,
                th.g2,
                th.df,
                th.p_value,
                tf.g2,
                tf.df,
                tf.p_value,
                tfh.p_value,
                agreement(&data, &hidden, min),
                agreement(&data, &hidden, e),
                on_hidden.cpdag_shd
            );
        }
    }
}
