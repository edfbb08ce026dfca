//! The terminal workbench (ARCHITECTURE.md, "The TUI"): an Elm-style layer over the session.
//!
//! - [`app`]: the model (session + derived workspace + per-pane view state);
//! - [`action`]: the message type, [`Action`];
//! - [`update`](mod@update): `update(&mut App, Action)`, the only entry point that changes it (the
//!   focused pane's actions go to its folder's handlers through the registry);
//! - [`keymap`]: key → action, from the key tables (the help is generated from them);
//! - [`jobs`]: background preparation / learning / fitting / layout, results pulled over
//!   channels;
//! - [`panes`]: one folder per pane (key table, handlers, drawing) behind the `Pane`
//!   trait and its registry, and the frame's layout; `ops`: what the handlers share;
//! - [`terminal`]: raw mode + alternate screen guard, panic hook, signal flags.
//!
//! It is part of the library behind the `tui` feature (the default): the binary's
//! `bnlab tui` calls [`run`], and the integration tests drive [`update::update`] without a
//! terminal. `action` ← `jobs` ← `app` ← `ops` ← `panes` ← `keymap` ← `update` is the import
//! order (no cycle; `tests/it/tui.rs` checks it).

pub mod action;
pub mod app;
pub mod jobs;
pub mod keymap;
pub(crate) mod ops;
pub mod panes;
pub mod terminal;
pub mod update;

use std::path::Path;
use std::sync::atomic::Ordering;
use std::sync::mpsc::{self, RecvTimeoutError};
use std::time::Duration;

use crossterm::event::{self, Event as TermEvent, KeyEventKind};

use self::action::Action;
use self::app::App;
use self::jobs::Jobs;
use self::update::update;

/// Opens the TUI on a session file (a new session if the file does not exist), with the
/// data file `data` if given, and runs until the user quits or a signal arrives.
///
/// Terminal events are read on a thread of their own and arrive over a channel, so the loop
/// keeps redrawing, pulling job results and watching the signal flag whatever the input
/// does. (When the terminal hangs up, crossterm's reader spins on end-of-file inside
/// `poll`/`read` and never returns; read on the loop's thread, that kept the TUI from
/// seeing SIGHUP, autosaving and exiting.) A failed draw (the terminal is gone) autosaves
/// too before the error is returned.
pub fn run(path: &Path, data: Option<&Path>, recover: bool) -> crate::Result<()> {
    let mut app = open_app(path, data, recover)?;
    // New layouts of the DAG pane are laid out by jobs, so no frame or key waits for one.
    app.dag.background = true;
    let io = |e: std::io::Error| crate::Error::internal(format!("terminal: {e}"));
    let guard = terminal::TerminalGuard::new().map_err(io)?;
    let result = event_loop(&mut app, guard);
    // The guard is gone: the terminal is restored, so these lines stay readable.
    for note in &app.exit_notes {
        eprintln!("bnlab: {note}");
    }
    result
}

fn event_loop(app: &mut App, mut guard: terminal::TerminalGuard) -> crate::Result<()> {
    let io = |e: std::io::Error| crate::Error::internal(format!("terminal: {e}"));
    let jobs = Jobs::default();
    let (tx, rx) = mpsc::channel::<TermEvent>();
    std::thread::spawn(move || {
        while let Ok(ev) = event::read() {
            if tx.send(ev).is_err() {
                break;
            }
        }
    });
    while !app.quit {
        if guard.signalled.load(Ordering::Relaxed) {
            update(app, Action::Signal);
            break;
        }
        for req in app.pending.drain(..) {
            jobs.spawn(req);
        }
        if let Err(e) = guard.terminal.draw(|f| panes::draw(f, app)) {
            update(app, Action::Signal);
            return Err(io(e));
        }
        let mut next = rx.recv_timeout(Duration::from_millis(80));
        loop {
            match next {
                Ok(TermEvent::Key(k)) if k.kind == KeyEventKind::Press => {
                    if let Some(a) = keymap::map_key(app, k) {
                        update(app, a);
                    }
                }
                Ok(_) | Err(RecvTimeoutError::Timeout) => {} // resize: the next draw adapts
                Err(RecvTimeoutError::Disconnected) => {
                    // The input is gone (the reader hit an error): save and stop.
                    update(app, Action::Signal);
                    break;
                }
            }
            // Take every key already typed before drawing again.
            match rx.try_recv() {
                Ok(ev) if !app.quit => next = Ok(ev),
                _ => break,
            }
        }
        for m in jobs.drain(500) {
            update(app, Action::Job(m));
        }
        update(app, Action::Tick);
    }
    Ok(())
}

/// The app on a session file (a new session if it does not exist), with the opening
/// actions queued: preparing the session's data, or reading `data` if given. With `recover`
/// the newest autosave newer than the session file is opened instead (marked unsaved);
/// without it such an autosave is offered (a y/n question).
pub fn open_app(path: &Path, data: Option<&Path>, recover: bool) -> crate::Result<App> {
    let newer = crate::session::autosave::newer_than_session(path);
    if recover && newer.is_none() {
        return Err(crate::Error::no_data(format!(
            "--recover: no autosave of {} newer than the file (looked at {})",
            path.display(),
            crate::session::autosave::candidates(path)
                .iter()
                .map(|p| p.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        )));
    }
    let exists = path.exists();
    let session = match (&newer, recover) {
        (Some(auto), true) => crate::session::load(auto)?,
        _ if exists => crate::session::load(path)?,
        _ => App::empty_session(path),
    };
    let mut app = App::new(session, path.to_path_buf());
    if recover {
        app.dirty = true;
    } else {
        app.recover = newer.clone();
    }
    let exists = exists || recover;
    match data {
        Some(d) => update(&mut app, Action::OpenData(d.to_path_buf())),
        None if exists => update(&mut app, Action::Open),
        None => {
            app.pane = action::Pane::DATA;
            app.message = Some((
                app::Level::Info,
                format!(
                    "new session {}: press o to open a data file (CSV)",
                    path.display()
                ),
            ));
        }
    }
    Ok(app)
}
