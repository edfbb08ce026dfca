//! The help pane: scrolling (within what the last draw showed).

use crate::tui::action::Action;
use crate::tui::app::App;
use crate::tui::panes::keys::help_lines;

/// Handles an action of the help pane.
pub(crate) fn help_action(app: &mut App, a: &Action) {
    let total = help_lines("").len();
    let max = app.help.max_scroll.get().unwrap_or(total.saturating_sub(1));
    let page = app.help.page.get().unwrap_or(10);
    let s = &mut app.help.scroll;
    *s = match a {
        Action::Up => s.saturating_sub(1),
        Action::Down => *s + 1,
        Action::PageUp => s.saturating_sub(page),
        Action::PageDown => *s + page,
        _ => *s,
    }
    .min(max);
}
