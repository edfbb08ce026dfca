//! Generative mixed models (ARCHITECTURE.md, "File formats"): a discrete Bayesian network whose continuous
//! nodes emit Gaussian vectors chosen by their (hidden) state, plus conditional linear
//! Gaussian (CLG) nodes that regress on other CLG nodes.
//!
//! Three kinds of node:
//! - a **discrete** node has states and a CPT given its parents' states; it emits its
//!   state label;
//! - a **hidden-state continuous** node (a `continuous` block) has states and a CPT like a
//!   discrete node and emits a `dim`-dimensional vector from the Gaussian of its current
//!   state; its state is hidden in the sampled table;
//! - a **CLG** node (a `clg` block) has no states and no CPT. Its parents split by kind:
//!   the discrete and hidden-state parents (by their state) form the configuration `c`,
//!   numbered like CPT rows (listed order, last parent fastest), and the CLG parents are
//!   the regressors `x` (their columns concatenated in listed order). Given them the node
//!   is `Y = a_c + B_c x + ε`, `ε ~ N(0, Σ_c)`: one regression per configuration.
//!
//! Discrete and hidden-state nodes cannot have CLG parents (the arc is refused with an
//! error naming it): the discrete part of the model is a Bayesian network of its own, the
//! *discrete skeleton* ([`GenerativeModel::bayes_net`]), and the CLG nodes hang below it.
//!
//! # The RON format
//!
//! ```ron
//! GenerativeModel(
//!     name: "tiny",
//!     description: Some("optional free text"),
//!     nodes: [
//!         (name: "A", states: ["lo", "hi"], cpt: [[0.3, 0.7]]),
//!         (
//!             name: "X",
//!             states: ["x1", "x2"],
//!             parents: ["A"],
//!             // one row per parent configuration, last parent varying fastest:
//!             cpt: [
//!                 [0.9, 0.1], // A=lo
//!                 [0.2, 0.8], // A=hi
//!             ],
//!             continuous: Some((dim: 2, gaussians: [
//!                 Full(mean: [0.0, 0.0], cov: [[1.0, 0.3], [0.3, 1.0]]),
//!                 Diagonal(mean: [3.0, 1.0], var: [0.5, 0.5]),
//!             ])),
//!         ),
//!         // A CLG root: no states, no cpt, one regression (no discrete parents).
//!         (name: "Z", clg: Some((dim: 1, regressions: [(intercept: [1.0], var: [2.0])]))),
//!         (
//!             name: "Y",
//!             parents: ["A", "Z"], // A discrete (configurations), Z a CLG regressor
//!             clg: Some((dim: 1, regressions: [
//!                 (intercept: [0.0], coefficients: [[0.8]], cov: [[1.0]]),  // A=lo
//!                 (intercept: [2.0], coefficients: [[-0.5]], cov: [[0.5]]), // A=hi
//!             ])),
//!         ),
//!     ],
//! )
//! ```
//!
//! Gaussians, one per state of the node, in state order:
//! - `Full(mean, cov)`: covariance given in full (symmetric, positive definite);
//! - `Diagonal(mean, var)`: independent coordinates with variances `var` (all > 0);
//! - `LowRank(mean, loadings, noise)`: `Σ = W Wᵀ + noise² I` with `loadings` the `dim × k`
//!   matrix `W` (one row per coordinate) and `noise > 0`; drawn as `mean + W z + noise ε`
//!   with `z`, `ε` standard normal, so high dimensions cost `O(dim · k)` per draw.
//!
//! CLG regressions, one per configuration of the node's discrete parents (one in all when
//! it has none), each with
//! - `intercept`: `a_c`, `dim` entries;
//! - `coefficients`: `B_c`, `dim` rows of one entry per regressor column (the CLG parents'
//!   dimensions summed, in parent order); left out (or `[]`) when there are no CLG parents;
//! - exactly one of `cov` (`Σ_c` in full, `dim` rows of `dim`, symmetric positive
//!   definite) and `var` (`Σ_c` diagonal, `dim` positive variances).
//!
//! `data/clg_tiny/clg_tiny.ron` is a small example with CLG nodes: a 1-dim root `X`, a
//! 1-dim `Y` given discrete `A` and regressor `X`, and a 2-dim `Z` given discrete `B` and
//! regressors `X`, `Y` (full and diagonal covariances).
//!
//! Unknown fields are errors; RON syntax errors carry line and column; model errors name
//! the node and the offending row, state, regression or entry (sizes, probabilities,
//! non-finite numbers, covariances that are not symmetric positive definite, unknown
//! parents, cycles, CLG parents of discrete nodes).
//!
//! # Sampled table
//!
//! Columns follow the node order. A discrete node is one column of state labels named like
//! the node. A continuous node of dimension `d ≥ 2` is the columns `stem.0 … stem.{d-1}`
//! (which a mixed CSV reader joins back into one node `stem`); a 1-dimensional node is a
//! single numeric column named `stem`. A CLG node's columns are named the same way. State
//! labels of discrete nodes must not look like numbers (a reader would take the column as
//! numeric).
//!
//! [`GenerativeModel::sample_with_states`] also returns the states of the discrete
//! skeleton's nodes (discrete and hidden-state nodes; CLG nodes have none and are left
//! out), and [`MixedSample::discrete`] the observed discrete nodes.
//! [`GenerativeModel::true_dag`] has every node and arc, CLG ones included;
//! [`GenerativeModel::to_clg_network`] turns a model without hidden-state nodes into the
//! equivalent [`ClgNetwork`].
//!
//! # Randomness
//!
//! The states are drawn exactly as [`crate::network::sample::sample`] draws them from the
//! discrete skeleton ([`GenerativeModel::to_bayes_net`]) with the same seed, so the hidden
//! states equal a plain forward sample of the skeleton (and adding CLG nodes to a model
//! changes none of its states). The Gaussian noise of node `v` (`v` its index in the
//! model) comes from its own ChaCha8 stream (`rng_from_seed(seed)` with stream `1 + v`), so
//! changing one node's Gaussians never changes another node's noise. CLG nodes are drawn
//! after the states, in topological order, row by row `a_c + B_c x + L ε` with `L` the
//! Cholesky factor of `Σ_c` (the square roots of `var`) and `ε` the next `dim` normals of
//! the node's stream; a CLG node's values change with its regressors' values, as they
//! should. Standard normals are drawn by the
//! Box–Muller transform written out here (both values of each pair used), which keeps the
//! output bit-for-bit stable independent of the version of any distribution crate.

use std::collections::{HashMap, HashSet};
use std::io::Write;
use std::path::Path;

use ndarray::Array2;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::data::dataset::Dataset;
use crate::error::Location;
use crate::network::bayesnet::{BayesNet, Cpt, Variable, ROW_SUM_TOLERANCE};
use crate::network::clg::{ClgKind, ClgNet, ClgNetwork, ClgNode, LocalModel, Regression};
use crate::network::dag::Dag;
use crate::network::sample::{rng_from_seed, sample_with};
use crate::{Error, Result};

/// A generative model as written in RON (unvalidated; see [`GenerativeModel`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename = "GenerativeModel")]
pub struct ModelSpec {
    /// Model name.
    pub name: String,
    /// Free text (provenance, purpose).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// The nodes, in column order. Parents may be listed before or after their children.
    pub nodes: Vec<NodeSpec>,
}

/// One node of a [`ModelSpec`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NodeSpec {
    /// Node name (unique).
    pub name: String,
    /// State names (for a continuous node: its mixture components; none for a CLG node).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub states: Vec<String>,
    /// Parent names, in CPT order (the last parent varies fastest over the rows). For a
    /// CLG node the discrete parents, in their listed order, number the configurations and
    /// the CLG parents, in their listed order, are the regressors.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub parents: Vec<String>,
    /// One row of state probabilities per parent configuration (none for a CLG node).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub cpt: Vec<Vec<f64>>,
    /// Present for a continuous node: its emission Gaussians.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub continuous: Option<ContinuousSpec>,
    /// Present for a CLG node: its regressions (the node then has no states and no CPT).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clg: Option<ClgSpec>,
}

/// A conditional linear Gaussian node: one linear regression on the CLG parents per
/// configuration of the discrete parents, `Y | D = c, X = x ~ N(a_c + B_c x, Σ_c)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClgSpec {
    /// Dimension of the node's vector.
    pub dim: usize,
    /// One regression per configuration of the discrete parents (last parent fastest).
    pub regressions: Vec<RegressionSpec>,
}

/// One regression `N(intercept + coefficients · x, Σ)` of a [`ClgSpec`]; `Σ` is given by
/// exactly one of `cov` (full) and `var` (diagonal).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RegressionSpec {
    /// `a_c`: `dim` entries.
    pub intercept: Vec<f64>,
    /// `B_c`: `dim` rows of one entry per column of the CLG parents (in parent order); may
    /// be left out when the node has no CLG parents.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub coefficients: Vec<Vec<f64>>,
    /// `Σ_c` in full: `dim` rows of `dim` entries, symmetric positive definite.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub cov: Vec<Vec<f64>>,
    /// `Σ_c` diagonal: `dim` positive variances.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub var: Vec<f64>,
}

impl RegressionSpec {
    /// The residual covariance `Σ_c` (`dim × dim`), from `cov` or `var`.
    pub fn covariance(&self) -> Array2<f64> {
        if self.cov.is_empty() {
            let d = self.var.len();
            Array2::from_shape_fn((d, d), |(i, j)| if i == j { self.var[i] } else { 0.0 })
        } else {
            let d = self.cov.len();
            Array2::from_shape_fn((d, d), |(i, j)| self.cov[i][j])
        }
    }

    /// Coefficient `[i][j]` (row `i` of `B_c`, regressor column `j`); 0 when left out.
    pub fn coefficient(&self, i: usize, j: usize) -> f64 {
        self.coefficients
            .get(i)
            .and_then(|row| row.get(j))
            .copied()
            .unwrap_or(0.0)
    }
}

/// The emission of a continuous node: one Gaussian per state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContinuousSpec {
    /// Dimension of the emitted vector.
    pub dim: usize,
    /// One Gaussian per state, in state order.
    pub gaussians: Vec<GaussianSpec>,
}

/// A Gaussian in one of three parameterisations.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum GaussianSpec {
    /// Mean and full covariance (rows of a symmetric positive-definite matrix).
    Full {
        /// Mean vector.
        mean: Vec<f64>,
        /// Covariance, `dim` rows of `dim` entries.
        cov: Vec<Vec<f64>>,
    },
    /// Mean and per-coordinate variances (a diagonal covariance).
    Diagonal {
        /// Mean vector.
        mean: Vec<f64>,
        /// Variances, all positive.
        var: Vec<f64>,
    },
    /// Mean and `Σ = W Wᵀ + noise² I`.
    LowRank {
        /// Mean vector.
        mean: Vec<f64>,
        /// `W`: `dim` rows of `k` entries.
        loadings: Vec<Vec<f64>>,
        /// Isotropic noise standard deviation (> 0).
        noise: f64,
    },
}

impl GaussianSpec {
    /// The mean vector.
    pub fn mean(&self) -> &[f64] {
        match self {
            GaussianSpec::Full { mean, .. }
            | GaussianSpec::Diagonal { mean, .. }
            | GaussianSpec::LowRank { mean, .. } => mean,
        }
    }

    /// The covariance matrix (`dim × dim`), computed for the low-rank and diagonal forms.
    pub fn covariance(&self) -> Array2<f64> {
        let d = self.mean().len();
        match self {
            GaussianSpec::Full { cov, .. } => Array2::from_shape_fn((d, d), |(i, j)| cov[i][j]),
            GaussianSpec::Diagonal { var, .. } => {
                Array2::from_shape_fn((d, d), |(i, j)| if i == j { var[i] } else { 0.0 })
            }
            GaussianSpec::LowRank {
                loadings, noise, ..
            } => Array2::from_shape_fn((d, d), |(i, j)| {
                let wij: f64 = loadings[i]
                    .iter()
                    .zip(&loadings[j])
                    .map(|(a, b)| a * b)
                    .sum();
                wij + if i == j { noise * noise } else { 0.0 }
            }),
        }
    }
}

/// A validated Gaussian, ready to sample.
#[derive(Debug, Clone)]
enum Sampler {
    /// `mean + L z` with `L` lower triangular (row-major `d × d`).
    Chol { mean: Vec<f64>, l: Vec<f64> },
    /// `mean + sd ∘ z`.
    Diag { mean: Vec<f64>, sd: Vec<f64> },
    /// `mean + W z + noise ε` (`w` row-major `d × k`).
    LowRank {
        mean: Vec<f64>,
        w: Vec<f64>,
        k: usize,
        noise: f64,
    },
}

/// Standard normals by Box–Muller, using both values of each pair.
struct Normals {
    rng: ChaCha8Rng,
    spare: Option<f64>,
}

impl Normals {
    fn new(seed: u64, stream: u64) -> Self {
        let mut rng = rng_from_seed(seed);
        rng.set_stream(stream);
        Normals { rng, spare: None }
    }

    #[inline]
    fn next(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        // u1 in (0, 1] so that ln(u1) is finite.
        let u1: f64 = 1.0 - self.rng.random::<f64>();
        let u2: f64 = self.rng.random::<f64>();
        let r = (-2.0 * u1.ln()).sqrt();
        let t = std::f64::consts::TAU * u2;
        self.spare = Some(r * t.sin());
        r * t.cos()
    }
}

impl Sampler {
    /// Draws one vector into `out` (length `d`), using `z` as scratch.
    fn draw(&self, g: &mut Normals, z: &mut Vec<f64>, out: &mut [f64]) {
        match self {
            Sampler::Chol { mean, l } => {
                let d = mean.len();
                z.clear();
                z.extend((0..d).map(|_| g.next()));
                for i in 0..d {
                    let row = &l[i * d..i * d + i + 1];
                    out[i] = mean[i] + row.iter().zip(z.iter()).map(|(a, b)| a * b).sum::<f64>();
                }
            }
            Sampler::Diag { mean, sd } => {
                for i in 0..mean.len() {
                    out[i] = mean[i] + sd[i] * g.next();
                }
            }
            Sampler::LowRank { mean, w, k, noise } => {
                let k = *k;
                z.clear();
                z.extend((0..k).map(|_| g.next()));
                for i in 0..mean.len() {
                    let row = &w[i * k..(i + 1) * k];
                    let wz: f64 = row.iter().zip(z.iter()).map(|(a, b)| a * b).sum();
                    out[i] = mean[i] + wz + noise * g.next();
                }
            }
        }
    }
}

/// Cholesky factor (row-major lower triangle) of a symmetric matrix, or the index of the
/// first non-positive pivot.
fn cholesky(a: &[Vec<f64>]) -> std::result::Result<Vec<f64>, usize> {
    let d = a.len();
    let scale = (0..d).map(|i| a[i][i].abs()).fold(0.0, f64::max);
    let mut l = vec![0.0; d * d];
    for i in 0..d {
        for j in 0..=i {
            let mut s = a[i][j];
            for k in 0..j {
                s -= l[i * d + k] * l[j * d + k];
            }
            if i == j {
                if s.is_nan() || s <= 1e-12 * scale || !s.is_finite() {
                    return Err(i);
                }
                l[i * d + i] = s.sqrt();
            } else {
                l[i * d + j] = s / l[j * d + j];
            }
        }
    }
    Ok(l)
}

/// A validated CLG node, ready to sample.
#[derive(Debug, Clone)]
struct ClgSampler {
    /// Discrete (and hidden-state) parents, model indices, in configuration order.
    discrete: Vec<usize>,
    /// CLG parents, model indices, in column order.
    regressors: Vec<usize>,
    /// Per configuration: the noise (mean = intercept) and `B_c` row-major `dim × p`.
    regressions: Vec<(Sampler, Vec<f64>)>,
    /// Columns of the regressors.
    p: usize,
}

/// A validated generative mixed model.
#[derive(Debug, Clone)]
pub struct GenerativeModel {
    spec: ModelSpec,
    /// The discrete skeleton: every node that is not a CLG node, in model order.
    net: BayesNet,
    /// Model index → index in `net` (`None` for a CLG node).
    skeleton: Vec<Option<usize>>,
    /// Every arc of the model.
    dag: Dag,
    samplers: Vec<Option<Vec<Sampler>>>,
    clgs: Vec<Option<ClgSampler>>,
}

/// The position of the first entry that is not a finite number.
fn non_finite<'a>(xs: impl IntoIterator<Item = &'a f64>) -> Option<usize> {
    xs.into_iter().position(|x| !x.is_finite())
}

/// Validates node `v`'s `clg` block (if any) against its parents `ps` and builds its
/// sampler; errors name the node (through `err`) and the regression.
#[expect(
    clippy::too_many_lines,
    reason = "not split yet (issue 31 §8): the checks and the sampler of one CLG node, each error naming the node"
)]
fn clg_sampler(
    spec: &ModelSpec,
    ps: &[usize],
    v: usize,
    err: &impl Fn(&str, String) -> Error,
) -> Result<Option<ClgSampler>> {
    let node = &spec.nodes[v];
    let Some(c) = &node.clg else {
        return Ok(None);
    };
    let d = c.dim;
    let clg_dim = |p: usize| spec.nodes[p].clg.as_ref().map(|c| c.dim);
    let discrete: Vec<usize> = ps
        .iter()
        .copied()
        .filter(|&p| clg_dim(p).is_none())
        .collect();
    let regressors: Vec<usize> = ps
        .iter()
        .copied()
        .filter(|&p| clg_dim(p).is_some())
        .collect();
    let p: usize = regressors.iter().filter_map(|&r| clg_dim(r)).sum();
    let q: usize = discrete
        .iter()
        .map(|&p| spec.nodes[p].states.len())
        .product();
    let names = |xs: &[usize]| {
        xs.iter()
            .map(|&x| spec.nodes[x].name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    };
    if c.regressions.len() != q {
        return Err(err(
            &node.name,
            format!(
                "clg has {} regressions, expected {q} (one per configuration of the discrete \
                 parents [{}], last parent fastest)",
                c.regressions.len(),
                names(&discrete)
            ),
        ));
    }
    let mut regressions = Vec::with_capacity(q);
    for (j, reg) in c.regressions.iter().enumerate() {
        let rerr = |msg: String| {
            err(
                &node.name,
                format!(
                    "regression {j} ({}): {msg}",
                    config_label(spec, &discrete, j)
                ),
            )
        };
        let finite = |bad: Option<usize>, what: &str| match bad {
            Some(i) => Err(rerr(format!("{what} entry {i} is not a finite number"))),
            None => Ok(()),
        };
        if reg.intercept.len() != d {
            return Err(rerr(format!(
                "intercept has {} entries, expected dim {d}",
                reg.intercept.len()
            )));
        }
        finite(non_finite(&reg.intercept), "intercept")?;
        let left_out = reg.coefficients.is_empty() && p == 0;
        if !left_out
            && (reg.coefficients.len() != d || reg.coefficients.iter().any(|r| r.len() != p))
        {
            return Err(rerr(format!(
                "coefficients must be {d} rows (dim) of {p} entries (the columns of the CLG \
                 parents [{}]), got {} rows of {:?} entries",
                names(&regressors),
                reg.coefficients.len(),
                reg.coefficients.iter().map(Vec::len).collect::<Vec<_>>()
            )));
        }
        finite(
            non_finite(reg.coefficients.iter().flatten()),
            "coefficients",
        )?;
        let b: Vec<f64> = (0..d * p).map(|k| reg.coefficient(k / p, k % p)).collect();
        let noise = match (reg.cov.is_empty(), reg.var.is_empty()) {
            (false, false) => return Err(rerr("give either cov or var, not both".into())),
            (true, true) => {
                return Err(rerr(
                    "has no covariance: give cov (full) or var (diagonal)".into(),
                ))
            }
            (false, true) => {
                let cov = &reg.cov;
                if cov.len() != d || cov.iter().any(|row| row.len() != d) {
                    return Err(rerr(format!("cov must be {d} rows of {d} entries")));
                }
                finite(non_finite(cov.iter().flatten()), "cov")?;
                for i in 0..d {
                    for k in 0..i {
                        let (a, b) = (cov[i][k], cov[k][i]);
                        if (a - b).abs() > 1e-9 * (1.0 + a.abs().max(b.abs())) {
                            return Err(rerr(format!(
                                "cov is not symmetric: [{i}][{k}] = {a} but [{k}][{i}] = {b}"
                            )));
                        }
                    }
                }
                let l = cholesky(cov).map_err(|i| {
                    rerr(format!(
                        "cov is not positive definite (Cholesky fails at pivot {i})"
                    ))
                })?;
                Sampler::Chol {
                    mean: reg.intercept.clone(),
                    l,
                }
            }
            (true, false) => {
                let var = &reg.var;
                if var.len() != d {
                    return Err(rerr(format!(
                        "var has {} entries, expected dim {d}",
                        var.len()
                    )));
                }
                if let Some(i) = var.iter().position(|x| !(*x > 0.0 && x.is_finite())) {
                    return Err(rerr(format!(
                        "var[{i}] = {} must be positive and finite (covariance positive definite)",
                        var[i]
                    )));
                }
                Sampler::Diag {
                    mean: reg.intercept.clone(),
                    sd: var.iter().map(|x| x.sqrt()).collect(),
                }
            }
        };
        regressions.push((noise, b));
    }
    Ok(Some(ClgSampler {
        discrete,
        regressors,
        regressions,
        p,
    }))
}

/// Whether a label would be read as a number by a CSV reader.
fn looks_numeric(s: &str) -> bool {
    s.trim().parse::<f64>().is_ok()
}

impl GenerativeModel {
    /// Reads and validates a model file.
    pub fn read(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let text = crate::io_util::read_text(path)?;
        Self::parse(&path.display().to_string(), &text)
    }

    /// Parses and validates RON text; `file` labels errors.
    pub fn parse(file: &str, text: &str) -> Result<Self> {
        let spec: ModelSpec = ron::Options::default().from_str(text).map_err(|e| {
            Error::parse(
                Location::new(file, e.span.start.line).column(e.span.start.col),
                e.code.to_string(),
            )
        })?;
        Self::from_spec(spec, file)
    }

    /// Validates a spec: names unique, CLG nodes without states or CPT, parents known, no
    /// CLG parent of a node with states, acyclic, CPT shapes and row sums, Gaussian
    /// dimensions, CLG regressions (one per configuration, sizes, finite numbers),
    /// covariances symmetric positive definite, column names unique. `file` labels errors.
    #[expect(
        clippy::too_many_lines,
        reason = "one check after another in the order the doc comment lists them, each naming its node; the later ones rely on the earlier"
    )]
    pub fn from_spec(spec: ModelSpec, file: &str) -> Result<Self> {
        let at = |node: &str| Location::new(file, 0).field(format!("node '{node}'"));
        let err = |node: &str, msg: String| Error::parse(at(node), msg);
        let n = spec.nodes.len();
        if n == 0 {
            return Err(Error::parse(
                Location::new(file, 0).field("nodes"),
                "the model has no nodes",
            ));
        }
        let mut index: HashMap<&str, usize> = HashMap::new();
        for (v, node) in spec.nodes.iter().enumerate() {
            if node.name.trim().is_empty() {
                return Err(err(&node.name, format!("node {v} has an empty name")));
            }
            if index.insert(node.name.as_str(), v).is_some() {
                return Err(err(&node.name, "declared twice".into()));
            }
            if node.clg.is_some() {
                let extra = [
                    (!node.states.is_empty(), "states"),
                    (!node.cpt.is_empty(), "a cpt"),
                    (node.continuous.is_some(), "a continuous block"),
                ];
                if let Some((_, what)) = extra.iter().find(|(has, _)| *has) {
                    return Err(err(
                        &node.name,
                        format!(
                            "is a CLG node (it has a clg block) and cannot also have {what}: \
                             its values are drawn from its regressions"
                        ),
                    ));
                }
                continue;
            }
            if node.states.is_empty() {
                return Err(err(
                    &node.name,
                    "has no states (a continuous CLG node needs a clg block)".into(),
                ));
            }
            let mut seen = HashSet::new();
            for s in &node.states {
                if !seen.insert(s.as_str()) {
                    return Err(err(&node.name, format!("declares state '{s}' twice")));
                }
                if node.continuous.is_none() && looks_numeric(s) {
                    return Err(err(
                        &node.name,
                        format!(
                            "state label '{s}' looks like a number; a CSV reader would take \
                             the column as numeric (use e.g. 's{s}')"
                        ),
                    ));
                }
            }
        }
        let names: Vec<String> = spec.nodes.iter().map(|s| s.name.clone()).collect();
        // Parents and acyclicity.
        let mut dag = Dag::new(n);
        let mut parent_idx: Vec<Vec<usize>> = Vec::with_capacity(n);
        for (v, node) in spec.nodes.iter().enumerate() {
            let mut ps = Vec::with_capacity(node.parents.len());
            for p in &node.parents {
                let Some(&pi) = index.get(p.as_str()) else {
                    return Err(Error::parse(
                        at(&node.name),
                        format!("unknown parent '{p}' (nodes are: {})", names.join(", ")),
                    ));
                };
                if pi == v {
                    return Err(err(&node.name, "lists itself as a parent".into()));
                }
                if ps.contains(&pi) {
                    return Err(err(&node.name, format!("lists parent '{p}' twice")));
                }
                ps.push(pi);
            }
            parent_idx.push(ps);
        }
        let is_clg = |v: usize| spec.nodes[v].clg.is_some();
        for (v, ps) in parent_idx.iter().enumerate() {
            if is_clg(v) {
                continue;
            }
            if let Some(&p) = ps.iter().find(|&&p| is_clg(p)) {
                return Err(err(
                    &names[v],
                    format!(
                        "parent '{}' is a CLG node: the arc {} -> {} is not allowed (a CLG \
                         node can only be a regressor of another CLG node; discrete and \
                         hidden-state nodes take only discrete and hidden-state parents)",
                        names[p], names[p], names[v]
                    ),
                ));
            }
        }
        for (v, ps) in parent_idx.iter().enumerate() {
            for &p in ps {
                dag.try_add_edge(p, v).map_err(|e| {
                    Error::parse(
                        at(&names[v]),
                        format!("parent '{}': {}", names[p], e.named(&names)),
                    )
                })?;
            }
        }
        // CPTs of the discrete skeleton (the nodes that are not CLG nodes).
        let mut skeleton = vec![None; n];
        let mut next = 0;
        for (v, slot) in skeleton.iter_mut().enumerate() {
            if !is_clg(v) {
                *slot = Some(next);
                next += 1;
            }
        }
        let mut variables = Vec::with_capacity(n);
        let mut cpts = Vec::with_capacity(n);
        for (v, node) in spec.nodes.iter().enumerate() {
            if is_clg(v) {
                continue;
            }
            let r = node.states.len();
            let q: usize = parent_idx[v]
                .iter()
                .map(|&p| spec.nodes[p].states.len())
                .product();
            if node.cpt.len() != q {
                return Err(err(
                    &node.name,
                    format!(
                        "cpt has {} rows, expected {q} (one per configuration of parents [{}], \
                         last parent fastest)",
                        node.cpt.len(),
                        node.parents.join(", ")
                    ),
                ));
            }
            let mut values = Vec::with_capacity(q * r);
            for (j, row) in node.cpt.iter().enumerate() {
                let label = || config_label(&spec, &parent_idx[v], j);
                if row.len() != r {
                    return Err(err(
                        &node.name,
                        format!(
                            "cpt row {j} ({}) has {} entries, expected {r} (one per state)",
                            label(),
                            row.len()
                        ),
                    ));
                }
                let sum: f64 = row.iter().sum();
                let bad = row.iter().any(|p| !p.is_finite() || *p < 0.0 || *p > 1.0);
                if bad || (sum - 1.0).abs() > ROW_SUM_TOLERANCE {
                    return Err(err(
                        &node.name,
                        format!(
                            "cpt row {j} ({}) must be probabilities summing to 1 (within {}), \
                             got {:?} (sum {sum})",
                            label(),
                            ROW_SUM_TOLERANCE,
                            row
                        ),
                    ));
                }
                values.extend_from_slice(row);
            }
            variables.push(Variable::new(node.name.clone(), node.states.clone()));
            cpts.push(Cpt {
                parents: parent_idx[v].iter().filter_map(|&p| skeleton[p]).collect(),
                values,
            });
        }
        // Gaussians.
        let mut samplers = Vec::with_capacity(n);
        for node in &spec.nodes {
            let Some(c) = &node.continuous else {
                samplers.push(None);
                continue;
            };
            let d = c.dim;
            if d == 0 {
                return Err(err(&node.name, "continuous dim must be at least 1".into()));
            }
            if c.gaussians.len() != node.states.len() {
                return Err(err(
                    &node.name,
                    format!(
                        "has {} states but {} gaussians (one per state)",
                        node.states.len(),
                        c.gaussians.len()
                    ),
                ));
            }
            let mut ss = Vec::with_capacity(d);
            for (s, g) in c.gaussians.iter().enumerate() {
                let st = &node.states[s];
                let gerr =
                    |msg: String| err(&node.name, format!("gaussian of state '{st}': {msg}"));
                let mean = g.mean();
                if mean.len() != d {
                    return Err(gerr(format!(
                        "mean has {} entries, expected dim {d}",
                        mean.len()
                    )));
                }
                if mean.iter().any(|x| !x.is_finite()) {
                    return Err(gerr("mean has a non-finite entry".into()));
                }
                let sampler = match g {
                    GaussianSpec::Full { cov, .. } => {
                        if cov.len() != d || cov.iter().any(|row| row.len() != d) {
                            return Err(gerr(format!("cov must be {d} rows of {d} entries")));
                        }
                        for i in 0..d {
                            for j in 0..i {
                                let (a, b) = (cov[i][j], cov[j][i]);
                                if !a.is_finite()
                                    || (a - b).abs() > 1e-9 * (1.0 + a.abs().max(b.abs()))
                                {
                                    return Err(gerr(format!(
                                        "cov is not symmetric: [{i}][{j}] = {a} but [{j}][{i}] = {b}"
                                    )));
                                }
                            }
                        }
                        let l = cholesky(cov).map_err(|i| {
                            gerr(format!(
                                "cov is not positive definite (Cholesky fails at pivot {i})"
                            ))
                        })?;
                        Sampler::Chol {
                            mean: mean.to_vec(),
                            l,
                        }
                    }
                    GaussianSpec::Diagonal { var, .. } => {
                        if var.len() != d {
                            return Err(gerr(format!(
                                "var has {} entries, expected dim {d}",
                                var.len()
                            )));
                        }
                        if let Some(i) = var.iter().position(|x| !(*x > 0.0 && x.is_finite())) {
                            return Err(gerr(format!(
                                "var[{i}] = {} must be positive (covariance positive definite)",
                                var[i]
                            )));
                        }
                        Sampler::Diag {
                            mean: mean.to_vec(),
                            sd: var.iter().map(|x| x.sqrt()).collect(),
                        }
                    }
                    GaussianSpec::LowRank {
                        loadings, noise, ..
                    } => {
                        if loadings.len() != d {
                            return Err(gerr(format!(
                                "loadings has {} rows, expected dim {d}",
                                loadings.len()
                            )));
                        }
                        let k = loadings[0].len();
                        if let Some(i) = loadings.iter().position(|row| row.len() != k) {
                            return Err(gerr(format!(
                                "loadings row {i} has {} entries, row 0 has {k}",
                                loadings[i].len()
                            )));
                        }
                        if loadings.iter().flatten().any(|x| !x.is_finite()) {
                            return Err(gerr("loadings has a non-finite entry".into()));
                        }
                        if !(*noise > 0.0 && noise.is_finite()) {
                            return Err(gerr(format!(
                                "noise = {noise} must be positive (covariance positive definite)"
                            )));
                        }
                        Sampler::LowRank {
                            mean: mean.to_vec(),
                            w: loadings.iter().flatten().copied().collect(),
                            k,
                            noise: *noise,
                        }
                    }
                };
                ss.push(sampler);
            }
            samplers.push(Some(ss));
        }
        for node in &spec.nodes {
            if node.clg.as_ref().is_some_and(|c| c.dim == 0) {
                return Err(err(&node.name, "clg dim must be at least 1".into()));
            }
        }
        let mut clgs = Vec::with_capacity(n);
        for v in 0..n {
            clgs.push(clg_sampler(&spec, &parent_idx[v], v, &err)?);
        }
        let net = BayesNet::new(spec.name.clone(), variables, cpts)?;
        let model = GenerativeModel {
            spec,
            net,
            skeleton,
            dag,
            samplers,
            clgs,
        };
        let mut cols = HashSet::new();
        for c in model.columns() {
            if !cols.insert(c.clone()) {
                return Err(Error::parse(
                    Location::new(file, 0).field(format!("column '{c}'")),
                    "two nodes produce the same CSV column name",
                ));
            }
        }
        Ok(model)
    }

    /// The spec as loaded.
    pub fn spec(&self) -> &ModelSpec {
        &self.spec
    }

    /// Model name.
    pub fn name(&self) -> &str {
        &self.spec.name
    }

    /// Number of nodes.
    pub fn n(&self) -> usize {
        self.spec.nodes.len()
    }

    /// Node names in order.
    pub fn names(&self) -> Vec<String> {
        self.spec.nodes.iter().map(|x| x.name.clone()).collect()
    }

    /// Index of a node by name, or an `Unknown` error.
    pub fn require(&self, name: &str) -> Result<usize> {
        let found = self.spec.nodes.iter().position(|x| x.name == name);
        found.ok_or_else(|| Error::Unknown {
            kind: "node",
            name: name.to_string(),
            hint: Some(format!("nodes are: {}", self.names().join(", "))),
        })
    }

    /// Whether node `v` is continuous: it emits numeric columns, either from the Gaussian
    /// of its hidden state or (a CLG node) from its regressions.
    pub fn is_continuous(&self, v: usize) -> bool {
        let node = &self.spec.nodes[v];
        node.continuous.is_some() || node.clg.is_some()
    }

    /// Whether node `v` is a CLG node (no states; see [`ClgSpec`]).
    pub fn is_clg(&self, v: usize) -> bool {
        self.spec.nodes[v].clg.is_some()
    }

    /// The regressions of CLG node `v` (`None` for other nodes).
    pub fn clg(&self, v: usize) -> Option<&ClgSpec> {
        self.spec.nodes[v].clg.as_ref()
    }

    /// The discrete (and hidden-state) parents of CLG node `v`, in configuration order,
    /// and its CLG parents, in regressor-column order (both empty for other nodes).
    pub fn clg_parents(&self, v: usize) -> (&[usize], &[usize]) {
        match &self.clgs[v] {
            Some(c) => (&c.discrete, &c.regressors),
            None => (&[], &[]),
        }
    }

    /// Dimension of node `v`'s emission (0 for a discrete node).
    pub fn dim(&self, v: usize) -> usize {
        let node = &self.spec.nodes[v];
        match (&node.continuous, &node.clg) {
            (Some(c), _) => c.dim,
            (None, Some(c)) => c.dim,
            (None, None) => 0,
        }
    }

    /// The Gaussian of state `state` of continuous node `v`.
    pub fn gaussian(&self, v: usize, state: usize) -> Option<&GaussianSpec> {
        self.spec.nodes[v]
            .continuous
            .as_ref()
            .map(|c| &c.gaussians[state])
    }

    /// The CSV column names of node `v` (see the module docs).
    pub fn node_columns(&self, v: usize) -> Vec<String> {
        let name = &self.spec.nodes[v].name;
        match self.dim(v) {
            0 | 1 => vec![name.clone()],
            d => (0..d).map(|k| format!("{name}.{k}")).collect(),
        }
    }

    /// All CSV column names in order.
    pub fn columns(&self) -> Vec<String> {
        (0..self.n()).flat_map(|v| self.node_columns(v)).collect()
    }

    /// The discrete skeleton: every node that has states (hidden ones included) with its
    /// CPT, in model order. CLG nodes have no states and are left out, so for a model with
    /// CLG nodes the skeleton's indices are not the model's ([`Self::skeleton_index`]); the
    /// arcs into CLG nodes are in [`Self::true_dag`] only. Without CLG nodes the skeleton
    /// is the whole model, index for index.
    pub fn bayes_net(&self) -> &BayesNet {
        &self.net
    }

    /// A copy of the discrete skeleton ([`Self::bayes_net`]: CLG nodes left out).
    pub fn to_bayes_net(&self) -> BayesNet {
        self.net.clone()
    }

    /// The index of node `v` in the discrete skeleton (`None` for a CLG node).
    pub fn skeleton_index(&self, v: usize) -> Option<usize> {
        self.skeleton[v]
    }

    /// The true structure over every node (CLG nodes and their arcs included).
    pub fn true_dag(&self) -> Dag {
        self.dag.clone()
    }

    /// The ground-truth mixed network of a model whose nodes are all discrete or CLG: each
    /// discrete node with its CPT as a [`LocalModel::Table`], each CLG node as a Gaussian
    /// node with its discrete and CLG parents and one [`Regression`] per configuration
    /// (`rows: 0`; covariances from `cov` or `var`). A hidden-state continuous node has no
    /// counterpart in a [`ClgNetwork`] and is an error naming it.
    pub fn to_clg_network(&self) -> Result<ClgNetwork> {
        let mut nodes = Vec::with_capacity(self.n());
        for (v, node) in self.spec.nodes.iter().enumerate() {
            if node.continuous.is_some() {
                return Err(Error::inconsistent(format!(
                    "model '{}': node '{}' is a hidden-state continuous node (a Gaussian \
                     mixture), which a mixed (ClgNet) network cannot hold; only models of \
                     discrete and CLG nodes convert",
                    self.spec.name, node.name
                )));
            }
            let name_of = |ps: &[usize]| -> Vec<String> {
                ps.iter()
                    .map(|&p| self.spec.nodes[p].name.clone())
                    .collect()
            };
            nodes.push(match (&node.clg, &self.clgs[v]) {
                (Some(c), Some(s)) => ClgNode {
                    name: node.name.clone(),
                    kind: ClgKind::Gaussian { dims: c.dim },
                    discrete_parents: name_of(&s.discrete),
                    continuous_parents: name_of(&s.regressors),
                    model: LocalModel::Gaussian {
                        regressions: c
                            .regressions
                            .iter()
                            .zip(&s.regressions)
                            .map(|(r, (_, b))| Regression {
                                intercept: r.intercept.clone(),
                                coefficients: b.clone(),
                                covariance: r.covariance().iter().copied().collect(),
                                rows: 0,
                            })
                            .collect(),
                    },
                },
                _ => ClgNode {
                    name: node.name.clone(),
                    kind: ClgKind::Discrete {
                        states: node.states.clone(),
                    },
                    discrete_parents: node.parents.clone(),
                    continuous_parents: Vec::new(),
                    model: LocalModel::Table {
                        values: node.cpt.iter().flatten().copied().collect(),
                    },
                },
            });
        }
        ClgNet {
            name: self.spec.name.clone(),
            nodes,
        }
        .validate()
    }

    /// Draws `rows` samples (the observed table; continuous nodes' states hidden).
    pub fn sample(&self, rows: usize, seed: u64) -> Result<MixedSample> {
        Ok(self.sample_with_states(rows, seed)?.0)
    }

    /// Draws `rows` samples and also returns every node's state (hidden ones included) as a
    /// discrete data set over the nodes of the discrete skeleton in model order (every
    /// node but the CLG nodes, which have no states). The states equal
    /// `network::sample::sample(&self.to_bayes_net(), rows, seed)`.
    pub fn sample_with_states(&self, rows: usize, seed: u64) -> Result<(MixedSample, Dataset)> {
        // Per row: each node's state (1 byte) and its codes (8), a continuous node's values.
        let per_row: u128 = (0..self.n())
            .map(|v| match (&self.samplers[v], &self.clgs[v]) {
                (None, None) => 9,
                (Some(_), _) => 9 + 8 * self.dim(v) as u128,
                (None, Some(_)) => 8 * self.dim(v) as u128,
            })
            .sum();
        crate::limits::check_memory(
            &format!("sampling {rows} rows of {} nodes", self.n()),
            rows as u128,
            per_row,
        )?;
        let mut streams = self.streams(seed);
        self.sample_chunk(rows, &mut streams)
    }

    /// The random streams of a sample: the discrete skeleton's (row by row) and one normal
    /// stream per node (`1 + v`), kept across chunks so a chunked sample is the same sample.
    fn streams(&self, seed: u64) -> SampleStreams {
        SampleStreams {
            rng: rng_from_seed(seed),
            normals: (0..self.n())
                .map(|v| Normals::new(seed, 1 + v as u64))
                .collect(),
        }
    }

    /// The rows a streamed sample draws at a time.
    pub const STREAM_CHUNK: usize = 4096;

    /// Draws `rows` samples and writes them as CSV to `out` as they are drawn, in chunks of
    /// [`Self::STREAM_CHUNK`] rows, so memory does not grow with `rows`. The bytes are those
    /// of `self.sample(rows, seed)?.write_csv(out, digits)`.
    pub fn sample_csv_to(
        &self,
        rows: usize,
        seed: u64,
        digits: usize,
        out: impl Write,
    ) -> Result<()> {
        let io = |e: std::io::Error| Error::io("<output>", e);
        let mut w = std::io::BufWriter::with_capacity(1 << 16, out);
        let mut streams = self.streams(seed);
        let mut done = 0;
        let mut first = true;
        while done < rows || first {
            let k = (rows - done).min(Self::STREAM_CHUNK);
            let (chunk, _) = self.sample_chunk(k, &mut streams)?;
            if first {
                chunk.write_header(&mut w)?;
                first = false;
            }
            chunk.write_rows(&mut w, digits)?;
            done += k;
        }
        w.flush().map_err(io)
    }

    /// The next `rows` rows of the sample whose streams are `streams`.
    #[expect(
        clippy::expect_used,
        reason = "the rows of a freshly allocated standard-layout Array2 are contiguous"
    )]
    fn sample_chunk(
        &self,
        rows: usize,
        streams: &mut SampleStreams,
    ) -> Result<(MixedSample, Dataset)> {
        let states = sample_with(&self.net, rows, &mut streams.rng)?;
        let mut clg_values = self.sample_clg(&states, rows, &mut streams.normals);
        let mut blocks = Vec::with_capacity(self.n());
        for (v, node) in self.spec.nodes.iter().enumerate() {
            let Some(w) = self.skeleton[v] else {
                blocks.push(SampleBlock::Continuous {
                    name: node.name.clone(),
                    values: clg_values[v].take().unwrap_or_default(),
                });
                continue;
            };
            let codes: Vec<usize> = (0..rows).map(|r| states.codes(w).get(r)).collect();
            match &self.samplers[v] {
                None => blocks.push(SampleBlock::Discrete {
                    name: node.name.clone(),
                    states: node.states.clone(),
                    codes,
                }),
                Some(ss) => {
                    let d = self.dim(v);
                    let g = &mut streams.normals[v];
                    let mut values = Array2::<f64>::zeros((rows, d));
                    let mut z = Vec::new();
                    for (r, mut row) in values.rows_mut().into_iter().enumerate() {
                        let out = row
                            .as_slice_mut()
                            .expect("rows of a standard-layout array are contiguous");
                        ss[codes[r]].draw(g, &mut z, out);
                    }
                    blocks.push(SampleBlock::Continuous {
                        name: node.name.clone(),
                        values,
                    });
                }
            }
        }
        Ok((MixedSample { rows, blocks }, states))
    }

    /// The values of every CLG node (indexed by model node; `None` for the others), drawn in
    /// topological order given the skeleton's states: row `r` of node `v` is
    /// `a_c + B_c x + L ε` with `c` the configuration of its discrete parents in row `r`,
    /// `x` its CLG parents' values in row `r` and `ε` from stream `1 + v`.
    #[expect(
        clippy::expect_used,
        reason = "a CLG's discrete parents have skeleton nodes, its regressors come first in topological order, and fresh Array2 rows are contiguous"
    )]
    fn sample_clg(
        &self,
        states: &Dataset,
        rows: usize,
        normals: &mut [Normals],
    ) -> Vec<Option<Array2<f64>>> {
        let mut out: Vec<Option<Array2<f64>>> = vec![None; self.n()];
        for v in self.dag.topological_order() {
            let Some(c) = &self.clgs[v] else {
                continue;
            };
            let d = self.dim(v);
            let card: Vec<usize> = c
                .discrete
                .iter()
                .map(|&p| self.spec.nodes[p].states.len())
                .collect();
            let codes: Vec<_> = c
                .discrete
                .iter()
                .map(|&p| states.codes(self.skeleton[p].expect("a discrete parent")))
                .collect();
            let parents: Vec<&Array2<f64>> = c
                .regressors
                .iter()
                .map(|&p| {
                    out[p]
                        .as_ref()
                        .expect("parents come first in topological order")
                })
                .collect();
            let g = &mut normals[v];
            let mut values = Array2::<f64>::zeros((rows, d));
            let (mut z, mut x) = (Vec::new(), Vec::with_capacity(c.p));
            for (r, mut row) in values.rows_mut().into_iter().enumerate() {
                let mut config = 0;
                for (k, cv) in codes.iter().enumerate() {
                    config = config * card[k] + cv.get(r);
                }
                x.clear();
                for pv in &parents {
                    x.extend(pv.row(r).iter().copied());
                }
                let (noise, b) = &c.regressions[config];
                let y = row
                    .as_slice_mut()
                    .expect("rows of a standard-layout array are contiguous");
                noise.draw(g, &mut z, y);
                for (i, yi) in y.iter_mut().enumerate() {
                    let bi = &b[i * c.p..(i + 1) * c.p];
                    *yi += bi.iter().zip(&x).map(|(a, b)| a * b).sum::<f64>();
                }
            }
            out[v] = Some(values);
        }
        out
    }

    /// Writes the model as readable RON (one CPT row per line, each Gaussian row per line);
    /// parsing the result gives the same spec.
    pub fn to_ron(&self) -> String {
        spec_to_ron(&self.spec)
    }
}

/// The random streams of one sample (see [`GenerativeModel::sample_with_states`]).
struct SampleStreams {
    rng: ChaCha8Rng,
    normals: Vec<Normals>,
}

/// `A=a, B=b` for configuration `j` of parents `ps` (last fastest).
fn config_label(spec: &ModelSpec, ps: &[usize], mut j: usize) -> String {
    let mut parts = vec![String::new(); ps.len()];
    for (k, &p) in ps.iter().enumerate().rev() {
        let r = spec.nodes[p].states.len();
        parts[k] = format!("{}={}", spec.nodes[p].name, spec.nodes[p].states[j % r]);
        j /= r;
    }
    if parts.is_empty() {
        "no parents".into()
    } else {
        parts.join(", ")
    }
}

fn ron_str(s: &str) -> String {
    ron::to_string(s).unwrap_or_else(|_| format!("{s:?}"))
}

fn ron_f64(x: f64) -> String {
    let s = format!("{x:?}");
    if x.is_finite() {
        s
    } else if x.is_nan() {
        "NaN".into()
    } else if x > 0.0 {
        "inf".into()
    } else {
        "-inf".into()
    }
}

fn ron_vec(xs: &[f64]) -> String {
    let parts: Vec<String> = xs.iter().map(|&x| ron_f64(x)).collect();
    format!("[{}]", parts.join(", "))
}

fn ron_strs(xs: &[String]) -> String {
    let parts: Vec<String> = xs.iter().map(|x| ron_str(x)).collect();
    format!("[{}]", parts.join(", "))
}

fn ron_rows(out: &mut String, key: &str, rows: &[Vec<f64>], indent: &str) {
    out.push_str(&format!("{indent}{key}: [\n"));
    for row in rows {
        out.push_str(&format!("{indent}    {},\n", ron_vec(row)));
    }
    out.push_str(&format!("{indent}],\n"));
}

/// Readable RON for a spec (see [`GenerativeModel::to_ron`]).
pub fn spec_to_ron(spec: &ModelSpec) -> String {
    let mut o = String::from("GenerativeModel(\n");
    o.push_str(&format!("    name: {},\n", ron_str(&spec.name)));
    if let Some(d) = &spec.description {
        o.push_str(&format!("    description: Some({}),\n", ron_str(d)));
    }
    o.push_str("    nodes: [\n");
    for node in &spec.nodes {
        o.push_str("        (\n");
        o.push_str(&format!("            name: {},\n", ron_str(&node.name)));
        if !node.states.is_empty() {
            o.push_str(&format!(
                "            states: {},\n",
                ron_strs(&node.states)
            ));
        }
        if !node.parents.is_empty() {
            o.push_str(&format!(
                "            parents: {},\n",
                ron_strs(&node.parents)
            ));
        }
        if !node.cpt.is_empty() {
            ron_rows(&mut o, "cpt", &node.cpt, "            ");
        }
        if let Some(c) = &node.clg {
            o.push_str(&format!(
                "            clg: Some((dim: {}, regressions: [\n",
                c.dim
            ));
            let ind = "                    ";
            for reg in &c.regressions {
                o.push_str("                (\n");
                o.push_str(&format!("{ind}intercept: {},\n", ron_vec(&reg.intercept)));
                if !reg.coefficients.is_empty() {
                    ron_rows(&mut o, "coefficients", &reg.coefficients, ind);
                }
                if !reg.cov.is_empty() {
                    ron_rows(&mut o, "cov", &reg.cov, ind);
                }
                if !reg.var.is_empty() {
                    o.push_str(&format!("{ind}var: {},\n", ron_vec(&reg.var)));
                }
                o.push_str("                ),\n");
            }
            o.push_str("            ])),\n");
        }
        if let Some(c) = &node.continuous {
            o.push_str(&format!(
                "            continuous: Some((dim: {}, gaussians: [\n",
                c.dim
            ));
            let ind = "                    ";
            for g in &c.gaussians {
                match g {
                    GaussianSpec::Full { mean, cov } => {
                        o.push_str("                Full(\n");
                        o.push_str(&format!("{ind}mean: {},\n", ron_vec(mean)));
                        ron_rows(&mut o, "cov", cov, ind);
                    }
                    GaussianSpec::Diagonal { mean, var } => {
                        o.push_str("                Diagonal(\n");
                        o.push_str(&format!("{ind}mean: {},\n", ron_vec(mean)));
                        o.push_str(&format!("{ind}var: {},\n", ron_vec(var)));
                    }
                    GaussianSpec::LowRank {
                        mean,
                        loadings,
                        noise,
                    } => {
                        o.push_str("                LowRank(\n");
                        o.push_str(&format!("{ind}mean: {},\n", ron_vec(mean)));
                        ron_rows(&mut o, "loadings", loadings, ind);
                        o.push_str(&format!("{ind}noise: {},\n", ron_f64(*noise)));
                    }
                }
                o.push_str("                ),\n");
            }
            o.push_str("            ])),\n");
        }
        o.push_str("        ),\n");
    }
    o.push_str("    ],\n)\n");
    o
}

/// One node of a sampled table.
#[derive(Debug, Clone, PartialEq)]
pub enum SampleBlock {
    /// An observed discrete node: its states and one state index per row.
    Discrete {
        /// Node name (the column name).
        name: String,
        /// State labels.
        states: Vec<String>,
        /// State index per row.
        codes: Vec<usize>,
    },
    /// A continuous node: `rows × dim` values.
    Continuous {
        /// Node name (the column stem).
        name: String,
        /// The emitted vectors, one row per sample.
        values: Array2<f64>,
    },
}

impl SampleBlock {
    /// The node name.
    pub fn name(&self) -> &str {
        match self {
            SampleBlock::Discrete { name, .. } | SampleBlock::Continuous { name, .. } => name,
        }
    }

    /// Column names of this block (`stem.k` for `dim ≥ 2`, else the name).
    pub fn columns(&self) -> Vec<String> {
        match self {
            SampleBlock::Continuous { name, values } if values.ncols() != 1 => {
                (0..values.ncols()).map(|k| format!("{name}.{k}")).collect()
            }
            _ => vec![self.name().to_string()],
        }
    }
}

/// A sampled table: one block per model node, in model order.
#[derive(Debug, Clone, PartialEq)]
pub struct MixedSample {
    rows: usize,
    blocks: Vec<SampleBlock>,
}

/// Default significant digits of numeric CSV cells.
pub const DEFAULT_DIGITS: usize = 6;

/// Formats `x` with `digits` significant digits (1..=17), like C's `%g`: fixed notation for
/// exponents in `-5..digits`, scientific otherwise, trailing zeros removed.
pub fn format_significant(x: f64, digits: usize) -> String {
    let digits = digits.clamp(1, 17);
    if x == 0.0 {
        return "0".into();
    }
    if !x.is_finite() {
        return format!("{x}");
    }
    let sci = format!("{:.*e}", digits - 1, x);
    let (mant, exp) = sci.split_once('e').unwrap_or((&sci, "0"));
    let exp: i32 = exp.parse().unwrap_or(0);
    let trim = |s: &str| -> String {
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s.to_string()
        }
    };
    if exp < -5 || exp >= digits as i32 {
        format!("{}e{exp}", trim(mant))
    } else {
        let decimals = (digits as i32 - 1 - exp).max(0) as usize;
        trim(&format!("{x:.decimals$}"))
    }
}

fn quote(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) || s.trim() != s {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

impl MixedSample {
    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// The blocks, in model order.
    pub fn blocks(&self) -> &[SampleBlock] {
        &self.blocks
    }

    /// A block by node name.
    pub fn block(&self, name: &str) -> Option<&SampleBlock> {
        self.blocks.iter().find(|b| b.name() == name)
    }

    /// The values of a continuous node by name.
    pub fn values(&self, name: &str) -> Option<&Array2<f64>> {
        match self.block(name) {
            Some(SampleBlock::Continuous { values, .. }) => Some(values),
            _ => None,
        }
    }

    /// All column names in order (the CSV header).
    pub fn header(&self) -> Vec<String> {
        self.blocks.iter().flat_map(SampleBlock::columns).collect()
    }

    /// The observed discrete nodes as a data set (continuous nodes left out).
    pub fn discrete(&self) -> Result<Dataset> {
        let mut names = Vec::new();
        let mut states = Vec::new();
        let mut codes = Vec::new();
        for b in &self.blocks {
            if let SampleBlock::Discrete {
                name,
                states: s,
                codes: c,
            } = b
            {
                names.push(name.clone());
                states.push(s.clone());
                codes.push(c.clone());
            }
        }
        Dataset::new(names, states, codes)
    }

    /// Writes the table as CSV, numbers with `digits` significant digits
    /// ([`format_significant`]).
    pub fn write_csv(&self, out: impl Write, digits: usize) -> Result<()> {
        let io = |e: std::io::Error| Error::io("<output>", e);
        let mut w = std::io::BufWriter::with_capacity(1 << 16, out);
        self.write_header(&mut w)?;
        self.write_rows(&mut w, digits)?;
        w.flush().map_err(io)?;
        Ok(())
    }

    /// The CSV header line.
    fn write_header(&self, w: &mut impl Write) -> Result<()> {
        let header: Vec<String> = self.header().iter().map(|s| quote(s)).collect();
        writeln!(w, "{}", header.join(",")).map_err(|e| Error::io("<output>", e))
    }

    /// The CSV rows (no header).
    fn write_rows(&self, w: &mut impl Write, digits: usize) -> Result<()> {
        let io = |e: std::io::Error| Error::io("<output>", e);
        let labels: Vec<Vec<String>> = self
            .blocks
            .iter()
            .map(|b| match b {
                SampleBlock::Discrete { states, .. } => states.iter().map(|s| quote(s)).collect(),
                SampleBlock::Continuous { .. } => Vec::new(),
            })
            .collect();
        let mut line = String::new();
        for r in 0..self.rows {
            line.clear();
            let mut first = true;
            for (b, lab) in self.blocks.iter().zip(&labels) {
                match b {
                    SampleBlock::Discrete { codes, .. } => {
                        if !first {
                            line.push(',');
                        }
                        first = false;
                        line.push_str(&lab[codes[r]]);
                    }
                    SampleBlock::Continuous { values, .. } => {
                        for &x in values.row(r) {
                            if !first {
                                line.push(',');
                            }
                            first = false;
                            line.push_str(&format_significant(x, digits));
                        }
                    }
                }
            }
            line.push('\n');
            w.write_all(line.as_bytes()).map_err(io)?;
        }
        Ok(())
    }

    /// Writes the CSV to `path` atomically.
    pub fn write_csv_file(&self, path: impl AsRef<Path>, digits: usize) -> Result<()> {
        crate::io_util::write_atomic(path.as_ref(), |f| self.write_csv(f, digits))
    }

    /// The CSV as a string.
    pub fn to_csv_string(&self, digits: usize) -> Result<String> {
        let mut buf = Vec::new();
        self.write_csv(&mut buf, digits)?;
        String::from_utf8(buf).map_err(|e| Error::internal(e.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn significant_digits_like_printf_g() {
        assert_eq!(format_significant(0.0, 6), "0");
        assert_eq!(format_significant(1.0, 6), "1");
        assert_eq!(format_significant(-1.234_567_89, 6), "-1.23457");
        assert_eq!(format_significant(123_456.7, 6), "123457");
        assert_eq!(format_significant(1_234_567.0, 6), "1.23457e6");
        assert_eq!(format_significant(0.000_123_456_7, 4), "0.0001235");
        assert_eq!(format_significant(1.5e-9, 4), "1.5e-9");
        assert_eq!(format_significant(9.999_96, 5), "10");
        assert_eq!(format_significant(0.1, 6), "0.1");
        for &x in &[3.25159, -2.5e-7, 7.0e12, 0.012345] {
            let y: f64 = format_significant(x, 6).parse().unwrap();
            assert!((x - y).abs() <= 5e-6 * x.abs(), "{x} {y}");
        }
    }

    #[test]
    fn cholesky_of_known_matrix() {
        // [[4, 2], [2, 3]] = L Lᵀ with L = [[2, 0], [1, √2]].
        let l = cholesky(&[vec![4.0, 2.0], vec![2.0, 3.0]]).unwrap();
        assert_eq!(l[0], 2.0);
        assert_eq!(l[2], 1.0);
        assert!((l[3] - 2f64.sqrt()).abs() < 1e-15);
        assert_eq!(cholesky(&[vec![1.0, 2.0], vec![2.0, 1.0]]), Err(1));
    }

    #[test]
    fn normals_have_unit_moments() {
        let mut g = Normals::new(5, 1);
        let n = 200_000;
        let xs: Vec<f64> = (0..n).map(|_| g.next()).collect();
        let m = xs.iter().sum::<f64>() / n as f64;
        let v = xs.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / n as f64;
        let k4 = xs.iter().map(|x| (x - m).powi(4)).sum::<f64>() / n as f64;
        assert!(m.abs() < 4.0 / (n as f64).sqrt(), "{m}");
        assert!((v - 1.0).abs() < 4.0 * (2.0 / n as f64).sqrt(), "{v}");
        assert!((k4 - 3.0).abs() < 0.1, "{k4}");
    }
}
