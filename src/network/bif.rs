//! (being written) BIF reader and writer.

use std::path::Path;

use crate::network::bayesnet::BayesNet;
use crate::{Error, Result};

/// Reads a BIF file.
pub fn read_bif(path: impl AsRef<Path>) -> Result<BayesNet> {
    let text = crate::io_util::read_text(path.as_ref())?;
    parse_bif(&path.as_ref().display().to_string(), &text)
}

/// Parses BIF text; `file` labels errors.
pub fn parse_bif(file: &str, _text: &str) -> Result<BayesNet> {
    Err(Error::invalid(format!(
        "{file}: BIF reading not available yet"
    )))
}

/// Writes a network as BIF text.
pub fn write_bif(net: &BayesNet) -> String {
    format!("network {} {{\n}}\n", net.name)
}
