//! Graphviz DOT for network structures: a writer, a reader for the simple digraphs people
//! write by hand or export from tools, and [`read_structure`], which loads a DAG from a BIF or
//! DOT file by extension.
//!
//! The reader understands `[strict] digraph [ID] { ... }` with node statements, edge chains
//! (`A -> B -> C`, also with `{ B C }` groups as operands), attribute lists (ignored),
//! `graph`/`node`/`edge` attribute statements and `ID = ID` graph attributes (ignored),
//! `subgraph` blocks (their nodes and edges count), ports (`A:p`, ignored), unquoted,
//! numeral, `"quoted"` and `<html>` IDs, and `//`, `/* */` and `#` comments. Nodes are
//! numbered in order of first appearance; a repeated edge counts once. Inside quotes `\"`
//! and `\\` are escapes (the writer escapes exactly these two), other backslashes are kept.
//! Undirected graphs and `--` edges are errors, with file, line and column.

use std::borrow::Cow;
use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::Path;

use crate::error::Location;
use crate::network::dag::Dag;
use crate::{Error, Result};

/// Writes a `digraph` named `graph_name`: every node on its own line (so isolated nodes
/// survive), then one `"A" -> "B";` line per edge, with `[label="..."]` when `labels` gives
/// one (`labels[i]` belongs to `edges[i]`; missing labels are skipped). Names are always
/// quoted, with `"` and `\` escaped; an edge end without a name is written as its index.
pub fn write_dot(
    graph_name: &str,
    names: &[String],
    edges: &[(usize, usize)],
    labels: Option<&[String]>,
) -> String {
    let mut out = String::with_capacity(64 + 16 * names.len() + 32 * edges.len());
    let _ = writeln!(out, "digraph {} {{", quote(graph_name));
    for name in names {
        let _ = writeln!(out, "  {};", quote(name));
    }
    let name = |i: usize| -> Cow<str> {
        match names.get(i) {
            Some(n) => quote(n),
            None => Cow::Owned(quote(&i.to_string()).into_owned()),
        }
    };
    for (k, &(a, b)) in edges.iter().enumerate() {
        let _ = write!(out, "  {} -> {}", name(a), name(b));
        if let Some(label) = labels.and_then(|l| l.get(k)) {
            let _ = write!(out, " [label={}]", quote(label));
        }
        out.push_str(";\n");
    }
    out.push_str("}\n");
    out
}

fn quote(s: &str) -> Cow<'_, str> {
    let mut q = String::with_capacity(s.len() + 2);
    q.push('"');
    for ch in s.chars() {
        if ch == '"' || ch == '\\' {
            q.push('\\');
        }
        q.push(ch);
    }
    q.push('"');
    Cow::Owned(q)
}

/// Node names and edges `(from, to)` as indices into the names, as [`read_dot`] returns them.
pub type NamedEdges = (Vec<String>, Vec<(usize, usize)>);

/// Reads a DOT digraph from text; `file` labels errors. Returns node names (first
/// appearance order) and edges `(from, to)` as indices into them, in order of appearance.
pub fn read_dot(file: &str, text: &str) -> Result<NamedEdges> {
    let g = parse(file, text)?;
    Ok((g.names, g.edges))
}

/// Reads a DOT digraph from a file (see [`read_dot`]).
pub fn read_dot_file(path: impl AsRef<Path>) -> Result<NamedEdges> {
    let path = path.as_ref();
    let text = crate::io_util::read_text(path)?;
    read_dot(&path.display().to_string(), &text)
}

/// Loads a network structure by extension: `.bif` gives the BIF network's DAG (with all
/// BIF checks), `.dot` / `.gv` a DOT digraph, which must be acyclic: a cycle is an error at
/// the edge that closes it, showing the whole cycle by name.
pub fn read_structure(path: impl AsRef<Path>) -> Result<(Vec<String>, Dag)> {
    let path = path.as_ref();
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    match ext.as_str() {
        "bif" => {
            let net = crate::network::bif::read_bif(path)?;
            Ok((net.names(), net.dag))
        }
        "dot" | "gv" => {
            let file = path.display().to_string();
            let text = crate::io_util::read_text(path)?;
            let g = parse(&file, &text)?;
            // Built in one near-linear pass (Dag::from_edges_at), not arc by arc.
            match Dag::from_edges_at(g.names.len(), &g.edges) {
                Ok(dag) => Ok((g.names, dag)),
                Err((k, e)) => {
                    let (line, col) = g.edge_pos[k];
                    Err(Error::dot(
                        Location::new(file, line)
                            .column(col)
                            .field(g.names[g.edges[k].1].clone()),
                        format!("{} (a structure must be acyclic)", e.named(&g.names)),
                    ))
                }
            }
        }
        _ => Err(Error::bad_param(format!(
            "{}: unknown structure format (expected a .bif, .dot or .gv file)",
            path.display()
        ))),
    }
}

// ---------------------------------------------------------------------------------------

struct Graph {
    names: Vec<String>,
    edges: Vec<(usize, usize)>,
    /// (line, column) of the `->` of each edge.
    edge_pos: Vec<(usize, usize)>,
}

#[derive(Debug, Clone, PartialEq)]
enum Tok<'a> {
    Id(Cow<'a, str>),
    /// `{ } [ ] ; , = :`
    Punct(u8),
    Arrow,
    Dash,
    Eof,
}

#[derive(Debug, Clone)]
struct Token<'a> {
    tok: Tok<'a>,
    line: usize,
    col: usize,
    /// Whether the ID was quoted (quoted IDs are never keywords).
    quoted: bool,
}

impl Token<'_> {
    fn describe(&self) -> String {
        match &self.tok {
            Tok::Id(s) => format!("'{s}'"),
            Tok::Punct(b) => format!("'{}'", *b as char),
            Tok::Arrow => "'->'".into(),
            Tok::Dash => "'--'".into(),
            Tok::Eof => "end of file".into(),
        }
    }

    fn keyword(&self, kw: &str) -> bool {
        !self.quoted && matches!(&self.tok, Tok::Id(s) if s.eq_ignore_ascii_case(kw))
    }
}

struct Lexer<'a> {
    file: &'a str,
    src: &'a str,
    b: &'a [u8],
    i: usize,
    line: usize,
    line_start: usize,
    /// A byte position on the current line and its column, so that columns are counted
    /// incrementally (linear time however long the line).
    col_at: usize,
    col_n: usize,
    /// Whether a token was seen on the current line (a `#` line is a comment only at the
    /// start of a line).
    line_has_token: bool,
    peeked: Option<Token<'a>>,
}

impl<'a> Lexer<'a> {
    fn col(&mut self) -> usize {
        if self.col_at < self.line_start || self.col_at > self.i {
            self.col_at = self.line_start;
            self.col_n = 1;
        }
        self.col_n += self.src[self.col_at..self.i].chars().count();
        self.col_at = self.i;
        self.col_n
    }

    fn err(&self, line: usize, col: usize, msg: impl Into<String>) -> Error {
        Error::dot(Location::new(self.file, line).column(col), msg)
    }

    fn bump_newline(&mut self) {
        self.line += 1;
        self.line_start = self.i + 1;
        self.line_has_token = false;
    }

    fn skip(&mut self) -> Result<()> {
        let b = self.b;
        while self.i < b.len() {
            let c = b[self.i];
            if c == b'\n' {
                self.bump_newline();
                self.i += 1;
            } else if c.is_ascii_whitespace() {
                self.i += 1;
            } else if (c == b'/' && b.get(self.i + 1) == Some(&b'/'))
                || (c == b'#' && !self.line_has_token)
            {
                while self.i < b.len() && b[self.i] != b'\n' {
                    self.i += 1;
                }
            } else if c == b'/' && b.get(self.i + 1) == Some(&b'*') {
                let (line, col) = (self.line, self.col());
                self.i += 2;
                loop {
                    if self.i >= b.len() {
                        return Err(self.err(line, col, "unterminated /* comment"));
                    }
                    if b[self.i] == b'*' && b.get(self.i + 1) == Some(&b'/') {
                        self.i += 2;
                        break;
                    }
                    if b[self.i] == b'\n' {
                        self.bump_newline();
                    }
                    self.i += 1;
                }
            } else {
                break;
            }
        }
        Ok(())
    }

    fn peek(&mut self) -> Result<&Token<'a>> {
        let t = match self.peeked.take() {
            Some(t) => t,
            None => self.lex()?,
        };
        Ok(self.peeked.insert(t))
    }

    fn next(&mut self) -> Result<Token<'a>> {
        match self.peeked.take() {
            Some(t) => Ok(t),
            None => self.lex(),
        }
    }

    fn lex(&mut self) -> Result<Token<'a>> {
        let t = self.lex_token()?;
        self.line_has_token = true;
        Ok(t)
    }

    #[expect(
        clippy::too_many_lines,
        reason = "not split yet (issue 31 §8): the lexer's one match over the next character"
    )]
    fn lex_token(&mut self) -> Result<Token<'a>> {
        self.skip()?;
        let (line, col) = (self.line, self.col());
        let b = self.b;
        let mk = |tok, quoted| Token {
            tok,
            line,
            col,
            quoted,
        };
        if self.i >= b.len() {
            return Ok(mk(Tok::Eof, false));
        }
        let c = b[self.i];
        match c {
            b'{' | b'}' | b'[' | b']' | b';' | b',' | b'=' | b':' => {
                self.i += 1;
                Ok(mk(Tok::Punct(c), false))
            }
            b'-' if b.get(self.i + 1) == Some(&b'>') => {
                self.i += 2;
                Ok(mk(Tok::Arrow, false))
            }
            b'-' if b.get(self.i + 1) == Some(&b'-') => {
                self.i += 2;
                Ok(mk(Tok::Dash, false))
            }
            b'"' => {
                self.i += 1;
                let mut s = String::new();
                let mut seg = self.i;
                loop {
                    if self.i >= b.len() {
                        return Err(self.err(line, col, "unterminated quoted string"));
                    }
                    match b[self.i] {
                        b'"' => break,
                        b'\\' if matches!(b.get(self.i + 1), Some(b'"') | Some(b'\\')) => {
                            s.push_str(&self.src[seg..self.i]);
                            s.push(b[self.i + 1] as char);
                            self.i += 2;
                            seg = self.i;
                        }
                        b'\\' if b.get(self.i + 1) == Some(&b'\n') => {
                            // Line continuation.
                            s.push_str(&self.src[seg..self.i]);
                            self.i += 1;
                            self.bump_newline();
                            self.i += 1;
                            seg = self.i;
                        }
                        b'\n' => {
                            self.bump_newline();
                            self.i += 1;
                        }
                        _ => self.i += 1,
                    }
                }
                s.push_str(&self.src[seg..self.i]);
                self.i += 1;
                Ok(mk(Tok::Id(Cow::Owned(s)), true))
            }
            b'<' => {
                let start = self.i;
                let mut depth = 0usize;
                loop {
                    if self.i >= b.len() {
                        return Err(self.err(line, col, "unterminated <html> string"));
                    }
                    match b[self.i] {
                        b'<' => depth += 1,
                        b'>' => {
                            depth -= 1;
                            if depth == 0 {
                                self.i += 1;
                                break;
                            }
                        }
                        b'\n' => self.bump_newline(),
                        _ => {}
                    }
                    self.i += 1;
                }
                Ok(mk(Tok::Id(Cow::Borrowed(&self.src[start..self.i])), true))
            }
            _ => {
                let start = self.i;
                let numeral = c == b'-' || c == b'.' || c.is_ascii_digit();
                if numeral {
                    self.i += 1;
                    while self.i < b.len() && (b[self.i].is_ascii_digit() || b[self.i] == b'.') {
                        self.i += 1;
                    }
                } else {
                    while self.i < b.len()
                        && (b[self.i].is_ascii_alphanumeric()
                            || b[self.i] == b'_'
                            || b[self.i] >= 0x80)
                    {
                        self.i += 1;
                    }
                }
                if self.i == start || &self.src[start..self.i] == "-" {
                    let ch = self.src[start..].chars().next().unwrap_or('?');
                    return Err(self.err(line, col, format!("unexpected character '{ch}'")));
                }
                Ok(mk(Tok::Id(Cow::Borrowed(&self.src[start..self.i])), false))
            }
        }
    }
}

struct Parser<'a> {
    lx: Lexer<'a>,
    names: Vec<String>,
    index: HashMap<String, usize>,
    edges: Vec<(usize, usize)>,
    edge_pos: Vec<(usize, usize)>,
    seen_edges: std::collections::HashSet<(usize, usize)>,
    /// How many `{` blocks are open.
    depth: usize,
}

/// The deepest nesting of `{ }` blocks and subgraphs the DOT reader accepts; deeper input is
/// an error (the reader is recursive, and real graphs nest a handful of levels).
pub const MAX_DOT_DEPTH: usize = 200;

fn parse(file: &str, text: &str) -> Result<Graph> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut p = Parser {
        lx: Lexer {
            file,
            src: text,
            b: text.as_bytes(),
            i: 0,
            line: 1,
            line_start: 0,
            col_at: 0,
            col_n: 1,
            line_has_token: false,
            peeked: None,
        },
        depth: 0,
        names: Vec::new(),
        index: HashMap::new(),
        edges: Vec::new(),
        edge_pos: Vec::new(),
        seen_edges: Default::default(),
    };
    p.graph()?;
    Ok(Graph {
        names: p.names,
        edges: p.edges,
        edge_pos: p.edge_pos,
    })
}

impl<'a> Parser<'a> {
    fn unexpected(&self, t: &Token, expected: &str) -> Error {
        self.lx.err(
            t.line,
            t.col,
            format!("expected {expected}, found {}", t.describe()),
        )
    }

    fn graph(&mut self) -> Result<()> {
        let mut t = self.lx.next()?;
        if t.keyword("strict") {
            t = self.lx.next()?;
        }
        if t.keyword("graph") {
            return Err(self.lx.err(
                t.line,
                t.col,
                "an undirected graph: a network structure must be a 'digraph'",
            ));
        }
        if !t.keyword("digraph") {
            return Err(self.unexpected(&t, "'digraph'"));
        }
        let mut t = self.lx.next()?;
        if matches!(t.tok, Tok::Id(_)) {
            t = self.lx.next()?;
        }
        if t.tok != Tok::Punct(b'{') {
            return Err(self.unexpected(&t, "'{'"));
        }
        self.stmt_list(t.line)?;
        let t = self.lx.next()?;
        if t.tok != Tok::Eof {
            return Err(self.unexpected(&t, "end of file after the graph"));
        }
        Ok(())
    }

    fn node(&mut self, name: &str) -> usize {
        if let Some(&i) = self.index.get(name) {
            return i;
        }
        let i = self.names.len();
        self.names.push(name.to_string());
        self.index.insert(name.to_string(), i);
        i
    }

    /// Statements up to the closing `}` (consumed); returns the nodes mentioned.
    fn stmt_list(&mut self, open_line: usize) -> Result<Vec<usize>> {
        self.depth += 1;
        if self.depth > MAX_DOT_DEPTH {
            return Err(self.lx.err(
                open_line,
                0,
                format!("blocks nested more than {MAX_DOT_DEPTH} deep"),
            ));
        }
        let r = self.stmt_list_inner(open_line);
        self.depth -= 1;
        r
    }

    fn stmt_list_inner(&mut self, open_line: usize) -> Result<Vec<usize>> {
        let mut nodes = Vec::new();
        loop {
            let t = self.lx.next()?;
            match &t.tok {
                Tok::Punct(b'}') => return Ok(nodes),
                Tok::Punct(b';') => {}
                Tok::Eof => {
                    return Err(self.lx.err(
                        t.line,
                        t.col,
                        format!(
                            "unexpected end of file: the '{{' of line {open_line} is not closed"
                        ),
                    ))
                }
                _ if t.keyword("graph") || t.keyword("node") || t.keyword("edge") => {
                    self.attr_lists()?;
                }
                _ => {
                    let first = self.operand(t)?;
                    // `ID = ID` graph attribute.
                    if first.1 && self.lx.peek()?.tok == Tok::Punct(b'=') {
                        self.lx.next()?;
                        let v = self.lx.next()?;
                        if !matches!(v.tok, Tok::Id(_)) {
                            return Err(self.unexpected(&v, "an attribute value"));
                        }
                        // The "node" created for the attribute name is not a node.
                        self.forget_last_if_new(first.2);
                        continue;
                    }
                    let mut prev = first.0;
                    nodes.extend(&prev);
                    loop {
                        let op = self.lx.peek()?.clone();
                        match op.tok {
                            Tok::Arrow => {
                                self.lx.next()?;
                                let t = self.lx.next()?;
                                let (next, _, _) = self.operand(t)?;
                                for &a in &prev {
                                    for &b in &next {
                                        if self.seen_edges.insert((a, b)) {
                                            self.edges.push((a, b));
                                            self.edge_pos.push((op.line, op.col));
                                        }
                                    }
                                }
                                nodes.extend(&next);
                                prev = next;
                            }
                            Tok::Dash => {
                                return Err(self.lx.err(
                                    op.line,
                                    op.col,
                                    "'--' is an undirected edge: use '->' in a digraph",
                                ))
                            }
                            _ => break,
                        }
                    }
                    self.attr_lists()?;
                }
            }
        }
    }

    /// A node ID (with optional port) or a subgraph. Returns its nodes, whether it was a
    /// single plain ID, and whether that ID's node was newly created.
    fn operand(&mut self, t: Token<'a>) -> Result<(Vec<usize>, bool, bool)> {
        if t.keyword("subgraph") {
            let mut n = self.lx.next()?;
            if matches!(n.tok, Tok::Id(_)) {
                n = self.lx.next()?;
            }
            if n.tok != Tok::Punct(b'{') {
                return Err(self.unexpected(&n, "'{' after 'subgraph'"));
            }
            return Ok((self.stmt_list(n.line)?, false, false));
        }
        match &t.tok {
            Tok::Punct(b'{') => Ok((self.stmt_list(t.line)?, false, false)),
            Tok::Id(name) => {
                let before = self.names.len();
                let i = self.node(name);
                let created = self.names.len() > before;
                // Port: `A:port` or `A:port:compass`.
                for _ in 0..2 {
                    if self.lx.peek()?.tok == Tok::Punct(b':') {
                        self.lx.next()?;
                        let p = self.lx.next()?;
                        if !matches!(p.tok, Tok::Id(_)) {
                            return Err(self.unexpected(&p, "a port name after ':'"));
                        }
                    }
                }
                Ok((vec![i], true, created))
            }
            _ => Err(self.unexpected(&t, "a node name, 'subgraph' or '}'")),
        }
    }

    fn forget_last_if_new(&mut self, created: bool) {
        if created {
            if let Some(name) = self.names.pop() {
                self.index.remove(&name);
            }
        }
    }

    /// Zero or more `[ a = b, c ]` lists, ignored.
    fn attr_lists(&mut self) -> Result<()> {
        while self.lx.peek()?.tok == Tok::Punct(b'[') {
            let open = self.lx.next()?;
            loop {
                let t = self.lx.next()?;
                match t.tok {
                    Tok::Punct(b']') => break,
                    Tok::Punct(b',') | Tok::Punct(b';') | Tok::Punct(b'=') | Tok::Id(_) => {}
                    Tok::Eof => {
                        return Err(self.lx.err(
                            t.line,
                            t.col,
                            format!(
                                "unexpected end of file: the '[' of line {} is not closed",
                                open.line
                            ),
                        ))
                    }
                    _ => return Err(self.unexpected(&t, "an attribute or ']'")),
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_are_dot_errors_with_their_line() {
        let e = read_dot("t.dot", "digraph {\n a -> b\n c -> -> d\n}").unwrap_err();
        assert!(
            matches!(&e, Error::Dot { location, .. } if location.file == "t.dot" && location.line == 3),
            "{e:?}"
        );
        let e = read_dot("t.dot", "digraph {\n a -> \n").unwrap_err();
        assert!(matches!(&e, Error::Dot { .. }), "{e:?}");
        assert_eq!(e.kind(), crate::ErrorKind::Format);
    }

    #[test]
    fn graph_attribute_is_not_a_node() {
        let (names, edges) = read_dot("t.dot", "digraph { rankdir = LR; a -> b }").unwrap();
        assert_eq!(names, vec!["a", "b"]);
        assert_eq!(edges, vec![(0, 1)]);
    }

    #[test]
    fn group_operands_expand() {
        let (names, edges) = read_dot("t.dot", "digraph { a -> { b c } -> d }").unwrap();
        assert_eq!(names, vec!["a", "b", "c", "d"]);
        assert_eq!(edges, vec![(0, 1), (0, 2), (1, 3), (2, 3)]);
    }

    #[test]
    fn deep_nesting_is_a_clean_error() {
        for open in ["{", "subgraph {", "a -> {"] {
            let text = format!("digraph {{ {} }}", open.repeat(10_000));
            let e = read_dot("deep.dot", &text).unwrap_err().to_string();
            assert!(
                e.contains("deep.dot:1") && e.contains("nested more than"),
                "{e}"
            );
        }
        // Nesting up to the limit still parses.
        let n = MAX_DOT_DEPTH - 1;
        let text = format!("digraph {{ {} a -> b {} }}", "{".repeat(n), "}".repeat(n));
        let (names, edges) = read_dot("ok.dot", &text).unwrap();
        assert_eq!((names.len(), edges), (2, vec![(0, 1)]));
    }

    #[test]
    fn long_lines_parse_in_linear_time() {
        // 300 000 identifiers on one line: the quadratic column counting took ~10 s here (and
        // minutes in a debug build); columns counted incrementally must still be exact.
        let n = 300_000;
        let mut text = String::from("digraph { ");
        for i in 0..n {
            text.push_str(&format!("n{i} "));
        }
        text.push_str("# }");
        let e = read_dot("long.dot", &text).unwrap_err().to_string();
        let col = text.len() - 2;
        assert!(e.contains(&format!("long.dot:1:{col}")), "{e}");
    }
}
