//! Frame time.
use bevy_ecs::prelude::*;
use std::time::{Duration, Instant};

/// How [`Time`] advances each frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TimeMode {
    /// Wall-clock time between frames, capped at [`Time::MAX_DELTA`] so a stall (a breakpoint,
    /// a window drag) does not fling the player across the map.
    Real,
    /// Every frame lasts exactly this long: deterministic runs, replays, headless capture.
    Fixed(Duration),
}

/// Frame time. Written by [`advance_time`] at the start of every frame ([`FrameSystems::Time`]
/// in `PreUpdate`); read by anything that moves.
///
/// [`FrameSystems::Time`]: super::FrameSystems::Time
#[derive(Resource, Debug, Clone)]
pub struct Time {
    mode: TimeMode,
    delta: Duration,
    elapsed: Duration,
    frame_count: u64,
    last_instant: Option<Instant>,
}

impl Default for Time {
    fn default() -> Self {
        Self::real()
    }
}

impl Time {
    /// The longest frame [`TimeMode::Real`] reports.
    pub const MAX_DELTA: Duration = Duration::from_millis(250);

    /// Wall-clock time.
    pub fn real() -> Self {
        Self::with_mode(TimeMode::Real)
    }

    /// A fixed step per frame.
    pub fn fixed(step: Duration) -> Self {
        Self::with_mode(TimeMode::Fixed(step))
    }

    fn with_mode(mode: TimeMode) -> Self {
        Self {
            mode,
            delta: Duration::ZERO,
            elapsed: Duration::ZERO,
            frame_count: 0,
            last_instant: None,
        }
    }

    /// The mode in use.
    pub fn mode(&self) -> TimeMode {
        self.mode
    }

    /// Switches mode; the next frame's delta follows the new mode.
    pub fn set_mode(&mut self, mode: TimeMode) {
        self.mode = mode;
        self.last_instant = None;
    }

    /// Duration of the current frame.
    pub fn delta(&self) -> Duration {
        self.delta
    }

    /// Duration of the current frame in seconds.
    pub fn delta_secs(&self) -> f32 {
        self.delta.as_secs_f32()
    }

    /// Time since the first frame began, summed over frame deltas.
    pub fn elapsed(&self) -> Duration {
        self.elapsed
    }

    /// [`Self::elapsed`] in seconds.
    pub fn elapsed_secs(&self) -> f32 {
        self.elapsed.as_secs_f32()
    }

    /// Frames advanced so far.
    pub fn frame_count(&self) -> u64 {
        self.frame_count
    }

    /// Advances by one frame: by the fixed step, or by the wall-clock time since the last call
    /// (zero on the first real-time frame).
    pub fn advance(&mut self, now: Instant) {
        self.delta = match self.mode {
            TimeMode::Fixed(step) => step,
            TimeMode::Real => self
                .last_instant
                .map_or(Duration::ZERO, |last| now.saturating_duration_since(last))
                .min(Self::MAX_DELTA),
        };
        self.last_instant = Some(now);
        self.elapsed += self.delta;
        self.frame_count += 1;
    }
}

/// Advances [`Time`] by one frame. Runs first in every frame.
pub fn advance_time(mut time: ResMut<Time>) {
    time.advance(Instant::now());
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn real_time_caps_long_stalls() {
        let mut time = Time::real();
        let start = Instant::now();
        time.advance(start);
        assert_eq!(
            time.delta(),
            Duration::ZERO,
            "first real frame has no delta"
        );
        time.advance(start + Duration::from_secs(5));
        assert_eq!(time.delta(), Time::MAX_DELTA, "a stall is capped");
    }
}
