//! What the panes' update handlers share (issue 31 §4: the handlers moved into the pane
//! folders, `panes/<pane>/handle.rs`; what several need stays here, below the panes, so no
//! pane imports another): the status line, checked session commands, job ids and the
//! preparation slot (`common`); a prompt's opening text and editing (`prompt`); the
//! thresholded DAG through the session's one threshold step (`threshold`); `/` and `n`
//! over a pane's node list (`find`); the DAG pane's reference (`reference`); opening a data
//! file (`data`); the SLURM round trip of the learning step (`slurm`); undo and redo
//! (`undo`); a finished job's result landing in the session (`jobs_done`).

pub(crate) mod common;
pub(crate) mod data;
pub(crate) mod find;
pub(crate) mod jobs_done;
pub(crate) mod prompt;
pub(crate) mod reference;
pub(crate) mod slurm;
pub(crate) mod threshold;
pub(crate) mod undo;
