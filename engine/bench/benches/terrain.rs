//! CDLOD patch selection (`engine::terrain::lod::select`, frustum culling on) for a camera
//! flying a path over a 1025² and a 4097² field, against a floor in the same run: a plain loop
//! over every leaf node testing its distance (`lod::leaves_in_range`, no tree, no culling).
//! The fields: the committed 1025² terrain, and a 4097² diamond-square field generated here
//! with the same settings (not committed), both 4096 units wide and 600 high.
//! Prints the triangles selected along the path (median and worst). Target: one selection
//! <= 0.2 ms.
//!
//! `cargo bench -p engine-bench --bench terrain`

use std::hint::black_box;
use std::time::Duration;

use criterion::Criterion;
use engine::terrain::TerrainData;
use engine::terrain::generate::{HeightfieldSettings, diamond_square};
use engine::terrain::lod::{self, LodSettings, LodTree, Patch};
use engine_bench::median;
use glam::{Mat4, Vec3, Vec4};

/// The committed 1025² terrain (`assets/terrain/terrain.ron`, loaded as a scene loads it), or
/// for a larger side a diamond-square field made here with the asset tool's settings (seed 7,
/// roughness 0.45, 4 smoothing passes, heights squared; 4096 units wide, 600 high).
fn field(side: u32) -> TerrainData {
    if side == 1025 {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../assets/terrain/terrain.ron"
        );
        return TerrainData::load(std::path::Path::new(path)).expect("assets/terrain");
    }
    let exponent = (side - 1).trailing_zeros();
    let field = diamond_square(&HeightfieldSettings {
        exponent,
        seed: 7,
        roughness: 0.45,
        smoothing: 4,
    })
    .expect("generated field");
    let heights = field.heights.iter().map(|h| h * h).collect();
    TerrainData::from_heights(side, heights, 4096.0, 600.0).expect("field")
}

/// 64 viewpoints along a loop over the field, low (20 above the ground) to high (1500),
/// looking ahead and down.
fn path(data: &TerrainData) -> Vec<(Vec3, [Vec4; 6])> {
    (0..64)
        .map(|i| {
            let t = i as f32 / 64.0 * std::f32::consts::TAU;
            let (x, z) = (1500.0 * t.cos(), 1500.0 * (2.0 * t).sin() * 0.8);
            let ground = data.height_at(x, z).unwrap_or(0.0);
            let eye = Vec3::new(x, ground + 20.0 + 1480.0 * (0.5 - 0.5 * (3.0 * t).cos()), z);
            let forward = Vec3::new(-t.sin(), -0.25, 1.6 * (2.0 * t).cos()).normalize();
            let view = glam::camera::lh::view::look_to_mat4(eye, forward, Vec3::Y);
            let proj: Mat4 =
                glam::camera::lh::proj::directx::perspective(1.0, 16.0 / 9.0, 0.5, 20_000.0);
            (eye, lod::frustum_planes(proj * view))
        })
        .collect()
}

fn main() {
    let mut c = Criterion::default().configure_from_args();
    let mut report = Vec::new();
    for side in [1025u32, 4097] {
        let data = field(side);
        let tree = LodTree::new(&data, LodSettings::default()).expect("tree");
        let views = path(&data);
        let mut patches: Vec<Patch> = Vec::new();
        let mut tris: Vec<u64> = views
            .iter()
            .map(|(eye, planes)| {
                lod::select(&tree, *eye, Some(planes), &mut patches);
                lod::triangles(&tree, &patches)
            })
            .collect();
        let worst_unculled = views
            .iter()
            .map(|(eye, _)| {
                lod::select(&tree, *eye, None, &mut patches);
                lod::triangles(&tree, &patches)
            })
            .max()
            .unwrap_or(0);
        tris.sort_unstable();
        let mut g = c.benchmark_group(format!("terrain_{side}"));
        g.sample_size(20);
        g.measurement_time(Duration::from_secs(3));
        g.bench_function("select_path_64", |b| {
            b.iter(|| {
                for (eye, planes) in &views {
                    lod::select(&tree, black_box(*eye), Some(planes), &mut patches);
                    black_box(patches.len());
                }
            })
        });
        g.bench_function("floor_all_leaves_64", |b| {
            b.iter(|| {
                for (eye, _) in &views {
                    black_box(lod::leaves_in_range(&tree, black_box(*eye)));
                }
            })
        });
        g.finish();
        let select = median(
            || {
                for (eye, planes) in &views {
                    lod::select(&tree, black_box(*eye), Some(planes), &mut patches);
                    black_box(patches.len());
                }
            },
            51,
        ) / views.len() as u32;
        let floor = median(
            || {
                for (eye, _) in &views {
                    black_box(lod::leaves_in_range(&tree, black_box(*eye)));
                }
            },
            51,
        ) / views.len() as u32;
        report.push(format!(
            "{side}²: {} levels, range0 {:.0}; selection {:.1} µs median per viewpoint, floor \
             (all {} leaves) {:.1} µs ({:.1}x); triangles culled median {} worst {}, unculled \
             worst {}",
            tree.levels,
            tree.ranges[0],
            select.as_secs_f64() * 1e6,
            tree.nodes_per_side(0).pow(2),
            floor.as_secs_f64() * 1e6,
            floor.as_secs_f64() / select.as_secs_f64().max(1e-12),
            tris[tris.len() / 2],
            tris[tris.len() - 1],
            worst_unculled
        ));
    }
    for line in report {
        println!("{line}");
    }
}
