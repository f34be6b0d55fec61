//! Terrain generation on the CPU (`engine::terrain::generate`), release build:
//! - `diamond_square_1025`: a 1025² heightfield (exponent 10, two smoothing passes), the size the
//!   asset tool writes;
//! - `diamond_square_4097`: 4097² (exponent 12), sixteen times the samples;
//! - `normal_map_1024` and `color_map_1024`: the 1024² maps of the 1025² field.
//!
//! Targets: 1025² well under a second; 4097² a few seconds at most.
//!
//! `cargo bench -p engine-bench --bench terrain_generate`

use std::hint::black_box;
use std::time::Duration;

use criterion::Criterion;
use engine::terrain::generate::{HeightfieldSettings, color_map, diamond_square, normal_map};

fn settings(exponent: u32) -> HeightfieldSettings {
    HeightfieldSettings {
        exponent,
        ..HeightfieldSettings::default()
    }
}

fn main() {
    let mut c = Criterion::default()
        .sample_size(10)
        .measurement_time(Duration::from_secs(5))
        .configure_from_args();
    c.bench_function("diamond_square_1025", |b| {
        b.iter(|| diamond_square(black_box(&settings(10))))
    });
    c.bench_function("diamond_square_4097", |b| {
        b.iter(|| diamond_square(black_box(&settings(12))))
    });
    let Ok(field) = diamond_square(&settings(10)) else {
        panic!("the default settings are valid");
    };
    c.bench_function("normal_map_1024", |b| {
        b.iter(|| normal_map(black_box(&field), 4096.0, 400.0, 1024))
    });
    let normals = normal_map(&field, 4096.0, 400.0, 1024);
    c.bench_function("color_map_1024", |b| {
        b.iter(|| color_map(black_box(&field), &normals, 1024, 1))
    });
    c.final_summary();
}
