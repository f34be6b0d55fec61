//! Sphere collision for fast movers: swept spheres, a sort-and-sweep broad phase, layers and
//! collision messages.
//!
//! Put a [`Collider`] (and, to choose what it touches, [`CollisionLayers`]) on an entity with a
//! `Transform`. Once a frame, in `PostUpdate` after transform propagation,
//! [`detect_collisions`] moves every collider's sphere in a straight line from where the last
//! step left it ([`PreviousPosition`]) to its current world position, and writes one
//! [`Collision`] message per pair that touched during the step, with when (a fraction of the
//! step), where and in which direction. Game systems read them with a
//! `MessageReader<Collision>`. With a fixed [`Time`](crate::app::Time) step the results are the
//! same on every run: no randomness, and messages sorted by entity bits whatever order the
//! query visits entities in.
//!
//! # The core
//!
//! [`find_pairs`] (or [`PairFinder`], which keeps its buffers) takes a slice of [`Body`]
//! (`start`, `end`, `radius`, layers) and returns [`Contact`]s; it knows nothing of the ECS.
//! [`find_pairs_brute_force`] is the O(n²) reference it is tested and benchmarked against.
//!
//! * **Narrow phase** ([`swept_spheres`]): in one sphere's frame the other's centre moves along
//!   a segment; the pair touches when the segment comes within the sum of the radii (a capsule
//!   test of the motion segment). Exact for two movers, so a 0.05-unit projectile at 1,000
//!   units/s cannot pass through a 0.5-unit target between two 60 Hz steps.
//! * **Broad phase**: sort-and-sweep on each body's swept bounding box (start and end spheres).
//!   Bodies are grouped by their [`CollisionLayers`] value; each group is sorted along the axis
//!   on which the centres spread most, and only groups that accept each other are swept
//!   against each other (projectiles are never even compared with projectiles that cannot hit
//!   them). Candidates must also overlap on the two other axes before the narrow phase runs.
//!
//! Why sort-and-sweep rather than a grid or a BVH: the bodies differ in size by orders of
//! magnitude (a 0.05 projectile whose swept box is 17 units long, a 1-unit enemy, a 100-unit
//! station), which leaves a uniform grid without a good cell size — small cells put long
//! boxes in many cells, large cells put many bodies in one — while the sweep needs no tuning
//! at all. It rebuilds from scratch each step (everything moves), costs one sort plus the pairs
//! that overlap on the sweep axis, allocates nothing once its buffers have grown, and is
//! deterministic by construction: it sorts by `(position, index)` and never iterates a hash
//! map. Its weak case is many bodies overlapping on the sweep axis (a dense slab); choosing
//! the axis of largest spread each step and skipping non-interacting layer groups keep that
//! rare for scenes of enemies and projectiles. See `docs/PERFORMANCE.md` for its cost against
//! all pairs.
mod broad_phase;
mod components;
mod narrow_phase;
mod systems;

pub use broad_phase::{Body, Contact, PairFinder, find_pairs, find_pairs_brute_force};
pub use components::{Collider, Collision, CollisionLayers, PreviousPosition};
pub use narrow_phase::{Hit, spheres, swept_spheres};
pub use systems::{CollisionScratch, detect_collisions};

use crate::{
    app::{App, Plugin, PostUpdate},
    transform::TransformSystems,
};
use bevy_ecs::schedule::{IntoScheduleConfigs, SystemSet};

/// The collision systems, for ordering against.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CollisionSystems {
    /// [`detect_collisions`]: after it, this step's [`Collision`] messages are written and
    /// every [`PreviousPosition`] holds the position just tested.
    Detect,
}

/// Registers the [`Collision`] message and runs [`detect_collisions`] in [`PostUpdate`], in
/// [`CollisionSystems::Detect`], after [`TransformSystems::Propagate`].
#[derive(Debug, Default, Clone, Copy)]
pub struct CollisionPlugin;

impl Plugin for CollisionPlugin {
    fn build(&self, app: &mut App) {
        app.add_message::<Collision>().add_systems(
            PostUpdate,
            detect_collisions
                .in_set(CollisionSystems::Detect)
                .after(TransformSystems::Propagate),
        );
    }
}
