//! The learn pane's key table (the keymap maps keys from it, the help lists it).

use crossterm::event::KeyCode;

use crate::tui::action::{Action, PromptKind};
use crate::tui::panes::keys::{b, ch, code, Binding, MOVE, MOVE_DOWN, MOVE_LEFT, MOVE_RIGHT};

/// Learn pane.
pub const KEYS: &[Binding] = &[
    b(&MOVE, Action::Up, "previous setting"),
    b(&MOVE_DOWN, Action::Down, "next setting"),
    b(&MOVE_LEFT, Action::Less, "previous value"),
    b(&MOVE_RIGHT, Action::More, "next value"),
    b(&[ch('-')], Action::Less, "previous value / fewer"),
    b(&[ch('+'), ch('=')], Action::More, "next value / more"),
    b(
        &[code(KeyCode::Enter), ch('r')],
        Action::Apply,
        "start learning",
    ),
    b(&[ch('x')], Action::Cancel, "cancel (keeps done runs)"),
    b(
        &[ch('S')],
        Action::StartPrompt(PromptKind::SlurmExport),
        "write SLURM job scripts",
    ),
    b(
        &[ch('I')],
        Action::StartPrompt(PromptKind::SlurmImport),
        "import SLURM parts",
    ),
];
