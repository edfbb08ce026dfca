//! Shared output helpers: JSON printing and error reporting.

use bnlab::Error;

/// Whether a JSON document went to stdout (see [`report_error`]).
static PRINTED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Prints a JSON value on stdout as one line.
pub fn print_json(value: &serde_json::Value) {
    PRINTED.store(true, std::sync::atomic::Ordering::Relaxed);
    println!("{value}");
}

/// Reports an error on stderr (`error: ...`); with `--json` also as `{"error": ...}` on
/// stdout, unless the command already printed its document (stdout then holds exactly one,
/// which carries the error itself, as `replay --check` does).
pub fn report_error(e: &Error, json: bool) {
    eprintln!("error: {e}");
    if json && !PRINTED.load(std::sync::atomic::Ordering::Relaxed) {
        print_json(&serde_json::json!({ "error": e.to_string() }));
    }
}

/// The comparison with the truth as text lines: SHD and CPDAG SHD, then the missing, extra
/// and reversed arcs by name (what `--json` gives under `truth`).
pub fn truth_lines(c: &bnlab::network::compare::Comparison, names: &[String]) -> Vec<String> {
    let arcs = |v: &[(usize, usize)]| -> String {
        if v.is_empty() {
            "-".into()
        } else {
            v.iter()
                .map(|&(a, b)| format!("{} -> {}", names[a], names[b]))
                .collect::<Vec<_>>()
                .join(", ")
        }
    };
    vec![
        format!(
            "vs truth: SHD {} (missing {}, extra {}, reversed {}), CPDAG SHD {}{}",
            c.shd,
            c.missing,
            c.extra,
            c.reversed,
            c.cpdag_shd,
            if c.exact { ", exact" } else { "" }
        ),
        format!("  missing:  {}", arcs(&c.missing_arcs)),
        format!("  extra:    {}", arcs(&c.extra_arcs)),
        format!("  reversed: {} (as in the truth)", arcs(&c.reversed_arcs)),
    ]
}

/// Progress of a run ensemble on stderr: nothing with `--json`; on a terminal one `\r`
/// line updated at most 10 times a second; otherwise (a log file) a plain line at most every
/// [`LOG_EVERY`], so logs stay short.
pub struct RunProgress {
    label: String,
    mode: ProgressMode,
    total: usize,
    done: usize,
    last: Option<std::time::Instant>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum ProgressMode {
    Silent,
    Terminal,
    Log,
}

/// The least time between two progress lines written to a non-terminal.
pub const LOG_EVERY: std::time::Duration = std::time::Duration::from_secs(5);

impl RunProgress {
    /// A reporter labelled `label`; silent under `--json`.
    pub fn new(label: impl Into<String>, json: bool) -> Self {
        use std::io::IsTerminal;
        let mode = if json {
            ProgressMode::Silent
        } else if std::io::stderr().is_terminal() {
            ProgressMode::Terminal
        } else {
            ProgressMode::Log
        };
        RunProgress {
            label: label.into(),
            mode,
            total: 0,
            done: 0,
            last: None,
        }
    }

    /// Whether it writes anything.
    pub fn silent(&self) -> bool {
        self.mode == ProgressMode::Silent
    }

    /// Whether stderr is a terminal (and not silenced).
    pub fn terminal(&self) -> bool {
        self.mode == ProgressMode::Terminal
    }

    /// The plan has `runs` runs.
    pub fn planned(&mut self, runs: usize) {
        self.total = runs;
    }

    /// One more run ended.
    pub fn ended(&mut self) {
        self.done += 1;
        let now = std::time::Instant::now();
        let every = match self.mode {
            ProgressMode::Silent => return,
            ProgressMode::Terminal => std::time::Duration::from_millis(100),
            ProgressMode::Log => LOG_EVERY,
        };
        let due = self.last.is_none_or(|t| now.duration_since(t) >= every);
        if !due || self.done == self.total {
            return;
        }
        self.last = Some(now);
        match self.mode {
            ProgressMode::Terminal => {
                eprint!("\r{}: {}/{} runs", self.label, self.done, self.total)
            }
            _ => eprintln!("{}: {}/{} runs", self.label, self.done, self.total),
        }
    }

    /// The runs are over: the final count, on its own line.
    pub fn finish(&mut self) {
        match self.mode {
            ProgressMode::Silent => {}
            ProgressMode::Terminal if self.total > 0 => {
                eprintln!("\r{}: {}/{} runs", self.label, self.done, self.total)
            }
            ProgressMode::Log if self.total > 0 => {
                eprintln!("{}: {}/{} runs", self.label, self.done, self.total)
            }
            _ => {}
        }
    }
}
