//! Transform propagation: the engine's `propagate_transforms` against bevy_transform 0.20
//! (parallel, static-scene optimisation on, as Bevy users get it) on identical hierarchies,
//! plus a plain-array floor. Only the propagation itself is timed; moving the entities and
//! clearing trackers happen outside the timer.
//!
//! Run: `cargo bench -p engine-bench --bench transform`
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use std::{
    hint::black_box,
    time::{Duration, Instant},
};

/// A hierarchy as parent indices; parents come before their children.
struct Shape {
    parents: Vec<Option<usize>>,
    /// Entities moved every frame.
    moved: Vec<usize>,
}

fn roots_with_children(roots: usize, children: usize, moved_roots: usize) -> Shape {
    let mut parents = Vec::with_capacity(roots * (children + 1));
    let mut root_ids = Vec::with_capacity(roots);
    for _ in 0..roots {
        let root = parents.len();
        root_ids.push(root);
        parents.push(None);
        parents.extend(std::iter::repeat_n(Some(root), children));
    }
    let step = roots / moved_roots.max(1);
    let moved = root_ids
        .iter()
        .copied()
        .step_by(step.max(1))
        .take(moved_roots)
        .collect();
    Shape { parents, moved }
}

fn chain(depth: usize) -> Shape {
    let parents = (0..depth).map(|i| i.checked_sub(1)).collect();
    Shape {
        parents,
        moved: vec![0],
    }
}

fn flat(count: usize) -> Shape {
    Shape {
        parents: vec![None; count],
        moved: (0..count).collect(),
    }
}

/// A local transform for entity `i`, varied so no work can be skipped.
fn local(i: usize) -> ([f32; 3], [f32; 4], [f32; 3]) {
    let f = i as f32;
    let q = glam::Quat::from_rotation_y(f * 0.01) * glam::Quat::from_rotation_x(f * 0.003);
    (
        [f.sin(), 0.5, f.cos()],
        q.to_array(),
        [1.0 + (f * 0.1).sin() * 0.01; 3],
    )
}

fn time_frames(iters: u64, mut frame: impl FnMut(u64) -> Duration) -> Duration {
    (0..iters).map(&mut frame).sum()
}

mod ours {
    use super::*;
    use bevy_ecs::{hierarchy::ChildOf, prelude::*, schedule::SingleThreadedExecutor};
    use engine::transform::{Transform, propagate_transforms};
    use glam::{Quat, Vec3};

    pub struct Bench {
        world: World,
        schedule: Schedule,
        ids: Vec<Entity>,
        moved: Vec<Entity>,
    }

    impl Bench {
        pub fn new(shape: &Shape) -> Self {
            let mut world = World::new();
            let mut ids: Vec<Entity> = Vec::with_capacity(shape.parents.len());
            for (i, parent) in shape.parents.iter().enumerate() {
                let (t, r, s) = local(i);
                let transform = Transform {
                    translation: Vec3::from_array(t),
                    rotation: Quat::from_array(r),
                    scale: Vec3::from_array(s),
                };
                let id = match parent {
                    Some(p) => world.spawn((transform, ChildOf(ids[*p]))).id(),
                    None => world.spawn(transform).id(),
                };
                ids.push(id);
            }
            let mut schedule = Schedule::default();
            schedule.set_executor(SingleThreadedExecutor::new());
            schedule.add_systems(propagate_transforms);
            let mut bench = Self {
                world,
                schedule,
                moved: shape.moved.iter().map(|&i| ids[i]).collect(),
                ids,
            };
            bench.frame(0); // first run computes everything
            bench
        }

        pub fn frame(&mut self, n: u64) -> Duration {
            for &e in &self.moved {
                if let Some(mut t) = self.world.get_mut::<Transform>(e) {
                    t.translation.y = (n % 64) as f32;
                }
            }
            let start = Instant::now();
            self.schedule.run(&mut self.world);
            let elapsed = start.elapsed();
            self.world.clear_trackers();
            elapsed
        }

        /// World matrices in spawn order, as column arrays.
        pub fn worlds(&self) -> Vec<[f32; 16]> {
            self.ids
                .iter()
                .map(|&e| {
                    self.world
                        .get::<engine::transform::GlobalTransform>(e)
                        .map_or([f32::NAN; 16], |g| g.to_matrix().to_cols_array())
                })
                .collect()
        }
    }
}

mod bevy {
    use super::*;
    use bevy_ecs::{hierarchy::ChildOf, prelude::*, schedule::SingleThreadedExecutor};
    use bevy_tasks::{ComputeTaskPool, TaskPool};
    use bevy_transform::{
        components::Transform,
        systems::{
            StaticTransformOptimizations, mark_dirty_trees, propagate_parent_transforms,
            sync_simple_transforms,
        },
    };

    pub struct Bench {
        world: World,
        schedule: Schedule,
        ids: Vec<Entity>,
        moved: Vec<Entity>,
    }

    impl Bench {
        pub fn new(shape: &Shape) -> Self {
            ComputeTaskPool::get_or_init(TaskPool::default);
            let mut world = World::new();
            world.init_resource::<StaticTransformOptimizations>();
            let mut ids: Vec<Entity> = Vec::with_capacity(shape.parents.len());
            for (i, parent) in shape.parents.iter().enumerate() {
                let (t, r, s) = local(i);
                // bevy_transform uses glam 0.33: convert through arrays.
                let transform = Transform {
                    translation: bevy_math::Vec3::from_array(t),
                    rotation: bevy_math::Quat::from_array(r),
                    scale: bevy_math::Vec3::from_array(s),
                };
                let id = match parent {
                    Some(p) => world.spawn((transform, ChildOf(ids[*p]))).id(),
                    None => world.spawn(transform).id(),
                };
                ids.push(id);
            }
            let mut schedule = Schedule::default();
            schedule.set_executor(SingleThreadedExecutor::new());
            // Exactly bevy_transform's TransformPlugin chain.
            schedule.add_systems(
                (
                    mark_dirty_trees,
                    propagate_parent_transforms,
                    sync_simple_transforms,
                )
                    .chain(),
            );
            let mut bench = Self {
                world,
                schedule,
                moved: shape.moved.iter().map(|&i| ids[i]).collect(),
                ids,
            };
            bench.frame(0);
            bench
        }

        pub fn frame(&mut self, n: u64) -> Duration {
            for &e in &self.moved {
                if let Some(mut t) = self.world.get_mut::<Transform>(e) {
                    t.translation.y = (n % 64) as f32;
                }
            }
            let start = Instant::now();
            self.schedule.run(&mut self.world);
            let elapsed = start.elapsed();
            self.world.clear_trackers();
            elapsed
        }

        /// World matrices in spawn order, as column arrays.
        pub fn worlds(&self) -> Vec<[f32; 16]> {
            self.ids
                .iter()
                .map(|&e| {
                    self.world
                        .get::<bevy_transform::components::GlobalTransform>(e)
                        .map_or([f32::NAN; 16], |g| g.to_matrix().to_cols_array())
                })
                .collect()
        }
    }
}

/// The floor: the same hierarchy in plain arrays, parents before children, every entity
/// recomputed from precomputed parent indices.
mod floor {
    use super::*;
    use engine::transform::Transform;
    use glam::{Affine3A, Quat, Vec3};

    pub struct Bench {
        locals: Vec<Transform>,
        parents: Vec<u32>,
        worlds: Vec<Affine3A>,
        moved: Vec<usize>,
    }

    impl Bench {
        pub fn new(shape: &Shape) -> Self {
            let locals = (0..shape.parents.len())
                .map(|i| {
                    let (t, r, s) = local(i);
                    Transform {
                        translation: Vec3::from_array(t),
                        rotation: Quat::from_array(r),
                        scale: Vec3::from_array(s),
                    }
                })
                .collect();
            let parents = shape
                .parents
                .iter()
                .map(|p| p.map_or(u32::MAX, |p| p as u32))
                .collect();
            Self {
                locals,
                parents,
                worlds: vec![Affine3A::IDENTITY; shape.parents.len()],
                moved: shape.moved.clone(),
            }
        }

        pub fn frame(&mut self, n: u64) -> Duration {
            for &i in &self.moved {
                self.locals[i].translation.y = (n % 64) as f32;
            }
            let start = Instant::now();
            for i in 0..self.locals.len() {
                let local = self.locals[i].to_affine();
                let parent = self.parents[i];
                self.worlds[i] = if parent == u32::MAX {
                    local
                } else {
                    self.worlds[parent as usize] * local
                };
            }
            black_box(&self.worlds);
            start.elapsed()
        }
    }
}

fn propagation(c: &mut Criterion) {
    let cases: [(&str, Shape, bool); 5] = [
        (
            "a_1000x100_all_roots_moved",
            roots_with_children(1000, 100, 1000),
            true,
        ),
        (
            "b_1000x100_10_roots_moved",
            roots_with_children(1000, 100, 10),
            false,
        ),
        (
            "c_1000x100_static",
            roots_with_children(1000, 100, 0),
            false,
        ),
        ("d_chain_10000_root_moved", chain(10_000), false),
        ("e_flat_100000_all_moved", flat(100_000), false),
    ];
    for (name, shape, with_floor) in &cases {
        let mut group = c.benchmark_group(format!("propagate/{name}"));
        group.sample_size(30);
        group.warm_up_time(Duration::from_secs(1));
        group.measurement_time(Duration::from_secs(3));
        {
            // Same hierarchy, same answer, before anything is timed.
            let (mut ours, mut bevy) = (ours::Bench::new(shape), bevy::Bench::new(shape));
            ours.frame(7);
            bevy.frame(7);
            let (a, b) = (ours.worlds(), bevy.worlds());
            let worst = a
                .iter()
                .zip(&b)
                .flat_map(|(x, y)| x.iter().zip(y).map(|(p, q)| (p - q).abs()))
                .fold(0.0f32, f32::max);
            assert!(
                worst < 1e-3,
                "{name}: engine and bevy_transform disagree by {worst}"
            );
        }
        {
            let mut b = ours::Bench::new(shape);
            let mut n = 1;
            group.bench_function(BenchmarkId::from_parameter("engine"), |bencher| {
                bencher.iter_custom(|iters| {
                    time_frames(iters, |_| {
                        n += 1;
                        b.frame(n)
                    })
                })
            });
        }
        {
            let mut b = bevy::Bench::new(shape);
            let mut n = 1;
            group.bench_function(BenchmarkId::from_parameter("bevy_transform"), |bencher| {
                bencher.iter_custom(|iters| {
                    time_frames(iters, |_| {
                        n += 1;
                        b.frame(n)
                    })
                })
            });
        }
        if *with_floor {
            let mut b = floor::Bench::new(shape);
            let mut n = 1;
            group.bench_function(BenchmarkId::from_parameter("floor"), |bencher| {
                bencher.iter_custom(|iters| {
                    time_frames(iters, |_| {
                        n += 1;
                        b.frame(n)
                    })
                })
            });
        }
        group.finish();
    }
}

criterion_group!(benches, propagation);
criterion_main!(benches);
