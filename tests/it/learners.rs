//! Score-based learners: MWST, K2, hill climbing, tabu, GS+MWST (and `bnlab learn`).

use std::sync::Mutex;

use bnlab::data::dataset::Dataset;
use bnlab::learn::hill_climb::{improvement_epsilon, HcParams, TabuParams};
use bnlab::learn::k2::K2Params;
use bnlab::learn::mwst::{MwstParams, MwstWeights};
use bnlab::learn::{gs_mwst::GsMwstParams, Algo, Constraints, LearnContext, LearnResult};
use bnlab::network::bayesnet::{BayesNet, Cpt, Variable};
use bnlab::network::dag::Dag;
use bnlab::network::sample::sample;
use bnlab::score::{ScoreKind, Scorer};

use crate::common::bnlab;

fn yn(name: &str) -> Variable {
    Variable::new(name, vec!["yes".into(), "no".into()])
}

/// ASIA (Lauritzen & Spiegelhalter 1988) with bnlearn's CPTs, built by hand.
/// Nodes: 0 asia, 1 tub, 2 smoke, 3 lung, 4 bronc, 5 either, 6 xray, 7 dysp.
fn asia() -> BayesNet {
    let vars = [
        "asia", "tub", "smoke", "lung", "bronc", "either", "xray", "dysp",
    ]
    .iter()
    .map(|n| yn(n))
    .collect();
    let cpt = |parents: Vec<usize>, values: Vec<f64>| Cpt { parents, values };
    let cpts = vec![
        cpt(vec![], vec![0.01, 0.99]),
        cpt(vec![0], vec![0.05, 0.95, 0.01, 0.99]),
        cpt(vec![], vec![0.5, 0.5]),
        cpt(vec![2], vec![0.1, 0.9, 0.01, 0.99]),
        cpt(vec![2], vec![0.6, 0.4, 0.3, 0.7]),
        // either | lung, tub (tub fastest): logical OR
        cpt(vec![3, 1], vec![1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 1.0]),
        cpt(vec![5], vec![0.98, 0.02, 0.05, 0.95]),
        // dysp | bronc, either (either fastest)
        cpt(vec![4, 5], vec![0.9, 0.1, 0.8, 0.2, 0.7, 0.3, 0.1, 0.9]),
    ];
    BayesNet::new("asia", vars, cpts).unwrap()
}

/// A 5-node network with strong, distinct dependencies (a tree plus one v-structure).
fn five() -> BayesNet {
    let vars = (0..5).map(|i| yn(&format!("N{i}"))).collect();
    let cpt = |parents: Vec<usize>, values: Vec<f64>| Cpt { parents, values };
    let cpts = vec![
        cpt(vec![], vec![0.4, 0.6]),
        cpt(vec![0], vec![0.9, 0.1, 0.2, 0.8]),
        cpt(vec![1], vec![0.75, 0.25, 0.3, 0.7]),
        cpt(vec![0], vec![0.65, 0.35, 0.35, 0.65]),
        cpt(vec![2, 3], vec![0.95, 0.05, 0.6, 0.4, 0.45, 0.55, 0.1, 0.9]),
    ];
    BayesNet::new("five", vars, cpts).unwrap()
}

fn all_algos() -> Vec<Algo> {
    vec![
        Algo::Mwst(MwstParams::default()),
        Algo::K2(K2Params::default()),
        Algo::Hc(HcParams::default()),
        Algo::Tabu(TabuParams {
            restarts: 2,
            ..TabuParams::default()
        }),
        Algo::GsMwst(GsMwstParams {
            restarts: 2,
            ..GsMwstParams::default()
        }),
        Algo::Ges(Default::default()),
        Algo::Boss(Default::default()),
        Algo::Boss(bnlab::learn::boss::BossParams {
            starts: 3,
            bes: false,
        }),
    ]
}

fn run(data: &Dataset, algo: &Algo, cons: &Constraints, seed: u64) -> LearnResult {
    let scorer = Scorer::new(data, ScoreKind::Bic);
    let mut ctx = LearnContext::new(&scorer, cons).unwrap();
    ctx.seed = seed;
    algo.learn(&ctx).unwrap()
}

/// All DAGs one add / delete / reverse away that satisfy `cons` (enumerated with `Dag`'s own
/// checks, independently of the learners' move tables).
fn neighbours(dag: &Dag, cons: &Constraints) -> Vec<Dag> {
    let n = dag.n();
    let mut out = Vec::new();
    for a in 0..n {
        for b in 0..n {
            if a == b {
                continue;
            }
            let mut d = dag.clone();
            if dag.has_edge(a, b) {
                d.remove_edge(a, b);
                out.push(d.clone());
                if d.try_add_edge(b, a).is_ok() {
                    out.push(d);
                }
            } else if d.try_add_edge(a, b).is_ok() {
                out.push(d);
            }
        }
    }
    out.retain(|d| cons.satisfied_by(d));
    out
}

fn assert_local_optimum(scorer: &Scorer, r: &LearnResult, cons: &Constraints) {
    let s = scorer.total(&r.dag);
    assert!((s - r.score).abs() < 1e-6 * (1.0 + s.abs()));
    for d in neighbours(&r.dag, cons) {
        let t = scorer.total(&d);
        assert!(
            t <= s + 10.0 * improvement_epsilon(s),
            "neighbour {:?} scores {t} > {s}",
            d.edges()
        );
    }
}

fn monotone_progress(data: &Dataset, algo: &Algo, cons: &Constraints) -> (LearnResult, Vec<f64>) {
    let scorer = Scorer::new(data, ScoreKind::Bic);
    let seen = Mutex::new(Vec::new());
    let cb = |p: bnlab::learn::Progress| seen.lock().unwrap().push(p.score);
    let mut ctx = LearnContext::new(&scorer, cons).unwrap();
    ctx.progress = Some(&cb);
    ctx.seed = 3;
    let r = algo.learn(&ctx).unwrap();
    let scores = seen.into_inner().unwrap();
    assert!(!scores.is_empty());
    for w in scores.windows(2) {
        assert!(w[1] >= w[0], "progress went down: {} -> {}", w[0], w[1]);
    }
    assert!(
        (scores.last().unwrap() - r.score).abs() < 1e-6 * (1.0 + r.score.abs()),
        "last progress {} vs final {}",
        scores.last().unwrap(),
        r.score
    );
    assert_local_optimum(&scorer, &r, cons);
    (r, scores)
}

#[test]
fn hc_and_tabu_never_decrease_and_end_at_a_local_optimum() {
    let data = sample(&asia(), 3000, 11).unwrap();
    let none = Constraints::default();
    let (hc, s) = monotone_progress(&data, &Algo::Hc(HcParams::default()), &none);
    assert_eq!(s.len(), hc.iterations);
    assert!(hc.dag.edge_count() >= 4);
    let tabu = Algo::Tabu(TabuParams {
        restarts: 3,
        ..TabuParams::default()
    });
    let (t, _) = monotone_progress(&data, &tabu, &none);
    assert!(t.score >= hc.score - 1e-6);
    let gs = Algo::GsMwst(GsMwstParams {
        restarts: 2,
        ..GsMwstParams::default()
    });
    monotone_progress(&data, &gs, &none);
    // With constraints: the optimum is among the constrained neighbours only.
    let cons = Constraints {
        forbidden: vec![(5, 6), (6, 5), (2, 3)],
        required: vec![(0, 7)],
        max_parents: Some(1),
    };
    let (r, _) = monotone_progress(&data, &Algo::Hc(HcParams::default()), &cons);
    assert!(cons.satisfied_by(&r.dag));
    monotone_progress(&data, &tabu, &cons);
}

#[test]
fn hc_from_a_start_dag_and_max_iter() {
    let data = sample(&five(), 2000, 5).unwrap();
    let scorer = Scorer::new(&data, ScoreKind::Bic);
    let cons = Constraints::default();
    let ctx = LearnContext::new(&scorer, &cons).unwrap();
    let start = Dag::from_edges(5, &[(4, 0), (4, 1)]).unwrap();
    let p = HcParams {
        start: Some(start.clone()),
        max_iter: Some(1),
        ..HcParams::default()
    };
    let one = bnlab::learn::hill_climb::learn_hc(&ctx, &p.check().unwrap()).unwrap();
    assert_eq!(one.iterations, 1);
    // Exactly one move from the start, and it is a best one (several may tie).
    let nb = neighbours(&start, &cons);
    assert!(nb.contains(&one.dag));
    let best = nb.iter().map(|d| scorer.total(d)).fold(f64::MIN, f64::max);
    assert!((one.score - best).abs() < 1e-9 * best.abs());
    assert!(one.score > scorer.total(&start));
    // A start with a forbidden arc is an error, not a panic.
    let bad = Constraints {
        forbidden: vec![(4, 0)],
        ..Constraints::default()
    };
    let ctx = LearnContext::new(&scorer, &bad).unwrap();
    assert!(Algo::Hc(p).learn(&ctx).is_err());
}

/// Whether `a -> b` is covered in `dag`: `b`'s parents are `a`'s plus `a`.
fn covered(dag: &Dag, a: usize, b: usize) -> bool {
    let mut pb: Vec<usize> = dag.parents(b).iter().copied().filter(|&p| p != a).collect();
    let mut pa = dag.parents(a).to_vec();
    pb.sort_unstable();
    pa.sort_unstable();
    dag.has_edge(a, b) && pa == pb
}

/// The best score gain over `dag` of a DAG reached by reversing one covered arc and then
/// making one add / delete / reverse (all within `cons`), enumerated with `Dag`'s own checks
/// and scored whole, independently of hill climbing's tables; and how many such DAGs were
/// scored.
fn best_escape_gain(scorer: &Scorer, dag: &Dag, cons: &Constraints) -> (f64, usize) {
    let s = scorer.total(dag);
    let (mut best, mut pairs) = (f64::NEG_INFINITY, 0);
    for (a, b) in dag.edges() {
        if !covered(dag, a, b) {
            continue;
        }
        let mut d = dag.clone();
        d.remove_edge(a, b);
        d.try_add_edge(b, a)
            .expect("a covered arc's reversal is acyclic");
        if !cons.satisfied_by(&d) {
            continue;
        }
        for nb in neighbours(&d, cons) {
            best = best.max(scorer.total(&nb) - s);
            pairs += 1;
        }
    }
    (best, pairs)
}

fn assert_no_escape(scorer: &Scorer, r: &LearnResult, cons: &Constraints) -> usize {
    let (gain, pairs) = best_escape_gain(scorer, &r.dag, cons);
    let s = scorer.total(&r.dag);
    assert!(
        gain <= 10.0 * improvement_epsilon(s),
        "a covered reversal and a move gain {gain} over {:?}",
        r.dag.edges()
    );
    pairs
}

/// hc's escape: it continues plain hill climbing's path (the plain run is a prefix, so it
/// ends at least as high), it ends where no single move and no covered reversal followed
/// by a move improves (checked by brute force, with and without constraints, under BIC
/// and the non-score-equivalent K2), and on ALARM samples plain hill climbing's ends admit
/// such an improving pair that the escape takes.
#[test]
fn hc_escape_ends_where_no_covered_reversal_and_move_improves() {
    let alarm = bnlab::network::bif::read_bif(crate::common::network_path("alarm")).unwrap();
    let plain = Algo::Hc(HcParams {
        escape: false,
        ..HcParams::default()
    });
    let escape = Algo::Hc(HcParams::default());
    let none = Constraints::default();
    let mut escaped = 0;
    for seed in 0..3u64 {
        let data = sample(&alarm, 2000, 40 + seed).unwrap();
        let scorer = Scorer::new(&data, ScoreKind::Bic);
        let p = run(&data, &plain, &none, seed);
        let e = run(&data, &escape, &none, seed);
        assert_local_optimum(&scorer, &p, &none);
        assert_local_optimum(&scorer, &e, &none);
        assert!(assert_no_escape(&scorer, &e, &none) > 0);
        assert!(e.iterations >= p.iterations);
        assert!(e.score >= p.score - improvement_epsilon(p.score));
        // Stopped after the plain run's moves, the escape run is the plain run.
        let upto = Algo::Hc(HcParams {
            max_iter: Some(p.iterations),
            ..HcParams::default()
        });
        assert_eq!(run(&data, &upto, &none, seed).dag, p.dag);
        if e.score > p.score + 1.0 {
            escaped += 1;
            // So the plain end had an improving pair: the brute force must see one.
            let (gain, _) = best_escape_gain(&scorer, &p.dag, &none);
            assert!(
                gain > 1.0,
                "seed {seed}: plain hc's end has no improving pair"
            );
        }
    }
    assert!(escaped >= 2, "the escape improved {escaped} of 3 samples");
    // Constraints and a score that is not score-equivalent (a covered reversal then has a
    // cost, which the pair's delta includes).
    let data = sample(&asia(), 3000, 11).unwrap();
    let cons = Constraints {
        forbidden: vec![(5, 6), (2, 3)],
        required: vec![(0, 1)],
        max_parents: Some(2),
    };
    for kind in [ScoreKind::Bic, ScoreKind::K2] {
        let scorer = Scorer::new(&data, kind);
        let mut ctx = LearnContext::new(&scorer, &cons).unwrap();
        ctx.seed = 2;
        let r = escape.learn(&ctx).unwrap();
        assert!(cons.satisfied_by(&r.dag));
        assert_local_optimum(&scorer, &r, &cons);
        assert_no_escape(&scorer, &r, &cons);
    }
}

/// On small random networks (`inference::random_net`: 2-3 states, up to 3 parents), the
/// escape ends where brute force finds neither an improving single move nor an improving
/// covered reversal followed by a move; it never ends below plain hill climbing, and on
/// some samples it ends above it, and there brute force confirms that plain hill
/// climbing's end had an improving pair (so the plain climb really stopped short).
#[test]
fn hc_escape_beats_plain_hc_on_random_networks_checked_by_brute_force() {
    let plain = Algo::Hc(HcParams {
        escape: false,
        ..HcParams::default()
    });
    let escape = Algo::Hc(HcParams::default());
    let none = Constraints::default();
    let (mut escaped, mut cases) = (0, 0);
    for seed in 0..8u64 {
        let net = crate::inference::random_net(16, 100 + seed);
        let data = sample(&net, 1500, seed).unwrap();
        let scorer = Scorer::new(&data, ScoreKind::Bic);
        let p = run(&data, &plain, &none, seed);
        let e = run(&data, &escape, &none, seed);
        assert_local_optimum(&scorer, &p, &none);
        assert_local_optimum(&scorer, &e, &none);
        assert_no_escape(&scorer, &e, &none);
        assert!(
            e.score >= p.score - improvement_epsilon(p.score),
            "seed {seed}"
        );
        cases += 1;
        if e.score > p.score + improvement_epsilon(p.score) {
            escaped += 1;
            let (gain, _) = best_escape_gain(&scorer, &p.dag, &none);
            assert!(
                gain > improvement_epsilon(p.score),
                "seed {seed}: no improving pair at plain hc's end"
            );
        }
    }
    assert!(
        escaped >= 1,
        "the escape improved {escaped} of {cases} random samples"
    );
}

/// Prüfer decoding: the tree on `n` nodes of a code of length `n - 2`.
fn pruefer_tree(code: &[usize], n: usize) -> Vec<(usize, usize)> {
    let mut degree = vec![1; n];
    for &c in code {
        degree[c] += 1;
    }
    let mut edges = Vec::new();
    for &c in code {
        let leaf = (0..n).find(|&v| degree[v] == 1).unwrap();
        edges.push((leaf.min(c), leaf.max(c)));
        degree[leaf] -= 1;
        degree[c] -= 1;
    }
    let rest: Vec<usize> = (0..n).filter(|&v| degree[v] == 1).collect();
    edges.push((rest[0], rest[1]));
    edges.sort_unstable();
    edges
}

/// Mutual information by direct counting (independent of the crate's counting engine).
fn brute_mi(data: &Dataset, a: usize, b: usize) -> f64 {
    let (ra, rb) = (data.cardinality(a), data.cardinality(b));
    let mut joint = vec![0.0; ra * rb];
    for row in 0..data.rows() {
        joint[data.codes(a).get(row) * rb + data.codes(b).get(row)] += 1.0;
    }
    let n = data.rows() as f64;
    let pa: Vec<f64> = (0..ra)
        .map(|i| (0..rb).map(|j| joint[i * rb + j]).sum::<f64>() / n)
        .collect();
    let pb: Vec<f64> = (0..rb)
        .map(|j| (0..ra).map(|i| joint[i * rb + j]).sum::<f64>() / n)
        .collect();
    let mut mi = 0.0;
    for i in 0..ra {
        for j in 0..rb {
            let p = joint[i * rb + j] / n;
            if p > 0.0 {
                mi += p * (p / (pa[i] * pb[j])).ln();
            }
        }
    }
    mi
}

fn skeleton(dag: &Dag) -> Vec<(usize, usize)> {
    let mut e: Vec<(usize, usize)> = dag
        .edges()
        .iter()
        .map(|&(a, b)| (a.min(b), a.max(b)))
        .collect();
    e.sort_unstable();
    e
}

fn brute_best_tree(
    n: usize,
    w: impl Fn(usize, usize) -> f64,
    allowed: impl Fn(&(usize, usize)) -> bool,
) -> Vec<(usize, usize)> {
    let mut best: Option<(f64, Vec<(usize, usize)>)> = None;
    let codes = n.pow(n as u32 - 2);
    for mut k in 0..codes {
        let code: Vec<usize> = (0..n - 2)
            .map(|_| {
                let c = k % n;
                k /= n;
                c
            })
            .collect();
        let t = pruefer_tree(&code, n);
        if !t.iter().all(&allowed) {
            continue;
        }
        let s: f64 = t.iter().map(|&(a, b)| w(a, b)).sum();
        if best.as_ref().is_none_or(|(b, _)| s > *b) {
            best = Some((s, t));
        }
    }
    best.unwrap().1
}

#[test]
fn mwst_equals_brute_force_maximum_spanning_tree() {
    // Prüfer decoding sanity check: 4^2 = 16 codes give the 16 distinct trees on 4 nodes.
    let mut trees: Vec<Vec<(usize, usize)>> =
        (0..16).map(|k| pruefer_tree(&[k % 4, k / 4], 4)).collect();
    trees.sort();
    trees.dedup();
    assert_eq!(trees.len(), 16);

    for (net, rows, seed) in [(five(), 3000, 1), (five(), 500, 2)] {
        let data = sample(&net, rows, seed).unwrap();
        let n = data.n();
        let none = Constraints::default();
        let r = run(&data, &Algo::Mwst(MwstParams::default()), &none, 0);
        let expect = brute_best_tree(n, |a, b| brute_mi(&data, a, b), |_| true);
        assert_eq!(skeleton(&r.dag), expect);
        assert_eq!(r.dag.edge_count(), n - 1);
        // Oriented away from the root: the root has no parent, every other node one.
        for root in 0..n {
            let p = MwstParams {
                root: Some(root),
                ..MwstParams::default()
            };
            let r = run(&data, &Algo::Mwst(p), &none, 0);
            assert_eq!(skeleton(&r.dag), expect);
            let order = r.order.clone().unwrap();
            assert_eq!(order[0], root);
            for v in 0..n {
                assert_eq!(r.dag.parents(v).len(), usize::from(v != root));
            }
            // Breadth-first order: every node's parent comes before it.
            let pos = |v: usize| order.iter().position(|&x| x == v).unwrap();
            for (a, b) in r.dag.edges() {
                assert!(pos(a) < pos(b));
            }
        }
        // A pair forbidden both ways is never a tree edge.
        let (fa, fb) = expect[0];
        let cons = Constraints {
            forbidden: vec![(fa, fb), (fb, fa)],
            ..Constraints::default()
        };
        let r = run(&data, &Algo::Mwst(MwstParams::default()), &cons, 0);
        let expect2 = brute_best_tree(n, |a, b| brute_mi(&data, a, b), |&e| e != (fa, fb));
        assert_eq!(skeleton(&r.dag), expect2);
        // Score-gain weights (BIC gains), also against brute force.
        let scorer = Scorer::new(&data, ScoreKind::Bic);
        let gain = |a: usize, b: usize| {
            0.5 * (scorer.local(b, &[a]) - scorer.local(b, &[]) + scorer.local(a, &[b])
                - scorer.local(a, &[]))
        };
        let p = MwstParams {
            root: None,
            weights: MwstWeights::ScoreGain,
        };
        let r = run(&data, &Algo::Mwst(p), &none, 0);
        assert_eq!(skeleton(&r.dag), brute_best_tree(n, gain, |_| true));
    }
}

#[test]
fn k2_respects_the_order() {
    let data = sample(&asia(), 3000, 4).unwrap();
    let none = Constraints::default();
    for order in [
        vec![7, 6, 5, 4, 3, 2, 1, 0],
        vec![0, 2, 1, 3, 4, 5, 6, 7],
        vec![5, 3, 0, 7, 1, 6, 2, 4],
    ] {
        let p = K2Params {
            order: Some(order.clone()),
            root: None,
        };
        let r = run(&data, &Algo::K2(p), &none, 0);
        assert_eq!(r.order.as_ref(), Some(&order));
        let pos = |v: usize| order.iter().position(|&x| x == v).unwrap();
        assert!(r.dag.edge_count() > 0);
        for (a, b) in r.dag.edges() {
            assert!(pos(a) < pos(b), "arc {a} -> {b} goes backward in {order:?}");
        }
    }
    // With the true topological order, K2 (BIC) finds the skeleton's arcs it can support.
    let p = K2Params {
        order: Some(vec![0, 2, 1, 3, 4, 5, 6, 7]),
        root: None,
    };
    let r = run(&data, &Algo::K2(p), &none, 0);
    for arc in [(2, 3), (2, 4), (5, 6), (4, 7)] {
        assert!(
            r.dag.has_edge(arc.0, arc.1),
            "missing {arc:?}: {:?}",
            r.dag.edges()
        );
    }
    // Default order = MWST order from the root, whose default is the first node of the
    // seeded internal order (not the first column); arcs go forward in it.
    let r = run(&data, &Algo::K2(K2Params::default()), &none, 0);
    let order = r.order.clone().unwrap();
    assert_eq!(
        order[0],
        bnlab::learn::order::internal_order(0, data.names())[0]
    );
    let pos = |v: usize| order.iter().position(|&x| x == v).unwrap();
    for (a, b) in r.dag.edges() {
        assert!(pos(a) < pos(b));
    }
    // A bad order is a clear error.
    let scorer = Scorer::new(&data, ScoreKind::Bic);
    let ctx = LearnContext::new(&scorer, &none).unwrap();
    let bad = Algo::K2(K2Params {
        order: Some(vec![0, 1, 2]),
        root: None,
    });
    let err = bad.learn(&ctx).unwrap_err();
    // The order contradicts the data's nodes.
    assert_eq!(err.kind(), bnlab::ErrorKind::Inconsistent, "{err}");
    let e = err.to_string();
    assert!(
        data.names()[3..]
            .iter()
            .any(|m| e.contains(&format!("does not list node {m} "))),
        "{e}"
    );
    let req = Constraints {
        required: vec![(7, 0)],
        ..Constraints::default()
    };
    let ctx = LearnContext::new(&scorer, &req).unwrap();
    let e = Algo::K2(K2Params {
        order: Some((0..8).collect()),
        root: None,
    })
    .learn(&ctx)
    .unwrap_err();
    assert_eq!(e.kind(), bnlab::ErrorKind::Inconsistent, "{e}");
    assert!(e.to_string().contains("required arc dysp -> asia"), "{e}");
}

#[test]
fn every_learner_honours_constraints_and_seeds() {
    let data = sample(&asia(), 2000, 8).unwrap();
    // Forbid arcs every learner would otherwise take, require one it would not.
    let cons = Constraints {
        forbidden: vec![(2, 4), (4, 2), (5, 6)],
        required: vec![(0, 7), (6, 3)],
        max_parents: Some(2),
    };
    let free = Constraints::default();
    for algo in all_algos() {
        let unconstrained = run(&data, &algo, &free, 1);
        assert!(
            unconstrained.dag.adjacent(2, 4),
            "{}: smoke-bronc not learned without constraints",
            algo.name()
        );
        let r = run(&data, &algo, &cons, 1);
        assert_eq!(r.dag.topological_order().len(), 8);
        assert!(
            cons.satisfied_by(&r.dag),
            "{} violates constraints: {:?}",
            algo.name(),
            r.dag.edges()
        );
        let s = Scorer::new(&data, ScoreKind::Bic).total(&r.dag);
        assert!((s - r.score).abs() < 1e-6 * s.abs());
        assert_eq!(run(&data, &algo, &cons, 1).dag, r.dag, "{}", algo.name());
        let tight = Constraints {
            max_parents: Some(1),
            ..Constraints::default()
        };
        let r = run(&data, &algo, &tight, 1);
        assert!(
            (0..8).all(|v| r.dag.parents(v).len() <= 1),
            "{}",
            algo.name()
        );
    }
    // Impossible constraints are errors: refused once, by the check that makes the learners'
    // context (issue 31 §2), so no learner can run them (`learn::constraints` has the
    // compile-fail doctests); a cycle of required arcs is the whole cycle.
    let scorer = Scorer::new(&data, ScoreKind::Bic);
    let bad = Constraints {
        required: vec![(0, 1), (1, 0)],
        ..Constraints::default()
    };
    let names = data.names();
    let cycle = |e: bnlab::Error| match e {
        bnlab::Error::Cycle { from, to, path } => {
            assert_eq!(
                (from.as_str(), to.as_str()),
                (names[1].as_str(), names[0].as_str())
            );
            assert_eq!(path, [names[1].clone(), names[0].clone(), names[1].clone()]);
        }
        other => panic!("{other:?}"),
    };
    cycle(LearnContext::new(&scorer, &bad).err().expect("refused"));
    cycle(bad.check(data.n(), names).unwrap_err());
    // The ensemble engine refuses them with the same error, before any run.
    for algo in all_algos() {
        let spec = bnlab::ensemble::EnsembleSpec {
            runs: bnlab::ensemble::RunSettings::single(algo, ScoreKind::Bic),
            constraints: bad.clone(),
            seed: 1,
        };
        let options = bnlab::ensemble::RunOptions::default();
        let r = bnlab::ensemble::run_ensemble(&data, &spec, &options, None, None);
        cycle(r.unwrap_err());
    }
}

#[test]
fn different_seeds_give_different_restarts() {
    use bnlab::learn::hill_climb::perturb;
    use bnlab::network::sample::rng_from_seed;
    let dag = asia().dag;
    let cons = Constraints::default();
    let a = perturb(&dag, &cons, 5, &mut rng_from_seed(1));
    assert_eq!(a, perturb(&dag, &cons, 5, &mut rng_from_seed(1)));
    let distinct: std::collections::HashSet<Vec<(usize, usize)>> = (0..6)
        .map(|s| perturb(&dag, &cons, 5, &mut rng_from_seed(s)).edges())
        .collect();
    assert!(distinct.len() > 1);
    // Whole tabu runs with restarts: the seed changes the search path (iterations).
    let data = sample(&asia(), 1000, 2).unwrap();
    let tabu = Algo::Tabu(TabuParams {
        restarts: 3,
        ..TabuParams::default()
    });
    let runs: Vec<(Vec<(usize, usize)>, usize)> = (0..5)
        .map(|s| {
            let r = run(&data, &tabu, &cons, s);
            (r.dag.edges(), r.iterations)
        })
        .collect();
    assert!(runs.iter().any(|r| r != &runs[0]), "{runs:?}");
    assert_eq!(run(&data, &tabu, &cons, 4).iterations, runs[4].1);
}

/// Missing + extra + reversed over unordered pairs (ARCHITECTURE.md, "File formats").
fn shd(truth: &Dag, learned: &Dag) -> usize {
    let n = truth.n();
    let mut s = 0;
    for a in 0..n {
        for b in a + 1..n {
            let t = (truth.has_edge(a, b), truth.has_edge(b, a));
            let l = (learned.has_edge(a, b), learned.has_edge(b, a));
            if t != l {
                s += 1;
            }
        }
    }
    s
}

/// GS+MWST (the thesis's method) recovers ASIA on several samples of 20 000 rows: over six
/// seeds (each a root and a tie order), the best-scoring result has a BIC at least the true
/// DAG's (less 5 nats) and the true CPDAG up to one edge, and at least half of the seeds
/// reach it; a greedy run from some roots keeps a collider at `either` broken. Plain hill
/// climbing from the empty graph is known to stall on ASIA (the deterministic `either` node
/// makes `dysp` prefer `tub` and `lung` as parents), so for it only the BIC gap is bounded.
#[test]
fn hc_and_gs_mwst_recover_ground_truth() {
    let none = Constraints::default();
    let net = asia();
    for seed in [42, 1, 2] {
        let data = sample(&net, 20_000, seed).unwrap();
        let scorer = Scorer::new(&data, ScoreKind::Bic);
        let truth = scorer.total(&net.dag);
        let mut ctx = LearnContext::new(&scorer, &none).unwrap();
        let runs: Vec<_> = (0..6u64)
            .map(|s| {
                ctx.seed = s;
                Algo::GsMwst(GsMwstParams::default()).learn(&ctx).unwrap()
            })
            .collect();
        let cp = |d: &Dag| {
            bnlab::network::compare::compare(d, &net.dag)
                .unwrap()
                .cpdag_shd
        };
        let best = runs
            .iter()
            .max_by(|a, b| a.score.total_cmp(&b.score))
            .unwrap();
        assert!(cp(&best.dag) <= 1, "seed {seed}: {:?}", best.dag.edges());
        assert!(
            best.score >= truth - 5.0,
            "seed {seed}: BIC {} < true {truth}",
            best.score
        );
        let good = runs.iter().filter(|r| cp(&r.dag) <= 1).count();
        assert!(good >= 3, "seed {seed}: {good} of 6");
        let hc = (0..4u64)
            .map(|s| {
                ctx.seed = s;
                Algo::Hc(HcParams::default()).learn(&ctx).unwrap()
            })
            .max_by(|a, b| a.score.total_cmp(&b.score))
            .unwrap();
        assert!(
            hc.score >= truth - 30.0,
            "seed {seed}: hc BIC {} vs true {truth}",
            hc.score
        );
        assert!(best.score >= hc.score - 1e-6);
    }
    let net = five();
    let data = sample(&net, 20_000, 9).unwrap();
    let scorer = Scorer::new(&data, ScoreKind::Bic);
    let truth = scorer.total(&net.dag);
    // Over six seeds (tie orders) the best result of each search is right: a single greedy
    // run can end in a local optimum when its first arcs go the wrong way round.
    for algo in all_algos().into_iter().skip(2) {
        let mut ctx = LearnContext::new(&scorer, &none).unwrap();
        let r = (0..6u64)
            .map(|s| {
                ctx.seed = s;
                algo.learn(&ctx).unwrap()
            })
            .max_by(|a, b| a.score.total_cmp(&b.score))
            .unwrap();
        // The equivalence class (the chain 3 <- 0 -> 1 -> 2 is reversible): CPDAG SHD.
        let d = bnlab::network::compare::compare(&r.dag, &net.dag)
            .unwrap()
            .cpdag_shd;
        assert!(
            d <= 1,
            "{}: SHD {d}, learned {:?}",
            algo.name(),
            r.dag.edges()
        );
        assert!(
            r.score >= truth - 5.0,
            "{}: BIC {} < {truth}",
            algo.name(),
            r.score
        );
    }
}

fn write_csv(data: &Dataset) -> tempfile::NamedTempFile {
    let f = tempfile::Builder::new().suffix(".csv").tempfile().unwrap();
    bnlab::data::csv::write_discrete_file(data, f.path()).unwrap();
    f
}

#[test]
fn cli_learn_json_and_errors() {
    let data = sample(&asia(), 2000, 3).unwrap();
    let csv = write_csv(&data);
    let out = bnlab()
        .args(["learn", "--data"])
        .arg(csv.path())
        .args([
            "--algo",
            "hc",
            "--json",
            "--forbid",
            "smoke-bronc",
            "--max-parents",
            "2",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["algo"], "hc");
    assert_eq!(v["nodes"].as_array().unwrap().len(), 8);
    // Same result as the library on the same file.
    let data = bnlab::data::csv::read_discrete(csv.path(), None).unwrap();
    let cons = Constraints {
        forbidden: vec![(2, 4)],
        max_parents: Some(2),
        ..Constraints::default()
    };
    let r = run(&data, &Algo::Hc(HcParams::default()), &cons, 0);
    let names = data.names();
    let expect: Vec<serde_json::Value> = r
        .dag
        .edges()
        .iter()
        .map(|&(a, b)| serde_json::json!([names[a], names[b]]))
        .collect();
    assert_eq!(v["edges"].as_array().unwrap(), &expect);
    assert!((v["score"].as_f64().unwrap() - r.score).abs() < 1e-6 * r.score.abs());
    assert!(v["seconds"].as_f64().unwrap() >= 0.0);

    // K2 with an order by name; text output names the arcs.
    let out = bnlab()
        .args(["learn", "--data"])
        .arg(csv.path())
        .args([
            "--algo",
            "k2",
            "--order",
            "asia,smoke,tub,lung,bronc,either,xray,dysp",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("smoke -> lung"), "{text}");

    // User errors exit 1 with a message naming the problem.
    for (args, msg) in [
        (vec!["--algo", "nope"], "nope"),
        (
            vec!["--algo", "hc", "--forbid", "smoke-nobody"],
            "smoke-nobody",
        ),
        (vec!["--algo", "mwst", "--root", "nobody"], "nobody"),
        (
            vec!["--algo", "k2", "--order", "asia,smoke"],
            "does not list",
        ),
    ] {
        let out = bnlab()
            .args(["learn", "--data"])
            .arg(csv.path())
            .args(&args)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(1), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(msg), "{args:?}: {err}");
    }
}

#[test]
fn cli_learn_truth_and_outputs() {
    let net = bnlab::network::bif::read_bif(crate::common::network_path("asia")).unwrap();
    let data = sample(&net, 5000, 6).unwrap();
    let csv = write_csv(&data);
    let dir = tempfile::tempdir().unwrap();
    let bif_out = dir.path().join("learned.bif");
    let dot_out = dir.path().join("learned.dot");
    let mut edges_seen = Vec::new();
    for out in [&bif_out, &dot_out] {
        let o = bnlab()
            // Seed 1: a single greedy run from the root seed 0 draws ends in a local optimum
            // (a broken collider at `either`) on this sample.
            .args([
                "learn", "--json", "--algo", "gs-mwst", "--seed", "1", "--data",
            ])
            .arg(csv.path())
            .arg("--truth")
            .arg(crate::common::network_path("asia"))
            .arg("-o")
            .arg(out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        // Truth figures equal a by-hand count over unordered pairs.
        let names = net.names();
        let idx = |s: &serde_json::Value| names.iter().position(|n| n == s).unwrap();
        let arcs: Vec<(usize, usize)> = v["edges"]
            .as_array()
            .unwrap()
            .iter()
            .map(|e| (idx(&e[0]), idx(&e[1])))
            .collect();
        let learned = Dag::from_edges(net.n(), &arcs).unwrap();
        let d = shd(&net.dag, &learned);
        assert_eq!(v["truth"]["shd"].as_u64().unwrap() as usize, d);
        assert!(d <= 3, "SHD {d}");
        edges_seen.push(learned);
    }
    assert_eq!(edges_seen[0], edges_seen[1]);
    // The BIF output reads back with the learned structure and MLE rows.
    let back = bnlab::network::bif::read_bif(&bif_out).unwrap();
    let pos: Vec<usize> = net
        .names()
        .iter()
        .map(|n| back.index_of(n).unwrap())
        .collect();
    for (a, b) in edges_seen[0].edges() {
        assert!(back.dag.has_edge(pos[a], pos[b]));
    }
    assert_eq!(back.dag.edge_count(), edges_seen[0].edge_count());
    let (_, dot_dag) = bnlab::network::dot::read_structure(&dot_out).unwrap();
    assert_eq!(dot_dag.edge_count(), edges_seen[0].edge_count());
    // A root node's CPT is its empirical frequency.
    let smoke = back.index_of("smoke").unwrap();
    if back.dag.parents(smoke).is_empty() {
        let d = bnlab::data::csv::read_discrete(csv.path(), None).unwrap();
        let v = d.index_of("smoke").unwrap();
        let yes = d.states(v).iter().position(|s| s == "yes").unwrap();
        let freq = (0..d.rows()).filter(|&r| d.codes(v).get(r) == yes).count() as f64 / 5000.0;
        let s = back.variables[smoke].state_index("yes").unwrap();
        assert!((back.cpts[smoke].values[s] - freq).abs() < 1e-9);
    }
    // A bad output extension is a user error.
    let o = bnlab()
        .args(["learn", "--algo", "mwst", "--data"])
        .arg(csv.path())
        .arg("-o")
        .arg(dir.path().join("x.txt"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
}

#[test]
fn tabu_with_restarts_reaches_the_true_dags_bic_on_child() {
    // Tabu (default tenure 10, 10 stale moves) ends about 110 below the true DAG on CHILD at
    // 20 000 rows; iterated restarts by arc reversals reach it (benches/README.md has the
    // table). 5 000 rows keep the test quick.
    let net = bnlab::network::bif::read_bif(crate::common::network_path("child")).unwrap();
    let data = sample(&net, 5000, 1).unwrap();
    let scorer = Scorer::new(&data, ScoreKind::Bic);
    let cons = Constraints::default();
    let truth = scorer.total(&net.dag);
    let ctx = LearnContext::new(&scorer, &cons).unwrap();
    let p = TabuParams {
        restarts: 20,
        ..Default::default()
    };
    let r = Algo::Tabu(p).learn(&ctx).unwrap();
    assert!(
        r.score >= truth - improvement_epsilon(truth),
        "tabu {} < true DAG {}",
        r.score,
        truth
    );
    assert_local_optimum(&scorer, &r, &cons);
}

#[test]
fn gs_mwst_initial_structure_drops_insignificant_bridges_and_roots_other_trees_at_a_leaf() {
    // CAR has three independent parts; the MWST must bridge them with near-zero edges.
    let net =
        bnlab::network::bif::read_bif(crate::common::root().join("data/car/car.bif")).unwrap();
    let data = sample(&net, 15000, 3).unwrap();
    let scorer = Scorer::new(&data, ScoreKind::Bic);
    let cons = Constraints::default();
    let id = |s: &str| net.index_of(s).unwrap();
    let edges = bnlab::learn::mwst::mwst_edges(&scorer, &cons, MwstWeights::MutualInformation);
    assert_eq!(edges.len(), 11);
    let (dag, order) =
        bnlab::learn::gs_mwst::initial_structure(&scorer, &cons, &edges, id("Battery"));
    assert_eq!(order.len(), 12);
    // The true skeleton (9 edges): the two bridges are gone.
    let mut skel: Vec<(usize, usize)> = dag
        .edges()
        .iter()
        .map(|&(a, b)| (a.min(b), a.max(b)))
        .collect();
    skel.sort_unstable();
    let mut truth: Vec<(usize, usize)> = net
        .dag
        .edges()
        .iter()
        .map(|&(a, b)| (a.min(b), a.max(b)))
        .collect();
    truth.sort_unstable();
    assert_eq!(skel, truth);
    // Root's tree away from Battery; the fuel tree from its smallest-index leaf, FuelPump;
    // the gauge tree from Fuel.
    assert!(dag.has_edge(id("Battery"), id("BatteryAge")));
    assert!(dag.has_edge(id("FuelPump"), id("FuelSubsys")));
    assert!(dag.has_edge(id("FuelSubsys"), id("FuelLine")));
    assert!(dag.has_edge(id("Starts"), id("Spark")));
    assert!(dag.has_edge(id("Fuel"), id("Gauge")));
    // Greedy search from it recovers both fuel colliders in one reversal each.
    let ctx = LearnContext::new(&scorer, &cons).unwrap();
    let p = GsMwstParams {
        root: Some(id("Battery")),
        forest: true,
        ..Default::default()
    };
    // On the file's node order (`learn_as_given`), where the smallest-index leaf is FuelPump
    // as above; `learn` would move it onto a seeded order with another leaf.
    let r = Algo::GsMwst(p)
        .check()
        .unwrap()
        .learn_as_given(&ctx)
        .unwrap();
    for (a, b) in [
        ("FuelPump", "FuelSubsys"),
        ("FuelLine", "FuelSubsys"),
        ("FuelSubsys", "Starts"),
        ("Spark", "Starts"),
    ] {
        assert!(r.dag.has_edge(id(a), id(b)), "{a} -> {b}");
    }
}
