//! The session model (ARCHITECTURE.md, "Sessions"): everything a user has set and computed, in one value.
//!
//! Settings come first (data source, node specs, split, ground truth, learning, edge edits,
//! fitting and evaluation settings); `results` caches what the settings produce; `history`
//! lists the commands applied, in order, for auditing.

use serde::{Deserialize, Serialize};

use crate::data::missing::Missing;
use crate::ensemble::{Counting, EdgeMatrix, Presence, Roots, Subsets, Weighting};
use crate::infer::confusion::ConfusionMatrix;
use crate::infer::fit::Prior;
use crate::learn::Algo;
use crate::prep::pipeline::Prepared;
use crate::prep::spec::NodeSpec;
use crate::score::ScoreKind;

/// The session file format version this build reads and writes.
///
/// Version 2 (this one): the threshold's presence rule defaults to `Undirected`, and
/// `GsMwst` means the thesis's full-tree start (`forest: false`). Version 1 files are
/// migrated on read ([`crate::session::parse`]) so that they keep their meaning: no
/// `presence` means `Directed`, and `GsMwst` gets `forest: true`.
pub const VERSION: u32 = 2;

/// A whole session.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Session {
    /// File format version (see [`VERSION`]).
    pub version: u32,
    /// Session name.
    pub name: String,
    /// Seed of everything random in the session (split, GMM, runs, resamples).
    pub seed: u64,
    /// The data file.
    pub data: DataSource,
    /// Empty cells in the data: an error (the default, not written) or `Drop` (listwise
    /// deletion before the split).
    #[serde(default, skip_serializing_if = "Missing::is_default")]
    pub missing: Missing,
    /// How each node is built from the data's columns.
    pub nodes: Vec<NodeSpec>,
    /// Held-out test rows for evaluation.
    #[serde(default)]
    pub split: Option<Split>,
    /// Optional ground-truth network (BIF or DOT), relative to the session file.
    #[serde(default)]
    pub truth: Option<String>,
    /// Structure learning settings.
    #[serde(default)]
    pub learning: Option<Learning>,
    /// Threshold and expert edits of the edge matrix.
    #[serde(default)]
    pub edges: Edges,
    /// Parameter fitting and evaluation settings.
    #[serde(default)]
    pub model: Option<Model>,
    /// Cached results of the last computation.
    #[serde(default)]
    pub results: Option<Results>,
    /// Commands applied, in order (the undo stack: the TUI's `u` takes the last one back).
    #[serde(default)]
    pub history: Vec<HistoryEntry>,
    /// The redo branch: the commands undone since the last edit, the most recently undone
    /// last (the TUI's Ctrl-R applies it again). The next command clears it. Written only
    /// when not empty.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub redo: Vec<HistoryEntry>,
}

/// Where the data comes from.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DataSource {
    /// CSV path, relative to the session file.
    pub path: String,
    /// SHA-256 of the file when the session was last computed (hex), if known.
    #[serde(default)]
    pub sha256: Option<String>,
}

/// A stratified test split.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Split {
    /// The node whose states are stratified (and, by default, the evaluation target).
    pub target: String,
    /// Test rows per state of the target.
    pub test_per_state: usize,
}

/// Structure learning settings: an ensemble of runs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Learning {
    /// The learner and its parameters.
    pub algo: Algo,
    /// The score.
    pub score: ScoreKind,
    /// Roots for mwst / k2 / gs-mwst.
    #[serde(default)]
    pub roots: Roots,
    /// Runs per (subset, resample, root).
    #[serde(default = "one")]
    pub restarts: usize,
    /// Node subsets.
    #[serde(default)]
    pub subsets: Subsets,
    /// Bootstrap resamples.
    #[serde(default)]
    pub bootstrap: Option<usize>,
    /// Arcs learners must not produce.
    #[serde(default)]
    pub forbidden: Vec<(String, String)>,
    /// Arcs learners must produce.
    #[serde(default)]
    pub required: Vec<(String, String)>,
    /// Max parents per node.
    #[serde(default)]
    pub max_parents: Option<usize>,
    /// Run weighting in the edge matrix.
    #[serde(default)]
    pub weighting: Weighting,
    /// Arc counting in the edge matrix.
    #[serde(default)]
    pub counting: Counting,
    /// Allow arcs from Gaussian nodes into discrete ones (scored by the conditional Gaussian
    /// score of Andrews et al.); by default they are forbidden, the CLG restriction of
    /// bnlearn and pyAgrum ([`crate::learn::Constraints::forbid_gaussian_into_discrete`]).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub gaussian_into_discrete: bool,
}

fn one() -> usize {
    1
}

impl Learning {
    /// The default ensemble (issue 25): [`crate::ensemble::default_algo`] (BOSS) with
    /// [`crate::ensemble::DEFAULT_RUNS`] runs from seeded start orders, BIC, no constraints;
    /// what a session without learning settings learns with (the TUI's Learn pane).
    pub fn default_ensemble() -> Learning {
        Learning {
            algo: crate::ensemble::default_algo(),
            score: ScoreKind::Bic,
            roots: Roots::Default,
            restarts: crate::ensemble::DEFAULT_RUNS,
            subsets: Subsets::All,
            bootstrap: None,
            forbidden: Vec::new(),
            required: Vec::new(),
            max_parents: None,
            weighting: Default::default(),
            counting: Default::default(),
            gaussian_into_discrete: false,
        }
    }

    /// Checks the settings that need no data: the learner's parameters and the run
    /// settings ([`crate::ensemble::plan::check_runs`]: roots and restarts only where they
    /// change the runs).
    pub fn check(&self) -> crate::Result<()> {
        crate::ensemble::plan::check_runs(&self.algo, &self.roots, self.restarts, self.bootstrap)
    }
}

/// The threshold setting.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Threshold {
    /// A fixed value in [0, 1].
    Value(f64),
    /// Scutari & Nagarajan's L1 threshold, recomputed from the matrix.
    Auto,
}

impl Default for Threshold {
    fn default() -> Self {
        Threshold::Value(0.5)
    }
}

impl Threshold {
    /// Parses `auto` or a number (the command line's `--threshold`; the range is checked
    /// when the threshold is applied).
    pub fn parse(text: &str) -> crate::Result<Threshold> {
        if text == "auto" {
            return Ok(Threshold::Auto);
        }
        text.parse().map(Threshold::Value).map_err(|_| {
            crate::Error::bad_param(format!("threshold '{text}' is not a number or 'auto'"))
        })
    }

    /// The threshold this setting gives on the directed shares `share`: the set value, or
    /// the automatic (L1) one over the pair strengths of the `presence` rule.
    pub fn value(self, share: &[Vec<f64>], presence: Presence) -> f64 {
        match self {
            Threshold::Value(v) => v,
            Threshold::Auto => crate::ensemble::auto_threshold(
                &crate::ensemble::threshold::pair_strengths_with(share, presence),
            ),
        }
    }
}

fn is_default_presence(p: &Presence) -> bool {
    *p == Presence::default()
}

/// Threshold and expert edits.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Edges {
    /// The threshold.
    #[serde(default)]
    pub threshold: Threshold,
    /// What the threshold is compared with (default: the undirected strength; written only
    /// when it is not the default; version 1 files, whose default was the directed share,
    /// are migrated on read).
    #[serde(default, skip_serializing_if = "is_default_presence")]
    pub presence: Presence,
    /// Arcs the expert forces into the DAG.
    #[serde(default)]
    pub forced: Vec<(String, String)>,
    /// Arcs the expert forbids.
    #[serde(default)]
    pub forbidden: Vec<(String, String)>,
}

/// Parameter fitting and evaluation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Model {
    /// Prior for the CPTs.
    #[serde(default = "default_prior")]
    pub prior: Prior,
    /// Evaluation target (default: the split's target).
    #[serde(default)]
    pub target: Option<String>,
    /// Evidence nodes for classification (empty: every other node).
    #[serde(default)]
    pub evidence: Vec<String>,
    /// Read from older session files only: there it said that the DAG changed since the
    /// parameters were fitted. [`crate::session::parse`] moves it into the one stale marker,
    /// [`Results::stale`] (`Some(Fit)`), and clears it; it is never written.
    #[serde(default, skip_serializing_if = "is_false")]
    pub stale: bool,
}

fn is_false(b: &bool) -> bool {
    !*b
}

fn default_prior() -> Prior {
    Prior::BDeu { ess: 1.0 }
}

/// Cached results.
///
/// They follow one rule for stale stages (ARCHITECTURE.md, "Sessions", *Stale results*):
/// [`Results::stale`] names the first stage whose results are absent because its inputs
/// changed after it was computed (or it was not computed since); every stage before it is
/// stored, and replay computes exactly those stages.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Results {
    /// The first stage these results do not hold (it and every later stage are stale: a
    /// setting they depend on changed, and they were not computed again yet); `None`: every
    /// stage the settings ask for is stored. Written only when set.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stale: Option<Stage>,
    /// Per-node state counts and method after preparation.
    #[serde(default)]
    pub nodes: Vec<NodeResult>,
    /// Training / test rows.
    #[serde(default)]
    pub rows: (usize, usize),
    /// Runs planned and finished.
    #[serde(default)]
    pub runs: (usize, usize),
    /// Which runs finished, when a cancel stopped the learning before every planned run did
    /// (each run has its own seed, so replay runs exactly these; absent: every run).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub finished_runs: Option<crate::session::finished::FinishedRuns>,
    /// The edge matrix.
    #[serde(default)]
    pub edge_matrix: Option<EdgeMatrix>,
    /// The threshold actually used.
    #[serde(default)]
    pub threshold: Option<f64>,
    /// The DAG's arcs.
    #[serde(default)]
    pub dag: Vec<(String, String)>,
    /// Arcs skipped because they would close a cycle.
    #[serde(default)]
    pub skipped: Vec<(String, String)>,
    /// Score of the DAG on the training data (the learning score).
    #[serde(default)]
    pub score: Option<f64>,
    /// SHD against the ground truth, when there is one.
    #[serde(default)]
    pub shd: Option<usize>,
    /// Fitted parameters summary.
    #[serde(default)]
    pub parameters: Option<ParameterSummary>,
    /// Confusion matrix of the target on the test rows.
    #[serde(default)]
    pub confusion: Option<Confusion>,
    /// The fitted preparation (per node its columns, PCA, boundaries or mixture), as fitted
    /// on the training rows; absent in sessions computed before it was stored.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub prep: Option<Prepared>,
    /// Classifier baselines (naive Bayes, TAN for the target) on the same split: their
    /// confusion matrices, to compare with the learned network's.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub baselines: Vec<Baseline>,
}

/// A classifier baseline's result on the test rows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Baseline {
    /// The learner (`nb`, `tan`).
    pub algo: String,
    /// Its arcs.
    pub arcs: usize,
    /// Its confusion matrix on the test rows.
    pub confusion: Confusion,
}

/// A confusion matrix as stored in a session (the same content as
/// [`ConfusionMatrix`], in plain RON structure form).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Confusion {
    /// Target node.
    pub target: String,
    /// Target states (row and column labels).
    pub states: Vec<String>,
    /// `counts[true][predicted]`.
    pub counts: Vec<Vec<u64>>,
    /// `mean_posterior[true][state]`.
    pub mean_posterior: Vec<Vec<f64>>,
}

impl From<&ConfusionMatrix> for Confusion {
    fn from(m: &ConfusionMatrix) -> Self {
        Confusion {
            target: m.target.clone(),
            states: m.states.clone(),
            counts: m.counts.clone(),
            mean_posterior: m.mean_posterior.clone(),
        }
    }
}

impl Confusion {
    /// Number of rows classified.
    pub fn rows(&self) -> u64 {
        self.to_matrix().rows()
    }

    /// Overall accuracy (share of rows whose argmax is the true state).
    pub fn accuracy(&self) -> f64 {
        self.to_matrix().accuracy()
    }

    /// Accuracy per true state (`None` for a state with no rows).
    pub fn per_state(&self) -> Vec<Option<f64>> {
        self.to_matrix().per_state()
    }

    /// The full matrix type (accuracies and JSON shape).
    pub fn to_matrix(&self) -> ConfusionMatrix {
        ConfusionMatrix {
            target: self.target.clone(),
            states: self.states.clone(),
            counts: self.counts.clone(),
            mean_posterior: self.mean_posterior.clone(),
        }
    }
}

/// One prepared node.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NodeResult {
    /// Node name.
    pub name: String,
    /// Dimensions after reduction.
    pub dims: usize,
    /// State names.
    pub states: Vec<String>,
    /// Hard training counts per state.
    pub counts: Vec<usize>,
}

/// What fitting produced.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParameterSummary {
    /// Free parameters of the fitted network.
    pub free_parameters: usize,
    /// Parent configurations never seen in the training data (they got the prior).
    pub unseen_configurations: usize,
    /// Log-likelihood of the training data under the fitted network.
    pub log_likelihood: f64,
}

impl Results {
    /// Empty results whose stages from `stage` on are stale (nothing stored from there).
    pub fn stale_from(stage: Stage) -> Results {
        Results {
            stale: Some(stage),
            ..Results::default()
        }
    }

    /// Records that the results of `stage` are stored again: when `stage` was the first
    /// stale one, the next stage becomes the first (none after the last). A stage after the
    /// first stale one cannot be current, so for any other stage nothing changes.
    pub fn computed(&mut self, stage: Stage) {
        if self.stale == Some(stage) {
            self.stale = stage.next();
        }
    }

    /// Whether the results of `stage` are stored (it is before the first stale stage).
    pub fn holds(&self, stage: Stage) -> bool {
        self.stale.is_none_or(|s| stage < s)
    }
}

/// One applied command.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HistoryEntry {
    /// When (RFC 3339, UTC).
    pub time: String,
    /// What.
    pub command: Command,
    /// The settings the command changed, with their values before it: what undoing it
    /// restores (`crate::session::undo`). Absent in entries written before undo existed;
    /// those cannot be undone.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub before: Option<Vec<Setting>>,
    /// Applied by the same user action as the entry before it (the TUI's Enter in the Learn
    /// pane sets the learning and runs it): undone and redone together with it. Written
    /// only when set.
    #[serde(default, skip_serializing_if = "is_false")]
    pub joined: bool,
}

/// A setting's value, as an entry's [`HistoryEntry::before`] keeps it: each variant is one
/// field of the session's settings (the node specs either whole or, when a command changed
/// one, that node's spec alone).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Setting {
    /// [`Session::seed`].
    Seed(u64),
    /// [`Session::data`].
    Data(DataSource),
    /// [`Session::missing`].
    Missing(Missing),
    /// [`Session::nodes`], whole.
    Nodes(Vec<NodeSpec>),
    /// One node's spec (the node of this name, at its place in [`Session::nodes`]).
    Node(NodeSpec),
    /// [`Session::split`].
    Split(Option<Split>),
    /// [`Session::truth`].
    Truth(Option<String>),
    /// [`Session::learning`].
    Learning(Option<Learning>),
    /// [`Edges::threshold`].
    Threshold(Threshold),
    /// [`Edges::presence`].
    Presence(Presence),
    /// [`Edges::forced`].
    Forced(Vec<(String, String)>),
    /// [`Edges::forbidden`].
    Forbidden(Vec<(String, String)>),
    /// [`Session::model`].
    Model(Option<Model>),
}

/// A user's change to a session.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Command {
    /// Replace the spec of the node with this name (reduction, discretizer, soft factor).
    SetDiscretization(NodeSpec),
    /// Set or clear the test split.
    SetSplit(Option<Split>),
    /// Set the learning settings.
    SetLearning(Learning),
    /// Ask for the learning runs to be (re)computed.
    RunLearning,
    /// Set the threshold.
    SetThreshold(Threshold),
    /// Set what the threshold is compared with (directed share or undirected strength).
    SetPresence(Presence),
    /// Force an arc into the DAG (clears a forbid of the same arc).
    ForceEdge(String, String),
    /// Forbid an arc (clears a force of the same arc).
    ForbidEdge(String, String),
    /// Remove any force or forbid of an arc.
    ClearEdge(String, String),
    /// Set fitting / evaluation settings and ask for the parameters to be fitted.
    FitParameters(Model),
    /// Ask for the target to be evaluated on the test rows.
    Evaluate,
    /// Set the session seed.
    SetSeed(u64),
    /// Use another data file: `path` relative to the session file (its hash is recorded
    /// again when the data is next read). A non-empty `nodes` replaces the node specs (e.g.
    /// a new session's defaults from the file's columns); settings that name a node no
    /// longer present are then dropped (split, fitting target and evidence, arc edits and
    /// learning constraints), and so is the ground truth.
    SetData {
        /// The CSV path.
        path: String,
        /// New node specs (empty: keep the current ones).
        #[serde(default)]
        nodes: Vec<NodeSpec>,
    },
}

/// Which stages a command makes stale (the stages are ordered: each needs the previous).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum Stage {
    /// Data preparation (split + discretization).
    Prepare,
    /// Learning runs and the edge matrix.
    Learn,
    /// Threshold → DAG.
    Threshold,
    /// Parameter fitting.
    Fit,
    /// Evaluation.
    Evaluate,
}

impl Stage {
    /// Every stage, in order.
    pub const ALL: [Stage; 5] = [
        Stage::Prepare,
        Stage::Learn,
        Stage::Threshold,
        Stage::Fit,
        Stage::Evaluate,
    ];

    /// The stage after this one (`None` after `Evaluate`).
    pub fn next(self) -> Option<Stage> {
        let i = Stage::ALL.iter().position(|s| *s == self).expect("listed");
        Stage::ALL.get(i + 1).copied()
    }
}

impl Command {
    /// The first stage this command invalidates (later stages are invalidated too).
    pub fn stale_from(&self) -> Stage {
        match self {
            Command::SetDiscretization(_)
            | Command::SetSplit(_)
            | Command::SetSeed(_)
            | Command::SetData { .. } => Stage::Prepare,
            Command::SetLearning(_) | Command::RunLearning => Stage::Learn,
            Command::SetThreshold(_)
            | Command::SetPresence(_)
            | Command::ForceEdge(..)
            | Command::ForbidEdge(..)
            | Command::ClearEdge(..) => Stage::Threshold,
            Command::FitParameters(_) => Stage::Fit,
            Command::Evaluate => Stage::Evaluate,
        }
    }

    /// A one-line description for the history view and status bar.
    pub fn describe(&self) -> String {
        match self {
            Command::SetDiscretization(s) => format!("set discretization of {}", s.name),
            Command::SetSplit(Some(s)) => format!(
                "split: {} test rows per state of {}",
                s.test_per_state, s.target
            ),
            Command::SetSplit(None) => "no test split".into(),
            Command::SetLearning(l) => format!("learning: {} with {}", l.algo.name(), l.score),
            Command::RunLearning => "run learning".into(),
            Command::SetThreshold(Threshold::Value(t)) => format!("threshold {t:.2}"),
            Command::SetThreshold(Threshold::Auto) => "automatic threshold".into(),
            Command::SetPresence(Presence::Directed) => "threshold on directed shares".into(),
            Command::SetPresence(Presence::Undirected) => {
                "threshold on undirected strengths".into()
            }
            Command::ForceEdge(a, b) => format!("force {a} -> {b}"),
            Command::ForbidEdge(a, b) => format!("forbid {a} -> {b}"),
            Command::ClearEdge(a, b) => format!("clear {a} -> {b}"),
            Command::FitParameters(_) => "fit parameters".into(),
            Command::Evaluate => "evaluate".into(),
            Command::SetSeed(s) => format!("seed {s}"),
            Command::SetData { path, nodes } if nodes.is_empty() => format!("data {path}"),
            Command::SetData { path, nodes } => {
                format!("data {path} with {} default nodes", nodes.len())
            }
        }
    }
}
