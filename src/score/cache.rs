//! `Scorer`: local scores of one data set under one score, with a concurrent, bounded cache.
//!
//! The cache maps (child, sorted parent set) to the local score. It is sharded behind
//! mutexes so that the runs of an ensemble that share data can share it from many threads;
//! since a local score is a pure function of its key, sharing never changes a result. Its
//! memory is bounded ([`default_cache_bytes`], [`Scorer::with_cache_bytes`]): each shard is a
//! [`Generations`] map that evicts the least recently used entries approximately, and an
//! evicted family is simply counted and scored again, to the same bits.

use std::hash::BuildHasher;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, OnceLock};

use crate::data::dataset::Dataset;
use crate::network::dag::Dag;
use crate::score::bitsets::{ColumnBits, RowBits};
use crate::score::counts::{family_counts, family_counts_adding_many, FamilyCounts};
use crate::score::gaussian::GaussianScoreKind;
use crate::score::generations::{Generations, Keyed};
use crate::score::local::{local_score, ScoreKind};
use crate::score::mixed::{gaussian_kind, mixed_local_score_cached, touches_gaussian};
use crate::score::moments::MomentCache;
use crate::score::row_ids::RowIds;
use crate::score::sum::order_free_sum;

const SHARDS: usize = 32;

thread_local! {
    /// Configuration bitsets and the table of [`RowBits::count`], reused per thread.
    static BIT_SCRATCH: std::cell::RefCell<(Vec<u64>, FamilyCounts)> = Default::default();
    /// The tables and flags of [`RowBits::count_adding_many`], reused per thread.
    static BATCH_SCRATCH: std::cell::RefCell<(Vec<FamilyCounts>, Vec<bool>)> =
        Default::default();
    /// The counts and table of [`RowIds::count_adding`], reused per thread.
    static ROW_SCRATCH: std::cell::RefCell<(Vec<u32>, FamilyCounts)> = Default::default();
    /// The tables of [`family_counts_adding_many`] in [`Scorer::local_adding_many`].
    static WIDE_SCRATCH: std::cell::RefCell<Vec<FamilyCounts>> = Default::default();
}

/// Whether [`Scorer::local_adding_many`] counts its misses in one pass over the column
/// (the default) or one by one through [`Scorer::local_adding`]: the same bits and cache
/// counts either way, so this only changes speed (for benchmarks).
static BATCH: AtomicBool = AtomicBool::new(true);

/// Sets whether [`Scorer::local_adding_many`] counts a batch's misses in one pass (`true`,
/// the default) or one by one; the scores' bits are the same either way.
#[doc(hidden)]
pub fn set_batch_counting(on: bool) {
    BATCH.store(on, Ordering::Relaxed);
}

/// Whether [`Scorer::local_adding_many`] counts the misses of a family too wide for the
/// column's bitsets together ([`family_counts_adding_many`], the default) or one by one by
/// [`Scorer::compute`]: the same bits and cache counts either way (for benchmarks).
static ROW_BATCH: AtomicBool = AtomicBool::new(true);

/// Sets whether [`Scorer::local_adding_many`] counts a wide family's misses in one batch of
/// row passes (`true`, the default) or one by one; the scores' bits are the same.
#[doc(hidden)]
pub fn set_row_batch(on: bool) {
    ROW_BATCH.store(on, Ordering::Relaxed);
}

/// The environment variable that sets the shared cache's byte budget (bytes, or with a
/// `K`/`M`/`G` suffix), for the scorers made with [`Scorer::new`] and [`Scorer::with_cache`].
pub const CACHE_BYTES_ENV: &str = "BNLAB_CACHE_BYTES";

/// The cache budget when [`CACHE_BYTES_ENV`] is not set: 1 GiB, or a quarter of the memory
/// budget ([`crate::limits::memory_budget`]) if that is less.
pub const DEFAULT_CACHE_BYTES: u64 = 1 << 30;

/// The byte budget of a cache made with [`Scorer::new`] (see [`CACHE_BYTES_ENV`]).
pub fn default_cache_bytes() -> u64 {
    std::env::var(CACHE_BYTES_ENV)
        .ok()
        .and_then(|v| crate::io_util::parse_size(&v))
        .unwrap_or_else(|| DEFAULT_CACHE_BYTES.min(crate::limits::memory_budget() / 4))
}

/// A family packed into 16 bytes: the child, then up to 7 parents plus one in ascending
/// order, 16 bits each (0 = no parent). Used when every index is below 65 535.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
struct Packed([u64; 2]);

impl Keyed for Packed {
    fn heap_bytes(&self) -> usize {
        0
    }
}

/// Most parents a [`Packed`] key holds.
const PACKED_PARENTS: usize = 7;

impl Packed {
    /// The key of `child | sorted`, if it fits.
    fn new(child: u32, sorted: &[u32]) -> Option<Packed> {
        if sorted.len() > PACKED_PARENTS || child >= 0xFFFF || sorted.iter().any(|&p| p >= 0xFFFF) {
            return None;
        }
        let mut w = [child as u64, 0];
        for (k, &p) in sorted.iter().enumerate() {
            let slot = k + 1;
            w[slot / 4] |= (p as u64 + 1) << (16 * (slot % 4));
        }
        Some(Packed(w))
    }
}

/// Any other family: the child and its sorted parents.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
struct Long(u32, Box<[u32]>);

impl Keyed for Long {
    fn heap_bytes(&self) -> usize {
        // The slice plus the allocator's per-block overhead.
        self.1.len() * 4 + 16
    }
}

/// One shard: packed and long keys share its budget.
#[derive(Default)]
struct Shard {
    packed: Generations<Packed>,
    long: Generations<Long>,
}

/// Cache statistics.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct CacheStats {
    /// Lookups answered from the cache.
    pub hits: u64,
    /// Local scores computed (counting + scoring).
    pub misses: u64,
    /// Entries held now.
    pub entries: u64,
    /// Bytes the cache's tables hold now (allocated capacity, keys included).
    pub bytes: u64,
    /// Entries evicted so far to stay within the budget.
    pub evicted: u64,
}

impl CacheStats {
    /// Adds the counts of another cache (entries and bytes too: two caches held at once).
    pub fn add(&mut self, o: &CacheStats) {
        self.hits += o.hits;
        self.misses += o.misses;
        self.entries += o.entries;
        self.bytes += o.bytes;
        self.evicted += o.evicted;
    }
}

/// The cache and counters one scorer shares with its views.
struct Shared {
    shards: Option<Vec<Mutex<Shard>>>,
    /// Byte budget of one shard.
    shard_budget: usize,
    hasher: foldhash::fast::FixedState,
    hits: AtomicU64,
    misses: AtomicU64,
    /// Local scores computed, cache on or off (when to build `bits`).
    computed: AtomicU64,
    /// The data's row bitsets, built once the scorer has computed [`BITS_AFTER`] scores.
    bits: OnceLock<Option<RowBits>>,
    /// Per-configuration moments of the Gaussian columns (families touching a Gaussian
    /// node), shared by the views like the scores; they never change a score's bits.
    moments: MomentCache,
}

/// A scorer's cache and counters without its data ([`Scorer::handle`]).
#[derive(Clone)]
pub struct CacheHandle(Arc<Shared>);

/// Scores computed before a scorer builds its [`RowBits`] (a one-off scoring of a DAG
/// does not pay for them).
const BITS_AFTER: u64 = 256;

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
    /// Whether the data has a Gaussian node (families touching one are scored by
    /// [`crate::score::mixed`]).
    gaussian: bool,
}

impl<'a> Scorer<'a> {
    /// A scorer with its cache on, within [`default_cache_bytes`].
    pub fn new(data: &'a Dataset, kind: ScoreKind) -> Self {
        Self::with_cache(data, kind, true)
    }

    /// A scorer with the cache on (within [`default_cache_bytes`]) or off (off recomputes
    /// every local score, for comparison).
    pub fn with_cache(data: &'a Dataset, kind: ScoreKind, cache: bool) -> Self {
        Self::make(data, kind, cache.then(default_cache_bytes))
    }

    /// A scorer whose cache holds at most `bytes` (`u64::MAX`: unbounded). Results are the
    /// same for any budget; a small one only recomputes more.
    pub fn with_cache_bytes(data: &'a Dataset, kind: ScoreKind, bytes: u64) -> Self {
        Self::make(data, kind, Some(bytes))
    }

    fn make(data: &'a Dataset, kind: ScoreKind, bytes: Option<u64>) -> Self {
        let shard_budget = bytes.map_or(0, |b| {
            usize::try_from(b / SHARDS as u64).unwrap_or(usize::MAX)
        });
        Scorer {
            data,
            kind,
            shared: Arc::new(Shared {
                shards: bytes.map(|_| (0..SHARDS).map(|_| Mutex::default()).collect()),
                shard_budget,
                hasher: foldhash::fast::FixedState::with_seed(0x5c0e_ca5e),
                hits: AtomicU64::new(0),
                misses: AtomicU64::new(0),
                computed: AtomicU64::new(0),
                bits: OnceLock::new(),
                moments: MomentCache::default(),
            }),
            to_base: None,
            gaussian: data.has_gaussian(),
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
            gaussian: data.has_gaussian(),
        }
    }

    /// A handle on this scorer's cache and counters, from which [`Scorer::with_handle`]
    /// makes more scorers later over a clone of the same data (a lazily built ensemble
    /// variant is held by its runs as data plus this handle: a scorer borrows its data, so
    /// it cannot be stored next to it). Only for a scorer that is not a view.
    pub fn handle(&self) -> CacheHandle {
        debug_assert!(
            self.to_base.is_none(),
            "a view's cache is keyed by its base"
        );
        CacheHandle(Arc::clone(&self.shared))
    }

    /// A scorer over `data` sharing the cache and counters of `handle` ([`Scorer::handle`]).
    /// `data` must hold the same rows and nodes as the data of the scorer the handle came
    /// from (a [`Dataset`] clone shares its columns): the cache is keyed by node indices.
    pub fn with_handle(data: &'a Dataset, kind: ScoreKind, handle: &CacheHandle) -> Self {
        Scorer {
            data,
            kind,
            shared: Arc::clone(&handle.0),
            to_base: None,
            gaussian: data.has_gaussian(),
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

    /// Computes a local score without touching the cache. Small families of hard data are
    /// counted with row bitsets ([`RowBits`]) once the scorer has computed a few hundred
    /// scores, others by a pass over the rows; both give the same table.
    pub fn compute(&self, child: usize, parents: &[usize]) -> f64 {
        if self.gaussian && touches_gaussian(self.data, child, parents) {
            return self.compute_gaussian(child, parents);
        }
        let sh = &*self.shared;
        let bits = if sh.computed.fetch_add(1, Ordering::Relaxed) >= BITS_AFTER {
            sh.bits
                .get_or_init(|| RowBits::new(self.data, self.to_base.as_deref()))
                .as_ref()
        } else {
            None
        };
        if let Some(bits) = bits {
            let mut ps = [0usize; PACKED_PARENTS];
            if parents.len() <= PACKED_PARENTS {
                for (x, &p) in ps.iter_mut().zip(parents) {
                    *x = self.base(p) as usize;
                }
                let base = self.base(child) as usize;
                let counted = BIT_SCRATCH.with(|cell| {
                    let (scratch, out) = &mut *cell.borrow_mut();
                    bits.count(base, &ps[..parents.len()], scratch, out)
                        .then(|| local_score(self.kind, out, self.data.rows() as f64))
                });
                if let Some(v) = counted {
                    return v;
                }
            }
        }
        let c = family_counts(self.data, child, parents);
        local_score(self.kind, &c, self.data.rows() as f64)
    }

    /// A family with a Gaussian node ([`crate::score::mixed`]). A discrete kind (a caller
    /// that skipped [`ScoreKind::check_data`]) scores it with its conditional Gaussian
    /// counterpart, K2 and BDeu with the conditional Gaussian BIC; invalid columns (which
    /// [`Dataset::set_gaussian`] refuses) would score `−∞`.
    fn compute_gaussian(&self, child: usize, parents: &[usize]) -> f64 {
        let kind = self
            .kind
            .for_gaussian()
            .and_then(gaussian_kind)
            .unwrap_or(GaussianScoreKind::Bic);
        mixed_local_score_cached(self.data, kind, child, parents, &self.shared.moments, |v| {
            self.base(v)
        })
        .map_or(f64::NEG_INFINITY, |l| l.score)
    }

    fn base(&self, v: usize) -> u32 {
        match &self.to_base {
            None => v as u32,
            Some(t) => t[v],
        }
    }

    /// The local score of `child` with the given parents (any order; sorted for the key).
    pub fn local(&self, child: usize, parents: &[usize]) -> f64 {
        self.local_with(child, parents, || self.compute(child, parents))
    }

    /// The cells of `child | parents` as row bitsets, for [`Scorer::local_adding`]; `None`
    /// before the scorer has its row bitsets, for soft data and for wide families.
    pub fn column(&self, child: usize, parents: &[usize]) -> Option<ColumnBits> {
        if self.gaussian && touches_gaussian(self.data, child, parents) {
            return None;
        }
        let bits = self.shared.bits.get()?.as_ref()?;
        let ps: Vec<usize> = parents.iter().map(|&p| self.base(p) as usize).collect();
        bits.column(self.base(child) as usize, &ps)
    }

    /// [`Scorer::local`] of `child | parents`, where `parents[pos]` is a candidate `i` added
    /// to a family whose other parents are the rest of `parents`: on a miss it is counted
    /// from that family's cells ([`Scorer::column`], built once into `col` by the first miss
    /// and shared by every candidate of the column), else as `local` counts. Same table
    /// layout, so the same bits as `local`.
    pub fn local_adding(
        &self,
        child: usize,
        parents: &[usize],
        pos: usize,
        col: &OnceLock<Option<ColumnBits>>,
    ) -> f64 {
        self.local_with(child, parents, || {
            if self.gaussian && touches_gaussian(self.data, child, parents) {
                return self.compute(child, parents);
            }
            let bits = self.shared.bits.get().and_then(Option::as_ref);
            let col = bits.and(
                col.get_or_init(|| {
                    let mut rest = parents.to_vec();
                    rest.remove(pos);
                    self.column(child, &rest)
                })
                .as_ref(),
            );
            if let (Some(bits), Some(col)) = (bits, col) {
                let i = self.base(parents[pos]) as usize;
                let v = BIT_SCRATCH.with(|cell| {
                    let (_, out) = &mut *cell.borrow_mut();
                    bits.count_adding(col, i, pos, out)
                        .then(|| local_score(self.kind, out, self.data.rows() as f64))
                });
                if let Some(v) = v {
                    self.shared.computed.fetch_add(1, Ordering::Relaxed);
                    return v;
                }
            }
            self.compute(child, parents)
        })
    }

    /// [`Scorer::local`] of `child | parents`, whose last parent is a candidate added to the
    /// family of the others: on a miss it is counted from that family's per-row cell
    /// numbers ([`RowIds`], built once into `ids` by the first miss and shared by every
    /// candidate), one pass over those numbers and the candidate's codes, for families too
    /// wide for row bitsets; else (soft or Gaussian data, tables wider than dense ones) as
    /// `local` counts. Same dense table as `local`'s, so the same bits.
    pub fn local_adding_rows(
        &self,
        child: usize,
        parents: &[usize],
        ids: &OnceLock<Option<RowIds>>,
    ) -> f64 {
        self.local_with(child, parents, || {
            let Some((&x, rest)) = parents.split_last() else {
                return self.compute(child, parents);
            };
            if self.gaussian && touches_gaussian(self.data, child, parents) {
                return self.compute(child, parents);
            }
            let ids = ids
                .get_or_init(|| RowIds::new(self.data, child, rest))
                .as_ref();
            if let Some(ids) = ids {
                let v = ROW_SCRATCH.with(|cell| {
                    let (counts, out) = &mut *cell.borrow_mut();
                    ids.count_adding(self.data, x, counts, out)
                        .then(|| local_score(self.kind, out, self.data.rows() as f64))
                });
                if let Some(v) = v {
                    self.shared.computed.fetch_add(1, Ordering::Relaxed);
                    return v;
                }
            }
            self.compute(child, parents)
        })
    }

    /// [`Scorer::local_adding`] of many candidates into one family: `out[k]` is
    /// [`Scorer::local`] of `child | rest` with `adds[k].0` inserted at position `adds[k].1`
    /// of `rest` (a candidate is neither `child` nor in `rest`; no two alike), the same bits.
    /// The misses are counted together from the cells of `child | rest` (built once into
    /// `col`, as `local_adding` builds them) by [`RowBits::count_adding_many`], one pass
    /// over the cells for the whole batch, instead of one pass per candidate; the hits,
    /// misses and cached entries are those of `local_adding` called for each candidate in
    /// turn. Families that do not fit the packed key, Gaussian data and batch counting
    /// switched off ([`set_batch_counting`]) go through `local_adding` one by one.
    pub fn local_adding_many(
        &self,
        child: usize,
        rest: &[usize],
        adds: &[(usize, usize)],
        col: &OnceLock<Option<ColumnBits>>,
        out: &mut [f64],
    ) {
        let sh = &*self.shared;
        let one_by_one = |out: &mut [f64]| {
            let mut t = Vec::with_capacity(rest.len() + 1);
            for (o, &(i, pos)) in out.iter_mut().zip(adds) {
                t.clear();
                t.extend_from_slice(&rest[..pos]);
                t.push(i);
                t.extend_from_slice(&rest[pos..]);
                *o = self.local_adding(child, &t, pos, col);
            }
        };
        let Some(shards) = sh.shards.as_ref() else {
            return one_by_one(out);
        };
        if !BATCH.load(Ordering::Relaxed)
            || self.gaussian
            || rest.len() + 1 > PACKED_PARENTS
            || adds.len() < 2
        {
            return one_by_one(out);
        }
        // The keys (base indices, sorted) and their hashes; a look-up per candidate.
        let c = self.base(child);
        let mut base = [0u32; PACKED_PARENTS];
        let mut misses: Vec<(usize, Packed, u64)> = Vec::new();
        for (k, &(i, _)) in adds.iter().enumerate() {
            let ps = &mut base[..rest.len() + 1];
            for (x, &p) in ps.iter_mut().zip(rest) {
                *x = self.base(p);
            }
            ps[rest.len()] = self.base(i);
            ps.sort_unstable();
            let Some(key) = Packed::new(c, ps) else {
                return one_by_one(out);
            };
            let hash = sh.hasher.hash_one(key);
            match self.lookup(shards, &key, hash) {
                Some(v) => out[k] = v,
                None => misses.push((k, key, hash)),
            }
        }
        if misses.is_empty() {
            return;
        }
        // The misses, counted from the column's cells in one pass where the scorer has its
        // row bitsets (as `local_adding` counts them), else one by one by `compute`.
        let bits = sh.bits.get().and_then(Option::as_ref);
        let column = bits.and(col.get_or_init(|| self.column(child, rest)).as_ref());
        let family = |k: usize| {
            let (i, pos) = adds[k];
            let mut t = Vec::with_capacity(rest.len() + 1);
            t.extend_from_slice(&rest[..pos]);
            t.push(i);
            t.extend_from_slice(&rest[pos..]);
            t
        };
        match (bits, column) {
            (Some(bits), Some(column)) => {
                let todo: Vec<(usize, usize)> = misses
                    .iter()
                    .map(|m| {
                        let (i, pos) = adds[m.0];
                        (self.base(i) as usize, pos)
                    })
                    .collect();
                BATCH_SCRATCH.with(|cell| {
                    let (outs, done) = &mut *cell.borrow_mut();
                    if outs.len() < todo.len() {
                        outs.resize_with(todo.len(), FamilyCounts::default);
                    }
                    done.clear();
                    done.resize(todo.len(), false);
                    bits.count_adding_many(column, &todo, &mut outs[..todo.len()], done);
                    let rows = self.data.rows() as f64;
                    for (m, (counts, &ok)) in misses.iter().zip(outs.iter().zip(done.iter())) {
                        out[m.0] = if ok {
                            sh.computed.fetch_add(1, Ordering::Relaxed);
                            local_score(self.kind, counts, rows)
                        } else {
                            f64::NAN
                        };
                    }
                });
                for m in &misses {
                    if out[m.0].is_nan() {
                        out[m.0] = self.compute(child, &family(m.0));
                    }
                }
            }
            // Too wide for the column: counted into `out` by the guard where it can be.
            (Some(_), None) if self.wide_misses(child, rest, adds, &misses, out) => {}
            _ => {
                for m in &misses {
                    out[m.0] = self.compute(child, &family(m.0));
                }
            }
        }
        for (k, key, hash) in misses {
            self.store(shards, key, hash, out[k]);
        }
    }

    /// [`Scorer::local_adding_many`]'s misses of a family too wide for the column's
    /// bitsets, counted in one batch of row passes ([`family_counts_adding_many`]) into
    /// `out`; `false` (nothing done) when that refuses them, there is only one or the
    /// switch ([`set_row_batch`]) is off.
    fn wide_misses(
        &self,
        child: usize,
        rest: &[usize],
        adds: &[(usize, usize)],
        misses: &[(usize, Packed, u64)],
        out: &mut [f64],
    ) -> bool {
        if !ROW_BATCH.load(Ordering::Relaxed) || misses.len() < 2 {
            return false;
        }
        let cands: Vec<usize> = misses.iter().map(|m| adds[m.0].0).collect();
        WIDE_SCRATCH.with(|cell| {
            let outs = &mut *cell.borrow_mut();
            if outs.len() < cands.len() {
                outs.resize_with(cands.len(), FamilyCounts::default);
            }
            if !family_counts_adding_many(self.data, child, rest, &cands, outs) {
                return false;
            }
            let rows = self.data.rows() as f64;
            for (m, counts) in misses.iter().zip(outs.iter()) {
                self.shared.computed.fetch_add(1, Ordering::Relaxed);
                out[m.0] = local_score(self.kind, counts, rows);
            }
            true
        })
    }

    /// The cached score of a packed key, counting a hit.
    fn lookup(&self, shards: &[Mutex<Shard>], key: &Packed, hash: u64) -> Option<f64> {
        let sh = &*self.shared;
        let h = |k: &Packed| sh.hasher.hash_one(k);
        let mut g = lock(&shards[shard_of(hash)]);
        let others = g.long.bytes();
        let v = g.packed.get(hash, key, sh.shard_budget, others, h);
        if v.is_some() {
            sh.hits.fetch_add(1, Ordering::Relaxed);
        }
        v
    }

    /// Stores a computed packed key (unless another thread stored it meanwhile), counting
    /// the miss, as [`Scorer::cached`] does after its computation.
    fn store(&self, shards: &[Mutex<Shard>], key: Packed, hash: u64, v: f64) {
        let sh = &*self.shared;
        let h = |k: &Packed| sh.hasher.hash_one(k);
        let mut g = lock(&shards[shard_of(hash)]);
        let others = g.long.bytes();
        if g.packed
            .get(hash, &key, sh.shard_budget, others, h)
            .is_none()
        {
            g.packed.insert(hash, key, v, sh.shard_budget, others, h);
        }
        sh.misses.fetch_add(1, Ordering::Relaxed);
    }

    /// The cache look-up of `child | parents`, with `compute` on a miss.
    fn local_with(&self, child: usize, parents: &[usize], compute: impl FnOnce() -> f64) -> f64 {
        let sh = &*self.shared;
        let Some(shards) = &sh.shards else {
            sh.misses.fetch_add(1, Ordering::Relaxed);
            return compute();
        };
        let mut buf = [0u32; PACKED_PARENTS];
        let mut long: Vec<u32>;
        let ps: &mut [u32] = if parents.len() <= PACKED_PARENTS {
            let b = &mut buf[..parents.len()];
            for (x, &p) in b.iter_mut().zip(parents) {
                *x = self.base(p);
            }
            b
        } else {
            long = parents.iter().map(|&p| self.base(p)).collect();
            &mut long[..]
        };
        ps.sort_unstable();
        let c = self.base(child);
        match Packed::new(c, ps) {
            Some(key) => self.cached(shards, key, |s| (&mut s.packed, s.long.bytes()), compute),
            None => {
                let key = Long(c, ps.to_vec().into_boxed_slice());
                self.cached(shards, key, |s| (&mut s.long, s.packed.bytes()), compute)
            }
        }
    }

    /// Looks `key` up in the map `pick` selects from its shard (with the bytes of the
    /// shard's other map, which count against the same budget), or computes it outside the
    /// lock and stores it, counting the hit or the miss.
    fn cached<K: Keyed>(
        &self,
        shards: &[Mutex<Shard>],
        key: K,
        pick: fn(&mut Shard) -> (&mut Generations<K>, usize),
        compute: impl FnOnce() -> f64,
    ) -> f64 {
        let sh = &*self.shared;
        let budget = sh.shard_budget;
        let hash = sh.hasher.hash_one(&key);
        let shard = &shards[shard_of(hash)];
        let h = |k: &K| sh.hasher.hash_one(k);
        {
            let mut g = lock(shard);
            let (map, others) = pick(&mut g);
            if let Some(v) = map.get(hash, &key, budget, others, h) {
                sh.hits.fetch_add(1, Ordering::Relaxed);
                return v;
            }
        }
        let v = compute();
        let mut g = lock(shard);
        let (map, others) = pick(&mut g);
        if map.get(hash, &key, budget, others, h).is_none() {
            map.insert(hash, key, v, budget, others, h);
        }
        sh.misses.fetch_add(1, Ordering::Relaxed);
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

    /// Hits and misses so far, and the cache's size now.
    pub fn stats(&self) -> CacheStats {
        self.shared.stats()
    }
}

impl CacheHandle {
    /// The statistics of the cache ([`Scorer::stats`] of every scorer sharing it).
    pub fn stats(&self) -> CacheStats {
        self.0.stats()
    }
}

impl Shared {
    /// The counters and the tables' sizes.
    fn stats(&self) -> CacheStats {
        let mut st = CacheStats {
            hits: self.hits.load(Ordering::Relaxed),
            misses: self.misses.load(Ordering::Relaxed),
            ..CacheStats::default()
        };
        for shard in self.shards.iter().flatten() {
            let g = lock(shard);
            st.entries += (g.packed.len() + g.long.len()) as u64;
            st.bytes += (g.packed.bytes() + g.long.bytes()) as u64;
            st.evicted += g.packed.evicted() + g.long.evicted();
        }
        st
    }
}

/// The shard of a key's hash: middle bits, since the tables use the low bits for the
/// bucket and the top seven as tags.
fn shard_of(hash: u64) -> usize {
    (hash >> 32) as usize % SHARDS
}

fn lock(shard: &Mutex<Shard>) -> std::sync::MutexGuard<'_, Shard> {
    shard.lock().unwrap_or_else(|e| e.into_inner())
}

#[cfg(test)]
pub(crate) mod tests {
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
        let st = s.stats();
        assert_eq!((st.hits, st.misses, st.entries), (1, 1, 1));
        assert!(st.bytes > 0);
        let off = Scorer::with_cache(&d, ScoreKind::Bic, false);
        assert_eq!(off.local(0, &[1, 2]), a);
    }

    /// Random codes: `n` rows of `k` columns of 3 states, each column a noisy copy of an
    /// earlier one so that hill climbing finds structure.
    pub(crate) fn chain_data(n: usize, k: usize) -> Dataset {
        let mut x: u64 = 7;
        let mut next = || {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (x >> 33) as usize
        };
        let mut cols: Vec<Vec<usize>> = Vec::new();
        for c in 0..k {
            let col = (0..n)
                .map(|i| {
                    if c > 0 && next() % 4 != 0 {
                        cols[next() % c][i]
                    } else {
                        next() % 3
                    }
                })
                .collect();
            cols.push(col);
        }
        Dataset::new(
            (0..k).map(|c| format!("X{c}")).collect(),
            vec![vec!["a".into(), "b".into(), "c".into()]; k],
            cols,
        )
        .unwrap()
    }

    /// `local_adding` (counted from a column's shared cells) gives `local`'s bits, before
    /// and after the scorer has its row bitsets, through a view in another node order too.
    #[test]
    fn adding_to_a_column_gives_the_same_bits_as_local() {
        let d = chain_data(3000, 12);
        let plain = Scorer::with_cache(&d, ScoreKind::Bic, false);
        let s = Scorer::new(&d, ScoreKind::Bic);
        let order: Vec<usize> = (0..12).rev().collect();
        let dv = d.select_nodes(&order);
        let view = s.view(&dv, &order);
        for round in 0..3 {
            for child in 0..12 {
                let parents: Vec<usize> = (0..12)
                    .filter(|&p| p != child && (p * 7 + child + round) % 5 == 0)
                    .take(3)
                    .collect();
                let cells = OnceLock::new();
                let vcells = OnceLock::new();
                for i in (0..12).filter(|i| *i != child && !parents.contains(i)) {
                    let pos = parents.partition_point(|&p| p < i);
                    let mut t = parents.clone();
                    t.insert(pos, i);
                    let want = plain.local(child, &t).to_bits();
                    assert_eq!(s.local_adding(child, &t, pos, &cells).to_bits(), want);
                    // The same family through the view (its node v is node order[v]).
                    let inv = |v: usize| order.iter().position(|&o| o == v).unwrap();
                    let vt: Vec<usize> = t.iter().map(|&p| inv(p)).collect();
                    let vpos = vt.iter().position(|&p| p == inv(i)).unwrap();
                    let got = view.local_adding(inv(child), &vt, vpos, &vcells);
                    assert_eq!(got.to_bits(), plain.local(child, &t).to_bits());
                }
            }
        }
        assert!(
            s.shared.bits.get().is_some_and(Option::is_some),
            "bitsets were built"
        );
    }

    /// `local_adding_many` gives `local`'s bits for every candidate, wherever it falls in
    /// the family and through a view, before and after the row bitsets exist, with the
    /// hits, misses and entries of `local_adding` one by one; batch counting off too.
    /// Families too wide for a column's bitsets are counted in one batch of row passes
    /// ([`family_counts_adding_many`]): the same bits as `local` and as one by one, the same
    /// cache counts; a batch of one and the switch off go one by one.
    #[test]
    fn wide_batched_additions_give_the_same_bits_as_local() {
        let card = [4, 3, 4, 3, 4, 3, 2, 3, 4, 2, 3, 4];
        let d = crate::score::counts::tests::random_data(5000, &card, 41);
        let plain = Scorer::with_cache(&d, ScoreKind::Bic, false);
        for on in [true, false] {
            set_row_batch(on);
            let sc = Scorer::new(&d, ScoreKind::Bic);
            // Past the row bitsets' threshold, so the scorer has them.
            for c in 0..card.len() {
                for p in 0..card.len() {
                    for q in 0..3 {
                        sc.local(c, &[p, (p + q + 1) % card.len()]);
                    }
                }
            }
            assert!(sc.shared.bits.get().is_some_and(Option::is_some));
            for (child, rest) in [
                (0usize, vec![1, 2, 3, 4, 5]),
                (2, vec![8, 0, 4, 1]),
                (6, vec![5]),
            ] {
                let col = OnceLock::new();
                let adds: Vec<(usize, usize)> = (0..card.len())
                    .filter(|i| *i != child && !rest.contains(i))
                    .map(|i| (i, i % (rest.len() + 1)))
                    .collect();
                let before = sc.stats();
                let mut out = vec![0.0; adds.len()];
                sc.local_adding_many(child, &rest, &adds, &col, &mut out);
                let after = sc.stats();
                let looked = |s: &CacheStats| s.hits + s.misses;
                assert_eq!(looked(&after) - looked(&before), adds.len() as u64);
                for (&(i, pos), got) in adds.iter().zip(&out) {
                    let mut t = rest.clone();
                    t.insert(pos, i);
                    assert_eq!(
                        got.to_bits(),
                        plain.local(child, &t).to_bits(),
                        "{child} | {t:?}"
                    );
                }
                // The wide ones had no column.
                assert_eq!(col.get().is_some_and(Option::is_some), rest.len() == 1);
            }
        }
        set_row_batch(true);
    }

    #[test]
    fn batched_additions_give_the_same_bits_and_counts_as_one_by_one() {
        let d = chain_data(3000, 14);
        let plain = Scorer::with_cache(&d, ScoreKind::Bic, false);
        let order: Vec<usize> = (0..14).rev().collect();
        let dv = d.select_nodes(&order);
        let inv = |v: usize| order.iter().position(|&o| o == v).unwrap();
        let batched = Scorer::new(&d, ScoreKind::Bic);
        let single = Scorer::new(&d, ScoreKind::Bic);
        let bview = batched.view(&dv, &order);
        let mut view_hits = 0;
        for round in 0..4 {
            for child in 0..14 {
                // Unsorted parents (BOSS's path order) in some rounds.
                let mut rest: Vec<usize> = (0..14)
                    .filter(|&p| p != child && (p * 5 + child + round) % 6 == 0)
                    .take(3)
                    .collect();
                if round % 2 == 1 {
                    rest.reverse();
                }
                let adds: Vec<(usize, usize)> = (0..14)
                    .filter(|i| *i != child && !rest.contains(i))
                    .map(|i| (i, (i + round) % (rest.len() + 1)))
                    .collect();
                let mut out = vec![0.0; adds.len()];
                let (cells, one_cells) = (OnceLock::new(), OnceLock::new());
                batched.local_adding_many(child, &rest, &adds, &cells, &mut out);
                for (&(i, pos), got) in adds.iter().zip(&out) {
                    let mut t = rest.clone();
                    t.insert(pos, i);
                    assert_eq!(
                        got.to_bits(),
                        plain.local(child, &t).to_bits(),
                        "{child} | {t:?}"
                    );
                    let one = single.local_adding(child, &t, pos, &one_cells);
                    assert_eq!(one.to_bits(), got.to_bits());
                }
                let (a, b) = (batched.stats(), single.stats());
                assert_eq!(
                    (a.hits - view_hits, a.misses, a.entries),
                    (b.hits, b.misses, b.entries)
                );
                // The same families through the view: all hits now.
                let vrest: Vec<usize> = rest.iter().map(|&p| inv(p)).collect();
                let vadds: Vec<(usize, usize)> = adds.iter().map(|&(i, p)| (inv(i), p)).collect();
                let mut vout = vec![0.0; adds.len()];
                let before = batched.stats().hits;
                bview.local_adding_many(inv(child), &vrest, &vadds, &OnceLock::new(), &mut vout);
                assert_eq!(vout, out);
                assert_eq!(batched.stats().hits - before, adds.len() as u64);
                view_hits += adds.len() as u64;
            }
        }
        assert!(batched.shared.bits.get().is_some_and(Option::is_some));
        // Batch counting off: one by one, the same bits.
        set_batch_counting(false);
        let off = Scorer::new(&d, ScoreKind::Bic);
        let adds: Vec<(usize, usize)> = (1..14).map(|i| (i, 0)).collect();
        let mut out = vec![0.0; adds.len()];
        off.local_adding_many(0, &[], &adds, &OnceLock::new(), &mut out);
        set_batch_counting(true);
        for (&(i, _), got) in adds.iter().zip(&out) {
            assert_eq!(got.to_bits(), plain.local(0, &[i]).to_bits());
        }
    }

    #[test]
    fn a_bounded_cache_gives_the_same_bits_and_stays_within_its_bound() {
        let d = chain_data(500, 24);
        let bound: u64 = 64 << 10;
        let small = Scorer::with_cache_bytes(&d, ScoreKind::Bic, bound);
        let big = Scorer::with_cache_bytes(&d, ScoreKind::Bic, u64::MAX);
        // Every family of up to two parents, twice over, in an order that revisits.
        for round in 0..2 {
            for c in 0..24 {
                for a in 0..24 {
                    for b in [None, Some((a + 5 + round) % 24)] {
                        let ps: Vec<usize> = std::iter::once(a).chain(b).collect();
                        let want = big.local(c, &ps).to_bits();
                        assert_eq!(small.local(c, &ps).to_bits(), want, "{c} | {ps:?}");
                        assert!(small.stats().bytes <= bound);
                    }
                }
            }
        }
        let (s, b) = (small.stats(), big.stats());
        assert!(s.evicted > 0 && s.bytes <= bound, "{s:?}");
        assert_eq!(b.evicted, 0);
        assert!(b.bytes > bound, "the bound must bite: {b:?}");
        assert!(s.misses > b.misses, "evicted families are recomputed");
        // (A whole search through a bounded cache: `learn::hill_climb`'s tests.)
        // Long keys (more than 7 parents) count against the same bound.
        let ps: Vec<usize> = (1..10).collect();
        assert_eq!(small.local(0, &ps).to_bits(), big.local(0, &ps).to_bits());
        assert_eq!(small.local(0, &ps).to_bits(), big.local(0, &ps).to_bits());
        assert!(small.stats().bytes <= bound);
    }
}
