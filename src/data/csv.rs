//! Discrete CSV in and out.
//!
//! A header row names the nodes; every other row is one sample of state labels. Without a
//! network a node's states are its sorted distinct labels (numeric labels sort numerically);
//! with a network, labels map to the declared states by name and a header or label the
//! network does not declare is an error naming file, line and column.

use std::io::Write;
use std::path::Path;

use crate::data::coded::{CodedCsv, ReadOptions};
use crate::data::dataset::Dataset;
pub use crate::data::raw::{sort_labels, RawCsv};
use crate::data::DeclaredStates;
use crate::{Error, Result};

/// Builds a discrete data set from raw cells. With a network, columns must be network
/// variables and labels declared states; without one, states are the sorted distinct labels.
pub fn discrete_from_raw(raw: &RawCsv, network: Option<&dyn DeclaredStates>) -> Result<Dataset> {
    CodedCsv::from_raw(raw, ReadOptions::default())?.into_dataset(network)
}

/// A column with more distinct labels than this, all numbers, looks continuous.
pub const CONTINUOUS_LABELS: usize = 100;

/// Warnings for columns that look continuous: more than [`CONTINUOUS_LABELS`] distinct labels,
/// all numbers. Learning on them treats every value as its own state, which is rarely meant.
pub fn continuous_warnings(data: &Dataset) -> Vec<String> {
    (0..data.n())
        .filter(|&v| {
            let s = data.states(v);
            s.len() > CONTINUOUS_LABELS && s.iter().all(|l| l.parse::<f64>().is_ok())
        })
        .map(|v| {
            format!(
                "column '{}' has {} distinct numeric labels: it looks continuous, and each value \
                 becomes a state of its own; discretize it first (bnlab discretize --data FILE \
                 --spec SPEC.ron --output OUT.csv)",
                data.name(v),
                data.cardinality(v)
            )
        })
        .collect()
}

/// Reads a discrete CSV file (see the module docs), streamed straight into codes
/// ([`CodedCsv`]).
pub fn read_discrete(
    path: impl AsRef<Path>,
    network: Option<&dyn DeclaredStates>,
) -> Result<Dataset> {
    CodedCsv::read(path, ReadOptions::default())?.into_dataset(network)
}

/// Writes rows of state indices as a CSV of labels, one row at a time (constant memory).
pub struct CsvLabelWriter<W: Write> {
    w: std::io::BufWriter<W>,
    labels: Vec<Vec<String>>,
    line: String,
}

impl<W: Write> CsvLabelWriter<W> {
    /// Writes the header (quoted where needed) and prepares the quoted labels.
    pub fn new(out: W, names: &[String], states: &[Vec<String>]) -> Result<Self> {
        let mut w = std::io::BufWriter::with_capacity(1 << 16, out);
        let header: Vec<String> = names.iter().map(|s| quote(s)).collect();
        writeln!(w, "{}", header.join(",")).map_err(out_err)?;
        let labels = states
            .iter()
            .map(|s| s.iter().map(|l| quote(l)).collect())
            .collect();
        Ok(CsvLabelWriter {
            w,
            labels,
            line: String::new(),
        })
    }

    /// Writes one row: `row[v]` is node v's state index.
    pub fn write_row(&mut self, row: &[usize]) -> Result<()> {
        self.line.clear();
        for (v, &code) in row.iter().enumerate() {
            if v > 0 {
                self.line.push(',');
            }
            self.line.push_str(&self.labels[v][code]);
        }
        self.line.push('\n');
        self.w.write_all(self.line.as_bytes()).map_err(out_err)
    }

    /// Flushes the output.
    pub fn finish(mut self) -> Result<()> {
        self.w.flush().map_err(out_err)
    }
}

fn out_err(e: std::io::Error) -> Error {
    Error::io("<output>", e)
}

/// Writes a data set as CSV of state labels.
pub fn write_discrete(data: &Dataset, out: impl Write) -> Result<()> {
    let n = data.n();
    let states: Vec<Vec<String>> = (0..n).map(|v| data.states(v).to_vec()).collect();
    let mut w = CsvLabelWriter::new(out, data.names(), &states)?;
    let mut row = vec![0usize; n];
    for r in 0..data.rows() {
        for (v, x) in row.iter_mut().enumerate() {
            *x = data.codes(v).get(r);
        }
        w.write_row(&row)?;
    }
    w.finish()
}

/// Writes a data set to a file atomically (temp file in the same folder, then rename). A
/// data set with Gaussian nodes is written by [`write_mixed`].
pub fn write_discrete_file(data: &Dataset, path: impl AsRef<Path>) -> Result<()> {
    if data.has_gaussian() {
        return crate::io_util::write_atomic(path.as_ref(), |f| write_mixed(data, f));
    }
    crate::io_util::write_atomic(path.as_ref(), |f| write_discrete(data, f))
}

/// The CSV column names of node `v`: its name, or `name.0 … name.{d-1}` for a Gaussian node
/// of `d ≥ 2` dimensions (the `stem.k` groups the mixed reader joins into one node).
pub fn node_columns(data: &Dataset, v: usize) -> Vec<String> {
    match data.gaussian(v) {
        Some(cols) if cols.len() > 1 => (0..cols.len())
            .map(|k| format!("{}.{k}", data.name(v)))
            .collect(),
        _ => vec![data.name(v).to_string()],
    }
}

/// Writes a data set with Gaussian nodes as a mixed CSV: state labels for discrete nodes,
/// numbers (shortest round-trip form) for the dimensions of Gaussian nodes
/// ([`node_columns`]).
pub fn write_mixed(data: &Dataset, out: impl Write) -> Result<()> {
    let mut w = std::io::BufWriter::new(out);
    let io = |e: std::io::Error| Error::io("CSV output", e);
    let header: Vec<String> = (0..data.n())
        .flat_map(|v| node_columns(data, v))
        .map(|c| quote(&c))
        .collect();
    writeln!(w, "{}", header.join(",")).map_err(io)?;
    let labels: Vec<Vec<String>> = (0..data.n())
        .map(|v| data.states(v).iter().map(|s| quote(s)).collect())
        .collect();
    let mut line = String::new();
    for r in 0..data.rows() {
        line.clear();
        for v in 0..data.n() {
            match data.gaussian(v) {
                Some(cols) => {
                    for c in cols {
                        if !line.is_empty() {
                            line.push(',');
                        }
                        line.push_str(&c[r].to_string());
                    }
                }
                None => {
                    if !line.is_empty() {
                        line.push(',');
                    }
                    line.push_str(&labels[v][data.codes(v).get(r)]);
                }
            }
        }
        line.push('\n');
        w.write_all(line.as_bytes()).map_err(io)?;
    }
    w.flush().map_err(io)
}

fn quote(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) || s.trim() != s {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn states_are_sorted_distinct_labels() {
        let raw = RawCsv::parse("t.csv", "A,B\nz,10\ny,2\nz,2\n".as_bytes()).unwrap();
        let d = discrete_from_raw(&raw, None).unwrap();
        assert_eq!(d.states(0), &["y".to_string(), "z".to_string()]);
        assert_eq!(d.states(1), &["2".to_string(), "10".to_string()]);
        assert_eq!(d.codes(1).get(0), 1);
    }

    #[test]
    fn ragged_row_names_line() {
        let e = RawCsv::parse("t.csv", "A,B\nx,y\nx\n".as_bytes()).unwrap_err();
        assert!(e.to_string().starts_with("t.csv:3"), "{e}");
    }

    #[test]
    fn bom_is_skipped() {
        let raw = RawCsv::parse("t.csv", "\u{feff}A,B\nx,y\n".as_bytes()).unwrap();
        assert_eq!(raw.header, vec!["A", "B"]);
    }

    #[test]
    fn round_trip_through_csv() {
        let raw = RawCsv::parse("t.csv", "A,B\nx,\"p,q\"\ny,r\n".as_bytes()).unwrap();
        let d = discrete_from_raw(&raw, None).unwrap();
        let mut out = Vec::new();
        write_discrete(&d, &mut out).unwrap();
        let raw2 = RawCsv::parse("u.csv", &out[..]).unwrap();
        let d2 = discrete_from_raw(&raw2, None).unwrap();
        assert_eq!(d, d2);
    }

    #[test]
    fn header_without_rows_is_an_error_with_or_without_a_network() {
        let raw = RawCsv::parse("h.csv", "A\n".as_bytes()).unwrap();
        let net = crate::data::declared::tests::Declared::new("n", &[("A", &["x", "y"])]);
        for n in [None, Some(&net as &dyn DeclaredStates)] {
            let e = discrete_from_raw(&raw, n).unwrap_err().to_string();
            assert_eq!(e, "h.csv:2: no data rows after the header");
        }
    }

    #[test]
    fn many_numeric_labels_look_continuous() {
        let mut text = String::from("x,c\n");
        for i in 0..=CONTINUOUS_LABELS {
            text.push_str(&format!("{}.5,s{i}\n", i));
        }
        let d = discrete_from_raw(&RawCsv::parse("t.csv", text.as_bytes()).unwrap(), None).unwrap();
        let w = continuous_warnings(&d);
        assert_eq!(w.len(), 1, "{w:?}");
        assert!(
            w[0].contains("'x' has 101 distinct numeric labels") && w[0].contains("discretize")
        );
    }
}
