//! Camera-facing sprites: [`Sprite`] billboards with an optional texture region, animated by
//! [`SpriteAnimation`] over a sprite sheet, drawn by the renderer's sprite pass after the
//! opaque world (depth-tested against it, writing no depth), alpha ones back to front.
//!
//! Frame flow: `Update` → [`animate_sprites`]; `Render`, after
//! [`RenderSystems::Extract`](crate::render::RenderSystems) → [`begin_sprites`] (clear),
//! [`extract_sprites`] and the particle emitters (collect), [`finish_sprites`] (sort, lay out
//! draws) into [`SpriteBatches`]; the renderer uploads and draws them. Everything here builds
//! without the `render` feature.
mod batch;
mod components;
mod systems;

pub use batch::{SpriteBatches, SpriteDraw, SpriteInstance};
pub use components::{AnimationMode, Sprite, SpriteAnimation, SpriteBlend, UvRect};
pub use systems::{animate_sprites, begin_sprites, extract_sprites, finish_sprites};

use crate::app::{App, Plugin, Render, Update};
use crate::frame::RenderSystems;
use bevy_ecs::schedule::{IntoScheduleConfigs, SystemSet};

/// The sprite systems, for ordering against.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SpriteSystems {
    /// [`animate_sprites`], in `Update`.
    Animate,
    /// [`begin_sprites`], in `Render` after [`RenderSystems::Extract`].
    Begin,
    /// Systems that add to [`SpriteBatches`] ([`extract_sprites`], the particle emitters), in
    /// `Render`, after `Begin`.
    Collect,
    /// [`finish_sprites`], in `Render`, after `Collect`.
    Finish,
}

/// Adds [`SpriteBatches`] and the sprite systems. Needs the render plugin's resources (its
/// `FrameStats` gets the sprite count) and a camera to draw anything.
#[derive(Debug, Default, Clone, Copy)]
pub struct SpritePlugin;

impl Plugin for SpritePlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<SpriteBatches>()
            .configure_sets(
                Render,
                (
                    SpriteSystems::Begin,
                    SpriteSystems::Collect,
                    SpriteSystems::Finish,
                )
                    .chain()
                    .after(RenderSystems::Extract),
            )
            .add_systems(Update, animate_sprites.in_set(SpriteSystems::Animate))
            .add_systems(Render, begin_sprites.in_set(SpriteSystems::Begin))
            .add_systems(Render, extract_sprites.in_set(SpriteSystems::Collect))
            .add_systems(Render, finish_sprites.in_set(SpriteSystems::Finish));
    }
}
