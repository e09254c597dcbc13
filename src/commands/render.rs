use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::bail;
use pano::Plane;
use pano::image_io::{Compression, write_exr, write_rgb8_png};
use render::{RenderError, View};

/// `vispi render SCENE [-o OUT] [--view camera|stereo|pano|ods|top|front|side] [--size WxH]
/// [--quality full|fast] [--ipd-mm MM]`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The scene file (RON) to render
    pub scene: PathBuf,
    /// The image to write: .png (8-bit sRGB) or .exr (linear float) [default: SCENE-VIEW.png
    /// beside the scene]
    #[arg(short, long)]
    pub out: Option<PathBuf>,
    /// What to draw: the scene's first camera (else the panorama's centre), the same for two
    /// eyes side by side (stereo), a new 360° equirectangular panorama, a 360° panorama for each
    /// eye for headsets (ods: omnidirectional stereo, left eye on top), or an orthographic plan
    /// (top) or elevation (front, side)
    #[arg(long, value_enum, default_value_t = ViewArg::Camera)]
    pub view: ViewArg,
    /// Image size, WIDTHxHEIGHT [default: 1280x720; 2048x1024 for pano, whose height is always
    /// half its width; 4096x4096 for ods, two 2:1 panoramas stacked]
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
    /// For ods: the distance between the eyes, millimetres (0 gives two copies of the mono
    /// panorama)
    #[arg(long, default_value_t = 64.0)]
    pub ipd_mm: f64,
    /// For ods: the width of the strips each seen from one point of the viewing circle, pixels
    /// (narrower is slower and closer to the exact projection)
    #[arg(long, default_value_t = render::ODS_STRIP_PX)]
    pub strip_px: f64,
    /// Report progress as lines `progress 0.37` on stderr (for the editor's export)
    #[arg(long, hide = true)]
    pub progress_lines: bool,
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
    Ods,
    Top,
    Front,
    Side,
}

impl ViewArg {
    /// The view of a single camera set-up; `None` for ods.
    fn view(self) -> Option<View> {
        Some(match self {
            ViewArg::Camera => View::Camera,
            ViewArg::Stereo => View::Stereo,
            ViewArg::Pano => View::Pano,
            ViewArg::Ods => return None,
            ViewArg::Top => View::Top,
            ViewArg::Front => View::Front,
            ViewArg::Side => View::Side,
        })
    }

    fn name(self) -> &'static str {
        match self {
            ViewArg::Camera => "camera",
            ViewArg::Stereo => "stereo",
            ViewArg::Pano => "pano",
            ViewArg::Ods => "ods",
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
        (None, ViewArg::Ods) => (4096, 4096),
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
    if args.view == ViewArg::Ods {
        // Refused before the scene opens, which may take minutes.
        pano::ods::Ods::new(width, height, args.ipd_mm)
            .and_then(|ods| ods.tiles(args.strip_px))
            .map_err(|e| tagged(e.into(), &args.scene))?;
    }
    let start = Instant::now();
    let mut app = render::headless_app();
    if args.quality == QualityArg::Fast {
        app.insert_resource(render::SgQuality::FAST);
    }
    render::open(&mut app, &args.scene, Duration::from_secs(args.timeout))
        .map_err(|e| tagged(e, &args.scene))?;
    let opened = start.elapsed();
    let image = match args.view.view() {
        Some(view) => render::render(&mut app, view, width, height),
        None => {
            let mut bar = ProgressBar::new("rendering the two eyes", args.progress_lines);
            let image = render::render_ods(
                &mut app,
                (width, height),
                args.ipd_mm,
                args.strip_px,
                &mut |f| bar.show(f),
            );
            bar.finish();
            image
        }
    }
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
    if view == ViewArg::Ods {
        return render::ods_file_for(scene);
    }
    let stem = scene
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "scene".into());
    scene.with_file_name(format!("{stem}-{}.png", view.name()))
}

/// A bar on the terminal, redrawn in place as work goes on; silent when stderr is not a
/// terminal (a log, a pipe), unless asked for lines.
struct ProgressBar {
    what: &'static str,
    shown: Option<u32>,
    terminal: bool,
    lines: bool,
}

impl ProgressBar {
    fn new(what: &'static str, lines: bool) -> Self {
        use std::io::IsTerminal;
        ProgressBar {
            what,
            shown: None,
            terminal: std::io::stderr().is_terminal() && !lines,
            lines,
        }
    }

    /// Shows `done` (0 to 1), when it moved by a percent.
    fn show(&mut self, done: f32) {
        let done = done.clamp(0.0, 1.0);
        let percent = (done * 100.0) as u32;
        if self.lines {
            eprintln!("progress {done:.4}");
        }
        if !self.terminal || self.shown == Some(percent) {
            return;
        }
        self.shown = Some(percent);
        let filled = (percent / 4) as usize;
        eprint!(
            "\r{} [{}{}] {percent:3} %",
            self.what,
            "#".repeat(filled),
            ".".repeat(25 - filled)
        );
    }

    fn finish(&self) {
        if self.terminal && self.shown.is_some() {
            eprintln!();
        }
    }
}

/// The output's extension is neither .png nor .exr.
#[derive(Debug, thiserror::Error)]
#[error("cannot write {}: expected a .png or .exr file name", .0.display())]
pub struct BadOutput(pub PathBuf);

impl pano::Blame for BadOutput {
    fn is_bad_input(&self) -> bool {
        true
    }
}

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
