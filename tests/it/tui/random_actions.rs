//! The random-action test (issue 27): seeded random sequences of every TUI action, driven
//! through the update loop without a terminal, with background jobs that end late (a
//! result arrives after later edits) or are cancelled while they run, and saves between
//! them. After every save `replay --check` (the library function the CLI calls) must pass;
//! after every action the stored results must keep the rule of stale stages; nothing may
//! panic. Each sequence ends by undoing every action, which must give back the session as it
//! was opened, bit for bit, and by redoing them all, which must give back the edited
//! settings and history.
//!
//! Two small sessions keep the jobs fast: the CAR network's 300 sampled rows with a
//! continuous node (`level`), and the first 600 rows of `clg_tiny` (Gaussian nodes). The
//! bounded version runs in CI; `random_actions_long` (ignored) runs many more sequences
//! (benches/README.md records a run).

use std::sync::mpsc::Receiver;

use bnlab::ensemble::{Event, RunSettings};
use bnlab::session::model::{Results, Stage};
use bnlab::tui::action::{JobKind, JobOutput};
use rand::Rng;

use super::*;

/// A job that ran but whose result the app has not received yet.
struct Finished {
    id: u64,
    kind: JobKind,
    events: Vec<Event>,
    out: Result<JobOutput, bnlab::Error>,
}

/// One sequence's state: the app, the jobs that ran but have not reported, the log of what
/// was done (printed on a failure, with the seed that replays it).
struct Run {
    app: App,
    finished: Vec<Finished>,
    rng: rand_chacha::ChaCha8Rng,
    log: Vec<String>,
    /// The CSV `p` predicts (the session's own data).
    csv: PathBuf,
    saves: usize,
    /// What happened, counted (printed by the long run).
    stats: std::collections::BTreeMap<String, usize>,
}

/// Writes the CAR session: 300 rows sampled from car.bif, a numeric column `level` that
/// depends on `Gauge`, a split on `Starts`, the true network, and cheap learning settings
/// (hill climbing on 4 bootstrap resamples, at most 2 parents).
fn car_session(dir: &Path) -> PathBuf {
    let net = read_bif(common::root().join("data/car/car.bif")).unwrap();
    let data = bnlab::network::sample::sample(&net, 300, 3).unwrap();
    let mut text = Vec::new();
    bnlab::data::csv::write_discrete(&data, &mut text).unwrap();
    let text = String::from_utf8(text).unwrap();
    let gauge = data.index_of("Gauge").unwrap();
    let mut out = String::new();
    for (i, line) in text.lines().enumerate() {
        out.push_str(line);
        if i == 0 {
            out.push_str(",level");
        } else {
            let full = data.label(i - 1, gauge) == "full";
            let v = if full { 10.0 } else { 0.0 } + (i % 7) as f64 * 0.5;
            out.push_str(&format!(",{v}"));
        }
        out.push('\n');
    }
    std::fs::write(dir.join("car.csv"), out).unwrap();
    let mut nodes: Vec<NodeSpec> = CAR.iter().map(|n| NodeSpec::discrete(*n)).collect();
    nodes.push(NodeSpec::continuous(
        "level",
        Columns::Auto,
        Discretize::EqualWidth { bins: vec![3] },
    ));
    let session = Session {
        version: bnlab::session::VERSION,
        name: "car".into(),
        seed: 5,
        data: DataSource {
            path: "car.csv".into(),
            sha256: None,
        },
        missing: Default::default(),
        nodes,
        split: Some(Split::per_state("Starts", 20)),
        reference: None,
        truth: Some(
            common::root()
                .join("data/car/car.bif")
                .display()
                .to_string(),
        ),
        learning: Some(Learning {
            runs: RunSettings {
                bootstrap: Some(4),
                ..RunSettings::single(Algo::from_name("hc").unwrap(), ScoreKind::Bic)
            },
            forbidden: vec![],
            required: vec![],
            max_parents: Some(2),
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
    let path = dir.join("car.ron");
    bnlab::session::save(&session, &path).unwrap();
    path
}

/// `sessions/clg_tiny.ron` on the first 600 rows of its data, 50 test rows per state, 4
/// BOSS runs at most 2 parents, with its results computed (`replay --update`'s).
fn clg_session(dir: &Path) -> PathBuf {
    let text =
        std::fs::read_to_string(common::root().join("data/clg_tiny/clg_tiny3000.csv")).unwrap();
    let rows: Vec<&str> = text.lines().take(601).collect();
    std::fs::write(dir.join("clg.csv"), rows.join("\n") + "\n").unwrap();
    let mut s = bnlab::session::load(&common::root().join("sessions/clg_tiny.ron")).unwrap();
    s.data = DataSource {
        path: "clg.csv".into(),
        sha256: None,
    };
    s.truth = Some(
        common::root()
            .join("data/clg_tiny/clg_tiny.dot")
            .display()
            .to_string(),
    );
    s.split.as_mut().unwrap().method = SplitMethod::PerState(50);
    let l = s.learning.as_mut().unwrap();
    l.runs.restarts = 4;
    l.max_parents = Some(2);
    s.results = None;
    let path = dir.join("clg.ron");
    let computed = compute::compute_all(&s, dir, &RunOptions::default(), None, None).unwrap();
    s.results = Some(computed.results);
    s.data.sha256 = Some(computed.sha256);
    bnlab::session::save(&s, &path).unwrap();
    path
}

/// The results' own rule: every stage from the first stale one on is absent.
fn check_stale_rule(r: &Results) -> Result<(), String> {
    let held = |s: Stage| r.holds(s);
    let bad = |what: &str| Err(format!("{what} stored while stale from {:?}", r.stale));
    if !held(Stage::Prepare) && (!r.nodes.is_empty() || r.prep.is_some() || r.rows != (0, 0)) {
        return bad("prepared nodes");
    }
    if !held(Stage::Learn) && (r.edge_matrix.is_some() || r.runs != (0, 0)) {
        return bad("edge matrix");
    }
    if !held(Stage::Threshold) && (r.threshold.is_some() || !r.dag.is_empty() || r.score.is_some())
    {
        return bad("threshold results");
    }
    if !held(Stage::Fit) && r.parameters.is_some() {
        return bad("fitted parameters");
    }
    if !held(Stage::Evaluate) && (r.confusion.is_some() || !r.baselines.is_empty()) {
        return bad("confusion matrix");
    }
    Ok(())
}

impl Run {
    fn new(path: PathBuf, seed: u64) -> Run {
        let csv = path
            .parent()
            .unwrap()
            .join(bnlab::session::load(&path).unwrap().data.path.clone());
        let mut app = App::new(bnlab::session::load(&path).unwrap(), path);
        app.learn.threads = 1;
        update(&mut app, Action::Open);
        let mut run = Run {
            app,
            finished: Vec::new(),
            rng: bnlab::rng::rng_from_seed(seed),
            log: Vec::new(),
            csv,
            saves: 0,
            stats: Default::default(),
        };
        run.settle();
        run
    }

    fn fail(&self, what: &str) -> ! {
        panic!(
            "{what}\nsession {}\nactions:\n  {}\nstatus: {:?}",
            self.app.path.display(),
            self.log.join("\n  "),
            self.app.message
        );
    }

    fn act(&mut self, a: Action) {
        if !matches!(a, Action::Job(_)) {
            self.log.push(format!("{a:?}"));
        }
        let kind = match &a {
            Action::Undo => Some("undo"),
            Action::Redo => Some("redo"),
            _ => None,
        };
        let said = self.app.message.clone();
        update(&mut self.app, a);
        if kind.is_none() && self.app.message != said {
            let m = self
                .app
                .message
                .as_ref()
                .map(|m| m.1.clone())
                .unwrap_or_default();
            self.log.push(format!("  -> {m}"));
        }
        if let Some(k) = kind {
            let how = match &self.app.message {
                Some((bnlab::tui::app::Level::Error, m)) => {
                    format!("refused: {}", m.split(':').next().unwrap_or(""))
                }
                _ => "done".to_string(),
            };
            *self.stats.entry(format!("{k} {how}")).or_default() += 1;
            let m = self
                .app
                .message
                .as_ref()
                .map(|m| m.1.clone())
                .unwrap_or_default();
            self.log.push(format!("  -> {m}"));
        }
        if let Some(r) = &self.app.session.results {
            if let Err(e) = check_stale_rule(r) {
                self.fail(&e);
            }
        }
        // The last entry can always be undone (its old values are right).
        if !self.app.session.history.is_empty() {
            let mut s = self.app.session.clone();
            if let Err(e) = bnlab::session::undo::undo_entry(&mut s) {
                self.fail(&format!("the last entry cannot be undone: {e}"));
            }
        }
    }

    fn goto(&mut self, p: Pane) {
        if self.app.pane != p {
            self.act(Action::Goto(p));
        }
    }

    fn pick<T: Clone>(&mut self, v: &[T]) -> T {
        v[self.rng.random_range(0..v.len())].clone()
    }

    /// Types `text` into the open prompt and accepts it (Esc when it is refused).
    fn type_prompt(&mut self, text: &str) {
        if self.app.prompt.is_none() {
            return;
        }
        self.app.prompt.as_mut().unwrap().text.clear();
        self.log.push(format!("(types {text:?})"));
        for c in text.chars() {
            update(&mut self.app, Action::PromptChar(c));
        }
        self.act(Action::PromptCommit);
        if self.app.prompt.is_some() {
            self.act(Action::Escape);
        }
    }

    /// Runs a random queued job to its end; its result is kept for later delivery.
    fn run_job(&mut self) {
        if !self.app.pending.is_empty() {
            let i = self.rng.random_range(0..self.app.pending.len());
            self.run_job_at(i);
        }
    }

    fn run_job_at(&mut self, i: usize) {
        let req = self.app.pending.remove(i);
        let (id, kind) = (req.id(), req.kind());
        self.log.push(format!("(job {id} {kind:?} runs)"));
        let (tx, rx) = channel();
        let out = run_blocking(req, Some(tx));
        let events = rx.try_iter().collect();
        self.finished.push(Finished {
            id,
            kind,
            events,
            out,
        });
    }

    /// Hands a random finished job's events and result to the app.
    fn deliver(&mut self) {
        if !self.finished.is_empty() {
            let i = self.rng.random_range(0..self.finished.len());
            self.deliver_at(i);
        }
    }

    fn deliver_at(&mut self, i: usize) {
        let f = self.finished.remove(i);
        if let Err(e) = &f.out {
            if e.kind() == bnlab::ErrorKind::Internal {
                self.fail(&format!("job {:?} failed inside: {e}", f.kind));
            }
        }
        self.log
            .push(format!("(job {} {:?} reports)", f.id, f.kind));
        let ok = match &f.out {
            Ok(_) => "ok".to_string(),
            Err(e) => format!(
                "error: {}",
                e.to_string().chars().take(70).collect::<String>()
            ),
        };
        *self
            .stats
            .entry(format!("job {:?} {ok}", f.kind))
            .or_default() += 1;
        for e in f.events {
            update(&mut self.app, Action::Job(JobMsg::Event(f.id, e)));
        }
        self.act(Action::Job(JobMsg::Done(f.id, f.kind, f.out)));
    }

    /// Runs a queued learning job on a thread and presses `x` after `after` runs finished.
    fn cancel_while_learning(&mut self, after: usize) {
        let Some(i) = self
            .app
            .pending
            .iter()
            .position(|r| r.kind() == JobKind::Learn)
        else {
            return;
        };
        let req = self.app.pending.remove(i);
        let (id, kind) = (req.id(), req.kind());
        self.log
            .push(format!("(job {id} Learn runs, x after {after} runs)"));
        let (tx, rx): (_, Receiver<Event>) = channel();
        let job = std::thread::spawn(move || run_blocking(req, Some(tx)));
        let mut finished = 0;
        for e in rx {
            if matches!(e, Event::Finished { .. }) {
                finished += 1;
                if finished == after {
                    self.goto(Pane::Learn);
                    self.act(Action::Cancel);
                }
            }
            update(&mut self.app, Action::Job(JobMsg::Event(id, e)));
        }
        let out = job.join().unwrap();
        self.act(Action::Job(JobMsg::Done(id, kind, out)));
    }

    /// Every finished job reports and every queued job runs, oldest first (a user who waits).
    fn settle(&mut self) {
        for _ in 0..1000 {
            if !self.finished.is_empty() {
                self.deliver_at(0);
            } else if !self.app.pending.is_empty() {
                self.run_job_at(0);
            } else {
                return;
            }
        }
        self.fail("jobs keep coming");
    }

    /// Ctrl-S, then `replay --check` of the saved file.
    fn save_and_check(&mut self) {
        self.act(Action::Save);
        self.saves += 1;
        let stale = self.app.session.results.as_ref().map(|r| r.stale);
        *self
            .stats
            .entry(format!("save, stale from {stale:?}"))
            .or_default() += 1;
        let s = bnlab::session::load(&self.app.path)
            .unwrap_or_else(|e| self.fail(&format!("the saved session does not load: {e}")));
        let base = self.app.path.parent().unwrap().to_path_buf();
        match bnlab::session::replay::check(&s, &base, &RunOptions::default(), None) {
            Ok(c) if c.matches() => {}
            Ok(c) => self.fail(&format!(
                "replay --check after save {}:\n  {}",
                self.saves,
                c.differences.join("\n  ")
            )),
            Err(e) => self.fail(&format!("replay failed after save {}: {e}", self.saves)),
        }
    }

    /// The runs the Learn pane's settings would plan (`None`: not prepared, or refused).
    fn planned_runs(&self) -> Option<usize> {
        let p = self.app.ws.prepared.as_ref()?;
        let mut s = self.app.session.clone();
        s.learning = Some(self.app.learning_draft());
        let spec = compute::ensemble_spec(&s, &p.prep.data).ok()?;
        spec.plan(p.prep.data.names()).ok().map(|p| p.runs.len())
    }

    /// One random user step.
    fn step(&mut self) {
        let roll = self.rng.random_range(0..100);
        match roll {
            // Nodes: pick a node, edit its spec, apply or drop the edits.
            0..=13 => {
                self.goto(Pane::Nodes);
                if self.rng.random_bool(0.3) {
                    // Walk to a node (continuous ones more often: they have edits).
                    let n = self.app.session.nodes.len();
                    let continuous: Vec<usize> = (0..n)
                        .filter(|&i| self.app.session.nodes[i].kind != NodeKind::Discrete)
                        .collect();
                    let to = if self.rng.random_bool(0.7) && !continuous.is_empty() {
                        self.pick(&continuous)
                    } else {
                        self.rng.random_range(0..n)
                    };
                    self.log.push(format!("(walks to node {to})"));
                    while self.app.nodes.selected != to {
                        let a = if self.app.nodes.selected < to {
                            Action::Down
                        } else {
                            Action::Up
                        };
                        update(&mut self.app, a);
                    }
                }
                let a = self.pick(&[
                    Action::Up,
                    Action::Down,
                    Action::CycleMethod,
                    Action::CycleMethod,
                    Action::More,
                    Action::Less,
                    Action::TogglePca,
                    Action::ToggleSoft,
                    Action::SoftMore,
                    Action::Apply,
                    Action::Apply,
                    Action::Revert,
                ]);
                self.act(a);
                if self.rng.random_bool(0.1) {
                    self.act(Action::StartPrompt(PromptKind::Boundaries));
                    let text = self.pick(&["3, 6", "1;2", "x", "5"]);
                    self.type_prompt(text);
                }
            }
            // Learn: change a setting, start learning (a small plan), cancel.
            14..=25 => {
                self.goto(Pane::Learn);
                match self.rng.random_range(0..10) {
                    0..=1 => {
                        let a = self.pick(&[Action::Up, Action::Down]);
                        self.act(a)
                    }
                    2..=4 => {
                        let a = self.pick(&[Action::More, Action::Less]);
                        self.act(a)
                    }
                    5..=8 => {
                        if self.planned_runs().is_some_and(|n| n <= 16) {
                            self.act(Action::Apply)
                        } else {
                            self.act(Action::Revert)
                        }
                    }
                    _ => self.act(Action::Cancel),
                }
            }
            // Edges: move, threshold, force, forbid, clear, the rule.
            26..=43 => {
                self.goto(Pane::Edges);
                let a = self.pick(&[
                    Action::Up,
                    Action::Down,
                    Action::Left,
                    Action::Right,
                    Action::PageDown,
                    Action::Threshold(1),
                    Action::Threshold(-1),
                    Action::Threshold(5),
                    Action::Threshold(-5),
                    Action::AutoThreshold,
                    Action::TogglePresence,
                    Action::Force,
                    Action::Force,
                    Action::Forbid,
                    Action::ClearArc,
                ]);
                self.act(a);
                if self.rng.random_bool(0.05) {
                    self.act(Action::StartEntry);
                    let t = self.pick(&["35", "0.8", "9"]);
                    for c in t.chars() {
                        self.act(Action::EntryChar(c));
                    }
                    self.act(Action::EntryCommit);
                }
            }
            // Confusion: settings (target, split, test rows, seed), fit + evaluate, predict.
            44..=55 => {
                self.goto(Pane::Confusion);
                match self.rng.random_range(0..10) {
                    0..=1 => {
                        let a = self.pick(&[Action::Up, Action::Down]);
                        self.act(a)
                    }
                    2..=3 => {
                        let a = self.pick(&[Action::More, Action::Less]);
                        self.act(a)
                    }
                    4..=7 => self.act(Action::Evaluate),
                    8 => {
                        self.act(Action::Predict);
                        let csv = self.csv.display().to_string();
                        self.type_prompt(&csv);
                    }
                    _ => self.act(Action::Revert),
                }
            }
            // Undo and redo.
            56..=63 => self.act(Action::Undo),
            64..=67 => self.act(Action::Redo),
            // Jobs: run, report, or both; cancel while running.
            68..=77 => self.run_job(),
            78..=87 => self.deliver(),
            88..=89 => {
                let after = self.rng.random_range(1..4);
                self.cancel_while_learning(after);
            }
            // Ctrl-S and replay --check.
            _ => self.save_and_check(),
        }
    }
}

/// The first line where two sessions' RON texts differ, with both lines.
fn first_difference(a: &Session, b: &Session) -> String {
    let a = bnlab::session::io::to_ron(a).unwrap();
    let b = bnlab::session::io::to_ron(b).unwrap();
    let (la, lb): (Vec<&str>, Vec<&str>) = (a.lines().collect(), b.lines().collect());
    let i = (0..la.len().max(lb.len()))
        .find(|&i| la.get(i) != lb.get(i))
        .unwrap_or(0);
    format!(
        "line {}:\n  expected {}\n  got      {}",
        i + 1,
        la.get(i).unwrap_or(&"(end)"),
        lb.get(i).unwrap_or(&"(end)")
    )
}

/// Settings and history of a session (what undo and redo move between).
fn edits(s: &Session) -> Session {
    Session {
        results: None,
        redo: vec![],
        data: DataSource {
            sha256: None,
            ..s.data.clone()
        },
        ..s.clone()
    }
}

/// One sequence of `actions` random steps from `seed` on the session at `path` (a fresh
/// copy), then undo to the start and redo to the end.
fn sequence(
    path: PathBuf,
    seed: u64,
    actions: usize,
    stats: &mut std::collections::BTreeMap<String, usize>,
) -> (usize, usize) {
    let mut run = Run::new(path, seed);
    run.log.push(format!("(seed {seed})"));
    let opened = run.app.session.clone();
    for _ in 0..actions {
        run.step();
    }
    // Wait for every job, save and check; then undo everything.
    run.settle();
    run.save_and_check();
    let edited = edits(&run.app.session);
    let entries = run.app.session.history.len();
    // The sequence may end with undone actions: redo stops short of them.
    let undone = run.app.session.redo.len();
    let mut undos = 0;
    while !run.app.session.history.is_empty() {
        run.act(Action::Undo);
        undos += 1;
        if run.rng.random_bool(0.5) || run.app.session.history.is_empty() {
            run.settle();
        }
        if undos > entries + 1 {
            let h: Vec<String> = run
                .app
                .session
                .history
                .iter()
                .map(|e| format!("{:?} before {:?} joined {}", e.command, e.before, e.joined))
                .collect();
            run.fail(&format!(
                "undo does not reach the start; history:\n  {}\nedges {:?}",
                h.join("\n  "),
                run.app.session.edges
            ));
        }
    }
    run.settle();
    let mut back = run.app.session.clone();
    back.redo.clear();
    if back != opened {
        run.fail(&format!(
            "undo to the start is not the opened session: {}",
            first_difference(&opened, &back)
        ));
    }
    run.save_and_check();
    // Redo everything undone here: the edited settings and history come back.
    while run.app.session.redo.len() > undone {
        let before = run.app.session.redo.len();
        run.act(Action::Redo);
        if run.app.session.redo.len() >= before {
            run.fail("redo does not move");
        }
    }
    run.settle();
    let redone = edits(&run.app.session);
    if redone != edited {
        run.fail(&format!(
            "redo to the end is not the edited session: {}",
            first_difference(&edited, &redone)
        ));
    }
    run.save_and_check();
    for (k, v) in &run.stats {
        *stats.entry(k.clone()).or_default() += v;
    }
    (actions, run.saves)
}

/// Runs `sequences` sequences of `actions` steps, alternating the two sessions; returns the
/// actions and saves (each one replay-checked).
fn random_actions(
    sequences: u64,
    actions: usize,
    first_seed: u64,
    stats: &mut std::collections::BTreeMap<String, usize>,
) -> (usize, usize) {
    let dir = tempfile::tempdir().unwrap();
    let car = car_session(dir.path());
    let clg = clg_session(dir.path());
    let originals = [
        (car.clone(), std::fs::read(&car).unwrap()),
        (clg.clone(), std::fs::read(&clg).unwrap()),
    ];
    let (mut acts, mut saves) = (0, 0);
    for k in 0..sequences {
        let (path, text) = &originals[(k % 2) as usize];
        std::fs::write(path, text).unwrap();
        let (a, s) = sequence(path.clone(), first_seed + k, actions, stats);
        acts += a;
        saves += s;
    }
    (acts, saves)
}

/// The CI bound: in release (`cargo test --release`, what CI runs) 200 sequences of 50
/// actions, the figure; in a debug build 20 of 40, so that a debug run stays short.
#[test]
fn random_actions_replay_after_every_save_and_undo_to_the_opened_session() {
    let (sequences, actions) = if cfg!(debug_assertions) {
        (20, 40)
    } else {
        (200, 50)
    };
    let mut stats = Default::default();
    let (acts, saves) = random_actions(sequences, actions, 1, &mut stats);
    assert_eq!(acts, sequences as usize * actions);
    assert!(saves >= 3 * sequences as usize, "{saves} saves");
}

/// The long run (benches/README.md): `cargo test --release --test it random_actions_long --
/// --ignored`, 2 000 sequences of 100 actions (`BNLAB_RANDOM_SEQUENCES=N` for another count),
/// from other seeds than the CI test's.
#[test]
#[ignore]
fn random_actions_long() {
    let sequences = std::env::var("BNLAB_RANDOM_SEQUENCES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(2000);
    let start = std::time::Instant::now();
    let mut stats = Default::default();
    let (acts, saves) = random_actions(sequences, 100, 100_000, &mut stats);
    println!(
        "random actions: {sequences} sequences, {acts} actions, {saves} saves replay-checked in {:.0} s",
        start.elapsed().as_secs_f64()
    );
    for (k, v) in &stats {
        println!("  {k}: {v}");
    }
}
