//! The fitted network as a session stores it in its results (issue 32 §3), so that
//! `bnlab predict` and `bnlab export` need neither the training file nor a refit.
//!
//! A [`StoredNetwork`] holds the network (CPTs by node name, or the mixed network's
//! [`ClgNet`]) and a fingerprint of what it was fitted from: the data file's hash, the
//! settings the training rows and parameters depend on, and the DAG
//! (`compute::network_fingerprint`). A reader uses it only when the fingerprint of the
//! session as it is now matches; otherwise it refits. RON keeps every `f64` exactly, so the
//! stored network equals the refitted one bit for bit.

use serde::{Deserialize, Serialize};

use crate::infer::clg_fit::ClgFitted;
use crate::infer::fit::Fitted;
use crate::infer::model::FittedNet;
use crate::network::bayesnet::{BayesNet, Cpt, Variable};
use crate::network::clg::ClgNet;
use crate::{Error, Result};

/// A fitted network and the fingerprint of what it was fitted from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StoredNetwork {
    /// SHA-256 (hex) of the data hash, the settings and the DAG it was fitted from.
    pub fingerprint: String,
    /// The network.
    pub net: StoredNet,
}

/// A stored network of either kind.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum StoredNet {
    /// Every node discrete: one CPT per node, in the prepared nodes' order.
    Discrete(Vec<StoredCpt>),
    /// Some node Gaussian: the mixed network as its file format writes it.
    Mixed(ClgNet),
}

/// One node's CPT by names: `values[config * states + state]`, the last parent varying
/// fastest ([`crate::network::bayesnet`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StoredCpt {
    /// The node.
    pub name: String,
    /// Its states.
    pub states: Vec<String>,
    /// Its parents in table order.
    pub parents: Vec<String>,
    /// The table.
    pub values: Vec<f64>,
}

impl StoredNetwork {
    /// The network of `fitted` with `fingerprint`.
    pub fn new(fitted: &FittedNet, fingerprint: String) -> StoredNetwork {
        let net = match fitted {
            FittedNet::Discrete(f) => StoredNet::Discrete(
                f.net
                    .variables
                    .iter()
                    .zip(&f.net.cpts)
                    .map(|(v, c)| StoredCpt {
                        name: v.name.clone(),
                        states: v.states.clone(),
                        parents: c
                            .parents
                            .iter()
                            .map(|&p| f.net.variables[p].name.clone())
                            .collect(),
                        values: c.values.clone(),
                    })
                    .collect(),
            ),
            FittedNet::Mixed(f) => StoredNet::Mixed(f.net.net().clone()),
        };
        StoredNetwork { fingerprint, net }
    }

    /// The fitted network again (named `fitted`, as a fit names it). What only the fit
    /// knows is not stored: the unseen configurations count as none, there are no ridged
    /// fits, and a mixed network's training log-likelihood is NaN.
    pub fn fitted(&self) -> Result<FittedNet> {
        match &self.net {
            StoredNet::Discrete(cpts) => {
                let net = bayes_net(cpts)?;
                let n = net.n();
                Ok(FittedNet::Discrete(Fitted {
                    net,
                    unseen: vec![0; n],
                }))
            }
            StoredNet::Mixed(clg) => {
                let net = clg.clone().validate()?;
                let n = net.n();
                Ok(FittedNet::Mixed(ClgFitted {
                    net,
                    ridged: Vec::new(),
                    unseen: vec![Vec::new(); n],
                    log_likelihood: f64::NAN,
                }))
            }
        }
    }
}

/// A network named `fitted` from CPTs by name (checked: known parents, table sizes, rows
/// summing to one, acyclic).
pub fn bayes_net(cpts: &[StoredCpt]) -> Result<BayesNet> {
    let index = |name: &str, of: &str| {
        cpts.iter().position(|c| c.name == name).ok_or_else(|| {
            Error::inconsistent(format!("node '{of}' has an unknown parent '{name}'"))
        })
    };
    let variables: Vec<Variable> = cpts
        .iter()
        .map(|c| Variable::new(c.name.clone(), c.states.clone()))
        .collect();
    let tables: Vec<Cpt> = cpts
        .iter()
        .map(|c| {
            Ok(Cpt {
                parents: c
                    .parents
                    .iter()
                    .map(|p| index(p, &c.name))
                    .collect::<Result<_>>()?,
                values: c.values.clone(),
            })
        })
        .collect::<Result<_>>()?;
    BayesNet::new("fitted", variables, tables)
}

/// The arcs of a fitted network by names (parent, child), in node then table order.
pub fn fitted_arcs(fitted: &FittedNet) -> Vec<(String, String)> {
    match fitted {
        FittedNet::Discrete(f) => f
            .net
            .variables
            .iter()
            .zip(&f.net.cpts)
            .flat_map(|(v, c)| {
                c.parents
                    .iter()
                    .map(|&p| (f.net.variables[p].name.clone(), v.name.clone()))
            })
            .collect(),
        FittedNet::Mixed(f) => f
            .net
            .net()
            .nodes
            .iter()
            .flat_map(|n| {
                n.discrete_parents
                    .iter()
                    .chain(&n.continuous_parents)
                    .map(|p| (p.clone(), n.name.clone()))
            })
            .collect(),
    }
}
