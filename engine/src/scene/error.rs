//! Typed errors of the scene layer. Every variant names the file it is about and keeps the
//! error that caused it, so a scene error still says which OBJ line broke.
use crate::assets::{CubemapError, FileReadError, ObjError, T3dError, TextureError};
use crate::ron_file::RonFileError;
use std::path::{Path, PathBuf};

/// Why a model file (`.obj` with its MTL files, or `.t3d`) could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// The OBJ could not be imported; the source carries its file and line.
    #[error("{source}")]
    Obj {
        /// The model file.
        path: PathBuf,
        /// Why; names the file (and line).
        #[source]
        source: ObjError,
    },
    /// The `.t3d` file could not be read.
    #[error("{source}")]
    T3d {
        /// The model file.
        path: PathBuf,
        /// Why; names the file.
        #[source]
        source: T3dError,
    },
    /// Neither `.obj` nor `.t3d`.
    #[error("{}: a mesh must be an .obj or .t3d file", path.display())]
    UnsupportedExtension {
        /// The file.
        path: PathBuf,
    },
}

/// A scene file that could not be read or makes no sense, or a model that could not be spawned.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// The scene file could not be read (missing, not a regular file, too large, not UTF-8).
    #[error("cannot read the scene: {source}")]
    Read {
        /// Why; it names the file.
        #[source]
        source: FileReadError,
    },
    /// RON syntax or a field of the wrong type, or a value that parses but is wrong (an
    /// unknown parent, a bad number, a name used twice); names the scene file and line.
    #[error(transparent)]
    File(#[from] RonFileError),
    /// An entity's mesh could not be loaded.
    #[error("{}:{line}: entity `{entity}`: cannot load its mesh: {source}", path.display())]
    Mesh {
        /// The scene file.
        path: PathBuf,
        /// 1-based line of the entity.
        line: usize,
        /// The entity's (or scatter's) name.
        entity: String,
        /// Why the model failed; names the model file (and line).
        #[source]
        source: Box<ModelError>,
    },
    /// The scene's `terrain` descriptor or one of its images could not be loaded.
    #[error("{}:{line}: cannot load the terrain: {source}", path.display())]
    Terrain {
        /// The scene file.
        path: PathBuf,
        /// 1-based line of the `terrain` field.
        line: usize,
        /// Why; names the descriptor or image.
        #[source]
        source: Box<crate::terrain::TerrainError>,
    },
    /// The scene's `skybox` folder could not be loaded as a cubemap.
    #[error("{}:{line}: cannot load the skybox: {source}", path.display())]
    Skybox {
        /// The scene file.
        path: PathBuf,
        /// 1-based line of the `skybox` field.
        line: usize,
        /// Why; names the face file.
        #[source]
        source: Box<CubemapError>,
    },
    /// A model given to [`spawn_model`](super::spawn_model) could not be loaded.
    #[error(transparent)]
    Model(Box<ModelError>),
}

impl From<ModelError> for SceneError {
    fn from(e: ModelError) -> Self {
        SceneError::Model(Box::new(e))
    }
}

impl SceneError {
    /// The scene (or model) file the error is about.
    pub fn path(&self) -> &Path {
        match self {
            SceneError::Read { source } => source.path(),
            SceneError::File(e) => e.path(),
            SceneError::Mesh { path, .. }
            | SceneError::Skybox { path, .. }
            | SceneError::Terrain { path, .. } => path,
            SceneError::Model(m) => m.path(),
        }
    }
}

impl ModelError {
    /// The model file the error is about (the source may name an MTL it uses).
    pub fn path(&self) -> &Path {
        match self {
            ModelError::Obj { path, .. }
            | ModelError::T3d { path, .. }
            | ModelError::UnsupportedExtension { path } => path,
        }
    }
}

/// Why a watched asset edited on disk was not swapped in; the last good copy stays.
#[derive(Debug, thiserror::Error)]
pub enum ReloadError {
    /// The edited mesh could not be imported.
    #[error("hot reload kept the last good mesh: {source}")]
    Model {
        /// Why; names the file and line.
        #[source]
        source: ModelError,
    },
    /// An edited MTL file has lines or references the importer had to drop.
    #[error("hot reload kept the last good materials: {message}")]
    Materials {
        /// The MTL (or OBJ) file concerned.
        path: PathBuf,
        /// The importer's warning, `file:line: what`.
        message: String,
    },
    /// An edited terrain file could not be loaded.
    #[error("hot reload kept the last good terrain: {source}")]
    Terrain {
        /// Why; names the file.
        #[source]
        source: crate::terrain::TerrainError,
    },
    /// An edited skybox face could not be loaded (or no longer matches the others).
    #[error("hot reload kept the last good skybox: {source}")]
    Skybox {
        /// Why; names the face file.
        #[source]
        source: CubemapError,
    },
    /// The edited texture could not be decoded.
    #[error("hot reload kept the last good texture: {source}")]
    Texture {
        /// Why; names the file.
        #[source]
        source: TextureError,
    },
}
