//! The DAG pane: stepping through the drawing and exporting the DAG (DOT) or the fitted
//! network (BIF).

use std::path::Path;

use super::common::info;
use super::prompt::start_prompt;
use crate::tui::action::Action;
use crate::tui::action::PromptKind;
use crate::tui::app::App;

/// The DAG's node names (the edge matrix's).
fn dag_names(app: &App) -> Option<Vec<String>> {
    app.matrix_names().map(<[String]>::to_vec)
}

/// Writes an export to the path the user gave.
fn export(app: &mut App, path: &Path, text: String) -> Result<(), String> {
    if path.as_os_str().is_empty() {
        return Err("give a file to write (Esc cancels)".into());
    }
    crate::io_util::write_string_atomic(path, &text).map_err(|e| e.to_string())?;
    info(app, format!("wrote {}", path.display()));
    Ok(())
}

/// Writes the DAG as DOT (edge labels are the shares) to `path`.
pub(super) fn export_dot(app: &mut App, path: &Path) -> Result<(), String> {
    let (Some(dag), Some(names)) = (app.ws.dag.as_ref(), dag_names(app)) else {
        return Err("no DAG yet: learn in pane 2 (Enter)".into());
    };
    let share = app.edge_matrix().map(|m| &m.share[..]);
    let text = crate::ensemble::threshold::dot_with_shares(&app.session.name, &names, dag, share);
    export(app, path, text)
}

/// Writes the fitted network to `path`: BIF, or the mixed-network RON when some node is
/// Gaussian (BIF cannot hold them; a `.bif` path then gets a `.ron` extension).
pub(super) fn export_bif(app: &mut App, path: &Path) -> Result<(), String> {
    let Some(f) = &app.ws.fitted else {
        return Err("no fitted network: press e in pane 5 first".into());
    };
    let (text, ext) = f.to_file().map_err(|e| e.to_string())?;
    let path = if ext == "ron" && path.extension().is_some_and(|e| e == "bif") {
        path.with_extension("ron")
    } else {
        path.to_path_buf()
    };
    export(app, &path, text)
}

/// Handles an action of the DAG pane.
pub(super) fn dag_action(app: &mut App, a: &Action) {
    match a {
        Action::Up | Action::Down | Action::Left | Action::Right => {
            // Step through the drawing in reading order (layer by layer, left to right).
            let (Some(dag), Some(names)) = (app.ws.dag.as_ref(), dag_names(app)) else {
                return;
            };
            let lay = crate::tui::panes::dag::cached_layout(app, dag, &names);
            let order = crate::tui::panes::dag::reading_order(&lay);
            let pos = order
                .iter()
                .position(|&v| v == app.dag.selected)
                .unwrap_or(0);
            let next = if matches!(a, Action::Up | Action::Left) {
                pos.saturating_sub(1)
            } else {
                (pos + 1).min(order.len().saturating_sub(1))
            };
            app.dag.selected = order.get(next).copied().unwrap_or(0);
        }
        // Both ask for the file, with NAME.dag.dot / NAME.bif next to the session as default.
        Action::ExportDot => start_prompt(app, PromptKind::ExportDot),
        Action::ExportBif => start_prompt(app, PromptKind::ExportBif),
        _ => {}
    }
}
