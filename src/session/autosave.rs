//! Autosaves: where a TUI that is interrupted (signal, hang-up) saves unsaved changes, and
//! how a later start finds them again.
//!
//! The autosave of `NAME.ron` is `NAME.autosave.ron` beside it. When that folder is not
//! writable, it goes to `$XDG_STATE_HOME/bnlab/` (default `~/.local/state/bnlab/`), else to
//! the temporary folder's `bnlab/`, as `NAME-HASH.autosave.ron`, where HASH identifies the
//! session file's absolute path (two sessions of the same name in different folders do not
//! collide). The autosave keeps the header comments of the session file.

use std::path::{Path, PathBuf};
use std::time::SystemTime;

use sha2::{Digest, Sha256};

use crate::session::{save_with_comments_of, Session};
use crate::Result;

/// The autosave beside the session file: `NAME.autosave.ron`.
pub fn local_path(session: &Path) -> PathBuf {
    session.with_extension("autosave.ron")
}

/// The folders an autosave falls back to, in order: `$XDG_STATE_HOME/bnlab` (or
/// `$HOME/.local/state/bnlab`), then `bnlab` in the temporary folder.
pub fn fallback_dirs() -> Vec<PathBuf> {
    let mut dirs = Vec::new();
    match std::env::var_os("XDG_STATE_HOME").filter(|v| !v.is_empty()) {
        Some(x) => dirs.push(PathBuf::from(x).join("bnlab")),
        None => {
            if let Some(home) = std::env::var_os("HOME").filter(|v| !v.is_empty()) {
                dirs.push(PathBuf::from(home).join(".local/state/bnlab"));
            }
        }
    }
    dirs.push(std::env::temp_dir().join("bnlab"));
    dirs
}

/// The file name of a fallback autosave of `session`: `NAME-HASH.autosave.ron`.
pub fn fallback_name(session: &Path) -> String {
    let abs = std::path::absolute(session).unwrap_or_else(|_| session.to_path_buf());
    let digest = Sha256::digest(abs.as_os_str().as_encoded_bytes());
    let hash: String = digest[..4].iter().map(|b| format!("{b:02x}")).collect();
    let stem = session
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "session".into());
    format!("{stem}-{hash}.autosave.ron")
}

/// Every place an autosave of `session` may be, in order of preference.
pub fn candidates(session: &Path) -> Vec<PathBuf> {
    let name = fallback_name(session);
    let mut v = vec![local_path(session)];
    v.extend(fallback_dirs().into_iter().map(|d| d.join(&name)));
    v
}

/// Saves `s` as the autosave of `session`: beside it if possible, else in the first fallback
/// folder that works. Returns where it wrote; the error is the one of the local attempt when
/// every place fails.
pub fn write(s: &Session, session: &Path) -> Result<PathBuf> {
    let all = candidates(session);
    let mut first_err = None;
    for (k, p) in all.iter().enumerate() {
        if k > 0 {
            if let Some(dir) = p.parent() {
                if std::fs::create_dir_all(dir).is_err() {
                    continue;
                }
            }
        }
        match save_with_comments_of(s, p, session) {
            Ok(()) => return Ok(p.clone()),
            Err(e) => {
                first_err.get_or_insert(e);
            }
        }
    }
    Err(first_err.expect("there is at least one candidate"))
}

fn modified(p: &Path) -> Option<SystemTime> {
    let m = std::fs::metadata(p).ok()?;
    m.is_file().then(|| m.modified().ok()).flatten()
}

/// The newest autosave of `session` that is newer than the session file (or any autosave
/// when the session file does not exist): the changes a killed TUI saved and nobody has
/// saved since.
pub fn newer_than_session(session: &Path) -> Option<PathBuf> {
    let base = modified(session);
    candidates(session)
        .into_iter()
        .filter_map(|p| modified(&p).map(|t| (t, p)))
        .filter(|(t, _)| base.is_none_or(|b| *t > b))
        .max_by_key(|(t, _)| *t)
        .map(|(_, p)| p)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn session() -> Session {
        let text = "// my grasp study\n// second line\nSession(version: 1, name: \"t\", seed: 1, \
                    data: (path: \"d.csv\"), nodes: [])\n";
        crate::session::parse("t.ron", text).unwrap()
    }

    #[test]
    fn autosave_keeps_header_comments_and_is_found_when_newer() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.ron");
        std::fs::write(&path, "// my grasp study\n// second line\nSession()\n").unwrap();
        assert_eq!(newer_than_session(&path), None);
        std::thread::sleep(std::time::Duration::from_millis(20));
        let wrote = write(&session(), &path).unwrap();
        assert_eq!(wrote, dir.path().join("t.autosave.ron"));
        let text = std::fs::read_to_string(&wrote).unwrap();
        assert!(
            text.starts_with("// my grasp study\n// second line\nSession("),
            "{text}"
        );
        assert_eq!(newer_than_session(&path), Some(wrote.clone()));
        // Saving the session afterwards makes the autosave stale.
        std::thread::sleep(std::time::Duration::from_millis(20));
        std::fs::write(&path, "// my grasp study\nSession()\n").unwrap();
        assert_eq!(newer_than_session(&path), None);
    }

    #[test]
    fn fallback_names_differ_by_folder() {
        assert_ne!(
            fallback_name(Path::new("/a/s.ron")),
            fallback_name(Path::new("/b/s.ron"))
        );
        assert!(fallback_name(Path::new("/a/s.ron")).starts_with("s-"));
    }
}
