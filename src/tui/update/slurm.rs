//! The SLURM round trip of the learning step: writing job scripts for the session, and
//! importing a job directory's finished parts as the learning result.

use crate::session::commands::Command;

use super::common::{command, info};
use super::threshold::store_learned;
use crate::tui::app::App;

/// Writes SLURM job scripts that run the session's learning step as an array (`DIR` or
/// `DIR SHARDS`, default 4 shards); the session is saved first, as the scripts read it.
pub(super) fn slurm_export(app: &mut App, text: &str) -> Result<(), String> {
    let (dir, shards) = match text.rsplit_once(char::is_whitespace) {
        Some((d, n)) if n.parse::<usize>().is_ok() => (d.trim(), n.parse().unwrap_or(4)),
        _ => (text, 4),
    };
    if dir.is_empty() || shards == 0 {
        return Err("give a directory and, optionally, a shard count of at least 1".into());
    }
    crate::session::save(&app.session, &app.path).map_err(|e| e.to_string())?;
    app.dirty = false;
    let session = std::path::absolute(&app.path).map_err(|e| e.to_string())?;
    let dir = std::path::absolute(app.base().join(dir)).map_err(|e| e.to_string())?;
    let bnlab = std::env::current_exe().map_err(|e| e.to_string())?;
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
    job.write_dir(&dir).map_err(|e| e.to_string())?;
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
pub(super) fn slurm_import(app: &mut App, text: &str) -> Result<(), String> {
    use crate::shard::{merge, slurm};
    let dir = app.base().join(text);
    let job = slurm::SlurmJob::read(&dir).map_err(|e| e.to_string())?;
    let read = slurm::read_parts(&dir, &job);
    if let Some((_, e)) = read.broken.into_iter().next() {
        return Err(e);
    }
    let merged = merge::merge_parts(&read.parts).map_err(|e| e.to_string())?;
    let (Some(prepared), Some(sha)) = (&app.ws.prepared, &app.session.data.sha256) else {
        return Err(
            "the data is not prepared yet: wait for 'data ready', or Enter in pane 1 prepares it"
                .into(),
        );
    };
    let learned = crate::shard::session::merged_learning(
        &app.session,
        &prepared.prep.data,
        sha,
        &merged,
        false,
    )
    .map_err(|e| e.to_string())?;
    // The imported runs replace the learning results: drop what depended on them (and mark
    // a fit stale) exactly as a local learning job does, so the saved session replays.
    if !command(app, Command::RunLearning) {
        return Err("the session has no learning settings".into());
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
