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
//!
//! The stages are modules of their own: `levels` (floor and ceiling), `walls` (the columns and
//! the Manhattan frame), `polygon` (runs, corners, the path and the fallbacks) and `openings`;
//! this module runs them in order and reports.

use std::f64::consts::{PI, TAU};

use glam::{DVec2, DVec3, Vec3};
use pano::bundle::depth_is_known;
use pano::{Equirect, Plane, nyu40};

use super::{Layout, LayoutFit, LayoutOptions, MAX_PLAUSIBLE_WALLS, Opening};
use crate::error::RoomError;

mod levels;
mod openings;
mod polygon;
mod walls;

use levels::fit_level;
#[cfg(test)]
pub(crate) use levels::tukey_location;
use openings::{find_openings, opening_is_plausible};
use polygon::{MIN_MANHATTAN_SHARE, general_polygon, is_simple, manhattan_polygon, path_polygon};
use walls::{manhattan_frame, wall_columns};

/// A column whose normal is within this angle of a dominant direction is Manhattan.
pub const MANHATTAN_TOLERANCE_DEG: f64 = 12.0;
/// A floor tilted more than this (degrees) is reported: the layout assumes an upright panorama.
const MAX_TILT_DEG: f64 = 2.0;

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
