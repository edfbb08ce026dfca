//! Structural constraints (forbidden and required arcs, a parent bound) and their checked
//! form (issue 31 §2).
//!
//! [`Constraints::check`] is the one check: node indices in range, no self-loop, no arc
//! both required and forbidden, required arcs acyclic and within the parent bound. It
//! returns a [`CheckedConstraints`], which holds the constraints with the DAG of their
//! required arcs and is the only form a [`LearnContext`](crate::learn::LearnContext) holds,
//! so no learner runs unchecked constraints and none checks them again: a learner reads the
//! required arcs' DAG from [`CheckedConstraints::required_dag`].
//!
//! Only this crate makes a [`CheckedConstraints`] without the check, for changes that keep
//! it valid: the nodes renumbered by a permutation (a run's internal order) or restricted to
//! a subset (an ensemble's node subsets), which keep the required arcs acyclic and lower no
//! bound.

use std::ops::Deref;

use serde::{Deserialize, Serialize};

use crate::network::dag::Dag;
use crate::{Error, Result};

/// Structural constraints every learner honours where its algorithm allows.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Constraints {
    /// Arcs that must not appear.
    pub forbidden: Vec<(usize, usize)>,
    /// Arcs that must appear.
    pub required: Vec<(usize, usize)>,
    /// Upper bound on the number of parents of any node.
    pub max_parents: Option<usize>,
}

impl Constraints {
    /// Whether `a -> b` is forbidden.
    pub fn is_forbidden(&self, a: usize, b: usize) -> bool {
        self.forbidden.contains(&(a, b))
    }

    /// Whether `a -> b` is required.
    pub fn is_required(&self, a: usize, b: usize) -> bool {
        self.required.contains(&(a, b))
    }

    /// Forbids every arc from a Gaussian node into a discrete one of `data` (the conditional
    /// linear Gaussian restriction of Lauritzen 1992, bnlearn and pyAgrum: discrete nodes have
    /// discrete parents only). Without it the conditional Gaussian score (Andrews et al. 2018)
    /// may give discrete nodes Gaussian parents; it is misspecified wherever a continuous
    /// node is a mixture given the discrete node (README, "Mixed data"). Arcs already
    /// forbidden are not repeated; the list stays sorted by (from, to).
    pub fn forbid_gaussian_into_discrete(&mut self, data: &crate::data::dataset::Dataset) {
        for g in data.gaussian_nodes() {
            for d in (0..data.n()).filter(|&d| !data.is_gaussian(d)) {
                if !self.is_forbidden(g, d) {
                    self.forbidden.push((g, d));
                }
            }
        }
        self.forbidden.sort_unstable();
    }

    /// Whether a node may have `k` parents.
    pub fn parents_ok(&self, k: usize) -> bool {
        self.max_parents.is_none_or(|m| k <= m)
    }

    /// Checks the constraints are consistent on `n` nodes named `names`: indices in range,
    /// no arc both required and forbidden, required arcs acyclic (a cycle is
    /// [`Error::Cycle`] with its whole path) and within max parents. Returns them checked,
    /// with the DAG of the required arcs.
    pub fn check(&self, n: usize, names: &[String]) -> Result<CheckedConstraints> {
        let name = |v: usize| match names.get(v) {
            Some(s) if v < n => format!("'{s}'"),
            _ => format!("node {v} (of {n})"),
        };
        for (kind, list) in [("forbidden", &self.forbidden), ("required", &self.required)] {
            for &(a, b) in list {
                if a == b && a < n {
                    return Err(Error::inconsistent(format!(
                        "the {kind} arc {} -> {} is a self-loop: a constraint joins two different nodes",
                        name(a),
                        name(b)
                    )));
                }
                if a >= n || b >= n {
                    return Err(Error::inconsistent(format!(
                        "the {kind} arc {} -> {} names a node the data do not have ({n} nodes)",
                        name(a),
                        name(b)
                    )));
                }
            }
        }
        for &(a, b) in &self.required {
            if self.is_forbidden(a, b) {
                return Err(Error::inconsistent(format!(
                    "arc {} -> {} is both required and forbidden",
                    names[a], names[b]
                )));
            }
        }
        let mut d = Dag::new(n);
        for &(a, b) in &self.required {
            d.try_add_edge(a, b).map_err(|e| e.named(names))?;
        }
        for v in 0..n {
            if !self.parents_ok(d.parents(v).len()) {
                return Err(Error::inconsistent(format!(
                    "node {} has {} required parents, more than max-parents {}",
                    names[v],
                    d.parents(v).len(),
                    self.max_parents.unwrap_or(0)
                )));
            }
        }
        Ok(CheckedConstraints {
            constraints: self.clone(),
            required: d,
        })
    }

    /// The constraints among `subset`, its nodes renumbered `0..subset.len()` in its order
    /// (arcs with an end outside are dropped; the parent bound stays).
    pub fn restricted(&self, subset: &[usize]) -> Constraints {
        let pos = |v: usize| subset.iter().position(|&x| x == v);
        let map = |arcs: &[(usize, usize)]| -> Vec<(usize, usize)> {
            arcs.iter()
                .filter_map(|&(a, b)| Some((pos(a)?, pos(b)?)))
                .collect()
        };
        Constraints {
            forbidden: map(&self.forbidden),
            required: map(&self.required),
            max_parents: self.max_parents,
        }
    }

    /// Whether a DAG satisfies all constraints.
    pub fn satisfied_by(&self, dag: &Dag) -> bool {
        self.forbidden.iter().all(|&(a, b)| !dag.has_edge(a, b))
            && self.required.iter().all(|&(a, b)| dag.has_edge(a, b))
            && (0..dag.n()).all(|v| self.parents_ok(dag.parents(v).len()))
    }
}

/// Constraints that passed [`Constraints::check`] for a number of nodes, with the DAG of
/// their required arcs (read the constraints through `Deref`). Outside the crate it comes
/// only from that check (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct CheckedConstraints {
    constraints: Constraints,
    required: Dag,
}

impl CheckedConstraints {
    /// The DAG of the required arcs (every node, no other arc), which the check built.
    pub fn required_dag(&self) -> &Dag {
        &self.required
    }

    /// The number of nodes the constraints were checked for.
    pub fn n(&self) -> usize {
        self.required.n()
    }

    /// The constraints, no longer marked checked.
    pub fn into_inner(self) -> Constraints {
        self.constraints
    }

    /// The same constraints with node `v` renumbered `inv[v]` (`inv` a permutation of
    /// `0..n`), still checked: a permutation keeps the required arcs acyclic and every
    /// parent count (crate-private: see the module docs).
    pub(crate) fn permuted(&self, inv: &[usize]) -> CheckedConstraints {
        let map = |v: &[(usize, usize)]| -> Vec<(usize, usize)> {
            v.iter().map(|&(a, b)| (inv[a], inv[b])).collect()
        };
        let arcs: Vec<(usize, usize)> = self
            .required
            .edges()
            .iter()
            .map(|&(a, b)| (inv[a], inv[b]))
            .collect();
        #[expect(
            clippy::expect_used,
            reason = "relabelling the nodes of a DAG by a permutation keeps it acyclic"
        )]
        let required = Dag::from_edges(self.n(), &arcs).expect("a relabelled DAG stays acyclic");
        CheckedConstraints {
            constraints: Constraints {
                forbidden: map(&self.forbidden),
                required: map(&self.constraints.required),
                max_parents: self.max_parents,
            },
            required,
        }
    }

    /// The constraints among `subset` (its nodes renumbered `0..subset.len()` in its order),
    /// still checked: a sub-DAG of an acyclic graph is acyclic and parent counts only drop
    /// (crate-private: see the module docs).
    pub(crate) fn restricted(&self, subset: &[usize]) -> CheckedConstraints {
        CheckedConstraints {
            constraints: self.constraints.restricted(subset),
            required: self.required.induced(subset),
        }
    }
}

impl Deref for CheckedConstraints {
    type Target = Constraints;

    fn deref(&self) -> &Constraints {
        &self.constraints
    }
}

/// Outside the crate checked constraints come only from the check, and a learner's context
/// only from checked constraints:
///
/// ```compile_fail
/// use bnlab::learn::{constraints::CheckedConstraints, Constraints};
/// let c = CheckedConstraints { constraints: Constraints::default(), required: bnlab::network::dag::Dag::new(2) };
/// ```
///
/// A context's scorer and constraints are private (checked constraints of other data could
/// not be paired with a scorer, nor swapped in later):
///
/// ```compile_fail
/// use bnlab::learn::{CheckedConstraints, LearnContext};
/// fn paired<'a>(scorer: &'a bnlab::score::Scorer<'a>, c: &CheckedConstraints) -> LearnContext<'a> {
///     LearnContext { scorer, constraints: c.clone(), seed: 0, progress: None, cancel: None }
/// }
/// ```
///
/// ```compile_fail
/// use bnlab::learn::{CheckedConstraints, LearnContext};
/// fn swapped(ctx: &mut LearnContext, c: CheckedConstraints) {
///     ctx.constraints = c;
/// }
/// ```
///
/// ```
/// use bnlab::learn::Constraints;
/// let names = vec!["a".to_string(), "b".to_string()];
/// let c = Constraints { required: vec![(0, 1)], ..Constraints::default() };
/// let checked = c.check(2, &names).unwrap();
/// assert!(checked.required_dag().has_edge(0, 1));
/// assert!(checked.is_required(0, 1));
/// ```
#[cfg(doctest)]
pub struct OnlyFromTheCheck;
