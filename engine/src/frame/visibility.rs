//! Whether an entity is drawn.
use bevy_ecs::component::Component;

/// Whether an entity is drawn. Entities without it are visible.
#[derive(Component, Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Visibility {
    /// Drawn.
    #[default]
    Visible,
    /// Skipped by extraction.
    Hidden,
}
