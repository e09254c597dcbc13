use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::bail;
use pano::Plane;
use pano::image_io::{Compression, write_exr, write_rgb8_png};
use render::{RenderError, View};

/// `vispi render SCENE [-o OUT] [--view camera|stereo|pano|top|front|side] [--size WxH]
/// [--quality full|fast]`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The scene file (RON) to render
    pub scene: PathBuf,
    /// The image to write: .png (8-bit sRGB) or .exr (linear float) [default: SCENE-VIEW.png
    /// beside the scene]
    #[arg(short, long)]
    pub out: Option<PathBuf>,
    /// What to draw: the scene's first camera (else the panorama's centre), the same for two
    /// eyes side by side (stereo), a new 360° equirectangular panorama, or an orthographic plan
    /// (top) or elevation (front, side)
    #[arg(long, value_enum, default_value_t = ViewArg::Camera)]
    pub view: ViewArg,
    /// Image size, WIDTHxHEIGHT [default: 1280x720; 2048x1024 for pano, whose height is always
    /// half its width]
    #[arg(long, value_parser = parse_size)]
    pub size: Option<(u32, u32)>,
    /// Give up when the scene has not opened after this many seconds (inference, the light fit
    /// and the room build run first when the scene needs them)
    #[arg(long, default_value_t = 300)]
    pub timeout: u64,
    /// Every shading term (full), or a preview without the shadows and the furniture's
    /// specular and reflections (fast: on a software rasteriser several times quicker)
    #[arg(long, value_enum, default_value_t = QualityArg::Full)]
    pub quality: QualityArg,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum QualityArg {
    Full,
    Fast,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ViewArg {
    Camera,
    Stereo,
    Pano,
    Top,
    Front,
    Side,
}

impl ViewArg {
    fn view(self) -> View {
        match self {
            ViewArg::Camera => View::Camera,
            ViewArg::Stereo => View::Stereo,
            ViewArg::Pano => View::Pano,
            ViewArg::Top => View::Top,
            ViewArg::Front => View::Front,
            ViewArg::Side => View::Side,
        }
    }

    fn name(self) -> &'static str {
        match self {
            ViewArg::Camera => "camera",
            ViewArg::Stereo => "stereo",
            ViewArg::Pano => "pano",
            ViewArg::Top => "top",
            ViewArg::Front => "front",
            ViewArg::Side => "side",
        }
    }
}

pub(crate) fn parse_size(text: &str) -> Result<(u32, u32), String> {
    let bad = || format!("expected WIDTHxHEIGHT such as 1280x720, found {text:?}");
    let (w, h) = text.split_once(['x', 'X']).ok_or_else(bad)?;
    let w: u32 = w.trim().parse().map_err(|_| bad())?;
    let h: u32 = h.trim().parse().map_err(|_| bad())?;
    Ok((w, h))
}

pub fn run(args: &Args) -> anyhow::Result<()> {
    let (width, height) = match (args.size, args.view) {
        (Some((w, _)), ViewArg::Pano) => (w, w / 2),
        (Some(size), _) => size,
        (None, ViewArg::Pano) => (2048, 1024),
        (None, _) => (1280, 720),
    };
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| default_out(&args.scene, args.view));
    let exr = match out
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
    {
        Some(e) if e == "png" => false,
        Some(e) if e == "exr" => true,
        _ => bail!(BadOutput(out.clone())),
    };
    let start = Instant::now();
    let mut app = render::headless_app();
    if args.quality == QualityArg::Fast {
        app.insert_resource(render::SgQuality::FAST);
    }
    render::open(&mut app, &args.scene, Duration::from_secs(args.timeout))
        .map_err(|e| tagged(e, &args.scene))?;
    let opened = start.elapsed();
    let image = render::render(&mut app, args.view.view(), width, height)
        .map_err(|e| tagged(e, &args.scene))?;
    let rendered = start.elapsed() - opened;
    if exr {
        let channel = |k: usize| Plane::from_fn(width, height, |x, y| image.get(x, y)[k]);
        let (r, g, b) = (channel(0), channel(1), channel(2));
        write_exr(&out, &[("R", &r), ("G", &g), ("B", &b)], Compression::Small)?;
    } else {
        write_rgb8_png(&out, &render::srgb8(&image), Compression::Small)?;
    }
    println!(
        "{}: {} view, {}×{}, scene opened in {:.2} s, rendered in {:.2} s",
        out.display(),
        args.view.name(),
        image.width(),
        image.height(),
        opened.as_secs_f64(),
        rendered.as_secs_f64()
    );
    Ok(())
}

fn default_out(scene: &Path, view: ViewArg) -> PathBuf {
    let stem = scene
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "scene".into());
    scene.with_file_name(format!("{stem}-{}.png", view.name()))
}

/// The output's extension is neither .png nor .exr.
#[derive(Debug, thiserror::Error)]
#[error("cannot write {}: expected a .png or .exr file name", .0.display())]
pub struct BadOutput(pub PathBuf);

/// A render error with the scene's path, kept as the cause so the exit code sees it.
fn tagged(err: RenderError, scene: &Path) -> anyhow::Error {
    anyhow::Error::new(err).context(format!("rendering {}", scene.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse() {
        assert_eq!(parse_size("1280x720"), Ok((1280, 720)));
        assert_eq!(parse_size("64X32"), Ok((64, 32)));
        assert!(parse_size("1280").unwrap_err().contains("1280"));
        assert!(parse_size("ax2").is_err());
    }
}
