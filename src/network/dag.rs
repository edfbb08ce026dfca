//! `Dag`: a directed acyclic graph over nodes `0..n`, acyclic by construction.
//!
//! Like petgraph's `Acyclic`, the invariant lives in the type: [`Dag::try_add_edge`] refuses
//! an arc that would close a cycle and returns the whole cycle. Parent and child lists are
//! kept sorted so that equal graphs compare equal and iteration is deterministic.
//!
//! Building is near-linear in the arcs: [`Dag::from_edges`] checks a whole arc list with one
//! topological sort (and a binary search over prefixes only to name the first arc that
//! closes a cycle), and the cycle search of [`Dag::try_add_edge`] costs what it visits, not
//! the graph's size.

use serde::{Deserialize, Serialize};

/// Why a [`Dag`] refused a change; the graph is unchanged. Indices are the graph's;
/// [`DagError::named`] turns it into the crate [`Error`](crate::Error) with node names.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum DagError {
    /// The arc `from -> to` would close a directed cycle; `path` runs
    /// `from -> to -> ... -> from`.
    #[error("arc {from} -> {to} would close the cycle {}", join(path))]
    Cycle {
        /// Tail of the refused arc.
        from: usize,
        /// Head of the refused arc.
        to: usize,
        /// The cycle, starting and ending at `from`.
        path: Vec<usize>,
    },
    /// An arc `node -> node`.
    #[error("arc {node} -> {node} is a self-loop (a DAG has none)")]
    SelfLoop {
        /// The node.
        node: usize,
    },
    /// An arc names a node that is not in the graph.
    #[error("node {node} is out of range: the graph has {n} nodes")]
    OutOfRange {
        /// The index given.
        node: usize,
        /// The graph's node count.
        n: usize,
    },
}

#[cfg(test)]
thread_local! {
    /// Cells allocated and nodes visited by graph building on this thread (tests measure
    /// that building is linear with it, not with a clock).
    static WORK: std::cell::Cell<u64> = const { std::cell::Cell::new(0) };
}

/// Counts `k` units of building work (tests only).
#[inline]
fn work(_k: usize) {
    #[cfg(test)]
    WORK.with(|w| w.set(w.get() + _k as u64));
}

fn join(path: &[usize]) -> String {
    let p: Vec<String> = path.iter().map(|i| i.to_string()).collect();
    p.join(" -> ")
}

impl DagError {
    /// The crate error for this refusal, naming nodes with `names` (an index without a name
    /// is shown as the number): a cycle becomes [`Error::Cycle`](crate::Error::Cycle) with
    /// the whole path, a self-loop [`Error::SelfLoop`](crate::Error::SelfLoop), an
    /// out-of-range node [`Error::Unknown`](crate::Error::Unknown) of kind `node`.
    pub fn named(&self, names: &[String]) -> crate::Error {
        let name = |i: usize| names.get(i).cloned().unwrap_or_else(|| i.to_string());
        match self {
            DagError::Cycle { from, to, path } => crate::Error::Cycle {
                from: name(*from),
                to: name(*to),
                path: path.iter().map(|&i| name(i)).collect(),
            },
            DagError::SelfLoop { node } => crate::Error::SelfLoop { node: name(*node) },
            DagError::OutOfRange { node, n } => crate::Error::Unknown {
                kind: "node",
                name: node.to_string(),
                hint: Some(match n {
                    0 => "the graph has no nodes".to_string(),
                    n => format!("the graph has {n} nodes, 0 to {}", n - 1),
                }),
            },
        }
    }
}

impl From<DagError> for crate::Error {
    /// The crate error with nodes shown as their indices (use [`DagError::named`] where the
    /// names are at hand).
    fn from(e: DagError) -> Self {
        e.named(&[])
    }
}

/// A directed acyclic graph over nodes `0..n`.
#[derive(Debug, Clone, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(try_from = "DagRepr", into = "DagRepr")]
pub struct Dag {
    parents: Vec<Vec<usize>>,
    children: Vec<Vec<usize>>,
}

/// Serialized form: node count and arc list; checked for acyclicity on load.
#[derive(Serialize, Deserialize)]
struct DagRepr {
    nodes: usize,
    arcs: Vec<(usize, usize)>,
}

impl From<Dag> for DagRepr {
    fn from(d: Dag) -> Self {
        DagRepr {
            nodes: d.n(),
            arcs: d.edges(),
        }
    }
}

impl TryFrom<DagRepr> for Dag {
    type Error = String;
    fn try_from(r: DagRepr) -> Result<Self, String> {
        Dag::from_edges(r.nodes, &r.arcs).map_err(|e| e.to_string())
    }
}

impl Dag {
    /// The empty graph on `n` nodes.
    pub fn new(n: usize) -> Self {
        Dag {
            parents: vec![Vec::new(); n],
            children: vec![Vec::new(); n],
        }
    }

    /// Builds a DAG from an arc list; fails on the first arc that names a node `>= n`, is a
    /// self-loop or closes a cycle (the error arc-by-arc [`Dag::try_add_edge`] would give).
    pub fn from_edges(n: usize, edges: &[(usize, usize)]) -> Result<Self, DagError> {
        Dag::from_edges_at(n, edges).map_err(|(_, e)| e)
    }

    /// [`Dag::from_edges`], with the index of the failing arc in `edges`. Near-linear in the
    /// arcs: one pass for ranges and self-loops, one topological sort (Kahn) of the whole
    /// list, and only when that finds a cycle, a binary search over prefixes (log m more
    /// sorts) for the first arc that closes one.
    pub fn from_edges_at(n: usize, edges: &[(usize, usize)]) -> Result<Self, (usize, DagError)> {
        let probe = Dag::new(n);
        let first_bad = edges.iter().position(|&(a, b)| a >= n || b >= n || a == b);
        let good = &edges[..first_bad.unwrap_or(edges.len())];
        if !acyclic(n, good) {
            // The shortest cyclic prefix ends with the first arc that closes a cycle.
            let (mut lo, mut hi) = (0, good.len()); // edges[..lo] acyclic, edges[..hi] not
            while hi - lo > 1 {
                let mid = lo + (hi - lo) / 2;
                if acyclic(n, &good[..mid]) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            let k = hi - 1;
            let mut d = Dag::bulk(n, &good[..k]);
            #[expect(
                clippy::unwrap_used,
                reason = "the bisection found that edge k closes a cycle over the first k edges"
            )]
            return Err((k, d.try_add_edge(good[k].0, good[k].1).unwrap_err()));
        }
        if let Some(k) = first_bad {
            let (a, b) = edges[k];
            let e = probe
                .check_node(a)
                .and_then(|()| probe.check_node(b))
                .err()
                .unwrap_or(DagError::SelfLoop { node: a });
            return Err((k, e));
        }
        Ok(Dag::bulk(n, edges))
    }

    /// The graph of an acyclic arc list with nodes in range (duplicates count once), built
    /// without a cycle check.
    fn bulk(n: usize, edges: &[(usize, usize)]) -> Dag {
        let mut d = Dag::new(n);
        work(n + edges.len());
        for &(a, b) in edges {
            d.parents[b].push(a);
            d.children[a].push(b);
        }
        for l in d.parents.iter_mut().chain(d.children.iter_mut()) {
            l.sort_unstable();
            l.dedup();
        }
        d
    }

    /// Fails unless `v` is a node of the graph.
    fn check_node(&self, v: usize) -> Result<(), DagError> {
        if v < self.n() {
            Ok(())
        } else {
            Err(DagError::OutOfRange {
                node: v,
                n: self.n(),
            })
        }
    }

    /// Number of nodes.
    pub fn n(&self) -> usize {
        self.parents.len()
    }

    /// Number of arcs.
    pub fn edge_count(&self) -> usize {
        self.parents.iter().map(Vec::len).sum()
    }

    /// Sorted parents of `v`.
    pub fn parents(&self, v: usize) -> &[usize] {
        &self.parents[v]
    }

    /// Sorted children of `v`.
    pub fn children(&self, v: usize) -> &[usize] {
        &self.children[v]
    }

    /// Whether the arc `a -> b` is present (false for a node out of range).
    pub fn has_edge(&self, a: usize, b: usize) -> bool {
        self.parents
            .get(b)
            .is_some_and(|ps| ps.binary_search(&a).is_ok())
    }

    /// Whether `a -> b` or `b -> a` is present.
    pub fn adjacent(&self, a: usize, b: usize) -> bool {
        self.has_edge(a, b) || self.has_edge(b, a)
    }

    /// All arcs, sorted by (from, to).
    pub fn edges(&self) -> Vec<(usize, usize)> {
        let mut e: Vec<(usize, usize)> = self
            .children
            .iter()
            .enumerate()
            .flat_map(|(a, cs)| cs.iter().map(move |&b| (a, b)))
            .collect();
        e.sort_unstable();
        e
    }

    /// A directed path `from -> ... -> to` if one exists (breadth first, so a shortest one).
    pub fn path(&self, from: usize, to: usize) -> Option<Vec<usize>> {
        if from == to {
            return Some(vec![from]);
        }
        // The predecessors of the visited nodes only: the search costs what it visits, not
        // the graph's size (adding an arc below a fresh node is O(1)).
        let mut prev: hashbrown::HashMap<usize, usize, foldhash::fast::FixedState> =
            hashbrown::HashMap::with_hasher(foldhash::fast::FixedState::default());
        let mut queue = std::collections::VecDeque::new();
        prev.insert(from, from);
        queue.push_back(from);
        while let Some(v) = queue.pop_front() {
            work(1 + self.children[v].len());
            for &c in &self.children[v] {
                if let hashbrown::hash_map::Entry::Vacant(e) = prev.entry(c) {
                    e.insert(v);
                    if c == to {
                        let mut p = vec![to];
                        let mut x = to;
                        while x != from {
                            x = prev[&x];
                            p.push(x);
                        }
                        p.reverse();
                        return Some(p);
                    }
                    queue.push_back(c);
                }
            }
        }
        None
    }

    /// Whether a directed path `from -> ... -> to` exists (depth first with an explicit stack).
    pub fn has_path(&self, from: usize, to: usize) -> bool {
        reachable(&self.children, from, to)
    }

    /// Whether adding `a -> b` keeps the graph acyclic (and `a != b`).
    pub fn can_add_edge(&self, a: usize, b: usize) -> bool {
        a != b && a < self.n() && b < self.n() && !self.has_edge(a, b) && !self.has_path(b, a)
    }

    /// Adds `a -> b`, or says why not (a node out of range, a self-loop, or the whole
    /// cycle it would close). Adding a present arc is a no-op.
    pub fn try_add_edge(&mut self, a: usize, b: usize) -> Result<(), DagError> {
        self.check_node(a)?;
        self.check_node(b)?;
        if self.has_edge(a, b) {
            return Ok(());
        }
        if a == b {
            return Err(DagError::SelfLoop { node: a });
        }
        if let Some(back) = self.path(b, a) {
            let mut path = vec![a];
            path.extend(back);
            return Err(DagError::Cycle {
                from: a,
                to: b,
                path,
            });
        }
        insert_sorted(&mut self.parents[b], a);
        insert_sorted(&mut self.children[a], b);
        Ok(())
    }

    /// Removes `a -> b`; returns whether it was present (false for a node out of range).
    pub fn remove_edge(&mut self, a: usize, b: usize) -> bool {
        if !self.has_edge(a, b) {
            return false;
        }
        match self.parents[b].binary_search(&a) {
            Ok(i) => {
                self.parents[b].remove(i);
                if let Ok(j) = self.children[a].binary_search(&b) {
                    self.children[a].remove(j);
                }
                true
            }
            Err(_) => false,
        }
    }

    /// Whether reversing the present arc `a -> b` keeps the graph acyclic: after removing
    /// `a -> b`, `b -> a` closes a cycle iff a path `a ~> b` remains, i.e. a path that does
    /// not start with the arc itself. Searched in place, without copying the graph (tabu's
    /// `perturb_arcs` calls it per arc; hill climbing's main step and `legal_moves` use
    /// their own reachability bitsets).
    pub fn can_reverse_edge(&self, a: usize, b: usize) -> bool {
        self.has_edge(a, b) && !reachable_skipping(&self.children, a, b)
    }

    /// Reverses `a -> b` into `b -> a`; on a cycle the graph is left unchanged. Reversing an
    /// absent arc is a no-op.
    pub fn try_reverse_edge(&mut self, a: usize, b: usize) -> Result<(), DagError> {
        self.check_node(a)?;
        self.check_node(b)?;
        if !self.remove_edge(a, b) {
            return Ok(());
        }
        if let Err(e) = self.try_add_edge(b, a) {
            insert_sorted(&mut self.parents[b], a);
            insert_sorted(&mut self.children[a], b);
            return Err(e);
        }
        Ok(())
    }

    /// Replaces the parents of `v` (used by learners that pick parent sets node by node);
    /// on an error (a node out of range, a self-loop, a cycle) the graph is unchanged.
    pub fn try_set_parents(&mut self, v: usize, parents: &[usize]) -> Result<(), DagError> {
        self.check_node(v)?;
        for &p in parents {
            self.check_node(p)?;
        }
        let old: Vec<usize> = self.parents[v].clone();
        for &p in &old {
            self.remove_edge(p, v);
        }
        for &p in parents {
            if let Err(e) = self.try_add_edge(p, v) {
                for &q in parents {
                    self.remove_edge(q, v);
                }
                for &q in &old {
                    insert_sorted(&mut self.parents[v], q);
                    insert_sorted(&mut self.children[q], v);
                }
                return Err(e);
            }
        }
        Ok(())
    }

    /// A topological order (Kahn's algorithm, smallest index first among ready nodes).
    pub fn topological_order(&self) -> Vec<usize> {
        let n = self.n();
        let mut indeg: Vec<usize> = self.parents.iter().map(Vec::len).collect();
        let mut ready: std::collections::BinaryHeap<std::cmp::Reverse<usize>> = (0..n)
            .filter(|&v| indeg[v] == 0)
            .map(std::cmp::Reverse)
            .collect();
        let mut order = Vec::with_capacity(n);
        while let Some(std::cmp::Reverse(v)) = ready.pop() {
            order.push(v);
            for &c in &self.children[v] {
                indeg[c] -= 1;
                if indeg[c] == 0 {
                    ready.push(std::cmp::Reverse(c));
                }
            }
        }
        debug_assert_eq!(order.len(), n, "Dag invariant broken");
        order
    }

    /// The Markov blanket of `v`: its parents, its children and its children's other
    /// parents, sorted.
    pub fn markov_blanket(&self, v: usize) -> Vec<usize> {
        let mut mb: Vec<usize> = self.parents(v).to_vec();
        for &c in self.children(v) {
            mb.push(c);
            mb.extend(self.parents(c).iter().copied().filter(|&p| p != v));
        }
        mb.sort_unstable();
        mb.dedup();
        mb
    }

    /// Ancestors of `v` (not including `v`).
    pub fn ancestors(&self, v: usize) -> Vec<usize> {
        let mut seen = vec![false; self.n()];
        let mut stack = vec![v];
        while let Some(x) = stack.pop() {
            for &p in &self.parents[x] {
                if !seen[p] {
                    seen[p] = true;
                    stack.push(p);
                }
            }
        }
        (0..self.n()).filter(|&i| seen[i]).collect()
    }

    /// The same arcs over another node list: node `v` (named `from[v]`) becomes the node of
    /// the same name in `to`, in arc order. An arc with an endpoint `to` does not have is
    /// the error `missing((a, b), v)` (`v` the first absent endpoint, indices into `from`); a
    /// cycle (impossible when `to` holds each name once) is a cycle error over `to`'s names.
    pub fn remap(
        &self,
        from: &[String],
        to: &[String],
        missing: impl Fn((usize, usize), usize) -> crate::Error,
    ) -> crate::Result<Dag> {
        let at = |v: usize| to.iter().position(|x| *x == from[v]);
        let mut d = Dag::new(to.len());
        for (a, b) in self.edges() {
            let (x, y) = match (at(a), at(b)) {
                (Some(x), Some(y)) => (x, y),
                (None, _) => return Err(missing((a, b), a)),
                (_, None) => return Err(missing((a, b), b)),
            };
            d.try_add_edge(x, y).map_err(|e| e.named(to))?;
        }
        Ok(d)
    }

    /// The subgraph induced by `nodes`, renumbered `0..nodes.len()` in the given order.
    pub fn induced(&self, nodes: &[usize]) -> Dag {
        let mut pos = vec![usize::MAX; self.n()];
        for (i, &v) in nodes.iter().enumerate() {
            pos[v] = i;
        }
        let mut d = Dag::new(nodes.len());
        for (i, &v) in nodes.iter().enumerate() {
            for &p in &self.parents[v] {
                if pos[p] != usize::MAX {
                    insert_sorted(&mut d.parents[i], pos[p]);
                    insert_sorted(&mut d.children[pos[p]], i);
                }
            }
        }
        d
    }
}

/// Whether the arcs (nodes in range) on `n` nodes have no directed cycle: Kahn's algorithm,
/// O(n + m), duplicates allowed.
fn acyclic(n: usize, edges: &[(usize, usize)]) -> bool {
    work(2 * n + 2 * edges.len());
    let mut indeg = vec![0u32; n];
    let mut start = vec![0usize; n + 1];
    for &(a, b) in edges {
        indeg[b] += 1;
        start[a + 1] += 1;
    }
    for v in 0..n {
        start[v + 1] += start[v];
    }
    let mut next = start.clone();
    let mut heads = vec![0usize; edges.len()];
    for &(a, b) in edges {
        heads[next[a]] = b;
        next[a] += 1;
    }
    let mut ready: Vec<usize> = (0..n).filter(|&v| indeg[v] == 0).collect();
    let mut done = 0;
    while let Some(v) = ready.pop() {
        done += 1;
        for &c in &heads[start[v]..start[v + 1]] {
            indeg[c] -= 1;
            if indeg[c] == 0 {
                ready.push(c);
            }
        }
    }
    done == n
}

/// Whether `to` is reachable from `from` along `children` lists (depth first, explicit stack).
/// Shared by [`Dag`] and the PDAG type, whose arcs are stored the same way.
pub(crate) fn reachable(children: &[Vec<usize>], from: usize, to: usize) -> bool {
    if from == to {
        return true;
    }
    let mut seen = vec![false; children.len()];
    let mut stack = vec![from];
    seen[from] = true;
    while let Some(v) = stack.pop() {
        for &c in &children[v] {
            if c == to {
                return true;
            }
            if !seen[c] {
                seen[c] = true;
                stack.push(c);
            }
        }
    }
    false
}

/// Whether `to` is reachable from `from` along `children` lists without using the arc
/// `from -> to` itself (depth first, explicit stack): the check for reversing that arc.
fn reachable_skipping(children: &[Vec<usize>], from: usize, to: usize) -> bool {
    let mut seen = vec![false; children.len()];
    let mut stack = vec![from];
    seen[from] = true;
    while let Some(v) = stack.pop() {
        for &c in &children[v] {
            if c == to {
                if v == from {
                    continue; // the arc being reversed
                }
                return true;
            }
            if !seen[c] {
                seen[c] = true;
                stack.push(c);
            }
        }
    }
    false
}

/// Inserts `x` into a sorted list unless present.
pub(crate) fn insert_sorted(v: &mut Vec<usize>, x: usize) {
    if let Err(i) = v.binary_search(&x) {
        v.insert(i, x);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The building work (cells allocated, nodes visited) of `f`.
    fn work_of(f: impl FnOnce()) -> u64 {
        WORK.with(|w| w.set(0));
        f();
        WORK.with(|w| w.get())
    }

    /// Building a graph is near-linear in its arcs: a 20 000-node chain given in order and
    /// in reverse, a star and a dense layered graph each cost at most 64 (n + m) log2(m)
    /// units of work (a per-arc n-sized allocation made it n * m), and the graphs are the
    /// ones arc-by-arc insertion builds.
    #[test]
    fn building_a_graph_is_near_linear_in_its_arcs() {
        let n = 20_000;
        let chain: Vec<(usize, usize)> = (1..n).map(|i| (i - 1, i)).collect();
        let mut reversed = chain.clone();
        reversed.reverse();
        let star: Vec<(usize, usize)> = (1..n).rev().map(|i| (0, i)).collect();
        let layered: Vec<(usize, usize)> = (0..n - 8)
            .flat_map(|i| (1..=4).map(move |d| (i + 8 - 2 * d, i + 8)))
            .collect();
        for (what, arcs) in [
            ("chain", &chain),
            ("reversed chain", &reversed),
            ("star", &star),
            ("layered", &layered),
        ] {
            let mut built = None;
            let w = work_of(|| built = Some(Dag::from_edges(n, arcs).unwrap()));
            let m = arcs.len();
            let bound = 64 * (n + m) as u64 * (m as f64).log2().ceil() as u64;
            assert!(w <= bound, "{what}: work {w} > {bound}");
            let built = built.unwrap();
            assert_eq!(built.edge_count(), m, "{what}");
            for &(a, b) in arcs.iter() {
                assert!(built.has_edge(a, b), "{what}");
            }
        }
        // One arc at a time onto a growing chain (a DOT or BIF reader's order) is linear too.
        let mut d = Dag::new(n);
        let w = work_of(|| {
            for &(a, b) in &chain {
                d.try_add_edge(a, b).unwrap();
            }
        });
        assert!(w <= 64 * 2 * n as u64, "try_add_edge: work {w}");
    }

    /// The bulk build reports the same first failing arc as arc-by-arc insertion, with the
    /// whole cycle.
    #[test]
    fn bulk_building_reports_the_first_bad_arc() {
        let arcs = [(0, 1), (1, 2), (2, 3), (5, 9), (3, 0), (2, 2)];
        let mut d = Dag::new(6);
        let one_by_one = arcs.iter().find_map(|&(a, b)| d.try_add_edge(a, b).err());
        assert_eq!(Dag::from_edges(6, &arcs).err(), one_by_one);
        assert!(matches!(
            one_by_one,
            Some(DagError::OutOfRange { node: 9, .. })
        ));
        let arcs = [(0, 1), (1, 2), (2, 3), (3, 0), (2, 2)];
        assert_eq!(
            Dag::from_edges_at(6, &arcs).err(),
            Some((
                3,
                DagError::Cycle {
                    from: 3,
                    to: 0,
                    path: vec![3, 0, 1, 2, 3]
                }
            ))
        );
        let arcs = [(0, 1), (1, 1), (1, 0)];
        assert_eq!(
            Dag::from_edges_at(2, &arcs).err(),
            Some((1, DagError::SelfLoop { node: 1 }))
        );
        // Duplicates are one arc, as try_add_edge treats them.
        let d = Dag::from_edges(3, &[(0, 1), (0, 1), (1, 2)]).unwrap();
        assert_eq!(d.edges(), vec![(0, 1), (1, 2)]);
    }

    #[test]
    fn remap_moves_arcs_by_name_and_reports_missing_endpoints() {
        let names = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        let from = names(&["a", "b", "c"]);
        let d = Dag::from_edges(3, &[(0, 1), (1, 2)]).unwrap();
        let to = names(&["c", "x", "b", "a"]);
        let r = d
            .remap(&from, &to, |_, _| crate::Error::inconsistent("unused"))
            .unwrap();
        assert_eq!(r.n(), 4);
        assert_eq!(r.edges(), vec![(2, 0), (3, 2)]);
        // "c" is missing: the arc b -> c, endpoint c.
        let e = d
            .remap(&from, &names(&["a", "b"]), |(x, y), v| {
                crate::Error::inconsistent(format!("{x}->{y} lacks {v}"))
            })
            .unwrap_err();
        assert_eq!(e.to_string(), "1->2 lacks 2");
    }

    #[test]
    fn refuses_cycle_and_reports_whole_path() {
        let mut d = Dag::from_edges(4, &[(0, 1), (1, 2), (2, 3)]).unwrap();
        let e = d.try_add_edge(3, 0).unwrap_err();
        assert_eq!(
            e,
            DagError::Cycle {
                from: 3,
                to: 0,
                path: vec![3, 0, 1, 2, 3]
            }
        );
        assert_eq!(d.edge_count(), 3);
        assert_eq!(
            d.try_add_edge(2, 2).unwrap_err(),
            DagError::SelfLoop { node: 2 }
        );
    }

    #[test]
    fn out_of_range_nodes_are_their_own_error_not_a_panic() {
        let mut d = Dag::from_edges(3, &[(0, 1)]).unwrap();
        let before = d.clone();
        let oor = DagError::OutOfRange { node: 5, n: 3 };
        assert_eq!(d.try_add_edge(0, 5).unwrap_err(), oor);
        assert_eq!(d.try_add_edge(5, 0).unwrap_err(), oor);
        assert_eq!(d.try_reverse_edge(5, 0).unwrap_err(), oor);
        assert_eq!(d.try_set_parents(5, &[0]).unwrap_err(), oor);
        assert_eq!(d.try_set_parents(2, &[0, 5]).unwrap_err(), oor);
        assert_eq!(d, before);
        assert_eq!(
            Dag::from_edges(2, &[(0, 2)]).unwrap_err(),
            DagError::OutOfRange { node: 2, n: 2 }
        );
        // Named: an unknown node, not a cycle with an empty path.
        let names: Vec<String> = ["a", "b", "c"].iter().map(|s| s.to_string()).collect();
        let e = oor.named(&names);
        assert_eq!(e.kind(), crate::ErrorKind::Unknown);
        assert_eq!(
            e.to_string(),
            "unknown node '5' (the graph has 3 nodes, 0 to 2)"
        );
        let e = DagError::SelfLoop { node: 1 }.named(&names);
        assert!(
            matches!(&e, crate::Error::SelfLoop { node } if node == "b"),
            "{e:?}"
        );
        let e = Dag::from_edges(3, &[(0, 1), (1, 2), (2, 0)])
            .unwrap_err()
            .named(&names);
        match e {
            crate::Error::Cycle { from, to, path } => {
                assert_eq!((from.as_str(), to.as_str()), ("c", "a"));
                assert_eq!(path, ["c", "a", "b", "c"]);
            }
            e => panic!("expected a cycle, got {e:?}"),
        }
    }

    #[test]
    fn topological_order_respects_arcs() {
        let d = Dag::from_edges(5, &[(4, 0), (0, 2), (3, 2), (2, 1)]).unwrap();
        let order = d.topological_order();
        let pos: Vec<usize> = (0..5)
            .map(|v| order.iter().position(|&x| x == v).unwrap())
            .collect();
        for (a, b) in d.edges() {
            assert!(pos[a] < pos[b]);
        }
        assert_eq!(order, vec![3, 4, 0, 2, 1]);
    }

    #[test]
    fn reverse_refuses_cycle_and_leaves_graph() {
        let mut d = Dag::from_edges(3, &[(0, 1), (1, 2), (0, 2)]).unwrap();
        assert!(!d.can_reverse_edge(0, 2));
        let before = d.clone();
        assert!(d.try_reverse_edge(0, 2).is_err());
        assert_eq!(d, before);
        assert!(d.can_reverse_edge(1, 2));
        d.try_reverse_edge(1, 2).unwrap();
        assert!(d.has_edge(2, 1) && !d.has_edge(1, 2));
    }

    #[test]
    fn set_parents_rolls_back_on_cycle() {
        let mut d = Dag::from_edges(3, &[(0, 1), (1, 2)]).unwrap();
        let before = d.clone();
        assert!(d.try_set_parents(0, &[2]).is_err());
        assert_eq!(d, before);
        d.try_set_parents(2, &[0]).unwrap();
        assert_eq!(d.parents(2), &[0]);
        assert!(!d.has_edge(1, 2));
    }

    #[test]
    fn serde_round_trip_checks_acyclicity() {
        let d = Dag::from_edges(3, &[(0, 1), (1, 2)]).unwrap();
        let s = ron::to_string(&d).unwrap();
        let back: Dag = ron::from_str(&s).unwrap();
        assert_eq!(d, back);
        let bad = "(nodes: 2, arcs: [(0, 1), (1, 0)])";
        assert!(ron::from_str::<Dag>(bad).is_err());
    }

    #[test]
    fn induced_subgraph_renumbers() {
        let d = Dag::from_edges(4, &[(0, 1), (1, 2), (3, 2)]).unwrap();
        let s = d.induced(&[2, 3, 1]);
        assert_eq!(s.edges(), vec![(1, 0), (2, 0)]);
    }

    /// One change to a graph, for the property test.
    #[derive(Debug, Clone)]
    enum Op {
        Add(usize, usize),
        Remove(usize, usize),
        Reverse(usize, usize),
        SetParents(usize, Vec<usize>),
    }

    /// Acyclicity by brute force, independent of `Dag`'s own search: repeatedly delete a
    /// node without incoming arcs; a cycle is what remains.
    fn acyclic_brute(n: usize, arcs: &[(usize, usize)]) -> bool {
        let mut alive = vec![true; n];
        for _ in 0..n {
            let Some(v) =
                (0..n).find(|&v| alive[v] && !arcs.iter().any(|&(a, b)| b == v && alive[a]))
            else {
                return false;
            };
            alive[v] = false;
        }
        true
    }

    fn op(n: usize) -> impl proptest::strategy::Strategy<Value = Op> {
        use proptest::prelude::*;
        // Indices up to n (one past the end) so that out-of-range nodes are exercised too.
        let i = 0..=n;
        prop_oneof![
            4 => (i.clone(), i.clone()).prop_map(|(a, b)| Op::Add(a, b)),
            1 => (i.clone(), i.clone()).prop_map(|(a, b)| Op::Remove(a, b)),
            2 => (i.clone(), i.clone()).prop_map(|(a, b)| Op::Reverse(a, b)),
            2 => (i.clone(), proptest::collection::vec(i, 0..4))
                .prop_map(|(v, ps)| Op::SetParents(v, ps)),
        ]
    }

    fn ops() -> impl proptest::strategy::Strategy<Value = (usize, Vec<Op>)> {
        use proptest::prelude::*;
        (1usize..8).prop_flat_map(|n| (Just(n), proptest::collection::vec(op(n), 0..60)))
    }

    proptest::proptest! {
        /// Random sequences of add, remove, reverse and set-parents keep every graph acyclic
        /// (checked by brute force), a refused change leaves the graph as it was, an
        /// accepted one does what it says, and `can_add_edge` / `can_reverse_edge` agree
        /// with trying the change.
        #[test]
        fn random_changes_keep_the_graph_acyclic((n, ops) in ops()) {
            let mut d = Dag::new(n);
            for op in ops {
                let before = d.clone();
                let in_range = |v: usize| v < n;
                match &op {
                    Op::Add(a, b) => {
                        let (a, b) = (*a, *b);
                        let r = d.try_add_edge(a, b);
                        if in_range(a) && in_range(b) {
                            let mut arcs = before.edges();
                            arcs.push((a, b));
                            let ok = a != b && acyclic_brute(n, &arcs);
                            proptest::prop_assert_eq!(r.is_ok(), ok, "{:?} on {:?}", op, before.edges());
                            proptest::prop_assert_eq!(
                                before.can_add_edge(a, b),
                                ok && !before.has_edge(a, b)
                            );
                            if ok {
                                proptest::prop_assert!(d.has_edge(a, b));
                            }
                        } else {
                            proptest::prop_assert!(matches!(r, Err(DagError::OutOfRange { .. })), "{:?}", r);
                        }
                    }
                    Op::Remove(a, b) => {
                        let had = before.has_edge(*a, *b);
                        proptest::prop_assert!(in_range(*a) && in_range(*b) || !had);
                        proptest::prop_assert_eq!(d.remove_edge(*a, *b), had);
                        proptest::prop_assert!(!d.has_edge(*a, *b));
                        if !(in_range(*a) && in_range(*b)) {
                            proptest::prop_assert!(!before.can_add_edge(*a, *b));
                            proptest::prop_assert!(!before.can_reverse_edge(*a, *b));
                        }
                    }
                    Op::Reverse(a, b) => {
                        let (a, b) = (*a, *b);
                        let r = d.try_reverse_edge(a, b);
                        if !(in_range(a) && in_range(b)) {
                            proptest::prop_assert!(matches!(r, Err(DagError::OutOfRange { .. })), "{:?}", r);
                        } else if before.has_edge(a, b) {
                            let mut arcs: Vec<_> =
                                before.edges().into_iter().filter(|&e| e != (a, b)).collect();
                            arcs.push((b, a));
                            let ok = acyclic_brute(n, &arcs);
                            proptest::prop_assert_eq!(r.is_ok(), ok);
                            proptest::prop_assert_eq!(before.can_reverse_edge(a, b), ok);
                            if ok {
                                proptest::prop_assert!(d.has_edge(b, a) && !d.has_edge(a, b));
                            }
                        } else {
                            proptest::prop_assert!(r.is_ok());
                            proptest::prop_assert!(!before.can_reverse_edge(a, b));
                        }
                    }
                    Op::SetParents(v, ps) => {
                        let r = d.try_set_parents(*v, ps);
                        if in_range(*v) && ps.iter().all(|&p| in_range(p)) {
                            let mut arcs: Vec<_> =
                                before.edges().into_iter().filter(|&(_, c)| c != *v).collect();
                            arcs.extend(ps.iter().map(|&p| (p, *v)));
                            let ok = !ps.contains(v) && acyclic_brute(n, &arcs);
                            proptest::prop_assert_eq!(r.is_ok(), ok);
                            if ok {
                                let mut want = ps.clone();
                                want.sort_unstable();
                                want.dedup();
                                proptest::prop_assert_eq!(d.parents(*v), &want[..]);
                            }
                        } else {
                            proptest::prop_assert!(matches!(r, Err(DagError::OutOfRange { .. })), "{:?}", r);
                        }
                    }
                }
                // Every graph stays acyclic and its parent and child lists agree and stay
                // sorted.
                let arcs = d.edges();
                proptest::prop_assert!(acyclic_brute(n, &arcs), "cycle in {:?}", arcs);
                for x in 0..n {
                    proptest::prop_assert!(d.parents(x).windows(2).all(|w| w[0] < w[1]));
                    proptest::prop_assert!(d.children(x).windows(2).all(|w| w[0] < w[1]));
                    for &c in d.children(x) {
                        proptest::prop_assert!(d.parents(c).contains(&x));
                    }
                }
                proptest::prop_assert_eq!(
                    arcs.len(),
                    (0..n).map(|x| d.parents(x).len()).sum::<usize>()
                );
            }
        }

        /// A refused change leaves the graph exactly as it was.
        #[test]
        fn refused_changes_leave_the_graph_unchanged((n, ops) in ops()) {
            let mut d = Dag::new(n);
            for op in ops {
                let before = d.clone();
                let r = match &op {
                    Op::Add(a, b) => d.try_add_edge(*a, *b),
                    Op::Remove(a, b) => {
                        if *a < n && *b < n {
                            d.remove_edge(*a, *b);
                        }
                        Ok(())
                    }
                    Op::Reverse(a, b) => d.try_reverse_edge(*a, *b),
                    Op::SetParents(v, ps) => d.try_set_parents(*v, ps),
                };
                if r.is_err() {
                    proptest::prop_assert_eq!(&d, &before, "{:?}", op);
                }
            }
        }
    }
}
