use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context;
use pano::{Bundle, BundleDir, Plane, Signal};
use removal::{MaskMode, RemovalOptions};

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
    let mut bundle = Bundle::load(&dir, "empty", &[Signal::Rgb], &removal::bundle::WANTED)?;
    let options = RemovalOptions {
        fill: removal::fill::FillOptions {
            seed: args.seed,
            ..Default::default()
        },
        keep_canvases: args.canvases.is_some(),
        ..Default::default()
    };
    let user = args.mask.as_ref().map(|path| removal::bundle::UserMask {
        path: path.clone(),
        mode: args.mask_mode.into(),
    });
    let removal::bundle::Redone {
        report,
        canvases,
        network,
    } = removal::bundle::redo(&args.bundle, &mut bundle, user.as_ref(), &options)?;
    if let Some(dir) = &args.canvases {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        for c in &canvases {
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
        let path = out.join(removal::bundle::NETWORK_MASK_FILE);
        if !path.exists() {
            pano::image_io::write_gray8_png(&path, network)?;
        }
    }
    write_removal(&out, &bundle, &report)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
        return Ok(());
    }
    print_report(&report);
    println!(
        "wrote    {}: empty.png, mask.png, {} ({:.2} s in all)",
        out.display(),
        removal::bundle::REPORT_FILE,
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
    write_report(out, report)
}

/// Writes `removal-report.json` into `out`.
pub fn write_report(out: &Path, report: &removal::RemovalReport) -> anyhow::Result<()> {
    pano::image_io::write_text(
        &out.join(removal::bundle::REPORT_FILE),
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

/// Copies the files of bundle folder `from` into `to` (created).
fn copy_bundle(from: &Path, to: &Path) -> anyhow::Result<()> {
    std::fs::create_dir_all(to).with_context(|| format!("creating {}", to.display()))?;
    for entry in std::fs::read_dir(from).with_context(|| format!("reading {}", from.display()))? {
        let entry = entry?;
        if entry.file_type()?.is_file() {
            // Through a temporary file: a copy cut short never stands as a signal.
            pano::image_io::write_atomically(&to.join(entry.file_name()), |tmp| {
                std::fs::copy(entry.path(), tmp)
                    .map(|_| ())
                    .map_err(|e| e.to_string())
            })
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
