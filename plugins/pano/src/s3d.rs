//! Import of Structured3D panorama renderings (Zheng et al., ECCV 2020) into a signal bundle.
//!
//! A room's `panorama/` folder holds `full/` (furnished) and `empty/` renderings, each with
//! `rgb_{raw,cold,warm}light.png`, `depth.png`, `normal.png`, `semantic.png` and `albedo.png`
//! (the dataset's `data_organization.md`). Their conventions and what the import does to each:
//!
//! * **Pixels.** Structured3D's world is z-up and its panorama's column W/2 looks along +y, column
//!   3W/4 along +x and row 0 up (`misc/panorama.py`, `xyz_2_coorxy`: `u = atan2(x, y)`). That is our
//!   mapping with the axes renamed, `(x, y, z)_S3D ↦ (x, z, −y)_VISPI`, a proper rotation, so pixels
//!   are copied unchanged and only vectors are converted.
//! * **Depth** is uint16 millimetres along the ray, 0 = no reading; it becomes metres, and 0 stays
//!   0 (unknown).
//! * **Normals** are stored as `128·(1 + n)` per channel. Their frame is the contested part: the
//!   maintainers call it the camera frame with R the look-at axis, G up and B completing a
//!   left-handed frame (issue #61), while loaders disagree on the horizontal signs. The import does
//!   not guess: it back-projects the depth, takes geometric normals (cross products of neighbouring
//!   points) at stratified pixels, and picks the one of the 48 signed axis permutations that maps
//!   the decoded normals onto them best. It reports the frame found, the share of samples that
//!   agree within 25°, and the mean floor normal (which must come out as +Y), and refuses a file
//!   that no permutation explains. Without enough usable depth it falls back to the maintainers'
//!   description, `n = (−B, G, −R)`, and says so.
//! * **Semantics** are NYU40 ids as the indices of an 8-bit palette PNG. Indices are read directly;
//!   a PNG someone re-saved as RGB is mapped back through the NYU40 palette (ScanNet's
//!   `create_color_palette`, which Structured3D uses), and an unknown colour is an error.
//! * **Colour** (`rgb_*light.png`, `albedo.png`) is 8-bit sRGB, alpha dropped.
//!
//! The bundle gets `rgb` (full), `empty`, and the empty room's `depth`, `normal`, `semantic` and
//! `albedo`; `mask` marks pixels whose geometry differs between full and empty (depth apart by more
//! than 2 cm + 1 %, or a different label); `shading` is the intrinsic ratio of the empty rendering
//! to its albedo (grey, linear; NaN, i.e. unknown, where the albedo is too dark to divide by).

use std::path::{Path, PathBuf};

use glam::{DVec3, Vec3};

use crate::bundle::{Bundle, check_sizes};
use crate::colour::linear_rgb_from_srgb8;
use crate::equirect::Equirect;
use crate::error::PanoError;
use crate::image_io;
use crate::nyu40;
use crate::plane::Plane;
use crate::sample::stratified_pixels;

/// The NYU40 colour palette, index = label id (ScanNet's `create_color_palette`, used by
/// Structured3D for its semantic PNGs).
pub const NYU40_PALETTE: [[u8; 3]; 41] = [
    [0, 0, 0],
    [174, 199, 232],
    [152, 223, 138],
    [31, 119, 180],
    [255, 187, 120],
    [188, 189, 34],
    [140, 86, 75],
    [255, 152, 150],
    [214, 39, 40],
    [197, 176, 213],
    [148, 103, 189],
    [196, 156, 148],
    [23, 190, 207],
    [178, 76, 76],
    [247, 182, 210],
    [66, 188, 102],
    [219, 219, 141],
    [140, 57, 197],
    [202, 185, 52],
    [51, 176, 203],
    [200, 54, 131],
    [92, 193, 61],
    [78, 71, 183],
    [172, 114, 82],
    [255, 127, 14],
    [91, 163, 138],
    [153, 98, 156],
    [140, 153, 101],
    [158, 218, 229],
    [100, 125, 154],
    [178, 127, 135],
    [120, 185, 128],
    [146, 111, 194],
    [44, 160, 44],
    [112, 128, 144],
    [96, 207, 209],
    [227, 119, 194],
    [213, 92, 176],
    [94, 106, 211],
    [82, 84, 163],
    [100, 85, 144],
];

/// Which of Structured3D's three lightings to import as colour.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Lighting {
    #[default]
    Raw,
    Cold,
    Warm,
}

impl Lighting {
    fn file_name(self) -> &'static str {
        match self {
            Lighting::Raw => "rgb_rawlight.png",
            Lighting::Cold => "rgb_coldlight.png",
            Lighting::Warm => "rgb_warmlight.png",
        }
    }
}

/// A signed permutation taking a decoded Structured3D normal to VISPI's frame:
/// `ours[i] = sign[i] · stored[axis[i]]`, with stored channel 0, 1, 2 = R, G, B.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct NormalFrame {
    pub axis: [usize; 3],
    pub sign: [i8; 3],
}

impl NormalFrame {
    /// The maintainers' description (R look-at = our −Z, G up = our +Y, B = left = our −X).
    pub const DOCUMENTED: NormalFrame = NormalFrame {
        axis: [2, 1, 0],
        sign: [-1, 1, -1],
    };

    pub fn apply(&self, stored: DVec3) -> DVec3 {
        DVec3::new(
            f64::from(self.sign[0]) * stored[self.axis[0]],
            f64::from(self.sign[1]) * stored[self.axis[1]],
            f64::from(self.sign[2]) * stored[self.axis[2]],
        )
    }

    /// All 48 signed permutations of three axes.
    pub fn all() -> Vec<NormalFrame> {
        const PERMUTATIONS: [[usize; 3]; 6] = [
            [0, 1, 2],
            [0, 2, 1],
            [1, 0, 2],
            [1, 2, 0],
            [2, 0, 1],
            [2, 1, 0],
        ];
        let mut frames = Vec::with_capacity(48);
        for axis in PERMUTATIONS {
            for bits in 0..8u8 {
                let s = |b: u8| if bits >> b & 1 == 1 { -1 } else { 1 };
                frames.push(NormalFrame {
                    axis,
                    sign: [s(0), s(1), s(2)],
                });
            }
        }
        frames
    }
}

impl std::fmt::Display for NormalFrame {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let names = ['R', 'G', 'B'];
        let parts: Vec<String> = (0..3)
            .map(|i| {
                format!(
                    "{}{}",
                    if self.sign[i] < 0 { "−" } else { "" },
                    names[self.axis[i]]
                )
            })
            .collect();
        write!(f, "(x, y, z) = ({})", parts.join(", "))
    }
}

/// How the normal frame was settled.
#[derive(Clone, Debug)]
pub struct FrameCheck {
    pub frame: NormalFrame,
    /// Samples compared with depth-derived normals; 0 when the documented frame was assumed.
    pub samples: usize,
    /// Share of those samples within 25° of the geometric normal.
    pub agreement: f64,
    /// Mean imported normal over floor pixels (should be close to +Y), when the floor is labelled.
    pub floor_normal: Option<Vec3>,
}

/// A converted room with what the conversion found.
#[derive(Clone, Debug)]
pub struct S3dImport {
    pub bundle: Bundle,
    pub normal_frame: Option<FrameCheck>,
    pub notes: Vec<String>,
}

/// Share of samples that must agree with the depth's geometry for a frame to be accepted.
const MIN_AGREEMENT: f64 = 0.6;
/// Fewer usable geometric samples than this and the documented frame is assumed.
const MIN_FRAME_SAMPLES: usize = 200;
/// cos 25°: a decoded normal this close to the geometric one agrees.
const AGREE_COS: f64 = 0.906;

/// Reads a Structured3D `panorama/` folder (the one holding `full/` and `empty/`).
pub fn import(panorama: &Path, lighting: Lighting) -> Result<S3dImport, PanoError> {
    let full = panorama.join("full");
    let empty = panorama.join("empty");
    for dir in [&full, &empty] {
        if !dir.is_dir() {
            return Err(PanoError::MissingFile {
                path: dir.clone(),
                step: "import-s3d".into(),
                what: "a Structured3D panorama/ folder with full/ and empty/ renderings",
            });
        }
    }
    let need = |dir: &Path, name: &str, what: &'static str| -> Result<PathBuf, PanoError> {
        let path = dir.join(name);
        if path.is_file() {
            Ok(path)
        } else {
            Err(PanoError::MissingFile {
                path,
                step: "import-s3d".into(),
                what,
            })
        }
    };
    let optional = |dir: &Path, name: &str| Some(dir.join(name)).filter(|p| p.is_file());
    let rgb_path = need(&full, lighting.file_name(), "the furnished rendering")?;
    let empty_path = need(&empty, lighting.file_name(), "the empty rendering")?;
    let depth_path = need(&empty, "depth.png", "the empty room's depth")?;
    let normal_path = optional(&empty, "normal.png");
    let semantic_path = optional(&empty, "semantic.png");
    let albedo_path = optional(&empty, "albedo.png");
    let full_depth_path = optional(&full, "depth.png");
    let full_semantic_path = optional(&full, "semantic.png");

    let all: Vec<&PathBuf> = [&rgb_path, &empty_path, &depth_path]
        .into_iter()
        .chain(
            [
                &normal_path,
                &semantic_path,
                &albedo_path,
                &full_depth_path,
                &full_semantic_path,
            ]
            .into_iter()
            .flatten(),
        )
        .collect();
    check_sizes(
        all.iter()
            .map(|p| image_io::dimensions(p).map(|size| (p, size))),
    )?;

    let mut notes = Vec::new();
    let mut bundle = Bundle {
        rgb: Some(image_io::read_rgb8(&rgb_path)?),
        empty: Some(image_io::read_rgb8(&empty_path)?),
        ..Bundle::default()
    };
    let depth_m = read_depth_mm(&depth_path)?;
    let eq = Equirect::of(&depth_m).ok_or_else(|| PanoError::Invalid {
        path: depth_path.clone(),
        reason: "not 2:1".into(),
    })?;
    let semantic = semantic_path.as_deref().map(read_labels).transpose()?;
    let mut frame_check = None;
    if let Some(path) = &normal_path {
        let stored = read_stored_normals(path)?;
        let check = settle_frame(&eq, &depth_m, &stored, semantic.as_ref(), path)?;
        if check.samples == 0 {
            notes.push(format!(
                "too little usable depth to check the normal frame; assumed the documented {}",
                check.frame
            ));
        }
        bundle.normal = Some(stored.map(|&n| normal_to_vispi(check.frame, n)));
        frame_check = Some(check);
    } else {
        notes.push("empty/normal.png absent: the bundle has no normals".into());
    }
    if let Some(path) = &albedo_path {
        let albedo = image_io::read_rgb8(path)?;
        if let Some(empty_rgb) = &bundle.empty {
            bundle.shading = Some(intrinsic_shading(empty_rgb, &albedo));
        }
        bundle.albedo = Some(albedo);
    } else {
        notes.push("empty/albedo.png absent: the bundle has no albedo or shading".into());
    }
    match &full_depth_path {
        Some(path) => {
            let full_depth = read_depth_mm(path)?;
            let full_labels = full_semantic_path.as_deref().map(read_labels).transpose()?;
            bundle.mask = Some(clutter_mask(
                &depth_m,
                &full_depth,
                semantic.as_ref(),
                full_labels.as_ref(),
            ));
        }
        None => notes.push("full/depth.png absent: the bundle has no clutter mask".into()),
    }
    bundle.depth_m = Some(depth_m);
    bundle.semantic = semantic;
    Ok(S3dImport {
        bundle,
        normal_frame: frame_check,
        notes,
    })
}

fn read_depth_mm(path: &Path) -> Result<Plane<f32>, PanoError> {
    let mm = image_io::read_gray16(path, "depth in millimetres")?;
    Ok(mm.map(|&d| f32::from(d) / 1000.0))
}

/// Decoded but not yet re-framed normals: `v/128 − 1` per channel.
fn read_stored_normals(path: &Path) -> Result<Plane<DVec3>, PanoError> {
    let rgb = image_io::read_rgb8(path)?;
    Ok(rgb.map(|p| {
        DVec3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2])) / 128.0 - DVec3::ONE
    }))
}

/// Re-framed and renormalised; a stored (128, 128, 128) or other zero vector stays zero (unknown).
fn normal_to_vispi(frame: NormalFrame, stored: DVec3) -> Vec3 {
    frame.apply(stored).normalize_or_zero().as_vec3()
}

fn read_labels(path: &Path) -> Result<Plane<u8>, PanoError> {
    let labels = match image_io::read_indices(path)? {
        Ok(indices) => indices,
        Err(rgb) => {
            let mut labels = Plane::filled(rgb.width(), rgb.height(), 0u8);
            for y in 0..rgb.height() {
                for x in 0..rgb.width() {
                    let colour = rgb.get(x, y);
                    let id = NYU40_PALETTE
                        .iter()
                        .position(|&c| c == colour)
                        .ok_or_else(|| PanoError::Invalid {
                            path: path.to_owned(),
                            reason: format!(
                                "pixel ({x}, {y}) has colour {colour:?}, which is not in the NYU40 \
                                 palette; expected palette indices or palette colours"
                            ),
                        })?;
                    labels.set(x, y, id as u8);
                }
            }
            labels
        }
    };
    if let Some((i, &id)) = labels
        .data()
        .iter()
        .enumerate()
        .find(|(_, id)| nyu40::name(**id).is_none())
    {
        let w = labels.width() as usize;
        return Err(PanoError::Invalid {
            path: path.to_owned(),
            reason: format!(
                "pixel ({}, {}) has label {id}; expected an NYU40 id in 0..=40",
                i % w,
                i / w
            ),
        });
    }
    Ok(labels)
}

/// The camera-facing normal of the surface at pixel `(x, y)` from the depth of it and of its right
/// and lower neighbours, `None` at unknown depth or across a depth edge (> 10 % jump).
fn geometric_normal(eq: &Equirect, depth_m: &Plane<f32>, x: u32, y: u32) -> Option<DVec3> {
    if y + 1 >= eq.height {
        return None;
    }
    let xr = (x + 1) % eq.width;
    let d = f64::from(depth_m.get(x, y));
    let dr = f64::from(depth_m.get(xr, y));
    let dd = f64::from(depth_m.get(x, y + 1));
    let known = |v: f64| v.is_finite() && v > 0.0;
    if !(known(d) && known(dr) && known(dd)) || (dr - d).abs() > 0.1 * d || (dd - d).abs() > 0.1 * d
    {
        return None;
    }
    let p = eq.dir_from_pixel_f64(x, y) * d;
    let pr = eq.dir_from_pixel_f64(xr, y) * dr;
    let pd = eq.dir_from_pixel_f64(x, y + 1) * dd;
    let n = (pr - p).cross(pd - p).try_normalize()?;
    Some(if n.dot(p) > 0.0 { -n } else { n })
}

fn settle_frame(
    eq: &Equirect,
    depth_m: &Plane<f32>,
    stored: &Plane<DVec3>,
    labels: Option<&Plane<u8>>,
    path: &Path,
) -> Result<FrameCheck, PanoError> {
    let pairs: Vec<(DVec3, DVec3)> = stratified_pixels(eq, 4096, 0)
        .into_iter()
        .filter_map(|(x, y)| {
            let geometric = geometric_normal(eq, depth_m, x, y)?;
            let decoded = stored.get(x, y).try_normalize()?;
            Some((decoded, geometric))
        })
        .collect();
    let floor_normal = |frame: NormalFrame| {
        let labels = labels?;
        let (sum, count) = labels
            .data()
            .iter()
            .zip(stored.data())
            .filter(|(id, _)| **id == nyu40::FLOOR)
            .fold((DVec3::ZERO, 0usize), |(s, c), (_, &n)| {
                (s + frame.apply(n), c + 1)
            });
        (count > 0).then(|| (sum / count as f64).as_vec3())
    };
    if pairs.len() < MIN_FRAME_SAMPLES {
        let frame = NormalFrame::DOCUMENTED;
        return Ok(FrameCheck {
            frame,
            samples: 0,
            agreement: 0.0,
            floor_normal: floor_normal(frame),
        });
    }
    let agreement = |frame: &NormalFrame| {
        pairs
            .iter()
            .filter(|(decoded, geometric)| frame.apply(*decoded).dot(*geometric) > AGREE_COS)
            .count() as f64
            / pairs.len() as f64
    };
    let (frame, best) = NormalFrame::all()
        .into_iter()
        .map(|f| (f, agreement(&f)))
        .fold(
            (NormalFrame::DOCUMENTED, f64::NEG_INFINITY),
            |best, cand| {
                if cand.1 > best.1 { cand } else { best }
            },
        );
    if best < MIN_AGREEMENT {
        return Err(PanoError::Invalid {
            path: path.to_owned(),
            reason: format!(
                "no axis order of the stored normals matches the depth's geometry (best: {frame}, \
                 {:.0} % of {} samples within 25°; expected at least {:.0} %)",
                100.0 * best,
                pairs.len(),
                100.0 * MIN_AGREEMENT
            ),
        });
    }
    Ok(FrameCheck {
        frame,
        samples: pairs.len(),
        agreement: best,
        floor_normal: floor_normal(frame),
    })
}

/// Below this linear albedo luminance the ratio image / albedo is mostly noise: unknown.
const MIN_ALBEDO_LUMINANCE: f64 = 0.02;

/// Grey linear shading: luminance of the rendering over luminance of its albedo (Rec. 709 weights).
fn intrinsic_shading(rgb: &Plane<[u8; 3]>, albedo: &Plane<[u8; 3]>) -> Plane<Vec3> {
    let luminance = |p: [u8; 3]| linear_rgb_from_srgb8(p).dot(DVec3::new(0.2126, 0.7152, 0.0722));
    Plane::from_fn(rgb.width(), rgb.height(), |x, y| {
        let a = luminance(albedo.get(x, y));
        let s = if a >= MIN_ALBEDO_LUMINANCE {
            (luminance(rgb.get(x, y)) / a) as f32
        } else {
            f32::NAN
        };
        Vec3::splat(s)
    })
}

/// 255 where the furnished room's surface is not the empty room's: depth apart by more than
/// 2 cm + 1 %, or a different label where both are labelled.
fn clutter_mask(
    empty_depth: &Plane<f32>,
    full_depth: &Plane<f32>,
    empty_labels: Option<&Plane<u8>>,
    full_labels: Option<&Plane<u8>>,
) -> Plane<u8> {
    Plane::from_fn(empty_depth.width(), empty_depth.height(), |x, y| {
        let (e, f) = (empty_depth.get(x, y), full_depth.get(x, y));
        let depth_differs = e > 0.0 && f > 0.0 && (e - f).abs() > 0.02 + 0.01 * e;
        let label_differs = match (empty_labels, full_labels) {
            (Some(a), Some(b)) => a.get(x, y) != b.get(x, y),
            _ => false,
        };
        if depth_differs || label_differs {
            255
        } else {
            0
        }
    })
}

#[cfg(test)]
mod tests;
