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
use crossterm::event::KeyCode;

use crate::tui::ops::find::NodeList;
use crate::tui::panes::keys::{lookup, Binding, Key};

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

    fn mode_key(&self, app: &App, key: Key) -> Option<Option<Action>> {
        app.edges.entry.as_ref()?;
        if let KeyCode::Char(c) = key.0 {
            if c.is_ascii_digit() || c == '.' {
                return Some(Some(Action::EntryChar(c)));
            }
        }
        Some(lookup(keys::ENTRY, key))
    }

    fn node_list(&self) -> Option<&'static NodeList> {
        Some(&handle::NODE_LIST)
    }

    fn draw(&self, f: &mut Frame, app: &App, area: Rect) {
        draw::draw(f, app, area);
    }
}
