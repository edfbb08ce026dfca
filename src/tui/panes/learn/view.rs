//! The Learn pane's view state: the form's field, the threads, the draft settings and the live
//! progress of a learning job (with its ETA).
//!
//! A leaf module (issue 31 §4): it imports the library and `tui::action` only, never
//! `tui::app`, `tui::ops` or a pane's folder (`app` holds the views by importing it).

use std::time::Instant;

use crate::session::model::Learning;

/// One learning field of the Learn pane form.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LearnField {
    /// The algorithm.
    Algo,
    /// The score.
    Score,
    /// Roots.
    Roots,
    /// Restarts.
    Restarts,
    /// Bootstrap resamples.
    Bootstrap,
    /// Node subsets.
    Subsets,
    /// Worker threads.
    Threads,
}

impl LearnField {
    /// Form order.
    pub const ALL: [LearnField; 7] = [
        LearnField::Algo,
        LearnField::Score,
        LearnField::Roots,
        LearnField::Restarts,
        LearnField::Bootstrap,
        LearnField::Subsets,
        LearnField::Threads,
    ];

    /// The label.
    pub fn label(self) -> &'static str {
        match self {
            LearnField::Algo => "algorithm",
            LearnField::Score => "score",
            LearnField::Roots => "roots",
            LearnField::Restarts => "restarts",
            LearnField::Bootstrap => "bootstrap",
            LearnField::Subsets => "subsets",
            LearnField::Threads => "threads",
        }
    }
}

/// What a worker is doing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorkerState {
    /// The run.
    pub run: usize,
    /// The learner's last reported iteration.
    pub iteration: usize,
    /// The learner's last reported score.
    pub score: Option<f64>,
    /// When the run started.
    pub started: Instant,
}

/// Live progress of a learning job.
#[derive(Debug, Clone)]
pub struct LearnProgress {
    /// When it started.
    pub started: Instant,
    /// Runs planned (0 until the plan event).
    pub total: usize,
    /// Runs finished.
    pub done: usize,
    /// Runs failed.
    pub failed: usize,
    /// Runs a cancel stopped while they ran.
    pub stopped: usize,
    /// Runs a cancel stopped before they started.
    pub never_started: usize,
    /// Wall times of the finished runs (seconds), for the ETA.
    pub durations: Vec<f64>,
    /// Per worker: current run.
    pub workers: Vec<Option<WorkerState>>,
    /// Scores of the finished runs, in finishing order.
    pub scores: Vec<f64>,
    /// The first failure message.
    pub first_error: Option<String>,
}

impl LearnProgress {
    /// A fresh progress record.
    pub fn new(started: Instant) -> Self {
        LearnProgress {
            started,
            total: 0,
            done: 0,
            failed: 0,
            stopped: 0,
            never_started: 0,
            durations: Vec::new(),
            workers: Vec::new(),
            scores: Vec::new(),
            first_error: None,
        }
    }

    /// The best finished score.
    pub fn best(&self) -> Option<f64> {
        self.scores.iter().copied().reduce(f64::max)
    }

    /// Runs cancelled (stopped while running or before starting).
    pub fn cancelled(&self) -> usize {
        self.stopped + self.never_started
    }

    /// Seconds until the last run ends, estimated from the finished runs' durations and the
    /// runs left (`None` before any run finished).
    ///
    /// A run in progress for `t` seconds is expected to last as long as the mean of the
    /// finished durations longer than `t` (a run already slower than every finished one: `t`
    /// plus the mean duration). The first runs to finish are the short ones, so the mean
    /// duration of a queued run counts the running runs at their expected lengths too
    /// (otherwise it is too small early on). The queued runs are then handed to the workers
    /// as they become free, as the runner does; the ETA is when the last one ends.
    pub fn eta(&self, now: Instant) -> Option<f64> {
        if self.durations.is_empty() {
            return None;
        }
        let mean = self.durations.iter().sum::<f64>() / self.durations.len() as f64;
        // (elapsed, expected length) of each running run.
        let running: Vec<(f64, f64)> = self
            .workers
            .iter()
            .flatten()
            .map(|w| {
                let t = now.saturating_duration_since(w.started).as_secs_f64();
                let (sum, n) = self
                    .durations
                    .iter()
                    .filter(|&&d| d > t)
                    .fold((0.0, 0usize), |(s, n), &d| (s + d, n + 1));
                let full = if n == 0 { t + mean } else { sum / n as f64 };
                (t, full)
            })
            .collect();
        let known = self.durations.iter().sum::<f64>() + running.iter().map(|r| r.1).sum::<f64>();
        let per_run = known / (self.durations.len() + running.len()) as f64;
        let ended = self.done + self.failed + self.cancelled();
        let queued = self.total.saturating_sub(ended + running.len());
        // Each worker is free after its run's expected remainder; queued runs go to the
        // first free worker, as the runner hands them out.
        let mut free: Vec<f64> = running.iter().map(|&(t, full)| full - t).collect();
        free.resize(self.workers.len().max(1).max(free.len()), 0.0);
        Some(finish_time(free, queued, per_run))
    }
}

/// When the last of `queued` runs of `per_run` seconds ends on workers free after `free`
/// seconds, each taking the next run when it is free.
fn finish_time(mut free: Vec<f64>, mut queued: usize, per_run: f64) -> f64 {
    free.sort_by(f64::total_cmp);
    // One by one until the workers' free times are within a run of each other (the loop is
    // bounded by the spread over the run length)...
    while queued > 0 && free[free.len() - 1] - free[0] > per_run {
        free[0] += per_run;
        queued -= 1;
        free.sort_by(f64::total_cmp);
    }
    // ...then round by round: each worker takes queued / w runs, the first ones one more.
    let w = free.len();
    let (rounds, extra) = (queued / w, queued % w);
    free.iter()
        .enumerate()
        .map(|(i, &f)| f + (rounds + usize::from(i < extra)) as f64 * per_run)
        .fold(0.0, f64::max)
}

/// View state of the Learn pane (its default: 2 worker threads).
#[derive(Debug, Clone)]
pub struct LearnView {
    /// Selected form field.
    pub field: usize,
    /// Worker threads for runs (0: all cores).
    pub threads: usize,
    /// Live progress (the last run's stays visible).
    pub progress: Option<LearnProgress>,
    /// Edited (not yet applied) learning settings.
    pub draft: Option<Learning>,
}

impl Default for LearnView {
    fn default() -> Self {
        LearnView {
            field: 0,
            threads: 2,
            progress: None,
            draft: None,
        }
    }
}
