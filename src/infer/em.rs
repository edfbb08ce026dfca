//! EM for the CPTs of a DAG from data with missing cells (issue 32 §1).
//!
//! The data are an [`Incomplete`] set: codes plus the missing cells of every node. Rows are
//! split once:
//! - a row without a missing cell counts as in complete-data fitting ([`crate::infer::fit`](mod@crate::infer::fit):
//!   hard codes, soft weights as fractional counts). These counts never change;
//! - a row with a missing cell is *evidence*: its hard cells are hard findings and the
//!   weights of its soft cells likelihood findings. Rows with the same observed cells (the
//!   same pattern and values) form one group and share one inference.
//!
//! E-step: under the current CPTs, one junction-tree propagation per group
//! ([`crate::infer::jtree`]) gives the joint posterior of every family (parents, child)
//! holding a missing or soft cell of the row, which is added (times the group's size) to the
//! expected counts; families whose cells are all hard count as observed. The probability of
//! the evidence gives the row's observed-data log-likelihood. M-step: the CPTs from the
//! expected counts with the prior (the estimators of [`crate::infer::fit`](mod@crate::infer::fit)).
//!
//! The start is the available-case estimate (every family counted on the rows where all its
//! cells are hard, plus the complete rows) with a pseudo-count of 1, so that no evidence has
//! probability zero. EM stops when the relative change of the observed-data log-likelihood
//! is below [`EmOptions::tol`] or after [`EmOptions::max_iter`] M-steps. Under
//! [`Prior::Mle`] the log-likelihood never decreases; with a Dirichlet prior EM maximises
//! the penalised log-likelihood `log L + Σ α_ijk ln θ_ijk` ([`EmFit::objective`]), which
//! never decreases (the fitted CPTs `(n + α) / (n_ij + r α)` are its maximiser given the
//! expected counts).
//!
//! Determinism: groups are numbered by their first row and processed in fixed-size chunks
//! whose partial sums are added in chunk order, so the result does not depend on the thread
//! count. Without missing cells, EM is [`fit`] itself (no iteration).

use std::collections::HashMap;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::data::dataset::Dataset;
use crate::data::missing::Incomplete;
use crate::infer::evidence::Evidence;
use crate::infer::fit::{check_prior, cpt_counts, cpt_from_counts, fit, Fitted, Prior};
use crate::infer::jtree::{strides, FamilyMap, JunctionTree};
use crate::network::bayesnet::{BayesNet, Cpt, Variable};
use crate::network::dag::Dag;
use crate::score::sum::OrderFreeSum;
use crate::{Error, Result};

/// Groups per parallel chunk (fixed, so sums do not depend on the thread count).
const CHUNK: usize = 64;

/// When EM stops.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EmOptions {
    /// Stop when `|ll_t - ll_{t-1}| <= tol · |ll_{t-1}|` (relative log-likelihood change).
    #[serde(default = "default_tol")]
    pub tol: f64,
    /// At most this many M-steps.
    #[serde(default = "default_iters")]
    pub max_iter: usize,
}

fn default_tol() -> f64 {
    1e-6
}

fn default_iters() -> usize {
    100
}

impl Default for EmOptions {
    fn default() -> Self {
        EmOptions {
            tol: default_tol(),
            max_iter: default_iters(),
        }
    }
}

impl EmOptions {
    /// Whether these are the defaults (for `skip_serializing_if`).
    pub fn is_default(&self) -> bool {
        *self == EmOptions::default()
    }

    /// An error unless the tolerance is finite and non-negative and the budget positive.
    pub fn check(&self) -> Result<()> {
        if !(self.tol.is_finite() && self.tol >= 0.0) {
            return Err(Error::param(
                "em",
                "tol",
                self.tol,
                "a finite, non-negative number",
            ));
        }
        if self.max_iter == 0 {
            return Err(Error::param("em", "iters", 0, "at least 1"));
        }
        Ok(())
    }
}

/// The result of EM.
#[derive(Debug, Clone, PartialEq)]
pub struct EmFit {
    /// The fitted network (the data's nodes and states, the DAG, the last M-step's CPTs);
    /// `unseen` counts the parent configurations with no expected count.
    pub fitted: Fitted,
    /// The observed-data log-likelihood of the start and of every M-step's CPTs.
    pub log_likelihood: Vec<f64>,
    /// The same plus the log prior term `Σ α_ijk ln θ_ijk` (equal under [`Prior::Mle`]):
    /// what EM maximises; it never decreases.
    pub objective: Vec<f64>,
    /// M-steps run.
    pub iterations: usize,
    /// Whether the tolerance was met (true without missing cells).
    pub converged: bool,
    /// Rows with a missing cell.
    pub incomplete_rows: usize,
    /// Distinct observed patterns (values) among them: inferences per E-step.
    pub groups: usize,
}

/// Expected counts of one E-step.
#[derive(Debug, Clone, PartialEq)]
pub struct ExpectedCounts {
    /// Per node: expected counts in the CPT layout (`config * r + state`, last parent
    /// fastest), complete rows included.
    pub counts: Vec<Vec<f64>>,
    /// The observed-data log-likelihood under the network.
    pub log_likelihood: f64,
}

/// One group of incomplete rows with the same observed cells.
struct Group {
    /// Its first row.
    row: usize,
    /// Rows in it.
    weight: f64,
    evidence: Evidence,
    /// Nodes whose family holds a missing or soft cell of the row.
    dynamic: Vec<usize>,
    /// Nodes with a missing cell.
    missing: Vec<usize>,
}

/// What stays fixed across iterations for one DAG.
struct Plan {
    cards: Vec<usize>,
    parents: Vec<Vec<usize>>,
    /// Counts of the complete rows, per node.
    complete: Vec<Vec<f64>>,
    /// Counts of families whose cells are all hard in incomplete rows, per node.
    observed: Vec<Vec<f64>>,
    groups: Vec<Group>,
    incomplete_rows: usize,
}

impl Plan {
    fn new(inc: &Incomplete, dag: &Dag) -> Result<Plan> {
        let data = inc.data();
        let n = data.n();
        if dag.n() != n {
            return Err(Error::inconsistent(format!(
                "the DAG has {} nodes but the data have {n}",
                dag.n()
            )));
        }
        let cards = data.cardinalities();
        let parents: Vec<Vec<usize>> = (0..n).map(|v| dag.parents(v).to_vec()).collect();
        let incomplete = inc.incomplete_rows();
        let complete_idx: Vec<usize> = (0..data.rows()).filter(|&r| !incomplete[r]).collect();
        let complete_data = data.take_rows(&complete_idx);
        let complete: Vec<Vec<f64>> = (0..n)
            .map(|v| cpt_counts(&complete_data, v, &parents[v]))
            .collect();
        let mask = inc.mask();
        let hidden = |row: usize, v: usize| mask[row * n + v] || data.soft(v).is_some();
        let mut observed: Vec<Vec<f64>> = complete.iter().map(|c| vec![0.0; c.len()]).collect();
        let fam_strides: Vec<Vec<usize>> = (0..n)
            .map(|v| {
                let fc: Vec<usize> = parents[v]
                    .iter()
                    .chain(std::iter::once(&v))
                    .map(|&u| cards[u])
                    .collect();
                strides(&fc)
            })
            .collect();
        let mut index: HashMap<Vec<u64>, usize> = HashMap::new();
        let mut groups: Vec<Group> = Vec::new();
        let mut key = Vec::with_capacity(n);
        for row in (0..data.rows()).filter(|&r| incomplete[r]) {
            pattern_key(inc, &mask, row, &mut key);
            // Families whose cells are all hard: observed counts.
            for v in 0..n {
                let fam = parents[v].iter().chain(std::iter::once(&v));
                if fam.clone().all(|&u| !hidden(row, u)) {
                    let i: usize = fam
                        .zip(&fam_strides[v])
                        .map(|(&u, &s)| data.codes(u).get(row) * s)
                        .sum();
                    observed[v][i] += 1.0;
                }
            }
            if let Some(&g) = index.get(&key) {
                groups[g].weight += 1.0;
                continue;
            }
            index.insert(key.clone(), groups.len());
            let mut evidence = Evidence::new();
            let mut missing = Vec::new();
            for v in 0..n {
                if mask[row * n + v] {
                    missing.push(v);
                } else if let Some(w) = data.soft(v) {
                    evidence = evidence.soft(v, w.row(row).to_vec());
                } else {
                    evidence = evidence.hard(v, data.codes(v).get(row));
                }
            }
            let dynamic = (0..n)
                .filter(|&v| {
                    parents[v]
                        .iter()
                        .chain(std::iter::once(&v))
                        .any(|&u| hidden(row, u))
                })
                .collect();
            groups.push(Group {
                row,
                weight: 1.0,
                evidence,
                dynamic,
                missing,
            });
        }
        Ok(Plan {
            cards,
            parents,
            complete,
            observed,
            groups,
            incomplete_rows: incomplete.iter().filter(|&&x| x).count(),
        })
    }

    /// The network over `data`'s nodes with these CPT values.
    fn network(&self, data: &Dataset, values: Vec<Vec<f64>>) -> Result<BayesNet> {
        let variables = (0..data.n())
            .map(|v| Variable::new(data.name(v), data.states(v).to_vec()))
            .collect();
        let cpts = values
            .into_iter()
            .zip(&self.parents)
            .map(|(values, p)| Cpt {
                parents: p.clone(),
                values,
            })
            .collect();
        BayesNet::new("fitted", variables, cpts)
    }

    /// The M-step: CPT values from counts, with the unseen configurations.
    fn m_step(&self, counts: &[Vec<f64>], prior: Prior) -> (Vec<Vec<f64>>, Vec<usize>) {
        let mut values = Vec::with_capacity(counts.len());
        let mut unseen = Vec::with_capacity(counts.len());
        for (v, c) in counts.iter().enumerate() {
            let r = self.cards[v];
            let qf = (c.len() / r) as f64;
            let (vals, miss) = cpt_from_counts(c, r, qf, prior);
            values.push(vals);
            unseen.push(miss.len());
        }
        (values, unseen)
    }

    /// The E-step under `net`: expected counts, the observed-data log-likelihood and, with
    /// `marginals`, per group the posterior of each missing node.
    #[allow(clippy::type_complexity)]
    fn e_step(
        &self,
        net: &BayesNet,
        marginals: bool,
    ) -> Result<(ExpectedCounts, Vec<Vec<Vec<f64>>>)> {
        let n = self.cards.len();
        let tree = JunctionTree::compile(net)?;
        let maps: Vec<FamilyMap> = (0..n)
            .map(|v| {
                let fam: Vec<usize> = self.parents[v]
                    .iter()
                    .copied()
                    .chain(std::iter::once(v))
                    .collect();
                tree.family_map(&fam)
            })
            .collect::<Result<_>>()?;
        let zero: Vec<Vec<f64>> = self.complete.iter().map(|c| vec![0.0; c.len()]).collect();
        type Part = (Vec<Vec<f64>>, Vec<f64>, Vec<Vec<Vec<f64>>>);
        let parts: Vec<Part> = self
            .groups
            .par_chunks(CHUNK)
            .map(|chunk| -> Result<Part> {
                let mut counts = zero.clone();
                let mut lls = Vec::with_capacity(chunk.len());
                let mut margs = Vec::new();
                for g in chunk {
                    let (pots, log_e) = tree.calibrated(&g.evidence).map_err(|e| {
                        Error::inconsistent(format!("EM: row {} of the data: {e}", g.row + 1))
                    })?;
                    lls.push(log_e * g.weight);
                    for &v in &g.dynamic {
                        maps[v].add_posterior(&pots, g.weight, &mut counts[v]);
                    }
                    if marginals {
                        let mut m = Vec::with_capacity(g.missing.len());
                        for &v in &g.missing {
                            let r = self.cards[v];
                            let mut fam = vec![0.0; self.complete[v].len()];
                            maps[v].add_posterior(&pots, 1.0, &mut fam);
                            let mut p = vec![0.0; r];
                            for (i, x) in fam.iter().enumerate() {
                                p[i % r] += x;
                            }
                            m.push(p);
                        }
                        margs.push(m);
                    }
                }
                Ok((counts, lls, margs))
            })
            .collect::<Result<_>>()?;
        let mut counts: Vec<Vec<f64>> = self
            .complete
            .iter()
            .zip(&self.observed)
            .map(|(c, o)| c.iter().zip(o).map(|(a, b)| a + b).collect())
            .collect();
        let mut ll = OrderFreeSum::new();
        let mut all_margs = Vec::new();
        for (c, lls, m) in parts {
            for (acc, part) in counts.iter_mut().zip(&c) {
                for (a, b) in acc.iter_mut().zip(part) {
                    *a += b;
                }
            }
            for x in lls {
                ll.add(x);
            }
            all_margs.extend(m);
        }
        // The complete rows' log-likelihood: Σ n ln θ over their (fractional) counts.
        for (v, c) in self.complete.iter().enumerate() {
            for (&x, &t) in c.iter().zip(&net.cpts[v].values) {
                if x > 0.0 {
                    ll.add(x * t.ln());
                }
            }
        }
        Ok((
            ExpectedCounts {
                counts,
                log_likelihood: ll.value(),
            },
            all_margs,
        ))
    }
}

/// The log prior term `Σ α_ijk ln θ_ijk` of `prior` for these CPT values.
fn log_prior(values: &[Vec<f64>], cards: &[usize], prior: Prior) -> f64 {
    let mut s = OrderFreeSum::new();
    for (v, vals) in values.iter().enumerate() {
        let r = cards[v] as f64;
        let q = vals.len() as f64 / r;
        let a = match prior {
            Prior::Mle => return 0.0,
            Prior::BDeu { ess } => ess / (r * q),
            Prior::PseudoCount { alpha } => alpha,
        };
        for &t in vals {
            s.add(a * t.ln());
        }
    }
    s.value()
}

/// The expected counts of every family of `net`'s DAG given `inc` (one E-step), with the
/// observed-data log-likelihood. `net`'s nodes must be `inc`'s (same order and states).
pub fn expected_counts(inc: &Incomplete, net: &BayesNet) -> Result<ExpectedCounts> {
    check_same_nodes(inc.data(), net)?;
    let plan = Plan::new(inc, &net.dag)?;
    Ok(plan.e_step(net, false)?.0)
}

fn check_same_nodes(data: &Dataset, net: &BayesNet) -> Result<()> {
    if net.n() != data.n()
        || (0..data.n()).any(|v| {
            net.variables[v].name != data.name(v) || net.variables[v].states != data.states(v)
        })
    {
        return Err(Error::inconsistent(
            "EM: the network's nodes and states differ from the data's",
        ));
    }
    Ok(())
}

/// EM for the CPTs of `dag` (over `inc`'s nodes, same indices) with `prior` (see the module
/// docs). The network is named `fitted`.
pub fn em(inc: &Incomplete, dag: &Dag, prior: Prior, opts: &EmOptions) -> Result<EmFit> {
    Ok(em_with_marginals(inc, dag, prior, opts, false)?.0)
}

/// Per row of the data: for a row with missing cells, each missing node with its posterior.
pub(crate) type Completion = Vec<Option<Vec<(usize, Vec<f64>)>>>;

/// [`em`], and with `marginals` the posterior of every missing cell under the fitted
/// network, for each row of the data that has one (the soft completion of structural EM).
pub(crate) fn em_with_marginals(
    inc: &Incomplete,
    dag: &Dag,
    prior: Prior,
    opts: &EmOptions,
    marginals: bool,
) -> Result<(EmFit, Completion)> {
    check_prior(prior)?;
    opts.check()?;
    let data = inc.data();
    if inc.missing_cells() == 0 {
        let fitted = fit(data, dag, prior)?;
        let ll = crate::infer::fit::log_likelihood(&fitted.net, data)?;
        let ll = if data.has_soft() {
            // Soft weights count as fractional counts: the same Σ n ln θ as under EM.
            let plan = Plan::new(inc, dag)?;
            plan.e_step(&fitted.net, false)?.0.log_likelihood
        } else {
            ll
        };
        let cards = data.cardinalities();
        let values: Vec<Vec<f64>> = fitted.net.cpts.iter().map(|c| c.values.clone()).collect();
        let obj = ll + log_prior(&values, &cards, prior);
        return Ok((
            EmFit {
                fitted,
                log_likelihood: vec![ll],
                objective: vec![obj],
                iterations: 0,
                converged: true,
                incomplete_rows: 0,
                groups: 0,
            },
            vec![None; data.rows()],
        ));
    }
    let plan = Plan::new(inc, dag)?;
    let start: Vec<Vec<f64>> = plan
        .complete
        .iter()
        .zip(&plan.observed)
        .map(|(c, o)| c.iter().zip(o).map(|(a, b)| a + b).collect())
        .collect();
    let (mut values, mut unseen) = plan.m_step(&start, Prior::PseudoCount { alpha: 1.0 });
    let mut net = plan.network(data, values.clone())?;
    let mut ec = plan.e_step(&net, false)?.0;
    let mut lls = vec![ec.log_likelihood];
    let mut objs = vec![ec.log_likelihood + log_prior(&values, &plan.cards, prior)];
    let mut converged = false;
    let mut iterations = 0;
    while iterations < opts.max_iter {
        iterations += 1;
        (values, unseen) = plan.m_step(&ec.counts, prior);
        net = plan.network(data, values.clone())?;
        ec = plan.e_step(&net, false)?.0;
        let prev = lls[lls.len() - 1];
        lls.push(ec.log_likelihood);
        objs.push(ec.log_likelihood + log_prior(&values, &plan.cards, prior));
        if (ec.log_likelihood - prev).abs() <= opts.tol * prev.abs() {
            converged = true;
            break;
        }
    }
    // Per row: the posteriors of its group under the fitted network.
    let mut per_row: Completion = vec![None; data.rows()];
    if marginals {
        let margs = plan.e_step(&net, true)?.1;
        let groups_by_row = group_rows(inc, &plan);
        for (row, g) in groups_by_row.into_iter().enumerate() {
            if let Some(g) = g {
                let gr = &plan.groups[g];
                per_row[row] = Some(gr.missing.iter().copied().zip(margs[g].clone()).collect());
            }
        }
    }
    let fitted = Fitted { net, unseen };
    Ok((
        EmFit {
            fitted,
            log_likelihood: lls,
            objective: objs,
            iterations,
            converged,
            incomplete_rows: plan.incomplete_rows,
            groups: plan.groups.len(),
        },
        per_row,
    ))
}

/// Writes into `key` the observed pattern of `row`: per node a missing mark, a soft cell's
/// weights (bit patterns) or the hard code. Rows with equal keys share one inference.
/// `mask` is [`Incomplete::mask`], made once by the caller (it has a cell per row and node).
fn pattern_key(inc: &Incomplete, mask: &[bool], row: usize, key: &mut Vec<u64>) {
    let data = inc.data();
    let n = data.n();
    key.clear();
    for v in 0..n {
        if mask[row * n + v] {
            key.push(u64::MAX);
        } else if let Some(w) = data.soft(v) {
            key.push(u64::MAX - 1);
            key.extend(w.row(row).iter().map(|x| x.to_bits()));
        } else {
            key.push(data.codes(v).get(row) as u64);
        }
    }
}

/// The group of every incomplete row (`None` for complete rows), by the grouping key.
fn group_rows(inc: &Incomplete, plan: &Plan) -> Vec<Option<usize>> {
    let data = inc.data();
    let mask = inc.mask();
    let key_of = |row: usize| -> Vec<u64> {
        let mut key = Vec::with_capacity(data.n());
        pattern_key(inc, &mask, row, &mut key);
        key
    };
    let index: HashMap<Vec<u64>, usize> = plan
        .groups
        .iter()
        .enumerate()
        .map(|(g, gr)| (key_of(gr.row), g))
        .collect();
    let incomplete = inc.incomplete_rows();
    (0..data.rows())
        .map(|r| {
            if incomplete[r] {
                index.get(&key_of(r)).copied()
            } else {
                None
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn states(k: usize) -> Vec<String> {
        (0..k).map(|s| format!("s{s}")).collect()
    }

    /// A network over nodes with `cards`, the given parents and CPT values.
    fn net(cards: &[usize], cpts: Vec<(Vec<usize>, Vec<f64>)>) -> BayesNet {
        let vars = cards
            .iter()
            .enumerate()
            .map(|(v, &k)| Variable::new(format!("X{v}"), states(k)))
            .collect();
        let cpts = cpts
            .into_iter()
            .map(|(parents, values)| Cpt { parents, values })
            .collect();
        BayesNet::new("t", vars, cpts).unwrap()
    }

    /// Rows of `Option<code>` (None: missing) as an incomplete data set.
    fn incomplete(cards: &[usize], rows: &[Vec<Option<usize>>]) -> Incomplete {
        let n = cards.len();
        let names = (0..n).map(|v| format!("X{v}")).collect();
        let sts = cards.iter().map(|&k| states(k)).collect();
        let codes = (0..n)
            .map(|v| rows.iter().map(|r| r[v].unwrap_or(0)).collect())
            .collect();
        let missing = (0..n)
            .map(|v| (0..rows.len()).filter(|&r| rows[r][v].is_none()).collect())
            .collect();
        Incomplete::new(Dataset::new(names, sts, codes).unwrap(), missing).unwrap()
    }

    fn close(a: &[f64], b: &[f64]) {
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(b) {
            assert!((x - y).abs() < 1e-12, "{a:?} vs {b:?}");
        }
    }

    #[test]
    fn expected_counts_match_a_hand_computation() {
        // A -> B, P(A=0) = 0.6, P(B=0 | A=0) = 0.7, P(B=0 | A=1) = 0.2.
        let bn = net(
            &[2, 2],
            vec![
                (vec![], vec![0.6, 0.4]),
                (vec![0], vec![0.7, 0.3, 0.2, 0.8]),
            ],
        );
        let inc = incomplete(
            &[2, 2],
            &[
                vec![Some(0), Some(0)],
                vec![Some(1), None],
                vec![None, Some(0)],
                vec![None, Some(1)],
                vec![Some(0), Some(1)],
                vec![None, Some(0)],
            ],
        );
        let ec = expected_counts(&inc, &bn).unwrap();
        // P(A=0 | B=0) = 0.42 / 0.5 = 0.84, P(A=0 | B=1) = 0.18 / 0.5 = 0.36.
        close(
            &ec.counts[0],
            &[1.0 + 0.84 * 2.0 + 0.36 + 1.0, 1.0 + 0.16 * 2.0 + 0.64],
        );
        close(
            &ec.counts[1],
            &[1.0 + 0.84 * 2.0, 0.36 + 1.0, 0.2 + 0.16 * 2.0, 0.8 + 0.64],
        );
        let ll = 0.42f64.ln() + 0.18f64.ln() + 0.4f64.ln() + 3.0 * 0.5f64.ln();
        assert!(
            (ec.log_likelihood - ll).abs() < 1e-12,
            "{}",
            ec.log_likelihood
        );
    }

    /// Expected counts by enumerating every completion of every row.
    fn brute_force(bn: &BayesNet, rows: &[Vec<Option<usize>>]) -> (Vec<Vec<f64>>, f64) {
        let cards = bn.cardinalities();
        let n = cards.len();
        let mut counts: Vec<Vec<f64>> = bn.cpts.iter().map(|c| vec![0.0; c.values.len()]).collect();
        let mut ll = 0.0;
        let joint = |x: &[usize]| -> f64 {
            (0..n)
                .map(|v| {
                    let c = &bn.cpts[v];
                    let cfg = c.parents.iter().fold(0, |a, &p| a * cards[p] + x[p]);
                    c.values[cfg * cards[v] + x[v]]
                })
                .product()
        };
        for row in rows {
            let mut comps = Vec::new();
            let total: usize = cards.iter().product();
            for mut k in 0..total {
                let mut x = vec![0; n];
                for v in (0..n).rev() {
                    x[v] = k % cards[v];
                    k /= cards[v];
                }
                if (0..n).all(|v| row[v].is_none_or(|s| s == x[v])) {
                    comps.push((joint(&x), x));
                }
            }
            let z: f64 = comps.iter().map(|c| c.0).sum();
            ll += z.ln();
            for (p, x) in &comps {
                for v in 0..n {
                    let c = &bn.cpts[v];
                    let cfg = c.parents.iter().fold(0, |a, &q| a * cards[q] + x[q]);
                    counts[v][cfg * cards[v] + x[v]] += p / z;
                }
            }
        }
        (counts, ll)
    }

    fn chain() -> BayesNet {
        // X0 (2) -> X1 (3) -> X2 (2), X0 -> X2.
        net(
            &[2, 3, 2],
            vec![
                (vec![], vec![0.3, 0.7]),
                (vec![0], vec![0.5, 0.3, 0.2, 0.1, 0.6, 0.3]),
                (
                    vec![0, 1],
                    vec![
                        0.9, 0.1, 0.4, 0.6, 0.25, 0.75, 0.5, 0.5, 0.2, 0.8, 0.65, 0.35,
                    ],
                ),
            ],
        )
    }

    fn chain_rows() -> Vec<Vec<Option<usize>>> {
        vec![
            vec![Some(0), Some(2), Some(1)],
            vec![None, None, Some(1)],
            vec![None, Some(1), None],
            vec![Some(1), None, None],
            vec![None, None, None],
            vec![Some(1), Some(0), Some(0)],
            vec![None, None, Some(1)],
        ]
    }

    #[test]
    fn expected_counts_match_enumeration_with_several_missing_cells() {
        let bn = chain();
        let rows = chain_rows();
        let ec = expected_counts(&incomplete(&[2, 3, 2], &rows), &bn).unwrap();
        let (counts, ll) = brute_force(&bn, &rows);
        for v in 0..3 {
            close(&ec.counts[v], &counts[v]);
        }
        assert!((ec.log_likelihood - ll).abs() < 1e-12);
    }

    #[test]
    fn without_missing_cells_em_is_the_complete_fit() {
        let bn = chain();
        let data = crate::network::sample::sample(&bn, 300, 5).unwrap();
        for prior in [Prior::Mle, Prior::BDeu { ess: 2.0 }] {
            let inc = Incomplete::complete(data.clone()).unwrap();
            let e = em(&inc, &bn.dag, prior, &EmOptions::default()).unwrap();
            let f = fit(&data, &bn.dag, prior).unwrap();
            assert_eq!(e.fitted, f);
            assert_eq!(e.iterations, 0);
        }
    }

    /// Removes each cell with probability `p` (seeded).
    pub(crate) fn mcar(data: &Dataset, p: f64, seed: u64) -> Incomplete {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let missing = (0..data.n())
            .map(|_| {
                (0..data.rows())
                    .filter(|_| rng.random::<f64>() < p)
                    .collect()
            })
            .collect();
        Incomplete::new(data.clone(), missing).unwrap()
    }

    #[test]
    fn log_likelihood_never_decreases_and_em_beats_the_start() {
        let bn = chain();
        let data = crate::network::sample::sample(&bn, 400, 11).unwrap();
        let inc = mcar(&data, 0.3, 3);
        let opts = EmOptions {
            tol: 0.0,
            max_iter: 30,
        };
        let e = em(&inc, &bn.dag, Prior::Mle, &opts).unwrap();
        assert_eq!(e.iterations, 30);
        assert_eq!(e.log_likelihood.len(), 31);
        for w in e.log_likelihood.windows(2) {
            assert!(w[1] >= w[0] - 1e-9 * w[0].abs(), "{:?}", e.log_likelihood);
        }
        assert!(e.log_likelihood[30] > e.log_likelihood[0]);
        assert_eq!(e.log_likelihood, e.objective);
        // With a prior the penalised log-likelihood never decreases.
        let e = em(&inc, &bn.dag, Prior::BDeu { ess: 4.0 }, &opts).unwrap();
        for w in e.objective.windows(2) {
            assert!(w[1] >= w[0] - 1e-9 * w[0].abs(), "{:?}", e.objective);
        }
        // The final log-likelihood is the E-step's under the fitted network.
        let ec = expected_counts(&inc, &e.fitted.net).unwrap();
        assert!((ec.log_likelihood - e.log_likelihood[30]).abs() < 1e-9);
        // A fixed point: the M-step of the fitted network's expected counts is itself.
        let e = em(
            &inc,
            &bn.dag,
            Prior::Mle,
            &EmOptions {
                tol: 1e-12,
                max_iter: 500,
            },
        )
        .unwrap();
        assert!(e.converged);
        let ec = expected_counts(&inc, &e.fitted.net).unwrap();
        for v in 0..3 {
            let r = data.cardinality(v);
            let (vals, _) = cpt_from_counts(
                &ec.counts[v],
                r,
                (ec.counts[v].len() / r) as f64,
                Prior::Mle,
            );
            for (a, b) in vals.iter().zip(&e.fitted.net.cpts[v].values) {
                assert!((a - b).abs() < 1e-4, "{a} {b}");
            }
        }
    }

    #[test]
    fn the_thread_count_does_not_change_the_result() {
        let bn = chain();
        let data = crate::network::sample::sample(&bn, 2000, 2).unwrap();
        let inc = mcar(&data, 0.4, 9);
        let run = |t: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(t)
                .build()
                .unwrap()
                .install(|| em(&inc, &bn.dag, Prior::Mle, &EmOptions::default()).unwrap())
        };
        assert_eq!(run(1), run(3));
    }

    #[test]
    fn soft_cells_are_likelihood_evidence_in_incomplete_rows() {
        // A -> B; row 2 has A missing and B soft (0.25, 0.75): P(A=0 | soft B) ∝
        // 0.6 (0.7 · 0.25 + 0.3 · 0.75) = 0.24, P(A=1 | soft B) ∝ 0.4 (0.2 · 0.25 + 0.8 · 0.75)
        // = 0.26.
        let bn = net(
            &[2, 2],
            vec![
                (vec![], vec![0.6, 0.4]),
                (vec![0], vec![0.7, 0.3, 0.2, 0.8]),
            ],
        );
        let mut data = Dataset::new(
            vec!["X0".into(), "X1".into()],
            vec![states(2), states(2)],
            vec![vec![0, 0], vec![0, 1]],
        )
        .unwrap();
        data.set_soft(1, ndarray::array![[1.0, 0.0], [0.25, 0.75]])
            .unwrap();
        let inc = Incomplete::new(data, vec![vec![1], vec![]]).unwrap();
        let ec = expected_counts(&inc, &bn).unwrap();
        let (a0, a1) = (0.24 / 0.5, 0.26 / 0.5);
        close(&ec.counts[0], &[1.0 + a0, a1]);
        // Joint posterior of (A, B) in row 2: ∝ P(A) P(B | A) λ(B).
        let j = [
            0.6 * 0.7 * 0.25,
            0.6 * 0.3 * 0.75,
            0.4 * 0.2 * 0.25,
            0.4 * 0.8 * 0.75,
        ];
        let z: f64 = j.iter().sum();
        close(
            &ec.counts[1],
            &[1.0 + j[0] / z, j[1] / z, j[2] / z, j[3] / z],
        );
        assert!((ec.log_likelihood - (0.42f64.ln() + z.ln())).abs() < 1e-12);
    }
}
