//! SLURM job directories: the scripts that run an ensemble as a job array and merge it, and
//! the status of the shards from their part files.
//!
//! A directory `D` holds `slurm.json` (the job: shard count, the commands and the submitted
//! job ids), `ensemble.sbatch` (the array, one task per shard, each running `bnlab ensemble
//! ... --shard auto --part-out D/parts/shard-K.part`), `merge.sbatch` (submitted with
//! `--dependency=afterok:<array>`), `submit.sh` (both submissions, for users who do not use
//! `bnlab slurm --submit`), `parts/` and `logs/`. The merge job writes `D/result.json`.
//! Submitting (calling `sbatch`) is the CLI's business; this module only writes text.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::shard::part::{partial_path, Part};
use crate::{Error, Result};

/// The job description kept in `D/slurm.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SlurmJob {
    /// Number of shards (array tasks).
    pub shards: usize,
    /// The bnlab binary the scripts call (absolute).
    pub bnlab: String,
    /// Arguments of each shard after `bnlab` (the part is added by the script).
    pub shard_args: Vec<String>,
    /// Arguments of the merge after `bnlab`.
    pub merge_args: Vec<String>,
    /// `#SBATCH` options of both scripts (`--partition=P`, `--time=T`, ...).
    pub sbatch: Vec<String>,
    /// `#SBATCH` options of the array only (`--cpus-per-task=C`, `--mem=M`).
    pub array_sbatch: Vec<String>,
    /// Submitted jobs, oldest first.
    #[serde(default)]
    pub submitted: Vec<Submission>,
}

/// One submission: an array (possibly of some shards only) and its merge job.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Submission {
    /// The array job id.
    pub array: String,
    /// The shards it ran.
    pub shards: Vec<usize>,
    /// The merge job id.
    pub merge: String,
}

/// `D/slurm.json`.
pub fn job_path(dir: &Path) -> PathBuf {
    dir.join("slurm.json")
}

/// `D/parts/shard-K.part`.
pub fn part_path(dir: &Path, shard: usize) -> PathBuf {
    dir.join("parts").join(format!("shard-{shard}.part"))
}

/// Quotes a word for a POSIX shell (only when it needs it).
pub fn shell_quote(s: &str) -> String {
    if !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./:=,+%@".contains(c))
    {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

fn words(v: &[String]) -> String {
    v.iter()
        .map(|w| shell_quote(w))
        .collect::<Vec<_>>()
        .join(" ")
}

impl SlurmJob {
    /// Reads `D/slurm.json`.
    pub fn read(dir: &Path) -> Result<SlurmJob> {
        let p = job_path(dir);
        let text = crate::io_util::read_text(&p)?;
        serde_json::from_str(&text).map_err(|e| {
            Error::parse(
                crate::error::Location::new(p.display().to_string(), e.line()),
                format!("not a bnlab SLURM job description: {e}"),
            )
        })
    }

    /// Writes `D/slurm.json` atomically.
    pub fn write(&self, dir: &Path) -> Result<()> {
        let text = serde_json::to_string_pretty(self)
            .map_err(|e| Error::internal(format!("slurm.json: {e}")))?;
        crate::io_util::write_string_atomic(&job_path(dir), &(text + "\n"))
    }

    /// The array script. `dir` must be absolute (the tasks may start anywhere).
    pub fn ensemble_script(&self, dir: &Path) -> String {
        let d = dir.display().to_string();
        let mut s = String::from("#!/bin/bash\n");
        s.push_str("# bnlab ensemble as a SLURM job array: one task per shard (written by `bnlab slurm`).\n");
        s.push_str("#SBATCH --job-name=bnlab-ensemble\n");
        s.push_str(&format!("#SBATCH --array=0-{}\n", self.shards - 1));
        s.push_str(&format!(
            "#SBATCH --output={}\n",
            shell_quote(&format!("{d}/logs/shard-%a.out"))
        ));
        for o in self.sbatch.iter().chain(&self.array_sbatch) {
            s.push_str(&format!("#SBATCH {o}\n"));
        }
        s.push_str("set -euo pipefail\n");
        s.push_str(
            "# The shard count, so that a resubmission of some shards (--array=1,3) keeps it.\n",
        );
        s.push_str(&format!("export BNLAB_SHARDS={}\n", self.shards));
        s.push_str(&format!(
            "exec {} {} --threads \"${{SLURM_CPUS_PER_TASK:-1}}\" --shard auto --part-out {}/parts/shard-\"$SLURM_ARRAY_TASK_ID\".part\n",
            shell_quote(&self.bnlab),
            words(&self.shard_args),
            shell_quote(&d)
        ));
        s
    }

    /// The merge script (submit it with `--dependency=afterok:<array job id>`).
    pub fn merge_script(&self, dir: &Path) -> String {
        let d = dir.display().to_string();
        let mut s = String::from("#!/bin/bash\n");
        s.push_str(
            "# Merges the parts of the bnlab ensemble array into D/result.json; submit with\n",
        );
        s.push_str("# sbatch --dependency=afterok:<array job id> (written by `bnlab slurm`).\n");
        s.push_str("#SBATCH --job-name=bnlab-merge\n");
        s.push_str(&format!(
            "#SBATCH --output={}\n",
            shell_quote(&format!("{d}/logs/merge.out"))
        ));
        for o in &self.sbatch {
            s.push_str(&format!("#SBATCH {o}\n"));
        }
        s.push_str("set -euo pipefail\n");
        s.push_str(&format!(
            "{} --json {} --dir {} > {}.tmp\n",
            shell_quote(&self.bnlab),
            words(&self.merge_args),
            shell_quote(&d),
            shell_quote(&format!("{d}/result.json"))
        ));
        s.push_str(&format!(
            "mv {} {}\n",
            shell_quote(&format!("{d}/result.json.tmp")),
            shell_quote(&format!("{d}/result.json"))
        ));
        s
    }

    /// A shell script that submits the array and the merge after it.
    pub fn submit_script(&self, dir: &Path) -> String {
        let d = shell_quote(&dir.display().to_string());
        format!(
            "#!/bin/sh\n# Submits the array, then the merge after it (what `bnlab slurm --submit` does).\nset -e\narray=$(sbatch --parsable {d}/ensemble.sbatch)\nmerge=$(sbatch --parsable --dependency=afterok:\"${{array%%;*}}\" {d}/merge.sbatch)\necho \"array $array, merge $merge\"\n"
        )
    }

    /// Writes `slurm.json`, the three scripts and the `parts/` and `logs/` directories.
    pub fn write_dir(&self, dir: &Path) -> Result<()> {
        for sub in ["parts", "logs"] {
            let p = dir.join(sub);
            std::fs::create_dir_all(&p).map_err(|e| Error::io(&p, e))?;
        }
        self.write(dir)?;
        let scripts = [
            ("ensemble.sbatch", self.ensemble_script(dir)),
            ("merge.sbatch", self.merge_script(dir)),
            ("submit.sh", self.submit_script(dir)),
        ];
        for (name, text) in scripts {
            let p = dir.join(name);
            crate::io_util::write_string_atomic(&p, &text)?;
            set_executable(&p)?;
        }
        Ok(())
    }
}

#[cfg(unix)]
fn set_executable(p: &Path) -> Result<()> {
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(p, std::fs::Permissions::from_mode(0o755)).map_err(|e| Error::io(p, e))
}

#[cfg(not(unix))]
fn set_executable(_: &Path) -> Result<()> {
    Ok(())
}

/// The parts in a job directory, shard by shard: those that read, and those that are there
/// but do not read (truncated, or from another version).
#[derive(Debug, Default)]
pub struct PartFiles {
    /// The parts that read, with their file names (for messages).
    pub parts: Vec<(String, Part)>,
    /// The part files that do not read, with the error.
    pub broken: Vec<(String, crate::Error)>,
    /// The files of `parts`, in the same order.
    pub files: Vec<PathBuf>,
}

/// Reads the parts of the job in `dir` ([`part_path`] of each shard; an absent part is
/// skipped).
pub fn read_parts(dir: &Path, job: &SlurmJob) -> PartFiles {
    let mut out = PartFiles::default();
    for k in 0..job.shards {
        let p = part_path(dir, k);
        if !p.exists() {
            continue;
        }
        match Part::read(&p) {
            Ok(part) => {
                out.parts.push((p.display().to_string(), part));
                out.files.push(p);
            }
            Err(e) => out.broken.push((p.display().to_string(), e)),
        }
    }
    out
}

/// Where a shard stands, from its files (and the scheduler's queue when known).
#[derive(Debug, Clone, PartialEq)]
pub enum ShardState {
    /// Its part is complete.
    Done,
    /// It is writing its progress file: runs written so far of its runs, and seconds since
    /// the file last changed.
    Running {
        /// Runs ended so far.
        written: usize,
        /// Runs of the shard.
        of: usize,
        /// Seconds since the progress file changed.
        idle: f64,
    },
    /// It has a progress file but its task is no longer queued: it died.
    Died {
        /// Runs ended before it died.
        written: usize,
        /// Runs of the shard.
        of: usize,
    },
    /// Its part exists but does not read (truncated or from another version).
    Broken(String),
    /// Queued, nothing written yet.
    Queued,
    /// Nothing at all.
    Missing,
}

impl ShardState {
    /// Whether the shard needs to be submitted again.
    pub fn needs_resubmit(&self) -> bool {
        matches!(
            self,
            ShardState::Died { .. } | ShardState::Broken(_) | ShardState::Missing
        )
    }

    /// One word for tables.
    pub fn word(&self) -> &'static str {
        match self {
            ShardState::Done => "done",
            ShardState::Running { .. } => "running",
            ShardState::Died { .. } => "died",
            ShardState::Broken(_) => "broken",
            ShardState::Queued => "queued",
            ShardState::Missing => "missing",
        }
    }
}

/// The state of every shard of the job in `dir`. `queued` is the set of shards the scheduler
/// still has (pending or running), if it could be asked; without it a progress file counts
/// as running.
pub fn status(dir: &Path, job: &SlurmJob, queued: Option<&[usize]>) -> Vec<ShardState> {
    (0..job.shards)
        .map(|k| {
            let part = part_path(dir, k);
            let in_queue = queued.map(|q| q.contains(&k));
            if part.exists() {
                return match Part::read(&part) {
                    Ok(_) => ShardState::Done,
                    Err(e) => ShardState::Broken(e.to_string()),
                };
            }
            let partial = partial_path(&part);
            if let Ok(text) = std::fs::read_to_string(&partial) {
                let mut lines = text.lines();
                let of = lines
                    .next()
                    .and_then(|h| serde_json::from_str::<serde_json::Value>(h).ok())
                    .and_then(|v| v.get("runs").and_then(|r| r.as_u64()))
                    .unwrap_or(0) as usize;
                let written = lines.filter(|l| l.starts_with("{\"i\"")).count();
                if in_queue == Some(false) {
                    return ShardState::Died { written, of };
                }
                let idle = std::fs::metadata(&partial)
                    .and_then(|m| m.modified())
                    .ok()
                    .and_then(|t| t.elapsed().ok())
                    .map_or(0.0, |d| d.as_secs_f64());
                return ShardState::Running { written, of, idle };
            }
            if in_queue == Some(true) {
                ShardState::Queued
            } else {
                ShardState::Missing
            }
        })
        .collect()
}
