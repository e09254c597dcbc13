//! The floor and the ceiling: a robust height of the pixels of one class, and its tilt.

use glam::DVec3;
use pano::{Plane, nyu40};

use rayon::prelude::*;

use super::{Rays, point};
use crate::error::RoomError;

/// Fewest floor or ceiling pixels a plane is fitted to: below this a few mislabelled pixels
/// would decide the height.
pub(super) const MIN_PLANE_PIXELS: usize = 50;
/// Tukey's biweight constant (95 % efficiency under Gaussian noise).
pub(super) const TUKEY_C: f64 = 4.685;
/// MAD to standard deviation under Gaussian noise.
pub(super) const MAD_TO_SIGMA: f64 = 1.4826;

/// A horizontal plane fitted to one class.
#[derive(Debug)]
pub(super) struct Level {
    pub(super) height: f64,
    pub(super) tilt_deg: f64,
}

pub(super) fn fit_level(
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
pub(super) fn median(values: &mut [f64]) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    let mid = values.len() / 2;
    let (_, m, _) = values.select_nth_unstable_by(mid, f64::total_cmp);
    *m
}

/// The angle (degrees) between +Y and the normal of the least-squares plane
/// `y = a x + b z + c` through `points`; 0 when the points do not span a plane.
pub(super) fn plane_tilt_deg(points: &[DVec3]) -> f64 {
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
