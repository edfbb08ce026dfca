//! BIF (Bayesian Interchange Format) reading and writing, in the dialect of the bnlearn
//! network repository (also what pgmpy reads and writes).
//!
//! ```text
//! network NAME { property ...; }
//! variable X { type discrete [ 2 ] { yes, no }; property ...; }
//! probability ( X ) { table 0.3, 0.7; }
//! probability ( Y | A, B ) { (a0, b0) 0.1, 0.9; (a0, b1) 0.5, 0.5; default 0.2, 0.8; }
//! ```
//!
//! Also accepted, as JavaBayes-era files write them: `"quoted names"`, lists separated by
//! whitespace instead of commas, `probability ( X A B )` without the `|`, `//` and `/* */`
//! comments, and the blocks in any order. Names may be quoted with `"`; inside quotes `\"`
//! and `\\` are escapes.
//!
//! # What the reader keeps
//!
//! - Variables in declaration order; states in declared order.
//! - Each CPT's parents in the order of its `probability ( X | A, B )` header (the
//!   [`BayesNet`] layout: `values[config * r + state]`, configurations numbered with the
//!   *last* parent varying fastest). The order of the `( .. )` rows in the file does not
//!   matter: each row is placed by its parent states.
//! - `property` lines verbatim (the text between `property` and `;`, trimmed): those of the
//!   network block in [`BayesNet::properties`], those of a variable block in
//!   [`Variable::properties`]. Properties found inside a probability block are appended to
//!   its variable's properties (BayesNet has no place of its own for them), so the writer
//!   moves them into the variable block.
//!
//! # Order of a `table` entry
//!
//! For a variable without parents `table p1, .., pr;` is simply its distribution. For a
//! variable *with* parents there is no agreement between tools: bnlearn's `read.bif` accepts
//! `table` only for root nodes (it expects `( .. )` rows otherwise), and pgmpy's `BIFReader`
//! reshapes the flat list to `(r, q)`: **the child's state varies slowest** and, within one
//! child state, the parent configurations run in header order with the *last* parent fastest.
//! This reader follows pgmpy: entry `s * q + c` is `P(X = s | config c)`. Every `table` line
//! in the shared reference networks belongs to a root node, where all readings agree, and
//! [`write_bif`] (like bnlearn's and pgmpy's writers) writes `table` only for root nodes and
//! `( .. )` rows otherwise, so files we write are unambiguous.
//!
//! # Checks
//!
//! Every error names the file, line and column and the variable concerned: truncated file,
//! unknown or duplicate variable, probability block for an undeclared variable or missing
//! probability block, parent state not declared, duplicate state, state count `[ n ]`
//! different from the list, wrong number of entries in a row or table, non-numeric or
//! out-of-range probability, missing configuration (allowed only with `default`), rows not
//! summing to 1 within [`ROW_SUM_TOLERANCE`], and cycles (the message shows the whole cycle;
//! the location is the probability block whose parents closed it).
//!
//! The tokenizer is hand-written rather than generated: the dialect has a dozen token kinds,
//! we need exact line/column positions in every message, and a direct byte scanner parses
//! the 5 MB mildew network in about 25 ms of CPU time (release build).

use std::borrow::Cow;
use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::Path;

use crate::error::Location;
use crate::network::bayesnet::{BayesNet, Cpt, Variable, ROW_SUM_TOLERANCE};
use crate::network::dag::Dag;
use crate::{Error, Result};

/// Reads a BIF file (UTF-8; a non-UTF-8 file is an error naming the line).
pub fn read_bif(path: impl AsRef<Path>) -> Result<BayesNet> {
    let text = crate::io_util::read_text(path.as_ref())?;
    parse_bif(&path.as_ref().display().to_string(), &text)
}

/// Parses BIF text; `file` labels errors (see the module docs for the dialect and checks).
/// Old Mac files end lines with a lone CR: those become line breaks (CRLF stays as is), so
/// that a `//` comment ends at the end of its line and line numbers are right.
pub fn parse_bif(file: &str, text: &str) -> Result<BayesNet> {
    let text: Cow<str> = if text
        .bytes()
        .enumerate()
        .any(|(i, b)| b == b'\r' && text.as_bytes().get(i + 1) != Some(&b'\n'))
    {
        Cow::Owned(text.replace("\r\n", "\n").replace('\r', "\n"))
    } else {
        Cow::Borrowed(text)
    };
    let mut parser = Parser {
        lx: Lexer::new(file, &text),
    };
    let ast = parser.file()?;
    let net = Resolver {
        lx: &parser.lx,
        ast,
    }
    .resolve()?;
    if net.n() == 0 {
        return Err(Error::bif(
            Location::new(file, 1),
            "no variables: the file is empty or holds no 'variable' block (is this a BIF file?)",
        ));
    }
    Ok(net)
}

/// Writes a network as BIF text that [`parse_bif`] reads back into an identical network.
///
/// Probabilities use Rust's shortest round-trip formatting (`{:?}`), so no digit is lost;
/// root nodes get a `table` line, other nodes one `( .. )` row per parent configuration in
/// configuration order (last parent fastest). Names that are not plain words are quoted.
pub fn write_bif(net: &BayesNet) -> String {
    let entries: usize = net.cpts.iter().map(|c| c.values.len()).sum();
    let mut out = String::with_capacity(256 + 64 * net.n() + 12 * entries);
    let _ = writeln!(out, "network {} {{", quote_name(&net.name));
    for p in &net.properties {
        let _ = writeln!(out, "  property {p};");
    }
    out.push_str("}\n");
    for var in &net.variables {
        let _ = writeln!(out, "variable {} {{", quote_name(&var.name));
        let _ = write!(out, "  type discrete [ {} ] {{ ", var.states.len());
        for (i, s) in var.states.iter().enumerate() {
            if i > 0 {
                out.push_str(", ");
            }
            out.push_str(&quote_name(s));
        }
        out.push_str(" };\n");
        for p in &var.properties {
            let _ = writeln!(out, "  property {p};");
        }
        out.push_str("}\n");
    }
    for (v, cpt) in net.cpts.iter().enumerate() {
        let var = &net.variables[v];
        let r = var.cardinality();
        let _ = write!(out, "probability ( {}", quote_name(&var.name));
        for (k, &p) in cpt.parents.iter().enumerate() {
            out.push_str(if k == 0 { " | " } else { ", " });
            out.push_str(&quote_name(&net.variables[p].name));
        }
        out.push_str(" ) {\n");
        if cpt.parents.is_empty() {
            out.push_str("  table ");
            write_values(&mut out, &cpt.values);
            out.push_str(";\n");
        } else {
            let labels: Vec<Vec<Cow<str>>> = cpt
                .parents
                .iter()
                .map(|&p| {
                    net.variables[p]
                        .states
                        .iter()
                        .map(|s| quote_name(s))
                        .collect()
                })
                .collect();
            let cards: Vec<usize> = labels.iter().map(Vec::len).collect();
            let mut states = vec![0usize; cards.len()];
            for c in 0..cpt.configs(r) {
                out.push_str("  (");
                for (k, &s) in states.iter().enumerate() {
                    if k > 0 {
                        out.push_str(", ");
                    }
                    out.push_str(&labels[k][s]);
                }
                out.push_str(") ");
                write_values(&mut out, cpt.row(c, r));
                out.push_str(";\n");
                // Next configuration: last parent fastest.
                for k in (0..states.len()).rev() {
                    states[k] += 1;
                    if states[k] < cards[k] {
                        break;
                    }
                    states[k] = 0;
                }
            }
        }
        out.push_str("}\n");
    }
    out
}

fn write_values(out: &mut String, values: &[f64]) {
    for (i, p) in values.iter().enumerate() {
        if i > 0 {
            out.push_str(", ");
        }
        let _ = write!(out, "{p:?}");
    }
}

/// Bytes that end an unquoted word.
fn is_delimiter(b: u8) -> bool {
    matches!(
        b,
        b'{' | b'}' | b'(' | b')' | b'[' | b']' | b',' | b';' | b'|' | b'"'
    ) || b.is_ascii_whitespace()
}

/// A name as the writer spells it: bare when it reads back as one word, else quoted.
fn quote_name(name: &str) -> Cow<'_, str> {
    let bare = !name.is_empty()
        && !name.bytes().any(is_delimiter)
        && !name.contains("//")
        && !name.contains("/*");
    if bare {
        Cow::Borrowed(name)
    } else {
        let mut s = String::with_capacity(name.len() + 2);
        s.push('"');
        for ch in name.chars() {
            if ch == '"' || ch == '\\' {
                s.push('\\');
            }
            s.push(ch);
        }
        s.push('"');
        Cow::Owned(s)
    }
}

// ---------------------------------------------------------------------------------------
// Tokenizer

/// A position in the text: byte offset, 1-based line and the byte offset where that line
/// starts (the column is computed from these only when an error is reported).
#[derive(Debug, Clone, Copy)]
struct Pos {
    offset: usize,
    line: usize,
    line_start: usize,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    /// An unquoted word: keyword, name or number.
    Word,
    /// A `"quoted"` name.
    Quoted,
    /// One of `{ } ( ) [ ] , ; |`.
    Punct(u8),
    /// End of input.
    Eof,
}

#[derive(Debug, Clone)]
struct Token<'a> {
    kind: Kind,
    text: Cow<'a, str>,
    pos: Pos,
}

impl Token<'_> {
    fn is_word(&self, w: &str) -> bool {
        self.kind == Kind::Word && self.text == w
    }

    fn describe(&self) -> String {
        match self.kind {
            Kind::Eof => "end of file".into(),
            Kind::Punct(b) => format!("'{}'", b as char),
            Kind::Word => format!("'{}'", self.text),
            Kind::Quoted => format!("\"{}\"", self.text),
        }
    }
}

struct Lexer<'a> {
    file: &'a str,
    src: &'a str,
    bytes: &'a [u8],
    i: usize,
    line: usize,
    line_start: usize,
    /// End of the last token returned (where "end of file" is reported).
    last_end: Pos,
}

impl<'a> Lexer<'a> {
    fn new(file: &'a str, src: &'a str) -> Self {
        let start = if src.starts_with('\u{feff}') { 3 } else { 0 };
        Lexer {
            file,
            src,
            bytes: src.as_bytes(),
            i: start,
            line: 1,
            line_start: 0,
            last_end: Pos {
                offset: start,
                line: 1,
                line_start: 0,
            },
        }
    }

    fn pos(&self) -> Pos {
        Pos {
            offset: self.i,
            line: self.line,
            line_start: self.line_start,
        }
    }

    fn location(&self, pos: Pos) -> Location {
        let col = self.src[pos.line_start..pos.offset].chars().count() + 1;
        Location::new(self.file, pos.line).column(col)
    }

    fn error(&self, pos: Pos, field: Option<&str>, message: impl Into<String>) -> Error {
        let mut loc = self.location(pos);
        if let Some(f) = field {
            loc = loc.field(f);
        }
        Error::bif(loc, message)
    }

    fn newline(&mut self) {
        self.line += 1;
        self.line_start = self.i + 1;
    }

    fn skip_space(&mut self) -> Result<()> {
        let b = self.bytes;
        while self.i < b.len() {
            match b[self.i] {
                b'\n' => {
                    self.newline();
                    self.i += 1;
                }
                b' ' | b'\t' | b'\r' | 0x0b | 0x0c => self.i += 1,
                b'/' if b.get(self.i + 1) == Some(&b'/') => {
                    while self.i < b.len() && b[self.i] != b'\n' {
                        self.i += 1;
                    }
                }
                b'/' if b.get(self.i + 1) == Some(&b'*') => {
                    let start = self.pos();
                    self.i += 2;
                    loop {
                        if self.i >= b.len() {
                            return Err(self.error(start, None, "unterminated /* comment"));
                        }
                        if b[self.i] == b'*' && b.get(self.i + 1) == Some(&b'/') {
                            self.i += 2;
                            break;
                        }
                        if b[self.i] == b'\n' {
                            self.newline();
                        }
                        self.i += 1;
                    }
                }
                _ => break,
            }
        }
        Ok(())
    }

    fn next(&mut self) -> Result<Token<'a>> {
        self.skip_space()?;
        let b = self.bytes;
        let pos = self.pos();
        if self.i >= b.len() {
            return Ok(Token {
                kind: Kind::Eof,
                text: Cow::Borrowed(""),
                pos: self.last_end,
            });
        }
        let c = b[self.i];
        let tok = match c {
            b'{' | b'}' | b'(' | b')' | b'[' | b']' | b',' | b';' | b'|' => {
                self.i += 1;
                Token {
                    kind: Kind::Punct(c),
                    text: Cow::Borrowed(&self.src[pos.offset..self.i]),
                    pos,
                }
            }
            b'"' => {
                self.i += 1;
                let start = self.i;
                let mut owned: Option<String> = None;
                let mut seg = start;
                loop {
                    if self.i >= b.len() {
                        return Err(self.error(pos, None, "unterminated quoted name"));
                    }
                    match b[self.i] {
                        b'"' => break,
                        b'\\' if matches!(b.get(self.i + 1), Some(b'"') | Some(b'\\')) => {
                            let s = owned.get_or_insert_with(String::new);
                            s.push_str(&self.src[seg..self.i]);
                            s.push(b[self.i + 1] as char);
                            self.i += 2;
                            seg = self.i;
                        }
                        b'\n' => {
                            self.newline();
                            self.i += 1;
                        }
                        _ => self.i += 1,
                    }
                }
                let text = match owned {
                    Some(mut s) => {
                        s.push_str(&self.src[seg..self.i]);
                        Cow::Owned(s)
                    }
                    None => Cow::Borrowed(&self.src[start..self.i]),
                };
                self.i += 1;
                Token {
                    kind: Kind::Quoted,
                    text,
                    pos,
                }
            }
            _ => {
                while self.i < b.len() {
                    let d = b[self.i];
                    if is_delimiter(d)
                        || (d == b'/' && matches!(b.get(self.i + 1), Some(b'/') | Some(b'*')))
                    {
                        break;
                    }
                    self.i += 1;
                }
                Token {
                    kind: Kind::Word,
                    text: Cow::Borrowed(&self.src[pos.offset..self.i]),
                    pos,
                }
            }
        };
        self.last_end = self.pos();
        Ok(tok)
    }

    /// Fast path for the bulk of a file: skips commas and reads one well-formed probability
    /// without building a token. Returns `None` (consuming nothing but space and commas)
    /// when the next token is anything else, so that the general path reports it.
    fn fast_probability(&mut self) -> Result<Option<f64>> {
        loop {
            self.skip_space()?;
            let b = self.bytes;
            match b.get(self.i) {
                Some(b',') => {
                    self.i += 1;
                    self.last_end = self.pos();
                }
                Some(c) if c.is_ascii_digit() || *c == b'.' => {
                    let start = self.i;
                    let mut j = start;
                    while j < b.len() && !is_delimiter(b[j]) && b[j] != b'/' {
                        j += 1;
                    }
                    return Ok(match self.src[start..j].parse::<f64>() {
                        Ok(p) if p.is_finite() && (0.0..=1.0 + 1e-12).contains(&p) => {
                            self.i = j;
                            self.last_end = self.pos();
                            Some(p)
                        }
                        _ => None,
                    });
                }
                _ => return Ok(None),
            }
        }
    }

    /// The raw text of a `property` up to its `;` (outside quotes), trimmed.
    fn property(&mut self, kw: Pos, field: Option<&str>) -> Result<String> {
        let b = self.bytes;
        let start = self.i;
        let mut in_quote = false;
        while self.i < b.len() {
            match b[self.i] {
                b'"' => in_quote = !in_quote,
                b'\\' if in_quote => self.i += 1,
                b';' if !in_quote => {
                    let text = self.src[start..self.i].trim().to_string();
                    self.i += 1;
                    self.last_end = self.pos();
                    return Ok(text);
                }
                b'\n' => self.newline(),
                _ => {}
            }
            self.i += 1;
        }
        Err(self.error(
            kw,
            field,
            "unexpected end of file: 'property' is not closed by ';'",
        ))
    }
}

// ---------------------------------------------------------------------------------------
// Syntax

struct VarDecl<'a> {
    name: Cow<'a, str>,
    pos: Pos,
    states: Vec<Cow<'a, str>>,
    properties: Vec<String>,
}

enum EntryKind<'a> {
    Row(Vec<(Cow<'a, str>, Pos)>),
    Table,
    Default,
}

struct Entry<'a> {
    kind: EntryKind<'a>,
    values: Vec<f64>,
    pos: Pos,
}

struct ProbBlock<'a> {
    child: Cow<'a, str>,
    child_pos: Pos,
    parents: Vec<(Cow<'a, str>, Pos)>,
    entries: Vec<Entry<'a>>,
    properties: Vec<String>,
}

struct Ast<'a> {
    name: Option<String>,
    properties: Vec<String>,
    variables: Vec<VarDecl<'a>>,
    blocks: Vec<ProbBlock<'a>>,
}

struct Parser<'a> {
    lx: Lexer<'a>,
}

impl<'a> Parser<'a> {
    fn file(&mut self) -> Result<Ast<'a>> {
        let mut ast = Ast {
            name: None,
            properties: Vec::new(),
            variables: Vec::new(),
            blocks: Vec::new(),
        };
        loop {
            let t = self.lx.next()?;
            match t.kind {
                Kind::Eof => break,
                Kind::Punct(b';') => {}
                Kind::Word if t.text == "network" => {
                    if ast.name.is_some() {
                        return Err(self.lx.error(t.pos, None, "a second 'network' block"));
                    }
                    self.network(&mut ast)?;
                }
                Kind::Word if t.text == "variable" => {
                    let v = self.variable()?;
                    ast.variables.push(v);
                }
                Kind::Word if t.text == "probability" => {
                    let b = self.probability()?;
                    ast.blocks.push(b);
                }
                _ => {
                    return Err(self.lx.error(
                        t.pos,
                        None,
                        format!(
                            "expected 'network', 'variable' or 'probability', found {}",
                            t.describe()
                        ),
                    ))
                }
            }
        }
        Ok(ast)
    }

    fn truncated(&self, t: &Token, field: Option<&str>, what: &str, opened: Pos) -> Error {
        self.lx.error(
            t.pos,
            field,
            format!(
                "unexpected end of file: {what} opened at line {} is not closed",
                opened.line
            ),
        )
    }

    fn name(&mut self, field: Option<&str>, what: &str) -> Result<(Cow<'a, str>, Pos)> {
        let t = self.lx.next()?;
        match t.kind {
            Kind::Word | Kind::Quoted => Ok((t.text, t.pos)),
            Kind::Eof => Err(self.lx.error(
                t.pos,
                field,
                format!("unexpected end of file: expected {what}"),
            )),
            _ => Err(self.lx.error(
                t.pos,
                field,
                format!("expected {what}, found {}", t.describe()),
            )),
        }
    }

    fn expect(&mut self, punct: u8, field: Option<&str>, context: &str) -> Result<Token<'a>> {
        let t = self.lx.next()?;
        if t.kind == Kind::Punct(punct) {
            return Ok(t);
        }
        let found = t.describe();
        let prefix = if t.kind == Kind::Eof {
            "unexpected end of file: "
        } else {
            ""
        };
        Err(self.lx.error(
            t.pos,
            field,
            format!(
                "{prefix}expected '{}' {context}, found {found}",
                punct as char
            ),
        ))
    }

    fn network(&mut self, ast: &mut Ast<'a>) -> Result<()> {
        let (name, _) = self.name(None, "the network name")?;
        let open = self.expect(b'{', None, "after the network name")?;
        ast.name = Some(name.into_owned());
        loop {
            let t = self.lx.next()?;
            match t.kind {
                Kind::Punct(b'}') => return Ok(()),
                Kind::Word if t.text == "property" => {
                    let p = self.lx.property(t.pos, None)?;
                    ast.properties.push(p);
                }
                Kind::Eof => return Err(self.truncated(&t, None, "the network block", open.pos)),
                _ => {
                    return Err(self.lx.error(
                        t.pos,
                        None,
                        format!(
                            "expected 'property' or '}}' in the network block, found {}",
                            t.describe()
                        ),
                    ))
                }
            }
        }
    }

    fn variable(&mut self) -> Result<VarDecl<'a>> {
        let (name, pos) = self.name(None, "a variable name")?;
        let field = name.to_string();
        let f = Some(field.as_str());
        let open = self.expect(b'{', f, "after the variable name")?;
        let mut decl = VarDecl {
            name,
            pos,
            states: Vec::new(),
            properties: Vec::new(),
        };
        let mut typed = false;
        loop {
            let t = self.lx.next()?;
            match t.kind {
                Kind::Punct(b'}') => break,
                Kind::Punct(b';') => {}
                Kind::Word if t.text == "property" => {
                    let p = self.lx.property(t.pos, f)?;
                    decl.properties.push(p);
                }
                Kind::Word if t.text == "type" => {
                    if typed {
                        return Err(self.lx.error(t.pos, f, "a second 'type' declaration"));
                    }
                    typed = true;
                    self.var_type(&mut decl, f)?;
                }
                Kind::Eof => {
                    return Err(self.truncated(
                        &t,
                        f,
                        &format!("the block of variable '{field}'"),
                        open.pos,
                    ))
                }
                _ => {
                    return Err(self.lx.error(
                        t.pos,
                        f,
                        format!(
                            "expected 'type', 'property' or '}}' in the block of variable '{field}', found {}",
                            t.describe()
                        ),
                    ))
                }
            }
        }
        if !typed {
            return Err(self.lx.error(
                pos,
                f,
                format!("variable '{field}' has no 'type discrete [ n ] {{ .. }}' declaration"),
            ));
        }
        Ok(decl)
    }

    fn var_type(&mut self, decl: &mut VarDecl<'a>, f: Option<&str>) -> Result<()> {
        let field = f.unwrap_or_default();
        let t = self.lx.next()?;
        if !t.is_word("discrete") {
            return Err(self.lx.error(
                t.pos,
                f,
                format!(
                    "only discrete variables are supported: expected 'discrete', found {}",
                    t.describe()
                ),
            ));
        }
        self.expect(b'[', f, "after 'discrete'")?;
        let t = self.lx.next()?;
        let count: usize = match (t.kind, t.text.parse::<usize>()) {
            (Kind::Word, Ok(n)) => n,
            _ => {
                return Err(self.lx.error(
                    t.pos,
                    f,
                    format!("expected the number of states, found {}", t.describe()),
                ))
            }
        };
        let count_pos = t.pos;
        self.expect(b']', f, "after the number of states")?;
        let open = self.expect(b'{', f, "before the list of states")?;
        let mut seen: HashMap<Cow<'a, str>, Pos> = HashMap::new();
        loop {
            let t = self.lx.next()?;
            match t.kind {
                Kind::Punct(b'}') => break,
                Kind::Punct(b',') => {}
                Kind::Word | Kind::Quoted => {
                    if let Some(first) = seen.get(&t.text) {
                        return Err(self.lx.error(
                            t.pos,
                            f,
                            format!(
                                "variable '{field}' declares state '{}' twice (first at line {})",
                                t.text, first.line
                            ),
                        ));
                    }
                    seen.insert(t.text.clone(), t.pos);
                    decl.states.push(t.text);
                }
                Kind::Eof => {
                    return Err(self.truncated(
                        &t,
                        f,
                        &format!("the state list of variable '{field}'"),
                        open.pos,
                    ))
                }
                _ => {
                    return Err(self.lx.error(
                        t.pos,
                        f,
                        format!("expected a state name or '}}', found {}", t.describe()),
                    ))
                }
            }
        }
        self.expect(b';', f, "after the list of states")?;
        if decl.states.is_empty() {
            return Err(self
                .lx
                .error(open.pos, f, format!("variable '{field}' has no states")));
        }
        if decl.states.len() != count {
            return Err(self.lx.error(
                count_pos,
                f,
                format!(
                    "variable '{field}' declares [ {count} ] states but lists {}",
                    decl.states.len()
                ),
            ));
        }
        Ok(())
    }

    #[expect(
        clippy::too_many_lines,
        reason = "not split yet (issue 31 §8): one parser rule, the probability block and its entries"
    )]
    fn probability(&mut self) -> Result<ProbBlock<'a>> {
        self.expect(b'(', None, "after 'probability'")?;
        let (child, child_pos) = self.name(None, "the variable name")?;
        let field = child.to_string();
        let f = Some(field.as_str());
        let mut parents = Vec::new();
        loop {
            let t = self.lx.next()?;
            match t.kind {
                Kind::Punct(b')') => break,
                Kind::Punct(b'|') | Kind::Punct(b',') => {}
                Kind::Word | Kind::Quoted => parents.push((t.text, t.pos)),
                Kind::Eof => {
                    return Err(self.truncated(
                        &t,
                        f,
                        &format!("the header of the probability block of '{field}'"),
                        child_pos,
                    ))
                }
                _ => {
                    return Err(self.lx.error(
                        t.pos,
                        f,
                        format!("expected a parent name or ')', found {}", t.describe()),
                    ))
                }
            }
        }
        let open = self.expect(b'{', f, "to open the probability block")?;
        let mut block = ProbBlock {
            child,
            child_pos,
            parents,
            entries: Vec::new(),
            properties: Vec::new(),
        };
        let what = format!("the probability block of '{field}'");
        loop {
            let t = self.lx.next()?;
            match t.kind {
                Kind::Punct(b'}') => break,
                Kind::Punct(b';') => {}
                Kind::Punct(b'(') => {
                    let mut states = Vec::with_capacity(block.parents.len());
                    loop {
                        let s = self.lx.next()?;
                        match s.kind {
                            Kind::Punct(b')') => break,
                            Kind::Punct(b',') => {}
                            Kind::Word | Kind::Quoted => states.push((s.text, s.pos)),
                            Kind::Eof => return Err(self.truncated(&s, f, &what, open.pos)),
                            _ => {
                                return Err(self.lx.error(
                                    s.pos,
                                    f,
                                    format!(
                                        "expected a parent state or ')', found {}",
                                        s.describe()
                                    ),
                                ))
                            }
                        }
                    }
                    let values = self.values(f, &what, open.pos)?;
                    block.entries.push(Entry {
                        kind: EntryKind::Row(states),
                        values,
                        pos: t.pos,
                    });
                }
                Kind::Word if t.text == "table" || t.text == "default" => {
                    let values = self.values(f, &what, open.pos)?;
                    let kind = if t.text == "table" {
                        EntryKind::Table
                    } else {
                        EntryKind::Default
                    };
                    block.entries.push(Entry {
                        kind,
                        values,
                        pos: t.pos,
                    });
                }
                Kind::Word if t.text == "property" => {
                    let p = self.lx.property(t.pos, f)?;
                    block.properties.push(p);
                }
                Kind::Eof => return Err(self.truncated(&t, f, &what, open.pos)),
                _ => {
                    return Err(self.lx.error(
                        t.pos,
                        f,
                        format!(
                        "expected '(', 'table', 'default', 'property' or '}}' in {what}, found {}",
                        t.describe()
                    ),
                    ))
                }
            }
        }
        Ok(block)
    }

    /// Probabilities up to `;`, commas optional; each must be a number in [0, 1].
    fn values(&mut self, f: Option<&str>, what: &str, opened: Pos) -> Result<Vec<f64>> {
        let mut values = Vec::with_capacity(8);
        loop {
            if let Some(p) = self.lx.fast_probability()? {
                values.push(p);
                continue;
            }
            let t = self.lx.next()?;
            match t.kind {
                Kind::Punct(b';') => return Ok(values),
                Kind::Punct(b',') => {}
                Kind::Word => match t.text.parse::<f64>() {
                    Ok(p) if p.is_finite() && (0.0..=1.0 + 1e-12).contains(&p) => values.push(p),
                    Ok(_) => {
                        return Err(self.lx.error(
                            t.pos,
                            f,
                            format!("probability {} is not in [0, 1]", t.text),
                        ))
                    }
                    Err(_) => {
                        return Err(self.lx.error(
                            t.pos,
                            f,
                            format!("expected a probability, found {}", t.describe()),
                        ))
                    }
                },
                Kind::Eof => return Err(self.truncated(&t, f, what, opened)),
                _ => {
                    return Err(self.lx.error(
                        t.pos,
                        f,
                        format!(
                            "expected a probability or ';', found {} (is a ';' missing?)",
                            t.describe()
                        ),
                    ))
                }
            }
        }
    }
}

// ---------------------------------------------------------------------------------------
// Names, tables and checks

struct Resolver<'l, 'a> {
    lx: &'l Lexer<'a>,
    ast: Ast<'a>,
}

impl Resolver<'_, '_> {
    #[expect(
        clippy::too_many_lines,
        reason = "one pass from the parsed blocks to the network (variables, then one table per block), sharing the name index its errors use"
    )]
    fn resolve(self) -> Result<BayesNet> {
        let lx = self.lx;
        let ast = self.ast;
        let n = ast.variables.len();
        let mut index: HashMap<&str, usize> = HashMap::with_capacity(n);
        for (i, v) in ast.variables.iter().enumerate() {
            if let Some(&first) = index.get(v.name.as_ref()) {
                return Err(lx.error(
                    v.pos,
                    Some(&v.name),
                    format!(
                        "variable '{}' is declared twice (first at line {})",
                        v.name, ast.variables[first].pos.line
                    ),
                ));
            }
            index.insert(v.name.as_ref(), i);
        }
        let names: Vec<String> = ast.variables.iter().map(|v| v.name.to_string()).collect();
        let state_index: Vec<HashMap<&str, usize>> = ast
            .variables
            .iter()
            .map(|v| {
                v.states
                    .iter()
                    .enumerate()
                    .map(|(i, s)| (s.as_ref(), i))
                    .collect()
            })
            .collect();
        let mut block_of: Vec<Option<usize>> = vec![None; n];
        let mut cpts: Vec<Option<Cpt>> = vec![None; n];
        let mut extra_props: Vec<Vec<String>> = vec![Vec::new(); n];
        let mut dag = Dag::new(n);
        for (bi, b) in ast.blocks.iter().enumerate() {
            let field = Some(b.child.as_ref());
            let Some(&c) = index.get(b.child.as_ref()) else {
                return Err(lx.error(
                    b.child_pos,
                    field,
                    format!(
                        "probability block for '{}', which is not a declared variable",
                        b.child
                    ),
                ));
            };
            if let Some(first) = block_of[c] {
                return Err(lx.error(
                    b.child_pos,
                    field,
                    format!(
                        "a second probability block for '{}' (first at line {})",
                        b.child, ast.blocks[first].child_pos.line
                    ),
                ));
            }
            block_of[c] = Some(bi);
            let mut parents = Vec::with_capacity(b.parents.len());
            for (pname, ppos) in &b.parents {
                let Some(&p) = index.get(pname.as_ref()) else {
                    return Err(lx.error(
                        *ppos,
                        field,
                        format!(
                            "unknown variable '{pname}' in the probability block of '{}'",
                            b.child
                        ),
                    ));
                };
                if p == c {
                    return Err(lx.error(
                        *ppos,
                        field,
                        format!("'{}' is listed as its own parent", b.child),
                    ));
                }
                if parents.contains(&p) {
                    return Err(lx.error(
                        *ppos,
                        field,
                        format!(
                            "parent '{pname}' is listed twice in the probability block of '{}'",
                            b.child
                        ),
                    ));
                }
                parents.push(p);
            }
            for &p in &parents {
                if let Err(e) = dag.try_add_edge(p, c) {
                    return Err(lx.error(
                        b.child_pos,
                        field,
                        format!("{} (the network must be acyclic)", e.named(&names)),
                    ));
                }
            }
            let values = fill_table(lx, &ast.variables, &state_index, b, c, &parents)?;
            cpts[c] = Some(Cpt { parents, values });
            extra_props[c].extend(b.properties.iter().cloned());
        }
        let mut variables = Vec::with_capacity(n);
        let mut tables = Vec::with_capacity(n);
        for (i, (decl, cpt)) in ast.variables.into_iter().zip(cpts).enumerate() {
            let Some(cpt) = cpt else {
                return Err(lx.error(
                    decl.pos,
                    Some(&decl.name),
                    format!("variable '{}' has no probability block", decl.name),
                ));
            };
            let mut properties = decl.properties;
            properties.append(&mut extra_props[i]);
            variables.push(Variable {
                name: decl.name.into_owned(),
                states: decl.states.into_iter().map(Cow::into_owned).collect(),
                properties,
            });
            tables.push(cpt);
        }
        let name = ast.name.unwrap_or_else(|| "unknown".to_string());
        let mut net = BayesNet::new(name, variables, tables)
            .map_err(|e| Error::bif(Location::new(lx.file, 0), e.to_string()))?;
        net.properties = ast.properties;
        Ok(net)
    }
}

/// A readable parent configuration, e.g. `A=a1, B=b0`.
fn config_label(vars: &[VarDecl], parents: &[usize], states: &[usize]) -> String {
    parents
        .iter()
        .zip(states)
        .map(|(&p, &s)| format!("{}={}", vars[p].name, vars[p].states[s]))
        .collect::<Vec<_>>()
        .join(", ")
}

fn config_states(vars: &[VarDecl], parents: &[usize], mut config: usize) -> Vec<usize> {
    let mut out = vec![0; parents.len()];
    for (k, &p) in parents.iter().enumerate().rev() {
        let r = vars[p].states.len();
        out[k] = config % r;
        config /= r;
    }
    out
}

/// Largest CPT accepted (entries), to refuse absurd headers before allocating.
const MAX_TABLE: usize = 1 << 28;

#[expect(
    clippy::too_many_lines,
    reason = "one pass over a probability block's entries (table, default, rows) into one CPT, sharing the per-configuration sources its errors name"
)]
fn fill_table(
    lx: &Lexer,
    vars: &[VarDecl],
    state_index: &[HashMap<&str, usize>],
    b: &ProbBlock,
    c: usize,
    parents: &[usize],
) -> Result<Vec<f64>> {
    let child = b.child.as_ref();
    let field = Some(child);
    let r = vars[c].states.len();
    let q = parents
        .iter()
        .try_fold(1usize, |acc, &p| acc.checked_mul(vars[p].states.len()))
        .filter(|q| q.checked_mul(r).is_some_and(|e| e <= MAX_TABLE))
        .ok_or_else(|| {
            lx.error(
                b.child_pos,
                field,
                format!("the probability table of '{child}' is too large"),
            )
        })?;
    const UNSET: u32 = u32::MAX;
    let mut values = vec![0.0; q * r];
    // Which entry gave each configuration (for error locations).
    let mut source = vec![UNSET; q];
    let mut default: Option<usize> = None;
    let mut table: Option<usize> = None;
    let mut rows = false;
    for (ei, e) in b.entries.iter().enumerate() {
        match &e.kind {
            EntryKind::Row(states) => {
                if let Some(t) = table {
                    return Err(lx.error(
                        e.pos,
                        field,
                        format!(
                            "a '( .. )' row after the 'table' entry at line {} (give one or the other)",
                            b.entries[t].pos.line
                        ),
                    ));
                }
                rows = true;
                if states.len() != parents.len() {
                    return Err(lx.error(
                        e.pos,
                        field,
                        format!(
                            "the row names {} parent state(s) but '{child}' has {} parent(s){}",
                            states.len(),
                            parents.len(),
                            if parents.is_empty() {
                                String::new()
                            } else {
                                format!(
                                    " ({})",
                                    parents
                                        .iter()
                                        .map(|&p| vars[p].name.as_ref())
                                        .collect::<Vec<_>>()
                                        .join(", ")
                                )
                            }
                        ),
                    ));
                }
                let mut config = 0usize;
                for (k, (s, spos)) in states.iter().enumerate() {
                    let p = parents[k];
                    let Some(&si) = state_index[p].get(s.as_ref()) else {
                        return Err(lx.error(
                            *spos,
                            field,
                            format!(
                                "'{s}' is not a state of parent '{}' (states: {})",
                                vars[p].name,
                                vars[p].states.join(", ")
                            ),
                        ));
                    };
                    config = config * vars[p].states.len() + si;
                }
                if source[config] != UNSET {
                    let first = &b.entries[source[config] as usize];
                    let st = config_states(vars, parents, config);
                    return Err(lx.error(
                        e.pos,
                        field,
                        format!(
                            "configuration ({}) of '{child}' is given twice (first at line {})",
                            config_label(vars, parents, &st),
                            first.pos.line
                        ),
                    ));
                }
                if e.values.len() != r {
                    return Err(lx.error(
                        e.pos,
                        field,
                        format!(
                            "the row has {} probabilities but '{child}' has {r} states ({})",
                            e.values.len(),
                            vars[c].states.join(", ")
                        ),
                    ));
                }
                values[config * r..(config + 1) * r].copy_from_slice(&e.values);
                source[config] = ei as u32;
            }
            EntryKind::Table => {
                if let Some(t) = table {
                    return Err(lx.error(
                        e.pos,
                        field,
                        format!(
                            "a second 'table' entry (first at line {})",
                            b.entries[t].pos.line
                        ),
                    ));
                }
                if rows {
                    return Err(lx.error(
                        e.pos,
                        field,
                        "a 'table' entry after '( .. )' rows (give one or the other)",
                    ));
                }
                table = Some(ei);
                if e.values.len() != q * r {
                    return Err(lx.error(
                        e.pos,
                        field,
                        format!(
                            "the table of '{child}' has {} entries, expected {} ({q} parent configuration(s) x {r} states)",
                            e.values.len(),
                            q * r
                        ),
                    ));
                }
                // pgmpy's reading: child state slowest (see the module docs).
                for s in 0..r {
                    for j in 0..q {
                        values[j * r + s] = e.values[s * q + j];
                    }
                }
                source.fill(ei as u32);
            }
            EntryKind::Default => {
                if let Some(d) = default {
                    return Err(lx.error(
                        e.pos,
                        field,
                        format!(
                            "a second 'default' entry (first at line {})",
                            b.entries[d].pos.line
                        ),
                    ));
                }
                if e.values.len() != r {
                    return Err(lx.error(
                        e.pos,
                        field,
                        format!(
                            "the default row has {} probabilities but '{child}' has {r} states ({})",
                            e.values.len(),
                            vars[c].states.join(", ")
                        ),
                    ));
                }
                default = Some(ei);
            }
        }
    }
    let missing = source.iter().filter(|&&s| s == UNSET).count();
    if missing > 0 {
        match default {
            Some(d) => {
                let row = &b.entries[d].values;
                for j in 0..q {
                    if source[j] == UNSET {
                        values[j * r..(j + 1) * r].copy_from_slice(row);
                        source[j] = d as u32;
                    }
                }
            }
            None => {
                let j = source.iter().position(|&s| s == UNSET).unwrap_or(0);
                let st = config_states(vars, parents, j);
                let what = if parents.is_empty() {
                    format!("no probabilities for '{child}' (expected a 'table' entry)")
                } else {
                    let more = if missing > 1 {
                        format!(" and {} other configuration(s)", missing - 1)
                    } else {
                        String::new()
                    };
                    format!(
                        "no probabilities for configuration ({}){more} of '{child}'; give every configuration or a 'default' entry",
                        config_label(vars, parents, &st)
                    )
                };
                return Err(lx.error(b.child_pos, field, what));
            }
        }
    }
    for j in 0..q {
        let row = &values[j * r..(j + 1) * r];
        let sum: f64 = row.iter().sum();
        if (sum - 1.0).abs() > ROW_SUM_TOLERANCE {
            let e = &b.entries[source[j] as usize];
            let given = if parents.is_empty() {
                String::new()
            } else {
                let st = config_states(vars, parents, j);
                format!(" given ({})", config_label(vars, parents, &st))
            };
            return Err(lx.error(
                e.pos,
                field,
                format!(
                    "probabilities of '{child}'{given} sum to {sum} (must be 1 within {ROW_SUM_TOLERANCE:e})"
                ),
            ));
        }
    }
    Ok(values)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(text: &str) -> String {
        parse_bif("t.bif", text).unwrap_err().to_string()
    }

    #[test]
    fn errors_are_bif_errors_with_their_line() {
        let bad = TWO.replace("table 0.3, 0.7;", "table 0.3, 0.7, 0.1;");
        match parse_bif("t.bif", &bad).unwrap_err() {
            Error::Bif { location, .. } => {
                assert_eq!(location.file, "t.bif");
                assert_eq!(location.line, 10, "{location}");
            }
            e => panic!("not a BIF error: {e:?}"),
        }
        let e = parse_bif("t.bif", "").unwrap_err();
        assert!(
            matches!(&e, Error::Bif { location, .. } if location.line == 1),
            "{e:?}"
        );
        assert_eq!(e.kind(), crate::ErrorKind::Format);
    }

    const TWO: &str = "network t {\n}\nvariable A {\n  type discrete [ 2 ] { a0, a1 };\n}\nvariable B {\n  type discrete [ 3 ] { b0, b1, b2 };\n}\nprobability ( A ) {\n  table 0.3, 0.7;\n}\nprobability ( B | A ) {\n  (a0) 0.1, 0.2, 0.7;\n  (a1) 0.5, 0.25, 0.25;\n}\n";

    #[test]
    fn parses_rows_in_declared_layout() {
        let net = parse_bif("t.bif", TWO).unwrap();
        assert_eq!(net.name, "t");
        assert_eq!(net.cpts[0].values, vec![0.3, 0.7]);
        assert_eq!(net.cpts[1].parents, vec![0]);
        assert_eq!(net.cpts[1].values, vec![0.1, 0.2, 0.7, 0.5, 0.25, 0.25]);
        assert_eq!(parse_bif("t.bif", &write_bif(&net)).unwrap(), net);
    }

    #[test]
    fn columns_count_characters() {
        let m = err(
            "variable é { type discrete [ 2 ] { x, y }; }\nprobability ( é ) { table 0.5, x; }\n",
        );
        assert!(
            m.starts_with("t.bif:2:32: é: expected a probability"),
            "{m}"
        );
    }

    #[test]
    fn quoting_round_trips() {
        for name in ["a b", "x\"y", "back\\slash", "", "a//b", "(", "semi;"] {
            let q = quote_name(name);
            let mut lx = Lexer::new("t", &q);
            let t = lx.next().unwrap();
            assert_eq!(t.text, name, "{q}");
            assert_eq!(lx.next().unwrap().kind, Kind::Eof);
        }
        assert_eq!(quote_name("plain_0.5-x"), "plain_0.5-x");
    }

    #[test]
    fn truncated_names_end_of_last_token() {
        let m = err(
            "variable A {\n  type discrete [ 2 ] { x, y };\n}\nprobability ( A ) {\n  table 0.5,",
        );
        assert!(
            m.starts_with("t.bif:5:13: A: unexpected end of file"),
            "{m}"
        );
    }

    #[test]
    fn blocks_in_any_order_and_crlf() {
        let text =
            "probability ( B | A ) {\r\n  (a1) 0.5, 0.25, 0.25;\r\n  (a0) 0.1, 0.2, 0.7;\r\n}\r\n\
                    probability ( A ) { table 0.3, 0.7; }\r\n\
                    variable B { type discrete [ 3 ] { b0, b1, b2 }; }\r\n\
                    variable A { type discrete [ 2 ] { a0, a1 }; }\r\n";
        let net = parse_bif("t.bif", text).unwrap();
        assert_eq!(net.names(), ["B", "A"]);
        assert_eq!(net.cpts[0].parents, vec![1]);
        assert_eq!(net.cpts[0].values, vec![0.1, 0.2, 0.7, 0.5, 0.25, 0.25]);
        let m = err("variable A { type discrete [ 2 ] { x, y }; }\r\nprobability ( A ) { table 0.5, 0.6; }\r\n");
        assert!(
            m.starts_with("t.bif:2:21: A: probabilities of 'A' sum to 1.1"),
            "{m}"
        );
    }

    #[test]
    fn unterminated_comment_is_located() {
        let m = err("network t {}\n  /* open\n");
        assert!(m.starts_with("t.bif:2:3: unterminated"), "{m}");
    }

    #[test]
    fn files_without_variables_are_errors() {
        for text in [
            "",
            "   \n\t\n",
            "// only a comment\n",
            "network empty { }\n",
        ] {
            let e = parse_bif("e.bif", text).unwrap_err().to_string();
            assert!(
                e.starts_with("e.bif:1") && e.contains("no variables"),
                "{text:?}: {e}"
            );
        }
        let e = read_bif("/dev/null").unwrap_err().to_string();
        assert!(e.contains("/dev/null") && e.contains("no variables"), "{e}");
    }

    #[test]
    fn cr_only_line_endings_are_line_breaks() {
        let text = "// a comment\rvariable A { type discrete [ 2 ] { a0, a1 }; }\r\
                    probability ( A ) { table 0.3, 0.7; }\r";
        let net = parse_bif("mac.bif", text).unwrap();
        assert_eq!(net.names(), vec!["A"]);
        let e = parse_bif(
            "mac.bif",
            "// c\r\rvariable A { type discrete [ 2 ] { a0 }; }\r",
        )
        .unwrap_err()
        .to_string();
        assert!(e.starts_with("mac.bif:3"), "{e}");
    }
}
