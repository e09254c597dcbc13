use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use pano::{Bundle, BundleDir};
use room::build::{NEEDED, WANTED};
use room::layout::LayoutOptions;
use room::mesh::MeshOptions;
use room::{RoomError, RoomOptions, RoomReport, build_room, write_room};

/// Where `--overlay` draws the layout.
const OVERLAY_FILE: &str = "layout-overlay.png";

/// `vispi room BUNDLE [-o OUT] [--camera-height M] [--max-triangles N]`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The signal bundle: needs depth.exr, semantic.png and empty.png; uses normal.exr
    pub bundle: PathBuf,
    /// Where to write room.glb, layout.ron and room-report.json [default: BUNDLE]
    #[arg(short, long)]
    pub out: Option<PathBuf>,
    /// The camera's height above the floor in metres, when depth's scale is doubtful: everything
    /// is rescaled so the floor lies this far below the panorama's centre (layout datasets
    /// usually assume 1.6)
    #[arg(long, value_name = "M", allow_negative_numbers = true)]
    pub camera_height: Option<f64>,
    /// The most triangles the mesh may have; flat regions are simplified further to fit
    #[arg(long, value_name = "N")]
    pub max_triangles: Option<usize>,
    /// Largest depth error a simplified triangle may have, metres (or the relative bound times
    /// the depth, when larger)
    #[arg(long, value_name = "M", default_value_t = MeshOptions::default().max_depth_error_m)]
    pub max_depth_error: f32,
    /// Also write layout-overlay.png: the layout's edges drawn over empty.png, to check by eye
    #[arg(long)]
    pub overlay: bool,
    /// Print the report as JSON instead of a summary
    #[arg(long)]
    pub json: bool,
    /// Which layout the room gets: the one fitted to the depth, the one the photo's lines gave
    /// (geometric-layout.ron, written by `vispi infer`), or (auto) the lines' where the photo's
    /// lines back it far better than the fit at the depth's ceiling height, else the fit
    /// (plugins/manhattan/README.md)
    #[arg(long, value_enum, default_value_t = LayoutChoice::Auto)]
    pub layout: LayoutChoice,
    /// What the room is drawn as: the layout's floor, ceiling and walls (planar), the depth as
    /// a mesh (depth, for rooms that are not Manhattan), or (auto) the planes when the layout is
    /// plausible; the choice and its reason are in room-report.json
    #[arg(long, value_enum, default_value_t = GeometryArg::Auto)]
    pub geometry: GeometryArg,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum GeometryArg {
    Auto,
    Planar,
    Depth,
}

impl From<GeometryArg> for room::Geometry {
    fn from(g: GeometryArg) -> Self {
        match g {
            GeometryArg::Auto => room::Geometry::Auto,
            GeometryArg::Planar => room::Geometry::Planar,
            GeometryArg::Depth => room::Geometry::Depth,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum LayoutChoice {
    Auto,
    Fit,
    Geometric,
}

pub fn run(args: &Args) -> anyhow::Result<()> {
    let started = Instant::now();
    if let Some(value) = args.max_triangles
        && value < 1
    {
        return Err(RoomError::BadTriangleBudget { value, min: 1 }.into());
    }
    if !(args.max_depth_error.is_finite() && args.max_depth_error > 0.0) {
        return Err(RoomError::BadDepthError {
            value: args.max_depth_error,
        }
        .into());
    }
    let dir = BundleDir::open(&args.bundle)?;
    let bundle = Bundle::load(&dir, "room", &NEEDED, &WANTED)?;
    let loaded = started.elapsed().as_secs_f64();
    let options = RoomOptions {
        layout: LayoutOptions {
            camera_height_m: args.camera_height,
        },
        mesh: MeshOptions {
            max_triangles: args.max_triangles,
            max_depth_error_m: args.max_depth_error,
            ..MeshOptions::default()
        },
        geometry: args.geometry.into(),
    };
    let mut room = build_room(&bundle, &options)
        .with_context(|| format!("building the room of {}", args.bundle.display()))?;
    let path = args.bundle.join(room::build::GEOMETRIC_LAYOUT_FILE);
    let geometric = if path.exists() || args.layout == LayoutChoice::Geometric {
        Some(room::build::read_layout(&path)?)
    } else {
        None
    };
    let choosing = Instant::now();
    let (chosen, verdict) = match args.layout {
        LayoutChoice::Auto => manhattan::choose::automatic(&bundle, &room.fit, geometric.as_ref()),
        LayoutChoice::Geometric => (
            geometric
                .as_ref()
                .and_then(|g| room::build::lines_layout(&room.fit, g)),
            None,
        ),
        LayoutChoice::Fit => (None, None),
    };
    let built_seconds = room.seconds;
    if let Some(layout) = chosen {
        room = room::rebuild_room(&bundle, &room.fit, &layout, &options)?;
        if args.layout == LayoutChoice::Geometric {
            println!(
                "layout   from the photo's lines ({}), as asked",
                room::build::GEOMETRIC_LAYOUT_FILE
            );
        }
    }
    // The choice (the photo's lines found and weighed, the mesh rebuilt when they win) apart
    // from the build of the mesh and the fit.
    let chose = choosing.elapsed().as_secs_f64();
    room.seconds = built_seconds;
    let mut report = RoomReport::new(&room);
    report.layout_choice = verdict;
    let out = args.out.clone().unwrap_or_else(|| args.bundle.clone());
    let texture = match (&bundle.empty, &bundle.rgb) {
        (Some(empty), _) => empty,
        (None, Some(rgb)) => {
            println!(
                "note     {} has no empty.png: the mesh is textured with the photo, furniture \
                 and all",
                args.bundle.display()
            );
            rgb
        }
        (None, None) => {
            return Err(RoomError::MissingSignal {
                signal: pano::Signal::Empty,
            }
            .into());
        }
    };
    let before_write = Instant::now();
    write_room(&out, &room, texture, &mut report)?;
    if args.overlay {
        let drawn = room::overlay::draw_layout(texture, &room.fit.layout);
        pano::image_io::write_rgb8_png(
            &out.join(OVERLAY_FILE),
            &drawn,
            pano::image_io::Compression::Fast,
        )?;
    }
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&report).context("encoding the report")?
        );
    } else {
        print!("{report}");
        println!(
            "load {loaded:.3} s, build {:.3} s, choose {chose:.3} s, write {:.3} s; wrote {}",
            room.seconds,
            before_write.elapsed().as_secs_f64(),
            out.display()
        );
    }
    Ok(())
}
