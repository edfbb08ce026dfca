//! Replay: recompute a session's results from its settings and compare with the cached ones.
//!
//! Discrete results (states, counts, arcs, SHD) must match exactly; floating-point results
//! (shares, scores, log-likelihoods, posteriors) within 1e-9 relative.

use crate::session::model::Results;

/// Relative tolerance for floats.
pub const REL_TOL: f64 = 1e-9;

fn close(a: f64, b: f64) -> bool {
    a == b || (a - b).abs() <= REL_TOL * a.abs().max(b.abs()) || (a - b).abs() < 1e-300
}

fn cmp_f(out: &mut Vec<String>, what: &str, a: Option<f64>, b: Option<f64>) {
    match (a, b) {
        (Some(x), Some(y)) if !close(x, y) => {
            out.push(format!("{what}: stored {x} but recomputed {y}"))
        }
        (Some(_), None) => out.push(one_side(what, true)),
        (None, Some(_)) => out.push(one_side(what, false)),
        _ => {}
    }
}

/// The message for a result only one side has.
fn one_side(what: &str, stored: bool) -> String {
    if stored {
        format!("{what}: stored but not recomputed")
    } else {
        format!("{what}: recomputed but not stored")
    }
}

fn cmp_eq<T: PartialEq + std::fmt::Debug>(out: &mut Vec<String>, what: &str, a: &T, b: &T) {
    if a != b {
        out.push(format!("{what}: stored {a:?} but recomputed {b:?}"));
    }
}

/// The differences between stored results `a` and recomputed results `b`, in words.
pub fn differences(a: &Results, b: &Results) -> Vec<String> {
    let mut out = Vec::new();
    cmp_eq(&mut out, "prepared nodes", &a.nodes, &b.nodes);
    cmp_eq(&mut out, "training/test rows", &a.rows, &b.rows);
    cmp_eq(&mut out, "runs (planned, finished)", &a.runs, &b.runs);
    cmp_eq(
        &mut out,
        "finished runs",
        &a.finished_runs,
        &b.finished_runs,
    );
    edge_matrix_differences(&mut out, a, b);
    cmp_f(&mut out, "threshold", a.threshold, b.threshold);
    let sorted = |v: &Vec<(String, String)>| {
        let mut v = v.clone();
        v.sort();
        v
    };
    cmp_eq(&mut out, "DAG arcs", &sorted(&a.dag), &sorted(&b.dag));
    cmp_eq(
        &mut out,
        "skipped arcs",
        &sorted(&a.skipped),
        &sorted(&b.skipped),
    );
    cmp_f(&mut out, "DAG score", a.score, b.score);
    cmp_eq(&mut out, "SHD", &a.shd, &b.shd);
    parameter_differences(&mut out, a, b);
    confusion_differences(&mut out, a, b);
    preparation_and_baseline_differences(&mut out, a, b);
    // Cross-validation's per-fold scores and a test file's hash.
    out.extend(crate::session::cv::differences(a, b));
    out
}

/// The edge matrix: nodes and shape, shares within [`REL_TOL`], support counts and runs.
fn edge_matrix_differences(out: &mut Vec<String>, a: &Results, b: &Results) {
    match (&a.edge_matrix, &b.edge_matrix) {
        (Some(x), Some(y)) => {
            let square = |m: &crate::ensemble::EdgeMatrix| {
                let n = m.names.len();
                m.share.len() == n && m.share.iter().all(|r| r.len() == n)
            };
            if x.names != y.names || !square(x) || !square(y) {
                out.push(
                    "edge matrix: different nodes (or a share matrix that is not square)".into(),
                );
            } else {
                let mut bad = 0;
                let mut first = None;
                for i in 0..x.share.len() {
                    for j in 0..x.share.len() {
                        if !close(x.share[i][j], y.share[i][j]) {
                            bad += 1;
                            first.get_or_insert((i, j));
                        }
                    }
                }
                if let Some((i, j)) = first {
                    out.push(format!(
                        "edge matrix: {bad} cells differ, e.g. {} -> {}: stored {} but recomputed {}",
                        x.names[i], x.names[j], x.share[i][j], y.share[i][j]
                    ));
                }
                if x.support != y.support {
                    let n = x.share.len();
                    let cells =
                        (0..n)
                            .flat_map(|i| (0..n).map(move |j| (i, j)))
                            .filter(|&(i, j)| {
                                x.support.get(i).and_then(|r| r.get(j))
                                    != y.support.get(i).and_then(|r| r.get(j))
                            });
                    let bad = cells.clone().count();
                    match cells.clone().next() {
                        Some((i, j)) => out.push(format!(
                            "edge matrix support: {bad} cells differ, e.g. {} -> {}: stored {:?} but recomputed {:?}",
                            x.names[i],
                            x.names[j],
                            x.support.get(i).and_then(|r| r.get(j)),
                            y.support.get(i).and_then(|r| r.get(j))
                        )),
                        None => out.push("edge matrix support: different shapes".into()),
                    }
                }
                cmp_eq(out, "edge matrix runs", &x.runs, &y.runs);
            }
        }
        (None, None) => {}
        (x, _) => out.push(one_side("edge matrix", x.is_some())),
    }
}

/// The fitted parameters' summary.
fn parameter_differences(out: &mut Vec<String>, a: &Results, b: &Results) {
    match (&a.parameters, &b.parameters) {
        (Some(x), Some(y)) => {
            cmp_eq(
                out,
                "free parameters",
                &x.free_parameters,
                &y.free_parameters,
            );
            cmp_eq(
                out,
                "unseen configurations",
                &x.unseen_configurations,
                &y.unseen_configurations,
            );
            cmp_f(
                out,
                "training log-likelihood",
                Some(x.log_likelihood),
                Some(y.log_likelihood),
            );
        }
        (None, None) => {}
        (x, _) => out.push(one_side("fitted parameters", x.is_some())),
    }
}

/// The confusion matrix: target, states and counts exactly, mean posteriors within
/// [`REL_TOL`].
fn confusion_differences(out: &mut Vec<String>, a: &Results, b: &Results) {
    match (&a.confusion, &b.confusion) {
        (Some(x), Some(y)) => {
            cmp_eq(out, "confusion target", &x.target, &y.target);
            cmp_eq(out, "confusion states", &x.states, &y.states);
            cmp_eq(out, "confusion counts", &x.counts, &y.counts);
            let fx: Vec<f64> = x.mean_posterior.iter().flatten().copied().collect();
            let fy: Vec<f64> = y.mean_posterior.iter().flatten().copied().collect();
            if fx.len() != fy.len() || fx.iter().zip(&fy).any(|(p, q)| !close(*p, *q)) {
                out.push("confusion mean posteriors differ".into());
            }
        }
        (None, None) => {}
        (x, _) => out.push(one_side("confusion matrix", x.is_some())),
    }
}

/// The fitted preparation and the classifier baselines, compared only when stored.
fn preparation_and_baseline_differences(out: &mut Vec<String>, a: &Results, b: &Results) {
    // Sessions computed before these were stored have none: compared only when stored.
    if let Some(x) = &a.prep {
        match &b.prep {
            Some(y) => {
                let (vx, vy) = (serde_json::to_value(x), serde_json::to_value(y));
                if let (Ok(vx), Ok(vy)) = (vx, vy) {
                    if let Some(path) = first_json_difference(&vx, &vy, "") {
                        out.push(format!("fitted preparation differs at {path}"));
                    }
                }
            }
            None => out.push("fitted preparation: stored but not recomputed".into()),
        }
    }
    if !a.baselines.is_empty() {
        if a.baselines.len() != b.baselines.len() {
            out.push("classifier baselines: different number".into());
        }
        for (x, y) in a.baselines.iter().zip(&b.baselines) {
            let what = format!("baseline {}", x.algo);
            cmp_eq(out, &format!("{what} learner"), &x.algo, &y.algo);
            cmp_eq(out, &format!("{what} arcs"), &x.arcs, &y.arcs);
            cmp_eq(
                out,
                &format!("{what} confusion counts"),
                &x.confusion.counts,
                &y.confusion.counts,
            );
        }
    }
}

/// The path of the first difference between two JSON values (numbers within
/// [`REL_TOL`]), or `None`.
fn first_json_difference(
    a: &serde_json::Value,
    b: &serde_json::Value,
    path: &str,
) -> Option<String> {
    use serde_json::Value;
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64()?, y.as_f64()?);
            (!close(x, y)).then(|| format!("{path}: stored {x} but recomputed {y}"))
        }
        (Value::Array(x), Value::Array(y)) => {
            if x.len() != y.len() {
                return Some(format!("{path}: {} entries vs {}", x.len(), y.len()));
            }
            x.iter()
                .zip(y)
                .enumerate()
                .find_map(|(i, (p, q))| first_json_difference(p, q, &format!("{path}[{i}]")))
        }
        (Value::Object(x), Value::Object(y)) => {
            if x.len() != y.len() || x.keys().any(|k| !y.contains_key(k)) {
                return Some(format!("{path}: different fields"));
            }
            x.iter()
                .find_map(|(k, p)| first_json_difference(p, &y[k], &format!("{path}.{k}")))
        }
        _ => (a != b).then(|| format!("{path}: stored {a} but recomputed {b}")),
    }
}
