//! The only code that changes the app: `update(&mut App, Action)`.
//!
//! User changes to the session go through [`crate::session::commands::apply`] (so they are
//! checked and logged in the history); heavy work is queued as a [`JobRequest`] in
//! `app.pending` for the event loop to start, and its results come back as
//! [`Action::Job`] messages.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

use crate::ensemble::{threshold_dag_with, Event, Presence, Roots, Subsets};
use crate::infer::fit::Prior;
use crate::learn::Algo;
use crate::prep::spec::{Components, Discretize, NodeKind, NodeSpec, Reduce};
use crate::score::ScoreKind;
use crate::session::commands::{apply, Command};
use crate::session::compute::{self, node_results};
use crate::session::model::{Learning, Model, Results, Split, Threshold};

use super::app::{
    App, EvalField, EvalSettings, LearnField, LearnProgress, Level, Pane, Plot, PredictionView,
    Prompt, PromptKind, Running, WorkerState,
};
use super::jobs::{JobKind, JobMsg, JobOutput, JobRequest};
use super::panes::short_number;
pub use super::action::Action;

/// Restores the offered autosave (a fresh app on it, marked unsaved, its data prepared
/// again), or keeps the session file.
fn recover(app: &mut App, yes: bool) {
    let Some(auto) = app.recover.take() else {
        return;
    };
    if !yes {
        info(
            app,
            format!(
                "kept {}; the autosave stays at {}",
                app.path.display(),
                auto.display()
            ),
        );
        return;
    }
    match crate::session::load(&auto) {
        Ok(session) => {
            let next_id = app.next_id;
            let color = app.color;
            let path = app.path.clone();
            *app = App::new(session, path);
            app.next_id = next_id;
            app.color = color;
            app.dirty = true;
            start_prepare(app);
            info(
                app,
                format!(
                    "restored {}: C-s saves it to {}",
                    auto.display(),
                    app.path.display()
                ),
            );
        }
        Err(e) => error(app, format!("cannot restore the autosave: {e}")),
    }
}

fn info(app: &mut App, m: impl Into<String>) {
    app.message = Some((Level::Info, m.into()));
}

fn error(app: &mut App, m: impl Into<String>) {
    app.message = Some((Level::Error, m.into()));
}

/// Applies a session command; on success marks the session dirty and says what was done.
fn command(app: &mut App, cmd: Command) -> bool {
    let what = cmd.describe();
    match apply(&mut app.session, cmd, &crate::session::now()) {
        Ok(()) => {
            app.dirty = true;
            info(app, what);
            true
        }
        Err(e) => {
            error(app, e.to_string());
            false
        }
    }
}

fn new_id(app: &mut App) -> u64 {
    let id = app.next_id;
    app.next_id += 1;
    id
}

/// Registers a background job of `kind` (with its cancel flag, if it has one) and returns
/// its id; the caller queues the request.
fn register_job(app: &mut App, kind: JobKind, cancel: Option<Arc<AtomicBool>>) -> u64 {
    let id = new_id(app);
    app.running.push(Running { id, kind, cancel });
    id
}

fn start_prepare(app: &mut App) {
    app.running.retain(|r| r.kind != JobKind::Prepare);
    let id = register_job(app, JobKind::Prepare, None);
    app.pending.push(JobRequest::Prepare {
        id,
        session: app.session.clone(),
        base: app.base(),
        table: app.ws.table.clone(),
    });
}

/// Recomputes the DAG from the edge matrix, the threshold and the edits (cheap: the score
/// needs one pass over the families). Without prepared data only the DAG is computed.
fn refresh_threshold(app: &mut App) {
    app.ws.fitted = None;
    let Some(matrix) = app
        .session
        .results
        .as_ref()
        .and_then(|r| r.edge_matrix.clone())
    else {
        app.ws.dag = None;
        return;
    };
    let names = matrix.names.clone();
    let arcs = |v: &[(usize, usize)]| -> Vec<(String, String)> {
        v.iter()
            .map(|&(a, b)| (names[a].clone(), names[b].clone()))
            .collect()
    };
    let outcome = match &app.ws.prepared {
        Some(p) if p.prep.data.names() == names.as_slice() => {
            compute::threshold_stage(&app.session, &p.prep.data, &matrix, app.ws.truth.as_ref())
                .map(|o| (o.threshold, o.dag, o.skipped, Some(o.score), o.shd))
        }
        _ => {
            let t = compute::threshold_value(&app.session, &matrix);
            let idx = |v: &[(String, String)]| -> Vec<(usize, usize)> {
                v.iter()
                    .filter_map(|(a, b)| {
                        Some((
                            names.iter().position(|x| x == a)?,
                            names.iter().position(|x| x == b)?,
                        ))
                    })
                    .collect()
            };
            threshold_dag_with(
                &matrix.share,
                t,
                app.session.edges.presence,
                &idx(&app.session.edges.forced),
                &idx(&app.session.edges.forbidden),
                &names,
            )
            .map(|th| (t, th.dag, th.skipped, None, None))
        }
    };
    match outcome {
        Ok((t, dag, skipped, score, shd)) => {
            let r = app.session.results.get_or_insert_with(Results::default);
            r.threshold = Some(t);
            r.dag = arcs(&dag.edges());
            r.skipped = arcs(&skipped);
            r.score = score;
            r.shd = shd;
            app.ws.dag = Some(dag);
        }
        Err(e) => {
            app.ws.dag = None;
            error(app, e.to_string());
        }
    }
}

fn matrix_n(app: &App) -> usize {
    app.matrix_names().map_or(0, <[String]>::len)
}

/// The bootstrap resamples a learner that takes no root gets by default.
pub const DEFAULT_BOOTSTRAP: usize = 20;

/// Whether the settings plan a single run (the edge matrix would be all 0 % or 100 %).
fn single_run(l: &Learning) -> bool {
    (l.roots == Roots::Default || !crate::ensemble::plan::takes_root(&l.algo))
        && l.restarts <= 1
        && l.bootstrap.is_none()
        && l.subsets == Subsets::All
}

/// Makes a single-run plan an ensemble, as an ensemble tool should default to: every root for
/// a learner that takes one, else [`DEFAULT_BOOTSTRAP`] bootstrap resamples.
fn ensemble_default(l: &mut Learning) {
    if !single_run(l) {
        return;
    }
    if crate::ensemble::plan::takes_root(&l.algo) {
        l.roots = Roots::All;
    } else {
        l.bootstrap = Some(DEFAULT_BOOTSTRAP);
    }
}

const SCORES: [ScoreKind; 5] = [
    ScoreKind::Bic,
    ScoreKind::Aic,
    ScoreKind::K2,
    ScoreKind::BDeu { ess: 1.0 },
    ScoreKind::LogLik,
];

fn step_index(i: usize, len: usize, up: bool) -> usize {
    if up {
        (i + 1) % len
    } else {
        (i + len - 1) % len
    }
}

fn change_learning(app: &mut App, up: bool) {
    let field = LearnField::ALL[app.learn.field.min(LearnField::ALL.len() - 1)];
    if field == LearnField::Threads {
        app.learn.threads = if up {
            (app.learn.threads + 1).min(64)
        } else {
            app.learn.threads.saturating_sub(1)
        };
        return;
    }
    let mut l = app.learning_draft();
    let n = app.session.nodes.len();
    match field {
        LearnField::Algo => {
            let i = Algo::NAMES
                .iter()
                .position(|x| *x == l.algo.name())
                .unwrap_or(0);
            l.algo = Algo::from_name(Algo::NAMES[step_index(i, Algo::NAMES.len(), up)])
                .expect("known algorithm");
            // nb / tan classify the session's evaluation target.
            if let Some(t) = crate::session::compute::target(&app.session) {
                l.algo.set_class_target(&t);
            }
            // Settings the new learner does not take go back to their defaults (the plan
            // would be refused otherwise; `learn::options`).
            if !l.algo.accepts(crate::learn::options::Opt::EnsembleRoots) {
                l.roots = Roots::Default;
            }
            if !l.algo.accepts(crate::learn::options::Opt::EnsembleRestarts) {
                l.restarts = 1;
            }
            // A learner without roots would otherwise plan a single run.
            ensemble_default(&mut l);
        }
        LearnField::Score => {
            let i = SCORES
                .iter()
                .position(|s| std::mem::discriminant(s) == std::mem::discriminant(&l.score))
                .unwrap_or(0);
            l.score = SCORES[step_index(i, SCORES.len(), up)];
        }
        LearnField::Roots => {
            l.roots = match l.roots {
                Roots::Default => Roots::All,
                _ => Roots::Default,
            }
        }
        LearnField::Restarts => {
            l.restarts = if up {
                l.restarts + 1
            } else {
                l.restarts.saturating_sub(1).max(1)
            }
        }
        LearnField::Bootstrap => {
            const B: [Option<usize>; 5] = [None, Some(10), Some(20), Some(50), Some(100)];
            // An unlisted value steps to None (down) or 10 (up).
            let i = B
                .iter()
                .position(|x| *x == l.bootstrap)
                .unwrap_or(if up { 0 } else { 1 });
            l.bootstrap = B[step_index(i, B.len(), up)];
        }
        LearnField::Subsets => {
            // All, Cover(n-1), ..., Cover(3), All ...
            let sizes: Vec<Subsets> = std::iter::once(Subsets::All)
                .chain((3..n).rev().map(|size| Subsets::Cover { size }))
                .collect();
            let i = sizes.iter().position(|x| *x == l.subsets).unwrap_or(0);
            l.subsets = sizes[step_index(i, sizes.len(), up)].clone();
        }
        LearnField::Threads => {}
    }
    app.learn.draft = Some(l);
}

fn start_learning(app: &mut App) {
    if app.running(JobKind::Learn).is_some() {
        error(app, "learning is already running (x cancels)");
        return;
    }
    let Some(prepared) = app.ws.prepared.clone() else {
        error(app, "the data is not prepared yet");
        return;
    };
    let draft = app.learning_draft();
    if app.session.learning.as_ref() != Some(&draft) && !command(app, Command::SetLearning(draft)) {
        return;
    }
    app.learn.draft = None;
    if !command(app, Command::RunLearning) {
        return;
    }
    app.ws.dag = None;
    app.ws.fitted = None;
    let cancel = Arc::new(AtomicBool::new(false));
    let id = register_job(app, JobKind::Learn, Some(cancel.clone()));
    app.learn.progress = Some(LearnProgress::new(Instant::now()));
    app.pending.push(JobRequest::Learn {
        id,
        session: app.session.clone(),
        data: Arc::new(prepared.prep.data.clone()),
        cancel,
        threads: app.learn.threads,
    });
    info(app, "learning started");
}

fn try_edit_node(
    app: &mut App,
    f: impl FnOnce(&mut NodeKind) -> Result<(), String>,
) -> Result<(), String> {
    let Some(mut spec) = app.node_draft() else {
        return Err("no node selected (o opens a data file)".into());
    };
    if spec.kind == NodeKind::Discrete {
        return Err(format!("{} is discrete: nothing to discretize", spec.name));
    }
    f(&mut spec.kind)?;
    let same = app.session.nodes.get(app.nodes.selected) == Some(&spec);
    app.nodes.draft = (!same).then_some(spec);
    Ok(())
}

fn edit_node(app: &mut App, f: impl FnOnce(&mut NodeKind) -> Result<(), String>) {
    if let Err(m) = try_edit_node(app, f) {
        error(app, m);
    }
}

fn bins_step(bins: &mut [usize], up: bool) {
    for b in bins {
        *b = if up {
            (*b + 1).min(50)
        } else {
            b.saturating_sub(1).max(1)
        };
    }
}

fn node_action(app: &mut App, a: &Action) {
    match a {
        Action::Up => {
            app.nodes.selected = app.nodes.selected.saturating_sub(1);
            app.nodes.draft = None;
        }
        Action::Down => {
            app.nodes.selected =
                (app.nodes.selected + 1).min(app.session.nodes.len().saturating_sub(1));
            app.nodes.draft = None;
        }
        Action::CycleMethod => edit_node(app, |k| {
            if let NodeKind::Continuous { discretize, .. } = k {
                *discretize = match discretize {
                    Discretize::EqualWidth { bins } => {
                        Discretize::EqualFrequency { bins: bins.clone() }
                    }
                    Discretize::EqualFrequency { .. } => Discretize::Gmm {
                        components: Components::Auto { max: 6 },
                    },
                    Discretize::Gmm {
                        components: Components::Auto { .. },
                    } => Discretize::Gmm {
                        components: Components::Fixed(3),
                    },
                    _ => Discretize::EqualWidth { bins: vec![3] },
                };
            }
            Ok(())
        }),
        Action::More | Action::Less => {
            let up = matches!(a, Action::More);
            edit_node(app, |k| {
                if let NodeKind::Continuous { discretize, .. } = k {
                    match discretize {
                        Discretize::EqualWidth { bins } | Discretize::EqualFrequency { bins } => {
                            bins_step(bins, up)
                        }
                        Discretize::Gmm { components } => {
                            *components = match *components {
                                Components::Fixed(c) => {
                                    Components::Fixed(if up { c + 1 } else { (c - 1).max(1) })
                                }
                                Components::Auto { max } => Components::Auto {
                                    max: if up { max + 1 } else { (max - 1).max(1) },
                                },
                            }
                        }
                        Discretize::Manual { .. } => {
                            return Err("manual boundaries: b types them".into())
                        }
                    }
                }
                Ok(())
            })
        }
        Action::TogglePca => edit_node(app, |k| {
            if let NodeKind::Continuous { reduce, .. } = k {
                *reduce = match reduce {
                    None => Some(Reduce::Pca {
                        variance: Some(0.9),
                        components: None,
                        scale: false,
                    }),
                    Some(_) => None,
                };
            }
            Ok(())
        }),
        Action::PcaMore | Action::PcaLess => {
            let up = matches!(a, Action::PcaMore);
            edit_node(app, |k| {
                let NodeKind::Continuous { reduce, .. } = k else {
                    return Ok(());
                };
                match reduce {
                    Some(Reduce::Pca {
                        variance: Some(v), ..
                    }) => {
                        let nv = ((*v + if up { 0.02 } else { -0.02 }) * 100.0).round() / 100.0;
                        *v = nv.clamp(0.02, 1.0);
                        Ok(())
                    }
                    Some(Reduce::Pca {
                        components: Some(c),
                        ..
                    }) => {
                        *c = if up { *c + 1 } else { (*c - 1).max(1) };
                        Ok(())
                    }
                    _ => Err("no PCA on this node (p turns it on)".into()),
                }
            })
        }
        Action::ToggleSoft => edit_node(app, |k| {
            if let NodeKind::Continuous { soft, .. } = k {
                *soft = match soft {
                    None => Some(0.5),
                    Some(_) => None,
                };
            }
            Ok(())
        }),
        Action::SoftMore | Action::SoftLess => {
            let up = matches!(a, Action::SoftMore);
            edit_node(app, |k| {
                let NodeKind::Continuous { soft, .. } = k else {
                    return Ok(());
                };
                match soft {
                    Some(f) => {
                        let nf = ((*f + if up { 0.1 } else { -0.1 }) * 10.0).round() / 10.0;
                        *f = nf.max(0.0);
                        Ok(())
                    }
                    None => Err("hard discretization (s turns soft on)".into()),
                }
            })
        }
        Action::Apply => match app.nodes.draft.take() {
            Some(spec) => {
                if command(app, Command::SetDiscretization(spec)) {
                    app.ws.dag = None;
                    app.ws.fitted = None;
                    start_prepare(app);
                }
            }
            None => info(app, "no edits to apply"),
        },
        Action::Revert => {
            app.nodes.draft = None;
            info(app, "edits dropped");
        }
        Action::CyclePlot => {
            app.nodes.plot = match app.nodes.plot {
                Plot::Counts => Plot::Histogram,
                Plot::Histogram => Plot::Scatter,
                Plot::Scatter => Plot::Counts,
            }
        }
        Action::ToggleScale => edit_node(app, |k| match k {
            NodeKind::Continuous {
                reduce: Some(Reduce::Pca { scale, .. }),
                ..
            } => {
                *scale = !*scale;
                Ok(())
            }
            _ => Err("no PCA on this node (p turns it on)".into()),
        }),
        _ => {}
    }
}

/// Parses typed boundaries: values separated by ',' (or spaces), dimensions by ';'.
pub fn parse_boundaries(text: &str) -> Result<Vec<Vec<f64>>, String> {
    if text.trim().is_empty() {
        return Err("no boundaries typed (e.g. '0.5, 1.2' or '0.5; 1, 2' per dimension)".into());
    }
    text.split(';')
        .enumerate()
        .map(|(j, dim)| {
            dim.split(|c: char| c == ',' || c.is_whitespace())
                .filter(|t| !t.is_empty())
                .map(|t| {
                    t.parse::<f64>()
                        .ok()
                        .filter(|v| v.is_finite())
                        .ok_or_else(|| {
                            format!(
                                "'{t}' is not a number (dimension {}, counting from 1)",
                                j + 1
                            )
                        })
                })
                .collect()
        })
        .collect()
}

/// Dimensions of the selected node after its reduction, when the draft keeps the applied
/// reduction (otherwise they are known only after the next preparation).
fn known_dims(app: &App, spec: &NodeSpec) -> Option<usize> {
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

fn set_boundaries(app: &mut App, text: &str) -> Result<(), String> {
    let boundaries = parse_boundaries(text)?;
    let Some(mut spec) = app.node_draft() else {
        return Err("no node selected".into());
    };
    if let Some(d) = known_dims(app, &spec) {
        if boundaries.len() != 1 && boundaries.len() != d {
            return Err(format!(
                "{} has {d} dimension{} after reduction: type 1 list (for all) or {d} separated by ';'",
                spec.name,
                if d == 1 { "" } else { "s" }
            ));
        }
    }
    match &mut spec.kind {
        NodeKind::Continuous { discretize, .. } => {
            *discretize = Discretize::Manual { boundaries };
        }
        NodeKind::Discrete => return Err(format!("{} is discrete: no boundaries", spec.name)),
    }
    spec.validate().map_err(|e| e.to_string())?;
    let same = app.session.nodes.get(app.nodes.selected) == Some(&spec);
    app.nodes.draft = (!same).then_some(spec);
    info(app, "boundaries set: Enter applies");
    Ok(())
}

fn set_pca(app: &mut App, kind: PromptKind, text: &str) -> Result<(), String> {
    let (variance, components) = if kind == PromptKind::PcaVariance {
        let t = text.trim_end_matches('%').trim();
        let v: f64 = t
            .parse()
            .map_err(|_| format!("'{text}' is not a number: type e.g. 0.9 or 90%"))?;
        let v = if v > 1.0 && v <= 100.0 { v / 100.0 } else { v };
        if !(v > 0.0 && v <= 1.0) {
            return Err(format!(
                "PCA variance must be in (0, 1] (or 1-100 %), got {text}"
            ));
        }
        (Some(v), None)
    } else {
        match text.parse::<usize>() {
            Ok(c) if c >= 1 => (None, Some(c)),
            _ => {
                return Err(format!(
                    "PCA components must be a whole number >= 1, got '{text}'"
                ))
            }
        }
    };
    try_edit_node(app, |k| {
        if let NodeKind::Continuous { reduce, .. } = k {
            let scale = matches!(reduce, Some(Reduce::Pca { scale: true, .. }));
            *reduce = Some(Reduce::Pca {
                variance,
                components,
                scale,
            });
        }
        Ok(())
    })?;
    info(app, "PCA set: Enter applies");
    Ok(())
}

/// `target` relative to the directory `base` when both exist and share a root, else
/// `target` made absolute.
pub fn relative_to(base: &Path, target: &Path) -> String {
    let Ok(t) = target.canonicalize() else {
        return target.display().to_string();
    };
    let Ok(b) = base.canonicalize() else {
        return t.display().to_string();
    };
    let bc: Vec<_> = b.components().collect();
    let tc: Vec<_> = t.components().collect();
    let common = bc.iter().zip(&tc).take_while(|(x, y)| x == y).count();
    if common <= 1 && bc.len() > 1 {
        return t.display().to_string();
    }
    let mut r = PathBuf::new();
    for _ in common..bc.len() {
        r.push("..");
    }
    for c in &tc[common..] {
        r.push(c);
    }
    r.display().to_string()
}

fn open_data(app: &mut App, path: PathBuf) {
    if path.as_os_str().is_empty() {
        error(app, "no data file typed");
        return;
    }
    if path.is_dir() {
        error(
            app,
            format!("{} is a directory, not a CSV file", path.display()),
        );
        return;
    }
    if !path.is_file() {
        error(app, format!("no such file: {}", path.display()));
        return;
    }
    if app.running(JobKind::LoadData).is_some() {
        error(app, "already reading a data file");
        return;
    }
    let stored = relative_to(&app.base(), &path);
    let id = register_job(app, JobKind::LoadData, None);
    app.pending.push(JobRequest::LoadData {
        id,
        path: path.clone(),
        stored,
        nodes: app.session.nodes.clone(),
    });
    info(app, format!("reading {}", path.display()));
}

fn data_loaded(
    app: &mut App,
    table: Arc<crate::data::mixed::MixedTable>,
    sha256: String,
    stored: String,
    nodes: Vec<NodeSpec>,
    missing: Vec<String>,
) {
    let had = app.session.nodes.len();
    let defaults = nodes.len();
    if !command(
        app,
        Command::SetData {
            path: stored.clone(),
            nodes,
        },
    ) {
        return;
    }
    app.session.data.sha256 = Some(sha256);
    app.ws = super::app::Workspace {
        table: Some(table),
        ..Default::default()
    };
    app.nodes.selected = 0;
    app.nodes.draft = None;
    app.confusion.draft = None;
    app.pane = Pane::Nodes;
    start_prepare(app);
    let what = if defaults == 0 {
        format!("data {stored}: the {had} nodes fit its columns; preparing")
    } else if had == 0 {
        format!("data {stored}: {defaults} nodes from its columns; preparing")
    } else {
        format!(
            "data {stored}: {defaults} default nodes (the session's nodes lack columns: {}); preparing",
            missing.join(", ")
        )
    };
    info(app, what);
}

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
                Discretize::Manual { boundaries } => fmt_boundaries(&boundaries),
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
        PromptKind::TestRows => eval
            .split
            .as_ref()
            .map_or("0".into(), |s| s.test_per_state.to_string()),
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
        PromptKind::SlurmExport | PromptKind::SlurmImport => {
            if app.session.learning.is_none() {
                return Err("no learning settings yet".into());
            }
            app.base()
                .join(format!("slurm-{}", app.session.name))
                .display()
                .to_string()
        }
    })
}

fn start_prompt(app: &mut App, kind: PromptKind) {
    match prompt_start(app, kind) {
        Ok(text) => app.prompt = Some(Prompt { kind, text }),
        Err(m) => error(app, m),
    }
}

fn commit_prompt(app: &mut App) {
    let Some(p) = app.prompt.take() else { return };
    let text = p.text.trim().to_string();
    let r = match p.kind {
        PromptKind::Boundaries => set_boundaries(app, &text),
        PromptKind::PcaVariance | PromptKind::PcaComponents => set_pca(app, p.kind, &text),
        PromptKind::DataPath => {
            open_data(app, PathBuf::from(&text));
            match &app.message {
                Some((Level::Error, m)) => Err(m.clone()),
                _ => Ok(()),
            }
        }
        PromptKind::Target | PromptKind::SplitBy | PromptKind::TestRows | PromptKind::Seed => {
            typed_eval(app, p.kind, &text)
        }
        PromptKind::SlurmExport => slurm_export(app, &text),
        PromptKind::SlurmImport => slurm_import(app, &text),
        PromptKind::PredictData => start_predict(app, &text),
        PromptKind::PredictSave => save_predictions(app, &text),
        PromptKind::ExportDot => export_dot(app, Path::new(&text)),
        PromptKind::ExportBif => export_bif(app, Path::new(&text)),
    };
    if let Err(m) = r {
        // Keep the text for fixing; say what is wrong.
        app.prompt = Some(p);
        error(app, m);
    }
}

/// `DIR/STEM.predictions.csv` next to the predicted file `source`.
fn default_predictions_path(source: &Path) -> PathBuf {
    let stem = source
        .file_stem()
        .map_or("predictions".into(), |s| s.to_string_lossy().into_owned());
    source.with_file_name(format!("{stem}.predictions.csv"))
}

/// Queues the prediction of the rows of `text` (a CSV path, relative to the working
/// directory) with the session's model: its fitted preparation, DAG and parameters, exactly
/// as `bnlab predict --session` applies them to the saved session.
fn start_predict(app: &mut App, text: &str) -> Result<(), String> {
    if text.is_empty() {
        return Err("give the CSV of new rows to predict".into());
    }
    if app.running(JobKind::Predict).is_some() {
        return Err("already predicting".into());
    }
    let has_dag = app
        .session
        .results
        .as_ref()
        .is_some_and(|r| r.edge_matrix.is_some());
    if !has_dag {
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
fn save_predictions(app: &mut App, text: &str) -> Result<(), String> {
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

/// Writes SLURM job scripts that run the session's learning step as an array (`DIR` or
/// `DIR SHARDS`, default 4 shards); the session is saved first, as the scripts read it.
fn slurm_export(app: &mut App, text: &str) -> Result<(), String> {
    let (dir, shards) = match text.rsplit_once(char::is_whitespace) {
        Some((d, n)) if n.parse::<usize>().is_ok() => (d.trim(), n.parse().unwrap_or(4)),
        _ => (text, 4),
    };
    if dir.is_empty() || shards == 0 {
        return Err("give a directory and, optionally, a shard count of at least 1".into());
    }
    crate::session::save(&app.session, &app.path).map_err(|e| e.to_string())?;
    app.dirty = false;
    let session = std::path::absolute(&app.path).map_err(|e| e.to_string())?;
    let dir = std::path::absolute(app.base().join(dir)).map_err(|e| e.to_string())?;
    let bnlab = std::env::current_exe().map_err(|e| e.to_string())?;
    let s = session.display().to_string();
    let job = crate::ensemble::slurm::SlurmJob {
        shards,
        bnlab: bnlab.display().to_string(),
        shard_args: vec!["replay".into(), s.clone()],
        merge_args: vec!["merge".into(), "--session".into(), s],
        sbatch: Vec::new(),
        array_sbatch: vec!["--cpus-per-task=1".into()],
        submitted: Vec::new(),
    };
    job.write_dir(&dir).map_err(|e| e.to_string())?;
    info(
        app,
        format!(
            "saved; wrote {0}/ensemble.sbatch ({shards} shards) and merge.sbatch: run {0}/submit.sh, then I to import",
            dir.display()
        ),
    );
    Ok(())
}

/// Imports the finished parts of a SLURM job directory as the learning result (all shards
/// must be there, from the plan of the current settings).
fn slurm_import(app: &mut App, text: &str) -> Result<(), String> {
    use crate::ensemble::{merge, part, slurm};
    let dir = app.base().join(text);
    let job = slurm::SlurmJob::read(&dir).map_err(|e| e.to_string())?;
    let mut parts = Vec::new();
    for k in 0..job.shards {
        let p = slurm::part_path(&dir, k);
        if p.exists() {
            let part = part::Part::read(&p).map_err(|e| e.to_string())?;
            parts.push((p.display().to_string(), part));
        }
    }
    let merged = merge::merge_parts(&parts).map_err(|e| e.to_string())?;
    let (Some(prepared), Some(sha)) = (&app.ws.prepared, &app.session.data.sha256) else {
        return Err("the data is not prepared yet (pane 1)".into());
    };
    let learned = crate::session::distributed::merged_learning(
        &app.session,
        &prepared.prep.data,
        sha,
        &merged,
        false,
    )
    .map_err(|e| e.to_string())?;
    // The imported runs replace the learning results: drop what depended on them (and mark
    // a fit stale) exactly as a local learning job does, so the saved session replays.
    if !command(app, Command::RunLearning) {
        return Err("the session has no learning settings".into());
    }
    app.ws.dag = None;
    app.ws.fitted = None;
    let compute::Learned {
        matrix,
        runs,
        finished_runs,
    } = learned;
    let n = matrix.n();
    let r = app.session.results.get_or_insert_with(Results::default);
    r.edge_matrix = Some(matrix);
    r.runs = runs;
    r.finished_runs = finished_runs;
    app.edges.row = app.edges.row.min(n.saturating_sub(1));
    app.edges.col = app.edges.col.min(n.saturating_sub(1));
    app.dirty = true;
    refresh_threshold(app);
    info(
        app,
        format!(
            "imported {} shards: {} of {} runs",
            job.shards, runs.1, runs.0
        ),
    );
    Ok(())
}

fn learn_action(app: &mut App, a: &Action) {
    match a {
        Action::Up => app.learn.field = app.learn.field.saturating_sub(1),
        Action::Down => app.learn.field = (app.learn.field + 1).min(LearnField::ALL.len() - 1),
        Action::More | Action::Right => change_learning(app, true),
        Action::Less | Action::Left => change_learning(app, false),
        Action::Apply => start_learning(app),
        Action::Cancel => match app.running(JobKind::Learn).and_then(|r| r.cancel.clone()) {
            Some(c) => {
                c.store(true, Ordering::Relaxed);
                info(app, "cancelling: finished runs are kept");
            }
            None => info(app, "nothing to cancel"),
        },
        _ => {}
    }
}

fn current_threshold(app: &App) -> f64 {
    match app.session.edges.threshold {
        Threshold::Value(v) => v,
        Threshold::Auto => app
            .session
            .results
            .as_ref()
            .and_then(|r| r.threshold)
            .unwrap_or(0.5),
    }
}

fn set_threshold(app: &mut App, t: Threshold) {
    if command(app, Command::SetThreshold(t)) {
        refresh_threshold(app);
    }
}

fn cursor_arc(app: &App) -> Option<(String, String)> {
    let names = app.matrix_names()?;
    let (r, c) = (app.edges.row, app.edges.col);
    (r < names.len() && c < names.len() && r != c).then(|| (names[r].clone(), names[c].clone()))
}

fn edges_action(app: &mut App, a: &Action) {
    let n = matrix_n(app);
    let last = n.saturating_sub(1);
    match a {
        Action::Up => app.edges.row = app.edges.row.saturating_sub(1),
        Action::Down => app.edges.row = (app.edges.row + 1).min(last),
        Action::Left => app.edges.col = app.edges.col.saturating_sub(1),
        Action::Right => app.edges.col = (app.edges.col + 1).min(last),
        Action::PageUp => app.edges.row = app.edges.row.saturating_sub(10),
        Action::PageDown => app.edges.row = (app.edges.row + 10).min(last),
        Action::Threshold(step) => {
            let t = current_threshold(app) + *step as f64 / 100.0;
            let t = ((t * 100.0).round() / 100.0).clamp(0.0, 1.0);
            set_threshold(app, Threshold::Value(t));
        }
        Action::StartEntry => app.edges.entry = Some(String::new()),
        Action::EntryChar(c) => {
            if let Some(e) = app.edges.entry.as_mut() {
                if e.len() < 8 {
                    e.push(*c);
                }
            }
        }
        Action::EntryBackspace => {
            if let Some(e) = app.edges.entry.as_mut() {
                e.pop();
            }
        }
        Action::EntryCommit => {
            let text = app.edges.entry.take().unwrap_or_default();
            match text.parse::<f64>() {
                // "75" means 75 %.
                Ok(v) if v > 1.0 && v <= 100.0 => set_threshold(app, Threshold::Value(v / 100.0)),
                Ok(v) => set_threshold(app, Threshold::Value(v)),
                Err(_) => error(app, format!("'{text}' is not a number")),
            }
        }
        Action::AutoThreshold => set_threshold(app, Threshold::Auto),
        Action::TogglePresence => {
            let p = match app.session.edges.presence {
                Presence::Directed => Presence::Undirected,
                Presence::Undirected => Presence::Directed,
            };
            if command(app, Command::SetPresence(p)) {
                refresh_threshold(app);
            }
        }
        Action::Force | Action::Forbid | Action::ClearArc => match cursor_arc(app) {
            Some((x, y)) => {
                let cmd = match a {
                    Action::Force => Command::ForceEdge(x, y),
                    Action::Forbid => Command::ForbidEdge(x, y),
                    _ => Command::ClearEdge(x, y),
                };
                if command(app, cmd) {
                    refresh_threshold(app);
                    if let Some(sk) = app.session.results.as_ref().map(|r| r.skipped.clone()) {
                        if let Some((x, y)) = cursor_arc(app) {
                            if sk.contains(&(x.clone(), y.clone())) {
                                error(app, format!("{x} -> {y} would close a cycle: skipped"));
                            }
                        }
                    }
                }
            }
            None if n == 0 => error(app, "no edge matrix yet: learn in pane 2"),
            None => error(app, "the diagonal is not an arc"),
        },
        _ => {}
    }
}

fn dag_names(app: &App) -> Option<Vec<String>> {
    app.matrix_names().map(<[String]>::to_vec)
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

/// Writes an export to the path the user gave.
fn export(app: &mut App, path: &Path, text: String) -> Result<(), String> {
    if path.as_os_str().is_empty() {
        return Err("give a file to write (Esc cancels)".into());
    }
    crate::io_util::write_string_atomic(path, &text).map_err(|e| e.to_string())?;
    info(app, format!("wrote {}", path.display()));
    Ok(())
}

/// Writes the DAG as DOT (edge labels are the shares) to `path`.
fn export_dot(app: &mut App, path: &Path) -> Result<(), String> {
    let (Some(dag), Some(names)) = (app.ws.dag.clone(), dag_names(app)) else {
        return Err("no DAG yet: learn in pane 2 (Enter)".into());
    };
    let m = app
        .session
        .results
        .as_ref()
        .and_then(|r| r.edge_matrix.as_ref());
    let edges = dag.edges();
    let labels: Option<Vec<String>> = m.map(|m| {
        edges
            .iter()
            .map(|&(x, y)| format!("{:.2}", m.share[x][y]))
            .collect()
    });
    let text = crate::network::dot::write_dot(&app.session.name, &names, &edges, labels.as_deref());
    export(app, path, text)
}

/// Writes the fitted network as BIF to `path`.
fn export_bif(app: &mut App, path: &Path) -> Result<(), String> {
    let Some(f) = &app.ws.fitted else {
        return Err("no fitted network: press e in pane 5 first".into());
    };
    let text = crate::network::bif::write_bif(&f.net);
    export(app, path, text)
}

fn dag_action(app: &mut App, a: &Action) {
    match a {
        Action::Up | Action::Down | Action::Left | Action::Right => {
            // Step through the drawing in reading order (layer by layer, left to right).
            let (Some(dag), Some(names)) = (app.ws.dag.clone(), dag_names(app)) else {
                return;
            };
            let lay = super::panes::dag::cached_layout(app, &dag, &names);
            let order = super::panes::dag::reading_order(&lay);
            let pos = order
                .iter()
                .position(|&v| v == app.dag.selected)
                .unwrap_or(0);
            let next = if matches!(a, Action::Up | Action::Left) {
                pos.saturating_sub(1)
            } else {
                (pos + 1).min(order.len().saturating_sub(1))
            };
            app.dag.selected = order.get(next).copied().unwrap_or(0);
        }
        // Both ask for the file, with NAME.dag.dot / NAME.bif next to the session as default.
        Action::ExportDot => start_prompt(app, PromptKind::ExportDot),
        Action::ExportBif => start_prompt(app, PromptKind::ExportBif),
        _ => {}
    }
}

fn evaluate(app: &mut App) {
    if app.running(JobKind::FitEvaluate).is_some() {
        error(app, "already fitting");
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
        data: Arc::new(prepared.prep.data.clone()),
        test: prepared.test.clone().map(Arc::new),
        dag,
    });
    info(app, "fitting and evaluating");
}

/// The target the settings evaluate: the model's, else the split's.
fn eval_target(e: &EvalSettings) -> Option<String> {
    e.target
        .clone()
        .or_else(|| e.split.as_ref().map(|s| s.target.clone()))
}

fn discrete_nodes(app: &App) -> Vec<String> {
    app.session
        .nodes
        .iter()
        .filter(|n| n.kind == NodeKind::Discrete)
        .map(|n| n.name.clone())
        .collect()
}

fn set_eval_draft(app: &mut App, e: EvalSettings) {
    let applied = EvalSettings {
        target: app.session.model.as_ref().and_then(|m| m.target.clone()),
        split: app.session.split.clone(),
        seed: app.session.seed,
    };
    app.confusion.draft = (e != applied).then_some(e);
}

const DEFAULT_TEST_ROWS: usize = 10;

fn change_eval(app: &mut App, up: bool) {
    let field = EvalField::ALL[app.confusion.field.min(EvalField::ALL.len() - 1)];
    let mut e = app.eval_settings();
    match field {
        EvalField::Target => {
            let names: Vec<String> = app.session.nodes.iter().map(|n| n.name.clone()).collect();
            if names.is_empty() {
                error(app, "no nodes yet");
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

fn typed_eval(app: &mut App, kind: PromptKind, text: &str) -> Result<(), String> {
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

fn confusion_action(app: &mut App, a: &Action) {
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

fn help_action(app: &mut App, a: &Action) {
    let total = super::keymap::help_lines("").len();
    let max = app.help.max_scroll.get().unwrap_or(total.saturating_sub(1));
    let page = app.help.page.get().unwrap_or(10);
    let s = &mut app.help.scroll;
    *s = match a {
        Action::Up => s.saturating_sub(1),
        Action::Down => *s + 1,
        Action::PageUp => s.saturating_sub(page),
        Action::PageDown => *s + page,
        _ => *s,
    }
    .min(max);
}

fn learn_event(app: &mut App, e: Event) {
    let Some(p) = app.learn.progress.as_mut() else {
        return;
    };
    let clear = |p: &mut LearnProgress, run: usize| {
        for w in p.workers.iter_mut() {
            if w.is_some_and(|w| w.run == run) {
                *w = None;
            }
        }
    };
    match e {
        Event::Planned { runs } => p.total = runs,
        Event::Started { run, worker } => {
            if p.workers.len() <= worker {
                p.workers.resize(worker + 1, None);
            }
            p.workers[worker] = Some(WorkerState {
                run,
                iteration: 0,
                score: None,
                started: Instant::now(),
            });
        }
        Event::Progress {
            run,
            iteration,
            score,
        } => {
            for w in p.workers.iter_mut().flatten() {
                if w.run == run {
                    w.iteration = iteration;
                    w.score = Some(score);
                }
            }
        }
        Event::Finished {
            run,
            score,
            seconds,
            ..
        } => {
            p.done += 1;
            p.scores.push(score);
            p.durations.push(seconds);
            clear(p, run);
        }
        Event::Failed { run, error } => {
            p.failed += 1;
            p.first_error.get_or_insert(error);
            clear(p, run);
        }
        Event::Cancelled { run } => {
            if p.workers.iter().flatten().any(|w| w.run == run) {
                p.stopped += 1;
            } else {
                p.never_started += 1;
            }
            clear(p, run);
        }
    }
}

fn job_done(app: &mut App, id: u64, kind: JobKind, out: Result<JobOutput, crate::Error>) {
    let Some(pos) = app.running.iter().position(|r| r.id == id) else {
        return; // a stale job
    };
    app.running.remove(pos);
    let out = match out {
        Ok(o) => o,
        Err(e) => {
            error(app, format!("{}: {e}", kind.label()));
            return;
        }
    };
    match out {
        JobOutput::Prepared {
            table,
            sha256,
            prepared,
            truth,
            views,
        } => {
            if app
                .session
                .data
                .sha256
                .as_ref()
                .is_some_and(|h| *h != sha256)
            {
                error(app, "the data file changed since the session was computed");
            }
            app.session.data.sha256 = Some(sha256);
            let r = app.session.results.get_or_insert_with(Results::default);
            r.nodes = node_results(&prepared.prep);
            r.rows = (
                prepared.prep.data.rows(),
                prepared.test.as_ref().map_or(0, |t| t.rows()),
            );
            let warnings = prepared.prep.warnings.clone();
            app.ws.table = Some(table);
            app.ws.prepared = Some(prepared);
            app.ws.truth = truth;
            app.ws.views = views;
            refresh_threshold(app);
            if app.message.as_ref().is_none_or(|m| m.0 != Level::Error) {
                match warnings.first() {
                    Some(w) => error(app, format!("data ready; warning: {w}")),
                    None => info(app, "data ready"),
                }
            }
        }
        JobOutput::DataLoaded {
            table,
            sha256,
            stored,
            nodes,
            missing,
        } => data_loaded(app, table, sha256, stored, nodes, missing),
        JobOutput::Learned(compute::Learned {
            matrix,
            runs,
            finished_runs,
        }) => {
            let n = matrix.n();
            let r = app.session.results.get_or_insert_with(Results::default);
            r.edge_matrix = Some(matrix);
            r.runs = runs;
            r.finished_runs = finished_runs;
            app.edges.row = app.edges.row.min(n.saturating_sub(1));
            app.edges.col = app.edges.col.min(n.saturating_sub(1));
            app.dirty = true;
            refresh_threshold(app);
            info(app, format!("learned: {} of {} runs", runs.1, runs.0));
        }
        JobOutput::FitEvaluated {
            fitted,
            summary,
            confusion,
            baselines,
        } => {
            let r = app.session.results.get_or_insert_with(Results::default);
            r.parameters = Some(summary);
            r.baselines = baselines;
            let acc = confusion.as_ref().map(|c| c.accuracy());
            r.confusion = confusion.as_ref().map(Into::into);
            app.ws.fitted = Some(fitted);
            app.dirty = true;
            match acc {
                Some(a) => info(app, format!("evaluated: accuracy {:.1}%", 100.0 * a)),
                None => info(app, "fitted (no test split to evaluate on)"),
            }
        }
        JobOutput::Predicted { path, prediction } => {
            let mut m = format!(
                "predicted {} rows of {}",
                prediction.posteriors.len(),
                path.display()
            );
            if let Some(c) = &prediction.confusion {
                m.push_str(&format!(": accuracy {:.1}%", 100.0 * c.accuracy()));
            }
            m.push_str(" (w saves, Esc back)");
            let warning = prediction.warnings.first().cloned();
            app.confusion.prediction = Some(PredictionView {
                source: path,
                prediction,
                scroll: 0,
                saved: None,
            });
            match warning {
                Some(w) => error(app, format!("{m}; warning: {w}")),
                None => info(app, m),
            }
        }
    }
}

/// Applies one action to the app.
pub fn update(app: &mut App, action: Action) {
    match action {
        Action::Tick => app.ticks += 1,
        Action::Open => start_prepare(app),
        Action::Job(JobMsg::Event(id, e)) => {
            if app.running(JobKind::Learn).is_some_and(|r| r.id == id) {
                learn_event(app, e);
            }
        }
        Action::Job(JobMsg::Done(id, kind, out)) => job_done(app, id, kind, out),
        Action::Signal => {
            if app.dirty {
                match crate::session::autosave::write(&app.session, &app.path) {
                    Ok(path) => {
                        let m = format!(
                            "autosaved unsaved changes to {} (bnlab tui {} --recover restores them)",
                            path.display(),
                            app.path.display()
                        );
                        info(app, m.clone());
                        app.exit_notes.push(m);
                    }
                    Err(e) => {
                        let m = format!("could not autosave unsaved changes: {e}");
                        error(app, m.clone());
                        app.exit_notes.push(m);
                    }
                }
            }
            for r in &app.running {
                if let Some(c) = &r.cancel {
                    c.store(true, Ordering::Relaxed);
                }
            }
            app.quit = true;
        }
        Action::Recover(yes) => recover(app, yes),
        Action::ConfirmQuit(yes) => {
            app.confirm_quit = false;
            if yes {
                app.quit = true;
            } else {
                info(app, "not quitting");
            }
        }
        Action::Quit => {
            if app.dirty {
                app.confirm_quit = true;
            } else {
                app.quit = true;
            }
        }
        Action::Save => match crate::session::save(&app.session, &app.path) {
            Ok(()) => {
                app.dirty = false;
                let p = app.path.display().to_string();
                info(app, format!("saved {p}"));
            }
            Err(e) => error(app, e.to_string()),
        },
        Action::NextPane | Action::PrevPane => {
            let i = app.pane.index();
            let len = Pane::ALL.len();
            app.pane = Pane::ALL[step_index(i, len, matches!(action, Action::NextPane))];
        }
        Action::Goto(p) => app.pane = p,
        Action::StartPrompt(kind) => start_prompt(app, kind),
        Action::PromptChar(c) => {
            if let Some(p) = app.prompt.as_mut() {
                if p.text.chars().count() < 400 {
                    p.text.push(c);
                }
            }
        }
        Action::PromptBackspace => {
            if let Some(p) = app.prompt.as_mut() {
                p.text.pop();
            }
        }
        Action::PromptCommit => commit_prompt(app),
        Action::OpenData(path) => open_data(app, path),
        Action::ToggleHelp => {
            app.help.scroll = 0;
            if app.pane == Pane::Help {
                app.pane = app.before_help;
            } else {
                app.before_help = app.pane;
                app.pane = Pane::Help;
            }
        }
        Action::Escape => {
            if app.prompt.is_some() {
                app.prompt = None;
                info(app, "typing cancelled");
            } else if app.edges.entry.is_some() {
                app.edges.entry = None;
            } else if app.pane == Pane::Help {
                app.pane = app.before_help;
            } else if app.pane == Pane::Confusion && app.confusion.prediction.is_some() {
                app.confusion.prediction = None;
                info(app, "back to the evaluation (p predicts again)");
            } else {
                app.message = None;
            }
        }
        Action::Evaluate => evaluate(app),
        Action::TogglePosterior => app.confusion.posterior = !app.confusion.posterior,
        a => match app.pane {
            Pane::Nodes => node_action(app, &a),
            Pane::Learn => learn_action(app, &a),
            Pane::Edges => edges_action(app, &a),
            Pane::Dag => dag_action(app, &a),
            Pane::Confusion => confusion_action(app, &a),
            Pane::Help => help_action(app, &a),
        },
    }
}
