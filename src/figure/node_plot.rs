//! A prepared continuous node's plot, with the information of the TUI's Nodes pane
//! ([`crate::prep::view`]): a histogram of the first component whose bars are coloured by
//! their most frequent state, the boundaries between states as dashed lines with their
//! values, the states' names where they lie (grid bins at their centre, mixture components
//! at their mean), the fitted densities over the histogram in rows per bin (a mixture's
//! components, dashed in their state's colour, and their sum; a Gaussian node's normal),
//! and, for nodes of two or more dimensions, a
//! second panel with the rows' density over the first two components, shaded by state,
//! with a grid's boundaries. Axis ticks are `<text>`.
//!
//! DOM: root classes `bnlab-figure bnlab-node`, `data-node="NAME"`; one
//! `<rect class="bar" data-state="k">` per non-empty bin, one `<line class="boundary">` per
//! boundary, state names as `<text class="state">`, one `<g class="component" data-state="k">`
//! per mixture component (`class="density"` for a Gaussian node's normal), each with a
//! `<title>` of its weight, mean and standard deviation.

use crate::data::dataset::GAUSSIAN_STATE;
use crate::figure::svg::{num, polyline, state_colour, text_width, tick_label, ticks, Svg};
use crate::prep::view::{Component, Histogram, NodeView};

/// Bins of the histogram.
pub const BINS: usize = 40;
/// Cells per side of the two-dimensional density panel.
pub const GRID: usize = 24;
/// Shades of the density panel's cells (by their share of the fullest cell).
const SHADES: usize = 4;

const MARGIN: f64 = 12.0;
const PLOT_W: f64 = 400.0;
const PLOT_H: f64 = 180.0;
const LEFT: f64 = 48.0;
const SIDE: f64 = 220.0;

const STYLE: &[&str] = &[
    "& { background: #ffffff; }",
    "text { font-size: 11px; fill: #1a1a1a; }",
    ".title { font-size: 13px; font-weight: bold; }",
    ".axis-line { stroke: #404040; stroke-width: 1; }",
    ".tick { stroke: #404040; stroke-width: 1; }",
    ".tick-label { text-anchor: middle; }",
    ".tick-label.y { text-anchor: end; }",
    ".bar { stroke: #ffffff; stroke-width: 0.5; }",
    ".boundary { stroke: #1a1a1a; stroke-width: 1.2; stroke-dasharray: 4 3; }",
    ".boundary-label { text-anchor: middle; font-size: 10px; }",
    ".state { text-anchor: middle; font-weight: bold; }",
    ".densities path { fill: none; stroke-width: 1.8; }",
    ".component path { stroke-width: 1.4; stroke-dasharray: 5 2; }",
    ".densities .mixture { stroke: #1a1a1a; stroke-width: 1.4; }",
    ".frame { fill: none; stroke: #404040; stroke-width: 1; }",
    ".note { font-size: 11px; }",
    ".axis-caption { font-style: italic; }",
];

fn is_gaussian(v: &NodeView) -> bool {
    v.state_names.len() == 1 && v.state_names[0] == GAUSSIAN_STATE && v.grid.is_none()
}

/// The plot of one node's view (see the module docs).
#[expect(
    clippy::too_many_lines,
    reason = "not split yet (issue 31 §8): one SVG writer, element by element in drawing order"
)]
pub fn node_svg(view: &NodeView) -> String {
    let v = view;
    let two_d = v.y.is_some() && v.y_range.is_some();
    let width = MARGIN + LEFT + PLOT_W + MARGIN + if two_d { SIDE + 56.0 } else { 0.0 };
    let top = MARGIN + 40.0;
    let states_y = top + PLOT_H + 44.0;
    let height = states_y + 3.0 * 16.0 + MARGIN;
    let mut s = Svg::with_attrs(
        width,
        height,
        "bnlab-node",
        &[("data-node", &v.name)],
        STYLE,
    );
    let kind = if is_gaussian(v) {
        "Gaussian".to_string()
    } else if v.grid.is_some() {
        format!("{} bins", v.state_names.len())
    } else {
        format!("{} mixture components", v.state_names.len())
    };
    let title = format!(
        "{}: {} rows, {} dimension{}, {kind}",
        v.name,
        v.x.len(),
        v.dims,
        if v.dims == 1 { "" } else { "s" }
    );
    s.text(MARGIN, MARGIN + 12.0, "title", &[], &title);
    let (lo, hi) = v.x_range;
    let (lo, hi) = if hi > lo {
        (lo, hi)
    } else {
        (lo - 0.5, hi + 0.5)
    };
    let x0 = MARGIN + LEFT;
    let xp = |x: f64| x0 + (x - lo) / (hi - lo) * PLOT_W;
    let hist = Histogram::new(&v.x, &v.states, v.state_names.len(), (lo, hi), BINS);
    let peak = hist.counts.iter().copied().max().unwrap_or(0).max(1) as f64;
    // The fitted densities (a mixture's components, a Gaussian node's normal) in rows per
    // bin, and for a mixture their sum.
    let bin_w = (hi - lo) / BINS as f64;
    let n = v.x.len() as f64;
    const STEPS: usize = 100;
    let xs: Vec<f64> = (0..=STEPS)
        .map(|k| lo + (hi - lo) * k as f64 / STEPS as f64)
        .collect();
    let pdf = |c: &Component, x: f64| {
        if c.sd > 0.0 {
            let z = (x - c.mean) / c.sd;
            c.weight * (-0.5 * z * z).exp() / (c.sd * (2.0 * std::f64::consts::PI).sqrt())
        } else {
            0.0
        }
    };
    let curves: Vec<Vec<(f64, f64)>> = v
        .components
        .iter()
        .filter(|c| c.sd > 0.0)
        .map(|c| xs.iter().map(|&x| (x, n * bin_w * pdf(c, x))).collect())
        .collect();
    let total: Vec<(f64, f64)> = if v.components.len() > 1 {
        xs.iter()
            .map(|&x| {
                let d: f64 = v.components.iter().map(|c| pdf(c, x)).sum();
                (x, n * bin_w * d)
            })
            .collect()
    } else {
        Vec::new()
    };
    let ymax = curves
        .iter()
        .flatten()
        .chain(total.iter())
        .map(|p| p.1)
        .fold(peak, f64::max);
    let yp = |c: f64| top + PLOT_H - c / ymax * PLOT_H;
    // Bars.
    s.open("g", &[("class", "bars")]);
    for (b, &count) in hist.counts.iter().enumerate() {
        if count == 0 {
            continue;
        }
        let state = hist.dominant[b].unwrap_or(0);
        let (bx0, bx1) = (xp(lo + b as f64 * bin_w), xp(lo + (b + 1) as f64 * bin_w));
        let k = state.to_string();
        let name = v.state_names.get(state).cloned().unwrap_or_default();
        let y = yp(count as f64);
        let (xs, ys, ws, hs) = (num(bx0), num(y), num(bx1 - bx0), num(top + PLOT_H - y));
        s.open(
            "rect",
            &[
                ("class", "bar"),
                ("data-state", &k),
                ("x", &xs),
                ("y", &ys),
                ("width", &ws),
                ("height", &hs),
                ("fill", state_colour(state)),
            ],
        );
        s.title(&format!(
            "[{}, {}): {count} rows, mostly {name}",
            tick_label(lo + b as f64 * bin_w),
            tick_label(lo + (b + 1) as f64 * bin_w)
        ));
        s.close();
    }
    s.close();
    s.open("g", &[("class", "densities")]);
    let shown: Vec<(usize, &Component)> = v
        .components
        .iter()
        .enumerate()
        .filter(|(_, c)| c.sd > 0.0)
        .collect();
    for ((k, c), curve) in shown.into_iter().zip(&curves) {
        let pts: Vec<(f64, f64)> = curve.iter().map(|&(x, d)| (xp(x), yp(d))).collect();
        let (class, colour) = if v.components.len() == 1 {
            ("density", "#d62728")
        } else {
            ("component", state_colour(k))
        };
        let state = k.to_string();
        s.open("g", &[("class", class), ("data-state", &state)]);
        let name = v.state_names.get(k).cloned().unwrap_or_default();
        s.title(&format!(
            "{name}: weight {}, mean {}, sd {}",
            tick_label(round3(c.weight)),
            tick_label(round3(c.mean)),
            tick_label(round3(c.sd))
        ));
        s.leaf("path", &[("d", &polyline(&pts)), ("stroke", colour)]);
        s.close();
    }
    if !total.is_empty() {
        let pts: Vec<(f64, f64)> = total.iter().map(|&(x, d)| (xp(x), yp(d))).collect();
        s.path(&polyline(&pts), "mixture");
    }
    s.close();
    // Axes and ticks.
    s.line((x0, top + PLOT_H), (x0 + PLOT_W, top + PLOT_H), "axis-line");
    s.line((x0, top), (x0, top + PLOT_H), "axis-line");
    for t in ticks(lo, hi, 6) {
        let x = xp(t);
        s.line((x, top + PLOT_H), (x, top + PLOT_H + 4.0), "tick");
        s.text(x, top + PLOT_H + 15.0, "tick-label", &[], &tick_label(t));
    }
    for t in ticks(0.0, ymax, 4) {
        let y = yp(t);
        s.line((x0 - 4.0, y), (x0, y), "tick");
        s.text(x0 - 6.0, y + 4.0, "tick-label y", &[], &tick_label(t));
    }
    let caption = if v.dims == 1 {
        v.name.clone()
    } else {
        format!("{}: component 1 of {}", v.name, v.dims)
    };
    s.text(
        x0 + PLOT_W,
        top + PLOT_H + 28.0,
        "axis-caption",
        &[("text-anchor", "end")],
        &caption,
    );
    let (ax, ay) = (MARGIN + 8.0, top + PLOT_H / 2.0);
    let rot = format!("rotate(-90 {} {})", num(ax), num(ay));
    s.text(
        ax,
        ay,
        "",
        &[("transform", &rot), ("text-anchor", "middle")],
        "rows",
    );
    // Boundaries with their values.
    s.open("g", &[("class", "boundaries")]);
    for &b in &v.boundaries_x {
        if b < lo || b > hi {
            continue;
        }
        let x = xp(b);
        s.line((x, top), (x, top + PLOT_H), "boundary");
        s.text(x, top - 3.0, "boundary-label", &[], &tick_label(round3(b)));
    }
    s.close();
    // State names where they lie, staggered over three lines so close ones stay apart.
    s.open("g", &[("class", "states")]);
    let mut ends = [f64::NEG_INFINITY; 3];
    let mut marks: Vec<_> = v.marks.iter().filter(|m| m.y == 0.0 || !two_d).collect();
    if two_d {
        // One name per distinct first-axis position (the grid's first-dimension bins).
        marks = v.marks.iter().collect();
        marks.dedup_by(|a, b| a.x == b.x);
    }
    for m in marks {
        if m.x < lo || m.x > hi {
            continue;
        }
        let name = if two_d && v.grid.is_some() {
            m.name.split('.').next().unwrap_or(&m.name).to_string()
        } else {
            m.name.clone()
        };
        let x = xp(m.x);
        let w = text_width(&name, 11.0);
        let line = (0..3).find(|&l| ends[l] < x - w / 2.0 - 4.0).unwrap_or(0);
        ends[line] = x + w / 2.0;
        s.text(x, states_y + line as f64 * 14.0, "state", &[], &name);
    }
    s.close();
    if two_d {
        density_panel(&mut s, v, x0 + PLOT_W + 56.0, top);
    }
    s.finish()
}

fn round3(x: f64) -> f64 {
    (x * 1000.0).round() / 1000.0
}

/// The rows over the first two components as a `GRID` × `GRID` density, each cell in the
/// colour of its most frequent state and shaded by its share of the fullest cell, with a
/// grid's boundaries and the state names at their marks.
#[expect(
    clippy::too_many_lines,
    reason = "not split yet (issue 31 §8): one SVG panel, element by element in drawing order"
)]
fn density_panel(s: &mut Svg, v: &NodeView, x0: f64, top: f64) {
    let (Some(y), Some((ylo, yhi))) = (v.y.as_deref(), v.y_range) else {
        return;
    };
    let (xlo, xhi) = v.x_range;
    let (xlo, xhi) = if xhi > xlo {
        (xlo, xhi)
    } else {
        (xlo - 0.5, xhi + 0.5)
    };
    let (ylo, yhi) = if yhi > ylo {
        (ylo, yhi)
    } else {
        (ylo - 0.5, yhi + 0.5)
    };
    let side = SIDE.min(PLOT_H + 40.0);
    // Whole pixels per cell, so the paths' numbers stay short.
    let side = (side / GRID as f64).floor() * GRID as f64;
    let xp = |x: f64| x0 + (x - xlo) / (xhi - xlo) * side;
    let yp = |y: f64| top + side - (y - ylo) / (yhi - ylo) * side;
    let k = v.state_names.len().max(1);
    let mut counts = vec![0usize; GRID * GRID * k];
    let cell = |t: f64, lo: f64, hi: f64| -> Option<usize> {
        if !t.is_finite() || t < lo || t > hi {
            return None;
        }
        Some((((t - lo) / (hi - lo) * GRID as f64).floor() as usize).min(GRID - 1))
    };
    for (i, (&a, &b)) in v.x.iter().zip(y).enumerate() {
        let (Some(cx), Some(cy)) = (cell(a, xlo, xhi), cell(b, ylo, yhi)) else {
            continue;
        };
        let st = v.states.get(i).copied().unwrap_or(0).min(k - 1);
        counts[(cy * GRID + cx) * k + st] += 1;
    }
    let totals: Vec<usize> = (0..GRID * GRID)
        .map(|c| counts[c * k..(c + 1) * k].iter().sum())
        .collect();
    let peak = totals.iter().copied().max().unwrap_or(0).max(1) as f64;
    let cs = side / GRID as f64;
    // One path per (state, shade): cells as `M x y h.. v.. h.. z` squares, which keeps a
    // plot of thousands of rows a few kB.
    let mut paths: std::collections::BTreeMap<(usize, usize), String> = Default::default();
    for cy in 0..GRID {
        for cx in 0..GRID {
            let c = cy * GRID + cx;
            if totals[c] == 0 {
                continue;
            }
            let row = &counts[c * k..(c + 1) * k];
            let st = (0..k).rev().max_by_key(|&q| row[q]).unwrap_or(0);
            let shade =
                ((totals[c] as f64 / peak * SHADES as f64).ceil() as usize).clamp(1, SHADES);
            let (x, yv) = (x0 + cx as f64 * cs, top + side - (cy + 1) as f64 * cs);
            let d = paths.entry((st, shade)).or_default();
            if !d.is_empty() {
                d.push(' ');
            }
            d.push_str(&format!(
                "M{} {}h{c}v{c}h-{c}z",
                num(x),
                num(yv),
                c = num(cs)
            ));
        }
    }
    s.open("g", &[("class", "density-2d")]);
    for ((st, shade), d) in &paths {
        let op = num(0.2 + 0.8 * *shade as f64 / SHADES as f64);
        let state = st.to_string();
        s.leaf(
            "path",
            &[
                ("d", d),
                ("data-state", &state),
                ("fill", state_colour(*st)),
                ("fill-opacity", &op),
            ],
        );
    }
    s.close();
    s.rect(x0, top, side, side, "frame", &[]);
    for &b in &v.boundaries_x {
        if b > xlo && b < xhi {
            s.line((xp(b), top), (xp(b), top + side), "boundary");
        }
    }
    for &b in &v.boundaries_y {
        if b > ylo && b < yhi {
            s.line((x0, yp(b)), (x0 + side, yp(b)), "boundary");
        }
    }
    for t in ticks(xlo, xhi, 4) {
        let x = xp(t);
        s.line((x, top + side), (x, top + side + 4.0), "tick");
        s.text(x, top + side + 15.0, "tick-label", &[], &tick_label(t));
    }
    for t in ticks(ylo, yhi, 4) {
        let yv = yp(t);
        s.line((x0 - 4.0, yv), (x0, yv), "tick");
        s.text(x0 - 6.0, yv + 4.0, "tick-label y", &[], &tick_label(t));
    }
    s.open("g", &[("class", "states")]);
    for m in &v.marks {
        if m.x >= xlo && m.x <= xhi && m.y >= ylo && m.y <= yhi {
            s.text(xp(m.x), yp(m.y) + 4.0, "state", &[], &m.name);
        }
    }
    s.close();
}
