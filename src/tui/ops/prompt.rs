//! Starting a prompt: the text it opens with (the current value, or a default path), and the
//! small queries that text needs; the handlers that accept a typed value live with their pane.

use std::path::{Path, PathBuf};

use crate::prep::spec::{Discretize, NodeKind, NodeSpec, Reduce};
use crate::session::compute;
use crate::session::model::{FoldStructure, SplitMethod};

use super::common::short_number;
use super::common::{error, info};
use crate::tui::action::{PromptEdit, PromptKind};
use crate::tui::app::{App, EvalSettings, Prompt};
use crate::Error;

/// Dimensions of the selected node after its reduction, when the draft keeps the applied
/// reduction (otherwise they are known only after the next preparation).
pub(crate) fn known_dims(app: &App, spec: &NodeSpec) -> Option<usize> {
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

/// The text a prompt starts with: the current value; the crate error when there is none
/// (a discrete node has nothing to discretize: a bad parameter; no node, DAG, fit,
/// predictions or learning settings yet: no data).
#[expect(
    clippy::too_many_lines,
    reason = "not split yet (issue 31 §8): one match arm per prompt kind"
)]
fn prompt_start(app: &App, kind: PromptKind) -> crate::Result<String> {
    let spec = app.node_draft();
    let node_kind = || match spec.as_ref().map(|s| &s.kind) {
        Some(NodeKind::Continuous {
            reduce, discretize, ..
        }) => Ok((reduce.clone(), discretize.clone())),
        Some(NodeKind::Discrete) => Err(Error::bad_param(format!(
            "{} is discrete: nothing to discretize",
            spec.as_ref().map_or("", |s| s.name.as_str())
        ))),
        None => Err(Error::no_data("no node selected (o opens a data file)")),
    };
    let eval = app.eval_settings();
    Ok(match kind {
        PromptKind::Boundaries => {
            let (_, d) = node_kind()?;
            #[expect(
                clippy::expect_used,
                reason = "node_kind() above returns an error when no node is selected"
            )]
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
                return Err(Error::no_data(
                    "no predictions to save: p predicts a CSV first",
                ));
            };
            default_predictions_path(&v.source).display().to_string()
        }
        PromptKind::ExportDot => {
            if app.ws.dag.is_none() {
                return Err(Error::no_data("no DAG yet: learn in pane 2 (Enter)"));
            }
            export_default(app, "dag.dot")
        }
        PromptKind::ExportBif => {
            if app.ws.fitted.is_none() {
                return Err(Error::no_data(no_fit_message(app)));
            }
            export_default(app, "bif")
        }
        // `update` refuses `/` where the focused pane lists no nodes.
        PromptKind::Find => String::new(),
        PromptKind::Reference => {
            if app.ws.dag.is_none() {
                return Err(Error::no_data("no DAG yet: learn in pane 2 (Enter)"));
            }
            super::reference::prompt_text(app)
        }
        PromptKind::SlurmExport | PromptKind::SlurmImport => {
            if app.session.learning.is_none() {
                return Err(Error::no_data(
                    "no learning settings yet: choose them in pane 2",
                ));
            }
            app.base()
                .join(format!("slurm-{}", app.session.name))
                .display()
                .to_string()
        }
    })
}

/// Opens a prompt of `kind` with its current value (or says why there is none).
pub(crate) fn start_prompt(app: &mut App, kind: PromptKind) {
    match prompt_start(app, kind) {
        Ok(text) => app.prompt = Some(Prompt::new(kind, text)),
        Err(m) => error(app, m),
    }
}

/// `DIR/STEM.predictions.csv` next to the predicted file `source` (`.gitignore` lists
/// `*.predictions.csv`, so predictions of a file in `data/` are not untracked files).
pub(crate) fn default_predictions_path(source: &Path) -> PathBuf {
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
pub(crate) fn eval_target(e: &EvalSettings) -> Option<String> {
    e.target
        .clone()
        .or_else(|| e.split.as_ref().map(|s| s.target.clone()))
}

/// The byte offset of character `i` of `s` (its length past the end).
fn byte_at(s: &str, i: usize) -> usize {
    s.char_indices().nth(i).map_or(s.len(), |(b, _)| b)
}

/// Types `c` at the prompt's cursor (at most 400 characters).
pub(crate) fn type_char(app: &mut App, c: char) {
    if let Some(p) = app.prompt.as_mut() {
        p.refused = None;
        if p.text.chars().count() < 400 {
            let at = byte_at(&p.text, p.cursor);
            p.text.insert(at, c);
            p.cursor += 1;
        }
    }
}

/// Deletes the character before the prompt's cursor.
pub(crate) fn backspace(app: &mut App) {
    if let Some(p) = app.prompt.as_mut() {
        p.refused = None;
        if p.cursor > 0 {
            p.cursor -= 1;
            let at = byte_at(&p.text, p.cursor);
            p.text.remove(at);
        }
    }
}

/// Whether `c` ends a word for Ctrl-W: white space, a path separator or a list separator.
fn word_break(c: char) -> bool {
    c.is_whitespace() || matches!(c, '/' | ',' | ';')
}

/// Applies a cursor move, deletion or completion to the open prompt.
pub(crate) fn edit(app: &mut App, e: PromptEdit) {
    let Some(p) = app.prompt.as_mut() else { return };
    p.refused = None;
    let n = p.text.chars().count();
    match e {
        PromptEdit::Left => p.cursor = p.cursor.saturating_sub(1),
        PromptEdit::Right => p.cursor = (p.cursor + 1).min(n),
        PromptEdit::Home => p.cursor = 0,
        PromptEdit::End => p.cursor = n,
        PromptEdit::Delete => {
            if p.cursor < n {
                let at = byte_at(&p.text, p.cursor);
                p.text.remove(at);
            }
        }
        PromptEdit::KillStart => {
            let at = byte_at(&p.text, p.cursor);
            p.text.replace_range(..at, "");
            p.cursor = 0;
        }
        PromptEdit::KillWord => {
            let before: Vec<char> = p.text.chars().take(p.cursor).collect();
            // Separators right before the cursor go with the word before them.
            let mut i = before.len();
            while i > 0 && word_break(before[i - 1]) {
                i -= 1;
            }
            while i > 0 && !word_break(before[i - 1]) {
                i -= 1;
            }
            let (from, to) = (byte_at(&p.text, i), byte_at(&p.text, p.cursor));
            p.text.replace_range(from..to, "");
            p.cursor = i;
        }
        PromptEdit::Complete => complete(app),
    }
}

/// Tab: completes the path before the cursor to the longest prefix its directory's entries
/// share (a directory gets a trailing `/`); with several matches the status line lists them.
/// Relative paths are relative to the working directory, as the prompts read them.
fn complete(app: &mut App) {
    let Some(p) = app.prompt.as_ref() else { return };
    if !p.kind.is_path() {
        return info(app, "Tab completes paths only in prompts for a file");
    }
    let at = byte_at(&p.text, p.cursor);
    let typed = p.text[..at].to_string();
    let (dir_part, prefix) = match typed.rfind('/') {
        Some(i) => (typed[..=i].to_string(), typed[i + 1..].to_string()),
        None => (String::new(), typed.clone()),
    };
    let dir = if dir_part.is_empty() {
        PathBuf::from(".")
    } else if let Some(rest) = dir_part.strip_prefix("~/") {
        std::env::var_os("HOME")
            .map_or_else(|| PathBuf::from(&dir_part), |h| Path::new(&h).join(rest))
    } else {
        PathBuf::from(&dir_part)
    };
    let Ok(entries) = std::fs::read_dir(&dir) else {
        return error(
            app,
            format!("cannot complete: cannot read {}", dir.display()),
        );
    };
    let mut matches: Vec<(String, bool)> = entries
        .flatten()
        .filter_map(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            let hidden = name.starts_with('.') && !prefix.starts_with('.');
            (name.starts_with(&prefix) && !hidden).then(|| {
                let is_dir = e.path().is_dir();
                (name, is_dir)
            })
        })
        .collect();
    matches.sort();
    let Some(first) = matches.first() else {
        return error(
            app,
            format!("no file in {} starts with '{prefix}'", dir.display()),
        );
    };
    let mut common = first.0.clone();
    for (m, _) in &matches[1..] {
        let keep = common
            .chars()
            .zip(m.chars())
            .take_while(|(a, b)| a == b)
            .count();
        common = common.chars().take(keep).collect();
    }
    if matches.len() == 1 && first.1 {
        common.push('/');
    }
    let listed = (matches.len() > 1).then(|| {
        let names: Vec<String> = matches
            .iter()
            .map(|(m, d)| if *d { format!("{m}/") } else { m.clone() })
            .collect();
        format!("{} matches: {}", names.len(), names.join("  "))
    });
    #[expect(
        clippy::expect_used,
        reason = "`complete` returns at its top when no prompt is open, and nothing since closes it"
    )]
    let p = app.prompt.as_mut().expect("checked");
    let insert = &common[prefix.len()..];
    p.text.insert_str(at, insert);
    p.cursor += insert.chars().count();
    if let Some(m) = listed {
        info(app, m);
    }
}

/// Why `b` cannot export: nothing fitted, or (when pane 5 shows an evaluation stored with
/// the session) the session keeps the evaluation but not the fitted parameters.
pub(crate) fn no_fit_message(app: &App) -> String {
    let stored = app
        .session
        .results
        .as_ref()
        .is_some_and(|r| r.confusion.is_some());
    if stored {
        "the evaluation in pane 5 was stored with the session, its fitted parameters are not: \
         e in pane 5 refits them (the same numbers), then b exports"
            .into()
    } else {
        "no fitted network: press e in pane 5 first".into()
    }
}
