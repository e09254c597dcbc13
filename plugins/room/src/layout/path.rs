//! The closed path of walls around the camera, chosen by a dynamic programme over longitude: the
//! part of a Manhattan layout that does not depend on where the evidence comes from (the photo's
//! lines in the `manhattan` crate, the depth's wall points in [`super::fit_layout`]).
//!
//! In a frame whose axes the walls follow, a wall is `z = c` or `x = c`. Each longitude bin looks
//! at one candidate wall, and from one bin to the next the path may keep its wall; turn to a
//! perpendicular wall, only at the longitude where the two meet (a corner); or step to a parallel
//! wall where a nearer one hides a farther one (an occlusion: the wall joining them is out of
//! sight and is completed perpendicular to both). The path maximises the evidence of the walls
//! it looks at minus the costs of its corners and occlusions; its polygon is the layout's.
//!
//! Longitude `φ` is the panorama's: the horizontal ray of longitude `φ` is `(sin φ, −cos φ)` in
//! `(x, z)`.

use std::f64::consts::{PI, TAU};

use glam::DVec2;

/// Longitude bins of the path (1°).
pub const BINS: usize = 360;

/// Which way a wall runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Axis {
    /// Along X: the wall is `z = c`.
    X,
    /// Along Z: the wall is `x = c`.
    Z,
}

/// A candidate wall, in whatever length unit its evidence uses.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxisWall {
    pub axis: Axis,
    pub c: f64,
}

impl AxisWall {
    /// Distance along the horizontal ray of longitude `lon` to the wall, when ahead (and nearer
    /// than 100 units).
    pub fn hit(&self, lon: f64) -> Option<f64> {
        let (s, cosine) = lon.sin_cos();
        let t = match self.axis {
            Axis::X => self.c / -cosine,
            Axis::Z => self.c / s,
        };
        (t > 0.0 && t < 100.0).then_some(t)
    }

    /// Where the horizontal ray of longitude `lon` meets the wall, when ahead.
    pub fn point(&self, lon: f64) -> Option<DVec2> {
        self.hit(lon)
            .map(|t| DVec2::new(lon.sin() * t, -lon.cos() * t))
    }

    /// The point of the wall's line nearest to `p`.
    fn project(&self, p: DVec2) -> DVec2 {
        match self.axis {
            Axis::X => DVec2::new(p.x, self.c),
            Axis::Z => DVec2::new(self.c, p.y),
        }
    }
}

/// How the path reaches a bin from the bin before.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Step {
    Same,
    Corner,
    Occlusion,
}

/// The centre longitude of bin `j`, radians in (−π, π).
pub fn bin_lon(j: usize) -> f64 {
    (j as f64 + 0.5) / BINS as f64 * TAU - PI
}

/// The bin of longitude `lon` (any angle).
pub fn bin_of(lon: f64) -> usize {
    (((lon + PI) / TAU * BINS as f64).floor() as isize).rem_euclid(BINS as isize) as usize
}

/// The longitude of the horizontal direction `p` (in `(x, z)`).
pub fn lon_of(p: DVec2) -> f64 {
    p.x.atan2(-p.y)
}

/// `a − b` wrapped into (−π, π].
pub fn angle_diff(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(TAU);
    if d > PI { d - TAU } else { d }
}

/// The corner of two perpendicular walls.
pub fn corner(a: &AxisWall, b: &AxisWall) -> Option<DVec2> {
    match (a.axis, b.axis) {
        (Axis::X, Axis::Z) => Some(DVec2::new(b.c, a.c)),
        (Axis::Z, Axis::X) => Some(DVec2::new(a.c, b.c)),
        _ => None,
    }
}

/// The bin at which the corner of two perpendicular walls is seen, when it is ahead of both.
fn corner_bin(a: &AxisWall, b: &AxisWall) -> Option<usize> {
    let lon = lon_of(corner(a, b)?);
    (a.hit(lon).is_some() && b.hit(lon).is_some()).then(|| bin_of(lon))
}

/// Whether the wall joining parallel walls `a` (seen before the ray at `lon`) and `b` (seen
/// after it) can be out of sight, as an occlusion needs: it runs from the nearer wall's end `P`
/// on the ray to `Q` on the farther wall's plane, perpendicular to both, and is hidden only if
/// `Q` lies on the nearer wall's side of the ray (behind it). A recess in a wall facing the
/// camera (a window's reveal read as a farther wall) fails this: both its sides would be seen.
fn hidden_join(a: &AxisWall, b: &AxisWall, lon: f64, a_nearer: bool) -> bool {
    let (near, far) = if a_nearer { (a, b) } else { (b, a) };
    let Some(p) = near.point(lon) else {
        return false;
    };
    let side = angle_diff(lon_of(far.project(p)), lon);
    // Half a bin of slack for a join seen edge-on.
    let slack = PI / BINS as f64;
    if a_nearer {
        side <= slack
    } else {
        side >= -slack
    }
}

/// The best closed path over `walls`, scored by `evidence[wall][bin]` (≥ 0) less the cost of
/// each move, `cost(step, bin, distance)`: a corner's or an occlusion's at the bin it is taken
/// into, with the distance from the camera of the corner or of the occluding edge. Returns the
/// score and, per bin, the wall it sees and how it was reached from the bin before.
pub fn best_path(
    walls: &[AxisWall],
    evidence: &[Vec<f64>],
    cost: impl Fn(Step, usize, f64) -> f64,
) -> Option<(f64, Vec<(usize, Step)>)> {
    let n = walls.len();
    if n == 0 {
        return None;
    }
    let e = evidence;
    // The moves from bin j−1 into bin j, per j: (from, to, cost, kind). A corner is a move only
    // at its own bin (or the next); an occlusion may be anywhere both walls are seen.
    let mut moves: Vec<Vec<(usize, usize, f64, Step)>> = vec![Vec::new(); BINS];
    for (a, wa) in walls.iter().enumerate() {
        for (b, wb) in walls.iter().enumerate() {
            if a == b {
                continue;
            }
            if wa.axis == wb.axis {
                if wa.c.signum() != wb.c.signum() {
                    continue;
                }
                for (j, at) in moves.iter_mut().enumerate() {
                    // The nearer wall's end is the occluding corner.
                    let lon = bin_lon(j) - PI / BINS as f64;
                    if let (Some(ta), Some(tb)) = (wa.hit(lon), wb.hit(lon))
                        && hidden_join(wa, wb, lon, ta <= tb)
                    {
                        at.push((a, b, cost(Step::Occlusion, j, ta.min(tb)), Step::Occlusion));
                    }
                }
            } else if let (Some(j), Some(p)) = (corner_bin(wa, wb), corner(wa, wb)) {
                let c = cost(Step::Corner, j, p.length());
                moves[j].push((a, b, c, Step::Corner));
                moves[(j + 1) % BINS].push((a, b, c, Step::Corner));
            }
        }
    }
    let visible: Vec<Vec<bool>> = walls
        .iter()
        .map(|w| (0..BINS).map(|j| w.hit(bin_lon(j)).is_some()).collect())
        .collect();
    // Start where the evidence is strongest, with each wall seen there.
    let start = (0..BINS)
        .max_by(|&i, &j| {
            let a: f64 = e.iter().map(|w| w[i]).fold(0.0, f64::max);
            let b: f64 = e.iter().map(|w| w[j]).fold(0.0, f64::max);
            a.total_cmp(&b)
        })
        .unwrap_or(0);
    let mut best: Option<(f64, Vec<(usize, Step)>)> = None;
    // The three best-backed walls there are enough to start from: the true one is among them.
    let mut firsts: Vec<usize> = (0..n)
        .filter(|&w| visible[w][start] && e[w][start] > 0.0)
        .collect();
    firsts.sort_by(|&a, &b| e[b][start].total_cmp(&e[a][start]));
    firsts.truncate(3);
    for first in firsts {
        let mut score = vec![f64::NEG_INFINITY; n];
        score[first] = e[first][start];
        let mut back: Vec<Vec<(usize, Step)>> = Vec::with_capacity(BINS);
        for step in 1..=BINS {
            let j = (start + step) % BINS;
            let mut next = vec![f64::NEG_INFINITY; n];
            let mut from = vec![(usize::MAX, Step::Same); n];
            for b in 0..n {
                if visible[b][j] && score[b] > f64::NEG_INFINITY {
                    next[b] = score[b];
                    from[b] = (b, Step::Same);
                }
            }
            for &(a, b, cost, how) in &moves[j] {
                let s = score[a] - cost;
                if visible[b][j] && s > next[b] {
                    next[b] = s;
                    from[b] = (a, how);
                }
            }
            for b in 0..n {
                // The last step returns to the start bin: only the first wall may be there.
                if step == BINS && b != first {
                    next[b] = f64::NEG_INFINITY;
                } else if step < BINS && next[b] > f64::NEG_INFINITY {
                    next[b] += e[b][j];
                }
            }
            score = next;
            back.push(from);
        }
        let total = score[first];
        if total == f64::NEG_INFINITY || best.as_ref().is_some_and(|b| b.0 >= total) {
            continue;
        }
        // Walk back: back[step-1][wall] is how bin start+step was reached.
        let mut path = vec![(first, Step::Same); BINS];
        let mut wall = first;
        for step in (1..=BINS).rev() {
            let (prev, how) = back[step - 1][wall];
            path[(start + step) % BINS] = (wall, how);
            wall = prev;
        }
        best = Some((total, path));
    }
    best
}

/// The polygon of a path, in the walls' unit and in path order (counter-clockwise seen from
/// above when longitude increases that way), with the hidden walls by index and the counts of
/// corners and occlusions.
#[derive(Clone, Debug)]
pub struct PathPolygon {
    pub corners: Vec<DVec2>,
    /// Wall `i` runs from corner `i` to corner `i + 1`; these were completed behind an
    /// occluding edge.
    pub hidden: Vec<usize>,
    pub corners_seen: usize,
    pub occlusions: usize,
}

/// The polygon of the path `path` over `walls`.
pub fn polygon(walls: &[AxisWall], path: &[(usize, Step)]) -> PathPolygon {
    let mut out = PathPolygon {
        corners: Vec::new(),
        hidden: Vec::new(),
        corners_seen: 0,
        occlusions: 0,
    };
    let bin_w = TAU / BINS as f64;
    for j in 0..BINS {
        let (to, how) = path[j];
        let from = path[(j + BINS - 1) % BINS].0;
        match how {
            Step::Same => {}
            Step::Corner => {
                if let Some(p) = corner(&walls[from], &walls[to]) {
                    out.corners.push(p);
                    out.corners_seen += 1;
                }
            }
            Step::Occlusion => {
                // The nearer wall ends on the ray between the bins; the hidden wall joins it to
                // the farther one, perpendicular to both.
                let lon = bin_lon(j) - bin_w / 2.0;
                let (a, b) = (walls[from], walls[to]);
                let (ta, tb) = (
                    a.hit(lon).unwrap_or(f64::MAX),
                    b.hit(lon).unwrap_or(f64::MAX),
                );
                let (near, far) = if ta <= tb { (a, b) } else { (b, a) };
                let Some(p) = near.point(lon) else { continue };
                let q = far.project(p);
                let (first, second) = if near == a { (p, q) } else { (q, p) };
                out.corners.push(first);
                out.hidden.push(out.corners.len() - 1);
                out.corners.push(second);
                out.occlusions += 1;
            }
        }
    }
    out
}
