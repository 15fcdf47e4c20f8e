//! Memory needed by a model, checked before it is allocated.
//!
//! A model at the top of the generator's range (200 booms, 50 panels, mesh 40: about two
//! million nodes) needs tens of GiB to assemble and factor. Rather than fail inside an
//! allocation (an abort, or a panic in a dependency), the large allocations are estimated
//! first and compared with what the process may still use: the address-space limit
//! (`ulimit -v`) less what is mapped already, and the memory the system reports available.
//! The error says how much the model needs ("needs 37.2 GiB"); exit status 1.

use crate::error::{Error, Result};

/// Bytes in a GiB.
const GIB: f64 = (1u64 << 30) as f64;

/// What this process can still allocate, in bytes, if the system says (Linux `/proc`); `None`
/// where it cannot be told.
pub fn available_bytes() -> Option<u64> {
    let from_limit = address_space_left();
    let from_system = mem_available();
    match (from_limit, from_system) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (a, b) => a.or(b),
    }
}

fn address_space_left() -> Option<u64> {
    let limits = std::fs::read_to_string("/proc/self/limits").ok()?;
    let line = limits
        .lines()
        .find(|l| l.starts_with("Max address space"))?;
    let soft = line.split_whitespace().nth(3)?;
    let limit: u64 = soft.parse().ok()?; // "unlimited" does not parse: no limit
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let used_kb: u64 = status
        .lines()
        .find(|l| l.starts_with("VmSize:"))?
        .split_whitespace()
        .nth(1)?
        .parse()
        .ok()?;
    Some(limit.saturating_sub(used_kb * 1024))
}

fn mem_available() -> Option<u64> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let kb: u64 = info
        .lines()
        .find(|l| l.starts_with("MemAvailable:"))?
        .split_whitespace()
        .nth(1)?
        .parse()
        .ok()?;
    // Swap is not counted: a factorisation that swaps does not finish either.
    Some(kb * 1024)
}

/// `bytes` as GiB with one decimal.
pub fn gib(bytes: f64) -> String {
    format!("{:.1} GiB", bytes / GIB)
}

/// An error if `bytes` (for `what`) exceed what is available; nothing if it cannot be told.
pub fn check_available(bytes: f64, what: &str) -> Result<()> {
    check_against(bytes, what, available_bytes())
}

fn check_against(bytes: f64, what: &str, available: Option<u64>) -> Result<()> {
    match available {
        Some(free) if bytes > free as f64 => Err(Error::analysis(format!(
            "{what} needs {} of memory, more than the {} this process can still use: use a \
             coarser model (fewer nodes), or run where more memory is available",
            gib(bytes),
            gib(free as f64)
        ))),
        _ => Ok(()),
    }
}

/// A zero-filled vector of `len` values, or the "needs N GiB" error for `what` if the memory
/// is not there (checked first, then allocated fallibly).
pub fn try_zeros(len: usize, what: &str) -> Result<Vec<f64>> {
    let bytes = len as f64 * std::mem::size_of::<f64>() as f64;
    check_available(bytes, what)?;
    let mut v = Vec::new();
    v.try_reserve_exact(len).map_err(|_| {
        Error::analysis(format!(
            "{what} needs {} of memory, which could not be allocated",
            gib(bytes)
        ))
    })?;
    v.resize(len, 0.0);
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_error_says_how_much_is_needed() {
        let e = check_against(40.0 * GIB, "the model", Some(4 << 30)).unwrap_err();
        assert_eq!(e.exit_code(), 1);
        let text = e.to_string();
        assert!(
            text.contains("needs 40.0 GiB") && text.contains("4.0 GiB"),
            "{text}"
        );
        assert!(check_against(1.0 * GIB, "the model", Some(4 << 30)).is_ok());
        assert!(check_against(1e30, "the model", None).is_ok());
    }

    #[test]
    fn available_memory_is_known_on_linux() {
        if cfg!(target_os = "linux") {
            let free = available_bytes().expect("/proc tells the available memory");
            assert!(free > 1 << 20, "{free}");
        }
    }

    #[test]
    fn an_impossible_vector_is_an_error_not_an_abort() {
        let e = try_zeros(usize::MAX / 16, "the test vector").unwrap_err();
        assert!(e.to_string().contains("needs"), "{e}");
        assert_eq!(try_zeros(3, "x").unwrap(), vec![0.0; 3]);
    }
}
