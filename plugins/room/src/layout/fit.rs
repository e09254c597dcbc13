//! Fitting the layout to a bundle's depth and semantics.
//!
//! **Floor and ceiling.** The heights of the pixels labelled floor (ceiling) with known depth, by
//! an M-estimator: the median, then Tukey's biweight with a MAD scale, so clutter the emptying
//! missed and mislabelled pixels do not pull the plane. A least-squares plane through the inliers
//! measures the tilt, which is reported (the layout itself assumes an upright panorama).
//!
//! **Walls.** In an empty room, an image column is a vertical half-plane from the camera that
//! meets the walls along one vertical line, so every wall, door and window pixel of the column
//! has the same horizontal position: their median is the column's wall point, and the mean of
//! their horizontal normals its direction. The columns in order trace the walls around the
//! camera. The dominant (Manhattan) direction ψ is the circular mean of the normals' angles taken
//! four times (`atan2(Σ w sin 4α, Σ w cos 4α) / 4`, weighted by the wall length a column
//! covers). In the frame turned by −ψ, each column is an X-wall (`x' = c`) or a Z-wall
//! (`z' = c`); consecutive columns of one class at one offset form a run, a seen wall.
//!
//! **The polygon.** Consecutive runs meet at a corner where their lines cross, if that corner lies
//! (in angle) between them: then the camera sees it. Otherwise the near run ends at an occluding
//! corner and the walls behind it are hidden; they are completed with the fewest Manhattan walls
//! that join the near run's end to the far run (one between parallel runs, two between
//! perpendicular ones), and counted in [`LayoutFit::hidden_walls`]. When less than
//! [`MIN_MANHATTAN_SHARE`] of the wall length is Manhattan, or the Manhattan polygon comes out
//! self-intersecting, the walls fall back to the column trace simplified by Douglas–Peucker,
//! with a warning.
//!
//! **Noisy depth.** A network's depth of a flat wall wanders and its normals disagree, so the
//! runs or the trace come out with more corners than a room has ([`MAX_PLAUSIBLE_WALLS`]; 22–50
//! on synthetic rooms, 24–45 on real photos). Then the walls are the best closed path of
//! Manhattan walls around the camera over the column points ([`super::path`]'s dynamic
//! programme, a cost per corner and per occlusion), with a warning. A room that is not Manhattan
//! and has few enough walls (an octagon) keeps its trace.
//!
//! **Openings.** Connected door and window regions of the semantic image (wrapping across the
//! seam), each put on the wall whose plane its points lie in, as an extent along the wall and in
//! height.

use std::collections::VecDeque;
use std::f64::consts::{FRAC_PI_2, PI, TAU};

use glam::{DVec2, DVec3, Vec3};
use pano::bundle::{depth_is_known, normal_is_known};
use pano::{Equirect, Plane, nyu40};

use rayon::prelude::*;

use super::{Layout, LayoutFit, LayoutOptions, MAX_PLAUSIBLE_WALLS, Opening, OpeningKind};
use crate::error::RoomError;

/// Fewest floor or ceiling pixels a plane is fitted to: below this a few mislabelled pixels
/// would decide the height.
const MIN_PLANE_PIXELS: usize = 50;
/// Fewest wall pixels in a column for it to give a wall point.
const MIN_COLUMN_PIXELS: usize = 3;
/// Tukey's biweight constant (95 % efficiency under Gaussian noise).
const TUKEY_C: f64 = 4.685;
/// MAD to standard deviation under Gaussian noise.
const MAD_TO_SIGMA: f64 = 1.4826;
/// A column whose normal is within this angle of a dominant direction is Manhattan.
pub const MANHATTAN_TOLERANCE_DEG: f64 = 12.0;
/// Below this share of Manhattan wall length the room is treated as a general polygon.
const MIN_MANHATTAN_SHARE: f64 = 0.75;
/// Two columns of one class belong to one wall when their offsets differ by less than this
/// (metres, or a fraction of the distance when that is larger: inferred depth is relative).
const SAME_WALL_M: f64 = 0.08;
const SAME_WALL_RELATIVE: f64 = 0.03;
/// A floor tilted more than this (degrees) is reported: the layout assumes an upright panorama.
const MAX_TILT_DEG: f64 = 2.0;
/// Douglas–Peucker tolerance of the non-Manhattan fallback polygon, metres.
const GENERAL_POLYGON_TOLERANCE_M: f64 = 0.05;
/// Door or window regions smaller than this many pixels are noise, not openings.
const MIN_OPENING_PIXELS: usize = 12;
/// The smallest door (width, height) and window, metres: a network's labels on a real photo
/// leave door and window fragments on mirrors, tiles and pictures (LGT-Net's bathroom got 13
/// openings; it has one door).
const MIN_DOOR_M: (f32, f32) = (0.5, 1.5);
const MIN_WINDOW_M: (f32, f32) = (0.25, 0.25);
/// An opening's points must lie within this distance of its wall's plane, metres.
const OPENING_WALL_DISTANCE_M: f64 = 0.2;

/// Fits the layout of the room seen in `depth_m` (Euclidean, metres) labelled by `semantic`
/// (NYU40), using `normal` for wall directions when given (else from the wall trace).
///
/// Fails when the floor, the ceiling or the walls have too few labelled pixels with known depth,
/// or when the camera height is not a plausible number of metres.
pub fn fit_layout(
    depth_m: &Plane<f32>,
    semantic: &Plane<u8>,
    normal: Option<&Plane<Vec3>>,
    options: &LayoutOptions,
) -> Result<LayoutFit, RoomError> {
    if let Some(h) = options.camera_height_m
        && !(0.1..=10.0).contains(&h)
    {
        return Err(RoomError::BadCameraHeight { value: h });
    }
    let eq = Equirect::of(depth_m).ok_or_else(|| RoomError::NoWalls {
        reason: format!(
            "the depth image is {}×{}, not a 2:1 panorama",
            depth_m.width(),
            depth_m.height()
        ),
    })?;
    let rays = Rays::new(eq);
    let mut warnings = Vec::new();
    let mut wall_warnings = Vec::new();

    let (floor, ceiling) = rayon::join(
        || fit_level(&rays, depth_m, semantic, nyu40::FLOOR, "floor"),
        || fit_level(&rays, depth_m, semantic, nyu40::CEILING, "ceiling"),
    );
    let (floor, ceiling) = (floor?, ceiling?);
    if floor.height >= 0.0 || ceiling.height <= 0.0 {
        return Err(RoomError::NoWalls {
            reason: format!(
                "the floor is fitted at y = {:.3} and the ceiling at y = {:.3}; expected the \
                 floor below the camera and the ceiling above it (is the panorama upside down?)",
                floor.height, ceiling.height
            ),
        });
    }
    for (name, level) in [("floor", &floor), ("ceiling", &ceiling)] {
        if level.tilt_deg > MAX_TILT_DEG {
            warnings.push(format!(
                "the {name} is tilted by {:.1}°; the layout assumes an upright panorama",
                level.tilt_deg
            ));
        }
    }

    let columns = wall_columns(&rays, depth_m, semantic, normal);
    let seen = columns.iter().filter(|c| c.is_some()).count();
    if seen < 8 {
        return Err(RoomError::TooFewPixels {
            what: "walls",
            label: "wall, door or window",
            label_id: nyu40::WALL,
            found: seen,
            needed: 8,
        });
    }
    let frame = manhattan_frame(&columns);
    let general = general_polygon(&columns);
    // Why the runs gave no Manhattan polygon, said only if the walls end up general.
    let mut runs_failed = None;
    let runs = if frame.share >= MIN_MANHATTAN_SHARE {
        match manhattan_polygon(&rays, &columns, frame.angle) {
            Ok(polygon) if is_simple(&polygon.corners()) => Some(polygon),
            Ok(_) => {
                runs_failed = Some("the Manhattan walls do not close into a simple polygon".into());
                None
            }
            Err(reason) => {
                runs_failed = Some(reason);
                None
            }
        }
    } else {
        runs_failed = Some(format!(
            "only {:.0} % of the wall length is at right angles",
            100.0 * frame.share
        ));
        None
    };
    // More walls than a room has, from the runs or the trace, is the depth's noise, not the
    // room: the best closed path of Manhattan walls over the wall points explains them instead.
    let plausible = |n: usize| n <= MAX_PLAUSIBLE_WALLS;
    let manhattan = match runs {
        Some(p) if plausible(p.corners.len()) => Some(p),
        None if plausible(general.len()) => None,
        runs => {
            let fewer = runs.as_ref().map_or(general.len(), |r| r.corners.len());
            match path_polygon(&columns, frame.angle) {
                Ok(p) if is_simple(&p.corners()) && p.corners.len() < fewer => {
                    wall_warnings.push(format!(
                        "the depth's walls trace {fewer} corners; they are fitted as the \
                         {}-corner Manhattan room that explains the most of them",
                        p.corners.len()
                    ));
                    Some(p)
                }
                _ => runs,
            }
        }
    };
    if manhattan.is_none()
        && let Some(reason) = runs_failed
    {
        wall_warnings.push(format!(
            "{reason}; the room is treated as a general polygon that follows what the camera sees"
        ));
    }
    let (polygon, hidden_walls, is_manhattan) = match manhattan {
        Some(p) => (p.corners, p.hidden_walls, true),
        None => (general, 0, false),
    };
    let corners: Vec<DVec2> = polygon.iter().map(|c| c.0).collect();
    let guessed_walls = (0..polygon.len()).filter(|&i| polygon[i].1).collect();
    if corners.len() < 3 {
        return Err(RoomError::NoWalls {
            reason: format!("only {} corners found around the camera", corners.len()),
        });
    }
    if hidden_walls > 0 {
        wall_warnings.push(format!(
            "{hidden_walls} wall(s) hidden from the camera were completed at right angles"
        ));
    }
    let openings = find_openings(&rays, depth_m, semantic, &corners);

    let scale = options.camera_height_m.map_or(1.0, |h| h / -floor.height);
    let s = scale as f32;
    let layout = Layout {
        floor_y: (floor.height * scale) as f32,
        ceiling_y: (ceiling.height * scale) as f32,
        walls: corners.iter().map(|c| (*c * scale).as_vec2()).collect(),
        openings: openings
            .into_iter()
            .map(|o| Opening {
                along_m: [o.along_m[0] * s, o.along_m[1] * s],
                bottom_y: o.bottom_y * s,
                top_y: o.top_y * s,
                ..o
            })
            .filter(opening_is_plausible)
            .collect(),
        manhattan: is_manhattan,
        guessed_walls,
    };
    Ok(LayoutFit {
        layout,
        scale,
        floor_tilt_deg: floor.tilt_deg,
        ceiling_tilt_deg: ceiling.tilt_deg,
        hidden_walls,
        manhattan_share: frame.share,
        warnings,
        wall_warnings,
    })
}

/// Pixel rays from tables of the longitude and latitude sines and cosines: the fit visits every
/// pixel several times, and one `sin_cos` pair per pixel would be most of its time.
#[derive(Debug)]
struct Rays {
    width: u32,
    height: u32,
    lon: Vec<(f64, f64)>,
    lat: Vec<(f64, f64)>,
}

impl Rays {
    fn new(eq: Equirect) -> Self {
        Rays {
            width: eq.width,
            height: eq.height,
            lon: (0..eq.width)
                .map(|x| (TAU * ((f64::from(x) + 0.5) / f64::from(eq.width) - 0.5)).sin_cos())
                .collect(),
            lat: (0..eq.height)
                .map(|y| (PI * (0.5 - (f64::from(y) + 0.5) / f64::from(eq.height))).sin_cos())
                .collect(),
        }
    }

    /// The unit ray of pixel `(x, y)`, as `Equirect::dir_from_pixel_f64`.
    fn dir(&self, x: u32, y: u32) -> DVec3 {
        let (sin_lon, cos_lon) = self.lon[x as usize];
        let (sin_lat, cos_lat) = self.lat[y as usize];
        DVec3::new(sin_lon * cos_lat, sin_lat, -cos_lon * cos_lat)
    }
}

/// The world point of pixel `(x, y)` when its depth is known.
fn point(eq: &Rays, depth_m: &Plane<f32>, x: u32, y: u32) -> Option<DVec3> {
    let d = depth_m.get(x, y);
    depth_is_known(d).then(|| eq.dir(x, y) * f64::from(d))
}

/// A horizontal plane fitted to one class.
#[derive(Debug)]
struct Level {
    height: f64,
    tilt_deg: f64,
}

fn fit_level(
    eq: &Rays,
    depth_m: &Plane<f32>,
    semantic: &Plane<u8>,
    label: u8,
    what: &'static str,
) -> Result<Level, RoomError> {
    let points: Vec<DVec3> = (0..eq.height)
        .into_par_iter()
        .flat_map_iter(|y| {
            (0..eq.width).filter_map(move |x| {
                (semantic.get(x, y) == label)
                    .then(|| point(eq, depth_m, x, y))
                    .flatten()
            })
        })
        .collect();
    if points.len() < MIN_PLANE_PIXELS {
        return Err(RoomError::TooFewPixels {
            what,
            label: nyu40::name(label).unwrap_or("?"),
            label_id: label,
            found: points.len(),
            needed: MIN_PLANE_PIXELS,
        });
    }
    let heights: Vec<f64> = points.iter().map(|p| p.y).collect();
    let (height, scale) = tukey_location(&heights);
    let inliers: Vec<_> = points
        .iter()
        .filter(|p| (p.y - height).abs() <= 3.0 * scale)
        .copied()
        .collect();
    Ok(Level {
        height,
        tilt_deg: plane_tilt_deg(&inliers),
    })
}

/// Tukey's biweight location of `values` and the MAD scale it used (floored at 1 mm).
pub(crate) fn tukey_location(values: &[f64]) -> (f64, f64) {
    let mut sorted = values.to_vec();
    let mut location = median(&mut sorted);
    let mut deviations: Vec<f64> = values.iter().map(|v| (v - location).abs()).collect();
    let scale = (MAD_TO_SIGMA * median(&mut deviations)).max(1e-3);
    for _ in 0..10 {
        let (mut sw, mut swv) = (0.0, 0.0);
        for &v in values {
            let r = (v - location) / (TUKEY_C * scale);
            if r.abs() < 1.0 {
                let w = (1.0 - r * r).powi(2);
                sw += w;
                swv += w * v;
            }
        }
        if sw <= 0.0 {
            break;
        }
        let next = swv / sw;
        let done = (next - location).abs() < 1e-7;
        location = next;
        if done {
            break;
        }
    }
    (location, scale)
}

/// The median of a non-empty slice (reorders it); NaN for an empty one.
fn median(values: &mut [f64]) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    let mid = values.len() / 2;
    let (_, m, _) = values.select_nth_unstable_by(mid, f64::total_cmp);
    *m
}

/// The angle (degrees) between +Y and the normal of the least-squares plane
/// `y = a x + b z + c` through `points`; 0 when the points do not span a plane.
fn plane_tilt_deg(points: &[DVec3]) -> f64 {
    let n = points.len() as f64;
    if n < 3.0 {
        return 0.0;
    }
    let mean = points.iter().copied().sum::<DVec3>() / n;
    let (mut sxx, mut sxz, mut szz, mut sxy, mut szy) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for p in points {
        let d = *p - mean;
        sxx += d.x * d.x;
        sxz += d.x * d.z;
        szz += d.z * d.z;
        sxy += d.x * d.y;
        szy += d.z * d.y;
    }
    let det = sxx * szz - sxz * sxz;
    if det.abs() < 1e-12 {
        return 0.0;
    }
    let a = (sxy * szz - szy * sxz) / det;
    let b = (szy * sxx - sxy * sxz) / det;
    (a * a + b * b).sqrt().atan().to_degrees()
}

/// The wall seen in one image column.
#[derive(Clone, Copy, Debug)]
struct Column {
    /// Horizontal position `(x, z)`.
    point: DVec2,
    /// Unit horizontal normal facing the camera.
    normal: DVec2,
}

fn is_wall_like(label: u8) -> bool {
    matches!(label, nyu40::WALL | nyu40::DOOR | nyu40::WINDOW)
}

/// One wall point per image column (None where the column sees no wall).
fn wall_columns(
    eq: &Rays,
    depth_m: &Plane<f32>,
    semantic: &Plane<u8>,
    normal: Option<&Plane<Vec3>>,
) -> Vec<Option<Column>> {
    // Blocks of columns read row by row: a column alone strides through memory.
    const BLOCK: u32 = 32;
    let mut columns: Vec<Option<(DVec2, Option<DVec2>)>> = (0..eq.width.div_ceil(BLOCK))
        .into_par_iter()
        .flat_map_iter(|block| {
            let x0 = block * BLOCK;
            let x1 = (x0 + BLOCK).min(eq.width);
            let mut ranges: Vec<Vec<f64>> = vec![Vec::new(); (x1 - x0) as usize];
            let mut normals = vec![(DVec2::ZERO, 0usize); (x1 - x0) as usize];
            for y in 0..eq.height {
                let cos_lat = eq.lat[y as usize].1;
                for x in x0..x1 {
                    let d = depth_m.get(x, y);
                    if !is_wall_like(semantic.get(x, y)) || !depth_is_known(d) {
                        continue;
                    }
                    let i = (x - x0) as usize;
                    ranges[i].push(f64::from(d) * cos_lat);
                    if let Some(n) = normal.map(|n| n.get(x, y)).filter(|n| normal_is_known(*n))
                        && let Some(h) = DVec2::new(f64::from(n.x), f64::from(n.z)).try_normalize()
                    {
                        normals[i].0 += h;
                        normals[i].1 += 1;
                    }
                }
            }
            (x0..x1).map(move |x| {
                let i = (x - x0) as usize;
                if ranges[i].len() < MIN_COLUMN_PIXELS {
                    return None;
                }
                let range = median(&mut ranges[i]);
                let (sin_lon, cos_lon) = eq.lon[x as usize];
                let horizontal = DVec2::new(sin_lon, -cos_lon);
                // A column that straddles a corner has normals that disagree: their mean is
                // short.
                let (sum, count) = normals[i];
                let normal = (count > 0)
                    .then(|| sum / count as f64)
                    .filter(|m| m.length() > 0.9)
                    .and_then(DVec2::try_normalize);
                Some((horizontal * range, normal))
            })
        })
        .collect();
    // Columns without normals take the trace's own direction.
    let n = columns.len();
    let points: Vec<Option<DVec2>> = columns.iter().map(|c| c.map(|(p, _)| p)).collect();
    for (i, column) in columns.iter_mut().enumerate() {
        if let Some((p, normal @ None)) = column {
            let prev = points[(i + n - 1) % n];
            let next = points[(i + 1) % n];
            if let (Some(a), Some(b)) = (prev, next) {
                let t = b - a;
                *normal = DVec2::new(-t.y, t.x).try_normalize();
            }
            // Face the camera.
            if let Some(m) = normal
                && m.dot(*p) > 0.0
            {
                *normal = Some(-*m);
            }
        }
    }
    columns
        .into_iter()
        .map(|c| c.and_then(|(point, normal)| normal.map(|normal| Column { point, normal })))
        .collect()
}

/// The dominant wall direction.
#[derive(Debug)]
struct Frame {
    /// ψ: the X-walls' normals are at angle ψ (mod π/2) in the (x, z) plane, radians.
    angle: f64,
    /// Share of the wall length within the Manhattan tolerance.
    share: f64,
}

/// The wall length one column covers: its width at its distance, over the cosine of the angle
/// at which its ray meets the wall (capped so grazing walls do not dominate).
fn column_weight(c: &Column) -> f64 {
    let range = c.point.length();
    let cos = (c.normal.dot(-c.point) / range.max(1e-9)).abs().max(0.2);
    range / cos
}

fn manhattan_frame(columns: &[Option<Column>]) -> Frame {
    let seen = || columns.iter().flatten();
    let (mut s, mut c) = (0.0, 0.0);
    for col in seen() {
        let w = column_weight(col);
        let a = col.normal.y.atan2(col.normal.x);
        s += w * (4.0 * a).sin();
        c += w * (4.0 * a).cos();
    }
    let angle = s.atan2(c) / 4.0;
    let tolerance = MANHATTAN_TOLERANCE_DEG.to_radians();
    let (mut inside, mut total) = (0.0, 0.0);
    for col in seen() {
        let w = column_weight(col);
        total += w;
        if axis_deviation(col.normal, angle) <= tolerance {
            inside += w;
        }
    }
    Frame {
        angle,
        share: if total > 0.0 { inside / total } else { 0.0 },
    }
}

/// Angle between `normal` and the nearest of the four Manhattan axes of `angle`, radians.
fn axis_deviation(normal: DVec2, angle: f64) -> f64 {
    let a = normal.y.atan2(normal.x) - angle;
    let r = a.rem_euclid(FRAC_PI_2);
    r.min(FRAC_PI_2 - r)
}

/// Which family of walls a run belongs to, in the turned frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Class {
    /// A wall `x' = offset`.
    X,
    /// A wall `z' = offset`.
    Z,
}

/// A seen wall: consecutive columns of one class at one offset, in the turned frame.
#[derive(Clone, Debug)]
struct Run {
    class: Class,
    offset: f64,
    /// First and last column points, in column order.
    start: DVec2,
    end: DVec2,
    first_column: usize,
    last_column: usize,
    columns: usize,
}

impl Run {
    /// The point of this run's line where the ray of direction `dir` crosses it.
    fn on_line(&self, dir: DVec2) -> Option<DVec2> {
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
    fn project(&self, p: DVec2) -> DVec2 {
        match self.class {
            Class::X => DVec2::new(self.offset, p.y),
            Class::Z => DVec2::new(p.x, self.offset),
        }
    }

    /// Whether `next`, the run after this one, is the same wall.
    fn continues_into(&self, next: &Run) -> bool {
        self.class == next.class && (self.offset - next.offset).abs() <= self.same_wall_tolerance()
    }

    /// Joins `next`, the run after this one, into it.
    fn absorb(&mut self, next: Run) {
        let total = (self.columns + next.columns) as f64;
        self.offset =
            (self.offset * self.columns as f64 + next.offset * next.columns as f64) / total;
        self.end = next.end;
        self.last_column = next.last_column;
        self.columns += next.columns;
    }

    fn same_wall_tolerance(&self) -> f64 {
        SAME_WALL_M.max(SAME_WALL_RELATIVE * self.start.length().max(self.end.length()))
    }
}

/// A closed Manhattan polygon, world frame.
#[derive(Debug)]
struct ManhattanPolygon {
    /// Each corner, and whether the wall from it to the next is guessed (hidden and not fixed by
    /// a seen occluding edge).
    corners: Vec<(DVec2, bool)>,
    hidden_walls: usize,
}

impl ManhattanPolygon {
    fn corners(&self) -> Vec<DVec2> {
        self.corners.iter().map(|c| c.0).collect()
    }
}

fn rotate(p: DVec2, angle: f64) -> DVec2 {
    DVec2::from_angle(angle).rotate(p)
}

fn manhattan_polygon(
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
const PATH_TOLERANCE: f64 = 0.2;
/// The costs of a corner and of an occlusion on the path, in bins of full backing: a corner must
/// be paid for by four degrees of wall seen, an occlusion by nine. With these, `vispi infer`'s
/// depth of 12 synthetic rooms gave 6.5 walls on average (the truth 5.8) at the 2D IoU of the
/// 33-wall traces (0.804 against 0.803).
const PATH_CORNER_COST: f64 = 4.0;
const PATH_OCCLUSION_COST: f64 = 9.0;
/// Candidate walls per axis and side of the camera (the histogram's strongest peaks), and the
/// histogram's resolution in log-range (1 %).
const PATH_CANDIDATES: usize = 8;
const PATH_LOG_STEP: f64 = 0.01;

/// The Manhattan polygon as the best closed path of walls around the camera (the `path` module's
/// dynamic programme) over the column points: for depth too noisy for the runs of
/// [`manhattan_polygon`], whose normals do not agree on right angles although the walls do.
/// Candidate walls are the peaks of the columns' offsets in the frame turned by `−angle`; a
/// column backs a wall by how near its range is to the wall's ([`PATH_TOLERANCE`]) and how well
/// its normal faces it; each chosen wall's offset is then the median of the columns that back it.
fn path_polygon(columns: &[Option<Column>], angle: f64) -> Result<ManhattanPolygon, String> {
    use super::path::{self, Axis, AxisWall, BINS, Step, bin_of, lon_of};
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
fn drop_slivers(runs: Vec<Run>) -> Vec<Run> {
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
fn merge_runs(runs: Vec<Run>) -> Vec<Run> {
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
fn signed_angle(a: DVec2, b: DVec2) -> f64 {
    a.perp_dot(b).atan2(a.dot(b))
}

/// Removes repeated corners and corners on a straight line between their neighbours; a wall
/// joined from a guessed and a seen part is seen.
fn clean_polygon(mut corners: Vec<(DVec2, bool)>) -> Vec<(DVec2, bool)> {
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
fn is_simple(corners: &[DVec2]) -> bool {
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
            if segments_cross(a, b, c, d) {
                return false;
            }
        }
    }
    Layout::signed_area(&corners.iter().map(|c| c.as_vec2()).collect::<Vec<_>>()) > 0.0
}

fn segments_cross(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> bool {
    let side = |p: DVec2, q: DVec2, r: DVec2| (q - p).perp_dot(r - p);
    let (d1, d2) = (side(c, d, a), side(c, d, b));
    let (d3, d4) = (side(a, b, c), side(a, b, d));
    ((d1 > 0.0) != (d2 > 0.0)) && ((d3 > 0.0) != (d4 > 0.0)) && d1 != 0.0 && d3 != 0.0
}

/// The wall trace itself, simplified: for rooms that are not Manhattan.
fn general_polygon(columns: &[Option<Column>]) -> Vec<(DVec2, bool)> {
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

fn douglas_peucker(points: &[DVec2]) -> Vec<DVec2> {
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

/// Door and window regions of `semantic`, each on the wall it lies in.
fn find_openings(
    eq: &Rays,
    depth_m: &Plane<f32>,
    semantic: &Plane<u8>,
    corners: &[DVec2],
) -> Vec<Opening> {
    let (w, h) = (eq.width, eq.height);
    let mut seen = vec![false; (w * h) as usize];
    let mut openings: Vec<Opening> = Vec::new();
    for y0 in 0..h {
        for x0 in 0..w {
            let label = semantic.get(x0, y0);
            let kind = match label {
                nyu40::DOOR => OpeningKind::Door,
                nyu40::WINDOW => OpeningKind::Window,
                _ => continue,
            };
            if seen[(y0 * w + x0) as usize] {
                continue;
            }
            // Flood fill the region (4-connected, wrapping in x).
            let mut points = Vec::new();
            let mut queue = VecDeque::from([(x0, y0)]);
            seen[(y0 * w + x0) as usize] = true;
            while let Some((x, y)) = queue.pop_front() {
                if let Some(p) = point(eq, depth_m, x, y) {
                    points.push(p);
                }
                let neighbours = [
                    ((x + 1) % w, y),
                    ((x + w - 1) % w, y),
                    (x, y.saturating_sub(1)),
                    (x, (y + 1).min(h - 1)),
                ];
                for (nx, ny) in neighbours {
                    let i = (ny * w + nx) as usize;
                    if !seen[i] && semantic.get(nx, ny) == label {
                        seen[i] = true;
                        queue.push_back((nx, ny));
                    }
                }
            }
            if points.len() < MIN_OPENING_PIXELS {
                continue;
            }
            if let Some(opening) = place_opening(eq, kind, &points, corners) {
                merge_opening(&mut openings, opening);
            }
        }
    }
    openings.sort_by(|a, b| {
        a.wall
            .cmp(&b.wall)
            .then(a.along_m[0].total_cmp(&b.along_m[0]))
    });
    openings
}

/// The opening a region's points make on the wall whose plane they lie in, if any. Its extent
/// reaches half a pixel past the outermost pixel centres, where the region's edge is.
fn place_opening(
    eq: &Rays,
    kind: OpeningKind,
    points: &[DVec3],
    corners: &[DVec2],
) -> Option<Opening> {
    let n = corners.len();
    let half_lon = PI / f64::from(eq.width);
    let half_lat = 0.5 * PI / f64::from(eq.height);
    let mut best: Option<(f64, Opening)> = None;
    for wall in 0..n {
        let (a, b) = (corners[wall], corners[(wall + 1) % n]);
        let length = a.distance(b);
        let Some(dir) = (b - a).try_normalize() else {
            continue;
        };
        let inward = dir.perp();
        let mut distance = 0.0;
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        let (mut bottom, mut top) = (f64::INFINITY, f64::NEG_INFINITY);
        for p in points {
            let h = DVec2::new(p.x, p.z);
            let q = h - a;
            distance += dir.perp_dot(q).abs();
            let range = h.length().max(1e-9);
            // Half a pixel's footprint on the wall, along it and in height.
            let cos = (inward.dot(h) / range).abs().max(0.2);
            let along = half_lon * range / cos;
            let up = half_lat * (range * range + p.y * p.y) / range;
            let t = dir.dot(q);
            lo = lo.min(t - along);
            hi = hi.max(t + along);
            bottom = bottom.min(p.y - up);
            top = top.max(p.y + up);
        }
        let distance = distance / points.len() as f64;
        let margin = OPENING_WALL_DISTANCE_M;
        if distance > OPENING_WALL_DISTANCE_M || hi < -margin || lo > length + margin {
            continue;
        }
        if best.as_ref().is_none_or(|(d, _)| distance < *d) {
            best = Some((
                distance,
                Opening {
                    kind,
                    wall,
                    along_m: [lo.clamp(0.0, length) as f32, hi.clamp(0.0, length) as f32],
                    bottom_y: bottom as f32,
                    top_y: top as f32,
                },
            ));
        }
    }
    best.map(|(_, o)| o)
}

/// Whether an opening is at least the smallest door or window ([`MIN_DOOR_M`], [`MIN_WINDOW_M`]).
fn opening_is_plausible(o: &Opening) -> bool {
    let (width, height) = match o.kind {
        OpeningKind::Door => MIN_DOOR_M,
        OpeningKind::Window => MIN_WINDOW_M,
    };
    o.along_m[1] - o.along_m[0] >= width && o.top_y - o.bottom_y >= height
}

/// Adds `opening`, joining it to an opening of the same kind on the same wall that it overlaps
/// (a window split by a mullion, a door split by its handle).
fn merge_opening(openings: &mut Vec<Opening>, opening: Opening) {
    const TOUCH_M: f32 = 0.05;
    for o in openings.iter_mut() {
        if o.kind == opening.kind
            && o.wall == opening.wall
            && opening.along_m[0] <= o.along_m[1] + TOUCH_M
            && o.along_m[0] <= opening.along_m[1] + TOUCH_M
            && opening.bottom_y <= o.top_y + TOUCH_M
            && o.bottom_y <= opening.top_y + TOUCH_M
        {
            o.along_m = [
                o.along_m[0].min(opening.along_m[0]),
                o.along_m[1].max(opening.along_m[1]),
            ];
            o.bottom_y = o.bottom_y.min(opening.bottom_y);
            o.top_y = o.top_y.max(opening.top_y);
            return;
        }
    }
    openings.push(opening);
}
