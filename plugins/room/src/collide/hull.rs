//! Convex hulls of furniture meshes, built once in the mesh's frame and posed every frame.
//!
//! **Building** is quickhull (Barber, Dobkin & Huhdanpaa, "The Quickhull Algorithm for Convex
//! Hulls", ACM TOMS 1996): start from a tetrahedron of extreme points, give every other point to
//! a face it lies outside of, then repeatedly take the point farthest outside any face, delete
//! the faces it sees, and close the hole (the *horizon*) with a fan of new faces from it. The
//! farthest point first makes the algorithm a greedy simplification as well: stopping after
//! [`MAX_HULL_VERTICES`] vertices keeps the hull small (so a hull–hull query stays in the
//! microseconds), and what it leaves out is bounded and reported as
//! [`ConvexHull::approximation_error_m`], the distance by which the farthest input point lies
//! outside. Numerically doubtful steps (a horizon that is not one simple loop, a new face that
//! would face inwards) skip that point rather than corrupt the hull; skipped points count in the
//! reported error too.
//!
//! **Degenerate input** (all points on a plane, a line or one spot) has no volume to hull; it
//! falls back to the points' axis-aligned bounding box (possibly flat), and
//! [`ConvexHull::is_box_fallback`] says so. No points, or a NaN or infinite point, is an error.
//!
//! **Stored** are the vertices, the face planes (coplanar triangles merged, so a cube has 6), and
//! the edges between faces of different planes, each with its two faces, which the separating
//! axis test uses to prune edge pairs on the Gauss map (see `sat.rs`). The hull lies inside the
//! points' true hull when the budget cut points off (by at most the reported error).
//!
//! **Posing** ([`PosedHull`]) applies a Bevy-style `Transform` (translation, rotation, non-zero
//! scale, possibly negative) to a copy: vertices and edge points as points, edge directions by the
//! linear part, normals by its inverse transpose. [`PosedHull::set_pose`] reuses the buffers.

use glam::{Quat, Vec3};

use super::sat::{BoxPolytope, Columns, Edge, Plane, PolyView};
use super::{CollideError, check_finite};

/// The default vertex budget of a hull. A hull of `v` vertices has at most `2v − 4` faces and
/// `3v − 6` edges; at 64 the pairwise test stays at some microseconds. Boxy furniture has far
/// fewer hull vertices and loses nothing; a smooth shape loses up to ~6 % of its radius (a
/// 2000-point unit sphere: 0.057, see the tests; a 1.8 m ellipsoid: ~3 cm, see the bench).
pub const MAX_HULL_VERTICES: usize = 64;

/// Points within this fraction of the point set's extent of a face count as on it. Large enough
/// to absorb f32 rounding of plane distances (~1e-7 relative), small enough (10 µm for a 1 m
/// piece) to be invisible.
const HULL_REL_EPS: f32 = 1e-5;

/// Faces whose normals are closer than this (cosine) are one plane: triangles of one flat side,
/// whose normals differ only by rounding (an angle below ~0.08°).
const COPLANAR_COS: f32 = 1.0 - 1e-6;

/// Scale components below this in magnitude make a posed hull flat: its normals are undefined.
const MIN_SCALE: f32 = 1e-6;

/// A convex polytope: vertices, face planes and edges, all in one frame (a mesh's local frame
/// when built, the world frame once posed).
#[derive(Debug, Clone, PartialEq)]
pub struct ConvexHull {
    vertices: Vec<Vec3>,
    planes: Vec<Plane>,
    edges: Vec<Edge>,
    centroid: Vec3,
    radius_m: f32,
    approximation_error_m: f32,
    box_fallback: bool,
    /// `vertices` as columns (see `sat.rs`), kept in step.
    vertex_columns: Columns,
}

impl ConvexHull {
    /// The convex hull of `points` (e.g. a glTF mesh's vertex positions), with at most
    /// [`MAX_HULL_VERTICES`] vertices. See the module docs for degenerate input.
    pub fn from_points(points: &[Vec3]) -> Result<ConvexHull, CollideError> {
        ConvexHull::from_points_capped(points, MAX_HULL_VERTICES)
    }

    /// As [`ConvexHull::from_points`] with a vertex budget of `max_vertices` (at least 4).
    pub fn from_points_capped(
        points: &[Vec3],
        max_vertices: usize,
    ) -> Result<ConvexHull, CollideError> {
        if points.is_empty() {
            return Err(CollideError::NoPoints);
        }
        for p in points {
            check_finite("hull point", &p.to_array())?;
        }
        match quickhull(points, max_vertices.max(4)) {
            Some(qh) => Ok(ConvexHull::from_triangles(points, &qh)),
            None => {
                let (lo, hi) = bounds(points);
                let mut hull = ConvexHull::from_aabb(lo, hi);
                hull.box_fallback = true;
                Ok(hull)
            }
        }
    }

    /// The box `[min, max]` (either may be the larger per axis) as a hull; flat or a point when
    /// extents are zero.
    pub fn from_aabb(min: Vec3, max: Vec3) -> ConvexHull {
        let (lo, hi) = (min.min(max), min.max(max));
        let b = BoxPolytope::from_axes(
            (lo + hi) * 0.5,
            [Vec3::X, Vec3::Y, Vec3::Z],
            (hi - lo) * 0.5,
        );
        ConvexHull {
            vertices: b.vertices.to_vec(),
            planes: b.planes.to_vec(),
            edges: b.edges.to_vec(),
            centroid: b.centre,
            radius_m: b.radius_m,
            approximation_error_m: 0.0,
            box_fallback: false,
            vertex_columns: Columns::default(),
        }
        .with_columns()
    }

    fn from_triangles(points: &[Vec3], qh: &Quickhull) -> ConvexHull {
        let mut used: Vec<u32> = qh.triangles.iter().flatten().copied().collect();
        used.sort_unstable();
        used.dedup();
        let index_of = |i: u32| used.binary_search(&i).unwrap_or(0);
        let vertices: Vec<Vec3> = used.iter().map(|&i| points[i as usize]).collect();
        let triangles: Vec<[usize; 3]> = qh.triangles.iter().map(|t| t.map(index_of)).collect();
        let normals: Vec<Vec3> = triangles
            .iter()
            .map(|&[a, b, c]| {
                (vertices[b] - vertices[a])
                    .cross(vertices[c] - vertices[a])
                    .normalize_or_zero()
            })
            .collect();

        // Coplanar triangles share one plane; `plane_of[t]` is triangle t's.
        let mut planes: Vec<Plane> = Vec::new();
        let plane_of: Vec<Option<u32>> = normals
            .iter()
            .map(|n| {
                if *n == Vec3::ZERO {
                    return None;
                }
                let found = planes.iter().position(|p| p.normal.dot(*n) > COPLANAR_COS);
                Some(found.unwrap_or_else(|| {
                    planes.push(Plane {
                        normal: *n,
                        offset_m: 0.0,
                    });
                    planes.len() - 1
                }) as u32)
            })
            .collect();
        // Each plane through the vertices farthest along it, so that a face query measures the
        // hull's true reach.
        for p in &mut planes {
            p.offset_m = vertices
                .iter()
                .map(|v| p.normal.dot(*v))
                .fold(f32::NEG_INFINITY, f32::max);
        }

        // Undirected edges with the triangles on either side; a closed hull has exactly two.
        // Edges inside one plane are no edges of the polytope.
        let mut sides: Vec<(usize, usize, usize)> = triangles
            .iter()
            .enumerate()
            .flat_map(|(t, &[a, b, c])| {
                [(a, b), (b, c), (c, a)].map(|(u, v)| (u.min(v), u.max(v), t))
            })
            .collect();
        sides.sort_unstable();
        let mut edges = Vec::new();
        for pair in sides.chunk_by(|x, y| (x.0, x.1) == (y.0, y.1)) {
            let &[(u, v, t1), (_, _, t2)] = pair else {
                continue;
            };
            let (Some(f1), Some(f2)) = (plane_of[t1], plane_of[t2]) else {
                continue;
            };
            let dir = (vertices[v] - vertices[u]).normalize_or_zero();
            if f1 != f2 && dir != Vec3::ZERO {
                edges.push(Edge {
                    point: vertices[u],
                    dir,
                    faces: [f1, f2],
                });
            }
        }

        let centroid = vertices.iter().copied().sum::<Vec3>() / vertices.len().max(1) as f32;
        let radius_m = max_distance(&vertices, centroid);
        let approximation_error_m = qh
            .left_out
            .iter()
            .map(|&i| {
                planes
                    .iter()
                    .map(|p| p.normal.dot(points[i as usize]) - p.offset_m)
                    .fold(f32::NEG_INFINITY, f32::max)
            })
            .fold(0.0, f32::max);
        ConvexHull {
            vertices,
            planes,
            edges,
            centroid,
            radius_m,
            approximation_error_m,
            box_fallback: false,
            vertex_columns: Columns::default(),
        }
        .with_columns()
    }

    fn with_columns(mut self) -> ConvexHull {
        self.sync_columns();
        self
    }

    fn sync_columns(&mut self) {
        self.vertex_columns.fill(self.vertices.iter().copied());
    }

    /// The hull's corners.
    pub fn vertices(&self) -> &[Vec3] {
        &self.vertices
    }

    /// The face planes as `(outward unit normal, offset)`: inside where `normal · x ≤ offset`.
    pub fn planes(&self) -> impl ExactSizeIterator<Item = (Vec3, f32)> + '_ {
        self.planes.iter().map(|p| (p.normal, p.offset_m))
    }

    /// How many edges (between faces of different planes) the hull has.
    pub fn edge_count(&self) -> usize {
        self.edges.len()
    }

    /// The distinct edge directions (unit, one sign per direction).
    pub fn edge_directions(&self) -> Vec<Vec3> {
        let mut dirs: Vec<Vec3> = Vec::new();
        for e in &self.edges {
            if !dirs.iter().any(|d| d.dot(e.dir).abs() > COPLANAR_COS) {
                dirs.push(e.dir);
            }
        }
        dirs
    }

    /// How far the farthest input point lies outside the hull, m: 0 unless the vertex budget cut
    /// points off (or a doubtful point was skipped). Points within the build tolerance
    /// (1e-5 × the extent) of a face count as on it and are not reported.
    pub fn approximation_error_m(&self) -> f32 {
        self.approximation_error_m
    }

    /// Whether the input was degenerate (flat, a line or a point) and this is its bounding box.
    pub fn is_box_fallback(&self) -> bool {
        self.box_fallback
    }

    /// The mean of the vertices (an interior point).
    pub fn centroid(&self) -> Vec3 {
        self.centroid
    }

    /// Whether `p` lies inside or within `tolerance_m` of the hull.
    pub fn contains(&self, p: Vec3, tolerance_m: f32) -> bool {
        self.planes
            .iter()
            .all(|pl| pl.normal.dot(p) - pl.offset_m <= tolerance_m)
    }

    /// The vertex farthest along `dir`.
    pub fn support(&self, dir: Vec3) -> Vec3 {
        self.vertices
            .iter()
            .copied()
            .max_by(|a, b| a.dot(dir).total_cmp(&b.dot(dir)))
            .unwrap_or(self.centroid)
    }

    /// Axis-aligned bounding box `(min, max)`.
    pub fn aabb(&self) -> (Vec3, Vec3) {
        bounds(&self.vertices)
    }

    fn translate(&mut self, by: Vec3) {
        for v in &mut self.vertices {
            *v += by;
        }
        for p in &mut self.planes {
            p.offset_m += p.normal.dot(by);
        }
        for e in &mut self.edges {
            e.point += by;
        }
        self.vertex_columns.add(by);
        self.centroid += by;
    }

    fn validate(&self) -> Result<(), CollideError> {
        for v in &self.vertices {
            check_finite("hull vertex", &v.to_array())?;
        }
        for p in &self.planes {
            check_finite(
                "hull plane",
                &[p.normal.x, p.normal.y, p.normal.z, p.offset_m],
            )?;
        }
        Ok(())
    }

    pub(crate) fn view(&self) -> PolyView<'_> {
        PolyView {
            vertices: self.vertex_columns.view(),
            planes: &self.planes,
            edges: &self.edges,
            centroid: self.centroid,
            radius_m: self.radius_m,
        }
    }
}

/// A [`ConvexHull`] placed in the world by a pose. The pose's translation is the *pivot* the
/// piece turns about when snapped to a wall.
#[derive(Debug, Clone, PartialEq)]
pub struct PosedHull {
    shape: ConvexHull,
    pivot: Vec3,
    rotation: Quat,
}

impl PosedHull {
    /// `local` moved by a Bevy-style pose: world = translation + rotation · (scale ⊙ local).
    /// Fails on non-finite numbers, a zero quaternion or a (near) zero scale component.
    pub fn new(
        local: &ConvexHull,
        translation: Vec3,
        rotation: Quat,
        scale: Vec3,
    ) -> Result<PosedHull, CollideError> {
        let mut posed = PosedHull {
            shape: ConvexHull::from_aabb(Vec3::ZERO, Vec3::ZERO),
            pivot: Vec3::ZERO,
            rotation: Quat::IDENTITY,
        };
        posed.set_pose(local, translation, rotation, scale)?;
        Ok(posed)
    }

    /// Re-poses `local` into this hull's buffers (no allocation once they are large enough).
    /// On error the hull is left unchanged.
    pub fn set_pose(
        &mut self,
        local: &ConvexHull,
        translation: Vec3,
        rotation: Quat,
        scale: Vec3,
    ) -> Result<(), CollideError> {
        check_finite("pose translation", &translation.to_array())?;
        check_finite("pose rotation", &rotation.to_array())?;
        check_finite("pose scale", &scale.to_array())?;
        let length = rotation.length();
        if length < 1e-3 {
            return Err(CollideError::BadRotation {
                rotation: rotation.to_array(),
                length,
            });
        }
        if scale.abs().min_element() < MIN_SCALE {
            return Err(CollideError::DegenerateScale {
                scale,
                min: MIN_SCALE,
            });
        }
        let r = rotation * length.recip();
        let m = glam::Mat3::from_quat(r);
        let point = |p: Vec3| translation + m * (scale * p);
        let normal = |n: Vec3| m * (n / scale);
        let s = &mut self.shape;
        s.vertices.clear();
        s.vertices.extend(local.vertices.iter().map(|&v| point(v)));
        s.planes.clear();
        s.planes.extend(local.planes.iter().map(|p| {
            // n·x ≤ d in the local frame is m·x' ≤ d + m·t in the world, m = R S⁻¹ n.
            let m = normal(p.normal);
            let length = m.length();
            Plane {
                normal: m / length,
                offset_m: (p.offset_m + m.dot(translation)) / length,
            }
        }));
        s.edges.clear();
        s.edges.extend(local.edges.iter().map(|e| Edge {
            point: point(e.point),
            dir: (m * (scale * e.dir)).normalize_or_zero(),
            faces: e.faces,
        }));
        s.centroid = point(local.centroid);
        s.radius_m = max_distance(&s.vertices, s.centroid);
        s.approximation_error_m = local.approximation_error_m * scale.abs().max_element();
        s.box_fallback = local.box_fallback;
        s.sync_columns();
        self.pivot = translation;
        self.rotation = r;
        Ok(())
    }

    /// The world-frame polytope.
    pub fn shape(&self) -> &ConvexHull {
        &self.shape
    }

    pub fn vertices(&self) -> &[Vec3] {
        &self.shape.vertices
    }

    /// The pose's translation (moved along by [`PosedHull::translate`]).
    pub fn pivot(&self) -> Vec3 {
        self.pivot
    }

    /// The pose's rotation (unit).
    pub fn rotation(&self) -> Quat {
        self.rotation
    }

    pub fn support(&self, dir: Vec3) -> Vec3 {
        self.shape.support(dir)
    }

    pub fn aabb(&self) -> (Vec3, Vec3) {
        self.shape.aabb()
    }

    /// Moves the posed hull (and its pivot) by `by_m`.
    pub fn translate(&mut self, by_m: Vec3) {
        self.shape.translate(by_m);
        self.pivot += by_m;
    }

    /// Checks that every number is finite (a `PosedHull` from [`PosedHull::new`] always is,
    /// unless later moved by a non-finite amount).
    pub fn validate(&self) -> Result<(), CollideError> {
        check_finite("hull pivot", &self.pivot.to_array())?;
        self.shape.validate()
    }

    pub(crate) fn view(&self) -> PolyView<'_> {
        self.shape.view()
    }
}

fn bounds(points: &[Vec3]) -> (Vec3, Vec3) {
    points.iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    )
}

fn max_distance(points: &[Vec3], from: Vec3) -> f32 {
    points.iter().map(|v| v.distance(from)).fold(0.0, f32::max)
}

/// The outcome of quickhull: outward-oriented triangles (indices into the input) and the points
/// that may lie outside them (cut by the budget or skipped).
#[derive(Debug)]
struct Quickhull {
    triangles: Vec<[u32; 3]>,
    left_out: Vec<u32>,
}

#[derive(Debug)]
struct Face {
    v: [u32; 3],
    normal: Vec3,
    offset: f32,
    outside: Vec<u32>,
    /// The outside point farthest from the face and its distance.
    far: Option<(u32, f32)>,
    alive: bool,
}

impl Face {
    fn new(points: &[Vec3], v: [u32; 3]) -> Option<Face> {
        let [a, b, c] = v.map(|i| points[i as usize]);
        let normal = (b - a).cross(c - a).try_normalize()?;
        Some(Face {
            v,
            normal,
            offset: normal.dot((a + b + c) / 3.0),
            outside: Vec::new(),
            far: None,
            alive: true,
        })
    }

    fn distance(&self, p: Vec3) -> f32 {
        self.normal.dot(p) - self.offset
    }

    fn add_outside(&mut self, i: u32, d: f32) {
        self.outside.push(i);
        if self.far.is_none_or(|(_, far)| d > far) {
            self.far = Some((i, d));
        }
    }

    fn has_edge(&self, a: u32, b: u32) -> bool {
        let [x, y, z] = self.v;
        (x, y) == (a, b) || (y, z) == (a, b) || (z, x) == (a, b)
    }
}

/// Gives point `i` to the first of `faces` it lies more than `eps` outside of; false if none.
fn assign(faces: &mut [Face], points: &[Vec3], i: u32, eps: f32) -> bool {
    let p = points[i as usize];
    for f in faces {
        let d = f.distance(p);
        if d > eps {
            f.add_outside(i, d);
            return true;
        }
    }
    false
}

/// Whether the directed edges form one closed loop through distinct vertices.
fn is_simple_loop(edges: &[(u32, u32)]) -> bool {
    let k = edges.len();
    if k < 3 {
        return false;
    }
    for (i, e) in edges.iter().enumerate() {
        if edges[..i].iter().any(|f| f.0 == e.0 || f.1 == e.1) {
            return false;
        }
    }
    let mut at = edges[0].1;
    for _ in 1..k {
        match edges.iter().find(|e| e.0 == at) {
            Some(e) => at = e.1,
            None => return false,
        }
    }
    at == edges[0].0
}

/// Quickhull with a vertex budget; `None` when the points span no volume.
fn quickhull(points: &[Vec3], max_vertices: usize) -> Option<Quickhull> {
    let (lo, hi) = bounds(points);
    let extent = (hi - lo).max_element();
    // Plane distances carry rounding proportional to the coordinates' magnitude as well.
    let magnitude = lo.abs().max(hi.abs()).max_element();
    let eps = HULL_REL_EPS * extent + 8.0 * f32::EPSILON * magnitude;
    if extent.is_nan() || extent <= 0.0 || points.len() < 4 || u32::try_from(points.len()).is_err()
    {
        return None;
    }
    let at = |i: u32| points[i as usize];

    // Initial tetrahedron: the farthest pair of axis extremes, the point farthest from their
    // line, the point farthest from the plane of those three.
    let mut extremes = [0u32; 6];
    for (i, p) in points.iter().enumerate() {
        for axis in 0..3 {
            if p[axis] < at(extremes[2 * axis])[axis] {
                extremes[2 * axis] = i as u32;
            }
            if p[axis] > at(extremes[2 * axis + 1])[axis] {
                extremes[2 * axis + 1] = i as u32;
            }
        }
    }
    let mut pair = (extremes[0], extremes[1]);
    for &i in &extremes {
        for &j in &extremes {
            if at(i).distance_squared(at(j)) > at(pair.0).distance_squared(at(pair.1)) {
                pair = (i, j);
            }
        }
    }
    let (i0, i1) = pair;
    let axis = (at(i1) - at(i0)).try_normalize()?;
    let from_line = |p: Vec3| {
        let v = p - at(i0);
        (v - axis * axis.dot(v)).length()
    };
    let i2 = farthest(points, from_line)?;
    if from_line(at(i2)) <= eps {
        return None;
    }
    let n = (at(i1) - at(i0)).cross(at(i2) - at(i0)).try_normalize()?;
    let from_plane = |p: Vec3| n.dot(p - at(i0)).abs();
    let i3 = farthest(points, from_plane)?;
    if from_plane(at(i3)) <= eps {
        return None;
    }
    let interior = (at(i0) + at(i1) + at(i2) + at(i3)) / 4.0;

    let mut faces: Vec<Face> = Vec::new();
    for tri in [[i0, i1, i2], [i0, i1, i3], [i0, i2, i3], [i1, i2, i3]] {
        let mut f = Face::new(points, tri)?;
        if f.distance(interior) > 0.0 {
            f = Face::new(points, [tri[0], tri[2], tri[1]])?;
        }
        faces.push(f);
    }
    for i in 0..points.len() as u32 {
        if ![i0, i1, i2, i3].contains(&i) {
            assign(&mut faces, points, i, eps);
        }
    }

    let mut vertex_count = 4;
    let mut skipped: Vec<u32> = Vec::new();
    let mut visible: Vec<usize> = Vec::new();
    let mut horizon: Vec<(u32, u32)> = Vec::new();
    let mut orphans: Vec<u32> = Vec::new();
    loop {
        if vertex_count >= max_vertices {
            // Earlier vertices may have been swallowed by later ones; count the real ones.
            let mut used: Vec<u32> = faces.iter().filter(|f| f.alive).flat_map(|f| f.v).collect();
            used.sort_unstable();
            used.dedup();
            vertex_count = used.len();
            if vertex_count >= max_vertices {
                break;
            }
        }
        let Some((fi, eye)) = faces
            .iter()
            .enumerate()
            .filter(|(_, f)| f.alive)
            .filter_map(|(i, f)| f.far.map(|(p, d)| (i, p, d)))
            .max_by(|a, b| a.2.total_cmp(&b.2))
            .map(|(i, p, _)| (i, p))
        else {
            break;
        };
        let p = at(eye);

        visible.clear();
        visible.extend((0..faces.len()).filter(|&i| faces[i].alive && faces[i].distance(p) > eps));
        horizon.clear();
        for &i in &visible {
            let [a, b, c] = faces[i].v;
            for (u, v) in [(a, b), (b, c), (c, a)] {
                if !visible.iter().any(|&j| faces[j].has_edge(v, u)) {
                    horizon.push((u, v));
                }
            }
        }
        let new_faces: Option<Vec<Face>> = horizon
            .iter()
            .map(|&(u, v)| Face::new(points, [u, v, eye]).filter(|f| f.distance(interior) < 0.0))
            .collect();
        let new_faces = match new_faces {
            Some(nf) if visible.contains(&fi) && is_simple_loop(&horizon) => nf,
            _ => {
                // Rounding made the step doubtful: leave this point out rather than risk a
                // broken hull.
                let f = &mut faces[fi];
                f.outside.retain(|&i| i != eye);
                f.far = f
                    .outside
                    .iter()
                    .map(|&i| (i, f.normal.dot(at(i)) - f.offset))
                    .max_by(|a, b| a.1.total_cmp(&b.1));
                skipped.push(eye);
                continue;
            }
        };

        orphans.clear();
        for &i in &visible {
            let f = &mut faces[i];
            f.alive = false;
            f.far = None;
            orphans.append(&mut f.outside);
        }
        let first_new = faces.len();
        faces.extend(new_faces);
        for &i in &orphans {
            if i != eye {
                // Points outside no new face are inside the grown hull: done with.
                assign(&mut faces[first_new..], points, i, eps);
            }
        }
        vertex_count += 1;
    }

    let mut left_out = skipped;
    let mut triangles = Vec::new();
    for f in faces.iter().filter(|f| f.alive) {
        triangles.push(f.v);
        left_out.extend_from_slice(&f.outside);
    }
    Some(Quickhull {
        triangles,
        left_out,
    })
}

/// The index of the point maximising `score` (the first on ties).
fn farthest(points: &[Vec3], score: impl Fn(Vec3) -> f32) -> Option<u32> {
    points
        .iter()
        .enumerate()
        .map(|(i, p)| (i, score(*p)))
        .fold(None, |best: Option<(usize, f32)>, (i, s)| match best {
            Some((_, b)) if b >= s => best,
            _ => Some((i, s)),
        })
        .map(|(i, _)| i as u32)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collide::obb::{Obb, obb_penetration};
    use crate::collide::sat::penetration;
    use proptest::prelude::*;

    fn cube_points(half: f32) -> Vec<Vec3> {
        (0..8)
            .map(|k| {
                Vec3::new(
                    if k & 1 != 0 { half } else { -half },
                    if k & 2 != 0 { half } else { -half },
                    if k & 4 != 0 { half } else { -half },
                )
            })
            .collect()
    }

    /// Points on a sphere (a Fibonacci spiral) plus the centre.
    fn sphere_points(n: usize, radius: f32) -> Vec<Vec3> {
        let golden = std::f32::consts::PI * (3.0 - 5f32.sqrt());
        let mut pts: Vec<Vec3> = (0..n)
            .map(|i| {
                let y = 1.0 - 2.0 * (i as f32 + 0.5) / n as f32;
                let r = (1.0 - y * y).sqrt();
                let phi = golden * i as f32;
                Vec3::new(r * phi.cos(), y, r * phi.sin()) * radius
            })
            .collect();
        pts.push(Vec3::ZERO);
        pts
    }

    #[test]
    fn cube_hull_has_six_planes_twelve_edges_three_directions() {
        let mut pts = cube_points(0.5);
        pts.push(Vec3::ZERO);
        pts.push(Vec3::new(0.5, 0.0, 0.0)); // on a face
        let h = ConvexHull::from_points(&pts).unwrap();
        assert_eq!(h.vertices().len(), 8);
        assert_eq!(h.planes().len(), 6);
        assert_eq!(h.edge_count(), 12);
        assert_eq!(h.edge_directions().len(), 3);
        assert!(!h.is_box_fallback());
        assert_eq!(h.approximation_error_m(), 0.0);
        for (n, d) in h.planes() {
            assert!((d - 0.5).abs() < 1e-6 && (n.abs().max_element() - 1.0).abs() < 1e-6);
        }
    }

    #[test]
    fn degenerate_points_fall_back_to_their_box_and_bad_points_fail() {
        let flat: Vec<Vec3> = (0..10)
            .map(|i| Vec3::new(i as f32 * 0.1, 0.2, (i * i) as f32 * 0.01))
            .collect();
        let h = ConvexHull::from_points(&flat).unwrap();
        assert!(h.is_box_fallback());
        assert_eq!(h.planes().len(), 6);
        for p in &flat {
            assert!(h.contains(*p, 1e-6));
        }
        let line = [
            Vec3::ZERO,
            Vec3::X,
            Vec3::X * 2.0,
            Vec3::X * 3.0,
            Vec3::X * 4.0,
        ];
        assert!(ConvexHull::from_points(&line).unwrap().is_box_fallback());
        assert!(
            ConvexHull::from_points(&[Vec3::ONE])
                .unwrap()
                .is_box_fallback()
        );
        assert!(
            ConvexHull::from_points(&[Vec3::ONE; 5])
                .unwrap()
                .is_box_fallback()
        );
        assert_eq!(ConvexHull::from_points(&[]), Err(CollideError::NoPoints));
        let mut nan = cube_points(1.0);
        nan.push(Vec3::new(0.0, f32::NAN, 0.0));
        assert!(matches!(
            ConvexHull::from_points(&nan),
            Err(CollideError::NonFinite { .. })
        ));
        nan[8] = Vec3::splat(f32::INFINITY);
        assert!(matches!(
            ConvexHull::from_points(&nan),
            Err(CollideError::NonFinite { .. })
        ));
    }

    #[test]
    fn the_budget_caps_vertices_and_reports_the_error() {
        let pts = sphere_points(2000, 1.0);
        let full = ConvexHull::from_points_capped(&pts, 5000).unwrap();
        assert_eq!(full.vertices().len(), 2000);
        assert!(full.approximation_error_m() < 1e-4);
        for cap in [8, 32, MAX_HULL_VERTICES] {
            let h = ConvexHull::from_points_capped(&pts, cap).unwrap();
            assert!(h.vertices().len() <= cap, "{} > {cap}", h.vertices().len());
            let worst = pts
                .iter()
                .map(|p| {
                    h.planes()
                        .map(|(n, d)| n.dot(*p) - d)
                        .fold(f32::MIN, f32::max)
                })
                .fold(0.0, f32::max);
            // The reported error is the true one.
            assert!(
                (worst - h.approximation_error_m()).abs() < 1e-4,
                "{worst} vs {}",
                h.approximation_error_m()
            );
            // Farthest-point-first: 64 vertices on a unit sphere cut off 0.057.
            if cap == MAX_HULL_VERTICES {
                assert!(worst < 0.07, "{worst}");
            }
        }
    }

    #[test]
    fn a_cube_hull_answers_as_its_box() {
        let local = ConvexHull::from_points(&cube_points(1.0)).unwrap();
        let poses = [
            (Vec3::new(0.3, 0.2, 0.1), Quat::from_rotation_y(0.4)),
            (
                Vec3::new(1.5, 0.4, -0.2),
                Quat::from_rotation_x(0.7) * Quat::from_rotation_z(0.3),
            ),
            (
                Vec3::new(1.0, 1.0, 0.0),
                Quat::from_rotation_z(std::f32::consts::FRAC_PI_4),
            ),
            (
                Vec3::new(1.9, 1.9, 1.9),
                Quat::from_rotation_y(1.0) * Quat::from_rotation_x(1.0),
            ),
            (Vec3::new(3.0, 0.0, 0.0), Quat::IDENTITY),
        ];
        let scale = Vec3::new(0.5, 0.8, 1.2);
        let box_a = Obb::new(Vec3::ZERO, Quat::IDENTITY, scale).unwrap();
        let hull_a = PosedHull::new(&local, Vec3::ZERO, Quat::IDENTITY, scale).unwrap();
        for (t, r) in poses {
            let box_b = Obb::new(t, r, scale).unwrap();
            let hull_b = PosedHull::new(&local, t, r, scale).unwrap();
            let exact = obb_penetration(&box_a, &box_b);
            let hull = penetration(&hull_a.view(), &hull_b.view());
            match (exact, hull) {
                (None, None) => {}
                (Some(e), Some(h)) => {
                    assert!((e.depth_m - h.depth_m).abs() < 1e-5, "{e:?} vs {h:?}");
                    assert!(e.normal.abs_diff_eq(h.normal, 1e-4), "{e:?} vs {h:?}");
                }
                other => panic!("pose {t} {r}: {other:?}"),
            }
        }
    }

    #[test]
    fn posing_maps_planes_and_a_mirror_keeps_them_outward() {
        let local = ConvexHull::from_points(&sphere_points(40, 1.0)).unwrap();
        let (t, r) = (Vec3::new(1.0, 2.0, 3.0), Quat::from_rotation_y(0.5));
        for scale in [Vec3::new(2.0, 0.5, 1.0), Vec3::new(-1.0, 1.0, 1.0)] {
            let posed = PosedHull::new(&local, t, r, scale).unwrap();
            let inside = t + r * (scale * local.centroid());
            assert!(posed.shape().contains(inside, 0.0));
            for v in posed.vertices() {
                assert!(posed.shape().contains(*v, 1e-5));
                // Some plane passes through every vertex.
                let on = posed
                    .shape()
                    .planes()
                    .map(|(n, d)| (n.dot(*v) - d).abs())
                    .fold(f32::MAX, f32::min);
                assert!(on < 1e-5);
            }
            let outside = t + r * (scale * Vec3::new(1.5, 0.0, 0.0));
            assert!(!posed.shape().contains(outside, 0.0));
        }
        assert!(matches!(
            PosedHull::new(&local, t, r, Vec3::new(1.0, 0.0, 1.0)),
            Err(CollideError::DegenerateScale { .. })
        ));
        assert!(matches!(
            PosedHull::new(&local, Vec3::NAN, r, Vec3::ONE),
            Err(CollideError::NonFinite { .. })
        ));
    }

    proptest! {
        #[test]
        fn hull_of_random_points_contains_them_all(
            pts in prop::collection::vec(prop::array::uniform3(-2.0f32..2.0), 4..60)
        ) {
            let pts: Vec<Vec3> = pts.into_iter().map(Vec3::from_array).collect();
            let h = ConvexHull::from_points_capped(&pts, 1000).unwrap();
            let tolerance = 1e-4 + h.approximation_error_m();
            for p in &pts {
                prop_assert!(h.contains(*p, tolerance), "{p} outside");
            }
            // Every vertex is an input point, and every plane touches the hull.
            for v in h.vertices() {
                prop_assert!(pts.contains(v));
            }
            for (n, d) in h.planes() {
                let reach = h.vertices().iter().map(|v| n.dot(*v)).fold(f32::MIN, f32::max);
                prop_assert!((reach - d).abs() < 1e-5);
            }
            if !h.is_box_fallback() {
                // Euler: a closed triangulated hull has 3v − 6 edges before merging coplanar
                // faces; merging only removes edges.
                prop_assert!(h.edge_count() <= 3 * h.vertices().len() - 6);
            }
            prop_assert!(h.approximation_error_m() < 1e-4);
        }

        #[test]
        fn capped_hull_contains_all_points_within_its_reported_error(
            pts in prop::collection::vec(prop::array::uniform3(-2.0f32..2.0), 4..300),
            cap in 4usize..40,
        ) {
            let pts: Vec<Vec3> = pts.into_iter().map(Vec3::from_array).collect();
            let h = ConvexHull::from_points_capped(&pts, cap).unwrap();
            prop_assert!(h.vertices().len() <= cap.max(8));
            for p in &pts {
                prop_assert!(h.contains(*p, 1e-4 + h.approximation_error_m()));
            }
        }
    }
}
