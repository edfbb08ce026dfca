//! The message type of the update loop: [`Action`], everything that can happen to the app
//! (key-level intents, prompts, job messages, ticks, signals).
//!
//! It also holds the plain data its variants carry: the [`Pane`]s, the [`PromptKind`]s, and
//! what a background job reports ([`JobMsg`], [`JobKind`], [`JobOutput`]). It is a leaf of
//! the TUI: it imports only the library core and std, never another `tui` module, so the
//! app state, the jobs, the keymap, the update function and the panes can all use it
//! (`tests/it/modules.rs` checks this; ARCHITECTURE.md, "The TUI").

use std::path::PathBuf;
use std::sync::Arc;

use crate::data::mixed::MixedTable;
use crate::ensemble::Event;
use crate::infer::confusion::ConfusionMatrix;
use crate::infer::model::FittedNet;
use crate::infer::predict::Prediction;
use crate::network::dag::Dag;
use crate::prep::spec::NodeSpec;
use crate::prep::view::NodeView;
use crate::session::compute::{self, Prepared};
use crate::session::model::ParameterSummary;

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
    /// Toggle the threshold's presence rule (directed share / undirected strength).
    TogglePresence,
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
    /// DAG: move the view by this many steps right and down, the selection staying.
    Pan(i32, i32),
    /// DAG: end panning; the view follows the selection again.
    CenterView,
    /// DAG: switch between the normal and the compact zoom level.
    ToggleZoom,
    /// DAG: draw only the selected node and its Markov blanket, or everything.
    ToggleFocus,
    /// DAG: compare with the next reference (off, the truth, networks found nearby).
    NextReference,
    /// Select the next node matching the last `/` search.
    FindNext,
    /// Refit and re-evaluate.
    Evaluate,
    /// Confusion: counts / mean posterior.
    TogglePosterior,
    /// Confusion: predict a CSV of new rows with the session's model (asks for the file).
    Predict,
    /// Confusion: save the shown predictions as CSV (asks for the path).
    SavePredictions,
    /// Start preparing the data (on open).
    Open,
    /// Nodes: cycle the plot (counts, histogram, scatter).
    CyclePlot,
    /// Nodes: PCA scaling on / off.
    ToggleScale,
    /// Start typing a value of this kind.
    StartPrompt(PromptKind),
    /// Confusion: type the selected setting.
    TypeField,
    /// Edges: show the pair list instead of the grid, or the grid again.
    TogglePairList,
    /// Edges: the pair list's next sort order.
    CyclePairSort,
    /// Edges: the pair list shows only the pairs oriented both ways, or all.
    ToggleUncertainPairs,
    /// Edges: the pair list's minimum strength, by this many hundredths.
    PairMinStrength(i32),
    /// A character typed into the prompt.
    PromptChar(char),
    /// Delete the character before the prompt's cursor.
    PromptBackspace,
    /// Move the prompt's cursor, delete part of its text, or complete a path.
    PromptEdit(PromptEdit),
    /// Accept the typed value.
    PromptCommit,
    /// Read this data file (relative to the working directory) into the session.
    OpenData(PathBuf),
    /// A frame tick.
    Tick,
    /// A message from a background job.
    Job(JobMsg),
    /// SIGHUP / SIGTERM / SIGINT / SIGQUIT, or the terminal is gone: save unsaved changes
    /// to the autosave file and quit.
    Signal,
    /// Answer to "restore the newer autosave?".
    Recover(bool),
    /// Undo the last user action's session commands (`u`, every pane).
    Undo,
    /// Redo the most recently undone action (Ctrl-R, every pane).
    Redo,
}

/// Expands the pane registry (`tui_panes!` in `panes/mod.rs`) into the [`Pane`] ids: one
/// variant per registered pane, its tab title and its roles. Only identifiers and titles are
/// read, so this module stays a leaf.
macro_rules! pane_ids {
    (
        panes: [$($id:ident: $folder:ident::$unit:ident, $view:ident, $title:literal, $doc:literal;)*]
        start: $start:ident,
        data: $data:ident,
        help: $help:ident,
    ) => {
        /// The panes, in tab order (one per line of the pane registry, `tui_panes!` in
        /// `panes/mod.rs`).
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        pub enum Pane {
            $(#[doc = $doc] $id,)*
        }

        impl Pane {
            /// All panes in tab order.
            pub const ALL: [Pane; [$(Pane::$id),*].len()] = [$(Pane::$id),*];
            /// The pane a session opens on.
            pub const START: Pane = Pane::$start;
            /// The pane a new data file (or a new session) opens on: its nodes.
            pub const DATA: Pane = Pane::$data;
            /// The help pane (`?` toggles it).
            pub const HELP: Pane = Pane::$help;

            /// The tab title.
            pub const fn title(self) -> &'static str {
                match self {
                    $(Pane::$id => $title,)*
                }
            }

            /// The help line of the key that goes to it (`Nodes pane`).
            pub const fn goto_help(self) -> &'static str {
                match self {
                    $(Pane::$id => concat!($title, " pane"),)*
                }
            }
        }
    };
}
crate::tui_panes!(pane_ids);

impl Pane {
    /// Position in tab order.
    pub fn index(self) -> usize {
        Pane::ALL.iter().position(|p| *p == self).unwrap_or(0)
    }
}

/// An edit of a prompt's text other than typing and Backspace.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PromptEdit {
    /// Cursor one character left.
    Left,
    /// Cursor one character right.
    Right,
    /// Cursor to the start.
    Home,
    /// Cursor to the end.
    End,
    /// Delete the character under the cursor.
    Delete,
    /// Delete from the start to the cursor (readline's Ctrl-U).
    KillStart,
    /// Delete the word (or path component) before the cursor (Ctrl-W).
    KillWord,
    /// Complete the path before the cursor (Tab).
    Complete,
}

impl PromptKind {
    /// Whether the prompt asks for a file or directory (Tab completes paths).
    pub fn is_path(self) -> bool {
        matches!(
            self,
            PromptKind::DataPath
                | PromptKind::PredictData
                | PromptKind::PredictSave
                | PromptKind::ExportDot
                | PromptKind::ExportBif
                | PromptKind::Reference
                | PromptKind::SlurmExport
                | PromptKind::SlurmImport
        )
    }
}

/// What a text prompt asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PromptKind {
    /// Manual boundaries of the selected node.
    Boundaries,
    /// PCA variance fraction of the selected node.
    PcaVariance,
    /// PCA components of the selected node.
    PcaComponents,
    /// The data file.
    DataPath,
    /// Evaluation target.
    Target,
    /// Node the test split is stratified by.
    SplitBy,
    /// Test rows per state.
    TestRows,
    /// Session seed.
    Seed,
    /// Directory (and shard count) to write SLURM job scripts for the learning step into.
    SlurmExport,
    /// A SLURM job directory whose finished parts become the learning result.
    SlurmImport,
    /// A CSV of new raw rows to predict the target of with the session's model.
    PredictData,
    /// Where to save the shown predictions (CSV).
    PredictSave,
    /// The file to export the DAG to (DOT).
    ExportDot,
    /// The file to export the fitted network to (BIF).
    ExportBif,
    /// A node to find by name (or part of it) in the pane's list.
    Find,
    /// A network to compare the DAG with (DOT, BIF or a session).
    Reference,
}

impl PromptKind {
    /// The prompt text.
    pub fn label(self) -> &'static str {
        match self {
            PromptKind::Boundaries => "boundaries (',' between values, ';' between dimensions)",
            PromptKind::PcaVariance => "PCA variance to keep (0-1 or %)",
            PromptKind::PcaComponents => "PCA components",
            PromptKind::DataPath => "data file (CSV)",
            PromptKind::Target => "evaluation target node",
            PromptKind::SplitBy => "split by (discrete node, or 'none')",
            PromptKind::TestRows => "test: 50 per state, 20%, 10-fold [fixed], file PATH; 0 none",
            PromptKind::Seed => "session seed",
            PromptKind::SlurmExport => "SLURM job directory [shards] (the session is saved first)",
            PromptKind::SlurmImport => "SLURM job directory to import the finished parts of",
            PromptKind::PredictData => "CSV of new rows to predict (raw columns; empty = missing)",
            PromptKind::PredictSave => "save the predictions to (CSV)",
            PromptKind::ExportDot => "export the DAG (DOT) to",
            PromptKind::ExportBif => "export the fitted network (BIF) to",
            PromptKind::Find => "find node (name or part; empty: the last search)",
            PromptKind::Reference => "compare with (DOT, BIF or session .ron)",
        }
    }
}

/// The kinds of background job.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JobKind {
    /// Read the data (if needed), split and prepare the nodes.
    Prepare,
    /// The learning runs.
    Learn,
    /// Fit the CPTs and evaluate the target.
    FitEvaluate,
    /// Read a new data file.
    LoadData,
    /// Predict new rows with the session's model.
    Predict,
    /// Lay out the DAG pane's drawing.
    Layout,
}

impl JobKind {
    /// A short label for the status bar.
    pub fn label(self) -> &'static str {
        match self {
            JobKind::Prepare => "preparing data",
            JobKind::Learn => "learning",
            JobKind::FitEvaluate => "fitting + evaluating",
            JobKind::LoadData => "reading data",
            JobKind::Predict => "predicting",
            JobKind::Layout => "laying out the DAG",
        }
    }
}

/// What a finished job gives back.
#[derive(Debug, Clone)]
pub enum JobOutput {
    /// Prepared data.
    Prepared {
        /// The table read (kept for re-preparation).
        table: Arc<MixedTable>,
        /// The data file's hash.
        sha256: String,
        /// The preparation.
        prepared: Arc<Prepared>,
        /// The ground truth over the prepared nodes, if the session has one.
        truth: Option<Dag>,
        /// Plot data of every node (see [`crate::prep::view`]).
        views: Arc<Vec<Option<NodeView>>>,
    },
    /// A data file was read.
    DataLoaded {
        /// The table.
        table: Arc<MixedTable>,
        /// Its hash.
        sha256: String,
        /// The path to store in the session.
        stored: String,
        /// Default node specs from its columns when the session's nodes do not fit it
        /// (empty: they fit).
        nodes: Vec<NodeSpec>,
        /// Columns the session's nodes miss, when they do not fit.
        missing: Vec<String>,
    },
    /// Learning finished (or was cancelled: the matrix holds the finished runs, and
    /// `finished_runs` says which they are).
    Learned(compute::Learned),
    /// Fitted and evaluated.
    FitEvaluated {
        /// The fitted network.
        fitted: Box<FittedNet>,
        /// Its summary.
        summary: ParameterSummary,
        /// EM's trace (`missing: Em`), for [`crate::session::model::Results::em`] (boxed:
        /// it keeps the messages small).
        em: Option<Box<crate::session::model::EmTrace>>,
        /// The confusion matrix, when there is a test set and a target.
        confusion: Option<ConfusionMatrix>,
        /// The naive Bayes and TAN baselines on the same split (empty without one).
        baselines: Vec<crate::session::model::Baseline>,
        /// A k-fold split's per-fold scores (`confusion` and `baselines` are then pooled).
        cv: Option<crate::session::model::CrossValidation>,
    },
    /// New rows predicted.
    Predicted {
        /// The file predicted.
        path: PathBuf,
        /// The predictions.
        prediction: Arc<Prediction>,
    },
    /// The DAG pane's drawing laid out.
    LaidOut {
        /// What it was laid out for.
        key: LayoutKey,
        /// The layout.
        layout: crate::network::draw::Layout,
    },
}

/// What a drawing's layout is laid out for: the labels, the arcs and the spacing (the key of
/// the DAG pane's layout cache, [`crate::tui::app::LayoutCache`]).
pub type LayoutKey = (
    Vec<String>,
    Vec<(usize, usize)>,
    crate::network::draw::Spacing,
);

/// A message from a job to the UI.
#[derive(Debug, Clone)]
pub enum JobMsg {
    /// An engine event of a learning job.
    Event(u64, Event),
    /// The job ended.
    Done(u64, JobKind, Result<JobOutput, crate::Error>),
}
