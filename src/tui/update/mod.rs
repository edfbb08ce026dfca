//! The only code that changes the app: [`update`]`(&mut App, Action)`.
//!
//! User changes to the session go through [`crate::session::commands::apply`] (so they are
//! checked and logged in the history); heavy work is queued as a
//! [`JobRequest`](crate::tui::jobs::JobRequest) in `app.pending` for the event loop to
//! start, and its results come back as [`Action::Job`] messages.
//!
//! This module handles the global actions and routes the rest to the focused pane through
//! the registry ([`crate::tui::panes::Pane::update`]): each pane's handlers are in its
//! folder, `panes/<pane>/handle.rs`, and none imports another's. What they share is in
//! `ops` (status line, commands, job ids, the threshold step, prompts, data files, SLURM,
//! job results, `/` and `n`, the DAG's reference, undo and redo).

use crate::tui::ops::{common, data, find, jobs_done, prompt, reference, slurm, undo};
use crate::tui::panes::confusion::handle as confusion;
use crate::tui::panes::dag::handle as dag;
use crate::tui::panes::learn::handle as learn;
use crate::tui::panes::nodes::handle as nodes;

use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;

pub use crate::tui::action::Action;
use crate::tui::action::{JobKind, JobMsg, Pane, PromptKind};
use crate::tui::app::{App, Level};
use crate::tui::jobs::SingleJob;
pub use crate::tui::panes::learn::handle::DEFAULT_BOOTSTRAP;

use common::{error, info, start_prepare, step_index};
use prompt::start_prompt;

/// Restores the offered autosave (a fresh app on it, marked unsaved, its data prepared
/// again), or keeps the session file.
fn recover(app: &mut App, yes: bool) {
    let Some(auto) = app.recover.take() else {
        return;
    };
    if !yes {
        info(
            app,
            format!(
                "kept {}; the autosave stays at {}",
                app.path.display(),
                auto.display()
            ),
        );
        return;
    }
    match crate::session::load(&auto) {
        Ok(session) => {
            let next_id = app.next_id;
            let color = app.color;
            let background = app.dag.background;
            let path = app.path.clone();
            // A preparation already started keeps its slot, so the new one waits for it; one
            // still pending (not started) goes with the old app.
            let mut prepare = std::mem::take(&mut app.prepare);
            if app
                .pending
                .iter()
                .any(|r| Some(r.id()) == prepare.running())
            {
                prepare = SingleJob::default();
            }
            *app = App::new(session, path);
            app.next_id = next_id;
            app.color = color;
            app.dag.background = background;
            app.prepare = prepare;
            app.dirty = true;
            start_prepare(app);
            info(
                app,
                format!(
                    "restored {}: C-s saves it to {}",
                    auto.display(),
                    app.path.display()
                ),
            );
        }
        Err(e) => error(app, format!("cannot restore the autosave: {e}")),
    }
}

/// Accepts the typed value of the open prompt (on an error the prompt stays open, with the
/// text, and the status line says what is wrong).
fn commit_prompt(app: &mut App) {
    let Some(p) = app.prompt.take() else { return };
    let text = p.text.trim().to_string();
    let r = match p.kind {
        PromptKind::Boundaries => nodes::set_boundaries(app, &text),
        PromptKind::PcaVariance | PromptKind::PcaComponents => nodes::set_pca(app, p.kind, &text),
        PromptKind::DataPath => {
            data::open_data(app, PathBuf::from(&text));
            match &app.message {
                // `open_data` said what is wrong in the status line already.
                Some((Level::Error, m)) => Err(crate::Error::bad_param(m.clone())),
                _ => Ok(()),
            }
        }
        PromptKind::Target | PromptKind::SplitBy | PromptKind::TestRows | PromptKind::Seed => {
            confusion::typed_eval(app, p.kind, &text)
        }
        PromptKind::SlurmExport => slurm::slurm_export(app, &text),
        PromptKind::SlurmImport => slurm::slurm_import(app, &text),
        PromptKind::PredictData => confusion::start_predict(app, &text),
        PromptKind::PredictSave => confusion::save_predictions(app, &text),
        PromptKind::ExportDot => dag::export_dot(app, Path::new(&text)),
        PromptKind::ExportBif => dag::export_bif(app, Path::new(&text)),
        PromptKind::Find => find::find(app, &text, crate::tui::panes::pane(app.pane).node_list()),
        PromptKind::Reference => reference::typed_reference(app, &text),
    };
    if let Err(m) = r {
        // Keep the text for fixing; say what is wrong, and point at the refused field.
        let mut p = p;
        p.refuse(&m);
        app.prompt = Some(p);
        error(app, m);
    }
}

/// SIGHUP / SIGTERM, or the terminal is gone: autosave unsaved changes, cancel the jobs
/// that can be cancelled, quit.
fn signal(app: &mut App) {
    if app.dirty {
        match crate::session::autosave::write(&app.session, &app.path) {
            Ok(path) => {
                let m = format!(
                    "autosaved unsaved changes to {} (bnlab tui {} --recover restores them)",
                    path.display(),
                    app.path.display()
                );
                info(app, m.clone());
                app.exit_notes.push(m);
            }
            Err(e) => {
                let m = format!("could not autosave unsaved changes: {e}");
                error(app, m.clone());
                app.exit_notes.push(m);
            }
        }
    }
    for r in &app.running {
        if let Some(c) = &r.cancel {
            c.store(true, Ordering::Relaxed);
        }
    }
    app.quit = true;
}

/// Esc: cancels typing, closes the help or the predictions, else clears the message.
fn escape(app: &mut App) {
    if app.prompt.is_some() {
        app.prompt = None;
        info(app, "typing cancelled");
    } else if app.edges.entry.is_some() {
        app.edges.entry = None;
    } else if app.pane == Pane::HELP {
        app.pane = app.before_help;
    } else if crate::tui::panes::pane(app.pane).escape(app) {
        // The pane closed something of its own (the Confusion pane's predictions).
    } else {
        app.message = None;
    }
}

/// Applies one action to the app.
pub fn update(app: &mut App, action: Action) {
    if !matches!(action, Action::Tick) {
        // The commands of one action are joined in the history (undone together).
        app.undo.action += 1;
    }
    match action {
        Action::Tick => {
            app.ticks += 1;
            dag::queue_layout(app);
        }
        Action::Open => start_prepare(app),
        Action::Job(JobMsg::Event(id, e)) => {
            if app.running(JobKind::Learn).is_some_and(|r| r.id == id) {
                learn::learn_event(app, e);
            }
        }
        Action::Job(JobMsg::Done(id, JobKind::Layout, out)) => dag::layout_done(app, id, out),
        Action::Job(JobMsg::Done(id, kind, out)) => jobs_done::job_done(app, id, kind, out),
        Action::Signal => signal(app),
        Action::Recover(yes) => recover(app, yes),
        Action::ConfirmQuit(yes) => {
            app.confirm_quit = false;
            if yes {
                app.quit = true;
            } else {
                info(app, "not quitting");
            }
        }
        Action::Quit => {
            if app.dirty {
                app.confirm_quit = true;
            } else {
                app.quit = true;
            }
        }
        Action::Save => match crate::session::save(&app.session, &app.path) {
            Ok(()) => {
                app.dirty = false;
                let p = app.path.display().to_string();
                info(app, format!("saved {p}"));
            }
            Err(e) => error(app, e.to_string()),
        },
        Action::NextPane | Action::PrevPane => {
            let i = app.pane.index();
            let len = Pane::ALL.len();
            app.pane = Pane::ALL[step_index(i, len, matches!(action, Action::NextPane))];
        }
        Action::Goto(p) => app.pane = p,
        // `/` only where the focused pane lists nodes.
        Action::StartPrompt(PromptKind::Find)
            if crate::tui::panes::pane(app.pane).node_list().is_none() =>
        {
            error(app, crate::tui::panes::find_refusal());
        }
        Action::StartPrompt(kind) => start_prompt(app, kind),
        Action::PromptChar(c) => prompt::type_char(app, c),
        Action::PromptBackspace => prompt::backspace(app),
        Action::PromptEdit(e) => prompt::edit(app, e),
        Action::PromptCommit => commit_prompt(app),
        Action::OpenData(path) => data::open_data(app, path),
        Action::ToggleHelp => {
            app.help.scroll = 0;
            if app.pane == Pane::HELP {
                app.pane = app.before_help;
            } else {
                app.before_help = app.pane;
                app.pane = Pane::HELP;
            }
        }
        Action::Escape => escape(app),
        Action::Evaluate => confusion::evaluate(app),
        Action::TogglePosterior => app.confusion.posterior = !app.confusion.posterior,
        Action::Undo => undo::undo(app),
        Action::Redo => undo::redo(app),
        a => crate::tui::panes::pane(app.pane).update(app, &a),
    }
}

#[cfg(test)]
mod tests {
    //! The handlers' errors are the crate's (issue 31 §5): each refusal is matched by its
    //! variant, and a typed prompt's error is what the status line shows.
    use super::*;
    use crate::Error;

    /// An app on a new session in `dir` (no data, no results).
    fn empty(dir: &Path) -> App {
        let path = dir.join("s.ron");
        App::new(App::empty_session(&path), path)
    }

    #[test]
    fn refusals_are_typed_errors() {
        let dir = tempfile::tempdir().unwrap();
        let mut app = empty(dir.path());
        let bad = |r: crate::Result<()>| matches!(r, Err(Error::BadParameter(_)));
        let none = |r: crate::Result<()>| matches!(r, Err(Error::NoData(_)));
        // Nothing typed where something is needed: a bad parameter.
        assert!(bad(find::find(&mut app, "", None)));
        assert!(bad(slurm::slurm_export(&mut app, "")));
        assert!(bad(reference::typed_reference(&mut app, "")));
        assert!(bad(confusion::start_predict(&mut app, "")));
        assert!(matches!(
            confusion::typed_eval(&mut app, PromptKind::Seed, "-3"),
            Err(Error::Param(p)) if p.param == "seed" && p.value == "'-3'"
        ));
        assert!(bad(confusion::typed_eval(
            &mut app,
            PromptKind::Target,
            "nosuchnode"
        )));
        // Nothing to work on yet: no data.
        app.pane = Pane::HELP;
        assert!(none(find::find(&mut app, "x", None)));
        assert!(none(reference::typed_reference(&mut app, "x.dot")));
        assert!(none(dag::export_dot(&mut app, Path::new("x.dot"))));
        assert!(none(dag::export_bif(&mut app, Path::new("x.bif"))));
        assert!(none(confusion::start_predict(&mut app, "rows.csv")));
        assert!(none(confusion::save_predictions(&mut app, "out.csv")));
        assert!(none(nodes::set_boundaries(&mut app, "1, 2")));
        assert!(none(nodes::set_pca(
            &mut app,
            PromptKind::PcaVariance,
            "0.9"
        )));
        // The library's own errors pass through with their variant: an unreadable SLURM
        // job directory is an I/O error naming its file; malformed boundaries are refused
        // before the node is looked at, as a parameter error naming the token.
        let missing = dir.path().join("no-such-job");
        match slurm::slurm_import(&mut app, missing.to_str().unwrap()) {
            Err(Error::Io { path, .. }) => assert!(path.starts_with(&missing), "{path:?}"),
            other => panic!("{other:?}"),
        }
        assert!(matches!(
            nodes::set_boundaries(&mut app, "a, b"),
            Err(Error::Param(p)) if p.value == "'a'"
        ));
        // The session's own file is refused as an export target.
        crate::session::save(&app.session, &app.path).unwrap();
        let own = app.path.clone();
        assert!(bad(common::refuse_own_files(&app, &own)));
        assert!(common::refuse_own_files(&app, &dir.path().join("new.dot")).is_ok());
    }

    #[test]
    fn a_prompt_error_stays_in_the_prompt_and_the_status_line_shows_its_message() {
        let dir = tempfile::tempdir().unwrap();
        let mut app = empty(dir.path());
        app.pane = Pane::Confusion;
        update(&mut app, Action::StartPrompt(PromptKind::Seed));
        let p = app.prompt.as_mut().expect("the seed prompt");
        p.text = "x1".into();
        let want = confusion::typed_eval(&mut empty(dir.path()), PromptKind::Seed, "x1")
            .unwrap_err()
            .to_string();
        update(&mut app, Action::PromptCommit);
        assert_eq!(want, "seed 'x1': expected a whole number >= 0");
        assert_eq!(app.message, Some((Level::Error, want)));
        assert_eq!(app.prompt.as_ref().map(|p| p.text.as_str()), Some("x1"));
        // The prompt points at the refused field: its name, value and what it takes.
        let refused = app.prompt.as_ref().and_then(|p| p.refused.clone());
        assert_eq!(
            refused,
            Some(crate::ParamError::new(
                "",
                "seed",
                "'x1'",
                "a whole number >= 0"
            ))
        );
    }
}
