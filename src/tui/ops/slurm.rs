//! The SLURM round trip of the learning step: writing job scripts for the session, and
//! importing a job directory's finished parts as the learning result.

use crate::session::commands::Command;

use super::common::{command, info};
use super::threshold::store_learned;
use crate::tui::app::App;
use crate::Error;

/// Writes SLURM job scripts that run the session's learning step as an array (`DIR` or
/// `DIR SHARDS`, default 4 shards); the session is saved first, as the scripts read it.
pub(crate) fn slurm_export(app: &mut App, text: &str) -> crate::Result<()> {
    let (dir, shards) = match text.rsplit_once(char::is_whitespace) {
        Some((d, n)) if n.parse::<usize>().is_ok() => (d.trim(), n.parse().unwrap_or(4)),
        _ => (text, 4),
    };
    if dir.is_empty() || shards == 0 {
        return Err(Error::bad_param(
            "give a directory and, optionally, a shard count of at least 1",
        ));
    }
    crate::session::save(&app.session, &app.path)?;
    app.dirty = false;
    let session = std::path::absolute(&app.path).map_err(|e| Error::io(&app.path, e))?;
    let dir = app.base().join(dir);
    let dir = std::path::absolute(&dir).map_err(|e| Error::io(&dir, e))?;
    let bnlab = std::env::current_exe()
        .map_err(|e| Error::internal(format!("the bnlab program's path: {e}")))?;
    let s = session.display().to_string();
    let job = crate::shard::slurm::SlurmJob {
        shards,
        bnlab: bnlab.display().to_string(),
        shard_args: vec!["replay".into(), s.clone()],
        merge_args: vec!["merge".into(), "--session".into(), s],
        sbatch: Vec::new(),
        array_sbatch: vec!["--cpus-per-task=1".into()],
        submitted: Vec::new(),
    };
    job.write_dir(&dir)?;
    info(
        app,
        format!(
            "saved; wrote {0}/ensemble.sbatch ({shards} shards) and merge.sbatch: run {0}/submit.sh, then I to import",
            dir.display()
        ),
    );
    Ok(())
}

/// Imports the finished parts of a SLURM job directory as the learning result (all shards
/// must be there, from the plan of the current settings).
pub(crate) fn slurm_import(app: &mut App, text: &str) -> crate::Result<()> {
    use crate::shard::{merge, slurm};
    let dir = app.base().join(text);
    let job = slurm::SlurmJob::read(&dir)?;
    let read = slurm::read_parts(&dir, &job);
    if let Some((_, e)) = read.broken.into_iter().next() {
        return Err(e);
    }
    let merged = merge::merge_parts(&read.parts)?;
    let (Some(prepared), Some(sha)) = (&app.ws.prepared, &app.session.data.sha256) else {
        return Err(Error::no_data(
            "the data is not prepared yet: wait for 'data ready', or Enter in pane 1 prepares it",
        ));
    };
    let learned = crate::shard::session::merged_learning(
        &app.session,
        &prepared.prep.data,
        sha,
        &merged,
        false,
    )?;
    // The imported runs replace the learning results: drop what depended on them (and mark
    // a fit stale) exactly as a local learning job does, so the saved session replays.
    if !command(app, Command::RunLearning) {
        return Err(Error::no_data("the session has no learning settings"));
    }
    app.ws.dag = None;
    app.ws.fitted = None;
    let runs = store_learned(app, learned);
    info(
        app,
        format!(
            "imported {} shards: {} of {} runs",
            job.shards, runs.1, runs.0
        ),
    );
    Ok(())
}
