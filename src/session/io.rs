//! Session files: versioned pretty RON, atomic save with a `.bak` of the previous file.

use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;
use serde::Serialize;

use crate::error::Location;
use crate::{Error, Result};

/// Turns a RON error into a parse error naming file, line and column.
pub fn ron_error(file: &str, e: &ron::error::SpannedError) -> Error {
    Error::parse(
        Location::new(file, e.span.start.line).column(e.span.start.col),
        e.code.to_string(),
    )
}

/// Parses RON text into `T`, with file/line/column in errors.
pub fn parse_ron<T: DeserializeOwned>(file: &str, text: &str) -> Result<T> {
    ron::Options::default()
        .from_str(text)
        .map_err(|e| ron_error(file, &e))
}

/// Pretty RON text of a value.
pub fn to_ron<T: Serialize>(value: &T) -> Result<String> {
    let cfg = ron::ser::PrettyConfig::new()
        .depth_limit(3)
        .separate_tuple_members(false)
        .indentor("    ".to_string())
        .struct_names(false);
    ron::ser::to_string_pretty(value, cfg).map_err(|e| Error::invalid(format!("RON: {e}")))
}

/// The backup path of a session file (`grasp.ron` -> `grasp.ron.bak`).
pub fn backup_path(path: &Path) -> PathBuf {
    let mut s = path.as_os_str().to_owned();
    s.push(".bak");
    PathBuf::from(s)
}

/// Saves `text` to `path` atomically, keeping the previous file (if any) as `path.bak`.
/// The old file is copied to the backup before the temp file is renamed over it, so at
/// every moment either the old or the new complete file is at `path`.
pub fn save_with_backup(path: &Path, text: &str) -> Result<()> {
    if path.exists() {
        std::fs::copy(path, backup_path(path)).map_err(|e| Error::io(backup_path(path), e))?;
    }
    crate::io_util::write_string_atomic(path, text)
}
