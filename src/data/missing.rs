//! What to do with missing (empty) cells in training data.
//!
//! - [`Missing::Error`]: an empty cell is an error (the default);
//! - [`Missing::Drop`]: listwise deletion, every row with an empty cell is dropped before
//!   anything is fitted, and the number of dropped rows is reported;
//! - [`Missing::Em`]: the partial rows are kept as an [`Incomplete`] data set (codes plus the
//!   missing cells of every node), for EM ([`crate::infer::em`]) and structural EM
//!   ([`crate::learn::structural_em`]). Readers that cannot keep missing cells refuse it.

use serde::{Deserialize, Serialize};

use crate::data::coded::{CodedCsv, ReadOptions};
use crate::data::csv::RawCsv;
use crate::data::dataset::Dataset;
use crate::data::mixed::MixedTable;
use crate::{Error, Result};

/// The policy for empty cells in training data.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Missing {
    /// An empty cell is an error naming file, line and column (the default).
    #[default]
    Error,
    /// Rows with an empty cell in any column are dropped (listwise deletion).
    Drop,
    /// Empty cells are kept as missing values: parameters by EM, structures by structural
    /// EM (issue 32 §1). Only the commands that run EM accept it.
    Em,
}

impl Missing {
    /// Parses the CLI value: `error`, `drop` or `em`.
    pub fn parse(s: &str) -> Result<Missing> {
        match s {
            "error" => Ok(Missing::Error),
            "drop" => Ok(Missing::Drop),
            "em" => Ok(Missing::Em),
            _ => Err(Error::param(
                "",
                "--missing",
                format!("'{s}'"),
                "'error', 'drop' or 'em'",
            )),
        }
    }

    /// The error of a reader (or command) that cannot keep missing cells for EM.
    pub fn em_refused(what: &str) -> Error {
        Error::bad_param(format!(
            "--missing em is not supported {what}: EM runs in `fit` (EM for the CPTs), \
             `learn` and `ensemble` (structural EM, also as shards: --shard, `bnlab slurm`) and \
             sessions (`missing: Em`), on a discrete CSV or with --spec; use --missing drop here"
        ))
    }

    /// The word [`Missing::parse`] reads back as this policy.
    pub fn name(self) -> &'static str {
        match self {
            Missing::Error => "error",
            Missing::Drop => "drop",
            Missing::Em => "em",
        }
    }

    /// Whether this is the default.
    pub fn is_default(&self) -> bool {
        *self == Missing::Error
    }

    /// Applies the policy to raw cells, returning the number of dropped rows.
    pub fn apply(&self, raw: &mut RawCsv) -> Result<usize> {
        match self {
            Missing::Error => Ok(0),
            Missing::Em => Err(Self::em_refused("for this input")),
            Missing::Drop => {
                let had = raw.rows.len();
                let dropped = raw.drop_incomplete();
                Self::check_left(&raw.file, had, raw.rows.len())?;
                Ok(dropped)
            }
        }
    }

    /// Applies the policy to a coded CSV, returning the number of dropped rows.
    pub fn apply_coded(&self, csv: &mut CodedCsv) -> Result<usize> {
        match self {
            Missing::Error => Ok(0),
            Missing::Em => Err(Self::em_refused(&format!("for {}", csv.file))),
            Missing::Drop => {
                let had = csv.rows();
                let dropped = csv.drop_incomplete();
                Self::check_left(&csv.file, had, csv.rows())?;
                Ok(dropped)
            }
        }
    }

    fn check_left(file: &str, had: usize, left: usize) -> Result<()> {
        if had > 0 && left == 0 {
            return Err(Error::no_data(format!(
                "{file}: --missing drop removed all {had} rows (every row has an empty cell)"
            )));
        }
        Ok(())
    }

    /// Reads a CSV file under this policy as a mixed table, with the number of dropped rows.
    pub fn read_table(&self, path: impl AsRef<std::path::Path>) -> Result<(MixedTable, usize)> {
        let mut csv = CodedCsv::read(path, ReadOptions { numbers: true })?;
        let dropped = self.apply_coded(&mut csv)?;
        Ok((MixedTable::from_coded(csv)?, dropped))
    }

    /// Reads a discrete CSV file (see [`crate::data::csv::read_discrete`]) under this
    /// policy; the number of dropped rows is reported on `warn`.
    pub fn read_discrete(
        &self,
        path: impl AsRef<std::path::Path>,
        network: Option<&dyn crate::data::DeclaredStates>,
        warn: impl FnOnce(String),
    ) -> Result<crate::data::Dataset> {
        let path = path.as_ref();
        let mut csv = CodedCsv::read(path, ReadOptions::default())?;
        let dropped = self.apply_coded(&mut csv)?;
        if let Some(m) = Self::report(&path.display().to_string(), dropped) {
            warn(m);
        }
        csv.into_dataset(network)
    }

    /// The report line for `dropped` rows of `file` (`None` when nothing was dropped).
    pub fn report(file: &str, dropped: usize) -> Option<String> {
        (dropped > 0).then(|| {
            format!("{file}: dropped {dropped} rows with missing cells (listwise deletion)")
        })
    }
}

/// What a CSV label is in [`Incomplete::from_coded`].
#[derive(Clone, Copy)]
enum Cell {
    /// The empty label: a missing cell.
    Missing,
    /// A state's index.
    State(usize),
    /// Not one of the declared states (an error at the first row holding it).
    Undeclared,
}

/// A discrete data set with missing cells: the codes (a missing cell holds code 0, never
/// read as a value) and, per node, the rows whose cell is missing. Soft nodes are allowed
/// (their weights are the observed rows' values); Gaussian nodes are not.
#[derive(Debug, Clone, PartialEq)]
pub struct Incomplete {
    data: Dataset,
    /// Per node: the rows whose cell is missing, ascending.
    missing: Vec<Vec<usize>>,
}

impl Incomplete {
    /// Checks and wraps `data` with the missing rows of every node (each list ascending,
    /// in range; one list per node). Gaussian nodes are refused.
    pub fn new(data: Dataset, mut missing: Vec<Vec<usize>>) -> Result<Incomplete> {
        if missing.len() != data.n() {
            return Err(Error::inconsistent(format!(
                "missing cells given for {} nodes, the data have {}",
                missing.len(),
                data.n()
            )));
        }
        data.refuse_gaussian("EM for missing values")?;
        for (v, rows) in missing.iter_mut().enumerate() {
            rows.sort_unstable();
            rows.dedup();
            if let Some(&r) = rows.last().filter(|&&r| r >= data.rows()) {
                return Err(Error::inconsistent(format!(
                    "missing cell of '{}' at row {r}, but the data have {} rows",
                    data.name(v),
                    data.rows()
                )));
            }
        }
        Ok(Incomplete { data, missing })
    }

    /// Wraps a prepared data set with its per-node missing flags, as a preparation of rows
    /// with empty cells gives them ([`crate::prep::pipeline::Preparation::data`] and
    /// [`crate::prep::pipeline::Preparation::missing`]): `flags[v][row]` is true when the row
    /// misses node `v`, and an empty list means no row does. A flagged cell's value in `data`
    /// (state 0, or uniform soft weights) is a placeholder that EM never reads. Gaussian
    /// nodes are refused, naming the node (EM is for discrete and discretized nodes); a
    /// row missing only some columns of a multi-column node is not missing (the preparation
    /// filled them with their conditional mean).
    pub fn from_flags(data: Dataset, flags: &[Vec<bool>]) -> Result<Incomplete> {
        if flags.len() != data.n() {
            return Err(Error::inconsistent(format!(
                "missing flags given for {} nodes, the data have {}",
                flags.len(),
                data.n()
            )));
        }
        let mut missing = Vec::with_capacity(flags.len());
        for (v, f) in flags.iter().enumerate() {
            if !f.is_empty() && f.len() != data.rows() {
                return Err(Error::inconsistent(format!(
                    "missing flags of '{}' cover {} rows, the data have {}",
                    data.name(v),
                    f.len(),
                    data.rows()
                )));
            }
            missing.push((0..f.len()).filter(|&r| f[r]).collect());
        }
        Incomplete::new(data, missing)
    }

    /// A data set without missing cells.
    pub fn complete(data: Dataset) -> Result<Incomplete> {
        let n = data.n();
        Incomplete::new(data, vec![Vec::new(); n])
    }

    /// The codes (missing cells hold code 0).
    pub fn data(&self) -> &Dataset {
        &self.data
    }

    /// The rows whose cell of node `v` is missing, ascending.
    pub fn missing(&self, v: usize) -> &[usize] {
        &self.missing[v]
    }

    /// Number of missing cells.
    pub fn missing_cells(&self) -> usize {
        self.missing.iter().map(Vec::len).sum()
    }

    /// Per row: whether it has a missing cell.
    pub fn incomplete_rows(&self) -> Vec<bool> {
        let mut out = vec![false; self.data.rows()];
        for rows in &self.missing {
            for &r in rows {
                out[r] = true;
            }
        }
        out
    }

    /// Number of rows without a missing cell.
    pub fn complete_rows(&self) -> usize {
        self.incomplete_rows().iter().filter(|&&x| !x).count()
    }

    /// Row-major mask: `mask[row * n + v]` is true when the cell is missing.
    pub fn mask(&self) -> Vec<bool> {
        let n = self.data.n();
        let mut out = vec![false; self.data.rows() * n];
        for (v, rows) in self.missing.iter().enumerate() {
            for &r in rows {
                out[r * n + v] = true;
            }
        }
        out
    }

    /// Listwise deletion: the rows without a missing cell (an error when there are none).
    pub fn drop_incomplete(&self) -> Result<Dataset> {
        let inc = self.incomplete_rows();
        let keep: Vec<usize> = (0..inc.len()).filter(|&r| !inc[r]).collect();
        if keep.is_empty() {
            return Err(Error::no_data(format!(
                "listwise deletion removed all {} rows (every row has a missing cell)",
                inc.len()
            )));
        }
        Ok(self.data.take_rows(&keep))
    }

    /// The nodes reordered to follow `names` (all must exist), as [`Dataset::aligned_to`].
    pub fn aligned_to(&self, names: &[String]) -> Result<Incomplete> {
        let idx: Vec<usize> = names
            .iter()
            .map(|n| self.data.require(n))
            .collect::<Result<_>>()?;
        Ok(Incomplete {
            data: self.data.select_nodes(&idx),
            missing: idx.iter().map(|&v| self.missing[v].clone()).collect(),
        })
    }

    /// The given nodes (indices, in that order), with their missing cells, as
    /// [`Dataset::select_nodes`].
    pub fn select_nodes(&self, nodes: &[usize]) -> Incomplete {
        Incomplete {
            data: self.data.select_nodes(nodes),
            missing: nodes.iter().map(|&v| self.missing[v].clone()).collect(),
        }
    }

    /// The given rows (repeats allowed), with their missing cells.
    pub fn take_rows(&self, rows: &[usize]) -> Incomplete {
        let mask = self.mask();
        let n = self.data.n();
        let mut missing = vec![Vec::new(); n];
        for (i, &r) in rows.iter().enumerate() {
            for (v, m) in missing.iter_mut().enumerate() {
                if mask[r * n + v] {
                    m.push(i);
                }
            }
        }
        Incomplete {
            data: self.data.take_rows(rows),
            missing,
        }
    }

    /// Reads a discrete CSV keeping its empty (or whitespace-only) cells as missing values.
    /// With a network, columns must be its variables and labels its declared states;
    /// without one, a column's states are its sorted distinct non-empty labels. Errors name
    /// file, line and column.
    pub fn read(
        path: impl AsRef<std::path::Path>,
        network: Option<&dyn crate::data::DeclaredStates>,
    ) -> Result<Incomplete> {
        let csv = CodedCsv::read(path, ReadOptions::default())?;
        Incomplete::from_coded(&csv, network)
    }

    /// [`Incomplete::read`] on an already read CSV.
    pub fn from_coded(
        csv: &CodedCsv,
        network: Option<&dyn crate::data::DeclaredStates>,
    ) -> Result<Incomplete> {
        if csv.rows() == 0 {
            return Err(Error::csv(
                crate::error::Location::new(csv.file.clone(), 2),
                "no data rows after the header",
            ));
        }
        let mut states = Vec::with_capacity(csv.header.len());
        let mut codes = Vec::with_capacity(csv.header.len());
        let mut missing = Vec::with_capacity(csv.header.len());
        for (c, col) in csv.columns().iter().enumerate() {
            let name = &csv.header[c];
            let labels = col.labels().ok_or_else(|| {
                Error::csv(
                    crate::error::Location::new(csv.file.clone(), 1)
                        .column(c + 1)
                        .field(name.clone()),
                    "too many distinct labels for a discrete column",
                )
            })?;
            let st: Vec<String> = match network {
                Some(net) => net
                    .declared_states(name)
                    .ok_or_else(|| {
                        Error::csv(
                            crate::error::Location::new(csv.file.clone(), 1)
                                .column(c + 1)
                                .field(name.clone()),
                            format!(
                                "column '{name}' is not a variable of network '{}'",
                                net.source_name()
                            ),
                        )
                    })?
                    .to_vec(),
                None => {
                    let mut s: Vec<String> =
                        labels.iter().filter(|l| !l.is_empty()).cloned().collect();
                    crate::data::raw::sort_labels(&mut s);
                    s
                }
            };
            if st.is_empty() {
                return Err(Error::csv(
                    crate::error::Location::new(csv.file.clone(), 1)
                        .column(c + 1)
                        .field(name.clone()),
                    format!("column '{name}' has no observed value (every cell is empty)"),
                ));
            }
            let lookup: std::collections::HashMap<&str, usize> = st
                .iter()
                .enumerate()
                .map(|(i, s)| (s.as_str(), i))
                .collect();
            // Per label: its state, missing for the empty label, or not a declared state.
            let map: Vec<Cell> = labels
                .iter()
                .map(|l| match lookup.get(l.as_str()) {
                    _ if l.is_empty() => Cell::Missing,
                    Some(&s) => Cell::State(s),
                    None => Cell::Undeclared,
                })
                .collect();
            let cv = col.codes();
            let mut idx = Vec::with_capacity(csv.rows());
            let mut miss = Vec::new();
            for r in 0..csv.rows() {
                match map[cv.get(r)] {
                    Cell::State(s) => idx.push(s),
                    Cell::Missing => {
                        idx.push(0);
                        miss.push(r);
                    }
                    Cell::Undeclared => {
                        // The first row holding it, at its line in the file (CRLF or LF).
                        return Err(Error::csv(
                            crate::error::Location::new(csv.file.clone(), csv.lines().get(r))
                                .column(c + 1)
                                .field(name.clone()),
                            format!(
                                "label '{}' is not a declared state (states: {})",
                                labels[cv.get(r)],
                                st.join(", ")
                            ),
                        ));
                    }
                }
            }
            codes.push(crate::data::Codes::from_indices(&idx, st.len()));
            states.push(st);
            missing.push(miss);
        }
        let data = Dataset::from_codes(csv.header.clone(), states, codes)?;
        Incomplete::new(data, missing)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn drop_removes_incomplete_rows_and_keeps_lines() {
        let mut raw = RawCsv::parse("m.csv", "a,b\n1,2\n,4\n5,6\n7,\n".as_bytes()).unwrap();
        assert_eq!(Missing::Error.apply(&mut raw.clone()).unwrap(), 0);
        assert_eq!(Missing::Drop.apply(&mut raw).unwrap(), 2);
        assert_eq!(raw.rows, vec![vec!["1", "2"], vec!["5", "6"]]);
        assert_eq!(raw.lines, vec![2, 4]);
        let mut raw = RawCsv::parse("m.csv", "a,b\n,2\n".as_bytes()).unwrap();
        let err = Missing::Drop.apply(&mut raw).unwrap_err();
        assert_eq!(err.kind(), crate::ErrorKind::NoData, "{err}");
        let e = err.to_string();
        assert!(e.contains("removed all 1 rows"), "{e}");
        assert!(Missing::parse("keep").is_err());
    }
}

#[cfg(test)]
mod incomplete_tests {
    use super::*;

    #[test]
    fn empty_cells_become_missing_cells_with_the_observed_states() {
        let csv = CodedCsv::parse(
            "m.csv",
            "a,b\n10,x\n,y\n9,  \n10,x\n".as_bytes(),
            ReadOptions::default(),
        )
        .unwrap();
        let inc = Incomplete::from_coded(&csv, None).unwrap();
        // Numeric labels sort as numbers once the empty label is gone.
        assert_eq!(inc.data().states(0), ["9", "10"]);
        assert_eq!(inc.data().states(1), ["x", "y"]);
        assert_eq!(inc.missing(0), [1]);
        assert_eq!(inc.missing(1), [2]);
        assert_eq!(inc.complete_rows(), 2);
        assert_eq!(inc.data().codes(0).get(0), 1);
        let d = inc.drop_incomplete().unwrap();
        assert_eq!(d.rows(), 2);
        let al = inc.aligned_to(&["b".into(), "a".into()]).unwrap();
        assert_eq!(al.missing(0), [2]);
        let csv =
            CodedCsv::parse("m.csv", "a,b\n,x\n,y\n".as_bytes(), ReadOptions::default()).unwrap();
        let e = Incomplete::from_coded(&csv, None).unwrap_err().to_string();
        assert!(e.contains("no observed value"), "{e}");
        assert_eq!(Missing::parse("em").unwrap(), Missing::Em);
        assert_eq!(Missing::Em.name(), "em");
        let mut raw = RawCsv::parse("m.csv", "a\n1\n".as_bytes()).unwrap();
        assert!(Missing::Em.apply(&mut raw).is_err());
    }
}
