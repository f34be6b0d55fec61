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
            worst.as_ref().is_ok_and(|&w| w < 1e-3),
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

/// The count of written matrices follows the hierarchy: a moved root's subtree, nothing else.
#[test]
fn recomputed_counts_moved_subtrees() {
    assert_eq!(harness::roots_with_children(10, 5, 10).recomputed(), 60);
    assert_eq!(harness::roots_with_children(10, 5, 2).recomputed(), 12);
    assert_eq!(harness::roots_with_children(10, 5, 0).recomputed(), 0);
    assert_eq!(harness::narrow_top(3, 4).recomputed(), 16);
    assert_eq!(harness::chain(7).recomputed(), 7);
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
