//! BOSS, best order score search (Andrews, Ramsey, Sanchez-Romero, Camchong & Kummerfeld,
//! NeurIPS 2023), with grow-shrink trees and a backward equivalence search.
//!
//! **Orders.** A node order `π` defines a DAG: each node's parents are chosen among its
//! predecessors by its grow-shrink tree (below), and the order's score is the sum of those
//! local scores. The search moves one node at a time to its best position: for each node `x`
//! of the order (in the order as it stands when the pass begins), every position allowed by
//! the required arcs is scored and `x` moves to the best one if that beats its current place
//! by more than [`improvement_epsilon`]; passes repeat until one moves nothing. With `π'` the
//! order without `x`, the score of `x` at position `i` is
//! `Σ_{k<i} A_k + V_i + Σ_{k≥i} B_k`, where `A_k` / `B_k` is the trace of `π'[k]` with
//! prefix `π'[..k]` without / with `x`, and `V_i` the trace of `x` with prefix `π'[..i]`; a
//! node before `x`'s current place already has its `A_k`, one after it its `B_k`, so a move
//! costs `2n` traces. The traces of different nodes run in parallel.
//!
//! **Grow-shrink trees.** Each node `v` has a tree whose root is its set of required
//! parents. A tree node stands for a parent set `S`. A trace with a prefix walks down from
//! the root: at each tree node it adds the prefix variable `w` (not `v`, not a forbidden
//! `w -> v`) whose `s(v, S ∪ {w})` is highest, ties to the smallest index, if that beats
//! `s(v, S)`; when none does, the reached set is *shrunk* (once, cached at the node): the
//! parent whose removal improves the score most is removed while one does (required parents
//! stay). A tree node keeps every extension score it has computed, improving ones sorted best
//! first, and scores a candidate only when a trace's prefix first holds it, so a variable that
//! no prefix reaching the node contains is never scored there (the authors' Tetrad
//! implementation scores every candidate when a node is first reached and skips those a
//! prefix through the node cannot hold: the same choices, found with more scores). Prefixes
//! are bitsets, built once per order or move for every position. The trees are shared by
//! every move, pass and start of a run, so a trace is mostly a walk over cached choices;
//! local scores come from the shared [`Scorer`] cache, a tree node's new candidates through
//! [`Scorer::local_adding`] (one family's cells shared by those candidates), in parallel.
//! Max-parents stops growing at the bound.
//!
//! **BES.** When the passes converge, the order's DAG goes through a backward equivalence
//! search ([`ges::backward_from`], GES's backward phase with its constraint rules). If a
//! topological order of the result (the one closest to the current order) scores higher as
//! an order, the order search resumes from it (the loop of the authors' implementation); at
//! the end the best order's DAG goes through BES once more, and the result is that class
//! ([`ges::class_result`]): its DAG honouring the constraints, with the class's undirected
//! edges in [`LearnResult::undirected`], as GES reports.
//!
//! **Starts.** The first start is the run's order itself, i.e. the seeded, name-based
//! internal order ([`crate::learn::order`]); starts `2..=K` ([`BossParams::starts`],
//! default 3: one start often ends in a poorer local optimum of the order space) are
//! random orders drawn from the run's seed. Every order is first made to respect the required
//! arcs (a stable topological sort). The best final score is kept; ties keep the earlier
//! start.
//!
//! **Exactness and ties.** Order scores are summed in fixed point (multiples of 2⁻⁴⁰ in an
//! `i128`), so two positions made of the same families score exactly alike, whatever the
//! order of summation; a move needs more than the improvement epsilon, ties among the best
//! positions go to the smallest position, and a node whose current place is within the
//! epsilon of the best does not move. Every trace is a pure function of the tree path, so
//! neither the thread count nor the order in which traces run changes a result.
//!
//! Kept in one file (the search, the trees and the parameters) so that it moves as a unit
//! when the learners get their own trait.

use crate::learn::checked::Checked;
use crate::learn::learner::Learner;
use crate::learn::learner::Opt;
use crate::learn::Algo;
use std::sync::{Mutex, MutexGuard, OnceLock};

use rand::seq::SliceRandom;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::learn::ges;
use crate::learn::hill_climb::improvement_epsilon;
use crate::learn::{Constraints, LearnContext, LearnResult};
use crate::network::cpdag::cpdag;
use crate::network::dag::Dag;
use crate::rng::rng_from_seed;
use crate::score::Scorer;
use crate::{Error, Result};

/// The most starts a run may ask for.
pub const MAX_STARTS: usize = 10_000;

/// Parameters of BOSS.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BossParams {
    /// Initial orders searched; the best result is kept. The first is the run's seeded
    /// internal order, the others random orders from the seed. The default, 3, is what the
    /// ALARM goal of issue 25 needed: one start reaches the true DAG's BIC on 3 of its 7
    /// samples, three on all 7, in about twice one start's time, since later starts walk
    /// the trees the first grew (`bnlab experiment alarm`, benches/EXPERIMENTS.md).
    pub starts: usize,
    /// Run the backward equivalence search after the order search (default on, as in the
    /// paper); off returns the best order's DAG.
    pub bes: bool,
}

impl Default for BossParams {
    fn default() -> Self {
        BossParams {
            starts: 3,
            bes: true,
        }
    }
}

impl BossParams {
    /// Checks the parameters before learning: `starts` in `1..=MAX_STARTS`.
    pub fn check(&self) -> Result<Checked<Self>> {
        if self.starts == 0 || self.starts > MAX_STARTS {
            return Err(Error::param(
                "boss",
                "starts",
                self.starts,
                format!("1 to {MAX_STARTS}"),
            ));
        }
        Ok(Checked::assume_checked(self.clone()))
    }
}

/// Scale of the fixed-point order scores: local scores are rounded once to multiples of
/// 2⁻⁴⁰ (about 1e-12), so sums of up to millions of scores of magnitude 1e9 stay exact in an
/// `i128`. Written here rather than with [`crate::score::sum::OrderFreeSum`] because the
/// search adds and subtracts prefix and suffix sums, which that accumulator does not offer.
const SCALE: f64 = (1u64 << 40) as f64;

/// A local score in fixed point (saturating for non-finite values).
fn fx(x: f64) -> i128 {
    (x * SCALE) as i128
}

/// Candidates of one tree node scored per batch ([`Scorer::local_adding_many`]), the unit
/// of a grow's parallel work.
const GROW_BATCH: usize = 16;

/// A set of nodes as a bitset (`n.div_ceil(64)` words).
type Bits = Vec<u64>;

fn bits_with(n: usize, members: impl IntoIterator<Item = usize>) -> Bits {
    let mut b = vec![0u64; n.div_ceil(64).max(1)];
    for v in members {
        b[v / 64] |= 1 << (v % 64);
    }
    b
}

fn has(b: &[u64], v: usize) -> bool {
    b[v / 64] >> (v % 64) & 1 == 1
}

/// A trace's prefix: the predecessors of a position as a bitset, plus possibly one more
/// node (the node being moved, when a node after it is traced with it in its prefix).
#[derive(Clone, Copy)]
struct Prefix<'a> {
    bits: &'a [u64],
    extra: Option<usize>,
}

impl Prefix<'_> {
    fn contains(&self, v: usize) -> bool {
        has(self.bits, v) || self.extra == Some(v)
    }

    /// Word `i` of the set.
    fn word(&self, i: usize) -> u64 {
        let mut w = self.bits[i];
        if let Some(x) = self.extra {
            if x / 64 == i {
                w |= 1 << (x % 64);
            }
        }
        w
    }
}

/// A node of a grow-shrink tree: a parent set (its path from the root), its local score,
/// the improving one-parent extensions scored so far (best first) and which candidates
/// those scores cover, its children and, once shrunk, its shrunk set.
#[derive(Debug)]
struct GstNode {
    score: f64,
    /// The parent set of the path (the required parents, then each branch taken).
    parents: Box<[u32]>,
    /// The candidates scored here, and the parents themselves (never candidates).
    scored: Bits,
    /// The scored extensions that beat `score`: (score, variable), best first, ties by
    /// variable.
    branches: Vec<(f64, u32)>,
    /// The children created: (variable added, node).
    children: Vec<(u32, u32)>,
    shrunk: Option<(Box<[u32]>, f64)>,
}

/// The grow-shrink tree of one node `v` (see the module docs).
#[derive(Debug)]
struct Tree {
    v: usize,
    /// Required parents of `v`: the root's set, never removed by a shrink.
    required: Vec<usize>,
    /// Which `w` may be added as a parent (not `v`, not forbidden, not required).
    candidate: Bits,
    /// Number of nodes.
    n: usize,
    /// Max-parents bound.
    max: usize,
    nodes: Vec<GstNode>,
}

impl Tree {
    fn new(sc: &Scorer, cons: &Constraints, v: usize) -> Tree {
        let n = sc.n();
        let mut required: Vec<usize> = cons
            .required
            .iter()
            .filter(|&&(_, b)| b == v)
            .map(|&(a, _)| a)
            .collect();
        required.sort_unstable();
        required.dedup();
        let candidate = bits_with(
            n,
            (0..n).filter(|&w| {
                w != v && !cons.is_forbidden(w, v) && required.binary_search(&w).is_err()
            }),
        );
        let mut t = Tree {
            v,
            required: required.clone(),
            candidate,
            n,
            max: cons.max_parents.unwrap_or(usize::MAX),
            nodes: Vec::new(),
        };
        t.push_node(
            sc.local(v, &required),
            required.iter().map(|&p| p as u32).collect(),
        );
        t
    }

    fn push_node(&mut self, score: f64, parents: Vec<u32>) -> u32 {
        let scored = bits_with(self.n, parents.iter().map(|&p| p as usize));
        self.nodes.push(GstNode {
            score,
            parents: parents.into_boxed_slice(),
            scored,
            branches: Vec::new(),
            children: Vec::new(),
            shrunk: None,
        });
        (self.nodes.len() - 1) as u32
    }

    /// Scores the extensions of tree node `node` by the candidates of the prefix not
    /// scored there yet (in parallel: this is where BOSS spends its time; each score is a
    /// pure function of the family, so the order of scoring changes nothing).
    fn grow(&mut self, sc: &Scorer, node: u32, prefix: Prefix) {
        let nd = &self.nodes[node as usize];
        let mut todo = Vec::new();
        for (i, (&c, &done)) in self.candidate.iter().zip(&nd.scored).enumerate() {
            let mut w = prefix.word(i) & c & !done;
            while w != 0 {
                todo.push(i * 64 + w.trailing_zeros() as usize);
                w &= w - 1;
            }
        }
        if todo.is_empty() {
            return;
        }
        let parents: Vec<usize> = nd.parents.iter().map(|&p| p as usize).collect();
        let pos = parents.len();
        let col = OnceLock::new();
        // In batches of candidates, each counted in one pass over the family's cells
        // ([`Scorer::local_adding_many`], the same bits as one by one).
        let adds: Vec<(usize, usize)> = todo.iter().map(|&w| (w, pos)).collect();
        let mut scores = vec![f64::NAN; adds.len()];
        adds.par_chunks(GROW_BATCH)
            .zip(scores.par_chunks_mut(GROW_BATCH))
            .for_each(|(a, out)| sc.local_adding_many(self.v, &parents, a, &col, out));
        let nd = &mut self.nodes[node as usize];
        for (&w, s) in todo.iter().zip(scores) {
            nd.scored[w / 64] |= 1 << (w % 64);
            if s > nd.score {
                nd.branches.push((s, w as u32));
            }
        }
        nd.branches
            .sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    }

    /// Shrinks the tree node `node`: removes the parent whose removal improves the score
    /// most while one does (required parents stay).
    fn shrink(&mut self, sc: &Scorer, node: u32) {
        let mut parents: Vec<usize> = self.nodes[node as usize]
            .parents
            .iter()
            .map(|&p| p as usize)
            .collect();
        parents.sort_unstable();
        let mut cur = self.nodes[node as usize].score;
        loop {
            let mut best: Option<(usize, f64)> = None;
            for i in 0..parents.len() {
                if self.required.binary_search(&parents[i]).is_ok() {
                    continue;
                }
                let mut rest = parents.clone();
                rest.remove(i);
                let s = sc.local(self.v, &rest);
                if s > best.map_or(cur, |b| b.1) {
                    best = Some((i, s));
                }
            }
            let Some((i, s)) = best else { break };
            parents.remove(i);
            cur = s;
        }
        let set = parents.iter().map(|&p| p as u32).collect();
        self.nodes[node as usize].shrunk = Some((set, cur));
    }

    /// The trace of a prefix: from the root, the prefix variable whose addition scores
    /// highest is added (ties to the smallest index) while one improves the score, then the
    /// reached set is shrunk. The shrunk parents and their local score.
    #[expect(clippy::expect_used, reason = "trace_node shrinks the node it returns")]
    fn trace(&mut self, sc: &Scorer, prefix: Prefix) -> (&[u32], f64) {
        let node = self.trace_node(sc, prefix);
        let (set, score) = self.nodes[node as usize]
            .shrunk
            .as_ref()
            .expect("shrunk by trace_node");
        (set, *score)
    }

    /// [`Tree::trace`]'s walk: the tree node it ends at (shrunk). That node's parent set is
    /// the trace's *path*: a prefix that differs from this one by a node off the path, added
    /// or removed, has the same trace when the node is removed (every choice of the walk
    /// was the first improving branch in the prefix, and the removed node was none of them).
    fn trace_node(&mut self, sc: &Scorer, prefix: Prefix) -> u32 {
        let mut node = 0u32;
        loop {
            if self.nodes[node as usize].parents.len() >= self.max {
                break;
            }
            self.grow(sc, node, prefix);
            let nd = &self.nodes[node as usize];
            // Every candidate of the prefix is scored here now, so the first improving
            // branch in the prefix is the best improving prefix variable.
            let Some(&(s, w)) = nd.branches.iter().find(|b| prefix.contains(b.1 as usize)) else {
                break;
            };
            node = match nd.children.iter().find(|c| c.0 == w) {
                Some(&(_, c)) => c,
                None => {
                    let mut set = nd.parents.to_vec();
                    set.push(w);
                    let c = self.push_node(s, set);
                    self.nodes[node as usize].children.push((w, c));
                    c
                }
            };
        }
        if self.nodes[node as usize].shrunk.is_none() {
            self.shrink(sc, node);
        }
        node
    }

    /// The fixed-point score of tree node `node`'s shrunk set (a node [`Tree::trace_node`]
    /// returned).
    #[expect(
        clippy::expect_used,
        reason = "a node trace_node returned is shrunk there"
    )]
    fn shrunk_fx(&self, node: u32) -> i128 {
        fx(self.nodes[node as usize]
            .shrunk
            .as_ref()
            .expect("a traced node is shrunk")
            .1)
    }

    /// Whether `w` is on the path of tree node `node` (in its parent set).
    fn on_path(&self, node: u32, w: usize) -> bool {
        self.nodes[node as usize].parents.contains(&(w as u32))
    }
}

/// The prefixes of every position of `order` as bitsets: `out[k]` holds `order[..k]`.
fn prefixes(order: &[usize], n: usize) -> Vec<Bits> {
    let mut out = Vec::with_capacity(order.len() + 1);
    let mut cur = bits_with(n, []);
    out.push(cur.clone());
    for &v in order {
        cur[v / 64] |= 1 << (v % 64);
        out.push(cur.clone());
    }
    out
}

/// A topological order of the graph given by `parents` that keeps the nodes of `order` in
/// their order wherever the arcs allow (Kahn's algorithm, the earliest ready node of `order`
/// first).
fn stable_topological(order: &[usize], parents: &dyn Fn(usize) -> Vec<usize>) -> Vec<usize> {
    let n = order.len();
    let mut pos = vec![0usize; n];
    for (k, &v) in order.iter().enumerate() {
        pos[v] = k;
    }
    let mut children = vec![Vec::new(); n];
    let mut missing = vec![0usize; n];
    for v in 0..n {
        for p in parents(v) {
            children[p].push(v);
            missing[v] += 1;
        }
    }
    let mut ready: std::collections::BinaryHeap<std::cmp::Reverse<usize>> = (0..n)
        .filter(|&v| missing[v] == 0)
        .map(|v| std::cmp::Reverse(pos[v]))
        .collect();
    let mut out = Vec::with_capacity(n);
    while let Some(std::cmp::Reverse(k)) = ready.pop() {
        let v = order[k];
        out.push(v);
        for &c in &children[v] {
            missing[c] -= 1;
            if missing[c] == 0 {
                ready.push(std::cmp::Reverse(pos[c]));
            }
        }
    }
    out
}

/// Every node's trace under an order: its fixed-point score, the tree node the trace ends
/// at, and that node's parent set (the trace's path, [`Tree::trace_node`]) as a bitset, so
/// that a move can tell without the tree which traces the move cannot change.
#[derive(Debug, Clone, PartialEq)]
struct Current {
    score: Vec<i128>,
    node: Vec<u32>,
    path: Vec<Bits>,
}

/// Whether [`Search::move_node`] reuses the traces a move cannot change (the default) or
/// traces every position and node again; the same traces either way, so this only
/// changes speed (for benchmarks).
static REUSE_TRACES: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(true);

/// Sets whether BOSS's moves reuse the traces they cannot change (`true`, the default);
/// results are the same either way.
#[doc(hidden)]
pub fn set_trace_reuse(on: bool) {
    REUSE_TRACES.store(on, std::sync::atomic::Ordering::Relaxed);
}

/// The search state of one run: the trees, shared by all its moves and starts.
struct Search<'a, 'b> {
    ctx: &'a LearnContext<'b>,
    p: &'a BossParams,
    trees: Vec<Mutex<Tree>>,
    req_parents: Vec<Vec<usize>>,
    req_children: Vec<Vec<usize>>,
    /// Moves made over the whole run.
    moves: usize,
    /// BES deletions over the whole run.
    deletions: usize,
}

/// One start's outcome.
struct Found {
    dag: Dag,
    score: f64,
    undirected: Vec<(usize, usize)>,
    order: Vec<usize>,
}

impl Search<'_, '_> {
    fn tree(&self, v: usize) -> MutexGuard<'_, Tree> {
        self.trees[v].lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The fixed-point trace score of `u` with the prefix `prefix`, and the tree node the
    /// trace ends at.
    fn trace(&self, u: usize, prefix: Prefix) -> (i128, u32) {
        let mut t = self.tree(u);
        let node = t.trace_node(self.ctx.scorer, prefix);
        (t.shrunk_fx(node), node)
    }

    /// The path of tree node `node` of `u`'s tree as a bitset.
    fn path(&self, u: usize, node: u32) -> Bits {
        let t = self.tree(u);
        bits_with(
            self.trees.len(),
            t.nodes[node as usize].parents.iter().map(|&p| p as usize),
        )
    }

    /// Every node's trace under `order`, indexed by node.
    fn scores(&self, order: &[usize]) -> Current {
        let pre = prefixes(order, order.len());
        let by_pos: Vec<(i128, u32, Bits)> = order
            .par_iter()
            .enumerate()
            .map(|(k, &u)| {
                let p = Prefix {
                    bits: &pre[k],
                    extra: None,
                };
                let (s, node) = self.trace(u, p);
                (s, node, self.path(u, node))
            })
            .collect();
        let n = order.len();
        let mut out = Current {
            score: vec![0; n],
            node: vec![0; n],
            path: vec![Vec::new(); n],
        };
        for (&u, (s, node, path)) in order.iter().zip(by_pos) {
            out.score[u] = s;
            out.node[u] = node;
            out.path[u] = path;
        }
        out
    }

    /// The DAG of `order`: each node's traced parents among its predecessors.
    fn dag(&self, order: &[usize]) -> Result<Dag> {
        let pre = prefixes(order, order.len());
        let mut d = Dag::new(order.len());
        for (k, &u) in order.iter().enumerate() {
            let parents: Vec<usize> = {
                let mut t = self.tree(u);
                let p = Prefix {
                    bits: &pre[k],
                    extra: None,
                };
                let (set, _) = t.trace(self.ctx.scorer, p);
                set.iter().map(|&p| p as usize).collect()
            };
            d.try_set_parents(u, &parents)
                .map_err(|e| Error::internal(format!("boss: an order's DAG: {e}")))?;
        }
        Ok(d)
    }

    /// Moves `x` to its best position in `order` if that improves the order's score by
    /// more than the epsilon; `cur` holds every node's trace score under `order` and is
    /// updated. Returns whether `x` moved.
    #[expect(clippy::expect_used, reason = "callers pass a node of `order`")]
    #[expect(
        clippy::too_many_lines,
        reason = "not split yet (issue 31 §8): the move's trace reuse and its scan share the order's traces"
    )]
    fn move_node(&self, order: &mut Vec<usize>, cur: &mut Current, x: usize) -> bool {
        let j = order
            .iter()
            .position(|&v| v == x)
            .expect("x is in the order");
        let rest: Vec<usize> = order.iter().copied().filter(|&v| v != x).collect();
        let m = rest.len();
        let mut pos = vec![usize::MAX; order.len()];
        for (k, &u) in rest.iter().enumerate() {
            pos[u] = k;
        }
        let lo = self.req_parents[x]
            .iter()
            .map(|&p| pos[p] + 1)
            .max()
            .unwrap_or(0);
        let hi = self.req_children[x]
            .iter()
            .map(|&c| pos[c])
            .min()
            .unwrap_or(m);
        let pre = prefixes(&rest, order.len());
        let p = |k: usize, extra: Option<usize>| Prefix {
            bits: &pre[k],
            extra,
        };
        let reuse = REUSE_TRACES.load(std::sync::atomic::Ordering::Relaxed);
        type Traced = (i128, u32);
        let (v, ab): (Vec<Traced>, Vec<(Traced, Traced)>) = rayon::join(
            // From the longest prefix down: the first trace scores each tree node on its
            // path for every candidate in one parallel batch, and the shorter prefixes
            // after it find most of their candidates scored. Upwards, each position would
            // add one candidate to the root's batch, scored alone. Either way the scores
            // computed and the traces are the same. Going down removes `rest[i]` from the
            // prefix: off the last trace's path, it cannot change the trace, which is kept.
            || {
                let sc = self.ctx.scorer;
                let mut t = self.tree(x);
                let mut v: Vec<Traced> = Vec::with_capacity(hi + 1 - lo);
                let mut last: Option<u32> = None;
                for i in (lo..=hi).rev() {
                    let node = match last {
                        Some(node) if reuse && !t.on_path(node, rest[i]) => node,
                        _ => t.trace_node(sc, p(i, None)),
                    };
                    last = Some(node);
                    v.push((t.shrunk_fx(node), node));
                }
                v.reverse();
                v
            },
            // A node before `x` traces with `x` added to its prefix; one after it, with `x`
            // removed, which leaves its trace as it is unless `x` is on its path.
            || {
                rest.par_iter()
                    .enumerate()
                    .map(|(k, &u)| {
                        let now = (cur.score[u], cur.node[u]);
                        if k < j {
                            (now, self.trace(u, p(k, Some(x))))
                        } else if reuse && !has(&cur.path[u], x) {
                            (now, now)
                        } else {
                            (self.trace(u, p(k, None)), now)
                        }
                    })
                    .collect()
            },
        );
        // total(i) = Σ_{k<i} A_k + V_i + Σ_{k≥i} B_k
        let mut suffix = vec![0i128; m + 1];
        for k in (0..m).rev() {
            suffix[k] = suffix[k + 1].saturating_add(ab[k].1 .0);
        }
        let mut prefix = 0i128;
        let mut here = None;
        let mut best: Option<(usize, i128)> = None;
        for i in 0..=m {
            if i >= lo && i <= hi {
                let t = prefix.saturating_add(v[i - lo].0).saturating_add(suffix[i]);
                if i == j {
                    here = Some(t);
                }
                if best.is_none_or(|b| t > b.1) {
                    best = Some((i, t));
                }
            }
            if i < m {
                prefix = prefix.saturating_add(ab[i].0 .0);
            }
        }
        let (Some(here), Some((i, t))) = (here, best) else {
            return false;
        };
        let eps = fx(improvement_epsilon(here as f64 / SCALE));
        if t <= here.saturating_add(eps) {
            return false;
        }
        // The new traces; a node whose trace ends elsewhere gets that node's path.
        let mut set = |u: usize, (s, node): Traced| {
            cur.score[u] = s;
            if cur.node[u] != node || cur.path[u].is_empty() {
                cur.node[u] = node;
                cur.path[u] = self.path(u, node);
            }
        };
        for (k, &u) in rest.iter().enumerate() {
            set(u, if k < i { ab[k].0 } else { ab[k].1 });
        }
        set(x, v[i - lo]);
        order.clear();
        order.extend_from_slice(&rest[..i]);
        order.push(x);
        order.extend_from_slice(&rest[i..]);
        true
    }

    /// Passes over the order until one moves nothing (or the run is cancelled).
    fn passes(&mut self, order: &mut Vec<usize>, cur: &mut Current) {
        loop {
            let mut moved = false;
            for x in order.clone() {
                if self.ctx.cancelled() {
                    return;
                }
                if self.move_node(order, cur, x) {
                    moved = true;
                    self.moves += 1;
                    self.ctx
                        .report(self.moves + self.deletions, total(&cur.score));
                }
            }
            if !moved {
                return;
            }
        }
    }

    /// BES from the DAG of `order`: the class reached, or `None` when BES is off, the run
    /// is cancelled or the start class does not honour the constraints.
    fn bes(&mut self, order: &[usize]) -> Result<Option<LearnResult>> {
        if !self.p.bes || self.ctx.cancelled() {
            return Ok(None);
        }
        let d = self.dag(order)?;
        let Some((class, steps)) = ges::backward_from(self.ctx, &d) else {
            return Ok(None);
        };
        self.deletions += steps;
        Ok(Some(ges::class_result(self.ctx, &class, steps)))
    }

    /// Searches from `init` (see the module docs) and returns the result of this start.
    fn start(&mut self, init: &[usize]) -> Result<Found> {
        let req = &self.req_parents;
        let mut order = stable_topological(init, &|v| req[v].clone());
        let mut cur = self.scores(&order);
        // The BES result of the current order, once the passes have converged.
        let bes = loop {
            self.passes(&mut order, &mut cur);
            let Some(r) = self.bes(&order)? else {
                break None;
            };
            let next = stable_topological(&order, &|v| r.dag.parents(v).to_vec());
            let next_cur = self.scores(&next);
            let (a, b) = (total_fx(&cur.score), total_fx(&next_cur.score));
            if b <= a.saturating_add(fx(improvement_epsilon(a as f64 / SCALE))) {
                break Some(r);
            }
            order = next;
            cur = next_cur;
        };
        let found = match bes {
            Some(r) => {
                let order = stable_topological(&order, &|v| r.dag.parents(v).to_vec());
                Found {
                    score: r.score,
                    dag: r.dag,
                    undirected: r.undirected,
                    order,
                }
            }
            None => {
                let dag = self.dag(&order)?;
                let score = self.ctx.scorer.total(&dag);
                // Without BES the class is still reported when it honours the constraints:
                // the DAG is one of its members.
                let undirected = if self.ctx.cancelled() {
                    Vec::new()
                } else {
                    ges::constrained_extension(&cpdag(&dag), &self.ctx.constraints)
                        .map(|(_, p)| p.undirected_edges())
                        .unwrap_or_default()
                };
                Found {
                    dag,
                    score,
                    undirected,
                    order,
                }
            }
        };
        Ok(found)
    }
}

fn total_fx(cur: &[i128]) -> i128 {
    cur.iter().fold(0i128, |a, &b| a.saturating_add(b))
}

fn total(cur: &[i128]) -> f64 {
    total_fx(cur) as f64 / SCALE
}

/// Runs BOSS.
pub fn learn(ctx: &LearnContext, p: &Checked<BossParams>) -> Result<LearnResult> {
    let n = ctx.n();
    let cons = &ctx.constraints;
    let mut req_parents = vec![Vec::new(); n];
    let mut req_children = vec![Vec::new(); n];
    for &(a, b) in &cons.required {
        req_parents[b].push(a);
        req_children[a].push(b);
    }
    let trees = (0..n)
        .into_par_iter()
        .map(|v| Mutex::new(Tree::new(ctx.scorer, cons, v)))
        .collect();
    let mut s = Search {
        ctx,
        p,
        trees,
        req_parents,
        req_children,
        moves: 0,
        deletions: 0,
    };
    let mut rng = rng_from_seed(ctx.seed ^ 0xB055_0DE5);
    let mut init: Vec<usize> = (0..n).collect();
    let mut best: Option<Found> = None;
    for k in 0..p.starts {
        if k > 0 {
            if ctx.cancelled() {
                break;
            }
            init.shuffle(&mut rng);
        }
        let f = s.start(&init)?;
        if best.as_ref().is_none_or(|b| fx(f.score) > fx(b.score)) {
            best = Some(f);
        }
    }
    let best = best.ok_or_else(|| Error::bad_param("boss: starts must be at least 1"))?;
    ctx.report(s.moves + s.deletions, best.score);
    Ok(LearnResult {
        dag: best.dag,
        score: best.score,
        order: Some(best.order),
        undirected: best.undirected,
        iterations: s.moves + s.deletions,
    })
}

/// The registry's dispatch for BOSS: `--starts`, `--no-bes`.
impl crate::learn::Params for BossParams {
    fn learn(ctx: &LearnContext, p: &Checked<Self>) -> Result<LearnResult> {
        learn(ctx, p)
    }

    fn set(&mut self, o: Opt, v: &crate::learn::OptValue) -> Result<()> {
        match o {
            Opt::Starts => self.starts = v.count(o)?,
            Opt::NoBes => self.bes = false,
            _ => {}
        }
        Ok(())
    }
}

/// `boss` in the learner registry ([`crate::learn::LEARNERS`]).
pub struct BossLearner;

impl Learner for BossLearner {
    fn name(&self) -> &'static str {
        "boss"
    }

    fn help(&self) -> &'static str {
        "best order score search with grow-shrink trees, then BES (the default)"
    }

    fn defaults(&self) -> Algo {
        Algo::Boss(BossParams::default())
    }

    fn accepts(&self, o: Opt) -> bool {
        matches!(o, Opt::Starts | Opt::NoBes | Opt::EnsembleRestarts)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::dataset::Dataset;
    use crate::learn::Algo;
    use crate::network::bif::read_bif;
    use crate::network::sample::sample;
    use crate::score::ScoreKind;
    use std::sync::atomic::AtomicBool;

    /// `pos[v]` = the place of `v` in `order`.
    fn positions(order: &[usize]) -> Vec<usize> {
        let mut pos = vec![0; order.len()];
        for (k, &v) in order.iter().enumerate() {
            pos[v] = k;
        }
        pos
    }

    fn net_data(name: &str, rows: usize, seed: u64) -> Dataset {
        let path = format!("{}/data/networks/{name}.bif", env!("CARGO_MANIFEST_DIR"));
        sample(&read_bif(path).unwrap(), rows, seed).unwrap()
    }

    fn search<'a, 'b>(ctx: &'a LearnContext<'b>, p: &'a BossParams) -> Search<'a, 'b> {
        let n = ctx.n();
        let mut req_parents = vec![Vec::new(); n];
        let mut req_children = vec![Vec::new(); n];
        for &(a, b) in &ctx.constraints.required {
            req_parents[b].push(a);
            req_children[a].push(b);
        }
        Search {
            ctx,
            p,
            trees: (0..n)
                .map(|v| Mutex::new(Tree::new(ctx.scorer, &ctx.constraints, v)))
                .collect(),
            req_parents,
            req_children,
            moves: 0,
            deletions: 0,
        }
    }

    /// Greedy grow-shrink on a prefix, from scratch (no tree, no exclusions): add the best
    /// improving prefix variable while one improves, then remove the best improving parent
    /// while one does; ties to the smallest index.
    fn greedy(sc: &Scorer, cons: &Constraints, v: usize, prefix: &[usize]) -> (Vec<usize>, f64) {
        let required: Vec<usize> = cons
            .required
            .iter()
            .filter(|a| a.1 == v)
            .map(|a| a.0)
            .collect();
        let mut s = required.clone();
        let mut cur = sc.local(v, &s);
        loop {
            if !cons.parents_ok(s.len() + 1) {
                break;
            }
            let mut best: Option<(usize, f64)> = None;
            for &w in prefix {
                if w == v || s.contains(&w) || cons.is_forbidden(w, v) {
                    continue;
                }
                let mut t = s.clone();
                t.push(w);
                let x = sc.local(v, &t);
                if x > best.map_or(cur, |b| b.1) || (best.is_some_and(|b| x == b.1 && w < b.0)) {
                    best = Some((w, x));
                }
            }
            let Some((w, x)) = best else { break };
            s.push(w);
            cur = x;
        }
        s.sort_unstable();
        loop {
            let mut best: Option<(usize, f64)> = None;
            for i in 0..s.len() {
                if required.contains(&s[i]) {
                    continue;
                }
                let mut t = s.clone();
                t.remove(i);
                let x = sc.local(v, &t);
                if x > best.map_or(cur, |b| b.1) {
                    best = Some((i, x));
                }
            }
            let Some((i, x)) = best else { break };
            s.remove(i);
            cur = x;
        }
        (s, cur)
    }

    /// A tree's trace is greedy grow-shrink over the prefix, for many random prefixes
    /// sharing one tree (so later traces walk what earlier ones grew), with and without
    /// constraints.
    #[test]
    fn traces_are_greedy_grow_shrink_on_the_prefix() {
        let d = net_data("sachs", 3000, 3);
        let n = d.n();
        let cons_list = [
            Constraints::default(),
            Constraints {
                forbidden: vec![(1, 0), (4, 2), (8, 9)],
                required: vec![(3, 0), (7, 2)],
                max_parents: Some(2),
            },
        ];
        let mut rng = rng_from_seed(9);
        let mut traced = 0;
        for kind in [ScoreKind::Bic, ScoreKind::BDeu { ess: 1.0 }] {
            let sc = Scorer::new(&d, kind);
            for cons in &cons_list {
                let mut trees: Vec<Tree> = (0..n).map(|v| Tree::new(&sc, cons, v)).collect();
                for _ in 0..300 {
                    let mut perm: Vec<usize> = (0..n).collect();
                    perm.shuffle(&mut rng);
                    let len = rand::Rng::random_range(&mut rng, 0..n);
                    let v = perm[n - 1];
                    let mut prefix = perm[..len].to_vec();
                    for &(a, b) in &cons.required {
                        if b == v && !prefix.contains(&a) {
                            prefix.push(a);
                        }
                    }
                    let bits = bits_with(n, prefix.iter().copied());
                    let p = Prefix {
                        bits: &bits,
                        extra: None,
                    };
                    let (set, score) = trees[v].trace(&sc, p);
                    let got: Vec<usize> = set.iter().map(|&p| p as usize).collect();
                    let (want, wscore) = greedy(&sc, cons, v, &prefix);
                    assert_eq!(got, want, "node {v}, prefix {prefix:?}");
                    assert_eq!(score.to_bits(), wscore.to_bits());
                    traced += 1;
                }
            }
        }
        assert_eq!(traced, 1200);
    }

    /// After the passes, the incremental scores equal a fresh scoring of the order, and no
    /// single move (any node to any position allowed by the required arcs) scores more, by
    /// brute force over every move.
    #[test]
    fn passes_end_at_a_local_optimum_of_single_moves() {
        let mut moved = 0;
        for (name, rows, cons) in [
            ("asia", 4000, Constraints::default()),
            ("sachs", 3000, Constraints::default()),
            (
                "sachs",
                3000,
                Constraints {
                    forbidden: vec![(2, 3)],
                    required: vec![(5, 1), (1, 9)],
                    max_parents: Some(3),
                },
            ),
        ] {
            let d = net_data(name, rows, 5);
            let sc = Scorer::new(&d, ScoreKind::Bic);
            let ctx = LearnContext::new(&sc, &cons).unwrap();
            let p = BossParams::default();
            let mut s = search(&ctx, &p);
            let n = d.n();
            let mut order: Vec<usize> = (0..n).collect();
            order.shuffle(&mut rng_from_seed(rows as u64));
            let req = s.req_parents.clone();
            order = stable_topological(&order, &|v| req[v].clone());
            let mut cur = s.scores(&order);
            s.passes(&mut order, &mut cur);
            moved += s.moves;
            // Scores, end nodes and paths, with the reused traces: as traced afresh.
            assert_eq!(cur, s.scores(&order), "{name}: incremental scores");
            let here = total_fx(&cur.score);
            let eps = fx(improvement_epsilon(here as f64 / SCALE));
            for x in 0..n {
                let rest: Vec<usize> = order.iter().copied().filter(|&v| v != x).collect();
                for i in 0..=rest.len() {
                    let mut o = rest.clone();
                    o.insert(i, x);
                    let valid = cons.required.iter().all(|&(a, b)| {
                        o.iter().position(|&v| v == a) < o.iter().position(|&v| v == b)
                    });
                    if valid {
                        assert!(
                            total_fx(&s.scores(&o).score) <= here + eps,
                            "{name}: moving {x} to {i} improves"
                        );
                    }
                }
            }
            let dag = s.dag(&order).unwrap();
            assert!(cons.satisfied_by(&dag));
            // The order's score is its DAG's (up to the fixed point's rounding per term).
            assert!((fx(sc.total(&dag)) - here).abs() <= 2 * n as i128);
        }
        assert!(
            moved > 3,
            "the shuffled orders were never improved: {moved} moves"
        );
    }

    /// On small networks with plenty of data BOSS reaches the global BIC optimum that exact
    /// search proves.
    #[test]
    fn reaches_the_exact_optimum_on_small_networks() {
        for (name, rows) in [
            ("cancer", 2000),
            ("earthquake", 2000),
            ("asia", 5000),
            ("survey", 3000),
        ] {
            for seed in 0..3 {
                let d = net_data(name, rows, seed);
                let sc = Scorer::new(&d, ScoreKind::Bic);
                let cons = Constraints::default();
                let mut ctx = LearnContext::new(&sc, &cons).unwrap();
                ctx.seed = seed;
                let exact = Algo::from_name("exact").unwrap().learn(&ctx).unwrap();
                let boss = Algo::Boss(BossParams::default()).learn(&ctx).unwrap();
                let eps = improvement_epsilon(exact.score);
                assert!(
                    boss.score >= exact.score - eps,
                    "{name} seed {seed}: boss {} < exact {}",
                    boss.score,
                    exact.score
                );
            }
        }
    }

    /// BES never lowers the score, more starts never lower it, a run is deterministic, and
    /// the thread count changes nothing.
    #[test]
    fn bes_starts_and_threads() {
        let d = net_data("child", 2000, 4);
        let sc = Scorer::new(&d, ScoreKind::Bic);
        let cons = Constraints::default();
        let mut ctx = LearnContext::new(&sc, &cons).unwrap();
        ctx.seed = 7;
        let run = |p: BossParams, threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| Algo::Boss(p).learn(&ctx).unwrap())
        };
        let one = run(BossParams::default(), 1);
        let two = run(BossParams::default(), 2);
        assert_eq!(one, two);
        let plain = run(
            BossParams {
                bes: false,
                ..Default::default()
            },
            2,
        );
        assert!(one.score >= plain.score);
        let more = run(
            BossParams {
                starts: 4,
                ..Default::default()
            },
            2,
        );
        assert!(more.score >= one.score);
        assert_eq!(
            more,
            run(
                BossParams {
                    starts: 4,
                    ..Default::default()
                },
                1
            )
        );
        // The reported order is a topological order of the DAG.
        let order = one.order.clone().unwrap();
        let pos = positions(&order);
        assert!(one.dag.edges().iter().all(|&(a, b)| pos[a] < pos[b]));
    }

    /// The counting levers of issue 30 §2 (a column's empty blocks skipped, wide
    /// families' candidates counted in one batch of row passes) change no result: the same
    /// DAG, class and BIC bits with them off and on, on 1 and 2 threads.
    #[test]
    fn counting_levers_change_no_result() {
        let d = net_data("alarm", 5000, 4);
        let cons = Constraints::default();
        let mut seen = Vec::new();
        for on in [false, true] {
            for threads in [1, 2] {
                crate::score::bitsets::set_block_skip(on);
                crate::score::cache::set_row_batch(on);
                let sc = Scorer::new(&d, ScoreKind::Bic);
                let mut ctx = LearnContext::new(&sc, &cons).unwrap();
                ctx.seed = 3;
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .unwrap();
                let r = pool.install(|| Algo::Boss(BossParams::default()).learn(&ctx).unwrap());
                seen.push((
                    r.dag.clone(),
                    r.score.to_bits(),
                    r.undirected.clone(),
                    r.iterations,
                ));
            }
        }
        crate::score::bitsets::set_block_skip(true);
        crate::score::cache::set_row_batch(true);
        assert!(
            seen.windows(2).all(|w| w[0] == w[1]),
            "a lever changed the result"
        );
        assert!(seen[0].0.edge_count() > 30);
    }

    #[test]
    fn a_cancelled_run_returns_a_valid_dag_at_once() {
        let d = net_data("child", 1000, 2);
        let sc = Scorer::new(&d, ScoreKind::Bic);
        let cons = Constraints::default();
        let stop = AtomicBool::new(true);
        let mut ctx = LearnContext::new(&sc, &cons).unwrap();
        ctx.cancel = Some(&stop);
        let r = learn(
            &ctx,
            &BossParams {
                starts: 50,
                bes: true,
            }
            .check()
            .unwrap(),
        )
        .unwrap();
        assert_eq!(r.iterations, 0);
        assert_eq!(r.dag.n(), d.n());
        assert!((r.score - sc.total(&r.dag)).abs() < 1e-6 * r.score.abs());
    }

    #[test]
    fn check_refuses_zero_and_too_many_starts() {
        for starts in [0, MAX_STARTS + 1] {
            let e = BossParams { starts, bes: true }.check().unwrap_err();
            assert_eq!(e.kind(), crate::ErrorKind::BadParameter);
        }
        assert!(BossParams::default().check().is_ok());
    }
}
