//! Issue 32 §1: the TUI runs a session with `missing: Em`. Its learning (structural EM in
//! every ensemble run), threshold (the DAG's score on EM's completion) and fit + evaluation
//! (EM CPTs, test rows' gaps as missing evidence) give what `session::compute` (replay)
//! gives for the same session; the saved session passes `replay --check`; `o` keeps the
//! empty cells of a new data file for an EM session.

use bnlab::data::missing::Missing;
use bnlab::session::model::EmSettings;

use super::every_save::check;
use super::*;

/// The evidence columns blanked (never the split's target `Starts`).
const GAPPY: [&str; 4] = ["Battery", "FuelPump", "Lights", "Gauge"];

/// The car fixture with cells of [`GAPPY`] emptied (row `i`, column `j` when
/// `(7 i + 13 j) mod 11 == 0`, about 9 % of them) and `missing: Em` with a small EM budget;
/// returns the session path and the number of emptied cells.
fn em_fixture(dir: &Path) -> (PathBuf, usize) {
    let path = fixture(dir, false);
    let csv = dir.join("car.csv");
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let blank: Vec<usize> = GAPPY
        .iter()
        .map(|g| header.iter().position(|h| h == g).unwrap())
        .collect();
    let mut out = format!("{}\n", header.join(","));
    let mut emptied = 0;
    for (i, l) in lines.enumerate() {
        let cells: Vec<&str> = l
            .split(',')
            .enumerate()
            .map(|(j, c)| {
                if blank.contains(&j) && (7 * i + 13 * j) % 11 == 0 {
                    emptied += 1;
                    ""
                } else {
                    c
                }
            })
            .collect();
        out.push_str(&cells.join(","));
        out.push('\n');
    }
    std::fs::write(&csv, out).unwrap();
    let mut s = bnlab::session::load(&path).unwrap();
    s.name = "car_em".into();
    s.missing = Missing::Em;
    s.learning.as_mut().unwrap().em = Some(EmSettings {
        tol: 1e-6,
        iters: 40,
        rounds: 3,
    });
    bnlab::session::save(&s, &path).unwrap();
    (path, emptied)
}

fn open_em(dir: &Path) -> (App, usize) {
    let (path, emptied) = em_fixture(dir);
    let mut app = App::new(bnlab::session::load(&path).unwrap(), path);
    update(&mut app, Action::Open);
    drive(&mut app);
    assert!(app.ws.prepared.is_some(), "{:?}", app.message);
    (app, emptied)
}

#[test]
fn an_em_session_learns_thresholds_and_evaluates_as_replay_computes() {
    let dir = tempfile::tempdir().unwrap();
    let (mut app, emptied) = open_em(dir.path());
    assert!(emptied > 300, "{emptied}");
    // The preparation kept the gaps: training and test rows both miss cells.
    let p = app.ws.prepared.clone().unwrap();
    let train_gaps: usize = p.prep.missing.iter().flatten().filter(|&&m| m).count();
    let test_gaps: usize = p.test_missing.iter().flatten().filter(|&&m| m).count();
    assert_eq!(train_gaps + test_gaps, emptied);
    assert!(train_gaps > 0 && test_gaps > 0, "{train_gaps} {test_gaps}");

    // The Learn pane says the runs are structural EM.
    update(&mut app, Action::Goto(Pane::Learn));
    let (screen, _) = render(&app, 110, 30);
    assert!(screen.contains("missing: em (structural EM)"), "{screen}");
    assert!(
        screen.contains("Enter learns 8 structural-EM runs (at most 3 searches each)"),
        "{screen}"
    );

    // Learning: every run is structural EM, with the progress of a normal ensemble.
    update(&mut app, Action::Apply);
    drive(&mut app);
    assert!(
        message(&app).starts_with("learned: 8 of 8 runs"),
        "{}",
        message(&app)
    );
    let pr = app.learn.progress.as_ref().unwrap();
    assert_eq!((pr.total, pr.done, pr.failed), (8, 8, 0));
    assert_eq!(pr.scores.len(), 8);
    let r = app.session.results.clone().unwrap();
    assert_eq!(r.runs, (8, 8));
    assert!(!r.dag.is_empty());
    // What replay computes from the same session (the stages before the fit).
    let opts = RunOptions::default();
    let again = compute::compute_all(&app.session, dir.path(), &opts, None, None).unwrap();
    assert_eq!(again.results.edge_matrix, r.edge_matrix);
    assert_eq!(again.results.dag, r.dag);
    assert_eq!(again.results.score, r.score);
    assert_eq!(again.results.shd, r.shd);
    // The DAG's score is on EM's completion, not on the placeholders of the gaps.
    let data = &p.prep.data;
    let matrix = r.edge_matrix.clone().unwrap();
    let plain = compute::session_threshold(&app.session, data.names(), &matrix, None)
        .unwrap()
        .thresholded
        .dag;
    let placeholder = bnlab::score::Scorer::new(data, ScoreKind::Bic).total(&plain);
    assert_ne!(r.score, Some(placeholder));
    // ... and the matrix is not the complete-data ensemble's on the placeholders.
    let mut no_em = app.session.clone();
    no_em.missing = Missing::Error;
    let complete = compute::learn_stage(&no_em, data, &opts, None, None, None).unwrap();
    assert_ne!(Some(&complete.matrix), r.edge_matrix.as_ref());

    // The threshold moved: the score is the session's threshold stage with the gaps.
    update(&mut app, Action::Goto(Pane::Edges));
    update(&mut app, Action::Threshold(-20));
    assert_eq!(app.session.edges.threshold, Threshold::Value(0.3));
    let r = app.session.results.clone().unwrap();
    let want = compute::threshold_stage_with(
        &app.session,
        data,
        &p.prep.missing,
        &matrix,
        app.ws.truth.as_ref(),
    )
    .unwrap();
    assert_eq!(r.score, Some(want.score));
    assert_eq!(r.dag.len(), want.dag.edge_count());
    assert!(r.score.unwrap().is_finite());

    // Fit + evaluate: EM CPTs, the confusion matrix with missing evidence, the baselines.
    update(&mut app, Action::Goto(Pane::Confusion));
    update(&mut app, Action::Evaluate);
    drive(&mut app);
    assert!(
        message(&app).starts_with("evaluated: accuracy"),
        "{}",
        message(&app)
    );
    let r = app.session.results.clone().unwrap();
    let em = r.em.as_ref().expect("an EM trace");
    assert_eq!(em.missing_cells, train_gaps);
    assert!(em.iterations >= 1 && em.log_likelihood.len() == em.iterations + 1);
    let c = r.confusion.as_ref().unwrap();
    assert_eq!(c.target, "Starts");
    assert_eq!(c.rows(), 80, "every test row has its target");
    assert_eq!(r.baselines.len(), 2);
    let again = compute::compute_all(&app.session, dir.path(), &opts, None, None).unwrap();
    let a = &again.results;
    assert_eq!(a.dag, r.dag);
    assert_eq!(a.score, r.score);
    assert_eq!(a.parameters, r.parameters);
    assert_eq!(a.em, r.em);
    assert_eq!(a.confusion, r.confusion);
    assert_eq!(a.baselines, r.baselines);
    assert_eq!(a.network, r.network);
    assert_eq!(
        r.parameters.as_ref().unwrap().log_likelihood,
        *em.log_likelihood.last().unwrap()
    );

    // Saved, the session passes `replay --check`.
    update(&mut app, Action::Save);
    let diffs = check(&app.path);
    assert!(diffs.is_empty(), "{diffs:?}");
    // A threshold change after the fit leaves no EM trace of the old DAG behind.
    update(&mut app, Action::Goto(Pane::Edges));
    update(&mut app, Action::Threshold(20));
    assert_eq!(app.session.results.as_ref().unwrap().em, None);
    update(&mut app, Action::Save);
    let diffs = check(&app.path);
    assert!(diffs.is_empty(), "{diffs:?}");
}

#[test]
fn opening_a_data_file_keeps_empty_cells_for_an_em_session_only() {
    let dir = tempfile::tempdir().unwrap();
    let (path, _) = em_fixture(dir.path());
    let csv = dir.path().join("car.csv");
    let read = |missing: Missing| {
        let req = bnlab::tui::jobs::JobRequest::LoadData {
            id: 1,
            path: csv.clone(),
            stored: "car.csv".into(),
            nodes: bnlab::session::load(&path).unwrap().nodes,
            missing,
        };
        run_blocking(req, None)
    };
    // Without EM an empty cell is an error naming its place ...
    let e = read(Missing::Error).unwrap_err();
    assert!(e.to_string().contains("car.csv:"), "{e}");
    // ... with EM the table keeps it, and the session's nodes fit.
    match read(Missing::Em).unwrap() {
        bnlab::tui::action::JobOutput::DataLoaded {
            table,
            nodes,
            missing,
            ..
        } => {
            assert_eq!(table.rows(), 1200);
            let battery = table.column_index("Battery").unwrap();
            assert!((0..1200).any(|r| table.is_missing(r, battery)));
            assert!(nodes.is_empty() && missing.is_empty(), "{missing:?}");
        }
        _ => panic!("not a loaded table"),
    }
    // Through `o` in pane 1 the EM session prepares the re-read file with its gaps.
    let mut app = App::new(bnlab::session::load(&path).unwrap(), path.clone());
    update(&mut app, Action::Open);
    drive(&mut app);
    let before = app.ws.prepared.clone().unwrap();
    update(&mut app, Action::OpenData(csv.clone()));
    drive(&mut app);
    let after = app.ws.prepared.clone().unwrap();
    assert_eq!(after.prep.missing, before.prep.missing);
    assert!(after.prep.missing.iter().flatten().any(|&m| m));
}
