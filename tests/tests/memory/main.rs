//! Tests that measure this process's resident memory (`/proc/self/statm`): one binary apart
//! from the other integration tests, whose allocations would show in the figures, and one test
//! at a time (each takes [`serial`]).
mod render_memory;
mod render_upload_memory;
mod sprites;
mod terrain;

use std::sync::{Mutex, MutexGuard, PoisonError};

/// Held for the whole of a memory test, so no other test of this binary allocates meanwhile.
fn serial() -> MutexGuard<'static, ()> {
    static LOCK: Mutex<()> = Mutex::new(());
    LOCK.lock().unwrap_or_else(PoisonError::into_inner)
}
