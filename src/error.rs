//! The crate's error type: every user-facing failure names where it happened.
//!
//! Parse errors carry the file, the (1-based) line and, where it makes sense, the column and
//! the field; the CLI prints them as `file:line:column: field: message` and exits 1.

use std::fmt;
use std::path::{Path, PathBuf};

/// Where in an input file something went wrong.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Location {
    /// The file, as the user named it (or a label such as `<stdin>`).
    pub file: String,
    /// 1-based line, 0 when unknown.
    pub line: usize,
    /// 1-based column, 0 when unknown.
    pub column: usize,
    /// The field, column name or variable the error is about, when there is one.
    pub field: Option<String>,
}

impl Location {
    /// A location in `file` at `line` (1-based).
    pub fn new(file: impl Into<String>, line: usize) -> Self {
        Location {
            file: file.into(),
            line,
            column: 0,
            field: None,
        }
    }

    /// The same location with a column.
    pub fn column(mut self, column: usize) -> Self {
        self.column = column;
        self
    }

    /// The same location naming a field.
    pub fn field(mut self, field: impl Into<String>) -> Self {
        self.field = Some(field.into());
        self
    }
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file)?;
        if self.line > 0 {
            write!(f, ":{}", self.line)?;
            if self.column > 0 {
                write!(f, ":{}", self.column)?;
            }
        }
        if let Some(field) = &self.field {
            write!(f, ": {field}")?;
        }
        Ok(())
    }
}

/// Every error bnlab reports.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating-system error.
        source: std::io::Error,
    },
    /// Malformed input at a known place.
    #[error("{location}: {message}")]
    Parse {
        /// Where.
        location: Location,
        /// What is wrong, in words a user understands.
        message: String,
    },
    /// Adding an arc would close a directed cycle; `path` is the whole cycle, first node repeated last.
    #[error("arc {from} -> {to} would close the cycle {}", path.join(" -> "))]
    Cycle {
        /// Tail of the refused arc.
        from: String,
        /// Head of the refused arc.
        to: String,
        /// The cycle the arc would close, starting and ending at `from`.
        path: Vec<String>,
    },
    /// A name (node, state, algorithm, ...) that is not known.
    #[error("unknown {kind} '{name}'{}", hint_suffix(.hint))]
    Unknown {
        /// What kind of thing was named ("node", "state", ...).
        kind: &'static str,
        /// The name as given.
        name: String,
        /// Optional hint, e.g. the valid names.
        hint: Option<String>,
    },
    /// A request that is well-formed but cannot be honoured (too large, inconsistent options, ...).
    #[error("{0}")]
    Invalid(String),
}

fn hint_suffix(hint: &Option<String>) -> String {
    match hint {
        Some(h) => format!(" ({h})"),
        None => String::new(),
    }
}

impl Error {
    /// A parse error at `location`.
    pub fn parse(location: Location, message: impl Into<String>) -> Self {
        Error::Parse {
            location,
            message: message.into(),
        }
    }

    /// An I/O error on `path`.
    pub fn io(path: impl AsRef<Path>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.as_ref().to_path_buf(),
            source,
        }
    }

    /// A generic invalid-request error.
    pub fn invalid(message: impl Into<String>) -> Self {
        Error::Invalid(message.into())
    }

    /// An unknown name.
    pub fn unknown(kind: &'static str, name: impl Into<String>) -> Self {
        Error::Unknown {
            kind,
            name: name.into(),
            hint: None,
        }
    }
}

/// The crate's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn location_formats_file_line_column_field() {
        let l = Location::new("a.bif", 3).column(7).field("probability");
        assert_eq!(l.to_string(), "a.bif:3:7: probability");
        let e = Error::parse(l, "expected ';'");
        assert_eq!(e.to_string(), "a.bif:3:7: probability: expected ';'");
    }

    #[test]
    fn cycle_error_shows_whole_path() {
        let e = Error::Cycle {
            from: "C".into(),
            to: "A".into(),
            path: vec!["C".into(), "A".into(), "B".into(), "C".into()],
        };
        assert_eq!(
            e.to_string(),
            "arc C -> A would close the cycle C -> A -> B -> C"
        );
    }
}
