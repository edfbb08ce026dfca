//! `Dag`: a directed acyclic graph over nodes `0..n`, acyclic by construction.
//!
//! Like petgraph's `Acyclic`, the invariant lives in the type: [`Dag::try_add_edge`] refuses
//! an arc that would close a cycle and returns the whole cycle. Parent and child lists are
//! kept sorted so that equal graphs compare equal and iteration is deterministic.

use serde::{Deserialize, Serialize};

/// An arc `from -> to` would close a directed cycle; `path` runs `from -> to -> ... -> from`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CycleError {
    /// Tail of the refused arc.
    pub from: usize,
    /// Head of the refused arc.
    pub to: usize,
    /// The cycle, starting and ending at `from`.
    pub path: Vec<usize>,
}

impl CycleError {
    /// Turns the index cycle into the crate error, naming nodes with `names`.
    pub fn named(&self, names: &[String]) -> crate::Error {
        let name = |i: usize| names.get(i).cloned().unwrap_or_else(|| i.to_string());
        crate::Error::Cycle {
            from: name(self.from),
            to: name(self.to),
            path: self.path.iter().map(|&i| name(i)).collect(),
        }
    }
}

impl std::fmt::Display for CycleError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let p: Vec<String> = self.path.iter().map(|i| i.to_string()).collect();
        write!(
            f,
            "arc {} -> {} would close the cycle {}",
            self.from,
            self.to,
            p.join(" -> ")
        )
    }
}

impl std::error::Error for CycleError {}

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

    /// Builds a DAG from an arc list; fails on the first arc that closes a cycle or names a
    /// node `>= n` (reported as a cycle error with an empty path).
    pub fn from_edges(n: usize, edges: &[(usize, usize)]) -> Result<Self, CycleError> {
        let mut d = Dag::new(n);
        for &(a, b) in edges {
            if a >= n || b >= n {
                return Err(CycleError {
                    from: a,
                    to: b,
                    path: Vec::new(),
                });
            }
            d.try_add_edge(a, b)?;
        }
        Ok(d)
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

    /// Whether the arc `a -> b` is present.
    pub fn has_edge(&self, a: usize, b: usize) -> bool {
        self.parents[b].binary_search(&a).is_ok()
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
        let n = self.n();
        let mut prev = vec![usize::MAX; n];
        let mut queue = std::collections::VecDeque::new();
        prev[from] = from;
        queue.push_back(from);
        while let Some(v) = queue.pop_front() {
            for &c in &self.children[v] {
                if prev[c] == usize::MAX {
                    prev[c] = v;
                    if c == to {
                        let mut p = vec![to];
                        let mut x = to;
                        while x != from {
                            x = prev[x];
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
        a != b && !self.has_edge(a, b) && !self.has_path(b, a)
    }

    /// Adds `a -> b`, or returns the cycle it would close. Adding a present arc is a no-op.
    pub fn try_add_edge(&mut self, a: usize, b: usize) -> Result<(), CycleError> {
        if self.has_edge(a, b) {
            return Ok(());
        }
        if a == b {
            return Err(CycleError {
                from: a,
                to: b,
                path: vec![a, a],
            });
        }
        if let Some(back) = self.path(b, a) {
            let mut path = vec![a];
            path.extend(back);
            return Err(CycleError {
                from: a,
                to: b,
                path,
            });
        }
        insert_sorted(&mut self.parents[b], a);
        insert_sorted(&mut self.children[a], b);
        Ok(())
    }

    /// Removes `a -> b`; returns whether it was present.
    pub fn remove_edge(&mut self, a: usize, b: usize) -> bool {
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

    /// Whether reversing the present arc `a -> b` keeps the graph acyclic.
    pub fn can_reverse_edge(&self, a: usize, b: usize) -> bool {
        if !self.has_edge(a, b) {
            return false;
        }
        // After removing a->b, b->a closes a cycle iff a path a ~> b remains.
        let mut g = self.clone();
        g.remove_edge(a, b);
        !g.has_path(a, b)
    }

    /// Reverses `a -> b` into `b -> a`; on a cycle the graph is left unchanged.
    pub fn try_reverse_edge(&mut self, a: usize, b: usize) -> Result<(), CycleError> {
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

    /// Replaces the parents of `v` (used by learners that pick parent sets node by node).
    pub fn try_set_parents(&mut self, v: usize, parents: &[usize]) -> Result<(), CycleError> {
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

/// Inserts `x` into a sorted list unless present.
pub(crate) fn insert_sorted(v: &mut Vec<usize>, x: usize) {
    if let Err(i) = v.binary_search(&x) {
        v.insert(i, x);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn remap_moves_arcs_by_name_and_reports_missing_endpoints() {
        let names = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        let from = names(&["a", "b", "c"]);
        let d = Dag::from_edges(3, &[(0, 1), (1, 2)]).unwrap();
        let to = names(&["c", "x", "b", "a"]);
        let r = d
            .remap(&from, &to, |_, _| crate::Error::invalid("unused"))
            .unwrap();
        assert_eq!(r.n(), 4);
        assert_eq!(r.edges(), vec![(2, 0), (3, 2)]);
        // "c" is missing: the arc b -> c, endpoint c.
        let e = d
            .remap(&from, &names(&["a", "b"]), |(x, y), v| {
                crate::Error::invalid(format!("{x}->{y} lacks {v}"))
            })
            .unwrap_err();
        assert_eq!(e.to_string(), "1->2 lacks 2");
    }

    #[test]
    fn refuses_cycle_and_reports_whole_path() {
        let mut d = Dag::from_edges(4, &[(0, 1), (1, 2), (2, 3)]).unwrap();
        let e = d.try_add_edge(3, 0).unwrap_err();
        assert_eq!(e.path, vec![3, 0, 1, 2, 3]);
        assert_eq!(d.edge_count(), 3);
        let e = d.try_add_edge(2, 2).unwrap_err();
        assert_eq!(e.path, vec![2, 2]);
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
}
