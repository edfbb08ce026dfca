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
//!
//! Without any missing cell every stage gives exactly the complete-data stage's result.

use crate::data::dataset::Dataset;
use crate::data::missing::Incomplete;
use crate::ensemble::runner::run_ensemble_em_only;
use crate::ensemble::{EmRuns, EnsembleResult, EnsembleSpec, Event, RunOptions};
use crate::infer::confusion::ConfusionMatrix;
use crate::infer::fit::Prior;
use crate::infer::model::FittedNet;
use crate::learn::structural_em::{soft_completion_of, StructuralEmOptions};
use crate::network::dag::Dag;
use crate::score::{ScoreKind, Scorer};
use crate::session::cv::{baseline_dags, EvalConfig};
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
