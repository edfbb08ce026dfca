//! Every save replays: the paths issue 27 listed (a discretization change, a split change,
//! then Ctrl-S), each checked with `replay --check`.

use super::*;

/// A copy of `sessions/NAME.ron` in `dir` with its data paths made absolute.
pub(super) fn session_copy(dir: &Path, name: &str) -> PathBuf {
    let text =
        std::fs::read_to_string(common::root().join(format!("sessions/{name}.ron"))).unwrap();
    let data = common::root().join("data");
    let path = dir.join(format!("{name}.ron"));
    std::fs::write(
        &path,
        text.replace("\"../data/", &format!("\"{}/", data.display())),
    )
    .unwrap();
    path
}

/// `replay --check` through the library function the CLI calls: the differences.
pub(super) fn check(path: &Path) -> Vec<String> {
    let s = bnlab::session::load(path).unwrap();
    let base = path.parent().unwrap();
    bnlab::session::replay::check(&s, base, &RunOptions::default(), None)
        .unwrap_or_else(|e| panic!("replay of {} failed: {e}", path.display()))
        .differences
}

fn open(path: &Path) -> App {
    let mut app = App::new(bnlab::session::load(path).unwrap(), path.to_path_buf());
    update(&mut app, Action::Open);
    drive(&mut app);
    app
}

/// Issue 27: on grasp, `size` set to EqualWidth(4) in pane 1, then Ctrl-S, failed the check
/// with 6 differences (learning recomputed but not stored). The saved session now says
/// learning is stale, and replay stops after preparing.
#[test]
fn a_discretization_change_then_save_replays() {
    let dir = tempfile::tempdir().unwrap();
    let path = session_copy(dir.path(), "grasp");
    let mut app = open(&path);
    let i = app
        .session
        .nodes
        .iter()
        .position(|n| n.name == "size")
        .unwrap();
    update(&mut app, Action::Goto(Pane::Nodes));
    for _ in 0..i {
        update(&mut app, Action::Down);
    }
    let mut spec = app.session.nodes[i].clone();
    if let NodeKind::Continuous { discretize, .. } = &mut spec.kind {
        *discretize = Some(Discretize::EqualWidth { bins: vec![4] });
    }
    app.nodes.draft = Some(spec);
    update(&mut app, Action::Apply);
    drive(&mut app);
    update(&mut app, Action::Save);
    let saved = bnlab::session::load(&app.path).unwrap();
    let r = saved.results.as_ref().unwrap();
    assert_eq!(r.stale, Some(Stage::Learn));
    let size = r.nodes.iter().find(|n| n.name == "size").unwrap();
    // 4 equal-width bins per dimension of the 3-dimensional node.
    assert_eq!(size.dims, 3);
    assert_eq!(size.states.len(), 64, "the new preparation is stored");
    assert!(r.edge_matrix.is_none() && r.confusion.is_none());
    assert_eq!(check(&app.path), Vec::<String>::new());
}

/// Issue 27: on car, a split set in pane 5, then Ctrl-S, failed the check with 7
/// differences; it passed only after learning and `e`. Now it passes at every step.
#[test]
fn a_split_change_then_save_replays() {
    let dir = tempfile::tempdir().unwrap();
    let path = session_copy(dir.path(), "car");
    let mut app = open(&path);
    update(&mut app, Action::Goto(Pane::Confusion));
    app.confusion.field = 1; // split by
    update(&mut app, Action::More);
    update(&mut app, Action::Evaluate);
    // Saved while the preparation for the new split is still queued: nothing is stored
    // from the preparation on, and replay computes nothing either.
    update(&mut app, Action::Save);
    let r = bnlab::session::load(&app.path).unwrap().results.unwrap();
    assert_eq!(r.stale, Some(Stage::Prepare));
    assert!(r.nodes.is_empty() && r.prep.is_none());
    assert_eq!(check(&app.path), Vec::<String>::new());
    drive(&mut app);
    update(&mut app, Action::Save);
    let r = bnlab::session::load(&app.path).unwrap().results.unwrap();
    assert_eq!(r.stale, Some(Stage::Learn));
    assert_eq!(r.rows.1, 20, "10 test rows per state of BatteryAge");
    assert_eq!(check(&app.path), Vec::<String>::new());
    update(&mut app, Action::Goto(Pane::Learn));
    update(&mut app, Action::Apply);
    drive(&mut app);
    update(&mut app, Action::Save);
    assert_eq!(check(&app.path), Vec::<String>::new());
    update(&mut app, Action::Goto(Pane::Confusion));
    update(&mut app, Action::Evaluate);
    drive(&mut app);
    update(&mut app, Action::Save);
    let r = bnlab::session::load(&app.path).unwrap().results.unwrap();
    assert_eq!(r.stale, None);
    assert!(r.confusion.is_some());
    assert_eq!(check(&app.path), Vec::<String>::new());
}

/// Saves while a job runs, and a job whose inputs change while it runs: the stored results
/// keep the stale rule, and a job computing stale stages is dropped.
#[test]
fn saves_while_jobs_run_replay_and_jobs_on_changed_inputs_are_dropped() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = learned(dir.path(), true);
    // Learning queued, not finished: saved as stale from the learning.
    update(&mut app, Action::Goto(Pane::Learn));
    update(&mut app, Action::Apply);
    update(&mut app, Action::Save);
    assert_eq!(
        app.session.results.as_ref().unwrap().stale,
        Some(Stage::Learn)
    );
    assert_eq!(check(&app.path), Vec::<String>::new());
    drive(&mut app);
    // Fitting queued, then a threshold step: the fit job is dropped and the fit stays stale.
    update(&mut app, Action::Goto(Pane::Confusion));
    update(&mut app, Action::Evaluate);
    assert_eq!(app.running.len(), 1);
    update(&mut app, Action::Goto(Pane::Edges));
    update(&mut app, Action::Threshold(5));
    assert!(app.running.is_empty(), "the fit job is dropped");
    assert!(
        message(&app).contains("fitting + evaluating stopped (its input changed)"),
        "{}",
        message(&app)
    );
    drive(&mut app);
    let r = app.session.results.as_ref().unwrap();
    assert_eq!(r.stale, Some(Stage::Fit));
    assert!(r.parameters.is_none(), "the dropped job's fit did not land");
    update(&mut app, Action::Save);
    assert_eq!(check(&app.path), Vec::<String>::new());
}

/// Learning, then a discretization change before it ends: the learning job is cancelled and
/// dropped, and learning waits for the new preparation (found by the random-action test: a
/// second Enter started learning on the old prepared data, and its matrix landed as if
/// current, with the preparation stale).
#[test]
fn learning_waits_for_the_new_preparation_after_a_discretization_change() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = learned(dir.path(), true);
    update(&mut app, Action::Goto(Pane::Learn));
    update(&mut app, Action::Apply);
    let cancel = app.running[0].cancel.clone().unwrap();
    update(&mut app, Action::Goto(Pane::Nodes));
    for _ in 0..12 {
        update(&mut app, Action::Down);
    }
    update(&mut app, Action::More);
    update(&mut app, Action::Apply);
    assert!(cancel.load(Ordering::Relaxed), "cancelled");
    assert!(
        message(&app).contains("learning stopped"),
        "{}",
        message(&app)
    );
    update(&mut app, Action::Goto(Pane::Learn));
    update(&mut app, Action::Apply);
    assert!(
        message(&app).contains("not prepared yet"),
        "{}",
        message(&app)
    );
    update(&mut app, Action::Save);
    assert_eq!(
        app.session.results.as_ref().unwrap().stale,
        Some(Stage::Prepare)
    );
    assert_eq!(check(&app.path), Vec::<String>::new());
    drive(&mut app);
    let r = app.session.results.as_ref().unwrap();
    assert_eq!(r.stale, Some(Stage::Learn));
    assert!(r.edge_matrix.is_none(), "the old learning did not land");
    update(&mut app, Action::Save);
    assert_eq!(check(&app.path), Vec::<String>::new());
}

/// Forcing the reverse of a forced arc would make every threshold fail (a cycle of forced
/// arcs): it is refused with the cycle named, and the session still replays.
#[test]
fn a_force_that_closes_a_cycle_of_forced_arcs_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = learned(dir.path(), false);
    app.edges.row = 0;
    app.edges.col = 1;
    update(&mut app, Action::Force);
    app.edges.row = 1;
    app.edges.col = 0;
    update(&mut app, Action::Force);
    assert!(
        message(&app).contains(
            "forcing Battery -> BatteryAge would close the cycle Battery -> BatteryAge -> Battery"
        ),
        "{}",
        message(&app)
    );
    assert_eq!(app.session.edges.forced.len(), 1);
    update(&mut app, Action::Save);
    assert_eq!(check(&app.path), Vec::<String>::new());
}
