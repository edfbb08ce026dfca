//! Fitting a mixed (CLG) network to data, its log-likelihood, and classification with
//! Gaussian evidence (issue 26).
//!
//! [`fit_clg`] takes a DAG over a [`Dataset`]'s nodes (discrete and Gaussian) and returns a
//! validated [`ClgNetwork`] (the model of [`crate::network::clg`]) with the
//! maximum-likelihood parameters of every node; a node's parents are listed by kind, each
//! kind in the DAG's (index) order, so configurations are numbered over the discrete
//! parents in index order, the last fastest.
//!
//! # Estimators
//!
//! - **Discrete node, discrete parents** ([`LocalModel::Table`]): the CPT of
//!   [`crate::infer::fit`] (the same code path: counts, soft weights included, and the
//!   [`Prior`]; an unseen configuration gets the uniform row).
//! - **Gaussian node** `Y` (`d` dimensions) with discrete parents `D` and continuous parents
//!   `X` (`P` columns): for every configuration `c` of `D` that occurs (`n_c` rows), the
//!   multivariate least-squares regression `Y ≈ a_c + B_c x` with an intercept, and the MLE
//!   residual covariance `Σ̂_c = R_cᵀR_c / n_c` — the estimators of
//!   [`crate::score::gaussian`], whose least-squares routine this module calls, so that a
//!   regressor that is constant in a configuration, or collinear with the ones before it, is
//!   dropped there (coefficient 0) exactly as the score drops it. A configuration the data
//!   never show holds the regression *pooled* over every row (ignoring `D`) with
//!   `rows: 0`.
//! - **Discrete node** `T` (`r` states) **with continuous parents** `Z` (`P` columns) and
//!   discrete parents `D` ([`LocalModel::Mixture`], the conditional Gaussian model of
//!   Andrews, Ramsey & Cooper 2018): `P(t | c)` as a CPT of `T | D` (counts and the prior,
//!   as above) and, per cell `(c, t)` that occurs, the ML mean and covariance of `Z` over its
//!   rows; an unseen cell holds the mean and covariance of `Z` over every row.
//!
//! The discrete configurations of the Gaussian terms use the hard codes of the discrete
//! nodes (a node with soft weights enters by its most probable state, as in
//! [`crate::score::mixed`]); only the CPTs ([`LocalModel::Table`] and the `P(t | c)` of a
//! Mixture) use soft weights.
//!
//! # The ridge rule
//!
//! The rule of [`crate::score::gaussian`]: a covariance whose Cholesky pivot `j` is at most
//! `λ · v_j` (`v` the MLE variances of the columns over all rows, 1 for a constant column;
//! `λ` = [`ClgFitOptions::ridge`], default [`DEFAULT_RIDGE`]) is replaced by
//! `Σ̃ = Σ̂ + λ · diag(v)` (with `λ` raised tenfold until the factorisation succeeds, should
//! rounding have left `Σ̂` slightly indefinite). A fit with too few rows — `n_c ≤ P' + d`
//! with `P'` the regressors kept — has a singular `Σ̂` in exact arithmetic and is ridged
//! whatever the rounding. Every ridged fit is listed in [`ClgFitted::ridged`] (node,
//! configuration, state of a Mixture cell). With the score's own `λ`, the fitted
//! log-likelihood of a ridged family is the score's too (the exact likelihood at `Σ̃`).
//!
//! # Log-likelihood
//!
//! [`clg_log_likelihood`] is `Σ_rows ln p(row)` with the density of
//! [`crate::infer::clg_infer`]: a CPT entry per Table node, `N(y; a_c + B_c x, Σ_c)` per
//! Gaussian node and `P(t | c, z) = P(t | c) N(z; μ_ct, Σ_ct) / Σ_t' P(t' | c) N(z; μ_ct', Σ_ct')`
//! per Mixture node; summed exactly ([`OrderFreeSum`]) so that it does not depend on the
//! order of the nodes. Without Mixture nodes it equals the sum of the conditional Gaussian
//! local log-likelihoods of [`crate::score::mixed`] for an MLE fit. (A Mixture node's term is
//! not the CG score's, which divides by a single Gaussian of `Z | c` rather than by the
//! mixture.)
//!
//! # Classification
//!
//! [`classify_clg`] computes `P(target | row)` for every row with one [`ClgEngine`], the rows
//! in parallel (each independently, so the result does not depend on the thread count), and
//! [`evaluate_clg`] the confusion matrix against the data's target column.

use rayon::prelude::*;

use crate::data::dataset::Dataset;
use crate::infer::clg_infer::{ClgEngine, MixedEvidence};
use crate::infer::confusion::ConfusionMatrix;
use crate::infer::fit::{check_prior, fit_cpt, Prior, MAX_CPT_ENTRIES};
use crate::network::clg::{
    cholesky, ClgKind, ClgNet, ClgNetwork, ClgNode, LocalModel, ParentGaussian, Regression,
};
use crate::network::dag::Dag;
use crate::score::gaussian::{
    least_squares, overall_variance, regularised_covariance, Covariance, DEFAULT_RIDGE,
};
use crate::score::sum::OrderFreeSum;
use crate::{Error, Result};

/// `ln 2π`.
const LN_2PI: f64 = 1.837_877_066_409_345_5;

/// Settings of [`fit_clg`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClgFitOptions {
    /// The ridge `λ > 0` of the module doc, relative to each column's overall variance.
    pub ridge: f64,
}

impl Default for ClgFitOptions {
    fn default() -> Self {
        ClgFitOptions {
            ridge: DEFAULT_RIDGE,
        }
    }
}

/// A fit whose covariance was ridged (see the module doc).
#[derive(Debug, Clone, PartialEq)]
pub struct RidgedFit {
    /// The node.
    pub node: String,
    /// The configuration of its discrete parents, or `None` for the fit pooled over every
    /// row (which the unseen configurations or cells hold).
    pub configuration: Option<usize>,
    /// The discrete parents' states of that configuration, `(parent, state)` (empty for the
    /// pooled fit or a node without discrete parents).
    pub assignment: Vec<(String, String)>,
    /// For a Mixture node's cell, the node's state.
    pub state: Option<String>,
    /// Rows the fit was made on.
    pub rows: usize,
}

/// A fitted mixed network and what fitting noticed.
#[derive(Debug, Clone, PartialEq)]
pub struct ClgFitted {
    /// The network, named `fitted`: the data's nodes (same order), kinds, states and dims.
    pub net: ClgNetwork,
    /// The ridged fits, by node order then configuration.
    pub ridged: Vec<RidgedFit>,
    /// Per node, what the data never show: the configurations of the discrete parents
    /// (Table: given the uniform row; Gaussian: given the pooled regression), or for a
    /// Mixture node the cells `c * r + t` (given the pooled Gaussian).
    pub unseen: Vec<Vec<usize>>,
    /// The log-likelihood of the training data under the fit ([`clg_log_likelihood`]).
    pub log_likelihood: f64,
}

/// Fits every node of `dag` (over `data`'s nodes, same indices) as in the module doc, with
/// `prior` for the discrete tables, and validates the network.
pub fn fit_clg(data: &Dataset, dag: &Dag, prior: Prior, opts: &ClgFitOptions) -> Result<ClgFitted> {
    let n = data.n();
    if dag.n() != n {
        return Err(Error::inconsistent(format!(
            "the DAG has {} nodes but the data have {n}",
            dag.n()
        )));
    }
    check_prior(prior)?;
    if !(opts.ridge.is_finite() && opts.ridge > 0.0) {
        return Err(Error::bad_param(format!(
            "the ridge must be positive and finite, got {}",
            opts.ridge
        )));
    }
    if data.has_gaussian() && data.rows() == 0 {
        return Err(Error::no_data(
            "no rows to fit the Gaussian nodes on".to_string(),
        ));
    }
    if data.rows() > u32::MAX as usize {
        return Err(Error::too_large(format!(
            "{} rows: a mixed fit takes at most {} rows",
            data.rows(),
            u32::MAX
        )));
    }
    let mut nodes = Vec::with_capacity(n);
    let mut ridged = Vec::new();
    let mut unseen = Vec::with_capacity(n);
    for v in 0..n {
        let (cont, disc): (Vec<usize>, Vec<usize>) =
            dag.parents(v).iter().partition(|&&p| data.is_gaussian(p));
        let names = |ps: &[usize]| ps.iter().map(|&p| data.name(p).to_string()).collect();
        let family = Family {
            data,
            v,
            disc: &disc,
            cont: &cont,
            ridge: opts.ridge,
        };
        let (kind, model, missing) = if let Some(cols) = data.gaussian(v) {
            let (model, missing) = family.regressions(&mut ridged)?;
            (ClgKind::Gaussian { dims: cols.len() }, model, missing)
        } else {
            let kind = ClgKind::Discrete {
                states: data.states(v).to_vec(),
            };
            if cont.is_empty() {
                let (values, missing) = fit_cpt(data, v, &disc, prior)?;
                (kind, LocalModel::Table { values }, missing)
            } else {
                let (model, missing) = family.mixture(prior, &mut ridged)?;
                (kind, model, missing)
            }
        };
        unseen.push(missing);
        nodes.push(ClgNode {
            name: data.name(v).to_string(),
            kind,
            discrete_parents: names(&disc),
            continuous_parents: names(&cont),
            model,
        });
    }
    let net = ClgNet {
        name: "fitted".into(),
        nodes,
    }
    .validate()?;
    let log_likelihood = clg_log_likelihood(&net, data)?;
    Ok(ClgFitted {
        net,
        ridged,
        unseen,
        log_likelihood,
    })
}

/// One family to fit: node `v`, its discrete and continuous parents (index order).
struct Family<'a> {
    data: &'a Dataset,
    v: usize,
    disc: &'a [usize],
    cont: &'a [usize],
    ridge: f64,
}

impl Family<'_> {
    /// The columns of the continuous parents, concatenated in order.
    fn parent_columns(&self) -> Vec<&[f64]> {
        gaussian_columns(self.data, self.cont)
    }

    /// The number of configurations of the discrete parents (times `extra`), refused when
    /// the model would hold more than [`MAX_CPT_ENTRIES`] numbers (`per` each).
    fn configurations(&self, extra: usize, per: usize) -> Result<usize> {
        let q: f64 = self
            .disc
            .iter()
            .map(|&p| self.data.cardinality(p) as f64)
            .product::<f64>()
            * extra as f64;
        if q * per as f64 > MAX_CPT_ENTRIES {
            return Err(Error::too_large(format!(
                "the model of '{}' would hold {:.3e} numbers ({} discrete parents); the limit is {MAX_CPT_ENTRIES:.3e}",
                self.data.name(self.v),
                q * per as f64,
                self.disc.len()
            )));
        }
        Ok(q as usize)
    }

    /// The rows of every configuration of the discrete parents (and, with `with_child`,
    /// the node's own state, fastest), by hard codes; `q` groups.
    fn groups(&self, q: usize, with_child: bool) -> std::collections::BTreeMap<usize, Vec<u32>> {
        let data = self.data;
        let mut members: Vec<usize> = self.disc.to_vec();
        if with_child {
            members.push(self.v);
        }
        let mut groups: std::collections::BTreeMap<usize, Vec<u32>> = Default::default();
        for row in 0..data.rows() {
            let mut c = 0;
            for &m in &members {
                c = c * data.cardinality(m) + data.codes(m).get(row);
            }
            debug_assert!(c < q);
            groups.entry(c).or_default().push(row as u32);
        }
        groups
    }

    /// The states of the discrete parents in configuration `c`.
    fn assignment(&self, mut c: usize) -> Vec<(String, String)> {
        let mut out = Vec::with_capacity(self.disc.len());
        for &p in self.disc.iter().rev() {
            let r = self.data.cardinality(p);
            out.push((
                self.data.name(p).to_string(),
                self.data.states(p)[c % r].clone(),
            ));
            c /= r;
        }
        out.reverse();
        out
    }

    /// The covariance of the ridge rule from the residual scatter of `rows` rows; whether it
    /// was ridged.
    fn covariance(
        &self,
        scatter: &[f64],
        rows: usize,
        d: usize,
        scale: &[f64],
        force: bool,
    ) -> Result<(Vec<f64>, bool)> {
        match regularised_covariance(scatter, rows, d, scale, self.ridge, force) {
            Covariance::Mle { sigma, .. } => Ok((sigma, false)),
            Covariance::Ridged { ridged, .. } => Ok((ridged, true)),
            Covariance::Overflow => Err(Error::too_large(format!(
                "node '{}': the values are too large for a covariance in f64",
                self.data.name(self.v)
            ))),
        }
    }

    /// The regressions of a Gaussian node and its unseen configurations.
    fn regressions(&self, ridged: &mut Vec<RidgedFit>) -> Result<(LocalModel, Vec<usize>)> {
        let data = self.data;
        let y = gaussian_columns(data, &[self.v]);
        let x = self.parent_columns();
        let (d, p) = (y.len(), x.len());
        let q = self.configurations(1, d + d * p + d * d)?;
        let scale: Vec<f64> = y.iter().map(|c| overall_variance(c)).collect();
        let groups = self.groups(q, false);
        let fit = |rows: &[u32]| -> Result<(Regression, bool)> {
            let ls = least_squares(rows, &y, &x);
            let force = rows.len() <= ls.active + d;
            let (covariance, was_ridged) =
                self.covariance(&ls.scatter, rows.len(), d, &scale, force)?;
            Ok((
                Regression {
                    intercept: ls.intercept,
                    coefficients: ls.coefficients,
                    covariance,
                    rows: rows.len(),
                },
                was_ridged,
            ))
        };
        let mut pooled: Option<Regression> = None;
        let mut regressions = Vec::with_capacity(q);
        let mut missing = Vec::new();
        for c in 0..q {
            match groups.get(&c) {
                Some(rows) => {
                    let (reg, r) = fit(rows)?;
                    if r {
                        ridged.push(RidgedFit {
                            node: data.name(self.v).to_string(),
                            configuration: Some(c),
                            assignment: self.assignment(c),
                            state: None,
                            rows: rows.len(),
                        });
                    }
                    regressions.push(reg);
                }
                None => {
                    missing.push(c);
                    if pooled.is_none() {
                        let all: Vec<u32> = (0..data.rows() as u32).collect();
                        let (mut reg, r) = fit(&all)?;
                        reg.rows = 0;
                        if r {
                            ridged.push(RidgedFit {
                                node: data.name(self.v).to_string(),
                                configuration: None,
                                assignment: Vec::new(),
                                state: None,
                                rows: all.len(),
                            });
                        }
                        pooled = Some(reg);
                    }
                    regressions.extend(pooled.clone());
                }
            }
        }
        Ok((LocalModel::Gaussian { regressions }, missing))
    }

    /// The Mixture model of a discrete node with continuous parents and its unseen cells.
    fn mixture(
        &self,
        prior: Prior,
        ridged: &mut Vec<RidgedFit>,
    ) -> Result<(LocalModel, Vec<usize>)> {
        let data = self.data;
        let z = self.parent_columns();
        let p = z.len();
        let r = data.cardinality(self.v);
        let cells = self.configurations(r, 1 + p + p * p)?;
        let (probabilities, _) = fit_cpt(data, self.v, self.disc, prior)?;
        let scale: Vec<f64> = z.iter().map(|c| overall_variance(c)).collect();
        let groups = self.groups(cells, true);
        let fit = |rows: &[u32]| -> Result<(ParentGaussian, bool)> {
            let ls = least_squares(rows, &z, &[]);
            let (covariance, was_ridged) =
                self.covariance(&ls.scatter, rows.len(), p, &scale, rows.len() <= p)?;
            Ok((
                ParentGaussian {
                    mean: ls.intercept,
                    covariance,
                },
                was_ridged,
            ))
        };
        let mut pooled: Option<ParentGaussian> = None;
        let mut gaussians = Vec::with_capacity(cells);
        let mut missing = Vec::new();
        for cell in 0..cells {
            match groups.get(&cell) {
                Some(rows) => {
                    let (g, was_ridged) = fit(rows)?;
                    if was_ridged {
                        ridged.push(RidgedFit {
                            node: data.name(self.v).to_string(),
                            configuration: Some(cell / r),
                            assignment: self.assignment(cell / r),
                            state: Some(data.states(self.v)[cell % r].clone()),
                            rows: rows.len(),
                        });
                    }
                    gaussians.push(g);
                }
                None => {
                    missing.push(cell);
                    if pooled.is_none() {
                        let all: Vec<u32> = (0..data.rows() as u32).collect();
                        let (g, was_ridged) = fit(&all)?;
                        if was_ridged {
                            ridged.push(RidgedFit {
                                node: data.name(self.v).to_string(),
                                configuration: None,
                                assignment: Vec::new(),
                                state: None,
                                rows: all.len(),
                            });
                        }
                        pooled = Some(g);
                    }
                    gaussians.extend(pooled.clone());
                }
            }
        }
        Ok((
            LocalModel::Mixture {
                probabilities,
                gaussians,
            },
            missing,
        ))
    }
}

/// The columns of the Gaussian nodes `nodes` of `data`, concatenated in order.
fn gaussian_columns<'a>(data: &'a Dataset, nodes: &[usize]) -> Vec<&'a [f64]> {
    nodes
        .iter()
        .flat_map(|&p| data.gaussian(p).unwrap_or(&[]).iter().map(Vec::as_slice))
        .collect()
}

/// A multivariate normal's lower Cholesky factor and log-normaliser.
#[derive(Debug, Clone)]
struct Mvn {
    chol: Vec<f64>,
    /// `−k/2 ln 2π − Σ ln L_ii`.
    log_norm: f64,
}

impl Mvn {
    fn new(cov: &[f64], k: usize, node: &str) -> Result<Mvn> {
        let chol = cholesky(cov, k).ok_or_else(|| {
            Error::inconsistent(format!(
                "node '{node}': a covariance is not positive definite"
            ))
        })?;
        let half_log_det: f64 = (0..k).map(|i| chol[i * k + i].ln()).sum();
        Ok(Mvn {
            chol,
            log_norm: -0.5 * k as f64 * LN_2PI - half_log_det,
        })
    }

    /// `ln N(r; 0, Σ)` for the residual `r`; `work` is scratch space.
    fn log_density(&self, r: &[f64], work: &mut Vec<f64>) -> f64 {
        let k = r.len();
        work.clear();
        let mut q = 0.0;
        for i in 0..k {
            let row = &self.chol[i * k..i * k + i];
            let s: f64 = row.iter().zip(work.iter()).map(|(l, y)| l * y).sum();
            let y = (r[i] - s) / self.chol[i * k + i];
            q += y * y;
            work.push(y);
        }
        self.log_norm - 0.5 * q
    }
}

/// The data column of every node of `net`, matched by name, with the kinds, states and
/// dimensions checked.
fn align(net: &ClgNetwork, data: &Dataset, nodes: &[usize]) -> Result<Vec<usize>> {
    nodes
        .iter()
        .map(|&v| {
            let c = data.require(&net.node(v).name)?;
            check_column(net, data, v, c)?;
            Ok(c)
        })
        .collect()
}

/// An error unless data column `c` fits node `v` of `net` (kind, states, dimensions).
fn check_column(net: &ClgNetwork, data: &Dataset, v: usize, c: usize) -> Result<()> {
    let name = &net.node(v).name;
    match (net.dims(v), data.gaussian(c)) {
        (Some(d), Some(cols)) if cols.len() != d => Err(Error::inconsistent(format!(
            "node '{name}': the data have {} dimensions but the network has {d}",
            cols.len()
        ))),
        (Some(_), Some(_)) => Ok(()),
        (Some(_), None) => Err(Error::inconsistent(format!(
            "node '{name}' is Gaussian in the network but discrete in the data"
        ))),
        (None, Some(_)) => Err(Error::inconsistent(format!(
            "node '{name}' is discrete in the network but Gaussian in the data"
        ))),
        (None, None) if data.states(c) != net.states(v) => Err(Error::inconsistent(format!(
            "node '{name}': the data declare states ({}) but the network has ({}); read the data with the network",
            data.states(c).join(", "),
            net.states(v).join(", ")
        ))),
        (None, None) => Ok(()),
    }
}

/// A node's model, prepared for evaluating densities.
enum Prepared {
    Table,
    Gaussian(Vec<Mvn>),
    Mixture(Vec<Mvn>),
}

/// The log-likelihood `Σ_rows ln p(row)` of `net` on `data` (module doc): columns matched by
/// name, each node's kind, states and dimensions must be the network's (hard codes are used,
/// soft weights ignored). `-inf` when some row has probability zero.
pub fn clg_log_likelihood(net: &ClgNetwork, data: &Dataset) -> Result<f64> {
    let n = net.n();
    let all: Vec<usize> = (0..n).collect();
    let cols = align(net, data, &all)?;
    let mut prepared = Vec::with_capacity(n);
    for v in 0..n {
        let node = net.node(v);
        prepared.push(match &node.model {
            LocalModel::Table { .. } => Prepared::Table,
            LocalModel::Gaussian { regressions } => {
                let d = net.dims(v).unwrap_or(0);
                Prepared::Gaussian(
                    regressions
                        .iter()
                        .map(|r| Mvn::new(&r.covariance, d, &node.name))
                        .collect::<Result<_>>()?,
                )
            }
            LocalModel::Mixture { gaussians, .. } => {
                let p = net.parent_columns(v);
                Prepared::Mixture(
                    gaussians
                        .iter()
                        .map(|g| Mvn::new(&g.covariance, p, &node.name))
                        .collect::<Result<_>>()?,
                )
            }
        });
    }
    let mut ll = OrderFreeSum::new();
    let mut x = Vec::new();
    let mut y = Vec::new();
    let mut work = Vec::new();
    let mut terms = Vec::new();
    let gather = |out: &mut Vec<f64>, nodes: &[usize], row: usize| {
        out.clear();
        for &p in nodes {
            for col in data.gaussian(cols[p]).unwrap_or(&[]) {
                out.push(col[row]);
            }
        }
    };
    for row in 0..data.rows() {
        for v in 0..n {
            let mut cfg = 0;
            for &p in net.discrete_parents(v) {
                cfg = cfg * net.cardinality(p).unwrap_or(1) + data.codes(cols[p]).get(row);
            }
            let node = net.node(v);
            let term = match (&node.model, &prepared[v]) {
                (LocalModel::Table { values }, _) => {
                    let r = net.cardinality(v).unwrap_or(1);
                    values[cfg * r + data.codes(cols[v]).get(row)].ln()
                }
                (LocalModel::Gaussian { regressions }, Prepared::Gaussian(mvns)) => {
                    let reg = &regressions[cfg];
                    gather(&mut x, net.continuous_parents(v), row);
                    gather(&mut y, &[v], row);
                    let p = x.len();
                    for (k, yk) in y.iter_mut().enumerate() {
                        let b = &reg.coefficients[k * p..(k + 1) * p];
                        *yk -= reg.intercept[k] + b.iter().zip(&x).map(|(b, x)| b * x).sum::<f64>();
                    }
                    mvns[cfg].log_density(&y, &mut work)
                }
                (
                    LocalModel::Mixture {
                        probabilities,
                        gaussians,
                    },
                    Prepared::Mixture(mvns),
                ) => {
                    let r = net.cardinality(v).unwrap_or(1);
                    gather(&mut x, net.continuous_parents(v), row);
                    terms.clear();
                    for t in 0..r {
                        let cell = cfg * r + t;
                        y.clear();
                        y.extend(x.iter().zip(&gaussians[cell].mean).map(|(z, m)| z - m));
                        terms
                            .push(probabilities[cell].ln() + mvns[cell].log_density(&y, &mut work));
                    }
                    let max = terms.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                    let own = terms[data.codes(cols[v]).get(row)];
                    if max == f64::NEG_INFINITY {
                        f64::NEG_INFINITY
                    } else {
                        let lse = max + terms.iter().map(|t| (t - max).exp()).sum::<f64>().ln();
                        own - lse
                    }
                }
                _ => return Err(Error::internal("clg_log_likelihood: model mismatch")),
            };
            ll.add(term);
        }
    }
    Ok(ll.value())
}

/// Posteriors of a discrete target for every row of a mixed data set.
#[derive(Debug, Clone, PartialEq)]
pub struct ClgClassification {
    /// Target node name.
    pub target: String,
    /// Target states.
    pub states: Vec<String>,
    /// Evidence nodes used (names, network order).
    pub evidence_nodes: Vec<String>,
    /// One posterior per row.
    pub posteriors: Vec<Vec<f64>>,
    /// The true target state of each row, when the data have the target column.
    pub truth: Option<Vec<usize>>,
}

/// Classifies every row of `data`: the posterior of the discrete `target` of `net` given
/// the row's values of `evidence_nodes` (default: every network node present in `data`
/// except the target), discrete nodes by their code and Gaussian nodes by their row vector.
/// Nodes are matched by name; a node unknown to the network or the data, or whose kind,
/// states or dimensions differ, is an error naming it. One [`ClgEngine`]; rows are computed
/// in parallel, each independently.
pub fn classify_clg(
    net: &ClgNetwork,
    data: &Dataset,
    target: &str,
    evidence_nodes: Option<&[String]>,
) -> Result<ClgClassification> {
    let t = net.require(target)?;
    if net.is_gaussian(t) {
        return Err(Error::bad_param(format!(
            "target '{target}' is a Gaussian node: only a discrete target can be classified"
        )));
    }
    let names: Vec<String> = match evidence_nodes {
        Some(list) => list.to_vec(),
        None => net
            .names()
            .into_iter()
            .filter(|n| n != target && data.index_of(n).is_some())
            .collect(),
    };
    let mut ev: Vec<(usize, usize)> = Vec::with_capacity(names.len());
    for name in &names {
        let v = net.require(name)?;
        if v == t {
            return Err(Error::inconsistent(format!(
                "the target '{target}' cannot also be an evidence node"
            )));
        }
        if ev.iter().any(|&(x, _)| x == v) {
            return Err(Error::inconsistent(format!(
                "evidence node '{name}' listed twice"
            )));
        }
        let c = data.require(name)?;
        check_column(net, data, v, c)?;
        ev.push((v, c));
    }
    ev.sort_unstable();
    let truth = match data.index_of(target) {
        Some(c) => {
            check_column(net, data, t, c)?;
            Some((0..data.rows()).map(|r| data.codes(c).get(r)).collect())
        }
        None => None,
    };
    let engine = ClgEngine::new(net, t)?;
    let evidence = |row: usize| -> MixedEvidence {
        let mut e = MixedEvidence::new(net);
        for &(v, c) in &ev {
            match data.gaussian(c) {
                Some(cols) => e.continuous[v] = Some(cols.iter().map(|col| col[row]).collect()),
                None => e.discrete[v] = Some(data.codes(c).get(row)),
            }
        }
        e
    };
    let rows = data.rows();
    // The first row compiles the (single) observation pattern before the parallel part.
    let first = (rows > 0).then(|| engine.posterior(&evidence(0)));
    let rest: Vec<Result<Vec<f64>>> = (1..rows)
        .into_par_iter()
        .map(|row| engine.posterior(&evidence(row)))
        .collect();
    let mut posteriors = Vec::with_capacity(rows);
    for (row, res) in first.into_iter().chain(rest).enumerate() {
        match res {
            Ok(p) => posteriors.push(p),
            Err(e) => {
                return Err(Error::inconsistent(format!(
                    "data row {} (line {} of a CSV file with a header): {e}",
                    row + 1,
                    row + 2
                )))
            }
        }
    }
    Ok(ClgClassification {
        target: target.to_string(),
        states: net.states(t).to_vec(),
        evidence_nodes: ev.iter().map(|&(v, _)| net.node(v).name.clone()).collect(),
        posteriors,
        truth,
    })
}

/// Classifies `data` (see [`classify_clg`]) and compares with its target column.
pub fn evaluate_clg(
    net: &ClgNetwork,
    data: &Dataset,
    target: &str,
    evidence_nodes: Option<&[String]>,
) -> Result<ConfusionMatrix> {
    let c = classify_clg(net, data, target, evidence_nodes)?;
    let truth = c.truth.as_ref().ok_or_else(|| {
        Error::inconsistent(format!(
            "the data have no column '{target}', so predictions cannot be evaluated"
        ))
    })?;
    ConfusionMatrix::from_posteriors(target, c.states.clone(), truth, &c.posteriors)
}
