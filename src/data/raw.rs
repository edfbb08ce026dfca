//! The raw cells of a small CSV text (a `String` per cell) and the label order every
//! reader uses.

use std::io::Read;
use std::path::Path;

use crate::error::Location;
use crate::{Error, Result};

/// The raw cells of a CSV file: header and rows of trimmed strings, with the file label.
///
/// This holds a `String` per cell and is meant for small texts (tests, text in memory); data
/// files are read by [`crate::data::coded::CodedCsv`], straight into codes.
#[derive(Debug, Clone)]
pub struct RawCsv {
    /// The file label used in errors.
    pub file: String,
    /// Column names.
    pub header: Vec<String>,
    /// Rows of cells; `rows[i]` is on line `lines[i]` of the file.
    pub rows: Vec<Vec<String>>,
    /// 1-based file line of each row.
    pub lines: Vec<usize>,
}

impl RawCsv {
    /// Reads a CSV file (bounded by [`crate::io_util::input_limit`]).
    pub fn read(path: impl AsRef<Path>) -> Result<RawCsv> {
        let path = path.as_ref();
        let bytes = crate::io_util::read_bytes(path)?;
        Self::parse(&path.display().to_string(), &bytes[..])
    }

    /// Parses CSV bytes; `file` labels errors. A UTF-8 byte-order mark is skipped.
    pub fn parse(file: &str, input: impl Read) -> Result<RawCsv> {
        let mut rdr = csv::ReaderBuilder::new()
            .has_headers(true)
            .trim(csv::Trim::All)
            .flexible(false)
            .from_reader(input);
        let csv_err = |e: csv::Error| -> Error {
            let line = e.position().map_or(0, |p| p.line() as usize);
            let message = match e.kind() {
                csv::ErrorKind::UnequalLengths {
                    expected_len, len, ..
                } => format!("row has {len} fields, the header has {expected_len}"),
                csv::ErrorKind::Utf8 { err, .. } => {
                    format!(
                        "not UTF-8 text (field {}): is this a CSV file?",
                        err.field() + 1
                    )
                }
                _ => e.to_string(),
            };
            Error::csv(Location::new(file, line), message)
        };
        let header: Vec<String> = rdr
            .headers()
            .map_err(csv_err)?
            .iter()
            .map(|h| h.trim_start_matches('\u{feff}').to_string())
            .collect();
        if header.is_empty() || (header.len() == 1 && header[0].is_empty()) {
            return Err(Error::csv(
                Location::new(file, 1),
                "empty file: expected a header row naming the nodes",
            ));
        }
        for (c, h) in header.iter().enumerate() {
            if h.is_empty() {
                return Err(Error::csv(
                    Location::new(file, 1).column(c + 1),
                    "empty column name in the header",
                ));
            }
            if header[..c].contains(h) {
                return Err(Error::csv(
                    Location::new(file, 1).column(c + 1).field(h.clone()),
                    "column name appears twice in the header",
                ));
            }
        }
        let mut rows = Vec::new();
        let mut lines = Vec::new();
        for rec in rdr.records() {
            let rec = rec.map_err(csv_err)?;
            let line = rec.position().map_or(0, |p| p.line() as usize);
            rows.push(rec.iter().map(str::to_string).collect());
            lines.push(line);
        }
        Ok(RawCsv {
            file: file.to_string(),
            header,
            rows,
            lines,
        })
    }

    /// Listwise deletion: removes every row with an empty cell (in any column) and returns
    /// how many were removed.
    pub fn drop_incomplete(&mut self) -> usize {
        let before = self.rows.len();
        let keep: Vec<bool> = self
            .rows
            .iter()
            .map(|r| r.iter().all(|c| !c.is_empty()))
            .collect();
        let mut k = keep.iter();
        self.rows.retain(|_| *k.next().unwrap_or(&true));
        let mut k = keep.iter();
        self.lines.retain(|_| *k.next().unwrap_or(&true));
        before - self.rows.len()
    }

    /// Location of a cell (row index into `rows`, column index) for error messages.
    pub fn cell_location(&self, row: usize, col: usize) -> Location {
        Location::new(self.file.clone(), self.lines[row])
            .column(col + 1)
            .field(self.header[col].clone())
    }
}

/// Sorts labels: numerically when all parse as numbers, else lexicographically.
pub fn sort_labels(labels: &mut [String]) {
    let nums: Option<Vec<f64>> = labels.iter().map(|l| l.parse::<f64>().ok()).collect();
    if nums.is_some() {
        labels.sort_by(|a, b| {
            #[expect(
                clippy::unwrap_used,
                reason = "`nums` is Some only when every label parsed as a number just above"
            )]
            let (x, y) = (a.parse::<f64>().unwrap(), b.parse::<f64>().unwrap());
            x.total_cmp(&y).then_with(|| a.cmp(b))
        });
    } else {
        labels.sort();
    }
}
