//! Batching with its upload: 100,000 instances over 10 (mesh, material) pairs, all in view,
//! transforms changing every frame. Per iteration, the path a frame's instances take through
//! the engine — the `Render` schedule (extract, frustum cull, batch, and the instances computed
//! straight into the renderer's mapped instance buffer where the GPU reads host memory, as on
//! lavapipe, else into the staging memory of its instance-buffer write) and the renderer's
//! real `prepare` (the frame's other uploads) — against a floor that uploads the same bytes
//! with one `write_buffer` from an already packed `Vec`. Both end with an empty `submit` and a
//! wait for the queue, which is what carries out the queued writes. Moving the transforms
//! between frames is not timed; the floor's uploads follow the same untimed move, so both
//! sides start from the same state of the caches (`floor_back_to_back` shows the floor
//! without it, each upload right after the last; `engine_staged` the engine with its
//! instances through staging memory, a discrete GPU's path). Needs a GPU adapter (lavapipe
//! works).
//!
//! Run: `cargo bench -p engine-tests --bench batching`
use criterion::{Criterion, Throughput, criterion_group};
use engine_tests::batching::{BatchingScene, INSTANCES};
use engine_tests::gpu;
use std::time::{Duration, Instant};

/// Frames of each side in the paired summary (alternating, one of each per round).
const PAIRED_ROUNDS: usize = 101;

/// The scene, its renderer uploading the instances through staging memory when `staged`
/// (else into mapped instance buffers where the GPU reads host memory).
fn scene(staged: bool) -> Option<BatchingScene> {
    let ctx = gpu("batching")?;
    let scene = if staged {
        BatchingScene::new_staged(&ctx)
    } else {
        BatchingScene::new(&ctx)
    };
    scene.map_err(|e| eprintln!("batching scene: {e}")).ok()
}

/// One timed engine frame (the transforms move first, untimed).
fn engine_frame(scene: &mut BatchingScene) -> Duration {
    scene.advance();
    let start = Instant::now();
    if let Err(e) = scene.frame() {
        eprintln!("frame: {e}");
    }
    start.elapsed()
}

/// One timed floor upload, after the same untimed move of the transforms as an engine frame.
fn floor_frame(scene: &mut BatchingScene) -> Duration {
    scene.advance();
    floor_frame_back_to_back(scene)
}

/// One timed floor upload right after the last one (criterion's tight loop): the source,
/// the staging memory and the destination are still in the caches, as no frame finds them.
/// Shown beside the floor for reference; the ratio is taken against the floor above.
fn floor_frame_back_to_back(scene: &mut BatchingScene) -> Duration {
    let start = Instant::now();
    if let Err(e) = scene.floor() {
        eprintln!("floor: {e}");
    }
    start.elapsed()
}

/// One timed plain-loop packing and upload, after the same untimed move of the transforms.
fn packing_floor_frame(scene: &mut BatchingScene) -> Duration {
    scene.advance();
    let start = Instant::now();
    if let Err(e) = scene.floor_with_packing() {
        eprintln!("packing floor: {e}");
    }
    start.elapsed()
}

fn batching(c: &mut Criterion) {
    let (Some(mut scene), Some(mut staged)) = (scene(false), scene(true)) else {
        return;
    };
    let mut group = c.benchmark_group("batching_upload_100k_10_pairs");
    group.throughput(Throughput::Elements(INSTANCES as u64));
    group.sample_size(30);
    group.bench_function("engine_extract_batch_prepare", |b| {
        b.iter_custom(|iters| (0..iters).map(|_| engine_frame(&mut scene)).sum())
    });
    group.bench_function("engine_staged", |b| {
        b.iter_custom(|iters| (0..iters).map(|_| engine_frame(&mut staged)).sum())
    });
    group.bench_function("floor_one_write_buffer", |b| {
        b.iter_custom(|iters| (0..iters).map(|_| floor_frame(&mut scene)).sum())
    });
    group.bench_function("floor_back_to_back", |b| {
        b.iter_custom(|iters| {
            (0..iters)
                .map(|_| floor_frame_back_to_back(&mut scene))
                .sum()
        })
    });
    group.finish();
}

/// Median of some durations, in milliseconds.
fn median_ms(times: &mut [Duration]) -> f64 {
    times.sort();
    times[times.len() / 2].as_secs_f64() * 1e3
}

/// Engine and floor frames alternate (one of each per round) so both see the same machine
/// load; their medians are compared. On a shared machine this ratio is steadier than that of
/// the two criterion runs above. A third frame per round, the plain-loop packing floor, shows
/// how much of the engine's time any renderer would spend computing the instance data; a
/// fourth, the engine with its instances through staging memory, what a discrete GPU's path
/// costs on the same machine.
fn paired_summary() {
    let (Some(mut scene), Some(mut staged)) = (scene(false), scene(true)) else {
        return;
    };
    let (mut engine, mut floor, mut packing) = (Vec::new(), Vec::new(), Vec::new());
    let (mut extract, mut prepare) = (Vec::new(), Vec::new());
    let mut engine_staged = Vec::new();
    for n in 0..PAIRED_ROUNDS {
        // Alternate which goes first, so neither always runs on a warm cache.
        if n.is_multiple_of(2) {
            engine.push(engine_frame(&mut scene));
            floor.push(floor_frame(&mut scene));
        } else {
            floor.push(floor_frame(&mut scene));
            engine.push(engine_frame(&mut scene));
        }
        packing.push(packing_floor_frame(&mut scene));
        // The engine frame's parts (the floors and the other world leave them as they are).
        let stats = scene.stats();
        extract.push(stats.extract);
        prepare.push(stats.prepare);
        engine_staged.push(engine_frame(&mut staged));
    }
    let (e, f) = (median_ms(&mut engine), median_ms(&mut floor));
    let pf = median_ms(&mut packing);
    let es = median_ms(&mut engine_staged);
    let (x, p) = (median_ms(&mut extract), median_ms(&mut prepare));
    let per = |ms: f64| ms * 1e6 / INSTANCES as f64;
    println!();
    println!("paired: {PAIRED_ROUNDS} alternating frames of each; medians");
    println!("| | median | per instance |\n|---|---|---|");
    println!(
        "| engine (Render + prepare) | {e:.3} ms | {:.1} ns |",
        per(e)
    );
    println!(
        "| floor (one write_buffer) | {f:.3} ms | {:.1} ns |",
        per(f)
    );
    println!("| ratio | **{:.2}×** | |", e / f);
    println!(
        "| plain-loop packing + the same upload | {pf:.3} ms | {:.1} ns |",
        per(pf)
    );
    println!("| engine / that | {:.2}× | |", e / pf);
    println!(
        "| engine, instances through staging memory | {es:.3} ms | {:.1} ns |",
        per(es)
    );
    println!("| that / floor | {:.2}× | |", es / f);
    println!();
    println!("engine frame, median of each part (FrameStats):");
    println!("| part | median | per instance |\n|---|---|---|");
    println!(
        "| extract + cull + batch + the instances written | {x:.3} ms | {:.1} ns |",
        per(x)
    );
    println!(
        "| prepare (the other upload calls) | {p:.3} ms | {:.1} ns |",
        per(p)
    );
    let rest = e - x - p;
    println!(
        "| submit + wait (frame − the two; the staging copy, if any) | {rest:.3} ms | {:.1} ns |",
        per(rest)
    );
}

criterion_group!(benches, batching);

fn main() {
    // Without an adapter: the one skip line, nothing else.
    let Some(ctx) = gpu("batching") else {
        return;
    };
    eprintln!("adapter: {}", ctx.adapter_name());
    benches();
    Criterion::default().configure_from_args().final_summary();
    // `cargo bench -- --test` runs this binary once per benchmark, without timing: no summary.
    let testing = std::env::args().any(|a| a == "--test" || a == "--list");
    if !testing {
        paired_summary();
    }
}
