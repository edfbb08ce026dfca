//! `bnlab discretize --data RAW.csv --spec SPEC.ron -o DISCRETE.csv [--weights W.csv] [--seed S]`

use std::io::Write;
use std::path::PathBuf;

use bnlab::data::csv::write_discrete_file;
use bnlab::data::mixed::MixedTable;
use bnlab::prep::{prepare, read_specs, Preparation};
use bnlab::{Error, Result};

use super::output::print_json;

/// Arguments of `discretize`.
#[derive(clap::Args, Debug)]
pub struct DiscretizeArgs {
    /// Raw data: CSV of numeric and label columns.
    #[arg(long)]
    pub data: PathBuf,
    /// Node specs: a RON list, the same syntax as a session's `nodes`.
    #[arg(long)]
    pub spec: PathBuf,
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
    let table = MixedTable::read(&a.data)?;
    let specs = read_specs(&a.spec)?;
    let p = prepare(&table, &specs, a.seed)?;
    write_discrete_file(&p.data, &a.output)?;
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
            "nodes": p.reports,
            "warnings": p.warnings,
        }));
    } else {
        println!(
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
            println!("{line}");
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
