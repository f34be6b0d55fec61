//! CPU particles: a [`ParticleEmitter`] (settings) and its [`ParticleState`] (the live
//! particles, struct of arrays, no entity per particle), simulated once per frame with
//! [`Time`](crate::app::Time)'s delta and drawn through the sprite pass. Deterministic: each
//! emitter draws from its own [`ParticleRng`] seeded with its `seed`, so the same seed and the
//! same steps give bit-identical particles.
//!
//! Frame flow: `PostUpdate`, after transform propagation → [`simulate_particles`]; `Render`,
//! in [`SpriteSystems::Collect`](crate::sprite::SpriteSystems::Collect) →
//! [`extract_particles`]. Everything here builds without the `render` feature.
mod components;
mod systems;

pub use components::{ParticleBurst, ParticleEmitter, ParticleState, SheetFrames};
pub use systems::{extract_particles, simulate_particles};

/// The engine's seeded generator, [`Rng`](crate::rng::Rng) (xorshift64* seeded through
/// SplitMix64 by [`new`](crate::rng::Rng::new)), under the name particle code knows it by.
pub type ParticleRng = crate::rng::Rng;

use crate::app::{App, Plugin, PostUpdate, Render};
use crate::sprite::SpriteSystems;
use crate::transform::TransformSystems;
use bevy_ecs::schedule::{IntoScheduleConfigs, SystemSet};

/// The particle systems, for ordering against.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ParticleSystems {
    /// [`simulate_particles`], in `PostUpdate` after
    /// [`TransformSystems::Propagate`].
    Simulate,
}

/// Adds the particle systems. Add [`SpritePlugin`](crate::sprite::SpritePlugin) too, which
/// draws them.
#[derive(Debug, Default, Clone, Copy)]
pub struct ParticlePlugin;

impl Plugin for ParticlePlugin {
    fn build(&self, app: &mut App) {
        app.configure_sets(
            PostUpdate,
            ParticleSystems::Simulate.after(TransformSystems::Propagate),
        )
        .add_systems(
            PostUpdate,
            simulate_particles.in_set(ParticleSystems::Simulate),
        )
        .add_systems(
            Render,
            extract_particles
                .in_set(SpriteSystems::Collect)
                .after(crate::sprite::extract_sprites),
        );
    }
}
