//! K2 (Cooper & Herskovits 1992): for a node order, each node greedily takes the predecessor
//! that most improves its local score, until no addition helps or max-parents is reached.

use serde::{Deserialize, Serialize};

use crate::learn::{Constraints, LearnContext, LearnResult};
use crate::score::Scorer;
use crate::{Error, Result};

/// Parameters of K2.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct K2Params {}

/// Greedy K2 parent selection for `v` among `candidates` (its predecessors in an order).
/// Required parents (among the candidates) are always taken first; forbidden ones never.
/// Returns the sorted parent set and its local score.
pub fn k2_parents(
    scorer: &Scorer,
    constraints: &Constraints,
    v: usize,
    candidates: &[usize],
) -> (Vec<usize>, f64) {
    let mut parents: Vec<usize> = candidates
        .iter()
        .copied()
        .filter(|&c| constraints.is_required(c, v))
        .collect();
    parents.sort_unstable();
    let mut best = scorer.local(v, &parents);
    loop {
        if !constraints.parents_ok(parents.len() + 1) {
            break;
        }
        let mut pick: Option<(usize, f64)> = None;
        for &c in candidates {
            if parents.contains(&c) || constraints.is_forbidden(c, v) {
                continue;
            }
            let mut trial = parents.clone();
            trial.push(c);
            let s = scorer.local(v, &trial);
            if s > best && pick.is_none_or(|(_, b)| s > b) {
                pick = Some((c, s));
            }
        }
        match pick {
            Some((c, s)) => {
                parents.push(c);
                parents.sort_unstable();
                best = s;
            }
            None => break,
        }
    }
    (parents, best)
}

/// Runs K2.
pub fn learn(_ctx: &LearnContext, _p: &K2Params) -> Result<LearnResult> {
    Err(Error::invalid("k2: not available yet"))
}
