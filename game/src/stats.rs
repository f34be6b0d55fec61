//! Frame timing, what every frame drew, and the `--stats` JSON line.
use crate::combat::CombatState;
use bevy_ecs::{prelude::*, system::SystemState};
use engine::{flight::FlightSettings, render::FrameStats, terrain::Ground, transform::Transform};
use std::time::Duration;

/// Wall-clock times of each frame (update + draw + GPU wait), the most triangles any frame
/// drew, and how high above the terrain the player camera flew.
#[derive(Debug, Clone, Default)]
pub struct FrameTimes {
    times_ms: Vec<f64>,
    max_triangles: u64,
    max_terrain_triangles: u64,
    /// Lowest and highest camera height above the ground, over frames with ground below.
    clearance: Option<(f32, f32)>,
}

impl FrameTimes {
    /// Records one frame's time.
    pub fn push(&mut self, frame: Duration) {
        self.times_ms.push(frame.as_secs_f64() * 1000.0);
    }

    /// Records what one frame drew and where its camera was (call after the frame is drawn).
    pub fn observe(&mut self, stats: &FrameStats, clearance: Option<f32>) {
        self.max_triangles = self.max_triangles.max(stats.triangles);
        self.max_terrain_triangles = self.max_terrain_triangles.max(stats.terrain_triangles);
        if let Some(c) = clearance {
            let (lo, hi) = self.clearance.unwrap_or((c, c));
            self.clearance = Some((lo.min(c), hi.max(c)));
        }
    }

    /// Mean in milliseconds (0 with no frames).
    pub fn mean_ms(&self) -> f64 {
        if self.times_ms.is_empty() {
            return 0.0;
        }
        self.times_ms.iter().sum::<f64>() / self.times_ms.len() as f64
    }

    /// 95th percentile (nearest rank) in milliseconds.
    pub fn p95_ms(&self) -> f64 {
        if self.times_ms.is_empty() {
            return 0.0;
        }
        let mut sorted = self.times_ms.clone();
        sorted.sort_by(f64::total_cmp);
        let rank = ((0.95 * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len());
        sorted[rank - 1]
    }

    /// The one-line JSON `--stats` prints. `combat` is the round's state when the scene has a
    /// `game:` section: `kills` and `shots` count 0 and `hull` is `null` without one. The
    /// clearances are `null` when no frame had terrain under the camera.
    pub fn json(&self, frames: u64, stats: &FrameStats, combat: Option<&CombatState>) -> String {
        let (kills, shots) = combat.map_or((0, 0), |c| (c.kills, c.shots));
        let hull = combat.map_or_else(
            || "null".to_owned(),
            |c| round3(f64::from(c.hull)).to_string(),
        );
        let clearance = |pick: fn((f32, f32)) -> f32| {
            self.clearance.map_or_else(
                || "null".to_owned(),
                |c| round3(f64::from(pick(c))).to_string(),
            )
        };
        // Written by hand to keep the documented key order.
        format!(
            "{{\"frames\":{frames},\"draw_calls\":{},\"instances\":{},\"triangles\":{},\"mean_frame_ms\":{},\"p95_frame_ms\":{},\"kills\":{kills},\"shots\":{shots},\"hull\":{hull},\"terrain_triangles\":{},\"max_triangles\":{},\"max_terrain_triangles\":{},\"min_ground_clearance\":{},\"max_ground_clearance\":{}}}",
            stats.draw_calls,
            stats.instances,
            stats.triangles,
            round3(self.mean_ms()),
            round3(self.p95_ms()),
            stats.terrain_triangles,
            self.max_triangles.max(stats.triangles),
            self.max_terrain_triangles.max(stats.terrain_triangles),
            clearance(|c| c.0),
            clearance(|c| c.1),
        )
    }
}

/// What [`GroundProbe`] reads: the terrains and the player camera.
type ProbeParams = (
    Ground<'static, 'static>,
    Query<'static, 'static, &'static Transform, With<FlightSettings>>,
);

/// Measures the player camera's height above the terrain each frame; its system state is made
/// on the first call and reused after.
#[derive(Default)]
pub struct GroundProbe(Option<SystemState<ProbeParams>>);

impl GroundProbe {
    /// Height of the player camera (the entity with `FlightSettings`) above the terrain under
    /// it; `None` without terrain there.
    pub fn clearance(&mut self, world: &mut World) -> Option<f32> {
        let state = self.0.get_or_insert_with(|| SystemState::new(world));
        let (ground, cameras) = state.get(world).ok()?;
        let p = cameras.iter().next()?.translation;
        Some(p.y - ground.height_at(p.x, p.z)?)
    }
}

fn round3(v: f64) -> f64 {
    (v * 1000.0).round() / 1000.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_most_triangles_and_the_clearance_range_over_frames() {
        let mut t = FrameTimes::default();
        let frame = |triangles, terrain_triangles| FrameStats {
            triangles,
            terrain_triangles,
            ..FrameStats::default()
        };
        t.observe(&frame(500, 300), Some(12.5));
        t.observe(&frame(900, 100), None);
        t.observe(&frame(400, 350), Some(3.0));
        t.observe(&frame(200, 50), Some(40.0));
        let json = t.json(4, &frame(200, 50), None);
        let v: serde_json::Value = serde_json::from_str(&json).unwrap_or_default();
        assert_eq!(
            (
                v["terrain_triangles"].as_u64(),
                v["max_triangles"].as_u64(),
                v["max_terrain_triangles"].as_u64(),
                v["min_ground_clearance"].as_f64(),
                v["max_ground_clearance"].as_f64(),
            ),
            (Some(50), Some(900), Some(350), Some(3.0), Some(40.0)),
            "{json}"
        );
    }

    #[test]
    fn mean_and_p95_of_known_frames() {
        let mut t = FrameTimes::default();
        for ms in 1..=100 {
            t.push(Duration::from_millis(ms));
        }
        assert!((t.mean_ms() - 50.5).abs() < 1e-9);
        assert!(
            (t.p95_ms() - 95.0).abs() < 1e-9,
            "nearest rank: the 95th of 100"
        );
        let json = t.json(100, &FrameStats::default(), None);
        let v: serde_json::Value = serde_json::from_str(&json).unwrap_or_default();
        for key in [
            "frames",
            "draw_calls",
            "instances",
            "triangles",
            "mean_frame_ms",
            "p95_frame_ms",
            "kills",
            "shots",
            "hull",
            "terrain_triangles",
            "max_triangles",
            "max_terrain_triangles",
            "min_ground_clearance",
            "max_ground_clearance",
        ] {
            assert!(v.get(key).is_some(), "{key} in {json}");
        }
        assert!(v["hull"].is_null(), "no round: {json}");
        assert!(v["min_ground_clearance"].is_null(), "no terrain: {json}");
        let round = CombatState {
            kills: 2,
            shots: 9,
            hull: 62.5,
            ..CombatState::default()
        };
        let json = t.json(100, &FrameStats::default(), Some(&round));
        let v: serde_json::Value = serde_json::from_str(&json).unwrap_or_default();
        assert_eq!(
            (v["kills"].as_u64(), v["shots"].as_u64(), v["hull"].as_f64()),
            (Some(2), Some(9), Some(62.5)),
            "{json}"
        );
    }
}
