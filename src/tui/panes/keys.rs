//! The keys shared by every pane: the `Key` and `Binding` types, the global, prompt,
//! confirm and recover tables, the key labels and the help generated from every table
//! (each pane's own table is in its folder, `panes/<pane>/keys.rs`, and reaches the help
//! and the keymap through the registry, [`super::PANES`]). [`crate::tui::keymap`] maps key
//! presses from these tables only, so the help cannot drift from the behaviour.

use std::sync::LazyLock;

use crossterm::event::{KeyCode, KeyModifiers};

use crate::tui::action::Action;
use crate::tui::action::{Pane, PromptEdit};

/// One key.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Key(pub KeyCode, pub KeyModifiers);

/// No modifier.
pub(crate) const NONE: KeyModifiers = KeyModifiers::NONE;

/// A character key.
pub(crate) const fn ch(c: char) -> Key {
    Key(KeyCode::Char(c), NONE)
}

/// A key without modifier.
pub(crate) const fn code(c: KeyCode) -> Key {
    Key(c, NONE)
}

/// Ctrl and a character.
pub(crate) const fn ctrl(c: char) -> Key {
    Key(KeyCode::Char(c), KeyModifiers::CONTROL)
}

/// Shift and a key.
pub(crate) const fn shift(c: KeyCode) -> Key {
    Key(c, KeyModifiers::SHIFT)
}

/// One binding: keys, the action, and its help text.
#[derive(Debug, Clone)]
pub struct Binding {
    /// Keys that trigger it.
    pub keys: &'static [Key],
    /// What it does.
    pub action: Action,
    /// Help text.
    pub help: &'static str,
}

/// A binding.
pub(crate) const fn b(keys: &'static [Key], action: Action, help: &'static str) -> Binding {
    Binding { keys, action, help }
}

/// The digit keys `1` to `9`: one per pane in tab order, the help pane's toggling it.
const DIGITS: [[Key; 1]; 9] = [
    [ch('1')],
    [ch('2')],
    [ch('3')],
    [ch('4')],
    [ch('5')],
    [ch('6')],
    [ch('7')],
    [ch('8')],
    [ch('9')],
];

/// The digit key of each pane and the help toggle's ([`Pane::HELP`]'s digit, and `?`), in
/// tab order: generated from the pane registry, so a new pane gets its digit.
fn pane_keys() -> Vec<Binding> {
    let mut out = Vec::new();
    let mut digits = DIGITS.iter();
    for p in Pane::ALL.into_iter().filter(|p| *p != Pane::HELP) {
        if let Some(d) = digits.next() {
            out.push(b(d, Action::Goto(p), p.goto_help()));
        }
    }
    const HELP_KEYS: [[Key; 2]; 9] = [
        [ch('1'), ch('?')],
        [ch('2'), ch('?')],
        [ch('3'), ch('?')],
        [ch('4'), ch('?')],
        [ch('5'), ch('?')],
        [ch('6'), ch('?')],
        [ch('7'), ch('?')],
        [ch('8'), ch('?')],
        [ch('9'), ch('?')],
    ];
    const HELP_ONLY: [Key; 1] = [ch('?')];
    let help: &'static [Key] = match HELP_KEYS.get(out.len()) {
        Some(k) => k,
        None => &HELP_ONLY,
    };
    out.push(b(help, Action::ToggleHelp, "help (this list)"));
    out
}

/// The global bindings before the pane keys.
const GLOBAL_FIRST: &[Binding] = &[
    b(&[code(KeyCode::Tab)], Action::NextPane, "next pane"),
    b(&[code(KeyCode::BackTab)], Action::PrevPane, "previous pane"),
];

/// The global bindings after the pane keys.
const GLOBAL_REST: &[Binding] = &[
    b(
        &[Key(KeyCode::Char('s'), KeyModifiers::CONTROL)],
        Action::Save,
        "save (atomic, keeps .bak)",
    ),
    b(&[ch('u')], Action::Undo, "undo the last edit"),
    b(
        &[Key(KeyCode::Char('r'), KeyModifiers::CONTROL)],
        Action::Redo,
        "redo what u undid",
    ),
    b(&[ch('q')], Action::Quit, "quit (asks if unsaved)"),
    b(
        &[Key(KeyCode::Char('c'), KeyModifiers::CONTROL)],
        Action::Quit,
        "quit (asks if unsaved)",
    ),
    b(
        &[code(KeyCode::Esc)],
        Action::Escape,
        "close help, clear message",
    ),
];

/// Bindings active in every pane: Tab and BackTab, the pane keys (`pane_keys`), then
/// `GLOBAL_REST`.
pub static GLOBAL: LazyLock<Vec<Binding>> = LazyLock::new(|| {
    let mut out = GLOBAL_FIRST.to_vec();
    out.extend(pane_keys());
    out.extend_from_slice(GLOBAL_REST);
    out
});

/// Up.
pub(crate) const MOVE: [Key; 2] = [code(KeyCode::Up), ch('k')];
/// Down.
pub(crate) const MOVE_DOWN: [Key; 2] = [code(KeyCode::Down), ch('j')];
/// Left.
pub(crate) const MOVE_LEFT: [Key; 2] = [code(KeyCode::Left), ch('h')];
/// Right.
pub(crate) const MOVE_RIGHT: [Key; 2] = [code(KeyCode::Right), ch('l')];

/// While typing a value (boundaries, PCA, data file, settings).
pub const PROMPT: &[Binding] = &[
    b(
        &[code(KeyCode::Enter)],
        Action::PromptCommit,
        "accept the typed value",
    ),
    b(&[code(KeyCode::Esc)], Action::Escape, "cancel typing"),
    b(
        &[code(KeyCode::Backspace)],
        Action::PromptBackspace,
        "delete a character",
    ),
    b(
        &[code(KeyCode::Delete)],
        Action::PromptEdit(PromptEdit::Delete),
        "delete under the cursor",
    ),
    b(
        &[code(KeyCode::Left)],
        Action::PromptEdit(PromptEdit::Left),
        "cursor left",
    ),
    b(
        &[code(KeyCode::Right)],
        Action::PromptEdit(PromptEdit::Right),
        "cursor right",
    ),
    b(
        &[code(KeyCode::Home), ctrl('a')],
        Action::PromptEdit(PromptEdit::Home),
        "cursor to the start",
    ),
    b(
        &[code(KeyCode::End), ctrl('e')],
        Action::PromptEdit(PromptEdit::End),
        "cursor to the end",
    ),
    b(
        &[ctrl('u')],
        Action::PromptEdit(PromptEdit::KillStart),
        "delete to the start",
    ),
    b(
        &[ctrl('w')],
        Action::PromptEdit(PromptEdit::KillWord),
        "delete the word before",
    ),
    b(
        &[code(KeyCode::Tab)],
        Action::PromptEdit(PromptEdit::Complete),
        "complete a path",
    ),
];

/// While asking whether to quit.
pub const CONFIRM: &[Binding] = &[
    b(&[ch('y')], Action::ConfirmQuit(true), "quit without saving"),
    b(
        &[ch('n'), code(KeyCode::Esc)],
        Action::ConfirmQuit(false),
        "stay",
    ),
];

/// While offering to restore a newer autosave.
pub const RECOVER: &[Binding] = &[
    b(&[ch('y')], Action::Recover(true), "restore the autosave"),
    b(
        &[ch('n'), code(KeyCode::Esc)],
        Action::Recover(false),
        "keep the session file",
    ),
];

/// A key as the help shows it.
pub fn key_label(k: &Key) -> String {
    let base = match k.0 {
        KeyCode::Char(' ') => "Space".to_string(),
        KeyCode::Char(c) => c.to_string(),
        KeyCode::Enter => "Enter".into(),
        KeyCode::Esc => "Esc".into(),
        KeyCode::Tab => "Tab".into(),
        KeyCode::BackTab => "S-Tab".into(),
        KeyCode::Backspace => "Bksp".into(),
        KeyCode::Up => "↑".into(),
        KeyCode::Down => "↓".into(),
        KeyCode::Left => "←".into(),
        KeyCode::Right => "→".into(),
        KeyCode::PageUp => "PgUp".into(),
        KeyCode::PageDown => "PgDn".into(),
        other => format!("{other:?}"),
    };
    if k.1.contains(KeyModifiers::CONTROL) {
        format!("C-{base}")
    } else if k.1.contains(KeyModifiers::SHIFT) && !matches!(k.0, KeyCode::Char(_)) {
        format!("S-{base}")
    } else {
        base
    }
}

/// The keys of a binding as the help shows them (`↑/k`).
pub fn keys_label(b: &Binding) -> String {
    b.keys.iter().map(key_label).collect::<Vec<_>>().join("/")
}

/// Help sections: (title, bindings): the global keys, then each pane's sections in tab
/// order ([`super::Pane::help`]), the prompt's keys before the help pane's.
pub fn help_sections() -> Vec<(&'static str, &'static [Binding])> {
    let mut out = vec![("Global", GLOBAL.as_slice())];
    for p in super::PANES {
        if p.id() == Pane::HELP {
            out.push(("Typing a value", PROMPT));
        }
        out.extend(p.help());
    }
    out
}

/// The help lines, the section of `first` (a section title prefix) first.
pub fn help_lines(first: &str) -> Vec<(bool, String)> {
    let mut sections = help_sections();
    if let Some(i) = sections.iter().position(|(t, _)| t.ends_with(first)) {
        let s = sections.remove(i);
        sections.insert(0, s);
    }
    let mut out = Vec::new();
    for (title, bindings) in sections {
        out.push((true, title.trim().to_string()));
        for b in bindings {
            out.push((false, format!("{:<12} {}", keys_label(b), b.help)));
        }
    }
    out
}

/// The action of key `k` in `table`, if any.
pub fn lookup(table: &[Binding], k: Key) -> Option<Action> {
    table
        .iter()
        .find(|b| b.keys.contains(&k))
        .map(|b| b.action.clone())
}
