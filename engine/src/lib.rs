#![doc = include_str!("../../README.md")]
pub mod app;
pub mod assets;
pub mod camera;
pub mod collision;
pub mod flight;
pub mod frame;
pub mod hud;
pub mod input;
pub mod particles;
pub mod render;
pub mod rng;
pub mod ron_file;
pub mod scene;
pub mod sprite;
pub mod terrain;
pub mod transform;
#[cfg(feature = "window")]
pub mod window;

/// The types most games use.
pub mod prelude {
    pub use crate::app::{App, Plugin, PostUpdate, PreUpdate, Render, Startup, Time, Update};
    pub use crate::camera::{Camera, CameraPlugin, CameraView};
    pub use crate::collision::{Collider, Collision, CollisionLayers, CollisionPlugin};
    pub use crate::hud::{Hud, HudPlugin};
    pub use crate::input::{ButtonInput, InputPlugin, KeyCode, MouseButton};
    pub use crate::transform::{GlobalTransform, Transform, TransformPlugin};
}
