//! The linear sweep of step 3: when the changed tops own a large share of all children, every
//! child is visited table by table, in storage order, instead of being looked up; a large
//! table is cut into row ranges ([`ChildRows`]) shared out over the pool's threads.
use super::{
    ChildQuery,
    state::{FreshWorld, fresh_world},
    walk::Work,
};
use crate::transform::{GlobalTransform, Transform};
use bevy_ecs::{
    change_detection::{ContiguousMut, Tick},
    entity::Entity,
    hierarchy::ChildOf,
};
use bevy_tasks::TaskPool;
use glam::Affine3A;
use std::panic::Location;
use std::sync::{Mutex, PoisonError};

/// Rows of a children table a thread sweeps at a time...
const SWEEP_ROWS_PER_CHUNK: usize = 2048;
/// ...when the table has at least this many rows; a smaller one is swept on the calling thread.
const SWEEP_PARALLEL_MIN_ROWS: usize = 8192;

/// Writes every child whose parent is in `fresh` this run, visiting the children table by
/// table as slices (no per-entity lookup), and sets the change tick of each row written in the
/// same pass; children with children of their own are queued in `work`. A large table is cut
/// into row ranges that the calling thread and `pool.thread_num() - 1` pool threads take in
/// turn (so the sweep never has more threads than the pool, whichever thread calls it).
pub(super) fn sweep_children(
    fresh: &[FreshWorld],
    run: u32,
    children: &mut ChildQuery,
    work: &mut Vec<Work>,
    pool: &TaskPool,
) {
    let helpers = pool.thread_num().saturating_sub(1);
    if let Ok(tables) = children.contiguous_iter_mut() {
        for (entities, transforms, globals, child_ofs, has_children) in tables {
            // Change ticks are set for the rows written, not for the whole table.
            // (`GlobalTransform` keeps no summary tick, so there is none to update.)
            let (globals, mut ticks) = ContiguousMut::bypass_change_detection_split(globals);
            let this_run = ticks.this_run();
            let rows = entities
                .len()
                .min(transforms.len())
                .min(globals.len())
                .min(child_ofs.len());
            let changed = ticks.changed_mut();
            let rows_len = rows.min(changed.len());
            let rows = ChildRows {
                entities: &entities[..rows_len],
                transforms: &transforms[..rows_len],
                globals: &mut globals[..rows_len],
                child_ofs: &child_ofs[..rows_len],
                ticks: &mut changed[..rows_len],
                this_run,
                has_children,
            };
            if rows_len >= SWEEP_PARALLEL_MIN_ROWS && helpers > 0 {
                let chunks = Mutex::new(rows.chunks(SWEEP_ROWS_PER_CHUNK));
                let take = |below: &mut Vec<Work>| {
                    loop {
                        let next = chunks.lock().unwrap_or_else(PoisonError::into_inner).next();
                        let Some(chunk) = next else { break };
                        chunk.sweep(fresh, run, below);
                    }
                };
                let below = pool.scope(|scope| {
                    for _ in 0..helpers {
                        scope.spawn(async {
                            let mut below = Vec::new();
                            take(&mut below);
                            below
                        });
                    }
                    take(work);
                });
                work.extend(below.into_iter().flatten());
            } else {
                rows.sweep(fresh, run, work);
            }
            // Only with bevy_ecs's `track_location`: the rows written are those of a fresh
            // parent, as in the sweep.
            if let Some(callers) = ticks.changed_by_mut().into_option() {
                for (caller, child_of) in callers.iter_mut().zip(child_ofs) {
                    if fresh_world(fresh, run, child_of.parent()).is_some() {
                        *caller = Location::caller();
                    }
                }
            }
        }
        return;
    }
    // Not table-stored (never the case for these components): one entity at a time.
    let mut last: Option<(Entity, Option<Affine3A>)> = None;
    for (child, transform, mut global, child_of, has_children) in children {
        let Some(parent_world) = cached_fresh_world(fresh, run, &mut last, child_of.parent())
        else {
            continue;
        };
        let world = parent_world * transform.to_affine();
        *global = GlobalTransform::from_affine(world);
        if has_children {
            work.push(Work::Below(child, world));
        }
    }
}

/// Rows of one children table (all slices the same length) for [`sweep_children`].
struct ChildRows<'a> {
    entities: &'a [Entity],
    transforms: &'a [Transform],
    globals: &'a mut [GlobalTransform],
    child_ofs: &'a [ChildOf],
    /// The `GlobalTransform` change ticks: set to `this_run` for each row written.
    ticks: &'a mut [Tick],
    this_run: Tick,
    has_children: bool,
}

impl<'a> ChildRows<'a> {
    /// Consecutive row ranges of at most `size` rows.
    fn chunks(self, size: usize) -> impl Iterator<Item = ChildRows<'a>> {
        let (has_children, this_run) = (self.has_children, self.this_run);
        self.entities
            .chunks(size)
            .zip(self.transforms.chunks(size))
            .zip(self.globals.chunks_mut(size))
            .zip(self.child_ofs.chunks(size))
            .zip(self.ticks.chunks_mut(size))
            .map(
                move |((((entities, transforms), globals), child_ofs), ticks)| ChildRows {
                    entities,
                    transforms,
                    globals,
                    child_ofs,
                    ticks,
                    this_run,
                    has_children,
                },
            )
    }

    /// Writes the rows whose parent is fresh (value and change tick); those with children go
    /// to `below`.
    fn sweep(self, fresh: &[FreshWorld], run: u32, below: &mut Vec<Work>) {
        // Children of one parent are usually stored side by side: remember the last parent.
        let mut last = None;
        let this_run = self.this_run;
        let rows = self
            .transforms
            .iter()
            .zip(self.globals.iter_mut())
            .zip(self.child_ofs)
            .zip(self.ticks.iter_mut());
        if !self.has_children {
            // Leaves (the bulk of a wide hierarchy): the entity column is not even read.
            for (((transform, global), child_of), tick) in rows {
                if let Some(parent_world) =
                    cached_fresh_world(fresh, run, &mut last, child_of.parent())
                {
                    *global = GlobalTransform::from_affine(parent_world * transform.to_affine());
                    *tick = this_run;
                }
            }
            return;
        }
        for ((((transform, global), child_of), tick), &entity) in rows.zip(self.entities) {
            let Some(parent_world) = cached_fresh_world(fresh, run, &mut last, child_of.parent())
            else {
                continue;
            };
            let world = parent_world * transform.to_affine();
            *global = GlobalTransform::from_affine(world);
            *tick = this_run;
            below.push(Work::Below(entity, world));
        }
    }
}

/// [`fresh_world`] through a one-entry cache of the last parent looked up.
#[inline]
fn cached_fresh_world(
    fresh: &[FreshWorld],
    run: u32,
    last: &mut Option<(Entity, Option<Affine3A>)>,
    parent: Entity,
) -> Option<Affine3A> {
    match *last {
        Some((p, world)) if p == parent => world,
        _ => {
            let world = fresh_world(fresh, run, parent);
            *last = Some((parent, world));
            world
        }
    }
}
