//! `bnlab evaluate --network NET.bif --data TEST.csv --target NODE [--evidence-nodes A,B,..]`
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
use bnlab::prep::pipeline::NodeTransform;
use bnlab::prep::Prepared;
use bnlab::{Error, Result};

use super::output::print_json;

/// Arguments of `evaluate`.
#[derive(clap::Args, Debug)]
pub struct EvaluateArgs {
    /// The network: BIF, or `.ron` for a mixed network (from `fit --spec -o NET.ron`).
    #[arg(long)]
    pub network: PathBuf,
    /// Test data (CSV of state labels; columns are network variables and include the
    /// target); with --apply or --spec a raw mixed CSV.
    #[arg(long)]
    pub data: PathBuf,
    /// The variable to predict.
    #[arg(long)]
    pub target: String,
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
    #[arg(long, default_value = "error")]
    pub missing: String,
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
    let missing = bnlab::data::Missing::parse(&a.missing)?;
    if let Some(apply) = &a.apply {
        let prepared = Prepared::read(apply)?;
        let (table, dropped) = missing.read_table(&a.data)?;
        if let Some(m) = bnlab::data::Missing::report(&a.data.display().to_string(), dropped) {
            eprintln!("warning: {m}");
        }
        return prepared
            .apply(&table)
            .map_err(|e| e.map_message(|m| format!("{m} (applying {})", apply.display())));
    }
    let Some(spec) = &a.spec else {
        return Err(Error::internal("prepared_rows without --apply or --spec"));
    };
    let (table, dropped) = missing.read_table(&a.data)?;
    if let Some(m) = bnlab::data::Missing::report(&a.data.display().to_string(), dropped) {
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
            a.data.display(),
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

fn no_target(a: &EvaluateArgs) -> Error {
    Error::inconsistent(format!(
        "{}: no column '{}', so predictions cannot be evaluated",
        a.data.display(),
        a.target
    ))
}

/// A mixed network on prepared raw rows.
fn evaluate_mixed(a: &EvaluateArgs, net: &ClgNetwork) -> Result<Evaluated> {
    if a.apply.is_none() && a.spec.is_none() {
        return Err(Error::bad_param(format!(
            "{} is a mixed network (.ron): give --apply PREP.ron (the preparation saved by \
             `fit --fit-out`) or --spec SPEC.ron to prepare the raw rows of {}",
            a.network.display(),
            a.data.display()
        )));
    }
    let states_of = |name: &str| -> Option<Vec<String>> {
        let v = net.index_of(name)?;
        (!net.is_gaussian(v)).then(|| net.states(v).to_vec())
    };
    let data = prepared_rows(a, &states_of)?;
    let nodes = evidence_list(a);
    let c = classify_clg(net, &data, &a.target, nodes.as_deref())
        .map_err(|e| e.map_message(|m| format!("{}: {m}", a.network.display())))?;
    let truth = c.truth.as_ref().ok_or_else(|| no_target(a))?;
    let matrix =
        ConfusionMatrix::from_posteriors(&c.target, c.states.clone(), truth, &c.posteriors)?;
    let t = net.require(&a.target)?;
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
    let e = if is_mixed_network(&a.network) {
        let net = ClgNet::read(&a.network)?;
        evaluate_mixed(a, &net)?
    } else {
        let net = bif::read_bif(&a.network)?;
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
                    a.network.display()
                )));
            }
            d
        } else {
            bnlab::data::Missing::parse(&a.missing)?
                .read_discrete(&a.data, Some(&net), |m| eprintln!("warning: {m}"))?
        };
        let nodes = evidence_list(a);
        let c = classify(&net, &data, &a.target, nodes.as_deref())?;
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
        print_json(&v);
    } else {
        println!(
            "{} on {} rows of {}: accuracy {:.4}",
            m.target,
            m.rows(),
            a.data.display(),
            m.accuracy()
        );
        println!("  evidence: {}", e.evidence_nodes.join(", "));
        println!("  the target depends on: {}", e.requisite_nodes.join(", "));
        let w = m.states.iter().map(String::len).max().unwrap_or(4).max(9);
        let header: Vec<String> = m.states.iter().map(|s| format!("{s:>w$}")).collect();
        println!("  {:<w$}  {}   accuracy", "true\\pred", header.join(" "));
        let per = m.per_state();
        for (i, s) in m.states.iter().enumerate() {
            let cells: Vec<String> = m.counts[i].iter().map(|c| format!("{c:>w$}")).collect();
            let acc = per[i].map_or("-".to_string(), |x| format!("{x:.4}"));
            println!("  {s:<w$}  {}   {acc}", cells.join(" "));
        }
        println!("  mean posterior per true state:");
        for (i, s) in m.states.iter().enumerate() {
            let cells: Vec<String> = m.mean_posterior[i]
                .iter()
                .map(|p| format!("{p:>w$.4}"))
                .collect();
            println!("  {s:<w$}  {}", cells.join(" "));
        }
    }
    Ok(())
}
