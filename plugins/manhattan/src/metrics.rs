//! How layouts are compared, as layout papers do: floor-plan 2D IoU, 3D IoU of the room
//! volumes, and the corner error in pixels of the panorama.
//!
//! IoU is computed exactly per scan line (the polygons' crossings of each of 4096 horizontal
//! lines give the intervals inside each polygon, whose intersection and union are summed), so it
//! holds for the non-convex rooms (L, T, U shapes) that real layouts are.

use glam::{DMat3, DVec2, DVec3, Vec2};
use pano::Equirect;
use room::Layout;
use serde::Serialize;

/// Scan lines across the polygons' common height.
const SCAN_LINES: usize = 4096;

/// Intervals of x inside a polygon along the line z = `z` (even–odd rule).
fn intervals(poly: &[DVec2], z: f64) -> Vec<(f64, f64)> {
    let n = poly.len();
    let mut xs: Vec<f64> = (0..n)
        .filter_map(|i| {
            let (a, b) = (poly[i], poly[(i + 1) % n]);
            // Half-open in z so a vertex on the line counts once.
            ((a.y <= z) != (b.y <= z)).then(|| a.x + (z - a.y) / (b.y - a.y) * (b.x - a.x))
        })
        .collect();
    xs.sort_by(f64::total_cmp);
    xs.chunks_exact(2).map(|p| (p[0], p[1])).collect()
}

fn length(iv: &[(f64, f64)]) -> f64 {
    iv.iter().map(|(a, b)| b - a).sum()
}

fn intersect(a: &[(f64, f64)], b: &[(f64, f64)]) -> f64 {
    let mut total = 0.0;
    for &(a0, a1) in a {
        for &(b0, b1) in b {
            total += (a1.min(b1) - a0.max(b0)).max(0.0);
        }
    }
    total
}

/// Areas of two polygons and of their intersection, m².
pub fn areas(a: &[Vec2], b: &[Vec2]) -> (f64, f64, f64) {
    let a: Vec<DVec2> = a.iter().map(|p| p.as_dvec2()).collect();
    let b: Vec<DVec2> = b.iter().map(|p| p.as_dvec2()).collect();
    if a.len() < 3 || b.len() < 3 {
        return (0.0, 0.0, 0.0);
    }
    let (lo, hi) = a
        .iter()
        .chain(&b)
        .fold((f64::MAX, f64::MIN), |(lo, hi), p| {
            (lo.min(p.y), hi.max(p.y))
        });
    let dz = (hi - lo) / SCAN_LINES as f64;
    let (mut area_a, mut area_b, mut inter) = (0.0, 0.0, 0.0);
    for i in 0..SCAN_LINES {
        let z = lo + (i as f64 + 0.5) * dz;
        let (ia, ib) = (intervals(&a, z), intervals(&b, z));
        area_a += length(&ia) * dz;
        area_b += length(&ib) * dz;
        inter += intersect(&ia, &ib) * dz;
    }
    (area_a, area_b, inter)
}

/// Floor-plan IoU of two polygons (0 when either is degenerate).
pub fn iou_2d(a: &[Vec2], b: &[Vec2]) -> f64 {
    let (aa, ab, i) = areas(a, b);
    let union = aa + ab - i;
    if union > 0.0 { i / union } else { 0.0 }
}

/// IoU of two rooms as volumes: floor plans extruded from floor to ceiling.
pub fn iou_3d(a: &Layout, b: &Layout) -> f64 {
    let (aa, ab, i) = areas(&a.walls, &b.walls);
    let ha = f64::from(a.ceiling_y - a.floor_y).max(0.0);
    let hb = f64::from(b.ceiling_y - b.floor_y).max(0.0);
    let overlap = f64::from(a.ceiling_y.min(b.ceiling_y) - a.floor_y.max(b.floor_y)).max(0.0);
    let inter = i * overlap;
    let union = aa * ha + ab * hb - inter;
    if union > 0.0 { inter / union } else { 0.0 }
}

/// A layout corner seen in a panorama: where its floor and ceiling ends are, pixels.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct CornerPx {
    pub floor: [f64; 2],
    pub ceiling: [f64; 2],
}

/// The corners of a layout as pixels of a `width`-wide panorama, the layout seen through
/// `pano_from_room` (the identity for a layout in the photo's own frame).
pub fn corners_px(layout: &Layout, pano_from_room: DMat3, width: u32) -> Vec<CornerPx> {
    let eq = Equirect {
        width,
        height: width / 2,
    };
    let px = |c: Vec2, y: f32| {
        let d = pano_from_room * DVec3::new(f64::from(c.x), f64::from(y), f64::from(c.y));
        let (x, y) = eq.continuous_from_dir(d);
        [x, y]
    };
    layout
        .walls
        .iter()
        .map(|&c| CornerPx {
            floor: px(c, layout.floor_y),
            ceiling: px(c, layout.ceiling_y),
        })
        .collect()
}

/// The corner error: for each true corner, the pixel distance of its floor and ceiling ends to
/// those of the nearest estimated corner (columns wrap), averaged over both ends and all true
/// corners. `None` when either list is empty.
pub fn corner_error_px(truth: &[CornerPx], estimate: &[CornerPx], width: u32) -> Option<f64> {
    if truth.is_empty() || estimate.is_empty() {
        return None;
    }
    let w = f64::from(width);
    let dist = |a: [f64; 2], b: [f64; 2]| {
        let dx = (a[0] - b[0]).rem_euclid(w);
        dx.min(w - dx).hypot(a[1] - b[1])
    };
    let total: f64 = truth
        .iter()
        .map(|t| {
            estimate
                .iter()
                .map(|e| 0.5 * (dist(t.floor, e.floor) + dist(t.ceiling, e.ceiling)))
                .fold(f64::MAX, f64::min)
        })
        .sum();
    Some(total / truth.len() as f64)
}

/// How an estimated layout compares with the truth.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Comparison {
    pub iou_2d: f64,
    pub iou_3d: f64,
    /// Mean over the true corners, pixels of the `width`-wide panorama; `None` without corners.
    pub corner_error_px: Option<f64>,
    pub corners: usize,
    pub true_corners: usize,
}

/// Compares `estimate`, a layout in the aligned frame of a photo (`pano_from_room` from its
/// alignment), with `truth`, a layout in the photo's own frame, at the photo's `width`.
pub fn compare(estimate: &Layout, truth: &Layout, pano_from_room: DMat3, width: u32) -> Comparison {
    let estimate_px = corners_px(estimate, pano_from_room, width);
    // The plan turned into the photo's frame (the tilt is below a degree for a photo that
    // needed none, and IoU is a floor-plan measure).
    let plan: Vec<Vec2> = estimate
        .walls
        .iter()
        .map(|&c| {
            let p = pano_from_room * DVec3::new(f64::from(c.x), 0.0, f64::from(c.y));
            Vec2::new(p.x as f32, p.z as f32)
        })
        .collect();
    let turned = Layout {
        walls: plan,
        ..estimate.clone()
    };
    let truth_px = corners_px(truth, DMat3::IDENTITY, width);
    Comparison {
        iou_2d: iou_2d(&turned.walls, &truth.walls),
        iou_3d: iou_3d(&turned, truth),
        corner_error_px: corner_error_px(&truth_px, &estimate_px, width),
        corners: estimate.walls.len(),
        true_corners: truth.walls.len(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(x0: f32, z0: f32, side: f32) -> Vec<Vec2> {
        vec![
            Vec2::new(x0, z0),
            Vec2::new(x0 + side, z0),
            Vec2::new(x0 + side, z0 + side),
            Vec2::new(x0, z0 + side),
        ]
    }

    #[test]
    fn iou_of_known_overlaps() {
        let a = square(0.0, 0.0, 2.0);
        assert!((iou_2d(&a, &a) - 1.0).abs() < 1e-9);
        // Shifted by half: intersection 2, union 6.
        let b = square(1.0, 0.0, 2.0);
        assert!(
            (iou_2d(&a, &b) - 1.0 / 3.0).abs() < 1e-3,
            "{}",
            iou_2d(&a, &b)
        );
        assert_eq!(iou_2d(&a, &square(5.0, 5.0, 1.0)), 0.0);
        assert_eq!(iou_2d(&a, &[]), 0.0);
        // An L (a 2×2 square less its 1×1 corner) against the square: 3/4.
        let l = vec![
            Vec2::new(0.0, 0.0),
            Vec2::new(2.0, 0.0),
            Vec2::new(2.0, 1.0),
            Vec2::new(1.0, 1.0),
            Vec2::new(1.0, 2.0),
            Vec2::new(0.0, 2.0),
        ];
        assert!((iou_2d(&a, &l) - 0.75).abs() < 1e-3, "{}", iou_2d(&a, &l));
        // Either winding.
        let mut r = l.clone();
        r.reverse();
        assert!((iou_2d(&a, &r) - 0.75).abs() < 1e-3);
    }

    #[test]
    fn iou_3d_counts_heights() {
        let room = |ceiling: f32| Layout {
            floor_y: -1.5,
            ceiling_y: ceiling,
            walls: square(-1.0, -1.0, 2.0),
            openings: vec![],
            manhattan: true,
            guessed_walls: vec![],
        };
        assert!((iou_3d(&room(1.5), &room(1.5)) - 1.0).abs() < 1e-9);
        // Heights 3 and 2 over the same plan: 2/3.
        assert!((iou_3d(&room(1.5), &room(0.5)) - 2.0 / 3.0).abs() < 1e-3);
    }

    #[test]
    fn corner_error_wraps_columns() {
        let t = [CornerPx {
            floor: [1.0, 300.0],
            ceiling: [1.0, 200.0],
        }];
        let e = [CornerPx {
            floor: [1023.0, 300.0],
            ceiling: [1023.0, 204.0],
        }];
        let err = corner_error_px(&t, &e, 1024).unwrap();
        assert!((err - 0.5 * (2.0 + 20f64.sqrt())).abs() < 1e-9, "{err}");
        assert!(corner_error_px(&t, &[], 1024).is_none());
    }
}
