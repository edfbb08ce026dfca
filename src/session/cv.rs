//! Cross-validation: `k` stratified folds, every stage refitted on each fold's training
//! rows, as bnlearn's `bn.cv` does; a session's `KFold` split and `bnlab evaluate --cv`.
//!
//! The folds are [`stratified_folds`] of the split's target (seeded, so the same seed gives
//! the same folds on any machine, thread count or column order). For fold `i`, the other
//! folds are the training rows:
//!
//! 1. **preparation**: with raw data ([`FoldData::Table`]) the node specs are fitted on the
//!    training rows only (bins, mixtures, PCA; discrete nodes keep every label of the whole
//!    column, so a label missing from the training folds is a state with no training rows,
//!    not an error) and applied to the test rows; ready data ([`FoldData::Dataset`]) is
//!    only cut;
//! 2. **structure**: learned on the training rows ([`Structure::Learn`], the session's
//!    learning and edge settings: bnlearn's `bn.cv` with a learning algorithm) or kept
//!    ([`Structure::Fixed`], `bn.cv` with a fixed network);
//! 3. **parameters** fitted on the training rows with the prior, and the target evaluated on
//!    the test rows;
//! 4. the **baselines** (naive Bayes and TAN for the target, [`baselines`]) learned, fitted
//!    and evaluated on the same rows.
//!
//! The folds' confusion matrices are pooled ([`ConfusionMatrix::pooled`], in fold order);
//! each fold's rows, correct rows and arcs are kept ([`CrossValidation`]) for the per-fold
//! accuracy and its mean and deviation. Folds with a fixed structure are cheap and run in
//! parallel (a rayon pool of the requested threads, results collected in fold order);
//! folds that learn run one after another, each learning on the ensemble's own pool, so at
//! most one fold's data is in memory. Results do not depend on the thread count.

use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;

use crate::data::dataset::Dataset;
use crate::data::mixed::MixedTable;
use crate::data::split::{stratified_folds, Folds};
use crate::infer::confusion::ConfusionMatrix;
use crate::infer::fit::Prior;
use crate::infer::model::FittedNet;
use crate::network::dag::Dag;
use crate::prep::pipeline::{prepare, NodeTransform, Prepared};
use crate::prep::spec::{NodeKind, NodeSpec};
use crate::score::{ScoreKind, Scorer};
use crate::session::model::{
    Baseline, BaselineFolds, CrossValidation, FoldScore, Results, Session,
};
use crate::{Error, Result};

/// What fitting and evaluating a fold takes: the target and evidence, the prior, and the
/// score and Gaussian rule the baselines are learned with.
#[derive(Debug, Clone, PartialEq)]
pub struct EvalConfig {
    /// The node evaluated.
    pub target: String,
    /// Evidence nodes (`None`: every other node).
    pub evidence: Option<Vec<String>>,
    /// Prior of the parameters.
    pub prior: Prior,
    /// Score of the baselines' structure learning.
    pub score: ScoreKind,
    /// Allow Gaussian parents of discrete nodes in the baselines.
    pub gaussian_into_discrete: bool,
}

impl EvalConfig {
    /// A session's settings for `target`: its model's prior and evidence (BDeu(1) and every
    /// other node without a model), its learning score (BIC without learning settings).
    pub fn of_session(s: &Session, target: &str) -> EvalConfig {
        EvalConfig {
            target: target.to_string(),
            evidence: s
                .model
                .as_ref()
                .filter(|m| !m.evidence.is_empty())
                .map(|m| m.evidence.clone()),
            prior: s
                .model
                .as_ref()
                .map_or(Prior::BDeu { ess: 1.0 }, |m| m.prior),
            score: s.learning.as_ref().map_or(ScoreKind::Bic, |l| l.runs.score),
            gaussian_into_discrete: s
                .learning
                .as_ref()
                .is_some_and(|l| l.gaussian_into_discrete),
        }
    }
}

/// Fits `dag` on `train` with the prior and evaluates the target on `test`.
pub fn fit_and_evaluate(
    cfg: &EvalConfig,
    train: &Dataset,
    test: &Dataset,
    dag: &Dag,
) -> Result<ConfusionMatrix> {
    let fitted = FittedNet::fit(train, dag, cfg.prior)?;
    fitted.evaluate(test, &cfg.target, cfg.evidence.as_deref())
}

/// The classifier baselines: naive Bayes and TAN for the target, learned on `train` with the
/// score (Gaussian parents of discrete nodes forbidden unless allowed), fitted with the
/// prior and evaluated on `test`. Empty when `train` has no node of the target's name.
pub fn baselines(cfg: &EvalConfig, train: &Dataset, test: &Dataset) -> Result<Vec<Baseline>> {
    let mut out = Vec::new();
    for (name, dag) in baseline_dags(cfg, train)? {
        out.push(Baseline {
            algo: name.to_string(),
            arcs: dag.edge_count(),
            confusion: (&fit_and_evaluate(cfg, train, test, &dag)?).into(),
        });
    }
    Ok(out)
}

/// The structures of the classifier baselines of [`baselines`] (`nb`, then `tan`), learned
/// on `train`; empty when `train` has no node of the target's name.
pub fn baseline_dags(cfg: &EvalConfig, train: &Dataset) -> Result<Vec<(&'static str, Dag)>> {
    if train.index_of(&cfg.target).is_none() {
        return Ok(Vec::new());
    }
    let scorer = Scorer::new(train, cfg.score.for_data(train)?);
    let mut cons = crate::learn::Constraints::default();
    if !cfg.gaussian_into_discrete {
        cons.forbid_gaussian_into_discrete(train);
    }
    let ctx = crate::learn::LearnContext::new(&scorer, &cons)?;
    let mut out = Vec::new();
    for name in ["nb", "tan"] {
        let mut algo = crate::learn::Algo::from_name(name)?;
        algo.set_class_target(&cfg.target);
        out.push((name, algo.learn(&ctx)?.dag));
    }
    Ok(out)
}

/// The rows cross-validation cuts.
#[derive(Debug, Clone, Copy)]
pub enum FoldData<'a> {
    /// Raw rows: each fold fits the node specs on its training rows (seeded by `seed`).
    Table {
        /// The rows.
        table: &'a MixedTable,
        /// The node specs.
        specs: &'a [NodeSpec],
        /// The preparation's seed (mixtures).
        seed: u64,
    },
    /// Prepared rows (a discrete CSV, or rows a fixed preparation transformed): only cut.
    Dataset(&'a Dataset),
}

/// A fold's structure learner: the fold's prepared training rows and which of them miss
/// each node (per node, empty when none does; empty for complete data) to a DAG.
pub type FoldLearner<'a> = dyn Fn(&Dataset, &[Vec<bool>]) -> Result<Dag> + Sync + 'a;

/// Where each fold's DAG comes from.
#[derive(Clone, Copy)]
pub enum Structure<'a> {
    /// The same DAG in every fold, its nodes named by `names` (the fold's data must hold
    /// them).
    Fixed {
        /// The DAG.
        dag: &'a Dag,
        /// Its nodes' names.
        names: &'a [String],
    },
    /// Learned per fold from the fold's prepared training rows and, with missing cells
    /// (`session::em::cross_validate_em`), which of them miss each node (per node, empty when no row
    /// does; empty for complete data).
    Learn(&'a FoldLearner<'a>),
}

impl std::fmt::Debug for Structure<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Structure::Fixed { dag, .. } => write!(f, "Fixed({} arcs)", dag.edge_count()),
            Structure::Learn(_) => write!(f, "Learn"),
        }
    }
}

/// A cross-validation's results: the pooled matrices and the per-fold scores.
#[derive(Debug, Clone, PartialEq)]
pub struct CvOutcome {
    /// The network's confusion matrix pooled over the folds.
    pub confusion: ConfusionMatrix,
    /// The baselines' matrices pooled over the same folds (`arcs`: the most of any fold).
    pub baselines: Vec<Baseline>,
    /// Each fold's rows, correct rows and arcs, for the network and the baselines.
    pub scores: CrossValidation,
}

/// The folds of the rows of `table`, stratified by its discrete column `target` (as the
/// session's split reads it).
pub fn table_folds(table: &MixedTable, target: &str, k: usize, seed: u64) -> Result<Folds> {
    let spec = [NodeSpec {
        name: target.to_string(),
        kind: NodeKind::Discrete,
    }];
    let t = prepare(table, &spec, seed)?;
    stratified_folds(&t.data, 0, k, seed)
}

/// One fold's results.
pub(crate) struct FoldOutcome {
    pub(crate) confusion: ConfusionMatrix,
    pub(crate) arcs: usize,
    pub(crate) baselines: Vec<Baseline>,
}

/// Gives the discrete nodes of `prepared` every label of their column in `table` (the set
/// of labels is not learned from a fold's rows; an empty cell is missing, not a label): a
/// label only in the test fold is then a state without training rows, not an error.
/// Whether some node's states changed.
pub(crate) fn restate_discrete(prepared: &mut Prepared, table: &MixedTable) -> Result<bool> {
    let mut restated = false;
    for node in &mut prepared.nodes {
        if let NodeTransform::Discrete { column, states } = &mut node.transform {
            if let Some(c) = table.column_index(column) {
                let all: Vec<String> = table
                    .labels(c)?
                    .iter()
                    .filter(|l| !l.is_empty())
                    .cloned()
                    .collect();
                if *states != all {
                    *states = all;
                    restated = true;
                }
            }
        }
    }
    Ok(restated)
}

/// Fold `f`'s prepared training and test rows.
fn fold_rows(data: FoldData, folds: &Folds, f: usize) -> Result<(Dataset, Dataset)> {
    let split = folds.split(f);
    match data {
        FoldData::Dataset(d) => Ok((d.take_rows(&split.train), d.take_rows(&split.test))),
        FoldData::Table { table, specs, seed } => {
            let train = table.take_rows(&split.train);
            let test = table.take_rows(&split.test);
            let mut prep = prepare(&train, specs, seed)?;
            let restated = restate_discrete(&mut prep.prepared, table)?;
            let train_data = if restated {
                prep.prepared.apply(&train)?
            } else {
                prep.data
            };
            let test_data = prep.prepared.apply(&test)?;
            Ok((train_data, test_data))
        }
    }
}

/// A fold's DAG: `structure`'s fixed DAG remapped to the nodes of the fold's training rows
/// `train`, or the one learned on them (`missing`: which rows miss each node, or empty).
pub(crate) fn fold_dag(
    structure: Structure,
    train: &Dataset,
    missing: &[Vec<bool>],
) -> Result<Dag> {
    match structure {
        Structure::Fixed { dag, names } => dag.remap(names, train.names(), |(a, b), _| {
            Error::inconsistent(format!(
                "the arc {} -> {} names a node the fold's data do not have",
                names[a], names[b]
            ))
        }),
        Structure::Learn(learn) => learn(train, missing),
    }
}

/// Runs fold `f`.
fn run_fold(
    data: FoldData,
    folds: &Folds,
    f: usize,
    structure: Structure,
    cfg: &EvalConfig,
    cancel: Option<&AtomicBool>,
) -> Result<FoldOutcome> {
    let cancelled = || cancel.is_some_and(|c| c.load(Ordering::Relaxed));
    let in_fold = |e: Error| e.map_message(|m| format!("fold {} of {}: {m}", f + 1, folds.k()));
    if cancelled() {
        return Err(Error::cancelled("cross-validation cancelled"));
    }
    let (train, test) = fold_rows(data, folds, f).map_err(in_fold)?;
    let dag = fold_dag(structure, &train, &[]).map_err(in_fold)?;
    if cancelled() {
        return Err(Error::cancelled("cross-validation cancelled"));
    }
    let confusion = fit_and_evaluate(cfg, &train, &test, &dag).map_err(in_fold)?;
    let baselines = baselines(cfg, &train, &test).map_err(in_fold)?;
    Ok(FoldOutcome {
        confusion,
        arcs: dag.edge_count(),
        baselines,
    })
}

fn score(m: &ConfusionMatrix, arcs: usize) -> FoldScore {
    FoldScore {
        rows: m.rows(),
        correct: m.correct(),
        arcs,
    }
}

/// Cross-validates over `folds` of `data` (see the module docs). `threads` sizes the pool of
/// parallel folds (fixed structure; 0: one per core); `cancel` stops between stages with
/// [`Error::Cancelled`].
pub fn cross_validate(
    data: FoldData,
    folds: &Folds,
    structure: Structure,
    cfg: &EvalConfig,
    threads: usize,
    cancel: Option<&AtomicBool>,
) -> Result<CvOutcome> {
    let rows = match data {
        FoldData::Dataset(d) => d.rows(),
        FoldData::Table { table, .. } => table.rows(),
    };
    if folds.rows() != rows {
        return Err(Error::inconsistent(format!(
            "{} rows but folds of {} rows",
            rows,
            folds.rows()
        )));
    }
    let k = folds.k();
    let outcomes = run_folds(k, structure, threads, |f| {
        run_fold(data, folds, f, structure, cfg, cancel)
    })?;
    pool_outcomes(&outcomes, k)
}

/// Runs `run` for folds `0..k`: in parallel on a pool of `threads` with a fixed structure,
/// one after another when the folds learn; the outcomes in fold order.
pub(crate) fn run_folds(
    k: usize,
    structure: Structure,
    threads: usize,
    run: impl Fn(usize) -> Result<FoldOutcome> + Sync,
) -> Result<Vec<FoldOutcome>> {
    match structure {
        Structure::Fixed { .. } => {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads.min(k))
                .build()
                .map_err(|e| Error::internal(format!("thread pool: {e}")))?;
            pool.install(|| (0..k).into_par_iter().map(&run).collect())
        }
        Structure::Learn(_) => (0..k).map(run).collect(),
    }
}

/// The folds' outcomes pooled: the confusion matrices and the per-fold scores.
pub(crate) fn pool_outcomes(outcomes: &[FoldOutcome], k: usize) -> Result<CvOutcome> {
    let matrices: Vec<ConfusionMatrix> = outcomes.iter().map(|o| o.confusion.clone()).collect();
    let confusion = ConfusionMatrix::pooled(&matrices)?;
    let mut pooled_baselines = Vec::new();
    let mut baseline_folds = Vec::new();
    let algos: Vec<String> = outcomes[0]
        .baselines
        .iter()
        .map(|b| b.algo.clone())
        .collect();
    for (i, algo) in algos.iter().enumerate() {
        let parts: Vec<&Baseline> = outcomes.iter().filter_map(|o| o.baselines.get(i)).collect();
        if parts.len() != k || parts.iter().any(|b| b.algo != *algo) {
            return Err(Error::internal("the folds' baselines differ"));
        }
        let matrices: Vec<ConfusionMatrix> =
            parts.iter().map(|b| b.confusion.to_matrix()).collect();
        pooled_baselines.push(Baseline {
            algo: algo.clone(),
            arcs: parts.iter().map(|b| b.arcs).max().unwrap_or(0),
            confusion: (&ConfusionMatrix::pooled(&matrices)?).into(),
        });
        baseline_folds.push(BaselineFolds {
            algo: algo.clone(),
            folds: parts
                .iter()
                .zip(&matrices)
                .map(|(b, m)| score(m, b.arcs))
                .collect(),
        });
    }
    Ok(CvOutcome {
        scores: CrossValidation {
            folds: outcomes
                .iter()
                .map(|o| score(&o.confusion, o.arcs))
                .collect(),
            baselines: baseline_folds,
        },
        confusion,
        baselines: pooled_baselines,
    })
}

/// The differences between the stored (`a`) and recomputed (`b`) cross-validation scores,
/// in words; every count compared exactly.
pub fn differences(a: &Results, b: &Results) -> Vec<String> {
    let mut out = Vec::new();
    match (&a.cv, &b.cv) {
        (None, None) => {}
        (Some(_), None) => out.push("cross-validation: stored but not recomputed".into()),
        (None, Some(_)) => out.push("cross-validation: recomputed but not stored".into()),
        (Some(x), Some(y)) => {
            let mut folds = |what: &str, p: &[FoldScore], q: &[FoldScore]| {
                if p.len() != q.len() {
                    out.push(format!(
                        "cross-validation {what}: stored {} folds but recomputed {}",
                        p.len(),
                        q.len()
                    ));
                    return;
                }
                for (i, (s, t)) in p.iter().zip(q).enumerate() {
                    if s != t {
                        out.push(format!(
                            "cross-validation {what}, fold {}: stored {} of {} rows right \
                             ({} arcs) but recomputed {} of {} ({} arcs)",
                            i + 1,
                            s.correct,
                            s.rows,
                            s.arcs,
                            t.correct,
                            t.rows,
                            t.arcs
                        ));
                    }
                }
            };
            folds("network", &x.folds, &y.folds);
            let names =
                |v: &[BaselineFolds]| -> Vec<String> { v.iter().map(|b| b.algo.clone()).collect() };
            if names(&x.baselines) != names(&y.baselines) {
                out.push(format!(
                    "cross-validation baselines: stored [{}] but recomputed [{}]",
                    names(&x.baselines).join(", "),
                    names(&y.baselines).join(", ")
                ));
            } else {
                for (p, q) in x.baselines.iter().zip(&y.baselines) {
                    folds(&format!("baseline {}", p.algo), &p.folds, &q.folds);
                }
            }
        }
    }
    if a.test_sha256 != b.test_sha256 {
        match (&a.test_sha256, &b.test_sha256) {
            (Some(x), Some(y)) => out.push(format!(
                "test file changed: stored sha256 {x} but the file now hashes to {y}"
            )),
            (Some(_), None) => out.push("test file hash: stored but not recomputed".into()),
            _ => out.push("test file hash: recomputed but not stored".into()),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::split::stratified_folds;

    /// T (2 states) and X, X a copy of T except in rows 0 and 5 (of 12): a naive Bayes
    /// network T -> X misclassifies exactly the rows where X disagrees.
    fn data() -> Dataset {
        let t: Vec<usize> = (0..12).map(|i| i % 2).collect();
        let mut x = t.clone();
        x[0] = 1;
        x[5] = 0;
        let ab = vec!["a".to_string(), "b".to_string()];
        Dataset::new(
            vec!["T".into(), "X".into()],
            vec![ab.clone(), ab],
            vec![t, x],
        )
        .unwrap()
    }

    fn cfg() -> EvalConfig {
        EvalConfig {
            target: "T".into(),
            evidence: None,
            prior: Prior::BDeu { ess: 1.0 },
            score: ScoreKind::Bic,
            gaussian_into_discrete: false,
        }
    }

    #[test]
    fn a_fixed_network_misclassifies_exactly_the_disagreeing_rows() {
        let d = data();
        let folds = stratified_folds(&d, 0, 3, 4).unwrap();
        let dag = Dag::from_edges(2, &[(0, 1)]).unwrap();
        let names = d.names().to_vec();
        let structure = Structure::Fixed {
            dag: &dag,
            names: &names,
        };
        let out =
            cross_validate(FoldData::Dataset(&d), &folds, structure, &cfg(), 2, None).unwrap();
        // In every fold the training rows have X = T in all but at most 2 of 8 rows, so
        // P(X = T | T) > 1/2 and the prediction is X's state: wrong exactly on rows 0 and 5.
        let wrong_in = |f: usize| {
            [0usize, 5]
                .iter()
                .filter(|&&r| folds.fold_of()[r] == f)
                .count()
        };
        for (f, s) in out.scores.folds.iter().enumerate() {
            assert_eq!(s.rows, 4);
            assert_eq!(s.correct, 4 - wrong_in(f) as u64, "fold {f}");
            assert_eq!(s.arcs, 1);
        }
        assert_eq!(out.confusion.rows(), 12);
        assert_eq!(out.confusion.counts, vec![vec![5, 1], vec![1, 5]]);
        // The naive Bayes baseline is the same network: the same scores.
        assert_eq!(out.scores.baselines[0].algo, "nb");
        assert_eq!(out.scores.baselines[0].folds, out.scores.folds);
        assert_eq!(out.baselines[0].confusion.counts, out.confusion.counts);
        // Threads change nothing.
        let one =
            cross_validate(FoldData::Dataset(&d), &folds, structure, &cfg(), 1, None).unwrap();
        assert_eq!(one, out);
    }

    #[test]
    fn learned_folds_call_the_learner_on_the_training_rows_only() {
        let d = data();
        let folds = stratified_folds(&d, 0, 4, 1).unwrap();
        let seen = std::sync::Mutex::new(Vec::new());
        let learn = |train: &Dataset, _: &[Vec<bool>]| -> Result<Dag> {
            seen.lock().unwrap().push(train.rows());
            Ok(Dag::new(train.n()))
        };
        let out = cross_validate(
            FoldData::Dataset(&d),
            &folds,
            Structure::Learn(&learn),
            &cfg(),
            0,
            None,
        )
        .unwrap();
        assert_eq!(*seen.lock().unwrap(), vec![9, 9, 9, 9]);
        // By hand: the 6 a-rows are dealt to folds 0 1 2 3 0 1 and the 6 b-rows to 2 3 0 1 2 3
        // (positions 0..12 mod 4), so folds 0 and 1 test 2 a + 1 b and train on 4 a + 5 b,
        // folds 2 and 3 the other way round. Without arcs every test row gets the training
        // majority, which is the test fold's minority: exactly 1 of 3 right in every fold.
        assert_eq!(out.confusion.rows(), 12);
        for s in &out.scores.folds {
            assert_eq!((s.rows, s.correct, s.arcs), (3, 1, 0), "{:?}", out.scores);
        }
        let (mean, sd) = crate::session::model::fold_mean_sd(&out.scores.folds);
        assert!((mean - 1.0 / 3.0).abs() < 1e-15 && sd == 0.0);
        let cancel = AtomicBool::new(true);
        let e = cross_validate(
            FoldData::Dataset(&d),
            &folds,
            Structure::Learn(&learn),
            &cfg(),
            0,
            Some(&cancel),
        )
        .unwrap_err();
        assert_eq!(e.kind(), crate::ErrorKind::Cancelled, "{e}");
    }
}
