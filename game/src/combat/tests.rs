//! The round through the game's own `App` (no GPU): spawn rules, damage and death, the
//! player's hull, game over and restart.
use super::*;
use engine::{
    app::Time,
    input::{ButtonState, KeyCode, KeyboardInput, MouseButton, MouseButtonInput},
};
use std::time::Duration;

/// A scene with the drone model and `game` as its `game:` section, in a fresh folder.
fn scene(name: &str, game: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("combat-{name}-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    let drone = Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/enemies/drone.obj");
    let text = format!(
        "(camera: (position: (0, 0, 0)), entities: [], game: ({}))",
        game.replace("DRONE", &drone.display().to_string())
    );
    let path = dir.join("scene.ron");
    let written = std::fs::write(&path, text);
    assert!(written.is_ok(), "{written:?}");
    path
}

fn app(path: &Path) -> App {
    let mut app = crate::build_app(engine::render::DebugView::default());
    app.insert_resource(Time::fixed(Duration::from_secs_f64(1.0 / 60.0)));
    let loaded =
        crate::scene::load_world(app.world_mut(), path, crate::scene::CameraPlacement::Start);
    assert!(loaded.is_ok(), "{loaded:?}");
    app
}

fn run(app: &mut App, frames: u32) {
    for _ in 0..frames {
        app.update();
    }
}

fn enemies(app: &mut App) -> Vec<(Enemy, Vec3)> {
    let world = app.world_mut();
    world
        .query::<(&Enemy, &Transform)>()
        .iter(world)
        .map(|(e, t)| (*e, t.translation))
        .collect()
}

fn state(app: &App) -> CombatState {
    app.world().resource::<CombatState>().clone()
}

const WEAPONS: &str = r#"weapons: [
    (name: "laser", speed: 300, damage: 20, cooldown: 0.1, lifetime: 1.0),
    (name: "plasma", speed: 120, damage: 60, cooldown: 0.5, lifetime: 2.0, radius: 0.3),
], guns: [(weapon: "laser", offset: (0, -0.5, 2))],"#;

#[test]
fn spawn_rules_bring_enemies_on_schedule_inside_their_ring_and_under_their_cap() {
    let path = scene(
        "spawn",
        &format!(
            r#"{WEAPONS} enemies: [(name: "drone", mesh: "DRONE", hit_points: 10, speed: 0, radius: 2, score: 5)],
            spawns: [(enemy: "drone", count: 3, interval: 1, delay: 0.5, ring: (50, 60), height: (-5, 5), max_alive: 2)]"#
        ),
    );
    let mut app = app(&path);
    run(&mut app, 25);
    assert!(enemies(&mut app).is_empty(), "nothing before the delay");
    run(&mut app, 10);
    assert_eq!(enemies(&mut app).len(), 1, "the first after 0.5 s");
    run(&mut app, 60);
    let two = enemies(&mut app);
    assert_eq!(two.len(), 2, "the second a second later");
    for (enemy, at) in &two {
        let flat = Vec3::new(at.x, 0.0, at.z).length();
        assert!((50.0..=60.0).contains(&flat), "ring distance {flat}");
        assert!((-5.0..=5.0).contains(&at.y), "height {}", at.y);
        assert_eq!(enemy.rule, Some(0));
    }
    run(&mut app, 120);
    assert_eq!(enemies(&mut app).len(), 2, "max_alive holds the third back");
    let victim = {
        let world = app.world_mut();
        world
            .query_filtered::<Entity, With<Enemy>>()
            .iter(world)
            .next()
    };
    if let Some(victim) = victim {
        app.world_mut().despawn(victim);
    }
    run(&mut app, 2);
    assert_eq!(enemies(&mut app).len(), 2, "the third fills the gap");
    let desc = app.world().resource::<CombatRules>().desc.clone();
    assert_eq!(state(&app).to_come(&desc), 0);
}

fn press(app: &mut App, button: MouseButton, state: ButtonState) {
    app.world_mut()
        .write_message(MouseButtonInput { button, state });
}

#[test]
fn shots_damage_then_destroy_an_enemy_which_explodes_and_scores() {
    let path = scene(
        "damage",
        &format!(
            r#"{WEAPONS} enemies: [(name: "drone", mesh: "DRONE", hit_points: 50, speed: 0, radius: 2, score: 70)],
            placed: [(enemy: "drone", position: (0, -0.5, 40))]"#
        ),
    );
    let mut app = app(&path);
    run(&mut app, 2);
    press(&mut app, MouseButton::Left, ButtonState::Pressed);
    // One shot every 6 frames; each needs about 8 frames to arrive.
    let mut seen_damaged = false;
    for _ in 0..40 {
        app.update();
        if let Some((enemy, _)) = enemies(&mut app).first()
            && enemy.hit_points < 50.0
        {
            seen_damaged = true;
            assert!(enemy.hit_points > 0.0);
        }
        if state(&app).kills == 1 {
            break;
        }
    }
    press(&mut app, MouseButton::Left, ButtonState::Released);
    assert!(seen_damaged, "hit before it died");
    let s = state(&app);
    assert_eq!((s.kills, s.score), (1, 70), "{s:?}");
    assert!(
        s.shots >= 3,
        "three 20-point shots for 50 hit points: {s:?}"
    );
    assert_eq!(s.hull, 100.0, "the player's own shots never hit the player");
    assert!(enemies(&mut app).is_empty(), "the enemy is removed");
    let world = app.world_mut();
    let fire = world.query::<&Fireball>().iter(world).count();
    assert!(fire > 0, "an explosion where it was");
    run(&mut app, 120);
    let world = app.world_mut();
    let left = world.query::<&Fireball>().iter(world).count()
        + world.query::<&Shard>().iter(world).count();
    assert_eq!(left, 0, "the explosion ends");
    let shots = state(&app).shots;
    run(&mut app, 30);
    assert_eq!(state(&app).shots, shots, "no firing once the button is up");
}

#[test]
fn enemy_fire_takes_hull_until_game_over_and_r_restarts_the_round() {
    let path = scene(
        "hull",
        &format!(
            r#"{WEAPONS} player: (hull: 100, radius: 1.5, hit_flash: 0.3),
            enemies: [(name: "drone", mesh: "DRONE", hit_points: 50, speed: 0, radius: 2, weapon: "plasma", fire_range: 100)],
            placed: [(enemy: "drone", position: (0, 0, 30))]"#
        ),
    );
    let mut app = app(&path);
    let mut first_hit = None;
    for frame in 0..200 {
        app.update();
        let s = state(&app);
        if s.hull < 100.0 && first_hit.is_none() {
            first_hit = Some(frame);
            assert_eq!(s.hull, 40.0, "one 60-point plasma bolt");
            assert!(s.hit_flash > 0.0, "the screen flashes red");
        }
        if s.game_over {
            break;
        }
    }
    let s = state(&app);
    assert!(first_hit.is_some(), "the drone hit the player");
    assert!(s.game_over && s.hull == 0.0, "{s:?}");
    // No firing after game over.
    press(&mut app, MouseButton::Left, ButtonState::Pressed);
    run(&mut app, 20);
    assert_eq!(state(&app).shots, 0);
    press(&mut app, MouseButton::Left, ButtonState::Released);
    app.world_mut().write_message(KeyboardInput {
        key: KeyCode::R,
        state: ButtonState::Pressed,
    });
    app.update();
    let s = state(&app);
    assert!(!s.game_over && s.hull == 100.0 && s.score == 0, "{s:?}");
    assert_eq!(enemies(&mut app).len(), 1, "the placed drone is back");
}

#[test]
fn reloading_restarts_the_round_keeps_the_camera_and_a_broken_section_changes_nothing() {
    let game = format!(
        r#"{WEAPONS} enemies: [(name: "drone", mesh: "DRONE", hit_points: 50, speed: 0, radius: 2, score: 70)],
        placed: [(enemy: "drone", position: (0, 0, 40))]"#
    );
    let path = scene("reload", &game);
    let mut app = app(&path);
    press(&mut app, MouseButton::Left, ButtonState::Pressed);
    run(&mut app, 30);
    press(&mut app, MouseButton::Left, ButtonState::Released);
    assert!(state(&app).shots > 0);
    let camera = {
        let world = app.world_mut();
        world
            .query_filtered::<Entity, With<PlayerShip>>()
            .iter(world)
            .next()
    };
    let Some(camera) = camera else {
        panic!("the camera is the player's ship");
    };
    app.world_mut()
        .entity_mut(camera)
        .insert(Transform::from_xyz(7.0, 8.0, 9.0));
    let reloaded =
        crate::scene::load_world(app.world_mut(), &path, crate::scene::CameraPlacement::Keep);
    assert!(reloaded.is_ok(), "{reloaded:?}");
    assert_eq!(state(&app).shots, 0, "a new round");
    assert_eq!(enemies(&mut app).len(), 1);
    assert_eq!(
        app.world().get::<Transform>(camera).map(|t| t.translation),
        Some(Vec3::new(7.0, 8.0, 9.0)),
        "the camera stays where it is"
    );
    // A broken section: the round and the scene stay.
    press(&mut app, MouseButton::Left, ButtonState::Pressed);
    run(&mut app, 10);
    let before = state(&app);
    let broken = game.replace("hit_points: 50", "hit_points: -1");
    let text = format!(
        "(camera: (position: (0, 0, 0)), entities: [], game: ({}))",
        broken.replace(
            "DRONE",
            &Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("../assets/enemies/drone.obj")
                .display()
                .to_string()
        )
    );
    let written = std::fs::write(&path, text);
    assert!(written.is_ok());
    let failed =
        crate::scene::load_world(app.world_mut(), &path, crate::scene::CameraPlacement::Keep);
    let message = failed.map(|_| ()).map_err(|e| format!("{e:#}"));
    assert!(
        message
            .as_ref()
            .is_err_and(|e| e.contains("scene.ron:4: enemy `drone`: hit_points")),
        "{message:?}"
    );
    assert_eq!(state(&app), before, "the round goes on");
    assert!(app.world().contains_resource::<CombatRules>());
}

#[test]
fn a_scene_without_a_game_section_is_a_peaceful_flight() {
    let dir = std::env::temp_dir().join(format!("combat-peace-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    let path = dir.join("scene.ron");
    let written = std::fs::write(&path, "(camera: (position: (0, 0, 0)), entities: [])");
    assert!(written.is_ok());
    let mut app = app(&path);
    press(&mut app, MouseButton::Left, ButtonState::Pressed);
    run(&mut app, 10);
    assert_eq!(crate::combat::round_state(app.world()), None);
    let world = app.world_mut();
    assert_eq!(
        world.query::<&Projectile>().iter(world).count(),
        0,
        "no guns"
    );
}

#[test]
fn an_explosion_with_a_flame_sheet_bursts_particles_where_the_enemy_was() {
    let sprites = Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/sprites");
    let path = scene(
        "flames",
        &format!(
            r#"{WEAPONS} enemies: [(name: "drone", mesh: "DRONE", hit_points: 10, speed: 0, radius: 2,
              death: (size: 6, duration: 0.8, shards: 4, flames: "{}", sparks: "{}"))],
            placed: [(enemy: "drone", position: (0, -0.5, 40))]"#,
            sprites.join("explosion_sheet.png").display(),
            sprites.join("glow.png").display()
        ),
    );
    let mut app = app(&path);
    run(&mut app, 2);
    press(&mut app, MouseButton::Left, ButtonState::Pressed);
    for _ in 0..30 {
        app.update();
        if state(&app).kills == 1 {
            break;
        }
    }
    press(&mut app, MouseButton::Left, ButtonState::Released);
    assert_eq!(state(&app).kills, 1);
    run(&mut app, 3);
    let world = app.world_mut();
    let bursts: Vec<Vec<Vec3>> = world
        .query::<&engine::particles::ParticleState>()
        .iter(world)
        .map(|p| p.positions().to_vec())
        .collect();
    assert_eq!(bursts.len(), 2, "flames and sparks");
    for burst in &bursts {
        assert!(!burst.is_empty());
        for p in burst {
            assert!(
                p.distance(Vec3::new(0.0, -0.5, 40.0)) < 20.0,
                "born where the enemy died: {p}"
            );
        }
    }
}

#[test]
fn enemies_spawn_and_fly_above_the_terrain_under_them() {
    use engine::assets::Assets;
    use engine::terrain::{Terrain, TerrainData};
    let path = scene(
        "ground",
        &format!(
            r#"{WEAPONS} enemies: [(name: "drone", mesh: "DRONE", hit_points: 10, speed: 30, turn_rate: 360, orbit: 20, radius: 2, score: 5)],
            spawns: [(enemy: "drone", count: 4, interval: 0.1, delay: 0, ring: (40, 60), height: (-10, 0), max_alive: 4)]"#
        ),
    );
    let mut app = app(&path);
    // A ridge rising along +X from 5 to 45 units: every spawn point (y -10..0) is under it.
    let data = TerrainData::from_fn(65, 400.0, 40.0, |x, _| (x + 200.0) / 400.0);
    let Ok(data) = data else {
        panic!("field: {data:?}");
    };
    let handle = app
        .world_mut()
        .resource_mut::<Assets<TerrainData>>()
        .add(data);
    app.world_mut().spawn((
        Terrain::new(handle),
        Transform::from_translation(Vec3::new(0.0, 5.0, 0.0)),
    ));
    let ground = |x: f32| 5.0 + (x + 200.0) / 400.0 * 40.0;
    let mut seen = 0;
    for _ in 0..240 {
        run(&mut app, 1);
        for (_, at) in enemies(&mut app) {
            seen += 1;
            assert!(
                at.y >= ground(at.x) + 3.0 * 2.0 - 1e-3,
                "an enemy at {at} is under the clearance above the ground ({})",
                ground(at.x)
            );
        }
    }
    assert_eq!(enemies(&mut app).len(), 4, "all four came");
    assert!(seen > 600, "enemies were checked in most frames: {seen}");
}
