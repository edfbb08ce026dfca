//! Pane 5 with cross-validation: the split's method, size and fold structure edited through
//! the update loop, the folds run by the fit job, the pane's per-fold lines, and the saved
//! session replaying with `--check`.

use super::*;
use bnlab::session::model::{fold_mean_sd, FoldStructure};

fn app_split(app: &App) -> Split {
    app.eval_settings().split.unwrap()
}

fn field(f: EvalField) -> usize {
    EvalField::ALL.iter().position(|x| *x == f).unwrap()
}

#[test]
fn a_k_fold_split_edited_in_pane_5_cross_validates_saves_and_replays() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = learned(dir.path(), false);
    update(&mut app, Action::Goto(Pane::Confusion));
    // Typed on the method field: the test prompt, starting from the current split.
    app.confusion.field = field(EvalField::Method);
    update(&mut app, Action::TypeField);
    assert_eq!(app.prompt.as_ref().unwrap().kind, PromptKind::TestRows);
    assert_eq!(app.prompt.as_ref().unwrap().text, "40");
    update(&mut app, Action::Escape);
    type_prompt(&mut app, PromptKind::TestRows, "4-fold");
    assert_eq!(app_split(&app).method, SplitMethod::KFold(4));
    // The size steps by one fold, never below 2; the structure toggles.
    app.confusion.field = field(EvalField::TestRows);
    update(&mut app, Action::More);
    assert_eq!(app_split(&app).method, SplitMethod::KFold(5));
    for _ in 0..6 {
        update(&mut app, Action::Less);
    }
    assert_eq!(app_split(&app).method, SplitMethod::KFold(2));
    update(&mut app, Action::More);
    update(&mut app, Action::More);
    assert_eq!(app_split(&app).method, SplitMethod::KFold(4));
    app.confusion.field = field(EvalField::Structure);
    update(&mut app, Action::More);
    assert_eq!(app_split(&app).structure, FoldStructure::Fixed);
    update(&mut app, Action::More);
    assert_eq!(app_split(&app).structure, FoldStructure::Relearn);
    // The method cycles per state -> share -> k-fold -> test file.
    app.confusion.field = field(EvalField::Method);
    update(&mut app, Action::More);
    assert!(matches!(app_split(&app).method, SplitMethod::TestFile(ref p) if p.is_empty()));
    update(&mut app, Action::Less);
    update(&mut app, Action::Less);
    assert_eq!(app_split(&app).method, SplitMethod::Fraction(0.2));
    update(&mut app, Action::More);
    assert_eq!(app_split(&app).method, SplitMethod::KFold(10));
    type_prompt(&mut app, PromptKind::TestRows, "4 folds");
    type_prompt(&mut app, PromptKind::TestRows, "3-fold fixd");
    assert!(
        message(&app).contains("expected a test split"),
        "{}",
        message(&app)
    );
    update(&mut app, Action::Escape);
    assert_eq!(app_split(&app), Split::k_fold("Starts", 4));
    // Applying a new split prepares again on every row: learning is needed first.
    update(&mut app, Action::Evaluate);
    assert_eq!(
        last_command(&app),
        &Command::SetSplit(Some(Split::k_fold("Starts", 4)))
    );
    drive(&mut app);
    assert_eq!(app.session.results.as_ref().unwrap().rows, (1200, 0));
    update(&mut app, Action::Goto(Pane::Learn));
    update(&mut app, Action::Apply);
    drive(&mut app);
    update(&mut app, Action::Goto(Pane::Confusion));
    update(&mut app, Action::Cancel);
    assert_eq!(message(&app), "nothing to cancel");
    update(&mut app, Action::Evaluate);
    assert!(
        message(&app).contains("cross-validating over 4 folds"),
        "{}",
        message(&app)
    );
    drive(&mut app);
    let r = app.session.results.clone().unwrap();
    let cv = r.cv.clone().expect("per-fold scores");
    assert_eq!(cv.folds.len(), 4);
    let c = r.confusion.clone().unwrap();
    // The pooled matrix holds every row once; its diagonal is the folds' correct rows.
    assert_eq!(c.rows(), 1200);
    assert_eq!(cv.folds.iter().map(|f| f.rows).sum::<u64>(), 1200);
    let diagonal: u64 = (0..c.states.len()).map(|i| c.counts[i][i]).sum();
    assert_eq!(cv.folds.iter().map(|f| f.correct).sum::<u64>(), diagonal);
    assert_eq!(r.baselines.len(), 2);
    for (b, bf) in r.baselines.iter().zip(&cv.baselines) {
        assert_eq!(b.algo, bf.algo);
        assert_eq!(b.confusion.rows(), 1200);
        let d: u64 = (0..2).map(|i| b.confusion.counts[i][i]).sum();
        assert_eq!(bf.folds.iter().map(|f| f.correct).sum::<u64>(), d);
    }
    let (mean, sd) = fold_mean_sd(&cv.folds);
    assert!(message(&app).contains(&format!("{:.1}% ± {:.1}", 100.0 * mean, 100.0 * sd)));
    // The same as replay computes from the settings.
    let again = compute::compute_all(&app.session, dir.path(), &RunOptions::default(), None, None)
        .unwrap()
        .results;
    assert_eq!(again.cv, r.cv);
    assert_eq!(again.confusion.unwrap().counts, c.counts);
    // The pane at 80x24: per-fold accuracies, mean ± sd with the baselines.
    let (screen, _) = render(&app, 80, 24);
    let per_fold: Vec<String> = cv
        .folds
        .iter()
        .map(|f| format!("{:.1}", 100.0 * f.accuracy()))
        .collect();
    assert!(screen.contains(&per_fold.join(" ")), "{screen}");
    assert!(screen.contains("4 folds pooled"), "{screen}");
    let (nb, _) = fold_mean_sd(&cv.baselines[0].folds);
    assert!(
        screen.contains(&format!("nb {:.1}% ±", 100.0 * nb)),
        "{screen}"
    );
    assert!(
        screen.contains("k-fold") && screen.contains("relearn"),
        "{screen}"
    );
    // Saved, the session replays with --check; a changed fold score fails it.
    update(&mut app, Action::Save);
    let out = common::bnlab()
        .args(["replay", "--check"])
        .arg(&app.path)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    let text = std::fs::read_to_string(&app.path).unwrap();
    assert!(text.contains("method: KFold(4)"), "{text}");
    let f0 = cv.folds[0];
    let was = format!(
        "(rows: {}, correct: {}, arcs: {})",
        f0.rows, f0.correct, f0.arcs
    );
    assert!(text.contains(&was), "{text}");
    let bad = text.replacen(
        &was,
        &format!(
            "(rows: {}, correct: {}, arcs: {})",
            f0.rows,
            f0.correct + 1,
            f0.arcs
        ),
        1,
    );
    std::fs::write(&app.path, bad).unwrap();
    let out = common::bnlab()
        .args(["replay", "--check"])
        .arg(&app.path)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(!out.status.success());
    assert!(
        stdout.contains("cross-validation network, fold 1: stored"),
        "{stdout}"
    );
}

#[test]
fn a_fixed_structure_cross_validation_is_cancelled_by_x() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = learned(dir.path(), false);
    update(&mut app, Action::Goto(Pane::Confusion));
    type_prompt(&mut app, PromptKind::TestRows, "3-fold fixed");
    update(&mut app, Action::Evaluate);
    drive(&mut app);
    update(&mut app, Action::Goto(Pane::Learn));
    update(&mut app, Action::Apply);
    drive(&mut app);
    update(&mut app, Action::Goto(Pane::Confusion));
    update(&mut app, Action::Evaluate);
    assert!(message(&app).contains("the session's DAG in every fold"));
    // x sets the job's flag; the job then stops before its first fold.
    update(&mut app, Action::Cancel);
    assert!(message(&app).starts_with("cancelling the cross-validation"));
    drive(&mut app);
    assert!(
        message(&app).contains("cross-validation cancelled"),
        "{}",
        message(&app)
    );
    assert!(app.session.results.as_ref().unwrap().cv.is_none());
    // Again without cancelling: every fold keeps the session's DAG.
    update(&mut app, Action::Evaluate);
    drive(&mut app);
    let r = app.session.results.as_ref().unwrap();
    let arcs = r.dag.len();
    let cv = r.cv.as_ref().unwrap();
    assert!(cv.folds.iter().all(|f| f.arcs == arcs), "{cv:?}");
    assert_eq!(r.confusion.as_ref().unwrap().rows(), 1200);
}
