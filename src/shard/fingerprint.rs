//! The fingerprint of a plan, which every part of it carries.
//!
//! Three SHA-256 hashes: of the data file's bytes, of the learner settings (the ensemble
//! spec, the node names and states as read, structural EM's settings with `--missing em`,
//! and for sessions the preparation settings) and
//! of the expanded plan (every run's subset, resample, root, restart and seed; it also
//! catches a bnlab whose plan expansion changed). Merge refuses a part whose hashes differ
//! from the others' and names which one differs.

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::ensemble::plan::{EnsembleSpec, RunPlan};
use crate::{Error, Result};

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
    /// (a session's node specs and split; `null` for a plain CSV); `em` structural EM's
    /// settings when every run runs it (`ensemble --missing em`).
    pub fn new(
        data_sha256: &str,
        spec: &EnsembleSpec,
        names: &[String],
        states: &[Vec<String>],
        preparation: &serde_json::Value,
        em: Option<&EmSettings>,
        plan: &RunPlan,
    ) -> Result<Fingerprint> {
        let json = |v: serde_json::Value| -> Result<String> {
            serde_json::to_string(&v).map_err(|e| Error::internal(format!("fingerprint: {e}")))
        };
        let mut settings = serde_json::json!({
            "spec": spec,
            "names": names,
            "states": states,
            "preparation": preparation,
        });
        // Only with EM, so a complete-data plan hashes as it did before EM parts existed.
        if let Some(em) = em {
            settings["em"] = serde_json::to_value(em)
                .map_err(|e| Error::internal(format!("fingerprint: {e}")))?;
        }
        let settings = json(settings)?;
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

/// How a shard's runs ran structural EM (`ensemble --missing em --shard`): its rounds and
/// EM's tolerance and iteration budget, and the missing cells of the data. A part records
/// them in its header and its fingerprint, and merge refuses parts whose settings differ.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EmSettings {
    /// The missing-value rule (always `em`: only EM parts carry these settings).
    pub missing: crate::data::Missing,
    /// At most this many structure searches per run (`--em-rounds`).
    pub rounds: usize,
    /// EM's tolerance on the log-likelihood's relative change (`--em-tol`).
    pub tol: f64,
    /// At most this many EM iterations per round (`--em-iters`).
    pub iters: usize,
    /// Missing cells in the data (a function of the data file; informational).
    pub missing_cells: usize,
}

impl EmSettings {
    /// The settings of structural EM with `options` on `data`.
    pub fn of(
        options: &crate::learn::structural_em::StructuralEmOptions,
        data: &crate::data::missing::Incomplete,
    ) -> EmSettings {
        EmSettings {
            missing: crate::data::Missing::Em,
            rounds: options.max_rounds,
            tol: options.em.tol,
            iters: options.em.max_iter,
            missing_cells: data.missing_cells(),
        }
    }

    /// In words, for messages: `structural EM (rounds 10, tol 0.000001, iters 100)`.
    pub fn describe(em: Option<&EmSettings>) -> String {
        match em {
            Some(e) => format!(
                "structural EM (--em-rounds {}, --em-tol {}, --em-iters {})",
                e.rounds, e.tol, e.iters
            ),
            None => "no EM (complete data)".to_string(),
        }
    }
}
