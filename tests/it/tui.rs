//! TUI tests: `update` driven without a terminal, snapshots of every pane (TestBackend +
//! insta) with explicit style assertions, a render timing of a 37×37 matrix, the no-tty
//! behaviour of the binary, and a tmux end-to-end session (skipped without tmux).
//!
//! The TUI lives in the binary; its module only uses `super::` and `bnlab::` paths, so it
//! is compiled in here with `#[path]`.

#[allow(dead_code, unused_imports)]
#[path = "../../src/tui/mod.rs"]
mod tui_src;

use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;
use std::sync::mpsc::channel;

use bnlab::ensemble::{EdgeMatrix, Roots, RunOptions, Subsets};
use bnlab::learn::Algo;
use bnlab::network::bif::read_bif;
use bnlab::prep::spec::{Columns, Discretize, NodeKind, NodeSpec};
use bnlab::score::ScoreKind;
use bnlab::session::commands::Command;
use bnlab::session::compute;
use bnlab::session::model::{DataSource, Edges, Learning, Session, Split, Threshold};
use ratatui::backend::TestBackend;
use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::Color;
use ratatui::Terminal;

use tui_src::app::{App, Pane};
use tui_src::jobs::{run_blocking, JobMsg};
use tui_src::update::{update, Action};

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
        nodes,
        split: Some(Split {
            target: "Starts".into(),
            test_per_state: 40,
        }),
        truth: Some(
            common::root()
                .join("data/car/car.bif")
                .display()
                .to_string(),
        ),
        learning: Some(Learning {
            algo: Algo::from_name("hc").unwrap(),
            score: ScoreKind::Bic,
            roots: Roots::Default,
            restarts: 1,
            subsets: Subsets::All,
            bootstrap: Some(8),
            forbidden: vec![],
            required: vec![],
            max_parents: None,
            weighting: Default::default(),
            counting: Default::default(),
        }),
        edges: Edges::default(),
        model: None,
        results: None,
        history: vec![],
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
    // The DAG follows: every kept arc has share >= t (no forced arcs here).
    let r = app.session.results.as_ref().unwrap();
    let m = r.edge_matrix.as_ref().unwrap();
    let idx = |n: &str| m.names.iter().position(|x| x == n).unwrap();
    for (a, b) in &r.dag {
        assert!(m.share[idx(a)][idx(b)] >= 0.54);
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
    // Bad entry: a message, nothing changes.
    update(&mut app, Action::StartEntry);
    update(&mut app, Action::EntryChar('.'));
    update(&mut app, Action::EntryCommit);
    assert_eq!(app.session.edges.threshold, Threshold::Value(0.2));
    assert!(app.message.as_ref().unwrap().1.contains("not a number"));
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
    assert_eq!(d.algo.name(), "tabu");
    assert_eq!(d.score, ScoreKind::Aic);
    assert_eq!(d.roots, Roots::All);
    assert_eq!(d.restarts, 2);
    assert_eq!(d.bootstrap, None);
    assert_eq!(d.subsets, Subsets::Cover { size: 11 });
    assert_eq!(app.learn.threads, 1);
    assert_eq!(
        app.session.learning.as_ref().unwrap().algo.name(),
        "hc",
        "draft only"
    );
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
    let help = tui_src::panes::help::help_lines("Nodes");
    for (_, table) in tui_src::keymap::help_sections() {
        for b in table {
            assert!(help.iter().any(|(_, l)| l.contains(b.help)), "{}", b.help);
        }
    }
    for pane in Pane::ALL {
        app.pane = pane;
        for b in tui_src::keymap::pane_bindings(pane) {
            for k in b.keys {
                let ev = crossterm::event::KeyEvent::new(k.0, k.1);
                let got = tui_src::keymap::map_key(&app, ev).unwrap();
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
    assert_eq!(discretize, &Discretize::EqualFrequency { bins: vec![4] });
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
    update(&mut app, Action::ExportDot);
    update(&mut app, Action::ExportBif);
    let (names, dag) = bnlab::network::dot::read_structure(dir.path().join("car.dag.dot")).unwrap();
    assert_eq!(names, app.matrix_names().unwrap());
    assert_eq!(dag.edges(), app.ws.dag.as_ref().unwrap().edges());
    let net = read_bif(dir.path().join("car.bif")).unwrap();
    assert_eq!(net.dag.edges(), dag.edges());
}

fn render(app: &App, w: u16, h: u16) -> (String, Buffer) {
    let mut t = Terminal::new(TestBackend::new(w, h)).unwrap();
    t.draw(|f| tui_src::panes::draw(f, app)).unwrap();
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
    let area = Rect::new(0, 0, 60, 14);
    let cell = |app: &App, (i, j): (usize, usize)| {
        let mut buf = Buffer::empty(area);
        tui_src::panes::edges::render_grid(app, area, &mut buf);
        let x = (tui_src::panes::edges::LABEL + tui_src::panes::edges::CELL * j) as u16;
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
    let dag_arcs = app.session.results.as_ref().unwrap().dag.len();
    assert!(dag_arcs > 0);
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

fn tmux(args: &[&str]) -> std::process::Output {
    std::process::Command::new("tmux")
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
    let screen = wait_for(&name, "data ready");
    assert!(screen.contains("Edge matrix"), "{screen}");
    // Threshold 0.5 -> 0.55, cursor to Battery -> Starter, force it, save, quit.
    tmux(&["send-keys", "-t", &name, "]", "j", "l", "l", "f"]);
    wait_for(&name, "force Battery -> Starter");
    tmux(&["send-keys", "-t", &name, "C-s"]);
    wait_for(&name, "saved");
    tmux(&["send-keys", "-t", &name, "?"]);
    wait_for(&name, "Keys (Esc or ? closes)");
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
}
