//! The TUI at scale (bnlab issue 30 §3): a session of the 200-node network of
//! benches/README.md (`alarm_like(200, 300, 3)`, 20 000 rows sampled with seed 1) with a
//! 1 000-run edge matrix, driven through the update loop and drawn with ratatui's
//! `TestBackend`. `cargo bench --bench tui`; figures in benches/README.md ("The TUI at
//! scale").
//!
//! The edge matrix is synthetic but shaped like a real ensemble's: 1 000 runs, each the true
//! DAG with every arc dropped with probability 0.15 and reversed with probability 0.1 (when
//! that keeps it acyclic), plus 40 random extra arcs between nodes at most 8 apart, so
//! shares spread over the whole `[0, 1]` range (a real 1 000-run ensemble at 200 nodes
//! takes minutes; this takes a second). The data are prepared by the app's own prepare job.
//!
//! Measured:
//! - `threshold step`: one `Action::Threshold(±1)` through `update` (new DAG, new score)
//!   and the next frame of the DAG pane at 80x24 (new layout, new drawing);
//!   `... background layout`: the same step and frame with the layout laid out by a job
//!   (not run), i.e. what the UI thread does;
//! - `draw`: one frame of the Edges and of the DAG pane at 80x24 and at 200x60 (the DAG and
//!   its layout unchanged between frames, as while the user moves the cursor);
//! - `progress` (not criterion; printed): a fast ensemble (CAR, 12 nodes, 1 000 rows, hc
//!   with bootstrap resamples, `TUI_BENCH_RUNS` runs, default 3 000, 2 threads) learnt by
//!   the app's own learn job, once with no event consumer (`run_blocking(req, None)`) and
//!   once through `Jobs::spawn` with a consumer that drains, updates and draws the Learn pane
//!   every 80 ms as the event loop does, and once with no events but the Learn pane drawn
//!   every 80 ms meanwhile (the drawing's share, apart from the events'), alternating
//!   `TUI_BENCH_ROUNDS` times (default 5); it prints the median wall time of each and their
//!   ratios, and how long after the learning ended the consumer saw it end (the backlog of
//!   events).
//!
//! - `background layout` (not criterion; printed): the event loop's setting
//!   (`DagView::background`, issue 30 §3), `TUI_BENCH_ROUNDS` slider steps (default 10):
//!   the first DAG-pane frame after a step (the list view, the layout asked for), a key
//!   (↓ and ↑) while the layout job runs on another thread, the frames drawn meanwhile
//!   (every 20 ms), the job's time (when the drawing lands) and the first frame after it.
//!
//! `TUI_BENCH_ONLY=frames|layout|progress` runs one part.

// Benches may panic on a broken fixture, and `criterion_main!` writes an undocumented `main` (Cargo.toml [lints]).
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::too_many_lines,
    missing_docs
)]

use std::path::{Path, PathBuf};
use std::sync::mpsc::{channel, TryRecvError};
use std::time::{Duration, Instant};

use bnlab::ensemble::edge_matrix::RunArcs;
use bnlab::ensemble::RunSettings;
use bnlab::ensemble::{EdgeMatrix, Weighting};
use bnlab::learn::Algo;
use bnlab::network::bayesnet::BayesNet;
use bnlab::network::dag::Dag;
use bnlab::network::sample::rng_from_seed;
use bnlab::prep::spec::NodeSpec;
use bnlab::score::ScoreKind;
use bnlab::session::model::{DataSource, Edges, Learning, Results, Session, Stage};
use bnlab::tui::action::{Action, JobMsg, Pane};
use bnlab::tui::app::App;
use bnlab::tui::jobs::{forward_events, run_blocking};
use bnlab::tui::update::update;
use criterion::{criterion_group, criterion_main, Criterion};
use rand::Rng;
use ratatui::backend::TestBackend;
use ratatui::Terminal;

#[path = "support/random_net.rs"]
mod random_net;

/// An environment variable, parsed, or its default.
fn env_or<T: std::str::FromStr>(name: &str, default: T) -> T {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// A session over `net`'s nodes (all discrete) reading `data.csv` in `dir` (`rows` rows),
/// learning hc on `runs` bootstrap resamples.
fn session(dir: &Path, net: &BayesNet, rows: usize, runs: usize) -> PathBuf {
    let data = bnlab::network::sample::sample(net, rows, 1).expect("sampling");
    let mut text = Vec::new();
    bnlab::data::csv::write_discrete(&data, &mut text).expect("csv");
    std::fs::write(dir.join("data.csv"), text).expect("writing the CSV");
    let s = Session {
        version: bnlab::session::VERSION,
        name: "bench".into(),
        seed: 5,
        data: DataSource {
            path: "data.csv".into(),
            sha256: None,
        },
        missing: Default::default(),
        nodes: data.names().iter().map(NodeSpec::discrete).collect(),
        split: None,
        truth: None,
        reference: None,
        learning: Some(Learning {
            runs: RunSettings {
                bootstrap: Some(runs),
                ..RunSettings::single(Algo::from_name("hc").expect("hc"), ScoreKind::Bic)
            },
            forbidden: vec![],
            required: vec![],
            max_parents: None,
            weighting: Default::default(),
            counting: Default::default(),
            gaussian_into_discrete: false,
            em: None,
        }),
        edges: Edges::default(),
        model: None,
        results: None,
        history: vec![],
        redo: vec![],
    };
    let path = dir.join("bench.ron");
    bnlab::session::save(&s, &path).expect("saving the session");
    path
}

/// Runs every queued job to the end on this thread, feeding events and results back.
fn drive(app: &mut App) {
    while !app.pending.is_empty() {
        let req = app.pending.remove(0);
        let (id, kind) = (req.id(), req.kind());
        let (tx, rx) = channel();
        let out = run_blocking(req, Some(tx));
        for e in rx.try_iter() {
            update(app, Action::Job(JobMsg::Event(id, e)));
        }
        update(app, Action::Job(JobMsg::Done(id, kind, out)));
    }
}

/// The app opened on the session at `path`, its data prepared.
fn opened(path: &Path) -> App {
    let mut app = App::new(bnlab::session::load(path).expect("session"), path.into());
    app.color = true;
    update(&mut app, Action::Open);
    drive(&mut app);
    assert!(app.ws.prepared.is_some(), "prepared: {:?}", app.message);
    app
}

/// The synthetic 1 000-run edge matrix around `truth` (see the module docs).
fn synthetic_matrix(truth: &Dag, names: &[String], runs: usize) -> EdgeMatrix {
    let n = truth.n();
    let mut rng = rng_from_seed(7);
    let subset: Vec<usize> = (0..n).collect();
    // Each true arc is found with its own probability and reversed with another; a pool of
    // 200 spurious arcs between near nodes each turns up with its own probability.
    let truth_arcs: Vec<(usize, usize, f64, f64)> = truth
        .edges()
        .into_iter()
        .map(|(a, b)| (a, b, rng.random_range(0.2..1.0), rng.random_range(0.0..0.5)))
        .collect();
    let spurious: Vec<(usize, usize, f64)> = (0..200)
        .map(|_| {
            let a = rng.random_range(0..n - 1);
            let b = (a + rng.random_range(1..=8)).min(n - 1);
            let (a, b) = if rng.random::<bool>() { (a, b) } else { (b, a) };
            (a, b, rng.random_range(0.0..0.7))
        })
        .collect();
    let mut all = Vec::with_capacity(runs);
    for _ in 0..runs {
        let mut d = Dag::new(n);
        for &(a, b, found, reversed) in &truth_arcs {
            if rng.random::<f64>() >= found {
                continue;
            }
            let (a, b) = if rng.random::<f64>() < reversed {
                (b, a)
            } else {
                (a, b)
            };
            if d.try_add_edge(a, b).is_err() {
                let _ = d.try_add_edge(b, a);
            }
        }
        for &(a, b, p) in &spurious {
            if a != b && rng.random::<f64>() < p && !d.has_edge(b, a) {
                let _ = d.try_add_edge(a, b);
            }
        }
        all.push(RunArcs::from_dag(&d, &subset, 0, 0.0));
    }
    EdgeMatrix::from_runs(names.to_vec(), &all, Weighting::Uniform).expect("matrix")
}

/// A test terminal of `w`×`h`.
fn terminal(w: u16, h: u16) -> Terminal<TestBackend> {
    Terminal::new(TestBackend::new(w, h)).expect("terminal")
}

/// One frame of the app on `t`.
fn frame(t: &mut Terminal<TestBackend>, app: &App) {
    t.draw(|f| bnlab::tui::panes::draw(f, app)).expect("draw");
}

/// The app on the 200-node session with the synthetic matrix, on the Edges pane.
fn big_app(dir: &Path) -> App {
    let net = random_net::alarm_like(200, 300, 3);
    let path = session(dir, &net, 20_000, 1000);
    let mut app = opened(&path);
    let names = app
        .ws
        .prepared
        .as_ref()
        .expect("prepared")
        .prep
        .data
        .names()
        .to_vec();
    let t0 = Instant::now();
    let m = synthetic_matrix(&net.dag, &names, 1000);
    eprintln!("synthetic matrix: {:.2} s", t0.elapsed().as_secs_f64());
    let mut r = Results::stale_from(Stage::Prepare);
    if let Some(old) = app.session.results.take() {
        r = old;
    }
    r.computed(Stage::Learn);
    r.edge_matrix = Some(m);
    r.runs = (1000, 1000);
    app.session.results = Some(r);
    update(&mut app, Action::Goto(Pane::Edges));
    update(&mut app, Action::Threshold(0));
    let r = app.session.results.as_ref().expect("results");
    eprintln!(
        "200 nodes, threshold {:?}: {} arcs, score {:?}",
        app.session.edges.threshold,
        r.dag.len(),
        r.score
    );
    assert!(r.score.is_some() && !r.dag.is_empty(), "{:?}", app.message);
    app
}

fn frames(c: &mut Criterion) {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut app = big_app(dir.path());
    let mut t = terminal(80, 24);
    let mut g = c.benchmark_group("tui200");
    g.sample_size(20);
    // One slider step (on the Edges pane, where the slider is) and the frame after it: the
    // threshold goes back and forth between two values, so every step changes the DAG.
    // "+ DAG frame" then draws the DAG pane (its new layout), as a user does who steps the
    // slider and looks at the drawing.
    update(&mut app, Action::Goto(Pane::Edges));
    let mut up = true;
    let arcs0 = app.session.results.as_ref().map(|r| r.dag.len());
    update(&mut app, Action::Threshold(1));
    let arcs1 = app.session.results.as_ref().map(|r| r.dag.len());
    update(&mut app, Action::Threshold(-1));
    assert_ne!(arcs0, arcs1, "a step changes the DAG");
    let mut step = |app: &mut App| {
        update(app, Action::Threshold(if up { 1 } else { -1 }));
        up = !up;
    };
    g.bench_function("threshold step (update only)", |b| {
        b.iter(|| step(&mut app))
    });
    g.bench_function("threshold step + Edges frame 80x24", |b| {
        b.iter(|| {
            step(&mut app);
            frame(&mut t, &app);
        })
    });
    g.bench_function("threshold step + DAG frame 80x24", |b| {
        b.iter(|| {
            step(&mut app);
            update(&mut app, Action::Goto(Pane::Dag));
            frame(&mut t, &app);
            update(&mut app, Action::Goto(Pane::Edges));
        })
    });
    // The same with the event loop's setting: the new layout is asked for and laid out by a
    // job (not run here), so this is what the UI thread does for the first frame of a new
    // DAG (the list view meanwhile); `layout` below times the job.
    app.dag.background = true;
    g.bench_function("threshold step + DAG frame 80x24, background layout", |b| {
        b.iter(|| {
            step(&mut app);
            update(&mut app, Action::Goto(Pane::Dag));
            frame(&mut t, &app);
            update(&mut app, Action::Goto(Pane::Edges));
        })
    });
    app.dag.background = false;
    for (pane, label) in [(Pane::Edges, "Edges"), (Pane::Dag, "DAG")] {
        update(&mut app, Action::Goto(pane));
        for (w, h) in [(80u16, 24u16), (200, 60)] {
            let mut t = terminal(w, h);
            frame(&mut t, &app);
            g.bench_function(format!("draw {label} {w}x{h}"), |b| {
                b.iter(|| frame(&mut t, &app))
            });
        }
    }
    g.finish();
}

/// The background layout (printed; see the module docs): per slider step, the first DAG
/// frame (the list, the layout asked for), a key while the layout job runs on another
/// thread, the frames drawn meanwhile, how long the job takes, and the first frame after it
/// lands.
fn background_layout() {
    let rounds: usize = env_or("TUI_BENCH_ROUNDS", 10);
    let dir = tempfile::tempdir().expect("tempdir");
    let mut app = big_app(dir.path());
    app.dag.background = true;
    let mut t = terminal(80, 24);
    let ms = |t0: Instant| t0.elapsed().as_secs_f64() * 1e3;
    let (mut first, mut key, mut during, mut job, mut landed) =
        (vec![], vec![], vec![], vec![], vec![]);
    for round in 0..rounds {
        update(&mut app, Action::Goto(Pane::Edges));
        update(
            &mut app,
            Action::Threshold(if round % 2 == 0 { 1 } else { -1 }),
        );
        update(&mut app, Action::Goto(Pane::Dag));
        let t0 = Instant::now();
        frame(&mut t, &app);
        first.push(ms(t0));
        update(&mut app, Action::Tick);
        assert_eq!(app.pending.len(), 1, "one layout job queued");
        let req = app.pending.remove(0);
        let (id, kind) = (req.id(), req.kind());
        let t0 = Instant::now();
        let worker = std::thread::Builder::new()
            .stack_size(64 << 20)
            .spawn(move || {
                let out = run_blocking(req, None);
                (out, t0.elapsed().as_secs_f64() * 1e3)
            })
            .expect("thread");
        let t1 = Instant::now();
        update(&mut app, Action::Down);
        update(&mut app, Action::Up);
        key.push(ms(t1) / 2.0);
        while !worker.is_finished() {
            let t1 = Instant::now();
            frame(&mut t, &app);
            during.push(ms(t1));
            std::thread::sleep(Duration::from_millis(20));
        }
        let (out, took) = worker.join().expect("worker");
        job.push(took);
        update(&mut app, Action::Job(JobMsg::Done(id, kind, out)));
        let t1 = Instant::now();
        frame(&mut t, &app);
        landed.push(ms(t1));
        assert!(app.pending.is_empty() && app.dag.layout.borrow().running.is_none());
    }
    let frames_during = during.len();
    println!(
        "background layout: {rounds} steps, medians: first DAG frame {:.2} ms, a key while \
         laying out {:.3} ms, {frames_during} frames meanwhile {:.2} ms (max {:.2}), the \
         layout job {:.0} ms, the first frame after it lands {:.2} ms",
        median(first),
        median(key),
        median(during.clone()),
        during.iter().copied().fold(0.0, f64::max),
        median(job),
        median(landed)
    );
}

/// The median of `v`.
fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The progress half (see the module docs).
fn progress() {
    let runs: usize = env_or("TUI_BENCH_RUNS", 3000);
    let rounds: usize = env_or("TUI_BENCH_ROUNDS", 5);
    let dir = tempfile::tempdir().expect("tempdir");
    let car = bnlab::network::bif::read_bif(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/car/car.bif"),
    )
    .expect("car.bif");
    let path = session(dir.path(), &car, 1000, runs);
    let mut app = opened(&path);
    let request = |app: &mut App| {
        update(app, Action::Goto(Pane::Learn));
        update(app, Action::Apply);
        assert_eq!(app.pending.len(), 1, "{:?}", app.message);
        app.pending.remove(0)
    };
    let (mut alone, mut drawn, mut watched, mut lag) = (vec![], vec![], vec![], vec![]);
    let mut t = terminal(80, 24);
    for round in 0..rounds {
        // Without a consumer.
        let req = request(&mut app);
        let (id, kind) = (req.id(), req.kind());
        let t0 = Instant::now();
        let out = run_blocking(req, None);
        alone.push(t0.elapsed().as_secs_f64());
        update(&mut app, Action::Job(JobMsg::Done(id, kind, out)));
        // No events, but the Learn pane drawn every 80 ms meanwhile (what the event loop
        // does whether events come or not): the drawing's share, apart from the events'.
        let req = request(&mut app);
        let (id, kind) = (req.id(), req.kind());
        let t0 = Instant::now();
        let worker = std::thread::spawn(move || {
            let out = run_blocking(req, None);
            (out, t0.elapsed().as_secs_f64())
        });
        while !worker.is_finished() {
            frame(&mut t, &app);
            std::thread::sleep(Duration::from_millis(80));
            update(&mut app, Action::Tick);
        }
        let (out, learnt) = worker.join().expect("worker");
        drawn.push(learnt);
        update(&mut app, Action::Job(JobMsg::Done(id, kind, out)));
        // Through the job channel, drained, updated and drawn as the event loop does: the
        // job's thread and its event forwarder as `Jobs::spawn` starts them, the consumer
        // here taking at most 500 messages per 80 ms frame, as `event_loop` does.
        let req = request(&mut app);
        let (id, kind) = (req.id(), req.kind());
        let (tx, rx) = channel::<JobMsg>();
        let t0 = Instant::now();
        let worker = std::thread::spawn(move || {
            let (etx, erx) = channel();
            let forward = std::thread::spawn(move || forward_events(id, erx, tx));
            let out = run_blocking(req, Some(etx));
            let learnt = t0.elapsed().as_secs_f64();
            let _ = forward.join();
            (out, learnt)
        });
        let mut events = 0usize;
        // The event channel closes once the job has ended and every event was forwarded.
        let mut closed = false;
        while !closed {
            frame(&mut t, &app);
            std::thread::sleep(Duration::from_millis(80));
            for _ in 0..500 {
                match rx.try_recv() {
                    Ok(m) => {
                        events += 1;
                        update(&mut app, Action::Job(m));
                    }
                    Err(TryRecvError::Empty) => break,
                    Err(TryRecvError::Disconnected) => {
                        closed = true;
                        break;
                    }
                }
            }
            update(&mut app, Action::Tick);
        }
        let (out, learnt) = worker.join().expect("worker");
        let seen = t0.elapsed().as_secs_f64();
        update(&mut app, Action::Job(JobMsg::Done(id, kind, out)));
        watched.push(learnt);
        lag.push(seen - learnt);
        eprintln!(
            "round {round}: alone {:.3} s, drawn {:.3} s, watched {:.3} s ({events} events, \
             seen {:.3} s after)",
            alone[round],
            drawn[round],
            learnt,
            seen - learnt
        );
    }
    let (a, d, w) = (median(alone), median(drawn), median(watched));
    println!(
        "progress: {runs} runs, alone {a:.3} s ({:.0} runs/s), drawn without events {d:.3} s \
         (ratio {:.4}), with the consumer {w:.3} s, ratio {:.4} to alone, {:.4} to drawn, \
         median lag {:.3} s",
        runs as f64 / a,
        d / a,
        w / a,
        w / d,
        median(lag)
    );
}

fn benches(c: &mut Criterion) {
    let only: String = env_or("TUI_BENCH_ONLY", String::new());
    if only.is_empty() || only == "frames" {
        frames(c);
    }
    if only.is_empty() || only == "layout" {
        background_layout();
    }
    if only.is_empty() || only == "progress" {
        progress();
    }
}

criterion_group!(tui, benches);
criterion_main!(tui);
