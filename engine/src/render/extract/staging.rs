//! Where the write pass puts each instance: a chunk entry's [`Places`], written in order
//! through their [`Put`] cursor. Without a renderer's offer they are sub-slices of
//! [`RenderBatches::instances`] (`slice_places`). With the `render` feature, this is also the
//! seam where extraction meets the renderer, and the only part of extraction that names wgpu:
//! the [`InstanceSink`] a renderer's instance buffer implements, and its staging memory
//! ([`InstanceStaging`]) cut into each entry's places (`staging_places`, [`StagingCursor`]).
//!
//! [`RenderBatches::instances`]: super::RenderBatches::instances
use super::batches::InstanceData;
use super::groups::ChunkGroups;

/// Where one chunk entry's instances start: `chunk`'s entry `entry` gets the instances from
/// `start` on (as many as it counted). Sorted, they tile the frame's instances in order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub(super) struct EntryRange {
    /// The entry's first instance.
    pub(super) start: u32,
    /// The chunk.
    pub(super) chunk: usize,
    /// The entry in the chunk's [`ChunkGroups::entries`].
    pub(super) entry: usize,
}

/// Bytes of one [`InstanceData`].
#[cfg(feature = "render")]
pub(crate) const INSTANCE_BYTES: usize = size_of::<InstanceData>();

/// The staging memory of a renderer's instance-buffer write: one place per instance.
#[cfg(feature = "render")]
pub(crate) type InstanceStaging<'a> = wgpu::WriteOnly<'a, [[u8; INSTANCE_BYTES]]>;

/// Instances per block of staging memory handed to a thread whole (a slice of places cannot
/// go to another thread, an array can).
#[cfg(feature = "render")]
const STAGING_BLOCK: usize = 32;

/// A renderer's instance buffer, offered to extraction so that the instances are computed
/// straight into the memory the GPU copies them from (no copy of the whole frame's instances
/// from [`RenderBatches::instances`]).
///
/// [`RenderBatches::instances`]: super::RenderBatches::instances
#[cfg(feature = "render")]
pub(crate) trait InstanceSink: Send + Sync + std::fmt::Debug {
    /// The renderer's identity (see
    /// [`RenderBatches::uploaded_to`](super::RenderBatches::uploaded_to)).
    fn id(&self) -> u64;
    /// Whether the renderer still exists.
    fn is_alive(&self) -> bool;
    /// Queues a write of `count` instances at the start of the instance buffer (grown when
    /// too small), calling `fill` with its staging memory, `count` places, to write them into.
    /// `false` when it cannot (the renderer is gone, the device lost): `fill` was not called.
    fn write(&self, count: usize, fill: &mut dyn FnMut(InstanceStaging<'_>)) -> bool;
}

/// The places of one chunk entry, as they go to the thread that writes them.
pub(super) trait Places: Send {
    /// What writes into them, on that thread.
    type Cursor: Put;
    fn cursor(self) -> Self::Cursor;
}

/// Writes one instance into the next place.
pub(super) trait Put {
    fn put(&mut self, data: InstanceData);
}

impl<'a> Places for std::slice::IterMut<'a, InstanceData> {
    type Cursor = Self;
    fn cursor(self) -> Self {
        self
    }
}

impl Put for std::slice::IterMut<'_, InstanceData> {
    #[inline(always)]
    fn put(&mut self, data: InstanceData) {
        if let Some(place) = self.next() {
            *place = data;
        }
    }
}

/// The places of each chunk entry in `instances`: it cut along `ranges` (which tile it in
/// order).
pub(super) fn slice_places<'a>(
    instances: &'a mut [InstanceData],
    locals: &[ChunkGroups],
    ranges: &[EntryRange],
) -> Vec<Vec<std::slice::IterMut<'a, InstanceData>>> {
    let mut outs: Vec<Vec<std::slice::IterMut<'a, InstanceData>>> = locals
        .iter()
        .map(|local| local.entries.iter().map(|_| [].iter_mut()).collect())
        .collect();
    let mut rest = instances;
    let mut at = 0u32;
    for &range in ranges {
        let len = locals[range.chunk].entries[range.entry].count;
        // The ranges tile the instances from 0, in order: `range.start == at` always.
        if range.start != at {
            break;
        }
        let Some((head, tail)) = std::mem::take(&mut rest).split_at_mut_checked(len as usize)
        else {
            break;
        };
        if let Some(out) = outs
            .get_mut(range.chunk)
            .and_then(|outs| outs.get_mut(range.entry))
        {
            *out = head.iter_mut();
        }
        rest = tail;
        at = range.start + len;
    }
    outs
}

/// A run of staging places: whole blocks, or single places where a block is shared by two
/// chunk entries.
#[cfg(feature = "render")]
pub(super) enum StagingPlace<'a> {
    Block(wgpu::WriteOnly<'a, [[u8; INSTANCE_BYTES]; STAGING_BLOCK]>),
    One(wgpu::WriteOnly<'a, [u8; INSTANCE_BYTES]>),
}

#[cfg(feature = "render")]
impl<'a> Places for Vec<StagingPlace<'a>> {
    type Cursor = StagingCursor<'a>;
    fn cursor(self) -> StagingCursor<'a> {
        StagingCursor {
            places: self.into_iter(),
            block: None,
        }
    }
}

/// Writes through a chunk entry's staging places in order.
#[cfg(feature = "render")]
pub(super) struct StagingCursor<'a> {
    places: std::vec::IntoIter<StagingPlace<'a>>,
    block: Option<wgpu::WriteOnlyIter<'a, [u8; INSTANCE_BYTES]>>,
}

#[cfg(feature = "render")]
impl Put for StagingCursor<'_> {
    #[inline(always)]
    fn put(&mut self, data: InstanceData) {
        loop {
            if let Some(place) = self.block.as_mut().and_then(Iterator::next) {
                place.write(bytemuck::cast(data));
                return;
            }
            match self.places.next() {
                Some(StagingPlace::Block(block)) => self.block = Some(block.into_iter()),
                Some(StagingPlace::One(place)) => {
                    place.write(bytemuck::cast(data));
                    return;
                }
                None => return,
            }
        }
    }
}

/// The staging places of each chunk entry: `staging` cut along `ranges` (which tile it in
/// order), in whole blocks where an entry covers one.
#[cfg(feature = "render")]
pub(super) fn staging_places<'a>(
    staging: InstanceStaging<'a>,
    locals: &[ChunkGroups],
    ranges: &[EntryRange],
) -> Vec<Vec<Vec<StagingPlace<'a>>>> {
    let mut outs: Vec<Vec<Vec<StagingPlace<'a>>>> = locals
        .iter()
        .map(|local| local.entries.iter().map(|_| Vec::new()).collect())
        .collect();
    let (blocks, tail) = staging.into_chunks::<STAGING_BLOCK>();
    let (mut blocks, mut tail) = (blocks.into_iter(), tail.into_iter());
    // The rest of a block shared by two entries.
    let mut split: Option<wgpu::WriteOnlyIter<'a, [u8; INSTANCE_BYTES]>> = None;
    for &range in ranges {
        let mut need = locals[range.chunk].entries[range.entry].count as usize;
        let Some(places) = outs
            .get_mut(range.chunk)
            .and_then(|outs| outs.get_mut(range.entry))
        else {
            continue;
        };
        while need > 0 {
            if let Some(one) = split.as_mut().and_then(Iterator::next) {
                places.push(StagingPlace::One(one));
                need -= 1;
                continue;
            }
            split = None;
            match blocks.next() {
                Some(block) if need >= STAGING_BLOCK => {
                    places.push(StagingPlace::Block(block));
                    need -= STAGING_BLOCK;
                }
                Some(block) => split = Some(block.into_iter()),
                None => match tail.next() {
                    Some(one) => {
                        places.push(StagingPlace::One(one));
                        need -= 1;
                    }
                    None => break,
                },
            }
        }
    }
    outs
}
