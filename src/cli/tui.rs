//! `bnlab tui [SESSION.ron] [--data FILE.csv]`: the terminal workbench.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};

/// Open the terminal workbench on a session.
#[derive(clap::Args, Debug)]
pub struct TuiArgs {
    /// The session file (a new session if it does not exist).
    pub session: Option<PathBuf>,
    /// A data file (CSV) for the session: a new session takes its nodes from the file's
    /// columns; an existing one keeps its nodes when the file has their columns.
    #[arg(long)]
    pub data: Option<PathBuf>,
    /// Open the session's newest autosave (left by a TUI that was killed or hung up with
    /// unsaved changes) instead of the session file; C-s then saves it to the session file.
    #[arg(long)]
    pub recover: bool,
}

/// The bundled default session: `sessions/grasp.ron` in the working directory, else in the
/// crate root.
pub fn default_session() -> PathBuf {
    let local = Path::new("sessions/grasp.ron");
    if local.exists() {
        local.to_path_buf()
    } else {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("sessions/grasp.ron")
    }
}

/// Whether stdin and stdout are both terminals.
pub fn have_terminal() -> bool {
    std::io::stdin().is_terminal() && std::io::stdout().is_terminal()
}

/// Runs the subcommand.
pub fn run(a: &TuiArgs, _json: bool) -> bnlab::Result<()> {
    if !have_terminal() {
        eprintln!("usage: bnlab tui [SESSION.ron] [--data FILE.csv]");
        return Err(bnlab::Error::internal(
            "bnlab tui needs a terminal (stdin and stdout must be a tty)",
        ));
    }
    let path = a.session.clone().unwrap_or_else(default_session);
    if let Some(d) = &a.data {
        if !d.is_file() {
            return Err(bnlab::Error::no_data(format!(
                "--data {}: no such file",
                d.display()
            )));
        }
    }
    bnlab::tui::run(&path, a.data.as_deref(), a.recover)
}
