use std::path::PathBuf;

use editor_bevy::basics::ViewMode;
use editor_bevy::{EditOptions, Selected};

/// `vispi edit [SCENE.ron | PANORAMA | BUNDLE] [--screenshot OUT.png --frames N]`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// A scene file, a panorama (a new scene: inference, light fit and room run first) or a
    /// signal bundle folder [default: the bundled demo scene]
    pub path: Option<PathBuf>,
    /// Save a screenshot of the window here once the scene is open and --frames have run, then
    /// exit (for checks and documentation)
    #[arg(long)]
    pub screenshot: Option<PathBuf>,
    /// Frames to run after the scene opens, before the screenshot
    #[arg(long, default_value_t = 10)]
    pub frames: u32,
    /// The view to open in
    #[arg(long, value_enum, default_value_t = ViewArg::Centre)]
    pub view: ViewArg,
    /// Split the view with the top plan
    #[arg(long)]
    pub split: bool,
    /// Show the perspective views (centre, orbit, walk) for two eyes 64 mm apart, side by side
    /// (left eye left), as a headset's side-by-side mode takes them
    #[arg(long)]
    pub stereo: bool,
    /// Select this piece (its position in the scene's furniture list, from 0) once open
    #[arg(long)]
    pub select: Option<usize>,
    /// Select this light (its position in the scene's lights, from 0) once open
    #[arg(long, conflicts_with = "select")]
    pub select_light: Option<usize>,
    /// Place this asset (GLB or glTF) once open, as a click in the asset browser does; repeatable
    #[arg(long)]
    pub place: Vec<PathBuf>,
    /// Place this furniture group (a file saved by Edit > Save pieces as a group) once open,
    /// against the wall ahead of the camera, or wall --wall N (from 0)
    #[arg(long)]
    pub place_group: Option<PathBuf>,
    /// The wall --place-group places against
    #[arg(long, requires = "place_group")]
    pub wall: Option<usize>,
    /// Take the work autosaved before a crash (or a kill) without asking
    #[arg(long)]
    pub recover: bool,
    /// Autosave unsaved work after this many seconds of changes, for this session (0: off)
    /// [default: the File menu's choice, 60 s unless changed]
    #[arg(long, value_name = "SECONDS")]
    pub autosave: Option<u32>,
    /// Walk through the scene in a headset (OpenXR) instead of opening the editor: the right
    /// trigger aims and lets go to teleport, the right stick snap-turns, the left one walks. Needs
    /// a vispi built with `--features xr` and an active OpenXR runtime
    #[arg(long, conflicts_with_all = ["screenshot", "stereo", "split", "place", "place_group"])]
    pub xr: bool,
    /// Window size, WIDTHxHEIGHT
    #[arg(long, value_parser = super::render::parse_size, default_value = "1280x720")]
    pub size: (u32, u32),
}

pub fn run(args: &Args) -> anyhow::Result<()> {
    let path = args
        .path
        .clone()
        .unwrap_or_else(|| editor_bevy::shipped("scenes/demo.ron"));
    if args.xr {
        return Ok(walk_in_headset(&path)?);
    }
    let options = EditOptions {
        path,
        screenshot: args.screenshot.clone(),
        frames: args.frames,
        size: (args.size.0, args.size.1).into(),
        view: args.view.mode(),
        split: args.split,
        stereo: args.stereo,
        select: args
            .select
            .map(Selected::Piece)
            .or(args.select_light.map(Selected::Light)),
        place: args.place.clone(),
        place_group: args.place_group.clone().map(|path| (path, args.wall)),
        recover: args.recover,
        autosave_s: args.autosave,
        render_program: std::env::current_exe().ok(),
    };
    editor_bevy::run(&options)?;
    if let Some(shot) = &options.screenshot {
        println!("wrote {}", shot.display());
    }
    Ok(())
}

/// Why `vispi edit --xr` did not start: something the user installs or fixes (exit code 2).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct XrUnavailable(String);

impl pano::Blame for XrUnavailable {
    fn is_bad_input(&self) -> bool {
        true
    }
}

#[cfg(feature = "xr")]
fn walk_in_headset(scene: &std::path::Path) -> Result<(), XrUnavailable> {
    xr_bevy::openxr::run(scene).map_err(|e| XrUnavailable(e.to_string()))
}

#[cfg(not(feature = "xr"))]
fn walk_in_headset(_: &std::path::Path) -> Result<(), XrUnavailable> {
    Err(XrUnavailable(
        "this vispi was built without the headset walkthrough: build it with \
         `cargo build --features xr` (plugins/xr_bevy/README.md)"
            .into(),
    ))
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ViewArg {
    Centre,
    Orbit,
    Top,
    Front,
    Side,
    Walk,
}

impl ViewArg {
    fn mode(self) -> ViewMode {
        match self {
            ViewArg::Centre => ViewMode::Centre,
            ViewArg::Orbit => ViewMode::Orbit,
            ViewArg::Top => ViewMode::Top,
            ViewArg::Front => ViewMode::Front,
            ViewArg::Side => ViewMode::Side,
            ViewArg::Walk => ViewMode::Walk,
        }
    }
}
