//! Model import, shared by scenes, [`spawn_model`](super::spawn_model),
//! [`Prefab`](crate::scene::Prefab) and hot reload: a model file (`.obj` with its MTL files, or
//! `.t3d`) into a mesh and its materials, imported once and then shared through the
//! [`ModelCache`]; the drawable [`Part`]s of a loaded mesh, each with its material and textures.
use crate::scene::components::{
    CachedModel, MaterialOverrides, ModelCache, ModelPart, TextureLimits,
};
use crate::scene::error::ModelError;
use crate::{
    assets::{self, Assets, Handle, ImportOptions, MeshData, TextureData, TextureRole},
    render::{Material, Mesh},
};
use bevy_ecs::prelude::*;
use glam::Vec3;
use std::path::{Path, PathBuf};

/// One drawable part of an entity: a submesh (or the whole mesh) and its material.
#[derive(Debug, Clone, Copy)]
pub(in crate::scene) struct Part {
    pub(in crate::scene) mesh: Mesh,
    pub(in crate::scene) material: Material,
    pub(in crate::scene) model: ModelPart,
}

/// A model file read from disk, not yet in any store.
pub(crate) struct ImportedModel {
    pub mesh: MeshData,
    /// One per submesh slot.
    pub materials: Vec<assets::Material>,
    /// The files it was made from, model first, then its MTL files.
    pub sources: Vec<PathBuf>,
    /// Its import warnings.
    pub warnings: Vec<String>,
}

/// Imports a model file without touching any store.
pub(crate) fn import_model(path: &Path) -> Result<ImportedModel, ModelError> {
    match path.extension().and_then(|e| e.to_str()) {
        Some(ext) if ext.eq_ignore_ascii_case("obj") => {
            let options = ImportOptions::default();
            let model =
                assets::load_obj_cached(path, &options).map_err(|source| ModelError::Obj {
                    path: path.to_path_buf(),
                    source,
                })?;
            let dir = path.parent().unwrap_or(Path::new(""));
            let root = options.root_for(path);
            let mut sources = vec![path.to_path_buf()];
            sources.extend(
                model
                    .material_libraries
                    .iter()
                    .filter_map(|lib| assets::resolve_texture_path(dir, lib, &root).ok()),
            );
            let warnings = model.report.messages();
            Ok(ImportedModel {
                mesh: model.mesh,
                materials: model.materials,
                sources,
                warnings,
            })
        }
        Some(ext) if ext.eq_ignore_ascii_case("t3d") => {
            let file = assets::read_t3d(path).map_err(|source| ModelError::T3d {
                path: path.to_path_buf(),
                source,
            })?;
            let slots = file.mesh.material_names.len();
            Ok(ImportedModel {
                mesh: file.mesh,
                materials: vec![assets::Material::default(); slots],
                sources: vec![path.to_path_buf()],
                warnings: Vec::new(),
            })
        }
        _ => Err(ModelError::UnsupportedExtension {
            path: path.to_path_buf(),
        }),
    }
}

/// A model in the stores: what [`load_model`] returns.
#[derive(Debug, Clone)]
pub(crate) struct LoadedModel {
    /// The mesh, in [`Assets<MeshData>`].
    pub mesh: Handle<MeshData>,
    /// Its MTL materials, one per submesh slot (not yet with their textures loaded).
    pub materials: Vec<assets::Material>,
}

/// The mesh and MTL materials of the model at `path`, imported the first time only (then shared
/// through the [`ModelCache`]). Import warnings go to `warnings`.
pub(crate) fn load_model(
    world: &mut World,
    path: &Path,
    warnings: &mut Vec<String>,
) -> Result<LoadedModel, ModelError> {
    let key = ModelCache::key(path);
    if let Some(hit) = world.resource::<ModelCache>().models.get(&key) {
        return Ok(LoadedModel {
            mesh: hit.mesh,
            materials: hit.materials.clone(),
        });
    }
    let ImportedModel {
        mesh,
        materials,
        sources,
        warnings: import_warnings,
    } = import_model(path)?;
    warnings.extend(import_warnings.iter().cloned());
    let handle = world
        .resource_mut::<Assets<MeshData>>()
        .add_from_file(mesh, path);
    world.resource_mut::<ModelCache>().models.insert(
        key,
        CachedModel {
            mesh: handle,
            materials: materials.clone(),
            sources,
            warnings: import_warnings,
        },
    );
    Ok(LoadedModel {
        mesh: handle,
        materials,
    })
}

/// The drawable parts of the loaded mesh `handle` whose slots have the MTL materials `mtl`.
pub(in crate::scene) fn model_parts(
    world: &mut World,
    handle: Handle<MeshData>,
    mtl: &[assets::Material],
    overrides: &MaterialOverrides,
    warnings: &mut Vec<String>,
) -> Vec<Part> {
    let mut slots = world
        .resource::<Assets<MeshData>>()
        .get(handle)
        .map(|m| m.submeshes.iter().map(|s| s.material).collect::<Vec<_>>())
        .unwrap_or_default();
    let whole = slots.len() <= 1;
    if slots.is_empty() {
        // A mesh always has a submesh; this only guards an empty list.
        slots.push(0);
    }
    slots
        .iter()
        .enumerate()
        .map(|(index, &slot)| {
            let imported = mtl.get(slot).cloned().unwrap_or_default();
            Part {
                mesh: if whole {
                    Mesh::new(handle)
                } else {
                    Mesh::with_submesh(handle, index as u32)
                },
                material: part_material(world, &imported, overrides, warnings),
                model: ModelPart {
                    mesh: handle,
                    submesh: index,
                    overrides: *overrides,
                },
            }
        })
        .collect()
}

/// The material of one part: the MTL material with its textures loaded, then what `overrides`
/// says. A texture given in the overrides for a role the MTL has no map for gets a white
/// colour (the texture decides) unless a colour is given too.
pub(crate) fn part_material(
    world: &mut World,
    imported: &assets::Material,
    overrides: &MaterialOverrides,
    warnings: &mut Vec<String>,
) -> Material {
    let mut load =
        |given: Option<Handle<TextureData>>, mtl: &Option<PathBuf>, role: TextureRole| {
            given.or_else(|| mtl.as_ref().map(|p| load_texture(world, p, role, warnings)))
        };
    let diffuse = load(
        overrides.diffuse,
        &imported.diffuse_texture,
        TextureRole::Diffuse,
    );
    let specular = load(
        overrides.specular,
        &imported.specular_texture,
        TextureRole::Specular,
    );
    let glow = load(overrides.glow, &imported.glow_texture, TextureRole::Glow);
    let normal = load(
        overrides.normal,
        &imported.normal_texture,
        TextureRole::Normal,
    );
    let mut m = Material::from_imported(imported, diffuse, specular, glow);
    m.normal = normal;
    let colour = |given: Option<Vec3>,
                  scene_texture: Option<Handle<TextureData>>,
                  mtl_texture: &Option<PathBuf>,
                  factor: Vec3| {
        given.unwrap_or(if scene_texture.is_some() && mtl_texture.is_none() {
            Vec3::ONE
        } else {
            factor
        })
    };
    m.diffuse_color = colour(
        overrides.diffuse_color,
        overrides.diffuse,
        &imported.diffuse_texture,
        m.diffuse_color,
    );
    m.specular_color = colour(
        overrides.specular_color,
        overrides.specular,
        &imported.specular_texture,
        m.specular_color,
    );
    m.glow_color = colour(
        overrides.glow_color,
        overrides.glow,
        &imported.glow_texture,
        m.glow_color,
    );
    m.c_d = overrides.c_d;
    m.c_s = overrides.c_s;
    m.c_a = overrides.c_a;
    m.c_g = overrides.c_g;
    if let Some(s) = overrides.shininess {
        m.shininess = s;
    }
    m
}

/// The handle of the texture at `path` for `role`, loaded once at the device's size limit; a
/// broken file gets the role's fallback and a warning.
pub(crate) fn load_texture(
    world: &mut World,
    path: &Path,
    role: TextureRole,
    warnings: &mut Vec<String>,
) -> Handle<TextureData> {
    let limit = TextureLimits::max_dimension_in(world);
    let (handle, error) = world
        .resource_mut::<Assets<TextureData>>()
        .load_texture(path, role, limit);
    if let Some(e) = error {
        warnings.push(format!("{e}; using the fallback texture"));
    }
    handle
}
