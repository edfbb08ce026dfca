//! Starting a prompt: the text it opens with (the current value, or a default path), and the
//! small queries that text needs; the handlers that accept a typed value live with their pane.

use std::path::{Path, PathBuf};

use crate::prep::spec::{Discretize, NodeKind, NodeSpec, Reduce};
use crate::session::compute;
use crate::session::model::{FoldStructure, SplitMethod};

use super::common::error;
use crate::tui::action::PromptKind;
use crate::tui::app::{App, EvalSettings, Prompt};
use crate::tui::panes::short_number;

/// Dimensions of the selected node after its reduction, when the draft keeps the applied
/// reduction (otherwise they are known only after the next preparation).
pub(super) fn known_dims(app: &App, spec: &NodeSpec) -> Option<usize> {
    let applied = app.session.nodes.iter().find(|n| n.name == spec.name)?;
    let reduce = |s: &NodeSpec| match &s.kind {
        NodeKind::Continuous {
            reduce, columns, ..
        } => Some((reduce.clone(), columns.clone())),
        NodeKind::Discrete => None,
    };
    if reduce(applied) != reduce(spec) {
        return None;
    }
    app.session
        .results
        .as_ref()?
        .nodes
        .iter()
        .find(|r| r.name == spec.name)
        .map(|r| r.dims)
}

/// Boundaries as typed: values by ', ', dimensions by '; '.
fn fmt_boundaries(b: &[Vec<f64>]) -> String {
    b.iter()
        .map(|d| {
            d.iter()
                .map(|&v| short_number(v))
                .collect::<Vec<_>>()
                .join(", ")
        })
        .collect::<Vec<_>>()
        .join("; ")
}

/// The text a prompt starts with: the current value.
fn prompt_start(app: &App, kind: PromptKind) -> Result<String, String> {
    let spec = app.node_draft();
    let node_kind = || match spec.as_ref().map(|s| &s.kind) {
        Some(NodeKind::Continuous {
            reduce, discretize, ..
        }) => Ok((reduce.clone(), discretize.clone())),
        Some(NodeKind::Discrete) => Err(format!(
            "{} is discrete: nothing to discretize",
            spec.as_ref().map_or("", |s| s.name.as_str())
        )),
        None => Err("no node selected (o opens a data file)".to_string()),
    };
    let eval = app.eval_settings();
    Ok(match kind {
        PromptKind::Boundaries => {
            let (_, d) = node_kind()?;
            let spec = spec.as_ref().expect("checked");
            match d {
                Some(Discretize::Manual { boundaries }) => fmt_boundaries(&boundaries),
                _ if known_dims(app, spec).is_some() => app
                    .ws
                    .view(&spec.name)
                    .and_then(|v| v.grid.as_deref())
                    .map(fmt_boundaries)
                    .unwrap_or_default(),
                _ => String::new(),
            }
        }
        PromptKind::PcaVariance => match node_kind()?.0 {
            Some(Reduce::Pca {
                variance: Some(v), ..
            }) => short_number(v),
            _ => "0.9".into(),
        },
        PromptKind::PcaComponents => match node_kind()?.0 {
            Some(Reduce::Pca {
                components: Some(c),
                ..
            }) => c.to_string(),
            _ => "2".into(),
        },
        PromptKind::DataPath => {
            if app.session.data.path.is_empty() {
                String::new()
            } else {
                compute::resolve(&app.base(), &app.session.data.path)
                    .display()
                    .to_string()
            }
        }
        PromptKind::Target => eval_target(&eval).unwrap_or_default(),
        PromptKind::SplitBy => eval
            .split
            .as_ref()
            .map_or("none".into(), |s| s.target.clone()),
        PromptKind::TestRows => match eval.split.as_ref() {
            None => "0".into(),
            Some(s) => match &s.method {
                // The path as typed: relative to the working directory.
                SplitMethod::TestFile(p) if !p.is_empty() => {
                    format!("file {}", compute::resolve(&app.base(), p).display())
                }
                SplitMethod::TestFile(_) => "file ".into(),
                m if s.structure == FoldStructure::Fixed => format!("{m} fixed"),
                m => m.to_string(),
            },
        },
        PromptKind::Seed => eval.seed.to_string(),
        PromptKind::PredictData => app
            .confusion
            .predict_path
            .clone()
            .or_else(|| {
                (!app.session.data.path.is_empty())
                    .then(|| compute::resolve(&app.base(), &app.session.data.path))
            })
            .map(|p| p.display().to_string())
            .unwrap_or_default(),
        PromptKind::PredictSave => {
            let Some(v) = &app.confusion.prediction else {
                return Err("no predictions to save: p predicts a CSV first".into());
            };
            default_predictions_path(&v.source).display().to_string()
        }
        PromptKind::ExportDot => {
            if app.ws.dag.is_none() {
                return Err("no DAG yet: learn in pane 2 (Enter)".into());
            }
            export_default(app, "dag.dot")
        }
        PromptKind::ExportBif => {
            if app.ws.fitted.is_none() {
                return Err("no fitted network: press e in pane 5 first".into());
            }
            export_default(app, "bif")
        }
        PromptKind::Find => {
            use crate::tui::action::Pane;
            if !matches!(app.pane, Pane::Nodes | Pane::Edges | Pane::Dag) {
                return Err("/ finds a node in the Nodes, Edges and DAG panes".into());
            }
            String::new()
        }
        PromptKind::Reference => {
            if app.ws.dag.is_none() {
                return Err("no DAG yet: learn in pane 2 (Enter)".into());
            }
            super::reference::prompt_text(app)
        }
        PromptKind::SlurmExport | PromptKind::SlurmImport => {
            if app.session.learning.is_none() {
                return Err("no learning settings yet: choose them in pane 2".into());
            }
            app.base()
                .join(format!("slurm-{}", app.session.name))
                .display()
                .to_string()
        }
    })
}

/// Opens a prompt of `kind` with its current value (or says why there is none).
pub(super) fn start_prompt(app: &mut App, kind: PromptKind) {
    match prompt_start(app, kind) {
        Ok(text) => app.prompt = Some(Prompt { kind, text }),
        Err(m) => error(app, m),
    }
}

/// `DIR/STEM.predictions.csv` next to the predicted file `source`.
pub(super) fn default_predictions_path(source: &Path) -> PathBuf {
    let stem = source
        .file_stem()
        .map_or("predictions".into(), |s| s.to_string_lossy().into_owned());
    source.with_file_name(format!("{stem}.predictions.csv"))
}

/// The default path of an export: `NAME.EXT` next to the session file (these names are in
/// `.gitignore`, so exports of a bundled session do not show up as untracked files).
fn export_default(app: &App, ext: &str) -> String {
    app.path
        .with_extension("")
        .with_extension(ext)
        .display()
        .to_string()
}

/// The target the settings evaluate: the model's, else the split's.
pub(super) fn eval_target(e: &EvalSettings) -> Option<String> {
    e.target
        .clone()
        .or_else(|| e.split.as_ref().map(|s| s.target.clone()))
}
