//! Small file helpers: safe output writes and bounded text reads.
//!
//! [`write_atomic`] decides how to write by what the target is:
//! - a regular file (or nothing yet): a temp file in the same folder is filled, synced and
//!   renamed over it, so the old or the new complete file is there at every moment;
//! - a symlink: it is resolved, and the file it points to is saved atomically as above (the
//!   link stays a link);
//! - anything else (a character device such as `/dev/null`, a FIFO, `/dev/stdout` on a pipe):
//!   it is opened and written straight into, never replaced.
//!
//! Errors always name the path the user gave. Temp files left by a killed save
//! (`.NAME.PID.tmp` of a process that no longer runs) are removed by the next save.

use std::fs::File;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use crate::{Error, Result};

/// The default limit on the size of one input file, in bytes (1 GiB).
pub const DEFAULT_INPUT_LIMIT: u64 = 1 << 30;

/// The environment variable that raises (or lowers) the input size limit, in bytes; it
/// accepts a plain number or a suffix `K`, `M`, `G`, `T` (powers of 1024).
pub const INPUT_LIMIT_ENV: &str = "BNLAB_MAX_INPUT";

/// The input size limit in bytes: `$BNLAB_MAX_INPUT` if set and valid, else
/// [`DEFAULT_INPUT_LIMIT`].
pub fn input_limit() -> u64 {
    std::env::var(INPUT_LIMIT_ENV)
        .ok()
        .and_then(|v| parse_size(&v))
        .unwrap_or(DEFAULT_INPUT_LIMIT)
}

/// Parses a byte size such as `4096`, `512M` or `8G` (powers of 1024).
pub fn parse_size(text: &str) -> Option<u64> {
    let t = text.trim();
    let (digits, mult) = match t.chars().last()?.to_ascii_uppercase() {
        'K' => (&t[..t.len() - 1], 1u64 << 10),
        'M' => (&t[..t.len() - 1], 1 << 20),
        'G' => (&t[..t.len() - 1], 1 << 30),
        'T' => (&t[..t.len() - 1], 1 << 40),
        _ => (t, 1),
    };
    digits.trim().parse::<u64>().ok()?.checked_mul(mult)
}

/// The error for an input larger than the limit.
fn too_large(path: &Path, limit: u64) -> Error {
    Error::too_large(format!(
        "{}: input is larger than the limit of {limit} bytes; raise it with {INPUT_LIMIT_ENV}=<bytes> (e.g. {INPUT_LIMIT_ENV}=16G)",
        path.display()
    ))
}

/// Reads a whole file as bytes, refusing more than [`input_limit`] bytes (so `/dev/zero` or
/// an endless FIFO give a clear error instead of filling memory).
pub fn read_bytes(path: &Path) -> Result<Vec<u8>> {
    read_bytes_limited(path, input_limit())
}

/// [`read_bytes`] with an explicit limit.
pub fn read_bytes_limited(path: &Path, limit: u64) -> Result<Vec<u8>> {
    let f = File::open(path).map_err(|e| Error::io(path, e))?;
    let mut bytes = Vec::new();
    f.take(limit.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(|e| Error::io(path, e))?;
    if bytes.len() as u64 > limit {
        return Err(too_large(path, limit));
    }
    Ok(bytes)
}

/// Wraps a reader so that reading more than [`input_limit`] bytes fails with a clear error
/// naming `path`.
pub fn limited_reader<R: Read>(path: &Path, inner: R) -> LimitedReader<R> {
    LimitedReader::with_limit(path, inner, input_limit())
}

/// A reader that fails once more than a limit of bytes has been read (see
/// [`limited_reader`]).
pub struct LimitedReader<R> {
    inner: R,
    left: u64,
    limit: u64,
    path: PathBuf,
    exceeded: bool,
}

impl<R> LimitedReader<R> {
    /// A reader of `inner` that fails after `limit` bytes; errors name `path`.
    pub fn with_limit(path: &Path, inner: R, limit: u64) -> Self {
        LimitedReader {
            inner,
            left: limit,
            limit,
            path: path.to_path_buf(),
            exceeded: false,
        }
    }

    /// Whether reading failed because the input passed the limit.
    pub fn exceeded(&self) -> bool {
        self.exceeded
    }

    /// The error for an input over the limit (names the path and how to raise it).
    pub fn error(&self) -> Error {
        too_large(&self.path, self.limit)
    }
}

impl<R: Read> Read for LimitedReader<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        if self.left == 0 {
            // One probe byte tells "exactly at the limit" from "over it".
            let mut probe = [0u8; 1];
            return match self.inner.read(&mut probe)? {
                0 => Ok(0),
                _ => {
                    self.exceeded = true;
                    Err(std::io::Error::other(
                        too_large(&self.path, self.limit).to_string(),
                    ))
                }
            };
        }
        let want = buf.len().min(self.left.min(usize::MAX as u64) as usize);
        let n = self.inner.read(&mut buf[..want])?;
        self.left -= n as u64;
        Ok(n)
    }
}

/// The temp-file path used while writing `path` atomically.
pub fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    path.with_file_name(format!(".{name}.{}.tmp", std::process::id()))
}

/// Follows `path` through symlinks (relative links resolve against the link's folder), up to
/// 40 levels as the kernel does. A dangling link resolves to the path it names, so a save
/// creates the file the link points to.
pub fn resolve_symlinks(path: &Path) -> Result<PathBuf> {
    let mut p = path.to_path_buf();
    for _ in 0..40 {
        match std::fs::symlink_metadata(&p) {
            Ok(m) if m.file_type().is_symlink() => {
                let target = std::fs::read_link(&p).map_err(|e| Error::io(path, e))?;
                p = if target.is_absolute() {
                    target
                } else {
                    p.parent().unwrap_or(Path::new("")).join(target)
                };
            }
            _ => return Ok(p),
        }
    }
    Err(Error::inconsistent(format!(
        "{}: too many levels of symbolic links",
        path.display()
    )))
}

/// Whether a process with this id runs (Linux: `/proc/PID` exists). Where that cannot be told,
/// every process counts as running, so nothing is removed.
fn process_alive(pid: u32) -> bool {
    if !Path::new("/proc/self").exists() {
        return true;
    }
    Path::new("/proc").join(pid.to_string()).exists()
}

/// Removes the temp files `.NAME.PID.tmp` beside `path` that a killed save left behind (their
/// process no longer runs). Errors are ignored: this is tidying, not the save.
pub fn remove_stale_temps(path: &Path) {
    let Some(name) = path.file_name().map(|n| n.to_string_lossy().into_owned()) else {
        return;
    };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let prefix = format!(".{name}.");
    let Ok(entries) = std::fs::read_dir(&dir) else {
        return;
    };
    for entry in entries.flatten() {
        let fname = entry.file_name().to_string_lossy().into_owned();
        let Some(pid) = fname
            .strip_prefix(&prefix)
            .and_then(|rest| rest.strip_suffix(".tmp"))
            .and_then(|pid| pid.parse::<u32>().ok())
        else {
            continue;
        };
        let is_file = entry.file_type().map(|t| t.is_file()).unwrap_or(false);
        if is_file && pid != std::process::id() && !process_alive(pid) {
            let _ = std::fs::remove_file(entry.path());
        }
    }
}

/// Whether `path` (after symlinks) exists and is neither a regular file nor a folder: a
/// device, a FIFO, a socket.
pub fn is_special(path: &Path) -> bool {
    std::fs::metadata(path)
        .map(|m| !m.is_file() && !m.is_dir())
        .unwrap_or(false)
}

/// Writes `path` safely (see the module docs): atomically through a temp file for a regular
/// file or a new one, following symlinks, and straight into devices and FIFOs. On an error
/// during an atomic write the temp file is removed and `path` is untouched. Every error names
/// `path` as given.
pub fn write_atomic<F>(path: &Path, write: F) -> Result<()>
where
    F: FnOnce(&mut File) -> Result<()>,
{
    if let Ok(m) = std::fs::metadata(path) {
        if m.is_dir() {
            return Err(Error::inconsistent(format!(
                "{}: is a folder, not a file",
                path.display()
            )));
        }
        if !m.is_file() {
            // A device, FIFO or socket: write into it, never replace it.
            let mut f = std::fs::OpenOptions::new()
                .write(true)
                .open(path)
                .map_err(|e| Error::io(path, e))?;
            write(&mut f).map_err(|e| name_output(e, path))?;
            return f.flush().map_err(|e| Error::io(path, e));
        }
    }
    let target = resolve_symlinks(path)?;
    remove_stale_temps(&target);
    let tmp = temp_path(&target);
    let _pending = Pending::new(&tmp);
    let result = (|| {
        let mut f = File::create(&tmp).map_err(|e| temp_error(path, &tmp, e))?;
        // Keep the permissions of the file being replaced.
        if let Ok(m) = std::fs::metadata(&target) {
            let _ = f.set_permissions(m.permissions());
        }
        write(&mut f).map_err(|e| name_output(e, path))?;
        f.flush().map_err(|e| Error::io(path, e))?;
        f.sync_all().map_err(|e| Error::io(path, e))?;
        drop(f);
        std::fs::rename(&tmp, &target).map_err(|e| Error::io(path, e))
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// The temp files of the atomic writes in progress ([`write_atomic`]), for a signal handler
/// to remove before the process dies ([`remove_pending_temps`]).
static PENDING: std::sync::Mutex<Vec<PathBuf>> = std::sync::Mutex::new(Vec::new());

/// A temp file registered in [`PENDING`] while it lives.
struct Pending(PathBuf);

impl Pending {
    fn new(tmp: &Path) -> Self {
        if let Ok(mut v) = PENDING.lock() {
            v.push(tmp.to_path_buf());
        }
        Pending(tmp.to_path_buf())
    }
}

impl Drop for Pending {
    fn drop(&mut self) {
        if let Ok(mut v) = PENDING.lock() {
            if let Some(i) = v.iter().position(|p| *p == self.0) {
                v.swap_remove(i);
            }
        }
    }
}

/// Removes the temp files of the atomic writes in progress (an interrupted `sample -o`
/// leaves no hidden `.NAME.PID.tmp`); for the CLI's SIGINT/SIGTERM/SIGHUP handler.
pub fn remove_pending_temps() {
    let v = match PENDING.lock() {
        Ok(v) => v.clone(),
        Err(e) => e.into_inner().clone(),
    };
    for p in v {
        let _ = std::fs::remove_file(p);
    }
}

/// The error for a temp file that cannot be created beside `path`: the folder takes no new
/// files (read-only, or a kernel file system such as `/proc` whose files exist but cannot
/// be created), which the bare OS error ("No such file or directory") would not say.
fn temp_error(path: &Path, tmp: &Path, e: std::io::Error) -> Error {
    let dir = match tmp.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    if !dir.is_dir() {
        return Error::io(path, e);
    }
    let exists = std::fs::metadata(path).is_ok();
    Error::inconsistent(format!(
        "{}: cannot be written: {} takes no new files (creating the temporary file {} failed: {e}){}",
        path.display(),
        dir.display(),
        tmp.file_name().unwrap_or_default().to_string_lossy(),
        if exists {
            "; the file exists but cannot be replaced (a kernel file such as /proc/...?)"
        } else {
            ""
        }
    ))
}

/// Writers that do not know their file name report I/O errors on `<output>`; this names the
/// file the user gave instead.
fn name_output(e: Error, path: &Path) -> Error {
    match e {
        Error::Io { path: p, source } if p.as_os_str() == "<output>" => Error::io(path, source),
        other => other,
    }
}

/// Writes a string to `path` safely (see [`write_atomic`]).
pub fn write_string_atomic(path: &Path, text: &str) -> Result<()> {
    write_atomic(path, |f| {
        f.write_all(text.as_bytes()).map_err(|e| Error::io(path, e))
    })
}

/// Copies `from` to `to` atomically (temp file beside `to`, synced, renamed), so a killed copy
/// never leaves a truncated `to`.
pub fn copy_atomic(from: &Path, to: &Path) -> Result<()> {
    let mut src = File::open(from).map_err(|e| Error::io(from, e))?;
    write_atomic(to, |f| {
        std::io::copy(&mut src, f)
            .map(|_| ())
            .map_err(|e| Error::io(to, e))
    })
}

/// Reads a whole file as UTF-8 text, with the path in the error, refusing files larger than
/// [`input_limit`].
pub fn read_text(path: &Path) -> Result<String> {
    let bytes = read_bytes(path)?;
    String::from_utf8(bytes).map_err(|e| {
        let upto = &e.as_bytes()[..e.utf8_error().valid_up_to()];
        let line = upto.iter().filter(|&&b| b == b'\n').count() + 1;
        Error::parse(
            crate::error::Location::new(path.display().to_string(), line),
            "not UTF-8 text (binary file?)",
        )
    })
}

/// Turns a RON error into a parse error naming file, line and column.
pub fn ron_error(file: &str, e: &ron::error::SpannedError) -> Error {
    Error::parse(
        crate::error::Location::new(file, e.span.start.line).column(e.span.start.col),
        e.code.to_string(),
    )
}

/// Parses RON text into `T`, with file/line/column in errors.
pub fn parse_ron<T: serde::de::DeserializeOwned>(file: &str, text: &str) -> Result<T> {
    ron::Options::default()
        .from_str(text)
        .map_err(|e| ron_error(file, &e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atomic_write_replaces_and_failed_write_keeps_old() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.txt");
        write_string_atomic(&p, "one").unwrap();
        write_string_atomic(&p, "two").unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "two");
        let r = write_atomic(&p, |f| {
            f.write_all(b"partial").unwrap();
            Err(Error::inconsistent("interrupted"))
        });
        assert!(r.is_err());
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "two");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[cfg(unix)]
    fn file_type(p: &Path) -> std::fs::FileType {
        std::fs::symlink_metadata(p).unwrap().file_type()
    }

    #[cfg(unix)]
    #[test]
    fn fifo_target_is_written_into_not_replaced() {
        use std::os::unix::fs::FileTypeExt;
        let dir = tempfile::tempdir().unwrap();
        let fifo = dir.path().join("out.csv");
        let st = std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap();
        assert!(st.success());
        let reader = {
            let fifo = fifo.clone();
            std::thread::spawn(move || std::fs::read_to_string(fifo).unwrap())
        };
        write_string_atomic(&fifo, "a,b\n1,2\n").unwrap();
        assert_eq!(reader.join().unwrap(), "a,b\n1,2\n");
        assert!(file_type(&fifo).is_fifo(), "the FIFO was replaced");
        // Nothing else was created beside it.
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[cfg(unix)]
    #[test]
    fn character_device_target_is_written_into_not_replaced() {
        use std::os::unix::fs::FileTypeExt;
        let dir = tempfile::tempdir().unwrap();
        let dev = dir.path().join("null");
        // A private copy of /dev/null (major 1, minor 3); only root may make one.
        let made = std::process::Command::new("mknod")
            .arg(&dev)
            .args(["c", "1", "3"])
            .status()
            .map(|s| s.success())
            .unwrap_or(false);
        if !made {
            eprintln!("skipped: mknod needs root");
            return;
        }
        write_string_atomic(&dev, "discarded").unwrap();
        assert!(file_type(&dev).is_char_device(), "the device was replaced");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[cfg(unix)]
    #[test]
    fn symlink_is_resolved_and_its_target_saved() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::create_dir(dir.path().join("real")).unwrap();
        let real = dir.path().join("real/data.csv");
        std::fs::write(&real, "old").unwrap();
        let link = dir.path().join("link.csv");
        std::os::unix::fs::symlink("real/data.csv", &link).unwrap();
        write_string_atomic(&link, "new").unwrap();
        assert!(file_type(&link).is_symlink(), "the link was replaced");
        assert_eq!(std::fs::read_to_string(&real).unwrap(), "new");
        // A dangling link creates the file it names.
        let dangling = dir.path().join("dangling.csv");
        std::os::unix::fs::symlink("real/fresh.csv", &dangling).unwrap();
        write_string_atomic(&dangling, "fresh").unwrap();
        assert!(file_type(&dangling).is_symlink());
        assert_eq!(
            std::fs::read_to_string(dir.path().join("real/fresh.csv")).unwrap(),
            "fresh"
        );
    }

    #[test]
    fn errors_name_the_given_path_not_the_temp_file() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("missing-folder/out.txt");
        let msg = write_string_atomic(&p, "x").unwrap_err().to_string();
        assert!(msg.contains("missing-folder/out.txt"), "{msg}");
        assert!(!msg.contains(".out.txt."), "{msg}");
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn stale_temp_files_of_dead_processes_are_removed() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.txt");
        // Above the kernel's largest pid (2^22), so surely not running.
        let stale = dir.path().join(".a.txt.4999999.tmp");
        std::fs::write(&stale, "half a save").unwrap();
        // pid 1 runs: a save in progress by another process must be left alone.
        let live = dir.path().join(".a.txt.1.tmp");
        std::fs::write(&live, "in progress").unwrap();
        let other = dir.path().join(".b.txt.4999999.tmp");
        std::fs::write(&other, "another file's").unwrap();
        write_string_atomic(&p, "done").unwrap();
        assert!(!stale.exists(), "stale temp file kept");
        assert!(live.exists() && other.exists());
    }

    #[test]
    fn copy_atomic_replaces_the_target_instead_of_writing_through_it() {
        // A hard link shares the inode: a truncating copy would change the other name too.
        let dir = tempfile::tempdir().unwrap();
        let from = dir.path().join("from");
        let to = dir.path().join("to");
        let other = dir.path().join("other");
        std::fs::write(&from, "new backup").unwrap();
        std::fs::write(&other, "old backup").unwrap();
        std::fs::hard_link(&other, &to).unwrap();
        copy_atomic(&from, &to).unwrap();
        assert_eq!(std::fs::read_to_string(&to).unwrap(), "new backup");
        assert_eq!(std::fs::read_to_string(&other).unwrap(), "old backup");
    }

    #[test]
    fn reads_are_limited() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("big.txt");
        std::fs::write(&p, vec![b'x'; 100]).unwrap();
        assert_eq!(read_bytes_limited(&p, 100).unwrap().len(), 100);
        let e = read_bytes_limited(&p, 99).unwrap_err();
        assert_eq!(e.kind(), crate::ErrorKind::TooLarge, "{e}");
        let msg = e.to_string();
        assert!(
            msg.contains("big.txt") && msg.contains(INPUT_LIMIT_ENV),
            "{msg}"
        );
        let mut r = LimitedReader::with_limit(&p, &b"0123456789"[..], 4);
        let mut out = Vec::new();
        assert!(r.read_to_end(&mut out).is_err());
        assert!(r.exceeded());
        assert_eq!(parse_size("8G"), Some(8 << 30));
        assert_eq!(parse_size("512k"), Some(512 << 10));
        assert_eq!(parse_size("12"), Some(12));
        assert_eq!(parse_size("x"), None);
    }
}
