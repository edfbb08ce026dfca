//! GES, greedy equivalence search (Chickering 2002), with FGES-style operator caching
//! (Ramsey et al. 2017).
//!
//! The search moves between Markov equivalence classes, each held as its CPDAG (a [`Pdag`]).
//! It starts from the class of the required arcs (the empty graph without constraints).
//!
//! **Forward phase.** Repeatedly applies the best `Insert(X, Y, T)`: `X`, `Y` not adjacent,
//! `T` a set of undirected neighbours of `Y` not adjacent to `X`. With `NA` the undirected
//! neighbours of `Y` adjacent to `X` and `Pa` the parents of `Y`, the operator is valid iff
//! `NA ∪ T` is a clique and every semi-directed path from `Y` to `X` passes through
//! `NA ∪ T`; its score change is `s(Y, Pa ∪ NA ∪ T ∪ {X}) − s(Y, Pa ∪ NA ∪ T)`
//! (Chickering's Theorem 15). Applying it adds `X → Y`, orients `T − Y` as `T → Y`, and
//! completes the result back into a CPDAG (consistent extension by Dor & Tarsi, then
//! Chickering's CPDAG). The phase stops when no valid insertion improves the score by more
//! than [`improvement_epsilon`].
//!
//! **Backward phase.** Repeatedly applies the best `Delete(X, Y, H)`: `X` a parent or
//! undirected neighbour of `Y`, `H ⊆ NA`; valid iff `NA ∖ H` is a clique; score change
//! `s(Y, Pa ∖ {X} ∪ (NA ∖ H)) − s(Y, Pa ∪ {X} ∪ (NA ∖ H))` (Theorem 17). Applying it removes
//! the edge and orients `Y − H` as `Y → H` and `X − H` as `X → H`.
//!
//! **Turning phase** ([`GesParams::turning`], after Hauser & Bühlmann 2012). Repeatedly the
//! best improving reversal of one edge: for the edge between `X` and `Y` (`X → Y` or
//! `X − Y`), a valid `Delete(X, Y, H)` followed by a valid `Insert(Y, X, T)` on the class it
//! leads to, scored exactly as the sum of the two changes. Every reversal of an arc in some
//! member DAG is such a pair (by the completeness of the two operators), so this
//! neighbourhood contains Hauser & Bühlmann's Turn operator's; it is evaluated afresh at every
//! turn (no cache), in parallel over edges.
//!
//! With [`GesParams::iterate`], the phases repeat until a whole round changes nothing
//! (pcalg's `iterate`); Chickering's GES is one forward and one backward phase.
//!
//! **Caching (FGES).** For every node `Y` the search keeps the list of all improving
//! operators with head `Y` (all `X`, and every admissible `T` or `H`), sorted best first.
//! An operator with head `Y` depends only on `Y`'s parents and undirected neighbours, on the
//! adjacencies between `X` and those neighbours and among them; after a step only the nodes
//! whose edges changed, and their undirected neighbours, have their lists recomputed (in
//! parallel; every list is a pure function of the graph, so the thread count never changes
//! a result). The semi-directed path condition is global and is checked when an operator is
//! picked; an invalid one is skipped for that step. Local scores always come from the shared
//! [`Scorer`] cache, so a recomputed list mostly hits the cache.
//! [`GesParams::faithful`] adds FGES's heuristic: `X` is considered as a new parent of `Y`
//! only if the pair is dependent on its own (`s(Y, {X}) > s(Y, ∅)` or the reverse), which
//! makes large problems much cheaper and can miss dependencies that are invisible
//! marginally.
//!
//! **Ties** (equal score changes) go to the smallest `X`, then the smallest `Y`, then the
//! lexicographically smallest `T` / `H`; nothing iterates a hash map, so a run is
//! deterministic.
//!
//! **Constraints** are background knowledge on the class: a step is taken only if the new
//! class still has a DAG that honours them, namely the consistent extension of the CPDAG
//! with every required arc and the reverse of every forbidden arc oriented first, closed under
//! Meek's rules ([`meek`]), which must stay in the class and satisfy the required, forbidden
//! and max-parents constraints ([`Constraints::satisfied_by`]). A step that fails this is
//! dropped from its node's list until that node's list is recomputed. Edges carrying a
//! required arc are never deleted; insertions whose family `Pa ∪ NA ∪ T ∪ {X}` exceeds
//! max-parents are not scored. The max-parents check is made on that one extension, so a
//! class whose other members would satisfy the bound can be refused.
//!
//! **Result.** The DAG is that constrained extension of the final CPDAG (one member of the
//! class); [`LearnResult::undirected`] lists the CPDAG's undirected edges that the
//! constraints did not orient, i.e. the edges whose direction the data cannot decide.

use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, Ordering as AtomicOrdering};
use std::sync::{Arc, Mutex, OnceLock};

use crate::learn::checked::Checked;
use crate::learn::learner::Learner;
use crate::learn::learner::Opt;
use crate::learn::Algo;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::learn::hill_climb::improvement_epsilon;
use crate::learn::{Constraints, LearnContext, LearnResult};
use crate::network::cpdag::{cpdag, extend, extend_relaxed, meek, Pdag};
use crate::network::dag::Dag;
use crate::score::bitsets::ColumnBits;
use crate::score::row_ids::RowIds;
use crate::score::Scorer;
use crate::Result;

/// Parameters of GES. The defaults add the turning phase and iterate the phases: on ALARM
/// (20 000 rows) that raises the BIC by about 900 nats over Chickering's one forward and one
/// backward phase, at no measurable cost (benches/README.md); `turning: false, iterate:
/// false` is Chickering's GES.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GesParams {
    /// FGES's faithfulness heuristic: only pairs that are dependent on their own (a
    /// positive single-parent score gain) are ever joined. Faster, not exact GES.
    pub faithful: bool,
    /// Repeat the phases until a whole round changes nothing (default on; off: one round).
    pub iterate: bool,
    /// After the backward phase, a turning phase: reverse single edges while that improves
    /// the score (default on; see the module docs).
    pub turning: bool,
    /// Largest number of operators applied over the whole run (default: no bound).
    pub max_steps: Option<usize>,
}

impl Default for GesParams {
    fn default() -> Self {
        GesParams {
            faithful: false,
            iterate: true,
            turning: true,
            max_steps: None,
        }
    }
}

impl GesParams {
    /// Checks the parameters before learning. Every combination of the switches is a
    /// variant of GES and every step bound is meaningful, so nothing can be wrong.
    pub fn check(&self) -> Result<Checked<Self>> {
        Ok(Checked::assume_checked(self.clone()))
    }
}

/// A GES operator: `Insert(x, y, set)` in the forward phase, `Delete(x, y, set)` in the
/// backward phase, with its score change.
#[derive(Debug, Clone, PartialEq)]
pub struct Op {
    /// Score change of the operator.
    pub delta: f64,
    /// The tail `X`.
    pub x: usize,
    /// The head `Y`.
    pub y: usize,
    /// `T` (insert) or `H` (delete), sorted.
    pub set: Vec<usize>,
}

/// Priority order: larger delta first, then smaller `x`, `y`, `set`.
fn op_order(a: &Op, b: &Op) -> std::cmp::Ordering {
    b.delta
        .total_cmp(&a.delta)
        .then_with(|| (a.x, a.y, &a.set).cmp(&(b.x, b.y, &b.set)))
}

/// The two phases.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// Insertions.
    Forward,
    /// Deletions.
    Backward,
}

/// Sorted union of two sorted, disjoint-or-not slices.
fn union(a: &[usize], b: &[usize]) -> Vec<usize> {
    let mut v: Vec<usize> = a.iter().chain(b).copied().collect();
    v.sort_unstable();
    v.dedup();
    v
}

/// Whether every pair of `nodes` is adjacent in `g`.
fn is_clique(g: &Pdag, nodes: &[usize]) -> bool {
    nodes
        .iter()
        .enumerate()
        .all(|(i, &a)| nodes[i + 1..].iter().all(|&b| g.adjacent(a, b)))
}

/// Calls `f` on every clique of `g` inside `cand` (sorted) with at most `max` members, the
/// empty set included, in lexicographic order.
fn for_cliques(g: &Pdag, cand: &[usize], max: usize, f: &mut dyn FnMut(&[usize])) {
    fn rec(
        g: &Pdag,
        cand: &[usize],
        start: usize,
        max: usize,
        cur: &mut Vec<usize>,
        f: &mut dyn FnMut(&[usize]),
    ) {
        f(cur);
        if cur.len() >= max {
            return;
        }
        for i in start..cand.len() {
            let c = cand[i];
            if cur.iter().all(|&u| g.adjacent(u, c)) {
                cur.push(c);
                rec(g, cand, i + 1, max, cur, f);
                cur.pop();
            }
        }
    }
    rec(g, cand, 0, max, &mut Vec::new(), f);
}

/// `NA_{Y,X}`: undirected neighbours of `y` adjacent to `x`, sorted.
pub fn na_yx(g: &Pdag, y: usize, x: usize) -> Vec<usize> {
    g.neighbors(y)
        .iter()
        .copied()
        .filter(|&z| g.adjacent(z, x))
        .collect()
}

/// Whether every semi-directed path (arcs followed forward, undirected edges either way)
/// from `from` to `to` passes through a node of `block` (sorted).
pub fn paths_blocked(g: &Pdag, from: usize, to: usize, block: &[usize]) -> bool {
    let n = g.n();
    let mut seen = vec![false; n];
    for &b in block {
        seen[b] = true;
    }
    seen[from] = true;
    let mut stack = vec![from];
    while let Some(v) = stack.pop() {
        for &w in g.children(v).iter().chain(g.neighbors(v)) {
            if w == to {
                return false;
            }
            if !seen[w] {
                seen[w] = true;
                stack.push(w);
            }
        }
    }
    true
}

/// Whether `Insert(x, y, t)` is valid on the CPDAG `g` (Chickering's Theorem 15 conditions).
pub fn insert_valid(g: &Pdag, x: usize, y: usize, t: &[usize]) -> bool {
    if x == y || g.adjacent(x, y) {
        return false;
    }
    if !t
        .iter()
        .all(|&z| g.is_undirected(z, y) && !g.adjacent(z, x))
    {
        return false;
    }
    let s = union(&na_yx(g, y, x), t);
    is_clique(g, &s) && paths_blocked(g, y, x, &s)
}

/// Whether `Delete(x, y, h)` is valid on the CPDAG `g` (Theorem 17 conditions).
pub fn delete_valid(g: &Pdag, x: usize, y: usize, h: &[usize]) -> bool {
    if !(g.is_directed(x, y) || g.is_undirected(x, y)) {
        return false;
    }
    let na = na_yx(g, y, x);
    if !h.iter().all(|z| na.binary_search(z).is_ok()) {
        return false;
    }
    let rest: Vec<usize> = na.into_iter().filter(|z| !h.contains(z)).collect();
    is_clique(g, &rest)
}

/// The PDAG an operator produces (before completion into a CPDAG).
pub fn apply_raw(g: &Pdag, phase: Phase, x: usize, y: usize, set: &[usize]) -> Pdag {
    let mut h = g.clone();
    match phase {
        Phase::Forward => {
            let _ = h.add_directed(x, y);
            for &t in set {
                h.orient(t, y);
            }
        }
        Phase::Backward => {
            h.remove(x, y);
            for &z in set {
                h.orient(y, z);
                h.orient(x, z);
            }
        }
    }
    h
}

/// The CPDAG of the class an operator leads to, or `None` if the operator's PDAG has no
/// consistent extension (an invalid operator).
pub fn apply(g: &Pdag, phase: Phase, x: usize, y: usize, set: &[usize]) -> Option<Pdag> {
    let raw = apply_raw(g, phase, x, y, set);
    if FAST_EXTENSION.load(AtomicOrdering::Relaxed) {
        extension_of(raw)
    } else {
        extend(&raw).ok()
    }
    .map(|d| cpdag(&d))
}

/// Whether GES completes PDAGs by [`consistent_extension`] (the default) or by
/// [`extend`]: the same DAG either way (for benchmarks).
static FAST_EXTENSION: AtomicBool = AtomicBool::new(true);

/// Sets whether GES (and BES) complete PDAGs by [`consistent_extension`] (`true`, the
/// default) or by [`extend`]; only speed changes (for benchmarks).
#[doc(hidden)]
pub fn set_fast_extension(on: bool) {
    FAST_EXTENSION.store(on, AtomicOrdering::Relaxed);
}

/// [`extend`]'s DAG, by [`consistent_extension`] unless the lever is off.
fn extension(pdag: &Pdag) -> Option<Dag> {
    if FAST_EXTENSION.load(AtomicOrdering::Relaxed) {
        consistent_extension(pdag)
    } else {
        extend(pdag).ok()
    }
}

/// Dor & Tarsi's sink condition, as [`extend`] tests it: no arc out of `x`, and every
/// undirected neighbour of `x` adjacent to every other node adjacent to `x`.
fn is_sink(g: &Pdag, x: usize) -> bool {
    g.children(x).is_empty()
        && g.neighbors(x).iter().all(|&y| {
            g.parents(x)
                .iter()
                .chain(g.neighbors(x))
                .all(|&z| z == y || g.adjacent(y, z))
        })
}

/// The DAG [`extend`] gives for `pdag` (`None` where it fails), with the same elimination
/// order (always the smallest remaining node meeting the sink condition), without its scan
/// of every node per elimination: a node's condition depends only on its own edges and the
/// adjacencies among its adjacent nodes, so it changes only when an adjacent node is
/// eliminated; the conditions are kept per node, updated for the eliminated node's
/// adjacent nodes, and the smallest qualifying node comes from a heap. At 1 000 nodes
/// [`extend`]'s quadratic scan dominated GES's operator checks (benches/README.md).
pub fn consistent_extension(pdag: &Pdag) -> Option<Dag> {
    extension_of(pdag.clone())
}

/// [`consistent_extension`] of a PDAG it may take apart.
fn extension_of(mut g: Pdag) -> Option<Dag> {
    use std::cmp::Reverse;
    use std::collections::BinaryHeap;
    let n = g.n();
    let mut ok: Vec<bool> = (0..n).map(|x| is_sink(&g, x)).collect();
    let mut ready: BinaryHeap<Reverse<usize>> = (0..n).filter(|&x| ok[x]).map(Reverse).collect();
    let mut alive = vec![true; n];
    let mut arcs = Vec::with_capacity(g.edge_count());
    let mut adj = Vec::new();
    for _ in 0..n {
        let x = loop {
            let Reverse(x) = ready.pop()?;
            if alive[x] && ok[x] {
                break x;
            }
        };
        alive[x] = false;
        adj.clear();
        adj.extend_from_slice(g.parents(x));
        adj.extend_from_slice(g.neighbors(x));
        adj.sort_unstable();
        for &y in &adj {
            arcs.push((y, x));
            g.remove(x, y);
        }
        for &y in &adj {
            let now = is_sink(&g, y);
            if now && !ok[y] {
                ready.push(Reverse(y));
            }
            ok[y] = now;
        }
    }
    Dag::from_edges(n, &arcs).ok()
}

/// The improving insertions with head `y` and tail among `xs`, sorted best first.
fn insert_ops(
    g: &Pdag,
    sc: &Scorer,
    cons: &Constraints,
    y: usize,
    x: usize,
    cols: Option<&HeadColumns>,
) -> Vec<Op> {
    insert_ops_above(g, sc, cons, y, x, 0.0, cols)
}

/// A family's cells as row bitsets, built on its first miss ([`Scorer::local_adding`]).
type Column = Arc<OnceLock<Option<ColumnBits>>>;

/// Most columns kept per head while one operator list is computed.
const MAX_COLUMNS: usize = 16;

/// Most cells (configurations × child states) of a kept column: wider families are
/// counted as `local` counts them (a column costs a bitset per cell).
const MAX_COLUMN_CELLS: usize = 128;

/// The columns of one head `y`, shared by the insertions of every tail into it: the cells
/// of `y | P` (`P` = parents ∪ NA ∪ T) are built once, and each tail `x` counts
/// `y | P ∪ {x}` from them ([`Scorer::local_adding`]: the same bits as [`Scorer::local`],
/// one AND-popcount per cell and state of `x` instead of a whole count).
#[derive(Default)]
struct HeadColumns(Mutex<HashMap<Vec<usize>, Column>>);

impl HeadColumns {
    /// The column of `y | p`, if it is small enough and the head has room for it.
    fn get(&self, sc: &Scorer, y: usize, p: &[usize]) -> Option<Column> {
        let data = sc.data();
        let mut cells = data.cardinality(y);
        for &v in p {
            cells = cells.saturating_mul(data.cardinality(v));
        }
        if cells > MAX_COLUMN_CELLS {
            return None;
        }
        let mut m = self.0.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(c) = m.get(p) {
            return Some(c.clone());
        }
        if m.len() >= MAX_COLUMNS {
            return None;
        }
        let c = Column::default();
        m.insert(p.to_vec(), c.clone());
        Some(c)
    }
}

/// Calls `f(T, P)` for every admissible `Insert(x, y, T)` of the class `g` (`T` a clique of
/// `y`'s undirected neighbours not adjacent to `x`, in [`for_cliques`] order), with `P` =
/// `y`'s parents ∪ `NA` ∪ `T` (sorted): the family `y | P ∪ {x}` scores the operator
/// against `y | P`. Nothing is scored here.
fn insert_sets(
    g: &Pdag,
    cons: &Constraints,
    y: usize,
    x: usize,
    f: &mut dyn FnMut(&[usize], Vec<usize>),
) {
    if x == y || g.adjacent(x, y) || (cons.is_forbidden(x, y) && cons.is_forbidden(y, x)) {
        return;
    }
    let na = na_yx(g, y, x);
    if !is_clique(g, &na) {
        return;
    }
    let base = union(g.parents(y), &na);
    let max_t = match cons.max_parents {
        Some(m) if base.len() + 1 > m => return,
        Some(m) => m - base.len() - 1,
        None => usize::MAX,
    };
    let t0: Vec<usize> = g
        .neighbors(y)
        .iter()
        .copied()
        .filter(|&z| !g.adjacent(z, x) && na.iter().all(|&a| g.adjacent(a, z)))
        .collect();
    for_cliques(g, &t0, max_t, &mut |t| f(t, union(&base, t)));
}

/// The insertions `x -> y` scoring more than `min`; `cols`, when given, holds the head's
/// shared columns.
fn insert_ops_above(
    g: &Pdag,
    sc: &Scorer,
    cons: &Constraints,
    y: usize,
    x: usize,
    min: f64,
    cols: Option<&HeadColumns>,
) -> Vec<Op> {
    let mut out = Vec::new();
    insert_sets(g, cons, y, x, &mut |t, p| {
        let mut px = p.clone();
        px.push(x);
        let with_x = match cols.and_then(|c| c.get(sc, y, &p)) {
            Some(col) => sc.local_adding(y, &px, p.len(), &col),
            None => sc.local(y, &px),
        };
        let delta = with_x - sc.local(y, &p);
        if delta > min {
            out.push(Op {
                delta,
                x,
                y,
                set: t.to_vec(),
            });
        }
    });
    out
}

/// Whether the forward phase scores its insertions grouped by family ([`grouped_inserts`],
/// the default) or tail by tail with per-head columns of at most [`MAX_COLUMN_CELLS`]
/// cells; the same operators either way (for benchmarks).
static GROUPED_INSERTS: AtomicBool = AtomicBool::new(true);

/// Sets whether GES scores its insertions grouped by family (`true`, the default) or tail
/// by tail; only speed changes (for benchmarks).
#[doc(hidden)]
pub fn set_grouped_inserts(on: bool) {
    GROUPED_INSERTS.store(on, AtomicOrdering::Relaxed);
}

/// Heads whose insertions [`grouped_inserts`] lists and scores at once.
const GROUPED_HEADS: usize = 64;

/// Candidates of one family counted together ([`Scorer::local_adding_many`]).
const INSERT_BATCH: usize = 32;

/// Most cells (configurations × child states) of `y | P` counted from its cells as row
/// bitsets (the most a [`ColumnBits`] holds); wider families are counted from their
/// per-row cell numbers ([`Scorer::local_adding_rows`]).
const GROUP_COLUMN_CELLS: usize = 512;

/// Most parents of a family that [`Scorer::local_adding_many`] counts in one pass (its
/// packed cache key holds seven).
const GROUP_COLUMN_PARENTS: usize = 7;

/// The improving insertions of the heads `heads` (each into every one of its tails), as
/// [`insert_ops`] gives them but scored grouped: every admissible `(x, T)` is listed first
/// (in parallel over the pairs), then grouped by the family `y | P` it adds `x` to; each
/// group scores `y | P` once, and its tails in batches that share `P`'s cells as row bitsets
/// ([`Scorer::local_adding_many`]: one pass over the cells per batch) or, for families too
/// wide for those, `P`'s per-row cell numbers ([`Scorer::local_adding_rows`]: one pass over
/// two columns per tail instead of one over every member's). The scores have the same bits
/// as tail by tail, so the lists are the same. Returns the lists unsorted.
fn grouped_inserts(
    g: &Pdag,
    sc: &Scorer,
    cons: &Constraints,
    heads: &[usize],
    tails: &[Vec<usize>],
) -> Vec<Vec<Op>> {
    let pairs: Vec<(usize, usize)> = heads
        .iter()
        .enumerate()
        .flat_map(|(i, &y)| tails[y].iter().map(move |&x| (i, x)))
        .collect();
    type Sets = Vec<(Vec<usize>, Vec<usize>)>;
    let sets: Vec<Sets> = pairs
        .par_iter()
        .map(|&(i, x)| {
            let mut v = Vec::new();
            insert_sets(g, cons, heads[i], x, &mut |t, p| v.push((t.to_vec(), p)));
            v
        })
        .collect();
    // Groups in order of first appearance (a map finds them; nothing iterates it).
    struct Group {
        head: usize,
        p: Vec<usize>,
        members: Vec<(usize, Vec<usize>)>,
    }
    let mut groups: Vec<Group> = Vec::new();
    let mut index: HashMap<(usize, Vec<usize>), usize> = HashMap::new();
    for (&(i, x), list) in pairs.iter().zip(sets) {
        for (t, p) in list {
            let k = *index.entry((i, p.clone())).or_insert_with(|| {
                groups.push(Group {
                    head: i,
                    p,
                    members: Vec::new(),
                });
                groups.len() - 1
            });
            groups[k].members.push((x, t));
        }
    }
    let data = sc.data();
    let scored: Vec<Vec<Op>> = groups
        .par_iter()
        .map(|grp| {
            let y = heads[grp.head];
            let p = &grp.p;
            let base = sc.local(y, p);
            let cells = p.iter().fold(data.cardinality(y), |c, &v| {
                c.saturating_mul(data.cardinality(v))
            });
            let by_cells = cells <= GROUP_COLUMN_CELLS && p.len() < GROUP_COLUMN_PARENTS;
            let col: OnceLock<Option<ColumnBits>> = OnceLock::new();
            let ids: OnceLock<Option<RowIds>> = OnceLock::new();
            grp.members
                .par_chunks(INSERT_BATCH)
                .flat_map_iter(|chunk| {
                    let mut with_x = vec![0.0; chunk.len()];
                    if by_cells {
                        let adds: Vec<(usize, usize)> =
                            chunk.iter().map(|&(x, _)| (x, p.len())).collect();
                        sc.local_adding_many(y, p, &adds, &col, &mut with_x);
                    } else {
                        let mut px = p.clone();
                        for (w, &(x, _)) in with_x.iter_mut().zip(chunk) {
                            px.truncate(p.len());
                            px.push(x);
                            *w = sc.local_adding_rows(y, &px, &ids);
                        }
                    }
                    chunk
                        .iter()
                        .zip(with_x)
                        .filter_map(|((x, t), w)| {
                            let delta = w - base;
                            (delta > 0.0).then(|| Op {
                                delta,
                                x: *x,
                                y,
                                set: t.clone(),
                            })
                        })
                        .collect::<Vec<_>>()
                })
                .collect()
        })
        .collect();
    let mut out: Vec<Vec<Op>> = vec![Vec::new(); heads.len()];
    for (grp, ops) in groups.iter().zip(scored) {
        out[grp.head].extend(ops);
    }
    out
}

/// The improving deletions of the edge between `x` and `y` with head `y`.
fn delete_ops(g: &Pdag, sc: &Scorer, cons: &Constraints, y: usize, x: usize) -> Vec<Op> {
    delete_ops_above(g, sc, cons, y, x, 0.0)
}

/// The deletions of the edge between `x` and `y` (head `y`) scoring more than `min`.
fn delete_ops_above(
    g: &Pdag,
    sc: &Scorer,
    cons: &Constraints,
    y: usize,
    x: usize,
    min: f64,
) -> Vec<Op> {
    let mut out = Vec::new();
    if !(g.is_directed(x, y) || g.is_undirected(x, y))
        || cons.is_required(x, y)
        || cons.is_required(y, x)
    {
        return out;
    }
    let na = na_yx(g, y, x);
    let pa: Vec<usize> = g.parents(y).iter().copied().filter(|&p| p != x).collect();
    for_cliques(g, &na, usize::MAX, &mut |k| {
        let p = union(&pa, k);
        let mut px = p.clone();
        px.push(x);
        let delta = sc.local(y, &p) - sc.local(y, &px);
        if delta > min {
            let h: Vec<usize> = na.iter().copied().filter(|z| !k.contains(z)).collect();
            out.push(Op {
                delta,
                x,
                y,
                set: h,
            });
        }
    });
    out
}

/// The search state of one run.
struct Search<'a, 'b> {
    ctx: &'a LearnContext<'b>,
    p: &'a GesParams,
    /// Candidate tails per head for insertions (all nodes, or the dependent ones).
    tails: Vec<Vec<usize>>,
    /// Whether constraints other than none must be checked on every step.
    constrained: bool,
    /// Test hook: after every step compare the caches with a full recomputation and the
    /// score change with the extension's total score.
    verify: bool,
    g: Pdag,
    score: f64,
    steps: usize,
}

impl Search<'_, '_> {
    fn ops_for(&self, phase: Phase, y: usize) -> Vec<Op> {
        let mut v: Vec<Op> = match phase {
            Phase::Forward => self.tails[y]
                .iter()
                .flat_map(|&x| {
                    insert_ops(&self.g, self.ctx.scorer, &self.ctx.constraints, y, x, None)
                })
                .collect(),
            Phase::Backward => self
                .g
                .parents(y)
                .iter()
                .chain(self.g.neighbors(y))
                .flat_map(|&x| delete_ops(&self.g, self.ctx.scorer, &self.ctx.constraints, y, x))
                .collect(),
        };
        v.sort_by(op_order);
        v
    }

    /// Operator lists of the given heads, computed in parallel (pair by pair).
    fn compute(&self, phase: Phase, heads: &[usize]) -> Vec<Vec<Op>> {
        let sc = self.ctx.scorer;
        let cons = &self.ctx.constraints;
        let g = &self.g;
        if phase == Phase::Forward && GROUPED_INSERTS.load(AtomicOrdering::Relaxed) {
            // A block of heads at a time: the listed operators of all heads at once (a
            // million pairs at the start on 1 000 nodes) took hundreds of MB.
            let mut out = Vec::with_capacity(heads.len());
            for block in heads.chunks(GROUPED_HEADS) {
                out.extend(grouped_inserts(g, sc, cons, block, &self.tails));
            }
            for list in &mut out {
                list.sort_by(op_order);
            }
            return out;
        }
        let pairs: Vec<(usize, usize)> = heads
            .iter()
            .flat_map(|&y| {
                let xs: Vec<usize> = match phase {
                    Phase::Forward => self.tails[y].clone(),
                    Phase::Backward => union(g.parents(y), g.neighbors(y)),
                };
                xs.into_iter().map(move |x| (y, x))
            })
            .collect();
        // One set of columns per head, for the insertions of all its tails.
        let cols: Vec<HeadColumns> = match phase {
            Phase::Forward => heads.iter().map(|_| HeadColumns::default()).collect(),
            Phase::Backward => Vec::new(),
        };
        let mut slot = vec![usize::MAX; g.n()];
        for (i, &y) in heads.iter().enumerate() {
            slot[y] = i;
        }
        let lists: Vec<Vec<Op>> = pairs
            .par_iter()
            .map(|&(y, x)| match phase {
                Phase::Forward => insert_ops(g, sc, cons, y, x, Some(&cols[slot[y]])),
                Phase::Backward => delete_ops(g, sc, cons, y, x),
            })
            .collect();
        let mut out: Vec<Vec<Op>> = vec![Vec::new(); heads.len()];
        let mut k = 0;
        for (i, _) in heads.iter().enumerate() {
            while k < pairs.len() && pairs[k].0 == heads[i] {
                out[i].extend(lists[k].iter().cloned());
                k += 1;
            }
            out[i].sort_by(op_order);
        }
        out
    }

    /// Whether the class `c` still has a DAG honouring the constraints.
    fn admissible(&self, c: &Pdag) -> bool {
        !self.constrained || constrained_extension(c, &self.ctx.constraints).is_some()
    }

    /// Moves to the class `next`, whose score is the current one plus `delta`.
    fn commit(&mut self, delta: f64, next: Pdag) {
        if self.verify {
            let before = extension_score(self.ctx.scorer, &self.g);
            let after = extension_score(self.ctx.scorer, &next);
            assert!(
                (after - before - delta).abs() < 1e-6 * (1.0 + after.abs()),
                "class score changed by {} not {delta}",
                after - before
            );
        }
        self.g = next;
        self.score += delta;
        self.steps += 1;
        self.ctx.report(self.steps, self.score);
    }

    /// The turning phase: repeatedly the best improving reversal of one edge, until none
    /// improves; returns the number of turns and whether the run was cancelled.
    fn turn_phase(&mut self) -> (usize, bool) {
        let n = self.g.n();
        let mut applied = 0;
        loop {
            if self.ctx.cancelled() {
                return (applied, true);
            }
            if self.p.max_steps.is_some_and(|m| self.steps >= m) {
                return (applied, false);
            }
            let eps = improvement_epsilon(self.score);
            let g = &self.g;
            let pairs: Vec<(usize, usize)> = (0..n)
                .flat_map(|y| {
                    union(g.parents(y), g.neighbors(y))
                        .into_iter()
                        .map(move |x| (x, y))
                })
                .collect();
            let (sc, cons, constrained) =
                (self.ctx.scorer, &self.ctx.constraints, self.constrained);
            let found: Vec<Option<Turn>> = pairs
                .par_iter()
                .map(|&(x, y)| best_turn(g, sc, cons, constrained, x, y, eps))
                .collect();
            let best = found.into_iter().flatten().min_by(|a, b| {
                b.delta
                    .total_cmp(&a.delta)
                    .then_with(|| (a.x, a.y).cmp(&(b.x, b.y)))
            });
            let Some(t) = best else {
                return (applied, false);
            };
            self.commit(t.delta, t.next);
            applied += 1;
        }
    }

    /// Runs one phase to its end; returns the number of operators applied and whether the
    /// run was cancelled.
    fn phase(&mut self, phase: Phase) -> (usize, bool) {
        let n = self.g.n();
        let all: Vec<usize> = (0..n).collect();
        let mut ops = self.compute(phase, &all);
        let mut applied = 0;
        loop {
            if self.ctx.cancelled() {
                return (applied, true);
            }
            if self.p.max_steps.is_some_and(|m| self.steps >= m) {
                return (applied, false);
            }
            let eps = improvement_epsilon(self.score);
            let mut ptr = vec![0usize; n];
            let mut chosen = None;
            loop {
                let best = (0..n)
                    .filter(|&y| ptr[y] < ops[y].len())
                    .min_by(|&a, &b| op_order(&ops[a][ptr[a]], &ops[b][ptr[b]]));
                let Some(y) = best else { break };
                let op = &ops[y][ptr[y]];
                if op.delta <= eps {
                    break;
                }
                ptr[y] += 1;
                if phase == Phase::Forward && !insert_valid(&self.g, op.x, op.y, &op.set) {
                    continue;
                }
                let Some(next) = apply(&self.g, phase, op.x, op.y, &op.set) else {
                    continue;
                };
                if !self.admissible(&next) {
                    ptr[y] -= 1;
                    ops[y].remove(ptr[y]);
                    continue;
                }
                chosen = Some((op.clone(), next));
                break;
            }
            let Some((op, next)) = chosen else {
                return (applied, false);
            };
            let dirty = changed_region(&self.g, &next);
            self.commit(op.delta, next);
            applied += 1;
            let fresh = self.compute(phase, &dirty);
            for (y, list) in dirty.into_iter().zip(fresh) {
                ops[y] = list;
            }
            if self.verify {
                for (y, list) in ops.iter().enumerate() {
                    let full = self.ops_for(phase, y);
                    let keep: Vec<&Op> = full
                        .iter()
                        .filter(|o| !self.constrained || list.contains(o))
                        .collect();
                    assert_eq!(
                        list.iter().collect::<Vec<_>>(),
                        keep,
                        "stale cache for node {y}"
                    );
                }
            }
        }
    }
}

/// A turning move: the edge between `x` and `y` (`x -> y` or `x - y`) becomes `y -> x`.
struct Turn {
    delta: f64,
    x: usize,
    y: usize,
    next: Pdag,
}

/// The best improving turn of the edge `x -> y` / `x - y` into `y -> x`: a valid
/// `Delete(x, y, H)` followed by a valid `Insert(y, x, T)` on the class it leads to (the two
/// score changes add up exactly). Ties keep the first in enumeration order.
fn best_turn(
    g: &Pdag,
    sc: &Scorer,
    cons: &Constraints,
    constrained: bool,
    x: usize,
    y: usize,
    eps: f64,
) -> Option<Turn> {
    let mut best: Option<Turn> = None;
    for del in delete_ops_above(g, sc, cons, y, x, f64::NEG_INFINITY) {
        let Some(g1) = apply(g, Phase::Backward, x, y, &del.set) else {
            continue;
        };
        for ins in insert_ops_above(&g1, sc, cons, x, y, f64::NEG_INFINITY, None) {
            let delta = del.delta + ins.delta;
            if delta <= eps || best.as_ref().is_some_and(|b| delta <= b.delta) {
                continue;
            }
            if !insert_valid(&g1, y, x, &ins.set) {
                continue;
            }
            let Some(next) = apply(&g1, Phase::Forward, y, x, &ins.set) else {
                continue;
            };
            if &next == g || (constrained && constrained_extension(&next, cons).is_none()) {
                continue;
            }
            best = Some(Turn { delta, x, y, next });
        }
    }
    best
}

/// Nodes whose parents, children or undirected neighbours differ between `a` and `b`, plus
/// the undirected neighbours (in `b`) of those: the heads whose operators may have changed.
fn changed_region(a: &Pdag, b: &Pdag) -> Vec<usize> {
    let n = a.n();
    let changed: Vec<bool> = (0..n)
        .map(|v| {
            a.parents(v) != b.parents(v)
                || a.children(v) != b.children(v)
                || a.neighbors(v) != b.neighbors(v)
        })
        .collect();
    (0..n)
        .filter(|&v| changed[v] || b.neighbors(v).iter().any(|&w| changed[w]))
        .collect()
}

/// Score of the class of `c` (its consistent extension; every member scores the same under
/// a score-equivalent score).
fn extension_score(sc: &Scorer, c: &Pdag) -> f64 {
    sc.total(&extend(c).unwrap_or_else(|_| extend_relaxed(c)))
}

/// The DAG of the class `c` that honours `cons`, with the PDAG used to find it (`c` with
/// the required arcs and the reverses of the forbidden arcs oriented, then Meek's rules):
/// `None` if that PDAG has no consistent extension, the extension leaves the class, or it
/// breaks a constraint.
pub fn constrained_extension(c: &Pdag, cons: &Constraints) -> Option<(Dag, Pdag)> {
    let mut g = c.clone();
    for &(a, b) in &cons.required {
        if g.is_undirected(a, b) {
            g.orient(a, b);
        } else if !g.is_directed(a, b) {
            return None;
        }
    }
    for &(a, b) in &cons.forbidden {
        if g.is_undirected(a, b) {
            g.orient(b, a);
        } else if g.is_directed(a, b) {
            return None;
        }
    }
    meek(&mut g);
    let d = extension(&g)?;
    (cons.satisfied_by(&d) && &cpdag(&d) == c).then_some((d, g))
}

/// Runs GES.
pub fn learn(ctx: &LearnContext, p: &Checked<GesParams>) -> Result<LearnResult> {
    run(ctx, p, false)
}

fn run(ctx: &LearnContext, p: &GesParams, verify: bool) -> Result<LearnResult> {
    let n = ctx.n();
    let cons = &ctx.constraints;
    let required = cons.required_dag().clone();
    let tails: Vec<Vec<usize>> = if p.faithful {
        let sc = ctx.scorer;
        let gain: Vec<Vec<bool>> = (0..n)
            .into_par_iter()
            .map(|y| {
                let s0 = sc.local(y, &[]);
                (0..n).map(|x| x != y && sc.local(y, &[x]) > s0).collect()
            })
            .collect();
        (0..n)
            .map(|y| {
                (0..n)
                    .filter(|&x| gain[y][x] || gain[x][y] || required.adjacent(x, y))
                    .collect()
            })
            .collect()
    } else {
        (0..n)
            .map(|y| (0..n).filter(|&x| x != y).collect())
            .collect()
    };
    let constrained =
        !cons.forbidden.is_empty() || !cons.required.is_empty() || cons.max_parents.is_some();
    let g = cpdag(&required);
    let score = ctx.scorer.total(&required);
    let mut s = Search {
        ctx,
        p,
        tails,
        constrained,
        verify,
        g,
        score,
        steps: 0,
    };
    ctx.report(0, s.score);
    loop {
        let (_, stop) = s.phase(Phase::Forward);
        if stop {
            break;
        }
        let (del, stop) = s.phase(Phase::Backward);
        if stop {
            break;
        }
        let (turns, stop) = if p.turning {
            s.turn_phase()
        } else {
            (0, false)
        };
        if stop || !p.iterate || del + turns == 0 {
            break;
        }
    }
    let r = class_result(ctx, &s.g, s.steps);
    ctx.report(s.steps, r.score);
    Ok(r)
}

/// The result for the class `g`: its DAG that honours the constraints
/// ([`constrained_extension`]), scored, with the class's undirected edges that the
/// constraints did not orient, and `steps` as the iterations.
pub fn class_result(ctx: &LearnContext, g: &Pdag, steps: usize) -> LearnResult {
    let (dag, pdag) = constrained_extension(g, &ctx.constraints).unwrap_or_else(|| {
        // Only reachable if the class breaks a constraint, which the searches rule out
        // (GES starts from the required arcs and checks every step; BOSS checks its start).
        let d = extend(g).unwrap_or_else(|_| extend_relaxed(g));
        (d, g.clone())
    });
    let mut r = LearnResult::scored(ctx, dag);
    r.undirected = pdag.undirected_edges();
    r.iterations = steps;
    r
}

/// The best valid operator of each phase on the class `g`, whatever its sign: the
/// `Insert(X, Y, T)` and the `Delete(X, Y, H)` with the largest score change (ties as in the
/// search). Every insertion is checked with [`insert_valid`], every deletion is valid by
/// construction. A class where GES stopped has neither above [`improvement_epsilon`]: the
/// check that its end is a local optimum of its own operators.
pub fn best_operators(sc: &Scorer, cons: &Constraints, g: &Pdag) -> (Option<Op>, Option<Op>) {
    let n = g.n();
    let pick = |ops: Vec<Op>| ops.into_iter().min_by(op_order);
    let ins = pick(
        (0..n)
            .into_par_iter()
            .flat_map_iter(|y| {
                (0..n)
                    .flat_map(|x| insert_ops_above(g, sc, cons, y, x, f64::NEG_INFINITY, None))
                    .filter(|o| insert_valid(g, o.x, o.y, &o.set))
                    .collect::<Vec<_>>()
            })
            .collect(),
    );
    let del = pick(
        (0..n)
            .into_par_iter()
            .flat_map_iter(|y| {
                union(g.parents(y), g.neighbors(y))
                    .into_iter()
                    .flat_map(|x| delete_ops_above(g, sc, cons, y, x, f64::NEG_INFINITY))
                    .collect::<Vec<_>>()
            })
            .collect(),
    );
    (ins, del)
}

/// The best valid `Insert(x, y, T)` over every `T` (the score change of joining `x -> y`
/// in the class `g`), if `x` and `y` are not adjacent and some insertion is valid.
pub fn best_insert(sc: &Scorer, cons: &Constraints, g: &Pdag, x: usize, y: usize) -> Option<Op> {
    insert_ops_above(g, sc, cons, y, x, f64::NEG_INFINITY, None)
        .into_iter()
        .filter(|o| insert_valid(g, o.x, o.y, &o.set))
        .min_by(op_order)
}

/// The backward equivalence search alone (BES: GES's backward phase, as BOSS runs it after
/// its order search): from the class of `start`, the best valid deletion while one improves
/// the score by more than [`improvement_epsilon`], under the same constraint rules as GES.
/// Returns the class reached and the number of deletions, or `None` when the class of
/// `start` has no DAG honouring the constraints (nothing is searched then). Cancellation is
/// checked between deletions; progress is not reported (the caller reports its own).
pub fn backward_from(ctx: &LearnContext, start: &Dag) -> Option<(Pdag, usize)> {
    let cons = &ctx.constraints;
    let constrained =
        !cons.forbidden.is_empty() || !cons.required.is_empty() || cons.max_parents.is_some();
    let g = cpdag(start);
    if constrained && constrained_extension(&g, cons).is_none() {
        return None;
    }
    let quiet = LearnContext {
        scorer: ctx.scorer,
        constraints: ctx.constraints.clone(),
        seed: ctx.seed,
        progress: None,
        cancel: ctx.cancel,
    };
    let p = GesParams::default();
    let mut s = Search {
        ctx: &quiet,
        p: &p,
        tails: vec![Vec::new(); start.n()],
        constrained,
        verify: false,
        g,
        score: ctx.scorer.total(start),
        steps: 0,
    };
    s.phase(Phase::Backward);
    Some((s.g, s.steps))
}

/// The registry's dispatch for GES: `--faithful`, `--no-iterate`, `--no-turning`,
/// `--max-steps`.
impl crate::learn::Params for GesParams {
    fn learn(ctx: &LearnContext, p: &Checked<Self>) -> Result<LearnResult> {
        learn(ctx, p)
    }

    fn set(&mut self, o: Opt, v: &crate::learn::OptValue) -> Result<()> {
        match o {
            Opt::Faithful => self.faithful = true,
            Opt::NoIterate => self.iterate = false,
            Opt::NoTurning => self.turning = false,
            Opt::MaxSteps => self.max_steps = Some(v.count(o)?),
            _ => {}
        }
        Ok(())
    }
}

/// `ges` in the learner registry ([`crate::learn::LEARNERS`]).
pub struct GesLearner;

impl Learner for GesLearner {
    fn name(&self) -> &'static str {
        "ges"
    }

    fn help(&self) -> &'static str {
        "greedy equivalence search over CPDAGs"
    }

    fn defaults(&self) -> Algo {
        Algo::Ges(GesParams::default())
    }

    fn accepts(&self, o: Opt) -> bool {
        matches!(
            o,
            Opt::Faithful | Opt::NoIterate | Opt::NoTurning | Opt::MaxSteps
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::dataset::Dataset;
    use crate::network::cpdag::markov_equivalent;
    use crate::network::sample::rng_from_seed;
    use crate::score::ScoreKind;
    use rand::Rng;
    use std::collections::BTreeSet;

    /// Every DAG on `n` nodes with `p` arcs at most, random (seeded).
    fn random_dag(n: usize, arcs: usize, rng: &mut impl Rng) -> Dag {
        let mut d = Dag::new(n);
        for _ in 0..arcs * 3 {
            if d.edge_count() >= arcs {
                break;
            }
            let a = rng.random_range(0..n);
            let b = rng.random_range(0..n);
            if a != b && !d.adjacent(a, b) {
                let _ = d.try_add_edge(a, b);
            }
        }
        d
    }

    /// The heap-driven extension gives exactly [`extend`]'s DAG, or fails where it fails:
    /// on CPDAGs of random DAGs, on the raw PDAGs of every insertion and deletion they
    /// admit (valid or not), and on random mixed graphs (mostly without an extension).
    #[test]
    fn consistent_extension_equals_extend() {
        let mut rng = rng_from_seed(41);
        let (mut same, mut failed) = (0, 0);
        let mut check = |p: &Pdag| {
            let a = extend(p).ok();
            let b = consistent_extension(p);
            assert_eq!(a, b, "extensions differ on {p:?}");
            same += 1;
            failed += usize::from(a.is_none());
        };
        for round in 0..60 {
            let n = 3 + round % 9;
            let d = random_dag(n, n + round % 7, &mut rng);
            let c = cpdag(&d);
            check(&c);
            for x in 0..n {
                for y in 0..n {
                    if x == y {
                        continue;
                    }
                    if !c.adjacent(x, y) {
                        let t: Vec<usize> = c
                            .neighbors(y)
                            .iter()
                            .copied()
                            .filter(|&z| !c.adjacent(z, x))
                            .collect();
                        check(&apply_raw(&c, Phase::Forward, x, y, &[]));
                        check(&apply_raw(&c, Phase::Forward, x, y, &t));
                    } else if c.is_directed(x, y) || c.is_undirected(x, y) {
                        let h = na_yx(&c, y, x);
                        check(&apply_raw(&c, Phase::Backward, x, y, &[]));
                        check(&apply_raw(&c, Phase::Backward, x, y, &h));
                    }
                }
            }
            let mut p = Pdag::new(n);
            for _ in 0..2 * n {
                let (a, b) = (rng.random_range(0..n), rng.random_range(0..n));
                if a != b && !p.adjacent(a, b) {
                    let _ = if rng.random_bool(0.5) {
                        p.add_directed(a, b)
                    } else {
                        p.add_undirected(a, b)
                    };
                }
            }
            check(&p);
        }
        assert!(
            same > 1000 && failed > 50,
            "{same} graphs, {failed} without extension"
        );
    }

    /// All DAGs of the class of the CPDAG `c`, by brute force over the orientations of its
    /// undirected edges.
    fn members(c: &Pdag) -> Vec<Dag> {
        let und = c.undirected_edges();
        let dir = c.directed_edges();
        let mut out = Vec::new();
        for mask in 0u32..(1 << und.len()) {
            let mut arcs = dir.clone();
            for (k, &(a, b)) in und.iter().enumerate() {
                arcs.push(if mask >> k & 1 == 1 { (b, a) } else { (a, b) });
            }
            if let Ok(d) = Dag::from_edges(c.n(), &arcs) {
                if &cpdag(&d) == c {
                    out.push(d);
                }
            }
        }
        out
    }

    /// The consistent extensions of `p`, by brute force (Chickering's definition: same
    /// skeleton, same arcs, same v-structures).
    fn extensions(p: &Pdag) -> Vec<Dag> {
        let und = p.undirected_edges();
        let dir = p.directed_edges();
        let vs = p.v_structures();
        (0u32..(1 << und.len()))
            .filter_map(|mask| {
                let mut arcs = dir.clone();
                for (k, &(a, b)) in und.iter().enumerate() {
                    arcs.push(if mask >> k & 1 == 1 { (b, a) } else { (a, b) });
                }
                Dag::from_edges(p.n(), &arcs)
                    .ok()
                    .filter(|d| Pdag::from_dag(d).v_structures() == vs)
            })
            .collect()
    }

    /// Brute-force validity of an operator: its PDAG has a consistent extension that is a
    /// member of the class plus `x -> y` (insert) or minus it (delete).
    fn brute_valid(c: &Pdag, mem: &[Dag], phase: Phase, x: usize, y: usize, set: &[usize]) -> bool {
        extensions(&apply_raw(c, phase, x, y, set)).iter().any(|d| {
            let mut d2 = d.clone();
            match phase {
                Phase::Forward => {
                    d2.remove_edge(x, y);
                }
                Phase::Backward => {
                    if d2.try_add_edge(x, y).is_err() {
                        return false;
                    }
                }
            }
            mem.contains(&d2)
        })
    }

    fn subsets(s: &[usize]) -> Vec<Vec<usize>> {
        (0u32..(1 << s.len()))
            .map(|m| {
                (0..s.len())
                    .filter(|&i| m >> i & 1 == 1)
                    .map(|i| s[i])
                    .collect()
            })
            .collect()
    }

    /// The operators' validity conditions agree with brute force: an Insert / Delete is
    /// valid iff its PDAG has a consistent extension that is a member of the class plus
    /// (minus) the arc `x -> y`, and the classes reachable by valid
    /// operators are exactly the classes of one member DAG plus (minus) one arc.
    #[test]
    fn operators_match_brute_force_on_small_graphs() {
        let mut rng = rng_from_seed(11);
        let mut checked = (0, 0);
        for trial in 0..120 {
            let n = 4 + trial % 3;
            let d = random_dag(n, rng.random_range(1..=n + 2), &mut rng);
            let c = cpdag(&d);
            let mem = members(&c);
            assert!(mem.iter().any(|m| m == &d));
            // Insertions.
            let mut by_ops = BTreeSet::new();
            for x in 0..n {
                for y in 0..n {
                    if x == y || c.adjacent(x, y) {
                        continue;
                    }
                    let t0: Vec<usize> = c
                        .neighbors(y)
                        .iter()
                        .copied()
                        .filter(|&z| !c.adjacent(z, x))
                        .collect();
                    for t in subsets(&t0) {
                        let valid = insert_valid(&c, x, y, &t);
                        let brute = brute_valid(&c, &mem, Phase::Forward, x, y, &t);
                        assert_eq!(valid, brute, "insert {x} {y} {t:?} on {c:?}");
                        if valid {
                            let next = apply(&c, Phase::Forward, x, y, &t).unwrap();
                            by_ops.insert(format!("{next:?}"));
                            checked.0 += 1;
                        }
                    }
                }
            }
            let mut by_dags = BTreeSet::new();
            for m in &mem {
                for x in 0..n {
                    for y in 0..n {
                        if x != y && !m.adjacent(x, y) && m.can_add_edge(x, y) {
                            let mut m2 = m.clone();
                            m2.try_add_edge(x, y).unwrap();
                            by_dags.insert(format!("{:?}", cpdag(&m2)));
                        }
                    }
                }
            }
            assert_eq!(by_ops, by_dags, "insertions from {c:?}");
            // Deletions.
            let mut by_ops = BTreeSet::new();
            for y in 0..n {
                for x in union(c.parents(y), c.neighbors(y)) {
                    let na = na_yx(&c, y, x);
                    for h in subsets(&na) {
                        let valid = delete_valid(&c, x, y, &h);
                        let brute = brute_valid(&c, &mem, Phase::Backward, x, y, &h);
                        assert_eq!(valid, brute, "delete {x} {y} {h:?} on {c:?}");
                        if valid {
                            by_ops.insert(format!(
                                "{:?}",
                                apply(&c, Phase::Backward, x, y, &h).unwrap()
                            ));
                            checked.1 += 1;
                        }
                    }
                }
            }
            let mut by_dags = BTreeSet::new();
            for m in &mem {
                for (a, b) in m.edges() {
                    let mut m2 = m.clone();
                    m2.remove_edge(a, b);
                    by_dags.insert(format!("{:?}", cpdag(&m2)));
                }
            }
            assert_eq!(by_ops, by_dags, "deletions from {c:?}");
        }
        assert!(checked.0 > 500 && checked.1 > 200, "{checked:?}");
    }

    /// Data sampled from a random network on `n` binary nodes.
    fn data(n: usize, rows: usize, seed: u64) -> Dataset {
        let mut rng = rng_from_seed(seed);
        let d = random_dag(n, n + 2, &mut rng);
        let topo = d.topological_order();
        let mut cols = vec![vec![0usize; rows]; n];
        // Each node flips a noisy parity of its parents.
        let noise: Vec<f64> = (0..n).map(|_| rng.random_range(0.1..0.3)).collect();
        for r in 0..rows {
            for &v in &topo {
                let par: usize = d.parents(v).iter().map(|&p| cols[p][r]).sum();
                let base = if d.parents(v).is_empty() {
                    usize::from(rng.random::<f64>() < 0.4)
                } else {
                    usize::from(par % 2 == 1)
                };
                cols[v][r] = if rng.random::<f64>() < noise[v] {
                    1 - base
                } else {
                    base
                };
            }
        }
        Dataset::new(
            (0..n).map(|v| format!("V{v}")).collect(),
            vec![vec!["0".into(), "1".into()]; n],
            cols,
        )
        .unwrap()
    }

    /// The cached operator lists equal a full recomputation after every step, and every
    /// step changes the class's score by its delta (the `verify` hook asserts both).
    #[test]
    fn cache_matches_full_recomputation() {
        for seed in 0..6 {
            let d = data(7, 800, seed);
            for kind in [ScoreKind::Bic, ScoreKind::BDeu { ess: 1.0 }] {
                let sc = Scorer::new(&d, kind);
                let cons = Constraints::default();
                let ctx = LearnContext::new(&sc, &cons).unwrap();
                let p = GesParams {
                    iterate: true,
                    turning: seed % 2 == 0,
                    ..Default::default()
                };
                let r = run(&ctx, &p, true).unwrap();
                assert!(r.iterations > 0);
                // The result is a local optimum of the class space: no valid operator improves.
                let c = cpdag(&r.dag);
                let s = Search {
                    ctx: &ctx,
                    p: &p,
                    tails: (0..7)
                        .map(|y| (0..7).filter(|&x| x != y).collect())
                        .collect(),
                    constrained: false,
                    verify: false,
                    g: c.clone(),
                    score: r.score,
                    steps: 0,
                };
                let eps = improvement_epsilon(r.score);
                for y in 0..7 {
                    for op in s.ops_for(Phase::Backward, y) {
                        assert!(op.delta <= eps, "{op:?}");
                    }
                }
                assert!(markov_equivalent(&r.dag, &extend(&c).unwrap()));
            }
        }
    }

    #[test]
    fn cliques_are_enumerated_once_in_order() {
        // 0-1-2 triangle, 3 joined to 2 only.
        let g = Pdag::from_edges(4, &[], &[(0, 1), (0, 2), (1, 2), (2, 3)]).unwrap();
        let mut got = Vec::new();
        for_cliques(&g, &[0, 1, 2, 3], usize::MAX, &mut |c| got.push(c.to_vec()));
        let want: Vec<Vec<usize>> = vec![
            vec![],
            vec![0],
            vec![0, 1],
            vec![0, 1, 2],
            vec![0, 2],
            vec![1],
            vec![1, 2],
            vec![2],
            vec![2, 3],
            vec![3],
        ];
        assert_eq!(got, want);
        let mut small = 0;
        for_cliques(&g, &[0, 1, 2, 3], 1, &mut |_| small += 1);
        assert_eq!(small, 5);
    }
}
