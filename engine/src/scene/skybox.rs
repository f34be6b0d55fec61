//! The scene file's `skybox` field: a cubemap folder loaded in [`prepare_scene`] (a broken face
//! fails the whole load, the error naming the face file), made the [`Skybox`] in
//! [`apply_scene`], and its face files watched by hot reload.
//!
//! [`prepare_scene`]: super::prepare_scene
//! [`apply_scene`]: super::apply_scene
use super::components::TextureLimits;
use super::error::SceneError;
use super::format::line_of;
use crate::assets::{Assets, CubemapData, CubemapError, Handle, load_cubemap, load_cubemap_folder};
use crate::render::Skybox;
use bevy_ecs::prelude::*;
use std::path::{Path, PathBuf};

/// The cubemap the loaded scene put in [`Skybox`], so the next scene load replaces (and frees)
/// it and leaves a sky set by game code alone. Written by [`apply`].
#[derive(Resource, Debug, Clone, Copy)]
pub(crate) struct SceneSkybox(pub Handle<CubemapData>);

/// Loads the cubemap folder `dir` named by the scene file `scene` (whose text is `text`) at
/// the device's texture size limit. A missing, broken, non-square or odd-sized face is a
/// [`SceneError::Skybox`] on the `skybox` field's line, naming the face file.
pub(crate) fn load(
    world: &World,
    scene: &Path,
    text: &str,
    dir: &Path,
) -> Result<CubemapData, SceneError> {
    let limit = TextureLimits::max_dimension_in(world);
    load_cubemap_folder(dir, limit).map_err(|source| SceneError::Skybox {
        path: scene.to_path_buf(),
        line: line_of(text, "skybox"),
        source: Box::new(source),
    })
}

/// Makes `cubemap` the [`Skybox`] (in [`Assets<CubemapData>`]), or, for a scene without one,
/// removes the sky the previous scene set. The previous scene's cubemap leaves its store, so
/// reloads never pile up cubemaps; the renderer drops its GPU copy when the handle changes.
pub(crate) fn apply(world: &mut World, cubemap: Option<CubemapData>) {
    world.init_resource::<Assets<CubemapData>>();
    if let Some(SceneSkybox(old)) = world.remove_resource::<SceneSkybox>() {
        if world
            .get_resource::<Skybox>()
            .is_some_and(|s| s.cubemap == old)
        {
            world.remove_resource::<Skybox>();
        }
        world.resource_mut::<Assets<CubemapData>>().remove(old);
    }
    if let Some(cubemap) = cubemap {
        let handle = world.resource_mut::<Assets<CubemapData>>().add(cubemap);
        world.insert_resource(Skybox { cubemap: handle });
        world.insert_resource(SceneSkybox(handle));
    }
}

/// The face files of the scene's sky, for hot reload to watch.
pub(crate) fn watched_faces(world: &World) -> Vec<(PathBuf, Handle<CubemapData>)> {
    let Some(SceneSkybox(handle)) = world.get_resource::<SceneSkybox>().copied() else {
        return Vec::new();
    };
    world
        .get_resource::<Assets<CubemapData>>()
        .and_then(|a| a.get(handle))
        .map(|c| c.sources.iter().map(|p| (p.clone(), handle)).collect())
        .unwrap_or_default()
}

/// Loads the six faces of the scene's sky again after one was edited and swaps them in
/// ([`Assets::replace`] bumps the generation, so the renderer uploads again and drops the old
/// copy). On error the last good sky stays and the error is returned.
pub(crate) fn reload(world: &mut World, handle: Handle<CubemapData>) -> Result<(), CubemapError> {
    if let Some(cubemap) = read_again(world, handle)? {
        world
            .resource_mut::<Assets<CubemapData>>()
            .replace(handle, cubemap);
    }
    Ok(())
}

/// Reads the faces of a sky whose texels were released again and puts them back in place
/// (the same asset: no generation bump), for a renderer that lost its GPU copy.
pub(crate) fn restore(world: &mut World, handle: Handle<CubemapData>) -> Result<(), CubemapError> {
    if let Some(cubemap) = read_again(world, handle)?
        && let Some(slot) = world.resource_mut::<Assets<CubemapData>>().get_mut(handle)
    {
        *slot = cubemap;
    }
    Ok(())
}

/// The sky at `handle` read again from its six face files; `None` when it has no such files.
fn read_again(
    world: &World,
    handle: Handle<CubemapData>,
) -> Result<Option<CubemapData>, CubemapError> {
    let limit = TextureLimits::max_dimension_in(world);
    let Some(sources) = world
        .get_resource::<Assets<CubemapData>>()
        .and_then(|a| a.get(handle))
        .map(|c| c.sources.clone())
    else {
        return Ok(None);
    };
    let Ok(paths) = <[PathBuf; 6]>::try_from(sources) else {
        return Ok(None);
    };
    load_cubemap(&paths, limit).map(Some)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::assets::CubeFace;
    use crate::scene::{SceneError, load_scene, reload_changed_assets};

    fn write_faces(dir: &Path, size: u32, shade: u8) {
        std::fs::create_dir_all(dir).unwrap();
        for face in CubeFace::ALL {
            image::RgbImage::from_pixel(size, size, image::Rgb([shade, 0, 0]))
                .save(dir.join(face.file_name()))
                .unwrap();
        }
    }

    fn sky_red(world: &World) -> Option<u8> {
        let sky = world.get_resource::<Skybox>()?;
        let cube = world.resource::<Assets<CubemapData>>().get(sky.cubemap)?;
        cube.faces[0].mips.first().map(|m| m.data[0])
    }

    #[test]
    fn a_scene_skybox_loads_relative_to_the_scene_and_replaces_the_last_one() {
        let root = tempfile::tempdir().unwrap();
        write_faces(&root.path().join("sky"), 4, 100);
        let scenes = root.path().join("scenes");
        std::fs::create_dir_all(&scenes).unwrap();
        let scene = scenes.join("s.ron");
        std::fs::write(&scene, "(\n  skybox: \"../sky\",\n)\n").unwrap();
        let mut world = World::new();
        load_scene(&mut world, &scene).unwrap();
        assert_eq!(sky_red(&world), Some(100), "the scene's sky is the Skybox");
        for _ in 0..3 {
            load_scene(&mut world, &scene).unwrap();
        }
        assert_eq!(
            world.resource::<Assets<CubemapData>>().len(),
            1,
            "reloads replace the cubemap, they do not pile up"
        );
        std::fs::write(&scene, "()\n").unwrap();
        load_scene(&mut world, &scene).unwrap();
        assert!(
            world.get_resource::<Skybox>().is_none(),
            "no skybox: no sky"
        );
        assert!(world.resource::<Assets<CubemapData>>().is_empty());
    }

    #[test]
    fn a_missing_face_fails_the_load_naming_the_file_and_keeps_the_scene() {
        let root = tempfile::tempdir().unwrap();
        let sky = root.path().join("sky");
        write_faces(&sky, 4, 100);
        let scene = root.path().join("s.ron");
        std::fs::write(&scene, "(\n  ambient: (1, 1, 1),\n  skybox: \"sky\",\n)\n").unwrap();
        let mut world = World::new();
        load_scene(&mut world, &scene).unwrap();
        std::fs::remove_file(sky.join("nz.png")).unwrap();
        let err = load_scene(&mut world, &scene).unwrap_err();
        assert!(matches!(err, SceneError::Skybox { line: 3, .. }), "{err:?}");
        let text = err.to_string();
        assert!(
            text.contains("s.ron:3:") && text.contains("nz.png") && text.contains("-Z"),
            "the error names the scene line and the face file: {text}"
        );
        assert_eq!(sky_red(&world), Some(100), "the sky that was showing stays");
        write_faces(&sky, 4, 100);
        image::RgbImage::new(4, 8).save(sky.join("px.png")).unwrap();
        let err = load_scene(&mut world, &scene).unwrap_err().to_string();
        assert!(err.contains("px.png") && err.contains("square"), "{err}");
    }

    #[test]
    fn an_edited_face_is_hot_reloaded_and_a_broken_one_keeps_the_sky() {
        let root = tempfile::tempdir().unwrap();
        let sky = root.path().join("sky");
        write_faces(&sky, 4, 100);
        let scene = root.path().join("s.ron");
        std::fs::write(&scene, "(skybox: \"sky\")").unwrap();
        let mut world = World::new();
        load_scene(&mut world, &scene).unwrap();
        let handle = world.resource::<Skybox>().cubemap;
        let generation = world.resource::<Assets<CubemapData>>().generation(handle);
        // A different size makes the stamp differ even within one clock tick.
        image::RgbImage::from_pixel(8, 8, image::Rgb([200, 0, 0]))
            .save(sky.join("py.png"))
            .unwrap();
        let report = reload_changed_assets(&mut world);
        assert_eq!(report.errors.len(), 1, "{:?}", report.errors);
        assert!(report.errors[0].to_string().contains("py.png"));
        assert_eq!(sky_red(&world), Some(100), "the last good sky stays");
        write_faces(&sky, 8, 200);
        let report = reload_changed_assets(&mut world);
        assert!(report.errors.is_empty(), "{:?}", report.errors);
        assert_eq!(sky_red(&world), Some(200), "the edit shows");
        assert_ne!(
            world.resource::<Assets<CubemapData>>().generation(handle),
            generation,
            "a new generation, so the renderer uploads again"
        );
    }
}
