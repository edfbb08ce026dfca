//! Thesis §3.2: recovering the mixed incinerator network through discretization.
//!
//! The generative model `data/incinerator/incinerator.ron` is sampled (N rows, several data
//! sets per N); its two continuous nodes E (2-dim) and Min (3-dim) are discretized with equal
//! width (Eqb1 2×2 / 2×2×2, Eqb2 2×3 / 3×3×2, Eqb3 3×3 / 3×3×3, Eqb4 1×4 / 1×4×4) or a GMM
//! (Gcomp, BIC-chosen among 1..6 components); each learner's DAG is compared with the true one.
//! The data-set loop is the parallel unit; learners inside a job run on one thread.

use std::time::Instant;

use rand::Rng;
use rayon::prelude::*;

use crate::data::dataset::Dataset;
use crate::ensemble::edge_matrix::RunArcs;
use crate::ensemble::DEFAULT_RUNS;
use crate::ensemble::{
    run_ensemble, threshold_dag, CacheMode, Counting, EdgeMatrix, EnsembleSpec, Presence, Roots,
    RunOptions, Weighting,
};
use crate::experiment::{
    dag_by_name, job_seed, percent, require_file, sample_table, Cell, Options, Report, Table,
};
use crate::learn::gs_mwst::GsMwstParams;
use crate::learn::hill_climb::HcParams;
use crate::learn::pc::{Colliders, PcParams};
use crate::learn::{Algo, Constraints, LearnContext};
use crate::network::bayesnet::BayesNet;
use crate::network::compare::compare;
use crate::network::dag::Dag;
use crate::network::generative::GenerativeModel;
use crate::network::sample::rng_from_seed;
use crate::prep::pipeline::prepare;
use crate::prep::spec::{Columns, Components, Discretize, NodeKind, NodeSpec};
use crate::score::{ScoreKind, Scorer};
use crate::{Error, Result};

/// How one continuous node is discretized.
#[derive(Debug, Clone, PartialEq)]
pub enum Method {
    /// Equal-width bins per dimension.
    Grid(Vec<usize>),
    /// A GMM with the number of components chosen by BIC among 1..=max.
    Gmm(usize),
    /// A GMM with exactly this many components.
    GmmFixed(usize),
    /// Equal-frequency (quantile) bins per dimension.
    Quantile(Vec<usize>),
}

impl Method {
    fn describe(&self) -> String {
        match self {
            Method::Grid(b) => b
                .iter()
                .map(|x| x.to_string())
                .collect::<Vec<_>>()
                .join("×"),
            Method::Gmm(m) => format!("GMM ≤{m}"),
            Method::GmmFixed(k) => format!("GMM {k}"),
            Method::Quantile(b) => format!(
                "quantile {}",
                b.iter()
                    .map(|x| x.to_string())
                    .collect::<Vec<_>>()
                    .join("×")
            ),
        }
    }

    fn discretize(&self) -> Discretize {
        match self {
            Method::Grid(b) => Discretize::EqualWidth { bins: b.clone() },
            Method::Gmm(m) => Discretize::Gmm {
                // The behaviour its recorded figures were measured with (BIC may choose 1).
                components: Components::Auto { min: 1, max: *m },
            },
            Method::GmmFixed(k) => Discretize::Gmm {
                components: Components::Fixed(*k),
            },
            Method::Quantile(b) => Discretize::EqualFrequency { bins: b.clone() },
        }
    }
}

/// A discretization of the incinerator's two continuous nodes.
#[derive(Debug, Clone, PartialEq)]
pub struct Discretization {
    /// The thesis's name (Eqb1 … Eqb4, Gcomp) or ours.
    pub name: String,
    /// Node E (2-dim).
    pub e: Method,
    /// Node Min (3-dim).
    pub min: Method,
    /// Soft factor of both nodes (`None`: hard).
    pub soft: Option<f64>,
}

impl Discretization {
    fn new(name: &str, e: Method, min: Method) -> Self {
        Discretization {
            name: name.into(),
            e,
            min,
            soft: None,
        }
    }

    /// The same discretization with soft factor `f`.
    pub fn soft(&self, f: f64) -> Self {
        Discretization {
            name: format!("{} soft {f}", self.name),
            soft: Some(f),
            ..self.clone()
        }
    }

    /// Node specs for the model's nodes, in model order.
    pub fn specs(&self, model: &GenerativeModel) -> Vec<NodeSpec> {
        model
            .names()
            .into_iter()
            .enumerate()
            .map(|(v, name)| {
                if !model.is_continuous(v) {
                    return NodeSpec::discrete(name);
                }
                let m = if name == "E" { &self.e } else { &self.min };
                NodeSpec {
                    name,
                    kind: NodeKind::Continuous {
                        columns: Columns::Auto,
                        reduce: None,
                        discretize: Some(m.discretize()),
                        soft: self.soft,
                        model: crate::prep::spec::Model::Discretized,
                    },
                }
            })
            .collect()
    }
}

/// The thesis's five discretizations.
pub fn thesis_discretizations() -> Vec<Discretization> {
    let g = |v: &[usize]| Method::Grid(v.to_vec());
    vec![
        Discretization::new("Eqb1", g(&[2, 2]), g(&[2, 2, 2])),
        Discretization::new("Eqb2", g(&[2, 3]), g(&[3, 3, 2])),
        Discretization::new("Eqb3", g(&[3, 3]), g(&[3, 3, 3])),
        Discretization::new("Eqb4", g(&[1, 4]), g(&[1, 4, 4])),
        Discretization::new("Gcomp", Method::Gmm(6), Method::Gmm(6)),
    ]
}

/// One learner configuration of the study.
#[derive(Debug, Clone, PartialEq)]
pub enum Case {
    /// PC (its DAG: the CPDAG extended), with its default collider rule (majority).
    Pc,
    /// PC with another collider rule (`--orient standard | conservative`).
    PcRule(Colliders),
    /// BOSS with its defaults.
    Boss,
    /// The default ensemble ([`crate::ensemble::default_algo`], [`DEFAULT_RUNS`] runs)
    /// thresholded at `threshold` with the undirected rule.
    DefaultEnsemble {
        /// Threshold.
        threshold: f64,
    },
    /// Greedy search (hill climbing from the empty graph to its first local optimum,
    /// `thesis_gs`) with the score cache.
    Gs,
    /// The same without the cache (`Scorer::with_cache(.., false)`): same DAG, other time.
    GsNoCache,
    /// MWST rooted at the first node.
    Mwst,
    /// GS+MWST with a random root (seeded per data set).
    GsMwstRandom,
    /// GS+MWST with the known root F, as in the thesis (the MWST over all nodes).
    GsMwstKnown,
    /// GS+MWST with the known root F from the pruned forest (`gs-mwst --forest`).
    GsMwstKnownForest,
    /// Greedy equivalence search.
    Ges,
    /// Tabu search.
    Tabu,
    /// Exact search (dynamic programming over subsets).
    Exact,
    /// The all-roots GS+MWST ensemble thresholded.
    Ensemble {
        /// Threshold.
        threshold: f64,
        /// Run weighting.
        weighting: Weighting,
        /// Arc counting.
        counting: Counting,
        /// What the threshold is compared with.
        presence: Presence,
    },
}

impl Case {
    /// The row label.
    pub fn label(&self) -> String {
        match self {
            Case::Pc => "PC".into(),
            Case::PcRule(c) => format!("PC --orient {}", c.name()),
            Case::Boss => "BOSS".into(),
            Case::DefaultEnsemble { threshold } => {
                format!("default ensemble (BOSS ×{DEFAULT_RUNS}) ≥{threshold}, undirected")
            }
            Case::Gs => "GS".into(),
            Case::GsNoCache => "GS (no cache)".into(),
            Case::Mwst => "MWST".into(),
            Case::GsMwstRandom => "GS+MWST random root".into(),
            Case::GsMwstKnown => "GS+MWST root F".into(),
            Case::GsMwstKnownForest => "GS+MWST --forest root F".into(),
            Case::Ges => "GES".into(),
            Case::Tabu => "tabu".into(),
            Case::Exact => "exact".into(),
            Case::Ensemble {
                threshold,
                weighting,
                counting,
                presence,
            } => {
                let mut s = format!("GS+MWST all roots ≥{threshold}");
                if *weighting == Weighting::Score {
                    s.push_str(", score-weighted");
                }
                if *counting == Counting::Equivalence {
                    s.push_str(", equivalence");
                }
                if *presence == Presence::Undirected {
                    s.push_str(", undirected");
                }
                s
            }
        }
    }

    /// The thesis's figure (% exact recovery averaged over N) for Eqb3 and Gcomp, where it
    /// gives one.
    pub fn thesis(&self, disc: &str) -> Option<f64> {
        match (self, disc) {
            (Case::GsMwstKnown, "Eqb3") => Some(75.0),
            (Case::GsMwstKnown, "Gcomp") => Some(50.0),
            (Case::Pc, "Eqb3" | "Gcomp") => Some(0.0),
            _ => None,
        }
    }

    /// The thesis's configurations plus tabu, exact and the thresholded ensembles.
    pub fn all() -> Vec<Case> {
        vec![
            Case::Pc,
            Case::PcRule(Colliders::Sepset),
            Case::PcRule(Colliders::Conservative),
            Case::Gs,
            Case::GsNoCache,
            Case::Mwst,
            Case::GsMwstRandom,
            Case::GsMwstKnown,
            Case::GsMwstKnownForest,
            Case::Tabu,
            Case::Ges,
            Case::Boss,
            Case::Exact,
            Case::ensemble(0.75),
            Case::ensemble_with(0.75, Presence::Undirected),
            Case::DefaultEnsemble { threshold: 0.75 },
        ]
    }

    /// The plain (uniform, DAG-counting) ensemble at threshold `t`.
    pub fn ensemble(t: f64) -> Case {
        Case::ensemble_with(t, Presence::Directed)
    }

    /// The uniform, DAG-counting ensemble at threshold `t` under the `presence` rule.
    pub fn ensemble_with(t: f64, presence: Presence) -> Case {
        Case::Ensemble {
            threshold: t,
            weighting: Weighting::Uniform,
            counting: Counting::Dag,
            presence,
        }
    }
}

/// Learns one DAG for `case` on `data` (BIC).
pub fn learn_case(data: &Dataset, case: &Case, seed: u64) -> Result<Dag> {
    let c = Constraints::default();
    let run = |algo: Algo, cache: bool| -> Result<Dag> {
        let scorer = Scorer::with_cache(data, ScoreKind::Bic, cache);
        let mut ctx = LearnContext::new(&scorer, &c)?;
        ctx.seed = seed;
        Ok(algo.learn(&ctx)?.dag)
    };
    let gs_mwst = |root: usize, forest: bool| {
        Algo::GsMwst(GsMwstParams {
            root: Some(root),
            forest,
            ..Default::default()
        })
    };
    match case {
        Case::Pc => run(Algo::Pc(Default::default()), true),
        Case::PcRule(c) => run(
            Algo::Pc(PcParams {
                colliders: *c,
                ..Default::default()
            }),
            true,
        ),
        Case::Boss => run(Algo::Boss(Default::default()), true),
        Case::DefaultEnsemble { threshold } => {
            let spec = EnsembleSpec {
                runs: crate::ensemble::RunSettings::default_ensemble(),
                constraints: Constraints::default(),
                seed,
            };
            let opts = RunOptions {
                threads: 1,
                cache: CacheMode::Shared,
            };
            let r = run_ensemble(data, &spec, &opts, None, None)?;
            let m = r.matrix(data.names().to_vec(), Weighting::Uniform, Counting::Dag)?;
            crate::experiment::threshold_with(&m, *threshold, Presence::Undirected)
        }
        Case::Gs => run(thesis_gs(), true),
        Case::GsNoCache => run(thesis_gs(), false),
        Case::Mwst => run(Algo::Mwst(Default::default()), true),
        Case::GsMwstRandom => {
            // A random node drawn in name order, so that the root does not depend on the
            // column order.
            let k = rng_from_seed(seed ^ 0x0000_005E_ED00_7007_u64).random_range(0..data.n());
            let root = crate::learn::order::name_order(data.names())[k];
            run(gs_mwst(root, false), true)
        }
        Case::GsMwstKnown => run(gs_mwst(data.require("F")?, false), true),
        Case::GsMwstKnownForest => run(gs_mwst(data.require("F")?, true), true),
        Case::Tabu => run(Algo::Tabu(Default::default()), true),
        Case::Ges => run(Algo::Ges(Default::default()), true),
        Case::Exact => run(Algo::Exact(Default::default()), true),
        Case::Ensemble {
            threshold,
            weighting,
            counting,
            presence,
        } => {
            let runs = all_roots_runs(data, 0)?;
            let m = EdgeMatrix::from_runs(
                data.names().to_vec(),
                &credit(&runs, *counting),
                *weighting,
            )?;
            crate::experiment::threshold_with(&m, *threshold, *presence)
        }
    }
}

/// The all-roots GS+MWST ensemble on `data`, thresholded at `t`.
pub fn all_roots(
    data: &Dataset,
    seed: u64,
    t: f64,
    weighting: Weighting,
    counting: Counting,
    threads: usize,
) -> Result<Dag> {
    let spec = EnsembleSpec {
        runs: crate::ensemble::RunSettings {
            roots: Roots::All,
            ..crate::ensemble::RunSettings::single(Algo::GsMwst(Default::default()), ScoreKind::Bic)
        },
        constraints: Constraints::default(),
        seed,
    };
    let opts = RunOptions {
        threads,
        cache: CacheMode::Shared,
    };
    let r = run_ensemble(data, &spec, &opts, None, None)?;
    let names = data.names().to_vec();
    let m = r.matrix(names.clone(), weighting, counting)?;
    Ok(threshold_dag(&m.share, t, &[], &[], &names)?.dag)
}

/// GS+MWST from every root on one thread with one shared score cache: the same runs as the
/// ensemble runner's all-roots plan (restart 0 of each root), without a nested thread pool
/// (a pool per data set inside the data-set loop would let rayon interleave data sets and
/// inflate the reported times).
pub fn all_roots_runs(data: &Dataset, seed: u64) -> Result<Vec<(Dag, f64)>> {
    // As the ensemble engine plans them: roots in name order, run k with the k-th run seed.
    let scorer = Scorer::new(data, ScoreKind::Bic);
    let c = Constraints::default();
    crate::learn::order::name_order(data.names())
        .into_iter()
        .enumerate()
        .map(|(k, root)| {
            let mut ctx = LearnContext::new(&scorer, &c)?;
            ctx.seed = crate::ensemble::plan::run_seed(seed, k);
            let r = Algo::GsMwst(GsMwstParams {
                root: Some(root),
                ..Default::default()
            })
            .learn(&ctx)?;
            Ok((r.dag, r.score))
        })
        .collect()
}

/// The runs' arc credits: whole arcs (`Counting::Dag`) or the CPDAG's reversible edges half
/// each way (`Counting::Equivalence`), one weight group.
pub fn credit(runs: &[(Dag, f64)], counting: Counting) -> Vec<RunArcs> {
    runs.iter()
        .map(|(dag, score)| {
            let subset: Vec<usize> = (0..dag.n()).collect();
            let mut arcs = RunArcs::from_dag(dag, &subset, 0, *score);
            if counting == Counting::Equivalence {
                let und = crate::network::cpdag::cpdag(dag).undirected_edges();
                arcs.credits = dag
                    .edges()
                    .into_iter()
                    .flat_map(|(a, b)| {
                        if und.contains(&(a.min(b), a.max(b))) {
                            vec![(a, b, 0.5), (b, a, 0.5)]
                        } else {
                            vec![(a, b, 1.0)]
                        }
                    })
                    .collect();
            }
            arcs
        })
        .collect()
}

/// One learned DAG compared with the truth.
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    /// Index into the study's discretizations.
    pub disc: usize,
    /// Index into the study's sizes.
    pub size: usize,
    /// Data set number within the size.
    pub rep: usize,
    /// Index into the discretization's cases.
    pub case: usize,
    /// Structural Hamming distance to the true DAG.
    pub shd: usize,
    /// Exactly the true DAG.
    pub exact: bool,
    /// Same CPDAG as the truth (Markov equivalent).
    pub cpdag_exact: bool,
    /// True arcs whose pair the learned DAG lacks (model indices).
    pub missing: Vec<(usize, usize)>,
    /// Learned arcs between nodes the truth does not join (model indices).
    pub extra: Vec<(usize, usize)>,
    /// True arcs the learned DAG has the other way (as in the truth, model indices).
    pub reversed: Vec<(usize, usize)>,
    /// BIC of the learned DAG minus BIC of the true DAG on the same data (positive: the
    /// data prefer the learned DAG).
    pub bic_gap: f64,
    /// Wall time of the learning (not reproducible).
    pub seconds: f64,
}

/// States of the continuous nodes in one prepared data set.
#[derive(Debug, Clone, PartialEq)]
pub struct States {
    /// Index into the discretizations.
    pub disc: usize,
    /// States of E.
    pub e: usize,
    /// States of Min.
    pub min: usize,
    /// States of E and Min that no row falls into.
    pub empty: usize,
}

/// A finished study.
#[derive(Debug, Clone)]
pub struct Study {
    /// The discretizations.
    pub discs: Vec<Discretization>,
    /// Cases per discretization.
    pub cases: Vec<Vec<Case>>,
    /// Rows per data set.
    pub sizes: Vec<usize>,
    /// Data sets per size.
    pub reps: usize,
    /// Every comparison, in (size, rep, disc, case) order.
    pub records: Vec<Record>,
    /// States per (data set, discretization).
    pub states: Vec<States>,
}

/// The model file and its truth.
pub fn load_model(o: &Options) -> Result<GenerativeModel> {
    let path = o.data("incinerator/incinerator.ron");
    require_file(&path)?;
    GenerativeModel::read(&path)
}

/// Runs the study: for every size and data set (in parallel), sample, discretize with each
/// discretization, shuffle the columns (data set `k` in the permutation of
/// [`Options::shuffled`] tag `k`, the same for every discretization) and learn with each of
/// its cases; every learned DAG is compared with the truth by node name. Data sets and
/// learner seeds derive from `o.seed`.
pub fn study(
    model: &GenerativeModel,
    discs: &[Discretization],
    cases: &[Vec<Case>],
    sizes: &[usize],
    reps: usize,
    o: &Options,
) -> Result<Study> {
    let seed = o.seed;
    let truth = model.true_dag();
    let model_names = model.names();
    let jobs: Vec<(usize, usize)> = (0..sizes.len())
        .flat_map(|s| (0..reps).map(move |r| (s, r)))
        .collect();
    type JobOut = (Vec<Record>, Vec<States>);
    let out: Vec<JobOut> = jobs
        .par_iter()
        .enumerate()
        .map(|(k, &(size, rep))| -> Result<JobOut> {
            let js = job_seed(seed, k);
            let sample = model.sample(sizes[size], js)?;
            let table = sample_table(&sample, "incinerator.csv")?;
            let mut recs = Vec::new();
            let mut states = Vec::new();
            for (d, disc) in discs.iter().enumerate() {
                let prep = prepare(&table, &disc.specs(model), js)?;
                let data = o.shuffled(&prep.data, k as u64);
                let bic = Scorer::new(&data, ScoreKind::Bic);
                let truth_bic = bic.total(&dag_by_name(&truth, &model_names, data.names())?);
                let (e, m) = (data.require("E")?, data.require("Min")?);
                let empty = prep
                    .reports
                    .iter()
                    .filter(|r| r.name == "E" || r.name == "Min")
                    .map(|r| r.empty_states.len())
                    .sum();
                states.push(States {
                    disc: d,
                    e: data.cardinality(e),
                    min: data.cardinality(m),
                    empty,
                });
                // One all-roots ensemble per prepared data set, shared by the matrix variants.
                let mut ens: Option<Vec<(Dag, f64)>> = None;
                for (c, case) in cases[d].iter().enumerate() {
                    let t0 = Instant::now();
                    let dag = match case {
                        Case::Ensemble {
                            threshold: t,
                            weighting,
                            counting,
                            presence,
                        } => {
                            let runs = match ens.take() {
                                Some(r) => r,
                                None => all_roots_runs(&data, 0)?,
                            };
                            let runs = ens.insert(runs);
                            let m = EdgeMatrix::from_runs(
                                data.names().to_vec(),
                                &credit(runs, *counting),
                                *weighting,
                            )?;
                            crate::experiment::threshold_with(&m, *t, *presence)?
                        }
                        _ => learn_case(&data, case, js)?,
                    };
                    let seconds = t0.elapsed().as_secs_f64();
                    let bic_gap = bic.total(&dag) - truth_bic;
                    let dag = dag_by_name(&dag, data.names(), &model_names)?;
                    let cmp = compare(&dag, &truth)?;
                    recs.push(Record {
                        disc: d,
                        size,
                        rep,
                        case: c,
                        shd: cmp.shd,
                        exact: cmp.exact,
                        cpdag_exact: cmp.cpdag_shd == 0,
                        missing: cmp.missing_arcs.clone(),
                        extra: cmp.extra_arcs.clone(),
                        reversed: cmp.reversed_arcs.clone(),
                        bic_gap,
                        seconds,
                    });
                }
            }
            Ok((recs, states))
        })
        .collect::<Result<_>>()?;
    let mut records = Vec::new();
    let mut states = Vec::new();
    for (r, s) in out {
        records.extend(r);
        states.extend(s);
    }
    Ok(Study {
        discs: discs.to_vec(),
        cases: cases.to_vec(),
        sizes: sizes.to_vec(),
        reps,
        records,
        states,
    })
}

impl Study {
    /// The records of (discretization, case, size or all sizes).
    pub fn select(&self, d: usize, c: usize, size: Option<usize>) -> Vec<&Record> {
        self.records
            .iter()
            .filter(|r| r.disc == d && r.case == c && size.is_none_or(|s| r.size == s))
            .collect()
    }

    /// % of runs with the exact DAG for (discretization, case, size or all sizes).
    pub fn exact_percent(&self, d: usize, c: usize, size: Option<usize>) -> f64 {
        let r = self.select(d, c, size);
        percent(r.iter().filter(|x| x.exact).count(), r.len())
    }

    /// Table: states per discretization (mean over data sets; GMMs vary).
    pub fn states_table(&self, id: &str) -> Table {
        let mut t = Table::new(
            id,
            "Incinerator: states of the discretized continuous nodes (mean over data sets)",
            &[
                "discretization",
                "E bins",
                "Min bins",
                "E states",
                "Min states",
                "empty states",
            ],
        );
        for (d, disc) in self.discs.iter().enumerate() {
            let s: Vec<&States> = self.states.iter().filter(|s| s.disc == d).collect();
            let mean = |f: &dyn Fn(&States) -> usize| {
                s.iter().map(|x| f(x) as f64).sum::<f64>() / s.len().max(1) as f64
            };
            let soft = disc
                .soft
                .map(|f| format!(" (soft {f})"))
                .unwrap_or_default();
            t.push(vec![
                disc.name.clone().into(),
                format!("{}{soft}", disc.e.describe()).into(),
                format!("{}{soft}", disc.min.describe()).into(),
                Cell::Num(mean(&|x| x.e), 1),
                Cell::Num(mean(&|x| x.min), 1),
                Cell::Num(mean(&|x| x.empty), 1),
            ]);
        }
        t
    }

    fn size_columns(&self, first: &[&str], last: &[&str]) -> Vec<String> {
        let mut cols: Vec<String> = first.iter().map(|s| s.to_string()).collect();
        cols.extend(self.sizes.iter().map(|n| format!("N={n}")));
        cols.extend(last.iter().map(|s| s.to_string()));
        cols
    }

    /// Table: % exact recovery by discretization × N for the case labelled `label`.
    pub fn by_discretization_table(&self, id: &str, label: &str) -> Table {
        let cols = self.size_columns(
            &["discretization"],
            &["all N", "% CPDAG exact", "mean SHD", "thesis"],
        );
        let mut t = Table::with_columns(
            id,
            format!("Incinerator (columns shuffled): % of data sets where {label} returns exactly the true DAG"),
            cols,
        );
        for (d, disc) in self.discs.iter().enumerate() {
            let Some(c) = self.cases[d].iter().position(|x| x.label() == label) else {
                continue;
            };
            let mut row: Vec<Cell> = vec![disc.name.clone().into()];
            for s in 0..self.sizes.len() {
                row.push(Cell::Num(self.exact_percent(d, c, Some(s)), 0));
            }
            row.push(Cell::Num(self.exact_percent(d, c, None), 0));
            let all = self.select(d, c, None);
            row.push(Cell::Num(
                percent(all.iter().filter(|r| r.cpdag_exact).count(), all.len()),
                0,
            ));
            row.push(Cell::Num(
                all.iter().map(|r| r.shd as f64).sum::<f64>() / all.len().max(1) as f64,
                2,
            ));
            row.push(
                self.cases[d][c]
                    .thesis(&disc.name)
                    .map_or(Cell::Missing, |x| Cell::Num(x, 0)),
            );
            t.push(row);
        }
        t
    }

    /// Table: % exact by algorithm × N for the discretizations with more than one case.
    pub fn by_algorithm_table(&self, id: &str) -> Table {
        let cols = self.size_columns(
            &["discretization", "learner"],
            &["all N", "% CPDAG exact", "mean SHD", "thesis", "ms/run"],
        );
        let mut t = Table::with_columns(
            id,
            "Incinerator (columns shuffled): % exact recovery of the true DAG by learner and N",
            cols,
        );
        for (d, disc) in self.discs.iter().enumerate() {
            if self.cases[d].len() < 3 {
                continue;
            }
            for (c, case) in self.cases[d].iter().enumerate() {
                let mut row: Vec<Cell> = vec![disc.name.clone().into(), case.label().into()];
                for s in 0..self.sizes.len() {
                    row.push(Cell::Num(self.exact_percent(d, c, Some(s)), 0));
                }
                let all = self.select(d, c, None);
                let n = all.len().max(1) as f64;
                row.push(Cell::Num(self.exact_percent(d, c, None), 0));
                row.push(Cell::Num(
                    percent(all.iter().filter(|r| r.cpdag_exact).count(), all.len()),
                    0,
                ));
                row.push(Cell::Num(
                    all.iter().map(|r| r.shd as f64).sum::<f64>() / n,
                    2,
                ));
                row.push(
                    case.thesis(&disc.name)
                        .map_or(Cell::Missing, |x| Cell::Num(x, 0)),
                );
                row.push(Cell::Num(
                    1000.0 * all.iter().map(|r| r.seconds).sum::<f64>() / n,
                    1,
                ));
                t.push(row);
            }
        }
        t.note("`ms/run` is wall time per learned DAG, each learner on a cold score cache of its own (machine load dependent, not reproducible; the ensemble variants share one ensemble, whose time is counted in the first); every other column is. `all N` is the % exact DAG over every N.");
        t
    }

    /// % of data sets with the true CPDAG for (discretization, case, size or all sizes).
    pub fn cpdag_percent(&self, d: usize, c: usize, size: Option<usize>) -> f64 {
        let r = self.select(d, c, size);
        percent(r.iter().filter(|x| x.cpdag_exact).count(), r.len())
    }

    /// Table: % CPDAG exact (Markov equivalent to the truth) by algorithm × N.
    pub fn cpdag_by_algorithm_table(&self, id: &str) -> Table {
        let cols = self.size_columns(&["discretization", "learner"], &["all N"]);
        let mut t = Table::with_columns(
            id,
            "Incinerator (columns shuffled): % of data sets where the learned DAG is Markov equivalent to the truth (CPDAG exact), by learner and N",
            cols,
        );
        for (d, disc) in self.discs.iter().enumerate() {
            if self.cases[d].len() < 3 {
                continue;
            }
            for (c, case) in self.cases[d].iter().enumerate() {
                let mut row: Vec<Cell> = vec![disc.name.clone().into(), case.label().into()];
                for s in 0..self.sizes.len() {
                    row.push(Cell::Num(self.cpdag_percent(d, c, Some(s)), 0));
                }
                row.push(Cell::Num(self.cpdag_percent(d, c, None), 0));
                t.push(row);
            }
        }
        t
    }

    /// Table: % of runs within k arcs (SHD ≤ k) of the truth, all N pooled.
    pub fn within_table(&self, id: &str) -> Table {
        let mut t = Table::new(
            id,
            "Incinerator (columns shuffled): % of runs within k arcs of the true DAG (SHD ≤ k), all N pooled",
            &[
                "discretization",
                "learner",
                "SHD=0",
                "≤1",
                "≤2",
                "≤3",
                "≤4",
                "≤5",
            ],
        );
        for (d, disc) in self.discs.iter().enumerate() {
            for (c, case) in self.cases[d].iter().enumerate() {
                let all = self.select(d, c, None);
                let mut row: Vec<Cell> = vec![disc.name.clone().into(), case.label().into()];
                for k in 0..=5 {
                    row.push(Cell::Num(
                        percent(all.iter().filter(|r| r.shd <= k).count(), all.len()),
                        0,
                    ));
                }
                t.push(row);
            }
        }
        t
    }
}

/// The conditional mutual information I(X; Y | Z) in nats of the discrete network `net`
/// (exact, by enumerating its joint distribution; meant for small networks such as the
/// incinerator's skeleton, 7 776 joint states).
pub fn network_cmi(net: &BayesNet, x: usize, y: usize, z: &[usize]) -> f64 {
    // Ordered maps: the sum below runs in a fixed order, so the value is bit-reproducible.
    use std::collections::BTreeMap as HashMap;
    let card = net.cardinalities();
    let n = card.len();
    let total: usize = card.iter().product();
    let mut state = vec![0usize; n];
    let key =
        |st: &[usize], vars: &[usize]| -> Vec<usize> { vars.iter().map(|&v| st[v]).collect() };
    let xz: Vec<usize> = std::iter::once(x).chain(z.iter().copied()).collect();
    let yz: Vec<usize> = std::iter::once(y).chain(z.iter().copied()).collect();
    let xyz: Vec<usize> = [x, y].into_iter().chain(z.iter().copied()).collect();
    type Marginal = HashMap<Vec<usize>, f64>;
    let (mut pz, mut pxz, mut pyz, mut pxyz) = (
        Marginal::new(),
        Marginal::new(),
        Marginal::new(),
        Marginal::new(),
    );
    for idx in 0..total {
        let mut r = idx;
        for v in (0..n).rev() {
            state[v] = r % card[v];
            r /= card[v];
        }
        let mut p = 1.0;
        for v in 0..n {
            let pa: Vec<usize> = net.cpts[v].parents.iter().map(|&u| state[u]).collect();
            p *= net.cpts[v].row(net.config_index(v, &pa), card[v])[state[v]];
        }
        *pz.entry(key(&state, z)).or_default() += p;
        *pxz.entry(key(&state, &xz)).or_default() += p;
        *pyz.entry(key(&state, &yz)).or_default() += p;
        *pxyz.entry(key(&state, &xyz)).or_default() += p;
    }
    pxyz.iter()
        .filter(|(_, &p)| p > 0.0)
        .map(|(k, &p)| {
            let (xs, ys, zs) = (k[0], k[1], &k[2..]);
            let kxz: Vec<usize> = std::iter::once(xs).chain(zs.iter().copied()).collect();
            let kyz: Vec<usize> = std::iter::once(ys).chain(zs.iter().copied()).collect();
            p * (p * pz[zs] / (pxz[&kxz] * pyz[&kyz])).ln()
        })
        .sum()
}

/// What adding the true arc `a → b` to b's other true parents is worth on `data` (model
/// order): the empirical conditional mutual information (the log-likelihood gain per row)
/// and the number of parameters the arc adds.
pub fn arc_gain(data: &Dataset, truth: &Dag, a: usize, b: usize) -> (f64, usize) {
    let others: Vec<usize> = truth
        .parents(b)
        .iter()
        .copied()
        .filter(|&p| p != a)
        .collect();
    let mut with = others.clone();
    with.push(a);
    with.sort_unstable();
    let ll = Scorer::new(data, ScoreKind::LogLik);
    let cmi = (ll.local(b, &with) - ll.local(b, &others)) / data.rows() as f64;
    let q: usize = others.iter().map(|&p| data.cardinality(p)).product();
    let k = (data.cardinality(b) - 1) * (data.cardinality(a) - 1) * q;
    (cmi, k)
}

/// The issue-13 analysis of the true arcs on the incinerator at `n` rows: for every true arc,
/// how often the learner `case` (by index into `st`'s Gcomp cases) misses it, its conditional
/// mutual information in the generative model (hidden component states) and after the Gcomp
/// discretization of a large sample, and the BIC penalty it has to beat at `n` rows.
pub fn weak_arcs_table(
    o: &Options,
    model: &GenerativeModel,
    st: &Study,
    gc: usize,
    case: usize,
    size: usize,
) -> Result<Table> {
    let n = st.sizes[size];
    let names = model.names();
    let truth = model.true_dag();
    let net = model.to_bayes_net();
    let big = if o.quick { 20_000 } else { 100_000 };
    let sample = model.sample(big, job_seed(o.seed ^ 0xB16, 0))?;
    let table = sample_table(&sample, "incinerator-large.csv")?;
    let prep = prepare(
        &table,
        &st.discs[gc].specs(model),
        job_seed(o.seed ^ 0xB16, 1),
    )?;
    let data = prep.data.aligned_to(&names)?;
    let recs = st.select(gc, case, Some(size));
    let mut t = Table::new(
        "weak_arcs",
        format!(
            "Incinerator, {} at N={n}: every true arc, how often {} misses it, and how strong it is",
            st.discs[gc].name,
            st.cases[gc][case].label()
        ),
        &[
            "arc",
            "% missed",
            "% reversed",
            "CMI in the model (nats)",
            "CMI after discretization (nats)",
            "parameters added",
            "BIC penalty per row",
            "expected BIC gain",
        ],
    );
    for (a, b) in truth.edges() {
        let others: Vec<usize> = truth
            .parents(b)
            .iter()
            .copied()
            .filter(|&p| p != a)
            .collect();
        let model_cmi = network_cmi(&net, a, b, &others);
        let (cmi, k) = arc_gain(&data, &truth, a, b);
        let pen = k as f64 * (n as f64).ln() / (2.0 * n as f64);
        let missed = recs.iter().filter(|r| r.missing.contains(&(a, b))).count();
        let reversed = recs.iter().filter(|r| r.reversed.contains(&(a, b))).count();
        t.push(vec![
            format!("{}→{}", names[a], names[b]).into(),
            Cell::Num(percent(missed, recs.len()), 0),
            Cell::Num(percent(reversed, recs.len()), 0),
            Cell::Num(model_cmi, 4),
            Cell::Num(cmi, 4),
            k.into(),
            Cell::Num(pen, 4),
            Cell::Num(n as f64 * (cmi - pen), 1),
        ]);
    }
    let mut extra: std::collections::BTreeMap<(usize, usize), usize> = Default::default();
    for r in &recs {
        for &(a, b) in &r.extra {
            *extra.entry((a.min(b), a.max(b))).or_default() += 1;
        }
    }
    t.note(format!(
        "CMI of a → b is I(a; b | b's other true parents): in the model with E and Min as their hidden components (exact), and estimated on one {big}-row sample discretized as {}. The BIC keeps the arc (when the rest of b's family is right) iff N · CMI exceeds N · penalty = parameters · ln N / 2; `expected BIC gain` = N · (CMI after discretization − penalty per row), in BIC units at N = {n}. `% reversed` counts the results that have the pair the other way (for a reversible edge of the true CPDAG that costs nothing in BIC). In {} of {} data sets the learned DAG's BIC is at least the true DAG's (mean learned − true: {:.1}): there the BIC optimum at this N is not the truth's class, and no search can fix that. Extra arcs in these runs: {}.",
        st.discs[gc].name,
        recs.iter().filter(|r| r.bic_gap >= -1e-6).count(),
        recs.len(),
        mean_gap(&recs),
        if extra.is_empty() {
            "none".to_string()
        } else {
            extra
                .iter()
                .map(|(&(a, b), k)| format!("{}–{} ({k} of {})", names[a], names[b], recs.len()))
                .collect::<Vec<_>>()
                .join(", ")
        }
    ));
    Ok(t)
}

/// Alternative discretizations of E and Min at one size, for the issue-13 question whether
/// a better discretization recovers the arcs the global BIC optimum misses; the last row
/// learns on the model's hidden component states themselves (an oracle discretization: no
/// discretization of E and Min can do better than knowing the components).
#[expect(
    clippy::too_many_lines,
    reason = "a linear recipe, one table row per alternative in the table's order, sharing one data set"
)]
pub fn discretization_alternatives(
    o: &Options,
    model: &GenerativeModel,
    size: usize,
    reps: usize,
) -> Result<Table> {
    let g = |v: &[usize]| Method::Quantile(v.to_vec());
    let discs = vec![
        Discretization::new("Gcomp", Method::Gmm(6), Method::Gmm(6)),
        Discretization::new("GMM 3", Method::GmmFixed(3), Method::GmmFixed(3)),
        Discretization::new("GMM ≤10", Method::Gmm(10), Method::Gmm(10)),
        Discretization::new("quantile 2", g(&[2, 2]), g(&[2, 2, 2])),
        Discretization::new("quantile 3×1", g(&[3, 1]), g(&[3, 1, 1])),
    ];
    let cases = vec![Case::Exact, Case::Pc, Case::Tabu, Case::Ges, Case::Boss];
    let all: Vec<Vec<Case>> = discs.iter().map(|_| cases.clone()).collect();
    let st = study(model, &discs, &all, &[size], reps, o)?;
    let truth = model.true_dag();
    let names = model.names();
    let mut cols = vec!["discretization".to_string(), "E / Min states".to_string()];
    for c in &cases {
        cols.push(format!("{} % CPDAG exact", c.label()));
    }
    cols.push("exact % DAG exact".into());
    cols.push("exact mean SHD".into());
    cols.push("exact BIC − true BIC".into());
    cols.push("exact's errors (data sets)".into());
    let mut t = Table::with_columns(
        "discretization_alternatives",
        format!("Incinerator, N={size} (columns shuffled): other discretizations of E and Min, and the hidden components themselves"),
        cols,
    );
    let missed_text = |recs: &[&Record]| -> String {
        let mut m: std::collections::BTreeMap<(u8, usize, usize), usize> = Default::default();
        for r in recs {
            for &(a, b) in &r.missing {
                *m.entry((0, a, b)).or_default() += 1;
            }
            for &(a, b) in &r.extra {
                *m.entry((1, a, b)).or_default() += 1;
            }
            for &(a, b) in &r.reversed {
                *m.entry((2, a, b)).or_default() += 1;
            }
        }
        if m.is_empty() {
            return "–".into();
        }
        m.iter()
            .map(|(&(kind, a, b), k)| match kind {
                0 => format!("missing {}→{} ({k})", names[a], names[b]),
                1 => format!("extra {}→{} ({k})", names[a], names[b]),
                _ => format!("reversed {}→{} ({k})", names[a], names[b]),
            })
            .collect::<Vec<_>>()
            .join(", ")
    };
    for (d, disc) in discs.iter().enumerate() {
        let s: Vec<&States> = st.states.iter().filter(|s| s.disc == d).collect();
        let mean = |f: &dyn Fn(&States) -> usize| {
            s.iter().map(|x| f(x) as f64).sum::<f64>() / s.len().max(1) as f64
        };
        let mut row: Vec<Cell> = vec![
            disc.name.clone().into(),
            format!("{:.1} / {:.1}", mean(&|x| x.e), mean(&|x| x.min)).into(),
        ];
        for c in 0..cases.len() {
            row.push(Cell::Num(st.cpdag_percent(d, c, None), 0));
        }
        let ex = st.select(d, 0, None);
        row.push(Cell::Num(st.exact_percent(d, 0, None), 0));
        row.push(Cell::Num(mean_shd(&ex), 2));
        row.push(Cell::Num(mean_gap(&ex), 1));
        row.push(missed_text(&ex).into());
        t.push(row);
    }
    // The oracle: the hidden states of E and Min (same data sets: job k of the study).
    let recs: Vec<Vec<Record>> = (0..reps)
        .into_par_iter()
        .map(|k| -> Result<Vec<Record>> {
            let js = job_seed(o.seed, k);
            let (_, states) = model.sample_with_states(size, js)?;
            let data = o.shuffled(&states, k as u64);
            cases
                .iter()
                .enumerate()
                .map(|(c, case)| {
                    let dag = learn_case(&data, case, js)?;
                    let bic = Scorer::new(&data, ScoreKind::Bic);
                    let bic_gap =
                        bic.total(&dag) - bic.total(&dag_by_name(&truth, &names, data.names())?);
                    let dag = dag_by_name(&dag, data.names(), &names)?;
                    let cmp = compare(&dag, &truth)?;
                    Ok(Record {
                        disc: 0,
                        size: 0,
                        rep: k,
                        case: c,
                        shd: cmp.shd,
                        exact: cmp.exact,
                        cpdag_exact: cmp.cpdag_shd == 0,
                        missing: cmp.missing_arcs.clone(),
                        extra: cmp.extra_arcs.clone(),
                        reversed: cmp.reversed_arcs.clone(),
                        bic_gap,
                        seconds: 0.0,
                    })
                })
                .collect()
        })
        .collect::<Result<_>>()?;
    let flat: Vec<&Record> = recs.iter().flatten().collect();
    let of = |c: usize| -> Vec<&Record> { flat.iter().copied().filter(|r| r.case == c).collect() };
    let mut row: Vec<Cell> = vec!["hidden components (oracle)".into(), "3.0 / 3.0".into()];
    for c in 0..cases.len() {
        let r = of(c);
        row.push(Cell::Num(
            percent(r.iter().filter(|x| x.cpdag_exact).count(), r.len()),
            0,
        ));
    }
    let ex = of(0);
    row.push(Cell::Num(
        percent(ex.iter().filter(|x| x.exact).count(), ex.len()),
        0,
    ));
    row.push(Cell::Num(mean_shd(&ex), 2));
    row.push(Cell::Num(mean_gap(&ex), 1));
    row.push(missed_text(&ex).into());
    t.push(row);
    t.note(format!(
        "{reps} data sets of {size} rows (the study's first {reps} data sets when N = {size} is its first size), each discretized every way. `GMM 3`: exactly the model's three components; `quantile 2`: 2 bins per dimension (E 4, Min 8 states); `quantile 3×1`: 3 bins on the first dimension only (3 states each). `hidden components (oracle)`: E and Min replaced by the component each row was drawn from, which no discretization can beat."
    ));
    Ok(t)
}

/// Node specs that keep E and Min as (2- and 3-dim) Gaussian nodes, the other nodes discrete.
pub fn gaussian_specs(model: &GenerativeModel) -> Vec<NodeSpec> {
    model
        .names()
        .into_iter()
        .enumerate()
        .map(|(v, name)| {
            if model.is_continuous(v) {
                NodeSpec::gaussian(name, Columns::Auto)
            } else {
                NodeSpec::discrete(name)
            }
        })
        .collect()
}

/// The learners of the conditional Gaussian rows: BOSS, GES and exact, each without and with
/// the CLG restriction (no Gaussian parent of a discrete node).
pub fn cg_cases() -> Vec<(Case, bool)> {
    [Case::Boss, Case::Ges, Case::Exact]
        .into_iter()
        .flat_map(|c| [(c.clone(), false), (c, true)])
        .collect()
}

/// One DAG learned with the CG BIC on a data set with Gaussian nodes, with or without the
/// CLG restriction.
pub fn learn_cg(data: &Dataset, case: &Case, clg: bool, seed: u64) -> Result<Dag> {
    let mut c = Constraints::default();
    if clg {
        c.forbid_gaussian_into_discrete(data);
    }
    let scorer = Scorer::new(data, ScoreKind::CgBic);
    let mut ctx = LearnContext::new(&scorer, &c)?;
    ctx.seed = seed;
    let algo = match case {
        Case::Boss => Algo::Boss(Default::default()),
        Case::Ges => Algo::Ges(Default::default()),
        Case::Exact => Algo::Exact(Default::default()),
        other => {
            return Err(crate::Error::bad_param(format!(
                "{} is not a CG learner of the experiment",
                other.label()
            )))
        }
    };
    Ok(algo.learn(&ctx)?.dag)
}

/// Issue 26: E and Min kept as Gaussian nodes and learned with the CG BIC on the study's
/// first `reps` data sets of `size` rows (job `k` of the study when `size` is its first
/// size: the same samples and column orders as the discretized rows), by the learners of
/// [`cg_cases`]. Data set `r` is the study's job `first_job + r` (seed and column order), so
/// with `first_job` = the size's index × reps the samples are the discretized rows' own. The
/// records' `bic_gap` is the CG BIC of the learned DAG minus the true DAG's; `disc` is 0 and
/// `case` indexes [`cg_cases`].
pub fn cg_study(
    o: &Options,
    model: &GenerativeModel,
    size: usize,
    reps: usize,
    first_job: usize,
) -> Result<Vec<Record>> {
    let truth = model.true_dag();
    let names = model.names();
    let specs = gaussian_specs(model);
    let cases = cg_cases();
    let out: Vec<Vec<Record>> = (0..reps)
        .into_par_iter()
        .map(|r| -> Result<Vec<Record>> {
            let k = first_job + r;
            let js = job_seed(o.seed, k);
            let sample = model.sample(size, js)?;
            let table = sample_table(&sample, "incinerator.csv")?;
            let prep = prepare(&table, &specs, js)?;
            let data = o.shuffled(&prep.data, k as u64);
            let cg = Scorer::new(&data, ScoreKind::CgBic);
            let truth_score = cg.total(&dag_by_name(&truth, &names, data.names())?);
            cases
                .iter()
                .enumerate()
                .map(|(c, (case, clg))| {
                    let t0 = Instant::now();
                    let dag = learn_cg(&data, case, *clg, js)?;
                    let seconds = t0.elapsed().as_secs_f64();
                    let bic_gap = cg.total(&dag) - truth_score;
                    let dag = dag_by_name(&dag, data.names(), &names)?;
                    let cmp = compare(&dag, &truth)?;
                    Ok(Record {
                        disc: 0,
                        size: 0,
                        rep: r,
                        case: c,
                        shd: cmp.shd,
                        exact: cmp.exact,
                        cpdag_exact: cmp.cpdag_shd == 0,
                        missing: cmp.missing_arcs.clone(),
                        extra: cmp.extra_arcs.clone(),
                        reversed: cmp.reversed_arcs.clone(),
                        bic_gap,
                        seconds,
                    })
                })
                .collect()
        })
        .collect::<Result<_>>()?;
    Ok(out.into_iter().flatten().collect())
}

/// The table of [`cg_study`]'s records, with the discretized Gcomp rows of the same data sets
/// (`gcomp`: the study's Gcomp records at this size, by case label) for comparison.
pub fn cg_table(
    model: &GenerativeModel,
    recs: &[Record],
    gcomp: &[(String, Vec<&Record>)],
    size: usize,
    reps: usize,
) -> Table {
    let names = model.names();
    let mut t = Table::new(
        "gaussian_cg",
        format!("Incinerator, N={size} (columns shuffled): E and Min kept as Gaussian nodes, CG BIC, next to the Gcomp discretization (BIC)"),
        &[
            "E and Min",
            "learner",
            "CLG restriction",
            "% CPDAG exact",
            "% DAG exact",
            "mean SHD",
            "score of learned − true (mean)",
            "data sets learned ≥ true",
            "most frequent errors",
            "ms/run",
        ],
    );
    let row = |t: &mut Table, what: &str, label: String, clg: Cell, r: &[&Record]| {
        let n = r.len();
        t.push(vec![
            what.into(),
            label.into(),
            clg,
            Cell::Num(percent(r.iter().filter(|x| x.cpdag_exact).count(), n), 0),
            Cell::Num(percent(r.iter().filter(|x| x.exact).count(), n), 0),
            Cell::Num(mean_shd(r), 2),
            Cell::Num(mean_gap(r), 1),
            format!("{} of {n}", r.iter().filter(|x| x.bic_gap >= -1e-6).count()).into(),
            frequent_errors(r, &names, 3).into(),
            Cell::Num(
                1000.0 * r.iter().map(|x| x.seconds).sum::<f64>() / n.max(1) as f64,
                1,
            ),
        ]);
    };
    for (c, (case, clg)) in cg_cases().iter().enumerate() {
        let r: Vec<&Record> = recs.iter().filter(|x| x.case == c).collect();
        row(
            &mut t,
            "Gaussian (CG BIC)",
            case.label(),
            crate::experiment::yes_no(*clg),
            &r,
        );
    }
    for (label, r) in gcomp {
        row(&mut t, "Gcomp (BIC)", label.clone(), "–".into(), r);
    }
    let _ = reps;
    t
}

/// Whether the CG-BIC optimum approaches the true class as N grows: unrestricted exact with
/// the CG BIC on `reps` fresh data sets per size (seeds and column orders of their own), and
/// the score gap learned − true per row. A gap per row that stays put as N grows means the
/// optimum converges to another class: the CG model of the family is misspecified.
/// Also returns the % CPDAG exact at the largest size.
pub fn cg_large_n(
    o: &Options,
    model: &GenerativeModel,
    sizes: &[usize],
    reps: usize,
) -> Result<(Table, f64)> {
    let truth = model.true_dag();
    let names = model.names();
    let specs = gaussian_specs(model);
    let jobs: Vec<(usize, usize)> = (0..sizes.len())
        .flat_map(|s| (0..reps).map(move |r| (s, r)))
        .collect();
    let recs: Vec<(usize, Record)> = jobs
        .par_iter()
        .enumerate()
        .map(|(k, &(s, r))| -> Result<(usize, Record)> {
            let js = job_seed(o.seed ^ 0x00C6_1A26, k);
            let sample = model.sample(sizes[s], js)?;
            let table = sample_table(&sample, "incinerator.csv")?;
            let prep = prepare(&table, &specs, js)?;
            let data = o.shuffled(&prep.data, 0x26_0000 + k as u64);
            let cg = Scorer::new(&data, ScoreKind::CgBic);
            let truth_score = cg.total(&dag_by_name(&truth, &names, data.names())?);
            let dag = learn_cg(&data, &Case::Exact, false, js)?;
            let bic_gap = cg.total(&dag) - truth_score;
            let cmp = compare(&dag_by_name(&dag, data.names(), &names)?, &truth)?;
            Ok((
                s,
                Record {
                    disc: 0,
                    size: s,
                    rep: r,
                    case: 0,
                    shd: cmp.shd,
                    exact: cmp.exact,
                    cpdag_exact: cmp.cpdag_shd == 0,
                    missing: cmp.missing_arcs.clone(),
                    extra: cmp.extra_arcs.clone(),
                    reversed: cmp.reversed_arcs.clone(),
                    bic_gap,
                    seconds: 0.0,
                },
            ))
        })
        .collect::<Result<_>>()?;
    let mut t = Table::new(
        "gaussian_cg_large_n",
        "Incinerator, E and Min Gaussian: the CG-BIC optimum (unrestricted exact) as N grows",
        &[
            "N",
            "data sets",
            "% CPDAG exact",
            "mean SHD",
            "CG BIC learned − true (mean)",
            "per row",
            "most frequent errors",
        ],
    );
    for (s, &n) in sizes.iter().enumerate() {
        let r: Vec<&Record> = recs.iter().filter(|x| x.0 == s).map(|x| &x.1).collect();
        let gap = mean_gap(&r);
        t.push(vec![
            n.into(),
            r.len().into(),
            Cell::Num(
                percent(r.iter().filter(|x| x.cpdag_exact).count(), r.len()),
                0,
            ),
            Cell::Num(mean_shd(&r), 2),
            Cell::Num(gap, 1),
            Cell::Num(gap / n as f64, 4),
            frequent_errors(&r, &names, 3).into(),
        ]);
    }
    t.note("Fresh data sets (seeds of their own, not the study's). When the truth is in the model family, a consistent score's optimum is the true class from some N on (gap ≤ 0); a positive gap that persists as N grows means the CG BIC prefers another structure in the limit.");
    let last: Vec<&Record> = recs
        .iter()
        .filter(|x| x.0 + 1 == sizes.len())
        .map(|x| &x.1)
        .collect();
    let cp = percent(last.iter().filter(|x| x.cpdag_exact).count(), last.len());
    Ok((t, cp))
}

/// The note of the CG table and the issue-26 goal sentence, from [`cg_study`]'s records.
/// `big` and `big_cp`: the largest size of [`cg_large_n`] and its % CPDAG exact.
pub fn cg_findings(
    model: &GenerativeModel,
    recs: &[Record],
    reps: usize,
    big: usize,
    big_cp: f64,
) -> (String, String) {
    let names = model.names();
    let truth = model.true_dag();
    let cases = cg_cases();
    let of = |c: usize| -> Vec<&Record> { recs.iter().filter(|x| x.case == c).collect() };
    let cp = |c: usize| {
        let r = of(c);
        percent(r.iter().filter(|x| x.cpdag_exact).count(), r.len())
    };
    let best = (0..cases.len()).map(cp).fold(f64::NEG_INFINITY, f64::max);
    let ties: Vec<String> = (0..cases.len())
        .filter(|&c| cp(c) == best)
        .map(|c| {
            format!(
                "{}{}",
                cases[c].0.label(),
                if cases[c].1 {
                    " with the CLG restriction"
                } else {
                    ""
                }
            )
        })
        .collect();
    let into_discrete: Vec<(usize, usize)> = truth
        .edges()
        .into_iter()
        .filter(|&(a, b)| model.is_continuous(a) && !model.is_continuous(b))
        .collect();
    #[expect(
        clippy::expect_used,
        reason = "cg_cases lists exact without the CLG restriction"
    )]
    let exact = cases
        .iter()
        .position(|(c, clg)| *c == Case::Exact && !clg)
        .expect("listed");
    let ex = of(exact);
    let above = ex.iter().filter(|x| x.bic_gap > 1e-6).count();
    let note = format!(
        "{reps} data sets of 5000 rows, the same samples and column orders as the discretized rows of this size. Gaussian rows: E (2 dims) and Min (3 dims) kept as Gaussian nodes (`NodeSpec::gaussian`), the other nodes discrete, every learner on the CG BIC (`ScoreKind::CgBic`) on a cold cache; `CLG restriction`: arcs from a Gaussian into a discrete node forbidden (`Constraints::forbid_gaussian_into_discrete`, the CLI's default). Gcomp rows: the discretized study's BOSS, GES and exact on the same data sets (BIC). `score of learned − true`: the learned DAG's score minus the true DAG's on the same data (CG BIC for the Gaussian rows, BIC for Gcomp; positive: the data prefer the learned DAG), `data sets learned ≥ true` counts where it is ≥ 0. The true DAG has {} arc(s) from a Gaussian into a discrete node ({}), which the CLG restriction forbids, so no restricted learner can return the true CPDAG. Unrestricted exact (the CG-BIC optimum) scores strictly above the true DAG in {above} of {} data sets.",
        into_discrete.len(),
        crate::experiment::arc_list(&names, &into_discrete),
        ex.len(),
    );
    let goal = format!(
        "Goal (issue 26): on the incinerator at N = 5 000 with E and Min as Gaussian nodes, the best learner is CPDAG-exact in at least 90 % of the data sets: best {best:.0} % ({}) — {} (the discretized BIC optimum, Gcomp exact: table gaussian_cg).",
        ties.join(", "),
        if best >= 90.0 { "met" } else { "not met" },
    );
    let goal = if best >= 90.0 {
        goal
    } else {
        format!(
            "{goal} Why: the true DAG is not the CG-BIC optimum, because the generating model is not conditional linear Gaussian. In the model E | F, W and Min | W are Gaussian mixtures (three components, their weights set by the parents), and D and Mout depend on the hidden component of E and Min, not linearly on their values; a CG family fits one Gaussian per configuration of the discrete parents (and, for a discrete child with Gaussian parents, Gaussians of the parents given the child), so every family of the true DAG that involves E or Min is misspecified, and the CG BIC prefers structures that approximate the mixtures better (table gaussian_cg's errors, the same in every data set). Unrestricted exact (the global CG-BIC optimum) scores above the true DAG in {above} of {} data sets, so no search can return the truth there; at N = {big} the optimum is still CPDAG-exact in only {big_cp:.0} % of the data sets (table gaussian_cg_large_n). With the CLG restriction the true class ({}) is forbidden outright. The discretized rows do better because the GMM discretization recovers the hidden components; table discretization_alternatives's oracle row shows what knowing them gives.",
            ex.len(),
            crate::experiment::arc_list(&names, &into_discrete),
        )
    };
    (note, goal)
}

/// Sizes and repetitions of a run.
pub fn plan(o: &Options) -> (Vec<usize>, usize) {
    if o.quick {
        (vec![2_000, 5_000], 2)
    } else {
        (vec![5_000, 10_000, 20_000, 50_000], 10)
    }
}

/// Runs the experiment.
/// The positions of the learners in [`Case::all`] that the notes name.
struct Learners {
    full: Vec<Case>,
    known: usize,
    exact: usize,
    pc: usize,
}

impl Learners {
    fn new() -> Result<Self> {
        let full = Case::all();
        let pos = |c: &Case| {
            full.iter()
                .position(|x| x == c)
                .ok_or_else(|| Error::unknown("incinerator case", c.label()))
        };
        let (known, exact, pc) = (
            pos(&Case::GsMwstKnown)?,
            pos(&Case::Exact)?,
            pos(&Case::Pc)?,
        );
        Ok(Learners {
            full,
            known,
            exact,
            pc,
        })
    }

    /// The position of `c` in [`Case::all`].
    fn pos(&self, c: &Case) -> Result<usize> {
        self.full
            .iter()
            .position(|x| x == c)
            .ok_or_else(|| Error::unknown("incinerator case", c.label()))
    }
}

/// The discretizations Eqb3 and Gcomp in [`thesis_discretizations`]' order.
const E3: usize = 2;
/// See [`E3`].
const GC: usize = 4;

/// The notes comparing the study with the thesis, and on the reversible edges.
fn thesis_notes(model: &GenerativeModel, st: &Study, l: &Learners) -> Vec<String> {
    let (known, pc) = (l.known, l.pc);
    let (e3, gc) = (E3, GC);
    let names = model.names();
    let und = crate::network::cpdag::cpdag(&model.true_dag()).undirected_edges();
    let und_names = und
        .iter()
        .map(|&(a, b)| format!("{}–{}", names[a], names[b]))
        .collect::<Vec<_>>()
        .join(", ");
    vec![
        format!(
            "Thesis comparison: GS+MWST with the known root F recovered the exact DAG in 75 % of the runs on Eqb3 and 50 % on Gcomp; bnlab (the thesis's method, full MWST): {:.0} % and {:.0} % (CPDAG exact {:.0} % and {:.0} %, mean SHD {:.2} and {:.2}). PC never recovered it in the thesis; bnlab's PC: {:.0} % (Eqb3) and {:.0} % (Gcomp) exact DAG, {:.0} % and {:.0} % CPDAG.",
            st.exact_percent(e3, known, None),
            st.exact_percent(gc, known, None),
            st.cpdag_percent(e3, known, None),
            st.cpdag_percent(gc, known, None),
            mean_shd(&st.select(e3, known, None)),
            mean_shd(&st.select(gc, known, None)),
            st.exact_percent(e3, pc, None),
            st.exact_percent(gc, pc, None),
            st.cpdag_percent(e3, pc, None),
            st.cpdag_percent(gc, pc, None),
        ),
        format!("The true DAG has {} reversible edge(s) ({}: the true CPDAG leaves them undirected), which BIC cannot orient: a score-based learner returns the exact DAG only when its search happens to orient them as in the truth (with shuffled columns and seeded tie order, about half the time per edge). `% CPDAG exact` counts Markov-equivalent results and is the fairer measure of what the data can tell.", und.len(), und_names),
    ]
}

/// The tables and notes of Gcomp at N = 5 000 (`s5`: its size's index): the issue-13 goal,
/// tables weak_arcs and discretization_alternatives, and E and Min as Gaussian nodes (issue
/// 26).
fn gcomp_5000(
    o: &Options,
    model: &GenerativeModel,
    st: &Study,
    l: &Learners,
    reps: usize,
    s5: usize,
) -> Result<(Vec<Table>, Vec<String>)> {
    let (known, exact, gc) = (l.known, l.exact, GC);
    let pos = |c: &Case| l.pos(c);
    let mut tables = Vec::new();
    let mut notes = Vec::new();
    let best = (0..st.cases[gc].len())
        .map(|c| st.cpdag_percent(gc, c, Some(s5)))
        .fold(f64::NEG_INFINITY, f64::max);
    let ties: Vec<String> = (0..st.cases[gc].len())
        .filter(|&c| st.cpdag_percent(gc, c, Some(s5)) == best)
        .map(|c| st.cases[gc][c].label())
        .collect();
    let ex5 = st.cpdag_percent(gc, exact, Some(s5));
    notes.push(format!(
        "Goal (issue 13): on Gcomp at N = 5 000 the best method is CPDAG-exact in at least 90 % of the data sets: best {best:.0} % ({}) — {}. GS+MWST with the known root F: {:.0} % exact DAG, {:.0} % CPDAG exact at N = 5 000 (thesis: 75 % exact DAG on Eqb3, averaged over N). The global BIC optimum (exact): {ex5:.0} % CPDAG exact{}.",
        ties.join(", "),
        if best >= 90.0 { "met" } else { "not met" },
        st.exact_percent(gc, known, Some(s5)),
        st.cpdag_percent(gc, known, Some(s5)),
        if ex5 < 90.0 { "; table weak_arcs shows which true arcs it misses and how weak they are, table discretization_alternatives whether another discretization of E and Min (or the hidden components themselves) recovers them" } else { "" },
    ));
    tables.push(weak_arcs_table(o, model, st, gc, exact, s5)?);
    tables.push(discretization_alternatives(o, model, 5_000, reps)?);
    // Issue 26: E and Min as Gaussian nodes on the same data sets.
    let cg = cg_study(o, model, 5_000, reps, s5 * reps)?;
    let gcomp: Vec<(String, Vec<&Record>)> = [Case::Boss, Case::Ges, Case::Exact]
        .iter()
        .map(|c| Ok((c.label(), st.select(gc, pos(c)?, Some(s5)))))
        .collect::<Result<_>>()?;
    let mut t = cg_table(model, &cg, &gcomp, 5_000, reps);
    let big = if o.quick {
        vec![5_000, 20_000]
    } else {
        vec![5_000, 50_000]
    };
    let (large, large_cp) = cg_large_n(o, model, &big, if o.quick { 1 } else { 3 })?;
    let (note, goal) = cg_findings(model, &cg, reps, big[big.len() - 1], large_cp);
    t.note(note);
    tables.push(t);
    tables.push(large);
    notes.push(goal);
    Ok((tables, notes))
}

/// Issue 25: no method may lose accuracy as N grows without an explanation. For every
/// learner whose Gcomp CPDAG rate is lower at the largest N than at the smallest, its most
/// frequent errors at the largest N, from the records (`None` with one size).
fn accuracy_and_n_note(
    model: &GenerativeModel,
    st: &Study,
    sizes: &[usize],
    reps: usize,
) -> Option<String> {
    if sizes.len() < 2 {
        return None;
    }
    let gc = GC;
    let names = model.names();
    let (first, last) = (0, sizes.len() - 1);
    let mut drops = Vec::new();
    let mut all_w_mout = true;
    let pos = |x: &str| names.iter().position(|n| n == x);
    let w_mout = pos("W").zip(pos("Mout")).map(|(p, q)| (p.min(q), p.max(q)));
    for c in 0..st.cases[gc].len() {
        let (a, b) = (
            st.cpdag_percent(gc, c, Some(first)),
            st.cpdag_percent(gc, c, Some(last)),
        );
        if b < a {
            let recs = st.select(gc, c, Some(last));
            let with = recs
                .iter()
                .filter(|r| {
                    r.extra
                        .iter()
                        .any(|&(x, y)| Some((x.min(y), x.max(y))) == w_mout)
                })
                .count();
            all_w_mout &= 2 * with > recs.len();
            drops.push(format!(
                "{} {a:.0} % → {b:.0} % ({})",
                st.cases[gc][c].label(),
                frequent_errors(&recs, &names, 2)
            ));
        }
    }
    Some(if drops.is_empty() {
        format!(
            "Accuracy and N (issue 25): no learner's Gcomp CPDAG rate is lower at N = {} than at N = {}.",
            sizes[last], sizes[first]
        )
    } else {
        format!(
            "Accuracy and N (issue 25): learners whose Gcomp CPDAG rate is lower at N = {} than at N = {}, with their most frequent errors there (data sets of {reps}): {}.{}",
            sizes[last],
            sizes[first],
            drops.join("; "),
            if all_w_mout {
                " Each of them adds the edge W–Mout in most data sets at the largest N: that is the Gcomp discretization's, not the learner's: the mixture states of Min agree with its hidden component in about 90 % of the rows, so W and Mout stay dependent given the discretized Min, and the tests (and, at larger N still, the BIC) detect it (benches/PC_INCINERATOR.md)."
            } else {
                " Not every one of them is explained by the extra edge W–Mout of the Gcomp discretization (benches/PC_INCINERATOR.md); the errors above are what is known."
            }
        )
    })
}

/// Runs the experiment: the study's tables, then those of Gcomp at N = 5 000, and the notes.
pub fn run(o: &Options) -> Result<Report> {
    let model = load_model(o)?;
    let discs = thesis_discretizations();
    let cases: Vec<Vec<Case>> = discs
        .iter()
        .map(|d| {
            if d.name == "Eqb3" || d.name == "Gcomp" {
                Case::all()
            } else {
                vec![Case::GsMwstKnown, Case::GsMwstKnownForest]
            }
        })
        .collect();
    let (sizes, reps) = plan(o);
    let st = study(&model, &discs, &cases, &sizes, reps, o)?;
    let mut tables = vec![
        st.states_table("states"),
        st.by_discretization_table("exact_by_discretization", &Case::GsMwstKnown.label()),
        st.by_discretization_table(
            "exact_by_discretization_forest",
            &Case::GsMwstKnownForest.label(),
        ),
        st.by_algorithm_table("exact_by_algorithm"),
        st.cpdag_by_algorithm_table("cpdag_by_algorithm"),
        st.within_table("within_k"),
    ];
    let l = Learners::new()?;
    let mut notes = thesis_notes(&model, &st, &l);
    if let Some(s5) = sizes.iter().position(|&n| n == 5_000) {
        let (t, n) = gcomp_5000(o, &model, &st, &l, reps, s5)?;
        tables.extend(t);
        notes.extend(n);
    }
    notes.extend(accuracy_and_n_note(&model, &st, &sizes, reps));
    Ok(Report {
        name: "incinerator".into(),
        title: "Incinerator (thesis §3.2): discretization and learner vs exact recovery".into(),
        settings: vec![
            format!("model data/incinerator/incinerator.ron, N = {sizes:?}, {reps} data sets per N, seed {}", o.seed),
            o.columns_setting(),
            "score BIC; GMM components chosen by BIC among 1..6; discretizers fitted on each data set; every learner on a cold score cache of its own".into(),
            format!("mode: {}", if o.quick { "quick" } else { "full" }),
        ],
        tables,
        notes,
        seconds: 0.0,
    })
}

/// The `k` most frequent errors (missing, extra or reversed arcs) of `recs`, with the number of
/// records that have each, ties by kind and arc.
fn frequent_errors(recs: &[&Record], names: &[String], k: usize) -> String {
    let mut m: std::collections::BTreeMap<(u8, usize, usize), usize> = Default::default();
    for r in recs {
        for (kind, arcs) in [(0u8, &r.missing), (1, &r.extra), (2, &r.reversed)] {
            for &(a, b) in arcs {
                *m.entry((kind, a, b)).or_default() += 1;
            }
        }
    }
    let mut v: Vec<((u8, usize, usize), usize)> = m.into_iter().collect();
    v.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
    if v.is_empty() {
        return "no arc error: a wrong orientation of the reversible edges".into();
    }
    v.iter()
        .take(k)
        .map(|&((kind, a, b), n)| {
            let what = ["missing", "extra", "reversed"][kind as usize];
            format!("{what} {}→{} in {n}", names[a], names[b])
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// Mean BIC gap (learned − true) of records.
pub fn mean_gap(r: &[&Record]) -> f64 {
    r.iter().map(|x| x.bic_gap).sum::<f64>() / r.len().max(1) as f64
}

/// Mean SHD of records.
pub fn mean_shd(r: &[&Record]) -> f64 {
    r.iter().map(|x| x.shd as f64).sum::<f64>() / r.len().max(1) as f64
}

/// The thesis's GS: greedy hill climbing from the empty graph that stops at the first
/// local optimum (no covered-reversal escape, as BNT's and bnlearn's), like GS+MWST's climb.
fn thesis_gs() -> Algo {
    Algo::Hc(HcParams {
        escape: false,
        ..Default::default()
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::network::bif::parse_bif;

    /// A → B → C with P(A) = (½, ½), B a noisy copy of A (flip 0.1), C an exact copy of B.
    fn chain() -> BayesNet {
        parse_bif(
            "chain.bif",
            "network n {}
variable A { type discrete [ 2 ] { a0, a1 }; }
variable B { type discrete [ 2 ] { b0, b1 }; }
variable C { type discrete [ 2 ] { c0, c1 }; }
probability ( A ) { table 0.5, 0.5; }
probability ( B | A ) { (a0) 0.9, 0.1; (a1) 0.1, 0.9; }
probability ( C | B ) { (b0) 1.0, 0.0; (b1) 0.0, 1.0; }
",
        )
        .unwrap()
    }

    #[test]
    fn network_cmi_matches_hand_values() {
        let net = chain();
        // I(B; C) = H(C) = ln 2 (C copies B, B uniform).
        assert!((network_cmi(&net, 1, 2, &[]) - 2f64.ln()).abs() < 1e-12);
        // I(A; B) = ln 2 − H(0.1) in nats.
        let h = -(0.1f64 * 0.1f64.ln() + 0.9 * 0.9f64.ln());
        assert!((network_cmi(&net, 0, 1, &[]) - (2f64.ln() - h)).abs() < 1e-12);
        // A ⟂ C | B.
        assert!(network_cmi(&net, 0, 2, &[1]).abs() < 1e-12);
        // Symmetric.
        assert!((network_cmi(&net, 2, 0, &[]) - network_cmi(&net, 0, 2, &[])).abs() < 1e-12);
    }

    #[test]
    fn arc_gain_is_the_empirical_mutual_information() {
        // Two rows per (a, b) cell pattern: a = b on 3 of 4 rows.
        let names = vec!["A".to_string(), "B".to_string()];
        let st = vec![
            vec!["0".to_string(), "1".to_string()],
            vec!["0".to_string(), "1".to_string()],
        ];
        let data = Dataset::from_codes(
            names,
            st,
            vec![
                crate::data::dataset::Codes::from_indices(&[0, 0, 1, 1], 2),
                crate::data::dataset::Codes::from_indices(&[0, 1, 1, 1], 2),
            ],
        )
        .unwrap();
        let mut truth = Dag::new(2);
        truth.try_add_edge(0, 1).unwrap();
        let (cmi, k) = arc_gain(&data, &truth, 0, 1);
        // I(A; B) with p(a) = (½, ½), p(b) = (¼, ¾), p(a, b) = (¼, ¼, 0, ½).
        let want = 0.25 * (0.25f64 / (0.5 * 0.25)).ln()
            + 0.25 * (0.25f64 / (0.5 * 0.75)).ln()
            + 0.5 * (0.5f64 / (0.5 * 0.75)).ln();
        assert!((cmi - want).abs() < 1e-12, "{cmi} vs {want}");
        assert_eq!(k, 1);
    }
}
