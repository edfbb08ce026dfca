//! The Edges pane in one folder (issue 31 §4): the edge matrix, the threshold slider and entry, forced and forbidden arcs, the pair list; its view state is `view.rs` (`EdgesView`, a leaf module that `app` holds). Its key table is
//! `keys.rs`, its update handlers `handle.rs` (reached through [`super::Pane::update`]),
//! its drawing `draw.rs` (re-exported here).

pub mod draw;
pub mod handle;
pub mod keys;
pub mod view;

pub use draw::*;

use ratatui::layout::Rect;
use ratatui::Frame;

use crate::tui::action::{self, Action};
use crate::tui::app::App;
use crate::tui::panes::keys::Binding;

/// The Edges pane's entry in the registry ([`super::PANES`]).
#[derive(Debug, Clone, Copy)]
pub struct Edges;

impl super::Pane for Edges {
    fn id(&self) -> action::Pane {
        action::Pane::Edges
    }

    fn keys(&self) -> &'static [Binding] {
        keys::KEYS
    }

    fn help_title(&self) -> &'static str {
        "3 Edges"
    }

    fn help(&self) -> Vec<(&'static str, &'static [Binding])> {
        vec![
            ("3 Edges", keys::KEYS),
            ("  typing a threshold", keys::ENTRY),
        ]
    }

    fn update(&self, app: &mut App, a: &Action) {
        handle::edges_action(app, a);
    }

    fn draw(&self, f: &mut Frame, app: &App, area: Rect) {
        draw::draw(f, app, area);
    }
}
