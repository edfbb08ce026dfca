//! Decomposable local scores (natural log, higher is better), as bnlearn and pgmpy define them.
//!
//! For a family with child states `r`, declared parent configurations `q`, counts `n_ijk`,
//! `n_ij = Σ_k n_ijk` and sample size `N`:
//! - LL   = Σ_jk n_ijk ln(n_ijk / n_ij)
//! - BIC  = LL − ½ ln N · (r − 1) q
//! - AIC  = LL − (r − 1) q
//! - K2   = Σ_j [ lnΓ(r) − lnΓ(n_ij + r) + Σ_k lnΓ(n_ijk + 1) ]            (every α = 1)
//! - BDeu = Σ_j [ lnΓ(α_j) − lnΓ(α_j + n_ij) + Σ_k (lnΓ(α_jk + n_ijk) − lnΓ(α_jk)) ],
//!   α_j = ess / q, α_jk = ess / (r q)
//!
//! Configurations with `n_ij = 0` add nothing to any of them, so sparse tables (only observed
//! configurations) give the same values as dense ones.

use serde::{Deserialize, Serialize};
use statrs::function::gamma::ln_gamma;

use crate::score::counts::FamilyCounts;
use crate::score::sum::OrderFreeSum;
use crate::{Error, Result};

/// Which score to use.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum ScoreKind {
    /// Log-likelihood (no penalty).
    LogLik,
    /// Bayesian information criterion.
    Bic,
    /// Akaike information criterion.
    Aic,
    /// Cooper-Herskovits K2 (Dirichlet with α = 1).
    K2,
    /// Bayesian Dirichlet equivalent uniform with an equivalent sample size.
    BDeu {
        /// Equivalent sample size (imaginary sample size).
        ess: f64,
    },
    /// The conditional Gaussian BIC for data with Gaussian nodes (`cg-bic`): the CLG score of
    /// Gaussian children and the Andrews–Ramsey–Cooper score of discrete ones
    /// ([`crate::score::gaussian`]); on a family of discrete nodes only it is [`ScoreKind::Bic`].
    CgBic,
    /// The conditional Gaussian AIC (`cg-aic`); [`ScoreKind::Aic`] on discrete families.
    CgAic,
    /// The conditional Gaussian log-likelihood (`cg-ll`); [`ScoreKind::LogLik`] on discrete
    /// families.
    CgLogLik,
}

impl ScoreKind {
    /// Parses `bic`, `aic`, `k2`, `ll`, `bdeu` or `bdeu:ESS` (default ESS 1, as bnlearn's `iss`).
    pub fn parse(s: &str) -> Result<ScoreKind> {
        let lower = s.trim().to_ascii_lowercase();
        let (name, arg) = match lower.split_once(':') {
            Some((a, b)) => (a.to_string(), Some(b.to_string())),
            None => (lower.clone(), None),
        };
        let bad = || Error::Unknown {
            kind: "score",
            name: s.to_string(),
            hint: Some(
                "use bic, aic, k2, ll, bdeu[:ESS], or cg-bic, cg-aic, cg-ll for Gaussian nodes"
                    .into(),
            ),
        };
        let kind = match name.as_str() {
            "ll" | "loglik" | "log-likelihood" => ScoreKind::LogLik,
            "bic" => ScoreKind::Bic,
            "aic" => ScoreKind::Aic,
            "k2" => ScoreKind::K2,
            "cg-bic" | "bic-cg" | "bic-g" => ScoreKind::CgBic,
            "cg-aic" | "aic-cg" | "aic-g" => ScoreKind::CgAic,
            "cg-ll" | "cg-loglik" => ScoreKind::CgLogLik,
            "bdeu" => {
                let ess = match arg.as_deref() {
                    None => 1.0,
                    Some(a) => a.parse::<f64>().map_err(|_| bad())?,
                };
                if !(ess.is_finite() && ess > 0.0) {
                    return Err(Error::param(
                        "bdeu",
                        "equivalent sample size",
                        ess,
                        "a positive number",
                    ));
                }
                return Ok(ScoreKind::BDeu { ess });
            }
            _ => return Err(bad()),
        };
        if arg.is_some() {
            return Err(bad());
        }
        Ok(kind)
    }

    /// Short name used in output (`bic`, `bdeu`, ...).
    pub fn name(&self) -> &'static str {
        match self {
            ScoreKind::LogLik => "ll",
            ScoreKind::Bic => "bic",
            ScoreKind::Aic => "aic",
            ScoreKind::K2 => "k2",
            ScoreKind::BDeu { .. } => "bdeu",
            ScoreKind::CgBic => "cg-bic",
            ScoreKind::CgAic => "cg-aic",
            ScoreKind::CgLogLik => "cg-ll",
        }
    }

    /// Whether this is a conditional Gaussian kind (`cg-bic`, `cg-aic`, `cg-ll`).
    pub fn is_conditional_gaussian(&self) -> bool {
        matches!(
            self,
            ScoreKind::CgBic | ScoreKind::CgAic | ScoreKind::CgLogLik
        )
    }

    /// The kind that scores a family of discrete nodes only: the discrete counterpart of a
    /// conditional Gaussian kind, else the kind itself.
    pub fn discrete(&self) -> ScoreKind {
        match self {
            ScoreKind::CgBic => ScoreKind::Bic,
            ScoreKind::CgAic => ScoreKind::Aic,
            ScoreKind::CgLogLik => ScoreKind::LogLik,
            k => *k,
        }
    }

    /// The conditional Gaussian kind of the same penalty, for data with Gaussian nodes:
    /// `bic` → `cg-bic`, `aic` → `cg-aic`, `ll` → `cg-ll`; `None` for K2 and BDeu, which have
    /// no Gaussian counterpart here.
    pub fn for_gaussian(&self) -> Option<ScoreKind> {
        match self {
            ScoreKind::Bic | ScoreKind::CgBic => Some(ScoreKind::CgBic),
            ScoreKind::Aic | ScoreKind::CgAic => Some(ScoreKind::CgAic),
            ScoreKind::LogLik | ScoreKind::CgLogLik => Some(ScoreKind::CgLogLik),
            ScoreKind::K2 | ScoreKind::BDeu { .. } => None,
        }
    }

    /// The kind that scores `data`: on data with Gaussian nodes `bic`, `aic` and `ll` are
    /// their conditional Gaussian counterparts (`cg-bic`, `cg-aic`, `cg-ll`), and K2 and
    /// BDeu are an error naming the node ([`ScoreKind::check_data`]); otherwise the kind
    /// itself.
    pub fn for_data(&self, data: &crate::data::dataset::Dataset) -> Result<ScoreKind> {
        if !data.has_gaussian() {
            return Ok(*self);
        }
        match self.for_gaussian() {
            Some(k) => Ok(k),
            None => self.check_data(data).map(|_| *self),
        }
    }

    /// Checks that this kind can score `data`: with Gaussian nodes it must be a conditional
    /// Gaussian kind (the error names the node and the kind to use).
    pub fn check_data(&self, data: &crate::data::dataset::Dataset) -> Result<()> {
        if self.is_conditional_gaussian() {
            return Ok(());
        }
        match data.gaussian_nodes().first() {
            None => Ok(()),
            Some(&v) => Err(Error::bad_param(format!(
                "score {self} cannot score Gaussian node '{}': use {}",
                data.name(v),
                match self.for_gaussian() {
                    Some(k) => format!("{k} (the conditional Gaussian {})", self.name()),
                    None => "cg-bic, cg-aic or cg-ll".to_string(),
                }
            ))),
        }
    }
}

impl std::fmt::Display for ScoreKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ScoreKind::BDeu { ess } => write!(f, "bdeu:{ess}"),
            other => write!(f, "{}", other.name()),
        }
    }
}

/// Log-likelihood of a family's counts.
///
/// The per-configuration terms are added with [`OrderFreeSum`], so the value does not
/// depend on the order of the parents (which orders the configurations) nor on whether the
/// table is dense or sparse: the same family read in any column order scores the same bits.
pub fn log_likelihood(c: &FamilyCounts) -> f64 {
    let table = LN_TABLE.load(std::sync::atomic::Ordering::Relaxed);
    let ln = ln_counts();
    // A count's logarithm: from the table for whole counts below its length (the same
    // bits: the table holds `(k as f64).ln()`), else computed.
    let log = |x: f64| -> f64 {
        let k = x as usize;
        if table && k < LN_COUNTS && k as f64 == x {
            ln[k]
        } else {
            x.ln()
        }
    };
    let mut ll = OrderFreeSum::new();
    for row in c.rows() {
        let nij: f64 = row.sum();
        if nij <= 0.0 {
            continue;
        }
        let ln_nij = log(nij);
        let mut t = 0.0;
        for (_, n) in row.nonzero() {
            if n > 0.0 {
                t += n * (log(n) - ln_nij);
            }
        }
        ll.add(t);
    }
    ll.value()
}

/// Whole counts below this have their logarithm looked up ([`ln_counts`]): 64 KiB, most
/// cells and many configurations of the families a search scores.
const LN_COUNTS: usize = 8192;

/// `ln_counts()[k]` is `(k as f64).ln()`, computed once.
fn ln_counts() -> &'static [f64; LN_COUNTS] {
    static LN: std::sync::OnceLock<Box<[f64; LN_COUNTS]>> = std::sync::OnceLock::new();
    LN.get_or_init(|| {
        let mut t = Box::new([0.0; LN_COUNTS]);
        for (k, x) in t.iter_mut().enumerate() {
            *x = (k as f64).ln();
        }
        t
    })
}

/// Whether [`log_likelihood`] looks whole counts' logarithms up (the default) or computes
/// each; the bits are the same, so this only changes speed (for benchmarks).
static LN_TABLE: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(true);

/// Sets whether [`log_likelihood`] takes the logarithms of whole counts from a table
/// (`true`, the default) or computes them; the scores' bits are the same either way.
#[doc(hidden)]
pub fn set_ln_table(on: bool) {
    LN_TABLE.store(on, std::sync::atomic::Ordering::Relaxed);
}

fn dirichlet(c: &FamilyCounts, a_jk: f64) -> f64 {
    let r = c.r as f64;
    let a_j = a_jk * r;
    let (lg_aj, lg_ajk) = (ln_gamma(a_j), ln_gamma(a_jk));
    // Per configuration in a fixed (child-state) order, then an order-free sum over the
    // configurations, as in `log_likelihood`.
    let mut s = OrderFreeSum::new();
    for row in c.rows() {
        let nij: f64 = row.sum();
        if nij <= 0.0 {
            continue;
        }
        let mut t = lg_aj - ln_gamma(a_j + nij);
        for (_, n) in row.nonzero() {
            if n > 0.0 {
                t += ln_gamma(a_jk + n) - lg_ajk;
            }
        }
        s.add(t);
    }
    s.value()
}

/// The local score of a family given its counts and the sample size `n`.
pub fn local_score(kind: ScoreKind, c: &FamilyCounts, n: f64) -> f64 {
    let params = (c.r as f64 - 1.0) * c.q;
    match kind {
        ScoreKind::LogLik | ScoreKind::CgLogLik => log_likelihood(c),
        ScoreKind::Bic | ScoreKind::CgBic => log_likelihood(c) - 0.5 * n.ln() * params,
        ScoreKind::Aic | ScoreKind::CgAic => log_likelihood(c) - params,
        ScoreKind::K2 => dirichlet(c, 1.0),
        ScoreKind::BDeu { ess } => dirichlet(c, ess / (c.r as f64 * c.q)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The table holds the computed logarithms, and log-likelihoods of whole, large and
    /// fractional counts have the same bits with the table on and off.
    #[test]
    fn looked_up_logarithms_give_the_same_bits() {
        let ln = ln_counts();
        for (k, &x) in ln.iter().enumerate() {
            assert_eq!(x.to_bits(), (k as f64).ln().to_bits(), "k = {k}");
        }
        let mut seed = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            seed
        };
        for case in 0..2000 {
            let (r, q) = (2 + (next() % 3) as usize, 1 + (next() % 9) as usize);
            let table: Vec<f64> = (0..r * q)
                .map(|_| match (case % 4, next() % 5) {
                    (_, 0) => 0.0,
                    (1, _) => (next() % 20_000) as f64,
                    (2, _) => (next() % 400) as f64 + 0.25,
                    _ => (next() % 600) as f64,
                })
                .collect();
            let c = counts(r, q as f64, table);
            set_ln_table(false);
            let computed = log_likelihood(&c);
            set_ln_table(true);
            let looked_up = log_likelihood(&c);
            assert_eq!(computed.to_bits(), looked_up.to_bits(), "case {case}");
        }
    }

    fn counts(r: usize, q: f64, table: Vec<f64>) -> FamilyCounts {
        FamilyCounts {
            r,
            q,
            table,
            ..FamilyCounts::default()
        }
    }

    #[test]
    fn hand_computed_scores_on_a_tiny_table() {
        // Child with 2 states, one binary parent; counts config0: (3, 1), config1: (0, 2). N = 6.
        let c = counts(2, 2.0, vec![3.0, 1.0, 0.0, 2.0]);
        let ll = 3.0 * (3.0f64 / 4.0).ln() + (1.0f64 / 4.0).ln() + 2.0 * 1.0f64.ln();
        assert!((local_score(ScoreKind::LogLik, &c, 6.0) - ll).abs() < 1e-12);
        let bic = ll - 0.5 * 6.0f64.ln() * 2.0;
        assert!((local_score(ScoreKind::Bic, &c, 6.0) - bic).abs() < 1e-12);
        assert!((local_score(ScoreKind::Aic, &c, 6.0) - (ll - 2.0)).abs() < 1e-12);
        // K2: config0: ln(1!/(4+1)!) + ln 3! + ln 1! = ln(1/120) + ln 6 ; config1: ln(1/3!) + ln 2!
        let k2 = (1.0f64 / 120.0).ln() + 6.0f64.ln() + (1.0f64 / 6.0).ln() + 2.0f64.ln();
        assert!((local_score(ScoreKind::K2, &c, 6.0) - k2).abs() < 1e-12);
        // BDeu ess=4: a_jk = 1 -> equals K2 with r=2, q=2.
        let b = local_score(ScoreKind::BDeu { ess: 4.0 }, &c, 6.0);
        assert!((b - k2).abs() < 1e-12);
        // BDeu ess=2: a_jk = 0.5, a_j = 1. config0: lnΓ(1) − lnΓ(5) + lnΓ(3.5) − lnΓ(.5) + lnΓ(1.5) − lnΓ(.5)
        let g = |x: f64| ln_gamma(x);
        let e = (g(1.0) - g(5.0) + g(3.5) - g(0.5) + g(1.5) - g(0.5))
            + (g(1.0) - g(3.0) + g(2.5) - g(0.5));
        assert!((local_score(ScoreKind::BDeu { ess: 2.0 }, &c, 6.0) - e).abs() < 1e-12);
    }

    #[test]
    fn parse_names() {
        assert_eq!(ScoreKind::parse("BIC").unwrap(), ScoreKind::Bic);
        assert_eq!(
            ScoreKind::parse("bdeu:10").unwrap(),
            ScoreKind::BDeu { ess: 10.0 }
        );
        assert_eq!(
            ScoreKind::parse("bdeu").unwrap(),
            ScoreKind::BDeu { ess: 1.0 }
        );
        assert!(ScoreKind::parse("bde").is_err());
        assert!(ScoreKind::parse("bdeu:-1").is_err());
        assert!(ScoreKind::parse("bic:3").is_err());
        for (name, kind) in [
            ("cg-bic", ScoreKind::CgBic),
            ("cg-aic", ScoreKind::CgAic),
            ("cg-ll", ScoreKind::CgLogLik),
        ] {
            let k = ScoreKind::parse(name).unwrap();
            assert_eq!(k, kind);
            assert_eq!(k.to_string(), name);
            assert_eq!(ScoreKind::parse(&k.to_string()).unwrap(), k);
            assert_eq!(k.discrete().for_gaussian(), Some(k));
        }
    }

    /// The batched additions count the same families as `family_counts`: the same `r` and
    /// `q`, the same non-empty rows as multisets, and so the same score bits (BIC, BDeu,
    /// log-likelihood), for narrow and wide families (up to 7 parents, most configurations
    /// unobserved), with the candidate anywhere; and they refuse soft data.
    #[test]
    fn batched_row_additions_score_the_same_bits_as_family_counts() {
        use crate::score::counts::tests::random_data;
        use crate::score::counts::{family_counts, family_counts_adding_many, FamilyCounts};
        let card = [2, 3, 4, 3, 2, 3, 4, 2, 3, 2];
        let mut checked = 0;
        for (n, seed) in [(1usize, 1u64), (97, 2), (3000, 3), (20_000, 4)] {
            let d = random_data(n, &card, seed);
            for (child, rest) in [
                (0usize, vec![]),
                (1, vec![2]),
                (2, vec![0, 3, 5]),
                (4, vec![1, 2, 3, 5, 6]),
                (9, vec![8, 1, 2, 3, 5, 6]),
            ] {
                let adds: Vec<usize> = (0..card.len())
                    .filter(|w| *w != child && !rest.contains(w))
                    .collect();
                let mut outs = vec![FamilyCounts::default(); adds.len()];
                assert!(family_counts_adding_many(
                    &d, child, &rest, &adds, &mut outs
                ));
                for (k, &w) in adds.iter().enumerate() {
                    let pos = (w + child) % (rest.len() + 1);
                    let mut fam = rest.clone();
                    fam.insert(pos, w);
                    let want = family_counts(&d, child, &fam);
                    let got = &outs[k];
                    assert_eq!((got.r, got.q), (want.r, want.q));
                    let rows = |c: &FamilyCounts| {
                        let mut v: Vec<Vec<u64>> = c
                            .rows()
                            .map(|r| r.to_dense(c.r).iter().map(|x| x.to_bits()).collect())
                            .filter(|r: &Vec<u64>| r.iter().any(|&x| x != 0))
                            .collect();
                        v.sort_unstable();
                        v
                    };
                    assert_eq!(rows(got), rows(&want), "{child} | {fam:?}");
                    for kind in [
                        ScoreKind::Bic,
                        ScoreKind::BDeu { ess: 1.0 },
                        ScoreKind::LogLik,
                    ] {
                        let (a, b) = (
                            local_score(kind, got, n as f64),
                            local_score(kind, &want, n as f64),
                        );
                        assert_eq!(a.to_bits(), b.to_bits(), "{kind:?}: {child} | {fam:?}");
                    }
                    checked += 1;
                }
            }
        }
        assert_eq!(checked, 4 * (9 + 8 + 6 + 4 + 3));
        let mut soft = random_data(50, &[2, 2, 2], 5);
        let w = ndarray::Array2::from_elem((50, 2), 0.5);
        soft.set_soft(0, w).unwrap();
        let mut outs = vec![FamilyCounts::default(); 1];
        assert!(!family_counts_adding_many(&soft, 0, &[1], &[2], &mut outs));
    }
}
