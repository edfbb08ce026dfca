//! K2 (Cooper & Herskovits 1992): for a node order, each node greedily takes the predecessor
//! that most improves its local score, until no addition helps or max-parents is reached.
//!
//! The order is given, or by default the breadth-first order of the MWST from a root
//! ([`mwst_tree`]). A given order must put the tail of every required arc before its head
//! (else an error); the default order is adjusted to do so by a stable topological sort of
//! the required arcs (each node keeps its MWST position unless a required parent must come
//! first). Any score works, since only local scores are compared.

use crate::learn::checked::Checked;
use crate::learn::learner::Opt;
use crate::learn::learner::{Learner, RunStart};
use crate::learn::Algo;
use serde::{Deserialize, Serialize};

use crate::learn::mwst::{check_root, mwst_tree};
use crate::learn::{Constraints, LearnContext, LearnResult};
use crate::network::dag::Dag;
use crate::score::Scorer;
use crate::{Error, Result};

/// Parameters of K2.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct K2Params {
    /// Node order (a permutation of all nodes); default: the MWST order from `root`.
    pub order: Option<Vec<usize>>,
    /// Root of the MWST giving the default order (default node 0); ignored with `order`.
    pub root: Option<usize>,
}

impl K2Params {
    /// Checks the parameters before learning: an order lists no node twice (that it lists
    /// every node of the data, and only those, is checked against the data when learning).
    pub fn check(&self) -> Result<Checked<Self>> {
        if let Some(order) = &self.order {
            let mut seen = std::collections::BTreeSet::new();
            if let Some(v) = order.iter().find(|&&v| !seen.insert(v)) {
                return Err(Error::param(
                    "k2",
                    "order",
                    format!("{order:?}"),
                    format!("each node once (node index {v} is listed twice)"),
                ));
            }
        }
        Ok(Checked::assume_checked(self.clone()))
    }
}

/// Greedy K2 parent selection for `v` among `candidates` (its predecessors in an order).
/// Required parents (among the candidates) are always taken first; forbidden ones never.
/// Returns the sorted parent set and its local score.
pub fn k2_parents(
    scorer: &Scorer,
    constraints: &Constraints,
    v: usize,
    candidates: &[usize],
) -> (Vec<usize>, f64) {
    let mut parents: Vec<usize> = candidates
        .iter()
        .copied()
        .filter(|&c| constraints.is_required(c, v))
        .collect();
    parents.sort_unstable();
    let mut best = scorer.local(v, &parents);
    loop {
        if !constraints.parents_ok(parents.len() + 1) {
            break;
        }
        let mut pick: Option<(usize, f64)> = None;
        for &c in candidates {
            if parents.contains(&c) || constraints.is_forbidden(c, v) {
                continue;
            }
            let mut trial = parents.clone();
            trial.push(c);
            let s = scorer.local(v, &trial);
            if s > best && pick.is_none_or(|(_, b)| s > b) {
                pick = Some((c, s));
            }
        }
        match pick {
            Some((c, s)) => {
                parents.push(c);
                parents.sort_unstable();
                best = s;
            }
            None => break,
        }
    }
    (parents, best)
}

/// Checks that `order` is a permutation of `0..n` whose positions put every required arc
/// forward.
pub fn check_order(order: &[usize], constraints: &Constraints, names: &[String]) -> Result<()> {
    let n = names.len();
    let mut pos = vec![usize::MAX; n];
    for (i, &v) in order.iter().enumerate() {
        if v >= n {
            return Err(Error::inconsistent(format!(
                "order names node index {v}, out of range ({n} nodes)"
            )));
        }
        // A node listed twice is refused by `K2Params::check` (a `ParamError` on `order`),
        // the one duplicate check; here a duplicate can only mean a node left out, which
        // the check below names.
        pos[v] = i;
    }
    if let Some(v) = (0..n).find(|&v| pos[v] == usize::MAX) {
        return Err(Error::inconsistent(format!(
            "order does not list node {} (an order must list every node once)",
            names[v]
        )));
    }
    for &(a, b) in &constraints.required {
        if pos[a] > pos[b] {
            return Err(Error::inconsistent(format!(
                "order puts {} before {}, against the required arc {} -> {}",
                names[b], names[a], names[a], names[b]
            )));
        }
    }
    Ok(())
}

/// Reorders `order` minimally so that every arc of `required` goes forward: a stable
/// topological sort that always emits the earliest ready node of `order`.
pub fn respect_required(order: &[usize], required: &Dag) -> Vec<usize> {
    let n = required.n();
    let mut pos = vec![0; n];
    for (i, &v) in order.iter().enumerate() {
        pos[v] = i;
    }
    let mut indeg: Vec<usize> = (0..n).map(|v| required.parents(v).len()).collect();
    let mut ready: std::collections::BinaryHeap<std::cmp::Reverse<(usize, usize)>> = (0..n)
        .filter(|&v| indeg[v] == 0)
        .map(|v| std::cmp::Reverse((pos[v], v)))
        .collect();
    let mut out = Vec::with_capacity(n);
    while let Some(std::cmp::Reverse((_, v))) = ready.pop() {
        out.push(v);
        for &c in required.children(v) {
            indeg[c] -= 1;
            if indeg[c] == 0 {
                ready.push(std::cmp::Reverse((pos[c], c)));
            }
        }
    }
    out
}

/// Runs K2; the result carries the order used in `order`. On cancel, nodes not yet placed
/// keep no parents.
pub fn learn(ctx: &LearnContext, p: &Checked<K2Params>) -> Result<LearnResult> {
    let names = ctx.scorer.data().names();
    let required = ctx.constraints.required_dag();
    let order = match &p.order {
        Some(o) => {
            check_order(o, &ctx.constraints, names)?;
            o.clone()
        }
        None => {
            let root = check_root(ctx.scorer, p.root)?;
            let (_, o) = mwst_tree(ctx.scorer, &ctx.constraints, root);
            respect_required(&o, required)
        }
    };
    let mut dag = Dag::new(ctx.n());
    let mut placed = 0;
    for (i, &v) in order.iter().enumerate() {
        if ctx.cancelled() {
            break;
        }
        let (ps, _) = k2_parents(ctx.scorer, &ctx.constraints, v, &order[..i]);
        dag.try_set_parents(v, &ps).map_err(|e| e.named(names))?;
        placed += 1;
        ctx.report(placed, ctx.scorer.total(&dag));
    }
    let mut r = LearnResult::scored(ctx, dag);
    r.order = Some(order);
    r.iterations = placed;
    Ok(r)
}

/// The registry's dispatch for K2: `--root`, `--order`, both node indices.
impl crate::learn::Params for K2Params {
    fn learn(ctx: &LearnContext, p: &Checked<Self>) -> Result<LearnResult> {
        learn(ctx, p)
    }

    fn set(&mut self, o: Opt, v: &crate::learn::OptValue) -> Result<()> {
        match o {
            Opt::Root => self.root = Some(v.node(o)?),
            Opt::Order => self.order = Some(v.nodes(o)?),
            _ => {}
        }
        Ok(())
    }

    fn to_internal(&mut self, _: &crate::learn::order::Internal, node: &dyn Fn(usize) -> usize) {
        self.root = self.root.map(node);
        if let Some(o) = &mut self.order {
            o.iter_mut().for_each(|v| *v = node(*v));
        }
    }
}

/// `k2` in the learner registry ([`crate::learn::LEARNERS`]).
pub struct K2Learner;

impl Learner for K2Learner {
    fn name(&self) -> &'static str {
        "k2"
    }

    fn help(&self) -> &'static str {
        "K2 over a node order (--order, else the MWST order from --root)"
    }

    fn defaults(&self) -> Algo {
        Algo::K2(K2Params::default())
    }

    fn accepts(&self, o: Opt) -> bool {
        matches!(
            o,
            Opt::Root | Opt::Order | Opt::EnsembleRoots | Opt::EnsembleRestarts
        )
    }

    fn start_run(&self, algo: Checked<Algo>, run: &RunStart) -> Result<LearnResult> {
        // The run's root; a restart above 0 a shuffled order (a permutation keeps the
        // parameters checked).
        let n = run.ctx.n();
        let mut rng = run.rng();
        algo.adjusted(|a| {
            if let Algo::K2(p) = a {
                p.root = run.root.or(p.root);
                if run.restart > 0 {
                    let mut order: Vec<usize> = (0..n).collect();
                    rand::seq::SliceRandom::shuffle(&mut order[..], &mut rng);
                    p.order = Some(order);
                }
            }
        })
        .learn_as_given(run.ctx)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A duplicate in an order is refused once, by the params check (issue 31 §2); the
    /// order check, which runs on checked params, names the node a duplicate leaves out.
    #[test]
    fn a_duplicate_is_refused_by_the_params_check_and_the_order_check_names_the_gap() {
        let p = K2Params {
            order: Some(vec![0, 1, 1]),
            root: None,
        };
        match p.check() {
            Err(Error::Param(e)) => {
                assert_eq!((e.owner.as_str(), e.param.as_str()), ("k2", "order"))
            }
            other => panic!("{other:?}"),
        }
        let names: Vec<String> = ["a", "b", "c"].map(String::from).to_vec();
        let e = check_order(&[0, 1, 1], &Constraints::default(), &names).unwrap_err();
        assert!(matches!(e, Error::Inconsistent(_)), "{e:?}");
        assert!(e.to_string().contains("does not list node c"), "{e}");
        assert!(check_order(&[2, 0, 1], &Constraints::default(), &names).is_ok());
    }
}
