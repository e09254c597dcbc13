//! The restricted quadtree over the `W × H` cells of the lattice: which square blocks may stand
//! as one leaf, which do at a given tolerance, and how each leaf is triangulated.
//!
//! A block of size `s = 2^l` at `(bx, by)` (both multiples of `s`) has corners `tl = (bx, by)`,
//! `tr = (bx + s, by)`, `bl = (bx, by + s)`, `br = (bx + s, by + s)`, the bottom ones aliased into
//! the last lattice row when the block touches it. Its error is that of its two-triangle split
//! `(tl, bl, br), (tl, br, tr)`: the largest, over its `(s + 1)²` lattice vertices, of the depth
//! error against the tolerance and of the texture slip against its tolerance (see
//! [`super::lattice::Tri::error`]). A block may merge only when every vertex has known depth and
//! every cell's sides pass the discontinuity test, whatever the tolerance: a loose budget never
//! hangs a sheet across a jump.
//!
//! At a tolerance factor `t` the leaves are chosen top down (a block is a leaf when its error is
//! at most `t`), then balanced 2:1 across sides, the seam included, by the classic ripple: leaves
//! are visited from fine to coarse and split any side neighbour two or more levels coarser. A
//! leaf with a finer neighbour on a side takes that side's midpoint and becomes a fan around its
//! centre, whose error depends on which sides are split. A leaf whose actual triangulation
//! exceeds `t` is split and the balance repeated, until none does: every pixel a leaf covers is
//! within `t` times the tolerance of the triangle the final mesh draws there, measured the same
//! way the statistics measure it.
//!
//! Errors are measured when first asked for, and only as far as the question needs: a block
//! measured against `t` stops at its first pixel past `t` (its centre and the middles of its
//! triangles come first, where curvature and the equirectangular bend show) and remembers "more
//! than `t`". Selection from the root down thus measures each pixel about once, where measuring
//! every block of every level would measure it once per level; a triangle budget's search
//! re-measures only blocks whose remembered bound does not answer its new `t`. Fan errors are
//! kept per side and split state, so a fan is measured once per pixel for the sides it has.

use std::collections::HashMap;

use glam::{DVec2, DVec3};
use pano::bundle::depth_is_known;
use rayon::prelude::*;

use super::lattice::{Error, Lattice, MAX_EDGE_STRETCH, Tolerance, Tri};

/// A lattice vertex `(x, y)`, `x ∈ 0..=W`, `y ∈ 0..H` (already aliased).
pub(super) type V = (u32, u32);

/// The error of a block that may not merge (unknown depth or a discontinuity inside it).
pub(super) const NOT_MERGEABLE: f32 = f32::INFINITY;

/// What a stored error says about tolerance factor `t`. Stored errors are NaN (not measured), a
/// ratio `≥ 0` (exact, rounded up; [`NOT_MERGEABLE`] included), or `−r` for "more than `r`" (the
/// measurement stopped at the first pixel past `r`). `None`: measure again, up to `t`.
#[inline]
fn fits(stored: f32, t: f32) -> Option<bool> {
    if stored >= 0.0 {
        Some(stored <= t)
    } else if -stored >= t {
        Some(false)
    } else {
        None
    }
}

/// Whether a fan with `split` sides fits `t`, from its per-side errors.
fn fan_fits(errors: &[f32; 8], split: &[bool; 4], t: f32) -> Option<bool> {
    let mut unknown = false;
    for i in 0..4 {
        match fits(errors[2 * i + usize::from(split[i])], t) {
            Some(false) => return Some(false),
            None => unknown = true,
            Some(true) => {}
        }
    }
    (!unknown).then_some(true)
}

// Unit-cell triangulation bits ([`Quadtree::unit_cell`]).
/// The unit cell is split along `tr–bl` rather than `tl–br`.
const CELL_ANTI: u8 = 2;
const CELL_TRI_A: u8 = 4;
const CELL_TRI_B: u8 = 8;
/// Triangles with known corners dropped because an edge jumps.
const CELL_DROP_A: u8 = 16;
const CELL_DROP_B: u8 = 32;

/// Per-vertex flags: the depth is known.
const V_KNOWN: u8 = 1;
/// The edge to `(x + 1, y)` lies on a surface.
const V_RIGHT: u8 = 2;
/// The edge to `(x, y + 1)` lies on a surface.
const V_DOWN: u8 = 4;

/// One leaf of a configuration.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct Leaf {
    pub x: u32,
    pub y: u32,
    pub level: u8,
}

impl Leaf {
    pub fn size(&self) -> u32 {
        1 << self.level
    }
}

/// The triangles of one leaf, in lattice vertices, counter-clockwise seen from the centre.
#[derive(Clone, Copy, Debug)]
pub(super) struct LatticeTris {
    pub tris: [[V; 3]; 8],
    pub len: usize,
}

impl LatticeTris {
    fn new() -> Self {
        LatticeTris {
            tris: [[(0, 0); 3]; 8],
            len: 0,
        }
    }

    /// Appends `t` unless it has no area in the lattice (an aliased corner, a centre on the
    /// block's edge).
    fn push(&mut self, t: [V; 3]) {
        if cross(t[0], t[1], t[2]) != 0 {
            self.tris[self.len] = t;
            self.len += 1;
        }
    }

    pub fn as_slice(&self) -> &[[V; 3]] {
        &self.tris[..self.len]
    }
}

/// `(a − o) × (b − o)` in the lattice (x right, y down). Negative for triangles that wind
/// counter-clockwise seen from the centre.
#[inline]
pub(super) fn cross(o: V, a: V, b: V) -> i64 {
    let (ox, oy) = (i64::from(o.0), i64::from(o.1));
    let (ax, ay) = (i64::from(a.0) - ox, i64::from(a.1) - oy);
    let (bx, by) = (i64::from(b.0) - ox, i64::from(b.1) - oy);
    ax * by - ay * bx
}

/// The pieces of a block's fan: centre, corners in boundary order (`tl, bl, br, tr`, so side
/// `i` runs from `corner[i]` to `corner[(i + 1) % 4]`: left, bottom, right, top) and the side
/// midpoints.
#[derive(Clone, Copy, Debug)]
pub(super) struct Fan {
    pub centre: V,
    pub corner: [V; 4],
    pub mid: [V; 4],
}

impl Fan {
    /// The unsplit wedge of side `i`.
    pub fn wedge(&self, i: usize) -> [V; 3] {
        [self.centre, self.corner[i], self.corner[(i + 1) % 4]]
    }

    /// The two halves of side `i`'s wedge when its midpoint is a vertex.
    pub fn halves(&self, i: usize) -> [[V; 3]; 2] {
        [
            [self.centre, self.corner[i], self.mid[i]],
            [self.centre, self.mid[i], self.corner[(i + 1) % 4]],
        ]
    }

    /// Whether side `i`'s unsplit wedge, and each half of its split wedge, have area.
    fn shapes(&self) -> ([bool; 4], [[bool; 2]; 4]) {
        let area = |t: [V; 3]| cross(t[0], t[1], t[2]) != 0;
        (
            std::array::from_fn(|i| area(self.wedge(i))),
            std::array::from_fn(|i| self.halves(i).map(area)),
        )
    }

    /// The side whose wedge holds `p`, a vertex of the block: the first, in side order, whose
    /// (non-degenerate) wedge holds it, edges included. Only the two edges through the centre
    /// need testing: every vertex of the block is inside its outer side.
    pub fn wedge_of(&self, p: V, has_area: &[bool; 4]) -> usize {
        let mut fallback = None;
        for (i, _) in has_area.iter().enumerate().filter(|(_, area)| **area) {
            let (a, b) = (self.corner[i], self.corner[(i + 1) % 4]);
            if cross(self.centre, a, p) <= 0 && cross(b, self.centre, p) <= 0 {
                return i;
            }
            fallback.get_or_insert(i);
        }
        fallback.unwrap_or(0)
    }

    /// Which half of side `i`'s split wedge holds `p`: the first when it has area and holds
    /// it, else the second when that has area.
    pub fn half_of(&self, i: usize, p: V, has_area: &[bool; 2]) -> usize {
        let (a, m) = (self.corner[i], self.mid[i]);
        let in_first = cross(self.centre, a, p) <= 0 && cross(m, self.centre, p) <= 0;
        if (has_area[0] && in_first) || !has_area[1] {
            0
        } else {
            1
        }
    }
}

/// A fan's triangles prepared for ray queries, `None` where one has no area.
#[derive(Clone, Copy, Debug)]
pub(super) struct FanTris {
    pub wedges: [Option<Tri>; 4],
    pub halves: [[Option<Tri>; 2]; 4],
    wedge_area: [bool; 4],
    half_area: [[bool; 2]; 4],
}

impl FanTris {
    /// The triangle covering vertex `p` in the fan with `split` sides.
    #[inline]
    pub fn triangle_of(&self, fan: &Fan, split: &[bool; 4], p: V) -> Option<&Tri> {
        let i = fan.wedge_of(p, &self.wedge_area);
        if split[i] {
            self.halves[i][fan.half_of(i, p, &self.half_area[i])].as_ref()
        } else {
            self.wedges[i].as_ref()
        }
    }
}

/// How a leaf of size 2 or more is triangulated. Which triangle covers which vertex is decided
/// the same way when the error is measured for the choice of leaves and for the statistics.
#[derive(Clone, Copy, Debug)]
pub(super) enum Layout {
    /// `(tl, bl, br)` holds the vertices on or below the diagonal `tl → br`, `(tl, br, tr)` the
    /// rest.
    Split {
        tl: V,
        tr: V,
        bl: V,
        br: V,
    },
    Fan {
        fan: Fan,
        split: [bool; 4],
    },
}

/// The leaves at one tolerance.
#[derive(Clone, Debug)]
pub(super) struct Config {
    pub leaves: Vec<Leaf>,
    /// Per leaf, which sides carry a midpoint ([`Quadtree::split_sides`]).
    pub splits: Vec<[bool; 4]>,
}

/// The precomputed quadtree of one depth plane.
#[derive(Debug)]
pub(super) struct Quadtree<'a> {
    pub lattice: &'a Lattice<'a>,
    /// Cells per row (`W`) and rows of cells (`H`).
    pub w: u32,
    pub h: u32,
    pub root_level: u8,
    vertex: Vec<u8>,
    /// `[level][block]`, blocks row-major, level 0 unused: the two-triangle error as [`fits`]
    /// reads it, measured when selection first asks, [`NOT_MERGEABLE`] where unknown depth or a
    /// tear lies inside.
    err2: Vec<Vec<f32>>,
    /// Fan errors per block, `[side · 2 + split]`, filled when first needed.
    fan: HashMap<(u8, u32, u32), [f32; 8]>,
    tolerance: Tolerance,
}

/// `ratio` as an f32 no smaller than it, so `stored ≤ t` implies `ratio ≤ t`.
fn round_up(ratio: f64) -> f32 {
    let r = ratio as f32;
    if f64::from(r) < ratio { r.next_up() } else { r }
}

impl<'a> Quadtree<'a> {
    /// Flags every pixel's edges and every block that may merge; errors are measured later, as
    /// selection asks for them. `root_level` is log2 of the root block size, which must divide
    /// both `W` and `H`.
    pub fn new(lattice: &'a Lattice<'a>, root_level: u8, tolerance: Tolerance) -> Self {
        let (w, h) = (lattice.width, lattice.height);
        let vertex = vertex_flags(lattice);
        let mut mergeable = cell_mergeable(lattice, &vertex);
        let mut err2 = vec![Vec::new()];
        for level in 1..=root_level {
            let s = 1u32 << level;
            let (nx, ny) = (w / s, h / s);
            let child_nx = nx * 2;
            mergeable = (0..nx * ny)
                .map(|b| {
                    let (i, j) = (b % nx, b / nx);
                    let c = |di: u32, dj: u32| {
                        mergeable[((2 * j + dj) * child_nx + 2 * i + di) as usize]
                    };
                    c(0, 0) && c(1, 0) && c(0, 1) && c(1, 1)
                })
                .collect();
            err2.push(
                mergeable
                    .iter()
                    .map(|&m| if m { f32::NAN } else { NOT_MERGEABLE })
                    .collect(),
            );
        }
        Quadtree {
            lattice,
            w,
            h,
            root_level,
            vertex,
            err2,
            fan: HashMap::new(),
            tolerance,
        }
    }

    fn tri(&self, t: [V; 3]) -> Tri {
        let l = self.lattice;
        Tri::new(
            t.map(|(x, y)| l.point(x, y)),
            t.map(|(x, y)| DVec2::new(f64::from(x), f64::from(y))),
        )
    }

    /// The block's corners, the bottom ones aliased.
    fn corners(&self, bx: u32, by: u32, s: u32) -> (V, V, V, V) {
        let yb = self.lattice.row(by + s);
        ((bx, by), (bx + s, by), (bx, yb), (bx + s, yb))
    }

    fn fan_of(&self, bx: u32, by: u32, s: u32) -> Fan {
        let (tl, tr, bl, br) = self.corners(bx, by, s);
        let half = s / 2;
        let ym = by + half;
        Fan {
            centre: (bx + half, ym),
            corner: [tl, bl, br, tr],
            mid: [(bx, ym), (bx + half, bl.1), (bx + s, ym), (bx + half, by)],
        }
    }

    /// Error of pixel `p` against `tri`.
    #[inline]
    fn error_at(&self, tri: &Tri, p: V) -> Error {
        let l = self.lattice;
        tri.error(
            l.dir(p.0, p.1),
            f64::from(l.depth_m(p.0, p.1)),
            DVec2::new(f64::from(p.0), f64::from(p.1)),
            l.cos_lat(p.1),
            &self.tolerance,
        )
    }

    fn exceeds(e: Error, ratio: f64) -> bool {
        e.depth > ratio || e.uv_sq > ratio * ratio
    }

    /// The error of the block's two triangles over its vertices (corners excluded: they are
    /// exact), or `−give_up` as soon as one exceeds `give_up` (see [`fits`]).
    fn two_triangle_error(&self, bx: u32, by: u32, s: u32, give_up: f32) -> f32 {
        let limit = f64::from(give_up);
        let l = self.lattice;
        let (tl, tr, bl, br) = self.corners(bx, by, s);
        let lower = self.tri([tl, bl, br]);
        let upper = self.tri([tl, br, tr]);
        let height = bl.1 - by;
        let mut worst = Error::default();
        // A curved or creased block fails first at its centre, one bent by the equirectangular
        // mapping inside its triangles: a failing block costs a ray or three.
        if s >= 4 {
            let probes = [
                (bx + s / 2, by + s / 2),
                (bx + s / 4, self.lattice.row(by + 3 * s / 4)),
                (bx + 3 * s / 4, by + s / 4),
            ];
            for p in probes {
                let tri = if cross(tl, br, p) >= 0 {
                    &lower
                } else {
                    &upper
                };
                worst = worst.max(self.error_at(tri, p));
                if Self::exceeds(worst, limit) {
                    return -give_up;
                }
            }
        }
        for y in by..=bl.1 {
            let cos_lat = l.cos_lat(y);
            let py = f64::from(y);
            let edge = y == by || y == bl.1;
            let (x0, x1) = if edge {
                (bx + 1, bx + s - 1)
            } else {
                (bx, bx + s)
            };
            // (x, y) lies in the lower triangle, on or below the diagonal tl → br, for
            // x ≤ x_split.
            let x_split = bx + s * (y - by) / height;
            let mut gave_up = false;
            l.for_each_in_row(y, x0, x1, |x, dir, depth_m| {
                let tri = if x <= x_split { &lower } else { &upper };
                let pixel = DVec2::new(f64::from(x), py);
                worst = worst.max(tri.error(dir, depth_m, pixel, cos_lat, &self.tolerance));
                gave_up |= Self::exceeds(worst, limit);
            });
            if gave_up {
                return -give_up;
            }
        }
        round_up(worst.ratio())
    }

    /// The fan's triangles, prepared.
    pub fn fan_tris(&self, fan: &Fan) -> FanTris {
        let (wedge_area, half_area) = fan.shapes();
        FanTris {
            wedges: std::array::from_fn(|i| wedge_area[i].then(|| self.tri(fan.wedge(i)))),
            halves: std::array::from_fn(|i| {
                let halves = fan.halves(i);
                [0, 1].map(|k| half_area[i][k].then(|| self.tri(halves[k])))
            }),
            wedge_area,
            half_area,
        }
    }

    /// The error of the block's fan per side and split state (`[side · 2 + split]`), measured
    /// only for the states in `needed` (the rest NaN; each pixel is measured once), `−give_up`
    /// where it exceeds `give_up`.
    fn fan_errors(&self, bx: u32, by: u32, s: u32, needed: [bool; 8], give_up: f32) -> [f32; 8] {
        let l = self.lattice;
        let fan = self.fan_of(bx, by, s);
        let tris = self.fan_tris(&fan);
        let mut worst = [Error::default(); 8];
        for y in by..=fan.corner[1].1 {
            let (cos_lat, py) = (l.cos_lat(y), f64::from(y));
            l.for_each_in_row(y, bx, bx + s, |x, dir, depth_m| {
                let p = (x, y);
                if fan.corner.contains(&p) || p == fan.centre {
                    return;
                }
                let i = fan.wedge_of(p, &tris.wedge_area);
                let pixel = DVec2::new(f64::from(x), py);
                let mut measure = |k: usize, tri: Option<&Tri>| {
                    if needed[k] {
                        let e = tri.map_or(Error::MISS, |t| {
                            t.error(dir, depth_m, pixel, cos_lat, &self.tolerance)
                        });
                        worst[k] = worst[k].max(e);
                    }
                };
                measure(2 * i, tris.wedges[i].as_ref());
                if needed[2 * i + 1] {
                    let half = fan.half_of(i, p, &tris.half_area[i]);
                    measure(2 * i + 1, tris.halves[i][half].as_ref());
                }
            });
        }
        std::array::from_fn(|k| {
            if !needed[k] {
                f32::NAN
            } else if Self::exceeds(worst[k], f64::from(give_up)) {
                -give_up
            } else {
                round_up(worst[k].ratio())
            }
        })
    }

    #[inline]
    fn level_at(&self, levels: &[u8], x: u32, y: u32) -> u8 {
        levels[(y * self.w + x) as usize]
    }

    fn wrap(&self, x: i64) -> u32 {
        x.rem_euclid(i64::from(self.w)) as u32
    }

    /// Which sides of a leaf have a finer neighbour, in [`Fan`] side order.
    pub fn split_sides(&self, levels: &[u8], leaf: Leaf) -> [bool; 4] {
        if leaf.level == 0 {
            return [false; 4];
        }
        let (bx, by, s, l) = (leaf.x, leaf.y, leaf.size(), leaf.level);
        let half = s / 2;
        let finer = |x: u32, y: u32| self.level_at(levels, x, y) < l;
        let left = self.wrap(i64::from(bx) - 1);
        let right = self.wrap(i64::from(bx + s));
        [
            finer(left, by) || finer(left, by + half),
            by + s < self.h && (finer(bx, by + s) || finer(bx + half, by + s)),
            finer(right, by) || finer(right, by + half),
            by > 0 && (finer(bx, by - 1) || finer(bx + half, by - 1)),
        ]
    }

    /// How the leaf's triangles cover its pixels (leaves of size 2 and more).
    pub fn layout(&self, leaf: Leaf, split: [bool; 4]) -> Layout {
        let s = leaf.size();
        if split.iter().any(|&b| b) {
            Layout::Fan {
                fan: self.fan_of(leaf.x, leaf.y, s),
                split,
            }
        } else {
            let (tl, tr, bl, br) = self.corners(leaf.x, leaf.y, s);
            Layout::Split { tl, tr, bl, br }
        }
    }

    /// The triangles of a leaf.
    pub fn triangles(&self, leaf: Leaf, split: [bool; 4]) -> LatticeTris {
        let mut out = LatticeTris::new();
        if leaf.level == 0 {
            let (x, y) = (leaf.x, leaf.y);
            let c = self.unit_cell(x, y);
            let (tl, tr) = ((x, y), (x + 1, y));
            let yb = self.lattice.row(y + 1);
            let (bl, br) = ((x, yb), (x + 1, yb));
            let (a, b) = if c & CELL_ANTI != 0 {
                ([tl, bl, tr], [tr, bl, br])
            } else {
                ([tl, bl, br], [tl, br, tr])
            };
            if c & CELL_TRI_A != 0 {
                out.push(a);
            }
            if c & CELL_TRI_B != 0 {
                out.push(b);
            }
            return out;
        }
        match self.layout(leaf, split) {
            Layout::Split { tl, tr, bl, br } => {
                out.push([tl, bl, br]);
                out.push([tl, br, tr]);
            }
            Layout::Fan { fan, split } => {
                for (i, &halved) in split.iter().enumerate() {
                    if halved {
                        let [first, second] = fan.halves(i);
                        out.push(first);
                        out.push(second);
                    } else {
                        out.push(fan.wedge(i));
                    }
                }
            }
        }
        out
    }

    /// Triangles of a unit cell dropped as discontinuities.
    pub fn dropped_in_cell(&self, x: u32, y: u32) -> usize {
        let c = self.unit_cell(x, y);
        usize::from(c & CELL_DROP_A != 0) + usize::from(c & CELL_DROP_B != 0)
    }

    /// The triangulation of unit cell `(x, y)`: which diagonal, which of its two triangles are
    /// drawn and which were dropped as tears. Of the two diagonals the one keeping more triangles
    /// wins, then the shorter (it follows a crease rather than cutting across it).
    fn unit_cell(&self, x: u32, y: u32) -> u8 {
        let l = self.lattice;
        if y + 1 >= self.h {
            return 0; // zero height: nothing to draw
        }
        let at = |x: u32, y: u32| self.vertex[(y * self.w + l.column(x)) as usize];
        let (tl, tr, bl, br) = (at(x, y), at(x + 1, y), at(x, y + 1), at(x + 1, y + 1));
        let [ktl, ktr, kbl, kbr] = [tl, tr, bl, br].map(|v| v & V_KNOWN != 0);
        let top = tl & V_RIGHT != 0;
        let bottom = bl & V_RIGHT != 0;
        let left = tl & V_DOWN != 0;
        let right = tr & V_DOWN != 0;
        let diagonal = l.chords(y)[2];
        let main = ktl && kbr && l.edge_with_chord((x, y), (x + 1, y + 1), diagonal);
        let anti = ktr && kbl && l.edge_with_chord((x + 1, y), (x, y + 1), diagonal);
        // (drawn, corners known) for triangles A and B of each split.
        let main_tris = [
            (
                ktl && kbl && kbr && left && bottom && main,
                ktl && kbl && kbr,
            ),
            (ktl && kbr && ktr && main && right && top, ktl && kbr && ktr),
        ];
        let anti_tris = [
            (ktl && kbl && ktr && left && anti && top, ktl && kbl && ktr),
            (
                ktr && kbl && kbr && anti && bottom && right,
                ktr && kbl && kbr,
            ),
        ];
        let score = |t: &[(bool, bool); 2]| usize::from(t[0].0) + usize::from(t[1].0);
        let use_anti = match score(&anti_tris).cmp(&score(&main_tris)) {
            std::cmp::Ordering::Greater => true,
            std::cmp::Ordering::Less => false,
            std::cmp::Ordering::Equal => {
                ktl && ktr
                    && kbl
                    && kbr
                    && l.point(x + 1, y).distance_squared(l.point(x, y + 1))
                        < l.point(x, y).distance_squared(l.point(x + 1, y + 1))
            }
        };
        let (chosen, mut bits) = if use_anti {
            (anti_tris, CELL_ANTI)
        } else {
            (main_tris, 0)
        };
        for (k, (drawn, known)) in chosen.into_iter().enumerate() {
            if drawn {
                bits |= [CELL_TRI_A, CELL_TRI_B][k];
            } else if known {
                bits |= [CELL_DROP_A, CELL_DROP_B][k];
            }
        }
        bits
    }

    /// Whether the edge between lattice vertices `(x, y)` and `(x + 1, y)` lies on a surface.
    pub fn right_edge_ok(&self, x: u32, y: u32) -> bool {
        self.vertex[(y * self.w + self.lattice.column(x)) as usize] & V_RIGHT != 0
    }

    /// Whether the edge between lattice vertices `(x, y)` and `(x, y + 1)` lies on a surface.
    pub fn down_edge_ok(&self, x: u32, y: u32) -> bool {
        self.vertex[(y * self.w + self.lattice.column(x)) as usize] & V_DOWN != 0
    }

    /// The leaves of `levels`, roots in row-major order, children depth first.
    fn leaves(&self, levels: &[u8]) -> Vec<Leaf> {
        let r = 1u32 << self.root_level;
        let bands: Vec<Vec<Leaf>> = (0..self.h / r)
            .into_par_iter()
            .map(|j| {
                let mut out = Vec::new();
                for i in 0..self.w / r {
                    self.collect(levels, i * r, j * r, self.root_level, &mut out);
                }
                out
            })
            .collect();
        bands.concat()
    }

    fn collect(&self, levels: &[u8], x: u32, y: u32, level: u8, out: &mut Vec<Leaf>) {
        if self.level_at(levels, x, y) >= level {
            out.push(Leaf { x, y, level });
            return;
        }
        let half = 1u32 << (level - 1);
        for (dx, dy) in [(0, 0), (half, 0), (0, half), (half, half)] {
            self.collect(levels, x + dx, y + dy, level - 1, out);
        }
    }

    /// Marks the block of size `2^level` at `(x, y)` as leaves of level `value` (`level` to
    /// make it one leaf, less to split it).
    fn fill(&self, levels: &mut [u8], x: u32, y: u32, level: u8, value: u8) {
        let s = 1u32 << level;
        for row in y..y + s {
            let start = (row * self.w + x) as usize;
            levels[start..start + s as usize].fill(value);
        }
    }

    /// Top-down choice of leaves at tolerance factor `t`, measuring blocks it meets for the
    /// first time. Root rows run in parallel, each with its own share of the error tables.
    fn select(&mut self, t: f32) -> Vec<u8> {
        let r = 1u32 << self.root_level;
        let bands = (self.h / r) as usize;
        let mut levels = vec![0u8; (self.w * self.h) as usize];
        let mut err2 = std::mem::take(&mut self.err2);
        let mut shares: Vec<Vec<&mut [f32]>> = (0..bands).map(|_| Vec::new()).collect();
        for errors in err2.iter_mut() {
            if errors.is_empty() {
                shares.iter_mut().for_each(|share| share.push(&mut []));
                continue;
            }
            let per_band = errors.len() / bands;
            for (share, chunk) in shares.iter_mut().zip(errors.chunks_mut(per_band)) {
                share.push(chunk);
            }
        }
        let tree = &*self;
        levels
            .par_chunks_mut((self.w * r) as usize)
            .zip(shares.par_iter_mut())
            .enumerate()
            .for_each(|(j, (band, share))| {
                for i in 0..tree.w / r {
                    tree.select_block(t, band, share, i * r, 0, j as u32 * r, tree.root_level);
                }
            });
        drop(shares);
        self.err2 = err2;
        levels
    }

    /// `band` and `share` hold the rows from `y0`; `(x, y)` is band-relative.
    #[allow(
        clippy::too_many_arguments,
        reason = "the block search's full state; a struct would only rename it"
    )]
    fn select_block(
        &self,
        t: f32,
        band: &mut [u8],
        share: &mut [&mut [f32]],
        x: u32,
        y: u32,
        y0: u32,
        level: u8,
    ) {
        let s = 1u32 << level;
        let fits = level == 0 || {
            let e = &mut share[level as usize][(y / s * (self.w / s) + x / s) as usize];
            fits(*e, t).unwrap_or_else(|| {
                *e = self.two_triangle_error(x, y0 + y, s, t);
                fits(*e, t) == Some(true)
            })
        };
        if fits {
            self.fill(band, x, y, level, level);
            return;
        }
        let half = s / 2;
        for (dx, dy) in [(0, 0), (half, 0), (0, half), (half, half)] {
            self.select_block(t, band, share, x + dx, y + dy, y0, level - 1);
        }
    }

    fn block_index(&self, leaf: Leaf) -> usize {
        let s = leaf.size();
        (leaf.y / s * (self.w / s) + leaf.x / s) as usize
    }

    /// Measures what the leaves' triangulations need and selection has not measured: blocks
    /// that balancing split off, fans.
    fn measure_leaves(&mut self, leaves: &[Leaf], splits: &[[bool; 4]], t: f32) {
        let mut blocks = Vec::new();
        let mut fans = Vec::new();
        for (&leaf, split) in leaves.iter().zip(splits) {
            if leaf.level == 0 {
                continue;
            }
            if split.iter().any(|&b| b) {
                let known = self.fan.get(&(leaf.level, leaf.x, leaf.y));
                let needed: [bool; 8] = std::array::from_fn(|k| {
                    k % 2 == usize::from(split[k / 2])
                        && known.is_none_or(|e| fits(e[k], t).is_none())
                });
                if needed.iter().any(|&n| n) {
                    fans.push((leaf, needed));
                }
            } else if fits(self.err2[leaf.level as usize][self.block_index(leaf)], t).is_none() {
                blocks.push(leaf);
            }
        }
        let measured: Vec<f32> = blocks
            .par_iter()
            .map(|leaf| self.two_triangle_error(leaf.x, leaf.y, leaf.size(), t))
            .collect();
        for (leaf, e) in blocks.iter().zip(measured) {
            let i = self.block_index(*leaf);
            self.err2[leaf.level as usize][i] = e;
        }
        let measured: Vec<[f32; 8]> = fans
            .par_iter()
            .map(|(leaf, needed)| self.fan_errors(leaf.x, leaf.y, leaf.size(), *needed, t))
            .collect();
        for ((leaf, _), errors) in fans.iter().zip(measured) {
            let entry = self
                .fan
                .entry((leaf.level, leaf.x, leaf.y))
                .or_insert([f32::NAN; 8]);
            for (slot, e) in entry.iter_mut().zip(errors) {
                if !e.is_nan() {
                    *slot = e;
                }
            }
        }
    }

    /// 2:1 balance across sides (and the seam), splitting coarse leaves, finest first.
    fn balance(&self, levels: &mut [u8]) {
        let top = self.root_level as usize;
        let mut buckets: Vec<Vec<(u32, u32)>> = vec![Vec::new(); top + 1];
        for leaf in self.leaves(levels) {
            buckets[leaf.level as usize].push((leaf.x, leaf.y));
        }
        for l in 0..top.saturating_sub(1) {
            let mut k = 0;
            while k < buckets[l].len() {
                let (x, y) = buckets[l][k];
                k += 1;
                if usize::from(self.level_at(levels, x, y)) != l {
                    continue; // split since it was listed
                }
                let s = 1u32 << l;
                let sides = [
                    Some((self.wrap(i64::from(x) - 1), y)),
                    Some((self.wrap(i64::from(x + s)), y)),
                    (y > 0).then(|| (x, y - 1)),
                    (y + s < self.h).then_some((x, y + s)),
                ];
                for (nx, ny) in sides.into_iter().flatten() {
                    loop {
                        let ln = self.level_at(levels, nx, ny);
                        if usize::from(ln) < l + 2 {
                            break;
                        }
                        let big = 1u32 << ln;
                        let (ox, oy) = (nx & !(big - 1), ny & !(big - 1));
                        self.fill(levels, ox, oy, ln, ln - 1);
                        let half = big / 2;
                        for (dx, dy) in [(0, 0), (half, 0), (0, half), (half, half)] {
                            buckets[usize::from(ln - 1)].push((ox + dx, oy + dy));
                        }
                    }
                }
            }
        }
    }

    /// Whether a leaf as it will be triangulated fits `t` (`None` until measured up to `t`).
    fn leaf_fits(&self, leaf: Leaf, split: [bool; 4], t: f32) -> Option<bool> {
        if leaf.level == 0 {
            return Some(true);
        }
        if split.iter().any(|&b| b) {
            let errors = self.fan.get(&(leaf.level, leaf.x, leaf.y))?;
            fan_fits(errors, &split, t)
        } else {
            fits(self.err2[leaf.level as usize][self.block_index(leaf)], t)
        }
    }

    /// The error factor of a leaf of a configuration [`Self::configure`] returned: at most the
    /// `t` it was configured for.
    pub fn leaf_error(&self, leaf: Leaf, split: [bool; 4]) -> f32 {
        if leaf.level == 0 {
            return 0.0;
        }
        if split.iter().any(|&b| b) {
            let errors = self
                .fan
                .get(&(leaf.level, leaf.x, leaf.y))
                .copied()
                .unwrap_or([NOT_MERGEABLE; 8]);
            (0..4)
                .map(|i| errors[2 * i + usize::from(split[i])])
                .fold(0.0, f32::max)
        } else {
            self.err2[leaf.level as usize][self.block_index(leaf)]
        }
    }

    /// The leaves at tolerance factor `t`: selected, balanced, and refined until every leaf's
    /// triangulation is within `t`.
    pub fn configure(&mut self, t: f32) -> Config {
        let mut levels = self.select(t);
        loop {
            self.balance(&mut levels);
            let leaves = self.leaves(&levels);
            let splits: Vec<[bool; 4]> = leaves
                .par_iter()
                .map(|&leaf| self.split_sides(&levels, leaf))
                .collect();
            self.measure_leaves(&leaves, &splits, t);
            let mut refined = false;
            for (leaf, split) in leaves.iter().zip(&splits) {
                if self.leaf_fits(*leaf, *split, t) != Some(true) {
                    self.fill(&mut levels, leaf.x, leaf.y, leaf.level, leaf.level - 1);
                    refined = true;
                }
            }
            if !refined {
                return Config { leaves, splits };
            }
        }
    }
}

/// Known depth and surface edges per pixel.
fn vertex_flags(l: &Lattice) -> Vec<u8> {
    let (w, h) = (l.width, l.height);
    let mut flags = vec![0u8; (w * h) as usize];
    let points_of = |y: u32, out: &mut Vec<DVec3>| {
        out.clear();
        l.for_each_in_row(y, 0, w - 1, |_, dir, depth_m| out.push(dir * depth_m));
    };
    flags.par_chunks_mut(w as usize).enumerate().for_each_init(
        || (Vec::new(), Vec::new()),
        |(points, points_below), (y, row)| {
            let y = y as u32;
            let down = l.row(y + 1);
            points_of(y, points);
            points_of(down, points_below);
            let (depth, depth_below) = (l.depth_row(y), l.depth_row(down));
            let [right_chord, down_chord, _] = l.chords(y);
            let surface = |p: DVec3, d: f32, q: DVec3, e: f32, chord: f64| {
                let reach = MAX_EDGE_STRETCH * f64::from(d.min(e)) * chord;
                depth_is_known(e) && p.distance_squared(q) <= reach * reach
            };
            for (x, f) in row.iter_mut().enumerate() {
                let (p, d) = (points[x], depth[x]);
                if !depth_is_known(d) {
                    continue;
                }
                *f |= V_KNOWN;
                let right = if x + 1 == w as usize { 0 } else { x + 1 };
                if surface(p, d, points[right], depth[right], right_chord) {
                    *f |= V_RIGHT;
                }
                if surface(p, d, points_below[x], depth_below[x], down_chord) {
                    *f |= V_DOWN;
                }
            }
        },
    );
    flags
}

/// Per cell, whether it may be part of a merged block: all four corners known, all four sides on
/// a surface (the last row of cells, of zero height: its top edge).
fn cell_mergeable(l: &Lattice, vertex: &[u8]) -> Vec<bool> {
    let (w, h) = (l.width, l.height);
    let at = |x: u32, y: u32| vertex[(y * w + l.column(x)) as usize];
    let mut flags = vec![false; (w * h) as usize];
    flags
        .par_chunks_mut(w as usize)
        .enumerate()
        .for_each(|(y, row)| {
            let y = y as u32;
            for (x, f) in row.iter_mut().enumerate() {
                let x = x as u32;
                let (tl, tr) = (at(x, y), at(x + 1, y));
                let top = tl & tr & V_KNOWN != 0 && tl & V_RIGHT != 0;
                *f = if y + 1 >= h {
                    top
                } else {
                    let (bl, br) = (at(x, y + 1), at(x + 1, y + 1));
                    top && bl & br & V_KNOWN != 0
                        && bl & V_RIGHT != 0
                        && tl & V_DOWN != 0
                        && tr & V_DOWN != 0
                };
            }
        });
    flags
}
