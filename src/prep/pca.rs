//! Principal component analysis of one node's columns.
//!
//! The columns are centred (and, with `scale`, divided by their standard deviation), the
//! sample covariance (divisor N − 1) is decomposed with linfa-linalg's symmetric
//! eigensolver (pure Rust), and the leading eigenvectors are kept: a fixed number, or the
//! fewest whose eigenvalues reach a share of the total variance. Each eigenvector's sign is
//! fixed (its largest-magnitude entry positive) so results do not depend on the solver.
//! The fitted transform applies unchanged to new rows.

use linfa_linalg::eigh::Eigh;
use ndarray::{Array1, Array2, Axis};
use serde::{Deserialize, Serialize};

use crate::{Error, Result};

/// How many components to keep.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum PcaKeep {
    /// The fewest leading components whose share of the total variance reaches this (0, 1].
    Variance(f64),
    /// This many leading components.
    Components(usize),
}

/// PCA hyperparameters (checked by [`PcaParams::fit`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PcaParams {
    /// How many components to keep.
    pub keep: PcaKeep,
    /// Divide each column by its standard deviation before the decomposition.
    pub scale: bool,
}

/// A fitted PCA: centring, optional scaling and a projection on `k` components.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FittedPca {
    /// Column means of the training rows.
    pub mean: Array1<f64>,
    /// Column standard deviations used for scaling (`None` without scaling; a constant
    /// column is divided by 1).
    pub scale: Option<Array1<f64>>,
    /// d × k projection; column `j` is the `j`-th principal axis (unit length).
    pub components: Array2<f64>,
    /// All d eigenvalues of the (scaled) covariance, descending.
    pub eigenvalues: Array1<f64>,
}

impl PcaParams {
    /// Fits the PCA on the training rows `x` (N × d).
    pub fn fit(&self, x: &Array2<f64>) -> Result<FittedPca> {
        let (n, d) = x.dim();
        if d == 0 {
            return Err(Error::no_data("PCA of zero columns"));
        }
        if n < 2 {
            return Err(Error::no_data(format!(
                "PCA needs at least 2 rows, got {n}"
            )));
        }
        match self.keep {
            PcaKeep::Variance(f) if !(f > 0.0 && f <= 1.0) => {
                return Err(Error::bad_param(format!(
                    "PCA variance share must be in (0, 1], got {f}"
                )))
            }
            PcaKeep::Components(k) if k == 0 || k > d => {
                return Err(Error::bad_param(format!(
                    "PCA components must be between 1 and the {d} columns, got {k}"
                )))
            }
            _ => {}
        }
        let mean = x
            .mean_axis(Axis(0))
            .ok_or_else(|| Error::no_data(format!("PCA needs at least 2 rows, got {n}")))?;
        let mut z = x - &mean;
        let scale = if self.scale {
            let sd = z
                .map_axis(Axis(0), |c| (c.dot(&c) / (n - 1) as f64).sqrt())
                .mapv(|s| if s > 0.0 { s } else { 1.0 });
            z /= &sd;
            Some(sd)
        } else {
            None
        };
        let cov = z.t().dot(&z) / (n - 1) as f64;
        let (vals, vecs) = cov
            .eigh()
            .map_err(|e| Error::internal(format!("PCA eigen-decomposition failed: {e}")))?;
        let mut order: Vec<usize> = (0..d).collect();
        order.sort_by(|&a, &b| vals[b].total_cmp(&vals[a]).then(a.cmp(&b)));
        let eigenvalues: Array1<f64> = order.iter().map(|&i| vals[i].max(0.0)).collect();
        let total = eigenvalues.sum();
        if total <= 0.0 {
            return Err(Error::inconsistent(
                "PCA of constant columns: there is no variance to keep",
            ));
        }
        let k = match self.keep {
            PcaKeep::Components(k) => k,
            PcaKeep::Variance(f) => {
                let mut acc = 0.0;
                let mut k = d;
                for (i, &v) in eigenvalues.iter().enumerate() {
                    acc += v;
                    if acc / total >= f - 1e-12 {
                        k = i + 1;
                        break;
                    }
                }
                k
            }
        };
        let mut components = Array2::zeros((d, k));
        for (j, &i) in order.iter().take(k).enumerate() {
            let mut v = vecs.column(i).to_owned();
            let big = v
                .iter()
                .copied()
                .fold(0.0f64, |m, x| if x.abs() > m.abs() { x } else { m });
            if big < 0.0 {
                v.mapv_inplace(|x| -x);
            }
            components.column_mut(j).assign(&v);
        }
        Ok(FittedPca {
            mean,
            scale,
            components,
            eigenvalues,
        })
    }
}

impl FittedPca {
    /// Number of input columns.
    pub fn input_dims(&self) -> usize {
        self.components.nrows()
    }

    /// Number of kept components.
    pub fn dims(&self) -> usize {
        self.components.ncols()
    }

    /// Share of the total variance the kept components explain.
    pub fn variance_kept(&self) -> f64 {
        let total = self.eigenvalues.sum();
        self.eigenvalues.iter().take(self.dims()).sum::<f64>() / total
    }

    /// Projects rows (N × d) on the kept components (N × k).
    pub fn transform(&self, x: &Array2<f64>) -> Result<Array2<f64>> {
        if x.ncols() != self.input_dims() {
            return Err(Error::inconsistent(format!(
                "PCA was fitted on {} columns, got {}",
                self.input_dims(),
                x.ncols()
            )));
        }
        let mut z = x - &self.mean;
        if let Some(s) = &self.scale {
            z /= s;
        }
        Ok(z.dot(&self.components))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::array;

    /// Rows x = A·u with u having identity covariance exactly (a balanced ±1 design), so the
    /// sample covariance is known in closed form.
    #[test]
    fn recovers_known_axes_and_variances() {
        // u: all 8 sign patterns of 3 coordinates, mean 0, sum u u^T = 8 I.
        let mut u = Array2::zeros((8, 3));
        for r in 0..8 {
            for c in 0..3 {
                u[[r, c]] = if (r >> c) & 1 == 1 { 1.0 } else { -1.0 };
            }
        }
        // Orthonormal axes (rotation about z by 30°) scaled by sqrt of variances 9, 4, 1.
        let (c, s) = (30f64.to_radians().cos(), 30f64.to_radians().sin());
        let q = array![[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]];
        let sd = array![3.0, 2.0, 1.0];
        let a = &q * &sd; // column j of q scaled by sd[j]
        let x = u.dot(&a.t()) + &array![10.0, -5.0, 2.0];
        // Covariance = A A^T * 8/7 → eigenvalues (9, 4, 1) * 8/7.
        let p = PcaParams {
            keep: PcaKeep::Components(2),
            scale: false,
        }
        .fit(&x)
        .unwrap();
        let f = 8.0 / 7.0;
        for (got, want) in p.eigenvalues.iter().zip([9.0 * f, 4.0 * f, 1.0 * f]) {
            assert!((got - want).abs() < 1e-9, "{got} vs {want}");
        }
        for j in 0..2 {
            let axis = q.column(j);
            let dot = p.components.column(j).dot(&axis);
            assert!((dot.abs() - 1.0).abs() < 1e-9, "axis {j}: {dot}");
        }
        assert!((p.variance_kept() - 13.0 / 14.0).abs() < 1e-12);
        // Projections have the kept variances and zero mean.
        let y = p.transform(&x).unwrap();
        let m = y.mean_axis(Axis(0)).unwrap();
        assert!(m.iter().all(|v| v.abs() < 1e-9));
        let var0 = y.column(0).dot(&y.column(0)) / 7.0;
        assert!((var0 - 9.0 * f).abs() < 1e-9);
        // Variance share: 9/14 < 0.7 needs two components; 13/14 ≈ 0.93 reaches 0.9.
        let keep = |v| {
            PcaParams {
                keep: PcaKeep::Variance(v),
                scale: false,
            }
            .fit(&x)
            .unwrap()
            .dims()
        };
        assert_eq!(keep(0.6), 1);
        assert_eq!(keep(0.7), 2);
        assert_eq!(keep(0.93), 3);
        assert_eq!(keep(1.0), 3);
    }

    #[test]
    fn scaling_gives_correlation_eigenvalues() {
        // Two perfectly correlated columns on very different scales: correlation matrix
        // [[1,1],[1,1]] has eigenvalues 2 and 0.
        let x = array![[1.0, 100.0], [2.0, 200.0], [3.0, 300.0], [5.0, 500.0]];
        let p = PcaParams {
            keep: PcaKeep::Variance(0.99),
            scale: true,
        }
        .fit(&x)
        .unwrap();
        assert!((p.eigenvalues[0] - 2.0).abs() < 1e-9);
        assert!(p.eigenvalues[1].abs() < 1e-9);
        assert_eq!(p.dims(), 1);
        let r = 0.5f64.sqrt();
        assert!((p.components[[0, 0]] - r).abs() < 1e-9 && (p.components[[1, 0]] - r).abs() < 1e-9);
    }

    #[test]
    fn bad_requests_are_errors() {
        let x = array![[1.0, 2.0], [3.0, 4.0]];
        let fit = |keep| PcaParams { keep, scale: false }.fit(&x);
        assert!(fit(PcaKeep::Components(3)).is_err());
        assert!(fit(PcaKeep::Variance(0.0)).is_err());
        let c = array![[1.0, 2.0], [1.0, 2.0]];
        assert!(PcaParams {
            keep: PcaKeep::Components(1),
            scale: false
        }
        .fit(&c)
        .is_err());
        let p = fit(PcaKeep::Components(1)).unwrap();
        assert!(p.transform(&array![[1.0, 2.0, 3.0]]).is_err());
    }
}
