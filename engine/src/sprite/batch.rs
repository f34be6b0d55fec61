//! The sprite draw list: instance data ready for upload, alpha-blended instances sorted back to
//! front, grouped into draws. No wgpu here: this part builds and is benchmarked without the
//! `render` feature.
use super::components::SpriteBlend;
use crate::assets::{Handle, TextureData};
use bevy_ecs::prelude::*;
use glam::{Mat4, Vec3};
use std::ops::Range;

/// One sprite as the sprite vertex shader reads it (vertex buffer, step mode `Instance`; the
/// shader expands it into a camera-facing quad). Same field order as `SpriteIn` in
/// `shaders/sprite.wgsl`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub struct SpriteInstance {
    /// Centre, world space.
    pub position: [f32; 3],
    /// Rotation in the screen plane, radians.
    pub rotation: f32,
    /// Width and height, world units.
    pub size: [f32; 2],
    /// Texture region: `[min.u, min.v, max.u, max.v]`.
    pub uv_rect: [f32; 4],
    /// Linear RGBA.
    pub color: [f32; 4],
}

const _: () = assert!(size_of::<SpriteInstance>() == 56);

/// One instanced draw of the sprite pass: instances sharing a texture and a blend mode.
#[derive(Debug, Clone, PartialEq)]
pub struct SpriteDraw {
    /// The texture sampled; `None`: white (the colour alone).
    pub texture: Option<Handle<TextureData>>,
    /// The blend mode.
    pub blend: SpriteBlend,
    /// The instances' range in [`SpriteBatches::instances`].
    pub instances: Range<u32>,
}

/// This frame's sprites and particles, ready to draw. Written by
/// [`extract_sprites`](super::extract_sprites) in `Render` (after the camera views of
/// `PostUpdate`); read by the renderer's sprite pass. Its buffers keep their capacity from
/// frame to frame.
///
/// Draw order: first every alpha-blended instance, back to front by view depth (one draw per
/// run of instances with the same texture: where sorting interleaves two textures the run
/// breaks, so a scene mixing textures at mixed depths costs more draws); then the additive
/// instances, one draw per texture, unsorted (adding is order-independent). Additive sprites
/// therefore always add on top of alpha ones.
#[derive(Resource, Debug, Default)]
pub struct SpriteBatches {
    /// Every instance, draw after draw.
    pub instances: Vec<SpriteInstance>,
    /// The draws, in order.
    pub draws: Vec<SpriteDraw>,
    /// Textures seen this frame (slot → handle).
    textures: Vec<Option<Handle<TextureData>>>,
    /// Alpha instances as pushed, and each one's texture slot.
    alpha: Vec<SpriteInstance>,
    alpha_slots: Vec<u32>,
    /// Sort keys: inverted view depth in the high half, push order in the low half.
    keys: Vec<u64>,
    /// Additive instances per texture slot.
    additive: Vec<Vec<SpriteInstance>>,
}

impl SpriteBatches {
    /// Starts a frame: forgets the last one's sprites, keeps the memory.
    pub fn clear(&mut self) {
        self.instances.clear();
        self.draws.clear();
        self.textures.clear();
        self.alpha.clear();
        self.alpha_slots.clear();
        self.keys.clear();
        for bucket in &mut self.additive {
            bucket.clear();
        }
    }

    fn slot(&mut self, texture: Option<Handle<TextureData>>) -> u32 {
        match self.textures.iter().position(|t| *t == texture) {
            Some(i) => i as u32,
            None => {
                self.textures.push(texture);
                (self.textures.len() - 1) as u32
            }
        }
    }

    /// Adds one sprite to this frame.
    pub fn push(
        &mut self,
        texture: Option<Handle<TextureData>>,
        blend: SpriteBlend,
        instance: SpriteInstance,
    ) {
        self.staging(texture, blend, |out| out.push(instance));
    }

    /// Lets `write` append instances sharing `texture` and `blend` (an emitter's particles)
    /// straight into the frame's staging, without a copy.
    pub fn staging(
        &mut self,
        texture: Option<Handle<TextureData>>,
        blend: SpriteBlend,
        write: impl FnOnce(&mut Vec<SpriteInstance>),
    ) {
        let slot = self.slot(texture);
        match blend {
            SpriteBlend::Alpha => {
                write(&mut self.alpha);
                self.alpha_slots.resize(self.alpha.len(), slot);
            }
            SpriteBlend::Additive => {
                let i = slot as usize;
                if self.additive.len() <= i {
                    self.additive.resize_with(i + 1, Vec::new);
                }
                if let Some(bucket) = self.additive.get_mut(i) {
                    write(bucket);
                }
            }
        }
    }

    /// Sorts the alpha instances back to front as seen through `view_from_world` (larger view
    /// depth, +Z forward, first; equal depths keep push order) and lays out
    /// [`Self::instances`] and [`Self::draws`].
    pub fn finish(&mut self, view_from_world: Mat4) {
        self.instances.clear();
        self.draws.clear();
        // View depth is the third row of view_from_world applied to the position.
        let row = view_from_world.row(2);
        let (axis, offset) = (Vec3::new(row.x, row.y, row.z), row.w);
        self.keys.clear();
        self.keys
            .extend(self.alpha.iter().enumerate().map(|(i, s)| {
                let depth = axis.dot(Vec3::from_array(s.position)) + offset;
                (u64::from(!ordered_bits(depth)) << 32) | i as u64
            }));
        self.keys.sort_unstable();
        self.instances.reserve(self.alpha.len());
        let mut run: Option<(u32, u32)> = None; // (slot, start)
        for &key in &self.keys {
            let i = (key & 0xffff_ffff) as usize;
            let (Some(&instance), Some(&slot)) = (self.alpha.get(i), self.alpha_slots.get(i))
            else {
                continue;
            };
            let at = self.instances.len() as u32;
            match run {
                Some((s, _)) if s == slot => {}
                Some((s, start)) => {
                    self.draws.push(SpriteDraw {
                        texture: self.textures.get(s as usize).copied().flatten(),
                        blend: SpriteBlend::Alpha,
                        instances: start..at,
                    });
                    run = Some((slot, at));
                }
                None => run = Some((slot, at)),
            }
            self.instances.push(instance);
        }
        if let Some((s, start)) = run {
            self.draws.push(SpriteDraw {
                texture: self.textures.get(s as usize).copied().flatten(),
                blend: SpriteBlend::Alpha,
                instances: start..self.instances.len() as u32,
            });
        }
        for (slot, bucket) in self.additive.iter().enumerate() {
            if bucket.is_empty() {
                continue;
            }
            let start = self.instances.len() as u32;
            self.instances.extend_from_slice(bucket);
            self.draws.push(SpriteDraw {
                texture: self.textures.get(slot).copied().flatten(),
                blend: SpriteBlend::Additive,
                instances: start..self.instances.len() as u32,
            });
        }
    }

    /// The textures drawn this frame.
    pub fn textures(&self) -> impl Iterator<Item = Handle<TextureData>> + '_ {
        self.draws.iter().filter_map(|d| d.texture)
    }
}

/// `f32` bits that sort like the numbers (NaN after +inf).
#[inline]
fn ordered_bits(v: f32) -> u32 {
    let b = v.to_bits();
    if b & 0x8000_0000 != 0 {
        !b
    } else {
        b | 0x8000_0000
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::assets::Assets;

    fn at(z: f32, tag: f32) -> SpriteInstance {
        SpriteInstance {
            position: [0.0, 0.0, z],
            color: [tag, 0.0, 0.0, 1.0],
            ..SpriteInstance::default()
        }
    }

    #[test]
    fn alpha_sprites_are_sorted_back_to_front_whatever_the_push_order() {
        let mut b = SpriteBatches::default();
        for (z, tag) in [(5.0, 1.0), (20.0, 2.0), (-3.0, 3.0), (10.0, 4.0)] {
            b.push(None, SpriteBlend::Alpha, at(z, tag));
        }
        b.finish(Mat4::IDENTITY);
        let order: Vec<f32> = b.instances.iter().map(|s| s.color[0]).collect();
        assert_eq!(order, [2.0, 4.0, 1.0, 3.0], "farthest first");
        assert_eq!(b.draws.len(), 1, "one texture, one draw: {:?}", b.draws);
    }

    #[test]
    fn depth_is_measured_along_the_view_direction() {
        // A camera at z = 10 looking back along -Z (yaw 180°): z = 0 is farther than z = 8.
        let world_from_view = Mat4::from_rotation_translation(
            glam::Quat::from_rotation_y(std::f32::consts::PI),
            Vec3::new(0.0, 0.0, 10.0),
        );
        let mut b = SpriteBatches::default();
        b.push(None, SpriteBlend::Alpha, at(8.0, 1.0));
        b.push(None, SpriteBlend::Alpha, at(0.0, 2.0));
        b.finish(world_from_view.inverse());
        let order: Vec<f32> = b.instances.iter().map(|s| s.color[0]).collect();
        assert_eq!(order, [2.0, 1.0]);
    }

    #[test]
    fn interleaved_textures_split_runs_and_additive_groups_by_texture() {
        let mut assets = Assets::<TextureData>::default();
        let t1 = assets.add(TextureData::solid(
            [255; 4],
            crate::assets::ColorSpace::Srgb,
        ));
        let t2 = assets.add(TextureData::solid(
            [255; 4],
            crate::assets::ColorSpace::Srgb,
        ));
        let mut b = SpriteBatches::default();
        b.push(Some(t1), SpriteBlend::Alpha, at(3.0, 1.0));
        b.push(Some(t2), SpriteBlend::Alpha, at(2.0, 2.0));
        b.push(Some(t1), SpriteBlend::Alpha, at(1.0, 3.0));
        for z in [9.0, 1.0, 5.0] {
            b.push(Some(t2), SpriteBlend::Additive, at(z, 9.0));
        }
        b.push(None, SpriteBlend::Additive, at(0.0, 8.0));
        b.finish(Mat4::IDENTITY);
        let kinds: Vec<_> = b
            .draws
            .iter()
            .map(|d| (d.texture, d.blend, d.instances.len()))
            .collect();
        assert_eq!(
            kinds,
            [
                (Some(t1), SpriteBlend::Alpha, 1),
                (Some(t2), SpriteBlend::Alpha, 1),
                (Some(t1), SpriteBlend::Alpha, 1),
                (Some(t2), SpriteBlend::Additive, 3),
                (None, SpriteBlend::Additive, 1),
            ],
            "alpha runs break where textures interleave; additive is one draw per texture"
        );
        assert_eq!(b.instances.len(), 7);
        b.clear();
        b.finish(Mat4::IDENTITY);
        assert!(
            b.draws.is_empty() && b.instances.is_empty(),
            "clear empties the frame"
        );
    }

    #[test]
    fn ordered_bits_sort_like_floats() {
        let v = [-1e9f32, -2.0, -0.5, 0.0, 0.25, 3.0, 1e9];
        for w in v.windows(2) {
            assert!(ordered_bits(w[0]) < ordered_bits(w[1]), "{w:?}");
        }
    }
}
