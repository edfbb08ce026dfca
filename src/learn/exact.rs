//! Exact search: the score-optimal DAG by dynamic programming over node subsets
//! (Silander & Myllymäki 2006).
//!
//! Phases:
//! 1. **Local scores.** For every node `v`, the local score of every admissible parent set:
//!    at most `k` parents (the smaller of [`ExactParams::max_parents`] and the context's
//!    `max_parents`), containing all required parents of `v` and no forbidden one.
//! 2. **Best parent sets.** For every node `v` and every subset `S` of the other nodes,
//!    `bps(v, S)` = the best local score of `v` over admissible parent sets inside `S`, by the
//!    recurrence `bps(v, S) = max(score(v, S) if admissible, max_{x∈S} bps(v, S∖{x}))`,
//!    filled in increasing subset order (every subset before its supersets). One `f64` per
//!    entry: `n · 2^(n-1)` of them. No argmax is stored: the maximum copies values exactly,
//!    so the reconstruction walks down from `S` along equal entries to the parent set.
//! 3. **Best sinks.** For every subset `W` of nodes, the best score of a DAG on `W` is
//!    `max_{v∈W} best(W∖{v}) + bps(v, W∖{v})`; the best sink is kept (`u8`) per subset.
//! 4. **Reconstruction.** Peel sinks from the full set to get the order (reversed) and each
//!    sink's best parent set among its predecessors.
//!
//! The memory those tables need is estimated from `n` and the bound *before* anything is
//! allocated; a problem above the budget (or above [`ExactParams::max_nodes`]) is refused
//! with an [`Error::TooLarge`] naming the node count, the bound and the bytes needed.
//! Ties are broken deterministically (lowest sink index, lowest removed parent first), and
//! the parallel phase (rayon over nodes) computes per-node tables independently, so the
//! result does not depend on the thread count.

use crate::learn::checked::Checked;
use crate::learn::learner::Learner;
use crate::learn::learner::Opt;
use crate::learn::Algo;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::learn::{LearnContext, LearnResult};
use crate::network::dag::Dag;
use crate::{Error, Result};

/// Default memory budget: 8 GiB.
pub const DEFAULT_MEMORY_BUDGET: u64 = 8 << 30;

/// Default largest problem: 26 nodes (with no bound the tables then need about 7 GiB).
pub const DEFAULT_MAX_NODES: usize = 26;

/// Hard ceiling on the node count, whatever the parameters say (subset masks are `u64`
/// and table indices `usize`).
pub const HARD_MAX_NODES: usize = 40;

/// Above this many families the local scores are computed without the scorer's cache
/// (`Scorer::compute`), since the cache would then hold more than the tables themselves.
const CACHE_FAMILY_LIMIT: u128 = 1 << 20;

/// Approximate bytes of one entry of the scorer's cache (key, boxed parents, value, map
/// overhead), for the estimate.
const CACHE_ENTRY_BYTES: u128 = 96;

/// Parameters of the exact learner.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ExactParams {
    /// Bound on the parent-set size; the learner uses the smaller of this and the context's
    /// `constraints.max_parents` (none = no bound).
    pub max_parents: Option<usize>,
    /// Memory the tables may use, in bytes (none = [`DEFAULT_MEMORY_BUDGET`]).
    pub memory_budget_bytes: Option<u64>,
    /// Largest node count accepted (none = [`DEFAULT_MAX_NODES`]).
    pub max_nodes: Option<usize>,
}

impl ExactParams {
    /// Checks the parameters before learning: a node limit in 1 to [`HARD_MAX_NODES`] and a
    /// memory budget above 0 bytes.
    pub fn check(&self) -> Result<Checked<Self>> {
        if let Some(m) = self.max_nodes {
            if m == 0 || m > HARD_MAX_NODES {
                return Err(Error::param(
                    "exact",
                    "max_nodes",
                    m,
                    format!("1 to {HARD_MAX_NODES}"),
                ));
            }
        }
        if self.memory_budget_bytes == Some(0) {
            return Err(Error::param(
                "exact",
                "memory_budget_bytes",
                0,
                "above 0 bytes",
            ));
        }
        Ok(Checked::assume_checked(self.clone()))
    }
}

/// Number of subsets of size at most `k` of a set of `m` elements (saturating).
fn subsets_up_to(m: usize, k: usize) -> u128 {
    let mut total: u128 = 0;
    let mut c: u128 = 1; // C(m, j)
    for j in 0..=k.min(m) {
        total = total.saturating_add(c);
        c = c.saturating_mul((m - j) as u128) / (j as u128 + 1);
    }
    total
}

/// Number of local scores (families) the exact learner computes on `n` nodes with parent
/// bound `bound` (none = no bound), before forbidden and required arcs reduce it; its run
/// time is about proportional to this times the number of rows. Saturates.
pub fn families_to_score(n: usize, bound: Option<usize>) -> u128 {
    if n == 0 {
        return 0;
    }
    let k = bound.unwrap_or(n - 1).min(n - 1);
    (n as u128).saturating_mul(subsets_up_to(n - 1, k))
}

/// Bytes the exact learner allocates on `n` nodes with parent bound `bound` (none = no
/// bound), ignoring the (small) reduction forbidden and required arcs bring: the
/// best-parent-set tables (`n · 2^(n-1)` `f64`), the sink tables (`2^n` `f64` + `u8`), the
/// family list and, when the scorer's cache is used for the local scores, its entries.
/// Saturates at `u128::MAX`.
pub fn memory_needed(n: usize, bound: Option<usize>) -> u128 {
    if n == 0 {
        return 0;
    }
    if n > 100 {
        return u128::MAX;
    }
    let families = families_to_score(n, bound);
    let half: u128 = 1u128 << (n - 1);
    let bps = (n as u128) * half * 8;
    let sinks = 2 * half * 9;
    let fam = families.saturating_mul(12);
    let cache = if families <= CACHE_FAMILY_LIMIT {
        families * CACHE_ENTRY_BYTES
    } else {
        0
    };
    bps.saturating_add(sinks)
        .saturating_add(fam)
        .saturating_add(cache)
}

/// Human-readable bytes (GiB / MiB / KiB).
fn human(bytes: u128) -> String {
    let b = bytes as f64;
    if b >= (1u64 << 30) as f64 {
        format!("{:.1} GiB", b / (1u64 << 30) as f64)
    } else if b >= (1u64 << 20) as f64 {
        format!("{:.1} MiB", b / (1u64 << 20) as f64)
    } else {
        format!("{:.1} KiB", b / 1024.0)
    }
}

/// Compresses `set` (a node mask not containing `v`) to the index space of `v`'s table,
/// where node `u` has bit `u` if `u < v` and bit `u - 1` if `u > v`.
#[inline]
fn compress(set: u64, v: usize) -> u64 {
    let low = (1u64 << v) - 1;
    (set & low) | ((set >> (v + 1)) << v)
}

/// The inverse of [`compress`]: node indices of a compressed mask of `v`'s table.
fn expand(mask: u64, v: usize) -> Vec<usize> {
    let mut out = Vec::with_capacity(mask.count_ones() as usize);
    let mut m = mask;
    while m != 0 {
        let b = m.trailing_zeros() as usize;
        out.push(if b < v { b } else { b + 1 });
        m &= m - 1;
    }
    out
}

/// Admissible parent sets of one node, as compressed masks of its table.
struct NodeFamilies {
    /// Compressed mask of the required parents.
    required: u64,
    /// Compressed mask of the forbidden parents.
    forbidden: u64,
    /// Bound on the parent count.
    k: usize,
}

impl NodeFamilies {
    fn admissible(&self, mask: u64) -> bool {
        mask & self.required == self.required
            && mask & self.forbidden == 0
            && mask.count_ones() as usize <= self.k
    }

    /// All admissible masks, in increasing order of size, then of mask.
    fn enumerate(&self, m: usize) -> Vec<u64> {
        let free: Vec<u64> = (0..m)
            .map(|b| 1u64 << b)
            .filter(|&bit| bit & (self.required | self.forbidden) == 0)
            .collect();
        let extra = self.k.saturating_sub(self.required.count_ones() as usize);
        let mut out = Vec::new();
        // Combinations of `free` of each size j <= extra, in lexicographic order.
        for j in 0..=extra.min(free.len()) {
            let mut idx: Vec<usize> = (0..j).collect();
            loop {
                out.push(idx.iter().fold(self.required, |acc, &i| acc | free[i]));
                // Next combination.
                let mut i = j;
                loop {
                    if i == 0 {
                        break;
                    }
                    i -= 1;
                    if idx[i] < free.len() - j + i {
                        idx[i] += 1;
                        for t in i + 1..j {
                            idx[t] = idx[t - 1] + 1;
                        }
                        i = usize::MAX;
                        break;
                    }
                }
                if i != usize::MAX {
                    break;
                }
            }
        }
        out
    }
}

/// Runs the exact learner.
#[expect(
    clippy::too_many_lines,
    reason = "the four phases of the dynamic programme (commented below) share its score and parent-set tables"
)]
pub fn learn(ctx: &LearnContext, p: &Checked<ExactParams>) -> Result<LearnResult> {
    let n = ctx.n();
    let names = ctx.scorer.data().names();
    let required_dag = ctx.constraints.required_dag();
    let k = match (p.max_parents, ctx.constraints.max_parents) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (a, b) => a.or(b),
    };
    let max_nodes = p.max_nodes.unwrap_or(DEFAULT_MAX_NODES).min(HARD_MAX_NODES);
    let bound_text = k.map_or("no max-parents bound".to_string(), |k| {
        format!("max-parents {k}")
    });
    if n > max_nodes {
        return Err(Error::too_large(format!(
            "exact: {n} nodes is above the limit of {max_nodes} nodes for exact search \
             ({bound_text}, about {} needed); use hc, tabu or order-search, or learn on \
             a subset of the nodes",
            human(memory_needed(n, k))
        )));
    }
    let budget = p.memory_budget_bytes.unwrap_or(DEFAULT_MEMORY_BUDGET);
    let needed = memory_needed(n, k);
    if needed > budget as u128 {
        return Err(Error::too_large(format!(
            "exact: {n} nodes with {bound_text} needs about {} ({needed} bytes) for its \
             tables, above the memory budget of {} ({budget} bytes); lower the node count \
             or max-parents, raise the budget, or use hc, tabu or order-search",
            human(needed),
            human(budget as u128)
        )));
    }
    if n == 0 {
        return Ok(LearnResult::scored(ctx, Dag::new(0)));
    }
    let m = n - 1;
    let kk = k.unwrap_or(m).min(m);
    let families: Vec<NodeFamilies> = (0..n)
        .map(|v| {
            let mut required = 0u64;
            let mut forbidden = 0u64;
            for u in (0..n).filter(|&u| u != v) {
                let bit = compress(1u64 << u, v);
                if required_dag.has_edge(u, v) {
                    required |= bit;
                }
                if ctx.constraints.is_forbidden(u, v) {
                    forbidden |= bit;
                }
            }
            NodeFamilies {
                required,
                forbidden,
                k: kk,
            }
        })
        .collect();
    let family_count: u128 = (n as u128) * subsets_up_to(m, kk);
    let use_cache = family_count <= CACHE_FAMILY_LIMIT;
    let local = |v: usize, parents: &[usize]| {
        if use_cache {
            ctx.scorer.local(v, parents)
        } else {
            ctx.scorer.compute(v, parents)
        }
    };
    if ctx.cancelled() {
        return Err(Error::cancelled("exact: cancelled"));
    }

    // Phases 1 and 2, per node: local scores, then best parent sets in place.
    let half = 1usize << m;
    let tables: Vec<Option<Vec<f64>>> = (0..n)
        .into_par_iter()
        .map(|v| {
            if ctx.cancelled() {
                return None;
            }
            let fam = &families[v];
            let mut t = vec![f64::NEG_INFINITY; half];
            for mask in fam.enumerate(m) {
                t[mask as usize] = local(v, &expand(mask, v));
            }
            if ctx.cancelled() {
                return None;
            }
            for s in 1..half {
                let mut best = t[s];
                let mut rest = s;
                while rest != 0 {
                    let bit = rest & rest.wrapping_neg();
                    let c = t[s ^ bit];
                    if c > best {
                        best = c;
                    }
                    rest ^= bit;
                }
                t[s] = best;
            }
            Some(t)
        })
        .collect();
    let mut bps: Vec<Vec<f64>> = Vec::with_capacity(n);
    for t in tables {
        match t {
            Some(t) => bps.push(t),
            None => return Err(Error::cancelled("exact: cancelled")),
        }
    }
    if ctx.cancelled() {
        return Err(Error::cancelled("exact: cancelled"));
    }

    // Phase 3: best sinks.
    let full = 1usize << n;
    let mut best = vec![f64::NEG_INFINITY; full];
    let mut sink = vec![u8::MAX; full];
    best[0] = 0.0;
    for w in 1..full {
        let mut b = f64::NEG_INFINITY;
        let mut s = u8::MAX;
        let mut rest = w;
        while rest != 0 {
            let bit = rest & rest.wrapping_neg();
            let v = bit.trailing_zeros() as usize;
            let pred = w ^ bit;
            let c = best[pred] + bps[v][compress(pred as u64, v) as usize];
            if c > b {
                b = c;
                s = v as u8;
            }
            rest ^= bit;
        }
        best[w] = b;
        sink[w] = s;
    }
    ctx.report(1, best[full - 1]);
    if ctx.cancelled() {
        return Err(Error::cancelled("exact: cancelled"));
    }

    // Phase 4: reconstruction.
    let mut dag = Dag::new(n);
    let mut order_rev = Vec::with_capacity(n);
    let mut w = full - 1;
    while w != 0 {
        let v = sink[w] as usize;
        if v >= n {
            // Only possible if no DAG satisfies the constraints, which `check` rules out.
            return Err(Error::inconsistent(
                "exact: no DAG satisfies the constraints within the parent bound",
            ));
        }
        let pred = w ^ (1 << v);
        let table = &bps[v];
        let fam = &families[v];
        let mut t = compress(pred as u64, v);
        let target = table[t as usize];
        let parents = loop {
            if fam.admissible(t) {
                let ps = expand(t, v);
                if local(v, &ps) == target {
                    break ps;
                }
            }
            let mut rest = t;
            let mut next = None;
            while rest != 0 {
                let bit = rest & rest.wrapping_neg();
                if table[(t ^ bit) as usize] == target {
                    next = Some(t ^ bit);
                    break;
                }
                rest ^= bit;
            }
            match next {
                Some(x) => t = x,
                None => {
                    return Err(Error::internal(format!(
                        "exact: internal error reconstructing the parents of {}",
                        names[v]
                    )))
                }
            }
        };
        dag.try_set_parents(v, &parents)
            .map_err(|e| e.named(names))?;
        order_rev.push(v);
        w = pred;
    }
    order_rev.reverse();
    let mut res = LearnResult::scored(ctx, dag);
    res.order = Some(order_rev);
    res.iterations = family_count.min(usize::MAX as u128) as usize;
    Ok(res)
}

/// The registry's dispatch for exact search (no options of its own).
impl crate::learn::Params for ExactParams {
    fn learn(ctx: &LearnContext, p: &Checked<Self>) -> Result<LearnResult> {
        learn(ctx, p)
    }
}

/// Above this many local scores `bnlab learn --algo exact` warns that it will take long
/// (about a minute of counting at 5 000 rows on this machine's kind of core).
const LONG_RUN_FAMILIES: u128 = 2_000_000;

/// `exact` in the learner registry ([`crate::learn::LEARNERS`]).
pub struct ExactLearner;

impl Learner for ExactLearner {
    fn name(&self) -> &'static str {
        "exact"
    }

    fn help(&self) -> &'static str {
        "score-optimal DAG by dynamic programming over subsets (small networks)"
    }

    fn defaults(&self) -> Algo {
        Algo::Exact(ExactParams::default())
    }

    fn accepts(&self, _o: Opt) -> bool {
        false
    }

    fn long_run_note(
        &self,
        nodes: usize,
        rows: usize,
        max_parents: Option<usize>,
    ) -> Option<String> {
        // The DP is exact and cannot be cut short; say up front when it will be long.
        let families = families_to_score(nodes, max_parents);
        (families > LONG_RUN_FAMILIES).then(|| {
            format!(
                "exact: {families} parent sets to score on {nodes} nodes x {rows} rows; this can \
                 take many minutes (--max-parents 3 needs {})",
                families_to_score(nodes, Some(3))
            )
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn families_to_score_counts_bounded_parent_sets() {
        // 4 nodes, each with 3 candidates: 2^3 = 8 sets each unbounded; with at most one
        // parent 1 + 3 = 4 each.
        assert_eq!(families_to_score(4, None), 32);
        assert_eq!(families_to_score(4, Some(1)), 16);
        // CHILD-sized: 20 x (1 + 19 + 171 + 969) with max-parents 3.
        assert_eq!(families_to_score(20, Some(3)), 20 * 1160);
        assert_eq!(families_to_score(20, None), 20 << 19);
        assert_eq!(families_to_score(0, None), 0);
    }

    #[test]
    fn compress_expand_roundtrip() {
        for v in 0..6 {
            for set in 0u64..64 {
                if set & (1 << v) != 0 {
                    continue;
                }
                let c = compress(set, v);
                let nodes = expand(c, v);
                let back = nodes.iter().fold(0u64, |a, &u| a | (1 << u));
                assert_eq!(back, set);
            }
        }
    }

    #[test]
    fn one_and_two_nodes() {
        use crate::data::dataset::Dataset;
        use crate::learn::Constraints;
        use crate::score::{ScoreKind, Scorer};
        let states = vec![vec!["a".to_string(), "b".to_string()]; 2];
        // Strongly dependent columns.
        let x: Vec<usize> = (0..40).map(|i| (i / 3) % 2).collect();
        let y: Vec<usize> = x
            .iter()
            .enumerate()
            .map(|(i, &v)| if i % 10 == 0 { 1 - v } else { v })
            .collect();
        let data = Dataset::new(vec!["X".into(), "Y".into()], states, vec![x, y]).unwrap();
        let scorer = Scorer::new(&data, ScoreKind::Bic);
        let cons = Constraints::default();
        let ctx = LearnContext::new(&scorer, &cons).unwrap();
        let res = learn(&ctx, &ExactParams::default().check().unwrap()).unwrap();
        let best = [
            Dag::new(2),
            Dag::from_edges(2, &[(0, 1)]).unwrap(),
            Dag::from_edges(2, &[(1, 0)]).unwrap(),
        ]
        .iter()
        .map(|d| scorer.total(d))
        .fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(res.dag.edge_count(), 1);
        assert!((res.score - best).abs() < 1e-12);
        let one = data.select_nodes(&[1]);
        let scorer = Scorer::new(&one, ScoreKind::Bic);
        let ctx = LearnContext::new(&scorer, &cons).unwrap();
        let res = learn(&ctx, &ExactParams::default().check().unwrap()).unwrap();
        assert_eq!(res.dag, Dag::new(1));
        assert_eq!(res.order, Some(vec![0]));
    }

    #[test]
    fn enumerate_counts_combinations() {
        let f = NodeFamilies {
            required: 0b0010,
            forbidden: 0b1000,
            k: 2,
        };
        // free bits: 0, 2, 4 (m = 5); sizes 0 or 1 extra: 1 + 3 = 4 masks.
        let all = f.enumerate(5);
        assert_eq!(all, vec![0b00010, 0b00011, 0b00110, 0b10010]);
        assert!(all.iter().all(|&x| f.admissible(x)));
        assert_eq!(subsets_up_to(19, 3), 1 + 19 + 171 + 969);
        assert_eq!(subsets_up_to(4, 10), 16);
    }
}
