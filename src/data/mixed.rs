//! Mixed (numeric + label) CSV tables.
//!
//! A column whose every cell parses as a number is *numeric*; any other column holds
//! *labels* (ARCHITECTURE.md, "File formats"). Numeric columns named `stem.k` (`k` a non-negative integer, e.g.
//! `zern.0` … `zern.120`) are grouped into one continuous node `stem`, ordered by `k`; every
//! other column is a node of its own. Node specs (see [`crate::prep`]) may regroup columns.
//!
//! Missing values are not supported: an empty cell, `NaN` or an infinity is an error naming
//! the file, line and column. A constant numeric column is accepted with a warning (it carries
//! no information and makes covariances singular), returned in [`MixedTable::warnings`].
//!
//! The table is read by [`CodedCsv`]: no string per cell. Every column keeps its distinct
//! cell texts once (a label table) and a code per row, so that any column, numeric or not,
//! can be a discrete node whose states are its texts; a numeric column also keeps its
//! numbers. A column with more than [`MAX_LABELS`] distinct texts keeps only its numbers (it
//! could not be a discrete node anyway).

use ndarray::Array2;

use crate::data::coded::{compact, CodeVec, CodedCsv, Lines, ReadOptions, MAX_LABELS};
use crate::data::csv::RawCsv;
use crate::error::Location;
use crate::{Error, Result};

/// What a column holds.
#[derive(Debug, Clone, PartialEq)]
pub enum ColumnData {
    /// Every cell is a finite number.
    Numeric(Vec<f64>),
    /// At least one cell is not a number: the cells are state labels (see
    /// [`MixedTable::labels`]).
    Labels,
}

/// One named column of a [`MixedTable`].
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    /// The header name.
    pub name: String,
    /// The cells.
    pub data: ColumnData,
}

impl Column {
    /// Whether the column is numeric.
    pub fn is_numeric(&self) -> bool {
        matches!(self.data, ColumnData::Numeric(_))
    }
}

/// A node suggested by the column names alone: a label column, a lone numeric column, or a
/// group of numeric `stem.k` columns.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ColumnGroup {
    /// The node name (the stem for a group, else the column name).
    pub name: String,
    /// Column indices, ordered by `k` for a group.
    pub columns: Vec<usize>,
    /// Whether the columns are numeric.
    pub numeric: bool,
}

/// A column's distinct cell texts (sorted as [`crate::data::csv::sort_labels`] sorts) and a
/// code per row.
#[derive(Debug, Clone, PartialEq)]
struct TextColumn {
    labels: Vec<String>,
    codes: CodeVec,
}

/// A table of numeric and label columns read from a CSV file.
#[derive(Debug, Clone, PartialEq)]
pub struct MixedTable {
    file: String,
    columns: Vec<Column>,
    /// Cell texts of every column, as written in the file (trimmed); `None` for a column
    /// with more than [`MAX_LABELS`] distinct texts.
    texts: Vec<Option<TextColumn>>,
    /// Line and text of each column's first cell that is not a number.
    first_non_number: Vec<Option<(usize, String)>>,
    lines: Lines,
    rows: usize,
    /// Warnings found while reading (constant columns); the library never prints them.
    pub warnings: Vec<String>,
}

/// Splits `stem.k` into (`stem`, k) when `k` is a non-negative integer and `stem` is non-empty.
pub fn split_stem(name: &str) -> Option<(&str, usize)> {
    let (stem, k) = name.rsplit_once('.')?;
    if stem.is_empty() || k.is_empty() || !k.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    Some((stem, k.parse().ok()?))
}

impl MixedTable {
    /// Reads a CSV file as a mixed table (streamed into codes, bounded by
    /// [`crate::io_util::input_limit`]).
    pub fn read(path: impl AsRef<std::path::Path>) -> Result<MixedTable> {
        Self::from_coded(CodedCsv::read(path, ReadOptions { numbers: true })?)
    }

    /// Classifies the columns of raw CSV cells. Fails on empty cells, `NaN` and infinities
    /// (naming file, line and column) and on a file without data rows.
    pub fn from_raw(raw: &RawCsv) -> Result<MixedTable> {
        Self::from_coded(CodedCsv::from_raw(raw, ReadOptions { numbers: true })?)
    }

    /// Like [`MixedTable::from_raw`], but empty cells are allowed (new rows to predict, whose
    /// empty cells are missing evidence): a column is numeric when every non-empty cell is a
    /// finite number, and its empty cells hold NaN; see [`MixedTable::is_missing`]. A file
    /// without data rows is an error as well.
    pub fn from_raw_allowing_missing(raw: &RawCsv) -> Result<MixedTable> {
        Self::from_coded_with(
            CodedCsv::from_raw(raw, ReadOptions { numbers: true })?,
            true,
        )
    }

    /// Reads a CSV file as a mixed table whose empty cells are kept (as
    /// [`MixedTable::from_raw_allowing_missing`]; training data under `--missing em`,
    /// prepared with [`crate::prep::pipeline::PrepOptions::missing_cells`]).
    pub fn read_allowing_missing(path: impl AsRef<std::path::Path>) -> Result<MixedTable> {
        Self::from_coded_with(CodedCsv::read(path, ReadOptions { numbers: true })?, true)
    }

    /// Classifies the columns of a CSV read with [`ReadOptions::numbers`] (as
    /// [`MixedTable::from_raw`] does).
    pub fn from_coded(coded: CodedCsv) -> Result<MixedTable> {
        Self::from_coded_with(coded, false)
    }

    /// Whether cell (`row`, `col`) is empty.
    pub fn is_missing(&self, row: usize, col: usize) -> bool {
        match (&self.texts[col], &self.columns[col].data) {
            (Some(t), _) => t.labels[t.codes.get(row)].is_empty(),
            (None, ColumnData::Numeric(v)) => v[row].is_nan(),
            (None, ColumnData::Labels) => false,
        }
    }

    fn from_coded_with(coded: CodedCsv, allow_missing: bool) -> Result<MixedTable> {
        let (file, header, cols, lines, rows) = coded.into_parts();
        if rows == 0 {
            return Err(Error::csv(
                Location::new(file, 2),
                "no data rows after the header",
            ));
        }
        let loc = |row: usize, c: usize| {
            Location::new(file.clone(), lines.get(row))
                .column(c + 1)
                .field(header[c].clone())
        };
        let mut columns = Vec::with_capacity(cols.len());
        let mut texts = Vec::with_capacity(cols.len());
        let mut firsts = Vec::with_capacity(cols.len());
        let mut warnings = Vec::new();
        for (c, col) in cols.into_iter().enumerate() {
            let empties = col.empties().to_vec();
            if let Some(&r) = empties.first() {
                if !allow_missing {
                    return Err(Error::csv(
                        loc(r, c),
                        "empty cell (missing values are not supported here; --missing drop \
                         drops such rows)",
                    ));
                }
            }
            let text = col.labels().map(|l| TextColumn {
                labels: l.to_vec(),
                codes: col.codes().clone(),
            });
            let cell = |r: usize, x: f64| match &text {
                Some(t) => t.labels[t.codes.get(r)].clone(),
                None => x.to_string(),
            };
            let data = match col.values() {
                Some(v) => {
                    let mut e = empties.iter().peekable();
                    let bad = (0..v.len()).find(|&r| {
                        while e.peek().is_some_and(|&&x| x < r) {
                            e.next();
                        }
                        !v[r].is_finite() && e.peek() != Some(&&r)
                    });
                    if let Some(r) = bad {
                        return Err(Error::csv(
                            loc(r, c),
                            format!(
                                "'{}' in a numeric column: NaN and infinities are not supported",
                                cell(r, v[r])
                            ),
                        ));
                    }
                    let mut present = v.iter().copied().enumerate().filter(|(_, x)| !x.is_nan());
                    if let Some((r0, x0)) = present.next() {
                        if present.all(|(_, x)| x == x0) {
                            warnings.push(format!(
                                "{file}: column '{}' is constant ({}): it carries no information",
                                header[c],
                                cell(r0, x0)
                            ));
                        }
                    }
                    ColumnData::Numeric(v.to_vec())
                }
                None => ColumnData::Labels,
            };
            firsts.push(col.first_non_number().cloned());
            columns.push(Column {
                name: header[c].clone(),
                data,
            });
            texts.push(text);
        }
        Ok(MixedTable {
            file,
            columns,
            texts,
            first_non_number: firsts,
            lines,
            rows,
            warnings,
        })
    }

    /// The file label used in errors.
    pub fn file(&self) -> &str {
        &self.file
    }

    /// Number of rows (samples).
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// The columns.
    pub fn columns(&self) -> &[Column] {
        &self.columns
    }

    /// Index of a column by name.
    pub fn column_index(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c.name == name)
    }

    /// The distinct cell texts of column `c` (trimmed, as written in the file), sorted
    /// numerically when all are numbers, else lexicographically. An error for a column with
    /// more than [`MAX_LABELS`] distinct texts.
    pub fn labels(&self, c: usize) -> Result<&[String]> {
        match &self.texts[c] {
            Some(t) => Ok(&t.labels),
            None => Err(Error::csv(
                self.header_location(c),
                format!(
                    "column '{}' has more than {MAX_LABELS} distinct values, too many for a \
                     discrete node",
                    self.columns[c].name
                ),
            )),
        }
    }

    /// Per-row index into [`MixedTable::labels`] of column `c` (`None` when the column
    /// keeps no labels).
    pub fn label_codes(&self, c: usize) -> Option<&CodeVec> {
        self.texts[c].as_ref().map(|t| &t.codes)
    }

    /// The text of cell (`row`, `c`), when the column keeps its labels.
    pub fn cell(&self, row: usize, c: usize) -> Option<&str> {
        self.texts[c]
            .as_ref()
            .map(|t| t.labels[t.codes.get(row)].as_str())
    }

    /// 1-based file line of each row.
    pub fn lines(&self) -> Vec<usize> {
        self.lines.to_vec()
    }

    /// Location of a cell for error messages.
    pub fn cell_location(&self, row: usize, col: usize) -> Location {
        Location::new(self.file.clone(), self.lines.get(row))
            .column(col + 1)
            .field(self.columns[col].name.clone())
    }

    /// Location of a column's header cell.
    pub fn header_location(&self, col: usize) -> Location {
        Location::new(self.file.clone(), 1)
            .column(col + 1)
            .field(self.columns[col].name.clone())
    }

    /// The nodes implied by column names alone, in order of first appearance: numeric
    /// `stem.k` columns form a group `stem` (ordered by `k`), unless `stem` is also the name of
    /// a column; every other column is its own node.
    pub fn default_groups(&self) -> Vec<ColumnGroup> {
        let mut groups: Vec<ColumnGroup> = Vec::new();
        let mut keys: Vec<Vec<usize>> = Vec::new();
        for (c, col) in self.columns.iter().enumerate() {
            let stem = split_stem(&col.name)
                .filter(|(s, _)| col.is_numeric() && self.column_index(s).is_none());
            match stem {
                Some((s, k)) => {
                    if let Some(g) = groups.iter().position(|g| g.numeric && g.name == s) {
                        if !keys[g].is_empty() {
                            groups[g].columns.push(c);
                            keys[g].push(k);
                            continue;
                        }
                    }
                    groups.push(ColumnGroup {
                        name: s.to_string(),
                        columns: vec![c],
                        numeric: true,
                    });
                    keys.push(vec![k]);
                }
                None => {
                    groups.push(ColumnGroup {
                        name: col.name.clone(),
                        columns: vec![c],
                        numeric: col.is_numeric(),
                    });
                    keys.push(Vec::new());
                }
            }
        }
        for (g, k) in groups.iter_mut().zip(&keys) {
            if k.len() > 1 {
                let mut pairs: Vec<(usize, usize)> =
                    k.iter().copied().zip(g.columns.iter().copied()).collect();
                pairs.sort_unstable();
                g.columns = pairs.into_iter().map(|(_, c)| c).collect();
            }
        }
        groups
    }

    /// The numeric columns `cols` as an N × d matrix; a label column is an error naming its
    /// first cell that is not a number.
    pub fn block(&self, cols: &[usize]) -> Result<Array2<f64>> {
        let mut out = Array2::zeros((self.rows, cols.len()));
        for (j, &c) in cols.iter().enumerate() {
            match &self.columns[c].data {
                ColumnData::Numeric(v) => {
                    for (i, &x) in v.iter().enumerate() {
                        out[[i, j]] = x;
                    }
                }
                ColumnData::Labels => {
                    let (location, text) = match &self.texts[c] {
                        Some(t) => {
                            let bad: Vec<bool> =
                                t.labels.iter().map(|l| l.parse::<f64>().is_err()).collect();
                            let r = (0..self.rows).find(|&r| bad[t.codes.get(r)]).unwrap_or(0);
                            (self.cell_location(r, c), t.labels[t.codes.get(r)].clone())
                        }
                        None => {
                            let (line, text) = self.first_non_number[c].clone().unwrap_or_default();
                            (
                                Location::new(self.file.clone(), line)
                                    .column(c + 1)
                                    .field(self.columns[c].name.clone()),
                                text,
                            )
                        }
                    };
                    return Err(Error::csv(
                        location,
                        format!("'{text}' is not a number in a column used as continuous"),
                    ));
                }
            }
        }
        Ok(out)
    }

    /// A new table with the given rows (in that order; repeats allowed), e.g. a train split.
    /// Labels that none of the rows hold leave the label tables.
    pub fn take_rows(&self, rows: &[usize]) -> MixedTable {
        let columns = self
            .columns
            .iter()
            .map(|c| Column {
                name: c.name.clone(),
                data: match &c.data {
                    ColumnData::Numeric(v) => {
                        ColumnData::Numeric(rows.iter().map(|&r| v[r]).collect())
                    }
                    ColumnData::Labels => ColumnData::Labels,
                },
            })
            .collect();
        let texts = self
            .texts
            .iter()
            .map(|t| {
                t.as_ref().map(|t| {
                    let mut codes = t.codes.take(rows);
                    let labels = compact(t.labels.clone(), &mut codes);
                    TextColumn { labels, codes }
                })
            })
            .collect();
        MixedTable {
            file: self.file.clone(),
            columns,
            texts,
            first_non_number: self.first_non_number.clone(),
            lines: self.lines.take(rows),
            rows: rows.len(),
            warnings: self.warnings.clone(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(text: &str) -> Result<MixedTable> {
        MixedTable::from_raw(&RawCsv::parse("m.csv", text.as_bytes())?)
    }

    #[test]
    fn classifies_and_groups_columns() {
        let t = table("task,z.1,z.0,z.10,x,z.2\na,1,2,3,4,5\nb,6,7,8,9,10\n").unwrap();
        assert!(!t.columns()[0].is_numeric());
        assert!(t.columns()[1].is_numeric());
        let g = t.default_groups();
        assert_eq!(g.len(), 3);
        assert_eq!(g[0].name, "task");
        assert_eq!(g[1].name, "z");
        // ordered by k: z.0 (col 2), z.1 (col 1), z.2 (col 5), z.10 (col 3)
        assert_eq!(g[1].columns, vec![2, 1, 5, 3]);
        assert_eq!(g[2].name, "x");
        let b = t.block(&g[1].columns).unwrap();
        assert_eq!(b.row(1).to_vec(), vec![7.0, 6.0, 10.0, 8.0]);
        assert!(t.warnings.is_empty());
    }

    #[test]
    fn mixed_column_is_labels() {
        let t = table("a\n1\nx\n").unwrap();
        assert!(!t.columns()[0].is_numeric());
        let e = t.block(&[0]).unwrap_err().to_string();
        assert!(e.starts_with("m.csv:3:1: a:"), "{e}");
    }

    #[test]
    fn nan_and_empty_cells_name_line_and_column() {
        let e = table("a,b\n1,2\n3,NaN\n").unwrap_err().to_string();
        assert!(e.starts_with("m.csv:3:2: b:"), "{e}");
        let e = table("a,b\n1,2\n3,inf\n").unwrap_err().to_string();
        assert!(e.starts_with("m.csv:3:2: b:"), "{e}");
        let e = table("a,b\n1,2\n,4\n").unwrap_err().to_string();
        assert!(e.starts_with("m.csv:3:1: a:") && e.contains("empty"), "{e}");
    }

    #[test]
    fn constant_column_warns() {
        let t = table("a,b\n1,2\n1,3\n").unwrap();
        assert_eq!(t.warnings.len(), 1);
        assert!(t.warnings[0].contains("'a'"), "{}", t.warnings[0]);
    }

    #[test]
    fn stem_needs_integer_suffix() {
        assert_eq!(split_stem("zern.12"), Some(("zern", 12)));
        assert_eq!(split_stem("a.b.3"), Some(("a.b", 3)));
        assert_eq!(split_stem("x.y"), None);
        assert_eq!(split_stem(".3"), None);
        assert_eq!(split_stem("x.-1"), None);
    }
}
