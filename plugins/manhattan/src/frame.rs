//! The three Manhattan vanishing directions of a room, from its line segments.
//!
//! In a Manhattan room most straight lines run along one of three perpendicular directions: the
//! vertical and the two wall directions. A line along `t` lies on a great circle whose normal `n`
//! is perpendicular to `t`, so each direction is the point of the sphere that the most segment
//! circles pass through. The search goes in three steps:
//!
//! 1. The vertical: the direction within [`MAX_TILT_RAD`] of the panorama's up that the most
//!    segment length passes through (a smooth vote `Σ wᵢ (1 − (nᵢ·v / sin σ)²)₊`), on a 2° grid
//!    and then a 0.1° one. A camera held within 45° of upright is assumed: further than that, "up"
//!    is ambiguous between axes.
//! 2. The wall directions: each remaining segment names the horizontal direction it points at,
//!    `v × nᵢ`; its angle around the vertical, folded modulo 90° (the two wall directions are
//!    a quarter turn apart), is voted into a histogram, and the peak is refined.
//! 3. All three together: the rotation is refined by Gauss–Newton on the segments near each
//!    direction, minimising `Σ wᵢ (nᵢ·dₐ)²` over rotations (so the three stay perpendicular).
//!
//! The result is a rotation whose columns are the room's axes in the panorama's frame, chosen
//! among the 4 equivalent labellings of the wall directions as the one closest to the panorama's
//! own (the smallest yaw), so an already upright photo rotates by less than 45°.

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};

use glam::{DMat3, DVec3};
use serde::Serialize;

use crate::lines::Segment;

/// The largest tilt of the camera from upright that alignment looks for.
pub const MAX_TILT_RAD: f64 = FRAC_PI_4;

/// Width of a segment's vote: its circle passes within σ of the direction (1.5°).
const VOTE_SIGMA_RAD: f64 = 1.5 * std::f64::consts::PI / 180.0;
/// The vote's width on the coarse 2° grid, wide enough that no peak falls between grid points.
const COARSE_SIGMA_RAD: f64 = 4.0 * std::f64::consts::PI / 180.0;

/// A segment is an inlier of a direction when its circle passes within this angle of it.
pub const INLIER_RAD: f64 = 2.0 * std::f64::consts::PI / 180.0;

/// No segment votes with more than this length (15° of arc): a direction is the one many lines
/// agree on, not the one a single long shadow or rug edge names.
const MAX_VOTE_RAD: f64 = 15.0 * std::f64::consts::PI / 180.0;

/// The photo's own frame is kept when it explains within this share of the segment length of
/// what the estimated frame explains (8 %: a 512-wide synthetic photo, level, found 1.3° off on
/// 65 segments with 6 % more of them on its axes, `tests/infer.rs`; a photo that needs turning,
/// like HorizonNet's 30° demo, gains far more).
const KEEP_OWN_SHARE: f64 = 0.08;

/// At least this much segment length (radians of arc) must vote for each direction: a handful of
/// lines is not a room.
const MIN_SUPPORT_RAD: f64 = 0.3;

/// The room's axes and how well the segments back them.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ManhattanFrame {
    /// `pano_from_room`: its columns are the room's +X (a wall direction), +Y (up) and +Z in the
    /// panorama's frame. A direction in the aligned (room) frame `d` is `pano_from_room * d` in
    /// the photo.
    pub pano_from_room: DMat3,
    /// Segment length (radians of arc) within [`INLIER_RAD`] of each axis, X, Y, Z.
    pub support_rad: [f64; 3],
    /// Share of all segment length that is an inlier of some axis.
    pub inlier_share: f64,
    /// Length-weighted RMS of the inliers' angular distance to their axis, degrees.
    pub rms_deg: f64,
}

impl ManhattanFrame {
    /// The angle between the room's up and the panorama's, degrees.
    pub fn tilt_deg(&self) -> f64 {
        self.pano_from_room
            .y_axis
            .angle_between(DVec3::Y)
            .to_degrees()
    }

    /// The turn about the vertical from the panorama's forward (−Z) to the room's −Z, degrees,
    /// in (−45, 45].
    pub fn yaw_deg(&self) -> f64 {
        let z = self.pano_from_room.z_axis;
        (-z.x).atan2(z.z).to_degrees()
    }
}

/// Why no frame was found.
#[derive(Clone, Debug, PartialEq)]
pub struct NoFrame {
    pub reason: String,
}

/// The Manhattan frame of a set of segments.
pub fn estimate(segments: &[Segment]) -> Result<ManhattanFrame, NoFrame> {
    let total: f64 = segments.iter().map(|s| s.length_rad).sum();
    if total < 3.0 * MIN_SUPPORT_RAD {
        return Err(NoFrame {
            reason: format!(
                "{} line segments ({total:.2} rad of arc) found; at least {:.1} rad are needed",
                segments.len(),
                3.0 * MIN_SUPPORT_RAD
            ),
        });
    }
    let candidates = verticals(segments);
    if candidates.is_empty() {
        return Err(NoFrame {
            reason: format!(
                "no vertical direction within {:.0}° of the panorama's up is backed by line \
                 segments; is the panorama upside down or not a room?",
                MAX_TILT_RAD.to_degrees(),
            ),
        });
    }
    let mut best: Option<(f64, DMat3)> = None;
    let mut last_error = None;
    for (_, up) in candidates {
        match wall_direction(segments, up) {
            Ok(wall) => {
                let rotation = refine(segments, frame_of(up, wall));
                let (_, inliers, _) = support(segments, &rotation);
                if best.is_none_or(|b| inliers > b.0) {
                    best = Some((inliers, rotation));
                }
            }
            Err(e) => last_error = Some(e),
        }
    }
    let Some((_, rotation)) = best else {
        return Err(last_error.unwrap_or(NoFrame {
            reason: "no wall directions found".into(),
        }));
    };
    let mut frame = measure(segments, smallest_yaw(rotation));
    // A photo that is upright already keeps its own frame unless the turn explains clearly more
    // of its lines: a weakly backed estimate must not tilt a level photo.
    let own = measure(segments, DMat3::IDENTITY);
    if own.inlier_share + KEEP_OWN_SHARE >= frame.inlier_share {
        frame = own;
    }
    for (axis, s) in ["X", "Y", "Z"].iter().zip(frame.support_rad) {
        if s < MIN_SUPPORT_RAD {
            return Err(NoFrame {
                reason: format!(
                    "only {s:.2} rad of line segments run along the room's {axis} axis; at least \
                     {MIN_SUPPORT_RAD} rad are needed (is this an indoor room with straight walls?)"
                ),
            });
        }
    }
    Ok(frame)
}

/// How well the segments back a given frame.
pub fn measure(segments: &[Segment], pano_from_room: DMat3) -> ManhattanFrame {
    let total: f64 = segments.iter().map(|s| s.length_rad).sum();
    let (support, inliers, rms) = support(segments, &pano_from_room);
    ManhattanFrame {
        pano_from_room,
        support_rad: support,
        inlier_share: if total > 0.0 { inliers / total } else { 0.0 },
        rms_deg: rms.to_degrees(),
    }
}

/// The smooth vote of all segments for direction `v`, each counting for circles within `sigma`.
fn vote(segments: &[Segment], v: DVec3, sigma: f64) -> f64 {
    let s2 = sigma.sin().powi(2);
    segments
        .iter()
        .map(|s| {
            let d = s.normal.dot(v);
            s.length_rad.min(MAX_VOTE_RAD) * (1.0 - d * d / s2).max(0.0)
        })
        .sum()
}

/// A direction at `tilt` from +Y towards the longitude `azimuth`.
fn tilted(tilt: f64, azimuth: f64) -> DVec3 {
    let (st, ct) = tilt.sin_cos();
    DVec3::new(st * azimuth.sin(), ct, -st * azimuth.cos())
}

/// Candidate verticals: the peaks of the vote within [`MAX_TILT_RAD`] of the panorama's up, best
/// first, each refined. A single direction can gather more votes than the true vertical by
/// chance (a few long horizontal lines whose circles cross there), so the caller keeps the
/// candidate whose whole frame is best backed.
fn verticals(segments: &[Segment]) -> Vec<(f64, DVec3)> {
    // Only segments that could be vertical vote: a vertical line's circle passes near the pole,
    // so its normal is near the horizon (|n·Y| ≤ sin(max tilt + σ)).
    let steep: Vec<Segment> = segments
        .iter()
        .filter(|s| s.normal.y.abs() <= (MAX_TILT_RAD + 0.05).sin())
        .copied()
        .collect();
    let coarse = 2f64.to_radians();
    let mut grid: Vec<(f64, DVec3)> = Vec::new();
    let mut tilt = 0.0;
    while tilt <= MAX_TILT_RAD + 1e-9 {
        let ring = if tilt == 0.0 {
            1
        } else {
            ((std::f64::consts::TAU * tilt.sin()) / coarse).ceil() as usize
        };
        for k in 0..ring {
            let v = tilted(tilt, std::f64::consts::TAU * k as f64 / ring as f64);
            grid.push((vote(&steep, v, COARSE_SIGMA_RAD), v));
        }
        tilt += coarse;
    }
    grid.sort_by(|a, b| b.0.total_cmp(&a.0));
    // Local maxima (no better grid point within 5°: the shoulders of a strong peak are not
    // peaks), best first, then a fine search (±2° in 0.1° steps) around each.
    let radius = 5f64.to_radians().cos();
    let mut peaks: Vec<(f64, DVec3)> = Vec::new();
    for (i, &(score, v)) in grid.iter().enumerate() {
        if peaks.len() == 8 || score < MIN_SUPPORT_RAD * 0.5 {
            break;
        }
        if grid[..i].iter().all(|(_, u)| u.dot(v) < radius) {
            peaks.push((score, v));
        }
    }
    let fine = 0.1f64.to_radians();
    peaks
        .into_iter()
        .map(|(_, centre)| {
            let (t1, t2) = centre.any_orthonormal_pair();
            let mut best = (vote(&steep, centre, VOTE_SIGMA_RAD), centre);
            for i in -20..=20 {
                for j in -20..=20 {
                    let v = (centre + t1 * (f64::from(i) * fine) + t2 * (f64::from(j) * fine))
                        .normalize_or_zero();
                    let score = vote(&steep, v, VOTE_SIGMA_RAD);
                    if score > best.0 {
                        best = (score, v);
                    }
                }
            }
            best
        })
        .collect()
}

fn wall_direction(segments: &[Segment], up: DVec3) -> Result<DVec3, NoFrame> {
    let (e1, e2) = basis_around(up);
    const BINS: usize = 180; // 0.5° over the 90° fold
    let mut hist = [0f64; BINS];
    let mut samples = Vec::new();
    for s in segments {
        let h = up.cross(s.normal);
        let strength = h.length();
        // Segments whose circle is (nearly) the horizon, or passes through the vertical, point
        // nowhere in particular.
        if strength < 0.2 || s.normal.dot(up).abs() < INLIER_RAD.sin() {
            continue;
        }
        let angle = h.dot(e2).atan2(h.dot(e1)).rem_euclid(FRAC_PI_2);
        let w = s.length_rad.min(MAX_VOTE_RAD) * strength;
        let bin = ((angle / FRAC_PI_2) * BINS as f64) as usize % BINS;
        hist[bin] += w;
        samples.push((angle, w));
    }
    // Smooth circularly over ±2 bins, take the peak, then the weighted mean within ±2° of it.
    let smooth: Vec<f64> = (0..BINS)
        .map(|i| (0..5).map(|k| hist[(i + BINS + k - 2) % BINS]).sum())
        .collect();
    let (peak_bin, peak) = smooth
        .iter()
        .copied()
        .enumerate()
        .fold((0, f64::MIN), |b, (i, v)| if v > b.1 { (i, v) } else { b });
    if peak < MIN_SUPPORT_RAD * 0.5 {
        return Err(NoFrame {
            reason: format!(
                "no pair of wall directions is backed by horizontal line segments (best {peak:.2} \
                 rad of arc)"
            ),
        });
    }
    let centre = (peak_bin as f64 + 0.5) / BINS as f64 * FRAC_PI_2;
    let window = 2f64.to_radians();
    let (mut sw, mut sd) = (0.0, 0.0);
    for (angle, w) in samples {
        let d = (angle - centre + FRAC_PI_4).rem_euclid(FRAC_PI_2) - FRAC_PI_4;
        if d.abs() < window {
            sw += w;
            sd += w * d;
        }
    }
    let angle = centre + if sw > 0.0 { sd / sw } else { 0.0 };
    Ok(e1 * angle.cos() + e2 * angle.sin())
}

/// Two unit vectors perpendicular to `up` and each other: the panorama's +X and −Z (its right
/// and forward) made perpendicular to `up`.
fn basis_around(up: DVec3) -> (DVec3, DVec3) {
    let e1 = (DVec3::X - up * up.x)
        .try_normalize()
        .unwrap_or_else(|| up.any_orthonormal_vector());
    (e1, up.cross(e1))
}

/// The rotation whose columns are `wall`, `up`, `wall × up` (made orthonormal around `up`).
fn frame_of(up: DVec3, wall: DVec3) -> DMat3 {
    let x = (wall - up * wall.dot(up)).normalize_or_zero();
    DMat3::from_cols(x, up, x.cross(up))
}

/// Inlier segments of each axis of `rotation`, by index.
fn inliers(segments: &[Segment], rotation: &DMat3) -> [Vec<usize>; 3] {
    let limit = INLIER_RAD.sin();
    let mut sets: [Vec<usize>; 3] = Default::default();
    for (i, s) in segments.iter().enumerate() {
        let (axis, d) = (0..3)
            .map(|a| (a, s.normal.dot(rotation.col(a)).abs()))
            .fold((0, f64::MAX), |b, x| if x.1 < b.1 { x } else { b });
        if d < limit {
            sets[axis].push(i);
        }
    }
    sets
}

/// Gauss–Newton on the rotation: a small turn `ω` moves axis `d` by `ω × d`, so the residual
/// `n·d` of an inlier becomes `n·d + ω·(d × n)`, linear in `ω`.
fn refine(segments: &[Segment], mut rotation: DMat3) -> DMat3 {
    for _ in 0..5 {
        let sets = inliers(segments, &rotation);
        let (mut jtj, mut jtr) = (DMat3::ZERO, DVec3::ZERO);
        for (axis, set) in sets.iter().enumerate() {
            let d = rotation.col(axis);
            for &i in set {
                let s = &segments[i];
                let j = d.cross(s.normal);
                let r = s.normal.dot(d);
                jtj += outer(j, j) * s.length_rad;
                jtr += j * (r * s.length_rad);
            }
        }
        if jtj.determinant().abs() < 1e-12 {
            break;
        }
        let omega = -(jtj.inverse() * jtr);
        if !omega.is_finite() {
            break;
        }
        let turn = glam::DQuat::from_scaled_axis(omega);
        rotation = orthonormal(DMat3::from_quat(turn) * rotation);
        if omega.length() < 1e-9 {
            break;
        }
    }
    rotation
}

fn outer(a: DVec3, b: DVec3) -> DMat3 {
    DMat3::from_cols(a * b.x, a * b.y, a * b.z)
}

/// Re-orthonormalise a rotation that rounding has bent (Gram–Schmidt keeping +Y).
fn orthonormal(m: DMat3) -> DMat3 {
    let y = m.y_axis.normalize_or_zero();
    let x = (m.x_axis - y * m.x_axis.dot(y)).normalize_or_zero();
    DMat3::from_cols(x, y, x.cross(y))
}

/// Of the four labellings of the wall directions (a quarter turn apart), the one that turns the
/// panorama least about the vertical.
fn smallest_yaw(rotation: DMat3) -> DMat3 {
    let up = rotation.y_axis;
    (0..4)
        .map(|k| {
            let x = glam::DQuat::from_axis_angle(up, FRAC_PI_2 * f64::from(k)) * rotation.x_axis;
            DMat3::from_cols(x, up, x.cross(up))
        })
        .max_by(|a, b| a.x_axis.x.total_cmp(&b.x_axis.x))
        .unwrap_or(rotation)
}

fn support(segments: &[Segment], rotation: &DMat3) -> ([f64; 3], f64, f64) {
    let sets = inliers(segments, rotation);
    let mut support = [0.0; 3];
    let (mut sum_w, mut sum_sq) = (0.0, 0.0);
    for (axis, set) in sets.iter().enumerate() {
        for &i in set {
            let s = &segments[i];
            let off = s.normal.dot(rotation.col(axis)).abs().asin();
            support[axis] += s.length_rad;
            sum_w += s.length_rad;
            sum_sq += s.length_rad * off * off;
        }
    }
    let rms = if sum_w > 0.0 {
        (sum_sq / sum_w).sqrt()
    } else {
        0.0
    };
    (support, sum_w, rms)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lines::{LineOptions, detect};

    fn rotation(tilt_deg: f64, yaw_deg: f64) -> DMat3 {
        DMat3::from_rotation_y(yaw_deg.to_radians()) * DMat3::from_rotation_x(tilt_deg.to_radians())
    }

    /// A box room photographed tilted and turned: the frame found undoes the rotation to within
    /// 0.3° (a pixel of a 1024-wide panorama is 0.35°).
    #[test]
    fn tilted_box_room_frame_is_recovered() {
        for (tilt, yaw) in [(0.0, 0.0), (8.0, 20.0), (-15.0, -35.0), (25.0, 10.0)] {
            let truth = rotation(tilt, yaw);
            let pano = crate::tests::box_room_rotated(1024, truth);
            let segments = detect(&pano, &LineOptions::default());
            let frame = estimate(&segments).unwrap();
            // The room's axes in the photo are truth's columns, up to the quarter-turn labelling
            // (truth's yaw is under 45°, so the smallest-yaw labelling is truth's).
            let err = (frame.pano_from_room.transpose() * truth)
                .to_cols_array()
                .iter()
                .zip(DMat3::IDENTITY.to_cols_array())
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            assert!(
                err < 0.3f64.to_radians(),
                "tilt {tilt} yaw {yaw}: {err} {frame:?}"
            );
            assert!(frame.inlier_share > 0.9, "{frame:?}");
        }
    }

    #[test]
    fn too_few_segments_is_a_clear_error() {
        let err = estimate(&[]).unwrap_err();
        assert!(err.reason.contains("0 line segments"), "{}", err.reason);
        // Lines along one direction only: no wall directions.
        let along_x: Vec<Segment> = (0..40)
            .map(|k| {
                let z = -1.0 - 0.1 * f64::from(k);
                Segment::new(DVec3::new(-1.0, -1.0, z), DVec3::new(1.0, -1.0, z)).unwrap()
            })
            .collect();
        assert!(estimate(&along_x).is_err());
    }

    #[test]
    fn yaw_is_the_smallest_turn() {
        let r = smallest_yaw(rotation(0.0, 80.0));
        assert!(r.x_axis.x > FRAC_PI_4.cos() - 1e-9, "{r:?}");
        let frame = ManhattanFrame {
            pano_from_room: rotation(0.0, 30.0),
            support_rad: [1.0; 3],
            inlier_share: 1.0,
            rms_deg: 0.0,
        };
        assert!(
            (frame.yaw_deg().abs() - 30.0).abs() < 1e-9,
            "{}",
            frame.yaw_deg()
        );
        assert!(frame.tilt_deg() < 1e-6);
    }
}
