//! The state [`propagate_transforms`](super::propagate_transforms) keeps between runs, and
//! steps 1 and 2 of a run: collecting the seeds, then walking up from each to keep the topmost
//! ones, which is where `ChildOf` cycles are detected and logged.
use super::{ChangedInHierarchy, NodeQuery, walk::Work};
use bevy_ecs::{
    entity::{Entity, EntityHashSet},
    hierarchy::{ChildOf, Children},
    lifecycle::RemovedComponents,
    query::Changed,
    system::Query,
};
use glam::Affine3A;

/// The seed itself changed this run.
const SEED: u8 = 1;
/// A strict ancestor is a seed: recomputed from above.
const COVERED: u8 = 2;
/// No strict ancestor is a seed and the chain of parents ends at a root.
const CLEAR: u8 = 4;
/// The chain of parents loops, or reaches a loop.
const CYCLE: u8 = 8;
/// Being walked right now.
const ON_PATH: u8 = 16;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Resolution {
    Covered,
    Clear,
    Cycle,
}

impl Resolution {
    fn flag(self) -> u8 {
        match self {
            Self::Covered => COVERED,
            Self::Clear => CLEAR,
            Self::Cycle => CYCLE,
        }
    }
}

/// A world matrix written in step 3, stamped with its run.
#[derive(Debug, Clone, Copy)]
pub(super) struct FreshWorld {
    run: u32,
    world: Affine3A,
}

#[derive(Debug, Clone, Copy, Default)]
struct Mark {
    run: u32,
    flags: u8,
}

/// Scratch memory of [`propagate_transforms`](super::propagate_transforms), kept between runs
/// so a frame allocates nothing.
#[derive(Debug, Default)]
pub struct PropagationState {
    /// Which run this is; marks from older runs are stale and read as empty.
    pub(super) run: u32,
    /// Per-entity flags, indexed by entity index.
    marks: Vec<Mark>,
    pub(super) seeds: Vec<Entity>,
    /// Topmost seeds with their parent's world matrix.
    pub(super) tops: Vec<(Entity, Affine3A)>,
    /// World matrices written this run by the tops, indexed by entity index.
    pub(super) fresh: Vec<FreshWorld>,
    pub(super) work: Vec<Work>,
    path: Vec<Entity>,
    reported_cycles: EntityHashSet,
}

impl PropagationState {
    pub(super) fn begin_run(&mut self) {
        self.run = self.run.wrapping_add(1);
        if self.run == 0 {
            // Marks from 2^32 runs ago would read as current.
            self.marks.fill(Mark::default());
            self.fresh.clear();
            self.run = 1;
        }
    }

    #[inline]
    fn flags(&self, entity: Entity) -> u8 {
        match self.marks.get(entity.index_u32() as usize) {
            Some(mark) if mark.run == self.run => mark.flags,
            _ => 0,
        }
    }

    #[inline]
    fn mark_mut(&mut self, entity: Entity) -> &mut u8 {
        let index = entity.index_u32() as usize;
        if index >= self.marks.len() {
            self.marks.resize(index + 1, Mark::default());
        }
        let run = self.run;
        let mark = &mut self.marks[index];
        if mark.run != run {
            *mark = Mark { run, flags: 0 };
        }
        &mut mark.flags
    }

    pub(super) fn set_fresh(&mut self, entity: Entity, world: Affine3A) {
        let index = entity.index_u32() as usize;
        if index >= self.fresh.len() {
            self.fresh.resize(
                index + 1,
                FreshWorld {
                    run: 0,
                    world: Affine3A::IDENTITY,
                },
            );
        }
        self.fresh[index] = FreshWorld {
            run: self.run,
            world,
        };
    }

    #[inline]
    fn seed(&mut self, entity: Entity) {
        let flags = self.mark_mut(entity);
        if *flags & SEED == 0 {
            *flags |= SEED;
            self.seeds.push(entity);
        }
    }

    /// Step 1: marks and lists the seeds: entities in a hierarchy whose `Transform` changed,
    /// the children of parents whose `Children` changed and entities whose `ChildOf` was
    /// removed. Returns whether the hierarchy's structure
    /// changed (a `Children` changed or a `ChildOf` was removed).
    pub(super) fn collect_seeds(
        &mut self,
        changed: &ChangedInHierarchy,
        new_children: &Query<&Children, Changed<Children>>,
        orphaned: &mut RemovedComponents<ChildOf>,
        nodes: &NodeQuery,
    ) -> bool {
        for entity in changed {
            self.seed(entity);
        }
        // A parent whose `Children` changed gained a child (spawned or reparented to it), so
        // each of its children is recomputed. Those that only lost a child need nothing, but
        // recomputing is harmless.
        let mut structure_changed = false;
        for children in new_children {
            structure_changed = true;
            for &child in children {
                self.seed(child);
            }
        }
        for entity in orphaned.read() {
            structure_changed = true;
            if nodes.contains(entity) {
                self.seed(entity);
            }
        }
        structure_changed
    }

    /// Step 2: appends to `tops` the seeds with no other seed above them, each with its
    /// parent's world matrix (identity for a root); seeds in or below a `ChildOf` cycle are
    /// left out, and the cycle is logged. The seeds are used up.
    pub(super) fn find_tops(
        &mut self,
        parents: &Query<&ChildOf>,
        nodes: &NodeQuery,
        structure_changed: bool,
        tops: &mut Vec<(Entity, Affine3A)>,
    ) {
        let mut seeds = std::mem::take(&mut self.seeds);
        let mut found_cycle = false;
        for &seed in &seeds {
            match self.resolve(seed, parents, nodes) {
                Resolution::Clear => {
                    let parent_world = parents
                        .get(seed)
                        .ok()
                        .and_then(|child_of| nodes.get(child_of.parent()).ok())
                        .map_or(Affine3A::IDENTITY, |(_, global, _, _)| global.affine());
                    tops.push((seed, parent_world));
                }
                Resolution::Covered => {}
                Resolution::Cycle => found_cycle = true,
            }
        }
        if !found_cycle && structure_changed {
            // The hierarchy changed and no cycle was met: whatever was reported may be broken.
            self.reported_cycles.clear();
        }
        seeds.clear();
        self.seeds = seeds;
    }

    /// Walks up from `seed` until it meets another seed (covered), an already resolved entity,
    /// a root (clear), or an entity already on the walk (a cycle). Every entity walked gets the
    /// answer, so each entity is walked at most once per run.
    fn resolve(
        &mut self,
        seed: Entity,
        parents: &Query<&ChildOf>,
        nodes: &NodeQuery,
    ) -> Resolution {
        if let Some(known) = resolution_of(self.flags(seed)) {
            return known;
        }
        self.path.clear();
        self.path.push(seed);
        *self.mark_mut(seed) |= ON_PATH;
        let mut current = seed;
        // Met the loop itself, rather than an entity already known to hang off one.
        let mut found_loop = false;
        let resolution = loop {
            let Ok(child_of) = parents.get(current) else {
                break Resolution::Clear;
            };
            let parent = child_of.parent();
            if !nodes.contains(parent) {
                break Resolution::Clear;
            }
            let flags = self.flags(parent);
            if flags & ON_PATH != 0 {
                found_loop = true;
                break Resolution::Cycle;
            }
            if flags & SEED != 0 {
                break Resolution::Covered;
            }
            if let Some(known) = resolution_of(flags) {
                break known;
            }
            *self.mark_mut(parent) |= ON_PATH;
            self.path.push(parent);
            current = parent;
        };
        let mut path = std::mem::take(&mut self.path);
        for &entity in &path {
            let flags = self.mark_mut(entity);
            *flags = (*flags & !ON_PATH) | resolution.flag();
        }
        if found_loop {
            self.report_cycle(&path);
        }
        path.clear();
        self.path = path;
        resolution
    }

    /// Logs a cycle once: not again while any entity of it has been reported and the
    /// hierarchy has not changed without meeting a cycle.
    fn report_cycle(&mut self, path: &[Entity]) {
        let new = !path.iter().any(|e| self.reported_cycles.contains(e));
        self.reported_cycles.extend(path.iter().copied());
        if new {
            let shown: Vec<String> = path.iter().take(8).map(ToString::to_string).collect();
            let more = if path.len() > 8 { ", ..." } else { "" };
            log::error!(
                "transform hierarchy: ChildOf cycle through entities [{}{more}]; \
                 these and everything below them keep their last world matrix until it is broken",
                shown.join(", ")
            );
        }
    }
}

fn resolution_of(flags: u8) -> Option<Resolution> {
    if flags & CYCLE != 0 {
        Some(Resolution::Cycle)
    } else if flags & COVERED != 0 {
        Some(Resolution::Covered)
    } else if flags & CLEAR != 0 {
        Some(Resolution::Clear)
    } else {
        None
    }
}

/// The world matrix step 3 wrote for `entity` in run `run`, if it wrote one.
#[inline]
pub(super) fn fresh_world(fresh: &[FreshWorld], run: u32, entity: Entity) -> Option<Affine3A> {
    match fresh.get(entity.index_u32() as usize) {
        Some(f) if f.run == run => Some(f.world),
        _ => None,
    }
}
