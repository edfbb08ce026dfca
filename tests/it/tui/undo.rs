//! Undo and redo in the TUI (issue 27): `u` and Ctrl-R in every pane, the status line, the
//! results that come back with an undo, the redo branch saved in the session file.

use crossterm::event::{KeyCode, KeyEvent, KeyModifiers};

use bnlab::session::model::Stage;

use super::every_save::check;
use super::*;

fn key(app: &App, code: KeyCode, mods: KeyModifiers) -> Option<Action> {
    bnlab::tui::keymap::map_key(app, KeyEvent::new(code, mods))
}

#[test]
fn u_undoes_and_ctrl_r_redoes_in_every_pane_and_d_switches_the_rule() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = opened(dir.path(), true);
    for pane in Pane::ALL {
        app.pane = pane;
        let u = key(&app, KeyCode::Char('u'), KeyModifiers::NONE);
        assert!(matches!(u, Some(Action::Undo)), "{pane:?}: {u:?}");
        let r = key(&app, KeyCode::Char('r'), KeyModifiers::CONTROL);
        assert!(matches!(r, Some(Action::Redo)), "{pane:?}: {r:?}");
    }
    app.pane = Pane::Edges;
    let d = key(&app, KeyCode::Char('d'), KeyModifiers::NONE);
    assert!(matches!(d, Some(Action::TogglePresence)), "{d:?}");
    // While typing, `u` is a letter of the text.
    app.pane = Pane::Nodes;
    app.nodes.selected = 12; // level, continuous
    update(&mut app, Action::StartPrompt(PromptKind::Boundaries));
    assert!(app.prompt.is_some(), "{:?}", app.message);
    let u = key(&app, KeyCode::Char('u'), KeyModifiers::NONE);
    assert!(matches!(u, Some(Action::PromptChar('u'))), "{u:?}");
    // The help lists both.
    let help = bnlab::tui::keymap::help_lines("Nodes");
    assert!(help
        .iter()
        .any(|(_, l)| l.starts_with("u ") && l.contains("undo")));
    assert!(help
        .iter()
        .any(|(_, l)| l.starts_with("C-r ") && l.contains("redo")));
}

/// Edits in three panes, undone one by one (the status line names each), redone, and the
/// learned results coming back with the undo of the discretization change.
#[test]
fn undo_gives_back_settings_and_results_and_redo_the_edits() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = learned(dir.path(), true);
    update(&mut app, Action::Goto(Pane::Confusion));
    update(&mut app, Action::Evaluate);
    drive(&mut app);
    update(&mut app, Action::Save);
    let start = app.session.clone();
    assert!(start.results.as_ref().unwrap().confusion.is_some());
    let msg = |app: &App| {
        app.message
            .as_ref()
            .map(|m| m.1.clone())
            .unwrap_or_default()
    };

    // 1. A threshold burst (one entry), 2. a forced arc, 3. a discretization change, 4. learning.
    update(&mut app, Action::Goto(Pane::Edges));
    update(&mut app, Action::Threshold(5));
    update(&mut app, Action::Threshold(5));
    update(&mut app, Action::Right);
    update(&mut app, Action::Force);
    update(&mut app, Action::Goto(Pane::Nodes));
    for _ in 0..12 {
        update(&mut app, Action::Down);
    }
    update(&mut app, Action::More);
    update(&mut app, Action::Apply);
    drive(&mut app);
    update(&mut app, Action::Goto(Pane::Learn));
    update(&mut app, Action::Apply);
    drive(&mut app);
    let edited = app.session.clone();
    assert_eq!(edited.history.len(), start.history.len() + 4);
    assert_eq!(edited.results.as_ref().unwrap().stale, Some(Stage::Fit));

    // Undo, in the DAG pane (any pane): learning first.
    update(&mut app, Action::Goto(Pane::Dag));
    update(&mut app, Action::Undo);
    assert!(
        msg(&app).starts_with("undone: run learning"),
        "{}",
        msg(&app)
    );
    assert_eq!(app.pane, Pane::Dag, "undo stays in the pane");
    update(&mut app, Action::Undo);
    assert!(
        msg(&app).starts_with("undone: set discretization of level; preparing the data again"),
        "{}",
        msg(&app)
    );
    // The matrix and the fit from before the change are back before the preparation ends.
    assert_eq!(
        app.session.results.as_ref().unwrap().edge_matrix,
        start.results.as_ref().unwrap().edge_matrix
    );
    drive(&mut app);
    update(&mut app, Action::Undo);
    assert!(
        msg(&app).starts_with("undone: force BatteryAge -> Battery"),
        "{}",
        msg(&app)
    );
    update(&mut app, Action::Undo);
    assert!(
        msg(&app).starts_with("undone: threshold 0.60"),
        "{}",
        msg(&app)
    );
    // Back at the start, the whole session is the saved one (the redo branch aside).
    let mut back = app.session.clone();
    assert_eq!(back.redo.len(), 4);
    back.redo.clear();
    assert_eq!(back, start);
    // One more undoes the fit and evaluation from before; redone, they come back as they were.
    update(&mut app, Action::Undo);
    assert_eq!(msg(&app), "undone: fit parameters, evaluate");
    assert!(app.session.results.as_ref().unwrap().confusion.is_none());
    update(&mut app, Action::Redo);
    assert_eq!(msg(&app), "redone: fit parameters, evaluate");
    let mut back = app.session.clone();
    back.redo.clear();
    assert_eq!(back, start);
    update(&mut app, Action::Save);
    assert_eq!(check(&app.path), Vec::<String>::new());

    // Redo everything: the edited settings and history, and their results.
    for _ in 0..4 {
        update(&mut app, Action::Redo);
        assert!(msg(&app).starts_with("redone: "), "{}", msg(&app));
        drive(&mut app);
    }
    assert_eq!(app.session, edited);
    update(&mut app, Action::Redo);
    assert_eq!(msg(&app), "nothing to redo");
    update(&mut app, Action::Save);
    assert_eq!(check(&app.path), Vec::<String>::new());
}

/// The redo branch is saved with the session and a new edit drops it; an entry from a file
/// written before undo cannot be undone, and the status line says why.
#[test]
fn the_redo_branch_is_saved_and_the_next_edit_drops_it() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = learned(dir.path(), false);
    update(&mut app, Action::Threshold(-10));
    update(&mut app, Action::TogglePresence);
    update(&mut app, Action::AutoThreshold);
    update(&mut app, Action::Undo);
    assert_eq!(app.session.edges.threshold, Threshold::Value(0.4));
    assert_eq!(app.session.redo.len(), 1);
    update(&mut app, Action::Save);
    let text = std::fs::read_to_string(&app.path).unwrap();
    assert!(text.contains("redo: ["), "{text}");
    // Opened again, Ctrl-R redoes what the last run undid.
    let mut again = App::new(bnlab::session::load(&app.path).unwrap(), app.path.clone());
    update(&mut again, Action::Open);
    drive(&mut again);
    update(&mut again, Action::Redo);
    assert_eq!(again.session.edges.threshold, Threshold::Auto);
    assert!(again.session.redo.is_empty());
    update(&mut again, Action::Save);
    assert_eq!(check(&again.path), Vec::<String>::new());
    // Undo, then a new edit: the branch is gone.
    update(&mut again, Action::Undo);
    update(&mut again, Action::Goto(Pane::Edges));
    update(&mut again, Action::TogglePresence);
    assert!(again.session.redo.is_empty());
    update(&mut again, Action::Redo);
    assert_eq!(
        again.message.as_ref().unwrap(),
        &(bnlab::tui::app::Level::Error, "nothing to redo".to_string())
    );
    update(&mut again, Action::Save);
    // An old file's entry has no old values.
    let mut s = bnlab::session::load(&app.path).unwrap();
    s.redo.clear();
    for e in &mut s.history {
        e.before = None;
    }
    bnlab::session::save(&s, &app.path).unwrap();
    let text = std::fs::read_to_string(&app.path).unwrap();
    assert!(
        !text.contains("before:") && !text.contains("redo:"),
        "{text}"
    );
    let mut old = App::new(bnlab::session::load(&app.path).unwrap(), app.path.clone());
    update(&mut old, Action::Undo);
    let (level, m) = old.message.clone().unwrap();
    assert_eq!(level, bnlab::tui::app::Level::Error);
    assert!(
        m.starts_with(
            "cannot undo 'threshold on undirected strengths': it was saved by a bnlab without undo"
        ),
        "{m}"
    );
}
