//! Seeded heightfield generation.
