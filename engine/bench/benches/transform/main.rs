//! Transform propagation: the engine's `propagate_transforms` against bevy_transform 0.20
//! (parallel, static-scene optimisation on, as Bevy users get it) on identical hierarchies,
//! under both bevy_ecs executors and with and without `clear_trackers` between frames, plus a
//! plain-array floor. Only the propagation itself is timed; moving the entities and clearing
//! trackers happen outside the timer.
//!
//! Run: `cargo bench -p engine-bench --bench transform`
//! (a filter such as `-- a_1000x100` runs one shape; `-- mt_keep` one frame loop).
//!
//! Benchmark names: `propagate/<shape>/<implementation>/<frame loop>`, where the frame loop is
//! `st` (single-threaded executor) or `mt` (multi-threaded executor), then `clear` (trackers
//! cleared after each frame, as the engine's `App` does) or `keep` (never cleared).
mod harness;

use criterion::{Criterion, criterion_group};
use harness::{Frames, Propagation, Shape};
use std::time::Duration;

fn time_frames(iters: u64, n: &mut u64, mut frame: impl FnMut(u64) -> Duration) -> Duration {
    (0..iters)
        .map(|_| {
            *n += 1;
            frame(*n)
        })
        .sum()
}

fn bench_one<P: Propagation>(
    group: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    name: &str,
    shape: &Shape,
    frames: Frames,
) {
    let mut b = P::new(shape, frames);
    let mut n = 1;
    group.bench_function(format!("{name}/{}", frames.name()), |bencher| {
        bencher.iter_custom(|iters| time_frames(iters, &mut n, |n| b.frame(n)))
    });
}

fn cases() -> [(&'static str, Shape, bool); 7] {
    [
        (
            "a_1000x100_all_roots_moved",
            harness::roots_with_children(1000, 100, 1000),
            true,
        ),
        (
            "a2_1000x100_interleaved_all_roots_moved",
            harness::roots_with_children_interleaved(1000, 100, 1000),
            false,
        ),
        (
            "b_1000x100_10_roots_moved",
            harness::roots_with_children(1000, 100, 10),
            false,
        ),
        (
            "c_1000x100_static",
            harness::roots_with_children(1000, 100, 0),
            false,
        ),
        ("d_chain_10000_root_moved", harness::chain(10_000), false),
        ("e_flat_100000_all_moved", harness::flat(100_000), false),
        (
            "f_1_10_10000_narrow_top_root_moved",
            harness::narrow_top(10, 10_000),
            false,
        ),
    ]
}

fn propagation(c: &mut Criterion) {
    for (name, shape, with_floor) in &cases() {
        let mut group = c.benchmark_group(format!("propagate/{name}"));
        group.sample_size(20);
        group.warm_up_time(Duration::from_millis(500));
        group.measurement_time(Duration::from_secs(2));
        for frames in Frames::ALL {
            // Same hierarchy, same answer after a few moves, before anything is timed.
            let worst = harness::compare(shape, frames, 2);
            assert!(
                worst.as_ref().is_ok_and(|&w| w < 1e-3),
                "{name}/{}: engine and bevy_transform disagree ({worst:?})",
                frames.name()
            );
            bench_one::<harness::ours::Bench>(&mut group, "engine", shape, frames);
            bench_one::<harness::bevy::Bench>(&mut group, "bevy_transform", shape, frames);
        }
        if *with_floor {
            let mut b = harness::floor::Bench::new(shape);
            let mut n = 1;
            group.bench_function("floor", |bencher| {
                bencher.iter_custom(|iters| time_frames(iters, &mut n, |n| b.frame(n)))
            });
        }
        group.finish();
    }
}

/// Frames of each implementation in the paired table (alternating, one of each per round).
const PAIRED_ROUNDS: usize = 101;
/// Untimed frames of each before the paired rounds, so neither starts cold.
const PAIRED_WARM_UP: u64 = 5;

/// Median and minimum of some durations, in milliseconds.
fn median_min_ms(times: &mut [Duration]) -> (f64, f64) {
    times.sort();
    let ms = |d: Duration| d.as_secs_f64() * 1e3;
    (ms(times[times.len() / 2]), ms(times[0]))
}

/// The criterion filter given on the command line (`cargo bench ... -- <filter>`), if any.
fn filter() -> Option<String> {
    std::env::args()
        .skip(1)
        .find(|a| !a.starts_with('-'))
        .filter(|a| !a.is_empty())
}

/// The paired table: for every shape and frame loop (those whose
/// `propagate/<shape>/<frame loop>` contains the filter), engine and
/// bevy_transform frames alternate (one of each per round, the order swapped every round) so
/// both see the same machine load; after warm-up frames, every timed frame is checked to have
/// written the same number of world matrices on both sides (the moved entities and everything
/// below them; counted outside the timer). Medians and minimums are compared. The minimum is
/// the least disturbed by other processes on a shared machine: a long frame is preempted more
/// often than a short one, which inflates the median ratio of very different times.
fn paired_table() {
    let filter = filter();
    println!();
    println!(
        "paired: {PAIRED_WARM_UP} warm-up frames, then {PAIRED_ROUNDS} alternating frames of each; ms"
    );
    println!(
        "| shape | frame loop | written per frame | engine median | bevy median | engine / bevy (medians) | engine min | bevy min | engine / bevy (minimums) |\n|---|---|---|---|---|---|---|---|---|"
    );
    for (name, shape, _) in &cases() {
        for frames in Frames::ALL {
            // The same names as criterion's, less the implementation.
            let id = format!("propagate/{name}/{}", frames.name());
            if filter.as_ref().is_some_and(|f| !id.contains(f.as_str())) {
                continue;
            }
            let mut ours = <harness::ours::Bench as Propagation>::new(shape, frames);
            let mut bevy = <harness::bevy::Bench as Propagation>::new(shape, frames);
            let mut n = 0;
            for _ in 0..PAIRED_WARM_UP {
                n += 1;
                ours.frame(n);
                bevy.frame(n);
            }
            let (mut a, mut b) = (Vec::new(), Vec::new());
            let mut written = 0;
            for round in 0..PAIRED_ROUNDS {
                n += 1;
                // Alternate which goes first, so neither always runs on a warm cache.
                if round % 2 == 0 {
                    a.push(ours.frame(n));
                    b.push(bevy.frame(n));
                } else {
                    b.push(bevy.frame(n));
                    a.push(ours.frame(n));
                }
                written = harness::check_written(shape, &mut ours, &mut bevy, n)
                    .unwrap_or_else(|e| panic!("{name}/{}: {e}", frames.name()));
            }
            let ((a_med, a_min), (b_med, b_min)) = (median_min_ms(&mut a), median_min_ms(&mut b));
            println!(
                "| {name} | {} | {written} | {a_med:.3} | {b_med:.3} | **{:.2}** | {a_min:.3} | {b_min:.3} | **{:.2}** |",
                frames.name(),
                a_med / b_med,
                a_min / b_min
            );
        }
    }
}

criterion_group!(benches, propagation);

fn main() {
    // `TRANSFORM_BENCH=paired` runs only the paired table, `criterion` only criterion.
    let only = std::env::var("TRANSFORM_BENCH").unwrap_or_default();
    if only != "paired" {
        benches();
        Criterion::default().configure_from_args().final_summary();
    }
    // `cargo test --benches` runs this binary with `--test`: no timing then.
    let testing = std::env::args().any(|a| a == "--test" || a == "--list");
    if only != "criterion" && !testing {
        paired_table();
    }
}
