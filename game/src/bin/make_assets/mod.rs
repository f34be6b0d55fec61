//! The asset generator behind `make-assets`: meshes built from code, textures painted from code,
//! OBJ/MTL/PNG writers and a software preview renderer. Everything is deterministic: the only
//! randomness is a seeded xorshift generator and hash-based value noise.

pub mod cockpit;
pub mod export;
pub mod mesh;
pub mod noise;
pub mod paint;
pub mod preview;
pub mod shapes;
pub mod world;
