//! Soft discretization: a sample spreads its unit weight over neighbouring states.
//!
//! (The normal CDF uses libm's `erfc`, accurate to about one ulp; statrs's is off by ~1e-11.)
//!
//! **Grids.** Each sample `x` is replaced by a Gaussian spreading function centred on it with
//! deviation `σ_j = factor × w_j` in dimension `j`, where `w_j` is the grid's spreading unit
//! (the equal-width bin width of the training range, [`crate::prep::bins`]). The weight of a
//! cell is the product over dimensions of the Gaussian mass inside the cell's interval,
//! `Φ((u − x)/σ) − Φ((l − x)/σ)`, the outer bins being open-ended; so a row's weights sum
//! to one. A dimension with `σ_j = 0` (factor 0, or a constant training column) is hard.
//!
//! **Mixtures.** The weights are the posterior responsibilities tempered by the factor,
//! `w_k ∝ (π_k N(x | μ_k, Σ_k))^{1/factor}`: factor 1 gives the plain posterior
//! responsibilities, smaller factors sharpen them toward the maximum-posterior component and
//! factor 0 is that hard assignment.
//!
//! In both cases factor 0 gives exactly the hard (one-hot) weights.

use libm::erfc;
use ndarray::{Array2, ArrayView1};

/// The standard normal CDF, accurate in both tails.
#[inline]
pub fn normal_cdf(z: f64) -> f64 {
    if z == f64::INFINITY {
        1.0
    } else if z == f64::NEG_INFINITY {
        0.0
    } else {
        0.5 * erfc(-z / std::f64::consts::SQRT_2)
    }
}

/// The Gaussian masses of the bins made by `boundaries` for a spreading function centred on
/// `x` with deviation `sigma` (> 0), written into `out` (`boundaries.len() + 1` entries).
pub fn bin_masses(boundaries: &[f64], x: f64, sigma: f64, out: &mut [f64]) {
    let mut prev = 0.0;
    for (i, &e) in boundaries.iter().enumerate() {
        let c = normal_cdf((e - x) / sigma);
        out[i] = (c - prev).max(0.0);
        prev = prev.max(c);
    }
    out[boundaries.len()] = (1.0 - prev).max(0.0);
}

/// One-hot rows for hard states (`states` columns).
pub fn one_hot(hard: &[usize], states: usize) -> Array2<f64> {
    let mut w = Array2::zeros((hard.len(), states));
    for (i, &s) in hard.iter().enumerate() {
        w[[i, s]] = 1.0;
    }
    w
}

/// Soft grid weights (N × cells, cells row-major with the last dimension fastest) for rows
/// `x`, per-dimension `sigmas` and the rows' hard cells `hard` (used where every σ is 0).
pub fn grid_weights(
    boundaries: &[Vec<f64>],
    sigmas: &[f64],
    x: &Array2<f64>,
    hard: &[usize],
) -> Array2<f64> {
    let bins: Vec<usize> = boundaries.iter().map(|b| b.len() + 1).collect();
    let cells: usize = bins.iter().product();
    if sigmas.iter().all(|&s| s.is_nan() || s <= 0.0) {
        return one_hot(hard, cells);
    }
    let d = bins.len();
    let mut w = Array2::zeros((x.nrows(), cells));
    let mut masses: Vec<Vec<f64>> = bins.iter().map(|&b| vec![0.0; b]).collect();
    let mut acc = vec![0.0; cells];
    for (i, row) in x.outer_iter().enumerate() {
        for j in 0..d {
            let m = &mut masses[j];
            if sigmas[j] > 0.0 {
                bin_masses(&boundaries[j], row[j], sigmas[j], m);
            } else {
                m.iter_mut().for_each(|v| *v = 0.0);
                m[boundaries[j].partition_point(|&e| e <= row[j])] = 1.0;
            }
        }
        // Outer product over dimensions, last dimension fastest.
        acc[0] = 1.0;
        let mut len = 1;
        for j in 0..d {
            let b = bins[j];
            for c in (0..len).rev() {
                let base = acc[c];
                for k in (0..b).rev() {
                    acc[c * b + k] = base * masses[j][k];
                }
            }
            len *= b;
        }
        let sum: f64 = acc.iter().sum();
        let mut out = w.row_mut(i);
        for (o, &a) in out.iter_mut().zip(&acc) {
            *o = a / sum;
        }
    }
    w
}

/// Tempered responsibilities from per-component log joint densities `log_joint` (one row per
/// sample: `ln π_k + ln N(x | k)`), with factor `factor` (0 = one-hot maximum).
pub fn tempered_posteriors(log_joint: &Array2<f64>, factor: f64) -> Array2<f64> {
    let (n, k) = log_joint.dim();
    let mut w = Array2::zeros((n, k));
    for (i, row) in log_joint.outer_iter().enumerate() {
        let best = argmax(row);
        if factor.is_nan() || factor <= 0.0 {
            w[[i, best]] = 1.0;
            continue;
        }
        let top = row[best];
        let mut sum = 0.0;
        for c in 0..k {
            let e = ((row[c] - top) / factor).exp();
            w[[i, c]] = e;
            sum += e;
        }
        w.row_mut(i).mapv_inplace(|v| v / sum);
    }
    w
}

/// Index of the largest entry (the first on ties).
pub fn argmax(row: ArrayView1<f64>) -> usize {
    let mut best = 0;
    for c in 1..row.len() {
        if row[c] > row[best] {
            best = c;
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::array;

    #[test]
    fn cdf_known_values() {
        assert!((normal_cdf(0.0) - 0.5).abs() < 1e-15);
        assert!((normal_cdf(1.0) - 0.841_344_746_068_542_9).abs() < 1e-12);
        assert!((normal_cdf(-2.0) - 0.022_750_131_948_179_2).abs() < 1e-12);
        assert!(normal_cdf(-40.0) >= 0.0 && normal_cdf(-40.0) < 1e-300);
    }

    #[test]
    fn one_dimension_by_hand() {
        // Bins (-inf, 0), [0, 1), [1, inf); sample at 0.5, sigma 0.5:
        // masses Φ(-1), Φ(1) - Φ(-1), 1 - Φ(1) = 0.158655, 0.682689, 0.158655.
        let w = grid_weights(&[vec![0.0, 1.0]], &[0.5], &array![[0.5]], &[1]);
        let p = normal_cdf(-1.0);
        assert!((w[[0, 0]] - p).abs() < 1e-12);
        assert!((w[[0, 1]] - (1.0 - 2.0 * p)).abs() < 1e-12);
        assert!((w[[0, 2]] - p).abs() < 1e-12);
        assert!((p - 0.158_655_253_931_457).abs() < 1e-12);
    }

    #[test]
    fn two_dimensions_multiply() {
        // Dim 0: boundary 0, x = 0 → (0.5, 0.5). Dim 1: boundary 1, x = 1 + sigma → (Φ(-1), Φ(1)).
        let w = grid_weights(
            &[vec![0.0], vec![1.0]],
            &[1.0, 2.0],
            &array![[0.0, 3.0]],
            &[3],
        );
        let p = normal_cdf(-1.0);
        let want = [0.5 * p, 0.5 * (1.0 - p), 0.5 * p, 0.5 * (1.0 - p)];
        for (c, wv) in want.iter().enumerate() {
            assert!(
                (w[[0, c]] - wv).abs() < 1e-12,
                "cell {c}: {} vs {wv}",
                w[[0, c]]
            );
        }
    }

    #[test]
    fn zero_sigma_is_hard() {
        let w = grid_weights(
            &[vec![0.0], vec![1.0]],
            &[0.0, 0.0],
            &array![[0.0, 3.0]],
            &[3],
        );
        assert_eq!(w.row(0).to_vec(), vec![0.0, 0.0, 0.0, 1.0]);
        // Mixed: dim 0 hard (x=0 → upper bin), dim 1 soft.
        let w = grid_weights(
            &[vec![0.0], vec![1.0]],
            &[0.0, 2.0],
            &array![[0.0, 3.0]],
            &[3],
        );
        let p = normal_cdf(-1.0);
        assert_eq!(w[[0, 0]], 0.0);
        assert!((w[[0, 2]] - p).abs() < 1e-12 && (w[[0, 3]] - (1.0 - p)).abs() < 1e-12);
    }

    #[test]
    fn tempering() {
        let lj = array![[0.0f64.ln(), 0.25f64.ln(), 0.75f64.ln()], [1.0, 1.0, 0.0]];
        let w1 = tempered_posteriors(&lj, 1.0);
        assert!((w1[[0, 1]] - 0.25).abs() < 1e-12 && (w1[[0, 2]] - 0.75).abs() < 1e-12);
        assert_eq!(w1[[0, 0]], 0.0);
        let w0 = tempered_posteriors(&lj, 0.0);
        assert_eq!(w0.row(0).to_vec(), vec![0.0, 0.0, 1.0]);
        assert_eq!(w0.row(1).to_vec(), vec![1.0, 0.0, 0.0]);
        // factor 0.5 squares the odds: 0.25² : 0.75² = 1 : 9.
        let wh = tempered_posteriors(&lj, 0.5);
        assert!((wh[[0, 2]] - 0.9).abs() < 1e-12);
    }
}
