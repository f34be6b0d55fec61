//! Uploading a scene's worth of textures, then a terrain, all read from files as a scene reads
//! them, in one frame each costs about their GPU bytes in resident memory, not twice that: the
//! CPU copies are released (a file can give them back), and the staging buffers of the uploads
//! do not stay resident between the textures in the driver's memory blocks (on lavapipe, GPU
//! memory is process memory, so both show in `VmRSS`; on a real GPU the growth is smaller
//! still). Its own test binary, so no other test allocates in the same process while it
//! measures. Linux only (reads `/proc/self/statm`).
//!
//! Without an adapter it prints one skip line and passes, unless `ENGINE_REQUIRE_GPU=1`.
use anyhow::{Context as _, Result};
use engine::assets::{Assets, ColorSpace, MeshData, TextureData, TextureRole};
use engine::render::{GpuAssetStats, Material, Mesh};
use engine::terrain::{Terrain, TerrainData};
use engine::transform::Transform;
use engine_tests::{camera_at, gpu, memory_test_setup, quad, resident_bytes};
use glam::Vec3;

/// A `side`×`side` texture whose texels differ from texture to texture (nothing a driver could
/// share or leave untouched), with its mip chain.
fn noise_texture(side: u32, seed: u32) -> Result<TextureData> {
    let mut state = seed.wrapping_mul(0x9E37_79B9) | 1;
    let mut data = Vec::with_capacity((side * side * 4) as usize);
    for _ in 0..side * side {
        state ^= state << 13;
        state ^= state >> 17;
        state ^= state << 5;
        data.extend_from_slice(&state.to_le_bytes());
    }
    TextureData::from_rgba8(side, side, data, ColorSpace::Srgb).context("noise texture")
}

#[test]
fn uploading_textures_costs_about_their_gpu_bytes_in_resident_memory() -> Result<()> {
    let _serial = super::serial();
    let Some(ctx) = gpu("upload_memory") else {
        return Ok(());
    };
    if resident_bytes().is_none() {
        println!("SKIP upload_memory: no /proc/self/statm on this system");
        return Ok(());
    }
    let (w, h) = (64, 48);
    let (mut renderer, mut target, mut app) = memory_test_setup(&ctx, w, h)?;
    let mesh = app
        .world_mut()
        .resource_mut::<Assets<MeshData>>()
        .add(quad());
    camera_at(&mut app, Vec3::ZERO, Vec3::Z);
    // Warm up on an untextured quad: pipelines, targets and the driver's first blocks exist.
    app.world_mut()
        .spawn((Mesh::new(mesh), Transform::from_xyz(0.0, 0.0, 8.0)));
    for _ in 0..3 {
        app.update();
        target.render_and_wait(&mut renderer, app.world_mut())?;
    }
    let before_gpu = renderer.gpu_assets().texture_bytes;

    // Twelve textures of 1024×1024 (5.6 MB each with mips), all drawn, so all are uploaded in
    // the same frame, as a scene's are. Written as PNG files before the measurement starts.
    let count = 12;
    let dir = tempfile::tempdir()?;
    let files: Vec<_> = (0..count)
        .map(|i| -> Result<std::path::PathBuf> {
            let path = dir.path().join(format!("noise-{i}.png"));
            let texture = noise_texture(1024, i + 1)?;
            let mip = texture.mips.first().context("mip 0")?;
            image::RgbaImage::from_raw(mip.width, mip.height, mip.data.clone())
                .context("noise image")?
                .save(&path)?;
            Ok(path)
        })
        .collect::<Result<_>>()?;
    let start = resident_bytes().context("/proc/self/statm")?;
    for (i, file) in files.iter().enumerate() {
        let (handle, error) = app
            .world_mut()
            .resource_mut::<Assets<TextureData>>()
            .load_texture(file, TextureRole::Diffuse, 4096);
        anyhow::ensure!(error.is_none(), "{error:?}");
        let x = (i % 4) as f32 - 1.5;
        let y = (i / 4) as f32 - 1.0;
        app.world_mut().spawn((
            Mesh::new(mesh),
            Material {
                diffuse: Some(handle),
                ..Material::default()
            },
            Transform::from_xyz(x * 2.2, y * 2.2, 10.0),
        ));
    }
    // The upload frame, then two more (the renderer gives freed heap back a frame later).
    for _ in 0..3 {
        app.update();
        target.render_and_wait(&mut renderer, app.world_mut())?;
    }
    let end = resident_bytes().context("/proc/self/statm")?;
    let stats = *app.world().resource::<GpuAssetStats>();
    assert_eq!(
        stats.textures, count,
        "every texture is on the GPU: {stats:?}"
    );
    let textures = app.world().resource::<Assets<TextureData>>();
    assert!(
        textures.iter().all(|(_, t)| t.is_released()),
        "every CPU copy is released after upload"
    );
    let gpu_bytes = stats.texture_bytes - before_gpu;
    let growth = end.saturating_sub(start);
    let ratio = growth as f64 / gpu_bytes as f64;
    println!(
        "resident memory {:.1} MB -> {:.1} MB, growth {:.1} MB for {:.1} MB of GPU textures \
         ({ratio:.2}x)",
        start as f64 / 1e6,
        end as f64 / 1e6,
        growth as f64 / 1e6,
        gpu_bytes as f64 / 1e6
    );
    assert!(
        ratio <= 1.5,
        "resident memory grew by {:.1} MB for {:.1} MB of textures ({ratio:.2}x, at most 1.5x)",
        growth as f64 / 1e6,
        gpu_bytes as f64 / 1e6
    );

    // The project's terrain file: 1025² heights and two 1024² maps (15 MB on the GPU),
    // uploaded in one frame, costs about its GPU bytes too. A small terrain (made in code) is
    // drawn first, so the terrain pipeline exists before the measurement starts.
    let field = |side: u32| {
        TerrainData::from_fn(side, 4096.0, 600.0, |x, z| {
            (0.5 + 0.25 * (x * 0.01).sin() * (z * 0.013).cos()).clamp(0.0, 1.0)
        })
    };
    app.world_mut().init_resource::<Assets<TerrainData>>();
    let handle = app
        .world_mut()
        .resource_mut::<Assets<TerrainData>>()
        .add(field(65).context("65² field")?);
    app.world_mut().spawn((
        Terrain::new(handle),
        Transform::from_translation(Vec3::new(0.0, -100.0, 0.0)),
    ));
    for _ in 0..3 {
        app.update();
        target.render_and_wait(&mut renderer, app.world_mut())?;
    }
    // Measured from before the terrain is made: its CPU heights stay (the height query reads
    // them), its maps' CPU texels are released after upload.
    let start = resident_bytes().context("/proc/self/statm")?;
    let file =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/terrain/terrain.ron");
    let terrain = TerrainData::load(&file)?;
    let side = u64::from(terrain.side);
    app.world_mut()
        .resource_mut::<Assets<TerrainData>>()
        .replace(handle, terrain);
    for _ in 0..3 {
        app.update();
        target.render_and_wait(&mut renderer, app.world_mut())?;
    }
    let end = resident_bytes().context("/proc/self/statm")?;
    let terrain_bytes = renderer.gpu_assets().terrain_bytes;
    // The heights stay on the CPU for the height query: side² f32.
    let heights = side * side * 4;
    let growth = end.saturating_sub(start);
    let ratio = growth.saturating_sub(heights) as f64 / terrain_bytes as f64;
    println!(
        "terrain: resident memory grew by {:.1} MB for {:.1} MB on the GPU and {:.1} MB of CPU \
         heights ({ratio:.2}x the GPU bytes past the heights)",
        growth as f64 / 1e6,
        terrain_bytes as f64 / 1e6,
        heights as f64 / 1e6
    );
    assert!(
        terrain_bytes > 15_000_000,
        "the terrain is on the GPU: {terrain_bytes} bytes"
    );
    // Staged in one go, the maps' staging memory stays resident beside them: about 2x.
    assert!(
        ratio <= 1.5,
        "resident memory grew by {:.1} MB for a terrain of {:.1} MB and its heights \
         ({ratio:.2}x, at most 1.5x)",
        growth as f64 / 1e6,
        terrain_bytes as f64 / 1e6
    );
    assert_eq!(ctx.uncaptured_error_count(), 0, "no validation errors");
    Ok(())
}
