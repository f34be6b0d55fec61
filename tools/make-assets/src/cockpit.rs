//! The cockpit: canopy frame, instrument panel with screens, dials and buttons, side consoles,
//! throttle and side stick, plus its painted texture atlas.
//!
//! Geometry is authored in *pilot space*: the eye at the origin, +X to the pilot's right, +Y up,
//! +Z forward, in model units. The seed places the mesh at scale 0.05, rotated 180° about Y and
//! offset (0, −0.8, 2.1) from the camera, after the importer negates Z; undoing that puts the eye
//! at (0, 16, −42) in the OBJ file, looking along +Z, with the pilot's right along −X. So a pilot
//! space point p is written to the file as (−p.x, p.y + 16, p.z − 42).

use glam::{Mat4, Vec3};

use super::export::AssetSet;
use super::mesh::{Mesh, UvRect};
use super::noise::{self, Rng};
use super::paint::{self, Canvas, Color, rgb, shade};
use super::shapes::{self, AlongPath, Profile, beam, bevel_box, bevel_box_faces, frame, sweep};

pub const ATLAS: u32 = 1024;

/// The eye in OBJ file coordinates.
pub const EYE_IN_FILE: Vec3 = Vec3::new(0.0, 16.0, -42.0);

/// Maps pilot space to OBJ file space (a mirror in X plus the eye offset).
pub fn file_from_pilot() -> Mat4 {
    Mat4::from_translation(EYE_IN_FILE) * Mat4::from_scale(Vec3::new(-1.0, 1.0, 1.0))
}

/// A rectangle of the atlas in pixels (`y` down).
#[derive(Debug, Clone, Copy)]
struct Region {
    x: f32,
    y: f32,
    w: f32,
    h: f32,
}

const fn region(x: f32, y: f32, w: f32, h: f32) -> Region {
    Region { x, y, w, h }
}

impl Region {
    fn uv(&self) -> UvRect {
        UvRect::from_px(self.x, self.y, self.w, self.h, ATLAS as f32)
    }
    /// A sub-rectangle in this region's own pixels.
    fn sub(&self, x: f32, y: f32, w: f32, h: f32) -> Region {
        region(self.x + x, self.y + y, w, h)
    }
}

// Atlas layout.
const CENTER_PANEL: Region = region(0.0, 0.0, 768.0, 256.0);
const LEFT_WING: Region = region(768.0, 0.0, 256.0, 128.0);
const RIGHT_WING: Region = region(768.0, 128.0, 256.0, 128.0);
const LEFT_CONSOLE: Region = region(256.0, 256.0, 256.0, 256.0);
const RIGHT_CONSOLE: Region = region(512.0, 256.0, 256.0, 256.0);
const BUTTONS: Region = region(768.0, 256.0, 256.0, 256.0);
const METAL: Region = region(0.0, 512.0, 256.0, 256.0);
const DARK_METAL: Region = region(256.0, 512.0, 256.0, 256.0);
const HOUSING: Region = region(512.0, 512.0, 256.0, 256.0);
const EDGE: Region = region(768.0, 512.0, 64.0, 64.0);
const LENS: Region = region(832.0, 512.0, 64.0, 64.0);
const RED_LAMP: Region = region(896.0, 512.0, 64.0, 64.0);
const AMBER_LAMP: Region = region(960.0, 512.0, 64.0, 64.0);
const FABRIC: Region = region(0.0, 768.0, 256.0, 256.0);
const RUBBER: Region = region(256.0, 768.0, 256.0, 256.0);
const STRIPES: Region = region(512.0, 768.0, 256.0, 256.0);
const SCREEN_GLASS: Region = region(768.0, 768.0, 256.0, 256.0);

/// Button colours: one row of the button grid each; even columns are lit, odd ones dark.
const BUTTON_COLORS: [[u8; 3]; 8] = [
    [230, 40, 30],
    [255, 170, 20],
    [40, 230, 80],
    [40, 220, 230],
    [60, 110, 255],
    [235, 235, 225],
    [255, 60, 200],
    [120, 255, 40],
];

fn button_uv(row: usize, col: usize) -> UvRect {
    BUTTONS
        .sub(col as f32 * 32.0 + 5.0, row as f32 * 32.0 + 5.0, 22.0, 22.0)
        .uv()
}

/// The three textures painted together.
struct Atlas {
    diffuse: Canvas,
    specular: Canvas,
    glow: Canvas,
    /// Relief painted alongside the colours (128 the surface, lower grooves, higher raised
    /// parts), turned into the normal map by [`paint::normal_map`].
    height: Canvas,
}

/// The surface level of [`Atlas::height`].
const SURFACE: u8 = 128;
/// The slope of a full-range height step across one texel in the cockpit's normal map.
const RELIEF_SLOPE: f32 = 3.0;

/// A grey height value.
fn level(v: u8) -> Color {
    rgb(v, v, v)
}

impl Atlas {
    /// Paints a rectangle in all three maps at once; `spec` is the grey specular level.
    fn rect(&mut self, r: Region, diffuse: Color, spec: u8, glow: Color) {
        self.diffuse.rect(r.x, r.y, r.w, r.h, diffuse);
        self.specular
            .rect(r.x, r.y, r.w, r.h, rgb(spec, spec, spec));
        self.glow.rect(r.x, r.y, r.w, r.h, glow);
    }

    /// A backlit element: dim in diffuse, bright in glow.
    fn lit_rect(&mut self, x: f32, y: f32, w: f32, h: f32, c: Color) {
        self.diffuse.rect(x, y, w, h, shade(c, 0.45));
        self.glow.rect(x, y, w, h, c);
    }

    fn lit_text(&mut self, x: f32, y: f32, scale: f32, text: &str, c: Color) {
        self.diffuse.text(x, y, scale, text, shade(c, 0.45));
        self.glow.text(x, y, scale, text, c);
    }

    fn lit_ring(&mut self, cx: f32, cy: f32, r0: f32, r1: f32, c: Color) {
        self.diffuse.ring(cx, cy, r0, r1, shade(c, 0.45));
        self.glow.ring(cx, cy, r0, r1, c);
    }

    fn lit_line(&mut self, x0: f32, y0: f32, x1: f32, y1: f32, t: f32, c: Color) {
        self.diffuse.line(x0, y0, x1, y1, t, shade(c, 0.45));
        self.glow.line(x0, y0, x1, y1, t, c);
    }

    /// Painted text on a panel (not backlit).
    fn label(&mut self, x: f32, y: f32, text: &str) {
        self.diffuse.text(x, y, 1.0, text, rgb(200, 200, 190));
    }

    /// A dark screen with a bezel; returns the inner glass rectangle.
    fn screen(&mut self, x: f32, y: f32, w: f32, h: f32) -> Region {
        self.rect(region(x, y, w, h), rgb(22, 23, 26), 40, paint::BLACK);
        let inner = region(x + 7.0, y + 7.0, w - 14.0, h - 14.0);
        self.rect(inner, rgb(6, 10, 12), 70, rgb(2, 8, 6));
        // A raised bezel around recessed glass.
        self.height.rect(x, y, w, h, level(SURFACE + 40));
        self.height
            .rect(inner.x, inner.y, inner.w, inner.h, level(SURFACE - 10));
        inner
    }

    /// A grille of horizontal slots (grooves) over `r`, `pitch` pixels apart.
    fn grille(&mut self, r: Region, pitch: f32) {
        let mut y = r.y + pitch * 0.5;
        while y + 2.0 < r.y + r.h {
            self.diffuse
                .rect(r.x + 4.0, y, r.w - 8.0, 2.0, rgb(14, 14, 16));
            self.height
                .rect(r.x + 4.0, y, r.w - 8.0, 2.0, level(SURFACE - 60));
            y += pitch;
        }
    }

    /// Tiles a region with value-noise variation around `base`.
    fn noisy(&mut self, r: Region, base: Color, amount: f32, spec: u8, seed: u32, streaks: bool) {
        self.diffuse.each(r.x, r.y, r.w, r.h, |x, y, p| {
            let q = if streaks {
                glam::Vec2::new(x * 0.02, y * 0.6)
            } else {
                glam::Vec2::new(x * 0.08, y * 0.08)
            };
            let n = noise::fbm2(q, 3, seed);
            *p = shade(base, 1.0 + amount * n);
        });
        self.specular.each(r.x, r.y, r.w, r.h, |x, y, p| {
            let n = noise::value2(glam::Vec2::new(x * 0.05, y * 0.3), seed + 9);
            let v = (spec as f32 * (1.0 + 0.15 * n)).clamp(0.0, 255.0) as u8;
            *p = rgb(v, v, v);
        });
        self.glow.rect(r.x, r.y, r.w, r.h, paint::BLACK);
    }

    /// Panel background: matte plate with seams and rivets.
    fn plate(&mut self, r: Region, seed: u32) {
        self.noisy(r, rgb(58, 61, 67), 0.06, 22, seed, false);
        self.diffuse.outline(
            r.x + 2.0,
            r.y + 2.0,
            r.w - 4.0,
            r.h - 4.0,
            2.0,
            rgb(30, 31, 35),
        );
        // The seam is a groove; rivets are domes.
        self.height.outline(
            r.x + 2.0,
            r.y + 2.0,
            r.w - 4.0,
            r.h - 4.0,
            2.0,
            level(SURFACE - 50),
        );
        for (cx, cy) in [
            (8.0, 8.0),
            (r.w - 8.0, 8.0),
            (8.0, r.h - 8.0),
            (r.w - 8.0, r.h - 8.0),
        ] {
            self.diffuse
                .disc(r.x + cx, r.y + cy, 2.5, rgb(120, 122, 128));
            self.specular
                .disc(r.x + cx, r.y + cy, 2.5, rgb(200, 200, 200));
            self.height
                .disc(r.x + cx, r.y + cy, 3.0, level(SURFACE + 30));
            self.height
                .disc(r.x + cx, r.y + cy, 1.8, level(SURFACE + 60));
        }
    }
}

/// A gauge face: ticks, numbers and a needle at `value` in `[0, 1]`.
fn paint_dial(a: &mut Atlas, cx: f32, cy: f32, r: f32, value: f32, c: Color, label: &str) {
    a.diffuse.disc(cx, cy, r, rgb(12, 12, 14));
    a.specular.disc(cx, cy, r, rgb(90, 90, 90));
    a.glow.disc(cx, cy, r, rgb(0, 0, 0));
    let start = 135f32.to_radians();
    let sweep = 270f32.to_radians();
    for i in 0..=20 {
        let ang = start + sweep * i as f32 / 20.0;
        let (s, co) = ang.sin_cos();
        let inner = if i % 5 == 0 { r * 0.72 } else { r * 0.82 };
        let col = if i >= 16 { rgb(255, 60, 40) } else { c };
        a.lit_line(
            cx + co * inner,
            cy + s * inner,
            cx + co * r * 0.92,
            cy + s * r * 0.92,
            2.0,
            col,
        );
    }
    let ang = start + sweep * value;
    let (s, co) = ang.sin_cos();
    a.lit_line(
        cx,
        cy,
        cx + co * r * 0.8,
        cy + s * r * 0.8,
        3.0,
        rgb(255, 150, 40),
    );
    a.lit_ring(cx, cy, 0.0, r * 0.1, rgb(255, 150, 40));
    let w = Canvas::text_width(label, 1.0);
    a.lit_text(cx - w * 0.5, cy + r * 0.35, 1.0, label, c);
}

fn paint_atlas() -> Atlas {
    let black = paint::BLACK;
    let mut a = Atlas {
        diffuse: Canvas::new(ATLAS, rgb(60, 60, 64)),
        specular: Canvas::new(ATLAS, rgb(30, 30, 30)),
        glow: Canvas::new(ATLAS, black),
        height: Canvas::new(ATLAS, level(SURFACE)),
    };
    let green = rgb(60, 255, 120);
    let cyan = rgb(60, 220, 255);
    let amber = rgb(255, 180, 40);
    let red = rgb(255, 50, 40);

    // Materials.
    a.noisy(METAL, rgb(150, 156, 164), 0.10, 235, 1, true);
    a.noisy(DARK_METAL, rgb(72, 75, 82), 0.10, 150, 2, true);
    a.noisy(HOUSING, rgb(50, 53, 58), 0.08, 22, 3, false);
    a.rect(EDGE, rgb(190, 195, 204), 255, black);
    a.rect(LENS, rgb(40, 120, 90), 200, rgb(120, 255, 190));
    a.rect(RED_LAMP, rgb(160, 30, 20), 160, rgb(255, 50, 30));
    a.rect(AMBER_LAMP, rgb(160, 110, 20), 160, rgb(255, 170, 30));
    a.noisy(FABRIC, rgb(44, 40, 38), 0.25, 8, 4, false);
    a.noisy(RUBBER, rgb(24, 24, 26), 0.15, 45, 5, false);
    a.rect(SCREEN_GLASS, rgb(8, 12, 14), 90, rgb(4, 14, 10));
    a.diffuse
        .each(STRIPES.x, STRIPES.y, STRIPES.w, STRIPES.h, |x, y, p| {
            *p = if ((x + y) / 32.0).floor() as i32 % 2 == 0 {
                rgb(230, 180, 20)
            } else {
                rgb(20, 20, 20)
            };
        });
    a.specular
        .rect(STRIPES.x, STRIPES.y, STRIPES.w, STRIPES.h, rgb(60, 60, 60));

    // Button cells.
    a.rect(BUTTONS, rgb(20, 20, 22), 30, black);
    for (row, c) in BUTTON_COLORS.iter().enumerate() {
        let c = rgb(c[0], c[1], c[2]);
        for col in 0..8 {
            let cell = BUTTONS.sub(col as f32 * 32.0 + 3.0, row as f32 * 32.0 + 3.0, 26.0, 26.0);
            let lit = col % 2 == 0;
            a.rect(
                cell,
                shade(c, if lit { 0.7 } else { 0.3 }),
                120,
                if lit { shade(c, 0.9) } else { black },
            );
            a.diffuse
                .outline(cell.x, cell.y, cell.w, cell.h, 2.0, shade(c, 0.2));
            // Raised key caps in grooved cells.
            a.height
                .rect(cell.x, cell.y, cell.w, cell.h, level(SURFACE + 45));
            a.height
                .outline(cell.x, cell.y, cell.w, cell.h, 2.0, level(SURFACE - 40));
            a.glow.outline(cell.x, cell.y, cell.w, cell.h, 2.0, black);
        }
    }

    // Centre panel: systems screen, radar, attitude screen.
    let p = CENTER_PANEL;
    a.plate(p, 10);
    let left = a.screen(p.x + 36.0, p.y + 30.0, 228.0, 172.0);
    a.lit_text(left.x + 8.0, left.y + 8.0, 2.0, "SYS STATUS", green);
    a.lit_rect(left.x + 8.0, left.y + 26.0, left.w - 16.0, 2.0, green);
    let rows = [
        ("PWR", 0.92),
        ("SHLD", 0.76),
        ("HULL", 1.0),
        ("FUEL", 0.64),
        ("HEAT", 0.31),
    ];
    for (i, (name, v)) in rows.iter().enumerate() {
        let y = left.y + 36.0 + i as f32 * 22.0;
        let c = if *v < 0.4 { amber } else { green };
        a.lit_text(left.x + 8.0, y, 2.0, name, c);
        let bx = left.x + 70.0;
        let bw = left.w - 120.0;
        a.glow.outline(bx, y, bw, 14.0, 1.0, shade(c, 0.5));
        a.lit_rect(bx + 2.0, y + 2.0, (bw - 4.0) * v, 10.0, c);
        let pct = format!("{}", (v * 100.0) as u32);
        a.lit_text(left.x + left.w - 44.0, y, 2.0, &pct, c);
    }

    // Radar.
    let (rcx, rcy, rr) = (p.x + 384.0, p.y + 118.0, 96.0);
    a.rect(
        region(
            rcx - rr - 8.0,
            rcy - rr - 8.0,
            2.0 * rr + 16.0,
            2.0 * rr + 16.0,
        ),
        rgb(40, 42, 46),
        30,
        black,
    );
    a.diffuse.disc(rcx, rcy, rr + 6.0, rgb(22, 23, 26));
    a.diffuse.disc(rcx, rcy, rr, rgb(4, 10, 6));
    a.specular.disc(rcx, rcy, rr, rgb(90, 90, 90));
    let sweep_angle = -0.6f32;
    a.glow
        .each(rcx - rr, rcy - rr, 2.0 * rr, 2.0 * rr, |x, y, px| {
            let (dx, dy) = (x - rcx, y - rcy);
            let d = (dx * dx + dy * dy).sqrt();
            if d > rr {
                return;
            }
            let ang = dy.atan2(dx);
            let behind = (sweep_angle - ang).rem_euclid(std::f32::consts::TAU);
            let trail = (1.0 - behind / 1.6).max(0.0);
            *px = shade(rgb(30, 255, 90), 0.08 + 0.6 * trail * trail);
        });
    for k in 1..=3 {
        a.lit_ring(
            rcx,
            rcy,
            rr * k as f32 / 3.0 - 1.5,
            rr * k as f32 / 3.0,
            shade(green, 0.7),
        );
    }
    a.lit_line(rcx - rr, rcy, rcx + rr, rcy, 1.5, shade(green, 0.6));
    a.lit_line(rcx, rcy - rr, rcx, rcy + rr, 1.5, shade(green, 0.6));
    let (s, c) = sweep_angle.sin_cos();
    a.lit_line(
        rcx,
        rcy,
        rcx + c * rr,
        rcy + s * rr,
        3.0,
        rgb(160, 255, 180),
    );
    let mut rng = Rng::new(11);
    for i in 0..7 {
        let ang = rng.range(0.0, std::f32::consts::TAU);
        let d = rng.range(0.2, 0.9) * rr;
        let col = if i < 2 { red } else { rgb(200, 255, 210) };
        a.lit_ring(rcx + ang.cos() * d, rcy + ang.sin() * d, 0.0, 4.0, col);
    }
    a.lit_text(rcx - rr, rcy - rr - 6.0, 1.0, "RADAR 20K", green);

    // Attitude and navigation screen.
    let right = a.screen(p.x + 504.0, p.y + 30.0, 228.0, 172.0);
    let (hx, hy) = (right.x + right.w * 0.5, right.y + right.h * 0.55);
    let tilt = 0.18f32;
    a.glow.each(
        right.x,
        right.y + 22.0,
        right.w,
        right.h - 22.0,
        |x, y, px| {
            let above = (y - hy) < (x - hx) * tilt;
            *px = if above {
                rgb(20, 60, 120)
            } else {
                rgb(90, 50, 20)
            };
        },
    );
    a.diffuse.each(
        right.x,
        right.y + 22.0,
        right.w,
        right.h - 22.0,
        |x, y, px| {
            let above = (y - hy) < (x - hx) * tilt;
            *px = if above {
                rgb(10, 25, 50)
            } else {
                rgb(40, 22, 10)
            };
        },
    );
    a.lit_line(
        right.x,
        hy - right.w * 0.5 * tilt,
        right.x + right.w,
        hy + right.w * 0.5 * tilt,
        2.0,
        rgb(230, 240, 255),
    );
    for k in [-2.0f32, -1.0, 1.0, 2.0] {
        let y = hy + k * 24.0;
        a.lit_line(
            hx - 30.0,
            y - 30.0 * tilt,
            hx + 30.0,
            y + 30.0 * tilt,
            1.5,
            rgb(200, 220, 240),
        );
    }
    a.lit_line(hx - 36.0, hy, hx - 12.0, hy, 3.0, amber);
    a.lit_line(hx + 12.0, hy, hx + 36.0, hy, 3.0, amber);
    a.lit_line(hx - 12.0, hy, hx, hy + 8.0, 3.0, amber);
    a.lit_line(hx, hy + 8.0, hx + 12.0, hy, 3.0, amber);
    a.lit_text(right.x + 8.0, right.y + 6.0, 2.0, "NAV", cyan);
    a.lit_text(right.x + 70.0, right.y + 6.0, 2.0, "HDG 274", cyan);
    a.lit_text(
        right.x + 8.0,
        right.y + right.h - 22.0,
        2.0,
        "SPD 340",
        cyan,
    );

    // Warning lamps between the screens, and button columns at the panel ends.
    for (i, (col, text)) in [
        (red, "WARN"),
        (amber, "CAUT"),
        (green, "GEAR"),
        (cyan, "LINK"),
    ]
    .iter()
    .enumerate()
    {
        let y = p.y + 36.0 + i as f32 * 40.0;
        for x in [p.x + 270.0, p.x + 476.0] {
            a.lit_rect(x, y, 22.0, 30.0, *col);
            a.diffuse.outline(x, y, 22.0, 30.0, 2.0, rgb(20, 20, 20));
        }
        a.label(p.x + 40.0 + i as f32 * 56.0, p.y + 210.0, text);
    }
    for i in 0..4 {
        for (x, label) in [(p.x + 6.0, "A"), (p.x + 740.0, "B")] {
            let y = p.y + 40.0 + i as f32 * 38.0;
            a.rect(region(x, y, 22.0, 26.0), rgb(26, 26, 28), 30, black);
            a.label(x + 8.0, y + 28.0, label);
        }
    }
    a.label(p.x + 300.0, p.y + 226.0, "FLIGHT SYSTEMS MK-4");

    // Left wing: two gauges and a fuel flow bar display.
    let w = LEFT_WING;
    a.plate(w, 12);
    paint_dial(
        &mut a,
        w.x + 62.0,
        w.y + 64.0,
        46.0,
        0.62,
        rgb(230, 230, 210),
        "RPM",
    );
    paint_dial(
        &mut a,
        w.x + 190.0,
        w.y + 64.0,
        46.0,
        0.35,
        rgb(230, 230, 210),
        "TEMP",
    );
    let bars = a.screen(w.x + 112.0, w.y + 16.0, 30.0, 96.0);
    for i in 0..6 {
        let c = if i < 2 { amber } else { green };
        a.lit_rect(bars.x + 2.0, bars.y + 3.0 + i as f32 * 13.5, 12.0, 9.0, c);
    }

    // Right wing: comms text display and a keypad.
    let w = RIGHT_WING;
    a.plate(w, 13);
    let com = a.screen(w.x + 14.0, w.y + 10.0, 170.0, 108.0);
    for (i, line) in ["COM 121.5", "TGT LOCK", "DIST 4.2K", "ETA 00:42"]
        .iter()
        .enumerate()
    {
        let c = if i == 1 { red } else { amber };
        a.lit_text(com.x + 6.0, com.y + 6.0 + i as f32 * 23.0, 2.0, line, c);
    }
    for r in 0..3 {
        a.rect(
            w.sub(198.0, 14.0 + r as f32 * 36.0, 44.0, 28.0),
            rgb(26, 26, 28),
            30,
            black,
        );
    }

    // Consoles: the pilot looks at them from above; up in the image is forward.
    let c = LEFT_CONSOLE;
    a.plate(c, 14);
    a.rect(c.sub(140.0, 12.0, 26.0, 120.0), rgb(14, 14, 16), 20, black);
    a.label(c.x + 142.0, c.y + 136.0, "THR");
    let s = a.screen(c.x + 18.0, c.y + 150.0, 110.0, 80.0);
    a.lit_text(s.x + 6.0, s.y + 6.0, 1.0, "THRUST", amber);
    for i in 0..5 {
        a.lit_rect(
            s.x + 6.0,
            s.y + 20.0 + i as f32 * 9.0,
            20.0 + 14.0 * i as f32,
            5.0,
            amber,
        );
    }
    for i in 0..6 {
        a.lit_ring(
            c.x + 190.0 + (i % 2) as f32 * 40.0,
            c.y + 22.0 + (i / 2) as f32 * 34.0,
            0.0,
            7.0,
            if i % 3 == 0 { green } else { shade(amber, 0.6) },
        );
    }
    let c = RIGHT_CONSOLE;
    a.plate(c, 15);
    let s = a.screen(c.x + 128.0, c.y + 150.0, 110.0, 80.0);
    a.lit_text(s.x + 6.0, s.y + 6.0, 1.0, "WPN", red);
    for i in 0..4 {
        a.lit_text(
            s.x + 6.0,
            s.y + 20.0 + i as f32 * 11.0,
            1.0,
            &format!("MSL {} RDY", i + 1),
            if i < 3 { green } else { amber },
        );
    }
    for r in 0..4 {
        for k in 0..3 {
            a.rect(
                c.sub(
                    8.0 + k as f32 * 19.0 + (r % 2) as f32 * 0.0,
                    10.0 + r as f32 * 30.0,
                    16.0,
                    20.0,
                ),
                rgb(26, 26, 28),
                30,
                black,
            );
        }
    }
    let speaker = c.sub(66.0, 20.0, 60.0, 60.0);
    a.rect(speaker, rgb(20, 20, 22), 30, black);
    a.grille(speaker, 6.0);
    // Panel seams around the hull metal.
    for r in [METAL, DARK_METAL] {
        a.height.outline(
            r.x + 3.0,
            r.y + 3.0,
            r.w - 6.0,
            r.h - 6.0,
            2.0,
            level(SURFACE - 50),
        );
    }
    a
}

/// A box whose local +Z face carries a painted region: `center`, axes (`x` right on the face,
/// `y` up on the face, `z` out of the face), and half extents.
#[derive(Debug, Clone, Copy)]
struct FacedBox {
    transform: Mat4,
    half: Vec3,
    bevel: f32,
}

impl FacedBox {
    fn new(center: Vec3, x: Vec3, y: Vec3, half: Vec3, bevel: f32, toward: Vec3) -> Self {
        let (x, y) = (x.normalize(), y.normalize());
        let mut z = x.cross(y).normalize();
        if z.dot(toward - center) < 0.0 {
            z = -z;
        }
        Self {
            transform: frame(center, x, y, z),
            half,
            bevel,
        }
    }

    fn build(&self, mesh: &mut Mesh, face: UvRect, rest: UvRect) {
        let uvs = [rest, rest, rest, rest, rest, face];
        mesh.append(
            &bevel_box_faces(self.half, self.bevel, uvs, EDGE.uv()),
            self.transform,
        );
    }

    /// The transform of a point on the painted face given in the face region's pixels, lifted
    /// `h` off the face, with the face's axes.
    fn at_px(&self, r: Region, px: f32, py: f32, h: f32) -> Mat4 {
        let inner = self.half - Vec3::splat(self.bevel);
        let s = (px - r.x) / r.w;
        let t = 1.0 - (py - r.y) / r.h;
        let local = Vec3::new(
            (s * 2.0 - 1.0) * inner.x,
            (t * 2.0 - 1.0) * inner.y,
            self.half.z + h,
        );
        self.transform * Mat4::from_translation(local)
    }

    /// Size in model units of one pixel of `r` along the face's x axis.
    fn unit_per_px(&self, r: Region) -> f32 {
        (self.half.x - self.bevel) * 2.0 / r.w
    }
}

/// Raised bezel frame around a painted rectangle.
fn bezel(mesh: &mut Mesh, b: &FacedBox, r: Region, x: f32, y: f32, w: f32, h: f32) {
    let u = b.unit_per_px(r);
    let t = 0.22;
    let uv = DARK_METAL.uv();
    let bar = |mesh: &mut Mesh, cx: f32, cy: f32, hw: f32, hh: f32| {
        let m = b.at_px(r, cx, cy, t * 0.5);
        mesh.append(
            &bevel_box(Vec3::new(hw, hh, t * 0.5), 0.06, uv, EDGE.uv()),
            m,
        );
    };
    let (w2, h2) = (w * 0.5 * u, h * 0.5 * u);
    bar(mesh, x + w * 0.5, y, w2 + 0.15, 0.15);
    bar(mesh, x + w * 0.5, y + h, w2 + 0.15, 0.15);
    bar(mesh, x, y + h * 0.5, 0.15, h2);
    bar(mesh, x + w, y + h * 0.5, 0.15, h2);
}

/// A raised button over a painted cell.
fn button(
    mesh: &mut Mesh,
    b: &FacedBox,
    r: Region,
    cx: f32,
    cy: f32,
    size: (f32, f32),
    uv: UvRect,
) {
    let u = b.unit_per_px(r);
    let m = b.at_px(r, cx, cy, 0.12);
    mesh.append(
        &bevel_box(
            Vec3::new(size.0 * 0.5 * u, size.1 * 0.5 * u, 0.12),
            0.05,
            uv,
            uv,
        ),
        m,
    );
}

/// A torus lying on a face (dial bezel).
fn ring_on(mesh: &mut Mesh, b: &FacedBox, r: Region, cx: f32, cy: f32, radius_px: f32) {
    let u = b.unit_per_px(r);
    let m = b.at_px(r, cx, cy, 0.08);
    let mut ring_mesh = Mesh::default();
    let path = shapes::ring(Vec3::ZERO, Vec3::X, Vec3::Y, radius_px * u, 32);
    sweep(
        &mut ring_mesh,
        &path,
        &Profile::circle(0.14, 8),
        Vec3::Z,
        true,
        METAL.uv(),
        AlongPath::Stretch,
    );
    mesh.append(&ring_mesh, m);
}

/// Builds the cockpit mesh in pilot space.
fn build_pilot_space() -> Mesh {
    let mut m = Mesh::default();
    let eye = Vec3::ZERO;
    let metal = METAL.uv();
    let dark = DARK_METAL.uv();
    let housing = HOUSING.uv();

    // Instrument panel: a centre section facing the pilot and two wings angled towards him.
    let top = Vec3::new(0.0, -2.9, 16.2);
    let bottom = Vec3::new(0.0, -8.4, 13.8);
    let up = top - bottom;
    let depth = 0.8;
    let centre_half = Vec3::new(9.0, up.length() * 0.5, depth);
    let normal = Vec3::X.cross(up).normalize();
    let normal = if normal.dot(eye - top) < 0.0 {
        -normal
    } else {
        normal
    };
    let centre = FacedBox::new(
        (top + bottom) * 0.5 - normal * depth,
        Vec3::X,
        up,
        centre_half,
        0.12,
        eye,
    );
    centre.build(&mut m, CENTER_PANEL.uv(), housing);

    let wing_shift = Vec3::new(6.4, 0.0, -4.4);
    let wing_width = wing_shift.length();
    // The wings cover the upper part of the panel height; the consoles sit below them.
    let wing_height = 3.8;
    let wing_mid = top - up.normalize() * wing_height * 0.5;
    for side in [-1.0f32, 1.0] {
        let shift = Vec3::new(wing_shift.x * side, 0.0, wing_shift.z);
        let inner_mid = Vec3::new(9.0 * side, 0.0, 0.0) + wing_mid;
        let center = inner_mid + shift * 0.5;
        let x = if side < 0.0 { -shift } else { shift };
        let wn = x.normalize().cross(up).normalize();
        let wn = if wn.dot(eye - center) < 0.0 { -wn } else { wn };
        let half = Vec3::new(wing_width * 0.5 + 0.3, wing_height * 0.5, depth);
        let wing = FacedBox::new(center - wn * depth, x, up, half, 0.12, eye);
        let region = if side < 0.0 { LEFT_WING } else { RIGHT_WING };
        wing.build(&mut m, region.uv(), housing);
        if side < 0.0 {
            for cx in [62.0, 190.0] {
                ring_on(&mut m, &wing, region, region.x + cx, region.y + 64.0, 48.0);
            }
        } else {
            bezel(
                &mut m,
                &wing,
                region,
                region.x + 14.0,
                region.y + 10.0,
                170.0,
                108.0,
            );
            for r in 0..3 {
                let (px, py) = (region.x + 220.0, region.y + 28.0 + r as f32 * 36.0);
                button(
                    &mut m,
                    &wing,
                    region,
                    px,
                    py,
                    (40.0, 24.0),
                    button_uv([0, 1, 5][r], 0),
                );
            }
        }
    }

    // Panel 3D details: bezels, radar ring, buttons, lamps.
    let p = CENTER_PANEL;
    bezel(&mut m, &centre, p, p.x + 36.0, p.y + 30.0, 228.0, 172.0);
    bezel(&mut m, &centre, p, p.x + 504.0, p.y + 30.0, 228.0, 172.0);
    ring_on(&mut m, &centre, p, p.x + 384.0, p.y + 118.0, 102.0);
    for i in 0..4 {
        let y = p.y + 53.0 + i as f32 * 38.0;
        button(
            &mut m,
            &centre,
            p,
            p.x + 17.0,
            y,
            (20.0, 24.0),
            button_uv(i, 0),
        );
        button(
            &mut m,
            &centre,
            p,
            p.x + 751.0,
            y,
            (20.0, 24.0),
            button_uv(7 - i, if i % 2 == 0 { 0 } else { 1 }),
        );
    }
    for i in 0..10 {
        let row = [0, 1, 2, 3, 5][i % 5];
        button(
            &mut m,
            &centre,
            p,
            p.x + 60.0 + i as f32 * 66.0,
            p.y + 236.0,
            (30.0, 18.0),
            button_uv(row, (i % 2) * 2),
        );
    }

    // Glare shield over the panel, with a bright lip, and the head-up display on it.
    m.append(
        &bevel_box(Vec3::new(14.0, 0.4, 2.2), 0.15, dark, EDGE.uv()),
        Mat4::from_translation(Vec3::new(0.0, -2.45, 16.6)),
    );
    let lip = [Vec3::new(-14.0, -2.5, 14.45), Vec3::new(14.0, -2.5, 14.45)];
    shapes::beam(
        &mut m,
        lip[0],
        lip[1],
        &Profile::circle(0.4, 12),
        Vec3::Y,
        metal,
    );
    m.append(
        &bevel_box(Vec3::new(2.0, 0.35, 1.1), 0.12, dark, EDGE.uv()),
        Mat4::from_translation(Vec3::new(0.0, -1.7, 16.4)),
    );
    shapes::quad(
        &mut m,
        [
            Vec3::new(-1.5, -1.34, 15.6),
            Vec3::new(1.5, -1.34, 15.6),
            Vec3::new(1.5, -1.34, 17.2),
            Vec3::new(-1.5, -1.34, 17.2),
        ],
        LENS.uv(),
    );

    // Canopy frame: windscreen sill, A-pillars, header bow, roof rails, spine, side struts, sills.
    let pillar = Profile::chamfer_rect(1.4, 1.0, 0.3);
    let rail = Profile::chamfer_rect(1.1, 0.9, 0.25);
    let toward_pilot = Vec3::new(0.0, 0.0, -1.0);
    beam(
        &mut m,
        Vec3::new(-13.2, -1.7, 18.6),
        Vec3::new(13.2, -1.7, 18.6),
        &rail,
        Vec3::Y,
        metal,
    );
    for side in [-1.0f32, 1.0] {
        let base = Vec3::new(13.0 * side, -1.7, 18.5);
        let pillar_top = Vec3::new(7.6 * side, 7.0, 14.6);
        beam(&mut m, base, pillar_top, &pillar, toward_pilot, metal);
        let roof = [
            pillar_top,
            Vec3::new(9.0 * side, 8.4, 11.5),
            Vec3::new(10.4 * side, 9.8, 6.0),
            Vec3::new(11.2 * side, 10.6, 0.0),
            Vec3::new(11.4 * side, 10.8, -6.0),
        ];
        sweep(
            &mut m,
            &roof,
            &pillar,
            Vec3::new(-side, -1.0, 0.0),
            false,
            metal,
            AlongPath::Stretch,
        );
        let sill = [
            base,
            Vec3::new(14.2 * side, -1.2, 10.0),
            Vec3::new(14.8 * side, -0.9, 2.0),
            Vec3::new(15.0 * side, -0.8, -6.0),
        ];
        sweep(
            &mut m,
            &sill,
            &rail,
            Vec3::new(-side, 0.3, 0.0),
            false,
            metal,
            AlongPath::Stretch,
        );
        beam(
            &mut m,
            Vec3::new(13.9 * side, -1.4, 14.6),
            Vec3::new(9.0 * side, 8.4, 11.5),
            &rail,
            Vec3::new(-side, 0.0, -1.0),
            metal,
        );
        // Bolts along the pilot-facing side of the pillar.
        for k in 1..7 {
            let t = k as f32 / 7.0;
            let p = base.lerp(pillar_top, t) + Vec3::new(0.0, 0.0, -0.55);
            m.append(
                &bevel_box(Vec3::splat(0.16), 0.05, EDGE.uv(), EDGE.uv()),
                Mat4::from_translation(p),
            );
        }
    }
    let header: Vec<Vec3> = (0..=12)
        .map(|i| {
            let t = i as f32 / 12.0 * 2.0 - 1.0;
            Vec3::new(
                7.6 * t,
                7.0 + 0.9 * (1.0 - t * t),
                14.6 + 0.3 * (1.0 - t * t),
            )
        })
        .collect();
    sweep(
        &mut m,
        &header,
        &pillar,
        toward_pilot,
        false,
        metal,
        AlongPath::Stretch,
    );
    let spine = [
        Vec3::new(0.0, 7.9, 14.9),
        Vec3::new(0.0, 10.2, 9.0),
        Vec3::new(0.0, 11.6, 2.0),
        Vec3::new(0.0, 12.0, -6.0),
    ];
    sweep(
        &mut m,
        &spine,
        &rail,
        Vec3::new(0.0, -1.0, 0.0),
        false,
        metal,
        AlongPath::Stretch,
    );
    // A small mirror under the header.
    m.append(
        &bevel_box(
            Vec3::new(1.8, 0.45, 0.15),
            0.08,
            SCREEN_GLASS.uv(),
            EDGE.uv(),
        ),
        Mat4::from_translation(Vec3::new(0.0, 6.6, 14.1)),
    );

    // Side consoles, top faces painted, seen from above.
    for side in [-1.0f32, 1.0] {
        let center = Vec3::new(11.6 * side, -9.6, 8.0);
        let b = FacedBox::new(
            center,
            Vec3::X,
            Vec3::Z,
            Vec3::new(3.8, 6.0, 3.4),
            0.2,
            center + Vec3::Y * 10.0,
        );
        let r = if side < 0.0 {
            LEFT_CONSOLE
        } else {
            RIGHT_CONSOLE
        };
        b.build(&mut m, r.uv(), housing);
        if side < 0.0 {
            bezel(&mut m, &b, r, r.x + 18.0, r.y + 150.0, 110.0, 80.0);
            for i in 0..6 {
                let (px, py) = (
                    r.x + 190.0 + (i % 2) as f32 * 40.0,
                    r.y + 22.0 + (i / 2) as f32 * 34.0,
                );
                let knob = b.at_px(r, px, py, 0.0);
                let mut k = Mesh::default();
                beam(
                    &mut k,
                    Vec3::ZERO,
                    Vec3::Z * 0.35,
                    &Profile::circle(0.32, 12),
                    Vec3::Y,
                    dark,
                );
                m.append(&k, knob);
            }
            // Throttle: a striped base in the slot, a lever and a grip with buttons.
            let base = b.at_px(r, r.x + 153.0, r.y + 60.0, 0.0);
            m.append(
                &bevel_box(Vec3::new(0.6, 1.2, 0.4), 0.1, STRIPES.uv(), EDGE.uv()),
                base * Mat4::from_translation(Vec3::Z * 0.4),
            );
            let pivot = base.transform_point3(Vec3::Z * 0.8);
            let grip = pivot + Vec3::new(0.3, 1.5, 0.9);
            beam(
                &mut m,
                pivot,
                grip,
                &Profile::circle(0.22, 12),
                Vec3::Z,
                metal,
            );
            let grip_m = Mat4::from_translation(grip + Vec3::new(0.0, 0.4, 0.0))
                * Mat4::from_rotation_x(-0.35);
            m.append(
                &bevel_box(Vec3::new(0.55, 0.5, 0.75), 0.2, RUBBER.uv(), RUBBER.uv()),
                grip_m,
            );
            for (k, lamp) in [(0, RED_LAMP), (1, AMBER_LAMP)] {
                let pos = Vec3::new(-0.22 + k as f32 * 0.44, 0.52, 0.2);
                m.append(
                    &bevel_box(Vec3::new(0.15, 0.08, 0.15), 0.03, lamp.uv(), lamp.uv()),
                    grip_m * Mat4::from_translation(pos),
                );
            }
        } else {
            bezel(&mut m, &b, r, r.x + 128.0, r.y + 150.0, 110.0, 80.0);
            for row in 0..4 {
                for k in 0..3 {
                    let (px, py) = (r.x + 16.0 + k as f32 * 19.0, r.y + 20.0 + row as f32 * 30.0);
                    button(
                        &mut m,
                        &b,
                        r,
                        px,
                        py,
                        (14.0, 18.0),
                        button_uv([2, 3, 1, 0][row], k % 2 * 2),
                    );
                }
            }
            // Side stick: a rubber boot, the stick and a grip with a hat switch and trigger.
            let base = b.at_px(r, r.x + 96.0, r.y + 50.0, 0.0);
            let root = base.transform_point3(Vec3::ZERO);
            let mut boot = Mesh::default();
            let boot_path = [Vec3::ZERO, Vec3::Z * 0.5, Vec3::Z * 0.9];
            sweep(
                &mut boot,
                &boot_path,
                &Profile::circle(0.7, 16),
                Vec3::Y,
                false,
                RUBBER.uv(),
                AlongPath::Stretch,
            );
            m.append(&boot, base);
            let stick_top = root + Vec3::new(-0.2, 1.5, 0.4);
            beam(
                &mut m,
                root,
                stick_top,
                &Profile::circle(0.22, 12),
                Vec3::Z,
                metal,
            );
            let grip_m = Mat4::from_translation(stick_top + Vec3::new(0.0, 0.6, 0.0))
                * Mat4::from_rotation_x(-0.2);
            m.append(
                &bevel_box(Vec3::new(0.4, 0.75, 0.48), 0.18, RUBBER.uv(), RUBBER.uv()),
                grip_m,
            );
            m.append(
                &bevel_box(
                    Vec3::new(0.17, 0.09, 0.17),
                    0.04,
                    RED_LAMP.uv(),
                    RED_LAMP.uv(),
                ),
                grip_m * Mat4::from_translation(Vec3::new(0.0, 0.8, 0.07)),
            );
            m.append(
                &bevel_box(Vec3::new(0.1, 0.25, 0.09), 0.03, METAL.uv(), EDGE.uv()),
                grip_m * Mat4::from_translation(Vec3::new(0.0, 0.3, 0.52)),
            );
        }
    }

    // Seat surround, floor and side walls below the sills, for a closed cabin when looking down.
    m.append(
        &bevel_box(Vec3::new(16.0, 0.5, 14.0), 0.2, FABRIC.uv(), EDGE.uv()),
        Mat4::from_translation(Vec3::new(0.0, -16.0, 4.0)),
    );
    for side in [-1.0f32, 1.0] {
        let wall = Mat4::from_translation(Vec3::new(15.6 * side, -6.0, 4.0));
        m.append(
            &bevel_box(Vec3::new(0.4, 5.2, 13.0), 0.2, HOUSING.uv(), EDGE.uv()),
            wall,
        );
    }
    let seat = Mat4::from_translation(Vec3::new(0.0, -12.0, -4.0));
    m.append(
        &bevel_box(Vec3::new(5.0, 1.2, 5.0), 0.8, FABRIC.uv(), FABRIC.uv()),
        seat,
    );
    m
}

/// The cockpit asset: mesh in OBJ file coordinates and its three textures.
pub fn build() -> AssetSet {
    let pilot = build_pilot_space();
    let mut mesh = Mesh::default();
    mesh.append(&pilot, file_from_pilot());
    mesh.remove_degenerate();
    mesh.orient_by_normals();
    let atlas = paint_atlas();
    AssetSet {
        name: "cockpit".into(),
        mesh,
        diffuse: atlas.diffuse.image,
        specular: atlas.specular.image,
        glow: atlas.glow.image,
        normal: Some(paint::normal_map(&atlas.height.image, RELIEF_SLOPE)),
        shininess: 20.0,
        comment: "Spaceship cockpit. Right-handed OBJ, +Y up; the pilot's eye is at (0, 16, -42)\n\
                  looking along +Z, the pilot's right is -X. Authored for the seed's cockpit transform:\n\
                  scale 0.05, 180 degrees about Y, offset (0, -0.8, 2.1) from the camera, after the\n\
                  importer negates Z."
            .into(),
        lods: Vec::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::export::obj_text;

    #[test]
    fn cockpit_keeps_clear_of_the_near_plane() {
        let set = build();
        let nearest = set
            .mesh
            .vertices
            .iter()
            .map(|v| v.pos.distance(EYE_IN_FILE))
            .fold(f32::MAX, f32::min);
        assert!(
            nearest > 3.0,
            "geometry {nearest} units from the eye; the near plane is 1 unit"
        );
    }

    #[test]
    fn cockpit_has_several_thousand_triangles() {
        let n = build().mesh.triangles.len();
        assert!((4_000..=20_000).contains(&n), "cockpit has {n} triangles");
    }

    #[test]
    fn cockpit_obj_is_deterministic() {
        let a = obj_text(&build().mesh, "cockpit.mtl", "cockpit", "");
        let b = obj_text(&build().mesh, "cockpit.mtl", "cockpit", "");
        assert!(a == b, "two builds must give the same OBJ text");
    }
}
