//! Nodes pane: the node list (kind, dims, reduction, method, states, soft factor), the
//! discretizer editor of the selected node and, beside it, one of three plots (`v` cycles):
//! its per-state counts as bars, a histogram of the first component with the bin
//! boundaries marked, or a braille scatter of the first two components by state.
//!
//! The plots read the plot data the prepare job computed ([`crate::prep::view`]), so drawing
//! stays cheap; without colour, boundaries are drawn as lines and marked `^`, and every
//! state's name is printed where its rows lie.

use ratatui::buffer::Buffer;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::Style;
use ratatui::symbols::Marker;
use ratatui::text::{Line, Span};
use ratatui::widgets::canvas::{Canvas, Points};
use ratatui::widgets::{Block, Borders, Paragraph};
use ratatui::Frame;

use crate::prep::spec::{Components, Discretize, NodeKind, NodeSpec, Reduce};
use crate::prep::view::{Histogram, NodeView};

use crate::tui::app::{App, Plot};
use crate::tui::panes::{bar, fit, short_number, theme, Theme};

/// The discretizer in a few characters.
pub fn method(spec: &NodeSpec) -> String {
    match &spec.kind {
        NodeKind::Discrete => "labels".into(),
        NodeKind::Continuous { discretize, .. } => {
            let grid = |b: &[usize]| b.iter().map(usize::to_string).collect::<Vec<_>>().join("x");
            match discretize {
                None => "gaussian".into(),
                Some(Discretize::EqualWidth { bins }) => format!("eq-width {}", grid(bins)),
                Some(Discretize::EqualFrequency { bins }) => format!("eq-freq {}", grid(bins)),
                Some(Discretize::Manual { boundaries }) => {
                    format!("manual {}d", boundaries.len())
                }
                Some(Discretize::Gmm {
                    components: Components::Fixed(k),
                }) => format!("gmm k={k}"),
                Some(Discretize::Gmm {
                    components: Components::Auto { min, max },
                }) if *min == crate::prep::spec::AUTO_MIN => format!("gmm k<={max} bic"),
                Some(Discretize::Gmm {
                    components: Components::Auto { min, max },
                }) => format!("gmm k={min}..{max} bic"),
            }
        }
    }
}

/// The reduction in a few characters.
pub fn reduction(spec: &NodeSpec) -> String {
    match &spec.kind {
        NodeKind::Continuous {
            reduce:
                Some(Reduce::Pca {
                    variance,
                    components,
                    scale,
                }),
            ..
        } => {
            let s = if *scale { "s" } else { "" };
            match (variance, components) {
                (Some(v), _) => format!("pca{s} {:.0}%", 100.0 * v),
                (_, Some(c)) => format!("pca{s} k={c}"),
                _ => "pca".into(),
            }
        }
        _ => "-".into(),
    }
}

/// The soft factor.
pub fn soft(spec: &NodeSpec) -> String {
    match &spec.kind {
        NodeKind::Continuous { soft: Some(f), .. } => format!("{f:.1}"),
        _ if spec.is_gaussian() => "-".into(),
        _ => "hard".into(),
    }
}

/// Draws the pane.
pub fn draw(f: &mut Frame, app: &App, area: Rect) {
    let n = app.session.nodes.len();
    let share = if app.nodes.plot == Plot::Counts {
        area.height / 2
    } else {
        area.height * 2 / 5
    };
    let list_h = (n as u16 + 3).min(share).max(4);
    let [top, bottom] =
        Layout::vertical([Constraint::Length(list_h), Constraint::Min(4)]).areas(area);
    draw_table(f, app, top);
    if n == 0 {
        f.render_widget(
            Paragraph::new(vec![
                Line::from("No nodes yet."),
                Line::from("Press o and type the path of a data file (CSV): its columns"),
                Line::from("become the nodes (labels: discrete; numbers: discretized)."),
            ]),
            bottom,
        );
        return;
    }
    let [edit, counts] =
        Layout::horizontal([Constraint::Length(34), Constraint::Min(20)]).areas(bottom);
    let Some(spec) = app.node_draft() else {
        return;
    };
    draw_editor(f, app, &spec, edit);
    draw_plot(f, app, &spec, counts);
}

/// The node table (the window around the selection), with the row counts in its title.
fn draw_table(f: &mut Frame, app: &App, top: Rect) {
    let th = theme(app);
    let n = app.session.nodes.len();
    let results = app.session.results.as_ref();
    let h = top.height.saturating_sub(3) as usize;
    let sel = app.nodes.selected.min(n.saturating_sub(1));
    let start = crate::tui::panes::window_start(sel, h, n);
    let mut lines = vec![Line::styled(
        format!(
            "{:<14}{:<5}{:>4}  {:<9}{:<16}{:>6}  {:<5}",
            "node", "kind", "dims", "reduce", "method", "states", "soft"
        ),
        th.accent(),
    )];
    for i in start..(start + h).min(n) {
        let spec = &app.session.nodes[i];
        let nr = results.and_then(|r| r.nodes.iter().find(|x| x.name == spec.name));
        let kind = if spec.kind == NodeKind::Discrete {
            "disc"
        } else if spec.is_gaussian() {
            "gaus"
        } else {
            "cont"
        };
        let lone = !spec.is_gaussian() && nr.is_some_and(|r| held_states(&r.counts) <= 1);
        let text = format!(
            "{:<14}{:<5}{:>4}  {:<9}{:<16}{:>6}  {:<5}",
            fit(&spec.name, 13),
            kind,
            nr.map_or("?".into(), |r| r.dims.to_string()),
            fit(&reduction(spec), 8),
            fit(&method(spec), 15),
            if spec.is_gaussian() {
                "-".into()
            } else if lone {
                // One state holds every training row: the node carries nothing.
                nr.map_or("?".into(), |r| format!("{}!", r.states.len()))
            } else {
                nr.map_or("?".into(), |r| r.states.len().to_string())
            },
            soft(spec)
        );
        let style = if i == sel {
            th.selected()
        } else if lone {
            th.error()
        } else {
            Style::new()
        };
        lines.push(Line::styled(text, style));
    }
    let rows = results.map_or((0, 0), |r| r.rows);
    f.render_widget(
        Paragraph::new(lines).block(Block::default().borders(Borders::ALL).title(format!(
            " Nodes ({n})  rows: {} train, {} test ",
            rows.0, rows.1
        ))),
        top,
    );
}

/// Number of states holding training rows.
fn held_states(counts: &[usize]) -> usize {
    counts.iter().filter(|&&c| c > 0).count()
}

/// Why `spec`'s node was left with one state holding every training row (the preparation's
/// reason, or just that when only stored counts are known), or `None`.
fn one_state(app: &App, spec: &NodeSpec) -> Option<String> {
    if spec.is_gaussian() {
        return None;
    }
    if let Some(p) = &app.ws.prepared {
        if let Some(r) = p.prep.reports.iter().find(|r| r.name == spec.name) {
            return r.one_state.clone();
        }
    }
    let r = app.session.results.as_ref()?;
    let nr = r.nodes.iter().find(|x| x.name == spec.name)?;
    (held_states(&nr.counts) <= 1).then(|| "every training row is in one state".to_string())
}

/// The selected node's discretizer settings (the draft's, in the edited style) and the keys
/// that change them.
fn draw_editor(f: &mut Frame, app: &App, spec: &NodeSpec, edit: Rect) {
    let th = theme(app);
    let edited = app.nodes.draft.is_some();
    let vstyle = if edited { th.edited() } else { th.accent() };
    let mut el = vec![
        Line::from(vec![
            Span::raw("node    "),
            Span::styled(spec.name.clone(), th.accent()),
        ]),
        Line::from(vec![
            Span::raw("method  "),
            Span::styled(method(spec), vstyle),
        ]),
        Line::from(vec![
            Span::raw("reduce  "),
            Span::styled(reduction(spec), vstyle),
        ]),
        Line::from(vec![
            Span::raw("soft    "),
            Span::styled(soft(spec), vstyle),
        ]),
    ];
    if let NodeKind::Continuous {
        discretize: Some(Discretize::Manual { boundaries }),
        ..
    } = &spec.kind
    {
        let text = boundaries
            .iter()
            .map(|d| {
                d.iter()
                    .map(|&v| short_number(v))
                    .collect::<Vec<_>>()
                    .join(",")
            })
            .collect::<Vec<_>>()
            .join("; ");
        el.push(Line::from(vec![
            Span::raw("bounds  "),
            Span::styled(fit(&text, 24), vstyle),
        ]));
    }
    if let Some(why) = one_state(app, spec) {
        el.push(Line::styled("! one state: carries nothing", th.error()));
        el.push(Line::styled(format!("  {}", fit(&why, 30)), th.error()));
    }
    if edited {
        el.push(Line::styled("Enter applies, Bksp drops edits", th.edited()));
    } else if spec.kind == NodeKind::Discrete {
        el.push(Line::styled("discrete: states are its labels", th.dim()));
    } else if spec.is_gaussian() {
        el.push(Line::styled("gaussian: kept continuous (CLG)", th.dim()));
        el.push(Line::styled("m method (to a discretizer)", th.dim()));
        el.push(Line::styled("p pca  </> %  variance  c comps", th.dim()));
    } else {
        el.push(Line::styled("m method  +/- bins  b bounds", th.dim()));
        el.push(Line::styled("p pca  </> %  variance  c comps", th.dim()));
        el.push(Line::styled("z scale  s soft  [/] factor", th.dim()));
    }
    el.push(Line::styled("v plot  o open data", th.dim()));
    f.render_widget(
        Paragraph::new(el).block(
            Block::default()
                .borders(Borders::ALL)
                .title(" Discretizer "),
        ),
        edit,
    );
}

/// The plot of the selected node: state counts, or its histogram / scatter once prepared.
fn draw_plot(f: &mut Frame, app: &App, spec: &NodeSpec, counts: Rect) {
    let th = theme(app);
    let view = app.ws.view(&spec.name);
    match (app.nodes.plot, view) {
        (Plot::Histogram, Some(v)) => draw_histogram(f, th, v, counts, None),
        (Plot::Scatter, Some(v)) if v.y.is_some() => draw_scatter(f, th, v, counts),
        (Plot::Scatter, Some(v)) => {
            draw_histogram(f, th, v, counts, Some("1 dimension: no scatter"))
        }
        (Plot::Counts, _) => draw_counts(f, app, spec, counts, None),
        (_, None) => {
            let why = if spec.kind == NodeKind::Discrete {
                "discrete: counts only"
            } else {
                "not prepared yet"
            };
            draw_counts(f, app, spec, counts, Some(why))
        }
    }
}

fn draw_counts(f: &mut Frame, app: &App, spec: &NodeSpec, counts: Rect, note: Option<&str>) {
    let th = theme(app);
    let results = app.session.results.as_ref();
    let nr = results.and_then(|r| r.nodes.iter().find(|x| x.name == spec.name));
    let mut cl = Vec::new();
    if let Some(n) = note {
        cl.push(Line::styled(format!("({n})"), th.dim()));
    }
    match nr {
        None => cl.push(Line::styled("not prepared yet", th.dim())),
        Some(r) => {
            let max = r.counts.iter().copied().max().unwrap_or(0).max(1);
            let total: usize = r.counts.iter().sum();
            let bw = counts.width.saturating_sub(2 + 12 + 12) as usize;
            let h = counts.height.saturating_sub(2) as usize - cl.len().min(1);
            for (s, &c) in r.states.iter().zip(&r.counts).take(h) {
                cl.push(Line::from(vec![
                    Span::raw(format!("{:<11} ", fit(s, 11))),
                    Span::styled(
                        format!("{:<bw$}", bar(c as f64 / max as f64, bw)),
                        th.accent(),
                    ),
                    Span::raw(format!(
                        " {c:>5} {:>4.0}%",
                        100.0 * c as f64 / total.max(1) as f64
                    )),
                ]));
            }
            if r.states.len() > h {
                cl.push(Line::styled(
                    format!("... {} more states", r.states.len() - h),
                    th.dim(),
                ));
            }
        }
    }
    f.render_widget(
        Paragraph::new(cl).block(
            Block::default()
                .borders(Borders::ALL)
                .title(" Training rows per state (v: plots) "),
        ),
        counts,
    );
}

/// Eighth-block glyphs for partial bar tops.
const RISE: [char; 8] = [' ', '▁', '▂', '▃', '▄', '▅', '▆', '▇'];

/// Column of value `v` on an axis of `cols` cells over `(lo, hi)` (`None` outside).
pub fn axis_cell(v: f64, (lo, hi): (f64, f64), cols: usize) -> Option<usize> {
    if !v.is_finite() || v < lo || v > hi || cols == 0 {
        return None;
    }
    if hi <= lo {
        return Some(0);
    }
    Some((((v - lo) / (hi - lo)) * (cols - 1) as f64).round() as usize)
}

/// Writes `text` into `line` (a row of chars) centred at `at` if the cells and one cell on
/// each side are free; returns whether it did.
fn place(line: &mut [char], at: usize, text: &str) -> bool {
    let n = text.chars().count();
    if n > line.len() {
        return false;
    }
    let start = at.saturating_sub(n / 2).min(line.len() - n);
    let lo = start.saturating_sub(1);
    let hi = (start + n + 1).min(line.len());
    if line[lo..hi].iter().any(|c| *c != ' ') {
        return false;
    }
    for (i, c) in text.chars().enumerate() {
        line[start + i] = c;
    }
    true
}

/// The histogram of the first component: one bin per column, each bar in the colour of its
/// most frequent state; the boundaries as `│` lines marked `^` below the axis, the state
/// names at their positions, and the range and boundary values on the last line.
pub fn draw_histogram(f: &mut Frame, th: Theme, v: &NodeView, area: Rect, note: Option<&str>) {
    let title = format!(
        " {}: component 1, {} rows{} (v: next) ",
        v.name,
        v.x.len(),
        note.map_or(String::new(), |n| format!("; {n}"))
    );
    let block = Block::default()
        .borders(Borders::ALL)
        .title(fit(&title, area.width.saturating_sub(2) as usize));
    let inner = block.inner(area);
    f.render_widget(block, area);
    render_histogram(th, v, inner, f.buffer_mut());
}

/// Renders the histogram body into `inner` (see [`draw_histogram`]).
pub fn render_histogram(th: Theme, v: &NodeView, inner: Rect, buf: &mut Buffer) {
    let (w, h) = (inner.width as usize, inner.height as usize);
    if w < 4 || h < 3 {
        return;
    }
    let bars_h = h - 2;
    let hist = Histogram::new(&v.x, &v.states, v.state_names.len(), v.x_range, w);
    let max = hist.counts.iter().copied().max().unwrap_or(0).max(1);
    let bounds: Vec<usize> = v
        .boundaries_x
        .iter()
        .filter_map(|&b| hist.bin_of(b))
        .collect();
    for col in 0..w {
        let eighths = (hist.counts[col] as f64 / max as f64 * (bars_h * 8) as f64).round() as usize;
        let style = hist.dominant[col].map_or(Style::new(), |s| th.state(s));
        let is_bound = bounds.contains(&col);
        for row in 0..bars_h {
            let level = (bars_h - 1 - row) * 8; // eighths below this cell
            let (ch, st) = if eighths >= level + 8 {
                ('█', style)
            } else if eighths > level {
                (RISE[eighths - level], style)
            } else if is_bound {
                ('│', th.accent())
            } else {
                (' ', Style::new())
            };
            let x = inner.x + col as u16;
            let y = inner.y + row as u16;
            buf[(x, y)].set_char(ch).set_style(st);
        }
    }
    // Marker line: ^ under each boundary, state names where they fit.
    let mut marks = vec![' '; w];
    for &c in &bounds {
        marks[c] = '^';
    }
    let mut names = v.marks.clone();
    names.sort_by(|a, b| a.x.total_cmp(&b.x));
    names.dedup_by(|a, b| a.name == b.name);
    for m in &names {
        if let Some(c) = hist.bin_of(m.x) {
            let short = m.name.trim_end_matches(".*");
            place(&mut marks, c, short);
        }
    }
    let y = inner.y + bars_h as u16;
    buf.set_string(inner.x, y, marks.iter().collect::<String>(), th.accent());
    // Value line: range and boundaries.
    let (lo, hi) = v.x_range;
    let left = short_number(lo);
    let right = short_number(hi);
    let middle = if v.boundaries_x.is_empty() {
        if v.dims > 1 {
            "states cut in several dims".to_string()
        } else {
            "no boundaries".to_string()
        }
    } else {
        format!(
            "^ at {}",
            v.boundaries_x
                .iter()
                .map(|&b| short_number(b))
                .collect::<Vec<_>>()
                .join(" ")
        )
    };
    let room = w.saturating_sub(left.len() + right.len() + 2);
    let middle = fit(&middle, room);
    let pad = room.saturating_sub(middle.chars().count());
    let line = format!(
        "{left} {}{middle}{} {right}",
        " ".repeat(pad / 2),
        " ".repeat(pad - pad / 2)
    );
    buf.set_string(inner.x, y + 1, fit(&line, w), Style::new());
}

/// Most points drawn on the scatter (rows beyond are thinned by a fixed stride).
pub const MAX_POINTS: usize = 4000;

/// The scatter of the first two components on a braille canvas, points in their state's
/// colour; grid boundaries drawn as `│`/`─` lines over them and each state's name
/// printed at its centre (readable without colour).
pub fn draw_scatter(f: &mut Frame, th: Theme, v: &NodeView, area: Rect) {
    let (Some(ys), Some(yr)) = (v.y.as_deref(), v.y_range) else {
        return;
    };
    let title = format!(
        " {}: components 1 x 2, {} rows (v: next) ",
        v.name,
        v.x.len()
    );
    let block = Block::default()
        .borders(Borders::ALL)
        .title(fit(&title, area.width.saturating_sub(2) as usize));
    let inner = block.inner(area);
    f.render_widget(block, area);
    if inner.width < 4 || inner.height < 3 {
        return;
    }
    let canvas_area = Rect::new(inner.x, inner.y, inner.width, inner.height - 1);
    let pad = |(lo, hi): (f64, f64)| {
        if hi > lo {
            (lo, hi)
        } else {
            (lo - 0.5, hi + 0.5)
        }
    };
    let xr = pad(v.x_range);
    let yr = pad(yr);
    let k = v.state_names.len();
    let stride = v.x.len().div_ceil(MAX_POINTS).max(1);
    let mut by_state: Vec<Vec<(f64, f64)>> = vec![Vec::new(); k];
    for i in (0..v.x.len()).step_by(stride) {
        if let Some(p) = by_state.get_mut(v.states[i]) {
            p.push((v.x[i], ys[i]));
        }
    }
    let canvas = Canvas::default()
        .marker(Marker::Braille)
        .x_bounds([xr.0, xr.1])
        .y_bounds([yr.0, yr.1])
        .paint(|ctx| {
            for (s, pts) in by_state.iter().enumerate() {
                ctx.draw(&Points {
                    coords: pts,
                    color: th.state_color(s),
                });
            }
        });
    f.render_widget(canvas, canvas_area);
    let buf = f.buffer_mut();
    let (w, h) = (canvas_area.width as usize, canvas_area.height as usize);
    for &b in &v.boundaries_x {
        if let Some(c) = axis_cell(b, xr, w) {
            let x = canvas_area.x + c as u16;
            for r in 0..h {
                let y = canvas_area.y + r as u16;
                buf[(x, y)].set_char('│').set_style(th.dim());
            }
        }
    }
    for &b in &v.boundaries_y {
        if let Some(r) = axis_cell(b, yr, h) {
            let y = canvas_area.y + (h - 1 - r) as u16;
            for c in 0..w {
                let x = canvas_area.x + c as u16;
                let cross = buf[(x, y)].symbol() == "│";
                buf[(x, y)]
                    .set_char(if cross { '┼' } else { '─' })
                    .set_style(th.dim());
            }
        }
    }
    // State names at their centres, bold in their colour.
    for (s, m) in v.marks.iter().enumerate() {
        let (Some(c), Some(r)) = (axis_cell(m.x, xr, w), axis_cell(m.y, yr, h)) else {
            continue;
        };
        let idx = v.state_names.iter().position(|n| *n == m.name).unwrap_or(s);
        let name = fit(&m.name, w);
        let n = name.chars().count();
        let x0 = c.saturating_sub(n / 2).min(w - n);
        let style = th.state(idx).add_modifier(ratatui::style::Modifier::BOLD);
        buf.set_string(
            canvas_area.x + x0 as u16,
            canvas_area.y + (h - 1 - r) as u16,
            &name,
            style,
        );
    }
    let axes = format!(
        "x {} .. {}   y {} .. {}",
        short_number(v.x_range.0),
        short_number(v.x_range.1),
        short_number(yr.0.max(v.y_range.map_or(yr.0, |r| r.0))),
        short_number(v.y_range.map_or(yr.1, |r| r.1)),
    );
    buf.set_string(
        inner.x,
        inner.y + inner.height - 1,
        fit(&axes, inner.width as usize),
        th.dim(),
    );
}
