use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use inference::model::{Stage, clutter_share, default_model};
use inference::{Model, ModelOptions};

/// The report `vispi infer` writes next to the signals.
const REPORT_FILE: &str = "infer-report.json";

/// `vispi infer PANO [-o OUT] [--model PATH] [--threads N] [--cpu] [--geometric] [--no-align]
/// [--camera-height M]`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The equirectangular panorama (PNG or JPEG): 2:1, or wider for a sweep that misses the
    /// poles (padded; the missing rows are unknown pixels)
    pub panorama: PathBuf,
    /// The bundle folder to write [default: out/<panorama's file stem>]
    #[arg(short, long)]
    pub out: Option<PathBuf>,
    /// The ONNX model [default: $VISPI_MODEL, else models/vispi-net.onnx]
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Threads ONNX Runtime may use [default: one per core]
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u16).range(1..))]
    pub threads: Option<u16>,
    /// Run on the CPU even when the CUDA execution provider is available
    #[arg(long)]
    pub cpu: bool,
    /// No network: depth, normals and semantics from the geometric layout alone (the room's
    /// planes from the photo's lines); the bundle has no empty room, albedo or shading
    #[arg(long)]
    pub geometric: bool,
    /// Take the photo as already upright with its walls on the axes
    #[arg(long)]
    pub no_align: bool,
    /// Keep the network's depth and normals as they are, not snapped to the layout's planes
    /// where they agree
    #[arg(long, conflicts_with = "geometric")]
    pub no_planes: bool,
    /// The camera's height above the floor in metres, the scale of the geometric layout
    #[arg(long, value_name = "M", default_value_t = manhattan::layout::DEFAULT_CAMERA_HEIGHT_M)]
    pub camera_height: f64,
    /// What goes, besides (or instead of, with --mask-mode replace) what the network finds:
    /// white (≥ 128) = remove; any size of the panorama's aspect (resampled), in the frame of
    /// PANO as given (it is aligned with the photo)
    #[arg(long, value_name = "MASK.png", conflicts_with = "geometric")]
    pub mask: Option<PathBuf>,
    /// Whether --mask adds to the network's mask or replaces it
    #[arg(long, value_enum, default_value_t = super::empty::MaskModeArg::Add)]
    pub mask_mode: super::empty::MaskModeArg,
    /// How the masked pixels are filled: on the room's planes by exemplar (or in the panorama
    /// without a plausible layout), or the network's own empty-room guess
    #[arg(long, value_enum, default_value_t = FillArg::Planes)]
    pub fill: FillArg,
    /// The fill's seed
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum FillArg {
    Planes,
    Network,
}

fn prepare(args: &Args) -> anyhow::Result<manhattan::pipeline::Prepared> {
    let rgb = pano::image_io::read_rgb8(&args.panorama)?;
    let options = manhattan::pipeline::PrepareOptions {
        align: !args.no_align,
        require_frame: args.geometric,
        camera_height_m: args.camera_height,
    };
    let prepared = manhattan::pipeline::prepare(rgb, &options)
        .with_context(|| format!("preparing {}", args.panorama.display()))?;
    if let Some(e) = &prepared.not_aligned {
        // A photo whose lines show no room frame still goes to the network, as it is; only the
        // geometric layout needs the frame.
        println!("note     {e}; the photo is used as it is");
    }
    Ok(prepared)
}

pub fn run(args: &Args) -> anyhow::Result<()> {
    let out = match &args.out {
        Some(out) => out.clone(),
        None => Path::new("out").join(
            args.panorama
                .file_stem()
                .context("the panorama path has no file name")?,
        ),
    };
    let bar = ProgressBar::new(7);
    bar.set_style(
        ProgressStyle::with_template("{bar:24} {pos}/{len} {msg}").context("progress template")?,
    );
    let mut times: Vec<(&'static str, Duration)> = Vec::new();
    bar.set_message("aligning the panorama");
    let prepared = prepare(args)?;
    times.push(("align", Duration::from_secs_f64(prepared.align_seconds)));
    times.push(("layout", Duration::from_secs_f64(prepared.layout_seconds)));
    if args.geometric {
        bar.finish_and_clear();
        return run_geometric(args, &out, prepared, times);
    }
    let rgb = prepared.aligned.rgb.clone();
    // The user's mask is read (and refused) before the network runs.
    let user_mask = match &args.mask {
        Some(path) => {
            let (w, full) = prepared.padded.rgb.size();
            let [top, bottom] = prepared.padded.padded_rows;
            let mask = removal::mask::read_user_mask(path, w, full - top - bottom)?;
            Some(super::empty::aligned_mask(&mask, &prepared))
        }
        None => None,
    };
    let mut clock = Instant::now();
    let mut step = |name: &'static str, times: &mut Vec<(&'static str, Duration)>| {
        times.push((name, clock.elapsed()));
        clock = Instant::now();
        bar.inc(1);
    };

    bar.set_message("loading ONNX Runtime");
    let runtime = inference::runtime::shared()?;
    step("load runtime", &mut times);

    bar.set_message("loading the model");
    let model_path = match &args.model {
        Some(path) => path.clone(),
        None => default_model()?,
    };
    let options = ModelOptions {
        threads: args.threads.map(usize::from),
        cpu_only: args.cpu,
    };
    let mut model = Model::load(runtime, &model_path, &options)?;
    step("load model", &mut times);

    let inference = model
        .infer(&rgb, |stage| {
            bar.set_message(match stage {
                Stage::Preprocess => "resizing to the model",
                Stage::Network => "running the network",
                Stage::Postprocess => "resizing to the panorama",
            })
        })
        .with_context(|| format!("inferring {}", args.panorama.display()))?;
    bar.inc(3);
    times.extend(
        inference
            .timings
            .iter()
            .map(|&(stage, took)| (stage.name(), took)),
    );
    clock = Instant::now();

    bar.set_message("combining with the layout's planes");
    let mut bundle = inference.bundle;
    let agreement = manhattan::pipeline::finish(&mut bundle, &prepared, !args.no_planes);
    times.push(("combine", clock.elapsed()));
    clock = Instant::now();

    let network_mask = bundle.mask.clone();
    let removed = if args.fill == FillArg::Planes {
        bar.set_message("removing the clutter");
        let masks = removal::bundle::Masks {
            network: network_mask.as_ref(),
            user: user_mask.as_ref(),
            mode: args.mask_mode.into(),
            model_width: model.contract.width,
        };
        let options = removal::RemovalOptions {
            fill: removal::fill::FillOptions {
                seed: args.seed,
                ..Default::default()
            },
            ..Default::default()
        };
        let geometric = prepared.layout.as_ref().ok().map(|g| &g.layout);
        removal::bundle::empty(&mut bundle, &masks, geometric, &options).map(|(report, _)| report)
    } else {
        None
    };
    times.push(("remove", clock.elapsed()));
    clock = Instant::now();

    bar.set_message("writing the bundle");
    write(&out, args, &prepared, &mut bundle)?;
    if let (Some(report), Some(network)) = (&removed, &network_mask) {
        pano::image_io::write_gray8_png(&out.join(removal::bundle::NETWORK_MASK_FILE), network)?;
        super::empty::write_report(&out, report)?;
    }
    times.push(("write bundle", clock.elapsed()));
    bar.finish_and_clear();

    let signals = bundle.signals();
    let clutter = bundle.mask.as_ref().map(clutter_share);
    let total = write_report(
        &out,
        serde_json::json!({
            "panorama": args.panorama,
            "size": [rgb.width(), rgb.height()],
            "model": model.path,
            "model_bytes": model.file_bytes,
            "model_resolution": [model.contract.width, model.contract.height],
            "description": model.contract.description,
            "provider": model.provider,
            "threads": args.threads,
            "signals": signals.iter().map(|s| s.file_name()).collect::<Vec<_>>(),
            "clutter_share": clutter,
            "alignment": align_report(&prepared),
            "geometric_layout": layout_report(&prepared),
            "planes": agreement,
            "fill": if removed.is_some() { "planes" } else { "network" },
        }),
        &times,
    )?;

    println!(
        "model    {} ({:.1} MB, {}x{}, {})",
        model.path.display(),
        model.file_bytes as f64 / 1e6,
        model.contract.width,
        model.contract.height,
        model.provider
    );
    print_prepared(&prepared);
    print_planes(agreement.as_ref());
    let names: Vec<&str> = signals.iter().map(|s| s.file_name()).collect();
    println!("wrote    {}: {}", out.display(), names.join(", "));
    if let Some(share) = clutter {
        println!("clutter  {:.1} % of the panorama", 100.0 * share);
    }
    if let Some(report) = &removed {
        super::empty::print_report(report);
    }
    print_times(&times, total);
    Ok(())
}

/// How far the network's depth agreed with the layout's planes.
fn print_planes(agreement: Option<&manhattan::combine::Agreement>) {
    match agreement {
        Some(a) => println!(
            "planes   network depth within {:.0} % of the layout's planes on {:.1} % of the \
         pixels (those now follow the planes); median difference {:.1} %, {:.1} % where \
         they disagree",
            100.0 * manhattan::combine::AGREE_SHARE,
            100.0 * a.agree_share,
            100.0 * a.median_relative_difference,
            100.0 * a.median_disagreement
        ),
        None => println!("planes   none: the network's depth is kept as it is"),
    }
}

/// `vispi infer --geometric`: the bundle of the layout's planes, no model.
fn run_geometric(
    args: &Args,
    out: &Path,
    prepared: manhattan::pipeline::Prepared,
    mut times: Vec<(&'static str, Duration)>,
) -> anyhow::Result<()> {
    let layout = prepared.layout.clone().with_context(|| {
        format!(
            "estimating the layout of {} from its lines",
            args.panorama.display()
        )
    })?;
    let clock = Instant::now();
    let width = prepared.aligned.rgb.width();
    let planes = room::planar::planar_signals(&layout.layout, width);
    let mut bundle = pano::Bundle {
        depth_m: Some(planes.depth_m),
        normal: Some(planes.normal),
        semantic: Some(planes.semantic),
        ..pano::Bundle::default()
    };
    // The planes are the depth: only what the photo did not cover is forgotten.
    manhattan::pipeline::finish(&mut bundle, &prepared, false);
    times.push(("planes", clock.elapsed()));
    let clock = Instant::now();
    write(out, args, &prepared, &mut bundle)?;
    times.push(("write bundle", clock.elapsed()));
    let total = write_report(
        out,
        serde_json::json!({
            "panorama": args.panorama,
            "size": [width, width / 2],
            "method": "geometric",
            "signals": bundle.signals().iter().map(|s| s.file_name()).collect::<Vec<_>>(),
            "alignment": align_report(&prepared),
            "geometric_layout": layout_report(&prepared),
        }),
        &times,
    )?;
    print_prepared(&prepared);
    let names: Vec<&str> = bundle.signals().iter().map(|s| s.file_name()).collect();
    println!(
        "wrote    {}: rgb.png, {} (no model: the room is not emptied)",
        out.display(),
        names.join(", ")
    );
    print_times(&times, total);
    Ok(())
}

/// Writes the bundle with the aligned photo as `rgb.png` (byte for byte when alignment left the
/// photo as it was) and the geometric layout as `geometric-layout.ron`.
fn write(
    out: &Path,
    args: &Args,
    prepared: &manhattan::pipeline::Prepared,
    bundle: &mut pano::Bundle,
) -> anyhow::Result<()> {
    let source = prepared.unchanged().then_some(args.panorama.as_path());
    inference::io::write_bundle(out, source, &prepared.aligned.rgb, bundle)?;
    if let Ok(g) = &prepared.layout {
        pano::image_io::write_text(
            &out.join(room::build::GEOMETRIC_LAYOUT_FILE),
            &room::build::layout_ron(&g.layout)?,
        )?;
    }
    Ok(())
}

fn align_report(prepared: &manhattan::pipeline::Prepared) -> serde_json::Value {
    serde_json::json!(manhattan::AlignReport::new(
        &prepared.aligned,
        prepared.padded.padded_rows
    ))
}

fn layout_report(prepared: &manhattan::pipeline::Prepared) -> serde_json::Value {
    match &prepared.layout {
        Ok(g) => serde_json::json!({
            "walls": g.layout.walls.len(),
            "floor_y": g.layout.floor_y,
            "ceiling_y": g.layout.ceiling_y,
            "evidence": g.evidence,
        }),
        Err(e) => serde_json::json!({ "error": e.to_string() }),
    }
}

fn print_prepared(prepared: &manhattan::pipeline::Prepared) {
    let report = manhattan::AlignReport::new(&prepared.aligned, prepared.padded.padded_rows);
    super::align::print_report(&report, prepared.align_seconds);
    match &prepared.layout {
        Ok(g) => println!(
            "layout   {} walls from lines, floor {:.2} m, ceiling {:+.2} m ({:.0} % of the \
             directions backed), {:.0} ms",
            g.layout.walls.len(),
            g.layout.floor_y,
            g.layout.ceiling_y,
            100.0 * g.evidence.backed_share,
            prepared.layout_seconds * 1e3
        ),
        Err(e) => println!("layout   none: {e}"),
    }
}

/// Writes `infer-report.json`: `report` with each stage's seconds and their total, which it
/// returns.
fn write_report(
    out: &Path,
    mut report: serde_json::Value,
    times: &[(&'static str, Duration)],
) -> anyhow::Result<Duration> {
    let total: Duration = times.iter().map(|(_, t)| *t).sum();
    let seconds: serde_json::Map<_, _> = times
        .iter()
        .map(|(n, t)| (n.to_string(), t.as_secs_f64().into()))
        .collect();
    report["seconds"] = seconds.into();
    report["total_seconds"] = total.as_secs_f64().into();
    pano::image_io::write_text(
        &out.join(REPORT_FILE),
        &(serde_json::to_string_pretty(&report)? + "\n"),
    )?;
    Ok(total)
}

fn print_times(times: &[(&'static str, Duration)], total: Duration) {
    for (name, took) in times {
        println!("{name:<14} {:>8.1} ms", took.as_secs_f64() * 1e3);
    }
    println!("{:<14} {:>8.1} ms", "total", total.as_secs_f64() * 1e3);
}
