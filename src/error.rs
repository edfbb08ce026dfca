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

/// A parameter or setting whose value its owner does not take: which parameter, the value
/// given and what it expects. Every parameter check returns one (the learners' params
/// types, an ensemble's run settings, node specs), carried in [`Error::Param`], so a
/// front end can point at the field (`param`) instead of parsing a message.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ParamError {
    /// Whose parameter it is: a learner (`pc`, `tabu`), `ensemble`, a node spec
    /// (`node 'x'`); empty when the parameter's name says it (a CLI flag).
    pub owner: String,
    /// The parameter as its owner names it (`alpha`, `restarts`, `--weights`).
    pub param: String,
    /// The value given, as the user wrote it (words quoted).
    pub value: String,
    /// What the parameter takes, in words (`in (0, 1)`, `at most 1000000`).
    pub expected: String,
}

impl ParamError {
    /// The parameter `param` of `owner` was given `value`, and takes `expected`.
    pub fn new(
        owner: impl Into<String>,
        param: impl Into<String>,
        value: impl fmt::Display,
        expected: impl Into<String>,
    ) -> Self {
        ParamError {
            owner: owner.into(),
            param: param.into(),
            value: value.to_string(),
            expected: expected.into(),
        }
    }
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if !self.owner.is_empty() {
            write!(f, "{}: ", self.owner)?;
        }
        write!(
            f,
            "{} {}: expected {}",
            self.param, self.value, self.expected
        )
    }
}

impl std::error::Error for ParamError {}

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
    /// A BIF file that does not parse or does not make a network (`network/bif.rs`).
    #[error("{location}: {message}")]
    Bif {
        /// Where: the file, line, column and the block or field.
        location: Location,
        /// What is wrong.
        message: String,
    },
    /// A DOT structure that does not parse or is not a DAG (`network/dot.rs`).
    #[error("{location}: {message}")]
    Dot {
        /// Where: the file, line, column and the node.
        location: Location,
        /// What is wrong.
        message: String,
    },
    /// A part file of a sharded ensemble that does not parse, or does not belong with the
    /// other parts or the plan (`ensemble/part.rs`, `ensemble/merge.rs`).
    #[error("{location}: {message}")]
    Part {
        /// Where: the part file, the line (0 for the file as a whole) and the field.
        location: Location,
        /// What is wrong.
        message: String,
    },
    /// A CSV table that does not parse: a ragged row, a bad header, a cell that is not a
    /// number or not a state (`data/coded.rs`, `data/raw.rs`, `data/mixed.rs`).
    #[error("{location}: {message}")]
    Csv {
        /// Where: the file, line and column (the column's name as the field).
        location: Location,
        /// What is wrong.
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
    /// A parameter's value out of what it takes, by field ([`ParamError`]); its kind is
    /// [`ErrorKind::BadParameter`].
    #[error("{0}")]
    Param(#[from] ParamError),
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
    /// [`Error::Parse`] (RON: sessions, node specs, models).
    Parse,
    /// A file format's own error: [`Error::Bif`], [`Error::Dot`], [`Error::Part`] or
    /// [`Error::Csv`].
    Format,
    /// [`Error::Cycle`] or [`Error::SelfLoop`]: a graph that would not be acyclic.
    Cycle,
    /// [`Error::Unknown`].
    Unknown,
    /// [`Error::BadParameter`] or [`Error::Param`].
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
            Error::Bif { location, message } => Error::Bif {
                location: location.clone(),
                message: message.clone(),
            },
            Error::Dot { location, message } => Error::Dot {
                location: location.clone(),
                message: message.clone(),
            },
            Error::Part { location, message } => Error::Part {
                location: location.clone(),
                message: message.clone(),
            },
            Error::Csv { location, message } => Error::Csv {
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
            Error::Param(p) => Error::Param(p.clone()),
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

    /// A BIF error at `location` ([`Error::Bif`]).
    pub fn bif(location: Location, message: impl Into<String>) -> Self {
        Error::Bif {
            location,
            message: message.into(),
        }
    }

    /// A DOT error at `location` ([`Error::Dot`]).
    pub fn dot(location: Location, message: impl Into<String>) -> Self {
        Error::Dot {
            location,
            message: message.into(),
        }
    }

    /// A part-file error at `location` ([`Error::Part`]).
    pub fn part(location: Location, message: impl Into<String>) -> Self {
        Error::Part {
            location,
            message: message.into(),
        }
    }

    /// A CSV error at `location` ([`Error::Csv`]).
    pub fn csv(location: Location, message: impl Into<String>) -> Self {
        Error::Csv {
            location,
            message: message.into(),
        }
    }

    /// Where in a file the error is, for the errors that know ([`Error::Parse`] and the
    /// format errors).
    pub fn location(&self) -> Option<&Location> {
        match self {
            Error::Parse { location, .. }
            | Error::Bif { location, .. }
            | Error::Dot { location, .. }
            | Error::Part { location, .. }
            | Error::Csv { location, .. } => Some(location),
            _ => None,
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

    /// A parameter's value out of what it takes ([`Error::Param`], [`ParamError::new`]).
    pub fn param(
        owner: impl Into<String>,
        param: impl Into<String>,
        value: impl fmt::Display,
        expected: impl Into<String>,
    ) -> Self {
        Error::Param(ParamError::new(owner, param, value, expected))
    }

    /// The parameter error this is, if it is one.
    pub fn param_error(&self) -> Option<&ParamError> {
        match self {
            Error::Param(p) => Some(p),
            _ => None,
        }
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
            Error::Bif { .. } | Error::Dot { .. } | Error::Part { .. } | Error::Csv { .. } => {
                ErrorKind::Format
            }
            Error::Cycle { .. } | Error::SelfLoop { .. } => ErrorKind::Cycle,
            Error::Unknown { .. } => ErrorKind::Unknown,
            Error::BadParameter(_) | Error::Param(_) => ErrorKind::BadParameter,
            Error::TooLarge(_) => ErrorKind::TooLarge,
            Error::Inconsistent(_) => ErrorKind::Inconsistent,
            Error::NoData(_) => ErrorKind::NoData,
            Error::Cancelled(_) => ErrorKind::Cancelled,
            Error::Internal(_) => ErrorKind::Internal,
        }
    }

    /// The same error with its message rewritten by `f`, for the kinds that are a message
    /// (bad parameter, too large, inconsistent, no data, cancelled, internal); a
    /// [`ParamError`] gets the context on its owner (`f` of `pc` is `node 'x': pc`); other
    /// errors are returned unchanged. For adding context (`node 'x': ...`) without losing the
    /// kind.
    pub fn map_message(self, f: impl FnOnce(String) -> String) -> Self {
        match self {
            Error::Param(mut p) => {
                p.owner = f(p.owner).trim_end_matches([':', ' ']).to_string();
                Error::Param(p)
            }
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
    fn a_param_error_names_owner_field_value_and_what_it_takes() {
        let e = Error::param("pc", "alpha", 1.5, "a value in (0, 1)");
        assert_eq!(e.kind(), ErrorKind::BadParameter);
        assert_eq!(e.to_string(), "pc: alpha 1.5: expected a value in (0, 1)");
        let p = e.param_error().unwrap();
        assert_eq!((p.param.as_str(), p.value.as_str()), ("alpha", "1.5"));
        // Context goes onto the owner, and the field stays where it was.
        let e = e.map_message(|m| format!("node 'x': {m}"));
        assert!(matches!(&e, Error::Param(p) if p.owner == "node 'x': pc" && p.param == "alpha"));
        let flag = Error::param("", "--weights", "'q'", "'mi' or 'score'");
        assert_eq!(flag.to_string(), "--weights 'q': expected 'mi' or 'score'");
        let bare = flag.map_message(|m| format!("node 'y': {m}"));
        assert_eq!(
            bare.to_string(),
            "node 'y': --weights 'q': expected 'mi' or 'score'"
        );
        assert_eq!(bare.clone().to_string(), bare.to_string());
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
