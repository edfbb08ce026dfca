//! The DAG pane in one folder (issue 31 §4): the thresholded DAG's drawing (its layout laid out in the background in the event loop), the reference it is compared with, the exports; its view state is `view.rs` (`DagView`, a leaf module that `app` holds). Its key table is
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

/// The DAG pane's entry in the registry ([`super::PANES`]).
#[derive(Debug, Clone, Copy)]
pub struct Dag;

impl super::Pane for Dag {
    fn id(&self) -> action::Pane {
        action::Pane::Dag
    }

    fn keys(&self) -> &'static [Binding] {
        keys::KEYS
    }

    fn help_title(&self) -> &'static str {
        "4 DAG"
    }

    fn update(&self, app: &mut App, a: &Action) {
        handle::dag_action(app, a);
    }

    fn node_list(&self) -> Option<&'static NodeList> {
        Some(&handle::NODE_LIST)
    }

    fn draw(&self, f: &mut Frame, app: &App, area: Rect) {
        draw::draw(f, app, area);
    }
}
