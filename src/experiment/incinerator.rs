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
use crate::ensemble::{
    run_ensemble, threshold_dag, CacheMode, Counting, EdgeMatrix, EnsembleSpec, Presence, Roots,
    RunOptions, Subsets, Weighting,
};
use crate::experiment::{
    job_seed, percent, require_file, sample_table, Cell, Options, Report, Table,
};
use crate::learn::gs_mwst::GsMwstParams;
use crate::learn::{Algo, Constraints, LearnContext};
use crate::network::compare::compare;
use crate::network::dag::Dag;
use crate::network::generative::GenerativeModel;
use crate::network::sample::rng_from_seed;
use crate::prep::pipeline::prepare;
use crate::prep::spec::{Columns, Components, Discretize, NodeKind, NodeSpec};
use crate::score::{ScoreKind, Scorer};
use crate::Result;

/// How one continuous node is discretized.
#[derive(Debug, Clone, PartialEq)]
pub enum Method {
    /// Equal-width bins per dimension.
    Grid(Vec<usize>),
    /// A GMM with the number of components chosen by BIC among 1..=max.
    Gmm(usize),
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
        }
    }

    fn discretize(&self) -> Discretize {
        match self {
            Method::Grid(b) => Discretize::EqualWidth { bins: b.clone() },
            Method::Gmm(m) => Discretize::Gmm {
                components: Components::Auto { max: *m },
            },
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
                        discretize: m.discretize(),
                        soft: self.soft,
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
    /// PC (its DAG: the CPDAG extended).
    Pc,
    /// Greedy search (hill climbing from the empty graph) with the score cache.
    Gs,
    /// The same without the cache (`Scorer::with_cache(.., false)`): same DAG, other time.
    GsNoCache,
    /// MWST rooted at the first node.
    Mwst,
    /// GS+MWST with a random root (seeded per data set).
    GsMwstRandom,
    /// GS+MWST with the known root F (the first node), as in the thesis.
    GsMwstKnown,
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
            Case::Gs => "GS".into(),
            Case::GsNoCache => "GS (no cache)".into(),
            Case::Mwst => "MWST".into(),
            Case::GsMwstRandom => "GS+MWST random root".into(),
            Case::GsMwstKnown => "GS+MWST root F".into(),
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
            Case::Gs,
            Case::GsNoCache,
            Case::Mwst,
            Case::GsMwstRandom,
            Case::GsMwstKnown,
            Case::Tabu,
            Case::Exact,
            Case::ensemble(0.75),
            Case::ensemble_with(0.75, Presence::Undirected),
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
        let mut ctx = LearnContext::new(&scorer, &c);
        ctx.seed = seed;
        Ok(algo.learn(&ctx)?.dag)
    };
    let gs_mwst = |root: usize| {
        Algo::GsMwst(GsMwstParams {
            root: Some(root),
            ..Default::default()
        })
    };
    match case {
        Case::Pc => run(Algo::Pc(Default::default()), true),
        Case::Gs => run(Algo::Hc(Default::default()), true),
        Case::GsNoCache => run(Algo::Hc(Default::default()), false),
        Case::Mwst => run(Algo::Mwst(Default::default()), true),
        Case::GsMwstRandom => {
            let root = rng_from_seed(seed ^ 0x0000_005E_ED00_7007_u64).random_range(0..data.n());
            run(gs_mwst(root), true)
        }
        Case::GsMwstKnown => run(gs_mwst(0), true),
        Case::Tabu => run(Algo::Tabu(Default::default()), true),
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
        algo: Algo::GsMwst(Default::default()),
        score: ScoreKind::Bic,
        roots: Roots::All,
        restarts: 1,
        bootstrap: None,
        subsets: Subsets::All,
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
            let mut ctx = LearnContext::new(&scorer, &c);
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
/// discretization and learn with each of its cases.
pub fn study(
    model: &GenerativeModel,
    discs: &[Discretization],
    cases: &[Vec<Case>],
    sizes: &[usize],
    reps: usize,
    seed: u64,
) -> Result<Study> {
    let truth = model.true_dag();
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
                let data = prep.data;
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
                            if ens.is_none() {
                                ens = Some(all_roots_runs(&data, 0)?);
                            }
                            let runs = ens.as_ref().expect("just set");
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
                    let cmp = compare(&dag, &truth)?;
                    recs.push(Record {
                        disc: d,
                        size,
                        rep,
                        case: c,
                        shd: cmp.shd,
                        exact: cmp.exact,
                        cpdag_exact: cmp.cpdag_shd == 0,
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
    fn select(&self, d: usize, c: usize, size: Option<usize>) -> Vec<&Record> {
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
        let cols = self.size_columns(&["discretization"], &["all N", "% CPDAG exact", "thesis"]);
        let mut t = Table::with_columns(
            id,
            format!("Incinerator: % of data sets where {label} returns exactly the true DAG"),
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
            "Incinerator: % exact recovery of the true DAG by learner and N",
            cols,
        );
        for (d, disc) in self.discs.iter().enumerate() {
            if self.cases[d].len() < 2 {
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
        t.note("`ms/run` is wall time per learned DAG (machine load dependent, not reproducible; the ensemble variants share one ensemble, whose time is counted in the first); every other column is.");
        t
    }

    /// Table: % of runs within k arcs (SHD ≤ k) of the truth, all N pooled.
    pub fn within_table(&self, id: &str) -> Table {
        let mut t = Table::new(
            id,
            "Incinerator: % of runs within k arcs of the true DAG (SHD ≤ k), all N pooled",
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

/// Sizes and repetitions of a run.
pub fn plan(o: &Options) -> (Vec<usize>, usize) {
    if o.quick {
        (vec![2_000, 5_000], 2)
    } else {
        (vec![5_000, 10_000, 20_000, 50_000], 10)
    }
}

/// Runs the experiment.
pub fn run(o: &Options) -> Result<Report> {
    let model = load_model(o)?;
    let discs = thesis_discretizations();
    let cases: Vec<Vec<Case>> = discs
        .iter()
        .map(|d| {
            if d.name == "Eqb3" || d.name == "Gcomp" {
                Case::all()
            } else {
                vec![Case::GsMwstKnown]
            }
        })
        .collect();
    let (sizes, reps) = plan(o);
    let st = study(&model, &discs, &cases, &sizes, reps, o.seed)?;
    let tables = vec![
        st.states_table("states"),
        st.by_discretization_table("exact_by_discretization", &Case::GsMwstKnown.label()),
        st.by_algorithm_table("exact_by_algorithm"),
        st.within_table("within_k"),
    ];
    let known = Case::all()
        .iter()
        .position(|c| *c == Case::GsMwstKnown)
        .unwrap_or(5);
    let pc = 0;
    let (e3, gc) = (2, 4);
    let names = model.names();
    let und = crate::network::cpdag::cpdag(&model.true_dag()).undirected_edges();
    let und_names = und
        .iter()
        .map(|&(a, b)| format!("{}–{}", names[a], names[b]))
        .collect::<Vec<_>>()
        .join(", ");
    let notes = vec![
        format!(
            "Thesis comparison: GS+MWST with the known root F recovered the exact DAG in 75 % of the runs on Eqb3 and 50 % on Gcomp; bnlab: {:.0} % and {:.0} %. PC never recovered it in the thesis; bnlab's PC: {:.0} % (Eqb3) and {:.0} % (Gcomp).",
            st.exact_percent(e3, known, None),
            st.exact_percent(gc, known, None),
            st.exact_percent(e3, pc, None),
            st.exact_percent(gc, pc, None),
        ),
        format!("The true DAG has {} reversible edge(s) ({}: the true CPDAG leaves them undirected), which BIC cannot orient: a score-based learner returns the exact DAG only when its search happens to orient them as in the truth. `% CPDAG exact` counts Markov-equivalent results and is the fairer measure of what the data can tell.", und.len(), und_names),
        "PC's DAG is its CPDAG extended to a DAG (undirected edges oriented without new v-structures), so its exact-DAG rate is limited in the same way.".into(),
    ];
    Ok(Report {
        name: "incinerator".into(),
        title: "Incinerator (thesis §3.2): discretization and learner vs exact recovery".into(),
        settings: vec![
            format!("model data/incinerator/incinerator.ron, N = {sizes:?}, {reps} data sets per N, seed {}", o.seed),
            "score BIC; GMM components chosen by BIC among 1..6; discretizers fitted on each data set".into(),
            format!("mode: {}", if o.quick { "quick" } else { "full" }),
        ],
        tables,
        notes,
        seconds: 0.0,
    })
}
