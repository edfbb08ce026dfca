//! Forward (ancestral) sampling of a discrete Bayesian network.
//!
//! The random source is ChaCha8 seeded from a `u64` (rand_chacha), whose output is specified
//! bit for bit, so the same seed gives the same rows on every machine. Each node draws one
//! uniform number per row, in topological order, and picks the state by inverse CDF over
//! the CPT row.

use rand::Rng;

use std::io::Write;

use crate::data::dataset::{Codes, Dataset};
use crate::network::bayesnet::BayesNet;
use crate::Result;

pub use crate::rng::rng_from_seed;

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

/// Draws rows one at a time: the network's cumulative CPT rows and the current row.
pub struct RowSampler<'a> {
    net: &'a BayesNet,
    order: Vec<usize>,
    card: Vec<usize>,
    /// Cumulative CPT rows, laid out like the CPT.
    cum: Vec<Vec<f64>>,
    current: Vec<usize>,
}

impl<'a> RowSampler<'a> {
    /// A sampler for `net`.
    pub fn new(net: &'a BayesNet) -> Self {
        let card = net.cardinalities();
        let cum = net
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
        RowSampler {
            net,
            order: net.dag.topological_order(),
            card,
            cum,
            current: vec![0; net.n()],
        }
    }

    /// Draws the next row (one uniform number per node, in topological order) and returns
    /// its state indices in network order.
    pub fn next_row<R: Rng>(&mut self, rng: &mut R) -> &[usize] {
        for &v in &self.order {
            let cpt = &self.net.cpts[v];
            let mut config = 0;
            for &p in &cpt.parents {
                config = config * self.card[p] + self.current[p];
            }
            let r = self.card[v];
            let u: f64 = rng.random();
            self.current[v] = pick(&self.cum[v][config * r..(config + 1) * r], u);
        }
        &self.current
    }
}

/// Checks that `rows` samples of `net` fit in memory (1 or 2 bytes per cell, plus the
/// caller's copies), with an error that gives the numbers.
pub fn check_sample_memory(net: &BayesNet, rows: usize) -> Result<()> {
    let per_row: u128 = net
        .cardinalities()
        .iter()
        .map(|&r| if r <= 256 { 1u128 } else { 2 })
        .sum();
    crate::limits::check_memory(
        &format!("sampling {rows} rows of {} nodes in memory", net.n()),
        rows as u128,
        per_row,
    )
}

/// Draws `rows` samples from `net` with `rng`. Nodes keep the network's order and states.
/// A request that cannot fit in memory is an error (see [`crate::limits`]).
pub fn sample_with<R: Rng>(net: &BayesNet, rows: usize, rng: &mut R) -> Result<Dataset> {
    check_sample_memory(net, rows)?;
    let n = net.n();
    let card = net.cardinalities();
    let mut codes: Vec<Codes> = card
        .iter()
        .map(|&r| {
            if r <= 256 {
                Codes::U8(Vec::with_capacity(rows))
            } else {
                Codes::U16(Vec::with_capacity(rows))
            }
        })
        .collect();
    let mut sampler = RowSampler::new(net);
    for _ in 0..rows {
        let row = sampler.next_row(rng);
        for v in 0..n {
            match &mut codes[v] {
                Codes::U8(c) => c.push(row[v] as u8),
                Codes::U16(c) => c.push(row[v] as u16),
            }
        }
    }
    let states = net.variables.iter().map(|v| v.states.clone()).collect();
    Dataset::from_codes(net.names(), states, codes)
}

/// Draws `rows` samples from `net` with the seeded crate RNG.
pub fn sample(net: &BayesNet, rows: usize, seed: u64) -> Result<Dataset> {
    sample_with(net, rows, &mut rng_from_seed(seed))
}

/// Draws `rows` samples with the seeded crate RNG and writes them as a CSV of state labels
/// as they are drawn, in constant memory however many rows. The output is byte for byte
/// what `write_discrete(&sample(net, rows, seed)?, out)` writes.
pub fn sample_csv_to(net: &BayesNet, rows: usize, seed: u64, out: impl Write) -> Result<()> {
    let mut rng = rng_from_seed(seed);
    let mut sampler = RowSampler::new(net);
    let names = net.names();
    let states: Vec<Vec<String>> = net.variables.iter().map(|v| v.states.clone()).collect();
    let mut writer = crate::data::csv::CsvLabelWriter::new(out, &names, &states)?;
    for _ in 0..rows {
        writer.write_row(sampler.next_row(&mut rng))?;
    }
    writer.finish()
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

    #[test]
    fn huge_row_counts_are_a_clear_error() {
        for rows in [usize::MAX, 1_000_000_000_000_000] {
            let e = sample(&chain(), rows, 1).unwrap_err();
            assert_eq!(e.kind(), crate::ErrorKind::TooLarge, "{e}");
            let e = e.to_string();
            assert!(e.contains(&format!("sampling {rows} rows")), "{e}");
            assert!(e.contains("of memory"), "{e}");
        }
    }

    #[test]
    fn streamed_csv_equals_the_in_memory_sample() {
        let net = chain();
        let mut streamed = Vec::new();
        sample_csv_to(&net, 500, 9, &mut streamed).unwrap();
        let mut whole = Vec::new();
        crate::data::csv::write_discrete(&sample(&net, 500, 9).unwrap(), &mut whole).unwrap();
        assert_eq!(
            String::from_utf8(streamed).unwrap(),
            String::from_utf8(whole).unwrap()
        );
    }
}
