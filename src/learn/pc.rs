//! PC-stable (Colombo & Maathuis 2014) with the G² test of conditional independence on
//! discrete families, and Fisher's z or a conditional Gaussian likelihood-ratio test on
//! families with Gaussian nodes.
//!
//! **Skeleton.** Start from the complete undirected graph (pairs whose both arcs are
//! forbidden are left out; pairs with a required arc are never tested). For conditioning
//! size `l = 0, 1, ...` (up to `max_cond`), the adjacency sets are frozen at the start of
//! the level; an edge `x - y` is removed when, for some `S` of size `l` inside the frozen
//! `adj(x) \ {y}` or `adj(y) \ {x}` (subsets in lexicographic order, `x`'s side first), the
//! test does not reject `x ⊥ y | S` (p ≥ alpha); `S` becomes the separating set. Because
//! the adjacency sets are frozen, the skeleton and the separating sets do not depend on the
//! order edges are visited, so the edges of a level are tested in parallel.
//!
//! **Tests.** [`ci_test`] picks the test of `x ⊥ y | S` by the kinds of the nodes:
//!
//! | `x`, `y` and the nodes of `S` | test | degrees of freedom |
//! | --- | --- | --- |
//! | all discrete | G² ([`g2_test`]) | adjusted (below) |
//! | all 1-dimensional Gaussian | Fisher's z ([`fisher_z_test`]) | 1 (normal p-value) |
//! | anything else with a Gaussian node | likelihood ratio ([`lr_test`]) | difference of parameter counts |
//!
//! *G².* G² = 2 Σ n_xyz ln(n_xyz n_z / (n_xz n_yz)), computed from the counts of
//! [`family_counts`] (hard or soft/fractional) as 2 (Σ n_xyz ln n_xyz + Σ n_z ln n_z −
//! Σ n_xz ln n_xz − Σ n_yz ln n_yz), so sparse tables work too. Degrees of freedom use the
//! adjustment of bnlearn's `mi-adf` / `x2-adf` tests: the sum over observed strata `z` of
//! (number of `x` states seen in `z` − 1) × (number of `y` states seen in `z` − 1), instead
//! of (r_x − 1)(r_y − 1) q_S; with 0 degrees of freedom the statistic is 0 and p = 1. The
//! p-value is the chi-square upper tail (statrs). By default
//! ([`PcParams::inconclusive_zero_df`]) a test with 0 degrees of freedom does not remove an
//! edge: it happens when `S` determines `x` or `y`, and says nothing about independence.
//!
//! *Fisher's z* (bnlearn's `zf`, pcalg's `gaussCItest`). The partial correlation `r` of `x`
//! and `y` given `S` is read off the Cholesky factor of the centred cross-product matrix of
//! `(S, x, y)` (`S` sorted by name, then `x` and `y` by name, so the arithmetic is the same
//! in any node order and both ways round): the last 2×2 block `[[l_xx, 0], [l_yx, l_yy]]`
//! of the factor is the Cholesky factor of the residual covariance of `(x, y)` given `S`, so
//! `r = l_yx / sqrt(l_yx² + l_yy²)`. Then `z = ½ ln((1 + r)/(1 − r)) · sqrt(N − |S| − 3)` and
//! p = 2 (1 − Φ(|z|)); [`CiTest::g2`] holds `z²` (its chi-square(1) tail is that p-value).
//! A node of `S` whose residual given the earlier ones is below `1e-10` of its own sum of
//! squares (collinear or constant) is left out of the regression (`|S|` in the formula stays
//! the nominal one). When `x` or `y` is so determined by `S` (or constant), or `N ≤ |S| + 3`,
//! the test is inconclusive: 0 degrees of freedom and p = 1, as a G² test whose strata
//! leave `x` or `y` constant.
//!
//! *Likelihood ratio* (in the manner of the conditional Gaussian likelihood-ratio test of
//! Andrews, Ramsey & Cooper and Tetrad, with bnlab's conditional Gaussian likelihoods). One
//! of `x`, `y` is the child `c`, the other the added parent `p`: in a mixed pair the
//! Gaussian node is the child (a CLG regression per discrete configuration, so a discrete
//! `p` adds configurations and a Gaussian `p` a regressor); in a pair of the same kind the
//! one with the smaller name. Then `G = 2 (LL(c | p, S) − LL(c | S))` and `df = params(c |
//! p, S) − params(c | S)`, both from [`mixed_local_score`] with the `LogLik` kind (maximised
//! likelihoods; its parents are sorted by name, so the value is column-order free), and the
//! p-value is the chi-square tail. For two Gaussian nodes the statistic is `2 N` times their
//! empirical conditional mutual information, symmetric in theory; for a discrete child with
//! continuous nodes in `S` it is the ratio of the CG likelihoods `P(c | p, S) / P(c | S)`.
//! Fixing the roles by kind and name makes the test the same bits for `(x, y)` and `(y, x)`
//! in any node order. Parameter counts are those of [`crate::score::gaussian`]: the CLG
//! count uses the configurations that occur (so `df` is 0, and the test inconclusive, when
//! a discrete `p` takes one value in every configuration of `S`), the CG count of a discrete
//! child the declared states. A negative `G` (the ridge of degenerate configurations) counts
//! as 0. Discrete nodes with soft weights enter these tests by their hard codes.
//!
//! Every test is a pure function of `(x, y, S)`: the tester caches results by `(min(x, y),
//! max(x, y), S)`, the G² marginal tables by `(v, S)` and the log-likelihoods by `(c,
//! parents)`, and the edges of a level are tested in parallel. A test that fails (a
//! Gaussian likelihood of data without rows, say) answers "inconclusive" and [`pc`] then
//! returns its error.
//!
//! **Orientation.** Required arcs first, then for each forbidden arc `a -> b` whose pair is
//! adjacent the arc `b -> a` (background knowledge; one that would close a directed cycle
//! with the earlier ones removes the edge). Then the unshielded triples `x - z - y` (`x`, `y`
//! not adjacent in the final skeleton) are classified by [`PcParams::colliders`]
//! (`--orient`):
//!
//! - `Sepset` (`standard`, classic PC): a collider iff `z` is not in the separating set the
//!   skeleton phase stored for `x, y`. Which set that is depends on which test passed first,
//!   so one weak test decides the triple.
//! - `Majority` (the default; Colombo & Maathuis 2014, pcalg's `maj.rule = TRUE`): `x ⊥ y |
//!   S` is tested for every distinct `S` inside the final `adj(x)` or the final `adj(y)`
//!   (sizes up to `max_cond`; the same test and zero-df rule as the skeleton, results cached);
//!   the sets the test does not reject are the separating sets. `z` in fewer than half of
//!   them: collider; in more than half: non-collider; in exactly half, or no separating set
//!   at all: ambiguous.
//! - `Conservative` (Ramsey et al. 2006, pcalg's `conservative = TRUE`): the same sets; `z`
//!   in none: collider; in all: non-collider; otherwise, or no separating set: ambiguous.
//!
//! The two rules decide a triple from every subset of the final neighbourhoods, never from
//! the one set the skeleton phase happened to find first, so the classification does not
//! depend on the order of the tests. An ambiguous triple is never oriented as a v-structure
//! and Meek's rules never use it as a non-collider ([`meek_with`]): R1, R3 and R4 skip a
//! conclusion that rests on it (counted in [`PcOutput::ambiguous`]).
//!
//! The colliders are then oriented strongest first (the p-value of the skeleton's
//! separating test for `x, y`, ties by node indices); a candidate is skipped whole if it
//! would reverse an arc already oriented, orient a forbidden arc or close a directed cycle
//! (counted in [`PcOutput::conflicts`]). The outcome depends on the p-values only: two
//! conflicting v-structures `a -> b <- c` and `b -> c <- d` give the one with the stronger
//! separating test, whichever is listed first (ties are broken by index, i.e. by the seeded
//! name order of [`crate::learn::order`], never by column position). Finally Meek's rules
//! R1–R4 to a fixpoint. The result is the CPDAG (with background knowledge, a maximally
//! oriented PDAG; with ambiguous triples, some edges a CPDAG would orient stay undirected).
//!
//! **Where bnlab differs from pcalg** (`pc(..., conservative =, maj.rule =, solve.confl =)`,
//! pcalg 2.7; its `pc.cons.intern`, `checkTriple` and `udag2pdagRelaxed`), and why:
//!
//! - *Conflicting v-structures.* pcalg without `solve.confl` visits the triples in index
//!   order and lets a later one overwrite an arc (order dependent); with `solve.confl =
//!   TRUE` it orients all of them and marks a doubly oriented edge bidirected (`<->`), which
//!   is not a CPDAG. bnlab's PDAG has no bidirected edges: it keeps the v-structure whose
//!   separating test is stronger and drops the other whole, which is also order independent
//!   (up to exactly equal p-values) and always leaves a graph PC's later steps can extend.
//!   pcalg applies Meek's rules with candidate lists and `<->` marks under `solve.confl`;
//!   bnlab applies them to a fixpoint in index order on the one PDAG.
//! - *Counting separating sets.* pcalg tests the subsets of `adj(x)` and of `adj(y)` in two
//!   loops and counts a set lying in both neighbourhoods (always the empty set) twice in the
//!   majority vote. bnlab counts each distinct set once, as Colombo & Maathuis define the
//!   separating sets (a set of sets). The common sets then weigh double in pcalg, so a
//!   close vote can go the other way there.
//! - *Conditioning sizes.* pcalg tests every subset of the neighbourhoods whatever `m.max`;
//!   bnlab keeps `max_cond` as a bound here too, so that `--max-cond` bounds every test.
//! - *No separating set among the neighbours* (the skeleton's set contained a node that is
//!   no longer adjacent to `x` or `y`): ambiguous, as pcalg's `pc()` does (its
//!   `version.unf = c(2, 1)`) and its documentation says. (bnlab fell back on the
//!   skeleton's set before, which made the triple a collider or not by that one test
//!   again.)
//! - *Meek's rules.* pcalg applies R1–R3; bnlab also R4 (needed with background
//!   knowledge), and skips R1, R3 and R4 on ambiguous triples as pcalg skips R1 and R3 on
//!   its `unfVect`.
//!
//! **DAG.** A consistent extension ([`extend`]); when noisy tests made the PDAG
//! inconsistent, [`extend_relaxed`] (then constraints are re-imposed: a forbidden arc is
//! reversed or removed, a required one added where acyclic). With `max_parents`, a node
//! with too many parents drops, one at a time, the parent (not required) whose removal
//! leaves the best local score, and the dropped edge leaves the CPDAG too.

use crate::learn::checked::Checked;
use crate::learn::learner::Learner;
use crate::learn::learner::Opt;
use crate::learn::Algo;
use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::sync::{Arc, Mutex};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use statrs::distribution::{ChiSquared, ContinuousCDF};

use crate::data::dataset::Dataset;
use crate::learn::{Constraints, LearnContext, LearnResult};
use crate::network::cpdag::{extend, extend_relaxed, meek_with, Pdag};
use crate::network::dag::Dag;
use crate::score::counts::{family_counts, FamilyCounts};
use crate::score::gaussian::GaussianScoreKind;
use crate::score::mixed::mixed_local_score;
use crate::score::Scorer;
use crate::{Error, Result};

/// Parameters of PC-stable.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PcParams {
    /// Significance level of the independence tests: an edge is removed when p ≥ alpha.
    pub alpha: f64,
    /// Largest conditioning set tried (`None`: until no edge has enough neighbours).
    pub max_cond: Option<usize>,
    /// Treat a test with zero adjusted degrees of freedom (every stratum of `S` leaves `x`
    /// or `y` constant, as when `S` determines one of them; for Gaussian nodes, `x` or `y` a
    /// linear function of `S`, or no parameter added) as inconclusive: it never removes an
    /// edge. Without this, deterministic nodes (ASIA's `either`) lose their children to their
    /// parents.
    pub inconclusive_zero_df: bool,
    /// How unshielded triples are classified as colliders.
    pub colliders: Colliders,
}

impl PcParams {
    /// Checks the parameters before learning: `alpha` in (0, 1).
    pub fn check(&self) -> Result<Checked<Self>> {
        if !(self.alpha > 0.0 && self.alpha < 1.0) {
            return Err(Error::param("pc", "alpha", self.alpha, "a value in (0, 1)"));
        }
        Ok(Checked::assume_checked(self.clone()))
    }
}

/// How PC decides whether an unshielded triple `x - z - y` is a collider `x -> z <- y`
/// (`--orient` on the command line, `colliders:` in a session; see the module docs).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Colliders {
    /// Classic PC (`--orient standard`): a collider iff `z` is not in the separating set the
    /// skeleton phase found for `x, y`.
    Sepset,
    /// Majority rule (Colombo & Maathuis 2014; `--orient majority`): test `x ⊥ y | S` for
    /// every `S` inside the final `adj(x)` or `adj(y)` (up to `max_cond`); a collider iff
    /// fewer than half of the separating sets found contain `z`, a non-collider iff more
    /// than half do, ambiguous at exactly half or when none is found. Order independent and
    /// robust to a single weak test.
    #[default]
    Majority,
    /// Conservative rule (Ramsey et al. 2006; `--orient conservative`): as
    /// [`Colliders::Majority`], but a collider only if no separating set contains `z`, a
    /// non-collider only if all do, else (or when none is found) ambiguous.
    Conservative,
}

impl Colliders {
    /// The rules in `--orient` order, with their CLI names.
    pub const ALL: [(Colliders, &'static str); 3] = [
        (Colliders::Sepset, "standard"),
        (Colliders::Conservative, "conservative"),
        (Colliders::Majority, "majority"),
    ];

    /// The CLI name (`standard`, `conservative`, `majority`).
    pub fn name(self) -> &'static str {
        Colliders::ALL
            .iter()
            .find(|(c, _)| *c == self)
            .map_or("majority", |&(_, n)| n)
    }

    /// Parses a CLI name; anything else is a bad-parameter error listing the names.
    pub fn parse(s: &str) -> Result<Colliders> {
        Colliders::ALL
            .iter()
            .find(|(_, n)| *n == s)
            .map(|&(c, _)| c)
            .ok_or_else(|| {
                Error::param(
                    "",
                    "--orient",
                    format!("'{s}'"),
                    "'standard', 'conservative' or 'majority'",
                )
            })
    }
}

impl Default for PcParams {
    fn default() -> Self {
        PcParams {
            alpha: 0.05,
            max_cond: None,
            inconclusive_zero_df: true,
            colliders: Colliders::Majority,
        }
    }
}

/// Which test of conditional independence produced a [`CiTest`] (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CiMethod {
    /// The G² test on counts (every node of the family discrete).
    G2,
    /// Fisher's z of the partial correlation (`x`, `y` and `S` all 1-dimensional Gaussian).
    FisherZ,
    /// The conditional Gaussian likelihood-ratio test (mixed families, or Gaussian nodes of
    /// several dimensions).
    LikelihoodRatio,
}

/// The result of one test of `x ⊥ y | S`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CiTest {
    /// The statistic on the chi-square scale: G² for [`CiMethod::G2`], the likelihood-ratio
    /// statistic `2 (LL(c | p, S) − LL(c | S))` for [`CiMethod::LikelihoodRatio`], and `z²`
    /// for [`CiMethod::FisherZ`] (its two-sided normal p-value is the chi-square(1) tail of
    /// `z²`).
    pub g2: f64,
    /// Degrees of freedom (G²: adjusted for empty strata and states; likelihood ratio: the
    /// difference of the parameter counts; Fisher's z: 1). 0 marks an inconclusive test (see
    /// [`PcParams::inconclusive_zero_df`]).
    pub df: f64,
    /// The p-value (1 when `df` is 0).
    pub p_value: f64,
    /// The test that was run.
    pub method: CiMethod,
}

/// Marginal quantities of a table `v | S`: Σ c ln c over cells, Σ n_z ln n_z over rows, and
/// the number of states with a positive count in each row.
struct Marginal {
    cells: f64,
    rows: f64,
    seen: Vec<u32>,
    states: usize,
}

fn xlnx(c: f64) -> f64 {
    if c > 0.0 {
        c * c.ln()
    } else {
        0.0
    }
}

fn marginal(counts: &FamilyCounts) -> Marginal {
    let mut m = Marginal {
        cells: 0.0,
        rows: 0.0,
        seen: Vec::new(),
        states: counts.r,
    };
    for row in counts.rows() {
        m.cells += row.nonzero().map(|(_, c)| xlnx(c)).sum::<f64>();
        m.rows += xlnx(row.sum());
        m.seen
            .push(row.nonzero().filter(|&(_, c)| c > 0.0).count() as u32);
    }
    m
}

/// The G² statistic and adjusted degrees of freedom from the joint table `x | (y, S)` and
/// the marginal tables `x | S` and `y | S` (both with `S` in the same order).
fn g2_from(joint: &FamilyCounts, mx: &Marginal, my: &Marginal, q_s: f64) -> (f64, f64) {
    let joint_cells: f64 = joint
        .rows()
        .flat_map(|row| row.nonzero().map(|(_, c)| xlnx(c)))
        .sum();
    let g2 = (2.0 * (joint_cells + mx.rows - mx.cells - my.cells)).max(0.0);
    let df = if mx.seen.len() == my.seen.len() {
        mx.seen
            .iter()
            .zip(&my.seen)
            .map(|(&a, &b)| (a.saturating_sub(1) as f64) * (b.saturating_sub(1) as f64))
            .sum()
    } else {
        // Sparse tables whose strata cannot be aligned: the unadjusted count.
        (mx.states.saturating_sub(1) * my.states.saturating_sub(1)) as f64 * q_s
    };
    (g2, df)
}

fn p_value(g2: f64, df: f64) -> f64 {
    if df <= 0.0 {
        return 1.0;
    }
    match ChiSquared::new(df) {
        Ok(c) => c.sf(g2),
        Err(_) => 1.0,
    }
}

/// The G² test of `x ⊥ y | s` on `data` (soft columns count fractionally).
pub fn g2_test(data: &Dataset, x: usize, y: usize, s: &[usize]) -> CiTest {
    let mut s = s.to_vec();
    s.sort_unstable();
    let mut ys = vec![y];
    ys.extend_from_slice(&s);
    let joint = family_counts(data, x, &ys);
    let mx = marginal(&family_counts(data, x, &s));
    let my = marginal(&family_counts(data, y, &s));
    let q_s: f64 = s.iter().map(|&v| data.cardinality(v) as f64).product();
    let (g2, df) = g2_from(&joint, &mx, &my, q_s);
    CiTest {
        g2,
        df,
        p_value: p_value(g2, df),
        method: CiMethod::G2,
    }
}

/// Whether the test of `x ⊥ y | s` involves a Gaussian node (then it is not the G² test).
fn touches_gaussian(data: &Dataset, x: usize, y: usize, s: &[usize]) -> bool {
    data.is_gaussian(x) || data.is_gaussian(y) || s.iter().any(|&v| data.is_gaussian(v))
}

/// The column of a 1-dimensional Gaussian node.
fn one_dim(data: &Dataset, v: usize) -> Option<&[f64]> {
    data.gaussian(v)
        .filter(|c| c.len() == 1)
        .map(|c| c[0].as_slice())
}

/// Whether Fisher's z applies: `x`, `y` and every node of `s` 1-dimensional Gaussian.
fn fisher_applies(data: &Dataset, x: usize, y: usize, s: &[usize]) -> bool {
    std::iter::once(x)
        .chain(std::iter::once(y))
        .chain(s.iter().copied())
        .all(|v| one_dim(data, v).is_some())
}

/// Checks the nodes of a test: in range, `x ≠ y`, `s` without `x`, `y` or repeats.
fn check_family(data: &Dataset, x: usize, y: usize, s: &[usize]) -> Result<()> {
    let n = data.n();
    if let Some(&v) = [x, y].iter().chain(s).find(|&&v| v >= n) {
        return Err(Error::bad_param(format!(
            "independence test: node index {v} is out of range (the data have {n} nodes)"
        )));
    }
    let mut all: Vec<usize> = [x, y].iter().chain(s).copied().collect();
    all.sort_unstable();
    if let Some(w) = all.windows(2).find(|w| w[0] == w[1]) {
        return Err(Error::bad_param(format!(
            "independence test: node '{}' appears twice in the test",
            data.name(w[0])
        )));
    }
    Ok(())
}

/// An inconclusive test (0 degrees of freedom, p = 1).
fn inconclusive(method: CiMethod) -> CiTest {
    CiTest {
        g2: 0.0,
        df: 0.0,
        p_value: 1.0,
        method,
    }
}

/// The test PC runs for `x ⊥ y | s` on `data` (see the module docs): the G² test
/// ([`g2_test`]) when every node is discrete, Fisher's z ([`fisher_z_test`]) when all are
/// 1-dimensional Gaussian, and the likelihood-ratio test ([`lr_test`]) otherwise. The same
/// result, to the bit, for `(x, y)` and `(y, x)`, in any order of `s` and of the data's
/// nodes. Errors on nodes out of range or repeated.
pub fn ci_test(data: &Dataset, x: usize, y: usize, s: &[usize]) -> Result<CiTest> {
    check_family(data, x, y, s)?;
    if !touches_gaussian(data, x, y, s) {
        Ok(g2_test(data, x, y, s))
    } else if fisher_applies(data, x, y, s) {
        fisher_z_test(data, x, y, s)
    } else {
        lr_test(data, x, y, s)
    }
}

/// Fisher's z test of `x ⊥ y | s` on 1-dimensional Gaussian nodes (see the module docs):
/// the partial correlation `r`, `z = atanh(r) · sqrt(N − |s| − 3)` and the two-sided normal
/// p-value. Inconclusive (0 df, p = 1) when `N ≤ |s| + 3` or when `x` or `y` is constant or
/// a linear function of `s`. An error when a node is not a 1-dimensional Gaussian node.
pub fn fisher_z_test(data: &Dataset, x: usize, y: usize, s: &[usize]) -> Result<CiTest> {
    check_family(data, x, y, s)?;
    // S by name, then x and y by name: the same arithmetic in any node order and both ways.
    let mut order = s.to_vec();
    order.sort_by(|&a, &b| data.name(a).cmp(data.name(b)));
    if data.name(x) <= data.name(y) {
        order.extend([x, y]);
    } else {
        order.extend([y, x]);
    }
    let cols = order
        .iter()
        .map(|&v| {
            one_dim(data, v).ok_or_else(|| {
                Error::bad_param(format!(
                    "Fisher's z: node '{}' is not a 1-dimensional Gaussian node",
                    data.name(v)
                ))
            })
        })
        .collect::<Result<Vec<&[f64]>>>()?;
    let n = data.rows();
    let dof = n as f64 - s.len() as f64 - 3.0;
    let r = match partial_correlation(&cols) {
        Some(r) if dof > 0.0 => r,
        _ => return Ok(inconclusive(CiMethod::FisherZ)),
    };
    let z = r.atanh() * dof.sqrt();
    let p = statrs::function::erf::erfc(z.abs() / std::f64::consts::SQRT_2);
    Ok(CiTest {
        g2: z * z,
        df: 1.0,
        p_value: p.clamp(0.0, 1.0),
        method: CiMethod::FisherZ,
    })
}

/// A conditioning column whose residual sum of squares given the earlier ones is at most
/// this fraction of its own centred sum of squares is dropped (collinear, or constant); `x`
/// or `y` that small given `S` makes the test inconclusive.
const PARTIAL_TOL: f64 = 1e-10;

/// The partial correlation of the last two columns given the others (in the given order),
/// from the Cholesky factor `L` of their centred cross-product matrix: with the conditioning
/// columns first, the last 2×2 block of `L` is `[[l_xx, 0], [l_yx, l_yy]]` and
/// `r = l_yx / sqrt(l_yx² + l_yy²)`. Conditioning columns that are (nearly) linear in the
/// earlier ones are dropped; `None` when `x` or `y` is (nearly) linear in the conditioning
/// columns, or there are no rows.
fn partial_correlation(cols: &[&[f64]]) -> Option<f64> {
    let m = cols.len();
    let n = cols.first().map_or(0, |c| c.len());
    if m < 2 || n == 0 {
        return None;
    }
    let centred: Vec<Vec<f64>> = cols
        .iter()
        .map(|c| {
            let mean = c.iter().sum::<f64>() / n as f64;
            c.iter().map(|v| v - mean).collect()
        })
        .collect();
    let mut cross = vec![vec![0.0; m]; m];
    for i in 0..m {
        for j in 0..=i {
            let v: f64 = centred[i].iter().zip(&centred[j]).map(|(a, b)| a * b).sum();
            cross[i][j] = v;
            cross[j][i] = v;
        }
    }
    let (xi, yi) = (m - 2, m - 1);
    let mut l = vec![vec![0.0; m]; m];
    for j in 0..m {
        let own = cross[j][j];
        let pivot = own - (0..j).map(|k| l[j][k] * l[j][k]).sum::<f64>();
        if j == yi {
            // y given S alone is l_yx² + pivot.
            let given_s = l[yi][xi] * l[yi][xi] + pivot.max(0.0);
            if !(own > 0.0 && given_s > PARTIAL_TOL * own) {
                return None;
            }
            return Some((l[yi][xi] / given_s.sqrt()).clamp(-1.0, 1.0));
        }
        if !(own > 0.0 && pivot > PARTIAL_TOL * own) {
            if j == xi {
                return None;
            }
            continue; // a dropped conditioning column: its column of L stays 0
        }
        let d = pivot.sqrt();
        l[j][j] = d;
        for i in j + 1..m {
            let v = cross[i][j] - (0..j).map(|k| l[i][k] * l[j][k]).sum::<f64>();
            l[i][j] = v / d;
        }
    }
    None
}

/// Which node is the child of the likelihood-ratio test of `x ⊥ y | S`, and which the added
/// parent: the Gaussian one of a mixed pair is the child; of two nodes of the same kind, the
/// one with the smaller name (so the test does not depend on the order of `x` and `y`).
fn lr_roles(data: &Dataset, x: usize, y: usize) -> (usize, usize) {
    match (data.is_gaussian(x), data.is_gaussian(y)) {
        (true, false) => (x, y),
        (false, true) => (y, x),
        _ if data.name(x) <= data.name(y) => (x, y),
        _ => (y, x),
    }
}

/// The maximised conditional Gaussian log-likelihood and parameter count of `c | parents`.
fn mixed_ll(data: &Dataset, c: usize, parents: &[usize]) -> Result<(f64, f64)> {
    let l = mixed_local_score(data, GaussianScoreKind::LogLik, c, parents)?;
    Ok((l.log_lik, l.params))
}

/// The likelihood-ratio test of `x ⊥ y | s` with conditional Gaussian likelihoods (see the
/// module docs): `G = 2 (LL(c | p, s) − LL(c | s))` with the child `c` and the added parent
/// `p` as the module docs choose them, `df = params(c | p, s) − params(c | s)`, chi-square
/// p-value. Any mix of discrete and Gaussian nodes (on all-discrete data it is the G² test
/// without the degrees-of-freedom adjustment). Errors as [`mixed_local_score`] does.
pub fn lr_test(data: &Dataset, x: usize, y: usize, s: &[usize]) -> Result<CiTest> {
    check_family(data, x, y, s)?;
    let mut s = s.to_vec();
    s.sort_unstable();
    lr_with(data, x, y, &s, &|c, ps| mixed_ll(data, c, ps))
}

/// The (log-likelihood, parameter count) of a child given parents sorted by index.
type LogLikFn<'a> = dyn Fn(usize, &[usize]) -> Result<(f64, f64)> + 'a;

/// [`lr_test`] with the log-likelihoods of `ll` (`s` sorted by index; the parent sets
/// handed to `ll` are sorted by index too).
fn lr_with(data: &Dataset, x: usize, y: usize, s: &[usize], ll: &LogLikFn<'_>) -> Result<CiTest> {
    let (c, p) = lr_roles(data, x, y);
    let mut with = s.to_vec();
    with.push(p);
    with.sort_unstable();
    let (l1, k1) = ll(c, &with)?;
    let (l0, k0) = ll(c, s)?;
    let df = k1 - k0;
    if df.is_nan() || df <= 0.0 {
        return Ok(inconclusive(CiMethod::LikelihoodRatio));
    }
    // The ridge can make the difference slightly negative; NaN (−∞ − −∞) counts as 0.
    let g = (2.0 * (l1 - l0)).max(0.0);
    Ok(CiTest {
        g2: g,
        df,
        p_value: p_value(g, df),
        method: CiMethod::LikelihoodRatio,
    })
}

/// Cached marginal tables keyed by (variable, sorted conditioning set).
type MarginalCache = Mutex<HashMap<(usize, Vec<usize>), Arc<Marginal>>>;

/// Cached (p-value, df) keyed by (smaller node, larger node, sorted conditioning set).
type PValueCache = Mutex<HashMap<(usize, usize, Vec<usize>), (f64, f64)>>;

/// Cached conditional Gaussian (log-likelihood, parameter count) keyed by (child, parents
/// sorted by index).
type LogLikCache = Mutex<HashMap<(usize, Vec<usize>), (f64, f64)>>;

/// What PC asks of its independence test: the p-value and degrees of freedom of
/// `x ⊥ y | s` (`s` sorted), how many distinct tests were computed, and the first error a
/// test met (a failed test answers "inconclusive" and the run then fails with the error).
/// The [`Tester`] is the one learners use; the unit tests answer from a hand-written table
/// instead.
trait Independence: Sync {
    fn p(&self, x: usize, y: usize, s: &[usize]) -> (f64, f64);
    fn computed(&self) -> usize;
    fn take_error(&self) -> Option<Error> {
        None
    }
}

/// The tester of [`ci_test`]: it caches every result, the marginal tables `v | S` of the G²
/// tests and the log-likelihoods `c | S` of the likelihood-ratio tests (shared by many
/// tests). Every cached value is a pure function of its key, so the order in which the
/// parallel tests fill the caches changes nothing.
struct Tester<'a> {
    data: &'a Dataset,
    cache: MarginalCache,
    lls: LogLikCache,
    results: PValueCache,
    error: Mutex<Option<Error>>,
}

#[expect(
    clippy::expect_used,
    reason = "a lock is poisoned only by a panicking test thread, whose panic rayon re-raises anyway"
)]
impl<'a> Tester<'a> {
    fn new(data: &'a Dataset) -> Self {
        Tester {
            data,
            cache: Mutex::new(HashMap::new()),
            lls: Mutex::new(HashMap::new()),
            results: Mutex::new(HashMap::new()),
            error: Mutex::new(None),
        }
    }

    fn marginal(&self, v: usize, s: &[usize]) -> Arc<Marginal> {
        let key = (v, s.to_vec());
        if let Some(m) = self.cache.lock().expect("cache lock").get(&key) {
            return m.clone();
        }
        let m = Arc::new(marginal(&family_counts(self.data, v, s)));
        self.cache
            .lock()
            .expect("cache lock")
            .entry(key)
            .or_insert(m)
            .clone()
    }

    /// The cached [`mixed_ll`] of `c | parents` (`parents` sorted by index).
    fn log_lik(&self, c: usize, parents: &[usize]) -> Result<(f64, f64)> {
        let key = (c, parents.to_vec());
        if let Some(&r) = self.lls.lock().expect("cache lock").get(&key) {
            return Ok(r);
        }
        let r = mixed_ll(self.data, c, parents)?;
        self.lls.lock().expect("cache lock").insert(key, r);
        Ok(r)
    }

    /// The G² test of `x ⊥ y | s` (`x < y`, `s` sorted) from cached marginals.
    fn g2(&self, x: usize, y: usize, s: &[usize]) -> (f64, f64) {
        let mut ys = Vec::with_capacity(s.len() + 1);
        ys.push(y);
        ys.extend_from_slice(s);
        let joint = family_counts(self.data, x, &ys);
        let (mx, my) = (self.marginal(x, s), self.marginal(y, s));
        let q_s: f64 = s.iter().map(|&v| self.data.cardinality(v) as f64).product();
        let (g2, df) = g2_from(&joint, &mx, &my, q_s);
        (p_value(g2, df), df)
    }

    /// Fisher's z or the likelihood-ratio test of `x ⊥ y | s` (`s` sorted).
    fn gaussian(&self, x: usize, y: usize, s: &[usize]) -> Result<CiTest> {
        if fisher_applies(self.data, x, y, s) {
            fisher_z_test(self.data, x, y, s)
        } else {
            lr_with(self.data, x, y, s, &|c, ps| self.log_lik(c, ps))
        }
    }
}

#[expect(
    clippy::expect_used,
    reason = "a lock is poisoned only by a panicking test thread, whose panic rayon re-raises anyway"
)]
impl Independence for Tester<'_> {
    /// Number of distinct tests computed.
    fn computed(&self) -> usize {
        self.results.lock().expect("cache lock").len()
    }

    /// p-value of `x ⊥ y | s` with `s` sorted, and the degrees of freedom (cached: the
    /// majority rule repeats tests of the skeleton phase).
    fn p(&self, x: usize, y: usize, s: &[usize]) -> (f64, f64) {
        let key = (x.min(y), x.max(y), s.to_vec());
        if let Some(&r) = self.results.lock().expect("cache lock").get(&key) {
            return r;
        }
        // Every test is symmetric in x and y: always pass the smaller first.
        let (x, y) = (key.0, key.1);
        let r = if touches_gaussian(self.data, x, y, s) {
            match self.gaussian(x, y, s) {
                Ok(t) => (t.p_value, t.df),
                Err(e) => {
                    self.error.lock().expect("error lock").get_or_insert(e);
                    (1.0, 0.0)
                }
            }
        } else {
            self.g2(x, y, s)
        };
        self.results.lock().expect("cache lock").insert(key, r);
        r
    }

    fn take_error(&self) -> Option<Error> {
        self.error.lock().expect("error lock").take()
    }
}

/// Advances `idx` (strictly increasing indices into `0..m`) to the next `k`-combination in
/// lexicographic order; returns false after the last one.
fn next_combination(idx: &mut [usize], m: usize) -> bool {
    let k = idx.len();
    let mut i = k;
    while i > 0 {
        i -= 1;
        if idx[i] < m - k + i {
            idx[i] += 1;
            for j in i + 1..k {
                idx[j] = idx[j - 1] + 1;
            }
            return true;
        }
    }
    false
}

/// A separating set with the p-value of the test that found it.
#[derive(Debug, Clone, PartialEq)]
pub struct SepSet {
    /// The conditioning set (sorted).
    pub set: Vec<usize>,
    /// p-value of the test that removed the edge.
    pub p_value: f64,
}

/// Everything PC-stable produced, before the DAG extension.
#[derive(Debug, Clone, PartialEq)]
pub struct PcOutput {
    /// The learned PDAG (the CPDAG, with background knowledge a maximally oriented PDAG).
    pub pdag: Pdag,
    /// Separating sets of the removed edges, keyed `(a, b)` with `a < b`.
    pub sepsets: BTreeMap<(usize, usize), SepSet>,
    /// Number of distinct independence tests computed (skeleton and collider phases).
    pub tests: usize,
    /// Highest conditioning-set size reached.
    pub levels: usize,
    /// V-structure candidates skipped because they conflicted with earlier orientations.
    pub conflicts: usize,
    /// Unshielded triples left unoriented as ambiguous (majority / conservative rules).
    pub ambiguous: usize,
}

/// The skeleton phase and orientation of PC-stable on `data` (see the module docs), after
/// the one check of `constraints` ([`Constraints::check`]; [`learn`] takes them checked in
/// its context).
/// `cancel` is checked between levels; a cancelled run orients the skeleton it has.
pub fn pc(
    data: &Dataset,
    constraints: &Constraints,
    p: &Checked<PcParams>,
    cancel: &dyn Fn() -> bool,
) -> Result<PcOutput> {
    constraints.check(data.n(), data.names())?;
    pc_with(data.n(), constraints, p, &Tester::new(data), cancel)
}

/// [`pc`] over `n` nodes with the answers of `tester` (constraints already checked).
fn pc_with(
    n: usize,
    constraints: &Constraints,
    p: &PcParams,
    tester: &dyn Independence,
    cancel: &dyn Fn() -> bool,
) -> Result<PcOutput> {
    let mut adj = vec![vec![false; n]; n];
    for a in 0..n {
        for b in 0..n {
            adj[a][b] =
                a != b && !(constraints.is_forbidden(a, b) && constraints.is_forbidden(b, a));
        }
    }
    let required_pair =
        |a: usize, b: usize| constraints.is_required(a, b) || constraints.is_required(b, a);
    let mut sepsets: BTreeMap<(usize, usize), SepSet> = BTreeMap::new();
    let mut tests = 0usize;
    let mut level = 0usize;
    loop {
        if p.max_cond.is_some_and(|m| level > m) || cancel() {
            break;
        }
        let frozen: Vec<Vec<usize>> = (0..n)
            .map(|a| (0..n).filter(|&b| adj[a][b]).collect())
            .collect();
        let edges: Vec<(usize, usize)> = (0..n)
            .flat_map(|a| (a + 1..n).map(move |b| (a, b)))
            .filter(|&(a, b)| adj[a][b] && !required_pair(a, b))
            .collect();
        let testable = |a: usize, b: usize| frozen[a].len() > level || frozen[b].len() > level;
        if !edges.iter().any(|&(a, b)| testable(a, b)) {
            break;
        }
        let results: Vec<(Option<SepSet>, usize)> = edges
            .par_iter()
            .map(|&(a, b)| test_edge(tester, &frozen, a, b, level, p))
            .collect();
        for (&(a, b), (sep, t)) in edges.iter().zip(results) {
            tests += t;
            if let Some(sep) = sep {
                adj[a][b] = false;
                adj[b][a] = false;
                sepsets.insert((a, b), sep);
            }
        }
        level += 1;
    }
    let mut pdag = Pdag::new(n);
    for a in 0..n {
        for b in a + 1..n {
            if adj[a][b] {
                pdag.add_undirected(a, b)?;
            }
        }
    }
    // Background knowledge: required arcs, then the allowed direction of forbidden arcs.
    for &(a, b) in &constraints.required {
        pdag.orient(a, b);
    }
    for &(a, b) in &constraints.forbidden {
        if pdag.is_undirected(a, b) {
            if pdag.has_directed_path(a, b) {
                pdag.remove(a, b);
            } else {
                pdag.orient(b, a);
            }
        }
    }
    let (cands, more_tests, ambiguous) = collider_candidates(&pdag, &sepsets, tester, p);
    if let Some(e) = tester.take_error() {
        return Err(e);
    }
    // Requests counted both phases, repeated ones included; report the distinct tests.
    debug_assert!(tests + more_tests >= tester.computed());
    tests = tester.computed();
    let conflicts = orient_v_structures(&mut pdag, cands, constraints);
    meek_with(&mut pdag, &ambiguous);
    Ok(PcOutput {
        pdag,
        sepsets,
        tests,
        levels: level.saturating_sub(1),
        conflicts,
        ambiguous: ambiguous.len(),
    })
}

/// Tests one edge at one level; returns the separating set found (if any) and the number
/// of tests run.
fn test_edge(
    tester: &dyn Independence,
    frozen: &[Vec<usize>],
    a: usize,
    b: usize,
    level: usize,
    p: &PcParams,
) -> (Option<SepSet>, usize) {
    let mut tests = 0;
    let side_a: Vec<usize> = frozen[a].iter().copied().filter(|&v| v != b).collect();
    let side_b: Vec<usize> = frozen[b].iter().copied().filter(|&v| v != a).collect();
    for (x, y, cand, other) in [(a, b, &side_a, None), (b, a, &side_b, Some(&side_a))] {
        if cand.len() < level {
            continue;
        }
        let mut idx: Vec<usize> = (0..level).collect();
        loop {
            let s: Vec<usize> = idx.iter().map(|&i| cand[i]).collect();
            // Sets inside a's side were tested already from there.
            let seen = other.is_some_and(|o| s.iter().all(|v| o.contains(v)));
            if !seen {
                tests += 1;
                let (pv, df) = tester.p(x, y, &s);
                if pv >= p.alpha && !(p.inconclusive_zero_df && df == 0.0) {
                    return (
                        Some(SepSet {
                            set: s,
                            p_value: pv,
                        }),
                        tests,
                    );
                }
            }
            if level == 0 || !next_combination(&mut idx, cand.len()) {
                break;
            }
        }
    }
    (None, tests)
}

/// All `k`-subsets of `items` (lexicographic), for every `k` in `0..=max`.
fn subsets_up_to(items: &[usize], max: usize) -> Vec<Vec<usize>> {
    let mut out = Vec::new();
    for k in 0..=max.min(items.len()) {
        let mut idx: Vec<usize> = (0..k).collect();
        loop {
            out.push(idx.iter().map(|&i| items[i]).collect());
            if k == 0 || !next_combination(&mut idx, items.len()) {
                break;
            }
        }
    }
    out
}

/// A collider candidate `(priority, x, z, y)`: orient `x -> z <- y`.
type Candidate = (f64, usize, usize, usize);

/// Unshielded triples `x - z - y` left undecided, keyed `(min(x, y), z, max(x, y))`.
type Triples = BTreeSet<(usize, usize, usize)>;

/// The collider candidates `(priority, x, z, y)` under the parameters' rule, the number of
/// extra tests run and the ambiguous triples (never oriented, and never used as
/// non-colliders by Meek's rules).
fn collider_candidates(
    pdag: &Pdag,
    sepsets: &BTreeMap<(usize, usize), SepSet>,
    tester: &dyn Independence,
    p: &PcParams,
) -> (Vec<Candidate>, usize, Triples) {
    let n = pdag.n();
    let adj: Vec<Vec<usize>> = (0..n).map(|v| pdag.adjacents(v)).collect();
    // Unshielded pairs with their common neighbours. Pairs without a separating set were
    // removed by background knowledge and say nothing.
    let mut pairs: Vec<((usize, usize), Vec<usize>, &SepSet)> = Vec::new();
    for (&(x, y), sep) in sepsets {
        let common: Vec<usize> = adj[x]
            .iter()
            .copied()
            .filter(|z| adj[y].binary_search(z).is_ok())
            .collect();
        if !common.is_empty() && !pdag.adjacent(x, y) {
            pairs.push(((x, y), common, sep));
        }
    }
    let mut cands = Vec::new();
    let mut ambiguous = Triples::new();
    if p.colliders == Colliders::Sepset {
        for ((x, y), common, sep) in pairs {
            for z in common {
                if !sep.set.contains(&z) {
                    cands.push((sep.p_value, x, z, y));
                }
            }
        }
        return (cands, 0, ambiguous);
    }
    let max = p.max_cond.unwrap_or(usize::MAX);
    let found: Vec<(Vec<Vec<usize>>, usize)> = pairs
        .par_iter()
        .map(|&((x, y), _, _)| {
            // The distinct subsets of the final adj(x) and adj(y) (y is not in adj(x)).
            let mut sets = subsets_up_to(&adj[x], max);
            sets.extend(subsets_up_to(&adj[y], max));
            sets.sort();
            sets.dedup();
            let tests = sets.len();
            let indep = sets
                .into_iter()
                .filter(|s| {
                    let (pv, df) = tester.p(x, y, s);
                    pv >= p.alpha && !(p.inconclusive_zero_df && df == 0.0)
                })
                .collect();
            (indep, tests)
        })
        .collect();
    let mut tests = 0;
    for (((x, y), common, sep), (indep, t)) in pairs.into_iter().zip(found) {
        tests += t;
        for z in common {
            let with = indep.iter().filter(|s| s.contains(&z)).count();
            let total = indep.len();
            // No separating set among the neighbours (the skeleton's set has left them):
            // ambiguous, as in pcalg (see the module docs).
            let collider = if total == 0 {
                None
            } else if p.colliders == Colliders::Majority {
                match (2 * with).cmp(&total) {
                    std::cmp::Ordering::Less => Some(true),
                    std::cmp::Ordering::Greater => Some(false),
                    std::cmp::Ordering::Equal => None,
                }
            } else if with == 0 {
                Some(true)
            } else if with == total {
                Some(false)
            } else {
                None
            };
            match collider {
                Some(true) => cands.push((sep.p_value, x, z, y)),
                Some(false) => {}
                None => {
                    ambiguous.insert((x, z, y));
                }
            }
        }
    }
    (cands, tests, ambiguous)
}

/// Orients the v-structures, strongest separating test first; returns the number skipped.
fn orient_v_structures(
    pdag: &mut Pdag,
    mut cands: Vec<Candidate>,
    constraints: &Constraints,
) -> usize {
    cands.sort_by(|a, b| {
        b.0.total_cmp(&a.0)
            .then((a.1, a.2, a.3).cmp(&(b.1, b.2, b.3)))
    });
    let mut skipped = 0;
    for (_, x, z, y) in cands {
        let into_ok = |g: &Pdag, u: usize| {
            g.is_directed(u, z)
                || (g.is_undirected(u, z)
                    && !constraints.is_forbidden(u, z)
                    && !g.has_directed_path(z, u))
        };
        if !(into_ok(pdag, x) && into_ok(pdag, y)) {
            skipped += 1;
            continue;
        }
        // x -> z points into z, so it cannot open a path z ~> y: y -> z stays acyclic.
        pdag.orient(x, z);
        pdag.orient(y, z);
    }
    skipped
}

/// Re-imposes constraints on a DAG from the relaxed extension: forbidden arcs are reversed
/// (or removed when reversing is forbidden or cyclic), missing required arcs added where
/// acyclic.
fn enforce(dag: &mut Dag, c: &Constraints) {
    for &(a, b) in &c.forbidden {
        if dag.has_edge(a, b) && (c.is_forbidden(b, a) || dag.try_reverse_edge(a, b).is_err()) {
            dag.remove_edge(a, b);
        }
    }
    for &(a, b) in &c.required {
        if dag.has_edge(b, a) {
            dag.remove_edge(b, a);
        }
        let _ = dag.try_add_edge(a, b);
    }
}

/// Drops the weakest parents of nodes above `max_parents` (see the module docs); the
/// dropped edges leave `pdag` too.
fn cap_parents(dag: &mut Dag, pdag: &mut Pdag, scorer: &Scorer, c: &Constraints) {
    let Some(k) = c.max_parents else {
        return;
    };
    for v in 0..dag.n() {
        while dag.parents(v).len() > k {
            let ps = dag.parents(v).to_vec();
            let best = ps
                .iter()
                .filter(|&&p| !c.is_required(p, v))
                .map(|&p| {
                    let rest: Vec<usize> = ps.iter().copied().filter(|&q| q != p).collect();
                    (scorer.local(v, &rest), p)
                })
                .max_by(|a, b| a.0.total_cmp(&b.0).then(b.1.cmp(&a.1)));
            let Some((_, p)) = best else {
                break;
            };
            dag.remove_edge(p, v);
            pdag.remove(p, v);
        }
    }
}

/// Runs PC-stable: the CPDAG's undirected edges go to [`LearnResult::undirected`], a
/// consistent extension to [`LearnResult::dag`], the number of tests to `iterations`.
pub fn learn(ctx: &LearnContext, p: &Checked<PcParams>) -> Result<LearnResult> {
    let data = ctx.scorer.data();
    // The context holds the constraints checked: PC runs without checking them again.
    let cancel = || ctx.cancelled();
    let mut out = pc_with(data.n(), &ctx.constraints, p, &Tester::new(data), &cancel)?;
    let mut dag = match extend(&out.pdag) {
        Ok(d) => d,
        Err(_) => {
            let mut d = extend_relaxed(&out.pdag);
            enforce(&mut d, &ctx.constraints);
            d
        }
    };
    cap_parents(&mut dag, &mut out.pdag, ctx.scorer, &ctx.constraints);
    let mut r = LearnResult::scored(ctx, dag);
    r.undirected = out
        .pdag
        .undirected_edges()
        .into_iter()
        .filter(|&(a, b)| r.dag.adjacent(a, b))
        .collect();
    r.iterations = out.tests;
    ctx.report(out.tests, r.score);
    Ok(r)
}

/// The registry's dispatch for PC: `--alpha`, `--max-cond`, `--orient`; it searches by
/// independence tests, not by the score.
impl crate::learn::Params for PcParams {
    fn learn(ctx: &LearnContext, p: &Checked<Self>) -> Result<LearnResult> {
        learn(ctx, p)
    }

    fn set(&mut self, o: Opt, v: &crate::learn::OptValue) -> Result<()> {
        match o {
            Opt::Alpha => self.alpha = v.real(o)?,
            Opt::MaxCond => self.max_cond = Some(v.count(o)?),
            Opt::Orient => self.colliders = Colliders::parse(v.word(o)?)?,
            _ => {}
        }
        Ok(())
    }

    fn searches_by_score(&self) -> bool {
        false
    }
}

/// `pc` in the learner registry ([`crate::learn::LEARNERS`]).
pub struct PcLearner;

impl Learner for PcLearner {
    fn name(&self) -> &'static str {
        "pc"
    }

    fn score_note(&self) -> &'static str {
        " (and, with --max-parents, which parents are kept)"
    }

    fn help(&self) -> &'static str {
        "PC-stable with independence tests (--alpha, --max-cond, --orient)"
    }

    fn defaults(&self) -> Algo {
        Algo::Pc(PcParams::default())
    }

    fn accepts(&self, o: Opt) -> bool {
        matches!(o, Opt::Alpha | Opt::MaxCond | Opt::Orient)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn combinations_in_lexicographic_order() {
        let mut idx = vec![0, 1];
        let mut all = vec![idx.clone()];
        while next_combination(&mut idx, 4) {
            all.push(idx.clone());
        }
        assert_eq!(
            all,
            vec![
                vec![0, 1],
                vec![0, 2],
                vec![0, 3],
                vec![1, 2],
                vec![1, 3],
                vec![2, 3]
            ]
        );
    }

    #[test]
    fn p_value_of_zero_df_is_one() {
        assert_eq!(p_value(0.0, 0.0), 1.0);
        // chi2(1) upper tail at 3.841459 is 0.05.
        assert!((p_value(3.841_458_820_694_124, 1.0) - 0.05).abs() < 1e-9);
    }

    /// An independence "test" that answers from a table: the listed `(x, y, S)` have the
    /// given p-value, every other test rejects (p = 0); one degree of freedom each.
    struct Oracle {
        table: HashMap<(usize, usize, Vec<usize>), f64>,
        asked: Mutex<BTreeSet<(usize, usize, Vec<usize>)>>,
    }

    impl Oracle {
        fn new(entries: &[(usize, usize, &[usize], f64)]) -> Self {
            let table = entries
                .iter()
                .map(|&(x, y, s, p)| {
                    let mut s = s.to_vec();
                    s.sort_unstable();
                    ((x.min(y), x.max(y), s), p)
                })
                .collect();
            Oracle {
                table,
                asked: Mutex::new(BTreeSet::new()),
            }
        }

        /// The same table with node `v` renamed `perm[v]`.
        fn relabelled(entries: &[(usize, usize, &[usize], f64)], perm: &[usize]) -> Self {
            let sets: Vec<Vec<usize>> = entries
                .iter()
                .map(|e| e.2.iter().map(|&v| perm[v]).collect())
                .collect();
            let moved: Vec<(usize, usize, &[usize], f64)> = entries
                .iter()
                .zip(&sets)
                .map(|(&(x, y, _, p), s)| (perm[x], perm[y], s.as_slice(), p))
                .collect();
            Oracle::new(&moved)
        }
    }

    impl Independence for Oracle {
        fn p(&self, x: usize, y: usize, s: &[usize]) -> (f64, f64) {
            let key = (x.min(y), x.max(y), s.to_vec());
            let p = self.table.get(&key).copied().unwrap_or(0.0);
            self.asked.lock().unwrap().insert(key);
            (p, 1.0)
        }

        fn computed(&self) -> usize {
            self.asked.lock().unwrap().len()
        }
    }

    fn run(n: usize, oracle: &Oracle, c: &Constraints, colliders: Colliders) -> PcOutput {
        let p = PcParams {
            colliders,
            ..Default::default()
        };
        pc_with(n, c, &p, oracle, &|| false).unwrap()
    }

    type Arcs = Vec<(usize, usize)>;

    /// (directed, undirected) edges of the PDAG.
    fn edges(o: &PcOutput) -> (Arcs, Arcs) {
        (o.pdag.directed_edges(), o.pdag.undirected_edges())
    }

    /// X = 0, Z = 1, Y = 2, W = 3; X -> Z is required. The skeleton phase removes X - Y
    /// with the empty set (Z outside it), W - Z and W - Y with {X}; the final skeleton is
    /// X -> Z - Y and X - W. Among the subsets of the final adj(X) = {Z, W} and adj(Y) =
    /// {Z}, i.e. {}, {W}, {Z}, {Z, W}, three separate X and Y: {}, {Z}, {Z, W}. So Z is in 2
    /// of the 3 separating sets: standard PC (sepset {}) makes X -> Z <- Y a collider, the
    /// majority rule a non-collider (then Meek's R1 orients Z -> Y from X -> Z), the
    /// conservative rule an ambiguous triple (and R1 may not use it: Z - Y stays).
    #[test]
    fn the_three_rules_orient_a_disputed_triple_three_ways() {
        let oracle = || {
            Oracle::new(&[
                (0, 2, &[], 0.9),
                (0, 2, &[1], 0.8),
                (0, 2, &[1, 3], 0.7),
                (1, 3, &[0], 0.9),
                (2, 3, &[0], 0.9),
            ])
        };
        let c = Constraints {
            required: vec![(0, 1)],
            ..Default::default()
        };
        let standard = run(4, &oracle(), &c, Colliders::Sepset);
        let sep = |o: &PcOutput| -> Vec<((usize, usize), Vec<usize>)> {
            o.sepsets.iter().map(|(&k, s)| (k, s.set.clone())).collect()
        };
        assert_eq!(
            sep(&standard),
            vec![((0, 2), vec![]), ((1, 3), vec![0]), ((2, 3), vec![0])]
        );
        assert_eq!(edges(&standard), (vec![(0, 1), (2, 1)], vec![(0, 3)]));
        assert_eq!((standard.ambiguous, standard.conflicts), (0, 0));
        let majority = run(4, &oracle(), &c, Colliders::Majority);
        assert_eq!(sep(&majority), sep(&standard));
        assert_eq!(edges(&majority), (vec![(0, 1), (1, 2)], vec![(0, 3)]));
        assert_eq!(majority.ambiguous, 0);
        let conservative = run(4, &oracle(), &c, Colliders::Conservative);
        assert_eq!(edges(&conservative), (vec![(0, 1)], vec![(0, 3), (1, 2)]));
        assert_eq!(conservative.ambiguous, 1);
        // Standard PC asks nothing after the skeleton; the rules ask the subsets (the two
        // triples X - Z - Y and W - X - Z; {} and {Z} and {X} were asked already).
        assert!(majority.tests > standard.tests);
        assert_eq!(majority.tests, conservative.tests);
    }

    /// X = 0, Z = 1, Y = 2, S = 3. S - Z goes at level 0; at level 1 X - Y goes with {S},
    /// X - S with {Y} and Y - S with {X}, so S ends isolated and the final skeleton is
    /// X - Z - Y. Neither {} nor {Z} separates X and Y: no separating set lies in the final
    /// neighbourhoods. Standard PC reads the skeleton's set {S} (a collider); the majority
    /// and conservative rules call the triple ambiguous, as pcalg does.
    #[test]
    fn no_separating_set_among_the_final_neighbours_is_ambiguous() {
        let oracle = || {
            Oracle::new(&[
                (1, 3, &[], 0.9),
                (0, 2, &[3], 0.6),
                (0, 3, &[2], 0.5),
                (2, 3, &[0], 0.5),
            ])
        };
        let c = Constraints::default();
        let standard = run(4, &oracle(), &c, Colliders::Sepset);
        assert_eq!(standard.sepsets[&(0, 2)].set, vec![3]);
        assert_eq!(standard.levels, 1);
        assert_eq!(edges(&standard), (vec![(0, 1), (2, 1)], vec![]));
        for rule in [Colliders::Majority, Colliders::Conservative] {
            let o = run(4, &oracle(), &c, rule);
            assert_eq!(edges(&o), (vec![], vec![(0, 1), (1, 2)]), "{rule:?}");
            assert_eq!(o.ambiguous, 1, "{rule:?}");
        }
    }

    /// Conflicting v-structures a -> b <- c and b -> c <- d over the chain a - b - c - d
    /// (a = 0 ... d = 3): the one with the stronger separating test wins whatever the node
    /// numbering, under every rule (the rules agree here: the empty set is the only
    /// separating set of each pair). Checked over all 24 numberings, both ways round.
    #[test]
    fn conflicting_v_structures_resolve_by_strength_in_any_node_order() {
        let perms = {
            let mut out = Vec::new();
            for a in 0..4 {
                for b in 0..4 {
                    for c in 0..4 {
                        for d in 0..4 {
                            let p = vec![a, b, c, d];
                            let mut q = p.clone();
                            q.sort_unstable();
                            if q == [0, 1, 2, 3] {
                                out.push(p);
                            }
                        }
                    }
                }
            }
            out
        };
        assert_eq!(perms.len(), 24);
        // (p of a ⊥ c, p of b ⊥ d) -> the expected (directed, undirected) in names.
        let cases = [
            ((0.3, 0.7), (vec![(1, 2), (3, 2)], vec![(0, 1)])),
            ((0.7, 0.3), (vec![(0, 1), (2, 1)], vec![(2, 3)])),
        ];
        for ((ac, bd), want) in cases {
            let entries: [(usize, usize, &[usize], f64); 3] =
                [(0, 2, &[], ac), (1, 3, &[], bd), (0, 3, &[], 0.9)];
            for rule in [
                Colliders::Sepset,
                Colliders::Majority,
                Colliders::Conservative,
            ] {
                for perm in &perms {
                    let o = run(
                        4,
                        &Oracle::relabelled(&entries, perm),
                        &Constraints::default(),
                        rule,
                    );
                    assert_eq!(o.conflicts, 1);
                    let inv = crate::learn::order::inverse(perm);
                    let back = |v: Vec<(usize, usize)>, undirected: bool| {
                        let mut v: Vec<(usize, usize)> = v
                            .into_iter()
                            .map(|(x, y)| (inv[x], inv[y]))
                            .map(|(x, y)| if undirected && x > y { (y, x) } else { (x, y) })
                            .collect();
                        v.sort_unstable();
                        v
                    };
                    let (d, u) = edges(&o);
                    assert_eq!(
                        (back(d, false), back(u, true)),
                        want,
                        "{rule:?} perm {perm:?}"
                    );
                }
            }
        }
    }

    /// Standard normal draws (Box–Muller on the crate's seeded RNG).
    fn normals(n: usize, seed: u64) -> Vec<f64> {
        use rand::Rng;
        let mut rng = crate::rng::rng_from_seed(seed);
        (0..n)
            .map(|_| {
                let u: f64 = 1.0 - rng.random::<f64>();
                let v: f64 = rng.random::<f64>();
                (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
            })
            .collect()
    }

    /// A data set of discrete nodes (`(name, codes, cardinality)`) and Gaussian nodes
    /// (`(name, columns)`), discrete first.
    fn mixed(
        discrete: &[(&str, Vec<usize>, usize)],
        gaussian: Vec<(&str, Vec<Vec<f64>>)>,
    ) -> Dataset {
        use crate::data::dataset::GAUSSIAN_STATE;
        let rows = discrete
            .first()
            .map(|d| d.1.len())
            .or_else(|| gaussian.first().map(|g| g.1[0].len()))
            .unwrap_or(0);
        let mut names: Vec<String> = discrete.iter().map(|d| d.0.to_string()).collect();
        let mut states: Vec<Vec<String>> = discrete
            .iter()
            .map(|d| (0..d.2).map(|k| format!("s{k}")).collect())
            .collect();
        let mut codes: Vec<Vec<usize>> = discrete.iter().map(|d| d.1.clone()).collect();
        for g in &gaussian {
            names.push(g.0.to_string());
            states.push(vec![GAUSSIAN_STATE.to_string()]);
            codes.push(vec![0; rows]);
        }
        let mut d = Dataset::new(names, states, codes).unwrap();
        for (i, (_, cols)) in gaussian.into_iter().enumerate() {
            d.set_gaussian(discrete.len() + i, cols).unwrap();
        }
        d
    }

    /// A Gaussian chain X -> Y -> Z (nodes 0, 1, 2) of `n` rows.
    fn gaussian_chain(n: usize, seed: u64) -> Dataset {
        let (e1, e2, e3) = (normals(n, seed), normals(n, seed + 1), normals(n, seed + 2));
        let x: Vec<f64> = e1.iter().map(|e| 1.0 + 2.0 * e).collect();
        let y: Vec<f64> = x.iter().zip(&e2).map(|(x, e)| 0.7 * x + e).collect();
        let z: Vec<f64> = y.iter().zip(&e3).map(|(y, e)| -1.5 * y + 3.0 + e).collect();
        mixed(&[], vec![("X", vec![x]), ("Y", vec![y]), ("Z", vec![z])])
    }

    fn corr(a: &[f64], b: &[f64]) -> f64 {
        let n = a.len() as f64;
        let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
        let sab: f64 = a.iter().zip(b).map(|(x, y)| (x - ma) * (y - mb)).sum();
        let saa: f64 = a.iter().map(|x| (x - ma).powi(2)).sum();
        let sbb: f64 = b.iter().map(|y| (y - mb).powi(2)).sum();
        sab / (saa * sbb).sqrt()
    }

    /// Two-sided normal p-value of `z`, from the chi-square(1) tail of `z²`.
    fn two_sided(z: f64) -> f64 {
        p_value(z * z, 1.0)
    }

    #[test]
    fn fisher_z_matches_the_partial_correlation_formula() {
        let d = gaussian_chain(60, 5);
        let col = |v: usize| d.gaussian(v).unwrap()[0].clone();
        let (x, y, z) = (col(0), col(1), col(2));
        let n = 60.0_f64;
        // Marginal: z = atanh(r) sqrt(N − 3).
        let r = corr(&x, &z);
        let t = fisher_z_test(&d, 0, 2, &[]).unwrap();
        let want = r.atanh() * (n - 3.0).sqrt();
        assert_eq!(t.method, CiMethod::FisherZ);
        assert!(
            (t.g2 - want * want).abs() < 1e-9 * want * want,
            "{t:?} vs {want}"
        );
        assert!((t.p_value - two_sided(want)).abs() < 1e-12);
        // Given Y: the 3×3 formula r_xz.y = (r_xz − r_xy r_yz) / sqrt((1 − r_xy²)(1 − r_yz²)).
        let (rxy, ryz) = (corr(&x, &y), corr(&y, &z));
        let partial = (r - rxy * ryz) / ((1.0 - rxy * rxy) * (1.0 - ryz * ryz)).sqrt();
        let t = fisher_z_test(&d, 0, 2, &[1]).unwrap();
        let want = partial.atanh() * (n - 4.0).sqrt();
        assert!((t.g2 - want * want).abs() < 1e-9, "{t:?} vs {want}");
        assert!((t.p_value - two_sided(want)).abs() < 1e-9);
        assert_eq!(t.df, 1.0);
        // Cross-check: −N/2 ln(1 − r²) = LL(x | y, S) − LL(x | S) (MLE Gaussian likelihoods).
        let ll = |c: usize, ps: &[usize]| mixed_ll(&d, c, ps).unwrap().0;
        let gain = ll(0, &[1, 2]) - ll(0, &[1]);
        assert!(
            (-n / 2.0 * (1.0 - partial * partial).ln() - gain).abs() < 1e-8 * gain.abs().max(1.0)
        );
        // Symmetric and free of the node order, to the bit.
        let back = fisher_z_test(&d, 2, 0, &[1]).unwrap();
        assert_eq!(back, t);
        let p = d.select_nodes(&[2, 0, 1]);
        assert_eq!(fisher_z_test(&p, 1, 0, &[2]).unwrap(), t);
        // ci_test dispatches to it.
        assert_eq!(ci_test(&d, 0, 2, &[1]).unwrap(), t);
    }

    #[test]
    fn fisher_z_accepts_the_chains_independence_and_rejects_the_dependence() {
        let d = gaussian_chain(2000, 11);
        let given_y = ci_test(&d, 0, 2, &[1]).unwrap();
        assert!(given_y.p_value > 0.05, "{given_y:?}");
        let marginal = ci_test(&d, 0, 2, &[]).unwrap();
        assert!(marginal.p_value < 1e-12, "{marginal:?}");
        // Conditioning on the endpoint does not separate the neighbours.
        assert!(ci_test(&d, 0, 1, &[2]).unwrap().p_value < 1e-12);
    }

    #[test]
    fn fisher_z_is_inconclusive_on_a_determined_node_and_refuses_other_nodes() {
        let x = normals(50, 3);
        let y: Vec<f64> = x.iter().map(|v| 2.0 * v + 1.0).collect();
        let z = normals(50, 4);
        let d = mixed(
            &[("T", (0..50).map(|i| i % 2).collect(), 2)],
            vec![("X", vec![x]), ("Y", vec![y]), ("Z", vec![z])],
        );
        // Y is a linear function of X: given X, nothing is left of it.
        let t = fisher_z_test(&d, 2, 3, &[1]).unwrap();
        assert_eq!((t.df, t.p_value), (0.0, 1.0));
        // Perfectly correlated, not determined by S: p = 0.
        assert_eq!(fisher_z_test(&d, 1, 2, &[]).unwrap().p_value, 0.0);
        let e = fisher_z_test(&d, 0, 1, &[]).unwrap_err();
        assert_eq!(e.kind(), crate::ErrorKind::BadParameter);
        assert!(e.to_string().contains("'T'"), "{e}");
        assert!(ci_test(&d, 1, 1, &[]).is_err());
        assert!(ci_test(&d, 1, 2, &[7]).is_err());
    }

    /// T (discrete, 3 states) -> Y -> Z (Gaussian), with a 2-dimensional Gaussian W = Z + noise.
    fn mixed_chain(n: usize, seed: u64) -> Dataset {
        use rand::Rng;
        let mut rng = crate::rng::rng_from_seed(seed);
        let t: Vec<usize> = (0..n).map(|_| rng.random_range(0..3)).collect();
        let (e1, e2) = (normals(n, seed + 1), normals(n, seed + 2));
        let (e3, e4) = (normals(n, seed + 3), normals(n, seed + 4));
        let y: Vec<f64> = t
            .iter()
            .zip(&e1)
            .map(|(&t, e)| [0.0, 1.0, -0.5][t] + e)
            .collect();
        let z: Vec<f64> = y.iter().zip(&e2).map(|(y, e)| 0.8 * y + e).collect();
        let w0: Vec<f64> = z.iter().zip(&e3).map(|(z, e)| z + e).collect();
        let w1: Vec<f64> = z.iter().zip(&e4).map(|(z, e)| 0.5 * z - e).collect();
        mixed(
            &[("T", t, 3)],
            vec![("Y", vec![y]), ("Z", vec![z]), ("W", vec![w0, w1])],
        )
    }

    #[test]
    fn the_likelihood_ratio_test_on_a_mixed_chain() {
        let d = mixed_chain(2000, 21);
        let (t, y, z, w) = (0, 1, 2, 3);
        let given_y = ci_test(&d, t, z, &[y]).unwrap();
        assert_eq!(given_y.method, CiMethod::LikelihoodRatio);
        assert!(given_y.p_value > 0.05, "{given_y:?}");
        // Z | T, Y against Z | Y, as the CLG counts parameters: (3 configurations − 1) ×
        // (intercept, slope, variance).
        assert_eq!(given_y.df, 6.0);
        let marginal = ci_test(&d, t, y, &[]).unwrap();
        assert!(marginal.p_value < 1e-12, "{marginal:?}");
        // Y | T against Y: (3 − 1) × (intercept, variance).
        assert_eq!(marginal.df, 4.0);
        // Multi-dimensional W: the LR test, W ⊥ Y | Z accepted, W ⊥ Y rejected.
        let wy = ci_test(&d, w, y, &[z]).unwrap();
        assert_eq!(wy.method, CiMethod::LikelihoodRatio);
        assert!(wy.p_value > 0.05, "{wy:?}");
        assert!(ci_test(&d, w, y, &[]).unwrap().p_value < 1e-12);
        // Discrete child with a Gaussian in S: T ⊥ W | Z.
        assert!(ci_test(&d, t, w, &[z]).unwrap().p_value > 0.01);
        // Symmetric and free of the node order, to the bit; p-values in [0, 1].
        let perm = d.select_nodes(&[3, 2, 0, 1]); // W, Z, T, Y
        let moved = [3usize, 2, 0, 1];
        let inv = crate::learn::order::inverse(&moved);
        let sets: [&[usize]; 4] = [&[], &[1], &[2], &[1, 2]];
        for (a, b) in [(t, z), (t, y), (w, y), (t, w), (y, z)] {
            for s in sets.iter().filter(|s| !s.contains(&a) && !s.contains(&b)) {
                let one = ci_test(&d, a, b, s).unwrap();
                assert!((0.0..=1.0).contains(&one.p_value), "{one:?}");
                assert_eq!(ci_test(&d, b, a, s).unwrap(), one);
                let ps: Vec<usize> = s.iter().map(|&v| inv[v]).collect();
                assert_eq!(
                    ci_test(&perm, inv[b], inv[a], &ps).unwrap(),
                    one,
                    "{a} {b} {s:?}"
                );
            }
        }
        // The cached tester gives the same p-values as the public test.
        let tester = Tester::new(&d);
        let one = ci_test(&d, t, z, &[y]).unwrap();
        assert_eq!(tester.p(z, t, &[y]), (one.p_value, one.df));
    }

    #[test]
    fn discrete_families_keep_the_g2_test() {
        let d = mixed_chain(300, 2);
        let g = ci_test(&d, 0, 0, &[]);
        assert!(g.is_err());
        let data = Dataset::new(
            vec!["A".into(), "B".into(), "C".into()],
            vec![vec!["0".into(), "1".into()]; 3],
            vec![
                (0..40).map(|i| i % 2).collect(),
                (0..40).map(|i| (i / 3) % 2).collect(),
                (0..40).map(|i| (i / 5) % 2).collect(),
            ],
        )
        .unwrap();
        assert_eq!(
            ci_test(&data, 0, 1, &[2]).unwrap(),
            g2_test(&data, 0, 1, &[2])
        );
        assert_eq!(g2_test(&data, 0, 1, &[2]).method, CiMethod::G2);
    }

    #[test]
    fn pc_learns_a_mixed_chain_and_fails_cleanly_without_rows() {
        let d = mixed_chain(2000, 21);
        let o = pc(
            &d,
            &Constraints::default(),
            &PcParams::default().check().unwrap(),
            &|| false,
        )
        .unwrap();
        let mut skeleton: Vec<(usize, usize)> = o.pdag.undirected_edges();
        skeleton.extend(
            o.pdag
                .directed_edges()
                .into_iter()
                .map(|(a, b)| (a.min(b), a.max(b))),
        );
        skeleton.sort_unstable();
        assert_eq!(skeleton, vec![(0, 1), (1, 2), (2, 3)]);
        // Without rows the Gaussian likelihoods are an error, and so is the run (Fisher's z
        // alone would only be inconclusive, as the G² test is).
        let empty = mixed(&[("T", vec![], 2)], vec![("Y", vec![vec![]])]);
        let e = pc(
            &empty,
            &Constraints::default(),
            &PcParams::default().check().unwrap(),
            &|| false,
        );
        assert!(e.is_err(), "{e:?}");
        let empty = mixed(&[], vec![("X", vec![vec![]]), ("Y", vec![vec![]])]);
        let o = pc(
            &empty,
            &Constraints::default(),
            &PcParams::default().check().unwrap(),
            &|| false,
        )
        .unwrap();
        assert_eq!(o.pdag.undirected_edges(), vec![(0, 1)]);
    }

    #[test]
    fn orient_names_parse_back() {
        for (c, name) in Colliders::ALL {
            assert_eq!(Colliders::parse(name).unwrap(), c);
            assert_eq!(c.name(), name);
        }
        let e = Colliders::parse("sepset").unwrap_err();
        assert_eq!(e.kind(), crate::ErrorKind::BadParameter);
        assert!(
            matches!(&e, Error::Param(p) if p.param == "--orient" && p.value == "'sepset'"),
            "{e:?}"
        );
        assert_eq!(
            e.to_string(),
            "--orient 'sepset': expected 'standard', 'conservative' or 'majority'"
        );
        assert_eq!(PcParams::default().colliders, Colliders::Majority);
    }
}
