//! Undo and redo of session commands.
//!
//! Every history entry written by [`crate::session::commands::apply`] keeps the settings its
//! command changed, with their values before it ([`HistoryEntry::before`]). Undoing the last
//! entry restores those values, moves the entry to the redo branch ([`Session::redo`]) and
//! marks the results of the stages the command fed as stale, exactly as applying a command
//! does; redoing applies the entry's command again and moves it back. The next command
//! clears the redo branch. Entries applied by one user action ([`HistoryEntry::joined`]) are
//! undone and redone together.
//!
//! Both check that they start from the state they expect (the settings the command left,
//! for undo; the settings from before it, for redo), so a session edited by hand is refused
//! with a message instead of being changed into something no command produced.

use crate::session::commands::{change_settings, invalidate, settings};
use crate::session::model::{HistoryEntry, Session, Setting};
use crate::{Error, Result};

/// Sets the settings `values` name to their values; a [`Setting::Node`] of a node the
/// session does not have is an error (nothing is changed then).
pub fn restore(s: &mut Session, values: &[Setting]) -> Result<()> {
    for v in values {
        if let Setting::Node(spec) = v {
            if !s.nodes.iter().any(|n| n.name == spec.name) {
                return Err(Error::inconsistent(format!(
                    "the session has no node '{}' to restore",
                    spec.name
                )));
            }
        }
    }
    for v in values {
        match v {
            Setting::Seed(x) => s.seed = *x,
            Setting::Data(x) => s.data = x.clone(),
            Setting::Missing(x) => s.missing = *x,
            Setting::Nodes(x) => s.nodes = x.clone(),
            Setting::Node(spec) => {
                let slot = s
                    .nodes
                    .iter_mut()
                    .find(|n| n.name == spec.name)
                    .ok_or_else(|| Error::unknown("node", spec.name.clone()))?;
                *slot = spec.clone();
            }
            Setting::Split(x) => s.split = x.clone(),
            Setting::Truth(x) => s.truth = x.clone(),
            Setting::Learning(x) => s.learning = x.clone(),
            Setting::Threshold(x) => s.edges.threshold = *x,
            Setting::Presence(x) => s.edges.presence = *x,
            Setting::Forced(x) => s.edges.forced = x.clone(),
            Setting::Forbidden(x) => s.edges.forbidden = x.clone(),
            Setting::Model(x) => s.model = x.clone(),
        }
    }
    Ok(())
}

/// A session holding only the settings of `s` (no results, no history: nothing large is
/// cloned).
fn settings_only(s: &Session) -> Session {
    Session {
        version: s.version,
        name: s.name.clone(),
        seed: s.seed,
        data: s.data.clone(),
        missing: s.missing,
        nodes: s.nodes.clone(),
        split: s.split.clone(),
        truth: s.truth.clone(),
        reference: s.reference.clone(),
        learning: s.learning.clone(),
        edges: s.edges.clone(),
        model: s.model.clone(),
        results: None,
        history: Vec::new(),
        redo: Vec::new(),
    }
}

/// Undoes the last history entry alone (not the entries joined to it): restores the
/// settings it changed, marks the stages its command fed stale (as applying it did) and
/// moves it to the redo branch. Returns the entry.
///
/// Refused, with the session unchanged, when there is nothing to undo, when the entry was
/// written before undo existed (it keeps no old values), or when the settings are not those
/// its command left (the file was edited by hand).
pub fn undo_entry(s: &mut Session) -> Result<HistoryEntry> {
    let Some(entry) = s.history.last().cloned() else {
        return Err(Error::no_data("nothing to undo"));
    };
    let what = entry.command.describe();
    let Some(before) = &entry.before else {
        return Err(Error::no_data(format!(
            "cannot undo '{what}': it was saved by a bnlab without undo, so its old values are unknown"
        )));
    };
    // Applying the command to the restored settings must give the settings now.
    let mut t = settings_only(s);
    restore(&mut t, before)?;
    let consistent =
        change_settings(&mut t, &entry.command).is_ok() && settings(&t).same_as(&settings(s));
    if !consistent {
        return Err(Error::inconsistent(format!(
            "cannot undo '{what}': the settings are not the ones it left (was the session edited by hand?)"
        )));
    }
    restore(s, before)?;
    s.history.pop();
    invalidate(s, entry.command.stale_from());
    s.redo.push(entry.clone());
    Ok(entry)
}

/// Redoes the most recently undone entry alone: applies its command again to the settings
/// it was undone to, marks the stages it feeds stale and moves it back to the history.
/// Returns the entry. Refused, with the session unchanged, when the redo branch is empty or
/// the settings are not those the entry was undone to.
pub fn redo_entry(s: &mut Session) -> Result<HistoryEntry> {
    let Some(entry) = s.redo.last().cloned() else {
        return Err(Error::no_data("nothing to redo"));
    };
    let what = entry.command.describe();
    let Some(before) = &entry.before else {
        return Err(Error::inconsistent(format!(
            "cannot redo '{what}': it keeps no old values"
        )));
    };
    // The settings now must be the ones from before the command: restoring changes nothing.
    let mut t = settings_only(s);
    restore(&mut t, before)?;
    if !settings(&t).same_as(&settings(s)) {
        return Err(Error::inconsistent(format!(
            "cannot redo '{what}': the settings changed since it was undone"
        )));
    }
    // On an error the settings are unchanged.
    change_settings(s, &entry.command)?;
    s.redo.pop();
    invalidate(s, entry.command.stale_from());
    s.history.push(entry.clone());
    Ok(entry)
}

/// Undoes the last user action: the last entry and the entries joined to it, newest first.
/// All or nothing: on an error the session is unchanged.
pub fn undo(s: &mut Session) -> Result<Vec<HistoryEntry>> {
    let mut t = s.clone();
    let mut out = vec![undo_entry(&mut t)?];
    while out.last().is_some_and(|e| e.joined) {
        out.push(undo_entry(&mut t)?);
    }
    *s = t;
    Ok(out)
}

/// Redoes the most recently undone user action: the entry and the entries joined to it, in
/// their order. All or nothing: on an error the session is unchanged.
pub fn redo(s: &mut Session) -> Result<Vec<HistoryEntry>> {
    let mut t = s.clone();
    let mut out = vec![redo_entry(&mut t)?];
    while t.redo.last().is_some_and(|e| e.joined) {
        out.push(redo_entry(&mut t)?);
    }
    *s = t;
    Ok(out)
}

/// The status line's words for undone or redone entries: their descriptions, oldest first,
/// joined by ", ".
pub fn describe(entries: &[HistoryEntry]) -> String {
    let mut d: Vec<String> = entries.iter().map(|e| e.command.describe()).collect();
    if entries.len() > 1 && entries[0].joined {
        // Undone entries come newest first.
        d.reverse();
    }
    d.join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ensemble::Presence;
    use crate::prep::spec::{Columns, Discretize, NodeSpec};
    use crate::session::commands::{apply, Command};
    use crate::session::model::{DataSource, Edges, Results, Split, Stage, Threshold};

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
            nodes: vec![
                NodeSpec::discrete("x"),
                NodeSpec::discrete("y"),
                NodeSpec::continuous("w", Columns::Auto, Discretize::EqualWidth { bins: vec![3] }),
            ],
            split: Some(Split::per_state("x", 5)),
            truth: Some("truth.dot".into()),
            reference: None,
            learning: None,
            edges: Edges::default(),
            model: None,
            results: Some(Results {
                rows: (10, 2),
                threshold: Some(0.5),
                ..Results::default()
            }),
            history: Vec::new(),
            redo: Vec::new(),
        }
    }

    fn w(bins: usize) -> Command {
        Command::SetDiscretization(NodeSpec::continuous(
            "w",
            Columns::Auto,
            Discretize::EqualWidth { bins: vec![bins] },
        ))
    }

    fn commands() -> Vec<Command> {
        vec![
            w(4),
            Command::SetThreshold(Threshold::Value(0.6)),
            Command::SetThreshold(Threshold::Value(0.7)),
            Command::ForceEdge("x".into(), "y".into()),
            Command::SetPresence(Presence::Directed),
            Command::ForbidEdge("x".into(), "y".into()),
            Command::SetSplit(None),
            Command::SetSeed(9),
            w(5),
            Command::SetData {
                path: "b.csv".into(),
                nodes: vec![NodeSpec::discrete("y"), NodeSpec::discrete("v")],
            },
        ]
    }

    /// The session without results, history and redo branch: what undo must give back.
    fn settings_of(s: &Session) -> Session {
        settings_only(s)
    }

    #[test]
    fn undo_walks_back_through_every_setting_and_redo_walks_forward() {
        let mut s = session();
        let mut states = vec![settings_of(&s)];
        for (i, c) in commands().into_iter().enumerate() {
            apply(&mut s, c, &format!("t{i}")).unwrap();
            if s.history.len() == states.len() {
                states.push(settings_of(&s));
            } else {
                // The threshold burst is one entry: its state is the last step's.
                *states.last_mut().unwrap() = settings_of(&s);
            }
        }
        assert_eq!(s.history.len(), 9, "two threshold steps are one entry");
        let done = s.clone();
        for k in (0..s.history.len()).rev() {
            let e = undo(&mut s).unwrap();
            assert_eq!(e.len(), 1);
            assert_eq!(settings_of(&s), states[k], "after undoing {k}");
            assert_eq!(s.history.len(), k);
        }
        assert_eq!(undo(&mut s).unwrap_err().to_string(), "nothing to undo");
        assert_eq!(s.redo.len(), 9);
        // Undoing the node edit marked preparation stale, and so everything.
        assert_eq!(s.results.as_ref().unwrap().stale, Some(Stage::Prepare));
        for k in 1..=done.history.len() {
            redo(&mut s).unwrap();
            assert_eq!(settings_of(&s), states[k], "after redoing {k}");
        }
        assert_eq!(s.history, done.history, "the same entries, times included");
        assert!(s.redo.is_empty());
        assert_eq!(redo(&mut s).unwrap_err().to_string(), "nothing to redo");
    }

    #[test]
    fn the_next_edit_drops_the_redo_branch_and_entries_round_trip_through_ron() {
        let mut s = session();
        apply(&mut s, w(4), "t1").unwrap();
        apply(&mut s, Command::SetSeed(3), "t2").unwrap();
        undo(&mut s).unwrap();
        assert_eq!(s.redo.len(), 1);
        // Saved and read again, the redo branch and the old values are kept.
        let text = crate::session::io::to_ron(&s).unwrap();
        assert!(text.contains("redo: ["), "{text}");
        assert!(text.contains("before: Some([Node("), "{text}");
        let mut read = crate::session::parse("s.ron", &text).unwrap();
        assert_eq!(read, s);
        redo(&mut read).unwrap();
        assert_eq!(read.seed, 3);
        // A new edit ends the branch.
        undo(&mut s).unwrap();
        apply(&mut s, Command::SetPresence(Presence::Directed), "t3").unwrap();
        assert!(s.redo.is_empty());
        assert!(redo(&mut s).is_err());
    }

    /// Found by the random-action test: a burst whose first step set the value already set
    /// changed nothing, so the merged entry kept no old threshold and undoing the burst left
    /// its last value in place.
    #[test]
    fn a_threshold_burst_that_starts_with_no_change_undoes_to_its_start() {
        let mut s = session();
        apply(&mut s, Command::SetSeed(2), "t0").unwrap();
        apply(&mut s, Command::SetThreshold(Threshold::Value(0.5)), "t1").unwrap();
        assert_eq!(s.history[1].before, Some(vec![]), "nothing changed yet");
        apply(&mut s, Command::SetThreshold(Threshold::Value(0.55)), "t2").unwrap();
        apply(&mut s, Command::SetThreshold(Threshold::Value(0.6)), "t3").unwrap();
        assert_eq!(s.history.len(), 2);
        undo(&mut s).unwrap();
        assert_eq!(s.edges.threshold, Threshold::Value(0.5));
        // The entry before can be undone in turn.
        undo(&mut s).unwrap();
        assert_eq!(s.seed, 1);
    }

    #[test]
    fn joined_entries_go_together() {
        let mut s = session();
        apply(&mut s, Command::SetSeed(2), "t1").unwrap();
        apply(&mut s, Command::SetSplit(None), "t2").unwrap();
        apply(&mut s, Command::SetSeed(3), "t2").unwrap();
        s.history.last_mut().unwrap().joined = true;
        let e = undo(&mut s).unwrap();
        assert_eq!(describe(&e), "no test split, seed 3");
        assert_eq!((s.seed, s.split.is_some()), (2, true));
        let e = redo(&mut s).unwrap();
        assert_eq!(describe(&e), "no test split, seed 3");
        assert_eq!((s.seed, s.split.is_none()), (3, true));
        assert_eq!(s.history.len(), 3);
    }

    #[test]
    fn old_entries_and_hand_edited_settings_are_refused_and_leave_the_session() {
        let mut s = session();
        apply(&mut s, Command::SetSeed(2), "t1").unwrap();
        // An entry from a file written before undo: no old values.
        s.history[0].before = None;
        let before = s.clone();
        let e = undo(&mut s).unwrap_err().to_string();
        assert!(e.contains("cannot undo 'seed 2'"), "{e}");
        assert_eq!(s, before);
        // Settings changed behind the history's back.
        let mut s = session();
        apply(&mut s, Command::SetSeed(2), "t1").unwrap();
        s.seed = 7;
        let before = s.clone();
        let e = undo(&mut s).unwrap_err().to_string();
        assert!(e.contains("not the ones it left"), "{e}");
        assert_eq!(s, before);
        // And for redo.
        s.seed = 2;
        undo(&mut s).unwrap();
        s.seed = 5;
        let e = redo(&mut s).unwrap_err().to_string();
        assert!(e.contains("changed since it was undone"), "{e}");
        // A group is all or nothing.
        let mut s = session();
        apply(&mut s, Command::SetSeed(2), "t1").unwrap();
        apply(&mut s, Command::SetSeed(3), "t1").unwrap();
        s.history[1].joined = true;
        s.history[0].before = None;
        let before = s.clone();
        assert!(undo(&mut s).is_err());
        assert_eq!(s, before);
    }

    #[test]
    fn a_setting_of_a_node_that_is_gone_is_an_error() {
        let mut s = session();
        let e = restore(&mut s, &[Setting::Node(NodeSpec::discrete("gone"))]).unwrap_err();
        assert!(e.to_string().contains("no node 'gone'"), "{e}");
    }
}
