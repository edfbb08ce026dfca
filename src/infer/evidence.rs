//! Evidence: hard findings (a variable is in a known state) and soft (likelihood, or
//! "virtual") findings (a non-negative weight per state, multiplied into the joint).

use std::collections::BTreeMap;

use crate::network::bayesnet::BayesNet;
use crate::{Error, Result};

/// One finding on one variable.
#[derive(Debug, Clone, PartialEq)]
pub enum Finding {
    /// The variable is in this state (index into its states).
    Hard(usize),
    /// A likelihood per state (non-negative, not all zero; need not sum to one): the joint is
    /// multiplied by `weights[state]`, as a virtual child observed with these likelihoods.
    Soft(Vec<f64>),
}

impl Finding {
    /// The finding as a likelihood vector over `r` states.
    pub fn likelihood(&self, r: usize) -> Vec<f64> {
        match self {
            Finding::Hard(s) => {
                let mut l = vec![0.0; r];
                l[*s] = 1.0;
                l
            }
            Finding::Soft(w) => w.clone(),
        }
    }
}

/// A set of findings, at most one per variable (indexed by the network's variable indices).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Evidence {
    findings: BTreeMap<usize, Finding>,
}

impl Evidence {
    /// No evidence.
    pub fn new() -> Self {
        Self::default()
    }

    /// Sets a hard finding `v = state` (replacing any earlier finding on `v`).
    pub fn hard(mut self, v: usize, state: usize) -> Self {
        self.findings.insert(v, Finding::Hard(state));
        self
    }

    /// Sets a soft finding on `v` (replacing any earlier finding on `v`).
    pub fn soft(mut self, v: usize, weights: Vec<f64>) -> Self {
        self.findings.insert(v, Finding::Soft(weights));
        self
    }

    /// Sets a finding (replacing any earlier finding on `v`).
    pub fn set(&mut self, v: usize, finding: Finding) {
        self.findings.insert(v, finding);
    }

    /// The finding on `v`, if any.
    pub fn get(&self, v: usize) -> Option<&Finding> {
        self.findings.get(&v)
    }

    /// Findings in variable order.
    pub fn iter(&self) -> impl Iterator<Item = (usize, &Finding)> {
        self.findings.iter().map(|(&v, f)| (v, f))
    }

    /// Number of findings.
    pub fn len(&self) -> usize {
        self.findings.len()
    }

    /// Whether there are no findings.
    pub fn is_empty(&self) -> bool {
        self.findings.is_empty()
    }

    /// Checks every finding against `net`: variables exist, hard states are in range, soft
    /// vectors have one finite non-negative weight per state and are not all zero.
    pub fn validate(&self, net: &BayesNet) -> Result<()> {
        for (v, f) in self.iter() {
            if v >= net.n() {
                return Err(Error::inconsistent(format!(
                    "evidence on variable index {v}, but the network has {} variables",
                    net.n()
                )));
            }
            let var = &net.variables[v];
            match f {
                Finding::Hard(s) if *s >= var.cardinality() => {
                    return Err(Error::inconsistent(format!(
                        "evidence {}: state index {s} out of range ({} states)",
                        var.name,
                        var.cardinality()
                    )))
                }
                Finding::Hard(_) => {}
                Finding::Soft(w) => {
                    if w.len() != var.cardinality() {
                        return Err(Error::inconsistent(format!(
                            "soft evidence on {} has {} weights, but it has {} states ({})",
                            var.name,
                            w.len(),
                            var.cardinality(),
                            var.states.join(", ")
                        )));
                    }
                    if w.iter().any(|x| !x.is_finite() || *x < 0.0) {
                        return Err(Error::bad_param(format!(
                            "soft evidence on {}: weights must be finite and non-negative",
                            var.name
                        )));
                    }
                    if w.iter().all(|&x| x == 0.0) {
                        return Err(Error::inconsistent(format!(
                            "soft evidence on {}: all weights are zero (impossible evidence)",
                            var.name
                        )));
                    }
                }
            }
        }
        Ok(())
    }

    /// Parses hard findings `A=x,B=y` and soft findings `A=0.2:0.8,C=1:0:3` against `net`
    /// (names are variable names and state names; soft weights are listed in state order).
    /// Either string may be empty. A variable may not appear twice.
    pub fn parse(net: &BayesNet, hard: &str, soft: &str) -> Result<Evidence> {
        let mut ev = Evidence::new();
        for item in split_items(hard) {
            let (name, state) = split_pair(item, "--evidence", "A=x")?;
            let v = net.require(name)?;
            let var = &net.variables[v];
            let s = var.state_index(state).ok_or_else(|| Error::Unknown {
                kind: "state",
                name: state.to_string(),
                hint: Some(format!(
                    "states of {} are: {}",
                    var.name,
                    var.states.join(", ")
                )),
            })?;
            if ev.findings.insert(v, Finding::Hard(s)).is_some() {
                return Err(Error::inconsistent(format!(
                    "evidence on {name} given twice"
                )));
            }
        }
        for item in split_items(soft) {
            let (name, weights) = split_pair(item, "--soft", "A=0.2:0.8")?;
            let v = net.require(name)?;
            let w: Vec<f64> = weights
                .split(':')
                .map(|x| {
                    x.trim().parse::<f64>().map_err(|_| {
                        Error::bad_param(format!(
                            "--soft {item}: '{x}' is not a number (expected e.g. A=0.2:0.8)"
                        ))
                    })
                })
                .collect::<Result<_>>()?;
            if ev.findings.insert(v, Finding::Soft(w)).is_some() {
                return Err(Error::inconsistent(format!(
                    "evidence on {name} given twice"
                )));
            }
        }
        ev.validate(net)?;
        Ok(ev)
    }
}

fn split_items(s: &str) -> impl Iterator<Item = &str> {
    s.split(',').map(str::trim).filter(|x| !x.is_empty())
}

fn split_pair<'a>(item: &'a str, flag: &str, example: &str) -> Result<(&'a str, &'a str)> {
    match item.split_once('=') {
        Some((a, b)) if !a.trim().is_empty() && !b.trim().is_empty() => Ok((a.trim(), b.trim())),
        _ => Err(Error::bad_param(format!(
            "{flag} {item}: expected NAME=VALUE (e.g. {example})"
        ))),
    }
}
