//! The [`Terrain`] component, its material constants and the [`TerrainClearance`] setting.
use super::data::TerrainData;
use super::lod::LodSettings;
use crate::assets::{Assets, Handle};
use crate::transform::Transform;
use bevy_ecs::component::Component;
use bevy_ecs::resource::Resource;
use glam::Vec3;

/// The terrain's Phong constants: diffuse from the colour map, a small untextured specular.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TerrainMaterial {
    /// Diffuse weight.
    pub c_d: f32,
    /// Specular weight (white).
    pub c_s: f32,
    /// Ambient weight.
    pub c_a: f32,
    /// Specular exponent (0: no falloff).
    pub shininess: f32,
}

impl Default for TerrainMaterial {
    fn default() -> Self {
        Self {
            c_d: 1.0,
            c_s: 0.05,
            c_a: 1.0,
            shininess: 16.0,
        }
    }
}

/// A heightfield drawn with CDLOD and flown over. The entity's [`Transform`] translation
/// places the field's centre (at height 0); rotation and scale are ignored (a terrain is only
/// placed, its normal map is made for its own size and height scale).
///
/// A component, not a resource: a scene spawns it on an entity like any model, and its place
/// is that entity's transform. The renderer draws the first terrain entity (lowest id) only.
///
/// Written by [`apply_scene`](crate::scene::apply_scene) from the scene's `terrain` field or
/// by game code; read each frame by the renderer's terrain pass (which uploads the data when
/// the handle, its generation or `lod` changes) and by [`keep_cameras_above_terrain`]
/// (super::keep_cameras_above_terrain).
#[derive(Component, Debug, Clone, Copy, PartialEq)]
#[require(Transform)]
pub struct Terrain {
    /// The heightfield and maps, in [`Assets<TerrainData>`].
    pub data: Handle<TerrainData>,
    /// Level-of-detail settings.
    pub lod: LodSettings,
    /// Lighting constants.
    pub material: TerrainMaterial,
}

impl Terrain {
    /// A terrain of `data` with the default LOD settings and material.
    pub fn new(data: Handle<TerrainData>) -> Self {
        Self {
            data,
            lod: LodSettings::default(),
            material: TerrainMaterial::default(),
        }
    }

    /// World height of the surface at world (x, z) for a terrain placed at `translation`,
    /// bilinear over the samples (the vertex shader's formula); `None` outside the field or
    /// when the data is not in `assets`.
    pub fn height_at(
        &self,
        assets: &Assets<TerrainData>,
        translation: Vec3,
        x: f32,
        z: f32,
    ) -> Option<f32> {
        let data = assets.get(self.data)?;
        Some(data.height_at(x - translation.x, z - translation.z)? + translation.y)
    }

    /// Unit surface normal at world (x, z); `None` outside the field.
    pub fn normal_at(
        &self,
        assets: &Assets<TerrainData>,
        translation: Vec3,
        x: f32,
        z: f32,
    ) -> Option<Vec3> {
        assets
            .get(self.data)?
            .normal_at(x - translation.x, z - translation.z)
    }
}

/// How far above the terrain surface flying cameras are kept (world units; default 2).
/// Read by [`keep_cameras_above_terrain`](super::keep_cameras_above_terrain).
#[derive(Resource, Debug, Clone, Copy, PartialEq)]
pub struct TerrainClearance(pub f32);

impl Default for TerrainClearance {
    fn default() -> Self {
        Self(2.0)
    }
}
