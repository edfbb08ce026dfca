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
//!   [`crate::infer::fit`](mod@crate::infer::fit) (the same code path: counts, soft weights included, and the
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
                return Err(e.map_message(|m| {
                    format!(
                        "data row {} (line {} of a CSV file with a header): {m}",
                        row + 1,
                        row + 2
                    )
                }))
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::csv::RawCsv;
    use crate::data::dataset::GAUSSIAN_STATE;
    use crate::data::mixed::MixedTable;
    use crate::network::generative::GenerativeModel;
    use crate::prep::pipeline::prepare;
    use crate::prep::spec::{Columns, NodeSpec};
    use crate::score::gaussian::GaussianScoreKind;
    use crate::score::mixed::mixed_local_score;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    // ---- Helpers: hand-made data and an independent least-squares computation. ----

    enum Col {
        D(&'static str, &'static [&'static str], Vec<usize>),
        G(&'static str, Vec<Vec<f64>>),
    }

    fn dataset(cols: Vec<Col>) -> Dataset {
        let mut names = Vec::new();
        let mut states = Vec::new();
        let mut codes = Vec::new();
        let mut gauss = Vec::new();
        for c in cols {
            match c {
                Col::D(n, s, k) => {
                    names.push(n.to_string());
                    states.push(s.iter().map(|x| x.to_string()).collect());
                    codes.push(k);
                    gauss.push(None);
                }
                Col::G(n, g) => {
                    names.push(n.to_string());
                    states.push(vec![GAUSSIAN_STATE.to_string()]);
                    codes.push(vec![0; g[0].len()]);
                    gauss.push(Some(g));
                }
            }
        }
        let mut d = Dataset::new(names, states, codes).unwrap();
        for (v, g) in gauss.into_iter().enumerate() {
            if let Some(g) = g {
                d.set_gaussian(v, g).unwrap();
            }
        }
        d
    }

    fn normal(rng: &mut ChaCha8Rng) -> f64 {
        let u1: f64 = 1.0 - rng.random::<f64>();
        let u2: f64 = rng.random::<f64>();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }

    /// Solves `a x = b` (`a` n×n, `b` n×m) by Gaussian elimination with partial pivoting.
    fn solve(mut a: Vec<Vec<f64>>, mut b: Vec<Vec<f64>>) -> Vec<Vec<f64>> {
        let n = a.len();
        for c in 0..n {
            let piv = (c..n)
                .max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))
                .unwrap();
            a.swap(c, piv);
            b.swap(c, piv);
            assert!(a[c][c].abs() > 1e-12, "singular system");
            for r in c + 1..n {
                let f = a[r][c] / a[c][c];
                for j in c..n {
                    a[r][j] -= f * a[c][j];
                }
                for j in 0..b[r].len() {
                    b[r][j] -= f * b[c][j];
                }
            }
        }
        let m = b[0].len();
        let mut x = vec![vec![0.0; m]; n];
        for c in (0..n).rev() {
            for j in 0..m {
                let s: f64 = (c + 1..n).map(|k| a[c][k] * x[k][j]).sum();
                x[c][j] = (b[c][j] - s) / a[c][c];
            }
        }
        x
    }

    /// Least squares of the columns `y` on `[1, x]` over `rows` by the normal equations:
    /// `beta[k]` = `[intercept, slopes…]` of output `k`, the MLE residual covariance
    /// (row-major) and `(XᵀX)⁻¹`.
    struct Ols {
        beta: Vec<Vec<f64>>,
        cov: Vec<f64>,
        xtx_inv: Vec<Vec<f64>>,
    }

    fn ols(rows: &[usize], y: &[&[f64]], x: &[&[f64]]) -> Ols {
        let p = x.len() + 1;
        let d = y.len();
        let design = |r: usize, j: usize| if j == 0 { 1.0 } else { x[j - 1][r] };
        let mut xtx = vec![vec![0.0; p]; p];
        let mut xty = vec![vec![0.0; d]; p];
        for &r in rows {
            for i in 0..p {
                for j in 0..p {
                    xtx[i][j] += design(r, i) * design(r, j);
                }
                for k in 0..d {
                    xty[i][k] += design(r, i) * y[k][r];
                }
            }
        }
        let eye: Vec<Vec<f64>> = (0..p)
            .map(|i| (0..p).map(|j| f64::from(u8::from(i == j))).collect())
            .collect();
        let xtx_inv = solve(xtx.clone(), eye);
        let b = solve(xtx, xty); // p × d
        let beta: Vec<Vec<f64>> = (0..d).map(|k| (0..p).map(|j| b[j][k]).collect()).collect();
        let mut cov = vec![0.0; d * d];
        for &r in rows {
            let res: Vec<f64> = (0..d)
                .map(|k| y[k][r] - (0..p).map(|j| beta[k][j] * design(r, j)).sum::<f64>())
                .collect();
            for k in 0..d {
                for l in 0..d {
                    cov[k * d + l] += res[k] * res[l] / rows.len() as f64;
                }
            }
        }
        Ols { beta, cov, xtx_inv }
    }

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol * (1.0 + a.abs().max(b.abs()))
    }

    fn assert_all_close(got: &[f64], want: &[f64], tol: f64, what: &str) {
        assert_eq!(got.len(), want.len(), "{what}: {got:?} vs {want:?}");
        for (g, w) in got.iter().zip(want) {
            assert!(close(*g, *w, tol), "{what}: {got:?} vs {want:?}");
        }
    }

    fn regressions(net: &ClgNetwork, v: usize) -> &[Regression] {
        match &net.node(v).model {
            LocalModel::Gaussian { regressions } => regressions,
            other => panic!("not Gaussian: {other:?}"),
        }
    }

    fn mixture(net: &ClgNetwork, v: usize) -> (&[f64], &[ParentGaussian]) {
        match &net.node(v).model {
            LocalModel::Mixture {
                probabilities,
                gaussians,
            } => (probabilities, gaussians),
            other => panic!("not a Mixture: {other:?}"),
        }
    }

    /// Checks a fitted regression against the normal equations over `rows`.
    fn check_regression(reg: &Regression, rows: &[usize], y: &[&[f64]], x: &[&[f64]]) {
        let o = ols(rows, y, x);
        let (d, p) = (y.len(), x.len());
        for k in 0..d {
            assert!(
                close(reg.intercept[k], o.beta[k][0], 1e-9),
                "{reg:?} {:?}",
                o.beta
            );
            for j in 0..p {
                assert!(
                    close(reg.coefficients[k * p + j], o.beta[k][j + 1], 1e-9),
                    "{reg:?} {:?}",
                    o.beta
                );
            }
        }
        assert_all_close(&reg.covariance, &o.cov, 1e-9, "covariance");
    }

    /// A: a0, a1, a2 (a2 never occurs); B | A discrete; X 2-dim root; Y 2-dim | A, X.
    fn hand_data(rows: usize, seed: u64) -> Dataset {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let a: Vec<usize> = (0..rows)
            .map(|_| usize::from(rng.random::<f64>() < 0.6))
            .collect();
        let b: Vec<usize> = a
            .iter()
            .map(|&a| usize::from(rng.random::<f64>() < [0.2, 0.7][a]))
            .collect();
        let x0: Vec<f64> = (0..rows).map(|_| 1.0 + normal(&mut rng)).collect();
        let x1: Vec<f64> = x0.iter().map(|x| 0.5 * x + normal(&mut rng)).collect();
        let (mut y0, mut y1) = (Vec::new(), Vec::new());
        for r in 0..rows {
            let (e0, e1) = (normal(&mut rng), normal(&mut rng));
            if a[r] == 0 {
                y0.push(1.0 + 2.0 * x0[r] - x1[r] + e0);
                y1.push(-1.0 + 0.5 * x1[r] + 0.3 * e0 + e1);
            } else {
                y0.push(-2.0 + 0.5 * x0[r] + 0.5 * e0);
                y1.push(3.0 - x0[r] + x1[r] + 2.0 * e1);
            }
        }
        dataset(vec![
            Col::D("A", &["a0", "a1", "a2"], a),
            Col::D("B", &["b0", "b1"], b),
            Col::G("X", vec![x0, x1]),
            Col::G("Y", vec![y0, y1]),
        ])
    }

    fn hand_dag() -> Dag {
        Dag::from_edges(4, &[(0, 1), (0, 3), (2, 3)]).unwrap()
    }

    // ---- Against a direct computation. ----

    #[test]
    fn regressions_are_the_normal_equations_and_unseen_configurations_pool() {
        let data = hand_data(60, 1);
        let f = fit_clg(&data, &hand_dag(), Prior::Mle, &ClgFitOptions::default()).unwrap();
        assert!(f.ridged.is_empty(), "{:?}", f.ridged);
        assert_eq!(f.unseen, vec![vec![], vec![2], vec![], vec![2]]);
        let net = &f.net;
        assert_eq!(net.discrete_parents(3), [0]);
        assert_eq!(net.continuous_parents(3), [2]);
        let x: Vec<&[f64]> = data
            .gaussian(2)
            .unwrap()
            .iter()
            .map(Vec::as_slice)
            .collect();
        let y: Vec<&[f64]> = data
            .gaussian(3)
            .unwrap()
            .iter()
            .map(Vec::as_slice)
            .collect();
        let regs = regressions(net, 3);
        assert_eq!(regs.len(), 3);
        for c in 0..2 {
            let rows: Vec<usize> = (0..data.rows())
                .filter(|&r| data.codes(0).get(r) == c)
                .collect();
            check_regression(&regs[c], &rows, &y, &x);
            assert_eq!(regs[c].rows, rows.len());
        }
        let all: Vec<usize> = (0..data.rows()).collect();
        check_regression(&regs[2], &all, &y, &x);
        assert_eq!(regs[2].rows, 0);
        // The root X: its mean and MLE covariance.
        let rx = &regressions(net, 2)[0];
        check_regression(rx, &all, &x, &[]);
        assert!(rx.coefficients.is_empty());
        // The discrete part: the counts, and the prior as infer::fit applies it.
        let n_a1 = (0..60).filter(|&r| data.codes(0).get(r) == 1).count() as f64;
        let LocalModel::Table { values } = &net.node(0).model else {
            panic!()
        };
        assert_all_close(values, &[1.0 - n_a1 / 60.0, n_a1 / 60.0, 0.0], 1e-15, "A");
        let g = fit_clg(
            &data,
            &hand_dag(),
            Prior::BDeu { ess: 3.0 },
            &Default::default(),
        )
        .unwrap();
        let LocalModel::Table { values } = &g.net.node(0).model else {
            panic!()
        };
        assert!(close(values[1], (n_a1 + 1.0) / 63.0, 1e-15));
        let d = crate::infer::fit::fit(&data, &hand_dag(), Prior::BDeu { ess: 3.0 }).unwrap();
        let LocalModel::Table { values } = &g.net.node(1).model else {
            panic!()
        };
        assert_eq!(values, &d.net.cpts[1].values);
    }

    #[test]
    fn singular_fits_are_ridged_and_reported_and_aliased_regressors_dropped() {
        // A = a1 on two rows only; X2 = 2 X1 + 1 exactly (aliased behind X1).
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let rows = 30;
        let a: Vec<usize> = (0..rows).map(|r| usize::from(r >= rows - 2)).collect();
        let x1: Vec<f64> = (0..rows).map(|_| normal(&mut rng)).collect();
        let x2: Vec<f64> = x1.iter().map(|x| 2.0 * x + 1.0).collect();
        let y: Vec<f64> = (0..rows)
            .map(|r| [1.0, -1.0][a[r]] + 0.7 * x1[r] + 0.3 * normal(&mut rng))
            .collect();
        let data = dataset(vec![
            Col::D("A", &["a0", "a1"], a.clone()),
            Col::G("X1", vec![x1.clone()]),
            Col::G("X2", vec![x2]),
            Col::G("Y", vec![y.clone()]),
        ]);
        let dag = Dag::from_edges(4, &[(0, 3), (1, 3), (2, 3)]).unwrap();
        for ridge in [1e-6, 1e-3] {
            let f = fit_clg(&data, &dag, Prior::Mle, &ClgFitOptions { ridge }).unwrap();
            let regs = regressions(&f.net, 3);
            // Configuration a0: the regression on X1 alone, X2's coefficient 0.
            let r0: Vec<usize> = (0..rows - 2).collect();
            let o = ols(&r0, &[&y], &[&x1]);
            assert!(close(regs[0].intercept[0], o.beta[0][0], 1e-9));
            assert!(close(regs[0].coefficients[0], o.beta[0][1], 1e-9));
            assert_eq!(regs[0].coefficients[1], 0.0);
            assert!(close(regs[0].covariance[0], o.cov[0], 1e-9));
            // Configuration a1: two rows through a line, Σ̂ = 0, ridged to λ · var(Y).
            let o = ols(&[rows - 2, rows - 1], &[&y], &[&x1]);
            assert!(close(regs[1].intercept[0], o.beta[0][0], 1e-9));
            assert!(close(regs[1].coefficients[0], o.beta[0][1], 1e-9));
            let m = y.iter().sum::<f64>() / rows as f64;
            let var = y.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / rows as f64;
            assert!(
                close(regs[1].covariance[0], ridge * var, 1e-6),
                "{} vs {}",
                regs[1].covariance[0],
                ridge * var
            );
            assert_eq!(
                f.ridged,
                vec![RidgedFit {
                    node: "Y".into(),
                    configuration: Some(1),
                    assignment: vec![("A".into(), "a1".into())],
                    state: None,
                    rows: 2,
                }]
            );
            assert!(f.log_likelihood.is_finite());
        }
        // The ridged family's log-likelihood is the score's (same rule, same λ).
        let f = fit_clg(&data, &dag, Prior::Mle, &ClgFitOptions::default()).unwrap();
        let want: f64 = (0..4)
            .map(|v| {
                if v == 0 {
                    let n1 = 2.0;
                    let n0 = rows as f64 - 2.0;
                    let n = rows as f64;
                    n0 * (n0 / n).ln() + n1 * (n1 / n).ln()
                } else {
                    mixed_local_score(&data, GaussianScoreKind::LogLik, v, dag.parents(v))
                        .unwrap()
                        .log_lik
                }
            })
            .sum();
        assert!(
            close(f.log_likelihood, want, 1e-9),
            "{} {want}",
            f.log_likelihood
        );
        assert!(fit_clg(&data, &dag, Prior::Mle, &ClgFitOptions { ridge: 0.0 }).is_err());
    }

    /// T (t0, t1, t2; t2 never) | A (a0, a1), Z (2-dim); the cell (a1, t1) has two rows.
    fn mixture_data(seed: u64) -> Dataset {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut a = Vec::new();
        let mut t = Vec::new();
        let (mut z0, mut z1) = (Vec::new(), Vec::new());
        for r in 0..50 {
            let ar = usize::from(r >= 20);
            let tr = if ar == 1 { usize::from(r >= 48) } else { r % 2 };
            let (e0, e1) = (normal(&mut rng), normal(&mut rng));
            z0.push([0.0, 2.0][tr] + [0.0, 1.0][ar] + e0);
            z1.push([1.0, -1.0][tr] + 0.5 * e0 + e1);
            a.push(ar);
            t.push(tr);
        }
        dataset(vec![
            Col::D("A", &["a0", "a1"], a),
            Col::G("Z", vec![z0, z1]),
            Col::D("T", &["t0", "t1", "t2"], t),
        ])
    }

    #[test]
    fn mixture_by_hand() {
        let data = mixture_data(3);
        let dag = Dag::from_edges(3, &[(0, 2), (1, 2)]).unwrap();
        let f = fit_clg(&data, &dag, Prior::Mle, &ClgFitOptions::default()).unwrap();
        assert_eq!(f.unseen[2], vec![2, 5]);
        let (probs, gs) = mixture(&f.net, 2);
        let z: Vec<&[f64]> = data
            .gaussian(1)
            .unwrap()
            .iter()
            .map(Vec::as_slice)
            .collect();
        let cell = |a: usize, t: usize| -> Vec<usize> {
            (0..50)
                .filter(|&r| data.codes(0).get(r) == a && data.codes(2).get(r) == t)
                .collect()
        };
        assert_all_close(
            probs,
            &[0.5, 0.5, 0.0, 28.0 / 30.0, 2.0 / 30.0, 0.0],
            1e-15,
            "P",
        );
        let var: Vec<f64> = z
            .iter()
            .map(|c| {
                let m = c.iter().sum::<f64>() / 50.0;
                c.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / 50.0
            })
            .collect();
        for (a, t) in [(0, 0), (0, 1), (1, 0), (1, 1)] {
            let rows = cell(a, t);
            let o = ols(&rows, &z, &[]);
            let g = &gs[a * 3 + t];
            assert_all_close(&g.mean, &[o.beta[0][0], o.beta[1][0]], 1e-12, "mean");
            let mut want = o.cov.clone();
            if rows.len() <= 2 {
                want[0] += 1e-6 * var[0];
                want[3] += 1e-6 * var[1];
            }
            assert_all_close(&g.covariance, &want, 1e-9, "covariance");
        }
        let all: Vec<usize> = (0..50).collect();
        let o = ols(&all, &z, &[]);
        for cell in [2, 5] {
            assert_all_close(
                &gs[cell].mean,
                &[o.beta[0][0], o.beta[1][0]],
                1e-12,
                "pooled",
            );
            assert_all_close(&gs[cell].covariance, &o.cov, 1e-9, "pooled");
        }
        assert_eq!(
            f.ridged,
            vec![RidgedFit {
                node: "T".into(),
                configuration: Some(1),
                assignment: vec![("A".into(), "a1".into())],
                state: Some("t1".into()),
                rows: 2,
            }]
        );
        // The prior applies to P(t | c): BDeu ess 6 gives α = 1.
        let g = fit_clg(&data, &dag, Prior::BDeu { ess: 6.0 }, &Default::default()).unwrap();
        let (probs, _) = mixture(&g.net, 2);
        assert_all_close(
            probs,
            &[
                11.0 / 23.0,
                11.0 / 23.0,
                1.0 / 23.0,
                29.0 / 33.0,
                3.0 / 33.0,
                1.0 / 33.0,
            ],
            1e-15,
            "BDeu",
        );
    }

    // ---- Fit and score agree. ----

    /// Σ_rows ln P(x | config) of a discrete family, from counts.
    fn discrete_ll(data: &Dataset, v: usize, parents: &[usize]) -> f64 {
        let mut counts = std::collections::BTreeMap::<(Vec<usize>, usize), f64>::new();
        let mut totals = std::collections::BTreeMap::<Vec<usize>, f64>::new();
        for r in 0..data.rows() {
            let c: Vec<usize> = parents.iter().map(|&p| data.codes(p).get(r)).collect();
            *counts.entry((c.clone(), data.codes(v).get(r))).or_default() += 1.0;
            *totals.entry(c).or_default() += 1.0;
        }
        counts
            .iter()
            .map(|((c, _), n)| n * (n / totals[c]).ln())
            .sum()
    }

    #[test]
    fn fitted_log_likelihood_is_the_sum_of_the_local_scores() {
        let data = hand_data(200, 11);
        let dag = hand_dag();
        let f = fit_clg(&data, &dag, Prior::Mle, &ClgFitOptions::default()).unwrap();
        assert!(f.ridged.is_empty());
        let want: f64 = (0..data.n())
            .map(|v| {
                if data.is_gaussian(v) {
                    mixed_local_score(&data, GaussianScoreKind::LogLik, v, dag.parents(v))
                        .unwrap()
                        .log_lik
                } else {
                    discrete_ll(&data, v, dag.parents(v))
                }
            })
            .sum();
        assert!(
            close(f.log_likelihood, want, 1e-10),
            "{} {want}",
            f.log_likelihood
        );
        assert_eq!(clg_log_likelihood(&f.net, &data).unwrap(), f.log_likelihood);
        // Column order does not matter: the same data with the nodes reversed.
        let names: Vec<String> = data.names().iter().rev().cloned().collect();
        let rev = data.aligned_to(&names).unwrap();
        assert_eq!(clg_log_likelihood(&f.net, &rev).unwrap(), f.log_likelihood);

        // A Mixture node T | A, Z: its term is ln P(t | a) N(z; μ_at, Σ_at) (the CG score's
        // numerator: cg(T | A, Z) + clg(Z | A)) less ln Σ_t' P(t' | a) N(z; μ_at', Σ_at').
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let rows = 300;
        let a: Vec<usize> = (0..rows)
            .map(|_| usize::from(rng.random::<f64>() < 0.5))
            .collect();
        let t: Vec<usize> = (0..rows)
            .map(|_| usize::from(rng.random::<f64>() < 0.3))
            .collect();
        let z: Vec<f64> = (0..rows)
            .map(|r| [0.0, 1.5][t[r]] - [0.0, 1.0][a[r]] + normal(&mut rng))
            .collect();
        let data = dataset(vec![
            Col::D("A", &["a0", "a1"], a.clone()),
            Col::G("Z", vec![z.clone()]),
            Col::D("T", &["t0", "t1"], t),
        ]);
        let dag = Dag::from_edges(3, &[(0, 1), (0, 2), (1, 2)]).unwrap();
        let f = fit_clg(&data, &dag, Prior::Mle, &ClgFitOptions::default()).unwrap();
        assert!(f.ridged.is_empty());
        let (probs, gs) = mixture(&f.net, 2);
        let ln_mix: f64 = (0..rows)
            .map(|r| {
                (0..2)
                    .map(|s| {
                        let g = &gs[a[r] * 2 + s];
                        let v = g.covariance[0];
                        probs[a[r] * 2 + s] * (-(z[r] - g.mean[0]).powi(2) / (2.0 * v)).exp()
                            / (2.0 * std::f64::consts::PI * v).sqrt()
                    })
                    .sum::<f64>()
                    .ln()
            })
            .sum();
        let ll = |v: usize, ps: &[usize]| {
            mixed_local_score(&data, GaussianScoreKind::LogLik, v, ps)
                .unwrap()
                .log_lik
        };
        let t_term = ll(2, &[0, 1]) + ll(1, &[0]) - ln_mix;
        let want = discrete_ll(&data, 0, &[]) + ll(1, &[0]) + t_term;
        assert!(
            close(f.log_likelihood, want, 1e-10),
            "{} {want}",
            f.log_likelihood
        );
    }

    // ---- Recovery from a generative model. ----

    fn prepared(model: &GenerativeModel, rows: usize, seed: u64) -> Dataset {
        let csv = model.sample(rows, seed).unwrap().to_csv_string(17).unwrap();
        let table = MixedTable::from_raw(&RawCsv::parse("s.csv", csv.as_bytes()).unwrap()).unwrap();
        let specs: Vec<NodeSpec> = (0..model.n())
            .map(|v| {
                let name = &model.spec().nodes[v].name;
                if model.is_clg(v) {
                    NodeSpec::gaussian(name.clone(), Columns::Auto)
                } else {
                    NodeSpec::discrete(name.clone())
                }
            })
            .collect();
        let data = prepare(&table, &specs, 0).unwrap().data;
        assert_eq!(data.names(), model.names().as_slice());
        data
    }

    fn clg_tiny() -> GenerativeModel {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/data/clg_tiny/clg_tiny.ron");
        GenerativeModel::read(path).unwrap()
    }

    /// `|got − want| ≤ 5 se` (with a little slack for rounding).
    fn within(got: f64, want: f64, se: f64, what: &str) {
        assert!(
            (got - want).abs() <= 5.0 * se + 1e-12,
            "{what}: fitted {got}, true {want}, standard error {se}"
        );
    }

    #[test]
    fn recovers_the_parameters_of_a_clg_model() {
        let model = clg_tiny();
        let truth = model.to_clg_network().unwrap();
        let data = prepared(&model, 20_000, 42);
        let f = fit_clg(&data, &model.true_dag(), Prior::Mle, &Default::default()).unwrap();
        assert!(f.ridged.is_empty() && f.unseen.iter().all(Vec::is_empty));
        for v in 0..truth.n() {
            let name = &truth.node(v).name;
            assert_eq!(
                f.net.discrete_parents(v),
                truth.discrete_parents(v),
                "{name}"
            );
            assert_eq!(
                f.net.continuous_parents(v),
                truth.continuous_parents(v),
                "{name}"
            );
            match (&truth.node(v).model, &f.net.node(v).model) {
                (LocalModel::Table { values: want }, LocalModel::Table { values: got }) => {
                    let r = truth.cardinality(v).unwrap();
                    for (c, (w, g)) in want.chunks(r).zip(got.chunks(r)).enumerate() {
                        let n = (0..data.rows())
                            .filter(|&row| {
                                truth.config_index(
                                    v,
                                    &truth
                                        .discrete_parents(v)
                                        .iter()
                                        .map(|&p| data.codes(p).get(row))
                                        .collect::<Vec<_>>(),
                                ) == c
                            })
                            .count() as f64;
                        for (p, q) in w.iter().zip(g) {
                            within(*q, *p, (p * (1.0 - p) / n).sqrt(), name);
                        }
                    }
                }
                (
                    LocalModel::Gaussian { regressions: want },
                    LocalModel::Gaussian { regressions: got },
                ) => {
                    let x = gaussian_columns(&data, truth.continuous_parents(v));
                    let y = gaussian_columns(&data, &[v]);
                    let (d, p) = (y.len(), x.len());
                    for (c, (w, g)) in want.iter().zip(got).enumerate() {
                        let rows: Vec<usize> = (0..data.rows())
                            .filter(|&row| {
                                let states: Vec<usize> = truth
                                    .discrete_parents(v)
                                    .iter()
                                    .map(|&q| data.codes(q).get(row))
                                    .collect();
                                truth.config_index(v, &states) == c
                            })
                            .collect();
                        assert_eq!(g.rows, rows.len());
                        let o = ols(&rows, &y, &x);
                        let n = rows.len() as f64;
                        for k in 0..d {
                            let s2 = w.covariance[k * d + k];
                            let what = format!("{name} configuration {c} output {k}");
                            within(
                                g.intercept[k],
                                w.intercept[k],
                                (s2 * o.xtx_inv[0][0]).sqrt(),
                                &what,
                            );
                            for j in 0..p {
                                within(
                                    g.coefficients[k * p + j],
                                    w.coefficients[k * p + j],
                                    (s2 * o.xtx_inv[j + 1][j + 1]).sqrt(),
                                    &what,
                                );
                            }
                            for l in 0..d {
                                let (skl, sll) = (w.covariance[k * d + l], w.covariance[l * d + l]);
                                within(
                                    g.covariance[k * d + l],
                                    skl,
                                    ((s2 * sll + skl * skl) / n).sqrt(),
                                    &what,
                                );
                            }
                        }
                    }
                }
                other => panic!("{name}: {other:?}"),
            }
        }
    }

    const MIXTURE_MODEL: &str = r#"GenerativeModel(
        name: "mix",
        nodes: [
            (name: "A", states: ["a0", "a1"], cpt: [[0.3, 0.7]]),
            (name: "X", parents: ["A"], clg: Some((dim: 2, regressions: [
                (intercept: [0.0, 0.0], cov: [[1.0, 0.5], [0.5, 2.0]]),
                (intercept: [2.0, -1.0], var: [0.5, 1.0]),
            ]))),
        ],
    )"#;

    #[test]
    fn recovers_a_mixture_from_the_reversed_arc() {
        // A → X (a Gaussian per state of A) is equivalent to X → A, where A holds the
        // Mixture P(a) N(x; μ_a, Σ_a): the same parameters.
        let model = GenerativeModel::parse("mix.ron", MIXTURE_MODEL).unwrap();
        let truth = model.to_clg_network().unwrap();
        let data = prepared(&model, 20_000, 8);
        let dag = Dag::from_edges(2, &[(1, 0)]).unwrap();
        let f = fit_clg(&data, &dag, Prior::Mle, &Default::default()).unwrap();
        assert!(f.ridged.is_empty());
        let (probs, gs) = mixture(&f.net, 0);
        let n = data.rows() as f64;
        for (s, want) in [0.3, 0.7].into_iter().enumerate() {
            within(probs[s], want, (want * (1.0 - want) / n).sqrt(), "P(a)");
            let w = &regressions(&truth, 1)[s];
            let ns = n * want;
            for k in 0..2 {
                within(
                    gs[s].mean[k],
                    w.intercept[k],
                    (w.covariance[k * 3] / ns).sqrt(),
                    "mean",
                );
                for l in 0..2 {
                    let (skk, sll, skl) = (
                        w.covariance[k * 3],
                        w.covariance[l * 3],
                        w.covariance[k * 2 + l],
                    );
                    within(
                        gs[s].covariance[k * 2 + l],
                        skl,
                        ((skk * sll + skl * skl) / ns).sqrt(),
                        "covariance",
                    );
                }
            }
        }
        // The fitted and the true network classify A from X about equally well.
        let test = prepared(&model, 3_000, 9);
        let fitted = evaluate_clg(&f.net, &test, "A", None).unwrap().accuracy();
        let best = evaluate_clg(&truth, &test, "A", None).unwrap().accuracy();
        assert!((fitted - best).abs() < 0.01, "{fitted} {best}");
    }

    // ---- Classification. ----

    #[test]
    fn fitted_network_classifies_like_the_true_one_on_any_thread_count() {
        let model = clg_tiny();
        let truth = model.to_clg_network().unwrap();
        let train = prepared(&model, 20_000, 1);
        let test = prepared(&model, 3_000, 2);
        let f = fit_clg(&train, &model.true_dag(), Prior::Mle, &Default::default()).unwrap();
        let fitted = evaluate_clg(&f.net, &test, "A", None).unwrap();
        let best = evaluate_clg(&truth, &test, "A", None).unwrap();
        assert_eq!(fitted.rows(), 3_000);
        assert!(best.accuracy() > 0.7, "{}", best.accuracy());
        assert!(
            (fitted.accuracy() - best.accuracy()).abs() < 0.02,
            "{} {}",
            fitted.accuracy(),
            best.accuracy()
        );
        let run = |k: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(k)
                .build()
                .unwrap()
                .install(|| classify_clg(&f.net, &test, "B", None).unwrap())
        };
        let (one, two) = (run(1), run(2));
        assert_eq!(one, two);
        assert_eq!(one.evidence_nodes, ["A", "X", "Y", "Z"]);
        let some = ["X".to_string(), "Z".to_string()];
        let part = classify_clg(&f.net, &test, "B", Some(&some)).unwrap();
        assert_ne!(part.posteriors, one.posteriors);
    }

    const TINY: &str = r#"ClgNet(
        name: "tiny",
        nodes: [
            (name: "T", kind: Discrete(states: ["t0", "t1"]), model: Table(values: [0.35, 0.65])),
            (name: "A", kind: Discrete(states: ["a0", "a1"]), discrete_parents: ["T"],
             model: Table(values: [0.8, 0.2, 0.3, 0.7])),
            (name: "Y", kind: Gaussian(dims: 1), discrete_parents: ["T"],
             model: Gaussian(regressions: [
                 (intercept: [0.0], coefficients: [], covariance: [1.0]),
                 (intercept: [1.0], coefficients: [], covariance: [2.0]),
             ])),
            (name: "M", kind: Discrete(states: ["m0", "m1"]), discrete_parents: ["T"],
             continuous_parents: ["Y"],
             model: Mixture(probabilities: [0.5, 0.5, 0.1, 0.9], gaussians: [
                 (mean: [-1.0], covariance: [1.0]), (mean: [1.0], covariance: [0.5]),
                 (mean: [0.0], covariance: [3.0]), (mean: [2.0], covariance: [1.0]),
             ])),
        ],
    )"#;

    #[test]
    fn posteriors_and_confusion_are_the_brute_force_ones() {
        let net = ClgNet::from_ron("tiny.ron", TINY).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let rows = 200;
        let t: Vec<usize> = (0..rows)
            .map(|_| usize::from(rng.random::<f64>() < 0.6))
            .collect();
        let a: Vec<usize> = (0..rows)
            .map(|_| usize::from(rng.random::<f64>() < 0.5))
            .collect();
        let m: Vec<usize> = (0..rows)
            .map(|_| usize::from(rng.random::<f64>() < 0.5))
            .collect();
        let y: Vec<f64> = (0..rows)
            .map(|r| t[r] as f64 + 1.5 * normal(&mut rng))
            .collect();
        let data = dataset(vec![
            Col::G("Y", vec![y.clone()]),
            Col::D("M", &["m0", "m1"], m.clone()),
            Col::D("A", &["a0", "a1"], a.clone()),
            Col::D("T", &["t0", "t1"], t.clone()),
        ]);
        let ln_n = |x: f64, mu: f64, v: f64| {
            -0.5 * (2.0 * std::f64::consts::PI * v).ln() - (x - mu).powi(2) / (2.0 * v)
        };
        let (pt, pa) = ([0.35, 0.65], [[0.8, 0.2], [0.3, 0.7]]);
        let (my, vy) = ([0.0, 1.0], [1.0, 2.0]);
        let pm = [[0.5, 0.5], [0.1, 0.9]];
        let (mm, vm) = ([[-1.0, 1.0], [0.0, 2.0]], [[1.0, 0.5], [3.0, 1.0]]);
        let mut counts = [[0u64; 2]; 2];
        let c = classify_clg(&net, &data, "T", None).unwrap();
        assert_eq!(c.evidence_nodes, ["A", "Y", "M"]);
        for r in 0..rows {
            let joint: Vec<f64> = (0..2)
                .map(|s| {
                    let mix = |k: usize| pm[s][k] * ln_n(y[r], mm[s][k], vm[s][k]).exp();
                    pt[s] * pa[s][a[r]] * ln_n(y[r], my[s], vy[s]).exp() * mix(m[r])
                        / (mix(0) + mix(1))
                })
                .collect();
            let z = joint[0] + joint[1];
            let want = [joint[0] / z, joint[1] / z];
            assert_all_close(&c.posteriors[r], &want, 1e-12, "posterior");
            counts[t[r]][usize::from(want[1] > want[0])] += 1;
        }
        let cm = evaluate_clg(&net, &data, "T", None).unwrap();
        assert_eq!(
            cm.counts,
            counts.iter().map(|r| r.to_vec()).collect::<Vec<_>>()
        );
        assert!(cm.accuracy() > 0.5);
        // The log-likelihood is the same joint, row by row.
        let ll: f64 = (0..rows)
            .map(|r| {
                let s = t[r];
                let mix = |k: usize| pm[s][k] * ln_n(y[r], mm[s][k], vm[s][k]).exp();
                (pt[s] * pa[s][a[r]]).ln()
                    + ln_n(y[r], my[s], vy[s])
                    + (mix(m[r]) / (mix(0) + mix(1))).ln()
            })
            .sum();
        assert!(close(clg_log_likelihood(&net, &data).unwrap(), ll, 1e-12));
    }

    #[test]
    fn mismatched_data_are_errors_naming_the_node() {
        let net = ClgNet::from_ron("tiny.ron", TINY).unwrap();
        let ok = || {
            vec![
                Col::G("Y", vec![vec![0.1, 0.2]]),
                Col::D("M", &["m0", "m1"], vec![0, 1]),
                Col::D("A", &["a0", "a1"], vec![1, 0]),
                Col::D("T", &["t0", "t1"], vec![0, 1]),
            ]
        };
        assert!(classify_clg(&net, &dataset(ok()), "T", None).is_ok());
        let err = |cols: Vec<Col>, ev: Option<&[String]>| {
            let d = dataset(cols);
            let a = classify_clg(&net, &d, "T", ev).unwrap_err().to_string();
            (a, clg_log_likelihood(&net, &d).map_err(|e| e.to_string()))
        };
        let unknown = ["Q".to_string()];
        let (e, _) = err(ok(), Some(&unknown));
        assert!(e.contains("Q"), "{e}");
        let mut states = ok();
        states[2] = Col::D("A", &["a1", "a0"], vec![1, 0]);
        let (e, ll) = err(states, None);
        assert!(e.contains("'A'") && e.contains("states"), "{e}");
        assert!(ll.unwrap_err().contains("'A'"));
        let mut dims = ok();
        dims[0] = Col::G("Y", vec![vec![0.1, 0.2], vec![0.0, 1.0]]);
        let (e, ll) = err(dims, None);
        assert!(e.contains("'Y'") && e.contains("dimensions"), "{e}");
        assert!(ll.unwrap_err().contains("dimensions"));
        let mut kind = ok();
        kind[0] = Col::D("Y", &["y0", "y1"], vec![0, 1]);
        let (e, _) = err(kind, None);
        assert!(e.contains("'Y'") && e.contains("Gaussian"), "{e}");
        // A node missing from the data: no evidence by default, an error when asked for,
        // and an error for the log-likelihood.
        let mut missing = ok();
        missing.remove(1);
        let d = dataset(missing);
        let c = classify_clg(&net, &d, "T", None).unwrap();
        assert_eq!(c.evidence_nodes, ["A", "Y"]);
        let m = ["M".to_string()];
        let e = classify_clg(&net, &d, "T", Some(&m))
            .unwrap_err()
            .to_string();
        assert!(e.contains("M"), "{e}");
        let e = clg_log_likelihood(&net, &d).unwrap_err().to_string();
        assert!(e.contains("M"), "{e}");
        let d = dataset(ok());
        let target_gaussian = classify_clg(&net, &d, "Y", None).unwrap_err().to_string();
        assert!(target_gaussian.contains("Gaussian"), "{target_gaussian}");
        let e = evaluate_clg(&net, &d.select_nodes(&[0, 1, 2]), "T", None).unwrap_err();
        assert!(e.to_string().contains("no column 'T'"), "{e}");
        let e = fit_clg(&d, &Dag::new(3), Prior::Mle, &Default::default()).unwrap_err();
        assert!(e.to_string().contains("DAG"), "{e}");
    }
}
