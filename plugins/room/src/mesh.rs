//! Depth to mesh: the room as a triangle mesh on the sphere that, seen from the panorama's
//! centre, shows the photo.
//!
//! **The lattice.** Every pixel centre is a vertex, pushed out along its ray to its depth:
//! vertex `(x, y)` for `x ∈ 0..=W`, `y ∈ 0..H`, column `W` repeating column 0 with
//! `u = (W + ½)/W`, so the seam is closed by shared positions while the texture, which repeats in
//! `u`, runs on across it. UVs are the pixels' own equirectangular coordinates, so a vertex
//! shows exactly its pixel from the centre.
//!
//! **Poles.** Row 0 is half a pixel from the zenith. The cap over it is a fan to a pole vertex
//! on the +Y axis at the mean height of the row's known points (exact for a level ceiling), one
//! pole vertex per fan triangle with `u` at the middle of its ring edge and `v = 0`; the same
//! below with row `H − 1`, `v = 1`. The fans use exactly the ring vertices the quadtree's
//! triangles leave on the ring, so no T-junction forms.
//!
//! **Tears.** A unit triangle is dropped when one of its edges is longer than
//! `MAX_EDGE_STRETCH` (1/cos 84° ≈ 9.6) times the nearer end's depth times the angle between its
//! rays: a surface seen within 84° of face-on passes, the step from a door frame to the room seen
//! through the door, or from a cabinet to the wall behind it, does not. A step shorter than about
//! ten pixel footprints (10 cm at 2 m in a 1024-wide panorama) stays joined: no test on one edge
//! can tell it from a surface seen that steeply. The edge test was chosen over the
//! normal-against-ray test because it is decided per edge, so the two triangles beside an edge
//! agree, and it needs no normal of a triangle whose corners straddle a jump. Unknown depth (0,
//! negative, NaN, ∞) removes the triangles that use the pixel: holes, never spikes.
//!
//! **Simplification.** A restricted quadtree over the `W × H` cells (module `quadtree`) merges
//! square blocks whose two triangles reproduce every covered pixel within the tolerance: depth
//! along the pixel's ray within `max(max_depth_error_m, max_relative_depth_error · depth)`, and
//! the texture coordinate the GPU interpolates there within `max_uv_error_px` of the pixel's own
//! (u counted by the angle it spans, `Δu · cos latitude`), so the merged mesh still shows the
//! photo from the centre. Blocks across a tear or unknown depth never merge. Leaves are balanced
//! 2:1, a leaf beside finer ones becomes a fan around its centre that takes their midpoints, and
//! any leaf whose actual triangles miss the tolerance is split again: the bound holds for the
//! mesh that is written, and [`MeshStats`] reports the error measured on it.
//!
//! **Triangle budget.** With `max_triangles`, the blocks are held to the tolerance times a factor
//! `t ≥ 1`: the smallest factor (to 1 %) whose mesh fits, found by growing `t` by the ratio of the
//! count to the budget until a mesh fits, then bisecting in `log t`, up to
//! `MAX_TOLERANCE_SCALE`. The budget is a cap, not a target: a mesh already within it at `t = 1`
//! is not refined further. When even the coarsest mesh does not fit (tears and unknown pixels
//! never merge, and past that factor the mesh would no longer be the room) the error says how
//! many triangles that mesh has.
//!
//! Deviations from the agreed design, with reasons:
//!
//! * *The last row of cells.* The lattice has `H − 1` rows of cells, an odd number that no
//!   tiling by even squares covers, so blocks reaching it would have to split to unit size along
//!   the whole bottom: at least `2W` triangles, more than a small budget, plus the balance ripple
//!   above them. Instead lattice row `H` is an alias of row `H − 1`: the quadtree tiles `W × H`
//!   cells, the blocks along the bottom are one pixel shorter than wide, the last row's unit
//!   cells have zero height and draw nothing, and the root size is the largest power of two
//!   dividing `H` (not `W`) up to `max_block_px`.
//! * *The error of a block* is measured against its own two triangles (and, for fans, their
//!   actual triangles), not a fitted plane, so the stated bound is the bound of the mesh.
//! * *The budget factor scales the texture tolerance too*: a budget well below the default mesh
//!   must let blocks grow past where the equirectangular bend shows, or it could not be met.
//! * *Errors are measured when first asked for*, not all up front, and a block measured against
//!   `t` stops at its first pixel past it (module `quadtree`): measuring every block of every
//!   level costs one ray per pixel per level, six at 1024 × 512, where selection from the root
//!   down needs about one. Each block is still measured at most once per bound it is asked
//!   about, and a budget's search reuses what earlier guesses measured.

mod emit;
mod lattice;
mod quadtree;

use std::time::Instant;

use glam::Vec3;
use pano::{Equirect, Plane};
use rayon::prelude::*;
use serde::Serialize;

use crate::error::RoomError;
use emit::{Poles, count, emit, measure};
use lattice::{Lattice, Tolerance};
use quadtree::{Config, Quadtree};

/// A triangle mesh of the room in the world frame. Triangles wind counter-clockwise as seen from
/// the panorama's centre (they face the camera, which is inside the room); normals face the
/// camera; UVs are equirectangular coordinates of `empty.png` (u may exceed 1 by half a pixel
/// along the seam: the texture repeats in u).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RoomMesh {
    pub positions: Vec<[f32; 3]>,
    pub normals: Vec<[f32; 3]>,
    pub uvs: Vec<[f32; 2]>,
    pub indices: Vec<u32>,
}

impl RoomMesh {
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    /// Adds `other`'s triangles.
    pub fn append(&mut self, other: &RoomMesh) {
        let base = self.positions.len() as u32;
        self.positions.extend_from_slice(&other.positions);
        self.normals.extend_from_slice(&other.normals);
        self.uvs.extend_from_slice(&other.uvs);
        self.indices.extend(other.indices.iter().map(|i| i + base));
    }

    /// Scales positions about the origin (the camera): the mesh of depth × `factor`.
    pub fn scale(&mut self, factor: f32) {
        for p in &mut self.positions {
            *p = p.map(|c| c * factor);
        }
    }
}

/// Smallest depth plane height a mesh is built for: two rows give one row of cells.
pub const MIN_HEIGHT_PX: u32 = 2;
/// Largest `max_block_px`: 2^15 matches the largest panorama VISPI reads.
pub const MAX_BLOCK_PX: u32 = 1 << 15;
/// The most a triangle budget may loosen the tolerances: at 100 × (1 cm, 1 %, 0.5 px) a pixel
/// may be off by its whole depth, and a coarser mesh is no longer the room.
pub const MAX_TOLERANCE_SCALE: f64 = 100.0;
/// Tolerance factors within this ratio of each other are one: the bisection of the triangle
/// budget stops there (1 % of the tolerance).
const BUDGET_PRECISION: f64 = 1.01;
/// Bisection steps at most (each halves `log t`'s interval; 40 is far past 1 % for any range).
const BUDGET_STEPS: usize = 40;
/// The least a failed guess grows the tolerance factor by, so the search reaches
/// `MAX_TOLERANCE_SCALE` in at most 21 guesses.
const BUDGET_GROWTH: f64 = 1.25;

/// How the mesh is simplified.
#[derive(Clone, Debug, PartialEq)]
pub struct MeshOptions {
    /// Absolute depth error allowed along a pixel's ray, metres: the floor of the tolerance near
    /// the camera.
    pub max_depth_error_m: f32,
    /// Depth error allowed as a fraction of the depth, where that is larger.
    pub max_relative_depth_error: f32,
    /// Texture slip allowed from the centre, pixels (u counted by its angle, `Δu · cos lat`).
    pub max_uv_error_px: f32,
    /// Largest block side, pixels; a power of two.
    pub max_block_px: u32,
    /// The most triangles the mesh may have; the tolerance grows until it fits.
    pub max_triangles: Option<usize>,
}

impl Default for MeshOptions {
    /// * 1 cm: furniture is placed against walls and floors to the centimetre, and a finer mesh
    ///   would trace the noise of estimated depth rather than the room.
    /// * 1 %: a point moved by 1 % of its distance along its ray shifts by 0.01·b/d radians for a
    ///   viewer `b` off the centre; half a metre away at 3 m that is 1.7 mrad, under a third of
    ///   a pixel of a 1024-wide panorama (6.1 mrad). Depth networks are no better than that.
    /// * 0.5 px: half a texel of slip is what bilinear filtering already blurs.
    /// * 64 px: at 1024 × 512 a 64-pixel block spans 22.5°, where the equirectangular bend of a
    ///   wall seen at 45° is already a pixel, so larger blocks would never pass; the cap also
    ///   bounds the balance ripple from one tear.
    fn default() -> Self {
        MeshOptions {
            max_depth_error_m: 0.01,
            max_relative_depth_error: 0.01,
            max_uv_error_px: 0.5,
            max_block_px: 64,
            max_triangles: None,
        }
    }
}

impl MeshOptions {
    fn check(&self) -> Result<(), RoomError> {
        let bad = |name: &'static str, value: String, expected: &'static str| {
            Err(RoomError::BadMeshOption {
                name,
                value,
                expected,
            })
        };
        let (abs, rel) = (self.max_depth_error_m, self.max_relative_depth_error);
        if !(abs.is_finite() && abs >= 0.0) {
            return bad("max_depth_error_m", abs.to_string(), "a finite number ≥ 0");
        }
        if !(rel.is_finite() && rel >= 0.0) {
            return bad(
                "max_relative_depth_error",
                rel.to_string(),
                "a finite number ≥ 0",
            );
        }
        if abs == 0.0 && rel == 0.0 {
            return bad(
                "max_depth_error_m",
                "0 (and max_relative_depth_error 0)".into(),
                "one of the depth tolerances > 0",
            );
        }
        let uv = self.max_uv_error_px;
        if !(uv.is_finite() && uv > 0.0) {
            return bad("max_uv_error_px", uv.to_string(), "a finite number > 0");
        }
        let block = self.max_block_px;
        if !(block.is_power_of_two() && block <= MAX_BLOCK_PX) {
            return bad(
                "max_block_px",
                block.to_string(),
                "a power of two from 1 to 32768",
            );
        }
        if self.max_triangles == Some(0) {
            return bad("max_triangles", "0".into(), "at least 1");
        }
        Ok(())
    }
}

/// What was built and how close it is to the input.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct MeshStats {
    pub vertices: usize,
    pub triangles: usize,
    /// Triangles with known corners left out because an edge spans a depth discontinuity.
    pub dropped_discontinuity_triangles: usize,
    pub unknown_depth_pixels: usize,
    /// Known pixels the mesh covers (where the error below is measured).
    pub covered_pixels: usize,
    /// The factor the triangle budget put on the tolerances (1 without a budget).
    pub tolerance_scale: f64,
    /// The tolerances the mesh meets: `max(abs, rel · depth)` along each pixel's ray, and the
    /// texture slip.
    pub tolerance_abs_m: f64,
    pub tolerance_rel: f64,
    pub tolerance_uv_px: f64,
    /// Depth error along the pixel's ray against the input depth, over the covered pixels.
    pub depth_error_rms_m: f64,
    pub depth_error_p99_m: f64,
    pub depth_error_max_m: f64,
    /// The largest depth error over the tolerance at that pixel's depth (≤ 1 by construction).
    pub worst_error_over_tolerance: f64,
    pub seconds: f64,
}

impl MeshStats {
    /// The statistics of the mesh scaled by `factor` (see [`RoomMesh::scale`]).
    pub fn scale(&mut self, factor: f64) {
        self.tolerance_abs_m *= factor;
        self.depth_error_rms_m *= factor;
        self.depth_error_p99_m *= factor;
        self.depth_error_max_m *= factor;
    }
}

/// Builds the mesh of `depth_m` (Euclidean metres along each pixel's ray; 0, negative, NaN, ∞
/// unknown), with `normal` (world frame, facing the camera) as vertex normals where known.
///
/// Fails when the plane is not 2:1 or under [`MIN_HEIGHT_PX`] rows, when `normal`'s size
/// differs, when an option is out of range, and when `max_triangles` is below the coarsest mesh
/// this depth allows ([`RoomError::TriangleBudgetTooSmall`] says how many that has). All-unknown
/// depth gives an empty mesh.
pub fn build_mesh(
    depth_m: &Plane<f32>,
    normal: Option<&Plane<Vec3>>,
    options: &MeshOptions,
) -> Result<(RoomMesh, MeshStats), RoomError> {
    let started = Instant::now();
    options.check()?;
    let (width, height) = depth_m.size();
    if Equirect::of(depth_m).is_none() || height < MIN_HEIGHT_PX {
        return Err(RoomError::BadDepthSize {
            width,
            height,
            min_width: 2 * MIN_HEIGHT_PX,
            min_height: MIN_HEIGHT_PX,
        });
    }
    if let Some(n) = normal
        && n.size() != depth_m.size()
    {
        return Err(RoomError::NormalSizeMismatch {
            found_width: n.width(),
            found_height: n.height(),
            width,
            height,
        });
    }
    let lattice = Lattice::new(depth_m);
    let root_level = options
        .max_block_px
        .trailing_zeros()
        .min(height.trailing_zeros()) as u8;
    let base = Tolerance {
        abs_m: decimal(options.max_depth_error_m),
        rel: decimal(options.max_relative_depth_error),
        uv_px: decimal(options.max_uv_error_px),
    };
    let poles = Poles::new(&lattice);
    // Blocks are measured as selection first meets them, each only until it fails the
    // tolerance asked for, so a budget search measures further only what it needs.
    let mut tree = Quadtree::new(&lattice, root_level, base);
    let mut config = tree.configure(1.0);
    let mut scale = 1.0;
    if let Some(budget) = options.max_triangles {
        let over = count(&tree, &config, &poles).0;
        if over > budget {
            (scale, config) = fit_budget(&mut tree, &poles, budget, over)?;
        }
    }
    let (_, dropped) = count(&tree, &config, &poles);
    let (mesh, used) = emit(&tree, &config, &poles, normal);
    let used_tolerance = Tolerance {
        abs_m: base.abs_m * scale,
        rel: base.rel * scale,
        uv_px: base.uv_px * scale,
    };
    let measured = measure(&tree, &config, &used, &used_tolerance);
    let stats = MeshStats {
        vertices: mesh.vertex_count(),
        triangles: mesh.triangle_count(),
        dropped_discontinuity_triangles: dropped,
        unknown_depth_pixels: depth_m
            .data()
            .par_iter()
            .filter(|&&d| !pano::bundle::depth_is_known(d))
            .count(),
        covered_pixels: measured.covered_pixels,
        tolerance_scale: scale,
        tolerance_abs_m: used_tolerance.abs_m,
        tolerance_rel: used_tolerance.rel,
        tolerance_uv_px: used_tolerance.uv_px,
        depth_error_rms_m: measured.rms_m,
        depth_error_p99_m: measured.p99_m,
        depth_error_max_m: measured.max_m,
        worst_error_over_tolerance: measured.worst_over_tolerance,
        seconds: started.elapsed().as_secs_f64(),
    };
    Ok((mesh, stats))
}

/// The f64 nearest the shortest decimal of `x` (0.01f32 becomes 0.01, not 0.00999999977), so
/// reported tolerances read as they were given.
fn decimal(x: f32) -> f64 {
    x.to_string().parse().unwrap_or(f64::from(x))
}

/// The smallest tolerance factor `t ∈ (1, MAX_TOLERANCE_SCALE]` whose mesh has at most `budget`
/// triangles, to [`BUDGET_PRECISION`], and that mesh's configuration; `over` is the count at
/// `t = 1`, known to exceed the budget.
///
/// Triangle counts fall roughly as `1/t` (flat regions: the error of a block grows with its
/// area; creases: with its side), so the first guess is `t = over / budget`, grown by that rule
/// until a mesh fits; then bisection in `log t`. Guessing low matters: a large `t` measures big
/// blocks in full, a small one stops at their first failing pixel.
fn fit_budget(
    tree: &mut Quadtree,
    poles: &Poles,
    budget: usize,
    over: usize,
) -> Result<(f64, Config), RoomError> {
    let at = |tree: &mut Quadtree, t: f64| {
        let config = tree.configure(t as f32);
        let n = count(tree, &config, poles).0;
        (config, n)
    };
    let (mut lo, mut count_lo) = (1.0, over);
    let (mut hi, mut best) = loop {
        let grow = (count_lo as f64 / budget as f64).max(BUDGET_GROWTH);
        let t = (lo * grow).min(MAX_TOLERANCE_SCALE);
        match at(tree, t) {
            (config, n) if n <= budget => break (t, config),
            (_, n) if t >= MAX_TOLERANCE_SCALE => {
                return Err(RoomError::TriangleBudgetTooSmall {
                    budget,
                    smallest: n,
                    max_scale: MAX_TOLERANCE_SCALE,
                });
            }
            (_, n) => (lo, count_lo) = (t, n),
        }
    };
    for _ in 0..BUDGET_STEPS {
        if hi / lo < BUDGET_PRECISION {
            break;
        }
        let mid = (lo * hi).sqrt();
        match at(tree, mid) {
            (config, n) if n <= budget => {
                hi = mid;
                best = config;
            }
            _ => lo = mid,
        }
    }
    // The configuration meets the largest error of its own leaves, which may be below `hi`.
    let met = best
        .leaves
        .iter()
        .zip(&best.splits)
        .map(|(&leaf, &split)| f64::from(tree.leaf_error(leaf, split)))
        .fold(1.0, f64::max);
    Ok((hi.min(met), best))
}

#[cfg(test)]
mod tests;
