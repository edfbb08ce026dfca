//! Session files: versioned pretty RON, atomic save with a `.bak` of the previous file.

use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::{Error, Result};

pub use crate::io_util::{parse_ron, ron_error};

/// Pretty RON text of a value.
pub fn to_ron<T: Serialize>(value: &T) -> Result<String> {
    let cfg = ron::ser::PrettyConfig::new()
        .depth_limit(3)
        .separate_tuple_members(false)
        .indentor("    ".to_string())
        .struct_names(false);
    ron::ser::to_string_pretty(value, cfg).map_err(|e| Error::internal(format!("RON: {e}")))
}

/// The backup path of a session file (`grasp.ron` -> `grasp.ron.bak`).
pub fn backup_path(path: &Path) -> PathBuf {
    let mut s = path.as_os_str().to_owned();
    s.push(".bak");
    PathBuf::from(s)
}

/// Saves `text` to `path` atomically, keeping the previous file (if any) as `path.bak`.
/// The old file is copied to the backup atomically (temp file, then rename) before the temp
/// file is renamed over it, so at every moment either the old or the new complete file is at
/// `path`, and the backup is either the previous complete backup or the new one. A symlinked
/// session is resolved first: the file it points to is saved and backed up beside itself.
pub fn save_with_backup(path: &Path, text: &str) -> Result<()> {
    if crate::io_util::is_special(path) {
        return crate::io_util::write_string_atomic(path, text);
    }
    let target = crate::io_util::resolve_symlinks(path)?;
    if target.is_file() {
        crate::io_util::copy_atomic(&target, &backup_path(&target))?;
    }
    crate::io_util::write_string_atomic(path, text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn backup_is_replaced_atomically() {
        // The old backup is a hard link to another file: a copy that writes through it (the
        // old behaviour) changes that file; an atomic replace leaves it alone.
        let dir = tempfile::tempdir().unwrap();
        let s = dir.path().join("s.ron");
        let other = dir.path().join("elsewhere");
        std::fs::write(&s, "v1").unwrap();
        std::fs::write(&other, "keep me").unwrap();
        std::fs::hard_link(&other, backup_path(&s)).unwrap();
        save_with_backup(&s, "v2").unwrap();
        assert_eq!(std::fs::read_to_string(&s).unwrap(), "v2");
        assert_eq!(std::fs::read_to_string(backup_path(&s)).unwrap(), "v1");
        assert_eq!(std::fs::read_to_string(&other).unwrap(), "keep me");
    }

    #[cfg(unix)]
    #[test]
    fn symlinked_session_saves_its_target() {
        let dir = tempfile::tempdir().unwrap();
        let real = dir.path().join("real.ron");
        let link = dir.path().join("link.ron");
        std::fs::write(&real, "v1").unwrap();
        std::os::unix::fs::symlink(&real, &link).unwrap();
        save_with_backup(&link, "v2").unwrap();
        assert!(std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink());
        assert_eq!(std::fs::read_to_string(&real).unwrap(), "v2");
        assert_eq!(std::fs::read_to_string(backup_path(&real)).unwrap(), "v1");
    }
}
