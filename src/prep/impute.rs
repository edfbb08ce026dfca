//! Missing cells of a multi-column continuous node: the conditional mean of the missing part
//! given the observed part (issue 32 §1).
//!
//! A node's columns are taken as jointly Gaussian with the mean `μ` and covariance `S`
//! (divisor N − 1) of the training rows that have every one of its columns. A row with
//! columns `m` missing and `o` observed gets
//!
//! ```text
//! x_m = μ_m + S_mo S_oo⁻¹ (x_o − μ_o)
//! ```
//!
//! and is then reduced (PCA) and discretized like a complete row. A row with every column
//! missing stays missing (the node is missing evidence there); so does a single-column
//! node's empty cell. `S_oo` is solved by Cholesky; when it is singular (a constant or
//! duplicated column), a ridge of 1e-9 times its mean diagonal is added.

use ndarray::Array2;
use serde::{Deserialize, Serialize};

use crate::{Error, Result};

/// Mean and covariance of a node's columns over the complete training rows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ColumnMoments {
    /// Column means.
    pub mean: Vec<f64>,
    /// Covariance (d × d, divisor N − 1), row-major rows.
    pub cov: Vec<Vec<f64>>,
}

/// Whether each row of `x` has a NaN cell.
pub fn incomplete_rows(x: &Array2<f64>) -> Vec<bool> {
    x.outer_iter()
        .map(|r| r.iter().any(|v| v.is_nan()))
        .collect()
}

/// Whether each row of `x` has every cell NaN.
pub fn empty_rows(x: &Array2<f64>) -> Vec<bool> {
    x.outer_iter()
        .map(|r| r.iter().all(|v| v.is_nan()))
        .collect()
}

impl ColumnMoments {
    /// The moments of the rows of `x` without a NaN; fewer than 2 such rows is an error.
    pub fn fit(x: &Array2<f64>) -> Result<ColumnMoments> {
        let d = x.ncols();
        let rows: Vec<_> = x
            .outer_iter()
            .filter(|r| r.iter().all(|v| !v.is_nan()))
            .collect();
        let n = rows.len();
        if n < 2 {
            return Err(Error::no_data(format!(
                "{n} rows have every column of the node: at least 2 are needed to fit it"
            )));
        }
        let mut mean = vec![0.0; d];
        for r in &rows {
            for j in 0..d {
                mean[j] += r[j];
            }
        }
        mean.iter_mut().for_each(|m| *m /= n as f64);
        let mut cov = vec![vec![0.0; d]; d];
        for r in &rows {
            for a in 0..d {
                for b in 0..=a {
                    cov[a][b] += (r[a] - mean[a]) * (r[b] - mean[b]);
                }
            }
        }
        for a in 0..d {
            for b in 0..=a {
                cov[a][b] /= (n - 1) as f64;
                cov[b][a] = cov[a][b];
            }
        }
        Ok(ColumnMoments { mean, cov })
    }

    /// Number of columns.
    pub fn dims(&self) -> usize {
        self.mean.len()
    }

    /// Fills the NaN cells of `row` with their conditional mean given the other cells;
    /// returns `false` (leaving the row as it is) when every cell is NaN. A row without NaN
    /// is left exactly as it is.
    pub fn fill_row(&self, row: &mut [f64]) -> bool {
        let miss: Vec<usize> = (0..row.len()).filter(|&j| row[j].is_nan()).collect();
        if miss.is_empty() {
            return true;
        }
        if miss.len() == row.len() {
            return false;
        }
        let obs: Vec<usize> = (0..row.len()).filter(|&j| !row[j].is_nan()).collect();
        let k = obs.len();
        let mut s = vec![0.0; k * k];
        for (i, &a) in obs.iter().enumerate() {
            for (j, &b) in obs.iter().enumerate() {
                s[i * k + j] = self.cov[a][b];
            }
        }
        let r: Vec<f64> = obs.iter().map(|&a| row[a] - self.mean[a]).collect();
        let z = solve_spd(&mut s, k, &r);
        for &m in &miss {
            row[m] = self.mean[m]
                + obs
                    .iter()
                    .zip(&z)
                    .map(|(&o, zi)| self.cov[m][o] * zi)
                    .sum::<f64>();
        }
        true
    }

    /// Fills every row of `x` ([`ColumnMoments::fill_row`]); returns which rows stay missing
    /// (every cell NaN).
    pub fn fill(&self, x: &mut Array2<f64>) -> Vec<bool> {
        let mut buf = vec![0.0; x.ncols()];
        x.outer_iter_mut()
            .map(|mut r| {
                if !r.iter().any(|v| v.is_nan()) {
                    return false;
                }
                buf.iter_mut().zip(r.iter()).for_each(|(b, v)| *b = *v);
                let kept = self.fill_row(&mut buf);
                if kept {
                    r.iter_mut().zip(&buf).for_each(|(v, b)| *v = *b);
                }
                !kept
            })
            .collect()
    }
}

/// Solves `S z = r` for a symmetric positive semi-definite `k × k` matrix `s` (row-major;
/// overwritten), adding a small ridge when the Cholesky factorisation fails.
fn solve_spd(s: &mut [f64], k: usize, r: &[f64]) -> Vec<f64> {
    let orig = s.to_vec();
    let mean_diag = (0..k).map(|i| orig[i * k + i].abs()).sum::<f64>() / k.max(1) as f64;
    let mut ridge = 0.0;
    for _ in 0..8 {
        s.copy_from_slice(&orig);
        for i in 0..k {
            s[i * k + i] += ridge;
        }
        if cholesky_in_place(s, k) {
            // Forward then backward substitution with the lower factor.
            let mut y = vec![0.0; k];
            for i in 0..k {
                let mut v = r[i];
                for j in 0..i {
                    v -= s[i * k + j] * y[j];
                }
                y[i] = v / s[i * k + i];
            }
            let mut z = vec![0.0; k];
            for i in (0..k).rev() {
                let mut v = y[i];
                for j in i + 1..k {
                    v -= s[j * k + i] * z[j];
                }
                z[i] = v / s[i * k + i];
            }
            return z;
        }
        ridge = if ridge == 0.0 {
            1e-9 * mean_diag.max(1e-300)
        } else {
            ridge * 100.0
        };
    }
    // Nothing observed carries information: the missing part gets its mean.
    vec![0.0; k]
}

/// Lower Cholesky factor in place (row-major); `false` when not positive definite.
fn cholesky_in_place(a: &mut [f64], k: usize) -> bool {
    for i in 0..k {
        for j in 0..=i {
            let mut v = a[i * k + j];
            for m in 0..j {
                v -= a[i * k + m] * a[j * k + m];
            }
            if i == j {
                if !(v > 0.0 && v.is_finite()) {
                    return false;
                }
                a[i * k + i] = v.sqrt();
            } else {
                a[i * k + j] = v / a[j * k + j];
            }
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::array;

    #[test]
    fn conditional_mean_by_hand_three_columns() {
        // μ = (1, 2, 3), S = [[4, 2, 0], [2, 3, 1], [0, 1, 2]] given directly.
        let m = ColumnMoments {
            mean: vec![1.0, 2.0, 3.0],
            cov: vec![
                vec![4.0, 2.0, 0.0],
                vec![2.0, 3.0, 1.0],
                vec![0.0, 1.0, 2.0],
            ],
        };
        // x_0 missing, x_o = (x_1, x_2) = (5, 1): S_oo = [[3, 1], [1, 2]], det 5,
        // S_oo⁻¹ = [[2, -1], [-1, 3]] / 5, x_o - μ_o = (3, -2) → z = (8, -9) / 5;
        // S_0o = (2, 0) → x_0 = 1 + 16/5 = 4.2.
        let mut row = [f64::NAN, 5.0, 1.0];
        assert!(m.fill_row(&mut row));
        assert!((row[0] - 4.2).abs() < 1e-12, "{row:?}");
        assert_eq!(row[1..], [5.0, 1.0]);
        // x_1, x_2 missing, x_0 = 3: x_1 = 2 + (2/4)·2 = 3, x_2 = 3 + 0 = 3.
        let mut row = [3.0, f64::NAN, f64::NAN];
        assert!(m.fill_row(&mut row));
        assert!((row[1] - 3.0).abs() < 1e-12 && (row[2] - 3.0).abs() < 1e-12);
        // Nothing missing: unchanged, bit for bit; everything missing: stays missing.
        let mut row = [0.1, -7.25, 1e6];
        assert!(m.fill_row(&mut row));
        assert_eq!(row, [0.1, -7.25, 1e6]);
        let mut row = [f64::NAN; 3];
        assert!(!m.fill_row(&mut row));
        assert!(row.iter().all(|v| v.is_nan()));
    }

    #[test]
    fn moments_of_the_complete_rows_two_columns() {
        // Complete rows (0, 0), (2, 2), (4, 8): mean (2, 10/3); cov with divisor 2:
        // var x = 4, cov = (−2·−10/3 + 0 + 2·14/3)/2 = 8, var y = ((10/3)² + (4/3)² + (14/3)²)/2.
        let x = array![
            [0.0, 0.0],
            [2.0, 2.0],
            [f64::NAN, 5.0],
            [4.0, 8.0],
            [f64::NAN, f64::NAN]
        ];
        let m = ColumnMoments::fit(&x).unwrap();
        assert!((m.mean[0] - 2.0).abs() < 1e-12 && (m.mean[1] - 10.0 / 3.0).abs() < 1e-12);
        assert!((m.cov[0][0] - 4.0).abs() < 1e-12);
        assert!((m.cov[0][1] - 8.0).abs() < 1e-12 && m.cov[1][0] == m.cov[0][1]);
        let vy = ((10.0f64 / 3.0).powi(2) + (4.0f64 / 3.0).powi(2) + (14.0f64 / 3.0).powi(2)) / 2.0;
        assert!((m.cov[1][1] - vy).abs() < 1e-12);
        // Row 2: x_0 = 2 + (8 / vy)(5 − 10/3); row 4 stays missing; the others unchanged.
        let mut y = x.clone();
        let missing = m.fill(&mut y);
        assert_eq!(missing, [false, false, false, false, true]);
        let want = 2.0 + 8.0 / vy * (5.0 - 10.0 / 3.0);
        assert!((y[[2, 0]] - want).abs() < 1e-12, "{}", y[[2, 0]]);
        assert_eq!(y.row(3).to_vec(), vec![4.0, 8.0]);
        assert!(ColumnMoments::fit(&array![[1.0, f64::NAN], [2.0, 3.0]]).is_err());
    }

    #[test]
    fn a_singular_observed_block_gets_a_ridge() {
        // Columns 1 and 2 identical: S_oo singular; the answer is finite and near the
        // regression on either copy.
        let m = ColumnMoments {
            mean: vec![0.0, 0.0, 0.0],
            cov: vec![
                vec![1.0, 0.5, 0.5],
                vec![0.5, 1.0, 1.0],
                vec![0.5, 1.0, 1.0],
            ],
        };
        let mut row = [f64::NAN, 2.0, 2.0];
        assert!(m.fill_row(&mut row));
        assert!((row[0] - 1.0).abs() < 1e-6, "{row:?}");
    }
}
