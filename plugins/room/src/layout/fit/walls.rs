//! The wall point and direction of each image column, and the room's Manhattan frame.

use std::f64::consts::FRAC_PI_2;

use glam::{DVec2, Vec3};
use pano::bundle::{depth_is_known, normal_is_known};
use pano::{Plane, nyu40};

use super::levels::median;
use super::{MANHATTAN_TOLERANCE_DEG, Rays};
use rayon::prelude::*;

/// Fewest wall pixels in a column for it to give a wall point.
pub(super) const MIN_COLUMN_PIXELS: usize = 3;

/// The wall seen in one image column.
#[derive(Clone, Copy, Debug)]
pub(super) struct Column {
    /// Horizontal position `(x, z)`.
    pub(super) point: DVec2,
    /// Unit horizontal normal facing the camera.
    pub(super) normal: DVec2,
}

pub(super) fn is_wall_like(label: u8) -> bool {
    matches!(label, nyu40::WALL | nyu40::DOOR | nyu40::WINDOW)
}

/// One wall point per image column (None where the column sees no wall).
pub(super) fn wall_columns(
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
pub(super) struct Frame {
    /// ψ: the X-walls' normals are at angle ψ (mod π/2) in the (x, z) plane, radians.
    pub(super) angle: f64,
    /// Share of the wall length within the Manhattan tolerance.
    pub(super) share: f64,
}

/// The wall length one column covers: its width at its distance, over the cosine of the angle
/// at which its ray meets the wall (capped so grazing walls do not dominate).
pub(super) fn column_weight(c: &Column) -> f64 {
    let range = c.point.length();
    let cos = (c.normal.dot(-c.point) / range.max(1e-9)).abs().max(0.2);
    range / cos
}

pub(super) fn manhattan_frame(columns: &[Option<Column>]) -> Frame {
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
pub(super) fn axis_deviation(normal: DVec2, angle: f64) -> f64 {
    let a = normal.y.atan2(normal.x) - angle;
    let r = a.rem_euclid(FRAC_PI_2);
    r.min(FRAC_PI_2 - r)
}
