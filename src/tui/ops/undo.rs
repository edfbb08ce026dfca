//! `u` and Ctrl-R in every pane: undo and redo of the session's commands
//! ([`crate::session::undo`]), one user action at a time, with the results this run kept
//! around each command put back where they still fit, and the derived data brought up to
//! date (a preparation when the data's settings changed, the thresholded DAG otherwise).

use crate::session::model::{HistoryEntry, Results, Session, Stage};
use crate::session::undo;

use super::common::{drop_jobs_from, error, info, keep, start_prepare, trim};
use super::threshold::refresh_threshold;
use crate::tui::app::{App, KeptResults};

/// Whether the kept results `kept` can replace `now` after undoing or redoing a command
/// whose results start at `stage`: the stages before it must be stored alike (the same
/// results, and the same of them stale), since the command did not touch them.
fn fits(kept: &Option<Results>, now: &Option<Results>, stage: Stage) -> bool {
    let nothing = Results::stale_from(Stage::Prepare);
    let (a, b) = (
        kept.as_ref().unwrap_or(&nothing),
        now.as_ref().unwrap_or(&nothing),
    );
    let cap = |r: &Results| r.stale.map_or(stage, |x| x.min(stage));
    if cap(a) != cap(b) {
        return false;
    }
    let below = |s: Stage| s < stage;
    (!below(Stage::Prepare) || (a.nodes == b.nodes && a.rows == b.rows && a.prep == b.prep))
        && (!below(Stage::Learn)
            || (a.edge_matrix == b.edge_matrix
                && a.runs == b.runs
                && a.finished_runs == b.finished_runs))
        && (!below(Stage::Threshold)
            || (a.threshold == b.threshold
                && a.dag == b.dag
                && a.skipped == b.skipped
                && a.score == b.score
                && a.shd == b.shd))
        && (!below(Stage::Fit) || a.parameters == b.parameters)
        && (!below(Stage::Evaluate) || (a.confusion == b.confusion && a.baselines == b.baselines))
}

/// One step of an undo or redo on `t`: `step` moves one entry; the kept results for it
/// (`kept`) replace the invalidated ones when they fit. Returns the entry and the results
/// from before the step (to keep for the opposite direction).
fn step(
    t: &mut Session,
    step: fn(&mut Session) -> crate::Result<HistoryEntry>,
    kept: Option<KeptResults>,
) -> crate::Result<(HistoryEntry, KeptResults)> {
    let was = KeptResults(t.results.clone());
    let e = step(t)?;
    if let Some(KeptResults(k)) = kept {
        if fits(&k, &t.results, e.command.stale_from()) {
            t.results = k;
        }
    }
    Ok((e, was))
}

/// `u`: undoes the last user action (its joined commands together).
pub(crate) fn undo(app: &mut App) {
    if app.prompt.is_some() {
        return error(app, "finish typing first (Enter accepts, Esc cancels)");
    }
    let mut t = app.session.clone();
    let mut before = app.undo.before.clone();
    let mut after = app.undo.after.clone();
    after.resize(t.redo.len(), None);
    let mut entries = Vec::new();
    loop {
        before.resize(t.history.len(), None);
        let kept = before.pop().flatten();
        match step(&mut t, undo::undo_entry, kept) {
            Ok((e, was)) => {
                after.push(Some(was));
                let joined = e.joined;
                entries.push(e);
                if !joined {
                    break;
                }
            }
            Err(e) => return error(app, e.to_string()),
        }
    }
    trim(&mut after);
    let data_changed = t.data.path != app.session.data.path;
    app.session = t;
    app.undo.before = before;
    app.undo.after = after;
    finish(app, &entries, data_changed, "undone");
}

/// Ctrl-R: redoes the most recently undone user action.
pub(crate) fn redo(app: &mut App) {
    if app.prompt.is_some() {
        return error(app, "finish typing first (Enter accepts, Esc cancels)");
    }
    let mut t = app.session.clone();
    let mut before = app.undo.before.clone();
    let mut after = app.undo.after.clone();
    let mut entries: Vec<HistoryEntry> = Vec::new();
    while entries.is_empty() || t.redo.last().is_some_and(|e| e.joined) {
        after.resize(t.redo.len(), None);
        let kept = after.pop().flatten();
        let at = t.history.len();
        match step(&mut t, undo::redo_entry, kept) {
            Ok((e, was)) => {
                keep(&mut before, at, was);
                entries.push(e);
            }
            Err(e) => return error(app, e.to_string()),
        }
    }
    let data_changed = t.data.path != app.session.data.path;
    app.session = t;
    app.undo.before = before;
    app.undo.after = after;
    finish(app, &entries, data_changed, "redone");
}

/// After an undo or redo of `entries`: drops the jobs computing stale stages, brings the
/// derived data up to date and says what was done and what is left to compute.
fn finish(app: &mut App, entries: &[HistoryEntry], data_changed: bool, done: &str) {
    let Some(stage) = entries.iter().map(|e| e.command.stale_from()).min() else {
        return;
    };
    app.dirty = true;
    app.message = None;
    // A later command starts a new action (never joined to these entries).
    app.undo.last_command = None;
    drop_jobs_from(app, stage);
    app.nodes.draft = None;
    app.learn.draft = None;
    app.confusion.draft = None;
    app.ws.fitted = None;
    let n = app.session.nodes.len();
    app.nodes.selected = app.nodes.selected.min(n.saturating_sub(1));
    let mut what = format!("{done}: {}", undo::describe(entries));
    if stage == Stage::Prepare {
        app.ws.prepared = None;
        app.ws.dag = None;
        if data_changed {
            app.ws.table = None;
            app.ws.truth = None;
            app.ws.views = Default::default();
        }
        start_prepare(app);
        what.push_str("; preparing the data again");
    } else {
        refresh_threshold(app);
    }
    let m = app.matrix_names().map_or(0, <[String]>::len);
    app.edges.row = app.edges.row.min(m.saturating_sub(1));
    app.edges.col = app.edges.col.min(m.saturating_sub(1));
    let r = app.session.results.as_ref();
    let holds = |s: Stage| r.is_some_and(|r| r.holds(s));
    if app.session.learning.is_some() && !holds(Stage::Learn) {
        what.push_str("; learn again in pane 2 (Enter)");
    } else if app.session.model.is_some() && holds(Stage::Threshold) && !holds(Stage::Fit) {
        what.push_str("; e in pane 5 fits again");
    }
    if let Some((crate::tui::app::Level::Error, _)) = &app.message {
        // An error of the refresh (a threshold that cannot be computed) stays visible.
        return;
    }
    info(app, what);
}
