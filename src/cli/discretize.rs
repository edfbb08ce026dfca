//! `bnlab discretize --data RAW.csv [--spec SPEC.ron|auto | --apply PREP.ron] -o DISCRETE.csv
//! [--fit-out PREP.ron] [--weights W.csv] [--seed S] [--missing error|drop]`

use std::io::Write;
use std::path::PathBuf;

use bnlab::data::csv::write_discrete_file;
use bnlab::data::Dataset;
use bnlab::data::Missing;
use bnlab::prep::pipeline::{NodeReport, NodeTransform};
use bnlab::prep::spec::default_specs;
use bnlab::prep::{prepare, read_specs, Preparation, Prepared};
use bnlab::{Error, Result};

use super::output::{outln, print_json};

/// Arguments of `discretize`.
#[derive(clap::Args, Debug)]
pub struct DiscretizeArgs {
    /// Raw data: CSV of numeric and label columns.
    #[arg(long)]
    pub data: PathBuf,
    /// Node specs: a RON list, the same syntax as a session's `nodes`, or `auto` (the
    /// TUI's defaults for the file; also when neither --spec nor --apply is given).
    #[arg(long, conflicts_with = "apply")]
    pub spec: Option<PathBuf>,
    /// Apply a fitted preparation (written by --fit-out) to the data instead of fitting one.
    #[arg(long)]
    pub apply: Option<PathBuf>,
    /// Save what was fitted (per node its columns, PCA, boundaries or mixture) as RON.
    #[arg(long, conflicts_with = "apply")]
    pub fit_out: Option<PathBuf>,
    /// Empty cells: `error`, or `drop` (remove rows with an empty cell, reporting how many).
    #[arg(long, default_value = "error", value_parser = Missing::parse)]
    pub missing: Missing,
    /// Output: CSV of state labels, one column per node.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Also write the weights of every continuous node as columns `node=state`
    /// (soft weights, or 0/1 for hard nodes).
    #[arg(long)]
    pub weights: Option<PathBuf>,
    /// Seed of the mixtures' initialisations.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

/// Runs `discretize`.
pub fn run(a: &DiscretizeArgs, json: bool) -> Result<()> {
    super::output::distinct_outputs(&[
        ("-o", Some(&a.output)),
        ("--fit-out", a.fit_out.as_deref()),
        ("--weights", a.weights.as_deref()),
    ])?;
    let missing = a.missing;
    let (table, dropped) = missing.read_table(&a.data)?;
    let p = match &a.apply {
        Some(path) => {
            let prepared = Prepared::read(path)?;
            let data = prepared.apply(&table)?;
            Preparation {
                reports: applied_reports(&prepared, &data),
                missing: vec![Vec::new(); prepared.nodes.len()],
                prepared,
                data,
                warnings: table.warnings.clone(),
            }
        }
        None => {
            let specs = match &a.spec {
                Some(p) if p.as_os_str() != "auto" => read_specs(p)?,
                _ => default_specs(&table),
            };
            prepare(&table, &specs, a.seed)?
        }
    };
    write_discrete_file(&p.data, &a.output)?;
    if let Some(out) = &a.fit_out {
        bnlab::io_util::write_string_atomic(out, &p.prepared.to_ron()?)?;
    }
    let mut p = p;
    if let Some(w) = Missing::report(&a.data.display().to_string(), dropped) {
        p.warnings.insert(0, w);
    }
    if let Some(w) = &a.weights {
        write_weights(&p, w)?;
    }
    for w in &p.warnings {
        eprintln!("warning: {w}");
    }
    if json {
        print_json(&serde_json::json!({
            "rows": p.data.rows(),
            "output": a.output.display().to_string(),
            "weights": a.weights.as_ref().map(|w| w.display().to_string()),
            "fit_out": a.fit_out.as_ref().map(|w| w.display().to_string()),
            "applied": a.apply.as_ref().map(|w| w.display().to_string()),
            "dropped_rows": dropped,
            "nodes": p.reports,
            "warnings": p.warnings,
        }))?;
    } else {
        outln!(
            "{} rows, {} nodes -> {}",
            p.data.rows(),
            p.data.n(),
            a.output.display()
        );
        for r in &p.reports {
            let mut line = format!(
                "  {:<12} {:>3} states  {}",
                r.name,
                r.states.len(),
                r.method
            );
            if r.kind == "continuous" {
                line.push_str(&format!("  {} col -> {} dim", r.columns.len(), r.dims));
            }
            if let Some(v) = r.variance_kept {
                line.push_str(&format!(" ({:.1}% variance)", 100.0 * v));
            }
            if let Some(f) = r.soft {
                line.push_str(&format!("  soft {f}"));
            }
            if !r.empty_states.is_empty() {
                line.push_str(&format!("  {} empty", r.empty_states.len()));
            }
            outln!("{line}");
        }
    }
    Ok(())
}

/// Writes the weights of the continuous nodes as CSV columns `node=state`.
fn write_weights(p: &Preparation, path: &std::path::Path) -> Result<()> {
    let data = &p.data;
    let nodes: Vec<usize> = p
        .reports
        .iter()
        .enumerate()
        .filter(|(_, r)| r.kind == "continuous")
        .map(|(v, _)| v)
        .collect();
    bnlab::io_util::write_atomic(path, |f| {
        let io = |e: std::io::Error| Error::io(path, e);
        let mut w = std::io::BufWriter::new(f);
        let header: Vec<String> = nodes
            .iter()
            .flat_map(|&v| {
                data.states(v)
                    .iter()
                    .map(move |s| format!("{}={}", data.name(v), s))
            })
            .collect();
        writeln!(w, "{}", header.join(",")).map_err(io)?;
        let mut line = String::new();
        for r in 0..data.rows() {
            line.clear();
            for &v in &nodes {
                let k = data.cardinality(v);
                for s in 0..k {
                    let x = match data.soft(v) {
                        Some(m) => m[[r, s]],
                        None => f64::from(u8::from(data.codes(v).get(r) == s)),
                    };
                    if !line.is_empty() {
                        line.push(',');
                    }
                    line.push_str(&x.to_string());
                }
            }
            line.push('\n');
            w.write_all(line.as_bytes()).map_err(io)?;
        }
        w.flush().map_err(io)
    })
}

/// Reports of a preparation applied (not fitted) to `data`: states and their counts.
fn applied_reports(prepared: &Prepared, data: &Dataset) -> Vec<NodeReport> {
    prepared
        .nodes
        .iter()
        .enumerate()
        .map(|(v, n)| {
            let k = data.cardinality(v);
            let mut counts = vec![0usize; k];
            for r in 0..data.rows() {
                counts[data.codes(v).get(r)] += 1;
            }
            let (kind, columns, dims, variance_kept, soft) = match &n.transform {
                NodeTransform::Discrete { column, .. } => {
                    ("discrete", vec![column.clone()], 1, None, None)
                }
                NodeTransform::Continuous {
                    columns, pca, soft, ..
                } => (
                    "continuous",
                    columns.clone(),
                    pca.as_ref().map_or(columns.len(), |p| p.dims()),
                    pca.as_ref().map(|p| p.variance_kept()),
                    *soft,
                ),
                NodeTransform::Gaussian { columns, pca, .. } => (
                    "gaussian",
                    columns.clone(),
                    pca.as_ref().map_or(columns.len(), |p| p.dims()),
                    pca.as_ref().map(|p| p.variance_kept()),
                    None,
                ),
            };
            let states = data.states(v).to_vec();
            NodeReport {
                name: n.name.clone(),
                kind: kind.into(),
                columns,
                dims,
                variance_kept,
                method: "applied".into(),
                empty_states: states
                    .iter()
                    .zip(&counts)
                    .filter(|(_, &c)| c == 0)
                    .map(|(s, _)| s.clone())
                    .collect(),
                counts,
                states,
                soft,
                bic: Vec::new(),
                one_state: None,
            }
        })
        .collect()
}
