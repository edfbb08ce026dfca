//! The Confusion pane: the evaluation settings (a draft until `e`), fitting and evaluating,
//! and predicting a CSV of new rows with the session's model.

use std::path::PathBuf;

use crate::infer::fit::Prior;
use crate::prep::spec::NodeKind;
use crate::session::commands::Command;
use crate::session::compute;
use crate::session::model::{Model, Split};

use super::common::{command, error, info, register_job, start_prepare, step_index};
use super::prompt::{eval_target, start_prompt};
use crate::tui::action::Action;
use crate::tui::action::{JobKind, PromptKind};
use crate::tui::app::{App, EvalField, EvalSettings};
use crate::tui::jobs::JobRequest;

/// Applies the evaluation draft and queues fitting + evaluation (a changed split or seed
/// prepares the data again first).
pub(super) fn evaluate(app: &mut App) {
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
    let id = register_job(app, JobKind::FitEvaluate, None);
    app.pending.push(JobRequest::FitEvaluate {
        id,
        session: app.session.clone(),
        prepared,
        dag,
    });
    info(app, "fitting and evaluating");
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
            let test = e
                .split
                .as_ref()
                .map_or(DEFAULT_TEST_ROWS, |s| s.test_per_state);
            e.split = options[step_index(i, options.len(), up)]
                .clone()
                .map(|target| Split {
                    target,
                    test_per_state: test,
                });
        }
        EvalField::TestRows => match e.split.as_mut() {
            Some(sp) => {
                sp.test_per_state = if up {
                    sp.test_per_state + 5
                } else {
                    sp.test_per_state.saturating_sub(5).max(1)
                }
            }
            None => {
                error(app, "no test split: choose a node to split by first");
                return;
            }
        },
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
pub(super) fn typed_eval(app: &mut App, kind: PromptKind, text: &str) -> Result<(), String> {
    let mut e = app.eval_settings();
    let names: Vec<String> = app.session.nodes.iter().map(|n| n.name.clone()).collect();
    match kind {
        PromptKind::Target => {
            if !names.iter().any(|n| n == text) {
                return Err(format!("no node '{text}' (nodes: {})", names.join(", ")));
            }
            e.target = Some(text.to_string());
        }
        PromptKind::SplitBy => {
            if text.is_empty() || text == "none" || text == "-" {
                e.split = None;
            } else {
                let disc = discrete_nodes(app);
                if !disc.iter().any(|n| n == text) {
                    return Err(format!(
                        "'{text}' is not a discrete node of the session: a split is stratified by one (discrete nodes: {})",
                        disc.join(", ")
                    ));
                }
                let test = e
                    .split
                    .as_ref()
                    .map_or(DEFAULT_TEST_ROWS, |s| s.test_per_state);
                e.split = Some(Split {
                    target: text.to_string(),
                    test_per_state: test,
                });
            }
        }
        PromptKind::TestRows => {
            let n: usize = text
                .parse()
                .map_err(|_| format!("'{text}' is not a whole number of rows"))?;
            if n == 0 {
                e.split = None;
            } else {
                match e.split.as_mut() {
                    Some(sp) => sp.test_per_state = n,
                    None => return Err("no test split: choose a node to split by first".into()),
                }
            }
        }
        PromptKind::Seed => {
            e.seed = text
                .parse()
                .map_err(|_| format!("'{text}' is not a seed (a whole number >= 0)"))?;
        }
        _ => {}
    }
    set_eval_draft(app, e);
    info(app, "changed: e (or Enter) applies");
    Ok(())
}

/// Handles an action of the Confusion pane.
pub(super) fn confusion_action(app: &mut App, a: &Action) {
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
                EvalField::TestRows => PromptKind::TestRows,
                EvalField::Seed => PromptKind::Seed,
            };
            start_prompt(app, kind);
        }
        Action::Revert => {
            app.confusion.draft = None;
            info(app, "edits dropped");
        }
        _ => {}
    }
}

/// Queues the prediction of the rows of `text` (a CSV path, relative to the working
/// directory) with the session's model: its fitted preparation, DAG and parameters, exactly
/// as `bnlab predict --session` applies them to the saved session.
pub(super) fn start_predict(app: &mut App, text: &str) -> Result<(), String> {
    if text.is_empty() {
        return Err("give the CSV of new rows to predict".into());
    }
    if app.running(JobKind::Predict).is_some() {
        return Err("already predicting".into());
    }
    if app.edge_matrix().is_none() {
        return Err("no learned network yet: learn in pane 2 (Enter), then p here".into());
    }
    if compute::target(&app.session).is_none() {
        return Err("no target to predict: set the target above (t types it)".into());
    }
    let path = PathBuf::from(text);
    if !path.is_file() {
        return Err(format!("{text}: no such file"));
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

/// Writes the shown predictions to `text` (CSV, atomically; `bnlab predict -o`'s format).
pub(super) fn save_predictions(app: &mut App, text: &str) -> Result<(), String> {
    let Some(v) = app.confusion.prediction.as_mut() else {
        return Err("no predictions to save: p predicts a CSV first".into());
    };
    if text.is_empty() {
        return Err("give the file to save the predictions to".into());
    }
    let out = PathBuf::from(text);
    let p = v.prediction.clone();
    crate::io_util::write_atomic(&out, |f| {
        p.write_csv(f).map_err(|e| crate::Error::io(&out, e))
    })
    .map_err(|e| e.to_string())?;
    v.saved = Some(out);
    info(
        app,
        format!("{} predictions saved to {text}", p.posteriors.len()),
    );
    Ok(())
}
