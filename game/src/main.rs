//! The cockpit demo.
//!
//! Until the renderer and window layer land, this runs the engine's frame headless: the player
//! camera flies forward for a second at a fixed 1/60 s step with the cockpit attached as its
//! child, and the world positions of both are printed each quarter second.
use anyhow::Result;
use bevy_ecs::{hierarchy::ChildOf, prelude::*};
use engine::{
    app::{App, Time, Update},
    camera::{Camera, CameraPlugin},
    input::InputPlugin,
    transform::{GlobalTransform, Transform, TransformPlugin},
};
use glam::{Quat, Vec3};
use std::{f32::consts::PI, time::Duration};

#[derive(Component)]
struct Player;

#[derive(Component)]
struct Cockpit;

fn fly(time: Res<Time>, mut players: Query<&mut Transform, With<Player>>) {
    for mut t in &mut players {
        let forward = t.forward();
        t.translation += forward * 10.0 * time.delta_secs();
        t.rotate_y(0.2 * time.delta_secs());
    }
}

fn main() -> Result<()> {
    env_logger::init();
    let mut app = App::new();
    app.add_plugins((InputPlugin, TransformPlugin, CameraPlugin))
        .insert_resource(Time::fixed(Duration::from_secs_f64(1.0 / 60.0)))
        .add_systems(Update, fly);
    let camera = app
        .world_mut()
        .spawn((
            Player,
            Camera::default(),
            Transform::from_xyz(0.0, 2.0, -10.0),
        ))
        .id();
    app.world_mut().spawn((
        Cockpit,
        ChildOf(camera),
        Transform::from_xyz(0.0, -0.8, 2.1)
            .with_rotation(Quat::from_rotation_y(PI))
            .with_scale(Vec3::splat(0.05)),
    ));
    for frame in 1..=60 {
        app.update();
        if frame % 15 == 0 {
            let world = app.world_mut();
            let mut q = world.query_filtered::<&GlobalTransform, With<Cockpit>>();
            let cockpit = q.iter(world).next().map(GlobalTransform::translation);
            let eye = world
                .get::<GlobalTransform>(camera)
                .map(GlobalTransform::translation);
            println!("frame {frame:2}: eye {eye:?}, cockpit origin {cockpit:?}");
        }
    }
    Ok(())
}
