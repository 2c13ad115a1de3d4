//! A process-wide memory budget (`terrabench --max-memory`, `TERRABENCH_MAX_MEMORY`), and
//! the process's own resident and peak memory, read from `/proc/self/status`.
//!
//! The budget is a promise about peak resident memory that each command keeps in the way
//! that suits it, never by changing what it computes: `convert` decodes fewer bags at once,
//! the SVM keeps a smaller kernel cache (its rows are the same bits either way), and what
//! cannot shrink (a feature matrix, a network's training tensors) is checked against the
//! budget before it is allocated ([`check`]), so a run that cannot fit stops at once with
//! what it needed instead of being killed half-way. Results never depend on the budget.
//!
//! Set once at start-up by the binary ([`set_max_memory`]); unset, every query answers as
//! if memory were unlimited.

use std::sync::atomic::{AtomicU64, Ordering};

use crate::error::{Error, Result};

/// The budget in bytes; 0 = none.
static MAX_MEMORY: AtomicU64 = AtomicU64::new(0);

/// Sets (or, with `None`, clears) the process's memory budget in bytes.
///
/// Setting one also makes the allocator map every buffer of [`MAP_ALONE_BYTES`] or more
/// on its own ([`map_large_buffers_alone`]), so that the resident set the budget is kept
/// against follows what is live.
pub fn set_max_memory(bytes: Option<u64>) {
    MAX_MEMORY.store(bytes.unwrap_or(0), Ordering::Relaxed);
    if bytes.is_some() {
        map_large_buffers_alone();
    }
}

/// Under a budget, buffers at least this large get a mapping of their own (1 MiB).
const MAP_ALONE_BYTES: usize = 1 << 20;

/// Fixes glibc's mmap threshold at [`MAP_ALONE_BYTES`], so that freeing a large buffer
/// hands its pages back to the system at once.
///
/// glibc's default threshold moves: each time a mapped buffer is freed it rises to that
/// buffer's size (up to 32 MiB), and later buffers below it come from the heap, whose
/// freed pages stay resident. The SVM's per-problem kernel caches then stayed resident
/// after their problem ended: `bench` on 3 synthetic seeds under `--max-memory 64M`
/// peaked at 73 MB instead of 52 MB with the threshold fixed (`docs/scale.md`). The price
/// is the page faults of fresh mappings (about 2 s of system time on that run), so it is
/// paid only under a budget.
fn map_large_buffers_alone() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    glibc::set_mmap_threshold(MAP_ALONE_BYTES);
}

/// Without a budget, buffers of up to this size come from the allocator's heap (4 MiB).
const HEAP_BUFFER_BYTES: usize = 4 << 20;

/// Without a budget, freed heap memory up to this much stays with the process (16 MiB).
const KEPT_FREE_BYTES: usize = 16 << 20;

/// For a command that allocates and frees many buffers of up to a few MiB in a short
/// time (`convert`: a bag's samples, Parquet pages, zstd contexts), when no budget is set:
/// buffers under [`HEAP_BUFFER_BYTES`] come from the heap, and up to [`KEPT_FREE_BYTES`]
/// of freed heap stays with the process, so later buffers reuse those pages instead of
/// faulting fresh ones in. glibc's own thresholds move there too, but only as large
/// buffers are freed, which a command of a few dozen milliseconds never gets far with.
/// Measured on `convert` (`docs/performance.md`): the Vulpi bags 1,899 → 1,054 page
/// faults, the synthetic default's bags 55,300 → 12,751, peak memory within 5 MB. Under a
/// budget nothing changes (freed pages go back at once, [`set_max_memory`]).
pub fn reuse_freed_buffers() {
    if max_memory().is_some() {
        return;
    }
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        glibc::set_mmap_threshold(HEAP_BUFFER_BYTES);
        glibc::set_trim_threshold(KEPT_FREE_BYTES);
    }
}

/// Returns the allocator's free pages to the system where it can (glibc).
fn release_free_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    glibc::trim();
}

/// The glibc allocator controls the budget uses.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
mod glibc {
    /// `M_MMAP_THRESHOLD` (`malloc.h`).
    const M_MMAP_THRESHOLD: i32 = -3;
    /// `M_TRIM_THRESHOLD` (`malloc.h`).
    const M_TRIM_THRESHOLD: i32 = -1;

    extern "C" {
        fn mallopt(param: i32, value: i32) -> i32;
        fn malloc_trim(pad: usize) -> i32;
    }

    /// Buffers of `bytes` or more are mapped on their own (at most 32 MiB is accepted).
    pub(super) fn set_mmap_threshold(bytes: usize) {
        // SAFETY: mallopt only changes allocator parameters; M_MMAP_THRESHOLD accepts any
        // value up to 32 MiB and is safe to set at any time, from any thread.
        unsafe {
            mallopt(M_MMAP_THRESHOLD, bytes as i32);
        }
    }

    /// Free memory at the top of the heap is kept up to `bytes` before it is handed back.
    pub(super) fn set_trim_threshold(bytes: usize) {
        // SAFETY: as for M_MMAP_THRESHOLD; M_TRIM_THRESHOLD accepts any value.
        unsafe {
            mallopt(M_TRIM_THRESHOLD, bytes as i32);
        }
    }

    /// Hands the allocator's free pages back to the system.
    pub(super) fn trim() {
        // SAFETY: malloc_trim takes a byte count and only releases free memory; it is
        // thread-safe and has no preconditions.
        unsafe {
            malloc_trim(0);
        }
    }
}

/// The process's memory budget in bytes, if one is set.
pub fn max_memory() -> Option<u64> {
    match MAX_MEMORY.load(Ordering::Relaxed) {
        0 => None,
        b => Some(b),
    }
}

/// Parses a size: a number of bytes with an optional binary suffix `K`, `M`, `G`, `T`
/// (`KiB`, `MiB`, ... and `KB`, `MB`, ... read the same, as powers of 1024), e.g. `512M`,
/// `1.5G`, `2000000`.
pub fn parse_size(text: &str) -> std::result::Result<u64, String> {
    let t = text.trim();
    let digits = t
        .find(|c: char| !(c.is_ascii_digit() || c == '.'))
        .unwrap_or(t.len());
    let (num, unit) = t.split_at(digits);
    let value: f64 = num
        .parse()
        .map_err(|_| format!("{text:?} is not a size (e.g. 512M, 2G, 1500000000)"))?;
    let scale: u64 = match unit.trim().to_ascii_uppercase().as_str() {
        "" | "B" => 1,
        "K" | "KB" | "KIB" => 1 << 10,
        "M" | "MB" | "MIB" => 1 << 20,
        "G" | "GB" | "GIB" => 1 << 30,
        "T" | "TB" | "TIB" => 1 << 40,
        other => {
            return Err(format!(
                "{text:?}: unknown unit {other:?} (use K, M, G or T, powers of 1024)"
            ))
        }
    };
    let bytes = value * scale as f64;
    if !(bytes >= 1.0 && bytes < u64::MAX as f64) {
        return Err(format!(
            "{text:?}: a memory budget must be at least one byte"
        ));
    }
    Ok(bytes as u64)
}

/// A field of `/proc/self/status` in bytes (`VmRSS`, `VmHWM`), `None` off Linux.
fn status_bytes(field: &str) -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with(field))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// This process's resident set size now, in bytes (`VmRSS`), or `None` off Linux.
pub fn resident_bytes() -> Option<u64> {
    status_bytes("VmRSS:")
}

/// This process's peak resident set size, in bytes (`VmHWM`), or `None` off Linux.
pub fn peak_rss_bytes() -> Option<u64> {
    status_bytes("VmHWM:")
}

/// What the budget leaves now: the budget less the resident set (0 when over it); `None`
/// when no budget is set. Off Linux, where the resident set is unknown, the whole budget.
///
/// Memory the program freed but the allocator kept counts as resident, so the allocator
/// is first asked to hand its free pages back (glibc's `malloc_trim`): the resident set
/// then measures what is live, and a run does not find its budget spent by its own
/// freed buffers (before, a 3-seed `bench` under 48M was refused at its second fold).
pub fn headroom() -> Option<u64> {
    let max = max_memory()?;
    release_free_memory();
    Some(max.saturating_sub(resident_bytes().unwrap_or(0)))
}

/// Checks that `need_bytes` more memory for `what` fits the budget's headroom; without a
/// budget it always does. The error says what was needed, what is in use and the budget.
pub fn check(what: &str, need_bytes: u64) -> Result<()> {
    let (Some(max), Some(left)) = (max_memory(), headroom()) else {
        return Ok(());
    };
    if need_bytes <= left {
        return Ok(());
    }
    Err(Error::MemoryBudget(format!(
        "{what} needs about {} but the memory budget of {} leaves {} ({} in use); raise \
         --max-memory (or TERRABENCH_MAX_MEMORY) or give the command less input",
        mb(need_bytes),
        mb(max),
        mb(left),
        mb(max - left)
    )))
}

/// How many items of `item_bytes` each to process at once: `wanted`, fewer when the
/// budget's headroom (with a quarter kept free for everything else) holds fewer, never
/// fewer than one (check one item with [`check`] first).
pub fn at_once(wanted: usize, item_bytes: u64) -> usize {
    match headroom() {
        None => wanted.max(1),
        Some(left) => {
            let fits = (left / 4 * 3) / item_bytes.max(1);
            (fits as usize).clamp(1, wanted.max(1))
        }
    }
}

/// Bytes a cache that `workers` threads each hold may take: `recipe_bytes` (the model's
/// own setting), lowered under a budget to an equal share of half the headroom.
pub fn cache_share(recipe_bytes: usize, workers: usize) -> usize {
    match headroom() {
        None => recipe_bytes,
        Some(left) => recipe_bytes.min((left / 2 / workers.max(1) as u64) as usize),
    }
}

/// The peak resident set and the budget, when the peak went over it: what a command
/// holds regardless of the budget (the program, one recording being read, the model)
/// needed more than it. A warning, not an error: the results are those of any budget.
pub fn overrun() -> Option<(u64, u64)> {
    let max = max_memory()?;
    let peak = peak_rss_bytes()?;
    (peak > max).then_some((peak, max))
}

/// The warning for an [`overrun`], one line.
pub fn overrun_warning() -> Option<String> {
    let (peak, max) = overrun()?;
    Some(format!(
        "peak resident memory {} exceeded the memory budget of {}: what this command holds \
         whatever the budget (program, the recording being read, features, model) needed \
         more; results are unaffected",
        mb(peak),
        mb(max)
    ))
}

/// `bytes` as MB (10^6) with one decimal, as the commands print sizes.
fn mb(bytes: u64) -> String {
    format!("{:.1} MB", bytes as f64 / 1e6)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_in_powers_of_1024() {
        assert_eq!(parse_size("512M"), Ok(512 << 20));
        assert_eq!(parse_size("2g"), Ok(2 << 30));
        assert_eq!(parse_size("1.5GiB"), Ok(3 << 29));
        assert_eq!(parse_size("64 KB"), Ok(64 << 10));
        assert_eq!(parse_size("1000"), Ok(1000));
        for bad in ["", "M", "12X", "-5M", "0", "1.2.3G"] {
            assert!(parse_size(bad).is_err(), "{bad:?}");
        }
    }

    #[test]
    fn resident_memory_is_read_on_linux() {
        if cfg!(target_os = "linux") {
            let rss = resident_bytes().expect("VmRSS on Linux");
            let peak = peak_rss_bytes().expect("VmHWM on Linux");
            assert!(rss > 1 << 20 && peak >= rss, "{rss} {peak}");
        }
    }

    /// One test for everything that reads the process-wide budget, so parallel tests
    /// never see each other's setting.
    #[test]
    fn the_budget_limits_checks_batches_and_caches() {
        set_max_memory(None);
        assert_eq!(headroom(), None);
        assert!(check("anything", u64::MAX).is_ok());
        assert_eq!(at_once(8, u64::MAX), 8);
        assert_eq!(cache_share(256 << 20, 2), 256 << 20);

        release_free_memory();
        let rss = resident_bytes().unwrap_or(0);
        set_max_memory(Some(rss + (100 << 20)));
        let left = headroom().unwrap();
        // Other tests allocate and free meanwhile: about 100 MiB, not exactly.
        assert!(left <= 110 << 20 && left > 50 << 20, "{left}");
        assert!(check("a small matrix", 1 << 20).is_ok());
        let err = check("the feature matrix", 1 << 40)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("the feature matrix needs about 1099511.6 MB"),
            "{err}"
        );
        assert_eq!(at_once(8, 1 << 40), 1);
        assert_eq!(at_once(8, 1 << 20), 8);
        assert!(cache_share(256 << 20, 2) <= 25 << 20);
        assert_eq!(cache_share(1 << 20, 2), 1 << 20);
        set_max_memory(None);
    }
}
