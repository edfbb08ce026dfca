//! What every handler uses: the status line, session commands (checked and logged), job
//! ids, queueing a preparation, and cyclic stepping through a list.

use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use std::sync::atomic::Ordering;

use crate::session::commands::{apply, Command};
use crate::session::model::Stage;

use crate::tui::action::JobKind;
use crate::tui::app::{App, KeptResults, Level, Running, UNDO_BYTES};
use crate::tui::jobs::JobRequest;

/// Puts an information message in the status line.
pub(crate) fn info(app: &mut App, m: impl Into<String>) {
    app.message = Some((Level::Info, m.into()));
}

/// Puts an error message in the status line.
pub(crate) fn error(app: &mut App, m: impl std::fmt::Display) {
    app.message = Some((Level::Error, m.to_string()));
}

/// Applies a session command; on success marks the session dirty and says what was done.
///
/// A command makes the results from its stage on stale, so the running jobs that compute
/// them are dropped (a learning job is cancelled): their results would be for settings the
/// session no longer has. A change of the preparation's settings also drops the prepared
/// data, so that no job starts on them. A second command of the same user action is joined to the first
/// in the history (undone together), and the results from before each new entry are kept
/// for undo.
pub(crate) fn command(app: &mut App, cmd: Command) -> bool {
    try_command(app, cmd).is_ok()
}

/// [`command`], giving back the refusal (whose message the status line shows already), so
/// that a pane can point at a refused parameter ([`crate::Error::param_error`]).
pub(crate) fn try_command(app: &mut App, cmd: Command) -> crate::Result<()> {
    let what = cmd.describe();
    let stage = cmd.stale_from();
    let len = app.session.history.len();
    let results = app.session.results.clone();
    match apply(&mut app.session, cmd, &crate::session::now()) {
        Ok(()) => {
            app.dirty = true;
            if app.session.history.len() > len {
                let same_action = app.undo.last_command == Some(app.undo.action);
                if let (true, Some(e)) = (same_action && len > 0, app.session.history.last_mut()) {
                    e.joined = true;
                }
                keep(&mut app.undo.before, len, KeptResults(results));
            }
            app.undo.after.clear();
            app.undo.last_command = Some(app.undo.action);
            let dropped = drop_jobs_from(app, stage);
            if stage == Stage::Prepare {
                // The prepared data no longer fit the settings: nothing may learn or fit on
                // them until the new preparation lands.
                app.ws.prepared = None;
                app.ws.dag = None;
                app.ws.fitted = None;
            }
            if dropped.is_empty() {
                info(app, what);
            } else {
                info(
                    app,
                    format!("{what}; {} stopped (its input changed)", dropped.join(", ")),
                );
            }
            Ok(())
        }
        Err(e) => {
            error(app, e.to_string());
            Err(e)
        }
    }
}

/// Puts `kept` at index `at` of an undo list (after padding it or cutting it to `at`), and
/// forgets the oldest kept results beyond [`UNDO_BYTES`].
pub(crate) fn keep(list: &mut Vec<Option<KeptResults>>, at: usize, kept: KeptResults) {
    list.resize(at, None);
    list.push(Some(kept));
    trim(list);
}

/// Forgets the oldest kept results of an undo list beyond [`UNDO_BYTES`].
pub(crate) fn trim(list: &mut [Option<KeptResults>]) {
    trim_to(list, UNDO_BYTES);
}

/// Forgets the oldest kept results of an undo list beyond `budget` bytes (the newest are
/// always kept).
fn trim_to(list: &mut [Option<KeptResults>], budget: usize) {
    let mut total = 0;
    for k in list.iter_mut().rev() {
        if let Some(r) = k {
            total += r.bytes();
            if total > budget {
                *k = None;
            }
        }
    }
}

/// The stage a job of `kind` computes (`None`: it stores no result).
fn job_stage(kind: JobKind) -> Option<Stage> {
    match kind {
        JobKind::Prepare => Some(Stage::Prepare),
        JobKind::Learn => Some(Stage::Learn),
        JobKind::FitEvaluate => Some(Stage::Fit),
        JobKind::LoadData | JobKind::Predict | JobKind::Layout => None,
    }
}

/// Drops the running jobs that compute `stage` or a later one (their results are ignored
/// when they end; a learning job is cancelled) and returns their labels.
pub(crate) fn drop_jobs_from(app: &mut App, stage: Stage) -> Vec<&'static str> {
    let mut dropped = Vec::new();
    app.running.retain(|r| {
        let keep = job_stage(r.kind).is_none_or(|s| s < stage);
        if !keep {
            if let Some(c) = &r.cancel {
                c.store(true, Ordering::Relaxed);
            }
            // A preparation is replaced by a new one right away; it is not news.
            if r.kind != JobKind::Prepare {
                dropped.push(r.kind.label());
            }
        }
        keep
    });
    dropped
}

fn new_id(app: &mut App) -> u64 {
    let id = app.next_id;
    app.next_id += 1;
    id
}

/// Registers a background job of `kind` (with its cancel flag, if it has one) and returns
/// its id; the caller queues the request.
pub(crate) fn register_job(app: &mut App, kind: JobKind, cancel: Option<Arc<AtomicBool>>) -> u64 {
    let id = new_id(app);
    app.running.push(Running { id, kind, cancel });
    id
}

/// Requests a preparation of the session's data with the current settings. It goes through
/// the preparation slot (`app.prepare`): it starts now if none runs, else it waits for the
/// running one (whose result is then dropped), replacing any request already waiting. The
/// app waits for the newest request's id only.
pub(crate) fn start_prepare(app: &mut App) {
    app.running.retain(|r| r.kind != JobKind::Prepare);
    let id = register_job(app, JobKind::Prepare, None);
    let req = JobRequest::Prepare {
        id,
        session: app.session.clone(),
        base: app.base(),
        table: app.ws.table.clone(),
    };
    if let Some(req) = app.prepare.request(req) {
        app.pending.push(req);
    }
}

/// The index after (`up`) or before `i` in a list of `len`, wrapping around.
pub(crate) fn step_index(i: usize, len: usize, up: bool) -> usize {
    if up {
        (i + 1) % len
    } else {
        (i + len - 1) % len
    }
}

/// Refuses an export or a save of predictions onto one of the session's own inputs: the
/// session file (and its `.bak`), its data file and the CSV predicted from. Writing there
/// would destroy the work the session replays (the key monkey of issue 29 §5 saved
/// predictions over `car.csv`). Paths are compared as files, through links and `..`.
pub(crate) fn refuse_own_files(app: &App, target: &std::path::Path) -> crate::Result<()> {
    let Ok(t) = std::fs::canonicalize(target) else {
        return Ok(()); // a new file is no input
    };
    let base = app.base();
    let mut inputs = vec![app.path.clone(), app.path.with_extension("ron.bak")];
    if !app.session.data.path.is_empty() {
        inputs.push(crate::session::compute::resolve(
            &base,
            &app.session.data.path,
        ));
    }
    if let Some(p) = &app.confusion.predict_path {
        inputs.push(p.clone());
    }
    for input in inputs {
        if std::fs::canonicalize(&input).is_ok_and(|i| i == t) {
            return Err(crate::Error::bad_param(format!(
                "{} is one of the session's own files (its session, data or predicted \
                 rows): choose another file",
                target.display()
            )));
        }
    }
    Ok(())
}

/// A number in a few significant digits, without trailing zeros.
pub fn short_number(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let digits = (3 - v.abs().log10().floor() as i32).clamp(0, 6) as usize;
    let s = format!("{v:.digits$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kept_results_beyond_the_budget_are_forgotten_oldest_first() {
        // Empty results count 64 bytes each: a budget of 20 keeps the newest 20.
        let each = KeptResults(None).bytes();
        let mut list = vec![Some(KeptResults(None)); 30];
        list[2] = None;
        trim_to(&mut list, 20 * each);
        assert!(list[..10].iter().all(Option::is_none), "the oldest 10 go");
        assert!(list[10..].iter().all(Option::is_some));
        // The real budget keeps these.
        let mut list = vec![Some(KeptResults(None)); 30];
        keep(&mut list, 30, KeptResults(None));
        assert!(list.iter().all(Option::is_some));
        // Keeping at an earlier index cuts the list there (a new edit after undos).
        keep(&mut list, 3, KeptResults(None));
        assert_eq!(list.len(), 4);
        assert!(list[3].is_some());
    }
}
