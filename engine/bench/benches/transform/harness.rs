//! The propagation harness shared by the transform benchmark and its correctness test: the
//! hierarchies, the engine's world and bevy_transform's world spawned identically from them,
//! the frame loops (which executor runs the systems, whether trackers are cleared between
//! frames) and a plain-array floor.
//!
//! A frame moves the shape's moved entities (translation and rotation, outside the timer),
//! then runs the propagation schedule (timed), then, in the `clear_trackers` loop, clears the
//! world's trackers as the engine's `App` does at the end of a frame.
#![allow(dead_code)] // the bench and the test each use part of it

use std::time::{Duration, Instant};

/// A hierarchy as parent indices; parents come before their children, and entities are
/// spawned in index order.
#[derive(Debug, Clone)]
pub struct Shape {
    pub parents: Vec<Option<usize>>,
    /// Entities moved every frame.
    pub moved: Vec<usize>,
}

impl Shape {
    /// How many world matrices a frame must write: the moved entities and everything below
    /// them, each once.
    pub fn recomputed(&self) -> usize {
        let mut dirty = vec![false; self.parents.len()];
        for &i in &self.moved {
            dirty[i] = true;
        }
        for i in 0..self.parents.len() {
            if let Some(p) = self.parents[i] {
                dirty[i] |= dirty[p];
            }
        }
        dirty.iter().filter(|&&d| d).count()
    }
}

/// `roots` roots, each followed by its `children` children (the order `ChildOf` spawning
/// per root produces); `moved_roots` of them, spread evenly, move every frame.
pub fn roots_with_children(roots: usize, children: usize, moved_roots: usize) -> Shape {
    let mut parents = Vec::with_capacity(roots * (children + 1));
    let mut root_ids = Vec::with_capacity(roots);
    for _ in 0..roots {
        let root = parents.len();
        root_ids.push(root);
        parents.push(None);
        parents.extend(std::iter::repeat_n(Some(root), children));
    }
    Shape {
        moved: spread(&root_ids, moved_roots),
        parents,
    }
}

/// The same hierarchy spawned level by level: every root first, then the first child of each
/// root, then the second, ... so siblings are far apart in storage.
pub fn roots_with_children_interleaved(roots: usize, children: usize, moved_roots: usize) -> Shape {
    let mut parents: Vec<Option<usize>> = vec![None; roots];
    for _ in 0..children {
        parents.extend((0..roots).map(Some));
    }
    let root_ids: Vec<usize> = (0..roots).collect();
    Shape {
        moved: spread(&root_ids, moved_roots),
        parents,
    }
}

fn spread(ids: &[usize], count: usize) -> Vec<usize> {
    if count == 0 {
        return Vec::new();
    }
    let step = (ids.len() / count).max(1);
    ids.iter().copied().step_by(step).take(count).collect()
}

/// One root, moved, with a chain of `depth - 1` descendants.
pub fn chain(depth: usize) -> Shape {
    Shape {
        parents: (0..depth).map(|i| i.checked_sub(1)).collect(),
        moved: vec![0],
    }
}

/// `count` entities with neither parent nor children, all moved.
pub fn flat(count: usize) -> Shape {
    Shape {
        parents: vec![None; count],
        moved: (0..count).collect(),
    }
}

/// One moved root with `mid` children, each with `leaves` children: wide below, narrow at
/// the top.
pub fn narrow_top(mid: usize, leaves: usize) -> Shape {
    let mut parents = vec![None];
    for _ in 0..mid {
        let m = parents.len();
        parents.push(Some(0));
        parents.extend(std::iter::repeat_n(Some(m), leaves));
    }
    Shape {
        parents,
        moved: vec![0],
    }
}

/// A local transform for entity `i`, varied (translation, rotation and a slight scale) so no
/// work can be skipped.
pub fn local(i: usize) -> ([f32; 3], [f32; 4], [f32; 3]) {
    let f = i as f32;
    let q = glam::Quat::from_rotation_y(f * 0.01) * glam::Quat::from_rotation_x(f * 0.003);
    (
        [f.sin(), 0.5, f.cos()],
        q.to_array(),
        [1.0 + (f * 0.1).sin() * 0.01; 3],
    )
}

/// What a moved entity becomes in frame `n`: its translation and rotation both change.
pub fn moved_local(i: usize, n: u64) -> ([f32; 3], [f32; 4], [f32; 3]) {
    let (mut t, _, s) = local(i);
    t[1] = (n % 64) as f32;
    let q =
        glam::Quat::from_rotation_y((n % 360) as f32 * 0.0174) * glam::Quat::from_rotation_z(0.2);
    (t, q.to_array(), s)
}

/// Which bevy_ecs executor runs the propagation schedule.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Executor {
    /// `SingleThreadedExecutor`: the system runs on the calling thread (the engine's `App`).
    Single,
    /// `MultiThreadedExecutor`, bevy_ecs's default with `multi_threaded`: the system runs on a
    /// `ComputeTaskPool` thread.
    Multi,
}

/// How frames are run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Frames {
    pub executor: Executor,
    /// `World::clear_trackers` after every frame (as the engine's `App` does) or never.
    pub clear_trackers: bool,
}

impl Frames {
    /// All four frame loops.
    pub const ALL: [Frames; 4] = [
        Frames {
            executor: Executor::Single,
            clear_trackers: true,
        },
        Frames {
            executor: Executor::Single,
            clear_trackers: false,
        },
        Frames {
            executor: Executor::Multi,
            clear_trackers: true,
        },
        Frames {
            executor: Executor::Multi,
            clear_trackers: false,
        },
    ];

    /// A short name: `st_clear`, `st_keep`, `mt_clear`, `mt_keep`.
    pub fn name(self) -> &'static str {
        match (self.executor, self.clear_trackers) {
            (Executor::Single, true) => "st_clear",
            (Executor::Single, false) => "st_keep",
            (Executor::Multi, true) => "mt_clear",
            (Executor::Multi, false) => "mt_keep",
        }
    }

    fn schedule(self) -> bevy_ecs::schedule::Schedule {
        use bevy_ecs::schedule::{MultiThreadedExecutor, Schedule, SingleThreadedExecutor};
        let mut schedule = Schedule::default();
        match self.executor {
            Executor::Single => schedule.set_executor(SingleThreadedExecutor::new()),
            Executor::Multi => schedule.set_executor(MultiThreadedExecutor::new()),
        };
        schedule
    }
}

/// Both implementations behind one interface.
pub trait Propagation {
    fn new(shape: &Shape, frames: Frames) -> Self;
    /// Moves the moved entities for frame `n`, then times one run of the propagation.
    fn frame(&mut self, n: u64) -> Duration;
    /// World matrices in spawn order, as column arrays.
    fn worlds(&self) -> Vec<[f32; 16]>;
    /// How many `GlobalTransform`s the last [`frame`](Propagation::frame) wrote (their change
    /// tick is from that frame's schedule run): what proves both sides did the same work.
    fn written_in_last_frame(&mut self) -> usize;
}

/// The number of `C` components whose change tick is newer than `before`, the world's change
/// tick read just before a schedule run.
fn written_since<C: bevy_ecs::component::Component>(
    world: &mut bevy_ecs::world::World,
    before: bevy_ecs::change_detection::Tick,
) -> usize {
    use bevy_ecs::change_detection::{DetectChanges, Ref, Tick};
    let now = world.read_change_tick();
    let last_run = Tick::new(before.get().wrapping_sub(1));
    let mut query = world.query::<Ref<C>>();
    query
        .iter(world)
        .filter(|c| c.last_changed().is_newer_than(last_run, now))
        .count()
}

/// The engine: `engine::transform::propagate_transforms`, alone in its schedule.
pub mod ours {
    use super::*;
    use bevy_ecs::{hierarchy::ChildOf, prelude::*};
    use engine::transform::{GlobalTransform, Transform, propagate_transforms};
    use glam::{Quat, Vec3};

    pub struct Bench {
        world: World,
        schedule: Schedule,
        ids: Vec<Entity>,
        moved: Vec<(usize, Entity)>,
        clear_trackers: bool,
        /// The world's change tick just before the last frame's schedule run.
        before: bevy_ecs::change_detection::Tick,
    }

    fn transform((t, r, s): ([f32; 3], [f32; 4], [f32; 3])) -> Transform {
        Transform {
            translation: Vec3::from_array(t),
            rotation: Quat::from_array(r),
            scale: Vec3::from_array(s),
        }
    }

    impl Propagation for Bench {
        fn new(shape: &Shape, frames: Frames) -> Self {
            bevy_tasks::ComputeTaskPool::get_or_init(bevy_tasks::TaskPool::default);
            let mut world = World::new();
            let mut ids: Vec<Entity> = Vec::with_capacity(shape.parents.len());
            for (i, parent) in shape.parents.iter().enumerate() {
                let local = transform(local(i));
                let id = match parent {
                    Some(p) => world.spawn((local, ChildOf(ids[*p]))).id(),
                    None => world.spawn(local).id(),
                };
                ids.push(id);
            }
            let mut schedule = frames.schedule();
            schedule.add_systems(propagate_transforms);
            let mut bench = Self {
                world,
                schedule,
                moved: shape.moved.iter().map(|&i| (i, ids[i])).collect(),
                ids,
                clear_trackers: frames.clear_trackers,
                before: bevy_ecs::change_detection::Tick::new(0),
            };
            bench.frame(0); // the first run computes everything
            bench
        }

        fn frame(&mut self, n: u64) -> Duration {
            for &(i, e) in &self.moved {
                if let Some(mut t) = self.world.get_mut::<Transform>(e) {
                    *t = transform(moved_local(i, n));
                }
            }
            self.before = self.world.change_tick();
            let start = Instant::now();
            self.schedule.run(&mut self.world);
            let elapsed = start.elapsed();
            if self.clear_trackers {
                self.world.clear_trackers();
            }
            elapsed
        }

        fn worlds(&self) -> Vec<[f32; 16]> {
            self.ids
                .iter()
                .map(|&e| {
                    self.world
                        .get::<GlobalTransform>(e)
                        .map_or([f32::NAN; 16], |g| g.to_matrix().to_cols_array())
                })
                .collect()
        }

        fn written_in_last_frame(&mut self) -> usize {
            written_since::<GlobalTransform>(&mut self.world, self.before)
        }
    }
}

/// bevy_transform 0.20 with `multi_threaded` (its `par_iter`s are parallel) and the
/// static-scene optimisation on, its `TransformPlugin` chain in one schedule.
pub mod bevy {
    use super::*;
    use bevy_ecs::{hierarchy::ChildOf, prelude::*};
    use bevy_transform::{
        components::{GlobalTransform, Transform},
        systems::{
            StaticTransformOptimizations, mark_dirty_trees, propagate_parent_transforms,
            sync_simple_transforms,
        },
    };

    pub struct Bench {
        world: World,
        schedule: Schedule,
        ids: Vec<Entity>,
        moved: Vec<(usize, Entity)>,
        clear_trackers: bool,
        /// The world's change tick just before the last frame's schedule run.
        before: bevy_ecs::change_detection::Tick,
    }

    /// bevy_transform uses glam 0.33: values cross through arrays.
    fn transform((t, r, s): ([f32; 3], [f32; 4], [f32; 3])) -> Transform {
        Transform {
            translation: bevy_math::Vec3::from_array(t),
            rotation: bevy_math::Quat::from_array(r),
            scale: bevy_math::Vec3::from_array(s),
        }
    }

    impl Propagation for Bench {
        fn new(shape: &Shape, frames: Frames) -> Self {
            bevy_tasks::ComputeTaskPool::get_or_init(bevy_tasks::TaskPool::default);
            let mut world = World::new();
            world.insert_resource(StaticTransformOptimizations::Enabled);
            let mut ids: Vec<Entity> = Vec::with_capacity(shape.parents.len());
            for (i, parent) in shape.parents.iter().enumerate() {
                let local = transform(local(i));
                let id = match parent {
                    Some(p) => world.spawn((local, ChildOf(ids[*p]))).id(),
                    None => world.spawn(local).id(),
                };
                ids.push(id);
            }
            let mut schedule = frames.schedule();
            // Exactly bevy_transform's `TransformPlugin` chain.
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
                moved: shape.moved.iter().map(|&i| (i, ids[i])).collect(),
                ids,
                clear_trackers: frames.clear_trackers,
                before: bevy_ecs::change_detection::Tick::new(0),
            };
            bench.frame(0);
            bench
        }

        fn frame(&mut self, n: u64) -> Duration {
            for &(i, e) in &self.moved {
                if let Some(mut t) = self.world.get_mut::<Transform>(e) {
                    *t = transform(moved_local(i, n));
                }
            }
            self.before = self.world.change_tick();
            let start = Instant::now();
            self.schedule.run(&mut self.world);
            let elapsed = start.elapsed();
            if self.clear_trackers {
                self.world.clear_trackers();
            }
            elapsed
        }

        fn worlds(&self) -> Vec<[f32; 16]> {
            self.ids
                .iter()
                .map(|&e| {
                    self.world
                        .get::<GlobalTransform>(e)
                        .map_or([f32::NAN; 16], |g| g.to_matrix().to_cols_array())
                })
                .collect()
        }

        fn written_in_last_frame(&mut self) -> usize {
            written_since::<GlobalTransform>(&mut self.world, self.before)
        }
    }
}

/// The floor: the same hierarchy in plain arrays, parents before children, every entity
/// recomputed from precomputed parent indices.
pub mod floor {
    use super::*;
    use engine::transform::Transform;
    use glam::{Affine3A, Quat, Vec3};
    use std::hint::black_box;

    pub struct Bench {
        locals: Vec<Transform>,
        parents: Vec<u32>,
        worlds: Vec<Affine3A>,
        moved: Vec<usize>,
    }

    fn transform((t, r, s): ([f32; 3], [f32; 4], [f32; 3])) -> Transform {
        Transform {
            translation: Vec3::from_array(t),
            rotation: Quat::from_array(r),
            scale: Vec3::from_array(s),
        }
    }

    impl Bench {
        pub fn new(shape: &Shape) -> Self {
            Self {
                locals: (0..shape.parents.len())
                    .map(|i| transform(local(i)))
                    .collect(),
                parents: shape
                    .parents
                    .iter()
                    .map(|p| p.map_or(u32::MAX, |p| p as u32))
                    .collect(),
                worlds: vec![Affine3A::IDENTITY; shape.parents.len()],
                moved: shape.moved.clone(),
            }
        }

        pub fn frame(&mut self, n: u64) -> Duration {
            for &i in &self.moved {
                self.locals[i] = transform(moved_local(i, n));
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

/// The largest difference between two sets of world matrices, element by element; `None`
/// when their lengths differ or an element is NaN in one and not the other.
pub fn worst_difference(a: &[[f32; 16]], b: &[[f32; 16]]) -> Option<f32> {
    if a.len() != b.len() {
        return None;
    }
    let mut worst = 0.0f32;
    for (x, y) in a.iter().zip(b) {
        for (p, q) in x.iter().zip(y) {
            let d = (p - q).abs();
            if d.is_nan() {
                return None;
            }
            worst = worst.max(d);
        }
    }
    Some(worst)
}

/// Checks that both sides did the work of frame `n`: each wrote exactly the shape's
/// recomputed entities (the moved ones and everything below them).
pub fn check_written(
    shape: &Shape,
    ours: &mut impl Propagation,
    bevy: &mut impl Propagation,
    n: u64,
) -> Result<usize, String> {
    let expected = shape.recomputed();
    let (a, b) = (ours.written_in_last_frame(), bevy.written_in_last_frame());
    if a == expected && b == expected {
        Ok(expected)
    } else {
        Err(format!(
            "frame {n}: expected {expected} world matrices written on each side, \
             engine wrote {a}, bevy_transform {b}"
        ))
    }
}

/// Runs `frames` frames of both implementations on `shape` (with `frames` loop) and returns
/// the largest difference between their world matrices after each frame; an error if any
/// frame disagreed in length or NaN-ness, or if either side wrote other than the shape's
/// recomputed entities.
pub fn compare(shape: &Shape, loop_: Frames, frames: u64) -> Result<f32, String> {
    let mut ours = <ours::Bench as Propagation>::new(shape, loop_);
    let mut bevy = <bevy::Bench as Propagation>::new(shape, loop_);
    let differ = |n: u64| format!("frame {n}: lengths or NaNs differ");
    let mut worst = worst_difference(&ours.worlds(), &bevy.worlds()).ok_or_else(|| differ(0))?;
    for n in 1..=frames {
        ours.frame(n);
        bevy.frame(n);
        check_written(shape, &mut ours, &mut bevy, n)?;
        worst =
            worst.max(worst_difference(&ours.worlds(), &bevy.worlds()).ok_or_else(|| differ(n))?);
    }
    Ok(worst)
}
