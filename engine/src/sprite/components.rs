//! Sprite data: the [`Sprite`] billboard and its optional [`SpriteAnimation`].
use crate::assets::{Handle, TextureData};
use crate::frame::Visibility;
use crate::transform::Transform;
use bevy_ecs::prelude::*;
use glam::{Vec2, Vec4};

/// How a sprite's colour combines with what is behind it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum SpriteBlend {
    /// `src × a + dst × (1 − a)`: smoke, dust, decals. Sorted back to front.
    #[default]
    Alpha,
    /// `src × a + dst`: fire, glows, sparks. Order-independent, so never sorted.
    Additive,
}

/// A rectangle of texture coordinates: `min` is the top-left corner of the region in the
/// image (u right, v down, both 0..1), `max` the bottom-right.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UvRect {
    /// Top-left corner.
    pub min: Vec2,
    /// Bottom-right corner.
    pub max: Vec2,
}

impl Default for UvRect {
    fn default() -> Self {
        Self::FULL
    }
}

impl UvRect {
    /// The whole texture.
    pub const FULL: Self = Self {
        min: Vec2::ZERO,
        max: Vec2::ONE,
    };

    /// Cell `frame` of a sheet of `columns × rows` equal cells, numbered row by row from the
    /// top-left. A frame past the last cell wraps; a sheet with no cells is the whole texture.
    pub fn sheet_cell(columns: u32, rows: u32, frame: u32) -> Self {
        let cells = columns.saturating_mul(rows);
        if cells == 0 {
            return Self::FULL;
        }
        let frame = frame % cells;
        let size = Vec2::new(1.0 / columns as f32, 1.0 / rows as f32);
        let min = Vec2::new((frame % columns) as f32, (frame / columns) as f32) * size;
        Self {
            min,
            max: min + size,
        }
    }

    /// As `[min.x, min.y, max.x, max.y]`, the layout of the sprite instance data.
    pub fn to_array(self) -> [f32; 4] {
        [self.min.x, self.min.y, self.max.x, self.max.y]
    }
}

/// A camera-facing quad centred on the entity's [`GlobalTransform`](crate::transform::GlobalTransform)
/// translation (its rotation and scale are ignored: the quad always faces the camera).
///
/// Written by game code and scene spawning (and its `uv_rect` by [`animate_sprites`] when
/// the entity has a [`SpriteAnimation`]); read each frame by
/// [`extract_sprites`](super::extract_sprites) in `Render`. Entities whose [`Visibility`] is
/// `Hidden` are not drawn.
///
/// [`animate_sprites`]: super::animate_sprites
#[derive(Component, Debug, Clone, Copy, PartialEq)]
#[require(Transform, Visibility)]
pub struct Sprite {
    /// Width and height in world units.
    pub size: Vec2,
    /// Linear RGBA multiplied with the texture; alpha scales the coverage.
    pub color: Vec4,
    /// The image (sRGB colour with alpha); `None`: a plain quad of `color`.
    pub texture: Option<Handle<TextureData>>,
    /// The region of `texture` shown (a sheet cell, or [`UvRect::FULL`]).
    pub uv_rect: UvRect,
    /// Alpha or additive.
    pub blend: SpriteBlend,
    /// Rotation in the screen plane, radians, counter-clockwise as seen by the camera.
    pub rotation_radians: f32,
}

impl Default for Sprite {
    fn default() -> Self {
        Self {
            size: Vec2::ONE,
            color: Vec4::ONE,
            texture: None,
            uv_rect: UvRect::FULL,
            blend: SpriteBlend::Alpha,
            rotation_radians: 0.0,
        }
    }
}

impl Sprite {
    /// A square sprite of `size` world units showing all of `texture`.
    pub fn from_texture(texture: Handle<TextureData>, size: f32) -> Self {
        Self {
            size: Vec2::splat(size),
            texture: Some(texture),
            ..Self::default()
        }
    }

    /// With this colour (linear RGBA).
    pub fn with_color(mut self, color: Vec4) -> Self {
        self.color = color;
        self
    }

    /// With this blend mode.
    pub fn with_blend(mut self, blend: SpriteBlend) -> Self {
        self.blend = blend;
        self
    }
}

/// What an animation does after its last frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum AnimationMode {
    /// Starts again at the first frame.
    #[default]
    Loop,
    /// Stays on the last frame and reports [`SpriteAnimation::is_finished`].
    Once,
}

/// Plays frames of a sprite sheet on the entity's [`Sprite`]: `count` cells of a
/// `columns × rows` sheet starting at cell `first`, each shown for `frame_duration_secs`.
///
/// Written by game code or scene spawning; advanced each frame by
/// [`animate_sprites`](super::animate_sprites) in `Update`, which also writes the
/// [`Sprite::uv_rect`] and, for a finished `Once` animation with `despawn_when_finished`,
/// despawns the entity.
#[derive(Component, Debug, Clone, Copy, PartialEq)]
#[require(Sprite)]
pub struct SpriteAnimation {
    /// Cells across the sheet.
    pub columns: u32,
    /// Cells down the sheet.
    pub rows: u32,
    /// The first cell played (row by row from the top-left).
    pub first: u32,
    /// How many cells are played (at least one is).
    pub count: u32,
    /// How long each frame shows, seconds; zero or less (or not finite) shows the first frame
    /// only, and a `Once` animation is finished at once.
    pub frame_duration_secs: f32,
    /// Loop, or play once.
    pub mode: AnimationMode,
    /// Despawn the entity when a `Once` animation has finished.
    pub despawn_when_finished: bool,
    /// Seconds played so far.
    elapsed_secs: f32,
}

impl SpriteAnimation {
    /// A looping animation over cells `first .. first + count` of a `columns × rows` sheet.
    pub fn new(columns: u32, rows: u32, first: u32, count: u32, frame_duration_secs: f32) -> Self {
        Self {
            columns,
            rows,
            first,
            count,
            frame_duration_secs,
            mode: AnimationMode::Loop,
            despawn_when_finished: false,
            elapsed_secs: 0.0,
        }
    }

    /// Every cell of a `columns × rows` sheet, in order.
    pub fn whole_sheet(columns: u32, rows: u32, frame_duration_secs: f32) -> Self {
        Self::new(
            columns,
            rows,
            0,
            columns.saturating_mul(rows),
            frame_duration_secs,
        )
    }

    /// Played once, ending on its last frame.
    pub fn once(mut self) -> Self {
        self.mode = AnimationMode::Once;
        self
    }

    /// Played once; the entity is despawned when it has finished.
    pub fn once_then_despawn(mut self) -> Self {
        self.mode = AnimationMode::Once;
        self.despawn_when_finished = true;
        self
    }

    /// Seconds played so far.
    pub fn elapsed_secs(&self) -> f32 {
        self.elapsed_secs
    }

    /// Plays `dt` seconds more (a negative or non-finite `dt` is ignored).
    pub fn advance(&mut self, dt_secs: f32) {
        if dt_secs.is_finite() && dt_secs > 0.0 {
            self.elapsed_secs += dt_secs;
        }
    }

    /// The frames played, at least 1.
    fn frames(&self) -> u32 {
        self.count.max(1)
    }

    /// The sheet cell shown `elapsed_secs` after the start.
    pub fn cell_at(&self, elapsed_secs: f32) -> u32 {
        let d = self.frame_duration_secs;
        let step = if d.is_finite() && d > 0.0 && elapsed_secs.is_finite() {
            // Float to int casts saturate: a huge time is a huge step, never UB.
            (elapsed_secs.max(0.0) / d).floor() as u64
        } else {
            0
        };
        let frames = u64::from(self.frames());
        let offset = match self.mode {
            AnimationMode::Loop => step % frames,
            AnimationMode::Once => step.min(frames - 1),
        };
        self.first.saturating_add(offset as u32)
    }

    /// The sheet cell shown now.
    pub fn current_cell(&self) -> u32 {
        self.cell_at(self.elapsed_secs)
    }

    /// The region of the sheet shown now.
    pub fn current_uv(&self) -> UvRect {
        UvRect::sheet_cell(self.columns, self.rows, self.current_cell())
    }

    /// Whether a `Once` animation has shown its last frame for its whole duration. A looping
    /// animation never finishes.
    pub fn is_finished(&self) -> bool {
        match self.mode {
            AnimationMode::Loop => false,
            AnimationMode::Once => {
                let d = self.frame_duration_secs;
                !(d.is_finite() && d > 0.0) || self.elapsed_secs >= d * self.frames() as f32
            }
        }
    }
}
