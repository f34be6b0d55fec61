//! Frame timing and the `--stats` JSON line.
use crate::combat::CombatState;
use engine::render::FrameStats;
use std::time::Duration;

/// Wall-clock times of each frame (update + draw + GPU wait).
#[derive(Debug, Clone, Default)]
pub struct FrameTimes {
    times_ms: Vec<f64>,
}

impl FrameTimes {
    /// Records one frame.
    pub fn push(&mut self, frame: Duration) {
        self.times_ms.push(frame.as_secs_f64() * 1000.0);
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
    /// `game:` section: `kills` and `shots` count 0 and `hull` is `null` without one.
    pub fn json(&self, frames: u64, stats: &FrameStats, combat: Option<&CombatState>) -> String {
        let (kills, shots) = combat.map_or((0, 0), |c| (c.kills, c.shots));
        let hull = combat.map_or_else(
            || "null".to_owned(),
            |c| round3(f64::from(c.hull)).to_string(),
        );
        // Written by hand to keep the documented key order.
        format!(
            "{{\"frames\":{frames},\"draw_calls\":{},\"instances\":{},\"triangles\":{},\"mean_frame_ms\":{},\"p95_frame_ms\":{},\"kills\":{kills},\"shots\":{shots},\"hull\":{hull}}}",
            stats.draw_calls,
            stats.instances,
            stats.triangles,
            round3(self.mean_ms()),
            round3(self.p95_ms()),
        )
    }
}

fn round3(v: f64) -> f64 {
    (v * 1000.0).round() / 1000.0
}

#[cfg(test)]
mod tests {
    use super::*;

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
        ] {
            assert!(v.get(key).is_some(), "{key} in {json}");
        }
        assert!(v["hull"].is_null(), "no round: {json}");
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
