//! The scene file format (RON), as serde types. See the README's "Scene files" section.
use super::error::SceneError;
use crate::assets::io::{MAX_TEXT_FILE_BYTES, read_regular_text_file};
use serde::Deserialize;
use std::path::Path;

use crate::ron_file::RonText;
pub use crate::ron_file::line_of;

/// A whole scene file.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// The player camera.
    #[serde(default)]
    pub camera: CameraDesc,
    /// The directional light.
    #[serde(default)]
    pub sun: SunDesc,
    /// Ambient light colour (linear RGB).
    #[serde(default = "default_ambient")]
    pub ambient: [f32; 3],
    /// Background colour (linear RGB), where no geometry and no skybox is.
    #[serde(default = "default_clear")]
    pub clear_color: [f32; 3],
    /// A cubemap folder, relative to the scene file, drawn behind everything: six square faces
    /// of one size named `px.png`, `nx.png`, `py.png`, `ny.png`, `pz.png`, `nz.png` (+X, −X, +Y,
    /// −Y, +Z, −Z; sRGB). `None`: the clear colour shows.
    #[serde(default)]
    pub skybox: Option<String>,
    /// A heightfield terrain: `Some((file: "../terrain/terrain.ron", position: (0, -300, 0)))`,
    /// the descriptor relative to the scene file, the field's centre at `position` (see
    /// [`TerrainDesc`](super::TerrainDesc) for the optional material and LOD fields). `None`:
    /// no terrain.
    #[serde(default)]
    pub terrain: Option<super::terrain::TerrainDesc>,
    /// Named entities.
    #[serde(default)]
    pub entities: Vec<EntityDesc>,
    /// Many unnamed copies of a few meshes, placed at random in a spherical shell.
    #[serde(default)]
    pub scatter: Vec<ScatterDesc>,
    /// Coarser meshes drawn far from the camera, per mesh file: every entity and scatter copy
    /// drawing that mesh gets the levels (see [`MeshLodsDesc`]).
    #[serde(default)]
    pub mesh_lods: Vec<MeshLodsDesc>,
    /// The game's own section (enemies, weapons, rules: anything RON), which the engine skips
    /// and the game reads from the same file. Lets one scene file hold both.
    #[serde(default)]
    pub game: Option<serde::de::IgnoredAny>,
    /// Camera-facing sprites.
    #[serde(default)]
    pub sprites: Vec<super::effects::SpriteDesc>,
    /// Particle emitters.
    #[serde(default)]
    pub emitters: Vec<super::effects::EmitterDesc>,
}

fn default_ambient() -> [f32; 3] {
    [1.0, 1.0, 1.0]
}

fn default_clear() -> [f32; 3] {
    [0.004, 0.005, 0.012]
}

/// The player camera: where it starts and how it flies.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CameraDesc {
    /// Start position.
    pub position: [f32; 3],
    /// Start heading about +Y, degrees; positive turns right.
    pub yaw_degrees: f32,
    /// Start pitch, degrees; positive looks down.
    pub pitch_degrees: f32,
    /// Vertical field of view, degrees.
    pub fov_y_degrees: f32,
    /// Near clip plane.
    pub near: f32,
    /// Far clip plane.
    pub far: f32,
    /// Cruise speed, units per second.
    pub speed: f32,
    /// Speed multiplier while Shift is held.
    pub boost: f32,
}

impl CameraDesc {
    /// Where the camera starts: at `position`, turned by `yaw_degrees` then `pitch_degrees`.
    pub fn start_transform(&self) -> crate::transform::Transform {
        let mut t = crate::transform::Transform::from_translation(glam::Vec3::from(self.position));
        t.set_yaw_pitch(
            self.yaw_degrees.to_radians(),
            self.pitch_degrees.to_radians(),
        );
        t
    }
}

impl Default for CameraDesc {
    fn default() -> Self {
        Self {
            position: [0.0; 3],
            yaw_degrees: 0.0,
            pitch_degrees: 0.0,
            fov_y_degrees: 60.0,
            near: 0.05,
            far: 5000.0,
            speed: 20.0,
            boost: 5.0,
        }
    }
}

/// The sun: a directional light given by where it is in the sky.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SunDesc {
    /// Compass direction towards the sun, degrees: 0 is +Z, 90 is +X.
    pub azimuth_degrees: f32,
    /// Height above the horizon, degrees: 90 is straight up.
    pub elevation_degrees: f32,
    /// Linear colour.
    pub color: [f32; 3],
}

impl Default for SunDesc {
    fn default() -> Self {
        Self {
            azimuth_degrees: 30.0,
            elevation_degrees: 40.0,
            color: [1.0, 1.0, 1.0],
        }
    }
}

/// Which pass draws an entity.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
pub enum Layer {
    /// The world.
    #[default]
    World,
    /// The view model (cockpit): drawn after the world with its own depth, never clipped by it.
    Cockpit,
}

/// A named entity.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EntityDesc {
    /// Unique name; other entities use it as `parent`.
    pub name: String,
    /// `.obj` or `.t3d`, relative to the scene file.
    pub mesh: String,
    /// Textures and Phong constants.
    #[serde(default)]
    pub material: MaterialDesc,
    /// Placement relative to the parent (or the world).
    #[serde(default)]
    pub transform: TransformDesc,
    /// Another entity's name, or `"camera"` for the player camera.
    #[serde(default)]
    pub parent: Option<String>,
    /// World or cockpit pass.
    #[serde(default)]
    pub layer: Layer,
    /// Stands the entity on the scene's terrain: its height becomes the ground's under its
    /// `translation` x and z plus this offset (the `translation`'s y is not used). Only for
    /// entities without a parent, in a scene with a `terrain`, inside the field.
    #[serde(default)]
    pub on_ground: Option<f32>,
}

/// The seed's Phong material. Textures and colours not given come from the mesh's MTL file
/// (`map_Kd`/`Kd`, `map_Ks`/`Ks`, `map_Ke`/`Ke`); a texture given here for a role the MTL has no
/// map for gets a white colour, so the texture decides. `normal` replaces the MTL's normal map
/// (`norm`, `map_Bump` or `bump`) and keeps its `-bm` strength.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MaterialDesc {
    /// Diffuse texture (sRGB), relative to the scene file.
    pub diffuse: Option<String>,
    /// Specular texture (linear).
    pub specular: Option<String>,
    /// Glow texture (sRGB).
    pub glow: Option<String>,
    /// Tangent-space normal map (linear, `n × 127 + 128`, green towards the top of the image),
    /// relative to the scene file. A greyscale image is taken as a height map.
    pub normal: Option<String>,
    /// Diffuse weight.
    pub c_d: f32,
    /// Specular weight.
    pub c_s: f32,
    /// Ambient weight.
    pub c_a: f32,
    /// Glow weight.
    pub c_g: f32,
    /// Specular exponent; `None` takes the MTL's `Ns`.
    pub s: Option<f32>,
    /// Linear RGB diffuse colour, multiplied with the diffuse texture; `None` takes the MTL's `Kd`.
    pub diffuse_color: Option<[f32; 3]>,
    /// Linear RGB specular colour; `None` takes the MTL's `Ks`.
    pub specular_color: Option<[f32; 3]>,
    /// Linear RGB glow colour; `None` takes the MTL's `Ke`.
    pub glow_color: Option<[f32; 3]>,
}

impl Default for MaterialDesc {
    /// The engine's defaults: the seed's example weights 0.5, 0.4, 0.1, 0.5.
    fn default() -> Self {
        let engine = crate::render::Material::default();
        Self {
            diffuse: None,
            specular: None,
            glow: None,
            normal: None,
            c_d: engine.c_d,
            c_s: engine.c_s,
            c_a: engine.c_a,
            c_g: engine.c_g,
            s: None,
            diffuse_color: None,
            specular_color: None,
            glow_color: None,
        }
    }
}

/// Translation, rotation (degrees) and scale. The matrix is `T · R · S`; the rotation is yaw
/// about +Y, then pitch about X, then roll about Z: `rotation: (pitch, yaw, roll)`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TransformDesc {
    /// Position relative to the parent.
    pub translation: [f32; 3],
    /// Degrees about X, Y and Z.
    pub rotation: [f32; 3],
    /// Scale along X, Y and Z.
    pub scale: [f32; 3],
}

impl Default for TransformDesc {
    fn default() -> Self {
        Self {
            translation: [0.0; 3],
            rotation: [0.0; 3],
            scale: [1.0; 3],
        }
    }
}

/// `count` copies of `meshes` (taken in turn) at seeded random positions between `radius.0`
/// and `radius.1` from `center`, random orientations and scales between `scale.0` and
/// `scale.1`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScatterDesc {
    /// A name for errors and the panel.
    pub name: String,
    /// Meshes, used in turn.
    pub meshes: Vec<String>,
    /// Shared material.
    #[serde(default)]
    pub material: MaterialDesc,
    /// How many entities.
    pub count: u32,
    /// Random seed: the same seed gives the same placement.
    #[serde(default)]
    pub seed: u64,
    /// Centre of the shell.
    #[serde(default)]
    pub center: [f32; 3],
    /// Inner and outer radius.
    pub radius: (f32, f32),
    /// Smallest and largest uniform scale.
    #[serde(default = "unit_range")]
    pub scale: (f32, f32),
    /// Squash of the shell along Y (1 is a sphere, 0.2 a flat belt).
    #[serde(default = "one")]
    pub flatten_y: f32,
}

/// A mesh's levels of detail: `(mesh: "../rock.obj", levels: [("../rock_lod1.obj", 150),
/// ("../rock_lod2.obj", 500)])`. Paths are relative to the scene file; `mesh` is named as the
/// entities and scatters name it. Each level is drawn from its distance on (camera eye to the
/// entity's origin, for world scale 1: an entity scaled by `s` switches at `s ×` the
/// distance); distances must be above zero and increasing. A level must have the same
/// materials, in the same order, as the mesh: it is drawn with the mesh's.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshLodsDesc {
    /// The finest mesh (`.obj` or `.t3d`).
    pub mesh: String,
    /// Coarser meshes and the distance from which each is drawn, nearest first.
    pub levels: Vec<(String, f32)>,
}

fn unit_range() -> (f32, f32) {
    (1.0, 1.0)
}

fn one() -> f32 {
    1.0
}

impl SceneFile {
    /// Parses scene text; `path` names the file in errors.
    pub fn parse(path: &Path, text: &str) -> Result<Self, SceneError> {
        Ok(RonText::new(path, text).parse()?)
    }

    /// Reads and parses the scene at `path` (a regular file of at most
    /// [`MAX_TEXT_FILE_BYTES`]; a FIFO or a device is an error naming it, never a hang).
    /// Returns the file and its text (for error lines).
    pub fn load(path: &Path) -> Result<(Self, String), SceneError> {
        let text = read_regular_text_file(path, MAX_TEXT_FILE_BYTES)
            .map_err(|source| SceneError::Read { source })?;
        Ok((Self::parse(path, &text)?, text))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_minimal_scene_parses_with_defaults_and_integers_as_floats() {
        let text = r#"(
            entities: [
                (name: "rock", mesh: "rock.obj", transform: (translation: (1, 2, 3), scale: (2, 2, 2))),
            ],
        )"#;
        let scene = SceneFile::parse(Path::new("s.ron"), text);
        let scene = scene.map_err(|e| e.to_string());
        let rock = scene.as_ref().ok().and_then(|s| s.entities.first());
        assert_eq!(
            rock.map(|r| r.transform.translation),
            Some([1.0, 2.0, 3.0]),
            "{scene:?}"
        );
        assert_eq!(
            rock.map(|r| r.material.c_d),
            Some(0.5),
            "the seed's c_d by default"
        );
        assert_eq!(rock.map(|r| r.layer), Some(Layer::World));
    }

    #[test]
    fn syntax_and_type_errors_name_file_line_and_column() {
        let text = "(\n  entities: [\n    (name: \"a\", mesh: 3),\n  ],\n)";
        let err = SceneFile::parse(Path::new("dir/bad.ron"), text)
            .map(|_| ())
            .map_err(|e| e.to_string());
        assert!(
            err.as_ref().is_err_and(|e| e.starts_with("dir/bad.ron:3:")),
            "{err:?}"
        );
        let unknown = SceneFile::parse(Path::new("x.ron"), "(\n\n  camra: (),\n)");
        let unknown = unknown.map(|_| ()).map_err(|e| e.to_string());
        assert!(
            unknown
                .as_ref()
                .is_err_and(|e| e.starts_with("x.ron:3:") && e.contains("camra")),
            "a misspelt field is an error on its line: {unknown:?}"
        );
    }

    #[test]
    fn colour_overrides_parse_as_linear_rgb() {
        let text = r#"(entities: [(name: "a", mesh: "a.obj", material: (diffuse_color: (0.8, 0.1, 0.1), glow_color: (0, 1, 0)))])"#;
        let scene = SceneFile::parse(Path::new("s.ron"), text).map_err(|e| e.to_string());
        let material = scene
            .as_ref()
            .ok()
            .and_then(|s| s.entities.first())
            .map(|e| &e.material);
        assert_eq!(
            material.map(|m| (m.diffuse_color, m.specular_color, m.glow_color)),
            Some((Some([0.8, 0.1, 0.1]), None, Some([0.0, 1.0, 0.0]))),
            "{scene:?}"
        );
    }

    #[test]
    fn the_game_section_is_skipped_whatever_it_holds() {
        let text =
            "(\n  game: (enemies: [(name: \"x\", hp: 3)], rules: {\"a\": 1}),\n  entities: [],\n)";
        let scene = SceneFile::parse(Path::new("s.ron"), text).map_err(|e| e.to_string());
        assert!(scene.as_ref().is_ok_and(|s| s.game.is_some()), "{scene:?}");
    }

    #[test]
    fn the_skybox_field_is_an_optional_folder() {
        let with = SceneFile::parse(Path::new("s.ron"), r#"(skybox: "../skybox")"#);
        assert_eq!(
            with.map(|s| s.skybox).map_err(|e| e.to_string()),
            Ok(Some("../skybox".to_owned()))
        );
        let without = SceneFile::parse(Path::new("s.ron"), "()");
        assert_eq!(without.map(|s| s.skybox).ok(), Some(None));
    }
}
