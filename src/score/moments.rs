//! Per-configuration moments of Gaussian columns, the sufficient statistics of the
//! conditional Gaussian scores ([`crate::score::gaussian`]; issue 26's speed goal).
//!
//! A Gaussian family `Y | D, X` needs, for every configuration `c` of its discrete parents
//! `D` that occurs, the row count `n_c`, the means of the columns of `Y` and `X` and their
//! centred cross-products `Σ_{rows of c} (a − ā_c)(b − b̄_c)`; a discrete child with
//! continuous parents needs the same for the configurations of `D` and of `D ∪ {child}`.
//! [`GroupMoments`] holds them for one list of discrete columns, filled lazily: a column's
//! means (and largest magnitudes, for the aliasing rule) when a family first needs them, a
//! pair's cross-products likewise, all missing ones of a family in one fused pass over the
//! rows. Every family of a search that shares its discrete parents then costs a few small
//! matrix factorisations instead of passes over the rows.
//!
//! **Same bits, cached or not.** Each statistic is a plain sum over the rows of one
//! configuration *in increasing row order*, `sum / n_c` for the means, whether it is computed
//! alone, fused with others or read from the cache, and exactly the sums the direct
//! two-pass computation forms. So a score computed from a warm [`MomentCache`], from a cold
//! one or from a throw-away [`GroupMoments`] has the same bits, and the cache never changes
//! a result (ARCHITECTURE.md, "Determinism and column-order invariance").
//!
//! [`MomentCache`] keeps one [`GroupMoments`] per list of discrete nodes (by base node
//! index, in the order the family's configurations are numbered), within a memory budget;
//! beyond it, statistics are computed for the family and dropped.

use std::collections::HashMap;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use crate::{Error, Result};

/// A discrete column: one code per row, each below `cardinality`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Discrete<'a> {
    /// The state code of every row.
    pub codes: &'a [u32],
    /// The number of states (declared, whether or not all occur).
    pub cardinality: u32,
}

/// A column handed to [`GroupMoments`]: its identifier (the key of its cached statistics)
/// and its values.
#[derive(Debug, Clone, Copy)]
pub struct Column<'a> {
    /// Identifies the column among those of this [`GroupMoments`] (the same values every
    /// time it is passed).
    pub id: u64,
    /// One value per row.
    pub values: &'a [f64],
}

/// Per-configuration means and largest magnitudes of one column.
#[derive(Debug)]
pub struct ColumnMoments {
    /// The mean over the rows of each configuration.
    pub mean: Vec<f64>,
    /// The largest `|value|` over the rows of each configuration.
    pub max_abs: Vec<f64>,
}

/// The moments of columns grouped by the configurations of some discrete columns (see the
/// module docs).
#[derive(Debug)]
pub struct GroupMoments {
    /// The occurring configuration (index into `counts`) of every row.
    group: Vec<u32>,
    /// Rows per occurring configuration, in increasing key order.
    counts: Vec<usize>,
    /// The mixed-radix key (first discrete column fastest) of each occurring configuration.
    keys: Vec<u64>,
    columns: Mutex<Map<u64, Arc<ColumnMoments>>>,
    pairs: Mutex<PairMap>,
}

/// Centred cross-products per configuration, by the pair of column identifiers (smaller first).
type PairMap = Map<(u64, u64), Arc<[f64]>>;

/// Maps with a fast fixed hasher (the keys are small integers; no untrusted input).
type Map<K, V> = HashMap<K, V, foldhash::fast::FixedState>;

impl GroupMoments {
    /// The configurations of `discrete` over `n` rows (no columns: one configuration of every
    /// row). Codes must be below their cardinalities.
    pub fn new(n: usize, discrete: &[Discrete<'_>]) -> Result<GroupMoments> {
        if n > u32::MAX as usize {
            return Err(Error::too_large(format!(
                "{n} rows: the Gaussian scores take at most {} rows",
                u32::MAX
            )));
        }
        let mut stride = 1u64;
        let mut keys = vec![0u64; n];
        for c in discrete {
            for (k, &x) in keys.iter_mut().zip(c.codes) {
                *k += x as u64 * stride;
            }
            stride = stride.checked_mul(c.cardinality as u64).ok_or_else(|| {
                Error::too_large(
                    "the discrete parents of a Gaussian family have more than 2^64 configurations",
                )
            })?;
        }
        let mut group = vec![0u32; n];
        let (counts, occurring) = if stride <= (n as u64).max(1 << 16) {
            // Few declared configurations: count them directly.
            let mut count = vec![0usize; stride as usize];
            for &k in &keys {
                count[k as usize] += 1;
            }
            let mut index = vec![u32::MAX; stride as usize];
            let mut counts = Vec::new();
            let mut occurring = Vec::new();
            for (k, &c) in count.iter().enumerate() {
                if c > 0 {
                    index[k] = counts.len() as u32;
                    counts.push(c);
                    occurring.push(k as u64);
                }
            }
            for (g, &k) in group.iter_mut().zip(&keys) {
                *g = index[k as usize];
            }
            (counts, occurring)
        } else {
            let mut sorted = keys.clone();
            sorted.sort_unstable();
            sorted.dedup();
            let index: HashMap<u64, u32> = sorted
                .iter()
                .enumerate()
                .map(|(i, &k)| (k, i as u32))
                .collect();
            let mut counts = vec![0usize; sorted.len()];
            for (g, k) in group.iter_mut().zip(&keys) {
                *g = index[k];
                counts[*g as usize] += 1;
            }
            (counts, sorted)
        };
        Ok(GroupMoments {
            group,
            counts,
            keys: occurring,
            columns: Mutex::default(),
            pairs: Mutex::default(),
        })
    }

    /// Rows per occurring configuration, in increasing key order.
    pub fn counts(&self) -> &[usize] {
        &self.counts
    }

    /// The mixed-radix key (first discrete column fastest) of each occurring configuration.
    pub fn keys(&self) -> &[u64] {
        &self.keys
    }

    /// Rows.
    pub fn rows(&self) -> usize {
        self.group.len()
    }

    /// The statistics of `cols` (their means and largest magnitudes) and of every pair of
    /// them (their centred cross-products), computing the missing ones in one fused pass
    /// each and keeping them when `store`; see [`Filled`].
    pub fn fill(&self, cols: &[Column<'_>], store: bool) -> Filled {
        let k = cols.len();
        let q = self.counts.len();
        let mut out = Filled {
            k,
            mean: vec![0.0; q * k],
            max_abs: vec![0.0; q * k],
            gram: vec![0.0; q * k * k],
            stored: 0,
        };
        // Column means: one fused pass over the rows for the missing ones.
        let mut missing = Vec::new();
        {
            let map = self.columns.lock().unwrap_or_else(|e| e.into_inner());
            for (i, c) in cols.iter().enumerate() {
                match map.get(&c.id) {
                    Some(cm) => out.put_column(i, cm),
                    None => missing.push(i),
                }
            }
        }
        if !missing.is_empty() {
            let mut sums = vec![0.0f64; missing.len() * q];
            let mut maxs = vec![0.0f64; missing.len() * q];
            for (r, &g) in self.group.iter().enumerate() {
                let g = g as usize;
                for (m, &i) in missing.iter().enumerate() {
                    let x = cols[i].values[r];
                    sums[m * q + g] += x;
                    let a = x.abs();
                    if a > maxs[m * q + g] {
                        maxs[m * q + g] = a;
                    }
                }
            }
            let mut map = self.columns.lock().unwrap_or_else(|e| e.into_inner());
            for (m, &i) in missing.iter().enumerate() {
                let cm = ColumnMoments {
                    mean: (0..q)
                        .map(|g| sums[m * q + g] / self.counts[g] as f64)
                        .collect(),
                    max_abs: maxs[m * q..(m + 1) * q].to_vec(),
                };
                out.put_column(i, &cm);
                if store && !map.contains_key(&cols[i].id) {
                    map.insert(cols[i].id, Arc::new(cm));
                    out.stored += 2 * q;
                }
            }
        }
        // Pair cross-products: one fused pass for the missing ones (a column passed twice is
        // one pair key, computed once).
        let key = |i: usize, j: usize| {
            let (a, b) = (cols[i].id, cols[j].id);
            (a.min(b), a.max(b))
        };
        let mut todo: Vec<(usize, usize)> = Vec::new();
        let mut waiting: Vec<(usize, usize, usize)> = Vec::new(); // (i, j, index in todo)
        {
            let map = self.pairs.lock().unwrap_or_else(|e| e.into_inner());
            for i in 0..k {
                for j in i..k {
                    match map.get(&key(i, j)) {
                        Some(v) => out.put_pair(i, j, v),
                        None => {
                            let t = match todo.iter().position(|&(a, b)| key(a, b) == key(i, j)) {
                                Some(t) => t,
                                None => {
                                    todo.push((i, j));
                                    todo.len() - 1
                                }
                            };
                            waiting.push((i, j, t));
                        }
                    }
                }
            }
        }
        if !todo.is_empty() {
            let mut acc = vec![0.0f64; todo.len() * q];
            let mut centred = vec![0.0f64; k];
            for (r, &g) in self.group.iter().enumerate() {
                let g = g as usize;
                for (i, c) in cols.iter().enumerate() {
                    centred[i] = c.values[r] - out.mean[g * k + i];
                }
                for (t, &(i, j)) in todo.iter().enumerate() {
                    acc[t * q + g] += centred[i] * centred[j];
                }
            }
            for &(i, j, t) in &waiting {
                out.put_pair(i, j, &acc[t * q..(t + 1) * q]);
            }
            if store {
                let mut map = self.pairs.lock().unwrap_or_else(|e| e.into_inner());
                for (t, &(i, j)) in todo.iter().enumerate() {
                    if let std::collections::hash_map::Entry::Vacant(e) = map.entry(key(i, j)) {
                        e.insert(acc[t * q..(t + 1) * q].into());
                        out.stored += q;
                    }
                }
            }
        }
        out
    }
}

/// What [`GroupMoments::fill`] returns for `k` columns and `q` configurations: dense copies
/// of the statistics, configuration by configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct Filled {
    /// The number of columns.
    pub k: usize,
    /// The mean of column `i` in configuration `g` at `g * k + i`.
    pub mean: Vec<f64>,
    /// The largest `|value|` of column `i` in configuration `g` at `g * k + i`.
    pub max_abs: Vec<f64>,
    /// The centred cross-product of columns `i` and `j` in configuration `g` at
    /// `(g * k + i) * k + j` (symmetric).
    pub gram: Vec<f64>,
    /// `f64`s newly kept in the [`GroupMoments`].
    pub stored: usize,
}

impl Filled {
    /// The centred cross-product of columns `i` and `j` in configuration `g`.
    #[inline]
    pub fn pair(&self, g: usize, i: usize, j: usize) -> f64 {
        self.gram[(g * self.k + i) * self.k + j]
    }

    fn put_column(&mut self, i: usize, cm: &ColumnMoments) {
        for (g, (&m, &a)) in cm.mean.iter().zip(&cm.max_abs).enumerate() {
            self.mean[g * self.k + i] = m;
            self.max_abs[g * self.k + i] = a;
        }
    }

    fn put_pair(&mut self, i: usize, j: usize, v: &[f64]) {
        let k = self.k;
        for (g, &x) in v.iter().enumerate() {
            self.gram[(g * k + i) * k + j] = x;
            self.gram[(g * k + j) * k + i] = x;
        }
    }
}

/// Default budget of a [`MomentCache`]: `f64`s held over all its entries (256 MiB).
pub const DEFAULT_MOMENT_BUDGET: usize = 32 << 20;

/// One [`GroupMoments`] per list of discrete nodes, shared by the views of a scorer, within a
/// budget of held `f64`s (see the module docs).
#[derive(Debug)]
pub struct MomentCache {
    groups: Mutex<Map<Vec<u32>, Arc<GroupMoments>>>,
    held: AtomicUsize,
    budget: usize,
}

impl Default for MomentCache {
    fn default() -> Self {
        MomentCache::with_budget(DEFAULT_MOMENT_BUDGET)
    }
}

impl MomentCache {
    /// A cache holding about `budget` `f64`s (and row groupings) at most.
    pub fn with_budget(budget: usize) -> MomentCache {
        MomentCache {
            groups: Mutex::default(),
            held: AtomicUsize::new(0),
            budget,
        }
    }

    /// Whether new statistics may still be kept.
    pub fn may_store(&self) -> bool {
        self.held.load(Ordering::Relaxed) <= self.budget
    }

    /// Counts `n` newly kept `f64`s (from [`Filled::stored`]).
    pub fn stored(&self, n: usize) {
        self.held.fetch_add(n, Ordering::Relaxed);
    }

    /// The moments grouped by the discrete nodes `key` (base indices, in configuration
    /// order), made by `make` when absent, and kept when within the budget.
    pub fn group(
        &self,
        key: &[u32],
        make: impl FnOnce() -> Result<GroupMoments>,
    ) -> Result<Arc<GroupMoments>> {
        if let Some(g) = self
            .groups
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .get(key)
        {
            return Ok(Arc::clone(g));
        }
        let fresh = Arc::new(make()?);
        if !self.may_store() {
            return Ok(fresh);
        }
        let mut map = self.groups.lock().unwrap_or_else(|e| e.into_inner());
        let entry = map.entry(key.to_vec()).or_insert_with(|| {
            self.held.fetch_add(fresh.rows(), Ordering::Relaxed);
            Arc::clone(&fresh)
        });
        Ok(Arc::clone(entry))
    }

    /// `f64`s (and row groupings) held over all entries.
    pub fn held(&self) -> usize {
        self.held.load(Ordering::Relaxed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moments_are_the_direct_sums_in_row_order_cached_or_not() {
        let codes: Vec<u32> = (0..50).map(|i| (i * 7 % 3) as u32).collect();
        let a: Vec<f64> = (0..50)
            .map(|i| ((i as f64) * 1.7).sin() * 3.0 + 1.0)
            .collect();
        let b: Vec<f64> = (0..50).map(|i| ((i as f64) * 0.3).cos() - 2.0).collect();
        let d = [Discrete {
            codes: &codes,
            cardinality: 4, // state 3 never occurs
        }];
        let m = GroupMoments::new(50, &d).unwrap();
        assert_eq!(m.keys(), &[0, 1, 2]);
        let cols = [Column { id: 7, values: &a }, Column { id: 3, values: &b }];
        let f = m.fill(&cols, true);
        assert_eq!(f.stored, 2 * 3 * 2 + 3 * 3);
        for g in 0..3u32 {
            let rows: Vec<usize> = (0..50).filter(|&r| codes[r] == g).collect();
            assert_eq!(m.counts()[g as usize], rows.len());
            let mean = |c: &[f64]| rows.iter().map(|&r| c[r]).sum::<f64>() / rows.len() as f64;
            let (ma, mb) = (mean(&a), mean(&b));
            let g = g as usize;
            assert_eq!(f.mean[g * 2].to_bits(), ma.to_bits());
            assert_eq!(f.mean[g * 2 + 1].to_bits(), mb.to_bits());
            let max = rows.iter().map(|&r| a[r].abs()).fold(0.0, f64::max);
            assert_eq!(f.max_abs[g * 2], max);
            let mut sab = 0.0;
            let mut sbb = 0.0;
            for &r in &rows {
                sab += (a[r] - ma) * (b[r] - mb);
                sbb += (b[r] - mb) * (b[r] - mb);
            }
            assert_eq!(f.pair(g, 0, 1).to_bits(), sab.to_bits());
            assert_eq!(f.pair(g, 1, 0).to_bits(), sab.to_bits());
            assert_eq!(f.pair(g, 1, 1).to_bits(), sbb.to_bits());
        }
        // A second fill reads the same entries; a fill in the other order transposes.
        let again = m.fill(&[cols[1], cols[0]], true);
        assert_eq!(again.stored, 0);
        for g in 0..3 {
            assert_eq!(again.pair(g, 0, 0), f.pair(g, 1, 1));
            assert_eq!(again.pair(g, 0, 1), f.pair(g, 0, 1));
        }
        // Not storing computes the same bits and keeps nothing; a column passed twice is
        // one pair.
        let other = GroupMoments::new(50, &d).unwrap();
        let f2 = other.fill(&cols, false);
        assert_eq!(f2.stored, 0);
        assert_eq!(
            f2,
            Filled {
                stored: 0,
                ..f.clone()
            }
        );
        assert_eq!(other.fill(&cols, true).stored, f.stored);
        let twice = other.fill(&[cols[0], cols[0]], true);
        assert_eq!(twice.stored, 0);
        assert_eq!(twice.pair(2, 0, 1), f.pair(2, 0, 0));
    }

    #[test]
    fn a_cache_over_its_budget_still_answers_and_holds_no_more() {
        let codes: Vec<u32> = (0..20).map(|i| (i % 2) as u32).collect();
        let d = [Discrete {
            codes: &codes,
            cardinality: 2,
        }];
        let cache = MomentCache::with_budget(15);
        let g1 = cache.group(&[1], || GroupMoments::new(20, &d)).unwrap();
        assert_eq!(cache.held(), 20);
        assert!(!cache.may_store());
        let g2 = cache.group(&[2], || GroupMoments::new(20, &d)).unwrap();
        assert_eq!(cache.held(), 20, "the second grouping is not kept");
        assert_eq!(g1.counts(), g2.counts());
        assert!(Arc::ptr_eq(
            &g1,
            &cache.group(&[1], || unreachable!()).unwrap()
        ));
    }
}
