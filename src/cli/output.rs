//! Shared output helpers: stdout writes that fail cleanly, JSON printing and error reporting.
//!
//! Every text command writes stdout through [`out!`] / [`outln!`] / [`print_json`], never
//! `println!` (which panics when stdout fails): a write error becomes an [`Error::Io`] on
//! `<stdout>`, and [`finish`] turns a closed pipe into the quiet SIGPIPE death Unix tools
//! have, and a full disk into a clean error.

use std::io::Write;

use bnlab::Error;

/// The name stdout errors carry.
pub const STDOUT: &str = "<stdout>";

/// Writes formatted text to `w`; an error becomes [`Error::Io`] on `<stdout>`.
pub fn write_to(w: &mut dyn Write, args: std::fmt::Arguments<'_>) -> Result<(), Error> {
    w.write_fmt(args).map_err(|e| Error::io(STDOUT, e))
}

/// Writes formatted text to stdout (see [`write_to`]).
pub fn write_out(args: std::fmt::Arguments<'_>) -> Result<(), Error> {
    write_to(&mut std::io::stdout().lock(), args)
}

/// `print!` that returns from the enclosing function with an [`Error`] when stdout fails.
macro_rules! out {
    ($($t:tt)*) => {
        $crate::cli::output::write_out(format_args!($($t)*))?
    };
}
pub(crate) use out;

/// `println!` that returns from the enclosing function with an [`Error`] when stdout fails.
macro_rules! outln {
    () => {
        $crate::cli::output::write_out(format_args!("\n"))?
    };
    ($($t:tt)*) => {
        $crate::cli::output::write_out(format_args!("{}\n", format_args!($($t)*)))?
    };
}
pub(crate) use outln;

/// Where `p` would be written: its folder resolved (symlinks, `..`) joined with its file
/// name, and the file itself resolved when it exists (a link to another output).
fn resolved(p: &std::path::Path) -> std::path::PathBuf {
    if let Ok(c) = std::fs::canonicalize(p) {
        return c;
    }
    let dir = match p.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => std::path::Path::new("."),
    };
    match (std::fs::canonicalize(dir), p.file_name()) {
        (Ok(d), Some(f)) => d.join(f),
        _ => p.to_path_buf(),
    }
}

/// An error when two of a command's outputs (flag, path) are the same file, one of which
/// would silently overwrite the other.
pub fn distinct_outputs(outs: &[(&str, Option<&std::path::Path>)]) -> Result<(), Error> {
    let given: Vec<(&str, &std::path::Path, std::path::PathBuf)> = outs
        .iter()
        .filter_map(|&(flag, p)| p.map(|p| (flag, p, resolved(p))))
        .collect();
    for (i, (fa, pa, ra)) in given.iter().enumerate() {
        for (fb, pb, rb) in &given[i + 1..] {
            if ra == rb {
                return Err(Error::bad_param(format!(
                    "{fa} {} and {fb} {} are the same file: one output would overwrite the other; \
                     give them different paths",
                    pa.display(),
                    pb.display()
                )));
            }
        }
    }
    Ok(())
}

/// On SIGINT, SIGTERM or SIGHUP: remove the temp files of the atomic writes in progress
/// ([`bnlab::io_util::remove_pending_temps`]), then die of the signal as before (status
/// 130/143/129 in a shell). For the commands other than the TUI, which handles signals itself.
pub fn clean_temps_on_signals() {
    #[cfg(unix)]
    {
        use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
        let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP]) else {
            return;
        };
        std::thread::spawn(move || {
            if let Some(sig) = signals.forever().next() {
                bnlab::io_util::remove_pending_temps();
                let _ = signal_hook::low_level::emulate_default_handler(sig);
                std::process::exit(128 + sig);
            }
        });
    }
}

/// Whether `e` is a write to a reader that went away (`EPIPE`).
pub fn closed_pipe(e: &Error) -> bool {
    matches!(e, Error::Io { source, .. } if source.kind() == std::io::ErrorKind::BrokenPipe)
}

/// How a command ends.
#[derive(Debug, PartialEq, Eq)]
pub enum Ending {
    /// It succeeded (exit 0).
    Success,
    /// Its stdout reader went away: die of SIGPIPE without a word, as `cat` and `grep` do
    /// (the shell reports 141).
    ClosedPipe,
    /// A user error (exit 1 with the message).
    Failure,
}

/// Classifies a command's result after flushing `w` (its stdout): a failed flush is an
/// error too, a closed pipe (even one met in the middle of the command) is quiet.
pub fn ending(result: &Result<(), Error>, w: &mut dyn Write) -> (Ending, Option<Error>) {
    let flushed = w.flush().map_err(|e| Error::io(STDOUT, e));
    let result = match (result, flushed) {
        (Err(e), _) if closed_pipe(e) => return (Ending::ClosedPipe, None),
        (Err(_), _) => return (Ending::Failure, None),
        (Ok(()), Err(e)) => e,
        (Ok(()), Ok(())) => return (Ending::Success, None),
    };
    if closed_pipe(&result) {
        (Ending::ClosedPipe, None)
    } else {
        (Ending::Failure, Some(result))
    }
}

/// Ends the process for a closed stdout pipe: the default SIGPIPE action (death by the
/// signal, exit status 141 in a shell), as Unix filters end; exit 141 where there is no
/// such signal.
pub fn die_of_closed_pipe() -> ! {
    #[cfg(unix)]
    {
        let _ = signal_hook::low_level::emulate_default_handler(signal_hook::consts::SIGPIPE);
    }
    std::process::exit(141)
}

/// Whether a JSON document went to stdout (see [`report_error`]).
static PRINTED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Prints a JSON value on stdout as one line.
pub fn print_json(value: &serde_json::Value) -> Result<(), Error> {
    PRINTED.store(true, std::sync::atomic::Ordering::Relaxed);
    write_out(format_args!("{value}\n"))
}

/// Reports an error on stderr (`error: ...`); with `--json` also as `{"error": ...}` on
/// stdout, unless the command already printed its document (stdout then holds exactly one,
/// which carries the error itself, as `replay --check` does).
pub fn report_error(e: &Error, json: bool) {
    eprintln!("error: {e}");
    if json && !PRINTED.load(std::sync::atomic::Ordering::Relaxed) {
        // The error is on stderr already; a stdout that fails too has nothing more to say.
        let _ = print_json(&serde_json::json!({ "error": e.to_string() }));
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

/// The progress of a running ensemble on stderr: a bar on a terminal, a plain line every few
/// seconds when stderr is a log file (see [`RunProgress`]), nothing with `--json`. (A
/// shard's progress file is the library's: `bnlab::shard::run::run_to_file`.)
pub fn progress_thread(
    rx: std::sync::mpsc::Receiver<bnlab::ensemble::Event>,
    json: bool,
) -> std::thread::JoinHandle<()> {
    let mut report = RunProgress::new("ensemble", json);
    let show = report.terminal();
    std::thread::spawn(move || {
        let mut bar: Option<indicatif::ProgressBar> = None;
        let mut done = 0u64;
        for e in rx {
            if !show {
                match &e {
                    bnlab::ensemble::Event::Planned { runs } => report.planned(*runs),
                    bnlab::ensemble::Event::Finished { .. }
                    | bnlab::ensemble::Event::Failed { .. } => report.ended(),
                    _ => {}
                }
            }
            match e {
                bnlab::ensemble::Event::Planned { runs } if show => {
                    let b = indicatif::ProgressBar::new(runs as u64);
                    b.set_style(
                        indicatif::ProgressStyle::with_template(
                            "{bar:40} {pos}/{len} runs  {per_sec}  eta {eta}  {msg}",
                        )
                        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
                    );
                    bar = Some(b);
                }
                bnlab::ensemble::Event::Finished { score, .. } => {
                    done += 1;
                    if let Some(b) = &bar {
                        b.set_position(done);
                        b.set_message(format!("last score {score:.1}"));
                    }
                }
                bnlab::ensemble::Event::Failed { run, error } => {
                    done += 1;
                    if let Some(b) = &bar {
                        b.set_position(done);
                        b.println(format!("run {run} failed: {error}"));
                    }
                }
                _ => {}
            }
        }
        if let Some(b) = bar {
            b.finish_and_clear();
        } else {
            report.finish();
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A writer on a full disk: every write and flush fails with `ENOSPC`.
    struct FullDisk;

    impl Write for FullDisk {
        fn write(&mut self, _: &[u8]) -> std::io::Result<usize> {
            Err(std::io::Error::from_raw_os_error(28))
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Err(std::io::Error::from_raw_os_error(28))
        }
    }

    /// A writer whose reader went away.
    struct ClosedPipe;

    impl Write for ClosedPipe {
        fn write(&mut self, _: &[u8]) -> std::io::Result<usize> {
            Err(std::io::ErrorKind::BrokenPipe.into())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Err(std::io::ErrorKind::BrokenPipe.into())
        }
    }

    /// A full disk is a clean error naming stdout and the cause, not a quiet exit.
    #[test]
    fn a_full_disk_is_a_clean_error() {
        let e = write_to(&mut FullDisk, format_args!("{}\n", 42)).unwrap_err();
        assert!(!closed_pipe(&e));
        let msg = e.to_string();
        assert!(msg.starts_with("<stdout>: "), "{msg}");
        assert!(msg.contains("No space left on device"), "{msg}");
        assert_eq!(ending(&Err(e), &mut FullDisk).0, Ending::Failure);
        // A command that succeeded but whose buffered output cannot be flushed fails too.
        let (end, err) = ending(&Ok(()), &mut FullDisk);
        assert_eq!(end, Ending::Failure);
        assert!(err.unwrap().to_string().contains("No space left"));
    }

    /// A closed pipe is quiet, whether met while writing or at the last flush.
    #[test]
    fn a_closed_pipe_is_quiet() {
        let e = write_to(&mut ClosedPipe, format_args!("x")).unwrap_err();
        assert!(closed_pipe(&e));
        assert_eq!(ending(&Err(e), &mut ClosedPipe).0, Ending::ClosedPipe);
        assert_eq!(ending(&Ok(()), &mut ClosedPipe).0, Ending::ClosedPipe);
        assert_eq!(ending(&Ok(()), &mut Vec::new()).0, Ending::Success);
    }
}
