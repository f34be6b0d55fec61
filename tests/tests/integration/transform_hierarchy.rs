//! The transform hierarchy seen from outside the engine: through `App::update` and through a
//! bare bevy_ecs `Schedule`, against a naive recursive reference.
use bevy_ecs::{hierarchy::ChildOf, prelude::*};
use engine::{
    app::{App, Update},
    camera::{Camera, CameraPlugin, CameraView},
    transform::{GlobalTransform, Transform, TransformPlugin, propagate_transforms},
};
use glam::{Mat4, Quat, Vec3, Vec4};
use proptest::prelude::*;
use std::f32::consts::PI;

/// The cockpit's local transform from the seed: scale 0.05, 180° about Y, offset
/// (0, -0.8, 2.1) in camera space.
fn cockpit_local() -> Transform {
    Transform::from_xyz(0.0, -0.8, 2.1)
        .with_rotation(Quat::from_rotation_y(PI))
        .with_scale(Vec3::splat(0.05))
}

#[derive(Resource)]
struct Cockpit {
    camera: Entity,
    cockpit: Entity,
}

fn fly(mut cameras: Query<&mut Transform, With<Camera>>, time: Res<engine::app::Time>) {
    for mut t in &mut cameras {
        let f = time.frame_count() as f32;
        t.translation += Vec3::new(1.5, -0.25, 4.0);
        t.rotation = Quat::from_rotation_y(0.3 * f) * Quat::from_rotation_x(-0.1 * f);
    }
}

#[test]
fn cockpit_follows_camera_in_same_frame() {
    let mut app = App::new();
    app.add_plugins((TransformPlugin, CameraPlugin));
    let camera = app
        .world_mut()
        .spawn((Camera::default(), Transform::from_xyz(10.0, 2.0, -30.0)))
        .id();
    let cockpit = app
        .world_mut()
        .spawn((cockpit_local(), ChildOf(camera)))
        .id();
    app.insert_resource(Cockpit { camera, cockpit });
    app.add_systems(Update, fly);

    for frame in 0..5 {
        app.update();
        let world = app.world();
        let ids = world.resource::<Cockpit>();
        let camera_local = world.get::<Transform>(ids.camera).unwrap().to_matrix();
        let camera_world = world
            .get::<GlobalTransform>(ids.camera)
            .unwrap()
            .to_matrix();
        let cockpit_world = world
            .get::<GlobalTransform>(ids.cockpit)
            .unwrap()
            .to_matrix();
        assert!(
            camera_world.abs_diff_eq(camera_local, 1e-5),
            "frame {frame}: the camera's world matrix is this frame's Transform"
        );
        let t = Mat4::from_translation(Vec3::new(0.0, -0.8, 2.1));
        let r = Mat4::from_rotation_y(PI);
        let s = Mat4::from_scale(Vec3::splat(0.05));
        let expected = camera_world * t * r * s;
        assert!(
            cockpit_world.abs_diff_eq(expected, 1e-4),
            "frame {frame}: cockpit world must be camera_world × T × R × S in the same update\n\
             expected {expected}\n   actual {cockpit_world}"
        );
        // In view space the cockpit's origin sits at the seed's offset, whatever the camera did.
        let view = world.get::<CameraView>(ids.camera).unwrap();
        let in_view = view.view_from_world * cockpit_world * Vec4::W;
        assert!(
            in_view
                .truncate()
                .abs_diff_eq(Vec3::new(0.0, -0.8, 2.1), 1e-4),
            "frame {frame}: cockpit origin in view space {in_view}"
        );
        assert!(
            view.eye.abs_diff_eq(
                world.get::<Transform>(ids.camera).unwrap().translation,
                1e-5
            ),
            "frame {frame}: eye is this frame's camera position"
        );
    }
}

#[test]
fn cockpit_is_mirrored_into_place_not_flipped_inside_out() {
    // 180° about Y is a rotation, not a mirror: winding must stay as authored.
    let mut app = App::new();
    app.add_plugins(TransformPlugin);
    let camera = app.world_mut().spawn(Transform::IDENTITY).id();
    let cockpit = app
        .world_mut()
        .spawn((cockpit_local(), ChildOf(camera)))
        .id();
    app.update();
    let g = app.world().get::<GlobalTransform>(cockpit).unwrap();
    assert!(!g.is_mirrored(), "a rotation keeps a positive determinant");
    // Model +Z (the cockpit's back) ends up behind the camera's forward direction.
    let forward = g.to_matrix().transform_vector3(Vec3::Z).normalize();
    assert!(
        forward.abs_diff_eq(-Vec3::Z, 1e-5),
        "model +Z maps to camera -Z"
    );
}

// ---------------------------------------------------------------------------------------------
// Random forests against a naive reference.

/// The world matrix the slow way: walk up the `ChildOf` chain and multiply.
fn reference_world(world: &World, entity: Entity) -> Mat4 {
    let mut matrix = Mat4::IDENTITY;
    let mut current = Some(entity);
    let mut guard = 0;
    while let Some(e) = current {
        let Some(t) = world.get::<Transform>(e) else {
            break;
        };
        matrix = t.to_matrix() * matrix;
        current = world.get::<ChildOf>(e).map(ChildOf::parent);
        guard += 1;
        assert!(guard < 100_000, "reference found a cycle");
    }
    matrix
}

#[derive(Debug, Clone)]
enum Op {
    /// Set entity `i % len`'s local transform.
    Move(usize, [f32; 3], f32, f32),
    /// Reparent `i % len` under `j % len` (skipped when that would make a cycle) or make it a
    /// root (`None`).
    Reparent(usize, Option<usize>),
    /// Despawn `i % len` (and, as bevy_ecs does, its descendants).
    Despawn(usize),
    /// Spawn a new entity under `j % len`, or as a root.
    Spawn(Option<usize>, [f32; 3]),
}

fn op() -> impl Strategy<Value = Op> {
    let v = prop::array::uniform3(-10.0f32..10.0);
    prop_oneof![
        4 => (any::<usize>(), v.clone(), -PI..PI, 0.2f32..3.0).prop_map(|(i, t, a, s)| Op::Move(i, t, a, s)),
        2 => (any::<usize>(), prop::option::of(any::<usize>())).prop_map(|(i, j)| Op::Reparent(i, j)),
        1 => any::<usize>().prop_map(Op::Despawn),
        2 => (prop::option::of(any::<usize>()), v).prop_map(|(j, t)| Op::Spawn(j, t)),
    ]
}

fn is_ancestor(world: &World, ancestor: Entity, of: Entity) -> bool {
    let mut current = Some(of);
    while let Some(e) = current {
        if e == ancestor {
            return true;
        }
        current = world.get::<ChildOf>(e).map(ChildOf::parent);
    }
    false
}

fn transform(t: [f32; 3], angle: f32, scale: f32) -> Transform {
    Transform::from_xyz(t[0], t[1], t[2])
        .with_rotation(Quat::from_rotation_y(angle) * Quat::from_rotation_x(angle * 0.5))
        .with_scale(Vec3::new(scale, 1.0, 2.0 - scale * 0.5))
}

fn check_forest(parents: &[Option<usize>], frames: &[Vec<Op>]) -> Result<(), TestCaseError> {
    let mut world = World::new();
    let mut schedule = Schedule::default();
    schedule.add_systems(propagate_transforms);
    let mut alive: Vec<Entity> = Vec::new();
    for (i, parent) in parents.iter().enumerate() {
        let t = transform([i as f32, 1.0, -(i as f32)], i as f32 * 0.1, 1.0);
        let e = match parent {
            Some(p) if !alive.is_empty() => world.spawn((t, ChildOf(alive[p % alive.len()]))).id(),
            _ => world.spawn(t).id(),
        };
        alive.push(e);
    }
    for (frame, ops) in std::iter::once(&Vec::new()).chain(frames).enumerate() {
        for op in ops {
            alive.retain(|&e| world.get_entity(e).is_ok());
            if alive.is_empty() {
                alive.push(world.spawn(Transform::IDENTITY).id());
            }
            let pick = |i: usize| alive[i % alive.len()];
            match *op {
                Op::Move(i, t, a, s) => {
                    if let Some(mut local) = world.get_mut::<Transform>(pick(i)) {
                        *local = transform(t, a, s);
                    }
                }
                Op::Reparent(i, None) => {
                    world.entity_mut(pick(i)).remove::<ChildOf>();
                }
                Op::Reparent(i, Some(j)) => {
                    let (child, parent) = (pick(i), pick(j));
                    if !is_ancestor(&world, child, parent) {
                        world.entity_mut(child).insert(ChildOf(parent));
                    }
                }
                Op::Despawn(i) => {
                    world.despawn(pick(i));
                }
                Op::Spawn(parent, t) => {
                    let local = transform(t, 0.3, 1.5);
                    let e = match parent {
                        Some(j) => world.spawn((local, ChildOf(pick(j)))).id(),
                        None => world.spawn(local).id(),
                    };
                    alive.push(e);
                }
            }
        }
        schedule.run(&mut world);
        world.clear_trackers();
        let mut query = world.query::<(Entity, &GlobalTransform)>();
        for (entity, global) in query.iter(&world) {
            let expected = reference_world(&world, entity);
            let actual = global.to_matrix();
            let tolerance = 1e-3
                * expected
                    .to_cols_array()
                    .iter()
                    .fold(1.0f32, |m, v| m.max(v.abs()));
            prop_assert!(
                actual.abs_diff_eq(expected, tolerance),
                "frame {frame}: entity {entity}\n expected {expected}\n   actual {actual}"
            );
        }
    }
    Ok(())
}

fn forest(max: usize, fan_in: usize) -> impl Strategy<Value = Vec<Option<usize>>> {
    prop::collection::vec(prop::option::weighted(0.8, 0..fan_in), 1..max)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    #[test]
    fn random_forests_with_random_mutations_match_the_reference(
        parents in forest(60, 60),
        frames in prop::collection::vec(prop::collection::vec(op(), 0..12), 1..6),
    ) {
        check_forest(&parents, &frames)?;
    }
}

proptest! {
    // Wide forests: enough children below the changed entities to take the linear sweep.
    #![proptest_config(ProptestConfig::with_cases(12))]

    #[test]
    fn wide_random_forests_match_the_reference(
        parents in forest(3000, 6),
        frames in prop::collection::vec(prop::collection::vec(op(), 0..40), 1..4),
    ) {
        let mut frames = frames;
        // Move every one of the first entities so most children are recomputed.
        if let Some(first) = frames.first_mut() {
            first.extend((0..6).map(|i| Op::Move(i, [1.0, 2.0, 3.0], 0.5, 1.2)));
        }
        check_forest(&parents, &frames)?;
    }
}

#[test]
fn cycle_through_the_public_api_keeps_last_matrices_and_spares_the_rest() {
    let mut app = App::new();
    app.add_plugins(TransformPlugin);
    let a = app
        .world_mut()
        .spawn(Transform::from_xyz(1.0, 0.0, 0.0))
        .id();
    let b = app
        .world_mut()
        .spawn((Transform::from_xyz(0.0, 1.0, 0.0), ChildOf(a)))
        .id();
    let c = app
        .world_mut()
        .spawn((Transform::from_xyz(0.0, 0.0, 1.0), ChildOf(b)))
        .id();
    let other = app.world_mut().spawn(Transform::IDENTITY).id();
    app.update();
    let before: Vec<Mat4> = [a, b, c]
        .iter()
        .map(|&e| app.world().get::<GlobalTransform>(e).unwrap().to_matrix())
        .collect();
    app.world_mut().entity_mut(a).insert(ChildOf(c)); // a -> c -> b -> a
    for i in 0..3 {
        for e in [a, b, c, other] {
            app.world_mut()
                .get_mut::<Transform>(e)
                .unwrap()
                .translation
                .y += 1.0 + i as f32;
        }
        app.update();
    }
    for (e, m) in [a, b, c].iter().zip(&before) {
        let now = app.world().get::<GlobalTransform>(*e).unwrap().to_matrix();
        assert!(
            now.abs_diff_eq(*m, 0.0),
            "cycle member {e} keeps its last world matrix"
        );
    }
    let other_world = app
        .world()
        .get::<GlobalTransform>(other)
        .unwrap()
        .translation();
    assert_eq!(
        other_world.y, 6.0,
        "entities outside the cycle keep propagating"
    );
}

#[test]
fn hundred_thousand_deep_chain_through_app_update() {
    const DEPTH: usize = 100_000;
    let mut app = App::new();
    app.add_plugins(TransformPlugin);
    let root = app.world_mut().spawn(Transform::IDENTITY).id();
    let mut leaf = root;
    for _ in 1..DEPTH {
        leaf = app
            .world_mut()
            .spawn((Transform::from_xyz(0.0, 0.0, 1.0), ChildOf(leaf)))
            .id();
    }
    app.update();
    app.world_mut()
        .get_mut::<Transform>(root)
        .unwrap()
        .translation
        .x = 2.0;
    app.update();
    let p = app
        .world()
        .get::<GlobalTransform>(leaf)
        .unwrap()
        .translation();
    assert_eq!(p, Vec3::new(2.0, 0.0, (DEPTH - 1) as f32), "leaf position");
}
