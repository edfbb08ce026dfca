//! `bnlab infer --network NET.bif --query NODE [--evidence A=x,B=y] [--soft A=0.2:0.8]`
//!
//! A `.ron` network is a mixed network (`ClgNet`): `--evidence` gives states of discrete
//! nodes and `--values Y=1.5,Z=0.1:-2` the values of Gaussian nodes (a node's dimensions
//! separated by `:`, as the weights of `--soft`); the posterior of the discrete query is
//! exact ([`bnlab::infer::ClgEngine`]) and `log_evidence` is the log of the discrete
//! evidence's probability times the continuous evidence's density.

use std::path::PathBuf;

use bnlab::infer::{ClgEngine, Evidence, Finding, JunctionTree, MixedEvidence};
use bnlab::network::bif;
use bnlab::network::clg::{ClgNet, ClgNetwork};
use bnlab::{Error, Result};

use super::output::{outln, print_json};

/// Arguments of `infer`.
#[derive(clap::Args, Debug)]
pub struct InferArgs {
    /// The network: BIF, or `.ron` for a mixed network (from `fit --spec -o NET.ron`).
    #[arg(long)]
    pub network: PathBuf,
    /// The variable whose posterior is wanted.
    #[arg(long)]
    pub query: String,
    /// Hard evidence: NODE=STATE, comma separated.
    #[arg(long, default_value = "")]
    pub evidence: String,
    /// Soft (likelihood) evidence: NODE=w1:w2:.. in state order, comma separated (BIF).
    #[arg(long, default_value = "")]
    pub soft: String,
    /// Values of Gaussian nodes of a mixed network (.ron): NODE=x for a 1-dimensional node,
    /// NODE=x1:x2:.. for a vector (its dimensions in order), comma separated.
    #[arg(long, default_value = "")]
    pub values: String,
}

/// Runs `infer`.
pub fn run(a: &InferArgs, json: bool) -> Result<()> {
    if super::evaluate::is_mixed_network(&a.network) {
        return run_mixed(a, json);
    }
    if !a.values.trim().is_empty() {
        return Err(Error::bad_param(format!(
            "--values: {} is a BIF network, which has no Gaussian nodes (--values is for mixed              networks, .ron)",
            a.network.display()
        )));
    }
    let net = bif::read_bif(&a.network)?;
    let q = net.require(&a.query)?;
    let ev = Evidence::parse(&net, &a.evidence, &a.soft)?;
    let jt = JunctionTree::compile(&net)?;
    let res = jt.query(q, &ev).map_err(|e| {
        if ev.is_empty() {
            e
        } else {
            let evidence = describe(&net, &ev).join(", ");
            e.map_message(|m| format!("{m} (evidence: {evidence})"))
        }
    })?;
    let var = &net.variables[q];
    if json {
        let mut hard = serde_json::Map::new();
        let mut soft = serde_json::Map::new();
        for (v, f) in ev.iter() {
            let x = &net.variables[v];
            match f {
                Finding::Hard(s) => {
                    hard.insert(x.name.clone(), serde_json::json!(x.states[*s]));
                }
                Finding::Soft(w) => {
                    soft.insert(x.name.clone(), serde_json::json!(w));
                }
            }
        }
        let mut post = serde_json::Map::new();
        for (s, p) in var.states.iter().zip(&res.posterior) {
            post.insert(s.clone(), serde_json::json!(p));
        }
        print_json(&serde_json::json!({
            "query": var.name,
            "evidence": hard,
            "soft": soft,
            "posterior": post,
            "log_evidence": res.log_evidence,
        }))?;
    } else {
        let given = describe(&net, &ev);
        if given.is_empty() {
            outln!("P({})", var.name);
        } else {
            outln!("P({} | {})", var.name, given.join(", "));
        }
        let w = var.states.iter().map(String::len).max().unwrap_or(1);
        for (s, p) in var.states.iter().zip(&res.posterior) {
            outln!("  {s:<w$}  {p:.6}");
        }
        outln!("  ln P(evidence) = {:.6}", res.log_evidence);
    }
    Ok(())
}

/// `A=x` for hard findings, `A~(w1:w2)` for soft ones.
fn describe(net: &bnlab::network::BayesNet, ev: &Evidence) -> Vec<String> {
    ev.iter()
        .map(|(v, f)| {
            let x = &net.variables[v];
            match f {
                Finding::Hard(s) => format!("{}={}", x.name, x.states[*s]),
                Finding::Soft(w) => format!(
                    "{}~({})",
                    x.name,
                    w.iter()
                        .map(|y| y.to_string())
                        .collect::<Vec<_>>()
                        .join(":")
                ),
            }
        })
        .collect()
}

/// `x1:x2:..:xd`, the shape of a `d`-dimensional value in `--values` (`x` when `d` is 1).
fn placeholder(d: usize) -> String {
    if d == 1 {
        return "x".into();
    }
    (1..=d)
        .map(|i| format!("x{i}"))
        .collect::<Vec<_>>()
        .join(":")
}

/// `NODE=...` items of a comma-separated list, split at the first `=`.
fn items<'a>(flag: &str, list: &'a str) -> Result<Vec<(&'a str, &'a str)>> {
    list.split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|item| {
            item.split_once('=')
                .map(|(n, v)| (n.trim(), v.trim()))
                .ok_or_else(|| Error::bad_param(format!("--{flag}: '{item}' is not NODE=VALUE")))
        })
        .collect()
}

/// The evidence of `--evidence` (states of discrete nodes) and `--values` (vectors of
/// Gaussian nodes) on the mixed network `net` read from `file`.
pub fn mixed_evidence(
    net: &ClgNetwork,
    file: &str,
    evidence: &str,
    values: &str,
) -> Result<MixedEvidence> {
    let node = |flag: &str, name: &str| -> Result<usize> {
        net.index_of(name).ok_or_else(|| Error::Unknown {
            kind: "node",
            name: name.to_string(),
            hint: Some(format!(
                "--{flag}: network {file} has {}",
                net.names().join(", ")
            )),
        })
    };
    let mut ev = MixedEvidence::new(net);
    let mut seen = vec![false; net.n()];
    let mut once = |v: usize, name: &str| -> Result<()> {
        if std::mem::replace(&mut seen[v], true) {
            return Err(Error::bad_param(format!(
                "evidence on '{name}' given twice (--evidence, --values)"
            )));
        }
        Ok(())
    };
    for (name, state) in items("evidence", evidence)? {
        let v = node("evidence", name)?;
        if let Some(d) = net.dims(v) {
            return Err(Error::bad_param(format!(
                "--evidence {name}={state}: '{name}' is a Gaussian node of {file} ({d} \
                 dimension(s)), which has no states; give its values with --values \
                 {name}={}",
                placeholder(d)
            )));
        }
        once(v, name)?;
        let states = net.states(v);
        let s = states
            .iter()
            .position(|x| x == state)
            .ok_or_else(|| Error::Unknown {
                kind: "state",
                name: state.to_string(),
                hint: Some(format!(
                    "--evidence: the states of '{name}' in {file} are {}",
                    states.join(", ")
                )),
            })?;
        ev.discrete[v] = Some(s);
    }
    for (name, text) in items("values", values)? {
        let v = node("values", name)?;
        let Some(d) = net.dims(v) else {
            return Err(Error::bad_param(format!(
                "--values {name}={text}: '{name}' is a discrete node of {file} (states {}); \
                 give its state with --evidence {name}=STATE",
                net.states(v).join(", ")
            )));
        };
        once(v, name)?;
        let xs: Vec<f64> = text
            .split(':')
            .map(|x| {
                let x = x.trim();
                x.parse::<f64>()
                    .ok()
                    .filter(|y| y.is_finite())
                    .ok_or_else(|| {
                        Error::bad_param(format!(
                            "--values {name}={text}: '{x}' is not a finite number"
                        ))
                    })
            })
            .collect::<Result<_>>()?;
        if xs.len() != d {
            return Err(Error::bad_param(format!(
                "--values {name}={text}: {} value(s), but '{name}' has {d} dimension(s) in \
                 {file} (give them as {name}={})",
                xs.len(),
                placeholder(d)
            )));
        }
        ev.continuous[v] = Some(xs);
    }
    ev.validate(net)?;
    Ok(ev)
}

/// `A=x` for discrete findings, `Y=1.5` or `Z=(0.1, 2)` for Gaussian ones, network order.
fn describe_mixed(net: &ClgNetwork, ev: &MixedEvidence) -> Vec<String> {
    (0..net.n())
        .filter_map(|v| {
            let name = &net.node(v).name;
            if let Some(Some(s)) = ev.discrete.get(v) {
                return Some(format!("{name}={}", net.states(v)[*s]));
            }
            match ev.continuous.get(v) {
                Some(Some(xs)) if xs.len() == 1 => Some(format!("{name}={}", xs[0])),
                Some(Some(xs)) => Some(format!(
                    "{name}=({})",
                    xs.iter()
                        .map(|x| x.to_string())
                        .collect::<Vec<_>>()
                        .join(", ")
                )),
                _ => None,
            }
        })
        .collect()
}

/// `infer` on a mixed network.
fn run_mixed(a: &InferArgs, json: bool) -> Result<()> {
    let file = a.network.display().to_string();
    let net = ClgNet::read(&a.network)?;
    if !a.soft.trim().is_empty() {
        return Err(Error::bad_param(format!(
            "--soft: soft evidence is not supported on a mixed network ({file}); give hard \
             states with --evidence and Gaussian values with --values"
        )));
    }
    let q = net.index_of(&a.query).ok_or_else(|| Error::Unknown {
        kind: "node",
        name: a.query.clone(),
        hint: Some(format!(
            "--query: network {file} has {}",
            net.names().join(", ")
        )),
    })?;
    if net.is_gaussian(q) {
        return Err(Error::bad_param(format!(
            "--query {}: a Gaussian node of {file}; only a discrete node's posterior is computed",
            a.query
        )));
    }
    let ev = mixed_evidence(&net, &file, &a.evidence, &a.values)?;
    let given = describe_mixed(&net, &ev);
    let res = ClgEngine::new(&net, q)?.query(&ev).map_err(|e| {
        if given.is_empty() {
            e
        } else {
            let evidence = given.join(", ");
            e.map_message(|m| format!("{m} (evidence: {evidence})"))
        }
    })?;
    let states = net.states(q);
    let name = &net.node(q).name;
    if json {
        let mut hard = serde_json::Map::new();
        let mut values = serde_json::Map::new();
        for v in 0..net.n() {
            if let Some(s) = ev.discrete[v] {
                hard.insert(
                    net.node(v).name.clone(),
                    serde_json::json!(net.states(v)[s]),
                );
            }
            if let Some(xs) = &ev.continuous[v] {
                values.insert(net.node(v).name.clone(), serde_json::json!(xs));
            }
        }
        let mut post = serde_json::Map::new();
        for (s, p) in states.iter().zip(&res.posterior) {
            post.insert(s.clone(), serde_json::json!(p));
        }
        print_json(&serde_json::json!({
            "query": name,
            "evidence": hard,
            "soft": {},
            "values": values,
            "posterior": post,
            "log_evidence": res.log_evidence,
        }))?;
    } else {
        if given.is_empty() {
            outln!("P({name})");
        } else {
            outln!("P({name} | {})", given.join(", "));
        }
        let w = states.iter().map(String::len).max().unwrap_or(1);
        for (s, p) in states.iter().zip(&res.posterior) {
            outln!("  {s:<w$}  {p:.6}");
        }
        if ev.continuous.iter().any(Option::is_some) {
            outln!(
                "  ln p(evidence) = {:.6}  (a density: continuous evidence)",
                res.log_evidence
            );
        } else {
            outln!("  ln P(evidence) = {:.6}", res.log_evidence);
        }
    }
    Ok(())
}
