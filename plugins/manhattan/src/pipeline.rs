//! What `vispi infer` and the editor's inference do to a photo around the network: pad it to
//! 2:1, align it (or take it as it is), estimate its layout from lines, and afterwards snap the
//! network's depth to the layout's planes where they agree and forget what the padding hid.

use std::time::Instant;

use pano::{Bundle, Plane};

use crate::combine::{self, Agreement};
use crate::{Aligned, GeometricLayout, GeometricOptions, ManhattanError, Padded};

/// How to prepare a photo.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PrepareOptions {
    /// Turn the photo upright (false: take its own frame).
    pub align: bool,
    /// A photo whose lines show no room frame fails (true) or is taken as it is (false).
    pub require_frame: bool,
    pub camera_height_m: f64,
}

/// The aligned photo, its layout from lines (or why there is none) and what they took.
#[derive(Debug)]
pub struct Prepared {
    pub padded: Padded,
    pub aligned: Aligned,
    pub layout: Result<GeometricLayout, ManhattanError>,
    /// Why the photo was taken as it is although alignment was asked for.
    pub not_aligned: Option<ManhattanError>,
    pub align_seconds: f64,
    pub layout_seconds: f64,
}

impl Prepared {
    /// Whether the prepared photo is the photo as it was read: not padded, not turned (so a
    /// bundle may keep the original file byte for byte).
    pub fn unchanged(&self) -> bool {
        self.padded.padded_rows == [0, 0]
            && self.aligned.frame.pano_from_room == glam::DMat3::IDENTITY
    }
}

/// Pads, aligns and lays out `rgb`. Fails on a photo that is not 360° wide, on a bad camera
/// height, and (with `require_frame`) on one whose lines show no room.
pub fn prepare(rgb: Plane<[u8; 3]>, options: &PrepareOptions) -> Result<Prepared, ManhattanError> {
    let started = Instant::now();
    let padded = crate::pad(rgb)?;
    let (aligned, not_aligned) = if options.align {
        match crate::align(&padded) {
            Ok(aligned) => (aligned, None),
            Err(e @ ManhattanError::NoFrame { .. }) if !options.require_frame => {
                (crate::as_is(&padded), Some(e))
            }
            Err(e) => return Err(e),
        }
    } else {
        (crate::as_is(&padded), None)
    };
    let align_seconds = started.elapsed().as_secs_f64();
    let started = Instant::now();
    let layout = crate::estimate_layout(
        &aligned.segments,
        &GeometricOptions {
            camera_height_m: options.camera_height_m,
        },
    );
    if let Err(e @ ManhattanError::BadCameraHeight { .. }) = layout {
        return Err(e);
    }
    Ok(Prepared {
        padded,
        aligned,
        layout,
        not_aligned,
        align_seconds,
        layout_seconds: started.elapsed().as_secs_f64(),
    })
}

/// The network's bundle of a prepared photo made whole: pixels the photo did not cover lose
/// their depth, labels and clutter; with `planes`, the depth and normals snap to the layout's
/// planes where they agree ([`combine::constrain`]), and the agreement is returned.
pub fn finish(bundle: &mut Bundle, prepared: &Prepared, planes: bool) -> Option<Agreement> {
    let known = &prepared.aligned.known;
    for labels in [bundle.semantic.as_mut(), bundle.mask.as_mut()]
        .into_iter()
        .flatten()
    {
        for (l, k) in labels.data_mut().iter_mut().zip(known.data()) {
            if !k {
                *l = 0;
            }
        }
    }
    let depth = bundle.depth_m.as_mut()?;
    match &prepared.layout {
        Ok(g) if planes => {
            let planar = room::planar::planar_signals(&g.layout, depth.width());
            Some(combine::constrain(
                depth,
                bundle.normal.as_mut(),
                &planar,
                known,
            ))
        }
        _ => {
            for (d, k) in depth.data_mut().iter_mut().zip(known.data()) {
                if !k {
                    *d = 0.0;
                }
            }
            None
        }
    }
}
