//! `Dataset`: N samples of discrete nodes, stored column-major for fast counting.
//!
//! Each node's codes are one contiguous slice (`u8` when the node has at most 256 states,
//! `u16` otherwise). A node may also carry *soft* weights (an N × r matrix whose rows sum to
//! one): counts then use the weights as fractional counts, while `codes` hold the hard
//! (maximum-weight) state so that code paths that need a hard value still have one.
//!
//! A node may instead be *Gaussian* (issue 26): it keeps `d ≥ 1` real columns (one
//! contiguous `Vec<f64>` per dimension) and has the single placeholder state
//! [`GAUSSIAN_STATE`] with every code 0, so that code which only knows discrete nodes sees a
//! constant rather than garbage; the scores, learners and fitting that support Gaussian
//! nodes ask [`Dataset::gaussian`], the others refuse them ([`Dataset::refuse_gaussian`]).

use std::sync::Arc;

use ndarray::Array2;

use crate::{Error, Result};

/// The codes of one node, one entry per sample.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Codes {
    /// At most 256 states.
    U8(Vec<u8>),
    /// More than 256 states (up to 65 536).
    U16(Vec<u16>),
}

impl Codes {
    /// Packs state indices, choosing the narrowest type for `states` states.
    pub fn from_indices(idx: &[usize], states: usize) -> Self {
        if states <= 256 {
            Codes::U8(idx.iter().map(|&x| x as u8).collect())
        } else {
            Codes::U16(idx.iter().map(|&x| x as u16).collect())
        }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        match self {
            Codes::U8(v) => v.len(),
            Codes::U16(v) => v.len(),
        }
    }

    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The code of sample `row`.
    #[inline]
    pub fn get(&self, row: usize) -> usize {
        match self {
            Codes::U8(v) => v[row] as usize,
            Codes::U16(v) => v[row] as usize,
        }
    }

    /// The codes of the given rows, in that order.
    pub fn take(&self, rows: &[usize]) -> Codes {
        match self {
            Codes::U8(v) => Codes::U8(rows.iter().map(|&r| v[r]).collect()),
            Codes::U16(v) => Codes::U16(rows.iter().map(|&r| v[r]).collect()),
        }
    }
}

/// The one state name of a Gaussian node (see the module docs).
pub const GAUSSIAN_STATE: &str = "(gaussian)";

/// A data set: named nodes with declared states and per-sample codes, and the real columns
/// of its Gaussian nodes. Columns are shared (`Arc`): a node subset or reordering
/// ([`Dataset::select_nodes`], the learners' internal order) is a view that copies no cells.
#[derive(Debug, Clone, PartialEq)]
pub struct Dataset {
    names: Vec<String>,
    states: Vec<Vec<String>>,
    codes: Vec<Arc<Codes>>,
    soft: Vec<Option<Arc<Array2<f64>>>>,
    gaussian: Vec<Option<Arc<Vec<Vec<f64>>>>>,
    rows: usize,
}

impl Dataset {
    /// Builds a data set from per-node state names and state indices (`codes[node][row]`).
    /// Fails when lengths differ, a code is out of range or a node has no states.
    pub fn new(
        names: Vec<String>,
        states: Vec<Vec<String>>,
        codes: Vec<Vec<usize>>,
    ) -> Result<Self> {
        if names.len() != states.len() || names.len() != codes.len() {
            return Err(Error::inconsistent(
                "dataset: names, states and codes differ in length",
            ));
        }
        let rows = codes.first().map_or(0, Vec::len);
        let mut packed = Vec::with_capacity(codes.len());
        for (i, c) in codes.iter().enumerate() {
            if c.len() != rows {
                return Err(Error::inconsistent(format!(
                    "dataset: node '{}' has {} samples, expected {rows}",
                    names[i],
                    c.len()
                )));
            }
            let r = states[i].len();
            if r == 0 {
                return Err(Error::inconsistent(format!(
                    "dataset: node '{}' has no states",
                    names[i]
                )));
            }
            if r > u16::MAX as usize + 1 {
                return Err(Error::too_large(format!(
                    "dataset: node '{}' has {r} states (at most 65536 are supported)",
                    names[i]
                )));
            }
            if let Some(&bad) = c.iter().find(|&&x| x >= r) {
                return Err(Error::inconsistent(format!(
                    "dataset: node '{}' has code {bad} but only {r} states",
                    names[i]
                )));
            }
            packed.push(Codes::from_indices(c, r));
        }
        let n = names.len();
        Ok(Dataset {
            names,
            states,
            codes: packed.into_iter().map(Arc::new).collect(),
            soft: vec![None; n],
            gaussian: vec![None; n],
            rows,
        })
    }

    /// Builds a data set from already packed codes (one [`Codes`] per node), with the same
    /// checks as [`Dataset::new`]: equal lengths, at least one state, codes in range. This is
    /// the constructor of loaders that never hold a `usize` per cell.
    pub fn from_codes(
        names: Vec<String>,
        states: Vec<Vec<String>>,
        codes: Vec<Codes>,
    ) -> Result<Self> {
        if names.len() != states.len() || names.len() != codes.len() {
            return Err(Error::inconsistent(
                "dataset: names, states and codes differ in length",
            ));
        }
        let rows = codes.first().map_or(0, Codes::len);
        for (i, c) in codes.iter().enumerate() {
            if c.len() != rows {
                return Err(Error::inconsistent(format!(
                    "dataset: node '{}' has {} samples, expected {rows}",
                    names[i],
                    c.len()
                )));
            }
            let r = states[i].len();
            if r == 0 || r > u16::MAX as usize + 1 {
                return Err(Error::inconsistent(format!(
                    "dataset: node '{}' has {r} states (1 to 65536 are supported)",
                    names[i]
                )));
            }
            let max = match c {
                Codes::U8(v) => v.iter().copied().max().map(usize::from),
                Codes::U16(v) => v.iter().copied().max().map(usize::from),
            };
            if let Some(bad) = max.filter(|&m| m >= r) {
                return Err(Error::inconsistent(format!(
                    "dataset: node '{}' has code {bad} but only {r} states",
                    names[i]
                )));
            }
        }
        let n = names.len();
        Ok(Dataset {
            names,
            states,
            codes: codes.into_iter().map(Arc::new).collect(),
            soft: vec![None; n],
            gaussian: vec![None; n],
            rows,
        })
    }

    /// Number of samples.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Number of nodes.
    pub fn n(&self) -> usize {
        self.names.len()
    }

    /// Node names.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Name of node `v`.
    pub fn name(&self, v: usize) -> &str {
        &self.names[v]
    }

    /// Index of a node by name.
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// Index of a node by name, or an `Unknown` error listing the nodes.
    pub fn require(&self, name: &str) -> Result<usize> {
        self.index_of(name).ok_or_else(|| Error::Unknown {
            kind: "node",
            name: name.to_string(),
            hint: Some(format!("nodes are: {}", self.names.join(", "))),
        })
    }

    /// Declared states of node `v`.
    pub fn states(&self, v: usize) -> &[String] {
        &self.states[v]
    }

    /// Number of declared states of node `v`.
    pub fn cardinality(&self, v: usize) -> usize {
        self.states[v].len()
    }

    /// Cardinalities of all nodes.
    pub fn cardinalities(&self) -> Vec<usize> {
        self.states.iter().map(Vec::len).collect()
    }

    /// The codes of node `v`.
    pub fn codes(&self, v: usize) -> &Codes {
        &self.codes[v]
    }

    /// Soft weights of node `v` (N × r, rows sum to one), if the node is soft.
    pub fn soft(&self, v: usize) -> Option<&Array2<f64>> {
        self.soft[v].as_deref()
    }

    /// Whether any node carries soft weights.
    pub fn has_soft(&self) -> bool {
        self.soft.iter().any(Option::is_some)
    }

    /// Attaches soft weights to node `v`; the hard codes become each row's maximum-weight state
    /// (lowest index on ties). Rows must be finite, non-negative and sum to 1 within 1e-9.
    pub fn set_soft(&mut self, v: usize, weights: Array2<f64>) -> Result<()> {
        let r = self.cardinality(v);
        if weights.nrows() != self.rows || weights.ncols() != r {
            return Err(Error::inconsistent(format!(
                "soft weights of '{}' are {}x{}, expected {}x{}",
                self.names[v],
                weights.nrows(),
                weights.ncols(),
                self.rows,
                r
            )));
        }
        let mut hard = Vec::with_capacity(self.rows);
        for (i, row) in weights.outer_iter().enumerate() {
            let sum: f64 = row.sum();
            if row.iter().any(|w| !w.is_finite() || *w < 0.0) || (sum - 1.0).abs() > 1e-9 {
                return Err(Error::inconsistent(format!(
                    "soft weights of '{}' at row {} are not a distribution (sum {sum})",
                    self.names[v],
                    i + 1
                )));
            }
            let mut best = 0;
            for k in 1..r {
                if row[k] > row[best] {
                    best = k;
                }
            }
            hard.push(best);
        }
        self.codes[v] = Arc::new(Codes::from_indices(&hard, r));
        self.soft[v] = Some(Arc::new(weights));
        Ok(())
    }

    /// A new data set with the given rows (repeats allowed, e.g. a bootstrap resample).
    pub fn take_rows(&self, rows: &[usize]) -> Dataset {
        Dataset {
            names: self.names.clone(),
            states: self.states.clone(),
            codes: self.codes.iter().map(|c| Arc::new(c.take(rows))).collect(),
            soft: self
                .soft
                .iter()
                .map(|s| {
                    s.as_ref()
                        .map(|w| Arc::new(w.select(ndarray::Axis(0), rows)))
                })
                .collect(),
            gaussian: self
                .gaussian
                .iter()
                .map(|g| {
                    g.as_ref().map(|cols| {
                        Arc::new(
                            cols.iter()
                                .map(|c| rows.iter().map(|&r| c[r]).collect())
                                .collect(),
                        )
                    })
                })
                .collect(),
            rows: rows.len(),
        }
    }

    /// A new data set with the given nodes, in that order.
    pub fn select_nodes(&self, nodes: &[usize]) -> Dataset {
        Dataset {
            names: nodes.iter().map(|&v| self.names[v].clone()).collect(),
            states: nodes.iter().map(|&v| self.states[v].clone()).collect(),
            codes: nodes.iter().map(|&v| self.codes[v].clone()).collect(),
            soft: nodes.iter().map(|&v| self.soft[v].clone()).collect(),
            gaussian: nodes.iter().map(|&v| self.gaussian[v].clone()).collect(),
            rows: self.rows,
        }
    }

    /// Reorders the nodes to follow `names` (all must exist); used to align data with a network.
    pub fn aligned_to(&self, names: &[String]) -> Result<Dataset> {
        let idx: Vec<usize> = names
            .iter()
            .map(|n| self.require(n))
            .collect::<Result<_>>()?;
        Ok(self.select_nodes(&idx))
    }

    /// Like [`Dataset::aligned_to`], but moves the columns instead of copying them (a data set
    /// read for one command is not held twice).
    pub fn into_aligned(self, names: &[String]) -> Result<Dataset> {
        let idx: Vec<usize> = names
            .iter()
            .map(|n| self.require(n))
            .collect::<Result<_>>()?;
        if idx.iter().enumerate().all(|(i, &v)| i == v) && idx.len() == self.n() {
            return Ok(self);
        }
        let mut codes: Vec<Option<Arc<Codes>>> = self.codes.into_iter().map(Some).collect();
        let mut soft = self.soft;
        let mut gaussian = self.gaussian;
        Ok(Dataset {
            names: idx.iter().map(|&v| self.names[v].clone()).collect(),
            states: idx.iter().map(|&v| self.states[v].clone()).collect(),
            codes: idx
                .iter()
                .map(|&v| {
                    codes[v]
                        .take()
                        .unwrap_or_else(|| Arc::new(Codes::U8(Vec::new())))
                })
                .collect(),
            soft: idx.iter().map(|&v| soft[v].take()).collect(),
            gaussian: idx.iter().map(|&v| gaussian[v].take()).collect(),
            rows: self.rows,
        })
    }

    /// Makes node `v` Gaussian with these columns (one per dimension, each with one value per
    /// row, all finite). The node must have the single state [`GAUSSIAN_STATE`] (so its codes
    /// are all 0) and no soft weights.
    pub fn set_gaussian(&mut self, v: usize, columns: Vec<Vec<f64>>) -> Result<()> {
        let name = &self.names[v];
        if self.states[v] != [GAUSSIAN_STATE] || self.soft[v].is_some() {
            return Err(Error::inconsistent(format!(
                "dataset: node '{name}' must have the one state '{GAUSSIAN_STATE}' and no soft weights to be Gaussian"
            )));
        }
        if columns.is_empty() {
            return Err(Error::inconsistent(format!(
                "dataset: Gaussian node '{name}' has no columns"
            )));
        }
        for (j, c) in columns.iter().enumerate() {
            if c.len() != self.rows {
                return Err(Error::inconsistent(format!(
                    "dataset: Gaussian node '{name}' has {} values in dimension {j}, expected {}",
                    c.len(),
                    self.rows
                )));
            }
            if let Some(r) = c.iter().position(|x| !x.is_finite()) {
                return Err(Error::inconsistent(format!(
                    "dataset: Gaussian node '{name}' has the value {} at row {} of dimension {j}",
                    c[r],
                    r + 1
                )));
            }
        }
        self.gaussian[v] = Some(Arc::new(columns));
        Ok(())
    }

    /// The columns of a Gaussian node (one per dimension), `None` for a discrete one.
    pub fn gaussian(&self, v: usize) -> Option<&[Vec<f64>]> {
        self.gaussian[v].as_deref().map(Vec::as_slice)
    }

    /// Whether node `v` is Gaussian.
    pub fn is_gaussian(&self, v: usize) -> bool {
        self.gaussian[v].is_some()
    }

    /// Whether any node is Gaussian.
    pub fn has_gaussian(&self) -> bool {
        self.gaussian.iter().any(Option::is_some)
    }

    /// The Gaussian nodes' indices.
    pub fn gaussian_nodes(&self) -> Vec<usize> {
        (0..self.n()).filter(|&v| self.is_gaussian(v)).collect()
    }

    /// An error naming the first Gaussian node, for `what` (a learner, a score, a command)
    /// that needs every node discrete; `Ok` when there is none.
    pub fn refuse_gaussian(&self, what: &str) -> Result<()> {
        match self.gaussian_nodes().first() {
            None => Ok(()),
            Some(&v) => Err(Error::bad_param(format!(
                "{what} needs discrete nodes, but node '{}' is Gaussian (discretize it, or use \
                 a learner and score that take Gaussian nodes: see the README, \"Mixed data\")",
                self.names[v]
            ))),
        }
    }

    /// The state label of `node` at `row`.
    pub fn label(&self, row: usize, node: usize) -> &str {
        &self.states[node][self.codes[node].get(row)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tiny() -> Dataset {
        Dataset::new(
            vec!["A".into(), "B".into()],
            vec![
                vec!["x".into(), "y".into()],
                vec!["p".into(), "q".into(), "r".into()],
            ],
            vec![vec![0, 1, 1, 0], vec![2, 0, 1, 2]],
        )
        .unwrap()
    }

    #[test]
    fn stores_codes_and_labels() {
        let d = tiny();
        assert_eq!(d.rows(), 4);
        assert_eq!(d.label(0, 1), "r");
        assert!(matches!(d.codes(0), Codes::U8(_)));
        let t = d.take_rows(&[3, 3, 1]);
        assert_eq!(t.label(2, 0), "y");
        assert_eq!(t.rows(), 3);
    }

    #[test]
    fn rejects_out_of_range_code() {
        let e = Dataset::new(vec!["A".into()], vec![vec!["x".into()]], vec![vec![0, 1]]);
        assert!(e.is_err());
    }

    #[test]
    fn wide_nodes_use_u16() {
        let states: Vec<String> = (0..300).map(|i| i.to_string()).collect();
        let d = Dataset::new(vec!["A".into()], vec![states], vec![vec![0, 299]]).unwrap();
        assert!(matches!(d.codes(0), Codes::U16(_)));
        assert_eq!(d.codes(0).get(1), 299);
    }

    #[test]
    fn soft_weights_set_hard_codes_to_argmax() {
        let mut d = tiny();
        let w = ndarray::array![[0.2, 0.8], [0.6, 0.4], [0.5, 0.5], [0.0, 1.0]];
        d.set_soft(0, w).unwrap();
        let hard: Vec<usize> = (0..4).map(|r| d.codes(0).get(r)).collect();
        assert_eq!(hard, vec![1, 0, 0, 1]);
        let bad = ndarray::array![[0.2, 0.7], [0.6, 0.4], [0.5, 0.5], [0.0, 1.0]];
        assert!(d.set_soft(0, bad).is_err());
    }

    #[test]
    fn gaussian_nodes_keep_their_columns_through_rows_and_selections() {
        let mut d = Dataset::new(
            vec!["A".into(), "Y".into()],
            vec![vec!["x".into(), "y".into()], vec![GAUSSIAN_STATE.into()]],
            vec![vec![0, 1, 1], vec![0, 0, 0]],
        )
        .unwrap();
        assert!(d.set_gaussian(0, vec![vec![1.0; 3]]).is_err());
        assert!(d.set_gaussian(1, vec![vec![1.0, 2.0]]).is_err());
        let e = d
            .set_gaussian(1, vec![vec![1.0, f64::NAN, 2.0]])
            .unwrap_err();
        assert!(e.to_string().contains("row 2"), "{e}");
        d.set_gaussian(1, vec![vec![1.0, 2.0, 3.0], vec![4.0, 5.0, 6.0]])
            .unwrap();
        assert!(d.has_gaussian() && d.is_gaussian(1) && !d.is_gaussian(0));
        let t = d.take_rows(&[2, 0]);
        assert_eq!(t.gaussian(1).unwrap(), [vec![3.0, 1.0], vec![6.0, 4.0]]);
        let s = d.select_nodes(&[1]);
        assert_eq!(s.gaussian_nodes(), [0]);
        let a = d.clone().into_aligned(&["Y".into(), "A".into()]).unwrap();
        assert_eq!(a.gaussian(0).unwrap()[1], [4.0, 5.0, 6.0]);
        let e = d.refuse_gaussian("mwst").unwrap_err().to_string();
        assert!(
            e.contains("'Y' is Gaussian") && e.starts_with("mwst"),
            "{e}"
        );
    }
}
