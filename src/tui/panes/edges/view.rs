//! The Edges pane's view state: the grid cursor, the threshold entry and the pair list.
//!
//! A leaf module (issue 31 §4): it imports the library and `tui::action` only, never
//! `tui::app`, `tui::ops` or a pane's folder (`app` holds the views by importing it).

/// View state of the Edges pane.
#[derive(Debug, Clone, Default)]
pub struct EdgesView {
    /// Cursor row (from).
    pub row: usize,
    /// Cursor column (to).
    pub col: usize,
    /// Typed threshold entry, while typing.
    pub entry: Option<String>,
    /// The typed threshold refused at Enter (its field, value and what it takes); the entry
    /// stays open with the text and shows it. Typing clears it.
    pub refused: Option<crate::ParamError>,
    /// The pair list, while it is shown instead of the grid (`v`).
    pub pairs: Option<PairList>,
}

/// How the Edges pane's pair list is sorted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PairSort {
    /// Strongest pair first.
    #[default]
    Strength,
    /// Most evenly split between the directions first.
    Uncertain,
    /// Farthest from the truth first.
    Truth,
    /// By the names.
    Name,
}

impl PairSort {
    /// The next sort order.
    pub fn next(self) -> Self {
        match self {
            PairSort::Strength => PairSort::Uncertain,
            PairSort::Uncertain => PairSort::Truth,
            PairSort::Truth => PairSort::Name,
            PairSort::Name => PairSort::Strength,
        }
    }

    /// Its name in the list's title.
    pub fn label(self) -> &'static str {
        match self {
            PairSort::Strength => "strength",
            PairSort::Uncertain => "uncertain first",
            PairSort::Truth => "off the truth first",
            PairSort::Name => "name",
        }
    }
}

/// The Edges pane's pair list: its order, filters and selected row.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PairList {
    /// The order.
    pub sort: PairSort,
    /// Only the pairs the runs orient both ways.
    pub uncertain_only: bool,
    /// Only pairs whose undirected strength is at least this.
    pub min_strength: f64,
    /// The selected row.
    pub selected: usize,
}
