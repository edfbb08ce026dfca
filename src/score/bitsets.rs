//! [`RowBits`]: one bitset of rows per (node, state), for counting small families with
//! word-wide AND and popcount instead of a pass per row.
//!
//! The count of a cell (parent configuration, child state) is the number of rows in the
//! intersection of its members' state bitsets. A family's parent configurations are built
//! one parent at a time (configuration `c` of the first `k` parents, ANDed with each state of
//! parent `k + 1`, becomes configuration `c + stride · s`: the first parent varies fastest,
//! as in [`crate::score::counts`]), and each is then popcounted against the child's states.
//! At 64 rows per word this costs (configurations + cells) × rows / 64 word operations
//! against members × rows for a pass over the codes, so it is used only for families with
//! few cells. Counts are integers: the table is the same as [`crate::score::counts`]'s.

use crate::data::dataset::{Codes, Dataset};
use crate::score::counts::FamilyCounts;

/// Nodes with more states than this get no bitsets (their families are counted by rows).
const MAX_STATES: usize = 16;

/// A family is counted here when its configurations built plus its cells are at most this
/// many per member (see the module docs for the cost model).
const CELLS_PER_MEMBER: usize = 64;

/// [`CELLS_PER_MEMBER`] where the AVX-512 kernel counts ([`uses_vpopcnt`]): its
/// AND-popcount is about four times cheaper per word than the AVX2 kernels', so wider
/// families are still cheaper by bitsets than by a pass over the rows (GES's wide
/// insertions; measured in benches/README.md). The tables are the same either way.
const CELLS_PER_MEMBER_VPOPCNT: usize = 256;

/// Whether [`RowBits::count`] takes the wider bound [`CELLS_PER_MEMBER_VPOPCNT`] where the
/// AVX-512 kernel counts (the default); only speed changes.
static WIDE_BITSETS: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(true);

/// Sets whether bitset counting takes wider families where the AVX-512 kernel counts
/// (`true`, the default); the counts are the same either way (for benchmarks).
#[doc(hidden)]
pub fn set_wide_bitsets(on: bool) {
    WIDE_BITSETS.store(on, std::sync::atomic::Ordering::Relaxed);
}

/// The bound of [`RowBits::count`] in use.
fn cells_per_member() -> usize {
    if WIDE_BITSETS.load(std::sync::atomic::Ordering::Relaxed) && uses_vpopcnt() {
        CELLS_PER_MEMBER_VPOPCNT
    } else {
        CELLS_PER_MEMBER
    }
}

/// Rows are counted in blocks of this many words (65 536 rows), so the configuration
/// bitsets a count builds take `2 · configurations · 8 KiB` whatever the row count
/// (issue 29 §2: they grew with the rows, 41 MB at a million).
const BLOCK_WORDS: usize = 1024;

/// Bitsets of rows per (node, state) of a hard data set (see the module docs).
#[derive(Debug)]
pub struct RowBits {
    words: usize,
    /// Per node: the index of its first state's bitset in `bits`, and its state count
    /// (`None` for nodes with more than [`MAX_STATES`] states).
    nodes: Vec<Option<(usize, usize)>>,
    bits: Vec<u64>,
}

impl RowBits {
    /// The bitsets of `data`, whose node `v` is stored as node `to_base[v]` (the identity
    /// when `None`); `None` for data with soft (fractional) nodes.
    pub fn new(data: &Dataset, to_base: Option<&[u32]>) -> Option<RowBits> {
        if data.has_soft() {
            return None;
        }
        let n = data.n();
        let words = data.rows().div_ceil(64);
        let mut nodes = vec![None; n];
        let mut total = 0;
        for v in 0..n {
            let r = data.cardinality(v);
            if r <= MAX_STATES {
                let b = to_base.map_or(v, |t| t[v] as usize);
                nodes[b] = Some((total, r));
                total += r;
            }
        }
        let mut bits = vec![0u64; total * words];
        for v in 0..n {
            let b = to_base.map_or(v, |t| t[v] as usize);
            let Some((first, _)) = nodes[b] else {
                continue;
            };
            let set = &mut bits[first * words..];
            let mut mark = |i: usize, s: usize| set[s * words + i / 64] |= 1 << (i % 64);
            match data.codes(v) {
                Codes::U8(c) => c.iter().enumerate().for_each(|(i, &s)| mark(i, s as usize)),
                Codes::U16(c) => c.iter().enumerate().for_each(|(i, &s)| mark(i, s as usize)),
            }
        }
        Some(RowBits { words, nodes, bits })
    }

    fn state(&self, first: usize, s: usize) -> &[u64] {
        &self.bits[(first + s) * self.words..(first + s + 1) * self.words]
    }

    /// Words `start .. start + len` of bitset `first + s`.
    fn state_block(&self, first: usize, s: usize, start: usize, len: usize) -> &[u64] {
        let at = (first + s) * self.words + start;
        &self.bits[at..at + len]
    }

    /// Counts `child | parents` (base indices) into `out` as a dense table, if the family is
    /// small enough for bitsets (see the module docs); `false` (nothing done) otherwise.
    /// `scratch` holds the configuration bitsets between calls.
    pub fn count(
        &self,
        child: usize,
        parents: &[usize],
        scratch: &mut Vec<u64>,
        out: &mut FamilyCounts,
    ) -> bool {
        let Some((cf, r)) = self.nodes[child] else {
            return false;
        };
        let mut members = Vec::with_capacity(parents.len());
        let mut built = 0usize;
        let mut q = 1usize;
        for (k, &p) in parents.iter().enumerate() {
            let Some(m) = self.nodes[p] else {
                return false;
            };
            q *= m.1;
            if k > 0 {
                built += q;
            }
            members.push(m);
        }
        if built + q * r > cells_per_member() * (parents.len() + 1) {
            return false;
        }
        let w = self.words;
        out.r = r;
        out.q = parents
            .iter()
            .map(|&p| self.nodes[p].map_or(0, |m| m.1) as f64)
            .product();
        out.table.clear();
        out.cells.clear();
        out.ends.clear();
        out.table.resize(q * r, 0.0);
        if parents.is_empty() {
            for (s, t) in out.table.iter_mut().enumerate() {
                *t = f64::from(count_ones(self.state(cf, s)));
            }
            return true;
        }
        // Block by block of rows; the counts are integers, so the sums are exact.
        // Each configuration against all child states in one call (`and_counts`: one load
        // of the configuration for several states).
        let mut n = vec![0u32; r];
        for start in (0..w).step_by(BLOCK_WORDS) {
            let len = BLOCK_WORDS.min(w - start);
            let states: Vec<&[u64]> = (0..r)
                .map(|s| self.state_block(cf, s, start, len))
                .collect();
            let configs = self.configurations(&members, start, len, scratch);
            for c in 0..q {
                let cb = &configs[c * len..(c + 1) * len];
                and_counts(cb, &states, &mut n);
                for (t, &k) in out.table[c * r..(c + 1) * r].iter_mut().zip(&n) {
                    *t += f64::from(k);
                }
            }
        }
        true
    }

    /// The row bitsets, words `start .. start + w` of each, of every configuration of
    /// `members` (first bitset, states; at least one member), the first member fastest:
    /// configuration `c` is words `c * w .. (c + 1) * w` of the result. The first member's
    /// configurations are its bitsets; each further member multiplies them out
    /// (configuration `c` ANDed with state `s` becomes `c + configs · s`) into `scratch`, two
    /// halves swapped per level. Every word read is written first, so the scratch is only
    /// grown, never cleared.
    fn configurations<'s>(
        &self,
        members: &[(usize, usize)],
        start: usize,
        w: usize,
        scratch: &'s mut Vec<u64>,
    ) -> &'s [u64] {
        let q: usize = members.iter().map(|m| m.1).product();
        if scratch.len() < 2 * q * w {
            scratch.resize(2 * q * w, 0);
        }
        let (mut cur, mut next) = scratch[..2 * q * w].split_at_mut(q * w);
        let (f0, r0) = members[0];
        let mut configs = r0;
        for s in 0..r0 {
            cur[s * w..(s + 1) * w].copy_from_slice(self.state_block(f0, s, start, w));
        }
        for &(fp, rp) in &members[1..] {
            for s in 0..rp {
                let ps = self.state_block(fp, s, start, w);
                for c in 0..configs {
                    let dst = &mut next[(c + configs * s) * w..(c + configs * s + 1) * w];
                    for ((d, &a), &b) in dst.iter_mut().zip(&cur[c * w..(c + 1) * w]).zip(ps) {
                        *d = a & b;
                    }
                }
            }
            configs *= rp;
            std::mem::swap(&mut cur, &mut next);
        }
        cur
    }
}

/// Most cells (parent configurations × child states) a [`ColumnBits`] holds: at 20 000 rows
/// 512 cells are 1.3 MB of bitsets.
const COLUMN_CELLS: usize = 512;

/// Most bytes of cell bitsets a [`ColumnBits`] holds, so a column's cells do not grow with
/// the rows (512 cells were 64 MB at a million rows; issue 29 §2; at 20 000 rows the 512-cell bound is the tighter one): wider families are
/// counted without them, with the same integer counts.
const COLUMN_BYTES: usize = 4 << 20;

/// The cells of one family `child | parents` as row bitsets, for counting the families
/// `child | parents ∪ {i}` of many candidates `i` (one column of hill climbing's table): the
/// cells are built once, and each candidate costs one AND-popcount per cell and state of `i`
/// but its last (found by subtraction from the cell's count), instead of a whole count.
#[derive(Debug)]
pub struct ColumnBits {
    /// Child states.
    r: usize,
    /// The parents (base indices, in the order given) and their state counts.
    parents: Vec<(usize, usize)>,
    /// Cell `c * r + s` (configuration `c`, first parent fastest; child state `s`): its rows.
    cells: Vec<u64>,
    /// The rows of each cell.
    counts: Vec<u32>,
    /// The 8-word blocks (512 rows) of each cell that hold a row, in order: cell `k`'s are
    /// `blocks[block_ends[k] .. block_ends[k + 1]]` ([`RowBits::count_adding_many`] ANDs
    /// only those; a block without rows adds nothing to any count).
    blocks: Vec<u32>,
    /// See `blocks`: `cells + 1` offsets.
    block_ends: Vec<u32>,
}

/// Whether [`RowBits::count_adding_many`] ANDs only the 8-word blocks of a cell that hold a
/// row (the default) or all of them, where the AVX-512 kernel counts; the counts are the
/// same either way (for benchmarks).
static BLOCK_SKIP: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(true);

/// Sets whether [`RowBits::count_adding_many`] skips a cell's empty 8-word blocks (`true`,
/// the default); only speed changes.
#[doc(hidden)]
pub fn set_block_skip(on: bool) {
    BLOCK_SKIP.store(on, std::sync::atomic::Ordering::Relaxed);
}

/// The non-empty 8-word blocks of each of `cells`' `w`-word cells, as [`ColumnBits`] keeps
/// them.
fn nonzero_blocks(cells: &[u64], w: usize) -> (Vec<u32>, Vec<u32>) {
    let mut blocks = Vec::new();
    let mut ends = Vec::with_capacity(cells.len() / w.max(1) + 1);
    ends.push(0);
    if w > 0 {
        for cell in cells.chunks_exact(w) {
            for (b, words) in cell.chunks(8).enumerate() {
                if words.iter().any(|&x| x != 0) {
                    blocks.push(b as u32);
                }
            }
            ends.push(blocks.len() as u32);
        }
    }
    (blocks, ends)
}

impl RowBits {
    /// The cells of `child | parents` (base indices; the table layout follows their order)
    /// as bitsets, if every member has bitsets and the family has at most `COLUMN_CELLS`
    /// cells.
    pub fn column(&self, child: usize, parents: &[usize]) -> Option<ColumnBits> {
        let (cf, r) = self.nodes[child]?;
        let mut members = Vec::with_capacity(parents.len());
        let mut q = 1usize;
        for &p in parents {
            let m = self.nodes[p]?;
            q *= m.1;
            members.push((p, m));
            if q * r > COLUMN_CELLS {
                return None;
            }
        }
        let w = self.words;
        if q * r * w * 8 > COLUMN_BYTES {
            return None;
        }
        // Block by block of rows: the configurations (`configurations`), then each ANDed
        // with the child's states; without parents the one configuration is every row, and
        // a cell is a child state.
        let mut scratch = Vec::new();
        let m: Vec<(usize, usize)> = members.iter().map(|&(_, m)| m).collect();
        let mut cells = vec![0u64; q * r * w];
        let mut counts = vec![0u32; q * r];
        for start in (0..w).step_by(BLOCK_WORDS) {
            let len = BLOCK_WORDS.min(w - start);
            let configs =
                (!m.is_empty()).then(|| self.configurations(&m, start, len, &mut scratch));
            for c in 0..q {
                for s in 0..r {
                    let cell = c * r + s;
                    let dst = &mut cells[cell * w + start..cell * w + start + len];
                    let child = self.state_block(cf, s, start, len);
                    match configs {
                        None => dst.copy_from_slice(child),
                        Some(configs) => {
                            for ((d, &a), &b) in dst
                                .iter_mut()
                                .zip(&configs[c * len..(c + 1) * len])
                                .zip(child)
                            {
                                *d = a & b;
                            }
                        }
                    }
                    counts[cell] += count_ones(dst);
                }
            }
        }
        let (blocks, block_ends) = nonzero_blocks(&cells, w);
        Some(ColumnBits {
            r,
            parents: members.iter().map(|&(p, (_, rp))| (p, rp)).collect(),
            cells,
            counts,
            blocks,
            block_ends,
        })
    }

    /// Counts `child | parents` with `i` inserted at position `pos` of the column's parents
    /// into `out`, laid out as [`RowBits::count`] and [`crate::score::counts`] lay out that
    /// parent list (the first parent fastest), from the cells of `child | parents`; `false`
    /// (nothing done) when `i` has no bitsets.
    pub fn count_adding(
        &self,
        col: &ColumnBits,
        i: usize,
        pos: usize,
        out: &mut FamilyCounts,
    ) -> bool {
        let Some((fi, ri)) = self.nodes[i] else {
            return false;
        };
        let w = self.words;
        let r = col.r;
        // A configuration c of the old parents is low + s_low · high; with i (state x) it
        // becomes low + s_low · (x + ri · high).
        let s_low: usize = col.parents[..pos].iter().map(|&(_, rp)| rp).product();
        let q_old = col.counts.len() / r;
        let q = q_old * ri;
        out.r = r;
        out.q = col
            .parents
            .iter()
            .map(|&(_, rp)| rp as f64)
            .product::<f64>()
            * ri as f64;
        out.table.clear();
        out.cells.clear();
        out.ends.clear();
        out.table.resize(q * r, 0.0);
        for c in 0..q_old {
            let (low, high) = (c % s_low, c / s_low);
            for s in 0..r {
                let cell = c * r + s;
                let bits = &col.cells[cell * w..(cell + 1) * w];
                let mut rest = col.counts[cell];
                for x in 0..ri {
                    // Once the cell's rows are all counted, its other states are zero (the
                    // table starts zeroed): an empty cell, common in wide families, costs
                    // nothing.
                    if rest == 0 {
                        break;
                    }
                    let n = if x + 1 < ri {
                        let n = and_count(bits, self.state(fi, x));
                        rest -= n;
                        n
                    } else {
                        rest
                    };
                    let nc = low + s_low * (x + ri * high);
                    out.table[nc * r + s] = f64::from(n);
                }
            }
        }
        true
    }
}

impl RowBits {
    /// [`RowBits::count_adding`] of several candidates in one pass over the column's cells:
    /// `outs[k]` gets `child | parents` with `adds[k].0` inserted at position `adds[k].1`
    /// of the column's parents, laid out as `count_adding` lays it out, with the same
    /// integer counts. Each non-empty cell is ANDed with the states (all but the last) of
    /// every candidate while it is in cache (`and_counts`), so the cell is loaded once per
    /// batch rather than once per candidate, and the kernel is chosen once per cell rather
    /// than once per pair. `done[k]` is `false` (and `outs[k]` untouched) for a candidate
    /// without bitsets.
    pub fn count_adding_many(
        &self,
        col: &ColumnBits,
        adds: &[(usize, usize)],
        outs: &mut [FamilyCounts],
        done: &mut [bool],
    ) {
        let w = self.words;
        let r = col.r;
        let q_old = col.counts.len() / r;
        let q_declared: f64 = col.parents.iter().map(|&(_, rp)| rp as f64).product();
        // Per counted candidate: (its slot in `adds`, states, stride of the parents before
        // it, its first state's index in `states`).
        let mut meta: Vec<(usize, usize, usize, usize)> = Vec::with_capacity(adds.len());
        let mut states: Vec<&[u64]> = Vec::new();
        for (k, &(i, pos)) in adds.iter().enumerate() {
            let Some((fi, ri)) = self.nodes[i] else {
                done[k] = false;
                continue;
            };
            done[k] = true;
            let s_low: usize = col.parents[..pos].iter().map(|&(_, rp)| rp).product();
            let out = &mut outs[k];
            out.r = r;
            out.q = q_declared * ri as f64;
            out.table.clear();
            out.cells.clear();
            out.ends.clear();
            out.table.resize(q_old * ri * r, 0.0);
            meta.push((k, ri, s_low, states.len()));
            for x in 0..ri - 1 {
                states.push(self.state(fi, x));
            }
        }
        let mut n = vec![0u32; states.len()];
        let skip = BLOCK_SKIP.load(std::sync::atomic::Ordering::Relaxed);
        for c in 0..q_old {
            for s in 0..r {
                let cell = c * r + s;
                let total = col.counts[cell];
                // An empty cell's families are zero there (the tables start zeroed).
                if total == 0 {
                    continue;
                }
                let bits = &col.cells[cell * w..(cell + 1) * w];
                if skip {
                    let (b0, b1) = (col.block_ends[cell], col.block_ends[cell + 1]);
                    and_counts_blocks(bits, &col.blocks[b0 as usize..b1 as usize], &states, &mut n);
                } else {
                    and_counts(bits, &states, &mut n);
                }
                for &(k, ri, s_low, at) in &meta {
                    let (low, high) = (c % s_low, c / s_low);
                    let mut rest = total;
                    let table = &mut outs[k].table;
                    for x in 0..ri {
                        let v = if x + 1 < ri {
                            rest -= n[at + x];
                            n[at + x]
                        } else {
                            rest
                        };
                        let nc = low + s_low * (x + ri * high);
                        table[nc * r + s] = f64::from(v);
                    }
                }
            }
        }
    }
}

/// `out[k]` = set bits of `a & bs[k]` (each `bs[k]` at least as long as `a`), as
/// [`and_count`] counts them: with AVX-512 four of `bs` at a time against one load of `a`.
fn and_counts(a: &[u64], bs: &[&[u64]], out: &mut [u32]) {
    assert!(out.len() >= bs.len() && bs.iter().all(|b| b.len() >= a.len()));
    #[cfg(target_arch = "x86_64")]
    {
        if KERNEL.load(std::sync::atomic::Ordering::Relaxed) == 0 && has_vpopcnt() {
            // SAFETY: the CPU supports AVX-512F and VPOPCNTDQ, checked just above; the
            // lengths are asserted above.
            unsafe { and_counts_vpopcnt(a, bs, out) };
            return;
        }
    }
    for (o, b) in out.iter_mut().zip(bs) {
        *o = and_count(a, b);
    }
}

/// [`and_counts`] where only the 8-word `blocks` of `a` may hold set bits (the others are
/// zero, so they add nothing): with AVX-512 only those blocks are loaded and counted;
/// without it, the whole of `a` as `and_counts` counts it. The same counts either way.
fn and_counts_blocks(a: &[u64], blocks: &[u32], bs: &[&[u64]], out: &mut [u32]) {
    assert!(out.len() >= bs.len() && bs.iter().all(|b| b.len() >= a.len()));
    assert!(blocks.iter().all(|&b| (b as usize) * 8 < a.len()));
    #[cfg(target_arch = "x86_64")]
    {
        if KERNEL.load(std::sync::atomic::Ordering::Relaxed) == 0 && has_vpopcnt() {
            // SAFETY: the CPU supports AVX-512F and VPOPCNTDQ, checked just above; the
            // lengths and block indices are asserted above.
            unsafe { and_counts_blocks_vpopcnt(a, blocks, bs, out) };
            return;
        }
    }
    and_counts(a, bs, out);
}

/// [`and_counts_blocks`] with AVX-512: per group of four `bs`, each listed block loads its
/// 8 words of `a` once (a masked load for a last, partial block) and ANDs and popcounts
/// them with the four; the rest of `bs` likewise one at a time. Tested against the plain
/// loop.
///
/// # Safety
/// The CPU must support AVX-512F and AVX-512 VPOPCNTDQ; every `bs[k]` must hold at least
/// `a.len()` words, `out` at least `bs.len()` entries, and every block must start inside
/// `a` (`8 · block < a.len()`).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512vpopcntdq")]
unsafe fn and_counts_blocks_vpopcnt(a: &[u64], blocks: &[u32], bs: &[&[u64]], out: &mut [u32]) {
    use std::arch::x86_64::{
        __m512i, _mm512_add_epi64, _mm512_and_si512, _mm512_loadu_si512, _mm512_maskz_loadu_epi64,
        _mm512_popcnt_epi64, _mm512_reduce_add_epi64, _mm512_setzero_si512,
    };
    let len = a.len();
    let pa = a.as_ptr();
    let zero = _mm512_setzero_si512();
    // Blocks are in order, so only the last one can be partial (masked loads).
    let (full, tail) = match blocks.last() {
        Some(&b) if b as usize * 8 + 8 > len => {
            let i = b as usize * 8;
            (
                &blocks[..blocks.len() - 1],
                Some((i, ((1u16 << (len - i)) - 1) as u8)),
            )
        }
        _ => (blocks, None),
    };
    // SAFETY (every load below): a full block's words `8b .. 8b + 8 <= len` exist in `a`
    // and in every `bs[k]` (the caller's lengths); the tail's mask selects words `i .. len`.
    let pair = |pb: *const u64, i: usize, va: __m512i| -> __m512i {
        unsafe { _mm512_popcnt_epi64(_mm512_and_si512(va, _mm512_loadu_si512(pb.add(i).cast()))) }
    };
    let mut k = 0;
    while k + 4 <= bs.len() {
        let (p0, p1, p2, p3) = (
            bs[k].as_ptr(),
            bs[k + 1].as_ptr(),
            bs[k + 2].as_ptr(),
            bs[k + 3].as_ptr(),
        );
        let (mut s0, mut s1, mut s2, mut s3) = (zero, zero, zero, zero);
        for &b in full {
            let i = b as usize * 8;
            let va: __m512i = unsafe { _mm512_loadu_si512(pa.add(i).cast()) };
            s0 = _mm512_add_epi64(s0, pair(p0, i, va));
            s1 = _mm512_add_epi64(s1, pair(p1, i, va));
            s2 = _mm512_add_epi64(s2, pair(p2, i, va));
            s3 = _mm512_add_epi64(s3, pair(p3, i, va));
        }
        let mut acc = [s0, s1, s2, s3];
        if let Some((i, m)) = tail {
            let va = unsafe { _mm512_maskz_loadu_epi64(m, pa.add(i).cast()) };
            for (s, pb) in acc.iter_mut().zip([p0, p1, p2, p3]) {
                let vb = unsafe { _mm512_maskz_loadu_epi64(m, pb.add(i).cast()) };
                *s = _mm512_add_epi64(*s, _mm512_popcnt_epi64(_mm512_and_si512(va, vb)));
            }
        }
        for (o, s) in out[k..k + 4].iter_mut().zip(acc) {
            *o = _mm512_reduce_add_epi64(s) as u32;
        }
        k += 4;
    }
    while k < bs.len() {
        let pb = bs[k].as_ptr();
        let mut s0 = zero;
        for &b in full {
            let i = b as usize * 8;
            let va: __m512i = unsafe { _mm512_loadu_si512(pa.add(i).cast()) };
            s0 = _mm512_add_epi64(s0, pair(pb, i, va));
        }
        if let Some((i, m)) = tail {
            let va = unsafe { _mm512_maskz_loadu_epi64(m, pa.add(i).cast()) };
            let vb = unsafe { _mm512_maskz_loadu_epi64(m, pb.add(i).cast()) };
            s0 = _mm512_add_epi64(s0, _mm512_popcnt_epi64(_mm512_and_si512(va, vb)));
        }
        out[k] = _mm512_reduce_add_epi64(s0) as u32;
        k += 1;
    }
}

/// [`and_counts`] with AVX-512: per group of four `bs`, each 8-word step loads `a` once and
/// ANDs and popcounts it with the four, into four accumulators; the rest of `bs` one by one
/// ([`and_count_vpopcnt`]). Tested against the plain loop.
///
/// # Safety
/// The CPU must support AVX-512F and AVX-512 VPOPCNTDQ; every `bs[k]` must hold at least
/// `a.len()` words and `out` at least `bs.len()` entries.
#[cfg(target_arch = "x86_64")]
// AVX-512 intrinsics and target features are stable since Rust 1.89, the manifest's
// `rust-version`.
#[target_feature(enable = "avx512f,avx512vpopcntdq")]
unsafe fn and_counts_vpopcnt(a: &[u64], bs: &[&[u64]], out: &mut [u32]) {
    use std::arch::x86_64::{
        __m512i, _mm512_add_epi64, _mm512_and_si512, _mm512_loadu_si512, _mm512_maskz_loadu_epi64,
        _mm512_popcnt_epi64, _mm512_reduce_add_epi64, _mm512_setzero_si512,
    };
    let len = a.len();
    let full = len / 8 * 8;
    let mask = ((1u16 << (len - full)) - 1) as u8;
    let pa = a.as_ptr();
    let zero = _mm512_setzero_si512();
    let mut k = 0;
    while k + 4 <= bs.len() {
        let p = [
            bs[k].as_ptr(),
            bs[k + 1].as_ptr(),
            bs[k + 2].as_ptr(),
            bs[k + 3].as_ptr(),
        ];
        let mut acc = [zero; 4];
        let mut i = 0;
        // SAFETY (the loads): words `i .. i + 8 <= full <= len` of `a` and of every `bs[k]`
        // exist (the caller's lengths); the masked loads read words `full .. len` only.
        while i < full {
            let va: __m512i = unsafe { _mm512_loadu_si512(pa.add(i).cast()) };
            for (s, &pb) in acc.iter_mut().zip(&p) {
                let vb = unsafe { _mm512_loadu_si512(pb.add(i).cast()) };
                *s = _mm512_add_epi64(*s, _mm512_popcnt_epi64(_mm512_and_si512(va, vb)));
            }
            i += 8;
        }
        if mask != 0 {
            let va = unsafe { _mm512_maskz_loadu_epi64(mask, pa.add(full).cast()) };
            for (s, &pb) in acc.iter_mut().zip(&p) {
                let vb = unsafe { _mm512_maskz_loadu_epi64(mask, pb.add(full).cast()) };
                *s = _mm512_add_epi64(*s, _mm512_popcnt_epi64(_mm512_and_si512(va, vb)));
            }
        }
        for (o, s) in out[k..k + 4].iter_mut().zip(acc) {
            *o = _mm512_reduce_add_epi64(s) as u32;
        }
        k += 4;
    }
    while k < bs.len() {
        // SAFETY: the caller's CPU and length guarantees.
        out[k] = unsafe { and_count_vpopcnt(a, &bs[k][..len]) };
        k += 1;
    }
}

/// Which AND-popcount kernel [`and_count`] uses on x86_64 CPUs with AVX2 (the others take
/// `popcnt` or the plain loop): every kernel gives the same counts, so this only changes
/// speed; it exists so that a benchmark can time both in one process.
#[doc(hidden)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kernel {
    /// [`and_count_vpopcnt`] (AVX-512 `VPOPCNTQ`) where the CPU has it, else
    /// [`Kernel::HarleySeal`] (the default).
    Vpopcnt,
    /// [`and_count_harley_seal`] for long bitsets (the default on AVX2 CPUs without
    /// AVX-512 `VPOPCNTDQ`).
    HarleySeal,
    /// [`and_count_avx2`] (byte-wise table look-up) for every length.
    Lookup,
}

/// The kernel [`and_count`] uses: 0 = [`Kernel::Vpopcnt`], 1 = [`Kernel::Lookup`],
/// 2 = [`Kernel::HarleySeal`].
static KERNEL: std::sync::atomic::AtomicU8 = std::sync::atomic::AtomicU8::new(0);

/// Sets the kernel [`and_count`] uses from now on, for benchmarks (counts never change).
#[doc(hidden)]
pub fn set_kernel(k: Kernel) {
    KERNEL.store(
        match k {
            Kernel::Vpopcnt => 0,
            Kernel::Lookup => 1,
            Kernel::HarleySeal => 2,
        },
        std::sync::atomic::Ordering::Relaxed,
    );
}

/// Whether the CPU has the AVX-512 population count on 512-bit registers
/// ([`and_count_vpopcnt`]'s instructions), checked once by the standard library.
#[cfg(target_arch = "x86_64")]
fn has_vpopcnt() -> bool {
    std::arch::is_x86_feature_detected!("avx512f")
        && std::arch::is_x86_feature_detected!("avx512vpopcntdq")
}

/// Whether [`and_count`] uses the AVX-512 kernel in this process (the CPU has it and no
/// benchmark chose another), for benchmarks' reports.
#[doc(hidden)]
pub fn uses_vpopcnt() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        KERNEL.load(std::sync::atomic::Ordering::Relaxed) == 0 && has_vpopcnt()
    }
    #[cfg(not(target_arch = "x86_64"))]
    false
}

/// Set bits of `a`.
fn count_ones(a: &[u64]) -> u32 {
    and_count(a, a)
}

/// Set bits of `a & b` (over the shorter length), with AVX2 or the `popcnt` instruction
/// where the CPU has them; exposed (hidden) for the kernel benchmark.
#[doc(hidden)]
pub fn and_count(a: &[u64], b: &[u64]) -> u32 {
    #[cfg(target_arch = "x86_64")]
    {
        let kernel = KERNEL.load(std::sync::atomic::Ordering::Relaxed);
        if kernel == 0 && has_vpopcnt() {
            // SAFETY: the CPU supports AVX-512F and VPOPCNTDQ, checked just above.
            return unsafe { and_count_vpopcnt(a, b) };
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            if kernel != 1 {
                // SAFETY: the CPU supports AVX2, checked just above.
                return unsafe { and_count_harley_seal(a, b) };
            }
            // SAFETY: the CPU supports AVX2, checked just above.
            return unsafe { and_count_avx2(a, b) };
        }
        if std::arch::is_x86_feature_detected!("popcnt") {
            // SAFETY: the CPU supports `popcnt`, checked just above.
            return unsafe { and_count_popcnt(a, b) };
        }
    }
    and_count_plain(a, b)
}

fn and_count_plain(a: &[u64], b: &[u64]) -> u32 {
    a.iter().zip(b).map(|(x, y)| (x & y).count_ones()).sum()
}

/// [`and_count_plain`] compiled with AVX2: the compiler vectorises the loop (a 256-bit AND
/// and a byte-wise popcount by table look-up, `vpshufb`, summed with `vpsadbw`), which counts
/// four words per step where `popcnt` counts one. Written as the plain loop, not with
/// intrinsics, so that its result is by construction the plain loop's (tested against it).
///
/// # Safety
/// The CPU must support AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn and_count_avx2(a: &[u64], b: &[u64]) -> u32 {
    a.iter().zip(b).map(|(x, y)| (x & y).count_ones()).sum()
}

/// The carry-save adder of Harley and Seal on 256-bit registers: `(carry, sum)` of the
/// bitwise sums `a + b + c` (sum bit = a ⊕ b ⊕ c, carry bit = majority).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
fn csa(
    a: std::arch::x86_64::__m256i,
    b: std::arch::x86_64::__m256i,
    c: std::arch::x86_64::__m256i,
) -> (std::arch::x86_64::__m256i, std::arch::x86_64::__m256i) {
    use std::arch::x86_64::{_mm256_and_si256, _mm256_or_si256, _mm256_xor_si256};
    let u = _mm256_xor_si256(a, b);
    let hi = _mm256_or_si256(_mm256_and_si256(a, b), _mm256_and_si256(u, c));
    (hi, _mm256_xor_si256(u, c))
}

/// Set bits of a 256-bit register.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,popcnt")]
#[inline]
fn lanes_ones(x: std::arch::x86_64::__m256i) -> u32 {
    use std::arch::x86_64::_mm256_extract_epi64;
    (_mm256_extract_epi64::<0>(x).count_ones())
        + (_mm256_extract_epi64::<1>(x).count_ones())
        + (_mm256_extract_epi64::<2>(x).count_ones())
        + (_mm256_extract_epi64::<3>(x).count_ones())
}

/// Set bits of `a & b` by the Harley-Seal carry-save count (Muła, Kurz and Lemire,
/// "Faster population counts using AVX2 instructions", 2018): blocks of 16 registers (64
/// words) are summed bitwise in a tree of carry-save adders into ones, twos, fours and
/// eights, and only the sixteens are popcounted per block, about half the instructions of
/// the table look-up per word; the rest (fewer than 64 words) goes to [`and_count_avx2`].
/// Tested against the plain loop.
///
/// # Safety
/// The CPU must support AVX2 and `popcnt`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,popcnt")]
unsafe fn and_count_harley_seal(a: &[u64], b: &[u64]) -> u32 {
    use std::arch::x86_64::{__m256i, _mm256_and_si256, _mm256_loadu_si256, _mm256_setzero_si256};
    let len = a.len().min(b.len());
    let blocks = len / 64;
    let zero = _mm256_setzero_si256();
    let (mut ones, mut twos, mut fours, mut eights) = (zero, zero, zero, zero);
    let mut total = 0u32;
    for (ca, cb) in a[..64 * blocks]
        .chunks_exact(64)
        .zip(b[..64 * blocks].chunks_exact(64))
    {
        let lane = |k: usize| -> __m256i {
            assert!(4 * k + 4 <= ca.len() && 4 * k + 4 <= cb.len());
            // SAFETY: words 4k..4k+4 of both 64-word chunks exist (asserted; k < 16 is a
            // constant below, so the check folds away); unaligned loads need no alignment.
            unsafe {
                _mm256_and_si256(
                    _mm256_loadu_si256(ca.as_ptr().add(4 * k).cast()),
                    _mm256_loadu_si256(cb.as_ptr().add(4 * k).cast()),
                )
            }
        };
        let (twos_a, o) = csa(ones, lane(0), lane(1));
        let (twos_b, o) = csa(o, lane(2), lane(3));
        let (fours_a, t) = csa(twos, twos_a, twos_b);
        let (twos_a, o) = csa(o, lane(4), lane(5));
        let (twos_b, o) = csa(o, lane(6), lane(7));
        let (fours_b, t) = csa(t, twos_a, twos_b);
        let (eights_a, f) = csa(fours, fours_a, fours_b);
        let (twos_a, o) = csa(o, lane(8), lane(9));
        let (twos_b, o) = csa(o, lane(10), lane(11));
        let (fours_a, t) = csa(t, twos_a, twos_b);
        let (twos_a, o) = csa(o, lane(12), lane(13));
        let (twos_b, o) = csa(o, lane(14), lane(15));
        let (fours_b, t) = csa(t, twos_a, twos_b);
        let (eights_b, f) = csa(f, fours_a, fours_b);
        let (sixteens, e) = csa(eights, eights_a, eights_b);
        total += lanes_ones(sixteens);
        (ones, twos, fours, eights) = (o, t, f, e);
    }
    let done = 64 * blocks;
    16 * total
        + 8 * lanes_ones(eights)
        + 4 * lanes_ones(fours)
        + 2 * lanes_ones(twos)
        + lanes_ones(ones)
        + and_count_avx2(&a[done..len], &b[done..len])
}

/// Set bits of `a & b` with AVX-512: eight words per `VPANDQ` and `VPOPCNTQ`, four
/// registers of per-lane sums in flight (32 words a step), the last fewer than eight words
/// by masked loads (the masked-off lanes read as zero, so nothing past either slice is
/// read). Where the CPU has `VPOPCNTDQ` this replaces the carry-save tree of
/// [`and_count_harley_seal`] by one instruction per register; tested against the plain loop.
///
/// # Safety
/// The CPU must support AVX-512F and AVX-512 VPOPCNTDQ.
#[cfg(target_arch = "x86_64")]
// AVX-512 intrinsics and target features are stable since Rust 1.89, the manifest's
// `rust-version`.
#[target_feature(enable = "avx512f,avx512vpopcntdq")]
unsafe fn and_count_vpopcnt(a: &[u64], b: &[u64]) -> u32 {
    use std::arch::x86_64::{
        __m512i, _mm512_add_epi64, _mm512_and_si512, _mm512_loadu_si512, _mm512_maskz_loadu_epi64,
        _mm512_popcnt_epi64, _mm512_reduce_add_epi64, _mm512_setzero_si512,
    };
    let len = a.len().min(b.len());
    let (pa, pb) = (a.as_ptr(), b.as_ptr());
    // SAFETY (every load below): words `i .. i + 8` of both slices exist (`i + 8 <= len`),
    // or the masked load reads only words `i .. len`; unaligned loads need no alignment.
    let pair = |i: usize| -> __m512i {
        unsafe {
            _mm512_popcnt_epi64(_mm512_and_si512(
                _mm512_loadu_si512(pa.add(i).cast()),
                _mm512_loadu_si512(pb.add(i).cast()),
            ))
        }
    };
    let zero = _mm512_setzero_si512();
    let (mut s0, mut s1, mut s2, mut s3) = (zero, zero, zero, zero);
    let mut i = 0;
    while i + 32 <= len {
        s0 = _mm512_add_epi64(s0, pair(i));
        s1 = _mm512_add_epi64(s1, pair(i + 8));
        s2 = _mm512_add_epi64(s2, pair(i + 16));
        s3 = _mm512_add_epi64(s3, pair(i + 24));
        i += 32;
    }
    while i + 8 <= len {
        s0 = _mm512_add_epi64(s0, pair(i));
        i += 8;
    }
    if i < len {
        let mask = (1u8 << (len - i)) - 1;
        // SAFETY: see above; the mask selects words `i .. len` only.
        let tail = unsafe {
            _mm512_popcnt_epi64(_mm512_and_si512(
                _mm512_maskz_loadu_epi64(mask, pa.add(i).cast()),
                _mm512_maskz_loadu_epi64(mask, pb.add(i).cast()),
            ))
        };
        s1 = _mm512_add_epi64(s1, tail);
    }
    let sum = _mm512_add_epi64(_mm512_add_epi64(s0, s1), _mm512_add_epi64(s2, s3));
    _mm512_reduce_add_epi64(sum) as u32
}

/// [`and_count_plain`] compiled with `popcnt`.
///
/// # Safety
/// The CPU must support `popcnt`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "popcnt")]
unsafe fn and_count_popcnt(a: &[u64], b: &[u64]) -> u32 {
    a.iter().zip(b).map(|(x, y)| (x & y).count_ones()).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The AVX2 and `popcnt` kernels count what the plain loop counts, for every length
    /// around the vector width (the tails) and random words, where the CPU has them.
    #[test]
    fn every_popcount_kernel_counts_the_same() {
        use rand::Rng;
        let mut rng = crate::rng::rng_from_seed(17);
        let mut checked = 0;
        let mut vpopcnt = 0;
        for len in (0..40).chain([63, 64, 65, 127, 128, 129, 313, 1000, 1001]) {
            for _ in 0..20 {
                let a: Vec<u64> = (0..len).map(|_| rng.random()).collect();
                let b: Vec<u64> = (0..len).map(|_| rng.random()).collect();
                let want = and_count_plain(&a, &b);
                assert_eq!(and_count(&a, &b), want);
                #[cfg(target_arch = "x86_64")]
                {
                    if std::arch::is_x86_feature_detected!("avx2") {
                        // SAFETY: checked just above.
                        assert_eq!(unsafe { and_count_avx2(&a, &b) }, want, "avx2, {len} words");
                        // SAFETY: checked just above.
                        let hs = unsafe { and_count_harley_seal(&a, &b) };
                        assert_eq!(hs, want, "harley-seal, {len} words");
                        checked += 1;
                    }
                    if has_vpopcnt() {
                        // SAFETY: checked just above.
                        let vp = unsafe { and_count_vpopcnt(&a, &b) };
                        assert_eq!(vp, want, "vpopcnt, {len} words");
                        // Unaligned starts and unequal lengths (the shorter one counts).
                        if len > 2 {
                            // SAFETY: checked above.
                            let off = unsafe { and_count_vpopcnt(&a[1..], &b[2..]) };
                            assert_eq!(off, and_count_plain(&a[1..], &b[2..]), "{len} words");
                        }
                        vpopcnt += 1;
                    }
                    if std::arch::is_x86_feature_detected!("popcnt") {
                        // SAFETY: checked just above.
                        assert_eq!(
                            unsafe { and_count_popcnt(&a, &b) },
                            want,
                            "popcnt, {len} words"
                        );
                    }
                }
            }
        }
        // Full words, where every carry-save counter overflows into the next: known counts.
        for len in [64usize, 129, 1001] {
            let ones = vec![u64::MAX; len];
            assert_eq!(and_count(&ones, &ones), 64 * len as u32, "{len} full words");
            #[cfg(target_arch = "x86_64")]
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: checked just above.
                let hs = unsafe { and_count_harley_seal(&ones, &ones) };
                assert_eq!(hs, 64 * len as u32, "harley-seal, {len} full words");
            }
            #[cfg(target_arch = "x86_64")]
            if has_vpopcnt() {
                // SAFETY: checked just above.
                let vp = unsafe { and_count_vpopcnt(&ones, &ones) };
                assert_eq!(vp, 64 * len as u32, "vpopcnt, {len} full words");
            }
        }
        // On x86_64 machines with AVX2 (this project's), the vector kernel was compared.
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            assert_eq!(checked, 49 * 20);
        }
        // Where the CPU has AVX-512 VPOPCNTDQ (the 2026-12-24 host did), it was compared.
        #[cfg(target_arch = "x86_64")]
        if has_vpopcnt() {
            assert_eq!(vpopcnt, 49 * 20);
        }
        #[cfg(not(target_arch = "x86_64"))]
        let _ = vpopcnt;
    }
    use crate::score::counts::family_counts;
    use crate::score::counts::tests::random_data;

    /// A column's cells are bounded in bytes as well as in number: a family within
    /// [`COLUMN_CELLS`] whose cells would exceed [`COLUMN_BYTES`] at this many rows gets no
    /// column (and is counted by `count` or the row pass instead).
    #[test]
    fn column_cells_are_bounded_in_bytes() {
        // 600 000 rows: 9 375 words, 75 KB a cell. Child 2 (4 states) with parents 3 and 0
        // (5 · 2 configurations): 40 cells, 3 MB; with parents 3 and 1 (5 · 3): 60 cells,
        // 4.5 MB > 4 MiB. At 20 000 rows both are small.
        let d = random_data(600_000, &[2, 3, 4, 5, 2, 3, 40], 5);
        let bits = RowBits::new(&d, None).unwrap();
        assert!(bits.column(2, &[3, 0]).is_some());
        assert!(bits.column(2, &[3, 1]).is_none());
        let small = random_data(20_000, &[2, 3, 4, 5, 2, 3, 40], 5);
        let bits = RowBits::new(&small, None).unwrap();
        assert!(bits.column(2, &[3, 1]).is_some());
    }

    /// Every family `child | parents ∪ {i}` counted from the column of `child | parents`
    /// is the row pass's table, wherever `i` falls among the parents.
    #[test]
    fn column_counts_equal_the_row_counts() {
        // 140 000 rows: the cells are built in three blocks of rows.
        for n in [1, 65, 5000, 140_000] {
            let d = random_data(n, &[2, 3, 4, 5, 2, 3, 40], n as u64 + 7);
            let bits = RowBits::new(&d, None).unwrap();
            let mut out = FamilyCounts::default();
            let mut done = 0;
            for (child, parents) in [
                (0, vec![]),
                (3, vec![]),
                (1, vec![2]),
                (0, vec![1, 3]),
                (2, vec![0, 4, 5]),
                (2, vec![5, 0, 4]),
                (5, vec![3, 1]),
                (6, vec![0]),
                (0, vec![6]),
            ] {
                let Some(col) = bits.column(child, &parents) else {
                    assert!(child == 6 || parents.contains(&6), "{child} | {parents:?}");
                    continue;
                };
                for i in 0..7 {
                    if i == child || parents.contains(&i) {
                        continue;
                    }
                    // Any position, in parent lists of any order.
                    let pos = (i + child) % (parents.len() + 1);
                    let mut all = parents.clone();
                    all.insert(pos, i);
                    if !bits.count_adding(&col, i, pos, &mut out) {
                        assert_eq!(i, 6);
                        continue;
                    }
                    let want = family_counts(&d, child, &all);
                    assert_eq!(out.r, want.r);
                    assert_eq!(out.q, want.q);
                    assert_eq!(out.table, want.table, "{child} | {all:?}, {n} rows");
                    done += 1;
                }
            }
            assert!(done > 20, "{done}");
        }
    }

    /// The batched count of several candidates gives each candidate's `count_adding`
    /// table, wherever it falls among the parents, with candidates lacking bitsets refused;
    /// and the batched kernel counts what the plain loop counts.
    #[test]
    fn batched_column_counts_equal_one_by_one() {
        use rand::Rng;
        let mut rng = crate::rng::rng_from_seed(23);
        // Only some blocks of `a` hold bits: counting those blocks gives the full count.
        for len in [1usize, 7, 8, 9, 15, 16, 17, 63, 64, 65, 313, 782, 1000] {
            for nb in 0..10 {
                let mut a: Vec<u64> = (0..len).map(|_| rng.random()).collect();
                for (b, words) in a.chunks_mut(8).enumerate() {
                    if (b + nb) % 3 == 0 {
                        words.fill(0);
                    }
                }
                let (blocks, ends) = nonzero_blocks(&a, len);
                assert_eq!(ends.len(), 2);
                let bs: Vec<Vec<u64>> = (0..nb)
                    .map(|_| (0..len + nb % 3).map(|_| rng.random()).collect())
                    .collect();
                let refs: Vec<&[u64]> = bs.iter().map(|b| &b[..]).collect();
                let mut out = vec![u32::MAX; nb];
                and_counts_blocks(&a, &blocks, &refs, &mut out);
                for (o, b) in out.iter().zip(&bs) {
                    assert_eq!(*o, and_count_plain(&a, &b[..len]), "{len} words, {nb} sets");
                }
            }
        }
        for len in [1usize, 7, 8, 9, 63, 64, 65, 313, 1000] {
            for nb in 0..10 {
                let a: Vec<u64> = (0..len).map(|_| rng.random()).collect();
                let bs: Vec<Vec<u64>> = (0..nb)
                    .map(|_| (0..len + nb % 3).map(|_| rng.random()).collect())
                    .collect();
                let refs: Vec<&[u64]> = bs.iter().map(|b| &b[..]).collect();
                let mut out = vec![u32::MAX; nb];
                and_counts(&a, &refs, &mut out);
                for (o, b) in out.iter().zip(&bs) {
                    assert_eq!(*o, and_count_plain(&a, &b[..len]), "{len} words, {nb} sets");
                }
            }
        }
        for n in [65, 5000, 140_000] {
            let d = random_data(n, &[2, 3, 4, 5, 2, 3, 40], n as u64 + 11);
            let bits = RowBits::new(&d, None).unwrap();
            for (child, parents) in [(0, vec![]), (2, vec![0, 4]), (5, vec![3, 1]), (1, vec![2])] {
                let col = bits.column(child, &parents).unwrap();
                let adds: Vec<(usize, usize)> = (0..7)
                    .filter(|i| *i != child && !parents.contains(i))
                    .map(|i| (i, (i + child) % (parents.len() + 1)))
                    .collect();
                let mut outs = vec![FamilyCounts::default(); adds.len()];
                let mut done = vec![true; adds.len()];
                bits.count_adding_many(&col, &adds, &mut outs, &mut done);
                for (k, &(i, pos)) in adds.iter().enumerate() {
                    let mut one = FamilyCounts::default();
                    let ok = bits.count_adding(&col, i, pos, &mut one);
                    assert_eq!(done[k], ok, "{child} | {parents:?} + {i}");
                    if ok {
                        assert_eq!(outs[k], one, "{child} | {parents:?} + {i} at {pos}");
                    } else {
                        assert_eq!(i, 6);
                    }
                }
            }
        }
    }

    #[test]
    fn bitset_counts_equal_the_row_counts() {
        // Row counts that are and are not multiples of 64; 2- to 5-state nodes, a 40-state
        // node (no bitsets) and families too large for bitsets (refused, not miscounted).
        // 150 001 rows: counted in three blocks of rows. Both bounds (the wide one only
        // where the AVX-512 kernel counts); wide families of up to 6 members too.
        for (wide, n) in [false, true]
            .into_iter()
            .flat_map(|w| [1, 63, 64, 65, 1000, 20_001, 150_001].map(|n| (w, n)))
        {
            set_wide_bitsets(wide);
            let d = random_data(n, &[2, 3, 4, 5, 2, 3, 40], n as u64);
            let bits = RowBits::new(&d, None).unwrap();
            let mut scratch = Vec::new();
            let mut used = 0;
            for (child, parents) in [
                (0, vec![]),
                (2, vec![]),
                (1, vec![0]),
                (0, vec![3, 1]),
                (3, vec![0, 1, 4]),
                (4, vec![5, 0, 1]),
                (1, vec![2, 3, 0, 4]),
                (0, vec![6]),
                (6, vec![0]),
                (3, vec![2, 1, 5]),
                (2, vec![3, 1, 5, 0, 4]),
                (3, vec![2, 1, 5, 0, 4]),
            ] {
                let mut out = FamilyCounts::default();
                if bits.count(child, &parents, &mut scratch, &mut out) {
                    used += 1;
                    assert_eq!(
                        out,
                        family_counts(&d, child, &parents),
                        "{child} | {parents:?}"
                    );
                }
            }
            assert!(used >= 6, "{used} families used bitsets");
        }
        set_wide_bitsets(true);
    }

    #[test]
    fn a_view_order_stores_nodes_at_their_base_index() {
        let d = random_data(300, &[2, 3, 4], 9);
        let order = [2usize, 0, 1];
        let view = d.select_nodes(&order);
        let to_base: Vec<u32> = order.iter().map(|&v| v as u32).collect();
        let bits = RowBits::new(&view, Some(&to_base)).unwrap();
        let mut out = FamilyCounts::default();
        assert!(bits.count(2, &[0, 1], &mut Vec::new(), &mut out));
        assert_eq!(out, family_counts(&d, 2, &[0, 1]));
    }
}
