//! Confusion pane: truth rows × predicted columns, counts or mean posteriors, shaded.

use ratatui::layout::Rect;
use ratatui::style::Modifier;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Borders, Paragraph};
use ratatui::Frame;

use super::super::app::App;
use super::{fit, theme};

/// Draws the pane.
pub fn draw(f: &mut Frame, app: &App, area: Rect) {
    let th = theme(app);
    let r = app.session.results.as_ref();
    let mut lines: Vec<Line> = Vec::new();
    match r.and_then(|r| r.confusion.as_ref()) {
        None => {
            lines.push(Line::from("No confusion matrix yet."));
            lines.push(Line::from(
                "Press e to fit the parameters and evaluate the target on the test rows.",
            ));
            if app.session.split.is_none() {
                lines.push(Line::styled(
                    "(the session has no test split: fitting only)",
                    th.dim(),
                ));
            }
        }
        Some(c) => {
            let k = c.states.len();
            let cw = ((area.width as usize).saturating_sub(24) / (k + 1)).clamp(6, 9);
            lines.push(Line::from(vec![
                Span::styled(format!("target {}", c.target), th.accent()),
                Span::raw(format!(
                    "   {} test rows   {}",
                    c.rows(),
                    if app.confusion.posterior {
                        "mean posterior (m: counts)"
                    } else {
                        "counts (m: mean posterior)"
                    }
                )),
            ]));
            let mut head = vec![Span::raw(format!("{:<12}", "truth\\pred"))];
            for s in &c.states {
                head.push(Span::styled(
                    format!("{:>w$}", fit(s, cw - 1), w = cw),
                    th.accent(),
                ));
            }
            head.push(Span::styled(format!("{:>8}", "acc"), th.accent()));
            lines.push(Line::from(head));
            let per = c.per_state();
            for i in 0..k {
                let total: u64 = c.counts[i].iter().sum();
                let mut row = vec![Span::styled(
                    format!("{:<12}", fit(&c.states[i], 11)),
                    th.accent(),
                )];
                for j in 0..k {
                    let share = if app.confusion.posterior {
                        c.mean_posterior[i][j]
                    } else if total > 0 {
                        c.counts[i][j] as f64 / total as f64
                    } else {
                        0.0
                    };
                    let text = if app.confusion.posterior {
                        format!("{:.2}", c.mean_posterior[i][j])
                    } else {
                        c.counts[i][j].to_string()
                    };
                    let mut st = th.shade(share);
                    if i == j {
                        st = st.add_modifier(Modifier::BOLD);
                    }
                    row.push(Span::styled(format!("{text:>w$}", w = cw), st));
                }
                row.push(Span::raw(format!(
                    "{:>8}",
                    per[i].map_or("-".into(), |a| format!("{:.1}%", 100.0 * a))
                )));
                lines.push(Line::from(row));
            }
            lines.push(Line::from(""));
            lines.push(Line::from(vec![
                Span::raw("overall accuracy "),
                Span::styled(format!("{:.1}%", 100.0 * c.accuracy()), th.accent()),
            ]));
        }
    }
    if let Some(p) = r.and_then(|r| r.parameters.as_ref()) {
        lines.push(Line::from(format!(
            "fitted: {} free parameters, {} unseen parent configurations, LL {:.1}",
            p.free_parameters, p.unseen_configurations, p.log_likelihood
        )));
    }
    let title = format!(
        " Confusion{} ",
        bnlab::session::compute::target(&app.session).map_or(String::new(), |t| format!(": {t}"))
    );
    f.render_widget(
        Paragraph::new(lines).block(Block::default().borders(Borders::ALL).title(title)),
        area,
    );
}
