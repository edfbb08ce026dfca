//! From an edge matrix to a DAG: threshold, expert edits, cycle-safe insertion, and the
//! automatic threshold of Scutari & Nagarajan (2013).
//!
//! Rule (ARCHITECTURE.md, "Data flow" and the `Thresholded` invariant): forced arcs first (a cycle among them is an error); then every arc
//! whose directed share is ≥ t, at most the stronger direction of each pair (on a tie the
//! direction from the node whose name sorts first), inserted in descending share (ties by
//! the names of (from, to), so the DAG does not depend on the column order),
//! skipping — and reporting — any that would close a cycle; forbidden arcs never.
//!
//! That is the [`Presence::Directed`] rule (the thesis's). The [`Presence::Undirected`]
//! rule, the default, is bnlearn's `averaged.network`: a pair is kept when its
//! undirected strength (share of runs with the arc in either direction) is ≥ t, and gets
//! its stronger direction. The two differ on arcs whose direction the data cannot decide
//! (reversible arcs of the equivalence class): an arc present in every run but oriented
//! 2:1 has directed share 0.67 and is dropped at t = 0.75 by the directed rule, kept (in its
//! majority direction) by the undirected one.

use serde::{Deserialize, Serialize};

use crate::network::dag::Dag;
use crate::{Error, Result};

/// What the threshold gives.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Thresholded {
    /// The DAG.
    pub dag: Dag,
    /// Arcs above the threshold that were skipped because they would close a cycle.
    pub skipped: Vec<(usize, usize)>,
}

/// What the threshold is compared with, per pair of nodes.
///
/// The default is [`Presence::Undirected`]: since every learner breaks ties by a seeded
/// order (ARCHITECTURE.md, "Determinism and column-order invariance"), a reversible arc
/// splits its runs between its two directions, and the directed rule would drop an arc that
/// every run found. Sessions saved before format version 2 meant `Directed` when they said
/// nothing and are migrated on read ([`crate::session::parse`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Presence {
    /// The stronger directed share (the thesis's rule).
    Directed,
    /// The undirected strength, share(i→j) + share(j→i), as bnlearn's `averaged.network`;
    /// the kept pair gets its stronger direction (the default).
    #[default]
    Undirected,
}

impl Presence {
    /// Parses `directed` or `undirected`.
    pub fn parse(s: &str) -> Result<Presence> {
        match s {
            "directed" => Ok(Presence::Directed),
            "undirected" => Ok(Presence::Undirected),
            _ => Err(Error::param(
                "",
                "presence",
                format!("'{s}'"),
                "'directed' or 'undirected'",
            )),
        }
    }
}

/// Applies threshold `t` to the directed shares `share[i][j]` (share of runs with i→j), with
/// the [`Presence::Directed`] rule.
pub fn threshold_dag(
    share: &[Vec<f64>],
    t: f64,
    forced: &[(usize, usize)],
    forbidden: &[(usize, usize)],
    names: &[String],
) -> Result<Thresholded> {
    threshold_dag_with(share, t, Presence::Directed, forced, forbidden, names)
}

/// Applies threshold `t` to the directed shares `share[i][j]` with the given presence rule.
pub fn threshold_dag_with(
    share: &[Vec<f64>],
    t: f64,
    presence: Presence,
    forced: &[(usize, usize)],
    forbidden: &[(usize, usize)],
    names: &[String],
) -> Result<Thresholded> {
    if !(0.0..=1.0).contains(&t) || t.is_nan() {
        return Err(Error::param("", "threshold", t, "in [0, 1]"));
    }
    let n = share.len();
    let mut dag = Dag::new(n);
    for &(a, b) in forced {
        if a >= n || b >= n {
            let name = |v: usize| {
                names
                    .get(v)
                    .filter(|_| v < n)
                    .map_or_else(|| format!("node {v} (of {n})"), |s| format!("'{s}'"))
            };
            return Err(Error::inconsistent(format!(
                "forced arc {} -> {} names a node the matrix does not have",
                name(a),
                name(b)
            )));
        }
        if forbidden.contains(&(a, b)) {
            return Err(Error::inconsistent(format!(
                "arc {} -> {} is both forced and forbidden",
                names[a], names[b]
            )));
        }
        dag.try_add_edge(a, b).map_err(|e| e.named(names))?;
    }
    // (strength compared with t, directed share, from, to)
    let mut cand: Vec<(f64, f64, usize, usize)> = Vec::new();
    for i in 0..n {
        for j in i + 1..n {
            let (sij, sji) = (share[i][j], share[j][i]);
            // On a tie the direction from the node whose name sorts first, so that the
            // result does not depend on the column order.
            let (a, b, s) = if sji > sij || (sji == sij && names[j] < names[i]) {
                (j, i, sji)
            } else {
                (i, j, sij)
            };
            let strength = pair_strength(sij, sji, presence);
            // A t of 0 keeps only arcs that appeared at all.
            if strength >= t && s > 0.0 {
                cand.push((strength, s, a, b));
            }
        }
    }
    cand.sort_by(|x, y| {
        y.0.total_cmp(&x.0)
            .then(y.1.total_cmp(&x.1))
            .then((&names[x.2], &names[x.3]).cmp(&(&names[y.2], &names[y.3])))
    });
    let mut skipped = Vec::new();
    for (_, _, a, b) in cand {
        if forbidden.contains(&(a, b)) || dag.adjacent(a, b) {
            continue;
        }
        if dag.try_add_edge(a, b).is_err() {
            skipped.push((a, b));
        }
    }
    Ok(Thresholded { dag, skipped })
}

/// The DAG as DOT (graph `graph`), each arc labelled with its directed share in `share`
/// to two decimals when a matrix is given (`bnlab ensemble -o`, `bnlab merge -o` and the
/// TUI's DOT export).
pub fn dot_with_shares(
    graph: &str,
    names: &[String],
    dag: &Dag,
    share: Option<&[Vec<f64>]>,
) -> String {
    let edges = dag.edges();
    let labels: Option<Vec<String>> = share.map(|m| {
        edges
            .iter()
            .map(|&(x, y)| format!("{:.2}", m[x][y]))
            .collect()
    });
    crate::network::dot::write_dot(graph, names, &edges, labels.as_deref())
}

/// The L1 threshold of Scutari & Nagarajan (2013).
///
/// `values` are the per-pair strengths that the threshold is compared with (here: for each
/// unordered pair, the share of its stronger direction, since that is what `threshold_dag`
/// keeps). With F̂ their empirical CDF, the threshold t minimises
/// ∫₀¹ |F̂(x) − F̂(t)| dx: the distance between F̂ and the ideal CDF of a perfectly stable
/// ensemble, whose strengths are all 0 or 1 with the same proportion of zeros. Candidates are
/// the observed values; the integral is exact for the step function F̂.
pub fn auto_threshold(values: &[f64]) -> f64 {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return 0.5;
    }
    v.sort_by(f64::total_cmp);
    let m = v.len() as f64;
    let mut distinct: Vec<f64> = v.clone();
    distinct.dedup();
    // F̂(x) = #{v ≤ x} / m, a step function; breakpoints at the distinct values.
    let cdf = |x: f64| v.partition_point(|&y| y <= x) as f64 / m;
    let l1 = |level: f64| -> f64 {
        // ∫₀¹ |F̂(x) − level| dx over the pieces between breakpoints.
        let mut pts = vec![0.0];
        pts.extend(distinct.iter().copied().filter(|&x| x > 0.0 && x < 1.0));
        pts.push(1.0);
        let mut s = 0.0;
        for w in pts.windows(2) {
            s += (cdf(w[0]) - level).abs() * (w[1] - w[0]);
        }
        s
    };
    // The ideal CDF at threshold t is F̂ just below t: the share of pairs that t drops.
    let mut best = (f64::INFINITY, 1.0);
    for &t in &distinct {
        let level = v.partition_point(|&y| y < t) as f64 / m;
        let d = l1(level);
        if d < best.0 - 1e-15 {
            best = (d, t);
        }
    }
    best.1
}

/// The value a pair's threshold test compares with under `presence`.
fn pair_strength(sij: f64, sji: f64, presence: Presence) -> f64 {
    match presence {
        Presence::Directed => sij.max(sji),
        // The two directions come from disjoint sets of runs, so the sum is at most 1 up
        // to rounding.
        Presence::Undirected => (sij + sji).min(1.0),
    }
}

/// For each unordered pair i < j, the larger of the two directed shares (the auto
/// threshold's input under the directed rule).
pub fn pair_strengths(share: &[Vec<f64>]) -> Vec<f64> {
    pair_strengths_with(share, Presence::Directed)
}

/// For each unordered pair i < j, the value the threshold is compared with under
/// `presence` (the auto threshold's input).
pub fn pair_strengths_with(share: &[Vec<f64>], presence: Presence) -> Vec<f64> {
    let n = share.len();
    let mut out = Vec::with_capacity(n * n.saturating_sub(1) / 2);
    for i in 0..n {
        for j in i + 1..n {
            out.push(pair_strength(share[i][j], share[j][i], presence));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn names(n: usize) -> Vec<String> {
        (0..n).map(|i| format!("N{i}")).collect()
    }

    #[test]
    fn keeps_stronger_direction_and_skips_cycles() {
        // 0->1 0.9, 1->2 0.8, 2->0 0.7 (would close a cycle), 1->0 0.1.
        let mut s = vec![vec![0.0; 3]; 3];
        s[0][1] = 0.9;
        s[1][0] = 0.1;
        s[1][2] = 0.8;
        s[2][0] = 0.7;
        let r = threshold_dag(&s, 0.5, &[], &[], &names(3)).unwrap();
        assert_eq!(r.dag.edges(), vec![(0, 1), (1, 2)]);
        assert_eq!(r.skipped, vec![(2, 0)]);
        let r = threshold_dag(&s, 0.85, &[], &[], &names(3)).unwrap();
        assert_eq!(r.dag.edges(), vec![(0, 1)]);
    }

    #[test]
    fn forced_first_forbidden_never() {
        let mut s = vec![vec![0.0; 3]; 3];
        s[0][1] = 0.9;
        s[1][2] = 0.8;
        let r = threshold_dag(&s, 0.5, &[(2, 0)], &[(0, 1)], &names(3)).unwrap();
        assert_eq!(r.dag.edges(), vec![(1, 2), (2, 0)]);
        // Forced arcs in a cycle are an error naming the cycle.
        let e = threshold_dag(&s, 0.5, &[(0, 1), (1, 0)], &[], &names(3)).unwrap_err();
        assert!(
            matches!(&e, crate::Error::Cycle { path, .. } if path == &["N1", "N0", "N1"]),
            "{e:?}"
        );
        let e = threshold_dag(&s, 1.5, &[], &[], &names(3)).unwrap_err();
        assert_eq!(e.kind(), crate::ErrorKind::BadParameter, "{e}");
    }

    #[test]
    fn auto_threshold_separates_a_bimodal_ensemble() {
        // Most pairs never appear, a few always, some noise in between.
        let mut v = vec![0.0; 40];
        v.extend([1.0, 1.0, 0.95, 0.9, 1.0, 0.1, 0.05, 0.15]);
        let t = auto_threshold(&v);
        assert!(t > 0.15 && t <= 0.9, "{t}");
        // Hand check: values {0 x2, 1 x2}: t = 1 keeps exactly the two ones.
        assert_eq!(auto_threshold(&[0.0, 0.0, 1.0, 1.0]), 1.0);
    }

    #[test]
    fn undirected_presence_keeps_a_reversible_arc_in_its_majority_direction() {
        // 0-1 in every run, oriented 0->1 in 2 of 3 (a reversible arc); 1->2 in 0.8.
        let mut s = vec![vec![0.0; 3]; 3];
        s[0][1] = 2.0 / 3.0;
        s[1][0] = 1.0 / 3.0;
        s[1][2] = 0.8;
        let d = threshold_dag(&s, 0.75, &[], &[], &names(3)).unwrap();
        assert_eq!(d.dag.edges(), vec![(1, 2)]);
        let u = threshold_dag_with(&s, 0.75, Presence::Undirected, &[], &[], &names(3)).unwrap();
        assert_eq!(u.dag.edges(), vec![(0, 1), (1, 2)]);
        // The auto threshold's input follows the rule: strengths of pairs (0,1), (0,2), (1,2).
        assert_eq!(pair_strengths(&s), vec![2.0 / 3.0, 0.0, 0.8]);
        assert_eq!(
            pair_strengths_with(&s, Presence::Undirected),
            vec![1.0, 0.0, 0.8]
        );
        // A perfect 50:50 split goes to the lower index first.
        s[0][1] = 0.5;
        s[1][0] = 0.5;
        let u = threshold_dag_with(&s, 0.9, Presence::Undirected, &[], &[], &names(3)).unwrap();
        assert_eq!(u.dag.edges(), vec![(0, 1)]);
        assert!(Presence::parse("sideways").is_err());
        assert_eq!(Presence::parse("undirected").unwrap(), Presence::Undirected);
    }

    proptest! {
        #[test]
        fn always_acyclic_and_monotone(raw in proptest::collection::vec(0.0f64..1.0, 36), t1 in 0.0f64..1.0, t2 in 0.0f64..1.0, undirected: bool) {
            let n = 6;
            // Directed shares of disjoint run sets: each pair's two shares sum to at most 1.
            let s: Vec<Vec<f64>> = (0..n).map(|i| (0..n).map(|j| if i == j { 0.0 } else { raw[i * n + j] / 2.0 }).collect()).collect();
            let presence = if undirected { Presence::Undirected } else { Presence::Directed };
            let (lo, hi) = if t1 < t2 { (t1, t2) } else { (t2, t1) };
            let a = threshold_dag_with(&s, lo, presence, &[], &[], &names(n)).unwrap();
            let b = threshold_dag_with(&s, hi, presence, &[], &[], &names(n)).unwrap();
            prop_assert_eq!(a.dag.topological_order().len(), n);
            if a.skipped.is_empty() && b.skipped.is_empty() {
                for e in b.dag.edges() {
                    prop_assert!(a.dag.has_edge(e.0, e.1));
                }
            }
        }
    }
}
