//! The DAG pane on a graph too large to draw (issue 29): the list view with a title that
//! says why, instead of the layout's stack overflow.

use super::*;

use bnlab::ensemble::edge_matrix::EdgeMatrix;
use bnlab::network::dag::Dag;
use bnlab::network::draw;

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
