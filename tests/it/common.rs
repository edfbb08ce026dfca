//! Helpers shared by the integration tests.

#![allow(dead_code)]

use std::path::PathBuf;

/// The crate root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `../shared/networks/NAME.bif` if present, else `data/networks/NAME.bif`.
pub fn network_path(name: &str) -> PathBuf {
    let shared = root()
        .join("../shared/networks")
        .join(format!("{name}.bif"));
    if shared.exists() {
        shared
    } else {
        root().join("data/networks").join(format!("{name}.bif"))
    }
}

/// The `bnlab` binary built for these tests.
pub fn bnlab() -> std::process::Command {
    std::process::Command::new(env!("CARGO_BIN_EXE_bnlab"))
}
