//! The scaling bench (`cargo bench --bench scaling`, issue 30 §2) at a tiny size: its
//! generator, its in-process measurement and its one-process-per-case runner, which here
//! re-runs this test binary on [`scaling_child_entry`].

use std::collections::HashMap;
use std::time::Duration;

// The bench's own module (it includes `random_net.rs`, which `report.rs` includes too).
#[allow(clippy::duplicate_mod)]
#[path = "../../benches/support/scaling.rs"]
mod bench;
use bench::{line, measure, network, run_child, Case, Failure, HEADER};

use bnlab::network::sample::sample;
use bnlab::score::{ScoreKind, Scorer};

/// The name of the child entry point in this binary, for `--exact`.
const CHILD: &str = "scaling::scaling_child_entry";

/// The child's side of [`run_child`]: does nothing unless `BNLAB_SCALING_CASE` is set.
#[test]
fn scaling_child_entry() {
    bench::child_main();
}

fn tiny(method: &str) -> Case {
    Case {
        nodes: 20,
        rows: 2_000,
        method: method.into(),
        seed: 1,
    }
}

fn child(case: &Case, limit: Duration) -> Result<bench::Row, Failure> {
    let exe = std::env::current_exe().unwrap();
    run_child(
        &exe,
        &[CHILD, "--exact", "--nocapture", "--test-threads=1"],
        case,
        limit,
    )
}

/// BIC of a DAG counted by hand: Σ over families of Σ N_ijk ln(N_ijk / N_ij) minus
/// ½ ln N (r − 1) q, with every count taken from the rows directly.
fn hand_bic(data: &bnlab::data::dataset::Dataset, dag: &bnlab::network::dag::Dag) -> f64 {
    let n = data.rows();
    let mut total = 0.0;
    for v in 0..data.n() {
        let ps = dag.parents(v);
        let mut nij: HashMap<Vec<usize>, f64> = HashMap::new();
        let mut nijk: HashMap<(Vec<usize>, usize), f64> = HashMap::new();
        for row in 0..n {
            let cfg: Vec<usize> = ps.iter().map(|&p| data.codes(p).get(row)).collect();
            *nij.entry(cfg.clone()).or_default() += 1.0;
            *nijk.entry((cfg, data.codes(v).get(row))).or_default() += 1.0;
        }
        let ll: f64 = nijk
            .iter()
            .map(|((cfg, _), &c)| c * (c / nij[cfg]).ln())
            .sum();
        let q: usize = ps.iter().map(|&p| data.cardinality(p)).product();
        let params = ((data.cardinality(v) - 1) * q) as f64;
        total += ll - 0.5 * (n as f64).ln() * params;
    }
    total
}

/// The generator's shape: about 1.5 arcs per node, in-degree at most 4, 2-4 states, and the
/// same network for the same seed.
#[test]
fn scaling_network_shape() {
    for n in [20, 100] {
        let net = network(n, 1);
        assert_eq!(net.dag.edge_count(), n * 3 / 2, "{n} nodes");
        for v in 0..n {
            assert!(net.dag.parents(v).len() <= 4);
            assert!((2..=4).contains(&net.variables[v].states.len()));
        }
        assert_eq!(net.dag, network(n, 1).dag);
    }
    assert_ne!(network(100, 1).dag, network(100, 2).dag);
}

/// The true DAG's BIC two ways (the scorer, a hand count), and every method of the bench
/// through a child process: the same row as measured in this process, a learned BIC no
/// worse than the true DAG's beyond a small tolerance, a close structure, and a table line
/// with as many cells as the header.
#[test]
fn scaling_tiny_cases_through_children() {
    let case = tiny("hc");
    let net = network(case.nodes, case.seed);
    let data = sample(&net, case.rows, case.seed).unwrap();
    let scorer = Scorer::new(&data, ScoreKind::Bic);
    let by_hand = hand_bic(&data, &net.dag);
    let cells = HEADER.lines().next().unwrap().matches('|').count();
    for m in ["hc", "tabu", "ges", "boss"] {
        let case = tiny(m);
        let r = child(&case, Duration::from_secs(120)).unwrap_or_else(|e| panic!("{m}: {e:?}"));
        assert!(
            (r.true_bic - by_hand).abs() < 1e-6 * by_hand.abs(),
            "{m}: true DAG BIC {} by the scorer, {by_hand} by hand",
            r.true_bic
        );
        assert_eq!(r.true_bic, scorer.total(&net.dag));
        let here = measure(&case).unwrap();
        assert_eq!(
            (r.arcs, r.bic, r.shd, r.cpdag_shd, r.local_scores),
            (
                here.arcs,
                here.bic,
                here.shd,
                here.cpdag_shd,
                here.local_scores
            ),
            "{m}: the child's result is the in-process one"
        );
        assert!(r.peak_kib >= r.before_kib && r.before_kib > 0, "{m}: {r:?}");
        assert!(r.cpu >= 0.0 && r.wall > 0.0, "{m}: {r:?}");
        assert!(
            r.bic >= r.true_bic - 0.01 * r.true_bic.abs(),
            "{m}: BIC {} far below the true DAG's {}",
            r.bic,
            r.true_bic
        );
        assert!(r.cpdag_shd <= r.true_arcs, "{m}: {r:?}");
        assert_eq!(line(&case, &Ok(r)).matches('|').count(), cells);
    }
}

/// Bad cases give errors, not panics; a child over its time limit is killed and reported.
#[test]
fn scaling_bad_cases_and_timeout() {
    assert!(Case::from_env("20,2000,hc").is_err());
    assert!(Case::from_env("x,2000,hc,1").is_err());
    assert_eq!(Case::from_env("20,2000,ges,3").unwrap(), {
        let mut c = tiny("ges");
        c.seed = 3;
        c
    });
    assert!(measure(&tiny("no-such-learner")).is_err());
    let mut one = tiny("hc");
    one.nodes = 1;
    assert!(measure(&one).is_err());
    match child(&tiny("no-such-learner"), Duration::from_secs(60)) {
        Err(Failure::Failed(e)) => assert!(e.contains("no-such-learner"), "{e}"),
        other => panic!("{other:?}"),
    }
    let big = Case {
        nodes: 200,
        rows: 50_000,
        method: "boss".into(),
        seed: 1,
    };
    let r = child(&big, Duration::from_millis(0));
    assert!(matches!(r, Err(Failure::Timeout(..))), "{r:?}");
    let cells = HEADER.lines().next().unwrap().matches('|').count();
    assert_eq!(line(&big, &r).matches('|').count(), cells);
}
