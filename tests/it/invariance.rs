//! Column-order invariance (issue 13; ARCHITECTURE.md, "Determinism and column-order
//! invariance"): for a fixed seed, permuting the data's columns gives the same result, arc for
//! arc by node name and score for score to the bit, for every learner, for ensembles and for
//! the threshold step; and `--truth` never changes what is learned.

use std::collections::BTreeSet;

use rand::seq::SliceRandom;
use rand::SeedableRng;

use bnlab::data::dataset::Dataset;
use bnlab::ensemble::{
    run_ensemble, threshold_dag_with, Counting, EnsembleSpec, Presence, Roots, RunOptions,
    RunSettings, Subsets, Weighting,
};
use bnlab::learn::exact::ExactParams;
use bnlab::learn::gs_mwst::GsMwstParams;
use bnlab::learn::hill_climb::{HcParams, TabuParams};
use bnlab::learn::k2::K2Params;
use bnlab::learn::mwst::MwstParams;
use bnlab::learn::order_search::OrderSearchParams;
use bnlab::learn::pc::{Colliders, PcParams};
use bnlab::learn::{Algo, Constraints, LearnContext, LearnResult};
use bnlab::network::bif::read_bif;
use bnlab::network::dag::Dag;
use bnlab::network::sample::sample;
use bnlab::score::{ScoreKind, Scorer};

use crate::common::{bnlab, network_path, root};

type Named = BTreeSet<(String, String)>;

fn named(d: &Dag, names: &[String]) -> Named {
    d.edges()
        .iter()
        .map(|&(a, b)| (names[a].clone(), names[b].clone()))
        .collect()
}

/// Five seeded column permutations of `n` columns, none the identity.
fn permutations(n: usize, seed: u64) -> Vec<Vec<usize>> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::new();
    while out.len() < 5 {
        let mut p: Vec<usize> = (0..n).collect();
        p.shuffle(&mut rng);
        if p.iter().enumerate().any(|(i, &v)| i != v) {
            out.push(p);
        }
    }
    out
}

/// The three test data sets: ASIA and SACHS from their BIFs, CAR from data/car.
fn data_sets() -> Vec<(&'static str, Dataset)> {
    let asia = read_bif(network_path("asia")).unwrap();
    let sachs = read_bif(network_path("sachs")).unwrap();
    let car = read_bif(root().join("data/car/car.bif")).unwrap();
    vec![
        ("asia", sample(&asia, 3000, 11).unwrap()),
        ("sachs", sample(&sachs, 2000, 12).unwrap()),
        ("car", sample(&car, 3000, 13).unwrap()),
    ]
}

/// Every learner, with the parameters that name nodes given by name on `data`.
fn learners(data: &Dataset) -> Vec<Algo> {
    let id = |s: &str| data.require(s).unwrap();
    let n = data.n();
    let first = data.names().iter().min().unwrap().clone();
    // A K2 order and an hc start DAG given by name: the alphabetical order, and the arc
    // between the two alphabetically first nodes.
    let mut alpha: Vec<String> = data.names().to_vec();
    alpha.sort();
    let order: Vec<usize> = alpha.iter().map(|s| id(s)).collect();
    let start = Dag::from_edges(n, &[(id(&alpha[0]), id(&alpha[1]))]).unwrap();
    vec![
        Algo::Mwst(MwstParams::default()),
        Algo::Mwst(MwstParams {
            root: Some(id(&first)),
            ..Default::default()
        }),
        Algo::K2(K2Params::default()),
        Algo::K2(K2Params {
            order: Some(order),
            root: None,
        }),
        Algo::Hc(HcParams::default()),
        Algo::Hc(HcParams {
            start: Some(start),
            ..Default::default()
        }),
        Algo::Tabu(TabuParams {
            restarts: 2,
            ..Default::default()
        }),
        Algo::GsMwst(GsMwstParams::default()),
        Algo::GsMwst(GsMwstParams {
            forest: true,
            restarts: 1,
            ..Default::default()
        }),
        Algo::Pc(PcParams::default()),
        Algo::Pc(PcParams {
            colliders: Colliders::Sepset,
            ..Default::default()
        }),
        Algo::Pc(PcParams {
            colliders: Colliders::Conservative,
            ..Default::default()
        }),
        Algo::Exact(ExactParams {
            max_parents: Some(2),
            ..Default::default()
        }),
        Algo::OrderSearch(OrderSearchParams::default()),
        Algo::Ges(Default::default()),
        Algo::Boss(Default::default()),
        Algo::Boss(bnlab::learn::boss::BossParams {
            starts: 3,
            bes: false,
        }),
    ]
}

/// The learner's parameters moved onto `perm`'s column order (new column k is old perm[k]).
fn moved(algo: &Algo, perm: &[usize]) -> Algo {
    let inv = bnlab::learn::order::inverse(perm);
    let mut a = algo.clone();
    match &mut a {
        Algo::Mwst(p) => p.root = p.root.map(|v| inv[v]),
        Algo::GsMwst(p) => p.root = p.root.map(|v| inv[v]),
        Algo::K2(p) => {
            p.root = p.root.map(|v| inv[v]);
            if let Some(o) = &mut p.order {
                o.iter_mut().for_each(|v| *v = inv[*v]);
            }
        }
        Algo::Hc(p) => {
            if let Some(d) = &mut p.start {
                let e: Vec<(usize, usize)> =
                    d.edges().iter().map(|&(x, y)| (inv[x], inv[y])).collect();
                *d = Dag::from_edges(d.n(), &e).unwrap();
            }
        }
        _ => {}
    }
    a
}

fn learn(data: &Dataset, algo: &Algo, cons: &Constraints, seed: u64) -> LearnResult {
    let scorer = Scorer::new(data, ScoreKind::Bic);
    let mut ctx = LearnContext::new(&scorer, cons).unwrap();
    ctx.seed = seed;
    algo.learn(&ctx).unwrap()
}

fn moved_constraints(c: &Constraints, perm: &[usize]) -> Constraints {
    let inv = bnlab::learn::order::inverse(perm);
    let m = |v: &[(usize, usize)]| v.iter().map(|&(a, b)| (inv[a], inv[b])).collect();
    Constraints {
        forbidden: m(&c.forbidden),
        required: m(&c.required),
        max_parents: c.max_parents,
    }
}

/// The learner's name in messages (PC with its collider rule).
fn label(algo: &Algo) -> String {
    match algo {
        Algo::Pc(p) => format!("pc --orient {}", p.colliders.name()),
        a => a.name().to_string(),
    }
}

#[test]
fn every_learner_gives_the_same_dag_in_any_column_order() {
    for (net, data) in data_sets() {
        let names = data.names().to_vec();
        // One forbidden arc, named: the two alphabetically last nodes.
        let mut alpha = names.clone();
        alpha.sort();
        let k = alpha.len();
        let cons = Constraints {
            forbidden: vec![(
                data.require(&alpha[k - 1]).unwrap(),
                data.require(&alpha[k - 2]).unwrap(),
            )],
            required: vec![],
            max_parents: Some(4),
        };
        for algo in learners(&data) {
            for seed in [3u64, 4] {
                let base = learn(&data, &algo, &cons, seed);
                let want = named(&base.dag, &names);
                let want_und: BTreeSet<(String, String)> = base
                    .undirected
                    .iter()
                    .map(|&(a, b)| {
                        let (x, y) = (names[a].clone(), names[b].clone());
                        if x < y {
                            (x, y)
                        } else {
                            (y, x)
                        }
                    })
                    .collect();
                for perm in permutations(names.len(), seed * 31 + names.len() as u64) {
                    let pd = data.select_nodes(&perm);
                    let pn = pd.names().to_vec();
                    let r = learn(
                        &pd,
                        &moved(&algo, &perm),
                        &moved_constraints(&cons, &perm),
                        seed,
                    );
                    assert_eq!(
                        named(&r.dag, &pn),
                        want,
                        "{net} {} seed {seed} perm {perm:?}",
                        label(&algo)
                    );
                    assert_eq!(
                        r.score.to_bits(),
                        base.score.to_bits(),
                        "{net} {} seed {seed}: score {} vs {}",
                        label(&algo),
                        r.score,
                        base.score
                    );
                    let und: BTreeSet<(String, String)> = r
                        .undirected
                        .iter()
                        .map(|&(a, b)| {
                            let (x, y) = (pn[a].clone(), pn[b].clone());
                            if x < y {
                                (x, y)
                            } else {
                                (y, x)
                            }
                        })
                        .collect();
                    assert_eq!(und, want_und, "{net} {}", label(&algo));
                }
            }
        }
    }
}

/// Seeds are in charge of the ties: across seeds hill climbing does not always give the
/// same DAG on ASIA (its reversible arcs fall both ways), so an ensemble over seeds averages.
#[test]
fn the_seed_breaks_the_ties() {
    let (_, data) = data_sets().remove(0);
    let dags: BTreeSet<Named> = (0..12u64)
        .map(|s| {
            named(
                &learn(
                    &data,
                    &Algo::Hc(HcParams::default()),
                    &Constraints::default(),
                    s,
                )
                .dag,
                data.names(),
            )
        })
        .collect();
    assert!(dags.len() >= 2, "{dags:?}");
}

fn matrix_by_name(m: &[Vec<f64>], names: &[String]) -> Vec<(String, String, u64)> {
    let mut v = Vec::new();
    for (i, row) in m.iter().enumerate() {
        for (j, x) in row.iter().enumerate() {
            v.push((names[i].clone(), names[j].clone(), x.to_bits()));
        }
    }
    v.sort();
    v
}

#[test]
fn ensembles_and_the_threshold_are_column_order_invariant() {
    let car = read_bif(root().join("data/car/car.bif")).unwrap();
    let data = sample(&car, 3000, 21).unwrap();
    let names = data.names().to_vec();
    let specs = [
        EnsembleSpec {
            runs: RunSettings {
                algo: Algo::GsMwst(GsMwstParams::default()),
                score: ScoreKind::Bic,
                roots: Roots::All,
                restarts: 2,
                bootstrap: None,
                subsets: Subsets::All,
            },
            constraints: Constraints::default(),
            seed: 5,
        },
        EnsembleSpec {
            runs: RunSettings {
                algo: Algo::Hc(HcParams::default()),
                score: ScoreKind::Bic,
                roots: Roots::Default,
                restarts: 2,
                bootstrap: Some(3),
                subsets: Subsets::Cover { size: 6 },
            },
            constraints: Constraints::default(),
            seed: 6,
        },
        EnsembleSpec {
            runs: RunSettings {
                algo: Algo::K2(K2Params::default()),
                score: ScoreKind::BDeu { ess: 1.0 },
                roots: Roots::All,
                restarts: 2,
                bootstrap: None,
                subsets: Subsets::All,
            },
            constraints: Constraints::default(),
            seed: 7,
        },
    ];
    for spec in &specs {
        let run = |d: &Dataset| {
            let r = run_ensemble(d, spec, &RunOptions::default(), None, None).unwrap();
            let mut out = Vec::new();
            for (w, c) in [
                (Weighting::Uniform, Counting::Dag),
                (Weighting::Score, Counting::Equivalence),
            ] {
                let m = r.matrix(d.names().to_vec(), w, c).unwrap();
                let mut dags = Vec::new();
                for p in [Presence::Directed, Presence::Undirected] {
                    for t in [0.3, 0.5, 0.75] {
                        let th = threshold_dag_with(&m.share, t, p, &[], &[], d.names()).unwrap();
                        dags.push(named(&th.dag, d.names()));
                    }
                }
                out.push((matrix_by_name(&m.share, d.names()), dags));
            }
            out
        };
        let base = run(&data);
        for perm in permutations(names.len(), 77) {
            let pd = data.select_nodes(&perm);
            assert!(run(&pd) == base, "{} perm {perm:?}", spec.runs.algo.name());
        }
    }
}

fn learned_edges(args: &[&str]) -> serde_json::Value {
    let o = bnlab().args(args).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    v["edges"].clone()
}

#[test]
fn truth_never_changes_what_is_learned() {
    let net = read_bif(network_path("asia")).unwrap();
    let data = sample(&net, 2000, 4).unwrap();
    // Columns in reverse order, so that the truth's order differs from the file's.
    let rev: Vec<usize> = (0..data.n()).rev().collect();
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("asia_rev.csv");
    let f = std::fs::File::create(&csv).unwrap();
    bnlab::data::csv::write_discrete(&data.select_nodes(&rev), f).unwrap();
    let csv = csv.to_str().unwrap();
    let truth = network_path("asia");
    let truth = truth.to_str().unwrap();
    for algo in ["hc", "gs-mwst", "pc", "k2"] {
        let base = [
            "learn", "--json", "--algo", algo, "--seed", "2", "--data", csv,
        ];
        let without = learned_edges(&base);
        let mut with: Vec<&str> = base.to_vec();
        with.extend(["--truth", truth]);
        assert_eq!(learned_edges(&with), without, "learn {algo}");
    }
    let base = [
        "ensemble", "--json", "--algo", "gs-mwst", "--roots", "all", "--data", csv,
    ];
    let run = |extra: &[&str]| {
        let mut a: Vec<&str> = base.to_vec();
        a.extend(extra);
        let o = bnlab().args(&a).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        (v["matrix"].clone(), v["edges"].clone())
    };
    assert_eq!(run(&["--truth", truth]), run(&[]));
}

/// `text` (a CSV) with its columns in the order `perm` (new column `c` is old `perm[c]`).
fn permute_csv(text: &str, perm: &[usize]) -> String {
    let mut r = csv::ReaderBuilder::new()
        .has_headers(false)
        .from_reader(text.as_bytes());
    let mut w = csv::Writer::from_writer(Vec::new());
    for rec in r.records() {
        let rec = rec.unwrap();
        assert_eq!(rec.len(), perm.len());
        w.write_record(perm.iter().map(|&c| &rec[c])).unwrap();
    }
    String::from_utf8(w.into_inner().unwrap()).unwrap()
}

/// A confusion matrix with its mean posteriors to 12 decimals: exact inference multiplies
/// factors in the order of the network's node indices, so posteriors agree across node
/// orders to rounding, not to the bit (ARCHITECTURE.md, "Determinism").
fn confusion_text(c: &bnlab::session::model::Confusion) -> String {
    let mean: Vec<Vec<String>> = c
        .mean_posterior
        .iter()
        .map(|r| r.iter().map(|x| format!("{x:.12}")).collect())
        .collect();
    format!("{} {:?} {:?} {mean:?}", c.target, c.states, c.counts)
}

/// Everything a computed session holds, keyed by node names (so that it can be compared
/// across column and node orders), floats as bits (posteriors to 12 decimals).
fn session_by_name(r: &bnlab::session::model::Results) -> String {
    let names: Vec<String> = r.nodes.iter().map(|n| n.name.clone()).collect();
    let mut nodes: Vec<String> = r.nodes.iter().map(|n| format!("{n:?}")).collect();
    nodes.sort();
    let m = r.edge_matrix.as_ref().expect("an edge matrix");
    let support: Vec<Vec<f64>> = m
        .support
        .iter()
        .map(|row| row.iter().map(|&x| x as f64).collect())
        .collect();
    let dag: BTreeSet<_> = r.dag.iter().cloned().collect();
    let skipped: BTreeSet<_> = r.skipped.iter().cloned().collect();
    format!(
        "nodes {nodes:?}\nrows {:?} runs {:?}\nshare {:?}\nsupport {:?}\nthreshold {:?}\n\
         dag {dag:?}\nskipped {skipped:?}\nscore {:?}\nshd {:?}\nparameters {:?}\n\
         confusion {:?}\nbaselines {:?}",
        r.rows,
        r.runs,
        matrix_by_name(&m.share, &names),
        matrix_by_name(&support, &names),
        r.threshold.map(f64::to_bits),
        r.score.map(f64::to_bits),
        r.shd,
        r.parameters.as_ref().map(|p| (
            p.free_parameters,
            p.unseen_configurations,
            p.log_likelihood.to_bits()
        )),
        r.confusion.as_ref().map(confusion_text),
        r.baselines
            .iter()
            .map(|b| format!("{} {} {}", b.algo, b.arcs, confusion_text(&b.confusion)))
            .collect::<Vec<_>>(),
    )
}

/// Sessions (issue 13 item 1): the example sessions computed from a copy of their data with
/// the columns shuffled and their node specs in another order give the same results, by
/// name, to the bit: the preparation (GMMs, PCA, soft nodes in grasp), the split, the
/// ensemble's edge matrix, the threshold DAG, its score, the fit and the confusion matrix.
#[test]
fn sessions_are_column_and_node_order_invariant() {
    for name in ["car", "incinerator", "grasp", "alarm"] {
        let path = root().join(format!("sessions/{name}.ron"));
        let s = bnlab::session::load(&path).unwrap();
        let base = path.parent().unwrap().to_path_buf();
        let options = RunOptions::default();
        let want = bnlab::session::compute::compute_all(&s, &base, &options, None, None)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let want = session_by_name(&want.results);
        let data = bnlab::session::compute::resolve(&base, &s.data.path);
        let text = std::fs::read_to_string(&data).unwrap();
        let columns = text.lines().next().unwrap().split(',').count();
        for seed in [1u64, 2] {
            let dir = tempfile::tempdir().unwrap();
            let mut perm: Vec<usize> = (0..columns).collect();
            perm.shuffle(&mut rand_chacha::ChaCha8Rng::seed_from_u64(seed));
            let file = dir.path().join(data.file_name().unwrap());
            std::fs::write(&file, permute_csv(&text, &perm)).unwrap();
            let mut moved = s.clone();
            moved.data.path = file.display().to_string();
            moved.data.sha256 = None;
            moved
                .nodes
                .shuffle(&mut rand_chacha::ChaCha8Rng::seed_from_u64(seed + 10));
            assert_ne!(
                moved.nodes.iter().map(|n| &n.name).collect::<Vec<_>>(),
                s.nodes.iter().map(|n| &n.name).collect::<Vec<_>>()
            );
            let got = bnlab::session::compute::compute_all(&moved, &base, &options, None, None)
                .unwrap_or_else(|e| panic!("{name}, order {seed}: {e}"));
            let got = session_by_name(&got.results);
            if got != want {
                let diff: Vec<_> = got
                    .lines()
                    .zip(want.lines())
                    .filter(|(a, b)| a != b)
                    .map(|(a, b)| format!("got  {:.300}\nwant {:.300}", a, b))
                    .collect();
                panic!("{name}, column order {seed}:\n{}", diff.join("\n"));
            }
        }
    }
}
