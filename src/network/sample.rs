//! Forward (ancestral) sampling of a discrete Bayesian network.
//!
//! The random source is ChaCha8 seeded from a `u64` (rand_chacha), whose output is specified
//! bit for bit, so the same seed gives the same rows on every machine. Each node draws one
//! uniform number per row, in topological order, and picks the state by inverse CDF over
//! the CPT row.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::data::dataset::Dataset;
use crate::network::bayesnet::BayesNet;
use crate::Result;

/// The crate's seeded RNG: ChaCha8 from a `u64` seed.
pub fn rng_from_seed(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// Picks a state from cumulative probabilities `cum` (last entry ~1) for a uniform `u`.
#[inline]
fn pick(cum: &[f64], u: f64) -> usize {
    // Linear scan: rows are short (a handful of states) and this is branch-predictable.
    for (k, &c) in cum.iter().enumerate() {
        if u < c {
            return k;
        }
    }
    // u fell past a last cumulative value < 1 by rounding: take the last state of non-zero mass.
    cum.iter()
        .enumerate()
        .rev()
        .find(|&(k, &c)| k == 0 || c > cum[k - 1])
        .map_or(0, |(k, _)| k)
}

/// Draws `rows` samples from `net` with `rng`. Nodes keep the network's order and states.
pub fn sample_with<R: Rng>(net: &BayesNet, rows: usize, rng: &mut R) -> Result<Dataset> {
    let n = net.n();
    let order = net.dag.topological_order();
    let card = net.cardinalities();
    // Cumulative CPT rows, laid out like the CPT.
    let cum: Vec<Vec<f64>> = net
        .cpts
        .iter()
        .zip(&card)
        .map(|(cpt, &r)| {
            let mut c = cpt.values.clone();
            for row in c.chunks_exact_mut(r) {
                let mut acc = 0.0;
                for x in row.iter_mut() {
                    acc += *x;
                    *x = acc;
                }
            }
            c
        })
        .collect();
    let mut codes: Vec<Vec<usize>> = vec![Vec::with_capacity(rows); n];
    let mut current = vec![0usize; n];
    for _ in 0..rows {
        for &v in &order {
            let cpt = &net.cpts[v];
            let mut config = 0;
            for &p in &cpt.parents {
                config = config * card[p] + current[p];
            }
            let r = card[v];
            let u: f64 = rng.random();
            current[v] = pick(&cum[v][config * r..(config + 1) * r], u);
        }
        for v in 0..n {
            codes[v].push(current[v]);
        }
    }
    let states = net.variables.iter().map(|v| v.states.clone()).collect();
    Dataset::new(net.names(), states, codes)
}

/// Draws `rows` samples from `net` with the seeded crate RNG.
pub fn sample(net: &BayesNet, rows: usize, seed: u64) -> Result<Dataset> {
    sample_with(net, rows, &mut rng_from_seed(seed))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::network::bayesnet::{Cpt, Variable};

    fn chain() -> BayesNet {
        BayesNet::new(
            "chain",
            vec![
                Variable::new("A", vec!["a0".into(), "a1".into()]),
                Variable::new("B", vec!["b0".into(), "b1".into()]),
            ],
            vec![
                Cpt {
                    parents: vec![],
                    values: vec![0.3, 0.7],
                },
                Cpt {
                    parents: vec![0],
                    values: vec![0.9, 0.1, 0.2, 0.8],
                },
            ],
        )
        .unwrap()
    }

    #[test]
    fn frequencies_match_cpts() {
        let d = sample(&chain(), 200_000, 1).unwrap();
        let n = d.rows() as f64;
        let a1 = (0..d.rows()).filter(|&r| d.codes(0).get(r) == 1).count() as f64;
        assert!((a1 / n - 0.7).abs() < 0.005, "{}", a1 / n);
        let b1_given_a0 = (0..d.rows())
            .filter(|&r| d.codes(0).get(r) == 0 && d.codes(1).get(r) == 1)
            .count() as f64
            / (n - a1);
        assert!((b1_given_a0 - 0.1).abs() < 0.005, "{b1_given_a0}");
    }

    #[test]
    fn same_seed_same_rows_other_seed_other_rows() {
        let a = sample(&chain(), 1000, 42).unwrap();
        let b = sample(&chain(), 1000, 42).unwrap();
        let c = sample(&chain(), 1000, 43).unwrap();
        assert_eq!(a, b);
        assert_ne!(a, c);
    }

    #[test]
    fn zero_probability_states_never_drawn() {
        assert_eq!(pick(&[0.5, 0.5, 1.0], 0.7), 2);
        assert_eq!(pick(&[0.5, 0.999_999_9, 0.999_999_9], 0.999_999_95), 1);
    }
}
