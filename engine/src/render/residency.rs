//! GPU residency: the one cache of the GPU copies of assets, used for meshes and textures (the
//! renderer), cubemaps (the skybox pass) and terrain maps (the terrain pass).
//!
//! A [`Residency`] keys each GPU copy by the asset's [`Handle`] and records the asset
//! generation it was made from ([`Assets::generation`]) and the last frame it was drawn. It
//! uploads what has no copy of its current generation, handing the uploader the copy of the
//! older generation so that a reload of the same shape is written into the existing GPU
//! objects ([`GpuTexture::update`](super::GpuTexture::update),
//! [`GpuMesh::update`](super::GpuMesh::update)); it releases the CPU copy after the upload
//! where the asset can be read again from its files (a renderer that loses its device needs
//! it back: see [`Renderer::recover`](super::Renderer::recover)); it frees what no entity uses
//! any more, what left its store and older generations ([`Residency::sweep`]); and it counts
//! the bytes it holds.
use crate::assets::{Assets, CubemapData, Handle, MeshData, TextureData};
use crate::terrain::TerrainData;
use std::collections::{HashMap, HashSet};

/// An asset whose CPU copy the renderer may drop once it is on the GPU.
pub trait CpuData: Send + Sync + 'static {
    /// Whether the CPU copy was released (only a GPU copy, or a file, has the data).
    fn is_released(&self) -> bool;
    /// Drops the CPU copy, keeping what CPU code still reads (bounds, sizes).
    fn release_cpu_data(&mut self);
    /// Whether the asset names the files it was read from (then it can be read again).
    fn has_sources(&self) -> bool {
        false
    }
}

impl CpuData for MeshData {
    fn is_released(&self) -> bool {
        MeshData::is_released(self)
    }
    fn release_cpu_data(&mut self) {
        MeshData::release_cpu_data(self);
    }
}

impl CpuData for TextureData {
    fn is_released(&self) -> bool {
        TextureData::is_released(self)
    }
    fn release_cpu_data(&mut self) {
        TextureData::release_cpu_data(self);
    }
}

impl CpuData for CubemapData {
    fn is_released(&self) -> bool {
        CubemapData::is_released(self)
    }
    fn release_cpu_data(&mut self) {
        CubemapData::release_cpu_data(self);
    }
    fn has_sources(&self) -> bool {
        !self.sources.is_empty()
    }
}

/// A terrain's releasable part is its colour and normal maps: the heights stay for
/// [`Terrain::height_at`](crate::terrain::Terrain::height_at).
impl CpuData for TerrainData {
    fn is_released(&self) -> bool {
        [&self.color, &self.normal]
            .into_iter()
            .flatten()
            .any(TextureData::is_released)
    }
    fn release_cpu_data(&mut self) {
        for map in [&mut self.color, &mut self.normal].into_iter().flatten() {
            map.release_cpu_data();
        }
    }
    fn has_sources(&self) -> bool {
        !self.sources.is_empty()
    }
}

/// Whether the asset at `handle` of `assets` can be read again from its files: loaded from a
/// file ([`Assets::path`]) or naming its sources.
pub fn restorable<A: CpuData>(assets: &Assets<A>, handle: Handle<A>) -> bool {
    assets.path(handle).is_some() || assets.get(handle).is_some_and(CpuData::has_sources)
}

/// A GPU copy: how many bytes of GPU memory it holds.
pub trait GpuBytes {
    /// Bytes of GPU memory.
    fn gpu_bytes(&self) -> u64;
}

impl<T: GpuBytes> GpuBytes for Option<T> {
    fn gpu_bytes(&self) -> u64 {
        self.as_ref().map_or(0, GpuBytes::gpu_bytes)
    }
}

/// One GPU copy: the asset generation it was made from and the last frame it was drawn.
#[derive(Debug)]
pub struct Resident<G> {
    /// [`Assets::generation`] of the asset when it was uploaded.
    pub generation: u32,
    /// The last frame that drew it.
    pub last_used: u64,
    /// The GPU objects.
    pub gpu: G,
}

/// What [`Residency::ensure`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ensured {
    /// The copy of the current generation was resident (marked used).
    Current,
    /// It was uploaded now.
    Uploaded,
    /// Nothing to upload: the asset left its store, or its CPU copy was released with no copy
    /// of this generation on the GPU (warned once).
    Unavailable,
}

/// The GPU copies of the assets of one [`Assets<A>`] store, as `G`.
#[derive(Debug)]
pub struct Residency<A, G> {
    /// What the assets are, for the log ("mesh", "texture").
    what: &'static str,
    entries: HashMap<Handle<A>, Resident<G>>,
    /// (handle index, generation) found released with no GPU copy, warned about once each.
    warned_released: HashSet<(u32, u32)>,
}

impl<A: CpuData, G: GpuBytes> Residency<A, G> {
    /// An empty cache of `what` ("mesh", "texture", ...).
    pub fn new(what: &'static str) -> Self {
        Self {
            what,
            entries: HashMap::new(),
            warned_released: HashSet::new(),
        }
    }

    /// The copy of `handle` of the asset's current generation in `assets`, if resident.
    pub fn current(&self, handle: Handle<A>, assets: Option<&Assets<A>>) -> Option<&Resident<G>> {
        let generation = assets?.generation(handle)?;
        self.entries
            .get(&handle)
            .filter(|r| r.generation == generation)
    }

    /// The copy of `handle`, of whatever generation.
    pub fn get(&self, handle: Handle<A>) -> Option<&Resident<G>> {
        self.entries.get(&handle)
    }

    /// The copy of `handle`, of whatever generation, to change (a pass's own state in it).
    pub fn get_mut(&mut self, handle: Handle<A>) -> Option<&mut Resident<G>> {
        self.entries.get_mut(&handle)
    }

    /// Marks `handle` drawn at `frame` when its copy of `generation` is resident; `false`
    /// when it has none (it needs an upload).
    pub fn mark_used(&mut self, handle: Handle<A>, generation: u32, frame: u64) -> bool {
        match self.entries.get_mut(&handle) {
            Some(r) if r.generation == generation => {
                r.last_used = frame;
                true
            }
            _ => false,
        }
    }

    /// Makes the copy of `handle`'s current generation resident: marks it used at `frame` when
    /// it is, else uploads it with `upload`, which is handed the asset and the copy of an
    /// older generation (`None` without one) to update in place where the shapes agree. After
    /// an upload that made something the CPU copy is released, unless `keep` or the asset
    /// cannot be read again from its files ([`restorable`]).
    pub fn ensure(
        &mut self,
        assets: &mut Assets<A>,
        handle: Handle<A>,
        frame: u64,
        keep: bool,
        upload: impl FnOnce(&A, Option<G>) -> G,
    ) -> Ensured {
        let Some(generation) = assets.generation(handle) else {
            return Ensured::Unavailable;
        };
        if self.mark_used(handle, generation, frame) {
            return Ensured::Current;
        }
        let keep = keep || !restorable(assets, handle);
        let Some(data) = assets.get_mut(handle) else {
            return Ensured::Unavailable;
        };
        if data.is_released() {
            if self.warned_released.insert((handle.index(), generation)) {
                log::warn!(
                    "{} {} has no CPU data to upload (released by another renderer?); list it \
                     in RetainCpuData to keep it",
                    self.what,
                    handle.index()
                );
            }
            return Ensured::Unavailable;
        }
        let previous = self.entries.remove(&handle).map(|r| r.gpu);
        let gpu = upload(data, previous);
        // An upload that made nothing (the device refused it) keeps the data: a later
        // generation, or another renderer, may still need it.
        if !keep && gpu.gpu_bytes() > 0 {
            data.release_cpu_data();
        }
        self.entries.insert(
            handle,
            Resident {
                generation,
                last_used: frame,
                gpu,
            },
        );
        Ensured::Uploaded
    }

    /// Frees the copies of assets that left `assets`, of older generations, and those `used`
    /// does not name — except where the CPU copy was released: the GPU copy is then the only
    /// one left, so it stays while the asset is in its store (remove the asset to free it).
    pub fn sweep(&mut self, assets: Option<&Assets<A>>, used: impl Fn(Handle<A>) -> bool) {
        self.entries.retain(|h, r| {
            let Some(asset) = assets.and_then(|a| a.get(*h)) else {
                return false;
            };
            let current = assets.and_then(|a| a.generation(*h)) == Some(r.generation);
            current && (used(*h) || asset.is_released())
        });
        self.warned_released.clear();
    }

    /// Keeps only the copies for which `keep` holds.
    pub fn retain(&mut self, mut keep: impl FnMut(Handle<A>, &Resident<G>) -> bool) {
        self.entries.retain(|h, r| keep(*h, r));
    }

    /// Whether a resident copy was not drawn at `frame`.
    pub fn has_undrawn(&self, frame: u64) -> bool {
        self.entries.values().any(|r| r.last_used != frame)
    }

    /// Every resident copy with its handle.
    pub fn iter(&self) -> impl Iterator<Item = (Handle<A>, &Resident<G>)> {
        self.entries.iter().map(|(h, r)| (*h, r))
    }

    /// The handles of every resident copy.
    #[cfg(test)]
    pub fn handles(&self) -> Vec<Handle<A>> {
        self.entries.keys().copied().collect()
    }

    /// Copies held.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// Whether no copy is held.
    #[cfg(test)]
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// Bytes of GPU memory the copies hold.
    pub fn bytes(&self) -> u64 {
        self.entries.values().map(|r| r.gpu.gpu_bytes()).sum()
    }

    /// Drops every copy (their device is gone, or the cache is cleared).
    pub fn clear(&mut self) {
        self.entries.clear();
        self.warned_released.clear();
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;
    use crate::assets::ColorSpace;

    #[derive(Debug, PartialEq)]
    struct Fake {
        bytes: u64,
        /// How many uploads made this object (1) or updated it in place (more).
        writes: u32,
    }

    impl GpuBytes for Fake {
        fn gpu_bytes(&self) -> u64 {
            self.bytes
        }
    }

    fn texture(side: u32) -> TextureData {
        TextureData::from_rgba8(
            side,
            side,
            vec![255; (side * side * 4) as usize],
            ColorSpace::Srgb,
        )
        .expect("a square of white")
    }

    /// Uploads `data` as a [`Fake`] of its texel bytes, updating `old` in place when the size
    /// is the same.
    fn upload(data: &TextureData, old: Option<Fake>) -> Fake {
        let bytes = data.texel_bytes() as u64;
        match old {
            Some(old) if old.bytes == bytes => Fake {
                bytes,
                writes: old.writes + 1,
            },
            _ => Fake { bytes, writes: 1 },
        }
    }

    #[test]
    fn uploads_once_per_generation_and_updates_in_place() {
        let mut assets = Assets::<TextureData>::default();
        let h = assets.add(texture(4));
        let mut cache = Residency::<TextureData, Fake>::new("texture");
        assert_eq!(
            cache.ensure(&mut assets, h, 1, false, upload),
            Ensured::Uploaded
        );
        assert_eq!(
            cache.ensure(&mut assets, h, 2, false, upload),
            Ensured::Current
        );
        assert_eq!(cache.get(h).map(|r| r.last_used), Some(2));
        // Made in code (no file): its CPU copy stays, since nothing could read it again.
        assert!(!assets.get(h).unwrap().is_released());
        let small = texture(4).texel_bytes() as u64;
        assert_eq!(cache.bytes(), small);
        // A reload of the same size is written into the same object.
        assets.replace(h, texture(4));
        assert_eq!(
            cache.ensure(&mut assets, h, 3, false, upload),
            Ensured::Uploaded
        );
        assert_eq!(cache.get(h).map(|r| r.gpu.writes), Some(2));
        // Another size makes a new object.
        assets.replace(h, texture(8));
        assert_eq!(
            cache.ensure(&mut assets, h, 4, false, upload),
            Ensured::Uploaded
        );
        let large = texture(8).texel_bytes() as u64;
        let fresh = Fake {
            bytes: large,
            writes: 1,
        };
        assert_eq!(cache.get(h).map(|r| &r.gpu), Some(&fresh));
        assert_eq!((cache.len(), cache.bytes()), (1, large));
    }

    #[test]
    fn releases_the_cpu_copy_of_what_a_file_can_restore() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("t.png");
        std::fs::write(&file, b"x").unwrap();
        let mut assets = Assets::<TextureData>::default();
        let from_file = assets
            .get_or_load(&file, |_| Ok::<_, ()>(texture(2)))
            .unwrap();
        let kept = assets.get_or_load(&dir.path().join("k.png"), |_| Ok::<_, ()>(texture(2)));
        let kept = kept.unwrap();
        let mut cache = Residency::<TextureData, Fake>::new("texture");
        cache.ensure(&mut assets, from_file, 1, false, upload);
        cache.ensure(&mut assets, kept, 1, true, upload);
        assert!(assets.get(from_file).unwrap().is_released());
        assert!(!assets.get(kept).unwrap().is_released(), "`keep` keeps it");
        // Released with no GPU copy (another cache): nothing to upload.
        let mut other = Residency::<TextureData, Fake>::new("texture");
        assert_eq!(
            other.ensure(&mut assets, from_file, 1, false, upload),
            Ensured::Unavailable
        );
    }

    #[test]
    fn sweep_frees_the_unused_the_removed_and_the_replaced() {
        let mut assets = Assets::<TextureData>::default();
        let [used, unused, removed, replaced] = [(); 4].map(|_| assets.add(texture(2)));
        let mut cache = Residency::<TextureData, Fake>::new("texture");
        for h in [used, unused, removed, replaced] {
            cache.ensure(&mut assets, h, 1, false, upload);
        }
        assets.remove(removed);
        assets.replace(replaced, texture(2));
        cache.sweep(Some(&assets), |h| h != unused);
        let mut left = cache.handles();
        left.sort_by_key(|h| h.index());
        assert_eq!(left, vec![used], "only the used, current copy stays");
        assert!(cache.has_undrawn(2));
        cache.clear();
        assert!(cache.is_empty());
    }
}
