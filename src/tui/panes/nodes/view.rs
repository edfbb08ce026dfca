//! The Nodes pane's view state: the selected node, its draft spec and the plot shown.
//!
//! A leaf module (issue 31 §4): it imports the library and `tui::action` only, never
//! `tui::app`, `tui::ops` or a pane's folder (`app` holds the views by importing it).

use crate::prep::spec::NodeSpec;

/// What the Nodes pane plots for the selected node.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Plot {
    /// Training rows per state, as bars.
    #[default]
    Counts,
    /// Histogram of the first component with the bin boundaries.
    Histogram,
    /// Scatter of the first two components, by state.
    Scatter,
}

/// View state of the Nodes pane.
#[derive(Debug, Clone, Default)]
pub struct NodesView {
    /// Selected node.
    pub selected: usize,
    /// Edited (not yet applied) spec of the selected node.
    pub draft: Option<NodeSpec>,
    /// The plot.
    pub plot: Plot,
}
