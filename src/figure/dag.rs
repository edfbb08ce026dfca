//! The thresholded DAG as an SVG drawing, from the layered layout of [`crate::network::draw`]
//! (the TUI's DAG pane and `bnlab show`): the same boxes, layers and arc waypoints, scaled
//! from character cells to pixels ([`CELL_W`] × [`CELL_H`]); arcs are smooth cubic paths
//! through the waypoints ending in an arrowhead, and the highlights are those of
//! [`Marks`]: the target and its Markov blanket, forced arcs (below the threshold or not),
//! and extra, reversed and missing (dashed) arcs against a reference, with a legend that
//! lists every arc of each kind and the SHD, as [`draw::to_text`] does.
//!
//! DOM conventions (the report's browser test relies on them):
//! - the root `<svg>` has classes `bnlab-figure bnlab-dag`, and `width`/`height` in px of the
//!   whole drawing (a page scrolls a large one; nothing is scaled down);
//! - one `<g class="node …" data-node="NAME">` per node (extra classes `target`,
//!   `blanket`), holding a `<rect>`, a `<text>` with the name and a `<title>`;
//! - one `<g class="arc …" data-from="A" data-to="B">` per drawn arc: every arc of the DAG,
//!   plus the reference's missing arcs that can be drawn, which have class `arc missing`,
//!   so `g.arc:not(.missing)` counts exactly the DAG's arcs. The other mark classes are
//!   `blanket`, `extra`, `reversed`, `forced` and `forced-below`. An arc group holds a
//!   `<title>`, a `<path class="line">`, a `<path class="head">` and, when the arc has a
//!   label, a `<text class="label">`;
//! - the legend is a `<g class="legend">` of `<text>` lines (swatches are `<g class="key …">`,
//!   never `node` or `arc`).

use std::collections::BTreeMap;

use crate::figure::svg::{num, percent, text_width, wrap_list, Svg};
use crate::network::dag::Dag;
use crate::network::draw::{self, ArcMark, Marks, NodeMark, Spacing};

/// Pixels per layout column.
pub const CELL_W: f64 = 8.0;
/// Pixels per layout row.
pub const CELL_H: f64 = 16.0;
/// Margin around the drawing, px.
const MARGIN: f64 = 12.0;
/// Font size of node names, px (0.6 em per character fits a column of [`CELL_W`]).
const FONT: f64 = 12.0;
/// Legend line height, px.
const LINE: f64 = 16.0;
/// Arrowhead length and half width, px.
const HEAD: (f64, f64) = (8.0, 4.0);

/// What a DAG figure shows besides the DAG and its marks.
#[derive(Debug, Clone, PartialEq)]
pub struct DagFigure {
    /// Per-arc labels by (from, to), such as arc shares (`"87%"`, [`share_labels`]); arcs
    /// without an entry have no label. Missing arcs may have one too.
    pub labels: BTreeMap<(usize, usize), String>,
    /// What the reference is called in the legend (`"the truth"`, `"the reference"`).
    pub vs: String,
    /// A title above the drawing.
    pub title: Option<String>,
    /// Lines of text under the legend (what the labels mean, the threshold, ...).
    pub notes: Vec<String>,
    /// Whether the legend is drawn.
    pub legend: bool,
    /// The layout's spacing ([`Spacing::NORMAL`] by default).
    pub spacing: Spacing,
}

impl Default for DagFigure {
    fn default() -> Self {
        DagFigure {
            labels: BTreeMap::new(),
            vs: "the reference".into(),
            title: None,
            notes: Vec::new(),
            legend: true,
            spacing: Spacing::NORMAL,
        }
    }
}

impl DagFigure {
    /// A figure whose reference is called `vs` (`"the truth"`), otherwise the defaults.
    pub fn versus(vs: &str) -> DagFigure {
        DagFigure {
            vs: vs.into(),
            ..DagFigure::default()
        }
    }
}

/// Labels for the arcs of `dag`: the directed share `share[a][b]` of each arc as a whole
/// percentage (`"87%"`), as the arcs of `bnlab ensemble -o`'s DOT file are labelled.
pub fn share_labels(dag: &Dag, share: &[Vec<f64>]) -> BTreeMap<(usize, usize), String> {
    dag.edges()
        .into_iter()
        .filter_map(|(a, b)| {
            let s = *share.get(a)?.get(b)?;
            Some(((a, b), percent(s)))
        })
        .collect()
}

/// The CSS class of an arc mark.
pub fn arc_class(m: ArcMark) -> &'static str {
    match m {
        ArcMark::Plain => "plain",
        ArcMark::Blanket => "blanket",
        ArcMark::Missing => "missing",
        ArcMark::Reversed => "reversed",
        ArcMark::Extra => "extra",
        ArcMark::Forced => "forced",
        ArcMark::ForcedBelow => "forced-below",
    }
}

/// The CSS class of a node mark.
pub fn node_class(m: NodeMark) -> &'static str {
    match m {
        NodeMark::Plain => "plain",
        NodeMark::Blanket => "blanket",
        NodeMark::Target => "target",
    }
}

const STYLE: &[&str] = &[
    "& { background: #ffffff; }",
    "text { font-size: 12px; fill: #1a1a1a; }",
    ".title { font-size: 14px; font-weight: bold; }",
    ".node rect, .key rect { fill: #f2f2f2; stroke: #404040; stroke-width: 1; }",
    ".node text { text-anchor: middle; }",
    ".blanket rect { fill: #dbe9f6; stroke: #2171b5; }",
    ".target rect { fill: #fdd49e; stroke: #d94801; stroke-width: 2; }",
    ".line { fill: none; stroke: #595959; stroke-width: 1.2; }",
    ".head { fill: #595959; stroke: none; }",
    ".blanket .line { stroke: #2171b5; }",
    ".blanket .head { fill: #2171b5; }",
    ".extra .line { stroke: #d62728; stroke-width: 1.8; }",
    ".extra .head { fill: #d62728; }",
    ".reversed .line { stroke: #7b3294; stroke-width: 1.8; }",
    ".reversed .head { fill: #7b3294; }",
    ".missing .line { stroke: #8c8c8c; stroke-dasharray: 5 4; }",
    ".missing .head { fill: #ffffff; stroke: #8c8c8c; stroke-width: 1.2; }",
    ".forced .line { stroke: #1b7837; stroke-width: 2.6; }",
    ".forced .head { fill: #1b7837; }",
    ".forced-below .line { stroke: #1b7837; stroke-width: 2.6; stroke-dasharray: 2 2; }",
    ".forced-below .head { fill: #1b7837; }",
    ".label { font-size: 10px; text-anchor: middle; fill: #333333; paint-order: stroke; \
     stroke: #ffffff; stroke-width: 3px; }",
    ".legend text { font-size: 12px; }",
];

/// The cubic Bézier segments of a smooth curve through `p`, as (first control, second
/// control, end) per segment: each segment leaves and enters its waypoints vertically
/// (controls halfway down, above its ends), so arcs leave and enter boxes straight, bend
/// smoothly at the waypoints, and never swing outside the waypoints' bounding box.
fn smooth(p: &[(f64, f64)]) -> Vec<[(f64, f64); 3]> {
    p.windows(2)
        .map(|w| {
            let (a, b) = (w[0], w[1]);
            let mid = (a.1 + b.1) / 2.0;
            [(a.0, mid), (b.0, mid), b]
        })
        .collect()
}

/// Path data of the curve from `start` through `segs`, moved right by `dx`.
fn curve_d(start: (f64, f64), segs: &[[(f64, f64); 3]], dx: f64) -> String {
    let mut d = format!("M{} {}", num(start.0 + dx), num(start.1));
    for [c1, c2, e] in segs {
        d.push_str(&format!(
            " C{} {} {} {} {} {}",
            num(c1.0 + dx),
            num(c1.1),
            num(c2.0 + dx),
            num(c2.1),
            num(e.0 + dx),
            num(e.1)
        ));
    }
    d
}

/// The arrowhead of mark `m` with its tip at `tip`, pointing down: a triangle, or a
/// diamond for a reversed arc (the TUI's `◆`).
fn head(m: ArcMark, (x, y): (f64, f64)) -> String {
    let (l, w) = HEAD;
    if m == ArcMark::Reversed {
        format!(
            "M{} {} L{} {} L{} {} L{} {} Z",
            num(x),
            num(y),
            num(x - w),
            num(y - l / 2.0),
            num(x),
            num(y - l),
            num(x + w),
            num(y - l / 2.0)
        )
    } else {
        format!(
            "M{} {} L{} {} L{} {} Z",
            num(x),
            num(y),
            num(x - w),
            num(y - l),
            num(x + w),
            num(y - l)
        )
    }
}

/// The point at `t` of the cubic from `p0` with controls `c` (`[c1, c2, end]`).
fn bezier(p0: (f64, f64), c: &[(f64, f64); 3], t: f64) -> (f64, f64) {
    let u = 1.0 - t;
    let (a, b, cc, d) = (u * u * u, 3.0 * u * u * t, 3.0 * u * t * t, t * t * t);
    (
        a * p0.0 + b * c[0].0 + cc * c[1].0 + d * c[2].0,
        a * p0.1 + b * c[0].1 + cc * c[1].1 + d * c[2].1,
    )
}

/// A rectangle `(x0, y0, x1, y1)`.
type BoxPx = (f64, f64, f64, f64);

fn overlaps(a: &BoxPx, b: &BoxPx) -> bool {
    a.0 < b.2 && b.0 < a.2 && a.1 < b.3 && b.1 < a.3
}

/// Where an arc's label goes: the first point on the arc (the middle of its middle segment,
/// then of the others, nearest the middle first, then their quarters) where the label's box
/// of `w` × `h` px overlaps no box in `taken` (node boxes and labels placed before);
/// the middle of the middle segment when every point is taken. The route is moved right by
/// `dx` first, as the drawing is.
fn label_spot(route: &Route, dx: f64, w: f64, h: f64, taken: &[BoxPx]) -> (f64, f64) {
    let n = route.segs.len();
    let start = |k: usize| {
        if k == 0 {
            route.pts[0]
        } else {
            route.segs[k - 1][2]
        }
    };
    let mid = n / 2;
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by_key(|&k| (k as i64 - mid as i64).abs());
    let candidates = [0.5, 0.3, 0.7]
        .iter()
        .flat_map(|&t| order.iter().map(move |&k| (k, t)))
        .map(|(k, t)| bezier(start(k), &route.segs[k], t))
        .map(|(x, y)| (x + dx, y));
    let first = bezier(start(mid), &route.segs[mid], 0.5);
    let first = (first.0 + dx, first.1);
    for (x, y) in candidates {
        let b = (x - w / 2.0, y - h / 2.0, x + w / 2.0, y + h / 2.0);
        if !taken.iter().any(|t| overlaps(t, &b)) {
            return (x, y);
        }
    }
    first
}

/// An arc in px: its waypoints (the last at the arrowhead's base), the arrowhead's tip and
/// the curve's segments.
struct Route {
    tip: (f64, f64),
    pts: Vec<(f64, f64)>,
    segs: Vec<[(f64, f64); 3]>,
}

/// One legend entry: a swatch (an arc or node class, or none) and its text lines.
struct Entry {
    key: Option<(&'static str, bool)>,
    lines: Vec<String>,
}

/// The legend of `marks` (the lists of [`draw::to_text`], wrapped at `width` characters).
fn legend(marks: &Marks, labels: &[String], vs: &str, width: usize) -> Vec<Entry> {
    let name = |v: usize| labels.get(v).cloned().unwrap_or_else(|| v.to_string());
    let arcs = |v: &[(usize, usize)], tag: &dyn Fn((usize, usize)) -> &'static str| {
        v.iter()
            .map(|&(a, b)| format!("{} -> {}{}", name(a), name(b), tag((a, b))))
            .collect::<Vec<_>>()
    };
    let none = |_| "";
    let mut out = Vec::new();
    let mut push = |key: Option<(&'static str, bool)>, head: String, items: Vec<String>| {
        if !items.is_empty() {
            out.push(Entry {
                key,
                lines: wrap_list(&format!("{head}:"), &items, width),
            });
        }
    };
    if let Some(t) = marks.nodes.iter().position(|m| *m == NodeMark::Target) {
        push(Some(("target", true)), "target".into(), vec![name(t)]);
        let mb: Vec<String> = (0..marks.nodes.len())
            .filter(|&v| marks.node(v) == NodeMark::Blanket)
            .map(name)
            .collect();
        push(
            Some(("blanket", true)),
            format!("Markov blanket of {}", name(t)),
            mb,
        );
    }
    let above: Vec<(usize, usize)> = marks
        .forced
        .iter()
        .copied()
        .filter(|a| !marks.forced_below.contains(a))
        .collect();
    push(
        Some(("forced", false)),
        "forced".into(),
        arcs(&above, &none),
    );
    push(
        Some(("forced-below", false)),
        "forced, below the threshold".into(),
        arcs(&marks.forced_below, &none),
    );
    if let Some(shd) = marks.shd() {
        push(
            None,
            format!("vs {vs}"),
            vec![format!(
                "SHD {shd} (missing {}, extra {}, reversed {})",
                marks.missing.len(),
                marks.extra.len(),
                marks.reversed.len()
            )],
        );
    }
    let forced = |arc| {
        if marks.forced.contains(&arc) {
            " (forced)"
        } else {
            ""
        }
    };
    push(
        Some(("extra", false)),
        format!("extra vs {vs}"),
        arcs(&marks.extra, &forced),
    );
    push(
        Some(("reversed", false)),
        format!("reversed vs {vs}"),
        arcs(&marks.reversed, &forced),
    );
    let drawn: Vec<(usize, usize)> = marks
        .missing
        .iter()
        .copied()
        .filter(|a| !marks.hidden.contains(a))
        .collect();
    push(
        Some(("missing", false)),
        format!("missing vs {vs} (dashed)"),
        arcs(&drawn, &none),
    );
    push(
        None,
        format!("missing vs {vs}, not drawn (they would close a cycle)"),
        arcs(&marks.hidden, &none),
    );
    out
}

/// The SVG drawing of `dag` with node names `names` and highlights `marks` (which also
/// decide the missing arcs drawn, [`Marks::drawn_graph`]); see the module docs for what it
/// holds. The layout is [`draw::layout_with`]'s, so it matches the TUI and `bnlab show`.
#[expect(
    clippy::too_many_lines,
    reason = "not split yet (issue 31 §8): one SVG writer, element by element in drawing order"
)]
pub fn dag_svg(dag: &Dag, names: &[String], marks: &Marks, opts: &DagFigure) -> String {
    let drawn = marks.drawn_graph(dag);
    let lay = draw::layout_with(&drawn, names, opts.spacing);
    let top = MARGIN
        + if opts.title.is_some() {
            LINE + 6.0
        } else {
            0.0
        };
    // Arcs in px (before the shift below), ending at their arrowhead's base.
    let routes: Vec<Route> = lay
        .arcs
        .iter()
        .map(|arc| {
            let mut pts: Vec<(f64, f64)> = arc
                .points
                .iter()
                .map(|&(x, y)| (x * CELL_W, top + y * CELL_H))
                .collect();
            #[expect(
                clippy::expect_used,
                reason = "the layout routes every arc through at least its two end points"
            )]
            let tip = *pts.last().expect("a route has two points");
            if let Some(last) = pts.last_mut() {
                last.1 -= HEAD.0;
            }
            let segs = smooth(&pts);
            Route { tip, pts, segs }
        })
        .collect();
    // Curves may swing outside the boxes' columns: widen the drawing to hold them.
    let xs = routes
        .iter()
        .flat_map(|r| r.segs.iter().flatten().map(|p| p.0).chain([r.pts[0].0]));
    let (lo, hi) = xs.fold((0.0f64, lay.width as f64 * CELL_W), |(lo, hi), x| {
        (lo.min(x - HEAD.1), hi.max(x + HEAD.1))
    });
    let dx = MARGIN - lo;
    let px = |(x, y): (f64, f64)| (dx + x * CELL_W, top + y * CELL_H);
    let draw_w = hi - lo;
    let draw_h = lay.height as f64 * CELL_H;
    let wrap = ((draw_w.max(640.0)) / (0.6 * FONT)) as usize;
    let entries = if opts.legend {
        legend(marks, &lay.labels, &opts.vs, wrap.saturating_sub(4))
    } else {
        Vec::new()
    };
    let legend_lines: usize =
        entries.iter().map(|e| e.lines.len()).sum::<usize>() + opts.notes.len();
    let legend_top = top + draw_h + if legend_lines > 0 { 20.0 } else { 0.0 };
    let text_w = entries
        .iter()
        .flat_map(|e| e.lines.iter())
        .chain(opts.notes.iter())
        .map(|l| 40.0 + text_width(l, FONT))
        .chain(opts.title.iter().map(|t| text_width(t, 14.0)))
        .fold(0.0, f64::max);
    let width = 2.0 * MARGIN + draw_w.max(text_w);
    let height = legend_top + legend_lines as f64 * LINE + MARGIN;
    let mut s = Svg::new(width, height, "bnlab-dag", STYLE);
    if let Some(t) = &opts.title {
        s.text(MARGIN, MARGIN + 14.0, "title", &[], t);
    }
    // Labels avoid the boxes and each other.
    let mut taken: Vec<BoxPx> = lay
        .boxes
        .iter()
        .map(|b| {
            let (x, y) = px((b.x as f64, b.y as f64));
            (x, y, x + b.w as f64 * CELL_W, y + CELL_H)
        })
        .collect();
    // Arcs first, so boxes sit on top of the line ends.
    s.open("g", &[("class", "arcs")]);
    for (k, arc) in lay.arcs.iter().enumerate() {
        let m = marks.arc(arc.from, arc.to);
        let (a, b) = (&lay.labels[arc.from], &lay.labels[arc.to]);
        let class = format!("arc {}", arc_class(m));
        s.open("g", &[("class", &class), ("data-from", a), ("data-to", b)]);
        let label = opts.labels.get(&(arc.from, arc.to));
        let what = match m {
            ArcMark::Plain => String::new(),
            ArcMark::Blanket => " (in the Markov blanket)".into(),
            ArcMark::Missing => format!(" (missing: in {}, not in the DAG)", opts.vs),
            ArcMark::Reversed => format!(" (reversed vs {})", opts.vs),
            ArcMark::Extra => format!(" (extra vs {})", opts.vs),
            ArcMark::Forced => " (forced)".into(),
            ArcMark::ForcedBelow => " (forced, below the threshold)".into(),
        };
        let share = label.map(|l| format!(": {l}")).unwrap_or_default();
        s.title(&format!("{a} -> {b}{share}{what}"));
        let Route { tip, pts, segs } = &routes[k];
        s.path(&curve_d(pts[0], segs, dx), "line");
        s.path(&head(m, (tip.0 + dx, tip.1)), "head");
        if let Some(l) = label {
            let (w, h) = (text_width(l, 10.0) + 4.0, 12.0);
            let (x, y) = label_spot(&routes[k], dx, w, h, &taken);
            taken.push((x - w / 2.0, y - h / 2.0, x + w / 2.0, y + h / 2.0));
            s.text(x, y + 3.5, "label", &[], l);
        }
        s.close();
    }
    s.close();
    s.open("g", &[("class", "nodes")]);
    for (v, b) in lay.boxes.iter().enumerate() {
        let m = marks.node(v);
        let name = &lay.labels[v];
        let class = format!("node {}", node_class(m));
        s.open("g", &[("class", &class), ("data-node", name)]);
        let what = match m {
            NodeMark::Plain => "",
            NodeMark::Blanket => " (in the Markov blanket)",
            NodeMark::Target => " (target)",
        };
        s.title(&format!("{name}{what}"));
        let (x, y) = px((b.x as f64, b.y as f64));
        s.rect(
            x + 0.5,
            y + 0.5,
            b.w as f64 * CELL_W - 1.0,
            CELL_H - 1.0,
            "",
            &[("rx", "3")],
        );
        s.text(
            x + b.w as f64 * CELL_W / 2.0,
            y + CELL_H - 4.0,
            "",
            &[],
            name,
        );
        s.close();
    }
    s.close();
    if legend_lines > 0 {
        s.open("g", &[("class", "legend")]);
        let mut y = legend_top;
        for e in &entries {
            if let Some((class, node)) = e.key {
                let cls = format!("key {class}");
                s.open("g", &[("class", &cls)]);
                if node {
                    s.rect(MARGIN, y + 3.0, 28.0, 11.0, "", &[("rx", "2")]);
                } else {
                    let m = match class {
                        "forced" => ArcMark::Forced,
                        "forced-below" => ArcMark::ForcedBelow,
                        "extra" => ArcMark::Extra,
                        "reversed" => ArcMark::Reversed,
                        "missing" => ArcMark::Missing,
                        _ => ArcMark::Plain,
                    };
                    let mid = y + LINE / 2.0 + 1.0;
                    s.path(
                        &format!(
                            "M{} {} L{} {}",
                            num(MARGIN),
                            num(mid),
                            num(MARGIN + 20.0),
                            num(mid)
                        ),
                        "line",
                    );
                    // The arrowhead pointing right: the downward one turned by -90°.
                    let tip = (MARGIN + 28.0, mid);
                    let rot = format!("rotate(-90 {} {})", num(tip.0), num(tip.1));
                    s.leaf(
                        "path",
                        &[("d", &head(m, tip)), ("class", "head"), ("transform", &rot)],
                    );
                }
                s.close();
            }
            for l in &e.lines {
                s.text(MARGIN + 36.0, y + LINE - 3.0, "", &[], l);
                y += LINE;
            }
        }
        for l in &opts.notes {
            s.text(MARGIN, y + LINE - 3.0, "note", &[], l);
            y += LINE;
        }
        s.close();
    }
    s.finish()
}
