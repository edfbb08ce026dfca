//! Commands: every change a user can make to a session, applied by one pure function.
//!
//! [`apply`] checks a command against the session, changes the settings, drops the cached
//! results the change makes stale, and appends the command to the history. It never runs
//! heavy work: commands that ask for computation (`RunLearning`, `FitParameters`,
//! `Evaluate`) only mark what must be recomputed; the caller (the TUI's job runner, or
//! `replay`) then computes it with [`crate::session::compute`].

use serde::{Deserialize, Serialize};

use crate::prep::spec::NodeSpec;
use crate::session::model::{HistoryEntry, Learning, Model, Session, Split, Threshold};
use crate::{Error, Result};

/// A user's change to a session.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Command {
    /// Replace the spec of the node with this name (reduction, discretizer, soft factor).
    SetDiscretization(NodeSpec),
    /// Set or clear the test split.
    SetSplit(Option<Split>),
    /// Set the learning settings.
    SetLearning(Learning),
    /// Ask for the learning runs to be (re)computed.
    RunLearning,
    /// Set the threshold.
    SetThreshold(Threshold),
    /// Force an arc into the DAG (clears a forbid of the same arc).
    ForceEdge(String, String),
    /// Forbid an arc (clears a force of the same arc).
    ForbidEdge(String, String),
    /// Remove any force or forbid of an arc.
    ClearEdge(String, String),
    /// Set fitting / evaluation settings and ask for the parameters to be fitted.
    FitParameters(Model),
    /// Ask for the target to be evaluated on the test rows.
    Evaluate,
    /// Set the session seed.
    SetSeed(u64),
}

/// Which stages a command makes stale (the stages are ordered: each needs the previous).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Stage {
    /// Data preparation (split + discretization).
    Prepare,
    /// Learning runs and the edge matrix.
    Learn,
    /// Threshold → DAG.
    Threshold,
    /// Parameter fitting.
    Fit,
    /// Evaluation.
    Evaluate,
}

impl Command {
    /// The first stage this command invalidates (later stages are invalidated too).
    pub fn stale_from(&self) -> Stage {
        match self {
            Command::SetDiscretization(_) | Command::SetSplit(_) | Command::SetSeed(_) => {
                Stage::Prepare
            }
            Command::SetLearning(_) | Command::RunLearning => Stage::Learn,
            Command::SetThreshold(_)
            | Command::ForceEdge(..)
            | Command::ForbidEdge(..)
            | Command::ClearEdge(..) => Stage::Threshold,
            Command::FitParameters(_) => Stage::Fit,
            Command::Evaluate => Stage::Evaluate,
        }
    }

    /// A one-line description for the history view and status bar.
    pub fn describe(&self) -> String {
        match self {
            Command::SetDiscretization(s) => format!("set discretization of {}", s.name),
            Command::SetSplit(Some(s)) => format!(
                "split: {} test rows per state of {}",
                s.test_per_state, s.target
            ),
            Command::SetSplit(None) => "no test split".into(),
            Command::SetLearning(l) => format!("learning: {} with {}", l.algo.name(), l.score),
            Command::RunLearning => "run learning".into(),
            Command::SetThreshold(Threshold::Value(t)) => format!("threshold {t:.2}"),
            Command::SetThreshold(Threshold::Auto) => "automatic threshold".into(),
            Command::ForceEdge(a, b) => format!("force {a} -> {b}"),
            Command::ForbidEdge(a, b) => format!("forbid {a} -> {b}"),
            Command::ClearEdge(a, b) => format!("clear {a} -> {b}"),
            Command::FitParameters(_) => "fit parameters".into(),
            Command::Evaluate => "evaluate".into(),
            Command::SetSeed(s) => format!("seed {s}"),
        }
    }
}

fn node_known(s: &Session, name: &str) -> Result<()> {
    if s.nodes.iter().any(|n| n.name == name) {
        Ok(())
    } else {
        Err(Error::Unknown {
            kind: "node",
            name: name.to_string(),
            hint: Some(format!(
                "session nodes are: {}",
                s.nodes
                    .iter()
                    .map(|n| n.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            )),
        })
    }
}

fn arc_ok(s: &Session, a: &str, b: &str) -> Result<()> {
    node_known(s, a)?;
    node_known(s, b)?;
    if a == b {
        return Err(Error::invalid(format!(
            "an arc needs two different nodes, got {a} -> {a}"
        )));
    }
    Ok(())
}

fn remove_arc(v: &mut Vec<(String, String)>, a: &str, b: &str) {
    v.retain(|(x, y)| !(x == a && y == b));
}

/// Drops cached results from `stage` on.
pub fn invalidate(s: &mut Session, stage: Stage) {
    let Some(r) = s.results.as_mut() else { return };
    if stage <= Stage::Prepare {
        r.nodes.clear();
        r.rows = (0, 0);
    }
    if stage <= Stage::Learn {
        r.edge_matrix = None;
        r.runs = (0, 0);
    }
    if stage <= Stage::Threshold {
        r.threshold = None;
        r.dag.clear();
        r.skipped.clear();
        r.score = None;
        r.shd = None;
    }
    if stage <= Stage::Fit {
        r.parameters = None;
    }
    if stage <= Stage::Evaluate {
        r.confusion = None;
    }
}

/// Applies a command at time `time` (RFC 3339): checks it, changes the settings, drops stale
/// results and appends it to the history. On error the session is unchanged.
pub fn apply(s: &mut Session, cmd: Command, time: &str) -> Result<()> {
    match &cmd {
        Command::SetDiscretization(spec) => {
            node_known(s, &spec.name)?;
            let slot = s
                .nodes
                .iter_mut()
                .find(|n| n.name == spec.name)
                .expect("checked");
            *slot = spec.clone();
        }
        Command::SetSplit(split) => {
            if let Some(sp) = split {
                node_known(s, &sp.target)?;
                if sp.test_per_state == 0 {
                    return Err(Error::invalid(
                        "a test split needs at least 1 row per state",
                    ));
                }
            }
            s.split = split.clone();
        }
        Command::SetLearning(l) => {
            for (a, b) in l.forbidden.iter().chain(&l.required) {
                arc_ok(s, a, b)?;
            }
            s.learning = Some(l.clone());
        }
        Command::RunLearning => {
            if s.learning.is_none() {
                return Err(Error::invalid("no learning settings: set them first"));
            }
        }
        Command::SetThreshold(t) => {
            if let Threshold::Value(v) = t {
                if !(0.0..=1.0).contains(v) {
                    return Err(Error::invalid(format!("threshold {v} is outside [0, 1]")));
                }
            }
            s.edges.threshold = *t;
        }
        Command::ForceEdge(a, b) => {
            arc_ok(s, a, b)?;
            remove_arc(&mut s.edges.forbidden, a, b);
            remove_arc(&mut s.edges.forced, a, b);
            s.edges.forced.push((a.clone(), b.clone()));
        }
        Command::ForbidEdge(a, b) => {
            arc_ok(s, a, b)?;
            remove_arc(&mut s.edges.forced, a, b);
            remove_arc(&mut s.edges.forbidden, a, b);
            s.edges.forbidden.push((a.clone(), b.clone()));
        }
        Command::ClearEdge(a, b) => {
            arc_ok(s, a, b)?;
            remove_arc(&mut s.edges.forced, a, b);
            remove_arc(&mut s.edges.forbidden, a, b);
        }
        Command::FitParameters(m) => {
            if let Some(t) = &m.target {
                node_known(s, t)?;
            }
            for e in &m.evidence {
                node_known(s, e)?;
            }
            s.model = Some(m.clone());
        }
        Command::Evaluate => {
            let target = s
                .model
                .as_ref()
                .and_then(|m| m.target.clone())
                .or(s.split.as_ref().map(|x| x.target.clone()));
            if target.is_none() {
                return Err(Error::invalid(
                    "nothing to evaluate: set a split or a target first",
                ));
            }
            if s.split.is_none() {
                return Err(Error::invalid("evaluation needs a test split"));
            }
        }
        Command::SetSeed(seed) => s.seed = *seed,
    }
    invalidate(s, cmd.stale_from());
    s.history.push(HistoryEntry {
        time: time.to_string(),
        command: cmd,
    });
    Ok(())
}
