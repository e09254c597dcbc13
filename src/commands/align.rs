use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context;
use manhattan::{AlignReport, Aligned, Padded};
use pano::Plane;

/// `vispi align PANO -o OUT.png [--json OUT.json]`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The equirectangular panorama (PNG or JPEG): 2:1, or wider for a sweep that misses the
    /// poles (padded; the missing rows are unknown)
    pub panorama: PathBuf,
    /// The aligned panorama to write (PNG; with an alpha channel, 0 where unknown, when the
    /// photo did not cover the whole sphere)
    #[arg(short, long)]
    pub out: PathBuf,
    /// Where to write the rotation and what alignment found [default: OUT with .json]
    #[arg(long)]
    pub json: Option<PathBuf>,
}

/// Reads a photo, pads it to 2:1 and aligns it.
fn read_and_align(path: &Path) -> anyhow::Result<(Padded, Aligned, f64)> {
    let rgb = pano::image_io::read_rgb8(path)?;
    let started = Instant::now();
    let padded = manhattan::pad(rgb).with_context(|| format!("reading {}", path.display()))?;
    let aligned =
        manhattan::align(&padded).with_context(|| format!("aligning {}", path.display()))?;
    Ok((padded, aligned, started.elapsed().as_secs_f64()))
}

pub fn run(args: &Args) -> anyhow::Result<()> {
    let (padded, aligned, seconds) = read_and_align(&args.panorama)?;
    let report = AlignReport::new(&aligned, padded.padded_rows);
    if let Some(dir) = args.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| pano::PanoError::io(dir, e))?;
    }
    write_aligned(&args.out, &aligned.rgb, &aligned.known)?;
    let json = args
        .json
        .clone()
        .unwrap_or_else(|| args.out.with_extension("json"));
    let text = serde_json::json!({
        "panorama": args.panorama,
        "aligned": args.out,
        "seconds": seconds,
        "alignment": report,
    });
    pano::image_io::write_text(&json, &(serde_json::to_string_pretty(&text)? + "\n"))?;
    print_report(&report, seconds);
    println!("wrote    {} and {}", args.out.display(), json.display());
    Ok(())
}

pub fn print_report(report: &AlignReport, seconds: f64) {
    println!(
        "aligned  tilt {:.2}°, yaw {:.2}°, {} line segments ({:.0} % on the room's axes, RMS \
         {:.2}°), {:.0} ms",
        report.tilt_deg,
        report.yaw_deg,
        report.segments,
        100.0 * report.inlier_share,
        report.rms_deg,
        seconds * 1e3
    );
    if report.unknown_pixels > 0 {
        println!(
            "padded   {} rows above and {} below; {} pixels unknown",
            report.padded_rows[0], report.padded_rows[1], report.unknown_pixels
        );
    }
}

/// The aligned photo as RGB, or RGBA with alpha 0 on unknown pixels when there are any.
pub fn write_aligned(path: &Path, rgb: &Plane<[u8; 3]>, known: &Plane<bool>) -> anyhow::Result<()> {
    if known.data().iter().all(|k| *k) {
        pano::image_io::write_rgb8_png(path, rgb, pano::image_io::Compression::Small)?;
    } else {
        let rgba = Plane::from_fn(rgb.width(), rgb.height(), |x, y| {
            let [r, g, b] = rgb.get(x, y);
            [r, g, b, if known.get(x, y) { 255 } else { 0 }]
        });
        pano::image_io::write_rgba8_png(path, &rgba)?;
    }
    Ok(())
}
