//! Giving freed memory back to the operating system after the renderer releases CPU copies.
//!
//! glibc's allocator raises its mmap threshold after the first large free, so later texture
//! decode buffers (PNG bytes, RGBA, every mip) come from the heap; freeing them leaves the pages
//! resident. After a batch of uploads has released its CPU data the renderer calls
//! [`return_freed_memory`], which asks the allocator to hand free pages back (`malloc_trim`).
//! Elsewhere it does nothing.

/// Returns free heap pages to the operating system where the allocator supports it.
pub(crate) fn return_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: `malloc_trim` only walks the allocator's own free lists; it takes no pointers
    // from us and is safe to call from any thread at any time.
    unsafe {
        libc::malloc_trim(0);
    }
}
