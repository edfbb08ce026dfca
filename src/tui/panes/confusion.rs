//! Confusion pane: the evaluation settings (target, split, seed), then truth rows ×
//! predicted columns, counts or mean posteriors, shaded; the accuracy of the naive Bayes and
//! TAN baselines on the same split below.

use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Borders, Paragraph};
use ratatui::Frame;

use super::super::app::{App, EvalField};
use super::{fit, theme};

/// Draws the evaluation settings: two fields per line, the selected one reversed, edited
/// values in the edited style.
pub fn draw_settings(f: &mut Frame, app: &App, area: Rect) {
    let th = theme(app);
    let e = app.eval_settings();
    let edited = app.confusion.draft.is_some();
    let target = e
        .target
        .clone()
        .or_else(|| e.split.as_ref().map(|s| s.target.clone()))
        .unwrap_or_else(|| "-".into());
    let value = |f: EvalField| match f {
        EvalField::Target => target.clone(),
        EvalField::SplitBy => e.split.as_ref().map_or("none".into(), |s| s.target.clone()),
        EvalField::TestRows => e
            .split
            .as_ref()
            .map_or("-".into(), |s| s.test_per_state.to_string()),
        EvalField::Seed => e.seed.to_string(),
    };
    let applied = super::super::app::EvalSettings {
        target: app.session.model.as_ref().and_then(|m| m.target.clone()),
        split: app.session.split.clone(),
        seed: app.session.seed,
    };
    let changed = |f: EvalField| match f {
        EvalField::Target => e.target != applied.target,
        EvalField::SplitBy => {
            e.split.as_ref().map(|s| &s.target) != applied.split.as_ref().map(|s| &s.target)
        }
        EvalField::TestRows => {
            e.split.as_ref().map(|s| s.test_per_state)
                != applied.split.as_ref().map(|s| s.test_per_state)
        }
        EvalField::Seed => e.seed != applied.seed,
    };
    let cell = (area.width.saturating_sub(2) / 2) as usize;
    let mut lines = Vec::new();
    for pair in EvalField::ALL.chunks(2) {
        let mut spans = Vec::new();
        for &fld in pair {
            let i = EvalField::ALL.iter().position(|x| *x == fld).unwrap_or(0);
            let label = format!("{:<11}", fld.label());
            let v = fit(&value(fld), cell.saturating_sub(13));
            let mut vs = if changed(fld) {
                th.edited()
            } else {
                th.accent()
            };
            if i == app.confusion.field && app.pane == super::super::app::Pane::Confusion {
                vs = th.selected();
            }
            spans.push(Span::raw(label));
            spans.push(Span::styled(v.clone(), vs));
            spans.push(Span::raw(
                " ".repeat(cell.saturating_sub(11 + v.chars().count())),
            ));
        }
        lines.push(Line::from(spans));
    }
    let title = if edited {
        " Evaluation settings (edited: e applies, Bksp drops) "
    } else {
        " Evaluation settings (arrows change, t types) "
    };
    f.render_widget(
        Paragraph::new(lines).block(
            Block::default()
                .borders(Borders::ALL)
                .title(fit(title, area.width.saturating_sub(2) as usize))
                .title_style(if edited { th.edited() } else { Style::new() }),
        ),
        area,
    );
}

/// Draws the pane.
pub fn draw(f: &mut Frame, app: &App, area: Rect) {
    let [settings, area] =
        Layout::vertical([Constraint::Length(4), Constraint::Min(3)]).areas(area);
    draw_settings(f, app, settings);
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
            // Classifier baselines on the same split, to compare with.
            if let Some(r) = r.filter(|r| !r.baselines.is_empty()) {
                let mut spans = vec![Span::raw("same split: ")];
                for (i, b) in r.baselines.iter().enumerate() {
                    if i > 0 {
                        spans.push(Span::raw(", "));
                    }
                    spans.push(Span::raw(format!("{} ", b.algo)));
                    spans.push(Span::styled(
                        format!("{:.1}%", 100.0 * b.confusion.accuracy()),
                        th.accent(),
                    ));
                    spans.push(Span::raw(format!(" ({} arcs)", b.arcs)));
                }
                lines.push(Line::from(spans));
            }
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
