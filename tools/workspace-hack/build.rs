//! Empty: a build script is what makes Cargo resolve this crate's `[build-dependencies]`, which
//! set the features of crates that build scripts and proc-macros use.
fn main() {}
