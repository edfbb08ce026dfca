//! The panes (issue 31 §4): one folder per pane (`<pane>/`: its `Pane` impl, key table,
//! update handlers and drawing), the [`Pane`] trait and its registry [`PANES`], the shared
//! key tables and the generated help ([`keys`]), and the frame: tabs, the focused pane's
//! body and the status line ([`draw`]). Drawing is a pure function of the app. Colours are 256-colour
//! indexed or named (no truecolor), and none at all under `NO_COLOR` (selection and marks
//! then use modifiers and glyphs).

use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::Paragraph;
use ratatui::Frame;

use super::action::{self, Action};
use super::app::{App, Level};
pub use super::ops::common::short_number;
use super::ops::find::NodeList;
use keys::Binding;

pub mod confusion;
pub mod dag;
pub mod edges;
pub mod help;
pub mod keys;
pub mod learn;
pub mod nodes;

/// What a pane's folder gives the rest of the TUI (issue 31 §4): `update` routes the
/// focused pane's actions to [`Pane::update`], `draw` draws its body with [`Pane::draw`],
/// the keymap maps keys from [`Pane::keys`] and the help lists [`Pane::help`]. Each pane
/// implements it in `panes/<pane>/mod.rs`; [`PANES`] lists them.
pub trait Pane: Sync {
    /// Which pane it is (its tab).
    fn id(&self) -> action::Pane;
    /// Its key table.
    fn keys(&self) -> &'static [Binding];
    /// Its section title in the help (`1 Nodes`).
    fn help_title(&self) -> &'static str;
    /// Its sections in the help: its key table, and the tables of its modes.
    fn help(&self) -> Vec<(&'static str, &'static [Binding])> {
        vec![(self.help_title(), self.keys())]
    }
    /// Handles an action of the pane (the focused pane's, after the global ones).
    fn update(&self, app: &mut App, a: &Action);
    /// A key press while the pane is in a mode that takes every key (the Edges pane's
    /// threshold entry): `Some` of its action, if any, instead of the pane's and the global
    /// tables; `None` outside such a mode.
    fn mode_key(&self, _app: &App, _key: keys::Key) -> Option<Option<Action>> {
        None
    }
    /// Esc in the pane (after the prompt and the help): whether it closed something of the
    /// pane's (the Confusion pane's predictions); if not, Esc clears the message.
    fn escape(&self, _app: &mut App) -> bool {
        false
    }
    /// Its node list for `/` and `n` (`find`), if it lists nodes.
    fn node_list(&self) -> Option<&'static NodeList> {
        None
    }
    /// Draws the pane's body (a pure function of the app, but for the caches of its view).
    fn draw(&self, f: &mut Frame, app: &App, area: Rect);
}

/// The registry of panes (issue 31 §4): one line per pane, in tab order, then the panes
/// with a role. A line is `Variant: folder::Unit, ViewState, "tab title", "doc";`: the
/// pane's id (`action::Pane::Variant`), its folder (`panes/folder/`) and the unit struct
/// implementing [`Pane`] there, its view state (`panes/folder/view.rs`, a `Default` type)
/// and its tab title. The roles: the pane a session opens on (`start`), the pane a new
/// data file opens on (`data`) and the help pane (`help`, which `?` toggles and which has
/// no digit key).
///
/// The list is data only: it expands another macro on it (`$then!`). `action` expands the
/// `Pane` id enum from it (its ids, titles and roles: no module is named), `app` the
/// [`App`](super::app::App) with one view-state field per pane (named after the folder), and
/// this module the [`PANES`] table; the global digit keys (`panes::keys::GLOBAL`) follow
/// the tab order. It is exported at the crate root only so that `action`, a leaf, can
/// expand it without importing this module.
#[doc(hidden)]
#[macro_export]
macro_rules! tui_panes {
    ($then:ident) => {
        $then! {
            panes: [
                Nodes: nodes::Nodes, NodesView, "Nodes", "Node list and discretization.";
                Learn: learn::Learn, LearnView, "Learn", "Learning settings and live progress.";
                Edges: edges::Edges, EdgesView, "Edges", "The edge matrix and threshold.";
                Dag: dag::Dag, DagView, "DAG", "The thresholded DAG.";
                Confusion: confusion::Confusion, ConfusionView, "Confusion", "Confusion matrix of the target.";
                Help: help::Help, HelpView, "Help", "Key bindings.";
            ]
            start: Edges,
            data: Nodes,
            help: Help,
        }
    };
}

/// Expands the registry ([`tui_panes!`]) into [`PANES`].
macro_rules! pane_table {
    (panes: [$($id:ident: $folder:ident::$unit:ident, $view:ident, $title:literal, $doc:literal;)*] $($roles:tt)*) => {
        /// The registry's entries, in tab order (generated from `tui_panes!`).
        pub static PANES: [&dyn Pane; action::Pane::ALL.len()] = [$(&$folder::$unit),*];
    };
}
crate::tui_panes!(pane_table);

/// The registry's entry of pane `id`.
pub fn pane(id: action::Pane) -> &'static dyn Pane {
    PANES
        .iter()
        .copied()
        .find(|p| p.id() == id)
        .unwrap_or(PANES[0])
}

/// What `/` says in a pane that lists no nodes: the panes that do, by tab title ("/ finds a
/// node in the Nodes, Edges and DAG panes").
pub fn find_refusal() -> String {
    let titles: Vec<&str> = PANES
        .iter()
        .filter(|p| p.node_list().is_some())
        .map(|p| p.id().title())
        .collect();
    let list = match titles.split_last() {
        None => String::new(),
        Some((last, [])) => format!("the {last} pane"),
        Some((last, rest)) => format!("the {} and {last} panes", rest.join(", ")),
    };
    format!("/ finds a node in {list}")
}

/// Styles, with or without colour.
#[derive(Debug, Clone, Copy)]
pub struct Theme {
    /// Use colours.
    pub color: bool,
}

impl Theme {
    /// Titles and highlights.
    pub fn accent(self) -> Style {
        let s = Style::new().add_modifier(Modifier::BOLD);
        if self.color {
            s.fg(Color::Cyan)
        } else {
            s
        }
    }

    /// The selection / cursor.
    pub fn selected(self) -> Style {
        Style::new().add_modifier(Modifier::REVERSED | Modifier::BOLD)
    }

    /// Errors.
    pub fn error(self) -> Style {
        if self.color {
            Style::new().fg(Color::Red).add_modifier(Modifier::BOLD)
        } else {
            Style::new().add_modifier(Modifier::BOLD)
        }
    }

    /// Secondary text.
    pub fn dim(self) -> Style {
        if self.color {
            Style::new().fg(Color::DarkGray)
        } else {
            Style::new()
        }
    }

    /// Edited-but-unapplied values.
    pub fn edited(self) -> Style {
        if self.color {
            Style::new().fg(Color::Yellow).add_modifier(Modifier::BOLD)
        } else {
            Style::new().add_modifier(Modifier::UNDERLINED)
        }
    }

    /// The background shade of a strength in [0, 1]: the 256-colour grey ramp (232 black ..
    /// 255 white), with a readable foreground. Without colour: no style.
    pub fn shade(self, v: f64) -> Style {
        if !self.color {
            return Style::new();
        }
        let v = if v.is_finite() {
            v.clamp(0.0, 1.0)
        } else {
            0.0
        };
        let idx = 232 + (v * 23.0).round() as u8;
        let fg = if v > 0.55 { 16 } else { 252 };
        Style::new().bg(Color::Indexed(idx)).fg(Color::Indexed(fg))
    }
}

/// Distinct 256-colour indices for states (cycled when there are more states).
pub const STATE_COLORS: [u8; 10] = [39, 208, 40, 199, 226, 51, 141, 196, 118, 250];

impl Theme {
    /// The colour of state `s` in plots (no style without colour).
    pub fn state(self, s: usize) -> Style {
        if self.color {
            Style::new().fg(Color::Indexed(STATE_COLORS[s % STATE_COLORS.len()]))
        } else {
            Style::new()
        }
    }

    /// The colour of state `s` for canvas shapes (`Reset` without colour).
    pub fn state_color(self, s: usize) -> Color {
        if self.color {
            Color::Indexed(STATE_COLORS[s % STATE_COLORS.len()])
        } else {
            Color::Reset
        }
    }
}

/// The theme of the app.
pub fn theme(app: &App) -> Theme {
    Theme { color: app.color }
}

/// Truncates a string to `w` characters.
pub fn fit(s: &str, w: usize) -> String {
    if s.chars().count() <= w {
        s.to_string()
    } else if w == 0 {
        String::new()
    } else {
        let mut t: String = s.chars().take(w - 1).collect();
        t.push('~');
        t
    }
}

/// Draws the whole screen.
pub fn draw(f: &mut Frame, app: &App) {
    let [tabs, body, status] = Layout::vertical([
        Constraint::Length(1),
        Constraint::Min(3),
        Constraint::Length(1),
    ])
    .areas(f.area());
    draw_tabs(f, app, tabs);
    pane(app.pane).draw(f, app, body);
    if let Some(p) = &app.prompt {
        draw_prompt(f, app, p, body);
    }
    draw_status(f, app, status);
}

/// The prompt on the last line of the body: `label: text_`, the end of a long text shown.
fn draw_prompt(f: &mut Frame, app: &App, p: &super::app::Prompt, body: Rect) {
    let th = theme(app);
    let area = Rect::new(
        body.x,
        body.y + body.height.saturating_sub(1),
        body.width,
        1,
    );
    let label = format!(" {}: ", p.kind.label());
    // A refused field: its name, the value and what it takes, before the text.
    let refused = p.refused.as_ref().map_or(String::new(), |r| {
        format!("[{} {}: expected {}] ", r.param, r.value, r.expected)
    });
    // Cells for the text and the cursor; a text longer than that scrolls to keep the cursor
    // in view, a '~' marking a cut start.
    let room = (area.width as usize)
        .saturating_sub(label.chars().count() + refused.chars().count() + 1)
        .max(2);
    let chars: Vec<char> = p.text.chars().collect();
    let cursor = p.cursor.min(chars.len());
    let start = (cursor + 1).saturating_sub(room);
    let end = (start + room).min(chars.len());
    let mut before: String = chars[start..cursor].iter().collect();
    if start > 0 {
        before.replace_range(..before.chars().next().map_or(0, char::len_utf8), "~");
    }
    let under: String = chars.get(cursor).map_or("_".into(), |c| c.to_string());
    let after: String = chars[(cursor + 1).min(end)..end].iter().collect();
    f.render_widget(ratatui::widgets::Clear, area);
    f.render_widget(
        Paragraph::new(Line::from(vec![
            Span::styled(label, th.accent()),
            Span::styled(refused, th.error()),
            Span::raw(before),
            Span::styled(under, Style::new().add_modifier(Modifier::UNDERLINED)),
            Span::raw(after),
        ]))
        .style(Style::new().add_modifier(Modifier::REVERSED)),
        area,
    );
}

fn draw_tabs(f: &mut Frame, app: &App, area: Rect) {
    let th = theme(app);
    let mut spans = Vec::new();
    for (i, p) in action::Pane::ALL.iter().enumerate() {
        let label = format!(" {} {} ", i + 1, p.title());
        let style = if *p == app.pane {
            th.selected()
        } else {
            Style::new()
        };
        spans.push(Span::styled(label, style));
    }
    f.render_widget(Paragraph::new(Line::from(spans)), area);
}

const SPINNER: [char; 4] = ['|', '/', '-', '\\'];

/// `head path tail` in at most `room` characters: the path is cut from the left ('…'), then
/// dropped with the head ("newer autosave (…): restore it? y/n" keeps its point); the tail,
/// with the y/n, is always whole.
pub fn fit_question(head: &str, path: &str, tail: &str, room: usize) -> String {
    let len = |s: &str| s.chars().count();
    if len(head) + len(path) + len(tail) <= room {
        return format!("{head}{path}{tail}");
    }
    let keep = room.saturating_sub(len(head) + len(tail) + 1);
    if !path.is_empty() && keep >= 8 {
        let cut: String = path.chars().skip(len(path) - keep).collect();
        return format!("{head}…{cut}{tail}");
    }
    if path.is_empty() {
        return format!("{head}{tail}");
    }
    let short = format!("newer autosave{}", tail.trim_start_matches(')'));
    if len(&short) <= room {
        short
    } else {
        tail.trim_start_matches(')')
            .trim_start_matches(':')
            .trim()
            .to_string()
    }
}

fn draw_status(f: &mut Frame, app: &App, area: Rect) {
    let th = theme(app);
    let mut spans = vec![Span::styled(
        format!(
            " {}{} ",
            app.session.name,
            if app.dirty { " [+]" } else { "" }
        ),
        th.accent(),
    )];
    // A y/n question always shows whole: the path in it is cut from the left to fit, and
    // the running jobs are left out.
    let question = if app.confirm_quit {
        Some(("unsaved changes: quit anyway? ", String::new(), "y/n"))
    } else {
        app.recover.as_ref().map(|auto| {
            (
                "autosave newer than the session (",
                auto.display().to_string(),
                "): restore it? y/n",
            )
        })
    };
    if let Some((head, path, tail)) = question {
        let used: usize = spans.iter().map(|s| s.content.chars().count()).sum();
        let room = (area.width as usize).saturating_sub(used);
        spans.push(Span::styled(
            fit_question(head, &path, tail, room),
            th.error(),
        ));
        f.render_widget(Paragraph::new(Line::from(spans)), area);
        return;
    }
    for r in &app.running {
        let spin = SPINNER[(app.ticks as usize / 2) % SPINNER.len()];
        let extra = match (&app.learn.progress, r.kind) {
            (Some(p), super::action::JobKind::Learn) if p.total > 0 => {
                format!(" {}/{}", p.done, p.total)
            }
            _ => String::new(),
        };
        spans.push(Span::raw(format!("{spin} {}{extra} | ", r.kind.label())));
    }
    if let Some((level, m)) = &app.message {
        let style = if *level == Level::Error {
            th.error()
        } else {
            Style::new()
        };
        spans.push(Span::styled(m.clone(), style));
    } else {
        spans.push(Span::styled("? help  C-s save  q quit", th.dim()));
    }
    f.render_widget(Paragraph::new(Line::from(spans)), area);
}

/// A horizontal bar of `frac` of `width` cells, with eighth-block resolution.
pub fn bar(frac: f64, width: usize) -> String {
    const PARTS: [char; 8] = [' ', '▏', '▎', '▍', '▌', '▋', '▊', '▉'];
    let frac = if frac.is_finite() {
        frac.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let eighths = (frac * width as f64 * 8.0).round() as usize;
    let mut s: String = "█".repeat(eighths / 8);
    if !eighths.is_multiple_of(8) {
        s.push(PARTS[eighths % 8]);
    }
    s
}

/// First visible index so that `cursor` is visible in a window of `visible` out of `n`.
pub fn window_start(cursor: usize, visible: usize, n: usize) -> usize {
    if visible == 0 || n <= visible {
        return 0;
    }
    // Keep the cursor roughly centred, clamped to the ends.
    let half = visible / 2;
    cursor.saturating_sub(half).min(n - visible)
}
