//! Computing a session's results from its settings, stage by stage.
//!
//! Stages: prepare (read the data, split, fit the node transforms on the training rows and
//! apply them to the test rows), learn (the ensemble and its edge matrix), threshold (the
//! DAG from the matrix and the expert's edits), fit (CPTs) and evaluate (the confusion
//! matrix on the test rows). Each stage is a function of the session and the previous
//! stages only, so replay and the TUI compute exactly the same values.

use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::mpsc::Sender;

use sha2::{Digest, Sha256};

use crate::data::dataset::Dataset;
use crate::data::mixed::MixedTable;
use crate::data::split::{stratified, TestSize};
use crate::ensemble::plan::EnsembleSpec;
use crate::ensemble::threshold::{threshold_dag_with, Presence, Thresholded};
use crate::ensemble::{run_ensemble_only, EdgeMatrix, Event, RunOptions};
use crate::infer::confusion::ConfusionMatrix;
use crate::infer::fit::Prior;
pub use crate::infer::model::FittedNet;
use crate::network::compare::{compare, Comparison};
use crate::network::dag::Dag;
use crate::network::dot::read_structure;
use crate::prep::pipeline::{prepare, prepare_with, PrepOptions, Preparation};
use crate::prep::spec::{NodeKind, NodeSpec};
use crate::score::Scorer;
use crate::session::cv::{self, CvOutcome, EvalConfig, FoldData, Structure};
use crate::session::finished::FinishedRuns;
use crate::session::model::{
    index_arcs, Baseline, FoldStructure, NodeResult, ParameterSummary, Results, Session,
    SplitMethod, Stage, Threshold,
};
use crate::session::stored::StoredNetwork;
use crate::{Error, Result};

/// Hex SHA-256 of a file.
pub fn file_sha256(path: &Path) -> Result<String> {
    // Streamed: a data file is never held in memory whole.
    let mut f = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let mut hasher = Sha256::new();
    std::io::copy(&mut f, &mut hasher).map_err(|e| Error::io(path, e))?;
    let digest = hasher.finalize();
    Ok(digest.iter().map(|b| format!("{b:02x}")).collect())
}

/// The folder a session's relative paths (data, truth, references) are relative to: the
/// folder of the real file when `session` is a symlink (as its `.bak` is beside the real
/// file), else of `session` itself; empty for a bare file name (the current folder).
pub fn session_base(session: &Path) -> PathBuf {
    let real = crate::io_util::resolve_symlinks(session).unwrap_or_else(|_| session.to_path_buf());
    real.parent().map(Path::to_path_buf).unwrap_or_default()
}

/// Resolves a session-relative path.
pub fn resolve(base: &Path, rel: &str) -> PathBuf {
    let p = Path::new(rel);
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        base.join(p)
    }
}

/// The loaded data of a session.
#[derive(Debug, Clone)]
pub struct Loaded {
    /// The whole table.
    pub table: MixedTable,
    /// Its SHA-256.
    pub sha256: String,
    /// Whether the hash differs from the one the session recorded.
    pub hash_changed: bool,
    /// Rows dropped for missing cells (`missing: Drop`).
    pub dropped: usize,
}

/// Reads the session's data file.
pub fn load_data(s: &Session, base: &Path) -> Result<Loaded> {
    let path = resolve(base, &s.data.path);
    if !path.exists() {
        if Path::new(&s.data.path).is_relative() {
            // Typically a session copied out of `sessions/`: its `../data/...` is relative
            // to the folder it is in now.
            return Err(Error::no_data(format!(
                "the session's data file {} does not exist ({} is relative to the session's \
                 folder {}); re-point it with `bnlab tui SESSION --data FILE.csv` (or o in \
                 pane 1), or write the absolute path in the session's data: (path: ...)",
                path.display(),
                s.data.path,
                base.display()
            )));
        }
        return Err(Error::no_data(format!(
            "the session's data file {} does not exist",
            path.display()
        )));
    }
    let sha256 = file_sha256(&path)?;
    let hash_changed = s.data.sha256.as_ref().is_some_and(|h| *h != sha256);
    let (table, dropped) = read_table(s, &path)?;
    Ok(Loaded {
        table,
        sha256,
        hash_changed,
        dropped,
    })
}

/// Reads a data (or test) file under the session's missing-value rule: with `missing: Em`
/// its empty cells are kept ([`MixedTable::read_allowing_missing`]); with the number of
/// rows dropped (`missing: Drop`).
fn read_table(s: &Session, path: &Path) -> Result<(MixedTable, usize)> {
    if crate::session::em::is_em(s) {
        return Ok((MixedTable::read_allowing_missing(path)?, 0));
    }
    s.missing.read_table(path)
}

/// The prepared data: training set, optional test set, and the preparation reports.
#[derive(Debug, Clone)]
pub struct Prepared {
    /// Preparation of the training rows (data, fitted transforms, reports, warnings).
    pub prep: Preparation,
    /// The test rows, prepared with the training transforms (none for a `KFold` split:
    /// the session's network trains on every row, and the folds are prepared by
    /// [`cv_stage`]).
    pub test: Option<Dataset>,
    /// SHA-256 of the test file of a `TestFile` split.
    pub test_sha256: Option<String>,
    /// With `missing: Em`: per node, which test rows miss it (missing evidence; an empty
    /// list when none does, and empty without a test set or EM).
    pub test_missing: Vec<Vec<bool>>,
}

/// Stage 1: split and prepare. `base` is the session file's folder (a `TestFile` split's
/// path is relative to it).
pub fn prepare_stage(s: &Session, base: &Path, table: &MixedTable) -> Result<Prepared> {
    let split = split_rows(s, base, table)?;
    let em = crate::session::em::is_em(s);
    let opts = PrepOptions { missing_cells: em };
    let mut prep = prepare_with(&split.train, &s.nodes, s.seed, opts)?;
    let (test, test_missing) = match split.test {
        Some(t) if em => {
            let (d, m) = prep.prepared.apply_with_missing(&t)?;
            (Some(d), m)
        }
        Some(t) => (Some(prep.prepared.apply(&t)?), Vec::new()),
        None => (None, Vec::new()),
    };
    prep.warnings.extend(split.warnings);
    Ok(Prepared {
        prep,
        test,
        test_sha256: split.test_sha256,
        test_missing,
    })
}

/// A session's rows as its split cuts them.
struct SplitRows {
    train: MixedTable,
    test: Option<MixedTable>,
    test_sha256: Option<String>,
    warnings: Vec<String>,
}

/// The session's training and (with a split) test rows of `table`: the stratified split's
/// rows, every row and no test rows for a `KFold` split, every row and the test file's rows
/// for a `TestFile` split. `base` is the session file's folder.
pub fn split_tables(
    s: &Session,
    base: &Path,
    table: &MixedTable,
) -> Result<(MixedTable, Option<MixedTable>)> {
    split_rows(s, base, table).map(|r| (r.train, r.test))
}

fn split_rows(s: &Session, base: &Path, table: &MixedTable) -> Result<SplitRows> {
    let rows = |train, test| SplitRows {
        train,
        test,
        test_sha256: None,
        warnings: Vec::new(),
    };
    let Some(sp) = &s.split else {
        return Ok(rows(table.clone(), None));
    };
    sp.check()?;
    if !s
        .nodes
        .iter()
        .any(|n| n.name == sp.target && n.kind == NodeKind::Discrete)
    {
        return Err(Error::inconsistent(format!(
            "split target '{}' must be a discrete node of the session",
            sp.target
        )));
    }
    let size = match &sp.method {
        SplitMethod::PerState(n) => TestSize::PerState(*n),
        SplitMethod::Fraction(f) => TestSize::Fraction(*f),
        SplitMethod::KFold(_) => return Ok(rows(table.clone(), None)),
        SplitMethod::TestFile(p) => {
            let path = resolve(base, p);
            if !path.exists() {
                return Err(Error::no_data(format!(
                    "the session's test file {} does not exist",
                    path.display()
                )));
            }
            let sha = file_sha256(&path)?;
            let (test, dropped) = read_table(s, &path)?;
            let mut r = rows(table.clone(), Some(test));
            r.test_sha256 = Some(sha);
            r.warnings
                .extend(crate::data::missing::Missing::report(p, dropped));
            return Ok(r);
        }
    };
    let spec = [NodeSpec {
        name: sp.target.clone(),
        kind: NodeKind::Discrete,
    }];
    // With `missing: Em`, rows missing the target are stratified by nothing: they train.
    let unlabelled: Vec<usize> = match table.column_index(&sp.target) {
        Some(c) if crate::session::em::is_em(s) => (0..table.rows())
            .filter(|&r| table.is_missing(r, c))
            .collect(),
        _ => Vec::new(),
    };
    if unlabelled.is_empty() {
        let target = prepare(table, &spec, s.seed)?;
        let split = stratified(&target.data, 0, size, s.seed)?;
        return Ok(rows(
            table.take_rows(&split.train),
            Some(table.take_rows(&split.test)),
        ));
    }
    let labelled: Vec<usize> = (0..table.rows())
        .filter(|r| unlabelled.binary_search(r).is_err())
        .collect();
    let target = prepare(&table.take_rows(&labelled), &spec, s.seed)?;
    let split = stratified(&target.data, 0, size, s.seed)?;
    let mut train: Vec<usize> = split.train.iter().map(|&i| labelled[i]).collect();
    train.extend(&unlabelled);
    let test: Vec<usize> = split.test.iter().map(|&i| labelled[i]).collect();
    let mut r = rows(table.take_rows(&train), Some(table.take_rows(&test)));
    r.warnings.push(format!(
        "{} rows miss the split target '{}': they train, and none is a test row",
        unlabelled.len(),
        sp.target
    ));
    Ok(r)
}

/// The ensemble spec of the session's learning settings over `data`'s nodes, for running
/// the plan elsewhere (shards): a session with `missing: Em` is refused, its runs need the
/// missing cells that shard files do not carry.
pub fn ensemble_spec(s: &Session, data: &Dataset) -> Result<EnsembleSpec> {
    if crate::session::em::is_em(s) {
        return Err(crate::data::missing::Missing::em_refused(
            "for a session's shards (a session with missing: Em computes on one machine)",
        ));
    }
    session_spec(s, data)
}

/// The ensemble spec of the session's learning settings over `data`'s nodes.
fn session_spec(s: &Session, data: &Dataset) -> Result<EnsembleSpec> {
    s.learning
        .as_ref()
        .ok_or_else(|| Error::no_data("the session has no learning settings"))?
        .spec(data, s.seed)
}

/// What the learning stage gives.
#[derive(Debug, Clone, PartialEq)]
pub struct Learned {
    /// The edge matrix of the finished runs.
    pub matrix: EdgeMatrix,
    /// Runs (planned, finished).
    pub runs: (usize, usize),
    /// Which runs finished, when not all did (a cancel, a partial merge).
    pub finished_runs: Option<FinishedRuns>,
}

/// The error of a complete-data stage called for a session with `missing: Em` (the TUI's
/// jobs call those; the `_with` stages take the missing cells).
fn refuse_em(s: &Session, stage: &str) -> Result<()> {
    if crate::session::em::is_em(s) {
        return Err(Error::bad_param(format!(
            "session '{}' has missing: Em: its {stage} runs EM, which the TUI does not run \
             yet; compute it with `bnlab replay SESSION --update`",
            s.name
        )));
    }
    Ok(())
}

/// Stage 2: the learning runs and the edge matrix. `only` restricts the runs to those a
/// cancelled job finished (see [`Results::finished_runs`]); `None` runs the whole plan.
/// Refused for a session with `missing: Em` ([`learn_stage_with`] takes its missing cells).
pub fn learn_stage(
    s: &Session,
    data: &Dataset,
    options: &RunOptions,
    events: Option<Sender<Event>>,
    cancel: Option<&AtomicBool>,
    only: Option<&FinishedRuns>,
) -> Result<Learned> {
    refuse_em(s, "learning")?;
    learn_stage_with(s, data, &[], options, events, cancel, only)
}

/// [`learn_stage`] with the training rows' missing flags (per node, which rows miss it, as
/// [`Preparation::missing`] holds them): with `missing: Em` every run is structural EM
/// ([`crate::session::em::learn`]).
pub fn learn_stage_with(
    s: &Session,
    data: &Dataset,
    missing: &[Vec<bool>],
    options: &RunOptions,
    events: Option<Sender<Event>>,
    cancel: Option<&AtomicBool>,
    only: Option<&FinishedRuns>,
) -> Result<Learned> {
    // With EM, a node EM cannot take (Gaussian) is refused first, by name.
    let inc = crate::session::em::is_em(s)
        .then(|| crate::session::em::incomplete(data, missing))
        .transpose()?;
    let spec = session_spec(s, data)?;
    let l = s
        .learning
        .as_ref()
        .ok_or_else(|| Error::no_data("the session has no learning settings"))?;
    let indices = match only {
        Some(f) => {
            f.check(spec.plan(data.names())?.runs.len())?;
            Some(f.indices())
        }
        None => None,
    };
    let r = if let Some(inc) = &inc {
        crate::session::em::learn(s, inc, &spec, options, indices.as_deref(), events, cancel)?
    } else {
        run_ensemble_only(data, &spec, options, indices.as_deref(), events, cancel)?
    };
    let matrix = r.matrix(data.names().to_vec(), l.weighting, l.counting)?;
    Ok(Learned {
        matrix,
        runs: (r.plan.runs.len(), r.finished()),
        finished_runs: FinishedRuns::of_outcomes(&r.outcomes),
    })
}

/// What the threshold stage gives.
#[derive(Debug, Clone, PartialEq)]
pub struct ThresholdOutcome {
    /// The threshold used.
    pub threshold: f64,
    /// The DAG over the data's nodes.
    pub dag: Dag,
    /// Skipped arcs (would close a cycle).
    pub skipped: Vec<(usize, usize)>,
    /// Score of the DAG on the training data.
    pub score: f64,
    /// SHD against the truth, when the session has one.
    pub shd: Option<usize>,
}

/// Reads the session's ground truth as a DAG over `names` (nodes of the truth absent from
/// the data are an error).
pub fn truth_dag(s: &Session, base: &Path, names: &[String]) -> Result<Option<Dag>> {
    let Some(t) = &s.truth else { return Ok(None) };
    let (tn, td) = read_structure(resolve(base, t))?;
    let d = td.remap(&tn, names, |(a, b), _| {
        Error::inconsistent(format!(
            "ground truth arc {} -> {} names a node the session does not have",
            tn[a], tn[b]
        ))
    })?;
    Ok(Some(d))
}

/// The threshold the session's edge settings give on `matrix`: the set value, or the
/// automatic (L1) one over the pair strengths of the session's presence rule.
pub fn threshold_value(s: &Session, matrix: &EdgeMatrix) -> f64 {
    s.edges.threshold.value(&matrix.share, s.edges.presence)
}

/// The settings of the threshold step over node indices: what a session's [`Edges`] give
/// (through [`threshold_stage`]) and what `bnlab ensemble` and `bnlab merge` give from
/// their options.
///
/// [`Edges`]: crate::session::model::Edges
#[derive(Debug, Clone, Copy)]
pub struct ThresholdSettings<'a> {
    /// The threshold: a value, or automatic.
    pub threshold: Threshold,
    /// What the threshold is compared with.
    pub presence: Presence,
    /// Arcs put in first, whatever their share.
    pub forced: &'a [(usize, usize)],
    /// Arcs never put in.
    pub forbidden: &'a [(usize, usize)],
}

/// A thresholded edge matrix, compared with the truth when there is one.
#[derive(Debug, Clone, PartialEq)]
pub struct ThresholdedMatrix {
    /// The threshold used (the automatic one computed).
    pub threshold: f64,
    /// The DAG and the arcs skipped because they would close a cycle.
    pub thresholded: Thresholded,
    /// The comparison with the truth, when one is given.
    pub truth: Option<Comparison>,
}

/// The threshold step, the one implementation that sessions, the TUI and the CLI share: the
/// threshold value ([`Threshold::value`]), the DAG ([`threshold_dag_with`]) and, with a
/// `truth` over the same `names`, the comparison with it ([`compare`]).
pub fn threshold_matrix(
    matrix: &EdgeMatrix,
    names: &[String],
    settings: &ThresholdSettings,
    truth: Option<&Dag>,
) -> Result<ThresholdedMatrix> {
    let t = settings.threshold.value(&matrix.share, settings.presence);
    let thresholded = threshold_dag_with(
        &matrix.share,
        t,
        settings.presence,
        settings.forced,
        settings.forbidden,
        names,
    )?;
    let truth = truth.map(|d| compare(&thresholded.dag, d)).transpose()?;
    Ok(ThresholdedMatrix {
        threshold: t,
        thresholded,
        truth,
    })
}

/// The session's edge settings (threshold, presence, forced and forbidden arcs by name)
/// applied to `matrix` over the nodes `names` ([`threshold_matrix`]): the one threshold step
/// of sessions, which [`threshold_stage`] and the TUI (before the data is prepared) share. A
/// forced or forbidden arc naming a node not in `names` is an [`Error::Unknown`], never
/// dropped.
pub fn session_threshold(
    s: &Session,
    names: &[String],
    matrix: &EdgeMatrix,
    truth: Option<&Dag>,
) -> Result<ThresholdedMatrix> {
    let forced = index_arcs(names, &s.edges.forced)?;
    let forbidden = index_arcs(names, &s.edges.forbidden)?;
    let settings = ThresholdSettings {
        threshold: s.edges.threshold,
        presence: s.edges.presence,
        forced: &forced,
        forbidden: &forbidden,
    };
    threshold_matrix(matrix, names, &settings, truth)
}

/// Stage 3: matrix → DAG with the expert's edits ([`session_threshold`]); its score and SHD.
/// Refused for a session with `missing: Em` ([`threshold_stage_with`]).
pub fn threshold_stage(
    s: &Session,
    data: &Dataset,
    matrix: &EdgeMatrix,
    truth: Option<&Dag>,
) -> Result<ThresholdOutcome> {
    refuse_em(s, "DAG score")?;
    threshold_stage_with(s, data, &[], matrix, truth)
}

/// [`threshold_stage`] with the training rows' missing flags: with `missing: Em` the score
/// is on the soft completion of EM's fit of the DAG ([`crate::session::em::dag_score`]).
pub fn threshold_stage_with(
    s: &Session,
    data: &Dataset,
    missing: &[Vec<bool>],
    matrix: &EdgeMatrix,
    truth: Option<&Dag>,
) -> Result<ThresholdOutcome> {
    let out = session_threshold(s, data.names(), matrix, truth)?;
    let score_kind = s
        .learning
        .as_ref()
        .map(|l| l.runs.score)
        .unwrap_or(crate::score::ScoreKind::Bic);
    let kind = score_kind.for_data(data)?;
    let score = if crate::session::em::is_em(s) {
        let inc = crate::session::em::incomplete(data, missing)?;
        let opts = crate::session::em::options(s)?;
        crate::session::em::dag_score(&inc, &out.thresholded.dag, kind, &opts)?
    } else {
        Scorer::new(data, kind).total(&out.thresholded.dag)
    };
    Ok(ThresholdOutcome {
        threshold: out.threshold,
        dag: out.thresholded.dag,
        skipped: out.thresholded.skipped,
        score,
        shd: out.truth.map(|c| c.shd),
    })
}

/// The fingerprint of a fitted network ([`StoredNetwork::fingerprint`]): SHA-256 (hex) of
/// what the fit depends on: the data file's hash, the missing-value rule, the node specs, the
/// seed, the split, the prior and the DAG's arcs (in any order). The session's training file may move:
/// its path is not part of it.
pub fn network_fingerprint(s: &Session, data_sha256: &str, dag: &[(String, String)]) -> String {
    let mut arcs = dag.to_vec();
    arcs.sort();
    let v = serde_json::json!({
        "data_sha256": data_sha256,
        "missing": serde_json::to_value(s.missing).ok(),
        "nodes": serde_json::to_value(&s.nodes).ok(),
        "seed": s.seed,
        "split": serde_json::to_value(&s.split).ok(),
        "prior": s.model.as_ref().and_then(|m| serde_json::to_value(m.prior).ok()),
        "dag": arcs,
    });
    // EM's options change the fitted CPTs; only sessions with `missing: Em` hash them, so
    // every other session's fingerprint is as before.
    let mut v = v;
    if crate::session::em::is_em(s) {
        v["em"] = serde_json::to_value(crate::session::em::settings(s)).unwrap_or_default();
    }
    let digest = Sha256::digest(v.to_string().as_bytes());
    digest.iter().map(|b| format!("{b:02x}")).collect()
}

/// Stage 4: fit the parameters of `dag` on the training data: CPTs, or a CLG network when
/// some node is Gaussian ([`FittedNet::fit`]). Refused for a session with `missing: Em`
/// ([`fit_stage_with`]).
pub fn fit_stage(s: &Session, data: &Dataset, dag: &Dag) -> Result<(FittedNet, ParameterSummary)> {
    refuse_em(s, "fit")?;
    fit_stage_with(s, data, &[], dag).map(|(f, p, _)| (f, p))
}

/// [`fit_stage`] with the training rows' missing flags: with `missing: Em` the CPTs are
/// EM's ([`crate::session::em::fit`]), with its trace.
pub fn fit_stage_with(
    s: &Session,
    data: &Dataset,
    missing: &[Vec<bool>],
    dag: &Dag,
) -> Result<(
    FittedNet,
    ParameterSummary,
    Option<crate::session::model::EmTrace>,
)> {
    let prior = session_prior(s);
    if crate::session::em::is_em(s) {
        let inc = crate::session::em::incomplete(data, missing)?;
        let opts = crate::session::em::options(s)?;
        let (f, p, t) = crate::session::em::fit(&inc, dag, prior, &opts)?;
        return Ok((f, p, Some(t)));
    }
    let fitted = FittedNet::fit(data, dag, prior)?;
    let summary = ParameterSummary {
        free_parameters: fitted.free_parameters(),
        unseen_configurations: fitted.unseen(),
        log_likelihood: fitted.log_likelihood(data)?,
    };
    Ok((fitted, summary, None))
}

/// The session's prior (BDeu(1) without a model).
fn session_prior(s: &Session) -> Prior {
    s.model
        .as_ref()
        .map(|m| m.prior)
        .unwrap_or(Prior::BDeu { ess: 1.0 })
}

/// The evaluation target: the model's, else the split's.
pub fn target(s: &Session) -> Option<String> {
    s.model
        .as_ref()
        .and_then(|m| m.target.clone())
        .or_else(|| s.split.as_ref().map(|x| x.target.clone()))
}

/// Stage 5: the confusion matrix of the target on the test rows.
pub fn evaluate_stage(s: &Session, fitted: &FittedNet, test: &Dataset) -> Result<ConfusionMatrix> {
    evaluate_stage_with(s, fitted, test, &[])
}

/// [`evaluate_stage`] with the test rows' missing flags (`missing: Em`): their missing
/// cells are missing evidence ([`crate::session::em::evaluate`]).
pub fn evaluate_stage_with(
    s: &Session,
    fitted: &FittedNet,
    test: &Dataset,
    test_missing: &[Vec<bool>],
) -> Result<ConfusionMatrix> {
    let target = target(s).ok_or_else(|| Error::no_data("no evaluation target"))?;
    let evidence: Option<Vec<String>> = s
        .model
        .as_ref()
        .filter(|m| !m.evidence.is_empty())
        .map(|m| m.evidence.clone());
    crate::session::em::evaluate(fitted, test, test_missing, &target, evidence.as_deref())
}

/// Node results of a preparation.
pub fn node_results(p: &Preparation) -> Vec<NodeResult> {
    p.reports
        .iter()
        .map(|r| NodeResult {
            name: r.name.clone(),
            dims: r.dims,
            states: r.states.clone(),
            counts: r.counts.clone(),
        })
        .collect()
}

/// Everything computed at once, with progress events from the learning stage.
#[derive(Debug, Clone)]
pub struct Computed {
    /// The results to store in the session.
    pub results: Results,
    /// The data hash.
    pub sha256: String,
    /// Whether the data hash differed from the session's.
    pub hash_changed: bool,
    /// Warnings from preparation.
    pub warnings: Vec<String>,
}

/// Computes the results of a session whose file is in `base`: the stages its stored results
/// hold, i.e. those before [`Results::stale`] (every stage when nothing is stored or nothing
/// is stale), so that replay and the stored results follow one rule for stale stages.
pub fn compute_all(
    s: &Session,
    base: &Path,
    options: &RunOptions,
    events: Option<Sender<Event>>,
    cancel: Option<&AtomicBool>,
) -> Result<Computed> {
    let stale = s.results.as_ref().and_then(|r| r.stale);
    compute_all_in(s, base, stale, options, cancel, |s, data, missing| {
        // A cancelled job's session recomputes exactly the runs that finished.
        let only = s.results.as_ref().and_then(|r| r.finished_runs.as_ref());
        learn_stage_with(s, data, missing, options, events, cancel, only)
    })
}

/// The stages before `stale` (every stage for `None`), with the learning stage given:
/// `learn` returns the edge matrix and the runs for the prepared data (a merge of shard
/// parts, for one). The results record `stale`. Learning needs learning settings, and the
/// fit a model: without them those stages (and the ones after) are not computed. A
/// cross-validation's folds learn with the default run options. A session with
/// `missing: Em` is refused (its runs need the missing cells, [`ensemble_spec`]).
pub fn compute_all_with(
    s: &Session,
    base: &Path,
    stale: Option<Stage>,
    learn: impl FnOnce(&Session, &Dataset) -> Result<Learned>,
) -> Result<Computed> {
    if crate::session::em::is_em(s) {
        return Err(crate::data::missing::Missing::em_refused(
            "for a session's shards (a session with missing: Em computes on one machine)",
        ));
    }
    compute_all_in(s, base, stale, &RunOptions::default(), None, |s, d, _| {
        learn(s, d)
    })
}

fn compute_all_in(
    s: &Session,
    base: &Path,
    stale: Option<Stage>,
    options: &RunOptions,
    cancel: Option<&AtomicBool>,
    learn: impl FnOnce(&Session, &Dataset, &[Vec<bool>]) -> Result<Learned>,
) -> Result<Computed> {
    let wanted = |stage: Stage| stale.is_none_or(|x| stage < x);
    if !wanted(Stage::Prepare) {
        // Nothing is stored: only the data's hash is recorded.
        let path = resolve(base, &s.data.path);
        let sha256 = file_sha256(&path)?;
        return Ok(Computed {
            results: Results::stale_from(Stage::Prepare),
            hash_changed: s.data.sha256.as_ref().is_some_and(|h| *h != sha256),
            sha256,
            warnings: Vec::new(),
        });
    }
    let loaded = load_data(s, base)?;
    let prepared = prepare_stage(s, base, &loaded.table)?;
    let data = &prepared.prep.data;
    let mut results = Results {
        stale,
        nodes: node_results(&prepared.prep),
        rows: (data.rows(), prepared.test.as_ref().map_or(0, Dataset::rows)),
        prep: Some(prepared.prep.prepared.clone()),
        test_sha256: prepared.test_sha256.clone(),
        ..Results::default()
    };
    if s.learning.is_some() && wanted(Stage::Learn) {
        let Learned {
            matrix,
            runs,
            finished_runs,
        } = learn(s, data, &prepared.prep.missing)?;
        results.runs = runs;
        results.finished_runs = finished_runs;
        if wanted(Stage::Threshold) {
            let truth = truth_dag(s, base, data.names())?;
            let missing = &prepared.prep.missing;
            let th = threshold_stage_with(s, data, missing, &matrix, truth.as_ref())?;
            let names = data.names();
            let arcs = |v: &[(usize, usize)]| -> Vec<(String, String)> {
                v.iter()
                    .map(|&(a, b)| (names[a].clone(), names[b].clone()))
                    .collect()
            };
            results.threshold = Some(th.threshold);
            results.dag = arcs(&th.dag.edges());
            results.skipped = arcs(&th.skipped);
            results.score = Some(th.score);
            results.shd = th.shd;
            if s.model.is_some() && wanted(Stage::Fit) {
                let (fitted, summary, em) = fit_stage_with(s, data, missing, &th.dag)?;
                results.parameters = Some(summary);
                results.em = em;
                results.network = Some(StoredNetwork::new(
                    &fitted,
                    network_fingerprint(s, &loaded.sha256, &results.dag),
                ));
                let folds = s.split.as_ref().and_then(|sp| sp.folds());
                if !wanted(Stage::Evaluate) {
                    // The evaluation is stale: not stored, not computed.
                } else if folds.is_some() && target(s).is_some() {
                    let cv = cv_stage(s, &loaded.table, &th.dag, options, cancel)?;
                    results.confusion = Some((&cv.confusion).into());
                    results.baselines = cv.baselines;
                    results.cv = Some(cv.scores);
                } else if let (Some(test), Some(t)) = (&prepared.test, target(s)) {
                    let tm = &prepared.test_missing;
                    results.confusion = Some((&evaluate_stage_with(s, &fitted, test, tm)?).into());
                    results.baselines = baselines_stage_with(s, &prepared, test, &t)?;
                }
            }
        }
        results.edge_matrix = Some(matrix);
    }
    let mut warnings: Vec<String> =
        crate::data::missing::Missing::report(&s.data.path, loaded.dropped)
            .into_iter()
            .collect();
    warnings.extend(prepared.prep.warnings.iter().cloned());
    Ok(Computed {
        results,
        sha256: loaded.sha256,
        hash_changed: loaded.hash_changed,
        warnings,
    })
}

/// The classifier baselines (naive Bayes and TAN for `target`, learned on the training
/// rows with the session's score, fitted with its prior) evaluated on the test rows.
pub fn baselines_stage(
    s: &Session,
    data: &Dataset,
    test: &Dataset,
    target: &str,
) -> Result<Vec<Baseline>> {
    refuse_em(s, "baselines")?;
    cv::baselines(&EvalConfig::of_session(s, target), data, test)
}

/// [`baselines_stage`] with the missing flags of the training and test rows: with
/// `missing: Em` see [`crate::session::em::baselines`].
pub fn baselines_stage_with(
    s: &Session,
    prepared: &Prepared,
    test: &Dataset,
    target: &str,
) -> Result<Vec<Baseline>> {
    let cfg = EvalConfig::of_session(s, target);
    let data = &prepared.prep.data;
    if !crate::session::em::is_em(s) {
        return cv::baselines(&cfg, data, test);
    }
    let inc = crate::session::em::incomplete(data, &prepared.prep.missing)?;
    let opts = crate::session::em::options(s)?;
    crate::session::em::baselines(&cfg, &inc, test, &prepared.test_missing, &opts)
}

/// The session's cross-validation (a `KFold` split, [`crate::session::cv`]): the folds of
/// `table` stratified by the split's target; per fold the node specs fitted on the training
/// rows, the structure learned there with the session's learning and edge settings (the
/// ensemble with `options`, then the threshold with the forced and forbidden arcs) or, with
/// `structure: Fixed`, the session's `dag` (over the prepared nodes), the parameters and
/// the baselines; the target evaluated on the test rows. `cancel` stops it between stages.
/// With `missing: Em` the folds keep their empty cells ([`crate::session::em::cross_validate_em`]): the
/// rows missing the target train in every fold, each fold learns by structural EM and fits
/// by EM, and a test row's empty cells are missing evidence.
pub fn cv_stage(
    s: &Session,
    table: &MixedTable,
    dag: &Dag,
    options: &RunOptions,
    cancel: Option<&AtomicBool>,
) -> Result<CvOutcome> {
    let sp = s
        .split
        .as_ref()
        .ok_or_else(|| Error::no_data("cross-validation needs a KFold split"))?;
    let k = sp
        .folds()
        .ok_or_else(|| Error::no_data("cross-validation needs a KFold split"))?;
    let t = target(s).ok_or_else(|| Error::no_data("no evaluation target"))?;
    let em = crate::session::em::is_em(s);
    let cfg = EvalConfig::of_session(s, &t);
    let names: Vec<String> = s.nodes.iter().map(|n| n.name.clone()).collect();
    let learn = |data: &Dataset, missing: &[Vec<bool>]| -> Result<Dag> {
        let learned = learn_stage_with(s, data, missing, options, None, cancel, None)?;
        let names = data.names();
        let forced = index_arcs(names, &s.edges.forced)?;
        let forbidden = index_arcs(names, &s.edges.forbidden)?;
        let settings = ThresholdSettings {
            threshold: s.edges.threshold,
            presence: s.edges.presence,
            forced: &forced,
            forbidden: &forbidden,
        };
        Ok(threshold_matrix(&learned.matrix, names, &settings, None)?
            .thresholded
            .dag)
    };
    let structure = match sp.structure {
        FoldStructure::Fixed => Structure::Fixed { dag, names: &names },
        FoldStructure::Relearn => Structure::Learn(&learn),
    };
    if em {
        let folds = crate::session::em::em_table_folds(table, &sp.target, k, s.seed)?;
        let em_options = crate::session::em::options(s)?;
        let data = crate::session::em::EmFoldData {
            table,
            specs: &s.nodes,
            seed: s.seed,
            options: &em_options,
        };
        return crate::session::em::cross_validate_em(
            data,
            &folds,
            structure,
            &cfg,
            options.threads,
            cancel,
        );
    }
    let folds = cv::table_folds(table, &sp.target, k, s.seed)?;
    let data = FoldData::Table {
        table,
        specs: &s.nodes,
        seed: s.seed,
    };
    cv::cross_validate(data, &folds, structure, &cfg, options.threads, cancel)
}

/// A session's model, ready for new rows: the fitted preparation, the fitted network, the
/// default target and the evidence nodes.
#[derive(Debug, Clone)]
pub struct SessionModel {
    /// The fitted preparation (the stored one when the session has it, else refitted on the
    /// training rows).
    pub prepared: crate::prep::pipeline::Prepared,
    /// The network: the session's DAG with its parameters fitted on the training rows
    /// (CPTs, or a CLG network when some node is Gaussian).
    pub net: FittedNet,
    /// The evaluation target, if the session has one.
    pub target: Option<String>,
    /// The session's evidence nodes (empty: every node but the target).
    pub evidence: Vec<String>,
    /// Warnings (changed data, dropped rows, a refit and why).
    pub warnings: Vec<String>,
    /// Where the network comes from.
    pub source: ModelSource,
}

/// Where a [`SessionModel`]'s network comes from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ModelSource {
    /// The network stored in the session's results (its fingerprint matched): the training
    /// file was not read.
    Stored,
    /// Refitted on the training rows, for the reason given (no network stored, or its
    /// fingerprint does not match the session).
    Refitted(String),
    /// An export bundle's network and preparation (`bnlab predict --bundle`).
    Bundle,
}

/// Builds the model of a computed session whose file is in `base`: the network its results
/// store ([`Results::network`]) when its fingerprint matches the session as it is, with the
/// stored preparation, so that the training file is not read; otherwise its stored DAG with
/// CPTs fitted on the training rows with the session's prior, and the fitted preparation
/// ([`ModelSource::Refitted`] says why, and a warning too).
pub fn session_model(s: &Session, base: &Path) -> Result<SessionModel> {
    let results = s
        .results
        .as_ref()
        .filter(|_| s.learning.is_some())
        .filter(|r| r.edge_matrix.is_some())
        .ok_or_else(|| {
            Error::no_data(format!(
                "session '{}' has no computed network: compute it in the TUI or with \
                 `bnlab replay SESSION --update`",
                s.name
            ))
        })?;
    let why = match (&results.network, &results.prep, &s.data.sha256) {
        (Some(stored), Some(prep), Some(sha)) => {
            if stored.fingerprint == network_fingerprint(s, sha, &results.dag) {
                return Ok(SessionModel {
                    prepared: prep.clone(),
                    net: stored.fitted()?,
                    target: target(s),
                    evidence: session_evidence(s),
                    warnings: Vec::new(),
                    source: ModelSource::Stored,
                });
            }
            "its stored network was fitted from other data, settings or DAG (fingerprint differs)"
        }
        (Some(_), _, _) => "its stored network has no stored preparation or data hash beside it",
        (None, _, _) => "it stores no fitted network (computed before bnlab stored one)",
    };
    let mut model = refitted_model(s, base, results)?;
    model.warnings.insert(
        0,
        format!(
            "session '{}': {why}: the network was refitted on the training rows; \
             `bnlab replay SESSION --update` stores it",
            s.name
        ),
    );
    model.source = ModelSource::Refitted(why.to_string());
    Ok(model)
}

fn session_evidence(s: &Session) -> Vec<String> {
    s.model
        .as_ref()
        .map(|m| m.evidence.clone())
        .unwrap_or_default()
}

/// The session's model refitted on its training rows (see [`session_model`]).
fn refitted_model(s: &Session, base: &Path, results: &Results) -> Result<SessionModel> {
    let loaded = load_data(s, base)?;
    let mut warnings = Vec::new();
    if loaded.hash_changed {
        warnings.push(format!(
            "the data file {} changed since the session was computed",
            s.data.path
        ));
    }
    warnings.extend(crate::data::missing::Missing::report(
        &s.data.path,
        loaded.dropped,
    ));
    let (train, _) = split_tables(s, base, &loaded.table)?;
    let (prepared, data, missing) = match &results.prep {
        Some(p) if crate::session::em::is_em(s) => {
            let (d, m) = p.apply_with_missing(&train)?;
            (p.clone(), d, m)
        }
        Some(p) => (p.clone(), p.apply(&train)?, Vec::new()),
        None => {
            let opts = PrepOptions {
                missing_cells: crate::session::em::is_em(s),
            };
            let p = prepare_with(&train, &s.nodes, s.seed, opts)?;
            (p.prepared, p.data, p.missing)
        }
    };
    let names = data.names().to_vec();
    let idx = |n: &String| {
        names
            .iter()
            .position(|x| x == n)
            .ok_or_else(|| Error::Unknown {
                kind: "node",
                name: n.clone(),
                hint: Some("the session's DAG names a node its data do not have".into()),
            })
    };
    let arcs: Vec<(usize, usize)> = results
        .dag
        .iter()
        .map(|(a, b)| Ok((idx(a)?, idx(b)?)))
        .collect::<Result<_>>()?;
    let dag = Dag::from_edges(names.len(), &arcs).map_err(|e| e.named(&names))?;
    let (fitted, _, _) = fit_stage_with(s, &data, &missing, &dag)?;
    Ok(SessionModel {
        prepared,
        net: fitted,
        target: target(s),
        evidence: session_evidence(s),
        warnings,
        source: ModelSource::Refitted(String::new()),
    })
}

impl SessionModel {
    /// Predicts `target` (default: the session's target) for the new raw rows in `data`:
    /// the fitted preparation turns them into (possibly missing, possibly soft) evidence on
    /// the evidence nodes ([`crate::prep::observe`]), and exact inference gives the
    /// posteriors ([`crate::infer::predict`]).
    ///
    /// The evidence nodes are `evidence` when given (`--evidence`: only their columns are
    /// read; an unknown name is an error naming it, and so is a listed node whose columns
    /// the file lacks), else the session's. Without `evidence`, a node whose columns the
    /// file lacks is left out with a warning when it cannot affect the target's posterior in
    /// any row (it is barren or d-separated from the target given the evidence each row
    /// has, [`crate::infer::relevance`]), and is an error otherwise.
    pub fn predict(
        &self,
        data: &Path,
        target: Option<&str>,
        evidence: Option<&[String]>,
        unknown: crate::prep::observe::UnknownLabel,
    ) -> Result<crate::infer::predict::Prediction> {
        let target = target
            .map(str::to_string)
            .or_else(|| self.target.clone())
            .ok_or_else(|| {
                Error::no_data("the session has no evaluation target: give a target node")
            })?;
        let names = self.prepared.names();
        if !names.contains(&target) {
            return Err(Error::Unknown {
                kind: "target node",
                name: target,
                hint: Some(format!("nodes: {}", names.join(", "))),
            });
        }
        let listed = evidence.is_some();
        let mut evidence: Vec<String> = match evidence {
            Some(given) => {
                let mut out: Vec<String> = Vec::with_capacity(given.len());
                for n in given {
                    if !names.contains(n) {
                        return Err(Error::Unknown {
                            kind: "evidence node",
                            name: n.clone(),
                            hint: Some(format!("nodes: {}", names.join(", "))),
                        });
                    }
                    if *n == target {
                        return Err(Error::bad_param(format!(
                            "--evidence: '{n}' is the target; it cannot be evidence too"
                        )));
                    }
                    if !out.contains(n) {
                        out.push(n.clone());
                    }
                }
                out
            }
            None if self.evidence.is_empty() => {
                names.iter().filter(|n| **n != target).cloned().collect()
            }
            None => self
                .evidence
                .iter()
                .filter(|n| **n != target)
                .cloned()
                .collect(),
        };
        let wanted: Vec<bool> = names
            .iter()
            .map(|n| *n == target || evidence.contains(n))
            .collect();
        let obs = crate::prep::observe::observe(&self.prepared, data, &wanted, unknown)?;
        let mut notes = Vec::new();
        if !listed {
            let absent: Vec<String> = evidence
                .iter()
                .filter(|n| !obs.nodes.iter().flatten().any(|o| o.name == **n))
                .cloned()
                .collect();
            if !absent.is_empty() {
                let (relevant, line) = self.affecting(&obs, &target, &evidence, &absent)?;
                if let Some(n) = relevant.first() {
                    return Err(Error::inconsistent(format!(
                        "{}: evidence node '{n}' has none of its columns in the file, and it \
                         can change the posterior of '{target}' (e.g. on line {line}); give \
                         --evidence with the nodes to use",
                        obs.file
                    )));
                }
                notes.push(format!(
                    "{}: no columns for {} ({}); {} cannot affect the posterior of '{target}' \
                     given the evidence of any row, so {} left out",
                    obs.file,
                    if absent.len() == 1 { "node" } else { "nodes" },
                    absent.join(", "),
                    if absent.len() == 1 { "it" } else { "they" },
                    if absent.len() == 1 {
                        "it is"
                    } else {
                        "they are"
                    },
                ));
                evidence.retain(|n| !absent.contains(n));
            }
        }
        let mut p = self.net.predict(&obs, &target, &evidence)?;
        let mut w = self.warnings.clone();
        w.append(&mut notes);
        w.append(&mut p.warnings);
        p.warnings = w;
        Ok(p)
    }

    /// The nodes of `absent` that would be requisite for `target`'s posterior in some row
    /// if the file had their columns, given the evidence present in that row; with the line
    /// of the first such row (0 when none).
    fn affecting(
        &self,
        obs: &crate::prep::observe::Observations,
        target: &str,
        evidence: &[String],
        absent: &[String],
    ) -> Result<(Vec<String>, usize)> {
        let dag = match &self.net {
            FittedNet::Discrete(f) => &f.net.dag,
            FittedNet::Mixed(f) => f.net.dag(),
        };
        let index = |n: &str| match &self.net {
            FittedNet::Discrete(f) => f.net.require(n),
            FittedNet::Mixed(f) => f.net.require(n),
        };
        let t = index(target)?;
        // (network index, observations, soft) of the evidence nodes the file has.
        let mut present = Vec::new();
        for n in evidence {
            if let Some(o) = obs.nodes.iter().flatten().find(|o| o.name == *n) {
                present.push((index(n)?, o, o.soft.is_some()));
            }
        }
        let absent_idx: Vec<usize> = absent.iter().map(|n| index(n)).collect::<Result<_>>()?;
        let mut seen: HashSet<Vec<bool>> = HashSet::new();
        let mut relevant = vec![false; absent.len()];
        let mut first_line = 0;
        for r in 0..obs.rows() {
            let pattern: Vec<bool> = present.iter().map(|(_, o, _)| !o.missing[r]).collect();
            if !seen.insert(pattern.clone()) {
                continue;
            }
            let on = || {
                present
                    .iter()
                    .zip(&pattern)
                    .filter(|(_, &p)| p)
                    .map(|(x, _)| x)
            };
            let hard: Vec<usize> = on().filter(|x| !x.2).map(|x| x.0).collect();
            let soft: Vec<usize> = on().filter(|x| x.2).map(|x| x.0).collect();
            for (k, &x) in absent_idx.iter().enumerate() {
                let mut h = hard.clone();
                h.push(x);
                let as_hard = crate::infer::relevance::relevant_in(dag, t, &h, &soft);
                let mut s = soft.clone();
                s.push(x);
                let as_soft = crate::infer::relevance::relevant_in(dag, t, &hard, &s);
                if as_hard.hard.contains(&x) || as_soft.soft.contains(&x) {
                    if !relevant[k] && first_line == 0 {
                        first_line = obs.lines.get(r).copied().unwrap_or(0);
                    }
                    relevant[k] = true;
                }
            }
        }
        let names = absent
            .iter()
            .zip(&relevant)
            .filter(|(_, &r)| r)
            .map(|(n, _)| n.clone())
            .collect();
        Ok((names, first_line))
    }
}
