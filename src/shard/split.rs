//! Which runs each shard holds.
//!
//! **Assignment.** Run `i` of the plan belongs to shard `i mod N`. Shards differ by at most
//! one run, and since the plan nests restarts inside roots inside resamples inside subsets,
//! striding spreads every root, resample and subset over all shards (contiguous blocks would
//! give one shard all the expensive large-subset runs).

use serde::{Deserialize, Serialize};

use crate::{Error, Result};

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
        let bad = || Error::param("", "--shard", format!("'{text}'"), "K/N with 0 <= K < N");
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

impl Shard {
    /// Parses the command line's `--shard`: `K/N` ([`Shard::parse`]), or `auto`, the SLURM
    /// array task's shard from the environment ([`Shard::from_slurm`]).
    pub fn from_arg(text: &str) -> Result<Shard> {
        if text == "auto" {
            Shard::from_slurm(|k| std::env::var(k).ok())
        } else {
            Shard::parse(text)
        }
    }
}
