//! The DAG pane's reference: what the DAG is compared with (off, the truth, or a DOT, BIF or
//! session file), its choice (`r` steps through the candidates found next to the truth, the
//! data and the session; `R` takes a typed path) and reading it for the DAG's nodes. The
//! setting is saved with the session ([`crate::session::model::Reference`]); the file read is
//! kept in the workspace and read again only when the setting or the DAG's nodes change.

use std::path::{Path, PathBuf};

use crate::session::compute::resolve;
use crate::session::model::Reference;
use crate::session::reference::{read_network, reference_for};

use super::common::{error, info};
use super::data::relative_to;
use crate::tui::app::{App, LoadedReference, ReferenceNet};
use crate::Error;

/// The error of an action that needs a DAG before there is one.
pub(crate) const NO_DAG: &str = "no DAG yet: learn in pane 2 (Enter)";

/// Reads a reference file for the DAG's nodes `names` ([`reference_for`]).
fn load(app: &App, path: &str, names: &[String]) -> Result<ReferenceNet, String> {
    reference_for(&app.base(), path, names).map_err(|e| e.to_string())
}

/// Reads the reference file of the setting for the current DAG's nodes, unless it was read
/// for them already (the truth and no reference need nothing read).
pub(crate) fn sync_reference(app: &mut App) {
    let r = app.reference();
    let Reference::File(path) = &r else {
        app.ws.reference = None;
        return;
    };
    let Some(names) = app.matrix_names().map(<[String]>::to_vec) else {
        return;
    };
    let key = (r.clone(), names);
    if app.ws.reference.as_ref().is_some_and(|l| l.key == key) {
        return;
    }
    let net = load(app, path, &key.1);
    app.ws.reference = Some(LoadedReference { key, net });
}

/// The largest structure file `r` reads while looking for candidates (bigger ones can be
/// typed with `R`).
const CANDIDATE_BYTES: u64 = 256 * 1024;

/// Structure files (`.dot`, `.gv`, `.bif`) in `dir`, and with `sessions` the session files
/// (`.ron`, not autosaves), sorted by name.
fn files_in(dir: &Path, sessions: bool) -> Vec<PathBuf> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut out: Vec<PathBuf> = entries
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.is_file())
        .filter(|p| std::fs::metadata(p).is_ok_and(|m| m.len() <= CANDIDATE_BYTES))
        .filter(|p| {
            let name = p
                .file_name()
                .map(|n| n.to_string_lossy())
                .unwrap_or_default();
            let ext = p
                .extension()
                .map(|e| e.to_string_lossy().to_ascii_lowercase())
                .unwrap_or_default();
            matches!(ext.as_str(), "dot" | "gv" | "bif")
                || (sessions && ext == "ron" && !name.ends_with(".autosave.ron"))
        })
        .collect();
    out.sort();
    out
}

/// The references `r` steps through: off, the truth (when the session has one), then the
/// networks that share at least two nodes with the DAG: DOT and BIF files in the folders of
/// the truth and the data file, and other sessions (and structure files) in the session's
/// folder; the current file reference is kept among them.
pub(crate) fn candidates(app: &App) -> Vec<Reference> {
    let mut out = vec![Reference::Off];
    if app.session.truth.is_some() {
        out.push(Reference::Truth);
    }
    let Some(names) = app.matrix_names() else {
        return out;
    };
    let base = app.base();
    let canon = |p: &Path| p.canonicalize().unwrap_or_else(|_| p.to_path_buf());
    let truth = app
        .session
        .truth
        .as_ref()
        .map(|t| canon(&resolve(&base, t)));
    let me = canon(&app.path);
    let mut dirs: Vec<(PathBuf, bool)> = Vec::new();
    for f in [app.session.truth.as_ref(), Some(&app.session.data.path)]
        .into_iter()
        .flatten()
        .filter(|f| !f.is_empty())
    {
        if let Some(d) = resolve(&base, f).parent() {
            dirs.push((d.to_path_buf(), false));
        }
    }
    dirs.push((base.clone(), true));
    let mut seen: Vec<PathBuf> = Vec::new();
    for (dir, sessions) in dirs {
        for file in files_in(&dir, sessions) {
            let c = canon(&file);
            if Some(&c) == truth.as_ref() || c == me || seen.contains(&c) {
                continue;
            }
            seen.push(c);
            let Ok(net) = read_network(&file) else {
                continue;
            };
            if net.names.iter().filter(|n| names.contains(n)).count() >= 2 {
                out.push(Reference::File(relative_to(&base, &file)));
            }
        }
    }
    let current = app.reference();
    if !out.contains(&current) {
        out.push(current);
    }
    out
}

/// Sets the reference (none stored when it is what an absent setting means) and says what
/// the comparison gives.
pub(crate) fn set_reference(app: &mut App, r: Reference) {
    let default = if app.session.truth.is_some() {
        Reference::Truth
    } else {
        Reference::Off
    };
    let stored = (r != default).then_some(r.clone());
    if app.session.reference != stored {
        app.session.reference = stored;
        app.dirty = true;
    }
    sync_reference(app);
    describe(app, &r);
}

/// The status line after choosing `r`.
fn describe(app: &mut App, r: &Reference) {
    let keys = "r: next, R: a path";
    match r {
        Reference::Off => info(app, format!("no reference: nothing compared ({keys})")),
        Reference::Truth if app.ws.truth.is_none() => info(
            app,
            format!("reference: the truth, once the data is prepared ({keys})"),
        ),
        Reference::Truth => info(app, format!("reference: the truth ({keys})")),
        Reference::File(_) => match app.ws.reference.as_ref().map(|l| &l.net) {
            Some(Ok(net)) => {
                let has = net.covered.iter().filter(|c| **c).count();
                let mut m = format!("reference: {}", net.label);
                if has < net.covered.len() {
                    m.push_str(&format!(", over {has} of {} nodes", net.covered.len()));
                }
                info(app, format!("{m} ({keys})"));
            }
            Some(Err(e)) => {
                let e = e.clone();
                error(app, format!("reference: {e}"));
            }
            None => info(app, format!("reference: not read ({keys})")),
        },
    }
}

/// `r`: the next candidate reference.
pub(crate) fn next_reference(app: &mut App) {
    if app.matrix_names().is_none() {
        error(app, "no DAG yet: learn in pane 2 (Enter)");
        return;
    }
    let c = candidates(app);
    let cur = app.reference();
    let i = c
        .iter()
        .position(|x| *x == cur)
        .map_or(0, |i| (i + 1) % c.len());
    set_reference(app, c[i].clone());
}

/// `R`: a typed path (relative to the working directory) becomes the reference, if it can
/// be read and shares a node with the DAG (else the prompt stays open with the reason).
pub(crate) fn typed_reference(app: &mut App, text: &str) -> crate::Result<()> {
    if text.is_empty() {
        return Err(Error::bad_param(
            "give a DOT, BIF or session file (Esc cancels)",
        ));
    }
    let Some(names) = app.matrix_names().map(<[String]>::to_vec) else {
        return Err(Error::no_data(NO_DAG));
    };
    let stored = relative_to(&app.base(), Path::new(text));
    let net = reference_for(&app.base(), &stored, &names)?;
    let r = Reference::File(stored);
    app.ws.reference = Some(LoadedReference {
        key: (r.clone(), names),
        net: Ok(net),
    });
    set_reference(app, r);
    Ok(())
}

/// The text the `R` prompt starts with: the file compared with, else the truth's folder, else
/// the session's (relative to the working directory, as typed paths are).
pub(crate) fn prompt_text(app: &App) -> String {
    let base = app.base();
    match app.reference() {
        Reference::File(p) => resolve(&base, &p).display().to_string(),
        _ => {
            let dir = app
                .session
                .truth
                .as_ref()
                .and_then(|t| resolve(&base, t).parent().map(Path::to_path_buf))
                .unwrap_or(base);
            format!("{}/", dir.display())
        }
    }
}
