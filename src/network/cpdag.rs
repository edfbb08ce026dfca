//! Partially directed graphs: CPDAGs of DAGs, Meek's orientation rules, DAG extensions.
//!
//! A [`Pdag`] has directed arcs and undirected edges over nodes `0..n`, at most one edge per
//! pair. Undirected edges are reported as `(a, b)` with `a < b`.
//!
//! * [`cpdag`] computes the completed PDAG (essential graph) of a DAG with Chickering's
//!   (1995) edge ordering and compelled / reversible labelling: an arc is kept directed iff
//!   every DAG in the Markov equivalence class has it.
//! * [`meek`] applies Meek's (1995) rules R1–R4 to a fixpoint (the orientation phase of PC);
//!   [`meek_with`] does the same without using the ambiguous triples it is given.
//! * [`extend`] finds a DAG with the same skeleton and v-structures that keeps every
//!   directed arc (Dor & Tarsi 1992), or says why none exists; [`extend_relaxed`] always
//!   returns a DAG (for the output of a learner whose PDAG may be inconsistent).
//! * [`v_structures`] lists the unshielded colliders of a DAG; [`markov_equivalent`] compares
//!   two DAGs by skeleton and v-structures (Verma & Pearl 1990).

use std::collections::BTreeSet;

use serde::{Deserialize, Serialize};

use crate::network::dag::{insert_sorted, reachable, Dag};
use crate::{Error, Result};

/// A partially directed graph over nodes `0..n` (directed arcs and undirected edges).
///
/// The type does not enforce acyclicity of the directed part: a PDAG produced by a learner
/// from noisy tests may be inconsistent, and [`extend`] reports that.
#[derive(Debug, Clone, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(try_from = "PdagRepr", into = "PdagRepr")]
pub struct Pdag {
    parents: Vec<Vec<usize>>,
    children: Vec<Vec<usize>>,
    neighbors: Vec<Vec<usize>>,
}

/// Serialized form: node count, arcs and undirected edges.
#[derive(Serialize, Deserialize)]
struct PdagRepr {
    nodes: usize,
    directed: Vec<(usize, usize)>,
    undirected: Vec<(usize, usize)>,
}

impl From<Pdag> for PdagRepr {
    fn from(p: Pdag) -> Self {
        PdagRepr {
            nodes: p.n(),
            directed: p.directed_edges(),
            undirected: p.undirected_edges(),
        }
    }
}

impl TryFrom<PdagRepr> for Pdag {
    type Error = String;
    fn try_from(r: PdagRepr) -> std::result::Result<Self, String> {
        Pdag::from_edges(r.nodes, &r.directed, &r.undirected).map_err(|e| e.to_string())
    }
}

impl From<&Dag> for Pdag {
    fn from(d: &Dag) -> Self {
        Pdag::from_dag(d)
    }
}

fn remove_sorted(v: &mut Vec<usize>, x: usize) -> bool {
    match v.binary_search(&x) {
        Ok(i) => {
            v.remove(i);
            true
        }
        Err(_) => false,
    }
}

fn contains(v: &[usize], x: usize) -> bool {
    v.binary_search(&x).is_ok()
}

impl Pdag {
    /// The empty graph on `n` nodes.
    pub fn new(n: usize) -> Self {
        Pdag {
            parents: vec![Vec::new(); n],
            children: vec![Vec::new(); n],
            neighbors: vec![Vec::new(); n],
        }
    }

    /// The complete undirected graph on `n` nodes (the start of PC).
    pub fn complete_undirected(n: usize) -> Self {
        let mut p = Pdag::new(n);
        for a in 0..n {
            p.neighbors[a] = (0..n).filter(|&b| b != a).collect();
        }
        p
    }

    /// Builds a PDAG from arcs and undirected edges; fails on a node `>= n`, a self loop or
    /// a pair given twice.
    pub fn from_edges(
        n: usize,
        directed: &[(usize, usize)],
        undirected: &[(usize, usize)],
    ) -> Result<Self> {
        let mut p = Pdag::new(n);
        for &(a, b) in directed {
            p.add_directed(a, b)?;
        }
        for &(a, b) in undirected {
            p.add_undirected(a, b)?;
        }
        Ok(p)
    }

    /// The DAG as a PDAG with every arc directed.
    pub fn from_dag(d: &Dag) -> Self {
        let mut p = Pdag::new(d.n());
        for v in 0..d.n() {
            p.parents[v] = d.parents(v).to_vec();
            p.children[v] = d.children(v).to_vec();
        }
        p
    }

    /// The DAG when every edge is directed and the arcs are acyclic, else `None`.
    pub fn to_dag(&self) -> Option<Dag> {
        if self.neighbors.iter().any(|v| !v.is_empty()) {
            return None;
        }
        Dag::from_edges(self.n(), &self.directed_edges()).ok()
    }

    /// Number of nodes.
    pub fn n(&self) -> usize {
        self.parents.len()
    }

    /// Number of edges (arcs plus undirected edges).
    pub fn edge_count(&self) -> usize {
        self.parents.iter().map(Vec::len).sum::<usize>()
            + self.neighbors.iter().map(Vec::len).sum::<usize>() / 2
    }

    /// Sorted nodes with an arc into `v`.
    pub fn parents(&self, v: usize) -> &[usize] {
        &self.parents[v]
    }

    /// Sorted nodes `v` has an arc into.
    pub fn children(&self, v: usize) -> &[usize] {
        &self.children[v]
    }

    /// Sorted nodes joined to `v` by an undirected edge.
    pub fn neighbors(&self, v: usize) -> &[usize] {
        &self.neighbors[v]
    }

    /// All nodes adjacent to `v` by any edge, sorted.
    pub fn adjacents(&self, v: usize) -> Vec<usize> {
        let mut a: Vec<usize> = self.parents[v]
            .iter()
            .chain(&self.children[v])
            .chain(&self.neighbors[v])
            .copied()
            .collect();
        a.sort_unstable();
        a
    }

    /// Whether the arc `a -> b` is present.
    pub fn is_directed(&self, a: usize, b: usize) -> bool {
        contains(&self.parents[b], a)
    }

    /// Whether the undirected edge `a - b` is present.
    pub fn is_undirected(&self, a: usize, b: usize) -> bool {
        contains(&self.neighbors[a], b)
    }

    /// Whether `a` and `b` are joined by any edge.
    pub fn adjacent(&self, a: usize, b: usize) -> bool {
        self.is_directed(a, b) || self.is_directed(b, a) || self.is_undirected(a, b)
    }

    /// All arcs, sorted.
    pub fn directed_edges(&self) -> Vec<(usize, usize)> {
        let mut e: Vec<(usize, usize)> = self
            .children
            .iter()
            .enumerate()
            .flat_map(|(a, cs)| cs.iter().map(move |&b| (a, b)))
            .collect();
        e.sort_unstable();
        e
    }

    /// All undirected edges as `(a, b)` with `a < b`, sorted.
    pub fn undirected_edges(&self) -> Vec<(usize, usize)> {
        self.neighbors
            .iter()
            .enumerate()
            .flat_map(|(a, ns)| ns.iter().filter(move |&&b| b > a).map(move |&b| (a, b)))
            .collect()
    }

    /// The skeleton: every adjacent pair as `(a, b)` with `a < b`, sorted.
    pub fn skeleton(&self) -> Vec<(usize, usize)> {
        let mut e: Vec<(usize, usize)> = self
            .directed_edges()
            .into_iter()
            .map(|(a, b)| (a.min(b), a.max(b)))
            .chain(self.undirected_edges())
            .collect();
        e.sort_unstable();
        e
    }

    fn check_pair(&self, a: usize, b: usize) -> Result<()> {
        let n = self.n();
        if a >= n || b >= n || a == b {
            return Err(Error::inconsistent(format!(
                "edge ({a}, {b}) is not valid on {n} nodes"
            )));
        }
        if self.adjacent(a, b) {
            return Err(Error::inconsistent(format!(
                "nodes {a} and {b} are already joined by an edge"
            )));
        }
        Ok(())
    }

    /// Adds the arc `a -> b`; fails if the pair is invalid or already joined.
    pub fn add_directed(&mut self, a: usize, b: usize) -> Result<()> {
        self.check_pair(a, b)?;
        insert_sorted(&mut self.parents[b], a);
        insert_sorted(&mut self.children[a], b);
        Ok(())
    }

    /// Adds the undirected edge `a - b`; fails if the pair is invalid or already joined.
    pub fn add_undirected(&mut self, a: usize, b: usize) -> Result<()> {
        self.check_pair(a, b)?;
        insert_sorted(&mut self.neighbors[a], b);
        insert_sorted(&mut self.neighbors[b], a);
        Ok(())
    }

    /// Removes whatever edge joins `a` and `b`; returns whether there was one.
    pub fn remove(&mut self, a: usize, b: usize) -> bool {
        let mut any = false;
        if remove_sorted(&mut self.neighbors[a], b) {
            remove_sorted(&mut self.neighbors[b], a);
            any = true;
        }
        for (x, y) in [(a, b), (b, a)] {
            if remove_sorted(&mut self.parents[y], x) {
                remove_sorted(&mut self.children[x], y);
                any = true;
            }
        }
        any
    }

    /// Turns the undirected edge `a - b` into `a -> b`; returns false (and changes nothing)
    /// if `a - b` is not an undirected edge.
    pub fn orient(&mut self, a: usize, b: usize) -> bool {
        if !remove_sorted(&mut self.neighbors[a], b) {
            return false;
        }
        remove_sorted(&mut self.neighbors[b], a);
        insert_sorted(&mut self.parents[b], a);
        insert_sorted(&mut self.children[a], b);
        true
    }

    /// Whether a path `from -> ... -> to` of arcs exists (undirected edges not followed).
    pub fn has_directed_path(&self, from: usize, to: usize) -> bool {
        reachable(&self.children, from, to)
    }

    /// The v-structures `a -> c <- b` among the arcs (`a < b`, `a` and `b` not adjacent),
    /// as `(a, c, b)`, sorted.
    pub fn v_structures(&self) -> Vec<(usize, usize, usize)> {
        let mut out = Vec::new();
        for c in 0..self.n() {
            let ps = &self.parents[c];
            for (i, &a) in ps.iter().enumerate() {
                for &b in &ps[i + 1..] {
                    if !self.adjacent(a, b) {
                        out.push((a, c, b));
                    }
                }
            }
        }
        out.sort_unstable();
        out
    }
}

/// The v-structures `a -> c <- b` of a DAG (`a < b` not adjacent) as `(a, c, b)`, sorted.
pub fn v_structures(dag: &Dag) -> Vec<(usize, usize, usize)> {
    Pdag::from_dag(dag).v_structures()
}

/// Whether two DAGs over the same nodes are Markov equivalent: same skeleton and same
/// v-structures (Verma & Pearl 1990). DAGs over different node counts are not.
pub fn markov_equivalent(a: &Dag, b: &Dag) -> bool {
    let (pa, pb) = (Pdag::from_dag(a), Pdag::from_dag(b));
    a.n() == b.n() && pa.skeleton() == pb.skeleton() && pa.v_structures() == pb.v_structures()
}

/// The CPDAG (completed PDAG, essential graph) of a DAG, by Chickering's (1995) algorithm:
/// arcs are ordered (nodes in topological order; into each node, the highest-ordered parent
/// first), then labelled compelled or reversible in that order. Compelled arcs stay directed;
/// reversible ones become undirected.
pub fn cpdag(dag: &Dag) -> Pdag {
    let n = dag.n();
    let topo = dag.topological_order();
    let mut pos = vec![0usize; n];
    for (i, &v) in topo.iter().enumerate() {
        pos[v] = i;
    }
    // Order-Edges: every node y in topological order; its parents x, highest position first.
    let mut order: Vec<(usize, usize)> = Vec::with_capacity(dag.edge_count());
    for &y in &topo {
        let mut ps = dag.parents(y).to_vec();
        ps.sort_unstable_by_key(|&x| std::cmp::Reverse(pos[x]));
        order.extend(ps.into_iter().map(|x| (x, y)));
    }
    #[derive(Clone, Copy, PartialEq)]
    enum Label {
        Unknown,
        Compelled,
        Reversible,
    }
    // label[y][k] for the k-th parent of y (parents sorted, as in the Dag).
    let mut label: Vec<Vec<Label>> = (0..n)
        .map(|y| vec![Label::Unknown; dag.parents(y).len()])
        .collect();
    #[expect(
        clippy::unwrap_used,
        reason = "called only for arcs x→y of `dag`, so x is among y's sorted parents"
    )]
    let slot = |x: usize, y: usize| dag.parents(y).binary_search(&x).unwrap();
    for &(x, y) in &order {
        if label[y][slot(x, y)] != Label::Unknown {
            continue;
        }
        let mut done = false;
        for &w in dag.parents(x) {
            if label[x][slot(w, x)] != Label::Compelled {
                continue;
            }
            if !dag.has_edge(w, y) {
                // w -> x -> y with w, y not adjacent: x -> y and every arc into y compelled.
                for l in label[y].iter_mut() {
                    *l = Label::Compelled;
                }
                done = true;
                break;
            }
            let s = slot(w, y);
            label[y][s] = Label::Compelled;
        }
        if done {
            continue;
        }
        let other_parent = dag
            .parents(y)
            .iter()
            .any(|&z| z != x && !dag.has_edge(z, x) && !dag.has_edge(x, z));
        let l = if other_parent {
            Label::Compelled
        } else {
            Label::Reversible
        };
        for (k, lab) in label[y].iter_mut().enumerate() {
            if *lab == Label::Unknown || dag.parents(y)[k] == x {
                *lab = l;
            }
        }
    }
    let mut p = Pdag::new(n);
    for y in 0..n {
        for (k, &x) in dag.parents(y).iter().enumerate() {
            if label[y][k] == Label::Compelled {
                insert_sorted(&mut p.parents[y], x);
                insert_sorted(&mut p.children[x], y);
            } else {
                insert_sorted(&mut p.neighbors[x], y);
                insert_sorted(&mut p.neighbors[y], x);
            }
        }
    }
    p
}

/// Which of Meek's rules orient `a - b` into `a -> b` in `g` (1-based rule number), if any.
/// `free(c, a, b)` says whether the unshielded triple `c - a - b` may be used as a
/// non-collider (R1, R3 and R4 rest on one; R2 on acyclicity only).
fn meek_rule(
    g: &Pdag,
    a: usize,
    b: usize,
    free: &dyn Fn(usize, usize, usize) -> bool,
) -> Option<u8> {
    // R1: c -> a - b, c and b not adjacent (b -> a would make the collider c -> a <- b).
    if g.parents(a)
        .iter()
        .any(|&c| !g.adjacent(c, b) && free(c, a, b))
    {
        return Some(1);
    }
    // R2: a -> c -> b.
    if g.children(a).iter().any(|&c| g.is_directed(c, b)) {
        return Some(2);
    }
    // R3: a - c -> b and a - d -> b with c, d not adjacent (b -> a would force c -> a <- d).
    let cs: Vec<usize> = g
        .neighbors(a)
        .iter()
        .copied()
        .filter(|&c| g.is_directed(c, b))
        .collect();
    for (i, &c) in cs.iter().enumerate() {
        if cs[i + 1..]
            .iter()
            .any(|&d| !g.adjacent(c, d) && free(c, a, d))
        {
            return Some(3);
        }
    }
    // R4: a adjacent to c, c -> d -> b, c and b not adjacent (b -> a would force
    // c -> a <- b).
    for &d in g.parents(b) {
        for &c in g.parents(d) {
            if c != a && c != b && g.adjacent(a, c) && !g.adjacent(c, b) && free(c, a, b) {
                return Some(4);
            }
        }
    }
    None
}

/// Applies Meek's orientation rules R1–R4 to a fixpoint, in place; returns how many edges
/// were oriented.
///
/// For `a - b` the rules orient `a -> b` when: (R1) some `c -> a` has `c` not adjacent to
/// `b`; (R2) `a -> c -> b`; (R3) `a - c -> b` and `a - d -> b` with `c`, `d` not adjacent;
/// (R4) `c -> d -> b` with `c` adjacent to `a` and not to `b`. On a PDAG that has a
/// consistent extension (for example v-structures plus background knowledge) the result is
/// its maximally oriented graph; edges are visited in index order, so the result is also
/// deterministic on inconsistent input.
pub fn meek(g: &mut Pdag) -> usize {
    meek_with(g, &BTreeSet::new())
}

/// [`meek`] that never uses an *ambiguous* unshielded triple as a non-collider. R1, R3 and
/// R4 each conclude from a triple `c - a - b` (`c`, `b` not adjacent) that is not a
/// v-structure; the conclusion is skipped when that triple is in `ambiguous`, keyed
/// `(min(c, b), a, max(c, b))`. This is how the conservative and majority rules of PC
/// (Ramsey et al. 2006; Colombo & Maathuis 2014; pcalg's `udag2pdagRelaxed` with its
/// `unfVect`) leave undecided what an ambiguous triple would decide. With an empty set it
/// is [`meek`].
pub fn meek_with(g: &mut Pdag, ambiguous: &BTreeSet<(usize, usize, usize)>) -> usize {
    let free = |c: usize, a: usize, b: usize| !ambiguous.contains(&(c.min(b), a, c.max(b)));
    let mut oriented = 0;
    loop {
        let mut changed = false;
        for (a, b) in g.undirected_edges() {
            if !g.is_undirected(a, b) {
                continue;
            }
            if meek_rule(g, a, b, &free).is_some() {
                g.orient(a, b);
            } else if meek_rule(g, b, a, &free).is_some() {
                g.orient(b, a);
            } else {
                continue;
            }
            oriented += 1;
            changed = true;
        }
        if !changed {
            return oriented;
        }
    }
}

/// Dor & Tarsi's sink condition for `x` in the remaining graph `g`: no arc out of `x`, and
/// every undirected neighbour of `x` adjacent to all other nodes adjacent to `x`.
fn dor_tarsi_ok(g: &Pdag, x: usize) -> bool {
    if !g.children(x).is_empty() {
        return false;
    }
    let adj = g.adjacents(x);
    g.neighbors(x)
        .iter()
        .all(|&y| adj.iter().all(|&z| z == y || g.adjacent(y, z)))
}

/// Removes `x` from `g` after orienting all its edges into it in `out`.
fn eliminate(g: &mut Pdag, out: &mut Vec<(usize, usize)>, x: usize) {
    for y in g.adjacents(x) {
        out.push((y, x));
        g.remove(x, y);
    }
}

/// A consistent DAG extension of a PDAG (Dor & Tarsi 1992): same skeleton, every arc kept,
/// no v-structure that the PDAG does not already have, acyclic.
///
/// Repeatedly takes the smallest node that is a sink of the remaining graph and whose
/// undirected neighbours are adjacent to all its other neighbours, orients its undirected
/// edges into it and removes it. Fails with a clear error when no node qualifies (the PDAG
/// has a directed cycle, or orienting it would need a new v-structure).
pub fn extend(pdag: &Pdag) -> Result<Dag> {
    let n = pdag.n();
    let mut g = pdag.clone();
    let mut alive = vec![true; n];
    let mut arcs = Vec::with_capacity(pdag.edge_count());
    for _ in 0..n {
        let Some(x) = (0..n).find(|&x| alive[x] && dor_tarsi_ok(&g, x)) else {
            let left: Vec<String> = (0..n)
                .filter(|&x| alive[x] && !g.adjacents(x).is_empty())
                .map(|x| x.to_string())
                .collect();
            return Err(Error::inconsistent(format!(
                "the PDAG has no consistent DAG extension: among nodes {} none is a sink \
                 whose undirected neighbours are adjacent to all its other neighbours \
                 (a directed cycle, or an orientation that needs a new v-structure)",
                left.join(", ")
            )));
        };
        alive[x] = false;
        eliminate(&mut g, &mut arcs, x);
    }
    Dag::from_edges(n, &arcs).map_err(|e| Error::inconsistent(format!("extension: {e}")))
}

/// A DAG over the PDAG's skeleton that is a consistent extension whenever one exists (then
/// it equals [`extend`]); otherwise the closest Dor–Tarsi elimination: when no node meets
/// the sink condition, the sink (no arc out) with the fewest non-adjacent neighbour pairs
/// is taken, and failing any sink (a directed cycle) the node with the fewest arcs out, its
/// arcs out being reversed. Ties go to the smallest index. Always acyclic, skeleton kept.
#[expect(
    clippy::expect_used,
    reason = "each of the n rounds finds an alive node (the last fallback takes any), and the reverse elimination order is topological"
)]
pub fn extend_relaxed(pdag: &Pdag) -> Dag {
    let n = pdag.n();
    let mut g = pdag.clone();
    let mut alive = vec![true; n];
    let mut arcs = Vec::with_capacity(pdag.edge_count());
    let violations = |g: &Pdag, x: usize| -> usize {
        let adj = g.adjacents(x);
        g.neighbors(x)
            .iter()
            .map(|&y| adj.iter().filter(|&&z| z != y && !g.adjacent(y, z)).count())
            .sum()
    };
    for _ in 0..n {
        let x = (0..n)
            .find(|&x| alive[x] && dor_tarsi_ok(&g, x))
            .or_else(|| {
                (0..n)
                    .filter(|&x| alive[x] && g.children(x).is_empty())
                    .min_by_key(|&x| (violations(&g, x), x))
            })
            .or_else(|| {
                (0..n)
                    .filter(|&x| alive[x])
                    .min_by_key(|&x| (g.children(x).len(), x))
            })
            .expect("a node is left");
        alive[x] = false;
        eliminate(&mut g, &mut arcs, x);
    }
    // Each node's edges point into it at elimination: the reverse elimination order is a
    // topological order, so this cannot fail.
    Dag::from_edges(n, &arcs).expect("elimination order is acyclic")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dag(n: usize, e: &[(usize, usize)]) -> Dag {
        Dag::from_edges(n, e).unwrap()
    }

    #[test]
    fn chain_has_no_compelled_edges() {
        let c = cpdag(&dag(4, &[(0, 1), (1, 2), (2, 3)]));
        assert!(c.directed_edges().is_empty());
        assert_eq!(c.undirected_edges(), vec![(0, 1), (1, 2), (2, 3)]);
    }

    #[test]
    fn v_structure_is_compelled_and_propagates() {
        // 0 -> 2 <- 1, 2 -> 3: the collider is compelled and R1 compels 2 -> 3.
        let d = dag(4, &[(0, 2), (1, 2), (2, 3)]);
        let c = cpdag(&d);
        assert_eq!(c.directed_edges(), vec![(0, 2), (1, 2), (2, 3)]);
        assert!(c.undirected_edges().is_empty());
        assert_eq!(v_structures(&d), vec![(0, 2, 1)]);
        // A shielded collider is no v-structure: the triangle is fully reversible.
        let t = cpdag(&dag(3, &[(0, 2), (1, 2), (0, 1)]));
        assert!(t.directed_edges().is_empty());
        assert_eq!(t.undirected_edges().len(), 3);
    }

    #[test]
    fn meek_rules_one_to_four() {
        // R1: 0 -> 1 - 2.
        let mut g = Pdag::from_edges(3, &[(0, 1)], &[(1, 2)]).unwrap();
        assert_eq!(meek(&mut g), 1);
        assert!(g.is_directed(1, 2));
        // R2: 0 -> 1 -> 2, 0 - 2.
        let mut g = Pdag::from_edges(3, &[(0, 1), (1, 2)], &[(0, 2)]).unwrap();
        assert_eq!(meek(&mut g), 1);
        assert!(g.is_directed(0, 2));
        // R3: 0 - 1, 0 - 2, 0 - 3, 2 -> 1, 3 -> 1, 2 and 3 not adjacent.
        let mut g = Pdag::from_edges(4, &[(2, 1), (3, 1)], &[(0, 1), (0, 2), (0, 3)]).unwrap();
        assert_eq!(meek(&mut g), 1);
        assert!(g.is_directed(0, 1));
        assert!(g.is_undirected(0, 2) && g.is_undirected(0, 3));
        // R4 only: a=0, b=1, c=2, d=3: 0 - 1, 0 - 2, 0 - 3, 2 -> 3 -> 1, 2 and 1 not adjacent.
        let mut g = Pdag::from_edges(4, &[(2, 3), (3, 1)], &[(0, 1), (0, 2), (0, 3)]).unwrap();
        assert_eq!(meek_rule(&g, 0, 1, &|_, _, _| true), Some(4));
        assert_eq!(meek(&mut g), 1);
        assert!(g.is_directed(0, 1));
        assert!(g.is_undirected(0, 2) && g.is_undirected(0, 3));
        // Nothing applies to an undirected chain.
        let mut g = Pdag::from_edges(3, &[], &[(0, 1), (1, 2)]).unwrap();
        assert_eq!(meek(&mut g), 0);
    }

    #[test]
    fn meek_with_leaves_what_an_ambiguous_triple_would_decide() {
        let amb = |t: &[(usize, usize, usize)]| t.iter().copied().collect::<BTreeSet<_>>();
        // R1 on 0 -> 1 - 2 rests on the triple 0 - 1 - 2 (key (0, 1, 2)).
        let g0 = Pdag::from_edges(3, &[(0, 1)], &[(1, 2)]).unwrap();
        let mut g = g0.clone();
        assert_eq!(meek_with(&mut g, &amb(&[(0, 1, 2)])), 0);
        assert!(g.is_undirected(1, 2));
        // Another ambiguous triple does not stop it.
        let mut g = g0.clone();
        assert_eq!(meek_with(&mut g, &amb(&[(0, 2, 1)])), 1);
        assert!(g.is_directed(1, 2));
        // R2 rests on acyclicity only: 0 -> 1 -> 2, 0 - 2 is oriented whatever is ambiguous.
        let mut g = Pdag::from_edges(3, &[(0, 1), (1, 2)], &[(0, 2)]).unwrap();
        assert_eq!(meek_with(&mut g, &amb(&[(0, 1, 2)])), 1);
        assert!(g.is_directed(0, 2));
        // R3 on 0 - 1 rests on 2 - 0 - 3; R1 from 2 -> 1 does not apply (2, 3 adjacent to 0).
        let g3 = Pdag::from_edges(4, &[(2, 1), (3, 1)], &[(0, 1), (0, 2), (0, 3)]).unwrap();
        let mut g = g3.clone();
        assert_eq!(meek_with(&mut g, &amb(&[(2, 0, 3)])), 0);
        assert!(g.is_undirected(0, 1));
        // R4 on 0 - 1 (2 -> 3 -> 1, 0 adjacent to 2) rests on 2 - 0 - 1.
        let g4 = Pdag::from_edges(4, &[(2, 3), (3, 1)], &[(0, 1), (0, 2), (0, 3)]).unwrap();
        let mut g = g4.clone();
        assert_eq!(meek_with(&mut g, &amb(&[(1, 0, 2)])), 0);
        assert!(g.is_undirected(0, 1));
        let mut g = g4;
        assert_eq!(meek_with(&mut g, &BTreeSet::new()), 1);
    }

    #[test]
    fn extend_keeps_arcs_and_adds_no_v_structure() {
        let g = Pdag::from_edges(4, &[(0, 2), (1, 2)], &[(2, 3)]).unwrap();
        let d = extend(&g).unwrap();
        // 2 - 3 must become 2 -> 3 (3 -> 2 would add colliders 0 -> 2 <- 3, 1 -> 2 <- 3).
        assert_eq!(d.edges(), vec![(0, 2), (1, 2), (2, 3)]);
        // An undirected 4-cycle has no consistent extension.
        let c4 = Pdag::from_edges(4, &[], &[(0, 1), (1, 2), (2, 3), (0, 3)]).unwrap();
        let e = extend(&c4).unwrap_err();
        assert_eq!(e.kind(), crate::ErrorKind::Inconsistent, "{e}");
        assert!(e.to_string().contains("no consistent DAG extension"), "{e}");
        let r = extend_relaxed(&c4);
        assert_eq!(r.edge_count(), 4);
        // A directed cycle has none either.
        let cyc = Pdag::from_edges(3, &[(0, 1), (1, 2), (2, 0)], &[]).unwrap();
        assert!(extend(&cyc).is_err());
        let r = extend_relaxed(&cyc);
        assert_eq!(r.edge_count(), 3);
    }

    #[test]
    fn pdag_helpers_and_serde() {
        let mut g = Pdag::from_edges(4, &[(3, 0)], &[(2, 1)]).unwrap();
        assert_eq!(g.undirected_edges(), vec![(1, 2)]);
        assert_eq!(g.skeleton(), vec![(0, 3), (1, 2)]);
        assert!(g.adjacent(0, 3) && g.is_directed(3, 0) && !g.is_directed(0, 3));
        assert!(g.add_directed(1, 2).is_err());
        assert!(g.add_undirected(0, 0).is_err());
        assert!(g.add_directed(0, 9).is_err());
        assert_eq!(g.to_dag(), None);
        assert!(g.orient(2, 1));
        assert!(!g.orient(2, 1));
        assert_eq!(g.to_dag().unwrap().edges(), vec![(2, 1), (3, 0)]);
        let s = ron::to_string(&g).unwrap();
        let back: Pdag = ron::from_str(&s).unwrap();
        assert_eq!(back, g);
        assert!(g.remove(0, 3) && !g.remove(0, 3));
        assert_eq!(g.edge_count(), 1);
        assert!(
            ron::from_str::<Pdag>("(nodes: 2, directed: [(0, 1)], undirected: [(1, 0)])").is_err()
        );
    }
}
