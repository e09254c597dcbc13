//! Doors and windows: connected regions of the semantic image put on their walls.

use std::collections::VecDeque;
use std::f64::consts::PI;

use glam::{DVec2, DVec3};
use pano::{Plane, nyu40};

use super::{Rays, point};
use crate::layout::{Opening, OpeningKind};

/// Door or window regions smaller than this many pixels are noise, not openings.
pub(super) const MIN_OPENING_PIXELS: usize = 12;
/// The smallest door (width, height) and window, metres: a network's labels on a real photo
/// leave door and window fragments on mirrors, tiles and pictures (LGT-Net's bathroom got 13
/// openings; it has one door).
pub(super) const MIN_DOOR_M: (f32, f32) = (0.5, 1.5);
pub(super) const MIN_WINDOW_M: (f32, f32) = (0.25, 0.25);
/// An opening's points must lie within this distance of its wall's plane, metres.
pub(super) const OPENING_WALL_DISTANCE_M: f64 = 0.2;

/// Door and window regions of `semantic`, each on the wall it lies in.
pub(super) fn find_openings(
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
pub(super) fn place_opening(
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
pub(super) fn opening_is_plausible(o: &Opening) -> bool {
    let (width, height) = match o.kind {
        OpeningKind::Door => MIN_DOOR_M,
        OpeningKind::Window => MIN_WINDOW_M,
    };
    o.along_m[1] - o.along_m[0] >= width && o.top_y - o.bottom_y >= height
}

/// Adds `opening`, joining it to an opening of the same kind on the same wall that it overlaps
/// (a window split by a mullion, a door split by its handle).
pub(super) fn merge_opening(openings: &mut Vec<Opening>, opening: Opening) {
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
