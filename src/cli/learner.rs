//! The learner options that `learn` and `ensemble` share: the algorithm, its score, the
//! structural constraints and the per-learner parameters, flattened into both commands'
//! arguments so that they parse, default and fail the same way.

use bnlab::data::dataset::Dataset;
use bnlab::data::Missing;
use bnlab::learn::{Algo, Constraints, Opt, OptValue};
use bnlab::score::ScoreKind;
use bnlab::{Error, Result};

/// Parses `A-B,C-D` (or `A->B`) into arcs; a name may itself contain `-`: the split is the
/// first one whose two sides are both node names.
pub fn parse_arcs(spec: &str, data: &Dataset, flag: &str) -> Result<Vec<(usize, usize)>> {
    let mut arcs = Vec::new();
    for item in spec.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let arc = item
            .match_indices('-')
            .find_map(|(i, _)| {
                let a = item[..i].trim();
                let b = item[i + 1..].trim();
                let b = b.strip_prefix('>').unwrap_or(b).trim();
                Some((data.index_of(a)?, data.index_of(b)?))
            })
            .ok_or_else(|| {
                Error::bad_param(format!(
                    "--{flag}: '{item}' is not an arc A-B between two nodes of {}",
                    "the data"
                ))
            })?;
        arcs.push(arc);
    }
    Ok(arcs)
}

/// Reads the raw mixed CSV `path` under the `--missing` policy `missing` and prepares it
/// by the node specs in `spec` (`auto`: the default specs of the table) with `seed`, as
/// `discretize` does; the reading's and the preparation's warnings go to stderr. Shared by
/// `learn`, `ensemble`, `fit` and `evaluate` with `--spec`.
pub fn prepare_file(
    path: &std::path::Path,
    spec: &std::path::Path,
    missing: Missing,
    seed: u64,
) -> Result<bnlab::prep::Preparation> {
    // Under `--missing em` the empty cells are kept: each node is fitted on the rows that
    // have its columns, and the rows missing it are flagged (`Preparation::missing`).
    let em = missing == Missing::Em;
    let (table, dropped) = if em {
        (
            bnlab::data::mixed::MixedTable::read_allowing_missing(path)?,
            0,
        )
    } else {
        missing.read_table(path)?
    };
    if let Some(m) = bnlab::data::Missing::report(&path.display().to_string(), dropped) {
        eprintln!("warning: {m}");
    }
    let specs = if spec.as_os_str() == "auto" {
        bnlab::prep::spec::default_specs(&table)
    } else {
        bnlab::prep::read_specs(spec)?
    };
    let opts = bnlab::prep::pipeline::PrepOptions { missing_cells: em };
    let p = bnlab::prep::pipeline::prepare_with(&table, &specs, seed, opts)?;
    for w in &p.warnings {
        eprintln!("warning: {w}");
    }
    Ok(p)
}

/// `--algo`'s help from the learner registry: the names (and, for `--help`, one line per
/// learner).
fn algo_help(long: bool) -> String {
    let names = bnlab::learn::learner_names().join(" | ");
    let mut out = format!(
        "{names} (default boss; for `ensemble` the default ensemble, boss with --restarts 10)"
    );
    if long {
        for l in bnlab::learn::LEARNERS {
            out.push_str(&format!("\n  {:<13}{}", l.name(), l.help()));
        }
    }
    out
}

/// Learner options shared by `learn` and `ensemble`.
#[derive(clap::Args, Debug)]
pub struct LearnerArgs {
    /// The learner (default boss; for `ensemble` the default ensemble, boss with --restarts
    /// 10). The help lists the learner registry (`bnlab::learn::LEARNERS`).
    #[arg(long, help = algo_help(false), long_help = algo_help(true))]
    pub algo: Option<String>,
    /// Empty cells in the data: `error`, `drop` (remove rows with an empty cell,
    /// reporting how many on stderr) or `em` (keep them: structural EM; with --spec every
    /// node must be discrete or discretized).
    #[arg(long, default_value = "error", value_parser = Missing::parse)]
    pub missing: Missing,
    /// The class node of a classifier learner (nb, tan; required there).
    #[arg(long)]
    pub target: Option<String>,
    /// bic | aic | k2 | bdeu[:ESS] | ll (default bic); with Gaussian nodes (--spec) bic,
    /// aic and ll are the conditional Gaussian cg-bic, cg-aic and cg-ll
    #[arg(long, value_parser = ScoreKind::parse)]
    pub score: Option<ScoreKind>,
    /// Node specs (RON, the syntax of `discretize --spec` and of a session's `nodes`, or
    /// `auto`): the data are then a raw mixed CSV, prepared as `discretize` prepares it
    /// (seed --prep-seed), so Gaussian nodes (`model: Gaussian`) and discretized ones are
    /// learned from the command line as in a session.
    #[arg(long)]
    pub spec: Option<std::path::PathBuf>,
    /// Seed of the preparation's mixtures with --spec (as `discretize --seed`).
    #[arg(long, default_value_t = 1, requires = "spec")]
    pub prep_seed: u64,
    /// Allow arcs from Gaussian nodes into discrete ones (the conditional Gaussian score of
    /// Andrews et al. scores them). By default they are forbidden, as in bnlearn's and
    /// pyAgrum's CLG networks.
    #[arg(long)]
    pub gaussian_into_discrete: bool,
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
    /// How pc decides the unshielded triples x - z - y: `standard` (a collider iff z is not
    /// in the separating set the skeleton found), `majority` (the default: by the share of
    /// separating sets among the final neighbours that hold z; Colombo & Maathuis 2014) or
    /// `conservative` (only unanimous triples are decided; Ramsey et al. 2006).
    #[arg(long)]
    pub orient: Option<String>,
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
    /// Initial orders searched, the best result kept: the run's seeded order, then random
    /// orders from the seed (boss; default 3).
    #[arg(long)]
    pub starts: Option<usize>,
    /// No backward equivalence search after the order search: return the best order's
    /// DAG (boss).
    #[arg(long)]
    pub no_bes: bool,
    /// Plain greedy hill climbing, as bnlearn's `hc`: stop at the first local optimum of
    /// single-arc moves instead of leaving it by a covered arc's reversal and a move (hc).
    #[arg(long)]
    pub no_escape: bool,
}

impl LearnerArgs {
    /// The learner's name: `--algo`, else the default ensemble's learner
    /// ([`bnlab::ensemble::default_algo`]).
    pub fn algo_name(&self) -> String {
        self.algo
            .clone()
            .unwrap_or_else(|| bnlab::ensemble::default_algo().name().to_string())
    }

    /// Reads the data under the --missing policy: a discrete CSV, or with --spec a raw
    /// mixed CSV prepared by those node specs (its warnings on stderr).
    pub fn read_data(
        &self,
        path: &std::path::Path,
        network: Option<&bnlab::network::BayesNet>,
    ) -> Result<Dataset> {
        if let Some(spec) = &self.spec {
            return Ok(prepare_file(path, spec, self.missing, self.prep_seed)?.data);
        }
        self.missing
            .read_discrete(path, network.map(|n| n as _), |m| eprintln!("warning: {m}"))
    }

    /// Reads the data for `--missing em`, keeping the empty cells: a discrete CSV
    /// ([`bnlab::data::missing::Incomplete::read`]), or with --spec a raw mixed CSV prepared
    /// by the node specs with the rows missing a node flagged
    /// ([`bnlab::data::missing::Incomplete::from_flags`]; a Gaussian node is refused).
    pub fn read_incomplete(
        &self,
        path: &std::path::Path,
    ) -> Result<bnlab::data::missing::Incomplete> {
        match &self.spec {
            Some(spec) => {
                let p = prepare_file(path, spec, Missing::Em, self.prep_seed)?;
                bnlab::data::missing::Incomplete::from_flags(p.data, &p.missing)
            }
            None => bnlab::data::missing::Incomplete::read(path, None),
        }
    }

    /// The score given by --score (parsed by clap), or the default: `bic`, or `cg-bic` when
    /// --spec is given and keeps a node Gaussian (checked against the data by
    /// [`ScoreKind::check_data`] when they are read).
    pub fn score_kind(&self) -> Result<ScoreKind> {
        if let Some(s) = self.score {
            return Ok(s);
        }
        let gaussian = match &self.spec {
            Some(p) if p.as_os_str() != "auto" => {
                bnlab::prep::read_specs(p)?.iter().any(|s| s.is_gaussian())
            }
            _ => false,
        };
        Ok(if gaussian {
            ScoreKind::CgBic
        } else {
            ScoreKind::Bic
        })
    }

    /// The constraints, with arcs named in `data`.
    pub fn constraints(&self, data: &Dataset) -> Result<Constraints> {
        let mut c = Constraints {
            forbidden: parse_arcs(self.forbid.as_deref().unwrap_or(""), data, "forbid")?,
            required: parse_arcs(self.require.as_deref().unwrap_or(""), data, "require")?,
            max_parents: self.max_parents,
        };
        if !self.gaussian_into_discrete {
            c.forbid_gaussian_into_discrete(data);
        }
        Ok(c)
    }

    /// The learner with the shared per-learner options applied: each refused for the
    /// learners it does not apply to ([`Algo::refuse`]). It is not checked here: `learn`
    /// checks it once its own options (root, order, restarts) are set, and an ensemble's
    /// plan checks it ([`Algo::check`]).
    pub fn algo(&self) -> Result<Algo> {
        let mut algo = Algo::from_name(&self.algo_name())?;
        algo.set_options(&self.given())?;
        Ok(algo)
    }

    /// The shared per-learner options given, with their values, in the order they are
    /// refused ([`Algo::set_options`]).
    fn given(&self) -> Vec<(Opt, OptValue)> {
        let count = |o: Opt, v: Option<usize>| v.map(|c| (o, OptValue::Count(c)));
        let word = |o: Opt, v: &Option<String>| v.clone().map(|w| (o, OptValue::Word(w)));
        let on = |o: Opt, v: bool| v.then_some((o, OptValue::On));
        [
            count(Opt::Perturb, self.perturb),
            count(Opt::Tenure, self.tenure),
            count(Opt::MaxNoImprove, self.max_no_improve),
            word(Opt::Weights, &self.weights),
            self.alpha.map(|a| (Opt::Alpha, OptValue::Real(a))),
            count(Opt::MaxCond, self.max_cond),
            word(Opt::Orient, &self.orient),
            count(Opt::Beam, self.beam),
            count(Opt::Depth, self.depth),
            on(Opt::Forest, self.forest),
            on(Opt::Faithful, self.faithful),
            on(Opt::NoIterate, self.no_iterate),
            on(Opt::NoTurning, self.no_turning),
            count(Opt::MaxSteps, self.max_steps),
            count(Opt::Starts, self.starts),
            on(Opt::NoBes, self.no_bes),
            on(Opt::NoEscape, self.no_escape),
            word(Opt::Target, &self.target),
        ]
        .into_iter()
        .flatten()
        .collect()
    }

    /// A note for stderr when `--score` was given to a learner whose search does not use
    /// the score ([`Algo::searches_by_score`]): the score then changes only what is
    /// reported (and an ensemble's score weights), which the user should know.
    pub fn score_note(&self, algo: &Algo) -> Option<String> {
        let given = self.score?;
        if algo.searches_by_score() {
            return None;
        }
        Some(format!(
            "{} does not search by score: --score {given} changes only the reported score{}",
            algo.name(),
            algo.learner().score_note()
        ))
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
        let mut out = vec!["--algo".to_string(), self.algo_name()];
        push_opt(&mut out, "score", &self.score);
        push_opt(&mut out, "max-parents", &self.max_parents);
        push_opt(&mut out, "forbid", &self.forbid);
        push_opt(&mut out, "require", &self.require);
        push_opt(&mut out, "perturb", &self.perturb);
        push_opt(&mut out, "tenure", &self.tenure);
        push_opt(&mut out, "max-no-improve", &self.max_no_improve);
        push_opt(&mut out, "weights", &self.weights);
        push_opt(&mut out, "alpha", &self.alpha);
        push_opt(&mut out, "max-cond", &self.max_cond);
        push_opt(&mut out, "orient", &self.orient);
        push_opt(&mut out, "beam", &self.beam);
        push_opt(&mut out, "depth", &self.depth);
        push_opt(&mut out, "max-steps", &self.max_steps);
        push_opt(&mut out, "starts", &self.starts);
        push_opt(&mut out, "target", &self.target);
        out.extend(["--missing".to_string(), self.missing.name().to_string()]);
        if let Some(spec) = &self.spec {
            // A shard runs elsewhere: the spec file by its absolute path.
            let path = if spec.as_os_str() == "auto" {
                spec.clone()
            } else {
                std::path::absolute(spec).unwrap_or_else(|_| spec.clone())
            };
            out.extend([
                "--spec".to_string(),
                path.display().to_string(),
                "--prep-seed".to_string(),
                self.prep_seed.to_string(),
            ]);
        }
        for (flag, on) in [
            ("--forest", self.forest),
            ("--faithful", self.faithful),
            ("--no-iterate", self.no_iterate),
            ("--no-turning", self.no_turning),
            ("--no-bes", self.no_bes),
            ("--no-escape", self.no_escape),
            ("--gaussian-into-discrete", self.gaussian_into_discrete),
        ] {
            if on {
                out.push(flag.into());
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser, Debug)]
    struct Wrap {
        #[command(flatten)]
        l: LearnerArgs,
    }

    /// Every field set away from its default survives `to_args` and parsing back (a job
    /// script's shards must learn what the command line asked for).
    #[test]
    fn to_args_parses_back_to_the_same_options() {
        let full = [
            "x",
            "--algo",
            "ges",
            "--missing",
            "drop",
            "--target",
            "T",
            "--score",
            "bdeu:2",
            "--max-parents",
            "3",
            "--forbid",
            "A-B",
            "--require",
            "B-C",
            "--perturb",
            "2",
            "--tenure",
            "5",
            "--max-no-improve",
            "4",
            "--weights",
            "score",
            "--alpha",
            "0.01",
            "--max-cond",
            "2",
            "--orient",
            "conservative",
            "--beam",
            "3",
            "--depth",
            "1",
            "--forest",
            "--faithful",
            "--no-iterate",
            "--no-turning",
            "--max-steps",
            "7",
            "--starts",
            "3",
            "--no-bes",
            "--no-escape",
            "--spec",
            "/abs/spec.ron",
            "--prep-seed",
            "5",
            "--gaussian-into-discrete",
        ];
        let a = Wrap::try_parse_from(full).unwrap().l;
        // The list sets every field (a new one left out would show as None or false here).
        let shown = format!("{a:?}");
        assert!(
            !shown.contains(": None") && !shown.contains(": false"),
            "set every field in `full`: {shown}"
        );
        let words = a.to_args();
        let b = Wrap::try_parse_from(std::iter::once("x".to_string()).chain(words))
            .unwrap()
            .l;
        assert_eq!(format!("{a:?}"), format!("{b:?}"));
        // And the defaults stay defaults.
        let d = Wrap::try_parse_from(["x", "--algo", "hc"]).unwrap().l;
        let back = Wrap::try_parse_from(std::iter::once("x".to_string()).chain(d.to_args()))
            .unwrap()
            .l;
        assert_eq!(format!("{d:?}"), format!("{back:?}"));
    }
}
