//! A finished job's result: it lands in the session's results and the workspace, unless the
//! job is stale (overtaken in the preparation slot, or no longer in `app.running`).

use crate::session::compute::node_results;
use crate::session::model::{fold_mean_sd, Results, Stage};

use super::common::{error, info};
use super::data::data_loaded;
use super::threshold::{refresh_threshold, store_learned};
use crate::tui::action::{JobKind, JobOutput};
use crate::tui::app::{App, Level, PredictionView};

/// Takes the result of job `id` of `kind`.
pub(crate) fn job_done(
    app: &mut App,
    id: u64,
    kind: JobKind,
    out: Result<JobOutput, crate::Error>,
) {
    if kind == JobKind::Prepare {
        // The slot starts the newest waiting request, if any; this result is then stale.
        let (current, next) = app.prepare.finished(id);
        if let Some(next) = next {
            app.pending.push(next);
        }
        if !current {
            return;
        }
    }
    let Some(pos) = app.running.iter().position(|r| r.id == id) else {
        return; // a stale job
    };
    app.running.remove(pos);
    let out = match out {
        Ok(o) => o,
        Err(e) => {
            error(app, format!("{}: {e}", kind.label()));
            return;
        }
    };
    land(app, out);
}

/// Puts a current job's output where it belongs and says so in the status line.
#[expect(
    clippy::too_many_lines,
    reason = "not split yet (issue 31 §8): one match arm per job output"
)]
fn land(app: &mut App, out: JobOutput) {
    match out {
        JobOutput::Prepared {
            table,
            sha256,
            prepared,
            truth,
            views,
        } => {
            // A message from before (e.g. "not prepared yet") is obsolete now; errors of
            // this preparation below are kept over "data ready".
            app.message = None;
            if app
                .session
                .data
                .sha256
                .as_ref()
                .is_some_and(|h| *h != sha256)
            {
                error(
                    app,
                    "the data file changed since the session was computed: learn again in pane 2",
                );
            }
            app.session.data.sha256 = Some(sha256);
            // A session without results has had nothing computed: the later stages are
            // stale until their jobs store them.
            let r = app
                .session
                .results
                .get_or_insert_with(|| Results::stale_from(Stage::Prepare));
            r.computed(Stage::Prepare);
            r.nodes = node_results(&prepared.prep);
            // The fitted preparation goes with the nodes it was fitted for (replay compares
            // it; a stale one made a re-discretized, re-learned session fail `--check`).
            r.prep = Some(prepared.prep.prepared.clone());
            r.test_sha256 = prepared.test_sha256.clone();
            r.rows = (
                prepared.prep.data.rows(),
                prepared.test.as_ref().map_or(0, |t| t.rows()),
            );
            let needs_learning = r.edge_matrix.is_none();
            let warnings = prepared.prep.warnings.clone();
            app.ws.table = Some(table);
            app.ws.prepared = Some(prepared);
            app.ws.truth = truth;
            app.ws.views = views;
            refresh_threshold(app);
            if app.message.as_ref().is_none_or(|m| m.0 != Level::Error) {
                match warnings.first() {
                    Some(w) => error(app, format!("data ready; warning: {w}")),
                    None if needs_learning => info(app, "data ready: learn in pane 2 (Enter)"),
                    None => info(app, "data ready"),
                }
            }
        }
        JobOutput::DataLoaded {
            table,
            sha256,
            stored,
            nodes,
            missing,
        } => data_loaded(app, table, sha256, stored, nodes, missing),
        JobOutput::Learned(learned) => {
            let runs = store_learned(app, learned);
            info(
                app,
                format!(
                    "learned: {} of {} runs; the edge matrix is in pane 3",
                    runs.1, runs.0
                ),
            );
        }
        JobOutput::FitEvaluated {
            fitted,
            summary,
            em,
            confusion,
            baselines,
            cv,
        } => {
            let network = app.session.data.sha256.as_deref().map(|sha| {
                let arcs = crate::session::stored::fitted_arcs(&fitted);
                let fp = crate::session::compute::network_fingerprint(&app.session, sha, &arcs);
                crate::session::stored::StoredNetwork::new(&fitted, fp)
            });
            let r = app
                .session
                .results
                .get_or_insert_with(|| Results::stale_from(Stage::Prepare));
            r.computed(Stage::Fit);
            r.computed(Stage::Evaluate);
            r.parameters = Some(summary);
            // EM's trace (`missing: Em`; `None` otherwise), as replay stores it.
            r.em = em.map(|t| *t);
            // The fitted network, for predict and export without the training file.
            r.network = network;
            r.baselines = baselines;
            let acc = confusion.as_ref().map(|c| c.accuracy());
            r.confusion = confusion.as_ref().map(Into::into);
            let folds = cv.as_ref().map(|c| (c.folds.len(), fold_mean_sd(&c.folds)));
            r.cv = cv;
            app.ws.fitted = Some(fitted);
            app.dirty = true;
            match (acc, folds) {
                (Some(a), Some((k, (mean, sd)))) => info(
                    app,
                    format!(
                        "cross-validated, {k} folds: {:.1}% ± {:.1} per fold, \
                         {:.1}% pooled",
                        100.0 * mean,
                        100.0 * sd,
                        100.0 * a
                    ),
                ),
                (Some(a), None) => info(app, format!("evaluated: accuracy {:.1}%", 100.0 * a)),
                (None, _) => info(
                    app,
                    "fitted; no test split to evaluate on: choose the node to split by above",
                ),
            }
        }
        JobOutput::Predicted { path, prediction } => {
            let mut m = format!(
                "predicted {} rows of {}",
                prediction.posteriors.len(),
                path.display()
            );
            if let Some(c) = &prediction.confusion {
                m.push_str(&format!(": accuracy {:.1}%", 100.0 * c.accuracy()));
            }
            m.push_str(" (w saves, Esc back)");
            let warning = prediction.warnings.first().cloned();
            app.confusion.prediction = Some(PredictionView {
                source: path,
                prediction,
                scroll: 0,
                saved: None,
            });
            match warning {
                Some(w) => error(app, format!("{m}; warning: {w}")),
                None => info(app, m),
            }
        }
        // Layouts land in the DAG pane's cache (`update` routes them to `dag::layout_done`).
        JobOutput::LaidOut { .. } => {}
    }
}
