//! Comparing a learned structure with the true one over the same nodes.
//!
//! The structural Hamming distance ([`shd`]) counts, over unordered pairs of nodes, missing
//! arcs (adjacent in the truth only), extra arcs (adjacent in the learned graph only) and
//! reversed arcs (adjacent in both, opposite directions); each counts 1 (ARCHITECTURE.md, "File formats").
//! [`cpdag_shd`] compares two PDAGs pair by pair: a pair counts 1 when the two graphs differ
//! in adjacency or in edge mark (`a -> b`, `b -> a` or `a - b`), as the SHD of CPDAGs in
//! pcalg and bnlearn. [`compare`] gathers both into a serializable [`Comparison`].

use serde::Serialize;

use crate::network::cpdag::{cpdag, Pdag};
use crate::network::dag::Dag;
use crate::{Error, Result};

/// A learned DAG compared with the true one.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Comparison {
    /// Structural Hamming distance: `missing + extra + reversed`.
    pub shd: usize,
    /// Number of true arcs whose pair is not adjacent in the learned DAG.
    pub missing: usize,
    /// Number of learned arcs whose pair is not adjacent in the true DAG.
    pub extra: usize,
    /// Number of pairs adjacent in both with opposite directions.
    pub reversed: usize,
    /// The missing arcs, as in the true DAG, sorted.
    pub missing_arcs: Vec<(usize, usize)>,
    /// The extra arcs, as in the learned DAG, sorted.
    pub extra_arcs: Vec<(usize, usize)>,
    /// The reversed arcs, as in the true DAG (the learned DAG has them the other way), sorted.
    pub reversed_arcs: Vec<(usize, usize)>,
    /// Whether the two DAGs are identical.
    pub exact: bool,
    /// SHD between the CPDAGs (see [`cpdag_shd`]): 0 iff the DAGs are Markov equivalent.
    pub cpdag_shd: usize,
}

impl Comparison {
    /// The comparison as JSON with arcs given by node names (`[["A","B"],..]`).
    pub fn to_json(&self, names: &[String]) -> serde_json::Value {
        let name = |i: usize| names.get(i).cloned().unwrap_or_else(|| i.to_string());
        let arcs = |a: &[(usize, usize)]| -> serde_json::Value {
            a.iter()
                .map(|&(x, y)| serde_json::json!([name(x), name(y)]))
                .collect()
        };
        serde_json::json!({
            "shd": self.shd,
            "missing": self.missing,
            "extra": self.extra,
            "reversed": self.reversed,
            "missing_arcs": arcs(&self.missing_arcs),
            "extra_arcs": arcs(&self.extra_arcs),
            "reversed_arcs": arcs(&self.reversed_arcs),
            "exact": self.exact,
            "cpdag_shd": self.cpdag_shd,
        })
    }
}

fn same_nodes(a: usize, b: usize) -> Result<()> {
    if a != b {
        return Err(Error::inconsistent(format!(
            "cannot compare graphs over different nodes: {a} learned, {b} true"
        )));
    }
    Ok(())
}

/// Compares a learned DAG with the true DAG; both over the same nodes `0..n`.
pub fn compare(learned: &Dag, truth: &Dag) -> Result<Comparison> {
    compare_with_cpdag(learned, &cpdag(learned), truth)
}

/// Like [`compare`], but the CPDAG-SHD uses `learned_cpdag` (for example the PDAG a
/// constraint-based learner returned) instead of the CPDAG of `learned`.
pub fn compare_with_cpdag(learned: &Dag, learned_cpdag: &Pdag, truth: &Dag) -> Result<Comparison> {
    same_nodes(learned.n(), truth.n())?;
    same_nodes(learned_cpdag.n(), truth.n())?;
    let missing_arcs: Vec<(usize, usize)> = truth
        .edges()
        .into_iter()
        .filter(|&(a, b)| !learned.adjacent(a, b))
        .collect();
    let extra_arcs: Vec<(usize, usize)> = learned
        .edges()
        .into_iter()
        .filter(|&(a, b)| !truth.adjacent(a, b))
        .collect();
    let reversed_arcs: Vec<(usize, usize)> = truth
        .edges()
        .into_iter()
        .filter(|&(a, b)| learned.has_edge(b, a))
        .collect();
    let (missing, extra, reversed) = (missing_arcs.len(), extra_arcs.len(), reversed_arcs.len());
    Ok(Comparison {
        shd: missing + extra + reversed,
        missing,
        extra,
        reversed,
        missing_arcs,
        extra_arcs,
        reversed_arcs,
        exact: learned == truth,
        cpdag_shd: cpdag_shd(learned_cpdag, &cpdag(truth))?,
    })
}

/// SHD between two DAGs over the same nodes: missing + extra + reversed over unordered pairs.
pub fn shd(learned: &Dag, truth: &Dag) -> Result<usize> {
    Ok(compare_with_cpdag(learned, &Pdag::new(learned.n()), truth)?.shd)
}

/// The mark of the edge between `a < b`: 0 none, 1 `a -> b`, 2 `b -> a`, 3 `a - b`.
fn mark(g: &Pdag, a: usize, b: usize) -> u8 {
    if g.is_directed(a, b) {
        1
    } else if g.is_directed(b, a) {
        2
    } else if g.is_undirected(a, b) {
        3
    } else {
        0
    }
}

/// SHD between two PDAGs over the same nodes: the number of unordered pairs whose edges
/// differ (absent vs present, or a different mark among `a -> b`, `b -> a`, `a - b`).
pub fn cpdag_shd(a: &Pdag, b: &Pdag) -> Result<usize> {
    same_nodes(a.n(), b.n())?;
    let mut pairs = a.skeleton();
    pairs.extend(b.skeleton());
    pairs.sort_unstable();
    pairs.dedup();
    Ok(pairs
        .into_iter()
        .filter(|&(x, y)| mark(a, x, y) != mark(b, x, y))
        .count())
}

/// Skeleton differences between a learned and a true graph.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct SkeletonDiff {
    /// Pairs adjacent only in the truth, as `(a, b)` with `a < b`, sorted.
    pub missing: Vec<(usize, usize)>,
    /// Pairs adjacent only in the learned graph, as `(a, b)` with `a < b`, sorted.
    pub extra: Vec<(usize, usize)>,
}

/// Skeleton differences of two PDAGs over the same nodes.
pub fn skeleton_diff(learned: &Pdag, truth: &Pdag) -> Result<SkeletonDiff> {
    same_nodes(learned.n(), truth.n())?;
    let missing = truth
        .skeleton()
        .into_iter()
        .filter(|&(a, b)| !learned.adjacent(a, b))
        .collect();
    let extra = learned
        .skeleton()
        .into_iter()
        .filter(|&(a, b)| !truth.adjacent(a, b))
        .collect();
    Ok(SkeletonDiff { missing, extra })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dag(n: usize, e: &[(usize, usize)]) -> Dag {
        Dag::from_edges(n, e).unwrap()
    }

    #[test]
    fn hand_computed_shd() {
        // Truth: 0->1, 1->2, 3->2 (v-structure at 2). Learned: 1->0 (reversed), 1->2, 0->3
        // (extra), 3->2 missing.
        let truth = dag(4, &[(0, 1), (1, 2), (3, 2)]);
        let learned = dag(4, &[(1, 0), (1, 2), (0, 3)]);
        let c = compare(&learned, &truth).unwrap();
        assert_eq!(c.missing_arcs, vec![(3, 2)]);
        assert_eq!(c.extra_arcs, vec![(0, 3)]);
        assert_eq!(c.reversed_arcs, vec![(0, 1)]);
        assert_eq!((c.missing, c.extra, c.reversed, c.shd), (1, 1, 1, 3));
        assert!(!c.exact);
        // CPDAG(truth): 0-1, 1->2, 3->2. CPDAG(learned): chain 3-0-1-2 all undirected.
        // Pairs: {0,1} same (undirected), {1,2} directed vs undirected, {2,3} missing,
        // {0,3} extra: 3.
        assert_eq!(c.cpdag_shd, 3);
        assert_eq!(shd(&learned, &truth).unwrap(), 3);
        let j = c.to_json(&["A".into(), "B".into(), "C".into(), "D".into()]);
        assert_eq!(j["reversed_arcs"], serde_json::json!([["A", "B"]]));
        assert_eq!(j["shd"], 3);
    }

    #[test]
    fn equivalent_dags_have_zero_cpdag_shd() {
        let a = dag(3, &[(0, 1), (1, 2)]);
        let b = dag(3, &[(2, 1), (1, 0)]);
        let c = compare(&b, &a).unwrap();
        assert_eq!(c.shd, 2);
        assert_eq!(c.reversed, 2);
        assert_eq!(c.cpdag_shd, 0);
        let same = compare(&a, &a).unwrap();
        assert!(same.exact && same.shd == 0 && same.cpdag_shd == 0);
        // A collider differs from the chain in both marks: 0->1<-2 vs 0-1-2.
        let v = dag(3, &[(0, 1), (2, 1)]);
        assert_eq!(compare(&v, &a).unwrap().cpdag_shd, 2);
        assert_eq!(compare(&v, &a).unwrap().shd, 1);
    }

    #[test]
    fn pdag_shd_marks_and_errors() {
        let a = Pdag::from_edges(3, &[(0, 1)], &[(1, 2)]).unwrap();
        let b = Pdag::from_edges(3, &[(1, 0)], &[(0, 2)]).unwrap();
        // {0,1} other direction, {1,2} missing in b, {0,2} extra in b.
        assert_eq!(cpdag_shd(&a, &b).unwrap(), 3);
        let d = skeleton_diff(&b, &a).unwrap();
        assert_eq!((d.missing, d.extra), (vec![(1, 2)], vec![(0, 2)]));
        let e = compare(&dag(2, &[]), &dag(3, &[])).unwrap_err();
        assert_eq!(e.kind(), crate::ErrorKind::Inconsistent, "{e}");
        assert!(e.to_string().contains("different nodes"), "{e}");
        assert!(cpdag_shd(&a, &Pdag::new(4)).is_err());
    }
}
