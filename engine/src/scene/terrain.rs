//! The scene file's `terrain` field: a terrain descriptor loaded in [`prepare_scene`] (a bad
//! descriptor or image fails the whole load, the error naming the file), spawned as the
//! [`Terrain`] entity in [`apply_scene`], and its files watched by hot reload (F6 too).
//!
//! [`prepare_scene`]: super::prepare_scene
//! [`apply_scene`]: super::apply_scene
use super::error::SceneError;
use super::format::line_of;
use crate::assets::{Assets, Handle};
use crate::ron_file::RonFileError;
use crate::terrain::{LodSettings, Terrain, TerrainData, TerrainError, TerrainMaterial};
use crate::transform::Transform;
use bevy_ecs::prelude::*;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// `terrain: Some((file: "../terrain/terrain.ron", position: (0, -300, 0)))`: a terrain
/// descriptor (relative to the scene file) placed with its centre at `position`, plus
/// optional lighting constants and level-of-detail settings (defaults: [`TerrainMaterial`],
/// [`LodSettings`]).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TerrainDesc {
    /// The descriptor (`terrain.ron`), relative to the scene file.
    pub file: String,
    /// World position of the field's centre at height 0.
    #[serde(default)]
    pub position: (f32, f32, f32),
    /// Diffuse weight (default 1).
    #[serde(default)]
    pub c_d: Option<f32>,
    /// Specular weight (default 0.05).
    #[serde(default)]
    pub c_s: Option<f32>,
    /// Ambient weight (default 1).
    #[serde(default)]
    pub c_a: Option<f32>,
    /// Specular exponent (default 16).
    #[serde(default)]
    pub shininess: Option<f32>,
    /// Quads per patch side, a power of two 4..=256 (default 16).
    #[serde(default)]
    pub lod_grid: Option<u32>,
    /// Finest level's range in leaf widths (default 5; raised for steep fields).
    #[serde(default)]
    pub lod_range_factor: Option<f32>,
}

impl TerrainDesc {
    fn lod(&self) -> LodSettings {
        let l = LodSettings::default();
        LodSettings {
            grid: self.lod_grid.unwrap_or(l.grid),
            range_factor: self.lod_range_factor.unwrap_or(l.range_factor),
            morph_fraction: l.morph_fraction,
        }
    }

    fn terrain(&self, data: Handle<TerrainData>) -> Terrain {
        let m = TerrainMaterial::default();
        Terrain {
            data,
            lod: self.lod(),
            material: TerrainMaterial {
                c_d: self.c_d.unwrap_or(m.c_d),
                c_s: self.c_s.unwrap_or(m.c_s),
                c_a: self.c_a.unwrap_or(m.c_a),
                shininess: self.shininess.unwrap_or(m.shininess),
            },
        }
    }
}

/// A loaded scene terrain, not yet in any store.
#[derive(Debug)]
pub(crate) struct LoadedTerrain {
    data: TerrainData,
    desc: TerrainDesc,
}

impl LoadedTerrain {
    /// World height of the surface at world (x, z) once placed; `None` outside the field.
    pub(crate) fn height_at(&self, x: f32, z: f32) -> Option<f32> {
        let (px, py, pz) = self.desc.position;
        Some(self.data.height_at(x - px, z - pz)? + py)
    }
}

/// The terrain entity and data the loaded scene made, so the next scene load replaces (and
/// frees) them and leaves a terrain spawned by game code alone. Written by [`apply`].
#[derive(Resource, Debug, Clone, Copy)]
pub(crate) struct SceneTerrain {
    entity: Entity,
    data: Handle<TerrainData>,
}

/// Loads the scene's terrain descriptor. A bad descriptor, image or setting is a
/// [`SceneError::Terrain`] on the `terrain` field's line, naming the file.
pub(crate) fn load(
    scene: &Path,
    text: &str,
    dir: &Path,
    desc: &TerrainDesc,
) -> Result<LoadedTerrain, SceneError> {
    let error = |source: TerrainError| SceneError::Terrain {
        path: scene.to_path_buf(),
        line: line_of(text, "terrain:"),
        source: Box::new(source),
    };
    let data = TerrainData::load(&dir.join(&desc.file)).map_err(error)?;
    // Settings are checked now, so a bad one fails the load instead of the first frame.
    if let Err(e) = crate::terrain::LodTree::new(&data, desc.lod()) {
        return Err(RonFileError::Invalid {
            path: scene.to_path_buf(),
            line: line_of(text, "lod_"),
            message: e.to_string(),
        }
        .into());
    }
    Ok(LoadedTerrain {
        data,
        desc: desc.clone(),
    })
}

/// Spawns the scene's terrain (its data in [`Assets<TerrainData>`]) or, for a scene without
/// one, despawns the terrain the previous scene made and removes its data.
pub(crate) fn apply(world: &mut World, terrain: Option<LoadedTerrain>) {
    world.init_resource::<Assets<TerrainData>>();
    if let Some(old) = world.remove_resource::<SceneTerrain>() {
        if let Ok(e) = world.get_entity_mut(old.entity) {
            e.despawn();
        }
        world.resource_mut::<Assets<TerrainData>>().remove(old.data);
    }
    if let Some(LoadedTerrain { data, desc }) = terrain {
        let handle = world.resource_mut::<Assets<TerrainData>>().add(data);
        let (x, y, z) = desc.position;
        let entity = world
            .spawn((
                desc.terrain(handle),
                Transform::from_translation(glam::Vec3::new(x, y, z)),
            ))
            .id();
        world.insert_resource(SceneTerrain {
            entity,
            data: handle,
        });
    }
}

/// The scene terrain's files (descriptor, height, colour and normal images), for hot reload.
pub(crate) fn watched_files(world: &World) -> Vec<(PathBuf, Handle<TerrainData>)> {
    let Some(scene) = world.get_resource::<SceneTerrain>() else {
        return Vec::new();
    };
    world
        .get_resource::<Assets<TerrainData>>()
        .and_then(|a| a.get(scene.data))
        .map(|t| t.sources.iter().map(|p| (p.clone(), scene.data)).collect())
        .unwrap_or_default()
}

/// Loads the terrain again after one of its files was edited and swaps it in
/// ([`Assets::replace`] bumps the generation, so the renderer uploads again and drops the old
/// copy). On error the last good terrain stays and the error is returned.
pub(crate) fn reload(world: &mut World, handle: Handle<TerrainData>) -> Result<(), TerrainError> {
    if let Some(data) = read_again(world, handle)? {
        world
            .resource_mut::<Assets<TerrainData>>()
            .replace(handle, data);
    }
    Ok(())
}

/// Reads a terrain whose maps were released again and puts it back in place (the same asset:
/// no generation bump), for a renderer that lost its GPU copy.
pub(crate) fn restore(world: &mut World, handle: Handle<TerrainData>) -> Result<(), TerrainError> {
    if let Some(data) = read_again(world, handle)?
        && let Some(slot) = world.resource_mut::<Assets<TerrainData>>().get_mut(handle)
    {
        *slot = data;
    }
    Ok(())
}

/// The terrain at `handle` read again from its descriptor; `None` when it has none.
fn read_again(
    world: &World,
    handle: Handle<TerrainData>,
) -> Result<Option<TerrainData>, TerrainError> {
    let Some(descriptor) = world
        .get_resource::<Assets<TerrainData>>()
        .and_then(|a| a.get(handle))
        .and_then(|t| t.sources.first().cloned())
    else {
        return Ok(None);
    };
    TerrainData::load(&descriptor).map(Some)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::scene::{load_scene, reload_changed_assets};

    fn write_terrain(dir: &Path, side: u32, level: u16) {
        std::fs::create_dir_all(dir).unwrap();
        image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::from_pixel(
            side,
            side,
            image::Luma([level]),
        )
        .save(dir.join("height.png"))
        .unwrap();
        for name in ["color.png", "normal.png"] {
            image::RgbImage::from_pixel(2, 2, image::Rgb([128, 255, 128]))
                .save(dir.join(name))
                .unwrap();
        }
        std::fs::write(
            dir.join("terrain.ron"),
            "(height: \"height.png\", color: \"color.png\", normal: \"normal.png\", \
             size: 100.0, height_scale: 20.0)",
        )
        .unwrap();
    }

    fn terrain_height(world: &mut World, x: f32, z: f32) -> Option<f32> {
        let (t, at) = world
            .query::<(&Terrain, &Transform)>()
            .iter(world)
            .next()
            .map(|(t, at)| (*t, at.translation))?;
        t.height_at(world.resource::<Assets<TerrainData>>(), at, x, z)
    }

    #[test]
    fn a_scene_terrain_is_spawned_at_its_position_and_replaced_on_reload() {
        let root = tempfile::tempdir().unwrap();
        write_terrain(&root.path().join("terrain"), 17, 65535);
        let scenes = root.path().join("scenes");
        std::fs::create_dir_all(&scenes).unwrap();
        let scene = scenes.join("s.ron");
        std::fs::write(
            &scene,
            "(\n  terrain: Some((file: \"../terrain/terrain.ron\", position: (10, -30, 0), \
             c_s: 0.2)),\n)\n",
        )
        .unwrap();
        let mut world = World::new();
        load_scene(&mut world, &scene).unwrap();
        // Full height 20 placed at y = -30.
        assert_eq!(terrain_height(&mut world, 10.0, 0.0), Some(-10.0));
        assert_eq!(
            terrain_height(&mut world, 61.0, 0.0),
            None,
            "outside the field"
        );
        for _ in 0..3 {
            load_scene(&mut world, &scene).unwrap();
        }
        let count = world.query::<&Terrain>().iter(&world).count();
        assert_eq!(count, 1, "reloads replace the terrain entity");
        assert_eq!(world.resource::<Assets<TerrainData>>().len(), 1);
        std::fs::write(&scene, "()\n").unwrap();
        load_scene(&mut world, &scene).unwrap();
        assert_eq!(world.query::<&Terrain>().iter(&world).count(), 0);
        assert!(world.resource::<Assets<TerrainData>>().is_empty());
    }

    #[test]
    fn on_ground_stands_an_entity_on_the_terrain_and_is_refused_where_it_cannot() {
        let root = tempfile::tempdir().unwrap();
        write_terrain(&root.path().join("terrain"), 17, 65535);
        std::fs::write(
            root.path().join("tri.obj"),
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
        )
        .unwrap();
        let scene = root.path().join("s.ron");
        let write = |entities: &str, terrain: bool| {
            let terrain = if terrain {
                "terrain: Some((file: \"terrain/terrain.ron\", position: (10, -30, 0))),"
            } else {
                ""
            };
            std::fs::write(
                &scene,
                format!("(\n  {terrain}\n  entities: [\n{entities}\n  ],\n)\n"),
            )
            .unwrap();
        };
        let rock = |extra: &str| {
            format!(
                "    (name: \"rock\", mesh: \"tri.obj\", transform: (translation: (20, 500, 5)), \
                 {extra}),"
            )
        };
        write(&rock("on_ground: Some(1.5)"), true);
        let mut world = World::new();
        load_scene(&mut world, &scene).unwrap();
        let y = world
            .query::<(&crate::scene::SceneEntity, &Transform)>()
            .iter(&world)
            .find(|(e, _)| e.name == "rock")
            .map(|(_, t)| t.translation);
        // The field's full height 20 placed at y = -30, plus 1.5.
        assert_eq!(y, Some(glam::Vec3::new(20.0, -8.5, 5.0)));
        for (entities, terrain, why) in [
            (
                rock("on_ground: Some(0)"),
                false,
                "the scene has no terrain",
            ),
            (
                rock("on_ground: Some(0), parent: Some(\"camera\")"),
                true,
                "it has a parent",
            ),
            (
                "    (name: \"rock\", mesh: \"tri.obj\", transform: (translation: (90, 0, 0)), \
                 on_ground: Some(0)),"
                    .to_owned(),
                true,
                "outside the terrain",
            ),
        ] {
            write(&entities, terrain);
            let err = load_scene(&mut world, &scene).unwrap_err().to_string();
            assert!(
                err.contains("s.ron:4") && err.contains("rock") && err.contains(why),
                "{err}"
            );
        }
    }

    #[test]
    fn a_bad_terrain_fails_the_load_naming_the_file_and_keeps_the_last_one() {
        let root = tempfile::tempdir().unwrap();
        let dir = root.path().join("t");
        write_terrain(&dir, 9, 1000);
        let scene = root.path().join("s.ron");
        std::fs::write(
            &scene,
            "(\n  ambient: (1, 1, 1),\n  terrain: Some((file: \"t/terrain.ron\")),\n)\n",
        )
        .unwrap();
        let mut world = World::new();
        load_scene(&mut world, &scene).unwrap();
        let before = terrain_height(&mut world, 0.0, 0.0);
        assert!(before.is_some());
        image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::new(10, 10)
            .save(dir.join("height.png"))
            .unwrap();
        let err = load_scene(&mut world, &scene).unwrap_err();
        let text = err.to_string();
        assert!(
            matches!(err, SceneError::Terrain { line: 3, .. }) && text.contains("height.png"),
            "names the scene line and the image: {text}"
        );
        assert_eq!(
            terrain_height(&mut world, 0.0, 0.0),
            before,
            "the last terrain stays"
        );
    }

    #[test]
    fn an_edited_height_image_is_hot_reloaded() {
        let root = tempfile::tempdir().unwrap();
        let dir = root.path().join("t");
        write_terrain(&dir, 9, 0);
        let scene = root.path().join("s.ron");
        std::fs::write(&scene, "(terrain: Some((file: \"t/terrain.ron\")))").unwrap();
        let mut world = World::new();
        load_scene(&mut world, &scene).unwrap();
        assert_eq!(terrain_height(&mut world, 0.0, 0.0), Some(0.0));
        // A different size changes the file's stamp even within one clock tick.
        write_terrain(&dir, 17, 65535);
        let report = reload_changed_assets(&mut world);
        assert!(report.errors.is_empty(), "{:?}", report.errors);
        assert_eq!(
            terrain_height(&mut world, 0.0, 0.0),
            Some(20.0),
            "the edit shows"
        );
    }
}
