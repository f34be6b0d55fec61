//! Giving freed memory back to the operating system after the renderer releases CPU copies.
//!
//! glibc's allocator raises its mmap threshold after the first large free, so later texture
//! decode buffers (PNG bytes, RGBA, every mip) come from the heap; freeing them leaves the pages
//! resident. The frames right after an upload free more: the driver's own work for the new
//! assets (on lavapipe, compiling the shader variants that sample them) grows the heap and
//! gives it back to the allocator, not to the system. After a batch of uploads has released its
//! CPU data the renderer calls [`return_freed_memory`] at the start of each of the next
//! [`TRIM_FRAMES`] frames, which asks the allocator to hand free pages back (`malloc_trim`).
//! Elsewhere it does nothing.

/// Frames after an upload at whose start the renderer gives free heap pages back.
pub(crate) const TRIM_FRAMES: u8 = 3;

/// Returns free heap pages to the operating system where the allocator supports it, and logs
/// the resident memory afterwards at `debug` level (Linux).
pub(crate) fn return_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: `malloc_trim` only walks the allocator's own free lists; it takes no pointers
    // from us and is safe to call from any thread at any time.
    unsafe {
        libc::malloc_trim(0);
    }
    if log::log_enabled!(log::Level::Debug)
        && let Some(kb) = resident_kb()
    {
        log::debug!("heap trimmed: {:.1} MB resident", kb as f64 / 1e3);
    }
}

/// `VmRSS` of this process in kB, from `/proc/self/status`; `None` where there is none.
fn resident_kb() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmRSS:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}
