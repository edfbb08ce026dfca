//! The Confusion pane's view state: the settings form and its draft, and the predictions of
//! new rows.
//!
//! A leaf module (issue 31 §4): it imports the library and `tui::action` only, never
//! `tui::app`, `tui::ops` or a pane's folder (`app` holds the views by importing it).

use std::path::PathBuf;
use std::sync::Arc;

use crate::session::model::Split;

/// A field of the Confusion pane's settings.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EvalField {
    /// The evaluation target.
    Target,
    /// The node the test split is stratified by.
    SplitBy,
    /// How the test rows are chosen (per state, a share, k-fold, a test file).
    Method,
    /// The method's size: test rows per state, the share, the folds, or the test file.
    TestRows,
    /// Whether the folds of a k-fold split relearn the structure or keep the session's DAG.
    Structure,
    /// The session seed (split, mixtures, runs).
    Seed,
}

impl EvalField {
    /// Form order (two fields per line).
    pub const ALL: [EvalField; 6] = [
        EvalField::Target,
        EvalField::SplitBy,
        EvalField::Method,
        EvalField::TestRows,
        EvalField::Structure,
        EvalField::Seed,
    ];

    /// The label.
    pub fn label(self) -> &'static str {
        match self {
            EvalField::Target => "target",
            EvalField::SplitBy => "split by",
            EvalField::Method => "method",
            EvalField::TestRows => "test",
            EvalField::Structure => "folds",
            EvalField::Seed => "seed",
        }
    }
}

/// The evaluation settings the Confusion pane edits.
#[derive(Debug, Clone, PartialEq)]
pub struct EvalSettings {
    /// The model's target (`None`: the split's).
    pub target: Option<String>,
    /// The test split.
    pub split: Option<Split>,
    /// The session seed.
    pub seed: u64,
}

/// View state of the Confusion pane.
#[derive(Debug, Clone, Default)]
pub struct ConfusionView {
    /// Show mean posteriors instead of counts.
    pub posterior: bool,
    /// Selected settings field.
    pub field: usize,
    /// Edited (not yet applied) settings.
    pub draft: Option<EvalSettings>,
    /// Predictions of new rows (`p`), shown in place of the evaluation while present.
    pub prediction: Option<PredictionView>,
    /// The last file predicted (the next `p` starts from it).
    pub predict_path: Option<PathBuf>,
    /// The last test file typed (relative to the session), which the method field's
    /// "test file" comes back to.
    pub test_file: Option<String>,
}

/// Predictions of a CSV of new rows with the session's model, as the Confusion pane shows
/// them: a scrollable per-row table and, where the file has the target, a confusion matrix.
#[derive(Debug, Clone)]
pub struct PredictionView {
    /// The file predicted.
    pub source: PathBuf,
    /// The predictions (as `bnlab predict` gives them for the saved session).
    pub prediction: Arc<crate::infer::predict::Prediction>,
    /// First row shown.
    pub scroll: usize,
    /// Where the predictions were last saved.
    pub saved: Option<PathBuf>,
}
