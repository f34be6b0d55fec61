//! Transform propagation: the [`propagate_transforms`] system, whose body runs the steps in
//! order, and the files that hold them:
//!
//! - `state.rs`: the state kept between runs; steps 1 and 2, collecting the seeds and walking up
//!   from them to the topmost ones, which detects and logs `ChildOf` cycles;
//! - `sweep.rs`: step 3's linear sweep over the children tables, in row ranges;
//! - `walk.rs`: step 4's depth-first walks, and all of the module's `unsafe`, under one safety
//!   argument;
//! - `tests.rs`: tests of the whole system.
mod state;
mod sweep;
#[cfg(test)]
mod tests;
// All of the transform module's `unsafe`, under one safety argument.
#[allow(unsafe_code)]
mod walk;

use super::{GlobalTransform, Transform};
use bevy_ecs::{
    entity::Entity,
    hierarchy::{ChildOf, Children},
    lifecycle::RemovedComponents,
    query::{Changed, Has, Or, With, Without},
    system::{Local, ParamSet, Query},
};
use bevy_tasks::{ComputeTaskPool, TaskPool};
use state::PropagationState;
use sweep::sweep_children;
use walk::Work;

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
    walk::propagate_below(queries.p1(), &work, in_hierarchy, pool);
    work.clear();
    state.work = work;
}
