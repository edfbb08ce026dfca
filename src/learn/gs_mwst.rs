//! GS+MWST: greedy search (hill climbing, [`crate::learn::hill_climb`]) started from the
//! maximum weight spanning tree oriented away from a root ([`mwst_tree`]). This is the
//! method the thesis chose. With `restarts > 0`, the best DAG is perturbed by `perturb`
//! random legal moves (seeded from the context's seed) and climbed again, `restarts` times,
//! keeping the best, as tabu search's restarts do.

use serde::{Deserialize, Serialize};

use crate::learn::hill_climb::{search_with_restarts, TabuParams};
use crate::learn::mwst::{check_root, mwst_tree};
use crate::learn::{LearnContext, LearnResult};
use crate::network::dag::Dag;
use crate::Result;

/// Parameters of GS+MWST.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct GsMwstParams {
    /// Root of the MWST (default node 0).
    pub root: Option<usize>,
    /// Perturbation restarts (default 0).
    pub restarts: usize,
    /// Random legal moves per restart (default: tabu's default, 5).
    pub perturb: usize,
}

impl Default for GsMwstParams {
    fn default() -> Self {
        GsMwstParams {
            root: None,
            restarts: 0,
            perturb: TabuParams::default().perturb,
        }
    }
}

/// Runs GS+MWST; the result carries the MWST's breadth-first order in `order`.
pub fn learn(ctx: &LearnContext, p: &GsMwstParams) -> Result<LearnResult> {
    ctx.constraints.check(ctx.n(), ctx.scorer.data().names())?;
    let root = check_root(ctx.scorer, p.root)?;
    let (tree, order) = mwst_tree(ctx.scorer, ctx.constraints, root);
    learn_from_tree(ctx, p, &tree, order)
}

/// GS+MWST from an MWST already oriented from `p.root` (as [`mwst_tree`] gives it, with its
/// breadth-first `order`): for callers that reuse the tree's pair weights across roots.
pub fn learn_from_tree(
    ctx: &LearnContext,
    p: &GsMwstParams,
    tree: &Dag,
    order: Vec<usize>,
) -> Result<LearnResult> {
    let mut r = search_with_restarts(ctx, Some(tree), None, p.restarts, p.perturb)?;
    r.order = Some(order);
    Ok(r)
}
