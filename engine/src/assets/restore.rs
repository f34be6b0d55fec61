//! Getting released CPU copies back: a renderer drops the CPU copy of what it uploaded when
//! the asset can be read again from its files ([`Assets::path`](super::Assets::path), or the
//! sources a skybox or terrain names), and asks for it back when it must upload again without
//! a GPU copy (after it replaced a lost GPU device) by running the [`RestoreCpuData`]
//! schedule. Loaders add the systems that read their files again: the scene plugin does for
//! models, textures, skyboxes and terrains (`scene::restore_released_assets`).
use bevy_ecs::schedule::ScheduleLabel;

/// The schedule that reads the CPU copies of released assets again from their files. Run by
/// the renderer (with `World::try_run_schedule`) after it replaced a lost device, before it
/// uploads again; an app without loaders has no such schedule and loses nothing, since what it
/// made in code keeps its CPU copy.
#[derive(ScheduleLabel, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct RestoreCpuData;
