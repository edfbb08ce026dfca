//! The confusion pane's key table (the keymap maps keys from it, the help lists it).

use crossterm::event::KeyCode;

use crate::tui::action::Action;
use crate::tui::panes::keys::{b, ch, code, Binding, MOVE, MOVE_DOWN, MOVE_LEFT, MOVE_RIGHT};

/// Confusion pane.
pub const KEYS: &[Binding] = &[
    b(&MOVE, Action::Up, "previous setting / row"),
    b(&MOVE_DOWN, Action::Down, "next setting / row"),
    b(
        &[code(KeyCode::PageUp)],
        Action::PageUp,
        "predictions: a page up",
    ),
    b(
        &[code(KeyCode::PageDown)],
        Action::PageDown,
        "predictions: a page down",
    ),
    b(&MOVE_LEFT, Action::Less, "previous value"),
    b(&MOVE_RIGHT, Action::More, "next value"),
    b(&[ch('-')], Action::Less, "previous value / fewer"),
    b(&[ch('+'), ch('=')], Action::More, "next value / more"),
    b(&[ch('t')], Action::TypeField, "type the setting's value"),
    b(&[ch('p')], Action::Predict, "predict a CSV of new rows"),
    b(
        &[ch('w')],
        Action::SavePredictions,
        "save predictions (CSV)",
    ),
    b(
        &[code(KeyCode::Esc)],
        Action::Escape,
        "back from predictions",
    ),
    b(
        &[ch('e'), code(KeyCode::Enter)],
        Action::Evaluate,
        "apply, refit + evaluate",
    ),
    b(&[ch('x')], Action::Cancel, "cancel cross-validation"),
    b(
        &[code(KeyCode::Backspace)],
        Action::Revert,
        "drop unapplied settings",
    ),
    b(
        &[ch('m')],
        Action::TogglePosterior,
        "counts / mean posterior",
    ),
];
