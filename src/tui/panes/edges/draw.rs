//! Edges pane: the edge matrix as a shaded grid (rows from, columns to), the threshold and
//! the live DAG statistics.

use ratatui::buffer::Buffer;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Borders, Paragraph, Widget, Wrap};
use ratatui::Frame;

use crate::session::model::Threshold;

use crate::tui::app::App;
use crate::tui::panes::{fit, theme, window_start, Theme};

/// Width of a matrix cell: a blank, the share in % and one flag: the arc's mark, or `~` when
/// the cell has no mark and the runs orient the pair both ways (see
/// [`crate::ensemble::EdgeMatrix::both_ways`]). The leading blank keeps neighbouring cells
/// apart (`100* 91~`), whatever they hold.
pub const CELL: usize = 5;
/// Width of the row labels.
pub const LABEL: usize = 12;

/// Width of the row labels when the names are in a legend under the grid (numbers only).
pub const LABEL_NARROW: usize = 4;

/// The legend of node names (`1 name  2 name ...`) packed into lines of `w` columns.
pub fn legend_lines(names: &[String], w: usize) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    let mut cur = String::new();
    for (i, n) in names.iter().enumerate() {
        let item = format!("{} {}", i + 1, n);
        let need = cur.chars().count() + if cur.is_empty() { 0 } else { 2 } + item.chars().count();
        if !cur.is_empty() && need > w {
            lines.push(std::mem::take(&mut cur));
        }
        if !cur.is_empty() {
            cur.push_str("  ");
        }
        cur.push_str(&item);
    }
    if !cur.is_empty() {
        lines.push(cur);
    }
    lines
}

/// The widest row label: the number and a name of up to 16 characters.
pub const LABEL_WIDE: usize = 21;

/// The grid's row-label width for `names` in an area of `w` × `h`. Labels are a number and
/// the name, as wide as the longest name allows (up to [`LABEL_WIDE`]), when every column
/// still fits beside them; else, when every row fits and the rows left under them hold the
/// legend of names, numbers only ([`LABEL_NARROW`]), so more columns fit; else a number and
/// a cut name ([`LABEL`]). Numbers make every label unique, however names are cut.
pub fn label_width(names: &[String], w: usize, h: usize) -> usize {
    let n = names.len();
    let longest = names.iter().map(|s| s.chars().count()).max().unwrap_or(0);
    let wide = (longest + 5).clamp(LABEL, LABEL_WIDE);
    if wide + n * CELL <= w {
        wide
    } else if w > LABEL && h > n + 1 && legend_lines(names, w).len() < h - n - 1 {
        LABEL_NARROW
    } else {
        LABEL
    }
}

/// Mark of an arc: in the DAG `*`, forced `+`, forbidden `x`, skipped (cycle) `!`. While the
/// stored threshold results are stale (a threshold edit during a preparation), the DAG
/// drawn from the matrix alone (`ws.dag`) gives the `*`.
fn mark(app: &App, a: &str, b: &str) -> char {
    let e = &app.session.edges;
    let has = |v: &[(String, String)]| v.iter().any(|(x, y)| x == a && y == b);
    let r = app.session.results.as_ref();
    let stored = r.is_some_and(|r| r.holds(crate::session::model::Stage::Threshold));
    let in_ws_dag = || {
        let (Some(d), Some(names)) = (&app.ws.dag, app.matrix_names()) else {
            return false;
        };
        let idx = |n: &str| names.iter().position(|x| x == n);
        matches!((idx(a), idx(b)), (Some(i), Some(j)) if d.has_edge(i, j))
    };
    if has(&e.forbidden) {
        'x'
    } else if has(&e.forced) {
        '+'
    } else if r.is_some_and(|r| has(&r.skipped)) {
        '!'
    } else if r.is_some_and(|r| has(&r.dag)) || (!stored && in_ws_dag()) {
        '*'
    } else {
        ' '
    }
}

/// The threshold shown: the one the stored results used, else (while they are stale, during
/// a preparation) the set value; `None` for an automatic one not computed yet.
fn shown_threshold(app: &App) -> Option<f64> {
    app.session
        .results
        .as_ref()
        .and_then(|r| r.threshold)
        .or(match app.session.edges.threshold {
            Threshold::Value(v) => Some(v),
            Threshold::Auto => None,
        })
}

/// Lines of the side panel in the strip under the grid (borders included).
pub const STRIP: u16 = 7;

/// The height of the grid when the grid of `names` gets the full width of `area`, with the
/// side panel as a strip of [`STRIP`] lines under it: when not every column fits beside the
/// side panel (`side_w` wide), at least three more do across the full width, and the height
/// holds every row, the legend of names and the strip. A wide terminal then shows more
/// columns instead of empty rows. `None`: the side panel stays beside the grid.
pub fn strip_layout(names: &[String], area: Rect, side_w: u16) -> Option<u16> {
    let n = names.len();
    let beside = (area.width.saturating_sub(side_w + 2) as usize).saturating_sub(LABEL_NARROW);
    let full_w = area.width.saturating_sub(2) as usize;
    let full = full_w.saturating_sub(LABEL_NARROW);
    let cols = |w: usize| (w / CELL).min(n);
    let legend = legend_lines(names, full_w).len();
    // Borders, the column header, every row, a blank line and the legend.
    let grid_h = 2 + 1 + n + 1 + legend;
    (cols(beside) < n
        && cols(full) >= cols(beside) + 3
        && area.height as usize >= grid_h + STRIP as usize)
        .then_some(grid_h as u16)
}

/// Draws the pane.
pub fn draw(f: &mut Frame, app: &App, area: Rect) {
    // The side panel's lines fit 26 columns; a wide screen gives the grid the rest.
    let side_w = if area.width >= 100 { 28 } else { 26 };
    let names = app.matrix_names().unwrap_or_default();
    if let Some(list) = &app.edges.pairs {
        let [grid, side] =
            Layout::horizontal([Constraint::Min(20), Constraint::Length(side_w)]).areas(area);
        draw_pairs(f, app, list, grid);
        draw_side(f, app, side);
        return;
    }
    let block = Block::default()
        .borders(Borders::ALL)
        .title(" Edge matrix: share % (row -> column) ");
    if let Some(grid_h) = strip_layout(names, area, side_w) {
        let [grid, side, _] = Layout::vertical([
            Constraint::Length(grid_h),
            Constraint::Length(STRIP),
            Constraint::Min(0),
        ])
        .areas(area);
        let inner = block.inner(grid);
        f.render_widget(block, grid);
        render_grid(app, inner, f.buffer_mut());
        draw_strip(f, app, side, side_w - 2);
        return;
    }
    let [grid, side] =
        Layout::horizontal([Constraint::Min(20), Constraint::Length(side_w)]).areas(area);
    let inner = block.inner(grid);
    f.render_widget(block, grid);
    render_grid(app, inner, f.buffer_mut());
    draw_side(f, app, side);
}

/// Renders the grid into a buffer area (also used by the benchmark test).
pub fn render_grid(app: &App, area: Rect, buf: &mut Buffer) {
    let th = theme(app);
    let Some(m) = app.edge_matrix() else {
        let msg = "No edge matrix yet. Go to 2 Learn and press Enter to run the learners.";
        Widget::render(Paragraph::new(msg).wrap(Wrap { trim: true }), area, buf);
        return;
    };
    let n = m.n();
    let t = shown_threshold(app).unwrap_or(0.5);
    let w = area.width as usize;
    let h = area.height as usize;
    if w <= LABEL || h < 2 {
        return;
    }
    let label = label_width(&m.names, w, h);
    let vis_c = ((w - label) / CELL).min(n);
    let vis_r = (h - 1).min(n);
    let c0 = window_start(app.edges.col, vis_c, n);
    let r0 = window_start(app.edges.row, vis_r, n);
    let y0 = area.y;
    // Column header: node numbers, the cursor's highlighted.
    let left = if c0 > 0 { "<" } else { " " };
    let right = if c0 + vis_c < n { ">" } else { " " };
    let mut x = area.x + label as u16;
    buf.set_string(
        area.x,
        y0,
        format!("{left}{:>w$}", "", w = label - 2),
        th.dim(),
    );
    buf.set_string(area.x + label as u16 - 1, y0, right, th.dim());
    for j in c0..c0 + vis_c {
        let style = if j == app.edges.col {
            th.accent().add_modifier(Modifier::REVERSED)
        } else {
            th.accent()
        };
        buf.set_string(x, y0, format!("{:>4} ", j + 1), style);
        x += CELL as u16;
    }
    for (k, i) in (r0..r0 + vis_r).enumerate() {
        let y = y0 + 1 + k as u16;
        let text = if label > LABEL_NARROW {
            format!("{:>3} {}", i + 1, fit(&m.names[i], label - 5))
        } else {
            format!("{:>3}", i + 1)
        };
        let lstyle = if i == app.edges.row {
            th.accent().add_modifier(Modifier::REVERSED)
        } else {
            Style::new()
        };
        buf.set_string(area.x, y, format!("{text:<w$}", w = label - 1), lstyle);
        let mut x = area.x + label as u16;
        for j in c0..c0 + vis_c {
            let cursor = i == app.edges.row && j == app.edges.col;
            let (text, mut style) = if i == j {
                ("   · ".to_string(), th.dim())
            } else {
                let s = m.share[i][j];
                let mk = mark(app, &m.names[i], &m.names[j]);
                let pct = (s * 100.0).round() as u32;
                let body = if pct == 0 && mk == ' ' {
                    "  .".to_string()
                } else {
                    format!("{pct:>3}")
                };
                let mut st = th.shade(s);
                if s >= t || mk != ' ' {
                    st = st.add_modifier(Modifier::BOLD);
                }
                let flag = if mk == ' ' && m.both_ways(i, j) {
                    '~'
                } else {
                    mk
                };
                (format!(" {body}{flag}"), st)
            };
            if cursor {
                style = th.selected();
            }
            buf.set_string(x, y, text, style);
            x += CELL as u16;
        }
    }
    if label == LABEL_NARROW {
        // The names, under the rows.
        for (k, l) in legend_lines(&m.names, w).iter().enumerate() {
            buf.set_string(area.x, y0 + 2 + vis_r as u16 + k as u16, l, th.dim());
        }
    }
}

/// The side panel in its own column: the threshold, the DAG's statistics, the cursor's arc
/// and, when the height allows, the keys.
fn draw_side(f: &mut Frame, app: &App, area: Rect) {
    let tw = area.width.saturating_sub(4) as usize;
    let lines = side_lines(app, tw, area.height > 18);
    let p = Paragraph::new(lines).block(
        Block::default()
            .borders(Borders::ALL)
            .title(" Threshold and DAG "),
    );
    f.render_widget(p, area);
}

/// The side panel as a strip under the grid: the same lines, flowed into columns of
/// `col_w`, as many as the width holds (the keys are left out first; they are in Help).
fn draw_strip(f: &mut Frame, app: &App, area: Rect, col_w: u16) {
    let block = Block::default()
        .borders(Borders::ALL)
        .title(" Threshold and DAG ");
    let inner = block.inner(area);
    f.render_widget(block, area);
    let per = inner.height.max(1) as usize;
    let cols = (inner.width / (col_w + 1)).max(1) as usize;
    let tw = col_w.saturating_sub(2) as usize;
    let mut lines = side_lines(app, tw, true);
    if lines.len().div_ceil(per) > cols {
        lines = side_lines(app, tw, false);
    }
    // A blank line at the top of a column is dropped.
    let mut chunks: Vec<Vec<Line>> = vec![Vec::new()];
    for l in lines {
        if chunks.last().is_some_and(|c| c.len() == per) {
            chunks.push(Vec::new());
        }
        #[expect(
            clippy::expect_used,
            reason = "`chunks` starts with one chunk and only grows"
        )]
        let c = chunks.last_mut().expect("one chunk");
        if c.is_empty() && l.width() == 0 {
            continue;
        }
        c.push(l);
    }
    for (k, c) in chunks.into_iter().take(cols).enumerate() {
        let x = inner.x + k as u16 * (col_w + 1);
        let r = Rect::new(x, inner.y, col_w.min(inner.right() - x), inner.height);
        f.render_widget(Paragraph::new(c), r);
    }
}

/// The side panel's lines for a column `tw + 4` wide; `keys` adds the key reminders.
/// The threshold entry while typing, and the field it refused at Enter.
fn entry_lines(app: &App, th: Theme) -> Vec<Line<'static>> {
    let Some(e) = &app.edges.entry else {
        return Vec::new();
    };
    let mut out = vec![Line::styled(
        format!("type: {e}_  (Enter/Esc)"),
        th.edited(),
    )];
    if let Some(r) = &app.edges.refused {
        out.push(Line::styled(
            format!("{} {}: expected {}", r.param, r.value, r.expected),
            th.error(),
        ));
    }
    out
}

fn side_lines(app: &App, tw: usize, keys: bool) -> Vec<Line<'static>> {
    let th = theme(app);
    let mut lines: Vec<Line> = Vec::new();
    let r = app.session.results.as_ref();
    let t_label = match app.session.edges.threshold {
        Threshold::Value(_) => "",
        Threshold::Auto => " (auto)",
    };
    let t = shown_threshold(app);
    lines.push(Line::from(vec![
        Span::raw("threshold "),
        Span::styled(t.map_or("-".into(), |t| format!("{t:.2}")), th.accent()),
        Span::raw(t_label),
        Span::raw(match app.session.edges.presence {
            crate::ensemble::Presence::Directed => "",
            crate::ensemble::Presence::Undirected => " undir.",
        }),
    ]));
    let frac = t.unwrap_or(0.0);
    let slider: String = (0..tw)
        .map(|k| {
            if ((frac * (tw.saturating_sub(1)) as f64).round() as usize) == k {
                '|'
            } else {
                '-'
            }
        })
        .collect();
    lines.push(Line::from(format!("0{slider}1")));
    lines.extend(entry_lines(app, th));
    if let Some(r) = r {
        if let Some(m) = &r.edge_matrix {
            let arcs = if r.holds(crate::session::model::Stage::Threshold) {
                r.dag.len()
            } else {
                app.ws.dag.as_ref().map_or(0, |d| d.edge_count())
            };
            lines.push(Line::from(format!(
                "arcs {}  skipped {}",
                arcs,
                r.skipped.len()
            )));
            lines.push(Line::from(format!(
                "SHD vs truth {}",
                r.shd.map_or("-".into(), |s| s.to_string())
            )));
            lines.push(Line::from(format!(
                "score {}",
                r.score
                    .map_or("(data not ready)".into(), |s| format!("{s:.1}"))
            )));
            lines.push(Line::from(format!("runs {} of {}", r.runs.1, r.runs.0)));
            let e = &app.session.edges;
            lines.push(Line::from(format!(
                "forced {}  forbidden {}",
                e.forced.len(),
                e.forbidden.len()
            )));
            lines.push(Line::from(""));
            let (i, j) = (app.edges.row, app.edges.col);
            if i < m.n() && j < m.n() {
                lines.push(Line::styled("cursor", th.accent()));
                lines.push(Line::from(fit(&format!("{} ->", m.names[i]), tw + 2)));
                lines.push(Line::from(fit(&format!("  {}", m.names[j]), tw + 2)));
                if i != j {
                    let status = match mark(app, &m.names[i], &m.names[j]) {
                        '*' => "in the DAG",
                        '+' => "forced",
                        'x' => "forbidden",
                        '!' => "skipped: cycle",
                        _ => "not in the DAG",
                    };
                    lines.push(Line::from(format!(
                        "share {:.0}%  back {:.0}%",
                        100.0 * m.share[i][j],
                        100.0 * m.share[j][i]
                    )));
                    lines.push(Line::from(format!("support {} runs", m.support[i][j])));
                    lines.push(Line::from(status));
                    if m.both_ways(i, j) {
                        lines.push(Line::styled("~ both ways: f orients", th.edited()));
                    }
                }
            }
        }
    }
    if keys {
        lines.push(Line::from(""));
        lines.push(Line::styled("+/- .01 ]/[ .05 t type", th.dim()));
        lines.push(Line::styled("a auto f force x forbid", th.dim()));
        lines.push(Line::styled("c clear d undirected", th.dim()));
        lines.push(Line::styled("*DAG +forced xforbidden", th.dim()));
        lines.push(Line::styled("!cycle ~both ways", th.dim()));
    }
    lines
}

/// One pair of the pair list: nodes `a < b` (matrix indices), the share of each direction,
/// and the truth's arc between them, if a truth is loaded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairRow {
    /// The first node (the smaller index).
    pub a: usize,
    /// The second node.
    pub b: usize,
    /// Share of the runs with a -> b.
    pub ab: f64,
    /// Share of the runs with b -> a.
    pub ba: f64,
    /// Undirected strength: the share of the runs with the pair adjacent (capped at 1).
    pub strength: f64,
    /// Whether the runs orient it both ways (each direction in a fifth of the runs).
    pub both_ways: bool,
    /// The truth's arc: `Some(true)` a -> b, `Some(false)` b -> a, `None` no arc; the outer
    /// `None` without a truth.
    pub truth: Option<Option<bool>>,
}

impl PairRow {
    /// The majority direction (a -> b on a tie).
    pub fn majority(&self) -> (usize, usize) {
        if self.ba > self.ab {
            (self.b, self.a)
        } else {
            (self.a, self.b)
        }
    }

    /// How far the runs are from the truth: one less the share of the true arc's direction,
    /// or the strength when the truth has no arc (`None` without a truth).
    pub fn off_truth(&self) -> Option<f64> {
        self.truth.map(|t| match t {
            Some(true) => 1.0 - self.ab,
            Some(false) => 1.0 - self.ba,
            None => self.strength,
        })
    }
}

/// The pair list's rows: every pair some run drew (and every true arc), filtered and sorted
/// by the list's settings.
pub fn pair_rows(app: &App) -> Vec<PairRow> {
    use crate::tui::app::PairSort;
    let (Some(m), Some(list)) = (app.edge_matrix(), app.edges.pairs.as_ref()) else {
        return Vec::new();
    };
    let n = m.n();
    let truth = app.ws.truth.as_ref().filter(|t| t.n() == n);
    let mut rows: Vec<PairRow> = (0..n)
        .flat_map(|a| (a + 1..n).map(move |b| (a, b)))
        .map(|(a, b)| PairRow {
            a,
            b,
            ab: m.share[a][b],
            ba: m.share[b][a],
            strength: m.strength(a, b),
            both_ways: m.both_ways(a, b),
            truth: truth.map(|t| {
                if t.has_edge(a, b) {
                    Some(true)
                } else if t.has_edge(b, a) {
                    Some(false)
                } else {
                    None
                }
            }),
        })
        .filter(|r| r.strength > 0.0 || matches!(r.truth, Some(Some(_))))
        .filter(|r| !list.uncertain_only || r.both_ways)
        .filter(|r| r.strength + 1e-12 >= list.min_strength)
        .collect();
    let name = |r: &PairRow| (m.names[r.a].clone(), m.names[r.b].clone());
    match list.sort {
        PairSort::Strength => rows.sort_by(|x, y| y.strength.total_cmp(&x.strength)),
        PairSort::Uncertain => rows.sort_by(|x, y| {
            let u = |r: &PairRow| (r.ab - r.ba).abs() / r.strength.max(1e-12);
            u(x).total_cmp(&u(y))
                .then(y.strength.total_cmp(&x.strength))
        }),
        PairSort::Truth => rows.sort_by(|x, y| {
            let d = |r: &PairRow| r.off_truth().unwrap_or(0.0);
            d(y).total_cmp(&d(x))
        }),
        PairSort::Name => rows.sort_by_key(name),
    }
    rows
}

/// The pair list, in place of the grid: per pair both shares, the strength, `~` for both
/// ways, the truth's arc and the distance from it; the selected pair is the grid cursor's.
fn draw_pairs(f: &mut Frame, app: &App, list: &crate::tui::app::PairList, area: Rect) {
    let th = theme(app);
    let names = app.matrix_names().unwrap_or_default();
    let rows = pair_rows(app);
    let mut title = format!(" Pairs ({}, {}", rows.len(), list.sort.label());
    if list.uncertain_only {
        title.push_str(", both ways");
    }
    if list.min_strength > 0.0 {
        title.push_str(&format!(", >= {:.0}%", 100.0 * list.min_strength));
    }
    title.push_str("; v grid) ");
    let block = Block::default()
        .borders(Borders::ALL)
        .title(fit(&title, area.width.saturating_sub(2) as usize));
    let inner = block.inner(area);
    f.render_widget(block, area);
    let w = inner.width as usize;
    // "a - b" then " ab%  ba%  str% ~ truth  off%": 30 columns after the names.
    let name_w = (w.saturating_sub(31) / 2).clamp(3, 16);
    let mut lines = vec![Line::styled(
        format!(
            "{:<nw$} {:>4} {:>4} {:>4}   {:<5} {:>4}",
            "pair (a - b)",
            "a>b",
            "b>a",
            "str",
            "truth",
            "off",
            nw = 2 * name_w + 3
        ),
        th.dim(),
    )];
    let room = (inner.height as usize).saturating_sub(1);
    let sel = list.selected.min(rows.len().saturating_sub(1));
    let first = sel.saturating_sub(room.saturating_sub(1));
    for (i, r) in rows.iter().enumerate().skip(first).take(room) {
        let pct = |x: f64| format!("{:>3.0}%", 100.0 * x);
        let truth = match r.truth {
            None => "",
            Some(Some(true)) => "a>b",
            Some(Some(false)) => "b>a",
            Some(None) => "none",
        };
        let off = r.off_truth().map_or(String::new(), pct);
        let text = format!(
            "{:<nw$} - {:<nw$} {} {} {} {} {:<5} {:>4}",
            fit(&names[r.a], name_w),
            fit(&names[r.b], name_w),
            pct(r.ab),
            pct(r.ba),
            pct(r.strength),
            if r.both_ways { '~' } else { ' ' },
            truth,
            off,
            nw = name_w
        );
        let style = if i == sel {
            th.selected()
        } else {
            Style::new()
        };
        lines.push(Line::styled(text, style));
    }
    if rows.is_empty() {
        lines.push(Line::from("no pair passes the filter (U, < >)"));
    }
    f.render_widget(Paragraph::new(lines), inner);
}
