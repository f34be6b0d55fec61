//! The HUD: a 2D overlay the engine draws over the world and the cockpit, in the window and in
//! headless captures alike.
//!
//! Game systems push this frame's elements into the [`Hud`] resource in `Update` or
//! `PostUpdate` (pixels, origin top-left, +y down; linear RGBA with straight alpha);
//! [`HudPlugin`] empties it every frame in `PreUpdate`, in [`HudSystems::Clear`];
//! [`Renderer::render`](crate::render::Renderer::render) draws it last, alpha-blended into the
//! target. The CPU side (this module) builds without the `render` feature.
mod draw_list;
pub mod font;
mod systems;

pub use draw_list::{Hud, HudVertex, text_scale};
pub use systems::clear_hud;

use crate::app::{App, Plugin, PreUpdate};
use bevy_ecs::schedule::{IntoScheduleConfigs, SystemSet};

/// The HUD's systems, for ordering against.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum HudSystems {
    /// [`clear_hud`], in `PreUpdate`: the [`Hud`] is empty before any `Update` system runs.
    Clear,
}

/// Adds the [`Hud`] resource and clears it at the start of every frame.
#[derive(Debug, Default, Clone, Copy)]
pub struct HudPlugin;

impl Plugin for HudPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<Hud>()
            .add_systems(PreUpdate, clear_hud.in_set(HudSystems::Clear));
    }
}
