//! The export bundle (`bnlab export`, issue 32 §3/§4): the network (`network.bif`, or
//! `network.ron` for a mixed network) and `prep.json` (the fitted preparation, the target,
//! the evidence nodes and the parameters at full precision), written from a
//! [`SessionModel`] and read back as one, so that `bnlab predict --bundle D` needs neither
//! the session nor its training file.
//!
//! **The one-state rule.** A discrete node with one state carries nothing: its CPT is all
//! ones and, as a parent, it leaves its children's tables as they are. pyAgrum refuses such
//! a variable ("Not enough modalities"), so a discrete bundle drops every one-state node but
//! the target from the network, the evidence and the nodes of `prep.json`, and lists it under
//! `"dropped"` with its state. Dropping is exact: the posteriors of `bnlab predict --bundle`
//! and of the Python recipe equal the session's up to rounding. A mixed bundle (read by
//! numpy, not pyAgrum) keeps its nodes.

use std::path::Path;

use crate::network::bayesnet::{BayesNet, Cpt, Variable};
use crate::network::bif::write_bif;
use crate::network::clg::ClgNet;
use crate::prep::pipeline::{FittedNode, Prepared};
use crate::session::compute::{FittedNet, ModelSource, SessionModel};
use crate::session::stored::{bayes_net, StoredCpt};
use crate::{Error, Result};

/// What [`write_bundle`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct Written {
    /// The network file: `network.bif` or `network.ron`.
    pub net_file: &'static str,
    /// Nodes in the network file.
    pub nodes: usize,
    /// Whether the network is mixed (Gaussian nodes).
    pub mixed: bool,
    /// One-state nodes left out (see the module docs), with their one state.
    pub dropped: Vec<(String, String)>,
}

/// `net` without its one-state variables other than `keep`: the dropped variables with
/// their state, and the rest of the network with the same tables (a one-state parent
/// changes no configuration index).
pub fn drop_one_state(
    net: &BayesNet,
    keep: Option<&str>,
) -> Result<(BayesNet, Vec<(String, String)>)> {
    let drop: Vec<bool> = net
        .variables
        .iter()
        .map(|v| v.cardinality() == 1 && Some(v.name.as_str()) != keep)
        .collect();
    if !drop.contains(&true) {
        return Ok((net.clone(), Vec::new()));
    }
    let mut new_index = vec![usize::MAX; net.n()];
    let mut k = 0;
    for (v, &d) in drop.iter().enumerate() {
        if !d {
            new_index[v] = k;
            k += 1;
        }
    }
    let variables: Vec<Variable> = (0..net.n())
        .filter(|&v| !drop[v])
        .map(|v| net.variables[v].clone())
        .collect();
    let cpts: Vec<Cpt> = (0..net.n())
        .filter(|&v| !drop[v])
        .map(|v| Cpt {
            parents: net.cpts[v]
                .parents
                .iter()
                .filter(|&&p| !drop[p])
                .map(|&p| new_index[p])
                .collect(),
            values: net.cpts[v].values.clone(),
        })
        .collect();
    let dropped = (0..net.n())
        .filter(|&v| drop[v])
        .map(|v| {
            (
                net.variables[v].name.clone(),
                net.variables[v].states[0].clone(),
            )
        })
        .collect();
    let mut out = BayesNet::new(net.name.clone(), variables, cpts)?;
    out.properties = net.properties.clone();
    Ok((out, dropped))
}

/// Writes `network.bif` (or `network.ron`) and `prep.json` of `model` into `dir` (created if
/// absent); `session` names the bundle. The README is the caller's.
pub fn write_bundle(model: &SessionModel, session: &str, dir: &Path) -> Result<Written> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let all_but_target = || -> Vec<String> {
        model
            .prepared
            .names()
            .into_iter()
            .filter(|n| Some(n) != model.target.as_ref())
            .collect()
    };
    let mut evidence: Vec<String> = if model.evidence.is_empty() {
        all_but_target()
    } else {
        model.evidence.clone()
    };
    let mut nodes: Vec<FittedNode> = model.prepared.nodes.clone();
    let (written, network_json) = match &model.net {
        FittedNet::Discrete(f) => {
            let (mut net, dropped) = drop_one_state(&f.net, model.target.as_deref())?;
            if net.name.is_empty() {
                net.name = session.to_string();
            }
            crate::io_util::write_string_atomic(&dir.join("network.bif"), &write_bif(&net))?;
            // The CPTs at full precision: some BIF readers (pyAgrum's) keep only ~7 digits.
            let cpts: serde_json::Map<String, serde_json::Value> = net
                .variables
                .iter()
                .zip(&net.cpts)
                .map(|(var, cpt)| {
                    let parents: Vec<&str> = cpt
                        .parents
                        .iter()
                        .map(|&p| net.variables[p].name.as_str())
                        .collect();
                    (
                        var.name.clone(),
                        serde_json::json!({
                            "parents": parents,
                            "states": var.states,
                            "values": cpt.values,
                        }),
                    )
                })
                .collect();
            let gone = |n: &str| dropped.iter().any(|(d, _)| d == n);
            evidence.retain(|n| !gone(n));
            nodes.retain(|n| !gone(&n.name));
            (
                Written {
                    net_file: "network.bif",
                    nodes: net.n(),
                    mixed: false,
                    dropped,
                },
                ("cpts", serde_json::Value::Object(cpts)),
            )
        }
        FittedNet::Mixed(f) => {
            // BIF cannot hold Gaussian nodes: the mixed network in its RON format, and the
            // same structure (every regression at full precision) in prep.json.
            crate::io_util::write_string_atomic(&dir.join("network.ron"), &f.net.to_ron()?)?;
            let value = serde_json::to_value(f.net.net())
                .map_err(|e| Error::internal(format!("prep.json: {e}")))?;
            (
                Written {
                    net_file: "network.ron",
                    nodes: f.net.n(),
                    mixed: true,
                    dropped: Vec::new(),
                },
                ("clg", value),
            )
        }
    };
    let dropped: Vec<serde_json::Value> = written
        .dropped
        .iter()
        .map(|(n, s)| {
            serde_json::json!({
                "node": n,
                "state": s,
                "why": "one state: it carries no information, and pyAgrum refuses one-state variables",
            })
        })
        .collect();
    let mut prep = serde_json::json!({
        "format": "bnlab-prep",
        "version": 1,
        "session": session,
        "target": model.target,
        "evidence": evidence,
        "nodes": nodes,
    });
    if !dropped.is_empty() {
        prep["dropped"] = dropped.into();
    }
    prep[network_json.0] = network_json.1;
    let text = serde_json::to_string_pretty(&prep)
        .map_err(|e| Error::internal(format!("prep.json: {e}")))?;
    crate::io_util::write_string_atomic(&dir.join("prep.json"), &(text + "\n"))?;
    Ok(written)
}

fn field<'a>(prep: &'a serde_json::Value, key: &str, file: &Path) -> Result<&'a serde_json::Value> {
    prep.get(key)
        .ok_or_else(|| Error::inconsistent(format!("{}: no \"{key}\" field", file.display())))
}

/// Reads the bundle in `dir` ([`write_bundle`]'s files) as a model: the preparation,
/// target and evidence of `prep.json`, and its full-precision network (`cpts`, with the
/// states of `network.bif` when a bundle's `cpts` have none; or `clg`).
pub fn read_bundle(dir: &Path) -> Result<SessionModel> {
    let file = dir.join("prep.json");
    let text = crate::io_util::read_text(&file)?;
    let prep: serde_json::Value = serde_json::from_str(&text).map_err(|e| {
        Error::parse(
            crate::error::Location::new(file.display().to_string(), e.line()),
            e.to_string(),
        )
    })?;
    if prep.get("format").and_then(|f| f.as_str()) != Some("bnlab-prep") {
        return Err(Error::inconsistent(format!(
            "{}: not a bnlab bundle (\"format\" is not \"bnlab-prep\")",
            file.display()
        )));
    }
    if prep.get("version").and_then(serde_json::Value::as_u64) != Some(1) {
        return Err(Error::inconsistent(format!(
            "{}: bundle version {} is not one this bnlab reads (1)",
            file.display(),
            prep.get("version").unwrap_or(&serde_json::Value::Null)
        )));
    }
    let bad = |what: &str, e: serde_json::Error| {
        Error::inconsistent(format!("{}: \"{what}\": {e}", file.display()))
    };
    let nodes: Vec<FittedNode> = serde_json::from_value(field(&prep, "nodes", &file)?.clone())
        .map_err(|e| bad("nodes", e))?;
    let prepared = Prepared { nodes };
    let target: Option<String> = serde_json::from_value(
        prep.get("target")
            .cloned()
            .unwrap_or(serde_json::Value::Null),
    )
    .map_err(|e| bad("target", e))?;
    let mut evidence: Vec<String> =
        serde_json::from_value(field(&prep, "evidence", &file)?.clone())
            .map_err(|e| bad("evidence", e))?;
    // Export writes "every node but the target" out in full; an empty list means the same
    // for a model, and keeps that meaning when another target is asked for.
    let all_but_target: Vec<String> = prepared
        .names()
        .into_iter()
        .filter(|n| Some(n) != target.as_ref())
        .collect();
    if evidence == all_but_target {
        evidence.clear();
    }
    let net = if let Some(clg) = prep.get("clg") {
        let clg: ClgNet = serde_json::from_value(clg.clone()).map_err(|e| bad("clg", e))?;
        FittedNet::Mixed(crate::infer::clg_fit::ClgFitted {
            net: clg.validate()?,
            ridged: Vec::new(),
            unseen: Vec::new(),
            log_likelihood: f64::NAN,
        })
    } else {
        let cpts = field(&prep, "cpts", &file)?.as_object().ok_or_else(|| {
            Error::inconsistent(format!("{}: \"cpts\" is not an object", file.display()))
        })?;
        let bif: Option<BayesNet> = if cpts.values().all(|c| c.get("states").is_some()) {
            None
        } else {
            Some(crate::network::bif::read_bif(dir.join("network.bif"))?)
        };
        let stored: Vec<StoredCpt> = cpts
            .iter()
            .map(|(name, c)| {
                let states: Vec<String> = match (c.get("states"), &bif) {
                    (Some(s), _) => {
                        serde_json::from_value(s.clone()).map_err(|e| bad("cpts", e))?
                    }
                    (None, Some(b)) => b.variables[b.require(name)?].states.clone(),
                    (None, None) => Vec::new(),
                };
                Ok(StoredCpt {
                    name: name.clone(),
                    states,
                    parents: serde_json::from_value(c.get("parents").cloned().unwrap_or_default())
                        .map_err(|e| bad("cpts", e))?,
                    values: serde_json::from_value(c.get("values").cloned().unwrap_or_default())
                        .map_err(|e| bad("cpts", e))?,
                })
            })
            .collect::<Result<_>>()?;
        let net = bayes_net(&stored)?;
        let n = net.n();
        FittedNet::Discrete(crate::infer::fit::Fitted {
            net,
            unseen: vec![0; n],
        })
    };
    Ok(SessionModel {
        prepared,
        net,
        target,
        evidence,
        warnings: Vec::new(),
        source: ModelSource::Bundle,
    })
}
