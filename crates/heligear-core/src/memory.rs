//! Memory: what a run will need, what the machine gives, and bytes for
//! people.
//!
//! The need of a study is [`Study::memory_estimate`](crate::Study::memory_estimate);
//! this module reads what is available. On Linux that is the least of the
//! kernel's `MemAvailable`, the headroom under the control group's memory
//! limit (a container's), and the headroom under the process's address-space
//! and data limits (`ulimit -v`, `ulimit -d`). Elsewhere it is unknown.

/// Bytes a process can still take before it runs out, as far as can be
/// read (`None` when nothing is known), with what sets it.
pub fn available_bytes() -> Option<(f64, &'static str)> {
    #[cfg(target_os = "linux")]
    {
        linux::available()
    }
    #[cfg(not(target_os = "linux"))]
    {
        None
    }
}

/// The peak resident memory of this process so far, bytes (`VmHWM`; Linux
/// only). Unlike `getrusage`'s `ru_maxrss`, it starts afresh at `exec`, so
/// that it is this program's peak, not its parent's.
pub fn peak_resident_bytes() -> Option<f64> {
    #[cfg(target_os = "linux")]
    {
        let status = std::fs::read_to_string("/proc/self/status").ok()?;
        linux::kib(&status, "VmHWM")
    }
    #[cfg(not(target_os = "linux"))]
    {
        None
    }
}

/// `1.2 GB`, `450 MB`, `12 kB` (decimal units).
pub fn human_bytes(bytes: f64) -> String {
    if bytes >= 1e9 {
        format!("{:.1} GB", bytes / 1e9)
    } else if bytes >= 1e6 {
        format!("{:.0} MB", bytes / 1e6)
    } else {
        format!("{:.0} kB", (bytes / 1e3).ceil())
    }
}

#[cfg(target_os = "linux")]
mod linux {
    use std::fs;

    /// The `kB` value of `key:` in a `/proc` file of `key: value kB` lines.
    pub(super) fn kib(text: &str, key: &str) -> Option<f64> {
        text.lines()
            .find_map(|l| l.strip_prefix(key)?.strip_prefix(':'))
            .and_then(|v| v.split_whitespace().next()?.parse::<f64>().ok())
            .map(|k| k * 1024.0)
    }

    /// The soft limit of a `/proc/self/limits` row (`Max address space`),
    /// in bytes; `None` when unlimited.
    fn soft_limit(limits: &str, row: &str) -> Option<f64> {
        let rest = limits.lines().find_map(|l| l.strip_prefix(row))?;
        rest.split_whitespace().next()?.parse::<f64>().ok()
    }

    /// Headroom under the control group's limit (cgroup v2, then v1).
    fn cgroup() -> Option<f64> {
        let own = fs::read_to_string("/proc/self/cgroup").ok()?;
        // v2: one line `0::/path`.
        if let Some(path) = own.lines().find_map(|l| l.strip_prefix("0::")) {
            let dir = format!("/sys/fs/cgroup{}", path.trim_end());
            let max = fs::read_to_string(format!("{dir}/memory.max")).ok()?;
            let max: f64 = max.trim().parse().ok()?;
            let current: f64 = fs::read_to_string(format!("{dir}/memory.current"))
                .ok()?
                .trim()
                .parse()
                .ok()?;
            return Some((max - current).max(0.0));
        }
        let limit: f64 = fs::read_to_string("/sys/fs/cgroup/memory/memory.limit_in_bytes")
            .ok()?
            .trim()
            .parse()
            .ok()?;
        let usage: f64 = fs::read_to_string("/sys/fs/cgroup/memory/memory.usage_in_bytes")
            .ok()?
            .trim()
            .parse()
            .ok()?;
        // v1 writes a huge number for "no limit".
        (limit < 1e18).then(|| (limit - usage).max(0.0))
    }

    pub(super) fn available() -> Option<(f64, &'static str)> {
        let mut best: Option<(f64, &'static str)> = None;
        let mut take = |v: Option<f64>, what: &'static str| {
            if let Some(v) = v {
                if best.is_none_or(|(b, _)| v < b) {
                    best = Some((v, what));
                }
            }
        };
        let meminfo = fs::read_to_string("/proc/meminfo").ok();
        take(
            meminfo.as_deref().and_then(|m| kib(m, "MemAvailable")),
            "the machine's available memory (MemAvailable)",
        );
        take(
            cgroup(),
            "the memory limit of the control group (container)",
        );
        let limits = fs::read_to_string("/proc/self/limits").ok();
        let status = fs::read_to_string("/proc/self/status").ok();
        if let (Some(limits), Some(status)) = (limits.as_deref(), status.as_deref()) {
            if let (Some(max), Some(used)) = (
                soft_limit(limits, "Max address space"),
                kib(status, "VmSize"),
            ) {
                take(
                    Some((max - used).max(0.0)),
                    "the process's address-space limit (ulimit -v)",
                );
            }
            if let (Some(max), Some(used)) =
                (soft_limit(limits, "Max data size"), kib(status, "VmData"))
            {
                take(
                    Some((max - used).max(0.0)),
                    "the process's data-size limit (ulimit -d)",
                );
            }
        }
        best
    }

    #[cfg(test)]
    mod tests {
        use super::*;

        #[test]
        fn proc_rows_are_read_in_bytes() {
            let meminfo = "MemTotal:       16303968 kB\nMemAvailable:   12000000 kB\n";
            assert_eq!(kib(meminfo, "MemAvailable"), Some(12000000.0 * 1024.0));
            assert_eq!(kib(meminfo, "MemFree"), None);
            let limits = "Limit                     Soft Limit           Hard Limit           Units     \n\
                          Max address space         2147483648           unlimited            bytes     \n\
                          Max data size             unlimited            unlimited            bytes     \n";
            assert_eq!(soft_limit(limits, "Max address space"), Some(2147483648.0));
            assert_eq!(soft_limit(limits, "Max data size"), None);
            // On this machine something is known, and it is positive.
            let (bytes, what) = available().expect("Linux reports MemAvailable");
            assert!(bytes > 0.0 && !what.is_empty());
        }
    }
}
