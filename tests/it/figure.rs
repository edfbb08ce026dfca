//! The SVG figures (`bnlab::figure`, issue 28): snapshots of the SVG text for small fixed
//! inputs, and structural checks that parse the text (one element per node, arc and cell,
//! every name as `<text>`, well-formed XML), a 200-node drawing, and `bnlab show --svg`.

use bnlab::ensemble::edge_matrix::EdgeMatrix;
use bnlab::ensemble::threshold::Presence;
use bnlab::figure::{
    confusion_svg, dag_svg, edge_matrix_svg, node_svg, share_labels, ConfusionFigure, DagFigure,
    MatrixFigure,
};
use bnlab::infer::confusion::ConfusionMatrix;
use bnlab::network::dag::Dag;
use bnlab::network::dot::read_structure;
use bnlab::network::draw::{self, Highlight, Marks};

use crate::common::{bnlab, network_path};

/// Compares `text` with snapshot `name` (in `tests/snapshots/`); with `BNLAB_FIGURE_DIR`
/// set, also writes it there as `name.svg` to look at.
fn snapshot(name: &str, text: &str) {
    save(name, text);
    let mut settings = insta::Settings::clone_current();
    settings.set_snapshot_path("../snapshots");
    settings.set_prepend_module_to_snapshot(false);
    settings.bind(|| insta::assert_snapshot!(name, text));
}

/// With `BNLAB_FIGURE_DIR` set, writes `text` there as `name.svg` (to look at).
fn save(name: &str, text: &str) {
    if let Some(dir) = std::env::var_os("BNLAB_FIGURE_DIR") {
        std::fs::write(std::path::Path::new(&dir).join(format!("{name}.svg")), text).unwrap();
    }
}

/// A small XML well-formedness check: balanced, properly nested tags, quoted attributes
/// without raw `<`, and only the five named entities or numeric ones; returns the first
/// problem.
fn well_formed(doc: &str) -> Result<(), String> {
    let mut stack: Vec<String> = Vec::new();
    let mut rest = doc;
    let entity_ok = |t: &str| -> Result<(), String> {
        let mut s = t;
        while let Some(k) = s.find('&') {
            let tail = &s[k + 1..];
            let end = tail.find(';').ok_or_else(|| format!("bare & in {t:?}"))?;
            let name = &tail[..end];
            let ok = matches!(name, "amp" | "lt" | "gt" | "quot" | "apos")
                || (name.starts_with('#') && name.len() > 1);
            if !ok {
                return Err(format!("unknown entity &{name}; in {t:?}"));
            }
            s = &tail[end + 1..];
        }
        if t.contains('>') && !t.trim().is_empty() {
            // '>' is allowed in text by XML, but the writer escapes it.
            return Err(format!("raw > in text {t:?}"));
        }
        Ok(())
    };
    let mut roots = 0;
    while let Some(start) = rest.find('<') {
        entity_ok(&rest[..start])?;
        if stack.is_empty() && !rest[..start].trim().is_empty() {
            return Err(format!("text outside the root: {:?}", &rest[..start]));
        }
        let tail = &rest[start..];
        let end = tail.find('>').ok_or("unclosed tag")?;
        let tag = &tail[1..end];
        if tag.contains('<') {
            return Err(format!("< inside a tag: {tag:?}"));
        }
        if let Some(name) = tag.strip_prefix('/') {
            let open = stack
                .pop()
                .ok_or_else(|| format!("</{name}> closes nothing"))?;
            if open != name.trim() {
                return Err(format!("<{open}> closed by </{name}>"));
            }
        } else {
            let self_closing = tag.ends_with('/');
            let body = tag.trim_end_matches('/');
            let name: String = body.chars().take_while(|c| !c.is_whitespace()).collect();
            if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '-') {
                return Err(format!("bad tag name in <{tag}>"));
            }
            // Attributes: name="value" pairs.
            let mut attrs = body[name.len()..].trim();
            while !attrs.is_empty() {
                let eq = attrs
                    .find("=\"")
                    .ok_or_else(|| format!("bad attributes in <{tag}>"))?;
                let an = attrs[..eq].trim();
                if an.is_empty() || an.contains(' ') {
                    return Err(format!("bad attribute name {an:?} in <{tag}>"));
                }
                let v = &attrs[eq + 2..];
                let close = v
                    .find('"')
                    .ok_or_else(|| format!("unquoted value in <{tag}>"))?;
                entity_ok(&v[..close])?;
                attrs = v[close + 1..].trim_start();
            }
            if stack.is_empty() {
                roots += 1;
            }
            if !self_closing {
                stack.push(name);
            }
        }
        rest = &tail[end + 1..];
    }
    if !rest.trim().is_empty() {
        return Err(format!("text after the root: {rest:?}"));
    }
    match (stack.is_empty(), roots) {
        (true, 1) => Ok(()),
        (false, _) => Err(format!("unclosed: {stack:?}")),
        (_, r) => Err(format!("{r} root elements")),
    }
}

/// `xmllint --noout` on `doc` when xmllint is installed (else a printed skip).
fn xmllint(doc: &str) {
    let Ok(out) = std::process::Command::new("xmllint")
        .arg("--version")
        .output()
    else {
        eprintln!("skipped xmllint: not installed (the built-in checker ran)");
        return;
    };
    if !out.status.success() {
        eprintln!("skipped xmllint: it does not run");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("f.svg");
    std::fs::write(&p, doc).unwrap();
    let out = std::process::Command::new("xmllint")
        .arg("--noout")
        .arg(&p)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "xmllint: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn check_xml(doc: &str) {
    if let Err(e) = well_formed(doc) {
        panic!("not well-formed: {e}");
    }
    xmllint(doc);
}

#[test]
fn the_checker_rejects_broken_documents() {
    assert!(well_formed("<svg><g></g></svg>").is_ok());
    assert!(well_formed("<svg><g></svg>").is_err());
    assert!(well_formed("<svg><g/></g></svg>").is_err());
    assert!(well_formed("<svg a=\"1\"><text>a &amp; b</text></svg>").is_ok());
    assert!(well_formed("<svg><text>a & b</text></svg>").is_err());
    assert!(well_formed("<svg a=1></svg>").is_err());
    assert!(well_formed("<svg></svg><svg></svg>").is_err());
}

fn count(doc: &str, pat: &str) -> usize {
    doc.matches(pat).count()
}

/// The `(width, height)` attributes of the root.
fn size(doc: &str) -> (f64, f64) {
    let attr = |name: &str| -> f64 {
        let key = format!(" {name}=\"");
        let head = &doc[..doc.find('>').unwrap()];
        let k = head.find(&key).unwrap() + key.len();
        head[k..k + head[k..].find('"').unwrap()].parse().unwrap()
    };
    (attr("width"), attr("height"))
}

/// An attribute's value in the element starting at `doc[at..]`.
fn attr_at(doc: &str, at: usize, name: &str) -> String {
    let el = &doc[at..at + doc[at..].find('>').unwrap()];
    let key = format!(" {name}=\"");
    let k = el.find(&key).unwrap_or_else(|| panic!("no {name} in {el}")) + key.len();
    el[k..k + el[k..].find('"').unwrap()].to_string()
}

/// Asia from the shared networks, its node index by name.
fn asia() -> (Vec<String>, Dag) {
    read_structure(network_path("asia")).unwrap()
}

fn idx(names: &[String], n: &str) -> usize {
    names.iter().position(|x| x == n).unwrap()
}

/// A DAG that differs from asia's truth: tub -> either missing, lung -> either reversed,
/// smoke -> xray extra, bronc -> dysp forced, asia -> tub forced below the threshold.
fn asia_variant() -> (Vec<String>, Dag, Dag, Marks) {
    let (names, truth) = asia();
    let i = |n: &str| idx(&names, n);
    let mut d = truth.clone();
    assert!(d.remove_edge(i("tub"), i("either")));
    d.try_reverse_edge(i("lung"), i("either")).unwrap();
    d.try_add_edge(i("smoke"), i("xray")).unwrap();
    let forced = [(i("bronc"), i("dysp")), (i("asia"), i("tub"))];
    let below = [(i("asia"), i("tub"))];
    let marks = Marks::new(
        &d,
        &Highlight {
            target: Some(i("dysp")),
            forced: &forced,
            below: &below,
            reference: Some(&truth),
            covered: None,
        },
    );
    (names, d, truth, marks)
}

#[test]
fn the_dag_figure_has_one_group_per_node_and_arc_and_the_legend() {
    let (names, d, _truth, marks) = asia_variant();
    let i = |n: &str| idx(&names, n);
    assert_eq!(marks.shd(), Some(3));
    let mut fig = DagFigure::versus("the truth");
    fig.labels.insert((i("smoke"), i("xray")), "55%".into());
    fig.labels.insert((i("tub"), i("either")), "12%".into());
    let svg = dag_svg(&d, &names, &marks, &fig);
    check_xml(&svg);
    assert_eq!(count(&svg, "<g class=\"node "), names.len());
    for n in &names {
        assert_eq!(count(&svg, &format!("data-node=\"{n}\"")), 1, "{n}");
        assert!(svg.contains(&format!(">{n}</text>")), "{n} as text");
    }
    // Arcs: the DAG's 8, plus the missing tub -> either, dashed.
    assert_eq!(count(&svg, "<g class=\"arc "), d.edge_count() + 1);
    assert_eq!(count(&svg, "<g class=\"arc missing\""), 1);
    for (a, b) in d.edges() {
        let key = format!("data-from=\"{}\" data-to=\"{}\"", names[a], names[b]);
        assert_eq!(count(&svg, &key), 1, "{key}");
    }
    assert!(svg.contains("<g class=\"arc missing\" data-from=\"tub\" data-to=\"either\">"));
    assert!(svg.contains("<g class=\"arc reversed\" data-from=\"either\" data-to=\"lung\">"));
    assert!(svg.contains("<g class=\"arc extra\" data-from=\"smoke\" data-to=\"xray\">"));
    assert!(svg.contains("<g class=\"arc forced\" data-from=\"bronc\" data-to=\"dysp\">"));
    assert!(svg.contains("<g class=\"arc forced-below\" data-from=\"asia\" data-to=\"tub\">"));
    assert!(svg.contains("<g class=\"node target\" data-node=\"dysp\">"));
    assert!(svg.contains("<g class=\"node blanket\" data-node=\"either\">"));
    // Labels, legend and SHD as text.
    assert!(svg.contains(">55%</text>") && svg.contains(">12%</text>"));
    assert!(svg.contains(">vs the truth: SHD 3 (missing 1, extra 1, reversed 1)</text>"));
    assert!(svg.contains(">extra vs the truth: smoke -&gt; xray</text>"));
    assert!(svg.contains(">reversed vs the truth: either -&gt; lung</text>"));
    assert!(svg.contains(">missing vs the truth (dashed): tub -&gt; either</text>"));
    assert!(svg.contains(">forced: bronc -&gt; dysp</text>"));
    assert!(svg.contains(">forced, below the threshold: asia -&gt; tub</text>"));
    // Reversed arcs end in a diamond (4 corners), the others in triangles.
    snapshot("figure_dag_asia", &svg);
}

/// The `x`, `y` of each node's box in the SVG, by node.
fn box_positions(svg: &str, names: &[String]) -> Vec<(f64, f64)> {
    names
        .iter()
        .map(|n| {
            let at = svg.find(&format!("data-node=\"{n}\"")).unwrap();
            let rect = at + svg[at..].find("<rect").unwrap();
            let x: f64 = attr_at(svg, rect, "x").parse().unwrap();
            let y: f64 = attr_at(svg, rect, "y").parse().unwrap();
            (x, y)
        })
        .collect()
}

#[test]
fn the_dag_figure_is_the_layout_of_network_draw_scaled() {
    // Nodes sit where draw::layout_with puts them: x and y are affine in the layout's
    // columns and rows, with the cell size of the figure (8 × 16 px).
    let (names, d, _t, marks) = asia_variant();
    let svg = dag_svg(&d, &names, &marks, &DagFigure::default());
    let lay = draw::layout_with(&marks.drawn_graph(&d), &names, draw::Spacing::NORMAL);
    let pos = box_positions(&svg, &names);
    let (x0, y0) = (
        pos[0].0 - lay.boxes[0].x as f64 * 8.0,
        pos[0].1 - lay.boxes[0].y as f64 * 16.0,
    );
    for (v, b) in lay.boxes.iter().enumerate() {
        assert!(
            (pos[v].0 - (x0 + b.x as f64 * 8.0)).abs() < 0.01,
            "{}",
            names[v]
        );
        assert!(
            (pos[v].1 - (y0 + b.y as f64 * 16.0)).abs() < 0.01,
            "{}",
            names[v]
        );
    }
    // The compact spacing gives a different, smaller drawing.
    let compact = dag_svg(
        &d,
        &names,
        &marks,
        &DagFigure {
            spacing: draw::Spacing::COMPACT,
            legend: false,
            ..DagFigure::default()
        },
    );
    assert!(size(&compact).1 < size(&svg).1);
    assert_eq!(count(&compact, "class=\"legend\""), 0);
}

#[test]
fn share_labels_are_percentages_of_the_dag_arcs() {
    let d = Dag::from_edges(3, &[(0, 1), (2, 1)]).unwrap();
    let share = vec![
        vec![0.0, 0.874, 0.1],
        vec![0.05, 0.0, 0.0],
        vec![0.0, 0.6, 0.0],
    ];
    let l = share_labels(&d, &share);
    assert_eq!(l.len(), 2);
    assert_eq!(l[&(0, 1)], "87%");
    assert_eq!(l[&(2, 1)], "60%");
}

fn matrix3() -> EdgeMatrix {
    EdgeMatrix {
        names: vec!["A".into(), "B&C".into(), "D".into()],
        share: vec![
            vec![0.0, 0.9, 0.3],
            vec![0.05, 0.0, 0.25],
            vec![0.35, 0.4, 0.0],
        ],
        support: vec![vec![20; 3]; 3],
        runs: 20,
    }
}

/// The matrix cells (`rect.cell` with a row) whose class has `class`, as their opening tags.
fn cells_with<'a>(svg: &'a str, class: &str) -> Vec<&'a str> {
    svg.match_indices("<rect class=\"cell")
        .map(|(k, _)| &svg[k..k + svg[k..].find('>').unwrap()])
        .filter(|el| el.contains("data-row="))
        .filter(|el| {
            let c = &el[el.find("class=\"").unwrap() + 7..];
            c[..c.find('"').unwrap()].split(' ').any(|x| x == class)
        })
        .collect()
}

#[test]
fn the_matrix_figure_has_n_squared_cells_with_their_marks() {
    let m = matrix3();
    let opts = MatrixFigure {
        threshold: Some(0.6),
        presence: Presence::Undirected,
        forced: vec![(2, 1)],
        forbidden: vec![(1, 0)],
        title: Some("edge matrix".into()),
    };
    let svg = edge_matrix_svg(&m, &opts);
    check_xml(&svg);
    assert_eq!(count(&svg, "<rect class=\"cell"), 9);
    // Nothing else has class `cell` (the legend's swatches are `key`), so a page's
    // `rect.cell` counts n × n; the marks are outlined on top, one per marked cell and one
    // in the legend.
    assert_eq!(
        count(&svg, "class=\"cell\"") + count(&svg, "class=\"cell "),
        9
    );
    assert_eq!(count(&svg, "class=\"outline above\""), 3 + 1);
    assert_eq!(count(&svg, "class=\"outline forced\""), 1 + 1);
    assert_eq!(count(&svg, "class=\"outline forbidden\""), 1 + 1);
    for i in 0..3 {
        for j in 0..3 {
            let key = format!("data-row=\"{i}\" data-col=\"{j}\"");
            assert_eq!(count(&svg, &key), 1, "{key}");
        }
    }
    assert_eq!(count(&svg, "class=\"cell diag"), 3);
    // Above 0.6 (pair strength): A–B 0.95 kept as A -> B; A–D 0.65 kept as D -> A (0.35 >
    // 0.3); B–D 0.65 kept as D -> B (0.4 > 0.25).
    let above = cells_with(&svg, "above");
    assert_eq!(above.len(), 3, "{above:#?}");
    for (i, j) in [(0, 1), (2, 0), (2, 1)] {
        let key = format!("data-row=\"{i}\" data-col=\"{j}\"");
        assert!(above.iter().any(|a| a.contains(&key)), "{key}: {above:#?}");
    }
    // Both ways (each direction ≥ 0.2): A–D and B–D, both cells of each.
    assert_eq!(cells_with(&svg, "both").len(), 4);
    assert_eq!(
        count(&svg, "class=\"both-mark\""),
        4 + 1,
        "the cells and the key"
    );
    assert!(svg.contains("class=\"cell above both forced\" data-row=\"2\" data-col=\"1\""));
    assert!(svg.contains("class=\"cell forbidden\" data-row=\"1\" data-col=\"0\""));
    // Names (escaped) and tooltips.
    assert_eq!(count(&svg, ">B&amp;C</text>"), 2, "row and column label");
    assert!(svg.contains("<title>A -&gt; B&amp;C: 90% (above the threshold)</title>"));
    assert!(svg
        .contains("<title>D -&gt; B&amp;C: 40% (above the threshold, both ways, forced)</title>"));
    assert!(svg.contains(">threshold 0.6 on the pair strength"));
    snapshot("figure_matrix_3x3", &svg);
    // The directed rule keeps only A -> B (0.9 ≥ 0.6).
    let directed = edge_matrix_svg(
        &m,
        &MatrixFigure {
            presence: Presence::Directed,
            ..opts
        },
    );
    assert_eq!(cells_with(&directed, "above").len(), 1);
}

#[test]
fn a_200_node_dag_and_matrix_render_at_sane_sizes() {
    use rand::Rng;
    let n = 200;
    let mut rng = bnlab::rng::rng_from_seed(28);
    let mut d = Dag::new(n);
    for a in 0..n {
        for b in a + 1..n {
            if rng.random::<f64>() < 0.012 {
                d.try_add_edge(a, b).unwrap();
            }
        }
    }
    let names: Vec<String> = (0..n).map(|v| format!("node{v}")).collect();
    let svg = dag_svg(
        &d,
        &names,
        &Marks::new(&d, &Highlight::default()),
        &DagFigure::default(),
    );
    check_xml(&svg);
    assert_eq!(count(&svg, "<g class=\"node "), n);
    assert_eq!(count(&svg, "<g class=\"arc "), d.edge_count());
    assert!(d.edge_count() > 150, "{}", d.edge_count());
    save("dag_200", &svg);
    let (w, h) = size(&svg);
    let lay = draw::layout(&d, &names);
    assert!(
        w >= lay.width as f64 * 8.0 && w < lay.width as f64 * 8.0 + 2000.0,
        "{w}"
    );
    assert!(h >= lay.height as f64 * 16.0 && h < 40_000.0, "{h}");
    // The matrix: 40 000 cells of 6 px, every other name shown.
    let share: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            (0..n)
                .map(|j| if d.has_edge(i, j) { 0.8 } else { 0.0 })
                .collect()
        })
        .collect();
    let m = EdgeMatrix {
        names: names.clone(),
        share,
        support: vec![vec![10; n]; n],
        runs: 10,
    };
    let svg = edge_matrix_svg(
        &m,
        &MatrixFigure {
            threshold: Some(0.5),
            ..MatrixFigure::default()
        },
    );
    check_xml(&svg);
    save("matrix_200", &svg);
    assert_eq!(count(&svg, "<rect class=\"cell"), n * n);
    assert_eq!(cells_with(&svg, "above").len(), d.edge_count());
    assert_eq!(count(&svg, "class=\"row-label\""), n / 2);
    let (w, h) = size(&svg);
    assert!((1200.0..1600.0).contains(&w), "{w}");
    assert!((1200.0..1700.0).contains(&h), "{h}");
    assert!(svg.len() < 6_000_000, "{} bytes", svg.len());
}

fn car_confusion() -> ConfusionMatrix {
    // sessions/car_cv.ron's naive Bayes baseline.
    ConfusionMatrix {
        target: "Starts".into(),
        states: vec!["no".into(), "yes".into()],
        counts: vec![vec![2400, 338], vec![347, 2915]],
        mean_posterior: vec![vec![0.78171, 0.21829], vec![0.20793, 0.79207]],
    }
}

#[test]
fn the_confusion_figure_has_counts_posteriors_recall_and_accuracy() {
    let c = car_confusion();
    let opts = ConfusionFigure {
        title: Some("Starts".into()),
        notes: vec!["naive Bayes baseline".into()],
    };
    let svg = confusion_svg(&c, &opts);
    check_xml(&svg);
    assert_eq!(count(&svg, "<rect class=\"count"), 4);
    assert_eq!(count(&svg, "<rect class=\"posterior"), 4);
    assert_eq!(count(&svg, "<rect class=\"cell"), 0);
    for v in ["2400", "338", "347", "2915", "0.78", "0.21", "0.79"] {
        assert!(svg.contains(&format!(">{v}</text>")), "{v}");
    }
    // (2400 + 2915) / 6000 = 88.6 %; recall 2400 / 2738 = 87.7 %, 2915 / 3262 = 89.4 %.
    assert!(svg.contains(">accuracy 88.6% (5315 of 6000 rows), target Starts</text>"));
    assert!(svg.contains(">recall 87.7%</text>") && svg.contains(">recall 89.4%</text>"));
    assert!(svg.contains(">naive Bayes baseline</text>"));
    snapshot("figure_confusion_car", &svg);
}

/// Node views of each kind from a small fixed table: a 1-d equal-width grid, a 1-d
/// two-component mixture, a Gaussian node and a 2-d grid.
fn views() -> Vec<bnlab::prep::view::NodeView> {
    use bnlab::data::mixed::MixedTable;
    use bnlab::data::raw::RawCsv;
    let mut text = String::from("g,m,n,p.0,p.1\n");
    for i in 0..60 {
        let e = (i % 7) as f64 * 0.1;
        let m = if i % 3 == 0 { 5.0 + e } else { e };
        text.push_str(&format!(
            "{},{m},{},{},{}\n",
            i % 10,
            (i % 11) as f64 - 5.0 + e,
            i % 6,
            (i * 7) % 9
        ));
    }
    let raw = RawCsv::parse("v.csv", text.as_bytes()).unwrap();
    let t = MixedTable::from_raw(&raw).unwrap();
    let specs = bnlab::prep::spec::parse_specs(
        "s.ron",
        "[(name: \"g\", kind: Continuous(discretize: EqualWidth(bins: [3]))),
          (name: \"m\", kind: Continuous(discretize: Gmm(components: Fixed(2)))),
          (name: \"n\", kind: Continuous(model: Gaussian)),
          (name: \"p\", kind: Continuous(columns: Prefix(\"p.\"), discretize: EqualWidth(bins: [2, 3])))]",
    )
    .unwrap();
    let p = bnlab::prep::pipeline::prepare(&t, &specs, 7).unwrap();
    bnlab::prep::view::node_views(&t, &p.prepared)
        .unwrap()
        .into_iter()
        .map(|v| v.unwrap())
        .collect()
}

#[test]
fn node_plots_show_bars_boundaries_states_and_densities() {
    let views = views();
    for (v, kind) in views.iter().zip(["grid", "gmm", "gaussian", "grid2d"]) {
        let svg = node_svg(v);
        check_xml(&svg);
        // Bars: one per non-empty bin, their counts summing to the rows (from the titles).
        let rows: usize = svg
            .match_indices("<rect class=\"bar\"")
            .map(|(k, _)| {
                let t = &svg[k..];
                let t = &t[t.find("<title>").unwrap() + 7..];
                let t = &t[t.find("): ").unwrap() + 3..];
                t[..t.find(' ').unwrap()].parse::<usize>().unwrap()
            })
            .sum();
        assert_eq!(rows, v.x.len(), "{kind}");
        let inside = v
            .boundaries_x
            .iter()
            .filter(|b| **b >= v.x_range.0 && **b <= v.x_range.1)
            .count();
        let lines = svg.matches("class=\"boundary\"").count();
        let extra_2d = if kind == "grid2d" {
            v.boundaries_x.len() + v.boundaries_y.len()
        } else {
            0
        };
        assert_eq!(lines, inside + extra_2d, "{kind}");
        let root = &svg[..svg.find('>').unwrap()];
        assert!(
            root.contains(&format!(" data-node=\"{}\"", v.name)),
            "{root}"
        );
        assert!(root.contains("class=\"bnlab-figure bnlab-node\""), "{root}");
        match kind {
            "grid" => {
                assert_eq!(v.boundaries_x, vec![3.0, 6.0]);
                for s in ["b0", "b1", "b2"] {
                    assert!(svg.contains(&format!(">{s}</text>")), "{kind} {s}");
                }
                assert!(svg.contains(">3</text>") && svg.contains(">6</text>"));
                assert_eq!(count(&svg, "class=\"component\""), 0);
            }
            "gmm" => {
                assert_eq!(count(&svg, "<g class=\"component\""), 2);
                assert_eq!(count(&svg, "class=\"mixture\""), 1);
                for s in &v.state_names {
                    assert!(svg.contains(&format!(">{s}</text>")), "{kind} {s}");
                }
            }
            "gaussian" => {
                assert_eq!(count(&svg, "<g class=\"density\""), 1);
                assert!(svg.contains(">mean</text>") && svg.contains(">+1sd</text>"));
            }
            _ => {
                assert_eq!(v.dims, 2);
                assert!(svg.contains("class=\"density-2d\""));
                assert!(svg.contains(">b1.2</text>"));
            }
        }
        snapshot(&format!("figure_node_{kind}"), &svg);
    }
}

#[test]
fn show_svg_writes_the_figure_and_keeps_the_text_output() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("asia.svg");
    let asia_path = network_path("asia");
    let run = |args: &[&str]| {
        let o = bnlab().args(args).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8(o.stdout).unwrap()
    };
    let p = asia_path.to_str().unwrap();
    let stdout = run(&[
        "show",
        p,
        "--target",
        "dysp",
        "--svg",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(stdout.is_empty());
    let file = std::fs::read_to_string(&out).unwrap();
    let (names, d) = asia();
    let marks = Marks::new(
        &d,
        &Highlight {
            target: Some(idx(&names, "dysp")),
            ..Highlight::default()
        },
    );
    assert_eq!(
        file,
        dag_svg(&d, &names, &marks, &DagFigure::versus("the truth"))
    );
    check_xml(&file);
    // To stdout without -o; the text drawing unchanged without --svg.
    assert_eq!(run(&["show", p, "--target", "dysp", "--svg"]), file);
    assert_eq!(
        run(&["show", p, "--target", "dysp"]),
        draw::to_text(&d, &names, &marks, "the truth")
    );
    // -o needs --svg.
    let o = bnlab().args(["show", p, "-o", "x.svg"]).output().unwrap();
    assert!(!o.status.success());
}

#[test]
fn show_svg_of_a_session_labels_arcs_with_shares() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("grasp.svg");
    let root = crate::common::root();
    let o = bnlab()
        .args(["show"])
        .arg(root.join("sessions/grasp.ron"))
        .args(["--truth"])
        .arg(root.join("data/grasp/truth.dot"))
        .args(["--target", "task", "--svg", "-o"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let svg = std::fs::read_to_string(&out).unwrap();
    check_xml(&svg);
    let net = bnlab::session::reference::read_network(&root.join("sessions/grasp.ron")).unwrap();
    let m = net.matrix.unwrap();
    assert_eq!(count(&svg, "<g class=\"node "), net.names.len());
    assert_eq!(
        count(&svg, "<g class=\"arc ") - count(&svg, "<g class=\"arc missing\""),
        net.dag.edge_count()
    );
    for (a, b) in net.dag.edges() {
        let label = format!("{}%", (m.share[a][b] * 100.0).round() as i64);
        let key = format!(
            "data-from=\"{}\" data-to=\"{}\"",
            net.names[a], net.names[b]
        );
        let at = svg.find(&key).unwrap();
        let group = &svg[at..at + svg[at..].find("</g>").unwrap()];
        assert!(
            group.contains(&format!(">{label}</text>")),
            "{key}: {group}"
        );
    }
    assert!(svg.contains(&format!(
        ">arc labels: share of the {} runs with the arc</text>",
        m.runs
    )));
    // The labels (10 px text, 0.6 em per character) overlap neither each other nor a box.
    let boxes: Vec<(f64, f64, f64, f64)> = svg
        .match_indices("<text x=\"")
        .filter(|(k, _)| svg[*k..k + svg[*k..].find('>').unwrap()].contains(" class=\"label\""))
        .map(|(k, _)| {
            let x: f64 = attr_at(&svg, k, "x").parse().unwrap();
            let y: f64 = attr_at(&svg, k, "y").parse().unwrap();
            let text = &svg[k + svg[k..].find('>').unwrap() + 1..];
            let w = text[..text.find('<').unwrap()].chars().count() as f64 * 6.0;
            (x - w / 2.0, y - 10.0, x + w / 2.0, y)
        })
        .collect();
    assert_eq!(boxes.len(), net.dag.edge_count());
    let nodes: Vec<(f64, f64, f64, f64)> = net
        .names
        .iter()
        .map(|n| {
            let at = svg.find(&format!("data-node=\"{n}\"")).unwrap();
            let r = at + svg[at..].find("<rect").unwrap();
            let f = |a: &str| attr_at(&svg, r, a).parse::<f64>().unwrap();
            (f("x"), f("y"), f("x") + f("width"), f("y") + f("height"))
        })
        .collect();
    let overlap = |a: &(f64, f64, f64, f64), b: &(f64, f64, f64, f64)| {
        a.0 < b.2 && b.0 < a.2 && a.1 < b.3 && b.1 < a.3
    };
    for (i, a) in boxes.iter().enumerate() {
        for b in &boxes[..i] {
            assert!(!overlap(a, b), "labels at {a:?} and {b:?} overlap");
        }
        for b in &nodes {
            assert!(!overlap(a, b), "label at {a:?} overlaps the box {b:?}");
        }
    }
    assert!(svg.contains(">vs the truth: SHD "));
}

#[test]
fn the_grasp_matrix_marks_every_arc_the_threshold_keeps() {
    // The session's DAG comes from its matrix by the threshold rule, so each of its arcs is
    // either forced or a cell marked `above`; forced and forbidden arcs are marked as such.
    let root = crate::common::root();
    let path = root.join("sessions/grasp.ron");
    let s = bnlab::session::load(&path).unwrap();
    let net = bnlab::session::reference::read_network(&path).unwrap();
    let m = net.matrix.unwrap();
    let r = s.results.as_ref().unwrap();
    let at = |n: &str| m.names.iter().position(|x| x == n).unwrap();
    let arcs = |v: &[(String, String)]| -> Vec<(usize, usize)> {
        v.iter().map(|(a, b)| (at(a), at(b))).collect()
    };
    let opts = MatrixFigure {
        threshold: r.threshold,
        presence: s.edges.presence,
        forced: arcs(&s.edges.forced),
        forbidden: arcs(&s.edges.forbidden),
        title: Some("grasp".into()),
    };
    assert!(
        !opts.forced.is_empty() || !opts.forbidden.is_empty(),
        "the session has edits"
    );
    let svg = edge_matrix_svg(&m, &opts);
    check_xml(&svg);
    let n = m.n();
    assert_eq!(cells_with(&svg, "cell").len(), n * n);
    let key = |(a, b): (usize, usize)| format!("data-row=\"{a}\" data-col=\"{b}\"");
    let above = cells_with(&svg, "above");
    let forced = cells_with(&svg, "forced");
    for arc in net.dag.edges() {
        let k = key(arc);
        let marked = above.iter().chain(&forced).any(|c| c.contains(&k));
        assert!(marked, "{} -> {}", m.names[arc.0], m.names[arc.1]);
    }
    assert_eq!(forced.len(), opts.forced.len());
    assert_eq!(cells_with(&svg, "forbidden").len(), opts.forbidden.len());
    for &arc in &opts.forbidden {
        assert!(!net.dag.has_edge(arc.0, arc.1));
    }
    // Every both-ways pair of the matrix is marked in both its cells.
    assert_eq!(
        cells_with(&svg, "both").len(),
        2 * m.both_ways_pairs().len()
    );
    save("grasp_matrix", &svg);
}

#[test]
fn names_with_markup_characters_stay_escaped_text() {
    let names: Vec<String> = ["a<b", "c&d", "e\"f'", "größe"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let d = Dag::from_edges(4, &[(0, 1), (1, 2), (0, 3)]).unwrap();
    let t = Dag::from_edges(4, &[(1, 0), (2, 3)]).unwrap();
    let marks = Marks::new(
        &d,
        &Highlight {
            target: Some(1),
            reference: Some(&t),
            ..Highlight::default()
        },
    );
    let svg = dag_svg(&d, &names, &marks, &DagFigure::versus("<ref>"));
    check_xml(&svg);
    for (raw, esc) in [
        ("a<b", "a&lt;b"),
        ("c&d", "c&amp;d"),
        ("e\"f'", "e&quot;f&apos;"),
        ("größe", "größe"),
    ] {
        assert!(svg.contains(&format!(">{esc}</text>")), "{raw}");
        assert!(svg.contains(&format!("data-node=\"{esc}\"")), "{raw}");
    }
    assert!(svg.contains("vs &lt;ref&gt;: SHD"));
    let m = EdgeMatrix {
        names: names.clone(),
        share: vec![vec![0.5; 4]; 4],
        support: vec![vec![2; 4]; 4],
        runs: 2,
    };
    check_xml(&edge_matrix_svg(&m, &MatrixFigure::default()));
    let c = ConfusionMatrix {
        target: "<t>".into(),
        states: names,
        counts: vec![vec![1; 4]; 4],
        mean_posterior: vec![vec![0.25; 4]; 4],
    };
    check_xml(&confusion_svg(&c, &ConfusionFigure::default()));
}

#[test]
fn every_continuous_grasp_node_has_a_plot_of_its_rows_and_states() {
    // The grasp session's prepared nodes (grids, 1-d and multi-dimensional mixtures after
    // PCA, soft nodes): every plot is well-formed, its bars count every row, each state mark
    // inside the plotted range is named, and all of them together stay small (the report's
    // budget is 1 MB).
    let root = crate::common::root();
    let s = bnlab::session::load(&root.join("sessions/grasp.ron")).unwrap();
    let base = root.join("sessions");
    let loaded = bnlab::session::compute::load_data(&s, &base).unwrap();
    let p = bnlab::session::compute::prepare_stage(&s, &base, &loaded.table).unwrap();
    let views = bnlab::prep::view::node_views(&loaded.table, &p.prep.prepared).unwrap();
    let views: Vec<_> = views.into_iter().flatten().collect();
    assert!(views.len() >= 10, "{} continuous nodes", views.len());
    assert!(views.iter().any(|v| v.dims >= 2) && views.iter().any(|v| v.dims == 1));
    let mut total = 0;
    for v in &views {
        let svg = node_svg(v);
        check_xml(&svg);
        total += svg.len();
        let rows: usize = svg
            .match_indices("<rect class=\"bar\"")
            .map(|(k, _)| {
                let t = &svg[k..];
                let t = &t[t.find("<title>").unwrap() + 7..];
                let t = &t[t.find("): ").unwrap() + 3..];
                t[..t.find(' ').unwrap()].parse::<usize>().unwrap()
            })
            .sum();
        let finite = v.x.iter().filter(|x| x.is_finite()).count();
        assert_eq!(rows, finite, "{}", v.name);
        let (lo, hi) = v.x_range;
        for m in &v.marks {
            let inside_y = v.y_range.is_none_or(|(a, b)| m.y >= a && m.y <= b);
            if m.x >= lo && m.x <= hi && inside_y {
                let shown = m.name.split('.').next().unwrap();
                assert!(
                    svg.contains(&format!(">{}</text>", m.name))
                        || svg.contains(&format!(">{shown}</text>")),
                    "{}: {}",
                    v.name,
                    m.name
                );
            }
        }
        save(&format!("grasp_node_{}", v.name), &svg);
    }
    assert!(total < 300_000, "{total} bytes");
}

#[test]
fn show_svg_works_on_every_example_session() {
    let root = crate::common::root();
    let mut seen = 0;
    for entry in std::fs::read_dir(root.join("sessions")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "ron") {
            continue;
        }
        let o = bnlab()
            .arg("show")
            .arg(&path)
            .arg("--svg")
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "{}: {}",
            path.display(),
            String::from_utf8_lossy(&o.stderr)
        );
        let svg = String::from_utf8(o.stdout).unwrap();
        check_xml(&svg);
        let net = bnlab::session::reference::read_network(&path).unwrap();
        assert_eq!(
            count(&svg, "<g class=\"node "),
            net.names.len(),
            "{}",
            path.display()
        );
        assert_eq!(
            count(&svg, "<g class=\"arc "),
            net.dag.edge_count(),
            "{}",
            path.display()
        );
        seen += 1;
    }
    assert!(seen >= 5, "{seen} sessions");
}

#[test]
fn empty_inputs_give_well_formed_figures() {
    let d = Dag::new(0);
    let svg = dag_svg(&d, &[], &Marks::default(), &DagFigure::default());
    check_xml(&svg);
    assert_eq!(count(&svg, "<g class=\"node "), 0);
    let m = EdgeMatrix {
        names: vec![],
        share: vec![],
        support: vec![],
        runs: 0,
    };
    check_xml(&edge_matrix_svg(&m, &MatrixFigure::default()));
    let c = ConfusionMatrix {
        target: "t".into(),
        states: vec!["a".into()],
        counts: vec![vec![0]],
        mean_posterior: vec![vec![0.0]],
    };
    let svg = confusion_svg(&c, &ConfusionFigure::default());
    check_xml(&svg);
    assert!(
        svg.contains(">recall -</text>"),
        "a state without rows has no recall"
    );
    // A node whose rows are all equal (no range) and one without rows.
    let mut v = views().remove(0);
    v.x = vec![2.0; 5];
    v.states = vec![0; 5];
    v.x_range = (2.0, 2.0);
    check_xml(&node_svg(&v));
    v.x.clear();
    v.states.clear();
    check_xml(&node_svg(&v));
}
