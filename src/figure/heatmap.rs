//! Heat maps: the ensemble's edge matrix and a classifier's confusion matrix.
//!
//! DOM conventions (the report's browser test relies on them):
//! - [`edge_matrix_svg`]: root classes `bnlab-figure bnlab-matrix`; exactly one
//!   `<rect class="cell …" data-row="i" data-col="j">` per ordered pair, the diagonal
//!   included (n × n), rows = from, columns = to, in the matrix's node order. Extra classes:
//!   `diag`, `above` (the pair passes the threshold and this is the direction kept),
//!   `both` (the runs orient the pair both ways, [`EdgeMatrix::both_ways`]), `forced`,
//!   `forbidden`. Row and column names are `<text class="row-label">` and
//!   `<text class="col-label">` (thinned out on large matrices: every cell keeps its names
//!   in its `<title>` tooltip, "A -> B: 87%"). The marks are also drawn on top of the cells
//!   as `<rect class="outline above|forced|forbidden">`; the legend's swatches are
//!   `rect.key`, never `rect.cell`.
//! - [`confusion_svg`]: root classes `bnlab-figure bnlab-confusion`; one
//!   `<rect class="count" data-row data-col>` and one `<rect class="posterior" …>` per
//!   (true, predicted) pair, rows = true states (no `cell` class, so a page's `rect.cell`
//!   counts the edge matrix only).

use crate::ensemble::edge_matrix::EdgeMatrix;
use crate::ensemble::threshold::Presence;
use crate::figure::svg::{blues, light_text_on, num, percent, text_width, Svg};
use crate::infer::confusion::ConfusionMatrix;

/// What an edge-matrix figure marks besides the shares.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MatrixFigure {
    /// The threshold: cells that pass it (in the direction the threshold keeps) are marked
    /// `above`, and the legend states it.
    pub threshold: Option<f64>,
    /// What the threshold is compared with ([`Presence`]).
    pub presence: Presence,
    /// Arcs the expert forced, (from, to).
    pub forced: Vec<(usize, usize)>,
    /// Arcs the expert forbade, (from, to).
    pub forbidden: Vec<(usize, usize)>,
    /// A title above the figure.
    pub title: Option<String>,
}

const MATRIX_STYLE: &[&str] = &[
    "& { background: #ffffff; }",
    "text { font-size: 12px; fill: #1a1a1a; }",
    ".title { font-size: 14px; font-weight: bold; }",
    ".cell { stroke: #d9d9d9; stroke-width: 0.5; }",
    ".cell.diag { fill: #e6e6e6; }",
    ".key { stroke: #999999; stroke-width: 0.5; }",
    ".outline { fill: none; }",
    ".outline.above { stroke: #000000; stroke-width: 1.5; }",
    ".outline.forced { stroke: #1b7837; stroke-width: 2.5; }",
    ".outline.forbidden { stroke: #d62728; stroke-width: 1.5; }",
    ".forbid-mark { stroke: #d62728; stroke-width: 1.2; }",
    ".both-mark { fill: #f28e2b; }",
    ".value { text-anchor: middle; font-size: 10px; pointer-events: none; }",
    ".value.light { fill: #ffffff; }",
    ".row-label { text-anchor: end; }",
    ".col-label { text-anchor: start; }",
    ".axis { font-style: italic; }",
    ".legend text { font-size: 12px; }",
];

const MARGIN: f64 = 12.0;
const LINE: f64 = 16.0;

/// The cell size in px of an n × n matrix: 36 for small ones, down to 6 for 120 nodes and
/// more (a 200-node matrix is 1 200 px wide; the page scrolls).
pub fn matrix_cell(n: usize) -> f64 {
    (720.0 / n.max(1) as f64).floor().clamp(6.0, 36.0)
}

/// The threshold's direction for a pair: whether `(i, j)` is the direction the threshold
/// keeps (the stronger share, on a tie the one from the name that sorts first) and the
/// pair passes `t` under `presence` (as [`crate::ensemble::threshold::threshold_dag_with`]
/// decides before cycles and forbidden arcs).
fn passes(m: &EdgeMatrix, i: usize, j: usize, t: f64, presence: Presence) -> bool {
    if i == j {
        return false;
    }
    let (sij, sji) = (m.share[i][j], m.share[j][i]);
    let stronger = sij > sji || (sij == sji && m.names[i] <= m.names[j]);
    let strength = match presence {
        Presence::Directed => sij.max(sji),
        Presence::Undirected => (sij + sji).min(1.0),
    };
    stronger && sij > 0.0 && strength >= t
}

/// The edge matrix `m` as a heat map (see the module docs): cell (i, j) is coloured by the
/// share of runs with i → j, with its marks, a colour key and the threshold.
#[expect(
    clippy::too_many_lines,
    reason = "not split yet (issue 31 §8): one SVG writer, element by element in drawing order"
)]
pub fn edge_matrix_svg(m: &EdgeMatrix, opts: &MatrixFigure) -> String {
    let n = m.n();
    let c = matrix_cell(n);
    let font = (c * 0.8).clamp(9.0, 12.0);
    // Every `stride`-th name, so labels do not overlap on small cells.
    let stride = ((font + 1.0) / c).ceil().max(1.0) as usize;
    let label_w = m
        .names
        .iter()
        .map(|l| text_width(l, font))
        .fold(0.0, f64::max)
        + 8.0;
    let title_h = if opts.title.is_some() {
        LINE + 8.0
    } else {
        0.0
    };
    let x0 = MARGIN + LINE + label_w;
    let y0 = MARGIN + title_h + LINE + label_w;
    let grid = n as f64 * c;
    let runs = format!(
        "rows: from, columns: to; share of the {} runs holding both nodes that have the arc",
        m.runs
    );
    let rule = opts.threshold.map(|t| {
        let rule = match opts.presence {
            Presence::Undirected => "pair strength share(i->j) + share(j->i)",
            Presence::Directed => "the stronger directed share",
        };
        format!(
            "threshold {} on the {rule}; the kept direction is outlined",
            num(t)
        )
    });
    let key_w = [text_width(&runs, 12.0), 460.0]
        .into_iter()
        .chain(rule.iter().map(|r| text_width(r, 12.0)))
        .fold(0.0, f64::max);
    let legend_lines = 3.0 + f64::from(u8::from(opts.threshold.is_some()));
    let width = (x0 + grid + MARGIN).max(2.0 * MARGIN + key_w);
    let height = y0 + grid + 16.0 + legend_lines * (LINE + 4.0) + MARGIN;
    let mut s = Svg::new(width, height, "bnlab-matrix", MATRIX_STYLE);
    if let Some(t) = &opts.title {
        s.text(MARGIN, MARGIN + 14.0, "title", &[], t);
    }
    let fs = format!("font-size: {}px", num(font));
    // Axis captions.
    s.text(x0, MARGIN + title_h + 12.0, "axis", &[], "to (column) →");
    let (ax, ay) = (MARGIN + 12.0, y0);
    let rot = format!("rotate(-90 {} {})", num(ax), num(ay));
    s.text(
        ax,
        ay,
        "axis",
        &[("transform", &rot), ("text-anchor", "end")],
        "← from (row)",
    );
    s.open("g", &[("class", "labels")]);
    for v in (0..n).step_by(stride) {
        let name = &m.names[v];
        let mid = v as f64 * c + c / 2.0 + font * 0.35;
        s.text(x0 - 4.0, y0 + mid, "row-label", &[("style", &fs)], name);
        let (x, y) = (x0 + mid, y0 - 4.0);
        let rot = format!("rotate(-90 {} {})", num(x), num(y));
        s.text(
            x,
            y,
            "col-label",
            &[("style", &fs), ("transform", &rot)],
            name,
        );
    }
    s.close();
    let titles = n <= 60;
    let mut outlines: Vec<(f64, f64, &str)> = Vec::new();
    // White unless a cell says otherwise (an inherited attribute, so a cell's own `fill`
    // wins; a CSS rule would override it).
    s.open("g", &[("class", "cells"), ("fill", "#ffffff")]);
    for i in 0..n {
        for j in 0..n {
            let share = m.share[i][j];
            let mut class = String::from("cell");
            let mut notes: Vec<&str> = Vec::new();
            if i == j {
                class.push_str(" diag");
            }
            let above = opts
                .threshold
                .is_some_and(|t| passes(m, i, j, t, opts.presence));
            if above {
                class.push_str(" above");
                notes.push("above the threshold");
            }
            let both = m.both_ways(i, j);
            if both {
                class.push_str(" both");
                notes.push("both ways");
            }
            let forced = opts.forced.contains(&(i, j));
            if forced {
                class.push_str(" forced");
                notes.push("forced");
            }
            let forbidden = opts.forbidden.contains(&(i, j));
            if forbidden {
                class.push_str(" forbidden");
                notes.push("forbidden");
            }
            let (x, y) = (x0 + j as f64 * c, y0 + i as f64 * c);
            let (xs, ys, cs) = (num(x), num(y), num(c));
            let (rs, js) = (i.to_string(), j.to_string());
            let fill = blues(share);
            let mut a: Vec<(&str, &str)> = vec![
                ("class", &class),
                ("data-row", &rs),
                ("data-col", &js),
                ("x", &xs),
                ("y", &ys),
                ("width", &cs),
                ("height", &cs),
            ];
            if i != j && share > 0.0 {
                a.push(("fill", &fill));
            }
            // Outlines go on top of every cell (a neighbour would cover half of one).
            for (on, kind) in [
                (above, "above"),
                (forced, "forced"),
                (forbidden, "forbidden"),
            ] {
                if on {
                    outlines.push((x, y, kind));
                }
            }
            let title = (i != j && (titles || share > 0.0 || !notes.is_empty())).then(|| {
                let extra = if notes.is_empty() {
                    String::new()
                } else {
                    format!(" ({})", notes.join(", "))
                };
                format!(
                    "{} -> {}: {}{extra}",
                    m.names[i],
                    m.names[j],
                    percent(share)
                )
            });
            match title {
                Some(t) => {
                    s.open("rect", &a);
                    s.title(&t);
                    s.close();
                }
                None => s.leaf("rect", &a),
            }
            if both {
                let d = format!(
                    "M{} {} L{} {} L{} {} Z",
                    num(x + c * 0.6),
                    num(y),
                    num(x + c),
                    num(y),
                    num(x + c),
                    num(y + c * 0.4)
                );
                s.path(&d, "both-mark");
            }
            if forbidden {
                let d = format!(
                    "M{} {} L{} {} M{} {} L{} {}",
                    num(x + 2.0),
                    num(y + 2.0),
                    num(x + c - 2.0),
                    num(y + c - 2.0),
                    num(x + c - 2.0),
                    num(y + 2.0),
                    num(x + 2.0),
                    num(y + c - 2.0)
                );
                s.path(&d, "forbid-mark");
            }
            if c >= 24.0 && i != j && share >= 0.005 {
                let cls = if light_text_on(share) {
                    "value light"
                } else {
                    "value"
                };
                let v = format!("{}", (share * 100.0).round() as i64);
                s.text(x + c / 2.0, y + c / 2.0 + 3.5, cls, &[], &v);
            }
        }
    }
    s.close();
    s.open("g", &[("class", "outlines")]);
    let inset = (c * 0.08).min(1.0);
    for (x, y, kind) in outlines {
        let class = format!("outline {kind}");
        s.rect(
            x + inset,
            y + inset,
            c - 2.0 * inset,
            c - 2.0 * inset,
            &class,
            &[],
        );
    }
    s.close();
    // Legend: the colour key, the marks, the threshold.
    s.open("g", &[("class", "legend")]);
    let mut y = y0 + grid + 16.0;
    s.text(MARGIN, y + 12.0, "", &[], "share of runs:");
    for k in 0..=4 {
        let t = k as f64 / 4.0;
        let x = MARGIN + 120.0 + k as f64 * 56.0;
        s.rect(x, y, 16.0, 16.0, "key", &[("fill", &blues(t))]);
        s.text(x + 20.0, y + 12.0, "", &[], &percent(t));
    }
    y += LINE + 4.0;
    s.text(MARGIN, y + 12.0, "", &[], &runs);
    y += LINE + 4.0;
    let mut x = MARGIN;
    let key = |s: &mut Svg, class: &str, mark: Option<&str>, text: &str, x: &mut f64| {
        s.rect(*x, y, 14.0, 14.0, "key", &[("fill", "#ffffff")]);
        if !class.is_empty() {
            let c = format!("outline {class}");
            s.rect(*x + 1.0, y + 1.0, 12.0, 12.0, &c, &[]);
        }
        if let Some(d) = mark {
            let d = d
                .replace("X0", &num(*x))
                .replace("Y0", &num(y))
                .replace("X1", &num(*x + 14.0))
                .replace("Y1", &num(y + 14.0))
                .replace("XM", &num(*x + 8.4))
                .replace("YM", &num(y + 5.6));
            let cls = if class.contains("forbidden") {
                "forbid-mark"
            } else {
                "both-mark"
            };
            s.path(&d, cls);
        }
        s.text(*x + 18.0, y + 12.0, "", &[], text);
        *x += 26.0 + text_width(text, 12.0);
    };
    key(
        &mut s,
        "",
        Some("MXM Y0 LX1 Y0 LX1 YM Z"),
        "both ways",
        &mut x,
    );
    key(&mut s, "forced", None, "forced", &mut x);
    key(
        &mut s,
        "forbidden",
        Some("MX0 Y0 LX1 Y1 MX1 Y0 LX0 Y1"),
        "forbidden",
        &mut x,
    );
    if let Some(rule) = &rule {
        key(&mut s, "above", None, "above the threshold", &mut x);
        y += LINE + 4.0;
        s.text(MARGIN, y + 12.0, "", &[], rule);
    }
    s.close();
    s.finish()
}

/// What a confusion figure shows besides the matrix.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ConfusionFigure {
    /// A title above the figure.
    pub title: Option<String>,
    /// Lines of text under it (the NB and TAN baselines' accuracy, the split, ...).
    pub notes: Vec<String>,
}

const CONFUSION_STYLE: &[&str] = &[
    "& { background: #ffffff; }",
    "text { font-size: 12px; fill: #1a1a1a; }",
    ".title { font-size: 14px; font-weight: bold; }",
    ".count, .posterior { stroke: #bdbdbd; stroke-width: 0.5; }",
    ".diag { stroke: #000000; stroke-width: 1.5; }",
    ".value { text-anchor: middle; }",
    ".value.light { fill: #ffffff; }",
    ".row-label { text-anchor: end; }",
    ".col-label { text-anchor: middle; }",
    ".panel { font-weight: bold; }",
    ".axis { font-style: italic; }",
    ".recall { text-anchor: start; }",
];

/// The confusion matrix `c` as two heat maps side by side: the counts (shaded by the
/// share of the true state's rows) and the mean posteriors (shaded by value); rows are the
/// true states, columns the predicted ones; per-state recall beside the counts, the
/// accuracy under them.
#[expect(
    clippy::too_many_lines,
    reason = "not split yet (issue 31 §8): one SVG writer, element by element in drawing order"
)]
pub fn confusion_svg(c: &ConfusionMatrix, opts: &ConfusionFigure) -> String {
    let r = c.states.len();
    let font = 12.0;
    let label_w = c
        .states
        .iter()
        .map(|l| text_width(l, font))
        .fold(text_width("true", font), f64::max)
        + 10.0;
    let cw = c
        .states
        .iter()
        .map(|l| text_width(l, font) + 8.0)
        .chain(
            c.counts
                .iter()
                .flatten()
                .map(|n| text_width(&n.to_string(), font) + 10.0),
        )
        .fold(48.0, f64::max);
    let ch = 26.0;
    let title_h = if opts.title.is_some() {
        LINE + 8.0
    } else {
        0.0
    };
    let y0 = MARGIN + title_h + 2.0 * LINE + 4.0;
    let x_counts = MARGIN + LINE + label_w;
    let recall_w = text_width("recall 100.0%", font) + 16.0;
    let x_post = x_counts + r as f64 * cw + recall_w + 24.0 + label_w;
    let width = (x_post + r as f64 * cw + MARGIN).max(360.0);
    let lines = 1 + opts.notes.len();
    let height = y0 + r as f64 * ch + 12.0 + lines as f64 * LINE + MARGIN;
    let mut s = Svg::new(width, height, "bnlab-confusion", CONFUSION_STYLE);
    if let Some(t) = &opts.title {
        s.text(MARGIN, MARGIN + 14.0, "title", &[], t);
    }
    let per_state = c.per_state();
    let panels: [(&str, f64, bool); 2] = [
        ("counts (predicted →)", x_counts, true),
        ("mean posterior (state →)", x_post, false),
    ];
    for (caption, x0, counts) in panels {
        let top = MARGIN + title_h;
        s.text(x0, top + 12.0, "panel", &[], caption);
        for (k, st) in c.states.iter().enumerate() {
            let x = x0 + k as f64 * cw + cw / 2.0;
            s.text(x, y0 - 6.0, "col-label", &[], st);
        }
        s.text(x0 - 6.0, y0 - 6.0, "row-label axis", &[], "true");
        for i in 0..r {
            let y = y0 + i as f64 * ch;
            s.text(x0 - 6.0, y + ch / 2.0 + 4.0, "row-label", &[], &c.states[i]);
            let total: u64 = c.counts[i].iter().sum();
            for j in 0..r {
                let x = x0 + j as f64 * cw;
                let (t, text, tip) = if counts {
                    let n = c.counts[i][j];
                    let t = if total > 0 {
                        n as f64 / total as f64
                    } else {
                        0.0
                    };
                    (
                        t,
                        n.to_string(),
                        format!(
                            "true {}, predicted {}: {n} of {total} rows",
                            c.states[i], c.states[j]
                        ),
                    )
                } else {
                    let p = c.mean_posterior[i][j];
                    (
                        p,
                        format!("{p:.2}"),
                        format!(
                            "true {}: mean posterior of {} {p:.3}",
                            c.states[i], c.states[j]
                        ),
                    )
                };
                let class = match (counts, i == j) {
                    (true, true) => "count diag",
                    (true, false) => "count",
                    (false, true) => "posterior diag",
                    (false, false) => "posterior",
                };
                let (xs, ys, ws, hs) = (num(x), num(y), num(cw), num(ch));
                let (rs, js, fill) = (i.to_string(), j.to_string(), blues(t));
                s.open(
                    "rect",
                    &[
                        ("class", class),
                        ("data-row", &rs),
                        ("data-col", &js),
                        ("x", &xs),
                        ("y", &ys),
                        ("width", &ws),
                        ("height", &hs),
                        ("fill", &fill),
                    ],
                );
                s.title(&tip);
                s.close();
                let cls = if light_text_on(t) {
                    "value light"
                } else {
                    "value"
                };
                s.text(x + cw / 2.0, y + ch / 2.0 + 4.0, cls, &[], &text);
            }
            if counts {
                let rec = match per_state[i] {
                    Some(a) => format!("recall {:.1}%", a * 100.0),
                    None => "recall -".into(),
                };
                let x = x0 + r as f64 * cw + 8.0;
                s.text(x, y + ch / 2.0 + 4.0, "recall", &[], &rec);
            }
        }
    }
    let mut y = y0 + r as f64 * ch + 12.0;
    let acc = format!(
        "accuracy {:.1}% ({} of {} rows), target {}",
        c.accuracy() * 100.0,
        c.correct(),
        c.rows(),
        c.target
    );
    s.text(MARGIN, y + 12.0, "accuracy", &[], &acc);
    y += LINE;
    for l in &opts.notes {
        s.text(MARGIN, y + 12.0, "note", &[], l);
        y += LINE;
    }
    s.finish()
}
