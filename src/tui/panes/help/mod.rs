//! The Help pane in one folder (issue 31 §4): the key help generated from every key table; its view state is `view.rs` (`HelpView`, a leaf module that `app` holds). Its key table is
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

/// The Help pane's entry in the registry ([`super::PANES`]).
#[derive(Debug, Clone, Copy)]
pub struct Help;

impl super::Pane for Help {
    fn id(&self) -> action::Pane {
        action::Pane::Help
    }

    fn keys(&self) -> &'static [Binding] {
        keys::KEYS
    }

    fn help_title(&self) -> &'static str {
        "6 Help"
    }

    fn update(&self, app: &mut App, a: &Action) {
        handle::help_action(app, a);
    }

    fn draw(&self, f: &mut Frame, app: &App, area: Rect) {
        draw::draw(f, app, area);
    }
}
