//! Issue 31 §5: a value typed into a prompt, the threshold entry or the Learn pane's form
//! and refused by a parameter check (`Error::Param`) is shown at its field: the field's
//! name, the value and what it takes, with the cursor or the selection kept on it.

use super::*;

/// The refusal recorded by the open prompt.
fn refused(app: &App) -> bnlab::ParamError {
    app.prompt
        .as_ref()
        .and_then(|p| p.refused.clone())
        .unwrap_or_else(|| panic!("no refused field: {:?}", app.message))
}

#[test]
fn a_refused_prompt_value_is_shown_at_its_field_with_the_cursor_on_it() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = opened_2d(dir.path());
    select(&mut app, "pos");
    type_prompt(&mut app, PromptKind::PcaVariance, "150");
    let r = refused(&app);
    assert_eq!(
        r,
        bnlab::ParamError::new(
            "",
            "PCA variance",
            "'150'",
            "a share in (0, 1] or a percentage in (1, 100]"
        )
    );
    let p = app.prompt.as_ref().unwrap();
    assert_eq!(
        (p.text.as_str(), p.cursor),
        ("150", 0),
        "the cursor is on the value"
    );
    let (screen, _) = render(&app, 140, 30);
    assert!(
        screen.contains(
            "[PCA variance '150': expected a share in (0, 1] or a percentage in (1, 100]] 150"
        ),
        "{screen}"
    );
    // Typing clears the refusal; a good value is taken and closes the prompt.
    update(&mut app, Action::PromptChar('x'));
    assert!(app.prompt.as_ref().unwrap().refused.is_none());
    type_prompt(&mut app, PromptKind::PcaVariance, "0.9");
    assert!(app.prompt.is_none(), "{:?}", app.message);
    // The seed prompt: the value is found in the text, after the spaces typed before it.
    type_prompt(&mut app, PromptKind::Seed, "  x1");
    let r = refused(&app);
    assert_eq!((r.param.as_str(), r.value.as_str()), ("seed", "'x1'"));
    assert_eq!(app.prompt.as_ref().unwrap().cursor, 2);
}

#[test]
fn a_refused_threshold_keeps_the_entry_open_on_its_text() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = learned(dir.path(), false);
    update(&mut app, Action::Goto(Pane::Edges));
    let before = app.session.edges.threshold;
    update(&mut app, Action::StartEntry);
    for c in "150".chars() {
        update(&mut app, Action::EntryChar(c));
    }
    update(&mut app, Action::EntryCommit);
    assert_eq!(app.session.edges.threshold, before, "nothing changed");
    assert_eq!(app.edges.entry.as_deref(), Some("150"));
    let r = app.edges.refused.clone().expect("the refused field");
    assert_eq!((r.param.as_str(), r.value.as_str()), ("threshold", "150"));
    let (screen, _) = render(&app, 120, 40);
    assert!(screen.contains("threshold 150: expected"), "{screen}");
    // Fixing the text clears it and sets the threshold.
    update(&mut app, Action::EntryBackspace);
    assert!(app.edges.refused.is_none());
    update(&mut app, Action::EntryCommit);
    assert_eq!(app.edges.entry, None);
    assert_eq!(
        app.session.edges.threshold,
        bnlab::session::model::Threshold::Value(0.15)
    );
}

#[test]
fn a_refused_run_setting_selects_its_field_in_the_learn_pane() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = opened(dir.path(), false);
    update(&mut app, Action::Goto(Pane::Learn));
    let mut l = app.learning_draft();
    l.runs.bootstrap = Some(0);
    app.learn.draft = Some(l);
    app.learn.field = 0;
    update(&mut app, Action::Apply);
    assert!(app.pending.is_empty(), "nothing learns");
    let bootstrap = bnlab::tui::app::LearnField::ALL
        .iter()
        .position(|f| f.label() == "bootstrap")
        .unwrap();
    assert_eq!(app.learn.field, bootstrap, "{:?}", app.message);
    let m = app.message.clone().unwrap();
    assert_eq!(m.0, bnlab::tui::app::Level::Error);
    assert!(
        m.1.contains("bootstrap 0: expected at least 1 resample"),
        "{}",
        m.1
    );
}

/// Issue 31 §5: the Nodes pane's typed values (boundaries, PCA variance and components) are
/// refused by the library's parsers and the node spec's check as parameter errors, so the
/// prompt stays open on the text, names the field (the dimension for boundaries) and puts
/// the cursor on the refused token.
#[test]
fn refused_boundaries_and_pca_values_point_at_their_field_and_token() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = opened_2d(dir.path());
    select(&mut app, "pos");
    let cursor = |app: &App| app.prompt.as_ref().map(|p| (p.text.clone(), p.cursor));
    // A token that is not a number: its dimension, the token, the cursor on it.
    type_prompt(&mut app, PromptKind::Boundaries, "1, 2; 3, zz");
    let r = refused(&app);
    assert_eq!(
        (r.param.as_str(), r.value.as_str(), r.expected.as_str()),
        (
            "boundaries of dimension 2 (counting from 1)",
            "'zz'",
            "a finite number"
        )
    );
    assert_eq!(cursor(&app), Some(("1, 2; 3, zz".into(), 9)));
    assert!(app.nodes.draft.is_none(), "nothing changed");
    let (screen, _) = render(&app, 140, 30);
    assert!(
        screen.contains(
            "[boundaries of dimension 2 (counting from 1) 'zz': expected a finite number]"
        ),
        "{screen}"
    );
    // Decreasing boundaries: the node spec's check names the node and the dimension.
    type_prompt(&mut app, PromptKind::Boundaries, "1, 2; 5, 4");
    let r = refused(&app);
    assert_eq!(r.owner, "node 'pos'");
    assert_eq!(r.param, "boundaries of dimension 2 (counting from 1)");
    assert_eq!(r.expected, "strictly increasing numbers");
    // Too many lists for the node's dimensions.
    type_prompt(&mut app, PromptKind::Boundaries, "1; 2; 3");
    let r = refused(&app);
    assert_eq!(r.param, "boundaries");
    assert!(r.expected.contains("pos has 2 dimensions"), "{r:?}");
    // Empty text.
    type_prompt(&mut app, PromptKind::Boundaries, "");
    assert_eq!(refused(&app).param, "boundaries");
    // PCA components: not a whole number.
    type_prompt(&mut app, PromptKind::PcaComponents, "2.5");
    let r = refused(&app);
    assert_eq!(
        r,
        bnlab::ParamError::new("", "PCA components", "'2.5'", "a whole number >= 1")
    );
    assert_eq!(cursor(&app), Some(("2.5".into(), 0)));
    type_prompt(&mut app, PromptKind::PcaComponents, "0");
    assert_eq!(refused(&app).param, "PCA components");
    // Good values are taken and close the prompt.
    type_prompt(&mut app, PromptKind::Boundaries, "2, 6; 4");
    assert!(app.prompt.is_none(), "{:?}", app.message);
    type_prompt(&mut app, PromptKind::PcaComponents, "1");
    assert!(app.prompt.is_none(), "{:?}", app.message);
}

#[test]
fn a_threshold_that_is_not_a_number_keeps_the_entry_open_on_its_field() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = learned(dir.path(), false);
    update(&mut app, Action::Goto(Pane::Edges));
    let before = app.session.edges.threshold;
    update(&mut app, Action::StartEntry);
    for c in "0.x".chars() {
        update(&mut app, Action::EntryChar(c));
    }
    update(&mut app, Action::EntryCommit);
    assert_eq!(app.session.edges.threshold, before, "nothing changed");
    assert_eq!(app.edges.entry.as_deref(), Some("0.x"));
    let r = app.edges.refused.clone().expect("the refused field");
    assert_eq!((r.param.as_str(), r.value.as_str()), ("threshold", "'0.x'"));
    // Fixing the text clears it and sets the threshold.
    update(&mut app, Action::EntryBackspace);
    assert!(app.edges.refused.is_none());
    update(&mut app, Action::EntryChar('4'));
    update(&mut app, Action::EntryCommit);
    assert_eq!(app.edges.entry, None);
    assert_eq!(
        app.session.edges.threshold,
        bnlab::session::model::Threshold::Value(0.4)
    );
}
