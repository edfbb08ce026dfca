//! `bnlab replay SESSION.ron [--check] [--update] [--threads T] [--json]`

use std::path::PathBuf;
use std::sync::mpsc;

use bnlab::ensemble::{Event, RunOptions};
use bnlab::session::{self, replay};
use bnlab::shard::session as shard_session;
use bnlab::{Error, Result};

use super::output::{outln, print_json, RunProgress};

/// Arguments of `replay`.
#[derive(clap::Args, Debug)]
pub struct ReplayArgs {
    /// The session file.
    pub session: PathBuf,
    /// Exit 1 when any recomputed result differs from the stored one (or the data changed).
    #[arg(long)]
    pub check: bool,
    /// Rewrite the stored results (and the data hash) with the recomputed ones.
    #[arg(long, conflicts_with = "check")]
    pub update: bool,
    /// Worker threads (results do not depend on it).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Run only shard K/N (or `auto` in a SLURM array task) of the session's learning step
    /// and write its part (`--part-out`); `bnlab merge --session` writes the merged results
    /// into the session. Nothing else is recomputed or compared.
    #[arg(long, requires = "part_out", conflicts_with_all = ["check", "update"])]
    pub shard: Option<String>,
    /// The part file a shard writes.
    #[arg(long, requires = "shard")]
    pub part_out: Option<PathBuf>,
}

/// Recomputes the session `s` (its file `path`, in the folder `base`) and compares with
/// its stored results, showing the learning's progress on stderr (nothing with `json`):
/// `bnlab replay --check` and `bnlab report`.
pub(super) fn check_with_progress(
    s: &session::Session,
    base: &std::path::Path,
    path: &std::path::Path,
    threads: usize,
    json: bool,
) -> Result<replay::Check> {
    let (tx, rx) = mpsc::channel::<Event>();
    let mut report = RunProgress::new(s.name.clone(), json);
    if !report.silent() {
        eprintln!("replaying {} ...", path.display());
    }
    let progress = std::thread::spawn(move || {
        for e in rx {
            match e {
                Event::Planned { runs } => report.planned(runs),
                Event::Finished { .. } | Event::Failed { .. } => report.ended(),
                _ => {}
            }
        }
        report.finish();
    });
    let options = RunOptions {
        threads,
        ..Default::default()
    };
    let checked = replay::check(s, base, &options, Some(tx));
    let _ = progress.join();
    checked
}

/// Runs `replay`.
pub fn run(a: &ReplayArgs, json: bool) -> Result<()> {
    let t0 = std::time::Instant::now();
    let s = session::load(&a.session)?;
    let base = bnlab::session::compute::session_base(&a.session);
    if let Some(shard) = &a.shard {
        let part_out = a
            .part_out
            .as_deref()
            .ok_or_else(|| Error::bad_param("--shard requires --part-out"))?;
        let source = a.session.display().to_string();
        let k = bnlab::shard::Shard::from_arg(shard)?;
        let input = shard_session::shard_input(&s, &base, &source, k)?;
        let options = RunOptions {
            threads: a.threads,
            ..Default::default()
        };
        return super::shard::run_shard(&input.as_source(), k, part_out, &options, json);
    }
    let checked = check_with_progress(&s, &base, &a.session, a.threads, json);
    let replay::Check {
        computed,
        differences: diffs,
    } = checked?;
    if computed.hash_changed {
        eprintln!(
            "warning: the data file {} changed since the session was saved (sha256 {})",
            s.data.path, computed.sha256
        );
    }
    for w in &computed.warnings {
        eprintln!("warning: {w}");
    }
    let matches = diffs.is_empty();
    if a.update {
        let mut s2 = s.clone();
        s2.results = Some(computed.results.clone());
        s2.data.sha256 = Some(computed.sha256.clone());
        session::save(&s2, &a.session)?;
    }
    let failed = (a.check && !matches).then(|| {
        Error::inconsistent(format!(
            "{}: {} difference(s) between stored and recomputed results",
            a.session.display(),
            diffs.len()
        ))
    });
    let steps = s.history.len();
    if json {
        // One document on stdout: a failed check carries its error here (the caller prints
        // no second `{"error": ...}` once a document is out).
        let mut doc = serde_json::json!({
            "session": s.name,
            "steps": steps,
            "matches": matches,
            "differences": diffs,
            "updated": a.update,
            "seconds": t0.elapsed().as_secs_f64(),
        });
        if let Some(e) = &failed {
            doc["error"] = e.to_string().into();
        }
        print_json(&doc)?;
    } else {
        outln!(
            "{}: {} history steps, recomputed in {:.2} s: {}",
            s.name,
            steps,
            t0.elapsed().as_secs_f64(),
            if matches {
                "results match"
            } else {
                "results differ"
            }
        );
        for d in &diffs {
            outln!("  {d}");
        }
        if a.update {
            outln!("  stored results updated in {}", a.session.display());
        }
    }
    match failed {
        Some(e) => Err(e),
        None => Ok(()),
    }
}
