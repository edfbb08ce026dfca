//! Per-row cell numbers of one family, for counting that family plus one more parent by a
//! single pass over two columns (issue 30 §2: GES's insertions into a head whose family is
//! too wide for row bitsets, [`crate::score::bitsets::ColumnBits`]).
//!
//! For `child | rest` the cell of row `i` is `child[i] + r · config(rest)[i]` (the child
//! fastest, then the parents in the order given, the first fastest: the layout of
//! [`crate::score::counts`]). With one more parent `x` appended last, the cell of row `i` in
//! `child | rest ∪ {x}` is that number plus `cells(rest) · x[i]`, so each candidate `x`
//! costs one pass over the numbers and `x`'s codes instead of a pass over every member's
//! column. The tables are the dense integer tables [`crate::score::counts::Counter`] builds,
//! so the scores have the same bits.

use crate::data::dataset::{Codes, Dataset};
use crate::score::counts::FamilyCounts;

/// Tables up to this many cells are counted densely (as [`crate::score::counts`]'s
/// `DENSE_ALWAYS`); wider ones only while they have at most [`DENSE_PER_ROW`] cells per row.
const DENSE_ALWAYS: usize = 1 << 16;
/// See [`DENSE_ALWAYS`].
const DENSE_PER_ROW: usize = 4;

/// The cell number of every row in the family `child | rest` of hard (not soft) data.
#[derive(Debug)]
pub struct RowIds {
    /// Child states.
    r: usize,
    /// Declared configurations of `rest` (product of their state counts).
    q: usize,
    /// Per row, its cell `child + r · config(rest)`.
    ids: Vec<u32>,
}

impl RowIds {
    /// The cell numbers of `child | rest` in `data`; `None` for soft members and for
    /// families whose table does not fit a dense table of `u32` cell numbers even before a
    /// parent is added.
    pub fn new(data: &Dataset, child: usize, rest: &[usize]) -> Option<RowIds> {
        let members = || std::iter::once(child).chain(rest.iter().copied());
        if members().any(|v| data.soft(v).is_some()) {
            return None;
        }
        let r = data.cardinality(child);
        let mut q = 1usize;
        for &p in rest {
            q = q.checked_mul(data.cardinality(p))?;
        }
        if q.checked_mul(r)? > dense_limit(data.rows()) {
            return None;
        }
        let mut ids = vec![0u32; data.rows()];
        let mut stride = 1u32;
        for v in members() {
            add_scaled(&mut ids, data.codes(v), stride);
            stride *= data.cardinality(v) as u32;
        }
        Some(RowIds { r, q, ids })
    }

    /// Counts `child | rest ∪ {x}` (`x` appended as the last, slowest parent) into `out`
    /// as a dense table, `counts` being scratch; `false` (nothing done) when `x` is soft or
    /// the table would be wider than the dense tables of [`crate::score::counts`].
    pub fn count_adding(
        &self,
        data: &Dataset,
        x: usize,
        counts: &mut Vec<u32>,
        out: &mut FamilyCounts,
    ) -> bool {
        if data.soft(x).is_some() {
            return false;
        }
        let rx = data.cardinality(x);
        let cells = self.q * self.r;
        let Some(total) = cells.checked_mul(rx) else {
            return false;
        };
        if total > dense_limit(data.rows()) {
            return false;
        }
        counts.clear();
        counts.resize(total, 0);
        let stride = cells as u32;
        match data.codes(x) {
            Codes::U8(c) => {
                for (&i, &s) in self.ids.iter().zip(c) {
                    counts[(i + stride * u32::from(s)) as usize] += 1;
                }
            }
            Codes::U16(c) => {
                for (&i, &s) in self.ids.iter().zip(c) {
                    counts[(i + stride * u32::from(s)) as usize] += 1;
                }
            }
        }
        out.r = self.r;
        out.q = self.q as f64 * rx as f64;
        out.table.clear();
        out.cells.clear();
        out.ends.clear();
        out.table.extend(counts.iter().map(|&c| f64::from(c)));
        true
    }
}

/// The most cells of a dense table at `rows` rows.
fn dense_limit(rows: usize) -> usize {
    DENSE_ALWAYS.max(DENSE_PER_ROW.saturating_mul(rows))
}

/// Adds `codes[k] · stride` to `ids[k]` for every row `k`.
fn add_scaled(ids: &mut [u32], codes: &Codes, stride: u32) {
    match codes {
        Codes::U8(c) => {
            for (i, &x) in ids.iter_mut().zip(c) {
                *i += u32::from(x) * stride;
            }
        }
        Codes::U16(c) => {
            for (i, &x) in ids.iter_mut().zip(c) {
                *i += u32::from(x) * stride;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::score::counts::tests::random_data;
    use crate::score::family_counts;

    /// Every family counted from the cell numbers equals the counter's table (same
    /// numbers, same layout), including the last-parent-slowest layout and three parents.
    #[test]
    fn counts_equal_the_counter() {
        let card = [2, 3, 4, 2, 3, 5];
        let data = random_data(2_000, &card, 7);
        let mut scratch = Vec::new();
        let mut out = FamilyCounts::default();
        let mut checked = 0;
        for child in 0..card.len() {
            for rest in [
                vec![],
                vec![(child + 1) % 6],
                vec![(child + 2) % 6, (child + 4) % 6],
            ] {
                let ids = RowIds::new(&data, child, &rest).unwrap();
                for x in (0..card.len()).filter(|x| *x != child && !rest.contains(x)) {
                    assert!(ids.count_adding(&data, x, &mut scratch, &mut out));
                    let mut all = rest.clone();
                    all.push(x);
                    let want = family_counts(&data, child, &all);
                    assert_eq!(out, want, "{child} | {all:?}");
                    checked += 1;
                }
            }
        }
        assert!(checked > 50);
    }

    /// Through the scorer: `local_adding_rows` gives `local`'s bits (a fresh scorer each,
    /// so both count), for families narrower and wider than row bitsets take.
    #[test]
    fn scorer_gives_the_same_bits_as_local() {
        use crate::score::{ScoreKind, Scorer};
        use std::sync::OnceLock;
        let card = [4, 4, 4, 4, 4, 3, 2];
        let data = random_data(3_000, &card, 11);
        for kind in [ScoreKind::Bic, ScoreKind::BDeu { ess: 1.0 }] {
            for (child, rest) in [(0, vec![]), (1, vec![0, 2]), (6, vec![0, 1, 2, 3, 4])] {
                let a = Scorer::new(&data, kind);
                let b = Scorer::new(&data, kind);
                let ids = OnceLock::new();
                for x in (0..card.len()).filter(|x| *x != child && !rest.contains(x)) {
                    let mut all = rest.clone();
                    all.push(x);
                    let v = a.local_adding_rows(child, &all, &ids);
                    assert_eq!(
                        v.to_bits(),
                        b.local(child, &all).to_bits(),
                        "{child} | {all:?}"
                    );
                }
            }
        }
    }
}
