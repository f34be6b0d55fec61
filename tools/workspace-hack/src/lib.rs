//! Build-feature unification for the workspace; see this crate's `Cargo.toml`. It has no code:
//! its dependencies, with their features, are the whole point.
