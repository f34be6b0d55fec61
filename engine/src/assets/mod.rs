//! Assets: OBJ/MTL import with an import report, the `.t3d` binary mesh format and its cache,
//! textures with mip chains, and shared typed handles.
//!
//! Data flow: [`load_obj_cached`] (or [`import_obj`]) turns an `.obj` into a [`Model`]: CPU-side
//! [`MeshData`] in engine space (left-handed, +Y up, +Z forward), one [`Material`] per submesh slot,
//! and an [`ImportReport`] of everything that was repaired. [`load_texture_or_fallback`] turns the
//! material's texture paths into [`TextureData`] (RGBA8 plus mips); [`load_cubemap_folder`] six
//! faces into a [`CubemapData`] (a skybox). [`Assets`] and [`Handle`] share
//! each loaded file between every entity that uses it. Nothing here touches the GPU.

mod cache;
mod cubemap;
mod encoding;
mod error;
mod handle;
mod hash;
pub mod io;
mod material;
mod mesh;
mod normals;
mod obj;
mod report;
mod restore;
mod shapes;
mod t3d;
mod tangents;
mod texture;

pub use cache::{cache_path_for, load_obj_cached};
pub use cubemap::{
    CubeFace, CubemapData, cubemap_folder_paths, direction_from_face_uv, face_uv_from_direction,
    load_cubemap, load_cubemap_folder,
};
pub use error::{AssetError, CubemapError, ObjError, T3dError, TextureError};
pub use handle::{Assets, Handle};
pub use hash::{SourceStamp, source_hash};
pub use io::{FileReadError, read_regular_file};
pub use material::{Material, resolve_texture_path};
pub use mesh::{Aabb, MeshData, Submesh, Vertex};
pub use obj::{IMPORTER_VERSION, ImportOptions, Model, import_obj, import_obj_bytes};
pub use report::{ImportReport, ImportWarning, WarningKind};
pub use restore::RestoreCpuData;
pub use t3d::{
    T3D_FORMAT_VERSION, T3D_MAGIC, T3dFile, read_t3d, read_t3d_bytes, write_t3d, write_t3d_bytes,
};
pub use texture::{
    ColorSpace, FLAT_NORMAL_RGBA, HEIGHT_MAP_SLOPE_SCALE, MipLevel, TextureData, TextureRole,
    height_to_normal_map, load_texture, load_texture_bytes, load_texture_for_role,
    load_texture_or_fallback,
};
