//! `ClgNet`: a mixed Bayesian network of discrete and Gaussian nodes (ARCHITECTURE.md,
//! "File formats"; issue 26). BIF cannot hold Gaussian nodes, so this is bnlab's file
//! format for fitted mixed networks: the RON of [`ClgNet`], read by [`ClgNet::from_ron`]
//! and checked by [`ClgNet::validate`].
//!
//! # Local models
//!
//! - A **discrete** node with only discrete parents holds a CPT ([`LocalModel::Table`]),
//!   laid out as [`crate::network::bayesnet::Cpt`]: `values[config * r + state]`, the
//!   configuration numbered over `discrete_parents` in their listed order, last fastest.
//! - A **Gaussian** node of `dims` dimensions with discrete parents `D` and continuous
//!   parents `X` (`P` columns in all: the dimensions of the continuous parents in their
//!   listed order) holds one regression per configuration of `D` ([`LocalModel::Gaussian`]):
//!   `Y | D = c, X = x ~ N(a_c + B_c x, Σ_c)` with `a_c` of `dims` entries, `B_c` a
//!   `dims × P` matrix (row-major: `coefficients[i * P + j]`) and `Σ_c` a `dims × dims`
//!   symmetric positive-definite matrix (row-major). This is Lauritzen's (1992) conditional
//!   linear Gaussian model.
//! - A **discrete** node with continuous parents (allowed by the conditional Gaussian score
//!   of Andrews, Ramsey & Cooper 2018) holds that score's model ([`LocalModel::Mixture`]):
//!   per configuration `c` of its discrete parents and state `x`, the probability
//!   `P(x | c)` and a Gaussian `N(μ_cx, Σ_cx)` of the continuous parents' `P` columns, so
//!   that `P(x | c, z) ∝ P(x | c) N(z; μ_cx, Σ_cx)`. Entry `c * r + x` of each list.
//!
//! ```ron
//! ClgNet(
//!     name: "tiny",
//!     nodes: [
//!         (name: "T", kind: Discrete(states: ["a", "b"]), model: Table(values: [0.4, 0.6])),
//!         (name: "Y", kind: Gaussian(dims: 1), discrete_parents: ["T"],
//!          model: Gaussian(regressions: [
//!              (intercept: [0.0], coefficients: [], covariance: [1.0], rows: 40),
//!              (intercept: [2.0], coefficients: [], covariance: [0.5], rows: 60),
//!          ])),
//!     ],
//! )
//! ```
//!
//! Parents are named; [`ClgNet::validate`] resolves them, checks every size, probability
//! and covariance, and refuses cycles. Nodes keep their file order.

use serde::{Deserialize, Serialize};

use crate::network::dag::Dag;
use crate::{Error, Result};

/// Tolerance for probability rows summing to one.
pub const ROW_SUM_TOLERANCE: f64 = 1e-6;

/// What a node holds: states, or the dimensions of a Gaussian vector.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum ClgKind {
    /// A discrete node with these states.
    Discrete {
        /// State names (unique, at least one).
        states: Vec<String>,
    },
    /// A Gaussian node of `dims ≥ 1` dimensions.
    Gaussian {
        /// The dimensions of the node's vector.
        dims: usize,
    },
}

/// One linear Gaussian regression `N(intercept + coefficients · x, covariance)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Regression {
    /// `dims` intercepts.
    pub intercept: Vec<f64>,
    /// `dims × P` coefficients, row-major (`P` = columns of the continuous parents).
    pub coefficients: Vec<f64>,
    /// `dims × dims` covariance, row-major, symmetric positive definite.
    pub covariance: Vec<f64>,
    /// Training rows the regression was fitted on (0: a configuration the data never
    /// showed, which holds the regression pooled over every row).
    #[serde(default)]
    pub rows: usize,
}

/// A multivariate Gaussian `N(mean, covariance)` over a node's continuous parents.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParentGaussian {
    /// `P` means.
    pub mean: Vec<f64>,
    /// `P × P` covariance, row-major, symmetric positive definite.
    pub covariance: Vec<f64>,
}

/// A node's local model (see the module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum LocalModel {
    /// A discrete node without continuous parents: `values[config * r + state]`.
    Table {
        /// The CPT.
        values: Vec<f64>,
    },
    /// A discrete node with continuous parents: `P(x | c)` and `N(z | c, x)`, entry
    /// `c * r + x` of both lists.
    Mixture {
        /// `P(x | c)`, each configuration's row summing to one.
        probabilities: Vec<f64>,
        /// The continuous parents' Gaussian given the configuration and the state.
        gaussians: Vec<ParentGaussian>,
    },
    /// A Gaussian node: one regression per configuration of its discrete parents.
    Gaussian {
        /// The regressions, in configuration order.
        regressions: Vec<Regression>,
    },
}

/// One node of a [`ClgNet`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClgNode {
    /// The node name (unique).
    pub name: String,
    /// Discrete states or Gaussian dimensions.
    pub kind: ClgKind,
    /// Discrete parents, in configuration order (the last varies fastest).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub discrete_parents: Vec<String>,
    /// Continuous (Gaussian) parents, in column order.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub continuous_parents: Vec<String>,
    /// The local model.
    pub model: LocalModel,
}

/// A mixed network as written in RON; [`ClgNet::validate`] checks it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename = "ClgNet")]
pub struct ClgNet {
    /// The network name.
    pub name: String,
    /// The nodes.
    pub nodes: Vec<ClgNode>,
}

/// A validated [`ClgNet`] with its parents resolved to indices.
#[derive(Debug, Clone, PartialEq)]
pub struct ClgNetwork {
    net: ClgNet,
    discrete_parents: Vec<Vec<usize>>,
    continuous_parents: Vec<Vec<usize>>,
    dag: Dag,
}

impl ClgKind {
    /// Number of states (discrete) or `None` (Gaussian).
    pub fn cardinality(&self) -> Option<usize> {
        match self {
            ClgKind::Discrete { states } => Some(states.len()),
            ClgKind::Gaussian { .. } => None,
        }
    }

    /// Dimensions (Gaussian) or `None` (discrete).
    pub fn dims(&self) -> Option<usize> {
        match self {
            ClgKind::Discrete { .. } => None,
            ClgKind::Gaussian { dims } => Some(*dims),
        }
    }
}

fn bad(net: &str, node: &str, what: String) -> Error {
    Error::inconsistent(format!("network '{net}', node '{node}': {what}"))
}

/// Whether `m` (`k × k`, row-major) is symmetric and positive definite (a Cholesky
/// factorisation succeeds with positive pivots).
pub fn is_spd(m: &[f64], k: usize) -> bool {
    if m.len() != k * k || m.iter().any(|x| !x.is_finite()) {
        return false;
    }
    for i in 0..k {
        for j in 0..i {
            let (a, b) = (m[i * k + j], m[j * k + i]);
            if (a - b).abs() > 1e-9 * (1.0 + a.abs().max(b.abs())) {
                return false;
            }
        }
    }
    crate::network::clg::cholesky(m, k).is_some()
}

/// The lower Cholesky factor `L` (row-major, `L Lᵀ = m`) of a `k × k` matrix, or `None`
/// when a pivot is not positive.
pub fn cholesky(m: &[f64], k: usize) -> Option<Vec<f64>> {
    let mut l = vec![0.0; k * k];
    for i in 0..k {
        for j in 0..=i {
            let mut s = m[i * k + j];
            for t in 0..j {
                s -= l[i * k + t] * l[j * k + t];
            }
            if i == j {
                if s <= 0.0 || !s.is_finite() {
                    return None;
                }
                l[i * k + i] = s.sqrt();
            } else {
                l[i * k + j] = s / l[j * k + j];
            }
        }
    }
    Some(l)
}

impl ClgNet {
    /// Parses the RON of a mixed network; `file` labels errors (line and column).
    pub fn from_ron(file: &str, text: &str) -> Result<ClgNetwork> {
        let net: ClgNet = crate::io_util::parse_ron(file, text)?;
        net.validate()
            .map_err(|e| e.map_message(|m| format!("{file}: {m}")))
    }

    /// Reads a mixed network file.
    pub fn read(path: impl AsRef<std::path::Path>) -> Result<ClgNetwork> {
        let path = path.as_ref();
        let text = crate::io_util::read_text(path)?;
        Self::from_ron(&path.display().to_string(), &text)
    }

    /// Checks the network: unique names, known parents of the right kinds, table and
    /// regression sizes, probabilities in [0, 1] with rows summing to one, symmetric
    /// positive-definite covariances, finite numbers, and no cycle.
    pub fn validate(self) -> Result<ClgNetwork> {
        let name = &self.name;
        let n = self.nodes.len();
        let index = |node: &str, p: &str| -> Result<usize> {
            self.nodes
                .iter()
                .position(|x| x.name == p)
                .ok_or_else(|| bad(name, node, format!("unknown parent '{p}'")))
        };
        for (i, v) in self.nodes.iter().enumerate() {
            if self.nodes[..i].iter().any(|u| u.name == v.name) {
                return Err(bad(name, &v.name, "the name is used twice".into()));
            }
        }
        let mut dps = Vec::with_capacity(n);
        let mut cps = Vec::with_capacity(n);
        for v in &self.nodes {
            let d: Vec<usize> = v
                .discrete_parents
                .iter()
                .map(|p| index(&v.name, p))
                .collect::<Result<_>>()?;
            let c: Vec<usize> = v
                .continuous_parents
                .iter()
                .map(|p| index(&v.name, p))
                .collect::<Result<_>>()?;
            for &p in &d {
                if self.nodes[p].kind.cardinality().is_none() {
                    return Err(bad(
                        name,
                        &v.name,
                        format!("discrete parent '{}' is Gaussian", self.nodes[p].name),
                    ));
                }
            }
            for &p in &c {
                if self.nodes[p].kind.dims().is_none() {
                    return Err(bad(
                        name,
                        &v.name,
                        format!("continuous parent '{}' is discrete", self.nodes[p].name),
                    ));
                }
            }
            let all: Vec<usize> = d.iter().chain(&c).copied().collect();
            for (k, p) in all.iter().enumerate() {
                if all[..k].contains(p) {
                    return Err(bad(
                        name,
                        &v.name,
                        format!("parent '{}' is listed twice", self.nodes[*p].name),
                    ));
                }
            }
            dps.push(d);
            cps.push(c);
        }
        let mut dag = Dag::new(n);
        for v in 0..n {
            let mut ps: Vec<usize> = dps[v].iter().chain(&cps[v]).copied().collect();
            ps.sort_unstable();
            dag.try_set_parents(v, &ps).map_err(|e| {
                bad(
                    name,
                    &self.nodes[v].name,
                    format!("{e} (a network must be acyclic)"),
                )
            })?;
        }
        let net = ClgNetwork {
            discrete_parents: dps,
            continuous_parents: cps,
            dag,
            net: self,
        };
        for v in 0..n {
            net.check_model(v)?;
        }
        Ok(net)
    }
}

impl ClgNetwork {
    /// The network as written.
    pub fn net(&self) -> &ClgNet {
        &self.net
    }

    /// The network's name.
    pub fn name(&self) -> &str {
        &self.net.name
    }

    /// Number of nodes.
    pub fn n(&self) -> usize {
        self.net.nodes.len()
    }

    /// Node `v`.
    pub fn node(&self, v: usize) -> &ClgNode {
        &self.net.nodes[v]
    }

    /// Node names, in order.
    pub fn names(&self) -> Vec<String> {
        self.net.nodes.iter().map(|v| v.name.clone()).collect()
    }

    /// The index of a node.
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.net.nodes.iter().position(|v| v.name == name)
    }

    /// The index of a node, or an error naming it.
    pub fn require(&self, name: &str) -> Result<usize> {
        self.index_of(name).ok_or_else(|| Error::Unknown {
            kind: "node",
            name: name.to_string(),
            hint: Some(format!("the network has {}", self.names().join(", "))),
        })
    }

    /// The structure (all arcs, sorted parent lists).
    pub fn dag(&self) -> &Dag {
        &self.dag
    }

    /// Discrete parents of `v`, in configuration order.
    pub fn discrete_parents(&self, v: usize) -> &[usize] {
        &self.discrete_parents[v]
    }

    /// Continuous parents of `v`, in column order.
    pub fn continuous_parents(&self, v: usize) -> &[usize] {
        &self.continuous_parents[v]
    }

    /// Whether `v` is Gaussian.
    pub fn is_gaussian(&self, v: usize) -> bool {
        self.net.nodes[v].kind.dims().is_some()
    }

    /// States of a discrete node (empty for a Gaussian one).
    pub fn states(&self, v: usize) -> &[String] {
        match &self.net.nodes[v].kind {
            ClgKind::Discrete { states } => states,
            ClgKind::Gaussian { .. } => &[],
        }
    }

    /// Number of states of a discrete node (`None` for a Gaussian one).
    pub fn cardinality(&self, v: usize) -> Option<usize> {
        self.net.nodes[v].kind.cardinality()
    }

    /// Dimensions of a Gaussian node (`None` for a discrete one).
    pub fn dims(&self, v: usize) -> Option<usize> {
        self.net.nodes[v].kind.dims()
    }

    /// Configurations of `v`'s discrete parents (product of their cardinalities).
    pub fn configs(&self, v: usize) -> usize {
        self.discrete_parents[v]
            .iter()
            .map(|&p| self.cardinality(p).unwrap_or(1))
            .product()
    }

    /// Columns of `v`'s continuous parents (sum of their dimensions).
    pub fn parent_columns(&self, v: usize) -> usize {
        self.continuous_parents[v]
            .iter()
            .map(|&p| self.dims(p).unwrap_or(0))
            .sum()
    }

    /// The configuration index of `v`'s discrete parents in the given states (one per
    /// discrete parent, in their order).
    pub fn config_index(&self, v: usize, states: &[usize]) -> usize {
        let mut c = 0;
        for (&p, &s) in self.discrete_parents[v].iter().zip(states) {
            c = c * self.cardinality(p).unwrap_or(1) + s;
        }
        c
    }

    /// Arcs from a Gaussian node into a discrete one, as `(parent, child)` names.
    pub fn continuous_to_discrete_arcs(&self) -> Vec<(String, String)> {
        let mut out = Vec::new();
        for v in 0..self.n() {
            if !self.is_gaussian(v) {
                for &p in &self.continuous_parents[v] {
                    out.push((
                        self.net.nodes[p].name.clone(),
                        self.net.nodes[v].name.clone(),
                    ));
                }
            }
        }
        out
    }

    /// The network as pretty RON (the file format of the module docs).
    pub fn to_ron(&self) -> Result<String> {
        let cfg = ron::ser::PrettyConfig::new()
            .depth_limit(4)
            .indentor("    ".to_string())
            .struct_names(true);
        ron::ser::to_string_pretty(&self.net, cfg)
            .map(|t| t + "\n")
            .map_err(|e| Error::internal(format!("RON: {e}")))
    }

    #[expect(
        clippy::too_many_lines,
        reason = "not split yet (issue 31 §8): one check after another of a node's CLG model, each naming the node"
    )]
    fn check_model(&self, v: usize) -> Result<()> {
        let node = &self.net.nodes[v];
        let fail = |what: String| bad(&self.net.name, &node.name, what);
        let q = self.configs(v);
        let p = self.parent_columns(v);
        let finite = |xs: &[f64], what: &str| -> Result<()> {
            match xs.iter().position(|x| !x.is_finite()) {
                Some(i) => Err(fail(format!("{what} entry {i} is not a finite number"))),
                None => Ok(()),
            }
        };
        let rows_sum_to_one = |xs: &[f64], r: usize| -> Result<()> {
            finite(xs, "probability")?;
            for (c, row) in xs.chunks(r).enumerate() {
                if let Some(x) = row.iter().find(|x| !(0.0..=1.0).contains(*x)) {
                    return Err(fail(format!(
                        "configuration {c}: probability {x} outside [0, 1]"
                    )));
                }
                let s: f64 = row.iter().sum();
                if (s - 1.0).abs() > ROW_SUM_TOLERANCE {
                    return Err(fail(format!(
                        "configuration {c}: probabilities sum to {s}, not 1"
                    )));
                }
            }
            Ok(())
        };
        match (&node.kind, &node.model) {
            (ClgKind::Discrete { states }, model) => {
                let r = states.len();
                if r == 0 {
                    return Err(fail("a discrete node needs at least one state".into()));
                }
                for (i, s) in states.iter().enumerate() {
                    if s.is_empty() || states[..i].contains(s) {
                        return Err(fail(format!("state '{s}' is empty or listed twice")));
                    }
                }
                match model {
                    LocalModel::Table { values } => {
                        if p > 0 {
                            return Err(fail(
                                "a node with continuous parents needs a Mixture model".into(),
                            ));
                        }
                        if values.len() != q * r {
                            return Err(fail(format!(
                                "the table has {} entries, expected {q} configurations × {r} states",
                                values.len()
                            )));
                        }
                        rows_sum_to_one(values, r)
                    }
                    LocalModel::Mixture {
                        probabilities,
                        gaussians,
                    } => {
                        if p == 0 {
                            return Err(fail(
                                "a Mixture model needs continuous parents (use Table)".into(),
                            ));
                        }
                        if probabilities.len() != q * r || gaussians.len() != q * r {
                            return Err(fail(format!(
                                "a Mixture needs {} probabilities and Gaussians ({q} configurations × {r} states)",
                                q * r
                            )));
                        }
                        rows_sum_to_one(probabilities, r)?;
                        for (i, g) in gaussians.iter().enumerate() {
                            if g.mean.len() != p || !is_spd(&g.covariance, p) {
                                return Err(fail(format!(
                                    "Gaussian {i}: needs {p} means and a {p}×{p} symmetric positive-definite covariance"
                                )));
                            }
                            finite(&g.mean, "mean")?;
                        }
                        Ok(())
                    }
                    LocalModel::Gaussian { .. } => {
                        Err(fail("a discrete node cannot hold regressions".into()))
                    }
                }
            }
            (ClgKind::Gaussian { dims }, LocalModel::Gaussian { regressions }) => {
                let d = *dims;
                if d == 0 {
                    return Err(fail("a Gaussian node needs at least one dimension".into()));
                }
                if regressions.len() != q {
                    return Err(fail(format!(
                        "{} regressions, expected one per configuration ({q})",
                        regressions.len()
                    )));
                }
                for (c, reg) in regressions.iter().enumerate() {
                    if reg.intercept.len() != d || reg.coefficients.len() != d * p {
                        return Err(fail(format!(
                            "regression {c}: needs {d} intercepts and {d}×{p} coefficients"
                        )));
                    }
                    finite(&reg.intercept, "intercept")?;
                    finite(&reg.coefficients, "coefficient")?;
                    if !is_spd(&reg.covariance, d) {
                        return Err(fail(format!(
                            "regression {c}: the covariance is not a {d}×{d} symmetric positive-definite matrix"
                        )));
                    }
                }
                Ok(())
            }
            (ClgKind::Gaussian { .. }, _) => {
                Err(fail("a Gaussian node needs a Gaussian model".into()))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TINY: &str = r#"ClgNet(
        name: "tiny",
        nodes: [
            (name: "T", kind: Discrete(states: ["a", "b"]), model: Table(values: [0.4, 0.6])),
            (name: "Y", kind: Gaussian(dims: 1), discrete_parents: ["T"],
             model: Gaussian(regressions: [
                 (intercept: [0.0], coefficients: [], covariance: [1.0], rows: 40),
                 (intercept: [2.0], coefficients: [], covariance: [0.5], rows: 60),
             ])),
            (name: "Z", kind: Gaussian(dims: 2), continuous_parents: ["Y"],
             model: Gaussian(regressions: [
                 (intercept: [1.0, -1.0], coefficients: [0.5, 2.0],
                  covariance: [1.0, 0.2, 0.2, 1.0]),
             ])),
        ],
    )"#;

    #[test]
    fn parses_validates_and_round_trips() {
        let net = ClgNet::from_ron("t.ron", TINY).unwrap();
        assert_eq!(net.n(), 3);
        assert_eq!(net.discrete_parents(1), [0]);
        assert_eq!(net.continuous_parents(2), [1]);
        assert_eq!(net.dag().parents(2), [1]);
        assert_eq!((net.configs(1), net.parent_columns(2)), (2, 1));
        let again = ClgNet::from_ron("t.ron", &net.to_ron().unwrap()).unwrap();
        assert_eq!(again, net);
    }

    #[test]
    fn bad_networks_name_the_node_and_the_problem() {
        let cases = [
            (
                "covariance: [0.5]",
                "covariance: [-0.5]",
                "positive-definite",
            ),
            ("[0.4, 0.6]", "[0.4, 0.7]", "sum to"),
            (
                "continuous_parents: [\"Y\"]",
                "continuous_parents: [\"Q\"]",
                "unknown parent 'Q'",
            ),
            (
                "discrete_parents: [\"T\"]",
                "discrete_parents: [\"T\"], continuous_parents: [\"Z\"]",
                "acyclic",
            ),
            (
                "coefficients: [0.5, 2.0]",
                "coefficients: [0.5]",
                "coefficients",
            ),
            ("states: [\"a\", \"b\"]", "states: [\"a\", \"a\"]", "twice"),
        ];
        for (from, to, msg) in cases {
            let text = TINY.replacen(from, to, 1);
            assert_ne!(text, TINY, "{from}");
            let err = ClgNet::from_ron("t.ron", &text).unwrap_err().to_string();
            assert!(err.contains(msg) && err.contains("t.ron"), "{from} → {err}");
        }
        let err = ClgNet::from_ron("t.ron", "ClgNet(name: \"x\", nodes: [(name: 1)])")
            .unwrap_err()
            .to_string();
        assert!(err.starts_with("t.ron:1:"), "{err}");
    }

    #[test]
    fn cholesky_factors_and_refuses() {
        let m = [4.0, 2.0, 2.0, 3.0];
        let l = cholesky(&m, 2).unwrap();
        assert_eq!(l[0], 2.0);
        assert!((l[2] - 1.0).abs() < 1e-15 && (l[3] - 2f64.sqrt()).abs() < 1e-15);
        assert!(cholesky(&[1.0, 2.0, 2.0, 1.0], 2).is_none());
        assert!(!is_spd(&[1.0, 0.5, 0.0, 1.0], 2));
    }
}
