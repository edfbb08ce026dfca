//! The report's HTML page: one self-contained file (inline CSS and SVG, no script, no
//! external resource), readable from disk in any browser and at 200 nodes (the heat map
//! scales down to the page's width, the DAG drawing scrolls in its own box, long lists fold
//! into `<details>`).
//!
//! Sections, each with an `id`: `session` (data file and hashes, rows, split, seed, learner
//! settings, replay status, history), `nodes` (every node's spec and states, the plots of
//! the continuous ones), `edges` (the heat map, threshold, forced and forbidden arcs, pairs
//! oriented both ways), `dag` (the drawing, its legend and its arcs with their shares) and
//! `classification` (the confusion matrix, accuracy, per-state recall, the baselines and the
//! cross-validation). A section without data says so in one line.

use std::fmt::Write as _;

use serde::Serialize;

use crate::network::draw::NodeMark;
use crate::session::model::{
    fold_mean_sd, Command, Confusion, FoldScore, Reference, Results, Session, Stage,
};

use super::{Figures, Material, ReplayStatus, SessionDag};

/// The page's style sheet: plain, printable, no web fonts.
const CSS: &str = "\
body{font-family:system-ui,-apple-system,'Segoe UI',Roboto,sans-serif;margin:0 auto;\
max-width:1200px;padding:1em 1.5em;color:#222;background:#fff;line-height:1.4}\
h1{font-size:1.6em;margin:.2em 0}h2{font-size:1.3em;border-bottom:1px solid #ccc;\
margin-top:1.6em;padding-bottom:.2em}h3{font-size:1.05em;margin:1em 0 .3em}\
nav a{margin-right:1em}\
table{border-collapse:collapse;margin:.4em 0}th,td{border:1px solid #ddd;\
padding:.15em .5em;text-align:left;vertical-align:top}th{background:#f4f4f4}\
td.num{text-align:right;font-variant-numeric:tabular-nums}\
code,pre{font-family:ui-monospace,'DejaVu Sans Mono',Menlo,monospace;font-size:.9em}\
pre{background:#f7f7f7;padding:.5em;overflow:auto;max-height:30em}\
.status{padding:.4em .7em;border-radius:4px;display:inline-block}\
.ok{background:#e3f4e3;border:1px solid #6b6}.bad{background:#fbe4e4;border:1px solid #c66}\
.unchecked{background:#f3f3f3;border:1px solid #aaa}\
.none{color:#666;font-style:italic}\
.fit svg{max-width:100%;height:auto}\
.scroll{overflow:auto;max-height:85vh;border:1px solid #ccc;padding:4px;background:#fff}\
.scroll svg{max-width:none}\
.plots{display:flex;flex-wrap:wrap;gap:1em}.plot{border:1px solid #ddd;padding:.3em}\
.plot svg{max-width:100%;height:auto}\
.warn{color:#a40}\
";

/// Above this many arcs a legend's list of arcs is folded.
const FOLD_ARCS: usize = 12;

/// Above this many nodes the nodes' table starts folded.
const FOLD_NODES: usize = 40;

/// Escapes text for HTML (element content and attribute values).
pub fn esc(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// A value as one line of RON, with a space after each `,` and `:` outside strings.
fn ron_line<T: Serialize>(v: &T) -> String {
    let text = ron::to_string(v).unwrap_or_else(|e| format!("({e})"));
    let mut out = String::with_capacity(text.len() + text.len() / 4);
    let (mut in_str, mut escaped) = (false, false);
    for c in text.chars() {
        out.push(c);
        if in_str {
            match (escaped, c) {
                (true, _) => escaped = false,
                (false, '\\') => escaped = true,
                (false, '"') => in_str = false,
                _ => {}
            }
        } else if c == '"' {
            in_str = true;
        } else if c == ',' || c == ':' {
            out.push(' ');
        }
    }
    out
}

/// Arcs as `a → b, c → d` (`none` for none).
fn arc_list(arcs: &[(String, String)]) -> String {
    if arcs.is_empty() {
        return "none".into();
    }
    arcs.iter()
        .map(|(a, b)| format!("{a} → {b}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// A share as a percentage with one decimal.
fn pct(x: f64) -> String {
    format!("{:.1} %", 100.0 * x)
}

/// A row of a two-column table (`key`, already escaped `value`).
fn row(out: &mut String, key: &str, value: &str) {
    let _ = writeln!(out, "<tr><th>{}</th><td>{value}</td></tr>", esc(key));
}

/// A one-line note for a section without data.
fn none(out: &mut String, text: &str) {
    let _ = writeln!(out, "<p class=\"none\">{}</p>", esc(text));
}

/// The page of `m` with the figures `f`.
pub fn html(m: &Material, f: &Figures) -> String {
    let s = &m.session;
    let mut out = String::with_capacity(64 * 1024);
    out.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
    out.push_str("<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n");
    let _ = writeln!(
        out,
        "<meta name=\"generator\" content=\"bnlab {}\">",
        env!("CARGO_PKG_VERSION")
    );
    let _ = writeln!(out, "<title>bnlab report: {}</title>", esc(&s.name));
    let _ = writeln!(out, "<style>{CSS}</style>\n</head>\n<body>");
    let _ = writeln!(out, "<h1>bnlab report: {}</h1>", esc(&s.name));
    let _ = writeln!(
        out,
        "<p>Session <code>{}</code>, written by bnlab {}.</p>",
        esc(&m.source),
        env!("CARGO_PKG_VERSION")
    );
    out.push_str(
        "<nav><a href=\"#session\">Session</a><a href=\"#nodes\">Nodes</a>\
<a href=\"#edges\">Edge matrix</a><a href=\"#dag\">DAG</a>\
<a href=\"#classification\">Classification</a></nav>\n",
    );
    session_section(&mut out, m);
    nodes_section(&mut out, m, f);
    edges_section(&mut out, m, f);
    dag_section(&mut out, m, f);
    classification_section(&mut out, m, f);
    out.push_str("</body>\n</html>\n");
    out
}

fn stage_name(st: Stage) -> &'static str {
    match st {
        Stage::Prepare => "preparation",
        Stage::Learn => "learning",
        Stage::Threshold => "threshold",
        Stage::Fit => "fit",
        Stage::Evaluate => "evaluation",
    }
}

fn replay_status(out: &mut String, r: &ReplayStatus) {
    match r {
        ReplayStatus::NotChecked => out.push_str(
            "<p class=\"status unchecked\" id=\"replay\">Replay: not checked (<code>--no-check</code>); \
the stored results are shown.</p>\n",
        ),
        ReplayStatus::Matches { seconds } => {
            let _ = writeln!(
                out,
                "<p class=\"status ok\" id=\"replay\">Replay check: the recomputed results match the \
stored ones (recomputed in {seconds:.2} s).</p>"
            );
        }
        ReplayStatus::Differs {
            differences,
            seconds,
        } => {
            let _ = writeln!(
                out,
                "<div class=\"status bad\" id=\"replay\">Replay check: {} difference(s) between the \
stored and the recomputed results (recomputed in {seconds:.2} s); the recomputed results are \
shown.<ul>",
                differences.len()
            );
            for d in differences {
                let _ = writeln!(out, "<li>{}</li>", esc(d));
            }
            out.push_str("</ul></div>\n");
        }
    }
}

#[expect(
    clippy::too_many_lines,
    reason = "not split yet (issue 31 §8): one HTML section written in page order"
)]
fn session_section(out: &mut String, m: &Material) {
    let s = &m.session;
    let r = s.results.as_ref();
    out.push_str("<section id=\"session\">\n<h2>Session</h2>\n");
    replay_status(out, &m.replay);
    out.push_str("<table>\n");
    row(out, "name", &esc(&s.name));
    row(
        out,
        "data file",
        &format!("<code>{}</code>", esc(&s.data.path)),
    );
    let recorded = s.data.sha256.as_deref();
    let hash = match (&m.sha256, recorded) {
        (Some(now), Some(rec)) if now != rec => format!(
            "<code>{}</code> <span class=\"warn\">(changed: the session recorded <code>{}</code>)</span>",
            esc(now),
            esc(rec)
        ),
        (Some(now), _) => format!("<code>{}</code>", esc(now)),
        (None, Some(rec)) => format!(
            "<code>{}</code> (recorded; the file could not be read)",
            esc(rec)
        ),
        (None, None) => "unknown".into(),
    };
    row(out, "data sha256", &hash);
    if let Some(t) = r.and_then(|r| r.test_sha256.as_ref()) {
        row(out, "test file sha256", &format!("<code>{}</code>", esc(t)));
    }
    match r {
        Some(r) if r.rows != (0, 0) || !r.nodes.is_empty() => row(
            out,
            "rows",
            &format!("{} training, {} test", r.rows.0, r.rows.1),
        ),
        _ => row(out, "rows", "not prepared"),
    }
    let split = match &s.split {
        Some(sp) => Command::SetSplit(Some(sp.clone()))
            .describe()
            .trim_start_matches("split: ")
            .to_string(),
        None => "none: every row trains, nothing is tested".into(),
    };
    row(out, "split", &esc(&split));
    row(out, "seed", &s.seed.to_string());
    row(out, "empty cells", &esc(&ron_line(&s.missing)));
    row(
        out,
        "ground truth",
        &s.truth
            .as_ref()
            .map_or("none".into(), |t| format!("<code>{}</code>", esc(t))),
    );
    let reference = match crate::session::reference::session_reference(s) {
        Reference::Off => "none".to_string(),
        Reference::Truth => "the ground truth".to_string(),
        Reference::File(p) => format!("<code>{}</code>", esc(&p)),
    };
    row(out, "compared with", &reference);
    match &s.learning {
        Some(l) => {
            let mut v = format!(
                "{} with {}; roots {}; {} run(s) per root; subsets {}",
                esc(l.runs.algo.name()),
                esc(&l.runs.score.to_string()),
                esc(&ron_line(&l.runs.roots)),
                l.runs.restarts,
                esc(&ron_line(&l.runs.subsets)),
            );
            if let Some(b) = l.runs.bootstrap {
                let _ = write!(v, "; {b} bootstrap resamples");
            }
            if let Some(p) = l.max_parents {
                let _ = write!(v, "; at most {p} parents");
            }
            let _ = write!(
                v,
                "; weighting {}, counting {}",
                esc(&ron_line(&l.weighting)),
                esc(&ron_line(&l.counting))
            );
            if !l.required.is_empty() {
                let _ = write!(v, "; required {}", esc(&arc_list(&l.required)));
            }
            if !l.forbidden.is_empty() {
                let _ = write!(v, "; forbidden {}", esc(&arc_list(&l.forbidden)));
            }
            if l.gaussian_into_discrete {
                v.push_str("; Gaussian parents of discrete nodes allowed");
            }
            let _ = write!(
                v,
                "<br>parameters: <code>{}</code>",
                esc(&ron_line(&l.runs.algo))
            );
            row(out, "learner", &v);
        }
        None => row(out, "learner", "none set"),
    }
    if let Some(r) = r.filter(|r| r.runs != (0, 0)) {
        row(
            out,
            "runs",
            &format!("{} planned, {} finished", r.runs.0, r.runs.1),
        );
    }
    let threshold = match s.edges.threshold {
        crate::session::model::Threshold::Value(v) => format!("{v}"),
        crate::session::model::Threshold::Auto => match r.and_then(|r| r.threshold) {
            Some(t) => format!("automatic (L1): {t:.4}"),
            None => "automatic (L1)".into(),
        },
    };
    row(
        out,
        "threshold",
        &format!(
            "{} on the {}",
            esc(&threshold),
            match s.edges.presence {
                crate::ensemble::Presence::Undirected => "undirected strength of a pair",
                crate::ensemble::Presence::Directed => "directed share of an arc",
            }
        ),
    );
    row(out, "forced arcs", &esc(&arc_list(&s.edges.forced)));
    row(out, "forbidden arcs", &esc(&arc_list(&s.edges.forbidden)));
    match &s.model {
        Some(md) => {
            let target = crate::session::compute::target(s).unwrap_or_else(|| "none".into());
            let evidence = if md.evidence.is_empty() {
                "every other node".to_string()
            } else {
                md.evidence.join(", ")
            };
            row(
                out,
                "model",
                &esc(&format!(
                    "prior {}; target {target}; evidence {evidence}",
                    md.prior
                )),
            );
        }
        None => row(out, "model", "not fitted (no model settings)"),
    }
    if let Some(r) = r {
        if let Some(sc) = r.score {
            row(out, "DAG score", &format!("{sc:.4}"));
        }
        if let Some(shd) = r.shd {
            row(out, "SHD to the truth", &shd.to_string());
        }
        if let Some(p) = &r.parameters {
            row(
                out,
                "parameters",
                &format!(
                    "{} free, {} unseen parent configurations, log-likelihood {:.4}",
                    p.free_parameters, p.unseen_configurations, p.log_likelihood
                ),
            );
        }
        if let Some(st) = r.stale {
            row(
                out,
                "stale",
                &format!(
                    "<span class=\"warn\">the {} stage and those after it are not computed (their \
settings changed)</span>",
                    stage_name(st)
                ),
            );
        }
    } else {
        row(out, "results", "none computed yet");
    }
    out.push_str("</table>\n");
    if !m.warnings.is_empty() {
        out.push_str("<h3>Warnings</h3>\n<ul>\n");
        for w in &m.warnings {
            let _ = writeln!(out, "<li class=\"warn\">{}</li>", esc(w));
        }
        out.push_str("</ul>\n");
    }
    let _ = writeln!(out, "<h3>History ({} commands)</h3>", s.history.len());
    if s.history.is_empty() {
        none(
            out,
            "No commands in the history (the session was written as it is).",
        );
    } else {
        out.push_str("<table>\n<tr><th>#</th><th>time</th><th>command</th></tr>\n");
        for (i, h) in s.history.iter().enumerate() {
            let _ = writeln!(
                out,
                "<tr><td class=\"num\">{}</td><td>{}</td><td>{}{}</td></tr>",
                i + 1,
                esc(&h.time),
                esc(&h.command.describe()),
                if h.joined {
                    " (with the one before)"
                } else {
                    ""
                }
            );
        }
        out.push_str("</table>\n");
    }
    if !s.redo.is_empty() {
        let _ = writeln!(
            out,
            "<p>{} undone command(s) can be redone.</p>",
            s.redo.len()
        );
    }
    let mut settings = s.clone();
    settings.results = None;
    settings.history.clear();
    settings.redo.clear();
    if let Ok(text) = crate::session::io::to_ron(&settings) {
        let _ = writeln!(
            out,
            "<details><summary>All settings (RON)</summary><pre>Session{}</pre></details>",
            esc(&text)
        );
    }
    out.push_str("</section>\n");
}

fn nodes_section(out: &mut String, m: &Material, f: &Figures) {
    let s = &m.session;
    let _ = writeln!(
        out,
        "<section id=\"nodes\">\n<h2>Nodes ({})</h2>",
        s.nodes.len()
    );
    let results: &[crate::session::model::NodeResult] =
        s.results.as_ref().map_or(&[], |r| r.nodes.as_slice());
    // A long table folds away, so the figures stay near the top of a 200-node page.
    let _ = writeln!(
        out,
        "<details{}><summary>Specs and states of the {} nodes</summary>",
        if s.nodes.len() <= FOLD_NODES {
            " open"
        } else {
            ""
        },
        s.nodes.len()
    );
    out.push_str(
        "<table>\n<tr><th>node</th><th>spec</th><th>dims</th><th>states (training rows)</th></tr>\n",
    );
    for spec in &s.nodes {
        let res = results.iter().find(|n| n.name == spec.name);
        let states = match res {
            Some(n) => n
                .states
                .iter()
                .zip(&n.counts)
                .map(|(st, c)| format!("{} ({c})", esc(st)))
                .collect::<Vec<_>>()
                .join(", "),
            None => "<span class=\"none\">not prepared</span>".into(),
        };
        // One state holding every training row: the node carries nothing (issue 32 §2).
        let lone = !spec.is_gaussian()
            && res.is_some_and(|n| n.counts.iter().filter(|&&c| c > 0).count() <= 1);
        let states = if lone {
            let why = m
                .warnings
                .iter()
                .find_map(|w| w.strip_prefix(&format!("node '{}' has one state: ", spec.name)))
                .map_or("every training row is in one state".to_string(), |w| {
                    w.trim_end_matches("; it carries no information")
                        .to_string()
                });
            format!(
                "{states} <span class=\"warn\">one state: {}; it carries no information</span>",
                esc(&why)
            )
        } else {
            states
        };
        // The name links to the node's plot when it has one.
        let name = if f.nodes.iter().any(|(n, _)| *n == spec.name) {
            format!(
                "<a href=\"#node-{}\">{}</a>",
                esc(&super::safe_name(&spec.name)),
                esc(&spec.name)
            )
        } else {
            format!("<span class=\"name\">{}</span>", esc(&spec.name))
        };
        let _ = writeln!(
            out,
            "<tr><td>{name}</td><td><code>{spec}</code></td><td class=\"num\">{dims}</td><td>{states}</td></tr>",
            spec = esc(&ron_line(&spec.kind)),
            dims = res.map_or(String::new(), |n| n.dims.to_string()),
        );
    }
    out.push_str("</table>\n</details>\n");
    if let Some(e) = &m.data_error {
        none(out, &format!("No node plots: {e}"));
    } else if f.nodes.is_empty() {
        none(out, "No continuous node: nothing to plot.");
    } else {
        out.push_str("<div class=\"plots\">\n");
        for (name, svg) in &f.nodes {
            let _ = writeln!(
                out,
                "<figure class=\"plot\" id=\"node-{}\"><figcaption>{}</figcaption>\n{svg}\n</figure>",
                esc(&super::safe_name(name)),
                esc(name)
            );
        }
        out.push_str("</div>\n");
    }
    out.push_str("</section>\n");
}

fn edges_section(out: &mut String, m: &Material, f: &Figures) {
    out.push_str("<section id=\"edges\">\n<h2>Edge matrix</h2>\n");
    let Some(d) = &m.dag else {
        none(out, "No edge matrix: the session has learned nothing yet.");
        out.push_str("</section>\n");
        return;
    };
    let mx = &d.matrix;
    let _ = writeln!(
        out,
        "<p>Share of the {} run(s) holding each pair that contain the arc row → column; \
threshold {:.4} on the {}. Pairs the runs orient both ways (each direction in at least 20 % \
of the runs) are marked; forced and forbidden cells are the expert's edits.</p>",
        mx.runs,
        d.threshold,
        match m.session.edges.presence {
            crate::ensemble::Presence::Undirected => "undirected strength",
            crate::ensemble::Presence::Directed => "directed share",
        }
    );
    if let Some(svg) = &f.edge_matrix {
        let _ = writeln!(out, "<div class=\"fit\" id=\"edge-matrix\">\n{svg}\n</div>");
    }
    let names = d.names();
    let both: Vec<(String, String)> = mx
        .both_ways_pairs()
        .into_iter()
        .map(|(a, b)| (names[a].clone(), names[b].clone()))
        .collect();
    let _ = writeln!(
        out,
        "<p>Forced: {}. Forbidden: {}.</p>",
        esc(&arc_list(&m.session.edges.forced)),
        esc(&arc_list(&m.session.edges.forbidden))
    );
    let pairs = both
        .iter()
        .map(|(a, b)| format!("{a} – {b}"))
        .collect::<Vec<_>>()
        .join(", ");
    if both.is_empty() {
        out.push_str("<p>No pair is oriented both ways.</p>\n");
    } else {
        let _ = writeln!(
            out,
            "<details><summary>{} pair(s) oriented both ways</summary><p>{}</p></details>",
            both.len(),
            esc(&pairs)
        );
    }
    out.push_str("</section>\n");
}

/// The DAG's legend: the target and its blanket, the forced arcs, the comparison.
#[expect(
    clippy::too_many_lines,
    reason = "not split yet (issue 31 §8): one HTML legend written in page order"
)]
fn dag_legend(out: &mut String, d: &SessionDag, m: &Material) {
    let names = d.names();
    let mk = &d.marks;
    // Long lists (a 200-node DAG against its truth) fold away behind their count.
    let list = |v: &[(usize, usize)]| -> String {
        let text = esc(&arc_list(
            &v.iter()
                .map(|&(a, b)| (names[a].clone(), names[b].clone()))
                .collect::<Vec<_>>(),
        ));
        if v.len() <= FOLD_ARCS {
            text
        } else {
            format!(
                "<details><summary>the {} arcs</summary>{text}</details>",
                v.len()
            )
        }
    };
    out.push_str("<ul id=\"dag-legend\">\n");
    match mk.nodes.iter().position(|&x| x == NodeMark::Target) {
        Some(t) => {
            let blanket: Vec<&str> = (0..names.len())
                .filter(|&v| mk.node(v) == NodeMark::Blanket)
                .map(|v| names[v].as_str())
                .collect();
            let _ = writeln!(
                out,
                "<li>target <b>{}</b>; its Markov blanket ({}): {}</li>",
                esc(&names[t]),
                blanket.len(),
                esc(&if blanket.is_empty() {
                    "empty".to_string()
                } else {
                    blanket.join(", ")
                })
            );
        }
        None => out.push_str("<li>no target: no Markov blanket marked</li>\n"),
    }
    let _ = writeln!(
        out,
        "<li>forced arcs ({}): {}{}</li>",
        mk.forced.len(),
        list(&mk.forced),
        if mk.forced_below.is_empty() {
            String::new()
        } else {
            format!("; below the threshold: {}", list(&mk.forced_below))
        }
    );
    match (&d.reference, &d.reference_error) {
        (Some(r), _) => {
            let _ = writeln!(
                out,
                "<li>compared with {}: SHD {}; extra arcs ({}): {}; reversed arcs ({}): {}; \
missing arcs ({}, dashed): {}{}</li>",
                esc(&r.label),
                mk.shd().unwrap_or(0),
                mk.extra.len(),
                list(&mk.extra),
                mk.reversed.len(),
                list(&mk.reversed),
                mk.missing.len(),
                list(&mk.missing),
                if mk.hidden.is_empty() {
                    String::new()
                } else {
                    format!(
                        " (not drawn, they would close a cycle: {})",
                        list(&mk.hidden)
                    )
                }
            );
            let covered = r.covered.iter().filter(|c| **c).count();
            if covered < r.covered.len() || !r.only_reference.is_empty() {
                let _ = writeln!(
                    out,
                    "<li>the reference has {covered} of the DAG's {} nodes{}</li>",
                    r.covered.len(),
                    if r.only_reference.is_empty() {
                        String::new()
                    } else {
                        format!("; only it has {}", esc(&r.only_reference.join(", ")))
                    }
                );
            }
        }
        (None, Some(e)) => {
            let _ = writeln!(
                out,
                "<li class=\"warn\">reference not read: {}</li>",
                esc(e)
            );
        }
        (None, None) => out.push_str("<li>no reference: nothing compared</li>\n"),
    }
    let skipped = m
        .session
        .results
        .as_ref()
        .map_or(&[][..], |r| &r.skipped[..]);
    if !skipped.is_empty() {
        let _ = writeln!(
            out,
            "<li>skipped, they would close a cycle: {}</li>",
            esc(&arc_list(skipped))
        );
    }
    out.push_str("</ul>\n");
}

fn dag_section(out: &mut String, m: &Material, f: &Figures) {
    out.push_str("<section id=\"dag\">\n<h2>DAG</h2>\n");
    let Some(d) = &m.dag else {
        none(out, "No DAG: the session has learned nothing yet.");
        out.push_str("</section>\n");
        return;
    };
    let _ = writeln!(
        out,
        "<p>{} nodes, {} arcs at threshold {:.4}; each arc labelled with its share.</p>",
        d.dag.n(),
        d.dag.edge_count(),
        d.threshold
    );
    dag_legend(out, d, m);
    if let Some(svg) = &f.dag {
        let _ = writeln!(
            out,
            "<div class=\"scroll\" id=\"dag-drawing\">\n{svg}\n</div>"
        );
    }
    let names = d.names();
    let _ = writeln!(
        out,
        "<details><summary>The {} arcs with their shares</summary>\n<table>\n<tr><th>arc</th>\
<th>share</th><th>pair strength</th><th>mark</th></tr>",
        d.dag.edge_count()
    );
    for (a, b) in d.dag.edges() {
        let mark = format!("{:?}", d.marks.arc(a, b)).to_lowercase();
        let _ = writeln!(
            out,
            "<tr><td>{} → {}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td>{}</td></tr>",
            esc(&names[a]),
            esc(&names[b]),
            pct(d.matrix.share[a][b]),
            pct(d.matrix.strength(a, b)),
            esc(&mark)
        );
    }
    out.push_str("</table>\n</details>\n</section>\n");
}

/// Accuracy with its rows, `0.7067 (106 of 150)`.
fn accuracy(c: &Confusion) -> String {
    let rows = c.rows();
    let right: u64 = (0..c.states.len()).map(|i| c.counts[i][i]).sum();
    format!("{:.4} ({right} of {rows})", c.accuracy())
}

fn folds_text(folds: &[FoldScore]) -> String {
    let (mean, sd) = fold_mean_sd(folds);
    format!("{mean:.4} ± {sd:.4}")
}

/// Why there is no confusion matrix.
fn no_confusion_reason(s: &Session, r: Option<&Results>) -> String {
    let target = crate::session::compute::target(s);
    if target.is_none() {
        return "No classification: the session has no target (set a split or a model target)."
            .into();
    }
    if s.model.is_none() {
        return "No classification: the network is not fitted (no model settings).".into();
    }
    if let Some(st) = r.and_then(|r| r.stale).filter(|st| *st <= Stage::Evaluate) {
        return format!(
            "No classification: results from the {} stage on are stale (not computed).",
            stage_name(st)
        );
    }
    if s.split.is_none() {
        return "No classification: the session has no test split.".into();
    }
    "No classification: nothing evaluated yet.".into()
}

#[expect(
    clippy::too_many_lines,
    reason = "not split yet (issue 31 §8): one HTML section written in page order"
)]
fn classification_section(out: &mut String, m: &Material, f: &Figures) {
    let s = &m.session;
    let r = s.results.as_ref();
    out.push_str("<section id=\"classification\">\n<h2>Classification</h2>\n");
    let Some(c) = r.and_then(|r| r.confusion.as_ref()) else {
        none(out, &no_confusion_reason(s, r));
        out.push_str("</section>\n");
        return;
    };
    let cv = r.and_then(|r| r.cv.as_ref());
    let _ = writeln!(
        out,
        "<p>Target <b>{}</b>{}: accuracy {}.</p>",
        esc(&c.target),
        if cv.is_some() {
            ", pooled over the cross-validation's folds"
        } else {
            " on the test rows"
        },
        accuracy(c)
    );
    if let Some(svg) = &f.confusion {
        let _ = writeln!(out, "<div class=\"fit\" id=\"confusion\">\n{svg}\n</div>");
    }
    out.push_str(
        "<h3>Per-state recall</h3>\n<table>\n<tr><th>true state</th><th>rows</th><th>recall</th></tr>\n",
    );
    for (i, (st, rec)) in c.states.iter().zip(c.per_state()).enumerate() {
        let rows: u64 = c.counts[i].iter().sum();
        let _ = writeln!(
            out,
            "<tr><td>{}</td><td class=\"num\">{rows}</td><td class=\"num\">{}</td></tr>",
            esc(st),
            rec.map_or("–".into(), |x| format!("{x:.4}"))
        );
    }
    out.push_str("</table>\n<h3>Baselines</h3>\n");
    let baselines = r.map_or(&[][..], |r| &r.baselines[..]);
    if baselines.is_empty() {
        none(out, "No baselines computed.");
    } else {
        out.push_str("<table>\n<tr><th>classifier</th><th>arcs</th><th>accuracy</th></tr>\n");
        let arcs = m.dag.as_ref().map_or(0, |d| d.dag.edge_count());
        let _ = writeln!(
            out,
            "<tr><td>the session's network</td><td class=\"num\">{arcs}</td><td class=\"num\">{}</td></tr>",
            accuracy(c)
        );
        for b in baselines {
            let _ = writeln!(
                out,
                "<tr><td>{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td></tr>",
                esc(match b.algo.as_str() {
                    "nb" => "naive Bayes (nb)",
                    "tan" => "tree-augmented naive Bayes (tan)",
                    other => other,
                }),
                b.arcs,
                accuracy(&b.confusion)
            );
        }
        out.push_str("</table>\n");
    }
    if let Some(cv) = cv {
        let _ = writeln!(
            out,
            "<h3>Cross-validation ({} folds)</h3>\n<p>Accuracy, mean ± standard deviation over \
the folds: network {}{}.</p>",
            cv.folds.len(),
            folds_text(&cv.folds),
            cv.baselines
                .iter()
                .map(|b| format!(", {} {}", b.algo, folds_text(&b.folds)))
                .collect::<String>()
        );
        out.push_str(
            "<table>\n<tr><th>fold</th><th>test rows</th><th>network accuracy</th><th>arcs</th>",
        );
        for b in &cv.baselines {
            let _ = write!(out, "<th>{}</th>", esc(&b.algo));
        }
        out.push_str("</tr>\n");
        for (i, fs) in cv.folds.iter().enumerate() {
            let _ = write!(
                out,
                "<tr><td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{:.4}</td><td class=\"num\">{}</td>",
                i + 1,
                fs.rows,
                fs.accuracy(),
                fs.arcs
            );
            for b in &cv.baselines {
                let _ = write!(
                    out,
                    "<td class=\"num\">{}</td>",
                    b.folds
                        .get(i)
                        .map_or("–".into(), |x| format!("{:.4}", x.accuracy()))
                );
            }
            out.push_str("</tr>\n");
        }
        out.push_str("</table>\n");
    }
    out.push_str("</section>\n");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escaping_covers_markup_and_quotes() {
        assert_eq!(
            esc("<a href=\"x\">'&'</a>"),
            "&lt;a href=&quot;x&quot;&gt;&#39;&amp;&#39;&lt;/a&gt;"
        );
    }

    #[test]
    fn ron_lines_get_spaces_outside_strings_only() {
        #[derive(Serialize)]
        struct T {
            a: Vec<u8>,
            b: String,
        }
        let t = T {
            a: vec![1, 2],
            b: "x,y:\"z".into(),
        };
        assert_eq!(ron_line(&t), "(a: [1, 2], b: \"x,y:\\\"z\")");
    }
}
