//! The tweak panel (egui): Phong constants, light, debug view, the cockpit's transform, frame
//! statistics and errors. It edits the world directly; nothing here touches winit.
use crate::{
    controls::{CONTROLS, UiState},
    scene::{SceneEntity, SceneInfo, sun_direction},
};
use bevy_ecs::prelude::*;
use engine::{
    render::{
        AmbientLight, DebugView, DirectionalLight, FrameStats, GpuAssetStats, Material,
        ShaderStatus,
    },
    transform::Transform,
};
use glam::{EulerRot, Quat, Vec3};
use std::{
    collections::VecDeque,
    time::{Duration, Instant},
};

/// How long a notice ("saved screenshot-3.png") stays on screen.
const NOTICE_TIME: Duration = Duration::from_secs(4);

/// The tweak window's title (and egui id).
pub const PANEL_TITLE: &str = "Tweak";
/// Space between the tweak window and the edges of the screen, in points.
const PANEL_MARGIN: f32 = 12.0;

/// The panel's own state between frames.
#[derive(Debug, Default)]
pub struct Panel {
    /// Which scene entity the material sliders edit.
    selected: Option<String>,
    /// Recent frame times, milliseconds, newest last.
    frame_ms: VecDeque<f32>,
    /// A short message and when it was posted (written by the window loop, e.g. after F12).
    notice: Option<(String, Instant)>,
    /// Where the tweak window was laid out last frame, in points (read by the tests).
    #[cfg_attr(not(test), allow(dead_code))]
    panel_rect: Option<egui::Rect>,
}

impl Panel {
    /// Records a frame time for the FPS read-out and the graph.
    pub fn push_frame_time(&mut self, ms: f32) {
        if self.frame_ms.len() == 240 {
            self.frame_ms.pop_front();
        }
        self.frame_ms.push_back(ms);
    }

    /// Shows `text` on screen for a few seconds (top right).
    pub fn notify(&mut self, text: String) {
        self.notice = Some((text, Instant::now()));
    }

    /// Builds this frame's UI from `world` and writes the edits back into it.
    pub fn ui(&mut self, ctx: &egui::Context, world: &mut World) {
        let ui_state = world.get_resource::<UiState>().cloned().unwrap_or_default();
        self.errors(ctx, world);
        if let Some((text, since)) = &self.notice {
            if since.elapsed() < NOTICE_TIME {
                egui::Area::new(egui::Id::unique("notice"))
                    .anchor(egui::Align2::RIGHT_TOP, [-8.0, 8.0])
                    .show(ctx, |ui| {
                        egui::Frame::new()
                            .fill(egui::Color32::from_black_alpha(200))
                            .inner_margin(6.0)
                            .show(ui, |ui| {
                                ui.colored_label(egui::Color32::from_rgb(160, 230, 160), text);
                            });
                    });
            } else {
                self.notice = None;
            }
        }
        if ui_state.help {
            egui::Window::new("Controls")
                .anchor(egui::Align2::CENTER_CENTER, [0.0, 0.0])
                .resizable(false)
                .show(ctx, |ui| {
                    egui::Grid::new("controls").striped(true).show(ui, |ui| {
                        for (key, what) in CONTROLS {
                            ui.strong(*key);
                            ui.label(*what);
                            ui.end_row();
                        }
                    });
                });
        }
        if ui_state.flying {
            egui::Area::new(egui::Id::unique("hint"))
                .anchor(egui::Align2::LEFT_TOP, [8.0, 8.0])
                .show(ctx, |ui| {
                    ui.label(
                        egui::RichText::new(format!(
                            "{:.0} fps · Esc: panel · F1: help",
                            self.fps()
                        ))
                        .color(egui::Color32::from_gray(200)),
                    );
                });
            return;
        }
        // Never taller than the window: what does not fit scrolls.
        let max_height = (ctx.content_rect().height() - 2.0 * PANEL_MARGIN).max(80.0);
        let shown = egui::Window::new(PANEL_TITLE)
            .default_pos([PANEL_MARGIN, PANEL_MARGIN])
            .default_width(300.0)
            .max_height(max_height)
            .vscroll(true)
            .show(ctx, |ui| {
                self.stats(ui, world);
                ui.separator();
                self.material(ui, world);
                ui.separator();
                light(ui, world);
                ui.separator();
                debug_view(ui, world);
                ui.separator();
                cockpit(ui, world);
            });
        self.panel_rect = shown.map(|r| r.response.rect);
    }

    fn fps(&self) -> f32 {
        let n = self.frame_ms.len().min(60);
        if n == 0 {
            return 0.0;
        }
        let mean = self.frame_ms.iter().rev().take(n).sum::<f32>() / n as f32;
        if mean > 0.0 { 1000.0 / mean } else { 0.0 }
    }

    fn stats(&self, ui: &mut egui::Ui, world: &World) {
        let stats = world
            .get_resource::<FrameStats>()
            .copied()
            .unwrap_or_default();
        let last = self.frame_ms.back().copied().unwrap_or(0.0);
        ui.label(format!("{:.0} fps, {last:.2} ms", self.fps()));
        ui.label(format!(
            "{} draw calls · {} instances · {} triangles",
            stats.draw_calls, stats.instances, stats.triangles
        ));
        if let Some(gpu) = world.get_resource::<GpuAssetStats>() {
            ui.label(format!(
                "GPU: {} meshes · {} textures · {} texture sets · {} material slots · {:.1} MB",
                gpu.meshes,
                gpu.textures,
                gpu.texture_sets,
                gpu.material_slots,
                gpu.total_bytes() as f64 / 1e6
            ));
        }
        if let Some(info) = world.get_resource::<SceneInfo>() {
            ui.label(format!(
                "{} · {} entities",
                info.path.display(),
                info.entity_count
            ));
            if !info.warnings.is_empty() {
                ui.collapsing(format!("{} load warnings", info.warnings.len()), |ui| {
                    for w in &info.warnings {
                        ui.small(w);
                    }
                });
            }
        }
        let (rect, _) =
            ui.allocate_exact_size(egui::vec2(ui.available_width(), 50.0), egui::Sense::hover());
        let painter = ui.painter_at(rect);
        painter.rect_filled(rect, 2.0, egui::Color32::from_gray(20));
        let max = self.frame_ms.iter().copied().fold(16.7f32, f32::max);
        let n = self.frame_ms.len().max(2) as f32 - 1.0;
        let points: Vec<egui::Pos2> = self
            .frame_ms
            .iter()
            .enumerate()
            .map(|(i, ms)| {
                egui::pos2(
                    rect.left() + rect.width() * i as f32 / n,
                    rect.bottom() - rect.height() * (ms / max).min(1.0),
                )
            })
            .collect();
        let y60 = rect.bottom() - rect.height() * (16.7 / max);
        painter.hline(
            rect.x_range(),
            y60,
            egui::Stroke::new(1.0, egui::Color32::from_gray(70)),
        );
        painter.add(egui::Shape::line(
            points,
            egui::Stroke::new(1.5, egui::Color32::LIGHT_GREEN),
        ));
        ui.small(format!("frame time, 0–{max:.0} ms (line: 16.7 ms)"));
    }

    fn material(&mut self, ui: &mut egui::Ui, world: &mut World) {
        let names = world
            .get_resource::<SceneInfo>()
            .map(|s| s.names.clone())
            .unwrap_or_default();
        if self.selected.as_ref().is_none_or(|s| !names.contains(s)) {
            self.selected = names
                .iter()
                .find(|n| *n == "cockpit")
                .or(names.first())
                .cloned();
        }
        let Some(selected) = self.selected.clone() else {
            return;
        };
        ui.horizontal(|ui| {
            ui.strong("Phong");
            egui::ComboBox::from_id_salt("entity")
                .selected_text(selected.as_str())
                .show_ui(ui, |ui| {
                    for name in &names {
                        ui.selectable_value(&mut self.selected, Some(name.clone()), name);
                    }
                });
        });
        let mut query = world.query::<(&SceneEntity, &mut Material)>();
        let Some(mut m) = query
            .iter(world)
            .find(|(e, _)| e.name == selected)
            .map(|(_, m)| *m)
        else {
            return;
        };
        let before = m;
        ui.add(egui::Slider::new(&mut m.c_d, 0.0..=2.0).text("c_d diffuse"));
        ui.add(egui::Slider::new(&mut m.c_s, 0.0..=2.0).text("c_s specular"));
        ui.add(egui::Slider::new(&mut m.c_a, 0.0..=2.0).text("c_a ambient"));
        ui.add(egui::Slider::new(&mut m.c_g, 0.0..=2.0).text("c_g glow"));
        ui.add(
            egui::Slider::new(&mut m.shininess, 1.0..=200.0)
                .logarithmic(true)
                .text("s exponent"),
        );
        if m != before {
            for (e, mut material) in query.iter_mut(world) {
                if e.name == selected {
                    material.c_d = m.c_d;
                    material.c_s = m.c_s;
                    material.c_a = m.c_a;
                    material.c_g = m.c_g;
                    material.shininess = m.shininess;
                }
            }
        }
    }

    fn errors(&self, ctx: &egui::Context, world: &World) {
        let mut lines: Vec<String> = world
            .get_resource::<ShaderStatus>()
            .map(|s| s.errors.iter().map(|e| format!("shader: {e}")).collect())
            .unwrap_or_default();
        if let Some(e) = world
            .get_resource::<SceneInfo>()
            .and_then(|s| s.error.clone())
        {
            lines.push(format!("scene: {e}"));
        }
        if lines.is_empty() {
            return;
        }
        egui::Area::new(egui::Id::unique("errors"))
            .anchor(egui::Align2::LEFT_BOTTOM, [8.0, -8.0])
            .show(ctx, |ui| {
                egui::Frame::new()
                    .fill(egui::Color32::from_black_alpha(200))
                    .inner_margin(6.0)
                    .show(ui, |ui| {
                        for line in lines {
                            ui.colored_label(egui::Color32::from_rgb(255, 110, 100), line);
                        }
                    });
            });
    }
}

fn light(ui: &mut egui::Ui, world: &mut World) {
    ui.strong("Light");
    let Some(mut sun) = world.get_resource::<SceneInfo>().map(|s| s.sun.clone()) else {
        return;
    };
    let before = sun.clone();
    ui.add(egui::Slider::new(&mut sun.azimuth_degrees, -180.0..=180.0).text("azimuth °"));
    ui.add(egui::Slider::new(&mut sun.elevation_degrees, -90.0..=90.0).text("elevation °"));
    ui.horizontal(|ui| {
        ui.color_edit_button_rgb(&mut sun.color);
        ui.label("sun colour");
    });
    if sun != before {
        if let Some(mut light) = world.get_resource_mut::<DirectionalLight>() {
            light.direction = sun_direction(&sun);
            light.color = Vec3::from(sun.color);
        }
        if let Some(mut info) = world.get_resource_mut::<SceneInfo>() {
            info.sun = sun;
        }
    }
    if let Some(ambient) = world.get_resource::<AmbientLight>().copied() {
        let mut rgb = ambient.color.to_array();
        ui.horizontal(|ui| {
            ui.color_edit_button_rgb(&mut rgb);
            ui.label("ambient colour");
        });
        if rgb != ambient.color.to_array()
            && let Some(mut a) = world.get_resource_mut::<AmbientLight>()
        {
            a.color = Vec3::from(rgb);
        }
    }
}

fn debug_view(ui: &mut egui::Ui, world: &mut World) {
    let Some(current) = world.get_resource::<DebugView>().copied() else {
        return;
    };
    let mut view = current;
    egui::ComboBox::from_label("debug view (1–9, 0)")
        .selected_text(view.name())
        .show_ui(ui, |ui| {
            for v in DebugView::ALL {
                ui.selectable_value(&mut view, v, v.name());
            }
        });
    if view != current {
        world.insert_resource(view);
    }
}

fn cockpit(ui: &mut egui::Ui, world: &mut World) {
    let mut query = world.query::<(&SceneEntity, &mut Transform)>();
    let Some(t) = query
        .iter(world)
        .find(|(e, _)| e.name == "cockpit")
        .map(|(_, t)| *t)
    else {
        return;
    };
    ui.strong("Cockpit (relative to the camera)");
    let mut offset = t.translation.to_array();
    let (y, x, z) = t.rotation.to_euler(EulerRot::YXZ);
    let mut rotation = [x.to_degrees(), y.to_degrees(), z.to_degrees()];
    let mut scale = t.scale.x;
    ui.horizontal(|ui| {
        ui.label("offset");
        for v in &mut offset {
            ui.add(egui::DragValue::new(v).speed(0.01));
        }
    });
    ui.horizontal(|ui| {
        ui.label("rotation °");
        for v in &mut rotation {
            ui.add(egui::DragValue::new(v).speed(0.5));
        }
    });
    ui.add(
        egui::Slider::new(&mut scale, 0.005..=0.2)
            .logarithmic(true)
            .text("scale"),
    );
    let mut next = t;
    next.translation = Vec3::from(offset);
    let [rx, ry, rz] = rotation.map(f32::to_radians);
    let rotated = Quat::from_euler(EulerRot::YXZ, ry, rx, rz);
    if (rotation[0] - x.to_degrees()).abs() > 1e-3
        || (rotation[1] - y.to_degrees()).abs() > 1e-3
        || (rotation[2] - z.to_degrees()).abs() > 1e-3
    {
        next.rotation = rotated;
    }
    next.scale = Vec3::splat(scale.max(1e-4));
    if next != t {
        for (e, mut tr) in query.iter_mut(world) {
            if e.name == "cockpit" {
                *tr = next;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use engine::{
        app::App,
        assets::{Assets, MeshData, TextureData},
    };

    /// Lays the open panel out on a `width × height` screen (two passes, as egui sizes windows
    /// on the second) and returns the tweak window's rectangle.
    fn panel_rect(width: f32, height: f32) -> Option<egui::Rect> {
        let mut app = App::new();
        app.add_plugins((
            engine::input::InputPlugin,
            engine::flight::FlightPlugin,
            engine::render::RenderPlugin,
            crate::controls::ControlsPlugin,
        ));
        let world = app.world_mut();
        world.init_resource::<Assets<MeshData>>();
        world.init_resource::<Assets<TextureData>>();
        let scene = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/fixtures/cockpit_only.ron");
        crate::scene::load_scene(world, &scene).expect("the fixture scene loads");
        world.resource_mut::<UiState>().flying = false;
        let ctx = egui::Context::default();
        let mut panel = Panel::default();
        for _ in 0..4 {
            let input = egui::RawInput {
                screen_rect: Some(egui::Rect::from_min_size(
                    egui::Pos2::ZERO,
                    egui::vec2(width, height),
                )),
                ..Default::default()
            };
            let mut output = ctx.run_ui(input, |ui| panel.ui(&ui.ctx().clone(), world));
            // Nothing draws the textures here; egui insists they are handled before a drop.
            output.textures_delta.clear();
        }
        panel.panel_rect
    }

    #[test]
    fn the_panel_fits_a_short_window_and_scrolls() {
        const SHORT: f32 = 300.0;
        let tall = panel_rect(960.0, 2000.0);
        let short = panel_rect(960.0, SHORT);
        let (Some(tall), Some(short)) = (tall, short) else {
            panic!("the tweak window is laid out: {tall:?} {short:?}");
        };
        assert!(
            tall.height() > SHORT,
            "with room the whole panel shows, taller than the short window: {tall:?}"
        );
        assert!(
            short.bottom() <= SHORT && short.top() >= 0.0,
            "in a window shorter than the panel it stays on screen (its content scrolls): {short:?}"
        );
    }
}
