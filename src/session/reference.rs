//! Networks to compare: a DOT or BIF file, or a session's thresholded DAG with its edge
//! matrix, read by one function ([`read_network`]) for `bnlab compare`, `bnlab show` and the
//! TUI's DAG pane; matching two networks' node sets by name ([`align`], [`over_names`]);
//! and what `bnlab compare` reports ([`compare_networks`]: the SHD and CPDAG SHD, the arcs
//! only in either network and reversed, and, for two sessions, the edge-matrix cells that
//! differ most); the reference a session's DAG is compared with ([`session_reference`],
//! [`load_reference`], [`reference_for`]) and the highlights of its drawing
//! ([`session_marks`]), shared by the TUI's DAG pane and `bnlab report`.

use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::ensemble::EdgeMatrix;
use crate::ensemble::Presence;
use crate::network::compare::{compare, Comparison};
use crate::network::dag::Dag;
use crate::network::dot::read_structure;
use crate::network::draw::{Highlight, Marks};
use crate::session::compute::{resolve, threshold_matrix, truth_dag, ThresholdSettings};
use crate::session::model::Session;
// The setting lives with the session model (a field of `Session`); re-exported here.
pub use crate::session::model::Reference;
use crate::{Error, Result};

/// The kind of file a network was read from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// A DOT (or `.gv`) structure.
    Dot,
    /// A BIF network (its structure).
    Bif,
    /// A session: the DAG its edge matrix and edge settings give.
    Session,
}

impl Format {
    /// The name printed for it.
    pub fn name(self) -> &'static str {
        match self {
            Format::Dot => "DOT",
            Format::Bif => "BIF",
            Format::Session => "session",
        }
    }
}

/// A network read from a file.
#[derive(Debug, Clone, PartialEq)]
pub struct Network {
    /// The file.
    pub path: PathBuf,
    /// Its format.
    pub format: Format,
    /// Node names (a session's: the names of its edge matrix).
    pub names: Vec<String>,
    /// The structure.
    pub dag: Dag,
    /// A session's edge matrix (over `names`).
    pub matrix: Option<EdgeMatrix>,
}

/// The DAG a session's stored edge matrix and edge settings give (the threshold, its rule,
/// the forced and forbidden arcs): what the TUI's DAG pane shows for it, computed by the one
/// threshold step ([`threshold_matrix`]). `None` when the session has learned nothing yet.
pub fn session_dag(s: &Session) -> Result<Option<(Dag, EdgeMatrix)>> {
    let Some(matrix) = s.results.as_ref().and_then(|r| r.edge_matrix.clone()) else {
        return Ok(None);
    };
    let names = &matrix.names;
    let index = |arcs: &[(String, String)], what: &str| -> Result<Vec<(usize, usize)>> {
        arcs.iter()
            .map(|(a, b)| {
                let at = |n: &String| {
                    names.iter().position(|x| x == n).ok_or_else(|| {
                        Error::inconsistent(format!(
                            "{what} arc {a} -> {b} names {n}, which the edge matrix does not have"
                        ))
                    })
                };
                Ok((at(a)?, at(b)?))
            })
            .collect()
    };
    let forced = index(&s.edges.forced, "forced")?;
    let forbidden = index(&s.edges.forbidden, "forbidden")?;
    let settings = ThresholdSettings {
        threshold: s.edges.threshold,
        presence: s.edges.presence,
        forced: &forced,
        forbidden: &forbidden,
    };
    let out = threshold_matrix(&matrix, names, &settings, None)?;
    Ok(Some((out.thresholded.dag, matrix)))
}

/// Reads a network: a DOT (`.dot`, `.gv`) or BIF file, or a session (`.ron`), whose DAG is
/// [`session_dag`]'s. Errors name the file.
pub fn read_network(path: &Path) -> Result<Network> {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    if ext == "ron" {
        let s = crate::session::load(path)?;
        let in_file = |e: Error| Error::inconsistent(format!("{}: {e}", path.display()));
        let (dag, matrix) = session_dag(&s).map_err(in_file)?.ok_or_else(|| {
            Error::no_data(format!(
                "{}: the session has no edge matrix yet, so no DAG (learn in the TUI and save, \
                 or run bnlab replay {} --update)",
                path.display(),
                path.display()
            ))
        })?;
        return Ok(Network {
            path: path.to_path_buf(),
            format: Format::Session,
            names: matrix.names.clone(),
            dag,
            matrix: Some(matrix),
        });
    }
    let (names, dag) = read_structure(path).map_err(|e| match ext.as_str() {
        "bif" | "dot" | "gv" => e,
        _ => Error::bad_param(format!(
            "{}: unknown network format (expected a .dot, .gv, .bif or session .ron file)",
            path.display()
        )),
    })?;
    Ok(Network {
        path: path.to_path_buf(),
        format: if ext == "bif" {
            Format::Bif
        } else {
            Format::Dot
        },
        names,
        dag,
        matrix: None,
    })
}

/// The arcs of `dag` (over `from`) between nodes that `to` also has, over `to`'s indices,
/// and which of `to`'s nodes `from` has.
pub fn over_names(dag: &Dag, from: &[String], to: &[String]) -> (Dag, Vec<bool>) {
    let at: Vec<Option<usize>> = from
        .iter()
        .map(|n| to.iter().position(|x| x == n))
        .collect();
    let mut d = Dag::new(to.len());
    for (a, b) in dag.edges() {
        if let (Some(x), Some(y)) = (at[a], at[b]) {
            // A subgraph of a DAG: never a cycle (names are unique in `to`).
            let _ = d.try_add_edge(x, y);
        }
    }
    let covered = to.iter().map(|n| from.contains(n)).collect();
    (d, covered)
}

/// Two networks over the nodes they share.
#[derive(Debug, Clone, PartialEq)]
pub struct Aligned {
    /// The shared node names, in the first network's order.
    pub names: Vec<String>,
    /// The first network over `names`.
    pub a: Dag,
    /// The second network over `names`.
    pub b: Dag,
    /// Nodes only the first network has, in its order.
    pub only_a: Vec<String>,
    /// Nodes only the second network has, in its order.
    pub only_b: Vec<String>,
}

/// The two networks over the nodes they share (arcs touching other nodes are left out).
pub fn align(a: &Network, b: &Network) -> Aligned {
    let names: Vec<String> = a
        .names
        .iter()
        .filter(|n| b.names.contains(n))
        .cloned()
        .collect();
    let only = |x: &Network, y: &Network| -> Vec<String> {
        x.names
            .iter()
            .filter(|n| !y.names.contains(n))
            .cloned()
            .collect()
    };
    Aligned {
        a: over_names(&a.dag, &a.names, &names).0,
        b: over_names(&b.dag, &b.names, &names).0,
        only_a: only(a, b),
        only_b: only(b, a),
        names,
    }
}

/// The network a DAG is compared with, read for the DAG's nodes.
#[derive(Debug, Clone, PartialEq)]
pub struct ReferenceNet {
    /// How it is named: `truth`, or the file's name.
    pub label: String,
    /// Its arcs between the DAG's nodes (node indices of the edge matrix).
    pub dag: Dag,
    /// Per DAG node: whether the reference has it (arcs touching the others are not
    /// compared).
    pub covered: Vec<bool>,
    /// Nodes of the reference the DAG does not have.
    pub only_reference: Vec<String>,
}

/// What a session's DAG is compared with: its `reference` setting, or, absent, the truth
/// when it has one (else nothing).
pub fn session_reference(s: &Session) -> Reference {
    s.reference.clone().unwrap_or(if s.truth.is_some() {
        Reference::Truth
    } else {
        Reference::Off
    })
}

/// Reads the reference file `path` (relative to `base`, the session's folder) for a DAG over
/// `names`: its arcs between those nodes, which of them it has and which of its nodes the
/// DAG lacks. A file with none of the DAG's nodes is an error.
pub fn reference_for(base: &Path, path: &str, names: &[String]) -> Result<ReferenceNet> {
    let file = resolve(base, path);
    let net = read_network(&file)?;
    let (dag, covered) = over_names(&net.dag, &net.names, names);
    if !covered.iter().any(|c| *c) {
        return Err(Error::inconsistent(format!(
            "{path} has none of the DAG's nodes"
        )));
    }
    let label = Path::new(path)
        .file_name()
        .map_or(path.to_string(), |f| f.to_string_lossy().into_owned());
    Ok(ReferenceNet {
        label,
        dag,
        covered,
        only_reference: net
            .names
            .iter()
            .filter(|n| !names.contains(n))
            .cloned()
            .collect(),
    })
}

/// The network the session's DAG over `names` is compared with ([`session_reference`]):
/// `None` for none, the truth ([`truth_dag`], labelled `truth`) or the file
/// ([`reference_for`]). `base` is the session file's folder.
pub fn load_reference(s: &Session, base: &Path, names: &[String]) -> Result<Option<ReferenceNet>> {
    match session_reference(s) {
        Reference::Off => Ok(None),
        Reference::Truth => Ok(truth_dag(s, base, names)?.map(|dag| ReferenceNet {
            label: "truth".into(),
            dag,
            covered: vec![true; names.len()],
            only_reference: Vec::new(),
        })),
        Reference::File(path) => reference_for(base, &path, names).map(Some),
    }
}

/// The highlights of the session's DAG `dag` over `names` (the edge matrix's nodes), as the
/// TUI's DAG pane and `bnlab report` draw it: the evaluation target and its Markov blanket,
/// the forced arcs (those whose share or strength, by the session's presence rule, is below
/// the stored threshold marked so), and the comparison with `reference` (its arcs over
/// `names`, and which nodes it covers).
pub fn session_marks(
    s: &Session,
    dag: &Dag,
    names: &[String],
    reference: Option<(&Dag, Option<&[bool]>)>,
) -> Marks {
    let idx = |n: &str| names.iter().position(|x| x == n);
    let target = crate::session::compute::target(s).and_then(|t| idx(&t));
    let forced: Vec<(usize, usize)> = s
        .edges
        .forced
        .iter()
        .filter_map(|(a, b)| Some((idx(a)?, idx(b)?)))
        .collect();
    let r = s.results.as_ref();
    let below: Vec<(usize, usize)> = match (
        r.and_then(|r| r.edge_matrix.as_ref()),
        r.and_then(|r| r.threshold),
    ) {
        (Some(m), Some(t)) => forced
            .iter()
            .copied()
            .filter(|&(a, b)| {
                let v = match s.edges.presence {
                    Presence::Directed => m.share[a][b],
                    Presence::Undirected => m.strength(a, b),
                };
                v < t
            })
            .collect(),
        _ => Vec::new(),
    };
    Marks::new(
        dag,
        &Highlight {
            target,
            forced: &forced,
            below: &below,
            reference: reference.map(|c| c.0),
            covered: reference.and_then(|c| c.1),
        },
    )
}

/// An edge-matrix cell whose shares differ between two sessions.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CellDifference {
    /// The arc's tail.
    pub from: String,
    /// The arc's head.
    pub to: String,
    /// Its share in the first session's matrix.
    pub a: f64,
    /// Its share in the second session's matrix.
    pub b: f64,
}

/// The `top` cells (directed arcs between the `names` both matrices have) whose shares
/// differ most, by absolute difference, then by the names' order in `names`; cells with
/// equal shares are left out.
pub fn matrix_differences(
    a: &EdgeMatrix,
    b: &EdgeMatrix,
    names: &[String],
    top: usize,
) -> Vec<CellDifference> {
    let at = |m: &EdgeMatrix, n: &String| m.names.iter().position(|x| x == n);
    let idx: Vec<(usize, usize)> = names
        .iter()
        .filter_map(|n| Some((at(a, n)?, at(b, n)?)))
        .collect();
    let mut cells: Vec<(f64, usize, usize, f64, f64)> = Vec::new();
    for (i, &(ai, bi)) in idx.iter().enumerate() {
        for (j, &(aj, bj)) in idx.iter().enumerate() {
            if i == j {
                continue;
            }
            let (x, y) = (a.share[ai][aj], b.share[bi][bj]);
            if x != y {
                cells.push(((x - y).abs(), i, j, x, y));
            }
        }
    }
    cells.sort_by(|p, q| q.0.total_cmp(&p.0).then((p.1, p.2).cmp(&(q.1, q.2))));
    cells
        .into_iter()
        .take(top)
        .map(|(_, i, j, x, y)| CellDifference {
            from: names[i].clone(),
            to: names[j].clone(),
            a: x,
            b: y,
        })
        .collect()
}

/// Two networks compared (what `bnlab compare A B` prints).
#[derive(Debug, Clone, PartialEq)]
pub struct NetworkComparison {
    /// The nodes compared (both networks', or with `common` the shared ones), in A's order.
    pub names: Vec<String>,
    /// Nodes only A has (left out of the comparison).
    pub only_a: Vec<String>,
    /// Nodes only B has (left out of the comparison).
    pub only_b: Vec<String>,
    /// A compared with B as the reference: `extra_arcs` are the arcs only in A,
    /// `missing_arcs` those only in B, `reversed_arcs` as in B; over `names`.
    pub comparison: Comparison,
    /// For two sessions: the edge-matrix cells that differ most.
    pub cells: Option<Vec<CellDifference>>,
}

impl NetworkComparison {
    /// The reversed arcs as in A.
    pub fn reversed_in_a(&self) -> Vec<(usize, usize)> {
        self.comparison
            .reversed_arcs
            .iter()
            .map(|&(x, y)| (y, x))
            .collect()
    }

    /// The comparison as JSON, arcs by node names (`[["A","B"],..]`), reversed arcs as in A.
    pub fn to_json(&self, a: &Network, b: &Network) -> serde_json::Value {
        let arcs = |v: &[(usize, usize)]| -> serde_json::Value {
            v.iter()
                .map(|&(x, y)| serde_json::json!([self.names[x], self.names[y]]))
                .collect()
        };
        let net = |n: &Network| {
            serde_json::json!({
                "path": n.path.display().to_string(),
                "format": n.format.name(),
                "nodes": n.names.len(),
                "arcs": n.dag.edge_count(),
            })
        };
        let c = &self.comparison;
        serde_json::json!({
            "a": net(a),
            "b": net(b),
            "nodes": self.names.len(),
            "only_in_a_nodes": self.only_a,
            "only_in_b_nodes": self.only_b,
            "shd": c.shd,
            "cpdag_shd": c.cpdag_shd,
            "identical": c.exact,
            "equivalent": c.cpdag_shd == 0,
            "only_in_a": arcs(&c.extra_arcs),
            "only_in_b": arcs(&c.missing_arcs),
            "reversed": arcs(&self.reversed_in_a()),
            "matrix_differences": self.cells,
        })
    }
}

/// Compares `a` with `b` (`b` the reference). Different node sets are an error naming the
/// nodes, unless `common`: then the networks are compared over the nodes they share (arcs
/// touching the others are left out, and the result names those nodes). For two sessions
/// the `top` edge-matrix cells that differ most are listed too.
pub fn compare_networks(
    a: &Network,
    b: &Network,
    common: bool,
    top: usize,
) -> Result<NetworkComparison> {
    let al = align(a, b);
    let list = |v: &[String]| {
        if v.is_empty() {
            "-".to_string()
        } else {
            v.join(", ")
        }
    };
    if al.names.is_empty() {
        return Err(Error::inconsistent(format!(
            "{} and {} have no node in common",
            a.path.display(),
            b.path.display()
        )));
    }
    if !common && (!al.only_a.is_empty() || !al.only_b.is_empty()) {
        return Err(Error::inconsistent(format!(
            "{} and {} have different nodes: only in {}: {}; only in {}: {} (--common compares \
             them over the {} nodes they share)",
            a.path.display(),
            b.path.display(),
            a.path.display(),
            list(&al.only_a),
            b.path.display(),
            list(&al.only_b),
            al.names.len()
        )));
    }
    let comparison = compare(&al.a, &al.b)?;
    let cells = match (&a.matrix, &b.matrix) {
        (Some(ma), Some(mb)) => Some(matrix_differences(ma, mb, &al.names, top)),
        _ => None,
    };
    Ok(NetworkComparison {
        names: al.names,
        only_a: al.only_a,
        only_b: al.only_b,
        comparison,
        cells,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    fn net(n: &[&str], arcs: &[(usize, usize)]) -> Network {
        Network {
            path: PathBuf::from("x.dot"),
            format: Format::Dot,
            names: names(n),
            dag: Dag::from_edges(n.len(), arcs).unwrap(),
            matrix: None,
        }
    }

    #[test]
    fn session_marks_give_the_target_blanket_forced_below_and_the_comparison() {
        use crate::network::draw::{ArcMark, NodeMark};
        // A -> B (0.9) and B -> C (0.8) pass 0.5; A -> C is forced with a pair strength of
        // 0.2 (C -> A in 2 of 10 runs), below the threshold. The target is B (the split's).
        let text = r#"Session(version: 2, name: "t", seed: 1, data: (path: "x.csv"), nodes: [],
            split: Some((target: "B", test_per_state: 1)),
            edges: (threshold: Value(0.5), forced: [("A", "C")]),
            results: Some((
                edge_matrix: Some((names: ["A", "B", "C"],
                    share: [[0.0, 0.9, 0.0], [0.0, 0.0, 0.8], [0.2, 0.0, 0.0]],
                    support: [[0, 10, 10], [10, 0, 10], [10, 10, 0]], runs: 10)),
                threshold: Some(0.5))))"#;
        let s = crate::session::parse("t.ron", text).unwrap();
        let (dag, m) = session_dag(&s).unwrap().unwrap();
        assert_eq!(dag.edges(), vec![(0, 1), (0, 2), (1, 2)]);
        let plain = session_marks(&s, &dag, &m.names, None);
        assert_eq!(
            plain.nodes,
            vec![NodeMark::Blanket, NodeMark::Target, NodeMark::Blanket]
        );
        assert_eq!(plain.forced, vec![(0, 2)]);
        assert_eq!(plain.forced_below, vec![(0, 2)]);
        assert_eq!(plain.arc(0, 2), ArcMark::ForcedBelow);
        assert_eq!(plain.arc(0, 1), ArcMark::Blanket);
        assert_eq!(plain.shd(), None);
        // Against B -> A: A -> B is reversed, A -> C and B -> C are extra (A -> C painted
        // as forced, but counted), nothing is missing: SHD 3.
        let reference = Dag::from_edges(3, &[(1, 0)]).unwrap();
        let vs = session_marks(&s, &dag, &m.names, Some((&reference, None)));
        assert_eq!(vs.reversed, vec![(0, 1)]);
        assert_eq!(vs.extra, vec![(0, 2), (1, 2)]);
        assert!(vs.missing.is_empty());
        assert_eq!(vs.shd(), Some(3));
        assert_eq!(vs.arc(0, 2), ArcMark::ForcedBelow);
        assert_eq!(vs.arc(0, 1), ArcMark::Reversed);
        // A reference without C compares only A -> B.
        let covered = [true, true, false];
        let part = session_marks(&s, &dag, &m.names, Some((&reference, Some(&covered))));
        assert_eq!((part.reversed.len(), part.extra.len()), (1, 0));
        assert_eq!(session_reference(&s), Reference::Off);
    }

    #[test]
    fn alignment_by_name_whatever_the_order() {
        // A: X -> Y -> Z, W; B (other order): Z <- Y, X -> Z, V.
        let a = net(&["X", "Y", "Z", "W"], &[(0, 1), (1, 2)]);
        let b = net(&["Z", "Y", "X", "V"], &[(1, 0), (2, 0)]);
        let al = align(&a, &b);
        assert_eq!(al.names, names(&["X", "Y", "Z"]));
        assert_eq!(al.a.edges(), vec![(0, 1), (1, 2)]);
        assert_eq!(al.b.edges(), vec![(0, 2), (1, 2)]);
        assert_eq!((al.only_a, al.only_b), (names(&["W"]), names(&["V"])));
        let e = compare_networks(&a, &b, false, 10).unwrap_err();
        assert!(
            e.to_string().contains("only in x.dot: W; only in x.dot: V"),
            "{e}"
        );
        let c = compare_networks(&a, &b, true, 10).unwrap();
        // Only in A: none of X-Y? X -> Y is only in A; X -> Z only in B; Y -> Z in both.
        assert_eq!(c.comparison.extra_arcs, vec![(0, 1)]);
        assert_eq!(c.comparison.missing_arcs, vec![(0, 2)]);
        assert!(c.comparison.reversed_arcs.is_empty());
        assert_eq!(c.comparison.shd, 2);
        assert!(c.cells.is_none());
        let (d, covered) = over_names(&b.dag, &b.names, &a.names);
        assert_eq!(d.edges(), vec![(0, 2), (1, 2)]);
        assert_eq!(covered, vec![true, true, true, false]);
    }

    #[test]
    fn matrix_cells_that_differ_most_come_first() {
        let m = |share: Vec<Vec<f64>>, n: &[&str]| EdgeMatrix {
            names: names(n),
            support: vec![vec![1; n.len()]; n.len()],
            share,
            runs: 1,
        };
        let a = m(
            vec![
                vec![0.0, 0.9, 0.1],
                vec![0.1, 0.0, 0.5],
                vec![0.0, 0.2, 0.0],
            ],
            &["A", "B", "C"],
        );
        // The same nodes in another order: B, C, A.
        let b = m(
            vec![
                vec![0.0, 0.5, 0.4],
                vec![0.0, 0.0, 0.0],
                vec![0.1, 0.1, 0.0],
            ],
            &["B", "C", "A"],
        );
        // In A's order: A->B 0.9 vs 0.1 (0.8), B->A 0.1 vs 0.4 (0.3), C->B 0.2 vs 0 (0.2),
        // A->C 0.1 vs 0.1 (equal: left out), B->C 0.5 vs 0.5 (equal), C->A 0 vs 0.
        let d = matrix_differences(&a, &b, &names(&["A", "B", "C"]), 10);
        let got: Vec<(&str, &str, f64, f64)> = d
            .iter()
            .map(|c| (c.from.as_str(), c.to.as_str(), c.a, c.b))
            .collect();
        assert_eq!(
            got,
            vec![
                ("A", "B", 0.9, 0.1),
                ("B", "A", 0.1, 0.4),
                ("C", "B", 0.2, 0.0)
            ]
        );
        assert_eq!(
            matrix_differences(&a, &b, &names(&["A", "B", "C"]), 1).len(),
            1
        );
    }
}
