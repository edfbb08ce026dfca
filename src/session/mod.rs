//! Sessions (ARCHITECTURE.md, "Sessions"): the workbench's whole state in one RON file that a user saves,
//! shares and replays.
//!
//! - [`model`]: the session value;
//! - [`commands`]: user changes, applied by one pure function and logged in the history;
//! - [`compute`]: the stages that turn settings into results;
//! - [`cv`]: cross-validation (a `KFold` split, `bnlab evaluate --cv`);
//! - [`em`]: the stages of a session with `missing: Em` (structural EM, EM, missing evidence);
//! - [`finished`]: which runs of a cancelled job finished (replay runs exactly those);
//! - [`replay`]: comparison of recomputed with stored results;
//! - [`reference`](mod@reference): networks to compare (DOT, BIF, a session's DAG) and their comparison;
//! - [`stored`]: the fitted network a session's results keep, with its fingerprint;
//! - [`undo`]: undo and redo of commands (the redo branch);
//! - [`bundle`]: the export bundle (network, prep.json) written from and read as a model;
//! - [`autosave`]: where an interrupted TUI saves, and finding an autosave to recover;
//! - [`io`]: RON parsing with line/column errors, atomic save with a `.bak`.

use std::path::Path;

use serde::Deserialize;

pub mod autosave;
pub mod bundle;
pub mod commands;
pub mod compute;
pub mod cv;
pub mod em;
pub mod finished;
pub mod io;
pub mod model;
pub mod reference;
pub mod replay;
pub mod stored;
pub mod undo;

pub use commands::{apply, Command};
pub use model::{Session, VERSION};

use crate::error::Location;
use crate::{Error, Result};

#[derive(Deserialize)]
#[serde(rename = "Session")]
struct VersionProbe {
    version: u32,
}

/// Parses session text; `file` labels errors. A newer `version` is reported before any
/// other problem (it probably explains them).
pub fn parse(file: &str, text: &str) -> Result<Session> {
    if let Ok(p) = ron::Options::default().from_str::<VersionProbe>(text) {
        if p.version > VERSION {
            let line = text
                .lines()
                .position(|l| l.contains("version"))
                .map_or(1, |i| i + 1);
            return Err(Error::parse(
                Location::new(file, line).field("version"),
                format!(
                    "session format version {} is newer than this bnlab reads ({VERSION}); update bnlab",
                    p.version
                ),
            ));
        }
        if p.version == 0 {
            return Err(Error::parse(
                Location::new(file, 1).field("version"),
                "session format version 0 is not valid",
            ));
        }
    }
    let mut session: Session = io::parse_ron(file, text)?;
    if session.version == 1 {
        migrate_v1(&mut session, file, text)?;
    }
    migrate_stale_model(&mut session);
    Ok(session)
}

/// Older files marked a fit made stale by a new DAG with `model.stale: true`; the one stale
/// marker is now [`model::Results::stale`], so the flag becomes `Some(Fit)` there (or an
/// earlier stage already marked) and is cleared. Without stored results nothing is stale.
fn migrate_stale_model(s: &mut Session) {
    let Some(m) = s.model.as_mut() else { return };
    if !std::mem::take(&mut m.stale) {
        return;
    }
    if let Some(r) = s.results.as_mut() {
        let fit = model::Stage::Fit;
        r.stale = Some(r.stale.map_or(fit, |x| x.min(fit)));
    }
}

#[derive(Deserialize)]
#[serde(rename = "Session")]
struct PresenceProbe {
    #[serde(default)]
    edges: EdgesProbe,
}

/// A version 1 file's rule: `Directed` when it says nothing.
#[derive(Deserialize)]
struct EdgesProbe {
    #[serde(default = "v1_presence")]
    presence: crate::ensemble::Presence,
}

impl Default for EdgesProbe {
    fn default() -> Self {
        EdgesProbe {
            presence: v1_presence(),
        }
    }
}

fn v1_presence() -> crate::ensemble::Presence {
    crate::ensemble::Presence::Directed
}

/// Gives a version 1 session its meaning under version 2: a missing `presence` meant the
/// directed rule, and `GsMwst` meant the pruned-forest start.
fn migrate_v1(s: &mut Session, file: &str, text: &str) -> Result<()> {
    let probe: PresenceProbe = io::parse_ron(file, text)?;
    s.edges.presence = probe.edges.presence;
    if let Some(l) = &mut s.learning {
        l.runs.algo.params_mut().migrate_v1();
    }
    s.version = VERSION;
    Ok(())
}

/// Loads a session file.
pub fn load(path: &Path) -> Result<Session> {
    let text = crate::io_util::read_text(path)?;
    parse(&path.display().to_string(), &text)
}

/// Saves a session atomically, keeping the previous file as `.bak`. The comment lines at the
/// top of the previous file (a session's description) are kept.
pub fn save(s: &Session, path: &Path) -> Result<()> {
    save_with_comments_of(s, path, path)
}

/// Saves a session to `path` like [`save`], with the header comment lines of the file
/// `comments_from` (an autosave keeps the comments of the session it stands in for).
pub fn save_with_comments_of(s: &Session, path: &Path, comments_from: &Path) -> Result<()> {
    io::save_with_backup(path, &text_with_comments_of(s, comments_from)?)
}

/// The text [`save_with_comments_of`] writes: the header comments of `comments_from`, then
/// the session.
pub fn text_with_comments_of(s: &Session, comments_from: &Path) -> Result<String> {
    let mut text = String::new();
    if let Ok(old) = std::fs::read_to_string(comments_from) {
        for line in old.lines().take_while(|l| l.trim_start().starts_with("//")) {
            text.push_str(line);
            text.push('\n');
        }
    }
    // Name the top-level struct, as the files are written by hand: `Session(`.
    let body = io::to_ron(s)?;
    text.push_str("Session");
    text.push_str(&body);
    text.push('\n');
    Ok(text)
}

/// The current time as RFC 3339 (UTC, seconds), for history entries.
pub fn now() -> String {
    humantime::format_rfc3339_seconds(std::time::SystemTime::now()).to_string()
}
