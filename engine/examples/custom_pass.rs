//! A render pass of the game's own, added to the engine's frame from outside the engine: a
//! vignette that darkens the picture towards its corners, drawn over the finished frame (after
//! the cockpit pass, into the output) by one full-screen triangle with its own WGSL shader.
//!
//! ```text
//! cargo run -p engine --example custom_pass -- --out vignette.png
//! ```
//!
//! The pass implements [`Pass`]: `prepare` builds its pipeline for the target's format in the
//! renderer's pipeline cache on first use, `record` looks it up, begins a render pass on the
//! frame's encoder and draws. One line adds it:
//! `renderer.insert_pass_after(passes::COCKPIT, Vignette)`. Exit 0 with the PNG
//! written, 1 with an `error:` line.
use anyhow::{Context as _, Result, bail};
use engine::app::{App, Time};
use engine::assets::{Assets, MeshData};
use engine::camera::{Camera, CameraPlugin};
use engine::render::wgpu;
use engine::render::{
    ClearColor, GpuContext, Material, Mesh, Pass, PassStats, PipelineKey, PrepareContext,
    RecordContext, RenderError, RenderPlugin, Renderer, RendererConfig, capture_app_frame, passes,
};
use engine::transform::{Transform, TransformPlugin};
use glam::{Vec3, Vec4};
use std::path::PathBuf;
use std::time::Duration;

/// One triangle covering the screen; the fragment's distance from the centre sets how much
/// black is blended over the frame.
const VIGNETTE_WGSL: &str = r#"
struct Out {
    @builtin(position) position: vec4<f32>,
    @location(0) ndc: vec2<f32>,
};

@vertex
fn vs_main(@builtin(vertex_index) i: u32) -> Out {
    let xy = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u)) * 2.0 - 1.0;
    var out: Out;
    out.position = vec4<f32>(xy, 0.0, 1.0);
    out.ndc = xy;
    return out;
}

@fragment
fn fs_main(in: Out) -> @location(0) vec4<f32> {
    // 0 inside a circle of radius 0.6, rising to 0.85 at the corners.
    let darkness = smoothstep(0.6, 1.41, length(in.ndc)) * 0.85;
    return vec4<f32>(0.0, 0.0, 0.0, darkness);
}
"#;

/// The vignette pass. It holds no GPU object of its own: its pipeline, one per output format,
/// is built on first use in the renderer's pipeline cache, so a renderer that replaces a lost
/// device simply builds it again.
#[derive(Debug, Default)]
pub struct Vignette;

impl Vignette {
    /// The key of its pipeline for a `format` output (single-sampled: it draws after the
    /// cockpit pass resolved the frame).
    fn key(format: wgpu::TextureFormat) -> PipelineKey {
        PipelineKey::new("vignette", format, 1)
    }
}

impl Pass for Vignette {
    fn label(&self) -> &'static str {
        "vignette"
    }

    fn prepare(&mut self, ctx: &mut PrepareContext<'_>) -> Result<(), RenderError> {
        let format = ctx.target.format;
        let device = &ctx.gpu.device;
        ctx.pipelines
            .get_or_build(Self::key(format), |_| Ok(build_pipeline(device, format)));
        Ok(())
    }

    fn record(&mut self, ctx: &mut RecordContext<'_>) -> PassStats {
        let Some(pipeline) = ctx.pipelines.get(Self::key(ctx.target.format)) else {
            return PassStats::default();
        };
        let mut pass = ctx.encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("vignette pass"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: ctx.output,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Load,
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(pipeline);
        pass.draw(0..3, 0..1);
        PassStats {
            draw_calls: 1,
            triangles: 0,
        }
    }
}

/// The vignette's pipeline for a `format` output.
fn build_pipeline(device: &wgpu::Device, format: wgpu::TextureFormat) -> wgpu::RenderPipeline {
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("vignette shader"),
        source: wgpu::ShaderSource::Wgsl(VIGNETTE_WGSL.into()),
    });
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("vignette pipeline"),
        layout: None,
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("vs_main"),
            compilation_options: Default::default(),
            buffers: &[],
        },
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some("fs_main"),
            compilation_options: Default::default(),
            targets: &[Some(wgpu::ColorTargetState {
                format,
                blend: Some(wgpu::BlendState::ALPHA_BLENDING),
                write_mask: wgpu::ColorWrites::ALL,
            })],
        }),
        primitive: wgpu::PrimitiveState::default(),
        // After the cockpit pass: the single-sample output, no depth.
        depth_stencil: None,
        multisample: wgpu::MultisampleState::default(),
        multiview_mask: None,
        cache: None,
    })
}

/// A lit cube on a light grey background in front of a camera.
pub fn build_app() -> App {
    let mut app = App::new();
    app.add_plugins((TransformPlugin, CameraPlugin, RenderPlugin));
    app.insert_resource(Time::fixed(Duration::from_secs_f64(1.0 / 60.0)));
    app.insert_resource(ClearColor(Vec4::new(0.8, 0.8, 0.8, 1.0)));
    let world = app.world_mut();
    let cube = world
        .resource_mut::<Assets<MeshData>>()
        .add(MeshData::cuboid(Vec3::splat(0.5)));
    world.spawn((
        Mesh::new(cube),
        Material {
            diffuse_color: Vec3::new(0.9, 0.4, 0.1),
            ..Material::default()
        },
        Transform::from_xyz(0.0, 0.0, 3.0).with_rotation(glam::Quat::from_rotation_y(0.6)),
    ));
    world.spawn((Camera::default(), Transform::IDENTITY));
    app
}

/// Renders one `width`×`height` frame, with the vignette pass when `vignette` is set.
pub fn render(
    ctx: &GpuContext,
    width: u32,
    height: u32,
    vignette: bool,
) -> Result<image::RgbaImage> {
    let mut renderer = Renderer::new(
        ctx,
        RendererConfig {
            no_hot_reload: true,
            ..RendererConfig::default()
        },
    )?;
    if vignette {
        renderer.insert_pass_after(passes::COCKPIT, Vignette)?;
    }
    let mut app = build_app();
    Ok(capture_app_frame(&mut renderer, &mut app, width, height)?)
}

fn main() -> std::process::ExitCode {
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn")).init();
    let result = (|| -> Result<PathBuf> {
        let mut args = std::env::args().skip(1);
        let out = match (args.next().as_deref(), args.next()) {
            (Some("--out"), Some(path)) => PathBuf::from(path),
            _ => bail!("usage: custom_pass --out PATH"),
        };
        let ctx = GpuContext::headless().context("no GPU adapter")?;
        let image = render(&ctx, 320, 240, true)?;
        let tmp = out.with_extension("png.tmp");
        image
            .save_with_format(&tmp, image::ImageFormat::Png)
            .and_then(|()| std::fs::rename(&tmp, &out).map_err(image::ImageError::IoError))
            .with_context(|| format!("{}: cannot write the image", out.display()))?;
        Ok(out)
    })();
    match result {
        Ok(out) => {
            println!("wrote {}", out.display());
            std::process::ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
