//! The combat round: enemies from the scene's `game:` section, the player's guns and hull,
//! projectiles, hits, explosions, score, game over and restart.
//!
//! Frame flow (all on the engine's schedules, one fixed step per frame under `Time::fixed`):
//! - `Update`, after flight: [`systems::restart_on_r`] → [`systems::spawn_enemies`] →
//!   [`systems::steer_enemies`] (approach, circle, keep apart, fire) → [`systems::fire_guns`]
//!   → [`systems::move_projectiles`] → [`systems::animate_effects`].
//! - `PostUpdate`, after the engine's collision step: [`systems::resolve_hits`] reads this
//!   step's [`Collision`](engine::collision::Collision) messages (damage, deaths, explosions,
//!   score, the player's hull), then [`hud::draw_hud`] draws the HUD for `Render`.
//!
//! Loading: [`prepare`] reads and checks the section and loads the enemy models (touching no
//! entity), [`apply`] starts a round with them; [`start_round`] (also on R) resets it.
mod config;
pub mod hud;
mod systems;

pub use config::{CombatDesc, CombatError};

use bevy_ecs::{hierarchy::ChildOf, prelude::*};
use engine::{
    app::{App, Plugin, PostUpdate, Update},
    assets::{Assets, Handle, MeshData, TextureData, TextureRole},
    collision::{Collider, CollisionLayers, CollisionPlugin, CollisionSystems, PreviousPosition},
    flight::{FlightState, FlightSystems},
    particles::ParticleRng,
    render::{CockpitLayer, Material, Mesh, Visibility},
    scene::{MaterialOverrides, PlayerCamera, Prefab},
    transform::Transform,
};
use glam::Vec3;
use std::path::Path;

/// Collision layers of the round.
pub mod layers {
    use engine::collision::CollisionLayers;
    const PLAYER_BIT: u32 = 1 << 0;
    const ENEMY_BIT: u32 = 1 << 1;
    const PLAYER_SHOT_BIT: u32 = 1 << 2;
    const ENEMY_SHOT_BIT: u32 = 1 << 3;
    /// The player's ship: rammed by enemies, hit by their shots.
    pub const PLAYER: CollisionLayers =
        CollisionLayers::new(PLAYER_BIT, ENEMY_BIT | ENEMY_SHOT_BIT);
    /// Enemies: hit by the player's shots, ram the player; they steer clear of each other.
    pub const ENEMY: CollisionLayers =
        CollisionLayers::new(ENEMY_BIT, PLAYER_BIT | PLAYER_SHOT_BIT);
    /// The player's projectiles: hit enemies only, never the ship that fired them.
    pub const PLAYER_SHOT: CollisionLayers = CollisionLayers::new(PLAYER_SHOT_BIT, ENEMY_BIT);
    /// Enemy projectiles: hit the player only.
    pub const ENEMY_SHOT: CollisionLayers = CollisionLayers::new(ENEMY_SHOT_BIT, PLAYER_BIT);
}

/// Everything the round spawned (enemies, guns, projectiles, effects): despawned when a round
/// starts again or the scene is reloaded.
#[derive(Component, Debug, Clone, Copy, Default)]
pub struct CombatEntity;

/// The player's ship, on the player camera while a round is loaded.
#[derive(Component, Debug, Clone, Copy, Default)]
pub struct PlayerShip;

/// An enemy. Written by [`systems::spawn_enemies`] and [`systems::steer_enemies`], damaged by
/// [`systems::resolve_hits`].
#[derive(Component, Debug, Clone, Copy, PartialEq)]
pub struct Enemy {
    /// Index of its type in [`CombatDesc::enemies`].
    pub kind: usize,
    /// Hit points left.
    pub hit_points: f32,
    /// Unit direction it flies in.
    pub heading: Vec3,
    /// +1 or −1: which way round it circles the player.
    pub orbit_sign: f32,
    /// Seconds until its weapon is ready.
    pub cooldown: f32,
    /// The spawn rule it came from (`None`: placed).
    pub rule: Option<usize>,
}

/// A projectile in flight.
#[derive(Component, Debug, Clone, Copy, PartialEq)]
pub struct Projectile {
    /// World velocity, units per second.
    pub velocity: Vec3,
    /// Hit points it takes.
    pub damage: f32,
    /// Seconds left before it vanishes.
    pub life: f32,
}

/// One of the player's guns (a child of the camera, drawn with the cockpit).
#[derive(Component, Debug, Clone, Copy, PartialEq)]
pub struct Gun {
    /// Index of its weapon in [`CombatDesc::weapons`].
    pub weapon: usize,
    /// Muzzle position in camera space.
    pub muzzle: Vec3,
    /// Seconds until it can fire again.
    pub cooldown: f32,
    /// Seconds the muzzle flash still shows.
    pub flash: f32,
    /// The muzzle flash entity.
    pub flash_entity: Entity,
}

/// The muzzle flash of a gun.
#[derive(Component, Debug, Clone, Copy, Default)]
pub struct MuzzleFlash;

/// An explosion's fireball: swells, then fades and shrinks.
#[derive(Component, Debug, Clone, Copy, PartialEq)]
pub struct Fireball {
    /// Seconds since it started.
    pub age: f32,
    /// Seconds it lasts.
    pub duration: f32,
    /// Largest radius.
    pub size: f32,
    /// Glow at its hottest.
    pub color: Vec3,
}

/// A glowing shard flung out by an explosion.
#[derive(Component, Debug, Clone, Copy, PartialEq)]
pub struct Shard {
    /// World velocity.
    pub velocity: Vec3,
    /// Seconds since it started.
    pub age: f32,
    /// Seconds it lasts.
    pub duration: f32,
    /// Spin axis (unit) times radians per second.
    pub spin: Vec3,
    /// Size at the start.
    pub size: f32,
}

/// A short white flash on an enemy that was hit.
#[derive(Component, Debug, Clone, Copy, PartialEq)]
pub struct HitFlash {
    /// Seconds left.
    pub left: f32,
    /// Its glow colour without the flash.
    pub base_glow: Vec3,
}

/// The loaded rules: the `game:` section and the enemy models. Present only while the scene
/// has a `game:` section.
#[derive(Resource, Debug, Clone)]
pub struct CombatRules {
    /// The section as written.
    pub desc: CombatDesc,
    /// One model per enemy type, in [`CombatDesc::enemies`] order.
    pub prefabs: Vec<Prefab>,
    /// The death effect textures of each enemy type, in the same order.
    pub effects: Vec<DeathTextures>,
    /// Where a round starts the camera (the scene's camera start).
    pub camera_start: Transform,
}

/// The textures of an enemy type's death effect.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DeathTextures {
    /// The flame sheet (4×4 cells).
    pub flames: Option<Handle<TextureData>>,
    /// The spark glow.
    pub sparks: Option<Handle<TextureData>>,
}

/// Per spawn rule: how many came and when the next is due.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SpawnerState {
    /// Spawned so far.
    pub spawned: u32,
    /// Round time of the next arrival.
    pub next_at: f32,
}

/// The round's score and state. Written by the combat systems; read by the HUD and `--stats`.
#[derive(Resource, Debug, Clone, PartialEq)]
pub struct CombatState {
    /// Points scored.
    pub score: u32,
    /// Enemies destroyed by the player's shots.
    pub kills: u32,
    /// Projectiles the player fired.
    pub shots: u32,
    /// Hull points left.
    pub hull: f32,
    /// Hull points at the start.
    pub max_hull: f32,
    /// The hull reached 0: no more firing until R.
    pub game_over: bool,
    /// Seconds the red hit flash still shows.
    pub hit_flash: f32,
    /// Seconds since the round started.
    pub elapsed: f32,
    /// One per spawn rule.
    pub spawners: Vec<SpawnerState>,
    /// The round's random numbers (spawn points, orbit directions, shot spread, shards).
    pub rng: ParticleRng,
}

impl Default for CombatState {
    fn default() -> Self {
        Self {
            score: 0,
            kills: 0,
            shots: 0,
            hull: 0.0,
            max_hull: 0.0,
            game_over: false,
            hit_flash: 0.0,
            elapsed: 0.0,
            spawners: Vec::new(),
            rng: ParticleRng::new(0),
        }
    }
}

impl CombatState {
    /// Enemies still to come from the spawn rules.
    pub fn to_come(&self, desc: &CombatDesc) -> u32 {
        desc.spawns
            .iter()
            .zip(&self.spawners)
            .map(|(rule, s)| rule.count.saturating_sub(s.spawned))
            .sum()
    }

    /// A uniform number in `[0, 1)` from the round's generator.
    pub fn random(&mut self) -> f32 {
        self.rng.unit()
    }

    /// A uniform number in `[lo, hi)`.
    pub fn random_range(&mut self, lo: f32, hi: f32) -> f32 {
        self.rng.range((lo, hi))
    }

    /// A uniform unit vector.
    pub fn random_direction(&mut self) -> Vec3 {
        let z = self.random_range(-1.0, 1.0);
        let phi = self.random_range(0.0, std::f32::consts::TAU);
        let r = (1.0 - z * z).max(0.0).sqrt();
        Vec3::new(r * phi.cos(), z, r * phi.sin())
    }
}

/// The built-in meshes of the round, made once.
#[derive(Resource, Debug, Clone, Copy)]
pub struct CombatMeshes {
    /// A unit cube: bolts, shards and gun barrels, scaled.
    pub cube: Handle<MeshData>,
    /// A unit-radius sphere: fireballs and muzzle flashes.
    pub sphere: Handle<MeshData>,
}

impl FromWorld for CombatMeshes {
    fn from_world(world: &mut World) -> Self {
        let mut meshes = world.get_resource_or_init::<Assets<MeshData>>();
        Self {
            cube: meshes.add(MeshData::cuboid(Vec3::splat(0.5))),
            sphere: meshes.add(MeshData::uv_sphere(1.0, 12, 24)),
        }
    }
}

/// A material that only glows: bolts, flashes, fireballs.
pub fn glow_material(color: Vec3) -> Material {
    Material {
        c_d: 0.0,
        c_s: 0.0,
        c_a: 0.0,
        c_g: 1.0,
        glow_color: color,
        ..Material::default()
    }
}

/// The combat systems and resources. Rounds start with [`apply`].
#[derive(Debug, Default, Clone, Copy)]
pub struct CombatPlugin;

impl Plugin for CombatPlugin {
    fn build(&self, app: &mut App) {
        app.add_plugins(CollisionPlugin)
            .init_resource::<CombatState>()
            .init_resource::<CombatMeshes>()
            .add_systems(
                Update,
                (
                    systems::restart_on_r,
                    systems::spawn_enemies,
                    systems::steer_enemies,
                    systems::fire_guns,
                    systems::move_projectiles,
                    systems::animate_effects,
                )
                    .chain()
                    .after(FlightSystems::Fly),
            )
            .add_systems(
                PostUpdate,
                (systems::resolve_hits, hud::draw_hud)
                    .chain()
                    .after(CollisionSystems::Detect),
            );
    }
}

/// Reads the `game:` section of the scene at `path` and loads its enemy models into the asset
/// stores, touching no entity: `None` when the scene has no such section.
pub fn prepare(world: &mut World, path: &Path) -> Result<Option<CombatRules>, CombatError> {
    let Some(desc) = CombatDesc::load(path)? else {
        return Ok(None);
    };
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut prefabs = Vec::with_capacity(desc.enemies.len());
    for enemy in &desc.enemies {
        let prefab = Prefab::load(world, dir.join(&enemy.mesh), &MaterialOverrides::default())
            .map_err(|source| CombatError::Model {
                path: path.to_path_buf(),
                enemy: enemy.name.clone(),
                source: Box::new(source),
            })?;
        prefabs.push(prefab);
    }
    let limit = engine::scene::TextureLimits::max_dimension_in(world);
    let mut textures = world.get_resource_or_init::<Assets<TextureData>>();
    let mut load = |name: &Option<String>| {
        name.as_ref().map(|n| {
            let (handle, error) = textures.load_texture(&dir.join(n), TextureRole::Diffuse, limit);
            if let Some(e) = error {
                log::warn!("{}: {e}; using the fallback texture", path.display());
            }
            handle
        })
    };
    let effects = desc
        .enemies
        .iter()
        .map(|e| DeathTextures {
            flames: load(&e.death.flames),
            sparks: load(&e.death.sparks),
        })
        .collect();
    let camera_start = desc.camera.start_transform();
    Ok(Some(CombatRules {
        desc,
        prefabs,
        effects,
        camera_start,
    }))
}

/// The round's state when a round is loaded (the scene has a `game:` section).
pub fn round_state(world: &World) -> Option<CombatState> {
    if !world.contains_resource::<CombatRules>() {
        return None;
    }
    world.get_resource::<CombatState>().cloned()
}

/// Installs `rules` (or, with `None`, ends combat: a peaceful scene) and starts a round,
/// with the camera at the scene's start when `place_camera`.
pub fn apply(world: &mut World, rules: Option<CombatRules>, place_camera: bool) {
    despawn_round(world);
    let players: Vec<Entity> = world
        .query_filtered::<Entity, With<PlayerShip>>()
        .iter(world)
        .collect();
    for e in players {
        if let Ok(mut e) = world.get_entity_mut(e) {
            e.remove::<(PlayerShip, Collider, CollisionLayers, PreviousPosition)>();
        }
    }
    match rules {
        Some(rules) => {
            world.insert_resource(rules);
            start_round(world, place_camera);
        }
        None => {
            world.remove_resource::<CombatRules>();
            world.insert_resource(CombatState::default());
        }
    }
}

fn despawn_round(world: &mut World) {
    let old: Vec<Entity> = world
        .query_filtered::<Entity, With<CombatEntity>>()
        .iter(world)
        .collect();
    for e in old {
        if let Ok(e) = world.get_entity_mut(e) {
            e.despawn();
        }
    }
}

/// Starts the round again: clears enemies, shots and effects, resets the score and hull, puts
/// the camera at the scene's start (when `place_camera`), arms the guns and places the
/// starting enemies.
pub fn start_round(world: &mut World, place_camera: bool) {
    despawn_round(world);
    let Some(rules) = world.get_resource::<CombatRules>().cloned() else {
        return;
    };
    let desc = &rules.desc;
    world.insert_resource(CombatState {
        hull: desc.player.hull,
        max_hull: desc.player.hull,
        spawners: desc
            .spawns
            .iter()
            .map(|s| SpawnerState {
                spawned: 0,
                next_at: s.delay,
            })
            .collect(),
        rng: ParticleRng::new(desc.seed),
        ..CombatState::default()
    });
    let meshes = *world.get_resource_or_init::<CombatMeshes>();
    let camera = world
        .query_filtered::<Entity, With<PlayerCamera>>()
        .iter(world)
        .next();
    if let Some(camera) = camera
        && let Ok(mut e) = world.get_entity_mut(camera)
    {
        if place_camera {
            e.insert((rules.camera_start, FlightState::default()));
        }
        e.insert((
            PlayerShip,
            Collider::sphere(desc.player.radius),
            layers::PLAYER,
            PreviousPosition(None),
        ));
        for gun in &desc.guns {
            let Some(weapon) = desc.weapons.iter().position(|w| w.name == gun.weapon) else {
                continue;
            };
            let color = Vec3::from(desc.weapons[weapon].color);
            let muzzle = Vec3::from(gun.offset);
            let flash = world
                .spawn((
                    Transform::from_translation(muzzle + Vec3::Z * 0.15)
                        .with_scale(Vec3::new(0.1, 0.1, 0.25)),
                    Mesh::new(meshes.sphere),
                    glow_material(color * 2.0),
                    Visibility::Hidden,
                    CockpitLayer,
                    MuzzleFlash,
                    CombatEntity,
                    ChildOf(camera),
                ))
                .id();
            // The barrel ends at the muzzle and reaches back under the cockpit's rim.
            let barrel_length = 2.0;
            world.spawn((
                Transform::from_translation(muzzle - Vec3::Z * (barrel_length * 0.5))
                    .with_scale(Vec3::new(0.12, 0.12, barrel_length)),
                Mesh::new(meshes.cube),
                Material {
                    diffuse_color: Vec3::new(0.16, 0.17, 0.2),
                    specular_color: Vec3::splat(0.8),
                    shininess: 60.0,
                    ..Material::default()
                },
                CockpitLayer,
                Gun {
                    weapon,
                    muzzle,
                    cooldown: 0.0,
                    flash: 0.0,
                    flash_entity: flash,
                },
                CombatEntity,
                ChildOf(camera),
            ));
        }
    }
    let mut queue = bevy_ecs::world::CommandQueue::default();
    let mut state = world.resource::<CombatState>().clone();
    {
        let mut commands = Commands::new(&mut queue, world);
        for placed in &desc.placed {
            let Some(kind) = desc.enemies.iter().position(|e| e.name == placed.enemy) else {
                continue;
            };
            let position = Vec3::from(placed.position);
            let facing = (rules.camera_start.translation - position).normalize_or(Vec3::NEG_Z);
            systems::spawn_enemy(
                &mut commands,
                &rules,
                &mut state,
                kind,
                position,
                facing,
                None,
            );
        }
    }
    queue.apply(world);
    world.insert_resource(state);
}

#[cfg(test)]
mod tests;
