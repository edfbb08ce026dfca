//! `bnlab report`: the page and the `--figures` files of every example session, checked
//! against the sessions' own results (node names, arcs, matrix size), self-containment (no
//! script, no external resource), the replay status, errors that name the file, the size
//! of the grasp report and a 200-node session.

use std::path::{Path, PathBuf};

use crate::common::{bnlab, root};

/// What a page's (or a DOM's) figures hold.
#[derive(Debug, Default)]
pub(crate) struct Counted {
    /// The `data-node` names of the `g.node` elements of the DAG drawing, in order.
    pub nodes: Vec<String>,
    /// The DAG drawing's `g.arc` elements that are not `missing`.
    pub arcs: usize,
    /// Its `g.arc.missing` elements.
    pub missing: usize,
    /// The heat map's `rect.cell[data-row][data-col]` elements (the legend's swatches
    /// share the class `cell` but name no row or column).
    pub cells: usize,
    /// Their distinct (row, column) pairs.
    pub distinct_cells: usize,
}

/// The part of `html` inside the element with `id="ID"` (up to the next `</div>`: the
/// figures' containers are divs and an SVG holds none).
pub(crate) fn container<'a>(html: &'a str, id: &str) -> Option<&'a str> {
    let start = html.find(&format!("id=\"{id}\""))?;
    let rest = &html[start..];
    let end = rest.find("</div>")?;
    Some(&rest[..end])
}

/// The value of attribute `name` in the tag text `tag`.
fn attr<'a>(tag: &'a str, name: &str) -> Option<&'a str> {
    let key = format!(" {name}=\"");
    let i = tag.find(&key)? + key.len();
    let j = tag[i..].find('"')?;
    Some(&tag[i..i + j])
}

/// The opening tags `<NAME ...>` of `text`.
fn tags<'a>(text: &'a str, name: &str) -> Vec<&'a str> {
    let open = format!("<{name} ");
    let mut out = Vec::new();
    let mut at = 0;
    while let Some(i) = text[at..].find(&open) {
        let s = at + i;
        let e = text[s..].find('>').map_or(text.len(), |e| s + e);
        out.push(&text[s..e]);
        at = e;
    }
    out
}

/// Counts the DAG's nodes and arcs and the heat map's cells of a page or dumped DOM.
pub(crate) fn count(html: &str) -> Counted {
    let mut c = Counted::default();
    if let Some(dag) = container(html, "dag-drawing") {
        for t in tags(dag, "g") {
            let classes: Vec<&str> = attr(t, "class").unwrap_or("").split_whitespace().collect();
            if classes.contains(&"node") {
                c.nodes.push(attr(t, "data-node").unwrap_or("").to_string());
            }
            if classes.contains(&"arc") {
                if classes.contains(&"missing") {
                    c.missing += 1;
                } else {
                    c.arcs += 1;
                }
            }
        }
    }
    if let Some(m) = container(html, "edge-matrix") {
        let cells: Vec<(&str, &str)> = tags(m, "rect")
            .iter()
            .filter(|t| attr(t, "class").is_some_and(|v| v.split_whitespace().any(|x| x == "cell")))
            .filter_map(|t| Some((attr(t, "data-row")?, attr(t, "data-col")?)))
            .collect();
        c.cells = cells.len();
        c.distinct_cells = cells
            .iter()
            .collect::<std::collections::BTreeSet<_>>()
            .len();
    }
    c
}

/// The HTML entities of names as the page writes them (`&`, `<`, `>`, quotes).
fn unescape(s: &str) -> String {
    s.replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&#39;", "'")
        .replace("&amp;", "&")
}

/// A fresh temporary folder.
pub(crate) fn temp() -> tempfile::TempDir {
    tempfile::tempdir().unwrap()
}

/// Runs `bnlab --json report SESSION -o OUT [extra..]` and returns its JSON document.
pub(crate) fn report(session: &Path, out: &Path, extra: &[&str]) -> serde_json::Value {
    let o = bnlab()
        .arg("--json")
        .arg("report")
        .arg(session)
        .arg("-o")
        .arg(out)
        .args(extra)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "report {}: {}",
        session.display(),
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_slice(&o.stdout).unwrap()
}

/// The example session `name`.
pub(crate) fn example(name: &str) -> PathBuf {
    root().join("sessions").join(format!("{name}.ron"))
}

/// Checks a page against the session it reports: self-contained, every node named, the
/// DAG drawn with the stored DAG's nodes and arcs, the n × n heat map, the classification.
pub(crate) fn check_page(html: &str, session: &Path) {
    let s = bnlab::session::load(session).unwrap();
    let what = session.display();
    // Self-contained: no script, no external resource, no link out of the page.
    let lower = html.to_ascii_lowercase();
    assert!(!lower.contains("<script"), "{what}: a script");
    for bad in [
        " src=",
        "<link",
        "@import",
        "url(",
        "href=\"http",
        "href='http",
    ] {
        assert!(!lower.contains(bad), "{what}: {bad}");
    }
    for (i, _) in lower.match_indices("http") {
        let rest = &lower[i..];
        assert!(
            rest.starts_with("http://www.w3.org/"),
            "{what}: a network address: {}",
            &rest[..rest.len().min(60)]
        );
    }
    for spec in &s.nodes {
        assert!(
            html.contains(&format!("{}</a></td>", escape(&spec.name)))
                || html.contains(&format!(
                    "<span class=\"name\">{}</span></td>",
                    escape(&spec.name)
                )),
            "{what}: node {} not listed",
            spec.name
        );
    }
    let r = s.results.as_ref().expect("example sessions have results");
    let c = count(html);
    match &r.edge_matrix {
        Some(m) => {
            let mut got: Vec<String> = c.nodes.iter().map(|n| unescape(n)).collect();
            got.sort();
            let mut want = m.names.clone();
            want.sort();
            assert_eq!(got, want, "{what}: one g.node per node of the DAG");
            assert_eq!(c.arcs, r.dag.len(), "{what}: one g.arc per arc of the DAG");
            assert_eq!(
                c.cells,
                m.names.len() * m.names.len(),
                "{what}: n x n cells"
            );
            assert_eq!(c.distinct_cells, c.cells, "{what}: a cell twice");
            for (a, b) in &r.dag {
                assert!(
                    html.contains(&format!("<tr><td>{} → {}</td>", escape(a), escape(b))),
                    "{what}: arc {a} -> {b} not in the arc table"
                );
            }
        }
        None => assert!(html.contains("No DAG: the session has learned nothing yet.")),
    }
    match &r.confusion {
        Some(conf) => {
            let acc = format!("accuracy {:.4}", conf.accuracy());
            assert!(html.contains(&acc), "{what}: {acc}");
            for b in &r.baselines {
                assert!(
                    html.contains(&format!("({})</td>", b.algo)),
                    "{what}: {}",
                    b.algo
                );
            }
        }
        None => assert!(
            html.contains("No classification: "),
            "{what}: no reason given"
        ),
    }
}

/// The page's escaping, for names.
pub(crate) fn escape(s: &str) -> String {
    bnlab::report::page::esc(s)
}

#[test]
fn report_of_every_example_session_shows_its_results_and_writes_its_figures() {
    let dir = temp();
    for name in ["alarm", "car", "car_cv", "clg_tiny", "grasp", "incinerator"] {
        let session = example(name);
        let out = dir.path().join(format!("{name}.html"));
        let figs = dir.path().join(format!("{name}-figures"));
        let doc = report(
            &session,
            &out,
            &["--no-check", "--figures", figs.to_str().unwrap()],
        );
        assert_eq!(doc["replay"], "not checked");
        let html = std::fs::read_to_string(&out).unwrap();
        assert_eq!(doc["bytes"].as_u64().unwrap() as usize, html.len());
        assert!(html.contains("Replay: not checked"));
        check_page(&html, &session);
        // Every figure file is an SVG whose text is text, the same SVG as in the page.
        let files: Vec<String> = doc["figures"]
            .as_array()
            .unwrap()
            .iter()
            .map(|f| f.as_str().unwrap().to_string())
            .collect();
        let s = bnlab::session::load(&session).unwrap();
        let r = s.results.as_ref().unwrap();
        let has = |f: &str| files.iter().any(|p| p.ends_with(&format!("/{f}")));
        assert!(
            has("dag.svg") && has("edge_matrix.svg"),
            "{name}: {files:?}"
        );
        assert_eq!(has("confusion.svg"), r.confusion.is_some(), "{name}");
        for f in &files {
            let svg = std::fs::read_to_string(f).unwrap();
            assert!(
                svg.trim_start().starts_with("<svg") || svg.starts_with("<?xml"),
                "{f}"
            );
            assert!(svg.trim_end().ends_with("</svg>"), "{f}");
            assert!(svg.contains("<text"), "{f}: no text element");
            assert!(html.contains(svg.trim()), "{f}: not the page's figure");
        }
        let dag = std::fs::read_to_string(figs.join("dag.svg")).unwrap();
        let m = r.edge_matrix.as_ref().unwrap();
        for n in &m.names {
            assert!(
                dag.contains(&format!(">{}<", escape(n))),
                "{name}: label {n}"
            );
        }
    }
}

#[test]
fn report_runs_the_replay_check_and_shows_its_differences() {
    let dir = temp();
    let out = dir.path().join("car.html");
    let doc = report(&example("car"), &out, &[]);
    assert_eq!(doc["replay"], "matches");
    let html = std::fs::read_to_string(&out).unwrap();
    assert!(html.contains("Replay check: the recomputed results match"));
    check_page(&html, &example("car"));
    // A stored SHD that the recomputation does not give: the page lists the difference
    // and shows the recomputed value; the command still writes the page.
    let text = std::fs::read_to_string(example("car"))
        .unwrap()
        .replace("\"../data/", &format!("\"{}/data/", root().display()))
        .replace("shd: Some(8)", "shd: Some(9)");
    let copy = dir.path().join("car-edited.ron");
    std::fs::write(&copy, text).unwrap();
    let doc = report(&copy, &out, &[]);
    assert_eq!(doc["replay"], "differs");
    let diffs = doc["differences"].as_array().unwrap();
    assert_eq!(diffs.len(), 1, "{diffs:?}");
    assert!(diffs[0].as_str().unwrap().contains("SHD"), "{diffs:?}");
    let html = std::fs::read_to_string(&out).unwrap();
    assert!(html.contains("Replay check: 1 difference(s)"));
    assert!(html.contains("<tr><th>SHD to the truth</th><td>8</td></tr>"));
}

#[test]
fn report_errors_name_the_file() {
    let dir = temp();
    let missing = dir.path().join("nope.ron");
    let o = bnlab()
        .arg("report")
        .arg(&missing)
        .arg("-o")
        .arg(dir.path().join("x.html"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("nope.ron"), "{err}");
    let bad = dir.path().join("bad.ron");
    std::fs::write(&bad, "Session(\n    version: 2,\n    name: 5,\n)\n").unwrap();
    let o = bnlab()
        .arg("report")
        .arg(&bad)
        .arg("-o")
        .arg(dir.path().join("x.html"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("bad.ron") && err.contains('3'), "{err}");
    // An output in a folder that does not exist.
    let o = bnlab()
        .arg("report")
        .arg(example("car"))
        .arg("--no-check")
        .arg("-o")
        .arg(dir.path().join("no/such/dir/x.html"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("no/such/dir"), "{err}");
}

#[test]
fn grasp_report_is_under_a_megabyte() {
    let dir = temp();
    let out = dir.path().join("grasp.html");
    let doc = report(&example("grasp"), &out, &["--no-check"]);
    let bytes = doc["bytes"].as_u64().unwrap();
    assert!(bytes < 1_000_000, "{bytes} bytes");
    let html = std::fs::read_to_string(&out).unwrap();
    // The continuous nodes have their plots, the discrete ones none.
    let s = bnlab::session::load(&example("grasp")).unwrap();
    for spec in &s.nodes {
        let plotted = html.contains(&format!(
            "<figure class=\"plot\" id=\"node-{}\">",
            bnlab::report::safe_name(&spec.name)
        ));
        let discrete = matches!(spec.kind, bnlab::prep::spec::NodeKind::Discrete);
        assert_eq!(plotted, !discrete, "{}", spec.name);
    }
}

#[path = "../../benches/support/random_net.rs"]
mod random_net;

/// A 200-node session (a seeded random network like ALARM, 1 000 rows, one Chow–Liu tree,
/// a fitted network evaluated on X0): its report is written, draws every node and arc and
/// the 200 × 200 heat map, scrolls the DAG, and stays small.
#[test]
fn report_of_a_200_node_session() {
    use bnlab::session::model::{DataSource, Edges, Learning, Model, Split};
    let dir = temp();
    let net = random_net::alarm_like(200, 260, 5);
    std::fs::write(
        dir.path().join("truth.bif"),
        bnlab::network::bif::write_bif(&net),
    )
    .unwrap();
    let data = bnlab::network::sample::sample(&net, 1000, 6).unwrap();
    bnlab::data::csv::write_discrete_file(&data, dir.path().join("data.csv")).unwrap();
    let mut learning = Learning::default_ensemble();
    learning.runs.algo = bnlab::learn::Algo::from_name("mwst").unwrap();
    learning.runs.restarts = 1;
    let s = bnlab::session::Session {
        version: bnlab::session::VERSION,
        name: "random200".into(),
        seed: 3,
        data: DataSource {
            path: "data.csv".into(),
            sha256: None,
        },
        missing: Default::default(),
        nodes: data
            .names()
            .iter()
            .map(bnlab::prep::spec::NodeSpec::discrete)
            .collect(),
        split: Some(Split::per_state("X0", 20)),
        truth: Some("truth.bif".into()),
        reference: None,
        learning: Some(learning),
        edges: Edges::default(),
        model: Some(Model {
            prior: bnlab::infer::fit::Prior::BDeu { ess: 1.0 },
            target: None,
            evidence: Vec::new(),
            stale: false,
        }),
        results: None,
        history: Vec::new(),
        redo: Vec::new(),
    };
    let path = dir.path().join("random200.ron");
    bnlab::session::save(&s, &path).unwrap();
    let o = bnlab()
        .args(["replay", "--update"])
        .arg(&path)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = dir.path().join("random200.html");
    let doc = report(&path, &out, &[]);
    assert_eq!(doc["replay"], "matches");
    let html = std::fs::read_to_string(&out).unwrap();
    check_page(&html, &path);
    let s = bnlab::session::load(&path).unwrap();
    let r = s.results.as_ref().unwrap();
    assert_eq!(r.dag.len(), 199, "a spanning tree over 200 nodes");
    assert_eq!(count(&html).nodes.len(), 200);
    assert_eq!(count(&html).cells, 40_000);
    // The drawing scrolls in its box; the heat map is scaled to the page's width.
    assert!(html.contains("<div class=\"scroll\" id=\"dag-drawing\">"));
    assert!(html.contains("<div class=\"fit\" id=\"edge-matrix\">"));
    assert!(html.contains(".fit svg{max-width:100%;height:auto}"));
    let bytes = html.len();
    assert!(bytes < 8_000_000, "{bytes} bytes");
}

/// A session copied away from its data: `--no-check` still writes the page, saying why the
/// node plots and the comparison are missing; the replay check fails naming the session.
#[test]
fn report_without_the_data_file_says_what_is_missing() {
    let dir = temp();
    let copy = dir.path().join("car.ron");
    std::fs::copy(example("car"), &copy).unwrap();
    let out = dir.path().join("car.html");
    report(&copy, &out, &["--no-check"]);
    let html = std::fs::read_to_string(&out).unwrap();
    assert!(
        html.contains("No node plots: the session&#39;s data file"),
        "no reason"
    );
    assert!(html.contains("reference not read: "), "no reference reason");
    assert!(html.contains("(recorded; the file could not be read)"));
    let c = count(&html);
    assert_eq!((c.nodes.len(), c.arcs, c.missing), (12, 11, 0));
    let o = bnlab()
        .arg("report")
        .arg(&copy)
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains(&copy.display().to_string()) && err.contains("car6000.csv"),
        "{err}"
    );
}
