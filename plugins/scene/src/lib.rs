//! # scene: a staged room as a file
//!
//! A scene is what a designer makes of one panorama: which photograph (or signal bundle) it
//! stages, the lights, the furniture with its transforms and material overrides, camera
//! bookmarks and the corrections made to the room's layout. It is saved as a RON [`SceneFile`]
//! that a person can read and edit, and that `vispi edit` and `vispi render` both open.
//!
//! Rules of the format:
//!
//! * **Versioned.** `version` is read first. A file newer than [`SCENE_VERSION`] is refused with
//!   both numbers; every older version this crate has known stays readable.
//! * **Relative paths.** The source and every asset are stored relative to the scene file's
//!   folder, so a folder of scene and assets moves as one; [`Scene::save_as`] rewrites them for
//!   the new folder.
//! * **Only what differs from the default is written** (no scale of 1, no zero rotation, no empty
//!   lists); an unknown field is an error with its line and column, so a typo is not silently
//!   dropped.
//! * **Nothing is lost.** A piece whose asset is missing opens marked [`Scene::missing`] and is
//!   saved unchanged. Saving is atomic: the new text goes to a temporary file in the same folder,
//!   the previous file is kept as `NAME.ron.bak`, then the temporary file replaces it. A failed
//!   load or save changes nothing.
//!
//! ```ron
//! (
//!     version: 1,
//!     source: "../assets/bundles/demo",
//!     furniture: [
//!         (asset: "../assets/furniture/chair.glb", translation_m: (0.8, -1.4, -1.2), rotation_deg: (0.0, 30.0, 0.0)),
//!     ],
//! )
//! ```

use std::path::{Component, Path, PathBuf};

pub use furniture::MaterialOverride;
use lighting::LightsFile;
use serde::{Deserialize, Serialize};

/// The newest format this crate reads and the one it writes.
pub const SCENE_VERSION: u32 = 1;

/// A scene as it is on disk (format version [`SCENE_VERSION`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    pub version: u32,
    /// The panorama image or signal bundle folder, relative to the scene file's folder.
    pub source: PathBuf,
    /// The lights; `None`: the bundle's own `lights.ron` (fitted when absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lights: Option<LightsFile>,
    /// Camera height above the floor (metres) that scales the room, when the user set it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub camera_height_m: Option<f32>,
    /// The user's corrected layout, replacing the one built from depth.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub layout: Option<room::Layout>,
    /// What the room is drawn as, when the user chose (planes or depth mesh); auto otherwise.
    #[serde(default, skip_serializing_if = "is_auto")]
    pub geometry: room::Geometry,
    /// The user's removal mask (white = remove, in the frame of the bundle's `rgb.png`),
    /// relative to the scene file's folder: the room is emptied with it when the scene opens.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mask: Option<PathBuf>,
    /// Whether `mask` replaces the network's clutter mask instead of adding to it.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub mask_replaces: bool,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub furniture: Vec<Piece>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub cameras: Vec<CameraBookmark>,
}

/// One piece of furniture.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Piece {
    /// A glTF or GLB file, relative to the scene file's folder.
    pub asset: PathBuf,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// World position of the asset's origin, metres.
    #[serde(default, skip_serializing_if = "is_zero3")]
    pub translation_m: [f32; 3],
    /// Rotation as Euler angles in degrees about X, Y and Z, applied in the order Y, X, Z (yaw
    /// first, as furniture turns on the floor).
    #[serde(default, skip_serializing_if = "is_zero3")]
    pub rotation_deg: [f32; 3],
    #[serde(default = "one3", skip_serializing_if = "is_one3")]
    pub scale: [f32; 3],
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub material: Option<MaterialOverride>,
}

impl Piece {
    /// The name a piece shows: its own, else its asset's file name without extension.
    pub fn display_name(&self) -> String {
        self.name.clone().unwrap_or_else(|| {
            self.asset
                .file_stem()
                .map_or_else(|| "piece".into(), |s| s.to_string_lossy().into_owned())
        })
    }
}

/// A saved view.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraBookmark {
    pub name: String,
    pub position_m: [f32; 3],
    /// Heading about +Y and elevation, degrees; 0, 0 looks along −Z (the panorama's centre).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub yaw_deg: f32,
    #[serde(default, skip_serializing_if = "is_zero")]
    pub pitch_deg: f32,
    /// Vertical field of view, degrees.
    #[serde(default = "default_fov", skip_serializing_if = "is_default_fov")]
    pub fov_deg: f32,
}

const DEFAULT_FOV_DEG: f32 = 60.0;

fn is_zero(x: &f32) -> bool {
    *x == 0.0
}
fn is_auto(g: &room::Geometry) -> bool {
    *g == room::Geometry::Auto
}

fn is_zero3(v: &[f32; 3]) -> bool {
    v.iter().all(|&x| x == 0.0)
}
fn one3() -> [f32; 3] {
    [1.0; 3]
}
fn is_one3(v: &[f32; 3]) -> bool {
    v.iter().all(|&x| x == 1.0)
}
fn default_fov() -> f32 {
    DEFAULT_FOV_DEG
}
fn is_default_fov(x: &f32) -> bool {
    *x == DEFAULT_FOV_DEG
}

impl SceneFile {
    /// An empty scene of `source` (relative to the scene file's folder).
    pub fn new(source: impl Into<PathBuf>) -> SceneFile {
        SceneFile {
            version: SCENE_VERSION,
            source: source.into(),
            lights: None,
            camera_height_m: None,
            layout: None,
            geometry: room::Geometry::Auto,
            mask: None,
            mask_replaces: false,
            furniture: Vec::new(),
            cameras: Vec::new(),
        }
    }

    /// The RON text of this scene, at [`SCENE_VERSION`].
    pub fn to_ron(&self) -> String {
        to_ron(&SceneFile {
            version: SCENE_VERSION,
            ..self.clone()
        })
    }

    /// Parses `text` (the contents of `path`, for messages).
    pub fn from_ron(path: &Path, text: &str) -> Result<SceneFile, SceneError> {
        match read_version(path, text, SCENE_VERSION)? {
            1 => parse(path, text),
            found => Err(SceneError::UnknownVersion {
                path: path.to_owned(),
                found,
                known: SCENE_VERSION,
            }),
        }
    }
}

/// `value` as VISPI writes its RON files: pretty, optional fields bare.
fn to_ron(value: &impl Serialize) -> String {
    let config = ron::ser::PrettyConfig::default()
        .struct_names(false)
        .extensions(ron::extensions::Extensions::IMPLICIT_SOME);
    // Every field is a plain number, string, list or option: encoding cannot fail.
    ron::ser::to_string_pretty(value, config).unwrap_or_default() + "\n"
}

/// Optional fields are written bare (`camera_height_m: 1.6`, not `Some(1.6)`).
fn ron_options() -> ron::Options {
    ron::Options::default().with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
}

fn parse<T: serde::de::DeserializeOwned>(path: &Path, text: &str) -> Result<T, SceneError> {
    ron_options()
        .from_str::<T>(text)
        .map_err(|e| SceneError::Parse {
            path: path.to_owned(),
            line: e.span.start.line,
            column: e.span.start.col,
            message: e.code.to_string(),
        })
}

/// The `version` field of a versioned file, read first; one newer than `known` is refused.
fn read_version(path: &Path, text: &str, known: u32) -> Result<u32, SceneError> {
    #[derive(Deserialize)]
    struct Version {
        version: Option<u32>,
    }
    let found = parse::<Version>(path, text)?
        .version
        .ok_or_else(|| SceneError::NoVersion {
            path: path.to_owned(),
        })?;
    if found > known {
        return Err(SceneError::TooNew {
            path: path.to_owned(),
            found,
            known,
        });
    }
    Ok(found)
}

/// Reads the file at `path` as text.
fn read_text(path: &Path) -> Result<String, SceneError> {
    std::fs::read_to_string(path).map_err(|source| SceneError::Read {
        path: path.to_owned(),
        source,
    })
}

/// A scene file opened from disk: its contents, where it lives, and what of it is missing there.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    pub file: SceneFile,
    /// The scene file itself (absolute or as given).
    pub path: PathBuf,
    /// Indices of the pieces whose asset file does not exist. They stay in the scene and are
    /// saved as they are.
    pub missing: Vec<usize>,
    /// Whether the source panorama or bundle does not exist.
    pub source_missing: bool,
    /// Whether the file names a mask that does not exist. It stays in the scene and is saved as
    /// it is; the room is emptied with the network's mask alone.
    pub mask_missing: bool,
}

impl Scene {
    /// Reads and checks `path`. Missing assets are not an error (see [`Scene::missing`]).
    pub fn load(path: &Path) -> Result<Scene, SceneError> {
        let file = SceneFile::from_ron(path, &read_text(path)?)?;
        Ok(Scene::at(path, file))
    }

    /// `file` as if saved at `path`, with what is missing around it marked.
    pub fn at(path: &Path, file: SceneFile) -> Scene {
        let mut scene = Scene {
            file,
            path: path.to_owned(),
            missing: Vec::new(),
            source_missing: false,
            mask_missing: false,
        };
        scene.missing = (0..scene.file.furniture.len())
            .filter(|&i| !scene.resolve(&scene.file.furniture[i].asset).exists())
            .collect();
        scene.source_missing = !scene.resolve(&scene.file.source).exists();
        scene.mask_missing = scene
            .file
            .mask
            .as_ref()
            .is_some_and(|m| !scene.resolve(m).exists());
        scene
    }

    /// The folder that relative paths start from.
    pub fn folder(&self) -> PathBuf {
        folder_of(&self.path)
    }

    /// A path of the file (relative to the scene's folder) as one that opens from here.
    pub fn resolve(&self, relative: &Path) -> PathBuf {
        self.folder().join(relative)
    }

    /// `path` (absolute, or relative to the working directory) as the file stores it: relative
    /// to the scene's folder, as [`Scene::save_as`] writes paths.
    pub fn relative(&self, path: &Path) -> PathBuf {
        relative_path(path, &self.folder())
    }

    /// Saves to [`Scene::path`] atomically, keeping the previous file as `.bak`.
    pub fn save(&self) -> Result<(), SceneError> {
        write_atomic(&self.path, &self.file.to_ron())
    }

    /// Saves to `path`, with every relative path rewritten to reach the same files from its
    /// folder, and makes that the scene's path. On error nothing changes, on disk or here.
    pub fn save_as(&mut self, path: &Path) -> Result<(), SceneError> {
        let (from, to) = (absolute(&self.folder()), absolute(&folder_of(path)));
        let rebase = |p: &Path| relative_to(&normalise(&from.join(p)), &to);
        let mut file = self.file.clone();
        file.source = rebase(&file.source);
        file.mask = file.mask.as_deref().map(rebase);
        for piece in &mut file.furniture {
            piece.asset = rebase(&piece.asset);
        }
        write_atomic(path, &file.to_ron())?;
        *self = Scene::at(path, file);
        Ok(())
    }
}

/// `path` (absolute, or relative to the working directory) as seen from `folder`: `../x/y` and
/// the like, or absolute when they share nothing but the root.
pub fn relative_path(path: &Path, folder: &Path) -> PathBuf {
    relative_to(&absolute(path), &absolute(folder))
}

/// The folder a file at `path` lives in (`.` for a bare name).
pub fn folder_of(path: &Path) -> PathBuf {
    pano::atomic::folder_of(path).to_owned()
}

fn absolute(path: &Path) -> PathBuf {
    normalise(&std::path::absolute(path).unwrap_or_else(|_| path.to_owned()))
}

/// `path` with `.` and `a/..` removed, lexically (the file need not exist).
fn normalise(path: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in path.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir
                if matches!(out.components().next_back(), Some(Component::Normal(_))) =>
            {
                out.pop();
            }
            c => out.push(c),
        }
    }
    out
}

/// `target` from `base`, both absolute and normalised: `../x/y` and the like.
fn relative_to(target: &Path, base: &Path) -> PathBuf {
    let (t, b): (Vec<_>, Vec<_>) = (target.components().collect(), base.components().collect());
    let common = t.iter().zip(&b).take_while(|(x, y)| x == y).count();
    if common == 0 {
        return target.to_owned();
    }
    let mut out = PathBuf::new();
    for _ in common..b.len() {
        out.push("..");
    }
    for c in &t[common..] {
        out.push(c);
    }
    out
}

/// Writes `text` to `path` atomically ([`pano::atomic`]), keeping the previous file as
/// `path.bak`. The previous file stays in place until the new one replaces it, and the `.bak` is
/// itself replaced whole: a process killed at any instant leaves both files either as they were
/// or as they should be.
pub(crate) fn write_atomic(path: &Path, text: &str) -> Result<(), SceneError> {
    pano::atomic::write_with(path, |tmp| {
        std::fs::write(tmp, text)?;
        match std::fs::read(path) {
            Ok(previous) => pano::atomic::write(&bak_path(path), &previous),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
            Err(e) => Err(e),
        }
    })
    .map_err(|source| SceneError::Write {
        path: path.to_owned(),
        source,
    })
}

/// Where [`Scene::save`] keeps the previous version of `path`.
pub fn bak_path(path: &Path) -> PathBuf {
    let mut name = path.as_os_str().to_owned();
    name.push(".bak");
    PathBuf::from(name)
}

/// Why a scene could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    #[error("{path}: cannot read: {source}")]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}:{line}:{column}: {message}")]
    Parse {
        path: PathBuf,
        line: usize,
        column: usize,
        message: String,
    },
    #[error("{path}: expected a `version` field, found none")]
    NoVersion { path: PathBuf },
    #[error(
        "{path}: format version {found}, written by a newer VISPI; this one reads versions up to {known}"
    )]
    TooNew {
        path: PathBuf,
        found: u32,
        known: u32,
    },
    #[error("{path}: expected format version 1 to {known}, found {found}")]
    UnknownVersion {
        path: PathBuf,
        found: u32,
        known: u32,
    },
    #[error("{path}: cannot save: {source}")]
    Write {
        path: PathBuf,
        source: std::io::Error,
    },
}

pub mod group;

#[cfg(test)]
mod tests;
