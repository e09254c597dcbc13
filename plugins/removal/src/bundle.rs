//! A bundle's removal redone from its folder: what `vispi empty` does, and what a scene that
//! references its own mask asks for when it opens.
//!
//! The network's suggestion is the bundle's `network-mask.png` (kept by `vispi infer` and by
//! the first `vispi empty`, so that a second run starts again from it) or else its `mask.png`;
//! the room's planes are the layout `vispi room` would draw (`manhattan::choose::planar_layout`,
//! with the folder's `geometric-layout.ron`); the shadows are lifted with the bundle's albedo and
//! shading when it has them.

use std::path::{Path, PathBuf};

use pano::{Bundle, Plane, Signal};
use room::Layout;

use crate::RemovalError;
use crate::mask::{self, MaskMode};
use crate::planes::{CanvasPictures, EmptyRoom, Removal, RemovalOptions, RemovalReport, remove};

/// The network's own clutter mask, kept beside the mask a removal used (`mask.png`).
pub const NETWORK_MASK_FILE: &str = "network-mask.png";
/// What a removal did ([`crate::RemovalReport`]).
pub const REPORT_FILE: &str = "removal-report.json";
/// The width of the shipped model's input, pixels: the network's mask is good to one of these
/// when the bundle's `infer-report.json` does not say which model made it.
pub const DEFAULT_MODEL_WIDTH: u32 = 256;
/// The signals a removal reads besides `rgb.png`, when the bundle has them.
pub const WANTED: [Signal; 6] = [
    Signal::Depth,
    Signal::Semantic,
    Signal::Normal,
    Signal::Mask,
    Signal::Albedo,
    Signal::Shading,
];

/// The user's say: a mask file, and whether it adds to the network's or replaces it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UserMask {
    pub path: PathBuf,
    pub mode: MaskMode,
}

/// A removal redone (its empty room and the mask it used are in the bundle now): what it did,
/// its canvases when they were asked for, and the network's suggestion it started from.
#[derive(Debug)]
pub struct Redone {
    pub report: RemovalReport,
    pub canvases: Vec<CanvasPictures>,
    pub network: Option<Plane<u8>>,
}

/// Redoes the removal of `bundle`, loaded from folder `dir` (with [`WANTED`]): the network's
/// mask united with or replaced by `user`'s, filled on the room's planes. Replaces the bundle's
/// `empty` and `mask` (the mask used, 0 or 255). Fails on a bad user mask, on a bundle without a
/// photo, and when nothing says what goes.
pub fn redo(
    dir: &Path,
    bundle: &mut Bundle,
    user: Option<&UserMask>,
    options: &RemovalOptions,
) -> Result<Redone, RemovalError> {
    let (w, h) = bundle
        .rgb
        .as_ref()
        .map(Plane::size)
        .ok_or_else(|| RemovalError::NoPhoto {
            path: dir.join("rgb.png"),
        })?;
    let network = network_suggestion(dir, bundle)?;
    let user_mask = user
        .map(|u| mask::read_user_mask(&u.path, w, h))
        .transpose()?;
    let geometric_path = dir.join(room::build::GEOMETRIC_LAYOUT_FILE);
    let geometric = if geometric_path.exists() {
        Some(room::build::read_layout(&geometric_path)?)
    } else {
        None
    };
    let masks = Masks {
        network: network.as_ref(),
        user: user_mask.as_ref(),
        mode: user.map_or(MaskMode::Add, |u| u.mode),
        model_width: model_width(dir).unwrap_or(DEFAULT_MODEL_WIDTH),
    };
    let (report, canvases) =
        empty(bundle, &masks, geometric.as_ref(), options).ok_or_else(|| RemovalError::NoMask {
            path: dir.join("mask.png"),
        })?;
    Ok(Redone {
        report,
        canvases,
        network,
    })
}

/// The network's suggestion for the bundle loaded from `dir`: its `network-mask.png`, else its
/// mask (clutter probability × 255).
pub fn network_suggestion(dir: &Path, bundle: &Bundle) -> Result<Option<Plane<u8>>, RemovalError> {
    let kept = dir.join(NETWORK_MASK_FILE);
    if kept.exists() {
        return Ok(Some(pano::image_io::read_gray8(
            &kept,
            "clutter probability × 255",
        )?));
    }
    Ok(bundle.mask.clone())
}

/// What a removal of the bundle loaded from `dir` with `user`'s mask takes away, at the photo's
/// size, before the user's marks grow (they grow when the mask is used): where a mask drawn by
/// hand starts, so that drawing on it and using it as the only mask takes away the same. `None`
/// when the bundle has no photo or nothing says what goes.
pub fn what_goes(
    dir: &Path,
    bundle: &Bundle,
    user: Option<&UserMask>,
) -> Result<Option<Plane<bool>>, RemovalError> {
    let Some((w, h)) = bundle.rgb.as_ref().map(Plane::size) else {
        return Ok(None);
    };
    let network = network_suggestion(dir, bundle)?;
    let user_mask = user
        .map(|u| mask::read_user_mask(&u.path, w, h))
        .transpose()?;
    let model = model_width(dir).unwrap_or(DEFAULT_MODEL_WIDTH);
    let (grow_network, _) = mask::grow_radii(w, Some(model));
    let mode = user.map_or(MaskMode::Add, |u| u.mode);
    Ok(mask::combine(
        network.as_ref(),
        user_mask.as_ref(),
        mode,
        grow_network,
        0,
    ))
}

/// What goes, for [`empty`]: the network's clutter probability (× 255) and the user's marks
/// (a share of each pixel, at the photo's size), combined by `mode`; the network's mask is good
/// to one pixel of a model `model_width` wide.
#[derive(Clone, Copy, Debug)]
pub struct Masks<'a> {
    pub network: Option<&'a Plane<u8>>,
    pub user: Option<&'a Plane<f32>>,
    pub mode: MaskMode,
    pub model_width: u32,
}

/// Empties `bundle` (in memory) of what `masks` mark: on the planes of the layout `vispi room`
/// would draw (`manhattan::choose::planar_layout`, with the photo's lines' `geometric` layout),
/// the shadows lifted with the bundle's albedo and shading when it has them. Replaces the
/// bundle's `empty` and `mask` (the mask used, 0 or 255) and returns what the removal did;
/// `None`, changing nothing, when the bundle has no photo or no mask says what goes.
pub fn empty(
    bundle: &mut Bundle,
    masks: &Masks,
    geometric: Option<&Layout>,
    options: &RemovalOptions,
) -> Option<(RemovalReport, Vec<CanvasPictures>)> {
    let width = bundle.rgb.as_ref()?.width();
    let (grow_network, grow_user) = mask::grow_radii(width, Some(masks.model_width));
    let used = mask::combine(
        masks.network,
        masks.user,
        masks.mode,
        grow_network,
        grow_user,
    )?;
    // The mask is the bundle's before its layout is chosen: the room is fitted without what
    // the mask marks (`room::layout::labels_without`), here as `room::build_room` will, so the
    // planes the fill paints are the room's.
    bundle.mask = Some(used.map(|&m| if m { 255 } else { 0 }));
    let layout = manhattan::choose::planar_layout(bundle, geometric);
    let rgb = bundle.rgb.as_ref()?;
    let empty_room = match (&bundle.albedo, &bundle.shading) {
        (Some(albedo), Some(shading)) => Some(EmptyRoom { albedo, shading }),
        _ => None,
    };
    let Removal {
        empty,
        report,
        canvases,
    } = remove(
        rgb,
        &used,
        bundle.semantic.as_ref(),
        layout.as_ref(),
        empty_room,
        options,
    );
    bundle.empty = Some(empty);
    Some((report, canvases))
}

/// `error` as the bundle format's error, for a bundle load that it fails: its own when it is
/// one, else an invalid `mask` naming what was wrong.
pub fn as_pano_error(error: RemovalError, mask: &Path) -> pano::PanoError {
    match error {
        RemovalError::Pano(e) => e,
        other => pano::PanoError::Invalid {
            path: mask.to_owned(),
            reason: other.to_string(),
        },
    }
}

/// The model's input width, from the bundle's `infer-report.json`.
fn model_width(dir: &Path) -> Option<u32> {
    let text = std::fs::read_to_string(dir.join("infer-report.json")).ok()?;
    let report: serde_json::Value = serde_json::from_str(&text).ok()?;
    report["model_resolution"][0].as_u64().map(|w| w as u32)
}
