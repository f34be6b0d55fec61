//! The combat HUD, drawn with the engine's [`Hud`] overlay over the world (window and headless
//! alike): crosshair, score and kills, hull bar, enemies left, a radar of enemy bearings, the
//! red hit flash and the game-over and round-clear notices.
use super::{CombatRules, CombatState, Enemy, PlayerShip};
use bevy_ecs::prelude::*;
use engine::{camera::ViewportSize, hud::Hud, transform::Transform};
use glam::{Vec2, Vec3, Vec4};

/// Range of the radar, world units from the player to its rim.
pub const RADAR_RANGE: f32 = 160.0;

const TEXT: Vec4 = Vec4::new(0.55, 1.0, 0.85, 0.95);
const DIM: Vec4 = Vec4::new(0.35, 0.8, 0.65, 0.45);
const ENEMY: Vec4 = Vec4::new(1.0, 0.25, 0.15, 1.0);

/// Where an enemy shows on the radar, relative to its centre in pixels (+y down = ahead is up),
/// for a radar of `radius` pixels: its bearing in the camera's horizontal plane, distance scaled
/// to [`RADAR_RANGE`] and clamped to the rim.
pub fn radar_blip(camera: &Transform, enemy: Vec3, radius: f32) -> Vec2 {
    let local = camera.rotation.inverse() * (enemy - camera.translation);
    let flat = Vec2::new(local.x, -local.z);
    let distance = flat.length();
    if distance < 1e-6 {
        return Vec2::ZERO;
    }
    flat / distance * (distance / RADAR_RANGE).min(1.0) * radius
}

/// Draws this frame's HUD. Runs in `PostUpdate` after the hits are resolved, so it shows this
/// step's score and hull; nothing without a round.
pub fn draw_hud(
    rules: Option<Res<CombatRules>>,
    state: Res<CombatState>,
    viewport: Option<Res<ViewportSize>>,
    hud: Option<ResMut<Hud>>,
    player: Query<&Transform, With<PlayerShip>>,
    enemies: Query<&Transform, (With<Enemy>, Without<PlayerShip>)>,
) {
    let (Some(rules), Some(viewport), Some(mut hud)) = (rules, viewport, hud) else {
        return;
    };
    let size = Vec2::new(viewport.width as f32, viewport.height as f32);
    let scale = (size.y / 720.0).clamp(0.5, 3.0);
    let text = 21.0 * scale;
    let margin = 18.0 * scale;

    if state.hit_flash > 0.0 && rules.desc.player.hit_flash > 0.0 {
        let a = 0.35 * state.hit_flash / rules.desc.player.hit_flash;
        hud.rect(Vec2::ZERO, size, Vec4::new(0.9, 0.05, 0.02, a));
    }

    // Crosshair: four ticks around a gap, and a dot.
    let c = size * 0.5;
    let (gap, tick, w) = (7.0 * scale, 12.0 * scale, 2.0 * scale.max(1.0));
    for d in [Vec2::X, -Vec2::X, Vec2::Y, -Vec2::Y] {
        hud.line(c + d * gap, c + d * (gap + tick), w, TEXT);
    }
    hud.disc(c, 1.5 * scale.max(1.0), TEXT);

    // Score, kills and shots, top centre (the window's panel hint is top left).
    let score = format!("SCORE {}", state.score);
    let counts = format!("KILLS {}  SHOTS {}", state.kills, state.shots);
    let line = Hud::text_size(text, &score);
    hud.text(Vec2::new(c.x - line.x * 0.5, margin), text, &score, TEXT);
    let under = Hud::text_size(text * 0.7, &counts);
    hud.text(
        Vec2::new(c.x - under.x * 0.5, margin + line.y + 6.0 * scale),
        text * 0.7,
        &counts,
        DIM.with_w(0.9),
    );

    // Hull, bottom left: a bar that goes from green to red.
    let fraction = if state.max_hull > 0.0 {
        (state.hull / state.max_hull).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let bar = Vec2::new(220.0 * scale, 14.0 * scale);
    let bar_at = Vec2::new(margin, size.y - margin - bar.y);
    let label = format!("HULL {:.0}", state.hull.max(0.0).ceil());
    hud.text(bar_at - Vec2::Y * (text + 6.0 * scale), text, &label, TEXT);
    hud.rect(bar_at, bar, Vec4::new(0.05, 0.1, 0.1, 0.6));
    let fill = Vec4::new(1.0 - fraction, 0.25 + 0.75 * fraction, 0.2, 0.9);
    hud.rect(bar_at, Vec2::new(bar.x * fraction, bar.y), fill);

    // Radar, top right: the player at the centre, ahead is up.
    let radius = 70.0 * scale;
    let centre = Vec2::new(size.x - margin - radius, margin + radius);
    hud.disc(centre, radius, Vec4::new(0.0, 0.08, 0.06, 0.45));
    hud.ring(centre, radius, 2.0 * scale.max(1.0), DIM);
    hud.ring(centre, radius * 0.5, 1.0 * scale.max(1.0), DIM.with_w(0.25));
    hud.line(
        centre - Vec2::Y * 6.0 * scale,
        centre + Vec2::Y * 4.0 * scale,
        2.0,
        TEXT,
    );
    let alive = enemies.iter().count() as u32;
    if let Ok(camera) = player.single() {
        for enemy in &enemies {
            let blip = radar_blip(camera, enemy.translation, radius - 4.0 * scale);
            hud.disc(centre + blip, 3.0 * scale.max(1.0), ENEMY);
        }
    }
    let left = alive + state.to_come(&rules.desc);
    let label = format!("ENEMIES {left}");
    let label_size = Hud::text_size(text * 0.7, &label);
    hud.text(
        Vec2::new(
            centre.x - label_size.x * 0.5,
            centre.y + radius + 8.0 * scale,
        ),
        text * 0.7,
        &label,
        TEXT,
    );

    // Notices, centred.
    let notice = if state.game_over {
        Some((
            "GAME OVER",
            format!("SCORE {}  -  PRESS R TO RESTART", state.score),
        ))
    } else if left == 0 {
        Some((
            "ROUND CLEAR",
            format!("SCORE {}  -  PRESS R TO FLY AGAIN", state.score),
        ))
    } else {
        None
    };
    if let Some((title, detail)) = notice {
        let big = 56.0 * scale;
        let t = Hud::text_size(big, title);
        let d = Hud::text_size(text, &detail);
        let top = size.y * 0.32;
        hud.rect(
            Vec2::new(c.x - t.x.max(d.x) * 0.5 - margin, top - margin),
            Vec2::new(t.x.max(d.x) + 2.0 * margin, t.y + d.y + 3.0 * margin),
            Vec4::new(0.0, 0.0, 0.0, 0.55),
        );
        let title_color = if state.game_over {
            Vec4::new(1.0, 0.3, 0.2, 1.0)
        } else {
            TEXT
        };
        hud.text(Vec2::new(c.x - t.x * 0.5, top), big, title, title_color);
        hud.text(
            Vec2::new(c.x - d.x * 0.5, top + t.y + margin),
            text,
            &detail,
            TEXT,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn radar_shows_bearing_relative_to_the_heading() {
        let mut camera = Transform::from_xyz(0.0, 0.0, 0.0);
        let ahead = radar_blip(&camera, Vec3::new(0.0, 5.0, 100.0), 70.0);
        assert!(
            ahead.x.abs() < 1e-4 && ahead.y < 0.0,
            "ahead is up: {ahead}"
        );
        let right = radar_blip(&camera, Vec3::new(50.0, 0.0, 0.0), 70.0);
        assert!(
            right.x > 0.0 && right.y.abs() < 1e-4,
            "right is right: {right}"
        );
        let far = radar_blip(&camera, Vec3::new(0.0, 0.0, -10_000.0), 70.0);
        assert!(
            (far.length() - 70.0).abs() < 1e-3 && far.y > 0.0,
            "behind, on the rim: {far}"
        );
        // Turned 90° to the right, what was on the right is now ahead.
        camera.set_yaw_pitch(std::f32::consts::FRAC_PI_2, 0.0);
        let now = radar_blip(&camera, Vec3::new(50.0, 0.0, 0.0), 70.0);
        assert!(now.x.abs() < 1e-3 && now.y < 0.0, "{now}");
    }
}
