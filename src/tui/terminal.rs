//! The terminal guard: raw mode + alternate screen while the TUI runs, restored on drop
//! (normal quit and `?` errors) and by a panic hook; SIGHUP / SIGTERM / SIGINT / SIGQUIT set
//! a flag the event loop polls (it autosaves and exits).

use std::io::{stdout, Stdout};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use crossterm::cursor::Show;
use crossterm::event::{DisableMouseCapture, EnableMouseCapture};
use crossterm::execute;
use crossterm::terminal::{
    disable_raw_mode, enable_raw_mode, EnterAlternateScreen, LeaveAlternateScreen,
};
use ratatui::backend::CrosstermBackend;
use ratatui::Terminal;

/// Restores the terminal (idempotent; errors are ignored: there is nothing better to do).
pub fn restore() {
    let _ = disable_raw_mode();
    let _ = execute!(stdout(), DisableMouseCapture, LeaveAlternateScreen, Show);
}

/// Owns the terminal while the TUI runs.
pub struct TerminalGuard {
    /// The ratatui terminal.
    pub terminal: Terminal<CrosstermBackend<Stdout>>,
    /// Set by SIGHUP / SIGTERM / SIGINT / SIGQUIT.
    pub signalled: Arc<AtomicBool>,
}

impl TerminalGuard {
    /// Enters raw mode and the alternate screen, installs the panic hook and the signal flags.
    pub fn new() -> std::io::Result<TerminalGuard> {
        let signalled = Arc::new(AtomicBool::new(false));
        use signal_hook::consts::{SIGHUP, SIGINT, SIGQUIT, SIGTERM};
        // In raw mode Ctrl-C and Ctrl-\ are keys; these come from `kill` or a hang-up.
        for sig in [SIGHUP, SIGTERM, SIGINT, SIGQUIT] {
            signal_hook::flag::register(sig, signalled.clone())?;
        }
        let previous = std::panic::take_hook();
        let tui_thread = std::thread::current().id();
        std::panic::set_hook(Box::new(move |info| {
            // A panic on the TUI's own thread ends it: restore the terminal, then report.
            // A worker's panic is caught by its job, which reports it in the status line;
            // restoring (or printing over the screen) there would break the running TUI.
            if std::thread::current().id() == tui_thread {
                restore();
                previous(info);
            }
        }));
        enable_raw_mode()?;
        if let Err(e) = execute!(stdout(), EnterAlternateScreen, EnableMouseCapture) {
            restore();
            return Err(e);
        }
        let terminal = match Terminal::new(CrosstermBackend::new(stdout())) {
            Ok(t) => t,
            Err(e) => {
                restore();
                return Err(e);
            }
        };
        Ok(TerminalGuard {
            terminal,
            signalled,
        })
    }
}

impl Drop for TerminalGuard {
    fn drop(&mut self) {
        restore();
    }
}
