//! Heightfield terrain: generation (diamond-square), the terrain file format, level of detail
//! and the height query.
mod components;
pub mod data;
pub mod error;
pub mod generate;
pub mod lod;
mod systems;

pub use components::{Terrain, TerrainClearance, TerrainMaterial};
pub use data::{TerrainData, TerrainDescriptor};
pub use error::TerrainError;
pub use lod::{LodSettings, LodTree, Patch};
pub use systems::{Ground, keep_cameras_above_terrain};

use crate::app::{App, Plugin, Update};
use crate::assets::Assets;
use bevy_ecs::schedule::{IntoScheduleConfigs, SystemSet};

/// The terrain systems, for ordering game logic against.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TerrainSystems {
    /// [`keep_cameras_above_terrain`]: after [`FlightSystems::Fly`](crate::flight::FlightSystems).
    Clearance,
}

/// Adds [`Assets<TerrainData>`], [`TerrainClearance`] and [`keep_cameras_above_terrain`]
/// (in `Update`, after the flight systems).
#[derive(Debug, Default, Clone, Copy)]
pub struct TerrainPlugin;

impl Plugin for TerrainPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<Assets<TerrainData>>()
            .init_resource::<TerrainClearance>()
            .add_systems(
                Update,
                keep_cameras_above_terrain
                    .in_set(TerrainSystems::Clearance)
                    .after(crate::flight::FlightSystems::Fly),
            );
    }
}
