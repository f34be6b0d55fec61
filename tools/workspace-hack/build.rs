//! Empty: a build script is what makes Cargo resolve this crate's `[build-dependencies]`, which
//! set the features of crates that build scripts and proc-macros use.
fn main() {
    // Without it Cargo reruns the script whenever any file of the crate is newer, and records
    // which by absolute path: a copy of the tree (`.ci/doc-commands` runs in one) would run it
    // again and rebuild every workspace crate above it.
    println!("cargo::rerun-if-changed=build.rs");
}
