//! The DAG pane: stepping through the drawing, panning, zoom and focus, the reference to
//! compare with (`reference.rs`), finding a node (`find.rs`), and exporting the DAG (DOT)
//! or the fitted network (BIF).

use std::path::Path;

use crate::tui::action::Action;
use crate::tui::action::{JobKind, JobOutput, PromptKind};
use crate::tui::app::{App, DagZoom};
use crate::tui::jobs::JobRequest;
use crate::tui::ops::common::{error, info};
use crate::tui::ops::find::find_next;
use crate::tui::ops::prompt::{no_fit_message, start_prompt};
use crate::tui::ops::reference::next_reference;
use crate::Error;

/// The DAG's node names (the edge matrix's).
fn dag_names(app: &App) -> Option<Vec<String>> {
    app.matrix_names().map(<[String]>::to_vec)
}

/// Writes an export to the path the user gave.
fn export(app: &mut App, path: &Path, text: String) -> crate::Result<()> {
    if path.as_os_str().is_empty() {
        return Err(Error::bad_param("give a file to write (Esc cancels)"));
    }
    crate::tui::ops::common::refuse_own_files(app, path)?;
    crate::io_util::write_string_atomic(path, &text)?;
    info(app, format!("wrote {}", path.display()));
    Ok(())
}

/// Writes the DAG as DOT (edge labels are the shares) to `path`.
pub(crate) fn export_dot(app: &mut App, path: &Path) -> crate::Result<()> {
    let (Some(dag), Some(names)) = (app.ws.dag.as_ref(), dag_names(app)) else {
        return Err(Error::no_data(crate::tui::ops::reference::NO_DAG));
    };
    let share = app.edge_matrix().map(|m| &m.share[..]);
    let text = crate::ensemble::threshold::dot_with_shares(&app.session.name, &names, dag, share);
    export(app, path, text)
}

/// Writes the fitted network to `path`: BIF, or the mixed-network RON when some node is
/// Gaussian (BIF cannot hold them; a `.bif` path then gets a `.ron` extension).
pub(crate) fn export_bif(app: &mut App, path: &Path) -> crate::Result<()> {
    let Some(f) = &app.ws.fitted else {
        return Err(Error::no_data(no_fit_message(app)));
    };
    let (text, ext) = f.to_file()?;
    let path = if ext == "ron" && path.extension().is_some_and(|e| e == "bif") {
        path.with_extension("ron")
    } else {
        path.to_path_buf()
    };
    export(app, &path, text)
}

/// Queues the layout the DAG pane asked for ([`crate::tui::app::LayoutCache::wanted`]) as a
/// job, unless a layout job runs (it is queued when that one lands). The event loop's tick
/// calls it, after the frame that asked.
pub(crate) fn queue_layout(app: &mut App) {
    let wanted = {
        let mut cache = app.dag.layout.borrow_mut();
        if cache.running.is_some() {
            return;
        }
        cache.wanted.take()
    };
    let Some((graph, labels, spacing)) = wanted else {
        return;
    };
    let id = app.next_id;
    app.next_id += 1;
    let key = (labels.clone(), graph.edges(), spacing);
    app.dag.layout.borrow_mut().running = Some((id, key));
    app.pending.push(JobRequest::Layout {
        id,
        graph,
        labels,
        spacing,
    });
}

/// A layout job ended: its layout is the newest (kept whatever the pane shows now: the
/// cache compares what it was laid out for), and a layout asked for meanwhile is queued.
pub(crate) fn layout_done(app: &mut App, id: u64, out: Result<JobOutput, crate::Error>) {
    {
        let mut cache = app.dag.layout.borrow_mut();
        if cache.running.as_ref().is_some_and(|(r, _)| *r == id) {
            cache.running = None;
        }
        match out {
            Ok(JobOutput::LaidOut { key, layout }) => cache.done = Some((key, layout)),
            Ok(_) => {}
            Err(e) => {
                drop(cache);
                error(app, format!("{}: {e}", JobKind::Layout.label()));
            }
        }
    }
    queue_layout(app);
}

/// The view's size when the pane has not been drawn yet (the DAG pane at 80x24).
const VIEW: (usize, usize) = (78, 16);

/// Moves the view `(dx, dy)` steps (a quarter of the view each) from where it is, the
/// selection staying; the view stays inside the drawing.
fn pan(app: &mut App, dx: i32, dy: i32) {
    let (Some(dag), Some(names)) = (app.ws.dag.as_ref(), dag_names(app)) else {
        return;
    };
    let sc = crate::tui::panes::dag::scene(app, dag, &names);
    let (vw, vh) = app.dag.viewport.get().map_or(VIEW, |v| (v.w, v.h));
    let (x, y) = crate::tui::panes::dag::view_origin(app, &sc, vw, vh);
    let (w, h) = (sc.layout.width.max(1), sc.layout.height.max(1));
    let to = |p: usize, d: i32, len: usize, total: usize| -> usize {
        let step = (len / 4).max(1) as i64;
        (p as i64 + d as i64 * step).clamp(0, total.saturating_sub(len) as i64) as usize
    };
    let next = (to(x, dx, vw, w), to(y, dy, vh, h));
    if next == (x, y) {
        info(app, "the view is at the edge of the drawing");
    }
    app.dag.pan = Some(next);
}

/// Handles an action of the DAG pane.
pub(crate) fn dag_action(app: &mut App, a: &Action) {
    match a {
        Action::Up | Action::Down | Action::Left | Action::Right => {
            // Step through the drawing in reading order (layer by layer, left to right); the
            // view follows the selection again. In the focus mode the focus moves with it.
            let (Some(dag), Some(names)) = (app.ws.dag.as_ref(), dag_names(app)) else {
                return;
            };
            let sc = crate::tui::panes::dag::scene(app, dag, &names);
            let order = crate::tui::panes::dag::reading_order(&sc.layout);
            let pos = order.iter().position(|&v| v == sc.selected).unwrap_or(0);
            let next = if matches!(a, Action::Up | Action::Left) {
                pos.saturating_sub(1)
            } else {
                (pos + 1).min(order.len().saturating_sub(1))
            };
            app.dag.selected = order
                .get(next)
                .and_then(|&v| sc.nodes.get(v))
                .copied()
                .unwrap_or(0);
            app.dag.pan = None;
        }
        Action::Pan(dx, dy) => pan(app, *dx, *dy),
        Action::CenterView => {
            app.dag.pan = None;
            info(app, "the view follows the selection");
        }
        Action::ToggleZoom => {
            app.dag.zoom = match app.dag.zoom {
                DagZoom::Normal => DagZoom::Compact,
                DagZoom::Compact => DagZoom::Normal,
            };
            app.dag.pan = None;
            info(
                app,
                match app.dag.zoom {
                    DagZoom::Compact => "compact: names cut, layers closer (z: normal)",
                    DagZoom::Normal => "normal zoom: whole names (z: compact)",
                },
            );
        }
        Action::ToggleFocus => {
            app.dag.focus = !app.dag.focus;
            app.dag.pan = None;
            info(
                app,
                if app.dag.focus {
                    "focus: the selected node and its Markov blanket (f: every node)"
                } else {
                    "every node (f: focus on the selected node)"
                },
            );
        }
        Action::NextReference => next_reference(app),
        Action::FindNext => find_next(app, &NODE_LIST),
        // Both ask for the file, with NAME.dag.dot / NAME.bif next to the session as default.
        Action::ExportDot => start_prompt(app, PromptKind::ExportDot),
        Action::ExportBif => start_prompt(app, PromptKind::ExportBif),
        _ => {}
    }
}

/// The DAG pane's list for `/` and `n`: the DAG's nodes, once there is a DAG; selecting one
/// ends panning.
pub(crate) static NODE_LIST: crate::tui::ops::find::NodeList = crate::tui::ops::find::NodeList {
    list: |app| {
        app.ws
            .dag
            .as_ref()
            .and(app.matrix_names())
            .map(|n| (n.to_vec(), app.dag.selected))
    },
    select: |app, i| {
        app.dag.selected = i;
        app.dag.pan = None;
    },
};
