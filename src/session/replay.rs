//! Replay: recompute a session's results from its settings and compare with the cached ones.
//!
//! Discrete results (states, counts, arcs, SHD) must match exactly; floating-point results
//! (shares, scores, log-likelihoods, posteriors) within 1e-9 relative.

use std::path::Path;
use std::sync::mpsc::Sender;

use crate::ensemble::{Event, RunOptions};
use crate::session::compute::{compute_all, Computed};
use crate::session::model::{NodeResult, Results, Session};

/// What [`check`] finds.
#[derive(Debug, Clone)]
pub struct Check {
    /// The recomputed results (what `--update` stores) and the data's hash.
    pub computed: Computed,
    /// The differences from the stored results, in words (a changed data file first); empty
    /// when they match.
    pub differences: Vec<String>,
}

impl Check {
    /// Whether the stored results are reproduced.
    pub fn matches(&self) -> bool {
        self.differences.is_empty()
    }
}

/// Replay, as `bnlab replay --check` runs it: recomputes the session whose file is in `base`
/// (the stages its stored results hold, [`compute_all`]) and compares with the stored
/// results ([`differences`]; a session without stored results is compared with empty ones).
pub fn check(
    s: &Session,
    base: &Path,
    options: &RunOptions,
    events: Option<Sender<Event>>,
) -> crate::Result<Check> {
    let computed = compute_all(s, base, options, events, None)?;
    let stored = s.results.clone().unwrap_or_default();
    let mut differences = differences(&stored, &computed.results);
    if computed.hash_changed {
        differences.insert(
            0,
            format!("data file {} changed (sha256 differs)", s.data.path),
        );
    }
    Ok(Check {
        computed,
        differences,
    })
}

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

/// Compares two values; a difference is reported with both values as `show` writes them.
fn cmp_with<T: PartialEq>(
    out: &mut Vec<String>,
    what: &str,
    a: &T,
    b: &T,
    show: impl Fn(&T) -> String,
) {
    if a != b {
        out.push(format!(
            "{what}: stored {} but recomputed {}",
            show(a),
            show(b)
        ));
    }
}

/// Compares two values that print as themselves (numbers, names).
fn cmp_eq<T: PartialEq + std::fmt::Display>(out: &mut Vec<String>, what: &str, a: &T, b: &T) {
    cmp_with(out, what, a, b, T::to_string);
}

/// An optional value as a user reads it: the value, or `none`.
fn opt<T: std::fmt::Display>(v: &Option<T>) -> String {
    v.as_ref().map_or_else(|| "none".to_string(), T::to_string)
}

/// A pair of counts, `(a, b)`.
fn pair(v: &(usize, usize)) -> String {
    format!("({}, {})", v.0, v.1)
}

/// A list of numbers, `[1, 2, 3]`.
fn list<T: std::fmt::Display>(v: &[T]) -> String {
    let items: Vec<String> = v.iter().map(T::to_string).collect();
    format!("[{}]", items.join(", "))
}

/// Rows of numbers, `[[1, 2], [3, 4]]`.
fn rows<T: std::fmt::Display>(v: &[Vec<T>]) -> String {
    let items: Vec<String> = v.iter().map(|r| list(r)).collect();
    format!("[{}]", items.join(", "))
}

/// Finished runs as index ranges, `0-9, 12-19` (`all` when every run finished).
fn finished(v: &Option<crate::session::finished::FinishedRuns>) -> String {
    match v {
        None => "all".into(),
        Some(f) if f.ranges.is_empty() => "none".into(),
        Some(f) => f
            .ranges
            .iter()
            .map(|&(s, e)| {
                if e == s + 1 {
                    s.to_string()
                } else {
                    format!("{s}-{}", e - 1)
                }
            })
            .collect::<Vec<_>>()
            .join(", "),
    }
}

/// The arcs only one side has, `a -> b, c -> d` (`none` for none).
fn arcs(v: &[&(String, String)]) -> String {
    if v.is_empty() {
        return "none".into();
    }
    v.iter()
        .map(|(a, b)| format!("{a} -> {b}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Two arc lists (in any order): the arcs only stored and the arcs only recomputed.
fn cmp_arcs(out: &mut Vec<String>, what: &str, a: &[(String, String)], b: &[(String, String)]) {
    let only = |x: &[(String, String)], y: &[(String, String)]| -> Vec<(String, String)> {
        let mut v: Vec<(String, String)> = x.iter().filter(|e| !y.contains(e)).cloned().collect();
        v.sort();
        v
    };
    let (sa, sb) = (only(a, b), only(b, a));
    if !sa.is_empty() || !sb.is_empty() || a.len() != b.len() {
        out.push(format!(
            "{what}: {} stored, {} recomputed; only stored: {}; only recomputed: {}",
            a.len(),
            b.len(),
            arcs(&sa.iter().collect::<Vec<_>>()),
            arcs(&sb.iter().collect::<Vec<_>>())
        ));
    }
}

/// The prepared nodes: the first node that differs, by name, with its states and counts.
fn cmp_nodes(out: &mut Vec<String>, a: &[NodeResult], b: &[NodeResult]) {
    if a == b {
        return;
    }
    let names = |v: &[NodeResult]| v.iter().map(|n| n.name.clone()).collect::<Vec<_>>();
    if names(a) != names(b) {
        out.push(format!(
            "prepared nodes: stored [{}] but recomputed [{}]",
            names(a).join(", "),
            names(b).join(", ")
        ));
        return;
    }
    let show = |n: &NodeResult| {
        format!(
            "{} dims, states [{}], counts {}",
            n.dims,
            n.states.join(", "),
            list(&n.counts)
        )
    };
    let differ: Vec<(&NodeResult, &NodeResult)> = a.iter().zip(b).filter(|(x, y)| x != y).collect();
    let (x, y) = differ[0];
    out.push(format!(
        "prepared nodes: {} differ, e.g. {}: stored {} but recomputed {}",
        differ.len(),
        x.name,
        show(x),
        show(y)
    ));
}

/// The differences between stored results `a` and recomputed results `b`, in words.
pub fn differences(a: &Results, b: &Results) -> Vec<String> {
    let mut out = Vec::new();
    cmp_nodes(&mut out, &a.nodes, &b.nodes);
    cmp_with(&mut out, "training/test rows", &a.rows, &b.rows, pair);
    cmp_with(&mut out, "runs (planned, finished)", &a.runs, &b.runs, pair);
    cmp_with(
        &mut out,
        "finished runs",
        &a.finished_runs,
        &b.finished_runs,
        finished,
    );
    edge_matrix_differences(&mut out, a, b);
    cmp_f(&mut out, "threshold", a.threshold, b.threshold);
    cmp_arcs(&mut out, "DAG arcs", &a.dag, &b.dag);
    cmp_arcs(&mut out, "skipped arcs", &a.skipped, &b.skipped);
    cmp_f(&mut out, "DAG score", a.score, b.score);
    cmp_with(&mut out, "SHD", &a.shd, &b.shd, opt);
    parameter_differences(&mut out, a, b);
    em_differences(&mut out, a, b);
    confusion_differences(&mut out, a, b);
    preparation_and_baseline_differences(&mut out, a, b);
    // Cross-validation's per-fold scores and a test file's hash.
    out.extend(crate::session::cv::differences(a, b));
    out
}

/// EM's trace (`missing: Em`): iterations, convergence, missing cells, and the
/// log-likelihood of every iteration within [`REL_TOL`].
fn em_differences(out: &mut Vec<String>, a: &Results, b: &Results) {
    match (&a.em, &b.em) {
        (Some(x), Some(y)) => {
            cmp_eq(out, "EM iterations", &x.iterations, &y.iterations);
            cmp_eq(out, "EM converged", &x.converged, &y.converged);
            cmp_eq(out, "EM missing cells", &x.missing_cells, &y.missing_cells);
            let (p, q) = (&x.log_likelihood, &y.log_likelihood);
            if p.len() != q.len() || p.iter().zip(q).any(|(u, v)| !close(*u, *v)) {
                out.push(format!(
                    "EM log-likelihood per iteration: stored {} but recomputed {}",
                    list(p),
                    list(q)
                ));
            }
        }
        (Some(_), None) => out.push(one_side("EM trace", true)),
        (None, Some(_)) => out.push(one_side("EM trace", false)),
        (None, None) => {}
    }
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
                            "edge matrix support: {bad} cells differ, e.g. {} -> {}: stored {} but recomputed {}",
                            x.names[i],
                            x.names[j],
                            opt(&x.support.get(i).and_then(|r| r.get(j))),
                            opt(&y.support.get(i).and_then(|r| r.get(j)))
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
            cmp_with(out, "confusion states", &x.states, &y.states, |v| {
                format!("[{}]", v.join(", "))
            });
            cmp_with(out, "confusion counts", &x.counts, &y.counts, |v| rows(v));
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
    // The fitted network (issue 32 §3), likewise compared only when stored.
    if let Some(x) = &a.network {
        match &b.network {
            Some(y) => {
                if x.fingerprint != y.fingerprint {
                    out.push("stored network: fitted from other data, settings or DAG (fingerprint differs)".into());
                }
                let (vx, vy) = (serde_json::to_value(&x.net), serde_json::to_value(&y.net));
                if let (Ok(vx), Ok(vy)) = (vx, vy) {
                    if let Some(path) = first_json_difference(&vx, &vy, "") {
                        out.push(format!("stored network differs at {path}"));
                    }
                }
            }
            None => out.push("stored network: stored but not recomputed".into()),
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
            cmp_with(
                out,
                &format!("{what} confusion counts"),
                &x.confusion.counts,
                &y.confusion.counts,
                |v| rows(v),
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
