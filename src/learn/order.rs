//! The seeded internal node order every learner runs on.
//!
//! A learner breaks ties by node index (hill climbing's scan order, Kruskal's pair order, the
//! first sink of a PDAG extension, ...). If those indices were the file's column positions,
//! the result would depend on where a column sits in the CSV, and every data set whose
//! columns come in topological order would be oriented the true way by luck. So
//! [`crate::learn::Algo::learn`] first moves the data onto an *internal order* drawn from the
//! run's seed and the node **names** ([`internal_order`]), runs the learner there, and maps
//! the result back ([`Internal`]). The same seed then gives the same DAG, arc for arc by
//! name, in any column order of the file; another seed breaks the ties another way, so an
//! ensemble over seeds averages over them (ARCHITECTURE.md, "Determinism and column-order
//! invariance").

use sha2::{Digest, Sha256};

use crate::data::dataset::Dataset;
use crate::learn::{CheckedConstraints, Constraints, LearnResult};
use crate::network::dag::Dag;
use crate::score::Scorer;

/// A 64-bit key of a node name under a seed (the first 8 bytes of SHA-256 of the seed and
/// the name): stable across platforms and Rust versions, so saved sessions replay.
pub fn name_key(seed: u64, name: &str) -> u64 {
    let mut h = Sha256::new();
    h.update(seed.to_le_bytes());
    h.update(name.as_bytes());
    let d = h.finalize();
    #[expect(
        clippy::expect_used,
        reason = "a SHA-256 digest has 32 bytes, so its first 8 make a u64"
    )]
    u64::from_le_bytes(d[..8].try_into().expect("8 bytes"))
}

/// The internal order of nodes named `names` for `seed`: `order[k]` is the index (into
/// `names`) of the node placed `k`-th. It depends on the seed and the set of names only,
/// never on their positions: nodes are sorted by [`name_key`], then by name.
pub fn internal_order(seed: u64, names: &[String]) -> Vec<usize> {
    let mut keyed: Vec<(u64, &str, usize)> = names
        .iter()
        .enumerate()
        .map(|(i, s)| (name_key(seed, s), s.as_str(), i))
        .collect();
    keyed.sort_unstable();
    keyed.into_iter().map(|(_, _, i)| i).collect()
}

/// The nodes of `names` sorted by name: the order-free tie order used where no seed is in
/// play (the threshold step, ensemble root enumeration). `order[k]` is an index into `names`.
pub fn name_order(names: &[String]) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..names.len()).collect();
    idx.sort_by(|&a, &b| names[a].cmp(&names[b]));
    idx
}

/// The inverse of a permutation: `inv[order[k]] = k`.
pub fn inverse(order: &[usize]) -> Vec<usize> {
    let mut inv = vec![0; order.len()];
    for (k, &v) in order.iter().enumerate() {
        inv[v] = k;
    }
    inv
}

/// A data set moved onto an internal order, with the maps both ways.
pub struct Internal {
    /// `order[k]`: the outer index of internal node `k`.
    pub order: Vec<usize>,
    /// `inv[v]`: the internal index of outer node `v`.
    pub inv: Vec<usize>,
    /// The data with its nodes in internal order.
    pub data: Dataset,
}

impl Internal {
    /// `data` moved onto the internal order of `seed` ([`internal_order`]).
    pub fn new(data: &Dataset, seed: u64) -> Internal {
        let order = internal_order(seed, data.names());
        let inv = inverse(&order);
        let data = data.select_nodes(&order);
        Internal { order, inv, data }
    }

    /// A view of `scorer` (over the outer data) on the internal data, sharing its cache.
    pub fn scorer<'b>(&'b self, scorer: &Scorer) -> Scorer<'b> {
        scorer.view(&self.data, &self.order)
    }

    /// An outer node index in internal indices.
    pub fn to_inner(&self, v: usize) -> usize {
        self.inv[v]
    }

    /// Constraints on outer indices, on internal ones.
    pub fn constraints(&self, c: &Constraints) -> Constraints {
        let map = |v: &[(usize, usize)]| -> Vec<(usize, usize)> {
            v.iter()
                .map(|&(a, b)| (self.map_in(a), self.map_in(b)))
                .collect()
        };
        Constraints {
            forbidden: map(&c.forbidden),
            required: map(&c.required),
            max_parents: c.max_parents,
        }
    }

    /// Checked constraints on outer indices (for this data's nodes), on internal ones, still
    /// checked ([`CheckedConstraints`]: a permutation keeps them valid).
    pub(crate) fn checked_constraints(&self, c: &CheckedConstraints) -> CheckedConstraints {
        c.permuted(&self.inv)
    }

    /// An outer index in internal indices; an index out of range stays out of range (so
    /// the learner's own check reports it).
    fn map_in(&self, v: usize) -> usize {
        self.inv.get(v).copied().unwrap_or(v)
    }

    /// A DAG over outer indices, on internal ones.
    pub fn dag_in(&self, d: &Dag) -> Dag {
        Self::permuted(d, &self.inv)
    }

    /// A DAG over internal indices, on outer ones.
    pub fn dag_out(&self, d: &Dag) -> Dag {
        Self::permuted(d, &self.order)
    }

    #[expect(
        clippy::expect_used,
        reason = "relabelling the nodes of a DAG by a permutation keeps it acyclic"
    )]
    fn permuted(d: &Dag, map: &[usize]) -> Dag {
        let edges: Vec<(usize, usize)> = d.edges().iter().map(|&(a, b)| (map[a], map[b])).collect();
        Dag::from_edges(d.n(), &edges).expect("a relabelled DAG stays acyclic")
    }

    /// A learner's result on internal indices, on outer ones.
    pub fn result_out(&self, r: LearnResult) -> LearnResult {
        let mut undirected: Vec<(usize, usize)> = r
            .undirected
            .iter()
            .map(|&(a, b)| {
                let (a, b) = (self.order[a], self.order[b]);
                (a.min(b), a.max(b))
            })
            .collect();
        undirected.sort_unstable();
        LearnResult {
            dag: self.dag_out(&r.dag),
            score: r.score,
            order: r.order.map(|o| o.iter().map(|&k| self.order[k]).collect()),
            undirected,
            iterations: r.iterations,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The internal order is a view: every node's codes are the outer data's, not a copy
    /// (issue 29: the copy was a full second set of codes per learn).
    #[test]
    fn the_internal_order_shares_the_columns() {
        let d = Dataset::new(
            names(&["c", "a", "b"]),
            vec![names(&["x", "y"]); 3],
            vec![vec![0, 1, 1, 0], vec![1, 1, 0, 0], vec![0, 0, 0, 1]],
        )
        .unwrap();
        let int = Internal::new(&d, 7);
        for k in 0..3 {
            let outer = int.order[k];
            assert_eq!(int.data.name(k), d.name(outer));
            assert!(
                std::ptr::eq(int.data.codes(k), d.codes(outer)),
                "node {k}'s codes were copied"
            );
        }
    }

    fn names(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn order_follows_names_not_positions() {
        let a = names(&["x", "y", "z", "w"]);
        let b = names(&["w", "z", "y", "x"]);
        for seed in 0..20 {
            let oa: Vec<&str> = internal_order(seed, &a)
                .iter()
                .map(|&i| a[i].as_str())
                .collect();
            let ob: Vec<&str> = internal_order(seed, &b)
                .iter()
                .map(|&i| b[i].as_str())
                .collect();
            assert_eq!(oa, ob, "seed {seed}");
        }
    }

    #[test]
    fn seeds_give_different_orders() {
        let a = names(&["a", "b", "c", "d", "e", "f"]);
        let orders: std::collections::BTreeSet<Vec<usize>> =
            (0..10).map(|s| internal_order(s, &a)).collect();
        assert!(orders.len() >= 5, "{orders:?}");
    }

    #[test]
    fn inverse_round_trips() {
        let o = vec![2, 0, 3, 1];
        let inv = inverse(&o);
        for (k, &v) in o.iter().enumerate() {
            assert_eq!(inv[v], k);
        }
    }
}
