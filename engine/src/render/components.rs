//! Components the game puts on drawable entities, and the one extraction keeps on them
//! ([`DrawGroupCache`]).
use crate::assets::{Handle, MeshData, TextureData};
use bevy_ecs::component::Component;
use glam::Vec3;

/// The geometry an entity draws: a mesh in [`Assets<MeshData>`](crate::assets::Assets), and
/// optionally one of its submeshes (one entity per submesh when a mesh has several materials).
///
/// Written by game code; read by [`extract_render_batches`](super::extract_render_batches).
#[derive(Component, Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[require(
    Material,
    crate::frame::Visibility,
    crate::transform::Transform,
    DrawGroupCache
)]
pub struct Mesh {
    /// The mesh data.
    pub mesh: Handle<MeshData>,
    /// The submesh to draw (an index into [`MeshData::submeshes`]); `None` draws every index.
    pub submesh: Option<u32>,
}

impl Mesh {
    /// Draws the whole mesh.
    pub fn new(mesh: Handle<MeshData>) -> Self {
        Self {
            mesh,
            submesh: None,
        }
    }

    /// Draws one submesh.
    pub fn with_submesh(mesh: Handle<MeshData>, submesh: u32) -> Self {
        Self {
            mesh,
            submesh: Some(submesh),
        }
    }
}

/// The batch group an entity's drawable fell into at its last extraction, kept on the entity
/// (a component every [`Mesh`] requires) so that while its `Mesh` and `Material` stay
/// unchanged a frame finds its group without reading its material or building its key.
/// Written by [`extract_render_batches`] alone, without change detection; there is nothing to
/// set. It names a group only of the [`RenderBatches`] whose epoch it carries, and only while
/// the group's layer and winding are still the entity's; a default one names none.
///
/// [`extract_render_batches`]: super::extract_render_batches
/// [`RenderBatches`]: super::RenderBatches
#[derive(Component, Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct DrawGroupCache {
    /// The [`RenderBatches::epoch`](super::RenderBatches::epoch) the group index belongs to;
    /// 0: none.
    pub(super) epoch: u32,
    /// The index of the group in the frame's groups.
    pub(super) group: u32,
}

/// The seed's Phong material: three textures, three colours and the weights of the four terms,
/// plus an optional tangent-space normal map that bends the normal `n` used by every term,
/// `c_d·mat_d·sat(n·l)·light + c_s·mat_s·sat(r·v)^s·light + c_a·mat_d·ambient + c_g·mat_glow`
/// with `mat_d = diffuse_color·diffuse_map`, `mat_s = specular_color·specular_map` and
/// `mat_glow = glow_color·glow_map` (the MTL's `Kd`, `Ks`, `Ke` times `map_Kd`, `map_Ks`,
/// `map_Ke`).
///
/// A missing texture samples white, so the colour alone decides. The default colours are white
/// diffuse, black specular and black glow: a material with no textures and default colours is
/// matte white. [`Material::from_textures`] sets the specular and glow colours to white for the
/// maps it is given; [`Material::from_imported`] takes an MTL material's factors.
///
/// Entities with equal materials (same textures, same constants) are drawn in one instanced
/// call per mesh. Changing any field at any rate is cheap: the renderer shares one texture bind
/// group per set of textures and rewrites the constants in place every frame.
///
/// Written by game code (and scene loading); read every frame by
/// [`extract_render_batches`](super::extract_render_batches).
#[derive(Component, Debug, Clone, Copy, PartialEq)]
pub struct Material {
    /// Diffuse colour (`mat_d`), sRGB.
    pub diffuse: Option<Handle<TextureData>>,
    /// Specular colour (`mat_s`), linear.
    pub specular: Option<Handle<TextureData>>,
    /// Self-emission (`mat_glow`), sRGB.
    pub glow: Option<Handle<TextureData>>,
    /// Tangent-space normal map, linear ([`TextureRole::Normal`](crate::assets::TextureRole));
    /// `None` samples a flat normal, so the geometric normal is used.
    pub normal: Option<Handle<TextureData>>,
    /// How strongly [`Self::normal`] bends the normal (the MTL's `-bm`): scales the map's
    /// tangential part; 1 as painted, 0 flat.
    pub normal_strength: f32,
    /// Weight of the diffuse term.
    pub c_d: f32,
    /// Weight of the specular term.
    pub c_s: f32,
    /// Weight of the ambient term.
    pub c_a: f32,
    /// Weight of the glow term.
    pub c_g: f32,
    /// Specular exponent `s`.
    pub shininess: f32,
    /// Linear RGB factor of the diffuse map (`Kd`); default white.
    pub diffuse_color: Vec3,
    /// Linear RGB factor of the specular map (`Ks`); default black.
    pub specular_color: Vec3,
    /// Linear RGB factor of the glow map (`Ke`); default black.
    pub glow_color: Vec3,
}

impl Default for Material {
    /// The seed's example weights: c_d 0.5, c_s 0.4, c_a 0.1, c_g 0.5, s = 20.
    fn default() -> Self {
        Self {
            diffuse: None,
            specular: None,
            glow: None,
            normal: None,
            normal_strength: 1.0,
            c_d: 0.5,
            c_s: 0.4,
            c_a: 0.1,
            c_g: 0.5,
            shininess: 20.0,
            diffuse_color: Vec3::ONE,
            specular_color: Vec3::ZERO,
            glow_color: Vec3::ZERO,
        }
    }
}

impl Material {
    /// A material with the seed's weights and the given textures; the colour of each given map
    /// is white, so the texture alone decides.
    pub fn from_textures(
        diffuse: Option<Handle<TextureData>>,
        specular: Option<Handle<TextureData>>,
        glow: Option<Handle<TextureData>>,
    ) -> Self {
        let white_if = |t: &Option<Handle<TextureData>>| {
            if t.is_some() { Vec3::ONE } else { Vec3::ZERO }
        };
        Self {
            specular_color: white_if(&specular),
            glow_color: white_if(&glow),
            diffuse,
            specular,
            glow,
            ..Self::default()
        }
    }

    /// A material from an imported MTL material and the textures its maps were loaded as:
    /// `Kd`, `Ks`, `Ke` become [`Self::diffuse_color`], [`Self::specular_color`],
    /// [`Self::glow_color`], `Ns` becomes [`Self::shininess`]; the weights are the seed's
    /// ([`Material::default`]). Pass `None` for a map the MTL does not name (or that failed to
    /// load): it samples white, so the factor alone decides — a `Kd`-only material is drawn in
    /// its colour and a `Ke` without `map_Ke` glows. Non-finite factors become 0.
    ///
    /// Used by scene loading; game code may then override single fields.
    pub fn from_imported(
        imported: &crate::assets::Material,
        diffuse: Option<Handle<TextureData>>,
        specular: Option<Handle<TextureData>>,
        glow: Option<Handle<TextureData>>,
    ) -> Self {
        let color = |c: [f32; 3]| Vec3::from(c.map(|v| if v.is_finite() { v } else { 0.0 }));
        let defaults = Self::default();
        Self {
            diffuse,
            specular,
            glow,
            shininess: if imported.shininess.is_finite() {
                imported.shininess
            } else {
                defaults.shininess
            },
            diffuse_color: color(imported.diffuse_factor),
            specular_color: color(imported.specular_factor),
            glow_color: color(imported.glow_factor),
            normal_strength: if imported.normal_strength.is_finite() {
                imported.normal_strength
            } else {
                defaults.normal_strength
            },
            ..defaults
        }
    }

    /// The four maps in bind order: diffuse, specular, glow, normal.
    pub fn textures(&self) -> [Option<Handle<TextureData>>; 4] {
        [self.diffuse, self.specular, self.glow, self.normal]
    }

    /// The identity used for batching: texture indices and the constants' bit patterns. Two
    /// entities with equal keys are drawn in one instanced call (per mesh). The GPU side keys
    /// its texture bind groups by the textures alone and rewrites the constants every frame,
    /// so a key that changes every frame costs no GPU allocation.
    pub fn key(&self) -> MaterialKey {
        let tex = |h: Option<Handle<TextureData>>| h.map_or(u32::MAX, |h| h.index());
        MaterialKey([
            tex(self.diffuse),
            tex(self.specular),
            tex(self.glow),
            tex(self.normal),
            self.normal_strength.to_bits(),
            self.c_d.to_bits(),
            self.c_s.to_bits(),
            self.c_a.to_bits(),
            self.c_g.to_bits(),
            self.shininess.to_bits(),
            self.diffuse_color.x.to_bits(),
            self.diffuse_color.y.to_bits(),
            self.diffuse_color.z.to_bits(),
            self.specular_color.x.to_bits(),
            self.specular_color.y.to_bits(),
            self.specular_color.z.to_bits(),
            self.glow_color.x.to_bits(),
            self.glow_color.y.to_bits(),
            self.glow_color.z.to_bits(),
        ])
    }
}

/// A [`Material`] reduced to hashable bits; see [`Material::key`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct MaterialKey(pub [u32; 19]);

/// Marks a view-model entity (the cockpit): drawn after the world with its own depth clear,
/// so it never clips into world geometry.
#[derive(Component, Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct CockpitLayer;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn from_imported_takes_the_mtl_factors_and_shininess() {
        let imported = crate::assets::Material {
            name: "lamp".to_owned(),
            diffuse_factor: [0.8, 0.1, 0.05],
            specular_factor: [0.5, f32::NAN, 0.5],
            glow_factor: [1.0, 0.55, 0.1],
            shininess: 40.0,
            ..crate::assets::Material::default()
        };
        let m = Material::from_imported(&imported, None, None, None);
        assert_eq!(m.diffuse_color, Vec3::new(0.8, 0.1, 0.05));
        assert_eq!(
            m.specular_color,
            Vec3::new(0.5, 0.0, 0.5),
            "non-finite becomes 0"
        );
        assert_eq!(m.glow_color, Vec3::new(1.0, 0.55, 0.1));
        assert_eq!(m.shininess, 40.0);
        let seed = Material::default();
        assert_eq!(
            (m.c_d, m.c_s, m.c_a, m.c_g),
            (seed.c_d, seed.c_s, seed.c_a, seed.c_g)
        );
        assert_eq!((m.diffuse, m.specular, m.glow), (None, None, None));
        assert_eq!((m.normal, m.normal_strength), (None, 1.0));
        let bumpy = crate::assets::Material {
            normal_strength: 0.25,
            ..imported
        };
        assert_eq!(
            Material::from_imported(&bumpy, None, None, None).normal_strength,
            0.25,
            "-bm becomes the strength"
        );
    }
}
