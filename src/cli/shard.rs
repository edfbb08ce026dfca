//! The shard run that `ensemble --shard` and `replay --shard` share: the part is the
//! library's ([`bnlab::shard::run::run_to_file`]); this file parses `--shard`, shows the
//! progress and prints what was written (`--shard` itself is parsed by
//! [`Shard::from_arg`]).

use std::path::Path;
use std::sync::mpsc;

use bnlab::ensemble::{Event, Outcome, RunOptions};
use bnlab::shard::{Shard, ShardSource};
use bnlab::Result;

use super::output::{outln, print_json, progress_thread};

/// Runs shard `shard` of the plan of `src` and writes its part to `part_out`
/// ([`bnlab::shard::run::run_to_file`]), with the progress on stderr and the result in text
/// or JSON on stdout.
pub fn run_shard(
    src: &ShardSource,
    shard: Shard,
    part_out: &Path,
    options: &RunOptions,
    json: bool,
) -> Result<()> {
    let (tx, rx) = mpsc::channel::<Event>();
    let progress = progress_thread(rx, json);
    let ran = bnlab::shard::run_to_file(src, shard, part_out, options, Some(tx));
    let _ = progress.join();
    let (part, result) = ran?;
    let finished = part
        .runs
        .iter()
        .filter(|r| matches!(r.outcome, Outcome::Done { .. }))
        .count();
    if json {
        print_json(&serde_json::json!({
            "shard": [shard.index, shard.count],
            "runs": part.runs.len(),
            "finished": finished,
            "plan_runs": part.header.runs,
            "part": part_out.display().to_string(),
            "fingerprint": part.header.fingerprint.combined(),
            "seconds": result.seconds,
        }))?;
    } else {
        outln!(
            "shard {}/{}: {} of {} runs ({} finished) in {:.2} s -> {}",
            shard.index,
            shard.count,
            part.runs.len(),
            part.header.runs,
            finished,
            result.seconds,
            part_out.display()
        );
    }
    Ok(())
}
