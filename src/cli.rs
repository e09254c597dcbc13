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

/// Every error type a command can fail with, each asked by the one rule, [`pano::Blame`].
const BLAMED: [Blamer; 11] = [
    blame::<pano::PanoError>,
    blame::<inference::InferenceError>,
    blame::<synth::SynthError>,
    blame::<lighting::LightingError>,
    blame::<manhattan::ManhattanError>,
    blame::<removal::RemovalError>,
    blame::<room::RoomError>,
    blame::<render::RenderError>,
    blame::<editor_bevy::app::EditError>,
    blame::<commands::render::BadOutput>,
    blame::<commands::edit::XrUnavailable>,
];

/// Whether `cause` is an `E` that blames the input; `None`: not an `E`.
type Blamer = fn(&(dyn std::error::Error + 'static)) -> Option<bool>;

fn blame<E: pano::Blame>(cause: &(dyn std::error::Error + 'static)) -> Option<bool> {
    cause.downcast_ref::<E>().map(E::is_bad_input)
}

/// 2 when a cause in the chain blames the input (missing, malformed or inconsistent files),
/// else 1.
pub fn exit_code(err: &anyhow::Error) -> u8 {
    let bad_input = err
        .chain()
        .any(|cause| BLAMED.iter().any(|blamer| blamer(cause) == Some(true)));
    if bad_input { 2 } else { 1 }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_input_blamed_anywhere_in_the_chain_exits_with_2() {
        let missing = pano::PanoError::io("room.png", std::io::ErrorKind::NotFound.into());
        let err = anyhow::Error::new(missing).context("rendering scene.ron");
        assert_eq!(exit_code(&err), 2);
        let disk = pano::PanoError::io("out.png", std::io::ErrorKind::StorageFull.into());
        assert_eq!(exit_code(&anyhow::Error::new(disk).context("writing")), 1);
        assert_eq!(exit_code(&anyhow::anyhow!("something else")), 1);
    }
}
