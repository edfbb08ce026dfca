//! Nodes pane: the node list (kind, dims, reduction, method, states, soft factor), the
//! discretizer editor of the selected node and its per-state counts as bars.

use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::Style;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Borders, Paragraph};
use ratatui::Frame;

use bnlab::prep::spec::{Components, Discretize, NodeKind, NodeSpec, Reduce};

use super::super::app::App;
use super::super::update::node_draft;
use super::{bar, fit, theme};

/// The discretizer in a few characters.
pub fn method(spec: &NodeSpec) -> String {
    match &spec.kind {
        NodeKind::Discrete => "labels".into(),
        NodeKind::Continuous { discretize, .. } => {
            let grid = |b: &[usize]| b.iter().map(usize::to_string).collect::<Vec<_>>().join("x");
            match discretize {
                Discretize::EqualWidth { bins } => format!("eq-width {}", grid(bins)),
                Discretize::EqualFrequency { bins } => format!("eq-freq {}", grid(bins)),
                Discretize::Manual { boundaries } => format!("manual {}d", boundaries.len()),
                Discretize::Gmm {
                    components: Components::Fixed(k),
                } => format!("gmm k={k}"),
                Discretize::Gmm {
                    components: Components::Auto { max },
                } => format!("gmm k<={max} bic"),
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
        _ => "hard".into(),
    }
}

/// Draws the pane.
pub fn draw(f: &mut Frame, app: &App, area: Rect) {
    let th = theme(app);
    let n = app.session.nodes.len();
    let list_h = (n as u16 + 3).min(area.height / 2).max(4);
    let [top, bottom] =
        Layout::vertical([Constraint::Length(list_h), Constraint::Min(4)]).areas(area);
    let results = app.session.results.as_ref();

    // Node table.
    let h = top.height.saturating_sub(3) as usize;
    let sel = app.nodes.selected.min(n.saturating_sub(1));
    let start = super::edges::window_start(sel, h, n);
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
        } else {
            "cont"
        };
        let text = format!(
            "{:<14}{:<5}{:>4}  {:<9}{:<16}{:>6}  {:<5}",
            fit(&spec.name, 13),
            kind,
            nr.map_or("?".into(), |r| r.dims.to_string()),
            fit(&reduction(spec), 8),
            fit(&method(spec), 15),
            nr.map_or("?".into(), |r| r.states.len().to_string()),
            soft(spec)
        );
        let style = if i == sel {
            th.selected()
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
    if n == 0 {
        return;
    }

    // Editor and counts.
    let [edit, counts] =
        Layout::horizontal([Constraint::Length(34), Constraint::Min(20)]).areas(bottom);
    let spec = node_draft(app).expect("a node is selected");
    let edited = app.nodes.draft.is_some();
    let vstyle = if edited { th.edited() } else { th.accent() };
    let mut el = vec![
        Line::from(vec![
            Span::raw("node    "),
            Span::styled(spec.name.clone(), th.accent()),
        ]),
        Line::from(vec![
            Span::raw("method  "),
            Span::styled(method(&spec), vstyle),
        ]),
        Line::from(vec![
            Span::raw("reduce  "),
            Span::styled(reduction(&spec), vstyle),
        ]),
        Line::from(vec![
            Span::raw("soft    "),
            Span::styled(soft(&spec), vstyle),
        ]),
    ];
    if edited {
        el.push(Line::styled(
            "edited: Enter applies, Bksp drops",
            th.edited(),
        ));
    } else if spec.kind == NodeKind::Discrete {
        el.push(Line::styled("discrete: states are its labels", th.dim()));
    } else {
        el.push(Line::styled("m method  +/- bins  p pca", th.dim()));
        el.push(Line::styled("</> variance  s soft  [/] factor", th.dim()));
    }
    f.render_widget(
        Paragraph::new(el).block(
            Block::default()
                .borders(Borders::ALL)
                .title(" Discretizer "),
        ),
        edit,
    );

    let nr = results.and_then(|r| r.nodes.iter().find(|x| x.name == spec.name));
    let mut cl = Vec::new();
    match nr {
        None => cl.push(Line::styled("not prepared yet", th.dim())),
        Some(r) => {
            let max = r.counts.iter().copied().max().unwrap_or(0).max(1);
            let total: usize = r.counts.iter().sum();
            let bw = counts.width.saturating_sub(2 + 12 + 12) as usize;
            let h = counts.height.saturating_sub(2) as usize;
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
                .title(" Training rows per state "),
        ),
        counts,
    );
}
