//! The sprite systems: sheet animation in `Update`, extraction into [`SpriteBatches`] in
//! `Render`.
use super::batch::{SpriteBatches, SpriteInstance};
use super::components::{Sprite, SpriteAnimation};
use crate::app::Time;
use crate::camera::{Camera, CameraView};
use crate::frame::{FrameStats, Visibility};
use crate::transform::GlobalTransform;
use bevy_ecs::prelude::*;

/// Advances every [`SpriteAnimation`] by [`Time`]'s delta and writes the frame's cell into the
/// entity's [`Sprite::uv_rect`]; despawns entities whose `Once` animation has finished and
/// asks for it.
///
/// **Reads** [`Time`]. **Writes** [`SpriteAnimation`], [`Sprite`]. Runs in `Update`, in
/// [`SpriteSystems::Animate`](super::SpriteSystems::Animate).
pub fn animate_sprites(
    time: Res<Time>,
    mut commands: Commands,
    mut sprites: Query<(Entity, &mut SpriteAnimation, &mut Sprite)>,
) {
    let dt = time.delta_secs();
    for (entity, mut animation, mut sprite) in &mut sprites {
        animation.advance(dt);
        let uv = animation.current_uv();
        if sprite.uv_rect != uv {
            sprite.uv_rect = uv;
        }
        if animation.despawn_when_finished && animation.is_finished() {
            commands.entity(entity).despawn();
        }
    }
}

/// Starts the frame's sprite list: clears [`SpriteBatches`].
///
/// **Writes** [`SpriteBatches`]. Runs in `Render`, in
/// [`SpriteSystems::Begin`](super::SpriteSystems::Begin).
pub fn begin_sprites(mut batches: ResMut<SpriteBatches>) {
    batches.clear();
}

/// Adds every visible [`Sprite`] to [`SpriteBatches`], at its entity's world position.
///
/// **Reads** `Sprite`, `GlobalTransform`, `Visibility`. **Writes** [`SpriteBatches`]. Runs in
/// `Render`, in [`SpriteSystems::Collect`](super::SpriteSystems::Collect).
pub fn extract_sprites(
    mut batches: ResMut<SpriteBatches>,
    sprites: Query<(&Sprite, &GlobalTransform, Option<&Visibility>)>,
) {
    for (sprite, global, visibility) in &sprites {
        if visibility == Some(&Visibility::Hidden) {
            continue;
        }
        batches.push(
            sprite.texture,
            sprite.blend,
            SpriteInstance {
                position: global.translation().to_array(),
                rotation: sprite.rotation_radians,
                size: sprite.size.to_array(),
                uv_rect: sprite.uv_rect.to_array(),
                color: sprite.color.to_array(),
            },
        );
    }
}

/// Sorts the alpha sprites back to front as seen from the first [`Camera`] and lays out the
/// draws (nothing is drawn without a camera); writes [`FrameStats::sprites`].
///
/// **Reads** the first `Camera`'s `CameraView`. **Writes** [`SpriteBatches`], [`FrameStats`].
/// Runs in `Render`, in [`SpriteSystems::Finish`](super::SpriteSystems::Finish).
pub fn finish_sprites(
    mut batches: ResMut<SpriteBatches>,
    stats: Option<ResMut<FrameStats>>,
    cameras: Query<&CameraView, With<Camera>>,
) {
    match cameras.iter().next() {
        Some(view) => batches.finish(view.view_from_world),
        None => {
            batches.clear();
            batches.finish(glam::Mat4::IDENTITY);
        }
    }
    if let Some(mut stats) = stats {
        stats.sprites = batches.instances.len() as u32;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sprite::{AnimationMode, UvRect};
    use std::time::Duration;

    #[test]
    fn a_looping_animation_wraps_and_a_once_animation_stops_on_its_last_frame() {
        let looping = SpriteAnimation::new(4, 4, 2, 3, 0.1);
        let cells: Vec<u32> = [0.0, 0.05, 0.1, 0.25, 0.3, 0.41, 1.0]
            .map(|t| looping.cell_at(t))
            .to_vec();
        assert_eq!(cells, [2, 2, 3, 4, 2, 3, 3], "cells 2, 3, 4, then again");
        let once = looping.once();
        let cells: Vec<u32> = [0.0, 0.15, 0.25, 0.3, 99.0]
            .map(|t| once.cell_at(t))
            .to_vec();
        assert_eq!(cells, [2, 3, 4, 4, 4], "once ends on the last frame");
        assert_eq!(once.mode, AnimationMode::Once);
    }

    #[test]
    fn once_reports_finished_after_its_whole_duration_only() {
        let mut a = SpriteAnimation::whole_sheet(2, 2, 0.25).once();
        a.advance(0.9);
        assert!(
            !a.is_finished(),
            "the last frame still shows at 0.9 s of 1 s"
        );
        a.advance(0.2);
        assert!(a.is_finished(), "finished after 4 × 0.25 s");
        let mut looping = SpriteAnimation::whole_sheet(2, 2, 0.25);
        looping.advance(100.0);
        assert!(!looping.is_finished(), "a loop never finishes");
    }

    #[test]
    fn degenerate_sheets_never_panic() {
        let a = SpriteAnimation::new(0, 0, 7, 0, f32::NAN);
        assert_eq!(a.current_uv(), UvRect::FULL);
        assert!(a.once().is_finished());
        assert_eq!(
            SpriteAnimation::new(2, 2, 0, 4, 0.1).cell_at(f32::INFINITY),
            0
        );
        let last = UvRect::sheet_cell(4, 4, 15);
        assert_eq!(
            (last.min.to_array(), last.max.to_array()),
            ([0.75, 0.75], [1.0, 1.0])
        );
    }

    fn app_with_time(step: Duration) -> World {
        let mut world = World::new();
        world.insert_resource(Time::fixed(step));
        world
    }

    #[test]
    fn the_system_writes_the_cell_and_despawns_finished_once_animations() {
        let mut world = app_with_time(Duration::from_millis(100));
        let keep = world
            .spawn(SpriteAnimation::whole_sheet(4, 4, 0.1).once())
            .id();
        let gone = world
            .spawn(SpriteAnimation::whole_sheet(2, 1, 0.1).once_then_despawn())
            .id();
        let mut schedule = Schedule::default();
        schedule.add_systems(animate_sprites);
        for _ in 0..3 {
            world
                .resource_mut::<Time>()
                .advance(std::time::Instant::now());
            schedule.run(&mut world);
        }
        let uv = world.get::<Sprite>(keep).map(|s| s.uv_rect);
        assert_eq!(uv, Some(UvRect::sheet_cell(4, 4, 3)), "cell 3 after 0.3 s");
        assert!(
            world.get_entity(gone).is_err(),
            "a finished once-then-despawn animation despawns its entity"
        );
    }
}
