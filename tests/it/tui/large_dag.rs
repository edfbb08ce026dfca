//! The DAG pane on a graph too large to draw (issue 29): the list view with a title that
//! says why, instead of the layout's stack overflow; and on a graph large enough that its
//! layout is a background job in the event loop (issue 30 §3): keys are handled while it
//! is pending, and the drawing once it lands is the one laid out on the spot.

use super::*;

use bnlab::ensemble::edge_matrix::EdgeMatrix;
use bnlab::network::dag::Dag;
use bnlab::network::draw;

/// ALARM's session (copied into `dir`) with its results swapped for `dag` over nodes
/// `n0`, `n1`, ..., and no truth; in the DAG pane.
fn alarm_with(dir: &Path, dag: Dag) -> (App, Vec<String>) {
    let text = std::fs::read_to_string(common::root().join("sessions/alarm.ron"))
        .unwrap()
        .replace(
            "\"../data/",
            &format!("\"{}/data/", common::root().display()),
        );
    std::fs::create_dir_all(dir).unwrap();
    let path = dir.join("alarm.ron");
    std::fs::write(&path, text).unwrap();
    let mut app = App::new(bnlab::session::load(&path).unwrap(), path.clone());
    let n = dag.n();
    let names: Vec<String> = (0..n).map(|i| format!("n{i}")).collect();
    let results = app.session.results.as_mut().unwrap();
    results.edge_matrix = Some(EdgeMatrix {
        names: names.clone(),
        share: vec![vec![0.0; n]; n],
        support: vec![vec![1; n]; n],
        runs: 1,
    });
    app.ws.dag = Some(dag);
    app.ws.truth = None;
    update(&mut app, Action::Goto(Pane::Dag));
    (app, names)
}

/// A 120-node DAG (more than `SYNC_LAYOUT_NODES`, so laid out in the background): node
/// `i` has parents `i / 2` and, for `i % 3 == 0`, `i - 1`; node 0 is the only root.
fn tree_dag(n: usize) -> Dag {
    let mut arcs: Vec<(usize, usize)> = (1..n).map(|i| (i / 2, i)).collect();
    arcs.extend(
        (3..n)
            .step_by(3)
            .filter(|i| i - 1 != i / 2)
            .map(|i| (i - 1, i)),
    );
    Dag::from_edges(n, &arcs).unwrap()
}

/// The layout requests queued in `app.pending`.
fn layout_requests(app: &App) -> usize {
    app.pending
        .iter()
        .filter(|r| r.kind() == bnlab::tui::action::JobKind::Layout)
        .count()
}

#[test]
fn a_background_layout_lands_as_the_one_laid_out_on_the_spot_and_keys_do_not_wait() {
    let n = 120;
    assert!(n > bnlab::tui::panes::dag::SYNC_LAYOUT_NODES);
    let dir = tempfile::tempdir().unwrap();
    // On the spot (what tests and benches do): the first frame has the drawing.
    let (sync, names) = alarm_with(&dir.path().join("a"), tree_dag(n));
    let (sync_screen, sync_buf) = render(&sync, 80, 24);
    assert!(!sync_screen.contains("laying out"), "{sync_screen}");
    let sync_layout = {
        let cache = sync.dag.layout.borrow();
        cache.done.as_ref().unwrap().1.clone()
    };
    // The layout equals the drawing module's own for the same graph and labels.
    let dag = tree_dag(n);
    assert_eq!(
        sync_layout,
        draw::layout_with(&dag, &names, draw::Spacing::NORMAL)
    );

    // In the background (the event loop's setting): the first frame shows the list and says
    // the drawing is being laid out; nothing was laid out on the UI thread.
    let (mut app, _) = alarm_with(&dir.path().join("b"), tree_dag(n));
    app.dag.background = true;
    let (screen, _) = render(&app, 80, 24);
    assert!(screen.contains("laying out the drawing"), "{screen}");
    assert!(screen.contains("[n0]"), "the list meanwhile: {screen}");
    assert!(app.dag.layout.borrow().done.is_none());
    assert!(app.dag.layout.borrow().wanted.is_some());
    assert_eq!(layout_requests(&app), 0, "the renderer only asks");
    // The tick queues it as a job, once.
    update(&mut app, Action::Tick);
    assert_eq!(layout_requests(&app), 1);
    update(&mut app, Action::Tick);
    let _ = render(&app, 80, 24);
    update(&mut app, Action::Tick);
    assert_eq!(
        layout_requests(&app),
        1,
        "a running layout is not asked for again"
    );
    // Keys are handled while it is pending, through the list's order (root first, then
    // topological order): ↓ selects n1, ↑ n0 again; `z` and `f` switch and switch back.
    update(&mut app, Action::Down);
    assert_eq!(app.dag.selected, 1);
    update(&mut app, Action::Up);
    assert_eq!(app.dag.selected, 0);
    update(&mut app, Action::ToggleZoom);
    update(&mut app, Action::ToggleZoom);
    update(&mut app, Action::Pan(1, 0));
    update(&mut app, Action::CenterView);
    assert!(app.dag.layout.borrow().done.is_none(), "no key laid out");
    // The job lands: the frame is the one drawn on the spot, cell for cell and style for
    // style.
    drive(&mut app);
    assert!(app.dag.layout.borrow().running.is_none());
    update(&mut app, Action::Escape); // the keys' status messages
    let (screen, buf) = render(&app, 80, 24);
    assert_eq!(screen, sync_screen);
    assert_eq!(buf, sync_buf);
    assert_eq!(
        app.dag.layout.borrow().done.as_ref().unwrap().1,
        sync_layout
    );
    assert_eq!(layout_requests(&app), 0);
}

#[test]
fn a_layout_asked_for_while_one_runs_is_queued_when_it_lands() {
    let n = 120;
    let dir = tempfile::tempdir().unwrap();
    let (mut sync, _) = alarm_with(&dir.path().join("a"), tree_dag(n));
    update(&mut sync, Action::ToggleZoom);
    update(&mut sync, Action::Escape);
    let (compact_screen, compact_buf) = render(&sync, 80, 24);
    let (mut app, _) = alarm_with(&dir.path().join("b"), tree_dag(n));
    app.dag.background = true;
    let _ = render(&app, 80, 24);
    update(&mut app, Action::Tick);
    let first = app.pending.remove(0);
    // The zoom changes the labels and spacing: the pane asks for another layout, which
    // waits for the running one.
    update(&mut app, Action::ToggleZoom);
    let (screen, _) = render(&app, 80, 24);
    assert!(screen.contains("laying out the drawing"), "{screen}");
    update(&mut app, Action::Tick);
    assert_eq!(layout_requests(&app), 0);
    // The first one lands (for the normal zoom, no longer shown) and the waiting one is
    // queued; once it lands too, the compact drawing is the one laid out on the spot.
    let (id, kind) = (first.id(), first.kind());
    let out = run_blocking(first, None);
    update(&mut app, Action::Job(JobMsg::Done(id, kind, out)));
    assert_eq!(layout_requests(&app), 1);
    let (screen, _) = render(&app, 80, 24);
    assert!(screen.contains("laying out the drawing"), "{screen}");
    drive(&mut app);
    update(&mut app, Action::Escape);
    let (screen, buf) = render(&app, 80, 24);
    assert_eq!(screen, compact_screen);
    assert_eq!(buf, compact_buf);
}

/// ALARM's session with its results swapped for a chain of `n` nodes (more than the
/// drawing takes): the pane lists the nodes, root first, and the title names the limits.
#[test]
fn a_dag_too_large_to_draw_is_listed_with_a_message() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(common::root().join("sessions/alarm.ron"))
        .unwrap()
        .replace(
            "\"../data/",
            &format!("\"{}/data/", common::root().display()),
        );
    let path = dir.path().join("alarm.ron");
    std::fs::write(&path, text).unwrap();
    let mut app = App::new(bnlab::session::load(&path).unwrap(), path.clone());
    let n = draw::LAYOUT_MAX_NODES + 100;
    let names: Vec<String> = (0..n).map(|i| format!("n{i}")).collect();
    let chain: Vec<(usize, usize)> = (1..n).map(|i| (i - 1, i)).collect();
    let dag = Dag::from_edges(n, &chain).unwrap();
    assert!(!draw::fits(&dag));
    let results = app.session.results.as_mut().unwrap();
    results.edge_matrix = Some(EdgeMatrix {
        names: names.clone(),
        share: vec![vec![0.0; n]; n],
        support: vec![vec![1; n]; n],
        runs: 1,
    });
    app.ws.dag = Some(dag);
    app.ws.truth = None;
    update(&mut app, Action::Goto(Pane::Dag));
    let (screen, _) = render(&app, 80, 24);
    assert!(screen.contains("too many to draw"), "{screen}");
    assert!(
        screen.contains(&format!("max {} nodes", draw::LAYOUT_MAX_NODES)),
        "{screen}"
    );
    // The selection (n0, the root) is on the first list row; its child's row names it.
    assert!(screen.contains("[n0]"), "{screen}");
    assert!(screen.contains("[n1 <- n0]"), "{screen}");
    // ↓ steps to the next row of the list, as in the drawing.
    update(&mut app, Action::Down);
    let sc = bnlab::tui::panes::dag::scene(&app, app.ws.dag.as_ref().unwrap(), &names);
    assert!(sc.listed);
    assert_eq!(sc.layout.boxes[sc.selected].y, 1);
}
