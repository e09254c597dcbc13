use std::path::PathBuf;

use pano::PanoError;

/// What can go wrong building a room from a bundle. Each variant says what was expected and what
/// was found, so the message alone tells the user what to fix.
#[derive(Debug, thiserror::Error)]
pub enum RoomError {
    #[error(transparent)]
    Pano(#[from] PanoError),
    /// Too few pixels of a class with known depth to fit its plane.
    #[error(
        "{what}: {found} pixels labelled {label} with known depth; at least {needed} are needed \
         (is semantic.png labelled with NYU40 ids, {label} = {label_id}?)"
    )]
    TooFewPixels {
        what: &'static str,
        label: &'static str,
        label_id: u8,
        found: usize,
        needed: usize,
    },
    /// A layout that cannot be a room's planes.
    #[error("layout: {0}")]
    Layout(#[from] LayoutProblem),
    /// The walls seen from the centre do not close into a polygon around it.
    #[error("walls: {reason}")]
    NoWalls { reason: String },
    #[error("--camera-height {value}: expected a height in metres between 0.1 and 10")]
    BadCameraHeight { value: f64 },
    #[error("--max-triangles {value}: expected at least {min}")]
    BadTriangleBudget { value: usize, min: usize },
    #[error("the bundle has no {} ({}); building a room needs it", signal.file_name(), signal.describe())]
    MissingSignal { signal: pano::Signal },
    #[error("cannot encode {what}: {reason}")]
    Encode { what: &'static str, reason: String },
    #[error("{path}: not a VISPI layout file: {source}")]
    BadLayoutFile {
        path: PathBuf,
        #[source]
        source: Box<ron::error::SpannedError>,
    },
    #[error("--max-depth-error {value}: expected a positive number of metres")]
    BadDepthError { value: f32 },
    #[error("{path}: cannot write glTF: {reason}")]
    Gltf { path: PathBuf, reason: String },
    /// The depth plane cannot carry a mesh: not 2:1, or too small.
    #[error(
        "depth is {width}×{height}; a room mesh needs a 2:1 equirectangular depth plane \
         (width = 2 × height) at least {min_width}×{min_height}"
    )]
    BadDepthSize {
        width: u32,
        height: u32,
        min_width: u32,
        min_height: u32,
    },
    #[error(
        "normals are {found_width}×{found_height} but depth is {width}×{height}; they must match"
    )]
    NormalSizeMismatch {
        found_width: u32,
        found_height: u32,
        width: u32,
        height: u32,
    },
    #[error("mesh option {name} = {value}: expected {expected}")]
    BadMeshOption {
        name: &'static str,
        value: String,
        expected: &'static str,
    },
    /// Even the coarsest mesh (every cell that may merge merged) has more triangles than allowed.
    #[error(
        "--max-triangles {budget}: the coarsest mesh of this depth has {smallest} triangles \
         (cells at depth discontinuities or beside unknown depth never merge, and the \
         tolerance grows at most {max_scale}×); expected at least {smallest}"
    )]
    TriangleBudgetTooSmall {
        budget: usize,
        smallest: usize,
        max_scale: f64,
    },
    /// The mesh or texture cannot be put in a glTF binary (an empty mesh, a mesh beyond 4 GiB).
    #[error("cannot build the glTF binary: {reason}")]
    GltfContent { reason: String },
}

impl pano::Blame for RoomError {
    /// Whether the user can fix this by changing the input (exit code 2), as opposed to a failure
    /// of the machine (disk full, permissions).
    fn is_bad_input(&self) -> bool {
        match self {
            RoomError::Pano(e) => e.is_bad_input(),
            RoomError::Gltf { .. } | RoomError::Encode { .. } => false,
            _ => true,
        }
    }
}

/// Why a layout cannot be a room's planes (`Layout::check`).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum LayoutProblem {
    #[error("{found} corners; a room's walls need at least 3")]
    TooFewCorners { found: usize },
    #[error("{what} is {value}: expected a finite number of metres")]
    NotFinite { what: String, value: f32 },
    #[error(
        "floor at y = {floor_y} m, ceiling at y = {ceiling_y} m: expected the floor at least \
         {min} m below the camera (y = 0) and the ceiling at least {min} m above it"
    )]
    Heights {
        floor_y: f32,
        ceiling_y: f32,
        min: f32,
    },
    #[error("wall {wall} is {length_m} m long: expected at least {min} m")]
    ShortWall {
        wall: usize,
        length_m: f32,
        min: f32,
    },
    #[error("walls {a} and {b} cross or touch: the outline must not cross itself")]
    SelfCrossing { a: usize, b: usize },
    #[error(
        "the corners enclose a signed area of {area_m2} m²: expected them in order with a \
         positive area (counter-clockwise in x, z)"
    )]
    NotPositive { area_m2: f32 },
    #[error(
        "the camera (the panorama's centre, x = z = 0) is outside the walls or within {min} m \
         of one"
    )]
    CameraOutside { min: f32 },
}
