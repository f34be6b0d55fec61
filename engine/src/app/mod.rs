//! The application: a [`World`], its per-frame schedules and the plugins that fill them.
//!
//! # The frame
//!
//! [`App::update`] runs exactly one frame, always in this order:
//!
//! | step | schedule | what runs there |
//! |---|---|---|
//! | once, before the first frame | [`Startup`] | scene set-up, spawning |
//! | 1 | [`PreUpdate`] | [`FrameSystems::Time`] (the [`Time`] resource advances), [`FrameSystems::Messages`] (message buffers swap), [`FrameSystems::Input`] (input messages become [`ButtonInput`](crate::input::ButtonInput) state); with the [`HudPlugin`](crate::hud::HudPlugin), [`HudSystems::Clear`](crate::hud::HudSystems) (the [`Hud`](crate::hud::Hud) empties) |
//! | 2 | [`Update`] | game logic: flight, gameplay, anything that moves a [`Transform`](crate::transform::Transform) or changes a [`Material`](crate::render::Material) |
//! | 3 | [`PostUpdate`] | [`TransformSystems::Propagate`](crate::transform::TransformSystems) (world matrices), then [`CameraSystems::UpdateViews`](crate::camera::CameraSystems) (view and projection matrices) and, with the [`CollisionPlugin`](crate::collision::CollisionPlugin), [`CollisionSystems::Detect`](crate::collision::CollisionSystems) (each collider swept from its last position; `Collision` messages, read in the next frame's `Update`), and [`ParticleSystems::Simulate`](crate::particles::ParticleSystems) (every emitter steps once, from its world position) |
//! | 4 | [`Render`] | [`RenderSystems::Extract`](crate::render::RenderSystems): frustum culling and batching of what PostUpdate settled into [`RenderBatches`](crate::render::RenderBatches), then [`SpriteSystems`](crate::sprite::SpriteSystems): sprites and particles into [`SpriteBatches`](crate::sprite::SpriteBatches), alpha ones sorted back to front — CPU only, no GPU call |
//! | end | — | removed-component trackers cleared, the world's change tick advanced |
//!
//! Everything written in [`Update`] is therefore visible, fully propagated, to the camera and to
//! the renderer *in the same frame*: a child of the camera (the cockpit) is never a frame late.
//!
//! # Who draws
//!
//! No schedule touches the GPU. After [`App::update`] returns, the owner of the
//! [`Renderer`](crate::render::Renderer) (the window runner for a window, the game's headless
//! loop, [`capture_app_frame`](crate::render::capture_app_frame) and the benchmarks offscreen)
//! calls [`Renderer::render`](crate::render::Renderer::render) with the world and a target:
//! it uploads what the batches need ([`Renderer::prepare`](crate::render::Renderer::prepare):
//! meshes and textures by handle and generation, every batch's material constants, the
//! instances), then lets each [`Pass`](crate::render::Pass) of its pass list prepare and
//! record: world, terrain, skybox, sprites, cockpit and HUD (the [`Hud`](crate::hud::Hud) game
//! systems filled in `Update`/`PostUpdate`), and any pass the game inserted,
//! writes [`FrameStats`](crate::render::FrameStats) and
//! [`GpuAssetStats`](crate::render::GpuAssetStats), and frees GPU copies no entity uses any
//! more. The caller may record an overlay (egui) into the same encoder, then submits. A frame
//! is drawn from the batches of the [`Render`] schedule that ran just before it, so game code
//! that changes what is drawn belongs in [`Update`] (or before
//! [`RenderSystems::Extract`](crate::render::RenderSystems) in [`Render`]).
//!
//! This section is the one description of the frame and of drawing; the README and
//! `docs/ARCHITECTURE.md` point here.
mod schedules;
mod time;

pub use schedules::{FrameSystems, PostUpdate, PreUpdate, Render, Startup, Update};
pub use time::{Time, TimeMode, advance_time};

use bevy_ecs::{
    message::{Message, MessageRegistry, Messages, message_update_system},
    prelude::*,
    schedule::{IntoScheduleConfigs, ScheduleLabel, Schedules, SingleThreadedExecutor},
};

/// A piece of engine or game functionality that configures an [`App`].
///
/// ```
/// use engine::app::{App, Plugin, Update};
/// use bevy_ecs::prelude::*;
///
/// #[derive(Resource, Default)]
/// struct Score(u32);
///
/// struct ScorePlugin;
/// impl Plugin for ScorePlugin {
///     fn build(&self, app: &mut App) {
///         app.init_resource::<Score>()
///             .add_systems(Update, |mut score: ResMut<Score>| score.0 += 1);
///     }
/// }
///
/// let mut app = App::new();
/// app.add_plugins(ScorePlugin);
/// app.update();
/// app.update();
/// assert_eq!(app.world().resource::<Score>().0, 2);
/// ```
pub trait Plugin {
    /// Adds this plugin's resources and systems to the app.
    fn build(&self, app: &mut App);
}

impl<F: Fn(&mut App)> Plugin for F {
    fn build(&self, app: &mut App) {
        self(app)
    }
}

/// One or more plugins: a single [`Plugin`] or a tuple of them.
pub trait Plugins {
    /// Builds every plugin, in order.
    fn add_to(self, app: &mut App);
}

impl<P: Plugin> Plugins for P {
    fn add_to(self, app: &mut App) {
        self.build(app);
    }
}

macro_rules! impl_plugins_tuple {
    ($($p:ident),+) => {
        impl<$($p: Plugins),+> Plugins for ($($p,)+) {
            #[allow(non_snake_case)]
            fn add_to(self, app: &mut App) {
                let ($($p,)+) = self;
                $($p.add_to(app);)+
            }
        }
    };
}
impl_plugins_tuple!(A, B);
impl_plugins_tuple!(A, B, C);
impl_plugins_tuple!(A, B, C, D);
impl_plugins_tuple!(A, B, C, D, E);
impl_plugins_tuple!(A, B, C, D, E, F);
impl_plugins_tuple!(A, B, C, D, E, F, G);
impl_plugins_tuple!(A, B, C, D, E, F, G, H);

/// Owns the [`World`] and runs the frame described in the [module docs](self).
#[derive(Debug)]
pub struct App {
    world: World,
    started: bool,
}

impl Default for App {
    fn default() -> Self {
        Self::new()
    }
}

impl App {
    /// An app with the five frame schedules, a [`Time`] resource and message buffer swapping.
    pub fn new() -> Self {
        let mut world = World::new();
        let mut schedules = Schedules::new();
        for label in [
            Startup.intern(),
            PreUpdate.intern(),
            Update.intern(),
            PostUpdate.intern(),
            Render.intern(),
        ] {
            let mut schedule = Schedule::new(label);
            // Deterministic and cheap for the engine's small per-frame system counts.
            schedule.set_executor(SingleThreadedExecutor::new());
            schedules.insert(schedule);
        }
        world.insert_resource(schedules);
        world.init_resource::<Time>();
        world.init_resource::<MessageRegistry>();
        let mut app = Self {
            world,
            started: false,
        };
        app.configure_sets(
            PreUpdate,
            (
                FrameSystems::Time,
                FrameSystems::Messages,
                FrameSystems::Input,
            )
                .chain(),
        );
        app.add_systems(PreUpdate, advance_time.in_set(FrameSystems::Time));
        app.add_systems(
            PreUpdate,
            message_update_system.in_set(FrameSystems::Messages),
        );
        app
    }

    /// The world, to read.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The world, to spawn into or change between frames.
    pub fn world_mut(&mut self) -> &mut World {
        &mut self.world
    }

    /// Builds one plugin or a tuple of plugins.
    pub fn add_plugins(&mut self, plugins: impl Plugins) -> &mut Self {
        plugins.add_to(self);
        self
    }

    /// Adds systems to one of the frame schedules.
    pub fn add_systems<M>(
        &mut self,
        schedule: impl ScheduleLabel,
        systems: impl IntoScheduleConfigs<bevy_ecs::system::ScheduleSystem, M>,
    ) -> &mut Self {
        let mut schedules = self.world.resource_mut::<Schedules>();
        schedules.add_systems(schedule, systems);
        self
    }

    /// Orders or configures system sets in one of the frame schedules.
    pub fn configure_sets<M>(
        &mut self,
        schedule: impl ScheduleLabel,
        sets: impl IntoScheduleConfigs<bevy_ecs::schedule::InternedSystemSet, M>,
    ) -> &mut Self {
        let mut schedules = self.world.resource_mut::<Schedules>();
        schedules.configure_sets(schedule, sets);
        self
    }

    /// Inserts a resource, replacing any previous value.
    pub fn insert_resource<R: Resource>(&mut self, resource: R) -> &mut Self {
        self.world.insert_resource(resource);
        self
    }

    /// Inserts a resource's default value unless it is already present.
    pub fn init_resource<R: Resource + FromWorld>(&mut self) -> &mut Self {
        self.world.init_resource::<R>();
        self
    }

    /// Registers a message type: its buffers are swapped once a frame in
    /// [`FrameSystems::Messages`], so a message lives for two frames.
    pub fn add_message<M: Message>(&mut self) -> &mut Self {
        if !self.world.contains_resource::<Messages<M>>() {
            MessageRegistry::register_message::<M>(&mut self.world);
        }
        self
    }

    /// Runs [`Startup`] if it has not run yet, without running a frame.
    pub fn startup(&mut self) {
        if !self.started {
            self.started = true;
            self.world.run_schedule(Startup);
        }
    }

    /// Runs exactly one frame: [`Startup`] first if needed, then [`PreUpdate`], [`Update`],
    /// [`PostUpdate`] and [`Render`], then clears the removed-component trackers.
    pub fn update(&mut self) {
        self.startup();
        self.world.run_schedule(PreUpdate);
        self.world.run_schedule(Update);
        self.world.run_schedule(PostUpdate);
        self.world.run_schedule(Render);
        self.world.clear_trackers();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[derive(Resource, Default)]
    struct Order(Vec<&'static str>);

    #[test]
    fn schedules_run_in_frame_order_and_startup_once() {
        let mut app = App::new();
        app.init_resource::<Order>();
        app.add_systems(Startup, |mut o: ResMut<Order>| o.0.push("startup"));
        app.add_systems(PreUpdate, |mut o: ResMut<Order>| o.0.push("pre"));
        app.add_systems(Update, |mut o: ResMut<Order>| o.0.push("update"));
        app.add_systems(PostUpdate, |mut o: ResMut<Order>| o.0.push("post"));
        app.add_systems(Render, |mut o: ResMut<Order>| o.0.push("render"));
        app.update();
        app.update();
        assert_eq!(
            app.world().resource::<Order>().0,
            [
                "startup", "pre", "update", "post", "render", "pre", "update", "post", "render"
            ],
            "Startup runs once, then each frame runs PreUpdate, Update, PostUpdate, Render"
        );
    }

    #[derive(Message, Debug, PartialEq)]
    struct Ping(u32);

    #[derive(Resource, Default)]
    struct Seen(Vec<u32>);

    #[test]
    fn messages_written_between_frames_are_read_once_and_expire() {
        let mut app = App::new();
        app.add_message::<Ping>().init_resource::<Seen>();
        app.add_systems(
            Update,
            |mut r: MessageReader<Ping>, mut seen: ResMut<Seen>| {
                seen.0.extend(r.read().map(|p| p.0));
            },
        );
        app.world_mut().write_message(Ping(1));
        app.update();
        app.update();
        app.world_mut().write_message(Ping(2));
        app.update();
        assert_eq!(
            app.world().resource::<Seen>().0,
            [1, 2],
            "each message read exactly once"
        );
        app.update();
        app.update();
        let left = app.world().resource::<Messages<Ping>>().len();
        assert_eq!(left, 0, "buffers swapped each frame drop old messages");
    }

    #[test]
    fn fixed_time_step_advances_by_exactly_the_step() {
        let mut app = App::new();
        app.insert_resource(Time::fixed(Duration::from_millis(20)));
        for _ in 0..3 {
            app.update();
        }
        let time = app.world().resource::<Time>();
        assert_eq!(time.delta(), Duration::from_millis(20));
        assert_eq!(time.elapsed(), Duration::from_millis(60));
        assert_eq!(time.frame_count(), 3);
    }
}
