//! Figures as SVG text for papers, talks and the HTML report: the thresholded DAG drawn
//! from [`crate::network::draw`]'s layout ([`dag`]), the edge matrix and the confusion
//! matrix as heat maps ([`heatmap`]), and a continuous node's discretization plot
//! ([`node_plot`]), written with a small SVG writer ([`svg`]).
//!
//! Pure functions from library values to `String`s: no files, no terminal. Text stays
//! `<text>` (searchable, editable in Inkscape or LaTeX); each figure's CSS is scoped under
//! its root class (`bnlab-dag`, `bnlab-matrix`, `bnlab-confusion`, `bnlab-node`), so a
//! page can inline many and restyle them. Numbers are printed with at most two decimals,
//! so the text is stable for snapshot tests. The DOM conventions a browser test can rely on
//! are in each module's docs.

pub mod dag;
pub mod heatmap;
pub mod node_plot;
pub mod svg;

pub use dag::{dag_svg, share_labels, DagFigure};
pub use heatmap::{confusion_svg, edge_matrix_svg, ConfusionFigure, MatrixFigure};
pub use node_plot::node_svg;
