//! Stratified train/test splits: a fixed number of test rows per target state (the thesis
//! holds out 50 per task) or a fraction of each state's rows, drawn with a seeded RNG.
//!
//! The rows of each target state (by hard code) are shuffled with
//! [`crate::rng::rng_from_seed`]`(seed)`, state by state in state order, and the
//! first `k` go to the test set; both index lists are returned sorted.
//!
//! [`stratified_folds`] cuts the rows into `k` cross-validation folds the same way: the rows
//! of each state are shuffled (state by state, in state order, from one RNG seeded with
//! `seed`), the shuffled lists are laid end to end, and position `i` of that sequence goes to
//! fold `i mod k`. Each state's rows are then spread over the folds as evenly as possible
//! (a fold holds `⌊n_s / k⌋` or `⌈n_s / k⌉` rows of state `s`), every fold holds `⌊N / k⌋` or
//! `⌈N / k⌉` rows, and every row is in exactly one fold. The folds depend on the target's
//! codes and the seed only: not on other columns, their order, or threads.

use rand::seq::SliceRandom;
use serde::{Deserialize, Serialize};

use crate::data::dataset::Dataset;
use crate::rng::rng_from_seed;
use crate::{Error, Result};

/// How many rows of each target state go to the test set.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum TestSize {
    /// Exactly this many rows per state (an error when a state has fewer rows).
    PerState(usize),
    /// This fraction (in [0, 1]) of each state's rows, rounded to the nearest row.
    Fraction(f64),
}

/// Row indices of a split, each list sorted.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Split {
    /// Training rows.
    pub train: Vec<usize>,
    /// Test rows.
    pub test: Vec<usize>,
}

/// Splits `data`'s rows, stratified by node `target` (see the module docs).
pub fn stratified(data: &Dataset, target: usize, size: TestSize, seed: u64) -> Result<Split> {
    if target >= data.n() {
        return Err(Error::inconsistent(format!(
            "split target index {target} out of range ({} nodes)",
            data.n()
        )));
    }
    if let TestSize::Fraction(f) = size {
        if !(0.0..=1.0).contains(&f) {
            return Err(Error::param("split", "test fraction", f, "in [0, 1]"));
        }
    }
    let r = data.cardinality(target);
    let mut by_state: Vec<Vec<usize>> = vec![Vec::new(); r];
    let codes = data.codes(target);
    for row in 0..data.rows() {
        by_state[codes.get(row)].push(row);
    }
    let mut rng = rng_from_seed(seed);
    let mut test = Vec::new();
    let mut train = Vec::new();
    for (s, mut rows) in by_state.into_iter().enumerate() {
        let k = match size {
            TestSize::PerState(k) => {
                if rows.len() < k {
                    return Err(Error::no_data(format!(
                        "cannot hold out {k} test rows of {}={}: the data have only {} such rows",
                        data.name(target),
                        data.states(target)[s],
                        rows.len()
                    )));
                }
                k
            }
            TestSize::Fraction(f) => ((rows.len() as f64) * f).round() as usize,
        };
        rows.shuffle(&mut rng);
        test.extend_from_slice(&rows[..k]);
        train.extend_from_slice(&rows[k..]);
    }
    test.sort_unstable();
    train.sort_unstable();
    Ok(Split { train, test })
}

/// A row's fold in `k`-fold cross-validation (see [`stratified_folds`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Folds {
    k: usize,
    fold_of: Vec<usize>,
}

impl Folds {
    /// The number of folds.
    pub fn k(&self) -> usize {
        self.k
    }

    /// The number of rows.
    pub fn rows(&self) -> usize {
        self.fold_of.len()
    }

    /// The fold of each row.
    pub fn fold_of(&self) -> &[usize] {
        &self.fold_of
    }

    /// Fold `f`'s split: its rows are the test rows, the other folds' the training rows
    /// (both sorted).
    pub fn split(&self, f: usize) -> Split {
        let (test, train): (Vec<usize>, Vec<usize>) =
            (0..self.fold_of.len()).partition(|&r| self.fold_of[r] == f);
        Split { train, test }
    }
}

/// Cuts `data`'s rows into `k` folds stratified by node `target` (see the module docs).
/// `k` must be at least 2 and at most the number of rows.
pub fn stratified_folds(data: &Dataset, target: usize, k: usize, seed: u64) -> Result<Folds> {
    if target >= data.n() {
        return Err(Error::inconsistent(format!(
            "fold target index {target} out of range ({} nodes)",
            data.n()
        )));
    }
    if k < 2 {
        return Err(Error::param(
            "cross-validation",
            "folds",
            k,
            "at least 2 folds",
        ));
    }
    if k > data.rows() {
        return Err(Error::no_data(format!(
            "cannot cut {} rows into {k} folds: each fold needs a test row",
            data.rows()
        )));
    }
    let mut by_state: Vec<Vec<usize>> = vec![Vec::new(); data.cardinality(target)];
    let codes = data.codes(target);
    for row in 0..data.rows() {
        by_state[codes.get(row)].push(row);
    }
    let mut rng = rng_from_seed(seed);
    let mut fold_of = vec![0; data.rows()];
    let mut position = 0;
    for mut rows in by_state {
        rows.shuffle(&mut rng);
        for r in rows {
            fold_of[r] = position % k;
            position += 1;
        }
    }
    Ok(Folds { k, fold_of })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn data() -> Dataset {
        // 10 x a, 6 x b, 4 x c, interleaved.
        let codes: Vec<usize> = (0..20)
            .map(|i| {
                if i % 2 == 0 {
                    0
                } else if i % 4 == 1 {
                    1
                } else {
                    2
                }
            })
            .collect();
        let mut codes = codes;
        codes[19] = 1;
        Dataset::new(
            vec!["T".into()],
            vec![vec!["a".into(), "b".into(), "c".into()]],
            vec![codes],
        )
        .unwrap()
    }

    fn count(d: &Dataset, rows: &[usize], s: usize) -> usize {
        rows.iter().filter(|&&r| d.codes(0).get(r) == s).count()
    }

    #[test]
    fn exactly_k_per_state_and_seed_deterministic() {
        let d = data();
        assert_eq!((count(&d, &(0..20).collect::<Vec<_>>(), 0)), 10);
        assert_eq!((count(&d, &(0..20).collect::<Vec<_>>(), 1)), 6);
        assert_eq!((count(&d, &(0..20).collect::<Vec<_>>(), 2)), 4);
        let s = stratified(&d, 0, TestSize::PerState(3), 7).unwrap();
        for st in 0..3 {
            assert_eq!(count(&d, &s.test, st), 3);
        }
        assert_eq!(s.test.len(), 9);
        assert_eq!(s.train.len(), 11);
        let mut all: Vec<usize> = s.test.iter().chain(&s.train).copied().collect();
        all.sort_unstable();
        assert_eq!(all, (0..20).collect::<Vec<_>>());
        assert!(s.test.windows(2).all(|w| w[0] < w[1]));
        assert!(s.train.windows(2).all(|w| w[0] < w[1]));
        assert_eq!(stratified(&d, 0, TestSize::PerState(3), 7).unwrap(), s);
        let others: Vec<Split> = (8..14)
            .map(|seed| stratified(&d, 0, TestSize::PerState(3), seed).unwrap())
            .collect();
        assert!(
            others.iter().any(|o| o != &s),
            "seeds should give different splits"
        );
    }

    #[test]
    fn fraction_and_errors() {
        let d = data();
        let s = stratified(&d, 0, TestSize::Fraction(0.5), 1).unwrap();
        assert_eq!(count(&d, &s.test, 0), 5);
        assert_eq!(count(&d, &s.test, 1), 3);
        assert_eq!(count(&d, &s.test, 2), 2);
        let e = stratified(&d, 0, TestSize::PerState(5), 1)
            .unwrap_err()
            .to_string();
        assert!(e.contains("T=c") && e.contains("only 4"), "{e}");
        assert!(stratified(&d, 0, TestSize::Fraction(1.5), 1).is_err());
        assert!(stratified(&d, 3, TestSize::PerState(1), 1).is_err());
    }

    #[test]
    fn folds_are_stratified_disjoint_and_cover_every_row() {
        let d = data();
        for k in 2..=6 {
            let f = stratified_folds(&d, 0, k, 3).unwrap();
            assert_eq!((f.k(), f.rows()), (k, 20));
            let mut seen = vec![0; 20];
            for i in 0..k {
                let sp = f.split(i);
                assert_eq!(sp.train.len() + sp.test.len(), 20);
                for &r in &sp.test {
                    seen[r] += 1;
                    assert_eq!(f.fold_of()[r], i);
                }
                assert!(sp.train.iter().all(|r| !sp.test.contains(r)));
            }
            assert!(seen.iter().all(|&c| c == 1), "k={k}: {seen:?}");
            // Per state, the folds' counts are within one of each other; so are the sizes.
            for st in 0..3 {
                let c: Vec<usize> = (0..k).map(|i| count(&d, &f.split(i).test, st)).collect();
                let (lo, hi) = (c.iter().min().unwrap(), c.iter().max().unwrap());
                assert!(hi - lo <= 1, "k={k} state {st}: {c:?}");
            }
            let sizes: Vec<usize> = (0..k).map(|i| f.split(i).test.len()).collect();
            assert!(sizes.iter().max().unwrap() - sizes.iter().min().unwrap() <= 1);
        }
        // 10 a, 6 b, 4 c in 4 folds: a 3,3,2,2 or so; c exactly one per fold.
        let f = stratified_folds(&d, 0, 4, 3).unwrap();
        assert!((0..4).all(|i| count(&d, &f.split(i).test, 2) == 1));
    }

    #[test]
    fn folds_depend_on_the_seed_and_refuse_bad_k() {
        let d = data();
        let a = stratified_folds(&d, 0, 5, 1).unwrap();
        assert_eq!(stratified_folds(&d, 0, 5, 1).unwrap(), a);
        assert!((2..8).any(|s| stratified_folds(&d, 0, 5, s).unwrap() != a));
        let e = stratified_folds(&d, 0, 1, 1).unwrap_err();
        assert_eq!(e.kind(), crate::ErrorKind::BadParameter, "{e}");
        let e = stratified_folds(&d, 0, 21, 1).unwrap_err().to_string();
        assert!(e.contains("20 rows into 21 folds"), "{e}");
        assert!(stratified_folds(&d, 1, 2, 1).is_err());
    }
}
