//! DAG pane: the layered drawing of the thresholded DAG ([`crate::network::draw`], the
//! same drawing `bnlab show` prints), scrolled to keep the selected node in view, with the
//! highlights coloured: the target and its Markov blanket, forced arcs, forced arcs below
//! the threshold, and arcs that differ from the truth.

use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Borders, Paragraph};
use ratatui::Frame;

use crate::ensemble::Presence;
use crate::network::dag::Dag;
use crate::network::draw::{self, ArcMark, Highlight, Marks, NodeMark, Paint};

use super::{fit, theme, Theme};
use crate::tui::app::App;

/// Node indices in reading order (layer by layer, left to right): the order ↑↓ step in.
pub fn reading_order(lay: &draw::Layout) -> Vec<usize> {
    let mut order: Vec<usize> = (0..lay.boxes.len()).collect();
    order.sort_by_key(|&v| (lay.boxes[v].layer, lay.boxes[v].x, v));
    order
}

/// The layout of the app's DAG, cached in the view while the DAG is unchanged.
pub fn cached_layout(app: &App, dag: &Dag, names: &[String]) -> draw::Layout {
    let key = (names.to_vec(), dag.edges());
    let mut cache = app.dag.layout.borrow_mut();
    match cache.as_ref() {
        Some((k, lay)) if *k == key => lay.clone(),
        _ => {
            let lay = draw::layout(dag, names);
            *cache = Some((key, lay.clone()));
            lay
        }
    }
}

/// The highlights of the app's DAG (node indices of the edge matrix).
pub fn marks(app: &App, dag: &Dag, names: &[String]) -> Marks {
    let idx = |n: &str| names.iter().position(|x| x == n);
    let target = crate::session::compute::target(&app.session).and_then(|t| idx(&t));
    let forced: Vec<(usize, usize)> = app
        .session
        .edges
        .forced
        .iter()
        .filter_map(|(a, b)| Some((idx(a)?, idx(b)?)))
        .collect();
    let r = app.session.results.as_ref();
    let below: Vec<(usize, usize)> = match (
        r.and_then(|r| r.edge_matrix.as_ref()),
        r.and_then(|r| r.threshold),
    ) {
        (Some(m), Some(t)) => forced
            .iter()
            .copied()
            .filter(|&(a, b)| {
                let v = match app.session.edges.presence {
                    Presence::Directed => m.share[a][b],
                    Presence::Undirected => m.strength(a, b),
                };
                v < t
            })
            .collect(),
        _ => Vec::new(),
    };
    Marks::new(
        dag,
        &Highlight {
            target,
            forced: &forced,
            below: &below,
            reference: app.ws.truth.as_ref().filter(|t| t.n() == dag.n()),
            covered: None,
        },
    )
}

fn arc_style(th: Theme, m: ArcMark) -> Style {
    let s = Style::new();
    match (th.color, m) {
        (_, ArcMark::Plain) => s,
        (true, ArcMark::Blanket) => s.fg(Color::Cyan),
        (true, ArcMark::Forced) => s.fg(Color::Green).add_modifier(Modifier::BOLD),
        (true, ArcMark::ForcedBelow) => s.fg(Color::Yellow).add_modifier(Modifier::BOLD),
        (true, ArcMark::Reversed) => s.fg(Color::Magenta).add_modifier(Modifier::BOLD),
        (true, ArcMark::Extra) => s.fg(Color::Red).add_modifier(Modifier::BOLD),
        (true, ArcMark::Missing) => s.fg(Color::Blue),
        (false, ArcMark::Blanket) => s,
        (false, _) => s.add_modifier(Modifier::BOLD),
    }
}

fn node_style(th: Theme, m: NodeMark, selected: bool) -> Style {
    let s = match (th.color, m) {
        (_, NodeMark::Plain) => Style::new(),
        (true, NodeMark::Blanket) => Style::new().fg(Color::Cyan).add_modifier(Modifier::BOLD),
        (true, NodeMark::Target) => Style::new()
            .fg(Color::Magenta)
            .add_modifier(Modifier::BOLD | Modifier::UNDERLINED),
        (false, NodeMark::Blanket) => Style::new().add_modifier(Modifier::BOLD),
        (false, NodeMark::Target) => {
            Style::new().add_modifier(Modifier::BOLD | Modifier::UNDERLINED)
        }
    };
    if selected {
        s.add_modifier(Modifier::REVERSED)
    } else {
        s
    }
}

/// The first of `len` positions to show of `total` so that `lo..hi` is visible (centred
/// when it moves out of view).
fn scroll_to(lo: usize, hi: usize, len: usize, total: usize) -> usize {
    if total <= len {
        return 0;
    }
    let mid = (lo + hi) / 2;
    mid.saturating_sub(len / 2).min(total - len)
}

/// Draws the pane.
pub fn draw(f: &mut Frame, app: &App, area: Rect) {
    let th = theme(app);
    let (Some(dag), Some(names)) = (&app.ws.dag, app.matrix_names()) else {
        let msg = "No DAG yet: learn in pane 2 (the DAG follows the threshold in pane 3).";
        f.render_widget(
            Paragraph::new(msg).block(Block::default().borders(Borders::ALL).title(" DAG ")),
            area,
        );
        return;
    };
    let n = dag.n();
    let sel = app.dag.selected.min(n.saturating_sub(1));
    let lay = cached_layout(app, dag, names);
    let mk = marks(app, dag, names);
    let [top, info] = Layout::vertical([Constraint::Min(3), Constraint::Length(4)]).areas(area);
    draw_drawing(f, th, dag, &lay, &mk, sel, top);
    draw_selection(f, app, dag, names, &mk, sel, info);
}

/// The drawing, scrolled so that the selected node is in view.
fn draw_drawing(
    f: &mut Frame,
    th: Theme,
    dag: &Dag,
    lay: &draw::Layout,
    mk: &draw::Marks,
    sel: usize,
    top: Rect,
) {
    let canvas = draw::paint(lay, mk);
    let block = Block::default().borders(Borders::ALL);
    let inner = block.inner(top);
    let (vw, vh) = (inner.width as usize, inner.height as usize);
    let (ox, oy) = match lay.boxes.get(sel) {
        Some(b) => (
            scroll_to(b.x, b.x + b.w, vw, canvas.width),
            scroll_to(b.y, b.y + 1, vh, canvas.height),
        ),
        None => (0, 0),
    };
    let mut lines: Vec<Line> = Vec::new();
    for y in oy..(oy + vh).min(canvas.height) {
        let row = canvas.row(y);
        let mut spans: Vec<Span> = Vec::new();
        let mut text = String::new();
        let mut style = Style::new();
        for c in &row[ox.min(row.len())..(ox + vw).min(row.len())] {
            let s = match c.paint {
                Paint::Blank => Style::new(),
                Paint::Node(v, m) => node_style(th, m, v == sel),
                Paint::Arc(m) => arc_style(th, m),
            };
            if s != style && !text.is_empty() {
                spans.push(Span::styled(std::mem::take(&mut text), style));
            }
            style = s;
            text.push(c.ch);
        }
        if !text.is_empty() {
            spans.push(Span::styled(text, style));
        }
        lines.push(Line::from(spans));
    }
    let scroll = if canvas.width > vw || canvas.height > vh {
        format!(
            " · view {}-{} of {} cols, {}-{} of {} rows (↑↓ scroll with the selection)",
            ox + 1,
            (ox + vw).min(canvas.width),
            canvas.width,
            oy + 1,
            (oy + vh).min(canvas.height),
            canvas.height
        )
    } else {
        String::new()
    };
    f.render_widget(
        Paragraph::new(lines)
            .block(block.title(format!(" DAG: {} arcs{scroll} ", dag.edge_count()))),
        top,
    );
}

/// The selected node with its parents and children, and the legend of the marks shown.
fn draw_selection(
    f: &mut Frame,
    app: &App,
    dag: &Dag,
    names: &[String],
    mk: &draw::Marks,
    sel: usize,
    info: Rect,
) {
    let th = theme(app);
    let list = |v: &[usize]| -> String {
        if v.is_empty() {
            "-".into()
        } else {
            v.iter()
                .map(|&p| names[p].as_str())
                .collect::<Vec<_>>()
                .join(", ")
        }
    };
    let iw = info.width.saturating_sub(2) as usize;
    let sel_line = Line::from(vec![
        Span::styled(
            names.get(sel).cloned().unwrap_or_default(),
            Style::new().add_modifier(Modifier::BOLD),
        ),
        Span::raw(fit(
            &format!(
                "  parents: {}  children: {}",
                list(dag.parents(sel)),
                list(dag.children(sel))
            ),
            iw.saturating_sub(names.get(sel).map_or(0, |s| s.chars().count())),
        )),
    ]);
    let mut legend: Vec<Span> = Vec::new();
    if mk.nodes.contains(&NodeMark::Target) {
        legend.push(Span::styled(
            "target",
            node_style(th, NodeMark::Target, false),
        ));
        legend.push(Span::raw(" "));
        legend.push(Span::styled(
            "blanket",
            node_style(th, NodeMark::Blanket, false),
        ));
        legend.push(Span::raw(" "));
    }
    for (m, what) in [
        (ArcMark::Forced, "forced"),
        (ArcMark::ForcedBelow, "forced<t"),
        (ArcMark::Reversed, "reversed"),
        (ArcMark::Extra, "extra"),
    ] {
        let k = mk.arcs.values().filter(|x| **x == m).count();
        if k > 0 {
            legend.push(Span::styled(format!("{what} {k}"), arc_style(th, m)));
            legend.push(Span::raw(" "));
        }
    }
    if app.ws.truth.is_some() {
        legend.push(Span::raw(format!("missing vs truth {}", mk.missing.len())));
        if !mk.missing.is_empty() {
            let m: Vec<String> = mk
                .missing
                .iter()
                .map(|&(a, b)| format!("{}->{}", names[a], names[b]))
                .collect();
            legend.push(Span::styled(format!(": {}", m.join(" ")), th.dim()));
        }
    }
    if legend.is_empty() {
        legend.push(Span::styled(
            "no highlights: set a target (pane 5), force arcs (pane 3) or a truth",
            th.dim(),
        ));
    }
    f.render_widget(
        Paragraph::new(vec![sel_line, Line::from(legend)]).block(
            Block::default()
                .borders(Borders::ALL)
                .title(" ↑↓ select · d DOT · b BIF "),
        ),
        info,
    );
}
