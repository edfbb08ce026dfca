//! Part files: what one shard of a plan writes.
//!
//! **Format.** A part is JSON lines: a header line (format version, the plan's fingerprint,
//! shard K of N, node names and the ensemble spec, so merging needs neither the data nor the
//! command line), one line per run of the shard in run-index order (`i`, `seed`, `score`,
//! the DAG's arcs as a flat list of subset-local node indices `[from, to, from, to, ...]`,
//! `und` the undirected edges of a CPDAG result the same way, or `failed` with the error),
//! and a trailer line `{"end": runs}` that marks the file complete. Why JSON lines and not a
//! binary format: a run on 200 nodes with ~300 arcs takes ~2 KB (10 000 runs: ~20 MB, far
//! from gigabytes; a binary u16 encoding would halve that, not change its order), the lines
//! read with any tool (`jq`, `grep`), a truncated file is detected by its missing trailer,
//! and scores keep every bit (serde_json writes the shortest decimal that reads back as the
//! same f64).
//!
//! **Identity.** A part holds only what is a function of the plan and the shard, so
//! re-running a shard gives a byte-identical file. Wall-clock seconds per run are not: they
//! go to a sidecar `PART.times` (JSON lines `{"i": .., "seconds": ..}` and a `{"wall": ..}`
//! line) that merge reads when present and never compares. While a shard runs, it appends
//! to a progress file `PART.partial` (its first line, then `{"i": ..}` per ended run;
//! [`crate::shard::run::run_to_file`] writes it, [`crate::shard::slurm::status`] reads it).

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::ensemble::plan::EnsembleSpec;
use crate::ensemble::runner::{EnsembleResult, Outcome};
use crate::error::Location;
use crate::shard::fingerprint::{EmSettings, Fingerprint};
use crate::shard::split::Shard;
use crate::{Error, Result};

/// The part file format version.
pub const PART_FORMAT: u32 = 1;

/// The first line of a part file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PartHeader {
    /// Part format version ([`PART_FORMAT`]).
    pub bnlab_part: u32,
    /// bnlab version that wrote it (informational).
    pub bnlab: String,
    /// The plan's fingerprint.
    pub fingerprint: Fingerprint,
    /// Which shard.
    pub shard: Shard,
    /// Runs in the whole plan.
    pub runs: usize,
    /// Where the data came from (a CSV path or a session file; informational).
    pub source: String,
    /// Node names of the data, in order.
    pub names: Vec<String>,
    /// The ensemble spec the plan was expanded from.
    pub spec: EnsembleSpec,
    /// With `--missing em`: structural EM's options in every run (absent without EM, so the
    /// parts of a complete-data plan read and hash as before).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub em: Option<EmSettings>,
}

/// A score, kept exact; non-finite values (which JSON numbers cannot hold) as text.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
enum Score {
    Number(f64),
    Text(String),
}

impl Score {
    fn of(x: f64) -> Score {
        if x.is_finite() {
            Score::Number(x)
        } else {
            Score::Text(x.to_string())
        }
    }

    fn value(&self) -> Option<f64> {
        match self {
            Score::Number(x) => Some(*x),
            Score::Text(t) => t.parse().ok(),
        }
    }
}

/// One run of a part.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RunLine {
    i: usize,
    seed: u64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    score: Option<Score>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    arcs: Option<Vec<usize>>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    und: Vec<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    failed: Option<String>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct EndLine {
    end: usize,
}

/// One run as read from a part.
#[derive(Debug, Clone, PartialEq)]
pub struct PartRun {
    /// Run index in the plan.
    pub index: usize,
    /// The run's seed.
    pub seed: u64,
    /// What came out (`Done` with `seconds` 0, or `Failed`).
    pub outcome: Outcome,
}

/// A part file's content.
#[derive(Debug, Clone, PartialEq)]
pub struct Part {
    /// The header.
    pub header: PartHeader,
    /// The shard's runs in index order.
    pub runs: Vec<PartRun>,
}

fn flat(pairs: &[(usize, usize)]) -> Vec<usize> {
    pairs.iter().flat_map(|&(a, b)| [a, b]).collect()
}

impl Part {
    /// The part of a shard's result: the runs of `header.shard` (any other run must be
    /// `NotRun`).
    pub fn from_result(header: PartHeader, result: &EnsembleResult) -> Result<Part> {
        let mut runs = Vec::new();
        for i in header.shard.runs(result.plan.runs.len()) {
            let spec = &result.plan.runs[i];
            let outcome = match &result.outcomes[i] {
                Outcome::Done {
                    dag,
                    score,
                    undirected,
                    ..
                } => Outcome::Done {
                    dag: dag.clone(),
                    score: *score,
                    undirected: undirected.clone(),
                    seconds: 0.0,
                },
                Outcome::Failed(e) => Outcome::Failed(e.clone()),
                Outcome::Cancelled => Outcome::Failed("cancelled".into()),
                Outcome::NotRun => {
                    return Err(Error::inconsistent(format!(
                        "run {i} of shard {}/{} did not run",
                        header.shard.index, header.shard.count
                    )))
                }
            };
            runs.push(PartRun {
                index: i,
                seed: spec.seed,
                outcome,
            });
        }
        Ok(Part { header, runs })
    }

    /// The file text (deterministic: the same part gives the same bytes).
    pub fn to_text(&self) -> Result<String> {
        let mut out = json_line(&self.header)?;
        out.push('\n');
        for r in &self.runs {
            let line = match &r.outcome {
                Outcome::Done {
                    dag,
                    score,
                    undirected,
                    ..
                } => RunLine {
                    i: r.index,
                    seed: r.seed,
                    score: Some(Score::of(*score)),
                    arcs: Some(flat(&dag.edges())),
                    und: flat(undirected),
                    failed: None,
                },
                Outcome::Failed(e) => RunLine {
                    i: r.index,
                    seed: r.seed,
                    score: None,
                    arcs: None,
                    und: Vec::new(),
                    failed: Some(e.clone()),
                },
                Outcome::Cancelled | Outcome::NotRun => RunLine {
                    i: r.index,
                    seed: r.seed,
                    score: None,
                    arcs: None,
                    und: Vec::new(),
                    failed: Some("cancelled".into()),
                },
            };
            out.push_str(&json_line(&line)?);
            out.push('\n');
        }
        out.push_str(&json_line(&EndLine {
            end: self.runs.len(),
        })?);
        out.push('\n');
        Ok(out)
    }

    /// Parses part text; `file` labels errors (with the line number).
    #[expect(
        clippy::too_many_lines,
        reason = "one pass over the part's lines (header, runs, end) with the line number every error names"
    )]
    pub fn parse(file: &str, text: &str) -> Result<Part> {
        let err = |line: usize, field: &str, msg: String| {
            Error::part(Location::new(file, line).field(field), msg)
        };
        let mut lines = text.lines().enumerate();
        let (_, first) = lines
            .next()
            .ok_or_else(|| err(1, "header", "the part file is empty".into()))?;
        let header: PartHeader = serde_json::from_str(first)
            .map_err(|e| err(1, "header", format!("not a bnlab part header: {e}")))?;
        if header.bnlab_part != PART_FORMAT {
            return Err(err(
                1,
                "bnlab_part",
                format!(
                    "part format {} is not the one this bnlab reads ({PART_FORMAT})",
                    header.bnlab_part
                ),
            ));
        }
        let n = header.names.len();
        let plan_runs = header.runs;
        let expected = header.shard.runs(plan_runs);
        let mut runs = Vec::new();
        let mut ended = false;
        for (k, line) in lines {
            let ln = k + 1;
            if ended {
                return Err(err(ln, "end", "text after the end line".into()));
            }
            if line.starts_with("{\"end\"") {
                let e: EndLine = serde_json::from_str(line)
                    .map_err(|e| err(ln, "end", format!("bad end line: {e}")))?;
                if e.end != runs.len() {
                    return Err(err(
                        ln,
                        "end",
                        format!(
                            "the end line counts {} runs but {} precede it",
                            e.end,
                            runs.len()
                        ),
                    ));
                }
                ended = true;
                continue;
            }
            let r: RunLine = serde_json::from_str(line)
                .map_err(|e| err(ln, "run", format!("not a run line: {e}")))?;
            if expected.get(runs.len()) != Some(&r.i) {
                return Err(err(
                    ln,
                    "i",
                    format!(
                        "run {} is not the next run of shard {}/{} (expected {:?})",
                        r.i,
                        header.shard.index,
                        header.shard.count,
                        expected.get(runs.len())
                    ),
                ));
            }
            let pairs = |v: &[usize], field: &str| -> Result<Vec<(usize, usize)>> {
                if !v.len().is_multiple_of(2) || v.iter().any(|&x| x >= n) {
                    return Err(err(
                        ln,
                        field,
                        format!("not a list of node index pairs below {n}"),
                    ));
                }
                Ok(v.chunks(2).map(|c| (c[0], c[1])).collect())
            };
            let outcome = match (&r.failed, &r.arcs, &r.score) {
                (Some(e), _, _) => Outcome::Failed(e.clone()),
                (None, Some(arcs), Some(score)) => {
                    let arcs = pairs(arcs, "arcs")?;
                    let und = pairs(&r.und, "und")?;
                    // Over all nodes here; merge resizes it to the run's subset.
                    let dag = crate::network::dag::Dag::from_edges(n, &arcs)
                        .map_err(|_| err(ln, "arcs", "the arcs close a cycle".into()))?;
                    let score = score
                        .value()
                        .ok_or_else(|| err(ln, "score", "not a number".into()))?;
                    Outcome::Done {
                        dag: dag.into(),
                        score,
                        undirected: und,
                        seconds: 0.0,
                    }
                }
                _ => {
                    return Err(err(
                        ln,
                        "run",
                        "a run line needs arcs and score, or failed".into(),
                    ))
                }
            };
            runs.push(PartRun {
                index: r.i,
                seed: r.seed,
                outcome,
            });
        }
        if !ended {
            return Err(err(
                text.lines().count(),
                "end",
                "the part is truncated (no end line): the shard did not finish".into(),
            ));
        }
        if runs.len() != expected.len() {
            return Err(err(
                text.lines().count(),
                "end",
                format!(
                    "the part holds {} runs but shard {}/{} of {plan_runs} runs has {}",
                    runs.len(),
                    header.shard.index,
                    header.shard.count,
                    expected.len()
                ),
            ));
        }
        Ok(Part { header, runs })
    }

    /// Reads a part file.
    pub fn read(path: &Path) -> Result<Part> {
        let text = crate::io_util::read_text(path)?;
        Part::parse(&path.display().to_string(), &text)
    }

    /// Writes the part atomically, and its timing sidecar [`times_path`] from `result`.
    pub fn write(&self, path: &Path, result: &EnsembleResult) -> Result<()> {
        crate::io_util::write_string_atomic(path, &self.to_text()?)?;
        let mut t = String::new();
        for r in &self.runs {
            if let Some(Outcome::Done { seconds, .. }) = result.outcomes.get(r.index) {
                t.push_str(&format!("{{\"i\":{},\"seconds\":{seconds}}}\n", r.index));
            }
        }
        t.push_str(&format!("{{\"wall\":{}}}\n", result.seconds));
        crate::io_util::write_string_atomic(&times_path(path), &t)
    }
}

/// The timing sidecar of a part (`shard-0.part` -> `shard-0.part.times`).
pub fn times_path(part: &Path) -> PathBuf {
    let mut s = part.as_os_str().to_owned();
    s.push(".times");
    PathBuf::from(s)
}

/// The progress file a running shard appends to (`shard-0.part` -> `shard-0.part.partial`):
/// the header line, then one `{"i": ..}` line per finished run. Removed when the part is
/// written.
pub fn partial_path(part: &Path) -> PathBuf {
    let mut s = part.as_os_str().to_owned();
    s.push(".partial");
    PathBuf::from(s)
}

/// Sum of the per-run seconds and the wall time in a timing sidecar (`None` if unreadable).
pub fn read_times(part: &Path) -> Option<(f64, f64)> {
    let text = std::fs::read_to_string(times_path(part)).ok()?;
    let mut runs = 0.0;
    let mut wall = 0.0;
    for line in text.lines() {
        let v: serde_json::Value = serde_json::from_str(line).ok()?;
        if let Some(s) = v.get("seconds").and_then(|x| x.as_f64()) {
            runs += s;
        }
        if let Some(w) = v.get("wall").and_then(|x| x.as_f64()) {
            wall += w;
        }
    }
    Some((runs, wall))
}

/// One value as one JSON line (without the newline).
fn json_line<T: Serialize>(value: &T) -> Result<String> {
    serde_json::to_string(value).map_err(|e| Error::internal(format!("part file: {e}")))
}
