//! A compact ECS game engine.
pub mod app;
pub mod assets;
pub mod camera;
pub mod input;
pub mod transform;
