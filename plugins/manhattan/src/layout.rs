//! A room layout from the lines of an aligned panorama alone, under the Manhattan assumption.
//!
//! In the aligned frame a wall is a plane `z = c` or `x = c`, and its boundaries with the floor
//! and the ceiling are horizontal lines along X or Z. Each horizontal segment of the photo names
//! where its wall would be, if it were such a boundary. Below the horizon, on the floor plane
//! `y = −h` (`h` the camera's height), a line along X at `z = c` has great-circle normal
//! `n ∝ (0, c, h)`, so `c = h n_y / n_z`; above it, on the ceiling plane `y = H` (`H` the ceiling's
//! height above the camera), `c = −H n_y / n_z`. So in units of `h` a floor segment gives its wall
//! at once, and a ceiling segment gives it up to the factor `k = H / h`.
//!
//! 1. `k` is the ratio that makes the most floor and ceiling segments of the same direction,
//!    overlapping in longitude, name the same wall: a wall seen at the floor and at the ceiling
//!    names `c/h` and `c/H`, ratio `k`, whatever the wall; chance pairs (a window's top and a
//!    skirting board) scatter.
//! 2. Candidate walls are the peaks of the length-weighted positions all segments name, both
//!    sides together (a position named at the floor and at the ceiling is a wall; furniture and
//!    rugs are seen at one side only).
//! 3. Around the camera, the walls seen form a closed path. A dynamic programme over longitude
//!    (1° bins) picks which candidate wall each bin looks at, scoring the segment length that
//!    backs it, and allows three moves from one bin to the next: the same wall; a perpendicular
//!    wall, only where the two meet at that longitude (a corner, cheaper where a vertical segment
//!    stands); a parallel wall, at a cost, where a nearer wall hides a farther one (the wall that
//!    joins them is out of sight, and is completed perpendicular to both).
//! 4. The path becomes the polygon; the floor is `h` below the camera, the ceiling `k h` above.
//!
//! The scale is the camera height's (1.6 m unless the user knows better): lines give shape, not
//! size. Doors and windows are not found here (their lines are not the room's boundary); a network
//! or the user marks them.

use std::f64::consts::{PI, TAU};

use glam::Vec2;
use room::Layout;
use serde::Serialize;

use rayon::prelude::*;

use crate::ManhattanError;
use crate::frame::INLIER_RAD;
use crate::lines::{Segment, angle_diff, longitude};
use room::layout::path::{self, Axis, AxisWall as Wall, BINS, Step, bin_lon, bin_of};

/// The default camera height, metres: a hand-held or tripod 360° camera at eye level. LGT-Net's
/// demo layout assumes the same.
pub const DEFAULT_CAMERA_HEIGHT_M: f64 = 1.6;

/// Segments within this elevation of the horizon name no wall: their position is too sensitive
/// to the angle (3°).
const MIN_ELEVATION_RAD: f64 = 3.0 * PI / 180.0;

/// Two positions name the same wall when within this share of each other.
const SAME_WALL: f64 = 0.04;

/// The cost of a corner and of an occlusion, in radians of backing segment (one bin is 0.017):
/// a corner must be paid for by about two bins of evidence, an occlusion by about eight.
const CORNER_COST: f64 = 0.03;
const OCCLUSION_COST: f64 = 0.3;
/// How much a vertical segment at a corner's longitude lowers its cost, per radian of segment.
/// An occluding corner is always a vertical edge in the photo, so an occlusion without one is
/// dear.
const VERTICAL_BONUS: f64 = 0.2;
/// The least an occlusion costs, however strong its vertical edge.
const MIN_OCCLUSION_COST: f64 = 0.04;
/// Weights of the evidence (see [`evidence`]).
const CEILING_WEIGHT: f64 = 1.5;
/// A wall needs this much longitude (2°) named from both sides to be fully trusted; otherwise
/// its backing counts this share.
const MIN_AGREEMENT_RAD: f64 = 2.0 * PI / 180.0;
const ONE_SIDED_TRUST: f64 = 0.3;
const AGREEMENT_WEIGHT: f64 = 3.0;
/// Walls nearer than this (camera heights, about 0.5 m) are not looked for: a camera is not held
/// against a wall, and lines that near are the floor's own (boards, rugs).
const MIN_WALL_DISTANCE: f64 = 0.3;
/// The grid of ceiling ratios the path is scored at: 4 % steps, then 0.5 % around the best.
const K_COARSE_STEP: f64 = 0.04;
const K_FINE_STEP: f64 = 0.005;

/// Ceiling-over-camera ratios searched, `k = H / h`: from a camera at 0.2 of the room's height to
/// one near the ceiling.
const K_RANGE: (f64, f64) = (0.15, 4.0);

/// How to estimate the layout.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GeometricOptions {
    pub camera_height_m: f64,
}

impl Default for GeometricOptions {
    fn default() -> Self {
        GeometricOptions {
            camera_height_m: DEFAULT_CAMERA_HEIGHT_M,
        }
    }
}

/// What the estimate rests on.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LayoutEvidence {
    /// Horizontal segments below and above the horizon that took part.
    pub floor_segments: usize,
    pub ceiling_segments: usize,
    /// `H / h`: the ratio at which the best closed room was found.
    pub ceiling_ratio: f64,
    /// The overlap (radians of longitude) of the floor–ceiling line pairs that name the same
    /// walls at a ratio within 5 % of it; 0 when the pairs' own best ratio is elsewhere.
    pub ratio_support_rad: f64,
    /// Whether those pairs agree with the ratio (false: the ratio rests on the path alone).
    pub ratio_measured: bool,
    pub candidate_walls: usize,
    /// Share of the longitude bins whose chosen wall is backed by a segment.
    pub backed_share: f64,
    pub corners: usize,
    pub occlusions: usize,
}

/// A layout estimated from lines, with its evidence.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GeometricLayout {
    pub layout: Layout,
    pub evidence: LayoutEvidence,
}

/// A scored closed path: score, ceiling ratio, candidate walls, their evidence, the path.
type Solution = (f64, f64, Vec<Wall>, Vec<Vec<f64>>, Vec<(usize, Step)>);

/// What a corner or an occlusion costs on the path (`path::best_path`), in radians of backing
/// segment: less where a vertical segment reaches its ceiling or floor end.
fn move_cost(vertical: &Verticals, k: f64) -> impl Fn(Step, usize, f64) -> f64 + '_ {
    move |step, bin, distance| {
        let reach = VERTICAL_BONUS * vertical.reaching(bin, distance, k);
        match step {
            Step::Occlusion => (OCCLUSION_COST - reach).max(MIN_OCCLUSION_COST),
            _ => (CORNER_COST - reach).max(0.0),
        }
    }
}

/// A horizontal segment read as a boundary.
#[derive(Clone, Copy, Debug)]
struct Boundary {
    axis: Axis,
    floor: bool,
    /// The wall's coordinate in units of the camera height (floor) or ceiling height (ceiling).
    c: f64,
    /// Longitude span, radians, `from` to `from + width` turning right.
    from: f64,
    width: f64,
    length_rad: f64,
}

fn boundaries(segments: &[Segment]) -> Vec<Boundary> {
    let limit = INLIER_RAD.sin();
    segments
        .iter()
        .filter_map(|s| {
            let n = s.normal;
            let axis = if n.x.abs() < limit && n.z.abs() > 0.05 {
                Axis::X
            } else if n.z.abs() < limit && n.x.abs() > 0.05 {
                Axis::Z
            } else {
                return None;
            };
            let min_y = MIN_ELEVATION_RAD.sin();
            let floor = if s.a.y < -min_y && s.b.y < -min_y {
                true
            } else if s.a.y > min_y && s.b.y > min_y {
                false
            } else {
                return None;
            };
            // n ∝ (0, c, h) for a floor line along X at z = c (n·(x, −h, c) = 0), so
            // c = −n_y·y0/n_z with y0 = −1 on the floor and +1 on the ceiling.
            let y0 = if floor { -1.0 } else { 1.0 };
            let c = match axis {
                Axis::X => -n.y * y0 / n.z,
                Axis::Z => -n.y * y0 / n.x,
            };
            if !c.is_finite() || c.abs() < 0.05 {
                return None;
            }
            let (la, lb) = (longitude(s.a), longitude(s.b));
            let d = angle_diff(lb, la);
            let (from, width) = if d >= 0.0 { (la, d) } else { (lb, -d) };
            Some(Boundary {
                axis,
                floor,
                c,
                from,
                width,
                length_rad: s.length_rad,
            })
        })
        .collect()
}

/// Overlap in radians of two longitude spans.
fn overlap(a: &Boundary, b: &Boundary) -> f64 {
    let start = angle_diff(b.from, a.from);
    // b's span relative to a's start.
    let (b0, b1) = (start, start + b.width);
    (b1.min(a.width) - b0.max(0.0)).max(0.0)
}

/// `k = H / h` from floor–ceiling pairs, and the length backing it.
fn ceiling_ratio(bounds: &[Boundary]) -> Option<(f64, f64)> {
    const BINS_K: usize = 400;
    let (lo, hi) = (K_RANGE.0.ln(), K_RANGE.1.ln());
    let mut hist = vec![0.0; BINS_K];
    let mut pairs = Vec::new();
    for f in bounds.iter().filter(|b| b.floor) {
        for g in bounds.iter().filter(|b| !b.floor && b.axis == f.axis) {
            if f.c.signum() != g.c.signum() {
                continue;
            }
            let o = overlap(f, g);
            if o <= 0.0 {
                continue;
            }
            let k = f.c / g.c;
            let lk = k.ln();
            if !(lo..hi).contains(&lk) {
                continue;
            }
            let bin = ((lk - lo) / (hi - lo) * BINS_K as f64) as usize;
            hist[bin.min(BINS_K - 1)] += o;
            pairs.push((lk, o));
        }
    }
    // ±3 bins (about ±2 %) of smoothing, then the weighted mean near the peak.
    let smooth: Vec<f64> = (0..BINS_K)
        .map(|i| hist[i.saturating_sub(3)..(i + 4).min(BINS_K)].iter().sum())
        .collect();
    let (peak, support) = smooth
        .iter()
        .copied()
        .enumerate()
        .fold((0, 0.0), |b, (i, v)| if v > b.1 { (i, v) } else { b });
    if support <= 0.05 {
        return None;
    }
    let centre = lo + (peak as f64 + 0.5) / BINS_K as f64 * (hi - lo);
    let (mut sw, mut sk) = (0.0, 0.0);
    for (lk, o) in pairs {
        if (lk - centre).abs() < 0.03 {
            sw += o;
            sk += o * lk;
        }
    }
    Some(((sk / sw).exp(), support))
}

/// Candidate walls: peaks of the positions the boundaries name, in camera-height units.
fn candidates(bounds: &[Boundary], k: f64) -> Vec<Wall> {
    let mut walls = Vec::new();
    for axis in [Axis::X, Axis::Z] {
        for sign in [-1.0, 1.0] {
            // Log-distance histogram, 1 % bins from 0.1 to 60 camera heights.
            const LO: f64 = -std::f64::consts::LN_10; // ln 0.1
            const HI: f64 = 4.094_344_562; // ln 60
            const N: usize = 640;
            let mut hist = vec![0.0; N];
            let mut named = Vec::new();
            for b in bounds.iter().filter(|b| b.axis == axis) {
                let c = if b.floor { b.c } else { b.c * k };
                if c.signum() != sign {
                    continue;
                }
                let l = c.abs().ln();
                if (LO..HI).contains(&l) {
                    let i = ((l - LO) / (HI - LO) * N as f64) as usize;
                    let w = b.width.max(b.length_rad * 0.2);
                    hist[i.min(N - 1)] += w;
                    named.push((l, w));
                }
            }
            let smooth: Vec<f64> = (0..N)
                .map(|i| hist[i.saturating_sub(2)..(i + 3).min(N)].iter().sum())
                .collect();
            // Local maxima, strongest first, at least SAME_WALL apart; at most 8 per side.
            let mut peaks: Vec<(f64, usize)> = (0..N)
                .filter(|&i| {
                    smooth[i] > 0.02
                        && (i == 0 || smooth[i] >= smooth[i - 1])
                        && (i + 1 == N || smooth[i] > smooth[i + 1])
                })
                .map(|i| (smooth[i], i))
                .collect();
            peaks.sort_by(|a, b| b.0.total_cmp(&a.0));
            let mut kept: Vec<f64> = Vec::new();
            for (_, i) in peaks {
                // The weighted mean of the positions near the peak: the histogram's plateau
                // only says roughly where.
                let centre = LO + (i as f64 + 0.5) / N as f64 * (HI - LO);
                let (sw, sl) = named
                    .iter()
                    .filter(|(l, _)| (l - centre).abs() < SAME_WALL)
                    .fold((0.0, 0.0), |(sw, sl), (l, w)| (sw + w, sl + w * l));
                let c = if sw > 0.0 {
                    (sl / sw).exp()
                } else {
                    centre.exp()
                };
                if c < MIN_WALL_DISTANCE {
                    continue;
                }
                if kept.iter().all(|k| (c / k).ln().abs() > SAME_WALL) {
                    kept.push(c);
                }
                if kept.len() == 8 {
                    break;
                }
            }
            walls.extend(kept.into_iter().map(|c| Wall { axis, c: sign * c }));
        }
    }
    walls
}

/// Backing of each wall in each bin: the length of segments naming it that cover the bin, the
/// ceiling's counted [`CEILING_WEIGHT`] times (ceilings are rarely cluttered), and a bin backed
/// from both sides gets [`AGREEMENT_WEIGHT`] times the lesser side on top: a line at the floor
/// and one at the ceiling that name the same wall at the same longitude are that wall.
fn evidence(bounds: &[Boundary], walls: &[Wall], k: f64) -> Vec<Vec<f64>> {
    let bin_w = TAU / BINS as f64;
    let mut floor = vec![vec![0.0; BINS]; walls.len()];
    let mut ceiling = vec![vec![0.0; BINS]; walls.len()];
    for b in bounds {
        let c = if b.floor { b.c } else { b.c * k };
        for (w, wall) in walls.iter().enumerate() {
            if wall.axis != b.axis || (c / wall.c) <= 0.0 {
                continue;
            }
            // A line counts fully when it names the wall exactly, less the further off it is.
            let off = (c / wall.c).ln() / SAME_WALL;
            let weight = 1.0 - off * off;
            if weight <= 0.0 {
                continue;
            }
            let side = if b.floor {
                &mut floor[w]
            } else {
                &mut ceiling[w]
            };
            let first = bin_of(b.from);
            let count = (b.width / bin_w).ceil() as usize + 1;
            for step in 0..count {
                let j = (first + step) % BINS;
                let start = angle_diff(bin_lon(j) - bin_w / 2.0, b.from);
                let covered = ((start + bin_w).min(b.width) - start.max(0.0)).max(0.0);
                side[j] += covered * weight;
            }
        }
    }
    floor
        .iter()
        .zip(&ceiling)
        .map(|(f, c)| {
            let per_bin: Vec<(f64, f64)> = f
                .iter()
                .zip(c)
                .map(|(&f, &c)| (f.min(bin_w), c.min(bin_w)))
                .collect();
            // A wall named at the floor and at the ceiling somewhere is a wall; lines that only
            // ever name it from one side are more likely a tiled floor, a rug or a window.
            let agreed: f64 = per_bin.iter().map(|(f, c)| f.min(*c)).sum();
            let trust = if agreed >= MIN_AGREEMENT_RAD {
                1.0
            } else {
                ONE_SIDED_TRUST
            };
            per_bin
                .iter()
                .map(|&(f, c)| trust * (f + CEILING_WEIGHT * c + AGREEMENT_WEIGHT * f.min(c)))
                .collect()
        })
        .collect()
}

/// Vertical segments by longitude bin: their bottom and top elevations and length.
struct Verticals(Vec<Vec<(f64, f64, f64)>>);

/// A vertical edge marks a room corner when it reaches the corner's ceiling or floor end to
/// within this angle (3°): the sides of windows, doors and furniture stop short.
const REACH_TOL_RAD: f64 = 3.0 * PI / 180.0;

impl Verticals {
    fn new(segments: &[Segment]) -> Verticals {
        let mut bins = vec![Vec::new(); BINS];
        for s in segments {
            if s.normal.y.abs() < INLIER_RAD.sin() {
                let (ea, eb) = (s.a.y.clamp(-1.0, 1.0).asin(), s.b.y.clamp(-1.0, 1.0).asin());
                bins[bin_of(longitude(s.midpoint()))].push((ea.min(eb), ea.max(eb), s.length_rad));
            }
        }
        Verticals(bins)
    }

    /// Length of the vertical segments near bin `j` that reach the ceiling or the floor of a
    /// corner `r` camera heights away, with the ceiling `k` camera heights above.
    fn reaching(&self, j: usize, r: f64, k: f64) -> f64 {
        let (ceiling, floor) = ((k / r).atan(), -(1.0 / r).atan());
        [j + BINS - 1, j, j + 1]
            .iter()
            .flat_map(|&b| &self.0[b % BINS])
            .filter(|(lo, hi, _)| {
                (hi - ceiling).abs() < REACH_TOL_RAD || (lo - floor).abs() < REACH_TOL_RAD
            })
            .map(|(_, _, len)| len)
            .sum()
    }
}

/// Estimates the layout of an aligned panorama from its segments (in the aligned frame).
pub fn estimate_layout(
    segments: &[Segment],
    options: &GeometricOptions,
) -> Result<GeometricLayout, ManhattanError> {
    let h = options.camera_height_m;
    if !(0.1..=10.0).contains(&h) {
        return Err(ManhattanError::BadCameraHeight { value: h });
    }
    let bounds = boundaries(segments);
    let vertical = Verticals::new(segments);
    // The ratio that closes the best-backed room: floor and ceiling lines agree on the walls
    // only at the true ratio. Pairs of overlapping floor and ceiling lines say where to look
    // first; a coarse then a fine grid decide.
    let solve = |k: f64| {
        let walls = candidates(&bounds, k);
        let e = evidence(&bounds, &walls, k);
        path::best_path(&walls, &e, move_cost(&vertical, k))
            .map(|(score, steps)| (score, k, walls, e, steps))
    };
    let better = |a: Option<Solution>, b: Option<Solution>| match (a, b) {
        (Some(a), Some(b)) => Some(if b.0 > a.0 { b } else { a }),
        (a, b) => a.or(b),
    };
    let best_of = |ks: Vec<f64>| ks.into_par_iter().map(solve).reduce(|| None, better);
    let steps = ((K_RANGE.1 / K_RANGE.0).ln() / (1.0 + K_COARSE_STEP).ln()).ceil() as i32;
    let mut best = best_of(
        (0..=steps)
            .map(|i| K_RANGE.0 * (1.0 + K_COARSE_STEP).powi(i))
            .collect(),
    );
    if let Some((_, coarse, ..)) = best {
        let fine = (-8..=8)
            .map(|i| coarse * (1.0 + K_FINE_STEP * f64::from(i)))
            .collect();
        best = better(best, best_of(fine));
    }
    let Some((_, ratio, walls, e, path)) = best else {
        return Err(ManhattanError::NoLayout {
            reason: format!(
                "the {} horizontal line segments do not close into a room around the camera",
                bounds.len(),
            ),
        });
    };
    let (ratio_support, measured) = match ceiling_ratio(&bounds) {
        Some((k, support)) if (k / ratio).ln().abs() < 0.05 => (support, true),
        _ => (0.0, false),
    };
    let polygon = path::polygon(&walls, &path);
    let (corners, guessed) = (polygon.corners, polygon.hidden);
    let backed = (0..BINS).filter(|&j| e[path[j].0][j] > 0.0).count();
    let mut walls_m: Vec<Vec2> = corners
        .iter()
        .map(|p| Vec2::new((p.x * h) as f32, (p.y * h) as f32))
        .collect();
    let mut guessed_walls = guessed;
    if Layout::signed_area(&walls_m) < 0.0 {
        walls_m.reverse();
        // Wall i (corner i → i+1) becomes wall n−2−i after reversing the corner order.
        let n = walls_m.len();
        guessed_walls = guessed_walls.iter().map(|&i| (2 * n - 2 - i) % n).collect();
    }
    guessed_walls.sort_unstable();
    let layout = Layout {
        floor_y: -h as f32,
        ceiling_y: (ratio * h) as f32,
        walls: walls_m,
        openings: Vec::new(),
        manhattan: true,
        guessed_walls,
    };
    Ok(GeometricLayout {
        layout,
        evidence: LayoutEvidence {
            floor_segments: bounds.iter().filter(|b| b.floor).count(),
            ceiling_segments: bounds.iter().filter(|b| !b.floor).count(),
            ceiling_ratio: ratio,
            ratio_support_rad: ratio_support,
            ratio_measured: measured,
            candidate_walls: walls.len(),
            backed_share: backed as f64 / BINS as f64,
            corners: polygon.corners_seen,
            occlusions: polygon.occlusions,
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lines::{GreyPano, LineOptions, detect};
    use crate::metrics::iou_2d;
    use glam::DMat3;

    fn estimate(corners: &[(f64, f64)], floor_y: f64, ceiling_y: f64) -> GeometricLayout {
        let grey = crate::tests::room_grey(1024, corners, floor_y, ceiling_y, DMat3::IDENTITY);
        let pano = GreyPano {
            known: pano::Plane::filled(1024, 512, 1.0),
            grey,
        };
        let segments = detect(&pano, &LineOptions::default());
        estimate_layout(
            &segments,
            &GeometricOptions {
                camera_height_m: -floor_y,
            },
        )
        .unwrap()
    }

    fn polygon(corners: &[(f64, f64)]) -> Vec<Vec2> {
        corners
            .iter()
            .map(|&(x, z)| Vec2::new(x as f32, z as f32))
            .collect()
    }

    #[test]
    fn box_room_layout_is_exact() {
        let corners = [(-2.0, 2.5), (3.0, 2.5), (3.0, -1.5), (-2.0, -1.5)];
        let g = estimate(&corners, -1.5, 1.2);
        let iou = iou_2d(&g.layout.walls, &polygon(&corners));
        assert!(iou > 0.98, "IoU {iou}: {g:?}");
        assert_eq!(g.layout.walls.len(), 4, "{g:?}");
        assert!((g.layout.ceiling_y - 1.2).abs() < 0.03, "{g:?}");
        assert!(g.evidence.ratio_measured);
        assert!(Layout::signed_area(&g.layout.walls) > 0.0);
    }

    /// An L-shaped room whose far arm is partly hidden: six walls, one of them behind a corner.
    #[test]
    fn l_shaped_room_layout() {
        let corners = [
            (-2.0, 3.0),
            (1.5, 3.0),
            (1.5, 0.8),
            (4.0, 0.8),
            (4.0, -2.0),
            (-2.0, -2.0),
        ];
        let g = estimate(&corners, -1.6, 1.1);
        let iou = iou_2d(&g.layout.walls, &polygon(&corners));
        assert!(iou > 0.95, "IoU {iou}: {g:?}");
        assert_eq!(g.layout.walls.len(), 6, "{g:?}");
    }

    #[test]
    fn no_segments_no_layout() {
        let err = estimate_layout(&[], &GeometricOptions::default()).unwrap_err();
        assert!(err.to_string().contains("do not close"), "{err}");
        let err = estimate_layout(
            &[],
            &GeometricOptions {
                camera_height_m: f64::NAN,
            },
        )
        .unwrap_err();
        assert!(matches!(err, ManhattanError::BadCameraHeight { .. }));
    }
}
