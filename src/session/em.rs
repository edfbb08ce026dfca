//! The stages of a session with `missing: Em` (issue 32 §1).
//!
//! The training rows keep their empty cells: the preparation flags, per node, the rows that
//! miss it ([`crate::prep::pipeline::Preparation::missing`]), and the stages here take that
//! [`Incomplete`] data set instead of the placeholders:
//! - learning: structural EM in every ensemble run ([`run_ensemble_em_only`], as
//!   `bnlab ensemble --missing em`), at most [`EmSettings::rounds`] searches per run;
//! - the threshold DAG's score: the learning score on the soft completion of EM's fit of
//!   that DAG (the data structural EM scores structures on);
//! - the fit: EM for the CPTs ([`crate::infer::em`]), its log-likelihood per iteration kept
//!   in [`EmTrace`];
//! - evaluation: a test row's missing cells are missing evidence (marginalised, as
//!   `predict` treats them); a test row missing the target is not evaluated;
//! - baselines: naive Bayes and TAN structures learned on the training rows without a
//!   missing cell, their CPTs by EM on every training row, evaluated as above.
//! - cross-validation ([`cross_validate_em`]): the rows with the target cut into stratified
//!   folds ([`em_table_folds`]), the rows missing it training in every fold; each fold runs
//!   the stages above on its own rows, with [`crate::session::cv`]'s fold runner and pooling.
//!
//! Without any missing cell every stage gives exactly the complete-data stage's result.

use std::sync::atomic::{AtomicBool, Ordering};

use crate::data::dataset::Dataset;
use crate::data::missing::Incomplete;
use crate::data::mixed::MixedTable;
use crate::data::split::{Folds, Split};
use crate::ensemble::runner::run_ensemble_em_only;
use crate::ensemble::{EmRuns, EnsembleResult, EnsembleSpec, Event, RunOptions};
use crate::infer::confusion::ConfusionMatrix;
use crate::infer::fit::Prior;
use crate::infer::model::FittedNet;
use crate::learn::structural_em::{soft_completion_of, StructuralEmOptions};
use crate::network::dag::Dag;
use crate::prep::pipeline::{prepare_with, PrepOptions};
use crate::prep::spec::NodeSpec;
use crate::score::{ScoreKind, Scorer};
use crate::session::cv::{
    baseline_dags, fold_dag, pool_outcomes, restate_discrete, run_folds, table_folds, CvOutcome,
    EvalConfig, FoldOutcome, Structure,
};
use crate::session::model::{Baseline, EmSettings, EmTrace, ParameterSummary, Session};
use crate::{Error, Result};

/// Whether the session keeps missing cells for EM (`missing: Em`).
pub fn is_em(s: &Session) -> bool {
    s.missing == crate::data::missing::Missing::Em
}

/// The session's EM options ([`crate::session::model::Learning::em`], else the defaults),
/// checked.
pub fn options(s: &Session) -> Result<StructuralEmOptions> {
    s.learning
        .as_ref()
        .and_then(|l| l.em)
        .unwrap_or_default()
        .options()
}

/// The settings [`options`] reads (for the fingerprint of the fitted network).
pub fn settings(s: &Session) -> EmSettings {
    s.learning.as_ref().and_then(|l| l.em).unwrap_or_default()
}

/// Whether no flag of `missing` is set (one list per node, empty when no row misses it).
pub fn none_missing(missing: &[Vec<bool>]) -> bool {
    missing.iter().all(|m| !m.iter().any(|&x| x))
}

/// The prepared `data` with the rows that miss each node (`missing`, as the preparation
/// gives them); a Gaussian node is refused, naming it.
pub fn incomplete(data: &Dataset, missing: &[Vec<bool>]) -> Result<Incomplete> {
    let flags: Vec<Vec<bool>> = if missing.is_empty() {
        vec![Vec::new(); data.n()]
    } else {
        missing.to_vec()
    };
    Incomplete::from_flags(data.clone(), &flags)
        .map_err(|e| e.map_message(|m| format!("session with missing: Em: {m}")))
}

/// The ensemble of `spec` with structural EM in every run on `inc` (only the runs `only`,
/// when given).
pub fn learn(
    s: &Session,
    inc: &Incomplete,
    spec: &EnsembleSpec,
    options: &RunOptions,
    only: Option<&[usize]>,
    events: Option<std::sync::mpsc::Sender<Event>>,
    cancel: Option<&std::sync::atomic::AtomicBool>,
) -> Result<EnsembleResult> {
    let em = EmRuns {
        data: inc,
        options: self::options(s)?,
    };
    run_ensemble_em_only(em, spec, options, only, events, cancel)
}

/// The score `kind` of `dag` on the soft completion of EM's fit of `dag` (the plain score
/// without missing cells).
pub fn dag_score(
    inc: &Incomplete,
    dag: &Dag,
    kind: ScoreKind,
    opts: &StructuralEmOptions,
) -> Result<f64> {
    if inc.missing_cells() == 0 {
        return Ok(Scorer::new(inc.data(), kind).total(dag));
    }
    let (_, completion) =
        crate::infer::em::em_with_marginals(inc, dag, Prior::Mle, &opts.em, true)?;
    let soft = soft_completion_of(inc, &completion)?;
    Ok(Scorer::new(&soft, kind).total(dag))
}

/// EM for the CPTs of `dag` on `inc` with `prior`: the network, its summary (the last
/// iteration's observed-data log-likelihood) and the trace. Without missing cells this is
/// the complete-data fit of [`FittedNet::fit`] and its log-likelihood.
pub fn fit(
    inc: &Incomplete,
    dag: &Dag,
    prior: Prior,
    opts: &StructuralEmOptions,
) -> Result<(FittedNet, ParameterSummary, EmTrace)> {
    if inc.missing_cells() == 0 {
        let fitted = FittedNet::fit(inc.data(), dag, prior)?;
        let ll = fitted.log_likelihood(inc.data())?;
        let summary = ParameterSummary {
            free_parameters: fitted.free_parameters(),
            unseen_configurations: fitted.unseen(),
            log_likelihood: ll,
        };
        let trace = EmTrace {
            log_likelihood: vec![ll],
            iterations: 0,
            converged: true,
            missing_cells: 0,
        };
        return Ok((fitted, summary, trace));
    }
    let r = crate::infer::em::em(inc, dag, prior, &opts.em)?;
    let ll = r.log_likelihood.last().copied().unwrap_or(f64::NAN);
    let trace = EmTrace {
        log_likelihood: r.log_likelihood,
        iterations: r.iterations,
        converged: r.converged,
        missing_cells: inc.missing_cells(),
    };
    let fitted = FittedNet::Discrete(r.fitted);
    let summary = ParameterSummary {
        free_parameters: fitted.free_parameters(),
        unseen_configurations: fitted.unseen(),
        log_likelihood: ll,
    };
    Ok((fitted, summary, trace))
}

/// The confusion matrix of `target` on the `test` rows whose cells `missing` flags are
/// missing evidence ([`crate::infer::predict::posteriors`]); rows missing the target are
/// left out. Without missing cells this is [`FittedNet::evaluate`].
pub fn evaluate(
    fitted: &FittedNet,
    test: &Dataset,
    missing: &[Vec<bool>],
    target: &str,
    evidence: Option<&[String]>,
) -> Result<ConfusionMatrix> {
    if none_missing(missing) {
        return fitted.evaluate(test, target, evidence);
    }
    let FittedNet::Discrete(f) = fitted else {
        return Err(Error::internal(
            "internal: EM fitted a mixed network (Gaussian nodes are refused)",
        ));
    };
    let net = &f.net;
    let t = net.require(target)?;
    let tc = test.require(target)?;
    let flag = |v: usize, r: usize| missing.get(v).is_some_and(|m| m.get(r) == Some(&true));
    let keep: Vec<usize> = (0..test.rows()).filter(|&r| !flag(tc, r)).collect();
    if keep.is_empty() {
        return Err(Error::no_data(format!(
            "every test row misses the target '{target}': nothing to evaluate"
        )));
    }
    let sub = test.take_rows(&keep);
    let names: Vec<String> = match evidence {
        Some(list) => list.to_vec(),
        None => net
            .names()
            .into_iter()
            .filter(|n| n != target && sub.index_of(n).is_some())
            .collect(),
    };
    // Per evidence node: (network variable, data column, codes, missing flags).
    let mut cols = Vec::with_capacity(names.len());
    for name in &names {
        let v = net.require(name)?;
        let c = sub.require(name)?;
        if sub.states(c) != net.variables[v].states.as_slice() {
            return Err(Error::inconsistent(format!(
                "node '{name}': the test rows' states differ from the network's"
            )));
        }
        let codes: Vec<usize> = (0..sub.rows()).map(|r| sub.codes(c).get(r)).collect();
        let miss: Vec<bool> = keep.iter().map(|&r| flag(c, r)).collect();
        cols.push((v, c, codes, miss));
    }
    let columns: Vec<crate::infer::predict::EvidenceColumn> = cols
        .iter()
        .map(
            |(v, c, codes, miss)| crate::infer::predict::EvidenceColumn {
                var: *v,
                codes,
                soft: sub.soft(*c),
                missing: Some(miss),
            },
        )
        .collect();
    let label = |r: usize| format!("test row {}", keep.get(r).map_or(0, |&x| x + 1));
    let p = crate::infer::predict::posteriors(net, t, &columns, sub.rows(), &label)?;
    let truth: Vec<usize> = (0..sub.rows()).map(|r| sub.codes(tc).get(r)).collect();
    ConfusionMatrix::from_posteriors(
        target,
        net.variables[t].states.clone(),
        &truth,
        &p.posteriors,
    )
}

/// The classifier baselines of a session with missing cells (see the module docs); without
/// missing cells, [`crate::session::cv::baselines`].
pub fn baselines(
    cfg: &EvalConfig,
    train: &Incomplete,
    test: &Dataset,
    test_missing: &[Vec<bool>],
    opts: &StructuralEmOptions,
) -> Result<Vec<Baseline>> {
    if train.missing_cells() == 0 && none_missing(test_missing) {
        return crate::session::cv::baselines(cfg, train.data(), test);
    }
    let complete = train.drop_incomplete()?;
    let mut out = Vec::new();
    for (name, dag) in baseline_dags(cfg, &complete)? {
        let (fitted, _, _) = fit(train, &dag, cfg.prior, opts)?;
        let confusion = evaluate(
            &fitted,
            test,
            test_missing,
            &cfg.target,
            cfg.evidence.as_deref(),
        )?;
        out.push(Baseline {
            algo: name.to_string(),
            arcs: dag.edge_count(),
            confusion: (&confusion).into(),
        });
    }
    Ok(out)
}

/// Raw rows with empty cells (a session with `missing: Em`) for [`cross_validate_em`].
#[derive(Debug, Clone, Copy)]
pub struct EmFoldData<'a> {
    /// The rows, their empty cells kept ([`MixedTable::read_allowing_missing`]).
    pub table: &'a MixedTable,
    /// The node specs, fitted on each fold's training rows.
    pub specs: &'a [NodeSpec],
    /// The preparation's seed (mixtures).
    pub seed: u64,
    /// EM's options, for the CPTs (and the baselines' CPTs) of every fold.
    pub options: &'a StructuralEmOptions,
}

/// The folds of rows some of which miss the target: the rows with the target are cut into
/// stratified folds, as [`table_folds`] cuts them; the rows without it are training rows
/// in every fold and never test rows (there is nothing to score them against).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct EmFolds {
    /// The folds of the rows with the target (indices into `labelled`).
    folds: Folds,
    /// The rows with the target, in row order.
    labelled: Vec<usize>,
    /// The rows missing the target, in row order.
    unlabelled: Vec<usize>,
}

impl EmFolds {
    /// The number of folds.
    pub fn k(&self) -> usize {
        self.folds.k()
    }

    /// The number of rows (with the target and without).
    pub fn rows(&self) -> usize {
        self.labelled.len() + self.unlabelled.len()
    }

    /// The rows missing the target (training rows of every fold).
    pub fn unlabelled(&self) -> &[usize] {
        &self.unlabelled
    }

    /// Fold `f`'s split: its test rows are fold `f`'s rows with the target; its training
    /// rows the other folds' and every row missing the target (both sorted).
    pub fn split(&self, f: usize) -> Split {
        let s = self.folds.split(f);
        let mut train: Vec<usize> = s.train.iter().map(|&i| self.labelled[i]).collect();
        train.extend(&self.unlabelled);
        train.sort_unstable();
        Split {
            train,
            test: s.test.iter().map(|&i| self.labelled[i]).collect(),
        }
    }
}

/// The folds of the rows of `table` (read allowing empty cells) for [`cross_validate_em`]:
/// the rows with a label in the discrete column `target` cut into `k` folds stratified by
/// it ([`table_folds`] of those rows, so without an empty target cell the folds are exactly
/// [`table_folds`]'s); the rows missing it train in every fold.
pub fn em_table_folds(table: &MixedTable, target: &str, k: usize, seed: u64) -> Result<EmFolds> {
    let c = table.column_index(target).ok_or_else(|| Error::Unknown {
        kind: "column",
        name: target.to_string(),
        hint: Some("the folds are stratified by this column".into()),
    })?;
    let (unlabelled, labelled): (Vec<usize>, Vec<usize>) =
        (0..table.rows()).partition(|&r| table.is_missing(r, c));
    let folds = if unlabelled.is_empty() {
        table_folds(table, target, k, seed)?
    } else {
        table_folds(&table.take_rows(&labelled), target, k, seed)?
    };
    Ok(EmFolds {
        folds,
        labelled,
        unlabelled,
    })
}

/// Fold `f`'s prepared training and test rows, each with the rows that miss each node:
/// the node specs fitted on the training rows with their empty cells
/// ([`PrepOptions::missing_cells`]), the discrete nodes given every label of their column.
fn em_fold_rows(
    data: EmFoldData,
    folds: &EmFolds,
    f: usize,
) -> Result<[(Dataset, Vec<Vec<bool>>); 2]> {
    let split = folds.split(f);
    let train = data.table.take_rows(&split.train);
    let test = data.table.take_rows(&split.test);
    let opts = PrepOptions {
        missing_cells: true,
    };
    let mut prep = prepare_with(&train, data.specs, data.seed, opts)?;
    let (train_data, train_missing) = if restate_discrete(&mut prep.prepared, data.table)? {
        prep.prepared.apply_with_missing(&train)?
    } else {
        (prep.data, prep.missing)
    };
    let (test_data, test_missing) = prep.prepared.apply_with_missing(&test)?;
    Ok([(train_data, train_missing), (test_data, test_missing)])
}

/// Runs fold `f` of a cross-validation with missing cells (see [`cross_validate_em`]).
fn run_fold_em(
    data: EmFoldData,
    folds: &EmFolds,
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
    let [(train, train_missing), (test, test_missing)] =
        em_fold_rows(data, folds, f).map_err(in_fold)?;
    let dag = fold_dag(structure, &train, &train_missing).map_err(in_fold)?;
    if cancelled() {
        return Err(Error::cancelled("cross-validation cancelled"));
    }
    let inc = incomplete(&train, &train_missing).map_err(in_fold)?;
    let (fitted, _, _) = fit(&inc, &dag, cfg.prior, data.options).map_err(in_fold)?;
    let evidence = cfg.evidence.as_deref();
    let confusion =
        evaluate(&fitted, &test, &test_missing, &cfg.target, evidence).map_err(in_fold)?;
    let baselines = baselines(cfg, &inc, &test, &test_missing, data.options).map_err(in_fold)?;
    Ok(FoldOutcome {
        confusion,
        arcs: dag.edge_count(),
        baselines,
    })
}

/// Cross-validates over `folds` of rows with empty cells (a session with `missing: Em`),
/// fold by fold as [`crate::session::cv::cross_validate`] does with these differences: the node specs are
/// fitted on the training rows with their empty cells; a learned structure gets the rows
/// that miss each node (structural EM); the CPTs are EM's on the training rows
/// ([`fit`]); a test row's empty cells are missing evidence and the rows missing the
/// target are never test rows ([`EmFolds`], [`evaluate`]); the baselines are
/// [`baselines`]. Without an empty cell the outcome is
/// [`crate::session::cv::cross_validate`]'s on [`crate::session::cv::FoldData::Table`].
pub fn cross_validate_em(
    data: EmFoldData,
    folds: &EmFolds,
    structure: Structure,
    cfg: &EvalConfig,
    threads: usize,
    cancel: Option<&AtomicBool>,
) -> Result<CvOutcome> {
    if folds.rows() != data.table.rows() {
        return Err(Error::inconsistent(format!(
            "{} rows but folds of {} rows",
            data.table.rows(),
            folds.rows()
        )));
    }
    let k = folds.k();
    let outcomes = run_folds(k, structure, threads, |f| {
        run_fold_em(data, folds, f, structure, cfg, cancel)
    })?;
    pool_outcomes(&outcomes, k)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::infer::fit::Fitted;
    use crate::network::bayesnet::{BayesNet, Cpt, Variable};

    fn states(p: &str) -> Vec<String> {
        vec![format!("{p}0"), format!("{p}1")]
    }

    /// A -> T with P(A) = (0.3, 0.7), P(T | a0) = (0.9, 0.1), P(T | a1) = (0.2, 0.8).
    fn net() -> FittedNet {
        let variables = vec![
            Variable::new("A", states("a")),
            Variable::new("T", states("t")),
        ];
        let cpts = vec![
            Cpt {
                parents: vec![],
                values: vec![0.3, 0.7],
            },
            Cpt {
                parents: vec![0],
                values: vec![0.9, 0.1, 0.2, 0.8],
            },
        ];
        FittedNet::Discrete(Fitted {
            net: BayesNet::new("n", variables, cpts).unwrap(),
            unseen: vec![0, 0],
        })
    }

    #[test]
    fn missing_test_cells_are_marginalised_and_rows_missing_the_target_left_out() {
        // Rows (A, T): (a0, t0), (missing, t0), (a1, t1), (a0, missing).
        let test = Dataset::new(
            vec!["A".into(), "T".into()],
            vec![states("a"), states("t")],
            vec![vec![0, 0, 1, 0], vec![0, 0, 1, 0]],
        )
        .unwrap();
        let missing = vec![
            vec![false, true, false, false],
            vec![false, false, false, true],
        ];
        let c = evaluate(&net(), &test, &missing, "T", None).unwrap();
        // By hand: row 0 gets P(T | a0) = (0.9, 0.1), predicted t0; row 1 the prior
        // P(T) = (0.3 · 0.9 + 0.7 · 0.2, ·) = (0.41, 0.59), predicted t1; row 2 (0.2, 0.8),
        // predicted t1; row 3 is not evaluated.
        assert_eq!(c.counts, vec![vec![1, 1], vec![0, 1]]);
        let m = &c.mean_posterior;
        assert!((m[0][0] - (0.9 + 0.41) / 2.0).abs() < 1e-12, "{m:?}");
        assert!((m[1][1] - 0.8).abs() < 1e-12, "{m:?}");
        // Without missing flags it is the complete-data evaluation.
        let plain = evaluate(&net(), &test, &[], "T", None).unwrap();
        assert_eq!(plain, net().evaluate(&test, "T", None).unwrap());
        assert_eq!(plain.counts, vec![vec![3, 0], vec![0, 1]]);
        // Every row missing the target: an error, not a panic.
        let all = vec![vec![false; 4], vec![true; 4]];
        let e = evaluate(&net(), &test, &all, "T", None).unwrap_err();
        assert!(e.to_string().contains("every test row misses"), "{e}");
    }
}
