//! The nodes pane's key table (the keymap maps keys from it, the help lists it).

use crossterm::event::KeyCode;

use crate::tui::action::{Action, PromptKind};
use crate::tui::panes::keys::{b, ch, code, Binding, MOVE, MOVE_DOWN};

/// Nodes pane.
pub const KEYS: &[Binding] = &[
    b(&MOVE, Action::Up, "previous node"),
    b(&MOVE_DOWN, Action::Down, "next node"),
    b(&[ch('m')], Action::CycleMethod, "cycle discretizer"),
    b(&[ch('+'), ch('=')], Action::More, "more bins / components"),
    b(&[ch('-')], Action::Less, "fewer bins / components"),
    b(&[ch('p')], Action::TogglePca, "toggle PCA (90% variance)"),
    b(&[ch('>')], Action::PcaMore, "PCA: keep more variance"),
    b(&[ch('<')], Action::PcaLess, "PCA: keep less variance"),
    b(
        &[ch('b')],
        Action::StartPrompt(PromptKind::Boundaries),
        "type manual boundaries",
    ),
    b(
        &[ch('%')],
        Action::StartPrompt(PromptKind::PcaVariance),
        "PCA: type variance kept",
    ),
    b(
        &[ch('c')],
        Action::StartPrompt(PromptKind::PcaComponents),
        "PCA: type the components",
    ),
    b(&[ch('z')], Action::ToggleScale, "PCA: scale columns on/off"),
    b(&[ch('s')], Action::ToggleSoft, "soft discretization y/n"),
    b(&[ch(']')], Action::SoftMore, "soft factor +0.1"),
    b(&[ch('[')], Action::SoftLess, "soft factor -0.1"),
    b(
        &[code(KeyCode::Enter)],
        Action::Apply,
        "apply edits (re-prepares)",
    ),
    b(
        &[code(KeyCode::Backspace)],
        Action::Revert,
        "drop unapplied edits",
    ),
    b(&[ch('v')], Action::CyclePlot, "plot counts/hist/scatter"),
    b(
        &[ch('o')],
        Action::StartPrompt(PromptKind::DataPath),
        "open a data file (CSV)",
    ),
    b(
        &[ch('/')],
        Action::StartPrompt(PromptKind::Find),
        "find a node by name",
    ),
    b(&[ch('n')], Action::FindNext, "next match of the find"),
];
