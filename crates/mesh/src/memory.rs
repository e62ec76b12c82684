//! Memory estimates checked before large allocations, so that a request that
//! cannot fit (a 4096^3 grid, a lattice over a kilometre at a millimetre) is
//! refused with the estimate instead of aborting the process when the
//! allocator fails.

use std::fmt;

/// A request refused because its estimated memory exceeds what is free.
#[derive(Debug, Clone, PartialEq)]
pub struct OutOfMemory {
    /// What was asked for, in the user's terms ("a 4096x4096x4096 grid of liquid").
    pub what: String,
    /// The estimate, bytes.
    pub needed: f64,
    /// Free memory (physical and swap), bytes.
    pub available: f64,
}

impl fmt::Display for OutOfMemory {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} needs about {} of memory, more than the {} free on this machine",
            self.what,
            human(self.needed),
            human(self.available)
        )
    }
}

impl std::error::Error for OutOfMemory {}

/// `bytes` in the largest binary unit that keeps it at or above one.
pub fn human(bytes: f64) -> String {
    const UNITS: [&str; 9] = ["B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB", "ZiB", "YiB"];
    let mut value = bytes;
    let mut unit = 0;
    while value >= 1024.0 && unit + 1 < UNITS.len() {
        value /= 1024.0;
        unit += 1;
    }
    if value >= 1024.0 {
        return format!("{bytes:.3e} B");
    }
    format!("{value:.1} {}", UNITS[unit])
}

/// Memory this process could still take, bytes: the kernel's `MemAvailable`
/// plus free swap (Linux `/proc/meminfo`); `None` where that is not known,
/// and then nothing is refused on memory grounds.
pub fn available_bytes() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let field = |name: &str| -> Option<f64> {
        let line = text.lines().find(|l| l.starts_with(name))?;
        let kib: f64 = line[name.len()..]
            .trim()
            .trim_end_matches("kB")
            .trim()
            .parse()
            .ok()?;
        Some(kib * 1024.0)
    };
    Some(field("MemAvailable:")? + field("SwapFree:").unwrap_or(0.0))
}

/// Refuses `what` when its estimated `bytes` (which may be infinite or NaN
/// from an overflowing count, both refused) exceed the free memory.
pub fn ensure_fits(what: impl FnOnce() -> String, bytes: f64) -> Result<(), OutOfMemory> {
    let available = available_bytes().unwrap_or(f64::INFINITY);
    if bytes.is_finite() && bytes <= available {
        return Ok(());
    }
    Err(OutOfMemory {
        what: what(),
        needed: bytes,
        available,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn what_cannot_fit_is_refused_with_the_estimate() {
        let error = ensure_fits(|| "a huge grid".into(), 1e22).unwrap_err();
        let message = error.to_string();
        assert!(
            message.starts_with("a huge grid needs about 8.5 ZiB"),
            "{message}"
        );
        assert!(ensure_fits(|| "nan".into(), f64::NAN).is_err());
        assert!(ensure_fits(|| "small".into(), 1024.0).is_ok());
    }

    #[test]
    fn sizes_read_in_binary_units() {
        assert_eq!(human(512.0), "512.0 B");
        assert_eq!(human(3.0 * 1024.0 * 1024.0 * 1024.0), "3.0 GiB");
    }
}
