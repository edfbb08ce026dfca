//! Thesis chapter 4: task-oriented grasping on the synthetic grasp data
//! (`data/grasp/grasp.csv`, ground truth `grasp.ron`).
//!
//! The high-dimensional nodes (zern, pzern, shcv, pshcv) are reduced by PCA to 88 % of the
//! variance, every continuous node is discretized by a GMM (BIC, ≤ 6 components), and 50
//! rows per task are held out (`data::split::stratified`). Then: the three subset studies
//! (task with the action, object and constraint features: GS+MWST from every root on each
//! subset, the thesis's Tables 4.1–4.3), the combined learned network thresholded at 0.75
//! and the expert network (`expert.dot`), both fitted (BDeu 1) and used to classify the
//! test rows (per-task accuracy, confusion with mean posteriors: Table 4.4) next to the naive
//! Bayes and TAN classifier baselines learned on the same training rows, and which
//! features the learned network makes irrelevant to the task.

use crate::data::dataset::Dataset;
use crate::data::mixed::MixedTable;
use crate::data::split::{stratified, TestSize};
use crate::ensemble::Presence;
use crate::ensemble::{Counting, EdgeMatrix, Roots, Subsets, Weighting};
use crate::experiment::{
    dag_by_name, ensemble_run, indices, learn_cold, matrix_by_name, require_file, threshold,
    threshold_with, yes_no, Cell, Options, Report, Table,
};
use crate::infer::classify::evaluate;
use crate::infer::confusion::ConfusionMatrix;
use crate::infer::fit::{fit, Prior};
use crate::learn::Algo;
use crate::network::compare::compare;
use crate::network::dag::Dag;
use crate::network::dot::read_structure;
use crate::network::generative::GenerativeModel;
use crate::prep::pipeline::{prepare, NodeReport};
use crate::prep::spec::{Columns, Components, Discretize, Model, NodeKind, NodeSpec, Reduce};
use crate::{Error, Result};

/// The discrete (observed) nodes.
pub const DISCRETE: [&str; 6] = ["task", "obcl", "shcl", "pshcl", "isbx", "g1bx"];
/// Object features.
pub const OBJECT: [&str; 7] = ["obcl", "size", "shcl", "conv", "zern", "shcv", "ecce"];
/// Action features.
pub const ACTION: [&str; 6] = ["egpc", "upos", "pos", "dir", "dist", "fcon"];
/// Constraint features.
pub const CONSTRAINT: [&str; 10] = [
    "pshcl", "pzern", "pshcv", "pecce", "isbx", "fvol", "g1bx", "gbvl", "qeps", "qvol",
];
/// Nodes reduced by PCA first.
pub const HIGH_DIM: [&str; 4] = ["zern", "pzern", "shcv", "pshcv"];

/// Node specs: discrete label nodes, GMMs (after PCA to 88 % on the high-dimensional nodes).
pub fn specs(max_components: usize) -> Vec<NodeSpec> {
    specs_as(max_components, Model::Discretized)
}

/// Node specs: discrete label nodes, the continuous nodes (after PCA to 88 % on the
/// high-dimensional nodes) discretized by a GMM (`Model::Discretized`) or kept as Gaussian
/// nodes (`Model::Gaussian`).
pub fn specs_as(max_components: usize, model: Model) -> Vec<NodeSpec> {
    let mut out: Vec<NodeSpec> = vec![NodeSpec::discrete("task")];
    for name in OBJECT.iter().chain(&ACTION).chain(&CONSTRAINT) {
        if DISCRETE.contains(name) {
            out.push(NodeSpec::discrete(*name));
            continue;
        }
        out.push(NodeSpec {
            name: name.to_string(),
            kind: NodeKind::Continuous {
                columns: Columns::Auto,
                reduce: HIGH_DIM.contains(name).then_some(Reduce::Pca {
                    variance: Some(0.88),
                    components: None,
                    scale: false,
                }),
                discretize: (model == Model::Discretized).then_some(Discretize::Gmm {
                    // The behaviour its recorded figures were measured with (BIC may choose 1).
                    components: Components::Auto {
                        min: 1,
                        max: max_components,
                    },
                }),
                soft: None,
                model,
            },
        });
    }
    out
}

fn group_names(group: &[&str]) -> Vec<String> {
    std::iter::once("task")
        .chain(group.iter().copied())
        .map(String::from)
        .collect()
}

fn sub_matrix(id: &str, title: String, m: &EdgeMatrix, nodes: &[usize]) -> Table {
    let mut cols = vec!["from \\ to".to_string()];
    cols.extend(nodes.iter().map(|&v| m.names[v].clone()));
    let mut t = Table::with_columns(id, title, cols);
    for &i in nodes {
        let mut row: Vec<Cell> = vec![m.names[i].clone().into()];
        for &j in nodes {
            row.push(if i == j {
                Cell::Missing
            } else {
                Cell::Num(100.0 * m.share[i][j], 0)
            });
        }
        t.push(row);
    }
    t
}

/// Markov blanket of `v` ([`Dag::markov_blanket`]).
pub fn markov_blanket(d: &Dag, v: usize) -> Vec<usize> {
    d.markov_blanket(v)
}

/// Whether `a` and `b` are d-connected given nothing: they have a common ancestor (a node
/// counts as its own ancestor).
pub fn marginally_connected(d: &Dag, a: usize, b: usize) -> bool {
    let mut aa = d.ancestors(a);
    aa.push(a);
    let mut bb = d.ancestors(b);
    bb.push(b);
    aa.iter().any(|x| bb.contains(x))
}

fn confusion_table(id: &str, label: &str, c: &ConfusionMatrix) -> Table {
    let mut cols = vec!["true task".to_string(), "n".to_string()];
    cols.extend(c.states.iter().map(|s| format!("predicted {s}")));
    cols.extend(c.states.iter().map(|s| format!("mean P({s})")));
    let mut t = Table::with_columns(
        id,
        format!("Grasp, {label}: confusion (row shares) and mean posteriors on the test rows"),
        cols,
    );
    for (i, s) in c.states.iter().enumerate() {
        let n: u64 = c.counts[i].iter().sum();
        let mut row: Vec<Cell> = vec![s.clone().into(), Cell::Int(n as i64)];
        row.extend(c.counts[i].iter().map(|&k| {
            Cell::Num(
                if n == 0 {
                    f64::NAN
                } else {
                    k as f64 / n as f64
                },
                3,
            )
        }));
        row.extend(c.mean_posterior[i].iter().map(|&p| Cell::Num(p, 3)));
        t.push(row);
    }
    t
}

/// Maps a DAG over `from` names to one over `to` names (every node must exist).
fn remap(from: &[String], dag: &Dag, to: &[String]) -> Result<Dag> {
    dag.remap(from, to, |_, v| Error::unknown("node", from[v].clone()))
}

/// What the tables share: the data split by task, prepared on the training rows, and the
/// true structure, built once.
struct Ctx<'o> {
    o: &'o Options,
    /// The whole CSV (for the settings line).
    table: MixedTable,
    max_k: usize,
    train_t: MixedTable,
    test_t: MixedTable,
    /// What the preparation did to each node.
    reports: Vec<NodeReport>,
    /// The prepared training and test rows.
    train: Dataset,
    test: Dataset,
    names: Vec<String>,
    truth: Dag,
    task: usize,
    /// What the learners see: the training rows in a seeded random column order.
    strain: Dataset,
}

impl<'o> Ctx<'o> {
    fn new(o: &'o Options) -> Result<Self> {
        let csv = o.data("grasp/grasp.csv");
        require_file(&csv)?;
        let table = MixedTable::read(&csv)?;
        let model = GenerativeModel::read(o.data("grasp/grasp.ron"))?;
        let max_k = if o.quick { 4 } else { 6 };
        // Split by task, 50 test rows per task.
        let target = prepare(&table, &[NodeSpec::discrete("task")], o.seed)?;
        let split = stratified(&target.data, 0, TestSize::PerState(50), o.seed)?;
        let train_t = table.take_rows(&split.train);
        let test_t = table.take_rows(&split.test);
        let prep = prepare(&train_t, &specs(max_k), o.seed)?;
        let test = prep.prepared.apply(&test_t)?;
        let train = prep.data;
        let reports = prep.reports;
        let names = train.names().to_vec();
        let truth = remap(&model.names(), &model.true_dag(), &names)?;
        let task = train.require("task")?;
        let strain = o.shuffled(&train, 0);
        Ok(Ctx {
            o,
            table,
            max_k,
            train_t,
            test_t,
            reports,
            train,
            test,
            names,
            truth,
            task,
            strain,
        })
    }

    /// The uniform DAG-counting matrix of an ensemble run on the shuffled training rows, over
    /// the network's order.
    fn matrix(&self, r: &crate::ensemble::EnsembleResult) -> Result<EdgeMatrix> {
        matrix_by_name(
            &r.matrix(
                self.strain.names().to_vec(),
                Weighting::Uniform,
                Counting::Dag,
            )?,
            &self.names,
        )
    }
}

/// GS+MWST, the learner of the subset studies and the combined networks.
fn gs_mwst() -> Algo {
    Algo::GsMwst(Default::default())
}

/// Table nodes: the prepared nodes.
fn nodes_table(c: &Ctx) -> Table {
    let mut st = Table::new(
        "nodes",
        "Grasp: prepared nodes (training rows)",
        &[
            "node",
            "columns",
            "dims",
            "variance kept",
            "method",
            "states",
        ],
    );
    for r in &c.reports {
        st.push(vec![
            r.name.clone().into(),
            r.columns.len().into(),
            r.dims.into(),
            r.variance_kept
                .map_or(Cell::Missing, |v| Cell::Num(100.0 * v, 1)),
            r.method.clone().into(),
            r.states.len().into(),
        ]);
    }
    st
}

/// Tables study_actions, study_objects, study_constraints: the three subset studies.
fn study_tables(c: &Ctx) -> Result<Vec<Table>> {
    let (o, names) = (c.o, &c.names);
    let studies: [(&str, &str, &[&str]); 3] = [
        (
            "actions",
            "task with the action features (Table 4.1)",
            &ACTION,
        ),
        (
            "objects",
            "task with the object features (Table 4.2)",
            &OBJECT,
        ),
        (
            "constraints",
            "task with the constraint features (Table 4.3)",
            &CONSTRAINT,
        ),
    ];
    let mut tables = Vec::new();
    for (id, title, group) in studies {
        let sub = group_names(group);
        let r = ensemble_run(
            &c.strain,
            gs_mwst(),
            Roots::All,
            1,
            Subsets::Manual(vec![sub.clone()]),
            o.seed,
            o.threads,
        )?;
        let m = c.matrix(&r)?;
        let idx = indices(names, &sub.iter().map(String::as_str).collect::<Vec<_>>())?;
        let mut t = sub_matrix(
            &format!("study_{id}"),
            format!("Grasp: edge matrix (%) of GS+MWST from every root, {title}"),
            &m,
            &idx,
        );
        t.note(format!(
            "{} runs on {} training rows.",
            r.plan.runs.len(),
            c.train.rows()
        ));
        tables.push(t);
    }
    Ok(tables)
}

/// The learned networks thresholded at 0.75 (over the network's order).
struct Learned {
    /// The three subset studies combined, directed and undirected presence.
    combined: Dag,
    combined_undirected: Dag,
    /// All 24 nodes at once, directed and undirected presence.
    all: Dag,
    all_undirected: Dag,
    /// The default ensemble (issue 25) on all 24 nodes, undirected presence.
    default: Dag,
}

/// Learns the combined, all-node and default-ensemble networks.
fn learned(c: &Ctx) -> Result<Learned> {
    let o = c.o;
    let combined = Subsets::Manual(vec![
        group_names(&ACTION),
        group_names(&OBJECT),
        group_names(&CONSTRAINT),
    ]);
    let rc = ensemble_run(
        &c.strain,
        gs_mwst(),
        Roots::All,
        1,
        combined,
        o.seed,
        o.threads,
    )?;
    let mc = c.matrix(&rc)?;
    let ra = ensemble_run(
        &c.strain,
        gs_mwst(),
        Roots::All,
        1,
        Subsets::All,
        o.seed,
        o.threads,
    )?;
    let ma = c.matrix(&ra)?;
    let rd = ensemble_run(
        &c.strain,
        crate::ensemble::default_algo(),
        Roots::Default,
        crate::ensemble::DEFAULT_RUNS,
        Subsets::All,
        o.seed,
        o.threads,
    )?;
    let md = c.matrix(&rd)?;
    Ok(Learned {
        combined: threshold(&mc, 0.75)?,
        combined_undirected: threshold_with(&mc, 0.75, Presence::Undirected)?,
        all: threshold(&ma, 0.75)?,
        all_undirected: threshold_with(&ma, 0.75, Presence::Undirected)?,
        default: threshold_with(&md, 0.75, Presence::Undirected)?,
    })
}

/// A network classifying the task: (id, label, training rows, test rows, DAG).
type Net = (&'static str, &'static str, Dataset, Dataset, Dag);

/// The networks of table accuracy, in its order: the learned ones, the expert network over
/// its own nodes, the truth, and the naive Bayes and TAN baselines learned on the same
/// training rows.
fn networks(c: &Ctx, l: &Learned) -> Result<Vec<Net>> {
    let (o, names, train, test) = (c.o, &c.names, &c.train, &c.test);
    let (en, ed) = read_structure(o.data("grasp/expert.dot"))?;
    let eidx = indices(names, &en.iter().map(String::as_str).collect::<Vec<_>>())?;
    let etrain = train.select_nodes(&eidx);
    let etest = test.select_nodes(&eidx);
    let edag = remap(&en, &ed, etrain.names())?;
    let baseline = |algo: Algo| -> Result<Dag> {
        let (dag, _, _) = learn_cold(&c.strain, &algo, o.seed)?;
        dag_by_name(&dag, c.strain.names(), names)
    };
    let dag_nb = baseline(Algo::Nb(crate::learn::naive_bayes::NbParams {
        target: "task".into(),
    }))?;
    let dag_tan = baseline(Algo::Tan(crate::learn::tan::TanParams {
        target: "task".into(),
        root: None,
    }))?;
    let both = || (train.clone(), test.clone());
    let net = |id, label, (tr, te): (Dataset, Dataset), dag: &Dag| -> Net {
        (id, label, tr, te, dag.clone())
    };
    Ok(vec![
        net(
            "learned3",
            "learned (three subset studies, ≥0.75)",
            both(),
            &l.combined,
        ),
        net(
            "learned_all",
            "learned (all 24 nodes, ≥0.75)",
            both(),
            &l.all,
        ),
        net(
            "learned3_undirected",
            "learned (three subset studies, ≥0.75, undirected presence)",
            both(),
            &l.combined_undirected,
        ),
        net(
            "learned_all_undirected",
            "learned (all 24 nodes, ≥0.75, undirected presence)",
            both(),
            &l.all_undirected,
        ),
        net(
            "learned_default",
            "learned (all 24 nodes, default ensemble: BOSS ×10, ≥0.75, undirected presence)",
            both(),
            &l.default,
        ),
        net(
            "expert",
            "expert network (expert.dot, 8 nodes)",
            (etrain, etest),
            &edag,
        ),
        net("truth", "true structure (grasp.ron)", both(), &c.truth),
        net(
            "nb",
            "naive Bayes for the task (all 23 features)",
            both(),
            &dag_nb,
        ),
        net(
            "tan",
            "TAN for the task (Chow-Liu tree on I(X;Y|task))",
            both(),
            &dag_tan,
        ),
    ])
}

/// (label, accuracy, the task's Markov blanket by name) of every discretized network.
type Discretized = Vec<(String, f64, Vec<String>)>;

/// Table accuracy and one confusion table per network (fitted with BDeu 1).
fn accuracy_tables(c: &Ctx, nets: &[Net]) -> Result<(Table, Vec<Table>, Discretized)> {
    let (names, train, truth, task) = (&c.names, &c.train, &c.truth, c.task);
    let prior = Prior::BDeu { ess: 1.0 };
    let mut acc = Table::with_columns(
        "accuracy",
        "Grasp: task classification of the 150 test rows",
        {
            let mut c = vec![
                "network".to_string(),
                "arcs".to_string(),
                "SHD to truth".to_string(),
                "accuracy".to_string(),
            ];
            c.extend(train.states(task).iter().map(|s| s.to_string()));
            c.push("requisite evidence".to_string());
            c
        },
    );
    let mut confusions = Vec::new();
    let mut discretized: Discretized = Vec::new();
    for (id, label, tr, te, dag) in nets {
        let fitted = fit(tr, dag, prior)?;
        let cm = evaluate(&fitted.net, te, "task", None)?;
        let t = tr.require("task")?;
        discretized.push((
            label.to_string(),
            cm.accuracy(),
            dag.markov_blanket(t)
                .into_iter()
                .map(|v| tr.names()[v].clone())
                .collect(),
        ));
        let shd = if tr.n() == names.len() {
            Cell::from(compare(dag, truth)?.shd)
        } else {
            Cell::Missing
        };
        let c = crate::infer::classify::classify(&fitted.net, te, "task", None)?;
        let mut row: Vec<Cell> = vec![
            (*label).into(),
            dag.edge_count().into(),
            shd,
            Cell::Num(100.0 * cm.accuracy(), 1),
        ];
        row.extend(
            cm.per_state()
                .iter()
                .map(|p| p.map_or(Cell::Missing, |x| Cell::Num(100.0 * x, 1))),
        );
        row.push(c.requisite_nodes.join(", ").into());
        acc.push(row);
        confusions.push(confusion_table(&format!("confusion_{id}"), label, &cm));
    }
    acc.note("Accuracies in %; per-task columns are the share of that task's test rows classified correctly. Evidence: every other node of the network; `requisite evidence` is what the posterior of the task actually depends on.");
    Ok((acc, confusions, discretized))
}

/// Table relevance, and the features the learned (`dag_c`) and the true network make
/// independent of the task.
fn relevance_table(c: &Ctx, dag_c: &Dag) -> (Table, Vec<String>, Vec<String>) {
    let (names, truth, task) = (&c.names, &c.truth, c.task);
    let mut irr = Table::new(
        "relevance",
        "Grasp: features relative to the task — Markov blanket and marginal d-connection",
        &[
            "feature",
            "group",
            "in MB (learned)",
            "d-connected (learned)",
            "in MB (truth)",
            "d-connected (truth)",
        ],
    );
    let mb_l = markov_blanket(dag_c, task);
    let mb_t = markov_blanket(truth, task);
    let yn = |b: bool| -> Cell { (if b { "yes" } else { "no" }).into() };
    let mut irrelevant = Vec::new();
    let mut irrelevant_truth = Vec::new();
    for (v, name) in names.iter().enumerate() {
        if v == task {
            continue;
        }
        let group = if OBJECT.contains(&name.as_str()) {
            "object"
        } else if ACTION.contains(&name.as_str()) {
            "action"
        } else {
            "constraint"
        };
        let conn = marginally_connected(dag_c, task, v);
        if !conn {
            irrelevant.push(name.clone());
        }
        if !marginally_connected(truth, task, v) {
            irrelevant_truth.push(name.clone());
        }
        irr.push(vec![
            name.clone().into(),
            group.into(),
            yn(mb_l.contains(&v)),
            yn(conn),
            yn(mb_t.contains(&v)),
            yn(marginally_connected(truth, task, v)),
        ]);
    }
    irr.note("Learned = the combined network of the three subset studies at 0.75. A feature outside the task's Markov blanket adds nothing once the blanket is observed; a feature not d-connected to the task (no common ancestor) is independent of it altogether.");
    (irr, irrelevant, irrelevant_truth)
}

/// Runs the experiment: one function per table of the report (or group of tables of one
/// recipe), in its order.
pub fn run(o: &Options) -> Result<Report> {
    let c = Ctx::new(o)?;
    let (names, truth, train) = (&c.names, &c.truth, &c.train);
    let mut tables = vec![nodes_table(&c)];
    tables.extend(study_tables(&c)?);
    let l = learned(&c)?;
    let nets = networks(&c, &l)?;
    let (acc, confusions, discretized) = accuracy_tables(&c, &nets)?;
    tables.push(acc);
    tables.extend(confusions);
    let (irr, irrelevant, irrelevant_truth) = relevance_table(&c, &l.combined);
    tables.push(irr);

    // Issue 26: the continuous features kept as Gaussian nodes.
    let gauss = gaussian_networks(o, &c.train_t, &c.test_t, truth, names)?;
    let (gt, goal) = gaussian_table(&gauss, &discretized, train.states(c.task));
    tables.push(gt);
    tables.push(gaussian_nodes_table(
        &c.reports,
        &gauss,
        &discretized,
        &l.combined,
        names,
        truth,
    )?);

    let notes = vec![
        goal,
        format!(
            "Features the learned network makes independent of the task: {}; in the true structure: {} (the thesis found egpc irrelevant on the real data).",
            if irrelevant.is_empty() { "none".to_string() } else { irrelevant.join(", ") },
            if irrelevant_truth.is_empty() { "none".to_string() } else { irrelevant_truth.join(", ") }
        ),
        "The data are synthetic (the thesis's grasp data are not public): figures are comparable with the thesis's tables in shape, not in value.".into(),
    ];
    let (table, max_k, test) = (&c.table, c.max_k, &c.test);
    Ok(Report {
        name: "grasp".into(),
        title: "Grasp (thesis chapter 4): subset studies, learned vs expert network".into(),
        settings: vec![
            format!("data data/grasp/grasp.csv ({} rows): {} training, {} test (50 per task), split seed {}", table.rows(), train.rows(), test.rows(), o.seed),
            format!("PCA to 88 % on zern, pzern, shcv, pshcv; GMM ≤{max_k} components (BIC) on every continuous node; GS+MWST from every root, BIC; CPTs fitted with BDeu(1)"),
            o.columns_setting(),
            format!("mode: {}", if o.quick { "quick" } else { "full" }),
        ],
        tables,
        notes,
        seconds: 0.0,
    })
}

/// A network over the Gaussian version of the grasp nodes, fitted (CLG) and evaluated.
#[derive(Debug, Clone)]
pub struct GaussianNet {
    /// Row label.
    pub label: String,
    /// Whether arcs from Gaussian into discrete nodes were forbidden.
    pub clg: Option<bool>,
    /// The DAG over the discretized nodes' order (`names`).
    pub dag: Dag,
    /// SHD to the true structure.
    pub shd: usize,
    /// Test-row accuracy.
    pub accuracy: f64,
    /// Per-task accuracy.
    pub per_state: Vec<Option<f64>>,
    /// The task's Markov blanket, by name in `names` order.
    pub blanket: Vec<String>,
    /// Wall seconds of the learning.
    pub seconds: f64,
}

/// The Gaussian version of the grasp data (PCA as for the discretized one, no
/// discretization), learned with the CG BIC by BOSS, GES and hc with and without the CLG
/// restriction, plus the true structure; every DAG fitted with `fit_clg` (BDeu 1 for the
/// discrete tables) on the training rows and evaluated on the test rows.
pub fn gaussian_networks(
    o: &Options,
    train_t: &MixedTable,
    test_t: &MixedTable,
    truth: &Dag,
    names: &[String],
) -> Result<Vec<GaussianNet>> {
    use crate::infer::clg_fit::{evaluate_clg, fit_clg, ClgFitOptions};
    use crate::learn::{Constraints, LearnContext};
    use crate::score::{ScoreKind, Scorer};
    let gprep = prepare(train_t, &specs_as(6, Model::Gaussian), o.seed)?;
    let gtrain = gprep.data.aligned_to(names)?;
    let gtest = gprep.prepared.apply(test_t)?.aligned_to(names)?;
    let strain = o.shuffled(&gtrain, 0);
    let mut cases: Vec<(String, Option<bool>, Option<Algo>)> = Vec::new();
    for (label, algo) in [
        ("BOSS", Algo::Boss(Default::default())),
        ("GES", Algo::Ges(Default::default())),
        ("hc", Algo::Hc(Default::default())),
    ] {
        for clg in [true, false] {
            cases.push((label.to_string(), Some(clg), Some(algo.clone())));
        }
    }
    cases.push(("true structure (grasp.ron)".into(), None, None));
    let mut out = Vec::new();
    for (label, clg, algo) in cases {
        let t0 = std::time::Instant::now();
        let dag = match &algo {
            Some(a) => {
                let mut c = Constraints::default();
                if clg == Some(true) {
                    c.forbid_gaussian_into_discrete(&strain);
                }
                let scorer = Scorer::new(&strain, ScoreKind::CgBic);
                let mut ctx = LearnContext::new(&scorer, &c)?;
                ctx.seed = o.seed;
                dag_by_name(&a.learn(&ctx)?.dag, strain.names(), names)?
            }
            None => truth.clone(),
        };
        let seconds = t0.elapsed().as_secs_f64();
        let fitted = fit_clg(
            &gtrain,
            &dag,
            Prior::BDeu { ess: 1.0 },
            &ClgFitOptions::default(),
        )?;
        let cm = evaluate_clg(&fitted.net, &gtest, "task", None)?;
        let task = gtrain.require("task")?;
        out.push(GaussianNet {
            label,
            clg,
            shd: compare(&dag, truth)?.shd,
            accuracy: cm.accuracy(),
            per_state: cm.per_state(),
            blanket: dag
                .markov_blanket(task)
                .into_iter()
                .map(|v| names[v].clone())
                .collect(),
            dag,
            seconds,
        });
    }
    Ok(out)
}

/// The first most accurate learned Gaussian network (in table order).
fn best_gaussian(gauss: &[GaussianNet]) -> Option<&GaussianNet> {
    gauss
        .iter()
        .filter(|g| g.clg.is_some())
        .fold(None, |b: Option<&GaussianNet>, x| match b {
            Some(y) if y.accuracy >= x.accuracy => Some(y),
            _ => Some(x),
        })
}

/// The Gaussian networks next to the discretized ones: accuracy and the task's Markov
/// blanket; and the goal sentence of issue 26.
fn gaussian_table(
    gauss: &[GaussianNet],
    discretized: &[(String, f64, Vec<String>)],
    tasks: &[String],
) -> (Table, String) {
    let mut cols: Vec<String> = [
        "features",
        "network",
        "CLG restriction",
        "arcs",
        "SHD to truth",
        "accuracy",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    cols.extend(tasks.iter().cloned());
    cols.push("task's Markov blanket".into());
    cols.push("seconds".into());
    let mut t = Table::with_columns(
        "gaussian",
        "Grasp: task classification of the 150 test rows with the continuous features kept as Gaussian nodes (CG BIC, CLG fit), next to the discretized networks",
        cols,
    );
    for g in gauss {
        let mut row: Vec<Cell> = vec![
            "Gaussian".into(),
            g.label.clone().into(),
            g.clg.map_or(Cell::Missing, crate::experiment::yes_no),
            g.dag.edge_count().into(),
            g.shd.into(),
            Cell::Num(100.0 * g.accuracy, 1),
        ];
        row.extend(
            g.per_state
                .iter()
                .map(|p| p.map_or(Cell::Missing, |x| Cell::Num(100.0 * x, 1))),
        );
        row.push(g.blanket.join(", ").into());
        row.push(Cell::Num(g.seconds, 2));
        t.push(row);
    }
    for (label, acc, mb) in discretized {
        let mut row: Vec<Cell> = vec![
            "GMM-discretized".into(),
            label.clone().into(),
            Cell::Missing,
            Cell::Missing,
            Cell::Missing,
            Cell::Num(100.0 * acc, 1),
        ];
        row.extend(tasks.iter().map(|_| Cell::Missing));
        row.push(mb.join(", ").into());
        row.push(Cell::Missing);
        t.push(row);
    }
    t.note("Gaussian: the same training and test rows, PCA to 88 % on zern, pzern, shcv, pshcv as for the discretized nodes, no discretization; learned with the CG BIC (`ScoreKind::CgBic`) from the training rows in a seeded random column order (cold cache each), fitted with `fit_clg` (BDeu 1 for the discrete tables, the default ridge) and classified with `evaluate_clg` on every other node. `CLG restriction` yes: no arc from a Gaussian into a discrete node (the CLI's default), so the task is classified from its Gaussian children; no: the task may have Gaussian parents (a conditional Gaussian, mixture-fitted node). The discretized rows repeat table accuracy (arcs, SHD and per-task accuracy there); their Markov blanket is the task's in that network. `seconds`: wall time of the learning alone.");
    let best_g = best_gaussian(gauss);
    let best_d = discretized
        .iter()
        .fold(None::<&(String, f64, Vec<String>)>, |b, x| match b {
            Some(y) if y.1 >= x.1 => Some(y),
            _ => Some(x),
        });
    let truth_g = gauss.iter().find(|g| g.clg.is_none());
    let truth_d = discretized
        .iter()
        .find(|d| d.0.starts_with("true structure"));
    let goal = match (best_g, best_d) {
        (Some(g), Some(d)) => {
            let ties: Vec<String> = gauss
                .iter()
                .filter(|x| x.clg.is_some() && x.accuracy == g.accuracy)
                .map(|x| {
                    format!(
                        "{}{}",
                        x.label,
                        if x.clg == Some(true) {
                            " with the CLG restriction"
                        } else {
                            ""
                        }
                    )
                })
                .collect();
            let mut s = format!(
                "Goal (issue 26): the network with Gaussian nodes classifies the task at least as well as the best discretized one: best learned Gaussian network {:.1} % ({}), best discretized network {:.1} % ({}) — {}.",
                100.0 * g.accuracy,
                ties.join(", "),
                100.0 * d.1,
                d.0,
                if g.accuracy >= d.1 { "met" } else { "not met" },
            );
            if let (Some(tg), Some(td), true) = (truth_g, truth_d, g.accuracy < d.1) {
                s.push_str(&format!(
                    " The true structure itself classifies {:.1} % with Gaussian nodes and {:.1} % discretized: the loss is the Gaussian model's, not the learners'. The grasp generator draws every continuous feature from a Gaussian mixture whose hidden component depends on the parents (data/grasp/grasp.ron), and its children depend on that component; a CLG node fits one Gaussian per configuration of its discrete parents, so it blurs the components that the GMM discretization recovers as states.",
                    100.0 * tg.accuracy,
                    100.0 * td.1
                ));
            }
            s
        }
        _ => "Goal (issue 26): no network to compare.".into(),
    };
    (t, goal)
}

/// Per node: its discretized and its Gaussian version (states vs dims), whether it is in the
/// task's Markov blanket in the best discretized learned network, the combined learned
/// network, the best learned Gaussian network and the truth.
fn gaussian_nodes_table(
    reports: &[crate::prep::pipeline::NodeReport],
    gauss: &[GaussianNet],
    discretized: &[(String, f64, Vec<String>)],
    dag_c: &Dag,
    names: &[String],
    truth: &Dag,
) -> Result<Table> {
    let task = names
        .iter()
        .position(|n| n == "task")
        .ok_or_else(|| Error::unknown("node", "task"))?;
    let best_g = best_gaussian(gauss).ok_or_else(|| Error::internal("no Gaussian network"))?;
    let mb_c = dag_c.markov_blanket(task);
    let mb_t = truth.markov_blanket(task);
    let mut t = Table::with_columns(
        "gaussian_nodes",
        "Grasp: each node discretized vs Gaussian — states vs dimensions, and whether it is in the task's Markov blanket",
        vec![
            "node".to_string(),
            "discretized: states".into(),
            "Gaussian: dims".into(),
            "in MB, discretized learned (three subsets, ≥0.75)".into(),
            format!("in MB, Gaussian {} ({})", best_g.label, if best_g.clg == Some(true) { "CLG" } else { "unrestricted" }),
            "in MB, truth".into(),
            "neighbours, discretized learned".into(),
            "neighbours, Gaussian".into(),
        ],
    );
    let nb = |d: &Dag, v: usize| d.parents(v).len() + d.children(v).len();
    for r in reports {
        let v = names
            .iter()
            .position(|n| *n == r.name)
            .ok_or_else(|| Error::unknown("node", r.name.clone()))?;
        let gaussian = r.kind != "discrete";
        t.push(vec![
            r.name.clone().into(),
            r.states.len().into(),
            if gaussian {
                r.dims.into()
            } else {
                Cell::Missing
            },
            if v == task {
                Cell::Missing
            } else {
                yes_no(mb_c.contains(&v))
            },
            if v == task {
                Cell::Missing
            } else {
                yes_no(best_g.blanket.contains(&r.name))
            },
            if v == task {
                Cell::Missing
            } else {
                yes_no(mb_t.contains(&v))
            },
            nb(dag_c, v).into(),
            nb(&best_g.dag, v).into(),
        ]);
    }
    let _ = discretized;
    t.note("`discretized: states`: the GMM's components (BIC, after the PCA) of table nodes; `Gaussian: dims`: the node's dimensions as a Gaussian node (the PCA components kept; discrete nodes have none). The Gaussian network is the most accurate learned one of table gaussian.");
    Ok(t)
}
