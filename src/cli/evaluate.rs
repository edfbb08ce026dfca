//! `bnlab evaluate --network NET.bif --data TEST.csv --target NODE [--evidence-nodes A,B,..]`
//! `bnlab evaluate --network NET.bif --data DATA.csv --target NODE --cv K [--seed S] [--prior P]`
//! `bnlab evaluate --session S.ron [--cv K [--fixed-structure]] [--target NODE]`
//!
//! With `--cv K` the rows of `--data` are cut into `K` folds stratified by the target
//! ([`bnlab::session::cv`]); each fold refits the network's parameters (and, with `--spec`,
//! the preparation) on the other folds and is evaluated on its own rows; the naive Bayes and
//! TAN baselines are learned, fitted and evaluated on the same folds. The network's structure
//! is fixed. With `--session` the session's own evaluation is computed (its split, or `K`
//! folds with `--cv`, each relearning the structure with the session's settings unless
//! `--fixed-structure`); nothing is saved.
//!
//! A `.ron` network is a mixed network (`ClgNet`, [`bnlab::network::clg`]): its test rows are
//! a raw mixed CSV, transformed by `--apply PREP.ron` (the preparation `fit --fit-out`
//! saved) or prepared afresh by `--spec SPEC.ron`, and classified exactly
//! ([`bnlab::infer::clg_fit::classify_clg`]). `--apply`/`--spec` also take a BIF network
//! whose nodes were prepared that way (no Gaussian node then).

use std::path::{Path, PathBuf};

use bnlab::data::dataset::Dataset;
use bnlab::infer::clg_fit::classify_clg;
use bnlab::infer::relevance::relevant_in;
use bnlab::infer::{classify, ConfusionMatrix};
use bnlab::network::bif;
use bnlab::network::clg::{ClgNet, ClgNetwork};
use bnlab::network::dag::Dag;
use bnlab::prep::pipeline::NodeTransform;
use bnlab::prep::Prepared;
use bnlab::session::cv::{self, EvalConfig, FoldData, Structure};
use bnlab::session::model::{
    fold_mean_sd, Baseline, CrossValidation, FoldStructure, Learning, Model, Split,
};
use bnlab::{Error, Result};

use super::output::{outln, print_json};

/// Arguments of `evaluate`.
#[derive(clap::Args, Debug)]
pub struct EvaluateArgs {
    /// The network: BIF, or `.ron` for a mixed network (from `fit --spec -o NET.ron`).
    #[arg(long, required_unless_present = "session", conflicts_with = "session")]
    pub network: Option<PathBuf>,
    /// Test data (CSV of state labels; columns are network variables and include the
    /// target); with --apply or --spec a raw mixed CSV. With --cv every row, cut into folds.
    #[arg(long, required_unless_present = "session", conflicts_with = "session")]
    pub data: Option<PathBuf>,
    /// The variable to predict (with --session: instead of the session's target).
    #[arg(long, required_unless_present = "session")]
    pub target: Option<String>,
    /// A session (RON): compute its evaluation as `replay` would (its data, preparation,
    /// learning, threshold and split, or --cv folds) and print it; nothing is saved.
    #[arg(long, conflicts_with_all = ["apply", "spec", "evidence_nodes"])]
    pub session: Option<PathBuf>,
    /// K-fold cross-validation, stratified by the target (by the split's node with
    /// --session): each fold refits every stage on the other folds and is evaluated on its
    /// own rows; prints the pooled confusion matrix, the per-fold accuracy (mean and
    /// standard deviation) and the naive Bayes and TAN baselines on the same folds.
    #[arg(long)]
    pub cv: Option<usize>,
    /// With --session --cv: keep the session's DAG in every fold (refit the preparation and
    /// the parameters only) instead of relearning the structure per fold.
    #[arg(long, requires_all = ["session", "cv"])]
    pub fixed_structure: bool,
    /// Seed of the folds (default 1); with --session it replaces the session's seed, which
    /// seeds everything random in it.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Prior of the parameters refitted per fold with --cv: mle | bdeu[:ESS] | k:ALPHA.
    #[arg(long, default_value = "bdeu:1", conflicts_with = "session")]
    pub prior: String,
    /// Worker threads of the folds (results do not depend on it).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Evidence nodes, comma separated (default: every other network node in the CSV).
    #[arg(long)]
    pub evidence_nodes: Option<String>,
    /// A fitted preparation (RON, from `fit --fit-out`): the raw test rows are transformed
    /// by it, exactly as the training rows were.
    #[arg(long, conflicts_with = "spec")]
    pub apply: Option<PathBuf>,
    /// Node specs (RON or `auto`): the raw test rows are prepared by them. Discretized nodes
    /// (and PCAs) are then re-fitted on the test rows; use --apply to avoid it.
    #[arg(long)]
    pub spec: Option<PathBuf>,
    /// Seed of the preparation's mixtures with --spec.
    #[arg(long, default_value_t = 1, requires = "spec")]
    pub prep_seed: u64,
    /// Empty cells in the test rows: `error`, or `drop` (remove rows with an empty cell,
    /// reporting how many on stderr).
    #[arg(long, default_value = "error", value_parser = bnlab::data::Missing::parse)]
    pub missing: bnlab::data::Missing,
}

/// Whether `path` names a mixed network (`.ron`).
pub fn is_mixed_network(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("ron"))
}

/// What both kinds of network give to the report.
struct Evaluated {
    matrix: ConfusionMatrix,
    evidence_nodes: Vec<String>,
    requisite_nodes: Vec<String>,
    distinct: usize,
}

/// The raw test rows prepared by `--apply` or `--spec`. With `--spec`, the discrete nodes
/// keep the network's states (`states_of`), and re-fitted transforms are warned about.
fn prepared_rows(
    a: &EvaluateArgs,
    states_of: &dyn Fn(&str) -> Option<Vec<String>>,
) -> Result<Dataset> {
    let missing = a.missing;
    if let Some(apply) = &a.apply {
        let prepared = Prepared::read(apply)?;
        let (table, dropped) = missing.read_table(data(a))?;
        if let Some(m) = bnlab::data::Missing::report(&data(a).display().to_string(), dropped) {
            eprintln!("warning: {m}");
        }
        return prepared
            .apply(&table)
            .map_err(|e| e.map_message(|m| format!("{m} (applying {})", apply.display())));
    }
    let Some(spec) = &a.spec else {
        return Err(Error::internal("prepared_rows without --apply or --spec"));
    };
    let (table, dropped) = missing.read_table(data(a))?;
    if let Some(m) = bnlab::data::Missing::report(&data(a).display().to_string(), dropped) {
        eprintln!("warning: {m}");
    }
    let specs = if spec.as_os_str() == "auto" {
        bnlab::prep::spec::default_specs(&table)
    } else {
        bnlab::prep::read_specs(spec)?
    };
    let mut prep = bnlab::prep::prepare(&table, &specs, a.prep_seed)?;
    for w in &prep.warnings {
        eprintln!("warning: {w}");
    }
    let mut refitted = Vec::new();
    let mut restated = false;
    for node in &mut prep.prepared.nodes {
        match &mut node.transform {
            NodeTransform::Discrete { states, .. } => {
                if let Some(s) = states_of(&node.name) {
                    if *states != s {
                        *states = s;
                        restated = true;
                    }
                }
            }
            NodeTransform::Continuous { .. } => {
                refitted.push(format!("{} (discretized)", node.name))
            }
            NodeTransform::Gaussian { pca: Some(_), .. } => {
                refitted.push(format!("{} (its PCA)", node.name))
            }
            NodeTransform::Gaussian { .. } => {}
        }
    }
    if !refitted.is_empty() {
        eprintln!(
            "warning: --spec re-fits these nodes on the test rows of {}: {}; only discrete \
             nodes and Gaussian nodes without PCA are prepared as in training. Save the \
             training preparation with `fit --fit-out PREP.ron` and pass --apply PREP.ron",
            data(a).display(),
            refitted.join(", ")
        );
    }
    if restated {
        return prep.prepared.apply(&table);
    }
    Ok(prep.data)
}

fn evidence_list(a: &EvaluateArgs) -> Option<Vec<String>> {
    a.evidence_nodes.as_ref().map(|s| {
        s.split(',')
            .map(|x| x.trim().to_string())
            .filter(|x| !x.is_empty())
            .collect()
    })
}

/// `--network` (required by clap without `--session`, which takes another path).
fn network(a: &EvaluateArgs) -> &Path {
    a.network.as_deref().unwrap_or(Path::new(""))
}

/// `--data` (required by clap without `--session`).
fn data(a: &EvaluateArgs) -> &Path {
    a.data.as_deref().unwrap_or(Path::new(""))
}

/// `--target` (required by clap without `--session`).
fn target(a: &EvaluateArgs) -> &str {
    a.target.as_deref().unwrap_or("")
}

fn no_target(a: &EvaluateArgs) -> Error {
    Error::inconsistent(format!(
        "{}: no column '{}', so predictions cannot be evaluated",
        data(a).display(),
        target(a)
    ))
}

/// A mixed network on prepared raw rows.
fn evaluate_mixed(a: &EvaluateArgs, net: &ClgNetwork) -> Result<Evaluated> {
    if a.apply.is_none() && a.spec.is_none() {
        return Err(Error::bad_param(format!(
            "{} is a mixed network (.ron): give --apply PREP.ron (the preparation saved by \
             `fit --fit-out`) or --spec SPEC.ron to prepare the raw rows of {}",
            network(a).display(),
            data(a).display()
        )));
    }
    let states_of = |name: &str| -> Option<Vec<String>> {
        let v = net.index_of(name)?;
        (!net.is_gaussian(v)).then(|| net.states(v).to_vec())
    };
    let data = prepared_rows(a, &states_of)?;
    let nodes = evidence_list(a);
    let c = classify_clg(net, &data, target(a), nodes.as_deref())
        .map_err(|e| e.map_message(|m| format!("{}: {m}", network(a).display())))?;
    let truth = c.truth.as_ref().ok_or_else(|| no_target(a))?;
    let matrix =
        ConfusionMatrix::from_posteriors(&c.target, c.states.clone(), truth, &c.posteriors)?;
    let t = net.require(target(a))?;
    let observed: Vec<usize> = c
        .evidence_nodes
        .iter()
        .filter_map(|n| net.index_of(n))
        .collect();
    let requisite = relevant_in(net.dag(), t, &observed, &[]).hard;
    Ok(Evaluated {
        matrix,
        evidence_nodes: c.evidence_nodes,
        requisite_nodes: requisite
            .iter()
            .map(|&v| net.node(v).name.clone())
            .collect(),
        // Continuous evidence differs from row to row: every row is its own computation.
        distinct: c.posteriors.len(),
    })
}

/// Runs `evaluate`.
pub fn run(a: &EvaluateArgs, json: bool) -> Result<()> {
    let t0 = std::time::Instant::now();
    if let Some(path) = &a.session {
        return run_session(a, path, json, t0);
    }
    if let Some(k) = a.cv {
        return run_cv(a, k, json, t0);
    }
    let e = if is_mixed_network(network(a)) {
        let net = ClgNet::read(network(a))?;
        evaluate_mixed(a, &net)?
    } else {
        let net = bif::read_bif(network(a))?;
        let data = if a.apply.is_some() || a.spec.is_some() {
            let states_of = |name: &str| -> Option<Vec<String>> {
                net.index_of(name).map(|v| net.variables[v].states.clone())
            };
            let d = prepared_rows(a, &states_of)?;
            if let Some(&g) = d.gaussian_nodes().first() {
                return Err(Error::inconsistent(format!(
                    "node '{}' is Gaussian in the preparation, but {} is a BIF network (discrete \
                     nodes only); evaluate the mixed network (.ron) that `fit --spec` writes",
                    d.name(g),
                    network(a).display()
                )));
            }
            d
        } else {
            a.missing
                .read_discrete(data(a), Some(&net), |m| eprintln!("warning: {m}"))?
        };
        let nodes = evidence_list(a);
        let c = classify(&net, &data, target(a), nodes.as_deref())?;
        let truth = c.truth.as_ref().ok_or_else(|| no_target(a))?;
        let matrix =
            ConfusionMatrix::from_posteriors(&c.target, c.states.clone(), truth, &c.posteriors)?;
        Evaluated {
            matrix,
            evidence_nodes: c.evidence_nodes,
            requisite_nodes: c.requisite_nodes,
            distinct: c.distinct,
        }
    };
    let m = &e.matrix;
    let secs = t0.elapsed().as_secs_f64();
    if json {
        let mut v = serde_json::to_value(m).map_err(|e| Error::internal(e.to_string()))?;
        if let Some(o) = v.as_object_mut() {
            o.insert("evidence_nodes".into(), serde_json::json!(e.evidence_nodes));
            o.insert(
                "requisite_nodes".into(),
                serde_json::json!(e.requisite_nodes),
            );
            o.insert("distinct_evidence".into(), serde_json::json!(e.distinct));
            o.insert("seconds".into(), serde_json::json!(secs));
        }
        print_json(&v)?;
    } else {
        outln!(
            "{} on {} rows of {}: accuracy {:.4}",
            m.target,
            m.rows(),
            data(a).display(),
            m.accuracy()
        );
        outln!("  evidence: {}", e.evidence_nodes.join(", "));
        outln!("  the target depends on: {}", e.requisite_nodes.join(", "));
        let w = m.states.iter().map(String::len).max().unwrap_or(4).max(9);
        let header: Vec<String> = m.states.iter().map(|s| format!("{s:>w$}")).collect();
        outln!("  {:<w$}  {}   accuracy", "true\\pred", header.join(" "));
        let per = m.per_state();
        for (i, s) in m.states.iter().enumerate() {
            let cells: Vec<String> = m.counts[i].iter().map(|c| format!("{c:>w$}")).collect();
            let acc = per[i].map_or("-".to_string(), |x| format!("{x:.4}"));
            outln!("  {s:<w$}  {}   {acc}", cells.join(" "));
        }
        outln!("  mean posterior per true state:");
        for (i, s) in m.states.iter().enumerate() {
            let cells: Vec<String> = m.mean_posterior[i]
                .iter()
                .map(|p| format!("{p:>w$.4}"))
                .collect();
            outln!("  {s:<w$}  {}", cells.join(" "));
        }
    }
    Ok(())
}

/// How a cross-validation was run, for the report.
struct CvRun<'a> {
    /// The node the folds are stratified by.
    stratified_by: &'a str,
    /// The folds' seed.
    seed: u64,
    /// Whether each fold learned its structure.
    relearned: bool,
}

/// `--cv K` on a network: its structure fixed, the parameters (and with `--spec` the
/// preparation) refitted on each fold's training rows.
#[expect(
    clippy::too_many_lines,
    reason = "not split yet (issue 31 §8): the k-fold evaluation from its flags to its printed report"
)]
fn run_cv(a: &EvaluateArgs, k: usize, json: bool, t0: std::time::Instant) -> Result<()> {
    let prior = bnlab::infer::fit::Prior::parse(&a.prior)?;
    let seed = a.seed.unwrap_or(1);
    let (clg, bn) = if is_mixed_network(network(a)) {
        if a.apply.is_none() && a.spec.is_none() {
            return Err(Error::bad_param(format!(
                "{} is a mixed network (.ron): give --spec SPEC.ron (refitted per fold) or \
                 --apply PREP.ron to prepare the raw rows of {}",
                network(a).display(),
                data(a).display()
            )));
        }
        (Some(ClgNet::read(network(a))?), None)
    } else {
        (None, Some(bif::read_bif(network(a))?))
    };
    let (names, dag): (Vec<String>, Dag) = match (&clg, &bn) {
        (Some(net), _) => (net.names(), net.dag().clone()),
        (_, Some(net)) => (net.names(), net.dag.clone()),
        _ => return Err(Error::internal("no network read")),
    };
    let states_of = |name: &str| -> Option<Vec<String>> {
        match (&clg, &bn) {
            (Some(net), _) => {
                let v = net.index_of(name)?;
                (!net.is_gaussian(v)).then(|| net.states(v).to_vec())
            }
            (_, Some(net)) => net.index_of(name).map(|v| net.variables[v].states.clone()),
            _ => None,
        }
    };
    let cfg = EvalConfig {
        target: target(a).to_string(),
        evidence: evidence_list(a),
        prior,
        score: bnlab::score::ScoreKind::Bic,
        gaussian_into_discrete: false,
    };
    let structure = Structure::Fixed {
        dag: &dag,
        names: &names,
    };
    let missing_node = |e: Error| {
        e.map_message(|m| {
            format!(
                "{m}: --cv refits {}'s parameters on the rows of {}, which need a column for \
                 every network node",
                network(a).display(),
                data(a).display()
            )
        })
    };
    let out = if let Some(spec) = a.spec.as_ref().filter(|_| a.apply.is_none()) {
        let missing = a.missing;
        let (table, dropped) = missing.read_table(data(a))?;
        if let Some(m) = bnlab::data::Missing::report(&data(a).display().to_string(), dropped) {
            eprintln!("warning: {m}");
        }
        let specs = if spec.as_os_str() == "auto" {
            bnlab::prep::spec::default_specs(&table)
        } else {
            bnlab::prep::read_specs(spec)?
        };
        let folds = cv::table_folds(&table, target(a), k, seed)?;
        let rows = FoldData::Table {
            table: &table,
            specs: &specs,
            seed: a.prep_seed,
        };
        cv::cross_validate(rows, &folds, structure, &cfg, a.threads, None).map_err(missing_node)?
    } else {
        let d = match &bn {
            Some(net) if a.apply.is_none() => a
                .missing
                .read_discrete(data(a), Some(net), |m| eprintln!("warning: {m}"))?,
            _ => prepared_rows(a, &states_of)?,
        };
        if let Some(n) = names.iter().find(|n| d.index_of(n).is_none()) {
            return Err(Error::inconsistent(format!(
                "{}: no column '{n}': --cv refits the parameters of {} on these rows, so they \
                 need every network node",
                data(a).display(),
                network(a).display()
            )));
        }
        let t = d.index_of(target(a)).ok_or_else(|| no_target(a))?;
        let folds = bnlab::data::split::stratified_folds(&d, t, k, seed)?;
        cv::cross_validate(
            FoldData::Dataset(&d),
            &folds,
            structure,
            &cfg,
            a.threads,
            None,
        )
        .map_err(missing_node)?
    };
    let run = CvRun {
        stratified_by: target(a),
        seed,
        relearned: false,
    };
    report(
        &data(a).display().to_string(),
        &out.confusion,
        &out.baselines,
        Some((&out.scores, run)),
        json,
        t0,
    )
}

/// `--session`: the session's evaluation (its split, or `--cv` folds), computed as replay
/// computes it; nothing is saved.
fn run_session(a: &EvaluateArgs, path: &Path, json: bool, t0: std::time::Instant) -> Result<()> {
    let mut s = bnlab::session::load(path)?;
    let base = bnlab::session::compute::session_base(path);
    if let Some(seed) = a.seed {
        s.seed = seed;
    }
    let mut model = s.model.clone().unwrap_or(Model {
        prior: bnlab::infer::fit::Prior::BDeu { ess: 1.0 },
        target: None,
        evidence: Vec::new(),
        stale: false,
    });
    model.stale = false;
    if let Some(t) = &a.target {
        model.target = Some(t.clone());
    }
    if let Some(k) = a.cv {
        let by = s
            .split
            .as_ref()
            .map(|sp| sp.target.clone())
            .or_else(|| model.target.clone())
            .ok_or_else(|| {
                Error::no_data(format!(
                    "{}: no split and no target to stratify the folds by: give --target",
                    path.display()
                ))
            })?;
        let mut split = Split::k_fold(&by, k);
        if a.fixed_structure {
            split.structure = FoldStructure::Fixed;
        }
        split.check()?;
        s.split = Some(split);
    }
    let Some(split) = s.split.clone() else {
        return Err(Error::no_data(format!(
            "{}: the session has no test split: give --cv K to cross-validate",
            path.display()
        )));
    };
    s.model = Some(model);
    if s.learning.is_none() {
        if !json {
            eprintln!(
                "note: {} has no learning settings: learning with the default ensemble",
                path.display()
            );
        }
        s.learning = Some(Learning::default_ensemble());
    }
    if !json {
        match split.folds() {
            Some(k) => eprintln!(
                "cross-validating {} over {k} folds ({}) ...",
                s.name,
                if split.structure == FoldStructure::Fixed {
                    "the session's DAG in every fold"
                } else {
                    "each fold learns its structure"
                }
            ),
            None => eprintln!("computing {} ...", s.name),
        }
    }
    let options = bnlab::ensemble::RunOptions {
        threads: a.threads,
        ..Default::default()
    };
    let computed = bnlab::session::compute::compute_all(&s, &base, &options, None, None)?;
    for w in &computed.warnings {
        eprintln!("warning: {w}");
    }
    let r = computed.results;
    let c = r
        .confusion
        .as_ref()
        .ok_or_else(|| Error::no_data(format!("{}: nothing was evaluated", path.display())))?;
    let run = CvRun {
        stratified_by: &split.target,
        seed: s.seed,
        relearned: split.structure == FoldStructure::Relearn,
    };
    report(
        &bnlab::session::compute::resolve(&base, &s.data.path)
            .display()
            .to_string(),
        &c.to_matrix(),
        &r.baselines,
        r.cv.as_ref().map(|cv| (cv, run)),
        json,
        t0,
    )
}

/// The per-fold numbers of a cross-validation as JSON.
fn folds_json(folds: &[bnlab::session::model::FoldScore]) -> serde_json::Value {
    let (mean, sd) = fold_mean_sd(folds);
    serde_json::json!({
        "rows": folds.iter().map(|f| f.rows).collect::<Vec<_>>(),
        "correct": folds.iter().map(|f| f.correct).collect::<Vec<_>>(),
        "accuracy": folds.iter().map(|f| f.accuracy()).collect::<Vec<_>>(),
        "arcs": folds.iter().map(|f| f.arcs).collect::<Vec<_>>(),
        "mean": mean,
        "sd": sd,
    })
}

/// Prints an evaluation with its baselines and, for a cross-validation, the folds: text, or
/// one JSON object (the pooled matrix's fields, `baselines`, `cv`, `seconds`).
#[expect(
    clippy::too_many_lines,
    reason = "not split yet (issue 31 §8): the evaluation report as text or one JSON object"
)]
fn report(
    source: &str,
    m: &ConfusionMatrix,
    baselines: &[Baseline],
    cv: Option<(&CrossValidation, CvRun)>,
    json: bool,
    t0: std::time::Instant,
) -> Result<()> {
    let secs = t0.elapsed().as_secs_f64();
    let fold_of = |algo: &str| {
        cv.as_ref()
            .and_then(|(c, _)| c.baselines.iter().find(|b| b.algo == algo))
            .map(|b| &b.folds)
    };
    if json {
        let mut v = serde_json::to_value(m).map_err(|e| Error::internal(e.to_string()))?;
        let bl: Vec<serde_json::Value> = baselines
            .iter()
            .map(|b| {
                let mut j = serde_json::to_value(b.confusion.to_matrix())
                    .unwrap_or(serde_json::Value::Null);
                if let Some(o) = j.as_object_mut() {
                    o.insert("algo".into(), serde_json::json!(b.algo));
                    o.insert("arcs".into(), serde_json::json!(b.arcs));
                    if let Some(f) = fold_of(&b.algo) {
                        o.insert("folds".into(), folds_json(f));
                    }
                }
                j
            })
            .collect();
        if let Some(o) = v.as_object_mut() {
            o.insert("baselines".into(), serde_json::json!(bl));
            if let Some((c, run)) = &cv {
                let mut f = folds_json(&c.folds);
                if let Some(fo) = f.as_object_mut() {
                    fo.insert("folds".into(), serde_json::json!(c.folds.len()));
                    fo.insert("stratified_by".into(), serde_json::json!(run.stratified_by));
                    fo.insert("seed".into(), serde_json::json!(run.seed));
                    fo.insert(
                        "structure".into(),
                        serde_json::json!(if run.relearned { "relearned" } else { "fixed" }),
                    );
                }
                o.insert("cv".into(), f);
            }
            o.insert("seconds".into(), serde_json::json!(secs));
        }
        print_json(&v)?;
        return Ok(());
    }
    match &cv {
        Some((c, run)) => {
            outln!(
                "{} on {} rows of {}: {}-fold cross-validation (stratified by {}, seed {}; \
                 {}): pooled accuracy {:.4}",
                m.target,
                m.rows(),
                source,
                c.folds.len(),
                run.stratified_by,
                run.seed,
                if run.relearned {
                    "structure relearned per fold"
                } else {
                    "structure fixed"
                },
                m.accuracy()
            );
            let acc: Vec<String> = c
                .folds
                .iter()
                .map(|f| format!("{:.4}", f.accuracy()))
                .collect();
            let (mean, sd) = fold_mean_sd(&c.folds);
            outln!("  per fold: {}", acc.join(" "));
            outln!("  mean {mean:.4}, standard deviation {sd:.4}");
        }
        None => outln!(
            "{} on {} test rows of {}: accuracy {:.4}",
            m.target,
            m.rows(),
            source,
            m.accuracy()
        ),
    }
    if !baselines.is_empty() {
        outln!(
            "  baselines on the same {}:",
            if cv.is_some() { "folds" } else { "split" }
        );
        for b in baselines {
            let folds = fold_of(&b.algo)
                .map(|f| {
                    let (mean, sd) = fold_mean_sd(f);
                    format!(", per fold mean {mean:.4} sd {sd:.4}")
                })
                .unwrap_or_default();
            outln!(
                "    {:<4} accuracy {:.4}{folds} ({} arcs)",
                b.algo,
                b.confusion.accuracy(),
                b.arcs
            );
        }
    }
    let w = m.states.iter().map(String::len).max().unwrap_or(4).max(9);
    let header: Vec<String> = m.states.iter().map(|s| format!("{s:>w$}")).collect();
    outln!(
        "  {:<w$}  {}   accuracy{}",
        "true\\pred",
        header.join(" "),
        if cv.is_some() { " (pooled)" } else { "" }
    );
    let per = m.per_state();
    for (i, s) in m.states.iter().enumerate() {
        let cells: Vec<String> = m.counts[i].iter().map(|c| format!("{c:>w$}")).collect();
        let acc = per[i].map_or("-".to_string(), |x| format!("{x:.4}"));
        outln!("  {s:<w$}  {}   {acc}", cells.join(" "));
    }
    Ok(())
}
