//! The DAG pane on ALARM (37 nodes, the stored results of `sessions/alarm.ron`): panning
//! apart from the selection, the compact zoom, the focus mode, `/` and `n` (there and in
//! the Nodes and Edges panes), and the reference it compares with (cycled with `r`, typed with `R`,
//! saved with the session), through the update loop; snapshots of the focus mode and of the
//! comparison drawing at 80x24.

use super::*;

use bnlab::network::draw::{ArcMark, ARROW_MISSING, ARROW_REVERSED};
use bnlab::session::model::Reference;
use bnlab::tui::app::DagZoom;
use bnlab::tui::panes::dag::scene;

/// `sessions/alarm.ron` copied into `dir` (its data and truth paths made absolute), opened
/// and prepared, in the DAG pane.
fn alarm(dir: &Path) -> App {
    let text = std::fs::read_to_string(common::root().join("sessions/alarm.ron"))
        .unwrap()
        .replace(
            "\"../data/",
            &format!("\"{}/data/", common::root().display()),
        );
    let path = dir.join("alarm.ron");
    std::fs::write(&path, text).unwrap();
    open_in_dag(&path)
}

fn open_in_dag(path: &Path) -> App {
    let mut app = App::new(bnlab::session::load(path).unwrap(), path.to_path_buf());
    app.color = true;
    update(&mut app, Action::Open);
    drive(&mut app);
    assert!(app.ws.dag.is_some(), "{:?}", app.message);
    update(&mut app, Action::Goto(Pane::Dag));
    app
}

fn names(app: &App) -> Vec<String> {
    app.matrix_names().unwrap().to_vec()
}

fn index(app: &App, name: &str) -> usize {
    names(app).iter().position(|n| n == name).unwrap()
}

fn key(app: &App, code: crossterm::event::KeyCode, mods: crossterm::event::KeyModifiers) -> String {
    let ev = crossterm::event::KeyEvent::new(code, mods);
    format!("{:?}", bnlab::tui::keymap::map_key(app, ev))
}

#[test]
fn the_new_keys_map_to_their_actions() {
    use crossterm::event::{KeyCode as K, KeyModifiers as M};
    let dir = tempfile::tempdir().unwrap();
    let mut app = alarm(dir.path());
    for (code, mods, want) in [
        (K::Char('H'), M::SHIFT, "Some(Pan(-1, 0))"),
        (K::Char('L'), M::SHIFT, "Some(Pan(1, 0))"),
        (K::Char('K'), M::SHIFT, "Some(Pan(0, -1))"),
        (K::Char('J'), M::SHIFT, "Some(Pan(0, 1))"),
        (K::Left, M::SHIFT, "Some(Pan(-1, 0))"),
        (K::Right, M::SHIFT, "Some(Pan(1, 0))"),
        (K::Up, M::SHIFT, "Some(Pan(0, -1))"),
        (K::Down, M::SHIFT, "Some(Pan(0, 1))"),
        (K::Down, M::NONE, "Some(Down)"),
        (K::Char('c'), M::NONE, "Some(CenterView)"),
        (K::Char('z'), M::NONE, "Some(ToggleZoom)"),
        (K::Char('f'), M::NONE, "Some(ToggleFocus)"),
        (K::Char('/'), M::NONE, "Some(StartPrompt(Find))"),
        (K::Char('n'), M::NONE, "Some(FindNext)"),
        (K::Char('r'), M::NONE, "Some(NextReference)"),
        (K::Char('R'), M::SHIFT, "Some(StartPrompt(Reference))"),
    ] {
        assert_eq!(key(&app, code, mods), want, "{code:?} {mods:?}");
    }
    for pane in [Pane::Nodes, Pane::Edges] {
        update(&mut app, Action::Goto(pane));
        assert_eq!(key(&app, K::Char('/'), M::NONE), "Some(StartPrompt(Find))");
        assert_eq!(key(&app, K::Char('n'), M::NONE), "Some(FindNext)");
    }
}

#[test]
fn panning_moves_the_view_and_not_the_selection() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = alarm(dir.path());
    let sel = app.dag.selected;
    // At 80x24 the drawing shows 78 x 16 cells.
    render(&app, 80, 24);
    let v = app.dag.viewport.get().unwrap();
    assert_eq!((v.w, v.h), (78, 16));
    assert!(v.width > 150 && v.height > 20, "ALARM is larger: {v:?}");
    update(&mut app, Action::Pan(1, 0));
    // A step is a quarter of the view: 19 columns, 4 rows.
    assert_eq!(app.dag.pan, Some(((v.x + 19).min(v.width - 78), v.y)));
    assert_eq!(app.dag.selected, sel, "the selection stays");
    render(&app, 80, 24);
    let w = app.dag.viewport.get().unwrap();
    assert_eq!(
        (w.x, w.y),
        app.dag.pan.unwrap(),
        "the view is where it was panned"
    );
    update(&mut app, Action::Pan(0, 1));
    assert_eq!(app.dag.pan, Some((w.x, (w.y + 4).min(v.height - 16))));
    // Panning stops at the edges.
    for _ in 0..20 {
        update(&mut app, Action::Pan(-1, -1));
    }
    assert_eq!(app.dag.pan, Some((0, 0)));
    assert!(
        message(&app).contains("edge of the drawing"),
        "{}",
        message(&app)
    );
    for _ in 0..20 {
        update(&mut app, Action::Pan(1, 1));
    }
    assert_eq!(app.dag.pan, Some((v.width - 78, v.height - 16)));
    let (s, _) = render(&app, 80, 24);
    assert!(s.contains("panned (c: back)"), "{s}");
    // c goes back to the selection; so does moving the selection.
    update(&mut app, Action::CenterView);
    assert_eq!(app.dag.pan, None);
    render(&app, 80, 24);
    assert_eq!(
        app.dag.viewport.get().unwrap(),
        v,
        "back where it followed the selection"
    );
    update(&mut app, Action::Pan(1, 0));
    update(&mut app, Action::Down);
    assert_eq!(app.dag.pan, None);
    assert_ne!(app.dag.selected, sel);
    // The selected node's box is in view.
    let (s, _) = render(&app, 80, 24);
    let sc = scene(&app, app.ws.dag.as_ref().unwrap(), &names(&app));
    let label = &sc.layout.labels[sc.selected];
    assert!(s.contains(&format!("[{label}]")), "{label}\n{s}");
}

#[test]
fn the_compact_zoom_is_smaller_with_unique_labels() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = alarm(dir.path());
    let dag = app.ws.dag.clone().unwrap();
    let normal = scene(&app, &dag, &names(&app)).layout;
    update(&mut app, Action::ToggleZoom);
    assert_eq!(app.dag.zoom, DagZoom::Compact);
    let compact = scene(&app, &dag, &names(&app)).layout;
    assert!(
        compact.width * 10 < normal.width * 9,
        "{} vs {}",
        compact.width,
        normal.width
    );
    assert!(
        compact.height < normal.height,
        "{} vs {}",
        compact.height,
        normal.height
    );
    let mut labels = compact.labels.clone();
    assert!(labels.iter().all(|l| l.chars().count() <= 8), "{labels:?}");
    labels.sort();
    labels.dedup();
    assert_eq!(labels.len(), 37, "unique");
    // Both MINVOL and MINVOLSET: one keeps its name, the other is cut.
    assert!(
        compact.labels.contains(&"MINVOL".to_string()),
        "{:?}",
        compact.labels
    );
    assert!(
        compact.labels.contains(&"MINVO~".to_string()),
        "{:?}",
        compact.labels
    );
    let (s, _) = render(&app, 80, 24);
    assert!(s.contains(" · compact"), "{s}");
    // The selection line keeps the whole name.
    assert!(s.contains("HISTORY  parents:"), "{s}");
    update(&mut app, Action::ToggleZoom);
    assert_eq!(scene(&app, &dag, &names(&app)).layout, normal);
}

/// The drawing's part of a rendered DAG pane (above the selection box).
fn drawing(screen: &str) -> String {
    screen
        .lines()
        .take_while(|l| !l.starts_with("┌ ↑↓"))
        .collect::<Vec<_>>()
        .join("\n")
}

/// `v`, its parents, children and their other parents in `dag`, and its parents and
/// children in `truth`: what the focus mode must draw, by brute force over the arcs.
fn blanket(
    dag: &bnlab::network::dag::Dag,
    truth: &bnlab::network::dag::Dag,
    v: usize,
) -> Vec<usize> {
    let arcs = dag.edges();
    let mut out = vec![v];
    for &(a, b) in &arcs {
        if b == v {
            out.push(a);
        }
        if a == v {
            out.push(b);
            out.extend(arcs.iter().filter(|&&(_, c)| c == b).map(|&(p, _)| p));
        }
    }
    for (a, b) in truth.edges() {
        if a == v {
            out.push(b);
        }
        if b == v {
            out.push(a);
        }
    }
    out.sort_unstable();
    out.dedup();
    out
}

#[test]
fn focus_draws_the_node_and_its_blanket_and_follows_the_selection() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = alarm(dir.path());
    let dag = app.ws.dag.clone().unwrap();
    let truth = app.ws.truth.clone().unwrap();
    let n = names(&app);
    app.dag.selected = index(&app, "CATECHOL");
    update(&mut app, Action::ToggleFocus);
    assert!(app.dag.focus);
    let sc = scene(&app, &dag, &n);
    let want = blanket(&dag, &truth, index(&app, "CATECHOL"));
    assert_eq!(sc.nodes, want);
    // CATECHOL: parents TPR, ARTCO2, HR in the DAG; the truth adds INSUFFANESTH and SAO2
    // (missing arcs) and has CATECHOL -> HR (reversed).
    let shown: Vec<&str> = sc.nodes.iter().map(|&v| n[v].as_str()).collect();
    assert_eq!(
        shown,
        vec!["INSUFFANESTH", "TPR", "SAO2", "ARTCO2", "CATECHOL", "HR"]
    );
    let (s, _) = render(&app, 80, 24);
    for name in &shown {
        assert!(s.contains(&format!("[{name}]")), "{name}\n{s}");
    }
    assert!(!s.contains("[HISTORY]"), "{s}");
    assert!(s.contains("focus CATECHOL (6 of 37 nodes)"), "{s}");
    let drawing = drawing(&s);
    assert_eq!(drawing.matches(ARROW_MISSING).count(), 2, "{s}");
    assert_eq!(drawing.matches(ARROW_REVERSED).count(), 1, "{s}");
    // The legend still counts the whole DAG.
    assert!(
        s.contains("vs truth: SHD 23 ▽missing 5 extra 6 ◆reversed 12"),
        "{s}"
    );
    // Stepping moves among the nodes shown (CATECHOL is last in reading order: ↑ goes to
    // the one before), and the focus moves along.
    update(&mut app, Action::Up);
    let next = app.dag.selected;
    assert!(want.contains(&next) && next != index(&app, "CATECHOL"));
    assert_eq!(scene(&app, &dag, &n).nodes, blanket(&dag, &truth, next));
    update(&mut app, Action::ToggleFocus);
    assert_eq!(scene(&app, &dag, &n).nodes.len(), 37);
}

#[test]
fn find_selects_by_name_in_the_dag_and_nodes_panes() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = alarm(dir.path());
    // Exact name first (case ignored), then the names starting with it, in matrix order.
    type_prompt(&mut app, PromptKind::Find, "hr");
    assert!(app.prompt.is_none(), "{}", message(&app));
    assert_eq!(app.dag.selected, index(&app, "HR"));
    assert_eq!(message(&app), "found HR (match 1 of 4; n: next)");
    for want in ["HRBP", "HREKG", "HRSAT", "HR"] {
        update(&mut app, Action::FindNext);
        assert_eq!(app.dag.selected, index(&app, want), "{}", message(&app));
    }
    // An empty prompt finds the last text again.
    type_prompt(&mut app, PromptKind::Find, "");
    assert_eq!(app.dag.selected, index(&app, "HRBP"));
    // A part of a name; the view follows the found node.
    app.dag.pan = Some((0, 0));
    type_prompt(&mut app, PromptKind::Find, "olem");
    assert_eq!(app.dag.selected, index(&app, "HYPOVOLEMIA"));
    assert_eq!(app.dag.pan, None);
    let (s, _) = render(&app, 80, 24);
    assert!(s.contains("[HYPOVOLEMIA]"), "{s}");
    // No match: the prompt stays open with the text, and the selection stays.
    type_prompt(&mut app, PromptKind::Find, "zzz");
    assert!(app.prompt.is_some());
    assert_eq!(message(&app), "no node matches 'zzz'");
    assert_eq!(app.dag.selected, index(&app, "HYPOVOLEMIA"));
    update(&mut app, Action::Escape);
    // The Nodes pane: the session's nodes, and an unapplied edit goes as with ↑↓.
    update(&mut app, Action::Goto(Pane::Nodes));
    app.nodes.draft = Some(app.session.nodes[0].clone());
    type_prompt(&mut app, PromptKind::Find, "VENT");
    let nodes: Vec<String> = app.session.nodes.iter().map(|n| n.name.clone()).collect();
    let first = nodes.iter().position(|n| n.starts_with("VENT")).unwrap();
    assert_eq!(app.nodes.selected, first);
    assert!(app.nodes.draft.is_none());
    update(&mut app, Action::FindNext);
    let second = nodes
        .iter()
        .skip(first + 1)
        .position(|n| n.starts_with("VENT"))
        .unwrap()
        + first
        + 1;
    assert_eq!(app.nodes.selected, second);
    // The Edges pane: the cursor row (the arc's "from" node) moves, the column stays.
    update(&mut app, Action::Goto(Pane::Edges));
    app.edges.col = 3;
    type_prompt(&mut app, PromptKind::Find, "shunt");
    assert_eq!(app.edges.row, index(&app, "SHUNT"));
    assert_eq!(app.edges.col, 3);
    // Other panes have no node list to search.
    update(&mut app, Action::Goto(Pane::Learn));
    update(&mut app, Action::StartPrompt(PromptKind::Find));
    assert!(app.prompt.is_none());
}

#[test]
fn references_cycle_compare_and_survive_a_save() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = alarm(dir.path());
    // An expert's network over 7 ALARM nodes: HR -> CATECHOL as in the DAG, HISTORY-LVFAILURE
    // and LVEDVOLUME-CVP the other way round, SAO2 -> CATECHOL, which the DAG lacks; the DAG's
    // LVEDVOLUME -> LVFAILURE is not in it. Its other arcs touch nodes the expert lacks.
    std::fs::write(
        dir.path().join("expert.dot"),
        "digraph { HR -> CATECHOL; SAO2 -> CATECHOL; LVFAILURE -> HISTORY; CVP -> LVEDVOLUME; }",
    )
    .unwrap();
    // Another session: ALARM at threshold 0.7.
    let mut other = app.session.clone();
    other.edges.threshold = Threshold::Value(0.7);
    bnlab::session::save(&other, &dir.path().join("alarm2.ron")).unwrap();
    std::fs::write(dir.path().join("unrelated.dot"), "digraph { a -> b; }").unwrap();
    assert_eq!(
        app.reference(),
        Reference::Truth,
        "the default with a truth"
    );
    // r: off, the truth, then the networks sharing nodes, by file name (not unrelated.dot).
    update(&mut app, Action::NextReference);
    assert_eq!(app.reference(), Reference::File("alarm2.ron".into()));
    update(&mut app, Action::NextReference);
    assert_eq!(app.reference(), Reference::File("expert.dot".into()));
    assert!(app.dirty);
    assert_eq!(
        message(&app),
        "reference: expert.dot, over 7 of 37 nodes (r: next, R: a path)"
    );
    let dag = app.ws.dag.clone().unwrap();
    let n = names(&app);
    let all = scene(&app, &dag, &n).all;
    let arc = |a: &str, b: &str| (index(&app, a), index(&app, b));
    assert_eq!(all.missing, vec![arc("SAO2", "CATECHOL")]);
    assert_eq!(all.extra, vec![arc("LVEDVOLUME", "LVFAILURE")]);
    let mut rev = vec![arc("HISTORY", "LVFAILURE"), arc("LVEDVOLUME", "CVP")];
    rev.sort();
    assert_eq!(all.reversed, rev);
    let (s, _) = render(&app, 80, 24);
    assert!(
        s.contains("vs expert.dot on 7/37: SHD 4 ▽missing 1 extra 1 ◆reversed 2"),
        "{s}"
    );
    // Saved with the session, relative to it; the reopened session compares the same.
    update(&mut app, Action::Save);
    let saved = bnlab::session::load(&app.path).unwrap();
    assert_eq!(saved.reference, Some(Reference::File("expert.dot".into())));
    let again = open_in_dag(&app.path);
    let (s2, _) = render(&again, 80, 24);
    assert!(s2.contains("vs expert.dot on 7/37: SHD 4"), "{s2}");
    // Stepping on wraps to off and back to the truth, which is stored as no setting.
    update(&mut app, Action::NextReference);
    assert_eq!(app.reference(), Reference::Off);
    let (s, _) = render(&app, 80, 24);
    assert!(!s.contains("SHD"), "{s}");
    update(&mut app, Action::NextReference);
    assert_eq!(app.reference(), Reference::Truth);
    assert_eq!(app.session.reference, None);
    // R: a typed path (relative to the working directory), here the other session: the
    // counts are the library's comparison of the two DAGs.
    update(&mut app, Action::StartPrompt(PromptKind::Reference));
    assert_eq!(
        app.prompt.as_ref().unwrap().text,
        format!("{}/data/networks/", common::root().display()),
        "starts in the truth's folder"
    );
    update(&mut app, Action::Escape);
    let path = dir.path().join("alarm2.ron");
    type_prompt(&mut app, PromptKind::Reference, path.to_str().unwrap());
    assert!(app.prompt.is_none(), "{}", message(&app));
    assert_eq!(app.reference(), Reference::File("alarm2.ron".into()));
    let theirs = bnlab::session::reference::read_network(&path).unwrap();
    let want = bnlab::network::compare::compare(&dag, &theirs.dag).unwrap();
    let all = scene(&app, &dag, &n).all;
    assert_eq!(all.shd(), Some(want.shd));
    assert_eq!(all.extra, want.extra_arcs);
    assert!(want.shd > 0);
    // A file that cannot be read keeps the prompt open and names it.
    let absent = dir.path().join("absent.dot");
    type_prompt(&mut app, PromptKind::Reference, absent.to_str().unwrap());
    assert!(app.prompt.is_some());
    assert!(message(&app).contains("absent.dot"), "{}", message(&app));
    assert_eq!(
        app.reference(),
        Reference::File("alarm2.ron".into()),
        "unchanged"
    );
}

#[test]
fn snapshots_of_the_focus_mode_and_the_comparison_at_80x24() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = alarm(dir.path());
    let mut settings = insta::Settings::clone_current();
    settings.set_snapshot_path("../../snapshots");
    settings.set_prepend_module_to_snapshot(false);
    // Focus on CATECHOL: two missing arcs (dashed, ▽), a reversed one (◆).
    app.dag.selected = index(&app, "CATECHOL");
    update(&mut app, Action::ToggleFocus);
    app.message = None;
    let (s, buf) = render(&app, 80, 24);
    settings.bind(|| insta::assert_snapshot!("tui_DAG_focus_80x24", s));
    // The drawing's cells (the rows above the selection box, 19 at 80x24).
    let fg = |ch: char| -> Vec<Color> {
        buf.content()[..80 * 19]
            .iter()
            .filter(|c| c.symbol() == ch.to_string())
            .map(|c| c.fg)
            .collect()
    };
    assert_eq!(fg(ARROW_MISSING), vec![Color::LightBlue; 2], "{s}");
    assert_eq!(fg(ARROW_REVERSED), vec![Color::Magenta], "{s}");
    // The whole DAG at the compact zoom, around VENTTUBE (reversed, extra and missing arcs
    // near it), vs the truth.
    update(&mut app, Action::ToggleFocus);
    update(&mut app, Action::ToggleZoom);
    app.dag.selected = index(&app, "VENTTUBE");
    app.message = None;
    let (s, buf) = render(&app, 80, 24);
    settings.bind(|| insta::assert_snapshot!("tui_DAG_compare_80x24", s));
    let sc = scene(&app, app.ws.dag.as_ref().unwrap(), &names(&app));
    assert_eq!(
        sc.all.arc(index(&app, "VENTTUBE"), index(&app, "VENTALV")),
        ArcMark::Extra
    );
    let reds = buf
        .content()
        .iter()
        .filter(|c| c.symbol() != " " && c.fg == Color::Red)
        .count();
    assert!(reds > 0, "extra arcs in red\n{s}");
    assert!(
        s.contains(ARROW_MISSING) && s.contains(ARROW_REVERSED),
        "{s}"
    );
}

/// A session saved with a reference replays: the reference changes no result.
#[test]
fn a_session_saved_with_a_reference_replays() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = learned(dir.path(), false);
    update(&mut app, Action::Goto(Pane::Dag));
    let dot = dir.path().join("mine.dot");
    std::fs::write(
        &dot,
        "digraph { Battery -> Lights; Fuel -> Gauge; Gauge -> Starts; }",
    )
    .unwrap();
    type_prompt(&mut app, PromptKind::Reference, dot.to_str().unwrap());
    assert_eq!(app.reference(), Reference::File("mine.dot".into()));
    update(&mut app, Action::Save);
    assert!(!app.dirty, "{}", message(&app));
    let text = std::fs::read_to_string(&app.path).unwrap();
    assert!(
        text.contains("reference: Some(File(\"mine.dot\"))"),
        "{text}"
    );
    let (code, diffs) = replay_check(&app.path);
    assert_eq!((code, diffs), (0, vec![]));
}
