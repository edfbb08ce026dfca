//! Background work: preparation, learning and fit + evaluation run on their own threads
//! (learning on a rayon pool inside the engine); the UI pulls events and results from
//! channels between frames, so it keeps drawing and taking keys while the cores are busy.
//!
//! `update` never starts a thread: it queues a [`JobRequest`] in the app; the event loop
//! hands it to [`Jobs::spawn`], and tests run it with [`run_blocking`] instead.

use std::collections::HashSet;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::sync::mpsc::{channel, Receiver, Sender, TryRecvError};
use std::sync::Arc;
use std::time::Duration;

use super::action::{JobKind, JobMsg, JobOutput};
use crate::data::missing::Missing;
use crate::data::mixed::MixedTable;
use crate::ensemble::{Event, RunOptions};
use crate::network::dag::Dag;
use crate::network::draw::{layout_with, Spacing};
use crate::prep::observe::UnknownLabel;
use crate::prep::pipeline::resolve_columns;
use crate::prep::spec::{NodeKind, NodeSpec};
use crate::prep::view::node_views;
use crate::session::compute::{self, Prepared};
use crate::session::Session;

/// A piece of work `update` asks for. Everything it needs is owned (snapshots), so the
/// job never touches the app.
#[derive(Debug, Clone)]
pub enum JobRequest {
    /// Prepare the session's data.
    Prepare {
        /// Job id (results of older ids are dropped).
        id: u64,
        /// The session's settings.
        session: Session,
        /// The session file's directory (paths are relative to it).
        base: PathBuf,
        /// The table, when already read.
        table: Option<Arc<MixedTable>>,
    },
    /// Run the ensemble (with `missing: Em`, structural EM in every run on the training
    /// rows' missing cells, [`compute::learn_stage_with`]).
    Learn {
        /// Job id.
        id: u64,
        /// The session's settings.
        session: Session,
        /// The prepared data (shared with the app; the job learns on the training rows).
        prepared: Arc<Prepared>,
        /// Cancel flag (finished runs are kept).
        cancel: Arc<AtomicBool>,
        /// Worker threads (0 = all cores).
        threads: usize,
    },
    /// Fit parameters and evaluate (with `missing: Em`, EM for the CPTs and the test rows'
    /// missing cells as missing evidence: the session's `_with` stages).
    FitEvaluate {
        /// Job id.
        id: u64,
        /// The session's settings.
        session: Session,
        /// The prepared data (shared with the app): training rows, and test rows when the
        /// session has a split.
        prepared: Arc<Prepared>,
        /// The DAG to fit.
        dag: Dag,
        /// The whole data table, for a k-fold split's cross-validation (each fold prepares
        /// its own rows).
        table: Option<Arc<MixedTable>>,
        /// Cancel flag of the cross-validation.
        cancel: Arc<AtomicBool>,
        /// Worker threads of the folds' learning (0 = all cores).
        threads: usize,
    },
    /// Read a data file and check the session's nodes against its columns.
    LoadData {
        /// Job id.
        id: u64,
        /// The file (absolute, or relative to the working directory).
        path: PathBuf,
        /// The path to store in the session (relative to the session file when it can be).
        stored: String,
        /// The session's node specs.
        nodes: Vec<NodeSpec>,
        /// The session's missing-value rule: with [`Missing::Em`] empty cells are kept
        /// ([`MixedTable::read_allowing_missing`]), as the session's preparation reads them.
        missing: Missing,
    },
    /// Apply the session's fitted preparation and network to a CSV of new raw rows
    /// (what `bnlab predict` does with the saved session).
    Predict {
        /// Job id.
        id: u64,
        /// The session, with its computed results.
        session: Session,
        /// The session file's directory.
        base: PathBuf,
        /// The CSV of new rows.
        path: PathBuf,
    },
    /// Lay out the DAG pane's drawing ([`crate::network::draw::layout_with`]).
    Layout {
        /// Job id.
        id: u64,
        /// The graph drawn.
        graph: Dag,
        /// Its labels.
        labels: Vec<String>,
        /// The spacing.
        spacing: Spacing,
    },
}

impl JobRequest {
    /// The job's id.
    pub fn id(&self) -> u64 {
        match self {
            JobRequest::Prepare { id, .. }
            | JobRequest::Learn { id, .. }
            | JobRequest::FitEvaluate { id, .. }
            | JobRequest::LoadData { id, .. }
            | JobRequest::Predict { id, .. }
            | JobRequest::Layout { id, .. } => *id,
        }
    }

    /// The job's kind.
    pub fn kind(&self) -> JobKind {
        match self {
            JobRequest::Prepare { .. } => JobKind::Prepare,
            JobRequest::Learn { .. } => JobKind::Learn,
            JobRequest::FitEvaluate { .. } => JobKind::FitEvaluate,
            JobRequest::LoadData { .. } => JobKind::LoadData,
            JobRequest::Predict { .. } => JobKind::Predict,
            JobRequest::Layout { .. } => JobKind::Layout,
        }
    }
}

/// One slot for a kind of job of which only the newest request matters (preparation: each
/// request carries the session's settings at the time, and a newer one supersedes it). At
/// most one such job runs and one request waits: a request made while a job runs waits,
/// replacing (and so dropping) a request that was already waiting; when the running job
/// ends, the waiting request starts, and the ended job's result is stale, since a newer
/// request overtook it. (A preparation cannot be interrupted, so it is never cancelled:
/// its result is dropped.)
#[derive(Debug, Default)]
pub struct SingleJob {
    /// The id of the job started and not yet ended.
    running: Option<u64>,
    /// The newest request made while it runs.
    waiting: Option<JobRequest>,
}

impl SingleJob {
    /// Takes a new request: the request to start now when no job runs, else `None` (it
    /// waits, in place of any request already waiting).
    pub fn request(&mut self, req: JobRequest) -> Option<JobRequest> {
        if self.running.is_some() {
            self.waiting = Some(req);
            None
        } else {
            self.running = Some(req.id());
            Some(req)
        }
    }

    /// Job `id` ended. Returns whether its result is current (no newer request was made
    /// while it ran; a job this slot did not start is never current) and the waiting
    /// request to start now, if any.
    pub fn finished(&mut self, id: u64) -> (bool, Option<JobRequest>) {
        if self.running != Some(id) {
            return (false, None);
        }
        self.running = None;
        match self.waiting.take() {
            Some(next) => {
                self.running = Some(next.id());
                (false, Some(next))
            }
            None => (true, None),
        }
    }

    /// The id of the running job, if one runs.
    pub fn running(&self) -> Option<u64> {
        self.running
    }

    /// Whether a request waits for the running job to end.
    pub fn is_waiting(&self) -> bool {
        self.waiting.is_some()
    }
}

/// Runs a job on the calling thread, sending engine events to `events` if given.
#[expect(
    clippy::too_many_lines,
    reason = "not split yet (issue 31 §8): one match arm per job kind"
)]
pub fn run_blocking(
    req: JobRequest,
    events: Option<Sender<Event>>,
) -> Result<JobOutput, crate::Error> {
    match req {
        JobRequest::Prepare {
            session,
            base,
            table,
            ..
        } => (|| {
            let (table, sha256) = match table {
                // The table was loaded before; a digest the session does not hold yet (a
                // new data path clears it) is the file's, never an empty one (which landed
                // as the session's digest, and its autosave then failed `replay --check`:
                // the key monkey of issue 29 §5, seed 158).
                Some(t) => {
                    let sha = match session.data.sha256.clone() {
                        Some(h) => h,
                        None => compute::file_sha256(&compute::resolve(&base, &session.data.path))?,
                    };
                    (t, sha)
                }
                None => {
                    let loaded = compute::load_data(&session, &base)?;
                    (Arc::new(loaded.table), loaded.sha256)
                }
            };
            let prepared = compute::prepare_stage(&session, &base, &table)?;
            let truth = compute::truth_dag(&session, &base, prepared.prep.data.names())?;
            let views = Arc::new(node_views(&table, &prepared.prep.prepared)?);
            Ok(JobOutput::Prepared {
                table,
                sha256,
                prepared: Arc::new(prepared),
                truth,
                views,
            })
        })(),
        JobRequest::Learn {
            session,
            prepared,
            cancel,
            threads,
            ..
        } => {
            let options = RunOptions {
                threads,
                ..RunOptions::default()
            };
            let data = &prepared.prep.data;
            let missing = &prepared.prep.missing;
            compute::learn_stage_with(
                &session,
                data,
                missing,
                &options,
                events,
                Some(&cancel),
                None,
            )
            .map(JobOutput::Learned)
        }
        JobRequest::FitEvaluate {
            session,
            prepared,
            dag,
            table,
            cancel,
            threads,
            ..
        } => (|| {
            let data = &prepared.prep.data;
            let missing = &prepared.prep.missing;
            let (fitted, summary, em) = compute::fit_stage_with(&session, data, missing, &dag)?;
            let k_fold = session.split.as_ref().and_then(|s| s.folds()).is_some();
            let (confusion, baselines, cv) = match (&prepared.test, compute::target(&session)) {
                (_, Some(_)) if k_fold => {
                    let table = table.ok_or_else(|| {
                        crate::Error::no_data("cross-validation needs the data table: open it")
                    })?;
                    let options = RunOptions {
                        threads,
                        ..RunOptions::default()
                    };
                    let cv = compute::cv_stage(&session, &table, &dag, &options, Some(&cancel))?;
                    (Some(cv.confusion), cv.baselines, Some(cv.scores))
                }
                (Some(t), Some(target)) => (
                    Some(compute::evaluate_stage_with(
                        &session,
                        &fitted,
                        t,
                        &prepared.test_missing,
                    )?),
                    compute::baselines_stage_with(&session, &prepared, t, &target)?,
                    None,
                ),
                _ => (None, Vec::new(), None),
            };
            Ok(JobOutput::FitEvaluated {
                fitted: Box::new(fitted),
                summary,
                em: em.map(Box::new),
                confusion,
                baselines,
                cv,
            })
        })(),
        JobRequest::LoadData {
            path,
            stored,
            nodes,
            missing: rule,
            ..
        } => (|| {
            let sha256 = compute::file_sha256(&path)?;
            let table = if rule == Missing::Em {
                MixedTable::read_allowing_missing(&path)?
            } else {
                MixedTable::read(&path)?
            };
            if table.columns().is_empty() || table.rows() == 0 {
                return Err(crate::Error::no_data(format!(
                    "{} holds no data rows",
                    path.display()
                )));
            }
            let missing = unfit_nodes(&table, &nodes);
            let nodes = if nodes.is_empty() || !missing.is_empty() {
                crate::prep::spec::default_specs(&table)
            } else {
                Vec::new()
            };
            Ok(JobOutput::DataLoaded {
                table: Arc::new(table),
                sha256,
                stored,
                nodes,
                missing,
            })
        })(),
        JobRequest::Predict {
            session,
            base,
            path,
            ..
        } => (|| {
            // Unknown labels are an error naming the cell, as `bnlab predict` does by default.
            let model = compute::session_model(&session, &base)?;
            let prediction = model.predict(&path, None, None, UnknownLabel::Error)?;
            Ok(JobOutput::Predicted {
                path,
                prediction: Arc::new(prediction),
            })
        })(),
        JobRequest::Layout {
            graph,
            labels,
            spacing,
            ..
        } => {
            let layout = layout_with(&graph, &labels, spacing);
            Ok(JobOutput::LaidOut {
                key: (labels, graph.edges(), spacing),
                layout,
            })
        }
    }
}

/// The nodes of `specs` whose columns `table` lacks.
pub fn unfit_nodes(table: &MixedTable, specs: &[NodeSpec]) -> Vec<String> {
    specs
        .iter()
        .filter(|s| match &s.kind {
            NodeKind::Discrete => table.column_index(&s.name).is_none(),
            NodeKind::Continuous { columns, .. } => {
                resolve_columns(table, &s.name, columns).is_err()
            }
        })
        .map(|s| s.name.clone())
        .collect()
}

/// Stack size of a job's thread (virtual memory; only what is used is committed).
const JOB_STACK: usize = 64 << 20;

/// The message of a panic payload (`panic!` with a literal or a formatted string).
fn panic_text(p: &Box<dyn std::any::Any + Send>) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a panic".into())
}

/// How long the event forwarder lets a burst of engine events gather before passing it on
/// (less than a frame of the event loop, so the display is as fresh).
pub const FORWARD_EVERY: Duration = Duration::from_millis(40);

/// Forwards the engine events of job `id` from `events` to the event loop's channel until
/// either side closes (what a job's helper thread runs).
///
/// A fast ensemble sends thousands of events per second; waking this thread for each of
/// them took CPU from the learning workers. So it waits for an event, then lets the burst
/// gather for [`FORWARD_EVERY`] (a send to a receiver that is not waiting costs the worker
/// no wake-up), and passes the burst on [coalesced](coalesce_events).
pub fn forward_events(id: u64, events: Receiver<Event>, to: Sender<JobMsg>) {
    while let Ok(first) = events.recv() {
        let mut burst = vec![first];
        std::thread::sleep(FORWARD_EVERY);
        burst.extend(events.try_iter());
        for e in coalesce_events(burst) {
            if to.send(JobMsg::Event(id, e)).is_err() {
                return;
            }
        }
    }
}

/// A burst of engine events without the progress reports that a later event of the same
/// run supersedes (a later progress report, or the run's end): applied in order, the rest
/// leave the learning progress exactly as the whole burst does (a progress report only sets
/// its run's iteration and score, which the later event sets again or clears).
pub fn coalesce_events(burst: Vec<Event>) -> Vec<Event> {
    let mut superseded = vec![false; burst.len()];
    let mut later: HashSet<usize> = HashSet::new();
    for (i, e) in burst.iter().enumerate().rev() {
        match e {
            Event::Progress { run, .. } => superseded[i] = !later.insert(*run),
            Event::Finished { run, .. } | Event::Failed { run, .. } | Event::Cancelled { run } => {
                later.insert(*run);
            }
            Event::Planned { .. } | Event::Started { .. } => {}
        }
    }
    burst
        .into_iter()
        .zip(superseded)
        .filter_map(|(e, s)| (!s).then_some(e))
        .collect()
}

/// The running jobs of the event loop: one channel all jobs send to.
pub struct Jobs {
    tx: Sender<JobMsg>,
    rx: Receiver<JobMsg>,
}

impl Default for Jobs {
    fn default() -> Self {
        let (tx, rx) = channel();
        Jobs { tx, rx }
    }
}

impl Jobs {
    /// Starts a job on its own thread.
    pub fn spawn(&self, req: JobRequest) {
        let tx = self.tx.clone();
        let done_tx = self.tx.clone();
        let (id, kind) = (req.id(), req.kind());
        // A large stack, so that deep but valid input never overflows a worker (the
        // parsers bound their nesting; this is the margin), and every way the job can end
        // (result, error, panic) sends Done, so the loop never waits on a dead worker.
        let spawned = std::thread::Builder::new()
            .name(format!("bnlab-job-{id}"))
            .stack_size(JOB_STACK)
            .spawn(move || {
                let id = req.id();
                let kind = req.kind();
                let (etx, erx) = channel::<Event>();
                // Forward engine events as they come, from a helper thread.
                let ftx = tx.clone();
                let forward = std::thread::spawn(move || forward_events(id, erx, ftx));
                let events = (kind == JobKind::Learn).then_some(etx);
                let out = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                    run_blocking(req, events)
                }))
                .unwrap_or_else(|p| {
                    Err(crate::Error::internal(format!(
                        "the job failed unexpectedly: {}",
                        panic_text(&p)
                    )))
                });
                let _ = forward.join();
                let _ = tx.send(JobMsg::Done(id, kind, out));
            });
        if let Err(e) = spawned {
            let _ = done_tx.send(JobMsg::Done(
                id,
                kind,
                Err(crate::Error::internal(format!(
                    "could not start the job: {e}"
                ))),
            ));
        }
    }

    /// Messages that arrived since the last call (at most `max`, so a flood of events
    /// cannot starve the drawing).
    pub fn drain(&self, max: usize) -> Vec<JobMsg> {
        let mut v = Vec::new();
        while v.len() < max {
            match self.rx.try_recv() {
                Ok(m) => v.push(m),
                Err(TryRecvError::Empty) | Err(TryRecvError::Disconnected) => break,
            }
        }
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::score::CacheStats;

    fn progress(run: usize, iteration: usize) -> Event {
        Event::Progress {
            run,
            iteration,
            score: -(iteration as f64),
        }
    }

    fn finished(run: usize) -> Event {
        Event::Finished {
            run,
            score: -1.0,
            arcs: vec![(0, 1)],
            seconds: 0.5,
            cache: CacheStats::default(),
        }
    }

    #[test]
    fn a_burst_keeps_only_the_progress_no_later_event_of_its_run_supersedes() {
        let burst = vec![
            Event::Planned { runs: 4 },
            Event::Started { run: 0, worker: 0 },
            progress(0, 1),
            Event::Started { run: 1, worker: 1 },
            progress(1, 1),
            progress(0, 2),
            finished(0),
            progress(1, 2),
            Event::Started { run: 2, worker: 0 },
            progress(2, 1),
            Event::Cancelled { run: 1 },
            progress(3, 1),
        ];
        // Run 0's two reports go (it finished after them), run 1's two go (cancelled
        // after them); run 2's and run 3's last reports stay.
        let want = vec![
            Event::Planned { runs: 4 },
            Event::Started { run: 0, worker: 0 },
            Event::Started { run: 1, worker: 1 },
            finished(0),
            Event::Started { run: 2, worker: 0 },
            progress(2, 1),
            Event::Cancelled { run: 1 },
            progress(3, 1),
        ];
        assert_eq!(coalesce_events(burst.clone()), want);
        // Coalescing again changes nothing; a burst of one report of each run keeps all.
        assert_eq!(coalesce_events(want.clone()), want);
        let one_each: Vec<Event> = (0..5).map(|r| progress(r, 3)).collect();
        assert_eq!(coalesce_events(one_each.clone()), one_each);
        // The newest of a run's reports is the one kept.
        assert_eq!(
            coalesce_events(vec![progress(7, 1), progress(7, 5), progress(7, 3)]),
            vec![progress(7, 3)]
        );
    }

    #[test]
    fn the_forwarder_passes_every_run_end_and_the_last_report() {
        let (etx, erx) = channel();
        let (tx, rx) = channel();
        let forward = std::thread::spawn(move || forward_events(9, erx, tx));
        let mut sent = vec![Event::Planned { runs: 300 }];
        for run in 0..300 {
            sent.push(Event::Started { run, worker: 0 });
            sent.push(progress(run, 1));
            sent.push(finished(run));
        }
        sent.push(Event::Started {
            run: 300,
            worker: 1,
        });
        sent.push(progress(300, 4));
        for e in sent.clone() {
            etx.send(e).unwrap();
        }
        drop(etx);
        forward.join().unwrap();
        let got: Vec<Event> = rx
            .try_iter()
            .map(|m| match m {
                JobMsg::Event(9, e) => e,
                _ => panic!("not an event of job 9"),
            })
            .collect();
        // Whatever the bursts were, the runs' reports before their ends are gone and
        // everything else arrives in order.
        let want: Vec<Event> = sent
            .into_iter()
            .filter(|e| !matches!(e, Event::Progress { run, .. } if *run < 300))
            .collect();
        assert_eq!(got, want);
    }
}
