//! Transform propagation.
mod state;
mod sweep;
#[cfg(test)]
mod tests;

use super::{GlobalTransform, Transform};
use bevy_ecs::{
    entity::Entity,
    hierarchy::{ChildOf, Children},
    lifecycle::RemovedComponents,
    query::{Changed, Has, Or, With, Without},
    system::{Local, ParamSet, Query},
};
use bevy_tasks::{ComputeTaskPool, TaskPool};
use glam::Affine3A;
use state::PropagationState;
use std::sync::atomic::{AtomicUsize, Ordering};
use sweep::sweep_children;

/// Entities in a hierarchy whose `Transform` changed.
type ChangedInHierarchy<'w, 's> =
    Query<'w, 's, Entity, (Changed<Transform>, Or<(With<ChildOf>, With<Children>)>)>;

/// Entities with no parent and no children: their world matrix is their local matrix.
type SimpleQuery<'w, 's> = Query<
    'w,
    's,
    (&'static Transform, &'static mut GlobalTransform),
    (Changed<Transform>, Without<ChildOf>, Without<Children>),
>;

/// Every transformed entity, with what the traversal needs.
type NodeQuery<'w, 's> = Query<
    'w,
    's,
    (
        &'static Transform,
        &'static mut GlobalTransform,
        Option<&'static Children>,
        Option<&'static ChildOf>,
    ),
>;

/// Children of every transformed entity, for the linear sweep.
type ChildQuery<'w, 's> = Query<
    'w,
    's,
    (
        Entity,
        &'static Transform,
        &'static mut GlobalTransform,
        &'static ChildOf,
        Has<Children>,
    ),
>;

/// The linear sweep over all children pays off once the changed tops have at least
/// 1/`LINEAR_MIN_SHARE` of all children directly below them...
const LINEAR_MIN_SHARE: usize = 10;
/// ...and at least this many.
const LINEAR_MIN_CHILDREN: usize = 1024;
/// Below this many changed subtrees, propagation stays on the calling thread.
const PARALLEL_MIN_SUBTREES: usize = 64;
/// Subtrees a worker takes at a time.
const SUBTREES_PER_CHUNK: usize = 16;

/// Writes every [`GlobalTransform`] from the [`Transform`]s and the `ChildOf` hierarchy:
/// `world = parent_world × local`; a root (no `ChildOf`, or a parent without a `Transform`)
/// uses its own matrix.
///
/// One system, usable in any `Schedule` (the [`TransformPlugin`](super::TransformPlugin) puts
/// it in `PostUpdate`). In a single run it picks up everything that happened since its last
/// run: changed [`Transform`]s at any depth, new entities, new children, reparenting
/// (`ChildOf` inserted or replaced), `ChildOf` removed (the entity becomes a root) and
/// despawned parents.
///
/// **Reads** `Transform` (its change ticks), `ChildOf`, `Children` (their change ticks) and
/// removed `ChildOf`s. **Writes** `GlobalTransform`. **Runs after** everything that moves or
/// reparents entities in the frame.
///
/// # Cost
///
/// Work is proportional to what changed: one scan of `Transform` change ticks, then only the
/// subtrees below changed entities are recomputed, each once even when several of its
/// members changed. An unchanged scene costs the scan alone. Entities with neither parent
/// nor children are updated in a linear pass. When the changed entities own a large share
/// of all children, the children are swept table by table as slices, cut into row ranges
/// shared out over the [`ComputeTaskPool`]'s threads; many changed subtrees are shared out
/// over the same threads, and a few large ones (a narrow top) are opened level by level until
/// their children cut into enough slices to share out. It uses the pool the same way whichever executor runs it (on the
/// calling thread with the single-threaded executor, on a pool thread with the
/// multi-threaded one), and it is correct whether or not `World::clear_trackers` runs
/// between frames.
///
/// # Robustness
///
/// - Iterative: no recursion, so a 100,000-deep chain is fine.
/// - `ChildOf` cycles (bevy_ecs does not prevent cycles of two or more entities) are detected
///   while walking up from a changed entity. The members of the cycle and everything hanging
///   below it keep their last world matrix, and one error is logged per cycle.
/// - A child is only reached through the parent its own `ChildOf` names, so an inconsistent
///   `Children` list can neither loop nor write an entity twice.
pub fn propagate_transforms(
    mut state: Local<PropagationState>,
    changed: ChangedInHierarchy,
    new_children: Query<&Children, Changed<Children>>,
    mut orphaned: RemovedComponents<ChildOf>,
    parents: Query<&ChildOf>,
    mut queries: ParamSet<(SimpleQuery, NodeQuery, ChildQuery)>,
) {
    // Entities outside any hierarchy: one linear pass, no bookkeeping.
    for (transform, mut global) in &mut queries.p0() {
        *global = GlobalTransform::from(*transform);
    }

    let state = &mut *state;
    state.begin_run();
    let mut nodes = queries.p1();

    // 1. Seeds: entities in a hierarchy whose own matrix or parentage changed.
    let structure_changed = state.collect_seeds(&changed, &new_children, &mut orphaned, &nodes);
    if state.seeds.is_empty() {
        return;
    }

    // 2. Keep only the topmost seeds: a seed below another seed is recomputed from above.
    let mut tops = std::mem::take(&mut state.tops);
    state.find_tops(&parents, &nodes, structure_changed, &mut tops);

    // 3. Recompute each topmost seed and everything below it.
    let pool = ComputeTaskPool::get_or_init(TaskPool::default);
    let mut work = std::mem::take(&mut state.work);
    let first_level: usize = tops
        .iter()
        .filter_map(|&(top, _)| nodes.get(top).ok())
        .map(|(_, _, children, _)| children.map_or(0, |c| c.len()))
        .sum();
    let in_hierarchy = parents.count();
    if first_level >= LINEAR_MIN_CHILDREN
        && first_level.saturating_mul(LINEAR_MIN_SHARE) >= in_hierarchy
    {
        // Many children to recompute: compute the tops, then sweep every child entity in
        // storage order (linear, cache friendly) instead of looking each one up.
        for &(top, parent_world) in &tops {
            let Ok((transform, mut global, children, _)) = nodes.get_mut(top) else {
                continue;
            };
            let world = parent_world * transform.to_affine();
            *global = GlobalTransform::from_affine(world);
            if children.is_some() {
                state.set_fresh(top, world);
            }
        }
        sweep_children(&state.fresh, state.run, &mut queries.p2(), &mut work, pool);
    } else {
        work.extend(
            tops.iter()
                .map(|&(top, parent_world)| Work::Top(top, parent_world)),
        );
    }
    tops.clear();
    state.tops = tops;

    // 4. Depth-first below what is left, without recursion; many subtrees are shared out
    //    over worker threads. A few large subtrees (a narrow top: one moved root above
    //    thousands of entities) are first opened level by level on this thread until their
    //    children can be cut into enough slices to share out.
    let nodes = queries.p1();
    let helpers = pool.thread_num().saturating_sub(1);
    let mut stack = Vec::new();
    if !work.is_empty()
        && work.len() < PARALLEL_MIN_SUBTREES
        && helpers > 0
        && in_hierarchy >= NARROW_MIN_CHILDREN
    {
        let slices = open_narrow_top(&nodes, &work, &mut stack);
        let next_chunk = AtomicUsize::new(0);
        let (slices, nodes, next_chunk) = (&slices, &nodes, &next_chunk);
        let worker = move || {
            let mut stack = Vec::new();
            loop {
                let start = next_chunk.fetch_add(1, Ordering::Relaxed);
                let Some(&(children, parent_world, parent)) = slices.get(start) else {
                    break;
                };
                // SAFETY: the slices are disjoint ranges of the children of already written
                // parents, and the walk below each child follows verified parent links only,
                // so every GlobalTransform below is borrowed mutably by one worker, once.
                unsafe { walk_below(nodes, children, parent_world, parent, &mut stack) };
            }
        };
        if !slices.is_empty() {
            pool.scope(|scope| {
                for _ in 0..helpers {
                    scope.spawn(async move { worker() });
                }
                worker();
            });
        }
    } else if work.len() >= PARALLEL_MIN_SUBTREES && helpers > 0 {
        let next_chunk = AtomicUsize::new(0);
        let (work, nodes, next_chunk) = (&work, &nodes, &next_chunk);
        let worker = move || {
            let mut stack = Vec::new();
            loop {
                let start = next_chunk.fetch_add(SUBTREES_PER_CHUNK, Ordering::Relaxed);
                let Some(chunk) = work.get(start..(start + SUBTREES_PER_CHUNK).min(work.len()))
                else {
                    break;
                };
                for &item in chunk {
                    // SAFETY: the work items are distinct, each is the topmost changed entity
                    // of its chain (or the child of one, already written), and the traversal
                    // only follows verified parent links, so no two subtrees share an entity:
                    // every GlobalTransform is borrowed mutably by one worker, once.
                    unsafe { propagate_subtree(nodes, item, &mut stack) };
                }
            }
        };
        // The calling thread takes part: no more threads than the pool has.
        pool.scope(|scope| {
            for _ in 0..helpers {
                scope.spawn(async move { worker() });
            }
            worker();
        });
    } else {
        for &item in &work {
            // SAFETY: as above; here a single thread visits the disjoint subtrees in turn.
            unsafe { propagate_subtree(&nodes, item, &mut stack) };
        }
    }
    work.clear();
    state.work = work;
}

/// Where depth-first propagation starts.
#[derive(Debug, Clone, Copy)]
enum Work {
    /// Write this entity (from its parent's world matrix) and everything below it.
    Top(Entity, Affine3A),
    /// This entity is written already (with this world matrix); write everything below it.
    Below(Entity, Affine3A),
}

/// Writes the world matrices of a [`Work`] item's subtree.
///
/// # Safety
///
/// No other reference to the `GlobalTransform` of any entity in the subtree may be alive
/// while this runs. Children are followed only when their `ChildOf` names the parent they
/// were reached from, so each entity below the start is visited once.
unsafe fn propagate_subtree<'q>(
    nodes: &'q NodeQuery,
    start: Work,
    stack: &mut Vec<(&'q Children, Affine3A, Entity)>,
) {
    stack.clear();
    let (entity, world, children) = match start {
        Work::Top(entity, parent_world) => {
            // SAFETY: the caller guarantees exclusive access to this subtree.
            let Ok((transform, mut global, children, _)) = (unsafe { nodes.get_unchecked(entity) })
            else {
                return;
            };
            let world = parent_world * transform.to_affine();
            *global = GlobalTransform::from_affine(world);
            (entity, world, children)
        }
        Work::Below(entity, world) => {
            // SAFETY: as above; only `Children` is read here.
            let Ok((_, _, children, _)) = (unsafe { nodes.get_unchecked(entity) }) else {
                return;
            };
            (entity, world, children)
        }
    };
    if let Some(children) = children {
        stack.push((children, world, entity));
    }
    while let Some((children, parent_world, parent)) = stack.pop() {
        for &child in children {
            // SAFETY: `child` is below the start; the caller guarantees exclusive access, and
            // the parent check below ensures no entity is fetched twice.
            let Ok((transform, mut global, grandchildren, child_of)) =
                (unsafe { nodes.get_unchecked(child) })
            else {
                continue;
            };
            if child_of.map(ChildOf::parent) != Some(parent) {
                continue; // listed under a parent it does not name: not this subtree's
            }
            let world = parent_world * transform.to_affine();
            *global = GlobalTransform::from_affine(world);
            if let Some(grandchildren) = grandchildren {
                stack.push((grandchildren, world, child));
            }
        }
    }
}

/// Children a slice of [`open_narrow_top`] holds at most.
const NARROW_SLICE_CHILDREN: usize = 256;
/// A hierarchy with fewer children than this in all is walked on one thread, however narrow
/// its top (splitting would cost more than it saves, and allocates).
const NARROW_MIN_CHILDREN: usize = PARALLEL_MIN_SUBTREES * NARROW_SLICE_CHILDREN / 2;
/// Levels [`open_narrow_top`] opens at most before it gives up on splitting.
const NARROW_MAX_LEVELS: usize = 6;

/// A run of children of one written parent: the children, the parent's world matrix and the
/// parent.
type ChildSlice<'q> = (&'q [Entity], Affine3A, Entity);

/// For a few subtrees: writes their tops, then opens them level by level (writing each level)
/// until the children of the last level opened can be cut into at least
/// [`PARALLEL_MIN_SUBTREES`] slices of at most [`NARROW_SLICE_CHILDREN`], and returns those
/// slices, whose subtrees are still to write. When no level is that wide within
/// [`NARROW_MAX_LEVELS`] (small subtrees, long chains), it writes everything itself and
/// returns no slices: every entity is written once either way.
fn open_narrow_top<'q>(
    nodes: &'q NodeQuery,
    work: &[Work],
    stack: &mut Vec<(&'q Children, Affine3A, Entity)>,
) -> Vec<ChildSlice<'q>> {
    let mut frontier: Vec<(Entity, Affine3A)> = Vec::with_capacity(work.len());
    // Write the tops.
    for &item in work {
        match item {
            Work::Top(entity, parent_world) => {
                // SAFETY: single-threaded here; the work items are disjoint subtrees and no
                // other reference to their components is alive.
                let Ok((transform, mut global, children, _)) =
                    (unsafe { nodes.get_unchecked(entity) })
                else {
                    continue;
                };
                let world = parent_world * transform.to_affine();
                *global = GlobalTransform::from_affine(world);
                if children.is_some() {
                    frontier.push((entity, world));
                }
            }
            Work::Below(entity, world) => frontier.push((entity, world)),
        }
    }
    for _ in 0..NARROW_MAX_LEVELS {
        let mut slices = Vec::new();
        for &(parent, world) in &frontier {
            let Ok((_, _, Some(children), _)) = nodes.get(parent) else {
                continue;
            };
            for chunk in children.chunks(NARROW_SLICE_CHILDREN) {
                slices.push((chunk, world, parent));
            }
        }
        if slices.len() >= PARALLEL_MIN_SUBTREES || slices.is_empty() {
            return slices;
        }
        // Too few: write this level and open the next.
        let mut next = Vec::new();
        for &(children, world, parent) in &slices {
            for &child in children {
                // SAFETY: single-threaded; each child is fetched once, through the parent it
                // names.
                let Ok((transform, mut global, grandchildren, child_of)) =
                    (unsafe { nodes.get_unchecked(child) })
                else {
                    continue;
                };
                if child_of.map(ChildOf::parent) != Some(parent) {
                    continue;
                }
                let child_world = world * transform.to_affine();
                *global = GlobalTransform::from_affine(child_world);
                if grandchildren.is_some() {
                    next.push((child, child_world));
                }
            }
        }
        frontier = next;
    }
    // Still narrow after every level: finish the rest on this thread.
    for &(parent, world) in &frontier {
        // SAFETY: single-threaded; the frontier's entities are written, their subtrees not.
        unsafe { propagate_subtree(nodes, Work::Below(parent, world), stack) };
    }
    Vec::new()
}

/// Writes `children` of `parent` (whose world matrix is `parent_world`) and everything below
/// them, depth first.
///
/// # Safety
///
/// As [`propagate_subtree`]: exclusive access to the subtrees below `children`.
unsafe fn walk_below<'q>(
    nodes: &'q NodeQuery,
    children: &'q [Entity],
    parent_world: Affine3A,
    parent: Entity,
    stack: &mut Vec<(&'q [Entity], Affine3A, Entity)>,
) {
    stack.clear();
    stack.push((children, parent_world, parent));
    while let Some((children, parent_world, parent)) = stack.pop() {
        for &child in children {
            // SAFETY: the caller guarantees exclusive access; the parent check below ensures
            // no entity is fetched twice.
            let Ok((transform, mut global, grandchildren, child_of)) =
                (unsafe { nodes.get_unchecked(child) })
            else {
                continue;
            };
            if child_of.map(ChildOf::parent) != Some(parent) {
                continue;
            }
            let world = parent_world * transform.to_affine();
            *global = GlobalTransform::from_affine(world);
            if let Some(grandchildren) = grandchildren {
                stack.push((&grandchildren[..], world, child));
            }
        }
    }
}
