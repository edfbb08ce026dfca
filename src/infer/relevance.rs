//! Pruning a query to the part of the network it depends on.
//!
//! For a query `q` with hard evidence on `E` and soft evidence on `S`:
//! 1. nodes that are not ancestors of `{q} ∪ E ∪ S` (or those nodes themselves) are *barren*:
//!    summing them out gives 1, so their CPTs are dropped (exact, including for the
//!    probability of the evidence);
//! 2. in the moral graph of what remains, with the hard-evidence nodes removed, only the
//!    connected component `C` of `q` matters: every CPT whose family misses `C` is, once the
//!    evidence is plugged in, a factor of variables independent of `q` given the evidence (a
//!    constant for `q`'s posterior), so it is dropped too.
//!
//! Step 2 leaves `q`'s posterior exact but not the probability of the evidence: evidence that
//! is impossible only in a dropped part goes unnoticed.
//!
//! Both steps assume CPT rows sum to exactly one. Networks whose rows are rounded (BIF files
//! printed to a few decimals sum to 1 within 1e-6) give posteriors that differ from an
//! unpruned computation by about that rounding.

use std::collections::VecDeque;

use crate::network::bayesnet::BayesNet;
use crate::network::dag::Dag;

/// What a query needs.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Relevant {
    /// CPTs (by variable) that the query's posterior depends on, sorted.
    pub factors: Vec<usize>,
    /// Hard-evidence variables appearing in those CPTs (the requisite observations), sorted.
    pub hard: Vec<usize>,
    /// Soft-evidence variables in the query's component, sorted.
    pub soft: Vec<usize>,
}

/// The CPTs and evidence variables that `q`'s posterior depends on (see the module docs).
/// `hard` and `soft` list the evidence variables; `q` should not be among `hard`.
pub fn relevant(net: &BayesNet, q: usize, hard: &[usize], soft: &[usize]) -> Relevant {
    relevant_in(&net.dag, q, hard, soft)
}

/// [`relevant`] on a bare structure: the graph steps depend only on the DAG, so they hold
/// for any distribution that factorises by it (a mixed network's too, with its observed
/// Gaussian nodes among `hard`).
pub fn relevant_in(dag: &Dag, q: usize, hard: &[usize], soft: &[usize]) -> Relevant {
    let n = dag.n();
    let mut is_hard = vec![false; n];
    for &v in hard {
        is_hard[v] = true;
    }
    // 1. Ancestral set.
    let mut anc = vec![false; n];
    let mut stack: Vec<usize> = std::iter::once(q)
        .chain(hard.iter().copied())
        .chain(soft.iter().copied())
        .collect();
    while let Some(v) = stack.pop() {
        if anc[v] {
            continue;
        }
        anc[v] = true;
        stack.extend(dag.parents(v).iter().copied().filter(|&p| !anc[p]));
    }
    // 2. Moral graph of the ancestral set without hard-evidence nodes; component of q.
    let mut adj: Vec<Vec<usize>> = vec![Vec::new(); n];
    for v in (0..n).filter(|&v| anc[v]) {
        let fam: Vec<usize> = std::iter::once(v)
            .chain(dag.parents(v).iter().copied())
            .filter(|&x| !is_hard[x])
            .collect();
        for (a, &x) in fam.iter().enumerate() {
            for &y in &fam[a + 1..] {
                adj[x].push(y);
                adj[y].push(x);
            }
        }
    }
    let mut comp = vec![false; n];
    let mut queue = VecDeque::from([q]);
    comp[q] = true;
    while let Some(v) = queue.pop_front() {
        for &w in &adj[v] {
            if !comp[w] {
                comp[w] = true;
                queue.push_back(w);
            }
        }
    }
    let factors: Vec<usize> = (0..n)
        .filter(|&v| anc[v] && (comp[v] || dag.parents(v).iter().any(|&p| comp[p])))
        .collect();
    let mut in_fam = vec![false; n];
    for &v in &factors {
        in_fam[v] = true;
        for &p in dag.parents(v) {
            in_fam[p] = true;
        }
    }
    let mut hard_req: Vec<usize> = hard.iter().copied().filter(|&v| in_fam[v]).collect();
    hard_req.sort_unstable();
    hard_req.dedup();
    let mut soft_req: Vec<usize> = soft.iter().copied().filter(|&v| comp[v]).collect();
    soft_req.sort_unstable();
    soft_req.dedup();
    Relevant {
        factors,
        hard: hard_req,
        soft: soft_req,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::network::bayesnet::{Cpt, Variable};

    /// A -> B -> C -> D, E -> C, F isolated (all binary, CPT values irrelevant here).
    fn chain() -> BayesNet {
        let b = |n: &str| Variable::new(n, vec!["0".into(), "1".into()]);
        let root = || Cpt {
            parents: vec![],
            values: vec![0.5, 0.5],
        };
        let one = |p: usize| Cpt {
            parents: vec![p],
            values: vec![0.5; 4],
        };
        BayesNet::new(
            "c",
            vec![b("A"), b("B"), b("C"), b("D"), b("E"), b("F")],
            vec![
                root(),
                one(0),
                Cpt {
                    parents: vec![1, 4],
                    values: vec![0.5; 8],
                },
                one(2),
                root(),
                root(),
            ],
        )
        .unwrap()
    }

    #[test]
    fn markov_blanket_with_full_evidence() {
        let net = chain();
        // Query C, everything else observed: CPTs of C and D; requisite B, E, D.
        let r = relevant(&net, 2, &[0, 1, 3, 4, 5], &[]);
        assert_eq!(r.factors, vec![2, 3]);
        assert_eq!(r.hard, vec![1, 3, 4]);
    }

    #[test]
    fn barren_nodes_and_blocked_paths_are_dropped() {
        let net = chain();
        // Query A, no evidence: D, C, E, F barren; B barren too.
        assert_eq!(relevant(&net, 0, &[], &[]).factors, vec![0]);
        // Query A given B: C, D barren; only A and B's CPTs.
        let r = relevant(&net, 0, &[1], &[]);
        assert_eq!(r.factors, vec![0, 1]);
        assert_eq!(r.hard, vec![1]);
        // Query A given soft D: the whole chain A..D and E (C's parent) matter, F does not.
        let r = relevant(&net, 0, &[], &[3]);
        assert_eq!(r.factors, vec![0, 1, 2, 3, 4]);
        assert_eq!(r.soft, vec![3]);
        // Query E given C: v-structure B -> C <- E opened, A and B matter.
        let r = relevant(&net, 4, &[2], &[]);
        assert_eq!(r.factors, vec![0, 1, 2, 4]);
    }
}
