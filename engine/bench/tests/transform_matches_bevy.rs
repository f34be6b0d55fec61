//! The transform benchmark's correctness check, run by `cargo test` so it cannot rot: on every
//! benchmarked shape and frame loop, the engine's world matrices equal bevy_transform's after
//! each of a few frames of mutations.
#[path = "../benches/transform/harness.rs"]
mod harness;

use harness::{Frames, Shape};

fn check(name: &str, shape: &Shape) {
    for frames in Frames::ALL {
        let worst = harness::compare(shape, frames, 3);
        assert!(
            worst.is_some_and(|w| w < 1e-3),
            "{name}/{}: engine and bevy_transform disagree ({worst:?})",
            frames.name()
        );
    }
}

#[test]
fn wide_all_roots_moved() {
    check("wide", &harness::roots_with_children(1000, 100, 1000));
}

#[test]
fn wide_interleaved_all_roots_moved() {
    check(
        "wide interleaved",
        &harness::roots_with_children_interleaved(1000, 100, 1000),
    );
}

#[test]
fn wide_few_roots_moved_and_static() {
    check(
        "10 roots moved",
        &harness::roots_with_children(1000, 100, 10),
    );
    check("static", &harness::roots_with_children(1000, 100, 0));
}

#[test]
fn chain_flat_and_narrow_top() {
    check("chain", &harness::chain(10_000));
    check("flat", &harness::flat(100_000));
    check("narrow top", &harness::narrow_top(10, 10_000));
}

/// The comparison itself can fail: a world with one matrix off is caught.
#[test]
fn a_difference_is_detected() {
    let a = vec![[0.0f32; 16]; 3];
    let mut b = a.clone();
    b[2][5] = 0.5;
    assert_eq!(harness::worst_difference(&a, &b), Some(0.5));
    b[1][0] = f32::NAN;
    assert_eq!(harness::worst_difference(&a, &b), None);
    assert_eq!(harness::worst_difference(&a, &a[..2]), None);
}
