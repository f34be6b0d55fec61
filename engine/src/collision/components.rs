use bevy_ecs::{component::Component, entity::Entity, message::Message};
use glam::Vec3;

/// A sphere collider centred on the entity's origin.
///
/// Written by game code (spawning, scene set-up); read by
/// [`detect_collisions`](super::detect_collisions) in `PostUpdate`. The world-space radius is
/// `radius` times the largest scale axis of the entity's
/// [`GlobalTransform`](crate::transform::GlobalTransform). A collider whose radius or position
/// is negative, NaN or infinite never collides (it is skipped, not an error).
///
/// Requires [`CollisionLayers`] (default: layer 0, accepts every layer) and
/// [`PreviousPosition`], which the collision system keeps.
#[derive(Component, Debug, Clone, Copy, PartialEq)]
#[require(CollisionLayers, PreviousPosition, crate::transform::Transform)]
pub struct Collider {
    /// Radius in the entity's local units.
    pub radius: f32,
}

impl Collider {
    /// A sphere of this local radius.
    pub const fn sphere(radius: f32) -> Self {
        Self { radius }
    }
}

/// Which layers a collider is on and which layers it can touch, as bit masks (bit `i` is layer
/// `i`, up to 32 layers).
///
/// A pair is tested only when each side accepts the other:
/// `a.memberships & b.filters != 0 && b.memberships & a.filters != 0`. So a projectile on a
/// `PROJECTILE` layer that filters only `ENEMY` hits enemies and never its shooter on `PLAYER`,
/// whatever the shooter's own filters say.
///
/// Written by game code; read by [`detect_collisions`](super::detect_collisions).
#[derive(Component, Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct CollisionLayers {
    /// The layers this collider is on.
    pub memberships: u32,
    /// The layers this collider can touch.
    pub filters: u32,
}

impl Default for CollisionLayers {
    /// On layer 0, touching every layer.
    fn default() -> Self {
        Self::new(1, u32::MAX)
    }
}

impl CollisionLayers {
    /// On every layer, touching every layer.
    pub const ALL: Self = Self::new(u32::MAX, u32::MAX);
    /// On no layer, touching nothing: never collides.
    pub const NONE: Self = Self::new(0, 0);

    /// From the two masks.
    pub const fn new(memberships: u32, filters: u32) -> Self {
        Self {
            memberships,
            filters,
        }
    }

    /// Whether a pair of these layers is tested: each side accepts the other.
    #[inline]
    pub const fn interacts_with(self, other: Self) -> bool {
        self.memberships & other.filters != 0 && other.memberships & self.filters != 0
    }
}

/// The collider's world-space centre at the end of the previous collision step: the start of
/// the motion segment that this step sweeps.
///
/// Written only by [`detect_collisions`](super::detect_collisions), after testing, with the
/// position it just tested (`PostUpdate`). `None` (a new collider) means the body is tested at
/// rest at its current position in its first step. Game code sets it to `None` after a
/// teleport, so the jump is not swept as motion.
#[derive(Component, Debug, Clone, Copy, PartialEq, Default)]
pub struct PreviousPosition(pub Option<Vec3>);

/// Two colliders touched during a collision step.
///
/// Written by [`detect_collisions`](super::detect_collisions) in `PostUpdate` (in
/// [`CollisionSystems::Detect`](super::CollisionSystems)), one message per touching pair per
/// step — a pair that stays overlapping is reported every step, with `time_of_impact` 0.
/// Read by game systems with a `MessageReader<Collision>`, in the same `PostUpdate` after
/// `CollisionSystems::Detect` or in the next frame's `Update`. Within a step, messages come in
/// ascending order of `(a.to_bits(), b.to_bits())`.
#[derive(Message, Debug, Clone, Copy, PartialEq)]
pub struct Collision {
    /// The entity with the lower [`Entity::to_bits`].
    pub a: Entity,
    /// The other entity.
    pub b: Entity,
    /// World-space point between the two surfaces at first contact.
    pub point: Vec3,
    /// Unit world-space vector from `a`'s centre towards `b`'s at first contact.
    pub normal: Vec3,
    /// First contact as a fraction of the step, `0.0..=1.0` (0 when already overlapping at its
    /// start).
    pub time_of_impact: f32,
}
