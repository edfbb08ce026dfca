//! The Confusion pane in one folder (issue 31 §4): the evaluation settings, fit + evaluate, the confusion matrix and baselines, predictions of new rows; its view state is `view.rs` (`ConfusionView`, a leaf module that `app` holds). Its key table is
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

/// The Confusion pane's entry in the registry ([`super::PANES`]).
#[derive(Debug, Clone, Copy)]
pub struct Confusion;

impl super::Pane for Confusion {
    fn id(&self) -> action::Pane {
        action::Pane::Confusion
    }

    fn keys(&self) -> &'static [Binding] {
        keys::KEYS
    }

    fn help_title(&self) -> &'static str {
        "5 Confusion"
    }

    fn update(&self, app: &mut App, a: &Action) {
        handle::confusion_action(app, a);
    }

    fn escape(&self, app: &mut App) -> bool {
        handle::close_predictions(app)
    }

    fn draw(&self, f: &mut Frame, app: &App, area: Rect) {
        draw::draw(f, app, area);
    }
}
