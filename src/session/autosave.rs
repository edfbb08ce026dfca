//! Autosaves: where a TUI that is interrupted (signal, hang-up) saves unsaved changes, and
//! how a later start finds them again.
//!
//! The autosave of `NAME.ron` is `NAME.autosave.ron` beside it. When that folder is not
//! writable, it goes to `$XDG_STATE_HOME/bnlab/` (default `~/.local/state/bnlab/`), else to
//! the temporary folder's `bnlab/`, as `NAME-HASH.autosave.ron`, where HASH identifies the
//! session file's absolute path (two sessions of the same name in different folders do not
//! collide). The autosave keeps the header comments of the session file.
//!
//! The temporary folder is shared with other users, so a fallback folder is private (Unix):
//! created with mode 0700, refused when it is a symlink, not a folder or owned by another
//! user, and tightened to 0700 when it is looser. A fallback autosave is written 0600
//! through a temp file opened with `O_CREAT | O_EXCL | O_NOFOLLOW` and renamed over the
//! target, and a target that is a symlink or someone else's file is refused, never followed;
//! the reopen prompt offers only fallback autosaves that are our own regular files in such
//! a folder.

use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::time::SystemTime;

use sha2::{Digest, Sha256};

use crate::session::{save_with_comments_of, text_with_comments_of, Session};
use crate::{Error, Result};

/// The environment the fallback folders come from (`XDG_STATE_HOME`, `HOME`, `TMPDIR`):
/// the process's, or a test's.
type Env<'a> = &'a dyn Fn(&str) -> Option<OsString>;

fn process_env(var: &str) -> Option<OsString> {
    std::env::var_os(var)
}

/// The autosave beside the session file: `NAME.autosave.ron`.
pub fn local_path(session: &Path) -> PathBuf {
    session.with_extension("autosave.ron")
}

/// The folders an autosave falls back to, in order: `$XDG_STATE_HOME/bnlab` (or
/// `$HOME/.local/state/bnlab`), then `bnlab` in the temporary folder.
pub fn fallback_dirs() -> Vec<PathBuf> {
    fallback_dirs_in(&process_env)
}

fn fallback_dirs_in(env: Env) -> Vec<PathBuf> {
    let mut dirs = Vec::new();
    match env("XDG_STATE_HOME").filter(|v| !v.is_empty()) {
        Some(x) => dirs.push(PathBuf::from(x).join("bnlab")),
        None => {
            if let Some(home) = env("HOME").filter(|v| !v.is_empty()) {
                dirs.push(PathBuf::from(home).join(".local/state/bnlab"));
            }
        }
    }
    // std::env::temp_dir's rule: $TMPDIR, else /tmp.
    let tmp = env("TMPDIR")
        .filter(|v| !v.is_empty())
        .map(PathBuf::from)
        .unwrap_or_else(std::env::temp_dir);
    dirs.push(tmp.join("bnlab"));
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
    candidates_in(session, &process_env)
}

fn candidates_in(session: &Path, env: Env) -> Vec<PathBuf> {
    let name = fallback_name(session);
    let mut v = vec![local_path(session)];
    v.extend(fallback_dirs_in(env).into_iter().map(|d| d.join(&name)));
    v
}

/// Saves `s` as the autosave of `session`: beside it if possible, else in the first fallback
/// folder that works (private, see the module docs). Returns where it wrote; the error is
/// the one of the local attempt when every place fails.
pub fn write(s: &Session, session: &Path) -> Result<PathBuf> {
    write_in(s, session, &process_env)
}

fn write_in(s: &Session, session: &Path, env: Env) -> Result<PathBuf> {
    let all = candidates_in(session, env);
    let mut first_err = None;
    for (k, p) in all.iter().enumerate() {
        let saved = if k == 0 {
            save_with_comments_of(s, p, session)
        } else {
            text_with_comments_of(s, session).and_then(|text| write_private(p, &text))
        };
        match saved {
            Ok(()) => return Ok(p.clone()),
            Err(e) => {
                first_err.get_or_insert(e);
            }
        }
    }
    Err(first_err.unwrap_or_else(|| Error::internal("no autosave path to try")))
}

/// The effective user id (Unix).
#[cfg(unix)]
fn euid() -> u32 {
    // SAFETY: geteuid has no preconditions and cannot fail.
    unsafe { libc::geteuid() }
}

/// Makes `dir` a private folder of ours (see the module docs) or says why it cannot be one.
#[cfg(unix)]
fn private_dir(dir: &Path) -> Result<()> {
    use std::os::unix::fs::{DirBuilderExt, MetadataExt, PermissionsExt};
    if let Some(parent) = dir.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).map_err(|e| Error::io(parent, e))?;
    }
    match std::fs::DirBuilder::new().mode(0o700).create(dir) {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
        Err(e) => return Err(Error::io(dir, e)),
    }
    let m = std::fs::symlink_metadata(dir).map_err(|e| Error::io(dir, e))?;
    if m.file_type().is_symlink() || !m.is_dir() {
        return Err(Error::inconsistent(format!(
            "{}: the autosave folder is a symlink or not a folder; refused",
            dir.display()
        )));
    }
    if m.uid() != euid() {
        return Err(Error::inconsistent(format!(
            "{}: the autosave folder belongs to user {}, not to you; refused",
            dir.display(),
            m.uid()
        )));
    }
    if m.mode() & 0o077 != 0 {
        std::fs::set_permissions(dir, std::fs::Permissions::from_mode(0o700))
            .map_err(|e| Error::io(dir, e))?;
    }
    Ok(())
}

#[cfg(not(unix))]
fn private_dir(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))
}

/// Whether `p` is a regular file of ours (not a symlink), in a folder that is ours, not a
/// symlink and writable by nobody else: what may be offered or replaced as an autosave in a
/// fallback folder.
#[cfg(unix)]
fn trusted(p: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    let Some(dir) = p.parent() else {
        return false;
    };
    let ok_dir = std::fs::symlink_metadata(dir).is_ok_and(|m| {
        m.is_dir() && !m.file_type().is_symlink() && m.uid() == euid() && m.mode() & 0o022 == 0
    });
    ok_dir
        && std::fs::symlink_metadata(p).is_ok_and(|m| m.file_type().is_file() && m.uid() == euid())
}

#[cfg(not(unix))]
fn trusted(p: &Path) -> bool {
    std::fs::symlink_metadata(p).is_ok_and(|m| m.file_type().is_file())
}

/// Writes `text` to `path` in a fallback folder (see the module docs): the folder made
/// private, a planted symlink or foreign file at `path` refused, the temp file created new
/// (`O_EXCL`, `O_NOFOLLOW`, mode 0600), synced and renamed over `path`.
fn write_private(path: &Path, text: &str) -> Result<()> {
    use std::io::Write;
    let dir = path.parent().unwrap_or(Path::new("."));
    private_dir(dir)?;
    if std::fs::symlink_metadata(path).is_ok() && !trusted(path) {
        return Err(Error::inconsistent(format!(
            "{}: a symlink or another user's file is in the autosave's place; refused \
             (remove it to autosave there)",
            path.display()
        )));
    }
    let name = path.file_name().unwrap_or_default().to_string_lossy();
    let tmp = dir.join(format!(".{name}.{}.tmp", std::process::id()));
    // A temp file of ours left by a killed autosave of this very process id is ours to
    // replace; anything else at that name makes the exclusive create fail below.
    if trusted(&tmp) {
        let _ = std::fs::remove_file(&tmp);
    }
    let mut opts = std::fs::OpenOptions::new();
    opts.write(true).create_new(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        opts.mode(0o600).custom_flags(libc::O_NOFOLLOW);
    }
    let result = (|| {
        let mut f = opts.open(&tmp).map_err(|e| Error::io(&tmp, e))?;
        f.write_all(text.as_bytes())
            .map_err(|e| Error::io(&tmp, e))?;
        f.sync_all().map_err(|e| Error::io(&tmp, e))?;
        drop(f);
        std::fs::rename(&tmp, path).map_err(|e| Error::io(path, e))
    })();
    if result.is_err() && trusted(&tmp) {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

fn modified(p: &Path) -> Option<SystemTime> {
    let m = std::fs::metadata(p).ok()?;
    m.is_file().then(|| m.modified().ok()).flatten()
}

/// The newest autosave of `session` that is newer than the session file (or any autosave
/// when the session file does not exist): the changes a killed TUI saved and nobody has
/// saved since. A fallback autosave counts only when it is `trusted` (ours, not a
/// symlink, in a private folder).
pub fn newer_than_session(session: &Path) -> Option<PathBuf> {
    newer_than_session_in(session, &process_env)
}

fn newer_than_session_in(session: &Path, env: Env) -> Option<PathBuf> {
    let base = modified(session);
    candidates_in(session, env)
        .into_iter()
        .enumerate()
        .filter(|(k, p)| *k == 0 || trusted(p))
        .filter_map(|(_, p)| modified(&p).map(|t| (t, p)))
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

    /// The shared temporary folder (issue 29): `TMPDIR` is a temp dir, the session's folder
    /// does not exist (so the local autosave fails) and there is no state folder. A planted
    /// symlink in `$TMPDIR/bnlab/` is refused and its victim untouched, and it is not
    /// offered; the folder is made 0700 and the autosave is written 0600; a folder owned by
    /// someone else or a symlinked folder is refused.
    #[cfg(unix)]
    #[test]
    fn the_shared_fallback_folder_is_private_and_refuses_planted_links() {
        use std::os::unix::fs::{MetadataExt, PermissionsExt};
        let tmp = tempfile::tempdir().unwrap();
        let tmpdir = tmp.path().join("shared");
        std::fs::create_dir_all(&tmpdir).unwrap();
        let env = |var: &str| -> Option<OsString> {
            (var == "TMPDIR").then(|| tmpdir.clone().into_os_string())
        };
        let sp = tmp.path().join("gone/t.ron");
        let name = fallback_name(&sp);
        let folder = tmpdir.join("bnlab");
        // Someone made the folder world-writable and planted a link to a victim.
        std::fs::create_dir(&folder).unwrap();
        std::fs::set_permissions(&folder, std::fs::Permissions::from_mode(0o777)).unwrap();
        let victim = tmp.path().join("victim.txt");
        std::fs::write(&victim, "precious\n").unwrap();
        let planted = folder.join(&name);
        std::os::unix::fs::symlink(&victim, &planted).unwrap();
        assert_eq!(
            newer_than_session_in(&sp, &env),
            None,
            "a planted link is offered"
        );
        let e = write_in(&session(), &sp, &env).unwrap_err();
        assert!(
            e.to_string().contains("t.ron") || e.to_string().contains("gone"),
            "{e}"
        );
        assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious\n");
        assert!(std::fs::symlink_metadata(&planted)
            .unwrap()
            .file_type()
            .is_symlink());
        // The folder was tightened to 0700 on the way.
        let mode = std::fs::metadata(&folder).unwrap().mode() & 0o777;
        assert_eq!(mode, 0o700);
        // With the link gone, the autosave is written 0600 and offered.
        std::fs::remove_file(&planted).unwrap();
        let wrote = write_in(&session(), &sp, &env).unwrap();
        assert_eq!(wrote, planted);
        let m = std::fs::symlink_metadata(&wrote).unwrap();
        assert!(m.file_type().is_file());
        assert_eq!(m.mode() & 0o777, 0o600);
        assert_eq!(newer_than_session_in(&sp, &env), Some(wrote.clone()));
        // A symlinked folder is refused (and nothing is written through it).
        std::fs::remove_file(&wrote).unwrap();
        std::fs::remove_dir(&folder).unwrap();
        let elsewhere = tmp.path().join("elsewhere");
        std::fs::create_dir(&elsewhere).unwrap();
        std::os::unix::fs::symlink(&elsewhere, &folder).unwrap();
        assert!(write_in(&session(), &sp, &env).is_err());
        assert_eq!(std::fs::read_dir(&elsewhere).unwrap().count(), 0);
        // A folder owned by another user is refused (when we can make one: as root).
        if euid() == 0 {
            std::fs::remove_file(&folder).unwrap();
            std::fs::create_dir(&folder).unwrap();
            let c = std::ffi::CString::new(folder.as_os_str().as_encoded_bytes()).unwrap();
            // SAFETY: a valid NUL-terminated path.
            assert_eq!(unsafe { libc::chown(c.as_ptr(), 12345, 12345) }, 0);
            let e = write_in(&session(), &sp, &env).unwrap_err();
            let _ = e;
            assert_eq!(std::fs::read_dir(&folder).unwrap().count(), 0);
        }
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
