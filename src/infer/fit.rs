//! Parameter fitting: the CPTs of a DAG over a data set's nodes.
//!
//! For child `i` with `r` states, parent configuration `j` (of `q`) and counts `n_ijk`
//! (fractional for soft data, see [`crate::score::family_counts`]):
//! - [`Prior::Mle`]: `θ_ijk = n_ijk / n_ij`;
//! - [`Prior::BDeu`]: `θ_ijk = (n_ijk + α) / (n_ij + r α)` with `α = ess / (r q)`;
//! - [`Prior::PseudoCount`]: the same with a constant `α`.
//!
//! A parent configuration never seen in the data (`n_ij = 0`) gets the uniform distribution
//! (which is also what any of the symmetric priors gives); [`Fitted::unseen`] counts them.
//!
//! Counts come from [`crate::score::family_counts`] for tables up to 65 536 cells (dense,
//! first parent fastest, converted here to the CPT layout, last parent fastest); larger
//! families are counted directly in the CPT layout, since the CPT has all `q` rows anyway.

use serde::{Deserialize, Serialize};

use crate::data::dataset::Dataset;
use crate::network::bayesnet::{BayesNet, Cpt, Variable};
use crate::network::dag::Dag;
use crate::score::family_counts;
use crate::{Error, Result};

/// Largest CPT (entries) that fitting will build.
pub const MAX_CPT_ENTRIES: f64 = (1u64 << 26) as f64;

/// Tables up to this many cells are counted by `family_counts` (always dense there).
const FAMILY_COUNTS_DENSE: f64 = 65_536.0;

/// The prior of parameter fitting.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Prior {
    /// Maximum likelihood (no prior).
    Mle,
    /// BDeu: a Dirichlet with `α_ijk = ess / (r q)`.
    BDeu {
        /// Equivalent sample size.
        ess: f64,
    },
    /// A constant pseudo-count `α` per cell (α = 1: Laplace smoothing, the K2 prior).
    PseudoCount {
        /// The pseudo-count.
        alpha: f64,
    },
}

impl Prior {
    /// Parses `mle`, `bdeu` / `bdeu:ESS` (default ESS 1) or `k:ALPHA` (a pseudo-count;
    /// `laplace` is `k:1`).
    pub fn parse(s: &str) -> Result<Prior> {
        let lower = s.trim().to_ascii_lowercase();
        let (name, arg) = match lower.split_once(':') {
            Some((a, b)) => (a.trim().to_string(), Some(b.trim().to_string())),
            None => (lower.clone(), None),
        };
        let bad = || Error::Unknown {
            kind: "prior",
            name: s.to_string(),
            hint: Some("use mle, bdeu[:ESS] or k:ALPHA".into()),
        };
        let number = |a: Option<String>, default: Option<f64>, what: &str| -> Result<f64> {
            let x = match (a, default) {
                (Some(a), _) => a.parse::<f64>().map_err(|_| bad())?,
                (None, Some(d)) => d,
                (None, None) => return Err(bad()),
            };
            if !(x.is_finite() && x > 0.0) {
                return Err(Error::param("prior", what, x, "a positive number"));
            }
            Ok(x)
        };
        match name.as_str() {
            "mle" | "ml" if arg.is_none() => Ok(Prior::Mle),
            "bdeu" => Ok(Prior::BDeu {
                ess: number(arg, Some(1.0), "BDeu equivalent sample size")?,
            }),
            "k" => Ok(Prior::PseudoCount {
                alpha: number(arg, None, "pseudo-count")?,
            }),
            "laplace" if arg.is_none() => Ok(Prior::PseudoCount { alpha: 1.0 }),
            _ => Err(bad()),
        }
    }
}

impl std::fmt::Display for Prior {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Prior::Mle => write!(f, "mle"),
            Prior::BDeu { ess } => write!(f, "bdeu:{ess}"),
            Prior::PseudoCount { alpha } => write!(f, "k:{alpha}"),
        }
    }
}

/// A fitted network and what fitting noticed.
#[derive(Debug, Clone, PartialEq)]
pub struct Fitted {
    /// The network: the data's nodes and states, the DAG, fitted CPTs (parents sorted).
    pub net: BayesNet,
    /// Per node: parent configurations never seen in the data (given the uniform distribution).
    pub unseen: Vec<usize>,
}

/// Fits the CPTs of `dag` (over `data`'s nodes, same indices) with `prior`. The network is
/// named `fitted`.
pub fn fit(data: &Dataset, dag: &Dag, prior: Prior) -> Result<Fitted> {
    let n = data.n();
    if dag.n() != n {
        return Err(Error::inconsistent(format!(
            "the DAG has {} nodes but the data have {n}",
            dag.n()
        )));
    }
    check_prior(prior)?;
    let mut cpts = Vec::with_capacity(n);
    let mut unseen = Vec::with_capacity(n);
    for v in 0..n {
        let parents = dag.parents(v).to_vec();
        let (values, missing) = fit_cpt(data, v, &parents, prior)?;
        unseen.push(missing.len());
        cpts.push(Cpt { parents, values });
    }
    let variables = (0..n)
        .map(|v| Variable::new(data.name(v), data.states(v).to_vec()))
        .collect();
    let net = BayesNet::new("fitted", variables, cpts)?;
    Ok(Fitted { net, unseen })
}

/// An error unless the prior's parameter is positive and finite.
pub(crate) fn check_prior(prior: Prior) -> Result<()> {
    match prior {
        Prior::BDeu { ess: a } | Prior::PseudoCount { alpha: a } if !(a.is_finite() && a > 0.0) => {
            Err(Error::bad_param(format!(
                "prior {prior}: the parameter must be positive"
            )))
        }
        _ => Ok(()),
    }
}

/// The CPT of `v` given `parents` (in this order, the last fastest) with `prior` (the
/// module doc's estimators), and the configurations never seen (given the uniform row).
pub(crate) fn fit_cpt(
    data: &Dataset,
    v: usize,
    parents: &[usize],
    prior: Prior,
) -> Result<(Vec<f64>, Vec<usize>)> {
    let r = data.cardinality(v);
    let qf: f64 = parents
        .iter()
        .map(|&p| data.cardinality(p) as f64)
        .product();
    if qf * r as f64 > MAX_CPT_ENTRIES {
        return Err(Error::too_large(format!(
            "the probability table of '{}' would have {:.3e} entries ({} parents); the limit is {MAX_CPT_ENTRIES:.3e}",
            data.name(v),
            qf * r as f64,
            parents.len()
        )));
    }
    let counts = cpt_counts(data, v, parents);
    Ok(cpt_from_counts(&counts, r, qf, prior))
}

/// The CPT (the module doc's estimators) from counts in the CPT layout (`config * r +
/// state`, `qf` configurations), and the configurations never seen (given the uniform row).
pub(crate) fn cpt_from_counts(
    counts: &[f64],
    r: usize,
    qf: f64,
    prior: Prior,
) -> (Vec<f64>, Vec<usize>) {
    let q = qf as usize;
    let mut values = Vec::with_capacity(q * r);
    let mut missing = Vec::new();
    for (c, row) in counts.chunks_exact(r).enumerate() {
        let nij: f64 = row.iter().sum();
        if nij <= 0.0 {
            missing.push(c);
        }
        match prior {
            Prior::Mle if nij > 0.0 => values.extend(row.iter().map(|&x| x / nij)),
            Prior::Mle => values.extend(std::iter::repeat_n(1.0 / r as f64, r)),
            Prior::BDeu { ess } => {
                let a = ess / (r as f64 * qf);
                let d = nij + r as f64 * a;
                values.extend(row.iter().map(|&x| (x + a) / d));
            }
            Prior::PseudoCount { alpha } => {
                let d = nij + r as f64 * alpha;
                values.extend(row.iter().map(|&x| (x + alpha) / d));
            }
        }
    }
    (values, missing)
}

/// Counts of `child | parents` in the CPT layout (`config * r + state`, last parent fastest),
/// all `q` configurations.
pub(crate) fn cpt_counts(data: &Dataset, child: usize, parents: &[usize]) -> Vec<f64> {
    let r = data.cardinality(child);
    let pc: Vec<usize> = parents.iter().map(|&p| data.cardinality(p)).collect();
    let q: usize = pc.iter().product();
    if ((q * r) as f64) <= FAMILY_COUNTS_DENSE {
        let fc = family_counts(data, child, parents);
        if fc.table.len() == q * r {
            // Dense, first parent fastest: walk its configurations with an odometer that
            // advances the first parent first, tracking the CPT configuration index.
            let cs = crate::infer::jtree::strides(&pc);
            let mut out = vec![0.0; q * r];
            let mut state = vec![0usize; pc.len()];
            let mut cfg = 0usize;
            for row in fc.table.chunks_exact(r) {
                out[cfg * r..(cfg + 1) * r].copy_from_slice(row);
                for k in 0..pc.len() {
                    state[k] += 1;
                    cfg += cs[k];
                    if state[k] < pc[k] {
                        break;
                    }
                    cfg -= cs[k] * pc[k];
                    state[k] = 0;
                }
            }
            return out;
        }
    }
    direct_counts(data, child, parents)
}

/// Counts directly in the CPT layout (hard and soft members).
fn direct_counts(data: &Dataset, child: usize, parents: &[usize]) -> Vec<f64> {
    let r = data.cardinality(child);
    let pc: Vec<usize> = parents.iter().map(|&p| data.cardinality(p)).collect();
    let q: usize = pc.iter().product();
    let cs = crate::infer::jtree::strides(&pc);
    // (member, stride in the table)
    let members: Vec<(usize, usize)> = parents
        .iter()
        .zip(&cs)
        .map(|(&p, &s)| (p, s * r))
        .chain(std::iter::once((child, 1)))
        .collect();
    let mut out = vec![0.0; q * r];
    let mut cur: Vec<(usize, f64)> = Vec::new();
    let mut next: Vec<(usize, f64)> = Vec::new();
    for row in 0..data.rows() {
        cur.clear();
        cur.push((0, 1.0));
        for &(m, s) in &members {
            match data.soft(m) {
                None => {
                    let off = data.codes(m).get(row) * s;
                    for c in cur.iter_mut() {
                        c.0 += off;
                    }
                }
                Some(w) => {
                    next.clear();
                    for &(o, x) in &cur {
                        for (st, &y) in w.row(row).iter().enumerate() {
                            if y > 0.0 {
                                next.push((o + st * s, x * y));
                            }
                        }
                    }
                    std::mem::swap(&mut cur, &mut next);
                }
            }
        }
        for &(o, x) in &cur {
            out[o] += x;
        }
    }
    out
}

/// Log-likelihood `Σ_rows ln P(row)` of `net` on `data` (columns matched by name, states must
/// be the network's; hard codes are used, soft weights ignored). `-inf` when some row has
/// probability zero.
pub fn log_likelihood(net: &BayesNet, data: &Dataset) -> Result<f64> {
    let n = net.n();
    let mut cols = Vec::with_capacity(n);
    for v in 0..n {
        let var = &net.variables[v];
        let c = data.require(&var.name)?;
        if data.states(c) != var.states.as_slice() {
            return Err(Error::inconsistent(format!(
                "node '{}': the data's states differ from the network's",
                var.name
            )));
        }
        cols.push(c);
    }
    let card = net.cardinalities();
    // An exact, order-free sum, so that the value does not depend on the order of the
    // network's nodes (ARCHITECTURE.md, "Determinism and column-order invariance").
    let mut ll = crate::score::sum::OrderFreeSum::new();
    for row in 0..data.rows() {
        for v in 0..n {
            let cpt = &net.cpts[v];
            let mut cfg = 0;
            for &p in &cpt.parents {
                cfg = cfg * card[p] + data.codes(cols[p]).get(row);
            }
            ll.add(cpt.values[cfg * card[v] + data.codes(cols[v]).get(row)].ln());
        }
    }
    Ok(ll.value())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn data() -> Dataset {
        // A (2), B (3), C (2); C has parents A, B.
        Dataset::new(
            vec!["A".into(), "B".into(), "C".into()],
            vec![
                vec!["a0".into(), "a1".into()],
                vec!["b0".into(), "b1".into(), "b2".into()],
                vec!["c0".into(), "c1".into()],
            ],
            vec![
                vec![0, 0, 1, 1, 1, 0, 1],
                vec![0, 1, 2, 2, 0, 0, 2],
                vec![1, 0, 1, 0, 1, 1, 1],
            ],
        )
        .unwrap()
    }

    #[test]
    fn prior_parses() {
        assert_eq!(Prior::parse("mle").unwrap(), Prior::Mle);
        assert_eq!(Prior::parse("BDeu:10").unwrap(), Prior::BDeu { ess: 10.0 });
        assert_eq!(Prior::parse("bdeu").unwrap(), Prior::BDeu { ess: 1.0 });
        assert_eq!(
            Prior::parse("k:0.5").unwrap(),
            Prior::PseudoCount { alpha: 0.5 }
        );
        assert!(Prior::parse("k").is_err());
        assert!(Prior::parse("bdeu:-2").is_err());
        assert!(Prior::parse("mle:3").is_err());
        assert!(Prior::parse("bayes").is_err());
        let p = Prior::BDeu { ess: 2.5 };
        assert_eq!(Prior::parse(&p.to_string()).unwrap(), p);
        let ron = ron::to_string(&p).unwrap();
        assert_eq!(ron::from_str::<Prior>(&ron).unwrap(), p);
    }

    #[test]
    fn mle_and_bdeu_by_hand() {
        let d = data();
        let dag = Dag::from_edges(3, &[(0, 2), (1, 2)]).unwrap();
        let f = fit(&d, &dag, Prior::Mle).unwrap();
        // A: 3 x a0, 4 x a1.
        assert_eq!(f.net.cpts[0].values, vec![3.0 / 7.0, 4.0 / 7.0]);
        // C | A, B (CPT parents [A, B], B fastest). Rows (a,b): c
        // (0,0): 1,1 -> c1 x2 ; (0,1): c0 ; (1,2): c1, c0, c1 ; (1,0): c1.
        let c = &f.net.cpts[2];
        assert_eq!(c.parents, vec![0, 1]);
        assert_eq!(c.row(0, 2), &[0.0, 1.0]); // a0 b0
        assert_eq!(c.row(1, 2), &[1.0, 0.0]); // a0 b1
        assert_eq!(c.row(2, 2), &[0.5, 0.5]); // a0 b2 unseen -> uniform
        assert_eq!(c.row(3, 2), &[0.0, 1.0]); // a1 b0
        assert_eq!(c.row(4, 2), &[0.5, 0.5]); // a1 b1 unseen
        let r5 = c.row(5, 2);
        assert!((r5[0] - 1.0 / 3.0).abs() < 1e-15 && (r5[1] - 2.0 / 3.0).abs() < 1e-15);
        assert_eq!(f.unseen, vec![0, 0, 2]);
        // BDeu ess = 12: α = 12 / (2 * 6) = 1 for C.
        let f = fit(&d, &dag, Prior::BDeu { ess: 12.0 }).unwrap();
        let r5 = f.net.cpts[2].row(5, 2);
        assert!((r5[0] - 2.0 / 5.0).abs() < 1e-15 && (r5[1] - 3.0 / 5.0).abs() < 1e-15);
        // A: α = 12 / 2 = 6: (3 + 6) / (7 + 12).
        assert!((f.net.cpts[0].values[0] - 9.0 / 19.0).abs() < 1e-15);
        let f = fit(&d, &dag, Prior::PseudoCount { alpha: 0.5 }).unwrap();
        assert!((f.net.cpts[0].values[0] - 3.5 / 8.0).abs() < 1e-15);
    }

    #[test]
    fn direct_counting_agrees_with_family_counts_hard_and_soft() {
        let mut d = data();
        for parents in [vec![], vec![0], vec![1], vec![0, 1], vec![1, 0]] {
            assert_eq!(cpt_counts(&d, 2, &parents), direct_counts(&d, 2, &parents));
        }
        let w = ndarray::array![
            [0.2, 0.5, 0.3],
            [1.0, 0.0, 0.0],
            [0.1, 0.1, 0.8],
            [0.0, 0.4, 0.6],
            [0.3, 0.3, 0.4],
            [0.9, 0.05, 0.05],
            [0.0, 0.0, 1.0]
        ];
        d.set_soft(1, w).unwrap();
        for parents in [vec![1], vec![0, 1], vec![1, 0]] {
            let a = cpt_counts(&d, 2, &parents);
            let b = direct_counts(&d, 2, &parents);
            for (x, y) in a.iter().zip(&b) {
                assert!((x - y).abs() < 1e-12, "{a:?} {b:?}");
            }
        }
        let a = cpt_counts(&d, 1, &[0, 2]);
        assert!((a.iter().sum::<f64>() - 7.0).abs() < 1e-12);
    }

    #[test]
    fn huge_family_is_counted_directly() {
        // Child with 5 parents of 10 states: q = 100 000, r = 2, 200 000 cells (> 65 536).
        let rows = 300;
        let mut x: u64 = 99;
        let mut next = |m: u64| {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((x >> 33) % m) as usize
        };
        let mut codes: Vec<Vec<usize>> = (0..5)
            .map(|_| (0..rows).map(|_| next(10)).collect())
            .collect();
        codes.push((0..rows).map(|_| next(2)).collect());
        let mut states: Vec<Vec<String>> = vec![(0..10).map(|s| s.to_string()).collect(); 5];
        states.push(vec!["a".into(), "b".into()]);
        let names = (0..6).map(|i| format!("X{i}")).collect();
        let d = Dataset::new(names, states, codes.clone()).unwrap();
        let edges: Vec<(usize, usize)> = (0..5).map(|p| (p, 5)).collect();
        let dag = Dag::from_edges(6, &edges).unwrap();
        let f = fit(&d, &dag, Prior::Mle).unwrap();
        let mut seen = std::collections::BTreeMap::new();
        for row in 0..rows {
            let cfg = (0..5).fold(0, |acc, p| acc * 10 + codes[p][row]);
            seen.entry(cfg).or_insert([0.0, 0.0])[codes[5][row]] += 1.0;
        }
        assert_eq!(f.unseen[5], 100_000 - seen.len());
        let cpt = &f.net.cpts[5];
        for (&cfg, c) in &seen {
            let n = c[0] + c[1];
            assert_eq!(cpt.row(cfg, 2), &[c[0] / n, c[1] / n]);
        }
    }

    #[test]
    fn one_hot_soft_weights_fit_like_hard_codes() {
        let hard = data();
        let mut soft = data();
        let w = ndarray::Array2::from_shape_fn((7, 3), |(r, s)| {
            if hard.codes(1).get(r) == s {
                1.0
            } else {
                0.0
            }
        });
        soft.set_soft(1, w).unwrap();
        let dag = Dag::from_edges(3, &[(0, 2), (1, 2), (0, 1)]).unwrap();
        let a = fit(&hard, &dag, Prior::BDeu { ess: 2.0 }).unwrap();
        let b = fit(&soft, &dag, Prior::BDeu { ess: 2.0 }).unwrap();
        assert_eq!(a, b);
    }

    #[test]
    fn log_likelihood_by_hand() {
        let d = data();
        let dag = Dag::from_edges(3, &[(0, 2)]).unwrap();
        let f = fit(&d, &dag, Prior::Mle).unwrap();
        let ll = log_likelihood(&f.net, &d).unwrap();
        // A: 3 ln 3/7 + 4 ln 4/7; B: 3 ln 3/7 + 1 ln 1/7 + 3 ln 3/7;
        // C|a0 (c1,c0,c1): 2 ln 2/3 + ln 1/3; C|a1 (c1,c0,c1,c1): 3 ln 3/4 + ln 1/4.
        let l = |x: f64| x.ln();
        let want = 3.0 * l(3.0 / 7.0)
            + 4.0 * l(4.0 / 7.0)
            + 6.0 * l(3.0 / 7.0)
            + l(1.0 / 7.0)
            + 2.0 * l(2.0 / 3.0)
            + l(1.0 / 3.0)
            + 3.0 * l(0.75)
            + l(0.25);
        assert!((ll - want).abs() < 1e-12, "{ll} {want}");
    }
}
