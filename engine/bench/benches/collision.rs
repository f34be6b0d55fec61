//! One collision step of a combat scene: 1,000 enemies (radius ~1) in a ring 50–500 units
//! around the player, and 5,000 projectiles (radius 0.05, 1,000 units/s, swept over a 1/60 s
//! step) fired from near the player at the enemies. The engine's sort-and-sweep
//! (`PairFinder`, buffers reused as the collision system reuses them) against all pairs
//! (`find_pairs_brute_force`) on the same bodies, in the same run; both must find the same
//! contacts. Targets: one step <= 1 ms, >= 20x faster than all pairs.
//!
//! `cargo bench -p engine-bench --bench collision`

use std::hint::black_box;
use std::time::Duration;

use criterion::Criterion;
use engine::collision::{Body, CollisionLayers, PairFinder, find_pairs_brute_force};
use engine_bench::median;
use glam::Vec3;

const PLAYER: CollisionLayers = CollisionLayers::new(1 << 0, (1 << 1) | (1 << 3));
const ENEMY: CollisionLayers = CollisionLayers::new(1 << 1, (1 << 0) | (1 << 2) | (1 << 1));
const PROJECTILE: CollisionLayers = CollisionLayers::new(1 << 2, 1 << 1);
const ENEMIES: usize = 1_000;
const PROJECTILES: usize = 5_000;
const STEP_SECS: f32 = 1.0 / 60.0;

/// SplitMix64 with a fixed seed: the same scene every run.
struct Rng(u64);

impl Rng {
    fn unit(&mut self) -> f32 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 24) as f32
    }

    fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.unit()
    }
}

fn scene() -> Vec<Body> {
    let mut rng = Rng(0xC011_1DE5);
    let mut bodies = Vec::with_capacity(1 + ENEMIES + PROJECTILES);
    bodies.push(Body::at_rest(0, Vec3::ZERO, 1.5, PLAYER));
    let mut enemies = Vec::with_capacity(ENEMIES);
    for i in 0..ENEMIES {
        let angle = rng.range(0.0, std::f32::consts::TAU);
        let distance = rng.range(50.0, 500.0);
        let start = Vec3::new(
            angle.cos() * distance,
            rng.range(-25.0, 25.0),
            angle.sin() * distance,
        );
        // Closing in on the player at 20 units/s.
        let end = start - start.normalize() * 20.0 * STEP_SECS;
        enemies.push(start);
        bodies.push(Body::swept(
            1 + i as u64,
            start,
            end,
            rng.range(0.8, 1.2),
            ENEMY,
        ));
    }
    for i in 0..PROJECTILES {
        // Aimed at an enemy with up to ~1.5 degrees of spread, somewhere along its flight.
        let target = enemies[(rng.unit() * ENEMIES as f32) as usize % ENEMIES];
        let jitter = Vec3::new(
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
        );
        let direction = (target.normalize() + jitter * 0.025).normalize();
        let start = direction * rng.range(2.0, 520.0);
        let end = start + direction * 1000.0 * STEP_SECS;
        bodies.push(Body::swept(
            (1 + ENEMIES + i) as u64,
            start,
            end,
            0.05,
            PROJECTILE,
        ));
    }
    bodies
}

fn main() {
    let bodies = scene();
    let mut finder = PairFinder::new();
    let mut contacts = Vec::new();
    finder.find_pairs_into(&bodies, &mut contacts);
    let reference = find_pairs_brute_force(&bodies);
    assert_eq!(
        contacts, reference,
        "sort-and-sweep and all pairs must find the same contacts"
    );
    println!(
        "{} bodies ({ENEMIES} enemies, {PROJECTILES} projectiles, the player): {} contacts",
        bodies.len(),
        contacts.len()
    );

    let mut c = Criterion::default().configure_from_args();
    let mut g = c.benchmark_group("collision");
    g.sample_size(20);
    g.measurement_time(Duration::from_secs(5));
    g.bench_function("sort_and_sweep", |b| {
        b.iter(|| {
            finder.find_pairs_into(black_box(&bodies), &mut contacts);
            black_box(contacts.len())
        })
    });
    g.sample_size(10);
    g.measurement_time(Duration::from_secs(10));
    g.bench_function("all_pairs", |b| {
        b.iter(|| black_box(find_pairs_brute_force(black_box(&bodies)).len()))
    });
    g.finish();

    // Medians of our own, so the ratio is printed from the same run.
    let sweep = median(
        || {
            finder.find_pairs_into(black_box(&bodies), &mut contacts);
            black_box(contacts.len());
        },
        101,
    );
    let all = median(
        || {
            black_box(find_pairs_brute_force(black_box(&bodies)).len());
        },
        11,
    );
    let ratio = all.as_secs_f64() / sweep.as_secs_f64();
    println!("median sort_and_sweep  {sweep:?} (101 runs)");
    println!("median all_pairs       {all:?} (11 runs)");
    println!(
        "all pairs / sort-and-sweep: {ratio:.1}x (target >= 20x: {}); step <= 1 ms: {}",
        if ratio >= 20.0 { "met" } else { "MISSED" },
        if sweep <= Duration::from_millis(1) {
            "met"
        } else {
            "MISSED"
        }
    );
}
