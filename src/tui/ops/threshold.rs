//! The thresholded DAG of the current edge matrix, threshold and edits, recomputed in
//! `update` itself (it is cheap) whenever one of them changes. With `missing: Em` the DAG's
//! score is on the soft completion of EM's fit of the DAG, one EM fit per change (cheap on
//! the small data the TUI is used with; a long EM would hold the frame).

use crate::session::commands::invalidate;
use crate::session::compute;
use crate::session::model::{Results, Stage};

use super::common::error;
use crate::tui::app::App;

/// Recomputes the DAG from the edge matrix, the threshold and the edits (cheap: the score
/// needs one pass over the families, or with `missing: Em` one EM fit) and stores the threshold stage's results. Without
/// prepared data (a preparation still running) the score cannot be computed: the DAG is
/// then drawn from the matrix alone and nothing is stored, so the stored results keep the
/// rule of stale stages (the preparation's end refreshes again).
pub(crate) fn refresh_threshold(app: &mut App) {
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
    let prepared = app
        .ws
        .prepared
        .clone()
        .filter(|p| p.prep.data.names() == names.as_slice());
    let Some(p) = prepared else {
        // The DAG from the matrix alone, through the session's one threshold step: an edit
        // naming a node the matrix lacks is shown as an error, never dropped.
        match compute::session_threshold(&app.session, &names, &matrix, None) {
            Ok(o) => app.ws.dag = Some(o.thresholded.dag),
            Err(e) => {
                app.ws.dag = None;
                error(app, e.to_string());
            }
        }
        return;
    };
    // With `missing: Em` the score is on the soft completion of EM's fit of the DAG (the
    // session's threshold stage with the training rows' missing flags).
    let (data, missing) = (&p.prep.data, &p.prep.missing);
    match compute::threshold_stage_with(&app.session, data, missing, &matrix, app.ws.truth.as_ref())
    {
        Ok(o) => {
            let r = app.session.results.get_or_insert_with(Results::default);
            r.computed(Stage::Threshold);
            r.threshold = Some(o.threshold);
            r.dag = arcs(&o.dag.edges());
            r.skipped = arcs(&o.skipped);
            r.score = Some(o.score);
            r.shd = o.shd;
            app.ws.dag = Some(o.dag);
            super::reference::sync_reference(app);
        }
        Err(e) => {
            // The stage cannot be computed from these settings: its results are stale.
            invalidate(&mut app.session, Stage::Threshold);
            app.ws.dag = None;
            error(app, e.to_string());
        }
    }
}

/// Stores a learning result (from a job or imported SLURM parts) as the session's edge
/// matrix, keeps the Edges cursor inside it and recomputes the thresholded DAG; returns the
/// runs (planned, finished) for the status message.
pub(crate) fn store_learned(app: &mut App, learned: compute::Learned) -> (usize, usize) {
    let compute::Learned {
        matrix,
        runs,
        finished_runs,
    } = learned;
    let n = matrix.n();
    let r = app
        .session
        .results
        .get_or_insert_with(|| Results::stale_from(Stage::Prepare));
    r.computed(Stage::Learn);
    r.edge_matrix = Some(matrix);
    r.runs = runs;
    r.finished_runs = finished_runs;
    app.edges.row = app.edges.row.min(n.saturating_sub(1));
    app.edges.col = app.edges.col.min(n.saturating_sub(1));
    app.dirty = true;
    refresh_threshold(app);
    runs
}
