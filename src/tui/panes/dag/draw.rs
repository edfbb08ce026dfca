//! DAG pane: the layered drawing of the thresholded DAG ([`crate::network::draw`], the
//! same drawing `bnlab show` prints) with the highlights coloured: the target and its Markov
//! blanket, forced arcs (always shown as forced; below the threshold in another colour), and
//! the comparison with a reference (the truth, an expert's network, another session's DAG,
//! any DOT or BIF): extra arcs, reversed arcs (`◆`) and missing arcs (dashed, `▽`), with a
//! legend that counts them, as bnlearn's `graphviz.compare` draws them.
//!
//! The view follows the selection unless it is panned; the compact zoom level cuts the names
//! and the gaps; the focus mode draws only the selected node and its Markov blanket (and,
//! with a reference, the reference's parents and children of the node). [`scene`] is what is
//! drawn, shared with the update loop, which steps the selection through it.

use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Borders, Paragraph};
use ratatui::Frame;

use crate::network::dag::Dag;
use crate::network::draw::{self, ArcMark, Marks, NodeMark, Paint, Spacing};
use crate::session::model::Reference;

use crate::tui::app::{App, DagZoom, Viewport, COMPACT_LABEL};
use crate::tui::panes::{fit, theme, Theme};

/// Node indices in reading order (layer by layer, left to right): the order ↑↓ step in.
pub fn reading_order(lay: &draw::Layout) -> Vec<usize> {
    let mut order: Vec<usize> = (0..lay.boxes.len()).collect();
    order.sort_by_key(|&v| (lay.boxes[v].layer, lay.boxes[v].x, v));
    order
}

/// The most nodes a drawing has that is laid out on the spot even with
/// [`DagView::background`](crate::tui::app::DagView::background): a small graph (the focus
/// mode's, a small network's) takes a millisecond or two, less than the frame a background
/// job would show the list in.
pub const SYNC_LAYOUT_NODES: usize = 60;

/// The layout of a graph, cached in the view while the graph, labels and spacing are the
/// same. With [`DagView::background`](crate::tui::app::DagView::background) a layout not
/// laid out yet is not computed here: it is asked for (the next tick queues the job) and
/// `None` is returned, unless the graph is too large to draw (its list view is cheap).
pub fn cached_layout(
    app: &App,
    graph: &Dag,
    labels: &[String],
    spacing: Spacing,
) -> Option<draw::Layout> {
    let key = (labels.to_vec(), graph.edges(), spacing);
    let mut cache = app.dag.layout.borrow_mut();
    if let Some((k, lay)) = cache.done.as_ref() {
        if *k == key {
            return Some(lay.clone());
        }
    }
    if app.dag.background && graph.n() > SYNC_LAYOUT_NODES && draw::fits(graph) {
        let running = cache.running.as_ref().is_some_and(|(_, k)| *k == key);
        cache.wanted = (!running).then(|| (graph.clone(), labels.to_vec(), spacing));
        return None;
    }
    let lay = draw::layout_with(graph, labels, spacing);
    cache.done = Some((key, lay.clone()));
    Some(lay)
}

/// The reference the DAG is compared with, as the pane shows it.
#[derive(Debug, Clone)]
pub struct Compared<'a> {
    /// Its name (`truth`, or the file's name).
    pub label: String,
    /// Its arcs over the DAG's nodes.
    pub dag: &'a Dag,
    /// Which DAG nodes it has (`None`: all).
    pub covered: Option<&'a [bool]>,
    /// Its nodes the DAG lacks.
    pub only_reference: &'a [String],
}

/// The reference of the app for a DAG over `names`: `None` when there is none (or it is not
/// read yet), an error text when it could not be read.
pub fn compared<'a>(
    app: &'a App,
    dag: &Dag,
    names: &[String],
) -> Option<Result<Compared<'a>, String>> {
    match app.reference() {
        Reference::Off => None,
        Reference::Truth => app.ws.truth.as_ref().filter(|t| t.n() == dag.n()).map(|t| {
            Ok(Compared {
                label: "truth".into(),
                dag: t,
                covered: None,
                only_reference: &[],
            })
        }),
        r => {
            let loaded = app.ws.reference.as_ref()?;
            if loaded.key.0 != r || loaded.key.1 != names {
                return None;
            }
            Some(match &loaded.net {
                Ok(net) if net.dag.n() == dag.n() => Ok(Compared {
                    label: net.label.clone(),
                    dag: &net.dag,
                    covered: Some(&net.covered),
                    only_reference: &net.only_reference,
                }),
                Ok(_) => Err("the reference was read for other nodes".into()),
                Err(e) => Err(e.clone()),
            })
        }
    }
}

/// The highlights of the app's DAG (node indices of the edge matrix), compared with
/// `reference` ([`crate::session::reference::session_marks`], shared with `bnlab report`).
pub fn marks(app: &App, dag: &Dag, names: &[String], reference: Option<&Compared>) -> Marks {
    crate::session::reference::session_marks(
        &app.session,
        dag,
        names,
        reference.map(|c| (c.dag, c.covered)),
    )
}

/// What the pane draws.
#[derive(Debug, Clone)]
pub struct Scene {
    /// The drawn nodes (indices of the edge matrix), in the drawing's numbering.
    pub nodes: Vec<usize>,
    /// The drawing's layout (the drawing's numbering).
    pub layout: draw::Layout,
    /// The marks of the drawn nodes and arcs (the drawing's numbering).
    pub marks: Marks,
    /// The marks of the whole DAG: the legend counts these.
    pub all: Marks,
    /// The selection in the drawing's numbering.
    pub selected: usize,
    /// Whether the graph is too large to draw ([`draw::fits`]): the layout is then the
    /// list view ([`draw::list_layout`]) and the title says why.
    pub listed: bool,
    /// Whether the drawing is being laid out in the background: the layout is then the
    /// list view until it lands, and the title says so.
    pub laying_out: bool,
}

/// The nodes the focus mode draws around `v`: `v`, its Markov blanket and, with a reference,
/// the reference's parents and children of `v`; sorted.
pub fn focus_nodes(dag: &Dag, reference: Option<&Dag>, v: usize) -> Vec<usize> {
    let mut nodes = dag.markov_blanket(v);
    nodes.push(v);
    if let Some(r) = reference.filter(|r| r.n() == dag.n()) {
        nodes.extend(r.parents(v));
        nodes.extend(r.children(v));
    }
    nodes.sort_unstable();
    nodes.dedup();
    nodes
}

/// What the pane draws for the app's DAG over `names`: every node, or the focus nodes; the
/// DAG's arcs with the missing arcs of the reference that are drawn; labels whole, or cut
/// at the compact zoom level.
pub fn scene(app: &App, dag: &Dag, names: &[String]) -> Scene {
    let n = dag.n();
    let sel = app.dag.selected.min(n.saturating_sub(1));
    let reference = compared(app, dag, names).and_then(Result::ok);
    let all = marks(app, dag, names, reference.as_ref());
    let graph = all.drawn_graph(dag);
    let nodes: Vec<usize> = if app.dag.focus && n > 0 {
        focus_nodes(dag, reference.as_ref().map(|c| c.dag), sel)
    } else {
        (0..n).collect()
    };
    let (graph, local) = if nodes.len() == n {
        (graph, all.clone())
    } else {
        (graph.induced(&nodes), all.induced(&nodes))
    };
    let shown: Vec<String> = nodes.iter().map(|&v| names[v].clone()).collect();
    let (labels, spacing) = match app.dag.zoom {
        DagZoom::Normal => (shown, Spacing::NORMAL),
        DagZoom::Compact => (draw::short_labels(&shown, COMPACT_LABEL), Spacing::COMPACT),
    };
    let listed = !draw::fits(&graph);
    let laid = cached_layout(app, &graph, &labels, spacing);
    let laying_out = laid.is_none();
    let layout = laid.unwrap_or_else(|| draw::list_layout(&graph, &labels));
    Scene {
        listed,
        laying_out,
        selected: nodes.iter().position(|&v| v == sel).unwrap_or(0),
        nodes,
        layout,
        marks: local,
        all,
    }
}

fn arc_style(th: Theme, m: ArcMark) -> Style {
    let s = Style::new();
    match (th.color, m) {
        (_, ArcMark::Plain) => s,
        (true, ArcMark::Blanket) => s.fg(Color::Cyan),
        (true, ArcMark::Missing) => s.fg(Color::LightBlue),
        (true, ArcMark::Forced) => s.fg(Color::Green).add_modifier(Modifier::BOLD),
        (true, ArcMark::ForcedBelow) => s.fg(Color::Yellow).add_modifier(Modifier::BOLD),
        (true, ArcMark::Reversed) => s.fg(Color::Magenta).add_modifier(Modifier::BOLD),
        (true, ArcMark::Extra) => s.fg(Color::Red).add_modifier(Modifier::BOLD),
        (false, ArcMark::Blanket | ArcMark::Missing) => s,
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

/// The first of `len` positions to show of `total` so that `lo..hi` is in the middle.
fn scroll_to(lo: usize, hi: usize, len: usize, total: usize) -> usize {
    if total <= len {
        return 0;
    }
    let mid = (lo + hi) / 2;
    mid.saturating_sub(len / 2).min(total - len)
}

/// The top-left cell of a view of `vw` × `vh` cells on the scene's drawing: where it was
/// panned to, else around the selection; always inside the drawing.
pub fn view_origin(app: &App, sc: &Scene, vw: usize, vh: usize) -> (usize, usize) {
    let (w, h) = (sc.layout.width.max(1), sc.layout.height.max(1));
    match (app.dag.pan, sc.layout.boxes.get(sc.selected)) {
        (Some((x, y)), _) => (x.min(w.saturating_sub(vw)), y.min(h.saturating_sub(vh))),
        (None, Some(b)) => (
            scroll_to(b.x, b.x + b.w, vw, w),
            scroll_to(b.y, b.y + 1, vh, h),
        ),
        (None, None) => (0, 0),
    }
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
    let sc = scene(app, dag, names);
    let [top, info] = Layout::vertical([Constraint::Min(3), Constraint::Length(4)]).areas(area);
    draw_drawing(f, app, th, dag, names, &sc, top);
    draw_selection(f, app, dag, names, &sc, info);
}

/// The drawing: around the selection, or where it was panned to.
fn draw_drawing(
    f: &mut Frame,
    app: &App,
    th: Theme,
    dag: &Dag,
    names: &[String],
    sc: &Scene,
    top: Rect,
) {
    let lay = &sc.layout;
    let canvas = draw::paint(lay, &sc.marks);
    let block = Block::default().borders(Borders::ALL);
    let inner = block.inner(top);
    let (vw, vh) = (inner.width as usize, inner.height as usize);
    let (ox, oy) = view_origin(app, sc, vw, vh);
    app.dag.viewport.set(Some(Viewport {
        x: ox,
        y: oy,
        w: vw,
        h: vh,
        width: canvas.width,
        height: canvas.height,
    }));
    // A focus drawing narrower than the view is centred.
    let pad = if app.dag.focus && canvas.width < vw {
        " ".repeat((vw - canvas.width) / 2)
    } else {
        String::new()
    };
    let mut lines: Vec<Line> = Vec::new();
    for y in oy..(oy + vh).min(canvas.height) {
        let row = canvas.row(y);
        let mut spans: Vec<Span> = vec![Span::raw(pad.clone())];
        let mut text = String::new();
        let mut style = Style::new();
        for c in &row[ox.min(row.len())..(ox + vw).min(row.len())] {
            let s = match c.paint {
                Paint::Blank => Style::new(),
                Paint::Node(v, m) => node_style(th, m, v == sc.selected),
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
    let mut title = format!(" DAG {} arcs", dag.edge_count());
    if sc.listed {
        title = format!(
            " DAG {} nodes {} arcs: too many to draw (max {} nodes, {} arcs), listed",
            sc.nodes.len(),
            dag.edge_count(),
            draw::LAYOUT_MAX_NODES,
            draw::LAYOUT_MAX_ARCS
        );
    }
    if sc.laying_out {
        title = format!(
            " DAG {} arcs: laying out the drawing (the list meanwhile)",
            dag.edge_count()
        );
    }
    if sc.nodes.len() < dag.n() {
        title.push_str(&format!(
            " · focus {} ({} of {} nodes)",
            names[sc.nodes[sc.selected]],
            sc.nodes.len(),
            dag.n()
        ));
    }
    if app.dag.zoom == DagZoom::Compact {
        title.push_str(" · compact");
    }
    if canvas.width > vw || canvas.height > vh {
        title.push_str(&format!(
            " · cols {}-{}/{} rows {}-{}/{}",
            ox + 1,
            (ox + vw).min(canvas.width),
            canvas.width,
            oy + 1,
            (oy + vh).min(canvas.height),
            canvas.height
        ));
        title.push_str(if app.dag.pan.is_some() {
            " · panned (c: back)"
        } else {
            " · HJKL pan"
        });
    }
    title.push(' ');
    f.render_widget(Paragraph::new(lines).block(block.title(title)), top);
}

/// The legend's spans: the target, the forced arcs and the comparison, each counted over the
/// whole DAG.
fn legend(app: &App, dag: &Dag, names: &[String], all: &Marks) -> Vec<Span<'static>> {
    let th = theme(app);
    let mut out: Vec<Span> = Vec::new();
    if all.nodes.contains(&NodeMark::Target) {
        out.push(Span::styled(
            "target",
            node_style(th, NodeMark::Target, false),
        ));
        out.push(Span::raw(" "));
        out.push(Span::styled(
            "blanket",
            node_style(th, NodeMark::Blanket, false),
        ));
        out.push(Span::raw(" "));
    }
    if !all.forced.is_empty() {
        let rest = all.forced.len() - all.forced_below.len();
        if rest > 0 {
            out.push(Span::styled(
                format!("forced {rest}"),
                arc_style(th, ArcMark::Forced),
            ));
            out.push(Span::raw(" "));
        }
        if !all.forced_below.is_empty() {
            out.push(Span::styled(
                format!("forced<t {}", all.forced_below.len()),
                arc_style(th, ArcMark::ForcedBelow),
            ));
            out.push(Span::raw(" "));
        }
    }
    match compared(app, dag, names) {
        Some(Ok(c)) => {
            let (has, n) = c.covered.map_or((dag.n(), dag.n()), |cv| {
                (cv.iter().filter(|x| **x).count(), cv.len())
            });
            let on = if has < n {
                format!(" on {has}/{n}")
            } else {
                String::new()
            };
            out.push(Span::raw(format!(
                "vs {}{on}: SHD {} ",
                c.label,
                all.shd().unwrap_or(0)
            )));
            for (m, text) in [
                (
                    ArcMark::Missing,
                    format!("{}missing {}", draw::ARROW_MISSING, all.missing.len()),
                ),
                (ArcMark::Extra, format!("extra {}", all.extra.len())),
                (
                    ArcMark::Reversed,
                    format!("{}reversed {}", draw::ARROW_REVERSED, all.reversed.len()),
                ),
            ] {
                out.push(Span::styled(text, arc_style(th, m)));
                out.push(Span::raw(" "));
            }
            if !all.hidden.is_empty() {
                out.push(Span::styled(
                    format!("({} not drawn: cycle)", all.hidden.len()),
                    th.dim(),
                ));
            }
        }
        Some(Err(e)) => out.push(Span::styled(format!("reference: {e}"), th.error())),
        None => {}
    }
    if out.is_empty() {
        out.push(Span::styled(
            "no highlights: r compares with a reference; a target (pane 5), forced arcs (pane 3)",
            th.dim(),
        ));
    }
    out
}

/// The selected node with its parents and children, and the legend of the marks shown.
fn draw_selection(f: &mut Frame, app: &App, dag: &Dag, names: &[String], sc: &Scene, info: Rect) {
    let sel = sc.nodes.get(sc.selected).copied().unwrap_or(0);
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
    f.render_widget(
        Paragraph::new(vec![sel_line, Line::from(legend(app, dag, names, &sc.all))]).block(
            Block::default()
                .borders(Borders::ALL)
                .title(" ↑↓ select · HJKL pan · z zoom · f focus · / find · r/R compare "),
        ),
        info,
    );
}
