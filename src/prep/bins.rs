//! Grid discretizers: equal width, equal frequency and manual boundaries per dimension.
//!
//! Each dimension `j` has increasing inner boundaries `e_1 < … < e_{b−1}` making `b` bins;
//! a value `x` falls in bin `#{i : e_i ≤ x}` (a value on a boundary goes to the upper bin,
//! the outer bins are open-ended, so new rows outside the training range land in them).
//! A row's state is its grid cell; cells are numbered row-major over the dimensions (the last
//! dimension varies fastest) and named `b<i1>.<i2>…` (e.g. `b0.2.1`; `b2` in one dimension).
//!
//! * **Equal width**: `b` bins of width `(max − min)/b` over the training range.
//! * **Equal frequency**: boundaries halfway between the order statistics at the `i·N/b`
//!   positions, so each bin holds `N/b` training rows up to rounding and ties.
//! * **Manual**: the boundaries as given.
//!
//! Every grid also keeps a *spreading unit* per dimension for soft discretization:
//! the equal-width bin width `(max − min)/b` of the training range.

use ndarray::Array2;
use serde::{Deserialize, Serialize};

use crate::{Error, Result};

/// Largest number of grid cells (the data set's state limit).
pub const MAX_CELLS: usize = 1 << 16;

/// A fitted grid: boundaries per dimension.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FittedGrid {
    /// Inner boundaries per dimension (increasing, possibly repeated for degenerate data).
    pub boundaries: Vec<Vec<f64>>,
    /// Spreading unit per dimension (training range / bins), used by soft discretization.
    pub widths: Vec<f64>,
}

/// Which grid to fit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum GridParams {
    /// Equal-width bins per dimension.
    EqualWidth(Vec<usize>),
    /// Equal-frequency bins per dimension.
    EqualFrequency(Vec<usize>),
    /// Inner boundaries per dimension.
    Manual(Vec<Vec<f64>>),
}

/// Expands a per-dimension list: one entry applies to every dimension.
fn per_dim<T: Clone>(what: &str, v: &[T], d: usize) -> Result<Vec<T>> {
    if v.len() == d {
        Ok(v.to_vec())
    } else if v.len() == 1 {
        Ok(vec![v[0].clone(); d])
    } else {
        Err(Error::inconsistent(format!(
            "{what} has {} entries but the data has {d} dimensions (give {d}, or 1 for all)",
            v.len()
        )))
    }
}

fn range(x: &Array2<f64>, j: usize) -> (f64, f64) {
    x.column(j)
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        })
}

/// The boundary splitting sorted values `v` before position `round(i·N/b)`, halfway between
/// neighbours. A split inside a run of ties moves to the nearer end of the run (the lower
/// end when equally near) so tied values stay together; with no possible split (all values
/// equal) the boundary is that value.
fn quantile_boundary(v: &[f64], i: usize, b: usize) -> f64 {
    let n = v.len();
    if n < 2 {
        return v[0];
    }
    let k = (((i * n) as f64 / b as f64).round() as usize).clamp(1, n - 1);
    if v[k - 1] < v[k] {
        return 0.5 * (v[k - 1] + v[k]);
    }
    let lo = v.partition_point(|&x| x < v[k]);
    let hi = v.partition_point(|&x| x <= v[k]);
    let split = match (lo >= 1, hi < n) {
        (true, true) => {
            if k - lo <= hi - k {
                lo
            } else {
                hi
            }
        }
        (true, false) => lo,
        (false, true) => hi,
        (false, false) => return v[0],
    };
    0.5 * (v[split - 1] + v[split])
}

impl GridParams {
    /// Fits the grid on training rows `x` (N × d).
    pub fn fit(&self, x: &Array2<f64>) -> Result<FittedGrid> {
        let (n, d) = x.dim();
        if n == 0 || d == 0 {
            return Err(Error::no_data("cannot discretize an empty block"));
        }
        let bins: Vec<usize> = match self {
            GridParams::EqualWidth(b) | GridParams::EqualFrequency(b) => per_dim("bins", b, d)?,
            GridParams::Manual(b) => per_dim("boundaries", b, d)?
                .iter()
                .map(|v| v.len() + 1)
                .collect(),
        };
        if bins.contains(&0) {
            return Err(Error::bad_param("every dimension needs at least 1 bin"));
        }
        let cells = bins.iter().try_fold(1usize, |acc, &b| {
            acc.checked_mul(b).filter(|&c| c <= MAX_CELLS)
        });
        if cells.is_none() {
            return Err(Error::too_large(format!(
                "the grid {bins:?} has more than {MAX_CELLS} cells"
            )));
        }
        let mut widths = Vec::with_capacity(d);
        for j in 0..d {
            let (lo, hi) = range(x, j);
            widths.push((hi - lo) / bins[j] as f64);
        }
        let boundaries: Vec<Vec<f64>> = match self {
            GridParams::EqualWidth(_) => (0..d)
                .map(|j| {
                    let (lo, _) = range(x, j);
                    (1..bins[j]).map(|i| lo + widths[j] * i as f64).collect()
                })
                .collect(),
            GridParams::EqualFrequency(_) => (0..d)
                .map(|j| {
                    let mut v = x.column(j).to_vec();
                    v.sort_by(f64::total_cmp);
                    let b = bins[j];
                    (1..b).map(|i| quantile_boundary(&v, i, b)).collect()
                })
                .collect(),
            GridParams::Manual(b) => per_dim("boundaries", b, d)?,
        };
        for (j, b) in boundaries.iter().enumerate() {
            if b.iter().any(|v| !v.is_finite()) || b.windows(2).any(|w| w[0] > w[1]) {
                return Err(Error::bad_param(format!(
                    "boundaries of dimension {} (of {d}, counting from 1) must be finite and increasing",
                    j + 1
                )));
            }
        }
        Ok(FittedGrid { boundaries, widths })
    }
}

impl FittedGrid {
    /// Number of dimensions.
    pub fn dims(&self) -> usize {
        self.boundaries.len()
    }

    /// Bins per dimension.
    pub fn bins(&self) -> Vec<usize> {
        self.boundaries.iter().map(|b| b.len() + 1).collect()
    }

    /// Number of grid cells (states).
    pub fn n_states(&self) -> usize {
        self.bins().iter().product()
    }

    /// Cell names, `b<i1>.<i2>…`, in state order.
    pub fn state_names(&self) -> Vec<String> {
        let bins = self.bins();
        (0..self.n_states())
            .map(|s| {
                let idx = self.cell_coords(s, &bins);
                let parts: Vec<String> = idx.iter().map(usize::to_string).collect();
                format!("b{}", parts.join("."))
            })
            .collect()
    }

    /// Per-dimension bin indices of cell `s`.
    fn cell_coords(&self, mut s: usize, bins: &[usize]) -> Vec<usize> {
        let mut idx = vec![0; bins.len()];
        for j in (0..bins.len()).rev() {
            idx[j] = s % bins[j];
            s /= bins[j];
        }
        idx
    }

    /// Bin of value `v` in dimension `j`.
    #[inline]
    pub fn bin(&self, j: usize, v: f64) -> usize {
        self.boundaries[j].partition_point(|&e| e <= v)
    }

    fn check(&self, x: &Array2<f64>) -> Result<()> {
        if x.ncols() != self.dims() {
            return Err(Error::inconsistent(format!(
                "the grid has {} dimensions, the rows have {}",
                self.dims(),
                x.ncols()
            )));
        }
        Ok(())
    }

    /// The cell of every row.
    pub fn assign(&self, x: &Array2<f64>) -> Result<Vec<usize>> {
        self.check(x)?;
        let bins = self.bins();
        Ok(x.outer_iter()
            .map(|row| {
                let mut s = 0;
                for j in 0..bins.len() {
                    s = s * bins[j] + self.bin(j, row[j]);
                }
                s
            })
            .collect())
    }

    /// Soft weights (N × cells) with spreading factor `factor` (see [`crate::prep::soft`]).
    pub fn soft(&self, x: &Array2<f64>, factor: f64) -> Result<Array2<f64>> {
        self.check(x)?;
        let sigmas: Vec<f64> = self.widths.iter().map(|w| factor * w).collect();
        Ok(crate::prep::soft::grid_weights(
            &self.boundaries,
            &sigmas,
            x,
            &self.assign(x)?,
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::array;

    fn col(v: &[f64]) -> Array2<f64> {
        Array2::from_shape_vec((v.len(), 1), v.to_vec()).unwrap()
    }

    #[test]
    fn equal_width_grid_and_names() {
        let x = array![[0.0, 10.0], [3.0, 20.0], [6.0, 10.0], [1.9, 15.0]];
        let g = GridParams::EqualWidth(vec![3, 2]).fit(&x).unwrap();
        assert_eq!(g.boundaries, vec![vec![2.0, 4.0], vec![15.0]]);
        assert_eq!(g.n_states(), 6);
        assert_eq!(
            g.state_names(),
            ["b0.0", "b0.1", "b1.0", "b1.1", "b2.0", "b2.1"]
        );
        // (0,10)→b0.0=0, (3,20)→b1.1=3, (6,10)→b2.0=4, (1.9,15)→b0.1=1 (15 is on the boundary).
        assert_eq!(g.assign(&x).unwrap(), vec![0, 3, 4, 1]);
        // New rows outside the range fall in the outer bins.
        assert_eq!(
            g.assign(&array![[-5.0, 99.0], [100.0, -1.0]]).unwrap(),
            vec![1, 4]
        );
        assert_eq!(g.widths, vec![2.0, 5.0]);
    }

    #[test]
    fn one_entry_applies_to_every_dimension() {
        let x = array![[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]];
        let g = GridParams::EqualWidth(vec![2]).fit(&x).unwrap();
        assert_eq!(g.n_states(), 8);
        assert_eq!(g.state_names()[5], "b1.0.1");
        assert!(GridParams::EqualWidth(vec![2, 2]).fit(&x).is_err());
    }

    #[test]
    fn equal_frequency_holds_equal_counts() {
        // 12 distinct values, 4 bins → 3 per bin, whatever their spacing.
        let v = [
            0.1, 50.0, 0.2, 7.0, 1000.0, 3.0, 2.5, 9.0, 8.0, 0.3, 100.0, 1.0,
        ];
        let g = GridParams::EqualFrequency(vec![4]).fit(&col(&v)).unwrap();
        let a = g.assign(&col(&v)).unwrap();
        let mut counts = [0; 4];
        for s in a {
            counts[s] += 1;
        }
        assert_eq!(counts, [3, 3, 3, 3]);
        // sorted: 0.1 0.2 0.3 | 1 2.5 3 | 7 8 9 | 50 100 1000
        assert_eq!(g.boundaries[0], vec![0.65, 5.0, 29.5]);
        // 10 values, 3 bins: positions round(10/3)=3 and round(20/3)=7 → counts 3, 4, 3.
        let v: Vec<f64> = (0..10).map(f64::from).collect();
        let g = GridParams::EqualFrequency(vec![3]).fit(&col(&v)).unwrap();
        let a = g.assign(&col(&v)).unwrap();
        assert_eq!(a, vec![0, 0, 0, 1, 1, 1, 1, 2, 2, 2]);
    }

    #[test]
    fn equal_frequency_with_ties_keeps_ties_together() {
        let v = [1.0, 1.0, 1.0, 1.0, 2.0, 3.0];
        let g = GridParams::EqualFrequency(vec![2]).fit(&col(&v)).unwrap();
        // The 3-3 split falls inside the run of ones: it moves to its end, giving 4 + 2.
        assert_eq!(g.boundaries[0], vec![1.5]);
        assert_eq!(g.assign(&col(&v)).unwrap(), vec![0, 0, 0, 0, 1, 1]);
        // 1 2 2 2 2 3, split at 3 is inside the run of twos [1, 5): lo end is nearer.
        let v = [2.0, 1.0, 2.0, 2.0, 3.0, 2.0];
        let g = GridParams::EqualFrequency(vec![2]).fit(&col(&v)).unwrap();
        assert_eq!(g.boundaries[0], vec![1.5]);
        // All equal: no split, every row in the upper bin (the lower one is reported empty).
        let g = GridParams::EqualFrequency(vec![2])
            .fit(&col(&[4.0; 3]))
            .unwrap();
        assert_eq!(g.assign(&col(&[4.0; 3])).unwrap(), vec![1; 3]);
    }

    #[test]
    fn manual_boundaries() {
        let g = GridParams::Manual(vec![vec![-1.0, 0.0, 2.5]])
            .fit(&col(&[0.0, 1.0]))
            .unwrap();
        let a = g
            .assign(&col(&[-3.0, -1.0, -0.5, 0.0, 2.4, 2.5, 99.0]))
            .unwrap();
        assert_eq!(a, vec![0, 1, 1, 2, 2, 3, 3]);
        assert_eq!(g.state_names(), ["b0", "b1", "b2", "b3"]);
        assert!(GridParams::Manual(vec![vec![1.0, 0.0]])
            .fit(&col(&[0.0]))
            .is_err());
    }

    #[test]
    fn huge_grid_is_refused() {
        let x = Array2::zeros((2, 20));
        let e = GridParams::EqualWidth(vec![3]).fit(&x).unwrap_err();
        assert_eq!(e.kind(), crate::ErrorKind::TooLarge, "{e}");
        assert!(e.to_string().contains("cells"), "{e}");
    }
}
