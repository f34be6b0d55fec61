//! Asset hot reload: every mesh, MTL and texture file the loaded models use (and the scene's
//! skybox faces) is polled for a new
//! modification time or size; an edited file is imported again and swapped in with
//! [`Assets::replace`] (the generation bump tells the renderer to upload again). A broken edit
//! keeps the last good asset and is reported, `file:line: what`, in the log and in
//! [`SceneInfo::error`] until the file is fixed.
//!
//! [`hot_reload`] runs in `PreUpdate` and polls every [`HotReload::interval`] of wall-clock time;
//! [`reload_changed_assets`] polls at once (scene loading calls it, so F6 picks up edits too).
use super::components::{ModelCache, ModelPart, SceneInfo, TextureLimits};
use super::error::ReloadError;
use super::spawn::{ImportedModel, import_model, part_material};
use crate::assets::{Assets, CubemapData, Handle, MeshData, TextureData, load_texture};
use crate::render::Material;
use bevy_ecs::prelude::*;
use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant, SystemTime};

/// What identifies one version of a file on disk.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Stamp {
    modified: Option<SystemTime>,
    len: u64,
}

fn stamp(path: &Path) -> Option<Stamp> {
    let meta = std::fs::metadata(path).ok()?;
    Some(Stamp {
        modified: meta.modified().ok(),
        len: meta.len(),
    })
}

/// The hot-reload state: how often to poll, what each watched file looked like, and which
/// edits are currently broken. Written by [`hot_reload`] and [`reload_changed_assets`].
#[derive(Resource, Debug)]
pub struct HotReload {
    /// Whether [`hot_reload`] polls at all (explicit [`reload_changed_assets`] calls always do).
    pub enabled: bool,
    /// Wall-clock time between two polls.
    pub interval: Duration,
    last_poll: Option<Instant>,
    stamps: HashMap<PathBuf, Option<Stamp>>,
    broken: BTreeMap<PathBuf, String>,
    limit: Option<u32>,
}

impl Default for HotReload {
    /// Enabled, polling every 250 ms.
    fn default() -> Self {
        Self {
            enabled: true,
            interval: Duration::from_millis(250),
            last_poll: None,
            stamps: HashMap::new(),
            broken: BTreeMap::new(),
            limit: None,
        }
    }
}

impl HotReload {
    /// The files whose last edit could not be loaded, with the error of each.
    pub fn broken(&self) -> impl Iterator<Item = (&Path, &str)> {
        self.broken.iter().map(|(p, e)| (p.as_path(), e.as_str()))
    }
}

/// What one poll did.
#[derive(Debug, Default)]
pub struct ReloadReport {
    /// Files whose new content was swapped in.
    pub reloaded: Vec<PathBuf>,
    /// Edits refused; the last good asset stays.
    pub errors: Vec<ReloadError>,
}

/// What a watched file feeds.
#[derive(Debug, Clone)]
enum Target {
    Model(PathBuf),
    Texture(Handle<TextureData>),
    Skybox(Handle<CubemapData>),
    Terrain(Handle<crate::terrain::TerrainData>),
}

fn watched(world: &World) -> Vec<(PathBuf, Target)> {
    let mut out = Vec::new();
    if let Some(cache) = world.get_resource::<ModelCache>() {
        for (key, model) in &cache.models {
            for source in &model.sources {
                out.push((source.clone(), Target::Model(key.clone())));
            }
        }
    }
    if let Some(textures) = world.get_resource::<Assets<TextureData>>() {
        for (handle, _) in textures.iter() {
            if let Some(path) = textures.path(handle) {
                out.push((path.to_path_buf(), Target::Texture(handle)));
            }
        }
    }
    for (path, handle) in super::skybox::watched_faces(world) {
        out.push((path, Target::Skybox(handle)));
    }
    for (path, handle) in super::terrain::watched_files(world) {
        out.push((path, Target::Terrain(handle)));
    }
    out
}

/// Records what every file the loaded models and textures use looks like now, without
/// reloading anything, for files not seen before. Called after each load, so an edit made
/// right after it is noticed by the next poll.
pub(crate) fn watch_loaded_files(world: &mut World) {
    let files = watched(world);
    let limit = TextureLimits::max_dimension_in(world);
    let mut state = world.get_resource_or_insert_with(HotReload::default);
    state.limit.get_or_insert(limit);
    for (path, _) in files {
        state.stamps.entry(path).or_insert_with_key(|p| stamp(p));
    }
}

/// The errors of broken edits, one per line, for [`SceneInfo::error`]; `None` when all is well.
pub(crate) fn outstanding_error(world: &World) -> Option<String> {
    let state = world.get_resource::<HotReload>()?;
    (!state.broken.is_empty()).then(|| {
        state
            .broken
            .values()
            .cloned()
            .collect::<Vec<_>>()
            .join("\n")
    })
}

/// Polls every watched file now and swaps in each edited mesh, MTL and texture that loads; see
/// the module docs. Also refits loaded textures when [`TextureLimits`] changed.
pub fn reload_changed_assets(world: &mut World) -> ReloadReport {
    let files = watched(world);
    let limit = TextureLimits::max_dimension_in(world);
    let mut models: Vec<PathBuf> = Vec::new();
    let mut textures: Vec<(PathBuf, Handle<TextureData>)> = Vec::new();
    let mut skies: Vec<(PathBuf, Handle<CubemapData>)> = Vec::new();
    let mut terrains: Vec<(PathBuf, Handle<crate::terrain::TerrainData>)> = Vec::new();
    let limit_changed = {
        let mut state = world.get_resource_or_insert_with(HotReload::default);
        for (path, target) in files {
            let now = stamp(&path);
            let changed = match state.stamps.insert(path.clone(), now) {
                Some(before) => before != now,
                None => false,
            };
            if !changed {
                continue;
            }
            match target {
                Target::Model(key) => {
                    if !models.contains(&key) {
                        models.push(key);
                    }
                }
                Target::Texture(handle) => textures.push((path, handle)),
                Target::Skybox(handle) => {
                    if !skies.iter().any(|(_, h)| *h == handle) {
                        skies.push((path, handle));
                    }
                }
                Target::Terrain(handle) => {
                    if !terrains.iter().any(|(_, h)| *h == handle) {
                        terrains.push((path, handle));
                    }
                }
            }
        }
        state.limit.replace(limit).is_some_and(|old| old != limit)
    };
    if limit_changed {
        refit_candidates(world, limit, &mut textures);
    }
    let mut report = ReloadReport::default();
    for key in models {
        reload_model(world, &key, &mut report);
    }
    for (path, handle) in textures {
        reload_texture(world, &path, handle, limit, &mut report);
    }
    for (path, handle) in skies {
        match super::skybox::reload(world, handle) {
            Ok(()) => {
                // All six faces are good now, whichever was broken before.
                let faces = super::skybox::watched_faces(world);
                if let Some(mut state) = world.get_resource_mut::<HotReload>() {
                    for (face, _) in &faces {
                        state.broken.remove(face);
                    }
                }
                fixed(world, &path, &mut report);
            }
            Err(source) => {
                let broken = source.path().to_path_buf();
                fail(world, &broken, ReloadError::Skybox { source }, &mut report);
            }
        }
    }
    for (path, handle) in terrains {
        match super::terrain::reload(world, handle) {
            Ok(()) => {
                let files = super::terrain::watched_files(world);
                if let Some(mut state) = world.get_resource_mut::<HotReload>() {
                    for (file, _) in &files {
                        state.broken.remove(file);
                    }
                }
                fixed(world, &path, &mut report);
            }
            Err(source) => {
                let broken = source.path().to_path_buf();
                fail(world, &broken, ReloadError::Terrain { source }, &mut report);
            }
        }
    }
    if !report.reloaded.is_empty() || !report.errors.is_empty() {
        let error = outstanding_error(world);
        if let Some(mut info) = world.get_resource_mut::<SceneInfo>() {
            info.error = error;
        }
    }
    report
}

/// Adds the textures that a new size limit changes: larger than it, or downscaled for an
/// older, smaller one.
fn refit_candidates(world: &World, limit: u32, textures: &mut Vec<(PathBuf, Handle<TextureData>)>) {
    let Some(store) = world.get_resource::<Assets<TextureData>>() else {
        return;
    };
    for (handle, tex) in store.iter() {
        let side = tex.width.max(tex.height);
        let source = tex.source_size.0.max(tex.source_size.1);
        let refit = side > limit || (source > side && side < limit);
        if let Some(path) = store.path(handle)
            && refit
            && !textures.iter().any(|(_, h)| *h == handle)
        {
            textures.push((path.to_path_buf(), handle));
        }
    }
}

fn fail(world: &mut World, path: &Path, error: ReloadError, report: &mut ReloadReport) {
    log::error!("{error}");
    if let Some(mut state) = world.get_resource_mut::<HotReload>() {
        state.broken.insert(path.to_path_buf(), error.to_string());
    }
    report.errors.push(error);
}

fn fixed(world: &mut World, path: &Path, report: &mut ReloadReport) {
    if let Some(mut state) = world.get_resource_mut::<HotReload>() {
        state.broken.remove(path);
    }
    log::info!("{}: reloaded", path.display());
    report.reloaded.push(path.to_path_buf());
}

fn reload_model(world: &mut World, key: &Path, report: &mut ReloadReport) {
    let Some(cached) = world
        .get_resource::<ModelCache>()
        .and_then(|c| c.models.get(key))
        .cloned()
    else {
        return;
    };
    let ImportedModel {
        mesh,
        materials,
        sources,
        warnings,
    } = match import_model(key) {
        Ok(loaded) => loaded,
        Err(source) => {
            fail(world, key, ReloadError::Model { source }, report);
            return;
        }
    };
    // An MTL edit the importer had to repair or drop lines of is refused, not half applied.
    let mtl_files: Vec<String> = sources
        .iter()
        .skip(1)
        .map(|p| p.display().to_string())
        .collect();
    let new_mtl_warning = warnings.iter().find(|w| {
        !cached.warnings.contains(w) && mtl_files.iter().any(|m| w.starts_with(m.as_str()))
    });
    if let Some(message) = new_mtl_warning {
        let path = sources
            .iter()
            .skip(1)
            .find(|p| message.starts_with(&p.display().to_string()))
            .cloned()
            .unwrap_or_else(|| key.to_path_buf());
        let error = ReloadError::Materials {
            path,
            message: message.clone(),
        };
        fail(world, key, error, report);
        return;
    }
    let parts_before = world
        .resource::<Assets<MeshData>>()
        .get(cached.mesh)
        .map(|m| m.submeshes.len());
    let parts_after = mesh.submeshes.len();
    let slots: Vec<usize> = mesh.submeshes.iter().map(|s| s.material).collect();
    world
        .resource_mut::<Assets<MeshData>>()
        .replace(cached.mesh, mesh);
    if let Some(mut cache) = world.get_resource_mut::<ModelCache>()
        && let Some(entry) = cache.models.get_mut(key)
    {
        entry.materials = materials.clone();
        entry.sources = sources;
        entry.warnings = warnings.clone();
    }
    for w in &warnings {
        log::warn!("{w}");
    }
    if parts_before != Some(parts_after) {
        log::warn!(
            "{}: the number of submeshes changed; reload the scene to draw the new parts",
            key.display()
        );
    }
    // Every entity drawing this model gets its material rebuilt from the new MTL.
    let parts: Vec<(Entity, ModelPart)> = world
        .query::<(Entity, &ModelPart)>()
        .iter(world)
        .filter(|(_, p)| p.mesh == cached.mesh)
        .map(|(e, p)| (e, *p))
        .collect();
    let mut texture_warnings = Vec::new();
    for (entity, part) in parts {
        let slot = slots.get(part.submesh).copied().unwrap_or(0);
        let imported = materials.get(slot).cloned().unwrap_or_default();
        let material: Material =
            part_material(world, &imported, &part.overrides, &mut texture_warnings);
        if let Ok(mut e) = world.get_entity_mut(entity) {
            e.insert(material);
        }
    }
    for w in &texture_warnings {
        log::warn!("{w}");
    }
    watch_loaded_files(world);
    fixed(world, key, report);
}

fn reload_texture(
    world: &mut World,
    path: &Path,
    handle: Handle<TextureData>,
    limit: u32,
    report: &mut ReloadReport,
) {
    let Some((color_space, role)) = world
        .get_resource::<Assets<TextureData>>()
        .and_then(|a| Some((a.get(handle)?.color_space, a.role(handle))))
    else {
        return;
    };
    // Read for its role, as it was loaded (a grey bump map is converted to a normal map).
    let loaded = match role {
        Some(role) => crate::assets::load_texture_for_role(path, role, limit),
        None => load_texture(path, color_space, limit),
    };
    match loaded {
        Ok(texture) => {
            world
                .resource_mut::<Assets<TextureData>>()
                .replace(handle, texture);
            fixed(world, path, report);
        }
        Err(source) => fail(world, path, ReloadError::Texture { source }, report),
    }
}

/// Polls the watched files when [`HotReload::interval`] has passed since the last poll; see
/// [`reload_changed_assets`]. Runs in `PreUpdate`, in
/// [`SceneSystems::HotReload`](super::SceneSystems::HotReload), so the frame that follows
/// already draws the new assets.
pub fn hot_reload(world: &mut World) {
    let due = {
        let mut state = world.get_resource_or_insert_with(HotReload::default);
        let now = Instant::now();
        let due = state.enabled
            && state
                .last_poll
                .is_none_or(|last| now.duration_since(last) >= state.interval);
        if due {
            state.last_poll = Some(now);
        }
        due
    };
    if due {
        reload_changed_assets(world);
    }
}

/// Reads again from their files the CPU data of every asset whose copy the renderer released:
/// each mesh from its model file, each texture, the scene's skybox faces and terrain files.
/// Runs in [`RestoreCpuData`](crate::assets::RestoreCpuData), which a renderer runs after it
/// replaced a lost GPU device. The data is put back in place (no generation bump: it is the
/// same asset). A file that can no longer be read is reported (logged, and in the returned
/// report); its asset stays without CPU data and is not drawn until it is loaded again.
pub fn restore_released_assets(world: &mut World) -> ReloadReport {
    let mut report = ReloadReport::default();
    let released =
        |path: Option<&Path>, released: bool| path.filter(|_| released).map(Path::to_path_buf);
    let meshes: Vec<(Handle<MeshData>, PathBuf)> = world
        .get_resource::<Assets<MeshData>>()
        .map(|a| {
            a.iter()
                .filter_map(|(h, m)| Some((h, released(a.path(h), m.is_released())?)))
                .collect()
        })
        .unwrap_or_default();
    for (handle, path) in meshes {
        match import_model(&path) {
            Ok(model) => {
                if let Some(slot) = world.resource_mut::<Assets<MeshData>>().get_mut(handle) {
                    *slot = model.mesh;
                }
                report.reloaded.push(path);
            }
            Err(source) => {
                log::error!("restoring a mesh: {source}");
                report.errors.push(ReloadError::Model { source });
            }
        }
    }
    let limit = TextureLimits::max_dimension_in(world);
    type Released = (
        Handle<TextureData>,
        PathBuf,
        crate::assets::ColorSpace,
        Option<crate::assets::TextureRole>,
    );
    let textures: Vec<Released> = world
        .get_resource::<Assets<TextureData>>()
        .map(|a| {
            a.iter()
                .filter_map(|(h, t)| {
                    let path = released(a.path(h), t.is_released())?;
                    Some((h, path, t.color_space, a.role(h)))
                })
                .collect()
        })
        .unwrap_or_default();
    for (handle, path, color_space, role) in textures {
        // Read as it was loaded: for its role (a grey bump map becomes a normal map again),
        // and a file that failed then gets the role's fallback again.
        let loaded = match role {
            Some(role) => Ok(
                match crate::assets::load_texture_for_role(&path, role, limit) {
                    Ok(texture) => texture,
                    Err(e) => {
                        log::warn!("{e}; using the {role:?} fallback texture");
                        TextureData::fallback(role)
                    }
                },
            ),
            None => load_texture(&path, color_space, limit),
        };
        match loaded {
            Ok(texture) => {
                if let Some(slot) = world.resource_mut::<Assets<TextureData>>().get_mut(handle) {
                    *slot = texture;
                }
                report.reloaded.push(path);
            }
            Err(source) => {
                log::error!("restoring a texture: {source}");
                report.errors.push(ReloadError::Texture { source });
            }
        }
    }
    let skies: Vec<Handle<CubemapData>> = world
        .get_resource::<Assets<CubemapData>>()
        .map(|a| {
            a.iter()
                .filter(|(_, c)| c.is_released() && !c.sources.is_empty())
                .map(|(h, _)| h)
                .collect()
        })
        .unwrap_or_default();
    for handle in skies {
        if let Err(source) = super::skybox::restore(world, handle) {
            log::error!("restoring the skybox: {source}");
            report.errors.push(ReloadError::Skybox { source });
        }
    }
    let terrains: Vec<Handle<crate::terrain::TerrainData>> = world
        .get_resource::<Assets<crate::terrain::TerrainData>>()
        .map(|a| {
            a.iter()
                .filter(|(_, t)| {
                    !t.sources.is_empty()
                        && [&t.color, &t.normal]
                            .into_iter()
                            .flatten()
                            .any(TextureData::is_released)
                })
                .map(|(h, _)| h)
                .collect()
        })
        .unwrap_or_default();
    for handle in terrains {
        if let Err(source) = super::terrain::restore(world, handle) {
            log::error!("restoring the terrain: {source}");
            report.errors.push(ReloadError::Terrain { source });
        }
    }
    report
}
