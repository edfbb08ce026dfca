//! Batch classification: the posterior of one target variable for every row of a data set.
//!
//! A [`Classifier`] is built for a target and a fixed set of evidence variables (hard, or
//! soft when the data carry soft weights for them). It prunes the network to what the
//! target's posterior depends on ([`crate::infer::relevance`]), compiles a junction tree in
//! which the requisite hard-evidence variables are *fixed* (sliced out of the factors, not
//! part of any clique), and answers each row by one collect pass. Rows sharing the same
//! requisite evidence share one computation: posteriors are cached per distinct evidence
//! tuple, and the distinct tuples are computed in parallel (each independently, so the
//! result does not depend on the thread count).
//!
//! Because of the pruning, evidence that is impossible only in a part of the network the
//! target does not depend on is not reported (the target's posterior is still exact); rows
//! whose requisite evidence has probability zero are an error naming the row.

use std::collections::HashMap;

use rayon::prelude::*;

use crate::data::dataset::Dataset;
use crate::infer::confusion::ConfusionMatrix;
use crate::infer::jtree::{Factor, JunctionTree};
use crate::infer::relevance::relevant;
use crate::network::bayesnet::BayesNet;
use crate::{Error, Result};

/// A compiled classifier for one target and one set of evidence variables.
#[derive(Debug, Clone)]
pub struct Classifier {
    target: usize,
    /// Requisite hard-evidence variables (network indices).
    hard: Vec<usize>,
    /// Requisite soft-evidence variables (network indices).
    soft: Vec<usize>,
    jt: JunctionTree,
    root: usize,
    n: usize,
}

impl Classifier {
    /// Compiles a classifier of `target` for evidence on `hard` (hard findings) and `soft`
    /// (likelihood findings) variables of `net`. The target may not be an evidence variable.
    pub fn new(net: &BayesNet, target: usize, hard: &[usize], soft: &[usize]) -> Result<Self> {
        let n = net.n();
        if target >= n || hard.iter().chain(soft).any(|&v| v >= n) {
            return Err(Error::inconsistent(
                "classifier: variable index out of range",
            ));
        }
        if hard.contains(&target) || soft.contains(&target) {
            return Err(Error::inconsistent(format!(
                "the target '{}' cannot also be an evidence node",
                net.variables[target].name
            )));
        }
        let rel = relevant(net, target, hard, soft);
        let factors: Vec<Factor> = rel
            .factors
            .iter()
            .map(|&v| Factor::from_cpt(net, v))
            .collect();
        let jt = JunctionTree::from_factors(net.cardinalities(), factors, &rel.hard)?;
        let root = jt.home_clique(target)?;
        Ok(Classifier {
            target,
            hard: rel.hard,
            soft: rel.soft,
            jt,
            root,
            n,
        })
    }

    /// The target variable.
    pub fn target(&self) -> usize {
        self.target
    }

    /// The hard-evidence variables the posterior depends on.
    pub fn requisite_hard(&self) -> &[usize] {
        &self.hard
    }

    /// The soft-evidence variables the posterior depends on.
    pub fn requisite_soft(&self) -> &[usize] {
        &self.soft
    }

    /// The compiled tree.
    pub fn tree(&self) -> &JunctionTree {
        &self.jt
    }

    /// The target's posterior given hard states (`hard_states[k]` for the `k`-th requisite
    /// hard variable) and likelihoods (one per requisite soft variable).
    pub fn posterior(&self, hard_states: &[usize], soft: &[&[f64]]) -> Result<Vec<f64>> {
        if hard_states.len() != self.hard.len() || soft.len() != self.soft.len() {
            return Err(Error::inconsistent(
                "classifier: wrong number of evidence values",
            ));
        }
        let mut fixed = vec![0usize; self.n];
        for (&v, &s) in self.hard.iter().zip(hard_states) {
            fixed[v] = s;
        }
        let lik: Vec<(usize, &[f64])> = self
            .soft
            .iter()
            .copied()
            .zip(soft.iter().copied())
            .collect();
        let (post, _) = self
            .jt
            .run_ref(&fixed, &lik, self.root, Some(self.target))?;
        Ok(post.unwrap_or_default())
    }
}

/// Posteriors of a target for every row of a data set.
#[derive(Debug, Clone, PartialEq)]
pub struct Classification {
    /// Target variable name.
    pub target: String,
    /// Target states.
    pub states: Vec<String>,
    /// Evidence nodes used (names, network order).
    pub evidence_nodes: Vec<String>,
    /// Evidence nodes the target actually depends on.
    pub requisite_nodes: Vec<String>,
    /// One posterior per row.
    pub posteriors: Vec<Vec<f64>>,
    /// The true target state of each row, when the data have the target column.
    pub truth: Option<Vec<usize>>,
    /// Number of distinct evidence tuples (posterior computations).
    pub distinct: usize,
}

/// Classifies every row of `data`: the posterior of `target` given the row's values of
/// `evidence_nodes` (default: every network node present in `data` except the target). Data
/// columns are matched by name and must declare the same states as the network (read the CSV
/// with the network); columns with soft weights give soft findings.
#[expect(
    clippy::too_many_lines,
    reason = "the column match, the distinct evidence tuples and their posteriors (commented below) share the tuple index"
)]
pub fn classify(
    net: &BayesNet,
    data: &Dataset,
    target: &str,
    evidence_nodes: Option<&[String]>,
) -> Result<Classification> {
    let t = net.require(target)?;
    let names: Vec<String> = match evidence_nodes {
        Some(list) => list.to_vec(),
        None => net
            .names()
            .into_iter()
            .filter(|n| n != target && data.index_of(n).is_some())
            .collect(),
    };
    // (network index, data column), network order.
    let mut ev: Vec<(usize, usize)> = Vec::with_capacity(names.len());
    for name in &names {
        let v = net.require(name)?;
        if v == t {
            return Err(Error::inconsistent(format!(
                "the target '{target}' cannot also be an evidence node"
            )));
        }
        let c = data.require(name)?;
        check_states(net, data, v, c)?;
        if ev.iter().any(|&(x, _)| x == v) {
            return Err(Error::inconsistent(format!(
                "evidence node '{name}' listed twice"
            )));
        }
        ev.push((v, c));
    }
    ev.sort_unstable();
    let col_of = |v: usize| ev.iter().find(|&&(x, _)| x == v).map(|&(_, c)| c);
    let hard: Vec<usize> = ev
        .iter()
        .filter(|&&(_, c)| data.soft(c).is_none())
        .map(|&(v, _)| v)
        .collect();
    let soft: Vec<usize> = ev
        .iter()
        .filter(|&&(_, c)| data.soft(c).is_some())
        .map(|&(v, _)| v)
        .collect();
    let clf = Classifier::new(net, t, &hard, &soft)?;
    let hard_cols: Vec<usize> = clf.hard.iter().map(|&v| col_of(v).unwrap_or(0)).collect();
    let soft_cols: Vec<usize> = clf.soft.iter().map(|&v| col_of(v).unwrap_or(0)).collect();
    // Distinct evidence tuples: hard codes, then the bits of soft weights.
    let rows = data.rows();
    let mut index: HashMap<Vec<u64>, usize> = HashMap::new();
    let mut keys: Vec<(Vec<u64>, usize)> = Vec::new();
    let mut row_key = Vec::with_capacity(rows);
    for row in 0..rows {
        let mut key: Vec<u64> = hard_cols
            .iter()
            .map(|&c| data.codes(c).get(row) as u64)
            .collect();
        for &c in &soft_cols {
            if let Some(w) = data.soft(c) {
                key.extend(w.row(row).iter().map(|x| x.to_bits()));
            }
        }
        let next = keys.len();
        let k = *index.entry(key.clone()).or_insert(next);
        if k == next {
            keys.push((key, row));
        }
        row_key.push(k);
    }
    let nh = hard_cols.len();
    let soft_cards: Vec<usize> = clf
        .soft
        .iter()
        .map(|&v| net.variables[v].cardinality())
        .collect();
    let distinct: Vec<Result<Vec<f64>>> = keys
        .par_iter()
        .map(|(key, _)| {
            let hs: Vec<usize> = key[..nh].iter().map(|&x| x as usize).collect();
            let w: Vec<f64> = key[nh..].iter().map(|&b| f64::from_bits(b)).collect();
            let mut lik: Vec<&[f64]> = Vec::with_capacity(soft_cards.len());
            let mut off = 0;
            for &r in &soft_cards {
                lik.push(&w[off..off + r]);
                off += r;
            }
            clf.posterior(&hs, &lik)
        })
        .collect();
    let mut post_of = Vec::with_capacity(distinct.len());
    for (res, (_, first_row)) in distinct.into_iter().zip(&keys) {
        match res {
            Ok(p) => post_of.push(p),
            Err(e) => {
                return Err(Error::inconsistent(format!(
                    "data row {} (line {} of a CSV file with a header): {e}; a network fitted with a prior (e.g. --prior bdeu:1) has no zero probabilities",
                    first_row + 1,
                    first_row + 2
                )))
            }
        }
    }
    let posteriors = row_key.iter().map(|&k| post_of[k].clone()).collect();
    let truth = match data.index_of(target) {
        Some(c) => {
            check_states(net, data, t, c)?;
            Some((0..rows).map(|r| data.codes(c).get(r)).collect())
        }
        None => None,
    };
    let by_index = |vs: &[usize]| -> Vec<String> {
        vs.iter().map(|&v| net.variables[v].name.clone()).collect()
    };
    let mut requisite: Vec<usize> = clf.hard.iter().chain(&clf.soft).copied().collect();
    requisite.sort_unstable();
    Ok(Classification {
        target: target.to_string(),
        states: net.variables[t].states.clone(),
        evidence_nodes: by_index(&ev.iter().map(|&(v, _)| v).collect::<Vec<_>>()),
        requisite_nodes: by_index(&requisite),
        posteriors,
        truth,
        distinct: keys.len(),
    })
}

/// Classifies `data` (see [`classify`]) and compares with its target column.
pub fn evaluate(
    net: &BayesNet,
    data: &Dataset,
    target: &str,
    evidence_nodes: Option<&[String]>,
) -> Result<ConfusionMatrix> {
    let c = classify(net, data, target, evidence_nodes)?;
    let truth = c.truth.as_ref().ok_or_else(|| {
        Error::inconsistent(format!(
            "the data have no column '{target}', so predictions cannot be evaluated"
        ))
    })?;
    ConfusionMatrix::from_posteriors(target, c.states.clone(), truth, &c.posteriors)
}

fn check_states(net: &BayesNet, data: &Dataset, v: usize, c: usize) -> Result<()> {
    let var = &net.variables[v];
    if data.states(c) != var.states.as_slice() {
        return Err(Error::inconsistent(format!(
            "node '{}': the data declare states ({}) but the network has ({}); read the data with the network",
            var.name,
            data.states(c).join(", "),
            var.states.join(", ")
        )));
    }
    Ok(())
}
