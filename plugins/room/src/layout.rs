//! The metric layout of the room: floor and ceiling heights, the walls as a closed polygon in the
//! horizontal plane, and the doors and windows in them.
//!
//! Polygon convention: `walls` holds the corners `(x, z)` in metres in the world frame, in order,
//! with positive signed area `½ Σ (x_i z_{i+1} − x_{i+1} z_i)`. Wall `i` runs from corner `i` to
//! corner `i + 1` (wrapping); its inward normal (pointing into the room) is `(−Δz, Δx)` normalised.

use glam::{DVec2, Vec2};
use serde::{Deserialize, Serialize};

/// Door or window.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum OpeningKind {
    Door,
    Window,
}

/// An opening in wall `wall`: from `along_m[0]` to `along_m[1]` metres along the wall (measured
/// from its first corner), from `bottom_y` to `top_y` in height (world frame).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Opening {
    pub kind: OpeningKind,
    pub wall: usize,
    pub along_m: [f32; 2],
    pub bottom_y: f32,
    pub top_y: f32,
}

/// The room's layout in metres, world frame (+Y up, the panorama's centre at the origin).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Layout {
    pub floor_y: f32,
    pub ceiling_y: f32,
    /// Corners `(x, z)` in order, positive signed area (see the module docs).
    pub walls: Vec<Vec2>,
    pub openings: Vec<Opening>,
    /// Whether every wall is parallel to one of two perpendicular directions.
    pub manhattan: bool,
    /// Walls the camera cannot see whose position is a guess (the smallest room that explains
    /// the view), by index.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub guessed_walls: Vec<usize>,
}

impl Layout {
    /// Wall `i` as its two corners.
    pub fn wall(&self, i: usize) -> (Vec2, Vec2) {
        let n = self.walls.len();
        (self.walls[i % n], self.walls[(i + 1) % n])
    }

    /// The unit normal of wall `i` pointing into the room (zero for a degenerate wall).
    pub fn wall_inward_normal(&self, i: usize) -> Vec2 {
        let (a, b) = self.wall(i);
        let d = b - a;
        Vec2::new(-d.y, d.x).normalize_or_zero()
    }

    /// A rectangular room from `min` to `max` in (x, z), its corners in the positive order,
    /// with no openings.
    pub fn rect(min: Vec2, max: Vec2, floor_y: f32, ceiling_y: f32) -> Layout {
        Layout {
            floor_y,
            ceiling_y,
            walls: vec![min, Vec2::new(max.x, min.y), max, Vec2::new(min.x, max.y)],
            openings: Vec::new(),
            manhattan: true,
            guessed_walls: Vec::new(),
        }
    }

    /// Signed area `½ Σ (x_i z_{i+1} − x_{i+1} z_i)` of a corner list, m².
    pub fn signed_area(corners: &[Vec2]) -> f32 {
        let n = corners.len();
        (0..n)
            .map(|i| corners[i].perp_dot(corners[(i + 1) % n]))
            .sum::<f32>()
            * 0.5
    }
}

pub use crate::error::LayoutProblem;

/// The least a layout's floor and ceiling lie from the camera, a wall from the camera and a
/// wall's length, metres: below a centimetre a plane is a guess that went wrong, and the planar
/// room's projection from the camera would smear the photo along it.
pub const MIN_LAYOUT_GAP_M: f32 = 0.01;

impl Layout {
    /// Whether the layout can be a room's planes: finite, the floor below and the ceiling above
    /// the camera, at least three walls none shorter than [`MIN_LAYOUT_GAP_M`], an outline that
    /// does not cross or touch itself with a positive area, and the camera inside it.
    pub fn check(&self) -> Result<(), LayoutProblem> {
        let n = self.walls.len();
        if n < 3 {
            return Err(LayoutProblem::TooFewCorners { found: n });
        }
        let finite = |what: String, value: f32| {
            if value.is_finite() {
                Ok(())
            } else {
                Err(LayoutProblem::NotFinite { what, value })
            }
        };
        finite("floor_y".into(), self.floor_y)?;
        finite("ceiling_y".into(), self.ceiling_y)?;
        for (i, c) in self.walls.iter().enumerate() {
            finite(format!("corner {i} x"), c.x)?;
            finite(format!("corner {i} z"), c.y)?;
        }
        let min = MIN_LAYOUT_GAP_M;
        if self.floor_y > -min || self.ceiling_y < min {
            return Err(LayoutProblem::Heights {
                floor_y: self.floor_y,
                ceiling_y: self.ceiling_y,
                min,
            });
        }
        for i in 0..n {
            let (a, b) = self.wall(i);
            if a.distance(b) < min {
                return Err(LayoutProblem::ShortWall {
                    wall: i,
                    length_m: a.distance(b),
                    min,
                });
            }
        }
        for i in 0..n {
            for j in i + 1..n {
                let (a, b) = self.wall(i);
                let (c, d) = self.wall(j);
                let neighbours = j == i + 1 || (i == 0 && j == n - 1);
                let bad = if neighbours {
                    // Neighbours share a corner: they must not fold back onto each other.
                    let (shared, p, q) = if j == i + 1 { (b, a, d) } else { (a, b, c) };
                    let (u, v) = (p - shared, q - shared);
                    u.perp_dot(v).abs() <= 1e-6 * u.length() * v.length() && u.dot(v) > 0.0
                } else {
                    segments_touch(a, b, c, d)
                };
                if bad {
                    return Err(LayoutProblem::SelfCrossing { a: i, b: j });
                }
            }
        }
        let area = Layout::signed_area(&self.walls);
        if area.is_nan() || area <= 0.0 {
            return Err(LayoutProblem::NotPositive { area_m2: area });
        }
        let near_wall = (0..n).any(|i| {
            let (a, b) = self.wall(i);
            distance_to_segment(Vec2::ZERO, a, b) < min
        });
        if near_wall || !polygon_contains(&self.walls, Vec2::ZERO) {
            return Err(LayoutProblem::CameraOutside { min });
        }
        Ok(())
    }
}

/// Whether segments `ab` and `cd` share a point (crossing, touching or overlapping).
pub fn segments_touch(a: Vec2, b: Vec2, c: Vec2, d: Vec2) -> bool {
    let side = |p: Vec2, q: Vec2, r: Vec2| (q - p).perp_dot(r - p);
    let (d1, d2) = (side(c, d, a), side(c, d, b));
    let (d3, d4) = (side(a, b, c), side(a, b, d));
    if d1 * d2 < 0.0 && d3 * d4 < 0.0 {
        return true;
    }
    // An end on the other segment (collinear overlap included).
    let on = |p: Vec2, q: Vec2, r: Vec2, s: f32| {
        s == 0.0
            && r.x >= p.x.min(q.x)
            && r.x <= p.x.max(q.x)
            && r.y >= p.y.min(q.y)
            && r.y <= p.y.max(q.y)
    };
    on(c, d, a, d1) || on(c, d, b, d2) || on(a, b, c, d3) || on(a, b, d, d4)
}

/// Whether `p` lies inside the polygon `corners` (even-odd rule).
pub fn polygon_contains(corners: &[Vec2], p: Vec2) -> bool {
    let n = corners.len();
    let mut inside = false;
    for i in 0..n {
        let (a, b) = (corners[i], corners[(i + 1) % n]);
        if (a.y > p.y) != (b.y > p.y) && p.x < a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x) {
            inside = !inside;
        }
    }
    inside
}

fn distance_to_segment(p: Vec2, a: Vec2, b: Vec2) -> f32 {
    let e = b - a;
    let t = ((p - a).dot(e) / e.length_squared()).clamp(0.0, 1.0);
    p.distance(a + e * t)
}

/// How to fit the layout.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LayoutOptions {
    /// The camera's height above the floor in metres, when depth's scale is doubtful: the fitted
    /// layout (and the caller's mesh, by [`LayoutFit::scale`]) is rescaled so the floor lies this
    /// far below the centre. `None` keeps depth's own scale.
    pub camera_height_m: Option<f64>,
}

/// A fitted layout and what the fit found on the way.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LayoutFit {
    pub layout: Layout,
    /// The factor depth was multiplied by (1 unless a camera height was given).
    pub scale: f64,
    /// Angle between the fitted floor plane's normal and +Y, degrees (0 for an upright panorama).
    pub floor_tilt_deg: f64,
    pub ceiling_tilt_deg: f64,
    /// Walls the camera cannot see (behind a corner), completed by the Manhattan assumption.
    pub hidden_walls: usize,
    /// Share of the seen wall length within [`MANHATTAN_TOLERANCE_DEG`] of the two dominant
    /// directions.
    pub manhattan_share: f64,
    /// What the user should know about the floor and the ceiling: a tilt.
    pub warnings: Vec<String>,
    /// … and about the walls fitted: a non-Manhattan fallback, noisy depth, guessed walls (moot
    /// once the layout is replaced).
    pub wall_warnings: Vec<String>,
}

/// A room with more walls than this is not one a designer drew: a fit that gives more is noise
/// (issue 6: the runs of real photos' depth gave 24–45).
pub const MAX_PLAUSIBLE_WALLS: usize = 12;

mod fit;
pub mod path;
#[cfg(test)]
mod tests;

pub use fit::{MANHATTAN_TOLERANCE_DEG, fit_layout};

/// The labels a layout is fitted to: `semantic`, unknown wherever `mask` (what goes, 255; any
/// size of the panorama's aspect) marks the pixel. What goes is furniture, not the room: a
/// wardrobe against a wall, labelled wall or door, would otherwise be fitted as a wall of its
/// own, and the emptied room would keep a pillar where it stood.
pub fn labels_without<'a>(
    semantic: &'a pano::Plane<u8>,
    mask: Option<&pano::Plane<u8>>,
) -> std::borrow::Cow<'a, pano::Plane<u8>> {
    let Some(mask) = mask else {
        return std::borrow::Cow::Borrowed(semantic);
    };
    let size = semantic.size();
    std::borrow::Cow::Owned(pano::Plane::from_fn(size.0, size.1, |x, y| {
        if mask.get_scaled(x, y, size) >= 128 {
            pano::nyu40::UNKNOWN
        } else {
            semantic.get(x, y)
        }
    }))
}

/// The outline of a room given as a grid of cells (`xs` and `zs` the grid lines, `inside` the
/// cells row-major over `(i, j)`: `inside[j·(xs.len()−1) + i]`), as corners with positive signed
/// area and no collinear corners: the form `vispi synth` writes its floor plans in, so layouts can
/// be checked against the truth. `None` when the cells do not form one simple outline.
pub fn polygon_from_grid(xs: &[f32], zs: &[f32], inside: &[bool]) -> Option<Vec<Vec2>> {
    use std::collections::HashMap;
    let (cols, rows) = (xs.len().checked_sub(1)?, zs.len().checked_sub(1)?);
    if inside.len() != cols * rows {
        return None;
    }
    let cell = |i: isize, j: isize| {
        i >= 0
            && j >= 0
            && (i as usize) < cols
            && (j as usize) < rows
            && inside[j as usize * cols + i as usize]
    };
    // Boundary edges between grid vertices, each cell's counter-clockwise in (x, z).
    let mut next: HashMap<(isize, isize), (isize, isize)> = HashMap::new();
    for j in 0..rows as isize {
        for i in 0..cols as isize {
            if !cell(i, j) {
                continue;
            }
            let sides = [
                ((i, j), (i + 1, j), (i, j - 1)),
                ((i + 1, j), (i + 1, j + 1), (i + 1, j)),
                ((i + 1, j + 1), (i, j + 1), (i, j + 1)),
                ((i, j + 1), (i, j), (i - 1, j)),
            ];
            for (from, to, neighbour) in sides {
                if !cell(neighbour.0, neighbour.1) && next.insert(from, to).is_some() {
                    return None;
                }
            }
        }
    }
    let start = *next.keys().min()?;
    let mut vertices = vec![start];
    let mut at = start;
    loop {
        at = *next.get(&at)?;
        if at == start {
            break;
        }
        vertices.push(at);
        if vertices.len() > next.len() {
            return None;
        }
    }
    if vertices.len() != next.len() {
        return None;
    }
    let n = vertices.len();
    let corners: Vec<Vec2> = (0..n)
        .filter(|&k| {
            let (p, c, q) = (
                vertices[(k + n - 1) % n],
                vertices[k],
                vertices[(k + 1) % n],
            );
            (c.0 - p.0) * (q.1 - c.1) != (c.1 - p.1) * (q.0 - c.0)
        })
        .map(|k| Vec2::new(xs[vertices[k].0 as usize], zs[vertices[k].1 as usize]))
        .collect();
    Some(corners)
}

/// How far a fitted wall polygon is from a true one, over the walls the camera (at the origin)
/// can see.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct WallComparison {
    pub fitted_walls: usize,
    pub true_walls: usize,
    /// For each true wall the camera sees (at least [`SEEN_WALL_M`] of it), the distance between
    /// its line and the nearest line of a fitted wall parallel to it (within 5°) that overlaps
    /// it, metres (infinity when none does); `None` for a true wall the camera cannot see.
    pub wall_offsets_m: Vec<Option<f32>>,
}

/// A true wall counts as seen when this much of its length is in view of the camera, metres.
pub const SEEN_WALL_M: f32 = 0.1;

impl WallComparison {
    pub fn new(fitted: &Layout, truth: &[Vec2]) -> Self {
        let walls = |c: &[Vec2]| -> Vec<(Vec2, Vec2)> {
            (0..c.len()).map(|i| (c[i], c[(i + 1) % c.len()])).collect()
        };
        let fitted_walls = walls(&fitted.walls);
        let true_walls = walls(truth);
        let wall_offsets_m = true_walls
            .iter()
            .enumerate()
            .map(|(k, &(a, b))| {
                let dir = (b - a).try_normalize()?;
                let len = a.distance(b);
                const SAMPLES: usize = 200;
                let visible = (0..SAMPLES)
                    .filter(|&s| {
                        let p = a.lerp(b, (s as f32 + 0.5) / SAMPLES as f32);
                        true_walls.iter().enumerate().all(|(j, &(c, d))| {
                            j == k
                                || !segments_cross_strictly(
                                    DVec2::ZERO,
                                    p.as_dvec2(),
                                    c.as_dvec2(),
                                    d.as_dvec2(),
                                )
                        })
                    })
                    .count();
                if (visible as f32 / SAMPLES as f32) * len < SEEN_WALL_M {
                    return None;
                }
                let mut best = f32::INFINITY;
                for &(c, d) in &fitted_walls {
                    let Some(other) = (d - c).try_normalize() else {
                        continue;
                    };
                    let (t0, t1) = (dir.dot(c - a), dir.dot(d - a));
                    let overlap = t0.max(t1).min(len) - t0.min(t1).max(0.0);
                    if dir.dot(other).abs() < 5f32.to_radians().cos() || overlap <= 0.0 {
                        continue;
                    }
                    best = best.min(dir.perp_dot(c - a).abs().max(dir.perp_dot(d - a).abs()));
                }
                Some(best)
            })
            .collect();
        WallComparison {
            fitted_walls: fitted.walls.len(),
            true_walls: truth.len(),
            wall_offsets_m,
        }
    }

    /// The largest offset of a seen wall, metres.
    pub fn worst_m(&self) -> f32 {
        self.wall_offsets_m
            .iter()
            .flatten()
            .copied()
            .fold(0.0, f32::max)
    }

    /// True walls the camera cannot see.
    pub fn unseen(&self) -> usize {
        self.wall_offsets_m.iter().filter(|o| o.is_none()).count()
    }
}

/// Whether segments `ab` and `cd` cross at a point inside both (touching does not count): the
/// rule of a layout's validity and of the fit's simple-polygon check. (Collision asks whether
/// segments meet at all, touching included: `collide::footprint`'s `segments_meet`.)
pub(crate) fn segments_cross_strictly(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> bool {
    let side = |p: DVec2, q: DVec2, r: DVec2| (q - p).perp_dot(r - p);
    let (d1, d2) = (side(c, d, a), side(c, d, b));
    let (d3, d4) = (side(a, b, c), side(a, b, d));
    d1 * d2 < 0.0 && d3 * d4 < 0.0
}
