//! CSV read straight into column codes.
//!
//! [`CodedCsv`] never holds a `String` per cell. Each column keeps one *label table* (its
//! distinct cell texts) and one code per row into that table, `u8` while the column has at
//! most 256 labels, `u16` up to 65 536 and `u32` beyond. With [`ReadOptions::numbers`] (mixed
//! tables) a column whose every non-empty cell is a number also keeps the numbers; a label is
//! parsed as a number once, not once per cell.
//!
//! The file is streamed in blocks of [`BLOCK`] bytes (the whole file is never in memory).
//! A block is cut at line breaks into chunks of about [`CHUNK`] bytes that are tokenized and
//! coded in parallel, each chunk with its own label tables; the chunks are then merged in
//! file order, column by column. A block that holds a quote character (a quoted field may
//! span lines) or a CR-only line break is read by one sequential reader from there on. Chunk
//! bounds depend only on the bytes, and the label tables are sorted at the end
//! ([`sort_labels`]), so the result is the same on any thread count.
//!
//! Every file read is bounded by [`crate::io_util::input_limit`] (`$BNLAB_MAX_INPUT`), and a
//! line longer than [`MAX_LINE`] bytes is an error, so `/dev/zero` or an endless FIFO give a
//! clear error and not a memory blow-up.
//!
//! The tokenizer is the `csv` crate's; what is written by hand here is the coding (per-column
//! label tables and the chunked merge), which no crate offers.

use std::hash::BuildHasher;
use std::io::Read;
use std::path::Path;

use hashbrown::HashTable;
use rayon::prelude::*;

use crate::data::dataset::{Codes, Dataset};
use crate::data::declared::DeclaredStates;
use crate::data::raw::{sort_labels, RawCsv};
use crate::error::Location;
use crate::io_util::LimitedReader;
use crate::{Error, Result};

/// Bytes read from the file per block.
pub const BLOCK: usize = 8 << 20;
/// Bytes per parallel chunk within a block (cut at the next line break).
pub const CHUNK: usize = 1 << 20;
/// The longest line accepted outside quotes, in bytes.
pub const MAX_LINE: usize = 64 << 20;
/// Rows per batch when a block is read sequentially.
const BATCH_ROWS: usize = 1 << 16;
/// The most distinct labels a column keeps (the most states a discrete node may have).
pub const MAX_LABELS: usize = u16::MAX as usize + 1;
/// Label tables up to this size are searched linearly (faster than hashing for a few labels).
const LINEAR: usize = 8;

fn hash(bytes: &[u8]) -> u64 {
    foldhash::fast::FixedState::with_seed(0x5eed).hash_one(bytes)
}

/// What to keep while reading.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ReadOptions {
    /// Keep the numbers of columns whose every non-empty cell is a number (mixed tables). A
    /// column with more than [`MAX_LABELS`] distinct texts then keeps only its numbers. Without
    /// this (discrete data) such a column is an error at the cell of its 65 537th label.
    pub numbers: bool,
}

/// Per-row codes into a label table, as narrow as the table allows.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum CodeVec {
    /// At most 256 labels.
    U8(Vec<u8>),
    /// At most 65 536 labels.
    U16(Vec<u16>),
    /// More labels.
    U32(Vec<u32>),
}

impl Default for CodeVec {
    fn default() -> Self {
        CodeVec::U8(Vec::new())
    }
}

impl CodeVec {
    /// Number of rows.
    pub fn len(&self) -> usize {
        match self {
            CodeVec::U8(v) => v.len(),
            CodeVec::U16(v) => v.len(),
            CodeVec::U32(v) => v.len(),
        }
    }

    /// Whether there are no rows.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The code of `row`.
    #[inline]
    pub fn get(&self, row: usize) -> usize {
        match self {
            CodeVec::U8(v) => v[row] as usize,
            CodeVec::U16(v) => v[row] as usize,
            CodeVec::U32(v) => v[row] as usize,
        }
    }

    /// Widens the storage so that codes below `labels` fit.
    fn widen_for(&mut self, labels: usize) {
        match self {
            CodeVec::U8(v) if labels > 256 => {
                *self = if labels > MAX_LABELS {
                    CodeVec::U32(v.iter().map(|&x| x as u32).collect())
                } else {
                    CodeVec::U16(v.iter().map(|&x| x as u16).collect())
                };
            }
            CodeVec::U16(v) if labels > MAX_LABELS => {
                *self = CodeVec::U32(v.iter().map(|&x| x as u32).collect());
            }
            _ => {}
        }
    }

    /// Gives back the spare capacity.
    fn shrink_to_fit(&mut self) {
        match self {
            CodeVec::U8(v) => v.shrink_to_fit(),
            CodeVec::U16(v) => v.shrink_to_fit(),
            CodeVec::U32(v) => v.shrink_to_fit(),
        }
    }

    /// Appends `map[c]` for every local code `c` (the storage must be wide enough).
    fn extend_mapped(&mut self, local: &[u32], map: &[u32]) {
        match self {
            CodeVec::U8(v) => v.extend(local.iter().map(|&c| map[c as usize] as u8)),
            CodeVec::U16(v) => v.extend(local.iter().map(|&c| map[c as usize] as u16)),
            CodeVec::U32(v) => v.extend(local.iter().map(|&c| map[c as usize])),
        }
    }

    /// Replaces every code `c` by `map[c]`, in place.
    fn remap(&mut self, map: &[u32]) {
        match self {
            CodeVec::U8(v) => v.iter_mut().for_each(|c| *c = map[*c as usize] as u8),
            CodeVec::U16(v) => v.iter_mut().for_each(|c| *c = map[*c as usize] as u16),
            CodeVec::U32(v) => v.iter_mut().for_each(|c| *c = map[*c as usize]),
        }
    }

    /// Keeps the rows where `keep` is true.
    fn retain(&mut self, keep: &[bool]) {
        fn go<T>(v: &mut Vec<T>, keep: &[bool]) {
            let mut k = keep.iter();
            v.retain(|_| *k.next().unwrap_or(&true));
        }
        match self {
            CodeVec::U8(v) => go(v, keep),
            CodeVec::U16(v) => go(v, keep),
            CodeVec::U32(v) => go(v, keep),
        }
    }

    /// The codes of the given rows, in that order.
    pub fn take(&self, rows: &[usize]) -> CodeVec {
        match self {
            CodeVec::U8(v) => CodeVec::U8(rows.iter().map(|&r| v[r]).collect()),
            CodeVec::U16(v) => CodeVec::U16(rows.iter().map(|&r| v[r]).collect()),
            CodeVec::U32(v) => CodeVec::U32(rows.iter().map(|&r| v[r]).collect()),
        }
    }

    /// How many rows hold each code below `labels`.
    fn counts(&self, labels: usize) -> Vec<usize> {
        let mut n = vec![0usize; labels];
        match self {
            CodeVec::U8(v) => v.iter().for_each(|&c| n[c as usize] += 1),
            CodeVec::U16(v) => v.iter().for_each(|&c| n[c as usize] += 1),
            CodeVec::U32(v) => v.iter().for_each(|&c| n[c as usize] += 1),
        }
        n
    }

    /// The first row whose code satisfies `bad`.
    fn first(&self, bad: &[bool]) -> Option<usize> {
        if !bad.contains(&true) {
            return None;
        }
        (0..self.len()).find(|&r| bad[self.get(r)])
    }

    /// The codes as dataset codes for a node of `states` states (moved when the width
    /// already fits).
    fn into_codes(self, states: usize) -> Codes {
        match (self, states <= 256) {
            (CodeVec::U8(v), true) => Codes::U8(v),
            (CodeVec::U16(v), false) => Codes::U16(v),
            (CodeVec::U8(v), false) => Codes::U16(v.into_iter().map(u16::from).collect()),
            (CodeVec::U16(v), true) => Codes::U8(v.into_iter().map(|x| x as u8).collect()),
            (CodeVec::U32(v), true) => Codes::U8(v.into_iter().map(|x| x as u8).collect()),
            (CodeVec::U32(v), false) => Codes::U16(v.into_iter().map(|x| x as u16).collect()),
        }
    }
}

/// The 1-based file line of every row, held as a run while rows follow each other line by
/// line (the common case costs nothing per row).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Lines {
    /// Row `i` is on line `first + i`; `len` rows.
    Run {
        /// Line of row 0.
        first: usize,
        /// Number of rows.
        len: usize,
    },
    /// One line per row.
    List(Vec<usize>),
}

impl Default for Lines {
    fn default() -> Self {
        Lines::Run { first: 0, len: 0 }
    }
}

impl Lines {
    /// Lines of a list.
    pub fn from_list(lines: &[usize]) -> Lines {
        let mut l = Lines::default();
        for &x in lines {
            l.push(x);
        }
        l
    }

    /// Appends the line of the next row.
    pub fn push(&mut self, line: usize) {
        match self {
            Lines::Run { first, len } if *len == 0 => {
                *first = line;
                *len = 1;
            }
            Lines::Run { first, len } if *first + *len == line => *len += 1,
            Lines::Run { first, len } => {
                let mut v: Vec<usize> = (*first..*first + *len).collect();
                v.push(line);
                *self = Lines::List(v);
            }
            Lines::List(v) => v.push(line),
        }
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        match self {
            Lines::Run { len, .. } => *len,
            Lines::List(v) => v.len(),
        }
    }

    /// Whether there are no rows.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The line of `row` (0 when out of range).
    pub fn get(&self, row: usize) -> usize {
        match self {
            Lines::Run { first, len } => {
                if row < *len {
                    first + row
                } else {
                    0
                }
            }
            Lines::List(v) => v.get(row).copied().unwrap_or(0),
        }
    }

    /// The lines of the given rows.
    pub fn take(&self, rows: &[usize]) -> Lines {
        let mut l = Lines::default();
        for &r in rows {
            l.push(self.get(r));
        }
        l
    }

    fn retain(&mut self, keep: &[bool]) {
        let mut l = Lines::default();
        for (r, &k) in keep.iter().enumerate() {
            if k {
                l.push(self.get(r));
            }
        }
        *self = l;
    }

    /// Every line, one per row.
    pub fn to_vec(&self) -> Vec<usize> {
        (0..self.len()).map(|r| self.get(r)).collect()
    }
}

/// One column read from a CSV file.
#[derive(Debug, Clone, Default)]
pub struct CodedColumn {
    /// Distinct cell texts (sorted by [`sort_labels`] once reading is done); `None` when the
    /// column had more than [`MAX_LABELS`] (then only its numbers, if any, are kept).
    labels: Option<Vec<String>>,
    /// Per-row index into `labels` (empty when `labels` is `None`).
    codes: CodeVec,
    /// The numbers (empty cells are NaN), while every non-empty cell is a number; only with
    /// [`ReadOptions::numbers`].
    values: Option<Vec<f64>>,
    /// Rows whose cell is empty, ascending.
    empties: Vec<usize>,
    /// Line and text of the first cell that is not a number (with `numbers`).
    first_non_number: Option<(usize, String)>,
    // While reading:
    table: HashTable<u32>,
    numbers: bool,
}

impl CodedColumn {
    /// The label table, if kept.
    pub fn labels(&self) -> Option<&[String]> {
        self.labels.as_deref()
    }

    /// Per-row codes into [`CodedColumn::labels`].
    pub fn codes(&self) -> &CodeVec {
        &self.codes
    }

    /// The numbers, if every non-empty cell is one (with [`ReadOptions::numbers`]).
    pub fn values(&self) -> Option<&[f64]> {
        self.values.as_deref()
    }

    /// Rows with an empty cell, ascending.
    pub fn empties(&self) -> &[usize] {
        &self.empties
    }

    /// Line and text of the first cell that is not a number.
    pub fn first_non_number(&self) -> Option<&(usize, String)> {
        self.first_non_number.as_ref()
    }

    /// Finds or adds a label; `Ok(None)` when the table would pass [`MAX_LABELS`].
    fn intern(&mut self, bytes: &[u8]) -> Option<u32> {
        let labels = self.labels.as_mut()?;
        let h = hash(bytes);
        if let Some(&i) = self
            .table
            .find(h, |&i| labels[i as usize].as_bytes() == bytes)
        {
            return Some(i);
        }
        if labels.len() >= MAX_LABELS {
            return None;
        }
        let i = labels.len() as u32;
        // The chunk validated the bytes as UTF-8; the lossy form is only there to never panic.
        labels.push(String::from_utf8_lossy(bytes).into_owned());
        let labels = &*labels;
        self.table
            .insert_unique(h, i, |&j| hash(labels[j as usize].as_bytes()));
        Some(i)
    }

    /// Appends a chunk's rows (rows `row0..` of the file). `Err(row)` (discrete reading) when
    /// the column passes [`MAX_LABELS`] labels at chunk row `row`.
    fn merge(
        &mut self,
        local: LocalColumn,
        row0: usize,
        lines: &[usize],
    ) -> std::result::Result<(), usize> {
        let n = local.len();
        let mut map = Vec::with_capacity(n);
        for i in 0..n {
            match self.intern(local.label(i)) {
                Some(g) => map.push(g),
                None if self.labels.is_none() => map.push(0),
                None => {
                    if !self.numbers {
                        return Err(local.first[i] as usize);
                    }
                    // Too many distinct texts for a discrete node: keep only the numbers.
                    self.labels = None;
                    self.codes = CodeVec::default();
                    self.table = HashTable::new();
                    map.push(0);
                }
            }
        }
        if let Some(labels) = &self.labels {
            self.codes.widen_for(labels.len());
            self.codes.extend_mapped(&local.codes, &map);
        }
        if let Some(e) = (0..n).find(|&i| local.label(i).is_empty()) {
            let e = e as u32;
            self.empties.extend(
                local
                    .codes
                    .iter()
                    .enumerate()
                    .filter(|(_, &c)| c == e)
                    .map(|(r, _)| row0 + r),
            );
        }
        if self.numbers && self.first_non_number.is_none() {
            let nums: Vec<Option<f64>> = (0..n).map(|i| local.number(i)).collect();
            let bad = (0..n)
                .filter(|&i| nums[i].is_none())
                .min_by_key(|&i| local.first[i]);
            match bad {
                Some(i) => {
                    let r = local.first[i] as usize;
                    self.first_non_number = Some((
                        lines[r],
                        String::from_utf8_lossy(local.label(i)).into_owned(),
                    ));
                    self.values = None;
                }
                None => {
                    if let Some(v) = self.values.as_mut() {
                        v.extend(
                            local
                                .codes
                                .iter()
                                .map(|&c| nums[c as usize].unwrap_or(f64::NAN)),
                        );
                    }
                }
            }
        }
        Ok(())
    }
}

/// One column of one chunk: chunk-local label table and codes.
#[derive(Default)]
struct LocalColumn {
    /// Label bytes, one after the other; label `i` ends at `ends[i]`.
    bytes: Vec<u8>,
    ends: Vec<u32>,
    /// Chunk row of each label's first occurrence.
    first: Vec<u32>,
    /// Each label's first 8 bytes (zero-padded) and length, for the first labels: for labels
    /// of at most 8 bytes (most state names) equal keys are equal labels, so the linear
    /// search compares words.
    keys: Vec<(u64, usize)>,
    table: HashTable<u32>,
    codes: Vec<u32>,
}

/// The first 8 bytes of a label, zero-padded, and its length.
#[inline]
fn short_key(b: &[u8]) -> (u64, usize) {
    let mut w = [0u8; 8];
    let k = b.len().min(8);
    w[..k].copy_from_slice(&b[..k]);
    (u64::from_le_bytes(w), b.len())
}

impl LocalColumn {
    fn len(&self) -> usize {
        self.ends.len()
    }

    fn label(&self, i: usize) -> &[u8] {
        let start = if i == 0 { 0 } else { self.ends[i - 1] as usize };
        &self.bytes[start..self.ends[i] as usize]
    }

    /// The label as a number: NaN for an empty cell, `None` when it is not a number.
    fn number(&self, i: usize) -> Option<f64> {
        let b = self.label(i);
        if b.is_empty() {
            return Some(f64::NAN);
        }
        std::str::from_utf8(b).ok()?.parse::<f64>().ok()
    }

    /// The code of a (trimmed, UTF-8-checked) cell, adding it when new.
    #[inline]
    fn code(&mut self, cell: &[u8], row: u32) -> u32 {
        let n = self.ends.len();
        if n <= LINEAR {
            let key = short_key(cell);
            for i in 0..n {
                if self.keys[i] == key && (key.1 <= 8 || self.label(i) == cell) {
                    self.codes.push(i as u32);
                    return i as u32;
                }
            }
            let i = self.add(cell, row);
            if self.ends.len() == LINEAR + 1 {
                for j in 0..self.ends.len() {
                    let h = hash(self.label(j));
                    let (bytes, ends) = (&self.bytes, &self.ends);
                    self.table.insert_unique(h, j as u32, |&k| {
                        let s = if k == 0 {
                            0
                        } else {
                            ends[k as usize - 1] as usize
                        };
                        hash(&bytes[s..ends[k as usize] as usize])
                    });
                }
            }
            self.codes.push(i);
            return i;
        }
        let h = hash(cell);
        let (bytes, ends) = (&self.bytes, &self.ends);
        let at = |k: u32| {
            let s = if k == 0 {
                0
            } else {
                ends[k as usize - 1] as usize
            };
            &bytes[s..ends[k as usize] as usize]
        };
        let i = match self.table.find(h, |&k| at(k) == cell) {
            Some(&i) => i,
            None => {
                let i = self.add(cell, row);
                let (bytes, ends) = (&self.bytes, &self.ends);
                self.table.insert_unique(h, i, |&k| {
                    let s = if k == 0 {
                        0
                    } else {
                        ends[k as usize - 1] as usize
                    };
                    hash(&bytes[s..ends[k as usize] as usize])
                });
                i
            }
        };
        self.codes.push(i);
        i
    }

    fn add(&mut self, cell: &[u8], row: u32) -> u32 {
        if self.ends.len() <= LINEAR {
            self.keys.push(short_key(cell));
        }
        self.bytes.extend_from_slice(cell);
        self.ends.push(self.bytes.len() as u32);
        self.first.push(row);
        (self.ends.len() - 1) as u32
    }
}

/// The coded rows of one chunk.
struct Chunk {
    columns: Vec<LocalColumn>,
    lines: Vec<usize>,
}

/// Trims a cell as `csv::Trim::All` does for text records: ASCII whitespace, then (when an
/// edge byte is not ASCII) Unicode whitespace. `Err(())` when the cell is not UTF-8.
fn trim_cell(cell: &[u8]) -> std::result::Result<&[u8], ()> {
    let t = cell.trim_ascii();
    match (t.first(), t.last()) {
        (Some(&a), Some(&b)) if a >= 0x80 || b >= 0x80 => {
            let s = std::str::from_utf8(t).map_err(|_| ())?;
            Ok(s.trim().as_bytes())
        }
        _ => Ok(t),
    }
}

fn utf8_error(file: &str, line: usize, field: usize) -> Error {
    Error::csv(
        Location::new(file, line),
        format!("not UTF-8 text (field {}): is this a CSV file?", field + 1),
    )
}

fn csv_error(file: &str, offset: usize, e: csv::Error) -> Error {
    let line = e.position().map_or(0, |p| p.line() as usize + offset);
    Error::csv(Location::new(file, line), e.to_string())
}

fn ragged(file: &str, line: usize, len: usize, ncols: usize) -> Error {
    Error::csv(
        Location::new(file, line),
        format!("row has {len} fields, the header has {ncols}"),
    )
}

fn reader<R: Read>(input: R) -> csv::Reader<R> {
    csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .from_reader(input)
}

/// A reader that remembers where the line breaks are in what it passed on, so that the
/// sequential path names a record's true file line. The `csv` crate's own line count lags by
/// one after a CRLF line end or an empty line, and its record position can point at the
/// line ends and empty lines before a record, so neither can be used for error locations.
/// Only the line-end bytes not yet behind a record are kept (a read-ahead buffer's worth).
struct LineBreaks<R> {
    inner: R,
    /// Bytes passed on so far.
    read: u64,
    /// Offsets of the `\r` and `\n` bytes passed on but not yet behind a record, each with
    /// whether it ends a line (`\n`, or a `\r` not followed by `\n`).
    ahead: std::collections::VecDeque<(u64, bool)>,
    /// Line breaks behind the last record asked about.
    behind: usize,
    /// The offset of a `\r` at the end of the last read (a break unless `\n` follows).
    cr: Option<u64>,
}

impl<R: Read> LineBreaks<R> {
    fn new(inner: R) -> Self {
        LineBreaks {
            inner,
            read: 0,
            ahead: Default::default(),
            behind: 0,
            cr: None,
        }
    }

    /// The 1-based line (counting from this reader's start) of the record the `csv` crate
    /// places at `offset`: the line of the first byte at or after `offset` that is not a line
    /// end (no record starts with one). Offsets must not decrease from call to call.
    fn line_of(&mut self, offset: u64) -> usize {
        let mut start = offset;
        while let Some(&(at, brk)) = self.ahead.front() {
            if at > start {
                break;
            }
            if at == start {
                start += 1;
            }
            self.behind += usize::from(brk);
            self.ahead.pop_front();
        }
        self.behind + 1
    }
}

impl<R: Read> Read for LineBreaks<R> {
    fn read(&mut self, out: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(out)?;
        for (k, &b) in out[..n].iter().enumerate() {
            let at = self.read + k as u64;
            // `\r\n` is one break (at the `\n`); a lone `\r` is a break of its own.
            if let Some(c) = self.cr.take() {
                self.ahead.push_back((c, b != b'\n'));
            }
            match b {
                b'\n' => self.ahead.push_back((at, true)),
                b'\r' => self.cr = Some(at),
                _ => {}
            }
        }
        if n == 0 {
            if let Some(c) = self.cr.take() {
                self.ahead.push_back((c, true));
            }
        }
        self.read += n as u64;
        Ok(n)
    }
}

/// Codes up to `max_rows` records of `rdr` (the sequential reader, for text with quotes);
/// a row's line is `offset` + its line in the reader's input.
fn parse_rows<R: Read>(
    rdr: &mut csv::Reader<LineBreaks<R>>,
    ncols: usize,
    offset: usize,
    max_rows: usize,
    file: &str,
) -> Result<Chunk> {
    let mut columns: Vec<LocalColumn> = (0..ncols).map(|_| LocalColumn::default()).collect();
    let mut lines = Vec::new();
    let mut rec = csv::ByteRecord::new();
    while lines.len() < max_rows {
        let more = rdr
            .read_byte_record(&mut rec)
            .map_err(|e| csv_error(file, offset, e))?;
        if !more {
            break;
        }
        let start = rec.position().map_or(0, |p| p.byte());
        let line = offset + rdr.get_mut().line_of(start);
        if rec.len() != ncols {
            return Err(ragged(file, line, rec.len(), ncols));
        }
        let row = lines.len() as u32;
        for (c, (field, col)) in rec.iter().zip(columns.iter_mut()).enumerate() {
            let cell = trim_cell(field).map_err(|_| utf8_error(file, line, c))?;
            let before = col.len();
            col.code(cell, row);
            if col.len() > before && !cell.is_ascii() && std::str::from_utf8(cell).is_err() {
                return Err(utf8_error(file, line, c));
            }
        }
        lines.push(line);
    }
    Ok(Chunk { columns, lines })
}

/// Codes a chunk that holds no quote and no lone carriage return, where CSV is plain: rows
/// end at `\n` (a `\r` before it is dropped), fields end at `,`, and empty lines are
/// skipped, as the `csv` crate reads such text. Split here with `memchr` because the
/// crate's general state machine (quotes, escapes) was a quarter of the loading time.
fn parse_plain(chunk: &[u8], ncols: usize, offset: usize, file: &str) -> Result<Chunk> {
    let mut columns: Vec<LocalColumn> = (0..ncols).map(|_| LocalColumn::default()).collect();
    let mut lines = Vec::new();
    let mut start = 0usize;
    let mut line = offset;
    while start < chunk.len() {
        let end = memchr::memchr(b'\n', &chunk[start..]).map_or(chunk.len(), |k| start + k);
        line += 1;
        let mut text = &chunk[start..end];
        start = end + 1;
        if let Some(t) = text.strip_suffix(b"\r") {
            text = t;
        }
        if text.is_empty() {
            continue;
        }
        let fields = memchr::memchr_iter(b',', text).count() + 1;
        if fields != ncols {
            return Err(ragged(file, line, fields, ncols));
        }
        let row = lines.len() as u32;
        let mut rest = text;
        for (c, col) in columns.iter_mut().enumerate() {
            let (field, next) = match memchr::memchr(b',', rest) {
                Some(k) => (&rest[..k], &rest[k + 1..]),
                None => (rest, &rest[rest.len()..]),
            };
            rest = next;
            let cell = trim_cell(field).map_err(|_| utf8_error(file, line, c))?;
            let before = col.len();
            col.code(cell, row);
            if col.len() > before && !cell.is_ascii() && std::str::from_utf8(cell).is_err() {
                return Err(utf8_error(file, line, c));
            }
        }
        lines.push(line);
    }
    Ok(Chunk { columns, lines })
}

/// A CSV file read into column codes (see the module docs).
#[derive(Debug, Clone)]
pub struct CodedCsv {
    /// The file label used in errors.
    pub file: String,
    /// Column names.
    pub header: Vec<String>,
    columns: Vec<CodedColumn>,
    lines: Lines,
    rows: usize,
}

/// Reads until `want` more bytes are in `buf` or the input ends; true at the end.
fn fill<R: Read>(
    src: &mut LimitedReader<R>,
    buf: &mut Vec<u8>,
    want: usize,
    path: &Path,
) -> Result<bool> {
    let got = src.by_ref().take(want as u64).read_to_end(buf);
    match got {
        Ok(n) => Ok(n < want),
        Err(e) => Err(if src.exceeded() {
            src.error()
        } else {
            Error::io(path, e)
        }),
    }
}

/// Whether a block must be read sequentially: a quote (quoted fields may span lines) or a
/// carriage return that is not followed by a line feed.
fn needs_sequential(block: &[u8]) -> bool {
    memchr::memchr(b'"', block).is_some()
        || memchr::memchr_iter(b'\r', block).any(|i| block.get(i + 1).is_some_and(|&b| b != b'\n'))
}

impl CodedCsv {
    /// Reads a CSV file, bounded by [`crate::io_util::input_limit`].
    pub fn read(path: impl AsRef<Path>, opts: ReadOptions) -> Result<CodedCsv> {
        let path = path.as_ref();
        let f = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
        let limit = crate::io_util::input_limit();
        Self::from_reader(&path.display().to_string(), path, f, limit, opts)
    }

    /// Parses CSV from a reader (no size limit); `file` labels errors.
    pub fn parse(file: &str, input: impl Read, opts: ReadOptions) -> Result<CodedCsv> {
        Self::from_reader(file, Path::new(file), input, u64::MAX, opts)
    }

    fn empty(file: &str, header: Vec<String>, opts: ReadOptions) -> CodedCsv {
        let columns = header
            .iter()
            .map(|_| CodedColumn {
                labels: Some(Vec::new()),
                values: opts.numbers.then(Vec::new),
                numbers: opts.numbers,
                ..Default::default()
            })
            .collect();
        CodedCsv {
            file: file.to_string(),
            header,
            columns,
            lines: Lines::default(),
            rows: 0,
        }
    }

    fn set_header(file: &str, fields: &csv::ByteRecord) -> Result<Vec<String>> {
        let mut header = Vec::with_capacity(fields.len());
        for (c, f) in fields.iter().enumerate() {
            let t = trim_cell(f).map_err(|_| utf8_error(file, 1, c))?;
            let s = std::str::from_utf8(t).map_err(|_| utf8_error(file, 1, c))?;
            header.push(s.trim_start_matches('\u{feff}').trim().to_string());
        }
        check_header(file, &header)?;
        Ok(header)
    }

    fn from_reader<R: Read>(
        file: &str,
        path: &Path,
        input: R,
        limit: u64,
        opts: ReadOptions,
    ) -> Result<CodedCsv> {
        let mut src = LimitedReader::with_limit(path, input, limit);
        let mut buf: Vec<u8> = Vec::with_capacity(BLOCK);
        let mut eof = fill(&mut src, &mut buf, BLOCK, path)?;
        if buf.starts_with(b"\xef\xbb\xbf") {
            buf.drain(..3);
        }
        // The header: the first non-empty line.
        loop {
            let lead = buf
                .iter()
                .take_while(|&&b| b == b'\n' || b == b'\r')
                .count();
            if eof || memchr::memchr(b'\n', &buf[lead..]).is_some() || needs_sequential(&buf) {
                break;
            }
            if buf.len() > MAX_LINE {
                return Err(Error::csv(
                    Location::new(file, 1),
                    format!(
                        "no line break in the first {} MiB: is this a CSV file?",
                        MAX_LINE >> 20
                    ),
                ));
            }
            eof = fill(&mut src, &mut buf, BLOCK, path)?;
        }
        if needs_sequential(&buf) {
            return Self::sequential(file, None, buf, src, 0, opts);
        }
        // Without quotes the header ends at the first line break after leading empty lines.
        let lead = buf
            .iter()
            .take_while(|&&b| b == b'\n' || b == b'\r')
            .count();
        let body = memchr::memchr(b'\n', &buf[lead..]).map_or(buf.len(), |k| lead + k + 1);
        let mut rdr = reader(&buf[..body]);
        let mut rec = csv::ByteRecord::new();
        rdr.read_byte_record(&mut rec)
            .map_err(|e| csv_error(file, 0, e))?;
        let header = Self::set_header(file, &rec)?;
        let mut lines_before = memchr::memchr_iter(b'\n', &buf[..body]).count();
        drop(rdr);
        let mut out = Self::empty(file, header, opts);
        let mut pos = body;
        loop {
            let end = if eof {
                buf.len()
            } else {
                memchr::memrchr(b'\n', &buf[pos..]).map_or(pos, |k| pos + k + 1)
            };
            lines_before = out.parallel_region(&buf[pos..end], lines_before)?;
            if eof {
                break;
            }
            buf.drain(..end);
            pos = 0;
            if buf.len() > MAX_LINE {
                return Err(Error::csv(
                    Location::new(file, lines_before + 1),
                    format!("line longer than {} MiB", MAX_LINE >> 20),
                ));
            }
            let start = buf.len();
            eof = fill(&mut src, &mut buf, BLOCK, path)?;
            if needs_sequential(&buf[start..]) {
                return Self::sequential(file, Some(out), buf, src, lines_before, opts);
            }
        }
        out.finish()
    }

    /// Codes a region of whole lines in parallel chunks; returns the lines counted so far.
    fn parallel_region(&mut self, region: &[u8], lines_before: usize) -> Result<usize> {
        let mut bounds = vec![0usize];
        let mut at = CHUNK;
        while at < region.len() {
            match memchr::memchr(b'\n', &region[at..]) {
                Some(k) => {
                    bounds.push(at + k + 1);
                    at += k + 1 + CHUNK;
                }
                None => break,
            }
        }
        bounds.push(region.len());
        bounds.dedup();
        let mut offsets = Vec::with_capacity(bounds.len());
        let mut off = lines_before;
        for w in bounds.windows(2) {
            offsets.push(off);
            off += memchr::memchr_iter(b'\n', &region[w[0]..w[1]]).count();
        }
        let ncols = self.header.len();
        let file = self.file.clone();
        let chunks: Vec<Result<Chunk>> = bounds
            .par_windows(2)
            .zip(offsets.par_iter())
            .map(|(w, &offset)| parse_plain(&region[w[0]..w[1]], ncols, offset, &file))
            .collect();
        let chunks: Vec<Chunk> = chunks.into_iter().collect::<Result<_>>()?;
        self.merge(chunks)?;
        Ok(off)
    }

    /// Reads the rest of the input (`buf`, then `src`) with one reader, in batches of rows;
    /// `out` holds what was read before (none: the header comes first).
    fn sequential<R: Read>(
        file: &str,
        out: Option<CodedCsv>,
        buf: Vec<u8>,
        src: LimitedReader<R>,
        offset: usize,
        opts: ReadOptions,
    ) -> Result<CodedCsv> {
        let mut rdr = reader(LineBreaks::new(std::io::Cursor::new(buf).chain(src)));
        type Input<R> = LineBreaks<std::io::Chain<std::io::Cursor<Vec<u8>>, LimitedReader<R>>>;
        let limit_error = |rdr: &csv::Reader<Input<R>>, e: Error| {
            let lim = &rdr.get_ref().inner.get_ref().1;
            if lim.exceeded() {
                lim.error()
            } else {
                e
            }
        };
        let mut out = match out {
            Some(o) => o,
            None => {
                let mut rec = csv::ByteRecord::new();
                if let Err(e) = rdr.read_byte_record(&mut rec) {
                    return Err(limit_error(&rdr, csv_error(file, 0, e)));
                }
                let header = Self::set_header(file, &rec)?;
                Self::empty(file, header, opts)
            }
        };
        let ncols = out.header.len();
        loop {
            let chunk = match parse_rows(&mut rdr, ncols, offset, BATCH_ROWS, file) {
                Ok(c) => c,
                Err(e) => return Err(limit_error(&rdr, e)),
            };
            let done = chunk.lines.len() < BATCH_ROWS;
            out.merge(vec![chunk])?;
            if done {
                break;
            }
        }
        out.finish()
    }

    /// Appends chunks in order, merging column by column in parallel.
    fn merge(&mut self, chunks: Vec<Chunk>) -> Result<()> {
        let ncols = self.header.len();
        let mut per_col: Vec<Vec<LocalColumn>> = (0..ncols).map(|_| Vec::new()).collect();
        let mut starts = Vec::with_capacity(chunks.len());
        let mut all_lines = Vec::with_capacity(chunks.len());
        let mut row = self.rows;
        for ch in chunks {
            starts.push(row);
            row += ch.lines.len();
            for (c, col) in ch.columns.into_iter().enumerate() {
                per_col[c].push(col);
            }
            all_lines.push(ch.lines);
        }
        let results: Vec<std::result::Result<(), (usize, usize)>> = self
            .columns
            .par_iter_mut()
            .zip(per_col.into_par_iter())
            .map(|(col, locals)| {
                for (k, local) in locals.into_iter().enumerate() {
                    col.merge(local, starts[k], &all_lines[k])
                        .map_err(|r| (k, r))?;
                }
                Ok(())
            })
            .collect();
        // The earliest cell (then the leftmost column) where a column passed the limit.
        if let Some((c, (k, r))) = results
            .iter()
            .enumerate()
            .filter_map(|(c, r)| r.err().map(|e| (c, e)))
            .min_by_key(|&(c, (k, r))| (k, r, c))
        {
            return Err(Error::csv(
                Location::new(self.file.clone(), all_lines[k][r])
                    .column(c + 1)
                    .field(self.header[c].clone()),
                format!(
                    "column '{}' has more than {MAX_LABELS} distinct labels, the most a discrete \
                     node can have (is it an identifier or a continuous column?)",
                    self.header[c]
                ),
            ));
        }
        for l in all_lines {
            self.rows += l.len();
            for x in l {
                self.lines.push(x);
            }
        }
        Ok(())
    }

    /// Ends reading: drops the look-up tables and sorts every label table.
    fn finish(mut self) -> Result<CodedCsv> {
        for col in &mut self.columns {
            col.table = HashTable::new();
        }
        // Every label came from a cell, so none is unused: sorting is all that is left. The
        // codes grew by doubling: give back the spare capacity (up to as much again).
        self.columns.par_iter_mut().for_each(|col| {
            col.codes.shrink_to_fit();
            if let Some(labels) = col.labels.take() {
                col.labels = Some(sort_table(labels, &mut col.codes));
            }
        });
        Ok(self)
    }

    /// Codes already split cells (see [`RawCsv`]), e.g. text held in memory.
    pub fn from_raw(raw: &RawCsv, opts: ReadOptions) -> Result<CodedCsv> {
        check_header(&raw.file, &raw.header)?;
        let mut out = Self::empty(&raw.file, raw.header.clone(), opts);
        let ncols = raw.header.len();
        for (rows, lines) in raw
            .rows
            .chunks(BATCH_ROWS)
            .zip(raw.lines.chunks(BATCH_ROWS))
        {
            let mut columns: Vec<LocalColumn> =
                (0..ncols).map(|_| LocalColumn::default()).collect();
            for (r, row) in rows.iter().enumerate() {
                if row.len() != ncols {
                    return Err(ragged(&raw.file, lines[r], row.len(), ncols));
                }
                for (cell, col) in row.iter().zip(columns.iter_mut()) {
                    col.code(cell.trim().as_bytes(), r as u32);
                }
            }
            out.merge(vec![Chunk {
                columns,
                lines: lines.to_vec(),
            }])?;
        }
        out.finish()
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// The columns, in header order.
    pub fn columns(&self) -> &[CodedColumn] {
        &self.columns
    }

    /// The line of every row.
    pub fn lines(&self) -> &Lines {
        &self.lines
    }

    /// Location of a cell for error messages.
    pub fn cell_location(&self, row: usize, col: usize) -> Location {
        Location::new(self.file.clone(), self.lines.get(row))
            .column(col + 1)
            .field(self.header[col].clone())
    }

    /// Listwise deletion: removes every row with an empty cell and returns how many were
    /// removed. Labels that no longer occur leave their tables.
    pub fn drop_incomplete(&mut self) -> usize {
        if self.columns.iter().all(|c| c.empties.is_empty()) {
            return 0;
        }
        let mut keep = vec![true; self.rows];
        for col in &self.columns {
            for &r in &col.empties {
                keep[r] = false;
            }
        }
        let before = self.rows;
        self.columns.par_iter_mut().for_each(|col| {
            col.codes.retain(&keep);
            if let Some(v) = col.values.as_mut() {
                let mut k = keep.iter();
                v.retain(|_| *k.next().unwrap_or(&true));
            }
            col.empties.clear();
            compact_labels(col);
        });
        self.lines.retain(&keep);
        self.rows = keep.iter().filter(|&&k| k).count();
        before - self.rows
    }

    /// Takes the columns out (for [`crate::data::mixed::MixedTable`]).
    pub(crate) fn into_parts(self) -> (String, Vec<String>, Vec<CodedColumn>, Lines, usize) {
        (self.file, self.header, self.columns, self.lines, self.rows)
    }

    /// The discrete data set: with a network, columns must be its variables and labels its
    /// declared states; without one, a column's states are its sorted distinct labels. Errors
    /// name file, line and column: the first empty cell or undeclared label of the leftmost
    /// column that has one.
    pub fn into_dataset(self, network: Option<&dyn DeclaredStates>) -> Result<Dataset> {
        let CodedCsv {
            file,
            header,
            columns,
            lines,
            rows,
        } = self;
        let mut declared: Vec<Option<&[String]>> = Vec::with_capacity(header.len());
        for (c, name) in header.iter().enumerate() {
            match network {
                Some(net) => {
                    let states = net.declared_states(name).ok_or_else(|| {
                        Error::csv(
                            Location::new(file.clone(), 1)
                                .column(c + 1)
                                .field(name.clone()),
                            format!(
                                "column '{name}' is not a variable of network '{}'",
                                net.source_name()
                            ),
                        )
                    })?;
                    declared.push(Some(states));
                }
                None => declared.push(None),
            }
        }
        let loc = |row: usize, c: usize| {
            Location::new(file.clone(), lines.get(row))
                .column(c + 1)
                .field(header[c].clone())
        };
        let mut states = Vec::with_capacity(header.len());
        let mut codes = Vec::with_capacity(header.len());
        for (c, mut col) in columns.into_iter().enumerate() {
            let labels = col.labels.take().unwrap_or_default();
            let (map, s): (Vec<Option<u32>>, Vec<String>) = match declared[c] {
                Some(st) => {
                    let lookup: std::collections::HashMap<&str, u32> = st
                        .iter()
                        .enumerate()
                        .map(|(i, s)| (s.as_str(), i as u32))
                        .collect();
                    (
                        labels
                            .iter()
                            .map(|l| lookup.get(l.as_str()).copied())
                            .collect(),
                        st.to_vec(),
                    )
                }
                None => ((0..labels.len() as u32).map(Some).collect(), labels.clone()),
            };
            let bad: Vec<bool> = labels
                .iter()
                .zip(&map)
                .map(|(l, m)| l.is_empty() || m.is_none())
                .collect();
            if let Some(r) = col.codes.first(&bad) {
                let cell = &labels[col.codes.get(r)];
                return Err(Error::csv(
                    loc(r, c),
                    if cell.is_empty() {
                        "empty cell (missing values are not supported here; --missing drop drops such rows)".to_string()
                    } else {
                        format!(
                            "label '{cell}' is not a declared state (states: {})",
                            s.join(", ")
                        )
                    },
                ));
            }
            let map: Vec<u32> = map.into_iter().map(|m| m.unwrap_or(0)).collect();
            let mut cv = std::mem::take(&mut col.codes);
            if declared[c].is_some() {
                cv.widen_for(s.len());
                cv.remap(&map);
            }
            codes.push(cv.into_codes(s.len().max(1)));
            states.push(s);
        }
        if rows == 0 {
            return Err(Error::csv(
                Location::new(file, 2),
                "no data rows after the header",
            ));
        }
        Dataset::from_codes(header, states, codes)
    }
}

/// Sorts a column's label table ([`sort_labels`]) and drops labels no row uses, remapping
/// the codes in place.
fn compact_labels(col: &mut CodedColumn) {
    if let Some(labels) = col.labels.take() {
        col.labels = Some(compact(labels, &mut col.codes));
    }
}

/// Sorts a label table whose labels all occur ([`sort_labels`]), remapping `codes` in place.
fn sort_table(labels: Vec<String>, codes: &mut CodeVec) -> Vec<String> {
    let mut texts = labels.clone();
    sort_labels(&mut texts);
    remap_to(labels, texts, codes)
}

/// Sorts a label table ([`sort_labels`]) and drops the labels no code uses, remapping
/// `codes` in place; returns the new table.
pub(crate) fn compact(labels: Vec<String>, codes: &mut CodeVec) -> Vec<String> {
    let counts = codes.counts(labels.len());
    let mut texts: Vec<String> = (0..labels.len())
        .filter(|&i| counts[i] > 0)
        .map(|i| labels[i].clone())
        .collect();
    sort_labels(&mut texts);
    remap_to(labels, texts, codes)
}

/// Remaps `codes` from `labels` to `texts` (sorted, holding every label a code uses).
fn remap_to(labels: Vec<String>, texts: Vec<String>, codes: &mut CodeVec) -> Vec<String> {
    if texts == labels {
        return texts;
    }
    let rank: std::collections::HashMap<&str, u32> = texts
        .iter()
        .enumerate()
        .map(|(k, t)| (t.as_str(), k as u32))
        .collect();
    let map: Vec<u32> = labels
        .iter()
        .map(|l| rank.get(l.as_str()).copied().unwrap_or(0))
        .collect();
    codes.remap(&map);
    texts
}

/// Header checks shared by every reader: not empty, no empty or repeated name.
fn check_header(file: &str, header: &[String]) -> Result<()> {
    if header.is_empty() || (header.len() == 1 && header[0].is_empty()) {
        return Err(Error::csv(
            Location::new(file, 1),
            "empty file: expected a header row naming the nodes",
        ));
    }
    let mut seen = std::collections::HashSet::new();
    for (c, h) in header.iter().enumerate() {
        if h.is_empty() {
            return Err(Error::csv(
                Location::new(file, 1).column(c + 1),
                "empty column name in the header",
            ));
        }
        if !seen.insert(h.as_str()) {
            return Err(Error::csv(
                Location::new(file, 1).column(c + 1).field(h.clone()),
                "column name appears twice in the header",
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// A seeded CSV of `rows` rows: three small label columns, one of 300 labels (u16
    /// codes), one numeric column; lines end with `eol`.
    fn text(rows: usize, eol: &str) -> String {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut t = format!("A,B,C,Wide,X{eol}");
        let a = ["yes", "no"];
        let b = ["LOW", "NORMAL", "HIGH", " spaced "];
        for _ in 0..rows {
            let c: u32 = rng.random_range(0..12);
            let w: u32 = rng.random_range(0..300);
            let x: i32 = rng.random_range(-50..50);
            t.push_str(&format!(
                "{},{},c{c},w{w},{}.5{eol}",
                a[rng.random_range(0..2)],
                b[rng.random_range(0..4)],
                x
            ));
        }
        t
    }

    fn parse(t: &str, numbers: bool) -> CodedCsv {
        CodedCsv::parse("t.csv", t.as_bytes(), ReadOptions { numbers }).unwrap()
    }

    fn same(a: &CodedCsv, b: &CodedCsv) {
        assert_eq!(a.header, b.header);
        assert_eq!(a.rows(), b.rows());
        let (la, lb) = (a.lines().to_vec(), b.lines().to_vec());
        if let Some(i) = (0..la.len()).find(|&i| la[i] != lb[i]) {
            panic!("row {i}: line {} against {}", la[i], lb[i]);
        }
        for (x, y) in a.columns().iter().zip(b.columns()) {
            assert_eq!(x.labels(), y.labels());
            assert_eq!(x.codes(), y.codes());
            assert_eq!(x.values(), y.values());
            assert_eq!(x.empties(), y.empties());
        }
    }

    #[test]
    fn parallel_blocks_sequential_reads_raw_cells_and_thread_counts_agree() {
        // About 2.5 blocks, so several blocks of several chunks each.
        let t = text(800_000, "\n");
        assert!(t.len() > 2 * BLOCK, "{}", t.len());
        let par = parse(&t, true);
        assert_eq!(par.rows(), 800_000);
        assert_eq!(par.lines().get(0), 2);
        assert_eq!(par.lines().get(799_999), 800_001);
        assert!(matches!(par.lines(), Lines::Run { .. }));
        // A quote in the header: everything is read by one sequential reader.
        let quoted = t.replacen("A,", "\"A\",", 1);
        same(&par, &parse(&quoted, true));
        // A quote near the end: the last block switches to the sequential reader.
        let mut late = t.clone();
        let at = late.len() - 200;
        let nl = at + late[at..].find('\n').unwrap() + 1;
        let comma = nl + late[nl..].find(',').unwrap();
        late.insert(comma, '"');
        late.insert(nl, '"');
        same(&par, &parse(&late, true));
        // CRLF line ends, and the raw-cell path.
        same(&par, &parse(&text(800_000, "\r\n"), true));
        let raw = RawCsv::parse("t.csv", t.as_bytes()).unwrap();
        same(
            &par,
            &CodedCsv::from_raw(&raw, ReadOptions { numbers: true }).unwrap(),
        );
        // One thread and two threads.
        for threads in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            same(&par, &pool.install(|| parse(&t, true)));
        }
        // Codes against the labels, brute force on the raw cells.
        let d = par.into_dataset(None).unwrap();
        assert_eq!(d.states(1), &["HIGH", "LOW", "NORMAL", "spaced"]);
        assert_eq!(d.cardinality(3), 300);
        assert!(matches!(d.codes(3), Codes::U16(_)));
        assert_eq!(d.states(4).first().map(String::as_str), Some("-50.5"));
        for r in (0..raw.rows.len()).step_by(997) {
            for c in 0..5 {
                assert_eq!(d.label(r, c), raw.rows[r][c]);
            }
        }
    }

    #[test]
    fn column_order_does_not_change_a_column() {
        let t = text(5_000, "\n");
        let rev: String = t
            .lines()
            .map(|l| {
                let mut f: Vec<&str> = l.split(',').collect();
                f.reverse();
                f.join(",") + "\n"
            })
            .collect();
        let a = parse(&t, false).into_dataset(None).unwrap();
        let b = parse(&rev, false).into_dataset(None).unwrap();
        assert_eq!(a.into_aligned(b.names()).unwrap(), b);
    }

    #[test]
    fn errors_name_file_line_and_column() {
        let err = |t: &str| {
            CodedCsv::parse("e.csv", t.as_bytes(), ReadOptions::default())
                .and_then(|c| c.into_dataset(None))
                .unwrap_err()
                .to_string()
        };
        assert_eq!(
            err("A,B\nx,y\nx\n"),
            "e.csv:3: row has 1 fields, the header has 2"
        );
        assert_eq!(err("A,B\nx,y\nx,\n"), "e.csv:3:2: B: empty cell (missing values are not supported here; --missing drop drops such rows)");
        let mut bad = b"A,B\nx,y\nx,\xff\xfe\n".to_vec();
        let e = CodedCsv::parse("e.csv", &bad[..], ReadOptions::default()).unwrap_err();
        assert!(
            matches!(&e, Error::Csv { location, .. } if location.file == "e.csv" && location.line == 3),
            "{e:?}"
        );
        assert_eq!(e.kind(), crate::ErrorKind::Format);
        assert_eq!(
            e.to_string(),
            "e.csv:3: not UTF-8 text (field 2): is this a CSV file?"
        );
        bad.splice(0..0, b"\xef\xbb\xbf".iter().copied());
        assert!(CodedCsv::parse("e.csv", &bad[..4], ReadOptions::default()).is_ok());
        assert_eq!(
            err(""),
            "e.csv:1: empty file: expected a header row naming the nodes"
        );
        assert_eq!(
            err("A,A\n1,2\n"),
            "e.csv:1:2: A: column name appears twice in the header"
        );
        // Quoted text is read sequentially: CRLF line ends, empty lines, a lone CR and a
        // quoted field spanning two lines still give each row its own file line.
        assert_eq!(
            err("A,B\r\n\"x\",y\r\n\r\n\"x\",y\r\n\"x\"\r\n"),
            "e.csv:5: row has 1 fields, the header has 2"
        );
        assert_eq!(
            err("\"A\",B\n\n\n\"x\ny\",z\nx,y\rq\n"),
            "e.csv:7: row has 1 fields, the header has 2"
        );
        assert_eq!(
            err("A,B\r\n\r\n\"x\",\r\n"),
            "e.csv:3:2: B: empty cell (missing values are not supported here; --missing drop drops such rows)"
        );
        // A ragged row in a later chunk still names its own line.
        let mut t = text(200_000, "\n");
        t.push_str("yes,LOW\n");
        assert_eq!(err(&t), "e.csv:200002: row has 2 fields, the header has 5");
        let net = crate::data::declared::tests::Declared::new("n", &[("A", &["x", "y"])]);
        let e = parse("A\nx\nz\n", false)
            .into_dataset(Some(&net))
            .unwrap_err();
        assert_eq!(
            e.to_string(),
            "t.csv:3:1: A: label 'z' is not a declared state (states: x, y)"
        );
    }

    #[test]
    fn too_many_labels_is_an_error_at_the_cell_for_discrete_data_and_keeps_numbers_for_mixed() {
        let mut t = String::from("id,k\n");
        for i in 0..MAX_LABELS + 10 {
            t.push_str(&format!("{i},{}\n", i % 3));
        }
        let e = CodedCsv::parse("w.csv", t.as_bytes(), ReadOptions::default()).unwrap_err();
        assert!(
            e.to_string().starts_with(&format!(
                "w.csv:{}:1: id: column 'id' has more than 65536",
                MAX_LABELS + 2
            )),
            "{e}"
        );
        let m = parse(&t, true);
        assert!(m.columns()[0].labels().is_none());
        assert_eq!(m.columns()[0].values().unwrap()[60_000], 60_000.0);
        assert_eq!(m.columns()[1].labels().unwrap(), &["0", "1", "2"]);
    }

    #[test]
    fn drop_incomplete_removes_rows_and_their_labels() {
        let mut c = parse("a,b\n1,p\n,q\n3,r\n4,\n", true);
        assert_eq!(c.drop_incomplete(), 2);
        assert_eq!(c.lines().to_vec(), vec![2, 4]);
        assert_eq!(c.columns()[1].labels().unwrap(), &["p", "r"]);
        assert_eq!(c.columns()[0].values().unwrap(), &[1.0, 3.0]);
        let d = c.into_dataset(None).unwrap();
        assert_eq!(d.label(1, 1), "r");
    }

    #[test]
    fn the_input_limit_stops_endless_and_oversized_input() {
        let t = text(1_000, "\n");
        let e = CodedCsv::from_reader(
            "big.csv",
            Path::new("big.csv"),
            t.as_bytes(),
            1000,
            ReadOptions::default(),
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("big.csv") && e.contains("BNLAB_MAX_INPUT"),
            "{e}"
        );
        let ok = CodedCsv::from_reader(
            "big.csv",
            Path::new("big.csv"),
            t.as_bytes(),
            t.len() as u64,
            ReadOptions::default(),
        );
        assert_eq!(ok.unwrap().rows(), 1_000);
        // An endless input without line breaks (as /dev/zero) ends at the limit.
        let zeros = std::io::repeat(0).take(u64::MAX);
        let e = CodedCsv::from_reader(
            "zero",
            Path::new("/dev/zero"),
            zeros,
            4 << 20,
            ReadOptions::default(),
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("/dev/zero") && e.contains("BNLAB_MAX_INPUT"),
            "{e}"
        );
        // Endless rows after a header end at the limit too.
        let rows = b"A,B\n"
            .iter()
            .copied()
            .chain(std::iter::repeat(b"x,y\n".iter().copied()).flatten());
        let rows = std::io::Cursor::new(rows.take(30 << 20).collect::<Vec<u8>>());
        let e = CodedCsv::from_reader(
            "rows",
            Path::new("rows"),
            rows,
            20 << 20,
            ReadOptions::default(),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("BNLAB_MAX_INPUT"), "{e}");
    }
}
