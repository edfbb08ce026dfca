//! The application model: the domain state (the [`Session`] plus the derived, non-persisted
//! [`Workspace`]) and the view state of each pane (cursors, scroll, drafts), never saved.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Instant;

use crate::data::mixed::MixedTable;
use crate::ensemble::EdgeMatrix;
use crate::infer::model::FittedNet;
use crate::network::dag::Dag;
use crate::prep::spec::NodeSpec;
use crate::prep::view::NodeView;
use crate::session::compute::Prepared;
use crate::session::model::{DataSource, Edges, Learning, Reference, Session, Split, VERSION};

use super::action::{JobKind, LayoutKey, Pane, PromptKind};
use super::jobs::{JobRequest, SingleJob};

/// Derived state: what the session's settings produce, kept in memory only.
#[derive(Debug, Default)]
pub struct Workspace {
    /// The data table, once read.
    pub table: Option<Arc<MixedTable>>,
    /// Prepared training (and test) data.
    pub prepared: Option<Arc<Prepared>>,
    /// Ground truth over the prepared nodes.
    pub truth: Option<Dag>,
    /// The DAG of the current threshold and edits (node indices of the edge matrix).
    pub dag: Option<Dag>,
    /// The fitted network of the current DAG.
    pub fitted: Option<Box<FittedNet>>,
    /// Plot data of the prepared nodes (`None` for discrete ones), from the prepare job.
    pub views: Arc<Vec<Option<NodeView>>>,
    /// The DAG pane's reference when it is a file (the truth is `truth`).
    pub reference: Option<LoadedReference>,
}

impl Workspace {
    /// The plot data of a node, if it is prepared and continuous.
    pub fn view(&self, name: &str) -> Option<&NodeView> {
        self.views.iter().flatten().find(|v| v.name == name)
    }
}

/// A line of text being typed (the status bar shows it).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Prompt {
    /// What it is for.
    pub kind: PromptKind,
    /// The text so far.
    pub text: String,
    /// The cursor, in characters from the start (`text.chars().count()`: at the end).
    pub cursor: usize,
}

impl Prompt {
    /// A prompt of `kind` holding `text`, the cursor at its end.
    pub fn new(kind: PromptKind, text: String) -> Self {
        let cursor = text.chars().count();
        Prompt { kind, text, cursor }
    }
}

/// Severity of a status message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Level {
    /// Information.
    Info,
    /// Something went wrong.
    Error,
}

/// What the Nodes pane plots for the selected node.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Plot {
    /// Training rows per state, as bars.
    #[default]
    Counts,
    /// Histogram of the first component with the bin boundaries.
    Histogram,
    /// Scatter of the first two components, by state.
    Scatter,
}

/// View state of the Nodes pane.
#[derive(Debug, Clone, Default)]
pub struct NodesView {
    /// Selected node.
    pub selected: usize,
    /// Edited (not yet applied) spec of the selected node.
    pub draft: Option<NodeSpec>,
    /// The plot.
    pub plot: Plot,
}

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

/// View state of the Learn pane.
#[derive(Debug, Clone, Default)]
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

/// View state of the Edges pane.
#[derive(Debug, Clone, Default)]
pub struct EdgesView {
    /// Cursor row (from).
    pub row: usize,
    /// Cursor column (to).
    pub col: usize,
    /// Typed threshold entry, while typing.
    pub entry: Option<String>,
    /// The pair list, while it is shown instead of the grid (`v`).
    pub pairs: Option<PairList>,
}

/// How the Edges pane's pair list is sorted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PairSort {
    /// Strongest pair first.
    #[default]
    Strength,
    /// Most evenly split between the directions first.
    Uncertain,
    /// Farthest from the truth first.
    Truth,
    /// By the names.
    Name,
}

impl PairSort {
    /// The next sort order.
    pub fn next(self) -> Self {
        match self {
            PairSort::Strength => PairSort::Uncertain,
            PairSort::Uncertain => PairSort::Truth,
            PairSort::Truth => PairSort::Name,
            PairSort::Name => PairSort::Strength,
        }
    }

    /// Its name in the list's title.
    pub fn label(self) -> &'static str {
        match self {
            PairSort::Strength => "strength",
            PairSort::Uncertain => "uncertain first",
            PairSort::Truth => "off the truth first",
            PairSort::Name => "name",
        }
    }
}

/// The Edges pane's pair list: its order, filters and selected row.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PairList {
    /// The order.
    pub sort: PairSort,
    /// Only the pairs the runs orient both ways.
    pub uncertain_only: bool,
    /// Only pairs whose undirected strength is at least this.
    pub min_strength: f64,
    /// The selected row.
    pub selected: usize,
}

/// The DAG drawing's zoom level.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DagZoom {
    /// Whole names, three rows between layers.
    #[default]
    Normal,
    /// Names cut to [`COMPACT_LABEL`] characters (unique), two rows between layers, one
    /// column between boxes.
    Compact,
}

/// The longest label of the compact zoom level.
pub const COMPACT_LABEL: usize = 6;

/// What part of the drawing the DAG pane showed last: its top-left cell, its size and the
/// drawing's size (the renderer writes it; panning starts from it).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Viewport {
    /// First column shown.
    pub x: usize,
    /// First row shown.
    pub y: usize,
    /// Columns shown.
    pub w: usize,
    /// Rows shown.
    pub h: usize,
    /// Columns of the drawing.
    pub width: usize,
    /// Rows of the drawing.
    pub height: usize,
}

/// View state of the DAG pane.
#[derive(Debug, Clone, Default)]
pub struct DagView {
    /// Selected node (an index of the edge matrix).
    pub selected: usize,
    /// The top-left cell of the view while it is panned; `None`: the view follows the
    /// selection (moving the selection ends panning).
    pub pan: Option<(usize, usize)>,
    /// The zoom level.
    pub zoom: DagZoom,
    /// Draw only the selected node and its Markov blanket (and its reference neighbours).
    pub focus: bool,
    /// The last view drawn (written by the renderer; `None` before the first draw).
    pub viewport: std::cell::Cell<Option<Viewport>>,
    /// The drawing's layouts: the last one laid out (for the graph it was made for), the
    /// one the pane waits for and the layout job running; written by the renderer.
    pub layout: std::cell::RefCell<LayoutCache>,
    /// Whether a new layout is laid out by a background job (the event loop's setting, so
    /// a frame or a key never waits for it) instead of on the spot (tests, benches and
    /// `bnlab report` draw at once).
    pub background: bool,
}

/// The DAG pane's layouts (issue 30 §3): laying out a new 200-node DAG takes about 0.4 s,
/// so with [`DagView::background`] the renderer asks for it (`wanted`), the next tick
/// queues a [`JobRequest::Layout`] (`running`), and the pane shows the list view until the
/// result lands in `done`.
#[derive(Debug, Clone, Default)]
pub struct LayoutCache {
    /// The newest layout laid out, with what it was laid out for.
    pub done: Option<(LayoutKey, crate::network::draw::Layout)>,
    /// The layout the pane needs and has not got: the graph, its labels and spacing (the
    /// next tick queues it, once no layout job runs).
    pub wanted: Option<(Dag, Vec<String>, crate::network::draw::Spacing)>,
    /// The layout job running: its id and what it lays out.
    pub running: Option<(u64, LayoutKey)>,
}

// The reference read for the DAG's nodes lives with the library's references (shared
// with `bnlab report`).
pub use crate::session::reference::ReferenceNet;

/// A reference file as read for a setting and a node list (kept so that it is read once).
#[derive(Debug, Clone, PartialEq)]
pub struct LoadedReference {
    /// The setting and the DAG's node names it was read for.
    pub key: (Reference, Vec<String>),
    /// The reference, or why it could not be read.
    pub net: Result<ReferenceNet, String>,
}

/// A field of the Confusion pane's settings.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EvalField {
    /// The evaluation target.
    Target,
    /// The node the test split is stratified by.
    SplitBy,
    /// How the test rows are chosen (per state, a share, k-fold, a test file).
    Method,
    /// The method's size: test rows per state, the share, the folds, or the test file.
    TestRows,
    /// Whether the folds of a k-fold split relearn the structure or keep the session's DAG.
    Structure,
    /// The session seed (split, mixtures, runs).
    Seed,
}

impl EvalField {
    /// Form order (two fields per line).
    pub const ALL: [EvalField; 6] = [
        EvalField::Target,
        EvalField::SplitBy,
        EvalField::Method,
        EvalField::TestRows,
        EvalField::Structure,
        EvalField::Seed,
    ];

    /// The label.
    pub fn label(self) -> &'static str {
        match self {
            EvalField::Target => "target",
            EvalField::SplitBy => "split by",
            EvalField::Method => "method",
            EvalField::TestRows => "test",
            EvalField::Structure => "folds",
            EvalField::Seed => "seed",
        }
    }
}

/// The evaluation settings the Confusion pane edits.
#[derive(Debug, Clone, PartialEq)]
pub struct EvalSettings {
    /// The model's target (`None`: the split's).
    pub target: Option<String>,
    /// The test split.
    pub split: Option<Split>,
    /// The session seed.
    pub seed: u64,
}

/// View state of the Confusion pane.
#[derive(Debug, Clone, Default)]
pub struct ConfusionView {
    /// Show mean posteriors instead of counts.
    pub posterior: bool,
    /// Selected settings field.
    pub field: usize,
    /// Edited (not yet applied) settings.
    pub draft: Option<EvalSettings>,
    /// Predictions of new rows (`p`), shown in place of the evaluation while present.
    pub prediction: Option<PredictionView>,
    /// The last file predicted (the next `p` starts from it).
    pub predict_path: Option<PathBuf>,
    /// The last test file typed (relative to the session), which the method field's
    /// "test file" comes back to.
    pub test_file: Option<String>,
}

/// Predictions of a CSV of new rows with the session's model, as the Confusion pane shows
/// them: a scrollable per-row table and, where the file has the target, a confusion matrix.
#[derive(Debug, Clone)]
pub struct PredictionView {
    /// The file predicted.
    pub source: PathBuf,
    /// The predictions (as `bnlab predict` gives them for the saved session).
    pub prediction: Arc<crate::infer::predict::Prediction>,
    /// First row shown.
    pub scroll: usize,
    /// Where the predictions were last saved.
    pub saved: Option<PathBuf>,
}

/// View state of the help.
#[derive(Debug, Clone, Default)]
pub struct HelpView {
    /// First line shown.
    pub scroll: usize,
    /// The largest useful `scroll` at the last draw (the last page full), written by the
    /// renderer so that scrolling past the end does not leave keys that seem to do nothing;
    /// `None` before the help was drawn.
    pub max_scroll: std::cell::Cell<Option<usize>>,
    /// Rows of a page at the last draw (PgUp/PgDn move by it); `None` before the draw.
    pub page: std::cell::Cell<Option<usize>>,
}

/// The results at one point of the undo history (`None` inside: none were stored).
#[derive(Debug, Clone, PartialEq)]
pub struct KeptResults(pub Option<crate::session::model::Results>);

/// What undo and redo need beyond the session (never saved): which user action each command
/// came from, since the commands of one action are undone together, and the results around
/// the commands of this run, so that an undo gives back the results its command dropped
/// (a learned matrix, a fit) instead of asking to compute them again.
#[derive(Debug, Clone, Default)]
pub struct UndoView {
    /// Counts the user actions and job messages (`update` calls other than ticks).
    pub action: u64,
    /// The action of the last applied command.
    pub last_command: Option<u64>,
    /// Per history entry (same index): the results just before its command, for the
    /// entries applied in this run (older ones: `None`).
    pub before: Vec<Option<KeptResults>>,
    /// Per redo entry (same index): the results just before it was undone.
    pub after: Vec<Option<KeptResults>>,
}

/// About this many bytes of results are kept for undo, and as many for redo (the oldest go
/// first; undoing past them restores the settings and leaves the results to be computed
/// again). A CAR session's results take a few kilobytes, ALARM's about 40 KB, a 200-node
/// edge matrix 640 KB.
pub const UNDO_BYTES: usize = 64 << 20;

impl KeptResults {
    /// The memory the kept results take, roughly: the edge matrix (a share and a support
    /// count per cell), the arcs, the nodes and their fitted preparation.
    pub fn bytes(&self) -> usize {
        let Some(r) = &self.0 else { return 64 };
        let cells = r.edge_matrix.as_ref().map_or(0, |m| m.n() * m.n());
        let arcs = r.dag.len() + r.skipped.len();
        let nodes: usize = r.nodes.iter().map(|n| 64 + 16 * n.states.len()).sum();
        let prep = r.prep.as_ref().map_or(0, |_| 2048 * r.nodes.len());
        256 + 16 * cells + 64 * arcs + nodes + prep
    }
}

/// A job the UI is waiting for.
#[derive(Debug, Clone)]
pub struct Running {
    /// Its id.
    pub id: u64,
    /// Its kind.
    pub kind: JobKind,
    /// Cancel flag (learning only).
    pub cancel: Option<Arc<AtomicBool>>,
}

/// The whole application.
#[derive(Debug)]
pub struct App {
    /// The session (domain state, saved).
    pub session: Session,
    /// Its file.
    pub path: PathBuf,
    /// Unsaved changes.
    pub dirty: bool,
    /// Derived data.
    pub ws: Workspace,
    /// Focused pane.
    pub pane: Pane,
    /// Pane before the help was opened.
    pub before_help: Pane,
    /// Nodes pane view.
    pub nodes: NodesView,
    /// Learn pane view.
    pub learn: LearnView,
    /// Edges pane view.
    pub edges: EdgesView,
    /// DAG pane view.
    pub dag: DagView,
    /// Confusion pane view.
    pub confusion: ConfusionView,
    /// Help view.
    pub help: HelpView,
    /// Undo and redo state.
    pub undo: UndoView,
    /// The text being typed, if any.
    pub prompt: Option<Prompt>,
    /// The last text searched for with `/` (`n` finds its next match).
    pub find: Option<String>,
    /// Status message.
    pub message: Option<(Level, String)>,
    /// Asking "quit without saving?".
    pub confirm_quit: bool,
    /// Offering to restore this autosave, newer than the session file.
    pub recover: Option<PathBuf>,
    /// Lines to print on stderr once the terminal is restored (where an autosave went).
    pub exit_notes: Vec<String>,
    /// The loop should end.
    pub quit: bool,
    /// Jobs the loop must start.
    pub pending: Vec<JobRequest>,
    /// Jobs being waited for.
    pub running: Vec<Running>,
    /// The preparation slot: at most one preparation runs, the newest request waits
    /// ([`SingleJob`]).
    pub prepare: SingleJob,
    /// Next job id.
    pub next_id: u64,
    /// Draw with colours (false under `NO_COLOR`).
    pub color: bool,
    /// Frame counter (spinner).
    pub ticks: u64,
}

impl App {
    /// An app on a loaded session.
    pub fn new(session: Session, path: PathBuf) -> App {
        App {
            session,
            path,
            dirty: false,
            ws: Workspace::default(),
            pane: Pane::Edges,
            before_help: Pane::Edges,
            nodes: NodesView::default(),
            learn: LearnView {
                threads: 2,
                ..LearnView::default()
            },
            edges: EdgesView::default(),
            dag: DagView::default(),
            confusion: ConfusionView::default(),
            help: HelpView::default(),
            undo: UndoView::default(),
            prompt: None,
            find: None,
            message: None,
            confirm_quit: false,
            recover: None,
            exit_notes: Vec::new(),
            quit: false,
            pending: Vec::new(),
            running: Vec::new(),
            prepare: SingleJob::default(),
            next_id: 1,
            color: std::env::var_os("NO_COLOR").is_none_or(|v| v.is_empty()),
            ticks: 0,
        }
    }

    /// A new, empty session named after the file (the file is created on save).
    pub fn empty_session(path: &Path) -> Session {
        Session {
            version: VERSION,
            name: path
                .file_stem()
                .map_or("session".into(), |s| s.to_string_lossy().into_owned()),
            seed: 1,
            data: DataSource {
                path: String::new(),
                sha256: None,
            },
            missing: Default::default(),
            nodes: Vec::new(),
            split: None,
            truth: None,
            reference: None,
            learning: None,
            edges: Edges::default(),
            model: None,
            results: None,
            history: Vec::new(),
            redo: Vec::new(),
        }
    }

    /// The session file's directory (the real file's when the session is a symlink:
    /// [`crate::session::compute::session_base`]).
    pub fn base(&self) -> PathBuf {
        let base = crate::session::compute::session_base(&self.path);
        if base.as_os_str().is_empty() {
            PathBuf::from(".")
        } else {
            base
        }
    }

    /// The job of this kind being waited for.
    pub fn running(&self, kind: JobKind) -> Option<&Running> {
        self.running.iter().find(|r| r.kind == kind)
    }

    /// The evaluation settings the Confusion pane shows: the draft, else the session's.
    pub fn eval_settings(&self) -> EvalSettings {
        self.confusion
            .draft
            .clone()
            .unwrap_or_else(|| EvalSettings {
                target: self.session.model.as_ref().and_then(|m| m.target.clone()),
                split: self.session.split.clone(),
                seed: self.session.seed,
            })
    }

    /// The learning settings the Learn pane shows: the draft, else the session's, else
    /// [`default_learning`].
    pub fn learning_draft(&self) -> Learning {
        self.learn
            .draft
            .clone()
            .or_else(|| self.session.learning.clone())
            .unwrap_or_else(default_learning)
    }

    /// The spec the Nodes pane shows for the selected node: the draft, else the session's.
    pub fn node_draft(&self) -> Option<NodeSpec> {
        self.nodes
            .draft
            .clone()
            .or_else(|| self.session.nodes.get(self.nodes.selected).cloned())
    }

    /// The session's edge matrix, once learned.
    pub fn edge_matrix(&self) -> Option<&EdgeMatrix> {
        self.session
            .results
            .as_ref()
            .and_then(|r| r.edge_matrix.as_ref())
    }

    /// What the DAG pane compares with: the session's setting, else the truth when the
    /// session has one, else nothing.
    pub fn reference(&self) -> Reference {
        crate::session::reference::session_reference(&self.session)
    }

    /// Names of the edge matrix (the learned nodes), if any.
    pub fn matrix_names(&self) -> Option<&[String]> {
        self.edge_matrix().map(|m| m.names.as_slice())
    }
}

/// The learning settings of a session that has none: the default ensemble
/// ([`Learning::default_ensemble`]).
pub fn default_learning() -> Learning {
    Learning::default_ensemble()
}
