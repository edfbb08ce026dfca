//! Key presses to actions, by mode (confirm, recover, prompt, a pane's mode such as the
//! threshold entry, [`crate::tui::panes::Pane::mode_key`], then the focused pane's table, then the global one). The tables are the panes' own
//! (`panes/<pane>/keys.rs`, through the registry [`crate::tui::panes::PANES`]) and the
//! shared ones of [`crate::tui::panes::keys`], which also generates the help from them, so
//! the help cannot drift from the behaviour.

use crossterm::event::{KeyCode, KeyEvent, KeyModifiers};

use super::action::Action;
use super::action::Pane;
use super::app::App;
pub use super::panes::edges::keys::ENTRY;
pub use super::panes::keys::{
    help_lines, help_sections, key_label, keys_label, Binding, Key, CONFIRM, GLOBAL, PROMPT,
    RECOVER,
};

/// The bindings of a pane.
pub fn pane_bindings(p: Pane) -> &'static [Binding] {
    super::panes::pane(p).keys()
}

use super::panes::keys::lookup;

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
        return lookup(PROMPT, k).or_else(|| if ctrl { lookup(&GLOBAL, k) } else { None });
    }
    // A mode of the focused pane (the Edges pane's threshold entry) takes every key.
    if let Some(a) = super::panes::pane(app.pane).mode_key(app, k) {
        return a;
    }
    lookup(pane_bindings(app.pane), k).or_else(|| lookup(&GLOBAL, k))
}
