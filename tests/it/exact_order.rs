//! The `exact` and `order-search` learners against brute force: all DAGs on 4 and 5 nodes
//! (543 and 29 281 of them) for `exact`, all 120 orders of 5 nodes for `order-search`.

use std::sync::OnceLock;
use std::time::Instant;

use bnlab::data::Dataset;
use bnlab::learn::exact::{self, ExactParams};
use bnlab::learn::k2::k2_parents;
use bnlab::learn::order_search::{self, OrderSearchParams};
use bnlab::learn::{Algo, Constraints, LearnContext, LearnResult};
use bnlab::network::dag::Dag;
use bnlab::network::sample::{rng_from_seed, sample};
use bnlab::network::{BayesNet, Cpt, Variable};
use bnlab::score::{ScoreKind, Scorer};
use rand::Rng;

/// A network on `cards.len()` nodes with the given arcs and random, fairly peaked CPTs.
fn random_net(cards: &[usize], arcs: &[(usize, usize)], seed: u64) -> BayesNet {
    let n = cards.len();
    let mut rng = rng_from_seed(seed);
    let vars: Vec<Variable> = (0..n)
        .map(|v| {
            Variable::new(
                format!("X{v}"),
                (0..cards[v]).map(|s| format!("s{s}")).collect(),
            )
        })
        .collect();
    let cpts = (0..n)
        .map(|v| {
            let mut parents: Vec<usize> = arcs
                .iter()
                .filter(|&&(_, b)| b == v)
                .map(|&(a, _)| a)
                .collect();
            parents.sort_unstable();
            let q: usize = parents.iter().map(|&p| cards[p]).product();
            let mut values = Vec::with_capacity(q * cards[v]);
            for _ in 0..q {
                let row: Vec<f64> = (0..cards[v])
                    .map(|_| 0.02 + rng.random::<f64>().powi(3))
                    .collect();
                let sum: f64 = row.iter().sum();
                values.extend(row.iter().map(|x| x / sum));
            }
            Cpt { parents, values }
        })
        .collect();
    BayesNet::new("random", vars, cpts).unwrap()
}

/// Sampled small problems: (cardinalities, true arcs, rows, seed).
fn problems() -> Vec<Dataset> {
    type Spec = (Vec<usize>, Vec<(usize, usize)>, usize, u64);
    let specs: Vec<Spec> = vec![
        (
            vec![2, 3, 2, 2],
            vec![(0, 1), (1, 2), (0, 3), (2, 3)],
            300,
            1,
        ),
        (vec![3, 2, 2, 3], vec![(3, 0), (3, 1), (1, 2)], 150, 2),
        (
            vec![2, 2, 3, 2, 2],
            vec![(0, 2), (1, 2), (2, 3), (3, 4), (1, 4)],
            400,
            3,
        ),
        (
            vec![2, 3, 2, 2, 3],
            vec![(4, 3), (3, 2), (2, 1), (1, 0), (4, 0)],
            250,
            4,
        ),
    ];
    specs
        .into_iter()
        .map(|(cards, arcs, rows, seed)| {
            sample(&random_net(&cards, &arcs, seed), rows, seed + 100).unwrap()
        })
        .collect()
}

/// All DAGs on `n` nodes (n <= 5), as per-node parent masks, enumerated by brute force over
/// all parent-set assignments and an acyclicity check.
fn all_dags(n: usize) -> &'static [Vec<u32>] {
    static FOUR: OnceLock<Vec<Vec<u32>>> = OnceLock::new();
    static FIVE: OnceLock<Vec<Vec<u32>>> = OnceLock::new();
    let cell = match n {
        4 => &FOUR,
        5 => &FIVE,
        _ => panic!("only 4 or 5 nodes"),
    };
    cell.get_or_init(|| {
        let mut out = Vec::new();
        // Each node's parent set is a mask over the other n - 1 nodes.
        let per = 1u64 << (n - 1);
        let total = per.pow(n as u32);
        'next: for code in 0..total {
            let mut masks = vec![0u32; n];
            let mut c = code;
            for (v, m) in masks.iter_mut().enumerate() {
                let x = (c % per) as u32;
                c /= per;
                let low = (1u32 << v) - 1;
                *m = (x & low) | ((x & !low) << 1);
            }
            // Acyclic iff nodes can be removed one at a time, each with no remaining parent.
            let mut left: u32 = (1 << n) - 1;
            while left != 0 {
                let Some(v) = (0..n).find(|&v| left & (1 << v) != 0 && masks[v] & left == 0) else {
                    continue 'next;
                };
                left &= !(1 << v);
            }
            out.push(masks);
        }
        out
    })
}

fn dag_of(masks: &[u32]) -> Dag {
    let n = masks.len();
    let edges: Vec<(usize, usize)> = (0..n)
        .flat_map(|v| {
            (0..n)
                .filter(move |&u| masks[v] & (1 << u) != 0)
                .map(move |u| (u, v))
        })
        .collect();
    Dag::from_edges(n, &edges).unwrap()
}

/// Best total score over all DAGs within the bound and the constraints.
fn brute_best(scorer: &Scorer, cons: &Constraints, bound: Option<usize>) -> f64 {
    let n = scorer.n();
    all_dags(n)
        .iter()
        .filter(|m| bound.is_none_or(|k| m.iter().all(|x| x.count_ones() as usize <= k)))
        .map(|m| dag_of(m))
        .filter(|d| cons.satisfied_by(d))
        .map(|d| scorer.total(&d))
        .fold(f64::NEG_INFINITY, f64::max)
}

fn check_exact(scorer: &Scorer, cons: &Constraints, bound: Option<usize>, what: &str) {
    let ctx = LearnContext::new(scorer, cons).unwrap();
    let p = ExactParams {
        max_parents: bound,
        ..Default::default()
    };
    let res = Algo::Exact(p).learn(&ctx).unwrap();
    let brute = brute_best(scorer, cons, bound);
    assert!(
        (res.score - brute).abs() < 1e-9,
        "{what}: exact {} vs brute force {brute}",
        res.score
    );
    assert!((res.score - scorer.total(&res.dag)).abs() < 1e-9, "{what}");
    assert!(cons.satisfied_by(&res.dag), "{what}: constraints violated");
    if let Some(k) = bound {
        assert!((0..res.dag.n()).all(|v| res.dag.parents(v).len() <= k));
    }
    // The order is a topological order of the DAG.
    let order = res.order.as_ref().unwrap();
    assert_order_consistent(&res.dag, order);
}

fn assert_order_consistent(dag: &Dag, order: &[usize]) {
    let mut pos = vec![usize::MAX; dag.n()];
    for (i, &v) in order.iter().enumerate() {
        assert_eq!(pos[v], usize::MAX, "node {v} twice in {order:?}");
        pos[v] = i;
    }
    assert!(pos.iter().all(|&p| p != usize::MAX), "incomplete {order:?}");
    for (a, b) in dag.edges() {
        assert!(pos[a] < pos[b], "arc {a}->{b} against order {order:?}");
    }
}

#[test]
fn dag_enumeration_counts() {
    // OEIS A003024: 1, 3, 25, 543, 29281.
    assert_eq!(all_dags(4).len(), 543);
    assert_eq!(all_dags(5).len(), 29_281);
}

#[test]
fn exact_equals_brute_force_bic_and_bdeu() {
    for (i, data) in problems().iter().enumerate() {
        for kind in [ScoreKind::Bic, ScoreKind::BDeu { ess: 1.0 }] {
            let scorer = Scorer::new(data, kind);
            let none = Constraints::default();
            for bound in [None, Some(1), Some(2)] {
                check_exact(
                    &scorer,
                    &none,
                    bound,
                    &format!("problem {i} {kind} {bound:?}"),
                );
            }
        }
    }
}

#[test]
fn exact_equals_brute_force_with_constraints() {
    for (i, data) in problems().iter().enumerate() {
        let n = data.n();
        let scorer = Scorer::new(data, ScoreKind::Bic);
        // Forbid the arcs of an unconstrained optimum (both directions), require an arc
        // the optimum does not have, and cap parents through the context.
        let free = Algo::Exact(ExactParams::default())
            .learn(&LearnContext::new(&scorer, &Constraints::default()).unwrap())
            .unwrap();
        let mut forbidden: Vec<(usize, usize)> = free.dag.edges().into_iter().take(2).collect();
        forbidden.extend(forbidden.clone().into_iter().map(|(a, b)| (b, a)));
        let required = (0..n)
            .flat_map(|a| (0..n).map(move |b| (a, b)))
            .find(|&(a, b)| {
                a != b
                    && !free.dag.adjacent(a, b)
                    && !forbidden.contains(&(a, b))
                    && !forbidden.contains(&(b, a))
            })
            .unwrap();
        let cons = Constraints {
            forbidden: forbidden.clone(),
            required: vec![required],
            max_parents: None,
        };
        for bound in [None, Some(1), Some(2)] {
            check_exact(
                &scorer,
                &cons,
                bound,
                &format!("problem {i} constrained {bound:?}"),
            );
        }
        // The context's max-parents is honoured, and the smaller bound wins.
        let capped = Constraints {
            max_parents: Some(1),
            ..cons.clone()
        };
        let ctx = LearnContext::new(&scorer, &capped).unwrap();
        let res = exact::learn(
            &ctx,
            &ExactParams {
                max_parents: Some(3),
                ..Default::default()
            }
            .check()
            .unwrap(),
        )
        .unwrap();
        let brute = brute_best(&scorer, &capped, Some(1));
        assert!((res.score - brute).abs() < 1e-9, "problem {i} capped");
        // The constrained optimum is strictly worse here than the free one (the test's
        // constraints bite).
        assert!(brute_best(&scorer, &cons, None) < free.score - 1e-9);
    }
}

#[test]
fn exact_refuses_too_large_problems_before_allocating() {
    // 30 binary nodes: the tables would need 30 * 2^29 * 8 bytes = 120 GiB.
    let n = 30;
    let names: Vec<String> = (0..n).map(|v| format!("V{v}")).collect();
    let states = vec![vec!["a".to_string(), "b".to_string()]; n];
    let codes: Vec<Vec<usize>> = (0..n).map(|v| vec![v % 2, 1 - v % 2, 0, 1]).collect();
    let data = Dataset::new(names, states, codes).unwrap();
    let scorer = Scorer::new(&data, ScoreKind::Bic);
    let cons = Constraints::default();
    let ctx = LearnContext::new(&scorer, &cons).unwrap();
    let err = exact::learn(
        &ctx,
        &ExactParams {
            max_parents: Some(2),
            max_nodes: Some(40),
            ..Default::default()
        }
        .check()
        .unwrap(),
    )
    .unwrap_err();
    assert_eq!(err.kind(), bnlab::ErrorKind::TooLarge, "{err}");
    let err = err.to_string();
    assert!(err.contains("30 nodes"), "{err}");
    assert!(err.contains("max-parents 2"), "{err}");
    assert!(err.contains("memory budget"), "{err}");
    assert!(err.contains("GiB"), "{err}");
    let needed = exact::memory_needed(30, Some(2));
    assert!(needed >= 30 * (1u128 << 29) * 8);
    assert!(err.contains(&needed.to_string()), "{err}");
    // Default node limit.
    let err = exact::learn(&ctx, &ExactParams::default().check().unwrap()).unwrap_err();
    assert_eq!(err.kind(), bnlab::ErrorKind::TooLarge, "{err}");
    let err = err.to_string();
    assert!(
        err.contains("30 nodes") && err.contains("limit of 26"),
        "{err}"
    );
    // The budget is really applied: a 5-node problem fits in the default budget but not
    // in 1 KiB.
    let data = &problems()[2];
    let scorer = Scorer::new(data, ScoreKind::Bic);
    let ctx = LearnContext::new(&scorer, &cons).unwrap();
    assert!(exact::learn(&ctx, &ExactParams::default().check().unwrap()).is_ok());
    let err = exact::learn(
        &ctx,
        &ExactParams {
            memory_budget_bytes: Some(1024),
            ..Default::default()
        }
        .check()
        .unwrap(),
    )
    .unwrap_err();
    assert_eq!(err.kind(), bnlab::ErrorKind::TooLarge, "{err}");
    let err = err.to_string();
    assert!(
        err.contains("5 nodes") && err.contains("no max-parents bound"),
        "{err}"
    );
}

/// K2 score of an order: each node's K2 parents among its (sorted) predecessors.
fn k2_order(scorer: &Scorer, cons: &Constraints, order: &[usize]) -> (Dag, f64) {
    let mut dag = Dag::new(scorer.n());
    let mut total = 0.0;
    for (i, &v) in order.iter().enumerate() {
        let mut pred = order[..i].to_vec();
        pred.sort_unstable();
        let (ps, s) = k2_parents(scorer, cons, v, &pred);
        dag.try_set_parents(v, &ps).unwrap();
        total += s;
    }
    (dag, total)
}

fn permutations(n: usize) -> Vec<Vec<usize>> {
    fn rec(cur: &mut Vec<usize>, n: usize, out: &mut Vec<Vec<usize>>) {
        if cur.len() == n {
            out.push(cur.clone());
            return;
        }
        for v in 0..n {
            if !cur.contains(&v) {
                cur.push(v);
                rec(cur, n, out);
                cur.pop();
            }
        }
    }
    let mut out = Vec::new();
    rec(&mut Vec::new(), n, &mut out);
    out
}

fn order_search(scorer: &Scorer, cons: &Constraints, beam: usize, depth: usize) -> LearnResult {
    let ctx = LearnContext::new(scorer, cons).unwrap();
    Algo::OrderSearch(OrderSearchParams { beam, depth })
        .learn(&ctx)
        .unwrap()
}

/// The result's DAG is the K2 DAG of its order, and its score is that DAG's score.
fn check_order_result(scorer: &Scorer, cons: &Constraints, res: &LearnResult) -> f64 {
    let order = res.order.as_ref().unwrap();
    assert_order_consistent(&res.dag, order);
    let (dag, score) = k2_order(scorer, cons, order);
    assert_eq!(dag, res.dag);
    assert!((score - res.score).abs() < 1e-9);
    assert!(cons.satisfied_by(&res.dag));
    res.score
}

#[test]
fn order_search_wide_beam_equals_best_of_all_orders() {
    let orders = permutations(5);
    assert_eq!(orders.len(), 120);
    for (i, data) in problems().iter().enumerate().filter(|(_, d)| d.n() == 5) {
        for kind in [ScoreKind::Bic, ScoreKind::K2] {
            let scorer = Scorer::new(data, kind);
            for cons in [
                Constraints::default(),
                Constraints {
                    max_parents: Some(1),
                    ..Default::default()
                },
                Constraints {
                    required: vec![(4, 1)],
                    forbidden: vec![(2, 3), (3, 2)],
                    max_parents: None,
                },
            ] {
                let best = orders
                    .iter()
                    .filter(|o| {
                        cons.required.iter().all(|&(a, b)| {
                            o.iter().position(|&x| x == a) < o.iter().position(|&x| x == b)
                        })
                    })
                    .map(|o| k2_order(&scorer, &cons, o).1)
                    .fold(f64::NEG_INFINITY, f64::max);
                // C(5, 2) = 10 prefixes per level at most: beam 10 is exact, as is 120.
                for (beam, depth) in [(10, 0), (120, 0), (10, 2)] {
                    let res = order_search(&scorer, &cons, beam, depth);
                    let s = check_order_result(&scorer, &cons, &res);
                    assert!(
                        (s - best).abs() < 1e-9,
                        "problem {i} {kind} {cons:?} beam {beam}: {s} vs best order {best}"
                    );
                }
                // Narrow beams are valid and never beat the optimum.
                for (beam, depth) in [(1, 0), (2, 1), (3, 0)] {
                    let res = order_search(&scorer, &cons, beam, depth);
                    let s = check_order_result(&scorer, &cons, &res);
                    assert!(s <= best + 1e-9);
                }
            }
        }
    }
}

#[test]
fn order_search_beats_a_bad_fixed_order() {
    // Colliders at low indices (0 <- 5, 6; 1 <- 6, 7; 2 <- 3, 4), so the identity order
    // is a poor K2 order. Order search is never worse than K2 on the identity order (its
    // baseline); here every beam is strictly better, and beam 70 = C(8, 4) is exact over
    // all 8! orders, so it bounds the narrower beams.
    let net = random_net(
        &[2, 2, 3, 2, 2, 3, 2, 2],
        &[(5, 0), (6, 0), (6, 1), (7, 1), (3, 2), (4, 2), (0, 3)],
        11,
    );
    let data = sample(&net, 1000, 12).unwrap();
    let scorer = Scorer::new(&data, ScoreKind::Bic);
    let cons = Constraints::default();
    let identity = k2_order(&scorer, &cons, &(0..8).collect::<Vec<_>>()).1;
    let widest = order_search(&scorer, &cons, 70, 0);
    let best_order = check_order_result(&scorer, &cons, &widest);
    for (beam, depth) in [(1, 0), (1, 1), (2, 0), (3, 0), (5, 2)] {
        let res = order_search(&scorer, &cons, beam, depth);
        let s = check_order_result(&scorer, &cons, &res);
        assert!(
            s > identity + 1.0,
            "beam {beam} depth {depth}: {s} vs {identity}"
        );
        assert!(
            s <= best_order + 1e-9,
            "beam {beam} depth {depth}: {s} > {best_order}"
        );
    }
    // Exact search is at least as good as any order's K2 DAG; here strictly (K2's greedy
    // parent choice misses the collider at 0 even on the true order), and it recovers the
    // true network's score.
    let ex = Algo::Exact(ExactParams::default())
        .learn(&LearnContext::new(&scorer, &cons).unwrap())
        .unwrap();
    assert!(ex.score > best_order + 1.0, "{} vs {best_order}", ex.score);
    assert!(ex.score >= scorer.total(&net.dag) - 1e-9);
}

#[test]
fn order_search_and_exact_are_deterministic_across_thread_counts() {
    let net = random_net(
        &[2, 3, 2, 2, 3, 2, 2, 3, 2, 2],
        &[
            (0, 1),
            (1, 2),
            (2, 3),
            (0, 4),
            (4, 5),
            (5, 6),
            (3, 7),
            (7, 8),
            (6, 9),
            (8, 9),
        ],
        7,
    );
    let data = sample(&net, 500, 8).unwrap();
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let scorer = Scorer::new(&data, ScoreKind::Bic);
            let cons = Constraints::default();
            let ctx = LearnContext::new(&scorer, &cons).unwrap();
            let os = order_search::learn(
                &ctx,
                &OrderSearchParams { beam: 4, depth: 1 }.check().unwrap(),
            )
            .unwrap();
            let ex = exact::learn(
                &ctx,
                &ExactParams {
                    max_parents: Some(2),
                    ..Default::default()
                }
                .check()
                .unwrap(),
            )
            .unwrap();
            (os, ex)
        })
    };
    let a = run(1);
    let b = run(2);
    let c = run(2);
    assert_eq!(a, b);
    assert_eq!(b, c);
}

/// Timing on a random 20-node network (2-6 states, 10 000 rows), max-parents 3 (run with
/// `cargo test --release exact_twenty_nodes_timing -- --ignored --nocapture`; set
/// `EXACT_N` for another node count).
#[test]
#[ignore]
fn exact_twenty_nodes_timing() {
    let n: usize = std::env::var("EXACT_N")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(20);
    let mut rng = rng_from_seed(42);
    let cards: Vec<usize> = (0..n).map(|_| rng.random_range(2..=6)).collect();
    let mut arcs = Vec::new();
    for b in 1..n {
        for a in 0..b {
            if arcs.iter().filter(|&&(_, y)| y == b).count() < 3 && rng.random::<f64>() < 0.2 {
                arcs.push((a, b));
            }
        }
    }
    let net = random_net(&cards, &arcs, 43);
    let data = sample(&net, 10000, 44).unwrap();
    timed_exact("random network", &data, 3);
}

/// Timing on data sampled from CHILD (20 nodes), max-parents 3 (run with
/// `cargo test --release exact_child_timing -- --ignored --nocapture`; needs the BIF reader).
#[test]
#[ignore]
fn exact_child_timing() {
    let net = bnlab::network::bif::read_bif(crate::common::network_path("child")).unwrap();
    let data = sample(&net, 5000, 1).unwrap();
    timed_exact("CHILD", &data, 3);
}

fn timed_exact(what: &str, data: &Dataset, bound: usize) {
    let scorer = Scorer::new(data, ScoreKind::Bic);
    let cons = Constraints::default();
    let ctx = LearnContext::new(&scorer, &cons).unwrap();
    let t = Instant::now();
    let res = exact::learn(
        &ctx,
        &ExactParams {
            max_parents: Some(bound),
            ..Default::default()
        }
        .check()
        .unwrap(),
    )
    .unwrap();
    let secs = t.elapsed().as_secs_f64();
    let hwm = std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM"))
                .map(|l| l.to_string())
        })
        .unwrap_or_default();
    println!(
        "{what}: {} nodes, {} rows, max-parents {bound}: {secs:.2} s, score {:.3}, {} arcs, \
         estimate {} bytes, {hwm}",
        data.n(),
        data.rows(),
        res.score,
        res.dag.edge_count(),
        exact::memory_needed(data.n(), Some(bound))
    );
    // Order search under the same bound can only do as well.
    let bounded = Constraints {
        max_parents: Some(bound),
        ..Default::default()
    };
    let t = Instant::now();
    let os = order_search::learn(
        &LearnContext::new(&scorer, &bounded).unwrap(),
        &OrderSearchParams::default().check().unwrap(),
    )
    .unwrap();
    println!(
        "order-search (beam 5): {:.2} s, score {:.3}",
        t.elapsed().as_secs_f64(),
        os.score
    );
    assert!(res.score >= os.score - 1e-6);
}

#[test]
fn cancelled_runs_stop_cleanly() {
    let data = &problems()[2];
    let scorer = Scorer::new(data, ScoreKind::Bic);
    let cons = Constraints {
        required: vec![(4, 0)],
        ..Default::default()
    };
    let flag = std::sync::atomic::AtomicBool::new(true);
    let mut ctx = LearnContext::new(&scorer, &cons).unwrap();
    ctx.cancel = Some(&flag);
    // Exact has no partial result: it says so.
    let err = exact::learn(&ctx, &ExactParams::default().check().unwrap()).unwrap_err();
    assert_eq!(err.kind(), bnlab::ErrorKind::Cancelled, "{err}");
    // Order search returns a complete order (the baseline), honouring the required arc.
    let res = order_search::learn(&ctx, &OrderSearchParams::default().check().unwrap()).unwrap();
    assert_eq!(res.order.as_deref(), Some(&[1, 2, 3, 4, 0][..]));
    check_order_result(&scorer, &cons, &res);
    assert!(res.dag.has_edge(4, 0));
}

/// Order search timing on a random 40-node network (run with
/// `cargo test --release order_search_forty_nodes_timing -- --ignored --nocapture`).
#[test]
#[ignore]
fn order_search_forty_nodes_timing() {
    let n = 40;
    let mut rng = rng_from_seed(7);
    let cards: Vec<usize> = (0..n).map(|_| rng.random_range(2..=4)).collect();
    let mut arcs = Vec::new();
    for b in 1..n {
        for a in 0..b {
            if arcs.iter().filter(|&&(_, y)| y == b).count() < 3 && rng.random::<f64>() < 0.08 {
                arcs.push((a, b));
            }
        }
    }
    let net = random_net(&cards, &arcs, 8);
    let data = sample(&net, 5000, 9).unwrap();
    for (beam, depth) in [(1, 0), (5, 0), (5, 1), (20, 0)] {
        let scorer = Scorer::new(&data, ScoreKind::Bic);
        let cons = Constraints::default();
        let ctx = LearnContext::new(&scorer, &cons).unwrap();
        let t = Instant::now();
        let res =
            order_search::learn(&ctx, &OrderSearchParams { beam, depth }.check().unwrap()).unwrap();
        println!(
            "order-search beam {beam} depth {depth}: {:.2} s, score {:.3}, {} arcs (truth {}, \
             true DAG scores {:.3}), {} local scores",
            t.elapsed().as_secs_f64(),
            res.score,
            res.dag.edge_count(),
            arcs.len(),
            scorer.total(&net.dag),
            scorer.stats().misses
        );
    }
}
