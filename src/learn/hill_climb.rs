//! (being written) Hill climbing and tabu search.

use serde::{Deserialize, Serialize};

use crate::learn::{LearnContext, LearnResult};
use crate::{Error, Result};

/// Parameters of hill climbing.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct HcParams {}

/// Parameters of tabu search.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct TabuParams {}

/// Runs hill climbing.
pub fn learn_hc(_ctx: &LearnContext, _p: &HcParams) -> Result<LearnResult> {
    Err(Error::invalid("hc: not available yet"))
}

/// Runs tabu search.
pub fn learn_tabu(_ctx: &LearnContext, _p: &TabuParams) -> Result<LearnResult> {
    Err(Error::invalid("tabu: not available yet"))
}
