//! Commands: every change a user can make to a session, applied by one pure function.
//!
//! [`apply`] checks a command against the session, changes the settings, drops the cached
//! results the change makes stale, and appends the command to the history. It never runs
//! heavy work: commands that ask for computation (`RunLearning`, `FitParameters`,
//! `Evaluate`) only mark what must be recomputed; the caller (the TUI's job runner, or
//! `replay`) then computes it with [`crate::session::compute`].

use serde::{Deserialize, Serialize};

use crate::ensemble::Presence;
use crate::prep::spec::NodeSpec;
use crate::session::model::{DataSource, HistoryEntry, Learning, Model, Session, Split, Threshold};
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
    /// Set what the threshold is compared with (directed share or undirected strength).
    SetPresence(Presence),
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
    /// Use another data file: `path` relative to the session file (its hash is recorded
    /// again when the data is next read). A non-empty `nodes` replaces the node specs (e.g.
    /// a new session's defaults from the file's columns); settings that name a node no
    /// longer present are then dropped (split, fitting target and evidence, arc edits and
    /// learning constraints), and so is the ground truth.
    SetData {
        /// The CSV path.
        path: String,
        /// New node specs (empty: keep the current ones).
        #[serde(default)]
        nodes: Vec<NodeSpec>,
    },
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
            Command::SetDiscretization(_)
            | Command::SetSplit(_)
            | Command::SetSeed(_)
            | Command::SetData { .. } => Stage::Prepare,
            Command::SetLearning(_) | Command::RunLearning => Stage::Learn,
            Command::SetThreshold(_)
            | Command::SetPresence(_)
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
            Command::SetPresence(Presence::Directed) => "threshold on directed shares".into(),
            Command::SetPresence(Presence::Undirected) => {
                "threshold on undirected strengths".into()
            }
            Command::ForceEdge(a, b) => format!("force {a} -> {b}"),
            Command::ForbidEdge(a, b) => format!("forbid {a} -> {b}"),
            Command::ClearEdge(a, b) => format!("clear {a} -> {b}"),
            Command::FitParameters(_) => "fit parameters".into(),
            Command::Evaluate => "evaluate".into(),
            Command::SetSeed(s) => format!("seed {s}"),
            Command::SetData { path, nodes } if nodes.is_empty() => format!("data {path}"),
            Command::SetData { path, nodes } => {
                format!("data {path} with {} default nodes", nodes.len())
            }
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

/// Replaces the node specs; drops the settings that name a node no longer present.
fn replace_nodes(s: &mut Session, nodes: &[NodeSpec]) {
    s.nodes = nodes.to_vec();
    let known = |n: &str| nodes.iter().any(|x| x.name == n);
    let arc = |(a, b): &(String, String)| known(a) && known(b);
    if s.split.as_ref().is_some_and(|sp| !known(&sp.target)) {
        s.split = None;
    }
    if let Some(m) = s.model.as_mut() {
        if m.target.as_ref().is_some_and(|t| !known(t)) {
            m.target = None;
        }
        m.evidence.retain(|e| known(e));
    }
    s.edges.forced.retain(arc);
    s.edges.forbidden.retain(arc);
    if let Some(l) = s.learning.as_mut() {
        l.forbidden.retain(arc);
        l.required.retain(arc);
    }
    s.truth = None;
}

/// Applies a command at time `time` (RFC 3339): checks it, changes the settings, drops stale
/// results and appends it to the history. On error the session is unchanged.
///
/// A `SetThreshold` right after another `SetThreshold` (a burst of slider steps) replaces
/// that history entry instead of adding one, so the history keeps the value settled on.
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
        Command::SetPresence(p) => s.edges.presence = *p,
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
        Command::SetData { path, nodes } => {
            if path.trim().is_empty() {
                return Err(Error::invalid("the data path is empty"));
            }
            for (i, n) in nodes.iter().enumerate() {
                n.validate()?;
                if nodes[..i].iter().any(|m| m.name == n.name) {
                    return Err(Error::invalid(format!(
                        "node '{}' is specified twice",
                        n.name
                    )));
                }
            }
            s.data = DataSource {
                path: path.clone(),
                sha256: None,
            };
            if !nodes.is_empty() {
                replace_nodes(s, nodes);
            }
        }
    }
    invalidate(s, cmd.stale_from());
    let merge = matches!(cmd, Command::SetThreshold(_))
        && s.history
            .last()
            .is_some_and(|h| matches!(h.command, Command::SetThreshold(_)));
    let entry = HistoryEntry {
        time: time.to_string(),
        command: cmd,
    };
    match s.history.last_mut() {
        Some(last) if merge => *last = entry,
        _ => s.history.push(entry),
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::prep::spec::{Columns, Discretize};
    use crate::session::model::{Edges, Results};

    fn session() -> Session {
        Session {
            version: crate::session::VERSION,
            name: "t".into(),
            seed: 1,
            data: DataSource {
                path: "a.csv".into(),
                sha256: Some("ab".into()),
            },
            missing: Default::default(),
            nodes: vec![NodeSpec::discrete("x"), NodeSpec::discrete("y")],
            split: Some(Split {
                target: "x".into(),
                test_per_state: 5,
            }),
            truth: Some("truth.dot".into()),
            learning: None,
            edges: Edges {
                forced: vec![("x".into(), "y".into())],
                ..Edges::default()
            },
            model: None,
            results: Some(Results {
                rows: (10, 2),
                ..Results::default()
            }),
            history: Vec::new(),
        }
    }

    fn value(v: f64) -> Command {
        Command::SetThreshold(Threshold::Value(v))
    }

    #[test]
    fn set_presence_changes_the_rule_and_drops_the_threshold_results() {
        let mut s = session();
        s.results.as_mut().unwrap().threshold = Some(0.5);
        s.results.as_mut().unwrap().dag = vec![("x".into(), "y".into())];
        apply(&mut s, Command::SetPresence(Presence::Undirected), "t1").unwrap();
        assert_eq!(s.edges.presence, Presence::Undirected);
        let r = s.results.as_ref().unwrap();
        assert_eq!((r.threshold, r.dag.len()), (None, 0));
        assert_eq!(r.rows, (10, 2), "earlier stages are kept");
        assert_eq!(
            s.history[0].command,
            Command::SetPresence(Presence::Undirected)
        );
    }

    #[test]
    fn consecutive_thresholds_merge_into_one_entry() {
        let mut s = session();
        apply(&mut s, value(0.51), "t1").unwrap();
        apply(&mut s, value(0.52), "t2").unwrap();
        apply(&mut s, Command::SetThreshold(Threshold::Auto), "t3").unwrap();
        assert_eq!(s.history.len(), 1, "one burst, one entry");
        assert_eq!(s.history[0].command, Command::SetThreshold(Threshold::Auto));
        assert_eq!(s.history[0].time, "t3", "the time of the last step");
        assert_eq!(s.edges.threshold, Threshold::Auto);
        // Another command ends the burst; the next threshold is a new entry.
        apply(&mut s, Command::ForceEdge("y".into(), "x".into()), "t4").unwrap();
        apply(&mut s, value(0.6), "t5").unwrap();
        apply(&mut s, value(0.7), "t6").unwrap();
        let cmds: Vec<&Command> = s.history.iter().map(|h| &h.command).collect();
        assert_eq!(
            cmds,
            [
                &Command::SetThreshold(Threshold::Auto),
                &Command::ForceEdge("y".into(), "x".into()),
                &value(0.7)
            ]
        );
        // A refused threshold neither merges nor changes the entry.
        assert!(apply(&mut s, value(1.5), "t7").is_err());
        assert_eq!(s.history.last().unwrap().command, value(0.7));
        assert_eq!(s.history.last().unwrap().time, "t6");
    }

    #[test]
    fn set_data_keeps_or_replaces_nodes() {
        let mut s = session();
        apply(
            &mut s,
            Command::SetData {
                path: "b.csv".into(),
                nodes: vec![],
            },
            "t1",
        )
        .unwrap();
        assert_eq!(s.data.path, "b.csv");
        assert_eq!(s.data.sha256, None, "the new file's hash is not known yet");
        assert_eq!(s.nodes.len(), 2);
        assert!(s.split.is_some() && s.truth.is_some());
        assert_eq!(s.results.as_ref().unwrap().rows, (0, 0), "stale");
        // New nodes without x: the settings naming x are dropped.
        let z = NodeSpec::continuous("z", Columns::Auto, Discretize::EqualWidth { bins: vec![2] });
        apply(
            &mut s,
            Command::SetData {
                path: "c.csv".into(),
                nodes: vec![NodeSpec::discrete("y"), z.clone()],
            },
            "t2",
        )
        .unwrap();
        assert_eq!(s.nodes, vec![NodeSpec::discrete("y"), z.clone()]);
        assert_eq!(s.split, None, "its target x is gone");
        assert!(s.edges.forced.is_empty(), "x -> y names x");
        assert_eq!(s.truth, None);
        assert_eq!(s.history.len(), 2);
        // Bad input: refused, session unchanged.
        let before = s.clone();
        let bad = |path: &str, nodes: Vec<NodeSpec>| Command::SetData {
            path: path.into(),
            nodes,
        };
        let e = apply(&mut s, bad(" ", vec![]), "t")
            .unwrap_err()
            .to_string();
        assert!(e.contains("data path is empty"), "{e}");
        let e = apply(&mut s, bad("d.csv", vec![z.clone(), z]), "t")
            .unwrap_err()
            .to_string();
        assert!(e.contains("'z' is specified twice"), "{e}");
        let zero =
            NodeSpec::continuous("w", Columns::Auto, Discretize::EqualWidth { bins: vec![0] });
        assert!(apply(&mut s, bad("d.csv", vec![zero]), "t").is_err());
        assert_eq!(s, before);
    }
}
