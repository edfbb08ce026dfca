//! GS+MWST: greedy search (hill climbing, [`crate::learn::hill_climb`]) started from the
//! maximum weight spanning tree. As the thesis ran it (the default): the MWST over all nodes
//! with mutual-information weights, oriented away from the root ([`orient_tree`]), then
//! greedy search from that DAG. With `forest: true` the start is bnlab's own variant
//! ([`initial_structure`]): tree edges without a positive score gain are dropped and the other
//! trees of the forest are rooted at a leaf. With `restarts > 0`, the best DAG is perturbed by
//! `perturb` random arc changes ([`crate::learn::hill_climb::perturb_arcs`], seeded from the
//! context's seed) and climbed again, `restarts` times, keeping the best, as tabu search's
//! restarts do.

use crate::learn::checked::Checked;
use crate::learn::learner::Opt;
use crate::learn::learner::{Learner, RunStart};
use crate::learn::Algo;
use serde::{Deserialize, Serialize};

use crate::learn::hill_climb::{search_with_restarts, TabuParams};
use crate::learn::mwst::{check_root, mwst_edges, orient_forest, orient_tree, MwstWeights};
use crate::learn::Constraints;
use crate::learn::{LearnContext, LearnResult};
use crate::network::dag::Dag;
use crate::score::Scorer;
use crate::Result;

/// Parameters of GS+MWST.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GsMwstParams {
    /// Root of the MWST (default node 0).
    pub root: Option<usize>,
    /// Perturbation restarts (default 0).
    pub restarts: usize,
    /// Arc changes per restart (default: tabu's default, 0 = half the arcs of the best DAG).
    pub perturb: usize,
    /// Start from the pruned forest ([`initial_structure`]) instead of the thesis's full
    /// tree (default false: the thesis's method).
    pub forest: bool,
}

impl Default for GsMwstParams {
    fn default() -> Self {
        GsMwstParams {
            root: None,
            restarts: 0,
            perturb: TabuParams::default().perturb,
            forest: false,
        }
    }
}

impl GsMwstParams {
    /// Checks the parameters before learning: `restarts` at most
    /// [`MAX_BUDGET`](crate::learn::hill_climb::MAX_BUDGET), and no `perturb` without
    /// `restarts` (it sizes the restarts: without any it would be ignored, so `bnlab learn`
    /// and sessions refuse it alike, as for tabu). The root is checked against the data
    /// when learning.
    pub fn check(&self) -> Result<Checked<Self>> {
        crate::learn::hill_climb::check_perturb("gs-mwst", self.perturb, self.restarts)?;
        crate::learn::hill_climb::check_budget("gs-mwst", "restarts", self.restarts)?;
        Ok(Checked::assume_checked(self.clone()))
    }
}

/// Runs GS+MWST; the result carries the MWST's breadth-first order in `order`.
pub fn learn(ctx: &LearnContext, p: &Checked<GsMwstParams>) -> Result<LearnResult> {
    let root = check_root(ctx.scorer, p.root)?;
    let edges = mwst_edges(ctx.scorer, &ctx.constraints, MwstWeights::MutualInformation);
    let (tree, order) = start_structure(ctx.scorer, &ctx.constraints, &edges, root, p.forest);
    learn_from_tree(ctx, p, &tree, order)
}

/// The start DAG of GS+MWST from the MWST's undirected `edges` and a root, with its
/// breadth-first order: the whole tree oriented away from `root` (the thesis), or with
/// `forest` the pruned forest of [`initial_structure`].
pub fn start_structure(
    scorer: &Scorer,
    constraints: &Constraints,
    edges: &[(usize, usize)],
    root: usize,
    forest: bool,
) -> (Dag, Vec<usize>) {
    if forest {
        initial_structure(scorer, constraints, edges, root)
    } else {
        orient_tree(scorer.n(), edges, constraints, root)
    }
}

/// The start of the forest variant of GS+MWST (`forest: true`) from the MWST's undirected `edges` (as
/// [`mwst_edges`] gives them) and a root: the tree edges whose single-arc score gain
/// (`local(b, {a}) − local(b, {})`, averaged over the two directions) is not positive are
/// dropped (required arcs are kept), which splits the tree into a forest of significant
/// dependencies; the tree containing `root` is oriented away from it, and every other tree
/// away from its smallest-index leaf ([`orient_forest`]). Returns the DAG and the
/// breadth-first order.
///
/// Why: a spanning tree must connect independent parts of the network through near-zero
/// bridges, and orienting a part away from its bridge's attachment point turns that node
/// into a fork centre without an (informative) parent. A collider there (`A -> X <- B` with
/// `X` the centre) then needs two zero-gain reversals, which greedy search never takes.
/// From a leaf, every inner node of a tree has a parent, so a collider at an inner node is
/// one reversal away and that reversal has a positive gain.
pub fn initial_structure(
    scorer: &Scorer,
    constraints: &Constraints,
    edges: &[(usize, usize)],
    root: usize,
) -> (Dag, Vec<usize>) {
    let n = scorer.n();
    let empty: Vec<f64> = (0..n).map(|v| scorer.local(v, &[])).collect();
    let kept: Vec<(usize, usize)> = edges
        .iter()
        .copied()
        .filter(|&(a, b)| {
            if constraints.is_required(a, b) || constraints.is_required(b, a) {
                return true;
            }
            let ab = scorer.local(b, &[a]) - empty[b];
            let ba = scorer.local(a, &[b]) - empty[a];
            0.5 * (ab + ba) > 0.0
        })
        .collect();
    // Components of the kept forest; one leaf root for each one without `root`.
    let mut adj = vec![Vec::new(); n];
    for &(a, b) in &kept {
        adj[a].push(b);
        adj[b].push(a);
    }
    let mut comp = vec![usize::MAX; n];
    let mut roots = vec![root];
    for s in std::iter::once(root).chain(0..n) {
        if s >= n || comp[s] != usize::MAX {
            continue;
        }
        let mut stack = vec![s];
        let mut members = Vec::new();
        comp[s] = s;
        while let Some(u) = stack.pop() {
            members.push(u);
            for &c in &adj[u] {
                if comp[c] == usize::MAX {
                    comp[c] = s;
                    stack.push(c);
                }
            }
        }
        if s != root {
            let leaf = members
                .iter()
                .copied()
                .filter(|&v| adj[v].len() <= 1)
                .min()
                .unwrap_or(s);
            roots.push(leaf);
        }
    }
    orient_forest(n, &kept, constraints, &roots)
}

/// GS+MWST from an MWST already oriented from `p.root` (as [`crate::learn::mwst::mwst_tree`] gives it, with its
/// breadth-first `order`): for callers that reuse the tree's pair weights across roots.
pub fn learn_from_tree(
    ctx: &LearnContext,
    p: &Checked<GsMwstParams>,
    tree: &Dag,
    order: Vec<usize>,
) -> Result<LearnResult> {
    let mut r = search_with_restarts(ctx, Some(tree), None, p.restarts, p.perturb)?;
    r.order = Some(order);
    Ok(r)
}

/// The registry's dispatch for GS+MWST: `--root` (a node index), `--restarts`, `--perturb`,
/// `--forest`; a version 1 session's `GsMwst` meant the pruned-forest start.
impl crate::learn::Params for GsMwstParams {
    fn learn(ctx: &LearnContext, p: &Checked<Self>) -> Result<LearnResult> {
        learn(ctx, p)
    }

    fn set(&mut self, o: Opt, v: &crate::learn::OptValue) -> Result<()> {
        match o {
            Opt::Root => self.root = Some(v.node(o)?),
            Opt::Restarts => self.restarts = v.count(o)?,
            Opt::Perturb => self.perturb = v.count(o)?,
            Opt::Forest => self.forest = true,
            _ => {}
        }
        Ok(())
    }

    fn to_internal(&mut self, _: &crate::learn::order::Internal, node: &dyn Fn(usize) -> usize) {
        self.root = self.root.map(node);
    }

    fn migrate_v1(&mut self) {
        self.forest = true;
    }
}

/// `gs-mwst` in the learner registry ([`crate::learn::LEARNERS`]).
pub struct GsMwstLearner;

impl Learner for GsMwstLearner {
    fn name(&self) -> &'static str {
        "gs-mwst"
    }

    fn help(&self) -> &'static str {
        "the MWST from --root, then hill climbing (--restarts, --forest)"
    }

    fn defaults(&self) -> Algo {
        Algo::GsMwst(GsMwstParams::default())
    }

    fn accepts(&self, o: Opt) -> bool {
        matches!(
            o,
            Opt::Root
                | Opt::Restarts
                | Opt::Perturb
                | Opt::Forest
                | Opt::EnsembleRoots
                | Opt::EnsembleRestarts
        )
    }

    fn start_run(&self, algo: Checked<Algo>, run: &RunStart) -> Result<LearnResult> {
        let Algo::GsMwst(p) = &*algo else {
            return algo.learn_as_given(run.ctx);
        };
        let ctx = run.ctx;
        let p = Checked::assume_checked(p.clone()).adjusted(|p| p.root = run.root.or(p.root));
        let edges =
            crate::learn::mwst::edges_from_weights(ctx.n(), &mi_weights(run), &ctx.constraints);
        let root = check_root(ctx.scorer, p.root)?;
        let (tree, order) = start_structure(ctx.scorer, &ctx.constraints, &edges, root, p.forest);
        if run.restart == 0 {
            return learn_from_tree(ctx, &p, &tree, order);
        }
        let mut rng = run.rng();
        let start =
            crate::learn::hill_climb::perturb(&tree, &ctx.constraints, run.moves(), &mut rng);
        // GS+MWST climbs plainly (its run 0 too, `learn_from_tree`).
        let hc = crate::learn::hill_climb::HcParams {
            start: Some(start),
            escape: false,
            ..Default::default()
        };
        crate::learn::hill_climb::learn_hc(ctx, &hc.check()?)
    }
}

/// The MWST mutual-information pair weights (`n × n`, row-major) on the run's internal order.
/// They do not depend on the root or the node order, so they are computed once per data
/// variant (where they are order-free values) and moved onto this run's order, where the
/// tree and its ties are decided.
fn mi_weights(run: &RunStart) -> Vec<f64> {
    let outer = run.weights.get_or_init(|| {
        crate::learn::mwst::pair_weights(run.outer, MwstWeights::MutualInformation)
    });
    let order = &run.internal.order;
    let n = order.len();
    let mut out = vec![0.0; n * n];
    for (i, &a) in order.iter().enumerate() {
        for (j, &b) in order.iter().enumerate() {
            out[i * n + j] = outer[a * n + b];
        }
    }
    out
}
