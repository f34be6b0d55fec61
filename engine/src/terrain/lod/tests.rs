//! Selection, crack, coverage and budget tests of the CDLOD quadtree.
use super::*;

/// Rolling hills plus ridges: several octaves of sines, 0..1.
fn hills(side: u32, size: f32, height_scale: f32) -> TerrainData {
    TerrainData::from_fn(side, size, height_scale, |x, z| {
        let u = x / size * std::f32::consts::TAU;
        let v = z / size * std::f32::consts::TAU;
        let h = 0.5
            + 0.25 * (1.3 * u).sin() * (1.1 * v).cos()
            + 0.12 * (3.7 * u + 0.4).sin() * (2.9 * v + 1.0).sin()
            + 0.06 * (9.1 * u).cos() * (7.3 * v + 0.3).sin()
            + 0.03 * (23.0 * u + v).sin();
        h.clamp(0.0, 1.0)
    })
    .expect("valid field")
}

/// White noise from a small xorshift generator: the worst case for the height bounds.
fn noise(side: u32, size: f32, height_scale: f32, seed: u64) -> TerrainData {
    let mut rng = crate::rng::XorShift64::new(seed);
    let heights = (0..side * side).map(|_| rng.unit()).collect();
    TerrainData::from_heights(side, heights, size, height_scale).expect("valid field")
}

fn plane(side: u32) -> TerrainData {
    TerrainData::from_fn(side, 1000.0, 50.0, |_, _| 0.5).expect("valid field")
}

/// Viewpoints: a grid over the field and past its edges, at several heights above the ground
/// (or above the field's top where the camera is outside it).
fn viewpoints(data: &TerrainData) -> Vec<Vec3> {
    let half = data.size * 0.5;
    let mut out = Vec::new();
    for &fx in &[-1.1, -1.0, -0.73, -0.31, 0.0, 0.137, 0.5, 0.99, 1.0] {
        for &fz in &[-1.0, -0.52, 0.0, 0.21, 0.77, 1.0, 1.2] {
            let (x, z) = (fx * half, fz * half);
            let ground = data.height_at(x, z).unwrap_or(data.height_scale);
            for &above in &[2.0, 40.0, 250.0, 1200.0, 5000.0] {
                out.push(Vec3::new(x, ground + above, z));
            }
        }
    }
    out
}

fn tree(data: &TerrainData, grid: u32) -> LodTree {
    LodTree::new(
        data,
        LodSettings {
            grid,
            ..LodSettings::default()
        },
    )
    .expect("tree")
}

/// Grid vertices (grid coordinates in the node's mesh) of a patch.
fn patch_grid_range(tree: &LodTree, p: &Patch) -> ([u32; 2], [u32; 2]) {
    let g = tree.grid;
    if p.quadrant == FULL {
        return ([0, 0], [g, g]);
    }
    let h = g / 2;
    let (qx, qz) = (u32::from(p.quadrant & 1), u32::from(p.quadrant >> 1));
    ([qx * h, qz * h], [qx * h + h, qz * h + h])
}

/// The morphed vertices of `p` whose unmorphed position lies on the line `axis` = `at`
/// (sample space) between `lo` and `hi` along the other axis: (position along the line,
/// perpendicular coordinate, height).
fn edge_vertices(
    tree: &LodTree,
    data: &TerrainData,
    p: &Patch,
    axis: usize,
    at: u32,
    (lo, hi): (u32, u32),
    camera: Vec3,
) -> Vec<(f32, f32, f32)> {
    let (gmin, gmax) = patch_grid_range(tree, p);
    let step = 1u32 << p.level;
    let mut out = Vec::new();
    for gj in gmin[1]..=gmax[1] {
        for gi in gmin[0]..=gmax[0] {
            let s = [p.origin[0] + gi * step, p.origin[1] + gj * step];
            let along = s[1 - axis];
            if s[axis] != at || along < lo || along > hi {
                continue;
            }
            let m = morphed_sample(tree, data, p, Vec2::new(gi as f32, gj as f32), camera);
            let m = [m.x, m.y];
            out.push((m[1 - axis], m[axis], data.height_at_sample(Vec2::from(m))));
        }
    }
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    out
}

/// The shared edge of two rectangles, if they touch along a segment of positive length:
/// (axis of the line, its coordinate, the segment along the other axis).
fn shared_edge(
    a: ([u32; 2], [u32; 2]),
    b: ([u32; 2], [u32; 2]),
) -> Option<(usize, u32, (u32, u32))> {
    for axis in 0..2 {
        let other = 1 - axis;
        let at = if a.1[axis] == b.0[axis] {
            a.1[axis]
        } else if b.1[axis] == a.0[axis] {
            a.0[axis]
        } else {
            continue;
        };
        let lo = a.0[other].max(b.0[other]);
        let hi = a.1[other].min(b.1[other]);
        if hi > lo {
            return Some((axis, at, (lo, hi)));
        }
    }
    None
}

/// Checks that every morphed vertex of `a` on the shared edge lies on `b`'s morphed edge:
/// on the line, inside the segment, at the height of `b`'s edge interpolated there.
fn assert_on_edge(
    a: &[(f32, f32, f32)],
    b: &[(f32, f32, f32)],
    at: u32,
    what: &dyn Fn() -> String,
) {
    assert!(
        b.len() >= 2,
        "edge with fewer than two vertices: {}",
        what()
    );
    for &(t, perpendicular, h) in a {
        assert!(
            (perpendicular - at as f32).abs() < 1e-6,
            "vertex left the shared line ({perpendicular} vs {at}): {}",
            what()
        );
        let i = b.partition_point(|v| v.0 < t - 1e-6);
        let expected = match (b.get(i.wrapping_sub(1)), b.get(i)) {
            (_, Some(hi)) if (hi.0 - t).abs() <= 1e-6 => hi.2,
            (Some(lo), Some(hi)) => lo.2 + (hi.2 - lo.2) * (t - lo.0) / (hi.0 - lo.0),
            _ => panic!("vertex at {t} outside the neighbour's edge: {}", what()),
        };
        assert!(
            (h - expected).abs() <= 1e-4,
            "crack: height {h} vs neighbour's edge {expected} at {t} on line {at}: {}",
            what()
        );
    }
}

/// Every pair of adjacent patches meets without a crack and differs by at most one level.
fn check_cracks(tree: &LodTree, data: &TerrainData, camera: Vec3) -> usize {
    let mut patches = Vec::new();
    select(tree, camera, None, &mut patches);
    let mut pairs = 0;
    for (i, a) in patches.iter().enumerate() {
        for b in &patches[i + 1..] {
            let Some((axis, at, seg)) = shared_edge(tree.patch_rect(a), tree.patch_rect(b)) else {
                continue;
            };
            pairs += 1;
            assert!(
                a.level.abs_diff(b.level) <= 1,
                "neighbours {a:?} and {b:?} differ by more than one level (camera {camera})"
            );
            let ea = edge_vertices(tree, data, a, axis, at, seg, camera);
            let eb = edge_vertices(tree, data, b, axis, at, seg, camera);
            let what = || format!("{a:?} / {b:?}, camera {camera}");
            assert_on_edge(&ea, &eb, at, &what);
            assert_on_edge(&eb, &ea, at, &what);
        }
    }
    pairs
}

#[test]
fn adjacent_patches_never_crack_from_any_viewpoint() {
    for data in [
        hills(257, 1024.0, 200.0),
        noise(129, 512.0, 60.0, 7),
        plane(65),
    ] {
        let t = tree(&data, 8);
        let mut pairs = 0;
        for camera in viewpoints(&data) {
            pairs += check_cracks(&t, &data, camera);
        }
        assert!(
            pairs > 1000,
            "the viewpoints exercised only {pairs} shared edges"
        );
    }
}

#[test]
fn adjacent_patches_never_crack_with_the_default_settings_on_a_large_field() {
    let data = hills(1025, 4096.0, 400.0);
    let t = LodTree::new(&data, LodSettings::default()).expect("tree");
    let half = 2048.0;
    for camera in [
        Vec3::new(0.0, data.height_at(0.0, 0.0).unwrap_or(0.0) + 2.0, 0.0),
        Vec3::new(-half, 300.0, -half),
        Vec3::new(half * 0.4, 900.0, -half * 0.9),
    ] {
        let pairs = check_cracks(&t, &data, camera);
        assert!(pairs > 10, "only {pairs} shared edges from {camera}");
    }
}

/// Counts how often each leaf cell is covered.
fn coverage(tree: &LodTree, patches: &[Patch]) -> Vec<u32> {
    let g = tree.grid;
    let n = tree.nodes_per_side(0) as usize;
    let mut cells = vec![0u32; n * n];
    for p in patches {
        let (min, max) = tree.patch_rect(p);
        for b in min[1] / g..max[1] / g {
            for a in min[0] / g..max[0] / g {
                cells[b as usize * n + a as usize] += 1;
            }
        }
    }
    cells
}

#[test]
fn selection_covers_the_field_exactly_once_without_culling() {
    let data = hills(513, 2048.0, 300.0);
    let t = tree(&data, 16);
    let mut patches = Vec::new();
    for camera in viewpoints(&data) {
        select(&t, camera, None, &mut patches);
        let cells = coverage(&t, &patches);
        assert!(
            cells.iter().all(|&c| c == 1),
            "camera {camera}: cells covered {} times (holes or overlaps)",
            cells.iter().copied().filter(|&c| c != 1).max().unwrap_or(0)
        );
    }
}

#[test]
fn near_patches_are_finest_and_far_ones_coarse() {
    let data = hills(1025, 4096.0, 400.0);
    let t = LodTree::new(&data, LodSettings::default()).expect("tree");
    let camera = Vec3::new(
        -1900.0,
        data.height_at(-1900.0, -1900.0).unwrap_or(0.0) + 5.0,
        -1900.0,
    );
    let mut patches = Vec::new();
    select(&t, camera, None, &mut patches);
    let sample = t.side as f32 / 4096.0;
    let under = ((camera.x + 2048.0) * sample) as u32;
    let at_camera = patches
        .iter()
        .find(|p| {
            let (min, max) = t.patch_rect(p);
            (min[0]..max[0]).contains(&under) && (min[1]..max[1]).contains(&under)
        })
        .expect("a patch under the camera");
    assert_eq!(at_camera.level, 0, "the patch under the camera is a leaf");
    let far = patches
        .iter()
        .find(|p| {
            let (_, max) = t.patch_rect(p);
            max == [t.side - 1, t.side - 1]
        })
        .expect("a patch at the far corner");
    assert!(
        far.level + 2 >= t.levels - 1,
        "the far corner is drawn coarse (level {} of {})",
        far.level,
        t.levels
    );
    // Levels never decrease with distance by more than the one-level rule allows: the mean
    // distance of each level's patches grows with the level.
    let mut mean = vec![(0.0f32, 0u32); t.levels as usize];
    for p in &patches {
        let (lo, hi) = t.patch_rect(p);
        let c = Vec2::new((lo[0] + hi[0]) as f32, (lo[1] + hi[1]) as f32) * 0.5 * t.spacing
            - Vec2::splat(2048.0);
        let d = c.distance(Vec2::new(camera.x, camera.z));
        mean[p.level as usize].0 += d;
        mean[p.level as usize].1 += 1;
    }
    let means: Vec<f32> = mean
        .iter()
        .filter(|m| m.1 > 0)
        .map(|m| m.0 / m.1 as f32)
        .collect();
    assert!(
        means.windows(2).all(|w| w[0] < w[1]),
        "mean distance per level must grow: {means:?}"
    );
}

#[test]
fn frustum_culling_drops_patches_behind_the_camera() {
    let data = hills(513, 2048.0, 300.0);
    let t = tree(&data, 16);
    let eye = Vec3::new(0.0, 400.0, 0.0);
    let view = glam::camera::lh::view::look_to_mat4(eye, Vec3::new(0.0, -0.3, 1.0), Vec3::Y);
    let proj = glam::camera::lh::proj::directx::perspective(1.0, 1.5, 0.1, 10000.0);
    let planes = frustum_planes(proj * view);
    let (mut all, mut culled) = (Vec::new(), Vec::new());
    select(&t, eye, None, &mut all);
    select(&t, eye, Some(&planes), &mut culled);
    assert!(
        culled.len() < all.len(),
        "{} vs {}",
        culled.len(),
        all.len()
    );
    assert!(!culled.is_empty());
    for p in &culled {
        let (_, max) = t.patch_rect(p);
        let far_z = max[1] as f32 * t.spacing - 1024.0;
        assert!(
            far_z > -50.0,
            "a patch wholly behind the camera survived: {p:?}"
        );
    }
    // Moving the terrain moves the planes: a terrain shifted far to the side is culled.
    let shifted = planes_to_local(&planes, Vec3::new(100_000.0, 0.0, 0.0));
    select(
        &t,
        eye - Vec3::new(100_000.0, 0.0, 0.0),
        Some(&shifted),
        &mut culled,
    );
    assert!(culled.is_empty(), "a terrain off screen draws nothing");
}

#[test]
fn triangle_budget_holds_from_every_viewpoint_on_1025_and_4097_fields() {
    for side in [1025, 4097] {
        let data = hills(side, 4096.0, 400.0);
        let t = LodTree::new(&data, LodSettings::default()).expect("tree");
        let mut patches = Vec::new();
        let mut worst = (0, Vec3::ZERO);
        for camera in viewpoints(&data) {
            select(&t, camera, None, &mut patches);
            let n = triangles(&t, &patches);
            if n > worst.0 {
                worst = (n, camera);
            }
        }
        assert!(
            worst.0 <= 300_000,
            "{side}²: {} triangles from {} (levels {}, range0 {})",
            worst.0,
            worst.1,
            t.levels,
            t.ranges[0]
        );
        assert!(
            worst.0 > 10_000,
            "{side}²: suspiciously few triangles {}",
            worst.0
        );
    }
}

#[test]
fn the_morph_slides_odd_vertices_onto_the_coarser_grid() {
    assert_eq!(morph_vertex(Vec2::new(4.0, 6.0), 1.0), Vec2::new(4.0, 6.0));
    assert_eq!(morph_vertex(Vec2::new(5.0, 6.0), 1.0), Vec2::new(4.0, 6.0));
    assert_eq!(morph_vertex(Vec2::new(5.0, 7.0), 0.5), Vec2::new(4.5, 6.5));
    assert_eq!(morph_vertex(Vec2::new(5.0, 7.0), 0.0), Vec2::new(5.0, 7.0));
    let m = Morph {
        start: 10.0,
        scale: 0.5,
    };
    assert_eq!(morph_factor(m, 5.0), 0.0);
    assert_eq!(morph_factor(m, 11.0), 0.5);
    assert_eq!(morph_factor(m, 50.0), 1.0);
}

#[test]
fn bad_settings_are_errors() {
    let data = plane(65);
    for grid in [0, 2, 3, 12, 512] {
        let s = LodSettings {
            grid,
            ..LodSettings::default()
        };
        assert!(LodTree::new(&data, s).is_err(), "grid {grid}");
    }
    let s = LodSettings {
        morph_fraction: 0.9,
        ..LodSettings::default()
    };
    assert!(LodTree::new(&data, s).is_err());
}
