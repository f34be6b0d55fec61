//! OBJ import against `.t3d` load against a plain read of the `.t3d` bytes (the floor), on a
//! generated ~60 MB OBJ, and the path users take: `load_obj_cached` with an up-to-date cache.
//! Targets: t3d load >= 100x faster than the import and within 2x of the floor; the cached load
//! within 2.5x of the floor.
//!
//! `cargo bench -p engine-bench --bench assets`

use std::fmt::Write as _;
use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use criterion::Criterion;
use engine::assets::{ImportOptions, import_obj, load_obj_cached, read_t3d, source_hash};

/// A temporary folder removed on drop (the bench crate has no tempfile dependency).
struct Fixture {
    dir: PathBuf,
    obj: PathBuf,
    t3d: PathBuf,
}

impl Drop for Fixture {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// A wavy N x N grid with positions, UVs, normals and quads: about 144 bytes of OBJ per vertex.
fn generate_obj(n: usize) -> String {
    let mut s = String::with_capacity(n * n * 150);
    s.push_str("# generated benchmark terrain\no terrain\n");
    for y in 0..n {
        for x in 0..n {
            let (fx, fy) = (x as f32 * 0.25, y as f32 * 0.25);
            let h = (fx * 0.7).sin() * (fy * 0.3).cos() * 2.0;
            writeln!(s, "v {fx:.6} {h:.6} {fy:.6}").ok();
        }
    }
    for y in 0..n {
        for x in 0..n {
            writeln!(
                s,
                "vt {:.6} {:.6}",
                x as f32 / n as f32,
                y as f32 / n as f32
            )
            .ok();
        }
    }
    for y in 0..n {
        for x in 0..n {
            let (fx, fy) = (x as f32 * 0.25, y as f32 * 0.25);
            let nx = -(fx * 0.7).cos() * 0.7 * (fy * 0.3).cos() * 2.0;
            let nz = (fx * 0.7).sin() * (fy * 0.3).sin() * 0.6;
            let len = (nx * nx + 1.0 + nz * nz).sqrt();
            writeln!(s, "vn {:.6} {:.6} {:.6}", nx / len, 1.0 / len, nz / len).ok();
        }
    }
    for y in 0..n - 1 {
        for x in 0..n - 1 {
            let i = y * n + x + 1;
            let (a, b, c, d) = (i, i + 1, i + n + 1, i + n);
            writeln!(s, "f {a}/{a}/{a} {b}/{b}/{b} {c}/{c}/{c} {d}/{d}/{d}").ok();
        }
    }
    s
}

impl Fixture {
    fn new() -> Self {
        let dir = std::env::temp_dir().join(format!("engine-bench-assets-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        let obj = dir.join("terrain.obj");
        let t3d = dir.join("terrain.t3d");
        let text = generate_obj(600);
        std::fs::write(&obj, &text).expect("write obj");
        // An OBJ as users have it: last modified a while ago (a just-written file gets no
        // stamp, see `SourceStamp::SETTLE_TIME`).
        let an_hour_ago = std::time::SystemTime::now() - Duration::from_secs(3600);
        std::fs::File::options()
            .write(true)
            .open(&obj)
            .and_then(|f| f.set_modified(an_hour_ago))
            .expect("set the OBJ's modification time");
        // The cache is written by the cache itself, as on a user's first load.
        let first = load_obj_cached(&obj, &ImportOptions::default()).expect("first load");
        assert!(!first.report.from_cache, "the first load imports");
        assert_eq!(t3d, engine::assets::cache_path_for(&obj));
        Fixture { dir, obj, t3d }
    }
}

fn size_mb(p: &Path) -> f64 {
    std::fs::metadata(p).map_or(0.0, |m| m.len() as f64 / 1e6)
}

fn median(mut f: impl FnMut(), runs: usize) -> Duration {
    let mut times: Vec<Duration> = (0..runs)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed()
        })
        .collect();
    times.sort();
    times[runs / 2]
}

fn main() {
    let fx = Fixture::new();
    println!(
        "fixture: {:.1} MB OBJ, {:.1} MB t3d",
        size_mb(&fx.obj),
        size_mb(&fx.t3d)
    );
    let mut c = Criterion::default().configure_from_args();
    let cached_load = || {
        let m = load_obj_cached(&fx.obj, &ImportOptions::default()).expect("cached load");
        assert!(m.report.from_cache, "the cache is up to date");
        black_box(m)
    };
    let obj_bytes = std::fs::read(&fx.obj).expect("read obj");
    let mut g = c.benchmark_group("assets_60mb");
    g.sample_size(10);
    g.measurement_time(Duration::from_secs(15));
    g.bench_function("obj_import", |b| {
        b.iter(|| black_box(import_obj(&fx.obj, &ImportOptions::default()).expect("import")))
    });
    g.bench_function("t3d_load", |b| {
        b.iter(|| black_box(read_t3d(&fx.t3d).expect("t3d")))
    });
    g.bench_function("load_obj_cached", |b| b.iter(cached_load));
    g.bench_function("source_hash_obj", |b| {
        b.iter(|| black_box(source_hash(black_box(&obj_bytes))))
    });
    g.bench_function("fs_read_floor", |b| {
        b.iter(|| black_box(std::fs::read(&fx.t3d).expect("read")))
    });
    g.finish();
    c.final_summary();

    // Medians of our own, so the ratios are printed in the same run.
    let obj = median(
        || {
            black_box(import_obj(&fx.obj, &ImportOptions::default()).expect("import"));
        },
        5,
    );
    let t3d = median(
        || {
            black_box(read_t3d(&fx.t3d).expect("t3d"));
        },
        31,
    );
    let cached = median(
        || {
            cached_load();
        },
        31,
    );
    let hash = median(
        || {
            black_box(source_hash(black_box(&obj_bytes)));
        },
        31,
    );
    let floor = median(
        || {
            black_box(std::fs::read(&fx.t3d).expect("read"));
        },
        31,
    );
    let speedup = obj.as_secs_f64() / t3d.as_secs_f64();
    let over_floor = t3d.as_secs_f64() / floor.as_secs_f64();
    let cached_over_floor = cached.as_secs_f64() / floor.as_secs_f64();
    println!("median obj_import       {obj:?}");
    println!("median t3d_load         {t3d:?}");
    println!("median load_obj_cached  {cached:?}");
    println!("median source_hash_obj  {hash:?}");
    println!("median fs_read          {floor:?}");
    println!(
        "t3d load is {speedup:.0}x faster than OBJ import (target >= 100x: {})",
        if speedup >= 100.0 { "met" } else { "MISSED" }
    );
    println!(
        "t3d load is {over_floor:.2}x the plain read (target <= 2x: {})",
        if over_floor <= 2.0 { "met" } else { "MISSED" }
    );
    println!(
        "load_obj_cached (fresh cache) is {cached_over_floor:.2}x the plain read of its t3d \
         (target <= 2.5x: {})",
        if cached_over_floor <= 2.5 {
            "met"
        } else {
            "MISSED"
        }
    );
}
