use super::{Body, Collider, Collision, CollisionLayers, Contact, PairFinder, PreviousPosition};
use crate::transform::GlobalTransform;
use bevy_ecs::prelude::*;

/// The collision system's buffers, kept between steps.
#[derive(Debug, Default)]
pub struct CollisionScratch {
    finder: PairFinder,
    bodies: Vec<Body>,
    entities: Vec<Entity>,
    contacts: Vec<Contact>,
}

/// One collision step: sweeps every [`Collider`] from its [`PreviousPosition`] to its current
/// [`GlobalTransform`] position and writes a [`Collision`] message per touching pair.
///
/// Reads `Collider`, `CollisionLayers` and `GlobalTransform` (world space; the radius is scaled
/// by the largest scale axis of the world matrix); writes `PreviousPosition` (each collider's
/// position as tested, for the next step) and `Messages<Collision>`, in ascending
/// `(a.to_bits(), b.to_bits())` order. Runs in `PostUpdate` after
/// [`TransformSystems::Propagate`](crate::transform::TransformSystems), once a frame: with a
/// fixed [`Time`](crate::app::Time) step, one fixed step.
pub fn detect_collisions(
    mut colliders: Query<(
        Entity,
        &Collider,
        &CollisionLayers,
        &GlobalTransform,
        &mut PreviousPosition,
    )>,
    mut collisions: MessageWriter<Collision>,
    mut scratch: Local<CollisionScratch>,
) {
    let CollisionScratch {
        finder,
        bodies,
        entities,
        contacts,
    } = &mut *scratch;
    bodies.clear();
    entities.clear();
    for (entity, collider, layers, global, mut previous) in &mut colliders {
        let affine = global.affine();
        let end = global.translation();
        let scale = affine
            .matrix3
            .x_axis
            .length()
            .max(affine.matrix3.y_axis.length())
            .max(affine.matrix3.z_axis.length());
        let start = previous.0.unwrap_or(end);
        bodies.push(Body::swept(
            entity.to_bits(),
            start,
            end,
            collider.radius * scale,
            *layers,
        ));
        entities.push(entity);
        previous.0 = Some(end);
    }
    finder.find_pairs_into(bodies, contacts);
    collisions.write_batch(contacts.iter().map(|c| Collision {
        a: entities[c.a],
        b: entities[c.b],
        point: c.point,
        normal: c.normal,
        time_of_impact: c.time_of_impact,
    }));
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{
        app::{App, Time, Update},
        collision::CollisionPlugin,
        transform::{Transform, TransformPlugin},
    };
    use bevy_ecs::hierarchy::ChildOf;
    use glam::Vec3;
    use std::time::Duration;

    const PLAYER: CollisionLayers = CollisionLayers::new(1 << 0, u32::MAX);
    const ENEMY: CollisionLayers = CollisionLayers::new(1 << 1, u32::MAX);
    const PROJECTILE: CollisionLayers = CollisionLayers::new(1 << 2, 1 << 1);

    /// Units per second along +Z, applied by the test's own `Update` system.
    #[derive(Component)]
    struct Velocity(Vec3);

    #[derive(Resource, Default)]
    struct Seen(Vec<(u64, Collision)>);

    fn app() -> App {
        let mut app = App::new();
        app.insert_resource(Time::fixed(Duration::from_secs_f64(1.0 / 60.0)))
            .init_resource::<Seen>()
            .add_plugins((TransformPlugin, CollisionPlugin))
            .add_systems(
                Update,
                (
                    |mut q: Query<(&mut Transform, &Velocity)>, time: Res<Time>| {
                        for (mut t, v) in &mut q {
                            t.translation += v.0 * time.delta_secs();
                        }
                    },
                    |mut r: MessageReader<Collision>, time: Res<Time>, mut seen: ResMut<Seen>| {
                        let frame = time.frame_count();
                        seen.0.extend(r.read().map(|c| (frame, *c)));
                    },
                ),
            );
        app
    }

    #[test]
    fn projectile_fired_from_the_player_hits_the_enemy_once_through_the_app() {
        let mut app = app();
        let world = app.world_mut();
        let player = world
            .spawn((Collider::sphere(1.0), PLAYER, Transform::IDENTITY))
            .id();
        let enemy = world
            .spawn((
                Collider::sphere(0.5),
                ENEMY,
                Transform::from_xyz(0.0, 0.2, 40.0),
            ))
            .id();
        // 1,000 units/s: 16.7 units a step, far more than the enemy's diameter. Fired from the
        // player's centre: its first step sweeps out through the player.
        let projectile = world
            .spawn((
                Collider::sphere(0.05),
                PROJECTILE,
                Transform::IDENTITY,
                PreviousPosition(Some(Vec3::ZERO)),
                Velocity(Vec3::new(0.0, 0.0, 1000.0)),
            ))
            .id();
        for _ in 0..8 {
            app.update();
        }
        let seen = &app.world().resource::<Seen>().0;
        assert_eq!(
            seen.len(),
            1,
            "exactly one hit, never with the shooter: {seen:?}"
        );
        let (frame, hit) = seen[0];
        // Frame 1 sweeps z 0..16.7 (through the player), frame 2 16.7..33.3, frame 3
        // 33.3..50 hits; the message is read in frame 4's Update.
        assert_eq!(frame, 4, "read in the Update after the step that hit");
        let (a, b) = if enemy.to_bits() < projectile.to_bits() {
            (enemy, projectile)
        } else {
            (projectile, enemy)
        };
        assert_eq!((hit.a, hit.b), (a, b), "a is the lower entity");
        // Contact when the projectile is 0.55 from the enemy's centre (0, 0.2, 40).
        let z = 40.0 - (0.55f32 * 0.55 - 0.2 * 0.2).sqrt();
        let toi = (z - 1000.0 / 30.0) / (1000.0 / 60.0);
        assert!(
            (hit.time_of_impact - toi).abs() < 1e-4,
            "time of impact {} against {toi}",
            hit.time_of_impact
        );
        let enemy_centre = Vec3::new(0.0, 0.2, 40.0);
        assert!(
            (hit.point.distance(enemy_centre) - 0.5).abs() < 1e-4,
            "the contact point is on the enemy's surface: {hit:?}"
        );
        let toward_enemy = (enemy_centre - hit.point).normalize();
        let expected_normal = if hit.a == enemy {
            -toward_enemy
        } else {
            toward_enemy
        };
        assert!(
            hit.normal.distance(expected_normal) < 1e-4,
            "the normal points from a to b: {hit:?}"
        );
        let previous = app.world().get::<PreviousPosition>(projectile);
        let last_z = previous.and_then(|p| p.0).map_or(f32::NAN, |p| p.z);
        assert!(
            (last_z - 8.0 * 1000.0 / 60.0).abs() < 1e-3,
            "the system keeps the position it tested last: {last_z}"
        );
        assert!(app.world().get::<PreviousPosition>(player).is_some());
    }

    #[test]
    fn radius_follows_the_largest_world_scale_axis() {
        let mut app = app();
        let world = app.world_mut();
        let parent = world
            .spawn(Transform::from_xyz(0.0, 0.0, 0.0).with_scale(Vec3::new(1.0, 3.0, 1.0)))
            .id();
        // Local radius 1 under a parent scaled 3 on Y: world radius 3, reaching x = 3.
        world.spawn((Collider::sphere(1.0), Transform::IDENTITY, ChildOf(parent)));
        let near = world
            .spawn((Collider::sphere(0.5), Transform::from_xyz(3.4, 0.0, 0.0)))
            .id();
        let far = world
            .spawn((Collider::sphere(0.5), Transform::from_xyz(-3.6, 0.0, 0.0)))
            .id();
        app.update();
        app.update();
        let seen = &app.world().resource::<Seen>().0;
        let touched: Vec<Entity> = seen.iter().flat_map(|(_, c)| [c.a, c.b]).collect();
        assert!(
            touched.contains(&near),
            "3.4 - 0.5 is inside the scaled radius: {seen:?}"
        );
        assert!(
            !touched.contains(&far),
            "-3.6 + 0.5 is outside it: {seen:?}"
        );
    }
}
