//! `bnlab slurm ENSEMBLE-ARGS --shards N --dir D [--partition P] [--time T] [--mem M]
//! [--cpus-per-task C] [--submit]`, `bnlab slurm --session FILE.ron --shards N --dir D ...`
//! and `bnlab slurm --resubmit-missing D`.
//!
//! The scripts come from the library ([`bnlab::shard::slurm`]); this file calls `sbatch`,
//! `squeue` and `scancel`, SLURM's own commands (bnlab schedules nothing itself).

use std::path::{Path, PathBuf};
use std::process::Command;

use bnlab::shard::merge::list;
use bnlab::shard::slurm::{self as job, SlurmJob, Submission};
use bnlab::{Error, Result};

use super::ensemble::EnsembleArgs;
use super::output::{outln, print_json};

/// Arguments of `slurm`, as typed: `bnlab slurm ENSEMBLE-OPTIONS --shards N --dir D
/// [--partition P] [--time T] [--mem M] [--cpus-per-task C] [--submit]`, `bnlab slurm
/// --session FILE.ron --shards N --dir D ...` or `bnlab slurm --resubmit-missing D`, in any
/// order. (Parsed in two steps, as the ensemble's own options are only needed without
/// --session and --resubmit-missing; `bnlab slurm --help-options` lists them all.)
#[derive(clap::Args, Debug)]
pub struct SlurmArgs {
    /// The options (see above).
    #[arg(
        trailing_var_arg = true,
        allow_hyphen_values = true,
        value_name = "OPTIONS"
    )]
    pub args: Vec<String>,
}

/// The options of `slurm` besides the ensemble's.
#[derive(clap::Args, Debug)]
pub struct SlurmOpts {
    /// Run this session's learning step instead (its settings define the runs; the merge
    /// writes the results into it).
    #[arg(long, conflicts_with = "resubmit_missing")]
    pub session: Option<PathBuf>,
    /// Number of shards (array tasks).
    #[arg(long)]
    pub shards: Option<usize>,
    /// The job directory (scripts, parts, logs, result).
    #[arg(long)]
    pub dir: Option<PathBuf>,
    /// SLURM partition.
    #[arg(long)]
    pub partition: Option<String>,
    /// Time limit per task (SLURM syntax, e.g. 2:00:00).
    #[arg(long)]
    pub time: Option<String>,
    /// Memory per task (SLURM syntax, e.g. 4G).
    #[arg(long)]
    pub mem: Option<String>,
    /// CPUs per task: the threads of each shard (default: --threads, else 1).
    #[arg(long)]
    pub cpus_per_task: Option<usize>,
    /// Submit the array and the merge job with sbatch and print their ids.
    #[arg(long)]
    pub submit: bool,
    /// Submit again only the shards of DIR whose parts are missing, broken or died (and a
    /// new merge job after them).
    #[arg(long, value_name = "DIR")]
    pub resubmit_missing: Option<PathBuf>,
    /// Print one JSON object on stdout instead of text.
    #[arg(long)]
    pub json: bool,
}

/// `slurm` with an ensemble.
#[derive(clap::Parser, Debug)]
#[command(name = "bnlab slurm")]
struct WithEnsemble {
    #[command(flatten)]
    opts: SlurmOpts,
    #[command(flatten)]
    ensemble: EnsembleArgs,
}

/// `slurm --session` and `slurm --resubmit-missing`.
#[derive(clap::Parser, Debug)]
#[command(name = "bnlab slurm")]
struct Alone {
    #[command(flatten)]
    opts: SlurmOpts,
}

/// Parses the options of `slurm` (exits with clap's usage error, code 2, when they do not
/// parse, like every other command).
fn parse(args: &[String]) -> (SlurmOpts, Option<EnsembleArgs>) {
    use clap::Parser as _;
    let words = std::iter::once("bnlab slurm".to_string()).chain(args.iter().cloned());
    let alone = args.iter().any(|w| {
        w == "--session"
            || w.starts_with("--session=")
            || w == "--resubmit-missing"
            || w.starts_with("--resubmit-missing=")
    });
    if args.iter().any(|w| w == "--help-options") {
        let _ = <WithEnsemble as clap::CommandFactory>::command().print_long_help();
        std::process::exit(0);
    }
    if alone {
        let a = Alone::try_parse_from(words).unwrap_or_else(|e| e.exit());
        (a.opts, None)
    } else {
        let a = WithEnsemble::try_parse_from(words).unwrap_or_else(|e| e.exit());
        (a.opts, Some(a.ensemble))
    }
}

struct Args {
    opts: SlurmOpts,
    ensemble: Option<EnsembleArgs>,
}

impl std::ops::Deref for Args {
    type Target = SlurmOpts;
    fn deref(&self) -> &SlurmOpts {
        &self.opts
    }
}

fn abs(p: &Path) -> Result<PathBuf> {
    std::path::absolute(p).map_err(|e| Error::io(p, e))
}

/// Runs `slurm`.
pub fn run(raw: &SlurmArgs, json: bool) -> Result<()> {
    let (opts, ensemble) = parse(&raw.args);
    let json = json || opts.json;
    let a = Args { opts, ensemble };
    let a = &a;
    if let Some(d) = &a.resubmit_missing {
        if a.ensemble.is_some() || a.shards.is_some() || a.dir.is_some() {
            return Err(Error::bad_param(
                "--resubmit-missing D takes no ensemble, --shards or --dir (they are in D/slurm.json)",
            ));
        }
        return resubmit(&abs(d)?, json);
    }
    let shards = a
        .shards
        .ok_or_else(|| Error::bad_param("slurm: --shards N is needed"))?;
    if shards == 0 {
        return Err(Error::bad_param("--shards must be at least 1"));
    }
    let dir = abs(a
        .dir
        .as_deref()
        .ok_or_else(|| Error::bad_param("slurm: --dir D is needed"))?)?;
    let (shard_args, merge_args, threads) = job_commands(a)?;
    let bnlab = std::env::current_exe()
        .map_err(|e| Error::internal(format!("cannot find the bnlab binary: {e}")))?;
    let mut sbatch = Vec::new();
    if let Some(p) = &a.partition {
        sbatch.push(format!("--partition={p}"));
    }
    if let Some(t) = &a.time {
        sbatch.push(format!("--time={t}"));
    }
    let mut array_sbatch = Vec::new();
    let cpus = a
        .cpus_per_task
        .unwrap_or(if threads > 0 { threads } else { 1 });
    array_sbatch.push(format!("--cpus-per-task={cpus}"));
    if let Some(m) = &a.mem {
        array_sbatch.push(format!("--mem={m}"));
    }
    let mut j = SlurmJob {
        shards,
        bnlab: bnlab.display().to_string(),
        shard_args,
        merge_args,
        sbatch,
        array_sbatch,
        submitted: Vec::new(),
    };
    j.write_dir(&dir)?;
    let mut ids = None;
    if a.submit {
        let sub = submit(&dir, &mut j, None)?;
        ids = Some(sub);
    }
    print_written(&dir, shards, ids.as_ref(), json)?;
    Ok(())
}

/// The shard and merge commands of the job (a session's replay and merge, or the
/// ensemble's options split between the shards and the merge) and the shards' threads;
/// refuses what the shards would refuse, before anything is queued.
fn job_commands(a: &Args) -> Result<(Vec<String>, Vec<String>, usize)> {
    Ok(match (&a.session, &a.ensemble) {
        (Some(_), Some(_)) => {
            return Err(Error::bad_param(
                "slurm: give either --session or the ensemble options, not both",
            ))
        }
        (Some(s), None) => {
            let s = abs(s)?;
            // Fail now, not in the queue, when the session cannot run.
            let sess = bnlab::session::load(&s)?;
            if sess.learning.is_none() {
                return Err(Error::no_data(format!(
                    "{}: the session has no learning settings",
                    s.display()
                )));
            }
            let p = s.display().to_string();
            (
                vec!["replay".to_string(), p.clone()],
                vec!["merge".to_string(), "--session".into(), p],
                0,
            )
        }
        (None, Some(e)) => {
            if e.shard.is_some() {
                return Err(Error::bad_param(
                    "slurm: --shard is the job script's (give --shards N)",
                ));
            }
            // Fail now on options the shards would refuse.
            e.run_settings()?.check()?;
            super::ensemble::check_em_shards(e)?;
            let mut sa = vec!["ensemble".to_string()];
            sa.extend(e.shard_args()?);
            let mut ma = vec!["merge".to_string()];
            ma.extend(e.output.to_args()?);
            (sa, ma, e.threads)
        }
        (None, None) => {
            return Err(Error::bad_param(
                "slurm: give the ensemble (--data D.csv --algo ...) or --session FILE.ron",
            ))
        }
    })
}

/// What `slurm` wrote (and submitted), as text or JSON.
fn print_written(dir: &Path, shards: usize, ids: Option<&Submission>, json: bool) -> Result<()> {
    if json {
        let mut out = serde_json::json!({
            "dir": dir.display().to_string(),
            "shards": shards,
            "scripts": [
                dir.join("ensemble.sbatch").display().to_string(),
                dir.join("merge.sbatch").display().to_string(),
            ],
        });
        if let Some(s) = ids {
            out["array"] = s.array.clone().into();
            out["merge"] = s.merge.clone().into();
        }
        print_json(&out)?;
    } else {
        outln!(
            "wrote {0}/ensemble.sbatch ({shards} array tasks), {0}/merge.sbatch and {0}/submit.sh",
            dir.display()
        );
        match ids {
            Some(s) => outln!(
                "submitted array job {} and merge job {} (afterok); watch with: bnlab merge --status {}",
                s.array,
                s.merge,
                dir.display()
            ),
            None => outln!("submit with: {}/submit.sh", dir.display()),
        }
    }
    Ok(())
}

/// Runs a SLURM command and returns its stdout, with an error naming the command.
fn slurm_cmd(cmd: &mut Command) -> Result<String> {
    let what = format!("{cmd:?}");
    let out = cmd.output().map_err(|e| {
        Error::internal(format!(
            "{what}: cannot run it ({e}); is SLURM installed on this host?"
        ))
    })?;
    if !out.status.success() {
        return Err(Error::internal(format!(
            "{what} failed: {}",
            String::from_utf8_lossy(&out.stderr).trim()
        )));
    }
    Ok(String::from_utf8_lossy(&out.stdout).trim().to_string())
}

/// Submits the array (all shards, or `only`) and a merge job after it; records both in
/// `D/slurm.json`.
fn submit(dir: &Path, j: &mut SlurmJob, only: Option<&[usize]>) -> Result<Submission> {
    let mut c = Command::new("sbatch");
    c.arg("--parsable");
    if let Some(o) = only {
        c.arg(format!(
            "--array={}",
            o.iter()
                .map(|k| k.to_string())
                .collect::<Vec<_>>()
                .join(",")
        ));
    }
    c.arg(dir.join("ensemble.sbatch"));
    // `--parsable` prints `id` or `id;cluster`.
    let array = slurm_cmd(&mut c)?
        .split(';')
        .next()
        .unwrap_or_default()
        .to_string();
    let merge = slurm_cmd(
        Command::new("sbatch")
            .arg("--parsable")
            .arg(format!("--dependency=afterok:{array}"))
            .arg(dir.join("merge.sbatch")),
    )?
    .split(';')
    .next()
    .unwrap_or_default()
    .to_string();
    let s = Submission {
        array,
        shards: only.map_or_else(|| (0..j.shards).collect(), <[usize]>::to_vec),
        merge,
    };
    j.submitted.push(s.clone());
    j.write(dir)?;
    Ok(s)
}

/// The shards the scheduler still holds (pending or running) among the job's recorded
/// submissions, or `None` when `squeue` cannot be asked.
pub fn queued_shards(j: &SlurmJob) -> Option<Vec<usize>> {
    if j.submitted.is_empty() {
        return None;
    }
    let out = Command::new("squeue")
        .args(["-h", "-r", "-o", "%F %K"])
        .output()
        .ok()?;
    if !out.status.success() {
        return None;
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let mut q = Vec::new();
    for line in text.lines() {
        let mut w = line.split_whitespace();
        let (Some(array), Some(task)) = (w.next(), w.next()) else {
            continue;
        };
        if j.submitted.iter().any(|s| s.array == array) {
            if let Ok(k) = task.parse::<usize>() {
                q.push(k);
            }
        }
    }
    q.sort_unstable();
    q.dedup();
    Some(q)
}

/// `slurm --resubmit-missing D`.
fn resubmit(dir: &Path, json: bool) -> Result<()> {
    let mut j = SlurmJob::read(dir)?;
    let queued = queued_shards(&j);
    let states = job::status(dir, &j, queued.as_deref());
    let redo: Vec<usize> = (0..states.len())
        .filter(|&k| states[k].needs_resubmit())
        .collect();
    if redo.is_empty() {
        let done = states
            .iter()
            .filter(|s| **s == job::ShardState::Done)
            .count();
        if json {
            print_json(&serde_json::json!({"resubmitted": [], "done": done}))?;
        } else {
            outln!(
                "{}: nothing to resubmit ({done} of {} shards done, the others queued or running)",
                dir.display(),
                j.shards
            );
        }
        return Ok(());
    }
    // Merge jobs of earlier submissions wait for arrays that can no longer all succeed.
    for s in &j.submitted {
        let _ = Command::new("scancel").arg(&s.merge).output();
    }
    let s = submit(dir, &mut j, Some(&redo))?;
    if json {
        print_json(&serde_json::json!({
            "resubmitted": redo,
            "array": s.array,
            "merge": s.merge,
        }))?;
    } else {
        outln!(
            "resubmitted shards {} as array job {}, merge job {} after it",
            list(&redo, 50),
            s.array,
            s.merge
        );
    }
    Ok(())
}
