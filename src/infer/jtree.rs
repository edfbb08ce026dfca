//! Exact inference by a junction tree (Hugin architecture), compiled once and queried many times.
//!
//! Compilation: the moral graph of the factors' hidden variables is triangulated by weighted
//! min-fill elimination (fewest fill-in edges, ties broken by the smaller clique table, then
//! by the lower variable index, so compilation is deterministic). The maximal elimination
//! cliques are joined by a maximum-weight spanning tree on separator sizes (Kruskal), which
//! is a junction tree for the cliques of a chordal graph; components of a disconnected
//! network are joined by empty separators. Every factor is assigned to the smallest clique
//! holding its hidden variables, and every index map a query needs (clique to separator,
//! clique to factor) is precomputed, so a query is a few passes of multiply-adds.
//!
//! A tree may have *fixed* variables: variables that every query instantiates (hard
//! evidence that is always present, as in batch classification). They are not part of any
//! clique; the factors mentioning them are sliced at query time, so cliques stay small.
//!
//! Queries: [`JunctionTree::query`] collects messages towards the smallest clique holding
//! the query variable (half a propagation); [`JunctionTree::marginals`] does the full
//! collect-and-distribute and returns every hidden variable's posterior. Messages are
//! normalised as they are sent and their scales accumulated in log space, so the
//! probability of the evidence is returned as a logarithm and never underflows. Evidence of
//! probability zero is an error.

use std::collections::BTreeSet;

use crate::infer::evidence::{Evidence, Finding};
use crate::network::bayesnet::BayesNet;
use crate::{Error, Result};

/// Largest total number of clique-table entries a tree may have.
pub const MAX_TABLE_ENTRIES: f64 = (1u64 << 27) as f64;

/// A factor (potential) over variables, row-major with the *last* variable varying fastest,
/// like a CPT: a CPT of `X` with parents `p1..pk` is the factor over `[p1, .., pk, X]` with
/// the CPT's `values` unchanged.
#[derive(Debug, Clone, PartialEq)]
pub struct Factor {
    /// Variables (indices into the model's cardinalities), distinct.
    pub vars: Vec<usize>,
    /// `values[Σ_k state_k · stride_k]`, the last variable having stride 1.
    pub values: Vec<f64>,
}

impl Factor {
    /// The factor of variable `v`'s CPT in `net`.
    pub fn from_cpt(net: &BayesNet, v: usize) -> Factor {
        let cpt = &net.cpts[v];
        let mut vars = cpt.parents.clone();
        vars.push(v);
        Factor {
            vars,
            values: cpt.values.clone(),
        }
    }
}

/// Row-major strides (last fastest) of a table with these cardinalities.
pub(crate) fn strides(cards: &[usize]) -> Vec<usize> {
    let mut s = vec![1; cards.len()];
    for k in (0..cards.len().saturating_sub(1)).rev() {
        s[k] = s[k + 1] * cards[k + 1];
    }
    s
}

/// For every entry of a table with cardinalities `cards` (row-major, last fastest), the index
/// `Σ_k state_k · target[k]` into another table (`target[k] = 0` for variables it lacks).
fn index_map(cards: &[usize], target: &[usize]) -> Vec<u32> {
    let size: usize = cards.iter().product();
    let k = cards.len();
    let mut out = Vec::with_capacity(size);
    let mut state = vec![0usize; k];
    let mut idx = 0usize;
    for _ in 0..size {
        out.push(idx as u32);
        let mut j = k;
        while j > 0 {
            j -= 1;
            state[j] += 1;
            idx += target[j];
            if state[j] < cards[j] {
                break;
            }
            idx -= target[j] * cards[j];
            state[j] = 0;
        }
    }
    out
}

#[derive(Debug, Clone)]
struct Clique {
    vars: Vec<usize>,
    cards: Vec<usize>,
    size: usize,
}

#[derive(Debug, Clone)]
struct Sep {
    size: usize,
    /// The two cliques joined by this separator.
    ends: [usize; 2],
    /// `map[k][i]`: separator entry of entry `i` of clique `ends[k]`.
    map: [Vec<u32>; 2],
}

/// A factor that mentions fixed variables: sliced at query time.
#[derive(Debug, Clone)]
struct Sliced {
    clique: usize,
    values: Vec<f64>,
    /// Factor index of each clique entry, for fixed variables in state 0.
    hidden_map: Vec<u32>,
    /// (fixed variable, its stride in the factor).
    fixed: Vec<(usize, usize)>,
}

#[derive(Debug, Clone, Copy)]
struct Home {
    clique: usize,
    stride: usize,
    card: usize,
}

/// Size figures of a compiled tree.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TreeStats {
    /// Number of cliques.
    pub cliques: usize,
    /// Most variables in one clique.
    pub max_clique_vars: usize,
    /// Largest clique table.
    pub max_clique_size: usize,
    /// Total entries of all clique tables.
    pub total_size: usize,
}

/// The result of one query.
#[derive(Debug, Clone, PartialEq)]
pub struct Query {
    /// `P(query = s | evidence)` for every state `s`.
    pub posterior: Vec<f64>,
    /// Natural log of the probability (likelihood, for soft findings) of the evidence.
    pub log_evidence: f64,
}

/// Posteriors of every variable after a full propagation.
#[derive(Debug, Clone, PartialEq)]
pub struct Marginals {
    /// Per variable index: its posterior, or `None` for a variable outside the tree.
    pub posteriors: Vec<Option<Vec<f64>>>,
    /// Natural log of the probability of the evidence.
    pub log_evidence: f64,
}

/// A compiled junction tree.
#[derive(Debug, Clone)]
pub struct JunctionTree {
    cards: Vec<usize>,
    fixed: Vec<bool>,
    cliques: Vec<Clique>,
    seps: Vec<Sep>,
    /// Per clique: (neighbour clique, separator).
    adj: Vec<Vec<(usize, usize)>>,
    static_pot: Vec<Vec<f64>>,
    sliced: Vec<Sliced>,
    homes: Vec<Option<Home>>,
}

/// `x > 0` (false for NaN).
fn positive(x: f64) -> bool {
    x > 0.0
}

fn impossible() -> Error {
    Error::inconsistent("the evidence is impossible: it has probability 0 under the network")
}

impl JunctionTree {
    /// Compiles the whole network (no fixed variables).
    pub fn compile(net: &BayesNet) -> Result<JunctionTree> {
        let factors = (0..net.n()).map(|v| Factor::from_cpt(net, v)).collect();
        JunctionTree::from_factors(net.cardinalities(), factors, &[])
    }

    /// Compiles a tree for the product of `factors` over variables with cardinalities
    /// `cards`; the variables in `fixed` are instantiated by every query (see the module docs).
    #[expect(
        clippy::too_many_lines,
        reason = "the compilation steps (commented below: interaction graph, cliques, spanning tree, factor assignment) share the index tables they build"
    )]
    pub fn from_factors(
        cards: Vec<usize>,
        factors: Vec<Factor>,
        fixed: &[usize],
    ) -> Result<JunctionTree> {
        let nv = cards.len();
        let mut is_fixed = vec![false; nv];
        for &v in fixed {
            if v >= nv {
                return Err(Error::inconsistent(format!(
                    "fixed variable {v} out of range"
                )));
            }
            is_fixed[v] = true;
        }
        for f in &factors {
            let expect: usize = f
                .vars
                .iter()
                .map(|&v| cards.get(v).copied().unwrap_or(0))
                .product();
            if f.vars.iter().any(|&v| v >= nv) || f.values.len() != expect {
                return Err(Error::inconsistent(
                    "factor does not match the variables' cardinalities",
                ));
            }
        }
        // Hidden variables and their interaction graph.
        let mut in_model = vec![false; nv];
        for f in &factors {
            for &v in &f.vars {
                in_model[v] = true;
            }
        }
        let hidden: Vec<usize> = (0..nv).filter(|&v| in_model[v] && !is_fixed[v]).collect();
        let mut local = vec![usize::MAX; nv];
        for (i, &v) in hidden.iter().enumerate() {
            local[v] = i;
        }
        let h = hidden.len();
        let mut nb: Vec<BTreeSet<usize>> = vec![BTreeSet::new(); h];
        for f in &factors {
            let hv: Vec<usize> = f
                .vars
                .iter()
                .filter(|&&v| !is_fixed[v])
                .map(|&v| local[v])
                .collect();
            for (a, &x) in hv.iter().enumerate() {
                for &y in &hv[a + 1..] {
                    nb[x].insert(y);
                    nb[y].insert(x);
                }
            }
        }
        let clique_sets = triangulate(&hidden, &cards, nb);
        let mut cliques: Vec<Clique> = clique_sets
            .into_iter()
            .map(|set| {
                let vars: Vec<usize> = set.into_iter().map(|i| hidden[i]).collect();
                let cc: Vec<usize> = vars.iter().map(|&v| cards[v]).collect();
                Clique {
                    size: cc.iter().product(),
                    vars,
                    cards: cc,
                }
            })
            .collect();
        if cliques.is_empty() {
            cliques.push(Clique {
                vars: vec![],
                cards: vec![],
                size: 1,
            });
        }
        let total: f64 = cliques
            .iter()
            .map(|c| c.cards.iter().map(|&r| r as f64).product::<f64>())
            .sum();
        if total > MAX_TABLE_ENTRIES {
            let big = cliques.iter().map(|c| c.vars.len()).max().unwrap_or(0);
            return Err(Error::too_large(format!(
                "exact inference needs clique tables of {total:.3e} entries in total (largest clique: {big} variables); the limit is {MAX_TABLE_ENTRIES:.3e}: the network is too densely connected"
            )));
        }
        // Junction tree: maximum spanning tree on separator sizes.
        let k = cliques.len();
        let mut pairs: Vec<(usize, usize, usize)> = Vec::new();
        for a in 0..k {
            for b in a + 1..k {
                let w = intersect(&cliques[a].vars, &cliques[b].vars).len();
                pairs.push((w, a, b));
            }
        }
        pairs.sort_by(|x, y| y.0.cmp(&x.0).then(x.1.cmp(&y.1)).then(x.2.cmp(&y.2)));
        let mut uf: Vec<usize> = (0..k).collect();
        fn find(uf: &mut [usize], mut x: usize) -> usize {
            while uf[x] != x {
                uf[x] = uf[uf[x]];
                x = uf[x];
            }
            x
        }
        let mut seps = Vec::new();
        let mut adj = vec![Vec::new(); k];
        for (_, a, b) in pairs {
            let (ra, rb) = (find(&mut uf, a), find(&mut uf, b));
            if ra == rb {
                continue;
            }
            uf[ra] = rb;
            let sv = intersect(&cliques[a].vars, &cliques[b].vars);
            let sc: Vec<usize> = sv.iter().map(|&v| cards[v]).collect();
            let ss = strides(&sc);
            let map_for = |c: &Clique| {
                let t: Vec<usize> = c
                    .vars
                    .iter()
                    .map(|v| sv.iter().position(|x| x == v).map_or(0, |p| ss[p]))
                    .collect();
                index_map(&c.cards, &t)
            };
            let id = seps.len();
            seps.push(Sep {
                size: sc.iter().product(),
                ends: [a, b],
                map: [map_for(&cliques[a]), map_for(&cliques[b])],
            });
            adj[a].push((b, id));
            adj[b].push((a, id));
        }
        // Factor assignment.
        let mut static_pot: Vec<Vec<f64>> = cliques.iter().map(|c| vec![1.0; c.size]).collect();
        let mut sliced = Vec::new();
        for f in factors {
            let hv: Vec<usize> = f.vars.iter().copied().filter(|&v| !is_fixed[v]).collect();
            let c = (0..k)
                .filter(|&c| hv.iter().all(|v| cliques[c].vars.contains(v)))
                .min_by_key(|&c| (cliques[c].size, c))
                .ok_or_else(|| Error::internal("internal: no clique holds a factor"))?;
            let fc: Vec<usize> = f.vars.iter().map(|&v| cards[v]).collect();
            let fs = strides(&fc);
            let t: Vec<usize> = cliques[c]
                .vars
                .iter()
                .map(|v| f.vars.iter().position(|x| x == v).map_or(0, |p| fs[p]))
                .collect();
            let hidden_map = index_map(&cliques[c].cards, &t);
            let fixed_here: Vec<(usize, usize)> = f
                .vars
                .iter()
                .enumerate()
                .filter(|(_, &v)| is_fixed[v])
                .map(|(p, &v)| (v, fs[p]))
                .collect();
            if fixed_here.is_empty() {
                for (x, &m) in static_pot[c].iter_mut().zip(&hidden_map) {
                    *x *= f.values[m as usize];
                }
            } else {
                sliced.push(Sliced {
                    clique: c,
                    values: f.values,
                    hidden_map,
                    fixed: fixed_here,
                });
            }
        }
        let mut homes = vec![None; nv];
        for &v in &hidden {
            #[expect(
                clippy::expect_used,
                reason = "the triangulation puts every hidden variable in at least one clique"
            )]
            let c = (0..k)
                .filter(|&c| cliques[c].vars.contains(&v))
                .min_by_key(|&c| (cliques[c].size, c))
                .expect("every hidden variable is in a clique");
            let p = cliques[c].vars.iter().position(|&x| x == v).unwrap_or(0);
            homes[v] = Some(Home {
                clique: c,
                stride: strides(&cliques[c].cards)[p],
                card: cards[v],
            });
        }
        Ok(JunctionTree {
            cards,
            fixed: is_fixed,
            cliques,
            seps,
            adj,
            static_pot,
            sliced,
            homes,
        })
    }

    /// Size figures.
    pub fn stats(&self) -> TreeStats {
        TreeStats {
            cliques: self.cliques.len(),
            max_clique_vars: self.cliques.iter().map(|c| c.vars.len()).max().unwrap_or(0),
            max_clique_size: self.cliques.iter().map(|c| c.size).max().unwrap_or(0),
            total_size: self.cliques.iter().map(|c| c.size).sum(),
        }
    }

    /// Whether variable `v` is a hidden variable of the tree (one that can be queried).
    pub fn contains(&self, v: usize) -> bool {
        self.homes.get(v).is_some_and(Option::is_some)
    }

    /// The posterior of `q` given `evidence` (see [`JunctionTree::query`]).
    pub fn posterior(&self, q: usize, evidence: &Evidence) -> Result<Vec<f64>> {
        Ok(self.query(q, evidence)?.posterior)
    }

    /// The posterior of `q` and the probability of `evidence`. Fixed variables need a hard
    /// finding; findings on variables outside the tree are ignored. A query variable with a
    /// hard finding gets that state with probability 1 (the evidence is still checked).
    pub fn query(&self, q: usize, evidence: &Evidence) -> Result<Query> {
        let (fixed_vals, lik) = self.split_evidence(evidence)?;
        if q < self.fixed.len() && self.fixed[q] {
            let mut post = vec![0.0; self.cards[q]];
            post[fixed_vals[q]] = 1.0;
            let root = 0;
            let (_, log_evidence) = self.run(&fixed_vals, &lik, root, None)?;
            return Ok(Query {
                posterior: post,
                log_evidence,
            });
        }
        let home = self.home(q)?;
        let (post, log_evidence) = self.run(&fixed_vals, &lik, home.clique, Some(q))?;
        Ok(Query {
            posterior: post.unwrap_or_default(),
            log_evidence,
        })
    }

    /// Posteriors of every hidden variable (full collect and distribute).
    pub fn marginals(&self, evidence: &Evidence) -> Result<Marginals> {
        let (fixed_vals, pots, log_evidence) = self.propagate(evidence)?;
        let mut posteriors = vec![None; self.cards.len()];
        for v in 0..self.cards.len() {
            if let Some(h) = self.homes[v] {
                posteriors[v] = Some(marginal(&pots[h.clique], h)?);
            } else if self.fixed[v] {
                let mut p = vec![0.0; self.cards[v]];
                p[fixed_vals[v]] = 1.0;
                posteriors[v] = Some(p);
            }
        }
        Ok(Marginals {
            posteriors,
            log_evidence,
        })
    }

    /// A full collect and distribute: the fixed values, the calibrated clique potentials
    /// (each proportional to the posterior of its clique's variables) and the log
    /// probability of the evidence.
    #[allow(clippy::type_complexity)]
    fn propagate(&self, evidence: &Evidence) -> Result<(Vec<usize>, Vec<Vec<f64>>, f64)> {
        let (fixed_vals, lik) = self.split_evidence(evidence)?;
        let lik_ref: Vec<(usize, &[f64])> = lik.iter().map(|(v, l)| (*v, l.as_slice())).collect();
        let mut pots = self.potentials(&fixed_vals, &lik_ref);
        let root = 0;
        let (order, parent) = self.order_from(root);
        let mut msgs: Vec<Vec<f64>> = vec![Vec::new(); self.seps.len()];
        let log_z = self.collect(&mut pots, &order, &parent, Some(&mut msgs))?;
        let total: f64 = pots[root].iter().sum();
        if !positive(total) {
            return Err(impossible());
        }
        // Distribute: parents before children.
        for &c in &order {
            let Some((p, s)) = parent[c] else { continue };
            let sep = &self.seps[s];
            let (kc, kp) = if sep.ends[0] == c { (0, 1) } else { (1, 0) };
            let mut m = vec![0.0; sep.size];
            for (x, &j) in pots[p].iter().zip(&sep.map[kp]) {
                m[j as usize] += x;
            }
            let sum: f64 = m.iter().sum();
            let old = &msgs[s];
            for (j, x) in m.iter_mut().enumerate() {
                *x = if old[j] > 0.0 { *x / sum / old[j] } else { 0.0 };
            }
            for (x, &j) in pots[c].iter_mut().zip(&sep.map[kc]) {
                *x *= m[j as usize];
            }
        }
        Ok((fixed_vals, pots, log_z + total.ln()))
    }

    /// Where to read the joint posterior of the hidden variables `vars` (distinct, in this
    /// order, the last fastest): the smallest clique holding them all, and per clique entry
    /// the entry of the joint's table. A CPT's family (parents, then the child) always has
    /// one, since every factor sits in a clique holding its variables.
    pub(crate) fn family_map(&self, vars: &[usize]) -> Result<FamilyMap> {
        if vars.iter().any(|&v| v >= self.cards.len() || self.fixed[v]) {
            return Err(Error::internal(
                "internal: a family map over a fixed or unknown variable",
            ));
        }
        let clique = (0..self.cliques.len())
            .filter(|&c| vars.iter().all(|v| self.cliques[c].vars.contains(v)))
            .min_by_key(|&c| (self.cliques[c].size, c))
            .ok_or_else(|| Error::internal("internal: no clique holds the family"))?;
        let fc: Vec<usize> = vars.iter().map(|&v| self.cards[v]).collect();
        let fs = strides(&fc);
        let t: Vec<usize> = self.cliques[clique]
            .vars
            .iter()
            .map(|v| vars.iter().position(|x| x == v).map_or(0, |p| fs[p]))
            .collect();
        Ok(FamilyMap {
            clique,
            map: index_map(&self.cliques[clique].cards, &t),
            size: fc.iter().product(),
        })
    }

    /// The calibrated clique potentials after a full propagation of `evidence` (read them
    /// with [`FamilyMap::posterior`]) and the log probability of the evidence.
    pub(crate) fn calibrated(&self, evidence: &Evidence) -> Result<(Vec<Vec<f64>>, f64)> {
        let (_, pots, log_evidence) = self.propagate(evidence)?;
        Ok((pots, log_evidence))
    }
}

/// Where a family's joint posterior is read from calibrated clique potentials
/// ([`JunctionTree::family_map`]).
#[derive(Debug, Clone)]
pub(crate) struct FamilyMap {
    clique: usize,
    map: Vec<u32>,
    size: usize,
}

impl FamilyMap {
    /// The normalised joint posterior of the family, added (times `weight`) into `out`
    /// (the family's table, the last variable fastest).
    pub(crate) fn add_posterior(&self, pots: &[Vec<f64>], weight: f64, out: &mut [f64]) {
        let pot = &pots[self.clique];
        let total: f64 = pot.iter().sum();
        if !positive(total) || out.len() != self.size {
            return;
        }
        let k = weight / total;
        for (&x, &j) in pot.iter().zip(&self.map) {
            out[j as usize] += x * k;
        }
    }
}

impl JunctionTree {
    fn home(&self, q: usize) -> Result<Home> {
        self.homes.get(q).copied().flatten().ok_or_else(|| {
            Error::inconsistent(format!("variable {q} is not part of this junction tree"))
        })
    }

    /// Fixed values (by variable) and likelihoods of hidden variables.
    #[allow(clippy::type_complexity)]
    fn split_evidence(&self, evidence: &Evidence) -> Result<(Vec<usize>, Vec<(usize, Vec<f64>)>)> {
        let mut fixed_vals = vec![0usize; self.cards.len()];
        let mut seen = vec![false; self.cards.len()];
        let mut lik = Vec::new();
        for (v, f) in evidence.iter() {
            if v >= self.cards.len() {
                return Err(Error::inconsistent(format!(
                    "evidence on unknown variable {v}"
                )));
            }
            let r = self.cards[v];
            match f {
                Finding::Hard(s) if *s >= r => {
                    return Err(Error::inconsistent(format!(
                        "evidence on variable {v}: state {s} out of range"
                    )))
                }
                Finding::Soft(w) if w.len() != r => {
                    return Err(Error::inconsistent(format!(
                        "soft evidence on variable {v} has {} weights, expected {r}",
                        w.len()
                    )))
                }
                _ => {}
            }
            if self.fixed[v] {
                match f {
                    Finding::Hard(s) => {
                        fixed_vals[v] = *s;
                        seen[v] = true;
                    }
                    Finding::Soft(_) => {
                        return Err(Error::inconsistent(format!(
                            "variable {v} was compiled as always observed and needs hard evidence"
                        )))
                    }
                }
            } else if self.homes[v].is_some() {
                lik.push((v, f.likelihood(r)));
            }
        }
        if let Some(v) = (0..self.cards.len()).find(|&v| self.fixed[v] && !seen[v]) {
            return Err(Error::inconsistent(format!(
                "variable {v} was compiled as always observed but has no evidence"
            )));
        }
        Ok((fixed_vals, lik))
    }

    /// Initial clique potentials for fixed values and likelihoods.
    fn potentials(&self, fixed_vals: &[usize], lik: &[(usize, &[f64])]) -> Vec<Vec<f64>> {
        let mut pots = self.static_pot.clone();
        for s in &self.sliced {
            let off: usize = s.fixed.iter().map(|&(v, st)| fixed_vals[v] * st).sum();
            let vals = &s.values[off..];
            for (x, &m) in pots[s.clique].iter_mut().zip(&s.hidden_map) {
                *x *= vals[m as usize];
            }
        }
        for &(v, l) in lik {
            if let Some(h) = self.homes[v] {
                for (i, x) in pots[h.clique].iter_mut().enumerate() {
                    *x *= l[(i / h.stride) % h.card];
                }
            }
        }
        pots
    }

    /// Depth-first order from `root` (parents before children) and each clique's parent edge.
    #[allow(clippy::type_complexity)]
    fn order_from(&self, root: usize) -> (Vec<usize>, Vec<Option<(usize, usize)>>) {
        let k = self.cliques.len();
        let mut parent = vec![None; k];
        let mut seen = vec![false; k];
        let mut order = Vec::with_capacity(k);
        let mut stack = vec![root];
        seen[root] = true;
        while let Some(c) = stack.pop() {
            order.push(c);
            for &(d, s) in &self.adj[c] {
                if !seen[d] {
                    seen[d] = true;
                    parent[d] = Some((c, s));
                    stack.push(d);
                }
            }
        }
        (order, parent)
    }

    /// Collects towards the root of `order`; returns the log of the message scales.
    fn collect(
        &self,
        pots: &mut [Vec<f64>],
        order: &[usize],
        parent: &[Option<(usize, usize)>],
        mut keep: Option<&mut Vec<Vec<f64>>>,
    ) -> Result<f64> {
        let mut log_z = 0.0;
        for &c in order.iter().rev() {
            let Some((p, s)) = parent[c] else { continue };
            let sep = &self.seps[s];
            let (kc, kp) = if sep.ends[0] == c { (0, 1) } else { (1, 0) };
            let mut m = vec![0.0; sep.size];
            for (x, &j) in pots[c].iter().zip(&sep.map[kc]) {
                m[j as usize] += x;
            }
            let sum: f64 = m.iter().sum();
            if !positive(sum) {
                return Err(impossible());
            }
            for x in m.iter_mut() {
                *x /= sum;
            }
            log_z += sum.ln();
            for (x, &j) in pots[p].iter_mut().zip(&sep.map[kp]) {
                *x *= m[j as usize];
            }
            if let Some(keep) = keep.as_deref_mut() {
                keep[s] = m;
            }
        }
        Ok(log_z)
    }

    /// One collect pass to `root`; the posterior of `q` (held by `root`) when given.
    pub(crate) fn run(
        &self,
        fixed_vals: &[usize],
        lik: &[(usize, Vec<f64>)],
        root: usize,
        q: Option<usize>,
    ) -> Result<(Option<Vec<f64>>, f64)> {
        let lik_ref: Vec<(usize, &[f64])> = lik.iter().map(|(v, l)| (*v, l.as_slice())).collect();
        self.run_ref(fixed_vals, &lik_ref, root, q)
    }

    /// [`JunctionTree::run`] with borrowed likelihoods.
    pub(crate) fn run_ref(
        &self,
        fixed_vals: &[usize],
        lik: &[(usize, &[f64])],
        root: usize,
        q: Option<usize>,
    ) -> Result<(Option<Vec<f64>>, f64)> {
        let mut pots = self.potentials(fixed_vals, lik);
        let (order, parent) = self.order_from(root);
        let log_z = self.collect(&mut pots, &order, &parent, None)?;
        let total: f64 = pots[root].iter().sum();
        if !positive(total) {
            return Err(impossible());
        }
        let post = match q {
            Some(q) => Some(marginal(&pots[root], self.home(q)?)?),
            None => None,
        };
        Ok((post, log_z + total.ln()))
    }

    /// The home clique of hidden variable `q` (the root its queries collect to).
    pub(crate) fn home_clique(&self, q: usize) -> Result<usize> {
        Ok(self.home(q)?.clique)
    }
}

/// The normalised marginal of a home variable from its clique's potential.
fn marginal(pot: &[f64], h: Home) -> Result<Vec<f64>> {
    let mut out = vec![0.0; h.card];
    for (i, &x) in pot.iter().enumerate() {
        out[(i / h.stride) % h.card] += x;
    }
    let sum: f64 = out.iter().sum();
    if !positive(sum) {
        return Err(impossible());
    }
    for x in out.iter_mut() {
        *x /= sum;
    }
    Ok(out)
}

fn intersect(a: &[usize], b: &[usize]) -> Vec<usize> {
    a.iter().copied().filter(|x| b.contains(x)).collect()
}

/// Weighted min-fill elimination; returns the maximal elimination cliques (local indices,
/// sorted sets).
fn triangulate(
    hidden: &[usize],
    cards: &[usize],
    mut nb: Vec<BTreeSet<usize>>,
) -> Vec<BTreeSet<usize>> {
    let h = hidden.len();
    let lncard: Vec<f64> = hidden.iter().map(|&v| (cards[v] as f64).ln()).collect();
    let mut alive = vec![true; h];
    let mut cliques: Vec<BTreeSet<usize>> = Vec::new();
    for _ in 0..h {
        let mut best: Option<(usize, f64, usize)> = None;
        for v in (0..h).filter(|&v| alive[v]) {
            let ns: Vec<usize> = nb[v].iter().copied().collect();
            let mut fill = 0;
            for (a, &x) in ns.iter().enumerate() {
                for &y in &ns[a + 1..] {
                    if !nb[x].contains(&y) {
                        fill += 1;
                    }
                }
            }
            let w: f64 = lncard[v] + ns.iter().map(|&x| lncard[x]).sum::<f64>();
            let better = match best {
                None => true,
                Some((bf, bw, _)) => fill < bf || (fill == bf && w < bw - 1e-12),
            };
            if better {
                best = Some((fill, w, v));
            }
        }
        #[expect(
            clippy::expect_used,
            reason = "the elimination loop runs once per live variable"
        )]
        let (_, _, v) = best.expect("a live variable remains");
        let ns: Vec<usize> = nb[v].iter().copied().collect();
        for (a, &x) in ns.iter().enumerate() {
            for &y in &ns[a + 1..] {
                nb[x].insert(y);
                nb[y].insert(x);
            }
        }
        for &x in &ns {
            nb[x].remove(&v);
        }
        alive[v] = false;
        let mut c: BTreeSet<usize> = ns.into_iter().collect();
        c.insert(v);
        if !cliques.iter().any(|k| c.is_subset(k)) {
            cliques.push(c);
        }
    }
    cliques
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::network::bayesnet::{Cpt, Variable};

    fn states(k: usize) -> Vec<String> {
        (0..k).map(|s| format!("s{s}")).collect()
    }

    /// A -> B -> C, A -> C, D isolated.
    fn small() -> BayesNet {
        BayesNet::new(
            "small",
            vec![
                Variable::new("A", states(2)),
                Variable::new("B", states(3)),
                Variable::new("C", states(2)),
                Variable::new("D", states(2)),
            ],
            vec![
                Cpt {
                    parents: vec![],
                    values: vec![0.3, 0.7],
                },
                Cpt {
                    parents: vec![0],
                    values: vec![0.2, 0.5, 0.3, 0.6, 0.1, 0.3],
                },
                Cpt {
                    parents: vec![1, 0],
                    values: vec![0.9, 0.1, 0.4, 0.6, 0.5, 0.5, 0.2, 0.8, 0.7, 0.3, 0.0, 1.0],
                },
                Cpt {
                    parents: vec![],
                    values: vec![0.25, 0.75],
                },
            ],
        )
        .unwrap()
    }

    /// Brute-force posterior by enumerating the joint.
    fn brute(net: &BayesNet, q: usize, ev: &Evidence) -> Option<Vec<f64>> {
        let card = net.cardinalities();
        let n = net.n();
        let mut post = vec![0.0; card[q]];
        let mut st = vec![0usize; n];
        loop {
            let mut p = 1.0;
            for v in 0..n {
                let c = net.config_index(
                    v,
                    &net.cpts[v]
                        .parents
                        .iter()
                        .map(|&x| st[x])
                        .collect::<Vec<_>>(),
                );
                p *= net.cpts[v].values[c * card[v] + st[v]];
                if let Some(f) = ev.get(v) {
                    p *= f.likelihood(card[v])[st[v]];
                }
            }
            post[st[q]] += p;
            let mut j = 0;
            while j < n {
                st[j] += 1;
                if st[j] < card[j] {
                    break;
                }
                st[j] = 0;
                j += 1;
            }
            if j == n {
                break;
            }
        }
        let s: f64 = post.iter().sum();
        (s > 0.0).then(|| post.iter().map(|x| x / s).collect())
    }

    #[test]
    fn index_map_matches_direct_computation() {
        let m = index_map(&[2, 3], &[1, 2]);
        assert_eq!(m, vec![0, 2, 4, 1, 3, 5]);
    }

    #[test]
    fn matches_brute_force_with_hard_and_soft_evidence() {
        let net = small();
        let jt = JunctionTree::compile(&net).unwrap();
        let cases = vec![
            Evidence::new(),
            Evidence::new().hard(2, 1),
            Evidence::new().hard(2, 0).soft(1, vec![0.2, 1.0, 0.5]),
            Evidence::new().soft(0, vec![0.9, 0.1]).hard(3, 1),
        ];
        for ev in &cases {
            let m = jt.marginals(ev).unwrap();
            for q in 0..net.n() {
                let b = brute(&net, q, ev).unwrap();
                let got = jt.posterior(q, ev).unwrap();
                let all = m.posteriors[q].as_ref().unwrap();
                for s in 0..b.len() {
                    assert!((got[s] - b[s]).abs() < 1e-12, "q {q} {got:?} vs {b:?}");
                    assert!((all[s] - b[s]).abs() < 1e-12, "q {q} {all:?} vs {b:?}");
                }
            }
        }
    }

    #[test]
    fn probability_of_evidence() {
        let net = small();
        let jt = JunctionTree::compile(&net).unwrap();
        // P(D = s1) = 0.75, independent part.
        let q = jt.query(0, &Evidence::new().hard(3, 1)).unwrap();
        assert!((q.log_evidence - 0.75f64.ln()).abs() < 1e-12);
        // P(A = s0, C = s1) = 0.3 * Σ_b P(b | a0) P(c1 | b, a0); C's configs are (B, A), A fastest.
        let q = jt.query(1, &Evidence::new().hard(0, 0).hard(2, 1)).unwrap();
        let p: f64 = 0.3 * (0.2 * 0.1 + 0.5 * 0.5 + 0.3 * 0.3);
        assert!((q.log_evidence - p.ln()).abs() < 1e-12);
    }

    #[test]
    fn impossible_evidence_is_an_error() {
        let net = small();
        let jt = JunctionTree::compile(&net).unwrap();
        // C = s0 is impossible given B = s2 and A = s1 (P = 0.0).
        let ev = Evidence::new().hard(0, 1).hard(1, 2).hard(2, 0);
        let e = jt.posterior(3, &ev).unwrap_err();
        assert_eq!(e.kind(), crate::ErrorKind::Inconsistent, "{e}");
        assert!(e.to_string().contains("impossible"), "{e}");
        assert!(jt.marginals(&ev).is_err());
        let ev = Evidence::new()
            .soft(0, vec![0.0, 1.0])
            .hard(1, 2)
            .hard(2, 0);
        assert!(jt.posterior(1, &ev).is_err());
    }

    #[test]
    fn fixed_variables_slice_factors() {
        let net = small();
        let factors = (0..net.n()).map(|v| Factor::from_cpt(&net, v)).collect();
        let jt = JunctionTree::from_factors(net.cardinalities(), factors, &[1]).unwrap();
        assert!(!jt.contains(1));
        for b in 0..3 {
            let ev = Evidence::new().hard(1, b).soft(2, vec![0.3, 0.6]);
            let got = jt.posterior(0, &ev).unwrap();
            let want = brute(&net, 0, &ev).unwrap();
            assert!((got[0] - want[0]).abs() < 1e-12);
        }
        assert!(jt.posterior(0, &Evidence::new()).is_err());
    }
}
