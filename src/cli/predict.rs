//! `bnlab predict (--session S.ron | --bundle D) --data NEW.csv [--target T] [--evidence
//! A,B,...] [-o OUT.csv] [--unknown-labels error|missing] [--json]`

use std::path::{Path, PathBuf};

use bnlab::infer::predict::Prediction;
use bnlab::prep::observe::UnknownLabel;
use bnlab::session::{self, compute};
use bnlab::{Error, Result};

use super::output::{outln, print_json};

/// Arguments of `predict`.
#[derive(clap::Args, Debug)]
pub struct PredictArgs {
    /// A computed session: the network and preparation its results store (else its DAG
    /// refitted on its training rows, with a warning).
    #[arg(long, required_unless_present = "bundle", conflicts_with = "bundle")]
    pub session: Option<PathBuf>,
    /// An export bundle directory (`bnlab export`: network and prep.json) instead of a
    /// session: no session or training file is read.
    #[arg(long)]
    pub bundle: Option<PathBuf>,
    /// New raw rows: the columns the session's nodes were built from (empty cell = missing).
    #[arg(long)]
    pub data: PathBuf,
    /// The node to predict (default: the session's evaluation target).
    #[arg(long)]
    pub target: Option<String>,
    /// Only these nodes are evidence (comma-separated): only their columns are read, and a
    /// file without the columns of other nodes is fine (default: the session's evidence
    /// nodes, where a node without columns is left out when it cannot affect the target).
    #[arg(long, value_delimiter = ',')]
    pub evidence: Option<Vec<String>>,
    /// Write the per-row predictions here (CSV) instead of stdout.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// A label a discrete node was not fitted with: `error` (naming the cell) or `missing`
    /// (that node is missing evidence in that row, with a warning).
    #[arg(long, default_value = "error")]
    pub unknown_labels: String,
}

/// Where `predict` takes its model from.
#[derive(Debug, Clone, Copy)]
pub enum ModelFrom<'a> {
    /// A session file.
    Session(&'a Path),
    /// An export bundle directory.
    Bundle(&'a Path),
}

/// The model applied to the rows of `data`: predictions of `target` (default: the model's
/// target) from `evidence` (default: the model's evidence nodes).
pub fn predict_file(
    from: ModelFrom,
    data: &Path,
    target: Option<&str>,
    evidence: Option<&[String]>,
    unknown: UnknownLabel,
) -> Result<Prediction> {
    let model = match from {
        ModelFrom::Session(path) => {
            let s = session::load(path)?;
            let base = bnlab::session::compute::session_base(path);
            compute::session_model(&s, &base)?
        }
        ModelFrom::Bundle(dir) => bnlab::session::bundle::read_bundle(dir)?,
    };
    model.predict(data, target, evidence, unknown)
}

/// The summary lines: rows, gaps, accuracy and the confusion matrix.
pub fn summary_lines(p: &Prediction) -> Vec<String> {
    let mut out = vec![format!(
        "{} rows ({} with missing evidence), target {}, {} distinct posterior computations",
        p.posteriors.len(),
        p.rows_with_gaps,
        p.target,
        p.distinct
    )];
    if let Some(c) = &p.confusion {
        out.push(format!(
            "accuracy {:.1}% on {} rows with a true {}",
            100.0 * c.accuracy(),
            c.rows(),
            p.target
        ));
        let width = c.states.iter().map(String::len).max().unwrap_or(4).max(6);
        let mut head = format!("{:>width$}", "true\\pred");
        for s in &c.states {
            head.push_str(&format!(" {s:>width$}"));
        }
        out.push(head);
        for (s, row) in c.states.iter().zip(&c.counts) {
            let mut l = format!("{s:>width$}");
            for n in row {
                l.push_str(&format!(" {n:>width$}"));
            }
            out.push(l);
        }
    }
    out
}

/// Runs `predict`.
pub fn run(a: &PredictArgs, json: bool) -> Result<()> {
    let unknown = match a.unknown_labels.as_str() {
        "error" => UnknownLabel::Error,
        "missing" => UnknownLabel::Missing,
        x => {
            return Err(Error::bad_param(format!(
                "--unknown-labels: '{x}' is not 'error' or 'missing'"
            )))
        }
    };
    let from = match (&a.session, &a.bundle) {
        (_, Some(d)) => ModelFrom::Bundle(d),
        (Some(s), None) => ModelFrom::Session(s),
        (None, None) => {
            return Err(Error::bad_param(
                "predict needs --session S.ron or --bundle D",
            ))
        }
    };
    let p = predict_file(
        from,
        &a.data,
        a.target.as_deref(),
        a.evidence.as_deref(),
        unknown,
    )?;
    if let Some(o) = &a.output {
        bnlab::io_util::write_atomic(o, |f| p.write_csv(f).map_err(|e| Error::io(o, e)))?;
    }
    for w in &p.warnings {
        eprintln!("warning: {w}");
    }
    if json {
        let mut v = serde_json::json!({
            "target": p.target,
            "states": p.states,
            "rows": p.posteriors.len(),
            "rows_with_missing_evidence": p.rows_with_gaps,
            "evidence": p.evidence,
            "requisite": p.requisite,
            "distinct": p.distinct,
            "confusion": p.confusion,
            "output": a.output.as_ref().map(|o| o.display().to_string()),
            "warnings": p.warnings,
        });
        if a.output.is_none() {
            v["predictions"] = (0..p.posteriors.len())
                .map(|r| {
                    serde_json::json!({
                        "line": p.lines[r],
                        "posterior": p.posteriors[r],
                        "predicted": p.states[p.predicted[r]],
                        "truth": p.truth.as_ref().and_then(|t| t[r]).map(|t| p.states[t].clone()),
                        "correct": p.correct(r),
                    })
                })
                .collect::<Vec<_>>()
                .into();
        }
        print_json(&v)?;
        return Ok(());
    }
    match &a.output {
        Some(o) => {
            outln!("predictions -> {}", o.display());
            for l in summary_lines(&p) {
                outln!("{l}");
            }
        }
        None => {
            // The table on stdout (pipe it), the summary on stderr.
            p.write_csv(std::io::stdout().lock())
                .map_err(|e| Error::io("<stdout>", e))?;
            for l in summary_lines(&p) {
                eprintln!("{l}");
            }
        }
    }
    Ok(())
}
