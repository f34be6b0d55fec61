//! The HUD's systems.
use super::Hud;
use bevy_ecs::prelude::*;

/// Empties the [`Hud`] for the new frame (keeping its memory).
///
/// **Writes** [`Hud`]. Runs in `PreUpdate` in [`HudSystems::Clear`](super::HudSystems::Clear),
/// before the game systems of `Update` and `PostUpdate` push this frame's elements.
pub fn clear_hud(mut hud: ResMut<Hud>) {
    hud.clear();
}

#[cfg(test)]
mod tests {
    use super::super::HudPlugin;
    use super::*;
    use crate::app::{App, PostUpdate, Update};
    use glam::{Vec2, Vec4};

    #[derive(Resource, Default)]
    struct Frame(u32);

    /// Draws a rect in `Update` on odd frames only and text in `PostUpdate` every frame.
    fn app() -> App {
        let mut app = App::new();
        app.add_plugins(HudPlugin).init_resource::<Frame>();
        app.add_systems(Update, |mut frame: ResMut<Frame>, mut hud: ResMut<Hud>| {
            frame.0 += 1;
            if frame.0 % 2 == 1 {
                hud.rect(Vec2::ZERO, Vec2::splat(4.0), Vec4::ONE);
            }
        });
        app.add_systems(PostUpdate, |mut hud: ResMut<Hud>| {
            hud.text(Vec2::ZERO, 7.0, "-", Vec4::ONE);
        });
        app
    }

    #[test]
    fn the_hud_holds_only_this_frames_elements() {
        let mut app = app();
        let mut counts = Vec::new();
        for _ in 0..4 {
            app.update();
            counts.push(app.world().resource::<Hud>().triangle_count());
        }
        // Odd frames: rect (2) + '-' (one run, 2); even frames: '-' only.
        assert_eq!(
            counts,
            [4, 2, 4, 2],
            "elements of earlier frames were kept or lost"
        );
    }

    #[test]
    fn elements_pushed_between_frames_are_cleared_by_the_next_frame() {
        let mut app = app();
        app.update();
        app.world_mut()
            .resource_mut::<Hud>()
            .disc(Vec2::splat(10.0), 5.0, Vec4::ONE);
        app.update();
        assert_eq!(app.world().resource::<Hud>().triangle_count(), 2);
    }
}
