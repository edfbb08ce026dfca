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
