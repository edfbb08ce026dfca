//! BOSS against causal-learn's `boss` (issue 25) on the small data sets of
//! `tests/fixtures/causal_learn/` (its README gives the commands that made every file): on
//! each, bnlab's BOSS with BDeu (ESS 1) scores at least as high as causal-learn's result, and
//! where the two scores tie it is the same equivalence class. The peer's DAGs are re-scored
//! here, so the recorded `bnlab_bdeu1` values are checked too.

use std::collections::BTreeSet;

use bnlab::data::dataset::Dataset;
use bnlab::learn::{Algo, Constraints, LearnContext};
use bnlab::network::cpdag::cpdag;
use bnlab::network::dag::Dag;
use bnlab::score::{ScoreKind, Scorer};

use crate::common::root;

const FIXTURES: [&str; 5] = [
    "asia_2000_s1",
    "survey_2000_s1",
    "cancer_1000_s1",
    "sachs_2000_s1",
    "child_1000_s1",
];

/// The DAG of named arcs over `data`'s nodes.
fn dag_of(data: &Dataset, arcs: &serde_json::Value) -> Dag {
    let arcs: Vec<(usize, usize)> = arcs
        .as_array()
        .unwrap()
        .iter()
        .map(|a| {
            let name = |k: usize| data.require(a[k].as_str().unwrap()).unwrap();
            (name(0), name(1))
        })
        .collect();
    Dag::from_edges(data.n(), &arcs).unwrap()
}

/// A class as named directed arcs and named undirected pairs (sorted).
type Class = (BTreeSet<(String, String)>, BTreeSet<(String, String)>);

fn class_of(data: &Dataset, d: &Dag) -> Class {
    let c = cpdag(d);
    let n = |v: usize| data.names()[v].clone();
    let dir = c
        .directed_edges()
        .iter()
        .map(|&(a, b)| (n(a), n(b)))
        .collect();
    let und = c
        .undirected_edges()
        .iter()
        .map(|&(a, b)| {
            let (x, y) = (n(a), n(b));
            if x < y {
                (x, y)
            } else {
                (y, x)
            }
        })
        .collect();
    (dir, und)
}

#[test]
fn boss_scores_at_least_causal_learns_boss_on_its_fixtures() {
    let dir = root().join("tests/fixtures/causal_learn");
    let mut ties = 0;
    for name in FIXTURES {
        let data = bnlab::data::csv::read_discrete(dir.join(format!("{name}.csv")), None).unwrap();
        let text = std::fs::read_to_string(dir.join(format!("{name}.boss.jsonl"))).unwrap();
        let lines: Vec<serde_json::Value> = text
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect();
        assert_eq!(lines.len(), 2, "{name}: one line per objective");
        let sc = Scorer::new(&data, ScoreKind::BDeu { ess: 1.0 });
        let cons = Constraints::default();
        for seed in [0u64, 1, 2] {
            let mut ctx = LearnContext::new(&sc, &cons).unwrap();
            ctx.seed = seed;
            let ours = Algo::from_name("boss").unwrap().learn(&ctx).unwrap();
            for line in &lines {
                let peer = dag_of(&data, &line["dag"]);
                let peer_score = sc.total(&peer);
                let recorded = line["bnlab_bdeu1"].as_f64().unwrap();
                assert!(
                    (peer_score - recorded).abs() < 1e-6 * recorded.abs(),
                    "{name}: the peer's DAG scores {peer_score}, recorded {recorded}"
                );
                // The peer's CPDAG is the class of its extension.
                let (pdir, pund) = class_of(&data, &peer);
                let named = |k: &str, sorted: bool| -> BTreeSet<(String, String)> {
                    line[k]
                        .as_array()
                        .unwrap()
                        .iter()
                        .map(|a| {
                            let (x, y) = (a[0].as_str().unwrap(), a[1].as_str().unwrap());
                            if sorted && x > y {
                                (y.to_string(), x.to_string())
                            } else {
                                (x.to_string(), y.to_string())
                            }
                        })
                        .collect()
                };
                assert_eq!(pdir, named("directed", false), "{name}");
                assert_eq!(pund, named("undirected", true), "{name}");
                let eps = 1e-9 * (1.0 + peer_score.abs());
                assert!(
                    ours.score >= peer_score - eps,
                    "{name} seed {seed} ({}): bnlab's BOSS {} below causal-learn's {peer_score}",
                    line["prior"],
                    ours.score
                );
                if (ours.score - peer_score).abs() <= eps {
                    ties += 1;
                    assert_eq!(
                        class_of(&data, &ours.dag),
                        (pdir, pund),
                        "{name}: equal scores, other class"
                    );
                }
            }
        }
    }
    // The peer reaches bnlab's score on most of them (the comparison is not vacuous).
    assert!(ties >= 12, "{ties} ties");
}
