//! Turning a [`SceneFile`](super::SceneFile) into entities: load every mesh and texture first,
//! then (only if all of that worked) replace the previous scene's entities. A broken scene
//! therefore never removes the one that is showing. Also [`spawn_model`], the same
//! model-to-entities step for Rust code. [`load_scene`](super::load_scene) (in the scene
//! module) is [`prepare_scene`] then [`apply_scene`].
//!
//! One file per step:
//! - `plan.rs`: [`prepare_scene`] reads and checks the file and plans every entity (its
//!   transform, parent by name or the camera, layer and parts; entities standing on the
//!   terrain; scatters), loading what it draws into the asset stores but touching no entity.
//!   The result is a [`PreparedScene`].
//! - `lods.rs`: the `mesh_lods` field, planned with the rest: each listed mesh's coarser levels,
//!   loaded and checked against the mesh.
//! - `apply.rs`: [`apply_scene`] swaps a [`PreparedScene`] in: despawns the previous scene's
//!   entities, spawns the planned ones and their parts, places the player camera, sets the
//!   lights ([`sun_direction`]), skybox and terrain.
//! - `import.rs`: model import, shared by scenes, [`spawn_model`], [`Prefab`](super::Prefab)
//!   and hot reload: a model file (OBJ with its MTL files, or `.t3d`) into a mesh and
//!   materials, imported once through the [`ModelCache`](super::ModelCache); the drawable parts
//!   of a mesh with their materials and textures.
mod apply;
mod import;
mod lods;
mod plan;

pub use apply::{apply_scene, sun_direction};
pub(crate) use import::{ImportedModel, import_model, load_texture, part_material};
pub(super) use import::{Part, load_model, model_parts};
pub use plan::{PreparedScene, prepare_scene};

use super::components::{MaterialOverrides, ModelCache};
use super::error::SceneError;
use crate::{
    assets::{Assets, MeshData, TextureData},
    transform::Transform,
};
use bevy_ecs::prelude::*;
use std::path::Path;

/// Adds the resources scene loading writes, where they are missing.
pub(crate) fn init_resources(world: &mut World) {
    world.init_resource::<Assets<MeshData>>();
    world.init_resource::<Assets<TextureData>>();
    world.init_resource::<ModelCache>();
}

/// Spawns a model file (`.obj` with its submeshes and MTL materials, or `.t3d`) at `transform`
/// and returns the root entity. A model with one submesh is drawn by the root itself; one with
/// several gets a child per submesh, each with its own [`Material`](crate::render::Material).
/// Every drawn entity carries a [`ModelPart`](super::ModelPart), so hot reload keeps its mesh
/// and material current. The file is imported once (later calls share its mesh); its warnings
/// are logged.
///
/// The world needs nothing beforehand: the asset stores are added if missing. The entities are
/// not [`SceneEntity`](super::SceneEntity)s, so loading a scene leaves them alone.
pub fn spawn_model(
    world: &mut World,
    path: impl AsRef<Path>,
    transform: Transform,
) -> Result<Entity, SceneError> {
    init_resources(world);
    let mut warnings = Vec::new();
    let model = load_model(world, path.as_ref(), &mut warnings)?;
    let parts = model_parts(
        world,
        model.mesh,
        &model.materials,
        &MaterialOverrides::default(),
        &mut warnings,
    );
    for w in &warnings {
        log::warn!("{w}");
    }
    let root = world.spawn(transform).id();
    apply::spawn_parts(world, root, &parts, |_, _| {});
    super::reload::watch_loaded_files(world);
    Ok(root)
}

#[cfg(test)]
mod test_support {
    use crate::assets::{Assets, MeshData, TextureData};
    use bevy_ecs::prelude::*;
    use std::path::PathBuf;

    pub(super) fn world() -> World {
        let mut world = World::new();
        world.init_resource::<Assets<MeshData>>();
        world.init_resource::<Assets<TextureData>>();
        world
    }

    pub(super) fn scenes() -> PathBuf {
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../assets/scenes")
    }
}
