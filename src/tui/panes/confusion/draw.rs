//! Confusion pane: the evaluation settings (target, split, seed), then truth rows ×
//! predicted columns, counts or mean posteriors, shaded; the accuracy of the naive Bayes and
//! TAN baselines on the same split below. After `p`, the predictions of a CSV of new rows
//! take the pane's place: their confusion matrix (when the file has the target) and a
//! scrollable per-row table of posteriors.

use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Borders, Paragraph};
use ratatui::Frame;

use crate::infer::confusion::ConfusionMatrix;
use crate::session::model::{fold_mean_sd, Confusion, CrossValidation, FoldStructure, SplitMethod};
use crate::tui::app::{App, EvalField, PredictionView};
use crate::tui::panes::{fit, theme, Theme};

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
        EvalField::Method => e
            .split
            .as_ref()
            .map_or("-".into(), |s| method_label(&s.method).into()),
        EvalField::TestRows => e
            .split
            .as_ref()
            .map_or("-".into(), |s| size_label(&s.method)),
        EvalField::Structure => match e.split.as_ref().filter(|s| s.folds().is_some()) {
            None => "-".into(),
            Some(s) => match s.structure {
                FoldStructure::Relearn => "relearn".into(),
                FoldStructure::Fixed => "fixed DAG".into(),
            },
        },
        EvalField::Seed => e.seed.to_string(),
    };
    let applied = crate::tui::app::EvalSettings {
        target: app.session.model.as_ref().and_then(|m| m.target.clone()),
        split: app.session.split.clone(),
        seed: app.session.seed,
    };
    let (new, old) = (e.split.as_ref(), applied.split.as_ref());
    let changed = |f: EvalField| match f {
        EvalField::Target => e.target != applied.target,
        EvalField::SplitBy => new.map(|s| &s.target) != old.map(|s| &s.target),
        EvalField::Method => {
            new.map(|s| method_label(&s.method)) != old.map(|s| method_label(&s.method))
        }
        EvalField::TestRows => new.map(|s| &s.method) != old.map(|s| &s.method),
        EvalField::Structure => new.map(|s| s.structure) != old.map(|s| s.structure),
        EvalField::Seed => e.seed != applied.seed,
    };
    let cell = (area.width.saturating_sub(2) / 2) as usize;
    let mut lines = Vec::new();
    // Two columns read top to bottom, in form order, so Up/Down go to the field above or
    // below (Target above Split by, Test rows above Seed).
    let rows = EvalField::ALL.len().div_ceil(2);
    for r in 0..rows {
        let mut spans = Vec::new();
        for fld in [EvalField::ALL.get(r), EvalField::ALL.get(r + rows)]
            .into_iter()
            .flatten()
            .copied()
        {
            let i = EvalField::ALL.iter().position(|x| *x == fld).unwrap_or(0);
            let label = format!("{:<11}", fld.label());
            let v = fit(&value(fld), cell.saturating_sub(13));
            let mut vs = if changed(fld) {
                th.edited()
            } else {
                th.accent()
            };
            if i == app.confusion.field && app.pane == crate::tui::action::Pane::Confusion {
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

/// Draws the predictions of new rows: a summary line, the confusion matrix when the file has
/// the target, then the per-row table from the scroll position (as many state columns as
/// fit; the saved CSV has them all).
fn draw_prediction(f: &mut Frame, app: &App, v: &PredictionView, area: Rect) {
    let th = theme(app);
    let p = &v.prediction;
    let width = area.width.saturating_sub(2) as usize;
    let mut lines: Vec<Line> = Vec::new();
    let mut head = format!(
        "{} rows, {} with missing evidence",
        p.posteriors.len(),
        p.rows_with_gaps
    );
    if let Some(c) = &p.confusion {
        head.push_str(&format!(
            "; accuracy {:.1}% on {} rows",
            100.0 * c.accuracy(),
            c.rows()
        ));
    }
    lines.push(Line::from(fit(&head, width)));
    let saved = v.saved.as_ref().map_or("w saves".to_string(), |s| {
        let name = s.file_name().map_or(s.display().to_string(), |n| {
            n.to_string_lossy().into_owned()
        });
        format!("saved as {name} (w again)")
    });
    lines.push(Line::styled(
        fit(&format!("{saved}, Esc back, p predicts another"), width),
        th.dim(),
    ));
    for w in p.warnings.iter().take(2) {
        lines.push(Line::styled(
            fit(&format!("warning: {w}"), width),
            th.edited(),
        ));
    }
    if let Some(c) = &p.confusion {
        prediction_matrix(th, c, p.states.len(), width, &mut lines);
    }
    let (first, room) = prediction_rows(th, v, area, &mut lines);
    let file = v
        .source
        .file_name()
        .map_or(v.source.display().to_string(), |n| {
            n.to_string_lossy().into_owned()
        });
    let title = format!(
        " Predictions of {} for {} (rows {}-{} of {}) ",
        p.target,
        file,
        first + 1,
        (first + room).min(p.posteriors.len()),
        p.posteriors.len()
    );
    f.render_widget(
        Paragraph::new(lines).block(
            Block::default()
                .borders(Borders::ALL)
                .title(fit(&title, width)),
        ),
        area,
    );
}

/// The confusion matrix of the predicted rows that have the target (counts, shaded by row
/// share, the diagonal bold).
fn prediction_matrix(
    th: Theme,
    c: &ConfusionMatrix,
    k: usize,
    width: usize,
    lines: &mut Vec<Line<'_>>,
) {
    let cw = (width.saturating_sub(12) / k.max(1)).clamp(4, 8);
    let mut row = vec![Span::raw(format!("{:<12}", "truth\\pred"))];
    for s in &c.states {
        row.push(Span::styled(
            format!("{:>w$}", fit(s, cw - 1), w = cw),
            th.accent(),
        ));
    }
    lines.push(Line::from(row));
    for (i, counts) in c.counts.iter().enumerate() {
        let total: u64 = counts.iter().sum();
        let mut row = vec![Span::styled(
            format!("{:<12}", fit(&c.states[i], 11)),
            th.accent(),
        )];
        for (j, n) in counts.iter().enumerate() {
            let share = if total > 0 {
                *n as f64 / total as f64
            } else {
                0.0
            };
            let mut st = th.shade(share);
            if i == j {
                st = st.add_modifier(Modifier::BOLD);
            }
            row.push(Span::styled(format!("{n:>cw$}"), st));
        }
        lines.push(Line::from(row));
    }
}

/// The per-row table from the scroll position: line, the P(state) columns that fit,
/// predicted, truth (a wrong prediction in the edited style). Returns the first row shown
/// and the rows there was room for.
fn prediction_rows(
    th: Theme,
    v: &PredictionView,
    area: Rect,
    lines: &mut Vec<Line<'_>>,
) -> (usize, usize) {
    let p = &v.prediction;
    let width = area.width.saturating_sub(2) as usize;
    let k = p.states.len();
    let name_w = p
        .states
        .iter()
        .map(|s| s.chars().count())
        .max()
        .unwrap_or(4)
        .clamp(5, 10);
    let fixed = 7 + (name_w + 1) * if p.truth.is_some() { 2 } else { 1 } + 2;
    let shown = (width.saturating_sub(fixed) / 7).min(k);
    let mut head = vec![Span::styled(format!("{:>6}", "line"), th.accent())];
    for s in &p.states[..shown] {
        head.push(Span::styled(format!(" {:>6}", fit(s, 6)), th.accent()));
    }
    head.push(Span::styled(
        format!(" {:<name_w$}", fit("pred", name_w)),
        th.accent(),
    ));
    if p.truth.is_some() {
        head.push(Span::styled(
            format!(" {:<name_w$}", fit("truth", name_w)),
            th.accent(),
        ));
    }
    if shown < k {
        head.push(Span::styled(format!(" +{}", k - shown), th.dim()));
    }
    lines.push(Line::from(head));
    let room = (area.height as usize).saturating_sub(2 + lines.len());
    let first = v.scroll.min(p.posteriors.len().saturating_sub(1));
    for r in first..(first + room).min(p.posteriors.len()) {
        let mut row = vec![Span::raw(format!("{:>6}", p.lines[r]))];
        for (s, x) in p.posteriors[r][..shown].iter().enumerate() {
            let mut st = th.shade(*x);
            if s == p.predicted[r] {
                st = st.add_modifier(Modifier::BOLD);
            }
            row.push(Span::raw(" "));
            row.push(Span::styled(format!("{x:>6.3}"), st));
        }
        row.push(Span::raw(format!(
            " {:<name_w$}",
            fit(&p.states[p.predicted[r]], name_w)
        )));
        if let Some(t) = &p.truth {
            let truth = t[r].map_or("-".to_string(), |t| p.states[t].clone());
            let style = match p.correct(r) {
                Some(false) => th.edited(),
                _ => Style::new(),
            };
            row.push(Span::styled(
                format!(" {:<name_w$}", fit(&truth, name_w)),
                style,
            ));
        }
        lines.push(Line::from(row));
    }
    (first, room)
}

/// Draws the pane.
pub fn draw(f: &mut Frame, app: &App, area: Rect) {
    if let Some(v) = &app.confusion.prediction {
        return draw_prediction(f, app, v, area);
    }
    let [settings, area] =
        Layout::vertical([Constraint::Length(5), Constraint::Min(3)]).areas(area);
    draw_settings(f, app, settings);
    let th = theme(app);
    let r = app.session.results.as_ref();
    let mut lines: Vec<Line> = Vec::new();
    match r.and_then(|r| r.confusion.as_ref()) {
        None => {
            let stale_fit = app.session.model.is_some()
                && r.is_some_and(|r| !r.holds(crate::session::model::Stage::Fit));
            if stale_fit {
                lines.push(Line::from(
                    "The DAG changed since the last fit: the confusion matrix was dropped.",
                ));
            } else {
                lines.push(Line::from("No confusion matrix yet."));
            }
            if app.ws.dag.is_none() {
                lines.push(Line::from(
                    "No DAG to fit yet: learn in pane 2 (Enter) first.",
                ));
                lines.push(Line::from(
                    "Then e fits the parameters and evaluates the target on the test rows.",
                ));
            } else {
                match app
                    .session
                    .split
                    .as_ref()
                    .and_then(|s| s.folds().map(|k| (k, s)))
                {
                    Some((k, s)) => lines.push(Line::from(format!(
                        "Press e to fit and cross-validate over {k} folds ({}).",
                        match s.structure {
                            FoldStructure::Relearn => "each learns its structure",
                            FoldStructure::Fixed => "the session's DAG in each",
                        }
                    ))),
                    None => lines.push(Line::from(
                        "Press e to fit the parameters and evaluate the target on the test rows.",
                    )),
                }
            }
            if app.session.split.is_none() {
                lines.push(Line::styled(
                    "(the session has no test split: fitting only)",
                    th.dim(),
                ));
            }
        }
        Some(c) => evaluation_lines(app, c, area.width as usize, &mut lines),
    }
    if let Some(p) = r.and_then(|r| r.parameters.as_ref()) {
        lines.push(Line::from(format!(
            "fitted: {} free parameters, {} unseen parent configurations, LL {:.1}",
            p.free_parameters, p.unseen_configurations, p.log_likelihood
        )));
    }
    if r.is_some_and(|r| r.edge_matrix.is_some()) {
        lines.push(Line::styled(
            "p predicts a CSV of new rows with this model",
            th.dim(),
        ));
    }
    let title = format!(
        " Confusion{} ",
        crate::session::compute::target(&app.session).map_or(String::new(), |t| format!(": {t}"))
    );
    f.render_widget(
        Paragraph::new(lines).block(Block::default().borders(Borders::ALL).title(title)),
        area,
    );
}

/// The evaluation: the confusion matrix (counts or mean posteriors, shaded, the diagonal
/// bold) with per-state accuracy, the overall accuracy and the baselines on the same split.
fn evaluation_lines(app: &App, c: &Confusion, width: usize, lines: &mut Vec<Line<'_>>) {
    let th = theme(app);
    let r = app.session.results.as_ref();
    let k = c.states.len();
    let cw = (width.saturating_sub(24) / (k + 1)).clamp(6, 9);
    let cv = r.and_then(|r| r.cv.as_ref());
    lines.push(Line::from(vec![
        Span::styled(format!("target {}", c.target), th.accent()),
        Span::raw(format!(
            "   {} test rows{}   {}",
            c.rows(),
            cv.map_or(String::new(), |cv| format!(
                ", {} folds pooled",
                cv.folds.len()
            )),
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
    let mut overall = vec![
        Span::raw("overall accuracy "),
        Span::styled(format!("{:.1}%", 100.0 * c.accuracy()), th.accent()),
    ];
    if let Some(cv) = cv {
        overall.push(Span::styled(
            fit(&cv_note(app, cv), width.saturating_sub(25)),
            th.dim(),
        ));
    }
    lines.push(Line::from(overall));
    if let Some(cv) = cv {
        return cv_lines(app, cv, width, lines);
    }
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

/// A split method's name in the settings.
fn method_label(m: &SplitMethod) -> &'static str {
    match m {
        SplitMethod::PerState(_) => "per state",
        SplitMethod::Fraction(_) => "share",
        SplitMethod::KFold(_) => "k-fold",
        SplitMethod::TestFile(_) => "test file",
    }
}

/// A split method's size in the settings: rows per state, the share, the folds or the file.
fn size_label(m: &SplitMethod) -> String {
    match m {
        SplitMethod::TestFile(p) if p.is_empty() => "(t types it)".into(),
        SplitMethod::TestFile(p) => std::path::Path::new(p)
            .file_name()
            .map_or(p.clone(), |n| n.to_string_lossy().into_owned()),
        SplitMethod::PerState(n) => format!("{n} per state"),
        SplitMethod::KFold(k) => format!("{k} folds"),
        m => m.to_string(),
    }
}

/// After the pooled accuracy: how the folds got their structure, and its arcs.
fn cv_note(app: &App, cv: &CrossValidation) -> String {
    let relearned = app
        .session
        .split
        .as_ref()
        .is_none_or(|s| s.structure == FoldStructure::Relearn);
    let arcs: Vec<usize> = cv.folds.iter().map(|f| f.arcs).collect();
    let (lo, hi) = (
        arcs.iter().min().copied().unwrap_or(0),
        arcs.iter().max().copied().unwrap_or(0),
    );
    let arcs = if lo == hi {
        format!("{lo} arcs")
    } else {
        format!("{lo}-{hi} arcs")
    };
    if relearned {
        format!(" pooled; structure relearned per fold ({arcs})")
    } else {
        format!(" pooled; the session's DAG in every fold ({arcs})")
    }
}

/// A cross-validation's lines under the pooled matrix: each fold's accuracy (as many as fit,
/// on up to two lines), then the mean ± standard deviation over the folds of the network and
/// of the baselines on the same folds.
fn cv_lines(app: &App, cv: &CrossValidation, width: usize, lines: &mut Vec<Line<'_>>) {
    let th = theme(app);
    let head = "per fold:".to_string();
    let mut line = vec![Span::raw(head.clone())];
    let mut used = head.chars().count();
    let mut rows = 1;
    for (i, f) in cv.folds.iter().enumerate() {
        let cell = format!(" {:.1}", 100.0 * f.accuracy());
        if used + cell.len() > width.saturating_sub(2) {
            if rows == 2 {
                line.push(Span::styled(format!(" +{}", cv.folds.len() - i), th.dim()));
                break;
            }
            lines.push(Line::from(std::mem::take(&mut line)));
            line.push(Span::raw("   "));
            used = 3;
            rows += 1;
        }
        used += cell.len();
        line.push(Span::raw(cell));
    }
    lines.push(Line::from(line));
    let (mean, sd) = fold_mean_sd(&cv.folds);
    let mut spans = vec![
        Span::raw("mean ± sd: network "),
        Span::styled(
            format!("{:.1}% ± {:.1}", 100.0 * mean, 100.0 * sd),
            th.accent(),
        ),
    ];
    for b in &cv.baselines {
        let (m, s) = fold_mean_sd(&b.folds);
        spans.push(Span::raw(format!(", {} ", b.algo)));
        spans.push(Span::styled(
            format!("{:.1}% ± {:.1}", 100.0 * m, 100.0 * s),
            th.accent(),
        ));
    }
    lines.push(Line::from(spans));
}
