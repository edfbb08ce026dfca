//! (being written) Maximum weight spanning tree.

use serde::{Deserialize, Serialize};

use crate::learn::{LearnContext, LearnResult};
use crate::{Error, Result};

/// Parameters of this learner.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct MwstParams {}

/// Runs the learner.
pub fn learn(_ctx: &LearnContext, _p: &MwstParams) -> Result<LearnResult> {
    Err(Error::invalid("mwst: not available yet"))
}
