//! Coalesced progress events (issue 30 §3): the event forwarder drops progress reports that
//! a later event of the same run supersedes; the learning progress the app ends with (runs
//! done, failed, stopped, never started, every score and duration, what each worker shows)
//! must be exactly the one the whole stream gives.

use super::*;
use bnlab::ensemble::Event;
use bnlab::network::sample::rng_from_seed;
use bnlab::score::CacheStats;
use bnlab::tui::app::LearnProgress;
use bnlab::tui::jobs::{coalesce_events, forward_events, JobRequest};
use rand::Rng;

/// What the Learn pane shows of a progress record (everything but the clock readings).
#[derive(Debug, PartialEq)]
struct Shown {
    total: usize,
    done: usize,
    failed: usize,
    stopped: usize,
    never_started: usize,
    scores: Vec<f64>,
    durations: Vec<f64>,
    workers: Vec<Option<(usize, usize, Option<f64>)>>,
    first_error: Option<String>,
}

fn shown(p: &LearnProgress) -> Shown {
    Shown {
        total: p.total,
        done: p.done,
        failed: p.failed,
        stopped: p.stopped,
        never_started: p.never_started,
        scores: p.scores.clone(),
        durations: p.durations.clone(),
        workers: p
            .workers
            .iter()
            .map(|w| w.map(|w| (w.run, w.iteration, w.score)))
            .collect(),
        first_error: p.first_error.clone(),
    }
}

/// The CAR app with a learning job requested (its progress record fresh) and the request.
fn learning(dir: &Path) -> (App, JobRequest) {
    let mut app = opened(dir, false);
    update(&mut app, Action::Goto(Pane::Learn));
    update(&mut app, Action::Apply);
    assert_eq!(app.pending.len(), 1, "{:?}", app.message);
    let req = app.pending.remove(0);
    (app, req)
}

/// `events` through the real forwarder thread (its bursts as they fall).
fn forwarded(id: u64, events: &[Event]) -> Vec<Event> {
    let (etx, erx) = channel();
    let (tx, rx) = channel();
    let forward = std::thread::spawn(move || forward_events(id, erx, tx));
    for e in events {
        etx.send(e.clone()).unwrap();
    }
    drop(etx);
    forward.join().unwrap();
    rx.try_iter()
        .map(|m| match m {
            JobMsg::Event(i, e) if i == id => e,
            _ => panic!("not an event of job {id}"),
        })
        .collect()
}

#[test]
fn a_real_learning_through_the_forwarder_ends_with_the_same_progress_and_results() {
    let dir = tempfile::tempdir().unwrap();
    // The whole stream of a real learning job (8 bootstrap runs of hc on CAR), applied as is.
    let (mut whole, req) = learning(dir.path());
    let (id, kind) = (req.id(), req.kind());
    let (tx, rx) = channel();
    let out = run_blocking(req, Some(tx));
    let events: Vec<Event> = rx.try_iter().collect();
    assert!(events.len() > 2 * 8, "{} events", events.len());
    for e in events.clone() {
        update(&mut whole, Action::Job(JobMsg::Event(id, e)));
    }
    let whole_progress = shown(whole.learn.progress.as_ref().unwrap());
    assert_eq!((whole_progress.total, whole_progress.done), (8, 8));
    update(&mut whole, Action::Job(JobMsg::Done(id, kind, out)));
    // The same stream through the forwarder, into a second app in the same state.
    let dir2 = tempfile::tempdir().unwrap();
    let (mut coalesced, req2) = learning(dir2.path());
    let (id2, kind2) = (req2.id(), req2.kind());
    let passed = forwarded(id2, &events);
    assert!(passed.len() <= events.len());
    for e in passed {
        update(&mut coalesced, Action::Job(JobMsg::Event(id2, e)));
    }
    assert_eq!(
        shown(coalesced.learn.progress.as_ref().unwrap()),
        whole_progress
    );
    let out2 = run_blocking(req2, None);
    update(&mut coalesced, Action::Job(JobMsg::Done(id2, kind2, out2)));
    let (a, b) = (
        whole.session.results.as_ref().unwrap(),
        coalesced.session.results.as_ref().unwrap(),
    );
    assert_eq!(a.edge_matrix, b.edge_matrix);
    assert_eq!(a.runs, b.runs);
}

/// A seeded stream of engine events as `workers` workers send them: runs started in order,
/// each with up to 5 progress reports, ending finished, failed, or (after `cancel_after`
/// events) cancelled, the runs never started cancelled too.
fn synthetic_stream(seed: u64, runs: usize, workers: usize, cancel_after: usize) -> Vec<Event> {
    let mut rng = rng_from_seed(seed);
    let mut out = vec![Event::Planned { runs }];
    let mut next = 0;
    // Per worker: its run and the reports it has still to send.
    let mut busy: Vec<Option<(usize, usize)>> = vec![None; workers];
    loop {
        if out.len() >= cancel_after {
            for b in busy.iter_mut() {
                if let Some((run, _)) = b.take() {
                    out.push(Event::Cancelled { run });
                }
            }
            for run in next..runs {
                out.push(Event::Cancelled { run });
            }
            break;
        }
        let w = rng.random_range(0..workers);
        match busy[w] {
            None if next < runs => {
                out.push(Event::Started {
                    run: next,
                    worker: w,
                });
                busy[w] = Some((next, rng.random_range(0..=5)));
                next += 1;
            }
            None => {
                if busy.iter().all(|b| b.is_none()) {
                    break;
                }
            }
            Some((run, 0)) => {
                busy[w] = None;
                out.push(if rng.random_range(0..10) == 0 {
                    Event::Failed {
                        run,
                        error: format!("run {run} failed"),
                    }
                } else {
                    Event::Finished {
                        run,
                        score: -(run as f64) - 0.5,
                        arcs: vec![(0, 1)],
                        seconds: run as f64 / 100.0,
                        cache: CacheStats::default(),
                    }
                });
            }
            Some((run, left)) => {
                busy[w] = Some((run, left - 1));
                out.push(Event::Progress {
                    run,
                    iteration: 10 - left,
                    score: -(left as f64),
                });
            }
        }
    }
    out
}

#[test]
fn coalesced_bursts_of_seeded_streams_leave_the_progress_of_the_whole_stream() {
    let dir = tempfile::tempdir().unwrap();
    let (mut app, req) = learning(dir.path());
    let id = req.id();
    let fresh = app.learn.progress.clone().unwrap();
    let mut rng = rng_from_seed(11);
    let mut dropped = 0;
    for case in 0..60u64 {
        let workers = 1 + (case as usize % 4);
        let runs = 5 + (case as usize * 7) % 40;
        // Half the streams are cancelled part way (some runs stopped, some never started).
        let cancel_after = if case % 2 == 0 {
            usize::MAX
        } else {
            10 + case as usize
        };
        let stream = synthetic_stream(case, runs, workers, cancel_after);
        let mut apply = |events: Vec<Event>| {
            app.learn.progress = Some(fresh.clone());
            for e in events {
                update(&mut app, Action::Job(JobMsg::Event(id, e)));
            }
            shown(app.learn.progress.as_ref().unwrap())
        };
        let want = apply(stream.clone());
        // Cut into random bursts, each coalesced on its own, as the forwarder does.
        let mut coalesced = Vec::new();
        let mut rest = stream.as_slice();
        while !rest.is_empty() {
            let k = rng.random_range(1..=rest.len().min(30));
            coalesced.extend(coalesce_events(rest[..k].to_vec()));
            rest = &rest[k..];
        }
        dropped += stream.len() - coalesced.len();
        let got = apply(coalesced);
        assert_eq!(got, want, "case {case}: {workers} workers, {runs} runs");
        let ended = want.done + want.failed + want.stopped + want.never_started;
        assert_eq!(ended, runs, "case {case}: every run ends once");
        // One burst of the whole stream.
        assert_eq!(
            apply(coalesce_events(stream)),
            want,
            "case {case}, one burst"
        );
    }
    assert!(dropped > 100, "the streams gave coalescing work: {dropped}");
}
