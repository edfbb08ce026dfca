//! (being written) K2.

use serde::{Deserialize, Serialize};

use crate::learn::{LearnContext, LearnResult};
use crate::{Error, Result};

/// Parameters of this learner.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct K2Params {}

/// Runs the learner.
pub fn learn(_ctx: &LearnContext, _p: &K2Params) -> Result<LearnResult> {
    Err(Error::invalid("k2: not available yet"))
}
