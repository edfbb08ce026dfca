//! Maximum weight spanning tree (Chow & Liu 1968), oriented away from a root.
//!
//! Every unordered pair of nodes gets a weight: the empirical mutual information (in nats,
//! computed from [`family_counts`], so soft weights count fractionally), or optionally the
//! score gain of a single arc. Kruskal's algorithm (weights descending, ties broken by the
//! smaller pair `(a, b)`) builds the maximum weight spanning tree; pairs whose two directions
//! are both forbidden get no edge, so the result may be a forest. Required arcs are placed in
//! the tree first (a required arc that would close an undirected cycle is kept anyway, as an
//! extra arc).
//!
//! **Orientation and order.** The tree is traversed breadth first from the root, visiting
//! neighbours in ascending index; each tree edge is oriented from the node reached first to
//! the node it discovers. When the tree is a forest, the traversal continues from the
//! smallest unvisited node. The breadth-first visiting order is returned as the node order
//! (used to initialise K2 and other learners).
//!
//! **Constraints.** The result starts from the required arcs. Each remaining tree edge is
//! added in its away-from-root direction; if that direction is forbidden, would exceed
//! max-parents or close a cycle with the required arcs, the opposite direction is tried, and
//! if that fails as well the edge is dropped. Any orientation of a forest is acyclic, so only
//! required arcs outside the tree can make this matter.

use crate::learn::checked::Checked;
use crate::learn::learner::Opt;
use crate::learn::learner::{Learner, RunStart};
use crate::learn::Algo;
use serde::{Deserialize, Serialize};

use crate::data::dataset::Dataset;
use crate::learn::{Constraints, LearnContext, LearnResult};
use crate::network::dag::Dag;
use crate::score::{family_counts, order_free_sum, OrderFreeSum, Scorer};
use crate::{Error, Result};

/// How pairs are weighted.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum MwstWeights {
    /// Empirical mutual information (Chow-Liu).
    #[default]
    MutualInformation,
    /// Score gain of one arc, `local(child, {parent}) − local(child, {})`, averaged over the
    /// two directions (they agree for score-equivalent scores such as BIC and BDeu).
    ScoreGain,
}

impl MwstWeights {
    /// Parses `--weights`' word: `mi` or `score`; anything else is a bad parameter.
    pub fn parse(w: &str) -> Result<MwstWeights> {
        match w {
            "mi" => Ok(MwstWeights::MutualInformation),
            "score" => Ok(MwstWeights::ScoreGain),
            _ => Err(Error::param(
                "",
                "--weights",
                format!("'{w}'"),
                "'mi' or 'score'",
            )),
        }
    }
}

/// Parameters of MWST.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MwstParams {
    /// Root of the orientation (default node 0).
    pub root: Option<usize>,
    /// Pair weights.
    pub weights: MwstWeights,
}

impl MwstParams {
    /// Checks the parameters before learning. Nothing can be wrong without the data (the
    /// root is checked against it when learning).
    pub fn check(&self) -> Result<Checked<Self>> {
        Ok(Checked::assume_checked(self.clone()))
    }
}

/// Empirical mutual information of nodes `a` and `b`, in nats (soft weights count
/// fractionally; a pair with a Gaussian node uses the conditional Gaussian likelihoods,
/// [`crate::score::mixed::gaussian_mutual_information`]).
pub fn mutual_information(data: &Dataset, a: usize, b: usize) -> f64 {
    if data.is_gaussian(a) || data.is_gaussian(b) {
        return crate::score::mixed::gaussian_mutual_information(data, a, b);
    }
    // Every sum is order-free ([`OrderFreeSum`]) and each cell's term is symmetric in the two
    // margins, so MI(a, b) and MI(b, a) are the same bits, whatever the column order.
    let c = family_counts(data, b, &[a]);
    // Only non-zero cells are visited (a wide family holds no others; zeros add nothing).
    let total = order_free_sum(c.rows().flat_map(|row| row.nonzero().map(|(_, x)| x)));
    if total <= 0.0 || c.r == 0 {
        return 0.0;
    }
    let mut cols = vec![OrderFreeSum::new(); c.r];
    for row in c.rows() {
        for (k, x) in row.nonzero() {
            cols[k].add(x);
        }
    }
    let col: Vec<f64> = cols.iter().map(|s| s.value()).collect();
    let mut mi = OrderFreeSum::new();
    for row in c.rows() {
        let nj = order_free_sum(row.nonzero().map(|(_, x)| x));
        if nj <= 0.0 {
            continue;
        }
        for (k, x) in row.nonzero() {
            if x > 0.0 {
                mi.add(x * (x * total / (nj * col[k])).ln());
            }
        }
    }
    (mi.value() / total).max(0.0)
}

/// Symmetric pair weights as an `n × n` row-major matrix (diagonal 0).
pub fn pair_weights(scorer: &Scorer, weights: MwstWeights) -> Vec<f64> {
    let n = scorer.n();
    let mut w = vec![0.0; n * n];
    let empty: Vec<f64> = match weights {
        MwstWeights::ScoreGain => (0..n).map(|v| scorer.local(v, &[])).collect(),
        MwstWeights::MutualInformation => Vec::new(),
    };
    for a in 0..n {
        for b in a + 1..n {
            let x = match weights {
                MwstWeights::MutualInformation => mutual_information(scorer.data(), a, b),
                MwstWeights::ScoreGain => {
                    let ab = scorer.local(b, &[a]) - empty[b];
                    let ba = scorer.local(a, &[b]) - empty[a];
                    0.5 * (ab + ba)
                }
            };
            w[a * n + b] = x;
            w[b * n + a] = x;
        }
    }
    w
}

fn find(parent: &mut [usize], mut x: usize) -> usize {
    while parent[x] != x {
        parent[x] = parent[parent[x]];
        x = parent[x];
    }
    x
}

/// Maximum weight spanning tree (forest) by Kruskal: `weights` is `n × n` row-major, pairs
/// with `allowed(a, b) == false` get no edge, `forced` pairs are taken first. Returns the
/// undirected edges as `(a, b)` with `a < b`, in the order they were taken.
pub fn spanning_tree(
    n: usize,
    weights: &[f64],
    allowed: impl Fn(usize, usize) -> bool,
    forced: &[(usize, usize)],
) -> Vec<(usize, usize)> {
    let mut uf: Vec<usize> = (0..n).collect();
    let mut edges = Vec::new();
    for &(a, b) in forced {
        let (a, b) = (a.min(b), a.max(b));
        let (ra, rb) = (find(&mut uf, a), find(&mut uf, b));
        if ra != rb {
            uf[ra] = rb;
            edges.push((a, b));
        }
    }
    let mut pairs: Vec<(usize, usize)> = (0..n)
        .flat_map(|a| (a + 1..n).map(move |b| (a, b)))
        .filter(|&(a, b)| allowed(a, b))
        .collect();
    pairs.sort_by(|&(a, b), &(c, d)| {
        weights[c * n + d]
            .total_cmp(&weights[a * n + b])
            .then((a, b).cmp(&(c, d)))
    });
    for (a, b) in pairs {
        let (ra, rb) = (find(&mut uf, a), find(&mut uf, b));
        if ra != rb {
            uf[ra] = rb;
            edges.push((a, b));
        }
    }
    edges
}

/// Orients undirected tree edges away from `root` (see the module docs): returns the DAG,
/// which also contains every required arc, and the breadth-first node order.
pub fn orient_tree(
    n: usize,
    edges: &[(usize, usize)],
    constraints: &Constraints,
    root: usize,
) -> (Dag, Vec<usize>) {
    orient_forest(n, edges, constraints, &[root])
}

/// [`orient_tree`] with several roots: the traversal starts from each of `roots` in turn (one
/// per tree of a forest, say; a root already reached is skipped), then from the smallest
/// unvisited node.
pub fn orient_forest(
    n: usize,
    edges: &[(usize, usize)],
    constraints: &Constraints,
    roots: &[usize],
) -> (Dag, Vec<usize>) {
    let mut dag = Dag::new(n);
    for &(a, b) in &constraints.required {
        // Consistent required arcs never fail; inconsistent ones are reported by `check`.
        let _ = dag.try_add_edge(a, b);
    }
    let starts = roots
        .iter()
        .map(|&r| r.min(n.saturating_sub(1)))
        .chain(0..n);
    orient_onto(dag, edges, constraints, starts)
}

/// Orients the tree `edges` breadth first (neighbours in ascending index) onto `dag`
/// (which may already hold arcs, e.g. required ones or TAN's class arcs), starting from each
/// of `starts` in turn (a node already reached is skipped): each tree edge `u - c` met from
/// `u` becomes `u -> c` when that honours `constraints` and keeps the graph acyclic, else
/// `c -> u` when that does, else it is left out; a pair already adjacent is kept as it is.
/// Returns the DAG and the breadth-first order of the nodes visited.
pub fn orient_onto(
    mut dag: Dag,
    edges: &[(usize, usize)],
    constraints: &Constraints,
    starts: impl IntoIterator<Item = usize>,
) -> (Dag, Vec<usize>) {
    let n = dag.n();
    let mut adj = vec![Vec::new(); n];
    for &(a, b) in edges {
        adj[a].push(b);
        adj[b].push(a);
    }
    for a in &mut adj {
        a.sort_unstable();
    }
    let mut seen = vec![false; n];
    let mut order = Vec::with_capacity(n);
    let mut queue = std::collections::VecDeque::new();
    for s in starts {
        if s >= n || seen[s] {
            continue;
        }
        seen[s] = true;
        queue.push_back(s);
        while let Some(u) = queue.pop_front() {
            order.push(u);
            for &c in &adj[u] {
                if seen[c] {
                    continue;
                }
                seen[c] = true;
                queue.push_back(c);
                if dag.adjacent(u, c) {
                    continue;
                }
                let fits = |d: &Dag, a: usize, b: usize| {
                    !constraints.is_forbidden(a, b)
                        && constraints.parents_ok(d.parents(b).len() + 1)
                        && d.can_add_edge(a, b)
                };
                if fits(&dag, u, c) {
                    let _ = dag.try_add_edge(u, c);
                } else if fits(&dag, c, u) {
                    let _ = dag.try_add_edge(c, u);
                }
            }
        }
    }
    (dag, order)
}

/// The MWST (mutual-information weights) oriented away from `root`, honouring
/// `constraints` as the module docs say: the DAG and the breadth-first node order. A `root`
/// out of range is taken as node 0 (validate it with [`check_root`] first).
pub fn mwst_tree(scorer: &Scorer, constraints: &Constraints, root: usize) -> (Dag, Vec<usize>) {
    mwst_tree_with(scorer, constraints, root, MwstWeights::MutualInformation)
}

/// [`mwst_tree`] with a choice of pair weights.
pub fn mwst_tree_with(
    scorer: &Scorer,
    constraints: &Constraints,
    root: usize,
    weights: MwstWeights,
) -> (Dag, Vec<usize>) {
    let n = scorer.n();
    let root = if root < n { root } else { 0 };
    let edges = mwst_edges(scorer, constraints, weights);
    orient_tree(n, &edges, constraints, root)
}

/// The undirected MWST (forest) edges under `constraints`, before orientation: what
/// [`mwst_tree_with`] orients. It does not depend on the root, so callers that orient the
/// same tree from many roots (ensembles) compute it once and call [`orient_tree`].
pub fn mwst_edges(
    scorer: &Scorer,
    constraints: &Constraints,
    weights: MwstWeights,
) -> Vec<(usize, usize)> {
    let w = pair_weights(scorer, weights);
    edges_from_weights(scorer.n(), &w, constraints)
}

/// The undirected MWST (forest) edges for pair weights `w` (`n × n` row-major, as
/// [`pair_weights`] gives them) under `constraints`: what [`mwst_edges`] computes once the
/// weights are known (ensembles compute the weights once and reuse them).
pub fn edges_from_weights(n: usize, w: &[f64], constraints: &Constraints) -> Vec<(usize, usize)> {
    let allowed = |a: usize, b: usize| {
        !(constraints.is_forbidden(a, b) && constraints.is_forbidden(b, a))
            && constraints.max_parents != Some(0)
    };
    spanning_tree(n, w, allowed, &constraints.required)
}

/// Checks that a root index is a node of `scorer`'s data (default node 0).
pub fn check_root(scorer: &Scorer, root: Option<usize>) -> Result<usize> {
    let n = scorer.n();
    let r = root.unwrap_or(0);
    if n > 0 && r >= n {
        return Err(Error::param(
            "",
            "root",
            format!("node index {r}"),
            format!("a node of the data (indices 0 to {})", n - 1),
        ));
    }
    Ok(r)
}

/// Runs MWST; the result carries the breadth-first order in `order`.
pub fn learn(ctx: &LearnContext, p: &Checked<MwstParams>) -> Result<LearnResult> {
    let root = check_root(ctx.scorer, p.root)?;
    let (dag, order) = mwst_tree_with(ctx.scorer, &ctx.constraints, root, p.weights);
    let mut r = LearnResult::scored(ctx, dag);
    ctx.report(1, r.score);
    r.order = Some(order);
    r.iterations = 1;
    Ok(r)
}

/// The registry's dispatch for MWST: `--root`, `--weights`; the root names a node by index.
impl crate::learn::Params for MwstParams {
    fn learn(ctx: &LearnContext, p: &Checked<Self>) -> Result<LearnResult> {
        learn(ctx, p)
    }

    fn set(&mut self, o: Opt, v: &crate::learn::OptValue) -> Result<()> {
        match o {
            Opt::Root => self.root = Some(v.node(o)?),
            Opt::Weights => self.weights = MwstWeights::parse(v.word(o)?)?,
            _ => {}
        }
        Ok(())
    }

    fn to_internal(&mut self, _: &crate::learn::order::Internal, node: &dyn Fn(usize) -> usize) {
        self.root = self.root.map(node);
    }

    fn searches_by_score(&self) -> bool {
        self.weights == MwstWeights::ScoreGain
    }
}

/// `mwst` in the learner registry ([`crate::learn::LEARNERS`]).
pub struct MwstLearner;

impl Learner for MwstLearner {
    fn name(&self) -> &'static str {
        "mwst"
    }

    fn help(&self) -> &'static str {
        "Chow-Liu maximum weight spanning tree, oriented away from --root"
    }

    fn defaults(&self) -> Algo {
        Algo::Mwst(MwstParams::default())
    }

    fn accepts(&self, o: Opt) -> bool {
        matches!(o, Opt::Root | Opt::Weights | Opt::EnsembleRoots)
    }

    fn start_run(&self, algo: Checked<Algo>, run: &RunStart) -> Result<LearnResult> {
        // The run's root.
        algo.adjusted(|a| {
            if let Algo::Mwst(p) = a {
                p.root = run.root.or(p.root);
            }
        })
        .learn_as_given(run.ctx)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mutual_information_of_copies_is_entropy() {
        let d = Dataset::new(
            vec!["A".into(), "B".into()],
            vec![vec!["0".into(), "1".into()]; 2],
            vec![vec![0, 0, 1, 1], vec![0, 0, 1, 1]],
        )
        .unwrap();
        assert!((mutual_information(&d, 0, 1) - 2f64.ln()).abs() < 1e-12);
    }

    #[test]
    fn mutual_information_of_wide_columns_needs_no_dense_table_and_is_symmetric() {
        // Two columns of 65 536 states (a dense table would be 32 GiB); brute force by pairs.
        let (n, r) = (300usize, 1usize << 16);
        let (a, b) = crate::score::counts::tests::wide_pair(n);
        let states: Vec<String> = (0..r).map(|s| s.to_string()).collect();
        let d = Dataset::new(
            vec!["A".into(), "B".into()],
            vec![states.clone(), states],
            vec![a.clone(), b.clone()],
        )
        .unwrap();
        let mi = mutual_information(&d, 0, 1);
        assert_eq!(mi, mutual_information(&d, 1, 0));
        let mut joint: std::collections::BTreeMap<(usize, usize), f64> = Default::default();
        let (mut pa, mut pb): (
            std::collections::BTreeMap<usize, f64>,
            std::collections::BTreeMap<usize, f64>,
        ) = Default::default();
        for i in 0..n {
            *joint.entry((a[i], b[i])).or_insert(0.0) += 1.0;
            *pa.entry(a[i]).or_insert(0.0) += 1.0;
            *pb.entry(b[i]).or_insert(0.0) += 1.0;
        }
        let nn = n as f64;
        let want: f64 = joint
            .iter()
            .map(|(&(u, v), &c)| c / nn * (c * nn / (pa[&u] * pb[&v])).ln())
            .sum();
        assert!((mi - want).abs() < 1e-9, "{mi} {want}");
    }

    #[test]
    fn kruskal_on_a_square() {
        // 0-1 (5), 1-2 (4), 2-3 (3), 3-0 (2), 0-2 (1), 1-3 (0)
        let n = 4;
        let mut w = vec![0.0; 16];
        for &(a, b, x) in &[
            (0, 1, 5.0),
            (1, 2, 4.0),
            (2, 3, 3.0),
            (0, 3, 2.0),
            (0, 2, 1.0),
            (1, 3, 0.0),
        ] {
            w[a * n + b] = x;
            w[b * n + a] = x;
        }
        let e = spanning_tree(n, &w, |_, _| true, &[]);
        assert_eq!(e, vec![(0, 1), (1, 2), (2, 3)]);
        let e = spanning_tree(n, &w, |a, b| (a, b) != (1, 2), &[]);
        assert_eq!(e, vec![(0, 1), (2, 3), (0, 3)]);
    }
}
