//! Help pane: generated from the keymap tables, the current pane's section first.

use ratatui::layout::Rect;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Borders, Paragraph};
use ratatui::Frame;

use crate::tui::app::App;
use crate::tui::panes::keys::help_lines;
use crate::tui::panes::{fit, theme};

/// Width of one help column.
pub const COL_W: usize = 39;

/// Lines per column: the lines are split into fixed columns (an entry never moves from one
/// column to another while scrolling); all columns scroll together by rows.
pub fn per_column(total: usize, area: Rect) -> usize {
    let cols = (area.width.saturating_sub(2) as usize / COL_W).max(1);
    total.div_ceil(cols)
}

/// The first row shown for a scroll position: clamped so the last page is full.
pub fn first_line(total: usize, scroll: usize, area: Rect) -> usize {
    let h = area.height.saturating_sub(2) as usize;
    scroll.min(per_column(total, area).saturating_sub(h))
}

/// Draws the pane: the lines, from the scroll position, flow into as many columns as fit;
/// the title says which lines are shown and how to scroll.
pub fn draw(f: &mut Frame, app: &App, area: Rect) {
    let th = theme(app);
    let lines = help_lines(app.before_help.title());
    let first = first_line(lines.len(), app.help.scroll, area);
    app.help
        .max_scroll
        .set(Some(first_line(lines.len(), usize::MAX, area)));
    let inner_h = area.height.saturating_sub(2) as usize;
    app.help.page.set(Some(inner_h.max(1)));
    let cols = (area.width.saturating_sub(2) as usize / COL_W).max(1);
    let per = per_column(lines.len(), area);
    let last = (first + inner_h).min(per);
    let title = if first == 0 && last == per {
        " Keys (Esc or ? closes) ".to_string()
    } else {
        format!(
            " Keys: rows {}-{} of {} (j/k PgDn/PgUp scroll; Esc closes) ",
            first + 1,
            last,
            per
        )
    };
    let block = Block::default()
        .borders(Borders::ALL)
        .title(fit(&title, area.width.saturating_sub(2) as usize));
    let inner = block.inner(area);
    f.render_widget(block, area);
    let h = inner.height as usize;
    if h == 0 {
        return;
    }
    let col_w = COL_W;
    for c in 0..cols {
        let chunk: Vec<Line> = lines
            .iter()
            .skip(c * per + first)
            .take(h.min(per.saturating_sub(first)))
            .map(|(head, s)| {
                let s = fit(s, col_w - 1);
                if *head {
                    Line::from(Span::styled(s, th.accent()))
                } else {
                    Line::from(s)
                }
            })
            .collect();
        let x = inner.x + (c * col_w) as u16;
        let w = (col_w as u16).min(inner.x + inner.width - x);
        f.render_widget(
            Paragraph::new(chunk),
            Rect::new(x, inner.y, w, inner.height),
        );
    }
}
