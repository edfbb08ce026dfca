//! The `bnlab` binary: a thin CLI over the `bnlab` library (with the `tui` feature, `bnlab tui`
//! opens `bnlab::tui`).

#![allow(clippy::needless_range_loop)]

mod cli;

fn main() -> std::process::ExitCode {
    cli::main()
}
