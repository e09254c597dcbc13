use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context;
use pano::{Bundle, BundleDir, Plane, Signal};
use removal::{MaskMode, RemovalOptions};
use room::Layout;

/// The network's own clutter mask, kept beside the mask a removal used (`mask.png`), so that a
/// second `vispi empty` starts again from the network's suggestion.
pub const NETWORK_MASK_FILE: &str = "network-mask.png";
/// What a removal did (`removal::RemovalReport`).
pub const REPORT_FILE: &str = "removal-report.json";
/// The width of the shipped model's input, pixels: the network's mask is good to one of these
/// when `infer-report.json` does not say which model made it.
const DEFAULT_MODEL_WIDTH: u32 = 256;

/// `vispi empty BUNDLE [--mask MASK.png] [--mask-mode add|replace] [-o OUT] [--seed S]`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The signal bundle: needs rgb.png; uses the network's mask (network-mask.png, else
    /// mask.png), for the room's planes depth.exr, semantic.png, normal.exr and
    /// geometric-layout.ron, and to lift the shadows of what goes albedo.png and shading.exr
    pub bundle: PathBuf,
    /// What goes: white (≥ 128) = remove; any size of the bundle's 2:1 aspect (resampled), in
    /// the frame of the bundle's rgb.png
    #[arg(long, value_name = "MASK.png")]
    pub mask: Option<PathBuf>,
    /// Whether --mask adds to the network's mask or replaces it
    #[arg(long, value_enum, default_value_t = MaskModeArg::Add)]
    pub mask_mode: MaskModeArg,
    /// Where to write empty.png, mask.png and removal-report.json [default: BUNDLE]; the
    /// bundle's other files are copied there
    #[arg(short, long)]
    pub out: Option<PathBuf>,
    /// The fill is a function of the photo, the mask, the layout and this seed
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Print the report as JSON instead of a summary
    #[arg(long)]
    pub json: bool,
    /// Also write each rectified plane before and after its fill into this folder
    /// (canvas-floor-before.png, …; holes green, texels the camera does not see magenta)
    #[arg(long, value_name = "DIR")]
    pub canvases: Option<PathBuf>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum MaskModeArg {
    Add,
    Replace,
}

impl From<MaskModeArg> for MaskMode {
    fn from(m: MaskModeArg) -> Self {
        match m {
            MaskModeArg::Add => MaskMode::Add,
            MaskModeArg::Replace => MaskMode::Replace,
        }
    }
}

pub fn run(args: &Args) -> anyhow::Result<()> {
    let started = Instant::now();
    let dir = BundleDir::open(&args.bundle)?;
    let mut bundle = Bundle::load(
        &dir,
        "empty",
        &[Signal::Rgb],
        &[
            Signal::Depth,
            Signal::Semantic,
            Signal::Normal,
            Signal::Mask,
            Signal::Albedo,
            Signal::Shading,
        ],
    )?;
    let rgb = bundle.rgb.clone().context("the bundle's rgb")?;
    let (w, h) = rgb.size();
    let kept = args.bundle.join(NETWORK_MASK_FILE);
    let network = if kept.exists() {
        Some(pano::image_io::read_gray8(
            &kept,
            "clutter probability × 255",
        )?)
    } else {
        bundle.mask.clone()
    };
    let user = args
        .mask
        .as_deref()
        .map(|p| removal::mask::read_user_mask(p, w, h))
        .transpose()?;
    let model_width = model_width(&args.bundle).or(Some(DEFAULT_MODEL_WIDTH));
    let (grow_network, grow_user) = removal::mask::grow_radii(w, model_width);
    let Some(mask) = removal::mask::combine(
        network.as_ref(),
        user.as_ref(),
        args.mask_mode.into(),
        grow_network,
        grow_user,
    ) else {
        anyhow::bail!(removal::RemovalError::Pano(pano::PanoError::MissingFile {
            path: args.bundle.join("mask.png"),
            step: "empty".into(),
            what: "a clutter mask, or a mask of your own given with --mask",
        }));
    };
    let geometric = read_geometric(&args.bundle)?;
    let layout = manhattan::choose::planar_layout(&bundle, geometric.as_ref());
    let options = RemovalOptions {
        fill: removal::fill::FillOptions {
            seed: args.seed,
            ..Default::default()
        },
        keep_canvases: args.canvases.is_some(),
        ..Default::default()
    };
    let empty_room = match (&bundle.albedo, &bundle.shading) {
        (Some(albedo), Some(shading)) => Some(removal::EmptyRoom { albedo, shading }),
        _ => None,
    };
    let removal = removal::remove(&rgb, &mask, layout.as_ref(), empty_room, &options);
    if let Some(dir) = &args.canvases {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        for c in &removal.canvases {
            for (when, image) in [("before", &c.before), ("after", &c.after)] {
                pano::image_io::write_rgb8_png(
                    &dir.join(format!("canvas-{}-{when}.png", c.surface)),
                    image,
                    pano::image_io::Compression::Fast,
                )?;
            }
        }
    }

    let out = args.out.clone().unwrap_or_else(|| args.bundle.clone());
    if out != args.bundle {
        copy_bundle(&args.bundle, &out)?;
    }
    if let Some(network) = &network {
        let path = out.join(NETWORK_MASK_FILE);
        if !path.exists() {
            pano::image_io::write_gray8_png(&path, network)?;
        }
    }
    bundle.empty = Some(removal.empty.clone());
    bundle.mask = Some(mask.map(|&m| if m { 255 } else { 0 }));
    write_removal(&out, &bundle, &removal.report)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&removal.report)?);
        return Ok(());
    }
    print_report(&removal.report);
    println!(
        "wrote    {}: empty.png, mask.png, {REPORT_FILE} ({:.2} s in all)",
        out.display(),
        started.elapsed().as_secs_f64()
    );
    Ok(())
}

/// Writes `empty.png`, `mask.png` and the report into `out`.
pub fn write_removal(
    out: &Path,
    bundle: &Bundle,
    report: &removal::RemovalReport,
) -> anyhow::Result<()> {
    let compression = pano::image_io::Compression::Small;
    if let Some(empty) = &bundle.empty {
        pano::image_io::write_rgb8_png(&out.join("empty.png"), empty, compression)?;
    }
    if let Some(mask) = &bundle.mask {
        pano::image_io::write_gray8_png(&out.join("mask.png"), mask)?;
    }
    pano::image_io::write_text(
        &out.join(REPORT_FILE),
        &(serde_json::to_string_pretty(report)? + "\n"),
    )?;
    Ok(())
}

pub fn print_report(report: &removal::RemovalReport) {
    println!(
        "removed  {:.1} % of the panorama ({} pixels), {}",
        100.0 * report.masked_share,
        report.masked_pixels,
        if report.planar {
            "on the room's planes"
        } else {
            "in the panorama (no plausible layout)"
        }
    );
    for c in &report.canvases {
        println!(
            "  {:<9} {:>8} px  {:>5.1} mm texels  {:>5}×{:<5} {:?}, {:.0} ms (+{:.0} ms rectifying)",
            c.surface,
            c.pixels,
            c.texel_mm,
            c.size[0],
            c.size[1],
            c.fill.method,
            c.fill.seconds * 1e3,
            c.rectify_seconds * 1e3
        );
    }
    println!("fill     {:.0} ms", report.seconds * 1e3);
}

fn read_geometric(bundle: &Path) -> anyhow::Result<Option<Layout>> {
    let path = bundle.join(room::build::GEOMETRIC_LAYOUT_FILE);
    Ok(if path.exists() {
        Some(room::build::read_layout(&path)?)
    } else {
        None
    })
}

/// The model's input width, from `infer-report.json`.
fn model_width(bundle: &Path) -> Option<u32> {
    let text = std::fs::read_to_string(bundle.join("infer-report.json")).ok()?;
    let report: serde_json::Value = serde_json::from_str(&text).ok()?;
    report["model_resolution"][0].as_u64().map(|w| w as u32)
}

/// Copies the files of bundle folder `from` into `to` (created).
fn copy_bundle(from: &Path, to: &Path) -> anyhow::Result<()> {
    std::fs::create_dir_all(to).with_context(|| format!("creating {}", to.display()))?;
    for entry in std::fs::read_dir(from).with_context(|| format!("reading {}", from.display()))? {
        let entry = entry?;
        if entry.file_type()?.is_file() {
            std::fs::copy(entry.path(), to.join(entry.file_name()))
                .with_context(|| format!("copying {}", entry.path().display()))?;
        }
    }
    Ok(())
}

/// The user's mask in the frame of an aligned photo: padded like the photo, then turned with it.
pub fn aligned_mask(user: &Plane<f32>, prepared: &manhattan::pipeline::Prepared) -> Plane<f32> {
    let (w, full) = prepared.padded.rgb.size();
    let top = prepared.padded.padded_rows[0];
    let padded = Plane::from_fn(w, full, |x, y| {
        if y >= top && y - top < user.height() {
            user.get(x, y - top)
        } else {
            0.0
        }
    });
    let pano_from_room = prepared.aligned.frame.pano_from_room;
    if pano_from_room == pano::glam::DMat3::IDENTITY {
        return padded;
    }
    let eq = pano::Equirect {
        width: w,
        height: full,
    };
    Plane::from_fn(w, full, |x, y| {
        pano::equirect::sample_dir(&padded, pano_from_room * eq.dir_from_pixel_f64(x, y))
    })
}
