//! (being written) GS+MWST.

use serde::{Deserialize, Serialize};

use crate::learn::{LearnContext, LearnResult};
use crate::{Error, Result};

/// Parameters of this learner.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct GsMwstParams {}

/// Runs the learner.
pub fn learn(_ctx: &LearnContext, _p: &GsMwstParams) -> Result<LearnResult> {
    Err(Error::invalid("gs_mwst: not available yet"))
}
