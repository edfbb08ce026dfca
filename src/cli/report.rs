//! `bnlab report SESSION.ron -o report.html [--no-check] [--figures DIR]`: the session as
//! one self-contained HTML page ([`bnlab::report`]), after the replay check unless
//! `--no-check`; `--figures DIR` also writes each figure as an SVG file of its own.

use std::path::PathBuf;
use std::time::Instant;

use bnlab::report::{self, ReplayStatus};
use bnlab::{io_util, session, Error, Result};

use super::output::print_json;

/// Arguments of `report`.
#[derive(clap::Args, Debug)]
pub struct ReportArgs {
    /// The session file.
    pub session: PathBuf,
    /// The HTML page to write (inline SVG and CSS: one file that opens from disk).
    #[arg(short = 'o', long = "out")]
    pub out: PathBuf,
    /// Do not recompute the session: show its stored results, marked as not checked
    /// (default: run the replay check and show its outcome; a difference is shown in the
    /// page, with the recomputed results, and is not an error).
    #[arg(long)]
    pub no_check: bool,
    /// Also write the figures as SVG files into this folder (created if missing):
    /// dag.svg, edge_matrix.svg, confusion.svg and node-NAME.svg per continuous node.
    #[arg(long, value_name = "DIR")]
    pub figures: Option<PathBuf>,
    /// Worker threads of the replay (results do not depend on it).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
}

/// Runs `report`.
pub fn run(a: &ReportArgs, json: bool) -> Result<()> {
    let t0 = Instant::now();
    let s = session::load(&a.session)?;
    let base = a
        .session
        .parent()
        .map(|p| p.to_path_buf())
        .unwrap_or_default();
    let (results, status, warnings) = if a.no_check {
        (s.results.clone(), ReplayStatus::NotChecked, Vec::new())
    } else {
        let check = super::replay::check_with_progress(&s, &base, &a.session, a.threads, json)
            .map_err(|e| Error::inconsistent(format!("{}: replay: {e}", a.session.display())))?;
        let seconds = t0.elapsed().as_secs_f64();
        let status = if check.matches() {
            ReplayStatus::Matches { seconds }
        } else {
            ReplayStatus::Differs {
                differences: check.differences.clone(),
                seconds,
            }
        };
        (
            Some(check.computed.results),
            status,
            check.computed.warnings,
        )
    };
    let replay_seconds = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let source = a.session.display().to_string();
    let material = report::gather(&s, &base, &source, results, status.clone(), warnings)
        .map_err(|e| Error::inconsistent(format!("{source}: {e}")))?;
    let figures = report::figures(&material);
    let page = report::page::html(&material, &figures);
    io_util::write_string_atomic(&a.out, &page)?;
    let mut written: Vec<String> = Vec::new();
    if let Some(dir) = &a.figures {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        for (name, svg) in report::figure_files(&figures) {
            let path = dir.join(&name);
            io_util::write_string_atomic(&path, svg)?;
            written.push(path.display().to_string());
        }
    }
    let report_seconds = t1.elapsed().as_secs_f64();
    let (replay, differences) = match &status {
        ReplayStatus::NotChecked => ("not checked", Vec::new()),
        ReplayStatus::Matches { .. } => ("matches", Vec::new()),
        ReplayStatus::Differs { differences, .. } => ("differs", differences.clone()),
    };
    if json {
        print_json(&serde_json::json!({
            "session": s.name,
            "report": a.out.display().to_string(),
            "bytes": page.len(),
            "replay": replay,
            "differences": differences,
            "figures": written,
            "replay_seconds": replay_seconds,
            "report_seconds": report_seconds,
        }))?;
    } else {
        if !differences.is_empty() {
            eprintln!(
                "warning: replay: {} difference(s) between stored and recomputed results \
                 (listed in the report, which shows the recomputed ones)",
                differences.len()
            );
        }
        println!(
            "{}: wrote {} ({} KB; replay {replay}) in {:.2} s after {:.2} s of replay",
            s.name,
            a.out.display(),
            page.len().div_ceil(1024),
            report_seconds,
            replay_seconds
        );
        if let Some(dir) = &a.figures {
            println!("  {} figures in {}", written.len(), dir.display());
        }
    }
    Ok(())
}
