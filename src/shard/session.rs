//! A session's learning step run as shards (SLURM array tasks) and merged back.
//!
//! The shards run on the session's prepared training data; their parts carry a fingerprint
//! over the data file's bytes, the learning settings and the preparation (node specs, split,
//! seed), so a merge into a session whose settings changed since is refused. The merged
//! matrix is the one [`compute::learn_stage`] gives on one machine (the same aggregation in
//! plan order), so the session then passes `replay --check`.

use std::path::Path;

use crate::data::dataset::Dataset;
use crate::ensemble::EnsembleSpec;
use crate::session::compute::{self, Computed};
use crate::session::finished::FinishedRuns;
use crate::session::Session;
use crate::shard::merge::Merged;
use crate::shard::part::PartHeader;
use crate::shard::run::{shard_header, ShardSource};
use crate::shard::split::Shard;
use crate::{Error, Result};

/// What besides the spec made the session's learning data: node specs, split, seed and
/// the missing-value rule (when not the default).
pub fn preparation(s: &Session) -> serde_json::Value {
    let mut p = serde_json::json!({
        "nodes": s.nodes,
        "split": s.split,
        "seed": s.seed,
    });
    // The missing-value rule changes the rows learned from; only when not the default, so
    // the parts of a session without it hash as before.
    if !s.missing.is_default() {
        p["missing"] = s.missing.name().into();
    }
    p
}

/// The session's learning data, spec, data hash, preparation and part header for `shard`.
pub struct ShardInput {
    /// The prepared training data.
    pub data: Dataset,
    /// The ensemble spec of the learning settings.
    pub spec: EnsembleSpec,
    /// SHA-256 of the data file.
    pub data_sha256: String,
    /// What besides the spec made the data ([`preparation`]).
    pub preparation: serde_json::Value,
    /// The session file, for the header.
    pub source: String,
    /// The header of the shard's part.
    pub header: PartHeader,
}

impl ShardInput {
    /// What the shard's runs are planned from ([`crate::shard::run_shard`]'s input).
    pub fn as_source(&self) -> ShardSource<'_> {
        ShardSource {
            data: &self.data,
            spec: &self.spec,
            data_sha256: &self.data_sha256,
            preparation: &self.preparation,
            source: &self.source,
            em: None,
        }
    }
}

/// Prepares the session in `base` for running (or checking) shard `shard` of its plan.
pub fn shard_input(s: &Session, base: &Path, source: &str, shard: Shard) -> Result<ShardInput> {
    let loaded = compute::load_data(s, base)?;
    let prepared = compute::prepare_stage(s, base, &loaded.table)?;
    let data = prepared.prep.data;
    let spec = compute::ensemble_spec(s, &data)?;
    let preparation = preparation(s);
    let header = shard_header(
        &ShardSource {
            data: &data,
            spec: &spec,
            data_sha256: &loaded.sha256,
            preparation: &preparation,
            source,
            em: None,
        },
        shard,
    )?;
    Ok(ShardInput {
        data,
        spec,
        data_sha256: loaded.sha256,
        preparation,
        source: source.to_string(),
        header,
    })
}

/// The learning step's result (edge matrix, runs, and which runs a partial merge holds)
/// taken from `merged`,
/// for the session `s` whose prepared training data is `data` (its file hashing to
/// `data_sha256`). Refused when the parts are from another plan than the session's
/// settings give, or incomplete without `allow_partial`.
pub fn merged_learning(
    s: &Session,
    data: &Dataset,
    data_sha256: &str,
    merged: &Merged,
    allow_partial: bool,
) -> Result<compute::Learned> {
    let spec = compute::ensemble_spec(s, data)?;
    let expected = shard_header(
        &ShardSource {
            data,
            spec: &spec,
            data_sha256,
            preparation: &preparation(s),
            source: "",
            em: None,
        },
        Shard { index: 0, count: 1 },
    )?
    .fingerprint;
    if let Some(what) = expected.mismatch(&merged.header.fingerprint) {
        return Err(Error::inconsistent(format!(
            "the parts are from another plan than the session '{}': {what}",
            s.name
        )));
    }
    if !merged.complete() && !allow_partial {
        return Err(merged.missing_error());
    }
    let l = s
        .learning
        .as_ref()
        .ok_or_else(|| Error::no_data("the session has no learning settings"))?;
    Ok(compute::Learned {
        matrix: merged.matrix(l.weighting, l.counting)?,
        runs: (merged.plan.runs.len(), merged.finished()),
        // A partial merge's session replays the runs it holds, as a cancelled job's does.
        finished_runs: FinishedRuns::of_outcomes(&merged.outcomes),
    })
}

/// Computes the session's results with the learning step taken from `merged` (see
/// [`merged_learning`]).
pub fn compute_merged(
    s: &Session,
    base: &Path,
    merged: &Merged,
    allow_partial: bool,
) -> Result<Computed> {
    let sha = compute::file_sha256(&compute::resolve(base, &s.data.path))?;
    // The merged runs are the learning stage: it and the threshold are computed whatever
    // the stored results held; the fit only when it was current before (a new DAG makes it
    // stale, as a learning job's result does in the TUI).
    let stale = s
        .results
        .as_ref()
        .and_then(|r| r.stale)
        .map(|x| x.max(crate::session::model::Stage::Fit));
    compute::compute_all_with(s, base, stale, |s, data| {
        merged_learning(s, data, &sha, merged, allow_partial)
    })
}
