//! Contingency counting: the hot loop of every score.
//!
//! A family (child, parents) is counted column at a time: a scratch buffer of per-row table
//! indices is filled from the child's code slice and then advanced by each parent's codes
//! times its stride, so the per-row work is a multiply-add per column with no allocation and
//! no hashing. Small tables are dense arrays; when the table would be much larger than the
//! data (many parents or many states), rows are keyed and sorted instead, keeping only the
//! configurations that occur. Soft (fractional) members multiply their weights into the
//! counts (ARCHITECTURE.md, "Invariants").
//!
//! Index layout (dense): `table[config * r + state]`, where `config` is the mixed-radix number
//! of the parent states in the order given, the *first* parent varying fastest.

use crate::data::dataset::{Codes, Dataset};

/// Counts of one family: for every listed parent configuration, the `r` child-state counts.
///
/// Rows are held one of two ways. Dense rows (`table`, `r` counts each) for every table
/// whose rows fit in about the size of the data; for a wide family (a child of many states,
/// where the observed configurations times `r` would pass that) only the non-zero cells of
/// each observed configuration (`cells`, `(state, count)` in state order, row `j` ending at
/// `ends[j]`), so memory stays proportional to the rows of data whatever the cardinalities.
/// Every score skips zero cells, so both give the same bits.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FamilyCounts {
    /// Number of child states.
    pub r: usize,
    /// Declared parent configurations (product of parent cardinalities), as f64 since it may
    /// exceed any integer type for wide families.
    pub q: f64,
    /// Rows of `r` counts. Dense tables hold all `q` rows; sparse ones only observed rows.
    /// Empty when the rows are in `cells`.
    pub table: Vec<f64>,
    /// Non-zero cells `(child state, count)` of the observed rows of a wide family.
    pub cells: Vec<(u32, f64)>,
    /// End of each row in `cells` (empty for dense rows).
    pub ends: Vec<usize>,
}

/// One parent configuration's child-state counts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Row<'a> {
    /// All `r` counts.
    Dense(&'a [f64]),
    /// The non-zero `(state, count)` cells, in state order.
    Sparse(&'a [(u32, f64)]),
}

impl<'a> Row<'a> {
    /// The row's total, added in state order (zeros change no bit, so both forms agree).
    pub fn sum(&self) -> f64 {
        match self {
            Row::Dense(v) => v.iter().sum(),
            Row::Sparse(c) => c.iter().map(|&(_, x)| x).sum(),
        }
    }

    /// The non-zero cells as (state, count), in state order.
    pub fn nonzero(&self) -> impl Iterator<Item = (usize, f64)> + 'a {
        let (dense, sparse): (&'a [f64], &'a [(u32, f64)]) = match *self {
            Row::Dense(v) => (v, &[]),
            Row::Sparse(c) => (&[], c),
        };
        dense
            .iter()
            .enumerate()
            .filter(|(_, &x)| x != 0.0)
            .map(|(k, &x)| (k, x))
            .chain(sparse.iter().map(|&(k, x)| (k as usize, x)))
    }

    /// The `r` counts, zeros included.
    pub fn to_dense(&self, r: usize) -> Vec<f64> {
        let mut v = vec![0.0; r];
        for (k, x) in self.nonzero() {
            v[k] = x;
        }
        v
    }
}

impl FamilyCounts {
    /// Iterates over the rows (parent configurations).
    pub fn rows(&self) -> impl Iterator<Item = Row<'_>> {
        let dense = if self.ends.is_empty() {
            &self.table[..]
        } else {
            &[]
        };
        let starts = std::iter::once(0).chain(self.ends.iter().copied());
        dense.chunks_exact(self.r.max(1)).map(Row::Dense).chain(
            starts
                .zip(self.ends.iter().copied())
                .map(|(a, b)| Row::Sparse(&self.cells[a..b])),
        )
    }

    /// Total count.
    pub fn total(&self) -> f64 {
        self.table.iter().sum::<f64>() + self.cells.iter().map(|&(_, x)| x).sum::<f64>()
    }

    /// Emits the rows of sorted `(key, count)` runs (`key = config * r + state`) densely, or
    /// as non-zero cells when the observed rows times `r` would pass `max_cells`.
    fn emit_sorted(&mut self, keyed: impl Iterator<Item = (u64, f64)> + Clone, max_cells: usize) {
        let r = self.r.max(1) as u64;
        let mut configs = 0usize;
        let mut last = None;
        for (k, _) in keyed.clone() {
            if last != Some(k / r) {
                configs += 1;
                last = Some(k / r);
            }
        }
        let wide = configs.saturating_mul(r as usize) > max_cells;
        let mut last_cfg = None;
        let mut last_key = None;
        for (k, w) in keyed {
            let cfg = k / r;
            if last_cfg != Some(cfg) {
                if wide {
                    if last_cfg.is_some() {
                        self.ends.push(self.cells.len());
                    }
                } else {
                    let base = self.table.len();
                    self.table.resize(base + r as usize, 0.0);
                }
                last_cfg = Some(cfg);
            }
            let state = (k % r) as usize;
            if wide {
                if last_key == Some(k) {
                    if let Some(c) = self.cells.last_mut() {
                        c.1 += w;
                    }
                } else {
                    self.cells.push((state as u32, w));
                }
            } else {
                let base = self.table.len() - r as usize;
                self.table[base + state] += w;
            }
            last_key = Some(k);
        }
        if wide && last_cfg.is_some() {
            self.ends.push(self.cells.len());
        }
    }
}

/// Dense tables up to this many cells are always used.
const DENSE_ALWAYS: usize = 1 << 16;
/// Above [`DENSE_ALWAYS`], dense tables are used while they have at most this many cells per row
/// of data; beyond that the sort-based path is cheaper.
const DENSE_PER_ROW: usize = 4;

/// Reusable scratch buffers for counting (one per thread).
#[derive(Debug, Default)]
pub struct Counter {
    idx: Vec<u64>,
    dense: Vec<u32>,
    soft_off: Vec<u64>,
    soft_w: Vec<f64>,
    soft_next_off: Vec<u64>,
    soft_next_w: Vec<f64>,
}

/// Rows keyed at once by the dense path: its key buffer stays this small whatever the row
/// count (issue 29 §2: a key per row per thread was 8 bytes a row of every counting thread).
const ROW_BLOCK: usize = 1 << 16;

/// Adds `codes[start + k] · stride` to `idx[k]` for every `k`.
fn add_scaled(idx: &mut [u64], codes: &Codes, start: usize, stride: u64) {
    match codes {
        Codes::U8(c) => {
            for (i, &x) in idx.iter_mut().zip(&c[start..]) {
                *i += x as u64 * stride;
            }
        }
        Codes::U16(c) => {
            for (i, &x) in idx.iter_mut().zip(&c[start..]) {
                *i += x as u64 * stride;
            }
        }
    }
}

impl Counter {
    /// A counter with empty buffers.
    pub fn new() -> Self {
        Self::default()
    }

    /// Counts the family `child | parents` of `data` into `out`.
    pub fn family(
        &mut self,
        data: &Dataset,
        child: usize,
        parents: &[usize],
        out: &mut FamilyCounts,
    ) {
        let r = data.cardinality(child);
        let q: f64 = parents
            .iter()
            .map(|&p| data.cardinality(p) as f64)
            .product();
        out.r = r;
        out.q = q;
        out.table.clear();
        out.cells.clear();
        out.ends.clear();
        let soft_members = std::iter::once(child)
            .chain(parents.iter().copied())
            .any(|v| data.soft(v).is_some());
        let cells = q * r as f64;
        let n = data.rows();
        let dense = cells <= DENSE_ALWAYS as f64 || cells <= (DENSE_PER_ROW * n) as f64;
        if soft_members {
            self.soft(data, child, parents, dense, out);
        } else if dense {
            self.hard_dense(data, child, parents, cells as usize, out);
        } else {
            self.hard_sparse(data, child, parents, out);
        }
    }

    fn hard_dense(
        &mut self,
        data: &Dataset,
        child: usize,
        parents: &[usize],
        cells: usize,
        out: &mut FamilyCounts,
    ) {
        if self.fused_dense(data, child, parents, cells, out) {
            return;
        }
        let n = data.rows();
        let r = data.cardinality(child);
        self.dense.clear();
        self.dense.resize(cells, 0);
        // Block by block of rows: the counts are integers, so the order does not matter.
        for start in (0..n).step_by(ROW_BLOCK) {
            self.idx.clear();
            self.idx.resize(ROW_BLOCK.min(n - start), 0);
            add_scaled(&mut self.idx, data.codes(child), start, 1);
            let mut stride = r as u64;
            for &p in parents {
                add_scaled(&mut self.idx, data.codes(p), start, stride);
                stride *= data.cardinality(p) as u64;
            }
            for &i in &self.idx {
                self.dense[i as usize] += 1;
            }
        }
        out.table.extend(self.dense.iter().map(|&c| c as f64));
    }

    /// Families of up to [`FUSED_MAX_MEMBERS`] `u8` columns whose table fits in `u32` keys:
    /// one pass over the rows computes each row's cell from all member columns at once and
    /// increments it, with no key buffer between columns. Small tables are counted into
    /// [`LANES`] interleaved copies (row `i` into copy `i % LANES`), so that runs of rows
    /// hitting the same cell do not wait on each other's increments; the copies are summed
    /// at the end. Returns `false` (nothing done) for families it does not handle. The
    /// counts are integers, so the result is identical to the general path's.
    fn fused_dense(
        &mut self,
        data: &Dataset,
        child: usize,
        parents: &[usize],
        cells: usize,
        out: &mut FamilyCounts,
    ) -> bool {
        if parents.len() + 1 > FUSED_MAX_MEMBERS || cells > u32::MAX as usize {
            return false;
        }
        let mut cols: [&[u8]; FUSED_MAX_MEMBERS] = [&[]; FUSED_MAX_MEMBERS];
        let mut strides = [0u32; FUSED_MAX_MEMBERS];
        let mut stride = 1u32;
        for (k, &m) in std::iter::once(&child).chain(parents).enumerate() {
            let Codes::U8(c) = data.codes(m) else {
                return false;
            };
            cols[k] = c;
            strides[k] = stride;
            stride = stride.saturating_mul(data.cardinality(m) as u32);
        }
        let lanes = if cells <= LANE_CELLS { LANES } else { 1 };
        self.dense.clear();
        self.dense.resize(cells * lanes, 0);
        let t = &mut self.dense[..];
        let n = data.rows();
        match parents.len() {
            0 => count_rows(t, cells, lanes, n, |i| cols[0][i] as u32),
            1 => count_rows(t, cells, lanes, n, |i| {
                cols[0][i] as u32 + strides[1] * cols[1][i] as u32
            }),
            2 => count_rows(t, cells, lanes, n, |i| {
                cols[0][i] as u32 + strides[1] * cols[1][i] as u32 + strides[2] * cols[2][i] as u32
            }),
            _ => count_rows(t, cells, lanes, n, |i| {
                cols[0][i] as u32
                    + strides[1] * cols[1][i] as u32
                    + strides[2] * cols[2][i] as u32
                    + strides[3] * cols[3][i] as u32
            }),
        }
        let (first, rest) = self.dense.split_at(cells);
        out.table.extend(first.iter().enumerate().map(|(c, &x)| {
            let more: u32 = rest.chunks_exact(cells).map(|l| l[c]).sum();
            (x + more) as f64
        }));
        true
    }

    /// Keys every row by its family configuration, sorts, and emits one row of `r` counts per
    /// observed parent configuration. Keys that would overflow 64 bits are compacted to ranks
    /// between columns, so any number of parents works.
    fn hard_sparse(
        &mut self,
        data: &Dataset,
        child: usize,
        parents: &[usize],
        out: &mut FamilyCounts,
    ) {
        let n = data.rows();
        let r = data.cardinality(child) as u64;
        self.idx.clear();
        self.idx.resize(n, 0);
        let mut radix: u64 = 1;
        for &p in parents.iter().rev() {
            let rp = data.cardinality(p) as u64;
            if radix
                .checked_mul(rp)
                .and_then(|x| x.checked_mul(r))
                .is_none()
            {
                radix = compact(&mut self.idx);
            }
            add_scaled(&mut self.idx, data.codes(p), 0, radix);
            radix *= rp;
        }
        // Parent key in idx; append the child as the fastest digit.
        if radix.checked_mul(r).is_none() {
            compact(&mut self.idx);
        }
        for (i, k) in self.idx.iter_mut().enumerate() {
            *k = *k * r + data.codes(child).get(i) as u64;
        }
        self.idx.sort_unstable();
        let max_cells = DENSE_ALWAYS.max(DENSE_PER_ROW * n);
        out.emit_sorted(self.idx.iter().map(|&k| (k, 1.0)), max_cells);
        // A key per row is not kept in the thread's counter between families (the dense
        // path needs a block's worth).
        if self.idx.capacity() > ROW_BLOCK {
            self.idx = Vec::new();
        }
    }

    fn soft(
        &mut self,
        data: &Dataset,
        child: usize,
        parents: &[usize],
        dense: bool,
        out: &mut FamilyCounts,
    ) {
        let n = data.rows();
        let members: Vec<usize> = std::iter::once(child)
            .chain(parents.iter().copied())
            .collect();
        let mut strides = Vec::with_capacity(members.len());
        let mut s: u64 = 1;
        for &m in &members {
            strides.push(s);
            s = s.saturating_mul(data.cardinality(m) as u64);
        }
        // Soft weights are multiplied in the order of the members' names, not their
        // positions, so that a fractional count has the same bits whatever the column order
        // of the file (ARCHITECTURE.md, "Determinism and column-order invariance").
        let mut mult: Vec<usize> = (0..members.len()).collect();
        mult.sort_by(|&a, &b| data.name(members[a]).cmp(data.name(members[b])));
        // Dense accumulation when small; else a sorted (key, weight) list.
        let mut dense_table: Vec<f64> = if dense {
            vec![0.0; s as usize]
        } else {
            Vec::new()
        };
        let mut pairs: Vec<(u64, f64)> = Vec::new();
        for row in 0..n {
            let mut base = 0u64;
            for (k, &m) in members.iter().enumerate() {
                if data.soft(m).is_none() {
                    base += data.codes(m).get(row) as u64 * strides[k];
                }
            }
            self.soft_off.clear();
            self.soft_w.clear();
            self.soft_off.push(base);
            self.soft_w.push(1.0);
            for &k in &mult {
                let m = members[k];
                if let Some(w) = data.soft(m) {
                    self.soft_next_off.clear();
                    self.soft_next_w.clear();
                    let wrow = w.row(row);
                    for (o, ww) in self.soft_off.iter().zip(&self.soft_w) {
                        for (st, &x) in wrow.iter().enumerate() {
                            if x > 0.0 {
                                self.soft_next_off.push(o + st as u64 * strides[k]);
                                self.soft_next_w.push(ww * x);
                            }
                        }
                    }
                    std::mem::swap(&mut self.soft_off, &mut self.soft_next_off);
                    std::mem::swap(&mut self.soft_w, &mut self.soft_next_w);
                }
            }
            for (o, w) in self.soft_off.iter().zip(&self.soft_w) {
                if dense {
                    dense_table[*o as usize] += w;
                } else {
                    pairs.push((*o, *w));
                }
            }
        }
        if dense {
            out.table = dense_table;
            return;
        }
        // Sparse: the child is the fastest digit (stride 1), so key / r is the parent config.
        // Stable: the weights of one cell are added in row order, as in the dense path.
        pairs.sort_by_key(|p| p.0);
        let max_cells = DENSE_ALWAYS.max(DENSE_PER_ROW * n);
        out.emit_sorted(pairs.iter().copied(), max_cells);
    }
}

/// A note when the data's two nodes with the most states make a family table that dense
/// counting would not take (more than `DENSE_ALWAYS` cells and more than `DENSE_PER_ROW`
/// per data row): such families are counted sparsely, in memory proportional to the rows,
/// which is slower. `None` when every pair fits a dense table. Ties in state counts go by
/// name, so the note does not depend on the column order.
pub fn sparse_counting_note(data: &Dataset) -> Option<String> {
    let mut by_states: Vec<usize> = (0..data.n()).collect();
    by_states.sort_by(|&a, &b| {
        data.cardinality(b)
            .cmp(&data.cardinality(a))
            .then_with(|| data.name(a).cmp(data.name(b)))
    });
    match by_states[..] {
        [a, b, ..] => sparse_note_for(data, a, b),
        _ => None,
    }
}

fn sparse_note_for(data: &Dataset, a: usize, b: usize) -> Option<String> {
    let cells = data.cardinality(a) as f64 * data.cardinality(b) as f64;
    let n = data.rows();
    if cells <= DENSE_ALWAYS as f64 || cells <= (DENSE_PER_ROW * n) as f64 {
        return None;
    }
    Some(format!(
        "'{}' ({} states) and '{}' ({} states): a family holding both has {} cells, more than \
         {DENSE_PER_ROW} per data row ({n} rows), so such families are counted sparsely (only \
         the configurations that occur; memory in proportion to the rows, but slower)",
        data.name(a),
        data.cardinality(a),
        data.name(b),
        data.cardinality(b),
        cells
    ))
}

/// Most members (child + parents) [`Counter::fused_dense`] counts in one pass.
const FUSED_MAX_MEMBERS: usize = 4;
/// Interleaved copies of a small table in [`Counter::fused_dense`].
const LANES: usize = 4;
/// Tables up to this many cells get [`LANES`] copies (4 × 2 048 × 4 bytes stay in L1).
const LANE_CELLS: usize = 2048;

/// Increments `t[lane * cells + cell(i)]` for every row `i < n`, row `i` in lane
/// `i % lanes`. `cell` must return a value below `cells` (the table's bound check panics
/// otherwise: a code above its node's cardinality would be a broken `Dataset` invariant).
#[inline(always)]
fn count_rows(t: &mut [u32], cells: usize, lanes: usize, n: usize, cell: impl Fn(usize) -> u32) {
    if lanes == LANES {
        let (t0, rest) = t.split_at_mut(cells);
        let (t1, rest) = rest.split_at_mut(cells);
        let (t2, t3) = rest.split_at_mut(cells);
        let mut i = 0;
        while i + LANES <= n {
            t0[cell(i) as usize] += 1;
            t1[cell(i + 1) as usize] += 1;
            t2[cell(i + 2) as usize] += 1;
            t3[cell(i + 3) as usize] += 1;
            i += LANES;
        }
        while i < n {
            t0[cell(i) as usize] += 1;
            i += 1;
        }
    } else {
        for i in 0..n {
            t[cell(i) as usize] += 1;
        }
    }
}

/// Replaces keys by their dense ranks (order preserving); returns the number of distinct keys.
fn compact(keys: &mut [u64]) -> u64 {
    let mut sorted: Vec<u64> = keys.to_vec();
    sorted.sort_unstable();
    sorted.dedup();
    for k in keys.iter_mut() {
        // `sorted` holds every key, so the count of smaller ones is the key's rank.
        *k = sorted.partition_point(|x| x < k) as u64;
    }
    sorted.len().max(1) as u64
}

thread_local! {
    static COUNTER: std::cell::RefCell<Counter> = std::cell::RefCell::new(Counter::new());
}

/// Counts a family with this thread's scratch buffers.
pub fn family_counts(data: &Dataset, child: usize, parents: &[usize]) -> FamilyCounts {
    let mut out = FamilyCounts::default();
    COUNTER.with(|c| c.borrow_mut().family(data, child, parents, &mut out));
    out
}

/// Most parent configurations of `rest` that [`family_counts_adding_many`] indexes.
const ADDING_CONFIGS: usize = 1 << 20;

/// Most cells of one table [`family_counts_adding_many`] fills.
const ADDING_CELLS: usize = 1 << 16;

thread_local! {
    /// [`family_counts_adding_many`]'s per-row keys, configuration ids and table, reused.
    static ADDING: std::cell::RefCell<(Vec<u32>, Vec<u32>, Vec<u32>)> = Default::default();
}

/// The families `child | rest ∪ {w}` of several candidates `w` (`adds`; none is `child` or
/// in `rest`) of hard `u8` data, counted in one pass over the rows per candidate: each row's
/// cell of `child | rest` is found once for the whole batch (the configurations of `rest`
/// that occur numbered densely), then each candidate's pass adds its state. `outs[k]` gets
/// the family of `adds[k]`, with `r` and `q` as [`family_counts`] gives them and the same
/// rows (one per observed configuration of `rest` and state of `w`, child states in order;
/// rows of other configurations are empty), so every score of it has the same bits as of
/// [`family_counts`]'s table: the scores skip empty rows and add the rows order-free
/// (the local scores do). `false` (nothing done) for soft data, columns
/// that are not `u8`, more than 2²⁰ configurations of `rest` or tables of more than 2¹⁶
/// cells; the caller then counts them one by one.
pub fn family_counts_adding_many(
    data: &Dataset,
    child: usize,
    rest: &[usize],
    adds: &[usize],
    outs: &mut [FamilyCounts],
) -> bool {
    if data.has_soft() || outs.len() < adds.len() {
        return false;
    }
    let u8_codes = |v: usize| match data.codes(v) {
        Codes::U8(c) => Some(&c[..]),
        Codes::U16(_) => None,
    };
    let Some(cc) = u8_codes(child) else {
        return false;
    };
    let mut cols = Vec::with_capacity(rest.len());
    let mut q_rest = 1usize;
    for &p in rest {
        let Some(c) = u8_codes(p) else {
            return false;
        };
        cols.push((c, q_rest as u32));
        q_rest = q_rest.saturating_mul(data.cardinality(p));
        if q_rest > ADDING_CONFIGS {
            return false;
        }
    }
    let mut cands = Vec::with_capacity(adds.len());
    for &w in adds {
        let Some(c) = u8_codes(w) else {
            return false;
        };
        cands.push((c, data.cardinality(w)));
    }
    let r = data.cardinality(child);
    let n = data.rows();
    ADDING.with(|cell| {
        let (key, id, tab) = &mut *cell.borrow_mut();
        // Each row's configuration of `rest`, then its dense id (in order of first
        // occurrence), then its cell `child + r · id`.
        key.clear();
        key.resize(n, 0);
        for &(c, stride) in &cols {
            for (k, &x) in key.iter_mut().zip(c) {
                *k += u32::from(x) * stride;
            }
        }
        id.clear();
        id.resize(q_rest, u32::MAX);
        let mut seen = 0u32;
        for (k, &x) in key.iter_mut().zip(cc) {
            let slot = &mut id[*k as usize];
            if *slot == u32::MAX {
                *slot = seen;
                seen += 1;
            }
            *k = u32::from(x) + r as u32 * *slot;
        }
        let stride = r * seen as usize;
        if cands.iter().any(|&(_, rw)| stride * rw > ADDING_CELLS) {
            return false;
        }
        let q: f64 = rest.iter().map(|&p| data.cardinality(p) as f64).product();
        for (out, &(wc, rw)) in outs.iter_mut().zip(&cands) {
            tab.clear();
            tab.resize(stride * rw, 0);
            for (&k, &x) in key.iter().zip(wc) {
                tab[k as usize + stride * x as usize] += 1;
            }
            out.r = r;
            out.q = q * rw as f64;
            out.cells.clear();
            out.ends.clear();
            out.table.clear();
            out.table.extend(tab.iter().map(|&c| f64::from(c)));
        }
        true
    })
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    fn data(codes: Vec<Vec<usize>>, card: &[usize]) -> Dataset {
        let names = (0..codes.len()).map(|i| format!("X{i}")).collect();
        let states = card
            .iter()
            .map(|&r| (0..r).map(|s| s.to_string()).collect())
            .collect();
        Dataset::new(names, states, codes).unwrap()
    }

    /// Brute force: a map from (parent states, child state) to count.
    fn brute(
        d: &Dataset,
        child: usize,
        parents: &[usize],
    ) -> std::collections::BTreeMap<(Vec<usize>, usize), f64> {
        let mut m = std::collections::BTreeMap::new();
        for row in 0..d.rows() {
            let ps: Vec<usize> = parents.iter().map(|&p| d.codes(p).get(row)).collect();
            *m.entry((ps, d.codes(child).get(row))).or_insert(0.0) += 1.0;
        }
        m
    }

    #[test]
    fn dense_layout_first_parent_fastest() {
        // X0 child (2 states), X1 (3 states), X2 (2 states) parents.
        let d = data(
            vec![
                vec![0, 1, 1, 0, 1],
                vec![2, 0, 2, 1, 2],
                vec![1, 1, 1, 0, 1],
            ],
            &[2, 3, 2],
        );
        let c = family_counts(&d, 0, &[1, 2]);
        assert_eq!(c.r, 2);
        assert_eq!(c.q, 6.0);
        assert_eq!(c.table.len(), 12);
        for ((ps, s), n) in brute(&d, 0, &[1, 2]) {
            let config = ps[0] + 3 * ps[1];
            assert_eq!(c.table[config * 2 + s], n);
        }
        assert_eq!(c.total(), 5.0);
    }

    #[test]
    fn sparse_path_matches_brute_force() {
        // 12 parents of 10 states: q = 1e12 forces the sparse path, and forces compaction.
        let n = 200;
        let mut codes = Vec::new();
        let mut x: u64 = 12345;
        for _ in 0..13 {
            let mut col = Vec::new();
            for _ in 0..n {
                x = x
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                col.push(((x >> 33) % 10) as usize);
            }
            codes.push(col);
        }
        let card = vec![10; 13];
        let mut d = data(codes.clone(), &card);
        let parents: Vec<usize> = (1..13).collect();
        let c = family_counts(&d, 0, &parents);
        let b = brute(&d, 0, &parents);
        let configs: std::collections::BTreeSet<Vec<usize>> =
            b.keys().map(|k| k.0.clone()).collect();
        assert_eq!(c.table.len(), configs.len() * 10);
        assert_eq!(c.total(), n as f64);
        let mut rows: Vec<Vec<f64>> = c.rows().map(|r| r.to_dense(10)).collect();
        let mut expect: Vec<Vec<f64>> = configs
            .iter()
            .map(|ps| {
                (0..10)
                    .map(|s| *b.get(&(ps.clone(), s)).unwrap_or(&0.0))
                    .collect()
            })
            .collect();
        rows.sort_by(|a, b| a.partial_cmp(b).unwrap());
        expect.sort_by(|a, b| a.partial_cmp(b).unwrap());
        assert_eq!(rows, expect);
        // 64-bit overflow path: 20 parents of 10 states.
        for _ in 0..8 {
            codes.push(codes[1].clone());
        }
        d = data(codes, &[10; 21]);
        let parents: Vec<usize> = (1..21).collect();
        let c = family_counts(&d, 0, &parents);
        assert_eq!(c.total(), n as f64);
        assert_eq!(c.table.len() / 10, configs.len());
    }

    /// Pseudo-random codes below `card[v]`, `n` rows (also for `score::bitsets`' tests).
    /// Two seeded columns of `n` codes spread over 65 536 states (400 distinct values, 163
    /// apart), the second a copy of the first on every third row: a wide family whose dense
    /// table would not fit in memory.
    pub(crate) fn wide_pair(n: usize) -> (Vec<usize>, Vec<usize>) {
        let mut x: u64 = 99;
        let mut next = || {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((x >> 33) % 400) as usize * 163
        };
        let a: Vec<usize> = (0..n).map(|_| next()).collect();
        let b: Vec<usize> = (0..n)
            .map(|i| if i % 3 == 0 { a[i] } else { next() })
            .collect();
        (a, b)
    }

    pub(crate) fn random_data(n: usize, card: &[usize], seed: u64) -> Dataset {
        let mut x = seed;
        let codes = card
            .iter()
            .map(|&r| {
                (0..n)
                    .map(|_| {
                        x = x
                            .wrapping_mul(6364136223846793005)
                            .wrapping_add(1442695040888963407);
                        ((x >> 33) % r as u64) as usize
                    })
                    .collect()
            })
            .collect();
        data(codes, card)
    }

    #[test]
    fn fused_dense_counting_matches_brute_force() {
        // Tables from 3 cells (four lanes) to 6 × 30 × 30 × 10 = 54 000 cells (one lane),
        // 0 to 3 parents, row counts that are and are not multiples of the lane count, and
        // a 300-state node (u16 codes) and a five-member family (the general path, which
        // keys the rows block by block: 131 077 rows are two blocks and a part) for comparison.
        for n in [1, 7, 1000, 1003, 2 * ROW_BLOCK + 5] {
            let d = random_data(n, &[3, 6, 30, 30, 10, 300], n as u64);
            for (child, parents) in [
                (0, vec![]),
                (1, vec![0]),
                (0, vec![1, 4]),
                (1, vec![2, 3, 4]),
                (4, vec![3, 2, 1]),
                (0, vec![5]),
                (0, vec![1, 4, 2, 3]),
            ] {
                // 162 000 cells are dense only with more than 40 500 rows.
                if parents.len() == 4 && n < ROW_BLOCK {
                    continue;
                }
                let c = family_counts(&d, child, &parents);
                let r = d.cardinality(child);
                let mut want = vec![0.0; c.table.len()];
                for ((ps, st), k) in brute(&d, child, &parents) {
                    let mut config = 0;
                    for (j, p) in ps.iter().enumerate().rev() {
                        config = config * d.cardinality(parents[j]) + p;
                    }
                    want[config * r + st] = k;
                }
                assert_eq!(c.table, want, "n {n}, {child} | {parents:?}");
            }
        }
    }

    #[test]
    fn wide_families_keep_only_nonzero_cells_and_score_as_brute_force() {
        // Two columns of 65 536 states: dense rows would be 8 × 65 536 bytes per observed
        // configuration (10 GiB at 20 000 rows); only the non-zero cells are kept.
        let n = 300;
        let r = 1 << 16;
        let (a, b) = wide_pair(n);
        let d = data(vec![a, b], &[r, r]);
        let c = family_counts(&d, 0, &[1]);
        assert!(c.table.is_empty(), "{} dense cells", c.table.len());
        assert!(c.cells.len() <= n, "{} cells", c.cells.len());
        assert_eq!(c.total(), n as f64);
        let bf = brute(&d, 0, &[1]);
        let mut got: Vec<(usize, usize, f64)> = Vec::new();
        let mut by_parent: std::collections::BTreeMap<usize, f64> = Default::default();
        for ((ps, _), v) in &bf {
            *by_parent.entry(ps[0]).or_insert(0.0) += v;
        }
        for row in c.rows() {
            let cells: Vec<(usize, f64)> = row.nonzero().collect();
            assert!(cells.windows(2).all(|w| w[0].0 < w[1].0));
            got.extend(cells.iter().map(|&(s, v)| (s, cells.len(), v)));
        }
        assert_eq!(got.len(), bf.len());
        // BIC by hand: sum of N_ijk ln(N_ijk / N_ij), minus ln(n)/2 (r - 1) q.
        let ll: f64 = bf
            .iter()
            .map(|((ps, _), &v)| v * (v / by_parent[&ps[0]]).ln())
            .sum();
        let want = ll - 0.5 * (n as f64).ln() * (r as f64 - 1.0) * r as f64;
        let score = crate::score::local_score(crate::score::ScoreKind::Bic, &c, n as f64);
        assert!((score - want).abs() < 1e-6 * want.abs(), "{score} {want}");
        // Mutual information over such a pair: `learn::mwst` tests it.
    }

    #[test]
    fn sparse_counting_note_names_the_widest_pair() {
        // 300 × 300 = 90 000 cells > 65 536 and > 4 per row at 1 003 rows: a note naming
        // the two 300-state nodes; at 30 000 rows (4 × 30 000 > 90 000) no note.
        let d = random_data(1003, &[3, 300, 6, 300], 5);
        let note = sparse_counting_note(&d).expect("a note");
        assert!(
            note.starts_with("'X1' (300 states) and 'X3' (300 states)"),
            "{note}"
        );
        assert!(note.contains("90000 cells"), "{note}");
        assert_eq!(
            sparse_counting_note(&random_data(30_000, &[3, 300, 6, 300], 5)),
            None
        );
        assert_eq!(sparse_counting_note(&random_data(100, &[300], 5)), None);
    }

    #[test]
    fn soft_counts_multiply_weights() {
        let mut d = data(vec![vec![0, 1, 0], vec![0, 0, 1]], &[2, 2]);
        d.set_soft(0, ndarray::array![[0.75, 0.25], [0.5, 0.5], [1.0, 0.0]])
            .unwrap();
        d.set_soft(1, ndarray::array![[1.0, 0.0], [0.2, 0.8], [0.0, 1.0]])
            .unwrap();
        let c = family_counts(&d, 0, &[1]);
        // config 0 (X1=0): row0 0.75/0.25, row1 0.2*(0.5,0.5) ; config 1: row1 0.8*(0.5,0.5), row2 (1,0)
        let expect = [0.75 + 0.1, 0.25 + 0.1, 0.4 + 1.0, 0.4];
        for (a, b) in c.table.iter().zip(expect) {
            assert!((a - b).abs() < 1e-12, "{:?}", c.table);
        }
    }

    #[test]
    fn soft_with_one_hot_weights_equals_hard() {
        let hard = data(vec![vec![0, 1, 1, 0], vec![1, 0, 1, 1]], &[2, 2]);
        let mut soft = hard.clone();
        let w = ndarray::array![[1.0, 0.0], [0.0, 1.0], [0.0, 1.0], [1.0, 0.0]];
        soft.set_soft(0, w).unwrap();
        assert_eq!(family_counts(&hard, 0, &[1]), family_counts(&soft, 0, &[1]));
    }
}
