//! Scores recomputed from their textbook definitions on sampled data.
//!
//! The reference implementation here counts with a `BTreeMap` over rows and evaluates the
//! formulas literally (a product of Gamma-function ratios in log space, the likelihood as a
//! sum over samples), independently of the counting engine and `score::local`.

use std::collections::BTreeMap;

use bnlab::data::Dataset;
use bnlab::network::{sample::sample, BayesNet, Cpt, Dag, Variable};
use bnlab::score::{ScoreKind, Scorer};
use statrs::function::gamma::ln_gamma;

fn states(k: usize) -> Vec<String> {
    (0..k).map(|i| format!("s{i}")).collect()
}

/// A 5-node network with 2-4 states: A -> C <- B, C -> D, B -> E, A -> E.
fn net() -> BayesNet {
    let vars = vec![
        Variable::new("A", states(2)),
        Variable::new("B", states(3)),
        Variable::new("C", states(2)),
        Variable::new("D", states(4)),
        Variable::new("E", states(2)),
    ];
    let cpts = vec![
        Cpt {
            parents: vec![],
            values: vec![0.4, 0.6],
        },
        Cpt {
            parents: vec![],
            values: vec![0.2, 0.5, 0.3],
        },
        Cpt {
            parents: vec![0, 1],
            values: vec![0.9, 0.1, 0.6, 0.4, 0.3, 0.7, 0.5, 0.5, 0.2, 0.8, 0.05, 0.95],
        },
        Cpt {
            parents: vec![2],
            values: vec![0.1, 0.2, 0.3, 0.4, 0.6, 0.2, 0.1, 0.1],
        },
        Cpt {
            parents: vec![1, 0],
            values: vec![0.7, 0.3, 0.4, 0.6, 0.5, 0.5, 0.1, 0.9, 0.8, 0.2, 0.35, 0.65],
        },
    ];
    BayesNet::new("five", vars, cpts).unwrap()
}

/// Naive family counts: parent-state tuple -> child-state counts.
fn naive_counts(d: &Dataset, v: usize, parents: &[usize]) -> BTreeMap<Vec<usize>, Vec<f64>> {
    let r = d.cardinality(v);
    let mut m: BTreeMap<Vec<usize>, Vec<f64>> = BTreeMap::new();
    for row in 0..d.rows() {
        let key: Vec<usize> = parents.iter().map(|&p| d.codes(p).get(row)).collect();
        m.entry(key).or_insert_with(|| vec![0.0; r])[d.codes(v).get(row)] += 1.0;
    }
    m
}

/// The log-likelihood as a sum over samples of ln P̂(x_v | parents) with MLE parameters.
fn naive_ll(d: &Dataset, v: usize, parents: &[usize]) -> f64 {
    let m = naive_counts(d, v, parents);
    (0..d.rows())
        .map(|row| {
            let key: Vec<usize> = parents.iter().map(|&p| d.codes(p).get(row)).collect();
            let c = &m[&key];
            (c[d.codes(v).get(row)] / c.iter().sum::<f64>()).ln()
        })
        .sum()
}

/// The Bayesian-Dirichlet marginal likelihood with hyperparameter `a_jk` for every cell.
fn naive_bd(d: &Dataset, v: usize, parents: &[usize], a_jk: f64) -> f64 {
    let r = d.cardinality(v) as f64;
    naive_counts(d, v, parents)
        .values()
        .map(|c| {
            let nij: f64 = c.iter().sum();
            let mut s = ln_gamma(a_jk * r) - ln_gamma(a_jk * r + nij);
            for &n in c {
                s += ln_gamma(a_jk + n) - ln_gamma(a_jk);
            }
            s
        })
        .sum()
}

fn naive(kind: ScoreKind, d: &Dataset, dag: &Dag) -> f64 {
    let n = d.rows() as f64;
    (0..dag.n())
        .map(|v| {
            let ps = dag.parents(v);
            let r = d.cardinality(v) as f64;
            let q: f64 = ps.iter().map(|&p| d.cardinality(p) as f64).product();
            match kind {
                ScoreKind::LogLik | ScoreKind::CgLogLik => naive_ll(d, v, ps),
                ScoreKind::Bic | ScoreKind::CgBic => {
                    naive_ll(d, v, ps) - 0.5 * n.ln() * (r - 1.0) * q
                }
                ScoreKind::Aic | ScoreKind::CgAic => naive_ll(d, v, ps) - (r - 1.0) * q,
                ScoreKind::K2 => naive_bd(d, v, ps, 1.0),
                ScoreKind::BDeu { ess } => naive_bd(d, v, ps, ess / (r * q)),
            }
        })
        .sum()
}

#[test]
fn every_score_matches_its_textbook_definition() {
    let net = net();
    let data = sample(&net, 3000, 11).unwrap();
    let dags = [
        net.dag.clone(),
        Dag::new(5),
        Dag::from_edges(5, &[(3, 2), (2, 0), (2, 1), (4, 1), (0, 4), (3, 4)]).unwrap(),
        Dag::from_edges(
            5,
            &[
                (0, 1),
                (0, 2),
                (0, 3),
                (0, 4),
                (1, 2),
                (1, 3),
                (1, 4),
                (2, 3),
            ],
        )
        .unwrap(),
    ];
    let kinds = [
        ScoreKind::LogLik,
        ScoreKind::Bic,
        ScoreKind::Aic,
        ScoreKind::K2,
        ScoreKind::BDeu { ess: 1.0 },
        ScoreKind::BDeu { ess: 10.0 },
        // On discrete data the conditional Gaussian kinds are the discrete ones.
        ScoreKind::CgBic,
        ScoreKind::CgAic,
        ScoreKind::CgLogLik,
    ];
    for kind in kinds {
        let scorer = Scorer::new(&data, kind);
        for dag in &dags {
            let fast = scorer.total(dag);
            let slow = naive(kind, &data, dag);
            assert!(
                (fast - slow).abs() <= 1e-9 * slow.abs().max(1.0),
                "{kind}: engine {fast} vs textbook {slow} on {:?}",
                dag.edges()
            );
        }
    }
}

#[test]
fn true_structure_scores_best_among_neighbours_with_enough_data() {
    // With 20 000 rows BIC prefers the generating DAG to the empty graph and to a dense one.
    let net = net();
    let data = sample(&net, 20_000, 5).unwrap();
    let s = Scorer::new(&data, ScoreKind::Bic);
    let truth = s.total(&net.dag);
    assert!(truth > s.total(&Dag::new(5)));
    let mut dense = net.dag.clone();
    dense.try_add_edge(3, 4).unwrap();
    dense.try_add_edge(0, 3).unwrap();
    assert!(truth > s.total(&dense));
}

#[test]
fn bic_is_score_equivalent_and_bdeu_too() {
    // Markov-equivalent DAGs (A -> B vs B -> A) get the same BIC and BDeu, but not K2 in general.
    let net = net();
    let data = sample(&net, 2000, 3).unwrap();
    let ab = Dag::from_edges(5, &[(0, 2)]).unwrap();
    let ba = Dag::from_edges(5, &[(2, 0)]).unwrap();
    for kind in [
        ScoreKind::Bic,
        ScoreKind::Aic,
        ScoreKind::LogLik,
        ScoreKind::BDeu { ess: 5.0 },
    ] {
        let s = Scorer::new(&data, kind);
        assert!((s.total(&ab) - s.total(&ba)).abs() < 1e-8, "{kind}");
    }
}
