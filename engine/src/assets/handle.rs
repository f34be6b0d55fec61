//! Shared assets: an [`Assets<T>`] resource owns every loaded `T`; entities hold a cheap typed
//! [`Handle<T>`]. Loading the same file twice returns the same handle, so each file is read once.

use std::collections::HashMap;
use std::fmt;
use std::hash::{Hash, Hasher};
use std::marker::PhantomData;
use std::path::{Path, PathBuf};

use bevy_ecs::resource::Resource;

use super::error::TextureError;
use super::texture::{TextureData, TextureRole, load_texture};

/// A typed index into an [`Assets<T>`]. Copy it freely; it stays valid as long as the
/// `Assets<T>` it came from (assets are never removed).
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

/// The store of every loaded `T`, a bevy_ecs resource. Written by loading code (startup systems
/// or tools), read by the renderer when it uploads and draws.
#[derive(Resource)]
pub struct Assets<T: Send + Sync + 'static> {
    items: Vec<T>,
    by_key: HashMap<(PathBuf, u32), Handle<T>>,
}

impl<T: Send + Sync + 'static> Default for Assets<T> {
    fn default() -> Self {
        Assets {
            items: Vec::new(),
            by_key: HashMap::new(),
        }
    }
}

impl<T: Send + Sync + 'static> fmt::Debug for Assets<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Assets")
            .field("type", &std::any::type_name::<T>())
            .field("len", &self.items.len())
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
        let index = u32::try_from(self.items.len()).unwrap_or(u32::MAX);
        self.items.push(asset);
        Handle {
            index,
            _marker: PhantomData,
        }
    }

    /// The asset behind a handle.
    pub fn get(&self, handle: Handle<T>) -> Option<&T> {
        self.items.get(handle.index as usize)
    }

    /// Number of stored assets.
    pub fn len(&self) -> usize {
        self.items.len()
    }

    /// Whether the store is empty.
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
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
        self.by_key.insert(key, h);
        Ok(h)
    }
}

impl Assets<TextureData> {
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
            Ok::<_, TextureError>(match load_texture(p, role.color_space(), max_dimension) {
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
    fn assets_is_a_resource() {
        let mut world = bevy_ecs::world::World::new();
        world.insert_resource(Assets::<TextureData>::default());
        let h = world
            .resource_mut::<Assets<TextureData>>()
            .add(TextureData::fallback(TextureRole::Diffuse));
        assert!(world.resource::<Assets<TextureData>>().get(h).is_some());
    }
}
