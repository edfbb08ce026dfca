//! Key bindings, one table per pane plus the global table. The keys are mapped to actions
//! from these tables only, and the help pane is generated from the same tables, so the help
//! cannot drift from the behaviour.

use crossterm::event::{KeyCode, KeyEvent, KeyModifiers};

use super::action::Action;
use super::action::{Pane, PromptEdit, PromptKind};
use super::app::App;

/// One key.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Key(pub KeyCode, pub KeyModifiers);

const NONE: KeyModifiers = KeyModifiers::NONE;

const fn ch(c: char) -> Key {
    Key(KeyCode::Char(c), NONE)
}

const fn code(c: KeyCode) -> Key {
    Key(c, NONE)
}

const fn ctrl(c: char) -> Key {
    Key(KeyCode::Char(c), KeyModifiers::CONTROL)
}

const fn shift(c: KeyCode) -> Key {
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

const fn b(keys: &'static [Key], action: Action, help: &'static str) -> Binding {
    Binding { keys, action, help }
}

/// Bindings active in every pane.
pub const GLOBAL: &[Binding] = &[
    b(&[code(KeyCode::Tab)], Action::NextPane, "next pane"),
    b(&[code(KeyCode::BackTab)], Action::PrevPane, "previous pane"),
    b(&[ch('1')], Action::Goto(Pane::Nodes), "Nodes pane"),
    b(&[ch('2')], Action::Goto(Pane::Learn), "Learn pane"),
    b(&[ch('3')], Action::Goto(Pane::Edges), "Edges pane"),
    b(&[ch('4')], Action::Goto(Pane::Dag), "DAG pane"),
    b(&[ch('5')], Action::Goto(Pane::Confusion), "Confusion pane"),
    b(&[ch('6'), ch('?')], Action::ToggleHelp, "help (this list)"),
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

const MOVE: [Key; 2] = [code(KeyCode::Up), ch('k')];
const MOVE_DOWN: [Key; 2] = [code(KeyCode::Down), ch('j')];
const MOVE_LEFT: [Key; 2] = [code(KeyCode::Left), ch('h')];
const MOVE_RIGHT: [Key; 2] = [code(KeyCode::Right), ch('l')];

/// Nodes pane.
pub const NODES: &[Binding] = &[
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

/// Learn pane.
pub const LEARN: &[Binding] = &[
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

/// Edges pane.
pub const EDGES: &[Binding] = &[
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

/// DAG pane.
pub const DAG: &[Binding] = &[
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

/// Confusion pane.
pub const CONFUSION: &[Binding] = &[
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

/// The help.
pub const HELP: &[Binding] = &[
    b(&MOVE, Action::Up, "scroll up"),
    b(&MOVE_DOWN, Action::Down, "scroll down"),
    b(&[code(KeyCode::PageUp)], Action::PageUp, "scroll a page up"),
    b(
        &[code(KeyCode::PageDown), ch(' ')],
        Action::PageDown,
        "scroll a page down",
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

/// The bindings of a pane.
pub fn pane_bindings(p: Pane) -> &'static [Binding] {
    match p {
        Pane::Nodes => NODES,
        Pane::Learn => LEARN,
        Pane::Edges => EDGES,
        Pane::Dag => DAG,
        Pane::Confusion => CONFUSION,
        Pane::Help => HELP,
    }
}

fn lookup(table: &[Binding], k: Key) -> Option<Action> {
    table
        .iter()
        .find(|b| b.keys.contains(&k))
        .map(|b| b.action.clone())
}

/// The action of a key press in the app's current mode, if any.
pub fn map_key(app: &App, ev: KeyEvent) -> Option<Action> {
    // Shift is implied by the character for printable keys ('?', '+', '>').
    let mods = if matches!(ev.code, KeyCode::Char(_)) {
        ev.modifiers - KeyModifiers::SHIFT
    } else {
        ev.modifiers
    };
    let k = Key(ev.code, mods);
    if app.confirm_quit {
        return lookup(CONFIRM, k);
    }
    if app.recover.is_some() {
        return lookup(RECOVER, k);
    }
    if app.prompt.is_some() {
        let ctrl = mods.contains(KeyModifiers::CONTROL);
        if let KeyCode::Char(c) = ev.code {
            if !ctrl {
                return Some(Action::PromptChar(c));
            }
        }
        return lookup(PROMPT, k).or_else(|| if ctrl { lookup(GLOBAL, k) } else { None });
    }
    if app.pane == Pane::Edges && app.edges.entry.is_some() {
        if let KeyCode::Char(c) = ev.code {
            if c.is_ascii_digit() || c == '.' {
                return Some(Action::EntryChar(c));
            }
        }
        return lookup(ENTRY, k);
    }
    lookup(pane_bindings(app.pane), k).or_else(|| lookup(GLOBAL, k))
}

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

/// Help sections: (title, bindings).
pub fn help_sections() -> Vec<(&'static str, &'static [Binding])> {
    vec![
        ("Global", GLOBAL),
        ("1 Nodes", NODES),
        ("2 Learn", LEARN),
        ("3 Edges", EDGES),
        ("  typing a threshold", ENTRY),
        ("4 DAG", DAG),
        ("5 Confusion", CONFUSION),
        ("Typing a value", PROMPT),
        ("6 Help", HELP),
    ]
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
