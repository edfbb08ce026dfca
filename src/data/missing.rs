//! What to do with missing (empty) cells in training data.
//!
//! Today the only alternative to an error is listwise deletion: every row with an empty cell
//! is dropped before anything is fitted, and the number of dropped rows is reported. (EM for
//! missing data, which would keep the partial rows, is the next step; see the README.)

use serde::{Deserialize, Serialize};

use crate::data::csv::RawCsv;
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

    /// Whether this is the default.
    pub fn is_default(&self) -> bool {
        *self == Missing::Error
    }

    /// Reads a CSV file under this policy: the raw cells and the number of dropped rows.
    /// Dropping every row is an error.
    pub fn read(&self, path: impl AsRef<std::path::Path>) -> Result<(RawCsv, usize)> {
        let mut raw = RawCsv::read(path)?;
        let dropped = self.apply(&mut raw)?;
        Ok((raw, dropped))
    }

    /// Applies the policy to raw cells, returning the number of dropped rows.
    pub fn apply(&self, raw: &mut RawCsv) -> Result<usize> {
        match self {
            Missing::Error => Ok(0),
            Missing::Drop => {
                let had = raw.rows.len();
                let dropped = raw.drop_incomplete();
                if had > 0 && raw.rows.is_empty() {
                    return Err(Error::no_data(format!(
                        "{}: --missing drop removed all {had} rows (every row has an empty cell)",
                        raw.file
                    )));
                }
                Ok(dropped)
            }
        }
    }

    /// Reads a discrete CSV file (see [`crate::data::csv::read_discrete`]) under this
    /// policy; the number of dropped rows is reported on `warn`.
    pub fn read_discrete(
        &self,
        path: impl AsRef<std::path::Path>,
        network: Option<&crate::network::bayesnet::BayesNet>,
        warn: impl FnOnce(String),
    ) -> Result<crate::data::Dataset> {
        let path = path.as_ref();
        let (raw, dropped) = self.read(path)?;
        if let Some(m) = Self::report(&path.display().to_string(), dropped) {
            warn(m);
        }
        crate::data::csv::discrete_from_raw(&raw, network)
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
        let e = Missing::Drop.apply(&mut raw).unwrap_err().to_string();
        assert!(e.contains("removed all 1 rows"), "{e}");
        assert!(Missing::parse("keep").is_err());
    }
}
