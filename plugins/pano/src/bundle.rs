//! The signal bundle: the folder through which the stages of VISPI hand a panorama on.
//!
//! | file | signal | stored as |
//! |---|---|---|
//! | `rgb.png` or `rgb.jpg` | the input panorama | 8-bit sRGB |
//! | `empty.png` | the room without clutter | 8-bit sRGB |
//! | `depth.exr` | Euclidean depth in metres of the empty room | float32 channel `Y` |
//! | `normal.exr` | world-frame unit normals of the empty room | float32 `R,G,B` = x, y, z |
//! | `albedo.png` | reflectance | 8-bit sRGB |
//! | `shading.exr` | linear shading | float32 `Y`, or `R,G,B` when coloured |
//! | `semantic.png` | NYU40 label ids | 8-bit grey |
//! | `mask.png` | clutter probability × 255 | 8-bit grey |
//! | `lights.ron` | fitted lights | written by `fit-lights` |
//!
//! Every image of a bundle is 2:1 and all have the same size; both are checked from the files'
//! headers before anything is decoded, so a mismatched 16K file fails in milliseconds. A bundle may
//! lack files a step does not need; [`Bundle::load`] is told which signals the step needs and which
//! it can use, and a missing needed file is an error that names it and the step.
//!
//! Unknown values are data, not errors: depth that is 0, negative, NaN or infinite and normals
//! that are not finite or have zero length mark pixels where the signal is unknown. They are
//! counted by [`crate::report`] and skipped by the stages that use them.

use std::fmt;
use std::path::{Path, PathBuf};

use glam::Vec3;

use crate::error::PanoError;
use crate::image_io::{self, Compression};
use crate::plane::Plane;

/// One file of the bundle.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Signal {
    Rgb,
    Empty,
    Depth,
    Normal,
    Albedo,
    Shading,
    Semantic,
    Mask,
}

impl Signal {
    pub const ALL: [Signal; 8] = [
        Signal::Rgb,
        Signal::Empty,
        Signal::Depth,
        Signal::Normal,
        Signal::Albedo,
        Signal::Shading,
        Signal::Semantic,
        Signal::Mask,
    ];

    /// The file name this signal is written under.
    pub fn file_name(self) -> &'static str {
        match self {
            Signal::Rgb => "rgb.png",
            Signal::Empty => "empty.png",
            Signal::Depth => "depth.exr",
            Signal::Normal => "normal.exr",
            Signal::Albedo => "albedo.png",
            Signal::Shading => "shading.exr",
            Signal::Semantic => "semantic.png",
            Signal::Mask => "mask.png",
        }
    }

    /// File names read for this signal, in order of preference.
    fn candidates(self) -> &'static [&'static str] {
        match self {
            Signal::Rgb => &["rgb.png", "rgb.jpg", "rgb.jpeg"],
            Signal::Empty => &["empty.png", "empty.jpg"],
            Signal::Depth => &["depth.exr"],
            Signal::Normal => &["normal.exr"],
            Signal::Albedo => &["albedo.png"],
            Signal::Shading => &["shading.exr"],
            Signal::Semantic => &["semantic.png"],
            Signal::Mask => &["mask.png"],
        }
    }

    /// What the signal is, for messages ("depth.exr is missing; fit-lights needs the depth …").
    pub fn describe(self) -> &'static str {
        match self {
            Signal::Rgb => "the input panorama",
            Signal::Empty => "the emptied room's colours",
            Signal::Depth => "the depth of the empty room",
            Signal::Normal => "the surface normals",
            Signal::Albedo => "the albedo (reflectance)",
            Signal::Shading => "the shading",
            Signal::Semantic => "the semantic labels",
            Signal::Mask => "the clutter mask",
        }
    }
}

impl fmt::Display for Signal {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.file_name())
    }
}

/// The file name of fitted lights in a bundle (its format belongs to the lighting crate).
pub const LIGHTS_FILE: &str = "lights.ron";

/// A bundle folder on disk, with no signal loaded yet.
#[derive(Clone, Debug)]
pub struct BundleDir {
    root: PathBuf,
}

impl BundleDir {
    /// An existing bundle folder.
    pub fn open(root: impl Into<PathBuf>) -> Result<Self, PanoError> {
        let root = root.into();
        match std::fs::metadata(&root) {
            Ok(meta) if meta.is_dir() => Ok(BundleDir { root }),
            Ok(_) => Err(PanoError::NotADirectory { path: root }),
            Err(e) => Err(PanoError::io(root, e)),
        }
    }

    /// A bundle folder to write into, created with its parents when missing.
    pub fn create(root: impl Into<PathBuf>) -> Result<Self, PanoError> {
        let root = root.into();
        std::fs::create_dir_all(&root).map_err(|e| PanoError::io(&root, e))?;
        BundleDir::open(root)
    }

    pub fn root(&self) -> &Path {
        &self.root
    }

    /// The file holding `signal`, when there is one.
    pub fn find(&self, signal: Signal) -> Option<PathBuf> {
        signal
            .candidates()
            .iter()
            .map(|name| self.root.join(name))
            .find(|p| p.is_file())
    }

    /// The path `signal` is written to.
    pub fn path(&self, signal: Signal) -> PathBuf {
        self.root.join(signal.file_name())
    }
}

/// The signals of one panorama, each present or not. All present planes have the same 2:1 size.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Bundle {
    pub rgb: Option<Plane<[u8; 3]>>,
    pub empty: Option<Plane<[u8; 3]>>,
    pub depth_m: Option<Plane<f32>>,
    pub normal: Option<Plane<Vec3>>,
    pub albedo: Option<Plane<[u8; 3]>>,
    pub shading: Option<Plane<Vec3>>,
    pub semantic: Option<Plane<u8>>,
    pub mask: Option<Plane<u8>>,
}

/// A depth value that says where a surface is: finite and positive.
pub fn depth_is_known(depth_m: f32) -> bool {
    depth_m.is_finite() && depth_m > 0.0
}

/// A normal that says which way a surface faces: finite and not zero.
pub fn normal_is_known(normal: Vec3) -> bool {
    normal.is_finite() && normal.length_squared() > 0.0
}

impl Bundle {
    /// Loads the signals a step uses from `dir`. Each of `needed` must be present (else
    /// [`PanoError::MissingFile`] naming the file and `step`); each of `wanted` is loaded when
    /// present. Sizes are checked from file headers before any decoding.
    pub fn load(
        dir: &BundleDir,
        step: &str,
        needed: &[Signal],
        wanted: &[Signal],
    ) -> Result<Bundle, PanoError> {
        let mut files = Vec::new();
        for &signal in needed {
            let path = dir.find(signal).ok_or_else(|| PanoError::MissingFile {
                path: dir.path(signal),
                step: step.to_owned(),
                what: signal.describe(),
            })?;
            files.push((signal, path));
        }
        for &signal in wanted {
            if !needed.contains(&signal)
                && let Some(path) = dir.find(signal)
            {
                files.push((signal, path));
            }
        }
        check_sizes(
            files
                .iter()
                .map(|(_, path)| image_io::dimensions(path).map(|size| (path, size))),
        )?;
        // Each file decodes on a thread of its own (PNG inflation and EXR reading are
        // single-threaded); the first error in the order above is the one reported.
        let parts: Vec<Result<Bundle, PanoError>> = std::thread::scope(|scope| {
            let decoding: Vec<_> = files
                .iter()
                .map(|(signal, path)| {
                    scope.spawn(move || {
                        let mut part = Bundle::default();
                        part.read_signal(*signal, path).map(|()| part)
                    })
                })
                .collect();
            decoding
                .into_iter()
                .map(|h| {
                    h.join()
                        .unwrap_or_else(|panic| std::panic::resume_unwind(panic))
                })
                .collect()
        });
        let mut bundle = Bundle::default();
        for part in parts {
            bundle.take_signals(part?);
        }
        Ok(bundle)
    }

    /// Moves every signal `other` has into `self`.
    fn take_signals(&mut self, other: Bundle) {
        self.rgb = other.rgb.or(self.rgb.take());
        self.empty = other.empty.or(self.empty.take());
        self.depth_m = other.depth_m.or(self.depth_m.take());
        self.normal = other.normal.or(self.normal.take());
        self.albedo = other.albedo.or(self.albedo.take());
        self.shading = other.shading.or(self.shading.take());
        self.semantic = other.semantic.or(self.semantic.take());
        self.mask = other.mask.or(self.mask.take());
    }

    /// Loads every signal present in `dir`.
    pub fn load_all(dir: &BundleDir) -> Result<Bundle, PanoError> {
        Bundle::load(dir, "", &[], &Signal::ALL)
    }

    fn read_signal(&mut self, signal: Signal, path: &Path) -> Result<(), PanoError> {
        match signal {
            Signal::Rgb => self.rgb = Some(image_io::read_rgb8(path)?),
            Signal::Empty => self.empty = Some(image_io::read_rgb8(path)?),
            Signal::Albedo => self.albedo = Some(image_io::read_rgb8(path)?),
            Signal::Semantic => {
                self.semantic = Some(image_io::read_gray8(path, "NYU40 label ids")?);
            }
            Signal::Mask => {
                self.mask = Some(image_io::read_gray8(path, "clutter probability × 255")?);
            }
            Signal::Depth => {
                let mut channels = image_io::read_exr_channels(path, &[&["Y"]])?;
                self.depth_m = channels.pop();
            }
            Signal::Normal => {
                self.normal = Some(read_vec3_exr(path, &[&["R", "G", "B"]])?);
            }
            Signal::Shading => {
                self.shading = Some(read_vec3_exr(path, &[&["R", "G", "B"], &["Y"]])?);
            }
        }
        Ok(())
    }

    /// Each present signal with its size, in the order of [`Signal::ALL`].
    fn present(&self) -> impl Iterator<Item = (Signal, (u32, u32))> {
        [
            (Signal::Rgb, self.rgb.as_ref().map(Plane::size)),
            (Signal::Empty, self.empty.as_ref().map(Plane::size)),
            (Signal::Depth, self.depth_m.as_ref().map(Plane::size)),
            (Signal::Normal, self.normal.as_ref().map(Plane::size)),
            (Signal::Albedo, self.albedo.as_ref().map(Plane::size)),
            (Signal::Shading, self.shading.as_ref().map(Plane::size)),
            (Signal::Semantic, self.semantic.as_ref().map(Plane::size)),
            (Signal::Mask, self.mask.as_ref().map(Plane::size)),
        ]
        .into_iter()
        .filter_map(|(signal, size)| size.map(|size| (signal, size)))
    }

    /// The size shared by the present signals, `None` when none is present.
    pub fn size(&self) -> Option<(u32, u32)> {
        self.present().next().map(|(_, size)| size)
    }

    /// Which signals are present.
    pub fn signals(&self) -> Vec<Signal> {
        self.present().map(|(signal, _)| signal).collect()
    }

    /// Writes every present signal into `dir`, each file atomically. Refuses (writing nothing) a
    /// bundle whose signals are not all of one 2:1 size.
    pub fn save(&self, dir: &BundleDir) -> Result<(), PanoError> {
        self.check_consistent(dir)?;
        if let Some(p) = &self.rgb {
            image_io::write_rgb8_png(&dir.path(Signal::Rgb), p, Compression::Small)?;
        }
        if let Some(p) = &self.empty {
            image_io::write_rgb8_png(&dir.path(Signal::Empty), p, Compression::Small)?;
        }
        if let Some(p) = &self.depth_m {
            image_io::write_exr(&dir.path(Signal::Depth), &[("Y", p)], Compression::Small)?;
        }
        if let Some(p) = &self.normal {
            write_vec3_exr(&dir.path(Signal::Normal), p, false)?;
        }
        if let Some(p) = &self.albedo {
            image_io::write_rgb8_png(&dir.path(Signal::Albedo), p, Compression::Small)?;
        }
        if let Some(p) = &self.shading {
            write_vec3_exr(&dir.path(Signal::Shading), p, true)?;
        }
        if let Some(p) = &self.semantic {
            image_io::write_gray8_png(&dir.path(Signal::Semantic), p)?;
        }
        if let Some(p) = &self.mask {
            image_io::write_gray8_png(&dir.path(Signal::Mask), p)?;
        }
        Ok(())
    }

    fn check_consistent(&self, dir: &BundleDir) -> Result<(), PanoError> {
        check_sizes(
            self.present()
                .map(|(signal, size)| Ok((dir.path(signal), size))),
        )
    }
}

/// Refuses an image that is not 2:1.
pub fn check_equirect(path: &Path, width: u32, height: u32) -> Result<(), PanoError> {
    if height == 0 || u64::from(width) != 2 * u64::from(height) {
        return Err(PanoError::NotEquirect {
            path: path.to_owned(),
            width,
            height,
            expected_width: 2 * u64::from(height),
        });
    }
    Ok(())
}

/// Checks that every file is a 2:1 image of the first one's size. Items are a path and its size,
/// or the error met reading that size.
pub(crate) fn check_sizes<P: AsRef<Path>>(
    items: impl IntoIterator<Item = Result<(P, (u32, u32)), PanoError>>,
) -> Result<(), PanoError> {
    let mut reference: Option<(PathBuf, u32, u32)> = None;
    for item in items {
        let (path, (w, h)) = item?;
        let path = path.as_ref();
        check_equirect(path, w, h)?;
        match &reference {
            None => reference = Some((path.to_owned(), w, h)),
            Some((first, rw, rh)) if (*rw, *rh) != (w, h) => {
                return Err(PanoError::SizeMismatch {
                    path: path.to_owned(),
                    found_width: w,
                    found_height: h,
                    reference: first.clone(),
                    width: *rw,
                    height: *rh,
                });
            }
            Some(_) => {}
        }
    }
    Ok(())
}

fn read_vec3_exr(path: &Path, alternatives: &[&[&str]]) -> Result<Plane<Vec3>, PanoError> {
    let channels = image_io::read_exr_channels(path, alternatives)?;
    let (w, h) = channels[0].size();
    let data = match channels.as_slice() {
        [r, g, b] => r
            .data()
            .iter()
            .zip(g.data())
            .zip(b.data())
            .map(|((&r, &g), &b)| Vec3::new(r, g, b))
            .collect(),
        [y] => y.data().iter().map(|&y| Vec3::splat(y)).collect(),
        _ => unreachable!("channel sets have one or three names"),
    };
    Plane::from_vec(w, h, data).ok_or_else(|| PanoError::Invalid {
        path: path.to_owned(),
        reason: "channels of different lengths".into(),
    })
}

/// Writes `R,G,B`, or a single `Y` when `grey_if_equal` and every pixel is grey.
fn write_vec3_exr(path: &Path, plane: &Plane<Vec3>, grey_if_equal: bool) -> Result<(), PanoError> {
    let r = plane.map(|v| v.x);
    if grey_if_equal && plane.data().iter().all(|v| v.x == v.y && v.y == v.z) {
        image_io::write_exr(path, &[("Y", &r)], Compression::Small)
    } else {
        let (g, b) = (plane.map(|v| v.y), plane.map(|v| v.z));
        image_io::write_exr(path, &[("R", &r), ("G", &g), ("B", &b)], Compression::Small)
    }
}

#[cfg(test)]
mod tests;
