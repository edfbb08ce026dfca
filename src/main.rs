//! The `bnlab` binary: a thin CLI (and, with the `tui` feature, the terminal workbench) over
//! the `bnlab` library.

#![allow(clippy::needless_range_loop)]

mod cli;
#[cfg(feature = "tui")]
mod tui;

fn main() -> std::process::ExitCode {
    cli::main()
}
