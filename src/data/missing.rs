//! What to do with missing (empty) cells in training data.
//!
//! Today the only alternative to an error is listwise deletion: every row with an empty cell
//! is dropped before anything is fitted, and the number of dropped rows is reported. (EM for
//! missing data, which would keep the partial rows, is the next step; see the README.)

use serde::{Deserialize, Serialize};

use crate::data::coded::{CodedCsv, ReadOptions};
use crate::data::csv::RawCsv;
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
}

impl Missing {
    /// Parses the CLI value: `error` or `drop`.
    pub fn parse(s: &str) -> Result<Missing> {
        match s {
            "error" => Ok(Missing::Error),
            "drop" => Ok(Missing::Drop),
            _ => Err(Error::bad_param(format!(
                "--missing: '{s}' is not 'error' or 'drop'"
            ))),
        }
    }

    /// The word [`Missing::parse`] reads back as this policy.
    pub fn name(self) -> &'static str {
        match self {
            Missing::Error => "error",
            Missing::Drop => "drop",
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
