//! `bnlab learn --data D.csv --algo ALGO [--score S] [--root NODE] [--order A,B,..]
//! [--max-parents K] [--restarts R] [--perturb P] [--tenure T] [--max-no-improve M]
//! [--start DAG.dot|NET.bif] [--max-iter I] [--weights mi|score] [--alpha A] [--max-cond K]
//! [--orient standard|conservative|majority] [--beam W] [--depth D] [--seed S]
//! [--forbid A-B,..] [--require A-B,..] [--truth NET.bif] [-o OUT.bif|OUT.dot]`
//!
//! `-o OUT.dot` writes the structure; `-o OUT.bif` writes it with maximum-likelihood CPTs
//! (uniform rows for parent configurations that never occur).

use std::path::{Path, PathBuf};
use std::time::Instant;

use bnlab::data::dataset::Dataset;
use bnlab::io_util::write_string_atomic;
use bnlab::learn::{Algo, LearnContext, Opt, OptValue};
use bnlab::network::bayesnet::BayesNet;
use bnlab::network::bif::{self, write_bif};
use bnlab::network::compare::compare;
use bnlab::network::dag::Dag;
use bnlab::network::dot::{read_structure, write_dot};
use bnlab::score::Scorer;
use bnlab::{Error, Result};

use super::learner::LearnerArgs;
use super::output::{outln, print_json};

/// Arguments of `learn`.
#[derive(clap::Args, Debug)]
pub struct LearnArgs {
    /// Data (CSV of state labels).
    #[arg(long)]
    pub data: PathBuf,
    /// The learner, its score, constraints and parameters.
    #[command(flatten)]
    pub learner: LearnerArgs,
    /// Root node of the MWST (mwst, k2, gs-mwst).
    #[arg(long)]
    pub root: Option<String>,
    /// Node order for k2, comma separated (every node once).
    #[arg(long)]
    pub order: Option<String>,
    /// Random restarts (tabu, gs-mwst).
    #[arg(long)]
    pub restarts: Option<usize>,
    /// Start DAG for hill climbing, a `.dot` or `.bif` file over the data's nodes (hc).
    #[arg(long)]
    pub start: Option<PathBuf>,
    /// Maximum number of moves (hc; default: until a local optimum).
    #[arg(long)]
    pub max_iter: Option<usize>,
    /// Seed of the run.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Ground-truth network (BIF): report missing / extra / reversed arcs and SHD.
    #[arg(long)]
    pub truth: Option<PathBuf>,
    /// Write the learned network: `.dot` (structure) or `.bif` (with MLE parameters; with
    /// --missing em, EM's).
    #[arg(short = 'o', long = "output")]
    pub output: Option<PathBuf>,
    /// With --missing em (structural EM): at most this many structure searches.
    #[arg(long, default_value_t = 10)]
    pub em_rounds: usize,
    /// With --missing em: EM's tolerance on the log-likelihood's relative change.
    #[arg(long, default_value_t = 1e-6)]
    pub em_tol: f64,
    /// With --missing em: at most this many EM iterations per round.
    #[arg(long, default_value_t = 100)]
    pub em_iters: usize,
}

/// The true network's DAG moved onto `data`'s node order (for scoring the result only); a
/// node of the truth the data lack is an error naming it.
fn truth_on(truth: Option<&BayesNet>, data: &Dataset) -> Result<Option<Dag>> {
    truth
        .map(|net| {
            let net_names = net.names();
            net.dag.remap(&net_names, data.names(), |_, v| {
                data.require(&net_names[v])
                    .err()
                    .unwrap_or_else(|| Error::unknown("node", net_names[v].clone()))
            })
        })
        .transpose()
}

/// The learned DAG with maximum-likelihood CPTs (a configuration never seen gets the
/// uniform row): `fit`'s estimator, so its table-size limit applies
/// ([`bnlab::infer::fit::MAX_CPT_ENTRIES`]) instead of an allocation that aborts.
fn fitted(data: &Dataset, dag: &Dag) -> Result<BayesNet> {
    let mut net = bnlab::infer::fit::fit(data, dag, bnlab::infer::fit::Prior::Mle)?.net;
    net.name = "learned".into();
    Ok(net)
}

/// Writes the learned network by the output file's extension.
fn write_output(path: &Path, data: &Dataset, dag: &Dag) -> Result<()> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let text = match ext.as_deref() {
        Some("dot") | Some("gv") => write_dot("learned", data.names(), &dag.edges(), None),
        Some("bif") if data.has_gaussian() => {
            return Err(Error::bad_param(format!(
                "{}: BIF cannot hold Gaussian nodes; write a .dot structure and fit it with \
                 `bnlab fit --spec` for a mixed network",
                path.display()
            )))
        }
        Some("bif") => write_bif(&fitted(data, dag)?),
        _ => {
            return Err(Error::bad_param(format!(
                "{}: output must end in .bif or .dot",
                path.display()
            )))
        }
    };
    write_string_atomic(path, &text)
}

/// Reads a start DAG (DOT or BIF) and maps its nodes onto the data's by name.
fn start_dag(path: &Path, data: &Dataset) -> Result<Dag> {
    let (names, dag) = read_structure(path)?;
    let not_a_column = |n: &str| {
        Error::inconsistent(format!(
            "{}: start DAG node '{n}' is not a column of the data",
            path.display()
        ))
    };
    // Every node, not only the arcs' endpoints, must be a column.
    if let Some(n) = names.iter().find(|n| data.index_of(n).is_none()) {
        return Err(not_a_column(n));
    }
    dag.remap(&names, data.names(), |_, v| not_a_column(&names[v]))
}

/// Builds the algorithm with the options that apply to it.
fn algo(a: &LearnArgs, data: &Dataset) -> Result<Algo> {
    let mut algo = a.learner.algo()?;
    for (opt, given) in [
        (Opt::Root, a.root.is_some()),
        (Opt::Order, a.order.is_some()),
        (Opt::Restarts, a.restarts.is_some()),
        (Opt::Start, a.start.is_some()),
        (Opt::MaxIter, a.max_iter.is_some()),
    ] {
        algo.refuse(opt, given)?;
    }
    let root = a.root.as_deref().map(|r| data.require(r)).transpose()?;
    let order = a
        .order
        .as_deref()
        .map(|o| {
            o.split(',')
                .map(|s| data.require(s.trim()))
                .collect::<Result<Vec<usize>>>()
        })
        .transpose()?;
    let start = a
        .start
        .as_deref()
        .map(|path| start_dag(path, data))
        .transpose()?;
    // Resolved above, so that a bad name is reported before any learner field is set.
    let given = [
        root.map(|index| OptValue::Node {
            index,
            name: data.name(index).to_string(),
        })
        .map(|v| (Opt::Root, v)),
        order.map(|o| (Opt::Order, OptValue::Nodes(o))),
        a.restarts.map(|r| (Opt::Restarts, OptValue::Count(r))),
        start.map(|d| (Opt::Start, OptValue::Dag(d))),
        a.max_iter.map(|m| (Opt::MaxIter, OptValue::Count(m))),
    ];
    algo.set_options(&given.into_iter().flatten().collect::<Vec<_>>())?;
    // `--perturb` without `--restarts` is refused by the learner's own check (it sizes the
    // restarts, `TabuParams::check`, `GsMwstParams::check`).
    algo.check()?;
    Ok(algo)
}

/// `learn --missing em`: structural EM ([`bnlab::learn::structural_em`]) on the data with
/// their empty cells kept: a discrete CSV, or with --spec the raw mixed CSV prepared by the
/// node specs ([`super::learner::LearnerArgs::read_incomplete`]).
#[expect(
    clippy::too_many_lines,
    reason = "reading, the run, the output file and the text and JSON reports of one command, in order"
)]
fn run_structural_em(a: &LearnArgs, json: bool) -> Result<()> {
    use bnlab::learn::structural_em::{check_learner, search, structural_em, StructuralEmOptions};
    let opts = StructuralEmOptions {
        max_rounds: a.em_rounds,
        em: bnlab::infer::em::EmOptions {
            tol: a.em_tol,
            max_iter: a.em_iters,
        },
    };
    let truth = a.truth.as_ref().map(bif::read_bif).transpose()?;
    let inc = a.learner.read_incomplete(&a.data)?;
    let data = inc.data();
    let kind = a.learner.score_kind()?.for_data(data)?;
    let algo = algo(a, data)?;
    check_learner(&algo)?;
    let constraints = a.learner.constraints(data)?;
    let true_dag = truth_on(truth.as_ref(), data)?;
    let t = Instant::now();
    let r = structural_em(
        &inc,
        bnlab::infer::fit::Prior::Mle,
        &opts,
        &mut search(&algo, kind, &constraints, a.seed),
    )?;
    let seconds = t.elapsed().as_secs_f64();
    let names = data.names();
    let edges = r.dag.edges();
    let cmp = true_dag.as_ref().map(|t| compare(&r.dag, t)).transpose()?;
    if let Some(out) = &a.output {
        let ext = out
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        let text = match ext.as_deref() {
            Some("dot") | Some("gv") => write_dot("learned", names, &edges, None),
            Some("bif") => {
                let mut net = r.fit.fitted.net.clone();
                net.name = "learned".into();
                write_bif(&net)
            }
            _ => {
                return Err(Error::bad_param(format!(
                    "{}: output must end in .bif or .dot",
                    out.display()
                )))
            }
        };
        write_string_atomic(out, &text)?;
    }
    let ll = r.fit.log_likelihood.last().copied().unwrap_or(f64::NAN);
    if json {
        let mut v = serde_json::json!({
            "algo": algo.name(),
            "missing": "em",
            "nodes": names,
            "edges": edges.iter().map(|&(x, y)| [&names[x], &names[y]]).collect::<Vec<_>>(),
            "seconds": seconds,
            "score_kind": kind.name(),
            "rows": data.rows(),
            "incomplete_rows": r.fit.incomplete_rows,
            "missing_cells": inc.missing_cells(),
            "converged": r.converged,
            "rounds": r.rounds.iter().map(|x| serde_json::json!({
                "arcs": x.arcs,
                "changed": x.changed,
                "log_likelihood": x.log_likelihood,
                "em_iterations": x.em_iterations,
            })).collect::<Vec<_>>(),
            "log_likelihood": ll,
            "log_likelihood_per_iteration": r.fit.log_likelihood,
        });
        if let Some(c) = &cmp {
            v["truth"] = c.to_json(names);
        }
        print_json(&v)?;
    } else {
        outln!(
            "{} by structural EM on {} ({} rows, {} with missing cells, {} nodes): {} arcs, {} round(s){}, log-likelihood {ll:.4}, {seconds:.3} s",
            algo.name(),
            a.data.display(),
            data.rows(),
            r.fit.incomplete_rows,
            data.n(),
            edges.len(),
            r.rounds.len(),
            if r.converged { "" } else { " (budget spent, structure still changing)" },
        );
        for (i, x) in r.rounds.iter().enumerate() {
            outln!(
                "  round {}: {} arcs, {} changed, log-likelihood {:.4} ({} EM iterations)",
                i + 1,
                x.arcs,
                x.changed,
                x.log_likelihood,
                x.em_iterations
            );
        }
        for &(x, y) in &edges {
            outln!("  {} -> {}", names[x], names[y]);
        }
        if let Some(c) = &cmp {
            for l in super::output::truth_lines(c, names) {
                outln!("{l}");
            }
        }
    }
    Ok(())
}

/// Runs `learn`.
pub fn run(a: &LearnArgs, json: bool) -> Result<()> {
    if a.learner.missing == bnlab::data::Missing::Em {
        return run_structural_em(a, json);
    }
    let kind = a.learner.score_kind()?;
    let truth = a.truth.as_ref().map(bif::read_bif).transpose()?;
    // The truth is for scoring the result only: the data are read as they are (not with the
    // truth's states or node order), so giving it never changes what is learned.
    let data = a.learner.read_data(&a.data, None)?;
    let kind = kind.for_data(&data)?;
    let true_dag = truth_on(truth.as_ref(), &data)?;
    for w in bnlab::data::csv::continuous_warnings(&data) {
        eprintln!("warning: {w}");
    }
    if let Some(note) = bnlab::score::counts::sparse_counting_note(&data) {
        eprintln!("note: {note}");
    }
    let algo = algo(a, &data)?;
    if let Some(note) = a.learner.score_note(&algo) {
        eprintln!("note: {note}");
    }
    let constraints = a.learner.constraints(&data)?;
    if let Some(note) = algo
        .learner()
        .long_run_note(data.n(), data.rows(), constraints.max_parents)
    {
        eprintln!("{note}");
    }
    let scorer = Scorer::new(&data, kind);
    let mut ctx = LearnContext::new(&scorer, &constraints)?;
    ctx.seed = a.seed;
    let t = Instant::now();
    let r = algo.learn(&ctx)?;
    let seconds = t.elapsed().as_secs_f64();
    let names = data.names();
    let edges = r.dag.edges();
    let cmp = true_dag.as_ref().map(|t| compare(&r.dag, t)).transpose()?;
    let diff = cmp.as_ref().map(|c| c.to_json(names));
    if let Some(out) = &a.output {
        write_output(out, &data, &r.dag)?;
    }
    if json {
        let mut v = serde_json::json!({
            "algo": algo.name(),
            "nodes": names,
            "edges": edges.iter().map(|&(x, y)| [&names[x], &names[y]]).collect::<Vec<_>>(),
            "score": r.score,
            "seconds": seconds,
            "score_kind": kind.name(),
            "iterations": r.iterations,
        });
        if !r.undirected.is_empty() {
            v["undirected"] = serde_json::json!(r
                .undirected
                .iter()
                .map(|&(x, y)| [&names[x], &names[y]])
                .collect::<Vec<_>>());
        }
        if let Some(order) = &r.order {
            v["order"] = serde_json::json!(order.iter().map(|&x| &names[x]).collect::<Vec<_>>());
        }
        if let Some(d) = diff {
            v["truth"] = d;
        }
        print_json(&v)?;
    } else {
        outln!(
            "{} on {} ({} rows, {} nodes): {} arcs, {} = {:.4}, {:.3} s",
            algo.name(),
            a.data.display(),
            data.rows(),
            data.n(),
            edges.len(),
            kind,
            r.score,
            seconds
        );
        for &(x, y) in &edges {
            outln!("  {} -> {}", names[x], names[y]);
        }
        for &(x, y) in &r.undirected {
            outln!("  {} -- {}", names[x], names[y]);
        }
        if let Some(c) = &cmp {
            for l in super::output::truth_lines(c, names) {
                outln!("{l}");
            }
        }
    }
    Ok(())
}
