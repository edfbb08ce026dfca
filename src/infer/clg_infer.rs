//! Exact posterior of a discrete target in a mixed network of discrete and Gaussian nodes
//! ([`ClgNetwork`], the model of [`crate::network::clg`]), given evidence on any discrete
//! nodes (a state) and any Gaussian nodes (the whole vector), everything else missing.
//!
//! # The joint
//!
//! With `Δ` the discrete nodes and `Γ` the Gaussian ones, the network's density is
//!
//! ```text
//! p(δ, γ) = Π_{v ∈ Δ, Table}   P(δ_v | δ_pa(v))
//!         · Π_{v ∈ Δ, Mixture} P(δ_v | δ_pa(v), γ_pa(v))
//!         · Π_{v ∈ Γ}          N(γ_v; a_vc + B_vc γ_pa(v), Σ_vc)      (c: δ's configuration of v's discrete parents)
//! ```
//!
//! where a Mixture node (the conditional Gaussian model of Andrews, Ramsey & Cooper 2018) is
//! `P(x | c, z) = P(x | c) N(z; μ_cx, Σ_cx) / Σ_x' P(x' | c) N(z; μ_cx', Σ_cx')`.
//!
//! # The query
//!
//! `P(T | e)` for a discrete target `T` and evidence `e` (observed discrete states `e_Δ`,
//! observed Gaussian vectors `z_O`):
//!
//! 1. **Barren nodes.** Only the ancestral set `A` of `{T} ∪ observed nodes` matters: a node
//!    outside it has no observed descendant, and its factor sums (or integrates) to one once
//!    its own descendants, all outside `A` too, are gone.
//! 2. **Mixture nodes in `A`.** Their factor depends on their continuous parents' values. If
//!    all of them are observed, the factor is a discrete table over `(discrete parents, x)`
//!    computed from `z` (normalised over `x` per configuration). If one is missing, the
//!    integral over it of a Gaussian times a ratio of Gaussian mixtures has no closed form and
//!    the query is refused with an error naming the arc. (So every missing Gaussian node
//!    left in `A` is a continuous ancestor of an observed Gaussian node: following a missing
//!    node's descendants down to the first observed node or Mixture node, the latter would
//!    have a missing continuous parent.)
//! 3. **The observed Gaussian nodes.** Let `R` be the observed Gaussian nodes and their
//!    continuous ancestors (closed under continuous parents), and `D_R` the discrete parents of
//!    `R`. Given a configuration `d` of `D_R`, `R` is a linear Gaussian network, so its joint
//!    is Gaussian with mean `m` and covariance `S` built in topological order: for a node `v`
//!    with continuous parents `X` (stacked columns, all in `R` and earlier),
//!
//!    ```text
//!    m_v     = a + B m_X
//!    S_{v,u} = B S_{X,u}                    (every earlier column u)
//!    S_{v,v} = Σ + B S_{X,v}                (= Σ + B S_{X,X} Bᵀ)
//!    ```
//!
//!    Integrating the missing nodes of `R` out of a Gaussian drops their rows and columns,
//!    so `p(z_O | d) = N(z_O; m_O, S_OO)`, a discrete factor over `D_R`:
//!
//!    ```text
//!    ln p(z_O | d) = −k/2 ln 2π − Σ_i ln L_ii − ½ ‖L⁻¹ (z_O − m_O)‖²     (L Lᵀ = S_OO, k = dim z_O)
//!    ```
//!
//!    It is computed in log space and shifted by its maximum over the configurations before
//!    it is exponentiated (the shift is added back to the log-evidence), so observations many
//!    standard deviations out do not underflow to a zero factor.
//! 4. **Discrete part.** The CPT tables of the Table nodes in `A`, the Mixture tables, the
//!    Gaussian factor and the discrete evidence (factors sliced at the observed states) are
//!    multiplied and every free discrete variable but `T` is summed out by variable
//!    elimination (greedy smallest-product order). Each new factor is divided by its maximum
//!    and the scales are summed in log space, so the result is `P(T | e)` and
//!    `ln p(e)`, the log of the probability of the discrete evidence times the density of
//!    the continuous one (pruned barren nodes contribute a factor one).
//!
//! # Compiled once, queried many times
//!
//! [`ClgEngine`] is compiled for a network and a target. Everything that depends only on
//! *which* nodes are observed (the pattern) is built once per pattern and cached: the
//! ancestral set, the Mixture checks, the joint mean of `z_O` and the Cholesky factor of
//! `S_OO` for every configuration of `D_R`, the factor scopes and the elimination order. A
//! query then costs one triangular solve per configuration of `D_R` consistent with the
//! discrete evidence, and the elimination. Results do not depend on the cache (a cached
//! pattern holds exactly what would be rebuilt). The enumerated configurations of `D_R` are
//! capped at [`MAX_CONFIGURATIONS`] (and their stored entries at [`MAX_GAUSSIAN_ENTRIES`]);
//! beyond that the query is refused with an error naming the nodes.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use crate::infer::jtree::{strides, Factor};
use crate::network::clg::{cholesky, ClgNetwork, LocalModel};
use crate::{Error, Result};

/// Largest number of configurations of the discrete parents of the relevant Gaussian nodes
/// that one observation pattern may enumerate.
pub const MAX_CONFIGURATIONS: usize = 1 << 22;

/// Largest number of stored numbers (means and Cholesky factors, over all configurations)
/// for the observed Gaussian block of one observation pattern.
pub const MAX_GAUSSIAN_ENTRIES: usize = 1 << 27;

/// Largest intermediate factor (entries) the discrete variable elimination may build.
pub const MAX_FACTOR_ENTRIES: f64 = (1u64 << 27) as f64;

/// Evidence for a mixed network, indexed by node: a state for a discrete node, the whole
/// vector of `dims` values for a Gaussian node, `None` for missing.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MixedEvidence {
    /// `discrete[v]`: the observed state of discrete node `v` (`None` for Gaussian nodes).
    pub discrete: Vec<Option<usize>>,
    /// `continuous[v]`: the observed vector of Gaussian node `v` (`None` for discrete nodes).
    pub continuous: Vec<Option<Vec<f64>>>,
}

/// The posterior of the target and the log of the evidence's probability (density).
#[derive(Debug, Clone, PartialEq)]
pub struct ClgQuery {
    /// `P(T = t | e)` for every state `t` of the target.
    pub posterior: Vec<f64>,
    /// `ln p(e)`: the probability of the discrete evidence times the density of the
    /// continuous evidence, in natural log.
    pub log_evidence: f64,
}

impl MixedEvidence {
    /// No evidence, sized for `net`.
    pub fn new(net: &ClgNetwork) -> Self {
        MixedEvidence {
            discrete: vec![None; net.n()],
            continuous: vec![None; net.n()],
        }
    }

    /// The same evidence with discrete node `v` observed in `state`.
    pub fn with_state(mut self, v: usize, state: usize) -> Self {
        if self.discrete.len() <= v {
            self.discrete.resize(v + 1, None);
        }
        self.discrete[v] = Some(state);
        self
    }

    /// The same evidence with Gaussian node `v` observed at `values`.
    pub fn with_values(mut self, v: usize, values: Vec<f64>) -> Self {
        if self.continuous.len() <= v {
            self.continuous.resize(v + 1, None);
        }
        self.continuous[v] = Some(values);
        self
    }

    /// Evidence given by names: `(node, state)` pairs for discrete nodes and
    /// `(node, values)` pairs for Gaussian nodes, checked against `net`.
    pub fn named(
        net: &ClgNetwork,
        discrete: &[(&str, &str)],
        continuous: &[(&str, &[f64])],
    ) -> Result<Self> {
        let mut ev = MixedEvidence::new(net);
        for &(name, state) in discrete {
            let v = net.require(name)?;
            let s = net
                .states(v)
                .iter()
                .position(|x| x == state)
                .ok_or_else(|| Error::Unknown {
                    kind: "state",
                    name: state.to_string(),
                    hint: Some(format!(
                        "states of {name} are: {}",
                        net.states(v).join(", ")
                    )),
                })?;
            ev = ev.with_state(v, s);
        }
        for &(name, values) in continuous {
            let v = net.require(name)?;
            ev = ev.with_values(v, values.to_vec());
        }
        ev.validate(net)?;
        Ok(ev)
    }

    /// Whether node `v` is observed.
    pub fn is_observed(&self, v: usize) -> bool {
        matches!(self.discrete.get(v), Some(Some(_)))
            || matches!(self.continuous.get(v), Some(Some(_)))
    }

    /// Checks the evidence against `net`: one entry per node in both lists, states only on
    /// discrete nodes and in range, vectors only on Gaussian nodes, of `dims` finite values.
    pub fn validate(&self, net: &ClgNetwork) -> Result<()> {
        let n = net.n();
        if self.discrete.len() != n || self.continuous.len() != n {
            return Err(Error::inconsistent(format!(
                "evidence has {} discrete and {} continuous entries, but network '{}' has {n} nodes",
                self.discrete.len(),
                self.continuous.len(),
                net.name()
            )));
        }
        for v in 0..n {
            let name = &net.node(v).name;
            if let Some(s) = self.discrete[v] {
                match net.cardinality(v) {
                    None => {
                        return Err(Error::inconsistent(format!(
                            "evidence on '{name}': a state for a Gaussian node (give its values)"
                        )))
                    }
                    Some(r) if s >= r => {
                        return Err(Error::inconsistent(format!(
                            "evidence on '{name}': state index {s} out of range ({r} states: {})",
                            net.states(v).join(", ")
                        )))
                    }
                    Some(_) => {}
                }
            }
            if let Some(x) = &self.continuous[v] {
                match net.dims(v) {
                    None => {
                        return Err(Error::inconsistent(format!(
                            "evidence on '{name}': values for a discrete node (give its state)"
                        )))
                    }
                    Some(d) if x.len() != d => {
                        return Err(Error::inconsistent(format!(
                            "evidence on '{name}': {} values, but the node has {d} dimensions",
                            x.len()
                        )))
                    }
                    Some(_) => {}
                }
                if let Some(i) = x.iter().position(|x| !x.is_finite()) {
                    return Err(Error::bad_param(format!(
                        "evidence on '{name}': value {i} ({}) is not a finite number",
                        x[i]
                    )));
                }
            }
            if self.discrete[v].is_some() && self.continuous[v].is_some() {
                return Err(Error::inconsistent(format!(
                    "evidence on '{name}' given both as a state and as values"
                )));
            }
        }
        Ok(())
    }
}

/// A multivariate normal kept as its mean, lower Cholesky factor and log-normaliser.
#[derive(Debug, Clone)]
struct Normal {
    mean: Vec<f64>,
    chol: Vec<f64>,
    /// `−k/2 ln 2π − Σ ln L_ii`.
    log_norm: f64,
}

impl Normal {
    fn new(mean: Vec<f64>, cov: &[f64]) -> Option<Normal> {
        let k = mean.len();
        let chol = cholesky(cov, k)?;
        let log_det_half: f64 = (0..k).map(|i| chol[i * k + i].ln()).sum();
        let log_norm = -0.5 * k as f64 * (2.0 * std::f64::consts::PI).ln() - log_det_half;
        Some(Normal {
            mean,
            chol,
            log_norm,
        })
    }

    /// `ln N(z; mean, cov)`; `work` is scratch space.
    fn log_density(&self, z: &[f64], work: &mut Vec<f64>) -> f64 {
        let k = self.mean.len();
        work.clear();
        let mut q = 0.0;
        for i in 0..k {
            let row = &self.chol[i * k..i * k + i];
            let s: f64 = row.iter().zip(work.iter()).map(|(l, y)| l * y).sum();
            let y = (z[i] - self.mean[i] - s) / self.chol[i * k + i];
            q += y * y;
            work.push(y);
        }
        self.log_norm - 0.5 * q
    }
}

/// What one discrete factor of a plan is made of.
#[derive(Debug, Clone, Copy)]
enum Kind {
    /// The CPT of this Table node.
    Table(usize),
    /// The table of this Mixture node, computed from its continuous parents' values.
    Mixture(usize),
    /// The density of the observed Gaussian nodes ([`GaussFactor`]).
    Gaussian,
}

/// One discrete factor of a plan: its kind and its variables (all of them, observed ones
/// included; row-major, last fastest).
#[derive(Debug, Clone)]
struct Template {
    kind: Kind,
    vars: Vec<usize>,
}

/// The observed Gaussian block of a pattern, per configuration of its discrete parents.
#[derive(Debug, Clone)]
struct GaussFactor {
    /// The observed Gaussian nodes, in topological order (the columns of `z_O`).
    observed: Vec<usize>,
    /// `N(z_O; m_O(d), S_OO(d))` for every configuration `d` of the template's variables.
    normals: Vec<Normal>,
}

/// Everything a query needs that depends only on which nodes are observed.
#[derive(Debug, Clone)]
struct Plan {
    templates: Vec<Template>,
    gauss: Option<GaussFactor>,
    /// The free discrete variables other than the target, in elimination order.
    elimination: Vec<usize>,
}

/// Exact inference of one discrete target of a mixed network, compiled once and queried
/// for many evidence rows (see the module docs). Safe to share between threads.
#[derive(Debug)]
pub struct ClgEngine {
    net: ClgNetwork,
    target: usize,
    /// Cardinality of every node (1 for Gaussian nodes, which never enter a factor).
    cards: Vec<usize>,
    topo: Vec<usize>,
    /// Per Mixture node, its Gaussians (entry `c * r + x`); empty for other nodes.
    mixtures: Vec<Vec<Normal>>,
    plans: Mutex<HashMap<Vec<bool>, Arc<Plan>>>,
}

fn impossible() -> Error {
    Error::inconsistent("the evidence is impossible: it has probability 0 under the network")
}

impl ClgEngine {
    /// Compiles the engine for `target`, a discrete node of `net`.
    pub fn new(net: &ClgNetwork, target: usize) -> Result<ClgEngine> {
        if target >= net.n() {
            return Err(Error::inconsistent(format!(
                "target index {target} out of range: network '{}' has {} nodes",
                net.name(),
                net.n()
            )));
        }
        if net.is_gaussian(target) {
            return Err(Error::bad_param(format!(
                "target '{}' is a Gaussian node: only a discrete target can be classified",
                net.node(target).name
            )));
        }
        let mut mixtures = vec![Vec::new(); net.n()];
        for (v, slot) in mixtures.iter_mut().enumerate() {
            if let LocalModel::Mixture { gaussians, .. } = &net.node(v).model {
                *slot = gaussians
                    .iter()
                    .map(|g| Normal::new(g.mean.clone(), &g.covariance))
                    .collect::<Option<Vec<_>>>()
                    .ok_or_else(|| {
                        Error::inconsistent(format!(
                            "node '{}': a Mixture covariance is not positive definite",
                            net.node(v).name
                        ))
                    })?;
            }
        }
        Ok(ClgEngine {
            cards: (0..net.n())
                .map(|v| net.cardinality(v).unwrap_or(1))
                .collect(),
            topo: net.dag().topological_order(),
            net: net.clone(),
            target,
            mixtures,
            plans: Mutex::new(HashMap::new()),
        })
    }

    /// The target node.
    pub fn target(&self) -> usize {
        self.target
    }

    /// The network the engine was compiled for.
    pub fn network(&self) -> &ClgNetwork {
        &self.net
    }

    /// Number of observation patterns compiled so far.
    pub fn cached_patterns(&self) -> usize {
        self.plans.lock().unwrap_or_else(|e| e.into_inner()).len()
    }

    /// `P(target | evidence)`, one probability per state of the target.
    pub fn posterior(&self, evidence: &MixedEvidence) -> Result<Vec<f64>> {
        Ok(self.query(evidence)?.posterior)
    }

    /// The posterior of the target and the log-probability (density) of the evidence.
    pub fn query(&self, evidence: &MixedEvidence) -> Result<ClgQuery> {
        evidence.validate(&self.net)?;
        if evidence.is_observed(self.target) {
            return Err(Error::inconsistent(format!(
                "evidence on '{}', the target of the query",
                self.net.node(self.target).name
            )));
        }
        let pattern: Vec<bool> = (0..self.net.n()).map(|v| evidence.is_observed(v)).collect();
        let cached = self
            .plans
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .get(&pattern)
            .cloned();
        let plan = match cached {
            Some(p) => p,
            None => {
                let p = Arc::new(self.plan(&pattern)?);
                self.plans
                    .lock()
                    .unwrap_or_else(|e| e.into_inner())
                    .insert(pattern, Arc::clone(&p));
                p
            }
        };
        self.run(&plan, evidence)
    }

    fn name(&self, v: usize) -> &str {
        &self.net.node(v).name
    }

    fn names(&self, vs: &[usize]) -> String {
        vs.iter()
            .map(|&v| format!("'{}'", self.name(v)))
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// Builds the plan of an observation pattern (see the module docs, steps 1–4).
    #[expect(
        clippy::too_many_lines,
        reason = "not split yet (issue 31 §8): steps 1-4 of the module docs share the plan's index tables"
    )]
    fn plan(&self, observed: &[bool]) -> Result<Plan> {
        let net = &self.net;
        let n = net.n();
        // 1. The ancestral set of the target and the observed nodes.
        let mut anc = vec![false; n];
        let mut stack: Vec<usize> = (0..n)
            .filter(|&v| v == self.target || observed[v])
            .collect();
        while let Some(v) = stack.pop() {
            if !anc[v] {
                anc[v] = true;
                stack.extend(net.dag().parents(v).iter().filter(|&&p| !anc[p]));
            }
        }
        // 2. Mixture nodes need their continuous parents observed.
        for &v in &self.topo {
            if anc[v] && !net.is_gaussian(v) {
                if let Some(&p) = net.continuous_parents(v).iter().find(|&&p| !observed[p]) {
                    return Err(Error::inconsistent(format!(
                        "arc '{}' -> '{}': a discrete node with an unobserved continuous parent cannot be inferred exactly; give '{}' as evidence",
                        self.name(p),
                        self.name(v),
                        self.name(p)
                    )));
                }
            }
        }
        // 3. The observed Gaussian nodes and their continuous ancestors.
        let mut rel = vec![false; n];
        let mut stack: Vec<usize> = (0..n)
            .filter(|&v| observed[v] && net.is_gaussian(v))
            .collect();
        while let Some(v) = stack.pop() {
            if !rel[v] {
                rel[v] = true;
                stack.extend(net.continuous_parents(v).iter().filter(|&&p| !rel[p]));
            }
        }
        let rnodes: Vec<usize> = self.topo.iter().copied().filter(|&v| rel[v]).collect();
        let mut templates = Vec::new();
        for v in 0..n {
            if anc[v] && !net.is_gaussian(v) {
                let mut vars = net.discrete_parents(v).to_vec();
                vars.push(v);
                let kind = match net.node(v).model {
                    LocalModel::Mixture { .. } => Kind::Mixture(v),
                    _ => Kind::Table(v),
                };
                templates.push(Template { kind, vars });
            }
        }
        let gauss = if rnodes.is_empty() {
            None
        } else {
            let (vars, g) = self.gauss_factor(&rnodes, observed)?;
            templates.push(Template {
                kind: Kind::Gaussian,
                vars,
            });
            Some(g)
        };
        // 4. The elimination order of the free discrete variables but the target.
        let free = |v: usize| !observed[v];
        let mut scopes: Vec<Vec<usize>> = templates
            .iter()
            .map(|t| t.vars.iter().copied().filter(|&v| free(v)).collect())
            .collect();
        let mut remaining: Vec<usize> = (0..n)
            .filter(|&v| anc[v] && !net.is_gaussian(v) && free(v) && v != self.target)
            .collect();
        let mut elimination = Vec::with_capacity(remaining.len());
        while !remaining.is_empty() {
            let mut best: Option<(f64, usize, Vec<usize>)> = None;
            for (i, &x) in remaining.iter().enumerate() {
                let mut union: Vec<usize> = Vec::new();
                for s in scopes.iter().filter(|s| s.contains(&x)) {
                    for &u in s {
                        if !union.contains(&u) {
                            union.push(u);
                        }
                    }
                }
                let weight: f64 = union.iter().map(|&u| self.cards[u] as f64).product();
                if best.as_ref().is_none_or(|b| weight < b.0) {
                    best = Some((weight, i, union));
                }
            }
            #[expect(
                clippy::expect_used,
                reason = "the loop runs while `remaining` is not empty, so some candidate was scored"
            )]
            let (weight, i, mut union) = best.expect("remaining is not empty");
            if weight > MAX_FACTOR_ENTRIES {
                return Err(Error::too_large(format!(
                    "exact inference of '{}' needs a table of {weight:.3e} entries over {}; the limit is {MAX_FACTOR_ENTRIES:.3e}",
                    self.name(self.target),
                    self.names(&union)
                )));
            }
            let x = remaining.remove(i);
            scopes.retain(|s| !s.contains(&x));
            union.retain(|&u| u != x);
            scopes.push(union);
            elimination.push(x);
        }
        Ok(Plan {
            templates,
            gauss,
            elimination,
        })
    }

    /// The discrete parents of `rnodes` and, per configuration of them, the normal of the
    /// observed nodes among `rnodes` (module docs, step 3).
    #[expect(
        clippy::too_many_lines,
        reason = "not split yet (issue 31 §8): step 3 of the module docs, one Gaussian factor from its node's regressions"
    )]
    fn gauss_factor(
        &self,
        rnodes: &[usize],
        observed: &[bool],
    ) -> Result<(Vec<usize>, GaussFactor)> {
        let net = &self.net;
        let mut dvars: Vec<usize> = rnodes
            .iter()
            .flat_map(|&v| net.discrete_parents(v).iter().copied())
            .collect();
        dvars.sort_unstable();
        dvars.dedup();
        let dcards: Vec<usize> = dvars.iter().map(|&v| self.cards[v]).collect();
        let configs = dcards
            .iter()
            .try_fold(1usize, |a, &c| a.checked_mul(c))
            .filter(|&c| c <= MAX_CONFIGURATIONS)
            .ok_or_else(|| {
                let total: f64 = dcards.iter().map(|&c| c as f64).product();
                Error::too_large(format!(
                    "the Gaussian nodes {} depend on the discrete nodes {}: {total:.3e} configurations, more than the limit of {MAX_CONFIGURATIONS}",
                    self.names(rnodes),
                    self.names(&dvars)
                ))
            })?;
        let mut offset = vec![usize::MAX; net.n()];
        let mut m = 0;
        for &v in rnodes {
            offset[v] = m;
            m += net.dims(v).unwrap_or(0);
        }
        let cols = |v: usize| offset[v]..offset[v] + net.dims(v).unwrap_or(0);
        let observed_nodes: Vec<usize> = rnodes.iter().copied().filter(|&v| observed[v]).collect();
        let obs_cols: Vec<usize> = observed_nodes.iter().flat_map(|&v| cols(v)).collect();
        let k = obs_cols.len();
        if configs as f64 * (k * k + k) as f64 > MAX_GAUSSIAN_ENTRIES as f64 {
            return Err(Error::too_large(format!(
                "the observed Gaussian nodes {} ({k} values) with {configs} configurations of {} need more than {MAX_GAUSSIAN_ENTRIES} stored numbers",
                self.names(&observed_nodes),
                self.names(&dvars)
            )));
        }
        // Per node: its columns' offset, its parents' columns, and where its discrete parents
        // sit in `dvars`.
        struct Step<'a> {
            o: usize,
            d: usize,
            pcols: Vec<usize>,
            dpos: Vec<usize>,
            regressions: &'a [crate::network::clg::Regression],
            node: usize,
        }
        let mut steps = Vec::with_capacity(rnodes.len());
        for &v in rnodes {
            let LocalModel::Gaussian { regressions } = &net.node(v).model else {
                return Err(Error::internal(format!(
                    "Gaussian node '{}' without regressions",
                    self.name(v)
                )));
            };
            steps.push(Step {
                o: offset[v],
                d: net.dims(v).unwrap_or(0),
                pcols: net
                    .continuous_parents(v)
                    .iter()
                    .flat_map(|&p| cols(p))
                    .collect(),
                dpos: net
                    .discrete_parents(v)
                    .iter()
                    .map(|p| dvars.binary_search(p).unwrap_or(0))
                    .collect(),
                regressions,
                node: v,
            });
        }
        let mut states = vec![0usize; dvars.len()];
        let mut pstates = Vec::new();
        let mut mean = vec![0.0; m];
        let mut cov = vec![0.0; m * m];
        let mut normals = Vec::with_capacity(configs);
        let mut mean_o = vec![0.0; k];
        let mut cov_o = vec![0.0; k * k];
        for g in 0..configs {
            let mut rest = g;
            for i in (0..states.len()).rev() {
                states[i] = rest % dcards[i];
                rest /= dcards[i];
            }
            for s in &steps {
                pstates.clear();
                pstates.extend(s.dpos.iter().map(|&i| states[i]));
                let reg = &s.regressions[net.config_index(s.node, &pstates)];
                let pn = s.pcols.len();
                for i in 0..s.d {
                    let row = &reg.coefficients[i * pn..(i + 1) * pn];
                    mean[s.o + i] = reg.intercept[i]
                        + row
                            .iter()
                            .zip(&s.pcols)
                            .map(|(b, &c)| b * mean[c])
                            .sum::<f64>();
                    for j in 0..s.o {
                        let x: f64 = row
                            .iter()
                            .zip(&s.pcols)
                            .map(|(b, &c)| b * cov[c * m + j])
                            .sum();
                        cov[(s.o + i) * m + j] = x;
                        cov[j * m + s.o + i] = x;
                    }
                }
                for i in 0..s.d {
                    let row = &reg.coefficients[i * pn..(i + 1) * pn];
                    for i2 in 0..s.d {
                        let x: f64 = row
                            .iter()
                            .zip(&s.pcols)
                            .map(|(b, &c)| b * cov[(s.o + i2) * m + c])
                            .sum();
                        cov[(s.o + i) * m + s.o + i2] = reg.covariance[i * s.d + i2] + x;
                    }
                }
            }
            for (a, &ca) in obs_cols.iter().enumerate() {
                mean_o[a] = mean[ca];
                for (b, &cb) in obs_cols.iter().enumerate() {
                    cov_o[a * k + b] = cov[ca * m + cb];
                }
            }
            let normal = Normal::new(mean_o.clone(), &cov_o).ok_or_else(|| {
                Error::inconsistent(format!(
                    "the joint covariance of {} is numerically singular (configuration {g} of {})",
                    self.names(&observed_nodes),
                    self.names(&dvars)
                ))
            })?;
            normals.push(normal);
        }
        Ok((
            dvars,
            GaussFactor {
                observed: observed_nodes,
                normals,
            },
        ))
    }

    /// Evaluates a plan on one evidence row.
    #[expect(
        clippy::too_many_lines,
        reason = "not split yet (issue 31 §8): one plan evaluated on one evidence row, step by step"
    )]
    fn run(&self, plan: &Plan, ev: &MixedEvidence) -> Result<ClgQuery> {
        let net = &self.net;
        let mut log_scale = 0.0;
        let mut work = Vec::new();
        let mut factors = Vec::with_capacity(plan.templates.len());
        for t in &plan.templates {
            let f = match t.kind {
                Kind::Table(v) => {
                    let LocalModel::Table { values } = &net.node(v).model else {
                        return Err(Error::internal("a Table template without a table"));
                    };
                    reduce(&t.vars, &self.cards, &ev.discrete, |i| values[i])
                }
                Kind::Mixture(v) => {
                    let LocalModel::Mixture { probabilities, .. } = &net.node(v).model else {
                        return Err(Error::internal("a Mixture template without a mixture"));
                    };
                    let z: Vec<f64> = net
                        .continuous_parents(v)
                        .iter()
                        .flat_map(|&p| ev.continuous[p].iter().flatten().copied())
                        .collect();
                    let normals = &self.mixtures[v];
                    let r = self.cards[v];
                    let mut cached = usize::MAX;
                    let mut probs = vec![0.0; r];
                    reduce(&t.vars, &self.cards, &ev.discrete, |i| {
                        let c = i / r;
                        if c != cached {
                            cached = c;
                            for (x, p) in probs.iter_mut().enumerate() {
                                let w = probabilities[c * r + x];
                                *p = if w > 0.0 {
                                    w.ln() + normals[c * r + x].log_density(&z, &mut work)
                                } else {
                                    f64::NEG_INFINITY
                                };
                            }
                            let mx = probs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                            let sum: f64 = probs.iter().map(|l| (l - mx).exp()).sum();
                            let log_z = mx + sum.ln();
                            for p in probs.iter_mut() {
                                *p = if mx.is_finite() {
                                    (*p - log_z).exp()
                                } else {
                                    0.0
                                };
                            }
                        }
                        probs[i % r]
                    })
                }
                Kind::Gaussian => {
                    let g = plan
                        .gauss
                        .as_ref()
                        .ok_or_else(|| Error::internal("a Gaussian template without its block"))?;
                    let z: Vec<f64> = g
                        .observed
                        .iter()
                        .flat_map(|&v| ev.continuous[v].iter().flatten().copied())
                        .collect();
                    let mut f = reduce(&t.vars, &self.cards, &ev.discrete, |i| {
                        g.normals[i].log_density(&z, &mut work)
                    });
                    let mx = f.values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                    if !mx.is_finite() {
                        return Err(impossible());
                    }
                    for x in f.values.iter_mut() {
                        *x = (*x - mx).exp();
                    }
                    log_scale += mx;
                    f
                }
            };
            factors.push(f);
        }
        for &x in &plan.elimination {
            let (with, without): (Vec<Factor>, Vec<Factor>) =
                factors.into_iter().partition(|f| f.vars.contains(&x));
            factors = without;
            let mut keep: Vec<usize> = Vec::new();
            for f in &with {
                for &u in &f.vars {
                    if u != x && !keep.contains(&u) {
                        keep.push(u);
                    }
                }
            }
            let mut f = combine(&with, &keep, &self.cards);
            let mx = f.values.iter().copied().fold(0.0, f64::max);
            if !(mx > 0.0 && mx.is_finite()) {
                return Err(impossible());
            }
            for v in f.values.iter_mut() {
                *v /= mx;
            }
            log_scale += mx.ln();
            factors.push(f);
        }
        let f = combine(&factors, &[self.target], &self.cards);
        let total: f64 = f.values.iter().sum();
        if !(total > 0.0 && total.is_finite()) {
            return Err(impossible());
        }
        Ok(ClgQuery {
            posterior: f.values.iter().map(|x| x / total).collect(),
            log_evidence: log_scale + total.ln(),
        })
    }
}

/// The factor over the unobserved ones of `vars`, its entry for every configuration of them
/// (with the observed variables at their states) being `value(i)`, `i` the row-major (last
/// fastest) index of the full configuration over `vars`.
fn reduce(
    vars: &[usize],
    cards: &[usize],
    ev: &[Option<usize>],
    mut value: impl FnMut(usize) -> f64,
) -> Factor {
    let vcards: Vec<usize> = vars.iter().map(|&v| cards[v]).collect();
    let st = strides(&vcards);
    let mut base = 0;
    let mut free = Vec::new();
    for (k, &v) in vars.iter().enumerate() {
        match ev.get(v).copied().flatten() {
            Some(s) => base += s * st[k],
            None => free.push(k),
        }
    }
    let size: usize = free.iter().map(|&k| vcards[k]).product();
    let mut values = Vec::with_capacity(size);
    let mut state = vec![0usize; free.len()];
    let mut idx = base;
    for _ in 0..size {
        values.push(value(idx));
        let mut j = free.len();
        while j > 0 {
            j -= 1;
            let k = free[j];
            state[j] += 1;
            idx += st[k];
            if state[j] < vcards[k] {
                break;
            }
            idx -= st[k] * vcards[k];
            state[j] = 0;
        }
    }
    Factor {
        vars: free.iter().map(|&k| vars[k]).collect(),
        values,
    }
}

/// The product of `factors`, summed over every variable not in `out`; the result is over
/// `out` in that order (a variable of `out` no factor mentions gets a constant column).
fn combine(factors: &[Factor], out: &[usize], cards: &[usize]) -> Factor {
    let mut union: Vec<usize> = out.to_vec();
    for f in factors {
        for &v in &f.vars {
            if !union.contains(&v) {
                union.push(v);
            }
        }
    }
    let ucards: Vec<usize> = union.iter().map(|&v| cards[v]).collect();
    let aligned = |vars: &[usize]| -> Vec<usize> {
        let st = strides(&vars.iter().map(|&v| cards[v]).collect::<Vec<_>>());
        union
            .iter()
            .map(|u| vars.iter().position(|v| v == u).map_or(0, |k| st[k]))
            .collect()
    };
    let fstr: Vec<Vec<usize>> = factors.iter().map(|f| aligned(&f.vars)).collect();
    let ostr = aligned(out);
    let total: usize = ucards.iter().product();
    let mut values = vec![0.0; out.iter().map(|&v| cards[v]).product()];
    let mut state = vec![0usize; union.len()];
    let mut fidx = vec![0usize; factors.len()];
    let mut oidx = 0usize;
    for _ in 0..total {
        let p: f64 = factors
            .iter()
            .zip(&fidx)
            .map(|(f, &i)| f.values[i])
            .product();
        values[oidx] += p;
        let mut j = union.len();
        while j > 0 {
            j -= 1;
            state[j] += 1;
            for (fi, s) in fidx.iter_mut().zip(&fstr) {
                *fi += s[j];
            }
            oidx += ostr[j];
            if state[j] < ucards[j] {
                break;
            }
            for (fi, s) in fidx.iter_mut().zip(&fstr) {
                *fi -= s[j] * ucards[j];
            }
            oidx -= ostr[j] * ucards[j];
            state[j] = 0;
        }
    }
    Factor {
        vars: out.to_vec(),
        values,
    }
}

/// `P(target | evidence)` in one go (compiles a [`ClgEngine`]; use the engine for many rows).
pub fn posterior(net: &ClgNetwork, target: usize, evidence: &MixedEvidence) -> Result<Vec<f64>> {
    ClgEngine::new(net, target)?.posterior(evidence)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::network::clg::ClgNet;

    /// `T` (3 states) → `Y` (1-d); `D` (2 states) and `Y` → `Z` (1-d).
    const CHAIN: &str = r#"ClgNet(
        name: "chain",
        nodes: [
            (name: "T", kind: Discrete(states: ["a", "b", "c"]), model: Table(values: [0.2, 0.5, 0.3])),
            (name: "D", kind: Discrete(states: ["u", "v"]), model: Table(values: [0.6, 0.4])),
            (name: "Y", kind: Gaussian(dims: 1), discrete_parents: ["T"],
             model: Gaussian(regressions: [
                 (intercept: [0.0], coefficients: [], covariance: [1.0]),
                 (intercept: [1.5], coefficients: [], covariance: [0.49]),
                 (intercept: [-1.0], coefficients: [], covariance: [2.25]),
             ])),
            (name: "Z", kind: Gaussian(dims: 1), discrete_parents: ["D"], continuous_parents: ["Y"],
             model: Gaussian(regressions: [
                 (intercept: [0.5], coefficients: [1.2], covariance: [0.3]),
                 (intercept: [-0.2], coefficients: [-0.7], covariance: [0.8]),
             ])),
        ],
    )"#;

    const PT: [f64; 3] = [0.2, 0.5, 0.3];
    const PD: [f64; 2] = [0.6, 0.4];
    const MY: [f64; 3] = [0.0, 1.5, -1.0];
    const VY: [f64; 3] = [1.0, 0.49, 2.25];
    const AZ: [f64; 2] = [0.5, -0.2];
    const BZ: [f64; 2] = [1.2, -0.7];
    const VZ: [f64; 2] = [0.3, 0.8];

    fn net(text: &str) -> ClgNetwork {
        ClgNet::from_ron("t.ron", text).unwrap()
    }

    fn npdf(x: f64, m: f64, v: f64) -> f64 {
        (-(x - m) * (x - m) / (2.0 * v)).exp() / (2.0 * std::f64::consts::PI * v).sqrt()
    }

    /// Bivariate normal density, covariance `[s11, s12, s21, s22]`.
    fn npdf2(x: [f64; 2], m: [f64; 2], s: [f64; 4]) -> f64 {
        let det = s[0] * s[3] - s[1] * s[2];
        let (a, b) = (x[0] - m[0], x[1] - m[1]);
        let q = (s[3] * a * a - (s[1] + s[2]) * a * b + s[0] * b * b) / det;
        (-0.5 * q).exp() / (2.0 * std::f64::consts::PI * det.sqrt())
    }

    /// Trapezoid weights of `n` points from `lo` to `hi`.
    fn grid(lo: f64, hi: f64, n: usize) -> Vec<(f64, f64)> {
        let h = (hi - lo) / (n - 1) as f64;
        (0..n)
            .map(|i| {
                let w = if i == 0 || i == n - 1 { h / 2.0 } else { h };
                (lo + i as f64 * h, w)
            })
            .collect()
    }

    fn normalise(w: &[f64]) -> Vec<f64> {
        let s: f64 = w.iter().sum();
        w.iter().map(|x| x / s).collect()
    }

    fn assert_close(a: &[f64], b: &[f64], tol: f64) {
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(b) {
            assert!((x - y).abs() < tol, "{a:?} vs {b:?}");
        }
    }

    #[test]
    fn a_missing_gaussian_parent_is_integrated_out_as_numerical_integration_does() {
        let net = net(CHAIN);
        let engine = ClgEngine::new(&net, 0).unwrap();
        for z in [-2.0, 0.3, 1.9, 4.0] {
            // Brute force: Σ_d ∫ P(t) P(d) N(y; t) N(z; a_d + b_d y) dy, y on ±10 sd of the widest.
            let pts = grid(-16.0, 16.0, 6401);
            let joint: Vec<f64> = (0..3)
                .map(|t| {
                    let mut s = 0.0;
                    for d in 0..2 {
                        for &(y, w) in &pts {
                            s += w
                                * PT[t]
                                * PD[d]
                                * npdf(y, MY[t], VY[t])
                                * npdf(z, AZ[d] + BZ[d] * y, VZ[d]);
                        }
                    }
                    s
                })
                .collect();
            let ev = MixedEvidence::new(&net).with_values(3, vec![z]);
            let q = engine.query(&ev).unwrap();
            assert_close(&q.posterior, &normalise(&joint), 1e-6);
            let log_p: f64 = joint.iter().sum::<f64>().ln();
            assert!(
                (q.log_evidence - log_p).abs() < 1e-6,
                "{} {log_p}",
                q.log_evidence
            );
            // With D observed too.
            let ev = ev.with_state(1, 1);
            let joint: Vec<f64> = (0..3)
                .map(|t| {
                    pts.iter()
                        .map(|&(y, w)| {
                            w * PT[t]
                                * PD[1]
                                * npdf(y, MY[t], VY[t])
                                * npdf(z, AZ[1] + BZ[1] * y, VZ[1])
                        })
                        .sum()
                })
                .collect();
            assert_close(&engine.posterior(&ev).unwrap(), &normalise(&joint), 1e-6);
        }
    }

    #[test]
    fn all_gaussians_observed_is_the_product_of_the_local_densities() {
        let net = net(CHAIN);
        let engine = ClgEngine::new(&net, 0).unwrap();
        for (y, z) in [(0.4, 1.1), (-2.0, 0.0), (3.0, -2.5)] {
            let joint: Vec<f64> = (0..3)
                .map(|t| {
                    (0..2)
                        .map(|d| {
                            PT[t]
                                * PD[d]
                                * npdf(y, MY[t], VY[t])
                                * npdf(z, AZ[d] + BZ[d] * y, VZ[d])
                        })
                        .sum()
                })
                .collect();
            let ev = MixedEvidence::new(&net)
                .with_values(2, vec![y])
                .with_values(3, vec![z]);
            let q = engine.query(&ev).unwrap();
            assert_close(&q.posterior, &normalise(&joint), 1e-12);
            assert!((q.log_evidence - joint.iter().sum::<f64>().ln()).abs() < 1e-12);
            // Only Y observed: Z is barren, D drops out.
            let ev = MixedEvidence::new(&net).with_values(2, vec![y]);
            let w: Vec<f64> = (0..3).map(|t| PT[t] * npdf(y, MY[t], VY[t])).collect();
            assert_close(&engine.posterior(&ev).unwrap(), &normalise(&w), 1e-12);
        }
        // No evidence: the prior.
        let q = engine.query(&MixedEvidence::new(&net)).unwrap();
        assert_close(&q.posterior, &PT, 1e-15);
        assert!(q.log_evidence.abs() < 1e-15);
    }

    #[test]
    fn far_out_evidence_does_not_underflow() {
        let net = net(CHAIN);
        // z = 200: every density is below 1e-300; the exact answer in log space.
        let z = 200.0;
        let mut logs = [f64::NEG_INFINITY; 3];
        for (t, l) in logs.iter_mut().enumerate() {
            for d in 0..2 {
                let (m, v) = (AZ[d] + BZ[d] * MY[t], VZ[d] + BZ[d] * BZ[d] * VY[t]);
                let x = PT[t].ln() + PD[d].ln()
                    - 0.5 * (2.0 * std::f64::consts::PI * v).ln()
                    - (z - m) * (z - m) / (2.0 * v);
                let mx = l.max(x);
                *l = mx + ((*l - mx).exp() + (x - mx).exp()).ln();
            }
        }
        let mx = logs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let expect = normalise(&logs.iter().map(|l| (l - mx).exp()).collect::<Vec<_>>());
        assert!(npdf(z, AZ[0] + BZ[0] * MY[1], VZ[0]) == 0.0);
        let q = ClgEngine::new(&net, 0)
            .unwrap()
            .query(&MixedEvidence::new(&net).with_values(3, vec![z]))
            .unwrap();
        assert_close(&q.posterior, &expect, 1e-12);
        let log_p = mx + logs.iter().map(|l| (l - mx).exp()).sum::<f64>().ln();
        assert!((q.log_evidence - log_p).abs() < 1e-9 * log_p.abs());
    }

    /// A fork: `T` → `Y`, and `Y` → `A`, `Y` → `B` (`B` also a child of `T`).
    const FORK: &str = r#"ClgNet(
        name: "fork",
        nodes: [
            (name: "T", kind: Discrete(states: ["a", "b"]), model: Table(values: [0.45, 0.55])),
            (name: "Y", kind: Gaussian(dims: 1), discrete_parents: ["T"],
             model: Gaussian(regressions: [
                 (intercept: [-0.5], coefficients: [], covariance: [1.2]),
                 (intercept: [0.8], coefficients: [], covariance: [0.7]),
             ])),
            (name: "A", kind: Gaussian(dims: 1), continuous_parents: ["Y"],
             model: Gaussian(regressions: [(intercept: [0.2], coefficients: [0.9], covariance: [0.4])])),
            (name: "B", kind: Gaussian(dims: 1), discrete_parents: ["T"], continuous_parents: ["Y"],
             model: Gaussian(regressions: [
                 (intercept: [1.0], coefficients: [-1.3], covariance: [0.6]),
                 (intercept: [0.0], coefficients: [0.4], covariance: [0.9]),
             ])),
        ],
    )"#;

    #[test]
    fn a_missing_common_parent_of_two_observed_nodes_is_integrated_out() {
        let net = net(FORK);
        let engine = ClgEngine::new(&net, 0).unwrap();
        let pts = grid(-12.0, 12.0, 4801);
        for (a, b) in [(0.5, -0.3), (-1.0, 2.0)] {
            let joint: Vec<f64> = (0..2)
                .map(|t| {
                    let (pt, my, vy) = [(0.45, -0.5, 1.2), (0.55, 0.8, 0.7)][t];
                    let (ab, bb, vb) = [(1.0, -1.3, 0.6), (0.0, 0.4, 0.9)][t];
                    pts.iter()
                        .map(|&(y, w)| {
                            w * pt
                                * npdf(y, my, vy)
                                * npdf(a, 0.2 + 0.9 * y, 0.4)
                                * npdf(b, ab + bb * y, vb)
                        })
                        .sum()
                })
                .collect();
            let ev = MixedEvidence::new(&net)
                .with_values(2, vec![a])
                .with_values(3, vec![b]);
            let q = engine.query(&ev).unwrap();
            assert_close(&q.posterior, &normalise(&joint), 1e-6);
            assert!((q.log_evidence - joint.iter().sum::<f64>().ln()).abs() < 1e-6);
        }
    }

    /// `T` (2 states) → `Y` (2-d) → `Z` (2-d, a 2×2 regression on `Y`).
    const TWO_D: &str = r#"ClgNet(
        name: "two-d",
        nodes: [
            (name: "Z", kind: Gaussian(dims: 2), continuous_parents: ["Y"],
             model: Gaussian(regressions: [
                 (intercept: [0.3, -0.4], coefficients: [0.8, -0.5, 0.2, 1.1],
                  covariance: [0.5, 0.1, 0.1, 0.4]),
             ])),
            (name: "T", kind: Discrete(states: ["a", "b"]), model: Table(values: [0.35, 0.65])),
            (name: "Y", kind: Gaussian(dims: 2), discrete_parents: ["T"],
             model: Gaussian(regressions: [
                 (intercept: [0.0, 1.0], coefficients: [], covariance: [1.0, 0.3, 0.3, 0.8]),
                 (intercept: [1.0, -0.5], coefficients: [], covariance: [0.6, -0.2, -0.2, 1.2]),
             ])),
        ],
    )"#;

    #[test]
    fn a_missing_two_dimensional_node_is_integrated_out_as_numerical_integration_does() {
        let net = net(TWO_D);
        let (t_idx, z_idx) = (1, 0);
        let pt = [0.35, 0.65];
        let my = [[0.0, 1.0], [1.0, -0.5]];
        let sy = [[1.0, 0.3, 0.3, 0.8], [0.6, -0.2, -0.2, 1.2]];
        let engine = ClgEngine::new(&net, t_idx).unwrap();
        let pts = grid(-12.0, 12.0, 481);
        for z in [[0.5, 0.5], [-1.5, 2.0], [2.5, -2.0]] {
            let joint: Vec<f64> = (0..2)
                .map(|t| {
                    let mut s = 0.0;
                    for &(y1, w1) in &pts {
                        for &(y2, w2) in &pts {
                            let mz = [0.3 + 0.8 * y1 - 0.5 * y2, -0.4 + 0.2 * y1 + 1.1 * y2];
                            s += w1
                                * w2
                                * pt[t]
                                * npdf2([y1, y2], my[t], sy[t])
                                * npdf2(z, mz, [0.5, 0.1, 0.1, 0.4]);
                        }
                    }
                    s
                })
                .collect();
            let ev = MixedEvidence::new(&net).with_values(z_idx, z.to_vec());
            let q = engine.query(&ev).unwrap();
            assert_close(&q.posterior, &normalise(&joint), 1e-6);
            assert!((q.log_evidence - joint.iter().sum::<f64>().ln()).abs() < 1e-6);
        }
    }

    /// `T` → `Y`; `Z` (Gaussian root); `M` (Mixture: discrete parent `T`, continuous
    /// parents `Z` and `Y`).
    const MIXTURE: &str = r#"ClgNet(
        name: "mixture",
        nodes: [
            (name: "T", kind: Discrete(states: ["a", "b"]), model: Table(values: [0.3, 0.7])),
            (name: "Y", kind: Gaussian(dims: 1), discrete_parents: ["T"],
             model: Gaussian(regressions: [
                 (intercept: [-1.0], coefficients: [], covariance: [1.0]),
                 (intercept: [1.0], coefficients: [], covariance: [1.5]),
             ])),
            (name: "Z", kind: Gaussian(dims: 1),
             model: Gaussian(regressions: [(intercept: [0.5], coefficients: [], covariance: [2.0])])),
            (name: "M", kind: Discrete(states: ["x", "y", "z"]), discrete_parents: ["T"],
             continuous_parents: ["Z", "Y"],
             model: Mixture(
                 probabilities: [0.2, 0.3, 0.5, 0.6, 0.1, 0.3],
                 gaussians: [
                     (mean: [0.0, -1.0], covariance: [1.0, 0.2, 0.2, 1.0]),
                     (mean: [1.0, 0.0], covariance: [0.5, 0.0, 0.0, 0.5]),
                     (mean: [-1.0, 1.0], covariance: [2.0, -0.3, -0.3, 1.0]),
                     (mean: [2.0, 1.0], covariance: [1.0, 0.4, 0.4, 1.0]),
                     (mean: [0.0, 0.0], covariance: [1.0, 0.0, 0.0, 3.0]),
                     (mean: [0.5, 2.0], covariance: [0.7, 0.1, 0.1, 0.9]),
                 ],
             )),
        ],
    )"#;

    #[test]
    fn a_mixture_child_with_observed_parents_is_the_direct_formula() {
        let net = net(MIXTURE);
        let engine = ClgEngine::new(&net, 0).unwrap();
        let pt = [0.3, 0.7];
        let (my, vy) = ([-1.0, 1.0], [1.0, 1.5]);
        let pm = [[0.2, 0.3, 0.5], [0.6, 0.1, 0.3]];
        let LocalModel::Mixture { gaussians, .. } = &net.node(3).model else {
            unreachable!()
        };
        let g = |t: usize, m: usize, zy: [f64; 2]| {
            let g = &gaussians[t * 3 + m];
            let c = &g.covariance;
            npdf2(zy, [g.mean[0], g.mean[1]], [c[0], c[1], c[2], c[3]])
        };
        for (z, y) in [(0.0, 0.0), (1.5, -0.7), (-2.0, 2.5)] {
            let p_m = |t: usize, m: usize| {
                let den: f64 = (0..3).map(|k| pm[t][k] * g(t, k, [z, y])).sum();
                pm[t][m] * g(t, m, [z, y]) / den
            };
            for m in 0..3 {
                let joint: Vec<f64> = (0..2)
                    .map(|t| pt[t] * npdf(y, my[t], vy[t]) * npdf(z, 0.5, 2.0) * p_m(t, m))
                    .collect();
                let ev = MixedEvidence::new(&net)
                    .with_values(1, vec![y])
                    .with_values(2, vec![z])
                    .with_state(3, m);
                let q = engine.query(&ev).unwrap();
                assert_close(&q.posterior, &normalise(&joint), 1e-12);
                assert!((q.log_evidence - joint.iter().sum::<f64>().ln()).abs() < 1e-12);
            }
            // M missing but its parents observed: Σ_m P(m | t, z, y) = 1.
            let ev = MixedEvidence::new(&net)
                .with_values(1, vec![y])
                .with_values(2, vec![z]);
            let w: Vec<f64> = (0..2).map(|t| pt[t] * npdf(y, my[t], vy[t])).collect();
            assert_close(&engine.posterior(&ev).unwrap(), &normalise(&w), 1e-12);
        }
    }

    #[test]
    fn a_mixture_child_with_a_missing_parent_is_refused_naming_the_arc() {
        let net = net(MIXTURE);
        let engine = ClgEngine::new(&net, 0).unwrap();
        let ev = MixedEvidence::new(&net)
            .with_values(1, vec![0.2])
            .with_state(3, 1);
        let err = engine.posterior(&ev).unwrap_err().to_string();
        assert_eq!(
            err,
            "arc 'Z' -> 'M': a discrete node with an unobserved continuous parent cannot be inferred exactly; give 'Z' as evidence"
        );
        let ev = MixedEvidence::new(&net)
            .with_values(2, vec![0.2])
            .with_state(3, 1);
        let err = engine.posterior(&ev).unwrap_err().to_string();
        assert!(err.starts_with("arc 'Y' -> 'M'"), "{err}");
        // M unobserved is barren: no refusal, and Z is irrelevant.
        let ev = MixedEvidence::new(&net).with_values(1, vec![0.2]);
        let w: Vec<f64> = [(0.3, -1.0, 1.0), (0.7, 1.0, 1.5)]
            .iter()
            .map(|&(p, m, v)| p * npdf(0.2, m, v))
            .collect();
        assert_close(&engine.posterior(&ev).unwrap(), &normalise(&w), 1e-12);
        // The target itself a Mixture node with a missing parent.
        let e = ClgEngine::new(&net, 3).unwrap();
        let err = e
            .posterior(&MixedEvidence::new(&net))
            .unwrap_err()
            .to_string();
        assert!(err.starts_with("arc 'Z' -> 'M'"), "{err}");
    }

    /// The chain and the mixture in one network: `T`, `D`, `Y`, `Z` of the chain, `W` a
    /// Gaussian child of `Z` with discrete parent `T`, and `M` a Mixture child of `T` and `Y`.
    const BIG: &str = r#"ClgNet(
        name: "big",
        nodes: [
            (name: "T", kind: Discrete(states: ["a", "b", "c"]), model: Table(values: [0.2, 0.5, 0.3])),
            (name: "D", kind: Discrete(states: ["u", "v"]), discrete_parents: ["T"],
             model: Table(values: [0.6, 0.4, 0.1, 0.9, 0.5, 0.5])),
            (name: "Y", kind: Gaussian(dims: 1), discrete_parents: ["T"],
             model: Gaussian(regressions: [
                 (intercept: [0.0], coefficients: [], covariance: [1.0]),
                 (intercept: [1.5], coefficients: [], covariance: [0.49]),
                 (intercept: [-1.0], coefficients: [], covariance: [2.25]),
             ])),
            (name: "Z", kind: Gaussian(dims: 2), discrete_parents: ["D"], continuous_parents: ["Y"],
             model: Gaussian(regressions: [
                 (intercept: [0.5, 0.0], coefficients: [1.2, 0.3], covariance: [0.3, 0.1, 0.1, 0.6]),
                 (intercept: [-0.2, 1.0], coefficients: [-0.7, 0.5], covariance: [0.8, 0.0, 0.0, 0.2]),
             ])),
            (name: "W", kind: Gaussian(dims: 1), discrete_parents: ["T"], continuous_parents: ["Z"],
             model: Gaussian(regressions: [
                 (intercept: [0.0], coefficients: [1.0, -1.0], covariance: [0.5]),
                 (intercept: [1.0], coefficients: [0.5, 0.5], covariance: [1.0]),
                 (intercept: [-1.0], coefficients: [0.0, 2.0], covariance: [0.3]),
             ])),
            (name: "M", kind: Discrete(states: ["x", "y"]), discrete_parents: ["D"],
             continuous_parents: ["Y"],
             model: Mixture(
                 probabilities: [0.4, 0.6, 0.7, 0.3],
                 gaussians: [
                     (mean: [0.0], covariance: [1.0]),
                     (mean: [1.0], covariance: [0.5]),
                     (mean: [-1.0], covariance: [2.0]),
                     (mean: [2.0], covariance: [1.0]),
                 ],
             )),
        ],
    )"#;

    type Row<'a> = (Vec<(&'a str, &'a str)>, Vec<(&'a str, Vec<f64>)>);

    fn rows<'a>() -> Vec<Row<'a>> {
        vec![
            (vec![], vec![("W", vec![0.7])]),
            (
                vec![("D", "v")],
                vec![("W", vec![-1.0]), ("Z", vec![0.2, 0.4])],
            ),
            (vec![("M", "y")], vec![("Y", vec![0.3]), ("W", vec![2.0])]),
            (vec![], vec![("Z", vec![1.0, -1.0])]),
            (vec![("D", "u"), ("M", "x")], vec![("Y", vec![-0.5])]),
            (vec![], vec![]),
        ]
    }

    fn evidence(net: &ClgNetwork, row: &Row) -> MixedEvidence {
        let cont: Vec<(&str, &[f64])> = row.1.iter().map(|(n, v)| (*n, v.as_slice())).collect();
        MixedEvidence::named(net, &row.0, &cont).unwrap()
    }

    #[test]
    fn the_node_order_of_the_file_does_not_change_the_posterior() {
        let a = net(BIG);
        let mut raw = a.net().clone();
        raw.nodes.reverse();
        raw.nodes.swap(0, 2);
        let b = raw.validate().unwrap();
        assert_ne!(a.names(), b.names());
        let ea = ClgEngine::new(&a, a.require("T").unwrap()).unwrap();
        let eb = ClgEngine::new(&b, b.require("T").unwrap()).unwrap();
        for row in rows() {
            let qa = ea.query(&evidence(&a, &row)).unwrap();
            let qb = eb.query(&evidence(&b, &row)).unwrap();
            assert_close(&qa.posterior, &qb.posterior, 1e-12);
            assert!((qa.log_evidence - qb.log_evidence).abs() < 1e-10, "{row:?}");
        }
    }

    #[test]
    fn the_cache_does_not_change_results() {
        let net = net(BIG);
        let engine = ClgEngine::new(&net, 0).unwrap();
        let mut first = Vec::new();
        for _ in 0..2 {
            for row in rows() {
                first.push(engine.query(&evidence(&net, &row)).unwrap());
            }
        }
        assert_eq!(engine.cached_patterns(), rows().len());
        let k = rows().len();
        assert_eq!(first[..k], first[k..]);
        for (row, q) in rows().iter().zip(&first) {
            let one = posterior(&net, 0, &evidence(&net, row)).unwrap();
            assert_eq!(one, q.posterior);
        }
    }

    #[test]
    fn the_big_network_matches_the_direct_sum_when_everything_is_observed() {
        // Y, Z, W observed: P(t | y, z, w, M = y) ∝ Σ_d P(t) P(d|t) N(y) N(z) N(w) P(M | d, y).
        let net = net(BIG);
        let (y, z, w) = (0.3, [0.9, 0.1], 0.4);
        let pd = [[0.6, 0.4], [0.1, 0.9], [0.5, 0.5]];
        let (az, bz) = ([[0.5, 0.0], [-0.2, 1.0]], [[1.2, 0.3], [-0.7, 0.5]]);
        let sz = [[0.3, 0.1, 0.1, 0.6], [0.8, 0.0, 0.0, 0.2]];
        let (aw, bw, vw) = (
            [0.0, 1.0, -1.0],
            [[1.0, -1.0], [0.5, 0.5], [0.0, 2.0]],
            [0.5, 1.0, 0.3],
        );
        let (pm, mm, vm) = (
            [[0.4, 0.6], [0.7, 0.3]],
            [[0.0, 1.0], [-1.0, 2.0]],
            [[1.0, 0.5], [2.0, 1.0]],
        );
        let joint: Vec<f64> = (0..3)
            .map(|t| {
                (0..2)
                    .map(|d| {
                        let mz = [az[d][0] + bz[d][0] * y, az[d][1] + bz[d][1] * y];
                        let m_w = aw[t] + bw[t][0] * z[0] + bw[t][1] * z[1];
                        let den: f64 = (0..2).map(|k| pm[d][k] * npdf(y, mm[d][k], vm[d][k])).sum();
                        PT[t]
                            * pd[t][d]
                            * npdf(y, MY[t], VY[t])
                            * npdf2(z, mz, sz[d])
                            * npdf(w, m_w, vw[t])
                            * pm[d][1]
                            * npdf(y, mm[d][1], vm[d][1])
                            / den
                    })
                    .sum()
            })
            .collect();
        let ev = MixedEvidence::new(&net)
            .with_values(2, vec![y])
            .with_values(3, z.to_vec())
            .with_values(4, vec![w])
            .with_state(5, 1);
        let q = ClgEngine::new(&net, 0).unwrap().query(&ev).unwrap();
        assert_close(&q.posterior, &normalise(&joint), 1e-12);
        assert!((q.log_evidence - joint.iter().sum::<f64>().ln()).abs() < 1e-12);
    }

    #[test]
    fn integrating_the_engine_over_an_observed_parent_gives_the_missing_parent_answer() {
        // In BIG, W observed with Y and Z missing (a two-level chain Y → Z → W, D summed
        // out) must equal ∫ p(t, y, w) dy computed from queries with Y observed as well.
        let net = net(BIG);
        let engine = ClgEngine::new(&net, 0).unwrap();
        for w in [0.7, -2.0] {
            let missing = engine
                .query(&MixedEvidence::new(&net).with_values(4, vec![w]))
                .unwrap();
            let mut joint = [0.0; 3];
            for (y, h) in grid(-17.0, 17.0, 3401) {
                let ev = MixedEvidence::new(&net)
                    .with_values(2, vec![y])
                    .with_values(4, vec![w]);
                let q = engine.query(&ev).unwrap();
                for (j, p) in joint.iter_mut().zip(&q.posterior) {
                    *j += h * p * q.log_evidence.exp();
                }
            }
            assert_close(&missing.posterior, &normalise(&joint), 1e-6);
            let log_p = joint.iter().sum::<f64>().ln();
            assert!((missing.log_evidence - log_p).abs() < 1e-6);
        }
    }

    #[test]
    fn bad_evidence_and_targets_are_errors() {
        let net = net(CHAIN);
        let engine = ClgEngine::new(&net, 0).unwrap();
        let msg = |ev: MixedEvidence| engine.posterior(&ev).unwrap_err().to_string();
        let e = MixedEvidence::new(&net);
        assert!(msg(e.clone().with_state(1, 2)).contains("state index 2 out of range"));
        assert!(
            msg(e.clone().with_values(3, vec![1.0, 2.0])).contains("2 values, but the node has 1")
        );
        assert!(msg(e.clone().with_values(3, vec![f64::NAN])).contains("not a finite number"));
        assert!(msg(e.clone().with_values(3, vec![f64::INFINITY])).contains("not a finite"));
        assert!(msg(e.clone().with_state(0, 1)).contains("'T', the target"));
        assert!(msg(e.clone().with_state(2, 0)).contains("a state for a Gaussian node"));
        assert!(msg(e.clone().with_values(1, vec![0.0])).contains("values for a discrete node"));
        assert!(msg(e.clone().with_state(7, 0)).contains("4 nodes"));
        assert!(msg(MixedEvidence::default()).contains("4 nodes"));
        let err = ClgEngine::new(&net, 2).unwrap_err().to_string();
        assert!(err.contains("target 'Y' is a Gaussian node"), "{err}");
        assert!(ClgEngine::new(&net, 4).is_err());
        let err = MixedEvidence::named(&net, &[("D", "w")], &[])
            .unwrap_err()
            .to_string();
        assert!(err.contains("unknown state 'w'"), "{err}");
        assert!(MixedEvidence::named(&net, &[], &[("Q", &[1.0])]).is_err());
    }

    #[test]
    fn impossible_evidence_is_an_error() {
        let text = CHAIN.replace("[0.6, 0.4]", "[1.0, 0.0]");
        let net = net(&text);
        let ev = MixedEvidence::new(&net).with_state(1, 1);
        let err = posterior(&net, 0, &ev).unwrap_err().to_string();
        assert!(err.contains("impossible"), "{err}");
    }

    #[test]
    fn too_many_configurations_are_refused_naming_the_nodes() {
        // 23 binary roots D_i, each the discrete parent of a Gaussian Y_i; Z regresses on all
        // Y_i: observing Z needs the 2^23 configurations of the D_i.
        let k = 23;
        let mut nodes = String::new();
        let mut ys = Vec::new();
        for i in 0..k {
            nodes += &format!(
                "(name: \"D{i}\", kind: Discrete(states: [\"0\", \"1\"]), model: Table(values: [0.5, 0.5])),
                 (name: \"Y{i}\", kind: Gaussian(dims: 1), discrete_parents: [\"D{i}\"],
                  model: Gaussian(regressions: [
                      (intercept: [0.0], coefficients: [], covariance: [1.0]),
                      (intercept: [1.0], coefficients: [], covariance: [1.0])])),\n"
            );
            ys.push(format!("\"Y{i}\""));
        }
        let coef = vec!["1.0"; k].join(", ");
        let text = format!(
            "ClgNet(name: \"wide\", nodes: [{nodes}
             (name: \"Z\", kind: Gaussian(dims: 1), continuous_parents: [{}],
              model: Gaussian(regressions: [(intercept: [0.0], coefficients: [{coef}], covariance: [1.0])])),
            ])",
            ys.join(", ")
        );
        let net = net(&text);
        let z = net.require("Z").unwrap();
        let engine = ClgEngine::new(&net, 0).unwrap();
        let err = engine
            .posterior(&MixedEvidence::new(&net).with_values(z, vec![1.0]))
            .unwrap_err();
        assert_eq!(err.kind(), crate::error::ErrorKind::TooLarge);
        let msg = err.to_string();
        assert!(
            msg.contains("'D0', 'D1'") && msg.contains("'D22'") && msg.contains("limit"),
            "{msg}"
        );
        // With one Y observed instead, only D0 matters.
        let y0 = net.require("Y0").unwrap();
        let p = engine
            .posterior(&MixedEvidence::new(&net).with_values(y0, vec![1.0]))
            .unwrap();
        assert_close(
            &p,
            &normalise(&[npdf(1.0, 0.0, 1.0), npdf(1.0, 1.0, 1.0)]),
            1e-12,
        );
    }
}
