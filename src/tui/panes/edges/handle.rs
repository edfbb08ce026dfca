//! The Edges pane: the cursor over the edge matrix, the threshold (stepped, typed or
//! automatic), the presence rule, and forcing, forbidding or clearing the cursor arc.

use crate::ensemble::Presence;
use crate::session::commands::Command;
use crate::session::model::Threshold;

use crate::tui::action::Action;
use crate::tui::app::{App, PairList};
use crate::tui::ops::common::{command, error};
use crate::tui::ops::threshold::refresh_threshold;
use crate::tui::panes::edges::pair_rows;

/// Nodes of the edge matrix (0 without one).
fn matrix_n(app: &App) -> usize {
    app.matrix_names().map_or(0, <[String]>::len)
}

/// The threshold in use (an automatic one as last computed, 0.5 before that).
fn current_threshold(app: &App) -> f64 {
    match app.session.edges.threshold {
        Threshold::Value(v) => v,
        Threshold::Auto => app
            .session
            .results
            .as_ref()
            .and_then(|r| r.threshold)
            .unwrap_or(0.5),
    }
}

/// Sets the threshold and recomputes the DAG.
fn set_threshold(app: &mut App, t: Threshold) {
    if command(app, Command::SetThreshold(t)) {
        refresh_threshold(app);
    }
}

/// The arc under the cursor, by name (none on the diagonal).
fn cursor_arc(app: &App) -> Option<(String, String)> {
    let names = app.matrix_names()?;
    let (r, c) = (app.edges.row, app.edges.col);
    (r < names.len() && c < names.len() && r != c).then(|| (names[r].clone(), names[c].clone()))
}

/// Moves the pair list's selection by `step` rows and the grid cursor onto that pair (its
/// majority direction: row from, column to).
fn move_pair(app: &mut App, step: isize) {
    let rows = pair_rows(app);
    let Some(list) = app.edges.pairs.as_mut() else {
        return;
    };
    if rows.is_empty() {
        list.selected = 0;
        return;
    }
    let i = (list.selected as isize + step).clamp(0, rows.len() as isize - 1) as usize;
    list.selected = i;
    let (from, to) = rows[i].majority();
    app.edges.row = from;
    app.edges.col = to;
}

/// Changes the pair list's settings, keeping the selection on the list.
fn change_list(app: &mut App, f: impl FnOnce(&mut PairList)) {
    let list = app.edges.pairs.get_or_insert_with(PairList::default);
    f(list);
    list.selected = 0;
    move_pair(app, 0);
}

/// Enter in the threshold entry: sets the typed threshold ("75" is 75 %); a text that is
/// not a number, or a number out of range, keeps the entry open on the text and shows the
/// refused field.
fn commit_entry(app: &mut App) {
    let text = app.edges.entry.take().unwrap_or_default();
    let value = match text.parse::<f64>() {
        // "75" means 75 %.
        Ok(v) if v > 1.0 && v <= 100.0 => Some(v / 100.0),
        Ok(v) if (0.0..=1.0).contains(&v) => Some(v),
        _ => None,
    };
    match value {
        Some(v) => set_threshold(app, Threshold::Value(v)),
        // The entry stays open on the text and points at the field.
        None => {
            let shown = if text.parse::<f64>().is_ok() {
                text.clone()
            } else {
                format!("'{text}'")
            };
            let e = crate::ParamError::new(
                "",
                "threshold",
                shown,
                "a share in [0, 1] or a percentage in (1, 100] (type 75 or 0.75)",
            );
            error(app, &e);
            app.edges.entry = Some(text);
            app.edges.refused = Some(e);
        }
    }
}

/// Handles an action of the Edges pane.
pub(crate) fn edges_action(app: &mut App, a: &Action) {
    let n = matrix_n(app);
    let last = n.saturating_sub(1);
    if app.edges.pairs.is_some() {
        let step = match a {
            Action::Up => Some(-1),
            Action::Down => Some(1),
            Action::PageUp => Some(-10),
            Action::PageDown => Some(10),
            _ => None,
        };
        if let Some(s) = step {
            return move_pair(app, s);
        }
    }
    match a {
        Action::TogglePairList => {
            if n == 0 {
                return error(app, "no edge matrix yet: learn in pane 2");
            }
            if app.edges.pairs.take().is_none() {
                change_list(app, |_| {});
            }
        }
        Action::CyclePairSort => change_list(app, |l| l.sort = l.sort.next()),
        Action::ToggleUncertainPairs => change_list(app, |l| l.uncertain_only = !l.uncertain_only),
        Action::PairMinStrength(d) => change_list(app, |l| {
            let t = l.min_strength + *d as f64 / 100.0;
            l.min_strength = ((t * 100.0).round() / 100.0).clamp(0.0, 1.0);
        }),
        Action::Up => app.edges.row = app.edges.row.saturating_sub(1),
        Action::Down => app.edges.row = (app.edges.row + 1).min(last),
        Action::Left => app.edges.col = app.edges.col.saturating_sub(1),
        Action::Right => app.edges.col = (app.edges.col + 1).min(last),
        Action::PageUp => app.edges.row = app.edges.row.saturating_sub(10),
        Action::PageDown => app.edges.row = (app.edges.row + 10).min(last),
        Action::Threshold(step) => {
            let t = current_threshold(app) + *step as f64 / 100.0;
            let t = ((t * 100.0).round() / 100.0).clamp(0.0, 1.0);
            set_threshold(app, Threshold::Value(t));
        }
        Action::StartEntry => {
            app.edges.entry = Some(String::new());
            app.edges.refused = None;
        }
        Action::EntryChar(c) => {
            app.edges.refused = None;
            if let Some(e) = app.edges.entry.as_mut() {
                if e.len() < 8 {
                    e.push(*c);
                }
            }
        }
        Action::EntryBackspace => {
            app.edges.refused = None;
            if let Some(e) = app.edges.entry.as_mut() {
                e.pop();
            }
        }
        Action::EntryCommit => commit_entry(app),
        Action::AutoThreshold => set_threshold(app, Threshold::Auto),
        Action::FindNext => crate::tui::ops::find::find_next(app, &NODE_LIST),
        Action::TogglePresence => {
            let p = match app.session.edges.presence {
                Presence::Directed => Presence::Undirected,
                Presence::Undirected => Presence::Directed,
            };
            if command(app, Command::SetPresence(p)) {
                refresh_threshold(app);
            }
        }
        Action::Force | Action::Forbid | Action::ClearArc => match cursor_arc(app) {
            Some((x, y)) => {
                let cmd = match a {
                    Action::Force => Command::ForceEdge(x, y),
                    Action::Forbid => Command::ForbidEdge(x, y),
                    _ => Command::ClearEdge(x, y),
                };
                if command(app, cmd) {
                    refresh_threshold(app);
                    if let Some(sk) = app.session.results.as_ref().map(|r| r.skipped.clone()) {
                        if let Some((x, y)) = cursor_arc(app) {
                            if sk.contains(&(x.clone(), y.clone())) {
                                error(app, format!("{x} -> {y} would close a cycle: skipped"));
                            }
                        }
                    }
                }
            }
            None if n == 0 => error(app, "no edge matrix yet: learn in pane 2"),
            None => error(app, "the diagonal is not an arc"),
        },
        _ => {}
    }
}

/// The Edges pane's list for `/` and `n`: the edge matrix's rows (the cursor's "from" node).
pub(crate) static NODE_LIST: crate::tui::ops::find::NodeList = crate::tui::ops::find::NodeList {
    list: |app| app.matrix_names().map(|n| (n.to_vec(), app.edges.row)),
    select: |app, i| app.edges.row = i,
};
