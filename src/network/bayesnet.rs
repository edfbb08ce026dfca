//! `BayesNet`: discrete variables with named states, a DAG and one CPT per variable.
//!
//! CPT layout: a CPT lists its parents in its own order (the order a BIF file gives, kept so
//! that write-then-read is the identity). Parent configurations are numbered row-major: the
//! *last* parent varies fastest, as when reading `(a, b)` tuples in lexicographic order.
//! `values[config * r + state]` is `P(X = state | parents = config)`.

use crate::network::dag::Dag;
use crate::{Error, Result};

/// A discrete variable.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    /// Name (unique in a network).
    pub name: String,
    /// State names in declared order (unique within the variable).
    pub states: Vec<String>,
    /// `property` lines attached to the variable in BIF, kept verbatim.
    pub properties: Vec<String>,
}

impl Variable {
    /// A variable without properties.
    pub fn new(name: impl Into<String>, states: Vec<String>) -> Self {
        Variable {
            name: name.into(),
            states,
            properties: Vec::new(),
        }
    }

    /// Number of states.
    pub fn cardinality(&self) -> usize {
        self.states.len()
    }

    /// Index of a state by name.
    pub fn state_index(&self, state: &str) -> Option<usize> {
        self.states.iter().position(|s| s == state)
    }
}

/// A conditional probability table `P(X | parents)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Cpt {
    /// Parents in table order (see the module docs for the layout).
    pub parents: Vec<usize>,
    /// `values[config * r + state]`.
    pub values: Vec<f64>,
}

impl Cpt {
    /// Number of parent configurations implied by `values` and `r` states.
    pub fn configs(&self, r: usize) -> usize {
        self.values.len().checked_div(r).unwrap_or(0)
    }

    /// The distribution of the child for one parent configuration.
    pub fn row(&self, config: usize, r: usize) -> &[f64] {
        &self.values[config * r..(config + 1) * r]
    }
}

/// A discrete Bayesian network.
#[derive(Debug, Clone, PartialEq)]
pub struct BayesNet {
    /// Network name (`network NAME { }` in BIF).
    pub name: String,
    /// `property` lines of the network block, verbatim.
    pub properties: Vec<String>,
    /// The variables, indexed like the DAG's nodes.
    pub variables: Vec<Variable>,
    /// The structure; `dag.parents(v)` equals the sorted `cpts[v].parents`.
    pub dag: Dag,
    /// One CPT per variable.
    pub cpts: Vec<Cpt>,
}

/// Tolerance for CPT rows summing to one.
pub const ROW_SUM_TOLERANCE: f64 = 1e-6;

/// Reading data against a network maps the labels to its declared states.
impl crate::data::DeclaredStates for BayesNet {
    fn source_name(&self) -> &str {
        &self.name
    }
    fn declared_states(&self, name: &str) -> Option<&[String]> {
        self.index_of(name)
            .map(|v| self.variables[v].states.as_slice())
    }
}

impl BayesNet {
    /// Builds and validates a network: states unique and non-empty, CPT sizes matching,
    /// every entry in [0, 1], rows summing to 1 within [`ROW_SUM_TOLERANCE`], acyclic.
    pub fn new(name: impl Into<String>, variables: Vec<Variable>, cpts: Vec<Cpt>) -> Result<Self> {
        let n = variables.len();
        if cpts.len() != n {
            return Err(Error::inconsistent(format!(
                "{} variables but {} probability tables",
                n,
                cpts.len()
            )));
        }
        let names: Vec<String> = variables.iter().map(|v| v.name.clone()).collect();
        let mut dag = Dag::new(n);
        for (v, cpt) in cpts.iter().enumerate() {
            for &p in &cpt.parents {
                if p >= n {
                    return Err(Error::inconsistent(format!(
                        "variable '{}' has a parent index {p} out of range",
                        names[v]
                    )));
                }
                dag.try_add_edge(p, v).map_err(|e| e.named(&names))?;
            }
        }
        let net = BayesNet {
            name: name.into(),
            properties: Vec::new(),
            variables,
            dag,
            cpts,
        };
        net.validate()?;
        Ok(net)
    }

    /// Checks the invariants listed in [`BayesNet::new`].
    pub fn validate(&self) -> Result<()> {
        let mut seen = std::collections::HashSet::new();
        for v in &self.variables {
            if !seen.insert(v.name.as_str()) {
                return Err(Error::inconsistent(format!(
                    "duplicate variable '{}'",
                    v.name
                )));
            }
            if v.states.is_empty() {
                return Err(Error::inconsistent(format!(
                    "variable '{}' has no states",
                    v.name
                )));
            }
            let mut st = std::collections::HashSet::new();
            for s in &v.states {
                if !st.insert(s.as_str()) {
                    return Err(Error::inconsistent(format!(
                        "variable '{}' declares state '{}' twice",
                        v.name, s
                    )));
                }
            }
        }
        for (v, cpt) in self.cpts.iter().enumerate() {
            let var = &self.variables[v];
            let r = var.cardinality();
            let q: usize = cpt
                .parents
                .iter()
                .map(|&p| self.variables[p].cardinality())
                .product();
            if cpt.values.len() != q * r {
                return Err(Error::inconsistent(format!(
                    "probability table of '{}' has {} entries, expected {} ({} parent configurations x {} states)",
                    var.name,
                    cpt.values.len(),
                    q * r,
                    q,
                    r
                )));
            }
            for j in 0..q {
                let row = cpt.row(j, r);
                let bad = row
                    .iter()
                    .any(|p| !p.is_finite() || *p < 0.0 || *p > 1.0 + 1e-12);
                let sum: f64 = row.iter().sum();
                if bad || (sum - 1.0).abs() > ROW_SUM_TOLERANCE {
                    return Err(Error::inconsistent(format!(
                        "probabilities of '{}' given ({}) sum to {} (must be 1 within {})",
                        var.name,
                        self.config_label(v, j),
                        sum,
                        ROW_SUM_TOLERANCE
                    )));
                }
            }
        }
        Ok(())
    }

    /// Number of variables.
    pub fn n(&self) -> usize {
        self.variables.len()
    }

    /// Variable names in index order.
    pub fn names(&self) -> Vec<String> {
        self.variables.iter().map(|v| v.name.clone()).collect()
    }

    /// Index of a variable by name.
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.variables.iter().position(|v| v.name == name)
    }

    /// Index of a variable by name, or an `Unknown` error.
    pub fn require(&self, name: &str) -> Result<usize> {
        self.index_of(name).ok_or_else(|| Error::Unknown {
            kind: "variable",
            name: name.to_string(),
            hint: None,
        })
    }

    /// Cardinalities in index order.
    pub fn cardinalities(&self) -> Vec<usize> {
        self.variables.iter().map(Variable::cardinality).collect()
    }

    /// The parent states of configuration `config` of variable `v`'s CPT (last parent fastest).
    pub fn config_states(&self, v: usize, mut config: usize) -> Vec<usize> {
        let parents = &self.cpts[v].parents;
        let mut out = vec![0; parents.len()];
        for (k, &p) in parents.iter().enumerate().rev() {
            let r = self.variables[p].cardinality();
            out[k] = config % r;
            config /= r;
        }
        out
    }

    /// The configuration index of parent states (in the CPT's parent order).
    pub fn config_index(&self, v: usize, states: &[usize]) -> usize {
        let parents = &self.cpts[v].parents;
        let mut idx = 0;
        for (k, &p) in parents.iter().enumerate() {
            idx = idx * self.variables[p].cardinality() + states[k];
        }
        idx
    }

    /// A readable label of a parent configuration, e.g. `smoke=yes, asia=no`.
    pub fn config_label(&self, v: usize, config: usize) -> String {
        let states = self.config_states(v, config);
        let parts: Vec<String> = self.cpts[v]
            .parents
            .iter()
            .zip(states)
            .map(|(&p, s)| {
                let var = &self.variables[p];
                format!("{}={}", var.name, var.states[s])
            })
            .collect();
        parts.join(", ")
    }

    /// Free parameters: Σ (r_i − 1) q_i.
    pub fn free_parameters(&self) -> usize {
        (0..self.n())
            .map(|v| {
                let r = self.variables[v].cardinality();
                (r - 1) * self.cpts[v].configs(r)
            })
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two_nodes() -> BayesNet {
        BayesNet::new(
            "t",
            vec![
                Variable::new("A", vec!["a0".into(), "a1".into()]),
                Variable::new("B", vec!["b0".into(), "b1".into(), "b2".into()]),
            ],
            vec![
                Cpt {
                    parents: vec![],
                    values: vec![0.3, 0.7],
                },
                Cpt {
                    parents: vec![0],
                    values: vec![0.1, 0.2, 0.7, 0.5, 0.25, 0.25],
                },
            ],
        )
        .unwrap()
    }

    #[test]
    fn builds_and_counts_parameters() {
        let n = two_nodes();
        assert_eq!(n.free_parameters(), 1 + 2 * 2);
        assert!(n.dag.has_edge(0, 1));
        assert_eq!(n.config_label(1, 1), "A=a1");
    }

    #[test]
    fn row_not_summing_to_one_names_variable_and_configuration() {
        let mut n = two_nodes();
        n.cpts[1].values[4] = 0.3;
        let msg = n.validate().unwrap_err().to_string();
        assert!(msg.contains("'B'") && msg.contains("A=a1"), "{msg}");
    }

    #[test]
    fn config_index_round_trips() {
        let n = BayesNet::new(
            "t",
            vec![
                Variable::new("A", vec!["0".into(), "1".into()]),
                Variable::new("B", vec!["0".into(), "1".into(), "2".into()]),
                Variable::new("C", vec!["0".into(), "1".into()]),
            ],
            vec![
                Cpt {
                    parents: vec![],
                    values: vec![0.5, 0.5],
                },
                Cpt {
                    parents: vec![],
                    values: vec![0.2, 0.3, 0.5],
                },
                Cpt {
                    parents: vec![1, 0],
                    values: [0.5; 12].to_vec(),
                },
            ],
        )
        .unwrap();
        for c in 0..6 {
            let s = n.config_states(2, c);
            assert_eq!(n.config_index(2, &s), c);
        }
        assert_eq!(n.config_states(2, 3), vec![1, 1]);
    }
}
