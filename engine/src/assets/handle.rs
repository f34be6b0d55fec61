//! Shared assets: an [`Assets<T>`] resource owns every loaded `T`; entities hold a cheap typed
//! [`Handle<T>`]. Loading the same file twice returns the same handle, so each file is read once.

use std::collections::HashMap;
use std::fmt;
use std::hash::{Hash, Hasher};
use std::marker::PhantomData;
use std::path::{Path, PathBuf};

use bevy_ecs::resource::Resource;

use super::error::TextureError;
use super::texture::{TextureData, TextureRole, load_texture_for_role};

/// A typed index into an [`Assets<T>`]. Copy it freely. Indices are never reused: after
/// [`Assets::remove`] a handle simply finds nothing.
pub struct Handle<T> {
    index: u32,
    _marker: PhantomData<fn() -> T>,
}

impl<T> Handle<T> {
    /// The position of the asset in its store.
    pub fn index(self) -> u32 {
        self.index
    }
}

impl<T> Clone for Handle<T> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<T> Copy for Handle<T> {}
impl<T> PartialEq for Handle<T> {
    fn eq(&self, other: &Self) -> bool {
        self.index == other.index
    }
}
impl<T> Eq for Handle<T> {}
impl<T> Hash for Handle<T> {
    fn hash<H: Hasher>(&self, state: &mut H) {
        self.index.hash(state);
    }
}
impl<T> fmt::Debug for Handle<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Handle<{}>({})", std::any::type_name::<T>(), self.index)
    }
}

/// One stored asset: the value (absent once removed), how many times it was replaced, and the
/// file it came from.
struct Slot<T> {
    asset: Option<T>,
    generation: u32,
    source: Option<(PathBuf, u32)>,
}

/// The store of every loaded `T`, a bevy_ecs resource. Written by loading code (startup systems,
/// tools, hot reload), read by the renderer when it uploads and draws.
///
/// Each asset has a **generation** that [`Assets::replace`] bumps: GPU caches keyed by handle
/// compare it to know when to upload again. Removed assets leave an empty slot, so handles are
/// never reused for another asset.
#[derive(Resource)]
pub struct Assets<T: Send + Sync + 'static> {
    slots: Vec<Slot<T>>,
    by_key: HashMap<(PathBuf, u32), Handle<T>>,
}

impl<T: Send + Sync + 'static> Default for Assets<T> {
    fn default() -> Self {
        Assets {
            slots: Vec::new(),
            by_key: HashMap::new(),
        }
    }
}

impl<T: Send + Sync + 'static> fmt::Debug for Assets<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Assets")
            .field("type", &std::any::type_name::<T>())
            .field("len", &self.len())
            .finish()
    }
}

/// The key a path is stored under: canonical when the file exists, so `a/../b.png` and `b.png`
/// are the same asset.
fn key_path(path: &Path) -> PathBuf {
    path.canonicalize()
        .unwrap_or_else(|_| super::material::absolute(path))
}

impl<T: Send + Sync + 'static> Assets<T> {
    /// Adds an asset that has no file.
    pub fn add(&mut self, asset: T) -> Handle<T> {
        let index = u32::try_from(self.slots.len()).unwrap_or(u32::MAX);
        self.slots.push(Slot {
            asset: Some(asset),
            generation: 0,
            source: None,
        });
        Handle {
            index,
            _marker: PhantomData,
        }
    }

    /// Adds an asset read from the file at `path` by a loader that keeps its own cache (a
    /// model importer): [`Self::path`] names the file, so the renderer may drop the CPU copy
    /// after upload and read the file again when it needs the data back (a lost GPU device),
    /// but [`Self::get_or_load`] does not return it for that path.
    pub fn add_from_file(&mut self, asset: T, path: &Path) -> Handle<T> {
        let handle = self.add(asset);
        if let Some(slot) = self.slots.get_mut(handle.index as usize) {
            // A tag no `get_or_load` uses: the path is recorded, not registered.
            slot.source = Some((key_path(path), u32::MAX));
        }
        handle
    }

    /// The asset behind a handle; `None` once removed.
    pub fn get(&self, handle: Handle<T>) -> Option<&T> {
        self.slots
            .get(handle.index as usize)
            .and_then(|s| s.asset.as_ref())
    }

    /// The asset behind a handle, to change in place. Changing it this way does **not** bump the
    /// generation; use [`Assets::replace`] for a change the GPU must see.
    pub fn get_mut(&mut self, handle: Handle<T>) -> Option<&mut T> {
        self.slots
            .get_mut(handle.index as usize)
            .and_then(|s| s.asset.as_mut())
    }

    /// Swaps in a new value for an existing asset and bumps its generation, so every holder of
    /// the handle sees the new value and GPU caches upload it again. Returns the old value, or
    /// `None` (and stores nothing) when the handle is not in this store or was removed.
    pub fn replace(&mut self, handle: Handle<T>, asset: T) -> Option<T> {
        let slot = self.slots.get_mut(handle.index as usize)?;
        let old = slot
            .asset
            .as_mut()
            .map(|old| std::mem::replace(old, asset))?;
        slot.generation = slot.generation.wrapping_add(1);
        Some(old)
    }

    /// How many times the asset was replaced; `None` for an unknown or removed handle.
    pub fn generation(&self, handle: Handle<T>) -> Option<u32> {
        self.slots
            .get(handle.index as usize)
            .filter(|s| s.asset.is_some())
            .map(|s| s.generation)
    }

    /// Removes an asset and forgets its file, so a later load of the same path reads it again.
    pub fn remove(&mut self, handle: Handle<T>) -> Option<T> {
        let slot = self.slots.get_mut(handle.index as usize)?;
        if let Some(key) = slot.source.take() {
            self.by_key.remove(&key);
        }
        slot.asset.take()
    }

    /// The file an asset was loaded from (its canonical path), if any.
    pub fn path(&self, handle: Handle<T>) -> Option<&Path> {
        self.slots
            .get(handle.index as usize)
            .filter(|s| s.asset.is_some())
            .and_then(|s| s.source.as_ref())
            .map(|(p, _)| p.as_path())
    }

    /// Every stored asset with its handle.
    pub fn iter(&self) -> impl Iterator<Item = (Handle<T>, &T)> {
        self.slots.iter().enumerate().filter_map(|(i, s)| {
            let asset = s.asset.as_ref()?;
            let handle = Handle {
                index: u32::try_from(i).ok()?,
                _marker: PhantomData,
            };
            Some((handle, asset))
        })
    }

    /// Number of stored (not removed) assets.
    pub fn len(&self) -> usize {
        self.slots.iter().filter(|s| s.asset.is_some()).count()
    }

    /// Whether the store holds no asset.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The handle of the file at `path`, loading it with `load` the first time only. A failed
    /// load stores nothing and is retried on the next call.
    pub fn get_or_load<E>(
        &mut self,
        path: &Path,
        load: impl FnOnce(&Path) -> Result<T, E>,
    ) -> Result<Handle<T>, E> {
        self.get_or_load_tagged(path, 0, load)
    }

    fn get_or_load_tagged<E>(
        &mut self,
        path: &Path,
        tag: u32,
        load: impl FnOnce(&Path) -> Result<T, E>,
    ) -> Result<Handle<T>, E> {
        let key = (key_path(path), tag);
        if let Some(&h) = self.by_key.get(&key) {
            return Ok(h);
        }
        let asset = load(path)?;
        let h = self.add(asset);
        if let Some(slot) = self.slots.get_mut(h.index as usize) {
            slot.source = Some(key.clone());
        }
        self.by_key.insert(key, h);
        Ok(h)
    }
}

impl Assets<TextureData> {
    /// The role the texture at `handle` was loaded for by [`Self::load_texture`] (`None` for
    /// a texture loaded or added another way).
    pub fn role(&self, handle: Handle<TextureData>) -> Option<TextureRole> {
        let tag = self
            .slots
            .get(handle.index as usize)
            .filter(|s| s.asset.is_some())?
            .source
            .as_ref()?
            .1;
        [
            TextureRole::Diffuse,
            TextureRole::Specular,
            TextureRole::Glow,
            TextureRole::Normal,
        ]
        .into_iter()
        .find(|role| *role as u32 + 1 == tag)
    }

    /// The handle of the texture at `path` for `role`, loaded once. A missing or broken file
    /// gets the role's fallback texture and **one** warning (logged and returned as `Err` in
    /// the second field the first time); later calls for the same path return the same fallback
    /// handle silently.
    pub fn load_texture(
        &mut self,
        path: &Path,
        role: TextureRole,
        max_dimension: u32,
    ) -> (Handle<TextureData>, Option<TextureError>) {
        let mut failure = None;
        let handle = self.get_or_load_tagged(path, role as u32 + 1, |p| {
            Ok::<_, TextureError>(match load_texture_for_role(p, role, max_dimension) {
                Ok(t) => t,
                Err(e) => {
                    log::warn!("{e}; using the {role:?} fallback texture");
                    failure = Some(e);
                    TextureData::fallback(role)
                }
            })
        });
        match handle {
            Ok(h) => (h, failure),
            // The closure never fails; keep the compiler honest without a panic.
            Err(e) => (self.add(TextureData::fallback(role)), Some(e)),
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn loading_the_same_path_twice_returns_the_same_handle() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("a.txt");
        std::fs::write(&f, b"hello").unwrap();
        std::fs::create_dir(dir.path().join("x")).unwrap();
        let mut assets: Assets<Vec<u8>> = Assets::default();
        let mut loads = 0;
        let mut load = |p: &Path| {
            loads += 1;
            std::fs::read(p)
        };
        let a = assets.get_or_load(&f, &mut load).unwrap();
        let b = assets
            .get_or_load(&dir.path().join("./x/../a.txt"), &mut load)
            .unwrap();
        assert_eq!(a, b, "same file, same handle");
        assert_eq!(loads, 1, "the file is read once");
        assert_eq!(assets.get(a).unwrap(), b"hello");
    }

    #[test]
    fn broken_texture_warns_once_and_shares_the_fallback() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("missing.png");
        let mut assets: Assets<TextureData> = Assets::default();
        let (a, err) = assets.load_texture(&f, TextureRole::Specular, 4096);
        assert!(
            err.unwrap().to_string().contains("missing.png"),
            "error names the path"
        );
        let (b, err2) = assets.load_texture(&f, TextureRole::Specular, 4096);
        assert_eq!(a, b);
        assert!(
            err2.is_none(),
            "second use of a broken path must not warn again"
        );
        assert_eq!(
            assets.get(a).unwrap().mips[0].data,
            vec![0, 0, 0, 255],
            "black specular"
        );
    }

    #[test]
    fn replace_bumps_the_generation_and_remove_frees_the_path() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("a.txt");
        std::fs::write(&f, b"one").unwrap();
        let mut assets: Assets<Vec<u8>> = Assets::default();
        let h = assets.get_or_load(&f, |p| std::fs::read(p)).unwrap();
        assert_eq!(assets.generation(h), Some(0));
        assert_eq!(assets.path(h), Some(f.canonicalize().unwrap().as_path()));
        assert_eq!(assets.replace(h, b"two".to_vec()).unwrap(), b"one");
        assert_eq!(
            assets.generation(h),
            Some(1),
            "replace bumps the generation"
        );
        assert_eq!(assets.get(h).unwrap(), b"two");
        assert_eq!(assets.remove(h).unwrap(), b"two");
        assert!(assets.get(h).is_none(), "a removed asset is gone");
        assert_eq!(assets.generation(h), None);
        assert!(
            assets.replace(h, Vec::new()).is_none(),
            "nothing replaces a removed asset"
        );
        assert_eq!(assets.len(), 0);
        let again = assets.get_or_load(&f, |p| std::fs::read(p)).unwrap();
        assert_ne!(again, h, "handles are never reused");
        assert_eq!(assets.iter().count(), 1);
    }

    #[test]
    fn assets_is_a_resource() {
        let mut world = bevy_ecs::world::World::new();
        world.insert_resource(Assets::<TextureData>::default());
        let h = world
            .resource_mut::<Assets<TextureData>>()
            .add(TextureData::fallback(TextureRole::Diffuse));
        assert!(world.resource::<Assets<TextureData>>().get(h).is_some());
    }
}
