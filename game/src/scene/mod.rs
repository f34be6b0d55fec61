//! Scene files: the RON format, loading it into entities, and reloading it in place.
mod format;
mod spawn;

pub use format::SceneError;
pub use spawn::{ModelCache, SceneEntity, SceneInfo, apply_scene, prepare_scene, sun_direction};

use bevy_ecs::prelude::*;
use std::path::Path;

/// Loads the scene at `path` into `world`, replacing the current one. On error nothing changes
/// (the current scene stays) and the error is returned.
pub fn load_scene(world: &mut World, path: &Path) -> Result<Entity, SceneError> {
    world.init_resource::<ModelCache>();
    let prepared = prepare_scene(world, path)?;
    Ok(apply_scene(world, prepared))
}

#[cfg(test)]
mod tests {
    use super::*;
    use bevy_ecs::hierarchy::ChildOf;
    use engine::{
        assets::{Assets, MeshData, TextureData},
        render::{CockpitLayer, Mesh},
        transform::Transform,
    };
    use glam::{Quat, Vec3};
    use std::path::PathBuf;

    fn world() -> World {
        let mut world = World::new();
        world.init_resource::<Assets<MeshData>>();
        world.init_resource::<Assets<TextureData>>();
        world
    }

    fn scenes() -> PathBuf {
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../assets/scenes")
    }

    #[test]
    fn default_scene_puts_the_cockpit_on_the_camera_with_the_seed_transform() {
        let mut world = world();
        let camera = load_scene(&mut world, &scenes().join("cockpit.ron"));
        let camera = camera.map_err(|e| e.to_string());
        assert!(camera.is_ok(), "the default scene loads: {camera:?}");
        let mut q = world.query::<(
            &SceneEntity,
            &Transform,
            &ChildOf,
            Option<&CockpitLayer>,
            Option<&Mesh>,
        )>();
        let cockpit = q.iter(&world).find(|(e, ..)| e.name == "cockpit");
        let Some((_, t, parent, layer, mesh)) = cockpit else {
            panic!("a `cockpit` entity with a parent");
        };
        assert_eq!(
            Ok(parent.parent()),
            camera,
            "the cockpit is a child of the player camera"
        );
        assert!(
            layer.is_some() && mesh.is_some(),
            "drawn, in the cockpit layer"
        );
        assert!((t.translation - Vec3::new(0.0, -0.8, 2.1)).length() < 1e-6);
        assert!((t.scale - Vec3::splat(0.05)).length() < 1e-6);
        assert!(
            t.rotation
                .angle_between(Quat::from_rotation_y(std::f32::consts::PI))
                < 1e-4,
            "180° about Y"
        );
    }

    #[test]
    fn stress_scene_has_ten_thousand_entities() {
        let mut world = world();
        let loaded =
            load_scene(&mut world, &scenes().join("stress.ron")).map_err(|e| e.to_string());
        assert!(loaded.is_ok(), "{loaded:?}");
        let drawn = world.query::<&Mesh>().iter(&world).count();
        assert!(drawn >= 10_000, "10,000 asteroids and the cockpit: {drawn}");
    }

    #[test]
    fn a_broken_reload_keeps_the_current_scene_and_the_camera() {
        let mut world = world();
        let camera = load_scene(&mut world, &scenes().join("cockpit.ron")).ok();
        let before = world.query::<&SceneEntity>().iter(&world).count();
        if let Some(c) = camera
            && let Some(mut t) = world.get_mut::<Transform>(c)
        {
            t.translation = Vec3::new(1.0, 2.0, 3.0);
        }
        let dir = std::env::temp_dir().join(format!("scene-reload-{}", std::process::id()));
        std::fs::create_dir_all(&dir).ok();
        let broken = dir.join("broken.ron");
        std::fs::write(&broken, "(entities: [(name: \"a\", mesh: \"nope.obj\")])").ok();
        let err = load_scene(&mut world, &broken)
            .map(|_| ())
            .map_err(|e| e.to_string());
        assert!(
            err.as_ref()
                .is_err_and(|e| e.contains("broken.ron:1") && e.contains("nope.obj")),
            "{err:?}"
        );
        assert_eq!(
            world.query::<&SceneEntity>().iter(&world).count(),
            before,
            "nothing was removed"
        );
        let again = load_scene(&mut world, &scenes().join("cockpit.ron")).ok();
        assert_eq!(again, camera, "a reload keeps the camera entity");
        let t = again
            .and_then(|c| world.get::<Transform>(c))
            .map(|t| t.translation);
        assert_eq!(t, Some(Vec3::new(1.0, 2.0, 3.0)), "… and where it is");
        assert_eq!(
            world.query::<&SceneEntity>().iter(&world).count(),
            before,
            "old entities replaced, not added to"
        );
    }

    #[test]
    fn unknown_parents_and_cycles_are_errors_on_their_line() {
        let dir = std::env::temp_dir().join(format!("scene-parents-{}", std::process::id()));
        std::fs::create_dir_all(&dir).ok();
        let rock = scenes().join("../asteroids/asteroid_a.obj");
        let rock = rock.to_string_lossy();
        let cases = [
            (
                format!(
                    "(entities: [\n(name: \"a\", mesh: \"{rock}\", parent: \"b\"),\n(name: \"b\", mesh: \"{rock}\", parent: \"a\"),\n])"
                ),
                ":2: entity `a` is its own ancestor",
            ),
            (
                format!("(entities: [\n\n(name: \"a\", mesh: \"{rock}\", parent: \"zz\"),\n])"),
                ":3: entity `a`: parent `zz`",
            ),
        ];
        for (i, (text, want)) in cases.iter().enumerate() {
            let path = dir.join(format!("case{i}.ron"));
            std::fs::write(&path, text).ok();
            let err = load_scene(&mut world(), &path)
                .map(|_| ())
                .map_err(|e| e.to_string());
            assert!(
                err.as_ref().is_err_and(|e| e.contains(want)),
                "expected {want:?}, got {err:?}"
            );
        }
    }
}
