//! The help pane's view state: its scroll and what the last draw measured.
//!
//! A leaf module (issue 31 §4): it imports the library and `tui::action` only, never
//! `tui::app`, `tui::ops` or a pane's folder (`app` holds the views by importing it).

/// View state of the help.
#[derive(Debug, Clone, Default)]
pub struct HelpView {
    /// First line shown.
    pub scroll: usize,
    /// The largest useful `scroll` at the last draw (the last page full), written by the
    /// renderer so that scrolling past the end does not leave keys that seem to do nothing;
    /// `None` before the help was drawn.
    pub max_scroll: std::cell::Cell<Option<usize>>,
    /// Rows of a page at the last draw (PgUp/PgDn move by it); `None` before the draw.
    pub page: std::cell::Cell<Option<usize>>,
}
