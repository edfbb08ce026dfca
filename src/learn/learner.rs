//! The [`Learner`] trait: what one learner's file tells the rest of the crate about it (its
//! names, its help line, its defaults, which options it takes, how an ensemble run starts
//! it). The registry of every learner is [`crate::learn::LEARNERS`]; the CLI, sessions, the
//! TUI's Learn pane and the ensemble engine read it (ARCHITECTURE.md, "A learner").

use std::sync::OnceLock;

use rand_chacha::ChaCha8Rng;

use crate::learn::checked::Checked;
use crate::learn::order::Internal;
use crate::learn::{Algo, LearnContext, LearnResult};
use crate::rng::rng_from_seed;
use crate::score::Scorer;
use crate::Result;

/// One structure learner, as the registry lists it. Its parameters live in [`Algo`]'s
/// variant of the same name; [`Learner::defaults`] builds it.
pub trait Learner: Sync {
    /// The name `--algo` takes and sessions show (`hc`, `gs-mwst`, ...).
    fn name(&self) -> &'static str;

    /// Other names `--algo` takes for the same learner (none by default).
    fn aliases(&self) -> &'static [&'static str] {
        &[]
    }

    /// One line for `bnlab learn --help` (what the learner is and does).
    fn help(&self) -> &'static str;

    /// The learner with its default parameters.
    fn defaults(&self) -> Algo;

    /// Whether the learner takes option `o` (an option given to a learner that does not
    /// take it is refused, never ignored: [`Algo::refuse`]). [`Opt::EnsembleRoots`]: an
    /// ensemble run sets its root; [`Opt::EnsembleRestarts`]: its restarts start from a
    /// seeded random point ([`Learner::start_run`]).
    fn accepts(&self, o: Opt) -> bool;

    /// Runs one run of an ensemble: `algo` (this learner, checked and moved onto the run's
    /// internal order) with the run's root and restart ([`RunStart`]). By default the
    /// learner runs as it is (its seed is the run's).
    fn start_run(&self, algo: Checked<Algo>, run: &RunStart) -> Result<LearnResult> {
        algo.learn_as_given(run.ctx)
    }

    /// What `--score` changes for a learner whose search does not use the score
    /// ([`Params::searches_by_score`] false), beyond the reported score: appended to the
    /// CLI's note (empty by default).
    fn score_note(&self) -> &'static str {
        ""
    }

    /// A warning to show before a run on `nodes` nodes under a parent bound, when the run
    /// may be very long and cannot be cut short (exact search); none by default.
    fn long_run_note(
        &self,
        nodes: usize,
        rows: usize,
        max_parents: Option<usize>,
    ) -> Option<String> {
        let _ = (nodes, rows, max_parents);
        None
    }
}

/// What a learner's parameter type tells the registry's generated dispatch (the
/// `learners!` table in `learn/mod.rs` generates [`Algo`] and its `match`es from it): how
/// the learner runs, how the options set its fields, which fields name nodes by index. Its
/// check is the type's own `check` (returning [`Checked`]), which the dispatch calls by
/// name. Everything but [`Params::learn`] has a default, for learners without such fields.
pub trait Params {
    /// Runs the learner on checked parameters on the data's node order as it is (it never
    /// checks them again).
    fn learn(ctx: &LearnContext, p: &Checked<Self>) -> Result<LearnResult>
    where
        Self: Sized;

    /// Sets the field of an option this learner accepts ([`Learner::accepts`]; the caller
    /// refuses the others first, [`Algo::set_options`](crate::learn::Algo::set_options)) to the value given; options without a field
    /// here are left alone. A value that does not parse is a parameter error.
    fn set(&mut self, o: Opt, v: &OptValue) -> Result<()> {
        let _ = (o, v);
        Ok(())
    }

    /// Moves every node index of the parameters onto `int`'s internal order (`node` maps an
    /// index; indices out of range are left for the learner's own check to report).
    fn to_internal(&mut self, int: &Internal, node: &dyn Fn(usize) -> usize) {
        let _ = (int, node);
    }

    /// Whether the search is driven by the score (see [`Algo::searches_by_score`]).
    fn searches_by_score(&self) -> bool {
        true
    }

    /// The class node of a classifier learner (nb, tan).
    fn class_target(&self) -> Option<&str> {
        None
    }

    /// Sets the class node of a classifier learner; others ignore it.
    fn set_class_target(&mut self, target: &str) {
        let _ = target;
    }

    /// Gives parameters read from a version 1 session their meaning under version 2
    /// (`session::migrate_v1`); nothing by default.
    fn migrate_v1(&mut self) {}
}

/// The value of a learner option given on the command line (or by another front end), for
/// [`Params::set`]: each learner takes the kind its option has.
#[derive(Debug, Clone, PartialEq)]
pub enum OptValue {
    /// A switch that was given (`--forest`, `--no-bes`, ...).
    On,
    /// A count (`--restarts 3`, `--beam 5`, ...).
    Count(usize),
    /// A real number (`--alpha 0.01`).
    Real(f64),
    /// A word the learner parses (`--weights mi`, `--orient majority`, `--target C`).
    Word(String),
    /// A node of the data, by index and by name (`--root A`).
    Node {
        /// Its index in the data.
        index: usize,
        /// Its name.
        name: String,
    },
    /// Nodes of the data by index, in the order given (`--order A,B,C`).
    Nodes(Vec<usize>),
    /// A DAG over the data's nodes (`--start dag.dot`).
    Dag(crate::network::dag::Dag),
}

impl OptValue {
    fn wrong(&self, o: Opt, kind: &str) -> crate::Error {
        crate::Error::internal(format!("--{} takes {kind}, not {self:?}", o.flag()))
    }

    /// The count of option `o` (an internal error for another kind of value).
    pub fn count(&self, o: Opt) -> Result<usize> {
        match self {
            OptValue::Count(c) => Ok(*c),
            _ => Err(self.wrong(o, "a count")),
        }
    }

    /// The real number of option `o`.
    pub fn real(&self, o: Opt) -> Result<f64> {
        match self {
            OptValue::Real(x) => Ok(*x),
            _ => Err(self.wrong(o, "a number")),
        }
    }

    /// The word of option `o`.
    pub fn word(&self, o: Opt) -> Result<&str> {
        match self {
            OptValue::Word(w) => Ok(w),
            _ => Err(self.wrong(o, "a word")),
        }
    }

    /// The node index of option `o`.
    pub fn node(&self, o: Opt) -> Result<usize> {
        match self {
            OptValue::Node { index, .. } => Ok(*index),
            _ => Err(self.wrong(o, "a node")),
        }
    }

    /// The node name of option `o`.
    pub fn node_name(&self, o: Opt) -> Result<&str> {
        match self {
            OptValue::Node { name, .. } => Ok(name),
            _ => Err(self.wrong(o, "a node")),
        }
    }

    /// The nodes of option `o`.
    pub fn nodes(&self, o: Opt) -> Result<Vec<usize>> {
        match self {
            OptValue::Nodes(v) => Ok(v.clone()),
            _ => Err(self.wrong(o, "a list of nodes")),
        }
    }

    /// The DAG of option `o`.
    pub fn dag(&self, o: Opt) -> Result<crate::network::dag::Dag> {
        match self {
            OptValue::Dag(d) => Ok(d.clone()),
            _ => Err(self.wrong(o, "a DAG")),
        }
    }
}

/// What an ensemble run gives its learner to start from ([`Learner::start_run`]).
pub struct RunStart<'r> {
    /// The run's context: its data variant on the run's internal order, constraints, seed.
    pub ctx: &'r LearnContext<'r>,
    /// The run's root (internal index) for a learner that takes one.
    pub root: Option<usize>,
    /// Restart number within the run's (subset, resample, root): 0 is the plain start.
    pub restart: usize,
    /// The run's seed.
    pub seed: u64,
    /// The run's internal node order.
    pub internal: &'r Internal,
    /// The data variant's MWST mutual-information pair weights (in its own order),
    /// computed once per variant by the first run that needs them (`gs_mwst.rs`).
    pub weights: &'r OnceLock<Vec<f64>>,
    /// The data variant's scorer in its own order.
    pub outer: &'r Scorer<'r>,
}

impl RunStart<'_> {
    /// The seeded generator of the run's random start (restarts above 0).
    pub fn rng(&self) -> ChaCha8Rng {
        rng_from_seed(self.seed ^ 0x5EED)
    }

    /// How many random moves a perturbed start makes: half the nodes, at least 2.
    pub fn moves(&self) -> usize {
        self.ctx.n().div_ceil(2).max(2)
    }
}

/// A learner option that applies to some learners only. [`Opt::flag`] is its CLI spelling.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Opt {
    /// The root of a spanning tree or of an order (`learn --root`).
    Root,
    /// A K2 node order.
    Order,
    /// A learner's own random restarts (`learn --restarts`).
    Restarts,
    /// A start DAG.
    Start,
    /// A bound on the moves.
    MaxIter,
    /// Hill climbing without its covered-arc escape from local optima.
    NoEscape,
    /// Arc changes per restart.
    Perturb,
    /// The tabu list length.
    Tenure,
    /// Moves without improvement before tabu stops.
    MaxNoImprove,
    /// MWST pair weights.
    Weights,
    /// The significance level of independence tests.
    Alpha,
    /// The largest conditioning set.
    MaxCond,
    /// PC's collider orientation rule (standard, conservative, majority).
    Orient,
    /// Order-search beam width.
    Beam,
    /// Order-search look-ahead depth.
    Depth,
    /// GS+MWST's pruned-forest start.
    Forest,
    /// FGES's faithfulness heuristic.
    Faithful,
    /// GES without repeated phases.
    NoIterate,
    /// GES without the turning phase.
    NoTurning,
    /// A bound on GES operators.
    MaxSteps,
    /// BOSS's random initial orders.
    Starts,
    /// BOSS without its backward equivalence search.
    NoBes,
    /// The class node of a classifier.
    Target,
    /// Ensemble roots: one run per root (`ensemble --roots`).
    EnsembleRoots,
    /// Ensemble restarts: several runs from seeded random starts (`ensemble --restarts`
    /// above 1).
    EnsembleRestarts,
}

impl Opt {
    /// The option's CLI flag, without the dashes.
    pub fn flag(self) -> &'static str {
        match self {
            Opt::Root => "root",
            Opt::Order => "order",
            Opt::Restarts | Opt::EnsembleRestarts => "restarts",
            Opt::Start => "start",
            Opt::MaxIter => "max-iter",
            Opt::NoEscape => "no-escape",
            Opt::Perturb => "perturb",
            Opt::Tenure => "tenure",
            Opt::MaxNoImprove => "max-no-improve",
            Opt::Weights => "weights",
            Opt::Alpha => "alpha",
            Opt::MaxCond => "max-cond",
            Opt::Orient => "orient",
            Opt::Beam => "beam",
            Opt::Depth => "depth",
            Opt::Forest => "forest",
            Opt::Faithful => "faithful",
            Opt::NoIterate => "no-iterate",
            Opt::NoTurning => "no-turning",
            Opt::MaxSteps => "max-steps",
            Opt::Starts => "starts",
            Opt::NoBes => "no-bes",
            Opt::Target => "target",
            Opt::EnsembleRoots => "roots",
        }
    }

    /// Why the learners that do not accept the option refuse it, where that is not obvious.
    pub(crate) fn reason(self) -> &'static str {
        match self {
            Opt::EnsembleRoots => {
                "; the other learners take no root, so every root would be the same run"
            }
            Opt::EnsembleRestarts => {
                "; the other learners have no random start, so every restart would be the same run"
            }
            _ => "",
        }
    }
}
