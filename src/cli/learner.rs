//! The learner options that `learn` and `ensemble` share: the algorithm, its score, the
//! structural constraints and the per-learner parameters, flattened into both commands'
//! arguments so that they parse, default and fail the same way.

use bnlab::data::dataset::Dataset;
use bnlab::learn::mwst::MwstWeights;
use bnlab::learn::{Algo, Constraints};
use bnlab::score::ScoreKind;
use bnlab::{Error, Result};

use super::learn::parse_arcs;

/// Learner options shared by `learn` and `ensemble`.
#[derive(clap::Args, Debug)]
pub struct LearnerArgs {
    /// mwst | k2 | hc | tabu | gs-mwst | pc | exact | order-search | ges | nb | tan
    #[arg(long)]
    pub algo: String,
    /// Empty cells in the data: `error`, or `drop` (remove rows with an empty cell,
    /// reporting how many on stderr).
    #[arg(long, default_value = "error")]
    pub missing: String,
    /// The class node of a classifier learner (nb, tan; required there).
    #[arg(long)]
    pub target: Option<String>,
    /// bic | aic | k2 | bdeu[:ESS] | ll
    #[arg(long, default_value = "bic")]
    pub score: String,
    /// Maximum number of parents per node.
    #[arg(long)]
    pub max_parents: Option<usize>,
    /// Forbidden arcs, `A-B` (A -> B), comma separated.
    #[arg(long)]
    pub forbid: Option<String>,
    /// Required arcs, `A-B` (A -> B), comma separated.
    #[arg(long)]
    pub require: Option<String>,
    /// Arc changes per restart (tabu, gs-mwst; 0 = half the arcs of the best DAG).
    #[arg(long)]
    pub perturb: Option<usize>,
    /// Tabu list length: recently visited structures not revisited (tabu; default 10).
    #[arg(long)]
    pub tenure: Option<usize>,
    /// Moves without a new best score before tabu stops (tabu; default 10).
    #[arg(long)]
    pub max_no_improve: Option<usize>,
    /// Spanning-tree pair weights: `mi` (mutual information, Chow-Liu) or `score` (score
    /// gain of the arc) (mwst).
    #[arg(long)]
    pub weights: Option<String>,
    /// Significance level of the independence tests (pc; default 0.05).
    #[arg(long)]
    pub alpha: Option<f64>,
    /// Largest conditioning set tested (pc; default: no bound).
    #[arg(long)]
    pub max_cond: Option<usize>,
    /// Order prefixes kept at each level (order-search; default 5).
    #[arg(long)]
    pub beam: Option<usize>,
    /// Greedy look-ahead levels before pruning (order-search; default 0).
    #[arg(long)]
    pub depth: Option<usize>,
    /// Start greedy search from bnlab's pruned MWST forest (tree edges without score gain
    /// dropped, other trees rooted at a leaf) instead of the thesis's full tree (gs-mwst).
    #[arg(long)]
    pub forest: bool,
    /// FGES's faithfulness heuristic: only join pairs that are dependent on their own
    /// (ges; faster on large problems, not exact GES).
    #[arg(long)]
    pub faithful: bool,
    /// One forward and one backward phase only, instead of repeating the phases until a
    /// round changes nothing (ges).
    #[arg(long)]
    pub no_iterate: bool,
    /// No turning phase (reversals of single edges after the backward phase) (ges).
    /// With --no-iterate this is Chickering's GES.
    #[arg(long)]
    pub no_turning: bool,
    /// Largest number of GES operators applied (ges; default: no bound).
    #[arg(long)]
    pub max_steps: Option<usize>,
}

/// The error for an option given to a learner it does not apply to.
pub fn usage(flag: &str, algos: &str) -> Error {
    Error::invalid(format!("--{flag} applies to {algos} only"))
}

/// Fails when `given` and the learner `name` is not among `algos`.
pub fn only(given: bool, name: &str, flag: &str, algos: &[&str]) -> Result<()> {
    if given && !algos.contains(&name) {
        return Err(usage(flag, &algos.join(", ")));
    }
    Ok(())
}

impl LearnerArgs {
    /// Reads the discrete data under the --missing policy.
    pub fn read_data(
        &self,
        path: &std::path::Path,
        network: Option<&bnlab::network::BayesNet>,
    ) -> Result<Dataset> {
        bnlab::data::Missing::parse(&self.missing)?
            .read_discrete(path, network, |m| eprintln!("warning: {m}"))
    }

    /// The score.
    pub fn score_kind(&self) -> Result<ScoreKind> {
        ScoreKind::parse(&self.score)
    }

    /// The constraints, with arcs named in `data`.
    pub fn constraints(&self, data: &Dataset) -> Result<Constraints> {
        Ok(Constraints {
            forbidden: parse_arcs(self.forbid.as_deref().unwrap_or(""), data, "forbid")?,
            required: parse_arcs(self.require.as_deref().unwrap_or(""), data, "require")?,
            max_parents: self.max_parents,
        })
    }

    /// The learner with the shared per-learner options applied (each refused for the
    /// learners it does not apply to, and checked).
    pub fn algo(&self) -> Result<Algo> {
        let mut algo = Algo::from_name(&self.algo)?;
        let name = algo.name();
        only(
            self.perturb.is_some(),
            name,
            "perturb",
            &["tabu", "gs-mwst"],
        )?;
        only(self.tenure.is_some(), name, "tenure", &["tabu"])?;
        only(
            self.max_no_improve.is_some(),
            name,
            "max-no-improve",
            &["tabu"],
        )?;
        only(self.weights.is_some(), name, "weights", &["mwst"])?;
        only(self.alpha.is_some(), name, "alpha", &["pc"])?;
        only(self.max_cond.is_some(), name, "max-cond", &["pc"])?;
        only(self.beam.is_some(), name, "beam", &["order-search"])?;
        only(self.depth.is_some(), name, "depth", &["order-search"])?;
        only(self.forest, name, "forest", &["gs-mwst"])?;
        only(self.faithful, name, "faithful", &["ges"])?;
        only(self.no_iterate, name, "no-iterate", &["ges"])?;
        only(self.no_turning, name, "no-turning", &["ges"])?;
        only(self.max_steps.is_some(), name, "max-steps", &["ges"])?;
        only(self.target.is_some(), name, "target", &["nb", "tan"])?;
        if algo.class_target().is_some() {
            match &self.target {
                Some(t) => algo.set_class_target(t),
                None => return Err(Error::invalid(format!("--algo {name} needs --target NODE"))),
            }
        }
        let weights = self
            .weights
            .as_deref()
            .map(|w| match w {
                "mi" => Ok(MwstWeights::MutualInformation),
                "score" => Ok(MwstWeights::ScoreGain),
                _ => Err(Error::invalid(format!(
                    "--weights: '{w}' is not 'mi' or 'score'"
                ))),
            })
            .transpose()?;
        if let Some(x) = self.alpha {
            if !(x > 0.0 && x < 1.0) {
                return Err(Error::invalid(format!("--alpha {x} is not in (0, 1)")));
            }
        }
        if self.beam == Some(0) {
            return Err(Error::invalid("--beam must be at least 1"));
        }
        match &mut algo {
            Algo::Mwst(p) => p.weights = weights.unwrap_or(p.weights),
            Algo::GsMwst(p) => {
                p.perturb = self.perturb.unwrap_or(p.perturb);
                p.forest = self.forest;
            }
            Algo::Tabu(p) => {
                p.perturb = self.perturb.unwrap_or(p.perturb);
                p.tenure = self.tenure.unwrap_or(p.tenure);
                p.max_no_improve = self.max_no_improve.unwrap_or(p.max_no_improve);
            }
            Algo::Pc(p) => {
                p.alpha = self.alpha.unwrap_or(p.alpha);
                p.max_cond = self.max_cond.or(p.max_cond);
            }
            Algo::OrderSearch(p) => {
                p.beam = self.beam.unwrap_or(p.beam);
                p.depth = self.depth.unwrap_or(p.depth);
            }
            Algo::Ges(p) => {
                p.faithful = self.faithful;
                p.iterate &= !self.no_iterate;
                p.turning &= !self.no_turning;
                p.max_steps = self.max_steps.or(p.max_steps);
            }
            Algo::K2(_) | Algo::Hc(_) | Algo::Exact(_) | Algo::Nb(_) | Algo::Tan(_) => {}
        }
        Ok(algo)
    }
}

/// Pushes `--flag value` when the value is there.
pub fn push_opt<T: std::fmt::Display>(out: &mut Vec<String>, flag: &str, v: &Option<T>) {
    if let Some(v) = v {
        out.push(format!("--{flag}"));
        out.push(v.to_string());
    }
}

impl LearnerArgs {
    /// The options as command-line words, for job scripts (parsing them again gives the
    /// same value; a test checks every field).
    pub fn to_args(&self) -> Vec<String> {
        let mut out = vec![
            "--algo".to_string(),
            self.algo.clone(),
            "--score".into(),
            self.score.clone(),
        ];
        push_opt(&mut out, "max-parents", &self.max_parents);
        push_opt(&mut out, "forbid", &self.forbid);
        push_opt(&mut out, "require", &self.require);
        push_opt(&mut out, "perturb", &self.perturb);
        push_opt(&mut out, "tenure", &self.tenure);
        push_opt(&mut out, "max-no-improve", &self.max_no_improve);
        push_opt(&mut out, "weights", &self.weights);
        push_opt(&mut out, "alpha", &self.alpha);
        push_opt(&mut out, "max-cond", &self.max_cond);
        push_opt(&mut out, "beam", &self.beam);
        push_opt(&mut out, "depth", &self.depth);
        if self.forest {
            out.push("--forest".into());
        }
        out
    }
}
