//! (being written) PC-stable.

use serde::{Deserialize, Serialize};

use crate::learn::{LearnContext, LearnResult};
use crate::{Error, Result};

/// Parameters of this learner.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct PcParams {}

/// Runs the learner.
pub fn learn(_ctx: &LearnContext, _p: &PcParams) -> Result<LearnResult> {
    Err(Error::invalid("pc: not available yet"))
}
