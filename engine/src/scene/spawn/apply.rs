//! Applying a [`PreparedScene`]: the previous scene's entities go, the planned ones are spawned
//! with their parts and parents, the player camera is placed or kept, and the lights, clear
//! colour, skybox and terrain follow the file.
use super::import::Part;
use super::plan::{ParentRef, PreparedScene};
use crate::scene::components::{PlayerCamera, SceneEntity, SceneInfo};
use crate::scene::format::{CameraDesc, Layer, SceneFile, SunDesc};
use crate::scene::{effects, reload, skybox, terrain as scene_terrain};
use crate::{
    camera::Camera,
    flight::{FlightSettings, FlightState},
    render::{AmbientLight, ClearColor, CockpitLayer, DirectionalLight},
    transform::Transform,
};
use bevy_ecs::{hierarchy::ChildOf, prelude::*};
use glam::{Vec3, Vec4};

/// Replaces the current scene's entities with `scene`'s, sets the lights, clear colour and
/// [`Skybox`](crate::render::Skybox) (see [`skybox::apply`]), and
/// spawns the player camera if there is none yet. An existing camera keeps its place (reload);
/// only its flight settings and lens follow the file. Returns the camera entity.
pub fn apply_scene(world: &mut World, scene: PreparedScene) -> Entity {
    let old: Vec<Entity> = world
        .query_filtered::<Entity, With<SceneEntity>>()
        .iter(world)
        .collect();
    for entity in old {
        if let Ok(e) = world.get_entity_mut(entity) {
            e.despawn();
        }
    }
    let camera_entity = place_camera(world, &scene.file.camera);
    let mut ids: Vec<Entity> = Vec::with_capacity(scene.plans.len());
    let mut count = 0;
    for plan in &scene.plans {
        let tag = SceneEntity {
            name: plan.name.clone(),
        };
        let mut e = world.spawn((tag.clone(), plan.transform));
        if plan.layer == Layer::Cockpit {
            e.insert(CockpitLayer);
        }
        let id = e.id();
        count += 1;
        count += spawn_parts(world, id, &plan.parts, |child, part| {
            child.insert(tag.clone());
            if let Some(lods) = scene.lods.get(&part.mesh.mesh) {
                child.insert(lods.clone());
            }
            if plan.layer == Layer::Cockpit {
                child.insert(CockpitLayer);
            }
        });
        ids.push(id);
    }
    for (plan, &id) in scene.plans.iter().zip(&ids) {
        let parent = match plan.parent {
            ParentRef::Root => continue,
            ParentRef::Camera => camera_entity,
            ParentRef::Entity(i) => match ids.get(i) {
                Some(&p) => p,
                None => continue,
            },
        };
        if let Ok(mut e) = world.get_entity_mut(id) {
            e.insert(ChildOf(parent));
        }
    }
    count += effects::spawn_effects(world, &scene.effects, camera_entity, |i| {
        ids.get(i).copied()
    });
    apply_lights(world, &scene.file);
    skybox::apply(world, scene.skybox);
    scene_terrain::apply(world, scene.terrain);
    world.insert_resource(SceneInfo {
        path: scene.path.clone(),
        names: scene.file.entities.iter().map(|e| e.name.clone()).collect(),
        entity_count: count,
        warnings: scene.warnings.clone(),
        error: reload::outstanding_error(world),
        sun: scene.file.sun.clone(),
    });
    reload::watch_loaded_files(world);
    camera_entity
}

/// Spawns the player camera at the file's start, or updates an existing one's lens and speeds.
fn place_camera(world: &mut World, cam: &CameraDesc) -> Entity {
    let settings = FlightSettings {
        speed: cam.speed,
        boost: cam.boost,
        ..FlightSettings::default()
    };
    let lens = Camera {
        fov_y_radians: cam.fov_y_degrees.to_radians(),
        near: cam.near,
        far: cam.far,
        ..Camera::default()
    };
    let existing = world
        .query_filtered::<Entity, With<PlayerCamera>>()
        .iter(world)
        .next();
    if let Some(id) = existing
        && let Ok(mut e) = world.get_entity_mut(id)
    {
        e.insert(settings);
        if let Some(mut c) = e.get_mut::<Camera>() {
            c.fov_y_radians = lens.fov_y_radians;
            c.near = lens.near;
            c.far = lens.far;
        }
        return id;
    }
    world
        .spawn((
            PlayerCamera,
            lens,
            settings,
            FlightState::default(),
            cam.start_transform(),
        ))
        .id()
}

/// The unit vector towards a sun at `azimuth` (0 = +Z, 90 = +X) and `elevation` degrees.
pub fn sun_direction(sun: &SunDesc) -> Vec3 {
    let (az, el) = (
        sun.azimuth_degrees.to_radians(),
        sun.elevation_degrees.to_radians(),
    );
    Vec3::new(el.cos() * az.sin(), el.sin(), el.cos() * az.cos())
}

fn apply_lights(world: &mut World, file: &SceneFile) {
    world.insert_resource(DirectionalLight {
        direction: sun_direction(&file.sun),
        color: Vec3::from(file.sun.color),
    });
    world.insert_resource(AmbientLight {
        color: Vec3::from(file.ambient),
    });
    world.insert_resource(ClearColor(Vec4::from((Vec3::from(file.clear_color), 1.0))));
}

/// Puts `parts` on `root` (one part) or on new children of it (several), calling `extra` on
/// each entity that draws. Returns how many children were spawned.
pub(super) fn spawn_parts(
    world: &mut World,
    root: Entity,
    parts: &[Part],
    mut extra: impl FnMut(&mut EntityWorldMut<'_>, &Part),
) -> usize {
    match parts {
        [only] => {
            if let Ok(mut e) = world.get_entity_mut(root) {
                e.insert((only.mesh, only.material, only.model));
                extra(&mut e, only);
            }
            0
        }
        parts => {
            for part in parts {
                let mut child = world.spawn((
                    Transform::IDENTITY,
                    part.mesh,
                    part.material,
                    part.model,
                    ChildOf(root),
                ));
                extra(&mut child, part);
            }
            parts.len()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_support::{scenes, world};
    use crate::scene::{SceneEntity, load_scene};
    use crate::{
        render::{CockpitLayer, Mesh},
        transform::Transform,
    };
    use bevy_ecs::hierarchy::ChildOf;
    use glam::{Quat, Vec3};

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
}
