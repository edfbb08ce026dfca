//! The Nodes pane in one folder (issue 31 §4): the nodes and their discretization: the node list, the selected node's settings (a draft until Enter) and its plot; its view state is `view.rs` (`NodesView`, a leaf module that `app` holds). Its key table is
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
use crate::tui::ops::find::NodeList;
use crate::tui::panes::keys::Binding;

/// The Nodes pane's entry in the registry ([`super::PANES`]).
#[derive(Debug, Clone, Copy)]
pub struct Nodes;

impl super::Pane for Nodes {
    fn id(&self) -> action::Pane {
        action::Pane::Nodes
    }

    fn keys(&self) -> &'static [Binding] {
        keys::KEYS
    }

    fn help_title(&self) -> &'static str {
        "1 Nodes"
    }

    fn update(&self, app: &mut App, a: &Action) {
        handle::node_action(app, a);
    }

    fn node_list(&self) -> Option<&'static NodeList> {
        Some(&handle::NODE_LIST)
    }

    fn draw(&self, f: &mut Frame, app: &App, area: Rect) {
        draw::draw(f, app, area);
    }
}
