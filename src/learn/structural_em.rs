//! Structural EM (Friedman 1998) for data with missing cells (issue 32 §1).
//!
//! Rounds alternate an E-step under the current network with a structure search on the
//! expected data:
//! 1. EM for the CPTs of the current DAG ([`crate::infer::em`]; the first DAG is empty);
//! 2. the *soft completion*: every missing cell becomes a soft cell holding its posterior
//!    given the row's observed cells under the fitted network (observed cells are kept, hard
//!    or soft), so the scorers count expected counts as they count soft data;
//! 3. the score-based learner searches a structure on the completion.
//!
//! Rounds stop when the learned DAG equals the current one or after
//! [`StructuralEmOptions::max_rounds`] searches; the result's CPTs are EM's on the last
//! DAG. The completion gives a family's exact expected counts when at most one of its cells
//! in a row is missing; with several missing cells of one family in one row it counts the
//! product of their posterior marginals (the soft-data counting of
//! [`crate::score::family_counts`]), an approximation of the joint posterior.
//!
//! Without missing cells the completion is the data themselves: structural EM is one search
//! on the data and EM is the complete-data fit, so the DAG and CPTs equal the complete-data
//! results exactly. The learner is a callback (`learn`), given the same seed every round by
//! the caller, so the run is as deterministic as the learner: EM's sums do not depend on the
//! thread count ([`crate::infer::em`]). With missing cells the rounds run over the nodes
//! sorted by name, the learner getting each completion back in the data's order, so the
//! result does not depend on the column order either (EM's inferences would otherwise
//! differ in their last bits between node orders).

use ndarray::Array2;

use crate::data::dataset::Dataset;
use crate::data::missing::Incomplete;
use crate::infer::em::{em, em_with_marginals, Completion, EmFit, EmOptions};
use crate::infer::fit::Prior;
use crate::network::dag::Dag;
use crate::{Error, Result};

/// When structural EM stops.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StructuralEmOptions {
    /// At most this many structure searches.
    pub max_rounds: usize,
    /// EM's options for the parameters of every round.
    pub em: EmOptions,
}

impl StructuralEmOptions {
    /// Checks the options: EM's ([`EmOptions::check`]) and at least one round.
    pub fn check(&self) -> Result<()> {
        self.em.check()?;
        if self.max_rounds == 0 {
            return Err(Error::param("structural EM", "rounds", 0, "at least 1"));
        }
        Ok(())
    }
}

impl Default for StructuralEmOptions {
    fn default() -> Self {
        StructuralEmOptions {
            max_rounds: 10,
            em: EmOptions::default(),
        }
    }
}

/// One round of structural EM.
#[derive(Debug, Clone, PartialEq)]
pub struct Round {
    /// Arcs of the DAG learned this round.
    pub arcs: usize,
    /// Arcs added, removed or reversed against the round's starting DAG.
    pub changed: usize,
    /// The observed-data log-likelihood of the starting DAG's EM fit.
    pub log_likelihood: f64,
    /// EM's M-steps for the starting DAG.
    pub em_iterations: usize,
}

/// The result of structural EM.
#[derive(Debug, Clone, PartialEq)]
pub struct StructuralEm {
    /// The last DAG.
    pub dag: Dag,
    /// EM's fit of its CPTs (with the log-likelihood per iteration).
    pub fit: EmFit,
    /// The rounds, in order.
    pub rounds: Vec<Round>,
    /// Whether the structure stopped changing within the budget.
    pub converged: bool,
}

/// Arcs in one DAG and not the other, counting a reversed arc once.
fn arc_changes(a: &Dag, b: &Dag) -> usize {
    let mut d = 0;
    for (x, y) in a.edges() {
        if !b.has_edge(x, y) {
            d += 1;
        }
    }
    for (x, y) in b.edges() {
        if !a.has_edge(x, y) && !a.has_edge(y, x) {
            d += 1;
        }
    }
    d
}

/// The soft completion of `inc` (see the module docs): nodes with a missing cell become
/// soft, their missing rows holding the posteriors of `completion`.
pub fn soft_completion_of(inc: &Incomplete, completion: &Completion) -> Result<Dataset> {
    let data = inc.data();
    let mut out = data.clone();
    for v in 0..data.n() {
        if inc.missing(v).is_empty() {
            continue;
        }
        let r = data.cardinality(v);
        let mut w = Array2::<f64>::zeros((data.rows(), r));
        for row in 0..data.rows() {
            match data.soft(v) {
                Some(s) => w.row_mut(row).assign(&s.row(row)),
                None => w[[row, data.codes(v).get(row)]] = 1.0,
            }
        }
        for &row in inc.missing(v) {
            let post = completion[row]
                .as_ref()
                .and_then(|m| m.iter().find(|(u, _)| *u == v))
                .ok_or_else(|| Error::internal("internal: a missing cell without a posterior"))?;
            let sum: f64 = post.1.iter().sum();
            for k in 0..r {
                w[[row, k]] = post.1[k] / sum;
            }
        }
        out.set_soft(v, w)?;
    }
    Ok(out)
}

/// Structural EM on `inc` with `prior` for EM's CPTs; `learn` is the structure search (a
/// score-based learner with its score, constraints and seed) on a (soft) data set over
/// `inc`'s nodes.
pub fn structural_em(
    inc: &Incomplete,
    prior: Prior,
    opts: &StructuralEmOptions,
    learn: &mut dyn FnMut(&Dataset) -> Result<Dag>,
) -> Result<StructuralEm> {
    opts.check()?;
    let n = inc.data().n();
    if inc.missing_cells() == 0 {
        let dag = learn(inc.data())?;
        let fit = em(inc, &dag, prior, &opts.em)?;
        let rounds = vec![Round {
            arcs: dag.edge_count(),
            changed: dag.edge_count(),
            log_likelihood: fit.log_likelihood[0],
            em_iterations: 0,
        }];
        return Ok(StructuralEm {
            dag,
            fit,
            rounds,
            converged: true,
        });
    }
    // Column-order invariance (ARCHITECTURE.md, "Determinism and column-order invariance"):
    // EM's inferences are compiled over the nodes' indices, so their last bits depend on the
    // node order. The rounds run on the nodes sorted by name and the learner gets every
    // completion back in `inc`'s order (the same bits in any column order).
    let order = name_order(inc.data());
    if order.iter().enumerate().any(|(i, &v)| i != v) {
        let mut pos = vec![0; n];
        for (c, &v) in order.iter().enumerate() {
            pos[v] = c;
        }
        let canon = inc.select_nodes(&order);
        let r = rounds_in_order(&canon, prior, opts, &mut |soft: &Dataset| {
            let dag = learn(&soft.select_nodes(&pos))?;
            map_dag(&dag, &pos)
        })?;
        return Ok(StructuralEm {
            dag: map_dag(&r.dag, &order)?,
            fit: reorder_fit(r.fit, &order, &pos)?,
            rounds: r.rounds,
            converged: r.converged,
        });
    }
    rounds_in_order(inc, prior, opts, learn)
}

/// `data`'s node indices sorted by name (position in the sorted order -> node).
fn name_order(data: &Dataset) -> Vec<usize> {
    let mut order: Vec<usize> = (0..data.n()).collect();
    order.sort_by(|&a, &b| data.name(a).cmp(data.name(b)));
    order
}

/// `dag` with node `v` renamed `to[v]`.
fn map_dag(dag: &Dag, to: &[usize]) -> Result<Dag> {
    if dag.n() != to.len() {
        return Err(Error::internal(
            "internal: the learner returned a DAG over other nodes",
        ));
    }
    let edges: Vec<(usize, usize)> = dag.edges().iter().map(|&(a, b)| (to[a], to[b])).collect();
    Dag::from_edges(to.len(), &edges)
        .map_err(|e| Error::internal(format!("internal: a renamed DAG: {e}")))
}

/// EM's fit over the name-sorted nodes (`order[c]` is node `c`'s index in the data) moved
/// to the data's order (`pos[v]` is node `v`'s sorted position): the same CPT values, each
/// table's parents sorted by their data index.
fn reorder_fit(fit: EmFit, order: &[usize], pos: &[usize]) -> Result<EmFit> {
    let net = &fit.fitted.net;
    let n = order.len();
    let variables: Vec<_> = (0..n).map(|v| net.variables[pos[v]].clone()).collect();
    let mut cpts = Vec::with_capacity(n);
    for v in 0..n {
        let c = pos[v];
        let mut parents: Vec<usize> = net.cpts[c].parents.iter().map(|&p| order[p]).collect();
        parents.sort_unstable();
        let cards: Vec<usize> = parents
            .iter()
            .map(|&p| variables[p].cardinality())
            .collect();
        let r = variables[v].cardinality();
        let configs: usize = cards.iter().product();
        let mut values = vec![0.0; configs * r];
        let mut states = vec![0; parents.len()];
        let mut theirs = vec![0; parents.len()];
        for k in 0..configs {
            // The parents' states of configuration k (last parent fastest), in `net`'s order.
            let mut rest = k;
            for (i, &card) in cards.iter().enumerate().rev() {
                states[i] = rest % card;
                rest /= card;
            }
            for (j, &p) in net.cpts[c].parents.iter().enumerate() {
                let i = parents.iter().position(|&x| x == order[p]).unwrap_or(0);
                theirs[j] = states[i];
            }
            let from = net.config_index(c, &theirs) * r;
            values[k * r..(k + 1) * r].copy_from_slice(&net.cpts[c].values[from..from + r]);
        }
        cpts.push(crate::network::bayesnet::Cpt { parents, values });
    }
    let mut out = crate::network::bayesnet::BayesNet::new(net.name.clone(), variables, cpts)?;
    out.properties = net.properties.clone();
    let unseen = (0..n).map(|v| fit.fitted.unseen[pos[v]]).collect();
    Ok(EmFit {
        fitted: crate::infer::fit::Fitted { net: out, unseen },
        ..fit
    })
}

/// The rounds of [`structural_em`] on `inc` in its own node order (with missing cells).
fn rounds_in_order(
    inc: &Incomplete,
    prior: Prior,
    opts: &StructuralEmOptions,
    learn: &mut dyn FnMut(&Dataset) -> Result<Dag>,
) -> Result<StructuralEm> {
    let n = inc.data().n();
    let mut dag = Dag::new(n);
    let mut rounds = Vec::new();
    let mut last_fit = None;
    let mut converged = false;
    while rounds.len() < opts.max_rounds {
        let (fit, completion) = em_with_marginals(inc, &dag, prior, &opts.em, true)?;
        let soft = soft_completion_of(inc, &completion)?;
        let next = learn(&soft)?;
        if next.n() != n {
            return Err(Error::internal(
                "internal: the learner returned a DAG over other nodes",
            ));
        }
        let changed = arc_changes(&dag, &next);
        rounds.push(Round {
            arcs: next.edge_count(),
            changed,
            log_likelihood: fit.log_likelihood.last().copied().unwrap_or(f64::NAN),
            em_iterations: fit.iterations,
        });
        if changed == 0 {
            converged = true;
            last_fit = Some(fit);
            break;
        }
        dag = next;
    }
    let fit = match last_fit {
        Some(f) => f,
        None => em(inc, &dag, prior, &opts.em)?,
    };
    Ok(StructuralEm {
        dag,
        fit,
        rounds,
        converged,
    })
}

/// An error unless `algo` searches by a score on counts (every learner but the
/// constraint-based pc, whose independence tests are not defined on expected counts here).
pub fn check_learner(algo: &crate::learn::Algo) -> Result<()> {
    if algo.name() == "pc" {
        return Err(Error::bad_param(
            "structural EM (--missing em) needs a score-based learner: pc is constraint-based \
             and its tests do not take expected counts; use hc, tabu, boss, ges, k2, \
             gs-mwst, exact, order-search or mwst, or --missing drop with pc",
        ));
    }
    Ok(())
}

/// The structure search of `algo` with score `kind`, `constraints` and `seed` on a data
/// set (the callback of [`structural_em`]).
pub fn search<'a>(
    algo: &'a crate::learn::Algo,
    kind: crate::score::ScoreKind,
    constraints: &'a crate::learn::Constraints,
    seed: u64,
) -> impl FnMut(&Dataset) -> Result<Dag> + 'a {
    // The constraints are checked once, at the first round: every round's data (the soft
    // completion) has the same nodes.
    let mut checked: Option<crate::learn::CheckedConstraints> = None;
    move |data: &Dataset| {
        let scorer = crate::score::Scorer::new(data, kind);
        let c = match &checked {
            Some(c) if c.n() == data.n() => c.clone(),
            _ => checked
                .insert(constraints.check(data.n(), data.names())?)
                .clone(),
        };
        let mut ctx = crate::learn::LearnContext::checked(&scorer, c);
        ctx.seed = seed;
        Ok(algo.learn(&ctx)?.dag)
    }
}
