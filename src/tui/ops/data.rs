//! Opening a data file: the read job and what its result does to the session (new default
//! nodes when the session's do not fit the file's columns).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::prep::spec::NodeSpec;
use crate::session::commands::Command;
use crate::session::compute;

use super::common::{command, error, info, register_job, start_prepare};
use crate::tui::action::{JobKind, Pane};
use crate::tui::app::{App, Workspace};
use crate::tui::jobs::JobRequest;

/// `target` relative to the directory `base` when both exist and share a root, else
/// `target` made absolute.
pub fn relative_to(base: &Path, target: &Path) -> String {
    let Ok(t) = target.canonicalize() else {
        return target.display().to_string();
    };
    let Ok(b) = base.canonicalize() else {
        return t.display().to_string();
    };
    let bc: Vec<_> = b.components().collect();
    let tc: Vec<_> = t.components().collect();
    let common = bc.iter().zip(&tc).take_while(|(x, y)| x == y).count();
    if common <= 1 && bc.len() > 1 {
        return t.display().to_string();
    }
    let mut r = PathBuf::new();
    for _ in common..bc.len() {
        r.push("..");
    }
    for c in &tc[common..] {
        r.push(c);
    }
    r.display().to_string()
}

/// Queues reading the data file `path` (relative to the working directory).
pub(crate) fn open_data(app: &mut App, path: PathBuf) {
    if path.as_os_str().is_empty() {
        error(app, "no data file typed");
        return;
    }
    if path.is_dir() {
        error(
            app,
            format!("{} is a directory, not a CSV file", path.display()),
        );
        return;
    }
    if !path.is_file() {
        error(app, format!("no such file: {}", path.display()));
        return;
    }
    if app.running(JobKind::LoadData).is_some() {
        error(app, "already reading a data file: wait for it");
        return;
    }
    let stored = relative_to(&app.base(), &path);
    let id = register_job(app, JobKind::LoadData, None);
    app.pending.push(JobRequest::LoadData {
        id,
        path: path.clone(),
        stored,
        nodes: app.session.nodes.clone(),
        missing: app.session.missing,
    });
    info(app, format!("reading {}", path.display()));
}

/// Makes a read data file the session's data and prepares it.
pub(crate) fn data_loaded(
    app: &mut App,
    table: Arc<crate::data::mixed::MixedTable>,
    sha256: String,
    stored: String,
    nodes: Vec<NodeSpec>,
    missing: Vec<String>,
) {
    let had = app.session.nodes.len();
    let defaults = nodes.len();
    let old_path = app.session.data.path.clone();
    if !command(
        app,
        Command::SetData {
            path: stored.clone(),
            nodes,
        },
    ) {
        return;
    }
    app.session.data.sha256 = Some(sha256);
    let truth_moved = follow_truth(app, &old_path, &stored);
    app.ws = Workspace {
        table: Some(table),
        ..Default::default()
    };
    app.nodes.selected = 0;
    app.nodes.draft = None;
    app.confusion.draft = None;
    app.pane = Pane::DATA;
    start_prepare(app);
    let what = if defaults == 0 {
        format!("data {stored}: the {had} nodes fit its columns; preparing")
    } else if had == 0 {
        format!("data {stored}: {defaults} nodes from its columns; preparing")
    } else {
        format!(
            "data {stored}: {defaults} default nodes (the session's nodes lack columns: {}); preparing",
            missing.join(", ")
        )
    };
    match truth_moved {
        Some(t) => info(app, format!("{what}; the truth network follows it: {t}")),
        None => info(app, what),
    }
}

/// A session copied out of its folder keeps `../data/X/truth.dot` next to its old data
/// path: when the data is re-pointed (`--data`, `o`) and the relative truth no longer
/// exists, it follows the data to the new data's folder if the file is there. Returns the
/// new truth path.
fn follow_truth(app: &mut App, old_data: &str, new_data: &str) -> Option<String> {
    let truth = app.session.truth.clone()?;
    let base = app.base();
    if !Path::new(&truth).is_relative() || compute::resolve(&base, &truth).exists() {
        return None;
    }
    let old_dir = Path::new(old_data).parent()?;
    let rest = Path::new(&truth).strip_prefix(old_dir).ok()?;
    let moved = Path::new(new_data).parent()?.join(rest);
    let moved = moved.display().to_string();
    compute::resolve(&base, &moved).exists().then(|| {
        app.session.truth = Some(moved.clone());
        moved
    })
}
