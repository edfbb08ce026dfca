//! `Scorer`: local scores of one data set under one score, with a concurrent cache.
//!
//! The cache maps (child, sorted parent set) to the local score. It is sharded behind
//! mutexes so that the runs of an ensemble that share data can share it from many threads;
//! since a local score is a pure function of its key, sharing never changes a result.

use std::collections::HashMap;
use std::hash::BuildHasher;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;

use crate::data::dataset::Dataset;
use crate::network::dag::Dag;
use crate::score::counts::family_counts;
use crate::score::local::{local_score, ScoreKind};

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

/// Local scores of `data` under `kind`, cached by family.
pub struct Scorer<'a> {
    data: &'a Dataset,
    kind: ScoreKind,
    cache: Option<Vec<Mutex<HashMap<Key, f64>>>>,
    hasher: std::collections::hash_map::RandomState,
    hits: AtomicU64,
    misses: AtomicU64,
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
            cache: cache.then(|| (0..SHARDS).map(|_| Mutex::new(HashMap::new())).collect()),
            hasher: std::collections::hash_map::RandomState::new(),
            hits: AtomicU64::new(0),
            misses: AtomicU64::new(0),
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

    /// The local score of `child` with the given parents (any order; sorted for the key).
    pub fn local(&self, child: usize, parents: &[usize]) -> f64 {
        let Some(shards) = &self.cache else {
            self.misses.fetch_add(1, Ordering::Relaxed);
            return self.compute(child, parents);
        };
        let mut ps: Vec<u32> = parents.iter().map(|&p| p as u32).collect();
        ps.sort_unstable();
        let key: Key = (child as u32, ps.into_boxed_slice());
        let shard = &shards[(self.hasher.hash_one(&key) as usize) % SHARDS];
        if let Some(&v) = shard.lock().unwrap_or_else(|e| e.into_inner()).get(&key) {
            self.hits.fetch_add(1, Ordering::Relaxed);
            return v;
        }
        self.misses.fetch_add(1, Ordering::Relaxed);
        let sorted: Vec<usize> = key.1.iter().map(|&p| p as usize).collect();
        let v = self.compute(child, &sorted);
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

    /// Total score of a DAG (sum of local scores, in node order for reproducibility).
    pub fn total(&self, dag: &Dag) -> f64 {
        self.node_scores(dag).iter().sum()
    }

    /// Hits and misses so far.
    pub fn stats(&self) -> CacheStats {
        CacheStats {
            hits: self.hits.load(Ordering::Relaxed),
            misses: self.misses.load(Ordering::Relaxed),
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
