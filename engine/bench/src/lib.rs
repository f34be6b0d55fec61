//! Benchmarks live in `benches/`; this library holds what they share.
use std::time::{Duration, Instant};

/// The median wall time of `runs` calls of `f` (the benchmarks' own figure, printed beside
/// criterion's estimate so engine and floor are compared by medians of the same run).
pub fn median(mut f: impl FnMut(), runs: usize) -> Duration {
    let mut times: Vec<Duration> = (0..runs.max(1))
        .map(|_| {
            let start = Instant::now();
            f();
            start.elapsed()
        })
        .collect();
    times.sort_unstable();
    times[times.len() / 2]
}
