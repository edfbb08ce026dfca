//! The Nodes pane: moving through the nodes and editing the selected node's spec as a draft
//! (the editing rules are `NodeSpec`'s, in `prep::spec`); Enter applies the draft.

use crate::prep::spec::{parse_boundaries, parse_pca_components, parse_pca_variance, NodeSpec};
use crate::session::commands::Command;

use crate::tui::action::Action;
use crate::tui::action::PromptKind;
use crate::tui::app::{App, Plot};
use crate::tui::ops::common::{command, error, info, start_prepare};
use crate::tui::ops::prompt::known_dims;
use crate::Error;

/// The error of an edit with no node to edit.
const NO_NODE: &str = "no node selected (o opens a data file)";

/// Applies `edit` to the selected node's draft; the draft goes when the result equals the
/// applied spec.
fn try_edit_node(
    app: &mut App,
    edit: impl FnOnce(&mut NodeSpec) -> crate::Result<()>,
) -> crate::Result<()> {
    let Some(mut spec) = app.node_draft() else {
        return Err(Error::no_data(NO_NODE));
    };
    edit(&mut spec)?;
    let same = app.session.nodes.get(app.nodes.selected) == Some(&spec);
    app.nodes.draft = (!same).then_some(spec);
    Ok(())
}

fn edit_node(app: &mut App, edit: impl FnOnce(&mut NodeSpec) -> crate::Result<()>) {
    if let Err(m) = try_edit_node(app, edit) {
        error(app, m);
    }
}

/// Handles an action of the Nodes pane.
pub(crate) fn node_action(app: &mut App, a: &Action) {
    match a {
        Action::Up => {
            app.nodes.selected = app.nodes.selected.saturating_sub(1);
            app.nodes.draft = None;
        }
        Action::Down => {
            app.nodes.selected =
                (app.nodes.selected + 1).min(app.session.nodes.len().saturating_sub(1));
            app.nodes.draft = None;
        }
        Action::FindNext => crate::tui::ops::find::find_next(app, &NODE_LIST),
        Action::CycleMethod => edit_node(app, NodeSpec::cycle_discretizer),
        Action::More => edit_node(app, |s| s.step_states(true)),
        Action::Less => edit_node(app, |s| s.step_states(false)),
        Action::TogglePca => edit_node(app, NodeSpec::toggle_pca),
        Action::PcaMore => edit_node(app, |s| s.step_pca(true)),
        Action::PcaLess => edit_node(app, |s| s.step_pca(false)),
        Action::ToggleSoft => edit_node(app, NodeSpec::toggle_soft),
        Action::SoftMore => edit_node(app, |s| s.step_soft(true)),
        Action::SoftLess => edit_node(app, |s| s.step_soft(false)),
        Action::ToggleScale => edit_node(app, NodeSpec::toggle_pca_scale),
        Action::Apply => match app.nodes.draft.take() {
            Some(spec) => {
                if command(app, Command::SetDiscretization(spec)) {
                    app.ws.dag = None;
                    app.ws.fitted = None;
                    start_prepare(app);
                }
            }
            None => info(app, "no edits to apply"),
        },
        Action::Revert => {
            app.nodes.draft = None;
            info(app, "edits dropped");
        }
        Action::CyclePlot => {
            app.nodes.plot = match app.nodes.plot {
                Plot::Counts => Plot::Histogram,
                Plot::Histogram => Plot::Scatter,
                Plot::Scatter => Plot::Counts,
            }
        }
        _ => {}
    }
}

/// Sets typed manual boundaries on the selected node's draft (one list, or one per known
/// dimension). A refused text is a parameter error ([`crate::ParamError`]: the parser's,
/// the node spec's check, or the count of lists), so that the prompt points at it.
pub(crate) fn set_boundaries(app: &mut App, text: &str) -> crate::Result<()> {
    let boundaries = parse_boundaries(text)?;
    let Some(mut spec) = app.node_draft() else {
        return Err(Error::no_data(NO_NODE));
    };
    if let Some(d) = known_dims(app, &spec) {
        if boundaries.len() != 1 && boundaries.len() != d {
            return Err(Error::param(
                "",
                "boundaries",
                format!(
                    "'{text}' ({} lists)",
                    boundaries.len()
                ),
                format!(
                    "1 list (for all) or {d} separated by ';': {} has {d} dimension{} after reduction",
                    spec.name,
                    if d == 1 { "" } else { "s" }
                ),
            ));
        }
    }
    spec.set_boundaries(boundaries)?;
    let same = app.session.nodes.get(app.nodes.selected) == Some(&spec);
    app.nodes.draft = (!same).then_some(spec);
    info(app, "boundaries set: Enter applies");
    Ok(())
}

/// Sets a typed PCA variance share or number of components on the selected node's draft; a
/// refused value is the parser's parameter error, so that the prompt points at it.
pub(crate) fn set_pca(app: &mut App, kind: PromptKind, text: &str) -> crate::Result<()> {
    let (variance, components) = if kind == PromptKind::PcaVariance {
        (Some(parse_pca_variance(text)?), None)
    } else {
        (None, Some(parse_pca_components(text)?))
    };
    try_edit_node(app, |s| s.set_pca(variance, components))?;
    info(app, "PCA set: Enter applies");
    Ok(())
}

/// The Nodes pane's list for `/` and `n`: the session's nodes; moving to another node drops
/// its unapplied edits, as ↑↓ do.
pub(crate) static NODE_LIST: crate::tui::ops::find::NodeList = crate::tui::ops::find::NodeList {
    list: |app| {
        Some((
            app.session.nodes.iter().map(|n| n.name.clone()).collect(),
            app.nodes.selected,
        ))
    },
    select: |app, i| {
        if app.nodes.selected != i {
            app.nodes.selected = i;
            app.nodes.draft = None;
        }
    },
};
