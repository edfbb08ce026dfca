//! Families with Gaussian nodes: the bridge from a [`Dataset`] to the Gaussian local scores
//! of [`crate::score::gaussian`] (issue 26).
//!
//! A family *touches* a Gaussian node when its child or one of its parents is Gaussian; the
//! [`Scorer`](crate::score::Scorer) sends such families here and counts the others as
//! before. Here the parents are split by kind and **sorted by name**, so that the rounding
//! of the regressions (which depends on the order of the columns) is the same whatever the
//! order of the data's nodes or of the parent list: a family scores the same bits in any
//! column order, and a family evicted from the cache is recomputed to the same bits.
//! A discrete node with soft weights enters a Gaussian family by its hard codes (the
//! maximum-weight state).

use crate::data::dataset::{Codes, Dataset};
use crate::score::gaussian::{
    cg_discrete_from_moments, cg_discrete_local_score, clg_from_moments, clg_local_score, Discrete,
    GaussianLocal, GaussianOptions, GaussianScoreKind,
};
use crate::score::local::ScoreKind;
use crate::score::moments::{Column, GroupMoments, MomentCache};
use crate::Result;

/// The Gaussian score of a conditional Gaussian kind (`None` for the discrete kinds).
pub fn gaussian_kind(kind: ScoreKind) -> Option<GaussianScoreKind> {
    match kind {
        ScoreKind::CgBic => Some(GaussianScoreKind::Bic),
        ScoreKind::CgAic => Some(GaussianScoreKind::Aic),
        ScoreKind::CgLogLik => Some(GaussianScoreKind::LogLik),
        _ => None,
    }
}

/// Whether the family `child | parents` has a Gaussian node.
pub fn touches_gaussian(data: &Dataset, child: usize, parents: &[usize]) -> bool {
    data.is_gaussian(child) || parents.iter().any(|&p| data.is_gaussian(p))
}

fn codes_u32(c: &Codes) -> Vec<u32> {
    match c {
        Codes::U8(v) => v.iter().map(|&x| u32::from(x)).collect(),
        Codes::U16(v) => v.iter().map(|&x| u32::from(x)).collect(),
    }
}

/// The conditional Gaussian local score of `child | parents` on `data` (any parent order):
/// [`clg_local_score`] for a Gaussian child, [`cg_discrete_local_score`] for a discrete one,
/// with the default [`GaussianOptions`].
pub fn mixed_local_score(
    data: &Dataset,
    kind: GaussianScoreKind,
    child: usize,
    parents: &[usize],
) -> Result<GaussianLocal> {
    let mut ps = parents.to_vec();
    ps.sort_by(|&a, &b| data.name(a).cmp(data.name(b)));
    let (cont, disc): (Vec<usize>, Vec<usize>) = ps.into_iter().partition(|&p| data.is_gaussian(p));
    let disc_codes: Vec<Vec<u32>> = disc.iter().map(|&p| codes_u32(data.codes(p))).collect();
    let discrete: Vec<Discrete<'_>> = disc
        .iter()
        .zip(&disc_codes)
        .map(|(&p, c)| Discrete {
            codes: c,
            cardinality: data.cardinality(p) as u32,
        })
        .collect();
    let continuous: Vec<&[f64]> = cont
        .iter()
        .flat_map(|&p| data.gaussian(p).unwrap_or(&[]).iter().map(Vec::as_slice))
        .collect();
    let opts = GaussianOptions::default();
    match data.gaussian(child) {
        Some(cols) => {
            let child_cols: Vec<&[f64]> = cols.iter().map(Vec::as_slice).collect();
            clg_local_score(kind, &child_cols, &discrete, &continuous, &opts)
        }
        None => {
            let codes = codes_u32(data.codes(child));
            let c = Discrete {
                codes: &codes,
                cardinality: data.cardinality(child) as u32,
            };
            cg_discrete_local_score(kind, c, &discrete, &continuous, &opts)
        }
    }
}

/// [`mixed_local_score`] through a [`MomentCache`] shared by a scorer and its views: the
/// family's statistics are read from the cache or computed and kept there (within its
/// budget). `base` maps this data set's node indices to the cache's (the scorer's base
/// nodes). The same bits as [`mixed_local_score`], warm cache or cold; `data`'s columns
/// are valid by construction ([`Dataset::set_gaussian`]).
pub fn mixed_local_score_cached(
    data: &Dataset,
    kind: GaussianScoreKind,
    child: usize,
    parents: &[usize],
    cache: &MomentCache,
    base: impl Fn(usize) -> u32,
) -> Result<GaussianLocal> {
    let mut ps = parents.to_vec();
    ps.sort_by(|&a, &b| data.name(a).cmp(data.name(b)));
    let (cont, disc): (Vec<usize>, Vec<usize>) = ps.into_iter().partition(|&p| data.is_gaussian(p));
    let n = data.rows();
    let opts = GaussianOptions::default();
    let group = |nodes: &[usize]| {
        let key: Vec<u32> = nodes.iter().map(|&v| base(v)).collect();
        cache.group(&key, || {
            let codes: Vec<Vec<u32>> = nodes.iter().map(|&v| codes_u32(data.codes(v))).collect();
            let discrete: Vec<Discrete<'_>> = nodes
                .iter()
                .zip(&codes)
                .map(|(&v, c)| Discrete {
                    codes: c,
                    cardinality: data.cardinality(v) as u32,
                })
                .collect();
            GroupMoments::new(n, &discrete)
        })
    };
    let columns = |v: usize| -> Vec<Column<'_>> {
        data.gaussian(v)
            .unwrap_or(&[])
            .iter()
            .enumerate()
            .map(|(k, c)| Column {
                id: (u64::from(base(v)) << 20) | k as u64,
                values: c,
            })
            .collect()
    };
    let x: Vec<Column<'_>> = cont.iter().flat_map(|&p| columns(p)).collect();
    let fill = |m: &GroupMoments, cols: &[Column<'_>]| {
        let f = m.fill(cols, cache.may_store());
        cache.stored(f.stored);
        f
    };
    // The overall variances (the ridge's unit) from the moments of all rows, the first `k`
    // columns of `f` (a fill of the ungrouped rows): the same sums as
    // `gaussian::overall_variance`.
    let scale = |f: &crate::score::moments::Filled, k: usize| -> Vec<f64> {
        (0..k)
            .map(|i| {
                let v = f.pair(0, i, i) / n as f64;
                if v > 0.0 && v.is_finite() {
                    v
                } else {
                    1.0
                }
            })
            .collect()
    };
    if data.is_gaussian(child) {
        let y = columns(child);
        let d = y.len();
        let cols: Vec<Column<'_>> = y.iter().chain(&x).copied().collect();
        let m = group(&disc)?;
        let filled = fill(&m, &cols);
        let s = if disc.is_empty() {
            scale(&filled, d)
        } else {
            scale(&fill(&*group(&[])?, &y), d)
        };
        Ok(clg_from_moments(kind, &m, &filled, d, &s, &opts))
    } else {
        let by_d = group(&disc)?;
        let mut with = disc.clone();
        with.push(child);
        let by_dx = group(&with)?;
        let (s, fill_d, fill_dx) = if x.is_empty() {
            (Vec::new(), None, None)
        } else {
            let fill_d = fill(&by_d, &x);
            let s = if disc.is_empty() {
                scale(&fill_d, x.len())
            } else {
                scale(&fill(&*group(&[])?, &x), x.len())
            };
            (s, Some(fill_d), Some(fill(&by_dx, &x)))
        };
        let q: f64 = disc.iter().map(|&v| data.cardinality(v) as f64).product();
        let stride: u64 = disc.iter().map(|&v| data.cardinality(v) as u64).product();
        Ok(cg_discrete_from_moments(
            kind,
            data.cardinality(child),
            q,
            stride,
            (&by_d, fill_d.as_ref()),
            (&by_dx, fill_dx.as_ref()),
            &s,
            &opts,
        ))
    }
}

/// The empirical conditional mutual information `I(a; b | given)` (nats) when `a` or `b` is
/// Gaussian: `(LL(c | p, given) − LL(c | given)) / N` with the child `c` chosen as in
/// [`gaussian_mutual_information`] (the same bits for `(a, b)` and `(b, a)`). At least 0.
pub fn gaussian_conditional_mutual_information(
    data: &Dataset,
    a: usize,
    b: usize,
    given: &[usize],
) -> f64 {
    let (child, parent) = match (data.is_gaussian(a), data.is_gaussian(b)) {
        (true, false) => (a, b),
        (false, true) => (b, a),
        _ if data.name(a) <= data.name(b) => (a, b),
        _ => (b, a),
    };
    let mut with: Vec<usize> = given.to_vec();
    with.push(parent);
    let ll = |ps: &[usize]| {
        mixed_local_score(data, GaussianScoreKind::LogLik, child, ps).map(|l| l.log_lik)
    };
    match (ll(&with), ll(given)) {
        (Ok(w), Ok(wo)) if data.rows() > 0 => ((w - wo) / data.rows() as f64).max(0.0),
        _ => 0.0,
    }
}

/// The empirical mutual information of `a` and `b` (nats) when one of them is Gaussian:
/// `(LL(c | p) − LL(c)) / N` with the maximised conditional Gaussian log-likelihoods, the
/// child `c` being the Gaussian one of a mixed pair and the one with the smaller name of a
/// Gaussian pair, so that the value is the same bits for `(a, b)` and `(b, a)`. At least 0.
pub fn gaussian_mutual_information(data: &Dataset, a: usize, b: usize) -> f64 {
    gaussian_conditional_mutual_information(data, a, b, &[])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::dataset::GAUSSIAN_STATE;

    /// A discrete `T` and Gaussian `Y = 2·[T = b] + noise` and `Z = Y + noise`, 200 rows.
    pub(crate) fn mixed_data() -> Dataset {
        let n = 200;
        let t: Vec<usize> = (0..n).map(|i| (i * 7 % 3).min(1)).collect();
        let noise = |i: usize, k: f64| ((i as f64 * k).sin() * 43758.5453).fract() - 0.5;
        let y: Vec<f64> = (0..n).map(|i| 2.0 * t[i] as f64 + noise(i, 1.3)).collect();
        let z: Vec<f64> = (0..n).map(|i| y[i] + 0.5 * noise(i, 2.9)).collect();
        let mut d = Dataset::new(
            vec!["T".into(), "Y".into(), "Z".into()],
            vec![
                vec!["a".into(), "b".into()],
                vec![GAUSSIAN_STATE.into()],
                vec![GAUSSIAN_STATE.into()],
            ],
            vec![t, vec![0; n], vec![0; n]],
        )
        .unwrap();
        d.set_gaussian(1, vec![y]).unwrap();
        d.set_gaussian(2, vec![z]).unwrap();
        d
    }

    #[test]
    fn scores_do_not_depend_on_the_parent_order_or_the_node_order() {
        let d = mixed_data();
        let g = GaussianScoreKind::Bic;
        let a = mixed_local_score(&d, g, 2, &[0, 1]).unwrap().score;
        let b = mixed_local_score(&d, g, 2, &[1, 0]).unwrap().score;
        assert_eq!(a.to_bits(), b.to_bits());
        let p = d.select_nodes(&[2, 1, 0]);
        let c = mixed_local_score(&p, g, 0, &[2, 1]).unwrap().score;
        assert_eq!(a.to_bits(), c.to_bits());
        // A Gaussian child of a discrete parent is the CLG score on the split columns.
        let y = d.gaussian(1).unwrap()[0].clone();
        let codes: Vec<u32> = (0..d.rows()).map(|r| d.codes(0).get(r) as u32).collect();
        let direct = clg_local_score(
            g,
            &[&y],
            &[Discrete {
                codes: &codes,
                cardinality: 2,
            }],
            &[],
            &GaussianOptions::default(),
        )
        .unwrap();
        assert_eq!(mixed_local_score(&d, g, 1, &[0]).unwrap(), direct);
    }

    /// Four discrete nodes (2, 3, 4 states, one with an unused state) and three Gaussian
    /// ones (1, 2 and 3 dimensions, correlated with the discrete ones), 300 rows.
    fn wide_data() -> Dataset {
        let n = 300;
        let noise = |i: usize, k: f64| ((i as f64 * k).sin() * 43758.5453).fract() - 0.5;
        let a: Vec<usize> = (0..n).map(|i| i * 7 % 2).collect();
        let b: Vec<usize> = (0..n).map(|i| (i * 5 + a[i]) % 3).collect();
        let c: Vec<usize> = (0..n).map(|i| (i * 11 + b[i]) % 3).collect(); // of 4 states
        let g1: Vec<f64> = (0..n).map(|i| a[i] as f64 + noise(i, 1.1)).collect();
        let g2: Vec<Vec<f64>> = (0..2)
            .map(|k| {
                (0..n)
                    .map(|i| {
                        0.7 * g1[i] - b[i] as f64 * (k as f64 + 0.5) + noise(i, 2.3 + k as f64)
                    })
                    .collect()
            })
            .collect();
        let g3: Vec<Vec<f64>> = (0..3)
            .map(|k| {
                (0..n)
                    .map(|i| g2[k % 2][i] * 0.3 + c[i] as f64 + 100.0 + noise(i, 3.7 + k as f64))
                    .collect()
            })
            .collect();
        let d4: Vec<usize> = (0..n).map(|i| usize::from(g1[i] > 0.5)).collect();
        let g = || vec![GAUSSIAN_STATE.to_string()];
        let mut d = Dataset::new(
            ["A", "B", "C", "G1", "G2", "G3", "D"]
                .map(String::from)
                .to_vec(),
            vec![
                vec!["a0".into(), "a1".into()],
                vec!["b0".into(), "b1".into(), "b2".into()],
                vec!["c0".into(), "c1".into(), "c2".into(), "c3".into()],
                g(),
                g(),
                g(),
                vec!["d0".into(), "d1".into()],
            ],
            vec![a, b, c, vec![0; n], vec![0; n], vec![0; n], d4],
        )
        .unwrap();
        d.set_gaussian(3, vec![g1]).unwrap();
        d.set_gaussian(4, g2).unwrap();
        d.set_gaussian(5, g3).unwrap();
        d
    }

    #[test]
    fn cached_moments_give_the_direct_scores_bit_for_bit_warm_cold_and_in_views() {
        let d = wide_data();
        let nodes: Vec<usize> = (0..d.n()).collect();
        // Every family of up to three parents that touches a Gaussian node.
        let mut families = Vec::new();
        for child in 0..d.n() {
            let others: Vec<usize> = nodes.iter().copied().filter(|&v| v != child).collect();
            for mask in 0u32..(1 << others.len()) {
                let ps: Vec<usize> = (0..others.len())
                    .filter(|&i| mask >> i & 1 == 1)
                    .map(|i| others[i])
                    .collect();
                if ps.len() <= 3 && touches_gaussian(&d, child, &ps) {
                    families.push((child, ps));
                }
            }
        }
        assert!(families.len() > 150, "{}", families.len());
        let g = GaussianScoreKind::Bic;
        let cache = MomentCache::default();
        // A view in reverse node order shares the cache through its base map.
        let order: Vec<usize> = (0..d.n()).rev().collect();
        let view = d.select_nodes(&order);
        for pass in 0..2 {
            for (child, ps) in &families {
                let direct = mixed_local_score(&d, g, *child, ps).unwrap();
                let cached =
                    mixed_local_score_cached(&d, g, *child, ps, &cache, |v| v as u32).unwrap();
                assert_eq!(direct, cached, "pass {pass}: {child} | {ps:?}");
                let to_view = |v: usize| order.iter().position(|&u| u == v).unwrap();
                let vps: Vec<usize> = ps.iter().map(|&p| to_view(p)).collect();
                let in_view =
                    mixed_local_score_cached(&view, g, to_view(*child), &vps, &cache, |v| {
                        order[v] as u32
                    })
                    .unwrap();
                assert_eq!(direct.score.to_bits(), in_view.score.to_bits());
            }
        }
        // A cache with no room computes the same bits and keeps nothing new.
        let tiny = MomentCache::with_budget(0);
        for (child, ps) in families.iter().take(40) {
            let direct = mixed_local_score(&d, g, *child, ps).unwrap();
            let cached = mixed_local_score_cached(&d, g, *child, ps, &tiny, |v| v as u32).unwrap();
            assert_eq!(direct, cached);
        }
        assert!(tiny.held() <= d.rows(), "{}", tiny.held());
    }

    #[test]
    fn mutual_information_is_symmetric_and_finds_the_dependence() {
        let d = mixed_data();
        for (a, b) in [(0, 1), (1, 2), (0, 2)] {
            let ab = gaussian_mutual_information(&d, a, b);
            assert_eq!(
                ab.to_bits(),
                gaussian_mutual_information(&d, b, a).to_bits()
            );
            assert!(ab > 0.1, "MI({a},{b}) = {ab}");
        }
        // Y and Z are close to linear: MI = −½ ln(1 − ρ²) of the sample correlation.
        let (y, z) = (&d.gaussian(1).unwrap()[0], &d.gaussian(2).unwrap()[0]);
        let n = y.len() as f64;
        let (my, mz) = (y.iter().sum::<f64>() / n, z.iter().sum::<f64>() / n);
        let sxy: f64 = y.iter().zip(z).map(|(a, b)| (a - my) * (b - mz)).sum();
        let sxx: f64 = y.iter().map(|a| (a - my).powi(2)).sum();
        let syy: f64 = z.iter().map(|b| (b - mz).powi(2)).sum();
        let rho2 = sxy * sxy / (sxx * syy);
        let mi = gaussian_mutual_information(&d, 1, 2);
        assert!(
            (mi + 0.5 * (1.0 - rho2).ln()).abs() < 1e-9,
            "{mi} vs {rho2}"
        );
        // Given Y, Z carries little more about T (T -> Y -> Z), far less than Y about T.
        let cmi = gaussian_conditional_mutual_information(&d, 0, 2, &[1]);
        assert!(cmi < 0.05 * gaussian_mutual_information(&d, 0, 1), "{cmi}");
        assert_eq!(
            cmi.to_bits(),
            gaussian_conditional_mutual_information(&d, 2, 0, &[1]).to_bits()
        );
    }
}
