use super::{FlightControl, FlightSettings, FlightState};
use crate::{
    app::Time,
    input::{AccumulatedMouseMotion, ButtonInput, KeyCode},
    transform::Transform,
};
use bevy_ecs::prelude::*;
use glam::{EulerRot, Quat, Vec2, Vec3};

/// The camera-local direction the held keys ask for (not normalised): +X right (D), +Y up (E),
/// +Z forward (W).
pub fn key_direction(keys: &ButtonInput<KeyCode>) -> Vec3 {
    let axis = |plus: KeyCode, minus: KeyCode| {
        f32::from(u8::from(keys.pressed(plus))) - f32::from(u8::from(keys.pressed(minus)))
    };
    Vec3::new(
        axis(KeyCode::D, KeyCode::A),
        axis(KeyCode::E, KeyCode::Q),
        axis(KeyCode::W, KeyCode::S),
    )
}

/// Advances position and velocity by `dt` seconds towards `target` velocity under drag `k`.
///
/// This is the exact solution of `v' = k·(target − v)`, `p' = v` for a constant target, so any
/// split of a time span into steps gives the same result: two steps of 1/30 s land where four
/// steps of 1/60 s land. With `k = 0` the velocity never changes.
pub fn integrate(position: Vec3, velocity: Vec3, target: Vec3, k: f32, dt: f32) -> (Vec3, Vec3) {
    if !dt.is_finite() || dt <= 0.0 {
        return (position, velocity);
    }
    if !k.is_finite() || k <= 0.0 {
        return (position + velocity * dt, velocity);
    }
    let gap = velocity - target;
    let decay = (-k * dt).exp();
    // ∫₀^dt e^{-k·t} dt = (1 - e^{-k·dt}) / k
    let closed = (1.0 - decay) / k;
    (position + target * dt + gap * closed, target + gap * decay)
}

/// Applies mouse motion (in pixels) to yaw and pitch, clamping pitch.
pub fn look(state: &mut FlightState, settings: &FlightSettings, delta_pixels: Vec2) {
    let delta = delta_pixels * settings.radians_per_pixel;
    if !delta.is_finite() {
        return;
    }
    let limit = settings
        .pitch_limit_radians
        .clamp(0.0, 89.9f32.to_radians());
    state.yaw_radians = (state.yaw_radians + delta.x).rem_euclid(std::f32::consts::TAU);
    state.pitch_radians = (state.pitch_radians + delta.y).clamp(-limit, limit);
}

/// Flies every camera with [`FlightSettings`]: mouse look from the raw motion accumulated this
/// frame, then velocity and position from the held keys.
///
/// **Reads** [`Time`], [`ButtonInput<KeyCode>`], [`AccumulatedMouseMotion`], [`FlightControl`].
/// **Writes** [`FlightState`] and the entity's [`Transform`] (translation and rotation). Runs in
/// `Update`, in [`FlightSystems::Fly`](super::FlightSystems), after input and before transform
/// propagation, so a child of the camera (the cockpit) follows in the same frame.
pub fn fly_cameras(
    time: Res<Time>,
    keys: Res<ButtonInput<KeyCode>>,
    motion: Res<AccumulatedMouseMotion>,
    control: Option<Res<FlightControl>>,
    mut cameras: Query<(&FlightSettings, &mut FlightState, &mut Transform)>,
) {
    let active = control.is_none_or(|c| c.active);
    let dt = time.delta_secs();
    for (settings, mut state, mut transform) in &mut cameras {
        if !state.synced {
            let (yaw, pitch, _) = transform.rotation.to_euler(EulerRot::YXZ);
            state.yaw_radians = yaw;
            state.pitch_radians = pitch;
            state.synced = true;
        }
        let mut direction = Vec3::ZERO;
        let mut speed = settings.speed;
        if active {
            look(&mut state, settings, motion.delta);
            direction = key_direction(&keys).normalize_or_zero();
            if keys.any_pressed([KeyCode::ShiftLeft, KeyCode::ShiftRight]) {
                speed *= settings.boost;
            }
        }
        let rotation = Quat::from_euler(EulerRot::YXZ, state.yaw_radians, state.pitch_radians, 0.0);
        let target = rotation * direction * speed;
        let (position, velocity) = integrate(
            transform.translation,
            state.velocity,
            target,
            settings.drag,
            dt,
        );
        state.velocity = velocity;
        if transform.rotation != rotation {
            transform.rotation = rotation;
        }
        if transform.translation != position {
            transform.translation = position;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{
        app::App,
        flight::FlightPlugin,
        input::{ButtonState, InputPlugin, KeyboardInput, MouseMotion},
        transform::TransformPlugin,
    };
    use std::time::Duration;

    fn fly(steps: u32, dt: f64, key: Option<KeyCode>) -> (Vec3, Vec3) {
        fly_keys(steps, dt, key.as_slice())
    }

    fn fly_keys(steps: u32, dt: f64, keys: &[KeyCode]) -> (Vec3, Vec3) {
        let mut app = App::new();
        app.add_plugins((InputPlugin, TransformPlugin, FlightPlugin))
            .insert_resource(Time::fixed(Duration::from_secs_f64(dt)));
        let camera = app
            .world_mut()
            .spawn((FlightSettings::default(), Transform::IDENTITY))
            .id();
        for &key in keys {
            app.world_mut().write_message(KeyboardInput {
                key,
                state: ButtonState::Pressed,
            });
        }
        for _ in 0..steps {
            app.update();
        }
        let t = app
            .world()
            .get::<Transform>(camera)
            .copied()
            .unwrap_or_default();
        let v = app
            .world()
            .get::<FlightState>(camera)
            .map(|s| s.velocity)
            .unwrap_or_default();
        (t.translation, v)
    }

    #[test]
    fn two_steps_of_a_thirtieth_land_where_four_steps_of_a_sixtieth_land() {
        let (p30, v30) = fly(2, 1.0 / 30.0, Some(KeyCode::W));
        let (p60, v60) = fly(4, 1.0 / 60.0, Some(KeyCode::W));
        assert!(p30.z > 0.1, "W moves forward (+Z), got {p30}");
        assert!(
            (p30 - p60).length() < 1e-5,
            "position after 1/15 s must not depend on the step: {p30} vs {p60}"
        );
        assert!(
            (v30 - v60).length() < 1e-4,
            "velocity after 1/15 s must not depend on the step: {v30} vs {v60}"
        );
    }

    #[test]
    fn velocity_approaches_cruise_speed_and_coasts_to_a_stop() {
        let settings = FlightSettings::default();
        let target = Vec3::Z * settings.speed;
        let (mut p, mut v) = (Vec3::ZERO, Vec3::ZERO);
        for _ in 0..120 {
            (p, v) = integrate(p, v, target, settings.drag, 1.0 / 60.0);
        }
        assert!(
            (v - target).length() < 0.01,
            "after 2 s at drag 6 velocity is ~cruise, got {v}"
        );
        for _ in 0..240 {
            (p, v) = integrate(p, v, Vec3::ZERO, settings.drag, 1.0 / 60.0);
        }
        assert!(
            v.length() < 1e-3,
            "released keys let drag stop the ship, got {v}"
        );
        assert!(p.is_finite());
    }

    #[test]
    fn mouse_deltas_turn_by_the_same_angle_at_any_frame_rate() {
        let settings = FlightSettings::default();
        let mut a = FlightState::default();
        let mut b = FlightState::default();
        look(&mut a, &settings, Vec2::new(100.0, 0.0));
        look(&mut b, &settings, Vec2::new(50.0, 0.0));
        look(&mut b, &settings, Vec2::new(50.0, 0.0));
        assert!(
            (a.yaw_radians - 0.25).abs() < 1e-6,
            "100 px × 0.0025 rad/px = 0.25 rad"
        );
        assert!((a.yaw_radians - b.yaw_radians).abs() < 1e-6);
    }

    #[test]
    fn pitch_is_clamped_short_of_the_pole() {
        let settings = FlightSettings::default();
        let mut state = FlightState::default();
        look(&mut state, &settings, Vec2::new(0.0, 1e6));
        assert!((state.pitch_radians - settings.pitch_limit_radians).abs() < 1e-6);
        look(&mut state, &settings, Vec2::new(0.0, -1e7));
        assert!((state.pitch_radians + settings.pitch_limit_radians).abs() < 1e-6);
        look(&mut state, &settings, Vec2::new(f32::NAN, 0.0));
        assert!(state.yaw_radians.is_finite(), "a NaN delta is ignored");
    }

    #[test]
    fn mouse_right_turns_right_and_down_looks_down() {
        let mut app = App::new();
        app.add_plugins((InputPlugin, TransformPlugin, FlightPlugin));
        let camera = app.world_mut().spawn(FlightSettings::default()).id();
        app.world_mut().write_message(MouseMotion {
            delta: Vec2::new(200.0, 100.0),
        });
        app.update();
        let forward = app.world().get::<Transform>(camera).map(Transform::forward);
        let forward = forward.unwrap_or_default();
        assert!(
            forward.x > 0.1,
            "moving the mouse right turns right, forward {forward}"
        );
        assert!(
            forward.y < -0.1,
            "moving the mouse down looks down, forward {forward}"
        );
    }

    #[test]
    fn inactive_control_ignores_keys_and_mouse() {
        let mut app = App::new();
        app.add_plugins((InputPlugin, TransformPlugin, FlightPlugin))
            .insert_resource(FlightControl { active: false });
        let camera = app.world_mut().spawn(FlightSettings::default()).id();
        app.world_mut().write_message(KeyboardInput {
            key: KeyCode::W,
            state: ButtonState::Pressed,
        });
        app.world_mut().write_message(MouseMotion {
            delta: Vec2::new(200.0, 0.0),
        });
        for _ in 0..10 {
            app.update();
        }
        let t = app
            .world()
            .get::<Transform>(camera)
            .copied()
            .unwrap_or_default();
        assert_eq!(t.translation, Vec3::ZERO);
        assert_eq!(t.rotation, Quat::IDENTITY);
    }

    #[test]
    fn shift_multiplies_speed_and_q_moves_down() {
        let keys = |list: &[KeyCode]| {
            let mut k = ButtonInput::<KeyCode>::default();
            list.iter().for_each(|&key| k.press(key));
            k
        };
        assert_eq!(key_direction(&keys(&[KeyCode::Q])), Vec3::NEG_Y);
        assert_eq!(key_direction(&keys(&[KeyCode::A, KeyCode::D])), Vec3::ZERO);
        let (slow, _) = fly(30, 1.0 / 60.0, Some(KeyCode::W));
        let (fast, _) = fly_keys(30, 1.0 / 60.0, &[KeyCode::W, KeyCode::ShiftLeft]);
        assert!(
            (fast.z / slow.z - FlightSettings::default().boost).abs() < 1e-3,
            "Shift flies boost × faster: {fast} vs {slow}"
        );
    }
}
