//! The particle systems: simulation in `PostUpdate`, extraction into the sprite draw list in
//! `Render`.
use super::components::{ParticleEmitter, ParticleState};
use crate::app::Time;
use crate::frame::Visibility;
use crate::sprite::SpriteBatches;
use crate::transform::GlobalTransform;
use bevy_ecs::prelude::*;

/// Steps every emitter's [`ParticleState`] by [`Time`]'s delta (one step per frame, so under
/// `Time::fixed` each frame is one fixed step) from its entity's world transform, and
/// despawns the entities of finished emitters that ask for it.
///
/// **Reads** [`Time`], [`ParticleEmitter`], `GlobalTransform`. **Writes** [`ParticleState`].
/// Runs in `PostUpdate`, after transform propagation, in
/// [`ParticleSystems::Simulate`](super::ParticleSystems::Simulate).
pub fn simulate_particles(
    time: Res<Time>,
    mut commands: Commands,
    mut emitters: Query<(
        Entity,
        &ParticleEmitter,
        &mut ParticleState,
        &GlobalTransform,
    )>,
) {
    let dt = time.delta_secs();
    for (entity, emitter, mut state, global) in &mut emitters {
        state.step(emitter, &global.affine(), dt);
        if emitter.despawn_when_finished && state.is_finished(emitter) {
            commands.entity(entity).despawn();
        }
    }
}

/// Adds every visible emitter's particles to [`SpriteBatches`] (one staging run per emitter,
/// with its texture and blend mode).
///
/// **Reads** [`ParticleEmitter`], [`ParticleState`], `Visibility`. **Writes**
/// [`SpriteBatches`]. Runs in `Render`, in
/// [`SpriteSystems::Collect`](crate::sprite::SpriteSystems::Collect).
pub fn extract_particles(
    mut batches: ResMut<SpriteBatches>,
    emitters: Query<(&ParticleEmitter, &ParticleState, Option<&Visibility>)>,
) {
    for (emitter, state, visibility) in &emitters {
        if state.is_empty() || visibility == Some(&Visibility::Hidden) {
            continue;
        }
        batches.staging(emitter.texture, emitter.blend, |out| {
            state.write_instances(emitter, out)
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::particles::{ParticleBurst, SheetFrames};
    use crate::sprite::{SpriteBlend, SpriteInstance};
    use glam::{Affine3A, Vec3, Vec4};
    use std::time::Duration;

    const DT: f32 = 1.0 / 60.0;

    fn run(emitter: &ParticleEmitter, steps: usize) -> ParticleState {
        let mut state = ParticleState::default();
        let at = Affine3A::from_translation(Vec3::new(1.0, 2.0, 3.0));
        for _ in 0..steps {
            state.step(emitter, &at, DT);
        }
        state
    }

    #[test]
    fn a_rate_emits_rate_times_time_and_lifetime_caps_the_population() {
        let e = ParticleEmitter {
            rate_per_second: 30.0,
            lifetime_secs: (2.0, 2.0),
            max_particles: 10_000,
            ..ParticleEmitter::default()
        };
        let s = run(&e, 60);
        assert_eq!(s.len(), 30, "30 per second for 1 s, none dead yet");
        let s = run(&e, 600);
        // Alive: born in the last 2 s (120 steps) = 60, give or take the step boundary.
        assert!(
            (59..=61).contains(&s.len()),
            "steady state ≈ rate × lifetime: {}",
            s.len()
        );
        assert!(
            s.ages().iter().all(|&a| a < 2.0),
            "nobody outlives the lifetime"
        );
        let capped = run(
            &ParticleEmitter {
                max_particles: 25,
                ..e.clone()
            },
            600,
        );
        assert_eq!(capped.len(), 25, "max_particles caps the population");
    }

    #[test]
    fn a_burst_emits_once_and_its_particles_die_at_their_lifetime() {
        let mut e = ParticleEmitter::burst(50);
        e.lifetime_secs = (0.5, 0.5);
        let s = run(&e, 1);
        assert_eq!(s.len(), 50, "the whole burst on the first step");
        assert!(!s.is_finished(&e));
        let s = run(&e, 29);
        assert_eq!(s.len(), 50, "alive at 29/60 s < 0.5 s");
        let s = run(&e, 31);
        assert!(s.is_empty(), "dead after 0.5 s: {}", s.len());
        assert!(
            s.is_finished(&e),
            "a burst emitter is finished once its particles died"
        );
        let late = ParticleEmitter {
            bursts: vec![ParticleBurst {
                at_secs: 0.25,
                count: 7,
            }],
            duration_secs: None,
            ..e.clone()
        };
        assert_eq!(run(&late, 15).len(), 0, "not yet at 15/60 s");
        assert_eq!(run(&late, 16).len(), 7, "fired once at 0.25 s");
        assert_eq!(run(&late, 25).len(), 7, "and never again");
    }

    #[test]
    fn same_seed_same_steps_give_bit_identical_particles_after_600_steps() {
        let e = ParticleEmitter {
            rate_per_second: 200.0,
            bursts: vec![ParticleBurst {
                at_secs: 1.0,
                count: 300,
            }],
            lifetime_secs: (0.5, 3.0),
            speed: (1.0, 6.0),
            cone_half_angle_radians: 0.7,
            gravity: Vec3::new(0.0, -9.8, 0.0),
            drag: 0.8,
            max_particles: 2000,
            spawn_radius: 0.5,
            seed: 42,
            ..ParticleEmitter::default()
        };
        let (a, b) = (run(&e, 600), run(&e, 600));
        assert!(a.len() > 100, "a busy emitter: {}", a.len());
        let bits = |s: &ParticleState| {
            s.positions()
                .iter()
                .chain(s.velocities())
                .flat_map(|v| v.to_array())
                .chain(s.ages().iter().copied())
                .map(f32::to_bits)
                .collect::<Vec<u32>>()
        };
        assert_eq!(bits(&a), bits(&b), "bit-identical state");
        let other = run(
            &ParticleEmitter {
                seed: 43,
                ..e.clone()
            },
            600,
        );
        assert_ne!(bits(&a), bits(&other), "another seed, other particles");
    }

    #[test]
    fn motion_does_not_depend_on_the_step_size() {
        let e = ParticleEmitter {
            rate_per_second: 0.0,
            bursts: vec![ParticleBurst {
                at_secs: 0.0,
                count: 8,
            }],
            lifetime_secs: (5.0, 5.0),
            speed: (4.0, 8.0),
            gravity: Vec3::new(0.0, -10.0, 0.0),
            drag: 0.7,
            ..ParticleEmitter::default()
        };
        let after = |steps: usize, dt: f32| {
            let mut s = ParticleState::default();
            for _ in 0..steps {
                s.step(&e, &Affine3A::IDENTITY, dt);
            }
            s
        };
        // The same seed draws the same directions and speeds; only the step differs.
        let (coarse, fine) = (after(30, 1.0 / 30.0), after(60, 1.0 / 60.0));
        assert_eq!((coarse.len(), fine.len()), (8, 8));
        for (a, b) in coarse.positions().iter().zip(fine.positions()) {
            assert!(a.length() > 2.0, "they travelled: {a}");
            assert!(
                a.distance(*b) < 1e-3,
                "1 s at 30 steps/s lands where 60 steps/s does: {a} vs {b}"
            );
        }
    }

    #[test]
    fn particles_leave_in_the_cone_and_fall_with_gravity() {
        let e = ParticleEmitter {
            rate_per_second: 0.0,
            bursts: vec![ParticleBurst {
                at_secs: 0.0,
                count: 500,
            }],
            cone_half_angle_radians: 0.2,
            speed: (5.0, 5.0),
            gravity: Vec3::new(0.0, -10.0, 0.0),
            ..ParticleEmitter::default()
        };
        // Emitter turned 90° about Y: local +Z is world +X.
        let at = Affine3A::from_rotation_y(std::f32::consts::FRAC_PI_2);
        let mut weightless = ParticleState::default();
        weightless.step(
            &ParticleEmitter {
                gravity: Vec3::ZERO,
                ..e.clone()
            },
            &at,
            DT,
        );
        for v in weightless.velocities() {
            let cos = v.normalize().dot(Vec3::X);
            assert!(
                cos >= 0.2f32.cos() - 1e-4,
                "inside the cone around world +X: {v}"
            );
        }
        let mut s = ParticleState::default();
        s.step(&e, &at, DT);
        let vy0: f32 = s.velocities().iter().map(|v| v.y).sum::<f32>() / 500.0;
        for _ in 0..30 {
            s.step(&e, &at, DT);
        }
        let vy1: f32 = s.velocities().iter().map(|v| v.y).sum::<f32>() / 500.0;
        assert!(
            (vy1 - vy0 + 5.0).abs() < 1e-3,
            "0.5 s of g = −10 takes 5 u/s: {vy0} → {vy1}"
        );
    }

    #[test]
    fn instances_fade_grow_and_play_sheet_frames_over_life() {
        let e = ParticleEmitter {
            rate_per_second: 0.0,
            bursts: vec![ParticleBurst {
                at_secs: 0.0,
                count: 1,
            }],
            lifetime_secs: (1.0, 1.0),
            size: (1.0, 3.0),
            color: (Vec4::ONE, Vec4::new(1.0, 0.0, 0.0, 0.0)),
            frames: Some(SheetFrames {
                columns: 4,
                rows: 4,
                first: 0,
                count: 16,
            }),
            blend: SpriteBlend::Additive,
            ..ParticleEmitter::default()
        };
        let s = run(&e, 31); // age 0.5 s
        let mut out: Vec<SpriteInstance> = Vec::new();
        s.write_instances(&e, &mut out);
        let [p] = out.as_slice() else {
            panic!("one particle, one instance: {out:?}");
        };
        assert!(
            (p.size[0] - 2.0).abs() < 0.05,
            "half-way size: {:?}",
            p.size
        );
        assert!(
            (p.color[3] - 0.5).abs() < 0.02,
            "half-way alpha: {:?}",
            p.color
        );
        assert_eq!(
            p.uv_rect,
            [0.0, 0.5, 0.25, 0.75],
            "cell 8 of 16 at half life"
        );
    }

    #[test]
    fn a_finished_burst_entity_despawns_and_a_rate_emitter_does_not() {
        let mut world = World::new();
        world.insert_resource(Time::fixed(Duration::from_secs_f32(DT)));
        let mut boom = ParticleEmitter::burst(20);
        boom.lifetime_secs = (0.1, 0.2);
        let boom = world.spawn(boom).id();
        let steady = world.spawn(ParticleEmitter::default()).id();
        let mut schedule = Schedule::default();
        schedule.add_systems(simulate_particles);
        for _ in 0..5 {
            world
                .resource_mut::<Time>()
                .advance(std::time::Instant::now());
            schedule.run(&mut world);
        }
        assert_eq!(world.get::<ParticleState>(boom).map(|s| s.len()), Some(20));
        for _ in 0..20 {
            world
                .resource_mut::<Time>()
                .advance(std::time::Instant::now());
            schedule.run(&mut world);
        }
        assert!(
            world.get_entity(boom).is_err(),
            "despawned after its last particle died"
        );
        assert!(world.get_entity(steady).is_ok(), "a rate emitter lives on");
    }
}
