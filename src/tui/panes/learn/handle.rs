//! The Learn pane: the learning settings form (a draft until Enter), starting and cancelling
//! the learning job, and its live progress from the engine's events.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

use crate::ensemble::{Event, Roots, Subsets};
use crate::score::ScoreKind;
use crate::session::commands::Command;
use crate::session::model::Learning;

use crate::tui::action::Action;
use crate::tui::action::JobKind;
use crate::tui::app::{App, LearnField, LearnProgress, WorkerState};
use crate::tui::jobs::JobRequest;
use crate::tui::ops::common::{command, error, info, register_job, step_index, try_command};

/// The bootstrap resamples a learner that takes no root gets by default.
pub const DEFAULT_BOOTSTRAP: usize = 20;

/// Whether the settings plan a single run (the edge matrix would be all 0 % or 100 %).
fn single_run(l: &Learning) -> bool {
    (l.runs.roots == Roots::Default || !crate::ensemble::plan::takes_root(&l.runs.algo))
        && l.runs.restarts <= 1
        && l.runs.bootstrap.is_none()
        && l.runs.subsets == Subsets::All
}

/// Makes a single-run plan an ensemble, as an ensemble tool should default to: the default
/// ensemble's runs for its learner ([`Learning::default_ensemble`]), every root for a learner
/// that takes one, else [`DEFAULT_BOOTSTRAP`] bootstrap resamples.
fn ensemble_default(l: &mut Learning) {
    if !single_run(l) {
        return;
    }
    let default = Learning::default_ensemble();
    if l.runs.algo.name() == default.runs.algo.name() {
        l.runs.restarts = default.runs.restarts;
    } else if crate::ensemble::plan::takes_root(&l.runs.algo) {
        l.runs.roots = Roots::All;
    } else {
        l.runs.bootstrap = Some(DEFAULT_BOOTSTRAP);
    }
}

/// The scores the form cycles through.
const SCORES: [ScoreKind; 5] = [
    ScoreKind::Bic,
    ScoreKind::Aic,
    ScoreKind::K2,
    ScoreKind::BDeu { ess: 1.0 },
    ScoreKind::LogLik,
];

/// Steps the selected field of the form up or down.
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
            // The registry's learners in its order.
            let learners = &crate::learn::LEARNERS;
            let i = learners
                .iter()
                .position(|x| x.name() == l.runs.algo.name())
                .unwrap_or(0);
            l.runs.algo = learners[step_index(i, learners.len(), up)].defaults();
            // nb / tan classify the session's evaluation target.
            if let Some(t) = crate::session::compute::target(&app.session) {
                l.runs.algo.set_class_target(&t);
            }
            // Settings the new learner does not take go back to their defaults (the plan
            // would be refused otherwise; `learn::options`).
            if !l
                .runs
                .algo
                .accepts(crate::learn::options::Opt::EnsembleRoots)
            {
                l.runs.roots = Roots::Default;
            }
            if !l
                .runs
                .algo
                .accepts(crate::learn::options::Opt::EnsembleRestarts)
            {
                l.runs.restarts = 1;
            }
            // A learner without roots would otherwise plan a single run.
            ensemble_default(&mut l);
        }
        LearnField::Score => {
            let i = SCORES
                .iter()
                .position(|s| std::mem::discriminant(s) == std::mem::discriminant(&l.runs.score))
                .unwrap_or(0);
            l.runs.score = SCORES[step_index(i, SCORES.len(), up)];
        }
        LearnField::Roots => {
            l.runs.roots = match l.runs.roots {
                Roots::Default => Roots::All,
                _ => Roots::Default,
            }
        }
        LearnField::Restarts => {
            l.runs.restarts = if up {
                l.runs.restarts + 1
            } else {
                l.runs.restarts.saturating_sub(1).max(1)
            }
        }
        LearnField::Bootstrap => {
            const B: [Option<usize>; 5] = [None, Some(10), Some(20), Some(50), Some(100)];
            // An unlisted value steps to None (down) or 10 (up).
            let i = B
                .iter()
                .position(|x| *x == l.runs.bootstrap)
                .unwrap_or(if up { 0 } else { 1 });
            l.runs.bootstrap = B[step_index(i, B.len(), up)];
        }
        LearnField::Subsets => {
            // All, Cover(n-1), ..., Cover(3), All ...
            let sizes: Vec<Subsets> = std::iter::once(Subsets::All)
                .chain((3..n).rev().map(|size| Subsets::Cover { size }))
                .collect();
            let i = sizes.iter().position(|x| *x == l.runs.subsets).unwrap_or(0);
            l.runs.subsets = sizes[step_index(i, sizes.len(), up)].clone();
        }
        LearnField::Threads => {}
    }
    app.learn.draft = Some(l);
}

/// Applies the draft and queues the learning job.
fn start_learning(app: &mut App) {
    if app.running(JobKind::Learn).is_some() {
        error(app, "learning is already running (x cancels)");
        return;
    }
    let Some(prepared) = app.ws.prepared.clone() else {
        error(
            app,
            "the data is not prepared yet: wait for 'data ready', or Enter in pane 1 prepares it",
        );
        return;
    };
    let draft = app.learning_draft();
    if app.session.learning.as_ref() != Some(&draft) {
        if let Err(e) = try_command(app, Command::SetLearning(draft)) {
            // A refused parameter: the selection goes to its field (a learner's own
            // parameter to the algorithm), the status line says the value and what it takes.
            if let Some(pe) = e.param_error() {
                let field = LearnField::ALL
                    .iter()
                    .position(|f| f.label() == pe.param)
                    .or_else(|| (pe.owner != "ensemble").then_some(0));
                if let Some(i) = field {
                    app.learn.field = i;
                }
            }
            return;
        }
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
        prepared,
        cancel,
        threads: app.learn.threads,
    });
    info(app, "learning started");
}

/// Handles an action of the Learn pane.
pub(crate) fn learn_action(app: &mut App, a: &Action) {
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

/// Updates the learning progress with an engine event of the running learn job.
pub(crate) fn learn_event(app: &mut App, e: Event) {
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
