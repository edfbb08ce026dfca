//! The run plan: what runs, on which nodes and data, with which seed.
//!
//! The plan is the cartesian product subsets × bootstrap resamples × roots × restarts, in
//! that nesting order (restarts innermost), each a [`RunSpec`]. The seed of run k depends
//! on the ensemble seed and k alone (SplitMix64), and the rows of bootstrap resample b on the
//! ensemble seed and b alone, so nothing depends on threads or scheduling.

use serde::{Deserialize, Serialize};

use crate::ensemble::decompose;
use crate::learn::order::name_order;
use crate::learn::{Algo, Checked, Constraints, Opt};
use crate::score::ScoreKind;
use crate::{Error, Result};

/// Which roots to try, for learners that take one (mwst, k2, gs-mwst).
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Roots {
    /// The learner's own default (one run).
    #[default]
    Default,
    /// Every node of the subset as root, as in the thesis.
    All,
    /// These nodes (names); in a subset, those it holds.
    List(Vec<String>),
}

impl Roots {
    /// Parses the command line's `--roots`: `all`, or a comma-separated list of node names
    /// (each checked against the data when the plan is expanded).
    pub fn parse(text: &str) -> Result<Roots> {
        if text.trim() == "all" {
            return Ok(Roots::All);
        }
        let names: Vec<String> = text.split(',').map(|s| s.trim().to_string()).collect();
        if names.iter().any(String::is_empty) {
            return Err(Error::param(
                "",
                "--roots",
                format!("'{text}'"),
                "`all` or a comma-separated list of node names",
            ));
        }
        Ok(Roots::List(names))
    }

    /// The command-line word that [`Roots::parse`] reads back as these roots (`None` for
    /// [`Roots::Default`], which is no `--roots` at all).
    pub fn to_arg(&self) -> Option<String> {
        match self {
            Roots::Default => None,
            Roots::All => Some("all".into()),
            Roots::List(l) => Some(l.join(",")),
        }
    }
}

/// Which node subsets to learn on.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Subsets {
    /// All nodes at once.
    #[default]
    All,
    /// Subsets of `size` nodes covering every pair (the decomposition approach).
    Cover {
        /// Nodes per subset.
        size: usize,
    },
    /// Subsets given by name, e.g. the thesis's Task+Actions, Task+Objects studies.
    Manual(Vec<Vec<String>>),
}

/// The default ensemble's learner (issue 25): what new sessions, the TUI's Learn pane of a
/// session without learning settings and `bnlab ensemble` without `--algo` run. Chosen by
/// the recovery goals recorded in benches/EXPERIMENTS.md (CAR's repeated data sets, ALARM's
/// true BIC); the thesis's GS+MWST stays selectable.
pub fn default_algo() -> Algo {
    Algo::Boss(Default::default())
}

/// Runs of the default ensemble: each run starts BOSS from its own seeded orders, so the
/// edge matrix shows how stable each arc is across the optima the runs reach.
pub const DEFAULT_RUNS: usize = 10;

/// The learning settings an ensemble runs and a session stores alike (issue 31 §3): the
/// learner, its score, and which runs (roots, restarts, bootstrap resamples, node subsets).
/// [`EnsembleSpec`] holds it with index-based constraints and the seed;
/// `session::model::Learning` holds it with name-based constraints and the edge-matrix
/// options. Its fields are written flat in both formats (a part header's `spec`, a session's
/// `learning`), in this order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSettings {
    /// The learner.
    pub algo: Algo,
    /// The score.
    pub score: ScoreKind,
    /// Roots to try.
    #[serde(default)]
    pub roots: Roots,
    /// Runs per (subset, resample, root); runs after the first start from a randomly
    /// perturbed initial structure (seeded), so they explore different optima.
    #[serde(default = "one")]
    pub restarts: usize,
    /// Number of bootstrap resamples (None: the data as is).
    #[serde(default)]
    pub bootstrap: Option<usize>,
    /// Node subsets.
    #[serde(default)]
    pub subsets: Subsets,
}

impl RunSettings {
    /// The default ensemble (issue 25): [`default_algo`] (BOSS) with [`DEFAULT_RUNS`] runs
    /// from seeded start orders, BIC, the roots and subsets left at their defaults.
    pub fn default_ensemble() -> RunSettings {
        RunSettings {
            algo: default_algo(),
            score: ScoreKind::Bic,
            roots: Roots::Default,
            restarts: DEFAULT_RUNS,
            bootstrap: None,
            subsets: Subsets::All,
        }
    }

    /// One run of `algo` with `score`: no roots, restarts, resamples or subsets.
    pub fn single(algo: Algo, score: ScoreKind) -> RunSettings {
        RunSettings {
            algo,
            score,
            roots: Roots::Default,
            restarts: 1,
            bootstrap: None,
            subsets: Subsets::All,
        }
    }

    /// Checks the settings that need no data ([`check_runs`]) and returns the checked
    /// learner.
    pub fn check(&self) -> Result<Checked<Algo>> {
        check_runs(&self.algo, &self.roots, self.restarts, self.bootstrap)
    }

    /// The same settings with the score resolved for `data` ([`ScoreKind::for_data`]: the
    /// conditional Gaussian kind when the data hold Gaussian nodes).
    pub fn for_data(&self, data: &crate::data::dataset::Dataset) -> Result<RunSettings> {
        Ok(RunSettings {
            score: self.score.for_data(data)?,
            ..self.clone()
        })
    }
}

/// Everything that defines an ensemble: the run settings, the constraints by node index and
/// the seed. Serialized flat (the fields of [`RunSettings`], then `constraints` and `seed`),
/// as part headers hold it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnsembleSpec {
    /// The learner, score and runs.
    #[serde(flatten)]
    pub runs: RunSettings,
    /// Forbidden / required arcs and max parents, by index into the data's nodes.
    #[serde(default)]
    pub constraints: Constraints,
    /// The ensemble seed.
    #[serde(default)]
    pub seed: u64,
}

fn one() -> usize {
    1
}

/// One run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunSpec {
    /// Position in the plan.
    pub index: usize,
    /// Index into [`RunPlan::subsets`].
    pub subset: usize,
    /// Bootstrap resample index, if resampling.
    pub resample: Option<usize>,
    /// Root (global node index), if the learner takes one.
    pub root: Option<usize>,
    /// Restart number within its (subset, resample, root): 0 = unperturbed.
    pub restart: usize,
    /// The run's seed.
    pub seed: u64,
}

/// The expanded plan.
#[derive(Debug, Clone, PartialEq)]
pub struct RunPlan {
    /// Node subsets (global indices, sorted).
    pub subsets: Vec<Vec<usize>>,
    /// Coverage count per pair when the subsets come from a cover.
    pub coverage: Option<Vec<Vec<usize>>>,
    /// The runs in order.
    pub runs: Vec<RunSpec>,
    /// The learner, checked once here ([`check_runs`]); the runs start it without checking
    /// again.
    pub algo: Checked<Algo>,
}

/// SplitMix64: a well-mixed 64-bit hash used to derive independent seeds.
pub fn splitmix64(mut x: u64) -> u64 {
    x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    x ^ (x >> 31)
}

/// Seed of run `index` of an ensemble with seed `seed`.
pub fn run_seed(seed: u64, index: usize) -> u64 {
    splitmix64(splitmix64(seed) ^ (index as u64).wrapping_mul(0xD6E8_FEB8_6659_FD93))
}

/// Seed of bootstrap resample `b`.
pub fn resample_seed(seed: u64, b: usize) -> u64 {
    splitmix64(run_seed(seed, b) ^ 0xB007_57A9)
}

/// Whether the learner takes an ensemble root ([`Opt::EnsembleRoots`]).
pub fn takes_root(algo: &Algo) -> bool {
    algo.accepts(Opt::EnsembleRoots)
}

/// Checks the run settings of an ensemble before planning: the learner's parameters
/// ([`Algo::check`]), at least 1 restart and 1 resample, roots only for a learner that
/// takes one and more than 1 restart only for a learner with random starts (otherwise the
/// runs would silently repeat one run).
pub fn check_runs(
    algo: &Algo,
    roots: &Roots,
    restarts: usize,
    bootstrap: Option<usize>,
) -> Result<Checked<Algo>> {
    let checked = algo.check()?;
    if restarts == 0 {
        return Err(Error::param("ensemble", "restarts", 0, "at least 1"));
    }
    if bootstrap == Some(0) {
        return Err(Error::param(
            "ensemble",
            "bootstrap",
            0,
            "at least 1 resample",
        ));
    }
    algo.refuse(Opt::EnsembleRoots, *roots != Roots::Default)?;
    algo.refuse(Opt::EnsembleRestarts, restarts > 1)?;
    Ok(checked)
}

impl EnsembleSpec {
    /// Expands the plan for data with these node names.
    #[expect(
        clippy::too_many_lines,
        reason = "not split yet (issue 31 §8): the expansion of roots, restarts, bootstrap and subsets into runs"
    )]
    pub fn plan(&self, names: &[String]) -> Result<RunPlan> {
        let n = names.len();
        let idx = |name: &String| -> Result<usize> {
            names
                .iter()
                .position(|x| x == name)
                .ok_or_else(|| Error::Unknown {
                    kind: "node",
                    name: name.clone(),
                    hint: Some(format!("nodes are: {}", names.join(", "))),
                })
        };
        let (subsets, coverage) = match &self.runs.subsets {
            Subsets::All => (vec![(0..n).collect::<Vec<_>>()], None),
            Subsets::Cover { size } => {
                // The cover is built over the nodes sorted by name and mapped back, so that
                // which nodes share a subset does not depend on the column order.
                let by_name = name_order(names);
                let c = decompose::cover(n, *size)?;
                let subsets: Vec<Vec<usize>> = c
                    .subsets
                    .iter()
                    .map(|s| {
                        let mut v: Vec<usize> = s.iter().map(|&k| by_name[k]).collect();
                        v.sort_unstable();
                        v
                    })
                    .collect();
                let mut coverage = vec![vec![0; n]; n];
                for (a, row) in c.coverage.iter().enumerate() {
                    for (b, &x) in row.iter().enumerate() {
                        coverage[by_name[a]][by_name[b]] = x;
                    }
                }
                (subsets, Some(coverage))
            }
            Subsets::Manual(lists) => {
                let mut out = Vec::new();
                for l in lists {
                    let mut s: Vec<usize> = l.iter().map(idx).collect::<Result<_>>()?;
                    s.sort_unstable();
                    s.dedup();
                    if s.len() < 2 {
                        return Err(Error::param(
                            "ensemble",
                            "subsets",
                            format!("{l:?}"),
                            "at least 2 nodes in every manual subset",
                        ));
                    }
                    out.push(s);
                }
                if out.is_empty() {
                    return Err(Error::param(
                        "ensemble",
                        "subsets",
                        "Manual([])",
                        "at least one manual subset",
                    ));
                }
                (out, None)
            }
        };
        let algo = self.runs.check()?;
        let root_list: Option<Vec<usize>> = match &self.runs.roots {
            Roots::List(l) => Some(l.iter().map(idx).collect::<Result<_>>()?),
            _ => None,
        };
        let per_subset_roots: Vec<Vec<Option<usize>>> = subsets
            .iter()
            .map(|s| self.roots_of(s, root_list.as_deref(), names))
            .collect();
        // Count the runs before building anything, and refuse a plan whose run list and
        // finished runs cannot fit in memory.
        let resample_count = self.runs.bootstrap.unwrap_or(1);
        let mut total: u128 = 0;
        let mut held: u128 = 0;
        for (s, roots) in subsets.iter().zip(&per_subset_roots) {
            let k = (resample_count as u128) * (roots.len() as u128) * (self.runs.restarts as u128);
            total += k;
            held += k * run_bytes(s.len());
        }
        if total > usize::MAX as u128 {
            return Err(Error::too_large(format!(
                "the plan has {total} runs, more than this machine can count"
            )));
        }
        crate::limits::check_memory(
            &format!("a plan of {total} runs (its run list and finished runs)"),
            held,
            1,
        )?;
        let mut runs = Vec::with_capacity(total as usize);
        let resamples: Vec<Option<usize>> = match self.runs.bootstrap {
            None => vec![None],
            Some(b) => (0..b).map(Some).collect(),
        };
        for (si, roots) in per_subset_roots.iter().enumerate() {
            for &resample in &resamples {
                for &root in roots {
                    for restart in 0..self.runs.restarts {
                        let index = runs.len();
                        runs.push(RunSpec {
                            index,
                            subset: si,
                            resample,
                            root,
                            restart,
                            seed: run_seed(self.seed, index),
                        });
                    }
                }
            }
        }
        Ok(RunPlan {
            subsets,
            coverage,
            runs,
            algo,
        })
    }

    /// The roots tried on subset `s`.
    fn roots_of(
        &self,
        s: &[usize],
        root_list: Option<&[usize]>,
        names: &[String],
    ) -> Vec<Option<usize>> {
        if !takes_root(&self.runs.algo) {
            return vec![None];
        }
        match (&self.runs.roots, root_list) {
            (Roots::Default, _) | (Roots::List(_), None) => vec![None],
            // Roots in name order, so that run k has the same root (and seed) in any column
            // order of the data.
            (Roots::All, _) => {
                let mut r: Vec<usize> = s.to_vec();
                r.sort_by(|&a, &b| names[a].cmp(&names[b]));
                r.into_iter().map(Some).collect()
            }
            (Roots::List(_), Some(l)) => {
                let r: Vec<Option<usize>> = l
                    .iter()
                    .filter(|v| s.contains(v))
                    .map(|&v| Some(v))
                    .collect();
                if r.is_empty() {
                    vec![None]
                } else {
                    r
                }
            }
        }
    }
}

/// Bytes one run of a plan holds, on a subset of `n` nodes: its [`RunSpec`], and its finished
/// outcome (packed arcs, [`crate::ensemble::RunDag`]: 4 bytes per arc, counted as 2 arcs per
/// node).
pub fn run_bytes(n: usize) -> u128 {
    let spec = std::mem::size_of::<RunSpec>() as u128;
    let outcome = std::mem::size_of::<crate::ensemble::Outcome>() as u128 + 8 * n as u128;
    spec + outcome
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::ErrorKind;

    #[test]
    fn roots_parse_and_print_back() {
        assert_eq!(Roots::parse("all").unwrap(), Roots::All);
        assert_eq!(
            Roots::parse("a, b-c").unwrap(),
            Roots::List(vec!["a".into(), "b-c".into()])
        );
        for bad in ["a,,b", "", " , "] {
            assert_eq!(
                Roots::parse(bad).unwrap_err().kind(),
                ErrorKind::BadParameter,
                "{bad:?}"
            );
        }
        for r in [Roots::All, Roots::List(vec!["x".into(), "y".into()])] {
            assert_eq!(Roots::parse(&r.to_arg().unwrap()).unwrap(), r);
        }
        assert_eq!(Roots::Default.to_arg(), None);
    }

    /// A part header holds the spec flat, with the fields in the order they had before the
    /// run settings became one type (issue 31 §3), so parts and their settings hash are
    /// byte-identical to those of earlier builds (this text is a header's `spec` written by
    /// the build before the change).
    #[test]
    fn an_ensemble_spec_is_written_flat_as_before() {
        let spec = EnsembleSpec {
            runs: RunSettings {
                algo: Algo::from_name("k2").unwrap(),
                score: ScoreKind::BDeu { ess: 2.0 },
                roots: Roots::List(vec!["HR".into(), "CO".into(), "LVFAILURE".into()]),
                restarts: 1,
                bootstrap: None,
                subsets: Subsets::All,
            },
            constraints: Constraints {
                forbidden: vec![(34, 35)],
                required: vec![],
                max_parents: Some(2),
            },
            seed: 1,
        };
        let old = r#"{"algo":{"K2":{"order":null,"root":null}},"score":{"BDeu":{"ess":2.0}},"roots":{"List":["HR","CO","LVFAILURE"]},"restarts":1,"bootstrap":null,"subsets":"All","constraints":{"forbidden":[[34,35]],"required":[],"max_parents":2},"seed":1}"#;
        assert_eq!(serde_json::to_string(&spec).unwrap(), old);
        assert_eq!(serde_json::from_str::<EnsembleSpec>(old).unwrap(), spec);
        // Unknown fields are still refused, at the top and in the run settings' part.
        let extra = old.replace("\"seed\":1", "\"seed\":1,\"sead\":2");
        assert!(serde_json::from_str::<EnsembleSpec>(&extra).is_err());
    }

    #[test]
    fn run_settings_check_what_the_plan_checks() {
        let hc = Algo::from_name("hc").unwrap();
        let mut r = RunSettings::single(hc, ScoreKind::Bic);
        assert!(r.check().is_ok());
        r.roots = Roots::All;
        assert_eq!(r.check().unwrap_err().kind(), ErrorKind::BadParameter);
        r.roots = Roots::Default;
        r.restarts = 0;
        assert_eq!(r.check().unwrap_err().kind(), ErrorKind::BadParameter);
        assert!(RunSettings::default_ensemble().check().is_ok());
    }
}
