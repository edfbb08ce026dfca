//! `/` finds a node by name in the focused pane's node list, `n` the next match: one piece
//! for every pane that lists nodes (the Nodes pane's nodes, the edge matrix's rows, the
//! DAG's nodes). A pane takes
//! part by giving its names and current selection ([`list`]) and taking the found index
//! ([`select`]).
//!
//! Matching ignores case; exact names come first, then names that start with the text,
//! then names that contain it, each group in the pane's order. Searching again from a match
//! (`n`, `/` and Enter on an empty text, or the same text again) goes to the next match,
//! wrapping around.

use crate::Error;

use super::common::{error, info};
use crate::tui::action::Pane;
use crate::tui::app::App;

/// The indices of `names` that match `text`, best first (see the module doc).
pub(crate) fn matches(names: &[String], text: &str) -> Vec<usize> {
    let t = text.to_lowercase();
    let lower: Vec<String> = names.iter().map(|n| n.to_lowercase()).collect();
    let mut out: Vec<usize> = (0..names.len()).filter(|&i| lower[i] == t).collect();
    out.extend((0..names.len()).filter(|&i| lower[i] != t && lower[i].starts_with(&t)));
    out.extend((0..names.len()).filter(|&i| !lower[i].starts_with(&t) && lower[i].contains(&t)));
    out
}

/// The focused pane's node names and selected index, if it lists nodes.
fn list(app: &App) -> Option<(Vec<String>, usize)> {
    match app.pane {
        Pane::Nodes => Some((
            app.session.nodes.iter().map(|n| n.name.clone()).collect(),
            app.nodes.selected,
        )),
        Pane::Dag => app
            .ws
            .dag
            .as_ref()
            .and(app.matrix_names())
            .map(|n| (n.to_vec(), app.dag.selected)),
        // The edge matrix's rows (the cursor's "from" node).
        Pane::Edges => app.matrix_names().map(|n| (n.to_vec(), app.edges.row)),
        _ => None,
    }
}

/// Selects node `i` of the focused pane's list.
fn select(app: &mut App, i: usize) {
    match app.pane {
        // Moving to another node drops its unapplied edits, as ↑↓ do.
        Pane::Nodes if app.nodes.selected != i => {
            app.nodes.selected = i;
            app.nodes.draft = None;
        }
        Pane::Dag => {
            app.dag.selected = i;
            app.dag.pan = None;
        }
        Pane::Edges => app.edges.row = i,
        _ => {}
    }
}

/// Finds `text` from the current selection: the first match, or the one after the selection
/// when the selection matches already. An empty text finds the last search again; with none,
/// or with no match, it is an error (the prompt stays open).
pub(crate) fn find(app: &mut App, text: &str) -> crate::Result<()> {
    let text = match (text.is_empty(), app.find.clone()) {
        (false, _) => text.to_string(),
        (true, Some(last)) => last,
        (true, None) => {
            return Err(Error::bad_param(
                "type a node name or part of it (Esc cancels)",
            ))
        }
    };
    let text = text.as_str();
    let Some((names, cur)) = list(app) else {
        return Err(Error::no_data("this pane lists no nodes"));
    };
    let found = matches(&names, text);
    if found.is_empty() {
        return Err(Error::no_data(format!("no node matches '{text}'")));
    }
    app.find = Some(text.to_string());
    let k = found
        .iter()
        .position(|&i| i == cur)
        .map_or(0, |k| (k + 1) % found.len());
    select(app, found[k]);
    let more = if found.len() > 1 {
        format!(" (match {} of {}; n: next)", k + 1, found.len())
    } else {
        String::new()
    };
    info(app, format!("found {}{more}", names[found[k]]));
    Ok(())
}

/// `n`: the next match of the last search.
pub(crate) fn find_next(app: &mut App) {
    let Some(text) = app.find.clone() else {
        error(app, "nothing to find again: / finds a node");
        return;
    };
    if let Err(m) = find(app, &text) {
        error(app, m);
    }
}

#[cfg(test)]
mod tests {
    use super::matches;

    #[test]
    fn exact_then_prefix_then_contains_in_list_order() {
        let names: Vec<String> = ["CO", "HRBP", "Cond", "HR", "SCORE", "hr2"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        assert_eq!(matches(&names, "hr"), vec![3, 1, 5]);
        assert_eq!(matches(&names, "co"), vec![0, 2, 4]);
        assert_eq!(matches(&names, "xyz"), Vec::<usize>::new());
    }
}
