//! The DAG pane's view state: selection, panning, zoom, focus, the last viewport and the
//! layout cache the renderer and the background layout job share.
//!
//! A leaf module (issue 31 §4): it imports the library and `tui::action` only, never
//! `tui::app`, `tui::ops` or a pane's folder (`app` holds the views by importing it).

use crate::network::dag::Dag;
use crate::tui::action::LayoutKey;

/// The DAG drawing's zoom level.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DagZoom {
    /// Whole names, three rows between layers.
    #[default]
    Normal,
    /// Names cut to [`COMPACT_LABEL`] characters (unique), two rows between layers, one
    /// column between boxes.
    Compact,
}

/// The longest label of the compact zoom level.
pub const COMPACT_LABEL: usize = 6;

/// What part of the drawing the DAG pane showed last: its top-left cell, its size and the
/// drawing's size (the renderer writes it; panning starts from it).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Viewport {
    /// First column shown.
    pub x: usize,
    /// First row shown.
    pub y: usize,
    /// Columns shown.
    pub w: usize,
    /// Rows shown.
    pub h: usize,
    /// Columns of the drawing.
    pub width: usize,
    /// Rows of the drawing.
    pub height: usize,
}

/// View state of the DAG pane.
#[derive(Debug, Clone, Default)]
pub struct DagView {
    /// Selected node (an index of the edge matrix).
    pub selected: usize,
    /// The top-left cell of the view while it is panned; `None`: the view follows the
    /// selection (moving the selection ends panning).
    pub pan: Option<(usize, usize)>,
    /// The zoom level.
    pub zoom: DagZoom,
    /// Draw only the selected node and its Markov blanket (and its reference neighbours).
    pub focus: bool,
    /// The last view drawn (written by the renderer; `None` before the first draw).
    pub viewport: std::cell::Cell<Option<Viewport>>,
    /// The drawing's layouts: the last one laid out (for the graph it was made for), the
    /// one the pane waits for and the layout job running; written by the renderer.
    pub layout: std::cell::RefCell<LayoutCache>,
    /// Whether a new layout is laid out by a background job (the event loop's setting, so
    /// a frame or a key never waits for it) instead of on the spot (tests, benches and
    /// `bnlab report` draw at once).
    pub background: bool,
}

/// The DAG pane's layouts (issue 30 §3): laying out a new 200-node DAG takes about 0.4 s,
/// so with [`DagView::background`] the renderer asks for it (`wanted`), the next tick
/// queues a `tui::jobs::JobRequest::Layout` (`running`), and the pane shows the list view until the
/// result lands in `done`.
#[derive(Debug, Clone, Default)]
pub struct LayoutCache {
    /// The newest layout laid out, with what it was laid out for.
    pub done: Option<(LayoutKey, crate::network::draw::Layout)>,
    /// The layout the pane needs and has not got: the graph, its labels and spacing (the
    /// next tick queues it, once no layout job runs).
    pub wanted: Option<(Dag, Vec<String>, crate::network::draw::Spacing)>,
    /// The layout job running: its id and what it lays out.
    pub running: Option<(u64, LayoutKey)>,
}
