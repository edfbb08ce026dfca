//! `bnlab report`: one self-contained HTML page of a session (inline SVG and CSS, no script,
//! no network access), and the same figures as SVG files of their own for LaTeX.
//!
//! [`gather`] collects what the page shows from a loaded session and the results to show
//! (the stored ones, or those a replay recomputed): the data file's hash, the node plots
//! ([`crate::prep::view::node_views`] over the whole table, with the results' fitted
//! preparation, as the TUI's Nodes pane), the thresholded DAG with the highlights of the
//! TUI's DAG pane ([`crate::session::reference::session_marks`] and the session's
//! reference, [`crate::session::reference::load_reference`]). [`figures`] draws the SVG
//! figures with [`crate::figure`]; [`page::html`] assembles the page. Nothing here prints or
//! writes files: the CLI (`src/cli/report.rs`) runs the replay check and writes the outputs.

use std::path::Path;

use crate::ensemble::EdgeMatrix;
use crate::figure::dag::{dag_svg, share_labels, DagFigure};
use crate::figure::heatmap::{confusion_svg, edge_matrix_svg, ConfusionFigure, MatrixFigure};
use crate::figure::node_plot::node_svg;
use crate::network::dag::Dag;
use crate::network::draw::Marks;
use crate::prep::view::{node_views, NodeView};
use crate::session::compute::{load_data, prepare_stage, threshold_value};
use crate::session::model::{Results, Session};
use crate::session::reference::{load_reference, session_dag, session_marks, ReferenceNet};
use crate::Result;

pub mod page;

/// What the replay check said, as the page shows it.
#[derive(Debug, Clone, PartialEq)]
pub enum ReplayStatus {
    /// The check was not run (`--no-check`): the stored results are shown.
    NotChecked,
    /// The recomputed results equal the stored ones.
    Matches {
        /// How long the replay took.
        seconds: f64,
    },
    /// The recomputed results differ from the stored ones (or the data file changed).
    Differs {
        /// The differences, in words (as `bnlab replay --check` prints them).
        differences: Vec<String>,
        /// How long the replay took.
        seconds: f64,
    },
}

/// The thresholded DAG of a session, with what its drawing marks.
#[derive(Debug, Clone)]
pub struct SessionDag {
    /// The edge matrix (its names are the DAG's nodes).
    pub matrix: EdgeMatrix,
    /// The DAG over the matrix's names.
    pub dag: Dag,
    /// The threshold used (the automatic one computed).
    pub threshold: f64,
    /// The network compared with, if any.
    pub reference: Option<ReferenceNet>,
    /// Why the reference could not be read, if it could not.
    pub reference_error: Option<String>,
    /// The highlights: target and blanket, forced arcs, differences from the reference.
    pub marks: Marks,
}

impl SessionDag {
    /// The DAG's node names.
    pub fn names(&self) -> &[String] {
        &self.matrix.names
    }
}

/// Everything the page shows.
#[derive(Debug, Clone)]
pub struct Material {
    /// The session, its `results` the ones shown (recomputed by the replay check, or the
    /// stored ones).
    pub session: Session,
    /// The session file as the user named it.
    pub source: String,
    /// The replay check's outcome.
    pub replay: ReplayStatus,
    /// The data file's SHA-256 now (`None` when it could not be read: see `data_error`).
    pub sha256: Option<String>,
    /// Why the data file could not be read (the node plots are then absent).
    pub data_error: Option<String>,
    /// Warnings of the computation (dropped rows, preparation warnings).
    pub warnings: Vec<String>,
    /// Per prepared node (in node order), its plot data (`None` for a discrete node).
    pub views: Vec<Option<NodeView>>,
    /// The thresholded DAG, when the session has an edge matrix.
    pub dag: Option<SessionDag>,
}

/// Collects what the page shows: `s` with `results` as its results (the replay's
/// recomputed ones, or `s`'s stored ones), the session file `source` (its folder `base`
/// resolves the data, truth and reference paths) and the replay's outcome `replay`. A data
/// file that cannot be read leaves the node plots out (with the reason in the page); a
/// reference that cannot be read leaves the comparison out (with the reason). Errors:
/// inconsistent stored results (an edge matrix whose names do not match the edits).
pub fn gather(
    s: &Session,
    base: &Path,
    source: &str,
    results: Option<Results>,
    replay: ReplayStatus,
    warnings: Vec<String>,
) -> Result<Material> {
    let mut session = s.clone();
    session.results = results;
    let (mut sha256, mut data_error, mut views) = (None, None, Vec::new());
    match load_data(&session, base) {
        Ok(loaded) => {
            sha256 = Some(loaded.sha256.clone());
            let stored = session.results.as_ref().and_then(|r| r.prep.clone());
            // Sessions computed before the fitted preparation was stored refit it.
            let prep = match stored {
                Some(p) => Ok(p),
                None if session.results.is_some() => {
                    prepare_stage(&session, base, &loaded.table).map(|p| p.prep.prepared)
                }
                None => Err(crate::Error::no_data("nothing prepared yet")),
            };
            match prep.and_then(|p| node_views(&loaded.table, &p)) {
                Ok(v) => views = v,
                Err(e) => data_error = Some(e.to_string()),
            }
        }
        Err(e) => data_error = Some(e.to_string()),
    }
    let dag = match session_dag(&session)? {
        None => None,
        Some((dag, matrix)) => {
            let (reference, reference_error) = match load_reference(&session, base, &matrix.names) {
                Ok(r) => (r, None),
                Err(e) => (None, Some(e.to_string())),
            };
            let marks = session_marks(
                &session,
                &dag,
                &matrix.names,
                reference
                    .as_ref()
                    .map(|r| (&r.dag, Some(r.covered.as_slice()))),
            );
            let threshold = session
                .results
                .as_ref()
                .and_then(|r| r.threshold)
                .unwrap_or_else(|| threshold_value(&session, &matrix));
            Some(SessionDag {
                matrix,
                dag,
                threshold,
                reference,
                reference_error,
                marks,
            })
        }
    };
    Ok(Material {
        session,
        source: source.to_string(),
        replay,
        sha256,
        data_error,
        warnings,
        views,
        dag,
    })
}

/// The SVG figures of a report.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Figures {
    /// The thresholded DAG.
    pub dag: Option<String>,
    /// The edge matrix as a heat map.
    pub edge_matrix: Option<String>,
    /// The confusion matrix of the target.
    pub confusion: Option<String>,
    /// Per continuous node (node name, figure): its discretization plot.
    pub nodes: Vec<(String, String)>,
}

/// Draws the figures of `m`.
pub fn figures(m: &Material) -> Figures {
    figures_of(m)
}

fn figures_of(m: &Material) -> Figures {
    let s = &m.session;
    let (dag, edge_matrix) = match &m.dag {
        None => (None, None),
        Some(d) => {
            let names = d.names();
            let idx = |arcs: &[(String, String)]| -> Vec<(usize, usize)> {
                arcs.iter()
                    .filter_map(|(a, b)| {
                        let at = |n: &String| names.iter().position(|x| x == n);
                        Some((at(a)?, at(b)?))
                    })
                    .collect()
            };
            let vs = match &d.reference {
                Some(r) if r.label == "truth" => "the truth".to_string(),
                Some(r) => r.label.clone(),
                None => "the reference".to_string(),
            };
            let mut notes = vec![format!(
                "{} nodes, {} arcs at threshold {}; arc labels: the share of runs with the arc",
                d.dag.n(),
                d.dag.edge_count(),
                crate::figure::svg::num(d.threshold)
            )];
            if let Some(e) = &d.reference_error {
                notes.push(format!("reference not read: {e}"));
            }
            let dag_fig = DagFigure {
                labels: share_labels(&d.dag, &d.matrix.share),
                title: Some(format!("{}: thresholded DAG", s.name)),
                notes,
                ..DagFigure::versus(&vs)
            };
            let matrix_fig = MatrixFigure {
                threshold: Some(d.threshold),
                presence: s.edges.presence,
                forced: idx(&s.edges.forced),
                forbidden: idx(&s.edges.forbidden),
                title: Some(format!("{}: edge matrix ({} runs)", s.name, d.matrix.runs)),
            };
            (
                Some(dag_svg(&d.dag, names, &d.marks, &dag_fig)),
                Some(edge_matrix_svg(&d.matrix, &matrix_fig)),
            )
        }
    };
    let confusion = s
        .results
        .as_ref()
        .and_then(|r| r.confusion.as_ref().map(|c| (r, c)))
        .map(|(r, c)| {
            let mut notes: Vec<String> = r
                .baselines
                .iter()
                .map(|b| {
                    format!(
                        "baseline {}: accuracy {:.4} ({} arcs)",
                        b.algo,
                        b.confusion.accuracy(),
                        b.arcs
                    )
                })
                .collect();
            if let Some(cv) = &r.cv {
                let (mean, sd) = crate::session::model::fold_mean_sd(&cv.folds);
                notes.push(format!(
                    "{}-fold cross-validation: accuracy {mean:.4} ± {sd:.4} over the folds",
                    cv.folds.len()
                ));
            }
            confusion_svg(
                &c.to_matrix(),
                &ConfusionFigure {
                    title: Some(format!("{}: confusion matrix of {}", s.name, c.target)),
                    notes,
                },
            )
        });
    let nodes = m
        .views
        .iter()
        .flatten()
        .map(|v| (v.name.clone(), node_svg(v)))
        .collect();
    Figures {
        dag,
        edge_matrix,
        confusion,
        nodes,
    }
}

/// A file-name-safe form of a node name: ASCII letters, digits, `-`, `_` and `.` kept, any
/// other character `_`; a leading `.` (a hidden file) becomes `_`; empty becomes `_`.
pub fn safe_name(name: &str) -> String {
    let mut out: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.') {
                c
            } else {
                '_'
            }
        })
        .collect();
    if out.is_empty() || out.starts_with('.') {
        out.replace_range(0..0, "_");
    }
    out
}

/// The figures as files: `dag.svg`, `edge_matrix.svg`, `confusion.svg` and
/// `node-NAME.svg` per node plot ([`safe_name`]; names that become equal, or equal
/// ignoring case, get `-2`, `-3`, ... so no file overwrites another on any file system).
pub fn figure_files(f: &Figures) -> Vec<(String, &str)> {
    let mut out: Vec<(String, &str)> = Vec::new();
    for (name, svg) in [
        ("dag.svg", &f.dag),
        ("edge_matrix.svg", &f.edge_matrix),
        ("confusion.svg", &f.confusion),
    ] {
        if let Some(svg) = svg {
            out.push((name.to_string(), svg));
        }
    }
    let mut taken: Vec<String> = out.iter().map(|(n, _)| n.to_ascii_lowercase()).collect();
    for (node, svg) in &f.nodes {
        let stem = format!("node-{}", safe_name(node));
        let mut file = format!("{stem}.svg");
        let mut k = 2;
        while taken.contains(&file.to_ascii_lowercase()) {
            file = format!("{stem}-{k}.svg");
            k += 1;
        }
        taken.push(file.to_ascii_lowercase());
        out.push((file, svg));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn safe_names_keep_plain_names_and_replace_the_rest() {
        assert_eq!(safe_name("task"), "task");
        assert_eq!(safe_name("size.0"), "size.0");
        assert_eq!(safe_name("a/b c"), "a_b_c");
        assert_eq!(safe_name("../x"), "_.._x");
        assert_eq!(safe_name(""), "_");
        assert_eq!(safe_name("Ä"), "_");
    }

    #[test]
    fn figure_files_never_share_a_name() {
        let f = Figures {
            dag: Some("<svg/>".into()),
            edge_matrix: None,
            confusion: Some("<svg/>".into()),
            nodes: vec![
                ("a/b".into(), "1".into()),
                ("a b".into(), "2".into()),
                ("A_B".into(), "3".into()),
                ("x".into(), "4".into()),
            ],
        };
        let files: Vec<(String, &str)> = figure_files(&f);
        let names: Vec<&str> = files.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(
            names,
            vec![
                "dag.svg",
                "confusion.svg",
                "node-a_b.svg",
                "node-a_b-2.svg",
                "node-A_B-3.svg",
                "node-x.svg"
            ]
        );
        assert_eq!(files[4].1, "3");
    }
}
