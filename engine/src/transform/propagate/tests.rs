//! Tests of the whole system: a run through a `Schedule`, checked against the expected world
//! matrices.
use super::*;
use bevy_ecs::{prelude::*, world::World};
use glam::{Mat3, Mat4, Quat, Vec3};
use std::f32::consts::{FRAC_PI_2, PI};

fn schedule() -> Schedule {
    let mut schedule = Schedule::default();
    schedule.add_systems(propagate_transforms);
    schedule
}

/// Runs the system, then clears trackers as the app does at the end of a frame.
fn run(world: &mut World, schedule: &mut Schedule) {
    schedule.run(world);
    world.clear_trackers();
}

fn world_of(world: &World, entity: Entity) -> Mat4 {
    world
        .get::<GlobalTransform>(entity)
        .map(GlobalTransform::to_matrix)
        .unwrap_or(Mat4::NAN)
}

fn local(world: &World, entity: Entity) -> Mat4 {
    world
        .get::<Transform>(entity)
        .map(Transform::to_matrix)
        .unwrap_or(Mat4::NAN)
}

#[track_caller]
fn assert_mat(actual: Mat4, expected: Mat4, what: &str) {
    assert!(
        actual.abs_diff_eq(expected, 1e-4),
        "{what}:\n expected {expected}\n   actual {actual}"
    );
}

fn moved() -> Transform {
    Transform::from_xyz(1.0, -2.0, 3.0)
        .with_rotation(Quat::from_rotation_y(0.6) * Quat::from_rotation_x(0.3))
        .with_scale(Vec3::new(2.0, 2.0, 2.0))
}

#[test]
fn root_gets_its_own_matrix() {
    let mut world = World::new();
    let mut s = schedule();
    let root = world.spawn(moved()).id();
    run(&mut world, &mut s);
    assert_mat(
        world_of(&world, root),
        moved().to_matrix(),
        "root world = local",
    );
}

#[test]
fn child_follows_parent_translation_rotation_and_scale() {
    let mut world = World::new();
    let mut s = schedule();
    let parent = world.spawn(Transform::IDENTITY).id();
    let child = world
        .spawn((Transform::from_xyz(0.0, 0.0, 1.0), ChildOf(parent)))
        .id();
    run(&mut world, &mut s);
    assert_mat(
        world_of(&world, child),
        local(&world, child),
        "identity parent",
    );

    for (what, parent_local) in [
        ("translation", Transform::from_xyz(5.0, 0.0, 0.0)),
        (
            "rotation",
            Transform::from_rotation(Quat::from_rotation_y(FRAC_PI_2)),
        ),
        ("scale", Transform::from_scale(Vec3::splat(3.0))),
    ] {
        *world.entity_mut(parent).get_mut::<Transform>().unwrap() = parent_local;
        run(&mut world, &mut s);
        assert_mat(
            world_of(&world, child),
            parent_local.to_matrix() * local(&world, child),
            what,
        );
    }
    // Rotating +Y by 90° takes the child's +Z offset to +X.
    *world.entity_mut(parent).get_mut::<Transform>().unwrap() =
        Transform::from_rotation(Quat::from_rotation_y(FRAC_PI_2));
    run(&mut world, &mut s);
    let position = world.get::<GlobalTransform>(child).unwrap().translation();
    assert!(
        position.abs_diff_eq(Vec3::X, 1e-5),
        "child at {position}, expected +X"
    );
}

#[test]
fn three_levels_and_siblings_compose() {
    let mut world = World::new();
    let mut s = schedule();
    let a = world.spawn(moved()).id();
    let b = world
        .spawn((Transform::from_xyz(0.0, 1.0, 0.0), ChildOf(a)))
        .id();
    let c1 = world
        .spawn((
            Transform::from_rotation(Quat::from_rotation_z(0.4)),
            ChildOf(b),
        ))
        .id();
    let c2 = world
        .spawn((Transform::from_scale(Vec3::new(1.0, 2.0, 3.0)), ChildOf(b)))
        .id();
    let d = world
        .spawn((Transform::from_xyz(0.5, 0.0, 0.0), ChildOf(c1)))
        .id();
    run(&mut world, &mut s);
    let wb = local(&world, a) * local(&world, b);
    assert_mat(world_of(&world, b), wb, "level 2");
    assert_mat(world_of(&world, c1), wb * local(&world, c1), "sibling 1");
    assert_mat(world_of(&world, c2), wb * local(&world, c2), "sibling 2");
    assert_mat(
        world_of(&world, d),
        wb * local(&world, c1) * local(&world, d),
        "level 4",
    );

    // A change in the middle reaches everything below it, and nothing above.
    world
        .entity_mut(b)
        .get_mut::<Transform>()
        .unwrap()
        .translation = Vec3::new(0.0, 9.0, 0.0);
    run(&mut world, &mut s);
    let wb = local(&world, a) * local(&world, b);
    assert_mat(
        world_of(&world, d),
        wb * local(&world, c1) * local(&world, d),
        "after middle change",
    );
    assert_mat(world_of(&world, a), local(&world, a), "ancestor untouched");
}

#[test]
fn reparenting_moves_the_subtree_in_the_same_run() {
    let mut world = World::new();
    let mut s = schedule();
    let p1 = world.spawn(Transform::from_xyz(10.0, 0.0, 0.0)).id();
    let p2 = world.spawn(Transform::from_xyz(0.0, 20.0, 0.0)).id();
    let child = world
        .spawn((Transform::from_xyz(1.0, 0.0, 0.0), ChildOf(p1)))
        .id();
    let grandchild = world
        .spawn((Transform::from_xyz(0.0, 0.0, 1.0), ChildOf(child)))
        .id();
    run(&mut world, &mut s);
    world.entity_mut(child).insert(ChildOf(p2));
    run(&mut world, &mut s);
    assert_mat(
        world_of(&world, grandchild),
        local(&world, p2) * local(&world, child) * local(&world, grandchild),
        "grandchild follows the new parent",
    );
}

#[test]
fn removing_child_of_makes_a_root_in_the_same_run() {
    let mut world = World::new();
    let mut s = schedule();
    let parent = world.spawn(Transform::from_xyz(10.0, 0.0, 0.0)).id();
    let child = world
        .spawn((Transform::from_xyz(1.0, 0.0, 0.0), ChildOf(parent)))
        .id();
    run(&mut world, &mut s);
    world.entity_mut(child).remove::<ChildOf>();
    run(&mut world, &mut s);
    assert_mat(
        world_of(&world, child),
        local(&world, child),
        "orphan is a root",
    );
}

#[test]
fn despawning_a_parent_leaves_other_trees_correct() {
    let mut world = World::new();
    let mut s = schedule();
    let doomed = world.spawn(Transform::from_xyz(10.0, 0.0, 0.0)).id();
    let doomed_child = world
        .spawn((Transform::from_xyz(1.0, 0.0, 0.0), ChildOf(doomed)))
        .id();
    let keep = world.spawn(Transform::from_xyz(0.0, 5.0, 0.0)).id();
    let kept_child = world
        .spawn((Transform::from_xyz(0.0, 1.0, 0.0), ChildOf(keep)))
        .id();
    run(&mut world, &mut s);
    world.despawn(doomed);
    // Move the survivor in the same frame.
    world
        .entity_mut(keep)
        .get_mut::<Transform>()
        .unwrap()
        .translation
        .x = 3.0;
    run(&mut world, &mut s);
    assert!(
        world.get_entity(doomed_child).is_err(),
        "children are despawned with their parent"
    );
    assert_mat(
        world_of(&world, kept_child),
        local(&world, keep) * local(&world, kept_child),
        "other tree",
    );
}

#[test]
fn new_children_get_world_matrices_in_the_same_run() {
    let mut world = World::new();
    let mut s = schedule();
    let parent = world.spawn(moved()).id();
    run(&mut world, &mut s);
    let child = world
        .spawn((Transform::from_xyz(0.0, 1.0, 0.0), ChildOf(parent)))
        .id();
    // An existing entity adopted by the parent, its local unchanged.
    let adopted = world.spawn(Transform::from_xyz(2.0, 0.0, 0.0)).id();
    run(&mut world, &mut s);
    world.entity_mut(adopted).insert(ChildOf(parent));
    run(&mut world, &mut s);
    assert_mat(
        world_of(&world, child),
        local(&world, parent) * local(&world, child),
        "new child",
    );
    assert_mat(
        world_of(&world, adopted),
        local(&world, parent) * local(&world, adopted),
        "adopted child",
    );
}

#[test]
fn parent_without_transform_counts_as_a_root() {
    let mut world = World::new();
    let mut s = schedule();
    let group = world.spawn_empty().id();
    let child = world.spawn((moved(), ChildOf(group))).id();
    run(&mut world, &mut s);
    assert_mat(
        world_of(&world, child),
        moved().to_matrix(),
        "no parent matrix",
    );
}

#[test]
fn unchanged_entities_are_not_rewritten() {
    let mut world = World::new();
    let mut s = schedule();
    let a = world.spawn(Transform::IDENTITY).id();
    let a_child = world.spawn((Transform::IDENTITY, ChildOf(a))).id();
    let b = world.spawn(Transform::IDENTITY).id();
    let b_child = world.spawn((Transform::IDENTITY, ChildOf(b))).id();
    run(&mut world, &mut s);
    world
        .entity_mut(a)
        .get_mut::<Transform>()
        .unwrap()
        .translation
        .x = 1.0;
    let tick = |world: &World, e: Entity| {
        world
            .entity(e)
            .get_change_ticks::<GlobalTransform>()
            .map(|t| t.changed)
    };
    let before: Vec<_> = [a, a_child, b, b_child]
        .iter()
        .map(|&e| tick(&world, e))
        .collect();
    run(&mut world, &mut s);
    let after: Vec<_> = [a, a_child, b, b_child]
        .iter()
        .map(|&e| tick(&world, e))
        .collect();
    let written = |i: usize| before[i] != after[i];
    let (a, a_child, b, b_child) = (0, 1, 2, 3);
    assert!(written(a) && written(a_child), "changed tree recomputed");
    assert!(
        !written(b) && !written(b_child),
        "static tree must not be touched"
    );
}

#[test]
fn non_uniform_scale_with_rotation_gives_a_correct_normal_matrix() {
    let mut world = World::new();
    let mut s = schedule();
    let parent = world
        .spawn(Transform::from_scale(Vec3::new(1.0, 5.0, 1.0)))
        .id();
    let child = world
        .spawn((
            Transform::from_rotation(Quat::from_rotation_z(PI / 4.0)),
            ChildOf(parent),
        ))
        .id();
    run(&mut world, &mut s);
    let g = *world.get::<GlobalTransform>(child).unwrap();
    let m = Mat3::from_mat4(g.to_matrix());
    assert!(g.normal_matrix().abs_diff_eq(m.inverse().transpose(), 1e-5));
    // The surface y = x (tangent (1,1,0), normal (1,-1,0) locally) stays perpendicular.
    let t = m * Vec3::new(1.0, 1.0, 0.0);
    let n = g.normal_matrix() * Vec3::new(1.0, -1.0, 0.0);
    assert!(
        t.dot(n).abs() < 1e-4,
        "normal ⟂ tangent, dot = {}",
        t.dot(n)
    );
}

#[test]
fn zero_scale_parent_gives_finite_matrices() {
    let mut world = World::new();
    let mut s = schedule();
    let parent = world.spawn(Transform::from_scale(Vec3::ZERO)).id();
    let child = world.spawn((moved(), ChildOf(parent))).id();
    run(&mut world, &mut s);
    let g = world.get::<GlobalTransform>(child).unwrap();
    assert!(g.to_matrix().is_finite(), "world matrix finite");
    assert!(g.normal_matrix().is_finite(), "normal matrix finite");
}

#[test]
fn mirrored_scale_flips_determinant_and_keeps_normals_outward() {
    let mut world = World::new();
    let mut s = schedule();
    let parent = world
        .spawn(Transform::from_scale(Vec3::new(-1.0, 1.0, 1.0)))
        .id();
    let child = world.spawn((Transform::IDENTITY, ChildOf(parent))).id();
    let unmirrored = world.spawn(Transform::IDENTITY).id();
    run(&mut world, &mut s);
    let g = *world.get::<GlobalTransform>(child).unwrap();
    assert!(g.is_mirrored(), "negative determinant inherited");
    assert!(
        !world
            .get::<GlobalTransform>(unmirrored)
            .unwrap()
            .is_mirrored()
    );
    // The +X face moves to -X; its outward normal must point to -X.
    let n = g.normal_matrix() * Vec3::X;
    assert!(n.abs_diff_eq(-Vec3::X, 1e-6), "mirrored normal {n}");
}

#[test]
fn cycle_neither_hangs_nor_panics_and_keeps_last_matrices() {
    let mut world = World::new();
    let mut s = schedule();
    let a = world.spawn(Transform::from_xyz(1.0, 0.0, 0.0)).id();
    let b = world
        .spawn((Transform::from_xyz(0.0, 1.0, 0.0), ChildOf(a)))
        .id();
    let below = world
        .spawn((Transform::from_xyz(0.0, 0.0, 1.0), ChildOf(b)))
        .id();
    let bystander = world.spawn(Transform::IDENTITY).id();
    run(&mut world, &mut s);
    let (wa, wb, wbelow) = (
        world_of(&world, a),
        world_of(&world, b),
        world_of(&world, below),
    );
    world.entity_mut(a).insert(ChildOf(b)); // a -> b -> a
    world
        .entity_mut(a)
        .get_mut::<Transform>()
        .unwrap()
        .translation
        .x = 7.0;
    world
        .entity_mut(below)
        .get_mut::<Transform>()
        .unwrap()
        .translation
        .z = 7.0;
    world
        .entity_mut(bystander)
        .get_mut::<Transform>()
        .unwrap()
        .translation
        .y = 2.0;
    for _ in 0..3 {
        run(&mut world, &mut s);
    }
    assert_mat(world_of(&world, a), wa, "cycle member a keeps its matrix");
    assert_mat(world_of(&world, b), wb, "cycle member b keeps its matrix");
    assert_mat(
        world_of(&world, below),
        wbelow,
        "entity below the cycle too",
    );
    assert_mat(
        world_of(&world, bystander),
        local(&world, bystander),
        "the rest of the world still propagates",
    );
    // Breaking the cycle heals it.
    world.entity_mut(a).remove::<ChildOf>();
    run(&mut world, &mut s);
    assert_mat(world_of(&world, a), local(&world, a), "a is a root again");
    assert_mat(
        world_of(&world, below),
        local(&world, a) * local(&world, b) * local(&world, below),
        "healed chain",
    );
}

#[test]
fn hundred_thousand_deep_chain_propagates_without_recursion() {
    const DEPTH: usize = 100_000;
    let mut world = World::new();
    let mut s = schedule();
    let root = world.spawn(Transform::from_xyz(0.0, 0.0, 0.0)).id();
    let mut last = root;
    for _ in 1..DEPTH {
        last = world
            .spawn((Transform::from_xyz(1.0, 0.0, 0.0), ChildOf(last)))
            .id();
    }
    run(&mut world, &mut s);
    let x = world.get::<GlobalTransform>(last).unwrap().translation().x;
    assert_eq!(x, (DEPTH - 1) as f32, "leaf at the sum of the offsets");
    world
        .entity_mut(root)
        .get_mut::<Transform>()
        .unwrap()
        .translation
        .y = 5.0;
    run(&mut world, &mut s);
    let y = world.get::<GlobalTransform>(last).unwrap().translation().y;
    assert_eq!(y, 5.0, "root move reaches the leaf");
}
/// `parent_world × local`, walking up through `ChildOf`.
fn reference(world: &World, entity: Entity) -> Mat4 {
    let own = local(world, entity);
    match world.get::<ChildOf>(entity) {
        Some(c) if world.get::<Transform>(c.parent()).is_some() => {
            reference(world, c.parent()) * own
        }
        _ => own,
    }
}

#[test]
fn a_narrow_top_over_thousands_is_shared_out_and_matches_the_reference() {
    // One root, 12 children, 1,000 grandchildren each, some with a child of their own:
    // wide enough below a narrow top to be opened and cut into slices.
    ComputeTaskPool::get_or_init(TaskPool::default);
    let mut world = World::new();
    let mut s = schedule();
    let twist = |i: usize| {
        Transform::from_xyz(i as f32 * 0.01, 1.0, -0.5)
            .with_rotation(Quat::from_rotation_y(i as f32 * 0.37) * Quat::from_rotation_z(0.2))
    };
    let root = world.spawn(moved()).id();
    let mut mids = Vec::new();
    let mut all = vec![root];
    for m in 0..12 {
        let mid = world.spawn((twist(m), ChildOf(root))).id();
        mids.push(mid);
        all.push(mid);
        for l in 0..1000 {
            let leaf = world.spawn((twist(l), ChildOf(mid))).id();
            all.push(leaf);
            if l % 97 == 0 {
                all.push(world.spawn((twist(l + 1), ChildOf(leaf))).id());
            }
        }
    }
    let check = |world: &World, what: &str| {
        for &e in &all {
            assert_mat(world_of(world, e), reference(world, e), what);
        }
    };
    run(&mut world, &mut s);
    check(&world, "first run");
    world
        .entity_mut(root)
        .insert(Transform::from_xyz(5.0, 0.0, 0.0));
    if let Some(mut t) = world.get_mut::<Transform>(mids[3]) {
        t.rotate_y(0.5);
    }
    run(&mut world, &mut s);
    check(&world, "root and a child moved");
    // Without clear_trackers between runs, and after a reparent.
    let leaf = all[20];
    world.entity_mut(leaf).insert(ChildOf(mids[7]));
    world.entity_mut(root).insert(moved());
    schedule().run(&mut world);
    check(&world, "reparented, trackers not cleared");
}
