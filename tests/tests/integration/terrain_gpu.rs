//! GPU tests of the terrain: the shader's height function equals `TerrainData::height_at_sample`
//! within 1e-4, the terrain drawn near and far has no cracks (no background pixel inside its
//! silhouette) and matches its golden images.
//! (That memory stays flat while the camera moves is in the memory tests.)
//!
//! Without an adapter each test prints one skip line and passes, unless `ENGINE_REQUIRE_GPU=1`.
//! `UPDATE_GOLDEN=1` rewrites `tests/golden/terrain_*.png`; a missing one fails.
use crate::golden::{check_golden, golden_dir};
use anyhow::{Context as _, Result, bail, ensure};
use engine::render::passes::terrain::{TERRAIN_WGSL, TerrainUniform};
use engine::render::{ClearColor, DirectionalLight, FrameStats, Renderer, capture_app_frame};
use engine_tests::terrain::{add_terrain, camera, coloured_hills, hills};
use engine_tests::{app, gpu};
use glam::{Vec2, Vec3, Vec4};
use image::RgbaImage;
use wgpu::util::DeviceExt;

const W: u32 = 256;
const H: u32 = 160;

#[test]
fn the_shader_height_equals_the_cpu_height_query() -> Result<()> {
    let Some(ctx) = gpu("the_shader_height_equals_the_cpu_height_query") else {
        return Ok(());
    };
    let data = {
        let mut t = hills(257, 1000.0, 400.0);
        // Add white noise so no two neighbouring samples agree.
        let mut s = 0x9e37_79b9_u32;
        for h in &mut t.heights {
            s ^= s << 13;
            s ^= s >> 17;
            s ^= s << 5;
            *h = (*h * 0.8 + (s >> 8) as f32 / (1u32 << 24) as f32 * 0.2).clamp(0.0, 1.0);
        }
        t
    };
    let last = (data.side - 1) as f32;
    let mut points = Vec::new();
    let mut s = 12345u32;
    let mut rand = || {
        s = s.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
        (s >> 8) as f32 / (1u32 << 24) as f32
    };
    for _ in 0..20_000 {
        points.push(Vec2::new(
            rand() * (last + 4.0) - 2.0,
            rand() * (last + 4.0) - 2.0,
        ));
    }
    // Exact samples, borders and corners.
    for i in 0..=data.side {
        points.push(Vec2::new(i as f32, 0.0));
        points.push(Vec2::new(last, i as f32 - 0.5));
        points.push(Vec2::new(i as f32 + 0.25, last));
    }
    let device = &ctx.device;
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("terrain shader (height query test)"),
        source: wgpu::ShaderSource::Wgsl(TERRAIN_WGSL.into()),
    });
    let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some("terrain height query pipeline"),
        layout: None,
        module: &module,
        entry_point: Some("cs_height_query"),
        compilation_options: Default::default(),
        cache: None,
    });
    let extent = wgpu::Extent3d {
        width: data.side,
        height: data.side,
        depth_or_array_layers: 1,
    };
    let heights = device.create_texture_with_data(
        &ctx.queue,
        &wgpu::TextureDescriptor {
            label: Some("height query test heights"),
            size: extent,
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::R32Float,
            usage: wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        },
        wgpu::util::TextureDataOrder::LayerMajor,
        bytemuck::cast_slice(&data.heights),
    );
    let uniform = TerrainUniform {
        translation: [0.0, 0.0, 0.0, data.spacing()],
        field: [data.size, data.height_scale, last, 0.0],
        camera_local: [0.0; 4],
        material: [0.0; 4],
    };
    let uniform = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("height query test uniform"),
        contents: bytemuck::bytes_of(&uniform),
        usage: wgpu::BufferUsages::UNIFORM,
    });
    let input = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("height query test points"),
        contents: bytemuck::cast_slice(&points.iter().map(|p| p.to_array()).collect::<Vec<_>>()),
        usage: wgpu::BufferUsages::STORAGE,
    });
    let size = (points.len() * 4) as u64;
    let output = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("height query test heights out"),
        size,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let readback = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("height query test readback"),
        size,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let view = heights.create_view(&wgpu::TextureViewDescriptor {
        label: Some("height query test heights view"),
        ..Default::default()
    });
    let group1 = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("height query test group 1"),
        layout: &pipeline.get_bind_group_layout(1),
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: uniform.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: wgpu::BindingResource::TextureView(&view),
            },
        ],
    });
    let group2 = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("height query test group 2"),
        layout: &pipeline.get_bind_group_layout(2),
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: input.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: output.as_entire_binding(),
            },
        ],
    });
    let group0 = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("height query test group 0 (empty)"),
        layout: &pipeline.get_bind_group_layout(0),
        entries: &[],
    });
    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
        label: Some("height query test encoder"),
    });
    {
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("height query test pass"),
            timestamp_writes: None,
        });
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &group0, &[]);
        pass.set_bind_group(1, &group1, &[]);
        pass.set_bind_group(2, &group2, &[]);
        pass.dispatch_workgroups((points.len() as u32).div_ceil(64), 1, 1);
    }
    encoder.copy_buffer_to_buffer(&output, 0, &readback, 0, size);
    ctx.queue.submit([encoder.finish()]);
    let slice = readback.slice(..);
    slice.map_async(wgpu::MapMode::Read, |_| {});
    device.poll(wgpu::PollType::wait_indefinitely())?;
    let mapped = slice.get_mapped_range().context("map readback")?;
    let gpu_heights: Vec<f32> = bytemuck::pod_collect_to_vec(&mapped);
    let mut worst = (0.0f32, Vec2::ZERO);
    for (p, &g) in points.iter().zip(&gpu_heights) {
        let d = (g - data.height_at_sample(*p)).abs();
        if d > worst.0 {
            worst = (d, *p);
        }
    }
    ensure!(
        worst.0 <= 1e-4,
        "shader and CPU heights differ by {} at sample {} (height scale 400)",
        worst.0,
        worst.1
    );
    // And the world query is the sample query at the right place.
    let h = data.height_at(0.0, 0.0).context("centre")?;
    ensure!((h - data.height_at_sample(Vec2::splat(last / 2.0))).abs() < 1e-6);
    Ok(())
}

// ---------------------------------------------------------------- renders

fn is_background(p: &image::Rgba<u8>) -> bool {
    p[0] > 200 && p[1] < 80 && p[2] > 200
}

/// Background pixels inside the terrain's silhouette: in a column, between its topmost and
/// bottommost terrain pixels (the field seen from above is one convex-in-columns shape).
fn holes(img: &RgbaImage) -> Vec<(u32, u32)> {
    let mut out = Vec::new();
    for x in 0..img.width() {
        let terrain: Vec<u32> = (0..img.height())
            .filter(|&y| !is_background(img.get_pixel(x, y)))
            .collect();
        let (Some(&top), Some(&bottom)) = (terrain.first(), terrain.last()) else {
            continue;
        };
        out.extend(
            (top..bottom)
                .filter(|&y| is_background(img.get_pixel(x, y)))
                .map(|y| (x, y)),
        );
    }
    out
}

fn render_case(
    renderer: &mut Renderer,
    eye: Vec3,
    forward: Vec3,
) -> Result<(RgbaImage, FrameStats)> {
    let mut app = app();
    add_terrain(&mut app, coloured_hills(1025, 4096.0));
    app.world_mut()
        .insert_resource(ClearColor(Vec4::new(1.0, 0.0, 1.0, 1.0)));
    app.world_mut().insert_resource(DirectionalLight {
        direction: Vec3::new(-0.4, 1.0, 0.3),
        color: Vec3::ONE,
    });
    camera(&mut app, eye, forward);
    let img = capture_app_frame(renderer, &mut app, W, H)?;
    let stats = *app.world().resource::<FrameStats>();
    Ok((img, stats))
}

#[test]
fn terrain_near_and_far_has_no_cracks_and_matches_golden() -> Result<()> {
    let Some(ctx) = gpu("terrain_near_and_far_has_no_cracks_and_matches_golden") else {
        return Ok(());
    };
    let mut renderer = engine_tests::test_renderer(&ctx)?;
    let cases = [
        // Low over the hills, looking down across the field: every level, the finest below.
        (
            "terrain_near",
            Vec3::new(-1500.0, 250.0, -1500.0),
            Vec3::new(1.0, -0.6, 1.0),
        ),
        // High above and outside one corner: the coarse levels and their transitions.
        (
            "terrain_far",
            Vec3::new(-2700.0, 1900.0, -2700.0),
            Vec3::new(1.0, -0.8, 1.0),
        ),
    ];
    let mut failures = Vec::new();
    for (case, eye, forward) in cases {
        let (img, stats) = render_case(&mut renderer, eye, forward)?;
        let bg = img.pixels().filter(|p| is_background(p)).count();
        let total = (W * H) as usize;
        ensure!(
            bg > total / 50 && bg < total * 9 / 10,
            "{case}: the terrain and the sky should both show ({bg} of {total} background)"
        );
        let h = holes(&img);
        if !h.is_empty() {
            img.save(golden_dir().join(format!("{case}-actual.png")))?;
            bail!(
                "{case}: {} background pixels inside the silhouette (cracks), first {:?}",
                h.len(),
                &h[..h.len().min(8)]
            );
        }
        ensure!(
            stats.terrain_nodes > 0 && stats.terrain_triangles > 0,
            "{case}: terrain stats not written: {stats:?}"
        );
        ensure!(stats.terrain_triangles <= 300_000, "{case}: {stats:?}");
        ensure!(stats.triangles >= stats.terrain_triangles);
        println!(
            "{case}: {} patches, {} triangles",
            stats.terrain_nodes, stats.terrain_triangles
        );
        if let Err(e) = check_golden(case, &img) {
            failures.push(e.to_string());
        }
    }
    ensure!(failures.is_empty(), "{}", failures.join("\n"));
    Ok(())
}
