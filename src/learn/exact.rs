//! (being written) Exact search.

use serde::{Deserialize, Serialize};

use crate::learn::{LearnContext, LearnResult};
use crate::{Error, Result};

/// Parameters of this learner.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ExactParams {}

/// Runs the learner.
pub fn learn(_ctx: &LearnContext, _p: &ExactParams) -> Result<LearnResult> {
    Err(Error::invalid("exact: not available yet"))
}
