//! (being written) Order search.

use serde::{Deserialize, Serialize};

use crate::learn::{LearnContext, LearnResult};
use crate::{Error, Result};

/// Parameters of this learner.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct OrderSearchParams {}

/// Runs the learner.
pub fn learn(_ctx: &LearnContext, _p: &OrderSearchParams) -> Result<LearnResult> {
    Err(Error::invalid("order_search: not available yet"))
}
