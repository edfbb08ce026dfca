//! Structure learners behind one interface.
//!
//! Every learner takes a [`LearnContext`] (the scorer over the discrete data, structural
//! constraints, a seed, an optional progress callback and cancel flag) and its own parameters,
//! and returns a [`LearnResult`]. [`Algo`] names a learner with its parameters; it is what
//! the CLI parses, what a session stores and what an ensemble's run plan multiplies out.

use std::sync::atomic::{AtomicBool, Ordering};

use serde::{Deserialize, Serialize};

use crate::network::dag::Dag;
use crate::score::{ScoreKind, Scorer};
use crate::{Error, Result};

pub mod boss;
pub mod checked;
pub mod exact;
pub mod ges;
pub mod gs_mwst;
pub mod hill_climb;
pub mod k2;
pub mod learner;
pub mod mwst;
pub mod naive_bayes;
pub mod options;
pub mod order;
pub mod order_search;
pub mod pc;
pub mod tan;

pub use checked::Checked;
pub use learner::{Learner, RunStart};
pub use options::Opt;

/// The learner registry: every learner, in the order `--algo`'s help and the TUI's Learn pane
/// list them. Adding a learner is its file (its params type, `learn` and [`Learner`] impl),
/// its [`Algo`] variant, and one line here (ARCHITECTURE.md, "A learner").
pub static LEARNERS: [&dyn Learner; 12] = [
    &mwst::MwstLearner,
    &k2::K2Learner,
    &hill_climb::HcLearner,
    &hill_climb::TabuLearner,
    &gs_mwst::GsMwstLearner,
    &pc::PcLearner,
    &exact::ExactLearner,
    &order_search::OrderSearchLearner,
    &ges::GesLearner,
    &boss::BossLearner,
    &naive_bayes::NbLearner,
    &tan::TanLearner,
];

/// The registered learner called `name` (its name or an alias).
pub fn find_learner(name: &str) -> Option<&'static dyn Learner> {
    LEARNERS
        .iter()
        .copied()
        .find(|l| l.name() == name || l.aliases().contains(&name))
}

/// The names of the registered learners, in registry order.
pub fn learner_names() -> Vec<&'static str> {
    LEARNERS.iter().map(|l| l.name()).collect()
}

/// Structural constraints every learner honours where its algorithm allows.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Constraints {
    /// Arcs that must not appear.
    pub forbidden: Vec<(usize, usize)>,
    /// Arcs that must appear.
    pub required: Vec<(usize, usize)>,
    /// Upper bound on the number of parents of any node.
    pub max_parents: Option<usize>,
}

impl Constraints {
    /// Whether `a -> b` is forbidden.
    pub fn is_forbidden(&self, a: usize, b: usize) -> bool {
        self.forbidden.contains(&(a, b))
    }

    /// Whether `a -> b` is required.
    pub fn is_required(&self, a: usize, b: usize) -> bool {
        self.required.contains(&(a, b))
    }

    /// Forbids every arc from a Gaussian node into a discrete one of `data` (the conditional
    /// linear Gaussian restriction of Lauritzen 1992, bnlearn and pyAgrum: discrete nodes have
    /// discrete parents only). Without it the conditional Gaussian score (Andrews et al. 2018)
    /// may give discrete nodes Gaussian parents; it is misspecified wherever a continuous
    /// node is a mixture given the discrete node (README, "Mixed data"). Arcs already
    /// forbidden are not repeated; the list stays sorted by (from, to).
    pub fn forbid_gaussian_into_discrete(&mut self, data: &crate::data::dataset::Dataset) {
        for g in data.gaussian_nodes() {
            for d in (0..data.n()).filter(|&d| !data.is_gaussian(d)) {
                if !self.is_forbidden(g, d) {
                    self.forbidden.push((g, d));
                }
            }
        }
        self.forbidden.sort_unstable();
    }

    /// Whether a node may have `k` parents.
    pub fn parents_ok(&self, k: usize) -> bool {
        self.max_parents.is_none_or(|m| k <= m)
    }

    /// Checks the constraints are consistent on `n` nodes: indices in range, no arc both
    /// required and forbidden, required arcs acyclic and within max parents. Returns the
    /// DAG of required arcs.
    pub fn check(&self, n: usize, names: &[String]) -> Result<Dag> {
        let name = |v: usize| match names.get(v) {
            Some(s) if v < n => format!("'{s}'"),
            _ => format!("node {v} (of {n})"),
        };
        for (kind, list) in [("forbidden", &self.forbidden), ("required", &self.required)] {
            for &(a, b) in list {
                if a == b && a < n {
                    return Err(Error::inconsistent(format!(
                        "the {kind} arc {} -> {} is a self-loop: a constraint joins two different nodes",
                        name(a),
                        name(b)
                    )));
                }
                if a >= n || b >= n {
                    return Err(Error::inconsistent(format!(
                        "the {kind} arc {} -> {} names a node the data do not have ({n} nodes)",
                        name(a),
                        name(b)
                    )));
                }
            }
        }
        for &(a, b) in &self.required {
            if self.is_forbidden(a, b) {
                return Err(Error::inconsistent(format!(
                    "arc {} -> {} is both required and forbidden",
                    names[a], names[b]
                )));
            }
        }
        let mut d = Dag::new(n);
        for &(a, b) in &self.required {
            d.try_add_edge(a, b).map_err(|e| e.named(names))?;
        }
        for v in 0..n {
            if !self.parents_ok(d.parents(v).len()) {
                return Err(Error::inconsistent(format!(
                    "node {} has {} required parents, more than max-parents {}",
                    names[v],
                    d.parents(v).len(),
                    self.max_parents.unwrap_or(0)
                )));
            }
        }
        Ok(d)
    }

    /// Whether a DAG satisfies all constraints.
    pub fn satisfied_by(&self, dag: &Dag) -> bool {
        self.forbidden.iter().all(|&(a, b)| !dag.has_edge(a, b))
            && self.required.iter().all(|&(a, b)| dag.has_edge(a, b))
            && (0..dag.n()).all(|v| self.parents_ok(dag.parents(v).len()))
    }
}

/// A progress report from inside a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// Iteration (moves made, nodes placed, ... depending on the learner).
    pub iteration: usize,
    /// Current score.
    pub score: f64,
}

/// Everything a learner needs besides its own parameters.
pub struct LearnContext<'a> {
    /// Local scores of the data.
    pub scorer: &'a Scorer<'a>,
    /// Constraints to honour.
    pub constraints: &'a Constraints,
    /// Seed of this run.
    pub seed: u64,
    /// Progress callback (may be called often; keep it cheap).
    pub progress: Option<&'a (dyn Fn(Progress) + Sync)>,
    /// Cancel flag: a learner checks it between steps and returns its best result so far.
    pub cancel: Option<&'a AtomicBool>,
}

impl<'a> LearnContext<'a> {
    /// A context with no constraints, seed 0, no progress and no cancel.
    pub fn new(scorer: &'a Scorer<'a>, constraints: &'a Constraints) -> Self {
        LearnContext {
            scorer,
            constraints,
            seed: 0,
            progress: None,
            cancel: None,
        }
    }

    /// Number of nodes.
    pub fn n(&self) -> usize {
        self.scorer.n()
    }

    /// Reports progress if a callback is set.
    pub fn report(&self, iteration: usize, score: f64) {
        if let Some(p) = self.progress {
            p(Progress { iteration, score });
        }
    }

    /// Whether the run was asked to stop.
    pub fn cancelled(&self) -> bool {
        self.cancel.is_some_and(|c| c.load(Ordering::Relaxed))
    }
}

/// What a learner returns.
#[derive(Debug, Clone, PartialEq)]
pub struct LearnResult {
    /// The learned DAG (for PC: a consistent extension of the CPDAG).
    pub dag: Dag,
    /// Score of `dag` under the context's score.
    pub score: f64,
    /// Node order the learner produced or used, when it has one (MWST, K2, order search).
    pub order: Option<Vec<usize>>,
    /// For learners that find an equivalence class (PC, GES): the CPDAG's undirected edges
    /// (a < b).
    pub undirected: Vec<(usize, usize)>,
    /// Iterations (moves, tests, ...), for reporting.
    pub iterations: usize,
}

impl LearnResult {
    /// A result from a DAG, scoring it with the context's scorer.
    pub fn scored(ctx: &LearnContext, dag: Dag) -> Self {
        let score = ctx.scorer.total(&dag);
        LearnResult {
            dag,
            score,
            order: None,
            undirected: Vec::new(),
            iterations: 0,
        }
    }
}

/// A learner with its parameters: the unit the CLI, sessions and ensembles name. Which
/// option applies to which learner ([`Algo::accepts`]) and the parameter checks
/// ([`Algo::check`]) are in [`options`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Algo {
    /// Maximum weight spanning tree (Chow-Liu).
    Mwst(mwst::MwstParams),
    /// K2 for a node order.
    K2(k2::K2Params),
    /// Greedy hill climbing.
    Hc(hill_climb::HcParams),
    /// Tabu search with restarts.
    Tabu(hill_climb::TabuParams),
    /// Greedy search initialised from MWST.
    GsMwst(gs_mwst::GsMwstParams),
    /// PC-stable.
    Pc(pc::PcParams),
    /// Exact dynamic programming.
    Exact(exact::ExactParams),
    /// BIC-guided tree search over K2 orders.
    OrderSearch(order_search::OrderSearchParams),
    /// Greedy equivalence search over CPDAGs.
    Ges(ges::GesParams),
    /// Best order score search with grow-shrink trees, then BES.
    Boss(boss::BossParams),
    /// Naive Bayes for a class node (named in the parameters).
    Nb(naive_bayes::NbParams),
    /// Tree-augmented naive Bayes for a class node (named in the parameters).
    Tan(tan::TanParams),
}

impl Algo {
    /// The CLI name (`mwst`, `k2`, `hc`, `tabu`, `gs-mwst`, `pc`, `exact`, `order-search`,
    /// `ges`, `boss`, `nb`, `tan`).
    pub fn name(&self) -> &'static str {
        match self {
            Algo::Mwst(_) => "mwst",
            Algo::K2(_) => "k2",
            Algo::Hc(_) => "hc",
            Algo::Tabu(_) => "tabu",
            Algo::GsMwst(_) => "gs-mwst",
            Algo::Pc(_) => "pc",
            Algo::Exact(_) => "exact",
            Algo::OrderSearch(_) => "order-search",
            Algo::Ges(_) => "ges",
            Algo::Boss(_) => "boss",
            Algo::Nb(_) => "nb",
            Algo::Tan(_) => "tan",
        }
    }

    /// This learner's registry entry ([`LEARNERS`]).
    pub fn learner(&self) -> &'static dyn Learner {
        let name = self.name();
        LEARNERS
            .iter()
            .copied()
            .find(|l| l.name() == name)
            .unwrap_or(&mwst::MwstLearner)
    }

    /// The algorithm with default parameters for a CLI name (or alias) of the registry.
    pub fn from_name(name: &str) -> Result<Algo> {
        find_learner(name)
            .map(|l| l.defaults())
            .ok_or_else(|| Error::Unknown {
                kind: "algorithm",
                name: name.to_string(),
                hint: Some(format!("use one of {}", learner_names().join(", "))),
            })
    }

    /// Runs the learner on the seeded internal node order of `ctx.seed` and the node names
    /// ([`order`]): the data, the constraints and the parameters that name nodes (roots, a
    /// K2 order, a start DAG) are moved onto that order, the learner runs there, and the
    /// result is mapped back and scored on `ctx`'s scorer. The result therefore depends on
    /// the seed and the node names, never on the data's column order.
    ///
    /// It checks the parameters first ([`Algo::check`]); a caller holding them checked calls
    /// [`Checked::learn`](Checked#method.learn), which does not check again.
    pub fn learn(&self, ctx: &LearnContext) -> Result<LearnResult> {
        self.check()?.learn(ctx)
    }

    /// Checks that this learner and `kind` can learn from `data`: with Gaussian nodes the
    /// score must be a conditional Gaussian one ([`ScoreKind::check_data`]) and a classifier's
    /// class must be discrete (PC takes them: its tests of families with a Gaussian node are
    /// Fisher's z and a likelihood-ratio test, see [`pc`]).
    pub fn check_data(&self, data: &crate::data::dataset::Dataset, kind: ScoreKind) -> Result<()> {
        if !data.has_gaussian() {
            return Ok(());
        }
        kind.check_data(data)?;
        let class = match self {
            Algo::Nb(p) => Some(&p.target),
            Algo::Tan(p) => Some(&p.target),
            _ => None,
        };
        if let Some(v) = class.and_then(|c| data.index_of(c)) {
            if data.is_gaussian(v) {
                return Err(Error::bad_param(format!(
                    "{}: the class '{}' is Gaussian; a classifier's class must be discrete",
                    self.name(),
                    data.name(v)
                )));
            }
        }
        Ok(())
    }

    /// The class node of a classifier learner (nb, tan), if this is one.
    pub fn class_target(&self) -> Option<&str> {
        match self {
            Algo::Nb(p) => Some(&p.target),
            Algo::Tan(p) => Some(&p.target),
            _ => None,
        }
    }

    /// Sets the class node of a classifier learner (nb, tan); other learners are unchanged.
    pub fn set_class_target(&mut self, target: &str) {
        match self {
            Algo::Nb(p) => p.target = target.to_string(),
            Algo::Tan(p) => p.target = target.to_string(),
            _ => {}
        }
    }
}

impl Checked<Algo> {
    /// Runs the checked learner on the seeded internal node order of `ctx.seed` and the node
    /// names ([`order`]), as [`Algo::learn`] describes, without checking its parameters
    /// again.
    pub fn learn(&self, ctx: &LearnContext) -> Result<LearnResult> {
        ctx.constraints.check(ctx.n(), ctx.scorer.data().names())?;
        self.check_data(ctx.scorer.data(), ctx.scorer.kind())?;
        let int = order::Internal::new(ctx.scorer.data(), ctx.seed);
        let scorer = int.scorer(ctx.scorer);
        let constraints = int.constraints(ctx.constraints);
        let algo = self.to_internal(&int);
        let inner = LearnContext {
            scorer: &scorer,
            constraints: &constraints,
            seed: ctx.seed,
            progress: ctx.progress,
            cancel: ctx.cancel,
        };
        let r = algo.learn_as_given(&inner)?;
        let mut r = int.result_out(r);
        r.score = ctx.scorer.total(&r.dag);
        Ok(r)
    }

    /// These parameters with every node index moved onto `int`'s internal order (indices out
    /// of range are left as they are, for the learner's own check to report).
    /// (A permutation of node indices keeps the parameters checked.)
    pub fn to_internal(&self, int: &order::Internal) -> Checked<Algo> {
        let n = int.order.len();
        let node = |v: usize| if v < n { int.to_inner(v) } else { v };
        self.clone().adjusted(|a| match a {
            Algo::Mwst(p) => p.root = p.root.map(node),
            Algo::K2(p) => {
                p.root = p.root.map(node);
                if let Some(o) = &mut p.order {
                    o.iter_mut().for_each(|v| *v = node(*v));
                }
            }
            Algo::GsMwst(p) => p.root = p.root.map(node),
            Algo::Hc(p) => {
                if let Some(d) = &mut p.start {
                    if d.n() == n {
                        *d = int.dag_in(d);
                    }
                }
            }
            // nb and tan name their class (and TAN its root) by node name: nothing to move.
            Algo::Tabu(_)
            | Algo::Pc(_)
            | Algo::Exact(_)
            | Algo::OrderSearch(_)
            | Algo::Ges(_)
            | Algo::Boss(_)
            | Algo::Nb(_)
            | Algo::Tan(_) => {}
        })
    }

    /// Runs the learner on the data's node order as it is: ties follow the data's indices.
    /// For callers that have already moved the data onto an internal order (the ensemble
    /// engine); everyone else calls [`Algo::learn`].
    ///
    /// Only a checked learner runs this way, and the parameters are not checked again (each
    /// params type is marked checked because the whole learner was).
    pub fn learn_as_given(&self, ctx: &LearnContext) -> Result<LearnResult> {
        ctx.constraints.check(ctx.n(), ctx.scorer.data().names())?;
        match &**self {
            Algo::Mwst(p) => mwst::learn(ctx, &Checked::assume_checked(p.clone())),
            Algo::K2(p) => k2::learn(ctx, &Checked::assume_checked(p.clone())),
            Algo::Hc(p) => hill_climb::learn_hc(ctx, &Checked::assume_checked(p.clone())),
            Algo::Tabu(p) => hill_climb::learn_tabu(ctx, &Checked::assume_checked(p.clone())),
            Algo::GsMwst(p) => gs_mwst::learn(ctx, &Checked::assume_checked(p.clone())),
            Algo::Pc(p) => pc::learn(ctx, &Checked::assume_checked(p.clone())),
            Algo::Exact(p) => exact::learn(ctx, &Checked::assume_checked(p.clone())),
            Algo::OrderSearch(p) => order_search::learn(ctx, &Checked::assume_checked(p.clone())),
            Algo::Ges(p) => ges::learn(ctx, &Checked::assume_checked(p.clone())),
            Algo::Boss(p) => boss::learn(ctx, &Checked::assume_checked(p.clone())),
            Algo::Nb(p) => naive_bayes::learn(ctx, &Checked::assume_checked(p.clone())),
            Algo::Tan(p) => tan::learn(ctx, &Checked::assume_checked(p.clone())),
        }
    }
}
