//! Order search: a beam search over node orders scored by K2 (the thesis's BIC-guided tree
//! search over K2 orders).
//!
//! An order is built node by node. A prefix is extended by each remaining node, whose
//! parents are its greedy K2 parent set among the prefix
//! ([`k2_parents`], honouring forbidden and required arcs and
//! max-parents); an extension is scored by the sum of its nodes' local scores. After each
//! level the best [`OrderSearchParams::beam`] prefixes are kept. With
//! [`OrderSearchParams::depth`] `d > 0` a candidate is ranked, before pruning, by the score
//! it reaches after `d` further greedy levels (each adding the best single next node).
//!
//! Two prefixes over the same node *set* have the same possible futures (a node's K2
//! parents depend only on the set of its predecessors), so of those only the better one is
//! kept; a beam at least as wide as the largest level (`C(n, n/2)`) is therefore exact: it
//! returns a best K2 order over all `n!` orders.
//!
//! The result is never worse than K2 on the *baseline order*: the data's column order
//! (moved only as far as required arcs demand: the lowest-index placeable node first). A
//! narrow beam can otherwise end below it, since early levels rank prefixes by parentless
//! (marginal) scores; the baseline costs `n` K2 parent choices.
//!
//! A node with a required parent is only placed after that parent. Ties are broken
//! deterministically (higher rank, then higher score, then lexicographically smaller
//! order; among greedy look-ahead steps, the lower node index). The K2 parent sets are
//! memoised per (node, predecessor set) and computed in parallel; both are pure functions,
//! so the result does not depend on the thread count.

use crate::learn::checked::Checked;
use crate::learn::learner::Learner;
use crate::learn::learner::Opt;
use crate::learn::Algo;
use std::collections::HashMap;
use std::hash::BuildHasher;
use std::sync::Mutex;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::learn::k2::k2_parents;
use crate::learn::{LearnContext, LearnResult};
use crate::network::dag::Dag;
use crate::{Error, Result};

/// Parameters of order search.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OrderSearchParams {
    /// Prefixes kept after each level (at least 1).
    pub beam: usize,
    /// Greedy look-ahead levels used to rank candidates before pruning (0 = rank by the
    /// candidate's own score).
    pub depth: usize,
}

impl Default for OrderSearchParams {
    fn default() -> Self {
        OrderSearchParams { beam: 5, depth: 0 }
    }
}

impl OrderSearchParams {
    /// Checks the parameters before learning: a beam of at least 1.
    pub fn check(&self) -> Result<Checked<Self>> {
        if self.beam == 0 {
            return Err(Error::param("order-search", "beam", 0, "at least 1"));
        }
        crate::learn::hill_climb::check_budget("order-search", "beam", self.beam)?;
        Ok(Checked::assume_checked(self.clone()))
    }
}

/// A node set as a bitset.
type Set = Box<[u64]>;

fn words(n: usize) -> usize {
    n.div_ceil(64).max(1)
}

fn has(set: &[u64], v: usize) -> bool {
    set[v / 64] >> (v % 64) & 1 == 1
}

fn with(set: &[u64], v: usize) -> Set {
    let mut s: Set = set.into();
    s[v / 64] |= 1 << (v % 64);
    s
}

/// One memo shard: (node, predecessor set) to (K2 parents, local score).
type Shard = Mutex<HashMap<(usize, Set), (Vec<usize>, f64)>>;

/// Memoised K2 parent sets per (node, predecessor set), sharded for parallel use.
struct Memo<'c, 'a> {
    ctx: &'c LearnContext<'a>,
    shards: Vec<Shard>,
    hasher: std::collections::hash_map::RandomState,
    /// Required parents of each node.
    required: Vec<Vec<usize>>,
}

const SHARDS: usize = 16;

impl<'c, 'a> Memo<'c, 'a> {
    /// Whether `v` may be placed after the nodes of `set` (all its required parents in it).
    fn placeable(&self, set: &[u64], v: usize) -> bool {
        !has(set, v) && self.required[v].iter().all(|&u| has(set, u))
    }

    /// The K2 parents of `v` among `set` and their local score.
    fn k2(&self, v: usize, set: &[u64]) -> (Vec<usize>, f64) {
        let key = (v, Set::from(set));
        let shard = &self.shards[(self.hasher.hash_one(&key) as usize) % SHARDS];
        if let Some(hit) = shard.lock().unwrap_or_else(|e| e.into_inner()).get(&key) {
            return hit.clone();
        }
        let n = self.ctx.n();
        let candidates: Vec<usize> = (0..n).filter(|&u| has(set, u)).collect();
        let r = k2_parents(self.ctx.scorer, &self.ctx.constraints, v, &candidates);
        shard
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .insert(key, r.clone());
        r
    }

    /// Score after `d` greedy levels from a prefix (set, score); each level adds the
    /// placeable node with the best K2 local score (lowest index on ties).
    fn lookahead(&self, set: &[u64], score: f64, d: usize) -> f64 {
        let n = self.ctx.n();
        let mut set: Set = set.into();
        let mut score = score;
        for _ in 0..d {
            let mut pick: Option<(usize, f64)> = None;
            for v in 0..n {
                if !self.placeable(&set, v) {
                    continue;
                }
                let (_, s) = self.k2(v, &set);
                if pick.is_none_or(|(_, b)| s > b) {
                    pick = Some((v, s));
                }
            }
            match pick {
                Some((v, s)) => {
                    set = with(&set, v);
                    score += s;
                }
                None => break,
            }
        }
        score
    }
}

/// One prefix of an order.
#[derive(Debug, Clone)]
struct Prefix {
    order: Vec<usize>,
    set: Set,
    score: f64,
}

/// Runs order search.
pub fn learn(ctx: &LearnContext, p: &Checked<OrderSearchParams>) -> Result<LearnResult> {
    let n = ctx.n();
    let names = ctx.scorer.data().names();
    let required_dag = ctx.constraints.required_dag();
    let memo = Memo {
        ctx,
        shards: (0..SHARDS).map(|_| Mutex::new(HashMap::new())).collect(),
        hasher: std::collections::hash_map::RandomState::new(),
        required: (0..n).map(|v| required_dag.parents(v).to_vec()).collect(),
    };
    let mut beam = vec![Prefix {
        order: Vec::new(),
        set: vec![0u64; words(n)].into_boxed_slice(),
        score: 0.0,
    }];
    let mut evaluated = 0usize;
    for level in 0..n {
        if ctx.cancelled() {
            break;
        }
        // All placeable extensions of all kept prefixes.
        let ext: Vec<(usize, usize)> = beam
            .iter()
            .enumerate()
            .flat_map(|(i, pre)| {
                let memo = &memo;
                (0..n)
                    .filter(move |&v| memo.placeable(&pre.set, v))
                    .map(move |v| (i, v))
            })
            .collect();
        evaluated += ext.len();
        let scored: Vec<Prefix> = ext
            .par_iter()
            .map(|&(i, v)| {
                let pre = &beam[i];
                let (_, s) = memo.k2(v, &pre.set);
                let mut order = pre.order.clone();
                order.push(v);
                Prefix {
                    order,
                    set: with(&pre.set, v),
                    score: pre.score + s,
                }
            })
            .collect();
        // Keep the best prefix per node set.
        let mut by_set: HashMap<Set, Prefix> = HashMap::new();
        for c in scored {
            match by_set.get(&c.set) {
                Some(old) if !better(c.score, &c.order, old.score, &old.order) => {}
                _ => {
                    by_set.insert(c.set.clone(), c);
                }
            }
        }
        let cands: Vec<Prefix> = by_set.into_values().collect();
        let mut ranked: Vec<(f64, Prefix)> = if p.depth > 0 && level + 1 < n {
            cands
                .into_par_iter()
                .map(|c| (memo.lookahead(&c.set, c.score, p.depth), c))
                .collect()
        } else {
            cands.into_iter().map(|c| (c.score, c)).collect()
        };
        ranked.sort_by(|(ra, a), (rb, b)| {
            rb.total_cmp(ra)
                .then(b.score.total_cmp(&a.score))
                .then_with(|| a.order.cmp(&b.order))
        });
        ranked.truncate(p.beam);
        beam = ranked.into_iter().map(|(_, c)| c).collect();
        ctx.report(level + 1, beam[0].score);
    }
    // Best prefix (complete unless cancelled; then completed like the baseline).
    let mut best = beam.swap_remove(0);
    complete(&memo, &mut best);
    let mut baseline = Prefix {
        order: Vec::new(),
        set: vec![0u64; words(n)].into_boxed_slice(),
        score: 0.0,
    };
    complete(&memo, &mut baseline);
    if baseline.score > best.score {
        best = baseline;
    }
    let mut dag = Dag::new(n);
    let mut placed: Set = vec![0u64; words(n)].into_boxed_slice();
    for &v in &best.order {
        let (parents, _) = memo.k2(v, &placed);
        dag.try_set_parents(v, &parents)
            .map_err(|e| e.named(names))?;
        placed = with(&placed, v);
    }
    let mut res = LearnResult::scored(ctx, dag);
    res.order = Some(best.order);
    res.iterations = evaluated;
    Ok(res)
}

/// Completes a prefix by appending the lowest-index placeable node until all are placed,
/// updating its score.
fn complete(memo: &Memo, pre: &mut Prefix) {
    let n = memo.ctx.n();
    while pre.order.len() < n {
        let Some(v) = (0..n).find(|&v| memo.placeable(&pre.set, v)) else {
            break;
        };
        pre.score += memo.k2(v, &pre.set).1;
        pre.order.push(v);
        pre.set = with(&pre.set, v);
    }
}

/// Whether (score a, order a) beats (score b, order b): higher score, then smaller order.
fn better(sa: f64, oa: &[usize], sb: f64, ob: &[usize]) -> bool {
    match sa.total_cmp(&sb) {
        std::cmp::Ordering::Greater => true,
        std::cmp::Ordering::Less => false,
        std::cmp::Ordering::Equal => oa < ob,
    }
}

/// The registry's dispatch for order search: `--beam`, `--depth`.
impl crate::learn::Params for OrderSearchParams {
    fn learn(ctx: &LearnContext, p: &Checked<Self>) -> Result<LearnResult> {
        learn(ctx, p)
    }

    fn set(&mut self, o: Opt, v: &crate::learn::OptValue) -> Result<()> {
        match o {
            Opt::Beam => self.beam = v.count(o)?,
            Opt::Depth => self.depth = v.count(o)?,
            _ => {}
        }
        Ok(())
    }
}

/// `order-search` in the learner registry ([`crate::learn::LEARNERS`]).
pub struct OrderSearchLearner;

impl Learner for OrderSearchLearner {
    fn name(&self) -> &'static str {
        "order-search"
    }

    fn help(&self) -> &'static str {
        "beam search over K2 orders (--beam, --depth)"
    }

    fn defaults(&self) -> Algo {
        Algo::OrderSearch(OrderSearchParams::default())
    }

    fn accepts(&self, o: Opt) -> bool {
        matches!(o, Opt::Beam | Opt::Depth)
    }
}
