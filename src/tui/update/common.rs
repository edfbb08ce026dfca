//! What every handler uses: the status line, session commands (checked and logged), job
//! ids, queueing a preparation, and cyclic stepping through a list.

use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use crate::session::commands::{apply, Command};

use crate::tui::action::JobKind;
use crate::tui::app::{App, Level, Running};
use crate::tui::jobs::JobRequest;

/// Puts an information message in the status line.
pub(super) fn info(app: &mut App, m: impl Into<String>) {
    app.message = Some((Level::Info, m.into()));
}

/// Puts an error message in the status line.
pub(super) fn error(app: &mut App, m: impl Into<String>) {
    app.message = Some((Level::Error, m.into()));
}

/// Applies a session command; on success marks the session dirty and says what was done.
pub(super) fn command(app: &mut App, cmd: Command) -> bool {
    let what = cmd.describe();
    match apply(&mut app.session, cmd, &crate::session::now()) {
        Ok(()) => {
            app.dirty = true;
            info(app, what);
            true
        }
        Err(e) => {
            error(app, e.to_string());
            false
        }
    }
}

fn new_id(app: &mut App) -> u64 {
    let id = app.next_id;
    app.next_id += 1;
    id
}

/// Registers a background job of `kind` (with its cancel flag, if it has one) and returns
/// its id; the caller queues the request.
pub(super) fn register_job(app: &mut App, kind: JobKind, cancel: Option<Arc<AtomicBool>>) -> u64 {
    let id = new_id(app);
    app.running.push(Running { id, kind, cancel });
    id
}

/// Requests a preparation of the session's data with the current settings. It goes through
/// the preparation slot (`app.prepare`): it starts now if none runs, else it waits for the
/// running one (whose result is then dropped), replacing any request already waiting. The
/// app waits for the newest request's id only.
pub(super) fn start_prepare(app: &mut App) {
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
pub(super) fn step_index(i: usize, len: usize, up: bool) -> usize {
    if up {
        (i + 1) % len
    } else {
        (i + len - 1) % len
    }
}
