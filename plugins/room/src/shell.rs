//! The planar room: a layout's floor, ceiling and walls as one closed mesh.
//!
//! The empty room of a Manhattan photograph is its layout. Where the layout is plausible
//! ([`Layout::check`]) the room is drawn as its planes: the floor and the ceiling are the wall
//! polygon triangulated (ear clipping), each wall is one quad from floor to ceiling, and the
//! point straight below and straight above the camera is a vertex of its plane. The planes meet
//! edge to edge, so the mesh is closed: every edge is shared by exactly two triangles, which run
//! along it in opposite directions. Faces point into the room (towards the camera), as the depth
//! mesh's do ([`RoomMesh`]), so the enclosed volume by the divergence theorem is negative.
//!
//! **Texture.** The room's colour is the emptied panorama projected from the capture point. On
//! the GPU the room material computes each fragment's equirectangular coordinate from its world
//! position, so two triangles per wall are exact, the longitude seam and the poles are exact per
//! fragment, and the mesh's own UVs are not used: [`planar_mesh`] with no refinement, a few
//! dozen triangles. A glTF viewer interpolates UVs linearly instead, so the file written for it
//! ([`planar_mesh`] with `max_edge_rad`) splits every edge that spans more than that angle seen
//! from the camera (red-green refinement, which keeps the mesh closed), unwraps `u` per triangle
//! across the seam (the texture repeats in `u`) and gives each triangle at a pole its own pole
//! vertex with the `u` of its other two.
//!
//! **Openings** are not cut out: seen from the centre a door or window is the photo of what lies
//! behind it, and a hole would show the void around the room from anywhere else. They stay in
//! the layout (labels, collision, the editor's layout panel).
//!
//! **Backing.** The depth mesh, which stays for rooms that are not Manhattan, is torn at depth
//! discontinuities; [`backing`] is a closed surface behind it (the layout's planes pushed out
//! by [`BACKING_SCALE`], or a box around the farthest depth) so that no view shows the void.

use std::collections::HashMap;

use glam::{DVec2, DVec3, Vec2};

use crate::layout::{Layout, LayoutProblem};
use crate::mesh::RoomMesh;

/// A closed mesh of planes: positions shared between the faces that meet there, each triangle
/// with its plane's normal (into the room).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Shell {
    pub positions: Vec<DVec3>,
    pub triangles: Vec<[u32; 3]>,
    /// One per triangle, unit, into the room.
    pub normals: Vec<DVec3>,
}

/// How far the backing of a depth mesh lies beyond the layout's planes, as a factor about the
/// camera: past the network's depth on the walls (its noise is a few per cent), near enough that
/// a view through a tear sees about the right part of the photo.
pub const BACKING_SCALE: f64 = 1.2;

/// A glTF file's planar room splits edges that span more than this angle from the camera, so that
/// linearly interpolated UVs stay within a fraction of a pixel of the projection: the midpoint
/// of a chord of angle α seen face-on is off by about α²/8 radians, 0.6 mrad at 4° (a 1024-wide
/// panorama's pixel is 6.1 mrad, a 4096-wide one's 1.5).
pub const GLTF_MAX_EDGE_RAD: f64 = 4.0 * std::f64::consts::PI / 180.0;

/// Red-green refinement rounds at most: each halves the longest edges, and 2° from the widest
/// angle a room's edge spans (180°) takes 6.
const MAX_REFINE_ROUNDS: usize = 24;

impl Shell {
    /// Directed edges without a partner running the other way, and edges used more than once in
    /// the same direction: both empty for a closed, consistently oriented mesh.
    pub fn open_edges(&self) -> (usize, usize) {
        let mut count: HashMap<(u32, u32), i32> = HashMap::new();
        for t in &self.triangles {
            for k in 0..3 {
                *count.entry((t[k], t[(k + 1) % 3])).or_default() += 1;
            }
        }
        let unmatched = count
            .keys()
            .filter(|&&(a, b)| !count.contains_key(&(b, a)))
            .count();
        let repeated = count.values().filter(|&&c| c > 1).count();
        (unmatched, repeated)
    }

    /// Enclosed volume by the divergence theorem, m³ (negative: faces point inwards).
    pub fn signed_volume(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| self.positions[i as usize]);
                a.dot(b.cross(c)) / 6.0
            })
            .sum()
    }

    /// The shell scaled about the camera.
    pub fn scaled(mut self, factor: f64) -> Shell {
        for p in &mut self.positions {
            *p *= factor;
        }
        self
    }

    /// Splits every edge spanning more than `max_edge_rad` seen from the camera at its midpoint,
    /// triangles by red-green refinement (an edge is split for both its triangles, so the shell
    /// stays closed), until none does.
    pub fn refine(&mut self, max_edge_rad: f64) {
        let angle = |a: DVec3, b: DVec3| a.cross(b).length().atan2(a.dot(b));
        for _ in 0..MAX_REFINE_ROUNDS {
            let mut mids: HashMap<(u32, u32), u32> = HashMap::new();
            for t in &self.triangles {
                for k in 0..3 {
                    let (a, b) = (t[k], t[(k + 1) % 3]);
                    let key = (a.min(b), a.max(b));
                    let (pa, pb) = (self.positions[a as usize], self.positions[b as usize]);
                    if !mids.contains_key(&key) && angle(pa, pb) > max_edge_rad {
                        mids.insert(key, self.positions.len() as u32);
                        self.positions.push((pa + pb) / 2.0);
                    }
                }
            }
            if mids.is_empty() {
                return;
            }
            let mut triangles = Vec::with_capacity(self.triangles.len() * 3);
            let mut normals = Vec::with_capacity(self.triangles.len() * 3);
            for (t, &n) in self.triangles.iter().zip(&self.normals) {
                let mid = |k: usize| {
                    let (a, b) = (t[k], t[(k + 1) % 3]);
                    mids.get(&(a.min(b), a.max(b))).copied()
                };
                let m = [mid(0), mid(1), mid(2)];
                let split = split_triangle(*t, m);
                normals.extend(std::iter::repeat_n(n, split.len()));
                triangles.extend(split);
            }
            self.triangles = triangles;
            self.normals = normals;
        }
    }

    /// As a [`RoomMesh`] with equirectangular UVs of each vertex's direction from the camera:
    /// `u` unwrapped per triangle across the seam (up to 1.5; the texture repeats in `u`), a
    /// vertex at a pole (on the vertical axis) taking the mean `u` of its triangle's others.
    /// Vertices are shared where position, normal and UV agree.
    pub fn to_room_mesh(&self) -> RoomMesh {
        let mut mesh = RoomMesh::default();
        let mut index: HashMap<(u32, [u64; 3], [u32; 2]), u32> = HashMap::new();
        for (t, n) in self.triangles.iter().zip(&self.normals) {
            let points = t.map(|i| self.positions[i as usize]);
            let uvs = triangle_uvs(points);
            for k in 0..3 {
                let key = (
                    t[k],
                    n.to_array().map(f64::to_bits),
                    uvs[k].map(f32::to_bits),
                );
                let next = mesh.positions.len() as u32;
                let i = *index.entry(key).or_insert_with(|| {
                    mesh.positions.push(points[k].as_vec3().to_array());
                    mesh.normals.push(n.as_vec3().to_array());
                    mesh.uvs.push(uvs[k]);
                    next
                });
                mesh.indices.push(i);
            }
        }
        mesh
    }
}

/// The triangles of `t` with the midpoints `m[k]` of its edges `k → k+1` that are split.
fn split_triangle(t: [u32; 3], m: [Option<u32>; 3]) -> Vec<[u32; 3]> {
    // Rotate so the split edges come first: every case is then one of four shapes.
    let count = m.iter().flatten().count();
    let start = (0..3)
        .find(|&r| match count {
            1 => m[r].is_some(),
            2 => m[r].is_some() && m[(r + 1) % 3].is_some(),
            _ => true,
        })
        .unwrap_or(0);
    let [a, b, c] = [t[start], t[(start + 1) % 3], t[(start + 2) % 3]];
    let [m0, m1, m2] = [m[start], m[(start + 1) % 3], m[(start + 2) % 3]];
    match (m0, m1, m2) {
        (Some(ab), Some(bc), Some(ca)) => vec![[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]],
        (Some(ab), Some(bc), None) => vec![[ab, b, bc], [a, ab, bc], [a, bc, c]],
        (Some(ab), None, None) => vec![[a, ab, c], [ab, b, c]],
        _ => vec![t],
    }
}

/// Equirectangular UVs of a triangle's corners (see [`Shell::to_room_mesh`]).
fn triangle_uvs(points: [DVec3; 3]) -> [[f32; 2]; 3] {
    let at_pole = |p: DVec3| p.x.hypot(p.z) <= 1e-9 * p.length();
    let mut uv = points.map(|p| match p.try_normalize() {
        Some(d) => {
            let (u, v) = pano::equirect::uv_from_dir(d);
            [u, v]
        }
        None => [0.5, 0.5],
    });
    let off_pole: Vec<usize> = (0..3).filter(|&k| !at_pole(points[k])).collect();
    let lo = off_pole
        .iter()
        .map(|&k| uv[k][0])
        .fold(f64::INFINITY, f64::min);
    let hi = off_pole
        .iter()
        .map(|&k| uv[k][0])
        .fold(f64::NEG_INFINITY, f64::max);
    if hi - lo > 0.5 {
        for &k in &off_pole {
            if uv[k][0] < 0.5 {
                uv[k][0] += 1.0;
            }
        }
    }
    if !off_pole.is_empty() {
        let mean = off_pole.iter().map(|&k| uv[k][0]).sum::<f64>() / off_pole.len() as f64;
        for k in 0..3 {
            if at_pole(points[k]) {
                uv[k][0] = mean;
            }
        }
    }
    uv.map(|[u, v]| [u as f32, v as f32])
}

/// The closed planar room of `layout`, unrefined (checked first: a layout that cannot be a
/// room's planes is refused with the reason).
pub fn planar_shell(layout: &Layout) -> Result<Shell, LayoutProblem> {
    layout.check()?;
    let corners: Vec<DVec2> = layout.walls.iter().map(|c| c.as_dvec2()).collect();
    let n = corners.len();
    // The floor's and the ceiling's points: the corners, then the point below (above) the
    // camera.
    let mut points = corners.clone();
    points.push(DVec2::ZERO);
    let mut flat = triangulate(&corners);
    insert_point(&mut flat, &points, n as u32);
    let (floor_y, ceiling_y) = (f64::from(layout.floor_y), f64::from(layout.ceiling_y));
    let mut shell = Shell::default();
    let lift = |p: DVec2, y: f64| DVec3::new(p.x, y, p.y);
    shell
        .positions
        .extend(points.iter().map(|&p| lift(p, floor_y)));
    shell
        .positions
        .extend(points.iter().map(|&p| lift(p, ceiling_y)));
    let up = points.len() as u32;
    // Counter-clockwise in (x, z) faces −Y: the ceiling's way; the floor runs the other way.
    for &[a, b, c] in &flat {
        shell.triangles.push([a, c, b]);
        shell.normals.push(DVec3::Y);
        shell.triangles.push([a + up, b + up, c + up]);
        shell.normals.push(-DVec3::Y);
    }
    for i in 0..n as u32 {
        let j = (i + 1) % n as u32;
        let e = corners[j as usize] - corners[i as usize];
        let inward = DVec3::new(-e.y, 0.0, e.x).normalize_or_zero();
        shell.triangles.push([i, j, j + up]);
        shell.triangles.push([i, j + up, i + up]);
        shell.normals.extend([inward, inward]);
    }
    Ok(shell)
}

/// The room mesh of `layout`'s planes: coarse (`None`, for the GPU, which projects per
/// fragment) or refined to `max_edge_rad` for a glTF viewer ([`GLTF_MAX_EDGE_RAD`]).
pub fn planar_mesh(layout: &Layout, max_edge_rad: Option<f64>) -> Result<RoomMesh, LayoutProblem> {
    let mut shell = planar_shell(layout)?;
    if let Some(angle) = max_edge_rad {
        shell.refine(angle);
    }
    Ok(shell.to_room_mesh())
}

/// The closed surface behind a depth mesh: `layout`'s planes scaled by [`BACKING_SCALE`] when it
/// can be a room's planes, else a box around the camera of half side `BACKING_SCALE` times
/// `far_m` (the farthest known depth; at least 1 m).
pub fn backing(layout: Option<&Layout>, far_m: f64) -> Shell {
    if let Some(shell) = layout.and_then(|l| planar_shell(l).ok()) {
        return shell.scaled(BACKING_SCALE);
    }
    let r = BACKING_SCALE
        * if far_m.is_finite() {
            far_m.max(1.0)
        } else {
            1.0
        };
    let square = [
        Vec2::new(-1.0, -1.0),
        Vec2::new(1.0, -1.0),
        Vec2::new(1.0, 1.0),
        Vec2::new(-1.0, 1.0),
    ];
    let cube = Layout::rect(square[0], square[2], -1.0, 1.0);
    match planar_shell(&cube) {
        Ok(shell) => shell.scaled(r),
        // The unit box always passes the check.
        Err(_) => Shell::default(),
    }
}

/// Triangles of a simple polygon with positive signed area (counter-clockwise in (x, z)), as
/// index triples into `corners`, each counter-clockwise. Ear clipping: O(n³), for the dozen
/// corners of a room. Corners in a straight line are kept (they are never an ear's tip).
pub fn triangulate(corners: &[DVec2]) -> Vec<[u32; 3]> {
    let mut left: Vec<u32> = (0..corners.len() as u32).collect();
    let mut out = Vec::with_capacity(corners.len().saturating_sub(2));
    let at = |i: u32| corners[i as usize];
    while left.len() > 3 {
        let m = left.len();
        let ear = (0..m).find(|&k| {
            let (p, c, q) = (left[(k + m - 1) % m], left[k], left[(k + 1) % m]);
            let (a, b, d) = (at(p), at(c), at(q));
            if (b - a).perp_dot(d - b) <= 0.0 {
                return false;
            }
            left.iter()
                .all(|&o| o == p || o == c || o == q || !inside_or_on(at(o), a, b, d))
        });
        // A simple polygon always has an ear; rounding can hide it, and then the most convex
        // corner goes.
        let k = ear.unwrap_or_else(|| {
            (0..m)
                .max_by(|&i, &j| {
                    let turn = |k: usize| {
                        let (p, c, q) = (left[(k + m - 1) % m], left[k], left[(k + 1) % m]);
                        (at(c) - at(p)).perp_dot(at(q) - at(c))
                    };
                    turn(i).total_cmp(&turn(j))
                })
                .unwrap_or(0)
        });
        out.push([left[(k + m - 1) % m], left[k], left[(k + 1) % m]]);
        left.remove(k);
    }
    if left.len() == 3 {
        out.push([left[0], left[1], left[2]]);
    }
    out
}

fn inside_or_on(p: DVec2, a: DVec2, b: DVec2, c: DVec2) -> bool {
    let s1 = (b - a).perp_dot(p - a);
    let s2 = (c - b).perp_dot(p - b);
    let s3 = (a - c).perp_dot(p - c);
    s1 >= 0.0 && s2 >= 0.0 && s3 >= 0.0
}

/// Inserts point `new` (of `points`) into the triangulation `tris` of the polygon: the triangle
/// holding it becomes three, or the two beside the edge it lies on become four, so no
/// T-junction forms. A point outside every triangle changes nothing.
fn insert_point(tris: &mut Vec<[u32; 3]>, points: &[DVec2], new: u32) {
    let p = points[new as usize];
    let at = |i: u32| points[i as usize];
    // Barycentric weights of p in each triangle; the one where the smallest is largest holds it.
    let weights = |t: &[u32; 3]| {
        let (a, b, c) = (at(t[0]), at(t[1]), at(t[2]));
        let area = (b - a).perp_dot(c - a);
        [
            (c - b).perp_dot(p - b) / area,
            (a - c).perp_dot(p - c) / area,
            (b - a).perp_dot(p - a) / area,
        ]
    };
    let Some((k, w)) = tris
        .iter()
        .enumerate()
        .map(|(k, t)| (k, weights(t)))
        .filter(|(_, w)| w.iter().all(|x| x.is_finite()))
        .max_by(|x, y| min3(x.1).total_cmp(&min3(y.1)))
    else {
        return;
    };
    if min3(w) < -1e-9 {
        return;
    }
    let t = tris[k];
    // Weight k near 0: p on the edge opposite corner k, from t[k+1] to t[k+2].
    const ON_EDGE: f64 = 1e-9;
    if let Some(e) = (0..3).find(|&e| w[e] < ON_EDGE) {
        let (a, b, c) = (t[(e + 1) % 3], t[(e + 2) % 3], t[e]);
        tris[k] = [c, a, new];
        tris.push([new, b, c]);
        if let Some(other) = tris
            .iter()
            .position(|s| (0..3).any(|r| s[r] == b && s[(r + 1) % 3] == a))
        {
            let s = tris[other];
            let r = (0..3).find(|&r| s[r] == b).unwrap_or(0);
            let d = s[(r + 2) % 3];
            tris[other] = [b, new, d];
            tris.push([new, a, d]);
        }
        return;
    }
    tris[k] = [t[0], t[1], new];
    tris.push([t[1], t[2], new]);
    tris.push([t[2], t[0], new]);
}

fn min3(w: [f64; 3]) -> f64 {
    w[0].min(w[1]).min(w[2])
}

#[cfg(test)]
mod tests;
