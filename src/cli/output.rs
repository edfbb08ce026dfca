//! Shared output helpers: JSON printing and error reporting.

use bnlab::Error;

/// Prints a JSON value on stdout as one line.
pub fn print_json(value: &serde_json::Value) {
    println!("{value}");
}

/// Reports an error on stderr (`error: ...`); with `--json` also as `{"error": ...}` on stdout.
pub fn report_error(e: &Error, json: bool) {
    eprintln!("error: {e}");
    if json {
        print_json(&serde_json::json!({ "error": e.to_string() }));
    }
}
