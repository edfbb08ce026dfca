//! The help pane's key table (the keymap maps keys from it, the help lists it).

use crossterm::event::KeyCode;

use crate::tui::action::Action;
use crate::tui::panes::keys::{b, ch, code, Binding, MOVE, MOVE_DOWN};

/// The help.
pub const KEYS: &[Binding] = &[
    b(&MOVE, Action::Up, "scroll up"),
    b(&MOVE_DOWN, Action::Down, "scroll down"),
    b(&[code(KeyCode::PageUp)], Action::PageUp, "scroll a page up"),
    b(
        &[code(KeyCode::PageDown), ch(' ')],
        Action::PageDown,
        "scroll a page down",
    ),
];
