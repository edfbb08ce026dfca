//! The dag pane's key table (the keymap maps keys from it, the help lists it).

use crossterm::event::KeyCode;

use crate::tui::action::{Action, PromptKind};
use crate::tui::panes::keys::{b, ch, shift, Binding, MOVE, MOVE_DOWN, MOVE_LEFT, MOVE_RIGHT};

/// DAG pane.
pub const KEYS: &[Binding] = &[
    b(
        &[MOVE[0], MOVE[1], MOVE_LEFT[0], MOVE_LEFT[1]],
        Action::Up,
        "previous node",
    ),
    b(
        &[MOVE_DOWN[0], MOVE_DOWN[1], MOVE_RIGHT[0], MOVE_RIGHT[1]],
        Action::Down,
        "next node (view follows)",
    ),
    b(
        &[ch('H'), shift(KeyCode::Left)],
        Action::Pan(-1, 0),
        "pan left",
    ),
    b(
        &[ch('J'), shift(KeyCode::Down)],
        Action::Pan(0, 1),
        "pan down",
    ),
    b(&[ch('K'), shift(KeyCode::Up)], Action::Pan(0, -1), "pan up"),
    b(
        &[ch('L'), shift(KeyCode::Right)],
        Action::Pan(1, 0),
        "pan right",
    ),
    b(&[ch('c')], Action::CenterView, "view back to selection"),
    b(&[ch('z')], Action::ToggleZoom, "zoom: normal / compact"),
    b(&[ch('f')], Action::ToggleFocus, "focus: node + blanket"),
    b(
        &[ch('/')],
        Action::StartPrompt(PromptKind::Find),
        "find a node by name",
    ),
    b(&[ch('n')], Action::FindNext, "next match of the find"),
    b(&[ch('r')], Action::NextReference, "compare: next reference"),
    b(
        &[ch('R')],
        Action::StartPrompt(PromptKind::Reference),
        "compare with a file",
    ),
    b(&[ch('d')], Action::ExportDot, "DAG to a DOT file"),
    b(&[ch('b')], Action::ExportBif, "fitted net to BIF file"),
];
