//! Commands: every change a user can make to a session, applied by one pure function.
//!
//! [`apply`] checks a command against the session, changes the settings, drops the cached
//! results the change makes stale, and appends the command to the history. It never runs
//! heavy work: commands that ask for computation (`RunLearning`, `FitParameters`,
//! `Evaluate`) only mark what must be recomputed; the caller (the TUI's job runner, or
//! `replay`) then computes it with [`crate::session::compute`].

use crate::data::missing::Missing;
use crate::prep::spec::NodeSpec;
// `Command` and `Stage` live with the session model (its history holds commands), so that
// the model does not import this module; they are re-exported here, where they are applied.
pub use crate::session::model::{Command, Stage};
use crate::session::model::{
    DataSource, Edges, HistoryEntry, Learning, Model, Session, Setting, Split, Threshold,
};
use crate::{Error, Result};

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
        return Err(Error::SelfLoop {
            node: a.to_string(),
        });
    }
    Ok(())
}

fn remove_arc(v: &mut Vec<(String, String)>, a: &str, b: &str) {
    v.retain(|(x, y)| !(x == a && y == b));
}

/// Drops cached results from `stage` on and records `stage` as stale
/// ([`Results::stale`](crate::session::model::Results::stale)): replay then computes only
/// the stages before it, the rule the stored results follow (ARCHITECTURE.md, "Sessions").
/// A session without results has nothing to drop.
pub fn invalidate(s: &mut Session, stage: Stage) {
    let Some(r) = s.results.as_mut() else { return };
    r.stale = Some(r.stale.map_or(stage, |x| x.min(stage)));
    if stage <= Stage::Prepare {
        r.nodes.clear();
        r.rows = (0, 0);
        r.test_sha256 = None;
        // The fitted preparation is a result of this stage too.
        r.prep = None;
    }
    if stage <= Stage::Learn {
        r.edge_matrix = None;
        r.runs = (0, 0);
        r.finished_runs = None;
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
        r.network = None;
        // EM's trace (`missing: Em`) is a result of the fit.
        r.em = None;
    }
    if stage <= Stage::Evaluate {
        // The baselines are evaluated with the confusion matrix and go with it (replay
        // computes them only where it computes the confusion matrix).
        r.confusion = None;
        r.baselines.clear();
        r.cv = None;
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
///
/// The entry keeps the settings the command changed, with their old values
/// ([`HistoryEntry::before`], what undo restores), and the redo branch is dropped: a new
/// edit ends it.
pub fn apply(s: &mut Session, cmd: Command, time: &str) -> Result<()> {
    let old = settings(s);
    change_settings(s, &cmd)?;
    let before = changed(&old, s);
    invalidate(s, cmd.stale_from());
    record(s, cmd, time, before);
    s.redo.clear();
    Ok(())
}

/// Checks `cmd` against the session and changes the settings it names; on error nothing
/// is changed.
#[expect(
    clippy::too_many_lines,
    reason = "not split yet (issue 31 §8): one match arm per settings command"
)]
pub(crate) fn change_settings(s: &mut Session, cmd: &Command) -> Result<()> {
    match cmd {
        Command::SetDiscretization(spec) => {
            node_known(s, &spec.name)?;
            spec.validate()?;
            let slot = s
                .nodes
                .iter_mut()
                .find(|n| n.name == spec.name)
                .ok_or_else(|| Error::unknown("node", spec.name.clone()))?;
            *slot = spec.clone();
        }
        Command::SetSplit(split) => {
            if let Some(sp) = split {
                node_known(s, &sp.target)?;
                sp.check()?;
            }
            s.split = split.clone();
        }
        Command::SetLearning(l) => {
            l.check()?;
            for (a, b) in l.forbidden.iter().chain(&l.required) {
                arc_ok(s, a, b)?;
            }
            s.learning = Some(l.clone());
        }
        Command::RunLearning => {
            if s.learning.is_none() {
                return Err(Error::no_data("no learning settings: set them first"));
            }
        }
        Command::SetThreshold(t) => {
            if let Threshold::Value(v) = t {
                if !(0.0..=1.0).contains(v) {
                    return Err(Error::param(
                        "edges",
                        "threshold",
                        v,
                        "a share of runs in [0, 1] (outside [0, 1] gives the empty or the full DAG)",
                    ));
                }
            }
            s.edges.threshold = *t;
        }
        Command::SetPresence(p) => s.edges.presence = *p,
        Command::ForceEdge(a, b) => {
            arc_ok(s, a, b)?;
            if let Some(path) = forced_path(&s.edges.forced, b, a) {
                return Err(Error::inconsistent(format!(
                    "forcing {a} -> {b} would close the cycle {a} -> {} of forced arcs: clear one of them first",
                    path.join(" -> ")
                )));
            }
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
            s.model = Some(Model {
                stale: false,
                ..m.clone()
            });
        }
        Command::Evaluate => {
            let target = s
                .model
                .as_ref()
                .and_then(|m| m.target.clone())
                .or(s.split.as_ref().map(|x| x.target.clone()));
            if target.is_none() {
                return Err(Error::no_data(
                    "nothing to evaluate: set a split or a target first",
                ));
            }
            if s.split.is_none() {
                return Err(Error::no_data("evaluation needs a test split"));
            }
        }
        Command::SetSeed(seed) => s.seed = *seed,
        Command::SetData { path, nodes } => {
            if path.trim().is_empty() {
                return Err(Error::param(
                    "data",
                    "path",
                    format!("'{path}'"),
                    "a file path (the data path is empty)",
                ));
            }
            for (i, n) in nodes.iter().enumerate() {
                n.validate()?;
                if nodes[..i].iter().any(|m| m.name == n.name) {
                    return Err(Error::inconsistent(format!(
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
    Ok(())
}

/// A path of forced arcs from `from` to `to` (the node names along it), if there is one:
/// forcing `to -> from` would then close a cycle that no threshold could resolve.
fn forced_path(forced: &[(String, String)], from: &str, to: &str) -> Option<Vec<String>> {
    // Breadth-first from `from`, remembering each node's predecessor.
    let mut prev: std::collections::BTreeMap<&str, &str> = Default::default();
    let mut queue = std::collections::VecDeque::from([from]);
    let mut seen = std::collections::BTreeSet::from([from]);
    while let Some(v) = queue.pop_front() {
        if v == to {
            let mut path = vec![to.to_string()];
            let mut x = to;
            while let Some(p) = prev.get(x) {
                path.push(p.to_string());
                x = p;
            }
            path.reverse();
            return Some(path);
        }
        for (a, b) in forced.iter().filter(|(a, _)| a == v) {
            if seen.insert(b.as_str()) {
                prev.insert(b.as_str(), a.as_str());
                queue.push_back(b.as_str());
            }
        }
    }
    None
}

/// Appends `cmd` to the history with the settings it changed (`before`). A threshold step
/// after another replaces it and keeps the older entry's old values, so that undoing the
/// burst restores the threshold from before the burst (an older entry without undo
/// information is not merged into).
fn record(s: &mut Session, cmd: Command, time: &str, before: Vec<Setting>) {
    let merge = matches!(cmd, Command::SetThreshold(_))
        && s.history
            .last()
            .is_some_and(|h| matches!(h.command, Command::SetThreshold(_)) && h.before.is_some());
    match s.history.last_mut() {
        Some(last) if merge => {
            last.time = time.to_string();
            last.command = cmd;
            // The burst's old values: the first step's, plus those of settings only a later
            // step changed (a first step to the value already set changes nothing).
            let kept = last.before.get_or_insert_with(Vec::new);
            for b in before {
                let kind = std::mem::discriminant(&b);
                if !kept.iter().any(|k| std::mem::discriminant(k) == kind) {
                    kept.push(b);
                }
            }
        }
        _ => s.history.push(HistoryEntry {
            time: time.to_string(),
            command: cmd,
            before: Some(before),
            joined: false,
        }),
    }
}

/// Every setting a command can change, as one value (what [`changed`] compares).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Settings {
    seed: u64,
    data: DataSource,
    missing: Missing,
    nodes: Vec<NodeSpec>,
    split: Option<Split>,
    truth: Option<String>,
    learning: Option<Learning>,
    edges: Edges,
    model: Option<Model>,
}

impl Settings {
    /// The same settings, ignoring the data hash (the TUI records it when it reads the
    /// data, after the command that named the file).
    pub(crate) fn same_as(&self, other: &Settings) -> bool {
        let strip = |s: &Settings| {
            let mut s = s.clone();
            s.data.sha256 = None;
            s
        };
        strip(self) == strip(other)
    }
}

/// The settings of `s`.
pub(crate) fn settings(s: &Session) -> Settings {
    Settings {
        seed: s.seed,
        data: s.data.clone(),
        missing: s.missing,
        nodes: s.nodes.clone(),
        split: s.split.clone(),
        truth: s.truth.clone(),
        learning: s.learning.clone(),
        edges: s.edges.clone(),
        model: s.model.clone(),
    }
}

/// The settings that differ between `old` and `new`, with their `old` values.
pub(crate) fn changed(old: &Settings, new: &Session) -> Vec<Setting> {
    let mut out = Vec::new();
    if old.seed != new.seed {
        out.push(Setting::Seed(old.seed));
    }
    if old.data != new.data {
        out.push(Setting::Data(old.data.clone()));
    }
    if old.missing != new.missing {
        out.push(Setting::Missing(old.missing));
    }
    if old.nodes != new.nodes {
        let same_names = old.nodes.len() == new.nodes.len()
            && old
                .nodes
                .iter()
                .zip(&new.nodes)
                .all(|(a, b)| a.name == b.name);
        let differing: Vec<&NodeSpec> = old
            .nodes
            .iter()
            .zip(&new.nodes)
            .filter(|(a, b)| a != b)
            .map(|(a, _)| a)
            .collect();
        match differing.as_slice() {
            [one] if same_names => out.push(Setting::Node((*one).clone())),
            _ => out.push(Setting::Nodes(old.nodes.clone())),
        }
    }
    if old.split != new.split {
        out.push(Setting::Split(old.split.clone()));
    }
    if old.truth != new.truth {
        out.push(Setting::Truth(old.truth.clone()));
    }
    if old.learning != new.learning {
        out.push(Setting::Learning(old.learning.clone()));
    }
    if old.edges.threshold != new.edges.threshold {
        out.push(Setting::Threshold(old.edges.threshold));
    }
    if old.edges.presence != new.edges.presence {
        out.push(Setting::Presence(old.edges.presence));
    }
    if old.edges.forced != new.edges.forced {
        out.push(Setting::Forced(old.edges.forced.clone()));
    }
    if old.edges.forbidden != new.edges.forbidden {
        out.push(Setting::Forbidden(old.edges.forbidden.clone()));
    }
    if old.model != new.model {
        out.push(Setting::Model(old.model.clone()));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ensemble::Presence;
    use crate::prep::spec::{Columns, Discretize};
    use crate::session::model::{Edges, Learning, Results, Split};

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
            split: Some(Split::per_state("x", 5)),
            truth: Some("truth.dot".into()),
            reference: None,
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
            redo: Vec::new(),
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

    /// Issue 31 §5: a refused value is a parameter error naming its field, a self-loop is
    /// the graph's own error; the session is unchanged.
    #[test]
    fn refused_values_name_their_field_and_change_nothing() {
        let mut s = session();
        let before = s.clone();
        for v in [1.5, -0.1, f64::NAN] {
            match apply(&mut s, value(v), "t") {
                Err(Error::Param(p)) => {
                    assert_eq!((p.owner.as_str(), p.param.as_str()), ("edges", "threshold"))
                }
                other => panic!("{v}: {other:?}"),
            }
        }
        match apply(&mut s, Command::ForceEdge("x".into(), "x".into()), "t") {
            Err(Error::SelfLoop { node }) => assert_eq!(node, "x"),
            other => panic!("{other:?}"),
        }
        assert_eq!(s, before);
        match crate::session::model::Threshold::parse("abc") {
            Err(Error::Param(p)) => {
                assert_eq!((p.param.as_str(), p.value.as_str()), ("threshold", "'abc'"))
            }
            other => panic!("{other:?}"),
        }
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
        apply(&mut s, Command::ForbidEdge("y".into(), "x".into()), "t4").unwrap();
        apply(&mut s, value(0.6), "t5").unwrap();
        apply(&mut s, value(0.7), "t6").unwrap();
        let cmds: Vec<&Command> = s.history.iter().map(|h| &h.command).collect();
        assert_eq!(
            cmds,
            [
                &Command::SetThreshold(Threshold::Auto),
                &Command::ForbidEdge("y".into(), "x".into()),
                &value(0.7)
            ]
        );
        // A refused threshold neither merges nor changes the entry.
        assert!(apply(&mut s, value(1.5), "t7").is_err());
        assert_eq!(s.history.last().unwrap().command, value(0.7));
        assert_eq!(s.history.last().unwrap().time, "t6");
    }

    #[test]
    fn forcing_an_arc_that_closes_a_cycle_of_forced_arcs_is_refused() {
        let mut s = session();
        s.nodes.push(NodeSpec::discrete("z"));
        // x -> y is forced; y -> z is fine, z -> x would close x -> y -> z -> x.
        apply(&mut s, Command::ForceEdge("y".into(), "z".into()), "t1").unwrap();
        let before = s.clone();
        let e = apply(&mut s, Command::ForceEdge("z".into(), "x".into()), "t2").unwrap_err();
        assert_eq!(e.kind(), crate::ErrorKind::Inconsistent, "{e}");
        assert!(
            e.to_string()
                .contains("forcing z -> x would close the cycle z -> x -> y -> z"),
            "{e}"
        );
        assert_eq!(s, before);
        // The reverse of a forced arc is refused too; forbidding it is not.
        assert!(apply(&mut s, Command::ForceEdge("y".into(), "x".into()), "t3").is_err());
        apply(&mut s, Command::ForbidEdge("y".into(), "x".into()), "t4").unwrap();
        // Once y -> z is cleared, z -> x closes nothing.
        apply(&mut s, Command::ClearEdge("y".into(), "z".into()), "t5").unwrap();
        apply(&mut s, Command::ForceEdge("z".into(), "x".into()), "t6").unwrap();
        assert_eq!(
            s.edges.forced,
            [("x".to_string(), "y".to_string()), ("z".into(), "x".into())]
        );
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
        let e = apply(&mut s, bad(" ", vec![]), "t").unwrap_err();
        assert_eq!(e.kind(), crate::ErrorKind::BadParameter, "{e}");
        assert!(
            matches!(&e, Error::Param(p) if p.owner == "data" && p.param == "path"),
            "{e}"
        );
        let e = apply(&mut s, bad("d.csv", vec![z.clone(), z]), "t")
            .unwrap_err()
            .to_string();
        assert!(e.contains("'z' is specified twice"), "{e}");
        let zero =
            NodeSpec::continuous("w", Columns::Auto, Discretize::EqualWidth { bins: vec![0] });
        assert!(apply(&mut s, bad("d.csv", vec![zero]), "t").is_err());
        assert_eq!(s, before);
    }

    #[test]
    fn set_discretization_validates_the_spec_and_leaves_the_session_on_error() {
        let mut s = session();
        s.nodes.push(NodeSpec::continuous(
            "w",
            Columns::Auto,
            Discretize::EqualWidth { bins: vec![3] },
        ));
        let before = s.clone();
        let zero =
            NodeSpec::continuous("w", Columns::Auto, Discretize::EqualWidth { bins: vec![0] });
        let e = apply(&mut s, Command::SetDiscretization(zero), "t").unwrap_err();
        assert_eq!(e.kind(), crate::ErrorKind::BadParameter, "{e}");
        assert!(e.to_string().starts_with("node 'w': "), "{e}");
        assert_eq!(s, before);
        let four =
            NodeSpec::continuous("w", Columns::Auto, Discretize::EqualWidth { bins: vec![4] });
        apply(&mut s, Command::SetDiscretization(four.clone()), "t").unwrap();
        assert_eq!(s.nodes[2], four);
    }

    #[test]
    fn set_learning_checks_the_learner_and_its_runs() {
        use crate::ensemble::Roots;
        use crate::learn::Algo;
        let learning = |algo: &str, roots: Roots, restarts: usize| Learning {
            runs: crate::ensemble::RunSettings {
                algo: Algo::from_name(algo).unwrap(),
                roots,
                restarts,
                ..Learning::default_ensemble().runs
            },
            ..Learning::default_ensemble()
        };
        let mut s = session();
        let before = s.clone();
        let refused = [
            // Every restart of pc would be the same run.
            learning("pc", Roots::Default, 3),
            // hc takes no root: every root would be the same run.
            learning("hc", Roots::All, 1),
            // A parameter out of range.
            {
                let mut l = learning("pc", Roots::Default, 1);
                use crate::learn::{Opt, OptValue};
                l.runs
                    .algo
                    .set_options(&[(Opt::Alpha, OptValue::Real(0.0))])
                    .unwrap();
                l
            },
            // A classifier without a class node.
            learning("nb", Roots::Default, 1),
            learning("hc", Roots::Default, 0),
        ];
        for l in refused {
            let e = apply(&mut s, Command::SetLearning(l.clone()), "t").unwrap_err();
            assert_eq!(e.kind(), crate::ErrorKind::BadParameter, "{l:?}: {e}");
            assert_eq!(s, before);
        }
        for l in [
            learning("hc", Roots::Default, 3),
            learning("gs-mwst", Roots::All, 1),
            learning("pc", Roots::Default, 1),
        ] {
            apply(&mut s, Command::SetLearning(l.clone()), "t").unwrap();
            assert_eq!(s.learning.as_ref(), Some(&l));
        }
    }
}
