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

use ndarray::Array2;

use crate::data::csv::RawCsv;
use crate::error::Location;
use crate::{Error, Result};

/// What a column holds.
#[derive(Debug, Clone, PartialEq)]
pub enum ColumnData {
    /// Every cell is a finite number.
    Numeric(Vec<f64>),
    /// At least one cell is not a number: the cells are state labels.
    Labels(Vec<String>),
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

/// A table of numeric and label columns read from a CSV file.
#[derive(Debug, Clone, PartialEq)]
pub struct MixedTable {
    file: String,
    columns: Vec<Column>,
    /// Labels as written in the file, kept for every column (a numeric column may still be
    /// declared a discrete node, whose states are then its cell texts).
    cells: Vec<Vec<String>>,
    lines: Vec<usize>,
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
    /// Reads a CSV file as a mixed table.
    pub fn read(path: impl AsRef<std::path::Path>) -> Result<MixedTable> {
        Self::from_raw(&RawCsv::read(path)?)
    }

    /// Classifies the columns of raw CSV cells. Fails on empty cells, `NaN` and infinities
    /// (naming file, line and column) and on a file without data rows.
    pub fn from_raw(raw: &RawCsv) -> Result<MixedTable> {
        Self::from_raw_with(raw, false)
    }

    /// Like [`MixedTable::from_raw`], but empty cells are allowed (new rows to predict, whose
    /// empty cells are missing evidence): a column is numeric when every non-empty cell is a
    /// finite number, and its empty cells hold NaN; see [`MixedTable::is_missing`]. A file
    /// without data rows is an error as well.
    pub fn from_raw_allowing_missing(raw: &RawCsv) -> Result<MixedTable> {
        Self::from_raw_with(raw, true)
    }

    /// Whether cell (`row`, `col`) is empty.
    pub fn is_missing(&self, row: usize, col: usize) -> bool {
        self.cells[col][row].is_empty()
    }

    fn from_raw_with(raw: &RawCsv, allow_missing: bool) -> Result<MixedTable> {
        if raw.rows.is_empty() {
            return Err(Error::parse(
                Location::new(raw.file.clone(), 2),
                "no data rows after the header",
            ));
        }
        let ncol = raw.header.len();
        let mut columns = Vec::with_capacity(ncol);
        let mut cells = Vec::with_capacity(ncol);
        let mut warnings = Vec::new();
        for c in 0..ncol {
            let col: Vec<String> = raw.rows.iter().map(|r| r[c].clone()).collect();
            if let Some(r) = col.iter().position(String::is_empty) {
                if !allow_missing {
                    return Err(Error::parse(
                        raw.cell_location(r, c),
                        "empty cell (missing values are not supported here; --missing drop \
                         drops such rows)",
                    ));
                }
            }
            let nums: Option<Vec<f64>> = col
                .iter()
                .map(|s| {
                    if s.is_empty() {
                        Some(f64::NAN)
                    } else {
                        s.parse::<f64>().ok()
                    }
                })
                .collect();
            let data = match nums {
                Some(v) => {
                    if let Some(r) = v
                        .iter()
                        .zip(&col)
                        .position(|(x, s)| !x.is_finite() && !s.is_empty())
                    {
                        return Err(Error::parse(
                            raw.cell_location(r, c),
                            format!(
                                "'{}' in a numeric column: NaN and infinities are not supported",
                                col[r]
                            ),
                        ));
                    }
                    let present: Vec<f64> = v.iter().copied().filter(|x| !x.is_nan()).collect();
                    if !present.is_empty() && present.iter().all(|&x| x == present[0]) {
                        warnings.push(format!(
                            "{}: column '{}' is constant ({}): it carries no information",
                            raw.file, raw.header[c], col[0]
                        ));
                    }
                    ColumnData::Numeric(v)
                }
                None => ColumnData::Labels(col.clone()),
            };
            columns.push(Column {
                name: raw.header[c].clone(),
                data,
            });
            cells.push(col);
        }
        Ok(MixedTable {
            file: raw.file.clone(),
            columns,
            cells,
            lines: raw.lines.clone(),
            rows: raw.rows.len(),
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

    /// The cell texts of column `c`, as written in the file (trimmed).
    pub fn cells(&self, c: usize) -> &[String] {
        &self.cells[c]
    }

    /// 1-based file line of each row.
    pub fn lines(&self) -> &[usize] {
        &self.lines
    }

    /// Location of a cell for error messages.
    pub fn cell_location(&self, row: usize, col: usize) -> Location {
        Location::new(self.file.clone(), self.lines.get(row).copied().unwrap_or(0))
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

    /// The numeric columns `cols` as an N × d matrix; a label column is an error.
    pub fn block(&self, cols: &[usize]) -> Result<Array2<f64>> {
        let mut out = Array2::zeros((self.rows, cols.len()));
        for (j, &c) in cols.iter().enumerate() {
            match &self.columns[c].data {
                ColumnData::Numeric(v) => {
                    for (i, &x) in v.iter().enumerate() {
                        out[[i, j]] = x;
                    }
                }
                ColumnData::Labels(l) => {
                    let r = l
                        .iter()
                        .position(|s| s.parse::<f64>().is_err())
                        .unwrap_or(0);
                    return Err(Error::parse(
                        self.cell_location(r, c),
                        format!("'{}' is not a number in a column used as continuous", l[r]),
                    ));
                }
            }
        }
        Ok(out)
    }

    /// A new table with the given rows (in that order; repeats allowed), e.g. a train split.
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
                    ColumnData::Labels(v) => {
                        ColumnData::Labels(rows.iter().map(|&r| v[r].clone()).collect())
                    }
                },
            })
            .collect();
        MixedTable {
            file: self.file.clone(),
            columns,
            cells: self
                .cells
                .iter()
                .map(|v| rows.iter().map(|&r| v[r].clone()).collect())
                .collect(),
            lines: rows.iter().map(|&r| self.lines[r]).collect(),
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
