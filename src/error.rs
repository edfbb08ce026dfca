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
    /// An arc from a node to itself.
    #[error("arc {node} -> {node} is a self-loop (a DAG has none)")]
    SelfLoop {
        /// The node.
        node: String,
    },
    /// A parameter or option value out of its range, or given where it does not apply
    /// (fix the setting).
    #[error("{0}")]
    BadParameter(String),
    /// A request too large for this machine or for what bnlab supports (memory, table
    /// sizes, state counts, node counts); shrink the problem or raise the limit named.
    #[error("{0}")]
    TooLarge(String),
    /// Inputs that contradict each other or themselves (data against a network, constraints
    /// against each other, mismatched shapes, impossible evidence).
    #[error("{0}")]
    Inconsistent(String),
    /// Nothing, or not enough, to work on: no rows, no runs, a missing data file, settings
    /// or results that are not there yet.
    #[error("{0}")]
    NoData(String),
    /// The work was cancelled by the user before it had a result.
    #[error("{0}")]
    Cancelled(String),
    /// A failure outside the input: the terminal, a thread pool, a serialiser, an external
    /// program, or a broken internal invariant.
    #[error("{0}")]
    Internal(String),
}

/// What kind of error an [`Error`] is, for callers that act on the kind rather than the
/// message (`Error::kind`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ErrorKind {
    /// [`Error::Io`].
    Io,
    /// [`Error::Parse`].
    Parse,
    /// [`Error::Cycle`] or [`Error::SelfLoop`]: a graph that would not be acyclic.
    Cycle,
    /// [`Error::Unknown`].
    Unknown,
    /// [`Error::BadParameter`].
    BadParameter,
    /// [`Error::TooLarge`].
    TooLarge,
    /// [`Error::Inconsistent`].
    Inconsistent,
    /// [`Error::NoData`].
    NoData,
    /// [`Error::Cancelled`].
    Cancelled,
    /// [`Error::Internal`].
    Internal,
}

/// A copy of the error. `std::io::Error` is not `Clone`, so an I/O error's source is copied as
/// a new `io::Error` of the same kind and text (its OS code is then only in the text). For
/// messages that travel on (the TUI's job results are cloned with its actions).
impl Clone for Error {
    fn clone(&self) -> Self {
        match self {
            Error::Io { path, source } => Error::Io {
                path: path.clone(),
                source: std::io::Error::new(source.kind(), source.to_string()),
            },
            Error::Parse { location, message } => Error::Parse {
                location: location.clone(),
                message: message.clone(),
            },
            Error::Cycle { from, to, path } => Error::Cycle {
                from: from.clone(),
                to: to.clone(),
                path: path.clone(),
            },
            Error::SelfLoop { node } => Error::SelfLoop { node: node.clone() },
            Error::Unknown { kind, name, hint } => Error::Unknown {
                kind,
                name: name.clone(),
                hint: hint.clone(),
            },
            Error::BadParameter(m) => Error::BadParameter(m.clone()),
            Error::TooLarge(m) => Error::TooLarge(m.clone()),
            Error::Inconsistent(m) => Error::Inconsistent(m.clone()),
            Error::NoData(m) => Error::NoData(m.clone()),
            Error::Cancelled(m) => Error::Cancelled(m.clone()),
            Error::Internal(m) => Error::Internal(m.clone()),
        }
    }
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

    /// A bad parameter or option value ([`Error::BadParameter`]).
    pub fn bad_param(message: impl Into<String>) -> Self {
        Error::BadParameter(message.into())
    }

    /// A request too large ([`Error::TooLarge`]).
    pub fn too_large(message: impl Into<String>) -> Self {
        Error::TooLarge(message.into())
    }

    /// Inputs that contradict each other ([`Error::Inconsistent`]).
    pub fn inconsistent(message: impl Into<String>) -> Self {
        Error::Inconsistent(message.into())
    }

    /// Nothing to work on ([`Error::NoData`]).
    pub fn no_data(message: impl Into<String>) -> Self {
        Error::NoData(message.into())
    }

    /// Cancelled before a result ([`Error::Cancelled`]).
    pub fn cancelled(message: impl Into<String>) -> Self {
        Error::Cancelled(message.into())
    }

    /// A failure outside the input ([`Error::Internal`]).
    pub fn internal(message: impl Into<String>) -> Self {
        Error::Internal(message.into())
    }

    /// The kind of this error.
    pub fn kind(&self) -> ErrorKind {
        match self {
            Error::Io { .. } => ErrorKind::Io,
            Error::Parse { .. } => ErrorKind::Parse,
            Error::Cycle { .. } | Error::SelfLoop { .. } => ErrorKind::Cycle,
            Error::Unknown { .. } => ErrorKind::Unknown,
            Error::BadParameter(_) => ErrorKind::BadParameter,
            Error::TooLarge(_) => ErrorKind::TooLarge,
            Error::Inconsistent(_) => ErrorKind::Inconsistent,
            Error::NoData(_) => ErrorKind::NoData,
            Error::Cancelled(_) => ErrorKind::Cancelled,
            Error::Internal(_) => ErrorKind::Internal,
        }
    }

    /// The same error with its message rewritten by `f`, for the kinds that are a message
    /// (bad parameter, too large, inconsistent, no data, cancelled, internal); other errors
    /// are returned unchanged. For adding context (`node 'x': ...`) without losing the kind.
    pub fn map_message(self, f: impl FnOnce(String) -> String) -> Self {
        match self {
            Error::BadParameter(m) => Error::BadParameter(f(m)),
            Error::TooLarge(m) => Error::TooLarge(f(m)),
            Error::Inconsistent(m) => Error::Inconsistent(f(m)),
            Error::NoData(m) => Error::NoData(f(m)),
            Error::Cancelled(m) => Error::Cancelled(f(m)),
            Error::Internal(m) => Error::Internal(f(m)),
            e => e,
        }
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
    fn kinds_keep_their_message_and_map_message_keeps_the_kind() {
        let e = Error::too_large("a table of 1e12 entries");
        assert_eq!(e.kind(), ErrorKind::TooLarge);
        let e = e.map_message(|m| format!("node 'x': {m}"));
        assert_eq!(e.kind(), ErrorKind::TooLarge);
        assert_eq!(e.to_string(), "node 'x': a table of 1e12 entries");
        // Errors that are not a bare message are left as they are.
        let u = Error::unknown("node", "q").map_message(|m| format!("ctx: {m}"));
        assert_eq!(u.kind(), ErrorKind::Unknown);
        assert_eq!(u.to_string(), "unknown node 'q'");
        assert_eq!(Error::inconsistent("x").kind(), ErrorKind::Inconsistent);
    }

    #[test]
    fn a_clone_shows_the_same_text_and_kind() {
        let io = std::io::Error::from(std::io::ErrorKind::NotFound);
        let e = Error::io("a.csv", io);
        let c = e.clone();
        assert_eq!(c.to_string(), e.to_string());
        assert_eq!(c.kind(), ErrorKind::Io);
        let e = Error::no_data("no rows");
        assert_eq!(e.clone().to_string(), "no rows");
        assert_eq!(e.clone().kind(), ErrorKind::NoData);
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
