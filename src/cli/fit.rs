//! `bnlab fit --data D.csv --network DAG.bif [--prior mle|bdeu:ESS|k:ALPHA] -o FITTED.bif`
//!
//! With `--spec SPEC.ron` the data are a raw mixed CSV, prepared by the node specs (as
//! `learn --spec`), and the structure is fitted as a mixed network
//! ([`bnlab::infer::clg_fit::fit_clg`]): `-o NET.ron` writes the `ClgNet` file
//! ([`bnlab::network::clg`]), `-o NET.bif` a BIF when no node is Gaussian, and
//! `--fit-out PREP.ron` the fitted preparation, which `evaluate --apply` and later runs
//! apply to new rows unchanged.

use std::path::{Path, PathBuf};

use bnlab::data::dataset::Dataset;
use bnlab::infer::clg_fit::{fit_clg, ClgFitOptions, ClgFitted};
use bnlab::infer::fit::{fit, log_likelihood, Prior};
use bnlab::network::clg::{ClgNetwork, LocalModel};
use bnlab::network::{bif, dot, Dag};
use bnlab::{Error, Result};

use super::output::{outln, print_json};

/// Arguments of `fit`.
#[derive(clap::Args, Debug)]
pub struct FitArgs {
    /// Data (CSV of state labels, one column per node; with --spec a raw mixed CSV).
    #[arg(long)]
    pub data: PathBuf,
    /// The structure: a network (BIF; its CPTs are ignored) or a DOT digraph.
    #[arg(long)]
    pub network: PathBuf,
    /// mle | bdeu[:ESS] | k:ALPHA (a constant pseudo-count)
    #[arg(long, default_value = "mle")]
    pub prior: String,
    /// Empty cells in the data: `error`, `drop` (remove rows with an empty cell,
    /// reporting how many on stderr) or `em` (keep them: EM for the CPTs, the
    /// log-likelihood of every iteration reported; with --spec every node must be discrete
    /// or discretized, and the output BIF).
    #[arg(long, default_value = "error", value_parser = bnlab::data::Missing::parse)]
    pub missing: bnlab::data::Missing,
    /// With --missing em: stop when the log-likelihood's relative change is at most this.
    #[arg(long, default_value_t = 1e-6)]
    pub em_tol: f64,
    /// With --missing em: at most this many EM iterations (M-steps).
    #[arg(long, default_value_t = 100)]
    pub em_iters: usize,
    /// Node specs (RON, as `learn --spec` and `discretize --spec`, or `auto`): the data are
    /// then a raw mixed CSV prepared by them, and Gaussian nodes (`model: Gaussian`) are
    /// fitted as conditional linear Gaussian nodes into a mixed network (`-o NET.ron`).
    #[arg(long)]
    pub spec: Option<PathBuf>,
    /// Seed of the preparation's mixtures with --spec (as `discretize --seed`).
    #[arg(long, default_value_t = 1, requires = "spec")]
    pub prep_seed: u64,
    /// With --spec: write the fitted preparation (RON) here, for `evaluate --apply` to
    /// transform test rows exactly as the training rows were.
    #[arg(long, requires = "spec")]
    pub fit_out: Option<PathBuf>,
    /// Output network: BIF; with --spec `.ron` (a mixed network, needed for Gaussian nodes)
    /// or `.bif`.
    #[arg(short = 'o', long = "out")]
    pub out: PathBuf,
}

/// The output format of `fit --spec`, by the extension of `-o`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum OutFormat {
    Ron,
    Bif,
}

fn out_format(path: &Path) -> Result<OutFormat> {
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
    {
        Some("ron") => Ok(OutFormat::Ron),
        Some("bif") => Ok(OutFormat::Bif),
        _ => Err(Error::bad_param(format!(
            "{}: with --spec the output must end in .ron (a mixed network) or .bif",
            path.display()
        ))),
    }
}

/// The structure file: node names, DAG, network name and, for BIF, the declared network.
fn read_structure(
    path: &Path,
) -> Result<(Vec<String>, Dag, String, Option<bnlab::network::BayesNet>)> {
    let is_dot = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("dot") || e.eq_ignore_ascii_case("gv"));
    let stem = path
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("fitted")
        .to_string();
    if is_dot {
        let (names, dag) = dot::read_structure(path)?;
        return Ok((names, dag, stem, None));
    }
    let net = bif::read_bif(path)?;
    let name = if net.name.is_empty() || net.name == "unknown" {
        stem
    } else {
        net.name.clone()
    };
    Ok((net.names(), net.dag.clone(), name, Some(net)))
}

/// Runs `fit`.
pub fn run(a: &FitArgs, json: bool) -> Result<()> {
    super::output::distinct_outputs(&[("-o", Some(&a.out)), ("--fit-out", a.fit_out.as_deref())])?;
    if let Some(spec) = &a.spec {
        if a.missing == bnlab::data::Missing::Em {
            return run_spec_em(a, spec, json);
        }
        return run_spec(a, spec, json);
    }
    let prior = Prior::parse(&a.prior)?;
    let (names, dag, name, net) = read_structure(&a.network)?;
    if a.missing == bnlab::data::Missing::Em {
        let inc = bnlab::data::missing::Incomplete::read(&a.data, net.as_ref().map(|n| n as _))?
            .aligned_to(&names)?;
        return run_em(a, prior, &names, &dag, name, &inc, json);
    }
    let data = a
        .missing
        .read_discrete(&a.data, net.as_ref().map(|n| n as _), |m| {
            eprintln!("warning: {m}")
        })?
        .into_aligned(&names)?;
    for w in bnlab::data::csv::continuous_warnings(&data) {
        eprintln!("warning: {w}");
    }
    if let Some(note) = bnlab::score::counts::sparse_counting_note(&data) {
        eprintln!("note: {note}");
    }
    write_bif_fit(a, prior, &names, &dag, name, &data, json)
}

/// `fit --spec --missing em`: the raw mixed CSV prepared by the specs with its empty cells
/// kept (a row missing a node is a missing cell; one missing only some columns of a
/// multi-column node got their conditional mean), then EM for the CPTs ([`run_em`]). EM
/// gives CPTs: the output is BIF, and a Gaussian node is refused, naming it.
fn run_spec_em(a: &FitArgs, spec: &Path, json: bool) -> Result<()> {
    let prior = Prior::parse(&a.prior)?;
    if out_format(&a.out)? != OutFormat::Bif {
        return Err(Error::bad_param(format!(
            "{}: fit --missing em writes CPTs: the output must end in .bif",
            a.out.display()
        )));
    }
    let (names, dag, name, _) = read_structure(&a.network)?;
    let prep = super::learner::prepare_file(&a.data, spec, a.missing, a.prep_seed)?;
    check_prepared_names(a, spec, &names, &prep.data)?;
    let inc = bnlab::data::missing::Incomplete::from_flags(prep.data, &prep.missing)?
        .aligned_to(&names)?;
    run_em(a, prior, &names, &dag, name, &inc, json)?;
    if let Some(p) = &a.fit_out {
        bnlab::io_util::write_string_atomic(p, &prep.prepared.to_ron()?)?;
    }
    Ok(())
}

/// An error unless every node of the structure file is a node the specs prepare.
fn check_prepared_names(a: &FitArgs, spec: &Path, names: &[String], data: &Dataset) -> Result<()> {
    for n in names {
        if data.index_of(n).is_none() {
            return Err(Error::Unknown {
                kind: "node",
                name: n.clone(),
                hint: Some(format!(
                    "{} names it, but the specs ({}) prepare {}",
                    a.network.display(),
                    spec.display(),
                    data.names().join(", ")
                )),
            });
        }
    }
    Ok(())
}

/// `fit --missing em`: EM for the CPTs of `dag` from `inc` (the data with their missing
/// cells, over `names`) ([`bnlab::infer::em`]); writes the BIF and reports the
/// log-likelihood per iteration.
fn run_em(
    a: &FitArgs,
    prior: Prior,
    names: &[String],
    dag: &Dag,
    name: String,
    inc: &bnlab::data::missing::Incomplete,
    json: bool,
) -> Result<()> {
    let opts = bnlab::infer::em::EmOptions {
        tol: a.em_tol,
        max_iter: a.em_iters,
    };
    opts.check()?;
    let mut r = bnlab::infer::em::em(inc, dag, prior, &opts)?;
    r.fitted.net.name = name;
    bnlab::io_util::write_string_atomic(&a.out, &bif::write_bif(&r.fitted.net))?;
    let data = inc.data();
    let ll = r.log_likelihood.last().copied().unwrap_or(f64::NAN);
    if json {
        let mut unseen = serde_json::Map::new();
        for (n, &u) in names.iter().zip(&r.fitted.unseen) {
            unseen.insert(n.clone(), serde_json::json!(u));
        }
        print_json(&serde_json::json!({
            "out": a.out.display().to_string(),
            "prior": prior.to_string(),
            "missing": "em",
            "rows": data.rows(),
            "incomplete_rows": r.incomplete_rows,
            "missing_cells": inc.missing_cells(),
            "patterns": r.groups,
            "nodes": names,
            "free_parameters": r.fitted.net.free_parameters(),
            "log_likelihood": ll,
            "iterations": r.iterations,
            "converged": r.converged,
            "log_likelihood_per_iteration": r.log_likelihood,
            "objective_per_iteration": r.objective,
            "unseen": unseen,
        }))?;
    } else {
        outln!(
            "fitted {} nodes ({} free parameters) by EM on {} rows ({} with missing cells, {} missing cells, {} patterns) with prior {prior}; wrote {}",
            names.len(),
            r.fitted.net.free_parameters(),
            data.rows(),
            r.incomplete_rows,
            inc.missing_cells(),
            r.groups,
            a.out.display()
        );
        outln!(
            "  {} after {} iteration(s) (tolerance {}, budget {})",
            if r.converged { "converged" } else { "stopped" },
            r.iterations,
            opts.tol,
            opts.max_iter
        );
        for (i, x) in r.log_likelihood.iter().enumerate() {
            outln!("  iteration {i}: log-likelihood {x:.6}");
        }
        for (n, &u) in names.iter().zip(&r.fitted.unseen) {
            if u > 0 {
                outln!("  {n}: {u} parent configuration(s) never seen (uniform)");
            }
        }
    }
    Ok(())
}

/// Fits the CPTs of `dag` on the discrete `data` (aligned to `names`), writes the BIF and
/// reports.
fn write_bif_fit(
    a: &FitArgs,
    prior: Prior,
    names: &[String],
    dag: &Dag,
    name: String,
    data: &Dataset,
    json: bool,
) -> Result<()> {
    let mut fitted = fit(data, dag, prior)?;
    fitted.net.name = name;
    bnlab::io_util::write_string_atomic(&a.out, &bif::write_bif(&fitted.net))?;
    let ll = log_likelihood(&fitted.net, data)?;
    if json {
        let mut unseen = serde_json::Map::new();
        for (n, &u) in names.iter().zip(&fitted.unseen) {
            unseen.insert(n.clone(), serde_json::json!(u));
        }
        let mut v = serde_json::json!({
            "out": a.out.display().to_string(),
            "prior": prior.to_string(),
            "rows": data.rows(),
            "nodes": names,
            "free_parameters": fitted.net.free_parameters(),
            "log_likelihood": if ll.is_finite() { serde_json::json!(ll) } else { serde_json::Value::Null },
            "unseen": unseen,
        });
        if a.spec.is_some() {
            v["format"] = "bif".into();
            v["gaussian"] = serde_json::json!([]);
            v["ridged"] = serde_json::json!([]);
            v["fit_out"] = serde_json::json!(a.fit_out.as_ref().map(|p| p.display().to_string()));
        }
        print_json(&v)?;
    } else {
        outln!(
            "fitted {} nodes ({} free parameters) on {} rows with prior {prior}; wrote {}",
            names.len(),
            fitted.net.free_parameters(),
            data.rows(),
            a.out.display()
        );
        outln!("  log-likelihood {ll:.4}");
        for (n, &u) in names.iter().zip(&fitted.unseen) {
            if u > 0 {
                outln!("  {n}: {u} parent configuration(s) never seen (uniform)");
            }
        }
    }
    Ok(())
}

/// `fit --spec`: prepare the raw rows by the specs, fit the mixed network (or, for `-o
/// .bif` without Gaussian nodes, the CPTs), write it and the fitted preparation.
fn run_spec(a: &FitArgs, spec: &Path, json: bool) -> Result<()> {
    let prior = Prior::parse(&a.prior)?;
    let format = out_format(&a.out)?;
    let (names, dag, name, _) = read_structure(&a.network)?;
    let prep = super::learner::prepare_file(&a.data, spec, a.missing, a.prep_seed)?;
    check_prepared_names(a, spec, &names, &prep.data)?;
    let data = prep.data.into_aligned(&names)?;
    let gaussian: Vec<String> = data
        .gaussian_nodes()
        .into_iter()
        .map(|v| data.name(v).to_string())
        .collect();
    if format == OutFormat::Bif && !gaussian.is_empty() {
        return Err(Error::bad_param(format!(
            "{}: BIF cannot hold Gaussian nodes ({}); write the mixed network as .ron",
            a.out.display(),
            gaussian.join(", ")
        )));
    }
    let write_prep = || -> Result<()> {
        if let Some(p) = &a.fit_out {
            bnlab::io_util::write_string_atomic(p, &prep.prepared.to_ron()?)?;
        }
        Ok(())
    };
    if format == OutFormat::Bif {
        write_prep()?;
        return write_bif_fit(a, prior, &names, &dag, name, &data, json);
    }
    let fitted = fit_clg(&data, &dag, prior, &ClgFitOptions::default())?;
    let mut raw = fitted.net.net().clone();
    raw.name = name;
    let net = raw.validate()?;
    bnlab::io_util::write_string_atomic(&a.out, &net.to_ron()?)?;
    write_prep()?;
    report_clg(a, prior, &net, &fitted, &gaussian, data.rows(), json)?;
    Ok(())
}

/// Free parameters of a mixed network: per configuration `r - 1` probabilities of a
/// discrete node; `d` intercepts, `d × P` coefficients and `d (d + 1) / 2` covariance
/// entries of a Gaussian node; per cell a mean and a covariance of the `P` parent columns
/// of a Mixture node.
pub fn clg_free_parameters(net: &ClgNetwork) -> usize {
    (0..net.n())
        .map(|v| {
            let q = net.configs(v);
            let p = net.parent_columns(v);
            match &net.node(v).model {
                LocalModel::Table { .. } => q * (net.cardinality(v).unwrap_or(1) - 1),
                LocalModel::Gaussian { .. } => {
                    let d = net.dims(v).unwrap_or(1);
                    q * (d + d * p + d * (d + 1) / 2)
                }
                LocalModel::Mixture { .. } => {
                    let r = net.cardinality(v).unwrap_or(1);
                    q * (r - 1) + q * r * (p + p * (p + 1) / 2)
                }
            }
        })
        .sum()
}

/// The text or JSON report of a mixed fit; ridged fits are warnings on stderr either way.
fn report_clg(
    a: &FitArgs,
    prior: Prior,
    net: &ClgNetwork,
    fitted: &ClgFitted,
    gaussian: &[String],
    rows: usize,
    json: bool,
) -> Result<()> {
    let describe = |r: &bnlab::infer::clg_fit::RidgedFit| -> String {
        let at = match (&r.configuration, r.assignment.is_empty()) {
            (None, _) => " (the fit pooled over all rows, for unseen configurations)".into(),
            (Some(_), true) => String::new(),
            (Some(_), false) => format!(
                " given {}",
                r.assignment
                    .iter()
                    .map(|(p, s)| format!("{p}={s}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        };
        let state = r
            .state
            .as_ref()
            .map_or(String::new(), |s| format!(" (state {s})"));
        format!(
            "node '{}'{at}{state}: covariance ridged (near-singular on {} rows)",
            r.node, r.rows
        )
    };
    for r in &fitted.ridged {
        eprintln!("warning: {}", describe(r));
    }
    let names = net.names();
    let ll = fitted.log_likelihood;
    let free = clg_free_parameters(net);
    if json {
        let mut unseen = serde_json::Map::new();
        for (n, u) in names.iter().zip(&fitted.unseen) {
            unseen.insert(n.clone(), serde_json::json!(u.len()));
        }
        let ridged: Vec<serde_json::Value> = fitted
            .ridged
            .iter()
            .map(|r| {
                let mut given = serde_json::Map::new();
                for (p, s) in &r.assignment {
                    given.insert(p.clone(), serde_json::json!(s));
                }
                serde_json::json!({
                    "node": r.node,
                    "configuration": r.configuration,
                    "assignment": given,
                    "state": r.state,
                    "rows": r.rows,
                    "message": describe(r),
                })
            })
            .collect();
        print_json(&serde_json::json!({
            "out": a.out.display().to_string(),
            "prior": prior.to_string(),
            "rows": rows,
            "nodes": names,
            "free_parameters": free,
            "log_likelihood": if ll.is_finite() { serde_json::json!(ll) } else { serde_json::Value::Null },
            "unseen": unseen,
            "format": "clg",
            "gaussian": gaussian,
            "ridged": ridged,
            "fit_out": a.fit_out.as_ref().map(|p| p.display().to_string()),
        }))?;
    } else {
        outln!(
            "fitted {} nodes ({} Gaussian, {free} free parameters) on {rows} rows with prior {prior}; wrote {}",
            names.len(),
            gaussian.len(),
            a.out.display()
        );
        if let Some(p) = &a.fit_out {
            outln!("  fitted preparation: {}", p.display());
        }
        outln!("  log-likelihood {ll:.4}");
        for (v, u) in fitted.unseen.iter().enumerate() {
            if u.is_empty() {
                continue;
            }
            let what = match &net.node(v).model {
                LocalModel::Table { .. } => "parent configuration(s) never seen (uniform)",
                LocalModel::Gaussian { .. } => {
                    "parent configuration(s) never seen (the regression pooled over all rows)"
                }
                LocalModel::Mixture { .. } => {
                    "(configuration, state) cell(s) never seen (the Gaussian of all rows)"
                }
            };
            outln!("  {}: {} {what}", names[v], u.len());
        }
        if !fitted.ridged.is_empty() {
            outln!("  {} ridged fit(s) (see the warnings)", fitted.ridged.len());
        }
    }
    Ok(())
}
