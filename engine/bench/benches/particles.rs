//! Particles and sprites on the CPU, per frame:
//! - `particle_update_and_pack`: one fixed step (1/60 s) of 100,000 live particles (gravity and
//!   drag integrated exactly over the step, ageing, compaction) plus packing each into a sprite instance (size and colour over
//!   life, sheet cell), through the engine's `ParticleState::step` + `write_instances`;
//! - `plain_loop_floor`: the same arithmetic on a flat `Vec` of plain structs in one loop, the
//!   floor an emitter cannot beat by much;
//! - `sort_10k_alpha_sprites`: 10,000 alpha sprites at random depths pushed into
//!   `SpriteBatches` and laid out back to front (`finish`), as `finish_sprites` does each frame.
//!
//! Targets: update + pack <= 25 ns per particle and <= 3x the floor; the sort <= 1 ms.
//!
//! `cargo bench -p engine-bench --bench particles`

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{BatchSize, Criterion};
use engine::particles::{ParticleEmitter, ParticleState, SheetFrames};
use engine::sprite::{SpriteBatches, SpriteBlend, SpriteInstance, UvRect};
use engine_bench::median;
use glam::{Affine3A, Mat4, Vec3, Vec4};

const PARTICLES: usize = 100_000;
const SPRITES: usize = 10_000;
const DT: f32 = 1.0 / 60.0;

fn emitter() -> ParticleEmitter {
    ParticleEmitter {
        lifetime_secs: (1.0e6, 2.0e6),
        speed: (1.0, 10.0),
        gravity: Vec3::new(0.0, -9.8, 0.0),
        drag: 0.5,
        size: (0.2, 1.5),
        color: (Vec4::ONE, Vec4::new(1.0, 0.3, 0.1, 0.0)),
        frames: Some(SheetFrames {
            columns: 4,
            rows: 4,
            first: 0,
            count: 16,
        }),
        seed: 7,
        ..ParticleEmitter::burst(PARTICLES as u32)
    }
}

/// The floor's particle: the same data as the emitter's arrays, one plain struct each.
#[derive(Debug, Clone, Copy)]
struct Flat {
    position: Vec3,
    velocity: Vec3,
    age: f32,
    inv_lifetime: f32,
}

/// One step and pack of `flat`, the same arithmetic as `ParticleState::step` +
/// `write_instances`, in one loop.
fn floor_step(flat: &mut Vec<Flat>, e: &ParticleEmitter, out: &mut Vec<SpriteInstance>) {
    let k = e.drag;
    let a = (-k * DT).exp();
    let b = (1.0 - a) / k;
    let (gb, gc) = (e.gravity * b, e.gravity * ((DT - b) / k));
    let (s0, s1) = e.size;
    let (c0, c1) = e.color;
    let frames = e.frames.unwrap_or(SheetFrames {
        columns: 1,
        rows: 1,
        first: 0,
        count: 1,
    });
    out.clear();
    flat.retain_mut(|p| {
        p.age += DT;
        if p.age * p.inv_lifetime >= 1.0 {
            return false;
        }
        p.position += p.velocity * b + gc;
        p.velocity = p.velocity * a + gb;
        let t = (p.age * p.inv_lifetime).min(1.0);
        let k = ((t * frames.count as f32) as u32).min(frames.count - 1);
        out.push(SpriteInstance {
            position: p.position.to_array(),
            rotation: 0.0,
            size: [s0 + (s1 - s0) * t; 2],
            uv_rect: UvRect::sheet_cell(frames.columns, frames.rows, frames.first + k).to_array(),
            color: (c0 + (c1 - c0) * t).to_array(),
        });
        true
    });
}

fn main() {
    let e = emitter();
    let at = Affine3A::from_translation(Vec3::new(0.0, 10.0, 0.0));
    let mut state = ParticleState::default();
    state.step(&e, &at, DT);
    assert_eq!(state.len(), PARTICLES, "the burst fills the emitter");
    let flat: Vec<Flat> = state
        .positions()
        .iter()
        .zip(state.velocities())
        .zip(state.ages())
        .map(|((&position, &velocity), &age)| Flat {
            position,
            velocity,
            age,
            inv_lifetime: 1.0 / 1.5e6,
        })
        .collect();
    let mut out: Vec<SpriteInstance> = Vec::with_capacity(PARTICLES);
    let mut flat_out: Vec<SpriteInstance> = Vec::with_capacity(PARTICLES);

    let mut rng = engine::particles::ParticleRng::new(99);
    let sprites: Vec<SpriteInstance> = (0..SPRITES)
        .map(|_| SpriteInstance {
            position: [
                rng.range((-50.0, 50.0)),
                rng.range((-50.0, 50.0)),
                rng.range((1.0, 200.0)),
            ],
            size: [1.0, 1.0],
            color: [1.0, 1.0, 1.0, 0.5],
            ..SpriteInstance::default()
        })
        .collect();
    let mut batches = SpriteBatches::default();
    let view = Mat4::IDENTITY;
    let sort = |batches: &mut SpriteBatches| {
        batches.clear();
        for s in &sprites {
            batches.push(None, SpriteBlend::Alpha, *s);
        }
        batches.finish(black_box(view));
        black_box(batches.instances.len());
    };
    sort(&mut batches);
    let depths: Vec<f32> = batches.instances.iter().map(|s| s.position[2]).collect();
    assert!(
        depths.windows(2).all(|w| w[0] >= w[1]),
        "laid out back to front"
    );

    let mut c = Criterion::default().configure_from_args();
    let mut g = c.benchmark_group("particles");
    g.sample_size(20);
    g.measurement_time(Duration::from_secs(5));
    // Every timed step starts from the same state (a copy made outside the timing): stepping
    // one state thousands of times would let the drag decay velocities into subnormal floats,
    // which no real particle (seconds of life) reaches and which slow any float loop.
    g.bench_function("particle_update_and_pack", |b| {
        b.iter_batched_ref(
            || state.clone(),
            |s| {
                s.step(&e, &at, DT);
                out.clear();
                s.write_instances(&e, &mut out);
                black_box(out.len())
            },
            BatchSize::LargeInput,
        )
    });
    g.bench_function("plain_loop_floor", |b| {
        b.iter_batched_ref(
            || flat.clone(),
            |f| {
                floor_step(f, &e, &mut flat_out);
                black_box(flat_out.len())
            },
            BatchSize::LargeInput,
        )
    });
    g.bench_function("sort_10k_alpha_sprites", |b| b.iter(|| sort(&mut batches)));
    g.finish();

    // Medians of our own, interleaved in the same run, so the ratio compares like with like.
    let runs = 101;
    let mut engine_times = Vec::with_capacity(runs);
    let mut floor_times = Vec::with_capacity(runs);
    for _ in 0..runs {
        let mut s = state.clone();
        let start = Instant::now();
        s.step(&e, &at, DT);
        out.clear();
        s.write_instances(&e, &mut out);
        black_box(out.len());
        engine_times.push(start.elapsed());
        let mut f = flat.clone();
        let start = Instant::now();
        floor_step(&mut f, &e, &mut flat_out);
        black_box(flat_out.len());
        floor_times.push(start.elapsed());
    }
    engine_times.sort_unstable();
    floor_times.sort_unstable();
    let (engine, floor) = (engine_times[runs / 2], floor_times[runs / 2]);
    let sorted = median(|| sort(&mut batches), runs);
    let per_particle = engine.as_secs_f64() * 1e9 / PARTICLES as f64;
    let ratio = engine.as_secs_f64() / floor.as_secs_f64();
    println!(
        "median particle_update_and_pack {engine:?} ({per_particle:.1} ns/particle, {runs} runs)"
    );
    println!("median plain_loop_floor         {floor:?}");
    println!("median sort_10k_alpha_sprites   {sorted:?}");
    let verdict = |ok: bool| if ok { "met" } else { "MISSED" };
    println!(
        "update+pack: {per_particle:.1} ns/particle (target <= 25: {}); engine / floor: {ratio:.2}x (target <= 3x: {}); sort 10k <= 1 ms: {}",
        verdict(per_particle <= 25.0),
        verdict(ratio <= 3.0),
        verdict(sorted <= Duration::from_millis(1))
    );
}
