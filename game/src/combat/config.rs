//! The scene file's `game:` section: the combat rules. The engine skips the section; this
//! module reads it from the same file, checks it, and names the file and line of any mistake.
//!
//! ```ron
//! game: (
//!     seed: 7,
//!     player: (hull: 100, radius: 1.5),
//!     weapons: [(name: "laser", speed: 300, damage: 25, cooldown: 0.12, lifetime: 1.5)],
//!     guns: [(weapon: "laser", offset: (-1.3, -0.75, 2.4)), (weapon: "laser", offset: (1.3, -0.75, 2.4))],
//!     enemies: [(name: "drone", mesh: "../enemies/drone.obj", hit_points: 50, speed: 14, radius: 2.2)],
//!     placed: [(enemy: "drone", position: (0, 0, 70))],
//!     spawns: [(enemy: "drone", count: 8, interval: 4, ring: (90, 160), height: (-25, 25))],
//! )
//! ```
use engine::ron_file::{RonFileError, RonText};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// A mistake in the `game:` section.
#[derive(Debug, thiserror::Error)]
pub enum CombatError {
    /// The file could not be read.
    #[error("cannot read the scene: {source}")]
    Read {
        /// Why; names the file.
        #[source]
        source: engine::assets::io::FileReadError,
    },
    /// RON syntax, a field of the wrong type, or a value that parses but makes no sense (a
    /// negative speed, an unknown weapon name); names the scene file and line.
    #[error(transparent)]
    File(#[from] RonFileError),
    /// An enemy's model did not load.
    #[error("{}: enemy `{enemy}`: {source}", path.display())]
    Model {
        /// The scene file.
        path: PathBuf,
        /// The enemy type.
        enemy: String,
        /// The engine's error, naming the model file.
        #[source]
        source: Box<engine::scene::SceneError>,
    },
}

/// The whole `game:` section.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CombatDesc {
    /// Seeds spawn positions and explosion shards: the same seed and input give the same round.
    #[serde(default)]
    pub seed: u64,
    /// The player's ship.
    #[serde(default)]
    pub player: PlayerDesc,
    /// Weapon types, referred to by name.
    pub weapons: Vec<WeaponDesc>,
    /// The player's guns: children of the camera, beside the cockpit.
    pub guns: Vec<GunDesc>,
    /// Enemy types, referred to by name.
    pub enemies: Vec<EnemyDesc>,
    /// Enemies present when the round starts.
    #[serde(default)]
    pub placed: Vec<PlacedDesc>,
    /// Enemies that arrive during the round.
    #[serde(default)]
    pub spawns: Vec<SpawnDesc>,
    /// The scene's camera (not part of the section: read from the same file with it), where a
    /// round starts the player.
    #[serde(skip)]
    pub camera: engine::scene::CameraDesc,
}

/// The player's ship.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlayerDesc {
    /// Hull points; the round is over at 0.
    pub hull: f32,
    /// Collision radius around the camera.
    pub radius: f32,
    /// Seconds the screen flashes red after a hit.
    pub hit_flash: f32,
}

impl Default for PlayerDesc {
    fn default() -> Self {
        Self {
            hull: 100.0,
            radius: 1.5,
            hit_flash: 0.35,
        }
    }
}

/// A weapon: what its projectiles do.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WeaponDesc {
    /// Name the guns and enemies use.
    pub name: String,
    /// Projectile speed, units per second.
    pub speed: f32,
    /// Hit points a projectile takes.
    pub damage: f32,
    /// Seconds between two shots of one gun.
    pub cooldown: f32,
    /// Seconds a projectile flies before it vanishes.
    pub lifetime: f32,
    /// Collision radius of a projectile (swept, so fast ones never pass through a target).
    #[serde(default = "default_projectile_radius")]
    pub radius: f32,
    /// Drawn length of a projectile's bolt.
    #[serde(default = "default_bolt_length")]
    pub length: f32,
    /// Linear RGB glow of the bolt and its muzzle flash.
    #[serde(default = "default_bolt_color")]
    pub color: [f32; 3],
    /// Largest angle, degrees, by which a shot strays from its aim (seeded: the same round
    /// strays the same way).
    #[serde(default)]
    pub spread: f32,
}

fn default_projectile_radius() -> f32 {
    0.08
}

fn default_bolt_length() -> f32 {
    1.6
}

fn default_bolt_color() -> [f32; 3] {
    [1.0, 0.35, 0.1]
}

/// One of the player's guns.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GunDesc {
    /// The weapon's name.
    pub weapon: String,
    /// Muzzle position in camera space (+X right, +Y up, +Z forward).
    pub offset: [f32; 3],
}

/// An enemy type.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnemyDesc {
    /// Name the spawn rules use.
    pub name: String,
    /// `.obj` or `.t3d`, relative to the scene file.
    pub mesh: String,
    /// Uniform scale of the mesh (the collision radius is not scaled).
    #[serde(default = "one")]
    pub scale: f32,
    /// Hit points.
    pub hit_points: f32,
    /// Cruise speed, units per second.
    pub speed: f32,
    /// Degrees per second it can turn.
    #[serde(default = "default_turn_rate")]
    pub turn_rate: f32,
    /// Collision radius.
    pub radius: f32,
    /// Score for destroying one.
    #[serde(default = "default_score")]
    pub score: u32,
    /// Distance at which it circles the player.
    #[serde(default = "default_orbit")]
    pub orbit: f32,
    /// The weapon it fires at the player, if any.
    #[serde(default)]
    pub weapon: Option<String>,
    /// Distance from which it fires.
    #[serde(default = "default_fire_range")]
    pub fire_range: f32,
    /// Hull points the player loses when it rams the player (it is destroyed).
    #[serde(default = "default_ram_damage")]
    pub ram_damage: f32,
    /// The explosion when it dies.
    #[serde(default)]
    pub death: DeathDesc,
}

fn one() -> f32 {
    1.0
}

fn default_turn_rate() -> f32 {
    90.0
}

fn default_score() -> u32 {
    100
}

fn default_orbit() -> f32 {
    35.0
}

fn default_fire_range() -> f32 {
    90.0
}

fn default_ram_damage() -> f32 {
    20.0
}

/// An enemy's death effect: a flash that swells and fades, and glowing shards.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DeathDesc {
    /// Linear RGB of the fireball at its hottest.
    pub color: [f32; 3],
    /// Largest radius of the fireball.
    pub size: f32,
    /// Seconds it lasts.
    pub duration: f32,
    /// Glowing shards flung out.
    pub shards: u32,
    /// A 4×4 sprite sheet of flame played by a burst of particles (relative to the scene
    /// file); without it the fireball is made of glowing puffs.
    pub flames: Option<String>,
    /// A round glow texture for a burst of sparks (relative to the scene file).
    pub sparks: Option<String>,
}

impl Default for DeathDesc {
    fn default() -> Self {
        Self {
            color: [1.0, 0.55, 0.15],
            size: 6.0,
            duration: 0.8,
            shards: 12,
            flames: None,
            sparks: None,
        }
    }
}

/// An enemy present when the round starts.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlacedDesc {
    /// The enemy type.
    pub enemy: String,
    /// World position.
    pub position: [f32; 3],
}

/// Enemies arriving during the round: `count` of them, one every `interval` seconds after
/// `delay`, at a random point of a ring around the player (`ring` = inner and outer distance
/// in the horizontal plane, `height` = band above or below the player), never more than
/// `max_alive` of this rule at once.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpawnDesc {
    /// The enemy type.
    pub enemy: String,
    /// How many in all.
    pub count: u32,
    /// Seconds between two arrivals.
    pub interval: f32,
    /// Seconds before the first.
    #[serde(default)]
    pub delay: f32,
    /// Inner and outer horizontal distance from the player.
    pub ring: (f32, f32),
    /// Lowest and highest height relative to the player.
    #[serde(default)]
    pub height: (f32, f32),
    /// Most alive at once from this rule (0: no limit).
    #[serde(default)]
    pub max_alive: u32,
}

/// The file as the game reads it: the `game:` section and the camera, every other field
/// skipped.
#[derive(Deserialize)]
struct GameFile {
    #[serde(default)]
    game: Option<CombatDesc>,
    #[serde(default)]
    camera: engine::scene::CameraDesc,
}

impl CombatDesc {
    /// Reads the `game:` section of the scene at `path`; `None` when the scene has none (a
    /// peaceful flight).
    pub fn load(path: &Path) -> Result<Option<Self>, CombatError> {
        let text = engine::assets::io::read_regular_text_file(
            path,
            engine::assets::io::MAX_TEXT_FILE_BYTES,
        )
        .map_err(|source| CombatError::Read { source })?;
        Self::parse(path, &text)
    }

    /// Parses and checks scene text; `path` names the file in errors.
    pub fn parse(path: &Path, text: &str) -> Result<Option<Self>, CombatError> {
        let file: GameFile = RonText::new(path, text).parse()?;
        let Some(mut desc) = file.game else {
            return Ok(None);
        };
        desc.camera = file.camera;
        desc.check(path, text)?;
        Ok(Some(desc))
    }

    fn check(&self, path: &Path, text: &str) -> Result<(), CombatError> {
        let file = RonText::new(path, text);
        let invalid =
            |needle: &str, message: String| CombatError::from(file.invalid(needle, message));
        // The line of the `index`-th entry of a list of `(enemy: …)` entries.
        let entry = |list: &str, index: usize, message: String| {
            CombatError::from(file.invalid_at(nth_entry_line(text, list, index), message))
        };
        let positive = |needle: &str, what: &str, v: f32| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(invalid(
                    needle,
                    format!("{what} must be a positive number, got {v}"),
                ))
            }
        };
        let non_negative = |needle: &str, what: &str, v: f32| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(invalid(
                    needle,
                    format!("{what} must be zero or more, got {v}"),
                ))
            }
        };
        positive("player", "player hull", self.player.hull)?;
        positive("player", "player radius", self.player.radius)?;
        non_negative("player", "player hit_flash", self.player.hit_flash)?;
        for (i, w) in self.weapons.iter().enumerate() {
            let at = quoted(&w.name);
            if self.weapons[..i].iter().any(|o| o.name == w.name) {
                return Err(invalid(
                    &at,
                    format!("weapon `{}` is defined twice", w.name),
                ));
            }
            let what = |field: &str| format!("weapon `{}`: {field}", w.name);
            positive(&at, &what("speed"), w.speed)?;
            non_negative(&at, &what("damage"), w.damage)?;
            positive(&at, &what("cooldown"), w.cooldown)?;
            positive(&at, &what("lifetime"), w.lifetime)?;
            positive(&at, &what("radius"), w.radius)?;
            positive(&at, &what("length"), w.length)?;
            non_negative(&at, &what("spread"), w.spread)?;
            if !w.color.iter().all(|c| c.is_finite() && *c >= 0.0) {
                return Err(invalid(&at, what("color must be finite and not negative")));
            }
        }
        let weapon_known = |name: &str| self.weapons.iter().any(|w| w.name == name);
        for g in &self.guns {
            if !weapon_known(&g.weapon) {
                return Err(invalid(
                    &quoted(&g.weapon),
                    format!("gun: unknown weapon `{}`", g.weapon),
                ));
            }
            if !g.offset.iter().all(|c| c.is_finite()) {
                return Err(invalid("guns", "gun offset must be finite".to_owned()));
            }
        }
        for (i, e) in self.enemies.iter().enumerate() {
            let at = quoted(&e.name);
            if self.enemies[..i].iter().any(|o| o.name == e.name) {
                return Err(invalid(&at, format!("enemy `{}` is defined twice", e.name)));
            }
            let what = |field: &str| format!("enemy `{}`: {field}", e.name);
            positive(&at, &what("scale"), e.scale)?;
            positive(&at, &what("hit_points"), e.hit_points)?;
            non_negative(&at, &what("speed"), e.speed)?;
            non_negative(&at, &what("turn_rate"), e.turn_rate)?;
            positive(&at, &what("radius"), e.radius)?;
            non_negative(&at, &what("orbit"), e.orbit)?;
            non_negative(&at, &what("fire_range"), e.fire_range)?;
            non_negative(&at, &what("ram_damage"), e.ram_damage)?;
            positive(&at, &what("death size"), e.death.size)?;
            positive(&at, &what("death duration"), e.death.duration)?;
            if let Some(w) = &e.weapon
                && !weapon_known(w)
            {
                return Err(invalid(&at, what(&format!("unknown weapon `{w}`"))));
            }
        }
        let enemy_known = |name: &str| self.enemies.iter().any(|e| e.name == name);
        for (i, p) in self.placed.iter().enumerate() {
            if !enemy_known(&p.enemy) {
                return Err(entry(
                    "placed",
                    i,
                    format!("placed: unknown enemy `{}`", p.enemy),
                ));
            }
            if !p.position.iter().all(|c| c.is_finite()) {
                return Err(entry(
                    "placed",
                    i,
                    "placed position must be finite".to_owned(),
                ));
            }
        }
        for (i, s) in self.spawns.iter().enumerate() {
            let fail = |message: String| entry("spawns", i, message);
            if !enemy_known(&s.enemy) {
                return Err(fail(format!("spawn: unknown enemy `{}`", s.enemy)));
            }
            let what = |field: &str| format!("spawn of `{}`: {field}", s.enemy);
            if !(s.interval.is_finite() && s.interval > 0.0) {
                return Err(fail(what(&format!(
                    "interval must be a positive number, got {}",
                    s.interval
                ))));
            }
            if !(s.delay.is_finite() && s.delay >= 0.0) {
                return Err(fail(what(&format!(
                    "delay must be zero or more, got {}",
                    s.delay
                ))));
            }
            if !(s.ring.0.is_finite()
                && s.ring.0 >= 0.0
                && s.ring.1.is_finite()
                && s.ring.1 >= s.ring.0)
            {
                return Err(fail(what(
                    "ring must be (inner, outer) with 0 ≤ inner ≤ outer",
                )));
            }
            if !(s.height.0.is_finite() && s.height.1.is_finite() && s.height.1 >= s.height.0) {
                return Err(fail(what("height must be (low, high) with high ≥ low")));
            }
        }
        Ok(())
    }

    /// The weapon called `name`.
    pub fn weapon(&self, name: &str) -> Option<&WeaponDesc> {
        self.weapons.iter().find(|w| w.name == name)
    }
}

/// The 1-based line of the `index`-th `enemy:` after the list field `list:` (or of `list:`).
fn nth_entry_line(text: &str, list: &str, index: usize) -> usize {
    let Some(start) = text.find(&format!("{list}:")) else {
        return 1;
    };
    let at = text[start..]
        .match_indices("enemy:")
        .nth(index)
        .map_or(start, |(i, _)| start + i);
    text[..at].matches('\n').count() + 1
}

fn quoted(name: &str) -> String {
    format!("\"{name}\"")
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = r#"(
    camera: (position: (0, 0, 0)),
    entities: [],
    game: (
        seed: 3,
        weapons: [(name: "laser", speed: 300, damage: 25, cooldown: 0.12, lifetime: 1.5)],
        guns: [(weapon: "laser", offset: (-1.3, -0.75, 2.4))],
        enemies: [(name: "drone", mesh: "drone.obj", hit_points: 50, speed: 14, radius: 2.2, weapon: "laser")],
        placed: [(enemy: "drone", position: (0, 0, 70))],
        spawns: [(enemy: "drone", count: 4, interval: 2, ring: (50, 80), height: (-5, 5))],
    ),
)"#;

    fn parse(text: &str) -> Result<Option<CombatDesc>, String> {
        CombatDesc::parse(Path::new("c.ron"), text).map_err(|e| e.to_string())
    }

    #[test]
    fn a_game_section_parses_with_defaults_beside_the_engine_s_fields() {
        let desc = parse(GOOD);
        let Ok(Some(desc)) = desc else {
            panic!("{desc:?}");
        };
        assert_eq!(desc.seed, 3);
        assert_eq!(desc.player, PlayerDesc::default());
        assert_eq!(desc.enemies[0].turn_rate, 90.0, "default turn rate");
        assert_eq!(desc.spawns[0].max_alive, 0);
        assert_eq!(
            desc.weapon("laser").map(|w| w.radius),
            Some(0.08),
            "default projectile radius"
        );
        assert_eq!(parse("(entities: [])"), Ok(None), "no section: peaceful");
    }

    #[test]
    fn mistakes_name_the_file_and_line() {
        let cases = [
            (
                GOOD.replace("weapon: \"laser\", offset", "weapon: \"lazer\", offset"),
                "c.ron:7: gun: unknown weapon `lazer`",
            ),
            (
                GOOD.replace("speed: 14", "speed: -14"),
                "c.ron:8: enemy `drone`: speed must be zero or more",
            ),
            (
                GOOD.replace("enemy: \"drone\", position", "enemy: \"dron\", position"),
                "c.ron:9: placed: unknown enemy `dron`",
            ),
            (
                GOOD.replace("ring: (50, 80)", "ring: (80, 50)"),
                "c.ron:10: spawn of `drone`: ring must be",
            ),
            (GOOD.replace("seed: 3", "sead: 3"), "c.ron:5:"),
            (
                GOOD.replace("cooldown: 0.12", "cooldown: 0"),
                "c.ron:6: weapon `laser`: cooldown must be a positive",
            ),
        ];
        for (text, want) in cases {
            let got = parse(&text);
            assert!(
                got.as_ref().is_err_and(|e| e.starts_with(want)),
                "expected {want:?}, got {got:?}"
            );
        }
    }
}
