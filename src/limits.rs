//! Resource limits: the memory budget that large requests are checked against before they
//! allocate, so a huge `-n`, `--bootstrap` or run plan is a clear error and not an abort.
//!
//! The budget is the machine's physical memory (Linux: `MemTotal` of `/proc/meminfo`; 16 GiB
//! where that cannot be read), or `$BNLAB_MAX_MEMORY` (bytes, or with a `K`/`M`/`G`/`T`
//! suffix) when set.

use crate::{Error, Result};

/// The environment variable that sets the memory budget.
pub const MEMORY_ENV: &str = "BNLAB_MAX_MEMORY";

/// The budget used where the physical memory cannot be read.
const FALLBACK_MEMORY: u64 = 16 << 30;

/// The machine's physical memory in bytes, when it can be read.
pub fn physical_memory() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    kib.checked_mul(1024)
}

/// The memory budget in bytes (see the module docs).
pub fn memory_budget() -> u64 {
    std::env::var(MEMORY_ENV)
        .ok()
        .and_then(|v| crate::io_util::parse_size(&v))
        .or_else(physical_memory)
        .unwrap_or(FALLBACK_MEMORY)
}

/// A byte count for people: `512 B`, `3.2 MiB`, `1.5 TiB`.
pub fn human_bytes(bytes: u128) -> String {
    const UNITS: [&str; 7] = ["B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"];
    let mut x = bytes as f64;
    let mut u = 0;
    while x >= 1024.0 && u + 1 < UNITS.len() {
        x /= 1024.0;
        u += 1;
    }
    if u == 0 {
        format!("{bytes} B")
    } else {
        format!("{x:.1} {}", UNITS[u])
    }
}

/// Checks that `count` items of `each` bytes fit the memory budget. `what` describes the
/// request (e.g. `"sampling 1000000 rows × 37 columns"`) and starts the error message.
pub fn check_memory(what: &str, count: u128, each: u128) -> Result<()> {
    let need = count.saturating_mul(each);
    let budget = memory_budget();
    if need > budget as u128 {
        return Err(Error::too_large(format!(
            "{what} needs about {} of memory, more than the {} budget (the machine's memory; \
             set {MEMORY_ENV}=<bytes> to change it)",
            human_bytes(need),
            human_bytes(budget as u128)
        )));
    }
    Ok(())
}

/// Bytes free to an unprivileged writer on the file system holding `path` (its folder when
/// the file does not exist yet); `None` where that cannot be read (not Unix, no folder, a
/// pseudo file system).
pub fn free_bytes(path: &std::path::Path) -> Option<u64> {
    #[cfg(unix)]
    {
        use std::os::unix::ffi::OsStrExt;
        let dir = if path.exists() {
            path
        } else {
            match path.parent() {
                Some(p) if !p.as_os_str().is_empty() => p,
                _ => std::path::Path::new("."),
            }
        };
        let c = std::ffi::CString::new(dir.as_os_str().as_bytes()).ok()?;
        // SAFETY: an all-zero statvfs is valid, `c` is a NUL-terminated path, and both live
        // across the call.
        let mut st: libc::statvfs = unsafe { std::mem::zeroed() };
        // A pseudo file system (`/proc`) has no blocks at all: its free space means nothing.
        if unsafe { libc::statvfs(c.as_ptr(), &mut st) } != 0 || st.f_blocks == 0 {
            return None;
        }
        Some((st.f_bavail as u64).saturating_mul(st.f_frsize as u64))
    }
    #[cfg(not(unix))]
    {
        let _ = path;
        None
    }
}

/// Checks that writing `rows` rows of at least `row_bytes` bytes each to the regular file
/// `out` fits the free space of its file system, so that a request that can never finish
/// (`sample -n 18446744073709551615`) is refused at once instead of streaming until the disk
/// is full. Devices, FIFOs and unreadable file systems are not checked (a reader may stop
/// early).
pub fn check_disk(what: &str, out: &std::path::Path, rows: u128, row_bytes: u128) -> Result<()> {
    if out.exists() && !out.metadata().is_ok_and(|m| m.is_file()) {
        return Ok(());
    }
    let Some(free) = free_bytes(out) else {
        return Ok(());
    };
    let need = rows.saturating_mul(row_bytes);
    if need > free as u128 {
        return Err(Error::too_large(format!(
            "{what} writes at least {} ({row_bytes} bytes a row), more than the {} free on \
             the file system of {}",
            human_bytes(need),
            human_bytes(free as u128),
            out.display()
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn human_bytes_units() {
        assert_eq!(human_bytes(512), "512 B");
        assert_eq!(human_bytes(3 << 20), "3.0 MiB");
        assert_eq!(human_bytes(3 << 40), "3.0 TiB");
    }

    #[test]
    fn huge_requests_are_refused_with_the_numbers() {
        let e = check_memory("sampling 1000000000000 rows", 1_000_000_000_000, 37)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("1000000000000 rows") && e.contains("33.7 TiB"),
            "{e}"
        );
        assert!(check_memory("a little", 10, 10).is_ok());
    }
}
