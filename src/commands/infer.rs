use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use inference::model::{Stage, clutter_share, default_model};
use inference::{Model, ModelOptions};

/// The report `vispi infer` writes next to the signals.
const REPORT_FILE: &str = "infer-report.json";

/// `vispi infer PANO [-o OUT] [--model PATH] [--threads N] [--cpu]`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The equirectangular panorama (PNG or JPEG, width = 2 × height)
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
    let mut clock = Instant::now();
    let mut step = |name: &'static str, times: &mut Vec<(&'static str, Duration)>| {
        times.push((name, clock.elapsed()));
        clock = Instant::now();
        bar.inc(1);
    };

    bar.set_message("reading the panorama");
    let rgb = inference::io::read_panorama(&args.panorama)?;
    step("read panorama", &mut times);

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

    bar.set_message("writing the bundle");
    let mut bundle = inference.bundle;
    inference::io::write_bundle(&out, &args.panorama, &rgb, &mut bundle)?;
    times.push(("write bundle", clock.elapsed()));
    bar.finish_and_clear();

    let signals = bundle.signals();
    let clutter = bundle.mask.as_ref().map(clutter_share);
    let total: Duration = times.iter().map(|(_, t)| *t).sum();
    let report = serde_json::json!({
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
        "seconds": times.iter().map(|(n, t)| (n.to_string(), t.as_secs_f64().into()))
            .collect::<serde_json::Map<_, _>>(),
        "total_seconds": total.as_secs_f64(),
    });
    pano::image_io::write_text(
        &out.join(REPORT_FILE),
        &(serde_json::to_string_pretty(&report)? + "\n"),
    )?;

    println!(
        "model    {} ({:.1} MB, {}x{}, {})",
        model.path.display(),
        model.file_bytes as f64 / 1e6,
        model.contract.width,
        model.contract.height,
        model.provider
    );
    let names: Vec<&str> = signals.iter().map(|s| s.file_name()).collect();
    println!("wrote    {}: {}", out.display(), names.join(", "));
    if let Some(share) = clutter {
        println!("clutter  {:.1} % of the panorama", 100.0 * share);
    }
    for (name, took) in &times {
        println!("{name:<14} {:>8.1} ms", took.as_secs_f64() * 1e3);
    }
    println!("{:<14} {:>8.1} ms", "total", total.as_secs_f64() * 1e3);
    Ok(())
}
