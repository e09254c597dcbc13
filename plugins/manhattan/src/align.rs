//! Upright and yaw alignment: the panorama turned so that the room's vertical is the image's up
//! and its walls face the axes, what layout datasets call "aligned" (the floor–wall boundary of
//! each wall is then one horizontal curve, and a wall's plane is `x = c` or `z = c`).
//!
//! Partial panoramas, such as a phone's 360° sweep that misses the poles, are wider than 2:1:
//! they are padded above and below, centred on the horizon, to 2:1, and the padded rows are
//! unknown pixels. Unknown pixels stay unknown after the rotation ([`Aligned::known`]).

use glam::{DMat3, DVec3};
use pano::equirect::sample_dir;
use pano::{Equirect, Plane};
use rayon::prelude::*;
use serde::Serialize;

use crate::ManhattanError;
use crate::frame::{self, ManhattanFrame};
use crate::lines::{self, GreyPano, LineOptions, Segment};

/// A photo made 2:1, with which pixels were photographed.
#[derive(Clone, Debug)]
pub struct Padded {
    pub rgb: Plane<[u8; 3]>,
    /// 1 where photographed, 0 in padding.
    pub known: Plane<f32>,
    /// Rows added above and below.
    pub padded_rows: [u32; 2],
}

/// Pads a photo wider than 2:1 to 2:1 (rows centred on the horizon); a 2:1 photo passes
/// unchanged. A photo narrower than 2:1 does not go all the way round and is refused.
pub fn pad(rgb: Plane<[u8; 3]>) -> Result<Padded, ManhattanError> {
    let (w, h) = rgb.size();
    if w < 2 || h == 0 || w % 2 != 0 || w < 2 * h {
        return Err(ManhattanError::NotPanorama {
            width: w,
            height: h,
        });
    }
    let full = w / 2;
    if full == h {
        return Ok(Padded {
            known: Plane::filled(w, h, 1.0),
            rgb,
            padded_rows: [0, 0],
        });
    }
    let top = (full - h) / 2;
    let bottom = full - h - top;
    let inside = |y: u32| y >= top && y < top + h;
    Ok(Padded {
        rgb: Plane::from_fn(w, full, |x, y| {
            if inside(y) {
                rgb.get(x, y - top)
            } else {
                [0, 0, 0]
            }
        }),
        known: Plane::from_fn(w, full, |_, y| if inside(y) { 1.0 } else { 0.0 }),
        padded_rows: [top, bottom],
    })
}

/// The aligned photo and what alignment found.
#[derive(Clone, Debug)]
pub struct Aligned {
    pub rgb: Plane<[u8; 3]>,
    /// Whether each aligned pixel was photographed.
    pub known: Plane<bool>,
    pub frame: ManhattanFrame,
    /// The segments, in the aligned (room) frame.
    pub segments: Vec<Segment>,
}

/// What `vispi align` and `vispi infer` record about an alignment.
#[derive(Clone, Debug, Serialize)]
pub struct AlignReport {
    /// `pano_from_room`, row by row: a direction `d` of the aligned panorama is `M d` in the
    /// photo.
    pub pano_from_room: [[f64; 3]; 3],
    pub tilt_deg: f64,
    pub yaw_deg: f64,
    pub segments: usize,
    pub support_rad: [f64; 3],
    pub inlier_share: f64,
    pub rms_deg: f64,
    pub padded_rows: [u32; 2],
    pub unknown_pixels: usize,
}

impl AlignReport {
    pub fn new(aligned: &Aligned, padded_rows: [u32; 2]) -> AlignReport {
        let m = aligned.frame.pano_from_room.transpose().to_cols_array_2d();
        AlignReport {
            pano_from_room: m,
            tilt_deg: aligned.frame.tilt_deg(),
            yaw_deg: aligned.frame.yaw_deg(),
            segments: aligned.segments.len(),
            support_rad: aligned.frame.support_rad,
            inlier_share: aligned.frame.inlier_share,
            rms_deg: aligned.frame.rms_deg,
            padded_rows,
            unknown_pixels: aligned.known.data().iter().filter(|k| !**k).count(),
        }
    }
}

/// The segments of a (padded) photo in its own frame.
fn segments(padded: &Padded) -> Vec<Segment> {
    let grey = GreyPano::new(&padded.rgb, padded.known.clone());
    lines::detect(&grey, &LineOptions::default())
}

/// Finds the room's frame in a (padded) photo and turns the photo into it.
pub fn align(padded: &Padded) -> Result<Aligned, ManhattanError> {
    let segments = segments(padded);
    let frame =
        frame::estimate(&segments).map_err(|e| ManhattanError::NoFrame { reason: e.reason })?;
    let room_from_pano = frame.pano_from_room.transpose();
    let (rgb, known) = rotate(&padded.rgb, &padded.known, frame.pano_from_room);
    Ok(Aligned {
        rgb,
        known,
        frame,
        segments: segments.iter().map(|s| s.rotated(room_from_pano)).collect(),
    })
}

/// The photo taken as already aligned (`--no-align`): its segments, and how well its own axes
/// fit them.
pub fn as_is(padded: &Padded) -> Aligned {
    let segments = segments(padded);
    Aligned {
        rgb: padded.rgb.clone(),
        known: padded.known.map(|k| lines::is_known(*k)),
        frame: frame::measure(&segments, DMat3::IDENTITY),
        segments,
    }
}

/// The photo seen in the room's frame: aligned pixel `d` samples the photo at
/// `pano_from_room · d` (bilinear). A pixel is known when every photo pixel it blends is.
pub fn rotate(
    rgb: &Plane<[u8; 3]>,
    known: &Plane<f32>,
    pano_from_room: DMat3,
) -> (Plane<[u8; 3]>, Plane<bool>) {
    let (w, h) = rgb.size();
    let eq = Equirect {
        width: w,
        height: h,
    };
    let channels: [Plane<f32>; 3] = [0, 1, 2].map(|c| rgb.map(|p| f32::from(p[c])));
    let channels = &channels;
    let pixels: Vec<([u8; 3], bool)> = (0..h)
        .into_par_iter()
        .flat_map_iter(|y| {
            (0..w).map(move |x| {
                let d: DVec3 = pano_from_room * eq.dir_from_pixel_f64(x, y);
                if lines::is_known(sample_dir(known, d)) {
                    let colour = channels
                        .each_ref()
                        .map(|p| sample_dir(p, d).round().clamp(0.0, 255.0) as u8);
                    (colour, true)
                } else {
                    ([0; 3], false)
                }
            })
        })
        .collect();
    let at = |x: u32, y: u32| pixels[(y * w + x) as usize];
    (
        Plane::from_fn(w, h, |x, y| at(x, y).0),
        Plane::from_fn(w, h, |x, y| at(x, y).1),
    )
}
