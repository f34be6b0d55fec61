//! [`Hud`]: this frame's overlay as a flat list of coloured triangles in target pixels.
use super::font::{self, GLYPH_HEIGHT, GLYPH_SPACING, GLYPH_WIDTH};
use bevy_ecs::resource::Resource;
use glam::{Vec2, Vec4};
use std::f32::consts::TAU;

/// One corner of a HUD triangle. Same field order as `VertexInput` in `shaders/hud.wgsl`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct HudVertex {
    /// Target pixels: origin at the top-left corner, +x right, +y down.
    pub position: [f32; 2],
    /// Linear RGBA, straight (not premultiplied) alpha.
    pub color: [f32; 4],
}

const _: () = assert!(size_of::<HudVertex>() == 24);

/// Length of a circle segment, in pixels, that still looks round.
const SEGMENT_PIXELS: f32 = 3.0;
/// Fewest and most segments of a circle.
const MIN_SEGMENTS: u32 = 8;
const MAX_SEGMENTS: u32 = 256;
/// Largest text scale (font pixels to target pixels).
const MAX_TEXT_SCALE: f32 = 512.0;

/// The 2D overlay of this frame: rectangles, lines, rings, discs and text in target pixels
/// (origin top-left, +y down), drawn over the world and the cockpit by
/// [`Renderer::render`](crate::render::Renderer::render) into the target it is given — the
/// window, [`capture_world`](crate::render::capture_world) and
/// [`OffscreenTarget`](crate::render::OffscreenTarget) alike.
///
/// Colours are linear RGBA with straight (not premultiplied) alpha, blended over the frame as
/// `src.rgb × src.a + dst.rgb × (1 − src.a)` in linear space (an sRGB target encodes the result).
/// Elements are drawn in the order they were added: later ones cover earlier ones. Edges are
/// not anti-aliased: the HUD is drawn single-sampled, so a pixel is covered when its centre is
/// inside an element, and whole-pixel rectangles and text land exactly on their pixels.
///
/// **Written by** game systems in `Update`/`PostUpdate`, after
/// [`HudSystems::Clear`](super::HudSystems::Clear) emptied it in `PreUpdate`
/// ([`HudPlugin`](super::HudPlugin)). **Read by** the renderer when it draws the frame. Its
/// memory is kept between frames, so a HUD of about the same size every frame allocates nothing.
/// Elements with non-finite coordinates, or of no size, are left out.
#[derive(Resource, Debug, Default, Clone)]
pub struct Hud {
    vertices: Vec<HudVertex>,
}

impl Hud {
    /// Axis-aligned filled rectangle from `min` (its top-left corner) spanning `size` pixels;
    /// a pixel is covered when its centre is inside. A size that is not positive draws nothing.
    pub fn rect(&mut self, min: Vec2, size: Vec2, color: Vec4) {
        if !(min.is_finite() && size.is_finite()) || size.x <= 0.0 || size.y <= 0.0 {
            return;
        }
        let max = min + size;
        self.quad(
            [min, Vec2::new(max.x, min.y), max, Vec2::new(min.x, max.y)],
            color,
        );
    }

    /// A line segment of `width` pixels (an oriented quad, square ends at `from` and `to`).
    /// A segment of no length, or a width that is not positive, draws nothing.
    pub fn line(&mut self, from: Vec2, to: Vec2, width: f32, color: Vec4) {
        if !(from.is_finite() && to.is_finite() && width.is_finite()) || width <= 0.0 {
            return;
        }
        let Some(along) = (to - from).try_normalize() else {
            return;
        };
        let side = along.perp() * (width / 2.0);
        self.quad([from + side, to + side, to - side, from - side], color);
    }

    /// A circle outline of `radius` pixels (to the middle of the stroke) and `width` pixels of
    /// stroke, with enough segments to look round at its size (one per 3 pixels of
    /// circumference, 8 to 256).
    pub fn ring(&mut self, center: Vec2, radius: f32, width: f32, color: Vec4) {
        if !(center.is_finite() && radius.is_finite() && width.is_finite())
            || radius <= 0.0
            || width <= 0.0
        {
            return;
        }
        let inner = (radius - width / 2.0).max(0.0);
        let outer = radius + width / 2.0;
        let n = circle_segments(outer);
        let mut previous = unit_circle(0, n);
        for i in 1..=n {
            let next = unit_circle(i, n);
            self.quad(
                [
                    center + previous * inner,
                    center + previous * outer,
                    center + next * outer,
                    center + next * inner,
                ],
                color,
            );
            previous = next;
        }
    }

    /// A filled circle of `radius` pixels (segments as for [`Self::ring`]).
    pub fn disc(&mut self, center: Vec2, radius: f32, color: Vec4) {
        if !(center.is_finite() && radius.is_finite()) || radius <= 0.0 {
            return;
        }
        let n = circle_segments(radius);
        let mut previous = center + unit_circle(0, n) * radius;
        for i in 1..=n {
            let next = center + unit_circle(i, n) * radius;
            self.triangle([center, previous, next], color);
            previous = next;
        }
    }

    /// Text in the built-in 5×7 bitmap font with its top-left corner at `at` (rounded to whole
    /// pixels so glyphs stay crisp). `pixel_height` is the glyph cell height: the font's 7
    /// pixels are scaled by `pixel_height / 7` rounded to a whole number (at least 1). Glyphs
    /// are 1 font pixel apart, lines 8 font pixels apart; `'\n'` starts a new line; characters
    /// outside ASCII 32..=126 draw as `'?'`. Each run of lit font pixels in a row is one quad.
    /// Returns the drawn size, [`Self::text_size`].
    pub fn text(&mut self, at: Vec2, pixel_height: f32, text: &str, color: Vec4) -> Vec2 {
        let size = Self::text_size(pixel_height, text);
        if !at.is_finite() {
            return size;
        }
        let scale = text_scale(pixel_height);
        let origin = at.round();
        let advance = (GLYPH_WIDTH + GLYPH_SPACING) as f32 * scale;
        let line_advance = (GLYPH_HEIGHT + GLYPH_SPACING) as f32 * scale;
        for (row_of_text, line) in text.split('\n').enumerate() {
            let top = origin.y + row_of_text as f32 * line_advance;
            for (column, c) in line.chars().enumerate() {
                let left = origin.x + column as f32 * advance;
                let rows = font::glyph(c);
                for (y, &bits) in rows.iter().enumerate() {
                    let y0 = top + y as f32 * scale;
                    // One quad per run of lit pixels in this row.
                    let mut x = 0;
                    while x < GLYPH_WIDTH {
                        if bits & (1 << (GLYPH_WIDTH - 1 - x)) == 0 {
                            x += 1;
                            continue;
                        }
                        let start = x;
                        while x < GLYPH_WIDTH && bits & (1 << (GLYPH_WIDTH - 1 - x)) != 0 {
                            x += 1;
                        }
                        self.rect(
                            Vec2::new(left + start as f32 * scale, y0),
                            Vec2::new((x - start) as f32 * scale, scale),
                            color,
                        );
                    }
                }
            }
        }
        size
    }

    /// The size [`Self::text`] draws `text` at `pixel_height`: the widest line's
    /// `6 × characters − 1` font pixels by `8 × lines − 1` font pixels, times the scale;
    /// zero for an empty string.
    pub fn text_size(pixel_height: f32, text: &str) -> Vec2 {
        if text.is_empty() {
            return Vec2::ZERO;
        }
        let scale = text_scale(pixel_height);
        let mut lines = 0u32;
        let mut widest = 0u32;
        for line in text.split('\n') {
            lines += 1;
            let chars = line.chars().count() as u32;
            widest = widest.max(chars);
        }
        let cell = |count: u32, size: u32| {
            if count == 0 {
                0.0
            } else {
                (count * (size + GLYPH_SPACING) - GLYPH_SPACING) as f32
            }
        };
        Vec2::new(
            cell(widest, GLYPH_WIDTH) * scale,
            cell(lines, GLYPH_HEIGHT) * scale,
        )
    }

    /// Removes every element (keeping the memory for the next frame).
    pub fn clear(&mut self) {
        self.vertices.clear();
    }

    /// Whether nothing is to be drawn.
    pub fn is_empty(&self) -> bool {
        self.vertices.is_empty()
    }

    /// What the renderer draws: a triangle list (three vertices per triangle) in the order the
    /// elements were added, positions in target pixels.
    pub fn vertices(&self) -> &[HudVertex] {
        &self.vertices
    }

    /// Triangles in [`Self::vertices`].
    pub fn triangle_count(&self) -> usize {
        self.vertices.len() / 3
    }

    /// A convex quad `a b c d` as the triangles `a b c` and `a c d`.
    fn quad(&mut self, [a, b, c, d]: [Vec2; 4], color: Vec4) {
        self.triangle([a, b, c], color);
        self.triangle([a, c, d], color);
    }

    fn triangle(&mut self, corners: [Vec2; 3], color: Vec4) {
        let color = color.to_array();
        self.vertices.extend(corners.map(|p| HudVertex {
            position: p.to_array(),
            color,
        }));
    }
}

/// The whole-number scale from font pixels to target pixels for a cell `pixel_height` tall.
pub fn text_scale(pixel_height: f32) -> f32 {
    let scale = (pixel_height / GLYPH_HEIGHT as f32).round();
    if scale.is_nan() {
        1.0
    } else {
        scale.clamp(1.0, MAX_TEXT_SCALE)
    }
}

/// Segments of a circle of `radius` pixels.
fn circle_segments(radius: f32) -> u32 {
    let n = (TAU * radius / SEGMENT_PIXELS).ceil();
    (n as u32).clamp(MIN_SEGMENTS, MAX_SEGMENTS)
}

/// Point `i` of `n` on the unit circle (`n` is the same point as 0, exactly).
fn unit_circle(i: u32, n: u32) -> Vec2 {
    let i = if i == n { 0 } else { i };
    Vec2::from_angle(TAU * i as f32 / n as f32)
}

#[cfg(test)]
mod tests {
    use super::*;

    const WHITE: Vec4 = Vec4::ONE;

    fn triangles(hud: &Hud) -> Vec<[Vec2; 3]> {
        hud.vertices()
            .chunks_exact(3)
            .map(|t| [0, 1, 2].map(|i| Vec2::from(t[i].position)))
            .collect()
    }

    fn area(t: &[Vec2; 3]) -> f32 {
        ((t[1] - t[0]).perp_dot(t[2] - t[0]) / 2.0).abs()
    }

    fn total_area(hud: &Hud) -> f32 {
        triangles(hud).iter().map(area).sum()
    }

    #[test]
    fn a_rect_is_two_triangles_covering_its_corners() {
        let mut hud = Hud::default();
        hud.rect(Vec2::new(10.0, 20.0), Vec2::new(30.0, 5.0), WHITE);
        assert_eq!(hud.triangle_count(), 2);
        assert_eq!(hud.vertices().len(), 6);
        let points: Vec<Vec2> = triangles(&hud).into_iter().flatten().collect();
        let min = points.iter().fold(Vec2::MAX, |m, p| m.min(*p));
        let max = points.iter().fold(Vec2::MIN, |m, p| m.max(*p));
        assert_eq!((min, max), (Vec2::new(10.0, 20.0), Vec2::new(40.0, 25.0)));
        assert!(
            (total_area(&hud) - 150.0).abs() < 1e-3,
            "{}",
            total_area(&hud)
        );
        assert!(hud.vertices().iter().all(|v| v.color == [1.0; 4]));
    }

    #[test]
    fn empty_or_non_finite_elements_draw_nothing() {
        let mut hud = Hud::default();
        hud.rect(Vec2::ZERO, Vec2::new(0.0, 5.0), WHITE);
        hud.rect(Vec2::ZERO, Vec2::new(-3.0, 5.0), WHITE);
        hud.rect(Vec2::new(f32::NAN, 0.0), Vec2::ONE, WHITE);
        hud.line(Vec2::ONE, Vec2::ONE, 2.0, WHITE);
        hud.line(Vec2::ZERO, Vec2::ONE, 0.0, WHITE);
        hud.line(Vec2::ZERO, Vec2::INFINITY, 1.0, WHITE);
        hud.ring(Vec2::ZERO, 0.0, 1.0, WHITE);
        hud.ring(Vec2::ZERO, 5.0, f32::NAN, WHITE);
        hud.disc(Vec2::ZERO, -1.0, WHITE);
        hud.text(Vec2::new(f32::NAN, 0.0), 7.0, "A", WHITE);
        hud.text(Vec2::ZERO, 7.0, "", WHITE);
        hud.text(Vec2::ZERO, 7.0, "   \n ", WHITE);
        assert!(hud.is_empty(), "{} triangles", hud.triangle_count());
    }

    #[test]
    fn a_line_is_an_oriented_quad_of_its_width() {
        let mut hud = Hud::default();
        let (from, to) = (Vec2::new(0.0, 0.0), Vec2::new(30.0, 40.0));
        hud.line(from, to, 4.0, WHITE);
        assert_eq!(hud.triangle_count(), 2);
        // Length 50, width 4.
        assert!(
            (total_area(&hud) - 200.0).abs() < 1e-3,
            "{}",
            total_area(&hud)
        );
        let dir = (to - from).normalize();
        for p in triangles(&hud).into_iter().flatten() {
            let along = (p - from).dot(dir);
            let across = (p - from).perp_dot(dir).abs();
            assert!(
                along.abs() < 1e-4 || (along - 50.0).abs() < 1e-4,
                "corner {p} is not at an end ({along})"
            );
            assert!(
                (across - 2.0).abs() < 1e-4,
                "corner {p} is {across} from the axis"
            );
        }
    }

    #[test]
    fn a_ring_lies_between_its_inner_and_outer_radius() {
        let mut hud = Hud::default();
        let center = Vec2::new(100.0, 50.0);
        hud.ring(center, 20.0, 4.0, WHITE);
        let segments = hud.triangle_count() / 2;
        assert_eq!(segments as u32, circle_segments(22.0));
        assert!(
            segments >= 40,
            "{segments} segments look angular at radius 22"
        );
        for p in triangles(&hud).into_iter().flatten() {
            let r = p.distance(center);
            assert!(
                (r - 18.0).abs() < 1e-3 || (r - 22.0).abs() < 1e-3,
                "vertex at radius {r}"
            );
        }
        // Close to the annulus area π(22² − 18²), below it (the polygon is inscribed).
        let annulus = std::f32::consts::PI * (22.0f32.powi(2) - 18.0f32.powi(2));
        let drawn = total_area(&hud);
        assert!(
            drawn < annulus && drawn > annulus * 0.99,
            "{drawn} vs {annulus}"
        );
    }

    #[test]
    fn a_thick_ring_does_not_turn_inside_out() {
        let mut hud = Hud::default();
        hud.ring(Vec2::ZERO, 2.0, 10.0, WHITE);
        for p in triangles(&hud).into_iter().flatten() {
            let r = p.length();
            assert!(r < 1e-4 || (r - 7.0).abs() < 1e-3, "vertex at radius {r}");
        }
    }

    #[test]
    fn a_disc_is_a_fan_close_to_the_circle_area() {
        let mut hud = Hud::default();
        hud.disc(Vec2::new(5.0, 5.0), 10.0, WHITE);
        assert_eq!(hud.triangle_count() as u32, circle_segments(10.0));
        let circle = std::f32::consts::PI * 100.0;
        let drawn = total_area(&hud);
        assert!(
            drawn < circle && drawn > circle * 0.98,
            "{drawn} vs {circle}"
        );
    }

    #[test]
    fn circle_segments_grow_with_size_within_bounds() {
        assert_eq!(circle_segments(0.5), MIN_SEGMENTS);
        assert_eq!(circle_segments(1e6), MAX_SEGMENTS);
        assert!(circle_segments(10.0) < circle_segments(40.0));
    }

    #[test]
    fn text_size_is_six_font_pixels_a_character_and_eight_a_line_minus_the_gap() {
        assert_eq!(Hud::text_size(7.0, "A"), Vec2::new(5.0, 7.0));
        assert_eq!(Hud::text_size(7.0, "SCORE"), Vec2::new(29.0, 7.0));
        assert_eq!(Hud::text_size(14.0, "12"), Vec2::new(22.0, 14.0));
        assert_eq!(
            Hud::text_size(21.0, "ab\nlonger"),
            Vec2::new(35.0 * 3.0, 45.0)
        );
        assert_eq!(Hud::text_size(7.0, ""), Vec2::ZERO);
        assert_eq!(Hud::text_size(7.0, "\n"), Vec2::new(0.0, 15.0));
        // Non-ASCII characters take one cell each, as the '?' they draw.
        assert_eq!(Hud::text_size(7.0, "é—"), Hud::text_size(7.0, "??"));
    }

    #[test]
    fn the_text_scale_is_rounded_to_whole_pixels() {
        assert_eq!(text_scale(7.0), 1.0);
        assert_eq!(text_scale(3.0), 1.0, "never below one");
        assert_eq!(text_scale(17.0), 2.0);
        assert_eq!(text_scale(18.0), 3.0);
        assert_eq!(text_scale(f32::NAN), 1.0);
        assert_eq!(text_scale(f32::INFINITY), MAX_TEXT_SCALE);
        assert_eq!(Hud::text_size(17.0, "A"), Vec2::new(10.0, 14.0));
    }

    /// Which target pixels (x, y) the text's quads cover at their centres.
    fn covered(hud: &Hud) -> std::collections::BTreeSet<(i32, i32)> {
        let mut set = std::collections::BTreeSet::new();
        for quad in triangles(hud).chunks_exact(2) {
            let points = quad.iter().flatten();
            let min = points.clone().fold(Vec2::MAX, |m, p| m.min(*p));
            let max = points.fold(Vec2::MIN, |m, p| m.max(*p));
            for y in min.y as i32..max.y as i32 {
                for x in min.x as i32..max.x as i32 {
                    assert!(set.insert((x, y)), "pixel ({x}, {y}) covered twice");
                }
            }
        }
        set
    }

    #[test]
    fn text_lights_the_font_pixels_scaled_and_placed() {
        let mut hud = Hud::default();
        let size = hud.text(Vec2::new(10.2, 19.7), 14.0, "1?", WHITE);
        assert_eq!(size, Hud::text_size(14.0, "1?"));
        let lit = covered(&hud);
        let mut expected = std::collections::BTreeSet::new();
        for (i, c) in ['1', '?'].into_iter().enumerate() {
            for fy in 0..GLYPH_HEIGHT {
                for fx in 0..GLYPH_WIDTH {
                    if font::is_lit(c, fx, fy) {
                        for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                            let x = 10 + i as i32 * 12 + fx as i32 * 2 + dx;
                            let y = 20 + fy as i32 * 2 + dy;
                            expected.insert((x, y));
                        }
                    }
                }
            }
        }
        assert_eq!(lit, expected);
    }

    #[test]
    fn unknown_characters_draw_as_question_marks() {
        let mut unknown = Hud::default();
        unknown.text(Vec2::ZERO, 7.0, "é\t\u{1f600}", WHITE);
        let mut question = Hud::default();
        question.text(Vec2::ZERO, 7.0, "???", WHITE);
        assert!(!unknown.is_empty());
        assert_eq!(unknown.vertices(), question.vertices());
    }

    #[test]
    fn a_newline_starts_the_next_line_eight_font_pixels_down() {
        let mut two_lines = Hud::default();
        two_lines.text(Vec2::ZERO, 7.0, "A\nB", WHITE);
        let mut b_alone = Hud::default();
        b_alone.text(Vec2::new(0.0, 8.0), 7.0, "B", WHITE);
        let mut a_alone = Hud::default();
        a_alone.text(Vec2::ZERO, 7.0, "A", WHITE);
        let joined: Vec<HudVertex> = [a_alone.vertices(), b_alone.vertices()].concat();
        assert_eq!(two_lines.vertices(), joined.as_slice());
    }

    #[test]
    fn each_row_run_of_lit_pixels_is_one_quad() {
        let mut hud = Hud::default();
        // 'T': a full top bar, then the stem on each of the 6 rows below.
        hud.text(Vec2::ZERO, 7.0, "T", WHITE);
        assert_eq!(hud.triangle_count(), 7 * 2);
    }

    #[test]
    fn clear_empties_the_list_and_keeps_its_memory() {
        let mut hud = Hud::default();
        assert!(hud.is_empty());
        hud.text(Vec2::ZERO, 14.0, "SCORE 1234", WHITE);
        hud.ring(Vec2::splat(50.0), 30.0, 2.0, WHITE);
        assert!(!hud.is_empty());
        let capacity = hud.vertices.capacity();
        hud.clear();
        assert!(hud.is_empty());
        assert_eq!(hud.triangle_count(), 0);
        assert_eq!(
            hud.vertices.capacity(),
            capacity,
            "clear keeps the allocation"
        );
        hud.text(Vec2::ZERO, 14.0, "SCORE 1234", WHITE);
        hud.ring(Vec2::splat(50.0), 30.0, 2.0, WHITE);
        assert_eq!(
            hud.vertices.capacity(),
            capacity,
            "a same-sized frame allocates nothing"
        );
    }

    #[test]
    fn colours_are_passed_through_unchanged() {
        let mut hud = Hud::default();
        let c = Vec4::new(0.25, 0.5, 0.75, 0.5);
        hud.disc(Vec2::splat(10.0), 4.0, c);
        assert!(hud.vertices().iter().all(|v| v.color == c.to_array()));
    }
}
