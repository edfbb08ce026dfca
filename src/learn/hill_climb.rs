//! Greedy hill climbing and tabu search over single-arc moves (add, delete, reverse).
//!
//! **Delta scoring.** The search keeps, for every ordered pair `(i, j)`, the local score of
//! `j` with `i` toggled in its parent set (added if absent, removed if present). The delta of
//! adding or deleting `i -> j` is that entry minus `j`'s current local score; reversing
//! `i -> j` is the deletion delta on `j` plus the addition delta of `j -> i` on `i`, so no
//! separate table is needed. A move changes one family (two for a reversal), and only the
//! column of the changed node(s) is recomputed. With the scorer's cache on, every family goes
//! through it (so restarts, and the runs of an ensemble sharing one cache, reuse each other's
//! work); with the cache off, additions are counted directly in one pass over the data from
//! the changed node's family index (hard data and tables up to 2^16 cells), and the table is
//! laid out as the scorer lays it out so that the value is bit-identical to
//! [`Scorer::compute`]: results never depend on the cache mode. Column
//! recomputation runs on rayon; every entry is a pure function of its family, so results do
//! not depend on the thread count.
//!
//! **Acyclicity** is checked on the fly from a reachability bitset matrix (descendants of each
//! node), rebuilt after each move in `O(n·e/64)`: adding `i -> j` is legal iff `j` does not
//! reach `i`; reversing `i -> j` is legal iff no other child of `i` reaches `j`.
//!
//! **Pending entries.** Counting is nearly all of a run's time (91 % of a cold 200-node run's
//! samples are in `Counter::family`), so a column does not compute the additions the search
//! cannot take: an addition `i -> j` that closes a cycle (`j` reaches `i`), unless `j -> i`
//! is an arc whose reversal needs it. These entries are marked pending and computed before
//! the next selection in which a deletion or reversal has made them usable. Entries are pure
//! functions of their families, so this changes no result, only how many families are scored.
//!
//! **Selection** takes the move with the largest delta; ties go to the first move in the scan
//! order (tail `i` ascending, then head `j` ascending, as bnlearn scans; for a present arc
//! delete before reverse), so runs are deterministic. A later move replaces the current pick only if it is
//! better by more than [`improvement_epsilon`], so that score-equivalent moves (`a -> b` versus
//! `b -> a` under BIC or BDeu) whose deltas differ by rounding alone are still decided by the
//! scan order, and the result does not change when, say, state labels are reordered. Hill climbing stops at a local optimum: when no legal
//! move (and, with the escape below, no covered reversal and move) improves the score by
//! more than [`improvement_epsilon`] (`1e-9 · (1 + |score|)`, i.e. rounding noise), after
//! `max_iter` moves, or when cancelled.
//!
//! **Escape from a local optimum** (`hc`'s default; off with `HcParams::escape = false`,
//! `--no-escape`, which is bnlearn's and pyAgrum's plain hill climbing). Under a
//! score-equivalent score (BIC, AIC, BDeu) the first arcs of a climb are ties: `a -> b` and
//! `b -> a` gain exactly the same while both nodes have the same parents, so the greedy path
//! is decided by the tie rule (here the seeded scan order; pyAgrum's by the rounding of its
//! two deltas), and a covered arc, once in, has a reversal of zero gain that the climb never
//! takes, however much it would open up. So at a local optimum of single moves, hc tries the
//! reversal of every covered arc `a -> b` (`b`'s parents are `a`'s plus `a`: the reversal
//! gives an equivalent DAG, Chickering 1995) followed by the best single move from there,
//! and takes the best pair if together they improve the score by more than
//! [`improvement_epsilon`]; then it climbs on, and stops where neither a single move nor
//! such a pair improves. This is a deterministic form of the covered-arc-reversal
//! neighbourhood of Kočka & Castelo (2001). After a trial reversal only the two columns of
//! `a` and `b` change, so only the moves into `a` or `b`, the reversals of arcs at them and
//! the moves the reversal made acyclic are scored (`Engine::best_touching`); every other
//! move is as at the local optimum, where none improved. The two new columns of each trial
//! are kept (`Engine::trials`) and reused while `a`'s parents are unchanged, so the checks
//! after the first cost little counting. Tabu's polish and GS+MWST climb without it.
//!
//! **Constraints.** Forbidden arcs are never added (nor created by a reversal), required arcs
//! are never deleted or reversed and are added to the start DAG, and no move gives a node
//! more than max-parents parents.
//!
//! **Tabu search** (as bnlearn's `tabu`) remembers the last `tenure` structures visited
//! (64-bit Zobrist hashes of the arc sets) and takes the best move to a structure not in that
//! list, even a worsening one; it keeps the best DAG seen and stops after `max_no_improve`
//! consecutive moves without beating it. The best DAG is then polished by plain hill climbing,
//! so the result is always a local optimum. **Restarts** (iterated local search) perturb the
//! best DAG so far by `perturb` random arc changes ([`perturb_arcs`]: reverse a random arc, or
//! delete it when the reversal is illegal; ChaCha8 seeded from the context's seed; by default
//! half the arcs), search again, and keep the result if it is better. Reversals are what a
//! greedy search cannot undo by itself (reversing a covered arc has zero gain), so they move
//! the search to another basin; uniformly drawn legal moves ([`perturb`]) are mostly
//! additions, which the next climb simply deletes again. On ALARM, INSURANCE and CHILD
//! (20 000 rows) tabu with 20 restarts reaches the true DAG's BIC or better (see
//! benches/README.md).
//!
//! **Progress** reports carry the best score seen so far in the run (for plain hill climbing,
//! the current score), so they never decrease.

use crate::learn::checked::Checked;
use crate::learn::learner::Opt;
use crate::learn::learner::{Learner, RunStart};
use crate::learn::Algo;
use std::collections::{HashMap, VecDeque};

use rand::Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::data::dataset::Codes;
use crate::learn::{Constraints, LearnContext, LearnResult};
use crate::network::dag::Dag;
use crate::network::sample::rng_from_seed;
use crate::score::{local_score, FamilyCounts, Scorer};
use crate::{Error, Result};

/// Parameters of hill climbing.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HcParams {
    /// Start DAG (default: the required arcs only).
    pub start: Option<Dag>,
    /// Maximum number of moves (default: until a local optimum).
    pub max_iter: Option<usize>,
    /// Leave a local optimum of single moves by the best improving pair of a covered arc's
    /// reversal and one move, and climb on (default on; off: plain hill climbing, as
    /// bnlearn's `hc`). See the module docs. A saved session written before this field
    /// existed leaves it out and replays as it was learnt, by the plain climb: a missing
    /// field is `false` (`HcParams::escape_absent`), while new parameters
    /// ([`HcParams::default`]) have it on and write it.
    #[serde(default = "HcParams::escape_absent")]
    pub escape: bool,
}

impl Default for HcParams {
    fn default() -> Self {
        HcParams {
            start: None,
            max_iter: None,
            escape: true,
        }
    }
}

impl HcParams {
    /// The value of `escape` when a serialised `HcParams` leaves it out: `false`, the
    /// behaviour of hill climbing before the escape existed, so old sessions replay bit for
    /// bit.
    fn escape_absent() -> bool {
        false
    }

    /// Checks the parameters before learning. Nothing can be wrong without the data (the
    /// start DAG is acyclic by its type; its size and constraints are checked against the
    /// data when learning).
    pub fn check(&self) -> Result<Checked<Self>> {
        Ok(Checked::assume_checked(self.clone()))
    }
}

/// Parameters of tabu search.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TabuParams {
    /// Number of recently visited structures that may not be revisited (default 10).
    pub tenure: usize,
    /// Consecutive moves without a new best score before stopping (default 10).
    pub max_no_improve: usize,
    /// Random restarts from a perturbation of the best DAG (default 0).
    pub restarts: usize,
    /// Arc changes per restart (see [`perturb_arcs`]); 0, the default, takes half the arcs
    /// of the best DAG so far (at least 2).
    pub perturb: usize,
}

impl Default for TabuParams {
    fn default() -> Self {
        TabuParams {
            tenure: 10,
            max_no_improve: 10,
            restarts: 0,
            perturb: 0,
        }
    }
}

/// The largest search budget a learner takes (tabu's `max_no_improve`, `tenure` and
/// `restarts`, gs-mwst's `restarts`, order-search's `beam`): a tabu search walks on without
/// a new best for `max_no_improve` moves, and may cycle through the same structures for
/// ever, so a budget such as `u64::MAX` cannot finish; one million moves or restarts is
/// already days of search on a large network. Larger values are refused.
pub const MAX_BUDGET: usize = 1_000_000;

/// An error unless `value` is at most [`MAX_BUDGET`].
pub fn check_budget(algo: &str, what: &str, value: usize) -> Result<()> {
    if value > MAX_BUDGET {
        return Err(Error::param(
            algo,
            what,
            value,
            format!("at most {MAX_BUDGET} (a larger budget cannot finish)"),
        ));
    }
    Ok(())
}

/// An error when `perturb` is set (above 0) without `restarts`: it sizes the restarts of
/// `algo` (tabu, gs-mwst), so without any it would be ignored.
pub fn check_perturb(algo: &str, perturb: usize, restarts: usize) -> Result<()> {
    if perturb > 0 && restarts == 0 {
        return Err(Error::param(
            algo,
            "perturb",
            perturb,
            "0 while restarts is 0 (perturb sets how many arcs each restart changes; give \
             restarts > 0 too)",
        ));
    }
    Ok(())
}

impl TabuParams {
    /// Checks the parameters before learning: `tenure`, `max_no_improve` and `restarts` at
    /// most [`MAX_BUDGET`] (tenure 0 is hill climbing with restarts, perturb 0 takes half
    /// the arcs), and no `perturb` without `restarts` (it sizes the restarts: without any it
    /// would be ignored, so `bnlab learn` and sessions refuse it alike).
    pub fn check(&self) -> Result<Checked<Self>> {
        check_perturb("tabu", self.perturb, self.restarts)?;
        check_budget("tabu", "tenure", self.tenure)?;
        check_budget("tabu", "max_no_improve", self.max_no_improve)?;
        check_budget("tabu", "restarts", self.restarts)?;
        Ok(Checked::assume_checked(self.clone()))
    }
}

/// A single-arc move.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Move {
    /// Add `a -> b`.
    Add(usize, usize),
    /// Delete `a -> b`.
    Delete(usize, usize),
    /// Reverse `a -> b` into `b -> a`.
    Reverse(usize, usize),
}

impl Move {
    /// Applies the move to a DAG (the result of an illegal move is unspecified but acyclic).
    pub fn apply(&self, dag: &mut Dag) {
        match *self {
            Move::Add(a, b) => {
                let _ = dag.try_add_edge(a, b);
            }
            Move::Delete(a, b) => {
                dag.remove_edge(a, b);
            }
            Move::Reverse(a, b) => {
                let _ = dag.try_reverse_edge(a, b);
            }
        }
    }
}

/// The improvement a move must exceed to count as one at score `score`.
pub fn improvement_epsilon(score: f64) -> f64 {
    1e-9 * (1.0 + score.abs())
}

/// All legal moves from `dag` under `constraints`, in a fixed order (for perturbation and
/// for checking local optimality): for each ordered pair `(a, b)`, the deletion and then the
/// reversal of a present arc `a -> b`, or the addition of an absent one.
///
/// The same list as asking `Dag::can_add_edge` and `Dag::can_reverse_edge` pair by pair,
/// but those search the graph once per pair (n² searches, which made the ensemble's
/// perturbed starts, one list per random move, cost more than their learning); here one
/// descendant bitset per node (`descendants`) answers every pair.
pub fn legal_moves(dag: &Dag, constraints: &Constraints) -> Vec<Move> {
    let n = dag.n();
    let words = n.div_ceil(64);
    let desc = descendants(dag);
    // Whether `to` is a descendant of `from` (a path of at least one arc).
    let reaches = |from: usize, to: usize| desc[from * words + to / 64] >> (to % 64) & 1 == 1;
    let mut out = Vec::new();
    for a in 0..n {
        for b in 0..n {
            if a == b {
                continue;
            }
            if dag.has_edge(a, b) {
                if !constraints.is_required(a, b) {
                    out.push(Move::Delete(a, b));
                    // Reversible iff no other path a ~> b: through a child other than b.
                    if !constraints.is_forbidden(b, a)
                        && constraints.parents_ok(dag.parents(a).len() + 1)
                        && !dag.children(a).iter().any(|&c| c != b && reaches(c, b))
                    {
                        out.push(Move::Reverse(a, b));
                    }
                }
            } else if !constraints.is_forbidden(a, b)
                && constraints.parents_ok(dag.parents(b).len() + 1)
                && !reaches(b, a)
            {
                out.push(Move::Add(a, b));
            }
        }
    }
    out
}

/// Row `v` of the result (`n.div_ceil(64)` words from `v * words`) is the set of nodes
/// reachable from `v` along one or more arcs, built children first in reverse topological
/// order.
fn descendants(dag: &Dag) -> Vec<u64> {
    let n = dag.n();
    let words = n.div_ceil(64);
    let mut desc = vec![0u64; n * words];
    for &v in dag.topological_order().iter().rev() {
        for &c in dag.children(v) {
            desc[v * words + c / 64] |= 1 << (c % 64);
            for w in 0..words {
                let x = desc[c * words + w];
                desc[v * words + w] |= x;
            }
        }
    }
    desc
}

/// Row `v` of the result (`n.div_ceil(64)` words from `v * words`) is the set of nodes with
/// a path of one or more arcs to `v`, built parents first in topological order.
fn ancestors(dag: &Dag) -> Vec<u64> {
    let n = dag.n();
    let words = n.div_ceil(64);
    let mut anc = vec![0u64; n * words];
    for &v in &dag.topological_order() {
        for &p in dag.parents(v) {
            anc[v * words + p / 64] |= 1 << (p % 64);
            for w in 0..words {
                let x = anc[p * words + w];
                anc[v * words + w] |= x;
            }
        }
    }
    anc
}

/// The legal moves of a DAG under constraints that name no arcs (only a parent bound),
/// counted per row `a` (the moves `(a, b)`, in [`legal_moves`]'s order) without listing
/// them, so that a uniform draw picks the `k`-th from the counts and one row's scan: the
/// same move as indexing the list, at n²/64 word operations instead of n² pair checks and a
/// list of tens of thousands of moves per draw.
struct MoveCounts<'d> {
    dag: &'d Dag,
    words: usize,
    desc: Vec<u64>,
    anc: Vec<u64>,
    /// The nodes that may take one more parent.
    open: Vec<u64>,
    /// The moves of each row ([`MoveCounts::row`]).
    rows: Vec<usize>,
    /// Their sum: the length of [`legal_moves`]'s list.
    total: usize,
    max_parents: Option<usize>,
}

/// Whether [`perturb`] draws from [`MoveCounts`] (the default) or indexes [`legal_moves`]'s
/// list; the draws are the same, so this only changes speed (for benchmarks).
static COUNTED_DRAWS: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(true);

/// Sets whether [`perturb`] draws its moves from per-row counts (`true`, the default) or from
/// the full list of [`legal_moves`]; the drawn moves are the same either way.
#[doc(hidden)]
pub fn set_counted_draws(on: bool) {
    COUNTED_DRAWS.store(on, std::sync::atomic::Ordering::Relaxed);
}

impl<'d> MoveCounts<'d> {
    /// The counts, or `None` when the constraints forbid or require arcs.
    fn new(dag: &'d Dag, constraints: &Constraints) -> Option<MoveCounts<'d>> {
        if !constraints.forbidden.is_empty() || !constraints.required.is_empty() {
            return None;
        }
        let n = dag.n();
        let words = n.div_ceil(64);
        let mut m = MoveCounts {
            dag,
            words,
            desc: descendants(dag),
            anc: ancestors(dag),
            open: vec![0u64; words],
            rows: Vec::with_capacity(n),
            total: 0,
            max_parents: constraints.max_parents,
        };
        for b in 0..n {
            if m.takes_parent(b) {
                m.open[b / 64] |= 1 << (b % 64);
            }
        }
        for a in 0..n {
            let c = m.row(a);
            m.rows.push(c);
            m.total += c;
        }
        Some(m)
    }

    fn takes_parent(&self, v: usize) -> bool {
        self.max_parents
            .is_none_or(|mp| self.dag.parents(v).len() < mp)
    }

    fn bit(set: &[u64], v: usize) -> bool {
        set[v / 64] >> (v % 64) & 1 == 1
    }

    /// Whether the arc `a -> b` may be reversed: `a` takes a parent and no other child of `a`
    /// reaches `b`.
    fn reversible(&self, a: usize, b: usize) -> bool {
        let w = self.words;
        self.takes_parent(a)
            && !self
                .dag
                .children(a)
                .iter()
                .any(|&c| c != b && Self::bit(&self.desc[c * w..(c + 1) * w], b))
    }

    /// Whether `a -> b` (no arc yet, `a != b`) may be added: `b` takes a parent and is not
    /// an ancestor of `a`.
    fn addable(&self, a: usize, b: usize) -> bool {
        let w = self.words;
        Self::bit(&self.open, b) && !Self::bit(&self.anc[a * w..(a + 1) * w], b)
    }

    /// The moves of row `a`: a deletion per arc `a -> b`, a reversal per reversible one, and
    /// an addition per open non-ancestor `b` other than `a` and its children (none of which
    /// is an ancestor of `a` in a DAG).
    fn row(&self, a: usize) -> usize {
        let w = self.words;
        let anc = &self.anc[a * w..(a + 1) * w];
        let free: u32 = self
            .open
            .iter()
            .zip(anc)
            .map(|(&o, &x)| (o & !x).count_ones())
            .sum();
        let ch = self.dag.children(a);
        let taken = ch
            .iter()
            .chain(std::iter::once(&a))
            .filter(|&&c| Self::bit(&self.open, c))
            .count();
        let reversals = ch.iter().filter(|&&b| self.reversible(a, b)).count();
        free as usize - taken + ch.len() + reversals
    }

    /// The `k`-th legal move (`k < total`), in [`legal_moves`]'s order.
    fn nth(&self, mut k: usize) -> Move {
        let mut a = 0;
        while k >= self.rows[a] {
            k -= self.rows[a];
            a += 1;
        }
        let n = self.dag.n();
        for b in (0..n).filter(|&b| b != a) {
            if self.dag.has_edge(a, b) {
                if k == 0 {
                    return Move::Delete(a, b);
                }
                k -= 1;
                if self.reversible(a, b) {
                    if k == 0 {
                        return Move::Reverse(a, b);
                    }
                    k -= 1;
                }
            } else if self.addable(a, b) {
                if k == 0 {
                    return Move::Add(a, b);
                }
                k -= 1;
            }
        }
        unreachable!("row {a} holds fewer moves than counted")
    }
}

/// Applies `moves` uniformly drawn legal moves to `dag` (move `k` of [`legal_moves`]'s list,
/// `k` drawn uniformly; without arc constraints drawn from `MoveCounts`, the same move).
pub fn perturb<R: Rng>(dag: &Dag, constraints: &Constraints, moves: usize, rng: &mut R) -> Dag {
    let mut d = dag.clone();
    let counted = COUNTED_DRAWS.load(std::sync::atomic::Ordering::Relaxed);
    for _ in 0..moves {
        let m = match counted.then(|| MoveCounts::new(&d, constraints)).flatten() {
            Some(c) => {
                if c.total == 0 {
                    break;
                }
                c.nth(rng.random_range(0..c.total))
            }
            None => {
                let legal = legal_moves(&d, constraints);
                if legal.is_empty() {
                    break;
                }
                legal[rng.random_range(0..legal.len())]
            }
        };
        m.apply(&mut d);
    }
    d
}

/// Perturbs `dag` by `moves` random changes of its existing arcs: each picks an arc
/// uniformly among the arcs that are not required and reverses it when that is legal, else
/// deletes it. Random additions (most of the uniformly drawn legal moves) are undone by the
/// next climb's first deletions; reversals change the orientation decisions a greedy search
/// cannot undo by itself (a covered arc's reversal has zero gain), so they reach new basins.
pub fn perturb_arcs<R: Rng>(
    dag: &Dag,
    constraints: &Constraints,
    moves: usize,
    rng: &mut R,
) -> Dag {
    let mut d = dag.clone();
    for _ in 0..moves {
        let arcs: Vec<(usize, usize)> = d
            .edges()
            .into_iter()
            .filter(|&(a, b)| !constraints.is_required(a, b))
            .collect();
        if arcs.is_empty() {
            break;
        }
        let (a, b) = arcs[rng.random_range(0..arcs.len())];
        let reversible = !constraints.is_forbidden(b, a)
            && constraints.parents_ok(d.parents(a).len() + 1)
            && d.can_reverse_edge(a, b);
        if reversible {
            let _ = d.try_reverse_edge(a, b);
        } else {
            d.remove_edge(a, b);
        }
    }
    d
}

/// Iteration count and best score of a run, for monotone progress reports.
struct Tracker {
    iterations: usize,
    best: f64,
}

impl Tracker {
    fn step(&mut self, ctx: &LearnContext, score: f64) {
        self.iterations += 1;
        if score > self.best {
            self.best = score;
        }
        ctx.report(self.iterations, self.best);
    }
}

/// Zobrist keys: one random 64-bit key per ordered pair (fixed seed: independent of the run's
/// seed, they only identify structures).
/// Whether [`Engine::best_move`] skips the columns whose bound cannot beat the best move so
/// far (the default), or scans every pair (kept for the benchmark that times both; the
/// chosen move is the same either way).
static MOVE_PRUNING: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(true);

/// Sets whether hill climbing's move selection prunes by column bounds (the default) or
/// scans all n² pairs, for benchmarks: the moves chosen, and so the DAGs, are the same.
#[doc(hidden)]
pub fn set_move_pruning(on: bool) {
    MOVE_PRUNING.store(on, std::sync::atomic::Ordering::Relaxed);
}

/// Whether the column bounds of [`Engine::best_move`] leave out the entries of nodes
/// adjacent to the column's child (issue 30 §1, lever 5: the best addition per node); the
/// same moves either way, only speed changes.
static ADDITION_BOUNDS: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(true);

/// Sets whether hill climbing's column bounds cover only the additions from non-adjacent
/// nodes (`true`, the default) or every usable entry; the same moves either way (for
/// benchmarks).
#[doc(hidden)]
pub fn set_addition_bounds(on: bool) {
    ADDITION_BOUNDS.store(on, std::sync::atomic::Ordering::Relaxed);
}

fn zobrist(n: usize) -> Vec<u64> {
    let mut rng = rng_from_seed(0x5eed_7ab0);
    (0..n * n).map(|_| rng.random()).collect()
}

/// Below this many entries a column is recomputed on the calling thread.
const PAR_COLUMN: usize = 16;

/// Candidate additions scored per batch of [`Scorer::local_adding_many`] (the unit of a
/// column's parallel work): large enough that a cell is loaded once for many candidates,
/// small enough that a 200-node column still makes several batches for two threads.
const ADD_BATCH: usize = 32;

/// Largest table (cells) counted directly by the search instead of through the scorer.
const DIRECT_CELLS: usize = 1 << 16;

/// Whether the scorer's cache is on: a second lookup of the same family is then a hit (with
/// the cache off, hits never change).
fn cache_on(scorer: &Scorer) -> bool {
    if scorer.n() == 0 {
        return false;
    }
    let before = scorer.stats().hits;
    scorer.local(0, &[]);
    scorer.local(0, &[]);
    scorer.stats().hits > before
}

/// Whether a search on `scorer` counts its candidate additions directly: exactly when the
/// scorer's cache is off. With the cache on, every family goes through it, so that restarts
/// and the other runs of an ensemble sharing the cache reuse them (and its statistics count
/// every local score computed). Both ways give bit-identical scores, so this is a speed
/// policy only (see the module docs).
fn direct_additions(scorer: &Scorer) -> bool {
    !cache_on(scorer)
}

/// The delta-scoring search state.
struct Engine<'c, 'a> {
    scorer: &'c Scorer<'a>,
    cons: &'c Constraints,
    n: usize,
    dag: Dag,
    local: Vec<f64>,
    /// `toggle[i * n + j]`: local score of `j` with `i` toggled; `-inf` when the toggle is
    /// not allowed (forbidden or required arc, max-parents).
    toggle: Vec<f64>,
    forbidden: Vec<bool>,
    required: Vec<bool>,
    words: usize,
    reach: Vec<u64>,
    hash: u64,
    keys: Vec<u64>,
    /// Count additions directly instead of through the scorer (its cache).
    direct: bool,
    /// `pending[i * n + j]`: the entry of adding `i -> j` is not computed, because when
    /// `j`'s column was last computed the addition would have closed a cycle and `j -> i`
    /// was not a reversible arc (see [`Engine::needed`]).
    pending: Vec<bool>,
    /// Number of `true` entries in `pending`.
    pending_count: usize,
    /// The columns of `a` and `b` after a trial reversal of the covered arc `a -> b`, with
    /// `a`'s parents at the time (see [`Engine::trial_reverse`]).
    trials: HashMap<(usize, usize), Trial>,
    /// `bound[j]`: the largest `toggle[i * n + j] - local[j]` over the usable (finite, not
    /// pending) entries of column `j`, `-inf` if none: no deletion or addition into `j`
    /// gains more (see [`Engine::best_move`]).
    bound: Vec<f64>,
    /// `local[j]` when `bound[j]` was computed.
    bound_local: Vec<f64>,
    /// Columns whose entries changed since their bound was computed.
    bound_dirty: Vec<bool>,
    /// The adjacent nodes of `j` (sorted) when `bound[j]` was computed with
    /// [`set_addition_bounds`] on.
    bound_adj: Vec<Vec<usize>>,
}

impl<'c, 'a> Engine<'c, 'a> {
    /// A search state at `dag`; `direct` counts the additions directly, for the initial table
    /// and afterwards (see [`direct_additions`]).
    fn new(
        scorer: &'c Scorer<'a>,
        cons: &'c Constraints,
        dag: Dag,
        keys: Vec<u64>,
        direct: bool,
    ) -> Self {
        let n = dag.n();
        let mut forbidden = vec![false; n * n];
        let mut required = vec![false; n * n];
        for &(a, b) in &cons.forbidden {
            forbidden[a * n + b] = true;
        }
        for &(a, b) in &cons.required {
            required[a * n + b] = true;
        }
        let words = n.div_ceil(64).max(1);
        let hash = dag.edges().iter().fold(0, |h, &(a, b)| h ^ keys[a * n + b]);
        let mut e = Engine {
            scorer,
            cons,
            n,
            local: (0..n).map(|v| scorer.local(v, dag.parents(v))).collect(),
            dag,
            toggle: vec![f64::NEG_INFINITY; n * n],
            forbidden,
            required,
            words,
            reach: vec![0; n * words],
            hash,
            keys,
            direct,
            pending: vec![false; n * n],
            pending_count: 0,
            trials: HashMap::new(),
            bound: vec![f64::NEG_INFINITY; n],
            bound_local: vec![f64::NAN; n],
            bound_dirty: vec![true; n],
            bound_adj: vec![Vec::new(); n],
        };
        e.build_reach();
        for j in 0..n {
            e.column(j);
        }
        e
    }

    /// Whether the search can use the entry of adding `i -> j` (`i` not a parent of `j`) in
    /// the current DAG, by the current reachability: the addition is acyclic (`j` does not
    /// reach `i`), or `j -> i` is an arc whose reversal is acyclic (no other child of `j`
    /// reaches `i`), which takes this entry as its second half. Any other addition entry
    /// would only be read after a deletion or reversal changes the reachability, so it is
    /// left pending until then: on networks of a few hundred nodes the learned DAG's
    /// descendant sets are large, and these are a large share of each column.
    fn needed(&self, i: usize, j: usize) -> bool {
        !self.reaches(j, i)
            || (self.dag.has_edge(j, i)
                && !self
                    .dag
                    .children(j)
                    .iter()
                    .any(|&c| c != i && self.reaches(c, i)))
    }

    /// Computes the pending entries that the current DAG needs ([`Engine::needed`]); the
    /// reachability must be current. Every entry is a pure function of its family, so
    /// computing it now or when its column was last computed gives the same bits.
    fn fill_needed(&mut self) {
        if self.pending_count == 0 {
            return;
        }
        let n = self.n;
        let todo: Vec<usize> = (0..n * n)
            .filter(|&k| self.pending[k] && self.needed(k / n, k % n))
            .collect();
        if todo.is_empty() {
            return;
        }
        let addition = |k: usize| -> f64 {
            let (i, j) = (k / n, k % n);
            let parents = self.dag.parents(j);
            let pos = parents.partition_point(|&p| p < i);
            let mut t = Vec::with_capacity(parents.len() + 1);
            t.extend_from_slice(&parents[..pos]);
            t.push(i);
            t.extend_from_slice(&parents[pos..]);
            self.scorer.local(j, &t)
        };
        let vals: Vec<f64> = if todo.len() >= PAR_COLUMN {
            todo.par_iter().map(|&k| addition(k)).collect()
        } else {
            todo.iter().map(|&k| addition(k)).collect()
        };
        for (k, x) in todo.into_iter().zip(vals) {
            self.toggle[k] = x;
            self.pending[k] = false;
            self.pending_count -= 1;
            self.bound_dirty[k % n] = true;
        }
    }

    fn total(&self) -> f64 {
        self.local.iter().sum()
    }

    /// Recomputes the toggle entries of child `j`. The additions share one set of cell
    /// bitsets of `j`'s current family ([`Scorer::local_adding`]), built by the first of
    /// them the cache does not have.
    fn column(&mut self, j: usize) {
        let n = self.n;
        let parents = self.dag.parents(j);
        let k = parents.len();
        let cells = std::sync::OnceLock::new();
        // Through the cache, the column's additions are scored in batches
        // ([`Scorer::local_adding_many`]: one pass over the cells per batch, the same bits as
        // one by one); `added[i]` holds the addition of `i`, for exactly the entries the
        // closure below would score by `local_adding`.
        let added: Vec<f64> = if self.direct {
            Vec::new()
        } else {
            let adds: Vec<(usize, usize)> = (0..n)
                .filter(|&i| i != j)
                .filter_map(|i| parents.binary_search(&i).err().map(|pos| (i, pos)))
                .filter(|&(i, _)| {
                    !self.forbidden[i * n + j] && self.cons.parents_ok(k + 1) && self.needed(i, j)
                })
                .collect();
            let mut vals = vec![f64::NAN; adds.len()];
            let batch = |(a, v): (&[(usize, usize)], &mut [f64])| {
                self.scorer.local_adding_many(j, parents, a, &cells, v);
            };
            if n >= PAR_COLUMN {
                adds.par_chunks(ADD_BATCH)
                    .zip(vals.par_chunks_mut(ADD_BATCH))
                    .for_each(batch);
            } else {
                adds.chunks(ADD_BATCH)
                    .zip(vals.chunks_mut(ADD_BATCH))
                    .for_each(batch);
            }
            let mut added = vec![f64::NAN; n];
            for (&(i, _), v) in adds.iter().zip(vals) {
                added[i] = v;
            }
            added
        };
        let entry = |i: usize| -> f64 {
            if i == j {
                return f64::NEG_INFINITY;
            }
            match parents.binary_search(&i) {
                Ok(pos) => {
                    if self.required[i * n + j] {
                        return f64::NEG_INFINITY;
                    }
                    let mut t = parents.to_vec();
                    t.remove(pos);
                    self.scorer.local(j, &t)
                }
                Err(pos) => {
                    if self.forbidden[i * n + j] || !self.cons.parents_ok(k + 1) {
                        return f64::NEG_INFINITY;
                    }
                    if !self.needed(i, j) {
                        return f64::NAN;
                    }
                    if !self.direct {
                        return added[i];
                    }
                    let mut t = Vec::with_capacity(k + 1);
                    t.extend_from_slice(&parents[..pos]);
                    t.push(i);
                    t.extend_from_slice(&parents[pos..]);
                    self.scorer.local_adding(j, &t, pos, &cells)
                }
            }
        };
        let prefix = if self.direct { self.prefix(j) } else { None };
        let entry = |i: usize| -> f64 {
            if let Some((base, stride)) = &prefix {
                if i != j
                    && parents.binary_search(&i).is_err()
                    && !self.forbidden[i * n + j]
                    && self.cons.parents_ok(k + 1)
                    && self.needed(i, j)
                {
                    if let Some(x) = self.add_direct(j, i, base, *stride) {
                        return x;
                    }
                }
            }
            entry(i)
        };
        let col: Vec<f64> = if n >= PAR_COLUMN {
            (0..n).into_par_iter().map(entry).collect()
        } else {
            (0..n).map(entry).collect()
        };
        for (i, x) in col.into_iter().enumerate() {
            // NaN marks an addition left pending (no score is NaN: counts are finite).
            let pend = x.is_nan();
            if pend != self.pending[i * n + j] {
                self.pending[i * n + j] = pend;
                if pend {
                    self.pending_count += 1;
                } else {
                    self.pending_count -= 1;
                }
            }
            self.toggle[i * n + j] = x;
        }
        self.bound_dirty[j] = true;
    }

    /// The per-row table index of `j`'s current family (child fastest, then the parents in
    /// ascending order) and the stride of one more parent, when the data are hard and the
    /// table small; `None` otherwise.
    fn prefix(&self, j: usize) -> Option<(Vec<u32>, usize)> {
        let data = self.scorer.data();
        if data.has_soft() {
            return None;
        }
        let mut base: Vec<u32> = match data.codes(j) {
            Codes::U8(c) => c.iter().map(|&x| x as u32).collect(),
            Codes::U16(c) => c.iter().map(|&x| x as u32).collect(),
        };
        let mut stride = data.cardinality(j);
        for &p in self.dag.parents(j) {
            let s = stride as u32;
            match data.codes(p) {
                Codes::U8(c) => base
                    .iter_mut()
                    .zip(c)
                    .for_each(|(b, &x)| *b += x as u32 * s),
                Codes::U16(c) => base
                    .iter_mut()
                    .zip(c)
                    .for_each(|(b, &x)| *b += x as u32 * s),
            }
            stride *= data.cardinality(p);
            if stride > DIRECT_CELLS {
                return None;
            }
        }
        Some((base, stride))
    }

    /// Local score of `j` with its current parents plus `i`, counted directly from the
    /// family prefix (one pass over the data); `None` when the table would be too large.
    fn add_direct(&self, j: usize, i: usize, base: &[u32], stride: usize) -> Option<f64> {
        let data = self.scorer.data();
        let ri = data.cardinality(i);
        let cells = stride * ri;
        if cells > DIRECT_CELLS {
            return None;
        }
        let mut table = vec![0u32; cells];
        match data.codes(i) {
            Codes::U8(c) => {
                for (&b, &x) in base.iter().zip(c) {
                    table[b as usize + x as usize * stride] += 1;
                }
            }
            Codes::U16(c) => {
                for (&b, &x) in base.iter().zip(c) {
                    table[b as usize + x as usize * stride] += 1;
                }
            }
        }
        let r = data.cardinality(j);
        // The table has `i` as its slowest digit; the scorer's layout has the parents in
        // ascending order. Permute into that layout so that the score is bit-identical to
        // `Scorer::compute` of the same family (summation order matters in floating point).
        let parents = self.dag.parents(j);
        let pos = parents.partition_point(|&p| p < i);
        let low: usize = r * parents[..pos]
            .iter()
            .map(|&p| data.cardinality(p))
            .product::<usize>();
        let high = stride / low;
        let mut canon = Vec::with_capacity(cells);
        if pos == parents.len() {
            canon.extend(table.iter().map(|&c| f64::from(c)));
        } else {
            for h in 0..high {
                for x in 0..ri {
                    let from = x * stride + h * low;
                    canon.extend(table[from..from + low].iter().map(|&c| f64::from(c)));
                }
            }
        }
        let counts = FamilyCounts {
            r,
            q: (cells / r) as f64,
            table: canon,
            ..FamilyCounts::default()
        };
        Some(local_score(self.scorer.kind(), &counts, data.rows() as f64))
    }

    /// Rebuilds the descendant bitsets (each node reaches itself).
    fn build_reach(&mut self) {
        let w = self.words;
        self.reach.iter_mut().for_each(|x| *x = 0);
        for &v in self.dag.topological_order().iter().rev() {
            self.reach[v * w + v / 64] |= 1 << (v % 64);
            for &c in self.dag.children(v) {
                for k in 0..w {
                    let x = self.reach[c * w + k];
                    self.reach[v * w + k] |= x;
                }
            }
        }
    }

    fn reaches(&self, from: usize, to: usize) -> bool {
        self.reach[from * self.words + to / 64] >> (to % 64) & 1 == 1
    }

    fn move_hash(&self, m: Move) -> u64 {
        let n = self.n;
        match m {
            Move::Add(a, b) | Move::Delete(a, b) => self.hash ^ self.keys[a * n + b],
            Move::Reverse(a, b) => self.hash ^ self.keys[a * n + b] ^ self.keys[b * n + a],
        }
    }

    /// The best legal move and its delta, skipping moves to a structure in `tabu`: the
    /// first move in the order of pairs `(i, j)` (`i` slowest) whose delta exceeds the best
    /// before it by more than the tolerance, as in [`Engine::best_move_scan`].
    ///
    /// Instead of scanning all n² pairs it keeps per child `j` a bound on the deltas of the
    /// deletions and additions into `j` (`bound`, recomputed only for the columns whose
    /// entries or local score changed), and scans for each `i` only the columns whose bound
    /// beats the best move found so far by more than the tolerance (a list that shrinks as
    /// the best grows) together with `i`'s children (the reversals, whose delta is the sum
    /// of two columns' entries). A skipped pair's moves would have been rejected by the
    /// scan, so the chosen move, ties included, is the scan's (tested against it).
    fn best_move(&mut self, tabu: Option<&VecDeque<u64>>) -> Option<(Move, f64)> {
        if MOVE_PRUNING.load(std::sync::atomic::Ordering::Relaxed) {
            self.best_move_pruned(tabu)
        } else {
            self.best_move_scan(tabu)
        }
    }

    /// [`Engine::best_move`] by the column bounds.
    fn best_move_pruned(&mut self, tabu: Option<&VecDeque<u64>>) -> Option<(Move, f64)> {
        self.fill_needed();
        self.refresh_bounds();
        let n = self.n;
        let tol = improvement_epsilon(self.total());
        let mut best: Option<(Move, f64)> = None;
        let consider = |best: &mut Option<(Move, f64)>, m: Move, d: f64, s: &Self| {
            if best.is_some_and(|(_, b)| d <= b + tol) {
                return;
            }
            if let Some(t) = tabu {
                if t.contains(&s.move_hash(m)) {
                    return;
                }
            }
            *best = Some((m, d));
        };
        // Columns that may hold an accepted deletion or addition, ascending.
        let mut active: Vec<usize> = (0..n)
            .filter(|&j| self.bound[j] > f64::NEG_INFINITY)
            .collect();
        let beats = |best: &Option<(Move, f64)>, x: f64| best.is_none_or(|(_, b)| x > b + tol);
        for i in 0..n {
            let children = self.dag.children(i);
            let before = best.map(|(_, d)| d.to_bits());
            let (mut a, mut c) = (0, 0);
            loop {
                let ja = active.get(a).copied().unwrap_or(usize::MAX);
                let jc = children.get(c).copied().unwrap_or(usize::MAX);
                let j = ja.min(jc);
                if j == usize::MAX {
                    break;
                }
                a += usize::from(ja == j);
                c += usize::from(jc == j);
                let edge = jc == j;
                if !edge && !beats(&best, self.bound[j]) {
                    continue;
                }
                let lj = self.local[j];
                let t = self.toggle[i * n + j];
                if t == f64::NEG_INFINITY || self.pending[i * n + j] {
                    continue;
                }
                if edge {
                    consider(&mut best, Move::Delete(i, j), t - lj, self);
                    let t2 = self.toggle[j * n + i];
                    if t2 != f64::NEG_INFINITY
                        && !self.pending[j * n + i]
                        && !children.iter().any(|&c| c != j && self.reaches(c, j))
                    {
                        let d = (t - lj) + (t2 - self.local[i]);
                        consider(&mut best, Move::Reverse(i, j), d, self);
                    }
                } else if !self.reaches(j, i) {
                    consider(&mut best, Move::Add(i, j), t - lj, self);
                }
            }
            if best.map(|(_, d)| d.to_bits()) != before {
                active.retain(|&j| beats(&best, self.bound[j]));
            }
        }
        best
    }

    /// Recomputes the bounds of the columns that changed (see [`Engine::bound`]).
    ///
    /// With [`set_addition_bounds`] on (the default), `bound[j]` is the best delta of the
    /// additions into `j` from nodes not adjacent to `j` only: the scan reaches a parent's
    /// entry through that parent's children (a deletion, never skipped) and never takes a
    /// child's entry as an addition (it would close a cycle), so those entries need no
    /// bound. Without them, the entry of re-adding a reversed arc (`i -> j` for a child
    /// `i` of `j`, kept as the second half of a reversal) held the bound of `j` near the
    /// gain of its best arc, and kept `j` in every row's scan. The bound then also depends
    /// on `j`'s adjacent nodes, so it is recomputed when they change.
    fn refresh_bounds(&mut self) {
        let n = self.n;
        let tight = ADDITION_BOUNDS.load(std::sync::atomic::Ordering::Relaxed);
        let mut adj: Vec<usize> = Vec::new();
        for j in 0..n {
            let lj = self.local[j];
            if tight {
                adj.clear();
                adj.extend_from_slice(self.dag.parents(j));
                adj.extend_from_slice(self.dag.children(j));
                adj.sort_unstable();
            }
            if !self.bound_dirty[j]
                && self.bound_local[j].to_bits() == lj.to_bits()
                && (!tight || self.bound_adj[j] == adj)
            {
                continue;
            }
            let mut b = f64::NEG_INFINITY;
            for i in 0..n {
                let t = self.toggle[i * n + j];
                if t != f64::NEG_INFINITY
                    && !self.pending[i * n + j]
                    && t - lj > b
                    && !(tight && adj.binary_search(&i).is_ok())
                {
                    b = t - lj;
                }
            }
            self.bound[j] = b;
            self.bound_local[j] = lj;
            self.bound_dirty[j] = false;
            if tight {
                self.bound_adj[j].clone_from(&adj);
            } else {
                // No adjacency list is this: the lever switched on recomputes the bound.
                self.bound_adj[j].clear();
                self.bound_adj[j].push(usize::MAX);
            }
        }
    }

    /// [`Engine::best_move`] by a scan of every pair (the selection before the bounds, kept
    /// for the benchmark and the test that compare the two).
    fn best_move_scan(&mut self, tabu: Option<&VecDeque<u64>>) -> Option<(Move, f64)> {
        self.fill_needed();
        let n = self.n;
        let mut best: Option<(Move, f64)> = None;
        let tol = improvement_epsilon(self.total());
        let mut consider = |m: Move, d: f64, s: &Self| {
            if best.is_some_and(|(_, b)| d <= b + tol) {
                return;
            }
            if let Some(t) = tabu {
                if t.contains(&s.move_hash(m)) {
                    return;
                }
            }
            best = Some((m, d));
        };
        for i in 0..n {
            for j in 0..n {
                let lj = self.local[j];
                let t = self.toggle[i * n + j];
                if t == f64::NEG_INFINITY || self.pending[i * n + j] {
                    // A pending entry is an addition that closes a cycle.
                    continue;
                }
                if self.dag.has_edge(i, j) {
                    consider(Move::Delete(i, j), t - lj, self);
                    let t2 = self.toggle[j * n + i];
                    if t2 != f64::NEG_INFINITY
                        && !self.pending[j * n + i]
                        && !self
                            .dag
                            .children(i)
                            .iter()
                            .any(|&c| c != j && self.reaches(c, j))
                    {
                        consider(Move::Reverse(i, j), (t - lj) + (t2 - self.local[i]), self);
                    }
                } else if !self.reaches(j, i) {
                    consider(Move::Add(i, j), t - lj, self);
                }
            }
        }
        best
    }

    fn apply(&mut self, m: Move) {
        let n = self.n;
        self.hash = self.move_hash(m);
        match m {
            Move::Add(a, b) | Move::Delete(a, b) => {
                self.local[b] = self.toggle[a * n + b];
                m.apply(&mut self.dag);
                self.build_reach();
                self.column(b);
            }
            Move::Reverse(a, b) => {
                self.local[b] = self.toggle[a * n + b];
                self.local[a] = self.toggle[b * n + a];
                m.apply(&mut self.dag);
                self.build_reach();
                self.column(a);
                self.column(b);
            }
        }
    }

    /// Greedy ascent until a local optimum, `max_iter` moves or cancel. With `escape`, a
    /// local optimum of single moves is left by the best improving pair of a covered arc's
    /// reversal and one move ([`Engine::best_escape`]), and the ascent goes on from there.
    fn climb(
        &mut self,
        ctx: &LearnContext,
        tr: &mut Tracker,
        max_iter: Option<usize>,
        escape: bool,
    ) {
        let mut moves = 0;
        while max_iter.is_none_or(|m| moves < m) && !ctx.cancelled() {
            let total = self.total();
            if let Some((m, d)) = self.best_move(None) {
                if d > improvement_epsilon(total) {
                    self.apply(m);
                    moves += 1;
                    tr.step(ctx, self.total());
                    continue;
                }
            }
            if !escape || max_iter.is_some_and(|m| moves + 2 > m) {
                break;
            }
            match self.best_escape() {
                Some((r, m, d)) if d > improvement_epsilon(total) => {
                    for x in [r, m] {
                        self.apply(x);
                        moves += 1;
                        tr.step(ctx, self.total());
                    }
                }
                _ => break,
            }
        }
    }

    /// Whether `a -> b` is a covered arc: `b`'s parents are `a`'s plus `a`. Reversing a
    /// covered arc gives an equivalent DAG (Chickering 1995), of the same score under any
    /// score-equivalent score (BIC, AIC, BDeu, log-likelihood).
    fn covered(&self, a: usize, b: usize) -> bool {
        let (pa, pb) = (self.dag.parents(a), self.dag.parents(b));
        pb.len() == pa.len() + 1 && pb.iter().filter(|&&p| p != a).eq(pa.iter())
    }

    /// At a local optimum of single moves: the best pair of the reversal of a covered arc
    /// (allowed by the constraints) and the best move after it, with the pair's delta.
    /// Covered arcs are tried in the scan order (tail, then head, ascending) and a later
    /// pair replaces the pick only if better by more than [`improvement_epsilon`].
    fn best_escape(&mut self) -> Option<(Move, Move, f64)> {
        let n = self.n;
        let arcs: Vec<(usize, usize)> = self
            .dag
            .edges()
            .into_iter()
            .filter(|&(a, b)| {
                self.covered(a, b)
                    && self.toggle[a * n + b] != f64::NEG_INFINITY
                    && self.toggle[b * n + a] != f64::NEG_INFINITY
            })
            .collect();
        let tol = improvement_epsilon(self.total());
        let mut best: Option<(Move, Move, f64)> = None;
        for (a, b) in arcs {
            // A covered arc's reversal is acyclic (the parents of `b` other than `a` are
            // `a`'s), so its second half is never pending.
            debug_assert!(!self.pending[b * n + a]);
            let reversal =
                (self.toggle[a * n + b] - self.local[b]) + (self.toggle[b * n + a] - self.local[a]);
            let saved = self.save(a, b);
            self.trial_reverse(a, b);
            if let Some((m, d)) = self.best_touching(a, b, &saved.reach) {
                let c = reversal + d;
                if best.is_none_or(|(_, _, x)| c > x + tol) {
                    best = Some((Move::Reverse(a, b), m, c));
                }
            }
            self.remember_trial(a, b, &saved.pa);
            self.restore(saved);
        }
        best
    }

    /// After the reversal of the covered arc `a -> b` from a local optimum whose
    /// reachability was `before`: the best move among those whose delta or legality the
    /// reversal changed (moves into `a` or `b`, reversals of arcs at `a` or `b`, and the
    /// additions and reversals it made acyclic). Every other move has the delta and the
    /// legality it had at the local optimum, where none improved. Ties go to the scan
    /// order, as in [`Engine::best_move`].
    fn best_touching(&mut self, a: usize, b: usize, before: &[u64]) -> Option<(Move, f64)> {
        let cands = self.touching(a, b, before);
        let tol = improvement_epsilon(self.total());
        let mut best: Option<(Move, f64)> = None;
        for m in cands {
            if let Some(d) = self.legal_delta(m) {
                if best.is_none_or(|(_, x)| d > x + tol) {
                    best = Some((m, d));
                }
            }
        }
        best
    }

    /// The moves [`Engine::best_touching`] scores after the reversal of `a -> b` (from a
    /// DAG whose reachability was `before`), in the scan order: a superset of the moves
    /// whose delta or legality the reversal changed, not all of them legal.
    fn touching(&self, a: usize, b: usize, before: &[u64]) -> Vec<Move> {
        let n = self.n;
        let w = self.words;
        let reached_before =
            |from: usize, to: usize| before[from * w + to / 64] >> (to % 64) & 1 == 1;
        let mut cands: Vec<Move> = Vec::new();
        for j in [a, b] {
            for i in (0..n).filter(|&i| i != j) {
                if self.dag.has_edge(i, j) {
                    cands.push(Move::Delete(i, j));
                    cands.push(Move::Reverse(i, j));
                } else {
                    cands.push(Move::Add(i, j));
                }
            }
            for &c in self.dag.children(j) {
                cands.push(Move::Reverse(j, c));
            }
        }
        // Additions made acyclic: `y` reached `x` before and does not now.
        for y in 0..n {
            for k in 0..w {
                let mut gone = before[y * w + k] & !self.reach[y * w + k];
                while gone != 0 {
                    let x = k * 64 + gone.trailing_zeros() as usize;
                    gone &= gone - 1;
                    if x != y && !self.dag.has_edge(x, y) {
                        cands.push(Move::Add(x, y));
                    }
                }
            }
        }
        // Reversals made acyclic: another child of the tail reached the head before.
        for (x, y) in self.dag.edges() {
            if self
                .dag
                .children(x)
                .iter()
                .any(|&c| c != y && reached_before(c, y))
            {
                cands.push(Move::Reverse(x, y));
            }
        }
        cands.sort_unstable_by_key(|m| match *m {
            Move::Add(i, j) | Move::Delete(i, j) => (i, j, 0),
            Move::Reverse(i, j) => (i, j, 1),
        });
        cands.dedup();
        cands
    }

    /// The delta of `m` if it is legal in the current DAG (computing a pending entry it
    /// needs), else `None`.
    fn legal_delta(&mut self, m: Move) -> Option<f64> {
        let n = self.n;
        let entry = |e: &mut Self, i: usize, j: usize| -> Option<f64> {
            let k = i * n + j;
            if e.toggle[k] == f64::NEG_INFINITY {
                return None;
            }
            if e.pending[k] {
                let parents = e.dag.parents(j);
                let pos = parents.partition_point(|&p| p < i);
                let mut t = Vec::with_capacity(parents.len() + 1);
                t.extend_from_slice(&parents[..pos]);
                t.push(i);
                t.extend_from_slice(&parents[pos..]);
                e.toggle[k] = e.scorer.local(j, &t);
                e.pending[k] = false;
                e.pending_count -= 1;
                e.bound_dirty[j] = true;
            }
            Some(e.toggle[k] - e.local[j])
        };
        match m {
            Move::Add(i, j) if self.reaches(j, i) => None,
            Move::Add(i, j) | Move::Delete(i, j) => entry(self, i, j),
            Move::Reverse(i, j) => {
                let blocked = self
                    .dag
                    .children(i)
                    .iter()
                    .any(|&c| c != j && self.reaches(c, j));
                if blocked {
                    return None;
                }
                let deletion = entry(self, i, j)?;
                Some(deletion + entry(self, j, i)?)
            }
        }
    }

    /// Reverses the covered arc `a -> b` as [`Engine::apply`] does, but takes the two new
    /// columns from an earlier trial of the same arc with the same parents of `a` when
    /// there is one ([`Engine::remember_trial`]): entries are pure functions of their
    /// families, so the columns are the same, and an entry left pending there is computed
    /// when a move needs it ([`Engine::legal_delta`]).
    fn trial_reverse(&mut self, a: usize, b: usize) {
        let n = self.n;
        let Some(t) = self
            .trials
            .remove(&(a, b))
            .filter(|t| t.pa == self.dag.parents(a))
        else {
            self.apply(Move::Reverse(a, b));
            return;
        };
        self.hash = self.move_hash(Move::Reverse(a, b));
        self.local[b] = self.toggle[a * n + b];
        self.local[a] = self.toggle[b * n + a];
        Move::Reverse(a, b).apply(&mut self.dag);
        self.build_reach();
        self.set_column(a, &t.col_a);
        self.set_column(b, &t.col_b);
    }

    /// Keeps the columns of `a` and `b` of the trial reversal of `a -> b` (`pa`: `a`'s
    /// parents before it), for the next [`Engine::trial_reverse`] of that arc. The store
    /// is emptied when it would exceed [`TRIAL_ENTRIES`] entries (a speed bound only).
    fn remember_trial(&mut self, a: usize, b: usize, pa: &[usize]) {
        if (self.trials.len() + 1) * 2 * self.n > TRIAL_ENTRIES {
            self.trials.clear();
        }
        let trial = Trial {
            pa: pa.to_vec(),
            col_a: self.get_column(a),
            col_b: self.get_column(b),
        };
        self.trials.insert((a, b), trial);
    }

    /// Column `j` of the table: its entries and pending flags.
    fn get_column(&self, j: usize) -> Column {
        let n = self.n;
        Column {
            toggle: (0..n).map(|i| self.toggle[i * n + j]).collect(),
            pending: (0..n).map(|i| self.pending[i * n + j]).collect(),
        }
    }

    /// Sets column `j` of the table (keeping the pending count).
    fn set_column(&mut self, j: usize, c: &Column) {
        let n = self.n;
        for i in 0..n {
            let k = i * n + j;
            if self.pending[k] != c.pending[i] {
                if c.pending[i] {
                    self.pending_count += 1;
                } else {
                    self.pending_count -= 1;
                }
            }
            self.toggle[k] = c.toggle[i];
            self.pending[k] = c.pending[i];
        }
        self.bound_dirty[j] = true;
    }

    /// What a trial reversal of `a -> b` changes, to undo it without rescoring.
    fn save(&self, a: usize, b: usize) -> Saved {
        Saved {
            pa: self.dag.parents(a).to_vec(),
            cols: [(a, self.get_column(a)), (b, self.get_column(b))],
            local: [self.local[a], self.local[b]],
            dag: self.dag.clone(),
            reach: self.reach.clone(),
            hash: self.hash,
        }
    }

    /// Undoes a trial reversal. Entries the trial computed in other columns stay: they
    /// are the values of their families, whatever the DAG.
    fn restore(&mut self, s: Saved) {
        for (j, c) in &s.cols {
            self.set_column(*j, c);
        }
        self.local[s.cols[0].0] = s.local[0];
        self.local[s.cols[1].0] = s.local[1];
        self.dag = s.dag;
        self.reach = s.reach;
        self.hash = s.hash;
    }

    /// Tabu phase: returns the best DAG seen and its score.
    fn tabu(&mut self, ctx: &LearnContext, tr: &mut Tracker, p: &TabuParams) -> (Dag, f64) {
        let mut best = (self.dag.clone(), self.total());
        let mut list: VecDeque<u64> = VecDeque::with_capacity(p.tenure + 1);
        if p.tenure > 0 {
            list.push_back(self.hash);
        }
        let mut stale = 0;
        while stale < p.max_no_improve.max(1) && !ctx.cancelled() {
            let Some((m, _)) = self.best_move(Some(&list)) else {
                break;
            };
            self.apply(m);
            if p.tenure > 0 {
                list.push_back(self.hash);
                if list.len() > p.tenure {
                    list.pop_front();
                }
            }
            let s = self.total();
            if s > best.1 + improvement_epsilon(best.1) {
                best = (self.dag.clone(), s);
                stale = 0;
            } else {
                stale += 1;
            }
            tr.step(ctx, s);
        }
        best
    }
}

/// Largest number of table entries the store of trial reversals keeps (about 36 MB).
const TRIAL_ENTRIES: usize = 1 << 22;

/// One column of the delta table: its entries and pending flags.
struct Column {
    toggle: Vec<f64>,
    pending: Vec<bool>,
}

/// The two columns of a trial reversal of a covered arc `a -> b`.
struct Trial {
    /// `a`'s parents before the reversal (`b`'s were those plus `a`).
    pa: Vec<usize>,
    /// Column `a`, with `b` added to `a`'s parents.
    col_a: Column,
    /// Column `b`, with `a` removed from `b`'s parents.
    col_b: Column,
}

/// What a trial reversal changes in the engine, to undo it without rescoring.
struct Saved {
    pa: Vec<usize>,
    cols: [(usize, Column); 2],
    local: [f64; 2],
    dag: Dag,
    reach: Vec<u64>,
    hash: u64,
}

/// Checks a start DAG against the constraints and adds the required arcs.
fn prepare_start(ctx: &LearnContext, start: Option<&Dag>) -> Result<Dag> {
    let names = ctx.scorer.data().names();
    let required = ctx.constraints.required_dag().clone();
    let Some(s) = start else {
        return Ok(required);
    };
    if s.n() != ctx.n() {
        return Err(Error::inconsistent(format!(
            "start DAG has {} nodes but the data has {}",
            s.n(),
            ctx.n()
        )));
    }
    let mut d = s.clone();
    for &(a, b) in &ctx.constraints.required {
        d.try_add_edge(a, b).map_err(|e| e.named(names))?;
    }
    for (a, b) in d.edges() {
        if ctx.constraints.is_forbidden(a, b) {
            return Err(Error::inconsistent(format!(
                "start DAG has the forbidden arc {} -> {}",
                names[a], names[b]
            )));
        }
    }
    for v in 0..d.n() {
        if !ctx.constraints.parents_ok(d.parents(v).len()) {
            return Err(Error::inconsistent(format!(
                "start DAG gives {} {} parents, more than max-parents",
                names[v],
                d.parents(v).len()
            )));
        }
    }
    Ok(d)
}

fn finish(ctx: &LearnContext, dag: Dag, iterations: usize) -> LearnResult {
    let mut r = LearnResult::scored(ctx, dag);
    r.iterations = iterations;
    r
}

/// Hill climbing from `start` (checked and completed with the required arcs); `escape`
/// leaves local optima of single moves by a covered arc's reversal and a move (see the
/// module docs).
pub fn hill_climb_from(
    ctx: &LearnContext,
    start: Option<&Dag>,
    max_iter: Option<usize>,
    escape: bool,
) -> Result<LearnResult> {
    let start = prepare_start(ctx, start)?;
    let direct = direct_additions(ctx.scorer);
    let mut e = Engine::new(
        ctx.scorer,
        &ctx.constraints,
        start,
        zobrist(ctx.n()),
        direct,
    );
    let mut tr = Tracker {
        iterations: 0,
        best: f64::NEG_INFINITY,
    };
    e.climb(ctx, &mut tr, max_iter, escape);
    Ok(finish(ctx, e.dag, tr.iterations))
}

/// Search with restarts, shared by tabu and GS+MWST: `tabu` selects tabu search (else plain
/// hill climbing) for the first run and after each perturbation of the best DAG.
pub fn search_with_restarts(
    ctx: &LearnContext,
    start: Option<&Dag>,
    tabu: Option<&TabuParams>,
    restarts: usize,
    perturb_moves: usize,
) -> Result<LearnResult> {
    let direct = direct_additions(ctx.scorer);
    let start = prepare_start(ctx, start)?;
    let keys = zobrist(ctx.n());
    let mut tr = Tracker {
        iterations: 0,
        best: f64::NEG_INFINITY,
    };
    let run = |dag: Dag, tr: &mut Tracker| -> (Dag, f64) {
        let mut e = Engine::new(ctx.scorer, &ctx.constraints, dag, keys.clone(), direct);
        if let Some(p) = tabu {
            let (best, _) = e.tabu(ctx, tr, p);
            e = Engine::new(ctx.scorer, &ctx.constraints, best, keys.clone(), direct);
        }
        e.climb(ctx, tr, None, false);
        let s = e.total();
        (e.dag, s)
    };
    let mut best = run(start, &mut tr);
    let mut rng = rng_from_seed(ctx.seed);
    for _ in 0..restarts {
        if ctx.cancelled() {
            break;
        }
        let moves = if perturb_moves == 0 {
            (best.0.edge_count() / 2).max(2)
        } else {
            perturb_moves
        };
        let d = perturb_arcs(&best.0, &ctx.constraints, moves, &mut rng);
        let cand = run(d, &mut tr);
        if cand.1 > best.1 + improvement_epsilon(best.1) {
            best = cand;
        }
    }
    Ok(finish(ctx, best.0, tr.iterations))
}

/// Runs hill climbing.
pub fn learn_hc(ctx: &LearnContext, p: &Checked<HcParams>) -> Result<LearnResult> {
    hill_climb_from(ctx, p.start.as_ref(), p.max_iter, p.escape)
}

/// Runs tabu search (from the required arcs) with `p.restarts` perturbation restarts.
pub fn learn_tabu(ctx: &LearnContext, p: &Checked<TabuParams>) -> Result<LearnResult> {
    search_with_restarts(ctx, None, Some(p), p.restarts, p.perturb)
}

/// The registry's dispatch for hill climbing: `--start` (moved onto the internal order when
/// it has the data's size), `--max-iter`, `--no-escape`.
impl crate::learn::Params for HcParams {
    fn learn(ctx: &LearnContext, p: &Checked<Self>) -> Result<LearnResult> {
        learn_hc(ctx, p)
    }

    fn set(&mut self, o: Opt, v: &crate::learn::OptValue) -> Result<()> {
        match o {
            Opt::Start => self.start = Some(v.dag(o)?),
            Opt::MaxIter => self.max_iter = Some(v.count(o)?),
            Opt::NoEscape => self.escape = false,
            _ => {}
        }
        Ok(())
    }

    fn to_internal(&mut self, int: &crate::learn::order::Internal, _: &dyn Fn(usize) -> usize) {
        if let Some(d) = &mut self.start {
            if d.n() == int.order.len() {
                *d = int.dag_in(d);
            }
        }
    }
}

/// The registry's dispatch for tabu search: `--restarts`, `--perturb`, `--tenure`,
/// `--max-no-improve`.
impl crate::learn::Params for TabuParams {
    fn learn(ctx: &LearnContext, p: &Checked<Self>) -> Result<LearnResult> {
        learn_tabu(ctx, p)
    }

    fn set(&mut self, o: Opt, v: &crate::learn::OptValue) -> Result<()> {
        match o {
            Opt::Restarts => self.restarts = v.count(o)?,
            Opt::Perturb => self.perturb = v.count(o)?,
            Opt::Tenure => self.tenure = v.count(o)?,
            Opt::MaxNoImprove => self.max_no_improve = v.count(o)?,
            _ => {}
        }
        Ok(())
    }
}

/// `hc` in the learner registry ([`crate::learn::LEARNERS`]).
pub struct HcLearner;

impl Learner for HcLearner {
    fn name(&self) -> &'static str {
        "hc"
    }

    fn help(&self) -> &'static str {
        "greedy hill climbing with a covered-arc escape (--start, --max-iter, --no-escape)"
    }

    fn defaults(&self) -> Algo {
        Algo::Hc(HcParams::default())
    }

    fn accepts(&self, o: Opt) -> bool {
        matches!(
            o,
            Opt::Start | Opt::MaxIter | Opt::NoEscape | Opt::EnsembleRestarts
        )
    }

    fn start_run(&self, algo: Checked<Algo>, run: &RunStart) -> Result<LearnResult> {
        // A restart above 0 starts from a perturbation of the start DAG.
        let Algo::Hc(p) = &*algo else {
            return algo.learn_as_given(run.ctx);
        };
        if run.restart == 0 {
            return algo.learn_as_given(run.ctx);
        }
        let base = p.start.clone().unwrap_or_else(|| Dag::new(run.ctx.n()));
        let start = perturb(&base, &run.ctx.constraints, run.moves() * 2, &mut run.rng());
        algo.adjusted(|a| {
            if let Algo::Hc(p) = a {
                p.start = Some(start);
            }
        })
        .learn_as_given(run.ctx)
    }
}

/// `tabu` in the learner registry ([`crate::learn::LEARNERS`]).
pub struct TabuLearner;

impl Learner for TabuLearner {
    fn name(&self) -> &'static str {
        "tabu"
    }

    fn help(&self) -> &'static str {
        "tabu search with perturbation restarts (--tenure, --max-no-improve, --restarts, --perturb)"
    }

    fn defaults(&self) -> Algo {
        Algo::Tabu(TabuParams::default())
    }

    fn accepts(&self, o: Opt) -> bool {
        matches!(
            o,
            Opt::Restarts | Opt::Perturb | Opt::Tenure | Opt::MaxNoImprove | Opt::EnsembleRestarts
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::dataset::Dataset;
    use crate::score::ScoreKind;

    /// Random hard data: `n` nodes with 2-4 states, `rows` rows.
    fn random_data(n: usize, rows: usize, seed: u64) -> Dataset {
        let mut rng = rng_from_seed(seed);
        let card: Vec<usize> = (0..n).map(|_| rng.random_range(2..=4)).collect();
        let names = (0..n).map(|v| format!("X{v}")).collect();
        let states = card
            .iter()
            .map(|&r| (0..r).map(|s| format!("s{s}")).collect())
            .collect();
        let codes = card
            .iter()
            .map(|&r| (0..rows).map(|_| rng.random_range(0..r)).collect())
            .collect();
        Dataset::new(names, states, codes).unwrap()
    }

    /// A whole tabu search with restarts through a 16 KiB cache, which must evict, returns
    /// the same DAG and score bits as through an unbounded one. (The cache's own bound test
    /// is in `score::cache`; this one lives here so that `score` never imports `learn`.)
    #[test]
    fn a_bounded_cache_gives_the_same_search() {
        let d = crate::score::cache::tests::chain_data(500, 24);
        let cons = crate::learn::Constraints::default();
        let learn = |sc: &Scorer| {
            let ctx = LearnContext::new(sc, &cons).unwrap();
            crate::learn::Algo::from_name("tabu")
                .unwrap()
                .learn(&ctx)
                .unwrap()
        };
        let tiny = Scorer::with_cache_bytes(&d, ScoreKind::Bic, 16 << 10);
        let big = Scorer::with_cache_bytes(&d, ScoreKind::Bic, u64::MAX);
        let (x, y) = (learn(&tiny), learn(&big));
        assert_eq!(x.dag.edges(), y.dag.edges());
        assert_eq!(x.score.to_bits(), y.score.to_bits());
        assert!(x.dag.edge_count() > 5, "the search found structure");
        assert!(tiny.stats().bytes <= 16 << 10 && tiny.stats().evicted > 0);
        assert_eq!(big.stats().evicted, 0);
    }

    /// `legal_moves` gives exactly the list of asking the graph pair by pair, on random
    /// DAGs (dense and sparse) with constraints.
    #[test]
    fn legal_moves_are_the_pairwise_checks() {
        fn pairwise(dag: &Dag, cons: &Constraints) -> Vec<Move> {
            let n = dag.n();
            let mut out = Vec::new();
            for a in 0..n {
                for b in 0..n {
                    if a == b {
                        continue;
                    }
                    if dag.has_edge(a, b) {
                        if !cons.is_required(a, b) {
                            out.push(Move::Delete(a, b));
                            if !cons.is_forbidden(b, a)
                                && cons.parents_ok(dag.parents(a).len() + 1)
                                && dag.can_reverse_edge(a, b)
                            {
                                out.push(Move::Reverse(a, b));
                            }
                        }
                    } else if !cons.is_forbidden(a, b)
                        && cons.parents_ok(dag.parents(b).len() + 1)
                        && dag.can_add_edge(a, b)
                    {
                        out.push(Move::Add(a, b));
                    }
                }
            }
            out
        }
        let mut rng = rng_from_seed(5);
        for (n, arcs) in [(1, 0), (2, 1), (7, 12), (30, 60), (70, 400), (130, 300)] {
            let mut cons = Constraints {
                max_parents: Some(4),
                ..Default::default()
            };
            cons.forbidden.push((0, n - 1));
            let mut d = Dag::new(n);
            for _ in 0..arcs {
                let (a, b) = (rng.random_range(0..n), rng.random_range(0..n));
                let _ = d.try_add_edge(a, b);
            }
            if n > 2 {
                if let Some(&(a, b)) = d.edges().first() {
                    cons.required.push((a, b));
                }
            }
            let fast = legal_moves(&d, &cons);
            assert_eq!(fast, pairwise(&d, &cons), "n = {n}");
            let unconstrained = Constraints::default();
            assert_eq!(
                legal_moves(&d, &unconstrained),
                pairwise(&d, &unconstrained)
            );
            // And after random perturbing moves, which go through the same list.
            let p = perturb(&d, &unconstrained, 20, &mut rng);
            assert_eq!(
                legal_moves(&p, &cons),
                pairwise(&p, &cons),
                "perturbed, n = {n}"
            );
        }
    }

    /// The counted draw's moves are the list's, move for move, and so are whole perturbed
    /// walks with and without it, on random DAGs with and without a parent bound.
    #[test]
    fn counted_draws_are_the_listed_moves() {
        let mut rng = rng_from_seed(11);
        let mut checked = 0;
        for (n, arcs) in [
            (1, 0),
            (2, 1),
            (3, 3),
            (7, 12),
            (30, 60),
            (65, 150),
            (130, 300),
        ] {
            for max_parents in [None, Some(1), Some(3)] {
                let cons = Constraints {
                    max_parents,
                    ..Default::default()
                };
                let mut d = Dag::new(n);
                for _ in 0..arcs {
                    let (a, b) = (rng.random_range(0..n), rng.random_range(0..n));
                    if cons.parents_ok(d.parents(b).len() + 1) {
                        let _ = d.try_add_edge(a, b);
                    }
                }
                for step in 0..4 {
                    let legal = legal_moves(&d, &cons);
                    let c = MoveCounts::new(&d, &cons).expect("no arc constraints");
                    assert_eq!(
                        c.total,
                        legal.len(),
                        "n = {n}, {max_parents:?}, step {step}"
                    );
                    for (k, m) in legal.iter().enumerate() {
                        assert_eq!(c.nth(k), *m, "n = {n}, k = {k}");
                        checked += 1;
                    }
                    d = perturb(&d, &cons, 5, &mut rng);
                }
                let seed = rng.random::<u64>();
                let mut walks = Vec::new();
                for on in [false, true] {
                    set_counted_draws(on);
                    walks.push(perturb(&d, &cons, 40, &mut rng_from_seed(seed)));
                }
                set_counted_draws(true);
                assert_eq!(walks[0], walks[1], "n = {n}, {max_parents:?}");
            }
        }
        assert!(checked > 100_000, "{checked}");
        // Arc constraints take the listed path.
        let cons = Constraints {
            forbidden: vec![(0, 1)],
            ..Default::default()
        };
        assert!(MoveCounts::new(&Dag::new(3), &cons).is_none());
    }

    #[test]
    fn direct_counting_is_bit_identical_to_the_scorer() {
        let data = random_data(6, 500, 3);
        let cons = Constraints::default();
        let dag = Dag::from_edges(6, &[(0, 3), (4, 3), (1, 5), (2, 5), (4, 5)]).unwrap();
        for kind in [ScoreKind::Bic, ScoreKind::BDeu { ess: 1.0 }, ScoreKind::K2] {
            let scorer = Scorer::with_cache(&data, kind, false);
            let e = Engine::new(&scorer, &cons, dag.clone(), zobrist(6), true);
            let mut checked = 0;
            let mut pending = 0;
            for j in 0..6 {
                let (base, stride) = e.prefix(j).unwrap();
                for i in (0..6).filter(|&i| i != j && !dag.has_edge(i, j)) {
                    let mut ps = dag.parents(j).to_vec();
                    ps.push(i);
                    ps.sort_unstable();
                    let direct = e.add_direct(j, i, &base, stride).unwrap();
                    assert_eq!(direct.to_bits(), scorer.compute(j, &ps).to_bits());
                    // The search table holds the same values, except for the additions
                    // that close a cycle, which are left pending.
                    assert_eq!(e.pending[i * 6 + j], !e.needed(i, j));
                    if e.pending[i * 6 + j] {
                        pending += 1;
                    } else {
                        assert_eq!(e.toggle[i * 6 + j].to_bits(), direct.to_bits());
                    }
                    checked += 1;
                }
            }
            // Node 5 with parents {1, 2, 4} gets 0 and 3 inserted below and between them.
            assert_eq!(checked, 6 * 5 - 5);
            // 3 -> 0, 3 -> 4, 5 -> 1, 5 -> 2, 5 -> 4 close a cycle; 0 -> 3 and the others
            // are arcs, whose reversal entries are needed.
            assert_eq!(pending, 0);
            assert_eq!(e.pending_count, 0);
        }
    }

    /// A random network like `benches/random_bif.py`'s: node `k` has `2..=max_states`
    /// states and a number of parents drawn from `parents` among the 10 nodes before it;
    /// CPT rows are random distributions.
    fn random_net(
        n: usize,
        seed: u64,
        max_states: usize,
        parents: &[usize],
    ) -> crate::network::BayesNet {
        use crate::network::bayesnet::{BayesNet, Cpt, Variable};
        let mut rng = rng_from_seed(seed);
        let card: Vec<usize> = (0..n).map(|_| rng.random_range(2..=max_states)).collect();
        let vars = (0..n)
            .map(|k| {
                Variable::new(
                    format!("X{k}"),
                    (0..card[k]).map(|s| format!("s{s}")).collect(),
                )
            })
            .collect();
        let cpts = (0..n)
            .map(|k| {
                let mut pool: Vec<usize> = (k.saturating_sub(10)..k).collect();
                let want = parents[rng.random_range(0..parents.len())].min(pool.len());
                let mut ps = Vec::new();
                for _ in 0..want {
                    ps.push(pool.swap_remove(rng.random_range(0..pool.len())));
                }
                ps.sort_unstable();
                let q: usize = ps.iter().map(|&p| card[p]).product();
                let mut values = Vec::new();
                for _ in 0..q {
                    let w: Vec<f64> = (0..card[k]).map(|_| rng.random::<f64>() + 0.2).collect();
                    let t: f64 = w.iter().sum();
                    values.extend(w.iter().map(|x| x / t));
                }
                Cpt {
                    parents: ps,
                    values,
                }
            })
            .collect();
        BayesNet::new("random", vars, cpts).unwrap()
    }

    /// At a local optimum, for every covered arc: the trial reversal's restricted search
    /// ([`Engine::best_touching`]) finds the same improving move, with the same delta bits,
    /// as the full scan of [`Engine::best_move`] (and nothing improving when that finds
    /// none), with the columns counted directly or through the cache; a reused trial
    /// ([`Engine::trial_reverse`]) holds the values a fresh table has; and
    /// [`Engine::restore`] puts the table back. The improving moves found must include each
    /// kind the restricted search lists (additions into either end, deletions, reversals at
    /// the ends), so that leaving one out fails here.
    /// The pruned move selection chooses the full scan's move (same move, same delta bits)
    /// at every step of climbs from empty and perturbed starts, with and without a tabu
    /// list and after trial reversals and their undoing; constraints (forbidden arcs,
    /// max-parents) leave `-inf` entries. Hill climbing and tabu give the same DAG with
    /// pruning on and off, on 1 and 2 threads.
    #[test]
    fn pruned_move_selection_is_the_full_scan() {
        let mut steps = 0;
        for (nodes, rows, seed) in [(30, 2000, 5), (70, 4000, 6)] {
            let net = random_net(nodes, seed, 3, &[0, 1, 1, 2, 2, 3]);
            let data = crate::network::sample::sample(&net, rows, seed).unwrap();
            let scorer = Scorer::new(&data, ScoreKind::Bic);
            let cons = Constraints {
                forbidden: vec![(1, 2), (4, 3)],
                max_parents: Some(3),
                ..Default::default()
            };
            // Both kinds of column bounds (lever 5: additions from non-adjacent nodes only).
            let starts = [(0, 0), (1, nodes), (2, 3 * nodes)];
            let cases = [false, true]
                .into_iter()
                .flat_map(|t| starts.map(|s| (t, s)));
            for (tight, (start_seed, kicks)) in cases {
                set_addition_bounds(tight);
                let mut rng = rng_from_seed(start_seed);
                let start = perturb(&Dag::new(nodes), &cons, kicks, &mut rng);
                let mut e = Engine::new(&scorer, &cons, start, zobrist(nodes), false);
                let mut tabu = VecDeque::new();
                loop {
                    let scan = e.best_move_scan(None);
                    assert_eq!(
                        e.best_move_pruned(None).map(|(m, d)| (m, d.to_bits())),
                        scan.map(|(m, d)| (m, d.to_bits()))
                    );
                    let tabu_scan = e.best_move_scan(Some(&tabu));
                    assert_eq!(
                        e.best_move_pruned(Some(&tabu))
                            .map(|(m, d)| (m, d.to_bits())),
                        tabu_scan.map(|(m, d)| (m, d.to_bits()))
                    );
                    steps += 1;
                    let Some((m, d)) = scan else { break };
                    if d <= improvement_epsilon(e.total()) {
                        // At the optimum: a trial reversal and its undoing, checked once.
                        let Some((a, b)) =
                            e.dag.edges().into_iter().find(|&(a, b)| e.covered(a, b))
                        else {
                            break;
                        };
                        let saved = e.save(a, b);
                        e.trial_reverse(a, b);
                        let got = e.best_move_pruned(None).map(|(m, d)| (m, d.to_bits()));
                        let want = e.best_move_scan(None).map(|(m, d)| (m, d.to_bits()));
                        assert_eq!(got, want);
                        e.restore(saved);
                        let got = e.best_move_pruned(None).map(|(m, d)| (m, d.to_bits()));
                        let want = e.best_move_scan(None).map(|(m, d)| (m, d.to_bits()));
                        assert_eq!(got, want);
                        break;
                    }
                    // The chosen move's structure becomes tabu, as in tabu search.
                    tabu.push_back(e.move_hash(m));
                    e.apply(m);
                }
            }
            // Whole searches with the switch (the other tests see only a speed change).
            let ctx = LearnContext::new(&scorer, &cons).unwrap();
            let run = |threads: usize, on: bool| {
                set_move_pruning(on);
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .unwrap();
                let r = pool.install(|| {
                    let hc = learn_hc(&ctx, &HcParams::default().check().unwrap()).unwrap();
                    let tabu = learn_tabu(&ctx, &TabuParams::default().check().unwrap()).unwrap();
                    (hc.dag, hc.score.to_bits(), tabu.dag, tabu.score.to_bits())
                });
                set_move_pruning(true);
                r
            };
            set_addition_bounds(true);
            let want = run(1, false);
            assert!(want.0.edge_count() > 0);
            for threads in [1, 2] {
                for tight in [false, true] {
                    set_addition_bounds(tight);
                    assert!(run(threads, true) == want, "{threads} threads, {tight}");
                }
            }
            set_addition_bounds(true);
        }
        assert!(steps > 60, "{steps}");
    }

    #[test]
    #[expect(clippy::too_many_lines, reason = "a test scenario, read top to bottom")]
    fn trial_reversals_find_the_full_scans_move_and_undo_cleanly() {
        let cons = Constraints::default();
        let mut trials = 0;
        let mut kinds = std::collections::BTreeMap::new();
        let cases: Vec<(usize, usize, u64, usize)> = std::env::var("HC_CASES")
            .ok()
            .map(|v| {
                v.split(';')
                    .map(|c| {
                        let x: Vec<usize> = c.split(',').map(|t| t.parse().unwrap()).collect();
                        (x[0], x[1], x[2] as u64, x[3])
                    })
                    .collect()
            })
            .unwrap_or_else(|| {
                vec![
                    (60, 5000, 1, 3),
                    (60, 20000, 2, 3),
                    (80, 5000, 3, 3),
                    (80, 20000, 4, 3),
                ]
            });
        for (nodes, rows, seed, states) in cases {
            let net = random_net(nodes, seed, states, &[0, 1, 1, 2, 2, 3, 4]);
            let data = crate::network::sample::sample(&net, rows, seed).unwrap();
            for direct in [false, true] {
                let scorer = Scorer::with_cache(&data, ScoreKind::Bic, !direct);
                let ctx = LearnContext::new(&scorer, &cons).unwrap();
                let mut tr = Tracker {
                    iterations: 0,
                    best: f64::NEG_INFINITY,
                };
                let n = data.n();
                let mut e = Engine::new(&scorer, &cons, Dag::new(n), zobrist(n), direct);
                // Every local optimum on the escaping climb's path is checked.
                loop {
                    e.climb(&ctx, &mut tr, None, false);
                    e.fill_needed();
                    let (toggle, pending) = (e.toggle.clone(), e.pending.clone());
                    let (local, dag, reach, hash) =
                        (e.local.clone(), e.dag.clone(), e.reach.clone(), e.hash);
                    let tol = improvement_epsilon(e.total());
                    for (a, b) in dag.edges() {
                        if !e.covered(a, b) {
                            continue;
                        }
                        // The first round counts the new columns, the second reuses them.
                        for _round in 0..2 {
                            let saved = e.save(a, b);
                            e.trial_reverse(a, b);
                            let fast = e.best_touching(a, b, &saved.reach);
                            e.remember_trial(a, b, &saved.pa);
                            let cols = (e.get_column(a), e.get_column(b));
                            let full = e.best_move(None);
                            match (fast, full) {
                                (Some((m, d)), Some((fm, fd))) if fd > tol => {
                                    assert_eq!((m, d.to_bits()), (fm, fd.to_bits()), "{a} -> {b}");
                                    let kind = match m {
                                        Move::Add(_, j) if j == a => "add into the tail",
                                        Move::Add(_, j) if j == b => "add into the head",
                                        Move::Add(..) => "add made acyclic",
                                        Move::Delete(..) => "delete",
                                        Move::Reverse(_, j) if j == a || j == b => {
                                            "reverse into an end"
                                        }
                                        Move::Reverse(i, _) if i == a || i == b => {
                                            "reverse out of an end"
                                        }
                                        Move::Reverse(..) => "reverse made acyclic",
                                    };
                                    *kinds.entry(kind).or_insert(0) += 1;
                                }
                                (Some((_, d)), _) => assert!(d <= tol, "{a} -> {b}: {d}"),
                                (None, full) => assert!(full.is_none_or(|(_, d)| d <= tol)),
                            }
                            // Each computed entry is its family's score.
                            for (j, c) in [(a, &cols.0), (b, &cols.1)] {
                                for i in (0..n).filter(|&i| i != j && !c.pending[i]) {
                                    let mut ps = e.dag.parents(j).to_vec();
                                    match ps.binary_search(&i) {
                                        Ok(k) => {
                                            ps.remove(k);
                                        }
                                        Err(k) => ps.insert(k, i),
                                    }
                                    assert_eq!(
                                        c.toggle[i].to_bits(),
                                        scorer.compute(j, &ps).to_bits()
                                    );
                                }
                            }
                            e.restore(saved);
                            trials += 1;
                        }
                    }
                    // Entries the trials computed in other columns stay (they are the values of
                    // their families); everything the optimum had is back, bit for bit.
                    assert_eq!(
                        (&e.local, &e.dag, &e.reach, e.hash),
                        (&local, &dag, &reach, hash)
                    );
                    for k in 0..n * n {
                        if !pending[k] {
                            assert_eq!(e.toggle[k].to_bits(), toggle[k].to_bits());
                            assert!(!e.pending[k]);
                        }
                    }
                    assert_eq!(e.pending_count, e.pending.iter().filter(|&&p| p).count());
                    let total = e.total();
                    match e.best_escape() {
                        Some((r, m, d)) if d > improvement_epsilon(total) => {
                            e.apply(r);
                            e.apply(m);
                        }
                        _ => break,
                    }
                }
            }
        }
        assert!(trials > 100, "{trials} trials");
        for kind in ["add into the head", "delete"] {
            assert!(
                kinds.contains_key(kind),
                "no improving {kind} among {kinds:?}"
            );
        }
    }

    /// From random DAGs (not local optima), for every covered arc: every move that is legal
    /// after its reversal and was illegal before, or whose delta the reversal changed
    /// (scored by brute force on both DAGs), is among [`Engine::touching`]'s moves. This is
    /// what makes [`Engine::best_touching`] the full scan's answer at a local optimum.
    #[test]
    fn touching_lists_every_move_a_covered_reversal_changes() {
        let cons = Constraints::default();
        let mut rng = rng_from_seed(9);
        let mut changed = std::collections::BTreeMap::new();
        for (nodes, arcs, seed) in [(12, 25, 1), (20, 45, 2), (30, 60, 3), (70, 150, 4)] {
            let data = random_data(nodes, 400, seed);
            let scorer = Scorer::with_cache(&data, ScoreKind::Bic, true);
            let mut dag = Dag::new(nodes);
            for _ in 0..arcs {
                let (x, y) = (rng.random_range(0..nodes), rng.random_range(0..nodes));
                let _ = dag.try_add_edge(x, y);
            }
            let delta = |d: &Dag, m: Move| -> f64 {
                let mut t = d.clone();
                m.apply(&mut t);
                let fam = |d: &Dag, v: usize| scorer.compute(v, d.parents(v));
                match m {
                    Move::Add(_, j) | Move::Delete(_, j) => fam(&t, j) - fam(d, j),
                    Move::Reverse(i, j) => fam(&t, i) - fam(d, i) + fam(&t, j) - fam(d, j),
                }
            };
            let mut e = Engine::new(&scorer, &cons, dag.clone(), zobrist(nodes), false);
            for (a, b) in dag.edges() {
                if !e.covered(a, b) {
                    continue;
                }
                let before = legal_moves(&dag, &cons);
                let saved = e.save(a, b);
                e.trial_reverse(a, b);
                let cands = e.touching(a, b, &saved.reach);
                for m in legal_moves(&e.dag, &cons) {
                    let kind = if !before.contains(&m) {
                        "made legal"
                    } else if (delta(&e.dag, m) - delta(&dag, m)).abs() > 1e-9 {
                        "delta changed"
                    } else {
                        continue;
                    };
                    assert!(
                        cands.contains(&m),
                        "reversing {a} -> {b}: {m:?} ({kind}) not listed"
                    );
                    *changed
                        .entry((
                            kind,
                            format!("{m:?}").split('(').next().unwrap().to_string(),
                        ))
                        .or_insert(0) += 1;
                }
                e.restore(saved);
            }
        }
        // Each kind of change occurred, so leaving one out of `touching` fails above.
        for kind in [
            ("made legal", "Add"),
            ("made legal", "Reverse"),
            ("delta changed", "Add"),
            ("delta changed", "Delete"),
            ("delta changed", "Reverse"),
        ] {
            let kind = (kind.0, kind.1.to_string());
            assert!(changed.contains_key(&kind), "no {kind:?} among {changed:?}");
        }
    }

    #[test]
    fn cycle_closing_additions_wait_until_a_deletion_needs_them() {
        let data = random_data(4, 300, 5);
        let cons = Constraints::default();
        let dag = Dag::from_edges(4, &[(0, 1), (1, 2)]).unwrap();
        for direct in [false, true] {
            let scorer = Scorer::with_cache(&data, ScoreKind::Bic, false);
            let mut e = Engine::new(&scorer, &cons, dag.clone(), zobrist(4), direct);
            // 2 -> 0 closes 0 -> 1 -> 2 and is no reversal's half: pending. 1 -> 0 and
            // 2 -> 1 are the second halves of reversing 0 -> 1 and 1 -> 2: computed.
            assert!(e.pending[2 * 4]);
            assert!(!e.pending[4] && !e.pending[2 * 4 + 1]);
            assert_eq!(e.pending_count, 1);
            assert_eq!(e.toggle[4].to_bits(), scorer.compute(0, &[1]).to_bits());
            e.apply(Move::Delete(1, 2));
            assert_eq!(e.pending_count, 1);
            e.fill_needed();
            assert_eq!(e.pending_count, 0);
            assert_eq!(e.toggle[2 * 4].to_bits(), scorer.compute(0, &[2]).to_bits());
        }
    }
}
