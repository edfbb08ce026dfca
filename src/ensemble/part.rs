//! Shards and part files: an ensemble split over machines (SLURM array tasks), one part file
//! per shard.
//!
//! **Assignment.** Run `i` of the plan belongs to shard `i mod N`. Shards differ by at most
//! one run, and since the plan nests restarts inside roots inside resamples inside subsets,
//! striding spreads every root, resample and subset over all shards (contiguous blocks would
//! give one shard all the expensive large-subset runs).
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
//! line) that merge reads when present and never compares.
//!
//! **Fingerprint.** Three SHA-256 hashes: of the data file's bytes, of the learner settings
//! (the ensemble spec, the node names and states as read, and for sessions the preparation
//! settings) and of the expanded plan (every run's subset, resample, root, restart and seed;
//! it also catches a bnlab whose plan expansion changed). Merge refuses a part whose hashes
//! differ from the others' and names which one differs.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::ensemble::plan::{EnsembleSpec, RunPlan};
use crate::ensemble::runner::{EnsembleResult, Outcome};
use crate::error::Location;
use crate::{Error, Result};

/// The part file format version.
pub const PART_FORMAT: u32 = 1;

/// Shard `index` (0-based) of `count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// This shard, 0-based.
    pub index: usize,
    /// Number of shards.
    pub count: usize,
}

impl Shard {
    /// Parses `K/N` (0 <= K < N).
    pub fn parse(text: &str) -> Result<Shard> {
        let bad = || Error::bad_param(format!("--shard '{text}' is not K/N with 0 <= K < N"));
        let (k, n) = text.split_once('/').ok_or_else(bad)?;
        let index: usize = k.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }

    /// The shard of a SLURM array task: `SLURM_ARRAY_TASK_ID - SLURM_ARRAY_TASK_MIN` of
    /// `SLURM_ARRAY_TASK_COUNT`, with `var` looking the variables up. When the array is a
    /// subset (a resubmission of missing shards with `--array=1,3`), the shard count is taken
    /// from `BNLAB_SHARDS` and the shard from the task id alone.
    pub fn from_slurm(var: impl Fn(&str) -> Option<String>) -> Result<Shard> {
        let get = |name: &str| -> Result<usize> {
            let v = var(name).ok_or_else(|| {
                Error::bad_param(format!(
                    "--shard auto: {name} is not set (is this a SLURM array task?)"
                ))
            })?;
            v.trim().parse().map_err(|_| {
                Error::bad_param(format!("--shard auto: {name}='{v}' is not a number"))
            })
        };
        let id = get("SLURM_ARRAY_TASK_ID")?;
        if let Some(n) = var("BNLAB_SHARDS") {
            let count: usize = n
                .trim()
                .parse()
                .map_err(|_| Error::bad_param(format!("BNLAB_SHARDS='{n}' is not a number")))?;
            if id >= count {
                return Err(Error::bad_param(format!(
                    "--shard auto: task id {id} is not below BNLAB_SHARDS={count}"
                )));
            }
            return Ok(Shard { index: id, count });
        }
        let min = get("SLURM_ARRAY_TASK_MIN")?;
        let count = get("SLURM_ARRAY_TASK_COUNT")?;
        if id < min || id - min >= count || count == 0 {
            return Err(Error::bad_param(format!(
                "--shard auto: task id {id} is outside the array (min {min}, count {count})"
            )));
        }
        Ok(Shard {
            index: id - min,
            count,
        })
    }

    /// The run indices of this shard in a plan of `runs` runs.
    pub fn runs(&self, runs: usize) -> Vec<usize> {
        (self.index..runs).step_by(self.count).collect()
    }
}

/// Hex SHA-256 of bytes.
pub fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// The SHA-256 of a plan as the fingerprint takes it.
pub fn plan_sha256(plan: &RunPlan) -> Result<String> {
    let planned = serde_json::to_string(&serde_json::json!({
        "subsets": plan.subsets,
        "runs": plan.runs,
    }))
    .map_err(|e| Error::internal(format!("fingerprint: {e}")))?;
    Ok(sha256_hex(planned.as_bytes()))
}

/// The plan's fingerprint: what a part must share with the others to be merged.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Fingerprint {
    /// SHA-256 of the data file's bytes.
    pub data_sha256: String,
    /// SHA-256 of the learner settings (spec, node names and states, preparation).
    pub settings_sha256: String,
    /// SHA-256 of the expanded plan.
    pub plan_sha256: String,
}

impl Fingerprint {
    /// The fingerprint of `plan`, expanded from `spec` on nodes `names` with `states`, for
    /// data whose file hashes to `data_sha256`; `preparation` is whatever else made the data
    /// (a session's node specs and split; `null` for a plain CSV).
    pub fn new(
        data_sha256: &str,
        spec: &EnsembleSpec,
        names: &[String],
        states: &[Vec<String>],
        preparation: &serde_json::Value,
        plan: &RunPlan,
    ) -> Result<Fingerprint> {
        let json = |v: serde_json::Value| -> Result<String> {
            serde_json::to_string(&v).map_err(|e| Error::internal(format!("fingerprint: {e}")))
        };
        let settings = json(serde_json::json!({
            "spec": spec,
            "names": names,
            "states": states,
            "preparation": preparation,
        }))?;
        Ok(Fingerprint {
            data_sha256: data_sha256.to_string(),
            settings_sha256: sha256_hex(settings.as_bytes()),
            plan_sha256: plan_sha256(plan)?,
        })
    }

    /// One hash of the three.
    pub fn combined(&self) -> String {
        sha256_hex(
            format!(
                "{}\n{}\n{}",
                self.data_sha256, self.settings_sha256, self.plan_sha256
            )
            .as_bytes(),
        )
    }

    /// What differs between `self` (expected) and `other`, in words, or `None`.
    pub fn mismatch(&self, other: &Fingerprint) -> Option<String> {
        let mut d = Vec::new();
        if self.data_sha256 != other.data_sha256 {
            d.push(format!(
                "the data file differs (sha256 {} vs {})",
                short(&other.data_sha256),
                short(&self.data_sha256)
            ));
        }
        if self.settings_sha256 != other.settings_sha256 {
            d.push(format!(
                "the learner settings differ (sha256 {} vs {})",
                short(&other.settings_sha256),
                short(&self.settings_sha256)
            ));
        }
        if self.plan_sha256 != other.plan_sha256 {
            d.push(format!(
                "the run plan differs (sha256 {} vs {})",
                short(&other.plan_sha256),
                short(&self.plan_sha256)
            ));
        }
        (!d.is_empty()).then(|| d.join("; "))
    }
}

fn short(h: &str) -> &str {
    &h[..h.len().min(12)]
}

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
            Error::parse(Location::new(file, line).field(field), msg)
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
                if v.len() % 2 != 0 || v.iter().any(|&x| x >= n) {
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

/// Runs shard `shard` of the plan of `spec` on `data` and returns its part and the engine's
/// result. `data_sha256` is the hash of the data file's bytes, `preparation` what else made
/// `data` (see [`Fingerprint::new`]), `source` the data's origin for the header.
#[allow(clippy::too_many_arguments)]
pub fn run_shard(
    data: &crate::data::dataset::Dataset,
    spec: &EnsembleSpec,
    data_sha256: &str,
    preparation: &serde_json::Value,
    source: &str,
    shard: Shard,
    options: &crate::ensemble::RunOptions,
    events: Option<std::sync::mpsc::Sender<crate::ensemble::Event>>,
    cancel: Option<&std::sync::atomic::AtomicBool>,
) -> Result<(Part, EnsembleResult)> {
    let names = data.names().to_vec();
    let header = shard_header(data, spec, data_sha256, preparation, source, shard)?;
    let only = shard.runs(header.runs);
    let result =
        crate::ensemble::run_ensemble_only(data, spec, options, Some(&only), events, cancel)?;
    debug_assert_eq!(names, header.names);
    let part = Part::from_result(header, &result)?;
    Ok((part, result))
}

/// The header of shard `shard` of the plan of `spec` on `data` (see [`run_shard`]).
pub fn shard_header(
    data: &crate::data::dataset::Dataset,
    spec: &EnsembleSpec,
    data_sha256: &str,
    preparation: &serde_json::Value,
    source: &str,
    shard: Shard,
) -> Result<PartHeader> {
    let names = data.names().to_vec();
    let states: Vec<Vec<String>> = (0..data.n()).map(|v| data.states(v).to_vec()).collect();
    let plan = spec.plan(&names)?;
    let fingerprint = Fingerprint::new(data_sha256, spec, &names, &states, preparation, &plan)?;
    Ok(PartHeader {
        bnlab_part: PART_FORMAT,
        bnlab: env!("CARGO_PKG_VERSION").to_string(),
        fingerprint,
        shard,
        runs: plan.runs.len(),
        source: source.to_string(),
        names,
        spec: spec.clone(),
    })
}
