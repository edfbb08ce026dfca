//! Which runs of a plan finished, as a session stores them.
//!
//! A learning job the user cancels keeps the runs that finished. Each run has its own seed,
//! so the same runs give the same matrix again: the session records the finished runs, and
//! replay hands exactly those to [`run_ensemble_only`](crate::ensemble::run_ensemble_only)
//! (the mechanism SLURM shards use too; the other runs are
//! [`crate::ensemble::Outcome::NotRun`]). This module holds only the
//! stored form: sorted half-open ranges, because a job that ran 2 889 of 5 000 runs in
//! parallel finishes them in a few long stretches, and a list of every index would fill the
//! session file.

use serde::{Deserialize, Serialize};

use crate::ensemble::Outcome;
use crate::{Error, Result};

/// Run indices as sorted, disjoint, non-adjacent half-open ranges `[start, end)`.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(transparent)]
pub struct FinishedRuns {
    /// The ranges, sorted and merged.
    pub ranges: Vec<(usize, usize)>,
}

impl FinishedRuns {
    /// The set of the given indices (any order, duplicates allowed).
    pub fn from_indices(indices: impl IntoIterator<Item = usize>) -> Self {
        let mut v: Vec<usize> = indices.into_iter().collect();
        v.sort_unstable();
        v.dedup();
        let mut ranges: Vec<(usize, usize)> = Vec::new();
        for i in v {
            match ranges.last_mut() {
                Some(last) if last.1 == i => last.1 = i + 1,
                _ => ranges.push((i, i + 1)),
            }
        }
        FinishedRuns { ranges }
    }

    /// The finished runs among `outcomes` (one per run, in plan order), or `None` when every
    /// planned run finished (the stored form of a complete job).
    pub fn of_outcomes(outcomes: &[Outcome]) -> Option<Self> {
        let done = |o: &Outcome| matches!(o, Outcome::Done { .. });
        if outcomes.iter().all(done) {
            return None;
        }
        Some(Self::from_indices(
            outcomes
                .iter()
                .enumerate()
                .filter(|(_, o)| done(o))
                .map(|(i, _)| i),
        ))
    }

    /// The indices, ascending.
    pub fn indices(&self) -> Vec<usize> {
        self.ranges.iter().flat_map(|&(s, e)| s..e).collect()
    }

    /// Number of runs in the set.
    pub fn len(&self) -> usize {
        self.ranges.iter().map(|(s, e)| e.saturating_sub(*s)).sum()
    }

    /// Whether the set is empty.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Checks that the ranges are sorted, disjoint, non-empty and inside a plan of `runs`
    /// runs (a hand-edited session may break this).
    pub fn check(&self, runs: usize) -> Result<()> {
        let mut prev_end = None;
        for &(s, e) in &self.ranges {
            if s >= e || e > runs || prev_end.is_some_and(|p| s <= p) {
                return Err(Error::inconsistent(format!(
                    "the session's finished runs: range ({s}, {e}) is empty, overlaps or touches \
                     the previous one, or lies outside the plan's {runs} runs (indices count from 0)"
                )));
            }
            prev_end = Some(e);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::network::dag::Dag;

    #[test]
    fn ranges_merge_and_membership_matches_the_indices() {
        let idx = [7, 0, 1, 2, 5, 9, 8, 2];
        let s = FinishedRuns::from_indices(idx);
        assert_eq!(s.ranges, vec![(0, 3), (5, 6), (7, 10)]);
        assert_eq!(s.len(), 7);
        assert_eq!(s.indices(), vec![0, 1, 2, 5, 7, 8, 9]);
        assert!(s.check(10).is_ok());
        assert!(s.check(9).is_err());
        for bad in [vec![(0, 2), (1, 3)], vec![(0, 2), (2, 3)], vec![(3, 3)]] {
            assert!(FinishedRuns { ranges: bad }.check(5).is_err());
        }
        assert!(FinishedRuns::default().is_empty());
    }

    #[test]
    fn outcomes_give_the_done_runs_or_none_when_all_finished() {
        let done = || Outcome::Done {
            dag: Dag::new(1).into(),
            score: 0.0,
            undirected: Vec::new(),
            seconds: 0.0,
        };
        assert_eq!(FinishedRuns::of_outcomes(&[done(), done()]), None);
        let mixed = [
            done(),
            Outcome::Cancelled,
            done(),
            done(),
            Outcome::Failed("x".into()),
            Outcome::NotRun,
        ];
        assert_eq!(
            FinishedRuns::of_outcomes(&mixed).unwrap().ranges,
            vec![(0, 1), (2, 4)]
        );
    }
}
