//! The application model: the domain state (the [`Session`] plus the derived, non-persisted
//! [`Workspace`]), the prompt, the status line, undo's kept results, the running jobs, and
//! the view state of each pane (cursors, scroll, drafts; never saved), whose types live in
//! the panes' leaf modules `panes/<pane>/view.rs` and are re-exported here.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use crate::data::mixed::MixedTable;
use crate::ensemble::EdgeMatrix;
use crate::infer::model::FittedNet;
use crate::network::dag::Dag;
use crate::prep::spec::NodeSpec;
use crate::prep::view::NodeView;
use crate::session::compute::Prepared;
use crate::session::model::{DataSource, Edges, Learning, Reference, Session, VERSION};

use super::action::{JobKind, Pane, PromptKind};
use super::jobs::{JobRequest, SingleJob};

// Each pane's view state lives in its folder's leaf module `panes/<pane>/view.rs` (issue 31
// §4); the app holds the views (one field per registered pane, generated below with their
// re-exports) and re-exports the types they use under their old paths.
pub use super::panes::confusion::view::{EvalField, EvalSettings, PredictionView};
pub use super::panes::dag::view::{DagZoom, LayoutCache, Viewport, COMPACT_LABEL};
pub use super::panes::edges::view::{PairList, PairSort};
pub use super::panes::learn::view::{LearnField, LearnProgress, WorkerState};
pub use super::panes::nodes::view::Plot;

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
    /// The field a parameter check refused when the text was committed (its `param`, the
    /// value and what it expects: [`crate::ParamError`]); the prompt shows it and the
    /// cursor is put on the refused value. Editing the text clears it.
    pub refused: Option<crate::ParamError>,
}

impl Prompt {
    /// Records a refusal of the committed text: `error`'s field, if it is a parameter
    /// error ([`crate::Error::param_error`]), with the cursor moved to the start of the
    /// refused value in the text (when the text holds it).
    pub fn refuse(&mut self, error: &crate::Error) {
        let Some(pe) = error.param_error() else {
            return;
        };
        let value = pe.value.trim_matches('\'');
        if let Some(at) = self.text.find(value).filter(|_| !value.is_empty()) {
            self.cursor = self.text[..at].chars().count();
        }
        self.refused = Some(pe.clone());
    }

    /// A prompt of `kind` holding `text`, the cursor at its end.
    pub fn new(kind: PromptKind, text: String) -> Self {
        let cursor = text.chars().count();
        Prompt {
            kind,
            text,
            cursor,
            refused: None,
        }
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

/// Expands the pane registry (`tui_panes!` in `panes/mod.rs`) into the [`App`], which holds
/// one view-state field per pane (named after its folder, starting at its `Default`), and
/// the re-exports of the view-state types.
macro_rules! app_with_pane_views {
    (panes: [$($id:ident: $folder:ident::$unit:ident, $view:ident, $title:literal, $doc:literal;)*] $($roles:tt)*) => {
        $(pub use super::panes::$folder::view::$view;)*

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
            $(
                #[doc = concat!("The ", $title, " pane's view state.")]
                pub $folder: $view,
            )*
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
                    pane: Pane::START,
                    before_help: Pane::START,
                    $($folder: $view::default(),)*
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
        }
    };
}
crate::tui_panes!(app_with_pane_views);

impl App {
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
