//! The session model (ARCHITECTURE.md, "Sessions"): everything a user has set and computed, in one value.
//!
//! Settings come first (data source, node specs, split, ground truth, learning, edge edits,
//! fitting and evaluation settings); `results` caches what the settings produce; `history`
//! lists the commands applied, in order, for auditing.

use serde::{Deserialize, Serialize};

use crate::data::dataset::Dataset;
use crate::data::missing::Missing;
use crate::ensemble::{
    Counting, EdgeMatrix, EnsembleSpec, Presence, Roots, RunSettings, Subsets, Weighting,
};
use crate::infer::confusion::ConfusionMatrix;
use crate::infer::fit::Prior;
use crate::learn::{Algo, Constraints};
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
    /// Empty cells in the data: an error (the default, not written), `Drop` (listwise
    /// deletion before the split) or `Em` (kept as missing cells: structural EM in every
    /// learning run, EM for the CPTs, missing evidence in the test rows; options in
    /// [`Learning::em`]).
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
    /// What the TUI's DAG pane compares the DAG with (absent: the truth, if any). A view
    /// setting saved with the session: it changes no result, so it is no command, is not in
    /// the history and replay ignores it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference: Option<Reference>,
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

/// The network the DAG pane compares the DAG with ([`Session::reference`]).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub enum Reference {
    /// Compare with nothing.
    Off,
    /// The session's ground truth.
    Truth,
    /// A DOT or BIF file, or another session (`.ron`: its thresholded DAG), relative to
    /// the session file.
    File(String),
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

/// A test split stratified by a discrete node: held-out rows per state, a share of each
/// state's rows, `k`-fold cross-validation, or an external test file.
///
/// RON: `(target: "task", test_per_state: 50)` (the form every session before
/// cross-validation used, still written for [`SplitMethod::PerState`]), or
/// `(target: "task", method: M)` with `M` one of `PerState(50)`, `Fraction(0.2)`,
/// `KFold(10)` or `TestFile("../data/test.csv")` (relative to the session file).
/// `structure: Fixed` keeps the session's DAG in every fold (`KFold` only; the default,
/// `Relearn`, is not written).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "SplitRepr", into = "SplitRepr")]
pub struct Split {
    /// The node whose states are stratified (and, by default, the evaluation target).
    pub target: String,
    /// How the test rows are chosen.
    pub method: SplitMethod,
    /// With `KFold`: whether each fold learns its own structure (the default) or keeps the
    /// session's DAG.
    pub structure: FoldStructure,
}

/// How a [`Split`] chooses its test rows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum SplitMethod {
    /// This many test rows of each state of the target (the rest train).
    PerState(usize),
    /// This share (in (0, 1)) of each state's rows, rounded per state.
    Fraction(f64),
    /// `k`-fold cross-validation: every row is a test row once. The session's own network
    /// is learned on every row; each fold prepares, learns (see [`FoldStructure`]), fits and
    /// evaluates on the other folds, as bnlearn's `bn.cv` does, and the results pool the folds.
    KFold(usize),
    /// Every row of the session's data trains; the rows of this CSV (relative to the
    /// session file) are the test rows, prepared with the training rows' fitted transforms.
    TestFile(String),
}

/// What the folds of a cross-validation learn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum FoldStructure {
    /// Each fold learns its structure on its training rows with the session's learning and
    /// edge settings (bnlearn's `bn.cv` with a learning algorithm): the estimate of the
    /// whole procedure.
    #[default]
    Relearn,
    /// Each fold keeps the session's DAG (learned on every row) and refits the preparation
    /// and the parameters only (`bn.cv` with a fixed network): cheaper, but the structure
    /// has seen the test rows.
    Fixed,
}

impl Split {
    /// `test_per_state` test rows per state of `target`.
    pub fn per_state(target: &str, test_per_state: usize) -> Split {
        Split {
            target: target.to_string(),
            method: SplitMethod::PerState(test_per_state),
            structure: FoldStructure::Relearn,
        }
    }

    /// `k`-fold cross-validation stratified by `target`, each fold relearning the structure.
    pub fn k_fold(target: &str, k: usize) -> Split {
        Split {
            target: target.to_string(),
            method: SplitMethod::KFold(k),
            structure: FoldStructure::Relearn,
        }
    }

    /// The number of folds of a cross-validation, `None` for a single split.
    pub fn folds(&self) -> Option<usize> {
        match self.method {
            SplitMethod::KFold(k) => Some(k),
            _ => None,
        }
    }

    /// Checks the values: at least 1 test row per state, a share in (0, 1), at least 2 folds,
    /// a test file named, and `Fixed` only with `KFold`.
    pub fn check(&self) -> crate::Result<()> {
        let bad = |param: &str, value: String, expected: &str| {
            Err(crate::Error::param("split", param, value, expected))
        };
        match &self.method {
            SplitMethod::PerState(0) => {
                return bad(
                    "rows per state",
                    "0".into(),
                    "at least 1 test row per state",
                )
            }
            SplitMethod::Fraction(f) if !(*f > 0.0 && *f < 1.0) => {
                return bad("test share", f.to_string(), "between 0 and 1 (exclusive)")
            }
            SplitMethod::KFold(k) if *k < 2 => {
                return bad(
                    "folds",
                    k.to_string(),
                    "at least 2 folds for cross-validation",
                )
            }
            SplitMethod::TestFile(p) if p.trim().is_empty() => {
                return bad("test file", "''".into(), "a file path")
            }
            _ => {}
        }
        if self.structure == FoldStructure::Fixed && self.folds().is_none() {
            return bad(
                "structure",
                "Fixed".into(),
                "Relearn: Fixed applies to KFold cross-validation only",
            );
        }
        Ok(())
    }
}

impl SplitMethod {
    /// Parses the typed form (the TUI's test field): `50` (rows per state), `20%` or `0.2`
    /// (a share), `10-fold` (also `10 folds`, `cv10`, `k10`) with an optional ` fixed`
    /// (keep the session's DAG in every fold), or `file PATH`.
    pub fn parse(text: &str) -> crate::Result<(SplitMethod, FoldStructure)> {
        let t = text.trim();
        let bad = || {
            crate::Error::param(
                "split",
                "test",
                format!("'{t}'"),
                "a test split: rows per state (50), a share (20% or 0.2), folds (10-fold, \
                 optionally '10-fold fixed') or 'file PATH'",
            )
        };
        if let Some(path) = t.strip_prefix("file ").or_else(|| t.strip_prefix("file:")) {
            return Ok((
                SplitMethod::TestFile(path.trim().to_string()),
                FoldStructure::Relearn,
            ));
        }
        let lower = t.to_ascii_lowercase();
        let (body, structure) = match lower.strip_suffix("fixed") {
            Some(b) => (b.trim_end().to_string(), FoldStructure::Fixed),
            None => (lower.clone(), FoldStructure::Relearn),
        };
        let folds = ["-fold", " folds", " fold", "folds", "fold"]
            .iter()
            .find_map(|s| body.strip_suffix(s))
            .or_else(|| body.strip_prefix("cv"))
            .or_else(|| body.strip_prefix('k'));
        if let Some(k) = folds {
            let k: usize = k.trim().parse().map_err(|_| bad())?;
            return Ok((SplitMethod::KFold(k), structure));
        }
        if structure == FoldStructure::Fixed {
            return Err(bad());
        }
        if let Some(p) = body.strip_suffix('%') {
            let p: f64 = p.trim().parse().map_err(|_| bad())?;
            return Ok((SplitMethod::Fraction(p / 100.0), structure));
        }
        if let Ok(n) = body.parse::<usize>() {
            return Ok((SplitMethod::PerState(n), structure));
        }
        match body.parse::<f64>() {
            Ok(f) if f > 0.0 && f < 1.0 => Ok((SplitMethod::Fraction(f), structure)),
            _ => Err(bad()),
        }
    }
}

impl std::fmt::Display for SplitMethod {
    /// The typed form [`SplitMethod::parse`] reads back (a share as a percentage).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SplitMethod::PerState(n) => write!(f, "{n}"),
            SplitMethod::Fraction(x) => write!(f, "{}%", percent(*x)),
            SplitMethod::KFold(k) => write!(f, "{k}-fold"),
            SplitMethod::TestFile(p) => write!(f, "file {p}"),
        }
    }
}

/// A share as a percentage without trailing zeros (`0.2` → `20`, `0.125` → `12.5`).
pub fn percent(x: f64) -> String {
    let p = format!("{:.6}", x * 100.0);
    p.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// How a [`Split`] is written: `test_per_state` for per-state splits (so that sessions
/// written before the other methods read and write unchanged), `method` for the others.
#[derive(Serialize, Deserialize)]
#[serde(rename = "Split", deny_unknown_fields)]
struct SplitRepr {
    target: String,
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        with = "plain_option"
    )]
    test_per_state: Option<usize>,
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        with = "plain_option"
    )]
    method: Option<SplitMethod>,
    #[serde(default, skip_serializing_if = "is_relearn")]
    structure: FoldStructure,
}

fn is_relearn(s: &FoldStructure) -> bool {
    *s == FoldStructure::Relearn
}

/// An optional field written as its plain value (`50`, not `Some(50)`).
mod plain_option {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer, T: Serialize>(v: &Option<T>, s: S) -> Result<S::Ok, S::Error> {
        match v {
            Some(x) => x.serialize(s),
            None => s.serialize_none(),
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>, T: Deserialize<'de>>(
        d: D,
    ) -> Result<Option<T>, D::Error> {
        T::deserialize(d).map(Some)
    }
}

impl TryFrom<SplitRepr> for Split {
    type Error = String;

    fn try_from(r: SplitRepr) -> Result<Split, String> {
        let method = match (r.test_per_state, r.method) {
            (Some(n), None) => SplitMethod::PerState(n),
            (None, Some(m)) => m,
            (Some(_), Some(_)) => {
                return Err("split: give test_per_state or method, not both".into())
            }
            (None, None) => {
                return Err("split: give test_per_state (rows per state) or method \
                            (PerState(n), Fraction(f), KFold(k) or TestFile(\"PATH\"))"
                    .into())
            }
        };
        let split = Split {
            target: r.target,
            method,
            structure: r.structure,
        };
        split.check().map_err(|e| format!("split: {e}"))?;
        Ok(split)
    }
}

impl From<Split> for SplitRepr {
    fn from(s: Split) -> SplitRepr {
        let (test_per_state, method) = match s.method {
            SplitMethod::PerState(n) => (Some(n), None),
            m => (None, Some(m)),
        };
        SplitRepr {
            target: s.target,
            test_per_state,
            method,
            structure: s.structure,
        }
    }
}

/// Structure learning settings: an ensemble of runs. The learner, score and runs are the
/// ensemble's own [`RunSettings`] (one type for both, issue 31 §3); the constraints name
/// nodes, and the edge-matrix options come with them. [`Learning::spec`] turns it into the
/// index-based [`crate::ensemble::EnsembleSpec`] for a data set.
///
/// The RON form is flat, every field of [`RunSettings`] beside the others, as sessions have
/// always stored it (read and written through `LearningRepr`, like [`Split`] through
/// `SplitRepr`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(from = "LearningRepr", into = "LearningRepr")]
pub struct Learning {
    /// The learner, its score and the runs.
    pub runs: RunSettings,
    /// Arcs learners must not produce.
    pub forbidden: Vec<(String, String)>,
    /// Arcs learners must produce.
    pub required: Vec<(String, String)>,
    /// Max parents per node.
    pub max_parents: Option<usize>,
    /// Run weighting in the edge matrix.
    pub weighting: Weighting,
    /// Arc counting in the edge matrix.
    pub counting: Counting,
    /// Allow arcs from Gaussian nodes into discrete ones (scored by the conditional Gaussian
    /// score of Andrews et al.); by default they are forbidden, the CLG restriction of
    /// bnlearn and pyAgrum ([`crate::learn::Constraints::forbid_gaussian_into_discrete`]).
    pub gaussian_into_discrete: bool,
    /// EM's options in a session with `missing: Em` (absent: the defaults of
    /// [`EmSettings`]); ignored otherwise. Written only when set.
    pub em: Option<EmSettings>,
}

/// EM's options in a session with `missing: Em` (issue 32 §1): structural EM in every
/// ensemble run (at most `rounds` structure searches), EM for the threshold DAG's CPTs and
/// every round's parameters (stop at relative log-likelihood change `tol`, at most `iters`
/// M-steps). RON: `em: Some((tol: 1e-6, iters: 100, rounds: 10))`, each field optional.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EmSettings {
    /// Relative log-likelihood change at which EM stops (default 1e-6).
    #[serde(default = "default_em_tol")]
    pub tol: f64,
    /// At most this many EM iterations (M-steps) per fit (default 100).
    #[serde(default = "default_em_iters")]
    pub iters: usize,
    /// At most this many structure searches per structural-EM run (default 10).
    #[serde(default = "default_em_rounds")]
    pub rounds: usize,
}

fn default_em_tol() -> f64 {
    crate::infer::em::EmOptions::default().tol
}

fn default_em_iters() -> usize {
    crate::infer::em::EmOptions::default().max_iter
}

fn default_em_rounds() -> usize {
    crate::learn::structural_em::StructuralEmOptions::default().max_rounds
}

impl Default for EmSettings {
    fn default() -> Self {
        EmSettings {
            tol: default_em_tol(),
            iters: default_em_iters(),
            rounds: default_em_rounds(),
        }
    }
}

impl EmSettings {
    /// The options of structural EM (and, in them, of EM) these settings give, checked.
    pub fn options(&self) -> crate::Result<crate::learn::structural_em::StructuralEmOptions> {
        let o = crate::learn::structural_em::StructuralEmOptions {
            max_rounds: self.rounds,
            em: crate::infer::em::EmOptions {
                tol: self.tol,
                max_iter: self.iters,
            },
        };
        o.em.check()?;
        if o.max_rounds == 0 {
            return Err(crate::Error::param("em", "rounds", 0, "at least 1"));
        }
        Ok(o)
    }
}

/// The stored form of [`Learning`]: the fields of [`RunSettings`] flat among the others, in
/// the order sessions write them (`subsets` before `bootstrap`). RON cannot read a
/// `#[serde(flatten)]` struct in its struct syntax, hence this form.
#[derive(Serialize, Deserialize)]
#[serde(rename = "Learning", deny_unknown_fields)]
struct LearningRepr {
    algo: Algo,
    score: ScoreKind,
    #[serde(default)]
    roots: Roots,
    #[serde(default = "one")]
    restarts: usize,
    #[serde(default)]
    subsets: Subsets,
    #[serde(default)]
    bootstrap: Option<usize>,
    #[serde(default)]
    forbidden: Vec<(String, String)>,
    #[serde(default)]
    required: Vec<(String, String)>,
    #[serde(default)]
    max_parents: Option<usize>,
    #[serde(default)]
    weighting: Weighting,
    #[serde(default)]
    counting: Counting,
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    gaussian_into_discrete: bool,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    em: Option<EmSettings>,
}

fn one() -> usize {
    1
}

impl From<LearningRepr> for Learning {
    fn from(r: LearningRepr) -> Learning {
        Learning {
            runs: RunSettings {
                algo: r.algo,
                score: r.score,
                roots: r.roots,
                restarts: r.restarts,
                bootstrap: r.bootstrap,
                subsets: r.subsets,
            },
            forbidden: r.forbidden,
            required: r.required,
            max_parents: r.max_parents,
            weighting: r.weighting,
            counting: r.counting,
            gaussian_into_discrete: r.gaussian_into_discrete,
            em: r.em,
        }
    }
}

impl From<Learning> for LearningRepr {
    fn from(l: Learning) -> LearningRepr {
        let r = l.runs;
        LearningRepr {
            algo: r.algo,
            score: r.score,
            roots: r.roots,
            restarts: r.restarts,
            subsets: r.subsets,
            bootstrap: r.bootstrap,
            forbidden: l.forbidden,
            required: l.required,
            max_parents: l.max_parents,
            weighting: l.weighting,
            counting: l.counting,
            gaussian_into_discrete: l.gaussian_into_discrete,
            em: l.em,
        }
    }
}

/// Node names `arcs` as indices into `names` (an unknown name is an error naming it).
pub fn index_arcs(
    names: &[String],
    arcs: &[(String, String)],
) -> crate::Result<Vec<(usize, usize)>> {
    let idx = |n: &String| {
        names
            .iter()
            .position(|x| x == n)
            .ok_or_else(|| crate::Error::Unknown {
                kind: "node",
                name: n.clone(),
                hint: None,
            })
    };
    arcs.iter().map(|(a, b)| Ok((idx(a)?, idx(b)?))).collect()
}

impl Learning {
    /// Settings with these runs and nothing else: no constraints, the default edge-matrix
    /// options.
    pub fn new(runs: RunSettings) -> Learning {
        Learning {
            runs,
            forbidden: Vec::new(),
            required: Vec::new(),
            max_parents: None,
            weighting: Default::default(),
            counting: Default::default(),
            gaussian_into_discrete: false,
            em: None,
        }
    }

    /// The default ensemble (issue 25): [`RunSettings::default_ensemble`] (BOSS with
    /// [`crate::ensemble::DEFAULT_RUNS`] runs from seeded start orders, BIC), no
    /// constraints; what a session without learning settings learns with (the TUI's Learn
    /// pane).
    pub fn default_ensemble() -> Learning {
        Learning::new(RunSettings::default_ensemble())
    }

    /// Checks the settings that need no data: the learner's parameters and the run
    /// settings ([`crate::ensemble::plan::check_runs`]: roots and restarts only where they
    /// change the runs).
    pub fn check(&self) -> crate::Result<()> {
        self.runs.check().map(drop)
    }

    /// The ensemble these settings run on `data` with `seed`: the score resolved for the
    /// data, the named arcs as indices (an unknown name is an error) and, unless
    /// `gaussian_into_discrete`, the arcs from Gaussian into discrete nodes forbidden.
    pub fn spec(&self, data: &Dataset, seed: u64) -> crate::Result<EnsembleSpec> {
        let names = data.names();
        let mut constraints = Constraints {
            forbidden: index_arcs(names, &self.forbidden)?,
            required: index_arcs(names, &self.required)?,
            max_parents: self.max_parents,
        };
        if !self.gaussian_into_discrete {
            constraints.forbid_gaussian_into_discrete(data);
        }
        Ok(EnsembleSpec {
            runs: self.runs.for_data(data)?,
            constraints,
            seed,
        })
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

impl std::fmt::Display for Threshold {
    /// `auto` or the value: the text [`Threshold::parse`] reads back as this setting.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Threshold::Value(v) => write!(f, "{v}"),
            Threshold::Auto => f.write_str("auto"),
        }
    }
}

impl Threshold {
    /// Parses `auto` or a number in [0, 1] (the command line's `--threshold`): a share of
    /// runs outside [0, 1] would silently give the empty or the full DAG, so it is refused.
    pub fn parse(text: &str) -> crate::Result<Threshold> {
        if text == "auto" {
            return Ok(Threshold::Auto);
        }
        let v: f64 = text.parse().map_err(|_| {
            crate::Error::param(
                "edges",
                "threshold",
                format!("'{text}'"),
                "a share of runs in [0, 1], or 'auto'",
            )
        })?;
        if !(0.0..=1.0).contains(&v) {
            return Err(crate::Error::param(
                "edges",
                "threshold",
                text,
                "a share of runs in [0, 1], or 'auto'",
            ));
        }
        Ok(Threshold::Value(v))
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
    /// Cross-validation (a `KFold` split): the network's and the baselines' scores fold by
    /// fold; `confusion` and `baselines` then hold the matrices pooled over the folds.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cv: Option<CrossValidation>,
    /// SHA-256 of the test file of a `TestFile` split, when its rows were read.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub test_sha256: Option<String>,
    /// The fitted network (CPTs or the mixed network) with the fingerprint of what it was
    /// fitted from, so that `predict` and `export` need no training file (issue 32 §3);
    /// absent in sessions computed before it was stored.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub network: Option<crate::session::stored::StoredNetwork>,
    /// EM's fit of the threshold DAG in a session with `missing: Em`: the observed-data
    /// log-likelihood per iteration, compared by replay; absent otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub em: Option<EmTrace>,
}

/// How EM fitted a session's network (`missing: Em`, [`Results::em`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EmTrace {
    /// The observed-data log-likelihood of the start and of every M-step's CPTs.
    pub log_likelihood: Vec<f64>,
    /// M-steps run.
    pub iterations: usize,
    /// Whether the tolerance was met within the budget.
    pub converged: bool,
    /// Training cells that were missing.
    pub missing_cells: usize,
}

/// The scores of a cross-validation, fold by fold (fold `i` is the `i`-th of
/// [`crate::data::split::stratified_folds`]).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CrossValidation {
    /// The session's learning procedure (or its fixed DAG) on each fold's test rows.
    pub folds: Vec<FoldScore>,
    /// The classifier baselines on the same folds, in the order of [`Results::baselines`].
    #[serde(default)]
    pub baselines: Vec<BaselineFolds>,
}

/// One fold's result: its test rows, how many were classified right, and the arcs of the
/// network used on it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FoldScore {
    /// Test rows of the fold.
    pub rows: u64,
    /// Rows whose most probable state was the true one.
    pub correct: u64,
    /// Arcs of the fold's DAG.
    pub arcs: usize,
}

/// A classifier baseline's scores fold by fold.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BaselineFolds {
    /// The learner (`nb`, `tan`).
    pub algo: String,
    /// Its score on each fold.
    pub folds: Vec<FoldScore>,
}

impl FoldScore {
    /// The fold's accuracy (0 without rows).
    pub fn accuracy(&self) -> f64 {
        if self.rows == 0 {
            0.0
        } else {
            self.correct as f64 / self.rows as f64
        }
    }
}

/// The mean and the sample standard deviation (divisor `k - 1`, as R's `sd`) of the folds'
/// accuracies; the deviation is 0 for a single fold.
pub fn fold_mean_sd(folds: &[FoldScore]) -> (f64, f64) {
    let k = folds.len();
    if k == 0 {
        return (0.0, 0.0);
    }
    let acc: Vec<f64> = folds.iter().map(FoldScore::accuracy).collect();
    let mean = acc.iter().sum::<f64>() / k as f64;
    if k == 1 {
        return (mean, 0.0);
    }
    let var = acc.iter().map(|a| (a - mean) * (a - mean)).sum::<f64>() / (k - 1) as f64;
    (mean, var.sqrt())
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
        let i = Stage::ALL.iter().position(|s| *s == self)?;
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
            Command::SetSplit(Some(s)) => match &s.method {
                SplitMethod::PerState(n) => {
                    format!("split: {n} test rows per state of {}", s.target)
                }
                SplitMethod::Fraction(f) => {
                    format!(
                        "split: {}% of each state of {} tested",
                        percent(*f),
                        s.target
                    )
                }
                SplitMethod::KFold(k) => format!(
                    "split: {k}-fold cross-validation by {}{}",
                    s.target,
                    if s.structure == FoldStructure::Fixed {
                        " (fixed structure)"
                    } else {
                        ""
                    }
                ),
                SplitMethod::TestFile(p) => format!("split: test rows from {p}"),
            },
            Command::SetSplit(None) => "no test split".into(),
            Command::SetLearning(l) => {
                format!("learning: {} with {}", l.runs.algo.name(), l.runs.score)
            }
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A session's `learning` stays flat in RON (issue 31 §3): the run settings among the
    /// other fields, in the stored order, the defaults filled in, a misspelt field refused
    /// at its line; and the spec it gives is its run settings with the names as indices.
    #[test]
    fn learning_reads_and_writes_the_flat_stored_form() {
        let text = "(algo: Hc(()), score: BDeu(ess: 2.0), roots: List([\"b\"]), restarts: 3, \
                    subsets: Cover(size: 2), bootstrap: Some(4), forbidden: [(\"a\", \"b\")], \
                    required: [], max_parents: Some(1), weighting: Score, counting: Equivalence, \
                    gaussian_into_discrete: true)";
        let l: Learning = crate::io_util::parse_ron("l.ron", text).unwrap();
        assert_eq!(l.runs.restarts, 3);
        assert_eq!(l.runs.bootstrap, Some(4));
        assert_eq!(l.runs.roots, Roots::List(vec!["b".into()]));
        assert_eq!(l.runs.subsets, Subsets::Cover { size: 2 });
        assert_eq!(l.runs.score, ScoreKind::BDeu { ess: 2.0 });
        assert_eq!(l.forbidden, vec![("a".to_string(), "b".to_string())]);
        assert!(l.gaussian_into_discrete);
        let written = ron::to_string(&l).unwrap();
        assert!(
            written.starts_with("(algo:Hc(("),
            "flat, no nested run settings: {written}"
        );
        let order = [
            "algo:",
            "score:",
            "roots:",
            "restarts:",
            "subsets:",
            "bootstrap:",
            "forbidden:",
            "required:",
            "max_parents:",
            "weighting:",
            "counting:",
            "gaussian_into_discrete:",
        ];
        let at: Vec<usize> = order.iter().map(|f| written.find(f).unwrap()).collect();
        assert!(at.windows(2).all(|w| w[0] < w[1]), "{written}");
        let back: Learning = crate::io_util::parse_ron("l.ron", &written).unwrap();
        assert_eq!(back, l);
        // Defaults: what an old file leaves out.
        let short: Learning =
            crate::io_util::parse_ron("l.ron", "(algo: K2(()), score: Bic)").unwrap();
        assert_eq!(
            short,
            Learning::new(crate::ensemble::RunSettings::single(
                Algo::from_name("k2").unwrap(),
                ScoreKind::Bic
            ))
        );
        assert!(!ron::to_string(&short)
            .unwrap()
            .contains("gaussian_into_discrete"));
        let e = crate::io_util::parse_ron::<Learning>(
            "l.ron",
            "(algo: K2(()),\n score: Bic,\n restart: 2)",
        )
        .unwrap_err();
        assert_eq!(e.kind(), crate::error::ErrorKind::Parse, "{e}");
        assert!(e.to_string().contains("l.ron:3:"), "{e}");
        // The spec on data with nodes a, b: the forbidden arc by index, the run settings as
        // they are (a discrete score stays itself).
        let data = crate::data::csv::discrete_from_raw(
            &crate::data::raw::RawCsv::parse("d.csv", "a,b\nx,y\ny,x\n".as_bytes()).unwrap(),
            None,
        )
        .unwrap();
        let spec = l.spec(&data, 7).unwrap();
        assert_eq!(spec.runs, l.runs);
        assert_eq!(spec.constraints.forbidden, vec![(0, 1)]);
        assert_eq!(spec.constraints.max_parents, Some(1));
        assert_eq!(spec.seed, 7);
        let unknown = Learning {
            required: vec![("a".into(), "q".into())],
            ..l.clone()
        };
        assert_eq!(
            unknown.spec(&data, 7).unwrap_err().kind(),
            crate::error::ErrorKind::Unknown
        );
    }

    #[test]
    fn thresholds_print_as_they_parse() {
        for t in [
            Threshold::Auto,
            Threshold::Value(0.5),
            Threshold::Value(0.125),
        ] {
            assert_eq!(Threshold::parse(&t.to_string()).unwrap(), t);
        }
        assert_eq!(Threshold::Value(0.5).to_string(), "0.5");
        for bad in ["1.5", "-0.1", "NaN", "inf"] {
            let e = Threshold::parse(bad).unwrap_err();
            let p = e.param_error().unwrap_or_else(|| panic!("{bad}: {e}"));
            assert_eq!((p.param.as_str(), p.value.as_str()), ("threshold", bad));
        }
        assert_eq!(Threshold::parse("1").unwrap(), Threshold::Value(1.0));
        assert_eq!(Threshold::parse("0").unwrap(), Threshold::Value(0.0));
    }

    fn read(text: &str) -> crate::Result<Split> {
        crate::io_util::parse_ron("s.ron", text)
    }

    #[test]
    fn old_splits_read_and_write_unchanged_and_new_methods_round_trip() {
        let old = "(target: \"task\", test_per_state: 50)";
        let s = read(old).unwrap();
        assert_eq!(s, Split::per_state("task", 50));
        let written = ron::to_string(&s).unwrap();
        assert_eq!(written, "(target:\"task\",test_per_state:50)");
        for (text, method, structure) in [
            (
                "(target: \"t\", method: KFold(5))",
                SplitMethod::KFold(5),
                FoldStructure::Relearn,
            ),
            (
                "(target: \"t\", method: KFold(3), structure: Fixed)",
                SplitMethod::KFold(3),
                FoldStructure::Fixed,
            ),
            (
                "(target: \"t\", method: Fraction(0.25))",
                SplitMethod::Fraction(0.25),
                FoldStructure::Relearn,
            ),
            (
                "(target: \"t\", method: TestFile(\"../data/x.csv\"))",
                SplitMethod::TestFile("../data/x.csv".into()),
                FoldStructure::Relearn,
            ),
            (
                "(target: \"t\", method: PerState(7))",
                SplitMethod::PerState(7),
                FoldStructure::Relearn,
            ),
        ] {
            let s = read(text).unwrap();
            assert_eq!((&s.method, s.structure), (&method, structure), "{text}");
            let back: Split = read(&ron::to_string(&s).unwrap()).unwrap();
            assert_eq!(back, s);
        }
        // PerState is written in the old form; the default structure is not written.
        let w = ron::to_string(&read("(target: \"t\", method: PerState(7))").unwrap()).unwrap();
        assert!(
            w.contains("test_per_state:7") && !w.contains("method"),
            "{w}"
        );
        assert!(!ron::to_string(&Split::k_fold("t", 4))
            .unwrap()
            .contains("structure"));
    }

    #[test]
    fn bad_splits_are_errors_with_their_line() {
        for (text, want) in [
            ("(target: \"t\")", "give test_per_state"),
            (
                "(target: \"t\", test_per_state: 5, method: KFold(5))",
                "not both",
            ),
            ("(target: \"t\",\n method: KFold(1))", "at least 2 folds"),
            ("(target: \"t\", method: Fraction(1.5))", "between 0 and 1"),
            (
                "(target: \"t\", test_per_state: 5, structure: Fixed)",
                "KFold cross-validation only",
            ),
            (
                "(target: \"t\", method: TestFile(\"\"))",
                "expected a file path",
            ),
            ("(target: \"t\", folds: 5)", "folds"),
        ] {
            let e = read(text).unwrap_err().to_string();
            assert!(e.starts_with("s.ron:") && e.contains(want), "{text}: {e}");
        }
        let e = read("(target: \"t\",\n method: KFold(1))")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("s.ron:2:"), "{e}");
    }

    #[test]
    fn typed_splits_parse_and_print_back() {
        let p = |t: &str| SplitMethod::parse(t).unwrap();
        assert_eq!(p("50"), (SplitMethod::PerState(50), FoldStructure::Relearn));
        assert_eq!(
            p("20%"),
            (SplitMethod::Fraction(0.2), FoldStructure::Relearn)
        );
        assert_eq!(
            p("0.3"),
            (SplitMethod::Fraction(0.3), FoldStructure::Relearn)
        );
        for t in ["10-fold", "10 folds", "cv10", "k 10", "10fold"] {
            assert_eq!(
                p(t),
                (SplitMethod::KFold(10), FoldStructure::Relearn),
                "{t}"
            );
        }
        assert_eq!(
            p("5-fold fixed"),
            (SplitMethod::KFold(5), FoldStructure::Fixed)
        );
        assert_eq!(
            p("file data/a b.csv"),
            (
                SplitMethod::TestFile("data/a b.csv".into()),
                FoldStructure::Relearn
            )
        );
        for bad in ["", "x", "1.5", "20% fixed", "-fold", "10-fold fixd"] {
            assert!(SplitMethod::parse(bad).is_err(), "{bad}");
        }
        for m in [
            SplitMethod::PerState(3),
            SplitMethod::Fraction(0.125),
            SplitMethod::KFold(7),
            SplitMethod::TestFile("t.csv".into()),
        ] {
            assert_eq!(p(&m.to_string()).0, m);
        }
    }

    #[test]
    fn fold_mean_and_sample_deviation_by_hand() {
        let f = |rows, correct| FoldScore {
            rows,
            correct,
            arcs: 0,
        };
        // Accuracies 0.5, 0.75, 1: mean 0.75, sample variance (0.0625 + 0 + 0.0625) / 2.
        let (m, sd) = fold_mean_sd(&[f(4, 2), f(4, 3), f(2, 2)]);
        assert!((m - 0.75).abs() < 1e-15);
        assert!((sd - 0.0625f64.sqrt()).abs() < 1e-15);
        assert_eq!(fold_mean_sd(&[f(3, 1)]), (1.0 / 3.0, 0.0));
        assert_eq!(fold_mean_sd(&[]), (0.0, 0.0));
    }
}
