//! `Scorer`: local scores of one data set under one score, with a concurrent cache.
//!
//! The cache maps (child, sorted parent set) to the local score. It is sharded behind
//! mutexes so that the runs of an ensemble that share data can share it from many threads;
//! since a local score is a pure function of its key, sharing never changes a result.

use std::collections::HashMap;
use std::hash::BuildHasher;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

use crate::data::dataset::Dataset;
use crate::network::dag::Dag;
use crate::score::counts::family_counts;
use crate::score::local::{local_score, ScoreKind};
use crate::score::sum::order_free_sum;

const SHARDS: usize = 32;

type Key = (u32, Box<[u32]>);

/// Cache statistics.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct CacheStats {
    /// Lookups answered from the cache.
    pub hits: u64,
    /// Local scores computed (counting + scoring).
    pub misses: u64,
}

/// The cache and counters one scorer shares with its views.
struct Shared {
    shards: Option<Vec<Mutex<HashMap<Key, f64>>>>,
    hasher: std::collections::hash_map::RandomState,
    hits: AtomicU64,
    misses: AtomicU64,
}

/// Local scores of `data` under `kind`, cached by family.
///
/// A scorer may be a *view* ([`Scorer::view`]) of another over the same data with its nodes
/// in another order: the view's node `k` is node `to_base[k]` of the scorer it was made
/// from, and both share one cache keyed by the base indices. This is how every learner runs
/// on its seeded internal node order (see [`crate::learn::order`]) while the runs of an
/// ensemble still share their local scores; since a local score does not depend on the order
/// of the parents ([`crate::score::sum`]), sharing never changes a result.
pub struct Scorer<'a> {
    data: &'a Dataset,
    kind: ScoreKind,
    shared: Arc<Shared>,
    to_base: Option<Arc<[u32]>>,
}

impl<'a> Scorer<'a> {
    /// A scorer with its cache on.
    pub fn new(data: &'a Dataset, kind: ScoreKind) -> Self {
        Self::with_cache(data, kind, true)
    }

    /// A scorer with the cache on or off (off recomputes every local score, for comparison).
    pub fn with_cache(data: &'a Dataset, kind: ScoreKind, cache: bool) -> Self {
        Scorer {
            data,
            kind,
            shared: Arc::new(Shared {
                shards: cache.then(|| (0..SHARDS).map(|_| Mutex::new(HashMap::new())).collect()),
                hasher: std::collections::hash_map::RandomState::new(),
                hits: AtomicU64::new(0),
                misses: AtomicU64::new(0),
            }),
            to_base: None,
        }
    }

    /// A view of this scorer over `data`, whose node `k` is this scorer's node `order[k]`
    /// (`data` must be this scorer's data with its nodes selected in that order, as
    /// [`Dataset::select_nodes`] gives it). The view shares this scorer's cache and counters.
    pub fn view<'b>(&self, data: &'b Dataset, order: &[usize]) -> Scorer<'b> {
        debug_assert_eq!(data.n(), order.len());
        let to_base: Arc<[u32]> = match &self.to_base {
            None => order.iter().map(|&v| v as u32).collect(),
            Some(t) => order.iter().map(|&v| t[v]).collect(),
        };
        Scorer {
            data,
            kind: self.kind,
            shared: Arc::clone(&self.shared),
            to_base: Some(to_base),
        }
    }

    /// The data set.
    pub fn data(&self) -> &'a Dataset {
        self.data
    }

    /// The score kind.
    pub fn kind(&self) -> ScoreKind {
        self.kind
    }

    /// Number of nodes.
    pub fn n(&self) -> usize {
        self.data.n()
    }

    /// Computes a local score without touching the cache.
    pub fn compute(&self, child: usize, parents: &[usize]) -> f64 {
        let c = family_counts(self.data, child, parents);
        local_score(self.kind, &c, self.data.rows() as f64)
    }

    fn base(&self, v: usize) -> u32 {
        match &self.to_base {
            None => v as u32,
            Some(t) => t[v],
        }
    }

    /// The local score of `child` with the given parents (any order; sorted for the key).
    pub fn local(&self, child: usize, parents: &[usize]) -> f64 {
        let sh = &*self.shared;
        let Some(shards) = &sh.shards else {
            sh.misses.fetch_add(1, Ordering::Relaxed);
            return self.compute(child, parents);
        };
        let mut ps: Vec<u32> = parents.iter().map(|&p| self.base(p)).collect();
        ps.sort_unstable();
        let key: Key = (self.base(child), ps.into_boxed_slice());
        let shard = &shards[(sh.hasher.hash_one(&key) as usize) % SHARDS];
        if let Some(&v) = shard.lock().unwrap_or_else(|e| e.into_inner()).get(&key) {
            sh.hits.fetch_add(1, Ordering::Relaxed);
            return v;
        }
        sh.misses.fetch_add(1, Ordering::Relaxed);
        let v = self.compute(child, parents);
        shard
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .insert(key, v);
        v
    }

    /// Per-node local scores of a DAG over the data's nodes.
    pub fn node_scores(&self, dag: &Dag) -> Vec<f64> {
        (0..dag.n())
            .map(|v| self.local(v, dag.parents(v)))
            .collect()
    }

    /// Total score of a DAG: the [order-free sum](crate::score::sum) of its local scores, so
    /// it does not depend on the order of the nodes.
    pub fn total(&self, dag: &Dag) -> f64 {
        order_free_sum(self.node_scores(dag))
    }

    /// Hits and misses so far.
    pub fn stats(&self) -> CacheStats {
        CacheStats {
            hits: self.shared.hits.load(Ordering::Relaxed),
            misses: self.shared.misses.load(Ordering::Relaxed),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cache_returns_same_values_and_counts_hits() {
        let d = Dataset::new(
            vec!["A".into(), "B".into(), "C".into()],
            vec![vec!["0".into(), "1".into()]; 3],
            vec![
                vec![0, 1, 1, 0, 1],
                vec![0, 1, 0, 0, 1],
                vec![1, 1, 0, 0, 1],
            ],
        )
        .unwrap();
        let s = Scorer::new(&d, ScoreKind::Bic);
        let a = s.local(0, &[2, 1]);
        let b = s.local(0, &[1, 2]);
        assert_eq!(a, b);
        assert_eq!(s.stats(), CacheStats { hits: 1, misses: 1 });
        let off = Scorer::with_cache(&d, ScoreKind::Bic, false);
        assert_eq!(off.local(0, &[1, 2]), a);
    }
}
