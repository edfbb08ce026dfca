//! The thresholded DAG of the current edge matrix, threshold and edits, recomputed in
//! `update` itself (it is cheap) whenever one of them changes.

use crate::ensemble::threshold_dag_with;
use crate::session::compute;
use crate::session::model::Results;

use super::common::error;
use crate::tui::app::App;

/// Recomputes the DAG from the edge matrix, the threshold and the edits (cheap: the score
/// needs one pass over the families). Without prepared data only the DAG is computed.
pub(super) fn refresh_threshold(app: &mut App) {
    app.ws.fitted = None;
    let Some(matrix) = app.edge_matrix().cloned() else {
        app.ws.dag = None;
        return;
    };
    let names = matrix.names.clone();
    let arcs = |v: &[(usize, usize)]| -> Vec<(String, String)> {
        v.iter()
            .map(|&(a, b)| (names[a].clone(), names[b].clone()))
            .collect()
    };
    let outcome = match &app.ws.prepared {
        Some(p) if p.prep.data.names() == names.as_slice() => {
            compute::threshold_stage(&app.session, &p.prep.data, &matrix, app.ws.truth.as_ref())
                .map(|o| (o.threshold, o.dag, o.skipped, Some(o.score), o.shd))
        }
        _ => {
            let t = compute::threshold_value(&app.session, &matrix);
            let idx = |v: &[(String, String)]| -> Vec<(usize, usize)> {
                v.iter()
                    .filter_map(|(a, b)| {
                        Some((
                            names.iter().position(|x| x == a)?,
                            names.iter().position(|x| x == b)?,
                        ))
                    })
                    .collect()
            };
            threshold_dag_with(
                &matrix.share,
                t,
                app.session.edges.presence,
                &idx(&app.session.edges.forced),
                &idx(&app.session.edges.forbidden),
                &names,
            )
            .map(|th| (t, th.dag, th.skipped, None, None))
        }
    };
    match outcome {
        Ok((t, dag, skipped, score, shd)) => {
            let r = app.session.results.get_or_insert_with(Results::default);
            r.threshold = Some(t);
            r.dag = arcs(&dag.edges());
            r.skipped = arcs(&skipped);
            r.score = score;
            r.shd = shd;
            app.ws.dag = Some(dag);
            super::reference::sync_reference(app);
        }
        Err(e) => {
            app.ws.dag = None;
            error(app, e.to_string());
        }
    }
}

/// Stores a learning result (from a job or imported SLURM parts) as the session's edge
/// matrix, keeps the Edges cursor inside it and recomputes the thresholded DAG; returns the
/// runs (planned, finished) for the status message.
pub(super) fn store_learned(app: &mut App, learned: compute::Learned) -> (usize, usize) {
    let compute::Learned {
        matrix,
        runs,
        finished_runs,
    } = learned;
    let n = matrix.n();
    let r = app.session.results.get_or_insert_with(Results::default);
    r.edge_matrix = Some(matrix);
    r.runs = runs;
    r.finished_runs = finished_runs;
    app.edges.row = app.edges.row.min(n.saturating_sub(1));
    app.edges.col = app.edges.col.min(n.saturating_sub(1));
    app.dirty = true;
    refresh_threshold(app);
    runs
}
