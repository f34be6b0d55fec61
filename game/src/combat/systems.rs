//! The round's systems, in frame order (see the module docs of [`super`]).
use super::{
    CombatEntity, CombatMeshes, CombatRules, CombatState, Enemy, Fireball, Gun, HitFlash,
    MuzzleFlash, PlayerShip, Projectile, Shard, glow_material, layers,
};
use crate::controls::UiState;
use bevy_ecs::prelude::*;
use engine::{
    app::Time,
    collision::{Collider, Collision, CollisionLayers},
    input::{ButtonInput, KeyCode, MouseButton},
    render::{Material, Mesh, Visibility},
    terrain::{Ground, Terrain},
    transform::{GlobalTransform, Transform},
};
use engine::{
    particles::{ParticleEmitter, SheetFrames},
    sprite::SpriteBlend,
};
use glam::{Quat, Vec3, Vec4};

/// How long an enemy glows white after a hit.
const HIT_FLASH_SECONDS: f32 = 0.12;
/// How long a muzzle flash shows.
const MUZZLE_FLASH_SECONDS: f32 = 0.05;
/// Where the two guns' shots cross, ahead of the camera.
const CONVERGENCE: f32 = 120.0;
/// Enemies' guns are turrets: they fire at the player when it is within about 100° of their
/// heading, so a drone circling the player (heading across it) still shoots.
const FIRE_CONE_COS: f32 = -0.2;
/// Enemies keep at least this many of their radii between their centre and the terrain.
const GROUND_CLEARANCE_RADII: f32 = 3.0;

/// `position` lifted to `clearance` above the ground under it, where there is ground.
fn above_ground(ground: &Ground, position: Vec3, clearance: f32) -> Vec3 {
    match ground.height_at(position.x, position.z) {
        Some(h) if position.y < h + clearance => Vec3::new(position.x, h + clearance, position.z),
        _ => position,
    }
}

/// An enemy flashing white after a hit.
type HitFlashed = (Entity, &'static mut HitFlash, &'static mut Material);

/// Spawns an enemy of type `kind` at `position` heading along `facing`.
pub(super) fn spawn_enemy(
    commands: &mut Commands,
    rules: &CombatRules,
    state: &mut CombatState,
    kind: usize,
    position: Vec3,
    facing: Vec3,
    rule: Option<usize>,
) {
    let (Some(desc), Some(prefab)) = (rules.desc.enemies.get(kind), rules.prefabs.get(kind)) else {
        return;
    };
    let mut t = Transform::from_translation(position).with_scale(Vec3::splat(desc.scale));
    t.look_to(facing, Vec3::Y);
    let cooldown = desc
        .weapon
        .as_deref()
        .and_then(|w| rules.desc.weapon(w))
        .map_or(0.0, |w| w.cooldown);
    let orbit_sign = if state.random() < 0.5 { -1.0 } else { 1.0 };
    prefab.spawn(
        commands,
        (
            t,
            Enemy {
                kind,
                hit_points: desc.hit_points,
                heading: facing.normalize_or(Vec3::Z),
                orbit_sign,
                cooldown,
                rule,
            },
            Collider::sphere(desc.radius / desc.scale),
            layers::ENEMY,
            CombatEntity,
        ),
    );
}

/// R starts the round again (also after game over).
pub fn restart_on_r(world: &mut World) {
    let pressed = world
        .get_resource::<ButtonInput<KeyCode>>()
        .is_some_and(|k| k.just_pressed(KeyCode::R));
    if pressed && world.contains_resource::<CombatRules>() {
        super::start_round(world, true);
        log::info!("round restarted");
    }
}

/// Brings in the spawn rules' enemies on their schedule, at seeded points of their ring around
/// the player, facing the player. Also advances the round clock.
pub fn spawn_enemies(
    mut commands: Commands,
    rules: Option<Res<CombatRules>>,
    mut state: ResMut<CombatState>,
    time: Res<Time>,
    player: Query<&Transform, With<PlayerShip>>,
    enemies: Query<&Enemy>,
    ground: Ground,
) {
    let Some(rules) = rules else {
        return;
    };
    state.elapsed += time.delta_secs();
    let Ok(player) = player.single() else {
        return;
    };
    let state = &mut *state;
    for (index, rule) in rules.desc.spawns.iter().enumerate() {
        let Some(kind) = rules.desc.enemies.iter().position(|e| e.name == rule.enemy) else {
            continue;
        };
        let Some(spawner) = state.spawners.get(index).copied() else {
            continue;
        };
        if spawner.spawned >= rule.count || state.elapsed < spawner.next_at {
            continue;
        }
        if rule.max_alive > 0 {
            let alive = enemies.iter().filter(|e| e.rule == Some(index)).count();
            if alive >= rule.max_alive as usize {
                continue;
            }
        }
        let angle = state.random_range(0.0, std::f32::consts::TAU);
        let distance = state.random_range(rule.ring.0, rule.ring.1);
        let height = state.random_range(rule.height.0, rule.height.1);
        let radius = rules.desc.enemies.get(kind).map_or(1.0, |d| d.radius);
        let position = above_ground(
            &ground,
            player.translation + Vec3::new(angle.cos() * distance, height, angle.sin() * distance),
            GROUND_CLEARANCE_RADII * radius,
        );
        let facing = (player.translation - position).normalize_or(Vec3::Z);
        spawn_enemy(
            &mut commands,
            &rules,
            state,
            kind,
            position,
            facing,
            Some(index),
        );
        if let Some(s) = state.spawners.get_mut(index) {
            s.spawned += 1;
            s.next_at = state.elapsed + rule.interval;
        }
    }
}

/// Enemy behaviour: fly towards the player, then circle at the type's `orbit` distance, keep
/// apart from each other, stay above the terrain where there is one, turn no faster than the
/// type's turn rate, and fire at the player when it is ahead and in range.
#[allow(clippy::too_many_arguments)] // A system's parameters are its data access.
pub fn steer_enemies(
    mut commands: Commands,
    rules: Option<Res<CombatRules>>,
    mut state: ResMut<CombatState>,
    time: Res<Time>,
    meshes: Res<CombatMeshes>,
    player: Query<&Transform, (With<PlayerShip>, Without<Enemy>)>,
    mut enemies: Query<(Entity, &mut Enemy, &mut Transform), Without<Terrain>>,
    mut positions: Local<Vec<(Entity, Vec3, f32)>>,
    ground: Ground,
) {
    let Some(rules) = rules else {
        return;
    };
    let Ok(player) = player.single() else {
        return;
    };
    let dt = time.delta_secs();
    positions.clear();
    positions.extend(enemies.iter().map(|(e, enemy, t)| {
        let radius = rules.desc.enemies.get(enemy.kind).map_or(1.0, |d| d.radius);
        (e, t.translation, radius)
    }));
    for (entity, mut enemy, mut transform) in &mut enemies {
        let Some(desc) = rules.desc.enemies.get(enemy.kind) else {
            continue;
        };
        let position = transform.translation;
        let to_player = player.translation - position;
        let distance = to_player.length().max(1e-3);
        let radial = to_player / distance;
        let mut desired = if distance > desc.orbit * 1.3 {
            radial
        } else {
            let tangent = radial.cross(Vec3::Y).normalize_or(Vec3::X) * enemy.orbit_sign;
            let correction = (distance - desc.orbit) / desc.orbit.max(1.0);
            (tangent + radial * (correction * 1.5)).normalize_or(tangent)
        };
        let mut away = Vec3::ZERO;
        for &(other, at, radius) in positions.iter() {
            if other == entity {
                continue;
            }
            let gap = position - at;
            let keep = 2.5 * (desc.radius + radius);
            let d = gap.length();
            if d < keep && d > 1e-4 {
                away += gap / d * (1.0 - d / keep);
            }
        }
        desired = (desired + away * 2.0).normalize_or(desired);
        // Near the ground, climb: never steer down into it.
        let clearance = GROUND_CLEARANCE_RADII * desc.radius;
        if let Some(h) = ground.height_at(position.x, position.z)
            && position.y < h + 2.0 * clearance
        {
            desired = Vec3::new(desired.x, desired.y.max(0.3), desired.z).normalize_or(Vec3::Y);
        }
        let max_turn = desc.turn_rate.to_radians() * dt;
        let angle = enemy.heading.angle_between(desired);
        let heading = if angle <= max_turn || !angle.is_finite() {
            desired
        } else {
            let axis = enemy.heading.cross(desired).normalize_or(Vec3::Y);
            (Quat::from_axis_angle(axis, max_turn) * enemy.heading).normalize_or(desired)
        };
        enemy.heading = heading;
        transform.translation = above_ground(
            &ground,
            transform.translation + heading * desc.speed * dt,
            clearance,
        );
        transform.look_to(heading, Vec3::Y);

        enemy.cooldown = (enemy.cooldown - dt).max(0.0);
        let weapon = desc.weapon.as_deref().and_then(|w| rules.desc.weapon(w));
        if let Some(weapon) = weapon
            && !state.game_over
            && enemy.cooldown <= 0.0
            && distance < desc.fire_range
            && heading.dot(radial) > FIRE_CONE_COS
        {
            enemy.cooldown = weapon.cooldown;
            let muzzle = transform.translation + heading * (desc.radius * 1.2);
            let aim = (player.translation - muzzle).normalize_or(heading);
            let direction = stray(&mut state, aim, weapon.spread);
            spawn_projectile(
                &mut commands,
                &meshes,
                weapon,
                muzzle,
                direction,
                layers::ENEMY_SHOT,
            );
        }
    }
}

/// `aim` turned by a seeded random angle of at most `spread_degrees` in a random direction.
fn stray(state: &mut CombatState, aim: Vec3, spread_degrees: f32) -> Vec3 {
    if spread_degrees <= 0.0 {
        return aim;
    }
    let angle = state.random().sqrt() * spread_degrees.to_radians();
    let axis = aim.any_orthonormal_vector();
    let around = Quat::from_axis_angle(aim, state.random_range(0.0, std::f32::consts::TAU));
    (around * Quat::from_axis_angle(axis, angle) * aim).normalize_or(aim)
}

fn spawn_projectile(
    commands: &mut Commands,
    meshes: &CombatMeshes,
    weapon: &super::config::WeaponDesc,
    at: Vec3,
    direction: Vec3,
    layers: CollisionLayers,
) {
    let thickness = (weapon.radius * 2.0).max(0.06);
    let mut t =
        Transform::from_translation(at).with_scale(Vec3::new(thickness, thickness, weapon.length));
    t.look_to(direction, Vec3::Y);
    commands.spawn((
        t,
        Mesh::new(meshes.cube),
        glow_material(Vec3::from(weapon.color) * 1.5),
        Projectile {
            velocity: direction * weapon.speed,
            damage: weapon.damage,
            life: weapon.lifetime,
        },
        // The collider's radius is scaled by the largest axis (the bolt's length): undo it.
        Collider::sphere(weapon.radius / weapon.length.max(thickness)),
        layers,
        CombatEntity,
    ));
}

/// The player's guns: left mouse button or Space fires every gun that is ready, towards the
/// point where their shots cross ahead of the crosshair. Not while the cursor is released
/// (the click that grabs it again does not fire) or after game over.
#[allow(clippy::too_many_arguments)] // A system's parameters are its data access.
pub fn fire_guns(
    mut commands: Commands,
    rules: Option<Res<CombatRules>>,
    mut state: ResMut<CombatState>,
    time: Res<Time>,
    meshes: Res<CombatMeshes>,
    keys: Res<ButtonInput<KeyCode>>,
    buttons: Res<ButtonInput<MouseButton>>,
    ui: Option<Res<UiState>>,
    player: Query<&Transform, (With<PlayerShip>, Without<Gun>)>,
    mut guns: Query<&mut Gun>,
    mut was_flying: Local<bool>,
) {
    let Some(rules) = rules else {
        return;
    };
    let dt = time.delta_secs();
    let flying = ui.is_none_or(|ui| ui.flying);
    let trigger = (buttons.pressed(MouseButton::Left) || keys.pressed(KeyCode::Space))
        && flying
        && *was_flying
        && !state.game_over;
    *was_flying = flying;
    let Ok(camera) = player.single() else {
        return;
    };
    let aim = camera.transform_point(Vec3::Z * CONVERGENCE);
    for mut gun in &mut guns {
        gun.cooldown = (gun.cooldown - dt).max(0.0);
        gun.flash = (gun.flash - dt).max(0.0);
        if !trigger || gun.cooldown > 0.0 {
            continue;
        }
        let Some(weapon) = rules.desc.weapons.get(gun.weapon) else {
            continue;
        };
        let muzzle = camera.transform_point(gun.muzzle);
        let direction = (aim - muzzle).normalize_or(camera.forward());
        let direction = stray(&mut state, direction, weapon.spread);
        spawn_projectile(
            &mut commands,
            &meshes,
            weapon,
            muzzle,
            direction,
            layers::PLAYER_SHOT,
        );
        gun.cooldown = weapon.cooldown;
        gun.flash = MUZZLE_FLASH_SECONDS;
        state.shots += 1;
    }
}

/// Moves projectiles along their velocity and removes them at the end of their lifetime.
pub fn move_projectiles(
    mut commands: Commands,
    time: Res<Time>,
    mut projectiles: Query<(Entity, &mut Projectile, &mut Transform)>,
) {
    let dt = time.delta_secs();
    for (entity, mut p, mut t) in &mut projectiles {
        p.life -= dt;
        if p.life <= 0.0 {
            commands.entity(entity).despawn();
            continue;
        }
        t.translation += p.velocity * dt;
    }
}

/// Fireballs, shards, muzzle flashes, enemy hit flashes and the player's red flash.
#[allow(clippy::too_many_arguments)] // A system's parameters are its data access.
pub fn animate_effects(
    mut commands: Commands,
    time: Res<Time>,
    mut state: ResMut<CombatState>,
    mut fireballs: Query<(Entity, &mut Fireball, &mut Transform, &mut Material), Without<Shard>>,
    mut shards: Query<(Entity, &mut Shard, &mut Transform, &mut Material), Without<Fireball>>,
    guns: Query<&Gun>,
    mut flashes: Query<&mut Visibility, With<MuzzleFlash>>,
    mut hit: Query<HitFlashed, (Without<Fireball>, Without<Shard>)>,
) {
    let dt = time.delta_secs();
    if state.hit_flash > 0.0 {
        state.hit_flash = (state.hit_flash - dt).max(0.0);
    }
    for (entity, mut f, mut t, mut m) in &mut fireballs {
        f.age += dt;
        let x = f.age / f.duration;
        if x >= 1.0 {
            commands.entity(entity).despawn();
            continue;
        }
        if x < 0.0 {
            // A puff that has not started yet.
            t.scale = Vec3::ZERO;
            continue;
        }
        // Swells to full size in the first fifth, shrinks away over the last 40 %.
        let grow = (x * 5.0).min(1.0).sqrt();
        let shrink = if x > 0.6 { 1.0 - (x - 0.6) / 0.4 } else { 1.0 };
        t.scale = Vec3::splat(f.size * grow * shrink.max(0.02));
        // White-hot, then the type's colour, then embers.
        let hot = Vec3::new(2.5, 2.2, 1.4);
        let color = if x < 0.15 {
            hot.lerp(f.color * 2.0, x / 0.15)
        } else {
            (f.color * 2.0).lerp(f.color * Vec3::new(0.5, 0.15, 0.05), (x - 0.15) / 0.85)
        };
        if m.glow_color != color {
            m.glow_color = color;
        }
    }
    for (entity, mut s, mut t, mut m) in &mut shards {
        s.age += dt;
        let x = s.age / s.duration;
        if x >= 1.0 {
            commands.entity(entity).despawn();
            continue;
        }
        t.translation += s.velocity * dt;
        s.velocity *= (1.0 - 1.5 * dt).max(0.0);
        let spin = s.spin.length();
        if spin > 0.0 {
            t.rotation = (Quat::from_axis_angle(s.spin / spin, spin * dt) * t.rotation).normalize();
        }
        t.scale = Vec3::splat(s.size * (1.0 - x));
        m.glow_color = Vec3::new(2.0, 0.9, 0.3) * (1.0 - x);
    }
    for gun in &guns {
        let want = if gun.flash > 0.0 {
            Visibility::Visible
        } else {
            Visibility::Hidden
        };
        if let Ok(mut v) = flashes.get_mut(gun.flash_entity)
            && *v != want
        {
            *v = want;
        }
    }
    for (entity, mut flash, mut m) in &mut hit {
        flash.left -= dt;
        if flash.left <= 0.0 {
            m.glow_color = flash.base_glow;
            commands.entity(entity).remove::<HitFlash>();
        } else {
            m.glow_color = flash.base_glow + Vec3::splat(3.0 * flash.left / HIT_FLASH_SECONDS);
        }
    }
}

/// What this step's collisions do: a player's shot damages the first enemy it reached (and is
/// used up), an enemy at 0 hit points explodes and scores; an enemy shot or an enemy ramming
/// the player takes hull points (a ramming enemy is destroyed too, without score); at 0 hull
/// the round is over.
#[allow(clippy::too_many_arguments)]
pub fn resolve_hits(
    mut commands: Commands,
    mut collisions: MessageReader<Collision>,
    rules: Option<Res<CombatRules>>,
    mut state: ResMut<CombatState>,
    meshes: Res<CombatMeshes>,
    projectiles: Query<(&Projectile, &CollisionLayers)>,
    mut enemies: Query<(
        &mut Enemy,
        &GlobalTransform,
        Option<&Material>,
        Option<&HitFlash>,
    )>,
    player: Query<Entity, With<PlayerShip>>,
    mut shots: Local<Vec<(Entity, Entity, f32)>>,
) {
    let Some(rules) = rules else {
        collisions.clear();
        return;
    };
    let player = player.single().ok();
    shots.clear();
    let mut rammed = Vec::new();
    for c in collisions.read() {
        for (shot, target) in [(c.a, c.b), (c.b, c.a)] {
            if projectiles.contains(shot) {
                shots.push((shot, target, c.time_of_impact));
            }
        }
        if let Some(p) = player {
            for (e, other) in [(c.a, c.b), (c.b, c.a)] {
                if e == p && enemies.contains(other) {
                    rammed.push(other);
                }
            }
        }
    }
    // Each projectile hits the first thing it reached this step, once.
    shots.sort_by(|a, b| {
        (a.0.to_bits(), a.2, a.1.to_bits())
            .partial_cmp(&(b.0.to_bits(), b.2, b.1.to_bits()))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    shots.dedup_by_key(|s| s.0);
    let mut killed: Vec<Entity> = Vec::new();
    for &(shot, target, _) in shots.iter() {
        let Ok((projectile, shot_layers)) = projectiles.get(shot) else {
            continue;
        };
        if killed.contains(&target) {
            continue;
        }
        if *shot_layers == layers::PLAYER_SHOT {
            let Ok((mut enemy, _, material, flash)) = enemies.get_mut(target) else {
                continue;
            };
            commands.entity(shot).despawn();
            enemy.hit_points -= projectile.damage;
            if enemy.hit_points <= 0.0 {
                killed.push(target);
                let score = rules.desc.enemies.get(enemy.kind).map_or(0, |d| d.score);
                state.score += score;
                state.kills += 1;
            } else if let Some(m) = material {
                let base_glow = flash.map_or(m.glow_color, |f| f.base_glow);
                commands.entity(target).insert(HitFlash {
                    left: HIT_FLASH_SECONDS,
                    base_glow,
                });
            }
        } else if Some(target) == player {
            commands.entity(shot).despawn();
            damage_player(&mut state, &rules, projectile.damage);
        }
    }
    for enemy in rammed {
        if killed.contains(&enemy) {
            continue;
        }
        let Ok((e, _, _, _)) = enemies.get(enemy) else {
            continue;
        };
        let damage = rules.desc.enemies.get(e.kind).map_or(0.0, |d| d.ram_damage);
        damage_player(&mut state, &rules, damage);
        killed.push(enemy);
    }
    for enemy in killed {
        let Ok((e, global, _, _)) = enemies.get(enemy) else {
            continue;
        };
        if let Some(desc) = rules.desc.enemies.get(e.kind) {
            let textures = rules.effects.get(e.kind).copied().unwrap_or_default();
            explode(
                &mut commands,
                &meshes,
                &mut state,
                global.translation(),
                &desc.death,
                textures,
            );
        }
        commands.entity(enemy).despawn();
    }
}

fn damage_player(state: &mut CombatState, rules: &CombatRules, damage: f32) {
    if state.game_over {
        return;
    }
    state.hull = (state.hull - damage).max(0.0);
    state.hit_flash = rules.desc.player.hit_flash;
    if state.hull <= 0.0 {
        state.game_over = true;
        log::info!(
            "game over: score {}, {} kills, {} shots",
            state.score,
            state.kills,
            state.shots
        );
    }
}

/// An explosion at `at`: with a flame sheet, a hot core, a burst of flame particles and
/// sparks; without one, a fireball of glowing puffs. Shards either way.
fn explode(
    commands: &mut Commands,
    meshes: &CombatMeshes,
    state: &mut CombatState,
    at: Vec3,
    death: &super::config::DeathDesc,
    textures: super::DeathTextures,
) {
    let color = Vec3::from(death.color);
    let puffs = if textures.flames.is_some() { 1 } else { 5 };
    // A lumpy fireball: a few puffs, off-centre, of different sizes, starting one after another.
    for puff in 0..puffs {
        let (offset, size, delay) = if puff == 0 {
            let core = if puffs == 1 { 0.3 } else { 0.8 };
            (Vec3::ZERO, death.size * core, 0.0)
        } else {
            (
                state.random_direction() * death.size * 0.35,
                death.size * state.random_range(0.4, 0.7),
                state.random_range(0.0, 0.15) * death.duration,
            )
        };
        let tint = Vec3::new(
            1.0,
            state.random_range(0.8, 1.2),
            state.random_range(0.7, 1.3),
        );
        let duration = death.duration
            * if puffs == 1 {
                0.35
            } else if puff == 0 {
                1.0
            } else {
                0.8
            };
        commands.spawn((
            Transform::from_translation(at + offset).with_scale(Vec3::ZERO),
            Mesh::new(meshes.sphere),
            glow_material(Vec3::splat(2.5)),
            Fireball {
                age: -delay,
                duration,
                size,
                color: color * tint,
            },
            CombatEntity,
        ));
    }
    let seed = (state.random() * 16_777_216.0) as u64;
    if let Some(flames) = textures.flames {
        commands.spawn((
            // The world matrix too: the emitter is spawned after this step's propagation and
            // bursts before the next.
            Transform::from_translation(at),
            GlobalTransform::from_translation(at),
            ParticleEmitter {
                speed: (death.size * 0.3, death.size * 1.2),
                lifetime_secs: (death.duration * 0.6, death.duration),
                spawn_radius: death.size * 0.25,
                drag: 2.5,
                size: (death.size * 1.6, death.size * 3.2),
                color: (Vec4::new(1.6, 1.25, 0.8, 1.0), (color * 0.9).extend(0.0)),
                texture: Some(flames),
                frames: Some(SheetFrames {
                    columns: 4,
                    rows: 4,
                    first: 0,
                    count: 16,
                }),
                blend: SpriteBlend::Additive,
                seed,
                ..ParticleEmitter::burst(28)
            },
            CombatEntity,
        ));
    }
    if let Some(sparks) = textures.sparks {
        commands.spawn((
            // The world matrix too: the emitter is spawned after this step's propagation and
            // bursts before the next.
            Transform::from_translation(at),
            GlobalTransform::from_translation(at),
            ParticleEmitter {
                speed: (death.size * 2.0, death.size * 5.0),
                lifetime_secs: (death.duration * 0.3, death.duration * 0.9),
                drag: 1.5,
                size: (death.size * 0.12, death.size * 0.03),
                color: (
                    Vec4::new(1.0, 0.85, 0.5, 1.0),
                    Vec4::new(1.0, 0.3, 0.05, 0.0),
                ),
                texture: Some(sparks),
                blend: SpriteBlend::Additive,
                seed: seed ^ 0x5eed,
                ..ParticleEmitter::burst(40)
            },
            CombatEntity,
        ));
    }
    for _ in 0..death.shards {
        let direction = state.random_direction();
        let speed = state.random_range(0.6, 1.4) * death.size * 3.0;
        let spin = state.random_direction() * state.random_range(2.0, 8.0);
        let size = death.size * state.random_range(0.06, 0.14);
        let duration = death.duration * state.random_range(0.8, 1.6);
        commands.spawn((
            Transform::from_translation(at + direction * death.size * 0.3)
                .with_scale(Vec3::splat(size)),
            Mesh::new(meshes.cube),
            glow_material(Vec3::new(2.0, 0.9, 0.3)),
            Shard {
                velocity: direction * speed,
                age: 0.0,
                duration,
                spin,
                size,
            },
            CombatEntity,
        ));
    }
}
