//! TUI tests: `update` driven without a terminal, snapshots of every pane (TestBackend +
//! insta) with explicit style assertions, a render timing of a 37×37 matrix, the no-tty
//! behaviour of the binary, and a tmux end-to-end session (skipped without tmux).
//!
//! The TUI is the library's `bnlab::tui` module (feature `tui`).

use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;
use std::sync::mpsc::channel;

use bnlab::ensemble::{EdgeMatrix, Roots, RunOptions, RunSettings, Subsets};
use bnlab::learn::Algo;
use bnlab::network::bif::read_bif;
use bnlab::prep::spec::{Columns, Discretize, NodeKind, NodeSpec};
use bnlab::score::ScoreKind;
use bnlab::session::commands::Command;
use bnlab::session::compute;
use bnlab::session::model::{
    DataSource, Edges, Learning, Session, Split, SplitMethod, Stage, Threshold,
};
use ratatui::backend::TestBackend;
use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::Color;
use ratatui::Terminal;

use bnlab::tui::action::Action;
use bnlab::tui::action::{JobMsg, Pane, PromptKind};
use bnlab::tui::app::{App, EvalField, Plot};
use bnlab::tui::jobs::run_blocking;
use bnlab::tui::update::update;

use crate::common;

const CAR: [&str; 12] = [
    "BatteryAge",
    "Battery",
    "Starter",
    "Lights",
    "TurnsOver",
    "FuelPump",
    "FuelLine",
    "FuelSubsys",
    "Fuel",
    "Spark",
    "Starts",
    "Gauge",
];

/// Writes `car.csv` (CAR sample plus a numeric column `level` that depends on `Gauge`) and
/// `car.ron` into `dir`; returns the session path.
fn fixture(dir: &Path, with_level: bool) -> PathBuf {
    let net = read_bif(common::root().join("data/car/car.bif")).unwrap();
    let data = bnlab::network::sample::sample(&net, 1200, 11).unwrap();
    let mut text = Vec::new();
    bnlab::data::csv::write_discrete(&data, &mut text).unwrap();
    let text = String::from_utf8(text).unwrap();
    let gauge = data.index_of("Gauge").unwrap();
    let mut out = String::new();
    for (i, line) in text.lines().enumerate() {
        out.push_str(line);
        if with_level {
            if i == 0 {
                out.push_str(",level");
            } else {
                let full = data.label(i - 1, gauge) == "full";
                let v = if full { 10.0 } else { 0.0 } + (i % 7) as f64 * 0.5;
                out.push_str(&format!(",{v}"));
            }
        }
        out.push('\n');
    }
    std::fs::write(dir.join("car.csv"), out).unwrap();
    let mut nodes: Vec<NodeSpec> = CAR.iter().map(|n| NodeSpec::discrete(*n)).collect();
    if with_level {
        nodes.push(NodeSpec::continuous(
            "level",
            Columns::Auto,
            Discretize::EqualWidth { bins: vec![3] },
        ));
    }
    let session = Session {
        version: bnlab::session::VERSION,
        name: "car".into(),
        seed: 5,
        data: DataSource {
            path: "car.csv".into(),
            sha256: None,
        },
        missing: Default::default(),
        nodes,
        split: Some(Split::per_state("Starts", 40)),
        truth: Some(
            common::root()
                .join("data/car/car.bif")
                .display()
                .to_string(),
        ),
        reference: None,
        learning: Some(Learning {
            runs: RunSettings {
                bootstrap: Some(8),
                ..RunSettings::single(Algo::from_name("hc").unwrap(), ScoreKind::Bic)
            },
            forbidden: vec![],
            required: vec![],
            max_parents: None,
            weighting: Default::default(),
            counting: Default::default(),
            gaussian_into_discrete: false,
            em: None,
        }),
        edges: Edges::default(),
        model: None,
        results: None,
        history: vec![],
        redo: vec![],
    };
    let path = dir.join("car.ron");
    bnlab::session::save(&session, &path).unwrap();
    path
}

/// Runs every queued job to the end on this thread, feeding events and results back.
fn drive(app: &mut App) {
    while !app.pending.is_empty() {
        let req = app.pending.remove(0);
        let (id, kind) = (req.id(), req.kind());
        let (tx, rx) = channel();
        let out = run_blocking(req, Some(tx));
        for e in rx.try_iter() {
            update(app, Action::Job(JobMsg::Event(id, e)));
        }
        update(app, Action::Job(JobMsg::Done(id, kind, out)));
    }
}

fn opened(dir: &Path, with_level: bool) -> App {
    let path = fixture(dir, with_level);
    let mut app = App::new(bnlab::session::load(&path).unwrap(), path);
    app.color = true;
    update(&mut app, Action::Open);
    drive(&mut app);
    app
}

fn learned(dir: &Path, with_level: bool) -> App {
    let mut app = opened(dir, with_level);
    update(&mut app, Action::Goto(Pane::Learn));
    update(&mut app, Action::Apply);
    drive(&mut app);
    update(&mut app, Action::Goto(Pane::Edges));
    app
}

fn last_command(app: &App) -> &Command {
    &app.session.history.last().unwrap().command
}

#[test]
fn open_prepares_and_learning_fills_the_matrix() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = opened(dir.path(), false);
    assert!(app.ws.prepared.is_some(), "{:?}", app.message);
    let r = app.session.results.as_ref().unwrap();
    assert_eq!(r.nodes.len(), 12);
    assert_eq!(r.rows, (1200 - 80, 80));
    assert!(!app.dirty, "opening is not an edit");
    // Learning without data prepared is refused; here it is prepared.
    update(&mut app, Action::Goto(Pane::Learn));
    update(&mut app, Action::Apply);
    assert_eq!(app.pending.len(), 1);
    drive(&mut app);
    let p = app.learn.progress.as_ref().unwrap();
    assert_eq!((p.total, p.done), (8, 8), "8 bootstrap runs");
    assert_eq!(p.scores.len(), 8);
    let r = app.session.results.as_ref().unwrap();
    assert_eq!(r.runs, (8, 8));
    assert!(r.edge_matrix.is_some() && !r.dag.is_empty());
    assert!(matches!(last_command(&app), Command::RunLearning));
    // The TUI's results are exactly what replay computes from the same settings.
    let again =
        compute::compute_all(&app.session, dir.path(), &RunOptions::default(), None, None).unwrap();
    assert_eq!(again.results.edge_matrix, r.edge_matrix);
    assert_eq!(again.results.dag, r.dag);
    assert_eq!(again.results.score, r.score);
    assert_eq!(again.results.shd, r.shd);
}

#[test]
fn threshold_steps_entry_and_auto() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = learned(dir.path(), false);
    assert_eq!(app.session.edges.threshold, Threshold::Value(0.5));
    update(&mut app, Action::Threshold(5));
    assert_eq!(app.session.edges.threshold, Threshold::Value(0.55));
    update(&mut app, Action::Threshold(-1));
    assert_eq!(app.session.edges.threshold, Threshold::Value(0.54));
    assert_eq!(
        last_command(&app),
        &Command::SetThreshold(Threshold::Value(0.54))
    );
    // The DAG follows: every kept arc's pair has the default (undirected) presence, share
    // a -> b plus b -> a, >= t, and it is the pair's stronger direction (no forced arcs here).
    let r = app.session.results.as_ref().unwrap();
    let m = r.edge_matrix.as_ref().unwrap();
    let idx = |n: &str| m.names.iter().position(|x| x == n).unwrap();
    for (a, b) in &r.dag {
        let (ab, ba) = (m.share[idx(a)][idx(b)], m.share[idx(b)][idx(a)]);
        assert!(ab + ba >= 0.54 - 1e-9 && ab >= ba, "{a} -> {b}: {ab} {ba}");
    }
    // At threshold 1.0 only arcs found by every run remain; at 0.0 at least as many.
    update(&mut app, Action::StartEntry);
    for c in "100".chars() {
        update(&mut app, Action::EntryChar(c));
    }
    update(&mut app, Action::EntryCommit);
    assert_eq!(
        app.session.edges.threshold,
        Threshold::Value(1.0),
        "100 = 100 %"
    );
    let strict = app.session.results.as_ref().unwrap().dag.len();
    update(&mut app, Action::StartEntry);
    for c in "0.3x".chars().filter(|c| *c != 'x') {
        update(&mut app, Action::EntryChar(c));
    }
    update(&mut app, Action::EntryBackspace);
    update(&mut app, Action::EntryChar('2'));
    update(&mut app, Action::EntryCommit);
    assert_eq!(app.session.edges.threshold, Threshold::Value(0.2));
    assert!(app.session.results.as_ref().unwrap().dag.len() >= strict);
    // Bad entry: a message naming the field, the entry kept open on it, nothing changes.
    update(&mut app, Action::StartEntry);
    update(&mut app, Action::EntryChar('.'));
    update(&mut app, Action::EntryCommit);
    assert_eq!(app.session.edges.threshold, Threshold::Value(0.2));
    assert!(app
        .message
        .as_ref()
        .unwrap()
        .1
        .starts_with("threshold '.': expected"));
    assert_eq!(app.edges.entry.as_deref(), Some("."));
    update(&mut app, Action::Escape);
    // Escape cancels typing.
    update(&mut app, Action::StartEntry);
    update(&mut app, Action::Escape);
    assert!(app.edges.entry.is_none());
    // Clamped at the ends.
    for _ in 0..30 {
        update(&mut app, Action::Threshold(5));
    }
    assert_eq!(app.session.edges.threshold, Threshold::Value(1.0));
    update(&mut app, Action::AutoThreshold);
    assert_eq!(app.session.edges.threshold, Threshold::Auto);
    let t = app.session.results.as_ref().unwrap().threshold.unwrap();
    assert!((0.0..=1.0).contains(&t));
}

#[test]
fn presence_toggle_keeps_pairs_by_undirected_strength() {
    use bnlab::ensemble::Presence;
    let dir = tempfile::tempdir().unwrap();
    let mut app = learned(dir.path(), false);
    // New sessions use the undirected rule (the default); switch to the directed one first.
    assert_eq!(app.session.edges.presence, Presence::Undirected);
    update(&mut app, Action::TogglePresence);
    assert_eq!(app.session.edges.presence, Presence::Directed);
    update(&mut app, Action::StartEntry);
    for c in "0.9".chars() {
        update(&mut app, Action::EntryChar(c));
    }
    update(&mut app, Action::EntryCommit);
    let share = |app: &App| {
        app.session
            .results
            .as_ref()
            .unwrap()
            .edge_matrix
            .clone()
            .unwrap()
    };
    let m = share(&app);
    let n = m.names.len();
    let dag = |app: &App| app.session.results.as_ref().unwrap().dag.clone();
    let directed = dag(&app);
    update(&mut app, Action::TogglePresence);
    assert_eq!(app.session.edges.presence, Presence::Undirected);
    assert_eq!(
        last_command(&app),
        &Command::SetPresence(Presence::Undirected)
    );
    let undirected = dag(&app);
    // Every pair whose shares in both directions add up to >= 0.9 is kept (the bootstrap
    // runs give no cycles at this level), and every kept arc is such a pair's majority
    // direction; the directed DAG's arcs are all among them.
    let idx = |x: &str| m.names.iter().position(|y| y == x).unwrap();
    let mut expected = 0;
    for i in 0..n {
        for j in i + 1..n {
            if m.share[i][j] + m.share[j][i] >= 0.9 {
                expected += 1;
            }
        }
    }
    assert_eq!(undirected.len(), expected);
    for (a, b) in &undirected {
        let (a, b) = (idx(a), idx(b));
        assert!(m.share[a][b] + m.share[b][a] >= 0.9);
        assert!(m.share[a][b] >= m.share[b][a]);
    }
    for arc in &directed {
        assert!(undirected.contains(arc));
    }
    update(&mut app, Action::TogglePresence);
    assert_eq!(app.session.edges.presence, Presence::Directed);
    assert_eq!(dag(&app), directed);
}

#[test]
fn force_forbid_clear_on_the_cursor() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = learned(dir.path(), false);
    let names = app.matrix_names().unwrap().to_vec();
    // Cursor: Starter -> Gauge (row 2, column 11), not an arc of CAR.
    update(&mut app, Action::Down);
    update(&mut app, Action::Down);
    for _ in 0..20 {
        update(&mut app, Action::Right);
    }
    assert_eq!(
        (app.edges.row, app.edges.col),
        (2, 11),
        "clamped at the last column"
    );
    let arc = (names[2].clone(), names[11].clone());
    update(&mut app, Action::Force);
    assert_eq!(app.session.edges.forced, vec![arc.clone()]);
    assert!(app.session.results.as_ref().unwrap().dag.contains(&arc));
    update(&mut app, Action::Forbid);
    assert!(app.session.edges.forced.is_empty());
    assert_eq!(app.session.edges.forbidden, vec![arc.clone()]);
    assert!(!app.session.results.as_ref().unwrap().dag.contains(&arc));
    update(&mut app, Action::ClearArc);
    assert!(app.session.edges.forbidden.is_empty());
    assert_eq!(last_command(&app), &Command::ClearEdge(arc.0, arc.1));
    // The diagonal is not an arc.
    update(&mut app, Action::PageUp);
    update(&mut app, Action::Left);
    update(&mut app, Action::Left);
    assert_eq!((app.edges.row, app.edges.col), (0, 9));
    for _ in 0..9 {
        update(&mut app, Action::Left);
    }
    let before = app.session.history.len();
    update(&mut app, Action::Force);
    assert_eq!(app.session.history.len(), before);
    assert!(app.message.as_ref().unwrap().1.contains("diagonal"));
}

#[test]
fn save_quit_and_signal() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = learned(dir.path(), false);
    assert!(app.dirty);
    update(&mut app, Action::Quit);
    assert!(app.confirm_quit && !app.quit, "asks first");
    update(&mut app, Action::ConfirmQuit(false));
    assert!(!app.confirm_quit && !app.quit);
    update(&mut app, Action::Threshold(10));
    update(&mut app, Action::Save);
    assert!(!app.dirty);
    let back = bnlab::session::load(&app.path).unwrap();
    assert_eq!(back, app.session);
    assert!(app.path.with_extension("ron.bak").exists());
    update(&mut app, Action::Threshold(-20));
    update(&mut app, Action::Signal);
    assert!(app.quit);
    let auto = bnlab::session::load(&dir.path().join("car.autosave.ron")).unwrap();
    assert_eq!(auto.edges.threshold, Threshold::Value(0.4));
    let mut app2 = opened(dir.path(), false);
    update(&mut app2, Action::Quit);
    assert!(app2.quit, "no question without changes");
    update(&mut app2, Action::ConfirmQuit(true));
    assert!(app2.quit);
}

#[test]
fn panes_help_and_cancel() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = opened(dir.path(), false);
    update(&mut app, Action::Goto(Pane::Nodes));
    update(&mut app, Action::NextPane);
    assert_eq!(app.pane, Pane::Learn);
    update(&mut app, Action::PrevPane);
    update(&mut app, Action::PrevPane);
    assert_eq!(app.pane, Pane::Help, "wraps around");
    update(&mut app, Action::Goto(Pane::Dag));
    update(&mut app, Action::ToggleHelp);
    assert_eq!(app.pane, Pane::Help);
    update(&mut app, Action::Escape);
    assert_eq!(app.pane, Pane::Dag);
    // Learn form: algorithm, score, roots, restarts, bootstrap, subsets, threads.
    update(&mut app, Action::Goto(Pane::Learn));
    update(&mut app, Action::Right);
    update(&mut app, Action::Down);
    update(&mut app, Action::Right);
    update(&mut app, Action::Down);
    update(&mut app, Action::Right);
    update(&mut app, Action::Down);
    update(&mut app, Action::More);
    update(&mut app, Action::Down);
    update(&mut app, Action::Less);
    update(&mut app, Action::Down);
    update(&mut app, Action::More);
    update(&mut app, Action::Down);
    update(&mut app, Action::Less);
    let d = app.learn.draft.clone().unwrap();
    assert_eq!(d.runs.algo.name(), "tabu");
    assert_eq!(d.runs.score, ScoreKind::Aic);
    assert_eq!(d.runs.roots, Roots::All);
    assert_eq!(d.runs.restarts, 2);
    assert_eq!(d.runs.bootstrap, None);
    assert_eq!(d.runs.subsets, Subsets::Cover { size: 11 });
    assert_eq!(app.learn.threads, 1);
    assert_eq!(
        app.session.learning.as_ref().unwrap().runs.algo.name(),
        "hc",
        "draft only"
    );
    // tabu takes no root: Apply is refused with the reason, the draft is kept.
    update(&mut app, Action::Apply);
    let (_, m) = app.message.clone().unwrap();
    assert!(
        m.contains("--roots applies to mwst, k2, gs-mwst only, not tabu"),
        "{m}"
    );
    assert_eq!(
        app.session.learning.as_ref().unwrap().runs.algo.name(),
        "hc"
    );
    assert!(app.running.is_empty());
    for _ in 0..4 {
        update(&mut app, Action::Up); // threads -> roots
    }
    update(&mut app, Action::Right);
    assert_eq!(app.learn.draft.as_ref().unwrap().runs.roots, Roots::Default);
    update(&mut app, Action::Apply);
    assert!(matches!(
        app.session.history[app.session.history.len() - 2].command,
        Command::SetLearning(_)
    ));
    let cancel = app.running[0].cancel.clone().unwrap();
    update(&mut app, Action::Cancel);
    assert!(cancel.load(Ordering::Relaxed));
    drive(&mut app);
    assert!(app.running.is_empty());
    // Every binding is in the help, and every key maps to its binding's action in its pane.
    let help = bnlab::tui::keymap::help_lines("Nodes");
    for (_, table) in bnlab::tui::keymap::help_sections() {
        for b in table {
            assert!(help.iter().any(|(_, l)| l.contains(b.help)), "{}", b.help);
        }
    }
    for pane in Pane::ALL {
        app.pane = pane;
        for b in bnlab::tui::keymap::pane_bindings(pane) {
            for k in b.keys {
                let ev = crossterm::event::KeyEvent::new(k.0, k.1);
                let got = bnlab::tui::keymap::map_key(&app, ev).unwrap();
                assert_eq!(format!("{got:?}"), format!("{:?}", b.action));
            }
        }
    }
}

#[test]
fn discretization_edit_reprepares() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = learned(dir.path(), true);
    update(&mut app, Action::Goto(Pane::Nodes));
    // Discrete node: refused with a message.
    update(&mut app, Action::CycleMethod);
    assert!(app.nodes.draft.is_none());
    for _ in 0..12 {
        update(&mut app, Action::Down);
    }
    assert_eq!(app.nodes.selected, 12);
    update(&mut app, Action::CycleMethod); // equal-width -> equal-frequency
    update(&mut app, Action::More); // 3 -> 4 bins
    update(&mut app, Action::ToggleSoft);
    update(&mut app, Action::SoftMore);
    update(&mut app, Action::TogglePca);
    update(&mut app, Action::TogglePca);
    let d = app.nodes.draft.clone().unwrap();
    let NodeKind::Continuous {
        discretize,
        soft,
        reduce,
        ..
    } = &d.kind
    else {
        panic!("continuous")
    };
    assert_eq!(
        discretize,
        &Some(Discretize::EqualFrequency { bins: vec![4] })
    );
    assert_eq!(*soft, Some(0.6));
    assert_eq!(*reduce, None);
    update(&mut app, Action::Apply);
    assert!(matches!(last_command(&app), Command::SetDiscretization(_)));
    assert!(
        app.session.results.as_ref().unwrap().edge_matrix.is_none(),
        "learning is stale"
    );
    drive(&mut app);
    let r = app.session.results.as_ref().unwrap();
    let level = r.nodes.iter().find(|n| n.name == "level").unwrap();
    assert_eq!(level.states.len(), 4);
    assert_eq!(level.counts.iter().sum::<usize>(), 1200 - 80);
    // Revert drops a draft.
    update(&mut app, Action::Less);
    assert!(app.nodes.draft.is_some());
    update(&mut app, Action::Revert);
    assert!(app.nodes.draft.is_none());
}

#[test]
fn evaluate_and_export() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = learned(dir.path(), false);
    update(&mut app, Action::Goto(Pane::Dag));
    update(&mut app, Action::ExportBif);
    assert!(app.prompt.is_none());
    assert!(app
        .message
        .as_ref()
        .unwrap()
        .1
        .contains("no fitted network"));
    update(&mut app, Action::Goto(Pane::Confusion));
    update(&mut app, Action::Evaluate);
    drive(&mut app);
    let c = app
        .session
        .results
        .as_ref()
        .unwrap()
        .confusion
        .clone()
        .unwrap();
    assert_eq!(c.target, "Starts");
    assert_eq!(c.rows(), 80);
    let again =
        compute::compute_all(&app.session, dir.path(), &RunOptions::default(), None, None).unwrap();
    assert_eq!(again.results.confusion, Some(c));
    update(&mut app, Action::TogglePosterior);
    assert!(app.confusion.posterior);
    update(&mut app, Action::Goto(Pane::Dag));
    // d and b ask for the file; the default is NAME.dag.dot / NAME.bif next to the session.
    update(&mut app, Action::ExportDot);
    let p = app.prompt.as_ref().unwrap();
    assert_eq!(p.kind, PromptKind::ExportDot);
    assert_eq!(p.text, dir.path().join("car.dag.dot").display().to_string());
    update(&mut app, Action::PromptCommit);
    assert!(app.prompt.is_none(), "{:?}", app.message);
    update(&mut app, Action::ExportBif);
    assert_eq!(
        app.prompt.as_ref().unwrap().text,
        dir.path().join("car.bif").display().to_string()
    );
    update(&mut app, Action::PromptCommit);
    // Another path, typed.
    let other = dir.path().join("out").join("mine.dot");
    std::fs::create_dir_all(other.parent().unwrap()).unwrap();
    type_prompt(&mut app, PromptKind::ExportDot, other.to_str().unwrap());
    assert_eq!(message(&app), format!("wrote {}", other.display()));
    assert_eq!(
        std::fs::read_to_string(&other).unwrap(),
        std::fs::read_to_string(dir.path().join("car.dag.dot")).unwrap()
    );
    // The session's own files are refused and left as they were: the session (also
    // through `..`), its backup and its data file.
    for own in [
        app.path.clone(),
        dir.path().join("out").join("..").join("car.ron"),
        dir.path().join("car.csv"),
    ] {
        let before = std::fs::read(&own).unwrap();
        type_prompt(&mut app, PromptKind::ExportDot, own.to_str().unwrap());
        assert!(app.prompt.is_some(), "{}", own.display());
        assert!(
            message(&app).contains("one of the session's own files"),
            "{}",
            message(&app)
        );
        assert_eq!(std::fs::read(&own).unwrap(), before);
        type_prompt(&mut app, PromptKind::ExportBif, own.to_str().unwrap());
        assert!(message(&app).contains("one of the session's own files"));
        assert_eq!(std::fs::read(&own).unwrap(), before);
        app.prompt = None;
    }
    // An empty path keeps the prompt open and says what to do.
    type_prompt(&mut app, PromptKind::ExportDot, "");
    assert!(app.prompt.is_some());
    assert!(message(&app).contains("give a file"), "{}", message(&app));
    let (names, dag) = bnlab::network::dot::read_structure(dir.path().join("car.dag.dot")).unwrap();
    assert_eq!(names, app.matrix_names().unwrap());
    assert_eq!(dag.edges(), app.ws.dag.as_ref().unwrap().edges());
    let net = read_bif(dir.path().join("car.bif")).unwrap();
    assert_eq!(net.dag.edges(), dag.edges());
}

fn render(app: &App, w: u16, h: u16) -> (String, Buffer) {
    let mut t = Terminal::new(TestBackend::new(w, h)).unwrap();
    t.draw(|f| bnlab::tui::panes::draw(f, app)).unwrap();
    let buf = t.backend().buffer().clone();
    let mut s = String::new();
    for y in 0..h {
        for x in 0..w {
            s.push_str(buf[(x, y)].symbol());
        }
        s.push('\n');
    }
    (s, buf)
}

#[test]
fn snapshots_of_every_pane() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = learned(dir.path(), true);
    update(&mut app, Action::Goto(Pane::Confusion));
    update(&mut app, Action::Evaluate);
    drive(&mut app);
    app.learn.progress = None; // its rates depend on wall time
    app.message = None;
    let mut settings = insta::Settings::clone_current();
    settings.set_snapshot_path("../snapshots");
    settings.set_prepend_module_to_snapshot(false);
    settings.bind(|| {
        for pane in Pane::ALL {
            app.pane = pane;
            for (w, h) in [(80, 24), (120, 40)] {
                let (s, _) = render(&app, w, h);
                insta::assert_snapshot!(format!("tui_{}_{w}x{h}", pane.title()), s);
            }
        }
    });
}

#[test]
fn shading_styles_and_no_color() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = learned(dir.path(), false);
    let m = app
        .session
        .results
        .as_ref()
        .unwrap()
        .edge_matrix
        .clone()
        .unwrap();
    // Find a cell with share 1 and one with share 0 among the visible columns.
    let (mut full, mut zero) = (None, None);
    for i in 0..12 {
        for j in 0..9 {
            if i != j && m.share[i][j] == 1.0 {
                full.get_or_insert((i, j));
            }
            if i != j && m.share[i][j] == 0.0 {
                zero.get_or_insert((i, j));
            }
        }
    }
    let (full, zero) = (full.unwrap(), zero.unwrap());
    app.edges.row = 11;
    app.edges.col = 11; // cursor away from both cells
                        // Wide enough for all 12 columns beside whole names.
    let area = Rect::new(0, 0, 80, 14);
    let cell = |app: &App, (i, j): (usize, usize)| {
        let mut buf = Buffer::empty(area);
        bnlab::tui::panes::edges::render_grid(app, area, &mut buf);
        let label = bnlab::tui::panes::edges::label_width(&m.names, 80, 14);
        let x = (label + bnlab::tui::panes::edges::CELL * j) as u16;
        let c = buf[(x + 1, 1 + i as u16)].clone();
        (c.bg, c.fg, c.modifier)
    };
    let (bg, fg, modi) = cell(&app, full);
    assert_eq!(bg, Color::Indexed(255), "share 1 is white");
    assert_eq!(fg, Color::Indexed(16));
    assert!(
        modi.contains(ratatui::style::Modifier::BOLD),
        "above threshold"
    );
    let (bg, _, modi) = cell(&app, zero);
    assert_eq!(bg, Color::Indexed(232), "share 0 is black");
    assert!(!modi.contains(ratatui::style::Modifier::BOLD));
    app.color = false;
    for c in [full, zero] {
        let (bg, fg, _) = cell(&app, c);
        assert_eq!(
            (bg, fg),
            (Color::Reset, Color::Reset),
            "NO_COLOR: no colour"
        );
    }
    // No colour anywhere on any pane under NO_COLOR, and no truecolor ever.
    for pane in Pane::ALL {
        app.pane = pane;
        let (_, buf) = render(&app, 80, 24);
        for c in buf.content() {
            assert_eq!((c.fg, c.bg), (Color::Reset, Color::Reset), "{pane:?}");
        }
        app.color = true;
        let (_, buf) = render(&app, 120, 40);
        for c in buf.content() {
            assert!(!matches!(c.fg, Color::Rgb(..)) && !matches!(c.bg, Color::Rgb(..)));
        }
        app.color = false;
    }
}

#[test]
fn render_37x37_edges_timing() {
    // Not a timing assertion: prints the time per frame (run with --nocapture to see it).
    let n = 37;
    let names: Vec<String> = (0..n).map(|i| format!("node{i:02}")).collect();
    let share: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            (0..n)
                .map(|j| {
                    if i == j {
                        0.0
                    } else {
                        ((i * 7 + j * 13) % 101) as f64 / 100.0
                    }
                })
                .collect()
        })
        .collect();
    let dir = tempfile::tempdir().unwrap();
    let path = fixture(dir.path(), false);
    let mut s = bnlab::session::load(&path).unwrap();
    s.nodes = names.iter().map(NodeSpec::discrete).collect();
    s.results = Some(bnlab::session::model::Results {
        edge_matrix: Some(EdgeMatrix {
            names: names.clone(),
            share,
            support: vec![vec![10; n]; n],
            runs: 10,
        }),
        ..Default::default()
    });
    let mut app = App::new(s, path);
    update(&mut app, Action::Goto(Pane::Edges));
    update(&mut app, Action::Threshold(20));
    // Without prepared data the DAG is drawn from the matrix; nothing is stored.
    let dag_arcs = app.ws.dag.as_ref().unwrap().edge_count();
    assert!(dag_arcs > 0);
    assert!(app.session.results.as_ref().unwrap().dag.is_empty());
    for _ in 0..30 {
        update(&mut app, Action::Down);
        update(&mut app, Action::Right);
    }
    assert_eq!((app.edges.row, app.edges.col), (30, 30));
    let (screen, _) = render(&app, 80, 24);
    assert!(
        screen.contains(" 31 node30"),
        "scrolled to the cursor:\n{screen}"
    );
    let frames = 200;
    let start = std::time::Instant::now();
    for _ in 0..frames {
        let _ = render(&app, 120, 40);
    }
    let per = start.elapsed().as_secs_f64() / frames as f64;
    println!("edges pane 37x37 at 120x40: {:.3} ms per frame", per * 1e3);
}

#[test]
fn without_a_terminal_prints_usage() {
    let dir = tempfile::tempdir().unwrap();
    let out = common::bnlab()
        .arg("tui")
        .arg(dir.path().join("x.ron"))
        .stdin(std::process::Stdio::null())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("usage: bnlab tui") && err.contains("terminal"),
        "{err}"
    );
    let out = common::bnlab()
        .stdin(std::process::Stdio::null())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&out.stdout).contains("Usage"));
}

/// The private tmux server (`-L`) of `tmux_end_to_end`, so it never touches the user's
/// default server and sessions.
fn e2e_socket() -> String {
    format!("bnlab-e2e-{}", std::process::id())
}

fn tmux(args: &[&str]) -> std::process::Output {
    std::process::Command::new("tmux")
        .arg("-L")
        .arg(e2e_socket())
        .args(args)
        .output()
        .unwrap()
}

fn wait_for(session: &str, text: &str) -> String {
    let mut screen = String::new();
    for _ in 0..100 {
        let out = tmux(&["capture-pane", "-p", "-t", session]);
        screen = String::from_utf8_lossy(&out.stdout).into_owned();
        if screen.contains(text) {
            return screen;
        }
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
    panic!("'{text}' did not appear:\n{screen}");
}

#[test]
fn tmux_end_to_end() {
    if std::process::Command::new("tmux")
        .arg("-V")
        .output()
        .is_err()
    {
        eprintln!("tmux not found: skipped");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let path = fixture(dir.path(), false);
    // Store computed results so the TUI opens on an edge matrix.
    let mut s = bnlab::session::load(&path).unwrap();
    let c = compute::compute_all(&s, dir.path(), &RunOptions::default(), None, None).unwrap();
    s.results = Some(c.results);
    bnlab::session::save(&s, &path).unwrap();
    let name = format!("bnlab-tui-{}", std::process::id());
    let cmd = format!("{} tui {}", env!("CARGO_BIN_EXE_bnlab"), path.display());
    let out = tmux(&["new", "-d", "-s", &name, "-x", "80", "-y", "24", &cmd]);
    assert!(out.status.success(), "{out:?}");
    let on_default = std::process::Command::new("tmux")
        .args(["has-session", "-t", &name])
        .output()
        .unwrap();
    assert!(
        !on_default.status.success(),
        "the session runs on the private server only"
    );
    let screen = wait_for(&name, "data ready");
    assert!(screen.contains("Edge matrix"), "{screen}");
    // Threshold 0.5 -> 0.55, cursor to Battery -> Starter, force it, save, quit.
    tmux(&["send-keys", "-t", &name, "[", "]", "]", "j", "l", "l", "f"]);
    wait_for(&name, "force Battery -> Starter");
    tmux(&["send-keys", "-t", &name, "C-s"]);
    wait_for(&name, "saved");
    tmux(&["send-keys", "-t", &name, "?"]);
    wait_for(&name, "Esc closes)");
    tmux(&["send-keys", "-t", &name, "q"]);
    for _ in 0..50 {
        if !tmux(&["has-session", "-t", &name]).status.success() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
    let gone = !tmux(&["has-session", "-t", &name]).status.success();
    if !gone {
        tmux(&["kill-session", "-t", &name]);
    }
    assert!(gone, "q quits when everything is saved");
    let back = bnlab::session::load(&path).unwrap();
    assert_eq!(back.edges.threshold, Threshold::Value(0.55));
    let steps = back
        .history
        .iter()
        .filter(|h| matches!(h.command, Command::SetThreshold(_)))
        .count();
    assert_eq!(steps, 1, "three threshold keys, one history entry");
    assert_eq!(
        back.edges.forced,
        vec![("Battery".to_string(), "Starter".to_string())]
    );
    assert!(back
        .history
        .iter()
        .any(|h| h.command == Command::ForceEdge("Battery".into(), "Starter".into())));
    assert!(back
        .results
        .unwrap()
        .dag
        .contains(&("Battery".into(), "Starter".into())));

    // A dropped connection: open again, change the threshold, kill the tmux session (the
    // TUI gets SIGHUP and its terminal hangs up). It must autosave and exit.
    // `exec`, so that the pane's process is the TUI itself.
    let exec = format!("exec {cmd}");
    let out = tmux(&["new", "-d", "-s", &name, "-x", "80", "-y", "24", &exec]);
    assert!(out.status.success(), "{out:?}");
    wait_for(&name, "data ready");
    tmux(&["send-keys", "-t", &name, "]"]);
    wait_for(&name, "threshold 0.60");
    let pids = tmux(&["list-panes", "-t", &name, "-F", "#{pane_pid}"]);
    let pid = String::from_utf8_lossy(&pids.stdout).trim().to_string();
    tmux(&["kill-session", "-t", &name]);
    let autosave = dir.path().join("car.autosave.ron");
    let alive = || std::path::Path::new(&format!("/proc/{pid}")).exists();
    for _ in 0..50 {
        if autosave.exists() && !alive() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
    assert!(!alive(), "the TUI exits on hang-up");
    tmux(&["kill-server"]);
    let saved = bnlab::session::load(&autosave).unwrap();
    assert_eq!(saved.edges.threshold, Threshold::Value(0.6));
}

/// The `fixture` with a numeric `level` and a 2-D node `pos` (pos.0 = row mod 10; pos.1 =
/// row mod 3, plus 5 when the car starts), discretized by 2 x 2 equal-width bins.
fn fixture_2d(dir: &Path) -> PathBuf {
    let path = fixture(dir, true);
    let csv = dir.join("car.csv");
    let text = std::fs::read_to_string(&csv).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let starts = header.iter().position(|h| *h == "Starts").unwrap();
    let mut out = String::new();
    for (i, line) in text.lines().enumerate() {
        out.push_str(line);
        if i == 0 {
            out.push_str(",pos.0,pos.1\n");
        } else {
            let yes = line.split(',').nth(starts) == Some("yes");
            let r = i - 1;
            let y = (r % 3) as f64 + if yes { 5.0 } else { 0.0 };
            out.push_str(&format!(",{},{y}\n", r % 10));
        }
    }
    std::fs::write(&csv, out).unwrap();
    let mut s = bnlab::session::load(&path).unwrap();
    s.nodes.push(NodeSpec::continuous(
        "pos",
        Columns::Auto,
        Discretize::EqualWidth { bins: vec![2] },
    ));
    bnlab::session::save(&s, &path).unwrap();
    path
}

fn opened_2d(dir: &Path) -> App {
    let path = fixture_2d(dir);
    let mut app = App::new(bnlab::session::load(&path).unwrap(), path);
    app.color = true;
    update(&mut app, Action::Open);
    drive(&mut app);
    app.pane = Pane::Nodes;
    app
}

fn select(app: &mut App, name: &str) {
    let i = app
        .session
        .nodes
        .iter()
        .position(|n| n.name == name)
        .unwrap();
    app.nodes.selected = i;
    app.nodes.draft = None;
}

fn type_prompt(app: &mut App, kind: PromptKind, text: &str) {
    update(app, Action::StartPrompt(kind));
    assert!(app.prompt.is_some(), "{:?}", app.message);
    while !app.prompt.as_ref().unwrap().text.is_empty() {
        update(app, Action::PromptBackspace);
    }
    for c in text.chars() {
        update(app, Action::PromptChar(c));
    }
    update(app, Action::PromptCommit);
}

fn message(app: &App) -> String {
    app.message
        .as_ref()
        .map(|m| m.1.clone())
        .unwrap_or_default()
}

#[test]
fn plot_data_comes_from_the_prepare_job() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = opened_2d(dir.path());
    assert!(app.ws.prepared.is_some(), "{:?}", app.message);
    let v = app.ws.view("pos").unwrap();
    assert_eq!(v.dims, 2);
    assert_eq!(v.x.len(), 1200, "every row of the file");
    assert_eq!(v.x_range, (0.0, 9.0));
    assert_eq!(v.y_range, Some((0.0, 7.0)));
    assert_eq!(v.boundaries_x, vec![4.5]);
    assert_eq!(v.boundaries_y, vec![3.5]);
    // Row r: pos.0 = r mod 10, so cell b0.* for r mod 10 < 5.
    for r in 0..20 {
        assert_eq!(v.states[r] / 2, usize::from(r % 10 >= 5), "row {r}");
    }
    let level = app.ws.view("level").unwrap();
    assert_eq!(level.dims, 1);
    assert!(level.y.is_none());
    assert_eq!(level.boundaries_x.len(), 2, "3 equal-width bins");
    assert!(app.ws.view("Starts").is_none(), "discrete");
    // v cycles counts -> histogram -> scatter -> counts.
    assert_eq!(app.nodes.plot, Plot::Counts);
    update(&mut app, Action::CyclePlot);
    assert_eq!(app.nodes.plot, Plot::Histogram);
    update(&mut app, Action::CyclePlot);
    assert_eq!(app.nodes.plot, Plot::Scatter);
    update(&mut app, Action::CyclePlot);
    assert_eq!(app.nodes.plot, Plot::Counts);
}

#[test]
fn typed_boundaries_are_validated_and_applied() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = opened_2d(dir.path());
    select(&mut app, "pos");
    // The prompt starts from the fitted boundaries.
    update(&mut app, Action::StartPrompt(PromptKind::Boundaries));
    assert_eq!(app.prompt.as_ref().unwrap().text, "4.5; 3.5");
    update(&mut app, Action::Escape);
    assert!(app.prompt.is_none());
    // Errors keep the prompt open with the text, and say what is wrong.
    type_prompt(&mut app, PromptKind::Boundaries, "1, x; 2");
    assert_eq!(
        message(&app),
        "boundaries of dimension 1 (counting from 1) 'x': expected a finite number"
    );
    assert_eq!(app.prompt.as_ref().unwrap().text, "1, x; 2");
    assert!(app.nodes.draft.is_none());
    type_prompt(&mut app, PromptKind::Boundaries, "1; 2; 3");
    assert!(
        message(&app).contains("pos has 2 dimensions after reduction"),
        "{}",
        message(&app)
    );
    type_prompt(&mut app, PromptKind::Boundaries, "3, 2; 1");
    assert!(
        message(&app).contains(
            "boundaries of dimension 1 (counting from 1) [3.0, 2.0]: expected strictly increasing"
        ),
        "{}",
        message(&app)
    );
    type_prompt(&mut app, PromptKind::Boundaries, "");
    assert!(
        message(&app).starts_with("boundaries '': expected numbers"),
        "{}",
        message(&app)
    );
    // Valid: a draft, applied as one command, prepared again.
    type_prompt(&mut app, PromptKind::Boundaries, "2, 6; 4");
    assert!(app.prompt.is_none());
    let manual = Discretize::Manual {
        boundaries: vec![vec![2.0, 6.0], vec![4.0]],
    };
    match &app.nodes.draft.as_ref().unwrap().kind {
        NodeKind::Continuous { discretize, .. } => assert_eq!(discretize, &Some(manual)),
        k => panic!("{k:?}"),
    }
    let before = app.session.history.len();
    update(&mut app, Action::Apply);
    assert_eq!(app.session.history.len(), before + 1);
    assert!(matches!(last_command(&app), Command::SetDiscretization(s) if s.name == "pos"));
    drive(&mut app);
    let r = app.session.results.as_ref().unwrap();
    let pos = r.nodes.iter().find(|n| n.name == "pos").unwrap();
    assert_eq!(pos.states.len(), 6, "3 x 2 cells");
    // pos.0 in 0..9 cut at 2 and 6: (2, 4, 4) of every 10 rows, on the training rows.
    let by_x: Vec<usize> = (0..3)
        .map(|i| pos.counts[2 * i] + pos.counts[2 * i + 1])
        .collect();
    let train = r.rows.0 as f64;
    for (c, share) in by_x.iter().zip([0.2, 0.4, 0.4]) {
        assert!((*c as f64 / train - share).abs() < 0.03, "{by_x:?}");
    }
    let v = app.ws.view("pos").unwrap();
    assert_eq!(v.boundaries_x, vec![2.0, 6.0]);
    // A single list applies to every dimension; discrete nodes have no boundaries.
    type_prompt(&mut app, PromptKind::Boundaries, "5");
    assert!(app.nodes.draft.is_some(), "{}", message(&app));
    select(&mut app, "Starts");
    update(&mut app, Action::StartPrompt(PromptKind::Boundaries));
    assert!(app.prompt.is_none());
    assert!(message(&app).contains("Starts is discrete"));
    // Manual bins cannot be stepped.
    select(&mut app, "pos");
    update(&mut app, Action::More);
    assert!(message(&app).contains("b types them"));
}

#[test]
fn pca_settings_by_typing_and_scale() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = opened_2d(dir.path());
    select(&mut app, "pos");
    let pca = |app: &App| match &app.nodes.draft.as_ref().unwrap().kind {
        NodeKind::Continuous { reduce, .. } => reduce.clone(),
        k => panic!("{k:?}"),
    };
    type_prompt(&mut app, PromptKind::PcaVariance, "150");
    // Refused as a parameter: the prompt stays open on the field (issue 31 §5).
    let refused = app.prompt.as_ref().and_then(|p| p.refused.clone()).unwrap();
    assert_eq!(
        (refused.param.as_str(), refused.value.as_str()),
        ("PCA variance", "'150'")
    );
    assert!(message(&app).contains("PCA variance '150': expected a share in (0, 1]"));
    assert!(app.nodes.draft.is_none());
    type_prompt(&mut app, PromptKind::PcaVariance, "95%");
    use bnlab::prep::spec::Reduce;
    assert_eq!(
        pca(&app),
        Some(Reduce::Pca {
            variance: Some(0.95),
            components: None,
            scale: false
        })
    );
    update(&mut app, Action::ToggleScale);
    type_prompt(&mut app, PromptKind::PcaComponents, "0");
    assert!(message(&app).contains("whole number >= 1"));
    type_prompt(&mut app, PromptKind::PcaComponents, "1");
    assert_eq!(
        pca(&app),
        Some(Reduce::Pca {
            variance: None,
            components: Some(1),
            scale: true
        }),
        "components replace the variance; the scale is kept"
    );
    update(&mut app, Action::Apply);
    drive(&mut app);
    let r = app.session.results.as_ref().unwrap();
    let pos = r.nodes.iter().find(|n| n.name == "pos").unwrap();
    assert_eq!(pos.dims, 1);
    assert_eq!(pos.states.len(), 2, "2 bins of the one component");
    let v = app.ws.view("pos").unwrap();
    assert!(v.y.is_none());
    // Scale needs a PCA.
    update(&mut app, Action::TogglePca);
    update(&mut app, Action::ToggleScale);
    assert!(message(&app).contains("no PCA on this node"));
}

#[test]
fn threshold_bursts_are_one_history_entry() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = learned(dir.path(), false);
    let before = app.session.history.len();
    for step in [1, 1, 5, -1] {
        update(&mut app, Action::Threshold(step));
    }
    assert_eq!(app.session.history.len(), before + 1);
    assert_eq!(
        last_command(&app),
        &Command::SetThreshold(Threshold::Value(0.56))
    );
    app.edges.col = 1;
    update(&mut app, Action::Force);
    update(&mut app, Action::AutoThreshold);
    assert_eq!(app.session.history.len(), before + 3);
}

#[test]
fn evaluation_settings_target_split_and_seed() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = learned(dir.path(), false);
    update(&mut app, Action::Goto(Pane::Confusion));
    // Target: cycles through the nodes; applied with the evaluation.
    assert_eq!(app.confusion.field, 0);
    update(&mut app, Action::More);
    let e = app.eval_settings();
    assert_eq!(e.target.as_deref(), Some("Gauge"), "after Starts");
    update(&mut app, Action::Less);
    update(&mut app, Action::Less);
    assert_eq!(app.eval_settings().target.as_deref(), Some("Spark"));
    update(&mut app, Action::Evaluate);
    assert!(app.confusion.draft.is_none());
    assert!(matches!(
        &app.session.history[app.session.history.len() - 2].command,
        Command::FitParameters(m) if m.target.as_deref() == Some("Spark")
    ));
    drive(&mut app);
    let c = app
        .session
        .results
        .as_ref()
        .unwrap()
        .confusion
        .clone()
        .unwrap();
    assert_eq!(c.target, "Spark");
    // Typed target: checked against the nodes.
    type_prompt(&mut app, PromptKind::Target, "Nope");
    assert!(message(&app).starts_with("no node 'Nope' (nodes: BatteryAge,"));
    update(&mut app, Action::Escape);
    // Split: test rows typed, then stepped; split by cycles discrete nodes and none.
    app.confusion.field = EvalField::ALL
        .iter()
        .position(|f| *f == EvalField::TestRows)
        .unwrap();
    update(&mut app, Action::TypeField);
    assert_eq!(app.prompt.as_ref().unwrap().kind, PromptKind::TestRows);
    assert_eq!(app.prompt.as_ref().unwrap().text, "40");
    type_prompt(&mut app, PromptKind::TestRows, "2x");
    assert!(message(&app).contains("test '2x': expected a test split"));
    type_prompt(&mut app, PromptKind::TestRows, "25");
    update(&mut app, Action::More);
    assert_eq!(
        app.eval_settings().split.unwrap().method,
        SplitMethod::PerState(30)
    );
    type_prompt(&mut app, PromptKind::SplitBy, "level");
    assert!(message(&app).contains("not a discrete node"));
    type_prompt(&mut app, PromptKind::Seed, "-1");
    let refused = app.prompt.as_ref().and_then(|p| p.refused.clone()).unwrap();
    assert_eq!(
        (refused.param.as_str(), refused.value.as_str()),
        ("seed", "'-1'")
    );
    type_prompt(&mut app, PromptKind::Seed, "9");
    // Applying the split and seed prepares again: learning is stale.
    update(&mut app, Action::Evaluate);
    assert_eq!(app.session.seed, 9);
    assert_eq!(app.session.split, Some(Split::per_state("Starts", 30)));
    let cmds: Vec<&Command> = app
        .session
        .history
        .iter()
        .rev()
        .take(2)
        .map(|h| &h.command)
        .collect();
    assert_eq!(
        cmds,
        [
            &Command::SetSeed(9),
            &Command::SetSplit(app.session.split.clone())
        ]
    );
    assert!(app.session.results.as_ref().unwrap().edge_matrix.is_none());
    drive(&mut app);
    assert_eq!(app.session.results.as_ref().unwrap().rows, (1200 - 60, 60));
    // No split: the pane says so; stepping test rows is refused.
    app.confusion.field = 1; // split by
    update(&mut app, Action::Less); // Starts -> ... -> none
    let mut guard = 0;
    while app.eval_settings().split.is_some() && guard < 20 {
        update(&mut app, Action::Less);
        guard += 1;
    }
    assert!(app.eval_settings().split.is_none());
    app.confusion.field = 2;
    update(&mut app, Action::More);
    assert!(message(&app).contains("choose a node to split by first"));
    update(&mut app, Action::Revert);
    assert!(app.confusion.draft.is_none());
}

#[test]
fn a_new_session_opens_its_data_file() {
    let dir = tempfile::tempdir().unwrap();
    fixture_2d(dir.path());
    let path = dir.path().join("sub/new.ron");
    std::fs::create_dir_all(dir.path().join("sub")).unwrap();
    let mut app = bnlab::tui::open_app(&path, None, false).unwrap();
    assert_eq!(app.pane, Pane::Nodes);
    assert!(message(&app).contains("press o"));
    // A bad path, a directory, a bad CSV: clear errors, nothing changes.
    type_prompt(&mut app, PromptKind::DataPath, "nope.csv");
    assert_eq!(message(&app), "no such file: nope.csv");
    let d = dir.path().display().to_string();
    type_prompt(&mut app, PromptKind::DataPath, &d);
    assert!(message(&app).ends_with("is a directory, not a CSV file"));
    update(&mut app, Action::Escape);
    let bad = dir.path().join("bad.csv");
    std::fs::write(&bad, "a,b\n1,2\n3\n").unwrap();
    update(&mut app, Action::OpenData(bad.clone()));
    drive(&mut app);
    assert!(message(&app).contains("bad.csv:3"), "{}", message(&app));
    assert!(app.session.nodes.is_empty() && app.session.history.is_empty());
    // The real file: default nodes from its columns, prepared.
    let csv = dir.path().join("car.csv");
    update(&mut app, Action::OpenData(csv));
    drive(&mut app);
    assert_eq!(
        app.session.data.path, "../car.csv",
        "relative to the session"
    );
    let names: Vec<&str> = app.session.nodes.iter().map(|n| n.name.as_str()).collect();
    assert_eq!(names.len(), 14, "{names:?}");
    assert_eq!(&names[..12], CAR);
    assert_eq!(&names[12..], ["level", "pos"]);
    assert_eq!(app.session.nodes[0], NodeSpec::discrete("BatteryAge"));
    assert!(matches!(
        &app.session.nodes[12].kind,
        NodeKind::Continuous { discretize: Some(Discretize::EqualFrequency { bins }), .. } if bins == &vec![3]
    ));
    assert!(matches!(last_command(&app), Command::SetData { nodes, .. } if nodes.len() == 14));
    assert!(app.ws.prepared.is_some(), "{}", message(&app));
    assert_eq!(app.session.results.as_ref().unwrap().rows, (1200, 0));
    assert!(app
        .session
        .data
        .sha256
        .as_ref()
        .is_some_and(|h| h.len() == 64));
    assert!(app.dirty);
    // Saved and loaded back, replay computes the same preparation.
    update(&mut app, Action::Save);
    let back = bnlab::session::load(&path).unwrap();
    let again = compute::compute_all(
        &back,
        path.parent().unwrap(),
        &RunOptions::default(),
        None,
        None,
    )
    .unwrap();
    assert_eq!(
        again.results.nodes,
        app.session.results.as_ref().unwrap().nodes
    );
    // The same file again: the nodes fit, so they are kept.
    update(&mut app, Action::OpenData(dir.path().join("car.csv")));
    drive(&mut app);
    assert!(matches!(last_command(&app), Command::SetData { nodes, .. } if nodes.is_empty()));
    assert_eq!(message(&app), "data ready: learn in pane 2 (Enter)");
}

#[test]
fn help_scrolls_to_every_line_at_80x24() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = opened(dir.path(), false);
    update(&mut app, Action::ToggleHelp);
    let all = bnlab::tui::keymap::help_lines(app.before_help.title());
    let mut seen = std::collections::HashSet::new();
    for _ in 0..all.len() {
        let (s, _) = render(&app, 80, 24);
        for (_, l) in &all {
            if s.contains(l.as_str()) {
                seen.insert(l.clone());
            }
        }
        update(&mut app, Action::Down);
    }
    let missing: Vec<&String> = all
        .iter()
        .map(|(_, l)| l)
        .filter(|l| !seen.contains(*l))
        .collect();
    assert!(missing.is_empty(), "never shown: {missing:?}");
    let (s, _) = render(&app, 80, 24);
    // Two fixed columns of rows (an entry never changes column while scrolling).
    let per = all.len().div_ceil(2);
    assert!(s.contains(&format!("of {per} (j/k")), "{s}");
    // PgDn moves a page (the 20 rows inside the frame at 80x24), not 10 rows.
    update(&mut app, Action::ToggleHelp);
    update(&mut app, Action::ToggleHelp);
    let (top, _) = render(&app, 80, 24);
    let second_col_top = &all[per].1;
    assert!(top.contains(second_col_top.as_str()), "{top}");
    update(&mut app, Action::PageDown);
    let page = 24 - 1 - 1 - 2; // tab bar, status bar, borders
    assert_eq!(app.help.scroll, page.min(per - page));
    let (s, _) = render(&app, 80, 24);
    // The first line of the second column stays in the second column or scrolls off; it
    // never flows into the first.
    for l in s.lines() {
        let left: String = l.chars().take(40).collect();
        assert!(!left.contains(second_col_top.as_str()), "{s}");
    }
    // Scrolled past the end, the first key back up moves the view at once.
    for _ in 0..20 {
        update(&mut app, Action::PageDown);
    }
    let (bottom, _) = render(&app, 80, 24);
    update(&mut app, Action::Up);
    let (up, _) = render(&app, 80, 24);
    assert_ne!(
        bottom, up,
        "one k after scrolling past the end moves the help"
    );
    update(&mut app, Action::PageUp);
    update(&mut app, Action::ToggleHelp);
    update(&mut app, Action::ToggleHelp);
    assert_eq!(app.help.scroll, 0, "opening the help starts at the top");
    // Every help text fits its column (no truncation).
    for (_, l) in &all {
        assert!(l.chars().count() < bnlab::tui::panes::help::COL_W, "{l}");
    }
}

#[test]
fn keys_while_typing_go_to_the_prompt() {
    use crossterm::event::{KeyCode, KeyEvent, KeyModifiers};
    let dir = tempfile::tempdir().unwrap();
    let mut app = opened_2d(dir.path());
    select(&mut app, "pos");
    let key = |c: KeyCode| KeyEvent::new(c, KeyModifiers::NONE);
    let map = |app: &App, c: KeyCode| bnlab::tui::keymap::map_key(app, key(c));
    assert!(matches!(
        map(&app, KeyCode::Char('b')),
        Some(Action::StartPrompt(PromptKind::Boundaries))
    ));
    assert!(matches!(
        map(&app, KeyCode::Char('v')),
        Some(Action::CyclePlot)
    ));
    update(&mut app, Action::StartPrompt(PromptKind::Boundaries));
    assert!(matches!(
        map(&app, KeyCode::Char('q')),
        Some(Action::PromptChar('q'))
    ));
    assert!(matches!(
        map(&app, KeyCode::Char('1')),
        Some(Action::PromptChar('1'))
    ));
    assert!(matches!(
        map(&app, KeyCode::Enter),
        Some(Action::PromptCommit)
    ));
    assert!(matches!(
        map(&app, KeyCode::Backspace),
        Some(Action::PromptBackspace)
    ));
    assert!(matches!(map(&app, KeyCode::Esc), Some(Action::Escape)));
    let ctrl_s = KeyEvent::new(KeyCode::Char('s'), KeyModifiers::CONTROL);
    assert!(matches!(
        bnlab::tui::keymap::map_key(&app, ctrl_s),
        Some(Action::Save)
    ));
}

fn plot_app(dir: &Path) -> App {
    let mut app = opened_2d(dir);
    app.message = None;
    app.nodes.plot = Plot::Histogram;
    app
}

#[test]
fn snapshots_of_the_plots() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = plot_app(dir.path());
    let mut settings = insta::Settings::clone_current();
    settings.set_snapshot_path("../snapshots");
    settings.set_prepend_module_to_snapshot(false);
    settings.bind(|| {
        for (node, plot, label) in [
            ("level", Plot::Histogram, "histogram"),
            ("pos", Plot::Scatter, "scatter"),
        ] {
            select(&mut app, node);
            app.nodes.plot = plot;
            for (w, h) in [(80, 24), (120, 40)] {
                let (s, _) = render(&app, w, h);
                insta::assert_snapshot!(format!("tui_Nodes_{label}_{w}x{h}"), s);
            }
        }
        select(&mut app, "pos");
        app.nodes.plot = Plot::Counts;
        update(&mut app, Action::StartPrompt(PromptKind::Boundaries));
        let (s, _) = render(&app, 80, 24);
        insta::assert_snapshot!("tui_Nodes_prompt_80x24", s);
    });
}

#[test]
fn plot_styles_with_and_without_colour() {
    use bnlab::tui::panes::nodes::{axis_cell, render_histogram};
    let dir = tempfile::tempdir().unwrap();
    let mut app = plot_app(dir.path());
    let v = app.ws.view("level").unwrap().clone();
    let area = Rect::new(0, 0, 40, 10);
    let th = |color| bnlab::tui::panes::Theme { color };
    // Bars take their bin's most frequent state's colour; boundaries are marked ^.
    let mut buf = Buffer::empty(area);
    render_histogram(th(true), &v, area, &mut buf);
    let hist =
        bnlab::prep::view::Histogram::new(&v.x, &v.states, v.state_names.len(), v.x_range, 40);
    let bottom = 7u16; // the lowest bar row (10 rows: 8 bars, marks, values)
    let mut checked = 0;
    for col in 0..40u16 {
        if let Some(s) = hist.dominant[col as usize] {
            let c = &buf[(col, bottom)];
            if c.symbol() != " " {
                assert_eq!(
                    c.fg,
                    Color::Indexed(bnlab::tui::panes::STATE_COLORS[s]),
                    "column {col}"
                );
                checked += 1;
            }
        }
    }
    assert!(checked > 5);
    let marks: String = (0..40u16)
        .map(|x| buf[(x, 8)].symbol().to_string())
        .collect();
    for &b in &v.boundaries_x {
        let c = hist.bin_of(b).unwrap();
        assert_eq!(marks.chars().nth(c), Some('^'), "{marks}");
    }
    assert!(marks.contains("b0") && marks.contains("b2"), "{marks}");
    // Without colour: no colours, the same glyphs.
    let mut plain = Buffer::empty(area);
    render_histogram(th(false), &v, area, &mut plain);
    for (a, b) in buf.content().iter().zip(plain.content()) {
        assert_eq!(a.symbol(), b.symbol());
        assert_eq!((b.fg, b.bg), (Color::Reset, Color::Reset));
    }
    // Scatter without colour: the boundaries as lines, the state names printed.
    app.color = false;
    select(&mut app, "pos");
    app.nodes.plot = Plot::Scatter;
    let (s, buf) = render(&app, 80, 24);
    for name in ["b0.0", "b0.1", "b1.0", "b1.1"] {
        assert!(s.contains(name), "{s}");
    }
    assert!(s.contains('┼'), "the two boundaries cross\n{s}");
    assert!(
        s.chars().any(|c| ('\u{2801}'..='\u{28ff}').contains(&c)),
        "braille points"
    );
    for c in buf.content() {
        assert_eq!((c.fg, c.bg), (Color::Reset, Color::Reset));
    }
    // With colour the points are in their state's colour.
    app.color = true;
    let (_, buf) = render(&app, 80, 24);
    let colours: std::collections::HashSet<Color> = buf
        .content()
        .iter()
        .filter(|c| {
            c.symbol()
                .chars()
                .all(|ch| ('\u{2801}'..='\u{28ff}').contains(&ch))
        })
        .map(|c| c.fg)
        .collect();
    for s in 0..4 {
        assert!(
            colours.contains(&Color::Indexed(bnlab::tui::panes::STATE_COLORS[s])),
            "{colours:?}"
        );
    }
    assert_eq!(axis_cell(4.5, (0.0, 9.0), 10), Some(5));
    assert_eq!(axis_cell(10.0, (0.0, 9.0), 10), None);
}

// ---------------------------------------------------------------------------------------
// Issue 14 §5: no session change lost.

/// Prepends header comments to the fixture session file.
fn with_comments(path: &Path) {
    let text = std::fs::read_to_string(path).unwrap();
    std::fs::write(path, format!("// car study\n// by hand\n{text}")).unwrap();
}

#[test]
fn autosave_keeps_the_header_comments_and_skips_a_clean_session() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = opened(dir.path(), false);
    with_comments(&app.path);
    let auto = dir.path().join("car.autosave.ron");
    update(&mut app, Action::Signal);
    assert!(
        app.quit && !auto.exists(),
        "nothing unsaved, nothing autosaved"
    );
    // (The fixture's save keeps the comments already there.)
    let mut app = opened(dir.path(), false);
    update(&mut app, Action::Threshold(10));
    update(&mut app, Action::Signal);
    let text = std::fs::read_to_string(&auto).unwrap();
    assert!(
        text.starts_with("// car study\n// by hand\nSession("),
        "{text}"
    );
    assert!(
        app.exit_notes[0].contains("car.autosave.ron"),
        "{:?}",
        app.exit_notes
    );
}

#[test]
fn a_newer_autosave_is_offered_and_restored() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = opened(dir.path(), false);
    let path = app.path.clone();
    update(&mut app, Action::Threshold(10));
    let changed = app.session.clone();
    std::thread::sleep(std::time::Duration::from_millis(20));
    update(&mut app, Action::Signal);
    let auto = dir.path().join("car.autosave.ron");
    assert!(auto.exists());

    // Offered; "n" keeps the session file.
    let mut app = bnlab::tui::open_app(&path, None, false).unwrap();
    assert_eq!(app.recover.as_deref(), Some(auto.as_path()));
    update(&mut app, Action::Recover(false));
    assert!(app.recover.is_none() && !app.dirty);
    assert_ne!(app.session.edges, changed.edges);

    // "y" restores it, unsaved, and prepares its data again.
    let mut app = bnlab::tui::open_app(&path, None, false).unwrap();
    update(&mut app, Action::Recover(true));
    assert_eq!(app.session.edges, changed.edges);
    assert!(app.dirty && !app.pending.is_empty());
    drive(&mut app);
    update(&mut app, Action::Save);
    // Saved: the autosave is older now, nothing is offered.
    let app = bnlab::tui::open_app(&path, None, false).unwrap();
    assert!(app.recover.is_none());
    assert!(
        bnlab::tui::open_app(&path, None, true).is_err(),
        "--recover without an autosave"
    );
}

#[test]
fn recover_flag_opens_the_autosave() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = opened(dir.path(), false);
    let path = app.path.clone();
    update(&mut app, Action::Threshold(-10));
    let changed = app.session.clone();
    std::thread::sleep(std::time::Duration::from_millis(20));
    update(&mut app, Action::Signal);
    let app = bnlab::tui::open_app(&path, None, true).unwrap();
    assert_eq!(app.session.edges, changed.edges);
    assert!(app.dirty && app.recover.is_none());
}

/// A private tmux server (`-L`), so the tests never touch the user's sessions.
struct Tmux {
    socket: String,
    session: String,
}

impl Tmux {
    fn start(tag: &str, cmd: &str) -> Option<Tmux> {
        if std::process::Command::new("tmux")
            .arg("-V")
            .output()
            .is_err()
        {
            eprintln!("tmux not found: skipped");
            return None;
        }
        let t = Tmux {
            socket: format!("bnlab-test-{}-{tag}", std::process::id()),
            session: "s".into(),
        };
        let out = t.run(&["new", "-d", "-s", "s", "-x", "100", "-y", "24", cmd]);
        assert!(out.status.success(), "{out:?}");
        Some(t)
    }

    fn run(&self, args: &[&str]) -> std::process::Output {
        std::process::Command::new("tmux")
            .arg("-L")
            .arg(&self.socket)
            .args(args)
            .output()
            .unwrap()
    }

    fn wait_for(&self, text: &str) -> String {
        let mut screen = String::new();
        for _ in 0..150 {
            let out = self.run(&["capture-pane", "-p", "-t", &self.session]);
            screen = String::from_utf8_lossy(&out.stdout).into_owned();
            if screen.contains(text) {
                return screen;
            }
            std::thread::sleep(std::time::Duration::from_millis(100));
        }
        panic!("'{text}' did not appear:\n{screen}");
    }

    fn pid(&self) -> String {
        let out = self.run(&["list-panes", "-t", &self.session, "-F", "#{pane_pid}"]);
        String::from_utf8_lossy(&out.stdout).trim().to_string()
    }
}

impl Drop for Tmux {
    fn drop(&mut self) {
        let _ = self.run(&["kill-server"]);
    }
}

fn wait_gone(pid: &str) -> bool {
    let alive = || Path::new(&format!("/proc/{pid}")).exists();
    for _ in 0..100 {
        if !alive() {
            return true;
        }
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
    false
}

#[test]
fn sigint_and_sigquit_autosave_like_sigterm() {
    for (k, sig) in ["INT", "QUIT"].iter().enumerate() {
        let dir = tempfile::tempdir().unwrap();
        let path = fixture(dir.path(), false);
        let cmd = format!(
            "exec {} tui {}",
            env!("CARGO_BIN_EXE_bnlab"),
            path.display()
        );
        let Some(t) = Tmux::start(&format!("sig{k}"), &cmd) else {
            return;
        };
        t.wait_for("data ready");
        t.run(&["send-keys", "-t", "s", "]"]);
        t.wait_for("threshold 0.55");
        let pid = t.pid();
        let st = std::process::Command::new("kill")
            .args([&format!("-{sig}"), &pid])
            .status()
            .unwrap();
        assert!(st.success());
        assert!(wait_gone(&pid), "SIG{sig}: the TUI exits");
        let auto = dir.path().join("car.autosave.ron");
        let saved = bnlab::session::load(&auto).unwrap();
        assert_eq!(saved.edges.threshold, Threshold::Value(0.55), "SIG{sig}");
    }
}

#[test]
fn read_only_folder_autosaves_to_the_state_dir_and_says_where() {
    let dir = tempfile::tempdir().unwrap();
    let path = fixture(dir.path(), false);
    let state = dir.path().join("state");
    // The folder cannot take the autosave: read-only, and (for root, who may write anyway)
    // the autosave's name is taken by a folder.
    std::fs::create_dir(dir.path().join("car.autosave.ron")).unwrap();
    let err = dir.path().join("stderr.txt");
    let cmd = format!(
        "XDG_STATE_HOME={} {} tui {} 2>{}",
        state.display(),
        env!("CARGO_BIN_EXE_bnlab"),
        path.display(),
        err.display()
    );
    let Some(t) = Tmux::start("ro", &cmd) else {
        return;
    };
    t.wait_for("data ready");
    let mut perms = std::fs::metadata(dir.path()).unwrap().permissions();
    std::os::unix::fs::PermissionsExt::set_mode(&mut perms, 0o555);
    std::fs::set_permissions(dir.path(), perms.clone()).unwrap();
    t.run(&["send-keys", "-t", "s", "]"]);
    t.wait_for("threshold 0.55");
    // The shell is the pane's process; the TUI is its child.
    let out = std::process::Command::new("pgrep")
        .args(["-P", &t.pid()])
        .output()
        .unwrap();
    let pid = String::from_utf8_lossy(&out.stdout).trim().to_string();
    assert!(!pid.is_empty());
    std::process::Command::new("kill")
        .args(["-HUP", &pid])
        .status()
        .unwrap();
    assert!(wait_gone(&pid));
    std::os::unix::fs::PermissionsExt::set_mode(&mut perms, 0o755);
    std::fs::set_permissions(dir.path(), perms).unwrap();
    let name = bnlab::session::autosave::fallback_name(&path);
    let auto = state.join("bnlab").join(&name);
    let saved = bnlab::session::load(&auto).unwrap();
    assert_eq!(saved.edges.threshold, Threshold::Value(0.55));
    let said = std::fs::read_to_string(&err).unwrap();
    assert!(said.contains(&auto.display().to_string()), "{said}");
}

#[test]
fn reopening_offers_a_newer_autosave_in_the_terminal() {
    let dir = tempfile::tempdir().unwrap();
    let path = fixture(dir.path(), false);
    let mut s = bnlab::session::load(&path).unwrap();
    std::thread::sleep(std::time::Duration::from_millis(20));
    s.edges.threshold = Threshold::Value(0.7);
    bnlab::session::save(&s, &dir.path().join("car.autosave.ron")).unwrap();
    let cmd = format!(
        "exec {} tui {}",
        env!("CARGO_BIN_EXE_bnlab"),
        path.display()
    );
    let Some(t) = Tmux::start("recover", &cmd) else {
        return;
    };
    t.wait_for("restore it? y/n");
    t.run(&["send-keys", "-t", "s", "y"]);
    // "restored ..." shows until the data is prepared again.
    t.wait_for("data ready");
    t.run(&["send-keys", "-t", "s", "C-s"]);
    t.wait_for("saved");
    let back = bnlab::session::load(&path).unwrap();
    assert_eq!(back.edges.threshold, Threshold::Value(0.7));
}

#[test]
fn a_deeply_nested_truth_is_an_error_not_a_crash() {
    // 10 000 nested blocks overflowed the worker's stack: the process aborted and left the
    // terminal raw on the alternate screen.
    let dir = tempfile::tempdir().unwrap();
    let path = fixture(dir.path(), false);
    let deep = dir.path().join("deep.dot");
    std::fs::write(
        &deep,
        format!("digraph {{ {} }}", "subgraph { ".repeat(10_000)),
    )
    .unwrap();
    let mut s = bnlab::session::load(&path).unwrap();
    s.truth = Some(deep.display().to_string());
    bnlab::session::save(&s, &path).unwrap();
    let cmd = format!(
        "exec {} tui {}",
        env!("CARGO_BIN_EXE_bnlab"),
        path.display()
    );
    let Some(t) = Tmux::start("deep", &cmd) else {
        return;
    };
    t.wait_for("nested more than");
    let pid = t.pid();
    t.run(&["send-keys", "-t", "s", "q"]);
    assert!(wait_gone(&pid), "q still quits");
}

/// The colours of the cells whose text is `needle` on the first row holding it.
fn colours_of(s: &str, buf: &Buffer, needle: &str) -> Vec<Color> {
    let (y, line) = s
        .lines()
        .enumerate()
        .find(|(_, l)| l.contains(needle))
        .unwrap_or_else(|| panic!("{needle} not on screen:\n{s}"));
    let x = line[..line.find(needle).unwrap()].chars().count();
    (x..x + needle.chars().count())
        .map(|x| buf[(x as u16, y as u16)].fg)
        .collect()
}

#[test]
fn dag_drawing_highlights_the_blanket_forced_arcs_and_truth() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = learned(dir.path(), false);
    // Force an arc the runs never made (share 0: below any threshold) that keeps the DAG
    // acyclic: Lights -> Gauge.
    let names = app.matrix_names().unwrap().to_vec();
    let (li, ga) = (
        names.iter().position(|n| n == "Lights").unwrap(),
        names.iter().position(|n| n == "Gauge").unwrap(),
    );
    let share = app
        .session
        .results
        .as_ref()
        .unwrap()
        .edge_matrix
        .as_ref()
        .unwrap()
        .share[li][ga];
    assert!(share < 0.5, "{share}");
    app.edges.row = li;
    app.edges.col = ga;
    update(&mut app, Action::Force);
    assert!(app.ws.dag.as_ref().unwrap().has_edge(li, ga));
    update(&mut app, Action::Goto(Pane::Dag));
    let (s, buf) = render(&app, 120, 40);
    // The target (the split's, Starts) in magenta, its blanket in cyan.
    assert!(
        colours_of(&s, &buf, "[Starts]")
            .iter()
            .all(|c| *c == Color::Magenta),
        "{s}"
    );
    let dag = app.ws.dag.clone().unwrap();
    let starts = names.iter().position(|n| n == "Starts").unwrap();
    for v in bnlab::experiment::grasp::markov_blanket(&dag, starts) {
        let label = format!("[{}]", names[v]);
        assert!(
            colours_of(&s, &buf, &label)
                .iter()
                .all(|c| *c == Color::Cyan),
            "{label}\n{s}"
        );
    }
    // The forced arc below the threshold is yellow and the legend counts it; the truth has
    // no Lights -> Gauge, so it is counted as extra too, but it shows as forced.
    let all = bnlab::tui::panes::dag::scene(&app, app.ws.dag.as_ref().unwrap(), &names).all;
    assert_eq!(all.arc(li, ga), bnlab::network::draw::ArcMark::ForcedBelow);
    assert!(all.extra.contains(&(li, ga)), "{:?}", all.extra);
    assert!(s.contains("forced<t 1 "), "{s}");
    assert!(s.contains(&format!("extra {} ", all.extra.len())), "{s}");
    let yellow = buf
        .content()
        .iter()
        .filter(|c| c.symbol() != " " && c.fg == Color::Yellow)
        .count();
    assert!(yellow > 0, "{s}");
    // Selecting steps through the drawing in reading order and scrolls it along.
    let lay = bnlab::network::draw::layout(&dag, &names);
    let order = bnlab::tui::panes::dag::reading_order(&lay);
    app.dag.selected = order[0];
    update(&mut app, Action::Down);
    assert_eq!(app.dag.selected, order[1]);
    update(&mut app, Action::Up);
    update(&mut app, Action::Up);
    assert_eq!(app.dag.selected, order[0], "stops at the first");
    app.message = None;
    let (s, _) = render(&app, 80, 24);
    let mut settings = insta::Settings::clone_current();
    settings.set_snapshot_path("../snapshots");
    settings.set_prepend_module_to_snapshot(false);
    settings.bind(|| insta::assert_snapshot!("tui_DAG_forced_80x24", s));
}

/// A job's error reaches the app typed (`JobMsg::Done` carries a `bnlab::Error`): a missing
/// data file is an I/O error, and a file with a header but no rows a parse error at its line.
#[test]
fn job_errors_keep_their_kind() {
    use bnlab::tui::jobs::JobRequest;
    let dir = tempfile::tempdir().unwrap();
    let req = |path: PathBuf| JobRequest::LoadData {
        id: 1,
        path,
        stored: "x.csv".into(),
        nodes: Vec::new(),
        missing: Default::default(),
    };
    let e = run_blocking(req(dir.path().join("absent.csv")), None).unwrap_err();
    assert_eq!(e.kind(), bnlab::ErrorKind::Io, "{e}");
    let empty = dir.path().join("empty.csv");
    std::fs::write(&empty, "a,b\n").unwrap();
    let e = run_blocking(req(empty), None).unwrap_err();
    assert!(matches!(&e, bnlab::Error::Csv { .. }), "{e:?}");
    assert!(e.to_string().contains("empty.csv:2"), "{e}");
}

mod cv_pane;
mod dag_pane;
mod em_session;
mod every_save;
mod large_dag;
mod monkey;
mod one_state;
mod predict_pane;
mod progress_events;
mod prompt_fields;
mod random_actions;
mod small_things;
mod undo;

/// `bnlab replay FILE --check --json`: (exit code, differences).
fn replay_check(path: &Path) -> (i32, Vec<String>) {
    let out = common::bnlab()
        .args(["replay", path.to_str().unwrap(), "--check", "--json"])
        .output()
        .unwrap();
    // One document: the result (a failed check carries its error in it).
    let stdout = String::from_utf8(out.stdout).unwrap();
    let v: serde_json::Value = serde_json::from_str(stdout.trim())
        .unwrap_or_else(|_| panic!("{stdout}{}", String::from_utf8_lossy(&out.stderr)));
    let diffs = v["differences"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| d.as_str().unwrap().to_string())
        .collect();
    (out.status.code().unwrap(), diffs)
}

/// Runs the queued learning job on a helper thread and presses `x` (cancel) after `after`
/// runs finished; other jobs run to the end.
fn drive_cancelling(app: &mut App, after: usize) {
    let req = app.pending.remove(0);
    let (id, kind) = (req.id(), req.kind());
    let (tx, rx) = channel();
    let job = std::thread::spawn(move || run_blocking(req, Some(tx)));
    let mut finished = 0;
    for e in rx {
        if matches!(e, bnlab::ensemble::Event::Finished { .. }) {
            finished += 1;
            if finished == after {
                update(app, Action::Cancel);
            }
        }
        update(app, Action::Job(JobMsg::Event(id, e)));
    }
    let out = job.join().unwrap();
    update(app, Action::Job(JobMsg::Done(id, kind, out)));
    drive(app);
}

#[test]
fn learn_again_then_save_replays_and_the_check_sees_stale_fits() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = learned(dir.path(), false);
    // Fit and evaluate, save: the check passes with the confusion matrix stored.
    update(&mut app, Action::Goto(Pane::Confusion));
    update(&mut app, Action::Evaluate);
    drive(&mut app);
    assert!(app.session.results.as_ref().unwrap().confusion.is_some());
    update(&mut app, Action::Save);
    assert_eq!(replay_check(&app.path), (0, vec![]));
    // Learn again with the same settings: the fit is stale on both sides.
    update(&mut app, Action::Goto(Pane::Learn));
    update(&mut app, Action::Apply);
    drive(&mut app);
    let r = app.session.results.as_ref().unwrap();
    assert!(r.parameters.is_none() && r.confusion.is_none());
    assert_eq!(r.stale, Some(Stage::Fit));
    update(&mut app, Action::Save);
    assert_eq!(replay_check(&app.path), (0, vec![]));
    // A threshold step makes it stale too; e fits again and clears it.
    update(&mut app, Action::Goto(Pane::Confusion));
    update(&mut app, Action::Evaluate);
    drive(&mut app);
    assert_eq!(app.session.results.as_ref().unwrap().stale, None);
    update(&mut app, Action::Goto(Pane::Edges));
    update(&mut app, Action::Threshold(5));
    assert_eq!(
        app.session.results.as_ref().unwrap().stale,
        Some(Stage::Fit)
    );
    update(&mut app, Action::Save);
    assert_eq!(replay_check(&app.path), (0, vec![]));
    // The message names the side that has the value.
    let mut s = bnlab::session::load(&app.path).unwrap();
    s.results.as_mut().unwrap().stale = None;
    bnlab::session::save(&s, &app.path).unwrap();
    let (rc, diffs) = replay_check(&app.path);
    assert_eq!(rc, 1);
    assert!(
        diffs.contains(&"fitted parameters: recomputed but not stored".to_string()),
        "{diffs:?}"
    );
    // A changed support count is a difference.
    let mut s = bnlab::session::load(&app.path).unwrap();
    s.results.as_mut().unwrap().stale = Some(Stage::Fit);
    let m = s.results.as_mut().unwrap().edge_matrix.as_mut().unwrap();
    m.support[0][1] += 1;
    bnlab::session::save(&s, &app.path).unwrap();
    let (rc, diffs) = replay_check(&app.path);
    assert_eq!(rc, 1);
    assert_eq!(diffs.len(), 1, "{diffs:?}");
    assert!(
        diffs[0].starts_with("edge matrix support: 1 cells differ, e.g. BatteryAge -> Battery"),
        "{diffs:?}"
    );
}

#[test]
fn cancel_then_save_replays_exactly_the_finished_runs() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = opened(dir.path(), false);
    let mut l = app.session.learning.clone().unwrap();
    l.runs.restarts = 10;
    l.runs.bootstrap = Some(100);
    app.learn.draft = Some(l);
    update(&mut app, Action::Goto(Pane::Learn));
    update(&mut app, Action::Apply);
    drive_cancelling(&mut app, 20);
    let r = app.session.results.clone().unwrap();
    let (planned, finished) = r.runs;
    assert_eq!(planned, 1000);
    assert!(finished >= 20 && finished < planned, "{finished}");
    let sel = r.finished_runs.clone().unwrap();
    assert_eq!(sel.len(), finished);
    assert_eq!(r.edge_matrix.as_ref().unwrap().runs, finished);
    // The Runs panel: the bar is not full, and it says how many runs never started.
    let p = app.learn.progress.clone().unwrap();
    assert_eq!(p.done + p.stopped + p.never_started, planned);
    assert!(p.never_started > 0);
    let (screen, _) = render(&app, 120, 40);
    assert!(
        screen.contains(&format!("{} never started", p.never_started)),
        "{screen}"
    );
    // The bar counts the finished runs only, and the state line does not say "finished".
    assert!(
        screen.contains(&format!("{finished} / {planned} runs finished")),
        "{screen}"
    );
    assert!(!screen.contains("│finished "), "{screen}");
    update(&mut app, Action::Save);
    assert_eq!(replay_check(&app.path), (0, vec![]));
    // Learning to the end clears the record of a cancel.
    update(&mut app, Action::Apply);
    drive(&mut app);
    let r = app.session.results.as_ref().unwrap();
    assert_eq!(r.runs, (1000, 1000));
    assert!(r.finished_runs.is_none());
}

/// Runs `durations` on `workers` workers, each taking the next run when it is free (as the
/// runner does), and returns each run's (start, end) in seconds.
fn schedule(durations: &[f64], workers: usize) -> Vec<(f64, f64)> {
    let mut free = vec![0.0f64; workers];
    durations
        .iter()
        .map(|&d| {
            let w = (0..workers)
                .min_by(|&a, &b| free[a].total_cmp(&free[b]))
                .unwrap();
            let start = free[w];
            free[w] = start + d;
            (start, start + d)
        })
        .collect()
}

/// The progress record of the simulated `runs` at `s` seconds (a synthetic clock: no real
/// timing).
fn progress_at(
    runs: &[(f64, f64)],
    workers: usize,
    s: f64,
    base: std::time::Instant,
) -> bnlab::tui::app::LearnProgress {
    use bnlab::tui::app::{LearnProgress, WorkerState};
    let mut p = LearnProgress::new(base);
    p.total = runs.len();
    let mut finished: Vec<(f64, f64)> = runs.iter().copied().filter(|r| r.1 <= s).collect();
    finished.sort_by(|a, b| a.1.total_cmp(&b.1));
    p.done = finished.len();
    p.durations = finished.iter().map(|r| r.1 - r.0).collect();
    p.workers = vec![None; workers];
    let running = runs.iter().enumerate().filter(|(_, r)| r.0 <= s && r.1 > s);
    for (slot, (run, r)) in running.enumerate() {
        p.workers[slot] = Some(WorkerState {
            run,
            iteration: 0,
            score: None,
            started: base + std::time::Duration::from_secs_f64(r.0),
        });
    }
    p
}

#[test]
fn eta_comes_from_the_runs_own_durations() {
    let now = std::time::Instant::now();
    // Hand-computed case: 10 runs, 6 finished, two workers 3 s and 1.5 s into their runs.
    let mut p = bnlab::tui::app::LearnProgress::new(now);
    p.total = 10;
    assert_eq!(p.eta(now), None, "no finished run yet");
    p.done = 6;
    p.durations = vec![1.0, 1.0, 1.0, 1.0, 2.0, 6.0];
    let worker = |ms: u64| {
        Some(bnlab::tui::app::WorkerState {
            run: 0,
            iteration: 0,
            score: None,
            started: now - std::time::Duration::from_millis(ms),
        })
    };
    p.workers = vec![worker(3000), worker(1500)];
    // Worker 0: the finished runs longer than 3 s average 6 s (3 s left); worker 1: those
    // longer than 1.5 s average 4 s (2.5 s left). A queued run: (12 + 6 + 4) / 8 = 2.75 s.
    // The two queued runs go to worker 1 at 2.5 s and worker 0 at 3 s: the last ends at
    // 3 + 2.75 = 5.75 s.
    assert!(
        (p.eta(now).unwrap() - 5.75).abs() < 1e-9,
        "{:?}",
        p.eta(now)
    );
    // The last run, slower than all finished ones (10 s in): a mean duration (2 s) more.
    p.done = 9;
    p.workers = vec![worker(10_000), None];
    assert!((p.eta(now).unwrap() - 2.0).abs() < 1e-9);

    // Simulated ensembles: seeded durations of several shapes, 1000 runs scheduled on 1-8
    // workers, the ETA taken at run ends and halfway between them, from the moment a tenth
    // of the runs are done until nine tenths are: within 30 % of the time really left.
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(27);
    let mut uniform = move || rng.random::<f64>();
    type Shape = fn(f64, f64) -> f64;
    let shapes: [(&str, Shape); 5] = [
        ("even", |u, _| 0.9 + 0.2 * u),
        ("uniform 1-3 s", |u, _| 1.0 + 2.0 * u),
        (
            "bimodal",
            |u, v| if u < 0.8 { 1.0 + 0.1 * v } else { 6.0 + v },
        ),
        ("log-normal", |u, v| {
            let z = (-2.0 * (u.max(1e-12)).ln()).sqrt() * (std::f64::consts::TAU * v).cos();
            (0.75 * z).exp()
        }),
        ("exponential", |u, _| -(1.0 - u).ln() + 0.05),
    ];
    for (name, shape) in shapes {
        for (n, workers) in [(1000, 1), (1000, 2), (1000, 4), (1000, 8)] {
            let durations: Vec<f64> = (0..n).map(|_| shape(uniform(), uniform())).collect();
            let runs = schedule(&durations, workers);
            let end = runs.iter().map(|r| r.1).fold(0.0, f64::max);
            let mut times: Vec<f64> = runs.iter().map(|r| r.1).collect();
            times.sort_by(f64::total_cmp);
            let mids: Vec<f64> = times.windows(2).map(|w| (w[0] + w[1]) / 2.0).collect();
            times.extend(mids);
            times = times.into_iter().step_by(4).collect();
            let (mut ok, mut worst, mut total) = (0usize, 0.0f64, 0usize);
            for s in times {
                let p = progress_at(&runs, workers, s, now);
                if p.done * 10 < n || p.done * 10 > 9 * n {
                    continue;
                }
                let eta = p.eta(now + std::time::Duration::from_secs_f64(s)).unwrap();
                let left = end - s;
                let err = (eta - left).abs() / left;
                ok += usize::from(err <= 0.3);
                worst = worst.max(err);
                total += 1;
            }
            // Sampling noise (the runs left are not the runs done) allows a few misses.
            assert!(
                ok * 100 >= total * 99 && worst <= 0.5 && total > 300,
                "{name}, {n} runs on {workers} workers: {ok} of {total} ETAs within 30 %, \
                 the worst {:.0} % off",
                worst * 100.0
            );
        }
    }
}

#[test]
fn wide_edges_grid_numbers_rows_names_them_below_and_marks_both_ways_pairs() {
    // 20 nodes with long, similar names (cut, they would not be unique).
    let n = 20;
    let names: Vec<String> = (0..n).map(|i| format!("material_{i:02}")).collect();
    let mut share = vec![vec![0.0; n]; n];
    share[0][1] = 0.7;
    share[1][0] = 0.3; // both ways: 70 % / 30 %
    share[2][3] = 0.9;
    share[3][2] = 0.1; // one way: 10 % < 20 %
    let dir = tempfile::tempdir().unwrap();
    let path = fixture(dir.path(), false);
    let mut s = bnlab::session::load(&path).unwrap();
    s.nodes = names.iter().map(NodeSpec::discrete).collect();
    s.results = Some(bnlab::session::model::Results {
        edge_matrix: Some(EdgeMatrix {
            names: names.clone(),
            share,
            support: vec![vec![10; n]; n],
            runs: 10,
        }),
        ..Default::default()
    });
    let mut app = App::new(s, path);
    update(&mut app, Action::Goto(Pane::Edges));
    update(&mut app, Action::Threshold(0)); // the DAG at 0.50
    let (screen, _) = render(&app, 120, 40);
    // Not every column fits beside the side panel (17 would), so the grid takes the full
    // width, every column shows, and the side panel is a strip under it.
    let strip = screen
        .lines()
        .position(|l| l.starts_with("┌ Threshold and DAG"))
        .unwrap_or_else(|| panic!("no strip under the grid:\n{screen}"));
    let grid: String = screen
        .lines()
        .take(strip)
        .map(|l| l.to_string() + "\n")
        .collect();
    let header = grid.lines().nth(2).unwrap();
    let numbers: Vec<&str> = header.split_whitespace().collect();
    assert_eq!(
        numbers[1..],
        [
            "1", "2", "3", "4", "5", "6", "7", "8", "9", "10", "11", "12", "13", "14", "15", "16",
            "17", "18", "19", "20", "│"
        ],
        "{screen}"
    );
    assert!(screen.contains("threshold 0.50"), "{screen}");
    // Rows are numbers; the names are in the legend under the grid, each once and whole.
    for (i, name) in names.iter().enumerate() {
        assert_eq!(grid.matches(name.as_str()).count(), 1, "{name}\n{screen}");
        assert!(grid.contains(&format!("{} {name}", i + 1)), "{screen}");
    }
    // Cells are separated by a blank, whatever they hold: the arc in the DAG keeps its `*`,
    // the other direction of the both-ways pair shows `~`.
    assert!(grid.contains("   ·   70*"), "{screen}");
    assert!(grid.contains("  30~   ·"), "{screen}");
    assert!(grid.contains("  90*") && !grid.contains("90~"), "{screen}");
    // Cells start where row 1's diagonal cell `   · ` does.
    let row1: Vec<char> = grid.lines().nth(3).unwrap().chars().collect();
    let start = row1.iter().position(|&c| c == '·').unwrap() - 3;
    for line in grid.lines().skip(3).take(n) {
        let cells: String = line.chars().skip(start).take(n * 5).collect();
        for (k, c) in cells.chars().enumerate() {
            if k % 5 == 0 {
                assert_eq!(c, ' ', "cells touch: {line}");
            }
        }
    }
    // The side panel, at the cursor on 1 -> 2, says what to do about it.
    app.edges.col = 1;
    let (screen, _) = render(&app, 120, 40);
    assert!(screen.contains("~ both ways: f orients"), "{screen}");
    let mut settings = insta::Settings::clone_current();
    settings.set_snapshot_path("../snapshots");
    settings.set_prepend_module_to_snapshot(false);
    settings.bind(|| insta::assert_snapshot!("tui_Edges_wide_120x40", screen));
}

#[test]
fn a_new_session_with_data_defaults_to_an_ensemble() {
    let dir = tempfile::tempdir().unwrap();
    fixture(dir.path(), false); // writes car.csv
    let path = dir.path().join("new.ron");
    let mut app = App::new(App::empty_session(&path), path.clone());
    update(&mut app, Action::OpenData(dir.path().join("car.csv")));
    drive(&mut app);
    // The default ensemble: BOSS from ten seeded start orders.
    let l = app.learning_draft();
    assert_eq!(l, bnlab::session::model::Learning::default_ensemble());
    assert_eq!(
        (l.runs.algo.name(), &l.runs.roots, l.runs.restarts),
        ("boss", &Roots::Default, 10)
    );
    update(&mut app, Action::Goto(Pane::Learn));
    update(&mut app, Action::Apply);
    drive(&mut app);
    let n = app.session.nodes.len();
    assert_eq!(n, 12);
    let r = app.session.results.as_ref().unwrap();
    assert_eq!(r.runs, (10, 10));
    let m = r.edge_matrix.as_ref().unwrap();
    let shares: Vec<f64> = m.share.iter().flatten().copied().collect();
    assert!(
        shares.iter().any(|&s| s > 0.0 && s < 1.0),
        "an ensemble gives shares between 0 and 100 %"
    );
    // A learner without roots gets bootstrap resamples instead of a single run.
    app.learn.field = 0; // the algorithm
    while app.learning_draft().runs.algo.name() != "hc" {
        update(&mut app, Action::More);
    }
    let l = app.learning_draft();
    assert_eq!(
        l.runs.bootstrap,
        Some(bnlab::tui::update::DEFAULT_BOOTSTRAP),
        "{l:?}"
    );
    // GS+MWST takes a root: from a single-run plan, every root, one run each.
    let mut single = app.learning_draft();
    single.runs.algo = Algo::from_name("tabu").unwrap(); // the learner before gs-mwst
    (single.runs.restarts, single.runs.bootstrap) = (1, None);
    app.learn.draft = Some(single);
    update(&mut app, Action::More);
    let l = app.learning_draft();
    assert_eq!(
        (&l.runs.roots, l.runs.restarts, l.runs.bootstrap),
        (&Roots::All, 1, None)
    );
    // Back at BOSS from a single-run plan: the default ensemble's ten runs again.
    let mut single = l.clone();
    single.runs.algo = Algo::from_name("ges").unwrap(); // the learner before boss
    single.runs.roots = Roots::Default;
    single.runs.bootstrap = None;
    app.learn.draft = Some(single);
    while app.learning_draft().runs.algo.name() != "boss" {
        update(&mut app, Action::More);
    }
    let l = app.learning_draft();
    assert_eq!((l.runs.restarts, l.runs.bootstrap), (10, None), "{l:?}");
    // Settings the user chose are kept: with restarts, no resamples are added.
    let mut chosen = l.clone();
    chosen.runs.bootstrap = None;
    chosen.runs.restarts = 4;
    chosen.runs.algo = Algo::from_name("tabu").unwrap();
    app.learn.draft = Some(chosen);
    update(&mut app, Action::More); // the next algorithm after tabu
    assert_eq!(app.learning_draft().runs.bootstrap, None);
}

/// The modules of `src/tui` that one file imports: `use`d or named in a path
/// (`crate::tui::m`, `super::m`, `self::m`), resolved to the sibling module of the file's
/// own module that they lie in.
mod imports {
    use std::collections::{BTreeMap, BTreeSet};
    use std::path::Path;

    /// Module path of a file under `src/tui` (`["update", "nodes"]` for
    /// `update/nodes.rs`, `["panes"]` for `panes/mod.rs`).
    fn module_of(rel: &Path) -> Vec<String> {
        let mut parts: Vec<String> = rel
            .iter()
            .map(|c| c.to_string_lossy().trim_end_matches(".rs").to_string())
            .collect();
        if parts.last().is_some_and(|p| p == "mod") {
            parts.pop();
        }
        parts
    }

    fn files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                files(&p, out);
            } else if p.extension().is_some_and(|x| x == "rs") {
                out.push(p);
            }
        }
    }

    /// The node a module counts as: a pane's view state (`panes/<pane>/view.rs`, issue 31
    /// §4) is its own top-level node, `panes::<pane>::view`, a leaf below `app` beside the
    /// panes (so that `app` holds the views without a cycle); every other module is itself.
    fn node(m: Vec<String>) -> Vec<String> {
        if m.len() == 3 && m[0] == "panes" && m[2] == "view" {
            vec![m.join("::")]
        } else {
            m
        }
    }

    /// Every module path of `src/tui` and the module paths each one references.
    pub fn graph(root: &Path) -> BTreeMap<Vec<String>, BTreeSet<Vec<String>>> {
        let mut paths = Vec::new();
        files(root, &mut paths);
        let modules: BTreeSet<Vec<String>> = paths
            .iter()
            .map(|p| module_of(p.strip_prefix(root).unwrap()))
            .collect();
        // The longest module prefix of a referenced path.
        let resolve = |mut path: Vec<String>| -> Option<Vec<String>> {
            while !path.is_empty() {
                if modules.contains(&path) {
                    return Some(path);
                }
                path.pop();
            }
            None
        };
        let ident = |s: &str| -> Vec<String> {
            s.split("::")
                .map(|w| {
                    w.chars()
                        .take_while(|c| c.is_alphanumeric() || *c == '_')
                        .collect::<String>()
                })
                .take_while(|w| !w.is_empty())
                .collect()
        };
        let mut g = BTreeMap::new();
        for p in &paths {
            let me = module_of(p.strip_prefix(root).unwrap());
            // `super` of a module file is its parent; of a `mod.rs`, its parent too.
            let parent: Vec<String> = me[..me.len().saturating_sub(1)].to_vec();
            let text = std::fs::read_to_string(p).unwrap();
            let mut deps = BTreeSet::new();
            for line in text.lines().filter(|l| !l.trim_start().starts_with("//")) {
                for (pat, base) in [
                    ("crate::tui::", Vec::new()),
                    ("super::", parent.clone()),
                    ("self::", me.clone()),
                ] {
                    let mut rest = line;
                    while let Some(i) = rest.find(pat) {
                        let after = &rest[i + pat.len()..];
                        let before_ok = i == 0
                            || !rest[..i]
                                .ends_with(|c: char| c.is_alphanumeric() || c == '_' || c == ':');
                        // A path through a macro's metavariable (the app's expansion of
                        // the pane registry, `super::panes::$folder::view::$view`) names no
                        // module the text can resolve: it is left out.
                        let segs = ident(after);
                        let metavariable = after
                            .split("::")
                            .nth(segs.len())
                            .is_some_and(|w| w.starts_with('$'));
                        if before_ok && !metavariable {
                            let mut target = base.clone();
                            target.extend(segs);
                            if let Some(t) = resolve(target).map(node) {
                                if t != node(me.clone()) {
                                    deps.insert(t);
                                }
                            }
                        }
                        rest = after;
                    }
                }
            }
            g.entry(node(me)).or_insert_with(BTreeSet::new).extend(deps);
        }
        g
    }
}

/// The TUI's modules import each other without a cycle: between the modules of `src/tui`
/// (a module's references to its own submodules, and theirs to it, aside), between the
/// panes' folders, none of which imports another, and between the handlers' shared modules
/// (`ops`), which import no pane; `action` imports no TUI module.
#[test]
fn tui_modules_import_without_cycles() {
    use std::collections::{BTreeMap, BTreeSet};
    let g = imports::graph(&common::root().join("src/tui"));
    // Collapse to the children of one parent: edges between siblings only.
    let siblings = |parent: &[&str]| -> BTreeMap<String, BTreeSet<String>> {
        let depth = parent.len() + 1;
        let mut out: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
        for (m, deps) in &g {
            if m.len() < depth || m[..parent.len()] != *parent {
                continue;
            }
            let from = m[parent.len()].clone();
            let entry = out.entry(from.clone()).or_default();
            for d in deps {
                if d.len() >= depth && d[..parent.len()] == *parent && d[parent.len()] != from {
                    entry.insert(d[parent.len()].clone());
                }
            }
        }
        out
    };
    let acyclic = |edges: &BTreeMap<String, BTreeSet<String>>| -> Result<(), String> {
        // Depth-first search for a back edge; the error names the cycle.
        fn visit(
            n: &str,
            edges: &BTreeMap<String, BTreeSet<String>>,
            stack: &mut Vec<String>,
            done: &mut BTreeSet<String>,
        ) -> Result<(), String> {
            if let Some(i) = stack.iter().position(|s| s == n) {
                let mut cycle = stack[i..].to_vec();
                cycle.push(n.to_string());
                return Err(cycle.join(" -> "));
            }
            if done.contains(n) {
                return Ok(());
            }
            stack.push(n.to_string());
            for d in edges.get(n).into_iter().flatten() {
                visit(d, edges, stack, done)?;
            }
            stack.pop();
            done.insert(n.to_string());
            Ok(())
        }
        let mut done = BTreeSet::new();
        for n in edges.keys() {
            visit(n, edges, &mut Vec::new(), &mut done)?;
        }
        Ok(())
    };
    let top = siblings(&[]);
    assert!(
        top.contains_key("action") && top.contains_key("update"),
        "{top:?}"
    );
    acyclic(&top).unwrap_or_else(|c| panic!("import cycle in src/tui: {c}"));
    // `action` is a leaf: no other TUI module; the app state and the jobs use only it and
    // each other in one direction (app -> jobs).
    assert!(
        top["action"].is_empty(),
        "action imports {:?}",
        top["action"]
    );
    assert!(
        top["jobs"].iter().all(|m| m == "action"),
        "jobs imports {:?}",
        top["jobs"]
    );
    // A pane's view state (`panes/<pane>/view.rs`) is a leaf the app holds: it imports
    // `action` at most.
    let is_view = |m: &str| m.starts_with("panes::") && m.ends_with("::view");
    assert!(
        top["app"]
            .iter()
            .all(|m| m == "action" || m == "jobs" || is_view(m)),
        "app imports {:?}",
        top["app"]
    );
    // The pane folders, from the registry (`tui_panes!` in `panes/mod.rs`).
    let registry = std::fs::read_to_string(common::root().join("src/tui/panes/mod.rs")).unwrap();
    let folders: Vec<String> = crate::modules::pane_registry(&registry)
        .into_iter()
        .map(|[_, folder, _, _]| folder)
        .collect();
    let views: Vec<&String> = top.keys().filter(|m| is_view(m)).collect();
    assert_eq!(views.len(), folders.len(), "pane views {views:?}");
    for v in views {
        assert!(
            top[v].iter().all(|m| m == "action"),
            "{v} imports {:?}",
            top[v]
        );
    }
    // What the pane handlers share (`ops`) is below the panes: it imports no pane, nor the
    // keymap or the update loop above them; the panes import nothing above them either.
    assert!(
        top["ops"]
            .iter()
            .all(|m| ["action", "app", "jobs"].contains(&m.as_str()) || is_view(m)),
        "ops imports {:?}",
        top["ops"]
    );
    assert!(
        top["panes"]
            .iter()
            .all(|m| ["action", "app", "jobs", "ops"].contains(&m.as_str()) || is_view(m)),
        "panes imports {:?}",
        top["panes"]
    );
    let ops = siblings(&["ops"]);
    acyclic(&ops).unwrap_or_else(|c| panic!("import cycle in src/tui/ops: {c}"));
    // Each pane is one folder (issue 31 §4), and no pane's folder imports another's.
    let panes = siblings(&["panes"]);
    acyclic(&panes).unwrap_or_else(|c| panic!("import cycle in src/tui/panes: {c}"));
    for p in folders.iter().map(String::as_str) {
        let deps = panes
            .get(p)
            .unwrap_or_else(|| panic!("no panes/{p}/: {panes:?}"));
        let others: Vec<&String> = deps.iter().filter(|d| folders.contains(d)).collect();
        assert!(
            others.is_empty(),
            "panes/{p}/ imports the pane folders {others:?}"
        );
        for part in ["mod.rs", "keys.rs", "handle.rs", "draw.rs", "view.rs"] {
            let f = common::root().join(format!("src/tui/panes/{p}/{part}"));
            assert!(f.is_file(), "no {}", f.display());
        }
    }
}

#[test]
fn grasp_edges_at_120x40_use_the_full_width() {
    // The bundled grasp session: 24 nodes, its stored edge matrix.
    let path = crate::common::root().join("sessions/grasp.ron");
    let s = bnlab::session::load(&path).unwrap();
    let n = s.nodes.len();
    let mut app = App::new(s, path);
    update(&mut app, Action::Goto(Pane::Edges));
    app.message = None;
    let (screen, _) = render(&app, 120, 40);
    let lines: Vec<&str> = screen.lines().collect();
    let strip = lines
        .iter()
        .position(|l| l.starts_with("┌ Threshold and DAG"))
        .unwrap_or_else(|| panic!("no strip:\n{screen}"));
    // More columns than the 17 beside the side panel, and every row.
    let header: Vec<&str> = lines[2].split_whitespace().collect();
    let cols = header.iter().filter(|w| w.parse::<usize>().is_ok()).count();
    assert!(cols >= 22, "{cols} columns:\n{screen}");
    for i in 1..=n {
        assert!(
            lines[3..strip]
                .iter()
                .any(|l| l.starts_with(&format!("│{i:>3} "))),
            "row {i}:\n{screen}"
        );
    }
    // The strip holds the threshold and the DAG's figures.
    let below = lines[strip..].join("\n");
    assert!(
        below.contains("threshold 0.60") && below.contains("SHD vs truth"),
        "{below}"
    );
    let mut settings = insta::Settings::clone_current();
    settings.set_snapshot_path("../snapshots");
    settings.set_prepend_module_to_snapshot(false);
    settings.bind(|| insta::assert_snapshot!("tui_Edges_grasp_120x40", screen));
}

#[test]
fn messages_name_the_next_step() {
    let dir = tempfile::tempdir().unwrap();
    let path = fixture(dir.path(), false);
    let mut app = App::new(bnlab::session::load(&path).unwrap(), path);
    let msg = |app: &App| {
        app.message
            .as_ref()
            .map(|m| m.1.clone())
            .unwrap_or_default()
    };
    // Learning before the data are prepared says what to do.
    update(&mut app, Action::Goto(Pane::Learn));
    update(&mut app, Action::Apply);
    assert!(app.pending.is_empty());
    assert!(msg(&app).contains("Enter in pane 1"), "{}", msg(&app));
    // Data ready on a session without results: learn next.
    update(&mut app, Action::Open);
    drive(&mut app);
    assert_eq!(msg(&app), "data ready: learn in pane 2 (Enter)");
    // Learned: where to look.
    update(&mut app, Action::Apply);
    drive(&mut app);
    assert!(
        msg(&app).ends_with("the edge matrix is in pane 3"),
        "{}",
        msg(&app)
    );
    // A typed threshold that is not a number shows what to type.
    update(&mut app, Action::Goto(Pane::Edges));
    update(&mut app, Action::StartEntry);
    for c in "abc".chars() {
        update(&mut app, Action::EntryChar(c));
    }
    update(&mut app, Action::EntryCommit);
    assert!(msg(&app).contains("(type 75 or 0.75)"), "{}", msg(&app));
}

/// Apply pressed three times in the Nodes pane while the first preparation runs: the
/// requests share one slot (`SingleJob`), so at most one preparation runs at a time, the
/// second request never runs (the third replaced it while it waited), the first one's result
/// is dropped as stale, and only the last request's result lands.
#[test]
fn repeated_apply_runs_one_preparation_at_a_time_and_keeps_the_last() {
    use bnlab::tui::jobs::JobRequest;
    let dir = tempfile::tempdir().unwrap();
    let mut app = opened(dir.path(), true);
    update(&mut app, Action::Goto(Pane::Nodes));
    app.nodes.selected = app
        .session
        .nodes
        .iter()
        .position(|n| n.name == "level")
        .unwrap();
    let sel = app.nodes.selected;
    let bins = |s: &Session| match &s.nodes[sel].kind {
        NodeKind::Continuous {
            discretize: Some(Discretize::EqualWidth { bins }),
            ..
        } => bins[0],
        k => panic!("{k:?}"),
    };
    // What the event loop does each frame: start every pending request. `running` holds the
    // started jobs not yet ended, in start order; `started` the bins each preparation saw.
    let mut running: Vec<JobRequest> = Vec::new();
    let mut started: Vec<usize> = Vec::new();
    let mut most = 0;
    let mut frame = |app: &mut App, running: &mut Vec<JobRequest>| {
        for req in app.pending.drain(..) {
            if let JobRequest::Prepare { session, .. } = &req {
                started.push(bins(session));
            }
            running.push(req);
        }
        let preparing = running
            .iter()
            .filter(|r| matches!(r, JobRequest::Prepare { .. }))
            .count();
        most = most.max(preparing);
    };
    for _ in 0..3 {
        update(&mut app, Action::More);
        update(&mut app, Action::Apply);
        frame(&mut app, &mut running);
    }
    assert_eq!(bins(&app.session), 6, "three applied steps from 3 bins");
    while !running.is_empty() {
        let req = running.remove(0);
        let (id, kind) = (req.id(), req.kind());
        let out = run_blocking(req, None);
        update(&mut app, Action::Job(JobMsg::Done(id, kind, out)));
        frame(&mut app, &mut running);
    }
    assert_eq!(most, 1, "preparations at once");
    assert_eq!(
        started,
        [4, 6],
        "the first request ran, then only the newest"
    );
    assert!(app.running.is_empty() && app.pending.is_empty());
    let r = app.session.results.as_ref().unwrap();
    let level = r.nodes.iter().find(|n| n.name == "level").unwrap();
    assert_eq!(
        level.states.len(),
        6,
        "the last request's preparation landed"
    );
    assert!(message(&app).starts_with("data ready"), "{}", message(&app));
}

/// Gaussian nodes in the TUI (issue 26): on `sessions/clg_tiny.ron`, `m` takes a Gaussian
/// node to a discretizer and, three presses later, back to Gaussian; after each change the
/// session prepares, learns, fits and evaluates, and every save replays with `--check`.
#[test]
fn a_node_switched_between_gaussian_and_discretized_saves_sessions_that_replay() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(common::root().join("sessions/clg_tiny.ron")).unwrap();
    let data = common::root().join("data");
    let path = dir.path().join("clg_tiny.ron");
    std::fs::write(
        &path,
        text.replace("\"../data/", &format!("\"{}/", data.display())),
    )
    .unwrap();
    let mut app = App::new(bnlab::session::load(&path).unwrap(), path);
    update(&mut app, Action::Open);
    drive(&mut app);
    let y = app
        .session
        .nodes
        .iter()
        .position(|n| n.name == "Y")
        .unwrap();
    update(&mut app, Action::Goto(Pane::Nodes));
    for _ in 0..y {
        update(&mut app, Action::Down);
    }
    let mut accuracies = Vec::new();
    // Y: Gaussian → equal width 3 (1 press) → … → Gaussian again (4 more: equal frequency,
    // mixture, mixture k = 3, Gaussian).
    for presses in [1, 4] {
        update(&mut app, Action::Goto(Pane::Nodes));
        for _ in 0..presses {
            update(&mut app, Action::CycleMethod);
        }
        update(&mut app, Action::Apply);
        drive(&mut app);
        assert_eq!(
            app.session.nodes[y].is_gaussian(),
            presses == 4,
            "{:?}",
            app.session.nodes[y]
        );
        update(&mut app, Action::Goto(Pane::Learn));
        update(&mut app, Action::Apply);
        drive(&mut app);
        update(&mut app, Action::Goto(Pane::Confusion));
        update(&mut app, Action::Evaluate);
        drive(&mut app);
        let c = app.session.results.as_ref().unwrap().confusion.clone();
        let c = c.unwrap_or_else(|| panic!("no confusion matrix: {:?}", app.message));
        let n: u64 = c.counts.iter().flatten().sum();
        accuracies.push((c.counts[0][0] + c.counts[1][1]) as f64 / n as f64);
        update(&mut app, Action::Save);
        assert_eq!(
            replay_check(&app.path),
            (0, vec![]),
            "after {presses} presses"
        );
    }
    // Back to Gaussian, the session is the stored example's again.
    let stored = bnlab::session::load(&common::root().join("sessions/clg_tiny.ron")).unwrap();
    let stored = stored.results.unwrap();
    let now = app.session.results.as_ref().unwrap();
    assert_eq!(now.dag, stored.dag);
    assert_eq!(now.confusion, stored.confusion);
    assert!(accuracies[1] > accuracies[0], "{accuracies:?}");
}

/// The TUI's SLURM round trip (its library side is `bnlab::shard`, issue 31 §6): the export
/// saves the session and writes a job directory, the shards run as the scripts would run
/// them (`replay --shard`, by hand here), and the import merges their parts into the
/// learning result: the matrix a local learning job gives, bit for bit. A part that does
/// not read is refused with its error.
#[test]
fn slurm_export_and_import_give_the_local_learning_matrix() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = learned(dir.path(), false);
    let local = app.edge_matrix().unwrap().clone();
    type_prompt(&mut app, PromptKind::SlurmExport, "job 3");
    assert!(message(&app).contains("3 shards"), "{}", message(&app));
    let job = dir.path().join("job");
    for k in 0..3 {
        let part = job.join("parts").join(format!("shard-{k}.part"));
        let o = common::bnlab()
            .arg("replay")
            .arg(&app.path)
            .args(["--shard", &format!("{k}/3"), "--part-out"])
            .arg(&part)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    type_prompt(&mut app, PromptKind::SlurmImport, "job");
    assert!(
        message(&app).contains("imported 3 shards"),
        "{}",
        message(&app)
    );
    let merged = app.edge_matrix().unwrap();
    let bits =
        |m: &EdgeMatrix| -> Vec<u64> { m.share.iter().flatten().map(|x| x.to_bits()).collect() };
    assert_eq!(bits(merged), bits(&local));
    assert_eq!(merged.names, local.names);
    let part = job.join("parts").join("shard-1.part");
    let text = std::fs::read_to_string(&part).unwrap();
    std::fs::write(&part, &text[..text.len() / 2]).unwrap();
    type_prompt(&mut app, PromptKind::SlurmImport, "job");
    assert!(message(&app).contains("shard-1.part"), "{}", message(&app));
}
