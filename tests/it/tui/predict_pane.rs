//! Pane 5's `p`: predicting a CSV of new rows with the session's model from the TUI, through
//! the update loop, compared with `bnlab predict` on the saved session.

use super::*;

/// Writes `new.csv` in `dir`: the first 60 data rows of the fixture's `car.csv` with the
/// `Fuel` cell emptied in every third row and every feature emptied in row 5 (the prior).
/// Returns the path and the number of rows with a missing cell.
fn new_rows(dir: &Path) -> (PathBuf, usize) {
    let text = std::fs::read_to_string(dir.join("car.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let fuel = header.iter().position(|h| *h == "Fuel").unwrap();
    let starts = header.iter().position(|h| *h == "Starts").unwrap();
    let mut out = header.join(",") + "\n";
    let mut gaps = 0;
    for (i, l) in lines.take(60).enumerate() {
        let mut cells: Vec<String> = l.split(',').map(str::to_string).collect();
        if i == 5 {
            for (j, c) in cells.iter_mut().enumerate() {
                if j != starts {
                    c.clear();
                }
            }
            gaps += 1;
        } else if i % 3 == 0 {
            cells[fuel].clear();
            gaps += 1;
        }
        out.push_str(&cells.join(","));
        out.push('\n');
    }
    let path = dir.join("new.csv");
    std::fs::write(&path, out).unwrap();
    (path, gaps)
}

#[test]
fn p_predicts_new_rows_like_bnlab_predict_and_w_saves_them() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = learned(dir.path(), true);
    update(&mut app, Action::Goto(Pane::Confusion));
    update(&mut app, Action::Evaluate);
    drive(&mut app);
    let (new, gaps) = new_rows(dir.path());

    // A file that does not exist keeps the prompt open with the reason.
    update(&mut app, Action::Predict);
    let p = app.prompt.as_ref().expect("p asks for a file");
    assert_eq!(p.kind, PromptKind::PredictData);
    assert!(
        p.text.ends_with("car.csv"),
        "starts at the session's data: {}",
        p.text
    );
    app.prompt.as_mut().unwrap().text = dir.path().join("nope.csv").display().to_string();
    update(&mut app, Action::PromptCommit);
    assert!(app.prompt.is_some());
    assert!(message(&app).contains("no such file"), "{}", message(&app));

    app.prompt.as_mut().unwrap().text = new.display().to_string();
    update(&mut app, Action::PromptCommit);
    assert!(app.prompt.is_none());
    drive(&mut app);
    let v = app.confusion.prediction.clone().expect("predictions shown");
    assert!(
        message(&app).contains("predicted 60 rows"),
        "{}",
        message(&app)
    );
    let p = &v.prediction;
    assert_eq!(p.target, "Starts");
    assert_eq!(p.posteriors.len(), 60);
    assert_eq!(p.rows_with_gaps, gaps);
    assert_eq!(p.lines[0], 2, "file lines count the header");

    // The same predictions as `bnlab predict` on the saved session, byte for byte.
    update(&mut app, Action::Save);
    let cli_out = dir.path().join("cli.csv");
    let o = common::bnlab()
        .args(["predict", "--session"])
        .arg(&app.path)
        .arg("--data")
        .arg(&new)
        .arg("-o")
        .arg(&cli_out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    update(&mut app, Action::SavePredictions);
    let p = app.prompt.as_ref().expect("w asks for a path");
    assert_eq!(p.kind, PromptKind::PredictSave);
    assert_eq!(
        PathBuf::from(&p.text),
        dir.path().join("new.predictions.csv"),
        "defaults next to the predicted file"
    );
    // Not over the rows predicted from, nor over the session's data (the key monkey of
    // issue 29 once saved predictions over its data file).
    let text = p.text.clone();
    for own in [new.clone(), dir.path().join("car.csv")] {
        let before = std::fs::read(&own).unwrap();
        app.prompt.as_mut().unwrap().text = own.display().to_string();
        update(&mut app, Action::PromptCommit);
        assert!(app.prompt.is_some());
        assert!(message(&app).contains("one of the session's own files"));
        assert_eq!(std::fs::read(&own).unwrap(), before);
    }
    app.prompt.as_mut().unwrap().text = text;
    update(&mut app, Action::PromptCommit);
    let saved = std::fs::read(dir.path().join("new.predictions.csv")).unwrap();
    assert_eq!(saved, std::fs::read(&cli_out).unwrap());
    assert!(message(&app).contains("60 predictions saved"));

    // Each row's posterior is a distribution and the prediction is its most probable state.
    let p = app
        .confusion
        .prediction
        .as_ref()
        .unwrap()
        .prediction
        .clone();
    for (r, post) in p.posteriors.iter().enumerate() {
        assert!((post.iter().sum::<f64>() - 1.0).abs() < 1e-9);
        let best = post.iter().cloned().fold(f64::MIN, f64::max);
        assert_eq!(post[p.predicted[r]], best);
    }

    app.message = None;
    let mut settings = insta::Settings::clone_current();
    settings.set_snapshot_path("../../snapshots");
    settings.set_prepend_module_to_snapshot(false);
    settings.bind(|| {
        let (s, _) = render(&app, 80, 24);
        insta::assert_snapshot!("tui_Predictions_80x24", s);
    });

    // The cursor keys scroll the rows, the drawing follows, Esc goes back.
    update(&mut app, Action::PageDown);
    update(&mut app, Action::Down);
    assert_eq!(app.confusion.prediction.as_ref().unwrap().scroll, 11);
    for _ in 0..100 {
        update(&mut app, Action::PageDown);
    }
    assert_eq!(app.confusion.prediction.as_ref().unwrap().scroll, 59);
    update(&mut app, Action::PageUp);
    update(&mut app, Action::PageUp);
    update(&mut app, Action::PageUp);
    update(&mut app, Action::PageUp);
    update(&mut app, Action::PageUp);
    update(&mut app, Action::Up);
    assert_eq!(app.confusion.prediction.as_ref().unwrap().scroll, 8);
    app.message = None;
    let (screen, _) = render(&app, 80, 24);
    assert!(
        screen.contains("Predictions of Starts for new.csv (rows 9-"),
        "{screen}"
    );
    let first_row = format!(
        "{:>6} ",
        app.confusion.prediction.as_ref().unwrap().prediction.lines[8]
    );
    assert!(screen.lines().any(|l| l.contains(&first_row)), "{screen}");
    update(&mut app, Action::Escape);
    assert!(app.confusion.prediction.is_none());
    let (screen, _) = render(&app, 80, 24);
    assert!(screen.contains("overall accuracy"), "{screen}");
    // The next p starts from the file predicted last.
    update(&mut app, Action::Predict);
    assert_eq!(PathBuf::from(&app.prompt.as_ref().unwrap().text), new);
}

#[test]
fn p_before_learning_and_w_before_predicting_say_what_to_do() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = opened(dir.path(), false);
    update(&mut app, Action::Goto(Pane::Confusion));
    update(&mut app, Action::SavePredictions);
    assert!(app.prompt.is_none());
    assert!(
        message(&app).contains("p predicts a CSV first"),
        "{}",
        message(&app)
    );
    update(&mut app, Action::Predict);
    update(&mut app, Action::PromptCommit);
    assert!(
        message(&app).contains("learn in pane 2"),
        "{}",
        message(&app)
    );
    assert!(app.pending.is_empty());
}

#[test]
fn an_unknown_label_in_the_new_rows_is_an_error_naming_the_cell() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = learned(dir.path(), false);
    update(&mut app, Action::Goto(Pane::Confusion));
    let (new, _) = new_rows(dir.path());
    let text = std::fs::read_to_string(&new).unwrap();
    let header = text.lines().next().unwrap();
    let fuel = header.split(',').position(|h| h == "Fuel").unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let mut cells: Vec<&str> = lines[2].split(',').collect();
    cells[fuel] = "kerosene";
    lines[2] = cells.join(",");
    std::fs::write(&new, lines.join("\n") + "\n").unwrap();
    update(&mut app, Action::Predict);
    app.prompt.as_mut().unwrap().text = new.display().to_string();
    update(&mut app, Action::PromptCommit);
    drive(&mut app);
    assert!(app.confusion.prediction.is_none());
    let m = message(&app);
    assert!(m.contains("kerosene") && m.contains("Fuel"), "{m}");
    assert!(m.contains("line 3") || m.contains(":3"), "{m}");
}

/// Switching the Learn pane to a learner that takes no roots (or no restarts) drops those
/// settings, so Enter learns instead of being refused.
#[test]
fn a_learner_without_roots_drops_the_roots_setting() {
    use bnlab::tui::app::LearnField;
    let dir = tempfile::tempdir().unwrap();
    let mut app = opened(dir.path(), false);
    update(&mut app, Action::Goto(Pane::Learn));
    let field = |f: LearnField| LearnField::ALL.iter().position(|x| *x == f).unwrap();
    // gs-mwst from every root, 3 restarts.
    app.learn.field = field(LearnField::Algo);
    while app.learning_draft().runs.algo.name() != "gs-mwst" {
        update(&mut app, Action::More);
    }
    app.learn.field = field(LearnField::Roots);
    if app.learning_draft().runs.roots == Roots::Default {
        update(&mut app, Action::More);
    }
    app.learn.field = field(LearnField::Restarts);
    update(&mut app, Action::More);
    update(&mut app, Action::More);
    let l = app.learning_draft();
    assert_eq!((l.runs.roots.clone(), l.runs.restarts), (Roots::All, 3));
    // pc takes neither.
    app.learn.field = field(LearnField::Algo);
    while app.learning_draft().runs.algo.name() != "pc" {
        update(&mut app, Action::More);
    }
    let l = app.learning_draft();
    assert_eq!((l.runs.roots, l.runs.restarts), (Roots::Default, 1));
    update(&mut app, Action::Apply);
    assert!(!message(&app).contains("applies to"), "{}", message(&app));
    assert!(
        app.pending
            .iter()
            .any(|r| r.kind() == bnlab::tui::action::JobKind::Learn),
        "{}",
        message(&app)
    );
}
