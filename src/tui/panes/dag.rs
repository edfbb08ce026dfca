//! DAG pane: the parents of each node, and a layered drawing (layer = longest path from a
//! root), with the selected node's parents and children marked.

use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Borders, Paragraph};
use ratatui::Frame;

use bnlab::network::dag::Dag;

use super::super::app::App;
use super::{fit, theme};

/// Layer of every node: 0 for roots, else 1 + the largest layer of its parents.
pub fn layers(dag: &Dag) -> Vec<usize> {
    let mut layer = vec![0; dag.n()];
    for v in dag.topological_order() {
        layer[v] = dag
            .parents(v)
            .iter()
            .map(|&p| layer[p] + 1)
            .max()
            .unwrap_or(0);
    }
    layer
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
    let left_w = (area.width / 2).clamp(30, 50);
    let [left, right] =
        Layout::horizontal([Constraint::Length(left_w), Constraint::Min(20)]).areas(area);

    // Parents list, scrolled to keep the selection visible.
    let h = left.height.saturating_sub(2) as usize;
    let start = super::edges::window_start(sel, h, n);
    let lw = left_w.saturating_sub(2) as usize;
    let list: Vec<Line> = (start..(start + h).min(n))
        .map(|v| {
            let ps: Vec<&str> = dag.parents(v).iter().map(|&p| names[p].as_str()).collect();
            let text = fit(
                &format!(
                    "{:<12} <- {}",
                    fit(&names[v], 12),
                    if ps.is_empty() {
                        "-".into()
                    } else {
                        ps.join(", ")
                    }
                ),
                lw,
            );
            let style = if v == sel {
                th.selected()
            } else {
                Style::new()
            };
            Line::styled(text, style)
        })
        .collect();
    f.render_widget(
        Paragraph::new(list).block(
            Block::default()
                .borders(Borders::ALL)
                .title(format!(" Parents ({} arcs) ", dag.edge_count())),
        ),
        left,
    );

    // Layered drawing: one line group per layer, boxes wrapped to the width.
    let lay = layers(dag);
    let depth = lay.iter().copied().max().unwrap_or(0);
    let rw = right.width.saturating_sub(2) as usize;
    let mut lines: Vec<Line> = Vec::new();
    for d in 0..=depth {
        let mut spans: Vec<Span> = vec![Span::styled(format!("L{d:<2}"), th.dim())];
        let mut used = 3;
        for v in (0..n).filter(|&v| lay[v] == d) {
            let label = format!("[{}]", fit(&names[v], 12));
            let w = label.chars().count() + 1;
            if used + w > rw && used > 3 {
                lines.push(Line::from(std::mem::take(&mut spans)));
                spans.push(Span::raw("   "));
                used = 3;
            }
            let style = if v == sel {
                th.selected()
            } else if dag.has_edge(v, sel) {
                th.accent()
            } else if dag.has_edge(sel, v) {
                th.edited()
            } else {
                Style::new()
            };
            spans.push(Span::raw(" "));
            spans.push(Span::styled(label, style));
            used += w;
        }
        lines.push(Line::from(spans));
    }
    lines.push(Line::from(""));
    let ch: Vec<&str> = dag
        .children(sel)
        .iter()
        .map(|&c| names[c].as_str())
        .collect();
    lines.push(Line::from(vec![
        Span::styled(
            names[sel].clone(),
            Style::new().add_modifier(Modifier::BOLD),
        ),
        Span::raw(format!(
            " -> {}",
            if ch.is_empty() {
                "-".into()
            } else {
                ch.join(", ")
            }
        )),
    ]));
    lines.push(Line::styled(
        "parents bold, children underlined; d DOT, b BIF",
        th.dim(),
    ));
    f.render_widget(
        Paragraph::new(lines)
            .wrap(ratatui::widgets::Wrap { trim: false })
            .block(Block::default().borders(Borders::ALL).title(" Layers ")),
        right,
    );
}
