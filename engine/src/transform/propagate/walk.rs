//! Step 4 of [`propagate_transforms`](super::propagate_transforms): depth-first propagation
//! below the work steps 2 and 3 leave, with an explicit stack (no recursion), shared out over
//! the pool's threads when there are many subtrees, or a few wide ones.
//!
//! # Safety: the subtrees are disjoint
//!
//! This file holds all of the transform module's `unsafe`: the walks fetch `GlobalTransform`s
//! mutably through [`Query::get_unchecked`](bevy_ecs::system::Query::get_unchecked), from
//! several threads at once. That is sound because no entity is reached by two walks, nor twice
//! by one:
//!
//! - **A child is followed only through the parent its own `ChildOf` names.** An entity has one
//!   `ChildOf`, and bevy_ecs's relationship hooks keep a parent's `Children` to exactly the
//!   entities whose `ChildOf` names it, each once. So a walk from a start reaches the entities
//!   whose chain of parents passes through the start, each once, through its one parent; two
//!   walks can share an entity only if one starts inside the other's subtree. (The check comes
//!   after the fetch: a child listed under a parent it does not name is fetched but neither
//!   written nor followed.)
//! - **No walk starts inside another's subtree.** The tops (step 2) are the seeds with no other
//!   seed above them, none in or below a `ChildOf` cycle. The work is either those tops
//!   ([`Work::Top`]) or, once the sweep has written the tops and their children, those children
//!   that have children of their own ([`Work::Below`]), never both; each item appears once. The
//!   slices of [`open_narrow_top`] are disjoint ranges of the `Children` of distinct entities it
//!   has written.
//! - **Nothing else borrows the components.** [`propagate_below`] takes the [`NodeQuery`] by
//!   value (the system's `ParamSet` lends it out alone); `Transform`, `Children` and `ChildOf`
//!   are only read; within one walk each `GlobalTransform` fetched is dropped before the next
//!   fetch.
//!
//! Hence every `GlobalTransform` is borrowed mutably by one thread, once, and the parallel
//! traversal never writes an entity twice. Each `unsafe` block below rests on this argument
//! ("disjoint subtrees") and names the part it uses.
use super::NodeQuery;
use crate::transform::GlobalTransform;
use bevy_ecs::{
    entity::Entity,
    hierarchy::{ChildOf, Children},
};
use bevy_tasks::TaskPool;
use glam::Affine3A;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Below this many changed subtrees, propagation stays on the calling thread.
const PARALLEL_MIN_SUBTREES: usize = 64;
/// Subtrees a worker takes at a time.
const SUBTREES_PER_CHUNK: usize = 16;

/// Where depth-first propagation starts.
#[derive(Debug, Clone, Copy)]
pub(super) enum Work {
    /// Write this entity (from its parent's world matrix) and everything below it.
    Top(Entity, Affine3A),
    /// This entity is written already (with this world matrix); write everything below it.
    Below(Entity, Affine3A),
}

/// Step 4: writes the `work` items' subtrees, depth first: on this thread; over the pool's
/// threads when there are at least [`PARALLEL_MIN_SUBTREES`] of them; or, for fewer in a
/// large hierarchy, after [`open_narrow_top`] has cut them into slices to share out.
///
/// Sound for the work steps 2 and 3 leave, which is what the safety argument at the top of
/// this file is about; the system is the only caller.
pub(super) fn propagate_below(
    nodes: NodeQuery,
    work: &[Work],
    in_hierarchy: usize,
    pool: &TaskPool,
) {
    let helpers = pool.thread_num().saturating_sub(1);
    let mut stack = Vec::new();
    if !work.is_empty()
        && work.len() < PARALLEL_MIN_SUBTREES
        && helpers > 0
        && in_hierarchy >= NARROW_MIN_CHILDREN
    {
        let slices = open_narrow_top(&nodes, work, &mut stack);
        let next_chunk = AtomicUsize::new(0);
        let (slices, nodes, next_chunk) = (&slices, &nodes, &next_chunk);
        let worker = move || {
            let mut stack = Vec::new();
            loop {
                let start = next_chunk.fetch_add(1, Ordering::Relaxed);
                let Some(&(children, parent_world, parent)) = slices.get(start) else {
                    break;
                };
                // SAFETY: disjoint subtrees (top of this file): the slices are disjoint ranges
                // of the children of distinct written parents, each taken by one worker.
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
        let (work, nodes, next_chunk) = (work, &nodes, &next_chunk);
        let worker = move || {
            let mut stack = Vec::new();
            loop {
                let start = next_chunk.fetch_add(SUBTREES_PER_CHUNK, Ordering::Relaxed);
                let Some(chunk) = work.get(start..(start + SUBTREES_PER_CHUNK).min(work.len()))
                else {
                    break;
                };
                for &item in chunk {
                    // SAFETY: disjoint subtrees (top of this file): no work item is inside
                    // another's subtree, and each is taken by one worker.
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
        for &item in work {
            // SAFETY: disjoint subtrees (top of this file); one thread walks them in turn.
            unsafe { propagate_subtree(&nodes, item, &mut stack) };
        }
    }
}

/// Writes the world matrices of a [`Work`] item's subtree.
///
/// # Safety
///
/// No other reference to the `GlobalTransform` of any entity in the subtree may be alive,
/// nor any other walk be in it, while this runs. Children are followed only when their
/// `ChildOf` names the parent they were reached from, so each entity below the start is
/// visited once. The callers here hold this by the safety argument at the top of this file.
unsafe fn propagate_subtree<'q>(
    nodes: &'q NodeQuery,
    start: Work,
    stack: &mut Vec<(&'q Children, Affine3A, Entity)>,
) {
    stack.clear();
    let (entity, world, children) = match start {
        Work::Top(entity, parent_world) => {
            // SAFETY: disjoint subtrees (top of this file): the caller's exclusive access to
            // this subtree.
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
            // SAFETY: disjoint subtrees (top of this file): `child` is below the start, which
            // the caller has to itself; the parent check below keeps the walk in the subtree.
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
                // SAFETY: disjoint subtrees (top of this file); single-threaded here, and the
                // work items are distinct.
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
                // SAFETY: disjoint subtrees (top of this file); single-threaded, each child
                // reached through the one parent it names.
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
        // SAFETY: disjoint subtrees (top of this file); single-threaded, and the frontier's
        // entities are written, their subtrees not.
        unsafe { propagate_subtree(nodes, Work::Below(parent, world), stack) };
    }
    Vec::new()
}

/// Writes `children` of `parent` (whose world matrix is `parent_world`) and everything below
/// them, depth first.
///
/// # Safety
///
/// As [`propagate_subtree`]: exclusive access to the subtrees below `children`, which the
/// callers here hold by the safety argument at the top of this file.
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
            // SAFETY: disjoint subtrees (top of this file): the caller's exclusive access
            // below `children`; the parent check below keeps the walk in those subtrees.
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
