//! The Confusion pane: the evaluation settings (a draft until `e`), fitting and evaluating,
//! and predicting a CSV of new rows with the session's model.

use crate::Error;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use crate::infer::fit::Prior;
use crate::prep::spec::NodeKind;
use crate::session::commands::Command;
use crate::session::compute;
use crate::session::model::{FoldStructure, Model, Split, SplitMethod};

use crate::tui::action::Action;
use crate::tui::action::{JobKind, PromptKind};
use crate::tui::app::{App, EvalField, EvalSettings};
use crate::tui::jobs::JobRequest;
use crate::tui::ops::common::{command, error, info, register_job, start_prepare, step_index};
use crate::tui::ops::data::relative_to;
use crate::tui::ops::prompt::{eval_target, start_prompt};

/// Applies the evaluation draft and queues fitting + evaluation (a changed split or seed
/// prepares the data again first).
pub(crate) fn evaluate(app: &mut App) {
    if app.running(JobKind::FitEvaluate).is_some() {
        error(app, "already fitting: wait for it");
        return;
    }
    if let Some(d) = app.confusion.draft.clone() {
        let mut reprepare = false;
        if d.split != app.session.split {
            if !command(app, Command::SetSplit(d.split.clone())) {
                return;
            }
            reprepare = true;
        }
        if d.seed != app.session.seed {
            if !command(app, Command::SetSeed(d.seed)) {
                return;
            }
            reprepare = true;
        }
        if reprepare {
            // The target change waits for a DAG on the new split.
            set_eval_draft(
                app,
                EvalSettings {
                    target: d.target,
                    split: app.session.split.clone(),
                    seed: app.session.seed,
                },
            );
            app.ws.dag = None;
            app.ws.fitted = None;
            start_prepare(app);
            info(
                app,
                "split / seed changed: preparing again; learn again (pane 2), then e evaluates",
            );
            return;
        }
    }
    let (Some(prepared), Some(dag)) = (app.ws.prepared.clone(), app.ws.dag.clone()) else {
        error(
            app,
            "no DAG on prepared data yet: learn in pane 2 (Enter), then e here",
        );
        return;
    };
    let mut model = app.session.model.clone().unwrap_or(Model {
        prior: Prior::BDeu { ess: 1.0 },
        target: None,
        evidence: Vec::new(),
        stale: false,
    });
    if let Some(d) = &app.confusion.draft {
        model.target = d.target.clone();
    }
    if !command(app, Command::FitParameters(model)) {
        return;
    }
    app.confusion.draft = None;
    if app.session.split.is_some() && compute::target(&app.session).is_some() {
        command(app, Command::Evaluate);
    }
    let cancel = Arc::new(AtomicBool::new(false));
    let id = register_job(app, JobKind::FitEvaluate, Some(cancel.clone()));
    app.pending.push(JobRequest::FitEvaluate {
        id,
        session: app.session.clone(),
        prepared,
        dag,
        table: app.ws.table.clone(),
        cancel,
        threads: app.learn.threads,
    });
    match app
        .session
        .split
        .as_ref()
        .filter(|_| compute::target(&app.session).is_some())
    {
        Some(sp) if sp.folds().is_some() => info(
            app,
            format!(
                "fitting and cross-validating over {} folds ({}): x cancels",
                sp.folds().unwrap_or(0),
                match sp.structure {
                    FoldStructure::Relearn => "each fold learns its structure",
                    FoldStructure::Fixed => "the session's DAG in every fold",
                }
            ),
        ),
        _ => info(app, "fitting and evaluating"),
    }
}

/// The session's discrete nodes (a split is stratified by one).
fn discrete_nodes(app: &App) -> Vec<String> {
    app.session
        .nodes
        .iter()
        .filter(|n| n.kind == NodeKind::Discrete)
        .map(|n| n.name.clone())
        .collect()
}

/// Keeps `e` as the draft unless it equals the applied settings.
fn set_eval_draft(app: &mut App, e: EvalSettings) {
    let applied = EvalSettings {
        target: app.session.model.as_ref().and_then(|m| m.target.clone()),
        split: app.session.split.clone(),
        seed: app.session.seed,
    };
    app.confusion.draft = (e != applied).then_some(e);
}

/// Test rows per state of a new split.
const DEFAULT_TEST_ROWS: usize = 10;

/// The split methods the method field cycles through, each with its default size (a test
/// file keeps the last one typed).
fn method_cycle(current: &SplitMethod, last_file: Option<String>) -> Vec<SplitMethod> {
    let file = match current {
        SplitMethod::TestFile(p) => p.clone(),
        _ => last_file.unwrap_or_default(),
    };
    vec![
        SplitMethod::PerState(DEFAULT_TEST_ROWS),
        SplitMethod::Fraction(0.2),
        SplitMethod::KFold(10),
        SplitMethod::TestFile(file),
    ]
}

/// The index of `m`'s kind in [`method_cycle`].
fn method_index(m: &SplitMethod) -> usize {
    match m {
        SplitMethod::PerState(_) => 0,
        SplitMethod::Fraction(_) => 1,
        SplitMethod::KFold(_) => 2,
        SplitMethod::TestFile(_) => 3,
    }
}

const NO_SPLIT: &str = "no test split: choose a node to split by first";

/// Steps the selected settings field up or down.
fn change_eval(app: &mut App, up: bool) {
    let field = EvalField::ALL[app.confusion.field.min(EvalField::ALL.len() - 1)];
    let mut e = app.eval_settings();
    match field {
        EvalField::Target => {
            let names: Vec<String> = app.session.nodes.iter().map(|n| n.name.clone()).collect();
            if names.is_empty() {
                error(app, "no nodes yet: o in pane 1 opens a data file");
                return;
            }
            let cur = eval_target(&e);
            let i = cur.and_then(|t| names.iter().position(|n| *n == t));
            let next = match i {
                Some(i) => step_index(i, names.len(), up),
                None => 0,
            };
            e.target = Some(names[next].clone());
        }
        EvalField::SplitBy => {
            let mut options: Vec<Option<String>> = vec![None];
            options.extend(discrete_nodes(app).into_iter().map(Some));
            let cur = e.split.as_ref().map(|s| s.target.clone());
            let i = options.iter().position(|o| *o == cur).unwrap_or(0);
            let old = e.split.clone();
            e.split = options[step_index(i, options.len(), up)]
                .clone()
                .map(|target| match old {
                    Some(sp) => Split { target, ..sp },
                    None => Split::per_state(&target, DEFAULT_TEST_ROWS),
                });
        }
        EvalField::Method => {
            let Some(sp) = e.split.as_mut() else {
                error(app, NO_SPLIT);
                return;
            };
            let cycle = method_cycle(&sp.method, app.confusion.test_file.clone());
            let i = step_index(method_index(&sp.method), cycle.len(), up);
            sp.method = cycle[i].clone();
            sp.structure = FoldStructure::Relearn;
            if matches!(&sp.method, SplitMethod::TestFile(p) if p.is_empty()) {
                info(app, "test file: t types its path");
            }
        }
        EvalField::TestRows => {
            let Some(sp) = e.split.as_mut() else {
                error(app, NO_SPLIT);
                return;
            };
            match &mut sp.method {
                SplitMethod::PerState(n) => {
                    *n = if up {
                        *n + 5
                    } else {
                        n.saturating_sub(5).max(1)
                    }
                }
                SplitMethod::Fraction(f) => {
                    // In whole percent steps of 5, so the value stays a round share.
                    let p = (*f * 100.0).round() as i64 + if up { 5 } else { -5 };
                    *f = p.clamp(5, 95) as f64 / 100.0;
                }
                SplitMethod::KFold(k) => {
                    *k = if up {
                        *k + 1
                    } else {
                        k.saturating_sub(1).max(2)
                    }
                }
                SplitMethod::TestFile(_) => {
                    info(app, "t types the test file's path");
                    return;
                }
            }
        }
        EvalField::Structure => {
            let Some(sp) = e.split.as_mut().filter(|sp| sp.folds().is_some()) else {
                error(
                    app,
                    "only a k-fold split has folds to relearn: choose k-fold as the method",
                );
                return;
            };
            sp.structure = match sp.structure {
                FoldStructure::Relearn => FoldStructure::Fixed,
                FoldStructure::Fixed => FoldStructure::Relearn,
            };
        }
        EvalField::Seed => {
            e.seed = if up {
                e.seed.saturating_add(1)
            } else {
                e.seed.saturating_sub(1)
            }
        }
    }
    set_eval_draft(app, e);
}

/// Sets a typed settings field on the draft.
pub(crate) fn typed_eval(app: &mut App, kind: PromptKind, text: &str) -> crate::Result<()> {
    let mut e = app.eval_settings();
    let names: Vec<String> = app.session.nodes.iter().map(|n| n.name.clone()).collect();
    match kind {
        PromptKind::Target => {
            if !names.iter().any(|n| n == text) {
                return Err(Error::bad_param(format!(
                    "no node '{text}' (nodes: {})",
                    names.join(", ")
                )));
            }
            e.target = Some(text.to_string());
        }
        PromptKind::SplitBy => {
            if text.is_empty() || text == "none" || text == "-" {
                e.split = None;
            } else {
                let disc = discrete_nodes(app);
                if !disc.iter().any(|n| n == text) {
                    return Err(Error::bad_param(format!(
                        "'{text}' is not a discrete node of the session: a split is stratified by one (discrete nodes: {})",
                        disc.join(", ")
                    )));
                }
                e.split = Some(match e.split {
                    Some(sp) => Split {
                        target: text.to_string(),
                        ..sp
                    },
                    None => Split::per_state(text, DEFAULT_TEST_ROWS),
                });
            }
        }
        PromptKind::TestRows => {
            if matches!(text, "0" | "none" | "-") {
                e.split = None;
            } else {
                let (mut method, structure) = SplitMethod::parse(text)?;
                if let SplitMethod::TestFile(p) = &method {
                    // Typed relative to the working directory; kept relative to the session.
                    let path = PathBuf::from(p);
                    if !path.is_file() {
                        return Err(no_such_file(&path));
                    }
                    let stored = relative_to(&app.base(), &path);
                    app.confusion.test_file = Some(stored.clone());
                    method = SplitMethod::TestFile(stored);
                }
                let Some(sp) = e.split.as_mut() else {
                    return Err(Error::no_data(NO_SPLIT));
                };
                let split = Split {
                    target: sp.target.clone(),
                    method,
                    structure,
                };
                split.check()?;
                *sp = split;
            }
        }
        PromptKind::Seed => {
            e.seed = text.parse().map_err(|_| {
                Error::param("", "seed", format!("'{text}'"), "a whole number >= 0")
            })?;
        }
        _ => {}
    }
    set_eval_draft(app, e);
    info(app, "changed: e (or Enter) applies");
    Ok(())
}

/// Handles an action of the Confusion pane.
pub(crate) fn confusion_action(app: &mut App, a: &Action) {
    match a {
        Action::Predict => return start_prompt(app, PromptKind::PredictData),
        Action::SavePredictions => return start_prompt(app, PromptKind::PredictSave),
        _ => {}
    }
    // While predictions are shown, the cursor keys scroll their rows.
    if let Some(v) = app.confusion.prediction.as_mut() {
        let last = v.prediction.posteriors.len().saturating_sub(1);
        let scroll = &mut v.scroll;
        match a {
            Action::Up => *scroll = scroll.saturating_sub(1),
            Action::Down => *scroll = (*scroll + 1).min(last),
            Action::PageUp => *scroll = scroll.saturating_sub(10),
            Action::PageDown => *scroll = (*scroll + 10).min(last),
            _ => {}
        }
        if matches!(
            a,
            Action::Up | Action::Down | Action::PageUp | Action::PageDown
        ) {
            return;
        }
    }
    match a {
        Action::Up => app.confusion.field = app.confusion.field.saturating_sub(1),
        Action::Down => {
            app.confusion.field = (app.confusion.field + 1).min(EvalField::ALL.len() - 1)
        }
        Action::More | Action::Right => change_eval(app, true),
        Action::Less | Action::Left => change_eval(app, false),
        Action::TypeField => {
            let kind = match EvalField::ALL[app.confusion.field.min(EvalField::ALL.len() - 1)] {
                EvalField::Target => PromptKind::Target,
                EvalField::SplitBy => PromptKind::SplitBy,
                EvalField::Method | EvalField::TestRows | EvalField::Structure => {
                    PromptKind::TestRows
                }
                EvalField::Seed => PromptKind::Seed,
            };
            start_prompt(app, kind);
        }
        Action::Revert => {
            app.confusion.draft = None;
            info(app, "edits dropped");
        }
        Action::Cancel => match app
            .running(JobKind::FitEvaluate)
            .and_then(|r| r.cancel.clone())
        {
            Some(c) => {
                c.store(true, Ordering::Relaxed);
                info(
                    app,
                    "cancelling the cross-validation after its current stage",
                );
            }
            None => info(app, "nothing to cancel"),
        },
        _ => {}
    }
}

/// Queues the prediction of the rows of `text` (a CSV path, relative to the working
/// directory) with the session's model: its fitted preparation, DAG and parameters, exactly
/// as `bnlab predict --session` applies them to the saved session.
pub(crate) fn start_predict(app: &mut App, text: &str) -> crate::Result<()> {
    if text.is_empty() {
        return Err(Error::bad_param("give the CSV of new rows to predict"));
    }
    if app.running(JobKind::Predict).is_some() {
        return Err(Error::bad_param("already predicting"));
    }
    if app.edge_matrix().is_none() {
        return Err(Error::no_data(
            "no learned network yet: learn in pane 2 (Enter), then p here",
        ));
    }
    if compute::target(&app.session).is_none() {
        return Err(Error::no_data(
            "no target to predict: set the target above (t types it)",
        ));
    }
    let path = PathBuf::from(text);
    if !path.is_file() {
        return Err(no_such_file(&path));
    }
    app.confusion.predict_path = Some(path.clone());
    let id = register_job(app, JobKind::Predict, None);
    app.pending.push(JobRequest::Predict {
        id,
        session: app.session.clone(),
        base: app.base(),
        path,
    });
    info(app, format!("predicting the rows of {text}"));
    Ok(())
}

/// The error of `w` with no predictions shown.
const NO_PREDICTIONS: &str = "no predictions to save: p predicts a CSV first";

/// A typed path that is no file: an I/O error of kind `NotFound` whose message is
/// `PATH: no such file`, as the status line showed it before.
fn no_such_file(path: &std::path::Path) -> Error {
    Error::io(
        path,
        std::io::Error::new(std::io::ErrorKind::NotFound, "no such file"),
    )
}

/// Writes the shown predictions to `text` (CSV, atomically; `bnlab predict -o`'s format).
pub(crate) fn save_predictions(app: &mut App, text: &str) -> crate::Result<()> {
    if app.confusion.prediction.is_none() {
        return Err(Error::no_data(NO_PREDICTIONS));
    }
    if text.is_empty() {
        return Err(Error::bad_param("give the file to save the predictions to"));
    }
    let out = PathBuf::from(text);
    crate::tui::ops::common::refuse_own_files(app, &out)?;
    let Some(v) = app.confusion.prediction.as_mut() else {
        return Err(Error::no_data(NO_PREDICTIONS));
    };
    let p = v.prediction.clone();
    crate::io_util::write_atomic(&out, |f| {
        p.write_csv(f).map_err(|e| crate::Error::io(&out, e))
    })?;
    v.saved = Some(out);
    info(
        app,
        format!("{} predictions saved to {text}", p.posteriors.len()),
    );
    Ok(())
}

/// Esc in the Confusion pane: closes the predictions shown (back to the evaluation), if any.
pub(crate) fn close_predictions(app: &mut App) -> bool {
    if app.confusion.prediction.is_none() {
        return false;
    }
    app.confusion.prediction = None;
    info(app, "back to the evaluation (p predicts again)");
    true
}
