//! The command line: one clap subcommand per capability that works today.

use std::path::PathBuf;

use clap::{Parser, Subcommand};

use crate::commands;

#[derive(Debug, Parser)]
#[command(name = "vispi", version, about = "Virtual staging of indoor 360° panoramas", long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Generate synthetic rooms with exact ground truth: N bundles and a train/val/test split
    Synth(commands::synth::Args),
    /// Convert a Structured3D room's panorama/ folder into a signal bundle in VISPI's frame
    #[command(name = "import-s3d")]
    ImportS3d(commands::import_s3d::Args),
    /// Inspect a signal bundle
    #[command(subcommand)]
    Bundle(BundleCommand),
    /// Turn a panorama upright with its walls on the axes (from its vanishing directions):
    /// the aligned PNG and the rotation as JSON
    Align(commands::align::Args),
    /// Infer the empty room from one panorama: a full signal bundle (depth, normals, semantics,
    /// albedo, shading, empty RGB, clutter mask) from the ONNX model
    Infer(commands::infer::Args),
    /// Redo the removal of a bundle: the network's mask and/or the user's, filled on the room's
    /// planes; rewrites empty.png and mask.png, writes removal-report.json
    Empty(commands::empty::Args),
    /// Fit spherical-Gaussian lights to a bundle: lights.ron, approx.png/.exr, fit-report.json
    #[command(name = "fit-lights")]
    FitLights(commands::fit_lights::Args),
    /// Rebuild the emptied room: room.glb (textured mesh), layout.ron (floor, ceiling, walls,
    /// openings), room-report.json
    Room(commands::room::Args),
    /// Render a staged scene without a window: a camera view, a new 360° panorama, or an
    /// orthographic plan or elevation, as PNG or EXR
    Render(commands::render::Args),
    /// The staging editor: open a scene, a panorama or a bundle; place furniture with gizmos and
    /// collision; orbit, plan and walk views; undo; save as RON
    Edit(commands::edit::Args),
    /// Check the machine: ONNX Runtime library, where it was found, its version
    Doctor,
}

#[derive(Debug, Subcommand)]
enum BundleCommand {
    /// Print what a bundle holds: size, files, unknown pixels, depth range, label histogram
    Check {
        /// The bundle folder
        dir: PathBuf,
        /// Print the report as JSON instead of a table
        #[arg(long)]
        json: bool,
    },
}

impl Cli {
    pub fn run(&self) -> anyhow::Result<()> {
        match &self.command {
            Command::Bundle(BundleCommand::Check { dir, json }) => {
                commands::bundle::check(dir, *json)
            }
            Command::ImportS3d(args) => commands::import_s3d::run(args),
            Command::Doctor => commands::doctor::run(),
            Command::Synth(args) => commands::synth::run(args),
            Command::Align(args) => commands::align::run(args),
            Command::Infer(args) => commands::infer::run(args),
            Command::Empty(args) => commands::empty::run(args),
            Command::FitLights(args) => commands::fit_lights::run(args),
            Command::Room(args) => commands::room::run(args),
            Command::Render(args) => commands::render::run(args),
            Command::Edit(args) => commands::edit::run(args),
        }
    }
}

/// 2 when the error is the input's fault (missing, malformed or inconsistent files), else 1.
pub fn exit_code(err: &anyhow::Error) -> u8 {
    let bad_input = err.chain().any(|cause| {
        cause
            .downcast_ref::<pano::PanoError>()
            .is_some_and(pano::PanoError::is_bad_input)
            || cause
                .downcast_ref::<inference::InferenceError>()
                .is_some_and(inference::InferenceError::is_bad_input)
            || cause
                .downcast_ref::<synth::SynthError>()
                .is_some_and(synth::SynthError::is_bad_input)
            || cause
                .downcast_ref::<lighting::LightingError>()
                .is_some_and(lighting::LightingError::is_bad_input)
            || cause
                .downcast_ref::<manhattan::ManhattanError>()
                .is_some_and(manhattan::ManhattanError::is_bad_input)
            || cause
                .downcast_ref::<removal::RemovalError>()
                .is_some_and(removal::RemovalError::is_bad_input)
            || cause
                .downcast_ref::<room::RoomError>()
                .is_some_and(room::RoomError::is_bad_input)
            || cause
                .downcast_ref::<render::RenderError>()
                .is_some_and(render::RenderError::is_bad_input)
            || cause.is::<commands::render::BadOutput>()
            || cause.is::<commands::edit::XrUnavailable>()
            || cause
                .downcast_ref::<editor_bevy::app::EditError>()
                .is_some_and(editor_bevy::app::EditError::is_bad_input)
    });
    if bad_input { 2 } else { 1 }
}
