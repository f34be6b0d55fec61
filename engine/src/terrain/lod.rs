//! Continuous distance-dependent level of detail (CDLOD, Strugar 2010), CPU part: the node
//! quadtree with height bounds, the selection of patches for a viewpoint, and the vertex morph
//! that the terrain shader (`shaders/terrain.wgsl`, `morph_sample`) mirrors.
//!
//! **Nodes.** A leaf (level 0) covers `grid` × `grid` sample quads; a node at level `m` covers
//! `grid · 2^m` of them and is drawn with the same `grid` × `grid` mesh, one vertex every
//! `2^m` samples. The root is the whole field, so a field of side `2^n + 1` has
//! `n - log2(grid) + 1` levels. Every node keeps the minimum and maximum of the samples it
//! covers (edges included): its bounding box.
//!
//! **Ranges.** Level `m` is drawn out to `range(m) = range(0) · 2^m` from the camera (3D
//! distance to the node's box); the root's range is unbounded. A node is split when its box
//! reaches into its children's range, otherwise drawn whole; a child whose box does not reach
//! its own range is drawn by its parent, as a quarter of the parent's mesh (an index range).
//! Over the last `morph_fraction` of its range band, `range(m-1)..range(m)`, every vertex of
//! a level-`m` patch slides onto the next coarser grid (odd grid vertices onto their even
//! neighbour), so a patch is already shaped like its coarser neighbour where they meet: no
//! popping, no stitching, no cracks.
//!
//! **Why it has no cracks.** A level-`m+1` patch lies wholly beyond `range(m)`, so the
//! level-`m` vertices on the edge they share are fully morphed (`k = 1`, exactly on the coarse
//! grid's vertices). The level-`m` patch lies inside a level-`m` node that reaches `range(m)`,
//! so its points are within `range(m) + d(m)`, `d(m)` the largest box diagonal of level `m`.
//! [`LodTree::new`] makes `range(0)` large enough that `range(m) + d(m)` is before the morph
//! of level `m+1` begins, so the coarse patch's vertices on that edge are not morphed (`k = 0`)
//! and the two edges coincide. The same bound keeps neighbours within one level of each
//! other. `terrain::lod::tests` checks both from many viewpoints.
//!
//! **Budget.** The defaults: `grid` 16 (512 triangles a patch, so culling is fine-grained and
//! a quarter is 128), `range_factor` 5 (`range(0)` = 5 leaf widths; each level then draws
//! about 100 patches in its band, quads stay a similar size on screen at every distance) and
//! `morph_fraction` 0.3. A 1025² field has 7 levels, a 4097² field 9. With culling off (the
//! worst case) the tests' rolling hills (4096 wide, 400 high) draw at most 147,200 triangles
//! over 1025² and 222,080 over 4097² from any of their viewpoints, under the 300,000 budget;
//! the frustum keeps about a quarter of that. The count grows with `range_factor`² and with
//! the number of levels, so a larger field needs no other setting.
//!
//! Everything here is in the terrain's local space: the field centred on the origin, heights
//! from 0 to `height_scale`. Callers subtract the terrain's translation from the camera and
//! the frustum planes ([`planes_to_local`]).
use super::data::TerrainData;
use glam::{Mat4, Vec2, Vec3, Vec4};

/// Level-of-detail settings (a scene may override them; [`Default`] meets the budget).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LodSettings {
    /// Quads per side of the shared patch mesh and of a leaf node (a power of two, 4..=256).
    pub grid: u32,
    /// `range(0)` in leaf node widths (at least; raised when the heights need it).
    pub range_factor: f32,
    /// Part of each level's range band over which its vertices morph (0.05..=0.5).
    pub morph_fraction: f32,
}

impl Default for LodSettings {
    fn default() -> Self {
        Self {
            grid: 16,
            range_factor: 5.0,
            morph_fraction: 0.3,
        }
    }
}

/// Which part of a node's mesh a patch draws.
pub const FULL: u8 = 4;

/// One patch to draw: a node at `level` drawn whole (`quadrant == FULL`) or one quarter of it
/// (`quadrant` = qx + 2·qz, qx and qz in 0..2 along +X and +Z), with the node's mesh.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Patch {
    /// Sample (column, row) of the node's minimum corner.
    pub origin: [u32; 2],
    /// The node's level (0 = leaf); its vertices are `2^level` samples apart.
    pub level: u32,
    /// [`FULL`] or the quadrant drawn.
    pub quadrant: u8,
}

/// Per-level morph constants: `k = clamp((distance - start) · scale, 0, 1)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Morph {
    /// Distance where the morph begins.
    pub start: f32,
    /// `1 / (end - start)`.
    pub scale: f32,
}

/// The root's morph: never (`k = 0` at any distance the field can have).
const NO_MORPH: Morph = Morph {
    start: 3.0e38,
    scale: 1.0,
};

/// The quadtree of a [`TerrainData`]: per-level node bounds, ranges and morph constants.
/// Built once per terrain (by the terrain pass, the bench and the tests); read by [`select`].
#[derive(Debug, Clone)]
pub struct LodTree {
    /// The settings it was built with.
    pub settings: LodSettings,
    /// Quads per side of the patch mesh: `settings.grid`, or the field's quads when fewer.
    pub grid: u32,
    /// Samples per side of the field.
    pub side: u32,
    /// World distance between samples.
    pub spacing: f32,
    /// World extent of the field.
    pub size: f32,
    /// World height of height 1.
    pub height_scale: f32,
    /// Levels (root = `levels - 1`).
    pub levels: u32,
    /// `range(m)` per level (the root's is infinite).
    pub ranges: Vec<f32>,
    /// Morph constants per level.
    pub morphs: Vec<Morph>,
    /// Per level, per node (row-major, `nodes_per_side(level)`²): (min, max) local height.
    bounds: Vec<Vec<(f32, f32)>>,
}

/// Why a [`LodTree`] cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LodError {
    /// `grid` is not a power of two in 4..=256, or the field has fewer than 4 quads a side.
    #[error(
        "terrain LOD grid {grid} must be a power of two in 4..=256 (field of {quads} quads a \
         side, at least 4)"
    )]
    BadGrid {
        /// The grid asked for.
        grid: u32,
        /// Quads per side of the field.
        quads: u32,
    },
    /// `range_factor` or `morph_fraction` out of range.
    #[error("terrain LOD settings out of range: {what}")]
    BadSettings {
        /// What is wrong.
        what: String,
    },
}

impl LodTree {
    /// Builds the tree of `data` with `settings`: node bounds bottom-up, then `range(0)` =
    /// the larger of `range_factor` leaf widths and what the crack-free bound needs for the
    /// field's steepest nodes (see the module doc), doubling per level.
    pub fn new(data: &TerrainData, settings: LodSettings) -> Result<Self, LodError> {
        let quads = data.side - 1;
        if !settings.grid.is_power_of_two() || !(4..=256).contains(&settings.grid) || quads < 4 {
            return Err(LodError::BadGrid {
                grid: settings.grid,
                quads,
            });
        }
        // A field smaller than one patch is one patch.
        let g = settings.grid.min(quads);
        if !(settings.range_factor.is_finite() && settings.range_factor >= 1.0) {
            return Err(LodError::BadSettings {
                what: format!("range_factor {} must be >= 1", settings.range_factor),
            });
        }
        if !(0.05..=0.5).contains(&settings.morph_fraction) {
            return Err(LodError::BadSettings {
                what: format!(
                    "morph_fraction {} must be in 0.05..=0.5",
                    settings.morph_fraction
                ),
            });
        }
        let levels = (quads / g).trailing_zeros() + 1;
        let spacing = data.spacing();
        let hs = data.height_scale;
        // Level 0 from the samples, edges included.
        let leaves = (quads / g) as usize;
        let mut level0 = Vec::with_capacity(leaves * leaves);
        for b in 0..leaves {
            for a in 0..leaves {
                let (mut lo, mut hi) = (f32::MAX, f32::MIN);
                for j in b * g as usize..=(b + 1) * g as usize {
                    let row = j * data.side as usize;
                    let xs = row + a * g as usize..=row + (a + 1) * g as usize;
                    for &h in data.heights.get(xs).unwrap_or(&[]) {
                        lo = lo.min(h);
                        hi = hi.max(h);
                    }
                }
                level0.push((lo * hs, hi * hs));
            }
        }
        let mut bounds = vec![level0];
        for m in 1..levels as usize {
            let n = leaves >> m;
            let child = &bounds[m - 1];
            let cn = n * 2;
            let mut level = Vec::with_capacity(n * n);
            for b in 0..n {
                for a in 0..n {
                    let mut lo = f32::MAX;
                    let mut hi = f32::MIN;
                    for (ca, cb) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                        if let Some(&(l, h)) = child.get((2 * b + cb) * cn + 2 * a + ca) {
                            lo = lo.min(l);
                            hi = hi.max(h);
                        }
                    }
                    level.push((lo, hi));
                }
            }
            bounds.push(level);
        }
        // range(m) (1 - f) >= diag(m) · margin for every level below the root.
        let f = settings.morph_fraction;
        let leaf_width = g as f32 * spacing;
        let mut range0 = settings.range_factor * leaf_width;
        for (m, level) in bounds.iter().enumerate().take(levels as usize - 1) {
            let width = leaf_width * (1u64 << m) as f32;
            let tallest = level.iter().map(|&(l, h)| h - l).fold(0.0f32, f32::max);
            let diag = (2.0 * width * width + tallest * tallest).sqrt();
            range0 = range0.max(diag * 1.02 / (1.0 - f) / (1u64 << m) as f32);
        }
        let mut ranges: Vec<f32> = (0..levels).map(|m| range0 * (1u64 << m) as f32).collect();
        if let Some(top) = ranges.last_mut() {
            *top = f32::INFINITY;
        }
        let morphs = (0..levels as usize)
            .map(|m| {
                if m + 1 == levels as usize {
                    return NO_MORPH;
                }
                let end = ranges[m];
                let below = if m == 0 { 0.0 } else { ranges[m - 1] };
                let start = end - f * (end - below);
                // Fully morphed a little before the range ends, so rounding at exactly the
                // range never leaves a vertex short of the coarse grid.
                let end = end - 0.01 * (end - below);
                Morph {
                    start,
                    scale: 1.0 / (end - start),
                }
            })
            .collect();
        Ok(Self {
            settings,
            grid: g,
            side: data.side,
            spacing,
            size: data.size,
            height_scale: hs,
            levels,
            ranges,
            morphs,
            bounds,
        })
    }

    /// Nodes per side at `level`.
    pub fn nodes_per_side(&self, level: u32) -> u32 {
        (self.side - 1) / (self.grid << level)
    }

    /// Samples per side of a node at `level`.
    pub fn node_samples(&self, level: u32) -> u32 {
        self.grid << level
    }

    /// The local bounding box (min, max) of node (a, b) at `level`.
    pub fn node_box(&self, level: u32, a: u32, b: u32) -> (Vec3, Vec3) {
        let n = self.nodes_per_side(level);
        let (lo, hi) = self
            .bounds
            .get(level as usize)
            .and_then(|l| l.get((b * n + a) as usize))
            .copied()
            .unwrap_or((0.0, self.height_scale));
        let s = self.node_samples(level);
        let half = self.size * 0.5;
        let x0 = (a * s) as f32 * self.spacing - half;
        let z0 = (b * s) as f32 * self.spacing - half;
        let w = s as f32 * self.spacing;
        (Vec3::new(x0, lo, z0), Vec3::new(x0 + w, hi, z0 + w))
    }

    /// Triangles of one patch's draw.
    pub fn patch_triangles(&self, patch: &Patch) -> u32 {
        let g = self.grid;
        if patch.quadrant == FULL {
            2 * g * g
        } else {
            g * g / 2
        }
    }

    /// Sample-space rectangle (min, max) a patch covers.
    pub fn patch_rect(&self, patch: &Patch) -> ([u32; 2], [u32; 2]) {
        let s = self.node_samples(patch.level);
        let [ox, oz] = patch.origin;
        if patch.quadrant == FULL {
            return ([ox, oz], [ox + s, oz + s]);
        }
        let h = s / 2;
        let (qx, qz) = (
            u32::from(patch.quadrant & 1),
            u32::from(patch.quadrant >> 1),
        );
        let min = [ox + qx * h, oz + qz * h];
        (min, [min[0] + h, min[1] + h])
    }
}

/// Distance from `p` to the box (0 inside).
fn box_distance(p: Vec3, (min, max): (Vec3, Vec3)) -> f32 {
    (p.clamp(min, max) - p).length()
}

/// Whether the box is at least partly on the inner side of every plane (`n·p + d >= 0`).
fn box_in_planes(planes: &[Vec4; 6], (min, max): (Vec3, Vec3)) -> bool {
    planes.iter().all(|p| {
        let n = p.truncate();
        // The box corner farthest along the normal.
        let far = Vec3::select(n.cmpge(Vec3::ZERO), max, min);
        n.dot(far) + p.w >= 0.0
    })
}

/// The six planes (`n·p + d >= 0` inside, normalised) of a left-handed, depth 0..1
/// `clip_from_world` (Gribb–Hartmann), for [`select`].
pub fn frustum_planes(clip_from_world: Mat4) -> [Vec4; 6] {
    let m = clip_from_world;
    let (r0, r1, r2, r3) = (m.row(0), m.row(1), m.row(2), m.row(3));
    [r3 + r0, r3 - r0, r3 + r1, r3 - r1, r2, r3 - r2].map(|p| {
        let length = p.truncate().length();
        if length > 0.0 && length.is_finite() {
            p / length
        } else {
            Vec4::new(0.0, 0.0, 0.0, 1.0)
        }
    })
}

/// World planes moved into the space of a terrain translated by `translation`.
pub fn planes_to_local(planes: &[Vec4; 6], translation: Vec3) -> [Vec4; 6] {
    planes.map(|p| Vec4::new(p.x, p.y, p.z, p.w + p.truncate().dot(translation)))
}

/// Selects the patches to draw from `camera` (local space), culling against `frustum` (local
/// planes; `None`: no culling). Clears `out` and fills it (reuse it across frames: no
/// allocation once it is large enough). Pure: same inputs, same patches, same order.
pub fn select(tree: &LodTree, camera: Vec3, frustum: Option<&[Vec4; 6]>, out: &mut Vec<Patch>) {
    out.clear();
    let top = tree.levels - 1;
    select_node(tree, camera, frustum, top, 0, 0, out);
}

/// Strugar's `LODSelect`: false when the node's box is beyond its level's range (its parent
/// draws that area), true when it (or its culled area) is handled.
fn select_node(
    tree: &LodTree,
    camera: Vec3,
    frustum: Option<&[Vec4; 6]>,
    level: u32,
    a: u32,
    b: u32,
    out: &mut Vec<Patch>,
) -> bool {
    let aabb = tree.node_box(level, a, b);
    let distance = box_distance(camera, aabb);
    let range = tree
        .ranges
        .get(level as usize)
        .copied()
        .unwrap_or(f32::INFINITY);
    if distance > range {
        return false;
    }
    if frustum.is_some_and(|planes| !box_in_planes(planes, aabb)) {
        return true;
    }
    let s = tree.node_samples(level);
    let origin = [a * s, b * s];
    let full = Patch {
        origin,
        level,
        quadrant: FULL,
    };
    if level == 0 || distance > tree.ranges[level as usize - 1] {
        out.push(full);
        return true;
    }
    for q in 0..4u8 {
        let (ca, cb) = (2 * a + u32::from(q & 1), 2 * b + u32::from(q >> 1));
        if !select_node(tree, camera, frustum, level - 1, ca, cb, out) {
            let child_box = tree.node_box(level - 1, ca, cb);
            if frustum.is_none_or(|planes| box_in_planes(planes, child_box)) {
                out.push(Patch {
                    origin,
                    level,
                    quadrant: q,
                });
            }
        }
    }
    true
}

/// The floor the selection is measured against: every leaf node tested for distance against
/// `range(0)` (no tree, no culling); returns how many are in range.
pub fn leaves_in_range(tree: &LodTree, camera: Vec3) -> usize {
    let n = tree.nodes_per_side(0);
    let r = tree.ranges[0];
    let mut count = 0;
    for b in 0..n {
        for a in 0..n {
            if box_distance(camera, tree.node_box(0, a, b)) <= r {
                count += 1;
            }
        }
    }
    count
}

/// Triangles the patches draw.
pub fn triangles(tree: &LodTree, patches: &[Patch]) -> u64 {
    patches
        .iter()
        .map(|p| u64::from(tree.patch_triangles(p)))
        .sum()
}

/// The vertex morph, on integer grid coordinates `g` of a node's mesh: odd coordinates slide
/// towards their lower even neighbour by `k` (0..1), so at `k = 1` the grid is the next
/// coarser one. `shaders/terrain.wgsl` (`morph_grid`) is the same formula.
pub fn morph_vertex(g: Vec2, k: f32) -> Vec2 {
    let odd = (g * 0.5).fract() * 2.0;
    g - odd * k
}

/// The morph factor of a vertex `distance` from the camera with a level's constants.
pub fn morph_factor(morph: Morph, distance: f32) -> f32 {
    ((distance - morph.start) * morph.scale).clamp(0.0, 1.0)
}

/// Where the vertex at grid coordinates `g` (0..=grid) of a patch's node lands, in sample
/// space (column, row), seen from `camera` (local): the CPU twin of the vertex shader.
/// `data` gives the heights for the morph distance.
pub fn morphed_sample(
    tree: &LodTree,
    data: &TerrainData,
    patch: &Patch,
    g: Vec2,
    camera: Vec3,
) -> Vec2 {
    let origin = Vec2::new(patch.origin[0] as f32, patch.origin[1] as f32);
    let step = (1u32 << patch.level) as f32;
    let p = origin + g * step;
    let local = local_position(tree, data, p);
    let morph = tree
        .morphs
        .get(patch.level as usize)
        .copied()
        .unwrap_or(NO_MORPH);
    let k = morph_factor(morph, camera.distance(local));
    origin + morph_vertex(g, k) * step
}

/// The local position of sample-space point `p` on the surface.
pub fn local_position(tree: &LodTree, data: &TerrainData, p: Vec2) -> Vec3 {
    let half = tree.size * 0.5;
    Vec3::new(
        p.x * tree.spacing - half,
        data.height_at_sample(p),
        p.y * tree.spacing - half,
    )
}

#[cfg(test)]
mod tests;
