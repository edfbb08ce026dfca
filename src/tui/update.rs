//! The only code that changes the app: `update(&mut App, Action)`.
//!
//! User changes to the session go through [`bnlab::session::commands::apply`] (so they are
//! checked and logged in the history); heavy work is queued as a [`JobRequest`] in
//! `app.pending` for the event loop to start, and its results come back as
//! [`Action::Job`] messages.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

use bnlab::ensemble::{threshold_dag, Event, Roots, Subsets};
use bnlab::infer::fit::Prior;
use bnlab::learn::Algo;
use bnlab::prep::spec::{Components, Discretize, NodeKind, NodeSpec, Reduce};
use bnlab::score::ScoreKind;
use bnlab::session::commands::{apply, Command};
use bnlab::session::compute::{self, node_results};
use bnlab::session::model::{Learning, Model, Results, Threshold};

use super::app::{App, LearnField, LearnProgress, Level, Pane, Running, WorkerState};
use super::jobs::{JobKind, JobMsg, JobOutput, JobRequest};

/// Everything that can happen to the app.
#[derive(Debug, Clone)]
pub enum Action {
    /// Next pane.
    NextPane,
    /// Previous pane.
    PrevPane,
    /// Go to a pane.
    Goto(Pane),
    /// Open or close the help.
    ToggleHelp,
    /// Save the session.
    Save,
    /// Quit (asks when unsaved).
    Quit,
    /// Answer to "quit without saving?".
    ConfirmQuit(bool),
    /// Close help / cancel typing / dismiss the message.
    Escape,
    /// Cursor up.
    Up,
    /// Cursor down.
    Down,
    /// Cursor left.
    Left,
    /// Cursor right.
    Right,
    /// Cursor 10 up.
    PageUp,
    /// Cursor 10 down.
    PageDown,
    /// Nodes: next discretizer.
    CycleMethod,
    /// More (bins, components, next value).
    More,
    /// Less.
    Less,
    /// Nodes: PCA on / off.
    TogglePca,
    /// Nodes: PCA keeps more variance.
    PcaMore,
    /// Nodes: PCA keeps less variance.
    PcaLess,
    /// Nodes: soft on / off.
    ToggleSoft,
    /// Nodes: soft factor up.
    SoftMore,
    /// Nodes: soft factor down.
    SoftLess,
    /// Apply the pane's draft (Nodes: discretization; Learn: start learning).
    Apply,
    /// Drop the draft.
    Revert,
    /// Cancel the running learning.
    Cancel,
    /// Move the threshold by this many hundredths.
    Threshold(i32),
    /// Start typing a threshold.
    StartEntry,
    /// A typed character.
    EntryChar(char),
    /// Delete the last typed character.
    EntryBackspace,
    /// Set the typed threshold.
    EntryCommit,
    /// Automatic threshold.
    AutoThreshold,
    /// Force the cursor arc.
    Force,
    /// Forbid the cursor arc.
    Forbid,
    /// Clear the cursor arc's edits.
    ClearArc,
    /// Write the DAG as DOT.
    ExportDot,
    /// Write the fitted network as BIF.
    ExportBif,
    /// Refit and re-evaluate.
    Evaluate,
    /// Confusion: counts / mean posterior.
    TogglePosterior,
    /// Start preparing the data (on open).
    Open,
    /// A frame tick.
    Tick,
    /// A message from a background job.
    Job(JobMsg),
    /// SIGHUP / SIGTERM: save to the autosave file and quit.
    Signal,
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
    match apply(&mut app.session, cmd, &bnlab::session::now()) {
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

fn start_prepare(app: &mut App) {
    let id = new_id(app);
    app.running.retain(|r| r.kind != JobKind::Prepare);
    app.running.push(Running {
        id,
        kind: JobKind::Prepare,
        cancel: None,
    });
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
            let t = match app.session.edges.threshold {
                Threshold::Value(v) => v,
                Threshold::Auto => bnlab::ensemble::auto_threshold(
                    &bnlab::ensemble::threshold::pair_strengths(&matrix.share),
                ),
            };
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
            threshold_dag(
                &matrix.share,
                t,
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

fn default_learning() -> Learning {
    Learning {
        algo: Algo::from_name("gs-mwst").expect("known algorithm"),
        score: ScoreKind::Bic,
        roots: Roots::Default,
        restarts: 1,
        subsets: Subsets::All,
        bootstrap: None,
        forbidden: Vec::new(),
        required: Vec::new(),
        max_parents: None,
        weighting: Default::default(),
        counting: Default::default(),
    }
}

/// The learning settings the Learn pane shows: the draft, else the session's, else defaults.
pub fn learning_draft(app: &App) -> Learning {
    app.learn
        .draft
        .clone()
        .or_else(|| app.session.learning.clone())
        .unwrap_or_else(default_learning)
}

/// The spec the Nodes pane shows for the selected node.
pub fn node_draft(app: &App) -> Option<NodeSpec> {
    app.nodes
        .draft
        .clone()
        .or_else(|| app.session.nodes.get(app.nodes.selected).cloned())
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
    let mut l = learning_draft(app);
    let n = app.session.nodes.len();
    match field {
        LearnField::Algo => {
            let i = Algo::NAMES
                .iter()
                .position(|x| *x == l.algo.name())
                .unwrap_or(0);
            l.algo = Algo::from_name(Algo::NAMES[step_index(i, Algo::NAMES.len(), up)])
                .expect("known algorithm");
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
    let draft = learning_draft(app);
    if app.session.learning.as_ref() != Some(&draft) && !command(app, Command::SetLearning(draft)) {
        return;
    }
    app.learn.draft = None;
    if !command(app, Command::RunLearning) {
        return;
    }
    app.ws.dag = None;
    app.ws.fitted = None;
    let id = new_id(app);
    let cancel = Arc::new(AtomicBool::new(false));
    app.running.push(Running {
        id,
        kind: JobKind::Learn,
        cancel: Some(cancel.clone()),
    });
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

fn edit_node(app: &mut App, f: impl FnOnce(&mut NodeKind) -> Result<(), String>) {
    let Some(mut spec) = node_draft(app) else {
        return;
    };
    if spec.kind == NodeKind::Discrete {
        error(
            app,
            format!("{} is discrete: nothing to discretize", spec.name),
        );
        return;
    }
    match f(&mut spec.kind) {
        Ok(()) => {
            let same = app.session.nodes.get(app.nodes.selected) == Some(&spec);
            app.nodes.draft = (!same).then_some(spec);
        }
        Err(m) => error(app, m),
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
                            return Err("manual boundaries: edit them in the session file".into())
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
        _ => {}
    }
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

fn export(app: &mut App, ext: &str, text: String) {
    let path = app
        .path
        .with_extension("")
        .with_extension(ext.trim_start_matches('.'));
    match bnlab::io_util::write_string_atomic(&path, &text) {
        Ok(()) => info(app, format!("wrote {}", path.display())),
        Err(e) => error(app, e.to_string()),
    }
}

fn dag_action(app: &mut App, a: &Action) {
    let n = app.session.nodes.len();
    match a {
        Action::Up => app.dag.selected = app.dag.selected.saturating_sub(1),
        Action::Down => app.dag.selected = (app.dag.selected + 1).min(n.saturating_sub(1)),
        Action::ExportDot => match (&app.ws.dag, dag_names(app)) {
            (Some(dag), Some(names)) => {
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
                let text = bnlab::network::dot::write_dot(
                    &app.session.name,
                    &names,
                    &edges,
                    labels.as_deref(),
                );
                export(app, "dag.dot", text);
            }
            _ => error(app, "no DAG yet: learn in pane 2"),
        },
        Action::ExportBif => match &app.ws.fitted {
            Some(f) => {
                let text = bnlab::network::bif::write_bif(&f.net);
                export(app, "bif", text);
            }
            None => error(app, "no fitted network: press e in pane 5 first"),
        },
        _ => {}
    }
}

fn evaluate(app: &mut App) {
    if app.running(JobKind::FitEvaluate).is_some() {
        error(app, "already fitting");
        return;
    }
    let (Some(prepared), Some(dag)) = (app.ws.prepared.clone(), app.ws.dag.clone()) else {
        error(app, "no DAG on prepared data yet");
        return;
    };
    let model = app.session.model.clone().unwrap_or(Model {
        prior: Prior::BDeu { ess: 1.0 },
        target: None,
        evidence: Vec::new(),
    });
    if !command(app, Command::FitParameters(model)) {
        return;
    }
    if app.session.split.is_some() && compute::target(&app.session).is_some() {
        command(app, Command::Evaluate);
    }
    let id = new_id(app);
    app.running.push(Running {
        id,
        kind: JobKind::FitEvaluate,
        cancel: None,
    });
    app.pending.push(JobRequest::FitEvaluate {
        id,
        session: app.session.clone(),
        data: Arc::new(prepared.prep.data.clone()),
        test: prepared.test.clone().map(Arc::new),
        dag,
    });
    info(app, "fitting and evaluating");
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
        Event::Finished { run, score, .. } => {
            p.done += 1;
            p.scores.push(score);
            clear(p, run);
        }
        Event::Failed { run, error } => {
            p.failed += 1;
            p.first_error.get_or_insert(error);
            clear(p, run);
        }
        Event::Cancelled { run } => {
            p.cancelled += 1;
            clear(p, run);
        }
    }
}

fn job_done(app: &mut App, id: u64, kind: JobKind, out: Result<JobOutput, String>) {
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
            refresh_threshold(app);
            if app.message.as_ref().is_none_or(|m| m.0 != Level::Error) {
                match warnings.first() {
                    Some(w) => error(app, format!("data ready; warning: {w}")),
                    None => info(app, "data ready"),
                }
            }
        }
        JobOutput::Learned { matrix, runs } => {
            let n = matrix.n();
            let r = app.session.results.get_or_insert_with(Results::default);
            r.edge_matrix = Some(matrix);
            r.runs = runs;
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
        } => {
            let r = app.session.results.get_or_insert_with(Results::default);
            r.parameters = Some(summary);
            let acc = confusion.as_ref().map(|c| c.accuracy());
            r.confusion = confusion.as_ref().map(Into::into);
            app.ws.fitted = Some(fitted);
            app.dirty = true;
            match acc {
                Some(a) => info(app, format!("evaluated: accuracy {:.1}%", 100.0 * a)),
                None => info(app, "fitted (no test split to evaluate on)"),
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
            let path = app.autosave_path();
            match bnlab::session::save(&app.session, &path) {
                Ok(()) => info(app, format!("autosaved to {}", path.display())),
                Err(e) => error(app, e.to_string()),
            }
            for r in &app.running {
                if let Some(c) = &r.cancel {
                    c.store(true, Ordering::Relaxed);
                }
            }
            app.quit = true;
        }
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
        Action::Save => match bnlab::session::save(&app.session, &app.path) {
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
        Action::ToggleHelp => {
            if app.pane == Pane::Help {
                app.pane = app.before_help;
            } else {
                app.before_help = app.pane;
                app.pane = Pane::Help;
            }
        }
        Action::Escape => {
            if app.edges.entry.is_some() {
                app.edges.entry = None;
            } else if app.pane == Pane::Help {
                app.pane = app.before_help;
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
            Pane::Confusion | Pane::Help => {}
        },
    }
}
