//! Memory figures of this process, for the benchmarks' and the DEM sides' bytes-per-particle lines.

/// Peak resident set size of this process (bytes; VmHWM of /proc/self/status), 0 where the
/// kernel does not report it.
pub fn peak_rss_bytes() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|v| v.parse::<u64>().ok())
        })
        .map(|kb| kb * 1024)
        .unwrap_or(0)
}
