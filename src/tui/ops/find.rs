//! `/` finds a node by name in the focused pane's node list, `n` the next match: one piece
//! for every pane that lists nodes (the Nodes pane's nodes, the edge matrix's rows, the
//! DAG's nodes). A pane takes
//! part by giving its [`NodeList`] (its names and current selection, and how it takes the
//! found index) from its `Pane::node_list`; this module names no pane.
//!
//! Matching ignores case; exact names come first, then names that start with the text,
//! then names that contain it, each group in the pane's order. Searching again from a match
//! (`n`, `/` and Enter on an empty text, or the same text again) goes to the next match,
//! wrapping around.

use crate::Error;

use super::common::{error, info};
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

/// A pane's listed node names and the selected index among them.
pub type Listed = (Vec<String>, usize);

/// A pane's node list for `/` and `n` (its [`crate::tui::panes::Pane::node_list`]): its
/// node names and selected index, if it has them now, and how it selects a found node.
#[derive(Debug)]
pub struct NodeList {
    /// The names and the selected index (`None`: nothing listed yet).
    pub list: fn(&App) -> Option<Listed>,
    /// Selects node `i` of the list.
    pub select: fn(&mut App, usize),
}

/// Finds `text` from the current selection: the first match, or the one after the selection
/// when the selection matches already. An empty text finds the last search again; with none,
/// or with no match, it is an error (the prompt stays open). `nodes` is the focused pane's
/// list (`None`: it lists no nodes).
pub(crate) fn find(app: &mut App, text: &str, nodes: Option<&NodeList>) -> crate::Result<()> {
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
    let Some((names, cur)) = nodes.and_then(|n| (n.list)(app)) else {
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
    if let Some(n) = nodes {
        (n.select)(app, found[k]);
    }
    let more = if found.len() > 1 {
        format!(" (match {} of {}; n: next)", k + 1, found.len())
    } else {
        String::new()
    };
    info(app, format!("found {}{more}", names[found[k]]));
    Ok(())
}

/// `n`: the next match of the last search in the pane's list `nodes`.
pub(crate) fn find_next(app: &mut App, nodes: &NodeList) {
    let Some(text) = app.find.clone() else {
        error(app, "nothing to find again: / finds a node");
        return;
    };
    if let Err(m) = find(app, &text, Some(nodes)) {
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
