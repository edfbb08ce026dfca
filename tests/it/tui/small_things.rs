//! Issue 27's "smaller things": prompt editing (cursor, Ctrl-U, Ctrl-W, Home/End, Tab path
//! completion), through the update loop and the key map.

use super::*;
use bnlab::tui::action::PromptEdit;
use crossterm::event::{KeyCode, KeyEvent, KeyModifiers};

fn key(app: &mut App, code: KeyCode, mods: KeyModifiers) {
    let a = bnlab::tui::keymap::map_key(app, KeyEvent::new(code, mods))
        .unwrap_or_else(|| panic!("{code:?} {mods:?} is not bound while typing"));
    update(app, a);
}

fn typed(app: &App) -> (String, usize) {
    let p = app.prompt.as_ref().unwrap();
    (p.text.clone(), p.cursor)
}

#[test]
fn prompts_take_cursor_keys_ctrl_u_ctrl_w_and_home_end() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = opened(dir.path(), false);
    update(&mut app, Action::StartPrompt(PromptKind::DataPath));
    let start = typed(&app).0;
    assert_eq!(
        typed(&app).1,
        start.chars().count(),
        "the cursor starts at the end"
    );
    let none = KeyModifiers::NONE;
    let ctrl = KeyModifiers::CONTROL;
    // Ctrl-U at the end deletes everything.
    key(&mut app, KeyCode::Char('u'), ctrl);
    assert_eq!(typed(&app), (String::new(), 0));
    for c in "/data/runs/grasp.csv".chars() {
        key(&mut app, KeyCode::Char(c), none);
    }
    // Ctrl-W removes the last path component, then the one before (with its slash).
    key(&mut app, KeyCode::Char('w'), ctrl);
    assert_eq!(typed(&app), ("/data/runs/".into(), 11));
    key(&mut app, KeyCode::Char('w'), ctrl);
    assert_eq!(typed(&app), ("/data/".into(), 6));
    // Home, typing inserts at the cursor; End and Left/Right move it.
    key(&mut app, KeyCode::Home, none);
    assert_eq!(typed(&app).1, 0);
    key(&mut app, KeyCode::Char('~'), none);
    assert_eq!(typed(&app), ("~/data/".into(), 1));
    key(&mut app, KeyCode::End, none);
    assert_eq!(typed(&app).1, 7);
    key(&mut app, KeyCode::Left, none);
    key(&mut app, KeyCode::Left, none);
    key(&mut app, KeyCode::Backspace, none);
    assert_eq!(typed(&app), ("~/daa/".into(), 4));
    key(&mut app, KeyCode::Delete, none);
    assert_eq!(typed(&app), ("~/da/".into(), 4));
    key(&mut app, KeyCode::Right, none);
    key(&mut app, KeyCode::Right, none);
    assert_eq!(typed(&app).1, 5, "Right stops at the end");
    // Ctrl-U in the middle keeps what follows the cursor; Ctrl-A / Ctrl-E are Home / End.
    key(&mut app, KeyCode::Char('a'), ctrl);
    key(&mut app, KeyCode::Right, none);
    key(&mut app, KeyCode::Right, none);
    key(&mut app, KeyCode::Char('u'), ctrl);
    assert_eq!(typed(&app), ("da/".into(), 0));
    key(&mut app, KeyCode::Char('e'), ctrl);
    assert_eq!(typed(&app).1, 3);
    // The prompt line shows the text with the cursor cell underlined.
    let (screen, buf) = render(&app, 80, 24);
    let row = screen
        .lines()
        .position(|l| l.contains("data file (CSV): da/"))
        .unwrap();
    let col = screen.lines().nth(row).unwrap().find("da/").unwrap() as u16 + 3;
    assert!(buf[(col, row as u16)]
        .modifier
        .contains(ratatui::style::Modifier::UNDERLINED));
}

#[test]
fn tab_completes_paths_in_file_prompts() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = opened(dir.path(), false);
    let d = dir.path().join("runs");
    std::fs::create_dir_all(d.join("grasp-2026")).unwrap();
    std::fs::write(d.join("grasp-a.csv"), "x\n").unwrap();
    std::fs::write(d.join("grasp-b.csv"), "x\n").unwrap();
    std::fs::write(d.join("other.csv"), "x\n").unwrap();
    std::fs::write(d.join(".grasp-hidden"), "x\n").unwrap();
    update(&mut app, Action::StartPrompt(PromptKind::DataPath));
    update(&mut app, Action::PromptEdit(PromptEdit::KillStart));
    let base = format!("{}/", d.display());
    for c in format!("{base}gr").chars() {
        update(&mut app, Action::PromptChar(c));
    }
    // Three entries start with "gr" (the hidden one does not count): the common part is
    // completed and the status line lists them.
    update(&mut app, Action::PromptEdit(PromptEdit::Complete));
    assert_eq!(typed(&app).0, format!("{base}grasp-"));
    let m = message(&app);
    assert!(
        m.starts_with("3 matches: grasp-2026/  grasp-a.csv  grasp-b.csv"),
        "{m}"
    );
    // One match: completed in full; a directory gets its slash.
    update(&mut app, Action::PromptChar('2'));
    update(&mut app, Action::PromptEdit(PromptEdit::Complete));
    assert_eq!(typed(&app).0, format!("{base}grasp-2026/"));
    // Completion works before the cursor and keeps the rest.
    update(&mut app, Action::PromptEdit(PromptEdit::KillWord));
    update(&mut app, Action::PromptChar('o'));
    update(&mut app, Action::PromptChar('X'));
    update(&mut app, Action::PromptEdit(PromptEdit::Left));
    update(&mut app, Action::PromptEdit(PromptEdit::Complete));
    assert_eq!(typed(&app), (format!("{base}other.csvX"), base.len() + 9));
    // No match says so and changes nothing.
    update(&mut app, Action::PromptEdit(PromptEdit::End));
    update(&mut app, Action::PromptEdit(PromptEdit::Complete));
    assert_eq!(typed(&app).0, format!("{base}other.csvX"));
    assert!(
        message(&app).contains("starts with 'other.csvX'"),
        "{}",
        message(&app)
    );
    // Committing the completed path opens it (a prompt for a file, relative paths from the
    // working directory).
    update(&mut app, Action::Escape);
    // A prompt for a number does not complete.
    update(&mut app, Action::Goto(Pane::Confusion));
    update(&mut app, Action::StartPrompt(PromptKind::Seed));
    let before = typed(&app);
    update(&mut app, Action::PromptEdit(PromptEdit::Complete));
    assert_eq!(typed(&app), before);
    assert!(
        message(&app).contains("completes paths only"),
        "{}",
        message(&app)
    );
}

#[test]
fn predictions_default_to_a_path_git_ignores() {
    // `w` offers DIR/STEM.predictions.csv next to the predicted CSV; for a CSV in the
    // repository's data/ that path must be one git ignores (not an untracked file).
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let check = |rel: &str| {
        std::process::Command::new("git")
            .arg("-C")
            .arg(root)
            .args(["check-ignore", "-q", "--no-index", rel])
            .status()
    };
    let Ok(control) = check("data/grasp.csv") else {
        eprintln!("git not found: skipped");
        return;
    };
    assert!(!control.success(), "a data file is not ignored");
    // The same default as pane 5's w (shown by its prompt in predict_pane.rs's test).
    let default = Path::new("data/new-grasps.csv")
        .with_file_name("new-grasps.predictions.csv")
        .display()
        .to_string();
    assert!(
        check(&default).unwrap().success(),
        "{default} is not ignored"
    );
}

#[test]
fn the_status_line_never_cuts_off_a_y_n_question() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = opened(dir.path(), false);
    // A long autosave path, as a session deep in a project has.
    let deep = dir
        .path()
        .join("projects/robot-grasping/experiments/2026-12/sessions/car.autosave.ron");
    app.recover = Some(deep.clone());
    for w in [60u16, 80, 120, 200] {
        let (screen, _) = render(&app, w, 24);
        let last = screen.lines().last().unwrap().trim_end().to_string();
        assert!(last.ends_with("restore it? y/n"), "{w} columns: {last}");
        assert!(last.chars().count() <= w as usize, "{last}");
        // The end of the path (the file name) is kept whenever there is room for it.
        if w >= 80 {
            assert!(last.contains("car.autosave.ron"), "{w} columns: {last}");
        }
        if w >= 200 {
            assert!(last.contains(&deep.display().to_string()), "{last}");
        }
    }
    app.recover = None;
    app.confirm_quit = true;
    let (screen, _) = render(&app, 80, 24);
    assert!(screen
        .lines()
        .last()
        .unwrap()
        .trim_end()
        .ends_with("quit anyway? y/n"));
    // The parts: whole when they fit, the path cut from the left, then dropped.
    use bnlab::tui::panes::fit_question;
    assert_eq!(fit_question("a (", "/x/y", "): y/n", 20), "a (/x/y): y/n");
    assert_eq!(
        fit_question("a (", "/0123456789/abc.ron", "): y/n", 20),
        "a (…89/abc.ron): y/n"
    );
    assert_eq!(
        fit_question("long head (", "/0123456789/abc.ron", "): restore? y/n", 30),
        "newer autosave: restore? y/n"
    );
}

#[test]
fn pane_5_down_goes_below_and_asks_for_learning_before_e() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = opened(dir.path(), false);
    update(&mut app, Action::Goto(Pane::Confusion));
    // Nothing learned yet: the pane says to learn first, not "Press e".
    let (screen, _) = render(&app, 80, 24);
    assert!(!screen.contains("Press e"), "{screen}");
    assert!(screen.contains("learn in pane 2 (Enter) first"), "{screen}");
    // Down from the target goes to the field drawn below it (same column, next row).
    let cell = |screen: &str, label: &str| -> (usize, usize) {
        screen
            .lines()
            .enumerate()
            .find_map(|(r, l)| l.find(label).map(|c| (r, l[..c].chars().count())))
            .unwrap_or_else(|| panic!("{label} not on screen:\n{screen}"))
    };
    assert_eq!(app.confusion.field, 0);
    let (_, buf) = render(&app, 80, 24);
    let selected_at = |buf: &Buffer, app: &App| {
        let _ = app;
        (0..24u16)
            .flat_map(|y| (0..80u16).map(move |x| (x, y)))
            .find(|&(x, y)| {
                y > 1
                    && y < 6
                    && buf[(x, y)]
                        .modifier
                        .contains(ratatui::style::Modifier::REVERSED)
            })
            .map(|(x, y)| (y as usize, x as usize))
    };
    let first = selected_at(&buf, &app).expect("a selected field");
    update(&mut app, Action::Down);
    let (screen, buf) = render(&app, 80, 24);
    let second = selected_at(&buf, &app).expect("a selected field");
    assert_eq!(second.0, first.0 + 1, "Down goes one row down");
    let label = EvalField::ALL[app.confusion.field].label();
    let (r, c) = cell(&screen, label);
    assert_eq!(r, second.0, "{screen}");
    assert!(c < second.1 && second.1 - c <= 12, "{screen}");
    let (_, c0) = cell(&screen, EvalField::ALL[0].label());
    assert_eq!(
        c, c0,
        "the field below the target is in the target's column"
    );
    // Learned: the pane now offers e.
    let mut app = learned(dir.path(), false);
    update(&mut app, Action::Goto(Pane::Confusion));
    let (screen, _) = render(&app, 80, 24);
    assert!(screen.contains("Press e"), "{screen}");
}

#[test]
fn b_explains_a_stored_evaluation_and_exports_after_e() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = learned(dir.path(), false);
    update(&mut app, Action::Goto(Pane::Confusion));
    update(&mut app, Action::Evaluate);
    drive(&mut app);
    update(&mut app, Action::Save);
    // Opened again: pane 5 shows the stored evaluation, but nothing is fitted in memory.
    let path = app.path.clone();
    let mut app = App::new(bnlab::session::load(&path).unwrap(), path);
    update(&mut app, Action::Open);
    drive(&mut app);
    update(&mut app, Action::Goto(Pane::Confusion));
    let (screen, _) = render(&app, 80, 24);
    assert!(screen.contains("Confusion: Starts"), "{screen}");
    update(&mut app, Action::Goto(Pane::Dag));
    update(&mut app, Action::ExportBif);
    assert!(app.prompt.is_none());
    let m = message(&app);
    assert!(
        m.contains("stored with the session") && m.contains("e in pane 5 refits"),
        "{m}"
    );
    // Doing what it says works: e, then b asks for the file.
    update(&mut app, Action::Goto(Pane::Confusion));
    update(&mut app, Action::Evaluate);
    drive(&mut app);
    update(&mut app, Action::Goto(Pane::Dag));
    update(&mut app, Action::ExportBif);
    assert_eq!(
        app.prompt.as_ref().map(|p| p.kind),
        Some(PromptKind::ExportBif),
        "{}",
        message(&app)
    );
}

#[test]
fn a_copied_session_says_how_to_find_its_data_and_data_re_points_it() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = tempfile::tempdir().unwrap();
    let copy = dir.path().join("car.ron");
    std::fs::copy(root.join("sessions/car.ron"), &copy).unwrap();
    let s = bnlab::session::load(&copy).unwrap();
    assert!(s.data.path.starts_with("../data/"), "{}", s.data.path);
    let app0 = bnlab::tui::open_app(&copy, None, false).unwrap();
    let mut app = app0;
    drive(&mut app);
    let m = message(&app);
    assert!(m.contains(&s.data.path), "{m}");
    assert!(m.contains("bnlab tui SESSION --data FILE.csv"), "{m}");
    // --data re-points it: the same nodes, the data read, and the saved session finds it.
    let data = root.join("data/car/car6000.csv");
    let mut app = bnlab::tui::open_app(&copy, Some(&data), false).unwrap();
    drive(&mut app);
    assert!(app.ws.prepared.is_some(), "{}", message(&app));
    assert_eq!(app.session.nodes, s.nodes);
    let resolved = compute::resolve(&app.base(), &app.session.data.path);
    assert_eq!(
        std::fs::canonicalize(resolved).unwrap(),
        std::fs::canonicalize(&data).unwrap()
    );
    // The truth network, next to the old data path, follows it.
    let truth = compute::resolve(&app.base(), app.session.truth.as_deref().unwrap());
    assert_eq!(
        std::fs::canonicalize(truth).unwrap(),
        std::fs::canonicalize(root.join("data/car/car.bif")).unwrap()
    );
    update(&mut app, Action::Save);
    let saved = bnlab::session::load(&copy).unwrap();
    assert!(compute::load_data(&saved, dir.path()).is_ok());
}

#[test]
fn before_enter_the_learn_pane_says_how_many_runs_and_how_long() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = opened(dir.path(), false);
    update(&mut app, Action::Goto(Pane::Learn));
    let data = &app.ws.prepared.as_ref().unwrap().prep.data;
    let planned = compute::ensemble_spec(&app.session, data)
        .unwrap()
        .plan(data.names())
        .unwrap()
        .runs
        .len();
    let (runs, workers, eta) = bnlab::tui::panes::learn::planned_runs(&app).unwrap();
    assert_eq!(runs, planned);
    let on = if app.learn.threads == 0 {
        "all cores".to_string()
    } else {
        format!("{workers} workers")
    };
    assert_eq!(eta, None, "no run timed yet");
    let (screen, _) = render(&app, 120, 40);
    let flat: String = screen.split_whitespace().collect::<Vec<_>>().join(" ");
    assert!(
        flat.contains(&format!("Enter learns {planned} runs on {on}")),
        "{screen}"
    );
    // Enter starts exactly those runs; afterwards the estimate comes from their durations.
    update(&mut app, Action::Apply);
    drive(&mut app);
    let p = app.learn.progress.clone().unwrap();
    assert_eq!(p.total, planned);
    let mean = p.durations.iter().sum::<f64>() / p.durations.len() as f64;
    let (_, workers, eta) = bnlab::tui::panes::learn::planned_runs(&app).unwrap();
    let want = (planned as f64 / workers as f64).ceil() * mean;
    assert!((eta.unwrap() - want).abs() < 1e-12);
    let (screen, _) = render(&app, 120, 40);
    assert!(screen.contains("finished. Enter learns"), "{screen}");
}

#[test]
fn the_pair_list_lists_sorts_filters_and_moves_the_grid_cursor() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = learned(dir.path(), false);
    let m = app.edge_matrix().unwrap().clone();
    let n = m.n();
    // By hand: every pair some run drew, strongest first.
    let mut want: Vec<(usize, usize, f64)> = (0..n)
        .flat_map(|a| (a + 1..n).map(move |b| (a, b)))
        .map(|(a, b)| (a, b, (m.share[a][b] + m.share[b][a]).min(1.0)))
        .filter(|p| p.2 > 0.0)
        .collect();
    want.sort_by(|x, y| y.2.total_cmp(&x.2));
    update(&mut app, Action::TogglePairList);
    let rows = bnlab::tui::panes::edges::pair_rows(&app);
    let truth_pairs = rows.iter().filter(|r| r.strength == 0.0).count();
    assert_eq!(rows.len(), want.len() + truth_pairs);
    for (r, w) in rows.iter().zip(&want) {
        assert_eq!(r.strength, w.2);
        assert_eq!((r.ab, r.ba), (m.share[r.a][r.b], m.share[r.b][r.a]));
        assert_eq!(r.both_ways, m.both_ways(r.a, r.b));
    }
    // Moving through the list moves the grid cursor onto the pair's majority direction.
    update(&mut app, Action::Down);
    let (from, to) = rows[1].majority();
    assert_eq!((app.edges.row, app.edges.col), (from, to));
    assert!(m.share[from][to] >= m.share[to][from]);
    // Filters: both-ways pairs only; a minimum strength.
    update(&mut app, Action::ToggleUncertainPairs);
    let both = bnlab::tui::panes::edges::pair_rows(&app);
    assert_eq!(
        both.len(),
        m.both_ways_pairs().len(),
        "{:?}",
        m.both_ways_pairs()
    );
    update(&mut app, Action::ToggleUncertainPairs);
    for _ in 0..10 {
        update(&mut app, Action::PairMinStrength(5));
    }
    let strong = bnlab::tui::panes::edges::pair_rows(&app);
    assert_eq!(
        strong.len(),
        want.iter().filter(|w| w.2 >= 0.5 - 1e-12).count()
    );
    assert!(strong.iter().all(|r| r.strength >= 0.5 - 1e-12));
    // Sorts: by name; farthest from the truth first (the fixture's truth is loaded).
    update(&mut app, Action::CyclePairSort); // uncertain first
    let unc = bnlab::tui::panes::edges::pair_rows(&app);
    let split = |r: &bnlab::tui::panes::edges::PairRow| (r.ab - r.ba).abs() / r.strength;
    assert!(unc.windows(2).all(|w| split(&w[0]) <= split(&w[1]) + 1e-12));
    update(&mut app, Action::CyclePairSort); // truth
    let off = bnlab::tui::panes::edges::pair_rows(&app);
    if off.iter().any(|r| r.truth.is_some()) {
        let d = |r: &bnlab::tui::panes::edges::PairRow| r.off_truth().unwrap();
        assert!(off.windows(2).all(|w| d(&w[0]) >= d(&w[1])));
    }
    update(&mut app, Action::CyclePairSort); // name
    let named = bnlab::tui::panes::edges::pair_rows(&app);
    let key = |r: &bnlab::tui::panes::edges::PairRow| (m.names[r.a].clone(), m.names[r.b].clone());
    assert!(named.windows(2).all(|w| key(&w[0]) <= key(&w[1])));
    // At 80x24 the list replaces the grid, the side panel stays; v shows the grid again.
    update(&mut app, Action::CyclePairSort); // strength
    for _ in 0..10 {
        update(&mut app, Action::PairMinStrength(-5));
    }
    let (s, _) = render(&app, 80, 24);
    let mut settings = insta::Settings::clone_current();
    settings.set_snapshot_path("../../snapshots");
    settings.set_prepend_module_to_snapshot(false);
    settings.bind(|| insta::assert_snapshot!("tui_Edges_pairs_80x24", s.clone()));
    assert!(s.contains("Pairs ("), "{s}");
    update(&mut app, Action::TogglePairList);
    assert!(app.edges.pairs.is_none());
    let (s, _) = render(&app, 80, 24);
    assert!(s.contains("Edge matrix"), "{s}");
}

/// Without prepared data the DAG is drawn from the matrix alone, through the session's one
/// threshold step (`compute::session_threshold`): a forced arc gets in whatever its share,
/// and an edit naming a node the matrix lacks (a hand-edited session) is an error in the
/// status line, never dropped in silence (issue 31 §7).
#[test]
fn threshold_without_prepared_data_uses_the_session_step_and_names_unknown_nodes() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = learned(dir.path(), false);
    app.ws.prepared = None;
    let matrix = app.edge_matrix().cloned().unwrap();
    let (i, j) = (
        matrix.names.iter().position(|n| n == "Gauge").unwrap(),
        matrix.names.iter().position(|n| n == "BatteryAge").unwrap(),
    );
    assert!(
        matrix.share[i][j] < 0.05,
        "a weak arc: {}",
        matrix.share[i][j]
    );
    app.session
        .edges
        .forced
        .push(("Gauge".to_string(), "BatteryAge".to_string()));
    update(&mut app, Action::Threshold(1));
    let dag = app.ws.dag.clone().expect("a DAG from the matrix alone");
    assert!(dag.has_edge(i, j), "the forced arc is in");
    let expected = compute::session_threshold(&app.session, &matrix.names, &matrix, None).unwrap();
    assert_eq!(dag.edges(), expected.thresholded.dag.edges());
    app.session
        .edges
        .forbidden
        .push(("Nope".to_string(), "Battery".to_string()));
    update(&mut app, Action::Threshold(1));
    assert!(app.ws.dag.is_none());
    assert!(
        message(&app).contains("unknown node 'Nope'"),
        "{}",
        message(&app)
    );
}
