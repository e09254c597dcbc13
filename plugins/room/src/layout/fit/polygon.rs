//! The walls as a closed polygon: Manhattan runs joined at their corners (hidden walls
//! completed), the best Manhattan path over noisy columns, or the simplified trace.

use std::f64::consts::PI;

use glam::DVec2;

use super::levels::median;
use super::walls::{Column, axis_deviation, column_weight};
use super::{MANHATTAN_TOLERANCE_DEG, Rays};
use crate::layout::{Layout, segments_cross_strictly};

/// Below this share of Manhattan wall length the room is treated as a general polygon.
pub(super) const MIN_MANHATTAN_SHARE: f64 = 0.75;
/// Two columns of one class belong to one wall when their offsets differ by less than this
/// (metres, or a fraction of the distance when that is larger: inferred depth is relative).
pub(super) const SAME_WALL_M: f64 = 0.08;
pub(super) const SAME_WALL_RELATIVE: f64 = 0.03;
/// Douglas–Peucker tolerance of the non-Manhattan fallback polygon, metres.
pub(super) const GENERAL_POLYGON_TOLERANCE_M: f64 = 0.05;

/// Which family of walls a run belongs to, in the turned frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Class {
    /// A wall `x' = offset`.
    X,
    /// A wall `z' = offset`.
    Z,
}

/// A seen wall: consecutive columns of one class at one offset, in the turned frame.
#[derive(Clone, Debug)]
pub(super) struct Run {
    pub(super) class: Class,
    pub(super) offset: f64,
    /// First and last column points, in column order.
    pub(super) start: DVec2,
    pub(super) end: DVec2,
    pub(super) first_column: usize,
    pub(super) last_column: usize,
    pub(super) columns: usize,
}

impl Run {
    /// The point of this run's line where the ray of direction `dir` crosses it.
    pub(super) fn on_line(&self, dir: DVec2) -> Option<DVec2> {
        let (along, across) = match self.class {
            Class::X => (dir.x, dir.y),
            Class::Z => (dir.y, dir.x),
        };
        if along.abs() < 1e-9 {
            return None;
        }
        let t = self.offset / along;
        (t > 0.0).then(|| match self.class {
            Class::X => DVec2::new(self.offset, t * across),
            Class::Z => DVec2::new(t * across, self.offset),
        })
    }

    /// The point of this run's line nearest to `p` (its projection).
    pub(super) fn project(&self, p: DVec2) -> DVec2 {
        match self.class {
            Class::X => DVec2::new(self.offset, p.y),
            Class::Z => DVec2::new(p.x, self.offset),
        }
    }

    /// Whether `next`, the run after this one, is the same wall.
    pub(super) fn continues_into(&self, next: &Run) -> bool {
        self.class == next.class && (self.offset - next.offset).abs() <= self.same_wall_tolerance()
    }

    /// Joins `next`, the run after this one, into it.
    pub(super) fn absorb(&mut self, next: Run) {
        let total = (self.columns + next.columns) as f64;
        self.offset =
            (self.offset * self.columns as f64 + next.offset * next.columns as f64) / total;
        self.end = next.end;
        self.last_column = next.last_column;
        self.columns += next.columns;
    }

    pub(super) fn same_wall_tolerance(&self) -> f64 {
        SAME_WALL_M.max(SAME_WALL_RELATIVE * self.start.length().max(self.end.length()))
    }
}

/// A closed Manhattan polygon, world frame.
#[derive(Debug)]
pub(super) struct ManhattanPolygon {
    /// Each corner, and whether the wall from it to the next is guessed (hidden and not fixed by
    /// a seen occluding edge).
    pub(super) corners: Vec<(DVec2, bool)>,
    pub(super) hidden_walls: usize,
}

impl ManhattanPolygon {
    pub(super) fn corners(&self) -> Vec<DVec2> {
        self.corners.iter().map(|c| c.0).collect()
    }
}

pub(super) fn rotate(p: DVec2, angle: f64) -> DVec2 {
    DVec2::from_angle(angle).rotate(p)
}

pub(super) fn manhattan_polygon(
    eq: &Rays,
    columns: &[Option<Column>],
    angle: f64,
) -> Result<ManhattanPolygon, String> {
    let tolerance = MANHATTAN_TOLERANCE_DEG.to_radians();
    // Columns in the turned frame, with their class; non-Manhattan columns are skipped.
    let turned: Vec<(usize, DVec2, Class)> = columns
        .iter()
        .enumerate()
        .filter_map(|(i, c)| {
            let c = c.as_ref()?;
            if axis_deviation(c.normal, angle) > tolerance {
                return None;
            }
            let n = rotate(c.normal, -angle);
            let class = if n.x.abs() > n.y.abs() {
                Class::X
            } else {
                Class::Z
            };
            Some((i, rotate(c.point, -angle), class))
        })
        .collect();
    if turned.len() < 8 {
        return Err("too few columns see a wall at right angles".into());
    }
    let offset = |p: DVec2, class: Class| match class {
        Class::X => p.x,
        Class::Z => p.y,
    };
    let breaks_between = |a: &(usize, DVec2, Class), b: &(usize, DVec2, Class)| {
        a.2 != b.2 || {
            let tol = SAME_WALL_M.max(SAME_WALL_RELATIVE * a.1.length().max(b.1.length()));
            (offset(a.1, a.2) - offset(b.1, b.2)).abs() > tol
        }
    };
    // Start at a break so no run wraps around the list's end.
    let n = turned.len();
    let Some(start) = (0..n).find(|&i| breaks_between(&turned[(i + n - 1) % n], &turned[i])) else {
        return Err("the walls seen form a single straight wall".into());
    };
    let mut runs: Vec<Run> = Vec::new();
    let mut members: Vec<f64> = Vec::new();
    for k in 0..n {
        let cur = turned[(start + k) % n];
        let new_run = k == 0 || breaks_between(&turned[(start + k + n - 1) % n], &cur);
        if new_run {
            if let Some(last) = runs.last_mut() {
                last.offset = median(&mut members);
            }
            members.clear();
            runs.push(Run {
                class: cur.2,
                offset: 0.0,
                start: cur.1,
                end: cur.1,
                first_column: cur.0,
                last_column: cur.0,
                columns: 0,
            });
        }
        members.push(offset(cur.1, cur.2));
        if let Some(run) = runs.last_mut() {
            run.end = cur.1;
            run.last_column = cur.0;
            run.columns += 1;
        }
    }
    if let Some(last) = runs.last_mut() {
        last.offset = median(&mut members);
    }
    let runs = merge_runs(drop_slivers(runs));
    if runs.len() < 3 {
        return Err(format!("only {} straight walls were found", runs.len()));
    }

    // One column's angle, to place an occluding corner half a column past the last one seen.
    let half_column = PI / f64::from(eq.width);
    let column_dir = |column: usize, shift: f64| {
        let d = eq.dir(column as u32, 0);
        rotate(rotate(DVec2::new(d.x, d.z), shift), -angle)
    };
    let mut corners = Vec::new();
    let mut hidden_walls = 0;
    for i in 0..runs.len() {
        let a = &runs[i];
        let b = &runs[(i + 1) % runs.len()];
        if a.class != b.class {
            let corner = match a.class {
                Class::X => DVec2::new(a.offset, b.offset),
                Class::Z => DVec2::new(b.offset, a.offset),
            };
            // Seen between the two runs (counter-clockwise in column order), within a column.
            let margin = 3.0 * half_column;
            if signed_angle(a.end, corner) >= -margin && signed_angle(corner, b.start) >= -margin {
                corners.push((corner, false));
                continue;
            }
        }
        // Hidden walls between a and b: the near run's end is an occluding corner.
        let a_near = a.end.length() <= b.start.length();
        let near_corner = if a_near {
            a.on_line(column_dir(a.last_column, half_column))
                .unwrap_or(a.end)
        } else {
            b.on_line(column_dir(b.first_column, -half_column))
                .unwrap_or(b.start)
        };
        if a.class == b.class {
            // The wall between them passes through the seen occluding edge: not a guess.
            if a_near {
                corners.extend([(near_corner, false), (b.project(near_corner), false)]);
            } else {
                corners.extend([(a.project(near_corner), false), (near_corner, false)]);
            }
            hidden_walls += 1;
        } else {
            // Perpendicular to the near run through its end, then parallel to it into the far
            // run's first point seen.
            let (near, far_run, far_point) = if a_near {
                (a, b, b.start)
            } else {
                (b, a, a.end)
            };
            let far_point = far_run.project(far_point);
            let middle = match near.class {
                Class::X => DVec2::new(far_point.x, near_corner.y),
                Class::Z => DVec2::new(near_corner.x, far_point.y),
            };
            // The wall through the occluding edge is seen edge-on; the one parallel to the near
            // run is placed through the far run's first point seen, the smallest room that
            // explains the view: a guess.
            if a_near {
                corners.extend([(near_corner, false), (middle, true), (far_point, false)]);
            } else {
                corners.extend([(far_point, true), (middle, false), (near_corner, false)]);
            }
            hidden_walls += 2;
        }
    }
    let corners = clean_polygon(
        corners
            .into_iter()
            .map(|(c, guessed)| (rotate(c, angle), guessed))
            .collect(),
    );
    Ok(ManhattanPolygon {
        corners,
        hidden_walls,
    })
}

/// A column point backs a wall on the path ([`path_polygon`]) fully when its range is the wall's,
/// and not at all beyond this share off: wide, since the network's depth of one flat wall wanders
/// by 10 % and more.
pub(super) const PATH_TOLERANCE: f64 = 0.2;
/// The costs of a corner and of an occlusion on the path, in bins of full backing: a corner must
/// be paid for by four degrees of wall seen, an occlusion by nine. With these, `vispi infer`'s
/// depth of 12 synthetic rooms gave 6.5 walls on average (the truth 5.8) at the 2D IoU of the
/// 33-wall traces (0.804 against 0.803).
pub(super) const PATH_CORNER_COST: f64 = 4.0;
pub(super) const PATH_OCCLUSION_COST: f64 = 9.0;
/// Candidate walls per axis and side of the camera (the histogram's strongest peaks), and the
/// histogram's resolution in log-range (1 %).
pub(super) const PATH_CANDIDATES: usize = 8;
pub(super) const PATH_LOG_STEP: f64 = 0.01;

/// The Manhattan polygon as the best closed path of walls around the camera (the `path` module's
/// dynamic programme) over the column points: for depth too noisy for the runs of
/// [`manhattan_polygon`], whose normals do not agree on right angles although the walls do.
/// Candidate walls are the peaks of the columns' offsets in the frame turned by `−angle`; a
/// column backs a wall by how near its range is to the wall's ([`PATH_TOLERANCE`]) and how well
/// its normal faces it; each chosen wall's offset is then the median of the columns that back it.
pub(super) fn path_polygon(
    columns: &[Option<Column>],
    angle: f64,
) -> Result<ManhattanPolygon, String> {
    use crate::layout::path::{self, Axis, AxisWall, BINS, Step, bin_of, lon_of};
    // (longitude, turned point, turned normal, weight) of each column seen.
    let seen: Vec<(f64, DVec2, DVec2, f64)> = columns
        .iter()
        .flatten()
        .map(|c| {
            let q = rotate(c.point, -angle);
            (lon_of(q), q, rotate(c.normal, -angle), column_weight(c))
        })
        .collect();
    if seen.len() < 8 {
        return Err("too few columns see a wall".into());
    }
    let offset = |axis: Axis, q: DVec2| match axis {
        Axis::X => q.y,
        Axis::Z => q.x,
    };
    let facing = |axis: Axis, n: DVec2| match axis {
        Axis::X => n.y * n.y,
        Axis::Z => n.x * n.x,
    };
    // Peaks of the weighted log-offset histogram, per axis and side.
    let mut walls: Vec<AxisWall> = Vec::new();
    for axis in [Axis::X, Axis::Z] {
        for sign in [-1.0, 1.0] {
            let key = |c: f64| ((sign * c).max(1e-3).ln() / PATH_LOG_STEP).round() as i64;
            let mut histogram = std::collections::BTreeMap::<i64, f64>::new();
            for &(_, q, n, w) in &seen {
                let c = offset(axis, q);
                if c * sign > 0.0 {
                    *histogram.entry(key(c)).or_default() += w * facing(axis, n);
                }
            }
            // Smoothed over ±3 % (a triangle), local maxima by strength.
            let smooth = |k: i64| -> f64 {
                (-3..=3)
                    .map(|d| histogram.get(&(k + d)).copied().unwrap_or(0.0) * (4 - d.abs()) as f64)
                    .sum()
            };
            let mut peaks: Vec<(i64, f64)> = histogram
                .keys()
                .map(|&k| (k, smooth(k)))
                .filter(|&(k, v)| {
                    v > 0.0 && (1..=3).all(|d| smooth(k - d) < v && smooth(k + d) <= v)
                })
                .collect();
            peaks.sort_by(|a, b| b.1.total_cmp(&a.1));
            walls.extend(peaks.iter().take(PATH_CANDIDATES).map(|&(k, _)| AxisWall {
                axis,
                c: sign * (k as f64 * PATH_LOG_STEP).exp(),
            }));
        }
    }
    // How much column `q` (range r) backs wall `w`: 1 on it, 0 beyond the tolerance.
    let backing = |w: &AxisWall, lon: f64, q: DVec2, n: DVec2| {
        let t = w.hit(lon)?;
        let off = (q.length() / t).ln() / PATH_TOLERANCE;
        let b = (1.0 - off * off) * facing(w.axis, n);
        (b > 0.0).then_some(b)
    };
    let mut per_bin = vec![0usize; BINS];
    for &(lon, ..) in &seen {
        per_bin[bin_of(lon)] += 1;
    }
    let mut evidence = vec![vec![0.0; BINS]; walls.len()];
    for &(lon, q, n, _) in &seen {
        let j = bin_of(lon);
        for (w, wall) in walls.iter().enumerate() {
            if let Some(b) = backing(wall, lon, q, n) {
                evidence[w][j] += b / per_bin[j] as f64;
            }
        }
    }
    let cost = |step: Step, _: usize, _: f64| match step {
        Step::Occlusion => PATH_OCCLUSION_COST,
        _ => PATH_CORNER_COST,
    };
    let (_, steps) = path::best_path(&walls, &evidence, cost)
        .ok_or("no closed path of walls around the camera")?;
    // Each wall the path uses at the median offset of the columns that back it there.
    let mut refined = walls.clone();
    for (w, wall) in refined.iter_mut().enumerate() {
        let mut offsets: Vec<f64> = seen
            .iter()
            .filter(|&&(lon, q, n, _)| {
                steps[bin_of(lon)].0 == w && backing(&walls[w], lon, q, n).is_some()
            })
            .map(|&(_, q, ..)| offset(wall.axis, q))
            .collect();
        if !offsets.is_empty() {
            wall.c = median(&mut offsets);
        }
    }
    let polygon = path::polygon(&refined, &steps);
    if polygon.corners.len() < 3 {
        return Err(format!(
            "only {} corners found on the path",
            polygon.corners.len()
        ));
    }
    let corners = polygon
        .corners
        .iter()
        .enumerate()
        .map(|(i, c)| (rotate(*c, angle), polygon.hidden.contains(&i)))
        .collect();
    Ok(ManhattanPolygon {
        corners: clean_polygon(corners),
        hidden_walls: polygon.occlusions,
    })
}

/// Runs of one or two columns between two runs of the other class are the columns at a corner
/// (their normals mix two walls); dropping them lets the walls meet.
pub(super) fn drop_slivers(runs: Vec<Run>) -> Vec<Run> {
    if runs.len() <= 4 {
        return runs;
    }
    let n = runs.len();
    runs.iter()
        .enumerate()
        .filter(|(i, r)| {
            let prev = &runs[(i + n - 1) % n];
            let next = &runs[(i + 1) % n];
            r.columns > 2 || prev.class != next.class || prev.class == r.class
        })
        .map(|(_, r)| r.clone())
        .collect()
}

/// Joins neighbouring runs of one wall (split by a sliver or a noisy column), wrapping around.
pub(super) fn merge_runs(runs: Vec<Run>) -> Vec<Run> {
    let mut merged: Vec<Run> = Vec::new();
    for run in runs {
        match merged.last_mut() {
            Some(last) if last.continues_into(&run) => last.absorb(run),
            _ => merged.push(run),
        }
    }
    // The list is circular: the last run may continue into the first.
    if merged.len() > 1 && merged[merged.len() - 1].continues_into(&merged[0]) {
        let first = merged.remove(0);
        if let Some(last) = merged.last_mut() {
            last.absorb(first);
        }
    }
    merged
}

/// The angle from `a` to `b` about the origin, counter-clockwise positive, in (−π, π].
pub(super) fn signed_angle(a: DVec2, b: DVec2) -> f64 {
    a.perp_dot(b).atan2(a.dot(b))
}

/// Removes repeated corners and corners on a straight line between their neighbours; a wall
/// joined from a guessed and a seen part is seen.
pub(super) fn clean_polygon(mut corners: Vec<(DVec2, bool)>) -> Vec<(DVec2, bool)> {
    const EPS_M: f64 = 1e-4;
    loop {
        let n = corners.len();
        if n < 3 {
            return corners;
        }
        let redundant = (0..n).find(|&i| {
            let prev = corners[(i + n - 1) % n].0;
            let cur = corners[i].0;
            let next = corners[(i + 1) % n].0;
            cur.distance(prev) < EPS_M || {
                let (u, v) = (cur - prev, next - cur);
                u.perp_dot(v).abs() < EPS_M * u.length().max(v.length()) && u.dot(v) >= 0.0
            }
        });
        match redundant {
            Some(i) => {
                let (_, guessed) = corners.remove(i);
                let prev = (i + corners.len() - 1) % corners.len();
                corners[prev].1 &= guessed;
            }
            None => return corners,
        }
    }
}

/// Whether a closed polygon's edges cross only at shared corners.
pub(super) fn is_simple(corners: &[DVec2]) -> bool {
    let n = corners.len();
    if n < 3 {
        return false;
    }
    let seg = |i: usize| (corners[i], corners[(i + 1) % n]);
    for i in 0..n {
        for j in i + 1..n {
            if j == i + 1 || (i == 0 && j == n - 1) {
                continue;
            }
            let (a, b) = seg(i);
            let (c, d) = seg(j);
            if segments_cross_strictly(a, b, c, d) {
                return false;
            }
        }
    }
    Layout::signed_area(&corners.iter().map(|c| c.as_vec2()).collect::<Vec<_>>()) > 0.0
}

/// The wall trace itself, simplified: for rooms that are not Manhattan.
pub(super) fn general_polygon(columns: &[Option<Column>]) -> Vec<(DVec2, bool)> {
    let trace: Vec<DVec2> = columns.iter().flatten().map(|c| c.point).collect();
    if trace.len() < 3 {
        return trace.into_iter().map(|c| (c, false)).collect();
    }
    // Split the closed trace at its two most distant points and simplify each half.
    let far = (1..trace.len())
        .max_by(|&i, &j| {
            trace[i]
                .distance(trace[0])
                .total_cmp(&trace[j].distance(trace[0]))
        })
        .unwrap_or(1);
    let mut first = douglas_peucker(&trace[..=far]);
    let mut second: Vec<DVec2> = trace[far..].to_vec();
    second.push(trace[0]);
    let second = douglas_peucker(&second);
    first.pop();
    first.extend_from_slice(&second[..second.len() - 1]);
    // The split points are corners only if the trace turns there.
    loop {
        let n = first.len();
        let flattest = (0..n)
            .map(|i| {
                let (p, c, q) = (first[(i + n - 1) % n], first[i], first[(i + 1) % n]);
                let d = (q - p)
                    .try_normalize()
                    .map_or(c.distance(p), |u| u.perp_dot(c - p).abs());
                (i, d)
            })
            .min_by(|a, b| a.1.total_cmp(&b.1));
        match flattest {
            Some((i, d)) if n > 3 && d <= GENERAL_POLYGON_TOLERANCE_M => {
                first.remove(i);
            }
            _ => break,
        }
    }
    clean_polygon(first.into_iter().map(|c| (c, false)).collect())
}

pub(super) fn douglas_peucker(points: &[DVec2]) -> Vec<DVec2> {
    if points.len() <= 2 {
        return points.to_vec();
    }
    let (a, b) = (points[0], points[points.len() - 1]);
    let dir = (b - a).normalize_or_zero();
    let (index, distance) = points[1..points.len() - 1]
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let d = if dir == DVec2::ZERO {
                p.distance(a)
            } else {
                dir.perp_dot(*p - a).abs()
            };
            (i + 1, d)
        })
        .fold((0, -1.0), |best, x| if x.1 > best.1 { x } else { best });
    if distance <= GENERAL_POLYGON_TOLERANCE_M {
        return vec![a, b];
    }
    let mut left = douglas_peucker(&points[..=index]);
    let right = douglas_peucker(&points[index..]);
    left.pop();
    left.extend(right);
    left
}
