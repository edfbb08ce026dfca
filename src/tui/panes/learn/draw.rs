//! Learn pane: the learning settings form and live progress of the runs.

use std::time::Instant;

use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::Style;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Borders, Gauge, Paragraph, Sparkline};
use ratatui::Frame;

use crate::ensemble::{Roots, Subsets};

use crate::tui::action::JobKind;
use crate::tui::app::{App, LearnField, LearnProgress};
use crate::tui::panes::{fit, theme};

fn value(app: &App, field: LearnField) -> String {
    let l = app.learning_draft();
    match field {
        LearnField::Algo => l.runs.algo.name().into(),
        LearnField::Score => {
            // On data with Gaussian nodes bic, aic and ll are their conditional Gaussian
            // versions (`ScoreKind::for_data`): say so.
            let gaussian = app
                .ws
                .prepared
                .as_ref()
                .is_some_and(|p| p.prep.data.has_gaussian());
            match l
                .runs
                .score
                .for_gaussian()
                .filter(|k| gaussian && *k != l.runs.score)
            {
                Some(k) => format!("{} ({k})", l.runs.score),
                None => l.runs.score.to_string(),
            }
        }
        LearnField::Roots => match &l.runs.roots {
            Roots::Default => "default".into(),
            Roots::All => "all nodes".into(),
            Roots::List(v) => format!("{} listed", v.len()),
        },
        LearnField::Restarts => l.runs.restarts.to_string(),
        LearnField::Bootstrap => l
            .runs
            .bootstrap
            .map_or("none".into(), |b| format!("{b} resamples")),
        LearnField::Subsets => match &l.runs.subsets {
            Subsets::All => "all nodes".into(),
            Subsets::Cover { size } => format!("cover, size {size}"),
            Subsets::Manual(v) => format!("{} manual", v.len()),
        },
        LearnField::Threads => {
            if app.learn.threads == 0 {
                "all cores".into()
            } else {
                app.learn.threads.to_string()
            }
        }
    }
}

fn duration(s: f64) -> String {
    if !s.is_finite() {
        return "-".into();
    }
    let s = s.round() as u64;
    if s >= 3600 {
        format!("{}h{:02}m", s / 3600, (s / 60) % 60)
    } else if s >= 60 {
        format!("{}m{:02}s", s / 60, s % 60)
    } else {
        format!("{s}s")
    }
}

/// Draws the pane: the settings form on the left, the runs on the right.
pub fn draw(f: &mut Frame, app: &App, area: Rect) {
    let [form, live] =
        Layout::horizontal([Constraint::Length(32), Constraint::Min(30)]).areas(area);
    draw_form(f, app, form);
    draw_runs(f, app, live);
}

/// The settings form: one line per field (the selected one reversed, edited values in the
/// edited style) and what Enter does now.
fn draw_form(f: &mut Frame, app: &App, form: Rect) {
    let th = theme(app);
    let edited = app.learn.draft.is_some();
    let mut lines: Vec<Line> = LearnField::ALL
        .iter()
        .enumerate()
        .map(|(i, fl)| {
            let v = value(app, *fl);
            let vs = if i == app.learn.field {
                th.selected()
            } else if edited && *fl != LearnField::Threads {
                th.edited()
            } else {
                th.accent()
            };
            Line::from(vec![
                Span::raw(format!("{:<10}", fl.label())),
                Span::styled(format!(" {} ", fit(&v, 18)), vs),
            ])
        })
        .collect();
    if crate::session::em::is_em(&app.session) {
        // The session keeps its empty cells: every run is structural EM.
        lines.push(Line::styled("missing: em (structural EM)", th.accent()));
    }
    lines.push(Line::from(""));
    if app.ws.prepared.is_none() {
        lines.push(Line::styled("waiting for the data...", th.dim()));
    } else if app.running(JobKind::Learn).is_some() {
        lines.push(Line::styled("running: x cancels", th.edited()));
    } else {
        lines.push(Line::styled("Enter starts learning", th.dim()));
    }
    lines.push(Line::styled("↑↓ field  ←→ value", th.dim()));
    f.render_widget(
        Paragraph::new(lines).block(Block::default().borders(Borders::ALL).title(" Learning ")),
        form,
    );
}

/// What Enter would start: the runs the shown settings plan over the prepared data, the
/// workers, and an estimated time from the last learning's mean run duration here (`None`
/// before the data is prepared or when the settings do not plan).
pub fn planned_runs(app: &App) -> Option<(usize, usize, Option<f64>)> {
    let prepared = app.ws.prepared.as_ref()?;
    let data = &prepared.prep.data;
    let l = app.learning_draft();
    let spec = crate::ensemble::EnsembleSpec {
        runs: l.runs.for_data(data).ok()?,
        constraints: Default::default(),
        seed: app.session.seed,
    };
    let runs = spec.plan(data.names()).ok()?.runs.len();
    let (workers, _) = crate::ensemble::runner::effective_threads(app.learn.threads, runs);
    let eta = app.learn.progress.as_ref().and_then(|p| {
        (!p.durations.is_empty()).then(|| {
            let mean = p.durations.iter().sum::<f64>() / p.durations.len() as f64;
            (runs as f64 / workers.max(1) as f64).ceil() * mean
        })
    });
    Some((runs, workers, eta))
}

/// The line saying what Enter starts: "Enter learns N runs on all cores: about T (...)"
/// ("N structural-EM runs (at most R searches each)" with `missing: Em`).
fn plan_line(app: &App) -> Option<String> {
    let (runs, workers, eta) = planned_runs(app)?;
    let time = eta.map_or_else(
        || "time unknown until a run finishes".to_string(),
        |t| format!("about {} (last runs' mean)", duration(t)),
    );
    let on = if app.learn.threads == 0 {
        "all cores".to_string()
    } else {
        format!("{workers} workers")
    };
    let what = if crate::session::em::is_em(&app.session) {
        let rounds = app.learning_draft().em.unwrap_or_default().rounds;
        format!("{runs} structural-EM runs (at most {rounds} searches each)")
    } else {
        format!("{runs} runs")
    };
    Some(format!("Enter learns {what} on {on}: {time}."))
}

/// The runs: the stored result's size before any run here, else the live progress.
fn draw_runs(f: &mut Frame, app: &App, live: Rect) {
    let block = Block::default().borders(Borders::ALL).title(" Runs ");
    let inner = block.inner(live);
    f.render_widget(block, live);
    let Some(p) = &app.learn.progress else {
        let r = app.session.results.as_ref();
        let mut text = match r.filter(|r| r.edge_matrix.is_some()) {
            Some(r) => format!(
                "Stored result: {} of {} runs finished. Enter learns again.",
                r.runs.1, r.runs.0
            ),
            None => "No runs yet.".into(),
        };
        if let Some(l) = plan_line(app) {
            text = format!("{} {l}", text.trim_end_matches(" Enter learns again."));
        }
        f.render_widget(
            Paragraph::new(text).wrap(ratatui::widgets::Wrap { trim: true }),
            inner,
        );
        return;
    };
    draw_progress(f, app, p, inner);
}

/// Live progress: a gauge of the finished runs, rate / ETA (or how a cancel ended), the
/// workers' current runs and a sparkline of the finished runs' scores.
fn draw_progress(f: &mut Frame, app: &App, p: &LearnProgress, inner: Rect) {
    let th = theme(app);
    let [gauge, stats, workers, spark] = Layout::vertical([
        Constraint::Length(1),
        Constraint::Length(3),
        Constraint::Min(1),
        Constraint::Length(4),
    ])
    .areas(inner);
    let ended = p.done + p.failed + p.cancelled();
    // The bar shows the finished runs: after a cancel it stays short of full.
    let ratio = if p.total > 0 {
        p.done as f64 / p.total as f64
    } else {
        0.0
    };
    let gstyle = if app.color {
        Style::new().fg(ratatui::style::Color::Cyan)
    } else {
        Style::new()
    };
    f.render_widget(
        Gauge::default()
            .ratio(ratio.clamp(0.0, 1.0))
            .label(format!("{} / {} runs finished", p.done, p.total))
            .gauge_style(gstyle)
            .use_unicode(true),
        gauge,
    );
    let running = app.running(JobKind::Learn).is_some();
    let elapsed = if running {
        Instant::now().duration_since(p.started).as_secs_f64()
    } else {
        f64::NAN
    };
    let rate = p.done as f64 / elapsed;
    let eta = p.eta(Instant::now()).unwrap_or(f64::NAN);
    let state = if running {
        format!(
            "{:.1} runs/s   elapsed {}   ETA {}",
            rate,
            duration(elapsed),
            duration(eta)
        )
    } else if p.cancelled() > 0 || ended < p.total {
        format!(
            "cancelled: {} never started, {} stopped while running; Enter learns again",
            p.never_started, p.stopped
        )
    } else {
        match plan_line(app) {
            Some(l) => format!("finished. {l}"),
            None => "finished".to_string(),
        }
    };
    let st = vec![
        Line::from(state),
        Line::from(format!(
            "best score {}   failed {}",
            p.best().map_or("-".into(), |b| format!("{b:.1}")),
            p.failed,
        )),
        Line::styled(
            p.first_error
                .clone()
                .map_or(String::new(), |e| format!("error: {e}")),
            th.error(),
        ),
    ];
    f.render_widget(Paragraph::new(st), stats);
    draw_workers(f, app, p, workers);
    draw_scores(f, p, gstyle, spark);
}

/// One line per worker: its run, iteration and score, or idle.
fn draw_workers(f: &mut Frame, app: &App, p: &LearnProgress, workers: Rect) {
    let th = theme(app);
    let wl: Vec<Line> = p
        .workers
        .iter()
        .enumerate()
        .map(|(i, w)| match w {
            Some(w) => Line::from(format!(
                "worker {i}: run {:>4}  iter {:>4}  score {}",
                w.run,
                w.iteration,
                w.score.map_or("-".into(), |s| format!("{s:.1}"))
            )),
            None => Line::styled(format!("worker {i}: idle"), th.dim()),
        })
        .collect();
    f.render_widget(Paragraph::new(wl), workers);
}

/// The scores of the last finished runs that fit, scaled between their min and max.
fn draw_scores(f: &mut Frame, p: &LearnProgress, gstyle: Style, spark: Rect) {
    let (lo, hi) = p
        .scores
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &s| {
            (a.min(s), b.max(s))
        });
    let w = spark.width as usize;
    let data: Vec<u64> = p.scores[p.scores.len().saturating_sub(w)..]
        .iter()
        .map(|&s| {
            if hi > lo {
                10 + ((s - lo) / (hi - lo) * 90.0) as u64
            } else {
                50
            }
        })
        .collect();
    f.render_widget(
        Sparkline::default()
            .data(&data)
            .max(100)
            .style(gstyle)
            .block(Block::default().title("scores of finished runs")),
        spark,
    );
}
