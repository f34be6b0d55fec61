//! Heightfield terrain: generation (diamond-square), the terrain file format, level of detail
//! and the height query.
pub mod generate;
