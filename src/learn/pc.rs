//! PC-stable (Colombo & Maathuis 2014) with the G² test of conditional independence.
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
//! **Test.** G² = 2 Σ n_xyz ln(n_xyz n_z / (n_xz n_yz)), computed from the counts of
//! [`family_counts`] (hard or soft/fractional) as 2 (Σ n_xyz ln n_xyz + Σ n_z ln n_z −
//! Σ n_xz ln n_xz − Σ n_yz ln n_yz), so sparse tables work too. Degrees of freedom use the
//! adjustment of bnlearn's `mi-adf` / `x2-adf` tests: the sum over observed strata `z` of
//! (number of `x` states seen in `z` − 1) × (number of `y` states seen in `z` − 1), instead
//! of (r_x − 1)(r_y − 1) q_S; with 0 degrees of freedom the statistic is 0 and p = 1. The
//! p-value is the chi-square upper tail (statrs). By default
//! ([`PcParams::inconclusive_zero_df`]) a test with 0 degrees of freedom does not remove an
//! edge: it happens when `S` determines `x` or `y`, and says nothing about independence.
//!
//! **Orientation.** Required arcs first, then for each forbidden arc `a -> b` whose pair is
//! adjacent the arc `b -> a` (background knowledge; one that would close a directed cycle
//! with the earlier ones removes the edge). Then v-structures: every unshielded triple
//! `x - z - y` with `z` outside the separating set of `x, y` is a candidate; candidates are
//! applied strongest first (the highest p-value of the separating test, ties by node
//! indices), and a candidate is skipped whole if it would reverse an arc already oriented,
//! orient a forbidden arc or close a directed cycle (counted in [`PcOutput::conflicts`]).
//! Finally Meek's rules R1–R4 ([`meek`]) to a fixpoint. The result is the CPDAG (with
//! background knowledge, a maximally oriented PDAG).
//!
//! **DAG.** A consistent extension ([`extend`]); when noisy tests made the PDAG
//! inconsistent, [`extend_relaxed`] (then constraints are re-imposed: a forbidden arc is
//! reversed or removed, a required one added where acyclic). With `max_parents`, a node
//! with too many parents drops, one at a time, the parent (not required) whose removal
//! leaves the best local score, and the dropped edge leaves the CPDAG too.

use std::collections::{BTreeMap, HashMap};
use std::sync::{Arc, Mutex};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use statrs::distribution::{ChiSquared, ContinuousCDF};

use crate::data::dataset::Dataset;
use crate::learn::{Constraints, LearnContext, LearnResult};
use crate::network::cpdag::{extend, extend_relaxed, meek, Pdag};
use crate::network::dag::Dag;
use crate::score::counts::{family_counts, FamilyCounts};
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
    /// or `y` constant, as when `S` determines one of them) as inconclusive: it never
    /// removes an edge. Without this, deterministic nodes (ASIA's `either`) lose their
    /// children to their parents.
    pub inconclusive_zero_df: bool,
    /// How unshielded triples are classified as colliders.
    pub colliders: Colliders,
}

impl PcParams {
    /// Checks the parameters before learning: `alpha` in (0, 1).
    pub fn check(&self) -> Result<()> {
        if !(self.alpha > 0.0 && self.alpha < 1.0) {
            return Err(Error::bad_param(format!(
                "pc: alpha must be in (0, 1), got {}",
                self.alpha
            )));
        }
        Ok(())
    }
}

/// How PC decides whether an unshielded triple `x - z - y` is a collider `x -> z <- y`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Colliders {
    /// Classic PC: a collider iff `z` is not in the separating set found for `x, y`.
    Sepset,
    /// Majority rule (Colombo & Maathuis 2014): test `x ⊥ y | S` for every `S` inside the
    /// final `adj(x) \ {y}` or `adj(y) \ {x}` (up to `max_cond`); a collider iff fewer than
    /// half of the separating sets found contain `z`, ambiguous (left unoriented) at exactly
    /// half. Order independent and robust to a single weak test.
    #[default]
    Majority,
    /// Conservative rule (Ramsey et al. 2006): as [`Colliders::Majority`], but a collider
    /// only if no separating set contains `z`, a non-collider only if all do, else ambiguous.
    Conservative,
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

/// The result of one G² test of `x ⊥ y | S`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CiTest {
    /// The G² statistic.
    pub g2: f64,
    /// Degrees of freedom (adjusted for empty strata and states, see the module docs).
    pub df: f64,
    /// Chi-square upper-tail p-value (1 when `df` is 0).
    pub p_value: f64,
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
    }
}

/// Cached marginal tables keyed by (variable, sorted conditioning set).
type MarginalCache = Mutex<HashMap<(usize, Vec<usize>), Arc<Marginal>>>;

/// Cached (p-value, df) keyed by (smaller node, larger node, sorted conditioning set).
type PValueCache = Mutex<HashMap<(usize, usize, Vec<usize>), (f64, f64)>>;

/// A G² tester that caches the marginal tables `v | S` (shared by many tests).
struct Tester<'a> {
    data: &'a Dataset,
    cache: MarginalCache,
    results: PValueCache,
}

impl<'a> Tester<'a> {
    fn new(data: &'a Dataset) -> Self {
        Tester {
            data,
            cache: Mutex::new(HashMap::new()),
            results: Mutex::new(HashMap::new()),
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
        // G² is symmetric in x and y: always count the smaller as the child.
        let (x, y) = (key.0, key.1);
        let mut ys = Vec::with_capacity(s.len() + 1);
        ys.push(y);
        ys.extend_from_slice(s);
        let joint = family_counts(self.data, x, &ys);
        let (mx, my) = (self.marginal(x, s), self.marginal(y, s));
        let q_s: f64 = s.iter().map(|&v| self.data.cardinality(v) as f64).product();
        let (g2, df) = g2_from(&joint, &mx, &my, q_s);
        let r = (p_value(g2, df), df);
        self.results.lock().expect("cache lock").insert(key, r);
        r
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

/// The skeleton phase and orientation of PC-stable on `data` (see the module docs).
/// `cancel` is checked between levels; a cancelled run orients the skeleton it has.
pub fn pc(
    data: &Dataset,
    constraints: &Constraints,
    p: &PcParams,
    cancel: &dyn Fn() -> bool,
) -> Result<PcOutput> {
    p.check()?;
    let n = data.n();
    constraints.check(n, data.names())?;
    let tester = Tester::new(data);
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
            .map(|&(a, b)| test_edge(&tester, &frozen, a, b, level, p))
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
    let (cands, more_tests, ambiguous) = collider_candidates(&pdag, &sepsets, &tester, p);
    // Requests counted both phases, repeated ones included; report the distinct tests.
    debug_assert!(tests + more_tests >= tester.computed());
    tests = tester.computed();
    let conflicts = orient_v_structures(&mut pdag, cands, constraints);
    meek(&mut pdag);
    Ok(PcOutput {
        pdag,
        sepsets,
        tests,
        levels: level.saturating_sub(1),
        conflicts,
        ambiguous,
    })
}

/// Tests one edge at one level; returns the separating set found (if any) and the number
/// of tests run.
fn test_edge(
    tester: &Tester,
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

/// The collider candidates `(priority, x, z, y)` under the parameters' rule, the number of
/// extra tests run and the number of ambiguous triples.
fn collider_candidates(
    pdag: &Pdag,
    sepsets: &BTreeMap<(usize, usize), SepSet>,
    tester: &Tester,
    p: &PcParams,
) -> (Vec<Candidate>, usize, usize) {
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
    if p.colliders == Colliders::Sepset {
        for ((x, y), common, sep) in pairs {
            for z in common {
                if !sep.set.contains(&z) {
                    cands.push((sep.p_value, x, z, y));
                }
            }
        }
        return (cands, 0, 0);
    }
    let max = p.max_cond.unwrap_or(usize::MAX);
    let found: Vec<(Vec<Vec<usize>>, usize)> = pairs
        .par_iter()
        .map(|&((x, y), _, _)| {
            let side = |a: usize, b: usize| -> Vec<usize> {
                adj[a].iter().copied().filter(|&v| v != b).collect()
            };
            let mut sets = subsets_up_to(&side(x, y), max);
            sets.extend(subsets_up_to(&side(y, x), max));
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
    let mut ambiguous = 0;
    for (((x, y), common, sep), (indep, t)) in pairs.into_iter().zip(found) {
        tests += t;
        for z in common {
            let with = indep.iter().filter(|s| s.contains(&z)).count();
            let total = indep.len();
            let collider = if total == 0 {
                // No set separates them now: fall back on the skeleton's separating set.
                Some(!sep.set.contains(&z))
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
                None => ambiguous += 1,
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
pub fn learn(ctx: &LearnContext, p: &PcParams) -> Result<LearnResult> {
    let data = ctx.scorer.data();
    let mut out = pc(data, ctx.constraints, p, &|| ctx.cancelled())?;
    let mut dag = match extend(&out.pdag) {
        Ok(d) => d,
        Err(_) => {
            let mut d = extend_relaxed(&out.pdag);
            enforce(&mut d, ctx.constraints);
            d
        }
    };
    cap_parents(&mut dag, &mut out.pdag, ctx.scorer, ctx.constraints);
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
}
