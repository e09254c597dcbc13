//! From a configuration of leaves to the mesh: triangles and their vertices, the pole caps, the
//! vertex attributes, and the error of the result against the input depth.
//!
//! Lattice vertices are shared between the triangles that use them (one index each, column `W`
//! apart from column 0 so the texture wraps); each pole triangle gets its own pole vertex, whose
//! `u` is the middle of its ring edge, since the pole has no longitude of its own.
//!
//! The caps are fans over the edges the quadtree's triangles leave open along rows 0 and
//! `H − 1` (the only boundary edges a complete lattice has), so a cap uses exactly the ring
//! vertices its neighbours use and no T-junction forms. A hole in the ring (unknown depth, a
//! dropped triangle) leaves the cap open there too.

use glam::{DVec2, DVec3, Vec3};
use pano::Plane;
use pano::bundle::normal_is_known;
use rayon::prelude::*;

use super::RoomMesh;
use super::lattice::{Lattice, Tolerance, Tri, edge_is_surface};
use super::quadtree::{Config, Layout, Leaf, Quadtree, V};

/// A pole's cap: the point closing it and, per column, whether the edge from it to the ring
/// vertex of that column lies on a surface.
#[derive(Debug)]
pub(super) struct Pole {
    pub point: DVec3,
    ring_ok: Vec<bool>,
}

/// Both caps; `None` where the ring has no known depth or its mean height is on the wrong side
/// of the camera.
#[derive(Debug)]
pub(super) struct Poles {
    pub top: Option<Pole>,
    pub bottom: Option<Pole>,
}

impl Pole {
    /// The cap over ring row `y`: the point on the pole's axis at the mean height of the ring's
    /// known points (exact for a level ceiling or floor), `sign` = +1 above, −1 below.
    fn new(l: &Lattice, y: u32, sign: f64) -> Option<Pole> {
        let (sum, n) = (0..l.width)
            .filter(|&x| l.known(x, y))
            .fold((0.0, 0usize), |(s, n), x| (s + l.point(x, y).y, n + 1));
        let height = sum / n.max(1) as f64;
        // NaN heights fail too.
        if n == 0 || (height * sign).partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            return None;
        }
        let dir = DVec3::new(0.0, sign, 0.0);
        let depth_m = height.abs();
        let ring_ok = (0..l.width)
            .map(|x| {
                l.known(x, y)
                    && edge_is_surface(dir, depth_m, l.dir(x, y), f64::from(l.depth_m(x, y)))
            })
            .collect();
        Some(Pole {
            point: dir * depth_m,
            ring_ok,
        })
    }

    /// Whether the cap triangle over the ring edge between columns `a` and `b` is drawn.
    fn closes(&self, l: &Lattice, a: u32, b: u32) -> bool {
        self.ring_ok[l.column(a) as usize] && self.ring_ok[l.column(b) as usize]
    }
}

impl Poles {
    pub fn new(l: &Lattice) -> Self {
        Poles {
            top: Pole::new(l, 0, 1.0),
            bottom: Pole::new(l, l.height - 1, -1.0),
        }
    }
}

/// The open ring edges of a triangle, as `(from, to)` in its winding: `(top, bottom)` lists.
fn ring_edges(l: &Lattice, t: &[V; 3], mut each: impl FnMut(bool, V, V)) {
    let last = l.height - 1;
    for k in 0..3 {
        let (a, b) = (t[k], t[(k + 1) % 3]);
        if a.1 == 0 && b.1 == 0 {
            each(true, a, b);
        } else if a.1 == last && b.1 == last {
            each(false, a, b);
        }
    }
}

/// Triangles (and discontinuity drops) of a configuration, without building them.
pub(super) fn count(tree: &Quadtree, config: &Config, poles: &Poles) -> (usize, usize) {
    let l = tree.lattice;
    config
        .leaves
        .par_iter()
        .zip(&config.splits)
        .map(|(&leaf, &split)| {
            let tris = tree.triangles(leaf, split);
            let (mut n, mut dropped) = (tris.len, 0);
            if leaf.level == 0 {
                dropped += tree.dropped_in_cell(leaf.x, leaf.y);
            }
            for t in tris.as_slice() {
                ring_edges(l, t, |top, a, b| {
                    let pole = if top { &poles.top } else { &poles.bottom };
                    if let Some(pole) = pole {
                        if pole.closes(l, a.0, b.0) {
                            n += 1;
                        } else {
                            dropped += 1;
                        }
                    }
                });
            }
            (n, dropped)
        })
        .reduce(|| (0, 0), |a, b| (a.0 + b.0, a.1 + b.1))
}

/// Where a mesh vertex comes from.
#[derive(Clone, Copy, Debug)]
enum Source {
    Lattice(V),
    /// A pole vertex: top or bottom, and the lattice column (may be half-integer) of its `u`.
    Pole {
        top: bool,
        column: f64,
    },
}

/// The mesh of a configuration, and per lattice vertex `(x, y)` (index `y · (W + 1) + x`)
/// whether a triangle uses it.
pub(super) fn emit(
    tree: &Quadtree,
    config: &Config,
    poles: &Poles,
    normals: Option<&Plane<Vec3>>,
) -> (RoomMesh, Vec<bool>) {
    let l = tree.lattice;
    let stride = l.width as usize + 1;
    let mut index = vec![u32::MAX; stride * l.height as usize];
    let mut sources: Vec<Source> = Vec::new();
    let mut indices: Vec<u32> = Vec::new();
    let mut ring: Vec<(bool, V, V)> = Vec::new();
    for (&leaf, &split) in config.leaves.iter().zip(&config.splits) {
        for t in tree.triangles(leaf, split).as_slice() {
            for &(x, y) in t {
                let slot = &mut index[y as usize * stride + x as usize];
                if *slot == u32::MAX {
                    *slot = sources.len() as u32;
                    sources.push(Source::Lattice((x, y)));
                }
                indices.push(*slot);
            }
            ring_edges(l, t, |top, a, b| ring.push((top, a, b)));
        }
    }
    for (top, a, b) in ring {
        let pole = if top { &poles.top } else { &poles.bottom };
        if !pole.as_ref().is_some_and(|p| p.closes(l, a.0, b.0)) {
            continue;
        }
        let column = 0.5 * (f64::from(a.0) + f64::from(b.0));
        let p = sources.len() as u32;
        sources.push(Source::Pole { top, column });
        let (ia, ib) = (
            index[a.1 as usize * stride + a.0 as usize],
            index[b.1 as usize * stride + b.0 as usize],
        );
        // The quadtree's triangle runs a → b; the cap runs b → a beside it.
        if top {
            indices.extend([p, ib, ia]);
        } else {
            indices.extend([ia, p, ib]);
        }
    }
    let (w, h) = (f64::from(l.width), f64::from(l.height));
    let attributes: Vec<([f32; 3], [f32; 3], [f32; 2])> = sources
        .par_iter()
        .map(|source| match *source {
            Source::Lattice((x, y)) => {
                let p = l.point(x, y);
                let n = vertex_normal(tree, normals, x, y);
                let uv = [
                    ((f64::from(x) + 0.5) / w) as f32,
                    ((f64::from(y) + 0.5) / h) as f32,
                ];
                (p.as_vec3().to_array(), n.to_array(), uv)
            }
            Source::Pole { top, column } => {
                let (pole, normal, v) = if top {
                    (&poles.top, -Vec3::Y, 0.0)
                } else {
                    (&poles.bottom, Vec3::Y, 1.0)
                };
                let point = pole.as_ref().map_or(DVec3::ZERO, |p| p.point);
                (
                    point.as_vec3().to_array(),
                    normal.to_array(),
                    [((column + 0.5) / w) as f32, v],
                )
            }
        })
        .collect();
    let mut mesh = RoomMesh {
        positions: Vec::with_capacity(attributes.len()),
        normals: Vec::with_capacity(attributes.len()),
        uvs: Vec::with_capacity(attributes.len()),
        indices,
    };
    for (p, n, uv) in attributes {
        mesh.positions.push(p);
        mesh.normals.push(n);
        mesh.uvs.push(uv);
    }
    let used = index.iter().map(|&i| i != u32::MAX).collect();
    (mesh, used)
}

/// The vertex normal, facing the camera: the bundle's where it is known, else the cross product
/// of the lattice tangents (across surface edges only), else the reversed ray.
fn vertex_normal(tree: &Quadtree, normals: Option<&Plane<Vec3>>, x: u32, y: u32) -> Vec3 {
    let l = tree.lattice;
    let p = l.point(x, y);
    let facing = |n: DVec3| -> Option<Vec3> {
        let n = n.try_normalize()?;
        Some(if n.dot(p) > 0.0 { -n } else { n }.as_vec3())
    };
    if let Some(plane) = normals {
        let n = plane.get(l.column(x), y);
        if normal_is_known(n)
            && let Some(n) = facing(n.as_dvec3())
        {
            return n;
        }
    }
    let w = l.width;
    let left = (x + w - 1) % w;
    let right_ok = tree.right_edge_ok(x, y);
    let left_ok = tree.right_edge_ok(left, y);
    let down_ok = y + 1 < l.height && tree.down_edge_ok(x, y);
    let up_ok = y > 0 && tree.down_edge_ok(x, y - 1);
    let along = |ok_a: bool, a: DVec3, ok_b: bool, b: DVec3| match (ok_a, ok_b) {
        (true, true) => Some(a - b),
        (true, false) => Some(a - p),
        (false, true) => Some(p - b),
        (false, false) => None,
    };
    let tangent_x = along(right_ok, l.point(x + 1, y), left_ok, l.point(left, y));
    let tangent_y = along(
        down_ok,
        l.point(x, l.row(y + 1)),
        up_ok,
        l.point(x, y.saturating_sub(1)),
    );
    tangent_x
        .zip(tangent_y)
        .and_then(|(tx, ty)| facing(tx.cross(ty)))
        .or_else(|| facing(-l.dir(x, y)))
        .unwrap_or(Vec3::Y)
}

/// The depth error of the mesh at every known pixel it covers.
#[derive(Clone, Debug, Default, PartialEq)]
pub(super) struct Measured {
    pub covered_pixels: usize,
    pub rms_m: f64,
    pub p99_m: f64,
    pub max_m: f64,
    /// The largest error over the tolerance at that pixel's depth.
    pub worst_over_tolerance: f64,
}

/// Measures `config`'s mesh against the input: each pixel a leaf owns (the cells' top-left
/// corners, so each pixel once) is met along its ray by the triangle that covers it in the
/// lattice; vertices are exact.
pub(super) fn measure(
    tree: &Quadtree,
    config: &Config,
    used: &[bool],
    tolerance: &Tolerance,
) -> Measured {
    let l = tree.lattice;
    let stride = l.width as usize + 1;
    // One slot per pixel a leaf owns (NaN where a unit cell's pixel is not covered), each leaf
    // filling its own slice in parallel.
    let owned = |leaf: &Leaf| {
        let s = leaf.size() as usize;
        if leaf.level == 0 {
            1
        } else {
            s * s.min((l.height - leaf.y) as usize)
        }
    };
    let mut slots = vec![f32::NAN; config.leaves.iter().map(owned).sum()];
    let mut slices: Vec<&mut [f32]> = Vec::with_capacity(config.leaves.len());
    let mut rest = slots.as_mut_slice();
    for leaf in &config.leaves {
        let (mine, others) = rest.split_at_mut(owned(leaf));
        slices.push(mine);
        rest = others;
    }
    let worst_over_tolerance = config
        .leaves
        .par_iter()
        .zip(&config.splits)
        .zip(slices.par_iter_mut())
        .map(|((&leaf, &split), slice)| {
            leaf_errors(tree, leaf, split, used, stride, tolerance, slice)
        })
        .reduce(|| 0.0, f64::max);
    drop(slices);
    let mut errors = slots;
    errors.retain(|e| !e.is_nan());
    let n = errors.len();
    if n == 0 {
        return Measured::default();
    }
    let sum_sq: f64 = errors.iter().map(|&e| f64::from(e) * f64::from(e)).sum();
    let max_m = errors.iter().copied().fold(0.0f32, f32::max);
    let p99 = nth_smallest(
        &mut errors,
        ((n as f64 * 0.99).ceil() as usize).clamp(1, n) - 1,
    );
    Measured {
        covered_pixels: n,
        rms_m: (sum_sq / n as f64).sqrt(),
        p99_m: f64::from(p99),
        max_m: f64::from(max_m),
        worst_over_tolerance,
    }
}

/// The `rank`-th smallest of `values` (non-negative, `rank < len`): the 99th percentile by the
/// nearest-rank rule. Counting by the top 16 bits of the values (their order for non-negative
/// floats) finds the one bin holding that rank, which alone is then sorted: a few passes over
/// the data instead of a selection over all of it.
fn nth_smallest(values: &mut [f32], rank: usize) -> f32 {
    const BINS: usize = 1 << 16;
    let bin = |v: f32| (v.max(0.0).to_bits() >> 16) as usize;
    let mut counts = vec![0usize; BINS];
    for &v in values.iter() {
        counts[bin(v)] += 1;
    }
    let (mut target, mut below) = (0, 0);
    for (b, &c) in counts.iter().enumerate() {
        if below + c > rank {
            target = b;
            break;
        }
        below += c;
    }
    let mut inside: Vec<f32> = values
        .iter()
        .copied()
        .filter(|&v| bin(v) == target)
        .collect();
    let k = (rank - below).min(inside.len().saturating_sub(1));
    inside
        .select_nth_unstable_by(k, f32::total_cmp)
        .1
        .to_owned()
}

/// Writes the errors of the pixels `leaf` owns into `errors`, row by row (NaN for a unit cell's
/// pixel the mesh does not cover); returns the largest error over the tolerance among them.
fn leaf_errors(
    tree: &Quadtree,
    leaf: Leaf,
    split: [bool; 4],
    used: &[bool],
    stride: usize,
    tolerance: &Tolerance,
    errors: &mut [f32],
) -> f64 {
    let l = tree.lattice;
    if leaf.level == 0 {
        let (x, y) = (leaf.x, leaf.y);
        let covered = l.known(x, y)
            && (used[y as usize * stride + x as usize]
                || (x == 0 && used[y as usize * stride + l.width as usize]));
        if covered {
            errors[0] = 0.0;
        }
        return 0.0;
    }
    let s = leaf.size();
    let layout = tree.layout(leaf, split);
    let prepare = |t: &[V; 3]| {
        Tri::new(
            t.map(|(x, y)| l.point(x, y)),
            t.map(|(x, y)| DVec2::new(f64::from(x), f64::from(y))),
        )
    };
    let mut worst = 0.0f64;
    let mut next = 0;
    let mut record = |tri: Option<&Tri>, dir: DVec3, depth_m: f64| {
        // Vertices come out exact to rounding (1e-16 of the depth).
        let distance = tri.map_or(f64::NAN, |t| t.distance(dir));
        let error_m = if distance > 0.0 && distance.is_finite() {
            (distance - depth_m).abs()
        } else {
            f64::INFINITY
        };
        worst = worst.max(error_m / tolerance.depth_m(depth_m));
        errors[next] = error_m as f32;
        next += 1;
    };
    let rows = leaf.y..(leaf.y + s).min(l.height);
    match layout {
        Layout::Split { tl, tr, bl, br } => {
            // The same classification as `Layout::triangle_of`, a row at a time.
            let (lower, upper) = (prepare(&[tl, bl, br]), prepare(&[tl, br, tr]));
            let height = bl.1 - tl.1;
            for y in rows {
                let x_split = tl.0 + s * (y - tl.1) / height;
                l.for_each_in_row(y, leaf.x, leaf.x + s - 1, |x, dir, depth_m| {
                    let tri = if x <= x_split { &lower } else { &upper };
                    record(Some(tri), dir, depth_m);
                });
            }
        }
        Layout::Fan { fan, split } => {
            let tris = tree.fan_tris(&fan);
            for y in rows {
                l.for_each_in_row(y, leaf.x, leaf.x + s - 1, |x, dir, depth_m| {
                    record(tris.triangle_of(&fan, &split, (x, y)), dir, depth_m);
                });
            }
        }
    }
    worst
}
