//! The edges pane's key table (the keymap maps keys from it, the help lists it).

use crossterm::event::KeyCode;

use crate::tui::action::{Action, PromptKind};
use crate::tui::panes::keys::{b, ch, code, Binding, MOVE, MOVE_DOWN, MOVE_LEFT, MOVE_RIGHT};

/// Edges pane.
pub const KEYS: &[Binding] = &[
    b(&MOVE, Action::Up, "cursor up (from)"),
    b(&MOVE_DOWN, Action::Down, "cursor down (from)"),
    b(&MOVE_LEFT, Action::Left, "cursor left (to)"),
    b(&MOVE_RIGHT, Action::Right, "cursor right (to)"),
    b(
        &[code(KeyCode::PageUp)],
        Action::PageUp,
        "cursor 10 rows up",
    ),
    b(
        &[code(KeyCode::PageDown)],
        Action::PageDown,
        "cursor 10 rows down",
    ),
    b(&[ch('+'), ch('=')], Action::Threshold(1), "threshold +0.01"),
    b(&[ch('-')], Action::Threshold(-1), "threshold -0.01"),
    b(&[ch(']')], Action::Threshold(5), "threshold +0.05"),
    b(&[ch('[')], Action::Threshold(-5), "threshold -0.05"),
    b(&[ch('t')], Action::StartEntry, "type a threshold"),
    b(
        &[ch('a')],
        Action::AutoThreshold,
        "automatic threshold (L1)",
    ),
    b(
        &[ch('d')],
        Action::TogglePresence,
        "directed/undirected rule",
    ),
    b(&[ch('f')], Action::Force, "force the cursor arc"),
    b(&[ch('x')], Action::Forbid, "forbid the cursor arc"),
    b(&[ch('c')], Action::ClearArc, "clear force / forbid"),
    b(
        &[ch('/')],
        Action::StartPrompt(PromptKind::Find),
        "find a node (cursor row)",
    ),
    b(&[ch('n')], Action::FindNext, "next match of the find"),
    b(&[ch('v')], Action::TogglePairList, "pair list / grid"),
    b(&[ch('o')], Action::CyclePairSort, "pair list: next order"),
    b(
        &[ch('U')],
        Action::ToggleUncertainPairs,
        "pairs: both-ways only",
    ),
    b(
        &[ch('>')],
        Action::PairMinStrength(5),
        "pairs: min strength +5%",
    ),
    b(
        &[ch('<')],
        Action::PairMinStrength(-5),
        "pairs: min strength -5%",
    ),
];

/// While typing a threshold.
pub const ENTRY: &[Binding] = &[
    b(
        &[code(KeyCode::Enter)],
        Action::EntryCommit,
        "set the typed threshold",
    ),
    b(&[code(KeyCode::Esc)], Action::Escape, "cancel typing"),
    b(
        &[code(KeyCode::Backspace)],
        Action::EntryBackspace,
        "delete a character",
    ),
];
