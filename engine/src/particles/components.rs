//! Particle emitter settings ([`ParticleEmitter`]) and their simulated particles
//! ([`ParticleState`]).
use crate::assets::{Handle, TextureData};
use crate::rng::Rng;
use crate::sprite::{SpriteBlend, SpriteInstance, UvRect};
use crate::transform::Transform;
use bevy_ecs::prelude::*;
use glam::{Affine3A, Vec2, Vec3, Vec4};

/// `count` particles at once, `at_secs` after the emitter started.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParticleBurst {
    /// Emitter age at which the burst fires, seconds.
    pub at_secs: f32,
    /// Particles emitted.
    pub count: u32,
}

/// Sprite sheet cells played over each particle's life: `count` cells of a `columns × rows`
/// sheet from cell `first`, the first at birth, the last at death.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SheetFrames {
    /// Cells across the sheet.
    pub columns: u32,
    /// Cells down the sheet.
    pub rows: u32,
    /// First cell played.
    pub first: u32,
    /// Cells played over a life (at least one is).
    pub count: u32,
}

/// What an emitter emits and how its particles move and look. Particles live in world space:
/// they are born at the emitter's world position, moving inside a cone around the emitter's
/// `axis` (turned by its world rotation), and do not follow the emitter afterwards.
///
/// Written by game code or scene spawning; read by
/// [`simulate_particles`](super::simulate_particles) (in `PostUpdate`, after transform
/// propagation) and [`extract_particles`](super::extract_particles) (in `Render`). The
/// particles themselves are in the [`ParticleState`] it requires.
#[derive(Component, Debug, Clone, PartialEq)]
#[require(Transform, ParticleState)]
pub struct ParticleEmitter {
    /// Particles per second while the emitter emits.
    pub rate_per_second: f32,
    /// Bursts, at emitter ages.
    pub bursts: Vec<ParticleBurst>,
    /// How long the rate emits, seconds; `None`: for ever.
    pub duration_secs: Option<f32>,
    /// Each particle lives between these two, seconds.
    pub lifetime_secs: (f32, f32),
    /// Initial speed range, units per second.
    pub speed: (f32, f32),
    /// Particles are born uniformly inside a ball of this radius (world units) around the
    /// emitter; 0: at its position.
    pub spawn_radius: f32,
    /// The cone's axis in the emitter's local space (default +Z).
    pub axis: Vec3,
    /// The cone's half angle, radians: 0 emits along the axis, π in every direction.
    pub cone_half_angle_radians: f32,
    /// Acceleration, world space, units per second².
    pub gravity: Vec3,
    /// Velocity decay per second: `v × exp(−drag × dt)` each step.
    pub drag: f32,
    /// Sprite size (world units, square) at birth and at death, linearly between.
    pub size: (f32, f32),
    /// Linear RGBA at birth and at death, linearly between.
    pub color: (Vec4, Vec4),
    /// The particles' texture; `None`: plain quads.
    pub texture: Option<Handle<TextureData>>,
    /// Sheet cells over life; `None`: the whole texture.
    pub frames: Option<SheetFrames>,
    /// Alpha (sorted with the other alpha sprites) or additive.
    pub blend: SpriteBlend,
    /// At most this many alive at once; emission waits while full.
    pub max_particles: u32,
    /// Seed of the emitter's random stream: the same seed and steps give bit-identical
    /// particles.
    pub seed: u64,
    /// Despawn the entity once nothing more will be emitted and the last particle has died
    /// (a one-shot explosion).
    pub despawn_when_finished: bool,
}

impl Default for ParticleEmitter {
    fn default() -> Self {
        Self {
            rate_per_second: 10.0,
            bursts: Vec::new(),
            duration_secs: None,
            lifetime_secs: (1.0, 1.0),
            speed: (1.0, 1.0),
            spawn_radius: 0.0,
            axis: Vec3::Z,
            cone_half_angle_radians: 0.3,
            gravity: Vec3::ZERO,
            drag: 0.0,
            size: (0.2, 0.2),
            color: (Vec4::ONE, Vec4::new(1.0, 1.0, 1.0, 0.0)),
            texture: None,
            frames: None,
            blend: SpriteBlend::Alpha,
            max_particles: 1000,
            seed: 0,
            despawn_when_finished: false,
        }
    }
}

impl ParticleEmitter {
    /// A one-shot burst of `count` particles in every direction that despawns its entity when
    /// the last one dies: an explosion.
    pub fn burst(count: u32) -> Self {
        Self {
            rate_per_second: 0.0,
            bursts: vec![ParticleBurst {
                at_secs: 0.0,
                count,
            }],
            duration_secs: Some(0.0),
            cone_half_angle_radians: std::f32::consts::PI,
            max_particles: count,
            despawn_when_finished: true,
            ..Self::default()
        }
    }

    /// The emitter age after which the rate stops emitting (`None`: never).
    fn rate_ends(&self) -> Option<f32> {
        if self.rate_per_second > 0.0 && self.rate_per_second.is_finite() {
            self.duration_secs
        } else {
            Some(0.0)
        }
    }
}

/// An emitter's live particles, struct of arrays, plus its clock and random stream.
///
/// Written by [`simulate_particles`](super::simulate_particles) (one [`Self::step`] per frame
/// with [`Time`](crate::app::Time)'s delta); read by
/// [`extract_particles`](super::extract_particles). Starts empty; seeded from the emitter's
/// seed at its first step.
#[derive(Component, Debug, Clone, PartialEq, Default)]
pub struct ParticleState {
    positions: Vec<Vec3>,
    velocities: Vec<Vec3>,
    ages: Vec<f32>,
    inv_lifetimes: Vec<f32>,
    /// Emitter age, seconds.
    age_secs: f32,
    /// Fractional particles owed by the rate.
    owed: f32,
    rng: Option<Rng>,
    steps: u64,
}

impl ParticleState {
    /// Particles alive.
    pub fn len(&self) -> usize {
        self.ages.len()
    }

    /// Whether none is alive.
    pub fn is_empty(&self) -> bool {
        self.ages.is_empty()
    }

    /// World positions of the live particles.
    pub fn positions(&self) -> &[Vec3] {
        &self.positions
    }

    /// Their velocities, units per second.
    pub fn velocities(&self) -> &[Vec3] {
        &self.velocities
    }

    /// Their ages, seconds.
    pub fn ages(&self) -> &[f32] {
        &self.ages
    }

    /// The emitter's age, seconds.
    pub fn age_secs(&self) -> f32 {
        self.age_secs
    }

    /// Steps simulated.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Whether `emitter` will emit nothing more and every particle has died (never before the
    /// first step).
    pub fn is_finished(&self, emitter: &ParticleEmitter) -> bool {
        let rate_done = emitter.rate_ends().is_some_and(|end| self.age_secs >= end);
        let bursts_done = emitter
            .bursts
            .iter()
            .all(|b| b.at_secs < self.age_secs || !b.at_secs.is_finite());
        self.steps > 0 && rate_done && bursts_done && self.is_empty()
    }

    /// One simulation step of `dt_secs`: emits what the rate and the bursts due in
    /// `[age, age + dt)` ask for at the emitter's world position `world_from_emitter`, then
    /// ages every particle, removes the dead (keeping the order of the rest) and moves the
    /// others under gravity and drag, integrated exactly over the step. A non-finite or
    /// negative `dt` is treated as 0.
    pub fn step(&mut self, emitter: &ParticleEmitter, world_from_emitter: &Affine3A, dt_secs: f32) {
        let dt = if dt_secs.is_finite() && dt_secs > 0.0 {
            dt_secs
        } else {
            0.0
        };
        if self.rng.is_none() {
            self.rng = Some(Rng::new(emitter.seed));
        }
        self.steps += 1;
        // 1. Emit what the rate and the bursts due in [age, age + dt) ask for: born at the
        //    start of the step, they move through all of it, so a burst lands in the same
        //    place whatever the step size.
        let start = self.age_secs;
        let end = start + dt;
        let mut count: u64 = 0;
        let emitting = emitter.rate_ends().is_none_or(|stop| start < stop);
        if emitting && dt > 0.0 {
            self.owed += emitter.rate_per_second * dt;
            let whole = self.owed.floor();
            self.owed -= whole;
            count += whole as u64;
        }
        for burst in &emitter.bursts {
            // Each burst falls in exactly one step's half-open interval.
            if burst.at_secs >= start && burst.at_secs < end {
                count += u64::from(burst.count);
            }
        }
        self.age_secs = end;
        let room = u64::from(emitter.max_particles).saturating_sub(self.ages.len() as u64);
        let count = count.min(room) as usize;
        if count > 0 {
            self.emit(emitter, world_from_emitter, count);
        }
        // 2. Age, kill, move (one pass, compacting in place). Constant gravity g and linear
        //    drag k integrate exactly over the step: with a = e^(−k·dt), b = (1 − a)/k,
        //    v' = a·v + b·g and p' = p + b·v + (dt − b)/k·g (b = dt, (dt − b)/k = dt²/2 without
        //    drag), so the path does not depend on the step size.
        let k = if emitter.drag.is_finite() && emitter.drag > 0.0 {
            emitter.drag
        } else {
            0.0
        };
        let a = (-k * dt).exp();
        let (b, c) = if k * dt > 1e-4 {
            let b = (1.0 - a) / k;
            (b, (dt - b) / k)
        } else {
            // The series of the same expressions, exact to f32 for small k·dt.
            (
                dt * (1.0 - 0.5 * k * dt),
                0.5 * dt * dt * (1.0 - k * dt / 3.0),
            )
        };
        let gb = emitter.gravity * b;
        let gc = emitter.gravity * c;
        let n = self.ages.len();
        let mut kept = 0;
        for i in 0..n {
            let age = self.ages[i] + dt;
            let inv = self.inv_lifetimes[i];
            if age * inv >= 1.0 {
                continue;
            }
            let v = self.velocities[i];
            let p = self.positions[i] + v * b + gc;
            self.ages[kept] = age;
            self.inv_lifetimes[kept] = inv;
            self.velocities[kept] = v * a + gb;
            self.positions[kept] = p;
            kept += 1;
        }
        self.ages.truncate(kept);
        self.inv_lifetimes.truncate(kept);
        self.velocities.truncate(kept);
        self.positions.truncate(kept);
    }

    fn emit(&mut self, emitter: &ParticleEmitter, world_from_emitter: &Affine3A, count: usize) {
        let Some(rng) = self.rng.as_mut() else {
            return;
        };
        let origin = Vec3::from(world_from_emitter.translation);
        let axis = world_from_emitter
            .matrix3
            .mul_vec3(emitter.axis)
            .try_normalize()
            .unwrap_or(Vec3::Z);
        let (b1, b2) = axis.any_orthonormal_pair();
        let radius = if emitter.spawn_radius.is_finite() {
            emitter.spawn_radius.max(0.0)
        } else {
            0.0
        };
        let half = emitter.cone_half_angle_radians;
        let cos_max = if half.is_finite() {
            half.clamp(0.0, std::f32::consts::PI).cos()
        } else {
            1.0
        };
        self.positions.reserve(count);
        self.velocities.reserve(count);
        self.ages.reserve(count);
        self.inv_lifetimes.reserve(count);
        for _ in 0..count {
            // Uniform over the spherical cap around the axis.
            let cos_t = 1.0 - rng.unit() * (1.0 - cos_max);
            let sin_t = (1.0 - cos_t * cos_t).max(0.0).sqrt();
            let phi = rng.unit() * std::f32::consts::TAU;
            let (s, c) = phi.sin_cos();
            let dir = axis * cos_t + (b1 * c + b2 * s) * sin_t;
            let speed = rng.range(emitter.speed);
            let life = rng.range(emitter.lifetime_secs);
            let at = if radius > 0.0 {
                // Uniform in the ball: a direction, and the cube root for the distance.
                let z = rng.unit() * 2.0 - 1.0;
                let a = rng.unit() * std::f32::consts::TAU;
                let r = (1.0 - z * z).max(0.0).sqrt();
                let (s, c) = a.sin_cos();
                origin + Vec3::new(r * c, r * s, z) * (radius * rng.unit().cbrt())
            } else {
                origin
            };
            // An infinite life never ends (1/∞ = 0); none, or NaN, ends at the next step.
            let inv = if life > 0.0 {
                1.0 / life
            } else {
                f32::INFINITY
            };
            self.positions.push(at);
            self.velocities.push(dir * speed);
            self.ages.push(0.0);
            self.inv_lifetimes.push(inv);
        }
    }

    /// Appends one sprite instance per live particle to `out`: size, colour and sheet cell
    /// by the fraction of its life lived.
    pub fn write_instances(&self, emitter: &ParticleEmitter, out: &mut Vec<SpriteInstance>) {
        let (s0, s1) = emitter.size;
        let ds = s1 - s0;
        let (c0, c1) = emitter.color;
        let dc = c1 - c0;
        let full = UvRect::FULL.to_array();
        let frames = emitter.frames.filter(|f| f.columns > 0 && f.rows > 0);
        out.reserve(self.ages.len());
        for ((p, &age), &inv) in self
            .positions
            .iter()
            .zip(&self.ages)
            .zip(&self.inv_lifetimes)
        {
            let t = (age * inv).min(1.0);
            let size = s0 + ds * t;
            let color = c0 + dc * t;
            let uv_rect = match frames {
                None => full,
                Some(f) => {
                    let count = f.count.max(1);
                    let k = ((t * count as f32) as u32).min(count - 1);
                    UvRect::sheet_cell(f.columns, f.rows, f.first.saturating_add(k)).to_array()
                }
            };
            out.push(SpriteInstance {
                position: p.to_array(),
                rotation: 0.0,
                size: Vec2::splat(size).to_array(),
                uv_rect,
                color: color.to_array(),
            });
        }
    }
}
