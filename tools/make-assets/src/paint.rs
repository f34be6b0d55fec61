//! Small drawing helpers on an `image::RgbaImage`: rectangles, circles, rings, thick lines and
//! 5×7 pixel text. Coordinates are image pixels, `y` down.

use glam::Vec3;
use image::{Rgba, RgbaImage};

pub type Color = [u8; 4];

pub const BLACK: Color = [0, 0, 0, 255];

pub fn rgb(r: u8, g: u8, b: u8) -> Color {
    [r, g, b, 255]
}

/// Scales a colour's RGB by `f` (clamped).
pub fn shade(c: Color, f: f32) -> Color {
    let s = |v: u8| (v as f32 * f).clamp(0.0, 255.0) as u8;
    [s(c[0]), s(c[1]), s(c[2]), c[3]]
}

pub fn mix(a: Color, b: Color, t: f32) -> Color {
    let t = t.clamp(0.0, 1.0);
    let m = |x: u8, y: u8| (x as f32 + (y as f32 - x as f32) * t).round() as u8;
    [m(a[0], b[0]), m(a[1], b[1]), m(a[2], b[2]), 255]
}

#[derive(Debug)]
pub struct Canvas {
    pub image: RgbaImage,
}

impl Canvas {
    pub fn new(size: u32, fill: Color) -> Self {
        Self {
            image: RgbaImage::from_pixel(size, size, Rgba(fill)),
        }
    }

    fn clip(&self, x0: f32, y0: f32, x1: f32, y1: f32) -> (u32, u32, u32, u32) {
        let w = self.image.width() as f32;
        let h = self.image.height() as f32;
        (
            x0.floor().clamp(0.0, w) as u32,
            y0.floor().clamp(0.0, h) as u32,
            x1.ceil().clamp(0.0, w) as u32,
            y1.ceil().clamp(0.0, h) as u32,
        )
    }

    /// Calls `f(x, y, pixel)` for every pixel whose centre lies in the rectangle.
    pub fn each(
        &mut self,
        x: f32,
        y: f32,
        w: f32,
        h: f32,
        mut f: impl FnMut(f32, f32, &mut Color),
    ) {
        let (x0, y0, x1, y1) = self.clip(x, y, x + w, y + h);
        for py in y0..y1 {
            for px in x0..x1 {
                let (cx, cy) = (px as f32 + 0.5, py as f32 + 0.5);
                if cx >= x && cx < x + w && cy >= y && cy < y + h {
                    let p = self.image.get_pixel_mut(px, py);
                    f(cx, cy, &mut p.0);
                }
            }
        }
    }

    pub fn rect(&mut self, x: f32, y: f32, w: f32, h: f32, c: Color) {
        self.each(x, y, w, h, |_, _, p| *p = c);
    }

    pub fn outline(&mut self, x: f32, y: f32, w: f32, h: f32, t: f32, c: Color) {
        self.rect(x, y, w, t, c);
        self.rect(x, y + h - t, w, t, c);
        self.rect(x, y, t, h, c);
        self.rect(x + w - t, y, t, h, c);
    }

    /// A filled ring between radii `r0` and `r1` (`r0` = 0 gives a disc).
    pub fn ring(&mut self, cx: f32, cy: f32, r0: f32, r1: f32, c: Color) {
        self.each(cx - r1, cy - r1, 2.0 * r1, 2.0 * r1, |x, y, p| {
            let d = ((x - cx).powi(2) + (y - cy).powi(2)).sqrt();
            if d >= r0 && d <= r1 {
                *p = c;
            }
        });
    }

    pub fn disc(&mut self, cx: f32, cy: f32, r: f32, c: Color) {
        self.ring(cx, cy, 0.0, r, c);
    }

    pub fn line(&mut self, x0: f32, y0: f32, x1: f32, y1: f32, t: f32, c: Color) {
        let r = t * 0.5;
        let (dx, dy) = (x1 - x0, y1 - y0);
        let len2 = (dx * dx + dy * dy).max(1e-6);
        self.each(
            x0.min(x1) - r,
            y0.min(y1) - r,
            (x1 - x0).abs() + t,
            (y1 - y0).abs() + t,
            |x, y, p| {
                let s = (((x - x0) * dx + (y - y0) * dy) / len2).clamp(0.0, 1.0);
                let (ex, ey) = (x0 + s * dx - x, y0 + s * dy - y);
                if ex * ex + ey * ey <= r * r {
                    *p = c;
                }
            },
        );
    }

    /// 5×7 pixel text, each font pixel `scale` image pixels, 1 font pixel between letters.
    pub fn text(&mut self, x: f32, y: f32, scale: f32, text: &str, c: Color) {
        let mut pen = x;
        for ch in text.chars() {
            if let Some(rows) = glyph(ch) {
                for (row, bits) in rows.iter().enumerate() {
                    for (col, bit) in bits.bytes().enumerate() {
                        if bit == b'#' {
                            self.rect(
                                pen + col as f32 * scale,
                                y + row as f32 * scale,
                                scale,
                                scale,
                                c,
                            );
                        }
                    }
                }
            }
            pen += 6.0 * scale;
        }
    }

    /// Width in pixels of `text` drawn at `scale`.
    pub fn text_width(text: &str, scale: f32) -> f32 {
        (text.chars().count() as f32 * 6.0 - 1.0) * scale
    }
}

fn glyph(c: char) -> Option<[&'static str; 7]> {
    Some(match c.to_ascii_uppercase() {
        '0' => [
            " ### ", "#   #", "#  ##", "# # #", "##  #", "#   #", " ### ",
        ],
        '1' => [
            "  #  ", " ##  ", "  #  ", "  #  ", "  #  ", "  #  ", " ### ",
        ],
        '2' => [
            " ### ", "#   #", "    #", "   # ", "  #  ", " #   ", "#####",
        ],
        '3' => [
            "#####", "   # ", "  #  ", "   # ", "    #", "#   #", " ### ",
        ],
        '4' => [
            "   # ", "  ## ", " # # ", "#  # ", "#####", "   # ", "   # ",
        ],
        '5' => [
            "#####", "#    ", "#### ", "    #", "    #", "#   #", " ### ",
        ],
        '6' => [
            "  ## ", " #   ", "#    ", "#### ", "#   #", "#   #", " ### ",
        ],
        '7' => [
            "#####", "    #", "   # ", "  #  ", " #   ", " #   ", " #   ",
        ],
        '8' => [
            " ### ", "#   #", "#   #", " ### ", "#   #", "#   #", " ### ",
        ],
        '9' => [
            " ### ", "#   #", "#   #", " ####", "    #", "   # ", " ##  ",
        ],
        'A' => [
            " ### ", "#   #", "#   #", "#####", "#   #", "#   #", "#   #",
        ],
        'B' => [
            "#### ", "#   #", "#   #", "#### ", "#   #", "#   #", "#### ",
        ],
        'C' => [
            " ### ", "#   #", "#    ", "#    ", "#    ", "#   #", " ### ",
        ],
        'D' => [
            "#### ", "#   #", "#   #", "#   #", "#   #", "#   #", "#### ",
        ],
        'E' => [
            "#####", "#    ", "#    ", "#### ", "#    ", "#    ", "#####",
        ],
        'F' => [
            "#####", "#    ", "#    ", "#### ", "#    ", "#    ", "#    ",
        ],
        'G' => [
            " ### ", "#   #", "#    ", "# ###", "#   #", "#   #", " ####",
        ],
        'H' => [
            "#   #", "#   #", "#   #", "#####", "#   #", "#   #", "#   #",
        ],
        'I' => [
            " ### ", "  #  ", "  #  ", "  #  ", "  #  ", "  #  ", " ### ",
        ],
        'K' => [
            "#   #", "#  # ", "# #  ", "##   ", "# #  ", "#  # ", "#   #",
        ],
        'L' => [
            "#    ", "#    ", "#    ", "#    ", "#    ", "#    ", "#####",
        ],
        'M' => [
            "#   #", "## ##", "# # #", "# # #", "#   #", "#   #", "#   #",
        ],
        'N' => [
            "#   #", "#   #", "##  #", "# # #", "#  ##", "#   #", "#   #",
        ],
        'O' => [
            " ### ", "#   #", "#   #", "#   #", "#   #", "#   #", " ### ",
        ],
        'P' => [
            "#### ", "#   #", "#   #", "#### ", "#    ", "#    ", "#    ",
        ],
        'R' => [
            "#### ", "#   #", "#   #", "#### ", "# #  ", "#  # ", "#   #",
        ],
        'S' => [
            " ####", "#    ", "#    ", " ### ", "    #", "    #", "#### ",
        ],
        'T' => [
            "#####", "  #  ", "  #  ", "  #  ", "  #  ", "  #  ", "  #  ",
        ],
        'U' => [
            "#   #", "#   #", "#   #", "#   #", "#   #", "#   #", " ### ",
        ],
        'V' => [
            "#   #", "#   #", "#   #", "#   #", "#   #", " # # ", "  #  ",
        ],
        'W' => [
            "#   #", "#   #", "#   #", "# # #", "# # #", "# # #", " # # ",
        ],
        'X' => [
            "#   #", "#   #", " # # ", "  #  ", " # # ", "#   #", "#   #",
        ],
        'Y' => [
            "#   #", "#   #", " # # ", "  #  ", "  #  ", "  #  ", "  #  ",
        ],
        '-' => [
            "     ", "     ", "     ", "#####", "     ", "     ", "     ",
        ],
        ':' => [
            "     ", "  #  ", "     ", "     ", "     ", "  #  ", "     ",
        ],
        '.' => [
            "     ", "     ", "     ", "     ", "     ", "     ", "  #  ",
        ],
        '%' => [
            "##   ", "##  #", "   # ", "  #  ", " #   ", "#  ##", "   ##",
        ],
        _ => return None,
    })
}

/// The texel of a tangent-space normal (the engine's encoding, `n × 127 + 128`).
pub fn encode_normal(n: Vec3) -> Color {
    let n = n.normalize_or(Vec3::Z);
    let e = |c: f32| (c * 127.0 + 128.0).round().clamp(0.0, 255.0) as u8;
    [e(n.x), e(n.y), e(n.z), 255]
}

/// A tangent-space normal map from a height map (red channel, 255 high; rows top to bottom) by
/// central differences, clamped at the image edges: `n = normalize(-k·∂h/∂x, -k·∂h/∂y_up, 1)`
/// with `k = slope` (a full-range step across one texel is a slope of `slope`), x along +u, y
/// towards the top of the image, as the engine's shader reads it.
pub fn normal_map(height: &RgbaImage, slope: f32) -> RgbaImage {
    let (w, h) = height.dimensions();
    let at = |x: i64, y: i64| -> f32 {
        let x = x.clamp(0, i64::from(w) - 1) as u32;
        let y = y.clamp(0, i64::from(h) - 1) as u32;
        f32::from(height.get_pixel(x, y).0[0]) / 255.0
    };
    RgbaImage::from_fn(w, h, |x, y| {
        let (x, y) = (i64::from(x), i64::from(y));
        let dx = (at(x + 1, y) - at(x - 1, y)) * 0.5;
        let dy_up = (at(x, y - 1) - at(x, y + 1)) * 0.5;
        Rgba(encode_normal(Vec3::new(-slope * dx, -slope * dy_up, 1.0)))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_ridge_leans_its_sides_away_from_its_top() {
        let mut c = Canvas::new(16, rgb(0, 0, 0));
        c.rect(6.0, 0.0, 4.0, 16.0, rgb(255, 255, 255));
        let n = normal_map(&c.image, 2.0);
        let left = n.get_pixel(5, 8).0;
        let right = n.get_pixel(10, 8).0;
        let flat = n.get_pixel(1, 8).0;
        assert!(left[0] < 128 && right[0] > 128, "{left:?} {right:?}");
        assert_eq!(flat, [128, 128, 255, 255]);
        assert_eq!(left[1], 128, "no slope along y");
    }
}
