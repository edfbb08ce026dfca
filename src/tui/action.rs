//! The message type of the update loop: [`Action`], everything that can happen to the app
//! (key-level intents, prompts, job messages, ticks, signals).
//!
//! It sits below the keymap, the update function and the panes: it uses only the plain data
//! types [`Pane`], [`PromptKind`] (from `app`) and [`JobMsg`] (from `jobs`), and those modules
//! import nothing from `action`, `keymap`, `update` or `panes`.

use std::path::PathBuf;

use super::app::{Pane, PromptKind};
use super::jobs::JobMsg;

/// Everything that can happen to the app.
#[derive(Debug, Clone)]
pub enum Action {
    /// Next pane.
    NextPane,
    /// Previous pane.
    PrevPane,
    /// Go to a pane.
    Goto(Pane),
    /// Open or close the help.
    ToggleHelp,
    /// Save the session.
    Save,
    /// Quit (asks when unsaved).
    Quit,
    /// Answer to "quit without saving?".
    ConfirmQuit(bool),
    /// Close help / cancel typing / dismiss the message.
    Escape,
    /// Cursor up.
    Up,
    /// Cursor down.
    Down,
    /// Cursor left.
    Left,
    /// Cursor right.
    Right,
    /// Cursor 10 up.
    PageUp,
    /// Cursor 10 down.
    PageDown,
    /// Nodes: next discretizer.
    CycleMethod,
    /// More (bins, components, next value).
    More,
    /// Less.
    Less,
    /// Nodes: PCA on / off.
    TogglePca,
    /// Nodes: PCA keeps more variance.
    PcaMore,
    /// Nodes: PCA keeps less variance.
    PcaLess,
    /// Nodes: soft on / off.
    ToggleSoft,
    /// Nodes: soft factor up.
    SoftMore,
    /// Nodes: soft factor down.
    SoftLess,
    /// Apply the pane's draft (Nodes: discretization; Learn: start learning).
    Apply,
    /// Drop the draft.
    Revert,
    /// Cancel the running learning.
    Cancel,
    /// Move the threshold by this many hundredths.
    Threshold(i32),
    /// Start typing a threshold.
    StartEntry,
    /// A typed character.
    EntryChar(char),
    /// Delete the last typed character.
    EntryBackspace,
    /// Set the typed threshold.
    EntryCommit,
    /// Automatic threshold.
    AutoThreshold,
    /// Toggle the threshold's presence rule (directed share / undirected strength).
    TogglePresence,
    /// Force the cursor arc.
    Force,
    /// Forbid the cursor arc.
    Forbid,
    /// Clear the cursor arc's edits.
    ClearArc,
    /// Write the DAG as DOT.
    ExportDot,
    /// Write the fitted network as BIF.
    ExportBif,
    /// Refit and re-evaluate.
    Evaluate,
    /// Confusion: counts / mean posterior.
    TogglePosterior,
    /// Confusion: predict a CSV of new rows with the session's model (asks for the file).
    Predict,
    /// Confusion: save the shown predictions as CSV (asks for the path).
    SavePredictions,
    /// Start preparing the data (on open).
    Open,
    /// Nodes: cycle the plot (counts, histogram, scatter).
    CyclePlot,
    /// Nodes: PCA scaling on / off.
    ToggleScale,
    /// Start typing a value of this kind.
    StartPrompt(PromptKind),
    /// Confusion: type the selected setting.
    TypeField,
    /// A character typed into the prompt.
    PromptChar(char),
    /// Delete the prompt's last character.
    PromptBackspace,
    /// Accept the typed value.
    PromptCommit,
    /// Read this data file (relative to the working directory) into the session.
    OpenData(PathBuf),
    /// A frame tick.
    Tick,
    /// A message from a background job.
    Job(JobMsg),
    /// SIGHUP / SIGTERM / SIGINT / SIGQUIT, or the terminal is gone: save unsaved changes
    /// to the autosave file and quit.
    Signal,
    /// Answer to "restore the newer autosave?".
    Recover(bool),
}
