//! Running one shard: its part header, its runs, and the part file with its sidecars.
//!
//! The library side of `bnlab ensemble --shard` and `bnlab replay --shard` (the commands
//! only parse, show progress and print): [`run_shard`] runs the shard's runs of the plan and
//! returns its [`Part`]; [`run_to_file`] also writes the part, its timing sidecar and,
//! while it runs, the progress file that `bnlab merge --status` reads.

use std::io::Write as _;
use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::sync::mpsc::{self, Sender};

use crate::data::dataset::Dataset;
use crate::ensemble::plan::EnsembleSpec;
use crate::ensemble::runner::{
    run_ensemble_em_only, run_ensemble_only, EmRuns, EnsembleResult, Event, RunOptions,
};
use crate::shard::fingerprint::EmSettings;
use crate::shard::fingerprint::Fingerprint;
use crate::shard::part::{partial_path, Part, PartHeader, PART_FORMAT};
use crate::shard::split::Shard;
use crate::{Error, Result};

/// What a shard's runs are planned from, and what identifies them in its part's header.
#[derive(Debug, Clone, Copy)]
pub struct ShardSource<'a> {
    /// The data the runs learn from.
    pub data: &'a Dataset,
    /// The ensemble spec the plan is expanded from.
    pub spec: &'a EnsembleSpec,
    /// SHA-256 of the data file's bytes.
    pub data_sha256: &'a str,
    /// What else made `data` (a session's node specs, split and seed; `null` for a plain
    /// CSV), see [`Fingerprint::new`].
    pub preparation: &'a serde_json::Value,
    /// Where the data came from (a CSV path or a session file; informational).
    pub source: &'a str,
    /// With `--missing em`: the data with their missing cells and structural EM's options,
    /// which every run of the shard runs ([`run_ensemble_em_only`]); `data` must then be
    /// `em.data`'s codes. `None`: plain runs on `data`.
    pub em: Option<EmRuns<'a>>,
}

/// Runs shard `shard` of the plan of `src.spec` on `src.data` (by structural EM in every run
/// when `src.em` is given) and returns its part and the engine's result.
pub fn run_shard(
    src: &ShardSource,
    shard: Shard,
    options: &RunOptions,
    events: Option<Sender<Event>>,
    cancel: Option<&AtomicBool>,
) -> Result<(Part, EnsembleResult)> {
    let header = shard_header(src, shard)?;
    let only = shard.runs(header.runs);
    let result = match src.em {
        Some(em) => run_ensemble_em_only(em, src.spec, options, Some(&only), events, cancel)?,
        None => run_ensemble_only(src.data, src.spec, options, Some(&only), events, cancel)?,
    };
    debug_assert_eq!(src.data.names(), header.names);
    let part = Part::from_result(header, &result)?;
    Ok((part, result))
}

/// The header of shard `shard` of the plan of `src` (see [`run_shard`]).
pub fn shard_header(src: &ShardSource, shard: Shard) -> Result<PartHeader> {
    let data = src.data;
    if let Some(em) = &src.em {
        if !std::ptr::eq(em.data.data(), data) && em.data.data() != data {
            return Err(Error::inconsistent(
                "a shard with structural EM must plan from its incomplete data's codes",
            ));
        }
    }
    let em = src.em.as_ref().map(|e| EmSettings::of(&e.options, e.data));
    let names = data.names().to_vec();
    let states: Vec<Vec<String>> = (0..data.n()).map(|v| data.states(v).to_vec()).collect();
    let plan = src.spec.plan(&names)?;
    let fingerprint = Fingerprint::new(
        src.data_sha256,
        src.spec,
        &names,
        &states,
        src.preparation,
        em.as_ref(),
        &plan,
    )?;
    Ok(PartHeader {
        bnlab_part: PART_FORMAT,
        bnlab: env!("CARGO_PKG_VERSION").to_string(),
        fingerprint,
        shard,
        runs: plan.runs.len(),
        source: src.source.to_string(),
        names,
        spec: src.spec.clone(),
        em,
    })
}

/// Runs shard `shard` as [`run_shard`] does and writes its part to `part_out` (atomically,
/// with the timing sidecar, [`Part::write`]), creating its folder. While the runs go, the
/// progress file [`partial_path`] holds a first line (the shard, its run count, and the
/// SLURM job and host when set) and one `{"i": run}` line per ended run, which
/// [`crate::shard::slurm::status`] reads; it is removed once the part is written. The
/// engine's events go on to `events`.
pub fn run_to_file(
    src: &ShardSource,
    shard: Shard,
    part_out: &Path,
    options: &RunOptions,
    events: Option<Sender<Event>>,
) -> Result<(Part, EnsembleResult)> {
    let header = shard_header(src, shard)?;
    if let Some(dir) = part_out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    }
    let partial = partial_path(part_out);
    let mut log = std::fs::File::create(&partial).map_err(|e| Error::io(&partial, e))?;
    let head = serde_json::to_string(&serde_json::json!({
        "shard": shard,
        "runs": shard.runs(header.runs).len(),
        "job": std::env::var("SLURM_ARRAY_JOB_ID").ok(),
        "host": std::env::var("SLURMD_NODENAME").ok(),
    }))
    .unwrap_or_default();
    writeln!(log, "{head}").map_err(|e| Error::io(&partial, e))?;
    let (tx, rx) = mpsc::channel::<Event>();
    let relay = std::thread::spawn(move || {
        for e in rx {
            if let Event::Finished { run, .. } | Event::Failed { run, .. } = &e {
                // Progress only: a failed write loses a status line, never a result.
                let _ = writeln!(log, "{{\"i\":{run}}}");
            }
            if let Some(out) = &events {
                let _ = out.send(e);
            }
        }
    });
    let ran = run_shard(src, shard, options, Some(tx), None);
    let _ = relay.join();
    let (part, result) = ran?;
    part.write(part_out, &result)?;
    let _ = std::fs::remove_file(&partial);
    Ok((part, result))
}
