//! `bnlab merge PART... | --dir D [--allow-partial] [--session FILE.ron] [threshold options]
//! [--truth NET.bif] [-o DAG.dot] [--strength-csv F]`, and `bnlab merge --status D`.

use std::path::{Path, PathBuf};

use bnlab::network::bif;
use bnlab::session;
use bnlab::shard::merge::{list, merge_parts, Merged};
use bnlab::shard::part::{read_times, Part};
use bnlab::shard::session as shard_session;
use bnlab::shard::slurm::{self as job, PartFiles, ShardState, SlurmJob};
use bnlab::{Error, Result};

use super::ensemble::{report, OutputArgs, Summary};
use super::output::{outln, print_json};

/// Arguments of `merge`.
#[derive(clap::Args, Debug)]
pub struct MergeArgs {
    /// Part files written by `bnlab ensemble --shard` (or use --dir).
    pub parts: Vec<PathBuf>,
    /// A `bnlab slurm` directory: merge the parts in DIR/parts (its slurm.json gives the
    /// shard count, so absent parts are named even when none of them wrote a header).
    #[arg(long, conflicts_with = "parts")]
    pub dir: Option<PathBuf>,
    /// Print which shards of a `bnlab slurm` directory are done, running or missing.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["parts", "dir"])]
    pub status: Option<PathBuf>,
    /// Merge the parts that are there when shards are missing (the output says so).
    #[arg(long)]
    pub allow_partial: bool,
    /// Write the merged results into this session (its learning step ran as the shards).
    #[arg(long)]
    pub session: Option<PathBuf>,
    /// Threshold, counting and output options (as for `ensemble`).
    #[command(flatten)]
    pub output: OutputArgs,
}

/// Runs `merge`.
pub fn run(a: &MergeArgs, json: bool) -> Result<()> {
    if let Some(d) = &a.status {
        return status(d, json);
    }
    let t0 = std::time::Instant::now();
    let PartFiles {
        parts,
        broken,
        files,
    } = read_parts(a)?;
    for (f, e) in &broken {
        eprintln!("warning: {f} does not read, its shard counts as missing: {e}");
    }
    let mut merged = merge_parts(&parts)?;
    if let Some(d) = &a.dir {
        let job = SlurmJob::read(d)?;
        if job.shards != merged.header.shard.count {
            return Err(Error::inconsistent(format!(
                "{}: the parts are of {} shards but slurm.json says {}",
                d.display(),
                merged.header.shard.count,
                job.shards
            )));
        }
    }
    if !merged.complete() && !a.allow_partial {
        return Err(merged.missing_error());
    }
    if !merged.complete() {
        eprintln!("warning: {}", merged.missing_error());
    }
    let merge_seconds = t0.elapsed().as_secs_f64();
    if let Some(s) = &a.session {
        return into_session(a, s, &mut merged, json);
    }
    let (run_seconds, wall) = files.iter().fold((0.0, 0.0), |acc, f| {
        read_times(f).map_or(acc, |(r, w)| (acc.0 + r, acc.1 + w))
    });
    let matrix = merged.matrix(a.output.weighting(), a.output.counting())?;
    let truth = a.output.truth.as_ref().map(bif::read_bif).transpose()?;
    let h = &merged.header;
    let headline = format!(
        "{} runs ({} finished) of {} on {} subset(s), merged from {} of {} shards{}; shards ran {:.2} s of runs in {:.2} s wall",
        merged.plan.runs.len(),
        merged.finished(),
        h.spec.runs.algo.name(),
        merged.plan.subsets.len(),
        merged.present.len(),
        h.shard.count,
        if merged.complete() {
            String::new()
        } else {
            format!(
                " (PARTIAL: runs {} missing)",
                list(&merged.missing_runs, 50)
            )
        },
        run_seconds,
        wall
    );
    let mut head = serde_json::json!({
        "runs": merged.plan.runs.len(),
        "finished": merged.finished(),
        "subsets": merged.plan.subsets.len(),
    });
    let headline = note_em(h.em.as_ref(), headline, &mut head);
    let tail = serde_json::json!({
        "seconds": merge_seconds,
        "shards": {
            "count": h.shard.count,
            "merged": merged.present,
            "missing": merged.missing_shards,
            "missing_runs": merged.missing_runs,
        },
        "partial": !merged.complete(),
        "fingerprint": h.fingerprint.combined(),
        "shard_run_seconds": run_seconds,
        "shard_wall_seconds": wall,
    });
    report(
        &a.output,
        &Summary {
            names: &h.names,
            matrix: &matrix,
            required: &h.spec.constraints.required,
            forbidden: &h.spec.constraints.forbidden,
            truth: truth.as_ref(),
            headline,
            head,
            tail,
        },
        json,
    )
}

/// The headline and JSON head with the parts' structural EM, as `ensemble --missing em`
/// says it (unchanged for parts without EM).
fn note_em(
    em: Option<&bnlab::shard::fingerprint::EmSettings>,
    headline: String,
    head: &mut serde_json::Value,
) -> String {
    let Some(em) = em else {
        return headline;
    };
    head["missing"] = em.missing.name().into();
    head["missing_cells"] = em.missing_cells.into();
    format!(
        "{headline}; structural EM in every run ({} missing cells)",
        em.missing_cells
    )
}

/// The parts to merge, the files that did not read (in `--dir` mode only; given files must
/// read) and the part files read.
fn read_parts(a: &MergeArgs) -> Result<PartFiles> {
    match &a.dir {
        Some(d) => {
            let job = SlurmJob::read(d)?;
            let read = job::read_parts(d, &job);
            if read.parts.is_empty() {
                return Err(Error::no_data(format!(
                    "{}: none of the {} shards has written its part yet: runs of shards {} are missing",
                    d.display(),
                    job.shards,
                    list(&(0..job.shards).collect::<Vec<_>>(), 50)
                )));
            }
            Ok(read)
        }
        None => {
            if a.parts.is_empty() {
                return Err(Error::bad_param(
                    "merge: give the part files, or --dir D, or --status D",
                ));
            }
            let mut read = PartFiles::default();
            for p in &a.parts {
                read.parts.push((p.display().to_string(), Part::read(p)?));
                read.files.push(p.clone());
            }
            Ok(read)
        }
    }
}

fn into_session(a: &MergeArgs, path: &Path, merged: &mut Merged, json: bool) -> Result<()> {
    let s = session::load(path)?;
    let base = bnlab::session::compute::session_base(path);
    let computed = shard_session::compute_merged(&s, &base, merged, a.allow_partial)?;
    for w in &computed.warnings {
        eprintln!("warning: {w}");
    }
    let mut s2 = s.clone();
    s2.results = Some(computed.results.clone());
    s2.data.sha256 = Some(computed.sha256.clone());
    session::save(&s2, path)?;
    let r = &computed.results;
    if json {
        print_json(&serde_json::json!({
            "session": s.name,
            "runs": r.runs.0,
            "finished": r.runs.1,
            "partial": !merged.complete(),
            "missing_runs": merged.missing_runs,
            "edges": r.dag.len(),
            "threshold": r.threshold,
            "shd": r.shd,
            "saved": path.display().to_string(),
        }))?;
    } else {
        outln!(
            "{}: merged {} of {} shards ({} of {} runs finished{}), {} arcs at threshold {:.3}; saved {}",
            s.name,
            merged.present.len(),
            merged.header.shard.count,
            r.runs.1,
            r.runs.0,
            if merged.complete() { "" } else { ", PARTIAL" },
            r.dag.len(),
            r.threshold.unwrap_or(f64::NAN),
            path.display()
        );
    }
    Ok(())
}

/// `merge --status D`.
fn status(d: &Path, json: bool) -> Result<()> {
    let job = SlurmJob::read(d)?;
    let queued = super::slurm::queued_shards(&job);
    let states = job::status(d, &job, queued.as_deref());
    if json {
        let shards: Vec<serde_json::Value> = states
            .iter()
            .enumerate()
            .map(|(k, s)| {
                let mut v = serde_json::json!({"shard": k, "state": s.word()});
                match s {
                    ShardState::Running { written, of, idle } => {
                        v["written"] = (*written).into();
                        v["of"] = (*of).into();
                        v["idle_seconds"] = (*idle).into();
                    }
                    ShardState::Died { written, of } => {
                        v["written"] = (*written).into();
                        v["of"] = (*of).into();
                    }
                    ShardState::Broken(e) => v["error"] = e.clone().into(),
                    _ => {}
                }
                v
            })
            .collect();
        print_json(&serde_json::json!({
            "dir": d.display().to_string(),
            "shards": shards,
            "scheduler": queued.is_some(),
            "done": states.iter().filter(|s| **s == ShardState::Done).count(),
        }))?;
        return Ok(());
    }
    let done = states.iter().filter(|s| **s == ShardState::Done).count();
    outln!(
        "{}: {done} of {} shards done{}",
        d.display(),
        job.shards,
        if queued.is_none() {
            " (squeue not available: progress files only)"
        } else {
            ""
        }
    );
    for (k, s) in states.iter().enumerate() {
        let detail = match s {
            ShardState::Running { written, of, idle } => {
                format!(" ({written}/{of} runs, last write {idle:.0} s ago)")
            }
            ShardState::Died { written, of } => {
                format!(" ({written}/{of} runs, no longer queued)")
            }
            ShardState::Broken(e) => format!(" ({e})"),
            _ => String::new(),
        };
        outln!("  shard {k}: {}{detail}", s.word());
    }
    let redo: Vec<usize> = (0..states.len())
        .filter(|&k| states[k].needs_resubmit())
        .collect();
    if !redo.is_empty() {
        outln!(
            "shards {} need resubmitting: bnlab slurm --resubmit-missing {}",
            list(&redo, 50),
            d.display()
        );
    }
    Ok(())
}
