//! The memory budget: how much litmus lets one command hold, `--max-memory` or half of the
//! memory the system has available. Frames are checked against it before anything is
//! allocated (footprint.rs `Footprint`), and so are the files a scene names before they are read
//! (files.rs).

use std::sync::{Mutex, OnceLock};
use std::time::{Duration, Instant};

/// `--max-memory` as the command line gave it, set once at start.
static MAX_MEMORY: OnceLock<Option<u64>> = OnceLock::new();

/// Record the command line's `--max-memory` for the whole process (the first call wins).
pub fn set_max_memory(max: Option<u64>) {
    let _ = MAX_MEMORY.set(max);
}

/// The process's budget: `--max-memory` if the command line gave one, else the default, read
/// again at most once a second: every file a case names is bounded by it, and reading
/// /proc/meminfo each time was 7% of a fuzz worker's time.
pub(crate) fn budget() -> (u64, &'static str) {
    type Cached = Option<(Instant, (u64, &'static str))>;
    static CACHED: Mutex<Cached> = Mutex::new(None);
    let max = MAX_MEMORY.get().copied().flatten();
    if max.is_some() {
        return memory_budget(max);
    }
    let mut cached = CACHED.lock().unwrap_or_else(|p| p.into_inner());
    match *cached {
        Some((at, b)) if at.elapsed() < Duration::from_secs(1) => b,
        _ => {
            let b = memory_budget(None);
            *cached = Some((Instant::now(), b));
            b
        }
    }
}

/// The memory budget: `--max-memory`, else half of the memory the system has available, or a
/// quarter of the process's address-space limit (`ulimit -v`) if that is smaller: the Vulkan
/// driver maps much more than it touches, and an allocation past the limit would abort.
pub(crate) fn memory_budget(max: Option<u64>) -> (u64, &'static str) {
    if let Some(m) = max {
        return (m, "--max-memory");
    }
    let available = std::fs::read_to_string("/proc/meminfo").ok().and_then(|s| {
        let line = s
            .lines()
            .find(|l| l.starts_with("MemAvailable:"))?
            .to_string();
        line.split_whitespace().nth(1)?.parse::<u64>().ok()
    });
    let by_memory = match available {
        Some(kb) => (kb * 1024 / 2, "half of the available memory"),
        None => (4 << 30, "the default of 4 GiB"),
    };
    match address_space_limit() {
        Some(limit) if limit / 4 < by_memory.0 => {
            (limit / 4, "a quarter of the address-space limit, ulimit -v")
        }
        _ => by_memory,
    }
}

/// RLIMIT_AS, if the process has one.
fn address_space_limit() -> Option<u64> {
    // SAFETY: getrlimit fills the struct it is given.
    let mut r: libc::rlimit = unsafe { std::mem::zeroed() };
    // SAFETY: r is a valid, writable rlimit for the call to fill.
    let ok = unsafe { libc::getrlimit(libc::RLIMIT_AS, &mut r) } == 0;
    (ok && r.rlim_cur != libc::RLIM_INFINITY).then_some(r.rlim_cur)
}

/// A byte count in GiB, one decimal.
pub(crate) fn gib(b: u64) -> String {
    format!("{:.1} GiB", b as f64 / (1u64 << 30) as f64)
}

/// Parse a byte count such as 512M, 2G, 1.5GiB or 1000000.
pub fn parse_bytes(s: &str) -> std::result::Result<u64, String> {
    let t = s.trim();
    let split = t
        .find(|c: char| !(c.is_ascii_digit() || c == '.'))
        .unwrap_or(t.len());
    let (num, unit) = t.split_at(split);
    let n: f64 = num
        .parse()
        .map_err(|_| format!("expected a size such as 512M or 2G, found `{s}`"))?;
    let mult: f64 = match unit.trim().to_ascii_lowercase().as_str() {
        "" | "b" => 1.0,
        "k" | "kb" | "kib" => 1024.0,
        "m" | "mb" | "mib" => 1024.0 * 1024.0,
        "g" | "gb" | "gib" => 1024.0 * 1024.0 * 1024.0,
        "t" | "tb" | "tib" => 1024.0 * 1024.0 * 1024.0 * 1024.0,
        _ => return Err(format!("expected a size such as 512M or 2G, found `{s}`")),
    };
    let v = n * mult;
    if !(v.is_finite() && v >= 1.0) {
        return Err(format!("expected a positive size, found `{s}`"));
    }
    Ok(v as u64)
}

/// A scene of at least this many triangles has its loading's freed memory returned to the
/// kernel once prepared (`return_freed_memory`).
pub(crate) const TRIM_AFTER_TRIANGLES: usize = 1_000_000;

/// Return the allocator's free memory to the kernel, once, after a large mesh is made: the
/// litmus binary raises glibc's trim threshold (src/main.rs) so that the driver's per-frame
/// allocations are reused without page faults, which also keeps a mesh's freed scaffolding
/// resident (a 4,000,000-triangle sphere left about 55 MB of it, on top of its 96 MB mesh, for
/// the whole render). Nothing elsewhere: glibc's malloc_trim is linux-gnu's.
pub(crate) fn return_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        unsafe extern "C" {
            fn malloc_trim(pad: usize) -> i32;
        }
        // SAFETY: malloc_trim only releases free pages of glibc's heap; it takes no pointers.
        unsafe {
            malloc_trim(0);
        }
    }
}

/// Peak resident memory of this process so far, in MiB (Linux's VmHWM; None elsewhere): what
/// `litmus render --json` and `litmus bench --dump` report.
pub fn peak_resident_mib() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let kb: f64 = s
        .lines()
        .find(|l| l.starts_with("VmHWM:"))?
        .split_whitespace()
        .nth(1)?
        .parse()
        .ok()?;
    Some(kb / 1024.0)
}
