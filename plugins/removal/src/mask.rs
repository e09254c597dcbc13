//! What goes: the network's clutter mask as a suggestion, the user's own mask, and their union.
//!
//! A user's mask is any image of the photo's aspect (white, ≥ 128 in any channel, = remove; the
//! format PanoDR's masks use), resampled to the photo. Both masks are grown a little before the
//! fill: an object's silhouette blends into the room over a pixel or two, and the network's mask
//! is upsampled from the model's resolution, so its border is only good to one model pixel.

use std::path::Path;

use pano::Plane;
use serde::Serialize;

use crate::RemovalError;

/// How the user's mask and the network's combine.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum MaskMode {
    /// Only what the user marked goes.
    Replace,
    /// What the user marked goes, and what the network found.
    #[default]
    Add,
}

/// Relative difference of aspect ratio a user's mask may have from the photo's (a mask drawn on
/// a 2:1 export with an odd height, say).
pub const ASPECT_TOLERANCE: f64 = 0.01;

/// Reads the user's mask at `path` and resamples it (bilinear) to `width × height`: the share of
/// each pixel that is marked, in [0, 1]. Refuses a mask of another aspect, one that marks
/// nothing, and one that marks everything.
pub fn read_user_mask(path: &Path, width: u32, height: u32) -> Result<Plane<f32>, RemovalError> {
    let image = pano::image_io::read_rgb8(path)?;
    let (mw, mh) = image.size();
    let expected = f64::from(width) / f64::from(height.max(1));
    let found = f64::from(mw) / f64::from(mh.max(1));
    if ((found - expected) / expected).abs() > ASPECT_TOLERANCE {
        return Err(RemovalError::MaskAspect {
            path: path.to_owned(),
            width: mw,
            height: mh,
            found,
            expected,
            photo_width: width,
            photo_height: height,
        });
    }
    let marked = image.map(|p| u8::from(p.iter().any(|&c| c >= 128)));
    let count = marked.data().iter().filter(|&&m| m == 1).count();
    if count == 0 {
        return Err(RemovalError::MaskEmpty {
            path: path.to_owned(),
        });
    }
    if count == marked.data().len() {
        return Err(RemovalError::MaskFull {
            path: path.to_owned(),
        });
    }
    let value = image.map(|p| f32::from(*p.iter().max().unwrap_or(&0)) / 255.0);
    Ok(resample(&value, width, height))
}

/// `plane` resampled bilinearly to `width × height` (pixel centres aligned, edges clamped);
/// when shrinking, each output pixel is first the mean of the input pixels it covers.
pub fn resample(plane: &Plane<f32>, width: u32, height: u32) -> Plane<f32> {
    let (sw, sh) = plane.size();
    if (sw, sh) == (width, height) {
        return plane.clone();
    }
    let (fx, fy) = (
        f64::from(sw) / f64::from(width),
        f64::from(sh) / f64::from(height),
    );
    Plane::from_fn(width, height, |x, y| {
        if fx > 1.0 || fy > 1.0 {
            // Area mean over the covered input pixels.
            let x0 = (f64::from(x) * fx) as u32;
            let x1 = ((f64::from(x + 1) * fx).ceil() as u32).clamp(x0 + 1, sw);
            let y0 = (f64::from(y) * fy) as u32;
            let y1 = ((f64::from(y + 1) * fy).ceil() as u32).clamp(y0 + 1, sh);
            let mut sum = 0.0;
            for yy in y0..y1.min(sh) {
                for xx in x0..x1 {
                    sum += plane.get(xx, yy);
                }
            }
            return sum / ((x1 - x0) * (y1.min(sh) - y0).max(1)) as f32;
        }
        let px = ((f64::from(x) + 0.5) * fx - 0.5).clamp(0.0, f64::from(sw - 1));
        let py = ((f64::from(y) + 0.5) * fy - 0.5).clamp(0.0, f64::from(sh - 1));
        let (x0, y0) = (px.floor() as u32, py.floor() as u32);
        let (x1, y1) = ((x0 + 1).min(sw - 1), (y0 + 1).min(sh - 1));
        let (tx, ty) = ((px - f64::from(x0)) as f32, (py - f64::from(y0)) as f32);
        let top = plane.get(x0, y0) * (1.0 - tx) + plane.get(x1, y0) * tx;
        let bottom = plane.get(x0, y1) * (1.0 - tx) + plane.get(x1, y1) * tx;
        top * (1.0 - ty) + bottom * ty
    })
}

/// The pixels that go: the user's marks (a share of at least one half) grown by
/// `user_grow_px`, and, unless `mode` replaces it, the network's clutter (probability at least
/// one half) grown by `network_grow_px`. `None` when neither mask is given.
pub fn combine(
    network: Option<&Plane<u8>>,
    user: Option<&Plane<f32>>,
    mode: MaskMode,
    network_grow_px: u32,
    user_grow_px: u32,
) -> Option<Plane<bool>> {
    let user = user.map(|u| grow(&u.map(|&v| v >= 0.5), user_grow_px));
    let network = match (mode, &user) {
        (MaskMode::Replace, Some(_)) => None,
        _ => network.map(|n| grow(&n.map(|&p| p >= 128), network_grow_px)),
    };
    match (network, user) {
        (Some(n), Some(u)) => Some(Plane::from_fn(n.width(), n.height(), |x, y| {
            n.get(x, y) || u.get(x, y)
        })),
        (Some(m), None) | (None, Some(m)) => Some(m),
        (None, None) => None,
    }
}

/// The network's mask grows by one of the model's pixels (`photo_width / model_width`); the
/// user's by a thousandth of the photo's width, at least one pixel.
pub fn grow_radii(photo_width: u32, model_width: Option<u32>) -> (u32, u32) {
    let network = model_width.map_or(0, |m| 2 * photo_width.div_ceil(m.max(1)));
    (network, (photo_width / 1000).max(1))
}

/// `mask` dilated by a square of half-side `radius` (wrapping in longitude).
pub fn grow(mask: &Plane<bool>, radius: u32) -> Plane<bool> {
    if radius == 0 {
        return mask.clone();
    }
    let (w, h) = mask.size();
    let r = radius as i64;
    // Rows, then columns: a square is the product of two segments.
    let rows = Plane::from_fn(w, h, |x, y| {
        (-r..=r).any(|d| mask.get((i64::from(x) + d).rem_euclid(i64::from(w)) as u32, y))
    });
    Plane::from_fn(w, h, |x, y| {
        let y0 = (i64::from(y) - r).max(0) as u32;
        let y1 = (i64::from(y) + r).min(i64::from(h) - 1) as u32;
        (y0..=y1).any(|yy| rows.get(x, yy))
    })
}

/// Share of the pixels marked.
pub fn share(mask: &Plane<bool>) -> f64 {
    mask.data().iter().filter(|&&m| m).count() as f64 / mask.data().len().max(1) as f64
}
