//! The separating axis test between two convex polytopes, with Gauss-map pruning of edge pairs.
//!
//! A convex polytope here is its vertices, its face planes (outward unit normal `n`, offset `d`,
//! inside where `n·x ≤ d`) and its edges, each with the indices of its two faces. The candidate
//! axes are the face normals of each and the crosses of edge pairs. Of the `E_a × E_b` edge
//! pairs only those whose arcs on the Gauss map cross (the first's from `n1` to `n2`, the
//! second's negated) build a face of the Minkowski difference `A − B`; the others can never be
//! the deepest axis and are skipped with four dot products (Gregorius, GDC 2013), run for one
//! edge of A against all of B's in vector lanes. For a Minkowski face the two edges are the
//! supporting features, so the separation along it is a single dot product of the vector between
//! the edges instead of a projection of every vertex (which is still done where that axis could
//! decide the answer, since a hull's merged near-coplanar faces make its Gauss map approximate).

use glam::Vec3;

use super::Penetration;
use super::obb::Obb;

/// Edge crosses shorter than this (sine of the angle between unit edges) come from parallel
/// edges, whose separation the face normals already test.
const PARALLEL_SIN: f32 = 1e-5;

/// A face plane: outward unit `normal`, inside where `normal · x ≤ offset_m`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Plane {
    pub normal: Vec3,
    pub offset_m: f32,
}

/// An edge: a `point` on it, its unit direction, and the indices (into the polytope's planes)
/// of its two faces, whose normals are the ends of its arc on the Gauss map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Edge {
    pub point: Vec3,
    pub dir: Vec3,
    pub faces: [u32; 2],
}

/// Structure-of-arrays copies of points, so that the projection of every vertex on an axis
/// compiles to vector instructions.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct Columns {
    pub x: Vec<f32>,
    pub y: Vec<f32>,
    pub z: Vec<f32>,
}

impl Columns {
    pub fn fill(&mut self, values: impl Iterator<Item = Vec3>) {
        self.x.clear();
        self.y.clear();
        self.z.clear();
        for v in values {
            self.x.push(v.x);
            self.y.push(v.y);
            self.z.push(v.z);
        }
    }

    pub fn add(&mut self, by: Vec3) {
        self.x.iter_mut().for_each(|v| *v += by.x);
        self.y.iter_mut().for_each(|v| *v += by.y);
        self.z.iter_mut().for_each(|v| *v += by.z);
    }

    pub fn view(&self) -> ColumnsView<'_> {
        ColumnsView {
            x: &self.x,
            y: &self.y,
            z: &self.z,
        }
    }
}

/// Borrowed [`Columns`], all three the same length.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ColumnsView<'a> {
    pub x: &'a [f32],
    pub y: &'a [f32],
    pub z: &'a [f32],
}

impl ColumnsView<'_> {
    fn len(&self) -> usize {
        self.x.len().min(self.y.len()).min(self.z.len())
    }

    /// `min_i n · v_i`, in eight lanes.
    fn min_dot(&self, n: Vec3) -> f32 {
        const LANES: usize = 8;
        let len = self.len();
        let (x, y, z) = (&self.x[..len], &self.y[..len], &self.z[..len]);
        let mut lanes = [f32::INFINITY; LANES];
        let whole = len / LANES * LANES;
        for c in (0..whole).step_by(LANES) {
            for l in 0..LANES {
                let d = x[c + l] * n.x + y[c + l] * n.y + z[c + l] * n.z;
                // `if <` rather than f32::min: maps to one `minps`.
                lanes[l] = if d < lanes[l] { d } else { lanes[l] };
            }
        }
        for i in whole..len {
            let d = x[i] * n.x + y[i] * n.y + z[i] * n.z;
            lanes[0] = if d < lanes[0] { d } else { lanes[0] };
        }
        lanes
            .into_iter()
            .fold(f32::INFINITY, |a, b| if b < a { b } else { a })
    }
}

/// Borrowed polytope data for one query. `centroid` is any interior point (used to orient edge
/// axes outward), `radius_m` bounds every vertex's distance from it.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PolyView<'a> {
    pub vertices: ColumnsView<'a>,
    pub planes: &'a [Plane],
    pub edges: &'a [Edge],
    pub centroid: Vec3,
    pub radius_m: f32,
}

/// A box as a polytope, on the stack: 8 corners, 6 planes, 12 edges.
#[derive(Debug, Clone, Copy)]
pub(crate) struct BoxPolytope {
    pub vertices: [Vec3; 8],
    pub planes: [Plane; 6],
    columns: [[f32; 8]; 3],
    pub edges: [Edge; 12],
    pub centre: Vec3,
    pub radius_m: f32,
}

impl BoxPolytope {
    pub fn new(b: &Obb) -> BoxPolytope {
        BoxPolytope::from_axes(b.centre, b.axes(), b.half_extents_m)
    }

    /// The box at `centre` with unit `axes` and half extents `h` (may be zero: a flat box).
    pub fn from_axes(centre: Vec3, axes: [Vec3; 3], h: Vec3) -> BoxPolytope {
        let h = h.to_array();
        let vertices = std::array::from_fn(|k| {
            let mut p = centre;
            for (i, axis) in axes.iter().enumerate() {
                p += *axis * if k & (1 << i) != 0 { h[i] } else { -h[i] };
            }
            p
        });
        let planes = std::array::from_fn(|f| {
            let (i, sign) = (f / 2, if f % 2 == 0 { 1.0 } else { -1.0 });
            let normal = axes[i] * sign;
            Plane {
                normal,
                offset_m: normal.dot(centre) + h[i],
            }
        });
        // Edge 4i + s runs along axis i at the signs (bit 0, bit 1 of s) of the other two axes;
        // plane 2i is the face along +axis i, 2i + 1 along −axis i.
        let edges = std::array::from_fn(|e| {
            let (i, s) = (e / 4, e % 4);
            let (j, k) = ((i + 1) % 3, (i + 2) % 3);
            let (pj, pk) = (s & 1 != 0, s & 2 != 0);
            let sign = |positive: bool| if positive { 1.0 } else { -1.0 };
            let face = |axis: usize, positive: bool| (2 * axis + usize::from(!positive)) as u32;
            Edge {
                point: centre + axes[j] * (sign(pj) * h[j]) + axes[k] * (sign(pk) * h[k]),
                dir: axes[i],
                faces: [face(j, pj), face(k, pk)],
            }
        });
        let columns = std::array::from_fn(|axis| vertices.map(|v: Vec3| v[axis]));
        BoxPolytope {
            vertices,
            planes,
            columns,
            edges,
            centre,
            radius_m: Vec3::from_array(h).length(),
        }
    }

    pub fn view(&self) -> PolyView<'_> {
        let [x, y, z] = &self.columns;
        PolyView {
            vertices: ColumnsView { x, y, z },
            planes: &self.planes,
            edges: &self.edges,
            centroid: self.centre,
            radius_m: self.radius_m,
        }
    }
}

/// Whether arcs `a→b` and `c→d` on the unit sphere cross; `b_x_a = b × a`, `d_x_c = d × c`.
/// The first two conditions put each arc's ends on opposite sides of the other's great circle,
/// the third rules out the crossing of the antipodal arcs. (The reference form of the test that
/// `edge_pairs` runs in vector lanes.)
#[cfg(test)]
fn arcs_cross(a: Vec3, b: Vec3, b_x_a: Vec3, c: Vec3, d: Vec3, d_x_c: Vec3) -> bool {
    let cba = c.dot(b_x_a);
    let dba = d.dot(b_x_a);
    let adc = a.dot(d_x_c);
    let bdc = b.dot(d_x_c);
    cba * dba < 0.0 && adc * bdc < 0.0 && cba * bdc > 0.0
}

/// Edges of a polytope a query handles with stack buffers (a hull of [`super::MAX_HULL_VERTICES`]
/// = 64 vertices has at most 3·64 − 6 = 186); larger ones use the heap.
const STACK_EDGES: usize = 192;

/// B's lowest minus A's highest projection on `axis` (< 0: overlapping by that much).
fn exact_separation(a: &PolyView, b: &PolyView, axis: Vec3) -> f32 {
    b.vertices.min_dot(axis) + a.vertices.min_dot(-axis)
}

/// Every candidate axis of the pair, as `(axis, separation, exact)` where `axis` points from `a`
/// towards `b` and `separation` is B's lowest minus A's highest projection on it (< 0:
/// overlapping by that much). Face axes are exact. Edge axes give the separation of the two
/// edges, `exact == false`: an upper bound, exact for a true Minkowski face, but a hull's Gauss
/// map is only as true as its merged planes (triangles within 0.08° count as one), so callers
/// refine it with [`exact_separation`] where it matters. Stops early, returning `false`, when
/// `visit` returns `false`.
fn for_each_axis(
    a: &PolyView,
    b: &PolyView,
    mut visit: impl FnMut(Vec3, f32, bool) -> bool,
) -> bool {
    for p in a.planes {
        if !visit(p.normal, b.vertices.min_dot(p.normal) - p.offset_m, true) {
            return false;
        }
    }
    for p in b.planes {
        if !visit(-p.normal, a.vertices.min_dot(p.normal) - p.offset_m, true) {
            return false;
        }
    }
    // Per edge of B, its arc on the Gauss map as columns, once per query; then per edge of A,
    // the whole arc-crossing test against every edge of B in vector lanes, and the few pairs
    // that pass (the Minkowski faces) measured one by one.
    let ne = b.edges.len();
    let mut stack = [[0.0f32; STACK_EDGES]; EDGE_COLUMNS];
    let mut stack_hit = [0u32; STACK_EDGES];
    let mut heap: [Vec<f32>; EDGE_COLUMNS] = Default::default();
    let mut heap_hit = Vec::new();
    let (columns, hit): ([&mut [f32]; EDGE_COLUMNS], &mut [u32]) = if ne <= STACK_EDGES {
        (stack.each_mut().map(|c| &mut c[..ne]), &mut stack_hit[..ne])
    } else {
        // Hulls built with a budget above MAX_HULL_VERTICES: the same on the heap.
        for c in &mut heap {
            c.resize(ne, 0.0);
        }
        heap_hit.resize(ne, 0);
        (
            heap.each_mut().map(|c| c.as_mut_slice()),
            heap_hit.as_mut_slice(),
        )
    };
    let [n1x, n1y, n1z, n2x, n2y, n2z, arc_x, arc_y, arc_z] = columns;
    let normal = |f: u32| b.planes.get(f as usize).map_or(Vec3::ZERO, |p| p.normal);
    for (j, eb) in b.edges.iter().enumerate() {
        let (n1, n2) = (normal(eb.faces[0]), normal(eb.faces[1]));
        // In A − B the arc runs from c = −n1 to d = −n2; its plane's normal d × c = n2 × n1.
        let arc = n2.cross(n1);
        (n1x[j], n1y[j], n1z[j]) = (n1.x, n1.y, n1.z);
        (n2x[j], n2y[j], n2z[j]) = (n2.x, n2.y, n2.z);
        (arc_x[j], arc_y[j], arc_z[j]) = (arc.x, arc.y, arc.z);
    }
    edge_pairs(
        a,
        b,
        [
            &*n1x, &*n1y, &*n1z, &*n2x, &*n2y, &*n2z, &*arc_x, &*arc_y, &*arc_z,
        ],
        hit,
        &mut visit,
    )
}

/// Columns per edge of B in the edge query: n1, n2 and the arc normal, x, y, z each.
const EDGE_COLUMNS: usize = 9;

/// Verdicts of the edge query scanned at a time (one OR of a vector register each).
const HIT_CHUNK: usize = 8;

/// Every Minkowski face made by an edge of `a` and an edge of `b`, given B's edges' face normals
/// and arc normals as columns (all slices the length of `b.edges`), visited as in
/// [`for_each_axis`]. This is [`arcs_cross`] for one edge of A against all of B at once.
fn edge_pairs(
    a: &PolyView,
    b: &PolyView,
    columns: [&[f32]; 9],
    hit: &mut [u32],
    visit: &mut impl FnMut(Vec3, f32, bool) -> bool,
) -> bool {
    let ne = columns
        .iter()
        .map(|c| c.len())
        .fold(b.edges.len().min(hit.len()), usize::min);
    let [n1x, n1y, n1z, n2x, n2y, n2z, arc_x, arc_y, arc_z] = columns.map(|c| &c[..ne]);
    let hit = &mut hit[..ne];
    let normal = |planes: &[Plane], f: u32| planes.get(f as usize).map_or(Vec3::ZERO, |p| p.normal);
    for ea in a.edges {
        let (na, nb) = (normal(a.planes, ea.faces[0]), normal(a.planes, ea.faces[1]));
        let b_x_a = nb.cross(na);
        for j in 0..ne {
            // c = −n1, d = −n2 (B's arc in A − B).
            let cba = -(n1x[j] * b_x_a.x + n1y[j] * b_x_a.y + n1z[j] * b_x_a.z);
            let dba = -(n2x[j] * b_x_a.x + n2y[j] * b_x_a.y + n2z[j] * b_x_a.z);
            let adc = na.x * arc_x[j] + na.y * arc_y[j] + na.z * arc_z[j];
            let bdc = nb.x * arc_x[j] + nb.y * arc_y[j] + nb.z * arc_z[j];
            // `&`, not `&&`: no branches, so the loop runs in vector lanes.
            let crosses = (cba * dba < 0.0) & (adc * bdc < 0.0) & (cba * bdc > 0.0);
            hit[j] = u32::from(crosses);
        }
        // Few pairs pass: skip empty chunks of verdicts whole.
        for (chunk, edges) in hit.chunks(HIT_CHUNK).zip(b.edges.chunks(HIT_CHUNK)) {
            if chunk.iter().fold(0, |any, h| any | h) == 0 {
                continue;
            }
            for (eb, _) in edges.iter().zip(chunk).filter(|(_, h)| **h != 0) {
                if !edge_axis(a, ea, eb, visit) {
                    return false;
                }
            }
        }
    }
    true
}

/// Visits the axis of the edge pair (`ea` of `a`, `eb` of the other), a Minkowski face; `false`
/// when `visit` says stop.
fn edge_axis(
    a: &PolyView,
    ea: &Edge,
    eb: &Edge,
    visit: &mut impl FnMut(Vec3, f32, bool) -> bool,
) -> bool {
    let cross = ea.dir.cross(eb.dir);
    let length = cross.length();
    if length < PARALLEL_SIN {
        return true;
    }
    let mut axis = cross / length;
    if axis.dot(ea.point - a.centroid) < 0.0 {
        axis = -axis;
    }
    visit(axis, axis.dot(eb.point - ea.point), false)
}

/// Whether the bounding spheres already show the pair apart (or an input is not finite).
fn spheres_apart(a: &PolyView, b: &PolyView) -> bool {
    let (gap, reach) = (a.centroid.distance(b.centroid), a.radius_m + b.radius_m);
    gap >= reach || gap.is_nan() || reach.is_nan()
}

/// How to move `a` out of `b`, exact (the penetration depth of the pair), or `None` when they
/// are separated, touch, or an input is not finite.
pub(crate) fn penetration(a: &PolyView, b: &PolyView) -> Option<Penetration> {
    if spheres_apart(a, b) {
        return None;
    }
    let mut best_axis = Vec3::ZERO;
    let mut best_separation = f32::NEG_INFINITY;
    let overlapping = for_each_axis(a, b, |axis, bound, exact| {
        if !exact && bound < 0.0 && bound <= best_separation {
            // The true separation is lower still: neither the best nor separating.
            return true;
        }
        let Some(separation) = overlap_separation(a, b, axis, bound, exact) else {
            return false;
        };
        if separation > best_separation {
            best_separation = separation;
            best_axis = axis;
        }
        true
    });
    if !overlapping {
        return None;
    }
    Penetration {
        normal: -best_axis,
        depth_m: -best_separation,
    }
    .finite()
}

/// The separation of `a` and `b` along `axis` (the bound itself when it is exact), or `None`
/// when they do not overlap there (or it is not a number): then `axis` separates them.
fn overlap_separation(
    a: &PolyView,
    b: &PolyView,
    axis: Vec3,
    bound: f32,
    exact: bool,
) -> Option<f32> {
    let separation = if exact {
        bound
    } else {
        exact_separation(a, b, axis)
    };
    (separation < 0.0).then_some(separation)
}

/// How far `a` must move along the unit `dir` to leave `b` (the exit of the ray `t·dir` from the
/// Minkowski difference), or `None` when separated, touching or not finite.
pub(crate) fn penetration_along(a: &PolyView, b: &PolyView, dir: Vec3) -> Option<f32> {
    if spheres_apart(a, b) {
        return None;
    }
    let mut best = f32::INFINITY;
    let overlapping = for_each_axis(a, b, |axis, bound, exact| {
        // Moving a by t·dir lowers the separation by t·(axis·dir); a leaves along −axis.
        let rate = -axis.dot(dir);
        // A bound on the separation bounds t from below: refine only where it could win.
        if !exact && bound < 0.0 && (rate <= 0.0 || -bound / rate >= best) {
            return true;
        }
        let Some(separation) = overlap_separation(a, b, axis, bound, exact) else {
            return false;
        };
        if rate > 0.0 {
            best = best.min(-separation / rate);
        }
        true
    });
    (overlapping && best.is_finite()).then_some(best)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collide::obb::{arb_obb, obb_penetration, obb_penetration_along};
    use proptest::prelude::*;

    #[test]
    fn arcs_cross_only_on_the_same_hemisphere() {
        let (a, b) = (Vec3::X, Vec3::Y);
        let (c, d) = (Vec3::new(1.0, 1.0, 1.0), Vec3::new(1.0, 1.0, -1.0));
        assert!(arcs_cross(a, b, b.cross(a), c, d, d.cross(c)));
        let (c, d) = (-c, -d);
        assert!(!arcs_cross(a, b, b.cross(a), c, d, d.cross(c)));
        // Orientation of either arc does not matter.
        let (c, d) = (-c, -d);
        assert!(arcs_cross(b, a, a.cross(b), d, c, c.cross(d)));
    }

    proptest! {
        /// The generic polytope test on two boxes equals the dedicated 15-axis test: every
        /// Minkowski face of two boxes is among the pruned candidates.
        #[test]
        fn box_polytopes_agree_with_the_box_test(a in arb_obb(), b in arb_obb()) {
            let (pa, pb) = (BoxPolytope::new(&a), BoxPolytope::new(&b));
            let generic = penetration(&pa.view(), &pb.view());
            let exact = obb_penetration(&a, &b);
            match (generic, exact) {
                (None, None) => {}
                (Some(g), Some(e)) => {
                    prop_assert!((g.depth_m - e.depth_m).abs() < 1e-4, "{g:?} vs {e:?}");
                    let dir = Vec3::new(0.0, 0.6, -0.8);
                    let tg = penetration_along(&pa.view(), &pb.view(), dir).unwrap();
                    let te = obb_penetration_along(&a, &b, dir).unwrap();
                    prop_assert!((tg - te).abs() < 1e-4, "{tg} vs {te}");
                }
                (g, e) => prop_assert!(
                    g.or(e).is_some_and(|p| p.depth_m < 1e-4),
                    "generic {g:?}, exact {e:?}"
                ),
            }
        }
    }
}
