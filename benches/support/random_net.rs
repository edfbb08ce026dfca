//! A seeded random network generator shared by the benchmarks (`#[path]`-included).

use bnlab::network::bayesnet::{BayesNet, Cpt, Variable};
use bnlab::network::dag::Dag;
use bnlab::network::sample::rng_from_seed;
use rand::Rng;

/// A random network shaped like ALARM: `n` nodes, about `arcs` arcs, in-degree ≤ 4, 2-4
/// states, CPT rows skewed so that dependencies are learnable.
pub fn alarm_like(n: usize, arcs: usize, seed: u64) -> BayesNet {
    let mut rng = rng_from_seed(seed);
    let card: Vec<usize> = (0..n).map(|_| rng.random_range(2..=4)).collect();
    let mut dag = Dag::new(n);
    let mut tries = 0;
    while dag.edge_count() < arcs && tries < 100_000 {
        tries += 1;
        let b = rng.random_range(1..n);
        let a = b.saturating_sub(rng.random_range(1..=6)); // local structure, a < b
        if a != b && dag.parents(b).len() < 4 {
            let _ = dag.try_add_edge(a, b);
        }
    }
    let vars: Vec<Variable> = (0..n)
        .map(|v| {
            Variable::new(
                format!("X{v}"),
                (0..card[v]).map(|s| format!("s{s}")).collect(),
            )
        })
        .collect();
    let cpts = (0..n)
        .map(|v| {
            let parents = dag.parents(v).to_vec();
            let q: usize = parents.iter().map(|&p| card[p]).product();
            let mut values = Vec::with_capacity(q * card[v]);
            for _ in 0..q {
                let row: Vec<f64> = (0..card[v])
                    .map(|_| rng.random::<f64>().powi(3) + 0.01)
                    .collect();
                let s: f64 = row.iter().sum();
                values.extend(row.iter().map(|x| x / s));
            }
            Cpt { parents, values }
        })
        .collect();
    BayesNet::new("alarm-like", vars, cpts).expect("valid random network")
}
